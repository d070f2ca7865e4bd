//! Production-size grids (issue 13): build time, memory, and the cost of ratio and delta
//! tracking per tentative collision and per estimate, on the 64^3 smooth cloud (reference),
//! the 256^3 dense smoke plume and the 512^3 cumulus, sparse and dense, under the flat
//! majorant grids; and the cost of a bare lookup at random points inside each medium.
//!
//! ```text
//! cargo run --release --example large_grids -- [ESTIMATES] [--no-dense-512] [--bricks]
//! cargo run --release --example large_grids -- --efficiency
//! ```
//!
//! `--efficiency` measures instead, on the `256^3` plume and the sparse `512^3` cumulus
//! under their default majorant structure (`16^3` cells and their pyramid), the variance
//! and the cost of one estimate of ratio tracking at several [`Coarseness`] values (its
//! default is the coarsest, one global piece) and of delta tracking (its default, the global
//! piece thinned by the cells' bounds, and the pyramid's pieces at `BALANCED`), and
//! prints efficiency `1 / (variance x ns)`: whether the pieces each tracker asks for by
//! default suit production-size clouds too, not just the `64^3` scenes of
//! `docs/efficiency.md`.
//!
//! Every estimator runs on 256 fixed rays from outside the box toward random points in it
//! (`t_max = 4`), `ESTIMATES` (default 20000) estimates per run; tentative collisions are
//! counted with `Counting` in a separate pass. The runs of all scenes alternate over 7
//! rounds (thread-CPU time; best and median reported), so the ratios between them come from
//! one machine state. `--bricks` also counts, on the 512^3 cumulus, the voxels of the
//! occupied bricks for 4^3 and 8^3 bricks.

use glam::Vec3;
use std::hint::black_box;
use std::time::Instant;
use volumetrics::counting::Counting;
use volumetrics::medium::{AtCoarseness, Coarseness, Grid, SparseGrid};
use volumetrics::random::uniform;
use volumetrics::scenes::{cumulus_sparse, smoke_plume, smooth_cloud};
use volumetrics::stats::MeanVariance;
use volumetrics::transmittance::{DeltaTracking, RatioTracking, TransmittanceEstimator};
use volumetrics::{Medium, Ray};

#[path = "../benches/common/thread_cpu.rs"]
mod thread_cpu;
use thread_cpu::thread_cpu_ns;

/// A scene under measurement: dense or sparse (a handful, built once: boxing saves nothing).
#[allow(clippy::large_enum_variant)]
enum Scene {
    Dense(Grid),
    Sparse(SparseGrid),
}

/// Run `$body` with `$m` bound to the scene's medium, statically dispatched.
macro_rules! with_medium {
    ($scene:expr, $m:ident => $body:expr) => {
        match $scene {
            Scene::Dense($m) => $body,
            Scene::Sparse($m) => $body,
        }
    };
}

/// `n` estimates of `which` (`ratio` or `delta`) cycling over `rays`.
#[inline(never)]
fn estimates<M: Medium>(which: &str, n: usize, m: &M, rays: &[Ray]) -> f32 {
    fn run<M: Medium, E: TransmittanceEstimator<M>>(e: &E, n: usize, m: &M, rays: &[Ray]) -> f32 {
        let mut rng = rand_pcg::Pcg64Mcg::new(7);
        (0..n)
            .map(|i| e.transmittance(m, &rays[i % rays.len()], 4.0, &mut rng))
            .sum()
    }
    match which {
        "ratio" => run(&RatioTracking::default(), n, m, rays),
        "delta" => run(&DeltaTracking, n, m, rays),
        other => panic!("unknown estimator {other}"),
    }
}

/// Bare lookups at `points`.
#[inline(never)]
fn lookups<M: Medium>(m: &M, points: &[Vec3]) -> f32 {
    black_box(points)
        .iter()
        .map(|&p| m.coefficients(p).mu_t())
        .sum()
}

/// 256 rays from outside the unit box (distance 1.5 from its centre, isotropic) toward
/// random points where the medium is non-zero (shadow rays from inside the medium, seen
/// from the light).
fn rays<M: Medium>(m: &M) -> Vec<Ray> {
    let mut rng = rand_pcg::Pcg64Mcg::new(1);
    let mut u = || uniform(&mut rng);
    points_inside(m, 256)
        .into_iter()
        .map(|target| {
            let (phi, z) = (std::f32::consts::TAU * u(), 2.0 * u() - 1.0);
            let r = (1.0 - z * z).sqrt();
            let o = Vec3::splat(0.5) + 1.5 * Vec3::new(r * phi.cos(), r * phi.sin(), z);
            Ray::new(o, target - o).expect("valid ray")
        })
        .collect()
}

/// `count` random points where the medium is non-zero (rejection sampling in the box).
fn points_inside<M: Medium>(m: &M, count: usize) -> Vec<Vec3> {
    let mut rng = rand_pcg::Pcg64Mcg::new(3);
    let mut u = || uniform(&mut rng);
    let mut points = Vec::with_capacity(count);
    while points.len() < count {
        let p = Vec3::new(u(), u(), u());
        if m.coefficients(p).mu_t() > 0.0 {
            points.push(p);
        }
    }
    points
}

/// Voxels in occupied bricks of edge `b` (scanning `voxel`), and the non-zero voxels.
fn brick_rounded(grid: &SparseGrid, b: usize) -> (usize, usize) {
    let [nx, ny, nz] = grid.resolution();
    let (mut rounded, mut nonzero) = (0, 0);
    for bz in (0..nz).step_by(b) {
        for by in (0..ny).step_by(b) {
            for bx in (0..nx).step_by(b) {
                let mut count = 0;
                for z in bz..(bz + b).min(nz) {
                    for y in by..(by + b).min(ny) {
                        for x in bx..(bx + b).min(nx) {
                            count += (grid.voxel([x, y, z]).unwrap().to_bits() != 0) as usize;
                        }
                    }
                }
                nonzero += count;
                rounded += if count > 0 { b * b * b } else { 0 };
            }
        }
    }
    (rounded, nonzero)
}

/// The CPU time of this process (user + system, all threads) in seconds, from
/// `/proc/self/stat` (clock ticks of 10 ms); `0` where it cannot be read.
fn process_cpu_s() -> f64 {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    // Fields after the command name (which ends at the last ')'): utime and stime are the
    // 12th and 13th.
    let fields: Vec<&str> = stat
        .rsplit_once(')')
        .map_or(Vec::new(), |(_, rest)| rest.split_whitespace().collect());
    let ticks = |i: usize| {
        fields
            .get(i)
            .and_then(|f| f.parse::<f64>().ok())
            .unwrap_or(0.0)
    };
    (ticks(11) + ticks(12)) / 100.0
}

const MIB: f64 = 1024.0 * 1024.0;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.iter().any(|a| a == "--efficiency") {
        efficiency();
        return;
    }
    let n: usize = args
        .iter()
        .skip(1)
        .find(|a| !a.starts_with("--"))
        .map_or(20_000, |s| s.parse().expect("ESTIMATES"));
    let dense_512 = !args.iter().any(|a| a == "--no-dense-512");

    let mut scenes: Vec<(String, Scene)> = Vec::new();
    let timed = |what: &str, build: &mut dyn FnMut() -> Scene| {
        let (start, cpu) = (Instant::now(), process_cpu_s());
        let scene = build();
        println!(
            "build {what}: {:.2} s wall, {:.2} s CPU (all threads)",
            start.elapsed().as_secs_f64(),
            process_cpu_s() - cpu
        );
        scene
    };
    let cloud = timed("smooth cloud 64^3 (dense)", &mut || {
        Scene::Dense(smooth_cloud(64))
    });
    scenes.push(("smooth cloud 64^3, dense, 16^3 cells".into(), cloud));
    scenes.push((
        "smooth cloud 64^3, dense, one global majorant".into(),
        Scene::Dense(smooth_cloud(64).with_majorant_resolution([1; 3]).unwrap()),
    ));
    let plume = timed("smoke plume 256^3 (dense)", &mut || {
        Scene::Dense(smoke_plume(256))
    });
    if let Scene::Dense(plume) = &plume {
        let global = plume.clone().with_majorant_resolution([1; 3]).unwrap();
        scenes.push((
            "smoke plume 256^3, dense, one global majorant".into(),
            Scene::Dense(global),
        ));
    }
    scenes.push(("smoke plume 256^3, dense, 16^3 cells".into(), plume));
    let Scene::Sparse(cumulus) = timed("cumulus 512^3 (sparse)", &mut || {
        Scene::Sparse(cumulus_sparse(512))
    }) else {
        unreachable!()
    };
    let memory = cumulus.memory();
    let nonzero = cumulus.nonzero_voxels();
    println!(
        "cumulus 512^3: {} of {} bricks occupied ({:.1}%), {nonzero} non-zero voxels ({:.1}%); voxels {:.1} MiB ({:.3}x the non-zero voxels' {:.1} MiB), table {:.2} MiB, majorant grid {:?} {:.2} MiB; dense 512 MiB",
        cumulus.occupied_bricks(),
        cumulus.brick_count(),
        100.0 * cumulus.occupied_bricks() as f64 / cumulus.brick_count() as f64,
        100.0 * nonzero as f64 / 512f64.powi(3),
        memory.voxel_bytes as f64 / MIB,
        memory.voxel_bytes as f64 / (4.0 * nonzero as f64),
        4.0 * nonzero as f64 / MIB,
        memory.table_bytes as f64 / MIB,
        cumulus.majorant_grid().resolution(),
        memory.majorant_bytes as f64 / MIB,
    );
    if args.iter().any(|a| a == "--bricks") {
        for b in [4, 8, 16] {
            let (rounded, nonzero) = brick_rounded(&cumulus, b);
            println!(
                "{b}^3 bricks: {rounded} voxels in occupied bricks, {:.3}x the {nonzero} non-zero voxels; table {:.2} MiB",
                rounded as f64 / nonzero as f64,
                4.0 * (512 / b).pow(3) as f64 / MIB
            );
        }
    }
    for cells in [1, 8, 32, 64] {
        let other = cumulus
            .clone()
            .with_majorant_resolution([cells; 3])
            .expect("valid majorant resolution");
        scenes.push((
            if cells == 1 {
                "cumulus 512^3, sparse, one global majorant".into()
            } else {
                format!("cumulus 512^3, sparse, {cells}^3 cells")
            },
            Scene::Sparse(other),
        ));
    }
    if dense_512 {
        let start = Instant::now();
        let dense = cumulus.to_dense();
        println!(
            "cumulus 512^3 to dense (16^3 cells): {:.2} s",
            start.elapsed().as_secs_f64()
        );
        let global = dense.clone().with_majorant_resolution([1; 3]).unwrap();
        scenes.push((
            "cumulus 512^3, dense, one global majorant".into(),
            Scene::Dense(global),
        ));
        scenes.push((
            "cumulus 512^3, dense, 16^3 cells".into(),
            Scene::Dense(dense),
        ));
    }
    scenes.push((
        "cumulus 512^3, sparse, 16^3 cells".into(),
        Scene::Sparse(cumulus),
    ));

    let rays: Vec<Vec<Ray>> = scenes
        .iter()
        .map(|(_, s)| with_medium!(s, m => rays(m)))
        .collect();
    let runs: Vec<(usize, &str)> = (0..scenes.len())
        .flat_map(|s| [(s, "ratio"), (s, "delta"), (s, "lookup")])
        .collect();
    let points: Vec<Vec<Vec3>> = scenes
        .iter()
        .map(|(_, s)| with_medium!(s, m => points_inside(m, 1 << 20)))
        .collect();
    let elements: Vec<f64> = runs
        .iter()
        .map(|&(s, which)| {
            if which == "lookup" {
                return points[s].len() as f64;
            }
            with_medium!(&scenes[s].1, m => {
                let counting = Counting::new(m);
                black_box(estimates(which, n, &counting, &rays[s]));
                counting.lookups() as f64
            })
        })
        .collect();
    let mut times = vec![Vec::new(); runs.len()];
    for _ in 0..7 {
        for (k, &(s, which)) in runs.iter().enumerate() {
            let start = thread_cpu_ns();
            with_medium!(&scenes[s].1, m => {
                if which == "lookup" {
                    black_box(lookups(m, &points[s]));
                } else {
                    black_box(estimates(which, n, m, &rays[s]));
                }
            });
            times[k].push(thread_cpu_ns() - start);
        }
    }
    println!(
        "| scene | estimator | collisions / estimate | ns / collision (best, median) | ns / estimate (best) |"
    );
    println!("|---|---|---|---|---|");
    for (k, &(s, which)) in runs.iter().enumerate() {
        let t = &mut times[k];
        t.sort_by(f64::total_cmp);
        let (best, median) = (t[0] / elements[k], t[t.len() / 2] / elements[k]);
        if which == "lookup" {
            println!(
                "| {} | random lookup in the medium | - | {best:.1}, {median:.1} | - |",
                scenes[s].0
            );
        } else {
            println!(
                "| {} | {which} | {:.2} | {best:.1}, {median:.1} | {:.0} |",
                scenes[s].0,
                elements[k] / n as f64,
                t[0] / n as f64
            );
        }
    }
}

/// The trackers `--efficiency` compares: ratio tracking at four coarseness values, and
/// delta tracking, by default (the global piece thinned by the cells' bounds) and over the
/// pyramid's pieces at `Coarseness::BALANCED` (its walk where it cannot thin).
const EFFICIENCY_TRACKERS: [(&str, f32); 6] = [
    ("ratio, coarsest (default)", f32::INFINITY),
    ("ratio, coarseness 64", 64.0),
    ("ratio, coarseness 8", 8.0),
    ("ratio, finest (flat cells)", 0.0),
    ("delta (thinned global piece, default)", -1.0),
    ("delta, pieces at BALANCED", -2.0),
];

/// `per_ray` estimates on each of `rays` of the tracker `which` (an index into
/// [`EFFICIENCY_TRACKERS`]): the mean over rays of the per-ray variance, and the sum of
/// the estimates (kept so the work is not optimised away).
#[inline(never)]
fn variance_of<M: Medium>(which: usize, m: &M, rays: &[Ray], per_ray: usize) -> (f64, f64) {
    fn run<M: Medium, E: TransmittanceEstimator<M>>(
        e: &E,
        m: &M,
        rays: &[Ray],
        per_ray: usize,
    ) -> (f64, f64) {
        let mut rng = rand_pcg::Pcg64Mcg::new(11);
        let (mut variance, mut sum) = (0.0, 0.0);
        for ray in rays {
            let mut mv = MeanVariance::default();
            for _ in 0..per_ray {
                mv.push(e.transmittance(m, ray, 4.0, &mut rng) as f64);
            }
            variance += mv.variance();
            sum += mv.mean();
        }
        (variance / rays.len() as f64, sum)
    }
    let c = EFFICIENCY_TRACKERS[which].1;
    if c == -1.0 {
        return run(&DeltaTracking, m, rays, per_ray);
    }
    if c < 0.0 {
        let pieces = AtCoarseness::new(m, Coarseness::BALANCED);
        return run(&DeltaTracking, &pieces, rays, per_ray);
    }
    let coarseness = Coarseness::new(c).expect("valid coarseness");
    run(
        &RatioTracking::default().with_coarseness(coarseness),
        m,
        rays,
        per_ray,
    )
}

/// `--efficiency`: variance, ns and efficiency per estimate of the trackers of
/// [`EFFICIENCY_TRACKERS`] on the production-size scenes, timed in 5 interleaved rounds.
fn efficiency() {
    let scenes = [
        ("smoke plume 256^3, dense", Scene::Dense(smoke_plume(256))),
        ("cumulus 512^3, sparse", Scene::Sparse(cumulus_sparse(512))),
    ];
    let (ray_count, per_ray) = (64, 256);
    let rays: Vec<Vec<Ray>> = scenes
        .iter()
        .map(|(_, s)| with_medium!(s, m => rays(m)[..ray_count].to_vec()))
        .collect();
    let runs: Vec<(usize, usize)> = (0..scenes.len())
        .flat_map(|s| (0..EFFICIENCY_TRACKERS.len()).map(move |t| (s, t)))
        .collect();
    let mut variance = vec![0.0; runs.len()];
    let mut times = vec![Vec::new(); runs.len()];
    for _ in 0..5 {
        for (k, &(s, t)) in runs.iter().enumerate() {
            let start = thread_cpu_ns();
            let (v, sum) = with_medium!(&scenes[s].1, m => variance_of(t, m, &rays[s], per_ray));
            times[k].push(thread_cpu_ns() - start);
            black_box(sum);
            variance[k] = v;
        }
    }
    println!(
        "| scene | tracker | variance | ns / estimate (best) | efficiency 1 / (variance x ns) | vs the default ratio tracking |"
    );
    println!("|---|---|---:|---:|---:|---:|");
    let mut reference = 0.0;
    for (k, &(s, t)) in runs.iter().enumerate() {
        let ns =
            times[k].iter().copied().fold(f64::INFINITY, f64::min) / (ray_count * per_ray) as f64;
        let efficiency = 1.0 / (variance[k] * ns);
        if t == 0 {
            reference = efficiency;
        }
        println!(
            "| {} | {} | {:.4e} | {ns:.0} | {efficiency:.4} | {:.2}x |",
            scenes[s].0,
            EFFICIENCY_TRACKERS[t].0,
            variance[k],
            efficiency / reference
        );
    }
}
