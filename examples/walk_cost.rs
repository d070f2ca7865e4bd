//! The cost of one tentative collision, for profiling the walk: thread-CPU nanoseconds, and
//! (under callgrind) instructions, per tentative collision of an estimator on the smooth cloud.
//!
//! ```text
//! cargo run --release --example walk_cost -- ESTIMATOR [ESTIMATES] [RESOLUTION] [SCALE] [CELLS]
//! valgrind --tool=callgrind --toggle-collect='*walk_cost::measured*' \
//!     target/release/examples/walk_cost ESTIMATOR 10000 64 1 1 --once
//! ```
//!
//! `ESTIMATOR` is `ratio`, `ratio-no-roulette`, `delta`, `lookup` (bare lookups at 10 points
//! along each ray) or `interleaved` (ratio with and without roulette, delta and bare lookups
//! at ratio tracking's own points, alternated over 15 rounds: the ratios between them from
//! one machine state), or a chromatic walk (issue 10) on the same cloud as the density of an
//! RGB medium whose largest channel is the grey one: `rgb-ratio` (every channel's ratio
//! tracking), `rgb-spectral` (spectral tracking, history-aware average), `rgb-spectral-max`,
//! `rgb-hero` (hero + spectral MIS), `rgb-floor` (the chromatic walk's own cost: grey delta's
//! decision on the largest channel, no weights); `interleaved-rgb` alternates grey ratio,
//! grey delta, RGB ratio, RGB spectral tracking (both probabilities), hero MIS and the
//! floor; the medium is `scenes::smooth_cloud(RESOLUTION)` (default 64) with its extinction
//! multiplied by `SCALE` (default 1: peak `mu_t = 15`) under a `CELLS^3` majorant grid
//! (default 1: one global majorant), on 256 fixed rays. Collisions are counted with
//! `Counting` in a separate pass. Without `--once` the workload runs 7 more times and the best
//! thread-CPU time is reported; with it, the workload runs once, so callgrind's instruction
//! count divided by the printed collision count is instructions per tentative collision.
//! Varying `SCALE` separates the per-collision cost (slope) from the per-estimate one.
//! `--flat` turns the majorant grid's pyramid off (every tracker walks the flat DDA).
//! `ESTIMATOR = pieces` iterates every majorant piece of every ray at `--coarseness=C`
//! (default `0`: the flat DDA) and prints ns per piece and per ray.

use glam::{Vec3, Vec4};
use std::hint::black_box;
use volumetrics::colour::{
    Channels, ChromaticBatch, ChromaticCollision, ChromaticDistanceSampler, ChromaticLanes,
    ChromaticRatioTracking, ChromaticScale, ChromaticTransmittance, ChromaticVisitor,
    HeroSpectralMis, Rgb, SpectralProbabilities, SpectralTracking, Tinted, walk_chromatic,
};
use volumetrics::counting::Counting;
use volumetrics::medium::{Coarseness, DensityScale, Grid, LANES, Points4};
use volumetrics::random::uniform;
use volumetrics::scenes::{ALBEDO, SMOOTH_CLOUD_SIGMA_T, smooth_cloud};
use volumetrics::track::Step;
use volumetrics::transmittance::{DeltaTracking, RatioTracking, TransmittanceEstimator};
use volumetrics::{Medium, Ray};

#[path = "../benches/common/thread_cpu.rs"]
mod thread_cpu;
use thread_cpu::thread_cpu_ns;

/// The work: `n` estimates cycling over `rays`, or `n / 256` passes of bare lookups.
#[inline(always)]
fn workload<M: Medium>(which: &str, n: usize, m: &M, rays: &[Ray], points: &[Vec3]) -> f32 {
    let mut sum = 0.0;
    let mut rng = rand_pcg::Pcg64Mcg::new(7);
    if which == "lookup" {
        for _ in 0..n / rays.len() {
            for &p in black_box(points) {
                sum += m.coefficients(p).mu_t();
            }
        }
        return sum;
    }
    if which == "lookup-x4" {
        for _ in 0..n / rays.len() {
            for p in black_box(points).chunks_exact(LANES) {
                let lanes = Points4 {
                    x: Vec4::new(p[0].x, p[1].x, p[2].x, p[3].x),
                    y: Vec4::new(p[0].y, p[1].y, p[2].y, p[3].y),
                    z: Vec4::new(p[0].z, p[1].z, p[2].z, p[3].z),
                };
                let c = m.coefficients_x4(&lanes, LANES);
                sum += (c.mu_a + c.mu_s).element_sum();
            }
        }
        return sum;
    }
    match which {
        "ratio" => estimates(&RatioTracking::default(), n, m, rays, &mut rng),
        "ratio-no-roulette" => estimates(&RatioTracking::without_roulette(), n, m, rays, &mut rng),
        "delta" => estimates(&DeltaTracking, n, m, rays, &mut rng),
        other => panic!("unknown estimator {other}"),
    }
}

/// The chromatic medium of the `rgb-` modes: the cloud's `mu_t` as the density of a
/// `Tinted` medium with per-channel extinction `(0.5, 0.75, 1) mu_t` (the largest channel is
/// the grey medium, so the walk draws the same tentative collisions as the grey one) and the
/// scenes' albedo.
fn tinted<M: Medium>(m: M) -> Tinted<M, Rgb> {
    let scale =
        ChromaticScale::from_extinction_albedo(Rgb::new(0.5, 0.75, 1.0), Rgb::splat(ALBEDO))
            .expect("valid scale");
    Tinted::new(m, scale).expect("valid medium")
}

/// `n` chromatic estimates cycling over `rays` (the estimator chosen once, outside the loop,
/// as in [`estimates`]).
#[inline(always)]
fn chromatic<M: Medium>(which: &str, n: usize, medium: &Tinted<M, Rgb>, rays: &[Ray]) -> f32 {
    let mut rng = rand_pcg::Pcg64Mcg::new(7);
    let sum = match which {
        "rgb-ratio" => chromatic_loop(n, rays, |r| {
            ChromaticRatioTracking.transmittance(medium, r, 4.0, &mut rng)
        }),
        "rgb-spectral" => chromatic_loop(n, rays, |r| {
            SpectralTracking::default()
                .sample(medium, r, 4.0, &mut rng)
                .weight()
        }),
        "rgb-spectral-max" => chromatic_loop(n, rays, |r| {
            SpectralTracking::new(SpectralProbabilities::Max)
                .sample(medium, r, 4.0, &mut rng)
                .weight()
        }),
        "rgb-hero" => chromatic_loop(n, rays, |r| {
            HeroSpectralMis.sample(medium, r, 4.0, &mut rng).weight()
        }),
        "rgb-floor" => chromatic_loop(n, rays, |r| {
            let mut floor = FloorVisitor { hit: false };
            walk_chromatic(medium, r, 4.0, &mut rng, &mut floor);
            Rgb::splat(if floor.hit { 0.0 } else { 1.0 })
        }),
        other => panic!("unknown estimator {other}"),
    };
    sum.element_sum()
}

/// The chromatic walk's own cost (`rgb-floor`): grey delta tracking's decision on the largest
/// channel (the grey one, blue) through [`walk_chromatic`], with no weights, so that its
/// time per tentative collision against grey delta's is what the chromatic walk adds before
/// any estimator's arithmetic.
struct FloorVisitor {
    hit: bool,
}

/// The channel of [`tinted`]'s medium whose cross-section is the grey one (scale 1).
const GREY_CHANNEL: usize = 2;

impl ChromaticVisitor<Rgb> for FloorVisitor {
    #[inline(always)]
    fn collide<R: rand::Rng + ?Sized>(
        &mut self,
        c: &ChromaticCollision<'_, Rgb>,
        _rng: &mut R,
    ) -> Step {
        self.hit = c.u * c.rate < c.coefficients.mu_t().channel(GREY_CHANNEL);
        if self.hit { Step::Stop } else { Step::Continue }
    }

    #[inline(always)]
    fn collide_batch<R: rand::Rng + ?Sized, L: ChromaticLanes<Rgb>>(
        &mut self,
        b: &ChromaticBatch<'_, Rgb, L>,
        _rng: &mut R,
    ) -> Option<usize> {
        let real = (Vec4::from_array(*b.u) * b.rate)
            .cmplt(b.coefficients.mu_t_of_channel(GREY_CHANNEL))
            .bitmask();
        let first = (real & ((1 << b.lanes) - 1)).trailing_zeros() as usize;
        self.hit = first < b.lanes;
        self.hit.then_some(first)
    }
}

/// `n` chromatic estimates `estimate(ray)` cycling over `rays`.
#[inline(always)]
fn chromatic_loop(n: usize, rays: &[Ray], mut estimate: impl FnMut(&Ray) -> Rgb) -> Rgb {
    let mut sum = Rgb::ZERO;
    let mut ray = 0;
    for _ in 0..n {
        sum += estimate(&rays[ray]);
        ray += 1;
        if ray == rays.len() {
            ray = 0;
        }
    }
    sum
}

/// The measured chromatic run (collected by callgrind with `measured*`).
#[inline(never)]
fn measured_rgb(which: &str, n: usize, medium: &Tinted<Grid, Rgb>, rays: &[Ray]) -> f32 {
    chromatic(which, n, medium, rays)
}

/// The same on the counting wrapper.
#[inline(never)]
fn counted_rgb(which: &str, n: usize, medium: &Tinted<&Counting<&Grid>, Rgb>, rays: &[Ray]) -> f32 {
    chromatic(which, n, medium, rays)
}

/// Grey ratio and delta tracking and RGB ratio tracking, spectral tracking (both
/// probabilities) and hero + spectral MIS, alternated over 15 rounds (best and median ns per
/// tentative collision of each, and the best of each over grey delta).
fn interleaved_rgb(n: usize, grid: &Grid, rays: &[Ray]) {
    let rgb = tinted(grid.clone());
    let names = [
        "ratio-no-roulette",
        "delta",
        "rgb-ratio",
        "rgb-spectral",
        "rgb-spectral-max",
        "rgb-hero",
        "rgb-floor",
    ];
    let elements: Vec<f64> = names
        .iter()
        .map(|which| {
            let counting = Counting::new(grid);
            if which.starts_with("rgb-") {
                black_box(counted_rgb(which, n, &tinted(&counting), rays));
            } else {
                black_box(counted(which, n, &counting, rays, &[]));
            }
            counting.lookups() as f64
        })
        .collect();
    let mut times: Vec<Vec<f64>> = vec![Vec::new(); names.len()];
    for _ in 0..15 {
        for (k, which) in names.iter().enumerate() {
            let start = thread_cpu_ns();
            if which.starts_with("rgb-") {
                black_box(measured_rgb(which, n, &rgb, rays));
            } else {
                black_box(measured(which, n, grid, rays, &[]));
            }
            times[k].push((thread_cpu_ns() - start) / elements[k]);
        }
    }
    for (k, t) in times.iter_mut().enumerate() {
        t.sort_by(f64::total_cmp);
        println!(
            "{}: {:.0} elements, ns per element: best {:.2}, median {:.2}",
            names[k],
            elements[k],
            t[0],
            t[t.len() / 2]
        );
    }
    let delta = times[1][0];
    let ratio = times[0][0];
    println!(
        "best / grey: rgb-ratio {:.3} (of ratio without roulette), rgb-spectral {:.3}, rgb-spectral-max {:.3}, rgb-hero {:.3}, rgb-floor {:.3} (of delta)",
        times[2][0] / ratio,
        times[3][0] / delta,
        times[4][0] / delta,
        times[5][0] / delta,
        times[6][0] / delta
    );
}

/// `n` estimates cycling over `rays` (the estimator chosen once, outside the loop, and no
/// division per estimate: the harness adds as little as it can to what is measured).
#[inline(always)]
fn estimates<M: Medium, E: TransmittanceEstimator<M>>(
    estimator: &E,
    n: usize,
    m: &M,
    rays: &[Ray],
    rng: &mut rand_pcg::Pcg64Mcg,
) -> f32 {
    let mut sum = 0.0;
    let mut ray = 0;
    for _ in 0..n {
        sum += estimator.transmittance(m, &rays[ray], 4.0, rng);
        ray += 1;
        if ray == rays.len() {
            ray = 0;
        }
    }
    sum
}

/// The measured run on the bare grid (the function callgrind collects).
#[inline(never)]
fn measured(which: &str, n: usize, grid: &Grid, rays: &[Ray], points: &[Vec3]) -> f32 {
    workload(which, n, grid, rays, points)
}

/// The same run on the counting wrapper, for the collision count.
#[inline(never)]
fn counted(which: &str, n: usize, grid: &Counting<&Grid>, rays: &[Ray], points: &[Vec3]) -> f32 {
    workload(which, n, grid, rays, points)
}

/// A medium that records the points of its lookups (scalar lookups only, so the walk goes
/// one collision at a time over it).
struct Recording<'m> {
    inner: &'m Grid,
    points: std::cell::RefCell<Vec<Vec3>>,
}

impl Medium for Recording<'_> {
    type Majorants<'a>
        = <Grid as Medium>::Majorants<'a>
    where
        Self: 'a;

    fn coefficients(&self, p: Vec3) -> volumetrics::Coefficients {
        self.points.borrow_mut().push(p);
        self.inner.coefficients(p)
    }

    fn majorants(&self, ray: &Ray, t_min: f32, t_max: f32) -> Self::Majorants<'_> {
        self.inner.majorants(ray, t_min, t_max)
    }
}

/// Ratio tracking (with and without roulette), delta tracking and bare lookups at ratio
/// tracking's points, measured in
/// alternation (15 rounds, the best and the median of each), so that the ratios between
/// them come from the same machine state.
fn interleaved(n: usize, grid: &Grid, rays: &[Ray]) {
    let recording = Recording {
        inner: grid,
        points: std::cell::RefCell::new(Vec::new()),
    };
    let mut rng = rand_pcg::Pcg64Mcg::new(7);
    for i in 0..n {
        RatioTracking::default().transmittance(&recording, &rays[i % rays.len()], 4.0, &mut rng);
    }
    let walk_points = recording.points.into_inner();
    let count = |which: &str| {
        let counting = Counting::new(grid);
        black_box(counted(which, n, &counting, rays, &[]));
        counting.lookups() as f64
    };
    let names = ["ratio", "ratio-no-roulette", "delta", "lookup", "lookup-x4"];
    let elements = [
        count(names[0]),
        count(names[1]),
        count(names[2]),
        walk_points.len() as f64,
        (walk_points.len() / LANES * LANES) as f64,
    ];
    let mut times: [Vec<f64>; 5] = Default::default();
    for _ in 0..15 {
        for (k, which) in names.iter().enumerate() {
            let start = thread_cpu_ns();
            if which.starts_with("lookup") {
                black_box(measured(which, rays.len(), grid, rays, &walk_points));
            } else {
                black_box(measured(which, n, grid, rays, &[]));
            }
            times[k].push((thread_cpu_ns() - start) / elements[k]);
        }
    }
    let mut best = [0.0; 5];
    for (k, t) in times.iter_mut().enumerate() {
        t.sort_by(f64::total_cmp);
        best[k] = t[0];
        println!(
            "{}: {:.0} elements, ns per element: best {:.2}, median {:.2}",
            names[k],
            elements[k],
            t[0],
            t[t.len() / 2]
        );
    }
    println!(
        "best / lookup: ratio {:.2}, ratio without roulette {:.2}, delta {:.2}",
        best[0] / best[3],
        best[1] / best[3],
        best[2] / best[3]
    );
}

/// ns per majorant piece: every piece of every ray at the `--coarseness=C` given (default
/// `0`, the flat DDA), `n / 256` passes over the rays.
fn pieces(n: usize, grid: &Grid, rays: &[Ray], args: &[String], once: bool) {
    let c: f32 = args
        .iter()
        .find_map(|a| a.strip_prefix("--coarseness="))
        .map_or(0.0, |c| c.parse().expect("COARSENESS"));
    let coarseness = Coarseness::new(c).expect("a non-negative coarseness");
    let run = || {
        let (mut sum, mut count) = (0.0f32, 0u64);
        for _ in 0..(n / rays.len()).max(1) {
            for ray in black_box(rays) {
                for s in grid.majorants_with(ray, 0.0, f32::INFINITY, coarseness) {
                    sum += s.majorant * s.length();
                    count += 1;
                }
            }
        }
        black_box(sum);
        count
    };
    let count = run();
    let mut best = f64::INFINITY;
    for _ in 0..if once { 1 } else { 8 } {
        let start = thread_cpu_ns();
        black_box(run());
        best = best.min(thread_cpu_ns() - start);
    }
    let passes = (n / rays.len()).max(1) as f64;
    println!(
        "pieces (coarseness {c}): {:.2} per ray, {:.2} ns per piece, {:.1} ns per ray",
        count as f64 / passes / rays.len() as f64,
        best / count as f64,
        best / passes / rays.len() as f64
    );
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let once = args.iter().any(|a| a == "--once");
    let flat = args.iter().any(|a| a == "--flat");
    let positional: Vec<&String> = args
        .iter()
        .skip(1)
        .filter(|a| !a.starts_with("--"))
        .collect();
    let arg = |i: usize, default: &str| {
        positional
            .get(i)
            .map_or(default.to_owned(), |s| s.to_string())
    };
    let which = arg(0, "ratio");
    let n: usize = arg(1, "100000").parse().expect("ESTIMATES");
    let resolution: usize = arg(2, "64").parse().expect("RESOLUTION");
    let scale: f32 = arg(3, "1").parse().expect("SCALE");
    let cells: usize = arg(4, "1").parse().expect("CELLS");

    let cloud = smooth_cloud(resolution);
    let density = DensityScale::from_extinction_albedo(SMOOTH_CLOUD_SIGMA_T * scale, ALBEDO)
        .expect("valid scale");
    let grid = Grid::new(
        cloud.resolution(),
        cloud.voxels().to_vec(),
        cloud.bounds(),
        density,
    )
    .expect("valid grid")
    .with_majorant_resolution([cells; 3])
    .expect("valid majorant resolution")
    .with_majorant_hierarchy(!flat);
    let mut rng = rand_pcg::Pcg64Mcg::new(1);
    let rays: Vec<Ray> = (0..256)
        .map(|_| {
            let o = Vec3::new(uniform(&mut rng), uniform(&mut rng), -1.0);
            Ray::new(o, Vec3::new(0.1, 0.05, 1.0)).expect("valid ray")
        })
        .collect();
    let points: Vec<Vec3> = (0..rays.len() * 10)
        .map(|i| rays[i / 10].at(1.0 + (i % 10) as f32 * 0.1 + uniform(&mut rng) * 0.1))
        .collect();

    if which == "pieces" {
        pieces(n, &grid, &rays, &args, once);
        return;
    }
    if which == "interleaved" {
        interleaved(n, &grid, &rays);
        return;
    }
    if which == "interleaved-rgb" {
        interleaved_rgb(n, &grid, &rays);
        return;
    }
    if which.starts_with("rgb-") {
        let counting = Counting::new(&grid);
        black_box(counted_rgb(&which, n, &tinted(&counting), &rays));
        let elements = counting.lookups();
        let rgb = tinted(grid.clone());
        let mut best = f64::INFINITY;
        for _ in 0..if once { 1 } else { 8 } {
            let start = thread_cpu_ns();
            black_box(measured_rgb(&which, n, &rgb, &rays));
            best = best.min(thread_cpu_ns() - start);
        }
        println!(
            "{which}: {elements} tentative collisions ({:.2} per estimate), {:.2} ns per collision, {:.1} ns per estimate",
            elements as f64 / n as f64,
            best / elements as f64,
            best / n as f64
        );
        return;
    }
    let counting = Counting::new(&grid);
    black_box(counted(&which, n, &counting, &rays, &points));
    let elements = if which == "lookup" {
        (n / rays.len() * points.len()) as u64
    } else {
        counting.lookups()
    };
    let mut best = f64::INFINITY;
    for _ in 0..if once { 1 } else { 8 } {
        let start = thread_cpu_ns();
        black_box(measured(&which, n, &grid, &rays, &points));
        best = best.min(thread_cpu_ns() - start);
    }
    println!(
        "{which}: {elements} tentative collisions ({:.2} per estimate), {:.2} ns per collision, {:.1} ns per estimate",
        elements as f64 / n as f64,
        best / elements as f64,
        best / n as f64
    );
}
