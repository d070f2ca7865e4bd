use super::debiased_ray_marching::{DebiasedRayMarchingError, uniform53};
use super::pieces::{MAX_COMB, Pieces, SATURATED};
use super::{TransmittanceEstimator, chance};
use crate::Ray;
use crate::medium::Medium;
use rand::Rng;

/// Shadow-ray marching with a randomised correction, the variant of debiased ray marching
/// that Blender Cycles describes for shadow rays: a step count from the pieces' majorant -
/// minorant range and length, capped, and a power-series correction of `exp(-X)` whose
/// order follows a geometric distribution.
///
/// With `X_0, X_1, ...` independent jittered ray marches of the varying pieces, each with
/// `N = clamp(ceil(tau_range), 1, cap)` points, `tau_range = Int (mu_bar - mu_min) ds` over
/// the varying pieces, and an order `K` with `P(K >= k) = q^k`,
///
/// ```text
/// T = exp(-tau_const) exp(-X_0) exp(X_0 - tau_v) = exp(-tau_const) exp(-X_0) Sum_k (X_0 - tau_v)^k / k!
/// T ~ exp(-tau_const) exp(-X_0) Sum_{k=0}^{K} prod_{j=1}^{k} (X_0 - X_j) / (k! q^k)
/// ```
///
/// Given `X_0`, `E[prod_j (X_0 - X_j)] = (X_0 - tau_v)^k` (each `X_j` unbiased and
/// independent), and the factorial makes the series converge absolutely for any bounded
/// `mu_t`: **unbiased** for every step count (the cap costs variance, never bias), every
/// `q` in `(0, 1)` and every medium with bounded `mu_t`, whether or not the declared majorant
/// bounds it (the majorant only chooses `N`). This is Kettunen et al.'s (2021) expansion with
/// a single pivot and a geometric order, without their elementary-mean averaging over pivots
/// ([`super::UnbiasedRayMarching`]).
///
/// **Cost**: `N (1 + E[K]) = N / (1 - q)` lookups on average (`2 N` at the default
/// `q = 1/2`); `N` grows with the range and saturates at the cap ([`Self::DEFAULT_CAP`],
/// 128), so very thick, very varying media are answered at a fixed cost with a larger
/// variance. The constants are the crate's (the issue's description of Cycles' scheme; its
/// own constants were not checked against its source). Estimates can be negative or above
/// `1`; do not clamp. On constant extinction every `X_j` is the same and the estimate is
/// `exp(-tau)` for every seed.
///
/// ```
/// use glam::Vec3;
/// use volumetrics::medium::{DensityScale, Procedural};
/// use volumetrics::transmittance::{ShadowRayMarching, TransmittanceEstimator};
/// use volumetrics::{Aabb, Ray};
///
/// let ramp = Procedural::new(|p: Vec3| p.x, Aabb::UNIT, 1.0, DensityScale::new(0.0, 2.0).unwrap())
///     .unwrap();
/// let ray = Ray::new(Vec3::new(-1.0, 0.5, 0.5), Vec3::X).unwrap();
/// let estimator = ShadowRayMarching::default();
/// let mut rng = rand_pcg::Pcg64Mcg::new(5);
/// let n = 20_000;
/// let mean = (0..n).map(|_| estimator.transmittance(&ramp, &ray, 3.0, &mut rng)).sum::<f32>()
///     / n as f32;
/// assert!((mean - (-1.0f32).exp()).abs() < 0.01); // tau = 1
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShadowRayMarching {
    cap: u32,
    continuation: f64,
}

impl ShadowRayMarching {
    /// The default cap on the steps per march.
    pub const DEFAULT_CAP: u32 = 128;
    /// The default continuation probability `q` of the correction order.
    pub const DEFAULT_CONTINUATION: f64 = 0.5;

    /// At most `cap` steps per march (in `1..=2^20`), correction order continuing with
    /// probability `continuation` in `(0, 1)`.
    pub fn new(cap: u32, continuation: f64) -> Result<Self, DebiasedRayMarchingError> {
        if !(1..=MAX_COMB).contains(&cap) {
            return Err(DebiasedRayMarchingError::InvalidSteps);
        }
        if !(continuation > 0.0 && continuation < 1.0) {
            return Err(DebiasedRayMarchingError::InvalidContinuation);
        }
        Ok(Self { cap, continuation })
    }

    /// The steps per march for a range optical depth `tau_range`: `clamp(ceil(tau_range), 1,
    /// cap)`.
    ///
    /// ```
    /// use volumetrics::transmittance::ShadowRayMarching;
    /// let e = ShadowRayMarching::default();
    /// assert_eq!((e.steps(0.0), e.steps(2.5), e.steps(1e4)), (1, 3, 128));
    /// ```
    pub fn steps(&self, tau_range: f64) -> u32 {
        let n = tau_range.max(0.0).ceil();
        if n.is_nan() {
            return self.cap;
        }
        n.clamp(1.0, self.cap as f64) as u32
    }

    /// Mean lookups per estimate at `N` steps per march: `N / (1 - q)`.
    pub fn mean_lookups(&self, steps: u32) -> f64 {
        steps as f64 / (1.0 - chance::probability(self.continuation))
    }
}

impl Default for ShadowRayMarching {
    /// Cap [`Self::DEFAULT_CAP`], `q =` [`Self::DEFAULT_CONTINUATION`].
    fn default() -> Self {
        Self {
            cap: Self::DEFAULT_CAP,
            continuation: Self::DEFAULT_CONTINUATION,
        }
    }
}

impl<M: Medium + ?Sized> TransmittanceEstimator<M> for ShadowRayMarching {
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
        let constant = pieces.constant_transmittance();
        let range = pieces.varying_depth_of(|s| s.majorant - s.minorant.max(0.0));
        let n = self.steps(range);
        let q = chance::probability(self.continuation);
        // Stopped where exp(-x0) is 0 whatever the rest of the comb: the estimate is 0 then
        // (the later combs enter only through differences, and are marched in full).
        let x0 = pieces.march_until(medium, n, uniform53(rng), SATURATED);
        let zeroth = (-x0).exp();
        if zeroth == 0.0 {
            return 0.0;
        }
        let (mut term, mut sum) = (1.0f64, 1.0f64);
        let mut k = 1u32;
        while chance::happens(self.continuation, rng) {
            let xk = pieces.march(medium, n, uniform53(rng));
            term *= (x0 - xk) / (k as f64 * q);
            sum += term;
            k += 1;
        }
        (constant * zeroth * sum) as f32
    }
}
