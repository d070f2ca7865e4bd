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
//! `A..N`, `--shard FILE` saves the outcome (with the code it ran: a hash of the sources it
//! depends on), rewritten after every `--chunk C` cases (default 16384, a few minutes), so a
//! run cut off loses at most its last chunk, and `--merge FILE...` tiles shards into the
//! table of one run over `0..N` (the same numbers: each case is seeded from its number),
//! refusing shards of different code or with gaps; with `--shard OUT` it also saves the
//! merged shard.
//!
//! ```text
//! cargo run --release --example torture -- [N] [--from A] [--threads T] [--seconds S] \
//!     [--chunk C] [--shard FILE] [--write] [--profile]
//! cargo run --release --example torture -- --merge FILE... [--shard OUT] [--write]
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

/// The sources a run depends on: the crate but its colour module (the suite draws no
/// chromatic medium, and no grey path reaches `src/colour`), the suite, this example, the
/// manifest and the lock file. A commit that changes only other tests or examples, the
/// docs or the colour module runs the same code, so the shards of the long run stay valid.
const SOURCES: [&str; 6] = [
    "src",
    "tests/torture.rs",
    "tests/torture_support",
    "examples/torture.rs",
    "Cargo.toml",
    "Cargo.lock",
];
/// The part of [`SOURCES`] the suite does not reach.
const NOT_REACHED: &str = "src/colour";

/// Runs `git args` in the crate's directory with `input` on its stdin; its trimmed stdout.
fn git(args: &[&str], input: &str) -> Option<String> {
    use std::io::Write as _;
    use std::process::{Command, Stdio};
    let mut child = Command::new("git")
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .ok()?;
    child.stdin.take()?.write_all(input.as_bytes()).ok()?;
    let out = child.wait_with_output().ok()?;
    out.status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
}

/// The code this binary runs: the git object hash of the listing (mode, blob, path) of
/// [`SOURCES`] at `HEAD` but [`NOT_REACHED`], its first 12 digits, `+dirty` where the
/// working tree differs from it there.
fn code() -> String {
    let mut list = vec!["ls-tree", "-r", "HEAD", "--"];
    list.extend(SOURCES);
    let listing = git(&list, "").map(|out| {
        out.lines()
            .filter(|l| {
                !l.split_once('\t')
                    .is_some_and(|(_, path)| path.starts_with(&format!("{NOT_REACHED}/")))
            })
            .collect::<Vec<_>>()
            .join("\n")
    });
    let hash = listing
        .filter(|l| !l.is_empty())
        .and_then(|l| git(&["hash-object", "--stdin"], &l))
        .map_or_else(
            || "unknown".to_string(),
            |h| h[..h.len().min(12)].to_string(),
        );
    let exclude = format!(":(exclude){NOT_REACHED}");
    let mut status = vec!["status", "--porcelain", "--"];
    status.extend(SOURCES);
    status.push(&exclude);
    let dirty = git(&status, "").is_none_or(|s| !s.is_empty());
    format!("{hash}{}", if dirty { "+dirty" } else { "" })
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

/// Cases between two checkpoints of `--shard FILE` (about five minutes on two cores).
const CHUNK: usize = 16_384;

/// Writes `shard` to `file` whole or not at all (a temporary file renamed over it), so an
/// interrupted run leaves its last checkpoint readable.
fn save(file: &str, shard: &Shard) {
    let temporary = format!("{file}.partial");
    std::fs::write(&temporary, shard.to_text()).expect("write the shard file");
    std::fs::rename(&temporary, file).expect("rename the shard file");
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
        if let Some(file) = option::<String>(&args, "--shard") {
            save(&file, &merged);
        }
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
    let chunk = option(&args, "--chunk").unwrap_or(CHUNK).max(1);
    let shard_file: Option<String> = option(&args, "--shard");
    std::panic::set_hook(Box::new(|_| {}));
    let start = Instant::now();
    // Read before the run: edits made while it runs do not belong to it.
    let code = code();
    // The run's shard, starting empty at `from` (a run of no cases) and growing by a chunk at
    // a time.
    let mut shard = Shard::of(
        &run_cases(from..from, threads, None, false, &|_| {}),
        threads,
        code.clone(),
    );
    let mut profiled = suite::Profile::new();
    while shard.cases.end < n {
        let left = limit.map(|l| l.saturating_sub(start.elapsed()));
        if left == Some(Duration::ZERO) {
            break;
        }
        let first = shard.cases.end;
        let end = (first + chunk).min(n);
        let base = first - from;
        let progress = |done: usize| {
            let s = start.elapsed().as_secs_f64();
            let done = base + done;
            eprintln!("{done} cases in {s:.0} s ({:.1} cases/s)", done as f64 / s);
        };
        let run = run_cases(first..end, threads, left, profile, &progress);
        shard
            .append(Shard::of(&run, threads, code.clone()))
            .expect("chunks follow one another");
        suite::add_profile(&mut profiled, run.profile);
        if let Some(file) = &shard_file {
            save(file, &shard);
        }
        if shard.cases.end < end {
            break;
        }
    }
    let out = report(&shard, n, limit, 1);
    print!("{out}");
    if profile {
        let mut rows: Vec<_> = profiled.into_iter().collect();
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
