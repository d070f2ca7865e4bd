//! Media shared by the colour tests.
#![allow(dead_code)]

use glam::Vec3;
use volumetrics::colour::{ChromaticScale, Rgb, Tinted};
use volumetrics::medium::{DensityScale, Grid, Procedural};
use volumetrics::stats::integrate;
use volumetrics::{Aabb, Ray};

/// The per-channel-scale grid case: a 4^3 density grid in the unit box (densities `0 ..= 3`,
/// 2^3 majorant cells), tinted with `sigma_a = 0.3 sigma`, `sigma_s = 0.7 sigma`, an oblique
/// ray through it, and the density's optical depth `tau_d` along it by adaptive quadrature
/// of the trilinear field (independent of every estimator): `T_c = exp(-sigma_c tau_d)`.
pub struct GridCase {
    /// The grey density grid (unit scale: its `mu_t` is the density).
    pub grey: Grid,
    /// The tinted medium.
    pub medium: Tinted<Grid, Rgb>,
    /// The ray, and the end of the segment.
    pub ray: Ray,
    /// The end of the segment.
    pub t_max: f32,
    /// `Int d(x(t)) dt` over `[0, t_max]`.
    pub tau_d: f64,
}

/// The case for per-channel cross-sections `sigma`.
pub fn grid_case(sigma: Rgb) -> GridCase {
    let grey = Grid::new(
        [4, 4, 4],
        (0..64).map(|i| ((i * 37) % 11) as f32 * 0.3).collect(),
        Aabb::UNIT,
        DensityScale::new(0.0, 1.0).unwrap(),
    )
    .unwrap()
    .with_majorant_resolution([2, 2, 2])
    .unwrap();
    let medium = Tinted::with_max_density(
        grey.clone(),
        ChromaticScale::new(sigma * 0.3, sigma * 0.7).unwrap(),
        3.0,
    )
    .unwrap();
    let ray = Ray::new(Vec3::new(-0.3, 0.2, 0.35), Vec3::new(1.0, 0.3, 0.2)).unwrap();
    let t_max = 2.0;
    let tau_d = integrate(
        |t| grey.density(ray.at(t as f32)) as f64,
        0.0,
        t_max as f64,
        1e-9,
    )
    .value;
    GridCase {
        grey,
        medium,
        ray,
        t_max,
        tau_d,
    }
}

/// The density `d(x) = x` of [`tinted_ramp`].
pub type Ramp = Procedural<fn(Vec3) -> f32>;

/// A ramp `d(x) = x` across the unit box with extinction `sigma_t` per unit density (pure
/// scattering): along x through the box, `tau_c = sigma_t_c / 2`.
pub fn tinted_ramp(sigma_t: Rgb) -> Tinted<Ramp, Rgb> {
    let ramp = Procedural::new(
        (|p: Vec3| p.x) as fn(Vec3) -> f32,
        Aabb::UNIT,
        1.0,
        DensityScale::new(0.0, 1.0).unwrap(),
    )
    .unwrap();
    Tinted::new(ramp, ChromaticScale::new(Rgb::ZERO, sigma_t).unwrap()).unwrap()
}
