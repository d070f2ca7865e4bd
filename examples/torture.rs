//! The torture suite at scale: `N` random extreme cases (default `10^6`; `tests/torture.rs`
//! runs the first 600 in CI) through every estimator and sampler, each case under the
//! suite's assertions (no NaN, documented ranges, collisions in `[0, t_max]`, a lookup
//! budget); a violation is caught and counted, not fatal. Cases run on `--threads T`
//! threads (default: the available parallelism), each case seeded from its number, so the
//! table is the same for any `T`. `--seconds S` stops handing out cases after `S` seconds
//! (the table then covers the cases `0..n` that ran, and says so). Prints the table of
//! outcomes by medium kind and `t_max` class; with `--write`, replaces the table in
//! docs/stability-suite.md; with `--profile`, also prints lookups and time per estimator.
//!
//! The full run takes hours on two cores, so it runs in shards: `--from A` runs the cases
//! `A..N`, `--shard FILE` saves the outcome (with the code it ran: its sources' git trees), and `--merge FILE...`
//! tiles shards into the table of one run over `0..N` (the same numbers: each case is seeded
//! from its number), refusing shards of different code or with gaps.
//!
//! ```text
//! cargo run --release --example torture -- [N] [--from A] [--threads T] [--seconds S] \
//!     [--shard FILE] [--write] [--profile]
//! cargo run --release --example torture -- --merge FILE... [--write]
//! ```

#[path = "../tests/torture.rs"]
#[allow(dead_code, unused_imports)]
mod suite;

use std::time::{Duration, Instant};
use suite::runner::run_cases;
use suite::shard::Shard;

/// The value after `flag` in `args`, parsed.
fn option<T: std::str::FromStr>(args: &[String], flag: &str) -> Option<T> {
    let i = args.iter().position(|a| a == flag)?;
    args.get(i + 1)?.parse().ok()
}

/// The sources a run depends on (everything but the docs).
const SOURCES: [&str; 5] = ["src", "tests", "examples", "Cargo.toml", "Cargo.lock"];

/// The code this binary runs: the git tree hashes of [`SOURCES`] at `HEAD` (so a commit that
/// changes only the docs runs the same code), `+dirty` where the sources differ from them.
fn code() -> String {
    let git = |args: &[&str]| {
        std::process::Command::new("git")
            .args(args)
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .output()
            .ok()
            .filter(|o| o.status.success())
            .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
    };
    let trees: Vec<String> = SOURCES.iter().map(|s| format!("HEAD:{s}")).collect();
    let mut args = vec!["rev-parse"];
    args.extend(trees.iter().map(String::as_str));
    let hashes = git(&args).map_or_else(
        || "unknown".to_string(),
        |out| {
            out.lines()
                .map(|h| &h[..h.len().min(10)])
                .collect::<Vec<_>>()
                .join(".")
        },
    );
    let mut status = vec!["status", "--porcelain", "--"];
    status.extend(SOURCES);
    let dirty = git(&status).is_none_or(|s| !s.is_empty());
    format!("{hashes}{}", if dirty { "+dirty" } else { "" })
}

/// The report of a run or of merged shards: the header, the table, the slowest cases.
fn report(shard: &Shard, asked: usize, stopped: Option<Duration>, shards: usize) -> String {
    let (a, b) = (shard.cases.start, shard.cases.end);
    let ran = b - a;
    let mut out = format!(
        "{ran} cases{} (seed {:#x}, cases `{a}..{b}`, each seeded from its number{}) in \
         {:.0} s on {} threads ({:.1} cases/s); {} skipped (constructor refused the random \
         arguments).\n\n",
        match stopped {
            Some(limit) if b < asked => format!(
                " of {} (stopped after {:.0} s)",
                asked - a,
                limit.as_secs_f64()
            ),
            _ => String::new(),
        },
        suite::SEED,
        if shards > 1 {
            format!("; {shards} shards of code {}", shard.code)
        } else {
            String::new()
        },
        shard.seconds,
        shard.threads,
        ran as f64 / shard.seconds,
        shard.tally.skipped,
    );
    out.push_str(&shard.tally.table());
    out.push_str("\nSlowest cases: ");
    let slowest: Vec<_> = shard
        .slowest
        .iter()
        .map(|(ms, case, kind)| format!("{case} ({kind}, {ms:.0} ms)"))
        .collect();
    out.push_str(&slowest.join(", "));
    out.push_str(".\n");
    out
}

/// Replaces the table between the markers of docs/stability-suite.md with `out`.
fn write_table(out: &str) {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/docs/stability-suite.md");
    let doc = std::fs::read_to_string(path).expect("docs/stability-suite.md");
    let (open, close) = ("<!-- torture-table -->", "<!-- /torture-table -->");
    let (Some(a), Some(b)) = (doc.find(open), doc.find(close)) else {
        eprintln!("no {open} ... {close} markers in {path}");
        return;
    };
    let updated = format!("{}{open}\n{out}{}", &doc[..a], &doc[b..]);
    std::fs::write(path, updated).expect("write docs/stability-suite.md");
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let write = args.iter().any(|a| a == "--write");
    if let Some(i) = args.iter().position(|a| a == "--merge") {
        let files: Vec<&String> = args[i + 1..]
            .iter()
            .take_while(|a| !a.starts_with("--"))
            .collect();
        let shards: Result<Vec<Shard>, String> = files
            .iter()
            .map(|f| {
                let text = std::fs::read_to_string(f).map_err(|e| format!("{f}: {e}"))?;
                Shard::parse(&text).map_err(|e| format!("{f}: {e}"))
            })
            .collect();
        let merged = match shards.and_then(Shard::merge) {
            Ok(m) => m,
            Err(e) => {
                eprintln!("cannot merge: {e}");
                std::process::exit(1);
            }
        };
        let out = report(&merged, merged.cases.end, None, files.len());
        print!("{out}");
        if write {
            write_table(&out);
        }
        return;
    }
    let n: usize = args
        .first()
        .and_then(|a| a.parse().ok())
        .unwrap_or(1_000_000);
    let from: usize = option(&args, "--from").unwrap_or(0);
    let threads = option(&args, "--threads")
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let limit = option::<f64>(&args, "--seconds").map(Duration::from_secs_f64);
    let profile = args.iter().any(|a| a == "--profile");
    let shard_file: Option<String> = option(&args, "--shard");
    std::panic::set_hook(Box::new(|_| {}));
    let start = Instant::now();
    let progress = |done: usize| {
        let s = start.elapsed().as_secs_f64();
        eprintln!("{done} cases in {s:.0} s ({:.1} cases/s)", done as f64 / s);
    };
    // Read before the run: edits made while it runs do not belong to it.
    let code = code();
    let run = run_cases(from..n, threads, limit, profile, &progress);
    let shard = Shard::of(&run, threads, code);
    if let Some(file) = shard_file {
        std::fs::write(&file, shard.to_text()).expect("write the shard file");
    }
    let out = report(&shard, n, limit, 1);
    print!("{out}");
    if profile {
        let mut rows: Vec<_> = run.profile.into_iter().collect();
        rows.sort_by_key(|(_, (_, ns))| std::cmp::Reverse(*ns));
        let total: u64 = rows.iter().map(|(_, (_, ns))| ns).sum();
        println!("\n| medium | estimator | lookups | time (s) | share |\n|---|---|---:|---:|---:|");
        for ((kind, name), (lookups, ns)) in rows.iter().take(20) {
            println!(
                "| {kind} | {name} | {lookups} | {:.1} | {:.1}% |",
                *ns as f64 * 1e-9,
                100.0 * *ns as f64 / total.max(1) as f64
            );
        }
    }
    if write {
        write_table(&out);
    }
}
