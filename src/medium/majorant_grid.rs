//! A coarse grid of extinction bounds over a [`Grid`], walked by a 3D DDA.

use super::grid::{FAST_AXIS_LIMIT, Grid, Interpolation, float_floor, float_int, voxel_count};
use super::majorant_tree::{Coarseness, MajorantTree, TreeWalk};
use super::voxel_blocks::{VoxelBlocks, cell_bounds};
use super::voxel_faces::{FaceRule, Geometric, Snapped, VoxelFaces};
use super::{MajorantSegment, Points4};
use crate::{Aabb, Ray};
use glam::{Vec3, Vec3A, Vec4};
use std::fmt;

/// The bounds of `mu_t` over one majorant cell: `minorant <= mu_t <= majorant` at every point
/// of the cell.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CellBound {
    /// Upper bound of `mu_t` in the cell.
    pub majorant: f32,
    /// Lower bound of `mu_t` in the cell.
    pub minorant: f32,
}

/// A coarse grid of `[mx, my, mz]` cells over a [`Grid`]'s box, each holding a
/// [`CellBound`] of the *interpolated* `mu_t`, and the 3D DDA (Amanatides, Woo 1987) that
/// turns it into [`MajorantSegment`]s along a ray.
///
/// **Footprint.** A cell spanning normalised `[c0, c1]` on an axis of `n` voxels is bounded
/// by the min and max of every voxel the lookup can read for a point in it:
///
/// - trilinear: voxel indices `floor(c0 n - 0.5) ..= floor(c1 n - 0.5) + 1` (clamped to
///   `[0, n - 1]`), so a dense voxel just outside the cell, which the interpolation blends
///   in, is covered; the range is taken `1/1024` voxel wider on each side, so a lookup whose
///   position rounds across a cell boundary that falls exactly on a voxel centre is still
///   covered (the range is unchanged when `n` is a multiple of `m`), and wider by four times
///   what rounding can move a lookup's index (negligible near the origin; several voxels for
///   a box a few ulps across far from it);
/// - nearest: the voxels the cell overlaps, `floor(c0 n) ..= ceil(c1 n) - 1`, with no
///   margin: at voxel resolution (`m = n`) every piece is constant (`minorant ==
///   majorant`), which regular tracking needs. Instead of a margin, the walks (flat and
///   pyramid) place every interior face crossing at the f32 distance where the lookup's
///   own voxel index leaves the cell's voxels (`VoxelFaces`, in `voxel_faces.rs`): every
///   lookup in a piece reads a voxel of the piece's cell, by construction, in any box at any
///   distance from the origin, for [`Grid`] and [`SparseGrid`](super::SparseGrid) alike.
///   Regular tracking on a nearest grid at voxel resolution is then exact to f32 (no lookup;
///   `tau` summed over pieces that end where the lookups change voxel). Not covered: a
///   nearest grid inside a [`Transformed`](super::Transformed), whose lookups map each world
///   point to the local frame while its pieces come from the local ray, a few ulps apart at
///   piece ends.
///
/// Trilinear bounds over non-constant cells are widened by three ulps of density (each of
/// the three nested `a + f (b - a)` may round one ulp past its end values), and `mu_t`
/// bounds are computed from the density bounds through the same [`DensityScale`]
/// arithmetic as a lookup, so they hold bit for bit; a constant cell stays exactly constant.
///
/// The bounds are promised for points in the box, and the pieces cover only distances whose
/// f32 points `ray.at(t)` lie in it ([`Aabb::clip_inside`]): a ray entering along an edge or
/// grazing a face has distances at the ends of its clipped stretch whose points round
/// outside, where a lookup reads vacuum, below the piece's minorant.
///
/// **Walk.** Pieces come in order along the ray; consecutive cells with identical bounds are
/// merged into one piece, cells with majorant `0` are skipped (vacuum gaps), and a walk visits
/// at most `mx + my + mz` cells, whatever the ray (axis-parallel with `+-0.0` components,
/// grazing, starting inside, missing, `t_max = inf`).
///
/// [`DensityScale`]: super::DensityScale
///
/// ```
/// use glam::Vec3;
/// use volumetrics::medium::{DensityScale, Grid};
/// use volumetrics::{Aabb, Medium, Ray};
///
/// // 8 voxels along x, vacuum except voxel 3 (density 10); 4 majorant cells of 2 voxels.
/// let mut voxels = vec![0.0; 8];
/// voxels[3] = 10.0;
/// let grid = Grid::new([8, 1, 1], voxels, Aabb::UNIT, DensityScale::new(0.0, 1.0).unwrap())
///     .unwrap()
///     .with_majorant_resolution([4, 1, 1])
///     .unwrap();
/// // Cell 2 (voxels 4, 5) blends voxel 3 in near its lower face: its footprint covers it.
/// assert!(grid.majorant_grid().cell([2, 0, 0]).unwrap().majorant >= 10.0);
/// let ray = Ray::new(Vec3::new(-1.0, 0.5, 0.5), Vec3::X).unwrap();
/// let pieces: Vec<_> = grid.majorants(&ray, 0.0, f32::INFINITY).collect();
/// // Cells 1 and 2 share their bounds and merge; cells 0 and 3 are vacuum and skipped.
/// assert_eq!(pieces.len(), 1);
/// assert_eq!((pieces[0].t_min, pieces[0].t_max), (1.25, 1.75));
/// ```
#[derive(Clone)]
pub struct MajorantGrid {
    resolution: [usize; 3],
    cells: Vec<CellBound>,
    bounds: Aabb,
    /// World point -> continuous cell coordinate `u m`.
    to_cell_scale: Vec3,
    to_cell_offset: Vec3,
    /// `m - 1` per axis as floats: the last cell, for the float floor of the DDA set-up.
    last_cell: Vec3A,
    /// Linear-index strides `[1, mx, mx my]`.
    strides: [i32; 3],
    /// Whether every axis has at most `2^22` cells (the float floor is exact there).
    fast: bool,
    /// The min/max pyramid over the cells, for coarser pieces ([`MajorantGrid::along_with`]).
    tree: MajorantTree,
    /// Whether [`MajorantGrid::along_with`] uses the pyramid (else it is the flat DDA).
    hierarchical: bool,
    /// A nearest grid's lookup index map: the walks put piece ends where the lookup's voxel
    /// index crosses cell faces ([`VoxelFaces`]); `None` for trilinear grids.
    faces: Option<VoxelFaces>,
}

/// Why a [`MajorantGrid`] could not be built.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MajorantGridError {
    /// A resolution component is zero.
    ZeroResolution,
    /// The grid would hold more cells than
    /// [`MajorantGrid::MAX_CELLS`] or the voxel grid's own voxel count, whichever is larger
    /// (and at most `2^31 - 1`): a majorant grid finer than its voxels bounds nothing
    /// better, and one of `2^24` cells (128 MiB) is already far past the resolutions that
    /// pay (docs/efficiency.md).
    TooLarge,
}

impl fmt::Display for MajorantGridError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            MajorantGridError::ZeroResolution => {
                "majorant grid resolution must be non-zero on every axis"
            }
            MajorantGridError::TooLarge => {
                "majorant grid has more cells than max(2^24, voxel count)"
            }
        })
    }
}

impl std::error::Error for MajorantGridError {}

impl fmt::Debug for MajorantGrid {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("MajorantGrid")
            .field("resolution", &self.resolution)
            .field("bounds", &self.bounds)
            .finish_non_exhaustive()
    }
}

/// Widening of the trilinear footprint, in voxels (see [`MajorantGrid`]).
const FOOTPRINT_MARGIN: f64 = 1.0 / 1024.0;

/// The trilinear footprint's widening on `axis` of `n` voxels over `bounds`, in voxels:
/// [`FOOTPRINT_MARGIN`] plus four times what rounding can move a lookup's continuous index
/// there, one ulp of the largest coordinate in voxels (the f32 point `o + d t`) and one ulp
/// of the index itself (`p n / extent + offset`). Negligible for a box near the origin
/// (`6e-5` voxels for 64 voxels over `[0, 1]`); several voxels for a box a few ulps across
/// far from it (issue 11's torture suite: a box `0.004` wide at `17820`, where one ulp is
/// `0.002`, read voxels outside the cells' footprints).
pub(super) fn footprint_margin(bounds: Aabb, axis: usize, n: usize) -> f64 {
    let ulp = |x: f32| {
        let x = x.abs();
        (f32::from_bits(x.to_bits() + 1) - x) as f64
    };
    let far = bounds.min()[axis].abs().max(bounds.max()[axis].abs());
    let per_unit = n as f64 / bounds.extent()[axis] as f64;
    let index = (far as f64 * per_unit) as f32;
    FOOTPRINT_MARGIN + 4.0 * (ulp(far) * per_unit + ulp(index))
}

/// The inclusive voxel range `(lo, hi)` that cell `j` of `m` reads on an axis of `n` voxels.
pub(super) fn footprint(
    interpolation: Interpolation,
    j: usize,
    m: usize,
    n: usize,
    margin: f64,
) -> (usize, usize) {
    let (j, m, n) = (j as u128, m as u128, n as u128);
    let last = n - 1;
    let (lo, hi) = match interpolation {
        Interpolation::Trilinear => {
            // Continuous index x = u n - 0.5 at the cell's faces u = j / m and (j + 1) / m.
            let x = |k: u128| (k * n) as f64 / m as f64 - 0.5;
            let lo = (x(j) - margin).floor().max(0.0) as u128;
            let hi = (x(j + 1) + margin).floor().max(-1.0) as i128 + 1;
            (lo, hi as u128)
        }
        Interpolation::Nearest => (j * n / m, ((j + 1) * n).div_ceil(m) - 1),
    };
    let lo = lo.min(last);
    (lo as usize, hi.clamp(lo, last) as usize)
}

/// `x` moved `k` ulps up (toward `f32::MAX`), for finite `x >= 0`.
pub(super) fn ulps_up(x: f32, k: u32) -> f32 {
    f32::from_bits(x.to_bits() + k).min(f32::MAX)
}

/// `x` moved `k` ulps down, not below `0`, for finite `x >= 0` (`-0.0` included: its sign
/// bit is dropped first, so it gives `0.0`, not a NaN).
pub(super) fn ulps_down(x: f32, k: u32) -> f32 {
    f32::from_bits((x.to_bits() & !(1 << 31)).saturating_sub(k))
}

impl MajorantGrid {
    /// The bounds of `grid`'s interpolated `mu_t` over `resolution = [mx, my, mz]` cells.
    ///
    /// Fails with [`MajorantGridError::TooLarge`] before allocating anything when the grid
    /// would hold more than `max(MAX_CELLS, voxel count)` cells (and more than `2^31 - 1`,
    /// the DDA's index range): the memory a majorant grid takes is then at most twice its
    /// voxels'. Each cell's bound is the min and max over its footprint block of voxels,
    /// read in place (no intermediate allocation).
    pub fn new(grid: &Grid, resolution: [usize; 3]) -> Result<Self, MajorantGridError> {
        Self::checked(grid, resolution)
    }

    /// [`MajorantGrid::new`] over any voxel storage (the sparse grid's too).
    pub(crate) fn checked(
        grid: &impl VoxelBlocks,
        resolution: [usize; 3],
    ) -> Result<Self, MajorantGridError> {
        let count = match voxel_count(resolution) {
            Ok(count) => count,
            Err(super::GridError::ZeroDimension) => {
                return Err(MajorantGridError::ZeroResolution);
            }
            Err(_) => return Err(MajorantGridError::TooLarge),
        };
        // The DDA keeps cell indices and strides in i32 (a smaller walk state).
        let voxels = voxel_count(grid.resolution()).unwrap_or(usize::MAX);
        let limit = voxels.max(Self::MAX_CELLS).min(i32::MAX as usize);
        if count > limit {
            return Err(MajorantGridError::TooLarge);
        }
        Ok(Self::from_blocks(grid, resolution))
    }

    /// The most cells a majorant grid may have beyond its voxel count: `2^24` (16.8 million
    /// cells, 128 MiB). A grid may always have as many cells as voxels (the voxel
    /// resolution, which regular tracking on nearest grids needs).
    pub const MAX_CELLS: usize = 1 << 24;

    /// A grid with no cells, standing in while its [`Grid`] is assembled.
    pub(crate) fn empty() -> Self {
        Self {
            resolution: [0; 3],
            cells: Vec::new(),
            bounds: Aabb::UNIT,
            to_cell_scale: Vec3::ZERO,
            to_cell_offset: Vec3::ZERO,
            last_cell: Vec3A::ZERO,
            strides: [0; 3],
            fast: false,
            tree: MajorantTree::new(&[CellBound::default()], [1; 3], Aabb::UNIT),
            hierarchical: true,
            faces: None,
        }
    }

    /// [`MajorantGrid::new`] for a resolution already known to be valid.
    pub(crate) fn build(grid: &Grid, resolution: [usize; 3]) -> Self {
        Self::from_blocks(grid, resolution)
    }

    /// [`MajorantGrid::build`] over any voxel storage: the cells from [`cell_bounds`].
    pub(crate) fn from_blocks(grid: &impl VoxelBlocks, resolution: [usize; 3]) -> Self {
        let cells = cell_bounds(grid, resolution);
        let bounds = grid.bounds();
        let m = Vec3::new(
            resolution[0] as f32,
            resolution[1] as f32,
            resolution[2] as f32,
        );
        let to_cell_scale = m / bounds.extent();
        let [mx, my, _] = resolution;
        let tree = MajorantTree::new(&cells, resolution, bounds);
        Self {
            resolution,
            cells,
            bounds,
            to_cell_scale,
            to_cell_offset: -bounds.min() * to_cell_scale,
            last_cell: Vec3A::from(m) - Vec3A::ONE,
            strides: [1, mx as i32, (mx * my) as i32],
            fast: resolution.iter().all(|&m| m <= FAST_AXIS_LIMIT),
            tree,
            hierarchical: true,
            faces: VoxelFaces::new(grid.interpolation(), grid.resolution(), bounds, resolution),
        }
    }

    /// The resolution `[mx, my, mz]`.
    #[inline]
    pub fn resolution(&self) -> [usize; 3] {
        self.resolution
    }

    /// The box the cells tile.
    #[inline]
    pub fn bounds(&self) -> Aabb {
        self.bounds
    }

    /// The bounds of every cell, x fastest (index `(z * my + y) * mx + x`).
    #[inline]
    pub fn cells(&self) -> &[CellBound] {
        &self.cells
    }

    /// The bounds of cell `[x, y, z]`, `None` outside the resolution.
    #[inline]
    pub fn cell(&self, [x, y, z]: [usize; 3]) -> Option<CellBound> {
        let [mx, my, mz] = self.resolution;
        (x < mx && y < my && z < mz).then(|| self.cells[(z * my + y) * mx + x])
    }

    /// The cell containing `p` (faces belong to the upper cell, the box's upper faces to the
    /// last), `None` outside the box.
    #[inline(always)]
    pub fn cell_index(&self, p: Vec3) -> Option<[usize; 3]> {
        if !self.bounds.contains(p) {
            return None;
        }
        let g = p * self.to_cell_scale + self.to_cell_offset;
        Some(std::array::from_fn(|a| {
            (g[a].max(0.0) as usize).min(self.resolution[a] - 1)
        }))
    }

    /// Whether [`MajorantGrid::point_majorant`] is worth thinning against: several cells under
    /// the pyramid (whose root is then the coarsest piece), trilinear interpolation (a nearest
    /// grid's lookup may read a voxel of the neighbouring cell at a face).
    /// (And at most `2^24` cells, so that [`MajorantGrid::point_majorants_x4`] forms the
    /// linear index exactly in f32.)
    #[inline(always)]
    pub fn has_point_majorants(&self) -> bool {
        (2..=1 << 24).contains(&self.cells.len()) && self.hierarchical && self.faces.is_none()
    }

    /// [`MajorantGrid::point_majorant`] at four points on SIMD lanes, lane for lane the same
    /// cell (the same IEEE operations: `g = p s + o` per axis, the floor of `g` clamped to
    /// `[0, m - 1]`, the linear index formed in f32, exact below `2^24` cells).
    #[inline(always)]
    pub fn point_majorants_x4(&self, p: &Points4) -> Vec4 {
        let (s, o) = (self.to_cell_scale, self.to_cell_offset);
        let [mx, my, mz] = self.resolution.map(|m| m as f32);
        let cell = |c: Vec4, s: f32, o: f32, m: f32| {
            (c * s + Vec4::splat(o))
                .max(Vec4::ZERO)
                .min(Vec4::splat(m - 1.0))
                .floor()
        };
        let (x, y, z) = (
            cell(p.x, s.x, o.x, mx),
            cell(p.y, s.y, o.y, my),
            cell(p.z, s.z, o.z, mz),
        );
        let linear = (x + Vec4::splat(mx) * (y + Vec4::splat(my) * z)).to_array();
        let (lo, hi) = (self.bounds.min(), self.bounds.max());
        let inside = p.x.cmpge(Vec4::splat(lo.x))
            & p.x.cmple(Vec4::splat(hi.x))
            & p.y.cmpge(Vec4::splat(lo.y))
            & p.y.cmple(Vec4::splat(hi.y))
            & p.z.cmpge(Vec4::splat(lo.z))
            & p.z.cmple(Vec4::splat(hi.z));
        let bound = |k: usize| self.cells[linear[k] as usize].majorant;
        Vec4::select(
            inside,
            Vec4::new(bound(0), bound(1), bound(2), bound(3)),
            Vec4::INFINITY,
        )
    }

    /// The majorant of the cell holding `p` ([`MajorantGrid::cell_index`]), `f32::INFINITY`
    /// outside the box. On a trilinear grid every cell's bound holds over the cell's box and
    /// what rounding can move a lookup's index by (the footprint's margin), so it bounds
    /// `mu_t(p)` for the cell `p` is put in.
    #[inline(always)]
    pub fn point_majorant(&self, p: Vec3) -> f32 {
        match self.cell_index(p) {
            Some([x, y, z]) => {
                let [mx, my, _] = self.resolution;
                self.cells[(z * my + y) * mx + x].majorant
            }
            None => f32::INFINITY,
        }
    }

    /// The largest majorant of any cell: the one global majorant of the medium.
    pub fn max_majorant(&self) -> f32 {
        self.cells.iter().fold(0.0, |m, c| m.max(c.majorant))
    }

    /// The majorant pieces along `ray` over `[t_min, t_max]`, by a 3D DDA over the cells.
    #[inline(always)]
    pub fn along(&self, ray: &Ray, t_min: f32, t_max: f32) -> GridMajorants<'_> {
        let done = GridMajorants {
            pieces: Pieces::Done,
        };
        let Some((t0, t1)) = self.bounds.clip_inside(ray, t_min, t_max) else {
            return done;
        };
        if t0 >= t1 || self.cells.is_empty() {
            return done;
        }
        if let [bound] = self.cells[..] {
            // One cell (a global majorant): one piece, no DDA state at all.
            return GridMajorants {
                pieces: one_piece(bound, t0, t1).map_or(Pieces::Done, Pieces::One),
            };
        }
        GridMajorants {
            pieces: match &self.faces {
                None => Pieces::Dda(self.dda(ray, t0, t1, Geometric)),
                Some(faces) => Pieces::Snapped(self.dda(ray, t0, t1, faces.along(ray))),
            },
        }
    }

    /// For a one-cell grid, its piece along `ray` over `[t_min, t_max]` (or `None` where the
    /// ray misses it or its majorant is zero), the same as [`MajorantGrid::along`] yields;
    /// `None` for a grid of several cells.
    #[inline(always)]
    pub fn single(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<Option<MajorantSegment>> {
        self.single_with(ray, t_min, t_max, Coarseness::FINEST)
    }

    /// The same grid with its pyramid of coarser bounds in use (`true`, the default) or not
    /// (`false`: [`MajorantGrid::along_with`] is the flat DDA at every coarseness).
    pub fn with_hierarchy(mut self, hierarchical: bool) -> Self {
        self.hierarchical = hierarchical;
        self
    }

    /// Whether [`MajorantGrid::along_with`] uses the pyramid.
    pub fn is_hierarchical(&self) -> bool {
        self.hierarchical
    }

    /// The min/max pyramid over the cells.
    pub fn tree(&self) -> &MajorantTree {
        &self.tree
    }

    /// The majorant pieces along `ray` over `[t_min, t_max]` at `coarseness`: the flat DDA
    /// ([`MajorantGrid::along`]) at [`Coarseness::FINEST`] or without the hierarchy, else
    /// the hierarchical DDA over the pyramid ([`MajorantTree`]), whose pieces are unions of
    /// cells bounded by the largest majorant and smallest minorant among them.
    #[inline(always)]
    pub fn along_with(
        &self,
        ray: &Ray,
        t_min: f32,
        t_max: f32,
        coarseness: Coarseness,
    ) -> GridMajorants<'_> {
        if !self.hierarchical || coarseness == Coarseness::FINEST || self.cells.len() < 2 {
            return self.along(ray, t_min, t_max);
        }
        let done = GridMajorants {
            pieces: Pieces::Done,
        };
        let Some((t0, t1)) = self.bounds.clip_inside(ray, t_min, t_max) else {
            return done;
        };
        if t0 >= t1 {
            return done;
        }
        if self.tree.root_suffices(coarseness) {
            return GridMajorants {
                pieces: one_piece(self.tree.root(), t0, t1).map_or(Pieces::Done, Pieces::One),
            };
        }
        GridMajorants {
            pieces: match &self.faces {
                None => Pieces::Tree(self.tree.walk(ray, t0, t1, coarseness, Geometric)),
                Some(faces) => {
                    Pieces::SnappedTree(self.tree.walk(ray, t0, t1, coarseness, faces.along(ray)))
                }
            },
        }
    }

    /// [`MajorantGrid::single`] at `coarseness`: also `Some` when the pyramid's root
    /// suffices (one global piece), exactly as [`MajorantGrid::along_with`] yields.
    #[inline(always)]
    pub fn single_with(
        &self,
        ray: &Ray,
        t_min: f32,
        t_max: f32,
        coarseness: Coarseness,
    ) -> Option<Option<MajorantSegment>> {
        // The one bound of the whole box: a one-cell grid's cell, or the pyramid's root where
        // it suffices at this coarseness.
        let bound = match self.cells[..] {
            [bound] => bound,
            _ if self.hierarchical
                && coarseness != Coarseness::FINEST
                && self.tree.root_suffices(coarseness) =>
            {
                self.tree.root()
            }
            _ => return None,
        };
        Some(
            self.bounds
                .clip_inside(ray, t_min, t_max)
                .and_then(|(t0, t1)| one_piece(bound, t0, t1)),
        )
    }

    /// The DDA walk over the cells from the clipped start `t0` to `t1` (more than one cell),
    /// its faces placed by `rule`.
    fn dda<R: FaceRule>(&self, ray: &Ray, t0: f32, t1: f32, rule: R) -> Dda<'_, R> {
        let mut walk = Dda {
            cells: &self.cells,
            index: 0,
            cell: [0; 3],
            step: [0; 3],
            limit: [0; 3],
            stride: [0; 3],
            t_next: [f32::INFINITY; 3],
            t_delta: [f32::INFINITY; 3],
            t: t0,
            t_end: t1,
            done: false,
            rule,
        };
        if self.fast {
            self.set_up_lanes(&mut walk, ray, t0);
        } else {
            self.set_up_axes(&mut walk, ray, t0);
        }
        if R::SNAPS {
            walk.snap_start(self.strides);
        }
        walk
    }

    /// The DDA set-up of [`MajorantGrid::along`] at the clipped start `t0` on SIMD lanes,
    /// for axes of at most `2^22` cells: the same IEEE operations as
    /// [`MajorantGrid::set_up_axes`], the cell index by the float floor.
    #[inline(always)]
    fn set_up_lanes<R: FaceRule>(&self, walk: &mut Dda<'_, R>, ray: &Ray, t0: f32) {
        let scale = Vec3A::from(self.to_cell_scale);
        let g0 = Vec3A::from(ray.at(t0)) * scale + Vec3A::from(self.to_cell_offset);
        let gd = Vec3A::from(ray.direction()) * scale;
        // `max` first: a NaN coordinate lands in cell 0, as `f32::max` would put it.
        let cell = float_floor(g0.max(Vec3A::ZERO).min(self.last_cell));
        let inv = gd.recip();
        let (up, down) = (gd.cmpgt(Vec3A::ZERO), gd.cmplt(Vec3A::ZERO));
        let t = Vec3A::splat(t0);
        let inf = Vec3A::INFINITY;
        // Crossing the next face along each axis; an axis with a +-0.0 component never
        // steps (its t_next stays infinite).
        let next_up = t + (cell + Vec3A::ONE - g0) * inv;
        let next_down = t + (cell - g0) * inv;
        walk.t_next = Vec3A::select(up, next_up, Vec3A::select(down, next_down, inf)).into();
        walk.t_delta = Vec3A::select(up, inv, Vec3A::select(down, -inv, inf)).into();
        let cell = float_int(cell);
        let (up, down) = (up.bitmask(), down.bitmask());
        for (a, &cell) in cell.iter().enumerate() {
            let (up, down) = ((up >> a) & 1 != 0, (down >> a) & 1 != 0);
            let step = up as i32 - down as i32;
            walk.cell[a] = cell as i32;
            walk.index += cell * self.strides[a] as usize;
            walk.step[a] = step;
            walk.limit[a] = if up {
                self.resolution[a] as i32
            } else {
                -(down as i32)
            };
            walk.stride[a] = step * self.strides[a];
        }
    }

    /// The DDA set-up of [`MajorantGrid::along`] at the clipped start `t0`, axis by axis.
    fn set_up_axes<R: FaceRule>(&self, walk: &mut Dda<'_, R>, ray: &Ray, t0: f32) {
        let g0 = (ray.at(t0) * self.to_cell_scale + self.to_cell_offset).to_array();
        let gd = (ray.direction() * self.to_cell_scale).to_array();
        for a in 0..3 {
            let m = self.resolution[a];
            let cell = (g0[a].max(0.0) as usize).min(m - 1);
            walk.cell[a] = cell as i32;
            walk.index += cell * self.strides[a] as usize;
            // Crossing the next face along the axis; an axis with a +-0.0 component never
            // steps (its t_next stays infinite).
            let inv = gd[a].recip();
            if gd[a] > 0.0 {
                walk.step[a] = 1;
                walk.limit[a] = m as i32;
                walk.t_next[a] = t0 + ((cell + 1) as f32 - g0[a]) * inv;
                walk.t_delta[a] = inv;
            } else if gd[a] < 0.0 {
                walk.step[a] = -1;
                walk.limit[a] = -1;
                walk.t_next[a] = t0 + (cell as f32 - g0[a]) * inv;
                walk.t_delta[a] = -inv;
            }
            walk.stride[a] = walk.step[a] * self.strides[a];
        }
    }
}

/// The piece of a one-cell grid over the clipped `[t0, t1]`: `None` where it is empty or its
/// majorant is zero (vacuum).
#[inline(always)]
fn one_piece(bound: CellBound, t0: f32, t1: f32) -> Option<MajorantSegment> {
    (t0 < t1 && bound.majorant > 0.0).then_some(MajorantSegment {
        t_min: t0,
        t_max: t1,
        majorant: bound.majorant,
        minorant: bound.minorant,
    })
}

/// The [`MajorantSegment`]s of a [`MajorantGrid`] along a ray, from its 3D DDA; see
/// [`MajorantGrid::along`]. No allocation; at most `mx + my + mz` cell steps.
#[derive(Clone, Debug)]
pub struct GridMajorants<'a> {
    pieces: Pieces<'a>,
}

/// What is left of a [`GridMajorants`]: nothing, the one piece of a one-cell grid, or a DDA.
#[derive(Clone, Debug)]
enum Pieces<'a> {
    Done,
    One(MajorantSegment),
    Dda(Dda<'a, Geometric>),
    Tree(TreeWalk<'a, Geometric>),
    /// A nearest grid's walks, piece ends where the lookup's voxel index changes.
    Snapped(Dda<'a, Snapped<'a>>),
    SnappedTree(TreeWalk<'a, Snapped<'a>>),
}

/// The 3D DDA state over a grid of more than one cell, its faces placed by a [`FaceRule`].
#[derive(Clone)]
struct Dda<'a, R> {
    cells: &'a [CellBound],
    /// Linear index of the current cell.
    index: usize,
    cell: [i32; 3],
    step: [i32; 3],
    /// The cell index past the grid in the step direction.
    limit: [i32; 3],
    /// Linear-index change of one step on each axis.
    stride: [i32; 3],
    /// Distance at which the ray crosses the next cell face on each axis.
    t_next: [f32; 3],
    /// Distance between face crossings on each axis.
    t_delta: [f32; 3],
    /// Start of the current cell's stretch.
    t: f32,
    /// End of the clipped segment.
    t_end: f32,
    done: bool,
    rule: R,
}

impl<R> fmt::Debug for Dda<'_, R> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Dda")
            .field("cell", &self.cell)
            .field("t", &self.t)
            .field("t_end", &self.t_end)
            .field("done", &self.done)
            .finish_non_exhaustive()
    }
}

impl<R: FaceRule> Dda<'_, R> {
    /// The rule's distance of the next face crossing on axis `a` from the current cell.
    #[inline(always)]
    fn next_face(&self, a: usize) -> f32 {
        let (k, up) = if self.step[a] > 0 {
            (self.cell[a] + 1, true)
        } else {
            (self.cell[a], false)
        };
        self.rule.face(a, k, up, self.t, self.t_end)
    }

    /// Place the walk's first cell and face crossings by the rule (`strides`: the grid's
    /// linear-index strides).
    fn snap_start(&mut self, strides: [i32; 3]) {
        for (a, stride) in strides.into_iter().enumerate() {
            let old = self.cell[a];
            let cell = self.rule.cell(a, old as usize, self.t) as i32;
            self.cell[a] = cell;
            self.index = self
                .index
                .wrapping_add_signed(((cell - old) * stride) as isize);
            if self.step[a] != 0 {
                self.t_next[a] = self.next_face(a);
            }
        }
    }

    /// Move to the next cell along the ray (Amanatides, Woo 1987): step the axis whose face
    /// comes first; `t` becomes the crossing distance, or `t_end` when the walk is over.
    #[inline]
    fn advance(&mut self) {
        let n = self.t_next;
        let a = if n[1] < n[0] { 1 } else { 0 };
        let a = if n[2] < n[a] { 2 } else { a };
        if n[a] >= self.t_end {
            self.t = self.t_end;
            self.done = true;
            return;
        }
        if self.cell[a] + self.step[a] == self.limit[a] {
            // Out through a face of the box before the clipped end: the crossing and the clip
            // rounded apart (a ray grazing a face a few ulps wide). The walk stays in the last
            // cell along this axis and goes on along the others, so every cell the ray still
            // crosses bounds its stretch (ending here gave the rest of the ray this cell's
            // bound: the torture suite's case 370325, lookups 3.7e7 under a majorant of 98).
            self.t_next[a] = f32::INFINITY;
            return;
        }
        self.cell[a] += self.step[a];
        self.t = self.t.max(n[a]);
        self.index = self.index.wrapping_add_signed(self.stride[a] as isize);
        self.t_next[a] = if R::SNAPS {
            self.next_face(a)
        } else {
            self.t_next[a] + self.t_delta[a]
        };
    }
}

impl Iterator for GridMajorants<'_> {
    type Item = MajorantSegment;

    #[inline(always)]
    fn next(&mut self) -> Option<MajorantSegment> {
        match &mut self.pieces {
            Pieces::Done => None,
            Pieces::One(piece) => {
                let piece = *piece;
                self.pieces = Pieces::Done;
                Some(piece)
            }
            Pieces::Dda(dda) => dda.next_piece(),
            Pieces::Tree(tree) => tree.next_piece(),
            Pieces::Snapped(dda) => dda.next_piece(),
            Pieces::SnappedTree(tree) => tree.next_piece(),
        }
    }
}

impl<R: FaceRule> Dda<'_, R> {
    /// The next run of equal cells with a non-zero majorant.
    #[inline]
    fn next_piece(&mut self) -> Option<MajorantSegment> {
        while !self.done {
            let bound = self.cells[self.index];
            let t_min = self.t;
            loop {
                self.advance();
                if self.done || self.cells[self.index] != bound {
                    break;
                }
            }
            if bound.majorant > 0.0 && self.t > t_min {
                return Some(MajorantSegment {
                    t_min,
                    t_max: self.t,
                    majorant: bound.majorant,
                    minorant: bound.minorant,
                });
            }
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::medium::DensityScale;
    use crate::random::uniform;

    /// The walk state a set-up leaves, field by field (floats by their bits).
    fn state(w: &Dda<'_, Geometric>) -> impl PartialEq + fmt::Debug {
        let bits = |v: [f32; 3]| v.map(f32::to_bits);
        (
            (w.index, w.cell, w.step, w.limit, w.stride),
            (bits(w.t_next), bits(w.t_delta)),
        )
    }

    /// The set-up on SIMD lanes leaves the walk bit for bit as the axis-by-axis one, for rays
    /// from everywhere, axis-parallel ones with `+-0.0` components included.
    #[test]
    fn lane_set_up_matches_axis_set_up() {
        let mut rng = rand_pcg::Pcg64Mcg::new(3);
        let bounds = Aabb::new(Vec3::new(-1.0, 0.25, 2.0), Vec3::new(3.0, 1.0, 2.5)).unwrap();
        let grid = Grid::new(
            [8, 8, 8],
            vec![1.0; 512],
            bounds,
            DensityScale::new(0.0, 1.0).unwrap(),
        )
        .unwrap();
        let mut u = || uniform(&mut rng);
        for resolution in [[2, 1, 1], [3, 5, 2], [8, 8, 8], [1, 7, 1], [1, 1, 4]] {
            let majorants = MajorantGrid::new(&grid, resolution).unwrap();
            assert!(majorants.fast);
            let mut compared = 0;
            for i in 0..4000 {
                let o = bounds.min() + (Vec3::new(u(), u(), u()) * 1.6 - 0.3) * bounds.extent();
                let mut d = bounds.min() + Vec3::new(u(), u(), u()) * bounds.extent() - o;
                // Zero out (with either sign) a component or two on some rays.
                for a in 0..3 {
                    if (i >> a) & 3 == 0 {
                        d[a] = if i & 32 == 0 { 0.0 } else { -0.0 };
                    }
                }
                let Ok(ray) = Ray::new(o, d) else { continue };
                let t_min = if i % 5 == 0 { 0.0 } else { u() };
                let Pieces::Dda(walk) = majorants.along(&ray, t_min, f32::INFINITY).pieces else {
                    continue;
                };
                let mut reference = walk.clone();
                reference.index = 0;
                reference.step = [0; 3];
                reference.limit = [0; 3];
                reference.stride = [0; 3];
                reference.t_next = [f32::INFINITY; 3];
                reference.t_delta = [f32::INFINITY; 3];
                majorants.set_up_axes(&mut reference, &ray, walk.t);
                assert_eq!(state(&walk), state(&reference), "{resolution:?} {ray:?}");
                compared += 1;
            }
            assert!(
                compared > 1000,
                "{resolution:?}: only {compared} rays meet the box"
            );
        }
    }

    /// The point majorants on SIMD lanes are the scalar ones, lane for lane, at points inside
    /// the box, on its faces and cell faces (where the floor decides the cell) and outside it,
    /// on resolutions with odd and one-cell axes.
    #[test]
    fn point_majorants_on_lanes_are_the_scalar_ones() {
        let mut rng = rand_pcg::Pcg64Mcg::new(11);
        let bounds = Aabb::new(Vec3::new(-1.0, 0.25, 2.0), Vec3::new(3.0, 1.0, 2.5)).unwrap();
        let voxels: Vec<f32> = (0..9 * 7 * 5).map(|k| ((k * 7919) % 13) as f32).collect();
        let grid = Grid::new(
            [9, 7, 5],
            voxels,
            bounds,
            DensityScale::new(0.5, 1.0).unwrap(),
        )
        .unwrap();
        let mut u = || uniform(&mut rng);
        for resolution in [[3, 5, 2], [9, 7, 5], [1, 7, 1], [4, 1, 3]] {
            let majorants = MajorantGrid::new(&grid, resolution).unwrap();
            let m = Vec3::new(
                resolution[0] as f32,
                resolution[1] as f32,
                resolution[2] as f32,
            );
            for i in 0..2000 {
                let mut point = |k: usize| {
                    let mut g = Vec3::new(u(), u(), u()) * 1.4 - 0.2;
                    // Snap a coordinate onto a cell face (the box's faces among them).
                    if (i + k) % 3 == 0 {
                        let a = (i / 3 + k) % 3;
                        g[a] = (g[a] * m[a]).round() / m[a];
                    }
                    bounds.min() + g * bounds.extent()
                };
                let ps = [point(0), point(1), point(2), point(3)];
                let lanes = Points4 {
                    x: Vec4::from_array(ps.map(|p| p.x)),
                    y: Vec4::from_array(ps.map(|p| p.y)),
                    z: Vec4::from_array(ps.map(|p| p.z)),
                };
                let on_lanes = majorants.point_majorants_x4(&lanes).to_array();
                for k in 0..4 {
                    assert_eq!(
                        on_lanes[k].to_bits(),
                        majorants.point_majorant(ps[k]).to_bits(),
                        "{resolution:?} at {:?}",
                        ps[k]
                    );
                }
            }
        }
    }

    /// `single` yields exactly what `along` yields on a one-cell grid (the walk uses either),
    /// and declines on a grid of several cells.
    #[test]
    fn single_piece_equals_the_iterator_on_one_cell() {
        let mut rng = rand_pcg::Pcg64Mcg::new(5);
        let bounds = Aabb::new(Vec3::new(-1.0, 0.25, 2.0), Vec3::new(3.0, 1.0, 2.5)).unwrap();
        let voxels: Vec<f32> = (0..64).map(|k| (k % 5) as f32).collect();
        let grid = Grid::new(
            [4, 4, 4],
            voxels,
            bounds,
            DensityScale::new(0.5, 1.0).unwrap(),
        )
        .unwrap();
        let one = MajorantGrid::new(&grid, [1, 1, 1]).unwrap();
        let several = MajorantGrid::new(&grid, [2, 1, 1]).unwrap();
        let vacuum = Grid::new(
            [2, 1, 1],
            vec![0.0; 2],
            bounds,
            DensityScale::new(0.0, 1.0).unwrap(),
        )
        .unwrap()
        .with_majorant_resolution([1, 1, 1])
        .unwrap();
        let mut u = || uniform(&mut rng);
        for i in 0..4000 {
            let o = bounds.min() + (Vec3::new(u(), u(), u()) * 3.0 - 1.0) * bounds.extent();
            let d = Vec3::new(u(), u(), u()) - 0.5;
            let Ok(ray) = Ray::new(o, d) else { continue };
            let (t_min, t_max) = if i % 3 == 0 {
                (0.0, f32::INFINITY)
            } else {
                (u(), 4.0 * u())
            };
            let pieces: Vec<_> = one.along(&ray, t_min, t_max).collect();
            assert_eq!(
                one.single(&ray, t_min, t_max),
                Some(pieces.first().copied())
            );
            assert!(pieces.len() <= 1);
            assert_eq!(several.single(&ray, t_min, t_max), None);
            let none: Vec<_> = vacuum.majorant_grid().along(&ray, t_min, t_max).collect();
            assert!(none.is_empty());
            assert_eq!(
                vacuum.majorant_grid().single(&ray, t_min, t_max),
                Some(None)
            );
        }
    }
}
