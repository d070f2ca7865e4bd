//! The blocky test grid shared by the pyramid's and the thinned walk's tests.

use glam::Vec3;
use volumetrics::Aabb;
use volumetrics::medium::{DensityScale, Grid};

/// A 24^3 trilinear grid in `[-1, 1]^3`: vacuum for `x < 0`, a block of density 1.5 (`y, z`
/// below a third of the box), hashed densities elsewhere (30% of them empty).
pub fn blocky(scale: DensityScale) -> Grid {
    let n = 24;
    let voxels = (0..n * n * n)
        .map(|i| {
            let (x, y, z) = (i % n, (i / n) % n, i / (n * n));
            if x < n / 2 {
                0.0
            } else if y < 8 && z < 8 {
                1.5
            } else {
                let h = (i as u32).wrapping_mul(2_654_435_761).rotate_left(13) % 1000;
                if h < 300 { 0.0 } else { h as f32 * 3e-3 }
            }
        })
        .collect();
    let bounds = Aabb::new(Vec3::splat(-1.0), Vec3::splat(1.0)).unwrap();
    Grid::new([n; 3], voxels, bounds, scale).unwrap()
}
