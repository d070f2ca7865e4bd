//! Chromatic transmittance: every channel from one walk.

use super::lanes::each_lane;
use super::walk::{ChromaticBatch, ChromaticCollision, ChromaticVisitor, walk_chromatic};
use super::{Channels, ChromaticLanes, ChromaticMedium, ChromaticSegment};
use crate::Ray;
use crate::track::{SegmentAction, Step, WalkEnd};
use rand::Rng;

/// An estimator of the transmittance `T_c = exp(-tau_c)` of every channel along `ray` over
/// `[0, t_max]`, from one walk (the chromatic
/// [`crate::transmittance::TransmittanceEstimator`]; the same conventions for an invalid
/// `t_max`, `1`, and for work beyond the budget, `0`).
pub trait ChromaticTransmittance<C: Channels, M: ChromaticMedium<C> + ?Sized> {
    /// One estimate per channel.
    fn transmittance<R: Rng + ?Sized>(&self, medium: &M, ray: &Ray, t_max: f32, rng: &mut R) -> C;
}

/// `exp(-mu_c * length)` per channel on a piece where every channel is constant, with
/// `0 * inf = 0` (a channel without extinction transmits across an infinite piece).
#[inline]
pub(super) fn constant_piece<C: Channels>(segment: &ChromaticSegment<C>, mu: C) -> C {
    let length = segment.length();
    C::from_fn(|i| {
        let m = mu.channel(i);
        if m > 0.0 { (-m * length).exp() } else { 1.0 }
    })
}

/// Ratio tracking of every channel at once (Cramer 1978; Novak, Selle, Jarosz 2014), with the
/// one rate `mu_bar = max_c mu_bar_c` that bounds every channel:
///
/// ```text
/// T_c ~ prod_i (1 - mu_t_c(x_i) / mu_bar)        for every channel c, from the same x_i
/// ```
///
/// Unbiased per channel (the grey proof holds for any rate above the channel), each estimate
/// in `[0, 1]` when the pieces bound every channel. Cost: `Int mu_bar dt` lookups, one walk
/// for all channels (a channel far below the largest pays the largest's collisions: its
/// factors are close to `1`, its variance small). The walk ends when every weight is `0`; on
/// an infinite piece (constant in every channel, by contract) the closed form is used, since
/// a channel with `mu_t = 0` would never end it. No roulette (a renderer's roulette on the
/// largest weight is unbiased and can be played outside).
///
/// ```
/// use glam::Vec3;
/// use volumetrics::colour::{ChromaticRatioTracking, ChromaticScale, ChromaticTransmittance, Rgb, Tinted};
/// use volumetrics::medium::Homogeneous;
/// use volumetrics::{Aabb, Ray};
///
/// let scale = ChromaticScale::new(Rgb::ZERO, Rgb::new(0.5, 1.0, 2.0)).unwrap();
/// let medium = Tinted::new(Homogeneous::bounded(0.0, 1.0, Aabb::UNIT).unwrap(), scale).unwrap();
/// let ray = Ray::new(Vec3::new(0.5, 0.5, -1.0), Vec3::Z).unwrap();
/// let mut rng = rand_pcg::Pcg64Mcg::new(3);
/// let n = 20_000;
/// let mean = (0..n)
///     .map(|_| ChromaticRatioTracking.transmittance(&medium, &ray, 3.0, &mut rng))
///     .fold(Rgb::ZERO, |a, b| a + b) / n as f32;
/// let exact = Rgb::new((-0.5f32).exp(), (-1.0f32).exp(), (-2.0f32).exp());
/// assert!((mean - exact).abs().max_element() < 0.02);
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ChromaticRatioTracking;

struct RatioVisitor<C> {
    weight: C,
    inv_rate: f32,
}

impl<C: Channels> ChromaticVisitor<C> for RatioVisitor<C> {
    #[inline(always)]
    fn enter(&mut self, segment: &ChromaticSegment<C>) -> SegmentAction {
        let rate = segment.majorant_max();
        if rate.is_nan() || rate <= 0.0 {
            return SegmentAction::Skip;
        }
        if segment.t_max == f32::INFINITY {
            self.weight = self.weight * constant_piece(segment, segment.majorant);
            return SegmentAction::Stop;
        }
        self.inv_rate = rate.recip();
        SegmentAction::Sample { rate }
    }

    #[inline(always)]
    fn collide<R: Rng + ?Sized>(&mut self, c: &ChromaticCollision<'_, C>, _rng: &mut R) -> Step {
        let factor = C::splat_channels(1.0) - c.coefficients.mu_t() * self.inv_rate;
        self.weight = self.weight * factor;
        if self.weight.abs_channels().max_channel() == 0.0 {
            Step::Stop
        } else {
            Step::Continue
        }
    }

    /// The lanes' factors multiplied in order (the same products as lane by lane), the zero
    /// test once per batch: a weight that reached zero stays zero.
    #[inline(always)]
    fn collide_batch<R: Rng + ?Sized, L: ChromaticLanes<C>>(
        &mut self,
        batch: &ChromaticBatch<'_, C, L>,
        _rng: &mut R,
    ) -> Option<usize> {
        let one = C::splat_channels(1.0);
        each_lane(batch.lanes, |k| {
            let mu_t = batch.coefficients.lane(k).mu_t();
            self.weight = self.weight * (one - mu_t * self.inv_rate);
        });
        (self.weight.abs_channels().max_channel() == 0.0).then_some(batch.lanes - 1)
    }
}

impl<C: Channels, M: ChromaticMedium<C> + ?Sized> ChromaticTransmittance<C, M>
    for ChromaticRatioTracking
{
    #[inline]
    fn transmittance<R: Rng + ?Sized>(&self, medium: &M, ray: &Ray, t_max: f32, rng: &mut R) -> C {
        let mut v = RatioVisitor {
            weight: C::splat_channels(1.0),
            inv_rate: 0.0,
        };
        match walk_chromatic(medium, ray, t_max, rng, &mut v) {
            WalkEnd::Exhausted { .. } => C::default(),
            _ => v.weight,
        }
    }
}

/// Residual ratio tracking of every channel at once (Novak, Selle, Jarosz 2014), with a
/// per-channel control `mu_c = minorant_c` of each piece and one residual rate
/// `mu_r = max_c (majorant_c - minorant_c)` for all channels:
///
/// ```text
/// T_c ~ exp(-mu_c_c L) prod_i (1 - (mu_t_c(x_i) - mu_c_c) / mu_r)   per piece of length L
/// ```
///
/// Unbiased per channel; each estimate in `[0, 1]` when the pieces bound every channel (the
/// minorant is a lower bound, the residual rate bounds every residual). Cost
/// `Int mu_r dt`: no lookups on pieces constant in every channel (a chromatic homogeneous
/// medium costs none).
///
/// ```
/// use glam::Vec3;
/// use volumetrics::colour::{ChromaticResidualRatioTracking, ChromaticScale, ChromaticTransmittance, Rgb, Tinted};
/// use volumetrics::medium::Homogeneous;
/// use volumetrics::{Aabb, Ray};
///
/// let scale = ChromaticScale::new(Rgb::ZERO, Rgb::new(0.5, 1.0, 2.0)).unwrap();
/// let medium = Tinted::new(Homogeneous::bounded(0.0, 1.0, Aabb::UNIT).unwrap(), scale).unwrap();
/// let ray = Ray::new(Vec3::new(0.5, 0.5, -1.0), Vec3::Z).unwrap();
/// let mut rng = rand_pcg::Pcg64Mcg::new(3);
/// let t = ChromaticResidualRatioTracking.transmittance(&medium, &ray, 3.0, &mut rng);
/// assert!((t - Rgb::new((-0.5f32).exp(), (-1.0f32).exp(), (-2.0f32).exp())).abs().max_element() < 1e-6);
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ChromaticResidualRatioTracking;

struct ResidualVisitor<C> {
    weight: C,
    control: C,
    inv_rate: f32,
}

impl<C: Channels> ChromaticVisitor<C> for ResidualVisitor<C> {
    #[inline(always)]
    fn enter(&mut self, segment: &ChromaticSegment<C>) -> SegmentAction {
        // The control of the piece: its per-channel minorant (clamped at the majorant, so
        // that a malformed piece cannot give a negative residual rate).
        let control = C::from_fn(|i| {
            segment
                .minorant
                .channel(i)
                .max(0.0)
                .min(segment.majorant.channel(i))
        });
        self.control = control;
        let residual = (segment.majorant - control).max_channel();
        let closed = constant_piece(segment, control);
        self.weight = self.weight * closed;
        if residual > 0.0 && segment.t_max < f32::INFINITY {
            self.inv_rate = residual.recip();
            SegmentAction::Sample { rate: residual }
        } else {
            SegmentAction::Skip
        }
    }

    #[inline(always)]
    fn collide<R: Rng + ?Sized>(&mut self, c: &ChromaticCollision<'_, C>, _rng: &mut R) -> Step {
        let factor =
            C::splat_channels(1.0) - (c.coefficients.mu_t() - self.control) * self.inv_rate;
        self.weight = self.weight * factor;
        if self.weight.abs_channels().max_channel() == 0.0 {
            Step::Stop
        } else {
            Step::Continue
        }
    }
}

impl<C: Channels, M: ChromaticMedium<C> + ?Sized> ChromaticTransmittance<C, M>
    for ChromaticResidualRatioTracking
{
    #[inline]
    fn transmittance<R: Rng + ?Sized>(&self, medium: &M, ray: &Ray, t_max: f32, rng: &mut R) -> C {
        let mut v = ResidualVisitor {
            weight: C::splat_channels(1.0),
            control: C::default(),
            inv_rate: 0.0,
        };
        match walk_chromatic(medium, ray, t_max, rng, &mut v) {
            WalkEnd::Exhausted { .. } => C::default(),
            _ => v.weight,
        }
    }
}
