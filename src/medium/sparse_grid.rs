//! Sparse voxel grids of density: bricks stored only where the medium is, for mostly empty
//! volumes.

mod bricks;
mod vol;

use super::grid::{blend, check_overflow, continuous_index, densest, index_map};
use super::voxel_blocks::{Range, VoxelBlocks};
use super::{
    Coefficients, DensityScale, Grid, GridError, GridMajorants, Interpolation, MajorantGrid,
    MajorantGridError, Medium,
};
use crate::Aabb;
use bricks::{BRICK, BRICK_SHIFT, BRICK_VOXELS, Bricks, EMPTY, local};
use glam::{UVec3, Vec3, Vec3A};
use std::fmt;

/// A sparse voxel grid of density `d >= 0` filling a world-space box: the conventions,
/// interpolation and coefficients of the dense [`Grid`] (`mu_t = sigma_t d`, border clamp,
/// vacuum outside the box), with lookups bit for bit those of the dense grid holding the
/// same voxels, and memory only where the medium is.
///
/// # Layout
///
/// The voxels are cut into bricks of `8^3` voxels (2 KiB of `f32`, x fastest within a
/// brick). A brick whose voxels are all `+0.0` is not stored; the others lie contiguously in
/// one array, and a table of `ceil(n / 8)^3` `u32` entries (4 bytes per 512 voxels) holds
/// each brick's index in it, or a sentinel for an empty brick. A lookup is the dense grid's
/// index map, one table read and the eight (trilinear) or one (nearest) voxel reads within
/// the brick; when the trilinear cell straddles a brick face (a corner index at `8k + 7`
/// on some axis, about a third of random lookups) each of the eight voxels is read through
/// the table. There is no apron (no copy of the neighbours' border voxels): an apron of one
/// voxel would store `9^3 / 8^3 = 1.42x` the voxels. The memory of a cloud is its occupied
/// bricks: `8^3` bricks round a smooth surface up by about `1.5 b / R` of its volume (`b =
/// 8` voxels, `R` its radius in voxels), and `4^3` bricks by half that at eight times the
/// table (see `docs/sparse.md` for the measured counts on the production cloud).
///
/// # Majorants
///
/// The [`MajorantGrid`] is the dense grid's: the same footprint-conservative cells, from
/// the same computation over the sparse storage (an empty brick contributes `(0, 0)`
/// without a read), of `min(16, n)` cells per axis by default
/// ([`SparseGrid::DEFAULT_MAJORANT_RESOLUTION`]). Cells whose footprint holds no medium
/// have majorant `0`, and the DDA skips them: a ray through empty space makes no lookup.
/// One cell per brick ([`SparseGrid::with_majorant_resolution`] with
/// [`SparseGrid::brick_resolution`]) bounds tighter but costs a DDA step per brick: on
/// the `512^3` cumulus it made ratio tracking 2x slower per estimate than `16^3` cells
/// under the flat DDA (`docs/performance.md`, "Production-size grids").
///
/// ```
/// use glam::Vec3;
/// use volumetrics::medium::{DensityScale, SparseGrid};
/// use volumetrics::{Aabb, Medium, Ray};
///
/// // 32^3 voxels, density 2 inside a ball of radius 6 voxels around voxel (8, 8, 8).
/// let scale = DensityScale::from_extinction_albedo(1.0, 0.9).unwrap();
/// let ball = |[x, y, z]: [usize; 3]| {
///     let r2 = [x, y, z].iter().map(|&c| (c as f32 - 8.0).powi(2)).sum::<f32>();
///     if r2 < 36.0 { 2.0 } else { 0.0 }
/// };
/// let grid = SparseGrid::from_fn([32; 3], Aabb::UNIT, scale, ball).unwrap();
/// // Only the 8 bricks around (8, 8, 8) hold voxels, of the 64.
/// assert_eq!((grid.occupied_bricks(), grid.brick_count()), (8, 64));
/// assert_eq!(grid.density(Vec3::splat(8.5 / 32.0)), 2.0); // voxel (8, 8, 8)'s centre
/// assert_eq!(grid.density(Vec3::splat(0.9)), 0.0);
/// // A ray through the empty corner of the box has no majorant piece: nothing to look up.
/// let ray = Ray::new(Vec3::new(-1.0, 0.9, 0.9), Vec3::X).unwrap();
/// assert_eq!(grid.majorants(&ray, 0.0, f32::INFINITY).count(), 0);
/// let memory = grid.memory();
/// assert_eq!(memory.voxel_bytes, 8 * 512 * 4);
/// assert_eq!(memory.table_bytes, 64 * 4);
/// ```
#[derive(Clone)]
pub struct SparseGrid {
    bricks: Bricks,
    resolution: [usize; 3],
    bounds: Aabb,
    scale: DensityScale,
    interpolation: Interpolation,
    /// World point -> continuous voxel index `x` (`u n - 0.5` or `u n`), as the dense grid.
    to_index_scale: Vec3,
    to_index_offset: Vec3,
    /// `n - 1`: the last voxel.
    max_voxel: UVec3,
    /// `max(n - 2, 0)`: the largest lower corner of a trilinear cell.
    max_base: UVec3,
    majorants: MajorantGrid,
}

/// The memory a [`SparseGrid`] holds, in bytes, by part.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SparseGridMemory {
    /// The occupied bricks' voxels: `2048` bytes per brick.
    pub voxel_bytes: usize,
    /// The brick table: `4` bytes per brick, occupied or not.
    pub table_bytes: usize,
    /// The majorant grid's cells: `8` bytes per cell.
    pub majorant_bytes: usize,
}

impl fmt::Debug for SparseGrid {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("SparseGrid")
            .field("resolution", &self.resolution)
            .field("bounds", &self.bounds)
            .field("scale", &self.scale)
            .field("interpolation", &self.interpolation)
            .field("occupied_bricks", &self.occupied_bricks())
            .field("majorants", &self.majorants)
            .finish_non_exhaustive()
    }
}

impl SparseGrid {
    /// The edge of a brick, in voxels.
    pub const BRICK: usize = BRICK;

    /// The default majorant-grid resolution per axis (never finer than the voxels): the
    /// dense grid's, [`Grid::DEFAULT_MAJORANT_RESOLUTION`], which measured fastest per
    /// estimate on the `512^3` cumulus under the flat DDA.
    pub const DEFAULT_MAJORANT_RESOLUTION: usize = Grid::DEFAULT_MAJORANT_RESOLUTION;

    /// A trilinear grid of `resolution = [nx, ny, nz]` voxels filling `bounds`, voxel
    /// `[x, y, z]` of density `density([x, y, z])`, scaled to coefficients by `scale`, with
    /// a majorant grid of `min(16, n)` cells per axis. The dense grid is never allocated: bricks are filled one
    /// at a time, slabs of bricks along z shared among the cores (`std::thread::scope`), and
    /// only bricks with a non-zero voxel are kept; the result does not depend on the number
    /// of threads.
    ///
    /// Fails as [`Grid::new`] does: [`GridError::ZeroDimension`], [`GridError::TooLarge`]
    /// (also for more than `2^28` bricks: a 1 GiB table, `8192^3` voxels), [`GridError::InvalidDensity`] with the
    /// smallest linear index `(z ny + y) nx + x` of a NaN, negative or infinite density, and
    /// [`GridError::Overflow`].
    pub fn from_fn(
        resolution: [usize; 3],
        bounds: Aabb,
        scale: DensityScale,
        density: impl Fn([usize; 3]) -> f32 + Sync,
    ) -> Result<Self, GridError> {
        let dims = bricks::brick_dims(resolution)?;
        let (bricks, densest) = bricks::build_parallel(resolution, dims, &density)?;
        Self::assemble(bricks, densest, resolution, bounds, scale)
    }

    /// The sparse form of a dense grid: the same voxels, box, scale and interpolation
    /// (lookups bit for bit the dense grid's), with the default majorant grid of `min(16, n)`
    /// cells per axis.
    ///
    /// ```
    /// use glam::Vec3;
    /// use volumetrics::medium::{DensityScale, Grid, SparseGrid};
    /// use volumetrics::Aabb;
    ///
    /// let scale = DensityScale::new(0.0, 1.0).unwrap();
    /// let mut voxels = vec![0.0; 16 * 16 * 16];
    /// voxels[0] = 4.0;
    /// let dense = Grid::new([16; 3], voxels, Aabb::UNIT, scale).unwrap();
    /// let sparse = SparseGrid::from_dense(&dense);
    /// assert_eq!(sparse.occupied_bricks(), 1);
    /// let p = Vec3::new(0.04, 0.05, 0.06);
    /// assert_eq!(sparse.density(p).to_bits(), dense.density(p).to_bits());
    /// ```
    pub fn from_dense(grid: &Grid) -> Self {
        let [nx, ny, _] = grid.resolution();
        let voxels = grid.voxels();
        let dense = |[x, y, z]: [usize; 3]| voxels[(z * ny + y) * nx + x];
        // A valid Grid is a valid SparseGrid: the same checks on the same voxels.
        Self::from_fn(grid.resolution(), grid.bounds(), grid.scale(), dense)
            .expect("a valid Grid's voxels make a valid SparseGrid")
            .with_interpolation(grid.interpolation())
    }

    /// The dense [`Grid`] of the same voxels, box, scale and interpolation (with the dense
    /// default majorant grid).
    pub fn to_dense(&self) -> Grid {
        let [nx, ny, nz] = self.resolution;
        let mut voxels = Vec::with_capacity(nx * ny * nz);
        for z in 0..nz {
            for y in 0..ny {
                voxels.extend((0..nx).map(|x| self.bricks.voxel(x, y, z)));
            }
        }
        Grid::new(self.resolution, voxels, self.bounds, self.scale)
            .expect("a valid SparseGrid's voxels make a valid Grid")
            .with_interpolation(self.interpolation)
    }

    /// The grid from its bricks, checked as [`Grid::new`] checks its voxels.
    fn assemble(
        bricks: Bricks,
        densest: f32,
        resolution: [usize; 3],
        bounds: Aabb,
        scale: DensityScale,
    ) -> Result<Self, GridError> {
        check_overflow(scale, densest)?;
        let majorant_resolution = resolution.map(|n| n.min(Self::DEFAULT_MAJORANT_RESOLUTION));
        let mut grid = Self {
            bricks,
            resolution,
            bounds,
            scale,
            interpolation: Interpolation::Trilinear,
            to_index_scale: Vec3::ZERO,
            to_index_offset: Vec3::ZERO,
            max_voxel: UVec3::from_array(resolution.map(|n| n as u32 - 1)),
            max_base: UVec3::from_array(resolution.map(|n| n.saturating_sub(2) as u32)),
            majorants: MajorantGrid::empty(),
        };
        grid.place(bounds, Interpolation::Trilinear);
        // min(16, n) >= 1 per axis: never more cells than voxels.
        grid.majorants = MajorantGrid::from_blocks(&grid, majorant_resolution);
        Ok(grid)
    }

    /// Set the box and interpolation, and the index map they give (the dense grid's).
    fn place(&mut self, bounds: Aabb, interpolation: Interpolation) {
        self.bounds = bounds;
        self.interpolation = interpolation;
        (self.to_index_scale, self.to_index_offset) =
            index_map(self.resolution, bounds, interpolation);
    }

    /// The majorant grid rebuilt at its resolution (after a change of box, scale or
    /// interpolation).
    fn rebuild_majorants(mut self) -> Self {
        self.majorants = MajorantGrid::from_blocks(&self, self.majorants.resolution());
        self
    }

    /// The same grid with another interpolation (the majorant grid rebuilt).
    pub fn with_interpolation(mut self, interpolation: Interpolation) -> Self {
        self.place(self.bounds, interpolation);
        self.rebuild_majorants()
    }

    /// The same voxels re-placed to fill `bounds` (the majorant grid rebuilt).
    pub fn with_bounds(mut self, bounds: Aabb) -> Self {
        self.place(bounds, self.interpolation);
        self.rebuild_majorants()
    }

    /// The same voxels with another density-to-coefficient scale (the majorant grid rebuilt).
    /// Fails with [`GridError::Overflow`] where `mu_t` at the largest density would.
    pub fn with_scale(mut self, scale: DensityScale) -> Result<Self, GridError> {
        check_overflow(scale, densest(&self.bricks.voxels))?;
        self.scale = scale;
        Ok(self.rebuild_majorants())
    }

    /// The same grid with its majorant grid rebuilt at `resolution = [mx, my, mz]` cells
    /// (`[1, 1, 1]`: one global majorant), with the limits of [`MajorantGrid::new`].
    pub fn with_majorant_resolution(
        mut self,
        resolution: [usize; 3],
    ) -> Result<Self, MajorantGridError> {
        self.majorants = MajorantGrid::checked(&self, resolution)?;
        Ok(self)
    }

    /// The same grid with the majorant grid's min/max pyramid in use (`true`, the default:
    /// each tracker gets pieces at its own [`Coarseness`](super::Coarseness), see [`super::MajorantTree`]) or
    /// not (`false`: the flat DDA over the cells for every tracker, so a ray through empty
    /// bricks costs no lookup whatever the tracker). As [`Grid::with_majorant_hierarchy`].
    pub fn with_majorant_hierarchy(mut self, hierarchical: bool) -> Self {
        self.majorants = self.majorants.with_hierarchy(hierarchical);
        self
    }

    /// The resolution `[nx, ny, nz]`.
    #[inline]
    pub fn resolution(&self) -> [usize; 3] {
        self.resolution
    }

    /// The box the grid fills.
    #[inline]
    pub fn bounds(&self) -> Aabb {
        self.bounds
    }

    /// The density-to-coefficient scale.
    #[inline]
    pub fn scale(&self) -> DensityScale {
        self.scale
    }

    /// The interpolation in use.
    #[inline]
    pub fn interpolation(&self) -> Interpolation {
        self.interpolation
    }

    /// The bounds of `mu_t` the majorant pieces come from.
    #[inline]
    pub fn majorant_grid(&self) -> &MajorantGrid {
        &self.majorants
    }

    /// The density of voxel `[x, y, z]` (`0` in an empty brick), `None` outside the
    /// resolution.
    pub fn voxel(&self, [x, y, z]: [usize; 3]) -> Option<f32> {
        let [nx, ny, nz] = self.resolution;
        (x < nx && y < ny && z < nz).then(|| self.bricks.voxel(x, y, z))
    }

    /// Bricks per axis, `ceil(n / 8)`.
    pub fn brick_resolution(&self) -> [usize; 3] {
        self.bricks.dims
    }

    /// The number of bricks, occupied or not.
    pub fn brick_count(&self) -> usize {
        self.bricks.table.len()
    }

    /// The number of bricks stored (those with a non-zero voxel).
    pub fn occupied_bricks(&self) -> usize {
        self.bricks.occupied()
    }

    /// The number of voxels whose density is not `+0.0` (a scan of the stored bricks).
    pub fn nonzero_voxels(&self) -> usize {
        self.bricks
            .voxels
            .iter()
            .filter(|d| d.to_bits() != 0)
            .count()
    }

    /// The bytes of voxel storage, of the brick table and of the majorant grid.
    pub fn memory(&self) -> SparseGridMemory {
        SparseGridMemory {
            voxel_bytes: std::mem::size_of_val(&self.bricks.voxels[..]),
            table_bytes: std::mem::size_of_val(&self.bricks.table[..]),
            majorant_bytes: std::mem::size_of_val(self.majorants.cells()),
        }
    }

    /// The interpolated density at `p` (`0` outside the box), bit for bit that of the dense
    /// [`Grid`] of the same voxels.
    #[inline(always)]
    pub fn density(&self, p: Vec3) -> f32 {
        // The dense grid's box test and index map.
        let Some(x) = continuous_index(&self.bounds, self.to_index_scale, self.to_index_offset, p)
        else {
            return 0.0;
        };
        match self.interpolation {
            Interpolation::Trilinear => self.trilinear(x),
            // x >= 0: truncation is floor.
            Interpolation::Nearest => {
                let i = Vec3::from(x).as_uvec3().min(self.max_voxel);
                self.bricks.voxel(i.x as usize, i.y as usize, i.z as usize)
            }
        }
    }

    /// Trilinear interpolation at the continuous index `x >= 0`: the lower corner
    /// `i = min(floor(x), n - 2)`, the upper `j = min(i + 1, n - 1)` (the border clamp), the
    /// weights `min(x - i, 1)`, and the dense grid's blend. One table read when the cell
    /// lies in one brick, one per corner when it straddles a brick face.
    #[inline(always)]
    fn trilinear(&self, x: Vec3A) -> f32 {
        let i = Vec3::from(x).as_uvec3().min(self.max_base);
        let f = (x - Vec3A::from(i.as_vec3())).min(Vec3A::ONE);
        let j = (i + UVec3::ONE).min(self.max_voxel);
        let corners = if i >> BRICK_SHIFT == j >> BRICK_SHIFT {
            let k = self
                .bricks
                .entry((i >> BRICK_SHIFT).to_array().map(|c| c as usize));
            if k == EMPTY {
                return 0.0;
            }
            let [dx, dy, dz] = (j - i).to_array().map(|d| d as usize);
            let (dy, dz) = (dy * BRICK, dz * BRICK * BRICK);
            let start = k as usize * BRICK_VOXELS + local(i.x as usize, i.y as usize, i.z as usize);
            let v = &self.bricks.voxels[start..];
            let pair = |o: usize| [v[o], v[o + dx]];
            [pair(0), pair(dy), pair(dz), pair(dz + dy)]
        } else {
            let (i, j) = (
                i.to_array().map(|c| c as usize),
                j.to_array().map(|c| c as usize),
            );
            let pair =
                |y: usize, z: usize| [self.bricks.voxel(i[0], y, z), self.bricks.voxel(j[0], y, z)];
            [
                pair(i[1], i[2]),
                pair(j[1], i[2]),
                pair(i[1], j[2]),
                pair(j[1], j[2]),
            ]
        };
        blend(corners, f.into())
    }
}

impl VoxelBlocks for SparseGrid {
    fn resolution(&self) -> [usize; 3] {
        self.resolution
    }
    fn interpolation(&self) -> Interpolation {
        self.interpolation
    }
    fn scale(&self) -> DensityScale {
        self.scale
    }
    fn bounds(&self) -> Aabb {
        self.bounds
    }
    fn block_range(&self, lo: [usize; 3], hi: [usize; 3]) -> Range {
        self.bricks.block_range(lo, hi)
    }
}

impl Medium for SparseGrid {
    type Majorants<'a> = GridMajorants<'a>;

    /// One lookup.
    #[inline(always)]
    fn coefficients(&self, p: Vec3) -> Coefficients {
        self.scale.coefficients(self.density(p))
    }

    super::forward::majorants_of_grid!(majorants);
}
