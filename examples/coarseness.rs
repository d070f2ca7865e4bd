//! The coarseness a tracker should ask its majorant pieces at, measured: the delta family
//! (delta tracking, decomposition and weighted delta tracking, which stop at their first real
//! collision) and regular tracking on the two grids of docs/efficiency.md (64^3, a 16^3
//! majorant grid with its pyramid), at each `Coarseness` of a sweep, against one global
//! majorant. Efficiency per nanosecond, `1 / (variance x ns)`, relative to the global
//! majorant's, and lookups per estimate (exact), on the same axis rays as the efficiency
//! tables.
//!
//! ```text
//! cargo run --release --example coarseness [-- --quick]
//! valgrind --tool=callgrind --toggle-collect='*coarseness::measured*' \
//!     target/release/examples/coarseness --count SCENE ESTIMATOR C [ESTIMATES]
//! ```
//!
//! `--count` runs `ESTIMATES` (default 64) estimates per probe ray of one estimator
//! (`delta`, `decomposition`, `weighted`, `regular`) on one scene (`cloud`, `contrast`) at
//! coarseness `C` (`global`: the one-cell majorant grid; `default`: the bare grid, each tracker
//! asking for its own pieces, the delta family walking its thinned global piece; `Ck`: `C`
//! keeping constant pieces apart, `Coarseness::keeping_constant`) in the function callgrind
//! collects,
//! and prints the lookups and pieces per estimate: instructions per estimate, exact and
//! machine independent, where the time of the sweep is noisy on a shared host.
//!
//! The medium is wrapped in `AtCoarseness`, so that every tracker walks the pieces at the
//! sweep's coarseness, whatever it asks for itself: the sweep measures what each default
//! would give.

#[path = "common/rays.rs"]
mod rays;

use rays::axis_rays;
use volumetrics::Ray;
use volumetrics::counting::Counting;
use volumetrics::distance::{DecompositionTracking, EventProbabilities, WeightedDeltaTracking};
use volumetrics::experiment::{Cost, EscapeWeight, Experiment, Probe, Report, Settings};
use volumetrics::medium::{AtCoarseness, Coarseness, Grid, Medium};
use volumetrics::scenes::{high_contrast, smooth_cloud};
use volumetrics::transmittance::{DeltaTracking, RegularTracking, TransmittanceEstimator};

const T_MAX: f32 = 2.0;
const SWEEP: [&str; 11] = [
    "0", "0.125", "0.25", "0.5", "1", "2", "4", "8", "inf", "1k", "infk",
];
const ESTIMATORS: [&str; 4] = [
    "delta",
    "decomposition (escape)",
    "weighted delta (escape)",
    "regular",
];

/// The sweep on one scene: the global majorant first, then each coarseness.
fn sweep(name: &str, grid: Grid, settings: Settings) -> Report {
    let global = grid
        .clone()
        .with_majorant_resolution([1; 3])
        .expect("valid");
    let grid = grid.with_majorant_resolution([16; 3]).expect("valid");
    let media: Vec<(String, AtCoarseness<&Grid>)> = std::iter::once((
        format!("{name}, global"),
        AtCoarseness::new(&global, Coarseness::FINEST),
    ))
    .chain(SWEEP.iter().map(|&c| {
        (
            format!("{name}, C = {c}"),
            AtCoarseness::new(&grid, parse(c)),
        )
    }))
    .collect();
    let probes: Vec<Probe> = axis_rays(8)
        .into_iter()
        .map(|r| Probe::new(r, T_MAX))
        .collect();
    let weighted =
        WeightedDeltaTracking::new(EventProbabilities::default()).expect("the default is valid");
    let mut e = Experiment::new().settings(settings);
    for (label, medium) in &media {
        e = e.medium(label.clone(), medium, probes.clone());
    }
    e.estimator(ESTIMATORS[0], DeltaTracking)
        .estimator(
            ESTIMATORS[1],
            EscapeWeight(DecompositionTracking::default()),
        )
        .estimator(ESTIMATORS[2], EscapeWeight(weighted))
        .estimator(ESTIMATORS[3], RegularTracking::default())
        .run()
}

/// The run callgrind collects.
#[inline(never)]
fn measured<M: Medium>(estimator: &str, medium: &M, rays: &[Ray], n: usize) -> f32 {
    run(estimator, medium, rays, n)
}

/// The same run on the counting wrapper, for the lookups and pieces.
#[inline(never)]
fn counted<M: Medium>(estimator: &str, medium: &Counting<M>, rays: &[Ray], n: usize) -> f32 {
    run(estimator, medium, rays, n)
}

/// `n` estimates per probe ray, one after the other.
#[inline(always)]
fn run<M: Medium>(estimator: &str, medium: &M, rays: &[Ray], n: usize) -> f32 {
    let mut rng = rand_pcg::Pcg64Mcg::new(7);
    let mut sum = 0.0;
    let weighted =
        WeightedDeltaTracking::new(EventProbabilities::default()).expect("the default is valid");
    for ray in rays {
        for _ in 0..n {
            sum += match estimator {
                "delta" => DeltaTracking.transmittance(medium, ray, T_MAX, &mut rng),
                "decomposition" => EscapeWeight(DecompositionTracking::default())
                    .transmittance(medium, ray, T_MAX, &mut rng),
                "weighted" => EscapeWeight(weighted).transmittance(medium, ray, T_MAX, &mut rng),
                "regular" => RegularTracking::default().transmittance(medium, ray, T_MAX, &mut rng),
                other => panic!("unknown estimator {other}"),
            };
        }
    }
    sum
}

/// A coarseness `C`, or `Ck` for `C` keeping constant pieces apart.
fn parse(c: &str) -> Coarseness {
    let (c, keep) = c.strip_suffix('k').map_or((c, false), |c| (c, true));
    let c = Coarseness::new(c.parse().expect("C")).expect("valid");
    if keep { c.keeping_constant() } else { c }
}

/// `--count SCENE ESTIMATOR C [ESTIMATES]`: see the module documentation.
fn count(args: &[String]) {
    let arg = |i: usize| args.get(i).map(String::as_str);
    let grid = match arg(0) {
        Some("cloud") => smooth_cloud(64),
        Some("contrast") => high_contrast(64),
        other => panic!("unknown scene {other:?}"),
    };
    let estimator = arg(1).expect("ESTIMATOR");
    let (cells, coarseness) = match arg(2).expect("C") {
        "global" => (1, Some(Coarseness::FINEST)),
        "default" => (16, None),
        c => (16, Some(parse(c))),
    };
    let n: usize = arg(3).map_or(64, |n| n.parse().expect("ESTIMATES"));
    let grid = grid.with_majorant_resolution([cells; 3]).expect("valid");
    let rays = axis_rays(8);
    let estimates = (rays.len() * n) as f64;
    let report = |what: String, counting: &dyn Fn() -> (u64, u64)| {
        let (lookups, pieces) = counting();
        println!(
            "{estimator} {what} ({cells}^3 cells): {estimates:.0} estimates, {:.3} lookups and {:.3} pieces per estimate",
            lookups as f64 / estimates,
            pieces as f64 / estimates
        );
    };
    match coarseness {
        Some(coarseness) => {
            let counting = Counting::new(AtCoarseness::new(&grid, coarseness));
            std::hint::black_box(counted(estimator, &counting, &rays, n));
            let medium = AtCoarseness::new(&grid, coarseness);
            std::hint::black_box(measured(estimator, &medium, &rays, n));
            report(format!("at {coarseness:?}"), &|| {
                (counting.lookups(), counting.segments())
            });
        }
        None => {
            // The bare grid: each tracker's own pieces (the delta family's thinned walk).
            let counting = Counting::new(&grid);
            std::hint::black_box(counted(estimator, &counting, &rays, n));
            std::hint::black_box(measured(estimator, &grid, &rays, n));
            report("at its default".into(), &|| {
                (counting.lookups(), counting.segments())
            });
        }
    }
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.first().is_some_and(|a| a == "--count") {
        count(&args[1..]);
        return;
    }
    let quick = std::env::args().any(|a| a == "--quick");
    let settings = Settings {
        estimates: if quick { 32 } else { 256 },
        // One thread: the per-ns ratios compare media (docs/efficiency.md's reason).
        threads: 1,
        ..Settings::default()
    };
    for (name, grid) in [
        ("smooth cloud", smooth_cloud(64)),
        ("high contrast", high_contrast(64)),
    ] {
        let report = sweep(name, grid, settings);
        let global = format!("{name}, global");
        println!(
            "\n{name}: per ns and per lookup against the global majorant; ns and lookups per estimate"
        );
        println!("| estimator | coarseness | per ns | per lookup | ns | lookups | pieces |");
        println!("|---|---:|---:|---:|---:|---:|---:|");
        for estimator in ESTIMATORS {
            let base = report.summary(&global, estimator).expect("measured");
            println!(
                "| {estimator} | global | 1 | 1 | {:.1} | {:.3} | {:.2} |",
                base.ns.unwrap_or(f64::NAN),
                base.lookups,
                base.segments
            );
            for c in SWEEP {
                let s = report
                    .summary(&format!("{name}, C = {c}"), estimator)
                    .expect("measured");
                let ratio = |cost| {
                    s.efficiency(cost)
                        .zip(base.efficiency(cost))
                        .map_or(f64::NAN, |(a, b)| a / b)
                };
                println!(
                    "| {estimator} | {c} | {:.3} | {:.3} | {:.1} | {:.3} | {:.2} |",
                    ratio(Cost::Nanoseconds),
                    ratio(Cost::Lookups),
                    s.ns.unwrap_or(f64::NAN),
                    s.lookups,
                    s.segments
                );
            }
        }
    }
}
