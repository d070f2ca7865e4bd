//! The object-safe face of [`Medium`], for scenes that mix medium types.

use super::{
    Coarseness, Coefficients, Coefficients4, LookupLine, MajorantSegment, Medium, Points4,
};
use crate::Ray;
use glam::Vec3;

/// An object-safe companion of [`Medium`]: every medium implements it, and
/// `dyn DynMedium` implements [`Medium`] again, so a scene can hold
/// `Vec<Box<dyn DynMedium>>` and hand `&**medium` to any estimator. The price is one boxed
/// majorant iterator per query and a virtual call per lookup; static dispatch stays the fast
/// path.
///
/// ```
/// use glam::Vec3;
/// use volumetrics::medium::{DynMedium, Homogeneous};
/// use volumetrics::transmittance::{ResidualRatioTracking, TransmittanceEstimator};
/// use volumetrics::Ray;
///
/// let scene: Vec<Box<dyn DynMedium>> = vec![Box::new(Homogeneous::unbounded(0.5, 0.5).unwrap())];
/// let ray = Ray::new(Vec3::ZERO, Vec3::X).unwrap();
/// let mut rng = rand_pcg::Pcg64Mcg::new(7);
/// let t = ResidualRatioTracking::default().transmittance(&*scene[0], &ray, 1.0, &mut rng);
/// assert!((t - (-1.0f32).exp()).abs() < 1e-6);
/// ```
pub trait DynMedium {
    /// [`Medium::coefficients`].
    fn dyn_coefficients(&self, p: Vec3) -> Coefficients;
    /// [`Medium::coefficients_x4`].
    fn dyn_coefficients_x4(&self, points: &Points4, lanes: usize) -> Coefficients4;
    /// [`Medium::emission`].
    fn dyn_emission(&self, p: Vec3) -> f32;
    /// [`Medium::lookup_line`].
    fn dyn_lookup_line(&self, line: LookupLine) -> LookupLine;
    /// [`Medium::lookup`].
    fn dyn_lookup(&self, q: Vec3) -> Coefficients;
    /// [`Medium::lookup_x4`].
    fn dyn_lookup_x4(&self, q: &Points4, lanes: usize) -> Coefficients4;
    /// [`Medium::majorants`], boxed.
    fn dyn_majorants(
        &self,
        ray: &Ray,
        t_min: f32,
        t_max: f32,
    ) -> Box<dyn Iterator<Item = MajorantSegment> + '_>;
    /// [`Medium::majorants_with`], boxed.
    fn dyn_majorants_with(
        &self,
        ray: &Ray,
        t_min: f32,
        t_max: f32,
        coarseness: Coarseness,
    ) -> Box<dyn Iterator<Item = MajorantSegment> + '_>;
    /// [`Medium::single_majorant`].
    fn dyn_single_majorant(
        &self,
        ray: &Ray,
        t_min: f32,
        t_max: f32,
    ) -> Option<Option<MajorantSegment>>;
    /// [`Medium::single_majorant_with`].
    fn dyn_single_majorant_with(
        &self,
        ray: &Ray,
        t_min: f32,
        t_max: f32,
        coarseness: Coarseness,
    ) -> Option<Option<MajorantSegment>>;
}

impl<M: Medium> DynMedium for M {
    fn dyn_coefficients(&self, p: Vec3) -> Coefficients {
        self.coefficients(p)
    }

    fn dyn_coefficients_x4(&self, points: &Points4, lanes: usize) -> Coefficients4 {
        self.coefficients_x4(points, lanes)
    }

    fn dyn_emission(&self, p: Vec3) -> f32 {
        self.emission(p)
    }

    fn dyn_lookup_line(&self, line: LookupLine) -> LookupLine {
        self.lookup_line(line)
    }

    fn dyn_lookup(&self, q: Vec3) -> Coefficients {
        self.lookup(q)
    }

    fn dyn_lookup_x4(&self, q: &Points4, lanes: usize) -> Coefficients4 {
        self.lookup_x4(q, lanes)
    }

    fn dyn_majorants(
        &self,
        ray: &Ray,
        t_min: f32,
        t_max: f32,
    ) -> Box<dyn Iterator<Item = MajorantSegment> + '_> {
        Box::new(self.majorants(ray, t_min, t_max))
    }

    fn dyn_majorants_with(
        &self,
        ray: &Ray,
        t_min: f32,
        t_max: f32,
        coarseness: Coarseness,
    ) -> Box<dyn Iterator<Item = MajorantSegment> + '_> {
        Box::new(self.majorants_with(ray, t_min, t_max, coarseness))
    }

    fn dyn_single_majorant(
        &self,
        ray: &Ray,
        t_min: f32,
        t_max: f32,
    ) -> Option<Option<MajorantSegment>> {
        self.single_majorant(ray, t_min, t_max)
    }

    fn dyn_single_majorant_with(
        &self,
        ray: &Ray,
        t_min: f32,
        t_max: f32,
        coarseness: Coarseness,
    ) -> Option<Option<MajorantSegment>> {
        self.single_majorant_with(ray, t_min, t_max, coarseness)
    }
}

impl Medium for dyn DynMedium + '_ {
    type Majorants<'a>
        = Box<dyn Iterator<Item = MajorantSegment> + 'a>
    where
        Self: 'a;

    fn coefficients(&self, p: Vec3) -> Coefficients {
        self.dyn_coefficients(p)
    }

    fn coefficients_x4(&self, points: &Points4, lanes: usize) -> Coefficients4 {
        self.dyn_coefficients_x4(points, lanes)
    }

    fn emission(&self, p: Vec3) -> f32 {
        self.dyn_emission(p)
    }

    /// Not known statically: the line is asked for.
    const LOOKS_UP_IN_WORLD: bool = false;

    fn lookup_line(&self, line: LookupLine) -> LookupLine {
        self.dyn_lookup_line(line)
    }

    fn lookup(&self, q: Vec3) -> Coefficients {
        self.dyn_lookup(q)
    }

    fn lookup_x4(&self, q: &Points4, lanes: usize) -> Coefficients4 {
        self.dyn_lookup_x4(q, lanes)
    }

    fn majorants(&self, ray: &Ray, t_min: f32, t_max: f32) -> Self::Majorants<'_> {
        self.dyn_majorants(ray, t_min, t_max)
    }

    fn single_majorant(
        &self,
        ray: &Ray,
        t_min: f32,
        t_max: f32,
    ) -> Option<Option<MajorantSegment>> {
        self.dyn_single_majorant(ray, t_min, t_max)
    }

    fn majorants_with(
        &self,
        ray: &Ray,
        t_min: f32,
        t_max: f32,
        coarseness: Coarseness,
    ) -> Self::Majorants<'_> {
        self.dyn_majorants_with(ray, t_min, t_max, coarseness)
    }

    fn single_majorant_with(
        &self,
        ray: &Ray,
        t_min: f32,
        t_max: f32,
        coarseness: Coarseness,
    ) -> Option<Option<MajorantSegment>> {
        self.dyn_single_majorant_with(ray, t_min, t_max, coarseness)
    }
}
