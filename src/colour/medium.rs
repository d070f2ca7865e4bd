//! Chromatic media: coefficients with one value per channel, and bounds over every channel.

use super::{Channels, ChromaticLanes, ScaledDensities};
use crate::Ray;
use crate::medium::{
    Coarseness, Coefficients, LookupLine, MajorantSegment, Medium, OpticalDepth, Points4,
};
use glam::Vec3;
use std::fmt;

/// Inside an impl of [`Medium`] (pieces `MajorantSegment`) or [`ChromaticMedium`] (pieces
/// `ChromaticSegment<C>`) that writes out `majorants_with` and `single_majorant_with`:
/// `majorants` and `single_majorant` as those at [`Coarseness::FINEST`], so that each
/// wrapper builds its iterator in one place.
macro_rules! finest_majorants {
    ($piece:ty) => {
        #[inline(always)]
        fn majorants(&self, ray: &$crate::Ray, t_min: f32, t_max: f32) -> Self::Majorants<'_> {
            self.majorants_with(ray, t_min, t_max, $crate::medium::Coarseness::FINEST)
        }

        #[inline(always)]
        fn single_majorant(
            &self,
            ray: &$crate::Ray,
            t_min: f32,
            t_max: f32,
        ) -> Option<Option<$piece>> {
            self.single_majorant_with(ray, t_min, t_max, $crate::medium::Coarseness::FINEST)
        }
    };
}

pub(super) use finest_majorants;

/// Chromatic collision coefficients at a point: `mu_a` and `mu_s` per channel; `mu_t` is
/// derived (`mu_a + mu_s`, lane-wise), never stored.
///
/// ```
/// use volumetrics::colour::{ChromaticCoefficients, Rgb};
///
/// let c = ChromaticCoefficients::new(Rgb::new(0.5, 0.0, 0.0), Rgb::new(0.5, 1.0, 0.0));
/// assert_eq!(c.mu_t(), Rgb::new(1.0, 1.0, 0.0));
/// assert_eq!(c.albedo(), Rgb::new(0.5, 1.0, 0.0)); // 0 where mu_t = 0
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ChromaticCoefficients<C> {
    /// Absorption coefficients mu_a, one per channel.
    pub mu_a: C,
    /// Scattering coefficients mu_s, one per channel.
    pub mu_s: C,
}

impl<C: Channels> ChromaticCoefficients<C> {
    /// The coefficients `mu_a`, `mu_s`.
    #[inline(always)]
    pub fn new(mu_a: C, mu_s: C) -> Self {
        Self { mu_a, mu_s }
    }

    /// Extinction `mu_t = mu_a + mu_s` per channel.
    #[inline(always)]
    pub fn mu_t(&self) -> C {
        self.mu_a + self.mu_s
    }

    /// The albedo `mu_s / mu_t` per channel, `0` where `mu_t = 0`.
    #[inline]
    pub fn albedo(&self) -> C {
        self.over_mu_t(self.mu_s)
    }

    /// The absorbing share of a collision, `mu_a / mu_t` per channel (`1 - albedo`), `0`
    /// where `mu_t = 0`: the weight of the emission `Le` at a collision.
    #[inline]
    pub fn absorption_ratio(&self) -> C {
        self.over_mu_t(self.mu_a)
    }

    /// `x / mu_t` per channel, `0` where `mu_t = 0`.
    #[inline]
    fn over_mu_t(&self, x: C) -> C {
        let mu_t = self.mu_t();
        C::from_fn(|i| {
            let t = mu_t.channel(i);
            if t > 0.0 { x.channel(i) / t } else { 0.0 }
        })
    }

    /// The grey coefficients of channel `i`.
    #[inline(always)]
    pub fn channel(&self, i: usize) -> Coefficients {
        Coefficients::new(self.mu_a.channel(i), self.mu_s.channel(i))
    }
}

/// A piece `[t_min, t_max]` of a ray with per-channel bounds of `mu_t`:
/// `minorant_c <= mu_t_c(x(t)) <= majorant_c` for every channel `c` and `t` in the piece.
///
/// The walk draws tentative collisions at one rate for every channel, at least
/// [`ChromaticSegment::majorant_max`] (the largest channel majorant). Contract for media:
/// pieces in increasing, non-overlapping order; an infinite `t_max` only on a piece where
/// every channel is constant ([`ChromaticSegment::is_constant`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ChromaticSegment<C> {
    /// Start of the piece.
    pub t_min: f32,
    /// End of the piece.
    pub t_max: f32,
    /// Upper bounds of `mu_t`, per channel.
    pub majorant: C,
    /// Lower bounds of `mu_t`, per channel.
    pub minorant: C,
}

impl<C: Channels> ChromaticSegment<C> {
    /// `t_max - t_min`.
    #[inline(always)]
    pub fn length(&self) -> f32 {
        self.t_max - self.t_min
    }

    /// The largest channel majorant: the rate that bounds every channel.
    #[inline(always)]
    pub fn majorant_max(&self) -> f32 {
        self.majorant.max_channel()
    }

    /// Whether every channel is constant on the piece (`minorant == majorant` per channel).
    #[inline]
    pub fn is_constant(&self) -> bool {
        self.minorant == self.majorant
    }

    /// The scalar piece the walk steps through: majorant the largest channel majorant;
    /// minorant equal to it where every channel is constant (so that the walk accepts an
    /// infinite or deep constant piece, see [`crate::track`]), else `0` (a lower bound of
    /// every channel: the walk reads the minorant only to know whether the piece is
    /// constant, and the chromatic visitors read the chromatic piece, so the smallest
    /// channel minorant would be one horizontal minimum per piece for nobody). Only the
    /// chromatic walk's adapter sees it.
    #[inline(always)]
    pub(crate) fn scalar(&self) -> MajorantSegment {
        let majorant = self.majorant_max();
        MajorantSegment {
            t_min: self.t_min,
            t_max: self.t_max,
            majorant,
            minorant: if self.is_constant() { majorant } else { 0.0 },
        }
    }

    /// The grey piece of channel `i`.
    #[inline(always)]
    pub fn channel(&self, i: usize) -> MajorantSegment {
        MajorantSegment {
            t_min: self.t_min,
            t_max: self.t_max,
            majorant: self.majorant.channel(i),
            minorant: self.minorant.channel(i),
        }
    }
}

/// A participating medium with one `mu_a`, `mu_s` per channel: the chromatic counterpart of
/// [`Medium`], beside it (see the [module docs](super) for why beside and not generic).
pub trait ChromaticMedium<C: Channels> {
    /// The iterator of pieces along a ray.
    type Majorants<'a>: Iterator<Item = ChromaticSegment<C>>
    where
        Self: 'a;

    /// Whether [`ChromaticMedium::coefficients_x4`] computes four lookups on SIMD lanes (the
    /// walk then batches as it does for grey media).
    const VECTORISED_LOOKUP: bool = false;

    /// The coefficients at `p`: one lookup, every channel.
    fn coefficients(&self, p: Vec3) -> ChromaticCoefficients<C>;

    /// The layout of four lookups made together ([`ChromaticMedium::coefficients_x4`]):
    /// `[ChromaticCoefficients<C>; 4]` for media without a cheaper one
    /// ([`scalar_lookups_x4`] computes it).
    type Lanes<'a>: ChromaticLanes<C>
    where
        Self: 'a;

    /// The coefficients at the first `lanes` of four points (as [`Medium::coefficients_x4`]:
    /// each lane bit for bit [`ChromaticMedium::coefficients`]), in the medium's layout
    /// ([`ChromaticLanes`]).
    fn coefficients_x4(&self, points: &Points4, lanes: usize) -> Self::Lanes<'_>;

    /// Emitted radiance `Le_c` at `p`, per channel (the source term of channel `c` is
    /// `mu_a_c Le_c`, the chromatic [`Medium::emission`]); none by default.
    #[inline]
    fn emission(&self, p: Vec3) -> C {
        let _ = p;
        C::default()
    }

    /// Per-channel bounds of `mu_t` along `ray` over `[t_min, t_max]`.
    fn majorants(&self, ray: &Ray, t_min: f32, t_max: f32) -> Self::Majorants<'_>;

    /// `Some(piece)` when the medium knows it has at most one piece along this ray (as
    /// [`Medium::single_majorant`]); `None`, the default, is always correct.
    #[inline]
    fn single_majorant(
        &self,
        ray: &Ray,
        t_min: f32,
        t_max: f32,
    ) -> Option<Option<ChromaticSegment<C>>> {
        let _ = (ray, t_min, t_max);
        None
    }

    /// [`ChromaticMedium::majorants`] at a [`Coarseness`] (the chromatic
    /// [`Medium::majorants_with`]): pieces that may be coarser than the finest the medium has,
    /// still bounding every channel. The default ignores the coarseness, which is always
    /// correct; media over a majorant grid with a pyramid forward it.
    #[inline]
    fn majorants_with(
        &self,
        ray: &Ray,
        t_min: f32,
        t_max: f32,
        coarseness: Coarseness,
    ) -> Self::Majorants<'_> {
        let _ = coarseness;
        self.majorants(ray, t_min, t_max)
    }

    /// [`ChromaticMedium::single_majorant`] at a [`Coarseness`], agreeing exactly with
    /// [`ChromaticMedium::majorants_with`]; the default is
    /// [`ChromaticMedium::single_majorant`].
    #[inline]
    fn single_majorant_with(
        &self,
        ray: &Ray,
        t_min: f32,
        t_max: f32,
        coarseness: Coarseness,
    ) -> Option<Option<ChromaticSegment<C>>> {
        let _ = coarseness;
        self.single_majorant(ray, t_min, t_max)
    }

    /// Whether the lookup frame is the world ([`Medium::LOOKS_UP_IN_WORLD`]): `true` by
    /// default, the grey medium's for a tinted one.
    const LOOKS_UP_IN_WORLD: bool = true;

    /// The line of `line` in the frame [`ChromaticMedium::lookup`] takes its points in, as
    /// [`Medium::lookup_line`]: the line itself (the world) by default; a tinted
    /// [`Transformed`](crate::medium::Transformed) grid's local line.
    #[inline(always)]
    fn lookup_line(&self, line: LookupLine) -> LookupLine {
        line
    }

    /// The coefficients at a point of the lookup frame ([`Medium::lookup`]):
    /// [`ChromaticMedium::coefficients`] by default.
    #[inline(always)]
    fn lookup(&self, q: Vec3) -> ChromaticCoefficients<C> {
        self.coefficients(q)
    }

    /// [`ChromaticMedium::lookup`] at four points ([`Medium::lookup_x4`]):
    /// [`ChromaticMedium::coefficients_x4`] by default.
    #[inline(always)]
    fn lookup_x4(&self, q: &Points4, lanes: usize) -> Self::Lanes<'_> {
        self.coefficients_x4(q, lanes)
    }
}

/// The first `lanes` of four points looked up one by one (the lane-major layout for media
/// without a vectorised lookup: `type Lanes<'a> = [ChromaticCoefficients<C>; 4]` and
/// `coefficients_x4` calling this).
#[inline]
pub fn scalar_lookups_x4<C: Channels, M: ChromaticMedium<C> + ?Sized>(
    medium: &M,
    points: &Points4,
    lanes: usize,
) -> [ChromaticCoefficients<C>; 4] {
    let mut out = [ChromaticCoefficients::default(); 4];
    for (k, slot) in out.iter_mut().enumerate().take(lanes) {
        *slot = medium.coefficients(points.point(k));
    }
    out
}

/// A chromatic medium with closed-form optical thickness per channel.
pub trait ChromaticOpticalDepth<C: Channels>: ChromaticMedium<C> {
    /// `tau_c(t0, t1) = Int_t0^t1 mu_t_c(x(s)) ds`, per channel.
    fn optical_depth(&self, ray: &Ray, t0: f32, t1: f32) -> C;

    /// The distance `t >= t0` with `tau_c(t0, t) = tau` in channel `c`, or `None`.
    fn invert_optical_depth(&self, ray: &Ray, t0: f32, tau: f32, channel: usize) -> Option<f32>;
}

impl<C: Channels, M: ChromaticMedium<C> + ?Sized> ChromaticMedium<C> for &M {
    type Majorants<'a>
        = M::Majorants<'a>
    where
        Self: 'a;

    type Lanes<'a>
        = M::Lanes<'a>
    where
        Self: 'a;

    const VECTORISED_LOOKUP: bool = M::VECTORISED_LOOKUP;

    const LOOKS_UP_IN_WORLD: bool = M::LOOKS_UP_IN_WORLD;

    #[inline(always)]
    fn coefficients(&self, p: Vec3) -> ChromaticCoefficients<C> {
        (**self).coefficients(p)
    }

    #[inline(always)]
    fn coefficients_x4(&self, points: &Points4, lanes: usize) -> Self::Lanes<'_> {
        (**self).coefficients_x4(points, lanes)
    }

    #[inline(always)]
    fn emission(&self, p: Vec3) -> C {
        (**self).emission(p)
    }

    #[inline(always)]
    fn lookup_line(&self, line: LookupLine) -> LookupLine {
        (**self).lookup_line(line)
    }

    #[inline(always)]
    fn lookup(&self, q: Vec3) -> ChromaticCoefficients<C> {
        (**self).lookup(q)
    }

    #[inline(always)]
    fn lookup_x4(&self, q: &Points4, lanes: usize) -> Self::Lanes<'_> {
        (**self).lookup_x4(q, lanes)
    }

    #[inline(always)]
    fn majorants(&self, ray: &Ray, t_min: f32, t_max: f32) -> Self::Majorants<'_> {
        (**self).majorants(ray, t_min, t_max)
    }

    #[inline(always)]
    fn single_majorant(
        &self,
        ray: &Ray,
        t_min: f32,
        t_max: f32,
    ) -> Option<Option<ChromaticSegment<C>>> {
        (**self).single_majorant(ray, t_min, t_max)
    }

    #[inline(always)]
    fn majorants_with(
        &self,
        ray: &Ray,
        t_min: f32,
        t_max: f32,
        coarseness: Coarseness,
    ) -> Self::Majorants<'_> {
        (**self).majorants_with(ray, t_min, t_max, coarseness)
    }

    #[inline(always)]
    fn single_majorant_with(
        &self,
        ray: &Ray,
        t_min: f32,
        t_max: f32,
        coarseness: Coarseness,
    ) -> Option<Option<ChromaticSegment<C>>> {
        (**self).single_majorant_with(ray, t_min, t_max, coarseness)
    }
}

/// Per-channel cross-sections of a density: `mu_a_c = sigma_a_c d`, `mu_s_c = sigma_s_c d`
/// (the chromatic [`crate::medium::DensityScale`]).
///
/// ```
/// use volumetrics::colour::{ChromaticScale, Rgb};
///
/// let s = ChromaticScale::from_extinction_albedo(
///     Rgb::new(0.1, 1.0, 10.0),
///     Rgb::new(0.2, 0.9, 0.99),
/// )
/// .unwrap();
/// assert!((s.coefficients(2.0).mu_t() - Rgb::new(0.2, 2.0, 20.0)).abs().max_element() < 1e-5);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ChromaticScale<C> {
    sigma_a: C,
    sigma_s: C,
}

/// Why a chromatic medium or scale could not be built.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ChromaticError {
    /// A cross-section is negative, NaN or infinite.
    InvalidCrossSection,
    /// An albedo is outside `[0, 1]` or NaN.
    InvalidAlbedo,
    /// `sigma_t = sigma_a + sigma_s` overflows f32 in some channel, or `mu_t` at the
    /// medium's largest density does.
    Overflow,
    /// A channel index at or beyond the channel count.
    NoSuchChannel,
    /// Voxel data that do not make a valid grid (length, a NaN, negative or infinite
    /// density).
    InvalidData,
}

impl fmt::Display for ChromaticError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            ChromaticError::InvalidCrossSection => {
                "cross-sections must be finite and non-negative in every channel"
            }
            ChromaticError::InvalidAlbedo => "albedos must lie in [0, 1]",
            ChromaticError::Overflow => "sigma_t or mu_t overflows f32 in some channel",
            ChromaticError::NoSuchChannel => "channel index out of range",
            ChromaticError::InvalidData => "voxel data do not make a valid grid",
        })
    }
}

impl std::error::Error for ChromaticError {}

impl<C: Channels> ChromaticScale<C> {
    /// Absorption and scattering cross-sections per unit density, per channel.
    pub fn new(sigma_a: C, sigma_s: C) -> Result<Self, ChromaticError> {
        if !sigma_a.is_non_negative_finite() || !sigma_s.is_non_negative_finite() {
            return Err(ChromaticError::InvalidCrossSection);
        }
        if !(sigma_a + sigma_s).is_non_negative_finite() {
            return Err(ChromaticError::Overflow);
        }
        Ok(Self { sigma_a, sigma_s })
    }

    /// Extinction cross-sections and albedos per channel.
    pub fn from_extinction_albedo(sigma_t: C, albedo: C) -> Result<Self, ChromaticError> {
        if !(0..C::COUNT).all(|i| (0.0..=1.0).contains(&albedo.channel(i))) {
            return Err(ChromaticError::InvalidAlbedo);
        }
        if !sigma_t.is_non_negative_finite() {
            return Err(ChromaticError::InvalidCrossSection);
        }
        Self::new(
            sigma_t * (C::splat_channels(1.0) - albedo),
            sigma_t * albedo,
        )
    }

    /// The absorption cross-sections.
    #[inline]
    pub fn sigma_a(&self) -> C {
        self.sigma_a
    }

    /// The scattering cross-sections.
    #[inline]
    pub fn sigma_s(&self) -> C {
        self.sigma_s
    }

    /// `sigma_t = sigma_a + sigma_s` per channel.
    #[inline]
    pub fn sigma_t(&self) -> C {
        self.sigma_a + self.sigma_s
    }

    /// The coefficients at density `d` (lane-wise products, one rounding each).
    #[inline(always)]
    pub fn coefficients(&self, density: f32) -> ChromaticCoefficients<C> {
        ChromaticCoefficients::new(self.sigma_a * density, self.sigma_s * density)
    }

    /// `mu_t` per channel at density `d`, exactly as a lookup computes it: monotone in `d` in
    /// every channel, so `mu_t_at(d_max)` bounds every lookup at `d <= d_max` bit for bit
    /// (the majorants come from it, as [`crate::medium::DensityScale::mu_t_at`]).
    #[inline(always)]
    pub fn mu_t_at(&self, density: f32) -> C {
        self.coefficients(density).mu_t()
    }
}

/// A grey medium read as a *density* field (its `mu_t`), times per-channel cross-sections:
/// `mu_a_c(x) = sigma_a_c d(x)`, `mu_s_c(x) = sigma_s_c d(x)`, `d(x) = mu_t(x)` of `medium`.
///
/// This is how chromatic homogeneous media, exponential fog, procedural fields and grids
/// ("one density times a per-channel scale and albedo") are built: `Tinted` over
/// [`crate::medium::Homogeneous`], [`crate::medium::ExponentialFog`],
/// [`crate::medium::Procedural`] or [`crate::medium::Grid`] with a unit extinction (their
/// `mu_t` is the density; `DensityScale::new(0.0, 1.0)`, whose `0 d + 1 d` is `d` exactly).
/// Each piece of the grey medium, `n <= d <= m`, becomes the chromatic piece with
/// `minorant = mu_t_at(n)` and `majorant = mu_t_at(m)` per channel
/// ([`ChromaticScale::mu_t_at`]), which bound the channel lookups as computed in f32. A
/// grid's four-lane SSE2 lookup carries over ([`ChromaticMedium::VECTORISED_LOOKUP`]).
///
/// ```
/// use glam::Vec3;
/// use volumetrics::colour::{ChromaticMedium, ChromaticOpticalDepth, ChromaticScale, Rgb, Tinted};
/// use volumetrics::medium::Homogeneous;
/// use volumetrics::{Aabb, Ray};
///
/// // mu_t = (0.1, 1, 10), albedo (0.2, 0.9, 0.99) in the unit box.
/// let scale = ChromaticScale::from_extinction_albedo(
///     Rgb::new(0.1, 1.0, 10.0),
///     Rgb::new(0.2, 0.9, 0.99),
/// )
/// .unwrap();
/// let medium = Tinted::new(Homogeneous::bounded(0.0, 1.0, Aabb::UNIT).unwrap(), scale).unwrap();
/// let ray = Ray::new(Vec3::new(0.5, 0.5, -1.0), Vec3::Z).unwrap();
/// let tau = medium.optical_depth(&ray, 0.0, 5.0);
/// assert!((tau - Rgb::new(0.1, 1.0, 10.0)).abs().max_element() < 1e-5);
/// let c = medium.coefficients(Vec3::splat(0.5));
/// assert!((c.albedo() - Rgb::new(0.2, 0.9, 0.99)).abs().max_element() < 1e-6);
/// ```
#[derive(Clone, Debug)]
pub struct Tinted<M, C> {
    medium: M,
    scale: ChromaticScale<C>,
}

impl<M: Medium, C: Channels> Tinted<M, C> {
    /// `medium`'s `mu_t` as density, times `scale`. Fails with
    /// [`ChromaticError::Overflow`] if `mu_t_at(f32::MAX)` overflows in a channel whose
    /// cross-section is above `1`, only when checked by [`Tinted::with_max_density`]; here
    /// the scale alone is checked (it was, when built).
    pub fn new(medium: M, scale: ChromaticScale<C>) -> Result<Self, ChromaticError> {
        Ok(Self { medium, scale })
    }

    /// As [`Tinted::new`], checking that `mu_t` at the medium's largest density `d_max`
    /// (a grid's densest voxel, a homogeneous medium's `mu_t`) stays finite in every
    /// channel, with the three-ulp margin the grid majorants use.
    pub fn with_max_density(
        medium: M,
        scale: ChromaticScale<C>,
        d_max: f32,
    ) -> Result<Self, ChromaticError> {
        if !(d_max.is_finite() && d_max >= 0.0) {
            return Err(ChromaticError::InvalidCrossSection);
        }
        let widened = f32::from_bits(d_max.to_bits() + 3);
        if !scale.mu_t_at(widened).is_non_negative_finite() {
            return Err(ChromaticError::Overflow);
        }
        Ok(Self { medium, scale })
    }

    /// The grey density medium.
    #[inline]
    pub fn medium(&self) -> &M {
        &self.medium
    }

    /// The per-channel cross-sections.
    #[inline]
    pub fn scale(&self) -> ChromaticScale<C> {
        self.scale
    }

    /// The density `d(p)`: the grey medium's `mu_t` at `p`.
    #[inline(always)]
    pub fn density(&self, p: Vec3) -> f32 {
        self.medium.coefficients(p).mu_t()
    }

    #[inline(always)]
    fn segment(&self, s: MajorantSegment) -> ChromaticSegment<C> {
        ChromaticSegment {
            t_min: s.t_min,
            t_max: s.t_max,
            majorant: self.scale.mu_t_at(s.majorant),
            minorant: self.scale.mu_t_at(s.minorant),
        }
    }
}

/// The pieces of a [`Tinted`] medium: the grey pieces, scaled per channel.
pub struct TintedMajorants<'a, I, C> {
    inner: I,
    scale: &'a ChromaticScale<C>,
}

impl<I: Iterator<Item = MajorantSegment>, C: Channels> Iterator for TintedMajorants<'_, I, C> {
    type Item = ChromaticSegment<C>;

    #[inline(always)]
    fn next(&mut self) -> Option<ChromaticSegment<C>> {
        let s = self.inner.next()?;
        Some(ChromaticSegment {
            t_min: s.t_min,
            t_max: s.t_max,
            majorant: self.scale.mu_t_at(s.majorant),
            minorant: self.scale.mu_t_at(s.minorant),
        })
    }
}

impl<M: Medium, C: Channels> ChromaticMedium<C> for Tinted<M, C> {
    type Majorants<'a>
        = TintedMajorants<'a, M::Majorants<'a>, C>
    where
        Self: 'a;

    type Lanes<'a>
        = ScaledDensities<'a, C>
    where
        Self: 'a;

    const VECTORISED_LOOKUP: bool = M::VECTORISED_LOOKUP;

    #[inline(always)]
    fn coefficients(&self, p: Vec3) -> ChromaticCoefficients<C> {
        self.scale.coefficients(self.density(p))
    }

    /// The grey medium's four-lane lookup of the densities, kept on lanes
    /// ([`ScaledDensities`]: the per-channel products are formed where read).
    #[inline(always)]
    fn coefficients_x4(&self, points: &Points4, lanes: usize) -> Self::Lanes<'_> {
        ScaledDensities::new(
            self.medium.coefficients_x4(points, lanes).mu_t(),
            &self.scale,
        )
    }

    /// The grey medium's emission, in every channel (a white `Le`; see
    /// [`ChromaticEmissive`](super::ChromaticEmissive) for a coloured one).
    #[inline]
    fn emission(&self, p: Vec3) -> C {
        C::splat_channels(self.medium.emission(p))
    }

    const LOOKS_UP_IN_WORLD: bool = M::LOOKS_UP_IN_WORLD;

    /// The grey medium's lookup frame.
    #[inline(always)]
    fn lookup_line(&self, line: LookupLine) -> LookupLine {
        self.medium.lookup_line(line)
    }

    #[inline(always)]
    fn lookup(&self, q: Vec3) -> ChromaticCoefficients<C> {
        self.scale.coefficients(self.medium.lookup(q).mu_t())
    }

    #[inline(always)]
    fn lookup_x4(&self, q: &Points4, lanes: usize) -> Self::Lanes<'_> {
        ScaledDensities::new(self.medium.lookup_x4(q, lanes).mu_t(), &self.scale)
    }

    finest_majorants!(ChromaticSegment<C>);

    /// The grey medium's pieces at `coarseness` ([`Medium::majorants_with`]: a grid's
    /// pyramid), scaled per channel.
    #[inline(always)]
    fn majorants_with(
        &self,
        ray: &Ray,
        t_min: f32,
        t_max: f32,
        coarseness: Coarseness,
    ) -> Self::Majorants<'_> {
        TintedMajorants {
            inner: self.medium.majorants_with(ray, t_min, t_max, coarseness),
            scale: &self.scale,
        }
    }

    #[inline(always)]
    fn single_majorant_with(
        &self,
        ray: &Ray,
        t_min: f32,
        t_max: f32,
        coarseness: Coarseness,
    ) -> Option<Option<ChromaticSegment<C>>> {
        self.medium
            .single_majorant_with(ray, t_min, t_max, coarseness)
            .map(|s| s.map(|s| self.segment(s)))
    }
}

impl<M: OpticalDepth, C: Channels> ChromaticOpticalDepth<C> for Tinted<M, C> {
    /// `tau_c = sigma_t_c tau_d`, `tau_d` the grey medium's optical depth of its density.
    #[inline]
    fn optical_depth(&self, ray: &Ray, t0: f32, t1: f32) -> C {
        let tau = self.medium.optical_depth(ray, t0, t1);
        let sigma_t = self.scale.sigma_t();
        // 0 * inf = 0: a channel without extinction has no optical depth.
        C::from_fn(|i| {
            let s = sigma_t.channel(i);
            if s > 0.0 { s * tau } else { 0.0 }
        })
    }

    /// The grey inverse at `tau / sigma_t_c` (`None` where `sigma_t_c = 0` and `tau > 0`).
    #[inline]
    fn invert_optical_depth(&self, ray: &Ray, t0: f32, tau: f32, channel: usize) -> Option<f32> {
        let s = self.scale.sigma_t().channel(channel);
        if tau <= 0.0 {
            return self.medium.invert_optical_depth(ray, t0, 0.0);
        }
        if s <= 0.0 {
            return None;
        }
        self.medium.invert_optical_depth(ray, t0, tau / s)
    }
}

/// One channel of a chromatic medium as a grey [`Medium`]: every grey estimator and sampler
/// of the crate works on it (the pieces are the channel's own bounds, tighter than the walk's
/// common rate).
///
/// ```
/// use glam::Vec3;
/// use volumetrics::colour::{ChannelView, ChromaticScale, Rgb, Tinted};
/// use volumetrics::medium::Homogeneous;
/// use volumetrics::transmittance::{RatioTracking, TransmittanceEstimator};
/// use volumetrics::Ray;
///
/// let scale = ChromaticScale::new(Rgb::new(0.0, 0.5, 1.0), Rgb::ZERO).unwrap();
/// let medium = Tinted::new(Homogeneous::unbounded(0.0, 1.0).unwrap(), scale).unwrap();
/// let green = ChannelView::new(&medium, 1).unwrap();
/// let ray = Ray::new(Vec3::ZERO, Vec3::X).unwrap();
/// let mut rng = rand_pcg::Pcg64Mcg::new(1);
/// let t = RatioTracking::without_roulette().transmittance(&green, &ray, 2.0, &mut rng);
/// assert!(t == 0.0 || t == 1.0); // constant channel: tight majorant
/// ```
#[derive(Clone, Copy, Debug)]
pub struct ChannelView<M, C> {
    medium: M,
    channel: usize,
    _channels: std::marker::PhantomData<C>,
}

impl<C: Channels, M: ChromaticMedium<C>> ChannelView<M, C> {
    /// Channel `channel` of `medium` ([`ChromaticError::NoSuchChannel`] beyond the count).
    pub fn new(medium: M, channel: usize) -> Result<Self, ChromaticError> {
        if channel >= C::COUNT {
            return Err(ChromaticError::NoSuchChannel);
        }
        Ok(Self {
            medium,
            channel,
            _channels: std::marker::PhantomData,
        })
    }

    /// The channel viewed.
    #[inline]
    pub fn channel(&self) -> usize {
        self.channel
    }
}

/// The pieces of a [`ChannelView`]: one channel's bounds.
pub struct ChannelMajorants<I> {
    inner: I,
    channel: usize,
}

impl<C: Channels, I: Iterator<Item = ChromaticSegment<C>>> Iterator for ChannelMajorants<I> {
    type Item = MajorantSegment;

    #[inline(always)]
    fn next(&mut self) -> Option<MajorantSegment> {
        self.inner.next().map(|s| s.channel(self.channel))
    }
}

impl<C: Channels, M: ChromaticMedium<C>> Medium for ChannelView<M, C> {
    type Majorants<'a>
        = ChannelMajorants<M::Majorants<'a>>
    where
        Self: 'a;

    #[inline(always)]
    fn coefficients(&self, p: Vec3) -> Coefficients {
        self.medium.coefficients(p).channel(self.channel)
    }

    const LOOKS_UP_IN_WORLD: bool = M::LOOKS_UP_IN_WORLD;

    /// The chromatic medium's lookup frame.
    #[inline(always)]
    fn lookup_line(&self, line: LookupLine) -> LookupLine {
        self.medium.lookup_line(line)
    }

    #[inline(always)]
    fn lookup(&self, q: Vec3) -> Coefficients {
        self.medium.lookup(q).channel(self.channel)
    }

    finest_majorants!(MajorantSegment);

    /// The chromatic medium's pieces at `coarseness` ([`ChromaticMedium::majorants_with`]),
    /// in this channel: the grey view of a tinted grid with a pyramid walks the pyramid.
    #[inline(always)]
    fn majorants_with(
        &self,
        ray: &Ray,
        t_min: f32,
        t_max: f32,
        coarseness: Coarseness,
    ) -> Self::Majorants<'_> {
        ChannelMajorants {
            inner: self.medium.majorants_with(ray, t_min, t_max, coarseness),
            channel: self.channel,
        }
    }

    #[inline(always)]
    fn single_majorant_with(
        &self,
        ray: &Ray,
        t_min: f32,
        t_max: f32,
        coarseness: Coarseness,
    ) -> Option<Option<MajorantSegment>> {
        self.medium
            .single_majorant_with(ray, t_min, t_max, coarseness)
            .map(|s| s.map(|s| s.channel(self.channel)))
    }
}

impl<C: Channels, M: ChromaticOpticalDepth<C>> OpticalDepth for ChannelView<M, C> {
    #[inline]
    fn optical_depth(&self, ray: &Ray, t0: f32, t1: f32) -> f32 {
        self.medium.optical_depth(ray, t0, t1).channel(self.channel)
    }

    #[inline]
    fn invert_optical_depth(&self, ray: &Ray, t0: f32, tau: f32) -> Option<f32> {
        self.medium.invert_optical_depth(ray, t0, tau, self.channel)
    }
}
