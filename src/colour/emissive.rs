//! Coloured emission added to any chromatic medium: a field `Le_c(p)` beside its coefficients.

use super::{
    Channels, ChromaticCoefficients, ChromaticMedium, ChromaticOpticalDepth, ChromaticSegment,
};
use crate::Ray;
use crate::medium::{Coarseness, LookupLine, Points4};
use glam::Vec3;
use std::fmt;

/// A chromatic medium with an emitted radiance field `Le_c(p)` of its own, one value per
/// channel (the chromatic [`crate::medium::Emissive`]): every query but
/// [`ChromaticMedium::emission`] goes to the medium inside, so pieces, lookups and the
/// vectorised lookup are unchanged. The source term of channel `c` is `mu_a_c Le_c`, so a
/// channel emits only where it absorbs:
///
/// ```text
/// L_c(x, w) = Int_0^z T_c(x, y) [mu_a_c(y) Le_c(y) + mu_s_c(y) Ls_c(y, w)] dy + T_c(x, z) Lo_c
/// ```
///
/// and a homogeneous absorbing slab of depth `d` seen from outside, with nothing behind it,
/// has `L_c = Le_c (1 - exp(-mu_a_c d))`. `emission` is any `Fn(Vec3) -> C` returning finite,
/// non-negative radiances (the caller's promise). The path tracer collects it at every real
/// collision, weighted by `mu_a / mu_t` ([`crate::integrator::PathTracer::chromatic_radiance`]).
///
/// ```
/// use glam::Vec3;
/// use volumetrics::colour::{ChromaticEmissive, ChromaticMedium, ChromaticScale, Rgb, Tinted};
/// use volumetrics::medium::Homogeneous;
/// use volumetrics::Aabb;
///
/// let scale = ChromaticScale::new(Rgb::new(0.1, 1.0, 10.0), Rgb::ZERO).unwrap();
/// let smoke = Tinted::new(Homogeneous::bounded(0.0, 1.0, Aabb::UNIT).unwrap(), scale).unwrap();
/// let fire = ChromaticEmissive::new(smoke, |_p: Vec3| Rgb::new(4.0, 1.0, 0.25));
/// assert_eq!(fire.emission(Vec3::splat(0.5)), Rgb::new(4.0, 1.0, 0.25));
/// assert_eq!(fire.coefficients(Vec3::splat(0.5)).mu_a, Rgb::new(0.1, 1.0, 10.0));
/// ```
#[derive(Clone)]
pub struct ChromaticEmissive<M, F> {
    medium: M,
    emission: F,
}

impl<M: fmt::Debug, F> fmt::Debug for ChromaticEmissive<M, F> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("ChromaticEmissive")
            .field("medium", &self.medium)
            .finish_non_exhaustive()
    }
}

impl<M, F> ChromaticEmissive<M, F> {
    /// `medium` emitting `emission(p)` per channel (replacing the medium's own emission).
    pub fn new(medium: M, emission: F) -> Self {
        Self { medium, emission }
    }

    /// The medium inside.
    pub fn inner(&self) -> &M {
        &self.medium
    }
}

impl<C: Channels, M: ChromaticMedium<C>, F: Fn(Vec3) -> C> ChromaticMedium<C>
    for ChromaticEmissive<M, F>
{
    type Majorants<'a>
        = M::Majorants<'a>
    where
        Self: 'a;

    type Lanes<'a>
        = M::Lanes<'a>
    where
        Self: 'a;

    const VECTORISED_LOOKUP: bool = M::VECTORISED_LOOKUP;

    #[inline(always)]
    fn coefficients(&self, p: Vec3) -> ChromaticCoefficients<C> {
        self.medium.coefficients(p)
    }

    #[inline(always)]
    fn coefficients_x4(&self, points: &Points4, lanes: usize) -> Self::Lanes<'_> {
        self.medium.coefficients_x4(points, lanes)
    }

    // The lookups are the inner medium's, in its frame; the emission takes world points.
    const LOOKS_UP_IN_WORLD: bool = M::LOOKS_UP_IN_WORLD;

    #[inline(always)]
    fn lookup_line(&self, line: LookupLine) -> LookupLine {
        self.medium.lookup_line(line)
    }

    #[inline(always)]
    fn lookup(&self, q: Vec3) -> ChromaticCoefficients<C> {
        self.medium.lookup(q)
    }

    #[inline(always)]
    fn lookup_x4(&self, q: &Points4, lanes: usize) -> Self::Lanes<'_> {
        self.medium.lookup_x4(q, lanes)
    }

    #[inline]
    fn emission(&self, p: Vec3) -> C {
        (self.emission)(p)
    }

    #[inline(always)]
    fn majorants(&self, ray: &Ray, t_min: f32, t_max: f32) -> Self::Majorants<'_> {
        self.medium.majorants(ray, t_min, t_max)
    }

    #[inline(always)]
    fn single_majorant(
        &self,
        ray: &Ray,
        t_min: f32,
        t_max: f32,
    ) -> Option<Option<ChromaticSegment<C>>> {
        self.medium.single_majorant(ray, t_min, t_max)
    }

    #[inline(always)]
    fn majorants_with(
        &self,
        ray: &Ray,
        t_min: f32,
        t_max: f32,
        coarseness: Coarseness,
    ) -> Self::Majorants<'_> {
        self.medium.majorants_with(ray, t_min, t_max, coarseness)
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
    }
}

impl<C: Channels, M: ChromaticOpticalDepth<C>, F: Fn(Vec3) -> C> ChromaticOpticalDepth<C>
    for ChromaticEmissive<M, F>
{
    #[inline]
    fn optical_depth(&self, ray: &Ray, t0: f32, t1: f32) -> C {
        self.medium.optical_depth(ray, t0, t1)
    }

    #[inline]
    fn invert_optical_depth(&self, ray: &Ray, t0: f32, tau: f32, channel: usize) -> Option<f32> {
        self.medium.invert_optical_depth(ray, t0, tau, channel)
    }
}
