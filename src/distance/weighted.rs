use super::event_probabilities::{Event, EventProbabilities};
use super::{DistanceSampler, FreeFlight};
use crate::Ray;
use crate::medium::{Coarseness, Coefficients, Medium};
use crate::track::{Step, TentativeCollision, TrackVisitor, WalkEnd, walk_with};
use crate::transmittance::thinned_delta::thinned_delta;
use glam::Vec3;
use rand::Rng;
use std::fmt;

/// Weighted delta tracking: the null-collision free-flight sampler with free event
/// probabilities (Galtier et al. 2013; Kutz, Habel, Li, Novak 2017; the null-scattering path
/// integral of Miller, Georgiev, Jarosz 2019), unbiased for majorants that do **not** bound
/// `mu_t`.
///
/// Writing the RTE as `dL/dt = -mu_bar L + mu_n L + mu_a Le + mu_s Ls` with `mu_n = mu_bar -
/// mu_t` (any `mu_bar > 0`; `mu_n < 0` where `mu_bar < mu_t`) gives, on a piece,
///
/// ```text
/// L(0) = Int_0^z mu_bar e^{-mu_bar y} [ (mu_t/mu_bar) S(y) + (mu_n/mu_bar) L(y) ] dy + e^{-mu_bar z} Lo,
/// S = (mu_a/mu_t) Le + (mu_s/mu_t) Ls.
/// ```
///
/// The walk draws tentative collisions with rate `mu_bar` (the piece's majorant) and at each
/// chooses real with probability `P_c` or null with `P_n = 1 - P_c` ([`EventProbabilities`];
/// by default `P_c = |mu_t| / (|mu_t| + |mu_n|)`). **Weight semantics**: with `x_1..x_k` the
/// null collisions before the walk ends,
///
/// ```text
/// collision at y:  w = prod_i [(mu_n(x_i)/mu_bar) / P_n(x_i)] * (mu_t(y)/mu_bar) / P_c(y)
/// escape:          w = prod_i [(mu_n(x_i)/mu_bar) / P_n(x_i)]
/// ```
///
/// so that `E[w; collision in dy] = mu_t(y) T(0, y) dy` and `E[w; escape] = T(0, t_max)`: for
/// any `f`, `g`, `E[w f(y) on collision, w g on escape] = Int_0^z mu_t T f dy + T(z) g`. With
/// `f = S` that is the crate's estimator (collision term `w S(y)`, escape term `w Lo`, see
/// [`crate::distance`]), unbiased. `w` is signed; the coefficients returned are the ones at
/// `y`, so [`FreeFlight::event`] still draws scatter with probability `mu_s / mu_t`.
///
/// Where the majorant bounds (`0 <= mu_t <= mu_bar`) the default probabilities are delta
/// tracking's, `P_c = mu_t / mu_bar`, every factor is exactly `1`, and the sampler makes the
/// same draws and returns the same flights as [`DeltaFlight`](super::DeltaFlight) (on a
/// medium with point majorants it is `DeltaFlight`'s thinned walk). Where it does not, every
/// event under the default rule has factor magnitude `(2 mu_t - mu_bar) / mu_bar > 1` and a
/// null one flips the sign.
///
/// Requirements and failure modes: the majorant must be positive wherever `mu_t > 0` (no
/// tentative collision is ever drawn on a piece of zero majorant, so such a piece is taken as
/// vacuum). Under a non-bounding majorant the weights' moments grow with distance: on a
/// constant `mu_t` with `mu_bar = k mu_t`, `k < 1`, the default rule gives, over optical depth
/// `tau`, `E[|w|; escape] = exp(-(2k - 1) tau)` and `E[w^2; escape] = exp((2 - 3k) tau / k)`:
/// the first moment is finite over an infinite distance only for `k > 1/2`, the variance only
/// for `k > 2/3`. A weight that overflows `f32` ends the flight as an escape of weight `0` (a
/// bias, met only far past those limits). Cost: one lookup per tentative collision, as delta
/// tracking; no extra lookup for the returned coefficients.
///
/// ```
/// use glam::Vec3;
/// use volumetrics::distance::{DistanceSampler, EventProbabilities, WeightedDeltaTracking};
/// use volumetrics::medium::{DensityScale, Procedural};
/// use volumetrics::{Aabb, Ray};
///
/// // A linear ramp d(x) = x across the unit box, sigma_t = 2: T = exp(-1) along the x axis.
/// let ramp = Procedural::new(|p: Vec3| p.x, Aabb::UNIT, 1.0, DensityScale::new(0.0, 2.0).unwrap())
///     .unwrap();
/// let ray = Ray::new(Vec3::new(-1.0, 0.5, 0.5), Vec3::X).unwrap();
/// let sampler = WeightedDeltaTracking::new(EventProbabilities::Fixed(0.5)).unwrap();
/// let mut rng = rand_pcg::Pcg64Mcg::new(4);
/// let n = 20_000;
/// let escape: f32 = (0..n)
///     .map(|_| sampler.sample(&ramp, &ray, 3.0, &mut rng))
///     .filter(|flight| flight.escaped())
///     .map(|flight| flight.weight())
///     .sum::<f32>() / n as f32;
/// assert!((escape - (-1.0f32).exp()).abs() < 0.03);
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WeightedDeltaTracking {
    probabilities: EventProbabilities,
}

/// Why a [`WeightedDeltaTracking`] could not be built.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WeightedDeltaTrackingError {
    /// A fixed collision probability outside `(0, 1)` (or NaN).
    InvalidProbability,
}

impl fmt::Display for WeightedDeltaTrackingError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            WeightedDeltaTrackingError::InvalidProbability => {
                "a fixed collision probability must lie strictly between 0 and 1"
            }
        })
    }
}

impl std::error::Error for WeightedDeltaTrackingError {}

impl WeightedDeltaTracking {
    /// Weighted delta tracking choosing events with `probabilities`.
    pub fn new(probabilities: EventProbabilities) -> Result<Self, WeightedDeltaTrackingError> {
        if probabilities.is_valid() {
            Ok(Self { probabilities })
        } else {
            Err(WeightedDeltaTrackingError::InvalidProbability)
        }
    }

    /// The event probabilities in use.
    pub fn probabilities(&self) -> EventProbabilities {
        self.probabilities
    }
}

/// The running state of a weighted null-collision flight: the product of event factors and
/// the accepted real collision. Weighted delta tracking drives it with `mu = mu_t`,
/// decomposition tracking with the residual `mu = mu_t - mu_c`.
#[derive(Clone, Copy, Debug)]
pub(crate) struct WeightedWalk {
    probabilities: EventProbabilities,
    pub(crate) weight: f32,
    pub(crate) hit: Option<(Vec3, Coefficients)>,
}

impl WeightedWalk {
    pub(crate) fn new(probabilities: EventProbabilities) -> Self {
        Self {
            probabilities,
            weight: 1.0,
            hit: None,
        }
    }

    /// Decide the tentative collision `c`, whose real coefficient is `mu`.
    #[inline]
    pub(crate) fn decide(&mut self, mu: f32, c: &TentativeCollision<'_>) -> Step {
        match self.probabilities.choose(mu, c.rate, c.u) {
            Event::Real(factor) => {
                self.weight *= factor;
                self.hit = Some((c.point, c.coefficients));
                Step::Stop
            }
            Event::Null(factor) => {
                self.weight *= factor;
                if self.weight != 0.0 && self.weight.is_finite() {
                    Step::Continue
                } else {
                    // Nothing left to carry (or an overflow): end as a zero-weight escape.
                    self.weight = 0.0;
                    Step::Stop
                }
            }
        }
    }

    /// The flight once the walk ended at `end`: the accepted collision, or an escape.
    #[inline]
    pub(crate) fn flight(&self, end: WalkEnd) -> FreeFlight {
        match (end, self.hit) {
            (WalkEnd::Stopped { t }, Some((point, coefficients))) => FreeFlight::Collision {
                t,
                point,
                coefficients,
                weight: self.weight,
            },
            // Beyond the budget: absorbed (`crate::track`'s budget).
            (WalkEnd::Exhausted { .. }, _) => FreeFlight::Escape { weight: 0.0 },
            _ => FreeFlight::Escape {
                weight: self.weight,
            },
        }
    }
}

impl TrackVisitor for WeightedWalk {
    #[inline]
    fn collide<R: Rng + ?Sized>(&mut self, c: &TentativeCollision<'_>, _: &mut R) -> Step {
        self.decide(c.coefficients.mu_t(), c)
    }
}

impl<M: Medium + ?Sized> DistanceSampler<M> for WeightedDeltaTracking {
    #[inline]
    fn sample<R: Rng + ?Sized>(
        &self,
        medium: &M,
        ray: &Ray,
        t_max: f32,
        rng: &mut R,
    ) -> FreeFlight {
        // Proportional probabilities under a bounding majorant are delta tracking's (unit
        // factors), so the thinned walk applies as it does to `DeltaFlight`.
        if self.probabilities == EventProbabilities::Proportional {
            if let Some(end) = thinned_delta(medium, ray, t_max, rng) {
                return end.flight();
            }
        }
        let mut state = WeightedWalk::new(self.probabilities);
        let end = walk_with(medium, ray, t_max, Coarseness::BALANCED, rng, &mut state);
        state.flight(end)
    }
}
