//! Chromatic next-flight ratio tracking (issue 10): per-channel z-tests against closed forms
//! on a homogeneous box and a linear ramp, and the closed form of an infinite piece. Fixed
//! seeds; 4 sigma from the measured standard error.

mod colour_support;
mod stats_support;

use colour_support::tinted_ramp;

use rand_pcg::Pcg64Mcg;
use stats_support::{four_sigma, ray};
use volumetrics::Aabb;
use volumetrics::colour::{
    ChromaticMedium, ChromaticNextFlightRatioTracking, ChromaticScale, ChromaticTransmittance, Rgb,
    Tinted,
};
use volumetrics::medium::Homogeneous;
use volumetrics::stats::{MeanVariance, z_test};

/// `n` estimates per channel along `r` up to `t_max`.
fn estimates<M: ChromaticMedium<Rgb>>(
    medium: &M,
    r: &volumetrics::Ray,
    t_max: f32,
    n: usize,
    seed: u128,
) -> [MeanVariance; 3] {
    let mut rng = Pcg64Mcg::new(seed);
    let mut out = [MeanVariance::default(); 3];
    for _ in 0..n {
        let t = ChromaticNextFlightRatioTracking.transmittance(medium, r, t_max, &mut rng);
        for c in 0..3 {
            assert!(t[c].is_finite() && t[c] >= 0.0, "{t}");
            out[c].push(t[c] as f64);
        }
    }
    out
}

/// The z-test at 4 sigma; a channel whose estimates are all equal (the densest channel on a
/// constant piece: its first factor is exactly `0`, so every estimate is the closed form
/// `exp(-tau)` of the f32 walk) must match to f32 rounding instead.
fn check(sample: &MeanVariance, exact: f64, what: &str) {
    if sample.standard_error() == 0.0 {
        assert!(
            (sample.mean() - exact).abs() <= 1e-6 * exact,
            "{what}: {} vs {exact}",
            sample.mean()
        );
    } else {
        let test = z_test(sample, exact, four_sigma());
        assert!(test.passed(), "{what}: {test:?}");
    }
}

/// The medium (mu_t = (0.1, 1, 10), albedo (0.2, 0.9, 0.99)) over a path of 0.5 in
/// the box, and a ramp `d(x) = x` across the unit box with per-channel extinction
/// `(0.3, 2, 6)` (`tau_c = sigma_t_c / 2`): `T_c = exp(-tau_c)` within 4 sigma per channel.
#[test]
fn next_flight_per_channel_closed_forms() {
    let homogeneous = Tinted::new(
        Homogeneous::bounded(0.0, 1.0, Aabb::UNIT).unwrap(),
        ChromaticScale::from_extinction_albedo(Rgb::new(0.1, 1.0, 10.0), Rgb::new(0.2, 0.9, 0.99))
            .unwrap(),
    )
    .unwrap();
    let l = estimates(
        &homogeneous,
        &ray([0.5, 0.5, -1.0], [0.0, 0.0, 1.0]),
        1.5,
        40_000,
        1,
    );
    for (c, mu) in [0.1f64, 1.0, 10.0].into_iter().enumerate() {
        check(
            &l[c],
            (-0.5 * mu).exp(),
            &format!("homogeneous channel {c}"),
        );
    }

    let sigma_t = [0.3f64, 2.0, 6.0];
    let ramp = tinted_ramp(Rgb::new(0.3, 2.0, 6.0));
    let l = estimates(
        &ramp,
        &ray([-1.0, 0.5, 0.5], [1.0, 0.0, 0.0]),
        3.0,
        40_000,
        2,
    );
    for c in 0..3 {
        check(
            &l[c],
            (-0.5 * sigma_t[c]).exp(),
            &format!("ramp channel {c}"),
        );
    }
}

/// An unbounded medium with a channel of no extinction, to infinity: `T = (1, 0, 0)` in every
/// estimate (the infinite piece in closed form); an empty segment transmits everything.
#[test]
fn next_flight_infinite_piece_and_empty_segment() {
    let scale = ChromaticScale::new(Rgb::new(0.0, 0.5, 2.0), Rgb::ZERO).unwrap();
    let medium = Tinted::new(Homogeneous::unbounded(0.0, 1.0).unwrap(), scale).unwrap();
    let r = ray([0.0, 0.0, 0.0], [1.0, 0.0, 0.0]);
    let mut rng = Pcg64Mcg::new(3);
    for _ in 0..100 {
        let t =
            ChromaticNextFlightRatioTracking.transmittance(&medium, &r, f32::INFINITY, &mut rng);
        assert_eq!(t, Rgb::new(1.0, 0.0, 0.0));
    }
    let t = ChromaticNextFlightRatioTracking.transmittance(&medium, &r, 0.0, &mut rng);
    assert_eq!(t, Rgb::ONE);
}
