//! Value stability: a fixed seed and a fixed medium give a fixed estimate, pinned here to the
//! bit. A change that alters results (a new draw order, another exponential, another
//! lookup convention) fails this test and must update the pins deliberately, saying why in
//! its commit. The pins are sums of 64 estimates, so one changed draw shows.
//!
//! The grid pins cover both paths of the walk: the default 16^3 majorant grid, whose sparse
//! pieces go one collision at a time, and one global majorant, whose pieces are batched
//! (eight collisions at a time, looked up on SIMD lanes). On the default grid each tracker
//! asks for pieces at its own coarseness (`medium::Coarseness`).
//!
//! The crate's own draws are pure IEEE arithmetic (`random`), but the fog's lookups call the
//! platform's `f32::exp`: its pins hold for one libm (glibc on x86-64, where CI runs).

use glam::Vec3;
use rand_pcg::Pcg64Mcg;
use volumetrics::distance::{DeltaFlight, DistanceSampler, FreeFlight};
use volumetrics::medium::{ExponentialFog, Medium};
use volumetrics::transmittance::{
    DeltaTracking, NextFlightRatioTracking, PowerSeriesCmf, RatioTracking, ResidualRatioTracking,
    TransmittanceEstimator, UnbiasedRayMarching,
};
use volumetrics::{Ray, scenes};

fn sum_of<M: Medium, E: TransmittanceEstimator<M>>(estimator: &E, medium: &M, ray: &Ray) -> f32 {
    let mut rng = Pcg64Mcg::new(0x5eed_0001);
    (0..64)
        .map(|_| estimator.transmittance(medium, ray, 2.0, &mut rng))
        .sum()
}

fn pinned<M: Medium>(medium: &M, ray: &Ray) -> Vec<(&'static str, u32)> {
    let mut rng = Pcg64Mcg::new(0x5eed_0003);
    let flights: f32 = (0..64)
        .map(|_| match DeltaFlight.sample(medium, ray, 2.0, &mut rng) {
            FreeFlight::Collision { t, .. } => t,
            FreeFlight::Escape { .. } => -1.0,
        })
        .sum();
    vec![
        ("delta", sum_of(&DeltaTracking, medium, ray).to_bits()),
        (
            "ratio",
            sum_of(&RatioTracking::default(), medium, ray).to_bits(),
        ),
        (
            "residual",
            sum_of(&ResidualRatioTracking::default(), medium, ray).to_bits(),
        ),
        (
            "next-flight",
            sum_of(&NextFlightRatioTracking::default(), medium, ray).to_bits(),
        ),
        (
            "power-series CMF",
            sum_of(&PowerSeriesCmf::default(), medium, ray).to_bits(),
        ),
        (
            "unbiased ray marching",
            sum_of(&UnbiasedRayMarching::default(), medium, ray).to_bits(),
        ),
        ("delta flight distances", flights.to_bits()),
    ]
}

fn check(label: &str, got: Vec<(&'static str, u32)>, want: &[u32]) {
    let bits: Vec<u32> = got.iter().map(|&(_, b)| b).collect();
    assert_eq!(
        bits,
        want,
        "{label}: pinned estimates changed; new values {:?}",
        got.iter()
            .map(|&(n, b)| format!("{n} = {} (0x{b:08x})", f32::from_bits(b)))
            .collect::<Vec<_>>()
    );
}

#[test]
fn fog_estimates_are_pinned() {
    let fog = ExponentialFog::new(1.0, 1.5, 0.9, 0.0, 5.0).unwrap();
    let ray = Ray::new(Vec3::new(0.0, 0.1, 0.0), Vec3::new(1.0, 0.4, 0.0)).unwrap();
    check(
        "fog",
        pinned(&fog, &ray),
        &[
            0x41c00000, 0x41ab6556, 0x41b462b6, 0x41abd772, 0x41b6cf41, 0x41b3f8f8, 0xc0ebcf78,
        ],
    );
}

#[test]
fn grid_estimates_are_pinned() {
    let cloud = scenes::smooth_cloud(32);
    let ray = Ray::new(Vec3::new(-0.5, 0.15, 0.5), Vec3::new(1.0, 0.05, 0.05)).unwrap();
    // Issue 13: the default pieces depend on the tracker's coarseness. Ratio, residual ratio
    // and unbiased ray marching ask for one global piece, so their pins are the global
    // majorant's (below) bit for bit; next-flight and the power series keep the flat grid's
    // pieces (and their pins); delta tracking and its free flights walk the global piece
    // thinned by the cells' bounds (re-pinned when they moved there from the pyramid's
    // pieces at `Coarseness::BALANCED`): each estimate is the global majorant's from the same
    // generator state, but the thinned walk draws four at a time where the batched global
    // walk draws eight, so the generator, and the sums, part after the first estimate.
    check(
        "smooth cloud 32^3",
        pinned(&cloud, &ray),
        &[
            0x41700000, 0x4167a70f, 0x41675e87, 0x4158e183, 0x416d0748, 0x41695bd4, 0x41d59ce6,
        ],
    );
}

#[test]
fn batched_grid_estimates_are_pinned() {
    // One global majorant: the walk's batched path.
    let cloud = scenes::smooth_cloud(32)
        .with_majorant_resolution([1; 3])
        .unwrap();
    let ray = Ray::new(Vec3::new(-0.5, 0.15, 0.5), Vec3::new(1.0, 0.05, 0.05)).unwrap();
    check(
        "smooth cloud 32^3, global majorant",
        pinned(&cloud, &ray),
        &[
            0x41500000, 0x4167a70f, 0x41675e87, 0x415badf1, 0x4166852b, 0x41695bd4, 0x41b9af62,
        ],
    );
}
