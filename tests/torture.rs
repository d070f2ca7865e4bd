//! The crate's own torture suite (issue 11): random extreme media (coefficients from 1e-30
//! to 1e30, thin, huge and far boxes, spiky and subnormal grids, fog), random rays (far,
//! grazing, on faces, edges and corners, axis-parallel with signed zeros) and every `t_max`
//! class (NaN, negative, -0, 0, tiny, ordinary, huge, infinite), run through every estimator
//! and sampler under a per-case lookup budget. Every public medium is drawn: homogeneous
//! (bounded and not), procedural, dense and sparse grids (trilinear and nearest, majorant
//! grids from one cell to voxel resolution, their pyramids walked at an intermediate
//! coarseness too), grids placed by a random affine map (`Transformed`), exponential fog,
//! and a `StochasticMajorant` over a procedural medium. Asserted: no panic, no NaN, the
//! documented ranges (delta in {0, 1}; analytic, ratio, residual with the minorant control
//! and regular tracking in [0, 1]; the rest >= 0 where the majorant bounds; only finiteness
//! under the stochastic majorant, which need not bound), collisions inside
//! `[0, t_max]`, escapes of weight 0 or 1 for delta flights, and termination (the suite
//! ends; each case's lookups stay under the budget). Deterministic: each case's generator is
//! seeded from the suite's seed and the case number, so the outcomes do not depend on the
//! number of threads the cases run on (`runner`).

use glam::Vec3;
use rand::Rng;
use rand_pcg::Pcg64Mcg;
use volumetrics::counting::Counting;
use volumetrics::distance::{
    AnalyticFlight, DecompositionTracking, DeltaFlight, DistanceSampler, FreeFlight,
    WeightedDeltaTracking,
};
use volumetrics::medium::{
    Coarseness, DensityScale, ExponentialFog, Grid, Homogeneous, Interpolation, Medium,
    OpticalDepth, Procedural, SparseGrid, StochasticMajorant, Transformed,
};
use volumetrics::random::uniform;
use volumetrics::transmittance::{
    Analytic, Bidirectional, DebiasedRayMarching, DeltaTracking, JackknifeRayMarching,
    NextFlightRatioTracking, PowerSeriesCmf, PowerSeriesCumulative, PowerSeriesNextFlight,
    RatioTracking, RayMarching, RegularTracking, ResidualRatioTracking, ShadowRayMarching, Steps,
    TransmittanceEstimator, UnbiasedRayMarching, Unidirectional,
};
use volumetrics::{Aabb, Ray};

#[path = "torture_support/runner.rs"]
pub mod runner;
#[path = "torture_support/shard.rs"]
pub mod shard;

/// Cases per run (about 11 s in a release build).
const CASES: usize = 600;
/// Lookups one case may make: 60 estimator and sampler calls (the bidirectional estimator's
/// two walks counted as one call with twice the room below), each walk at most `2^20`
/// majorant optical depth per piece (`track::MAX_MAJORANT_DEPTH`) over at most 12 pieces
/// (a 4^3 majorant grid), with room for the Poisson spread.
const LOOKUP_BUDGET: u64 = 63 * 12 * (1 << 21);

thread_local! {
    /// Lookups and nanoseconds per (medium kind, estimator), when profiling is on.
    static PROFILE: std::cell::RefCell<Option<Profile>> = const { std::cell::RefCell::new(None) };
}

/// Lookups and nanoseconds per (medium kind, estimator or sampler).
pub type Profile = std::collections::BTreeMap<(&'static str, &'static str), (u64, u64)>;

/// Adds the lookups and nanoseconds of `from` to `into`, key by key.
pub fn add_profile(into: &mut Profile, from: Profile) {
    for (key, (lookups, ns)) in from {
        let e = into.entry(key).or_default();
        e.0 += lookups;
        e.1 += ns;
    }
}

/// Start recording a [`Profile`] on this thread (the example's `--profile`).
pub fn start_profile() {
    PROFILE.with(|p| *p.borrow_mut() = Some(Profile::new()));
}

/// The profile recorded on this thread since [`start_profile`].
pub fn take_profile() -> Profile {
    PROFILE.with(|p| p.borrow_mut().take().unwrap_or_default())
}

/// Run `f` and add its lookups and time to the profile under `(kind, name)`, if profiling.
fn profiled<M: Medium, T>(
    kind: &'static str,
    name: &'static str,
    m: &Counting<M>,
    f: impl FnOnce() -> T,
) -> T {
    let on = PROFILE.with(|p| p.borrow().is_some());
    if !on {
        return f();
    }
    let (before, start) = (m.counts().lookups, std::time::Instant::now());
    let out = f();
    let ns = start.elapsed().as_nanos() as u64;
    let lookups = m.counts().lookups - before;
    PROFILE.with(|p| {
        if let Some(p) = p.borrow_mut().as_mut() {
            let e = p.entry((kind, name)).or_default();
            e.0 += lookups;
            e.1 += ns;
        }
    });
    out
}

/// A whole number in `lo..hi`.
fn pick(rng: &mut Pcg64Mcg, lo: u64, hi: u64) -> u64 {
    lo + rng.next_u64() % (hi - lo)
}

fn log_uniform(rng: &mut Pcg64Mcg, lo: f32, hi: f32) -> f32 {
    (lo.ln() + uniform(rng) * (hi.ln() - lo.ln())).exp()
}

fn random_box(rng: &mut Pcg64Mcg) -> Aabb {
    let size = Vec3::new(
        log_uniform(rng, 1e-4, 1e4),
        log_uniform(rng, 1e-4, 1e4),
        log_uniform(rng, 1e-4, 1e4),
    );
    let centre = match pick(rng, 0, 3) {
        0 => Vec3::ZERO,
        1 => Vec3::splat(log_uniform(rng, 1.0, 1e6)),
        _ => Vec3::new(uniform(rng), uniform(rng), uniform(rng)) * 10.0,
    };
    Aabb::new(centre - size * 0.5, centre + size * 0.5).unwrap_or(Aabb::UNIT)
}

fn random_coefficient(rng: &mut Pcg64Mcg) -> f32 {
    match pick(rng, 0, 6) {
        0 => 0.0,
        1 => f32::from_bits(pick(rng, 1, 0x0080_0000) as u32), // subnormal
        _ => log_uniform(rng, 1e-30, 1e30),
    }
}

/// A ray meeting `b` in one of the awkward ways, or none of them.
fn random_ray(rng: &mut Pcg64Mcg, b: Aabb) -> Ray {
    let e = b.extent();
    let inside = b.min() + Vec3::new(uniform(rng), uniform(rng), uniform(rng)) * e;
    let mut target = inside;
    let mut d = Vec3::new(uniform(rng), uniform(rng), uniform(rng)) * 2.0 - 1.0;
    for a in 0..3 {
        match pick(rng, 0, 8) {
            // On a face, an edge or a corner.
            0 => target[a] = b.min()[a],
            1 => target[a] = b.max()[a],
            // Axis-parallel, with either sign of zero.
            2 => d[a] = 0.0,
            3 => d[a] = -0.0,
            // Grazing.
            4 => d[a] *= 1e-7,
            _ => {}
        }
    }
    if d.length() == 0.0 || !d.is_finite() {
        d = Vec3::X;
    }
    let d = d.normalize();
    let distance = match pick(rng, 0, 4) {
        0 => 0.0,
        1 => log_uniform(rng, 1e5, 1e7),
        _ => log_uniform(rng, 1e-3, 10.0) * e.max_element(),
    };
    Ray::new(target - d * distance, d).unwrap_or(Ray::new(Vec3::ZERO, Vec3::X).unwrap())
}

fn random_t_max(rng: &mut Pcg64Mcg) -> f32 {
    match pick(rng, 0, 9) {
        0 => f32::NAN,
        1 => -1.0,
        2 => -0.0,
        3 => 0.0,
        4 => 1e-30,
        5 => f32::INFINITY,
        6 => log_uniform(rng, 1e5, 1e8),
        _ => log_uniform(rng, 1e-3, 1e3),
    }
}

/// What the checks may assume of a medium's majorants.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Bounds {
    /// They bound `mu_t`: the documented ranges hold.
    Bounding,
    /// They may not (a `StochasticMajorant`): estimates need only be finite.
    Guessed,
}

#[allow(clippy::too_many_arguments)]
fn check_transmittance<M: Medium>(
    name: &str,
    medium: &M,
    ray: &Ray,
    t_max: f32,
    rng: &mut Pcg64Mcg,
    in_unit: bool,
    bounds: Bounds,
    f: impl Fn(&M, &Ray, f32, &mut Pcg64Mcg) -> f32,
) {
    for _ in 0..3 {
        let t = f(medium, ray, t_max, rng);
        assert!(!t.is_nan(), "{name}: NaN on {ray:?}, t_max {t_max}");
        if bounds == Bounds::Guessed {
            assert!(t.is_finite(), "{name}: {t} on {ray:?}, t_max {t_max}");
        } else if in_unit {
            assert!(
                (0.0..=1.0).contains(&t),
                "{name}: {t} outside [0, 1] on {ray:?} {t_max}"
            );
        } else {
            assert!(t >= 0.0, "{name}: {t} < 0 on {ray:?}, t_max {t_max}");
        }
    }
}

fn check_flight(name: &str, flight: FreeFlight, t_max: f32, weight_one: bool) {
    let w = flight.weight();
    assert!(w.is_finite(), "{name}: weight {w}");
    match flight {
        FreeFlight::Collision {
            t,
            coefficients,
            point,
            ..
        } => {
            assert!(
                t >= 0.0 && t <= t_max,
                "{name}: collision at {t}, t_max {t_max}"
            );
            assert!(point.is_finite() && !coefficients.mu_t().is_nan(), "{name}");
            if weight_one {
                assert_eq!(w, 1.0, "{name}");
            }
        }
        FreeFlight::Escape { weight } => {
            if weight_one {
                assert!(
                    weight == 1.0 || weight == 0.0,
                    "{name}: escape weight {weight}"
                );
            }
        }
    }
}

/// One transmittance estimate of a counted medium.
type Estimate<M> = dyn Fn(&Counting<M>, &Ray, f32, &mut Pcg64Mcg) -> f32;

/// Every tracker and sampler (no closed form needed) on one case.
fn torture<M: Medium>(
    label: &str,
    kind: &'static str,
    medium: &Counting<M>,
    ray: &Ray,
    t_max: f32,
    rng: &mut Pcg64Mcg,
    bounds: Bounds,
) -> u64 {
    let before = medium.counts().lookups;
    let tr = |name: &'static str, rng: &mut Pcg64Mcg, in_unit: bool, e: &Estimate<M>| {
        profiled(kind, name, medium, || {
            check_transmittance(
                &format!("{label}: {name}"),
                medium,
                ray,
                t_max,
                rng,
                in_unit,
                bounds,
                e,
            )
        });
    };
    tr("delta", rng, true, &|m, r, t, g| {
        let x = DeltaTracking.transmittance(m, r, t, g);
        assert!(x == 0.0 || x == 1.0);
        x
    });
    tr("ratio", rng, true, &|m, r, t, g| {
        RatioTracking::default().transmittance(m, r, t, g)
    });
    // The majorant pyramid's hierarchical walk (the defaults take its root or its cells).
    tr("ratio, balanced pieces", rng, true, &|m, r, t, g| {
        RatioTracking::default()
            .with_coarseness(Coarseness::BALANCED)
            .transmittance(m, r, t, g)
    });
    tr("residual, balanced pieces", rng, true, &|m, r, t, g| {
        ResidualRatioTracking::default()
            .with_coarseness(Coarseness::BALANCED)
            .transmittance(m, r, t, g)
    });
    tr("ratio, no roulette", rng, true, &|m, r, t, g| {
        RatioTracking::without_roulette().transmittance(m, r, t, g)
    });
    tr("residual", rng, true, &|m, r, t, g| {
        ResidualRatioTracking::default().transmittance(m, r, t, g)
    });
    tr("regular", rng, true, &|m, r, t, g| {
        RegularTracking::default().transmittance(m, r, t, g)
    });
    tr("next-flight", rng, false, &|m, r, t, g| {
        NextFlightRatioTracking::default().transmittance(m, r, t, g)
    });
    tr("power-series CMF", rng, false, &|m, r, t, g| {
        PowerSeriesCmf::default().transmittance(m, r, t, g)
    });
    tr("power-series cumulative", rng, false, &|m, r, t, g| {
        PowerSeriesCumulative.transmittance(m, r, t, g)
    });
    tr("ray marching", rng, true, &|m, r, t, g| {
        RayMarching::new(Steps::Count(8), true)
            .unwrap()
            .transmittance(m, r, t, g)
    });
    // Unbiased ray marching may leave [0, 1] (documented); only NaN is checked.
    profiled(kind, "unbiased ray marching", medium, || {
        for _ in 0..3 {
            let x = UnbiasedRayMarching::default().transmittance(medium, ray, t_max, rng);
            assert!(!x.is_nan(), "{label}: unbiased ray marching NaN");
        }
    });
    tr("power-series next-flight", rng, false, &|m, r, t, g| {
        PowerSeriesNextFlight.transmittance(m, r, t, g)
    });
    tr("unidirectional", rng, false, &|m, r, t, g| {
        Unidirectional.transmittance(m, r, t, g)
    });
    tr("bidirectional", rng, false, &|m, r, t, g| {
        Bidirectional.transmittance(m, r, t, g)
    });
    // Debiased and shadow-ray marching are signed (documented); only NaN is checked. The
    // jackknife lies in [-1/2, 1].
    for _ in 0..3 {
        profiled(kind, "debiased ray marching", medium, || {
            let x = DebiasedRayMarching::default().transmittance(medium, ray, t_max, rng);
            assert!(!x.is_nan(), "{label}: debiased ray marching NaN");
        });
        profiled(kind, "shadow-ray marching", medium, || {
            let x = ShadowRayMarching::default().transmittance(medium, ray, t_max, rng);
            assert!(!x.is_nan(), "{label}: shadow-ray marching NaN");
        });
        profiled(kind, "jackknife ray marching", medium, || {
            let x = JackknifeRayMarching::default().transmittance(medium, ray, t_max, rng);
            assert!((-0.5..=1.0).contains(&x), "{label}: jackknife {x}");
        });
    }
    let flight = |name: &'static str,
                  weight_one: bool,
                  rng: &mut Pcg64Mcg,
                  sample: &dyn Fn(&mut Pcg64Mcg) -> FreeFlight| {
        profiled(kind, name, medium, || {
            check_flight(label, sample(rng), t_max, weight_one)
        });
    };
    for _ in 0..3 {
        flight("delta flight", true, rng, &|g| {
            DeltaFlight.sample(medium, ray, t_max, g)
        });
        flight("weighted delta flight", false, rng, &|g| {
            WeightedDeltaTracking::default().sample(medium, ray, t_max, g)
        });
        flight("decomposition flight", false, rng, &|g| {
            DecompositionTracking::default().sample(medium, ray, t_max, g)
        });
    }
    let lookups = medium.counts().lookups - before;
    assert!(
        lookups <= LOOKUP_BUDGET,
        "{label}: {lookups} lookups on {ray:?}, t_max {t_max}"
    );
    lookups
}

/// [`torture`] on a medium whose majorants bound it, counted.
fn bounded<M: Medium>(
    label: &str,
    kind: &'static str,
    medium: M,
    ray: &Ray,
    t_max: f32,
    rng: &mut Pcg64Mcg,
) -> u64 {
    torture(
        label,
        kind,
        &Counting::new(medium),
        ray,
        t_max,
        rng,
        Bounds::Bounding,
    )
}

/// The closed-form estimator and sampler on a medium with an optical depth.
fn torture_analytic<M: OpticalDepth>(
    label: &str,
    medium: &M,
    ray: &Ray,
    t_max: f32,
    rng: &mut Pcg64Mcg,
) {
    let t = Analytic.transmittance(medium, ray, t_max, rng);
    assert!(
        (0.0..=1.0).contains(&t),
        "{label}: analytic {t} on {ray:?}, t_max {t_max}"
    );
    check_flight(
        label,
        AnalyticFlight.sample(medium, ray, t_max, rng),
        t_max,
        true,
    );
}

/// What one case was: its medium kind, its `t_max`, and the lookups it made.
#[derive(Clone, Copy, Debug)]
pub struct CaseInfo {
    /// One of [`KINDS`].
    pub kind: &'static str,
    /// The case's `t_max`.
    pub t_max: f32,
    /// Lookups over every estimator and sampler.
    pub lookups: u64,
}

/// The medium kinds, in the order cases cycle through them.
pub const KINDS: [&str; 8] = [
    "homogeneous",
    "procedural",
    "grid",
    "fog",
    "nearest grid",
    "sparse grid",
    "transformed grid",
    "stochastic majorant",
];

/// Random voxels: vacuum, subnormal, spiky (`1e-10` to `1e10`) or ordinary.
fn random_voxels(rng: &mut Pcg64Mcg, n: usize) -> Vec<f32> {
    (0..n * n * n)
        .map(|_| match pick(rng, 0, 4) {
            0 => 0.0,
            1 => f32::from_bits(pick(rng, 1, 0x0080_0000) as u32),
            2 => log_uniform(rng, 1e-10, 1e10),
            _ => uniform(rng),
        })
        .collect()
}

/// A random `n^3` grid (`n` in `1..=max_n`) in `b` with the given interpolation, under a
/// random majorant resolution from one cell to the voxels' own; `None` where refused.
fn random_grid(
    rng: &mut Pcg64Mcg,
    b: Aabb,
    max_n: u64,
    interpolation: Interpolation,
) -> Option<Grid> {
    let n = pick(rng, 1, max_n + 1) as usize;
    let voxels = random_voxels(rng, n);
    let scale = DensityScale::new(uniform(rng), log_uniform(rng, 1e-3, 1e3)).ok()?;
    let grid = Grid::new([n; 3], voxels, b, scale)
        .ok()?
        .with_interpolation(interpolation);
    let m = pick(rng, 1, n as u64 + 1) as usize;
    grid.with_majorant_resolution([m; 3]).ok()
}

/// A random invertible affine map: scale `1e-3` to `1e3` per axis, a rotation, sometimes a
/// shear, a translation up to `1e6`.
fn random_affine(rng: &mut Pcg64Mcg) -> glam::Affine3A {
    use glam::{Affine3A, Quat};
    let scale = Vec3::new(
        log_uniform(rng, 1e-3, 1e3),
        log_uniform(rng, 1e-3, 1e3),
        log_uniform(rng, 1e-3, 1e3),
    );
    let axis = Vec3::new(uniform(rng), uniform(rng), uniform(rng)) * 2.0 - 1.0;
    let rotation =
        Quat::from_axis_angle(axis.try_normalize().unwrap_or(Vec3::Z), 7.0 * uniform(rng));
    let translation = match pick(rng, 0, 3) {
        0 => Vec3::ZERO,
        1 => Vec3::splat(log_uniform(rng, 1.0, 1e6)),
        _ => Vec3::new(uniform(rng), uniform(rng), uniform(rng)) * 10.0,
    };
    let mut map = Affine3A::from_scale_rotation_translation(scale, rotation, translation);
    if pick(rng, 0, 3) == 0 {
        map.matrix3.y_axis += map.matrix3.x_axis * (uniform(rng) * 2.0 - 1.0);
    }
    map
}

/// A random interpolation.
fn random_interpolation(rng: &mut Pcg64Mcg) -> Interpolation {
    if pick(rng, 0, 2) == 0 {
        Interpolation::Trilinear
    } else {
        Interpolation::Nearest
    }
}

/// Case number `case`: draws its medium, ray and `t_max` from `rng` (the case's own,
/// [`runner::case_rng`]) and runs every
/// estimator and sampler on it, panicking at the first violation; `None` where the random
/// constructor arguments were refused (a typed error).
pub fn run_case(case: usize, rng: &mut Pcg64Mcg) -> Option<CaseInfo> {
    let b = random_box(rng);
    let ray = random_ray(rng, b);
    let t_max = random_t_max(rng);
    let label = format!("case {case}");
    let kind = KINDS[case % KINDS.len()];
    let lookups = match case % KINDS.len() {
        0 => {
            let (a, s) = (random_coefficient(rng), random_coefficient(rng));
            let m = if pick(rng, 0, 4) == 0 {
                Homogeneous::unbounded(a, s)
            } else {
                Homogeneous::bounded(a, s, b)
            }
            .ok()?;
            torture_analytic(&label, &m, &ray, t_max, rng);
            bounded(&label, kind, m, &ray, t_max, rng)
        }
        1 => {
            let m = random_procedural(rng, b)?;
            bounded(&label, kind, m, &ray, t_max, rng)
        }
        2 => {
            let grid = random_grid(rng, b, 4, Interpolation::Trilinear)?;
            bounded(&label, kind, grid, &ray, t_max, rng)
        }
        3 => {
            let a = log_uniform(rng, 1e-6, 1e3);
            let falloff = (uniform(rng) * 2.0 - 1.0) * log_uniform(rng, 1e-3, 10.0);
            let (h0, h1) = (b.min().y, b.max().y);
            let fog = ExponentialFog::new(a, falloff, uniform(rng), h0, h1).ok()?;
            torture_analytic(&label, &fog, &ray, t_max, rng);
            bounded(&label, kind, fog, &ray, t_max, rng)
        }
        4 => {
            let grid = random_grid(rng, b, 6, Interpolation::Nearest)?;
            bounded(&label, kind, grid, &ray, t_max, rng)
        }
        5 => {
            let interpolation = random_interpolation(rng);
            let dense = random_grid(rng, b, 12, interpolation)?;
            let m = dense.majorant_grid().resolution();
            let sparse = SparseGrid::from_dense(&dense)
                .with_majorant_resolution(m)
                .ok()?;
            bounded(&label, kind, sparse, &ray, t_max, rng)
        }
        6 => {
            // The grid in the unit box, placed by a random map; the ray aimed at the placed
            // box's corners, faces and edges as at any other box.
            let interpolation = random_interpolation(rng);
            let grid = random_grid(rng, Aabb::UNIT, 4, interpolation)?;
            let map = random_affine(rng);
            let placed = Transformed::new(grid, map).ok()?;
            let world = Aabb::new(
                map.transform_point3(Vec3::ZERO)
                    .min(map.transform_point3(Vec3::ONE)),
                map.transform_point3(Vec3::ZERO)
                    .max(map.transform_point3(Vec3::ONE)),
            )
            .unwrap_or(b);
            let ray = random_ray(rng, world);
            bounded(&label, kind, placed, &ray, t_max, rng)
        }
        _ => {
            let m = random_procedural(rng, b)?;
            let samples = pick(rng, 1, 9) as u32;
            let guessed = StochasticMajorant::new(
                m,
                samples,
                0.5 + 2.0 * uniform(rng),
                random_coefficient(rng),
            )
            .ok()?;
            torture(
                &label,
                kind,
                &Counting::new(guessed),
                &ray,
                t_max,
                rng,
                Bounds::Guessed,
            )
        }
    };
    Some(CaseInfo {
        kind,
        t_max,
        lookups,
    })
}

/// A random procedural medium in `b`: a constant density under a declared bound from
/// `1e-20` to `1e20`.
fn random_procedural(
    rng: &mut Pcg64Mcg,
    b: Aabb,
) -> Option<Procedural<impl Fn(Vec3) -> f32 + use<>>> {
    let scale = DensityScale::new(random_coefficient(rng), random_coefficient(rng)).ok()?;
    let max = log_uniform(rng, 1e-20, 1e20);
    let value = max * uniform(rng);
    Procedural::new(move |_| value, b, max, scale).ok()
}

/// The suite's seed.
pub const SEED: u128 = 0x7047_7572;

#[test]
fn random_extreme_cases_terminate_without_nan_within_the_documented_ranges() {
    let run = runner::run_cases(0..CASES, 2, None, false, &|_| {});
    let tally = &run.tally;
    assert_eq!(tally.cases, CASES as u64);
    assert_eq!(tally.failed(), 0, "{}", tally.table());
    // (Cases whose random constructor arguments were refused are skipped; most are not.)
    println!(
        "TORTURE: {} of {CASES} cases in {:?}",
        CASES as u64 - tally.skipped,
        run.elapsed
    );
}

/// Each case is seeded from its number: the table of outcomes is the same on one thread
/// and on three (cases handed out in blocks, in whatever order the threads take them).
#[test]
fn the_tally_does_not_depend_on_the_number_of_threads() {
    let one = runner::run_cases(600..660, 1, None, false, &|_| {});
    let three = runner::run_cases(600..660, 3, None, false, &|_| {});
    assert_eq!(one.cases, 600..660);
    assert_eq!(one.tally, three.tally);
    assert_eq!(one.tally.table(), three.tally.table());
    assert!(one.tally.rows.values().map(|r| r.cases).sum::<u64>() > 30);
}

/// The long run in shards: cases `0..32` and `32..72` (on different thread counts), each
/// written as text and read back, merge into exactly the tally of one run over `0..72`,
/// as does `0..32` extended by `32..72` (the checkpoints of one long run), and a merge
/// refuses shards that leave a gap or ran other code.
#[test]
fn shards_merge_into_the_tally_of_one_run() {
    use shard::Shard;
    let whole = runner::run_cases(0..72, 2, None, false, &|_| {});
    let first = Shard::of(
        &runner::run_cases(0..32, 1, None, false, &|_| {}),
        1,
        "c".into(),
    );
    let second = Shard::of(
        &runner::run_cases(32..72, 2, None, false, &|_| {}),
        2,
        "c".into(),
    );
    let read = |s: &Shard| Shard::parse(&s.to_text()).expect("a shard reads back");
    assert_eq!(read(&first).tally, first.tally);
    let merged = Shard::merge(vec![read(&second), read(&first)]).unwrap();
    assert_eq!(merged.cases, 0..72);
    assert_eq!(merged.tally, whole.tally);
    assert_eq!(merged.tally.table(), whole.tally.table());
    assert!(
        Shard::merge(vec![second.clone()]).is_err(),
        "a gap before case 32"
    );
    // The long run's checkpoints: a shard extended chunk by chunk is the merged shard.
    let mut grown = first.clone();
    grown.append(second.clone()).unwrap();
    assert_eq!(grown.tally, whole.tally);
    assert!(grown.append(second.clone()).is_err(), "cases 32..72 again");
    let other = Shard {
        code: "d".into(),
        ..second
    };
    assert!(
        Shard::merge(vec![first, other]).is_err(),
        "shards of other code"
    );
    // Every t_max class the runner tallies reads back.
    for t in [f32::NAN, -1.0, 0.0, 1e-4, 1.0, 1e5, f32::INFINITY] {
        assert!(shard::CLASSES.contains(&runner::class(t)));
    }
}
