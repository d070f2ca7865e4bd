//! A medium whose majorant pieces are at one fixed [`Coarseness`], whatever a tracker asks.

use super::{
    Coarseness, Coefficients, Coefficients4, MajorantSegment, Medium, Points4,
    forward_optical_depth,
};
use crate::Ray;
use glam::Vec3;

/// `M` with its majorant pieces always at `coarseness`: [`Medium::majorants`] and
/// [`Medium::majorants_with`] (at any coarseness asked) both yield `M`'s pieces at the
/// wrapper's, and so does the single-piece query. The lookups, the emission and the closed
/// form (if any) are `M`'s. For experiments (`examples/coarseness.rs` sweeps the trackers'
/// defaults with it) and for a renderer that knows better than a tracker's default; every
/// coarseness is correct (its pieces bound `mu_t`), it only trades pieces against
/// tentative collisions.
///
/// ```
/// use glam::Vec3;
/// use volumetrics::medium::{AtCoarseness, Coarseness};
/// use volumetrics::scenes::smooth_cloud;
/// use volumetrics::{Medium, Ray};
///
/// let cloud = smooth_cloud(32).with_majorant_resolution([8; 3]).unwrap();
/// let coarsest = AtCoarseness::new(&cloud, Coarseness::COARSEST);
/// let ray = Ray::new(Vec3::new(0.5, 0.5, -1.0), Vec3::Z).unwrap();
/// // Whatever a tracker asks, the one global piece.
/// assert_eq!(coarsest.majorants_with(&ray, 0.0, 4.0, Coarseness::FINEST).count(), 1);
/// assert!(cloud.majorants(&ray, 0.0, 4.0).count() > 1);
/// ```
#[derive(Clone, Copy, Debug)]
pub struct AtCoarseness<M> {
    inner: M,
    coarseness: Coarseness,
}

impl<M: Medium> AtCoarseness<M> {
    /// `inner` with its pieces at `coarseness`.
    pub fn new(inner: M, coarseness: Coarseness) -> Self {
        Self { inner, coarseness }
    }

    /// The coarseness every query gets.
    pub fn coarseness(&self) -> Coarseness {
        self.coarseness
    }

    /// The wrapped medium.
    pub fn inner(&self) -> &M {
        &self.inner
    }
}

impl<M: Medium> Medium for AtCoarseness<M> {
    type Majorants<'a>
        = M::Majorants<'a>
    where
        M: 'a;

    const VECTORISED_LOOKUP: bool = M::VECTORISED_LOOKUP;

    /// `M`'s lookup, always inlined (as the grid's is: the walk calls it per collision).
    #[inline(always)]
    fn coefficients(&self, p: Vec3) -> Coefficients {
        self.inner.coefficients(p)
    }

    #[inline(always)]
    fn coefficients_x4(&self, points: &Points4, lanes: usize) -> Coefficients4 {
        self.inner.coefficients_x4(points, lanes)
    }

    #[inline(always)]
    fn emission(&self, p: Vec3) -> f32 {
        self.inner.emission(p)
    }

    super::forward_lookup_frame!(inner);

    #[inline(always)]
    fn majorants(&self, ray: &Ray, t_min: f32, t_max: f32) -> Self::Majorants<'_> {
        self.inner
            .majorants_with(ray, t_min, t_max, self.coarseness)
    }

    #[inline(always)]
    fn single_majorant(
        &self,
        ray: &Ray,
        t_min: f32,
        t_max: f32,
    ) -> Option<Option<MajorantSegment>> {
        self.inner
            .single_majorant_with(ray, t_min, t_max, self.coarseness)
    }

    #[inline(always)]
    fn majorants_with(
        &self,
        ray: &Ray,
        t_min: f32,
        t_max: f32,
        _: Coarseness,
    ) -> Self::Majorants<'_> {
        self.majorants(ray, t_min, t_max)
    }

    #[inline(always)]
    fn single_majorant_with(
        &self,
        ray: &Ray,
        t_min: f32,
        t_max: f32,
        _: Coarseness,
    ) -> Option<Option<MajorantSegment>> {
        self.single_majorant(ray, t_min, t_max)
    }
}

forward_optical_depth!(AtCoarseness, inner);
