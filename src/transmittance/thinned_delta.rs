//! Delta tracking over the coarsest majorant piece, its tentative collisions thinned by the
//! medium's point majorants before any lookup.

use crate::Ray;
use crate::distance::FreeFlight;
use crate::medium::{Coarseness, Coefficients, LookupLine, MajorantSegment, Medium};
use crate::random::exponential_and_uniform;
use glam::{Vec3, Vec4};
use rand::Rng;

/// How a thinned delta walk ended.
#[derive(Clone, Copy, Debug)]
pub(crate) enum ThinnedEnd {
    /// Past the ray's last piece (or `t_max`): no real collision.
    Escaped,
    /// At the stop the caller asked for ([`Thinning::t_stop`]) with no residual collision
    /// before it.
    Stopped { t: f32 },
    /// The first real (residual) collision: its distance, point and coefficients.
    Collided {
        t: f32,
        point: Vec3,
        coefficients: Coefficients,
    },
}

impl ThinnedEnd {
    /// The free flight of delta tracking (weight `1`): the collision, or an escape (a stop
    /// is one: delta tracking asks for none).
    #[inline]
    pub(crate) fn flight(self) -> FreeFlight {
        match self {
            ThinnedEnd::Collided {
                t,
                point,
                coefficients,
            } => FreeFlight::Collision {
                t,
                point,
                coefficients,
                weight: 1.0,
            },
            _ => FreeFlight::Escape { weight: 1.0 },
        }
    }
}

/// What a tracker thins on the coarsest piece: the residual `mu_t - mu_c` above a control
/// `mu_c` (`0` for delta tracking; at most the piece's minorant, so that the residual is
/// `>= 0`), tracked at rate `mu_bar - mu_c`, up to `t_stop` (infinite: the piece's end).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Thinning {
    pub(crate) mu_c: f32,
    pub(crate) t_stop: f32,
}

impl Thinning {
    /// Delta tracking: no control, no stop.
    pub(crate) const DELTA: Thinning = Thinning {
        mu_c: 0.0,
        t_stop: f32::INFINITY,
    };
}

/// [`thinned_walk`] for delta tracking.
#[inline]
pub(crate) fn thinned_delta<M: Medium + ?Sized, R: Rng + ?Sized>(
    medium: &M,
    ray: &Ray,
    t_max: f32,
    rng: &mut R,
) -> Option<ThinnedEnd> {
    thinned_walk(medium, ray, t_max, rng, |_| Some(Thinning::DELTA))
}

/// Delta tracking under the ray's coarsest piece (a majorant grid's pyramid root: one bound
/// `mu_bar` over the clipped ray), on a medium that keeps point majorants
/// ([`Medium::has_point_majorants`]): each tentative collision at rate `mu_bar` draws its free
/// path and `u`; where `u mu_bar >= point_majorant(x)` (which is `>= mu_t(x)`) it is null
/// without a lookup, and elsewhere the lookup decides, real if `u mu_bar < mu_t(x)`. With a
/// control ([`Thinning`], decomposition tracking's residual) the same with `mu_t - mu_c`
/// against `mu_bar - mu_c`.
///
/// Every decision is delta tracking's under `mu_bar`, draw for draw (the estimate of the same
/// walk under a one-cell majorant grid of that bound, bit for bit), while the lookups are
/// those whose `u` falls below the point majorant's share, `Int point_majorant dt` in
/// expectation along the walk: as few as a walk over the fine cells makes, without a step per
/// cell or a piece per node (the thinning construction of a Poisson process of rate
/// `point_majorant` from one of rate `mu_bar`: Lewis, Shedler 1979). A null tentative
/// collision costs a draw and a cell fetch instead of a lookup; where `mu_bar` is far above
/// most cells' bounds (much empty space under one dense spot) the draws outnumber what a
/// walk over pieces would take, and the piece walk is faster.
///
/// `spec` gives the control and the stop on the coarsest piece (`None`: do not thin). `None`
/// where it does not apply: no point majorants, no single coarsest piece, a piece the walk
/// treats apart (`crate::track::is_rare`: far, or past the budget), a control above the
/// piece's minorant, or no residual.
#[inline]
pub(crate) fn thinned_walk<M: Medium + ?Sized, R: Rng + ?Sized>(
    medium: &M,
    ray: &Ray,
    t_max: f32,
    rng: &mut R,
    spec: impl FnOnce(&MajorantSegment) -> Option<Thinning>,
) -> Option<ThinnedEnd> {
    if !medium.has_point_majorants() || !crate::ray::valid_t_max(t_max) {
        return None;
    }
    let Some(root) = medium.single_majorant_with(ray, 0.0, t_max, Coarseness::COARSEST)? else {
        return Some(ThinnedEnd::Escaped);
    };
    if !(root.majorant > 0.0 && root.majorant < f32::INFINITY) || crate::track::is_rare(&root, true)
    {
        return None;
    }
    let Thinning { mu_c, t_stop } = spec(&root)?;
    // The walk's residual rate `max(mu_bar - mu_c, mu_c - mu_min)`, here `mu_bar - mu_c`.
    let rate = root.residual_majorant(mu_c);
    if !(mu_c >= 0.0 && mu_c <= root.minorant && rate > 0.0) {
        return None;
    }
    // Where the walk would end the piece: at the stop, kept inside the piece.
    let (t_end, stops) = if t_stop < f32::INFINITY {
        (t_stop.min(root.t_max).max(root.t_min), true)
    } else {
        (root.t_max, false)
    };
    let piece = ThinnedPiece {
        t_min: root.t_min,
        t_end,
        rate,
        mu_c,
    };
    let line = medium.lookup_line(LookupLine::of(ray));
    let end = if M::VECTORISED_LOOKUP {
        piece.walk_in_batches(medium, ray, &line, rng)
    } else {
        piece.walk_singly(medium, ray, &line, rng)
    };
    Some(match end {
        ThinnedEnd::Escaped if stops => ThinnedEnd::Stopped { t: t_end },
        end => end,
    })
}

/// The coarsest piece as [`thinned_walk`] walks it: from `t_min` to `t_end`, the residual
/// above `mu_c` at rate `rate`.
#[derive(Clone, Copy)]
struct ThinnedPiece {
    t_min: f32,
    t_end: f32,
    rate: f32,
    mu_c: f32,
}

impl ThinnedPiece {
    /// [`thinned_walk`]'s walk one tentative collision at a time (media without
    /// [`Medium::VECTORISED_LOOKUP`], among them the exact counters): `Escaped` past `t_end`.
    #[inline(always)]
    fn walk_singly<M: Medium + ?Sized, R: Rng + ?Sized>(
        self,
        medium: &M,
        ray: &Ray,
        line: &LookupLine,
        rng: &mut R,
    ) -> ThinnedEnd {
        let ThinnedPiece {
            t_min,
            t_end,
            rate,
            mu_c,
        } = self;
        let inv_rate = rate.recip();
        let mut t = t_min;
        loop {
            // The same sums, in the same order, as the walk's (`t += x / rate`).
            let (free_path, u) = exponential_and_uniform(rng);
            t += free_path * inv_rate;
            if t >= t_end {
                return ThinnedEnd::Escaped;
            }
            let q = line.at(t);
            let threshold = u * rate;
            let bound = medium.lookup_point_majorant(q);
            if threshold >= bound - mu_c {
                continue; // null whatever mu_t(x) <= bound is
            }
            let coefficients = medium.lookup(q);
            crate::checks::check_point_majorant(coefficients.mu_t(), bound);
            if threshold < coefficients.mu_t() - mu_c {
                return ThinnedEnd::Collided {
                    t,
                    point: ray.at(t),
                    coefficients,
                };
            }
        }
    }

    /// [`thinned_walk`]'s walk four tentative collisions at a time, for media with
    /// [`Medium::VECTORISED_LOOKUP`]: the four draws, points and cell bounds on lanes, and the
    /// lookup of the four (one [`Medium::lookup_x4`], on the lookup line) only where a lane's `u mu_bar` falls
    /// below its bound; the first real lane ends the walk. The same decisions as the scalar loop
    /// (and as delta tracking under `mu_bar`), lane by lane in order.
    #[inline(always)]
    fn walk_in_batches<M: Medium + ?Sized, R: Rng + ?Sized>(
        self,
        medium: &M,
        ray: &Ray,
        line: &LookupLine,
        rng: &mut R,
    ) -> ThinnedEnd {
        let ThinnedPiece {
            t_min,
            t_end,
            rate,
            mu_c,
        } = self;
        let inv_rate = rate.recip();
        let mut t = t_min;
        loop {
            let mut ts = [0.0; 4];
            let mut us = [0.0; 4];
            for k in 0..4 {
                let (free_path, u) = exponential_and_uniform(rng);
                t += free_path * inv_rate;
                ts[k] = t;
                us[k] = u;
            }
            let tv = Vec4::from_array(ts);
            // The distances do not decrease: the lanes inside the piece are a prefix.
            let lanes = tv.cmplt(Vec4::splat(t_end)).bitmask().trailing_ones() as usize;
            let points = line.points4(tv);
            let threshold = Vec4::from_array(us) * rate;
            let bounds = medium.lookup_point_majorants_x4(&points);
            let residual_bounds = bounds - Vec4::splat(mu_c);
            let used = (1u32 << lanes) - 1;
            if threshold.cmplt(residual_bounds).bitmask() & used != 0 {
                let c = medium.lookup_x4(&points, lanes);
                for k in 0..lanes {
                    crate::checks::check_point_majorant(c.lane(k).mu_t(), bounds.to_array()[k]);
                }
                let real = threshold.cmplt(c.mu_t() - Vec4::splat(mu_c)).bitmask() & used;
                if real != 0 {
                    let k = real.trailing_zeros() as usize;
                    return ThinnedEnd::Collided {
                        t: ts[k],
                        point: ray.at(ts[k]),
                        coefficients: c.lane(k),
                    };
                }
            }
            if lanes < 4 {
                return ThinnedEnd::Escaped;
            }
        }
    }
}
