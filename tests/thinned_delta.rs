//! Delta tracking thinned by a majorant grid's point majorants (`DeltaTracking` and
//! `DeltaFlight` on a grid with several majorant cells and its pyramid): the same decisions as
//! delta tracking under the one global bound, draw for draw, so the same estimate bit for bit
//! as on a one-cell majorant grid of the same data, with the lookups of the fine cells only;
//! and no lookup above its cell's bound (`debug-checks`).

mod blocky_support;

use glam::Vec3;
use rand_pcg::Pcg64Mcg;
use volumetrics::counting::Counting;
use volumetrics::distance::{
    DecompositionTracking, DeltaFlight, DistanceSampler, EventProbabilities, WeightedDeltaTracking,
};
use volumetrics::medium::{Coarseness, DensityScale, Grid, Interpolation, Medium, SparseGrid};
use volumetrics::random::uniform;
use volumetrics::scenes::{high_contrast, smooth_cloud};
use volumetrics::transmittance::{DeltaTracking, TransmittanceEstimator};
use volumetrics::{Aabb, Ray};

fn blocky() -> Grid {
    blocky_support::blocky(DensityScale::new(0.3, 2.7).unwrap())
}

/// Each scene at its default-like majorant grid (several cells and the pyramid) and the same
/// data under one global cell.
fn scenes() -> Vec<(&'static str, Grid, Grid)> {
    [
        ("blocky", blocky(), [8; 3]),
        ("smooth cloud", smooth_cloud(32), [16; 3]),
        ("high contrast", high_contrast(32), [16; 3]),
        (
            "high contrast, 5 x 3 x 7 cells",
            high_contrast(32),
            [5, 3, 7],
        ),
    ]
    .into_iter()
    .map(|(name, g, cells)| {
        let global = g.clone().with_majorant_resolution([1; 3]).unwrap();
        (name, g.with_majorant_resolution(cells).unwrap(), global)
    })
    .collect()
}

/// Rays from around the box toward random points of it, some with components `+-0.0`, some
/// starting inside, some on cell faces (`x = 0`, `y = 0.5` for the unit and `[-1, 1]` boxes).
fn rays(bounds: Aabb, n: usize, seed: u128) -> Vec<Ray> {
    let (lo, size) = (bounds.min(), bounds.extent());
    let mut rng = Pcg64Mcg::new(seed);
    let mut u = move || uniform(&mut rng);
    (0..n)
        .filter_map(|i| {
            let target = lo + Vec3::new(u(), u(), u()) * size;
            let mut o = if i % 5 == 4 {
                lo + Vec3::new(u(), u(), u()) * size
            } else {
                lo + (Vec3::new(u(), u(), u()) * 3.0 - 1.0) * size
            };
            let mut d = target - o;
            match i % 7 {
                0 => d[i % 3] = if i % 2 == 0 { 0.0 } else { -0.0 },
                1 => o.x = lo.x + 0.5 * size.x,
                2 => o.y = lo.y + 0.25 * size.y,
                _ => {}
            }
            Ray::new(o, d).ok()
        })
        .collect()
}

/// One sampler's flight from the same seed on the grid (bare, four lanes at a time), on the
/// exact counter of it (one at a time) and on the one-cell grid: all three the same.
fn same_flights<M: Medium, S>(
    sampler: &S,
    grid: &M,
    fine: &Counting<&M>,
    one: &Counting<&M>,
    ray: &Ray,
    t_max: f32,
    seed: u128,
) where
    S: std::fmt::Debug + DistanceSampler<M> + for<'a> DistanceSampler<Counting<&'a M>>,
{
    let plain = sampler.sample(one, ray, t_max, &mut Pcg64Mcg::new(seed));
    let thinned = sampler.sample(fine, ray, t_max, &mut Pcg64Mcg::new(seed));
    let bare = sampler.sample(grid, ray, t_max, &mut Pcg64Mcg::new(seed));
    assert_eq!(thinned, plain, "{sampler:?} t_max {t_max} seed {seed}");
    assert_eq!(bare, plain, "{sampler:?} t_max {t_max} seed {seed} (bare)");
}

/// On one medium (several majorant cells and the pyramid) against the same data under one
/// global cell: the pyramid's root is the cell's bound, and every flight and estimate from a
/// seed is the same, with fewer lookups.
fn decides_as_global<M: Medium>(name: &str, grid: &M, global: &M, bounds: Aabb) {
    assert!(grid.has_point_majorants(), "{name}");
    assert!(!global.has_point_majorants(), "{name}: one cell");
    let (fine, one) = (Counting::new(&grid), Counting::new(&global));
    let weighted = WeightedDeltaTracking::new(EventProbabilities::Proportional).unwrap();
    let decomposition = DecompositionTracking::default();
    let albedo = DecompositionTracking::default()
        .with_control_albedo(0.75)
        .unwrap();
    let mut compared = 0;
    for (r, ray) in rays(bounds, 300, 11).iter().enumerate() {
        // The pyramid's root is the one cell's bound: the walks run under the same rate.
        let root = grid.single_majorant_with(ray, 0.0, f32::INFINITY, Coarseness::COARSEST);
        assert_eq!(
            root,
            global.single_majorant(ray, 0.0, f32::INFINITY),
            "{name} ray {r}"
        );
        for (k, t_max) in [0.5, 2.0, f32::INFINITY].into_iter().enumerate() {
            for seed in 0..40u128 {
                let seed = seed + 1000 * (3 * r + k) as u128;
                let mut a = Pcg64Mcg::new(seed);
                let mut b = Pcg64Mcg::new(seed);
                let thinned = DeltaTracking.transmittance(&fine, ray, t_max, &mut a);
                let plain = DeltaTracking.transmittance(&one, ray, t_max, &mut b);
                assert_eq!(thinned, plain, "{name} ray {r} t_max {t_max} seed {seed}");
                // The bare grid (four lanes at a time) decides the same.
                let mut c = Pcg64Mcg::new(seed);
                let bare = DeltaTracking.transmittance(&grid, ray, t_max, &mut c);
                assert_eq!(
                    bare, plain,
                    "{name} ray {r} t_max {t_max} seed {seed} (bare)"
                );
                same_flights(&DeltaFlight, &grid, &fine, &one, ray, t_max, seed);
                same_flights(&weighted, &grid, &fine, &one, ray, t_max, seed);
                same_flights(&decomposition, &grid, &fine, &one, ray, t_max, seed);
                same_flights(&albedo, &grid, &fine, &one, ray, t_max, seed);
                compared += 1;
            }
        }
    }
    assert!(compared > 30_000, "{name}: {compared}");
    // Fewer lookups for the same estimates.
    let (thin, full) = (fine.lookups(), one.lookups());
    assert!(
        thin > 0 && thin < full,
        "{name}: {thin} lookups against {full}"
    );
    println!("{name}: {thin} lookups thinned against {full} under the global bound");
}

#[test]
fn the_thinned_walk_decides_as_delta_tracking_under_the_global_bound() {
    for (name, grid, global) in scenes() {
        decides_as_global(name, &grid, &global, grid.bounds());
        // The sparse grid of the same data: the same majorant grid, the same walk.
        let sparse = SparseGrid::from_dense(&grid)
            .with_majorant_resolution(grid.majorant_grid().resolution())
            .unwrap();
        let sparse_global = SparseGrid::from_dense(&global)
            .with_majorant_resolution([1; 3])
            .unwrap();
        decides_as_global(
            &format!("{name}, sparse"),
            &sparse,
            &sparse_global,
            grid.bounds(),
        );
    }
}

/// Where the thinned walk does not apply (nearest interpolation, a flat majorant grid), delta
/// tracking walks its pieces as before: no point majorants there.
#[test]
fn only_trilinear_pyramids_keep_point_majorants() {
    let g = blocky().with_majorant_resolution([8; 3]).unwrap();
    assert!(g.has_point_majorants());
    assert!(
        !g.clone()
            .with_majorant_hierarchy(false)
            .has_point_majorants()
    );
    let nearest = g.with_interpolation(Interpolation::Nearest);
    assert!(!nearest.has_point_majorants());
    // Every point's bound is its cell's; outside the box there is none.
    let grid = blocky().with_majorant_resolution([8; 3]).unwrap();
    let p = Vec3::new(0.3, -0.2, 0.9);
    let cell = grid.majorant_grid().cell_index(p).unwrap();
    assert_eq!(
        grid.point_majorant(p),
        grid.majorant_grid().cell(cell).unwrap().majorant
    );
    assert_eq!(grid.point_majorant(Vec3::splat(3.0)), f32::INFINITY);
}

#[cfg(feature = "debug-checks")]
#[test]
fn no_lookup_exceeds_its_point_majorant() {
    use volumetrics::checks::majorant_violations;
    for (name, grid, _) in scenes() {
        let mut rng = Pcg64Mcg::new(3);
        for ray in rays(grid.bounds(), 2000, 5) {
            for t_max in [1.0, f32::INFINITY] {
                let _ = DeltaTracking.transmittance(&grid, &ray, t_max, &mut rng);
                let _ = DeltaTracking.transmittance(&Counting::new(&grid), &ray, t_max, &mut rng);
            }
        }
        assert_eq!(majorant_violations(), 0, "{name}");
    }
}
