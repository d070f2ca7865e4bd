use super::TransmittanceEstimator;
use super::chance;
use super::pieces::Pieces;
use super::power_series_cmf::SeriesTerm;
use crate::Ray;
use crate::medium::Medium;
use crate::random::uniform;
use rand::Rng;

/// The power-series cumulative estimator (Georgiev, Misso, Hachisuka, Nowrouzezahrai,
/// Krivanek, Jarosz 2019, "Integral formulations of volumetric transmittance"): the same
/// expansion as [`super::PowerSeriesCmf`],
///
/// ```text
/// T = exp(-tau_bar) Sum_k W_k,   W_k = prod_{j=1}^{k} (tau_bar / j) (1 - mu_t(x_j) / mu_bar(x_j)),   x_j iid ~ mu_bar / tau_bar
/// ```
///
/// summed term after term with Russian roulette driven by the terms themselves: with the
/// next term's value `W_k` in hand (one more lookup), the sum goes on with probability
/// `p = min(1, |W_k|)` and a survivor is divided by `p`, to `|W_k| ~ 1` (and every later
/// term with it). The roulette only plays once the unnormalised terms drop below `1`, i.e.
/// once `tau_bar^k / k!` times the null factors is below `1`: for a loose majorant this is
/// near `k ~ e tau_bar`, so the estimator evaluates more terms than the CMF estimator
/// (about `e` times as many lookups at large `tau_bar`), and fewer when the null factors are
/// small (a tight majorant). Each term is unbiased, hence the sum.
///
/// **Range**: when the majorant bounds, the terms before the roulette sum to at most
/// `exp(-tau_bar) Sum_k tau_bar^k / k! = 1`, and each surviving roulette term adds at most
/// `exp(-tau_bar)`: an estimate lies in `[0, 1 + R exp(-tau_bar)]` with `R` its roulette
/// terms, and can exceed `1` (2.21 measured); the mean is `T`, do not clamp.
///
/// As in the CMF estimator, constant pieces are exact and `tau_bar` covers only the varying
/// pieces; terms are kept in log space (`exp(-tau_bar) W_k <= 1` when the majorant bounds),
/// so `tau_bar = 1e4` is finite and costs about `2.7e4` lookups.
///
/// ```
/// use glam::Vec3;
/// use volumetrics::medium::{DensityScale, Procedural};
/// use volumetrics::transmittance::{PowerSeriesCumulative, TransmittanceEstimator};
/// use volumetrics::{Aabb, Ray};
///
/// let ramp = Procedural::new(|p: Vec3| p.x, Aabb::UNIT, 1.0, DensityScale::new(0.0, 2.0).unwrap())
///     .unwrap();
/// let ray = Ray::new(Vec3::new(-1.0, 0.5, 0.5), Vec3::X).unwrap();
/// let mut rng = rand_pcg::Pcg64Mcg::new(4);
/// let n = 20_000;
/// let mean = (0..n)
///     .map(|_| PowerSeriesCumulative.transmittance(&ramp, &ray, 3.0, &mut rng))
///     .sum::<f32>() / n as f32;
/// assert!((mean - (-1.0f32).exp()).abs() < 0.01); // tau = 1
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PowerSeriesCumulative;

/// The cumulative sum of the varying pieces, `exp(-lambda) Sum_k W_k` with the roulette
/// driven by the terms (see [`PowerSeriesCumulative`]), the null factors `null_factor(rng)`
/// drawn one per term (every channel of a term from the same point).
///
/// A term is kept as a shared log scale and per-channel mantissas, `W_kc = exp(ln_w) w_c`
/// with `max_c |w_c| = 1`, so that `tau_bar^k / k!` neither overflows nor underflows; the
/// roulette plays on the largest channel, `p = min(1, max_c |W_kc|)`, and a survivor is
/// divided by `p` in every channel: one probability for all channels, known before the
/// channels are divided, so every channel stays unbiased. With one channel (`w = +-1`) this
/// is the grey estimator exactly.
#[inline]
pub(crate) fn cumulative_sum<P: SeriesTerm, R: Rng + ?Sized>(
    lambda: f64,
    rng: &mut R,
    mut null_factor: impl FnMut(&mut R) -> P,
) -> P {
    let ln_lambda = lambda.ln();
    // The running term W_k as ln max_c |W_kc| and the mantissas W_kc / max_c |W_kc|.
    let (mut ln_w, mut w) = (0.0f64, P::one());
    let mut sum = P::zero().plus_scaled(P::one(), (-lambda).exp());
    let mut k = 1u64;
    loop {
        let (next, largest) = w.times(null_factor(rng)).normalised();
        if largest == 0.0 {
            break;
        }
        let mut ln_next = ln_w + ln_lambda - (k as f64).ln() + largest.ln();
        if ln_next < 0.0 {
            // Survive with probability max_c |W_kc| < 1, carrying it / P(survive) ~ 1.
            let q = ln_next.exp();
            if !chance::happens(q, rng) {
                break;
            }
            ln_next -= chance::probability(q).ln();
        }
        ln_w = ln_next;
        w = next;
        sum = sum.plus_scaled(w, (ln_w - lambda).exp());
        k += 1;
    }
    sum
}

impl<M: Medium + ?Sized> TransmittanceEstimator<M> for PowerSeriesCumulative {
    fn transmittance<R: Rng + ?Sized>(
        &self,
        medium: &M,
        ray: &Ray,
        t_max: f32,
        rng: &mut R,
    ) -> f32 {
        let (pieces, constant) = match Pieces::collect_for_series(
            medium,
            ray,
            t_max,
            crate::medium::Coarseness::COARSEST,
        ) {
            Ok(p) => p,
            Err(t) => return t,
        };
        let lambda = pieces.varying_majorant_depth();
        let sum = cumulative_sum(lambda, rng, |rng| pieces.null_factor(medium, uniform(rng)));
        (constant * sum) as f32
    }
}
