//! A torture run saved to a file and read back: the long run (`10^6` cases, hours on two
//! cores) split into shards of consecutive cases that run at different times and merge
//! into the table one run would have written. Each case is seeded from its number alone
//! (`runner::case_rng`), so the merged tally is exactly the single run's; a merge refuses
//! shards of another seed, of other code (the `code` line: a hash of the sources the run
//! depends on and whether they were clean) or that do not tile `0..N`.

use super::runner::{Row, Run, Tally, keep_slowest};
use super::{KINDS, SEED};
use std::fmt::Write as _;
use std::ops::Range;

/// The first line of a shard file.
const MAGIC: &str = "volumetrics torture shard v1";

/// The `t_max` classes of [`super::runner::class`] and the row of failed cases, as the tally spells them.
pub const CLASSES: [&str; 7] = [
    "invalid or -0",
    "0",
    "inf",
    "tiny",
    "huge",
    "ordinary",
    "(failed)",
];

/// One shard: a run over consecutive cases, what it covered and on what code.
#[derive(Clone, Debug, PartialEq)]
pub struct Shard {
    /// The cases run.
    pub cases: Range<usize>,
    /// Their outcomes.
    pub tally: Tally,
    /// The slowest cases: `(milliseconds, case, kind)`.
    pub slowest: Vec<(f64, usize, &'static str)>,
    /// Wall time, seconds.
    pub seconds: f64,
    /// Threads the shard ran on.
    pub threads: usize,
    /// The code it ran: a hash of the sources it depends on at `HEAD`
    /// (`examples/torture.rs`), with `+dirty` where they had changes.
    pub code: String,
}

impl Shard {
    /// The shard of a finished run.
    pub fn of(run: &Run, threads: usize, code: String) -> Shard {
        Shard {
            cases: run.cases.clone(),
            tally: run.tally.clone(),
            slowest: run.slowest.clone(),
            seconds: run.elapsed.as_secs_f64(),
            threads,
            code,
        }
    }

    /// The shard as text: one `key value` line per field, rows and failures tab-separated.
    pub fn to_text(&self) -> String {
        let mut s = format!("{MAGIC}\nseed {SEED:#x}\ncode {}\n", self.code);
        let _ = writeln!(s, "cases {} {}", self.cases.start, self.cases.end);
        let _ = writeln!(s, "seconds {}\nthreads {}", self.seconds, self.threads);
        let _ = writeln!(s, "tally {} {}", self.tally.cases, self.tally.skipped);
        for ((kind, class), r) in &self.tally.rows {
            let _ = writeln!(
                s,
                "row\t{kind}\t{class}\t{}\t{}\t{}\t{}",
                r.cases, r.failures, r.lookups, r.max_lookups
            );
        }
        for (case, message) in &self.tally.failures {
            let line = message.lines().next().unwrap_or("").replace('\t', " ");
            let _ = writeln!(s, "failure\t{case}\t{line}");
        }
        for (ms, case, kind) in &self.slowest {
            let _ = writeln!(s, "slowest\t{ms}\t{case}\t{kind}");
        }
        s
    }

    /// Reads [`Shard::to_text`] back; a message saying what is wrong otherwise.
    pub fn parse(text: &str) -> Result<Shard, String> {
        let mut lines = text.lines();
        if lines.next() != Some(MAGIC) {
            return Err(format!("not a shard: the first line is not `{MAGIC}`"));
        }
        let mut field = |key: &str| -> Result<String, String> {
            let line = lines.next().ok_or(format!("no `{key}` line"))?;
            line.strip_prefix(key)
                .and_then(|v| v.strip_prefix(' '))
                .map(str::to_string)
                .ok_or(format!("expected `{key} ...`, found `{line}`"))
        };
        let seed = field("seed")?;
        if seed != format!("{SEED:#x}") {
            return Err(format!("seed {seed}, not this suite's {SEED:#x}"));
        }
        let code = field("code")?;
        let cases = pair(&field("cases")?)?;
        let seconds = number(&field("seconds")?)?;
        let threads = number(&field("threads")?)?;
        let (total, skipped) = pair(&field("tally")?)?;
        let mut shard = Shard {
            cases: cases.0..cases.1,
            tally: Tally {
                cases: total,
                skipped,
                ..Tally::default()
            },
            slowest: Vec::new(),
            seconds,
            threads,
            code,
        };
        for line in lines {
            let parts: Vec<&str> = line.split('\t').collect();
            match parts.as_slice() {
                ["row", kind, class, cases, failures, lookups, max] => {
                    let key = (known(&KINDS, kind)?, known(&CLASSES, class)?);
                    let row = Row {
                        cases: number(cases)?,
                        failures: number(failures)?,
                        lookups: number(lookups)?,
                        max_lookups: number(max)?,
                    };
                    shard.tally.rows.insert(key, row);
                }
                ["failure", case, message] => shard
                    .tally
                    .failures
                    .push((number(case)?, message.to_string())),
                ["slowest", ms, case, kind] => {
                    shard
                        .slowest
                        .push((number(ms)?, number(case)?, known(&KINDS, kind)?))
                }
                _ => return Err(format!("unreadable line `{line}`")),
            }
        }
        Ok(shard)
    }

    /// The shards as one run: they must share their code and tile `0..N` (in any order).
    pub fn merge(mut shards: Vec<Shard>) -> Result<Shard, String> {
        shards.sort_by_key(|s| s.cases.start);
        let mut merged = shards.first().cloned().ok_or("no shards")?;
        if merged.cases.start != 0 {
            return Err(format!(
                "the first shard starts at case {}",
                merged.cases.start
            ));
        }
        for s in shards.into_iter().skip(1) {
            merged.append(s)?;
        }
        Ok(merged)
    }

    /// Extends this shard by `next`, the cases that follow it on the same code (the long
    /// run's checkpoints: each chunk of cases appended as it finishes).
    pub fn append(&mut self, next: Shard) -> Result<(), String> {
        if next.code != self.code {
            return Err(format!(
                "shards of different code: {} and {}",
                self.code, next.code
            ));
        }
        if next.cases.start != self.cases.end {
            return Err(format!(
                "cases {}..{} do not follow {}..{}",
                next.cases.start, next.cases.end, self.cases.start, self.cases.end
            ));
        }
        self.cases.end = next.cases.end;
        self.tally.merge(next.tally);
        self.slowest.extend(next.slowest);
        keep_slowest(&mut self.slowest);
        self.seconds += next.seconds;
        self.threads = self.threads.max(next.threads);
        Ok(())
    }
}

/// `name` as the `'static` spelling in `names`.
fn known(names: &[&'static str], name: &str) -> Result<&'static str, String> {
    names
        .iter()
        .find(|n| **n == name)
        .copied()
        .ok_or(format!("unknown name `{name}`"))
}

fn number<T: std::str::FromStr>(s: &str) -> Result<T, String> {
    s.parse().map_err(|_| format!("not a number: `{s}`"))
}

fn pair<T: std::str::FromStr>(s: &str) -> Result<(T, T), String> {
    let (a, b) = s
        .split_once(' ')
        .ok_or(format!("expected two numbers: `{s}`"))?;
    Ok((number(a)?, number(b)?))
}
