//! The modern estimators on voxel grids: regular tracking is exact and free on a
//! nearest-neighbour grid with majorants at voxel resolution; every unbiased estimator
//! matches an independent reference on nearest and trilinear grids (4 sigma).

mod modern_transmittance_support;

use glam::Vec3;
use modern_transmittance_support::*;
use rand_pcg::Pcg64Mcg;
use volumetrics::medium::{DensityScale, Grid, Interpolation, Medium};
use volumetrics::transmittance::{RegularTracking, TransmittanceEstimator};
use volumetrics::{Aabb, Ray};

const N: usize = 6;

/// A 6^3 grid of densities in [0, 3] from a fixed integer hash (some voxels empty), in the
/// box [-1, 1]^3.
fn grid(interpolation: Interpolation) -> Grid {
    let voxels = (0..N * N * N)
        .map(|i| {
            let h = (i as u32).wrapping_mul(2_654_435_761).rotate_left(13) % 1000;
            if h < 200 { 0.0 } else { h as f32 * 3e-3 }
        })
        .collect();
    let bounds = Aabb::new(Vec3::splat(-1.0), Vec3::splat(1.0)).unwrap();
    Grid::new([N; 3], voxels, bounds, DensityScale::new(0.3, 0.9).unwrap())
        .unwrap()
        .with_interpolation(interpolation)
}

fn rays() -> Vec<Ray> {
    [
        (Vec3::new(-2.0, 0.1, 0.2), Vec3::new(1.0, 0.13, -0.07)),
        (Vec3::new(0.3, -1.7, -0.4), Vec3::new(-0.2, 1.0, 0.3)),
        (Vec3::new(0.05, 0.0, 0.0), Vec3::new(0.4, 0.7, -0.6)), // starts inside
    ]
    .into_iter()
    .map(|(o, d)| Ray::new(o, d).unwrap())
    .collect()
}

/// `tau` of a nearest grid, independently of its majorant grid and DDA: cut the ray at
/// every voxel plane it crosses and sum density x length, the density read at each
/// interval's midpoint (f64 geometry).
fn nearest_tau(g: &Grid, ray: &Ray, t_max: f32) -> f64 {
    let (o, d) = (ray.origin().as_dvec3(), ray.direction().as_dvec3());
    let mut cuts = vec![0.0, t_max as f64];
    for axis in 0..3 {
        for i in 0..=N {
            let plane = -1.0 + 2.0 * i as f64 / N as f64;
            if d[axis] != 0.0 {
                let t = (plane - o[axis]) / d[axis];
                if t > 0.0 && t < t_max as f64 {
                    cuts.push(t);
                }
            }
        }
    }
    cuts.sort_by(f64::total_cmp);
    let sigma_t = g.scale().sigma_t() as f64;
    cuts.windows(2)
        .map(|w| {
            let mid = o + d * (0.5 * (w[0] + w[1]));
            sigma_t * g.density(mid.as_vec3()) as f64 * (w[1] - w[0])
        })
        .sum()
}

/// `tau` by the composite midpoint rule with 2^18 intervals: trilinear density is
/// piecewise smooth, so the error is `O(h^2)`, far below the tests' sigma.
fn quadrature_tau<M: Medium>(medium: &M, ray: &Ray, t_max: f32) -> f64 {
    let n = 1 << 18;
    let h = t_max as f64 / n as f64;
    (0..n)
        .map(|i| {
            medium
                .coefficients(ray.at(((i as f64 + 0.5) * h) as f32))
                .mu_t() as f64
                * h
        })
        .sum()
}

#[test]
fn regular_tracking_is_exact_on_a_nearest_grid_at_voxel_resolution() {
    let g = grid(Interpolation::Nearest)
        .with_majorant_resolution([N; 3])
        .unwrap();
    let t_max = 3.5;
    for ray in rays() {
        let pieces: Vec<_> = g.majorants(&ray, 0.0, t_max).collect();
        assert!(pieces.len() > 2 && pieces.iter().all(|s| s.is_constant()));
        let truth = (-nearest_tau(&g, &ray, t_max)).exp();
        let counted = Counted::new(g.clone());
        let first =
            RegularTracking::default().transmittance(&counted, &ray, t_max, &mut Pcg64Mcg::new(0));
        // One f32 rounding of each piece's factor: at most `pieces` ulps.
        let tolerance = 2.0 * pieces.len() as f64 * f32::EPSILON as f64 * truth;
        assert!(
            (first as f64 - truth).abs() <= tolerance,
            "{first} vs {truth}"
        );
        for seed in 1..50 {
            let t = RegularTracking::default().transmittance(
                &counted,
                &ray,
                t_max,
                &mut Pcg64Mcg::new(seed),
            );
            assert_eq!(t, first);
        }
        assert_eq!(
            counted.take().lookups,
            0,
            "regular tracking looked something up"
        );
    }
}

#[test]
fn unbiased_estimators_on_grids() {
    let t_max = 3.5;
    let cases = [
        (
            "nearest, voxel-resolution majorants",
            grid(Interpolation::Nearest)
                .with_majorant_resolution([N; 3])
                .unwrap(),
        ),
        (
            "nearest, 2^3 majorant cells",
            grid(Interpolation::Nearest)
                .with_majorant_resolution([2; 3])
                .unwrap(),
        ),
        (
            "trilinear, 3^3 majorant cells",
            grid(Interpolation::Trilinear)
                .with_majorant_resolution([3; 3])
                .unwrap(),
        ),
    ];
    for (label, g) in cases {
        for (r, ray) in rays().iter().enumerate() {
            let tau = match g.interpolation() {
                Interpolation::Nearest => nearest_tau(&g, ray, t_max),
                Interpolation::Trilinear => quadrature_tau(&g, ray, t_max),
            };
            // The grid's pieces end at f32 distances, each within eps t_max of the exact
            // crossing: tau as the grid represents it is within pieces mu_max eps t_max.
            let pieces: Vec<_> = g.majorants(ray, 0.0, t_max).collect();
            let mu_max = pieces.iter().map(|s| s.majorant).fold(0.0, f32::max) as f64;
            let truth = (-tau).exp();
            let resolution =
                4.0 * truth * pieces.len() as f64 * mu_max * (f32::EPSILON * t_max) as f64;
            let medium = Counted::new(g.clone());
            for (i, (name, estimator)) in unbiased().iter().enumerate() {
                let seed = (100 * r + i) as u128;
                let (values, _) = run(estimator, &medium, ray, t_max, 10_000, seed);
                let label = format!("{label} / ray {r} / {name}");
                assert_unbiased_within(&label, &values, truth, resolution);
            }
        }
    }
}

/// The walk's batched path (a bare trilinear grid under one global majorant: eight tentative
/// collisions drawn at a time, looked up on SIMD lanes, decided by `collide_batch`) keeps
/// every estimator unbiased: against quadrature, with the crate's ratio, residual ratio and
/// delta trackers beside the estimators of this work. (The `Counted` wrapper of the other
/// tests turns batching off, so this test runs the grid bare.)
#[test]
fn unbiased_estimators_on_the_batched_walk() {
    use volumetrics::stats::MeanVariance;
    use volumetrics::transmittance::{DeltaTracking, RatioTracking, ResidualRatioTracking};
    let t_max = 3.5;
    let g = grid(Interpolation::Trilinear)
        .with_majorant_resolution([1; 3])
        .unwrap();
    let mut estimators = unbiased();
    estimators.extend([
        ("ratio", Any::Ratio(RatioTracking::default())),
        (
            "ratio (no roulette)",
            Any::Ratio(RatioTracking::without_roulette()),
        ),
        (
            "residual ratio",
            Any::Residual(ResidualRatioTracking::default()),
        ),
    ]);
    for (r, ray) in rays().iter().enumerate() {
        let tau = quadrature_tau(&g, ray, t_max);
        let truth = (-tau).exp();
        let pieces: Vec<_> = g.majorants(ray, 0.0, t_max).collect();
        let mu_max = pieces.iter().map(|s| s.majorant).fold(0.0, f32::max) as f64;
        // The walk batches pieces with at least two expected tentative collisions.
        let expected: f32 = pieces.iter().map(|s| s.majorant * s.length()).sum();
        assert!(
            expected >= 2.0,
            "ray {r}: {expected} expected collisions: not batched"
        );
        let resolution = 4.0 * truth * pieces.len() as f64 * mu_max * (f32::EPSILON * t_max) as f64;
        for (i, (name, estimator)) in estimators.iter().enumerate() {
            let mut rng = Pcg64Mcg::new((1000 + 10 * r + 2 * i) as u128 * 2 + 1);
            let values: MeanVariance = (0..20_000)
                .map(|_| estimator.transmittance(&g, ray, t_max, &mut rng) as f64)
                .collect();
            assert_unbiased_within(
                &format!("batched / ray {r} / {name}"),
                &values,
                truth,
                resolution,
            );
        }
        let mut rng = Pcg64Mcg::new(5001 + 4 * r as u128);
        let delta: MeanVariance = (0..20_000)
            .map(|_| DeltaTracking.transmittance(&g, ray, t_max, &mut rng) as f64)
            .collect();
        let sigma = (truth * (1.0 - truth) / 20_000.0).sqrt();
        assert!(
            (delta.mean() - truth).abs() <= 4.0 * sigma + resolution,
            "batched / ray {r} / delta: {} vs {truth}",
            delta.mean()
        );
    }
}
