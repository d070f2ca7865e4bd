use super::TransmittanceEstimator;
use crate::Ray;
use crate::medium::{Coarseness, Coefficients, Medium};
use crate::track::{CollisionBatch, Step, TentativeCollision, TrackVisitor, WalkEnd, walk_with};
use crate::transmittance::thinned_delta::{ThinnedEnd, thinned_delta};
use glam::{Vec3, Vec4};
use rand::Rng;

/// Delta tracking (Woodcock et al. 1965) as a transmittance estimator, the *track-length*
/// estimator: walk tentative collisions with the majorant `mu_bar`, accept each as real with
/// probability `mu_t / mu_bar`; the estimate is `1` if the walk escapes past `t_max`, else
/// `0`. Unbiased when the majorant bounds `mu_t`; a majorant below `mu_t` clamps the
/// acceptance at `1` and biases `T` upward.
///
/// Its variance, `T (1 - T)`, does not depend on the majorant, so its efficiency is its
/// cost. On a medium with point majorants (a grid's majorant grid with its pyramid,
/// [`Medium::has_point_majorants`]) it walks the one coarsest piece and skips the lookup of
/// every tentative collision whose `u mu_bar` is at or above the cell's bound (null whatever
/// `mu_t` is): the decisions of delta tracking under the global bound, with the lookups of
/// the fine cells and none of their steps (Lewis, Shedler 1979 thinning; `docs/efficiency.md`).
/// Elsewhere it walks the pieces at [`Coarseness::BALANCED`].
///
/// ```
/// use glam::Vec3;
/// use volumetrics::medium::Homogeneous;
/// use volumetrics::transmittance::{DeltaTracking, TransmittanceEstimator};
/// use volumetrics::Ray;
///
/// let medium = Homogeneous::unbounded(0.0, 1.0).unwrap();
/// let ray = Ray::new(Vec3::ZERO, Vec3::X).unwrap();
/// let mut rng = rand_pcg::Pcg64Mcg::new(3);
/// let t = DeltaTracking.transmittance(&medium, &ray, 1.0, &mut rng);
/// assert!(t == 0.0 || t == 1.0);
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct DeltaTracking;

/// The delta-tracking decision: a tentative collision is real with probability
/// `mu_t / rate`; the accepted one is kept (point and coefficients, so nobody looks it up
/// again). Shared by the transmittance estimator and the distance sampler.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct RealCollision {
    pub(crate) hit: Option<(Vec3, Coefficients)>,
}

impl TrackVisitor for RealCollision {
    #[inline]
    fn collide<R: Rng + ?Sized>(&mut self, c: &TentativeCollision<'_>, _: &mut R) -> Step {
        if c.u * c.rate < c.coefficients.mu_t() {
            self.hit = Some((c.point, c.coefficients));
            Step::Stop
        } else {
            Step::Continue
        }
    }

    /// The four acceptance tests `u rate < mu_t` on SIMD lanes (the same IEEE operations per
    /// lane); the first accepted lane stops the walk.
    #[inline(always)]
    fn collide_batch<R: Rng + ?Sized>(
        &mut self,
        b: &CollisionBatch<'_>,
        _: &mut R,
    ) -> Option<usize> {
        let c = &b.coefficients;
        let accepted = (Vec4::from_array(b.u) * b.rate).cmplt(c.mu_t()).bitmask();
        let k = (accepted & ((1 << b.lanes) - 1)).trailing_zeros() as usize;
        (k < b.lanes).then(|| {
            self.hit = Some((b.points.point(k), c.lane(k)));
            k
        })
    }
}

impl<M: Medium + ?Sized> TransmittanceEstimator<M> for DeltaTracking {
    #[inline]
    fn transmittance<R: Rng + ?Sized>(
        &self,
        medium: &M,
        ray: &Ray,
        t_max: f32,
        rng: &mut R,
    ) -> f32 {
        match thinned_delta(medium, ray, t_max, rng) {
            Some(ThinnedEnd::Collided { .. }) => return 0.0,
            Some(_) => return 1.0,
            None => {}
        }
        match walk_with(
            medium,
            ray,
            t_max,
            Coarseness::BALANCED,
            rng,
            &mut RealCollision::default(),
        ) {
            WalkEnd::Escaped => 1.0,
            // A real collision, or a walk beyond the budget (opaque).
            WalkEnd::Stopped { .. } | WalkEnd::Exhausted { .. } => 0.0,
        }
    }
}
