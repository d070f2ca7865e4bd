//! The chromatic walk: track.rs's piece stepping, with a chromatic lookup per collision.

use super::{Channels, ChromaticCoefficients, ChromaticLanes, ChromaticMedium, ChromaticSegment};
use crate::Ray;
use crate::medium::{Coefficients, Coefficients4, LookupLine, MajorantSegment, Medium, Points4};
use crate::track::{
    self, CollisionBatch, SegmentAction, Step, TentativeCollision, TrackVisitor, WalkEnd,
};
use glam::{Vec3, Vec4};
use rand::Rng;
use std::cell::Cell;

/// A tentative collision of the chromatic walk.
#[derive(Clone, Copy, Debug)]
pub struct ChromaticCollision<'s, C> {
    /// Distance along the ray.
    pub t: f32,
    /// The point `x(t)`.
    pub point: Vec3,
    /// The coefficients looked up at `point`, every channel.
    pub coefficients: ChromaticCoefficients<C>,
    /// The piece the collision lies on.
    pub segment: &'s ChromaticSegment<C>,
    /// The rate the collision was drawn with (one for every channel).
    pub rate: f32,
    /// A uniform variate in `[0, 1)` for the visitor's decision ([`TentativeCollision::u`]).
    pub u: f32,
}

/// The decisions of one chromatic tracker (the chromatic [`TrackVisitor`]).
pub trait ChromaticVisitor<C: Channels> {
    /// Called before each piece; by default samples with the largest channel majorant and
    /// skips pieces where it is zero.
    #[inline]
    fn enter(&mut self, segment: &ChromaticSegment<C>) -> SegmentAction {
        let rate = segment.majorant_max();
        if rate > 0.0 {
            SegmentAction::Sample { rate }
        } else {
            SegmentAction::Skip
        }
    }

    /// Called at each tentative collision.
    fn collide<R: Rng + ?Sized>(
        &mut self,
        collision: &ChromaticCollision<'_, C>,
        rng: &mut R,
    ) -> Step;

    /// Called with up to four consecutive tentative collisions looked up together (media
    /// with [`ChromaticMedium::VECTORISED_LOOKUP`]); returns the lane at which the walk
    /// stops. The default calls [`ChromaticVisitor::collide`] lane by lane; an override must
    /// leave the visitor's result as that would (it may stop at a later lane where nothing
    /// changes after the earlier one, as ratio tracking's zero weight).
    #[inline(always)]
    fn collide_batch<R: Rng + ?Sized, L: ChromaticLanes<C>>(
        &mut self,
        batch: &ChromaticBatch<'_, C, L>,
        rng: &mut R,
    ) -> Option<usize> {
        (0..batch.lanes).find(|&k| self.collide(&batch.collision(k), rng) == Step::Stop)
    }
}

/// Up to four consecutive tentative collisions of one piece, looked up together; their
/// coefficients in the medium's layout `L` ([`ChromaticLanes`]).
#[derive(Clone, Copy, Debug)]
pub struct ChromaticBatch<'s, C, L> {
    /// Distances along the ray, increasing (borrowed from the grey walk's batch: no copy).
    pub t: &'s [f32; 4],
    /// The points.
    pub points: &'s Points4,
    /// The coefficients of the lanes.
    pub coefficients: L,
    /// The collisions' own uniforms.
    pub u: &'s [f32; 4],
    /// How many lanes are collisions (`1..=4`).
    pub lanes: usize,
    /// The piece.
    pub segment: &'s ChromaticSegment<C>,
    /// The rate the collisions were drawn with.
    pub rate: f32,
}

impl<'s, C: Channels, L: ChromaticLanes<C>> ChromaticBatch<'s, C, L> {
    /// The collision of lane `k < lanes`.
    #[inline(always)]
    pub fn collision(&self, k: usize) -> ChromaticCollision<'s, C> {
        ChromaticCollision {
            t: self.t[k],
            point: self.points.point(k),
            coefficients: self.coefficients.lane(k),
            segment: self.segment,
            rate: self.rate,
            u: self.u[k],
        }
    }
}

/// Walk `ray` over `[0, t_max]` through a chromatic medium, driving `visitor`: the grey
/// walk of [`crate::track`] (its pieces, budget, re-basing and batches, unchanged) over the
/// scalar pieces whose rate bounds every channel, with the chromatic lookup made at each
/// tentative collision (four on SIMD lanes for media with
/// [`ChromaticMedium::VECTORISED_LOOKUP`]).
#[inline]
pub fn walk_chromatic<C, M, R, V>(
    medium: &M,
    ray: &Ray,
    t_max: f32,
    rng: &mut R,
    visitor: &mut V,
) -> WalkEnd
where
    C: Channels,
    M: ChromaticMedium<C> + ?Sized,
    R: Rng + ?Sized,
    V: ChromaticVisitor<C>,
{
    let current = Cell::new(ChromaticSegment::default());
    let pieces = Pieces {
        medium,
        current: &current,
    };
    let mut lookup = Lookup {
        medium,
        current: &current,
        segment: ChromaticSegment::default(),
        points: Points4 {
            x: Vec4::ZERO,
            y: Vec4::ZERO,
            z: Vec4::ZERO,
        },
        visitor,
    };
    track::walk(&pieces, ray, t_max, rng, &mut lookup)
}

/// The chromatic medium as the grey walk sees it: scalar pieces (each one's chromatic piece
/// left in `current` as the walk takes it, for the visitor's `enter`, which the walk calls
/// right after), and no lookups of its own (the visitor makes them).
struct Pieces<'m, 'c, M: ?Sized, C> {
    medium: &'m M,
    current: &'c Cell<ChromaticSegment<C>>,
}

struct PiecesIter<'c, I, C> {
    inner: I,
    current: &'c Cell<ChromaticSegment<C>>,
}

impl<C: Channels, I: Iterator<Item = ChromaticSegment<C>>> Iterator for PiecesIter<'_, I, C> {
    type Item = MajorantSegment;

    #[inline(always)]
    fn next(&mut self) -> Option<MajorantSegment> {
        let s = self.inner.next()?;
        self.current.set(s);
        Some(s.scalar())
    }
}

impl<'m, 'c, C: Channels, M: ChromaticMedium<C> + ?Sized> Medium for Pieces<'m, 'c, M, C> {
    type Majorants<'a>
        = PiecesIter<'c, M::Majorants<'m>, C>
    where
        Self: 'a;

    const VECTORISED_LOOKUP: bool = M::VECTORISED_LOOKUP;

    #[inline(always)]
    fn coefficients(&self, _p: Vec3) -> Coefficients {
        Coefficients::ZERO
    }

    #[inline(always)]
    fn coefficients_x4(&self, _points: &Points4, _lanes: usize) -> Coefficients4 {
        Coefficients4::default()
    }

    /// The chromatic medium's: the walk hands it to the visitor, which looks up on it.
    #[inline(always)]
    fn lookup_line(&self, line: LookupLine) -> LookupLine {
        self.medium.lookup_line(line)
    }

    #[inline(always)]
    fn majorants(&self, ray: &Ray, t_min: f32, t_max: f32) -> Self::Majorants<'_> {
        PiecesIter {
            inner: self.medium.majorants(ray, t_min, t_max),
            current: self.current,
        }
    }

    #[inline(always)]
    fn single_majorant(
        &self,
        ray: &Ray,
        t_min: f32,
        t_max: f32,
    ) -> Option<Option<MajorantSegment>> {
        let single = self.medium.single_majorant(ray, t_min, t_max)?;
        Some(single.map(|s| {
            self.current.set(s);
            s.scalar()
        }))
    }
}

/// The grey visitor that looks up every channel and hands the collision on.
struct Lookup<'m, 'c, 'v, M: ?Sized, C, V> {
    medium: &'m M,
    current: &'c Cell<ChromaticSegment<C>>,
    segment: ChromaticSegment<C>,
    /// The points of the batch being looked up: a copy, so that the lookup reads the
    /// adapter's memory and not the walk's batch (a reference into the batch, handed to the
    /// medium's out-of-line fallback, would keep every field of every batch out of
    /// registers: about 10 instructions per tentative collision, callgrind).
    points: Points4,
    visitor: &'v mut V,
}

impl<C, M, V> TrackVisitor for Lookup<'_, '_, '_, M, C, V>
where
    C: Channels,
    M: ChromaticMedium<C> + ?Sized,
    V: ChromaticVisitor<C>,
{
    /// The batch stays in registers (see the trait's constant).
    const STOP_LANE_IN_REGISTERS: bool = true;

    #[inline(always)]
    fn enter(&mut self, _segment: &MajorantSegment) -> SegmentAction {
        self.segment = self.current.get();
        self.visitor.enter(&self.segment)
    }

    #[inline(always)]
    fn collide<R: Rng + ?Sized>(
        &mut self,
        collision: &TentativeCollision<'_>,
        rng: &mut R,
    ) -> Step {
        // (The world point itself where the lookup frame is the world: the same point.)
        let q = if M::LOOKS_UP_IN_WORLD {
            collision.point
        } else {
            collision.line.at(collision.t)
        };
        let coefficients = self.medium.lookup(q);
        crate::checks::check_majorant(coefficients.mu_t().max_channel(), collision.segment);
        self.visitor.collide(
            &ChromaticCollision {
                t: collision.t,
                point: collision.point,
                coefficients,
                segment: &self.segment,
                rate: collision.rate,
                u: collision.u,
            },
            rng,
        )
    }

    #[inline(always)]
    fn collide_batch<R: Rng + ?Sized>(
        &mut self,
        batch: &CollisionBatch<'_>,
        rng: &mut R,
    ) -> Option<usize> {
        self.points = batch.points;
        let coefficients = if M::LOOKS_UP_IN_WORLD {
            self.medium.lookup_x4(&self.points, batch.lanes)
        } else {
            let q = batch.line.points4(Vec4::from_array(batch.t));
            self.medium.lookup_x4(&q, batch.lanes)
        };
        for k in 0..batch.lanes {
            crate::checks::check_majorant(coefficients.lane(k).mu_t().max_channel(), batch.segment);
        }
        self.visitor.collide_batch(
            &ChromaticBatch {
                t: &batch.t,
                points: &self.points,
                coefficients,
                u: &batch.u,
                lanes: batch.lanes,
                segment: &self.segment,
                rate: batch.rate,
            },
            rng,
        )
    }
}
