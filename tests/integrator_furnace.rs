//! The furnace: a medium that absorbs nothing, under a uniform white sky, returns the sky's
//! radiance exactly, whatever it scatters with. For every phase function of the catalogue
//! (`benches/common/phase_catalogue.rs`, the list the phase bench and chart use, so a phase
//! function added there is tested here), every free-flight sampler, and a homogeneous box and
//! a grid cloud.
//!
//! Ground truth: `L = L_sky = 1` (energy conservation). Samplers with weight `1` and exactly
//! sampled phase functions (`pdf == value`) return `1` on every path, up to f32 rounding of
//! `value / pdf`; others must agree in the mean within 4 standard errors.

#[path = "../benches/common/phase_catalogue.rs"]
mod phase_catalogue;

use glam::Vec3;
use phase_catalogue::{Entry, Visit, for_each_phase};
use volumetrics::integrator::{FreeFlightChoice, PathTracer, Sky, TransmittanceChoice, path_rng};
use volumetrics::medium::{DensityScale, Homogeneous};
use volumetrics::phase::{Isotropic, PhaseFunction};
use volumetrics::stats::MeanVariance;
use volumetrics::{Aabb, Medium, Ray, scenes};

const PATHS: usize = 2_000;

/// Camera rays into the unit box from several sides (`t` spreads them over the box).
fn rays() -> Vec<Ray> {
    (0..8)
        .map(|k| {
            let a = k as f32 * 0.785;
            let origin = Vec3::new(
                0.5 + 2.0 * a.cos(),
                0.5 + 0.3 * a.sin(),
                0.5 + 2.0 * a.sin(),
            );
            let target = Vec3::new(0.45 + 0.02 * k as f32, 0.5, 0.5);
            let ray = Ray::new(origin, target - origin).unwrap();
            assert!(
                Aabb::UNIT.clip(&ray, 0.0, f32::INFINITY).is_some(),
                "every ray meets the box"
            );
            ray
        })
        .collect()
}

/// The furnace radiance over `PATHS` paths: (mean, standard error, largest |L - 1|).
fn furnace<M: Medium, P: PhaseFunction>(
    medium: &M,
    sampler: FreeFlightChoice,
    phase: &P,
) -> (f64, f64, f64) {
    let tracer = PathTracer::new(medium, sampler, TransmittanceChoice::default(), phase)
        .with_sky(Sky::constant(1.0).unwrap())
        .with_max_depth(u32::MAX);
    let rays = rays();
    let mut mv = MeanVariance::new();
    let mut worst = 0.0f64;
    let mut rng = path_rng(15, 0, 0);
    for i in 0..PATHS {
        let l = f64::from(tracer.radiance(&rays[i % rays.len()], &mut rng));
        worst = worst.max((l - 1.0).abs());
        mv.push(l);
    }
    (mv.mean(), mv.standard_error(), worst)
}

struct Furnace<'a, M> {
    name: &'a str,
    medium: &'a M,
    checked: usize,
}

impl<M: Medium> Visit for Furnace<'_, M> {
    fn visit<P: PhaseFunction>(&mut self, entry: Entry<'_>, phase: &P) {
        for name in FreeFlightChoice::NAMES {
            let sampler: FreeFlightChoice = name.parse().unwrap();
            let (mean, se, worst) = furnace(self.medium, sampler, phase);
            let label = format!("{} / {} / {name}", self.name, entry.name);
            if entry.sampling.starts_with("exact") {
                assert!(
                    worst <= 1e-5,
                    "{label}: a path returned {} (off by {worst})",
                    1.0 + worst
                );
            }
            assert!(
                (mean - 1.0).abs() <= 4.0 * se + 1e-6,
                "{label}: furnace mean {mean} +- {se}, expected 1"
            );
            self.checked += 1;
        }
    }
}

fn run<M: Medium>(name: &str, medium: &M) {
    // The test means something only if paths scatter: with no scattering allowed, the sky
    // seen through the medium is its transmittance, well below 1.
    let unscattered = PathTracer::new(
        medium,
        FreeFlightChoice::default(),
        TransmittanceChoice::default(),
        Isotropic,
    )
    .with_sky(Sky::constant(1.0).unwrap())
    .with_max_depth(0);
    let mut rng = path_rng(16, 0, 0);
    let rays = rays();
    let n = 100 * rays.len();
    let seen = (0..n)
        .map(|i| unscattered.radiance(&rays[i % rays.len()], &mut rng))
        .sum::<f32>()
        / n as f32;
    assert!(
        seen < 0.8,
        "{name}: the rays barely meet the medium (mean {seen})"
    );
    let mut visitor = Furnace {
        name,
        medium,
        checked: 0,
    };
    for_each_phase(&mut visitor);
    assert!(visitor.checked >= 2 * FreeFlightChoice::NAMES.len());
}

#[test]
fn homogeneous_box_returns_the_sky() {
    // tau = 5 across the box: tens of scatterings per path.
    run(
        "homogeneous",
        &Homogeneous::bounded(0.0, 5.0, Aabb::UNIT).unwrap(),
    );
}

#[test]
fn grid_cloud_returns_the_sky() {
    // The smooth cloud with albedo 1 and a peak extinction of 20, under its 16^3 majorants.
    let cloud = scenes::smooth_cloud(24)
        .with_scale(DensityScale::new(0.0, 20.0).unwrap())
        .unwrap();
    run("grid cloud", &cloud);
}

#[test]
fn grid_cloud_returns_the_sky_under_one_global_majorant() {
    let cloud = scenes::smooth_cloud(24)
        .with_scale(DensityScale::new(0.0, 20.0).unwrap())
        .unwrap()
        .with_majorant_resolution([1, 1, 1])
        .unwrap();
    run("grid cloud, global majorant", &cloud);
}
