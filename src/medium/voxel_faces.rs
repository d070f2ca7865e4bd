//! Where a nearest-interpolation lookup's voxel index crosses a majorant cell face: the
//! majorant walks' face distances for grids whose pieces must agree with their lookups to
//! the ulp (see [`VoxelFaces`]).

use super::grid::{Interpolation, index_map};
use crate::{Aabb, Ray};

/// How a majorant walk (the flat DDA of [`super::MajorantGrid`], the pyramid's
/// [`super::MajorantTree`] walk) places the ends of its pieces: at the geometric face
/// distances it computes ([`Geometric`]), or where the lookup's own voxel index changes
/// ([`Snapped`]).
pub(crate) trait FaceRule: Clone {
    /// Whether the walks ask the rule for their faces at all ([`Geometric`]: no, its walks
    /// compile as without it).
    const SNAPS: bool;

    /// The distance at which the walk crosses fine cell face `k` of axis `a` (between cells
    /// `k - 1` and `k`), moving up (`up`, to cell `k`) or down (to cell `k - 1`), no earlier
    /// than `t_lo` (where the walk is now): infinite where that is not before `t_hi` (the
    /// walk's end) or where `k` is a face of the box (the walk ends at its clipped end).
    fn face(&self, a: usize, k: i32, up: bool, t_lo: f32, t_hi: f32) -> f32;

    /// The fine cell on axis `a` to place the walk in at distance `t`, given the walk's
    /// geometric `guess`.
    fn cell(&self, a: usize, guess: usize, t: f32) -> usize;
}

/// The geometric face distances, as the walks compute them: enough for trilinear grids,
/// whose footprints are widened by what rounding can move a lookup (see
/// [`super::MajorantGrid`]).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Geometric;

impl FaceRule for Geometric {
    const SNAPS: bool = false;

    /// Not asked (`SNAPS` is false): the walks keep their own distances.
    #[inline(always)]
    fn face(&self, _: usize, _: i32, _: bool, _: f32, _: f32) -> f32 {
        f32::INFINITY
    }

    #[inline(always)]
    fn cell(&self, _: usize, guess: usize, _: f32) -> usize {
        guess
    }
}

/// A nearest grid's lookup index map, and its voxels and majorant cells per axis.
///
/// **Why.** A nearest lookup reads voxel `i = min(floor(max(p s + o, 0)), n - 1)` per axis,
/// of the f32 point `p = o_ray + d t` (its [`index_map`] `s`, `o`). A majorant cell's
/// footprint is the voxels it overlaps, with no margin, so that at voxel resolution every
/// piece is constant (regular tracking needs that). The walks compute face distances
/// geometrically, a few ulps off the distance at which the lookup's `i` actually changes:
/// a lookup just inside a piece then read the neighbouring voxel, outside the cell's
/// footprint (8,736 of 132,800 lookups near faces of an `8^3` alternating grid at voxel
/// resolution exceeded their piece's majorant).
///
/// **The rule.** Along a ray, `i(t)` is monotone on each axis (every f32 operation in it is
/// monotone in `t`), so it changes at one f32 distance per voxel face. The walks place the
/// crossing of cell face `k` on axis `a` (cells `k - 1` and `k`, of `m`, over `n` voxels) at
/// the first distance where the lookup has left cell `k - 1`'s exclusive voxels: moving up,
/// the first `t` with `i(t) >= floor(k n / m)` (cell `k`'s first voxel); moving down, the
/// first with `i(t) <= ceil(k n / m) - 1` (cell `k - 1`'s last). Before it the lookup reads
/// voxels of the cell the walk is in, from it on voxels of the next, so every lookup in a
/// piece reads a voxel of the piece's footprint: *exact by construction*, with no margin, in
/// any box and at any distance. The walk's distance is the starting point of a galloping
/// search over f32 distances (two index evaluations where it is already right, which is
/// almost always; at most about 64).
///
/// A walk's first cell is checked the same way ([`FaceRule::cell`]): where the geometric
/// cell's footprint does not hold the lookup's voxel, the walk starts in the cell holding
/// the voxel's lower face.
#[derive(Clone, Copy, Debug)]
pub(crate) struct VoxelFaces {
    scale: [f32; 3],
    offset: [f32; 3],
    /// Voxels `n` per axis.
    voxels: [u64; 3],
    /// Majorant cells `m` per axis.
    cells: [u64; 3],
}

impl VoxelFaces {
    /// The faces of a grid of `voxels` filling `bounds` under `cells` majorant cells, for
    /// nearest interpolation (`None` for trilinear).
    pub(crate) fn new(
        interpolation: Interpolation,
        voxels: [usize; 3],
        bounds: Aabb,
        cells: [usize; 3],
    ) -> Option<Self> {
        if interpolation != Interpolation::Nearest {
            return None;
        }
        let (scale, offset) = index_map(voxels, bounds, interpolation);
        Some(Self {
            scale: scale.to_array(),
            offset: offset.to_array(),
            voxels: voxels.map(|n| n as u64),
            cells: cells.map(|m| m as u64),
        })
    }

    /// The rule for walks along `ray`.
    #[inline]
    pub(crate) fn along<'a>(&'a self, ray: &Ray) -> Snapped<'a> {
        Snapped {
            faces: self,
            origin: ray.origin().to_array(),
            direction: ray.direction().to_array(),
        }
    }
}

/// [`VoxelFaces`] along one ray: the [`FaceRule`] of nearest grids.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Snapped<'a> {
    faces: &'a VoxelFaces,
    origin: [f32; 3],
    direction: [f32; 3],
}

/// The f32 values in increasing order as integers (`-0.0` and `0.0` both `0`).
#[inline(always)]
fn key(t: f32) -> i64 {
    let bits = t.to_bits();
    if bits >> 31 == 0 {
        bits as i64
    } else {
        -((bits & 0x7fff_ffff) as i64)
    }
}

/// The inverse of [`key`].
#[inline(always)]
fn from_key(k: i64) -> f32 {
    if k >= 0 {
        f32::from_bits(k as u32)
    } else {
        -f32::from_bits((-k) as u32)
    }
}

impl Snapped<'_> {
    /// The lookup's voxel index on axis `a` at distance `t`: the same f32 operations as
    /// [`crate::Ray::at`] and the grids' nearest lookup.
    #[inline(always)]
    fn index(&self, a: usize, t: f32) -> u64 {
        let f = self.faces;
        let p = self.origin[a] + self.direction[a] * t;
        let x = (p * f.scale[a] + f.offset[a]).max(0.0);
        (x as u64).min(f.voxels[a] - 1)
    }

    /// The first f32 distance in `[t_lo, t_hi]` where `reached` holds (infinity where it
    /// does not by `t_hi`), for `reached` monotone in `t`, searched from `estimate`.
    #[inline(never)]
    fn first(&self, reached: impl Fn(f32) -> bool, estimate: f32, t_lo: f32, t_hi: f32) -> f32 {
        let t_hi = t_hi.min(f32::MAX);
        let (k_lo, k_hi) = (key(t_lo), key(t_hi).max(key(t_lo)));
        let at = |k: i64| reached(from_key(k));
        let start = key(estimate.max(t_lo).min(t_hi));
        // Gallop to a bracket `lo` (not reached) < `hi` (reached), then bisect.
        let (mut lo, mut hi);
        let mut step = 1;
        if at(start) {
            hi = start;
            loop {
                if hi == k_lo {
                    return t_lo;
                }
                let probe = (hi - step).max(k_lo);
                if at(probe) {
                    hi = probe;
                    step *= 2;
                } else {
                    lo = probe;
                    break;
                }
            }
        } else {
            lo = start;
            loop {
                if lo == k_hi {
                    return f32::INFINITY;
                }
                let probe = (lo + step).min(k_hi);
                if at(probe) {
                    hi = probe;
                    break;
                }
                lo = probe;
                step *= 2;
            }
        }
        while hi - lo > 1 {
            let mid = lo + (hi - lo) / 2;
            if at(mid) {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        from_key(hi)
    }
}

impl FaceRule for Snapped<'_> {
    const SNAPS: bool = true;

    #[inline]
    fn face(&self, a: usize, k: i32, up: bool, t_lo: f32, t_hi: f32) -> f32 {
        let (n, m) = (self.faces.voxels[a], self.faces.cells[a]);
        if k <= 0 || k as u64 >= m {
            return f32::INFINITY;
        }
        let k = k as u64;
        // Moving up, the first distance where the lookup reads cell `k`'s first voxel or
        // beyond; moving down, cell `k - 1`'s last voxel or below. The estimate: where the
        // exact line's continuous index reaches that voxel's face, from the ray's own
        // numbers (not from the walk's accumulated distances, which the rule has moved).
        let (target, reached): (u64, fn(u64, u64) -> bool) = if up {
            (k * n / m, |i, v| i >= v)
        } else {
            ((k * n).div_ceil(m) - 1, |i, v| i <= v)
        };
        let f = self.faces;
        let plane = if up { target } else { target + 1 } as f64;
        let x0 = (self.origin[a] as f64) * f.scale[a] as f64 + f.offset[a] as f64;
        let rate = self.direction[a] as f64 * f.scale[a] as f64;
        let estimate = ((plane - x0) / rate) as f32;
        let t = estimate.max(t_lo);
        // The common case: the estimate is the crossing.
        if reached(self.index(a, t), target)
            && (t == t_lo || !reached(self.index(a, from_key(key(t) - 1)), target))
        {
            return t;
        }
        self.first(|t| reached(self.index(a, t), target), estimate, t_lo, t_hi)
    }

    #[inline]
    fn cell(&self, a: usize, guess: usize, t: f32) -> usize {
        let (n, m) = (self.faces.voxels[a], self.faces.cells[a]);
        let i = self.index(a, t);
        let g = guess as u64;
        if g * n / m <= i && i < ((g + 1) * n).div_ceil(m) {
            guess
        } else {
            (i * m / n) as usize
        }
    }
}
