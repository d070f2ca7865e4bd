//! Four chromatic lookups made together: lane-major coefficients or channel-major extinction.

use super::{Channels, ChromaticCoefficients, ChromaticScale};
use glam::Vec4;

/// The coefficients of four lookups made together ([`super::ChromaticMedium::coefficients_x4`],
/// one batch of the walk), readable both ways: a lane's coefficients in every channel, or one
/// channel's extinction on the four lanes. Media choose the layout they compute in, so that a
/// tracker that needs only one channel on four lanes (hero MIS's real/null tests) does not pay
/// for a per-lane layout and a transpose, and one that needs a lane pays for that lane only.
///
/// Contract: `lane(k)` is bit for bit [`super::ChromaticMedium::coefficients`] at point `k`
/// (`k` below the batch's lane count; other lanes are unspecified but finite where computed),
/// and lane `k` of `mu_t_of_channel(c)` is bit for bit `lane(k).mu_t().channel(c)`.
///
/// ```
/// use glam::Vec4;
/// use volumetrics::colour::{ChromaticLanes, ChromaticScale, Rgb, ScaledDensities};
///
/// let scale = ChromaticScale::new(Rgb::new(1.0, 0.5, 0.0), Rgb::new(0.0, 0.5, 2.0)).unwrap();
/// let lanes = ScaledDensities::new(Vec4::new(1.0, 2.0, 3.0, 4.0), &scale);
/// assert_eq!(lanes.lane(1).mu_t(), Rgb::new(2.0, 2.0, 4.0));
/// assert_eq!(lanes.mu_t_of_channel(2), Vec4::new(2.0, 4.0, 6.0, 8.0));
/// ```
pub trait ChromaticLanes<C: Channels>: Copy {
    /// The coefficients of lane `k < 4`.
    fn lane(&self, k: usize) -> ChromaticCoefficients<C>;

    /// `mu_t` of channel `c < C::COUNT` on the four lanes.
    fn mu_t_of_channel(&self, c: usize) -> Vec4;
}

/// Lane-major: four lookups' coefficients as computed one by one (media without a cheaper
/// layout; the default of scalar lookups).
impl<C: Channels> ChromaticLanes<C> for [ChromaticCoefficients<C>; 4] {
    #[inline(always)]
    fn lane(&self, k: usize) -> ChromaticCoefficients<C> {
        self[k]
    }

    #[inline(always)]
    fn mu_t_of_channel(&self, c: usize) -> Vec4 {
        Vec4::from_array(std::array::from_fn(|k| self[k].mu_t().channel(c)))
    }
}

/// Channel-major for "one density times cross-sections" media ([`super::Tinted`]): four
/// densities `d_k` on SIMD lanes and the per-channel cross-sections, so that
/// `mu_a_kc = sigma_a_c d_k`, `mu_s_kc = sigma_s_c d_k` are formed only where read
/// (one channel on four lanes: two products and a sum; one lane: two products).
#[derive(Clone, Copy, Debug)]
pub struct ScaledDensities<'a, C> {
    density: Vec4,
    scale: &'a ChromaticScale<C>,
}

impl<'a, C: Channels> ScaledDensities<'a, C> {
    /// Densities `d_k` on four lanes, times `scale`.
    #[inline(always)]
    pub fn new(density: Vec4, scale: &'a ChromaticScale<C>) -> Self {
        Self { density, scale }
    }
}

impl<C: Channels> ChromaticLanes<C> for ScaledDensities<'_, C> {
    #[inline(always)]
    fn lane(&self, k: usize) -> ChromaticCoefficients<C> {
        self.scale.coefficients(lane_of(self.density, k))
    }

    /// `sigma_a_c d + sigma_s_c d` lane-wise: the lane's own two products and sum.
    #[inline(always)]
    fn mu_t_of_channel(&self, c: usize) -> Vec4 {
        let a = Vec4::splat(self.scale.sigma_a().channel(c));
        let s = Vec4::splat(self.scale.sigma_s().channel(c));
        a * self.density + s * self.density
    }
}

/// Lane `k < 4` of `v`, chosen in registers. Indexing an array copy of `v` instead
/// (`v.to_array()[k]`) reads memory at a variable offset, which keeps the whole struct that
/// holds `v` (a batch of the walk) out of registers: in the chromatic walk that was every
/// field of every batch stored to the stack, about 10 instructions per tentative collision
/// (callgrind).
#[inline(always)]
pub(crate) fn lane_of(v: Vec4, k: usize) -> f32 {
    debug_assert!(k < 4, "lane {k}");
    match k {
        0 => v.x,
        1 => v.y,
        2 => v.z,
        _ => v.w,
    }
}

/// `f(k)` for `k` in `0..n` in order (`n <= 4`), unrolled, so that each call sees a constant
/// lane (a loop over `0..n` indexes the lanes at a variable `k`: see [`lane_of`]).
#[inline(always)]
pub(crate) fn each_lane(n: usize, mut f: impl FnMut(usize)) {
    debug_assert!(n <= 4, "{n} lanes");
    for k in 0..4 {
        if k < n {
            f(k);
        }
    }
}
