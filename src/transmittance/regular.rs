use super::{ResidualRatioTracking, Roulette, TransmittanceEstimator};
use crate::Ray;
use crate::medium::Medium;
use rand::Rng;

/// Regular tracking: the exact transmittance of a medium whose extinction is piecewise
/// constant along the ray, cell by cell (the "regular tracking" of neutron transport, as
/// surveyed for rendering by Novak, Georgiev, Hanika, Jarosz 2018, "Monte Carlo methods for
/// volumetric light transport simulation"):
///
/// ```text
/// T = exp(-Sum_p mu_p (t_end,p - t_start,p))   over constant pieces (minorant == majorant = mu_p)
/// ```
///
/// with zero lookups and no random numbers: on a medium whose pieces are all constant
/// (homogeneous media, a nearest-neighbour grid with a majorant grid at voxel resolution, a
/// stack of slabs) the estimate is deterministic and exact.
///
/// Pieces that are not constant cannot be done in closed form. Rather than a
/// debug-only assertion (and a silently biased release build), they are tracked: the
/// estimator is then exactly [`ResidualRatioTracking`] with the [`Control::Minorant`](super::Control::Minorant)
/// control, whose walk takes constant pieces in the same closed form and ratio-tracks only
/// the residual `mu_t - minorant` elsewhere; unbiased on any medium, with expected lookups
/// `Int (mu_bar - minorant)` over the varying pieces only.
///
/// It asks for the coarsest pieces that keep every constant piece apart
/// ([`Coarseness::keeping_constant`](crate::medium::Coarseness::keeping_constant) at
/// [`Coarseness::COARSEST`](crate::medium::Coarseness::COARSEST)): a constant piece stays
/// exact, and varying cells merge as far as a majorant grid's pyramid goes (the residual's
/// ratio tracking, like ratio tracking, loses variance as its bound loosens; on the smooth
/// cloud of docs/efficiency.md, whose cells all vary, that is the one global piece, where
/// the flat cells were 7x less efficient per nanosecond).
///
/// ```
/// use glam::Vec3;
/// use volumetrics::medium::Homogeneous;
/// use volumetrics::transmittance::{RegularTracking, TransmittanceEstimator};
/// use volumetrics::{Aabb, Ray};
///
/// let slab = Homogeneous::bounded(0.25, 0.75, Aabb::UNIT).unwrap();
/// let ray = Ray::new(Vec3::new(0.5, 0.5, -1.0), Vec3::Z).unwrap();
/// let mut rng = rand_pcg::Pcg64Mcg::new(0);
/// let t = RegularTracking::default().transmittance(&slab, &ray, 5.0, &mut rng);
/// assert_eq!(t, (-1.0f32).exp());
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RegularTracking {
    roulette: Option<Roulette>,
}

impl RegularTracking {
    /// Regular tracking whose fallback on varying pieces plays roulette below the given
    /// weight (`None`: never).
    pub fn new(roulette: Option<Roulette>) -> Self {
        Self { roulette }
    }

    /// The roulette of the fallback.
    pub fn roulette(&self) -> Option<Roulette> {
        self.roulette
    }
}

impl Default for RegularTracking {
    /// With the default [`Roulette`] on the fallback.
    fn default() -> Self {
        Self::new(Some(Roulette::default()))
    }
}

impl<M: Medium + ?Sized> TransmittanceEstimator<M> for RegularTracking {
    #[inline]
    fn transmittance<R: Rng + ?Sized>(
        &self,
        medium: &M,
        ray: &Ray,
        t_max: f32,
        rng: &mut R,
    ) -> f32 {
        // The coarsest pieces that keep every constant piece apart: a constant piece merged
        // into a varying one would be looked up; varying ones merge as far as they go
        // (residual ratio tracking's variance, like ratio tracking's, falls as the majorant
        // loosens: docs/efficiency.md).
        ResidualRatioTracking::default()
            .with_roulette(self.roulette)
            .with_coarseness(crate::medium::Coarseness::COARSEST.keeping_constant())
            .transmittance(medium, ray, t_max, rng)
    }
}
