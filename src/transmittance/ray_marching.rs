use super::TransmittanceEstimator;
use super::pieces::{MAX_COMB, Pieces, SATURATED};
use crate::Ray;
use crate::medium::Medium;
use crate::random::uniform;
use rand::Rng;
use std::fmt;

/// How [`RayMarching`] spaces its steps over the varying pieces of a ray.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Steps {
    /// This many steps per ray, whatever its length.
    Count(u32),
    /// Steps of at most this length: `ceil(L / dt)` of them over a length `L` (at most
    /// `2^20`; longer rays get longer steps).
    Length(f32),
}

/// Ray marching, the *biased* baseline: sum `mu_t` at equidistant points and exponentiate,
///
/// ```text
/// T ~ exp(-tau_const - h Sum_{j=0}^{n-1} mu_t(x(s_j))),   s_j = (j + u) h,   h = L / n
/// ```
///
/// over the concatenated varying pieces of length `L` (constant pieces are exact), with
/// `u = 1/2` (fixed steps: the midpoint rule) or `u` uniform (jittered steps). `n` lookups,
/// deterministic cost.
///
/// The bias is real and its sign is known:
/// - *jittered*: the exponent is an unbiased estimate `X` of `tau`, so by Jensen's inequality
///   `E[exp(-X)] >= exp(-tau)`: `T` is overestimated, by about `T Var(X) / 2`, which shrinks
///   with the steps (faster than `1/n` on smooth media, as `1/n` where `mu_t` jumps);
/// - *fixed* (midpoint): deterministic; the error of the exponent is the midpoint rule's,
///   `-h^2/24 Int mu_t'' ds + O(h^4)` on smooth media (`T` too high where `mu_t` is convex),
///   and `O(h)` at jumps of `mu_t` that the grid does not resolve.
///
/// `tests/modern_transmittance.rs` measures both. Use it where bias is acceptable and a
/// fixed cost matters (previews); [`super::UnbiasedRayMarching`] removes the bias for about
/// a third more lookups.
///
/// ```
/// use glam::Vec3;
/// use volumetrics::medium::{DensityScale, Procedural};
/// use volumetrics::transmittance::{RayMarching, Steps, TransmittanceEstimator};
/// use volumetrics::{Aabb, Ray};
///
/// // mu_t = 3 x^2 on [0, 1]: tau = 1; the midpoint rule with n steps gives 1 - 1/(4 n^2).
/// let quadratic =
///     Procedural::new(|p: Vec3| p.x * p.x, Aabb::UNIT, 1.0, DensityScale::new(0.0, 3.0).unwrap())
///         .unwrap();
/// let ray = Ray::new(Vec3::new(-1.0, 0.5, 0.5), Vec3::X).unwrap();
/// let marcher = RayMarching::new(Steps::Count(4), false).unwrap();
/// let mut rng = rand_pcg::Pcg64Mcg::new(0);
/// let t = marcher.transmittance(&quadratic, &ray, 3.0, &mut rng);
/// assert!((t - (-(1.0f32 - 1.0 / 64.0)).exp()).abs() < 1e-6);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RayMarching {
    steps: Steps,
    jittered: bool,
}

/// Why a [`RayMarching`] could not be built.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RayMarchingError {
    /// A step count of `0` or above `2^20`.
    InvalidCount,
    /// A step length that is not finite and positive.
    InvalidLength,
}

impl fmt::Display for RayMarchingError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RayMarchingError::InvalidCount => {
                write!(f, "ray-marching step count must lie in 1..={MAX_COMB}")
            }
            RayMarchingError::InvalidLength => {
                f.write_str("ray-marching step length must be finite and > 0")
            }
        }
    }
}

impl std::error::Error for RayMarchingError {}

impl RayMarching {
    /// Ray marching with the given steps, jittered (one uniform offset per ray) or fixed
    /// (midpoints).
    pub fn new(steps: Steps, jittered: bool) -> Result<Self, RayMarchingError> {
        match steps {
            Steps::Count(n) if !(1..=MAX_COMB).contains(&n) => Err(RayMarchingError::InvalidCount),
            Steps::Length(dt) if !(dt.is_finite() && dt > 0.0) => {
                Err(RayMarchingError::InvalidLength)
            }
            _ => Ok(Self { steps, jittered }),
        }
    }

    /// The step rule.
    pub fn steps(&self) -> Steps {
        self.steps
    }

    /// Whether the comb is jittered.
    pub fn jittered(&self) -> bool {
        self.jittered
    }

    /// The number of steps over a sampled length `length`.
    fn count(&self, length: f64) -> u32 {
        match self.steps {
            Steps::Count(n) => n,
            Steps::Length(dt) => (length / dt as f64).ceil().clamp(1.0, MAX_COMB as f64) as u32,
        }
    }
}

impl<M: Medium + ?Sized> TransmittanceEstimator<M> for RayMarching {
    fn transmittance<R: Rng + ?Sized>(
        &self,
        medium: &M,
        ray: &Ray,
        t_max: f32,
        rng: &mut R,
    ) -> f32 {
        let pieces = Pieces::collect(medium, ray, t_max, crate::medium::Coarseness::COARSEST);
        if let Some(t) = pieces.closed_form() {
            return t;
        }
        let offset = if self.jittered {
            uniform(rng) as f64
        } else {
            0.5
        };
        let steps = self.count(pieces.varying_length());
        // Stopped where exp(-tau) is 0 whatever the rest of the comb (the same estimate).
        let tau = pieces.march_until(medium, steps, offset, SATURATED);
        (pieces.constant_transmittance() * (-tau).exp()) as f32
    }
}
