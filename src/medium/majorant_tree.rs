//! A min/max pyramid over a [`MajorantGrid`](super::MajorantGrid)'s cells, walked by a
//! hierarchical DDA, and the [`Coarseness`] a tracker asks its pieces at: see
//! [`MajorantTree`], whose documentation gives the design and its reasons.

use super::MajorantSegment;
use super::majorant_grid::CellBound;
use super::voxel_faces::FaceRule;
use crate::{Aabb, Ray};
use glam::{Vec3, Vec3A};
use std::fmt;

/// How coarse a tracker wants its majorant pieces: the most extra tentative collisions a
/// piece may add, on average over lines through it, over the finest bounds the medium has
/// (a [`crate::medium::MajorantTree`] node's spread). `0` ([`Coarseness::FINEST`]) keeps
/// every cell; [`Coarseness::COARSEST`] asks for one global piece. Media without a hierarchy
/// ignore it ([`crate::Medium::majorants_with`]).
///
/// ```
/// use volumetrics::medium::Coarseness;
///
/// assert_eq!(Coarseness::new(1.0).unwrap().extra_collisions(), 1.0);
/// assert!(Coarseness::new(-1.0).is_err());
/// assert!(Coarseness::new(f32::NAN).is_err());
/// ```
#[derive(Clone, Copy, Debug, PartialEq, PartialOrd)]
pub struct Coarseness {
    extra: f32,
    /// Whether a node that holds a constant cell is taken only when it is uniform.
    keep_constant: bool,
}

/// A [`Coarseness`] that is negative or not a number.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CoarsenessError;

impl fmt::Display for CoarsenessError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("coarseness must be a non-negative number (infinity allowed)")
    }
}

impl std::error::Error for CoarsenessError {}

impl Coarseness {
    /// The finest pieces the medium has (a majorant grid's cells).
    pub const FINEST: Coarseness = Coarseness::at(0.0);
    /// One piece for the whole medium where it can (a global majorant).
    pub const COARSEST: Coarseness = Coarseness::at(f32::INFINITY);
    /// At most one extra tentative collision per piece on average: the cost model's balance,
    /// where a piece costs about as much as the tentative collisions it saves. Measured
    /// (`examples/coarseness.rs`, callgrind, delta tracking on the smooth cloud): between
    /// coarseness `0.5` and `1` one piece fewer costs `1.05` more lookups and saves `13`
    /// instructions per estimate, so a piece of the walk (the hierarchical DDA's step and
    /// the tracker's work per piece: a free path drawn afresh) costs about `0.9` of a
    /// tentative collision; the instructions per estimate are flat from `0.5` to `4` and
    /// rise on either side (many pieces below, global-like lookups from `8`). Delta tracking
    /// and its samplers ([`crate::transmittance::DeltaTracking`],
    /// [`crate::distance::DeltaFlight`], [`crate::distance::DecompositionTracking`],
    /// [`crate::distance::WeightedDeltaTracking`]) ask for it where they cannot thin the
    /// global piece by point majorants ([`crate::Medium::has_point_majorants`], the cheaper
    /// walk where it applies): their variance does not depend on the majorant (or barely),
    /// so only the cost counts.
    pub const BALANCED: Coarseness = Coarseness::at(1.0);

    /// `extra >= 0` (not checked: for the constants).
    const fn at(extra: f32) -> Self {
        Self {
            extra,
            keep_constant: false,
        }
    }

    /// The same coarseness, except that a constant piece (`minorant == majorant`: a cell
    /// whose bounds are one value, vacuum included) is never merged into a varying one: a
    /// node holding a constant cell is taken only where all its cells have one bound. What
    /// regular tracking asks for ([`crate::transmittance::RegularTracking`], at
    /// [`Coarseness::COARSEST`]) on media without point majorants: its constant pieces stay
    /// exact (zero lookups), its varying ones merge as far as the pyramid goes.
    ///
    /// ```
    /// use volumetrics::medium::Coarseness;
    ///
    /// let c = Coarseness::COARSEST.keeping_constant();
    /// assert!(c.keeps_constant() && !Coarseness::COARSEST.keeps_constant());
    /// assert_eq!(c.extra_collisions(), f32::INFINITY);
    /// ```
    pub const fn keeping_constant(self) -> Self {
        Self {
            extra: self.extra,
            keep_constant: true,
        }
    }

    /// Whether constant pieces are kept apart ([`Coarseness::keeping_constant`]).
    #[inline]
    pub fn keeps_constant(self) -> bool {
        self.keep_constant
    }

    /// At most `extra_collisions >= 0` expected extra tentative collisions per piece.
    pub fn new(extra_collisions: f32) -> Result<Self, CoarsenessError> {
        if extra_collisions >= 0.0 {
            Ok(Self::at(extra_collisions))
        } else {
            Err(CoarsenessError)
        }
    }

    /// The bound on extra tentative collisions per piece.
    #[inline]
    pub fn extra_collisions(self) -> f32 {
        self.extra
    }
}

impl Default for Coarseness {
    /// [`Coarseness::FINEST`].
    fn default() -> Self {
        Self::FINEST
    }
}

/// One node of the pyramid: its bound, its spread and its parent's (see [`MajorantTree`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Node {
    bound: CellBound,
    /// The node's spread, and the same where constant cells are kept apart ([`NEVER`] for a
    /// node that holds a constant cell and is not uniform).
    spread: [f32; 2],
    /// The parent's spreads (infinite at the root): the walk climbs into the parent of a
    /// node it steps into when this is small enough, with no second fetch.
    parent_spread: [f32; 2],
}

/// One level of the pyramid: where its nodes start in [`MajorantTree`]'s one array, its
/// resolution and its linear-index strides `[1, rx, rx ry]`.
#[derive(Clone, Copy, Debug)]
struct Level {
    offset: usize,
    resolution: [i32; 3],
    strides: [i32; 3],
}

impl Level {
    /// The index of node `c` in the tree's array.
    #[inline(always)]
    fn index(&self, c: [i32; 3]) -> usize {
        self.offset + (c[0] + c[1] * self.strides[1] + c[2] * self.strides[2]) as usize
    }
}

/// What a node's spread is computed from, while the pyramid is built.
#[derive(Clone, Copy, Debug)]
struct Span {
    bound: CellBound,
    /// The smallest majorant and the largest minorant of its cells.
    lowest_majorant: f32,
    highest_minorant: f32,
    /// The sum of its cells' majorants, and their number.
    majorant_sum: f64,
    cells: u32,
    /// Whether one of its cells is constant (`minorant == majorant`).
    has_constant: bool,
    /// The node's spread (the largest of its own and its children's).
    spread: f32,
}

impl Span {
    const EMPTY: Span = Span {
        bound: CellBound {
            majorant: 0.0,
            minorant: f32::INFINITY,
        },
        lowest_majorant: f32::INFINITY,
        highest_minorant: 0.0,
        majorant_sum: 0.0,
        cells: 0,
        has_constant: false,
        spread: 0.0,
    };

    fn cell(c: CellBound) -> Span {
        Span {
            bound: c,
            lowest_majorant: c.majorant,
            highest_minorant: c.minorant,
            majorant_sum: c.majorant as f64,
            cells: 1,
            has_constant: c.minorant == c.majorant,
            spread: 0.0,
        }
    }

    fn join(self, o: &Span) -> Span {
        Span {
            bound: CellBound {
                majorant: self.bound.majorant.max(o.bound.majorant),
                minorant: self.bound.minorant.min(o.bound.minorant),
            },
            lowest_majorant: self.lowest_majorant.min(o.lowest_majorant),
            highest_minorant: self.highest_minorant.max(o.highest_minorant),
            majorant_sum: self.majorant_sum + o.majorant_sum,
            cells: self.cells + o.cells,
            has_constant: self.has_constant || o.has_constant,
            spread: self.spread.max(o.spread),
        }
    }

    /// The spread of the joined node with mean chord `chord`: `(M_node - mean M_cell) *
    /// chord`, at least its children's; `0` only where every cell has the node's bounds.
    fn spread_at(&self, chord: f32) -> f32 {
        let mean = (self.majorant_sum / self.cells.max(1) as f64) as f32;
        let own = (self.bound.majorant - mean).max(0.0) * chord;
        let own = if self.is_uniform() {
            0.0
        } else {
            own.max(f32::MIN_POSITIVE)
        };
        own.max(self.spread)
    }

    /// Whether every cell has the node's bounds.
    fn is_uniform(&self) -> bool {
        self.lowest_majorant == self.bound.majorant && self.highest_minorant == self.bound.minorant
    }

    /// The spreads `[plain, keeping constant cells apart]` of a node whose `spread` is set:
    /// the second is [`NEVER`] where a constant cell would merge into unequal ones (and no
    /// ancestor is taken either: a child that holds a constant cell and is not uniform has a
    /// parent that is neither).
    fn spreads(&self) -> [f32; 2] {
        let kept = if self.has_constant && !self.is_uniform() {
            NEVER
        } else {
            self.spread
        };
        [self.spread, kept]
    }
}

/// The spread of a node no coarseness takes, not even [`Coarseness::COARSEST`]: NaN, for
/// which every test `spread <= tolerance` (the only form the walk uses) is false.
const NEVER: f32 = f32::NAN;

/// The mean chord length of a box of sides `side` over isotropic uniformly placed lines,
/// `4 V / S` (Cauchy's formula).
fn mean_chord(side: Vec3) -> f32 {
    let [a, b, c] = side.to_array();
    2.0 * a * b * c / (a * b + b * c + c * a)
}

/// A min/max pyramid over the cells of a [`super::MajorantGrid`] (level `0`), up to one root
/// node, and its hierarchical DDA, walked at a tracker's [`Coarseness`].
///
/// **Why a pyramid.** A flat majorant grid costs one DDA step (about 10 ns, as much as a
/// lookup: `docs/performance.md`) per cell a ray crosses, whether the cell is empty, uniform
/// or dense; ratio tracking, whose variance *falls* as the majorant loosens
/// (`Var[T_ratio] = T^2 (exp(Int mu_t^2 / mu_bar dt) - 1)`, docs/efficiency.md), pays those
/// steps and gains nothing from them. The pyramid keeps every coarser scale: level `0` is the
/// grid's cells, each level above halves the resolution (rounding up) and holds, per node,
/// the largest majorant and the smallest minorant of its children, so every node's bound is
/// footprint-conservative wherever its cells are. A walk stops descending at a node that is
/// good enough for the tracker and yields it as one piece: a ray through an empty or uniform
/// region crosses one piece, not one per cell (Blender Cycles bakes min/max densities into an
/// octree walked the same way; Museth 2013 and Hoetzlein 2016 use the same idea for sparse
/// volumes).
///
/// **When a node is good enough.** A piece with bound `M_node` instead of its cells' `M_cell`
/// costs `Int (M_node - M_cell) dt` extra tentative collisions along the ray. Over lines
/// through the node (isotropic, uniformly placed) that is on average about `(M_node - mean
/// M_cell) * l_node`, with `l_node = 4 V / S` the node's mean chord (Cauchy's formula): the
/// node's *spread* `sigma_node`, computed once (taken at least as large as its children's,
/// so that a node that is not good enough has no ancestor that is). Descending saves those
/// collisions and costs at least one more piece; a piece costs about as much as one lookup
/// (`docs/performance.md`). A [`Coarseness`] `c` accepts a node when `sigma_node <= c`:
/// `c = 0` gives the flat grid's pieces (only nodes whose cells all have equal bounds merge),
/// `c = inf` one global piece. The bounds stay conservative whatever `c` (a node's bound
/// covers every cell under it); `c` only trades lookups against pieces. The minorant of a
/// coarse node is its cells' smallest: residual trackers, which want tight minorants, lose
/// it on coarse pieces; a node of equal majorants but unequal minorants has a tiny positive
/// spread, so `c = 0` descends into it.
///
/// **The walk** (a hierarchical DDA, as Museth's HDDA for VDB trees and Cycles' octree walk,
/// written here for a min/max pyramid). It starts at the node holding the ray's start that
/// is good enough (a descent by the point), with the far-face distance `t_next` of that node
/// on each axis from the face's fine cell index, `t0 + (K - g0) / g_d`, and the node's width
/// in `t`, `dt = 2^level / |g_d|`. A step is Amanatides and Woo's (1987) at the current
/// level: the axis whose face comes first, `t_next += dt` on it, the linear index by the
/// level's stride. The node stepped into is fetched once (24 bytes: its bound, its
/// spreads, its parent's spreads): where its parent is good enough the walk climbs (the
/// parent's far faces are the node's, or one node width further on an axis where the node
/// is in the parent's near half; `dt` doubles), where the node is not good enough it
/// descends into the child holding the ray (on each axis, the near half while the mid
/// plane's crossing `t_next - dt / 2` is still ahead, else the far half, whose far face is
/// the node's; `dt` halves). A climb is met only across a parent's face: every ancestor of
/// the current node is not good enough (spreads only grow upwards). Axes the ray does not
/// move along (`+-0.0` components, or components so small that a node's width in `t` is not
/// finite) keep the start's cell. Consecutive nodes with equal bounds merge into one piece;
/// vacuum nodes are skipped whole.
///
/// **What it costs** (measured, `docs/performance.md`): one step per node crossed and a few
/// operations per level changed, so a piece costs about a flat DDA cell step plus the
/// set-up; each tracker asks for the coarseness that pays for it: the root (ratio tracking
/// and the ray marchers, where one global piece is what pays; delta tracking and its
/// samplers too, thinned by the cells' bounds), [`Coarseness::BALANCED`] (delta tracking and
/// its samplers where they cannot thin), the root keeping constant pieces apart (regular
/// tracking, [`Coarseness::keeping_constant`], where the medium has no point majorants) or
/// the flat grid (the estimators that gain from tight pieces).
///
/// ```
/// use glam::Vec3;
/// use volumetrics::medium::{Coarseness, DensityScale, Grid};
/// use volumetrics::{Aabb, Medium, Ray};
///
/// // 16 voxels along x: vacuum, then a uniform run, then a ramp; 8 majorant cells.
/// let voxels: Vec<f32> = (0..16)
///     .map(|i| if i < 6 { 0.0 } else if i < 11 { 2.0 } else { i as f32 })
///     .collect();
/// let grid = Grid::new([16, 1, 1], voxels, Aabb::UNIT, DensityScale::new(0.0, 1.0).unwrap())
///     .unwrap()
///     .with_majorant_resolution([8, 1, 1])
///     .unwrap();
/// let tree = grid.majorant_grid().tree();
/// assert_eq!(tree.levels(), 4); // 8, 4, 2, 1 nodes along x
/// assert_eq!(tree.root().majorant, grid.majorant_grid().max_majorant());
/// let ray = Ray::new(Vec3::new(-1.0, 0.5, 0.5), Vec3::X).unwrap();
/// let count = |c: Coarseness| grid.majorants_with(&ray, 0.0, f32::INFINITY, c).count();
/// // The finest pieces are the flat grid's; coarser ones are fewer; the coarsest is one.
/// let finest = grid.majorants(&ray, 0.0, f32::INFINITY).count();
/// assert!(count(Coarseness::new(4.0).unwrap()) < finest);
/// assert_eq!(count(Coarseness::COARSEST), 1);
/// ```
#[derive(Clone)]
pub struct MajorantTree {
    /// Every level's nodes, level `0` (the cells) first, x fastest within a level.
    nodes: Vec<Node>,
    levels: Vec<Level>,
    /// The fine cell resolution, and its last cell per axis as floats.
    resolution: [i32; 3],
    last_cell: Vec3A,
    to_cell_scale: Vec3,
    to_cell_offset: Vec3,
}

impl fmt::Debug for MajorantTree {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("MajorantTree")
            .field("resolution", &self.resolution)
            .field("levels", &self.levels.len())
            .finish_non_exhaustive()
    }
}

impl MajorantTree {
    /// The pyramid over `cells` (x fastest, `resolution = [mx, my, mz]` cells tiling
    /// `bounds`), as a [`super::MajorantGrid`] holds them.
    pub(crate) fn new(cells: &[CellBound], resolution: [usize; 3], bounds: Aabb) -> Self {
        let res = resolution.map(|m| m as i32);
        let cell_size = bounds.extent() / Vec3::new(res[0] as f32, res[1] as f32, res[2] as f32);
        // Per level, per node: its bound and what its spread is made of.
        let mut spans: Vec<Vec<Span>> = vec![cells.iter().map(|&c| Span::cell(c)).collect()];
        let mut dims = vec![res];
        let mut scale = 1.0f32;
        while dims[dims.len() - 1] != [1, 1, 1] {
            let below = dims[dims.len() - 1];
            let fine = &spans[spans.len() - 1];
            let up = below.map(|n| (n + 1) / 2);
            scale *= 2.0;
            let side = (cell_size * scale).min(bounds.extent());
            let chord = mean_chord(side);
            let mut next = Vec::with_capacity((up[0] * up[1] * up[2]) as usize);
            for z in 0..up[2] {
                for y in 0..up[1] {
                    for x in 0..up[0] {
                        let mut acc = Span::EMPTY;
                        for k in 0..8 {
                            let c = [2 * x + (k & 1), 2 * y + ((k >> 1) & 1), 2 * z + (k >> 2)];
                            if (0..3).all(|a| c[a] < below[a]) {
                                acc = acc.join(
                                    &fine[((c[2] * below[1] + c[1]) * below[0] + c[0]) as usize],
                                );
                            }
                        }
                        acc.spread = acc.spread_at(chord);
                        next.push(acc);
                    }
                }
            }
            spans.push(next);
            dims.push(up);
        }
        let mut levels = Vec::with_capacity(dims.len());
        let mut nodes = Vec::with_capacity(spans.iter().map(Vec::len).sum());
        for (l, (level, &d)) in spans.iter().zip(&dims).enumerate() {
            let parent = |i: usize| {
                let Some((up, &pd)) = spans.get(l + 1).zip(dims.get(l + 1)) else {
                    return [f32::INFINITY; 2];
                };
                let i = i as i32;
                let c = [i % d[0], (i / d[0]) % d[1], i / (d[0] * d[1])].map(|c| c >> 1);
                up[((c[2] * pd[1] + c[1]) * pd[0] + c[0]) as usize].spreads()
            };
            levels.push(Level {
                offset: nodes.len(),
                resolution: d,
                strides: [1, d[0], d[0] * d[1]],
            });
            nodes.extend(level.iter().enumerate().map(|(i, s)| Node {
                bound: s.bound,
                spread: if l == 0 { [0.0; 2] } else { s.spreads() },
                parent_spread: parent(i),
            }));
        }
        Self {
            nodes,
            levels,
            resolution: res,
            last_cell: Vec3A::new(res[0] as f32, res[1] as f32, res[2] as f32) - Vec3A::ONE,
            to_cell_scale: cell_size.recip(),
            to_cell_offset: -bounds.min() / cell_size,
        }
    }

    /// The number of levels, the cells' own included (`1` for a one-cell grid).
    pub fn levels(&self) -> usize {
        self.levels.len()
    }

    /// The root node.
    #[inline(always)]
    fn root_node(&self) -> Node {
        self.nodes.last().copied().unwrap_or_default()
    }

    /// The root's bound: the global majorant and minorant.
    pub fn root(&self) -> CellBound {
        self.root_node().bound
    }

    /// Whether `coarseness` takes the root as it is: then the pieces along any ray are the
    /// one global piece.
    #[inline(always)]
    pub(crate) fn root_suffices(&self, coarseness: Coarseness) -> bool {
        self.root_node().spread[coarseness.keep_constant as usize] <= coarseness.extra
    }

    /// The pieces along `ray` over the clipped `[t0, t1]` (`t0 < t1`, inside the box), at
    /// `coarseness`: the walk starts at the node holding the start that is good enough (a
    /// descent by the point), its far faces computed from their fine cell index, `t0 + (K -
    /// g0) / g_d`; or, where `rule` snaps (a nearest grid's [`FaceRule`]), at the rule's
    /// distances, as the flat DDA places them. Always inlined: the walk is then built in
    /// place in the pieces' iterator, not returned and copied into it.
    #[inline(always)]
    pub(crate) fn walk<R: FaceRule>(
        &self,
        ray: &Ray,
        t0: f32,
        t1: f32,
        coarseness: Coarseness,
        rule: R,
    ) -> TreeWalk<'_, R> {
        let g0 = Vec3A::from(ray.at(t0)) * Vec3A::from(self.to_cell_scale)
            + Vec3A::from(self.to_cell_offset);
        let gd = Vec3A::from(ray.direction()) * Vec3A::from(self.to_cell_scale);
        let inv = gd.recip();
        let top = self.levels.len() - 1;
        let mode = coarseness.keep_constant as usize;
        // The fine cell of the start (clamped to the grid first: a NaN goes to `0`), and the
        // node holding it that the walk starts at: the first on the way down from the root
        // that is good enough.
        let g = g0.max(Vec3A::ZERO).min(self.last_cell).to_array();
        let mut fine: [i32; 3] = g.map(|g| g as i32);
        if R::SNAPS {
            // The fine cell holding the lookup's own voxel at `t0` (see `VoxelFaces`).
            let last = self.last_cell.to_array();
            for a in 0..3 {
                fine[a] = (rule.cell(a, fine[a] as usize, t0) as i32).clamp(0, last[a] as i32);
            }
        }
        // (The root is not good enough, or the walk would not be asked for.)
        let mut level = top.saturating_sub(1);
        while level > 0
            && !takes(
                self.nodes[self.levels[level].index(fine.map(|f| f >> level))].spread[mode],
                coarseness.extra,
            )
        {
            level -= 1;
        }
        let c = fine.map(|f| f >> level);
        // An axis moves when a node's width in `t` is finite at every level (else the ray
        // crosses no face of it over any distance an f32 walk reaches: it stays in the cell
        // it starts in, as in the flat DDA, whose face distance is then infinite).
        let (up, down) = (gd.cmpgt(Vec3A::ZERO), gd.cmplt(Vec3A::ZERO));
        let moving = (up | down) & (inv * power_of_two(top + 1)).is_finite_mask();
        // The far face's fine index: the node's upper face moving up, its lower one moving
        // down (a point that truncates onto the lower face moving down starts with an empty
        // stretch there); the node's width in fine cells is `2^level`.
        let width = Vec3A::splat(power_of_two(level));
        let corner = Vec3A::new(c[0] as f32, c[1] as f32, c[2] as f32);
        let face = Vec3A::select(up, (corner + Vec3A::ONE) * width, corner * width);
        let inf = Vec3A::INFINITY;
        let t_next = Vec3A::select(moving, Vec3A::splat(t0) + (face - g0) * inv, inf);
        let delta = Vec3A::select(moving, inv.abs() * width, inf);
        let (up, down) = ((up & moving).bitmask(), (down & moving).bitmask());
        let step: [i32; 3] =
            std::array::from_fn(|a| ((up >> a) & 1) as i32 - ((down >> a) & 1) as i32);
        let here = self.levels[level];
        let mut walk = TreeWalk {
            tree: self,
            level,
            c,
            index: here.index(c),
            dims: here.resolution,
            strides: std::array::from_fn(|a| step[a] * here.strides[a]),
            step,
            fixed: fine,
            t_next: t_next.into(),
            delta: delta.into(),
            t: t0,
            t_end: t1,
            tolerance: coarseness.extra,
            keep_constant: coarseness.keep_constant,
            done: false,
            rule,
        };
        if R::SNAPS {
            for a in 0..3 {
                walk.snap_far_face(a);
            }
        }
        walk
    }
}

/// Whether a node of spread `spread` is good enough at `tolerance` (never for [`NEVER`]).
#[inline(always)]
fn takes(spread: f32, tolerance: f32) -> bool {
    spread <= tolerance
}

/// `2^k` as an f32, exactly (`k <= 127`).
#[inline(always)]
fn power_of_two(k: usize) -> f32 {
    f32::from_bits((127 + k as u32) << 23)
}

/// The hierarchical DDA over a [`MajorantTree`]: one Amanatides-Woo DDA per level, with
/// incremental face distances (`t_next += dt`, `dt` the level's node width in `t`), which
/// descends into the child holding the ray where a node is not good enough and climbs where
/// the ray steps into a node whose parent is. Its face distances are the rule's where `R`
/// snaps ([`FaceRule`]: a nearest grid's, so that every lookup in a piece reads a voxel of
/// the piece's node); the geometric, incremental ones compile as without it.
#[derive(Clone)]
pub(crate) struct TreeWalk<'a, R> {
    tree: &'a MajorantTree,
    /// The current node: its level, coordinates there, and index in `nodes`.
    level: usize,
    c: [i32; 3],
    index: usize,
    /// The current level's resolution, and its linear-index change per step on each axis.
    dims: [i32; 3],
    strides: [i32; 3],
    /// `+-1` on an axis the ray moves along, `0` on one it does not.
    step: [i32; 3],
    /// The fine cell of the ray on an axis it does not move along.
    fixed: [i32; 3],
    /// Where the ray crosses the current node's far face on each axis (infinite on an axis
    /// it does not move along).
    t_next: [f32; 3],
    /// The current level's node width in `t` on each axis (infinite where it does not move).
    delta: [f32; 3],
    /// Where the ray enters the current node.
    t: f32,
    t_end: f32,
    tolerance: f32,
    /// Which of a node's spreads the walk reads (`true`: constant cells kept apart).
    keep_constant: bool,
    done: bool,
    rule: R,
}

impl<R> fmt::Debug for TreeWalk<'_, R> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("TreeWalk")
            .field("level", &self.level)
            .field("c", &self.c)
            .field("t", &self.t)
            .field("t_end", &self.t_end)
            .finish_non_exhaustive()
    }
}

impl<R: FaceRule> TreeWalk<'_, R> {
    /// The rule's distance of the crossing of fine face `k` on axis `a` in the direction the
    /// ray moves along it (only where `R` snaps).
    #[inline(always)]
    fn snapped_face(&self, a: usize, k: i32) -> f32 {
        self.rule.face(a, k, self.step[a] > 0, self.t, self.t_end)
    }

    /// Where `R` snaps: place the current node's far face on axis `a` (if the ray moves
    /// along it) at the rule's distance, replacing the incremental one.
    #[inline(always)]
    fn snap_far_face(&mut self, a: usize) {
        if R::SNAPS && self.step[a] != 0 {
            let resolution = self.tree.levels[0].resolution[a];
            let k = if self.step[a] > 0 {
                ((self.c[a] + 1) << self.level).min(resolution)
            } else {
                self.c[a] << self.level
            };
            self.t_next[a] = self.snapped_face(a, k);
        }
    }

    /// Set the level's resolution, strides and the current node's index after a level change.
    #[inline(always)]
    fn enter_level(&mut self) {
        let level = self.tree.levels[self.level];
        self.dims = level.resolution;
        self.strides = std::array::from_fn(|a| self.step[a] * level.strides[a]);
        self.index = level.index(self.c);
    }

    /// The spread of the walk's mode among a node's two.
    #[inline(always)]
    fn spread(&self, spreads: &[f32; 2]) -> f32 {
        if self.keep_constant {
            spreads[1]
        } else {
            spreads[0]
        }
    }

    /// Go down one level, into the child holding the ray at `t`: on each axis it moves
    /// along, the near half of the node when the ray has not crossed the mid plane yet (its
    /// crossing `t_next - dt / 2` is after `t`), else the far half, whose far face is the
    /// node's; on the others, the half holding its fixed fine cell. The last node of a level
    /// of odd resolution has no upper child: the ray is in the lower one (a point that
    /// rounds past the box's upper face stays in the grid).
    #[inline(always)]
    // One loop over the axes indexes the walk's per-axis arrays together.
    #[allow(clippy::needless_range_loop)]
    fn descend(&mut self) {
        self.level -= 1;
        let shift = self.level;
        let dims = self.tree.levels[self.level].resolution;
        for a in 0..3 {
            let child = if self.step[a] == 0 {
                self.fixed[a] >> shift
            } else {
                let half = self.delta[a] * 0.5;
                self.delta[a] = half;
                let mid = if R::SNAPS {
                    // The node's mid plane, fine face `(2 c + 1) 2^level` (the new level).
                    self.snapped_face(a, (2 * self.c[a] + 1) << shift)
                } else {
                    self.t_next[a] - half
                };
                let mut near = self.t < mid;
                // The upper half is the far one moving up, the near one moving down.
                let mut upper = near == (self.step[a] < 0);
                if upper && 2 * self.c[a] + 1 >= dims[a] {
                    // No upper child (the last node of an odd level): the ray is in the
                    // lower one, the near one moving up, the far one moving down.
                    upper = false;
                    near = self.step[a] > 0;
                }
                if near {
                    self.t_next[a] = mid;
                }
                2 * self.c[a] + upper as i32
            };
            self.c[a] = child.min(dims[a] - 1);
        }
        self.enter_level();
    }

    /// Go up one level, into the parent, which the ray entered where it entered the current
    /// node (it stepped across the parent's face): on each axis it moves along, the parent's
    /// far face is a node width further unless the node is in the parent's far half.
    #[inline(always)]
    fn climb(&mut self) {
        for a in 0..3 {
            if self.step[a] != 0 {
                let far_half = (self.c[a] & 1 == 1) == (self.step[a] > 0);
                if !far_half {
                    self.t_next[a] += self.delta[a];
                }
                self.delta[a] *= 2.0;
            }
            self.c[a] >>= 1;
        }
        self.level += 1;
        self.enter_level();
        if R::SNAPS {
            for a in 0..3 {
                self.snap_far_face(a);
            }
        }
    }

    /// Descend from the current node while it is not good enough; its bound.
    #[inline(always)]
    fn resolve(&mut self) -> CellBound {
        loop {
            let node = self.tree.nodes[self.index];
            if self.level == 0 || self.spread(&node.spread) <= self.tolerance {
                return node.bound;
            }
            self.descend();
        }
    }

    /// Leave the current node: step to its neighbour along the ray, then climb while the
    /// node stepped into has a parent that is good enough (a node's spread is at most its
    /// parent's, and every ancestor of the current node is not good enough, so only a step
    /// across the parent's face can meet such a parent); or end the walk.
    #[inline(always)]
    fn advance(&mut self) {
        let n = self.t_next;
        let a = if n[1] < n[0] { 1 } else { 0 };
        let a = if n[2] < n[a] { 2 } else { a };
        if n[a] >= self.t_end {
            self.t = self.t_end;
            self.done = true;
            return;
        }
        let next = self.c[a] + self.step[a];
        if next < 0 || next >= self.dims[a] {
            // Out through a face of the box before the clipped end (the crossing and the clip
            // rounded apart): the walk stops moving along this axis, holding the fine cell at
            // that face, and goes on along the others (as the flat DDA does).
            let last = self.tree.levels[0].resolution[a] - 1;
            self.fixed[a] = if self.step[a] > 0 { last } else { 0 };
            self.step[a] = 0;
            self.strides[a] = 0;
            self.t_next[a] = f32::INFINITY;
            self.delta[a] = f32::INFINITY;
            return;
        }
        self.c[a] = next;
        self.t = self.t.max(n[a]);
        self.t_next[a] += self.delta[a];
        self.snap_far_face(a);
        self.index = self.index.wrapping_add_signed(self.strides[a] as isize);
        while self.spread(&self.tree.nodes[self.index].parent_spread) <= self.tolerance {
            self.climb();
        }
    }

    /// The next run of nodes with equal bounds and a non-zero majorant.
    #[inline(always)]
    pub(crate) fn next_piece(&mut self) -> Option<MajorantSegment> {
        while !self.done {
            let bound = self.resolve();
            let t_min = self.t;
            loop {
                self.advance();
                if self.done || self.resolve() != bound {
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
    use crate::random::uniform;

    /// The bound the walk must give at fine cell coordinate `g`: descend from the root to
    /// the first node that is good enough at `coarseness`, by the point alone.
    fn reference(tree: &MajorantTree, g: Vec3, coarseness: Coarseness) -> CellBound {
        let fine: [i32; 3] =
            std::array::from_fn(|a| (g[a].max(0.0) as i32).min(tree.resolution[a] - 1));
        let mut level = tree.levels.len() - 1;
        loop {
            let node = tree.nodes[tree.levels[level].index(fine.map(|f| f >> level))];
            if level == 0 || node.spread[coarseness.keep_constant as usize] <= coarseness.extra {
                return node.bound;
            }
            level -= 1;
        }
    }

    /// Cells of hashed bounds (a third vacuum, some runs of equal bounds) over `resolution`.
    fn cells(resolution: [usize; 3], seed: u32) -> Vec<CellBound> {
        let n = resolution.iter().product::<usize>();
        (0..n)
            .map(|i| {
                let h = (i as u32 ^ seed)
                    .wrapping_mul(2_654_435_761)
                    .rotate_left(11)
                    % 97;
                // A third vacuum, a tenth constant, the rest varying.
                let m = if h < 30 { 0.0 } else { (h / 8) as f32 };
                CellBound {
                    majorant: m,
                    minorant: if h % 10 == 3 { m } else { m * 0.5 },
                }
            })
            .collect()
    }

    /// Every piece's bound is the node the point descent finds at the piece's interior
    /// points (at every coarseness, plain and keeping constant cells apart; where constant
    /// cells are kept apart, a piece over a constant cell is that cell's bound), the pieces are ordered and contiguous except over vacuum, and the walk ends at
    /// the clipped end: on random rays, rays on node faces and edges (several levels' planes
    /// at once), axis-parallel rays with `+-0.0` components, and rays starting inside.
    #[test]
    fn pieces_are_the_nodes_the_point_descent_finds() {
        let mut rng = rand_pcg::Pcg64Mcg::new(17);
        let mut u = move || uniform(&mut rng);
        let bounds = Aabb::new(Vec3::new(-1.0, 0.0, 2.0), Vec3::new(3.0, 2.0, 3.0)).unwrap();
        let mut checked = 0;
        for (r, resolution) in [[16, 16, 16], [12, 5, 7], [1, 9, 2], [3, 1, 1], [32, 4, 8]]
            .into_iter()
            .enumerate()
        {
            let tree = MajorantTree::new(&cells(resolution, r as u32), resolution, bounds);
            let res = Vec3::new(
                resolution[0] as f32,
                resolution[1] as f32,
                resolution[2] as f32,
            );
            let cell = bounds.extent() / res;
            for i in 0..3000 {
                // Origins and targets on the lattice of level-2 node faces (fine index a
                // multiple of 4) for some rays, anywhere for others.
                let mut pick = |lattice: bool| {
                    let g = Vec3::new(u(), u(), u()) * (res + 2.0) - 1.0;
                    let g = if lattice { (g / 4.0).round() * 4.0 } else { g };
                    bounds.min() + g * cell
                };
                let o = pick(i % 4 == 0);
                let mut d = pick(i % 3 == 0) - o;
                for a in 0..3 {
                    if (i >> (a + 2)) % 5 == 0 {
                        d[a] = if i % 2 == 0 { 0.0 } else { -0.0 };
                    }
                }
                let Ok(ray) = Ray::new(o, d) else { continue };
                let Some((t0, t1)) = bounds.clip_inside(&ray, 0.0, f32::INFINITY) else {
                    continue;
                };
                let t0 = if i % 7 == 0 { 0.5 * (t0 + t1) } else { t0 };
                if t0 >= t1 {
                    continue;
                }
                for (tolerance, keep) in [1e-30, 0.3, 2.0, 20.0, f32::INFINITY]
                    .into_iter()
                    .flat_map(|t| [(t, false), (t, true)])
                {
                    let coarseness = Coarseness::new(tolerance).unwrap();
                    let coarseness = if keep {
                        coarseness.keeping_constant()
                    } else {
                        coarseness
                    };
                    if tree.root_suffices(coarseness) {
                        // Never where a constant cell would merge into varying ones (every
                        // grid here has both).
                        assert!(!keep, "{resolution:?}: the root taken at {coarseness:?}");
                        continue;
                    }
                    let mut walk = tree.walk(
                        &ray,
                        t0,
                        t1,
                        coarseness,
                        super::super::voxel_faces::Geometric,
                    );
                    let mut last = t0;
                    while let Some(p) = walk.next_piece() {
                        assert!(p.t_min >= last && p.t_min < p.t_max && p.t_max <= t1);
                        last = p.t_max;
                        let slack = 1e-4 * (p.t_max.abs() + 1.0);
                        if p.t_max - p.t_min <= 2.0 * slack {
                            continue;
                        }
                        // Fractions off every dyadic one: a ray through a node's edge touches
                        // the nodes beyond the edge only there.
                        for k in 1..8 {
                            let f = (k as f32 * 0.618_034).fract();
                            let t = p.t_min + slack + (p.t_max - p.t_min - 2.0 * slack) * f;
                            let g = ray.at(t) * tree.to_cell_scale + tree.to_cell_offset;
                            let want = reference(&tree, g, coarseness);
                            let fine = g.floor().clamp(Vec3::ZERO, res - 1.0);
                            let cell =
                                tree.nodes[tree.levels[0].index(fine.to_array().map(|f| f as i32))];
                            if keep && cell.bound.minorant == cell.bound.majorant {
                                assert_eq!(
                                    p.minorant, p.majorant,
                                    "{coarseness:?}: {p:?} over a constant cell"
                                );
                            }
                            assert_eq!(
                                (p.majorant, p.minorant),
                                (want.majorant, want.minorant),
                                "{resolution:?} ray {i} {ray:?} {coarseness:?} at {t} \
                                 in {p:?}"
                            );
                        }
                        checked += 1;
                    }
                    assert!(walk.done && walk.t == t1);
                }
            }
        }
        assert!(checked > 20_000, "{checked}");
    }
}
