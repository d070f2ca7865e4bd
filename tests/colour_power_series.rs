//! The chromatic power-series estimators, CMF and cumulative (issue 10): per-channel z-tests against closed
//! forms (homogeneous `mu_t = (0.1, 1, 10)`, tight and under a loose majorant; a linear
//! ramp) and against quadrature (a grid with per-channel scales), a zero channel and
//! channels `10^4` apart, the documented range `[0, 1 + R max_k P(k; tau_bar)]` (with `R`
//! bounded by the counted lookups); and the coarseness forwarding of the colour wrappers
//! (the grey view of a tinted grid with a pyramid gives the coarse pieces). Fixed seeds;
//! 4 sigma from the measured standard error.

// Per-channel index loops read as the per-channel formulas do.
#![allow(clippy::needless_range_loop)]

mod colour_support;
mod stats_support;

use colour_support::{GridCase, grid_case, tinted_ramp};

use glam::Vec3;
use rand_pcg::Pcg64Mcg;
use stats_support::{four_sigma, ray};
use std::cell::Cell;
use volumetrics::canonical::ScaledMajorant;
use volumetrics::colour::{
    ChannelView, ChromaticCoefficients, ChromaticMedium, ChromaticPowerSeriesCmf,
    ChromaticPowerSeriesCumulative, ChromaticScale, ChromaticSegment, ChromaticTransmittance, Rgb,
    RgbGrid, Spectrum4, Tinted, scalar_lookups_x4,
};
use volumetrics::medium::{Coarseness, DensityScale, Grid, Homogeneous, Points4};
use volumetrics::stats::{MeanVariance, integrate, z_test};
use volumetrics::transmittance::PowerSeriesCmf;
use volumetrics::{Aabb, Medium, Ray};

/// A chromatic medium that counts its lookups (the range test bounds the roulette terms by
/// them).
struct Counted<M> {
    inner: M,
    lookups: Cell<u64>,
}

impl<M: ChromaticMedium<Rgb>> ChromaticMedium<Rgb> for Counted<M> {
    type Majorants<'a>
        = M::Majorants<'a>
    where
        Self: 'a;
    type Lanes<'a>
        = [ChromaticCoefficients<Rgb>; 4]
    where
        Self: 'a;

    fn coefficients(&self, p: Vec3) -> ChromaticCoefficients<Rgb> {
        self.lookups.set(self.lookups.get() + 1);
        self.inner.coefficients(p)
    }

    fn coefficients_x4(&self, points: &Points4, lanes: usize) -> Self::Lanes<'_> {
        scalar_lookups_x4(self, points, lanes)
    }

    fn majorants(&self, ray: &Ray, t_min: f32, t_max: f32) -> Self::Majorants<'_> {
        self.inner.majorants(ray, t_min, t_max)
    }
}

/// `max_k P(k; lambda)`, the Poisson pmf at its mode (log space).
fn poisson_mode_pmf(lambda: f64) -> f64 {
    let k = lambda.floor();
    let ln_factorial: f64 = (1..=k as u64).map(|j| (j as f64).ln()).sum();
    (k * lambda.ln() - lambda - ln_factorial).exp()
}

/// The two chromatic power series and the most one roulette term adds per channel
/// (`max_k P(k; tau_bar)` for the CMF, `exp(-tau_bar)` for the cumulative series).
fn series(tau_bar: f64) -> [(&'static str, Series, f64); 2] {
    [
        (
            "cmf",
            Series::Cmf(ChromaticPowerSeriesCmf::default()),
            poisson_mode_pmf(tau_bar),
        ),
        (
            "cumulative",
            Series::Cumulative(ChromaticPowerSeriesCumulative),
            (-tau_bar).exp(),
        ),
    ]
}

enum Series {
    Cmf(ChromaticPowerSeriesCmf),
    Cumulative(ChromaticPowerSeriesCumulative),
}

impl Series {
    fn estimate<M: ChromaticMedium<Rgb>>(
        &self,
        m: &M,
        r: &Ray,
        t_max: f32,
        rng: &mut Pcg64Mcg,
    ) -> Rgb {
        match self {
            Series::Cmf(e) => e.transmittance(m, r, t_max, rng),
            Series::Cumulative(e) => e.transmittance(m, r, t_max, rng),
        }
    }
}

/// `n` estimates per channel by each series (`tau_bar` the finest pieces' common majorant
/// depth, at most the cumulative series' coarser one, so its bound holds for both); each
/// checked finite, non-negative and within the documented range `1 + R * per_term`, `R <=`
/// the lookups of that estimate.
fn estimates<M: ChromaticMedium<Rgb>>(
    medium: M,
    r: &Ray,
    t_max: f32,
    tau_bar: f64,
    n: usize,
    seed: u128,
) -> Vec<(&'static str, [MeanVariance; 3])> {
    let medium = Counted {
        inner: medium,
        lookups: Cell::new(0),
    };
    let mut rng = Pcg64Mcg::new(seed);
    series(tau_bar)
        .into_iter()
        .map(|(name, estimator, per_term)| {
            let mut out = [MeanVariance::default(); 3];
            for _ in 0..n {
                medium.lookups.set(0);
                let t = estimator.estimate(&medium, r, t_max, &mut rng);
                let bound = 1.0 + medium.lookups.get() as f64 * per_term;
                for c in 0..3 {
                    assert!(t[c].is_finite() && t[c] >= 0.0, "{name}: {t}");
                    assert!(
                        t[c] as f64 <= bound * (1.0 + 1e-5),
                        "{name}: {t} above {bound}"
                    );
                    out[c].push(t[c] as f64);
                }
            }
            (name, out)
        })
        .collect()
}

/// The z-test at 4 sigma; a channel whose estimates are all equal (a closed form) must match
/// to f32 rounding instead.
fn check(sample: &MeanVariance, exact: f64, what: &str) {
    if sample.standard_error() == 0.0 {
        assert!(
            (sample.mean() - exact).abs() <= 1e-6 * exact.max(1e-30),
            "{what}: {} vs {exact}",
            sample.mean()
        );
    } else {
        let test = z_test(sample, exact, four_sigma());
        assert!(test.passed(), "{what}: {test:?} (T = {exact})");
    }
}

fn issue_scale() -> ChromaticScale<Rgb> {
    ChromaticScale::from_extinction_albedo(Rgb::new(0.1, 1.0, 10.0), Rgb::new(0.2, 0.9, 0.99))
        .unwrap()
}

/// The issue's medium over a path of 0.5 in the unit box: tight (every channel constant:
/// the closed form, no lookup) and under a majorant twice the density (every piece varying:
/// the series, with `tau_bar = 2 * 10 * 0.5 = 10` shared by all channels).
#[test]
fn series_homogeneous_per_channel() {
    let (r, t_max) = (ray([0.5, 0.5, -1.0], [0.0, 0.0, 1.0]), 1.5);
    let tight = Tinted::new(
        Homogeneous::bounded(0.0, 1.0, Aabb::UNIT).unwrap(),
        issue_scale(),
    )
    .unwrap();
    let loose = Tinted::new(
        ScaledMajorant::new(Homogeneous::bounded(0.0, 1.0, Aabb::UNIT).unwrap(), 2.0).unwrap(),
        issue_scale(),
    )
    .unwrap();
    let counted = Counted {
        inner: &tight,
        lookups: Cell::new(0),
    };
    let t = ChromaticPowerSeriesCmf::default().transmittance(
        &counted,
        &r,
        t_max,
        &mut Pcg64Mcg::new(1),
    );
    assert_eq!(counted.lookups.get(), 0, "constant pieces are closed forms");
    let tight_cumulative =
        ChromaticPowerSeriesCumulative.transmittance(&counted, &r, t_max, &mut Pcg64Mcg::new(1));
    assert_eq!(counted.lookups.get(), 0, "constant pieces are closed forms");
    for (name, l) in estimates(&loose, &r, t_max, 10.0, 40_000, 2) {
        for (c, mu) in [0.1f64, 1.0, 10.0].into_iter().enumerate() {
            let exact = (-0.5 * mu).exp();
            for t in [t, tight_cumulative] {
                assert!((t[c] as f64 - exact).abs() <= 1e-6 * exact, "tight {t}");
            }
            check(&l[c], exact, &format!("{name}, loose channel {c}"));
        }
    }
}

/// A ramp `d(x) = x` across the unit box with extinction `(0.3, 2, 6)`: `tau_c =
/// sigma_t_c / 2`, `tau_bar = 6`.
#[test]
fn series_ramp_per_channel() {
    let sigma_t = [0.3f64, 2.0, 6.0];
    let ramp = tinted_ramp(Rgb::new(0.3, 2.0, 6.0));
    let r = ray([-1.0, 0.5, 0.5], [1.0, 0.0, 0.0]);
    for (name, l) in estimates(&ramp, &r, 3.0, 6.0, 40_000, 3) {
        for c in 0..3 {
            let exact = (-0.5 * sigma_t[c]).exp();
            check(&l[c], exact, &format!("{name}, ramp channel {c}"));
        }
    }
}

/// A 4^3 grid (2^3 majorant cells) as density, per-channel scales `sigma`: against
/// `exp(-sigma_c tau_d)`, `tau_d` by adaptive quadrature of the trilinear density.
fn grid_series(sigma: Rgb, n: usize, seed: u128) {
    let GridCase {
        grey,
        medium,
        ray: r,
        t_max,
        tau_d,
    } = grid_case(sigma);
    let rate = sigma.max_element() as f64;
    let tau_bar: f64 = grey
        .majorants(&r, 0.0, t_max)
        .map(|s| rate * s.majorant as f64 * s.length() as f64)
        .sum();
    for (name, l) in estimates(&medium, &r, t_max, tau_bar, n, seed) {
        for c in 0..3 {
            let exact = (-(sigma[c] as f64) * tau_d).exp();
            check(&l[c], exact, &format!("{name}, grid {sigma} channel {c}"));
        }
    }
}

#[test]
fn series_grid_per_channel_scales() {
    grid_series(Rgb::new(0.5, 2.0, 8.0), 40_000, 4);
}

/// A channel exactly zero (estimates of mean `1`, spread only by the roulette past the
/// common order), and channels `10^4` apart; finite, non-negative, within range.
#[test]
fn series_zero_channel_and_channels_far_apart() {
    grid_series(Rgb::new(0.0, 1e-2, 1e2), 20_000, 5);
    grid_series(Rgb::new(1e-3, 0.0, 10.0), 20_000, 6);
}

/// A three-channel grid (the envelope's pieces, minorant 0): against quadrature per channel.
#[test]
fn series_rgb_grid_per_channel() {
    let voxels: Vec<f32> = (0..3 * 64)
        .map(|i| (((i * 7919) % 13) as f32) * [0.05, 0.5, 0.2][i % 3])
        .collect();
    let scale = ChromaticScale::new(Rgb::ZERO, Rgb::ONE).unwrap();
    let grid = RgbGrid::new([4, 4, 4], &voxels, Aabb::UNIT, scale).unwrap();
    let r = ray([-0.2, 0.3, 0.6], [1.0, 0.2, -0.1]);
    let t_max = 3.0;
    let tau_bar: f64 = grid
        .majorants(&r, 0.0, t_max)
        .map(|s| s.majorant_max() as f64 * s.length() as f64)
        .sum();
    let tau = [0, 1, 2].map(|c| {
        let channel = grid.channel(c).unwrap();
        integrate(
            |t| channel.density(r.at(t as f32)) as f64,
            0.0,
            t_max as f64,
            1e-9,
        )
        .value
    });
    for (name, l) in estimates(&grid, &r, t_max, tau_bar, 40_000, 7) {
        for c in 0..3 {
            check(
                &l[c],
                (-tau[c]).exp(),
                &format!("{name}, rgb grid channel {c}"),
            );
        }
    }
}

/// Invalid levels are errors; an empty segment transmits everything; the level is the grey
/// estimator's.
#[test]
fn series_construction_and_empty_segment() {
    for level in [0.0, 1.0, f32::NAN, -0.5] {
        assert!(ChromaticPowerSeriesCmf::new(level).is_err());
    }
    let e = ChromaticPowerSeriesCmf::from(PowerSeriesCmf::new(0.5).unwrap());
    assert_eq!(e.level(), 0.5);
    let m = Tinted::new(
        Homogeneous::unbounded(0.0, 1.0).unwrap(),
        ChromaticScale::new(Rgb::new(0.0, 0.5, 2.0), Rgb::ZERO).unwrap(),
    )
    .unwrap();
    let r = ray([0.0, 0.0, 0.0], [1.0, 0.0, 0.0]);
    let mut rng = Pcg64Mcg::new(8);
    assert_eq!(e.transmittance(&m, &r, 0.0, &mut rng), Rgb::ONE);
    // An infinite constant piece: closed form per channel.
    assert_eq!(
        e.transmittance(&m, &r, f32::INFINITY, &mut rng),
        Rgb::new(1.0, 0.0, 0.0)
    );
    let cumulative = ChromaticPowerSeriesCumulative;
    assert_eq!(cumulative.transmittance(&m, &r, 0.0, &mut rng), Rgb::ONE);
    assert_eq!(
        cumulative.transmittance(&m, &r, f32::INFINITY, &mut rng),
        Rgb::new(1.0, 0.0, 0.0)
    );
}

/// The grey view of one channel of a tinted grid with a majorant pyramid gives the coarse
/// pieces (`majorants_with`, `single_majorant_with` forwarded through `Tinted` and
/// `ChannelView`): one piece at `COARSEST`, the grey grid's pieces scaled per channel at
/// every coarseness; the same through an `RgbGrid`'s envelope.
#[test]
fn channel_view_forwards_coarseness() {
    let grey = Grid::new(
        [16, 16, 16],
        (0..4096)
            .map(|i| (i % 16) as f32 * 0.1 + ((i / 16) % 16) as f32 * 0.02)
            .collect(),
        Aabb::UNIT,
        DensityScale::new(0.0, 1.0).unwrap(),
    )
    .unwrap()
    .with_majorant_resolution([8, 8, 8])
    .unwrap();
    let scale = ChromaticScale::new(Rgb::ZERO, Rgb::new(0.5, 2.0, 8.0)).unwrap();
    let medium = Tinted::new(grey.clone(), scale).unwrap();
    let r = ray([-0.5, 0.31, 0.42], [1.0, 0.1, 0.05]);
    for c in 0..3 {
        let view = ChannelView::new(&medium, c).unwrap();
        let finest = view
            .majorants_with(&r, 0.0, 3.0, Coarseness::FINEST)
            .count();
        let coarsest: Vec<_> = view
            .majorants_with(&r, 0.0, 3.0, Coarseness::COARSEST)
            .collect();
        assert!(finest > 4, "{finest} fine pieces");
        assert_eq!(coarsest.len(), 1, "{coarsest:?}");
        for coarseness in [Coarseness::BALANCED, Coarseness::COARSEST] {
            let expected: Vec<_> = grey
                .majorants_with(&r, 0.0, 3.0, coarseness)
                .map(|s| {
                    let mut s = s;
                    s.majorant = scale.mu_t_at(s.majorant)[c];
                    s.minorant = scale.mu_t_at(s.minorant)[c];
                    s
                })
                .collect();
            let got: Vec<_> = view.majorants_with(&r, 0.0, 3.0, coarseness).collect();
            assert_eq!(got, expected, "channel {c}");
            let single = view.single_majorant_with(&r, 0.0, 3.0, coarseness);
            if let Some(single) = single {
                assert_eq!(single.into_iter().collect::<Vec<_>>(), got);
            }
        }
        assert!(
            view.majorants_with(&r, 0.0, 3.0, Coarseness::BALANCED)
                .count()
                < finest
        );
    }
    // An RgbGrid's envelope pyramid, through the chromatic trait and a view.
    let voxels: Vec<f32> = (0..3 * 4096)
        .map(|i| ((i / 3) % 16) as f32 * [0.05, 0.5, 0.2][i % 3])
        .collect();
    let rgb = RgbGrid::new([16, 16, 16], &voxels, Aabb::UNIT, scale).unwrap();
    let coarse: Vec<ChromaticSegment<Rgb>> = rgb
        .majorants_with(&r, 0.0, 3.0, Coarseness::COARSEST)
        .collect();
    assert_eq!(coarse.len(), 1);
    assert!(rgb.majorants(&r, 0.0, 3.0).count() > 1);
    let view = ChannelView::new(&rgb, 2).unwrap();
    assert_eq!(
        view.majorants_with(&r, 0.0, 3.0, Coarseness::COARSEST)
            .collect::<Vec<_>>(),
        vec![coarse[0].channel(2)]
    );
}

/// Four sampled wavelengths (`Spectrum4`) under a 2x majorant: both series per lane against
/// `exp(-0.5 mu_c)`.
#[test]
fn series_spectrum4_per_channel() {
    let mu = [0.1f64, 0.5, 2.0, 8.0];
    let scale =
        ChromaticScale::new(Spectrum4::ZERO, Spectrum4::from_array(mu.map(|m| m as f32))).unwrap();
    let medium = Tinted::new(
        ScaledMajorant::new(Homogeneous::bounded(0.0, 1.0, Aabb::UNIT).unwrap(), 2.0).unwrap(),
        scale,
    )
    .unwrap();
    let (r, t_max) = (ray([0.5, 0.5, -1.0], [0.0, 0.0, 1.0]), 1.5);
    let mut rng = Pcg64Mcg::new(9);
    let mut cmf = [MeanVariance::default(); 4];
    let mut cumulative = [MeanVariance::default(); 4];
    for _ in 0..20_000 {
        let a: Spectrum4 =
            ChromaticPowerSeriesCmf::default().transmittance(&medium, &r, t_max, &mut rng);
        let b: Spectrum4 =
            ChromaticPowerSeriesCumulative.transmittance(&medium, &r, t_max, &mut rng);
        for c in 0..4 {
            assert!(a[c] >= 0.0 && b[c] >= 0.0 && a.is_finite() && b.is_finite());
            cmf[c].push(a[c] as f64);
            cumulative[c].push(b[c] as f64);
        }
    }
    for c in 0..4 {
        let exact = (-0.5 * mu[c]).exp();
        check(&cmf[c], exact, &format!("cmf, lane {c}"));
        check(&cumulative[c], exact, &format!("cumulative, lane {c}"));
    }
}
