//! What the runner runs: a batch of estimates of one estimator on one ray.

use crate::Ray;
use crate::counting::Counting;
use crate::medium::Medium;
use crate::transmittance::TransmittanceEstimator;
use rand_pcg::Pcg64Mcg;

/// The generator every experiment draws from: a named PCG (O'Neill 2014), seeded per
/// (estimator, probe, batch), so a report reproduces bit for bit.
pub type ExperimentRng = Pcg64Mcg;

/// One batch of estimates: `estimates` estimates along `ray` over `[0, t_max]`, each the mean
/// of `samples_per_estimate` samples, drawn from an [`ExperimentRng`] seeded with `seed`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Batch {
    /// The ray.
    pub ray: Ray,
    /// The end of the segment.
    pub t_max: f32,
    /// The generator's seed.
    pub seed: u128,
    /// How many estimates.
    pub estimates: usize,
    /// How many samples each estimate averages (`>= 1`).
    pub samples_per_estimate: u32,
}

/// An estimator as the experiment runner sees it: able to run a [`Batch`] on the bare medium
/// (the timed pass) and on a [`Counting`] view of it (the counted pass), writing one value per
/// estimate.
///
/// Every [`TransmittanceEstimator`] that works on `M` implements it (a blanket impl), so the
/// crate's estimators and any a researcher writes generically over the medium go straight in;
/// a distance sampler goes in through [`EscapeWeight`](super::EscapeWeight). One virtual call
/// per batch: the loop inside is monomorphised for the medium, so timing measures the
/// statically dispatched estimator.
pub trait Estimator<M: ?Sized>: Sync {
    /// Append the batch's estimates, run on the bare medium, to `out`.
    fn run(&self, medium: &M, batch: &Batch, out: &mut Vec<f64>);

    /// Append the batch's estimates, run on the counting wrapper, to `out`.
    fn run_counted(&self, medium: &Counting<&M>, batch: &Batch, out: &mut Vec<f64>);

    /// Whether the two passes make the same estimates from the same seed. They do unless the
    /// medium batches its walk ([`Medium::VECTORISED_LOOKUP`], which the counting wrapper
    /// turns off so that its counts are the lookups an estimator uses): then the passes draw
    /// the same law from differently ordered numbers.
    fn passes_agree(&self) -> bool {
        true
    }
}

impl<M, E> Estimator<M> for E
where
    M: Medium + ?Sized,
    E: Sync + TransmittanceEstimator<M> + for<'a> TransmittanceEstimator<Counting<&'a M>>,
{
    fn run(&self, medium: &M, batch: &Batch, out: &mut Vec<f64>) {
        fill(self, medium, batch, out);
    }

    fn run_counted(&self, medium: &Counting<&M>, batch: &Batch, out: &mut Vec<f64>) {
        fill(self, medium, batch, out);
    }

    fn passes_agree(&self) -> bool {
        !M::VECTORISED_LOOKUP
    }
}

/// The batch loop, one copy per (estimator, medium) type pair.
#[inline]
fn fill<N, E>(estimator: &E, medium: &N, batch: &Batch, out: &mut Vec<f64>)
where
    N: Medium + ?Sized,
    E: TransmittanceEstimator<N> + ?Sized,
{
    let mut rng = ExperimentRng::new(batch.seed);
    let k = batch.samples_per_estimate.max(1);
    let inv_k = 1.0 / f64::from(k);
    for _ in 0..batch.estimates {
        let mut sum = 0.0f64;
        for _ in 0..k {
            sum += f64::from(estimator.transmittance(medium, &batch.ray, batch.t_max, &mut rng));
        }
        out.push(sum * inv_k);
    }
}
