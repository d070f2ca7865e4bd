//! Emission added to any medium: a field `Le(p)` beside the medium's coefficients.

use super::{
    Coarseness, Coefficients, Coefficients4, MajorantSegment, Medium, OpticalDepth, Points4,
};
use crate::Ray;
use glam::Vec3;
use std::fmt;

/// A medium with an emitted radiance field `Le(p)` of its own: every query but
/// [`Medium::emission`] goes to the medium inside, so majorants, lookups, the vectorised
/// lookup and (when the inner medium has it) [`OpticalDepth`] are unchanged. The source term
/// of the volume rendering equation is `mu_a Le`, so emission shows only where the medium
/// absorbs.
///
/// `emission` is any `Fn(Vec3) -> f32` returning a finite, non-negative radiance (the caller's
/// promise): a closure, a procedural field, or a second [`Grid`](super::Grid)'s
/// [`density`](super::Grid::density) (an emission grid, e.g. a fire's temperature mapped
/// to radiance), which may have its own resolution and box.
///
/// ```
/// use glam::Vec3;
/// use volumetrics::medium::{DensityScale, Emissive, Grid, Homogeneous};
/// use volumetrics::{Aabb, Medium};
///
/// let smoke = Homogeneous::bounded(1.0, 1.0, Aabb::UNIT).unwrap();
/// // An emission grid: two voxels, radiance 0 and 4.
/// let heat = Grid::new([2, 1, 1], vec![0.0, 4.0], Aabb::UNIT, DensityScale::new(1.0, 0.0).unwrap())
///     .unwrap();
/// let fire = Emissive::new(smoke, move |p: Vec3| heat.density(p));
/// assert_eq!(fire.emission(Vec3::new(0.75, 0.5, 0.5)), 4.0);
/// assert_eq!(fire.coefficients(Vec3::splat(0.5)).mu_t(), 2.0); // the medium's own
/// ```
#[derive(Clone)]
pub struct Emissive<M, F> {
    medium: M,
    emission: F,
}

impl<M: fmt::Debug, F> fmt::Debug for Emissive<M, F> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Emissive")
            .field("medium", &self.medium)
            .finish_non_exhaustive()
    }
}

impl<M: Medium, F: Fn(Vec3) -> f32> Emissive<M, F> {
    /// `medium` emitting `emission(p)` (replacing the medium's own emission).
    pub fn new(medium: M, emission: F) -> Self {
        Self { medium, emission }
    }

    /// The medium inside.
    pub fn inner(&self) -> &M {
        &self.medium
    }
}

impl<M: Medium, F: Fn(Vec3) -> f32> Medium for Emissive<M, F> {
    type Majorants<'a>
        = M::Majorants<'a>
    where
        Self: 'a;

    const VECTORISED_LOOKUP: bool = M::VECTORISED_LOOKUP;

    #[inline(always)]
    fn coefficients(&self, p: Vec3) -> Coefficients {
        self.medium.coefficients(p)
    }

    #[inline(always)]
    fn coefficients_x4(&self, points: &Points4, lanes: usize) -> Coefficients4 {
        self.medium.coefficients_x4(points, lanes)
    }

    // The lookups are the inner medium's, in its frame; the emission takes world points.
    super::forward_lookup_frame!(medium);

    #[inline]
    fn emission(&self, p: Vec3) -> f32 {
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
    ) -> Option<Option<MajorantSegment>> {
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
    ) -> Option<Option<MajorantSegment>> {
        self.medium
            .single_majorant_with(ray, t_min, t_max, coarseness)
    }
}

impl<M: OpticalDepth, F: Fn(Vec3) -> f32> OpticalDepth for Emissive<M, F> {
    #[inline]
    fn optical_depth(&self, ray: &Ray, t0: f32, t1: f32) -> f32 {
        self.medium.optical_depth(ray, t0, t1)
    }

    #[inline]
    fn invert_optical_depth(&self, ray: &Ray, t0: f32, tau: f32) -> Option<f32> {
        self.medium.invert_optical_depth(ray, t0, tau)
    }
}
