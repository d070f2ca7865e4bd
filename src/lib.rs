//! # volumetrics
//!
//! Monte Carlo estimators for light transport in participating media (fog, smoke, clouds,
//! skin, water), as pieces a renderer composes into its own integrator.
//!
//! ## The physics
//!
//! Along a ray `x(t) = o + t d`, radiance is lost to absorption `mu_a` and out-scattering
//! `mu_s` and gained from emission `mu_a Le` and in-scattering `mu_s Ls`: the radiative
//! transfer equation, and its integral form, the volume rendering equation,
//!
//! ```text
//! dL/dt = -mu_t L + mu_a Le + mu_s Ls,                 mu_t = mu_a + mu_s
//! L(x, w) = Int_0^z T(x, y) [mu_a(y) Le(y, w) + mu_s(y) Ls(y, w)] dy + T(x, z) Lo(z, w)
//! T(x, y) = exp(-tau(x, y)),   tau(x, y) = Int_x^y mu_t(s) ds
//! Ls(y, w) = Int_S2 f_p(w, w') L(y, w') dw'
//! ```
//!
//! Monte Carlo estimates it with `<F> = 1/N sum f(x_i) / p(x_i)`, from two building blocks:
//! *distance sampling* (draw `y` with pdf close to `mu_t T`, or pass to the surface with
//! probability close to `T(x, z)`) and *transmittance estimation*.
//!
//! ## Which type computes which term
//!
//! | term | computed by |
//! |---|---|
//! | `mu_a`, `mu_s`, `Le` at a point | [`Medium::coefficients`], [`Medium::emission`] ([`medium`]) |
//! | bounds of `mu_t` along a ray | [`Medium::majorants`] -> [`MajorantSegment`] |
//! | `tau` and its inverse in closed form | [`medium::OpticalDepth`] |
//! | `T(x, y)` | [`transmittance::TransmittanceEstimator`] ([`transmittance`]) |
//! | `y ~ mu_t T`, escape `~ T(x, z)` | [`distance::DistanceSampler`] -> [`distance::FreeFlight`] |
//! | `f_p(w, w')` and sampling it | [`phase::PhaseFunction`] ([`phase`]) |
//! | `t ~ 1 / r^2` toward a point light (equiangular) | [`distance::Equiangular`] |
//! | single scattering `Int T mu_s Ls` from a point light, by MIS | [`distance::SingleScattering`], [`distance::PointLight`], [`distance::mis_weights`] |
//! | the null-collision walk they share | [`track`] |
//! | colour: `mu_a_c`, `mu_s_c` per channel (RGB, 4 wavelengths), `T_c` from one walk (ratio, residual ratio, next-flight ratio) or one table of pieces (power series, CMF and cumulative), spectral tracking, spectral MIS | [`colour`] |
//! | proof: moments, z-, chi-square and KS tests | [`stats`] |
//! | media with exact `tau` to test against | [`canonical`] |
//! | cost in lookups | [`counting::Counting`] |
//! | estimators side by side: bias, variance, cost, efficiency | [`experiment`] |
//! | the standard grids of the charts and benches | [`scenes`] |
//! | a medium placed by a matrix; an emission field on any medium | [`medium::Transformed`], [`medium::Emissive`] |
//! | a renderer's loop: run-time estimator choice, one path vertex, NEE, seeding, camera, sun and sky | [`integrator`] (an optional layer above the traits) |
//! | a majorant that fails to bound, caught at run time | [`checks`] (feature `debug-checks`) |
//! | media without a trustworthy majorant: a learned bound, a guessed one | [`transmittance::ProgressiveNullTracking`], [`medium::StochasticMajorant`] (`docs/unknown-majorant.md`) |
//! | clouds from NanoVDB files (pbrt-v4, Blender) | `medium::NanoVdbFile` (feature `nanovdb`, `docs/nanovdb.md`) |
//! | production-size, mostly empty clouds: `8^3` bricks only where the medium is | [`medium::SparseGrid`] (`docs/sparse.md`), [`scenes::cumulus_sparse`] |
//!
//! Further reading in the repository: `docs/theory.md` (the equations to the code),
//! `docs/estimators.md` (every estimator: formula, cost, use, failure, paper),
//! `docs/integration.md` (where each piece goes in a renderer's integrator),
//! `docs/phase.md` (every phase function, plotted and measured), `docs/stability.md`,
//! `docs/efficiency.md`, `docs/performance.md`, `docs/light-sampling.md` (measured charts and
//! numbers), `docs/sparse.md` (the sparse grid's layout and why),
//! `docs/unknown-majorant.md` (estimators under majorants that do not bound).
//!
//! ## Example
//!
//! ```
//! use glam::Vec3;
//! use volumetrics::medium::Homogeneous;
//! use volumetrics::transmittance::{Analytic, RatioTracking, TransmittanceEstimator};
//! use volumetrics::{Aabb, Ray};
//!
//! let medium = Homogeneous::bounded(0.5, 1.5, Aabb::UNIT).unwrap();
//! let ray = Ray::new(Vec3::new(0.5, 0.5, -1.0), Vec3::Z).unwrap();
//! let mut rng = rand_pcg::Pcg64Mcg::new(42);
//! let exact = Analytic.transmittance(&medium, &ray, 3.0, &mut rng);
//! let n = 10_000;
//! let ratio: f32 = (0..n)
//!     .map(|_| RatioTracking::default().transmittance(&medium, &ray, 3.0, &mut rng))
//!     .sum::<f32>() / n as f32;
//! assert!((exact - (-2.0f32).exp()).abs() < 1e-6);
//! assert!((ratio - exact).abs() < 0.02);
//! ```

// One module holds `unsafe` (value-only SSE2 intrinsics; its docs prove it sound and give
// the benchmark that pays for it): `medium::grid::sse2`. Everywhere else it is an error.
#![deny(unsafe_code)]
#![deny(missing_docs)]

mod aabb;
pub mod canonical;
pub mod checks;
pub mod colour;
pub mod counting;
pub mod distance;
pub mod experiment;
pub mod integrator;
pub mod medium;
pub mod phase;
pub mod random;
mod ray;
pub mod scenes;
pub mod stats;
pub mod track;
pub mod transmittance;

pub use aabb::{Aabb, AabbError};
pub use medium::{Coefficients, MajorantSegment, Medium};
pub use ray::{Ray, RayError};

/// The `rand` the estimators' `R: Rng` parameters come from, re-exported so that a renderer
/// names the same version (`volumetrics::rand::Rng`).
pub use rand;
/// The generators of the crate's docs and tests (`rand_pcg::Pcg64Mcg`); seed them per pixel
/// or per path with [`integrator::path_rng`], not by index (`Pcg64Mcg::new(2k)` and
/// `new(2k + 1)` are the same stream).
pub use rand_pcg;

#[doc = include_str!("../README.md")]
#[cfg(doctest)]
pub struct ReadmeDoctests;

#[doc = include_str!("../docs/integration.md")]
#[cfg(doctest)]
pub struct IntegrationGuideDoctests;
