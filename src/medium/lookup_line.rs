//! The line a walk computes its lookup points on: a ray seen in a medium's lookup frame.

use super::Points4;
use crate::Ray;
use glam::{Vec3, Vec4};

/// A ray's line `q(t) = origin + t direction` in the frame a medium looks its coefficients
/// up in ([`Medium::lookup_line`](super::Medium::lookup_line)), with the ray's own parameter
/// `t` (world distance). `direction` need not be unit: a medium placed by a map
/// ([`Transformed`](super::Transformed)) sees the world ray as its local line `L o + t L d`.
///
/// The walk computes every lookup point on this line, never by mapping world points: a
/// world point far from the world origin is rounded to the world's `f32` spacing (0.0078
/// at 1e5), while the local line is as fine as local coordinates are, and it is the line
/// the medium's majorant pieces were found on. pbrt-v4 likewise maps the ray into a
/// medium's frame once, not every point.
///
/// ```
/// use glam::{Vec3, Vec4};
/// use volumetrics::medium::LookupLine;
/// use volumetrics::Ray;
///
/// let ray = Ray::new(Vec3::ZERO, Vec3::X).unwrap();
/// let line = LookupLine::of(&ray);
/// assert_eq!(line.at(2.0), ray.at(2.0));
/// assert_eq!(line.points4(Vec4::splat(2.0)).point(3), ray.at(2.0));
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LookupLine {
    /// The point at `t = 0`.
    pub origin: Vec3,
    /// The change of the point per unit of `t`.
    pub direction: Vec3,
}

impl LookupLine {
    /// The ray's own line: the lookup line of a medium that looks up at world points.
    #[inline(always)]
    pub fn of(ray: &Ray) -> Self {
        Self {
            origin: ray.origin(),
            direction: ray.direction(),
        }
    }

    /// The point at `t`, `origin + direction t` (the same IEEE operations as
    /// [`Ray::at`], so a ray's own line gives its points bit for bit).
    #[inline(always)]
    pub fn at(&self, t: f32) -> Vec3 {
        self.origin + self.direction * t
    }

    /// The points at four distances, lane `k` bit for bit [`LookupLine::at`]`(t[k])`.
    #[inline(always)]
    pub fn points4(&self, t: Vec4) -> Points4 {
        Points4::along(self.origin, self.direction, t)
    }
}
