//! THE null-collision walk: the one loop in the crate that steps through majorant pieces.
//!
//! Along each [`MajorantSegment`] the walk draws tentative collisions as a Poisson process of
//! rate `rate` (usually the piece's majorant): free paths `s = x / rate`, `x` a standard
//! exponential drawn by the ziggurat method ([`exponential_and_uniform`]), restarted at every
//! piece boundary (the exponential is memoryless, so a restart changes nothing in
//! distribution). Each free path is drawn one step ahead, before the lookup it leads to is
//! made, so that the generator, the logarithm and the lookup overlap in the processor. At each tentative collision it looks the coefficients up and hands them to
//! a [`TrackVisitor`], which decides whether the walk goes on. Delta, ratio, residual ratio
//! and the other trackers are small visitors; none re-implements the stepping.
//!
//! Termination: a piece with rate `0` is skipped without drawing anything; on an infinite
//! piece (allowed only where `mu_t` is constant) the visitor must be able to stop, which the
//! crate's visitors do (a ratio factor `1 - mu_t / rate` of `0`, or a real collision).

use crate::Ray;
use crate::medium::{Coefficients, MajorantSegment, Medium};
use crate::random::exponential_and_uniform;
use glam::Vec3;
use rand::Rng;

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
    /// The point `x(t)`.
    pub point: Vec3,
    /// The coefficients looked up at `point`.
    pub coefficients: Coefficients,
    /// The piece the collision lies on.
    pub segment: &'s MajorantSegment,
    /// The rate the collision was drawn with.
    pub rate: f32,
    /// A uniform variate in `[0, 1)`, independent of this collision's distance and of every
    /// earlier decision, for the visitor's own decision at it (delta tracking's acceptance):
    /// the walk draws it with the free path, from the same generator word
    /// ([`exponential_and_uniform`]), so a visitor that needs one number needs no call into
    /// the generator. A visitor that needs more draws them from its `rng`.
    pub u: f32,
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
}

/// The decisions of one tracker, made at piece starts and at tentative collisions.
pub trait TrackVisitor {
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
}

/// Walk `ray` over `[0, t_max]` through `medium`'s majorant pieces, driving `visitor`.
#[inline]
pub fn walk<M, R, V>(medium: &M, ray: &Ray, t_max: f32, rng: &mut R, visitor: &mut V) -> WalkEnd
where
    M: Medium + ?Sized,
    R: Rng + ?Sized,
    V: TrackVisitor,
{
    debug_assert!(t_max >= 0.0, "t_max must be >= 0, got {t_max}");
    for segment in medium.majorants(ray, 0.0, t_max) {
        let (action, end) = match visitor.enter(&segment) {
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
                return WalkEnd::Stopped { t: segment.t_min };
            }
            SegmentAction::Sample { .. }
            | SegmentAction::SampleUntil { .. }
            | SegmentAction::Skip => match end {
                Some(t) => return WalkEnd::Stopped { t },
                None => continue,
            },
            SegmentAction::Stop => return WalkEnd::Stopped { t: segment.t_min },
        };
        let inv_rate = rate.recip();
        let t_end = end.unwrap_or(segment.t_max);
        let mut t = segment.t_min;
        let (mut free_path, mut next_u) = exponential_and_uniform(rng);
        loop {
            t += free_path * inv_rate;
            if t >= t_end {
                break;
            }
            let u = next_u;
            // Draw the next free path now, before the lookup: it does not depend on the
            // lookup or the visitor, and drawn here its latency overlaps theirs (one draw is
            // left unused when the visitor stops the walk).
            (free_path, next_u) = exponential_and_uniform(rng);
            let point = ray.at(t);
            let coefficients = medium.coefficients(point);
            crate::checks::check_majorant(coefficients.mu_t(), &segment);
            let collision = TentativeCollision {
                t,
                point,
                coefficients,
                segment: &segment,
                rate,
                u,
            };
            if visitor.collide(&collision, rng) == Step::Stop {
                return WalkEnd::Stopped { t };
            }
        }
        if let Some(t) = end {
            return WalkEnd::Stopped { t };
        }
    }
    WalkEnd::Escaped
}
