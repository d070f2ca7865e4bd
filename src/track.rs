//! THE null-collision walk: the one loop in the crate that steps through majorant pieces.
//!
//! Along each [`MajorantSegment`] the walk draws tentative collisions as a Poisson process of
//! rate `rate` (usually the piece's majorant): free paths `s = x / rate`, `x` a standard
//! exponential drawn by the ziggurat method ([`exponential_and_uniform`]), restarted at every
//! piece boundary (the exponential is memoryless, so a restart changes nothing in
//! distribution). Each tentative collision is looked up and handed, in order, to a
//! [`TrackVisitor`], which decides whether the walk goes on. Delta, ratio, residual ratio
//! and the other trackers are small visitors; none re-implements the stepping.
//!
//! Two strategies per piece, same law: one collision at a time (each free path drawn one
//! step ahead of the lookup it leads to, so the generator and the lookup overlap in the
//! processor), or, for media with [`Medium::VECTORISED_LOOKUP`] (the trilinear grid), eight
//! at a time: two batches of four ([`LANES`]) looked up back to back on SIMD lanes
//! ([`Medium::coefficients_x4`], so that their memory reads overlap) and decided by
//! [`TrackVisitor::collide_batch`]. The eight are drawn once the first falls inside the
//! piece, so sparse pieces cost one draw as before; lanes past the piece's end or past a
//! stopping collision are computed and discarded (the exponential is memoryless).
//!
//! Termination: a piece with rate `0` is skipped without drawing anything; on an infinite
//! piece (allowed only where `mu_t` is constant) the visitor must be able to stop, which the
//! crate's visitors do (a ratio factor `1 - mu_t / rate` of `0`, or a real collision).
//!
//! **Precision and budget.** The walk steps `t += free path` in f32, which is exact enough
//! while the free paths are many ulps of `t`. A piece for which that fails, or whose work is
//! beyond any budget, is *rare* ([`is_rare`], two or three multiplications and comparisons
//! per piece) and goes to an out-of-line path:
//!
//! - the walk's first piece starting more than [`FAR`] times its length away (`2^19`: an
//!   origin far from a small medium, the piece's length below 16 ulps of its start; later
//!   pieces that short are a majorant grid's corner slivers, inside a medium the walk has
//!   already reached), or any piece where its
//!   majorant's mean free path is below [`PRECISE_STEPS`] ulps of its start (16), makes the
//!   walk *re-base* the ray: the same line from a point just before the
//!   piece (computed in f64), along which the medium's pieces are asked again; the distance
//!   the walk ends at is reported on the original ray. Lookups then sit where the f32 line
//!   puts them, whatever the distance of its origin (at most [`MAX_REBASES`] per walk);
//! - a piece whose majorant optical depth `majorant * length` exceeds [`MAX_MAJORANT_DEPTH`]
//!   (`2^20`: about a million tentative collisions, 12 ms of grey tracking; a loose majorant
//!   of `1e30` would need `1e30`) is not walked: the walk ends at its start as
//!   [`WalkEnd::Exhausted`], which the crate's trackers answer as *opaque* (transmittance
//!   `0`, free flights an escape of weight `0`: the path is absorbed). That is exact to f32
//!   whenever the piece's minorant optical depth is above `104` (`exp(-104) < 2^-149`), and
//!   biased low otherwise (a majorant more than `10^4` times loose). Constant pieces
//!   (`minorant == majorant`), on which every tracker stops at its first tentative collision,
//!   are walked whatever their depth.

use crate::Ray;
use crate::medium::{
    Coarseness, Coefficients, Coefficients4, LANES, LookupLine, MajorantSegment, Medium, Points4,
};
use crate::random::exponential_and_uniform;
use glam::{Vec3, Vec4};
use rand::Rng;
use std::ops::ControlFlow;

/// What a visitor makes of a piece before the walk enters it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SegmentAction {
    /// Draw tentative collisions on the piece with this rate (`> 0`).
    Sample {
        /// Rate of the Poisson process of tentative collisions.
        rate: f32,
    },
    /// Draw tentative collisions with `rate` only on `[t_min, t_end)`, then end the walk at
    /// `t_end` (held inside the piece) unless the visitor stopped it before: for a tracker
    /// that knows, in closed form, of an event at `t_end` (decomposition tracking's control
    /// collision). A `rate` of `0` ends the walk at `t_end` without drawing.
    SampleUntil {
        /// Rate of the Poisson process of tentative collisions (`>= 0`).
        rate: f32,
        /// Where the walk ends.
        t_end: f32,
    },
    /// Pass over the piece without drawing (its contribution is known in closed form).
    Skip,
    /// End the walk at the start of the piece.
    Stop,
}

/// Whether the walk goes on after a tentative collision.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Step {
    /// Draw the next tentative collision.
    Continue,
    /// End the walk here.
    Stop,
}

/// A tentative collision handed to a visitor.
#[derive(Clone, Copy, Debug)]
pub struct TentativeCollision<'s> {
    /// Distance along the ray.
    pub t: f32,
    /// The point `x(t)`, in the world.
    pub point: Vec3,
    /// The coefficients looked up at `x(t)` (on the medium's lookup line,
    /// [`Medium::lookup_line`]: `point` itself unless the medium is placed by a map).
    pub coefficients: Coefficients,
    /// The piece the collision lies on.
    pub segment: &'s MajorantSegment,
    /// The line the walk looks up on ([`Medium::lookup_line`] of the walk's ray): a visitor
    /// that makes its own lookup (the chromatic walk's) makes it at `line.at(t)`.
    pub line: &'s LookupLine,
    /// The rate the collision was drawn with.
    pub rate: f32,
    /// A uniform variate in `[0, 1)`, independent of this collision's distance and of every
    /// earlier decision, for the visitor's own decision at it (delta tracking's acceptance):
    /// the walk draws it with the free path, from the same generator word
    /// ([`exponential_and_uniform`]), so a visitor that needs one number needs no call into
    /// the generator. A visitor that needs more draws them from its `rng`.
    pub u: f32,
}

/// Up to four consecutive tentative collisions of one piece, looked up together: what
/// [`TrackVisitor::collide_batch`] sees. Lane `k < lanes` is the collision
/// [`CollisionBatch::collision`]`(k)`; later lanes hold unused values.
#[derive(Clone, Copy, Debug)]
pub struct CollisionBatch<'s> {
    /// Distances along the ray, increasing.
    pub t: [f32; LANES],
    /// The points `x(t_k)`, in the world.
    pub points: Points4,
    /// The coefficients looked up at the points (on the medium's lookup line, as
    /// [`TentativeCollision::coefficients`]).
    pub coefficients: Coefficients4,
    /// The collisions' own uniforms ([`TentativeCollision::u`]).
    pub u: [f32; LANES],
    /// How many lanes are collisions (`1..=4`).
    pub lanes: usize,
    /// The piece the collisions lie on.
    pub segment: &'s MajorantSegment,
    /// The line the walk looks up on ([`TentativeCollision::line`]).
    pub line: &'s LookupLine,
    /// The rate the collisions were drawn with.
    pub rate: f32,
}

impl<'s> CollisionBatch<'s> {
    /// The tentative collision of lane `k < lanes`.
    #[inline(always)]
    pub fn collision(&self, k: usize) -> TentativeCollision<'s> {
        TentativeCollision {
            t: self.t[k],
            point: self.points.point(k),
            coefficients: self.coefficients.lane(k),
            segment: self.segment,
            line: self.line,
            rate: self.rate,
            u: self.u[k],
        }
    }
}

/// How a walk ended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum WalkEnd {
    /// Every piece was walked to its end: the walk passed `t_max`.
    Escaped,
    /// A visitor stopped the walk at distance `t`.
    Stopped {
        /// Where the walk stopped.
        t: f32,
    },
    /// A piece's majorant optical depth exceeds [`MAX_MAJORANT_DEPTH`] (or it lies too far
    /// along the ray for f32 steps even after [`MAX_REBASES`] re-basings): the walk ended at
    /// distance `t`, the start of that piece, without walking on.
    Exhausted {
        /// Where the walk gave up.
        t: f32,
    },
}

/// The most majorant optical depth `majorant * length` of one piece the walk draws
/// tentative collisions over (`2^20`); see the [module docs](self).
pub const MAX_MAJORANT_DEPTH: f32 = 1_048_576.0;

/// A piece that starts more than `FAR` times its own length along the ray (`2^19`: its
/// length is then below 16 ulps of its start, so the f32 ends of the piece, and the points
/// in it, are off by more than 1/16 of it) makes the walk re-base the ray; see the
/// [module docs](self).
pub const FAR: f32 = 524_288.0;

/// Steps in `t` are precise while the mean free path `1 / majorant` is at least this many
/// ulps of `t` (`16`); a piece starting where it is not makes the walk re-base the ray.
pub const PRECISE_STEPS: f32 = 16.0;

/// `majorant * t` at which the mean free path is [`PRECISE_STEPS`] ulps of `t` (an ulp of
/// `t` is at most `t 2^-23`): `2^23 / PRECISE_STEPS`.
pub(crate) const PRECISE_RATE_DISTANCE: f32 = 8_388_608.0 / PRECISE_STEPS;

/// The most times one walk re-bases its ray (`4`); a piece still too far along the ray for
/// f32 steps after them ends the walk as [`WalkEnd::Exhausted`].
pub const MAX_REBASES: u32 = 4;

/// Whether `segment` starts too far along its ray for f32 steps, so that the walk (and the
/// piece table of [`crate::transmittance`]'s piece-based estimators) re-bases the ray just
/// before it: more than [`FAR`] times its length away (tested on the `first` piece only, as
/// in [`is_rare`]), or where its majorant's mean free path is below [`PRECISE_STEPS`] ulps
/// of its start.
#[inline]
pub(crate) fn is_far(segment: &MajorantSegment, first: bool) -> bool {
    let t = segment.t_min;
    (first && t > FAR * segment.length()) || segment.majorant * t > PRECISE_RATE_DISTANCE
}

/// Where to re-base a ray whose far piece starts at `t_entry` (4 ulps before it, so the
/// re-based ray's first piece starts just after its origin), and `t_max` as a distance from
/// that point, rounded up so the re-based segment covers the original one.
pub(crate) fn rebase_at(t_entry: f32, t_max: f32) -> (f32, f32) {
    let ulp = f32::from_bits(t_entry.to_bits() + 1) - t_entry;
    let t_local = (t_entry - 4.0 * ulp).max(0.0);
    let t_max_local = if t_max < f32::INFINITY {
        f32::from_bits((t_max - t_local).to_bits() + 1)
    } else {
        t_max
    };
    (t_local, t_max_local)
}

/// Whether the walk takes `segment` out of line ([module docs](self)): it starts more than
/// [`FAR`] times its length along the ray, or where its majorant's mean free path is below
/// [`PRECISE_STEPS`] ulps of its start, or its majorant optical depth exceeds
/// [`MAX_MAJORANT_DEPTH`] (NaN and infinite depths included).
///
/// The length test applies to the walk's first piece only (`first`): later pieces as short
/// as that (a majorant grid's slivers at cell corners) lie inside a medium the walk already
/// reached, where the distances are as precise as the ray allows.
#[inline(always)]
pub fn is_rare(segment: &MajorantSegment, first: bool) -> bool {
    let (t, length, majorant) = (segment.t_min, segment.length(), segment.majorant);
    !((t <= FAR * length || !first)
        && majorant * t <= PRECISE_RATE_DISTANCE
        && majorant * length <= MAX_MAJORANT_DEPTH)
}

/// The decisions of one tracker, made at piece starts and at tentative collisions.
pub trait TrackVisitor {
    /// How the walk reads the distance of the lane a batch stops at: chosen in registers
    /// (`true`: a `match` on the lane) or read from the batch at the lane's index (`false`,
    /// the default). Indexing at a variable lane keeps the whole batch in memory. A visitor
    /// with much state of its own, inlined with the walk into its tracker, is faster with
    /// the `match` (the chromatic walk: spectral tracking on the cloud under a global
    /// majorant 196.8 -> 188.6 instructions per tentative collision), while the grey
    /// trackers are not (ratio tracking 132.7 -> 134.4; callgrind, `walk_cost`): a choice
    /// of code generation, with the same result either way.
    const STOP_LANE_IN_REGISTERS: bool = false;

    /// Called before each piece; by default samples with the piece's majorant and skips
    /// pieces whose majorant is zero.
    #[inline]
    fn enter(&mut self, segment: &MajorantSegment) -> SegmentAction {
        if segment.majorant > 0.0 {
            SegmentAction::Sample {
                rate: segment.majorant,
            }
        } else {
            SegmentAction::Skip
        }
    }

    /// Called at each tentative collision.
    fn collide<R: Rng + ?Sized>(&mut self, collision: &TentativeCollision<'_>, rng: &mut R)
    -> Step;

    /// Called with a batch of consecutive tentative collisions (the walk's batches on media
    /// with [`Medium::VECTORISED_LOOKUP`]); returns the lane at which the walk stops, if any.
    /// Must decide exactly as [`TrackVisitor::collide`] on the lanes in order (the default
    /// does just that); a visitor overrides it to decide on SIMD lanes.
    #[inline(always)]
    fn collide_batch<R: Rng + ?Sized>(
        &mut self,
        batch: &CollisionBatch<'_>,
        rng: &mut R,
    ) -> Option<usize> {
        (0..batch.lanes).find(|&k| self.collide(&batch.collision(k), rng) == Step::Stop)
    }
}

/// Walk `ray` over `[0, t_max]` through `medium`'s majorant pieces, driving `visitor`.
#[inline]
pub fn walk<M, R, V>(medium: &M, ray: &Ray, t_max: f32, rng: &mut R, visitor: &mut V) -> WalkEnd
where
    M: Medium + ?Sized,
    R: Rng + ?Sized,
    V: TrackVisitor,
{
    walk_with(medium, ray, t_max, Coarseness::FINEST, rng, visitor)
}

/// [`walk`] over the medium's pieces at `coarseness` ([`Medium::majorants_with`]): what a
/// tracker that prefers coarser (or finer) pieces walks.
#[inline]
pub fn walk_with<M, R, V>(
    medium: &M,
    ray: &Ray,
    t_max: f32,
    coarseness: Coarseness,
    rng: &mut R,
    visitor: &mut V,
) -> WalkEnd
where
    M: Medium + ?Sized,
    R: Rng + ?Sized,
    V: TrackVisitor,
{
    // An invalid t_max (NaN, negative) is an empty segment: see `TransmittanceEstimator`.
    if !crate::ray::valid_t_max(t_max) {
        return WalkEnd::Escaped;
    }
    // A medium that knows its pieces along the ray are one (a global majorant) hands it over
    // without an iterator.
    if let Some(single) = medium.single_majorant_with(ray, 0.0, t_max, coarseness) {
        let Some(segment) = single else {
            return WalkEnd::Escaped;
        };
        if is_rare(&segment, true) {
            let entry = (segment.t_min, false);
            return walk_rare(medium, ray, t_max, entry, coarseness, rng, visitor);
        }
        let line = medium.lookup_line(LookupLine::of(ray));
        return match walk_segment(medium, ray, &line, &segment, rng, visitor) {
            ControlFlow::Break(end) => end,
            _ => WalkEnd::Escaped,
        };
    }
    walk_pieces(medium, ray, t_max, coarseness, rng, visitor)
}

/// The walk over the medium's pieces when there may be several, out of line: the pieces'
/// iterator (a majorant grid's DDA or its pyramid's) then lives in this function's
/// registers, and the one-piece path above stays small enough to inline into every tracker
/// (with the pyramid's walk inlined there, delta tracking under a global majorant cost 5%
/// more instructions per collision; callgrind, `walk_cost delta`).
#[inline(never)]
fn walk_pieces<M, R, V>(
    medium: &M,
    ray: &Ray,
    t_max: f32,
    coarseness: Coarseness,
    rng: &mut R,
    visitor: &mut V,
) -> WalkEnd
where
    M: Medium + ?Sized,
    R: Rng + ?Sized,
    V: TrackVisitor,
{
    let mut walked = false;
    let line = medium.lookup_line(LookupLine::of(ray));
    // Driven in place (not moved into a `for` loop: the pieces' iterator is a large enum,
    // and the move was a `memcpy` per walk; callgrind, `coarseness --count`).
    let mut pieces = medium.majorants_with(ray, 0.0, t_max, coarseness);
    for segment in pieces.by_ref() {
        if is_rare(&segment, !walked) {
            let entry = (segment.t_min, walked);
            return walk_rare(medium, ray, t_max, entry, coarseness, rng, visitor);
        }
        if let ControlFlow::Break(end) = walk_segment(medium, ray, &line, &segment, rng, visitor) {
            return end;
        }
        walked = true;
    }
    WalkEnd::Escaped
}

/// The walk from a rare piece at `t_entry` on ([`is_rare`]), out of line: re-basing the ray
/// where a piece starts too far along it, ending the walk at a piece beyond the budget, and
/// walking the others as [`walk`] does. `(t_entry, walked)`: where, and whether pieces
/// before `t_entry` were walked (then the pieces are asked again from `t_entry` itself, so
/// that nothing is walked twice).
#[cold]
#[inline(never)]
fn walk_rare<M, R, V>(
    medium: &M,
    ray: &Ray,
    t_max: f32,
    (t_entry, walked): (f32, bool),
    coarseness: Coarseness,
    rng: &mut R,
    visitor: &mut V,
) -> WalkEnd
where
    M: Medium + ?Sized,
    R: Rng + ?Sized,
    V: TrackVisitor,
{
    let mut frame = Frame {
        ray: *ray,
        t_shift: 0.0,
        t_start: t_entry,
        t_max,
        rebases: 0,
    };
    let mut walked = walked;
    'frames: loop {
        let line = medium.lookup_line(LookupLine::of(&frame.ray));
        for segment in medium.majorants_with(&frame.ray, frame.t_start, frame.t_max, coarseness) {
            if is_rare(&segment, !walked) {
                if is_far(&segment, !walked) && segment.t_min < f32::INFINITY {
                    if frame.rebase(segment.t_min, walked) {
                        walked = false;
                        continue 'frames;
                    }
                    return frame.report(WalkEnd::Exhausted { t: segment.t_min }, t_max);
                }
                if !segment.is_constant() {
                    // Beyond the budget.
                    return frame.report(WalkEnd::Exhausted { t: segment.t_min }, t_max);
                }
            }
            if let ControlFlow::Break(end) =
                walk_segment(medium, &frame.ray, &line, &segment, rng, visitor)
            {
                return frame.report(end, t_max);
            }
            walked = true;
        }
        return WalkEnd::Escaped;
    }
}

/// The ray a rare walk runs on: the original one, or the same line re-based at `t_shift`.
#[derive(Clone, Copy)]
struct Frame {
    ray: Ray,
    /// Distance of `ray`'s origin along the original ray.
    t_shift: f32,
    /// Where the pieces are asked from (on `ray`).
    t_start: f32,
    /// `t_max` on `ray`.
    t_max: f32,
    rebases: u32,
}

impl Frame {
    /// A distance on this frame's ray reported on the original ray (at most its `t_max`).
    fn report(&self, end: WalkEnd, t_max: f32) -> WalkEnd {
        match end {
            WalkEnd::Escaped => WalkEnd::Escaped,
            WalkEnd::Stopped { t } => WalkEnd::Stopped {
                t: (self.t_shift + t).min(t_max),
            },
            WalkEnd::Exhausted { t } => WalkEnd::Exhausted {
                t: (self.t_shift + t).min(t_max),
            },
        }
    }

    /// Re-base at the piece starting at `t_entry` (on this frame's ray): the new origin is
    /// the line's point four ulps of `t_entry` before it (an f32 clip that found the piece
    /// may be off by about two), computed in f64, and the pieces are asked again from there
    /// (from `t_entry` itself when pieces before it were walked). `false` when the rebases
    /// are used up.
    fn rebase(&mut self, t_entry: f32, walked: bool) -> bool {
        if self.rebases >= MAX_REBASES {
            return false;
        }
        self.rebases += 1;
        let (t_local, t_max_local) = rebase_at(t_entry, self.t_max);
        self.ray = self.ray.rebased(t_local);
        self.t_start = if walked { t_entry - t_local } else { 0.0 };
        self.t_max = t_max_local;
        self.t_shift = (self.t_shift as f64 + t_local as f64) as f32;
        true
    }
}

/// One majorant piece of the walk: the visitor's decision for it, then its tentative
/// collisions. `Break` with the walk's end if the walk ends on this piece.
#[inline(always)]
fn walk_segment<M, R, V>(
    medium: &M,
    ray: &Ray,
    line: &LookupLine,
    segment: &MajorantSegment,
    rng: &mut R,
    visitor: &mut V,
) -> ControlFlow<WalkEnd>
where
    M: Medium + ?Sized,
    R: Rng + ?Sized,
    V: TrackVisitor,
{
    let (action, end) = match visitor.enter(segment) {
        SegmentAction::SampleUntil { rate, t_end } => (
            SegmentAction::Sample { rate },
            Some(t_end.min(segment.t_max).max(segment.t_min)),
        ),
        action => (action, None),
    };
    let rate = match action {
        SegmentAction::Sample { rate } if rate > 0.0 && rate < f32::INFINITY => rate,
        SegmentAction::Sample { rate } if rate > 0.0 => {
            // An infinite (or NaN) majorant cannot be sampled: a broken medium. End the
            // walk rather than loop; debug builds say so.
            debug_assert!(false, "majorant piece with non-finite rate {rate}");
            return ControlFlow::Break(WalkEnd::Stopped { t: segment.t_min });
        }
        SegmentAction::Sample { .. } | SegmentAction::SampleUntil { .. } | SegmentAction::Skip => {
            match end {
                Some(t) => return ControlFlow::Break(WalkEnd::Stopped { t }),
                None => return ControlFlow::Continue(()),
            }
        }
        SegmentAction::Stop => return ControlFlow::Break(WalkEnd::Stopped { t: segment.t_min }),
    };
    let t_end = end.unwrap_or(segment.t_max);
    let piece = Piece {
        segment,
        rate,
        t_end,
    };
    // Batches pay on pieces with several collisions to come; a majorant grid's small
    // cells (a fraction of a collision each, on average) go one collision at a time.
    let expected = (t_end - segment.t_min) * rate;
    let stopped = if M::VECTORISED_LOOKUP && expected >= SPARSE_PIECE {
        piece.walk_in_batches(medium, ray, line, rng, visitor)
    } else {
        piece.walk_singly(medium, ray, line, rng, visitor)
    };
    match stopped.or(end) {
        Some(t) => ControlFlow::Break(WalkEnd::Stopped { t }),
        None => ControlFlow::Continue(()),
    }
}

/// The lookup point at `t`: the world point `point` itself where the medium looks up in
/// the world ([`Medium::LOOKS_UP_IN_WORLD`], decided at compile time: the same point, not
/// computed again), else `line.at(t)`.
#[inline(always)]
pub(crate) fn on_line<M: Medium + ?Sized>(line: &LookupLine, point: Vec3, t: f32) -> Vec3 {
    if M::LOOKS_UP_IN_WORLD {
        point
    } else {
        line.at(t)
    }
}

/// [`on_line`] at four distances: `points` themselves, or the line's.
#[inline(always)]
pub(crate) fn on_line_x4<M: Medium + ?Sized>(
    line: &LookupLine,
    points: &Points4,
    t: Vec4,
) -> Points4 {
    if M::LOOKS_UP_IN_WORLD {
        *points
    } else {
        line.points4(t)
    }
}

/// Below this expected number of tentative collisions on a piece (`rate` times its length),
/// the walk takes them one at a time even on media with [`Medium::VECTORISED_LOOKUP`].
const SPARSE_PIECE: f32 = 2.0;

/// The piece being walked: tentative collisions of rate `rate` (finite, `> 0`) from
/// `segment.t_min` to `t_end`.
#[derive(Clone, Copy)]
struct Piece<'s> {
    segment: &'s MajorantSegment,
    rate: f32,
    t_end: f32,
}

impl Piece<'_> {
    /// One piece, one tentative collision at a time: each free path is drawn one step ahead,
    /// before the lookup it leads to, so that the generator and the lookup overlap in the
    /// processor (one draw is left unused when the visitor stops). `Some(t)` if the visitor
    /// stopped the walk at `t`.
    #[inline(always)]
    fn walk_singly<M, R, V>(
        self,
        medium: &M,
        ray: &Ray,
        line: &LookupLine,
        rng: &mut R,
        visitor: &mut V,
    ) -> Option<f32>
    where
        M: Medium + ?Sized,
        R: Rng + ?Sized,
        V: TrackVisitor,
    {
        let Piece {
            segment,
            rate,
            t_end,
        } = self;
        let inv_rate = rate.recip();
        let mut t = segment.t_min;
        let (mut free_path, mut next_u) = exponential_and_uniform(rng);
        loop {
            t += free_path * inv_rate;
            if t >= t_end {
                return None;
            }
            let u = next_u;
            (free_path, next_u) = exponential_and_uniform(rng);
            let point = ray.at(t);
            let coefficients = medium.lookup(on_line::<M>(line, point, t));
            crate::checks::check_majorant(coefficients.mu_t(), segment);
            let collision = TentativeCollision {
                t,
                point,
                coefficients,
                segment,
                line,
                rate,
                u,
            };
            if visitor.collide(&collision, rng) == Step::Stop {
                return Some(t);
            }
        }
    }

    /// One piece eight tentative collisions at a time, looked up as two batches of four on SIMD
    /// lanes ([`Medium::coefficients_x4`]) and decided batch by batch, in order
    /// ([`TrackVisitor::collide_batch`]); for media with [`Medium::VECTORISED_LOOKUP`].
    /// `Some(t)` if the visitor stopped the walk at `t`.
    #[inline(always)]
    fn walk_in_batches<M, R, V>(
        self,
        medium: &M,
        ray: &Ray,
        line: &LookupLine,
        rng: &mut R,
        visitor: &mut V,
    ) -> Option<f32>
    where
        M: Medium + ?Sized,
        R: Rng + ?Sized,
        V: TrackVisitor,
    {
        let Piece {
            segment,
            rate,
            t_end,
        } = self;
        let inv_rate = rate.recip();
        let mut t = segment.t_min;
        loop {
            // The next tentative collision; a piece it passes the end of is done (one draw,
            // as a walk of single collisions would make: sparse pieces cost no more).
            let (free_path, u0) = exponential_and_uniform(rng);
            let t0 = t + free_path * inv_rate;
            if t0 >= t_end {
                return None;
            }
            // Seven more, drawn whether or not they fall in the piece (the unused ones are
            // discarded, as the exponential is memoryless): two batches of four, looked up back
            // to back so that their memory reads overlap (measured: 5 to 10% faster per
            // collision than one batch at a time, and faster than four batches). Drawing only
            // up to the piece's end, with a branch per draw, has fewer instructions but was 3%
            // slower.
            let mut ts = [t0; 2 * LANES];
            let mut us = [u0; 2 * LANES];
            for k in 1..2 * LANES {
                let (x, u) = exponential_and_uniform(rng);
                ts[k] = ts[k - 1] + x * inv_rate;
                us[k] = u;
            }
            t = ts[2 * LANES - 1];
            let (ts_a, ts_b) = (Vec4::from_slice(&ts[..4]), Vec4::from_slice(&ts[4..]));
            // The distances do not decrease, so the lanes inside the piece are a prefix:
            // counted on lanes, two comparisons and a bit scan.
            let end = Vec4::splat(t_end);
            let inside = ts_a.cmplt(end).bitmask() | (ts_b.cmplt(end).bitmask() << LANES);
            let lanes = inside.trailing_ones() as usize;
            let points_a = Points4::along(ray.origin(), ray.direction(), ts_a);
            let points_b = Points4::along(ray.origin(), ray.direction(), ts_b);
            let lanes_a = lanes.min(LANES);
            let lanes_b = lanes - lanes_a;
            // Looked up on the lookup line (the world points themselves for media that look
            // up in the world).
            let looked_up_a = medium.lookup_x4(&on_line_x4::<M>(line, &points_a, ts_a), lanes_a);
            let looked_up_b = if lanes_b > 0 {
                medium.lookup_x4(&on_line_x4::<M>(line, &points_b, ts_b), lanes_b)
            } else {
                Coefficients4::default()
            };
            let batch_a = CollisionBatch {
                t: [ts[0], ts[1], ts[2], ts[3]],
                points: points_a,
                coefficients: looked_up_a,
                u: [us[0], us[1], us[2], us[3]],
                lanes: lanes_a,
                segment,
                line,
                rate,
            };
            if let Some(t) = decide(visitor, &batch_a, rng) {
                return Some(t);
            }
            if lanes_b == 0 {
                return None; // the piece ended in the first four
            }
            let batch_b = CollisionBatch {
                t: [ts[4], ts[5], ts[6], ts[7]],
                points: points_b,
                coefficients: looked_up_b,
                u: [us[4], us[5], us[6], us[7]],
                lanes: lanes_b,
                segment,
                line,
                rate,
            };
            if let Some(t) = decide(visitor, &batch_b, rng) {
                return Some(t);
            }
            if lanes < 2 * LANES {
                return None;
            }
        }
    }
}

/// A batch handed to the visitor (after the debug checks of its lookups): the distance at
/// which the visitor stops the walk, if it does.
#[inline(always)]
fn decide<V, R>(visitor: &mut V, batch: &CollisionBatch<'_>, rng: &mut R) -> Option<f32>
where
    V: TrackVisitor,
    R: Rng + ?Sized,
{
    for k in 0..batch.lanes {
        crate::checks::check_majorant(batch.coefficients.lane(k).mu_t(), batch.segment);
    }
    // The stopping lane's distance: see `TrackVisitor::STOP_LANE_IN_REGISTERS`.
    visitor.collide_batch(batch, rng).map(|k| {
        if V::STOP_LANE_IN_REGISTERS {
            match k {
                0 => batch.t[0],
                1 => batch.t[1],
                2 => batch.t[2],
                _ => batch.t[3],
            }
        } else {
            batch.t[k]
        }
    })
}
