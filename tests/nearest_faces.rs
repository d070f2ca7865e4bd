//! Issue 11 (hardening), Nearest-interpolation grids: the majorant pieces' ends agree with the
//! lookup's own voxel index, so a lookup a few ulps from an interior cell face never reads the
//! neighbouring voxel beyond its piece's bounds, and at voxel resolution every piece is
//! constant and regular tracking is exact.
//!
//! Before the fix the probe below found 8,736 of 132,800 near-face lookups above their
//! piece's majorant on an `8^3` alternating grid at voxel resolution.

use glam::Vec3;
use rand_pcg::Pcg64Mcg;
use volumetrics::counting::Counting;
use volumetrics::medium::{Coarseness, DensityScale, Grid, Interpolation, SparseGrid};
use volumetrics::random::uniform;
use volumetrics::transmittance::{RegularTracking, TransmittanceEstimator};
use volumetrics::{Aabb, Medium, Ray};

/// `x` moved `k` ulps along the f32 line (`k < 0`: down), for finite `x >= 0`.
fn ulps(x: f32, k: i32) -> f32 {
    f32::from_bits((x.to_bits() as i64 + k as i64).max(0) as u32)
}

/// An `n^3` grid of voxels alternating `1` and `2` (a 3D checkerboard), nearest lookups.
fn alternating(n: usize, bounds: Aabb) -> Grid {
    let voxels = (0..n * n * n)
        .map(|i| {
            let (x, y, z) = (i % n, (i / n) % n, i / (n * n));
            if (x + y + z) % 2 == 0 { 1.0 } else { 2.0 }
        })
        .collect();
    Grid::new(
        [n; 3],
        voxels,
        bounds,
        DensityScale::new(0.25, 0.75).unwrap(),
    )
    .unwrap()
    .with_interpolation(Interpolation::Nearest)
}

/// A ray from outside `b` towards a point of `b` that lies on a voxel face plane of an `n^3`
/// grid on one or two axes (a face, an edge), or anywhere; some rays axis-parallel.
fn near_face_ray(b: Aabb, n: usize, rng: &mut Pcg64Mcg) -> Ray {
    let mut u = || uniform(rng);
    let mut target = Vec3::new(u(), u(), u());
    let pick = (u() * 4.0) as usize;
    for a in 0..3 {
        if pick == a || (pick == 3 && a != 0) {
            target[a] = ((u() * (n - 1) as f32) as usize + 1) as f32 / n as f32;
        }
    }
    let target = b.min() + target * b.extent();
    let mut d = Vec3::new(u(), u(), u()) * 2.0 - Vec3::ONE;
    if u() < 0.2 {
        let a = (u() * 3.0) as usize;
        d = Vec3::ZERO;
        d[a] = if u() < 0.5 { 1.0 } else { -1.0 };
        d[(a + 1) % 3] = 0.3 * (u() - 0.5);
    }
    let d = d.normalize();
    Ray::new(target - d * (2.0 * b.extent().max_element()), d).unwrap()
}

/// For every piece of `medium` along `rays` at `coarseness`, the lookups at the first and
/// last `k` f32 distances of the piece: `(checked, above the majorant or below the minorant,
/// pieces that are not constant)`.
fn probe<M: Medium>(medium: &M, rays: &[Ray], coarseness: Coarseness, k: i32) -> [usize; 3] {
    let (mut checked, mut bad, mut varying) = (0, 0, 0);
    for ray in rays {
        for piece in medium.majorants_with(ray, 0.0, f32::INFINITY, coarseness) {
            varying += (piece.minorant != piece.majorant) as usize;
            let near_ends = (0..k)
                .map(|j| ulps(piece.t_min, j))
                .chain((1..=k).map(|j| ulps(piece.t_max, -j)));
            for t in near_ends.filter(|&t| t >= piece.t_min && t < piece.t_max) {
                let mu_t = medium.coefficients(ray.at(t)).mu_t();
                bad += !(piece.minorant <= mu_t && mu_t <= piece.majorant) as usize;
                checked += 1;
            }
        }
    }
    [checked, bad, varying]
}

fn boxes() -> [Aabb; 3] {
    [
        Aabb::UNIT,
        Aabb::new(Vec3::new(-3.7, 1.3, 10.1), Vec3::new(-1.2, 1.9, 13.0)).unwrap(),
        // Far from the origin: an ulp of a coordinate is 1/4096 of a voxel.
        Aabb::new(
            Vec3::new(900.0, -700.0, 650.0),
            Vec3::new(908.0, -692.0, 658.0),
        )
        .unwrap(),
    ]
}

/// The probe of the issue, and more: dense and sparse `8^3` nearest grids in three boxes,
/// majorant grids at voxel resolution, coarser (dividing and not dividing the voxels) and
/// the pyramid's coarser pieces: no lookup near a piece's end leaves its bounds, and at
/// voxel resolution every flat piece is constant.
#[test]
fn nearest_lookups_near_cell_faces_stay_within_their_piece() {
    let mut rng = Pcg64Mcg::new(41);
    let mut total = 0;
    for b in boxes() {
        let rays: Vec<Ray> = (0..300).map(|_| near_face_ray(b, 8, &mut rng)).collect();
        let grid = alternating(8, b);
        for cells in [[8; 3], [4; 3], [3; 3], [8, 5, 2]] {
            let grid = grid.clone().with_majorant_resolution(cells).unwrap();
            let sparse = SparseGrid::from_dense(&grid)
                .with_majorant_resolution(cells)
                .unwrap();
            for coarseness in [Coarseness::FINEST, Coarseness::new(2.0).unwrap()] {
                for (name, [checked, bad, varying]) in [
                    ("dense", probe(&grid, &rays, coarseness, 16)),
                    ("sparse", probe(&sparse, &rays, coarseness, 16)),
                ] {
                    assert_eq!(
                        bad, 0,
                        "{name} {b:?} {cells:?} {coarseness:?}: {bad} of {checked} lookups \
                         outside their piece's bounds"
                    );
                    if cells == [8; 3] && coarseness == Coarseness::FINEST {
                        assert_eq!(varying, 0, "{name} {b:?}: non-constant pieces");
                    }
                    total += checked;
                }
            }
        }
    }
    assert!(total > 500_000, "only {total} lookups checked");
}

/// One ulp of `x` in f32.
fn ulp(x: f64) -> f64 {
    let x = (x.abs() as f32).max(f32::MIN_POSITIVE);
    (f32::from_bits(x.to_bits() + 1) - x) as f64
}

/// The exact optical depth of `ray` over `[0, t_max]` through a nearest `n^3` grid, in f64,
/// and how far f32 can move it: the distances at which the line crosses voxel face planes,
/// sorted, and `mu_t` at each stretch's midpoint (independent of the majorant grid, its DDA
/// and the walk). A lookup's f32 point and index map place a crossing of a plane `x_a = c`
/// within about four ulps of the coordinates involved, `4 ulp / |d_a|` along the ray, and
/// the walk's f32 distances within an ulp of `t`: each crossing moves `tau` by at most the
/// largest `mu_t` times that.
fn exact_tau(grid: &Grid, ray: &Ray, t_max: f64) -> (f64, f64) {
    let b = grid.bounds();
    let n = grid.resolution();
    let (o, d) = (ray.origin().as_dvec3(), ray.direction().as_dvec3());
    let mu_max = grid.majorant_grid().max_majorant() as f64;
    let mut ts = vec![0.0, t_max];
    let mut slack = 0.0;
    for a in 0..3 {
        if d[a] == 0.0 {
            continue;
        }
        let (lo, ext) = (b.min()[a] as f64, b.extent()[a] as f64);
        for k in 0..=n[a] {
            let plane = lo + ext * k as f64 / n[a] as f64;
            let t = (plane - o[a]) / d[a];
            if t > 0.0 && t < t_max {
                ts.push(t);
                let coordinates = o[a].abs().max(plane.abs()).max((d[a] * t).abs());
                slack += mu_max * (4.0 * ulp(coordinates) / d[a].abs() + ulp(t));
            }
        }
    }
    ts.sort_by(f64::total_cmp);
    // The medium at each stretch's midpoint (on an axis the ray does not move along, a ray in
    // a face plane reads the voxel the lookup's convention gives it).
    let tau = ts
        .windows(2)
        .map(|w| {
            let mid = (o + d * (0.5 * (w[0] + w[1]))).as_vec3();
            grid.coefficients(mid).mu_t() as f64 * (w[1] - w[0])
        })
        .sum();
    (tau, slack)
}

/// At voxel resolution regular tracking on a nearest grid is exact: no lookup at all (every
/// piece constant) and `T` within f32 rounding of the independent f64 optical depth (where
/// the lookup's f32 points put the voxel faces).
#[test]
fn regular_tracking_is_exact_on_nearest_grids_at_voxel_resolution() {
    let mut rng = Pcg64Mcg::new(43);
    let mut walks = 0;
    for b in boxes() {
        let grid = alternating(8, b).with_majorant_resolution([8; 3]).unwrap();
        let counted = Counting::new(&grid);
        for _ in 0..400 {
            let ray = near_face_ray(b, 8, &mut rng);
            let t_max = 4.0 * b.extent().max_element() * uniform(&mut rng);
            let t = RegularTracking::default().transmittance(&counted, &ray, t_max, &mut rng);
            let (tau, slack) = exact_tau(&grid, &ray, t_max as f64);
            let exact = (-tau).exp();
            // f32 arithmetic of the estimate itself: a few ulps of T and of tau.
            let tolerance = exact * ((slack + 1e-6 * tau).exp() - 1.0) + 1e-6 * exact;
            assert!(
                (t as f64 - exact).abs() <= tolerance,
                "{b:?} {ray:?} t_max {t_max}: {t} vs {exact} (tolerance {tolerance})"
            );
            walks += 1;
        }
        assert_eq!(counted.lookups(), 0, "{b:?}: regular tracking looked up");
    }
    assert_eq!(walks, 1200);
}
