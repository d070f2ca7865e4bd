use super::elementary_means::elementary_means;
use super::pieces::{MAX_COMB, Pieces, SATURATED};
use super::{Control, TransmittanceEstimator, chance};
use crate::Ray;
use crate::medium::Medium;
use crate::random::uniform;
use rand::Rng;
use std::fmt;

/// Unbiased ray marching (Kettunen, d'Eon, Pantaleoni, Novak 2021, "An unbiased
/// ray-marching transmittance estimator"): expand `T` about a *sampled* optical depth and
/// correct the ray-marching bias with rarely evaluated higher-order terms.
///
/// Each `X_i` is an independent jittered ray march of the varying pieces: `M` points
/// equidistant in distance with one uniform offset, `X_i = h Sum_j mu_t(x_j)`, `h = L / M`,
/// an unbiased estimate of their optical depth `tau_v`. With an expansion order `n` drawn by
/// roulette and `n + 1` estimates, each taken in turn as the pivot (the online control
/// variate) and averaged,
///
/// ```text
/// T = exp(-tau_const) exp(-X_p) Sum_k (X_p - tau_v)^k / k!
/// T ~ exp(-tau_const) 1/(n+1) Sum_{p=0}^{n} exp(-X_p) Sum_{k=0}^{n} m_k({X_p - X_j}_{j != p}) / (k! Q_k)
/// ```
///
/// where `m_k` is the elementary symmetric mean of the `n` differences (the U-statistic of
/// `(X_p - tau_v)^k`, unbiased given the pivot) and `Q_k = P(order >= k)`. The order follows
/// the paper's aggressive Bhanot-Kennedy roulette: `0` with probability `0.9` (then
/// `T ~ exp(-tau_const - X_0)`: plain jittered ray marching), otherwise at least `2`, and on
/// from order `k - 1` to `k >= 3` with probability `min(1, 2 / k)`; the mean order is
/// [`UnbiasedRayMarching::MEAN_ORDER`] `~ 0.319`.
///
/// The lookups per estimate follow the paper's rule from the control optical depth
/// `tau_c = Int mu_c` over the varying pieces (`mu_c` from [`Control`]): the power-series
/// CMF estimator's expected cost `N_CMF = ceil(((tau_c + 0.015)(tau_c + 0.65)(tau_c +
/// 60.3))^(1/3))` is spread over the expected `1 + MEAN_ORDER` estimates,
/// `M = round(N_CMF / (1 + MEAN_ORDER))` (see [`UnbiasedRayMarching::lookups_per_estimate`]):
/// about 5 lookups per transmittance estimate at `tau_c = 1`, 20 at `tau_c = 10`. On thick
/// media fewer: a march stops once its partial sum reaches `750`, where `exp(-X)` is exactly
/// `0` in f64 whatever the rest of the comb (at order `0`, or when every march of a higher
/// order does; a march that stopped while another did not is marched in full, since it
/// enters the other pivots' differences): the same estimate, bit for bit.
///
/// Constant pieces are exact. When `mu_t` is constant along the sampled pieces, every `X_i`
/// is the same number, the differences vanish and the estimate is `exp(-tau)` for every seed:
/// zero variance. Estimates may be negative or exceed `1` (rarely, through the correction
/// terms); their mean is `T`.
///
/// ```
/// use glam::Vec3;
/// use volumetrics::medium::{DensityScale, Procedural};
/// use volumetrics::transmittance::{UnbiasedRayMarching, TransmittanceEstimator};
/// use volumetrics::{Aabb, Ray};
///
/// // A constant density declared with a loose bound: the piece is sampled, yet every
/// // estimate is exp(-tau).
/// let slab = Procedural::new(|_| 0.5, Aabb::UNIT, 1.0, DensityScale::new(0.0, 2.0).unwrap())
///     .unwrap();
/// let ray = Ray::new(Vec3::new(-1.0, 0.5, 0.5), Vec3::X).unwrap();
/// let mut rng = rand_pcg::Pcg64Mcg::new(8);
/// for _ in 0..100 {
///     let t = UnbiasedRayMarching::default().transmittance(&slab, &ray, 3.0, &mut rng);
///     assert!((t - (-1.0f32).exp()).abs() <= 2.0 * f32::EPSILON);
/// }
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UnbiasedRayMarching {
    control: Control,
    lookups: Option<u32>,
}

/// Why an [`UnbiasedRayMarching`] could not be built.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum UnbiasedRayMarchingError {
    /// The lookups per optical-depth estimate are `0` or above the cap.
    InvalidLookups,
    /// The control is invalid ([`Control::validated`]).
    InvalidControl,
}

impl fmt::Display for UnbiasedRayMarchingError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            UnbiasedRayMarchingError::InvalidLookups => write!(
                f,
                "lookups per optical-depth estimate must lie in 1..={MAX_COMB}"
            ),
            UnbiasedRayMarchingError::InvalidControl => write!(f, "{}", super::ControlError),
        }
    }
}

impl std::error::Error for UnbiasedRayMarchingError {}

/// The probability that the expansion order is `0`.
const P_ZERO: f64 = 0.9;
/// The order when it is not `0`, at least.
const MIN_ORDER: usize = 2;
/// Beyond [`MIN_ORDER`], order `k` follows `k - 1` with probability `min(1, C / k)`.
const C: f64 = 2.0;

/// `Sum_{k >= 1} P(order >= k)`, at compile time.
const fn mean_order() -> f64 {
    let mut survive = 1.0 - P_ZERO;
    let mut sum = 0.0;
    let mut k = 1;
    while survive > 1e-18 {
        if k > MIN_ORDER {
            let c = C / k as f64;
            if c < 1.0 {
                survive *= c;
            }
        }
        sum += survive;
        k += 1;
    }
    sum
}

impl UnbiasedRayMarching {
    /// The mean expansion order `E[n] = Sum_{k>=1} P(n >= k)` of the roulette (`~ 0.319`):
    /// a transmittance estimate costs `(1 + MEAN_ORDER) M` lookups on average.
    pub const MEAN_ORDER: f64 = mean_order();

    /// The paper's estimator: lookups per optical-depth estimate from the control optical
    /// depth of the ray by [`Self::lookups_per_estimate`], with the control extinction
    /// `control` on each varying piece.
    ///
    /// Fails on an invalid control ([`Control::validated`]).
    pub fn new(control: Control) -> Result<Self, UnbiasedRayMarchingError> {
        let control = control
            .validated()
            .map_err(|_| UnbiasedRayMarchingError::InvalidControl)?;
        Ok(Self {
            control,
            lookups: None,
        })
    }

    /// A fixed number of lookups `m` per optical-depth estimate, in `1..=2^20`.
    pub fn with_lookups_per_estimate(
        control: Control,
        m: u32,
    ) -> Result<Self, UnbiasedRayMarchingError> {
        let control = control
            .validated()
            .map_err(|_| UnbiasedRayMarchingError::InvalidControl)?;
        if (1..=MAX_COMB).contains(&m) {
            Ok(Self {
                control,
                lookups: Some(m),
            })
        } else {
            Err(UnbiasedRayMarchingError::InvalidLookups)
        }
    }

    /// The control in use.
    pub fn control(&self) -> Control {
        self.control
    }

    /// The paper's rule for the lookups per optical-depth estimate at control optical depth
    /// `tau_c`: `M = round(N_CMF / (1 + MEAN_ORDER))`, `N_CMF = ceil(((tau_c + 0.015)
    /// (tau_c + 0.65)(tau_c + 60.3))^(1/3))` (a cubic fit of the power-series CMF
    /// estimator's cost), at least `1` and at most `2^20`.
    ///
    /// ```
    /// use volumetrics::transmittance::UnbiasedRayMarching;
    ///
    /// assert_eq!(UnbiasedRayMarching::lookups_per_estimate(1.0), 4); // ~5.3 per T estimate
    /// assert_eq!(UnbiasedRayMarching::lookups_per_estimate(10.0), 15); // ~19.8
    /// ```
    pub fn lookups_per_estimate(tau_c: f64) -> u32 {
        let tau = tau_c.max(0.0);
        let n_cmf = ((tau + 0.015) * (tau + 0.65) * (tau + 60.3)).cbrt().ceil();
        (n_cmf / (1.0 + Self::MEAN_ORDER))
            .round()
            .clamp(1.0, MAX_COMB as f64) as u32
    }
}

impl Default for UnbiasedRayMarching {
    /// The paper's rule with the midpoint control `Control::Blend(0.5)` (the centre of each
    /// piece's bounds as the guess of its mean extinction).
    fn default() -> Self {
        Self {
            control: Control::Blend(0.5),
            lookups: None,
        }
    }
}

/// `P(order >= k)` for `k >= 1` from `P(order >= k - 1)`, with the exact probabilities of
/// the decisions [`sample_order`] makes.
fn survival(k: usize, previous: f64) -> f64 {
    match k {
        0 => 1.0,
        1 => chance::probability(1.0 - P_ZERO),
        k if k <= MIN_ORDER => previous,
        k => previous * chance::probability(C / k as f64),
    }
}

/// The expansion order: `0`, or `MIN_ORDER` and on by roulette.
fn sample_order<R: Rng + ?Sized>(rng: &mut R) -> usize {
    if !chance::happens(1.0 - P_ZERO, rng) {
        return 0;
    }
    let mut order = MIN_ORDER;
    while chance::happens(C / (order + 1) as f64, rng) {
        order += 1;
    }
    order
}

/// Estimates kept on the stack up to this many.
const INLINE: usize = 16;

impl<M: Medium + ?Sized> TransmittanceEstimator<M> for UnbiasedRayMarching {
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
        let m = self.lookups.unwrap_or_else(|| {
            Self::lookups_per_estimate(pieces.varying_depth_of(|s| self.control.on(s)))
        });
        let order = sample_order(rng);
        // Marches stop once exp(-X) is exactly 0 whatever the rest of the comb
        // (`Pieces::march_until`): the estimate is the same number.
        let march = |offset: f64| pieces.march_until(medium, m, offset, SATURATED);
        if order == 0 {
            return (constant * (-march(uniform(rng) as f64)).exp()) as f32;
        }
        // Scratch: n + 1 estimates, n differences, n + 1 means, n + 1 coefficients.
        let n = order;
        let mut inline = [0.0f64; 4 * INLINE];
        let mut heap = Vec::new();
        let scratch: &mut [f64] = if 4 * (n + 1) <= inline.len() {
            &mut inline[..4 * (n + 1)]
        } else {
            heap.resize(4 * (n + 1), 0.0);
            &mut heap
        };
        let (estimates, rest) = scratch.split_at_mut(n + 1);
        let (differences, rest) = rest.split_at_mut(n + 1);
        let (means, coefficients) = rest.split_at_mut(n + 1);
        // Offsets first (in `differences`, free until the pivots), then the marches: where
        // every march saturates every pivot's exp(-X_p) is 0 and so is the estimate; where
        // only some do, they enter the other pivots' differences, so they are marched in full.
        for d in differences.iter_mut() {
            *d = uniform(rng) as f64;
        }
        for (x, &offset) in estimates.iter_mut().zip(differences.iter()) {
            *x = march(offset);
        }
        if estimates.iter().any(|x| x.is_finite()) {
            for (x, &offset) in estimates.iter_mut().zip(differences.iter()) {
                if x.is_infinite() {
                    *x = pieces.march(medium, m, offset);
                }
            }
        }
        // 1 / (k! Q_k).
        let (mut factorial, mut q) = (1.0f64, 1.0f64);
        for (k, c) in coefficients.iter_mut().enumerate() {
            if k > 0 {
                factorial *= k as f64;
            }
            q = survival(k, q);
            *c = 1.0 / (factorial * q);
        }
        let mut sum = 0.0;
        for p in 0..=n {
            let pivot = estimates[p];
            let zeroth = (-pivot).exp();
            if zeroth == 0.0 {
                continue;
            }
            let others = estimates[..p].iter().chain(&estimates[p + 1..]);
            for (d, &x) in differences.iter_mut().zip(others) {
                *d = pivot - x;
            }
            elementary_means(&differences[..n], means);
            let series: f64 = means
                .iter()
                .zip(coefficients.iter())
                .map(|(m, c)| m * c)
                .sum();
            sum += zeroth * series;
        }
        (constant * sum / (n + 1) as f64) as f32
    }
}
