//! A min/max pyramid over a [`MajorantGrid`](super::MajorantGrid)'s cells, walked by a
//! hierarchical DDA, and the [`Coarseness`] a tracker asks its pieces at: see
//! [`MajorantTree`], whose documentation gives the design and its reasons.

use super::MajorantSegment;
use super::majorant_grid::CellBound;
use super::voxel_faces::FaceRule;
use crate::{Aabb, Ray};
use glam::Vec3;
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
pub struct Coarseness(f32);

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
    pub const FINEST: Coarseness = Coarseness(0.0);
    /// One piece for the whole medium where it can (a global majorant).
    pub const COARSEST: Coarseness = Coarseness(f32::INFINITY);
    /// At most one extra tentative collision per piece on average: a flat grid's piece costs
    /// about one lookup (`docs/performance.md`), so a node is split only where splitting
    /// saves more lookups than it adds pieces. On the measured scenes a piece of the
    /// pyramid's walk costs about four flat DDA steps, so no tracker defaults to it yet
    /// (docs/efficiency.md); a tracker that takes a coarseness
    /// ([`crate::transmittance::RatioTracking::with_coarseness`]) can ask for it.
    pub const BALANCED: Coarseness = Coarseness(1.0);

    /// At most `extra_collisions >= 0` expected extra tentative collisions per piece.
    pub fn new(extra_collisions: f32) -> Result<Self, CoarsenessError> {
        if extra_collisions >= 0.0 {
            Ok(Self(extra_collisions))
        } else {
            Err(CoarsenessError)
        }
    }

    /// The bound on extra tentative collisions per piece.
    #[inline]
    pub fn extra_collisions(self) -> f32 {
        self.0
    }
}

impl Default for Coarseness {
    /// [`Coarseness::FINEST`].
    fn default() -> Self {
        Self::FINEST
    }
}

/// One node of the pyramid: its bound and its spread (see [`MajorantTree`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Node {
    bound: CellBound,
    spread: f32,
}

/// One level of the pyramid.
#[derive(Clone, Debug)]
struct Level {
    resolution: [i32; 3],
    nodes: Vec<Node>,
}

impl Level {
    #[inline(always)]
    fn node(&self, c: [i32; 3]) -> Node {
        let [rx, ry, _] = self.resolution;
        self.nodes[((c[2] * ry + c[1]) * rx + c[0]) as usize]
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
        spread: 0.0,
    };

    fn cell(c: CellBound) -> Span {
        Span {
            bound: c,
            lowest_majorant: c.majorant,
            highest_minorant: c.minorant,
            majorant_sum: c.majorant as f64,
            cells: 1,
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
            spread: self.spread.max(o.spread),
        }
    }

    /// The spread of the joined node with mean chord `chord`: `(M_node - mean M_cell) *
    /// chord`, at least its children's; `0` only where every cell has the node's bounds.
    fn spread_at(&self, chord: f32) -> f32 {
        let mean = (self.majorant_sum / self.cells.max(1) as f64) as f32;
        let own = (self.bound.majorant - mean).max(0.0) * chord;
        let uniform = self.lowest_majorant == self.bound.majorant
            && self.highest_minorant == self.bound.minorant;
        let own = if uniform {
            0.0
        } else {
            own.max(f32::MIN_POSITIVE)
        };
        own.max(self.spread)
    }
}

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
/// **The walk.** Integer node coordinates per level, stepped as in Amanatides and Woo (1987);
/// every face crossing is computed from the fine cell index of the face plane, `t0 + (K -
/// g0) / g_d`, so a face shared by levels has one distance at all of them. After a step the
/// walk climbs while the step left the parent node too, and descends (into the child the ray
/// is in at that distance, by the same face distances) while a node is not good enough.
/// Consecutive pieces with equal bounds merge; vacuum nodes are skipped whole.
///
/// **What it costs** (measured, `docs/performance.md`): a piece of this walk costs about four
/// flat DDA steps (a node fetch and a spread test per node entered, and a descent recomputes
/// the child and three far faces), so at `Coarseness::BALANCED` it walks a ray of the smooth
/// cloud in about the flat grid's time with a quarter of its pieces. Trackers therefore
/// default to the two ends: the root (ratio tracking and the ray marchers, where one global
/// piece is what pays) or the flat grid (delta tracking and the estimators that gain from
/// tight pieces); the intermediate coarseness is there for users and for a cheaper walk.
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
    levels: Vec<Level>,
    /// The fine cell resolution.
    resolution: [i32; 3],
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
        // Per node: its bound and what its spread is made of.
        let mut spans: Vec<Span> = cells.iter().map(|&c| Span::cell(c)).collect();
        let mut levels = vec![Level {
            resolution: res,
            nodes: cells
                .iter()
                .map(|&bound| Node { bound, spread: 0.0 })
                .collect(),
        }];
        let mut dims = res;
        let mut scale = 1.0f32;
        while dims != [1, 1, 1] {
            let up = dims.map(|n| (n + 1) / 2);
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
                            if (0..3).all(|a| c[a] < dims[a]) {
                                acc = acc.join(
                                    &spans[((c[2] * dims[1] + c[1]) * dims[0] + c[0]) as usize],
                                );
                            }
                        }
                        acc.spread = acc.spread_at(chord);
                        next.push(acc);
                    }
                }
            }
            levels.push(Level {
                resolution: up,
                nodes: next
                    .iter()
                    .map(|s| Node {
                        bound: s.bound,
                        spread: s.spread,
                    })
                    .collect(),
            });
            spans = next;
            dims = up;
        }
        Self {
            levels,
            resolution: res,
            to_cell_scale: cell_size.recip(),
            to_cell_offset: -bounds.min() / cell_size,
        }
    }

    /// The number of levels, the cells' own included (`1` for a one-cell grid).
    pub fn levels(&self) -> usize {
        self.levels.len()
    }

    /// The root's bound: the global majorant and minorant.
    pub fn root(&self) -> CellBound {
        self.levels
            .last()
            .map_or_else(CellBound::default, |l| l.nodes[0].bound)
    }

    /// Whether `coarseness` takes the root as it is: then the pieces along any ray are the
    /// one global piece.
    #[inline(always)]
    pub(crate) fn root_suffices(&self, coarseness: Coarseness) -> bool {
        self.levels
            .last()
            .is_some_and(|l| l.nodes[0].spread <= coarseness.0)
    }

    /// The pieces along `ray` over the clipped `[t0, t1]` (`t0 < t1`, inside the box), at
    /// `coarseness`, its faces placed by `rule`.
    pub(crate) fn walk<R: FaceRule>(
        &self,
        ray: &Ray,
        t0: f32,
        t1: f32,
        coarseness: Coarseness,
        rule: R,
    ) -> TreeWalk<'_, R> {
        let g0 = (ray.at(t0) * self.to_cell_scale + self.to_cell_offset).to_array();
        let gd = (ray.direction() * self.to_cell_scale).to_array();
        let top = self.levels.len() - 1;
        let mut walk = TreeWalk {
            tree: self,
            g0,
            gd,
            inv: gd.map(f32::recip),
            step: gd.map(|d| (d > 0.0) as i32 - (d < 0.0) as i32),
            t0,
            level: top,
            c: [0; 3],
            exit: [f32::INFINITY; 3],
            t: t0,
            t_end: t1,
            tolerance: coarseness.0,
            done: false,
            rule,
        };
        walk.set_exits();
        walk
    }
}

/// The hierarchical DDA over a [`MajorantTree`], its faces placed by a [`FaceRule`].
#[derive(Clone)]
pub(crate) struct TreeWalk<'a, R> {
    tree: &'a MajorantTree,
    /// The fine cell coordinate of the ray at `t0`.
    g0: [f32; 3],
    /// The direction in fine cell units per unit `t`.
    gd: [f32; 3],
    /// `1 / gd` (infinite on a zero component).
    inv: [f32; 3],
    step: [i32; 3],
    t0: f32,
    /// The current node: its level and coordinates there.
    level: usize,
    c: [i32; 3],
    /// Where the ray crosses the current node's far face on each axis (infinite on an axis
    /// it does not move along).
    exit: [f32; 3],
    /// Where the ray enters the current node.
    t: f32,
    t_end: f32,
    tolerance: f32,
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
    /// The distance at which the ray crosses the fine face plane `k` of axis `a` moving
    /// `up` or down: geometric, or the rule's.
    #[inline(always)]
    fn face(&self, a: usize, k: i32, up: bool) -> f32 {
        if R::SNAPS {
            self.rule.face(a, k, up, self.t, self.t_end)
        } else {
            self.t0 + (k as f32 - self.g0[a]) * self.inv[a]
        }
    }

    /// The far-face distance of the current node on axis `a`.
    #[inline(always)]
    fn far_face(&self, a: usize) -> f32 {
        match self.step[a] {
            1 => self.face(
                a,
                ((self.c[a] + 1) << self.level).min(self.tree.resolution[a]),
                true,
            ),
            -1 => self.face(a, self.c[a] << self.level, false),
            _ => f32::INFINITY,
        }
    }

    /// The far-face distances of the current node on every axis.
    #[inline]
    fn set_exits(&mut self) {
        self.exit = [self.far_face(0), self.far_face(1), self.far_face(2)];
    }

    /// Descend from the current node while it is not good enough; its bound. The children
    /// are those holding the fine cell of the ray's point at `t` (clamped to the current
    /// node, so a point that rounds across one of its faces stays in it; a child the ray
    /// only grazes at `t` has its far face at `t` and yields an empty stretch), and the far
    /// faces are computed once, at the level the descent stops.
    #[inline]
    fn resolve(&mut self) -> CellBound {
        let node = self.tree.levels[self.level].node(self.c);
        if self.level == 0 || node.spread <= self.tolerance {
            return node.bound;
        }
        let dt = self.t - self.t0;
        let fine: [i32; 3] = std::array::from_fn(|a| {
            let lo = self.c[a] << self.level;
            let hi = (((self.c[a] + 1) << self.level).min(self.tree.resolution[a])) - 1;
            let g = if self.step[a] == 0 {
                self.g0[a]
            } else {
                self.g0[a] + dt * self.gd[a]
            };
            // `as` truncates and saturates (NaN to 0): below 0 it may differ from the floor,
            // but the clamp (to at least 0) takes both to the same cell.
            let cell = (g as i32).clamp(lo, hi);
            if R::SNAPS {
                (self.rule.cell(a, cell as usize, self.t) as i32).clamp(lo, hi)
            } else {
                cell
            }
        });
        let bound = loop {
            self.level -= 1;
            self.c = fine.map(|f| f >> self.level);
            let node = self.tree.levels[self.level].node(self.c);
            if self.level == 0 || node.spread <= self.tolerance {
                break node.bound;
            }
        };
        self.set_exits();
        bound
    }

    /// Leave the current node: step to its neighbour along the ray (climbing while the step
    /// leaves the parent too and the parent is good enough: a node's spread is at most its
    /// parent's, so a parent that is not good enough has no ancestor that is), or end the
    /// walk.
    #[inline]
    fn advance(&mut self) {
        let exit = self.exit;
        let a = if exit[1] < exit[0] { 1 } else { 0 };
        let a = if exit[2] < exit[a] { 2 } else { a };
        if exit[a] >= self.t_end {
            self.t = self.t_end;
            self.done = true;
            return;
        }
        let next = self.c[a] + self.step[a];
        if next < 0 || next >= self.tree.levels[self.level].resolution[a] {
            self.t = self.t_end;
            self.done = true;
            return;
        }
        self.t = self.t.max(exit[a]);
        let mut old = self.c[a];
        self.c[a] = next;
        let mut climbed = false;
        while self.level + 1 < self.tree.levels.len() && (self.c[a] >> 1) != (old >> 1) {
            let parent = self.c.map(|c| c >> 1);
            if self.tree.levels[self.level + 1].node(parent).spread > self.tolerance {
                break;
            }
            self.level += 1;
            old >>= 1;
            self.c = parent;
            climbed = true;
        }
        if climbed {
            self.set_exits();
        } else {
            self.exit[a] = self.far_face(a);
        }
    }

    /// The next run of nodes with equal bounds and a non-zero majorant.
    #[inline]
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
