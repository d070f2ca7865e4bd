//! Chromatic free-flight sampling: one distance for every channel, per-channel weights.

use super::lanes::{each_lane, lane_of};
use super::walk::{ChromaticBatch, ChromaticCollision, ChromaticVisitor, walk_chromatic};
use super::{Channels, ChromaticCoefficients, ChromaticLanes, ChromaticMedium, ChromaticSegment};
use crate::Ray;
use crate::track::{SegmentAction, Step, WalkEnd};
use glam::{Vec3, Vec4};
use rand::Rng;

/// The outcome of a chromatic free-flight sample: one distance, one weight per channel.
///
/// The weights make the one-sample estimate of every channel unbiased, as
/// [`crate::distance::FreeFlight`]'s do per grey channel:
///
/// ```text
/// L_c ~ w_c [ (mu_a_c / mu_t_c) Le_c + (mu_s_c / mu_t_c) Ls_c ](y)   on a collision,
/// L_c ~ w_c Lo_c                                                     on an escape.
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ChromaticFreeFlight<C> {
    /// A real collision at distance `t`.
    Collision {
        /// Distance along the ray.
        t: f32,
        /// The point `x(t)`.
        point: Vec3,
        /// The coefficients at `point` (the sampler's lookup).
        coefficients: ChromaticCoefficients<C>,
        /// Weights `w_c`.
        weight: C,
    },
    /// No real collision before `t_max`.
    Escape {
        /// Weights `w_c`.
        weight: C,
    },
}

impl<C: Channels> ChromaticFreeFlight<C> {
    /// The weights of either outcome.
    #[inline]
    pub fn weight(&self) -> C {
        match *self {
            ChromaticFreeFlight::Collision { weight, .. }
            | ChromaticFreeFlight::Escape { weight } => weight,
        }
    }

    /// Whether the flight escaped.
    #[inline]
    pub fn escaped(&self) -> bool {
        matches!(self, ChromaticFreeFlight::Escape { .. })
    }
}

/// A sampler of one free-flight distance for every channel (the chromatic
/// [`crate::distance::DistanceSampler`], with its conventions: an invalid `t_max` is an
/// escape of weight `1`, work beyond the budget an escape of weight `0`).
pub trait ChromaticDistanceSampler<C: Channels, M: ChromaticMedium<C> + ?Sized> {
    /// Sample the next real collision before `t_max`, or an escape.
    fn sample<R: Rng + ?Sized>(
        &self,
        medium: &M,
        ray: &Ray,
        t_max: f32,
        rng: &mut R,
    ) -> ChromaticFreeFlight<C>;

    /// As [`ChromaticDistanceSampler::sample`], for a flight of a path whose throughput so
    /// far is `history` (the weights returned are this flight's, to multiply into it). A
    /// sampler whose probabilities depend on the path's history (spectral tracking with
    /// [`SpectralProbabilities::HistoryAwareAverage`], Kutz et al. 2017) uses it; the default
    /// ignores it.
    #[inline]
    fn sample_with_history<R: Rng + ?Sized>(
        &self,
        medium: &M,
        ray: &Ray,
        t_max: f32,
        history: C,
        rng: &mut R,
    ) -> ChromaticFreeFlight<C> {
        let _ = history;
        self.sample(medium, ray, t_max, rng)
    }
}

/// How spectral tracking turns the per-channel coefficients into one event probability.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum SpectralProbabilities {
    /// History-free maximum (Kutz et al. 2017, Sec. 5.1):
    /// `P_r ~ max_c mu_t_c`, `P_n ~ max_c |mu_n_c|`.
    Max,
    /// History-aware average (Kutz et al. 2017, Sec. 5.2): `P_r ~ mean_c |w_c mu_t_c|`,
    /// `P_n ~ mean_c |w_c mu_n_c|`, with `w` the path's weights so far: channels the path has
    /// already lost stop steering it. The default.
    #[default]
    HistoryAwareAverage,
}

/// Spectral tracking (Kutz, Habel, Li, Novak 2017): delta tracking at one rate `mu_bar`
/// bounding every channel, where each tentative collision is real with a probability `P_r`
/// built from all channels ([`SpectralProbabilities`]) and the weights correct each channel:
///
/// ```text
/// real (prob. P_r):      w_c <- w_c mu_t_c / (mu_bar P_r)       and stop,
/// null (prob. 1 - P_r):  w_c <- w_c mu_n_c / (mu_bar (1 - P_r)),  mu_n_c = mu_bar - mu_t_c
/// ```
///
/// Unbiased in every channel for any `P_r` that is positive wherever some channel's
/// `mu_t_c w_c` is (both schemes are). Weights are finite and non-negative when the pieces
/// bound every channel; they are not bounded by `1` (the price of one distance for all
/// channels: a channel far thinner than the one that steers gets weights above `1` on
/// escapes). Cost: one lookup of every channel per tentative collision, `Int mu_bar dt` at
/// most. Where it fails: channels that differ by orders of magnitude under
/// [`SpectralProbabilities::Max`] (the thin channel's weights swing, up to
/// `mu_n / (mu_bar P_n)` per null collision); the history-aware average damps that.
///
/// ```
/// use glam::Vec3;
/// use volumetrics::colour::{ChromaticDistanceSampler, ChromaticScale, Rgb, SpectralTracking, Tinted};
/// use volumetrics::medium::Homogeneous;
/// use volumetrics::{Aabb, Ray};
///
/// let scale = ChromaticScale::new(Rgb::ZERO, Rgb::new(0.1, 1.0, 10.0)).unwrap();
/// let medium = Tinted::new(Homogeneous::bounded(0.0, 1.0, Aabb::UNIT).unwrap(), scale).unwrap();
/// let ray = Ray::new(Vec3::new(0.5, 0.5, -1.0), Vec3::Z).unwrap();
/// let mut rng = rand_pcg::Pcg64Mcg::new(5);
/// let n = 40_000;
/// let escaped = (0..n)
///     .map(|_| SpectralTracking::default().sample(&medium, &ray, 3.0, &mut rng))
///     .filter(|f| f.escaped())
///     .fold(Rgb::ZERO, |a, f| a + f.weight()) / n as f32;
/// let exact = Rgb::new((-0.1f32).exp(), (-1.0f32).exp(), (-10.0f32).exp());
/// assert!((escaped - exact).abs().max_element() < 0.03);
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SpectralTracking {
    /// The event probabilities.
    pub probabilities: SpectralProbabilities,
}

impl SpectralTracking {
    /// Spectral tracking with the given event probabilities.
    pub fn new(probabilities: SpectralProbabilities) -> Self {
        Self { probabilities }
    }
}

/// The end a chromatic free-flight visitor records.
#[derive(Clone, Copy, Debug)]
enum Outcome<C> {
    Walking,
    /// A real collision (its point is `ray.at(t)`: the lookup's point, bit for bit, except on a walk re-based far along the ray).
    Hit {
        coefficients: ChromaticCoefficients<C>,
        weight: C,
    },
    /// Escaped in closed form (an infinite piece the visitor resolved on entry).
    Escaped,
}

/// `1` where the channel's majorant is `0` and `0` elsewhere: the transmittance of each
/// channel across an infinite piece constant in every channel.
#[inline]
fn across_infinite<C: Channels>(segment: &ChromaticSegment<C>) -> C {
    C::from_fn(|i| {
        if segment.majorant.channel(i) > 0.0 {
            0.0
        } else {
            1.0
        }
    })
}

struct SpectralVisitor<C> {
    /// The weights are `scale * weight`: the per-channel part carries the null factors
    /// `mu_n_c / mu_bar` (no division, so the history-aware probabilities, which depend only
    /// on the ratios between channels, wait on two multiplications per collision, not on a
    /// division), the scalar part the `1 / P_n` (off that dependency chain), kept as four
    /// partial products, one per lane of a batch (a batch multiplies its null lanes' factors
    /// in lane-wise; single collisions multiply into lane 0), multiplied together only where
    /// the weights are read ([`SpectralVisitor::scale`]).
    weight: C,
    scales: Vec4,
    inv_rate: f32,
    /// The path's throughput before this flight (the history-aware probabilities weigh the
    /// channels by `history * weight`; `1` for a lone flight).
    history: C,
    /// Whether `history` is `1` in every channel.
    unit_history: bool,
    probabilities: SpectralProbabilities,
    outcome: Outcome<C>,
    /// A uniform for the split on an infinite piece (at most one per walk, the last); drawn
    /// only for an infinite `t_max` (the pieces lie inside `[0, t_max]`), NaN otherwise.
    u_split: f32,
    /// Whether the piece being walked is infinite (set on entering it).
    infinite_piece: bool,
}

impl<C: Channels> ChromaticVisitor<C> for SpectralVisitor<C> {
    #[inline(always)]
    fn enter(&mut self, segment: &ChromaticSegment<C>) -> SegmentAction {
        let rate = segment.majorant_max();
        if rate.is_nan() || rate <= 0.0 {
            return SegmentAction::Skip;
        }
        self.infinite_piece = segment.t_max == f32::INFINITY;
        if self.infinite_piece {
            // An infinite piece, constant in every channel: a channel with mu_c = 0 crosses it
            // (T = 1), the others collide on it for sure (T = 0). One sample of that split:
            // escape with probability q, the zero channels' share of |w|, weights
            // w_c 1[mu_c = 0] / q; else track only the others, weights w_c 1[mu_c > 0] / (1 - q)
            // (which keeps P_r above zero, so the walk ends).
            debug_assert!(
                !self.u_split.is_nan(),
                "an infinite piece on a walk of finite t_max: the medium's pieces must lie in [0, t_max]"
            );
            let across = across_infinite(segment);
            let h = self.weight * self.history;
            let total = h.abs_channels().sum_channels();
            let zero = (h * across).abs_channels().sum_channels();
            if zero > 0.0 && total > 0.0 {
                let q = zero / total;
                if self.u_split < q {
                    self.weight = self.weight * across;
                    self.scales.x *= q.recip();
                    self.outcome = Outcome::Escaped;
                    return SegmentAction::Stop;
                }
                self.weight = self.weight * (C::splat_channels(1.0) - across);
                self.scales.x *= (1.0 - q).recip();
            }
        }
        self.inv_rate = rate.recip();
        SegmentAction::Sample { rate }
    }

    #[inline(always)]
    fn collide<R: Rng + ?Sized>(&mut self, c: &ChromaticCollision<'_, C>, _rng: &mut R) -> Step {
        let mu_t = c.coefficients.mu_t();
        let mu_n = C::splat_channels(c.rate) - mu_t;
        let (pr, pn) = match self.probabilities {
            SpectralProbabilities::Max => (mu_t.max_channel(), mu_n.abs_channels().max_channel()),
            SpectralProbabilities::HistoryAwareAverage => {
                let h = self.weight * self.history;
                (
                    (h * mu_t).abs_channels().sum_channels(),
                    (h * mu_n).abs_channels().sum_channels(),
                )
            }
        };
        self.decide(pr, pn, c.u, c.rate, mu_n, &c.coefficients, c.segment)
    }

    /// Four collisions at once. Their event probabilities do not depend on the earlier
    /// lanes' events, only on the weights, and those only through null events: the four
    /// `P_r`, `P_n` are formed on lanes (the maxima from the medium's channel-major
    /// extinction, [`ChromaticLanes::mu_t_of_channel`]; the history-aware sums from the
    /// weights before each lane, were every earlier lane null, a prefix product off the
    /// decision chain, by one transpose and lane-wise sums: no horizontal sum per collision),
    /// and the four decisions are one bitmask. The first lane that stops is then decided by
    /// the scalar path's own code with those probabilities; the lanes before it were null,
    /// each weighted by its `mu_n_c / (mu_bar P_n)`: the estimator of
    /// [`ChromaticVisitor::collide`], lane by lane.
    #[inline(always)]
    fn collide_batch<R: Rng + ?Sized, L: ChromaticLanes<C>>(
        &mut self,
        b: &ChromaticBatch<'_, C, L>,
        _rng: &mut R,
    ) -> Option<usize> {
        let rate = C::splat_channels(b.rate);
        match self.probabilities {
            SpectralProbabilities::Max => {
                let rate4 = Vec4::splat(b.rate);
                let mut pr = b.coefficients.mu_t_of_channel(0);
                let mut pn = (rate4 - pr).abs();
                for c in 1..C::COUNT {
                    let mu_t = b.coefficients.mu_t_of_channel(c);
                    pr = pr.max(mu_t);
                    pn = pn.max((rate4 - mu_t).abs());
                }
                let (first, nulls) = self.null_lanes(b, pr, pn);
                each_lane(nulls, |k| {
                    let mu_n = rate - b.coefficients.lane(k).mu_t();
                    self.weight = self.weight * (mu_n * self.inv_rate);
                });
                self.stop_lane(b, first, pr, pn)
            }
            SpectralProbabilities::HistoryAwareAverage => {
                let mu_t: [C; 4] = std::array::from_fn(|k| b.coefficients.lane(k).mu_t());
                let mu_n = mu_t.map(|m| rate - m);
                // w[k]: the per-channel weights before lane k if lanes 0..k were null. The
                // null factors `mu_n / mu_bar` are formed first, independently, so that the
                // chain from one lane's weights to the next is one product, not two (the
                // next batch's probabilities wait on it).
                let factors = mu_n.map(|m| m * self.inv_rate);
                let mut w = [self.weight; 5];
                for k in 0..4 {
                    w[k + 1] = w[k] * factors[k];
                }
                // A lone flight's history is 1: its products (exact) are left out.
                let h: [C; 4] = if self.unit_history {
                    [w[0], w[1], w[2], w[3]]
                } else {
                    std::array::from_fn(|k| w[k] * self.history)
                };
                let pr = C::sums_of_four(&std::array::from_fn(|k| (h[k] * mu_t[k]).abs_channels()));
                let pn = C::sums_of_four(&std::array::from_fn(|k| (h[k] * mu_n[k]).abs_channels()));
                let (first, nulls) = self.null_lanes(b, pr, pn);
                // Indexed (the five weights stored, one loaded back): a `match` on the count
                // of null lanes, a random number, mispredicts (seventh session, interleaved:
                // 1.69x to 1.76x grey delta's time per collision with the index, 1.82x to
                // 1.88x with the `match` in six runs of seven, and 1.1 fewer instructions per
                // collision).
                self.weight = w[nulls.min(4)];
                self.stop_lane(b, first, pr, pn)
            }
        }
    }
}

impl<C: Channels> SpectralVisitor<C> {
    /// The scalar part of the weights: the product of the partial products.
    #[inline(always)]
    fn scale(&self) -> f32 {
        let s = self.scales;
        (s.x * s.y) * (s.z * s.w)
    }

    /// The first lane of a batch where the scalar path stops (no weight left,
    /// `!(total > 0)`; real, `u total < pr` or `pn <= 0`; nothing left to collide with on an infinite
    /// piece, `pr = 0`), or `4`, and the number of null lanes before it; the null lanes'
    /// `1 / P_n = total / pn` multiplied into the scalar part of the weights.
    #[inline(always)]
    fn null_lanes<L>(
        &mut self,
        b: &ChromaticBatch<'_, C, L>,
        pr: Vec4,
        pn: Vec4,
    ) -> (usize, usize) {
        let total = pr + pn;
        let mut stop = (!total.cmpgt(Vec4::ZERO)
            | (Vec4::from_array(*b.u) * total).cmplt(pr)
            | pn.cmple(Vec4::ZERO))
        .bitmask();
        if self.infinite_piece {
            stop |= pr.cmpeq(Vec4::ZERO).bitmask();
        }
        let first = (stop & ((1 << b.lanes) - 1)).trailing_zeros() as usize;
        let nulls = first.min(b.lanes);
        let null_lane = Vec4::new(0.0, 1.0, 2.0, 3.0).cmplt(Vec4::splat(nulls as f32));
        self.scales *= Vec4::select(null_lane, total / pn, Vec4::ONE);
        (first, nulls)
    }

    /// The scalar path's decision at lane `first` (which stops), if it is a lane.
    #[inline(always)]
    fn stop_lane<L: ChromaticLanes<C>>(
        &mut self,
        b: &ChromaticBatch<'_, C, L>,
        first: usize,
        pr: Vec4,
        pn: Vec4,
    ) -> Option<usize> {
        (first < b.lanes).then(|| {
            let c = b.coefficients.lane(first);
            let mu_n = C::splat_channels(b.rate) - c.mu_t();
            let (pr, pn) = (lane_of(pr, first), lane_of(pn, first));
            let u = lane_of(Vec4::from_array(*b.u), first);
            let step = self.decide(pr, pn, u, b.rate, mu_n, &c, b.segment);
            debug_assert_eq!(step, Step::Stop);
            first
        })
    }

    /// The event of one tentative collision with unnormalised probabilities `pr` (real) and
    /// `pn` (null), and the weights' update.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn decide(
        &mut self,
        pr: f32,
        pn: f32,
        u: f32,
        rate: f32,
        mu_n: C,
        coefficients: &ChromaticCoefficients<C>,
        segment: &ChromaticSegment<C>,
    ) -> Step {
        let total = pr + pn;
        if total.is_nan() || total <= 0.0 {
            // Every weight is zero: nothing left to estimate.
            self.weight = C::default();
            self.outcome = Outcome::Escaped;
            return Step::Stop;
        }
        // Real with probability P_r = pr / total: `u total < pr`, no division before the
        // branch; the weight update divides once, `mu_bar P = mu_bar p / total`. With
        // `P_n = 0` the event is real whatever `u`: a subnormal `pr` can make `u total`
        // round up to `pr`, and the null branch would divide by `pn = 0`.
        if u * total < pr || pn <= 0.0 {
            self.outcome = Outcome::Hit {
                coefficients: *coefficients,
                weight: self.weight * coefficients.mu_t() * (self.scale() * total / (rate * pr)),
            };
            return Step::Stop;
        }
        if pr == 0.0 && segment.t_max == f32::INFINITY {
            // The channels still weighted have mu_t = 0 on this infinite constant piece: they
            // cross it (T = 1), the others have weight 0.
            self.weight = self.weight * across_infinite(segment);
            self.outcome = Outcome::Escaped;
            return Step::Stop;
        }
        // w_c <- w_c mu_n_c / (mu_bar P_n), P_n = pn / total, as (w mu_n / mu_bar) (total / pn).
        self.weight = self.weight * (mu_n * self.inv_rate);
        self.scales.x *= total / pn;
        Step::Continue
    }
}

/// The free flight of a visitor's walk.
#[inline]
fn flight<C: Channels>(
    ray: &Ray,
    end: WalkEnd,
    outcome: Outcome<C>,
    weight: C,
) -> ChromaticFreeFlight<C> {
    match (end, outcome) {
        (
            WalkEnd::Stopped { t },
            Outcome::Hit {
                coefficients,
                weight,
            },
        ) => ChromaticFreeFlight::Collision {
            t,
            point: ray.at(t),
            coefficients,
            weight,
        },
        (WalkEnd::Exhausted { .. }, _) => ChromaticFreeFlight::Escape {
            weight: C::default(),
        },
        _ => ChromaticFreeFlight::Escape { weight },
    }
}

impl<C: Channels, M: ChromaticMedium<C> + ?Sized> ChromaticDistanceSampler<C, M>
    for SpectralTracking
{
    #[inline]
    fn sample<R: Rng + ?Sized>(
        &self,
        medium: &M,
        ray: &Ray,
        t_max: f32,
        rng: &mut R,
    ) -> ChromaticFreeFlight<C> {
        self.sample_with_history(medium, ray, t_max, C::splat_channels(1.0), rng)
    }

    /// The history-aware probabilities weigh the channels by the path's throughput so far
    /// times this flight's weights (Kutz et al. 2017's history is the whole path's). A
    /// renderer chaining flights along a path should pass its throughput: per-flight weights
    /// that restart at `1` steer every flight by the coefficients alone, and their products
    /// over many bounces are heavy-tailed (`tests/colour.rs`, the furnace).
    /// [`SpectralProbabilities::Max`] ignores `history`.
    #[inline]
    fn sample_with_history<R: Rng + ?Sized>(
        &self,
        medium: &M,
        ray: &Ray,
        t_max: f32,
        history: C,
        rng: &mut R,
    ) -> ChromaticFreeFlight<C> {
        let mut v = SpectralVisitor {
            weight: C::splat_channels(1.0),
            scales: Vec4::ONE,
            inv_rate: 0.0,
            history,
            unit_history: history == C::splat_channels(1.0),
            probabilities: self.probabilities,
            outcome: Outcome::Walking,
            // Pieces lie inside [0, t_max]: only an infinite t_max can bring an infinite
            // piece, the one place the split is made (no draw per flight otherwise).
            u_split: if t_max == f32::INFINITY {
                crate::random::uniform(rng)
            } else {
                f32::NAN
            },
            infinite_piece: false,
        };
        let end = walk_chromatic(medium, ray, t_max, rng, &mut v);
        flight(ray, end, v.outcome, v.weight * v.scale())
    }
}

/// Hero-channel delta tracking with spectral MIS over the channels (Miller, Georgiev, Jarosz
/// 2019: the null-scattering path integral; the one-sample balance heuristic of Veach 1997).
///
/// A hero channel `h` is drawn uniformly; the walk (rate `mu_bar` bounding every channel)
/// makes each tentative collision real with channel `h`'s own probability `mu_t_h / mu_bar`.
/// Every channel `k`'s technique has a path pdf `p_k` that is a product of its own event
/// probabilities, and the path contribution of channel `c` is `f_c = p_c` (per unit of the
/// common `mu_bar` and `exp(-mu_bar s)` factors), so the balance-heuristic estimate is
///
/// ```text
/// w_c = f_c / ((1/N) sum_k p_k) = r_c / mean_k r_k,   r_k = p_k / p_h = prod_events mu_x_k / mu_x_h
/// ```
///
/// with `mu_x` the coefficient of each event (`mu_n` at a null collision, `mu_t` at the real
/// one): pbrt-v4's rescaled path probabilities `r_u` per wavelength. The code keeps the
/// `p_k` themselves up to a common factor (`prod mu_x_k / mu_bar`, scaled by `2^64` whenever
/// the hero's falls below `2^-28`), two multiplications per collision; since
/// `mean_k p_k >= p_h / N`, **every weight lies in `[0, N]`**, finite, with no division by
/// zero, whatever the channels (a zero channel, channels 10^4 apart, a hero thinner than all
/// others). Unbiased per channel
/// wherever some channel's pdf covers its contribution (always, under bounding pieces: the
/// channel's own technique does). Cost: as spectral tracking.
///
/// ```
/// use glam::Vec3;
/// use volumetrics::colour::{ChromaticDistanceSampler, ChromaticScale, HeroSpectralMis, Rgb, Tinted};
/// use volumetrics::medium::Homogeneous;
/// use volumetrics::{Aabb, Ray};
///
/// let scale = ChromaticScale::new(Rgb::ZERO, Rgb::new(0.0, 1.0, 10.0)).unwrap();
/// let medium = Tinted::new(Homogeneous::bounded(0.0, 1.0, Aabb::UNIT).unwrap(), scale).unwrap();
/// let ray = Ray::new(Vec3::new(0.5, 0.5, -1.0), Vec3::Z).unwrap();
/// let mut rng = rand_pcg::Pcg64Mcg::new(5);
/// for _ in 0..1000 {
///     let w = HeroSpectralMis.sample(&medium, &ray, 3.0, &mut rng).weight();
///     assert!(w.min_element() >= 0.0 && w.max_element() <= 3.0);
/// }
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct HeroSpectralMis;

struct HeroVisitor<C> {
    hero: usize,
    /// `p_k` up to a common factor: `prod_events mu_x_k / mu_bar`, times a power of two
    /// that keeps the hero's own `p_h` above `2^-28` at each check (the ratio `p_c / mean_k p_k` is
    /// invariant under the common factor, and the update is two multiplications, with no
    /// division and no horizontal maximum on the per-collision dependency chain).
    pdfs: C,
    /// The probabilities `c_k` with which the hero was chosen (`1/N` each for a lone
    /// flight; the path's throughput shares along a path).
    selection: C,
    /// `1 / c_k` (infinite where `c_k = 0`): the largest weight of each channel.
    bound: C,
    inv_rate: f32,
    outcome: Outcome<C>,
}

/// Below this the hero's `p_h` is scaled up by [`RESCALE`] (exact, a power of two). Checked
/// after each null collision, or once after a batch of up to four: the hero's null factor
/// `mu_n_h / mu_bar` is at least `2^-24` (a null event has `fl(u mu_bar) >= mu_t_h` with
/// `u <= 1 - 2^-24`, so `mu_n_h` is at least an ulp of `mu_bar`), so four of them take
/// `p_h >= 2^-28` no lower than `2^-125`, still a normal number; and `p_h < 2^36` after a
/// rescale keeps every `p_k` finite unless `p_k / p_h > 2^92`, a path the hero's technique
/// samples with probability below `2^-92`.
const RESCALE_BELOW: f32 = f32::from_bits(0x3180_0000); // 2^-28
const RESCALE: f32 = f32::from_bits(0x5F80_0000); // 2^64

impl<C: Channels> HeroVisitor<C> {
    /// Scale the `p_k` up while the hero's is below [`RESCALE_BELOW`] (at most twice).
    #[inline(always)]
    fn keep_in_range(&mut self) {
        let hero = 1 << self.hero;
        if self.pdfs.lanes_below(RESCALE_BELOW) & hero != 0 {
            self.pdfs = self.pdfs * RESCALE;
            if self.pdfs.lanes_below(RESCALE_BELOW) & hero != 0 {
                self.pdfs = self.pdfs * RESCALE;
            }
        }
    }

    /// The real event for the hero (`mu_t_h > 0`): `p_k *= mu_t_k / mu_bar`, and the weights.
    #[inline(always)]
    fn real(&mut self, coefficients: &ChromaticCoefficients<C>) {
        self.pdfs = self.pdfs * (coefficients.mu_t() * self.inv_rate);
        self.outcome = Outcome::Hit {
            coefficients: *coefficients,
            weight: self.weight(),
        };
    }

    /// `w_c = p_c / sum_k c_k p_k` (the balance heuristic with selection probabilities
    /// `c_k`; `p_c / mean_k p_k` for `c_k = 1/N`), at most `1 / c_c` (held there against the
    /// rounding of the sum, an ulp: `[0, N]` for a lone flight); `0` in the degenerate case
    /// of every `p_k` having underflowed, an event of probability below `2^-100`.
    #[inline(always)]
    fn weight(&self) -> C {
        let mixture = (self.pdfs * self.selection).sum_channels();
        if mixture > 0.0 {
            (self.pdfs * mixture.recip()).min_with(self.bound)
        } else {
            C::default()
        }
    }
}

impl<C: Channels> ChromaticVisitor<C> for HeroVisitor<C> {
    #[inline(always)]
    fn enter(&mut self, segment: &ChromaticSegment<C>) -> SegmentAction {
        let rate = segment.majorant_max();
        if rate.is_nan() || rate <= 0.0 {
            return SegmentAction::Skip;
        }
        if segment.t_max == f32::INFINITY && segment.majorant.channel(self.hero) == 0.0 {
            // The hero crosses the infinite constant piece for sure (p_h = 1); channel k does
            // with probability 1 if mu_k = 0, else 0: p_k *= T_k.
            self.pdfs = self.pdfs * across_infinite(segment);
            self.outcome = Outcome::Escaped;
            return SegmentAction::Stop;
        }
        self.inv_rate = rate.recip();
        SegmentAction::Sample { rate }
    }

    #[inline(always)]
    fn collide<R: Rng + ?Sized>(&mut self, c: &ChromaticCollision<'_, C>, _rng: &mut R) -> Step {
        let mu_t = c.coefficients.mu_t();
        if c.u * c.rate < mu_t.channel(self.hero) {
            self.real(&c.coefficients);
            return Step::Stop;
        }
        // Null for the hero: p_k *= mu_n_k / mu_bar.
        self.pdfs = self.pdfs * ((C::splat_channels(c.rate) - mu_t) * self.inv_rate);
        self.keep_in_range();
        Step::Continue
    }

    /// Up to four collisions: the hero's tests `u mu_bar < mu_t_h` on lanes, from the
    /// medium's channel-major extinction ([`ChromaticLanes::mu_t_of_channel`], bit for bit
    /// the scalar test's operands), then the null factors of the lanes before the first real
    /// one, in order, the real one's, and one range check ([`RESCALE_BELOW`]).
    #[inline(always)]
    fn collide_batch<R: Rng + ?Sized, L: ChromaticLanes<C>>(
        &mut self,
        b: &ChromaticBatch<'_, C, L>,
        _rng: &mut R,
    ) -> Option<usize> {
        let mu_t_h = b.coefficients.mu_t_of_channel(self.hero);
        let real = (Vec4::from_array(*b.u) * b.rate).cmplt(mu_t_h).bitmask();
        let first = (real & ((1 << b.lanes) - 1)).trailing_zeros() as usize;
        let rate = C::splat_channels(b.rate);
        each_lane(first.min(b.lanes), |k| {
            let mu_n = rate - b.coefficients.lane(k).mu_t();
            self.pdfs = self.pdfs * (mu_n * self.inv_rate);
        });
        if first < b.lanes {
            self.real(&b.coefficients.lane(first));
            return Some(first);
        }
        self.keep_in_range();
        None
    }
}

/// A uniform channel index.
#[inline]
fn uniform_channel<C: Channels, R: Rng + ?Sized>(rng: &mut R) -> usize {
    let u = crate::random::uniform(rng);
    ((u * C::COUNT as f32) as usize).min(C::COUNT - 1)
}

impl<C: Channels, M: ChromaticMedium<C> + ?Sized> ChromaticDistanceSampler<C, M>
    for HeroSpectralMis
{
    #[inline]
    fn sample<R: Rng + ?Sized>(
        &self,
        medium: &M,
        ray: &Ray,
        t_max: f32,
        rng: &mut R,
    ) -> ChromaticFreeFlight<C> {
        let n = C::COUNT as f32;
        let mut v = HeroVisitor {
            hero: uniform_channel::<C, R>(rng),
            pdfs: C::splat_channels(1.0),
            selection: C::splat_channels(n.recip()),
            bound: C::splat_channels(n),
            inv_rate: 0.0,
            outcome: Outcome::Walking,
        };
        let end = walk_chromatic(medium, ray, t_max, rng, &mut v);
        let weight = v.weight();
        flight(ray, end, v.outcome, weight)
    }

    /// Along a path: the hero drawn with probability `c_k = |beta_k| / sum_j |beta_j|`, the
    /// path throughput's shares (`history = beta`), and `w_c = p_c / sum_k c_k p_k` (the
    /// one-sample balance heuristic with those selection probabilities: unbiased for any
    /// `c_k` fixed before the flight). Then `beta_c w_c <= sum_k |beta_k|`: the throughput
    /// stays bounded along the path, where uniform heroes per flight multiply factors of up
    /// to `N` bounce after bounce (a heavy tail: the dense channel of the furnace test reads
    /// 0.82 +- 0.03 for an exact 1 with them, 1.000 +- 0.003 with this). A zero or non-finite
    /// history falls back to uniform heroes.
    #[inline]
    fn sample_with_history<R: Rng + ?Sized>(
        &self,
        medium: &M,
        ray: &Ray,
        t_max: f32,
        history: C,
        rng: &mut R,
    ) -> ChromaticFreeFlight<C> {
        let h = history.abs_channels();
        let total = h.sum_channels();
        let (selection, hero) = if total > 0.0 && total < f32::INFINITY {
            let selection = h * total.recip();
            let u = crate::random::uniform(rng) * total;
            let mut hero = C::COUNT - 1;
            let mut acc = 0.0;
            for k in 0..C::COUNT {
                acc += h.channel(k);
                if u < acc {
                    hero = k;
                    break;
                }
            }
            // Never a hero of zero share (the last channel, when rounding left `u` past the
            // sum): the last channel that has one.
            if h.channel(hero) <= 0.0 {
                hero = (0..C::COUNT)
                    .rev()
                    .find(|&k| h.channel(k) > 0.0)
                    .unwrap_or(0);
            }
            (selection, hero)
        } else {
            (
                C::splat_channels(1.0 / C::COUNT as f32),
                uniform_channel::<C, R>(rng),
            )
        };
        let bound = C::from_fn(|i| {
            let c = selection.channel(i);
            if c > 0.0 { c.recip() } else { f32::INFINITY }
        });
        let mut v = HeroVisitor {
            hero,
            pdfs: C::splat_channels(1.0),
            selection,
            bound,
            inv_rate: 0.0,
            outcome: Outcome::Walking,
        };
        let end = walk_chromatic(medium, ray, t_max, rng, &mut v);
        let weight = v.weight();
        flight(ray, end, v.outcome, weight)
    }
}

/// The baseline of Mitsuba 3's `volpath` integrator: one channel `h` drawn uniformly per
/// flight, delta tracking with `h`'s probabilities, and every channel weighted by its
/// contribution over `h`'s pdf alone (`volpath` divides by `index_spectrum(pdf, channel)`),
///
/// ```text
/// w_c = f_c / p_h = prod_events mu_x_c / mu_x_h
/// ```
///
/// On pieces constant in every channel the distance is drawn in closed form with the hero's
/// own `mu_h` (`volpath`'s homogeneous path: `w_c = mu_c exp(-(mu_c - mu_h) s) / mu_h` at a
/// collision, `exp(-(mu_c - mu_h) L)` across); elsewhere delta tracking at the common rate.
///
/// Unbiased per channel only where `p_h` covers `f_c` for every `h`: **biased when a channel
/// is exactly zero** (that hero never collides, so the other channels' collisions are never
/// sampled when it is drawn), and unbounded weights (up to `(mu_n_c / mu_n_h)^k`) when
/// channels differ: the fireflies that spectral MIS ([`HeroSpectralMis`], which divides by
/// the *average* pdf `mean_k p_k`, Mitsuba 3's `volpathmis`) removes. Kept as the baseline of
/// the charts (`docs/colour.md`); no promise of finite weights.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SingleChannelTracking;

struct SingleVisitor<C> {
    hero: usize,
    weight: C,
    outcome: Outcome<C>,
    /// On a piece constant in every channel, sampled in closed form with the hero's
    /// `mu_h` (Mitsuba's homogeneous path): `(mu, mu_h, t_min, length)`, whose escape factor
    /// `exp(-(mu_c - mu_h) L)` is applied when the walk leaves the piece.
    analytic: Option<(C, f32, f32, f32)>,
}

impl<C: Channels> SingleVisitor<C> {
    /// Apply the escape factor of a closed-form piece the walk has left.
    #[inline(always)]
    fn leave_piece(&mut self) {
        if let Some((mu, mu_h, _, length)) = self.analytic.take() {
            self.weight = self.weight * exp_channels((mu - C::splat_channels(mu_h)) * -length);
        }
    }
}

/// `exp` per channel.
#[inline]
fn exp_channels<C: Channels>(x: C) -> C {
    C::from_fn(|i| x.channel(i).exp())
}

impl<C: Channels> ChromaticVisitor<C> for SingleVisitor<C> {
    #[inline(always)]
    fn enter(&mut self, segment: &ChromaticSegment<C>) -> SegmentAction {
        self.leave_piece();
        let rate = segment.majorant_max();
        if rate.is_nan() || rate <= 0.0 {
            return SegmentAction::Skip;
        }
        if segment.is_constant() {
            let mu = segment.majorant;
            let mu_h = mu.channel(self.hero);
            if mu_h == 0.0 {
                // The hero crosses for sure; the other channels weighted by T_c / 1.
                self.weight = self.weight
                    * C::from_fn(|i| {
                        let m = mu.channel(i);
                        if m > 0.0 {
                            (-m * segment.length()).exp()
                        } else {
                            1.0
                        }
                    });
                return if segment.t_max == f32::INFINITY {
                    self.outcome = Outcome::Escaped;
                    SegmentAction::Stop
                } else {
                    SegmentAction::Skip
                };
            }
            self.analytic = Some((mu, mu_h, segment.t_min, segment.length()));
            // Tentative collisions at the hero's own rate: the first is real for it.
            return SegmentAction::Sample { rate: mu_h };
        }
        SegmentAction::Sample { rate }
    }

    #[inline(always)]
    fn collide<R: Rng + ?Sized>(&mut self, c: &ChromaticCollision<'_, C>, _rng: &mut R) -> Step {
        let mu_t = c.coefficients.mu_t();
        if let Some((mu, mu_h, t0, _)) = self.analytic {
            // f_c / p_h = mu_c exp(-mu_c s) / (mu_h exp(-mu_h s)).
            let s = c.t - t0;
            self.weight =
                self.weight * exp_channels((mu - C::splat_channels(mu_h)) * -s) * mu * mu_h.recip();
            self.analytic = None;
            self.outcome = Outcome::Hit {
                coefficients: c.coefficients,
                weight: self.weight,
            };
            return Step::Stop;
        }
        let mu_t_h = mu_t.channel(self.hero);
        if c.u * c.rate < mu_t_h {
            self.outcome = Outcome::Hit {
                coefficients: c.coefficients,
                weight: self.weight * mu_t * mu_t_h.recip(),
            };
            return Step::Stop;
        }
        let mu_n = C::splat_channels(c.rate) - mu_t;
        self.weight = self.weight * mu_n * (c.rate - mu_t_h).recip();
        Step::Continue
    }
}

impl<C: Channels, M: ChromaticMedium<C> + ?Sized> ChromaticDistanceSampler<C, M>
    for SingleChannelTracking
{
    #[inline]
    fn sample<R: Rng + ?Sized>(
        &self,
        medium: &M,
        ray: &Ray,
        t_max: f32,
        rng: &mut R,
    ) -> ChromaticFreeFlight<C> {
        let mut v = SingleVisitor {
            hero: uniform_channel::<C, R>(rng),
            weight: C::splat_channels(1.0),
            outcome: Outcome::Walking,
            analytic: None,
        };
        let end = walk_chromatic(medium, ray, t_max, rng, &mut v);
        if !matches!(v.outcome, Outcome::Hit { .. }) {
            v.leave_piece();
        }
        flight(ray, end, v.outcome, v.weight)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::colour::Rgb;

    /// A visitor at the start of a flight, with majorant `rate`.
    fn visitor(rate: f32) -> SpectralVisitor<Rgb> {
        SpectralVisitor {
            weight: Rgb::splat_channels(1.0),
            scales: Vec4::ONE,
            inv_rate: 1.0 / rate,
            history: Rgb::splat_channels(1.0),
            unit_history: true,
            probabilities: SpectralProbabilities::HistoryAwareAverage,
            outcome: Outcome::Walking,
            u_split: 0.5,
            infinite_piece: false,
        }
    }

    /// With `P_n = 0` (every channel at its majorant) and a subnormal `pr` (tiny path
    /// weights), `u pr` rounds up to `pr` for `u` near 1: the event must still be real, with a
    /// finite weight, never a null collision dividing by `pn = 0`.
    #[test]
    fn no_null_event_without_null_probability() {
        let coefficients =
            ChromaticCoefficients::new(Rgb::splat_channels(0.5), Rgb::splat_channels(0.5));
        let segment = ChromaticSegment {
            t_min: 0.0,
            t_max: 1.0,
            majorant: Rgb::splat_channels(1.0),
            minorant: Rgb::splat_channels(1.0),
        };
        let pr = f32::from_bits(1); // the smallest subnormal
        let u = 1.0 - f32::EPSILON / 2.0; // the largest uniform below 1
        assert_eq!(u * pr, pr, "the rounding this test is about");
        let mut v = visitor(1.0);
        let step = v.decide(
            pr,
            0.0,
            u,
            1.0,
            Rgb::splat_channels(0.0),
            &coefficients,
            &segment,
        );
        assert_eq!(step, Step::Stop);
        match v.outcome {
            Outcome::Hit { weight, .. } => {
                assert!(weight.max_channel().is_finite() && weight.min_channel() >= 0.0)
            }
            _ => panic!("expected a real collision"),
        }
        assert!(v.scale().is_finite());
    }
}
