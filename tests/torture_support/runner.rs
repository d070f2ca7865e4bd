//! The torture suite's runner: cases over threads, each seeded from its index, and the
//! tally of their outcomes, which is the same whatever the number of threads.

use super::{CaseInfo, KINDS, Profile, SEED, add_profile, run_case, start_profile, take_profile};
use rand_pcg::Pcg64Mcg;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::ops::Range;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};
use volumetrics::random::mix64;

/// Cases a thread takes at a time from the shared counter.
const BLOCK: usize = 8;
/// Failures whose messages the tally keeps (the first by case number).
const KEPT_FAILURES: usize = 10;
/// Slowest cases a run reports.
const KEPT_SLOWEST: usize = 5;

/// The generator of case `case`: its own stream, seeded from the suite's seed and the case
/// number alone, so that a case's outcome depends neither on the cases before it nor on the
/// thread that runs it.
pub fn case_rng(case: usize) -> Pcg64Mcg {
    let hi = mix64(SEED as u64 ^ mix64(case as u64));
    let lo = mix64(hi ^ (SEED >> 64) as u64);
    Pcg64Mcg::new(((hi as u128) << 64) | lo as u128)
}

/// The `t_max` class of a case.
pub fn class(t_max: f32) -> &'static str {
    if t_max.is_nan() || t_max < 0.0 || t_max.is_sign_negative() {
        "invalid or -0"
    } else if t_max == 0.0 {
        "0"
    } else if t_max == f32::INFINITY {
        "inf"
    } else if t_max < 1e-3 {
        "tiny"
    } else if t_max > 1e4 {
        "huge"
    } else {
        "ordinary"
    }
}

/// What case `case` did: refused at construction, ran, or violated an assertion.
enum Outcome {
    Skipped,
    Ran(CaseInfo),
    Failed(String),
}

/// Case `case` on its own generator, a violation (a panic) caught as [`Outcome::Failed`].
fn outcome(case: usize) -> Outcome {
    match catch_unwind(AssertUnwindSafe(|| run_case(case, &mut case_rng(case)))) {
        Ok(None) => Outcome::Skipped,
        Ok(Some(info)) => Outcome::Ran(info),
        Err(payload) => Outcome::Failed(
            payload
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| payload.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_default(),
        ),
    }
}

/// One row of the table: the cases of one medium kind and `t_max` class.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Row {
    /// Cases run.
    pub cases: u64,
    /// Cases that violated an assertion.
    pub failures: u64,
    /// Lookups over every estimator and sampler, summed over the cases.
    pub lookups: u64,
    /// The most lookups of one case.
    pub max_lookups: u64,
}

/// The outcomes of a set of cases, by medium kind and `t_max` class: sums, maxima and the
/// first failures by case number, so the same for any split of the cases over threads.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Tally {
    /// Cases run or skipped.
    pub cases: u64,
    /// Cases whose random constructor arguments were refused (a typed error).
    pub skipped: u64,
    /// Rows by `(kind, class)`; failed cases under `(kind, "(failed)")`.
    pub rows: BTreeMap<(&'static str, &'static str), Row>,
    /// The first [`KEPT_FAILURES`] failures: `(case, message)`.
    pub failures: Vec<(usize, String)>,
}

impl Tally {
    fn add(&mut self, case: usize, outcome: Outcome) {
        self.cases += 1;
        match outcome {
            Outcome::Skipped => self.skipped += 1,
            Outcome::Ran(info) => {
                let row = self.rows.entry((info.kind, class(info.t_max))).or_default();
                row.cases += 1;
                row.lookups += info.lookups;
                row.max_lookups = row.max_lookups.max(info.lookups);
            }
            Outcome::Failed(message) => {
                let row = self
                    .rows
                    .entry((KINDS[case % KINDS.len()], "(failed)"))
                    .or_default();
                row.cases += 1;
                row.failures += 1;
                self.failures.push((case, message));
                self.failures.sort();
                self.failures.truncate(KEPT_FAILURES);
            }
        }
    }

    /// Adds the outcomes of other cases.
    pub fn merge(&mut self, other: Tally) {
        self.cases += other.cases;
        self.skipped += other.skipped;
        for (key, r) in other.rows {
            let row = self.rows.entry(key).or_default();
            row.cases += r.cases;
            row.failures += r.failures;
            row.lookups += r.lookups;
            row.max_lookups = row.max_lookups.max(r.max_lookups);
        }
        self.failures.extend(other.failures);
        self.failures.sort();
        self.failures.truncate(KEPT_FAILURES);
    }

    /// Failed cases.
    pub fn failed(&self) -> u64 {
        self.rows.values().map(|r| r.failures).sum()
    }

    /// The table of outcomes (Markdown), then the failure count and the first failures.
    pub fn table(&self) -> String {
        let mut table = String::from(
            "| medium | t_max | cases | failures | mean lookups | max lookups |\n\
             |---|---|---:|---:|---:|---:|\n",
        );
        for ((kind, class), row) in &self.rows {
            let _ = writeln!(
                table,
                "| {kind} | {class} | {} | {} | {:.0} | {} |",
                row.cases,
                row.failures,
                row.lookups as f64 / row.cases.max(1) as f64,
                row.max_lookups,
            );
        }
        let _ = writeln!(table, "\nFailures: {}.", self.failed());
        for (case, message) in &self.failures {
            let _ = writeln!(
                table,
                "- case {case}: `{}`",
                message.lines().next().unwrap_or("")
            );
        }
        table
    }
}

/// A run over a range of cases: the tally of the cases `0..done` of the range's start on,
/// the slowest cases, the wall time and (if asked for) the profile.
pub struct Run {
    /// The outcomes.
    pub tally: Tally,
    /// The cases run: `start..end` of the range asked for (shorter if the time ran out).
    pub cases: Range<usize>,
    /// The slowest cases: `(milliseconds, case, kind)`, slowest first.
    pub slowest: Vec<(f64, usize, &'static str)>,
    /// Wall time of the run.
    pub elapsed: Duration,
    /// Lookups and nanoseconds per (medium kind, estimator), summed over the threads.
    pub profile: Profile,
}

/// Runs the cases of `range` on `threads` threads, each taking [`BLOCK`] consecutive cases
/// at a time; no block is started after `limit` (the run then covers a shorter prefix of
/// the range, every block of which ran). `progress` is called from time to time with the
/// cases done so far. The tally depends only on the cases covered.
pub fn run_cases(
    range: Range<usize>,
    threads: usize,
    limit: Option<Duration>,
    profile: bool,
    progress: &(dyn Fn(usize) + Sync),
) -> Run {
    let start = Instant::now();
    let next = AtomicUsize::new(range.start);
    let done = AtomicUsize::new(0);
    let worker = || {
        if profile {
            start_profile();
        }
        let (mut tally, mut slowest) = (Tally::default(), Vec::new());
        loop {
            if limit.is_some_and(|limit| start.elapsed() >= limit) {
                break;
            }
            let first = next.fetch_add(BLOCK, Ordering::Relaxed);
            if first >= range.end {
                break;
            }
            for case in first..(first + BLOCK).min(range.end) {
                let t0 = Instant::now();
                let result = outcome(case);
                slowest.push((
                    t0.elapsed().as_secs_f64() * 1e3,
                    case,
                    KINDS[case % KINDS.len()],
                ));
                keep_slowest(&mut slowest);
                tally.add(case, result);
            }
            let total = done.fetch_add(BLOCK, Ordering::Relaxed) + BLOCK;
            if total % (BLOCK * 1024) == 0 {
                progress(total);
            }
        }
        (
            tally,
            slowest,
            if profile {
                take_profile()
            } else {
                Profile::new()
            },
        )
    };
    let results: Vec<_> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..threads.max(1)).map(|_| s.spawn(worker)).collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    let mut run = Run {
        tally: Tally::default(),
        cases: range.start..next.into_inner().min(range.end),
        slowest: Vec::new(),
        elapsed: start.elapsed(),
        profile: Profile::new(),
    };
    for (tally, slowest, profile) in results {
        run.tally.merge(tally);
        run.slowest.extend(slowest);
        keep_slowest(&mut run.slowest);
        add_profile(&mut run.profile, profile);
    }
    run
}

/// Keeps the [`KEPT_SLOWEST`] slowest cases, slowest first.
pub fn keep_slowest(slowest: &mut Vec<(f64, usize, &'static str)>) {
    slowest.sort_by(|a, b| b.0.total_cmp(&a.0));
    slowest.truncate(KEPT_SLOWEST);
}
