use super::{DistanceSampler, FreeFlight};
use crate::Ray;
use crate::medium::{Coarseness, Medium};
use crate::track::{WalkEnd, walk_with};
use crate::transmittance::delta::RealCollision;
use crate::transmittance::thinned_delta::thinned_delta;
use rand::Rng;

/// Delta (Woodcock) tracking as a free-flight sampler: tentative collisions with the majorant,
/// each real with probability `mu_t / mu_bar`. The first real one has pdf exactly
/// `mu_t(y) T(x, y)`, and escape has probability `T(x, z)`, so both weights are `1`, for any
/// majorant that bounds `mu_t` (Woodcock et al. 1965). On media with point majorants it
/// walks the coarsest piece thinned by them, as [`crate::transmittance::DeltaTracking`] does.
///
/// ```
/// use glam::Vec3;
/// use volumetrics::distance::{DeltaFlight, DistanceSampler, FreeFlight};
/// use volumetrics::medium::Homogeneous;
/// use volumetrics::Ray;
///
/// let medium = Homogeneous::unbounded(0.1, 0.9).unwrap();
/// let ray = Ray::new(glam::Vec3::ZERO, Vec3::Y).unwrap();
/// let mut rng = rand_pcg::Pcg64Mcg::new(2);
/// match DeltaFlight.sample(&medium, &ray, f32::INFINITY, &mut rng) {
///     FreeFlight::Collision { t, weight, .. } => assert!(t >= 0.0 && weight == 1.0),
///     FreeFlight::Escape { .. } => unreachable!("an unbounded medium always collides"),
/// }
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct DeltaFlight;

impl<M: Medium + ?Sized> DistanceSampler<M> for DeltaFlight {
    #[inline]
    fn sample<R: Rng + ?Sized>(
        &self,
        medium: &M,
        ray: &Ray,
        t_max: f32,
        rng: &mut R,
    ) -> FreeFlight {
        if let Some(end) = thinned_delta(medium, ray, t_max, rng) {
            return end.flight();
        }
        let mut real = RealCollision::default();
        let end = walk_with(medium, ray, t_max, Coarseness::BALANCED, rng, &mut real);
        match (end, real.hit) {
            (WalkEnd::Stopped { t }, Some((point, coefficients))) => FreeFlight::Collision {
                t,
                point,
                coefficients,
                weight: 1.0,
            },
            // Beyond the budget: absorbed (`crate::track`'s budget).
            (WalkEnd::Exhausted { .. }, _) => FreeFlight::Escape { weight: 0.0 },
            _ => FreeFlight::Escape { weight: 1.0 },
        }
    }
}
