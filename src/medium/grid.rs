//! Dense voxel grids of density in a world-space box.

use super::majorant_grid::{GridMajorants, MajorantGrid, MajorantGridError, ulps_up};
mod lanes;
#[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
mod sse2;

use super::lanes::scalar_x4;
use super::{Coefficients, Coefficients4, DensityScale, Medium, Points4};
use crate::Aabb;
use glam::{UVec3, Vec3, Vec3A};
use std::fmt;

/// How a [`Grid`] reconstructs a continuous density from its voxels.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Interpolation {
    /// Trilinear interpolation between the eight voxel centres around the point, with the
    /// border clamp (the default, and Mitsuba 3's `filter_type = "trilinear"`).
    #[default]
    Trilinear,
    /// The value of the voxel containing the point: a piecewise-constant medium.
    Nearest,
}

/// A dense voxel grid of density `d >= 0` filling a world-space box, with
/// `mu_a = sigma_a d`, `mu_s = sigma_s d` ([`DensityScale`]), and a coarse
/// [`MajorantGrid`] that bounds `mu_t` along rays.
///
/// # Conventions (Mitsuba 3's; every importer of the crate follows them)
///
/// For a resolution `n = (nx, ny, nz)` and box `[min, max]`:
///
/// - voxel `(x, y, z)` is `voxels()[(z * ny + y) * nx + x]` (x fastest, then y, then z);
/// - the normalised coordinate of a point is `u = (p - min) / (max - min)`, in `[0, 1]^3`
///   inside the box, and voxel `i`'s centre lies at `u = (i + 0.5) / n` on each axis;
/// - [`Interpolation::Trilinear`]: with the continuous index `x = u n - 0.5`, the density
///   interpolates trilinearly between voxels `floor(x)` and `floor(x) + 1`, each index clamped
///   to `[0, n - 1]` (border clamp: the field is constant beyond the outer voxel centres, out
///   to the box faces);
/// - [`Interpolation::Nearest`]: the density is that of voxel `clamp(floor(u n), 0, n - 1)`;
/// - outside the closed box the density is `0`.
///
/// These are Mitsuba 3's lookup conventions *within* the box. Where the box comes from is a
/// separate choice: [`Grid::read_vol`] places a `.vol` grid in the file's bounding box
/// (Mitsuba's `use_grid_bbox = true`), while Mitsuba's default ignores the file's box and
/// places the grid in the unit cube mapped by the medium's `to_world`: that is
/// `grid.with_bounds(Aabb::UNIT)` ([`Grid::with_bounds`]), placed by a matrix with
/// [`Transformed`](super::Transformed). Outside its box the grid is vacuum, where Mitsuba's
/// clamped lookup would repeat the border voxels (its bounding shape never asks there).
///
/// # One global majorant or the majorant grid
///
/// [`Grid::new`] builds a `16^3` [`MajorantGrid`] ([`Grid::DEFAULT_MAJORANT_RESOLUTION`]);
/// [`Grid::with_majorant_resolution`]`([1, 1, 1])` gives one global majorant. A tentative
/// collision (one lookup) and a DDA step (one majorant cell) cost about the same, some
/// 10 ns each (`docs/performance.md`), so the majorant grid pays along a ray only when the
/// majorant optical depth it removes, `Int (mu_bar_global - mu_bar_cell) dt`, exceeds the
/// number of cells the ray crosses (about `1.5 m` for `m^3` cells). In practice:
///
/// - **one global majorant** for media that fill their box and are thin to moderate over it
///   (peak `sigma_t` times the box size below about `100`): measured on the render
///   example's cloud (peak `sigma_t` 12 over a box of size 2, so `24`), whole paths cost
///   1.3x to 1.4x (no NEE) and 1.6x (NEE toward a sun) more under the `16^3` grid, 1.7x to
///   3x more under `32^3`; at `80` the global majorant is still 1.2x faster;
/// - **the majorant grid** for thick media (the same cloud at `200` renders 1.1x faster
///   under `16^3`), for media that fill a small part of their box (the high-contrast
///   scene, sparse clouds), and wherever one global majorant is far above the typical
///   density: there it saves many lookups per ray, and for shadow-ray estimators with a
///   control (residual ratio, decomposition tracking) its minorants cut the variance too
///   (`docs/efficiency.md`, the smooth cloud rows: residual ratio tracking makes 11x fewer
///   lookups under `16^3`, but is 7.6x less efficient per nanosecond on that thin cloud).
///
/// A lookup ([`Medium::coefficients`]) is one affine map (precomputed, no division), a
/// clamp, and eight (trilinear) or one (nearest) voxel reads: no allocation.
///
/// ```
/// use glam::Vec3;
/// use volumetrics::medium::{DensityScale, Grid};
/// use volumetrics::{Aabb, Medium};
///
/// // Two voxels along x (densities 1 and 3) in the unit box: centres at x = 0.25, 0.75.
/// let scale = DensityScale::new(0.0, 2.0).unwrap();
/// let grid = Grid::new([2, 1, 1], vec![1.0, 3.0], Aabb::UNIT, scale).unwrap();
/// assert_eq!(grid.density(Vec3::new(0.25, 0.5, 0.5)), 1.0); // a voxel centre
/// assert_eq!(grid.density(Vec3::new(0.5, 0.5, 0.5)), 2.0); // halfway
/// assert_eq!(grid.density(Vec3::new(0.1, 0.5, 0.5)), 1.0); // border clamp
/// assert_eq!(grid.density(Vec3::new(1.5, 0.5, 0.5)), 0.0); // outside the box
/// assert_eq!(grid.coefficients(Vec3::new(0.5, 0.5, 0.5)).mu_t(), 4.0); // mu_t = sigma_t d
/// ```
#[derive(Clone)]
pub struct Grid {
    voxels: Vec<f32>,
    resolution: [usize; 3],
    bounds: Aabb,
    scale: DensityScale,
    interpolation: Interpolation,
    /// World point -> continuous voxel index `x` (`u n - 0.5` or `u n`).
    to_index_scale: Vec3,
    to_index_offset: Vec3,
    /// `n - 1`: the last voxel.
    max_voxel: UVec3,
    /// `max(n - 2, 0)`: the largest lower corner of a trilinear cell.
    max_base: UVec3,
    /// `max_base` as floats, for the branch-free floor of the fast lookup.
    max_base_f: Vec3A,
    /// Whether the fast trilinear lookup applies: `nx >= 2` (x neighbours adjacent in memory)
    /// and every axis at most `2^22` voxels (the float floor below is exact there).
    fast: bool,
    /// Linear-index strides of y and z.
    stride: [usize; 2],
    /// Linear-index offsets to the upper neighbour on each axis (`0` on a one-voxel axis).
    step: [usize; 3],
    /// `dz + dy + 2`: the length of the run of voxels a trilinear cell reads from.
    cell_span: usize,
    /// Whether the four-lane lookup applies: trilinear, `fast`, and `nx * ny <= 2^22` (the
    /// xy part of a linear index is then an exact float).
    lanes_fast: bool,
    /// The constants of the four-lane lookup, splatted.
    lane_constants: lanes::LaneConstants,
    majorants: MajorantGrid,
}

/// Why a [`Grid`] could not be built.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GridError {
    /// A resolution component is zero.
    ZeroDimension,
    /// The voxel count overflows `usize`, or a resolution component `u32`.
    TooLarge,
    /// The data do not hold `nx * ny * nz` values.
    DataLength {
        /// `nx * ny * nz`.
        expected: usize,
        /// The length given.
        found: usize,
    },
    /// A voxel holds a NaN, negative or infinite density.
    InvalidDensity {
        /// Linear index of the first such voxel.
        index: usize,
    },
    /// `mu_t` at the largest density (or the majorant bounding it, three ulps of density
    /// above) overflows f32.
    Overflow,
}

impl fmt::Display for GridError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            GridError::ZeroDimension => {
                f.write_str("grid resolution must be non-zero on every axis")
            }
            GridError::TooLarge => {
                f.write_str("grid resolution overflows usize (count) or u32 (axis)")
            }
            GridError::DataLength { expected, found } => {
                write!(f, "grid needs {expected} voxel values, got {found}")
            }
            GridError::InvalidDensity { index } => {
                write!(f, "voxel {index} is not a finite, non-negative density")
            }
            GridError::Overflow => f.write_str("mu_t at the largest voxel density overflows f32"),
        }
    }
}

impl std::error::Error for GridError {}

impl fmt::Debug for Grid {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Grid")
            .field("resolution", &self.resolution)
            .field("bounds", &self.bounds)
            .field("scale", &self.scale)
            .field("interpolation", &self.interpolation)
            .field("majorants", &self.majorants)
            .finish_non_exhaustive()
    }
}

/// `a + f (b - a)`: exact when `a == b`, and within one ulp of `[min(a, b), max(a, b)]` for
/// `f` in `[0, 1]` (the majorant grid widens its bounds by that).
#[inline(always)]
fn lerp(a: f32, b: f32, f: f32) -> f32 {
    a + f * (b - a)
}

/// The largest of `voxels` (`0` for none).
pub(crate) fn densest(voxels: &[f32]) -> f32 {
    voxels.iter().fold(0.0f32, |m, &d| m.max(d))
}

/// [`GridError::Overflow`] where the largest majorant a cell can hold overflows f32: `mu_t`
/// at the densest voxel, widened as the trilinear bounds are (three ulps of density),
/// through the lookup's [`DensityScale`] arithmetic. Every grid constructor and
/// `with_scale` checks it.
pub(crate) fn check_overflow(scale: DensityScale, densest: f32) -> Result<(), GridError> {
    if scale.mu_t_at(ulps_up(densest, 3)).is_finite() {
        Ok(())
    } else {
        Err(GridError::Overflow)
    }
}

/// The voxel count `nx * ny * nz`, checked.
pub(crate) fn voxel_count(resolution: [usize; 3]) -> Result<usize, GridError> {
    if resolution.contains(&0) {
        return Err(GridError::ZeroDimension);
    }
    resolution
        .iter()
        .try_fold(1usize, |n, &r| n.checked_mul(r))
        .ok_or(GridError::TooLarge)
}

impl Grid {
    /// The default majorant-grid resolution per axis (never finer than the voxels).
    pub const DEFAULT_MAJORANT_RESOLUTION: usize = 16;

    /// A trilinear grid of `resolution = [nx, ny, nz]` voxels with densities `voxels`
    /// (x fastest, see the conventions above) filling `bounds`, scaled to coefficients by
    /// `scale`, with a majorant grid of `min(16, n)` cells per axis.
    pub fn new(
        resolution: [usize; 3],
        voxels: Vec<f32>,
        bounds: Aabb,
        scale: DensityScale,
    ) -> Result<Self, GridError> {
        let expected = voxel_count(resolution)?;
        if resolution.iter().any(|&n| u32::try_from(n).is_err()) {
            return Err(GridError::TooLarge);
        }
        if voxels.len() != expected {
            return Err(GridError::DataLength {
                expected,
                found: voxels.len(),
            });
        }
        if let Some(index) = voxels.iter().position(|d| !(d.is_finite() && *d >= 0.0)) {
            return Err(GridError::InvalidDensity { index });
        }
        check_overflow(scale, densest(&voxels))?;
        let n = Vec3::new(
            resolution[0] as f32,
            resolution[1] as f32,
            resolution[2] as f32,
        );
        let [nx, ny, nz] = resolution;
        let neighbour = |n: usize, stride: usize| if n > 1 { stride } else { 0 };
        let majorant_resolution = resolution.map(|n| n.min(Self::DEFAULT_MAJORANT_RESOLUTION));
        let mut grid = Self {
            voxels,
            resolution,
            bounds,
            scale,
            interpolation: Interpolation::Trilinear,
            to_index_scale: n / bounds.extent(),
            to_index_offset: Vec3::ZERO,
            max_voxel: UVec3::from_array(resolution.map(|n| n as u32 - 1)),
            max_base: UVec3::from_array(resolution.map(|n| n.saturating_sub(2) as u32)),
            max_base_f: Vec3A::from_array(resolution.map(|n| n.saturating_sub(2) as f32)),
            fast: nx >= 2 && resolution.iter().all(|&n| n <= FAST_AXIS_LIMIT),
            stride: [nx, nx * ny],
            step: [neighbour(nx, 1), neighbour(ny, nx), neighbour(nz, nx * ny)],
            cell_span: neighbour(nz, nx * ny) + neighbour(ny, nx) + 2,
            lanes_fast: false,
            lane_constants: lanes::LaneConstants::default(),
            majorants: MajorantGrid::empty(),
        };
        grid.set_interpolation(Interpolation::Trilinear);
        // min(16, n) >= 1 per axis, with no more cells than voxels: always valid.
        grid.majorants = MajorantGrid::build(&grid, majorant_resolution);
        Ok(grid)
    }

    /// The same grid with another interpolation; the majorant grid is rebuilt at its
    /// resolution for the new footprint.
    pub fn with_interpolation(mut self, interpolation: Interpolation) -> Self {
        self.set_interpolation(interpolation);
        self.majorants = MajorantGrid::build(&self, self.majorants.resolution());
        self
    }

    /// The same grid with its majorant grid rebuilt at `resolution = [mx, my, mz]` cells
    /// (`[1, 1, 1]`: one global majorant).
    pub fn with_majorant_resolution(
        mut self,
        resolution: [usize; 3],
    ) -> Result<Self, MajorantGridError> {
        self.majorants = MajorantGrid::new(&self, resolution)?;
        Ok(self)
    }

    /// The same grid with the majorant grid's min/max pyramid in use (`true`, the default:
    /// each tracker gets pieces at its own [`Coarseness`](super::Coarseness), see [`super::MajorantTree`]) or
    /// not (`false`: the flat DDA over the cells for every tracker). A later rebuild of the
    /// majorant grid (another resolution, interpolation, box or scale) turns it back on.
    pub fn with_majorant_hierarchy(mut self, hierarchical: bool) -> Self {
        self.majorants = self.majorants.with_hierarchy(hierarchical);
        self
    }

    /// The same voxels re-placed to fill `bounds` (the majorant grid rebuilt at its
    /// resolution): no copy of the voxels into [`Grid::new`]. With `Aabb::UNIT` after
    /// [`Grid::read_vol`] this is Mitsuba 3's default `.vol` placement (the file's box
    /// ignored; see [`Grid::read_vol`]).
    ///
    /// ```
    /// use glam::Vec3;
    /// use volumetrics::medium::{DensityScale, Grid};
    /// use volumetrics::Aabb;
    ///
    /// let scale = DensityScale::new(0.0, 1.0).unwrap();
    /// let grid = Grid::new([2, 1, 1], vec![1.0, 3.0], Aabb::UNIT, scale).unwrap();
    /// let moved = grid.with_bounds(Aabb::new(Vec3::splat(10.0), Vec3::splat(12.0)).unwrap());
    /// assert_eq!(moved.density(Vec3::new(11.0, 11.0, 11.0)), 2.0);
    /// assert_eq!(moved.density(Vec3::new(0.5, 0.5, 0.5)), 0.0);
    /// ```
    pub fn with_bounds(mut self, bounds: Aabb) -> Self {
        self.bounds = bounds;
        self.set_interpolation(self.interpolation);
        self.majorants = MajorantGrid::build(&self, self.majorants.resolution());
        self
    }

    /// The same voxels with another density-to-coefficient scale (the majorant grid rebuilt
    /// at its resolution). Fails with [`GridError::Overflow`] where `mu_t` at the largest
    /// density would, as [`Grid::new`] does.
    ///
    /// ```
    /// use glam::Vec3;
    /// use volumetrics::medium::{DensityScale, Grid};
    /// use volumetrics::{Aabb, Medium};
    ///
    /// let grid = Grid::new([1, 1, 1], vec![2.0], Aabb::UNIT, DensityScale::new(0.0, 1.0).unwrap())
    ///     .unwrap()
    ///     .with_scale(DensityScale::from_extinction_albedo(10.0, 0.5).unwrap())
    ///     .unwrap();
    /// assert_eq!(grid.coefficients(Vec3::splat(0.5)).mu_t(), 20.0);
    /// ```
    pub fn with_scale(mut self, scale: DensityScale) -> Result<Self, GridError> {
        check_overflow(scale, densest(&self.voxels))?;
        self.scale = scale;
        self.majorants = MajorantGrid::build(&self, self.majorants.resolution());
        Ok(self)
    }

    fn set_interpolation(&mut self, interpolation: Interpolation) {
        self.interpolation = interpolation;
        let [nx, ny, _] = self.resolution;
        self.lanes_fast =
            interpolation == Interpolation::Trilinear && self.fast && nx * ny <= FAST_AXIS_LIMIT;
        (self.to_index_scale, self.to_index_offset) =
            index_map(self.resolution, self.bounds, interpolation);
        self.lane_constants = lanes::LaneConstants::new(self);
    }

    /// The resolution `[nx, ny, nz]`.
    #[inline]
    pub fn resolution(&self) -> [usize; 3] {
        self.resolution
    }

    /// The voxel densities, x fastest: index `(z * ny + y) * nx + x`.
    #[inline]
    pub fn voxels(&self) -> &[f32] {
        &self.voxels
    }

    /// The density of voxel `[x, y, z]`, `None` outside the resolution.
    #[inline]
    pub fn voxel(&self, [x, y, z]: [usize; 3]) -> Option<f32> {
        let [nx, ny, nz] = self.resolution;
        (x < nx && y < ny && z < nz).then(|| self.voxels[(z * ny + y) * nx + x])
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

    /// The interpolated density at `p` (`0` outside the box).
    #[inline(always)]
    pub fn density(&self, p: Vec3) -> f32 {
        // Box test and index map on SIMD lanes (the same IEEE operations as on `Vec3`).
        let q = Vec3A::from(p);
        let inside = q.cmpge(self.bounds.min().into()) & q.cmple(self.bounds.max().into());
        if !inside.all() {
            return 0.0;
        }
        let x = (q * Vec3A::from(self.to_index_scale) + Vec3A::from(self.to_index_offset))
            .max(Vec3A::ZERO);
        match self.interpolation {
            Interpolation::Trilinear if self.fast => self.trilinear_fast(x),
            Interpolation::Trilinear => self.trilinear(x.into()),
            // x >= 0, so truncation is floor (`f32::floor` is a library call on baseline
            // x86-64).
            Interpolation::Nearest => {
                self.voxels[self.linear(Vec3::from(x).as_uvec3().min(self.max_voxel))]
            }
        }
    }

    /// The linear index of voxel `i` (in range).
    #[inline(always)]
    fn linear(&self, i: UVec3) -> usize {
        i.x as usize + i.y as usize * self.stride[0] + i.z as usize * self.stride[1]
    }

    /// Trilinear interpolation at the continuous index `x >= 0`: the border clamp beyond
    /// `n - 1` comes from the clamped lower corner and weight. Out of line: it serves only
    /// grids the fast lookup does not (`nx = 1`, or an axis above `2^22` voxels), and inlined
    /// into the walk its registers would crowd the fast path's.
    #[inline(never)]
    #[cold]
    fn trilinear(&self, x: Vec3) -> f32 {
        let i = x.as_uvec3().min(self.max_base);
        let f = (x - i.as_vec3()).min(Vec3::ONE);
        let base = self.linear(i);
        let [dx, dy, dz] = self.step;
        let v = &self.voxels;
        let pair = |k: usize| [v[k], v[k + dx]];
        blend(
            [
                pair(base),
                pair(base + dy),
                pair(base + dz),
                pair(base + dz + dy),
            ],
            f,
        )
    }

    /// [`Grid::trilinear`] for grids with `nx >= 2` and axes of at most `2^22` voxels, with
    /// the same result and fewer instructions: the lower corner `floor(x)` on SIMD lanes
    /// (on x86-64 by truncation, `cvttps2dq`; elsewhere without float-to-int conversions:
    /// `x + 2^23` rounds `x` to the nearest integer, held in the low mantissa bits, and one
    /// step down where that rounded up gives the floor), and the eight voxels read from the
    /// slice starting at the cell's lower corner.
    #[inline(always)]
    fn trilinear_fast(&self, x: Vec3A) -> f32 {
        #[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
        let i = sse2::floor_min3(x, self.max_base_f);
        #[cfg(not(all(target_arch = "x86_64", target_feature = "sse2")))]
        let i = float_floor(x).min(self.max_base_f);
        let f = (x - i).min(Vec3A::ONE);
        let [ix, iy, iz] = float_int(i);
        let base = ix + iy * self.stride[0] + iz * self.stride[1];
        // Indexed reads, each bounds-checked: fewer instructions than `cell_pairs`, but a
        // shorter dependency chain, which a lone lookup needs more (measured: 5% faster as a
        // bare lookup; the four-lane lookup is the other way round).
        let [_, dy, dz] = self.step;
        let v = &self.voxels[base..];
        let pair = |k: usize| -> [f32; 2] { [v[k], v[k + 1]] };
        blend([pair(0), pair(dy), pair(dz), pair(dz + dy)], f.into())
    }
}

impl Grid {
    /// The x-pairs `[v(x0), v(x1)]` of the trilinear cell whose lower corner has linear index
    /// `base`, at rows `(y0, z0)`, `(y1, z0)`, `(y0, z1)`, `(y1, z1)` (the four-lane lookup).
    ///
    /// The eight voxels lie in `voxels[base .. base + dz + dy + 2]` as four x-pairs at offsets
    /// 0, dy, dz and dz + dy. Each pair is read at the start or at the end of a sub-slice
    /// whose length the compiler knows, so the four reads cost two bounds checks (the cell
    /// slice and `upper`) instead of eight.
    #[inline(always)]
    pub(super) fn cell_pairs(&self, base: usize) -> [[f32; 2]; 4] {
        let [_, _, dz] = self.step;
        let cell = &self.voxels[base..base + self.cell_span];
        let upper = &cell[dz..]; // length dy + 2: pairs at 0 (offset dz) and at its end
        let lower = &cell[..upper.len()]; // length dy + 2: pairs at 0 and dy
        let first = |s: &[f32]| -> [f32; 2] { [s[0], s[1]] };
        let last = |s: &[f32]| -> [f32; 2] { [s[s.len() - 2], s[s.len() - 1]] };
        [first(lower), last(lower), first(upper), last(upper)]
    }
}

/// The map from a world point to the continuous voxel index of a grid of `resolution`
/// filling `bounds`, as `(scale, offset)`: `x = p scale + offset = u n - 0.5` (trilinear) or
/// `u n` (nearest), with `u = (p - min) / extent`.
pub(super) fn index_map(
    resolution: [usize; 3],
    bounds: Aabb,
    interpolation: Interpolation,
) -> (Vec3, Vec3) {
    let half = match interpolation {
        Interpolation::Trilinear => 0.5,
        Interpolation::Nearest => 0.0,
    };
    let [nx, ny, nz] = resolution;
    let scale = Vec3::new(nx as f32, ny as f32, nz as f32) / bounds.extent();
    (scale, -bounds.min() * scale - Vec3::splat(half))
}

/// The box test and index map of a lookup at `p`: the continuous voxel index
/// `max(p scale + offset, 0)` (see [`index_map`]), or `None` outside the closed box. On SIMD
/// lanes, with the same IEEE operations as on `Vec3`: the sparse grid's lookup. The dense
/// grid's [`Grid::density`] writes the same operations out in line, because calling this
/// (its `Option`) cost the dense grey walk 2.2% more instructions per ratio collision
/// (callgrind, `walk_cost ratio 10000 64 1 1 --once`: 134.08 against 131.25);
/// `tests/sparse_grid.rs` checks that the two place points bit for bit alike.
#[inline(always)]
pub(super) fn continuous_index(bounds: &Aabb, scale: Vec3, offset: Vec3, p: Vec3) -> Option<Vec3A> {
    let q = Vec3A::from(p);
    let inside = q.cmpge(bounds.min().into()) & q.cmple(bounds.max().into());
    if !inside.all() {
        return None;
    }
    Some((q * Vec3A::from(scale) + Vec3A::from(offset)).max(Vec3A::ZERO))
}

/// `2^23`: adding it to a float in `[0, 2^22]` rounds it to an integer stored in the low
/// mantissa bits.
pub(super) const FLOAT_INT_SHIFT: f32 = 8_388_608.0;
/// The largest axis resolution the fast lookup handles (`x <= n - 0.5 < 2^22`).
pub(super) const FAST_AXIS_LIMIT: usize = 1 << 22;

/// `floor(x)` on SIMD lanes for `x` in `[0, 2^22]`, without float-to-int conversions:
/// `x + 2^23` rounds `x` to the nearest integer, held in the low mantissa bits; one step down
/// where that rounded up gives the floor.
#[inline(always)]
pub(super) fn float_floor(x: Vec3A) -> Vec3A {
    let shift = Vec3A::splat(FLOAT_INT_SHIFT);
    let nearest = (x + shift) - shift;
    nearest - Vec3A::select(nearest.cmpgt(x), Vec3A::ONE, Vec3A::ZERO)
}

/// The whole numbers `i` in `[0, 2^22]` as integers, read from the mantissa bits of
/// `i + 2^23` (no saturating float-to-int conversion).
#[inline(always)]
pub(super) fn float_int(i: Vec3A) -> [usize; 3] {
    (i + Vec3A::splat(FLOAT_INT_SHIFT))
        .to_array()
        .map(|c| (c.to_bits() - FLOAT_INT_SHIFT.to_bits()) as usize)
}

/// The trilinear blend of the cell's corner pairs `[v(x0), v(x1)]` at rows `(y0, z0)`,
/// `(y1, z0)`, `(y0, z1)`, `(y1, z1)`, with weights `f`: x first, then y, then z.
#[inline(always)]
pub(super) fn blend(c: [[f32; 2]; 4], f: Vec3) -> f32 {
    let y0 = lerp(
        lerp(c[0][0], c[0][1], f.x),
        lerp(c[1][0], c[1][1], f.x),
        f.y,
    );
    let y1 = lerp(
        lerp(c[2][0], c[2][1], f.x),
        lerp(c[3][0], c[3][1], f.x),
        f.y,
    );
    lerp(y0, y1, f.z)
}

impl Medium for Grid {
    type Majorants<'a> = GridMajorants<'a>;

    /// Trilinear lookups run on four SIMD lanes ([`Grid::coefficients_x4`](Medium::coefficients_x4)).
    const VECTORISED_LOOKUP: bool = true;

    /// One lookup; always inlined: the walk calls it once per tentative collision.
    #[inline(always)]
    fn coefficients(&self, p: Vec3) -> Coefficients {
        self.scale.coefficients(self.density(p))
    }

    /// Four lookups on SIMD lanes (the same IEEE operations per lane as the scalar lookup, bit for bit) for trilinear grids with the fast
    /// lookup and at most `2^22` voxels per xy-slice; others take the scalar lookup per lane.
    #[inline(always)]
    fn coefficients_x4(&self, points: &Points4, lanes: usize) -> Coefficients4 {
        if self.lanes_fast {
            self.scale.coefficients_x4(self.trilinear_x4(points))
        } else {
            scalar_x4(self, points, lanes)
        }
    }

    super::forward::majorants_of_grid!(majorants);
}
