//! The majorant pyramid (`MajorantTree`) and its hierarchical DDA: pieces ordered, covering and
//! conservative against the flat grid's cells on random, axis-parallel (signed zeros), grazing
//! and empty-region rays with finite and infinite `t_max`; every estimator z-tested on it
//! against an independent quadrature of the trilinear field; zero majorant violations under
//! the `debug-checks` feature.

mod blocky_support;
mod modern_transmittance_support;

use glam::Vec3;
use modern_transmittance_support::{Counted, assert_unbiased_within, run, unbiased};
use rand_pcg::Pcg64Mcg;
use volumetrics::distance::{DeltaFlight, DistanceSampler, FreeFlight};
use volumetrics::medium::{Coarseness, DensityScale, Grid, MajorantSegment};
use volumetrics::random::uniform;
use volumetrics::stats::MeanVariance;
use volumetrics::transmittance::{
    DebiasedRayMarching, DeltaTracking, RatioTracking, ResidualRatioTracking, ShadowRayMarching,
    TransmittanceEstimator,
};
use volumetrics::{Medium, Ray};

/// A 24^3 grid in `[-1, 1]^3`: empty for `x < 0` (a vacuum half), a uniform block, and a
/// hashed field elsewhere.
fn grid(majorant_resolution: [usize; 3]) -> Grid {
    blocky_support::blocky(DensityScale::new(0.3, 0.9).unwrap())
        .with_majorant_resolution(majorant_resolution)
        .unwrap()
}

const COARSENESSES: [f32; 5] = [1e-30, 0.25, 1.0, 8.0, f32::INFINITY];

/// Random rays from around the box, a third with one or two components `+-0.0`, a few on
/// planes that are node faces at every level (`x = 0`, `y = 0.5`).
fn rays(n: usize, seed: u128) -> Vec<Ray> {
    let mut rng = Pcg64Mcg::new(seed);
    let mut u = move || uniform(&mut rng);
    let mut out = Vec::new();
    for i in 0..n {
        let mut o = Vec3::new(u(), u(), u()) * 4.0 - 2.0;
        let mut d = Vec3::new(u(), u(), u()) - 0.5;
        match i % 6 {
            0 => d[i % 3] = if i % 4 == 0 { 0.0 } else { -0.0 },
            1 => {
                d[(i + 1) % 3] = 0.0;
                d[(i + 2) % 3] = -0.0;
            }
            2 => {
                o.x = 0.0;
                d.x = if i % 4 == 0 { 0.0 } else { -0.0 };
            }
            3 => o.y = 0.5,
            _ => {}
        }
        if let Ok(ray) = Ray::new(o, d) {
            out.push(ray);
        }
    }
    out
}

/// Pieces in order, non-empty, non-overlapping.
fn assert_ordered(pieces: &[MajorantSegment], t_min: f32, t_max: f32, what: &str) {
    for p in pieces {
        assert!(p.t_min < p.t_max, "{what}: empty piece {p:?}");
        assert!(
            p.t_min >= t_min && p.t_max <= t_max,
            "{what}: {p:?} outside"
        );
        assert!(
            p.minorant <= p.majorant && p.majorant > 0.0,
            "{what}: {p:?}"
        );
    }
    for w in pieces.windows(2) {
        assert!(
            w[0].t_max <= w[1].t_min,
            "{what}: {:?} then {:?}",
            w[0],
            w[1]
        );
    }
}

/// The flat grid's pieces at FINEST against the tree's at `coarseness`: every flat piece's
/// stretch (less `slack` at each end, the two walks' face distances differ by rounding) lies
/// under tree pieces whose majorant is at least and minorant at most the flat one's.
fn assert_covers(flat: &[MajorantSegment], tree: &[MajorantSegment], slack: f32, what: &str) {
    for f in flat {
        let (a, b) = (f.t_min + slack, f.t_max - slack);
        if a >= b {
            continue;
        }
        let mut covered = 0.0f64;
        for t in tree.iter().filter(|t| t.t_max > a && t.t_min < b) {
            assert!(
                t.majorant >= f.majorant && t.minorant <= f.minorant,
                "{what}: {t:?} does not bound {f:?}"
            );
            covered += (t.t_max.min(b) - t.t_min.max(a)) as f64;
        }
        let need = (b - a) as f64;
        assert!(
            covered >= need * (1.0 - 1e-5),
            "{what}: {f:?} covered {covered} of {need}"
        );
    }
}

#[test]
fn pieces_are_ordered_covering_and_conservative() {
    let mut checked = 0;
    for resolution in [[12, 12, 12], [8, 8, 8], [5, 3, 7], [1, 7, 2], [24, 24, 24]] {
        let g = grid(resolution);
        assert!(g.majorant_grid().is_hierarchical());
        let flat_grid = g.clone().with_majorant_hierarchy(false);
        let root = g.majorant_grid().tree().root();
        assert_eq!(root.majorant, g.majorant_grid().max_majorant());
        for (i, ray) in rays(600, 11).iter().enumerate() {
            let (t_min, t_max) = if i % 3 == 0 {
                (0.0, f32::INFINITY)
            } else {
                (0.1 * (i % 7) as f32, 0.5 + (i % 11) as f32 * 0.4)
            };
            let flat: Vec<_> = g.majorants(ray, t_min, t_max).collect();
            let slack = 1e-5 * (1.0 + t_min.abs() + flat.last().map_or(0.0, |p| p.t_max.abs()));
            for c in COARSENESSES {
                let coarseness = Coarseness::new(c).unwrap();
                let what = format!("{resolution:?} ray {i} c {c}");
                let tree: Vec<_> = g.majorants_with(ray, t_min, t_max, coarseness).collect();
                assert_ordered(&tree, t_min, t_max, &what);
                assert_covers(&flat, &tree, slack, &what);
                // Without the pyramid every coarseness is the flat walk.
                let off: Vec<_> = flat_grid
                    .majorants_with(ray, t_min, t_max, coarseness)
                    .collect();
                assert_eq!(off, flat, "{what}: flat grid");
                // The single-piece fast path agrees with the iterator.
                if let Some(single) = g.single_majorant_with(ray, t_min, t_max, coarseness) {
                    assert_eq!(single.into_iter().collect::<Vec<_>>(), tree, "{what}");
                }
                // Conservative where it matters: at points inside each piece (interior
                // points, the pieces' promise; end points may round outside the box).
                for p in &tree {
                    let end = p.t_max.min(p.t_min + 4.0);
                    for k in 1..8 {
                        let t = p.t_min + (end - p.t_min) * k as f32 / 8.0;
                        let mu = g.coefficients(ray.at(t)).mu_t();
                        assert!(
                            mu <= p.majorant && (mu >= p.minorant || mu == 0.0),
                            "{what}: mu_t {mu} at {t} outside {p:?}"
                        );
                    }
                }
                if c == f32::INFINITY {
                    assert!(tree.len() <= 1, "{what}: coarsest gives {tree:?}");
                    if let Some(p) = tree.first() {
                        assert_eq!((p.majorant, p.minorant), (root.majorant, root.minorant));
                    }
                }
                if c == 1e-30 {
                    // Only nodes of equal cells merge: the flat grid's pieces, bound for bound.
                    let bounds = |v: &[MajorantSegment], s: f32| -> Vec<(f32, f32)> {
                        v.iter()
                            .filter(|p| p.length() > s)
                            .map(|p| (p.majorant, p.minorant))
                            .collect()
                    };
                    let (a, b) = (bounds(&flat, 4.0 * slack), bounds(&tree, 4.0 * slack));
                    if a.len() == b.len() {
                        assert_eq!(a, b, "{what}");
                    }
                }
                checked += 1;
            }
        }
    }
    assert!(checked > 10_000, "{checked}");
}

#[test]
fn empty_and_uniform_regions_are_one_piece_or_none() {
    let g = grid([12; 3]);
    // Through the vacuum half (x < 0) only: no piece at the finest coarseness (coarser ones
    // may take a node that is part vacuum, where its spread allows).
    for d in [
        Vec3::Y,
        Vec3::new(0.0, 0.3, 1.0),
        Vec3::new(-0.0, -1.0, 0.2),
    ] {
        let ray = Ray::new(Vec3::new(-0.5, -3.0 * d.y.signum(), -0.2), d).unwrap();
        let c = Coarseness::new(1e-30).unwrap();
        assert_eq!(g.majorants_with(&ray, 0.0, f32::INFINITY, c).count(), 0);
        let all: Vec<_> = g
            .majorants_with(&ray, 0.0, f32::INFINITY, Coarseness::COARSEST)
            .collect();
        assert!(all.len() <= 1);
    }
    // Along the uniform block (x in [0, 1], y, z in [-1, -1/3]), inside its footprint:
    // one constant piece at the finest coarseness through its interior cells.
    let ray = Ray::new(Vec3::new(0.3, -0.75, -0.75), Vec3::X).unwrap();
    let pieces: Vec<_> = g
        .majorants_with(&ray, 0.0, 0.4, Coarseness::new(1e-30).unwrap())
        .collect();
    assert_eq!(pieces.len(), 1, "{pieces:?}");
    assert!(pieces[0].is_constant());
}

/// `tau` by the composite midpoint rule with 2^18 intervals over `[0, t]` clipped to the box
/// (the trilinear field is piecewise smooth: `O(h^2)`, far below the tests' sigma).
fn quadrature_tau(g: &Grid, ray: &Ray, t_max: f32) -> f64 {
    let Some((a, b)) = g.bounds().clip(ray, 0.0, t_max) else {
        return 0.0;
    };
    let (a, b) = (a as f64, b as f64);
    let n = 1 << 18;
    let h = (b - a) / n as f64;
    (0..n)
        .map(|i| {
            g.coefficients(ray.at((a + (i as f64 + 0.5) * h) as f32))
                .mu_t() as f64
                * h
        })
        .sum()
}

fn z_rays() -> Vec<(&'static str, Ray, f32)> {
    let ray = |o: [f32; 3], d: [f32; 3]| Ray::new(Vec3::from(o), Vec3::from(d)).unwrap();
    vec![
        ("oblique", ray([-2.0, 0.1, 0.2], [1.0, 0.13, -0.07]), 5.0),
        (
            "oblique, t_max = inf",
            ray([2.0, -1.7, -0.4], [-1.0, 1.0, 0.3]),
            f32::INFINITY,
        ),
        (
            "axis-parallel, -0.0",
            ray([0.6, -2.0, 0.25], [-0.0, 1.0, 0.0]),
            f32::INFINITY,
        ),
        (
            "on the x = 0 node face",
            ray([0.0, -2.0, -0.5], [0.0, 1.0, 0.5]),
            6.0,
        ),
        (
            "starts inside, ends inside",
            ray([0.45, 0.1, -0.9], [0.2, 0.7, 0.6]),
            1.3,
        ),
        (
            "empty half only",
            ray([-0.5, -2.0, 0.1], [0.0, 1.0, 0.3]),
            f32::INFINITY,
        ),
    ]
}

/// `n` escape indicators of delta-tracking free flights: their mean is `T`.
fn escapes(g: &Counted<Grid>, ray: &Ray, t_max: f32, n: u32, seed: u128) -> MeanVariance {
    let mut rng = Pcg64Mcg::new(seed);
    (0..n)
        .map(|_| match DeltaFlight.sample(g, ray, t_max, &mut rng) {
            FreeFlight::Escape { weight } => weight as f64,
            _ => 0.0,
        })
        .collect()
}

/// One estimate of a configured estimator on a fixed medium and ray.
type Estimate<'a> = Box<dyn Fn(&mut Pcg64Mcg) -> f32 + 'a>;

#[test]
fn every_estimator_is_unbiased_on_the_pyramid() {
    let g = grid([12; 3]);
    let medium = Counted::new(g.clone());
    for (r, (label, ray, t_max)) in z_rays().into_iter().enumerate() {
        let truth = (-quadrature_tau(&g, &ray, t_max)).exp();
        let pieces: Vec<_> = g.majorants(&ray, 0.0, t_max).collect();
        let mu_max = g.majorant_grid().max_majorant() as f64;
        let t_end = pieces.last().map_or(0.0, |p| p.t_max) as f64;
        let resolution =
            4.0 * truth * (pieces.len() + 2) as f64 * mu_max * f32::EPSILON as f64 * t_end.max(1.0);
        let extra: Vec<(&str, Estimate<'_>)> = vec![
            (
                "delta",
                Box::new(|rng: &mut Pcg64Mcg| {
                    DeltaTracking.transmittance(&medium, &ray, t_max, rng)
                }),
            ),
            (
                "ratio",
                Box::new(|rng: &mut Pcg64Mcg| {
                    RatioTracking::default().transmittance(&medium, &ray, t_max, rng)
                }),
            ),
            (
                "ratio, BALANCED",
                Box::new(|rng: &mut Pcg64Mcg| {
                    RatioTracking::without_roulette()
                        .with_coarseness(Coarseness::BALANCED)
                        .transmittance(&medium, &ray, t_max, rng)
                }),
            ),
            (
                "ratio, 0.25",
                Box::new(|rng: &mut Pcg64Mcg| {
                    RatioTracking::without_roulette()
                        .with_coarseness(Coarseness::new(0.25).unwrap())
                        .transmittance(&medium, &ray, t_max, rng)
                }),
            ),
            (
                "residual ratio, BALANCED (no roulette)",
                Box::new(|rng: &mut Pcg64Mcg| {
                    ResidualRatioTracking::default()
                        .with_roulette(None)
                        .with_coarseness(Coarseness::BALANCED)
                        .transmittance(&medium, &ray, t_max, rng)
                }),
            ),
            (
                "residual ratio",
                Box::new(|rng: &mut Pcg64Mcg| {
                    ResidualRatioTracking::default().transmittance(&medium, &ray, t_max, rng)
                }),
            ),
            (
                "debiased ray marching",
                Box::new(|rng: &mut Pcg64Mcg| {
                    DebiasedRayMarching::default().transmittance(&medium, &ray, t_max, rng)
                }),
            ),
            (
                "shadow-ray marching",
                Box::new(|rng: &mut Pcg64Mcg| {
                    ShadowRayMarching::default().transmittance(&medium, &ray, t_max, rng)
                }),
            ),
        ];
        for (i, (name, f)) in extra.iter().enumerate() {
            let mut rng = Pcg64Mcg::new((1000 * r + i) as u128);
            let values: MeanVariance = (0..10_000).map(|_| f(&mut rng) as f64).collect();
            assert_unbiased_within(&format!("{label} / {name}"), &values, truth, resolution);
        }
        let values = escapes(&medium, &ray, t_max, 10_000, 77 + r as u128);
        assert_unbiased_within(
            &format!("{label} / delta flight"),
            &values,
            truth,
            resolution,
        );
        for (i, (name, estimator)) in unbiased().iter().enumerate() {
            let (values, _) = run(
                estimator,
                &medium,
                &ray,
                t_max,
                10_000,
                (100 * r + i) as u128,
            );
            assert_unbiased_within(&format!("{label} / {name}"), &values, truth, resolution);
        }
    }
}

#[cfg(feature = "debug-checks")]
#[test]
fn no_majorant_violations_on_the_pyramid() {
    use volumetrics::checks::{majorant_violations, reset_majorant_violations};
    reset_majorant_violations();
    let g = grid([12; 3]);
    let mut rng = Pcg64Mcg::new(5);
    for ray in rays(400, 3) {
        for c in COARSENESSES {
            let tracker =
                RatioTracking::without_roulette().with_coarseness(Coarseness::new(c).unwrap());
            let _ = tracker.transmittance(&g, &ray, f32::INFINITY, &mut rng);
            let _ = DeltaTracking.transmittance(&g, &ray, 3.0, &mut rng);
        }
    }
    assert_eq!(majorant_violations(), 0);
}

/// The object-safe medium and the fixed-coarseness wrapper forward the coarseness queries:
/// `&dyn DynMedium` yields the grid's own pieces at every coarseness (it fell back to the
/// finest before), and `AtCoarseness` yields them at its own whatever is asked.
#[test]
fn wrappers_forward_the_coarseness() {
    use volumetrics::medium::{AtCoarseness, DynMedium};
    let g = grid([12; 3]);
    let boxed: Box<dyn DynMedium> = Box::new(g.clone());
    let dynamic: &dyn DynMedium = &*boxed;
    let mut compared = 0;
    for (i, ray) in rays(200, 5).iter().enumerate() {
        let t_max = if i % 2 == 0 { f32::INFINITY } else { 1.5 };
        for c in COARSENESSES {
            let coarseness = Coarseness::new(c).unwrap();
            for coarseness in [coarseness, coarseness.keeping_constant()] {
                let own: Vec<_> = g.majorants_with(ray, 0.0, t_max, coarseness).collect();
                let via: Vec<_> = dynamic
                    .majorants_with(ray, 0.0, t_max, coarseness)
                    .collect();
                assert_eq!(own, via, "ray {i} {coarseness:?}");
                assert_eq!(
                    g.single_majorant_with(ray, 0.0, t_max, coarseness),
                    dynamic.single_majorant_with(ray, 0.0, t_max, coarseness)
                );
                let fixed = AtCoarseness::new(&g, coarseness);
                let forced: Vec<_> = fixed
                    .majorants_with(ray, 0.0, t_max, Coarseness::FINEST)
                    .collect();
                assert_eq!(own, forced, "ray {i} {coarseness:?}");
                compared += usize::from(!own.is_empty());
            }
        }
    }
    assert!(compared > 400, "{compared}");
}
