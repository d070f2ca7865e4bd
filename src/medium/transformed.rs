//! A medium placed in the world by an affine map (a grid placed by a matrix).

use super::{
    Coarseness, Coefficients, Coefficients4, LookupLine, MajorantSegment, Medium, Points4,
};
use crate::Ray;
use glam::{Affine3A, DAffine3, Vec3, Vec4};
use std::fmt;

/// A medium defined in its own *local* frame, placed in the world by an invertible affine map
/// `world_from_local` (rotation, scale, shear, translation): Mitsuba's `to_world` of a
/// volume, pbrt's medium transform.
///
/// A world point `p` is looked up at `L p`, `L = local_from_world`; the coefficients are
/// taken as they are, **per unit of world length** (Mitsuba 3's convention): scaling a medium
/// by `s` makes it `s` times larger with the same `mu_t`, so its optical depths grow by `s`
/// (divide the [`DensityScale`](super::DensityScale) by `s` to keep them).
///
/// Majorants: a world ray `o + t d` is the local ray `L o + t L d`, a straight line with
/// direction `L d` of length `k` (constant along the ray), so local distance is `k t`. The
/// inner medium's pieces along the unit local ray over `[k t_min, k t_max]` are the world
/// pieces with their ends divided by `k` and their bounds unchanged: the inner majorant grid
/// (DDA and all) serves the transformed medium exactly, up to rounding at piece ends. Lookups
/// cost one affine map more (on four lanes for the vectorised lookup).
///
/// Lookups along a ray happen on its local line ([`Medium::lookup_line`]): the walk maps
/// the ray's origin once, in `f64` (`L o` sums terms of about `|L| |o|` that cancel: in
/// `f32` they would lose `ulp(|L| |o|)`), and the direction `L d`, and computes every lookup
/// point as `L o + t L d` in local coordinates. Mapping world points instead would look up
/// where `f32` rounds `o + t d` in the world: at 1e5 from the world origin that is a lattice
/// of spacing 0.0078, a few percent of a small medium placed there, and the lookups would
/// leave the majorant cells found on the exact line (ratio tracking then goes negative).
/// [`Medium::coefficients`] at a world point maps the point, as it must.
///
/// Far from the origin, place a medium by a transform rather than by world-space bounds: its
/// lookups then happen in local coordinates near the origin, where `f32` is fine-grained.
///
/// ```
/// use glam::{Affine3A, Quat, Vec3};
/// use volumetrics::medium::{DensityScale, Grid, Transformed};
/// use volumetrics::transmittance::{ResidualRatioTracking, TransmittanceEstimator};
/// use volumetrics::{Aabb, Medium, Ray};
///
/// // A constant grid in the unit box, scaled by 2, turned 90 degrees about z, moved far out.
/// let grid = Grid::new([2, 2, 2], vec![1.0; 8], Aabb::UNIT, DensityScale::new(0.0, 1.0).unwrap())
///     .unwrap();
/// let to_world = Affine3A::from_scale_rotation_translation(
///     Vec3::splat(2.0),
///     Quat::from_rotation_z(std::f32::consts::FRAC_PI_2),
///     Vec3::new(1.0e4, 0.0, 0.0),
/// );
/// let placed = Transformed::new(grid, to_world).unwrap();
/// // The unit box now spans x in [1e4 - 2, 1e4], y in [0, 2], z in [0, 2]: tau = 2 across.
/// let ray = Ray::new(Vec3::new(1.0e4 - 1.0, -1.0, 1.0), Vec3::Y).unwrap();
/// let mut rng = rand_pcg::Pcg64Mcg::new(1);
/// let t = ResidualRatioTracking::default().transmittance(&placed, &ray, 10.0, &mut rng);
/// assert!((t - (-2.0f32).exp()).abs() < 1e-4);
/// assert_eq!(placed.coefficients(Vec3::new(1.0e4 - 1.0, 1.0, 1.0)).mu_t(), 1.0);
/// ```
#[derive(Clone, Debug)]
pub struct Transformed<M> {
    medium: M,
    world_from_local: Affine3A,
    local_from_world: Affine3A,
    /// `local_from_world` in `f64`, inverted there: for the origins of rays.
    local_from_world_f64: DAffine3,
}

/// Why a [`Transformed`] medium could not be built.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TransformedError {
    /// The map, or its inverse, has a NaN or infinite entry.
    NonFinite,
    /// The map is singular (zero determinant): it flattens the medium.
    Singular,
}

impl fmt::Display for TransformedError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            TransformedError::NonFinite => {
                "the medium transform must be finite and so must its inverse"
            }
            TransformedError::Singular => "the medium transform must be invertible",
        })
    }
}

impl std::error::Error for TransformedError {}

impl<M: Medium> Transformed<M> {
    /// `medium` placed by `world_from_local`.
    pub fn new(medium: M, world_from_local: Affine3A) -> Result<Self, TransformedError> {
        if !world_from_local.is_finite() {
            return Err(TransformedError::NonFinite);
        }
        let det = world_from_local.matrix3.determinant();
        if det == 0.0 || !det.is_normal() {
            return Err(TransformedError::Singular);
        }
        let local_from_world = world_from_local.inverse();
        let local_from_world_f64 = world_from_local.as_daffine3().inverse();
        if !local_from_world.is_finite() || !local_from_world_f64.as_affine3a().is_finite() {
            return Err(TransformedError::NonFinite);
        }
        Ok(Self {
            medium,
            world_from_local,
            local_from_world,
            local_from_world_f64,
        })
    }

    /// The medium inside, in its local frame.
    pub fn inner(&self) -> &M {
        &self.medium
    }

    /// The map from the local frame to the world.
    pub fn world_from_local(&self) -> Affine3A {
        self.world_from_local
    }

    /// The local line of a world line, `L o + t L d`: the origin mapped in `f64` (rounded
    /// once to `f32`), the direction in `f32`.
    #[inline]
    fn local_line(&self, line: LookupLine) -> LookupLine {
        let origin = self
            .local_from_world_f64
            .transform_point3(line.origin.as_dvec3())
            .as_vec3();
        LookupLine {
            origin,
            direction: self.local_from_world.transform_vector3(line.direction),
        }
    }

    /// The unit local ray of a world ray (on its local line) and `k`, local distance per
    /// world distance.
    #[inline]
    fn local_ray(&self, ray: &Ray) -> (Ray, f32) {
        let LookupLine { origin, direction } = self.local_line(LookupLine::of(ray));
        let k = direction.length();
        (Ray::from_unit(origin, direction / k), k)
    }

    /// Four world points mapped on lanes, `Affine3A::transform_point3`'s operations in its
    /// order, `((a x + b y) + c z) + t` per component (so each lane is bit for bit the
    /// scalar map).
    #[inline]
    fn local_points(&self, points: &Points4) -> Points4 {
        let m = &self.local_from_world.matrix3;
        let t = self.local_from_world.translation;
        let row = |a: f32, b: f32, c: f32, d: f32| {
            points.x * a + points.y * b + points.z * c + Vec4::splat(d)
        };
        Points4 {
            x: row(m.x_axis.x, m.y_axis.x, m.z_axis.x, t.x),
            y: row(m.x_axis.y, m.y_axis.y, m.z_axis.y, t.y),
            z: row(m.x_axis.z, m.y_axis.z, m.z_axis.z, t.z),
        }
    }
}

/// World pieces from the local pieces: ends divided by `k`, clamped to the world segment.
#[inline]
fn to_world(segment: MajorantSegment, inv_k: f32, t_min: f32, t_max: f32) -> MajorantSegment {
    MajorantSegment {
        t_min: (segment.t_min * inv_k).clamp(t_min, t_max),
        t_max: (segment.t_max * inv_k).clamp(t_min, t_max),
        ..segment
    }
}

/// The majorant pieces of a [`Transformed`] medium: the inner medium's, rescaled.
#[derive(Clone, Debug)]
pub struct TransformedMajorants<I> {
    inner: I,
    inv_k: f32,
    t_min: f32,
    t_max: f32,
}

impl<I: Iterator<Item = MajorantSegment>> Iterator for TransformedMajorants<I> {
    type Item = MajorantSegment;

    #[inline]
    fn next(&mut self) -> Option<MajorantSegment> {
        self.inner
            .next()
            .map(|s| to_world(s, self.inv_k, self.t_min, self.t_max))
    }
}

impl<M: Medium> Medium for Transformed<M> {
    type Majorants<'a>
        = TransformedMajorants<M::Majorants<'a>>
    where
        Self: 'a;

    const VECTORISED_LOOKUP: bool = M::VECTORISED_LOOKUP;

    /// The local frame.
    const LOOKS_UP_IN_WORLD: bool = false;

    #[inline]
    fn coefficients(&self, p: Vec3) -> Coefficients {
        self.medium
            .coefficients(self.local_from_world.transform_point3(p))
    }

    /// The four points mapped on lanes (each bit for bit the scalar map), then the inner
    /// medium's four-lane lookup.
    #[inline]
    fn coefficients_x4(&self, points: &Points4, lanes: usize) -> Coefficients4 {
        self.medium
            .coefficients_x4(&self.local_points(points), lanes)
    }

    #[inline]
    fn emission(&self, p: Vec3) -> f32 {
        self.medium
            .emission(self.local_from_world.transform_point3(p))
    }

    /// The inner medium's lookup line of the local line `L o + t L d` (see the type's docs).
    #[inline]
    fn lookup_line(&self, line: LookupLine) -> LookupLine {
        self.medium.lookup_line(self.local_line(line))
    }

    /// The inner medium's lookup: `q` is already in its frame.
    #[inline(always)]
    fn lookup(&self, q: Vec3) -> Coefficients {
        self.medium.lookup(q)
    }

    #[inline(always)]
    fn lookup_x4(&self, q: &Points4, lanes: usize) -> Coefficients4 {
        self.medium.lookup_x4(q, lanes)
    }

    /// The inner medium's (a placed grid keeps its majorant grid's point bounds, so delta
    /// tracking thins by them as on the grid itself).
    #[inline(always)]
    fn has_point_majorants(&self) -> bool {
        self.medium.has_point_majorants()
    }

    #[inline]
    fn point_majorant(&self, p: Vec3) -> f32 {
        self.medium
            .point_majorant(self.local_from_world.transform_point3(p))
    }

    #[inline]
    fn point_majorants_x4(&self, points: &Points4) -> Vec4 {
        self.medium.point_majorants_x4(&self.local_points(points))
    }

    #[inline(always)]
    fn lookup_point_majorant(&self, q: Vec3) -> f32 {
        self.medium.lookup_point_majorant(q)
    }

    #[inline(always)]
    fn lookup_point_majorants_x4(&self, q: &Points4) -> Vec4 {
        self.medium.lookup_point_majorants_x4(q)
    }

    #[inline]
    fn majorants(&self, ray: &Ray, t_min: f32, t_max: f32) -> Self::Majorants<'_> {
        let (local, k) = self.local_ray(ray);
        TransformedMajorants {
            inner: self.medium.majorants(&local, t_min * k, t_max * k),
            inv_k: 1.0 / k,
            t_min,
            t_max,
        }
    }

    #[inline]
    fn single_majorant(
        &self,
        ray: &Ray,
        t_min: f32,
        t_max: f32,
    ) -> Option<Option<MajorantSegment>> {
        let (local, k) = self.local_ray(ray);
        let inv_k = 1.0 / k;
        self.medium
            .single_majorant(&local, t_min * k, t_max * k)
            .map(|piece| piece.map(|s| to_world(s, inv_k, t_min, t_max)))
    }

    /// The local medium's pieces at `coarseness` (expected collision counts do not change
    /// with the ray's parametrisation).
    #[inline]
    fn majorants_with(
        &self,
        ray: &Ray,
        t_min: f32,
        t_max: f32,
        coarseness: Coarseness,
    ) -> Self::Majorants<'_> {
        let (local, k) = self.local_ray(ray);
        TransformedMajorants {
            inner: self
                .medium
                .majorants_with(&local, t_min * k, t_max * k, coarseness),
            inv_k: 1.0 / k,
            t_min,
            t_max,
        }
    }

    #[inline]
    fn single_majorant_with(
        &self,
        ray: &Ray,
        t_min: f32,
        t_max: f32,
        coarseness: Coarseness,
    ) -> Option<Option<MajorantSegment>> {
        let (local, k) = self.local_ray(ray);
        let inv_k = 1.0 / k;
        self.medium
            .single_majorant_with(&local, t_min * k, t_max * k, coarseness)
            .map(|piece| piece.map(|s| to_world(s, inv_k, t_min, t_max)))
    }
}
