use super::{ResidualRatioTracking, Roulette, TransmittanceEstimator};
use crate::Ray;
use crate::medium::{Coarseness, Medium};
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
/// **Which pieces.** On media whose pieces are the structure (homogeneous media, slab stacks,
/// nearest-neighbour grids, procedural media) it asks for the coarsest pieces that keep every
/// constant piece apart ([`Coarseness::keeping_constant`] at [`Coarseness::COARSEST`]): a
/// constant piece stays exact, and varying cells merge as far as a majorant grid's pyramid
/// goes (the residual's ratio tracking, like ratio tracking, loses variance as its bound
/// loosens). On interpolated grids with a pyramid (trilinear, where the medium keeps point
/// majorants, [`Medium::has_point_majorants`]) the constant cells are stretches of exactly
/// flat data bordered by varying ones, and keeping them apart costs more than the lookups
/// it saves: the walk then descends the pyramid to every such border, data-dependent
/// branches at each step. Measured on the high-contrast grid of docs/efficiency.md (64^3, a
/// 16^3 majorant grid, background cells constant), against the same estimator on the
/// pyramid's root piece, same medium, same run: 8.5 lookups and 4 pieces per estimate
/// against 32 lookups and 1 piece, 8% fewer instructions, but 21% more time and 17% more
/// variance, 0.70x and 0.71x the efficiency per ns in two runs. There it asks for
/// [`Coarseness::COARSEST`] (the root: residual ratio tracking with the root's minorant as
/// control). On the smooth cloud, whose cells all vary, both choices are the root.
///
/// [`RegularTracking::with_coarseness`] overrides the choice: a trilinear grid with large
/// dense regions of one exact value (a uniform core whose `mu_t` is near the root's bound,
/// where ratio tracking's factors are near `0`) is tracked exactly there with
/// `Coarseness::COARSEST.keeping_constant()`.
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
    /// The pieces asked for (`None`: chosen by the medium, see the type's docs).
    coarseness: Option<Coarseness>,
}

impl RegularTracking {
    /// Regular tracking whose fallback on varying pieces plays roulette below the given
    /// weight (`None`: never), on the pieces the type's docs describe.
    pub fn new(roulette: Option<Roulette>) -> Self {
        Self {
            roulette,
            coarseness: None,
        }
    }

    /// The same estimator asking for majorant pieces at `coarseness` on every medium (a
    /// coarseness [`Coarseness::keeping_constant`] keeps every constant piece exact).
    pub fn with_coarseness(self, coarseness: Coarseness) -> Self {
        Self {
            coarseness: Some(coarseness),
            ..self
        }
    }

    /// The roulette of the fallback.
    pub fn roulette(&self) -> Option<Roulette> {
        self.roulette
    }

    /// The coarseness it asks `medium` for: the one set by
    /// [`RegularTracking::with_coarseness`], else [`Coarseness::COARSEST`] on media with
    /// point majorants and [`Coarseness::COARSEST`] keeping constant pieces apart on the
    /// others (the type's docs).
    pub fn coarseness_for<M: Medium + ?Sized>(&self, medium: &M) -> Coarseness {
        self.coarseness.unwrap_or(if medium.has_point_majorants() {
            Coarseness::COARSEST
        } else {
            Coarseness::COARSEST.keeping_constant()
        })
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
        ResidualRatioTracking::default()
            .with_roulette(self.roulette)
            .with_coarseness(self.coarseness_for(medium))
            .transmittance(medium, ray, t_max, rng)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::medium::Interpolation;
    use crate::scenes::high_contrast;
    use glam::Vec3;
    use rand_pcg::Pcg64Mcg;

    /// The pieces regular tracking walks, estimate for estimate from the same seed: the root
    /// on a trilinear pyramid (point majorants), the root keeping constant pieces apart on
    /// the same data interpolated nearest, and what `with_coarseness` sets on either.
    #[test]
    fn regular_tracking_walks_the_pieces_its_medium_pays_for() {
        // docs/efficiency.md's high-contrast grid: its background cells are constant.
        let trilinear = high_contrast(64).with_majorant_resolution([16; 3]).unwrap();
        let nearest = trilinear.clone().with_interpolation(Interpolation::Nearest);
        assert!(trilinear.has_point_majorants() && !nearest.has_point_majorants());
        let keep = Coarseness::COARSEST.keeping_constant();
        let regular = RegularTracking::default();
        assert_eq!(regular.coarseness_for(&trilinear), Coarseness::COARSEST);
        assert_eq!(regular.coarseness_for(&nearest), keep);
        let forced = regular.with_coarseness(keep);
        assert_eq!(forced.coarseness_for(&trilinear), keep);
        let residual = |c: Coarseness| ResidualRatioTracking::default().with_coarseness(c);
        let (mut compared, mut differ) = (0, 0);
        for i in 0..64 {
            let o = Vec3::new(
                (i % 8) as f32 / 8.0 + 0.06,
                (i / 8) as f32 / 8.0 + 0.06,
                -0.5,
            );
            let ray = Ray::new(o, Vec3::new(0.1, -0.05, 1.0)).unwrap();
            for seed in 0..8 {
                let t = |e: &dyn Fn(&mut Pcg64Mcg) -> f32| e(&mut Pcg64Mcg::new(seed));
                let same = |a: f32, b: f32| assert_eq!(a.to_bits(), b.to_bits(), "ray {i}");
                same(
                    t(&|r| regular.transmittance(&trilinear, &ray, 2.0, r)),
                    t(&|r| residual(Coarseness::COARSEST).transmittance(&trilinear, &ray, 2.0, r)),
                );
                same(
                    t(&|r| regular.transmittance(&nearest, &ray, 2.0, r)),
                    t(&|r| residual(keep).transmittance(&nearest, &ray, 2.0, r)),
                );
                same(
                    t(&|r| forced.transmittance(&trilinear, &ray, 2.0, r)),
                    t(&|r| residual(keep).transmittance(&trilinear, &ray, 2.0, r)),
                );
                // (The two walks differ on this medium: it has constant cells.)
                let kept = t(&|r| residual(keep).transmittance(&trilinear, &ray, 2.0, r));
                let root =
                    t(&|r| residual(Coarseness::COARSEST).transmittance(&trilinear, &ray, 2.0, r));
                differ += usize::from(kept.to_bits() != root.to_bits());
                compared += 1;
            }
        }
        assert_eq!(compared, 512);
        assert!(
            differ > 100,
            "only {differ} of 512 estimates tell the walks apart"
        );
    }
}
