use super::TransmittanceEstimator;
use super::debiased_ray_marching::{DebiasedRayMarching, midpoint_depth, uniform53};
use super::pieces::{MAX_COMB, Pieces, SATURATED};
use crate::Ray;
use crate::medium::Medium;
use rand::Rng;
use std::fmt;

/// Jackknife transmittance estimation (Peters 2025, "Jackknife transmittance and MIS weight
/// estimation"): two independent jittered ray marches and the jackknife's first-order bias
/// correction of `exp(-X)`, biased but with a bias of second order in the marches' variance.
///
/// With `X_1, X_2` independent jittered marches of the varying pieces (`M` points each, each
/// an unbiased estimate of `tau_v`) and `X_bar` their mean, the jackknife combines the
/// full-sample estimate with the leave-one-out estimates:
///
/// ```text
/// T ~ exp(-tau_const) [ 2 exp(-X_bar) - (exp(-X_1) + exp(-X_2)) / 2 ]
/// ```
///
/// **Bias**: for Gaussian `X_i` with variance `s^2`, `E[exp(-X_bar)] = T exp(s^2 / 4)` and
/// `E[exp(-X_i)] = T exp(s^2 / 2)`, so the mean is `T (2 exp(s^2/4) - exp(s^2/2)) = T (1 -
/// s^4/16 + O(s^6))`: the `O(s^2)` bias of jittered ray marching (`+T s^2 / 4` for one march
/// of `2M` points) cancels and a small *negative* `O(s^4)` bias remains. It vanishes where
/// `mu_t` is constant along the varying pieces (zero variance there). Not unbiased anywhere
/// else: `tests/literature.rs` measures it. **Range**: `2 sqrt(ab) - (a + b)/2` for `a,
/// b` in `[0, 1]`, so estimates lie in `[-1/2, 1]` (`X_i >= 0`). **Cost**: `2 M` lookups,
/// `M = ceil(N_CMF(tau_c) / 2)` by default with the midpoint control depth
/// ([`DebiasedRayMarching::base_steps`]), the power-series CMF estimator's expected cost in
/// total; fewer on thick media: a march stops once its partial sum reaches `1500`, where
/// `exp(-X_i)` and `exp(-X_bar)` are exactly `0` in f64 whatever the rest of the comb, so the
/// estimate is the same number at about `1500 / (mu_t h)` lookups per march (a march of
/// `tau_c = 10^6` costs about 3000 instead of `2^20`).
///
/// ```
/// use glam::Vec3;
/// use volumetrics::medium::{DensityScale, Procedural};
/// use volumetrics::transmittance::{JackknifeRayMarching, TransmittanceEstimator};
/// use volumetrics::{Aabb, Ray};
///
/// let ramp = Procedural::new(|p: Vec3| p.x, Aabb::UNIT, 1.0, DensityScale::new(0.0, 2.0).unwrap())
///     .unwrap();
/// let ray = Ray::new(Vec3::new(-1.0, 0.5, 0.5), Vec3::X).unwrap();
/// let mut rng = rand_pcg::Pcg64Mcg::new(6);
/// let n = 20_000;
/// let mean = (0..n)
///     .map(|_| JackknifeRayMarching::default().transmittance(&ramp, &ray, 3.0, &mut rng))
///     .sum::<f32>() / n as f32;
/// assert!((mean - (-1.0f32).exp()).abs() < 0.01); // tau = 1
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct JackknifeRayMarching {
    steps: Option<u32>,
}

/// Why a [`JackknifeRayMarching`] could not be built.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct JackknifeError;

impl fmt::Display for JackknifeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "jackknife steps per march must lie in 1..={MAX_COMB}")
    }
}

impl std::error::Error for JackknifeError {}

impl JackknifeRayMarching {
    /// `M` steps per march (`None`: the default rule), in `1..=2^20`.
    pub fn new(steps: Option<u32>) -> Result<Self, JackknifeError> {
        match steps {
            Some(m) if !(1..=MAX_COMB).contains(&m) => Err(JackknifeError),
            _ => Ok(Self { steps }),
        }
    }
}

impl<M: Medium + ?Sized> TransmittanceEstimator<M> for JackknifeRayMarching {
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
        let m = self
            .steps
            .unwrap_or_else(|| DebiasedRayMarching::base_steps(midpoint_depth(&pieces)));
        // Each march stops once its sum reaches 2 SATURATED: then exp(-x_i) and exp(-x_bar)
        // (x_bar >= x_i / 2) are exactly 0 whatever the rest, so the estimate is the same.
        let x1 = pieces.march_until(medium, m, uniform53(rng), 2.0 * SATURATED);
        let x2 = pieces.march_until(medium, m, uniform53(rng), 2.0 * SATURATED);
        let estimate = 2.0 * (-0.5 * (x1 + x2)).exp() - 0.5 * ((-x1).exp() + (-x2).exp());
        (pieces.constant_transmittance() * estimate) as f32
    }
}
