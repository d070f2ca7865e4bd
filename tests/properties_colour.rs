//! Properties of the chromatic media and estimators over random channels, rays and seeds
//! (proptest with a fixed seed and case count): per-channel bounds hold at random points of
//! a tinted grid (bit for bit, the f32 lookups under the f32 majorants), channel views agree
//! with the chromatic lookups, ratio and residual ratio estimates lie in `[0, 1]`, hero +
//! spectral MIS weights in `[0, N]`, spectral tracking weights are finite and non-negative,
//! power-series (CMF, cumulative) estimates are finite and non-negative (their upper range, with the
//! roulette terms counted, is tested in `tests/colour_power_series.rs`),
//! with channels from exactly zero to 10^4 apart; invalid scales are errors, never panics.

// Per-channel index loops read as the per-channel formulas do.
#![allow(clippy::needless_range_loop)]

mod properties_support;

use glam::Vec3;
use properties_support::config;
use proptest::prelude::*;
use rand_pcg::Pcg64Mcg;
use volumetrics::colour::{
    ChannelView, ChromaticDistanceSampler, ChromaticError, ChromaticMedium,
    ChromaticPowerSeriesCmf, ChromaticPowerSeriesCumulative, ChromaticRatioTracking,
    ChromaticResidualRatioTracking, ChromaticScale, ChromaticTransmittance, HeroSpectralMis, Rgb,
    RgbGrid, SpectralProbabilities, SpectralTracking, Spectrum4, Tinted,
};
use volumetrics::medium::{DensityScale, Grid, Homogeneous};
use volumetrics::{Aabb, Medium, Ray};

/// This file's proptest seed (`properties_support::config`: fixed case count, no persistence).
const SEED: u64 = 0xC0_10_0E;

/// A channel's extinction: exactly zero, or spread over `1e-3 ..= 1e2` (five decades), so
/// that channels may differ by 10^4 and more.
fn sigma() -> impl Strategy<Value = f32> + Clone {
    prop_oneof![Just(0.0f32), (-3.0f32..2.0).prop_map(|e| 10f32.powf(e))]
}

fn rgb(s: impl Strategy<Value = f32> + Clone) -> impl Strategy<Value = Rgb> {
    (s.clone(), s.clone(), s).prop_map(|(a, b, c)| Rgb::new(a, b, c))
}

fn albedo() -> impl Strategy<Value = Rgb> {
    rgb(0.0f32..=1.0)
}

fn ray() -> impl Strategy<Value = (Ray, f32)> {
    (
        (-0.5f32..1.5, -0.5f32..1.5, -1.0f32..-0.1),
        (-0.3f32..0.3, -0.3f32..0.3),
        0.1f32..4.0,
    )
        .prop_map(|((x, y, z), (dx, dy), t)| {
            (
                Ray::new(Vec3::new(x, y, z), Vec3::new(dx, dy, 1.0)).unwrap(),
                t,
            )
        })
}

fn grid(seed: u64) -> Grid {
    let voxels = (0..125)
        .map(|i| (((i as u64 * 2654435761 + seed) % 97) as f32) * 0.07)
        .collect();
    Grid::new(
        [5, 5, 5],
        voxels,
        Aabb::UNIT,
        DensityScale::new(0.0, 1.0).unwrap(),
    )
    .unwrap()
    .with_majorant_resolution([2, 2, 2])
    .unwrap()
}

proptest! {
    #![proptest_config(config(200, SEED))]

    #[test]
    fn tinted_grid_bounds_every_channel(
        sigma_t in rgb(sigma()), a in albedo(), (r, t_max) in ray(), seed in 0u64..1000,
        ts in prop::collection::vec(0.0f32..1.0, 16),
    ) {
        let scale = ChromaticScale::from_extinction_albedo(sigma_t, a).unwrap();
        let medium = Tinted::with_max_density(grid(seed), scale, 97.0 * 0.07).unwrap();
        for s in medium.majorants(&r, 0.0, t_max) {
            for &f in &ts {
                let t = s.t_min + f * (s.t_max - s.t_min);
                let mu = medium.coefficients(r.at(t)).mu_t();
                for c in 0..3 {
                    prop_assert!(mu[c] <= s.majorant[c], "channel {c}: {} > {}", mu[c], s.majorant[c]);
                    prop_assert!(mu[c] >= s.minorant[c], "channel {c}: {} < {}", mu[c], s.minorant[c]);
                }
                for c in 0..3 {
                    let view = ChannelView::new(&medium, c).unwrap();
                    prop_assert_eq!(view.coefficients(r.at(t)), medium.coefficients(r.at(t)).channel(c));
                }
            }
        }
    }

    #[test]
    fn estimates_stay_in_their_ranges(
        sigma_t in rgb(sigma()), a in albedo(), (r, t_max) in ray(), seed in 0u64..1000,
        homogeneous in any::<bool>(), rng_seed in any::<u64>(),
    ) {
        let scale = ChromaticScale::from_extinction_albedo(sigma_t, a).unwrap();
        let mut rng = Pcg64Mcg::new(rng_seed as u128);
        let check = |t: Rgb, hero: Rgb, spectral: [Rgb; 2]| -> Result<(), TestCaseError> {
            prop_assert!(t.is_finite() && t.min_element() >= 0.0 && t.max_element() <= 1.0, "{t}");
            prop_assert!(hero.is_finite() && hero.min_element() >= 0.0 && hero.max_element() <= 3.0, "{hero}");
            for w in spectral {
                prop_assert!(w.is_finite() && w.min_element() >= 0.0, "{w}");
            }
            Ok(())
        };
        for _ in 0..4 {
            if homogeneous {
                let m = Tinted::new(Homogeneous::bounded(0.0, 1.0, Aabb::UNIT).unwrap(), scale).unwrap();
                let t: Rgb = ChromaticRatioTracking.transmittance(&m, &r, t_max, &mut rng);
                let p: Rgb = ChromaticPowerSeriesCmf::default().transmittance(&m, &r, t_max, &mut rng);
                prop_assert!(p.is_finite() && p.min_element() >= 0.0, "cmf {p}");
                let pc: Rgb = ChromaticPowerSeriesCumulative.transmittance(&m, &r, t_max, &mut rng);
                prop_assert!(pc.is_finite() && pc.min_element() >= 0.0, "cumulative {pc}");
                let q: Rgb = ChromaticResidualRatioTracking.transmittance(&m, &r, t_max, &mut rng);
                prop_assert!(q.min_element() >= 0.0 && q.max_element() <= 1.0);
                let hero = HeroSpectralMis.sample(&m, &r, t_max, &mut rng).weight();
                let s = [SpectralProbabilities::Max, SpectralProbabilities::HistoryAwareAverage]
                    .map(|p| SpectralTracking::new(p).sample(&m, &r, t_max, &mut rng).weight());
                check(t, hero, s)?;
            } else {
                let m = Tinted::with_max_density(grid(seed), scale, 97.0 * 0.07).unwrap();
                let t: Rgb = ChromaticRatioTracking.transmittance(&m, &r, t_max, &mut rng);
                let p: Rgb = ChromaticPowerSeriesCmf::default().transmittance(&m, &r, t_max, &mut rng);
                prop_assert!(p.is_finite() && p.min_element() >= 0.0, "cmf {p}");
                let pc: Rgb = ChromaticPowerSeriesCumulative.transmittance(&m, &r, t_max, &mut rng);
                prop_assert!(pc.is_finite() && pc.min_element() >= 0.0, "cumulative {pc}");
                let q: Rgb = ChromaticResidualRatioTracking.transmittance(&m, &r, t_max, &mut rng);
                prop_assert!(q.min_element() >= 0.0 && q.max_element() <= 1.0);
                let hero = HeroSpectralMis.sample(&m, &r, t_max, &mut rng).weight();
                let s = [SpectralProbabilities::Max, SpectralProbabilities::HistoryAwareAverage]
                    .map(|p| SpectralTracking::new(p).sample(&m, &r, t_max, &mut rng).weight());
                check(t, hero, s)?;
            }
        }
    }

    #[test]
    fn rgb_grid_bounds_every_channel(
        sigma_t in rgb(sigma()), (r, t_max) in ray(), seed in 0u64..1000,
        ts in prop::collection::vec(0.0f32..1.0, 16),
    ) {
        let voxels: Vec<f32> = (0..3 * 64)
            .map(|i| (((i as u64 * 2654435761 + seed) % 101) as f32) * [0.05, 0.5, 0.005][i % 3])
            .collect();
        let grid = RgbGrid::new([4, 4, 4], &voxels, Aabb::UNIT, ChromaticScale::new(Rgb::ZERO, sigma_t).unwrap()).unwrap();
        for s in grid.majorants(&r, 0.0, t_max) {
            for &f in &ts {
                let t = s.t_min + f * (s.t_max - s.t_min);
                let mu = grid.coefficients(r.at(t)).mu_t();
                for c in 0..3 {
                    prop_assert!(mu[c] <= s.majorant[c], "channel {c}: {} > {}", mu[c], s.majorant[c]);
                    prop_assert!(mu[c] >= s.minorant[c]);
                }
            }
        }
        let mut rng = Pcg64Mcg::new(seed as u128);
        let t: Rgb = ChromaticRatioTracking.transmittance(&grid, &r, t_max, &mut rng);
        prop_assert!(t.min_element() >= 0.0 && t.max_element() <= 1.0, "{t}");
        let p: Rgb = ChromaticPowerSeriesCmf::default().transmittance(&grid, &r, t_max, &mut rng);
        prop_assert!(p.is_finite() && p.min_element() >= 0.0, "cmf {p}");
        let pc: Rgb = ChromaticPowerSeriesCumulative.transmittance(&grid, &r, t_max, &mut rng);
        prop_assert!(pc.is_finite() && pc.min_element() >= 0.0, "cumulative {pc}");
    }

    #[test]
    fn spectrum4_hero_weights_bounded(
        a in sigma(), b in sigma(), c in sigma(), d in sigma(), (r, t_max) in ray(), rng_seed in any::<u64>(),
    ) {
        let scale = ChromaticScale::new(Spectrum4::ZERO, Spectrum4::new(a, b, c, d)).unwrap();
        let m = Tinted::new(Homogeneous::bounded(0.0, 1.0, Aabb::UNIT).unwrap(), scale).unwrap();
        let mut rng = Pcg64Mcg::new(rng_seed as u128);
        for _ in 0..4 {
            let w = HeroSpectralMis.sample(&m, &r, t_max, &mut rng).weight();
            prop_assert!(w.is_finite() && w.min_element() >= 0.0 && w.max_element() <= 4.0, "{w}");
        }
    }

    #[test]
    fn invalid_scales_are_errors(x in prop_oneof![Just(f32::NAN), Just(-1.0f32), Just(f32::INFINITY), Just(f32::MAX)]) {
        let bad = Rgb::new(1.0, x, 1.0);
        let r = ChromaticScale::new(bad, Rgb::splat(f32::MAX));
        prop_assert!(r.is_err());
        let albedo = ChromaticScale::from_extinction_albedo(Rgb::ONE, bad);
        prop_assert!(albedo.is_err());
        let big = ChromaticScale::new(Rgb::ZERO, Rgb::splat(1e38)).unwrap();
        prop_assert_eq!(
            Tinted::with_max_density(Homogeneous::unbounded(0.0, 1.0).unwrap(), big, 10.0).err(),
            Some(ChromaticError::Overflow)
        );
    }
}
