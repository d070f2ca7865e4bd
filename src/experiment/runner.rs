//! The experiment runner: estimators side by side on the same probes, interleaved in small
//! batches, timed on the bare medium and counted on a [`Counting`] view.

use super::estimator::{Batch, Estimator};
use super::probe::Probe;
use super::report::{Report, Row, Summary, Tally};
use super::seed::{batch_seed, name_hash};
use crate::counting::Counting;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

/// How much an experiment runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Settings {
    /// Estimates per (estimator, probe).
    pub estimates: usize,
    /// Estimates per batch: the unit of interleaving and of timing.
    pub batch_size: usize,
    /// Samples each estimate averages (`1`: one sample per estimate).
    pub samples_per_estimate: u32,
    /// Worker threads (`1`: run on the calling thread).
    pub threads: usize,
    /// The experiment's seed; every batch's generator derives from it, the estimator's
    /// name, the probe and the batch index.
    pub seed: u64,
    /// Time estimators (a second, uncounted pass over every batch). Off: half the work, no
    /// nanoseconds in the report.
    pub timing: bool,
}

impl Default for Settings {
    /// 4096 estimates in batches of 64, one sample each, one thread, seed 0, timed.
    fn default() -> Self {
        Self {
            estimates: 4096,
            batch_size: 64,
            samples_per_estimate: 1,
            threads: 1,
            seed: 0,
            timing: true,
        }
    }
}

struct Entry<'a, M: ?Sized> {
    name: String,
    hash: u64,
    estimator: Box<dyn Estimator<M> + 'a>,
}

struct MediumEntry<'a, M: ?Sized> {
    name: String,
    medium: &'a M,
    probes: Vec<Probe>,
}

/// Named estimators run side by side on named media and their probes.
///
/// For every medium, the estimates are cut into batches of [`Settings::batch_size`]; each
/// batch runs every (probe, estimator) pair, estimators in an order rotated batch by batch,
/// and the media take turns batch by batch, so slow drifts of a noisy machine (frequency,
/// other processes) hit all estimators and all media alike and their ratios stay stable. Each batch runs twice with the same seed: on the bare medium
/// under a timer and on a [`Counting`] view for the lookups; the two runs make the same
/// estimates (checked in debug builds), except on media whose walk batches
/// ([`Medium::VECTORISED_LOOKUP`](crate::Medium::VECTORISED_LOOKUP)), where they are two
/// samples of the same law; the statistics come from the counted run. Seeds derive from (seed, estimator name, probe,
/// batch), so adding, removing or reordering estimators changes no other estimator's numbers,
/// and any thread count gives the same report (batch results merge in batch order); only
/// the nanoseconds vary. Nanoseconds per estimate are the median over batches (robust to a
/// batch the scheduler stretched), so keep a few batches per probe.
///
/// Threads: [`Settings::threads`] workers (std scoped threads, no extra dependency) take
/// batches from a shared counter. Timing stays per thread; on a machine with fewer free cores
/// than threads, nanoseconds inflate alike for every estimator.
///
/// ```
/// use glam::Vec3;
/// use volumetrics::experiment::{Cost, Experiment, Probe};
/// use volumetrics::medium::Homogeneous;
/// use volumetrics::transmittance::{Analytic, DeltaTracking, RatioTracking};
/// use volumetrics::{Aabb, Ray};
///
/// let medium = Homogeneous::bounded(0.5, 1.5, Aabb::UNIT).unwrap();
/// let ray = Ray::new(Vec3::new(0.5, 0.5, -1.0), Vec3::Z).unwrap();
/// let report = Experiment::new()
///     .medium("unit box, tau 2", &medium, vec![Probe::new(ray, 3.0).with_truth((-2.0f64).exp())])
///     .estimator("analytic", Analytic)
///     .estimator("delta", DeltaTracking)
///     .estimator("ratio", RatioTracking::without_roulette())
///     .estimates(2048)
///     .run();
/// let delta = report.summary("unit box, tau 2", "delta").unwrap();
/// assert!(delta.z.unwrap().abs() < 4.0);
/// let analytic = report.summary("unit box, tau 2", "analytic").unwrap();
/// assert_eq!((analytic.lookups, analytic.variance), (0.0, 0.0));
/// println!("{report}"); // a markdown table
/// println!("{}", report.efficiency_table(Cost::Lookups));
/// ```
pub struct Experiment<'a, M: ?Sized> {
    media: Vec<MediumEntry<'a, M>>,
    estimators: Vec<Entry<'a, M>>,
    settings: Settings,
}

impl<M: ?Sized> Default for Experiment<'_, M> {
    fn default() -> Self {
        Self {
            media: Vec::new(),
            estimators: Vec::new(),
            settings: Settings::default(),
        }
    }
}

impl<'a, M: Sync + ?Sized> Experiment<'a, M> {
    /// An experiment with no media, no estimators and default [`Settings`].
    pub fn new() -> Self {
        Self::default()
    }

    /// Add a medium and the probes to estimate on it.
    pub fn medium(mut self, name: impl Into<String>, medium: &'a M, probes: Vec<Probe>) -> Self {
        self.media.push(MediumEntry {
            name: name.into(),
            medium,
            probes,
        });
        self
    }

    /// Add an estimator: any [`TransmittanceEstimator`](crate::transmittance::TransmittanceEstimator)
    /// on `M` (or an [`Estimator`]). Names must be unique: they label rows and seed batches.
    pub fn estimator(mut self, name: impl Into<String>, estimator: impl Estimator<M> + 'a) -> Self {
        let name = name.into();
        debug_assert!(
            self.estimators.iter().all(|e| e.name != name),
            "duplicate estimator name {name}"
        );
        self.estimators.push(Entry {
            hash: name_hash(&name),
            name,
            estimator: Box::new(estimator),
        });
        self
    }

    /// Replace all settings.
    pub fn settings(mut self, settings: Settings) -> Self {
        self.settings = settings;
        self
    }

    /// Estimates per (estimator, probe).
    pub fn estimates(mut self, estimates: usize) -> Self {
        self.settings.estimates = estimates;
        self
    }

    /// Estimates per interleaved batch (at least `1`).
    pub fn batch_size(mut self, batch_size: usize) -> Self {
        self.settings.batch_size = batch_size;
        self
    }

    /// Samples each estimate averages (at least `1`).
    pub fn samples_per_estimate(mut self, samples: u32) -> Self {
        self.settings.samples_per_estimate = samples;
        self
    }

    /// Worker threads (at least `1`).
    pub fn threads(mut self, threads: usize) -> Self {
        self.settings.threads = threads;
        self
    }

    /// The experiment's seed.
    pub fn seed(mut self, seed: u64) -> Self {
        self.settings.seed = seed;
        self
    }

    /// Whether to time the estimators.
    pub fn timing(mut self, timing: bool) -> Self {
        self.settings.timing = timing;
        self
    }

    /// The settings in force.
    pub fn current_settings(&self) -> Settings {
        self.settings
    }

    /// Run every estimator on every probe of every medium.
    pub fn run(&self) -> Report {
        let overhead = timer_overhead_ns();
        let mut rows = Vec::new();
        let tallies = self.run_media(overhead);
        for (medium, tallies) in self.media.iter().zip(&tallies) {
            for (e, entry) in self.estimators.iter().enumerate() {
                let probes: Vec<Summary> = medium
                    .probes
                    .iter()
                    .enumerate()
                    .map(|(p, probe)| {
                        let tally = &tallies[p * self.estimators.len() + e];
                        Summary::from_tally(tally, probe.truth, self.samples())
                    })
                    .collect();
                rows.push(Row {
                    medium: medium.name.clone(),
                    estimator: entry.name.clone(),
                    pooled: Summary::pool(&probes),
                    probes,
                });
            }
        }
        Report::new(rows)
    }

    fn samples(&self) -> u32 {
        self.settings.samples_per_estimate.max(1)
    }

    /// Tallies of every medium (each indexed `probe * estimators + estimator`). The batches
    /// of all media are interleaved, batch `b` of every medium before batch `b + 1` of any:
    /// a medium's time is then taken over the same stretch of the run as the others', so
    /// that the ratio of two media's nanoseconds (one global majorant against a majorant
    /// grid, for the same estimator) is not the host's drift between two separate runs.
    fn run_media(&self, overhead: f64) -> Vec<Vec<Tally>> {
        let batch_size = self.settings.batch_size.max(1);
        let batches = self.settings.estimates.div_ceil(batch_size);
        let media = self.media.len();
        let jobs = batches * media;
        let next = AtomicUsize::new(0);
        let done: Mutex<Vec<(usize, Vec<Tally>)>> = Mutex::new(Vec::with_capacity(jobs));
        let work = || {
            let counting: Vec<Counting<&'a M>> =
                self.media.iter().map(|m| Counting::new(m.medium)).collect();
            let mut buffers = (Vec::new(), Vec::new());
            loop {
                let job = next.fetch_add(1, Ordering::Relaxed);
                if job >= jobs {
                    break;
                }
                let (b, m) = (job / media, job % media);
                let size = batch_size.min(self.settings.estimates - b * batch_size);
                let tallies = self.run_batch(
                    &self.media[m],
                    &counting[m],
                    b,
                    size,
                    overhead,
                    &mut buffers,
                );
                done.lock()
                    .unwrap_or_else(|poison| poison.into_inner())
                    .push((job, tallies));
            }
        };
        let threads = self.settings.threads.clamp(1, jobs.max(1));
        if threads == 1 {
            work();
        } else {
            std::thread::scope(|s| {
                for _ in 0..threads {
                    s.spawn(work);
                }
            });
        }
        let mut done = done
            .into_inner()
            .unwrap_or_else(|poison| poison.into_inner());
        // Batch results merge in batch order within each medium: any thread count gives the
        // same statistics.
        done.sort_by_key(|(job, _)| *job);
        let mut total: Vec<Vec<Tally>> = self
            .media
            .iter()
            .map(|m| vec![Tally::default(); m.probes.len() * self.estimators.len()])
            .collect();
        for (job, tallies) in &done {
            for (t, part) in total[job % media].iter_mut().zip(tallies) {
                t.merge(part);
            }
        }
        total
    }

    /// One batch of every (probe, estimator), estimators rotated by the batch index.
    fn run_batch(
        &self,
        medium: &MediumEntry<'a, M>,
        counting: &Counting<&'a M>,
        b: usize,
        size: usize,
        overhead: f64,
        (timed, counted): &mut (Vec<f64>, Vec<f64>),
    ) -> Vec<Tally> {
        let n = self.estimators.len();
        let mut tallies = vec![Tally::default(); medium.probes.len() * n];
        for (p, probe) in medium.probes.iter().enumerate() {
            for j in 0..n {
                let e = (j + b) % n;
                let entry = &self.estimators[e];
                let batch = Batch {
                    ray: probe.ray,
                    t_max: probe.t_max,
                    seed: batch_seed(self.settings.seed, entry.hash, p, b),
                    estimates: size,
                    samples_per_estimate: self.samples(),
                };
                let tally = &mut tallies[p * n + e];
                if self.settings.timing {
                    timed.clear();
                    timed.reserve(size);
                    let start = Instant::now();
                    entry.estimator.run(medium.medium, &batch, timed);
                    let elapsed = start.elapsed().as_nanos() as f64;
                    tally
                        .ns_per_estimate
                        .push((elapsed - overhead).max(0.0) / size as f64);
                }
                counted.clear();
                counting.reset();
                entry.estimator.run_counted(counting, &batch, counted);
                tally.counts = counting.take();
                debug_assert!(
                    !self.settings.timing || !entry.estimator.passes_agree() || timed == counted,
                    "estimator {} is not reproducible from its seed",
                    entry.name
                );
                for &x in counted.iter() {
                    tally.moments.push(x);
                    if let Some(truth) = probe.truth {
                        tally.squared_error += (x - truth) * (x - truth);
                    }
                }
            }
        }
        tallies
    }
}

/// The smallest cost of reading the clock twice, subtracted from every batch's time.
fn timer_overhead_ns() -> f64 {
    (0..64)
        .map(|_| {
            let start = Instant::now();
            start.elapsed().as_nanos() as f64
        })
        .fold(f64::INFINITY, f64::min)
}
