use super::pieces::{MAX_COMB, Pieces, SATURATED};
use super::{TransmittanceEstimator, chance};
use crate::Ray;
use crate::medium::Medium;
use rand::Rng;
use std::fmt;

/// Debiased ray marching (Misso, Li, Burley, Teece, Jarosz 2022, "Unbiased and consistent
/// rendering using biased estimators"): the telescoping sum of a consistent sequence of
/// biased ray-marching estimates with a randomly truncated number of levels.
///
/// Level `k` is jittered ray marching of the varying pieces with `N_k = N_0 2^k` points,
/// `I_k = exp(-X_k)`, `X_k = h_k Sum_j mu_t(x(s_j))`, `h_k = L / N_k`. `E[I_k] -> T` as
/// `k -> inf` (the comb's Riemann sum converges to `tau` for Riemann-integrable `mu_t` and
/// `exp(-x) <= 1` on `x >= 0`: dominated convergence), so with a level count `K` drawn with
/// `P(K >= k) = p^k`,
///
/// ```text
/// T ~ exp(-tau_const) [ I_0 + Sum_{k=1}^{K} (I_k - I_{k-1}) / P(K >= k) ]
/// E[...] = exp(-tau_const) lim_k E[I_k] = T
/// ```
///
/// The levels are *coupled* (Misso et al.'s requirement for a low variance): level `k + 1`'s
/// comb contains level `k`'s (offsets `o_k = frac(2^k u)` with one uniform `u`, each marginally
/// uniform, so each `X_k` alone is an unbiased jittered march), so `I_k - I_{k-1}` is small
/// and the finest level's `N_0 2^K` lookups pay for every level.
///
/// **Cost**: `E[N_0 2^K] = N_0 (1 - p) / (1 - 2 p)` lookups, finite for `p < 1/2`
/// (`2 N_0` at the default `p = 1/3`); fewer on thick media, where a comb stops once its
/// partial sum makes every level it enters exactly `exp(-X_k) = 0` in f64 (at `750 2^w`
/// for a comb of weight `2^-w` in the deepest level drawn): the same estimate, at about
/// `750 2^w / (mu_t h)` lookups per comb. **Variance**: finite when `Var(I_k - I_{k-1}) / p^k`
/// is summable; a jittered comb's variance falls as `h^2 ~ 4^-k` where `mu_t` jumps and faster
/// on smooth media, so `p > 1/4` suffices everywhere. **Unbiased** on every medium whose
/// `mu_t` is Riemann-integrable along the ray (any medium of the crate) up to the comb's cap:
/// the level count stops at `K_max = floor(log2(2^20 / N_0))`, which drops the levels beyond
/// with probability `p^(K_max + 1)` (`< 3^-14` at the defaults for `N_0 <= 64`), a bias
/// below `T p^(K_max+1)` in magnitude. Estimates can be negative or exceed `1` (the
/// corrections are signed); do not clamp.
///
/// `N_0` defaults to half the power-series CMF estimator's expected lookups at the midpoint
/// control depth `tau_c = Int (mu_min + mu_bar) / 2` over the varying pieces,
/// `N_0 = ceil(N_CMF(tau_c) / 2)` (see [`super::UnbiasedRayMarching::lookups_per_estimate`]),
/// so the mean cost is about `N_CMF`. Constant pieces are exact; on constant extinction every
/// level is the same number and the estimate is `exp(-tau)` (zero variance).
///
/// ```
/// use glam::Vec3;
/// use volumetrics::medium::{DensityScale, Procedural};
/// use volumetrics::transmittance::{DebiasedRayMarching, TransmittanceEstimator};
/// use volumetrics::{Aabb, Ray};
///
/// let ramp = Procedural::new(|p: Vec3| p.x, Aabb::UNIT, 1.0, DensityScale::new(0.0, 2.0).unwrap())
///     .unwrap();
/// let ray = Ray::new(Vec3::new(-1.0, 0.5, 0.5), Vec3::X).unwrap();
/// let estimator = DebiasedRayMarching::default();
/// let mut rng = rand_pcg::Pcg64Mcg::new(3);
/// let n = 20_000;
/// let mean = (0..n).map(|_| estimator.transmittance(&ramp, &ray, 3.0, &mut rng)).sum::<f32>()
///     / n as f32;
/// assert!((mean - (-1.0f32).exp()).abs() < 0.01); // tau = 1
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DebiasedRayMarching {
    base: Option<u32>,
    continuation: f64,
}

/// Why a [`DebiasedRayMarching`] or [`super::ShadowRayMarching`] could not be built.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DebiasedRayMarchingError {
    /// A step count of `0` or above `2^20`.
    InvalidSteps,
    /// A continuation probability outside the allowed interval (`(0, 1/2)` for the level
    /// count of [`DebiasedRayMarching`], `(0, 1)` for the order of
    /// [`super::ShadowRayMarching`]).
    InvalidContinuation,
}

impl fmt::Display for DebiasedRayMarchingError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            DebiasedRayMarchingError::InvalidSteps => {
                write!(f, "ray-marching step count must lie in 1..={MAX_COMB}")
            }
            DebiasedRayMarchingError::InvalidContinuation => {
                f.write_str("continuation probability out of range")
            }
        }
    }
}

impl std::error::Error for DebiasedRayMarchingError {}

impl DebiasedRayMarching {
    /// The default continuation probability `p = 1/3` of the level count: mean cost
    /// `2 N_0`, finite variance on every medium (`1/4 < p < 1/2`).
    pub const DEFAULT_CONTINUATION: f64 = 1.0 / 3.0;

    /// `N_0` base steps (`None`: the rule above) and continuation `p` in `(0, 1/2)` (finite
    /// expected cost; choose `p > 1/4` for a finite variance where `mu_t` jumps).
    pub fn new(
        base_steps: Option<u32>,
        continuation: f64,
    ) -> Result<Self, DebiasedRayMarchingError> {
        if let Some(n) = base_steps
            && !(1..=MAX_COMB).contains(&n)
        {
            return Err(DebiasedRayMarchingError::InvalidSteps);
        }
        if !(continuation > 0.0 && continuation < 0.5) {
            return Err(DebiasedRayMarchingError::InvalidContinuation);
        }
        Ok(Self {
            base: base_steps,
            continuation,
        })
    }

    /// The continuation probability `p`.
    pub fn continuation(&self) -> f64 {
        self.continuation
    }

    /// The mean lookups per estimate for `N_0` base steps: `N_0 E[2^K]`, with the level
    /// count capped at `K_max = floor(log2(2^20 / N_0))`,
    /// `E[2^K] = Sum_{k < K_max} (1 - p) (2p)^k + (2p)^K_max`, which is `(1 - p) / (1 - 2p)`
    /// without the cap. (For `p >= 1/4` the cost's variance is infinite without the cap: its
    /// sample mean converges slowly.)
    pub fn mean_lookups(&self, base_steps: u32) -> f64 {
        let p = chance::probability(self.continuation);
        let k_max = (MAX_COMB / base_steps.clamp(1, MAX_COMB)).ilog2();
        let mut mean = 0.0;
        for k in 0..k_max {
            mean += (1.0 - p) * (2.0 * p).powi(k as i32);
        }
        mean += (2.0 * p).powi(k_max as i32);
        base_steps as f64 * mean
    }

    /// The default base step rule at control optical depth `tau_c`: `ceil(N_CMF / 2)`.
    ///
    /// ```
    /// use volumetrics::transmittance::DebiasedRayMarching;
    /// assert_eq!(DebiasedRayMarching::base_steps(1.0), 3); // N_CMF = 6
    /// ```
    pub fn base_steps(tau_c: f64) -> u32 {
        let tau = tau_c.max(0.0);
        let n_cmf = ((tau + 0.015) * (tau + 0.65) * (tau + 60.3)).cbrt().ceil();
        (n_cmf / 2.0).ceil().clamp(1.0, MAX_COMB as f64) as u32
    }
}

impl Default for DebiasedRayMarching {
    /// The base step rule and `p = 1/3`.
    fn default() -> Self {
        Self {
            base: None,
            continuation: Self::DEFAULT_CONTINUATION,
        }
    }
}

/// A uniform variate in `[0, 1)` with 53 random bits: the offsets `frac(2^k u)` of the finer
/// levels keep `53 - k` bits (a 24-bit variate would leave the deepest combs on a coarse
/// grid of offsets).
#[inline]
pub(crate) fn uniform53<R: Rng + ?Sized>(rng: &mut R) -> f64 {
    (rng.next_u64() >> 11) as f64 * (1.0 / 9_007_199_254_740_992.0)
}

/// The midpoint control optical depth `Int (mu_min + mu_bar) / 2` of the varying pieces.
pub(crate) fn midpoint_depth(pieces: &Pieces) -> f64 {
    pieces.varying_depth_of(|s| 0.5 * (s.minorant.max(0.0) + s.majorant))
}

impl<M: Medium + ?Sized> TransmittanceEstimator<M> for DebiasedRayMarching {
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
        let n0 = self
            .base
            .unwrap_or_else(|| DebiasedRayMarching::base_steps(midpoint_depth(&pieces)));
        debug_assert!((1..=MAX_COMB).contains(&n0));
        // The deepest level whose comb fits the cap.
        let k_max = (MAX_COMB / n0).ilog2();
        let mut levels = 0u32;
        while levels < k_max && chance::happens(self.continuation, rng) {
            levels += 1;
        }
        let p = chance::probability(self.continuation);
        let u = uniform53(rng);
        // Level 0, then each finer level as the coarser comb plus its half-shifted copy.
        // Level k's X_k weighs level 0's comb by 2^-k and the comb added at level j <= k by
        // 2^-(k - j + 1): a comb stopped at SATURATED over its smallest weight up to
        // `levels` makes every X_k it enters at least SATURATED, so exp(-X_k) is exactly 0
        // either way and the estimate is the same number.
        let cap = |weight_exponent: u32| SATURATED * 2f64.powi(weight_exponent as i32);
        let mut offset = u;
        let mut x = pieces.march_until(medium, n0, offset, cap(levels));
        let mut previous = (-x).exp();
        let mut sum = previous;
        let mut survival = 1.0f64;
        let mut n = n0;
        for level in 1..=levels {
            let half = if offset >= 0.5 {
                offset - 0.5
            } else {
                offset + 0.5
            };
            let y = pieces.march_until(medium, n, half, cap(levels - level + 1));
            x = 0.5 * (x + y);
            // The finer comb's offset in its own spacing: frac(2 offset).
            offset = (2.0 * offset).fract();
            n *= 2;
            survival *= p;
            let current = (-x).exp();
            sum += (current - previous) / survival;
            previous = current;
        }
        (constant * sum) as f32
    }
}
