use super::event_probabilities::EventProbabilities;
use super::weighted::WeightedWalk;
use super::{DistanceSampler, FreeFlight};
use crate::Ray;
use crate::medium::{Coarseness, Coefficients, LookupLine, MajorantSegment, Medium};
use crate::random::standard_exponential;
use crate::track::{SegmentAction, Step, TentativeCollision, TrackVisitor, WalkEnd, walk_with};
use crate::transmittance::Control;
use crate::transmittance::thinned_delta::{ThinnedEnd, Thinning, thinned_walk};
use rand::Rng;
use std::fmt;

/// Decomposition tracking (Kutz, Habel, Li, Novak 2017): split `mu_t = mu_c + mu_r` with a
/// control extinction `mu_c` constant on each majorant piece ([`Control`], the piece's
/// minorant by default) and a residual `mu_r`, and sample the first collision of each part:
///
/// ```text
/// t_c:  the control's free flight, tau_c(0, t_c) = Int_0^t_c mu_c = e,  e ~ Exp(1)
///       (closed form over the piecewise-constant control, across pieces; no lookups)
/// t_r:  delta tracking of mu_r with the residual majorant mu_bar_r = mu_bar - mu_c,
///       a tentative collision accepted with probability mu_r / mu_bar_r
/// y  =  min(t_c, t_r)  (or an escape if both pass t_max)
/// ```
///
/// The two parts are independent Poisson processes, so `P(y > t) = exp(-tau_c) exp(-tau_r) =
/// T(0, t)` and the first collision has pdf `(mu_c + mu_r) T = mu_t T`: exactly the free
/// flight, weight `1`, for a control that is a lower bound (`0 <= mu_c <= mu_t`) under a
/// majorant that bounds. A collision of the control part is always real; the walk over the
/// residual stops at `t_c` (the walk's [`SegmentAction::SampleUntil`]), so the tentative
/// collisions past it are never drawn.
///
/// Cost: lookups only at residual tentative collisions before `y` (on average
/// `E[Int_0^y mu_bar_r dt]`), plus one lookup at `y` when the control part wins, for the
/// coefficients the [`FreeFlight`] carries (its distance needed none). On a constant piece
/// (`minorant == majorant`) the residual vanishes and the distance is pure closed form. Note
/// what that last lookup costs: the control wins with probability `E[Int_0^y mu_c dt]`, so
/// with the minorant control (`mu_bar_r + mu_c = mu_bar`) the expected lookups are
/// `E[Int_0^y mu_bar dt]`, *exactly* delta tracking's, and since `y` has the same law the
/// two samplers are then equally efficient per lookup. The saving of the paper, where a
/// control collision needs no lookup, needs the medium's albedo known without one:
/// [`with_control_albedo`](Self::with_control_albedo) gives it.
///
/// Where the control is not a lower bound (a [`Control::Blend`] or [`Control::Fixed`] above
/// `mu_t`, so `mu_r < 0`) or the majorant does not bound (`mu_r > mu_bar_r`), an acceptance
/// probability `mu_r / mu_bar_r` would leave `[0, 1]`; the residual is then weighted-tracked
/// ([`EventProbabilities::Proportional`], as [`WeightedDeltaTracking`]) with the residual
/// majorant `max(mu_bar - mu_c, mu_c - mu_min)`, which keeps the sampler unbiased but makes
/// the weights differ from `1` (and turn negative). Weight semantics are then those of
/// [`WeightedDeltaTracking`], with `mu_r` in place of `mu_t` for residual collisions and a
/// factor `1` for the control's. A piece the medium declares constant is trusted: its
/// residual is never sampled. A control below `0` is taken as `0`; the control is `0` outside
/// the pieces.
///
/// On a medium with point majorants ([`Medium::has_point_majorants`]) and a control at most
/// the coarsest piece's minorant (the default), the residual is tracked on the one coarsest
/// piece and thinned by the cells' bounds before any lookup (as
/// [`DeltaTracking`](crate::transmittance::DeltaTracking)): the same flights as under the
/// one global bound, draw for draw, with the lookups of the fine cells.
///
/// [`WeightedDeltaTracking`]: super::WeightedDeltaTracking
///
/// ```
/// use glam::Vec3;
/// use volumetrics::distance::{DecompositionTracking, DistanceSampler, FreeFlight};
/// use volumetrics::medium::Homogeneous;
/// use volumetrics::Ray;
///
/// // A constant medium: the distance is the control's closed form, t = e / mu_t.
/// let medium = Homogeneous::unbounded(0.25, 0.75).unwrap();
/// let ray = Ray::new(Vec3::ZERO, Vec3::Z).unwrap();
/// let mut rng = rand_pcg::Pcg64Mcg::new(8);
/// match DecompositionTracking::default().sample(&medium, &ray, f32::INFINITY, &mut rng) {
///     FreeFlight::Collision { t, weight, coefficients, .. } => {
///         assert!(t >= 0.0 && weight == 1.0 && coefficients.mu_t() == 1.0)
///     }
///     FreeFlight::Escape { .. } => unreachable!("an unbounded medium always collides"),
/// }
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DecompositionTracking {
    control: Control,
    control_albedo: Option<f32>,
}

/// Why a [`DecompositionTracking`] could not be built.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DecompositionTrackingError {
    /// A [`Control::Blend`] fraction outside `[0, 1]` or a [`Control::Fixed`] extinction that
    /// is negative, infinite or NaN.
    InvalidControl,
    /// A control albedo outside `[0, 1]` (or NaN).
    InvalidAlbedo,
}

impl fmt::Display for DecompositionTrackingError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            DecompositionTrackingError::InvalidControl => {
                "the control needs a blend in [0, 1] or a finite, non-negative extinction"
            }
            DecompositionTrackingError::InvalidAlbedo => "the control albedo must lie in [0, 1]",
        })
    }
}

impl std::error::Error for DecompositionTrackingError {}

impl DecompositionTracking {
    /// Decomposition tracking with the given control.
    pub fn new(control: Control) -> Result<Self, DecompositionTrackingError> {
        if control.validated().is_ok() {
            Ok(Self {
                control,
                control_albedo: None,
            })
        } else {
            Err(DecompositionTrackingError::InvalidControl)
        }
    }

    /// The same sampler for a medium that promises the single-scattering albedo `albedo`
    /// everywhere (every medium whose coefficients come from one
    /// [`DensityScale`](crate::medium::DensityScale), and [`ExponentialFog`](crate::medium::ExponentialFog)),
    /// as in Kutz et al. 2017, where the control is a medium of its own: a collision of the
    /// control part then makes **no lookup** and carries the control's coefficients
    /// `(mu_c (1 - albedo), mu_c albedo)` (their `mu_t` is `mu_c`, not `mu_t(y)`). The
    /// collision term `w [(mu_a/mu_t) Le + (mu_s/mu_t) Ls]` reads only the ratios, so it stays
    /// unbiased for media that keep the promise and is biased for media that do not;
    /// residual collisions still carry the looked-up coefficients.
    pub fn with_control_albedo(self, albedo: f32) -> Result<Self, DecompositionTrackingError> {
        if (0.0..=1.0).contains(&albedo) {
            Ok(Self {
                control_albedo: Some(albedo),
                ..self
            })
        } else {
            Err(DecompositionTrackingError::InvalidAlbedo)
        }
    }

    /// The promised albedo of [`with_control_albedo`](Self::with_control_albedo), if any.
    pub fn control_albedo(&self) -> Option<f32> {
        self.control_albedo
    }

    /// The control in use.
    pub fn control(&self) -> Control {
        self.control
    }
}

impl Default for DecompositionTracking {
    /// The minorant as control: exact, weight `1`, for media whose minorants are lower bounds.
    fn default() -> Self {
        Self {
            control: Control::Minorant,
            control_albedo: None,
        }
    }
}

/// The decomposition-tracking visitor: the control's exponential, consumed piece by piece,
/// and the weighted walk over the residual.
struct Decomposition {
    control: Control,
    /// The control on the current piece.
    mu_c: f32,
    /// Control optical depth still to go before the control's collision.
    tau_c: f32,
    /// Whether the walk was told to end at the control's collision.
    control_collision: bool,
    residual: WeightedWalk,
}

impl TrackVisitor for Decomposition {
    #[inline]
    fn enter(&mut self, segment: &MajorantSegment) -> SegmentAction {
        let mu_c = self.control.on(segment).max(0.0);
        self.mu_c = mu_c;
        let rate = segment.residual_majorant(mu_c).max(0.0);
        let tau_segment = segment.optical_depth_of(mu_c);
        if self.tau_c < tau_segment {
            // The control's free flight ends on this piece (mu_c > 0 since tau_segment > 0),
            // unless beyond the largest f32 distance (a subnormal mu_c on an infinite
            // piece): then it never ends at a representable distance.
            let t_end = segment.t_min + self.tau_c / mu_c;
            if t_end < f32::INFINITY {
                self.control_collision = true;
                return SegmentAction::SampleUntil { rate, t_end };
            }
            self.tau_c = f32::INFINITY;
        }
        self.tau_c -= tau_segment;
        if rate > 0.0 {
            SegmentAction::Sample { rate }
        } else {
            SegmentAction::Skip
        }
    }

    #[inline]
    fn collide<R: Rng + ?Sized>(&mut self, c: &TentativeCollision<'_>, _: &mut R) -> Step {
        self.residual.decide(c.coefficients.mu_t() - self.mu_c, c)
    }
}

impl<M: Medium + ?Sized> DistanceSampler<M> for DecompositionTracking {
    #[inline]
    fn sample<R: Rng + ?Sized>(
        &self,
        medium: &M,
        ray: &Ray,
        t_max: f32,
        rng: &mut R,
    ) -> FreeFlight {
        let tau_c = standard_exponential(rng);
        // On a medium with point majorants and a control at most the coarsest piece's
        // minorant, the residual is delta-tracked on that one piece, thinned by the point
        // majorants (the same decisions as under the one global bound).
        let control = self.control;
        let mut control_mu = 0.0;
        let thinned = thinned_walk(medium, ray, t_max, rng, |root| {
            let mu_c = control.on(root).max(0.0);
            control_mu = mu_c;
            let t_stop = if tau_c < root.optical_depth_of(mu_c) {
                root.t_min + tau_c / mu_c
            } else {
                f32::INFINITY
            };
            Some(Thinning { mu_c, t_stop })
        });
        match thinned {
            // No residual collision before the control's: the control's collision.
            Some(ThinnedEnd::Stopped { t }) => {
                return self.control_collision(medium, ray, t, control_mu, 1.0);
            }
            Some(end) => return end.flight(),
            None => {}
        }
        let mut state = Decomposition {
            control: self.control,
            mu_c: 0.0,
            tau_c,
            control_collision: false,
            residual: WeightedWalk::new(EventProbabilities::Proportional),
        };
        match walk_with(medium, ray, t_max, Coarseness::BALANCED, rng, &mut state) {
            // Neither a residual collision nor a dead weight: the control's collision.
            WalkEnd::Stopped { t }
                if state.control_collision
                    && state.residual.hit.is_none()
                    && state.residual.weight != 0.0 =>
            {
                self.control_collision(medium, ray, t, state.mu_c, state.residual.weight)
            }
            end => state.residual.flight(end),
        }
    }
}

impl DecompositionTracking {
    /// The collision of the control part at `t` on `ray` (control `mu_c` there): its
    /// coefficients from the control albedo where one is given, else looked up (on the
    /// medium's lookup line).
    #[inline]
    fn control_collision<M: Medium + ?Sized>(
        &self,
        medium: &M,
        ray: &Ray,
        t: f32,
        mu_c: f32,
        weight: f32,
    ) -> FreeFlight {
        let coefficients = match self.control_albedo {
            Some(albedo) => Coefficients::new(1.0 - albedo, albedo).scaled(mu_c),
            None => medium.lookup(medium.lookup_line(LookupLine::of(ray)).at(t)),
        };
        FreeFlight::Collision {
            t,
            point: ray.at(t),
            coefficients,
            weight,
        }
    }
}
