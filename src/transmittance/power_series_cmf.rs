use super::TransmittanceEstimator;
use super::chance;
use super::pieces::Pieces;
use crate::Ray;
use crate::medium::Medium;
use crate::random::uniform;
use rand::Rng;
use std::fmt;

/// The power-series CMF estimator (Georgiev, Misso, Hachisuka, Nowrouzezahrai, Krivanek,
/// Jarosz 2019, "Integral formulations of volumetric transmittance"): expand `T` in powers
/// of the null optical depth about the majorant optical depth `tau_bar`,
///
/// ```text
/// T = exp(-tau_bar) Sum_k (1/k!) (Int (mu_bar - mu_t) ds)^k
///   = Sum_k P(k; tau_bar) E[prod_{j=1}^{k} (1 - mu_t(x_j) / mu_bar(x_j))],   x_j iid ~ mu_bar / tau_bar
/// ```
///
/// (`P(k; tau_bar)` the Poisson pmf; ratio tracking is the estimator that samples one `k`
/// from it). This estimator evaluates the terms `k = 0 ..= N` deterministically, where `N`
/// is the smallest order with Poisson CMF `P(K <= N; tau_bar) >= level`, and the terms beyond
/// by Russian roulette: term `k > N` is reached with probability
/// `Q_k = prod_{j=N+1}^{k} min(1, tau_bar / j)` (the pmf's own decay), and weighted `1 / Q_k`.
/// Term `k` reuses the `k - 1` factors of term `k - 1` and draws one more point. Every term
/// is unbiased, so the sum is.
///
/// In the crate, constant pieces (`minorant == majorant`) are exact (`mu_bar - mu_t = 0`
/// there), so `tau_bar` and the samples cover only the varying pieces and
/// `T ~ exp(-tau_const) (...)`; the majorant of each varying piece is the control.
///
/// Cost: `N + Sum_{k > N} Q_k` lookups on average (`N ~ tau_bar + z(level) sqrt(tau_bar)`;
/// e.g. 4.6 at `tau_bar = 2`, 28 at `tau_bar = 20` for level `0.9`), more than ratio
/// tracking's `tau_bar`, for a lower variance; a zero null factor (`mu_t = mu_bar`) ends
/// the sum early. **Range**: when the majorant bounds, the deterministic terms sum to at most
/// `P(K <= N) <= 1`, but each roulette term adds up to `P(k; tau_bar) / Q_k <=
/// max_k P(k; tau_bar)`, so an estimate lies in `[0, 1 + R max_k P(k; tau_bar)]` with `R` its
/// roulette terms: it can exceed `1` (1.67 measured); the mean is `T`, do not clamp. The
/// Poisson weights are kept in log space, so `tau_bar = 1e4` neither underflows
/// nor overflows. Terms are `f64`.
///
/// ```
/// use glam::Vec3;
/// use volumetrics::medium::{DensityScale, Procedural};
/// use volumetrics::transmittance::{PowerSeriesCmf, TransmittanceEstimator};
/// use volumetrics::{Aabb, Ray};
///
/// let ramp = Procedural::new(|p: Vec3| p.x, Aabb::UNIT, 1.0, DensityScale::new(0.0, 2.0).unwrap())
///     .unwrap();
/// let ray = Ray::new(Vec3::new(-1.0, 0.5, 0.5), Vec3::X).unwrap();
/// let estimator = PowerSeriesCmf::new(0.9).unwrap();
/// let mut rng = rand_pcg::Pcg64Mcg::new(2);
/// let n = 20_000;
/// let mean = (0..n).map(|_| estimator.transmittance(&ramp, &ray, 3.0, &mut rng)).sum::<f32>()
///     / n as f32;
/// assert!((mean - (-1.0f32).exp()).abs() < 0.01); // tau = 1
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PowerSeriesCmf {
    level: f32,
}

/// Why a [`PowerSeriesCmf`] could not be built.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PowerSeriesCmfError {
    /// The CMF level is not in `(0, 1)`.
    InvalidLevel,
}

impl fmt::Display for PowerSeriesCmfError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("power-series CMF level must lie in (0, 1)")
    }
}

impl std::error::Error for PowerSeriesCmfError {}

impl PowerSeriesCmf {
    /// Terms up to the order where the Poisson CMF of `tau_bar` reaches `level`, in `(0, 1)`,
    /// exactly; roulette beyond.
    pub fn new(level: f32) -> Result<Self, PowerSeriesCmfError> {
        if level > 0.0 && level < 1.0 {
            Ok(Self { level })
        } else {
            Err(PowerSeriesCmfError::InvalidLevel)
        }
    }

    /// The CMF level.
    pub fn level(&self) -> f32 {
        self.level
    }
}

impl Default for PowerSeriesCmf {
    /// Level `0.9`.
    fn default() -> Self {
        Self { level: 0.9 }
    }
}

/// The smallest `n` with `P(K <= n) >= level` for `K ~ Poisson(lambda)`. The pmf is
/// evaluated relative to its mode, so `exp(-lambda)` may underflow without harm; mass below
/// `1e-20` of the mode's is neglected (it cannot move the answer at f64 precision).
///
/// The search counts in f64 steps of `1` and visits about `20 sqrt(lambda)` orders: it is
/// for `lambda` within the walk's budget (`2^20`); beyond `2^52` (where `k + 1 == k`) it
/// answers the mode rather than loop.
pub(crate) fn poisson_quantile(lambda: f64, level: f64) -> u64 {
    const NEGLIGIBLE: f64 = 1e-20;
    if !(lambda > 0.0 && lambda.is_finite()) {
        return 0;
    }
    if lambda >= 4_503_599_627_370_496.0 {
        return lambda as u64;
    }
    let mode = lambda.floor();
    // w_k = P(k) / P(mode), from the mode down ...
    let (mut k_low, mut w_low, mut below) = (mode, 1.0f64, 0.0f64);
    while k_low > 0.0 && w_low > NEGLIGIBLE {
        w_low *= k_low / lambda;
        k_low -= 1.0;
        below += w_low;
    }
    // ... and up.
    let (mut k_high, mut w, mut above) = (mode, 1.0f64, 0.0f64);
    while w > NEGLIGIBLE {
        k_high += 1.0;
        w *= lambda / k_high;
        above += w;
    }
    let target = level * (below + 1.0 + above);
    let (mut k, mut w, mut cmf) = (k_low, w_low, w_low);
    while cmf < target && k < k_high {
        k += 1.0;
        w *= lambda / k;
        cmf += w;
    }
    k as u64
}

/// The value of one term of a power series: one `f64` for grey media, one `f32` per channel
/// for chromatic ones (every channel's product of null factors, from the same points).
pub(crate) trait SeriesTerm: Copy {
    /// Every channel `0`.
    fn zero() -> Self;
    /// Every channel `1`: the empty product.
    fn one() -> Self;
    /// The channel-wise product.
    fn times(self, other: Self) -> Self;
    /// `self + term w`, channel-wise.
    fn plus_scaled(self, term: Self, w: f64) -> Self;
    /// Whether every channel is `0` (every later term is then `0`).
    fn is_zero(&self) -> bool;
    /// `(self / m, m)` with `m = max_c |self_c|` (the largest channel of the quotient is
    /// `+-1` exactly; undefined when `m = 0`).
    fn normalised(self) -> (Self, f64);
}

impl SeriesTerm for f64 {
    #[inline(always)]
    fn zero() -> Self {
        0.0
    }

    #[inline(always)]
    fn one() -> Self {
        1.0
    }

    #[inline(always)]
    fn times(self, other: Self) -> Self {
        self * other
    }

    #[inline(always)]
    fn plus_scaled(self, term: Self, w: f64) -> Self {
        self + term * w
    }

    #[inline(always)]
    fn is_zero(&self) -> bool {
        *self == 0.0
    }

    #[inline(always)]
    fn normalised(self) -> (Self, f64) {
        let m = self.abs();
        (self / m, m)
    }
}

/// The CMF sum of the varying pieces: `Sum_{k <= N} P(k; lambda) prod_{j <= k} f_j` plus the
/// roulette terms beyond `N` (see [`PowerSeriesCmf`]), with `N` the order of `level` and the
/// null factors `f_j = null_factor(rng)` drawn one per term (every channel of a term from the
/// same point). One `N`, one roulette and one point per term for all channels.
#[inline]
pub(crate) fn cmf_sum<P: SeriesTerm, R: Rng + ?Sized>(
    lambda: f64,
    level: f32,
    rng: &mut R,
    mut null_factor: impl FnMut(&mut R) -> P,
) -> P {
    let ln_lambda = lambda.ln();
    let order = poisson_quantile(lambda, level as f64);
    // Term k is `weight_k * product_k`: ln weight_k = ln P(k; lambda) - ln Q_k, and
    // product_k the running product of null factors.
    let mut ln_weight = -lambda;
    let mut product = P::one();
    let mut sum = P::zero().plus_scaled(P::one(), ln_weight.exp());
    let mut k = 1u64;
    loop {
        // P(k) / P(k - 1) = lambda / k; past the order, divided by the probability of
        // reaching k, min(1, lambda / k) (which then nearly cancels it).
        ln_weight += ln_lambda - (k as f64).ln();
        if k > order {
            let q = lambda / k as f64;
            if q < 1.0 {
                if !chance::happens(q, rng) {
                    break;
                }
                ln_weight -= chance::probability(q).ln();
            }
        }
        product = product.times(null_factor(rng));
        if product.is_zero() {
            break;
        }
        sum = sum.plus_scaled(product, ln_weight.exp());
        k += 1;
    }
    sum
}

impl<M: Medium + ?Sized> TransmittanceEstimator<M> for PowerSeriesCmf {
    fn transmittance<R: Rng + ?Sized>(
        &self,
        medium: &M,
        ray: &Ray,
        t_max: f32,
        rng: &mut R,
    ) -> f32 {
        let (pieces, constant) =
            match Pieces::collect_for_series(medium, ray, t_max, crate::medium::Coarseness::FINEST)
            {
                Ok(p) => p,
                Err(t) => return t,
            };
        let lambda = pieces.varying_majorant_depth();
        let sum = cmf_sum(lambda, self.level, rng, |rng| {
            pieces.null_factor(medium, uniform(rng))
        });
        (constant * sum) as f32
    }
}
