//! Single scattering from a point light: transmittance sampling, equiangular sampling, and
//! their combination by multiple importance sampling (Veach and Guibas 1995), in any medium.

use super::{DistanceSampler, Equiangular, FreeFlight};
use crate::Ray;
use crate::medium::{LookupLine, MajorantSegment, Medium};
use crate::phase::PhaseFunction;
use crate::random::uniform;
use crate::transmittance::{Control, TransmittanceEstimator};
use glam::Vec3;
use rand::Rng;
use std::fmt;

/// An isotropic point light: radiant intensity `I` at a position, so the radiance it sends
/// to a point at distance `r` through transmittance `T` is `I T / r^2` (per unit solid angle
/// at the light, a delta in direction at the receiver).
///
/// ```
/// use glam::Vec3;
/// use volumetrics::distance::PointLight;
///
/// let light = PointLight::new(Vec3::new(0.0, 1.0, 0.0), 10.0).unwrap();
/// assert_eq!(light.intensity(), 10.0);
/// assert!(PointLight::new(Vec3::ZERO, -1.0).is_err());
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PointLight {
    position: Vec3,
    intensity: f32,
}

/// Why a [`PointLight`] could not be built.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PointLightError {
    /// The position has a NaN or infinite component.
    NonFinitePosition,
    /// The intensity is negative, NaN or infinite.
    InvalidIntensity,
}

impl fmt::Display for PointLightError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            PointLightError::NonFinitePosition => "light position is not finite",
            PointLightError::InvalidIntensity => "light intensity must be finite and non-negative",
        })
    }
}

impl std::error::Error for PointLightError {}

impl PointLight {
    /// A point light at `position` with intensity `intensity >= 0`.
    pub fn new(position: Vec3, intensity: f32) -> Result<Self, PointLightError> {
        if !position.is_finite() {
            return Err(PointLightError::NonFinitePosition);
        }
        if !(intensity.is_finite() && intensity >= 0.0) {
            return Err(PointLightError::InvalidIntensity);
        }
        Ok(Self {
            position,
            intensity,
        })
    }

    /// The position.
    #[inline]
    pub fn position(&self) -> Vec3 {
        self.position
    }

    /// The intensity `I`.
    #[inline]
    pub fn intensity(&self) -> f32 {
        self.intensity
    }

    /// One unbiased estimate of the in-scattered radiance `Ls` at `point` toward the camera
    /// of a ray with direction `d` (propagation direction):
    /// `f_p(-w_l, -d) I T(point, light) / r^2`, with `w_l` the unit direction to the light and
    /// `T` estimated by `shadow` along the shadow ray. `0` at the light itself (`r = 0`, a
    /// set of measure zero along any ray, so no bias) and for a zero intensity (no lookups).
    ///
    /// The phase function is evaluated with propagation directions, as the crate defines
    /// it: light arriving along `-w_l` (from the light) scatters into `-d` (toward the
    /// camera), so `f_p(-w_l, -d)`, of cosine `dot(w_l, d)`.
    pub fn in_scattered<M, E, P, R>(
        &self,
        medium: &M,
        shadow: &E,
        phase: &P,
        d: Vec3,
        point: Vec3,
        rng: &mut R,
    ) -> f32
    where
        M: Medium + ?Sized,
        E: TransmittanceEstimator<M>,
        P: PhaseFunction + ?Sized,
        R: Rng + ?Sized,
    {
        let to_light = self.position - point;
        let r2 = to_light.length_squared();
        if self.intensity == 0.0 || r2 == 0.0 || !r2.is_finite() {
            return 0.0;
        }
        let r = r2.sqrt();
        let w_l = (to_light / r).normalize();
        let f_p = phase.eval(-w_l, -d);
        if f_p == 0.0 {
            return 0.0;
        }
        let shadow_ray = Ray::from_unit(point, w_l);
        f_p * self.intensity * shadow.transmittance(medium, &shadow_ray, r, rng) / r2
    }
}

/// How distances along the camera ray are chosen for the single-scattering integral.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LightStrategy {
    /// Transmittance sampling only: a free flight (`y ~ mu_t T`), estimate
    /// `w_flight (mu_s / mu_t)(y) Ls(y)`. No transmittance estimate needed.
    Transmittance,
    /// Equiangular sampling only: `t ~ p_eq`, estimate `mu_s(t) T_hat(0, t) Ls(t) / p_eq(t)`.
    Equiangular,
    /// One-sample MIS: equiangular with this probability `c_eq` in `(0, 1)`, else
    /// transmittance sampling; one distance per estimate.
    OneSample {
        /// The probability `c_eq` of choosing the equiangular strategy.
        equiangular_probability: f32,
    },
    /// Two-sample MIS: one distance from each strategy, both weighted.
    TwoSample,
}

/// The MIS heuristic (Veach and Guibas 1995) for the weights of the two strategies.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum MisHeuristic {
    /// `w_i = c_i p_i / sum_j c_j p_j`.
    #[default]
    Balance,
    /// `w_i = (c_i p_i)^2 / sum_j (c_j p_j)^2` (exponent 2).
    Power,
}

/// The MIS weights of the two strategies at one distance; they sum to one.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MisWeights {
    /// The weight of the transmittance-sampling strategy.
    pub transmittance: f32,
    /// The weight of the equiangular strategy.
    pub equiangular: f32,
}

/// The weights of `heuristic` for the effective densities `a = c_tr p_tr` and
/// `b = c_eq p_eq` at one distance (`c_i` the one-sample probabilities, or the sample counts
/// `n_i` of the multi-sample form). Computed from the ratio of the smaller to the larger,
/// so neither overflow nor underflow can make them NaN; they sum to one (in f32, to the
/// rounding of one of them). Where both densities are zero the transmittance weight is `1`:
/// `p_eq = 0` means outside the equiangular segment (where the integrand is zero) or
/// equiangular sampling unavailable, and then transmittance sampling must carry the whole
/// integral (see [`SingleScattering`]); a zero proxy with `p_eq > 0` gives equiangular
/// weight `1`, and that strategy samples there.
///
/// ```
/// use volumetrics::distance::{mis_weights, MisHeuristic};
///
/// let w = mis_weights(MisHeuristic::Balance, 1.0, 3.0);
/// assert_eq!((w.transmittance, w.equiangular), (0.25, 0.75));
/// let w = mis_weights(MisHeuristic::Power, 1.0, 3.0);
/// assert_eq!((w.transmittance, w.equiangular), (0.1, 0.9));
/// ```
pub fn mis_weights(heuristic: MisHeuristic, a: f64, b: f64) -> MisWeights {
    debug_assert!(a >= 0.0 && b >= 0.0, "densities are non-negative");
    let (a, b) = (a.max(0.0), b.max(0.0));
    if !(a > 0.0 || b > 0.0) {
        return MisWeights {
            transmittance: 1.0,
            equiangular: 0.0,
        };
    }
    // The share of the smaller one, from the ratio r = small / large in [0, 1].
    let share = |r: f64| match heuristic {
        MisHeuristic::Balance => r / (1.0 + r),
        MisHeuristic::Power => r * r / (1.0 + r * r),
    };
    if a >= b {
        let s = share(if a.is_finite() { b / a } else { 0.0 });
        MisWeights {
            transmittance: (1.0 - s) as f32,
            equiangular: s as f32,
        }
    } else {
        let s = share(if b.is_finite() { a / b } else { 0.0 });
        MisWeights {
            transmittance: s as f32,
            equiangular: (1.0 - s) as f32,
        }
    }
}

/// A deterministic stand-in for the collision density `p_tr(t) = mu_t(t) T(0, t)` of
/// transmittance sampling, for MIS weights:
///
/// ```text
/// q_tr(t) = mu_t(x(t)) exp(-tau_c(0, t)),   tau_c(0, t) = sum over majorant pieces of mu_c |piece n [0, t]|
/// ```
///
/// with `mu_t(x(t))` the extinction at the point (the lookup the integrator made anyway,
/// passed in) and `mu_c = control.on(piece)` the control extinction of each majorant piece.
/// On constant pieces (`minorant == majorant`, every homogeneous medium) it is exact for
/// [`Control::Minorant`] and [`Control::Blend`]; elsewhere it approximates `p_tr`, which only
/// costs variance (see [`SingleScattering`]). One majorant query, no lookups. In f64.
pub fn transmittance_pdf_proxy<M: Medium + ?Sized>(
    medium: &M,
    ray: &Ray,
    t: f32,
    mu_t: f32,
    control: Control,
) -> f64 {
    if mu_t.is_nan() || mu_t <= 0.0 {
        return 0.0;
    }
    f64::from(mu_t) * (-proxy_optical_depth(medium.majorants(ray, 0.0, t), t, control)).exp()
}

/// `tau_c(0, t)`: the control optical depth of the pieces up to `t`, summed in piece order
/// (the same arithmetic whether the pieces come from the medium or from a [`Span`]).
fn proxy_optical_depth(
    pieces: impl Iterator<Item = MajorantSegment>,
    t: f32,
    control: Control,
) -> f64 {
    let mut tau = 0.0f64;
    for piece in pieces {
        if piece.t_min >= t {
            break;
        }
        let (a, b) = (piece.t_min.max(0.0), piece.t_max.min(t));
        if b > a {
            let mu_c = f64::from(control.on(&piece));
            if mu_c != 0.0 {
                tau += mu_c * (f64::from(b) - f64::from(a));
            }
        }
    }
    tau
}

/// Majorant pieces kept from one pass over the camera ray, so the proxy at the sampled
/// distances costs no second walk of a majorant grid (a DDA pass costs about as much as a
/// free flight). Rays with more pieces than fit fall back on fresh queries.
const KEPT_PIECES: usize = 64;

/// The span of the majorant pieces of `[0, t_max]`, and the pieces themselves.
struct Span {
    t0: f32,
    t1: f32,
    pieces: [MajorantSegment; KEPT_PIECES],
    len: usize,
    complete: bool,
}

impl Span {
    /// One pass over the pieces; `None` when there are none (vacuum along the ray).
    fn scan<M: Medium + ?Sized>(medium: &M, ray: &Ray, t_max: f32) -> Option<Self> {
        let empty = MajorantSegment {
            t_min: 0.0,
            t_max: 0.0,
            majorant: 0.0,
            minorant: 0.0,
        };
        let mut span = Span {
            t0: 0.0,
            t1: 0.0,
            pieces: [empty; KEPT_PIECES],
            len: 0,
            complete: true,
        };
        let mut first = None;
        let mut last = empty;
        for piece in medium.majorants(ray, 0.0, t_max) {
            first.get_or_insert(piece);
            last = piece;
            if span.len < KEPT_PIECES {
                span.pieces[span.len] = piece;
                span.len += 1;
            } else {
                span.complete = false;
            }
        }
        let first = first?;
        span.t0 = first.t_min.max(0.0);
        span.t1 = last.t_max.min(t_max);
        Some(span)
    }

    /// [`transmittance_pdf_proxy`] from the kept pieces (the same sum, over the pieces of
    /// `[0, t_max]` cut at `t`).
    fn proxy<M: Medium + ?Sized>(
        &self,
        medium: &M,
        ray: &Ray,
        t: f32,
        mu_t: f32,
        control: Control,
    ) -> f64 {
        if mu_t.is_nan() || mu_t <= 0.0 {
            return 0.0;
        }
        let tau = if self.complete {
            proxy_optical_depth(self.pieces[..self.len].iter().copied(), t, control)
        } else {
            proxy_optical_depth(medium.majorants(ray, 0.0, t), t, control)
        };
        f64::from(mu_t) * (-tau).exp()
    }
}

/// One strategy's part of a [`ScatteringEstimate`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Contribution {
    /// The sampled distance.
    pub t: f32,
    /// Its MIS weight (`1` for a strategy used alone).
    pub weight: f32,
    /// The term added to the estimate (weight included).
    pub value: f32,
}

/// One single-scattering estimate and its parts.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ScatteringEstimate {
    /// The estimate of `Int_0^t_max T(0, t) mu_s(t) Ls(t) dt`: the sum of the parts.
    pub value: f32,
    /// The transmittance-sampling part, `None` when that strategy was not used or its
    /// flight escaped.
    pub transmittance: Option<Contribution>,
    /// The equiangular part, `None` when that strategy was not used or not available (no
    /// medium along the ray, or the light on the segment).
    pub equiangular: Option<Contribution>,
}

/// Why a [`SingleScattering`] could not be built.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SingleScatteringError {
    /// The one-sample equiangular probability is not in `(0, 1)`.
    InvalidProbability,
    /// The proxy control is a blend outside `[0, 1]` or a fixed extinction that is negative,
    /// NaN or infinite.
    InvalidControl,
}

impl fmt::Display for SingleScatteringError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            SingleScatteringError::InvalidProbability => {
                "the equiangular probability must lie strictly between 0 and 1"
            }
            SingleScatteringError::InvalidControl => {
                "the proxy control must be a blend in [0, 1] or a finite non-negative extinction"
            }
        })
    }
}

impl std::error::Error for SingleScatteringError {}

/// Single scattering from a point light along a camera ray, by transmittance sampling,
/// equiangular sampling ([`Equiangular`], Kulla and Fajardo 2012) or both combined by
/// multiple importance sampling (Veach and Guibas 1995), in any [`Medium`]:
///
/// ```text
/// L_ss = Int_0^t_max T(0, t) mu_s(t) Ls(t) dt,    Ls(t) = f_p I T(x(t), light) / r(t)^2 (a point light)
/// ```
///
/// **Strategies.** Transmittance sampling draws `y` with a free flight (`flight`, e.g.
/// [`DeltaFlight`](super::DeltaFlight)): its collision density is `p_tr = mu_t T`, which in
/// a heterogeneous medium is *not known* (only sampled), but its estimate
/// `w_fl (mu_s / mu_t)(y) Ls(y)` does not need it (`T` cancels). Equiangular sampling draws
/// `t ~ p_eq` over the part of the ray the majorant pieces cover; its estimate
/// `mu_s(t) T_hat(0, t) Ls(t) / p_eq(t)` needs a transmittance estimate `T_hat` (from
/// `transmittance`, independent of everything else given `t`). The same estimator also
/// estimates the shadow transmittance in [`SingleScattering::point_light`].
///
/// **MIS with an unknown pdf, unbiased.** MIS weights need only be non-negative functions of
/// `t` that sum to one wherever the integrand is non-zero, and vanish where their strategy
/// cannot sample (Veach 1997, ch. 9). So they are computed from a *deterministic proxy*
/// `q_tr(t)` of `p_tr` ([`transmittance_pdf_proxy`]: the extinction at `t` times the
/// exponential of the majorant pieces' control optical depth; exact in homogeneous media)
/// and the exact `p_eq`: `w_tr = h(c_tr q_tr, c_eq p_eq)`, `w_eq = 1 - w_tr`
/// ([`mis_weights`]). For any integrable `g`, the flight's contract
/// `E[w_fl g(y); collision] = Int mu_t T g` gives, with `g = w_tr (mu_s/mu_t) Ls`,
/// `E[transmittance part] = Int w_tr T mu_s Ls`, whatever `p_tr` is; and
/// `E[equiangular part | t] = w_eq mu_s T Ls / p_eq` because `T_hat` and the `Ls` estimate
/// are independent and unbiased given `t`, so `E = Int w_eq T mu_s Ls`. The parts add to
/// `Int (w_tr + w_eq) T mu_s Ls = L_ss`, exactly. (An *estimate* `T_hat` inside a weight
/// would make the weights random and correlated with the integrand, and the sum biased: this
/// type never does that.) With the one-sample form each part is also divided by its choice
/// probability `c_i`, and the same argument holds term by term. A worse proxy only costs
/// variance; where it is exact (homogeneous media: `p_tr = mu_t exp(-mu_t t)`) the weights
/// are the textbook ones. The flight's escape (mass `T(0, t_max)`) adds nothing to `L_ss`
/// and needs no weight: MIS acts on the collision density alone.
///
/// **Requirements.** The flight's collision coefficients must be the medium's at the point
/// (true of every sampler in [`crate::distance`] except
/// `DecompositionTracking::with_control_albedo`, whose magnitudes would make the proxy, and
/// so the weights, random). The equiangular segment is the span of the majorant pieces over
/// `[0, t_max]`, which contains every point where `mu_s` can be non-zero; an infinite span
/// (an unbounded medium, `t_max = inf`) is fine. When the light lies exactly on that segment
/// the integral diverges, equiangular sampling is unavailable (`p_eq = 0`), and every
/// strategy falls back on transmittance sampling with weight one (its estimates are finite;
/// their mean is not).
///
/// **Cost** per estimate: transmittance sampling, one free flight (its lookups) and one
/// shadow transmittance; equiangular, one majorant query, one lookup, one camera `T_hat(0,
/// t)` and one shadow transmittance; one-sample MIS, one of the two plus a majorant query
/// for the proxy; two-sample MIS, both, plus two proxy queries. Chromatic media: keep the
/// weights scalar (they are functions of the pdfs actually sampled from: a hero channel's or
/// a channel-averaged `p_tr`) and make `Ls`, `mu_s` and `T_hat` vectors.
///
/// ```
/// use glam::Vec3;
/// use volumetrics::distance::{DeltaFlight, LightStrategy, PointLight, SingleScattering};
/// use volumetrics::medium::Homogeneous;
/// use volumetrics::phase::Isotropic;
/// use volumetrics::transmittance::Analytic;
/// use volumetrics::Ray;
///
/// let fog = Homogeneous::unbounded(0.05, 0.2).unwrap();
/// let ray = Ray::new(Vec3::ZERO, Vec3::X).unwrap();
/// let light = PointLight::new(Vec3::new(3.0, 0.2, 0.0), 1.0).unwrap();
/// let mis = SingleScattering::new(LightStrategy::TwoSample, DeltaFlight, Analytic).unwrap();
/// let mut rng = rand_pcg::Pcg64Mcg::new(3);
/// let n = 20_000;
/// let mean = (0..n)
///     .map(|_| mis.point_light(&fog, &ray, 10.0, &light, &Isotropic, &mut rng).value as f64)
///     .sum::<f64>() / n as f64;
/// // Int_0^10 mu_s e^{-mu_t t} e^{-mu_t r} I / (4 pi r^2) dt = 0.10259 by quadrature (most
/// // of it from near the light, where equiangular sampling puts its distances).
/// assert!((mean - 0.10259).abs() < 0.003, "{mean}");
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SingleScattering<D, E> {
    strategy: LightStrategy,
    heuristic: MisHeuristic,
    proxy: Control,
    flight: D,
    transmittance: E,
}

impl<D, E> SingleScattering<D, E> {
    /// The estimator with a strategy, a free-flight sampler for transmittance sampling and a
    /// transmittance estimator (for the equiangular strategy's `T_hat(0, t)` and the shadow
    /// rays); the balance heuristic and the proxy control `Control::Blend(0.5)`.
    pub fn new(
        strategy: LightStrategy,
        flight: D,
        transmittance: E,
    ) -> Result<Self, SingleScatteringError> {
        if let LightStrategy::OneSample {
            equiangular_probability: c,
        } = strategy
        {
            if !(c > 0.0 && c < 1.0) {
                return Err(SingleScatteringError::InvalidProbability);
            }
        }
        Ok(Self {
            strategy,
            heuristic: MisHeuristic::Balance,
            proxy: Control::Blend(0.5),
            flight,
            transmittance,
        })
    }

    /// The same estimator with another MIS heuristic.
    pub fn with_heuristic(self, heuristic: MisHeuristic) -> Self {
        Self { heuristic, ..self }
    }

    /// The same estimator with another control for the proxy optical depth
    /// ([`transmittance_pdf_proxy`]).
    pub fn with_proxy(self, proxy: Control) -> Result<Self, SingleScatteringError> {
        let valid = match proxy {
            Control::Minorant => true,
            Control::Blend(f) => (0.0..=1.0).contains(&f),
            Control::Fixed(mu) => mu.is_finite() && mu >= 0.0,
        };
        if !valid {
            return Err(SingleScatteringError::InvalidControl);
        }
        Ok(Self { proxy, ..self })
    }

    /// The strategy.
    pub fn strategy(&self) -> LightStrategy {
        self.strategy
    }

    /// The MIS heuristic.
    pub fn heuristic(&self) -> MisHeuristic {
        self.heuristic
    }

    /// The proxy control.
    pub fn proxy(&self) -> Control {
        self.proxy
    }

    /// One estimate of the single scattering from `light` along `ray` over `[0, t_max]`,
    /// seen through `phase` (see [`PointLight::in_scattered`]).
    pub fn point_light<M, P, R>(
        &self,
        medium: &M,
        ray: &Ray,
        t_max: f32,
        light: &PointLight,
        phase: &P,
        rng: &mut R,
    ) -> ScatteringEstimate
    where
        M: Medium + ?Sized,
        D: DistanceSampler<M>,
        E: TransmittanceEstimator<M>,
        P: PhaseFunction + ?Sized,
        R: Rng + ?Sized,
    {
        let d = ray.direction();
        self.estimate(
            medium,
            ray,
            t_max,
            light.position(),
            |point, rng: &mut R| {
                light.in_scattered(medium, &self.transmittance, phase, d, point, rng)
            },
            rng,
        )
    }

    /// One estimate of `Int_0^t_max T(0, t) mu_s(t) Ls(t) dt` for any in-scattered radiance
    /// `Ls`: `in_scattered(point, rng)` must return an unbiased estimate of `Ls` at `point`
    /// (toward the camera), drawn with the generator it is given. `light` is where the
    /// equiangular strategy aims: an area light's point, drawn before this call and
    /// independently of it, works too (the argument above holds given that point). A
    /// non-finite `light` makes the equiangular strategy unavailable, as a light on the
    /// segment does.
    pub fn estimate<M, R, F>(
        &self,
        medium: &M,
        ray: &Ray,
        t_max: f32,
        light: Vec3,
        mut in_scattered: F,
        rng: &mut R,
    ) -> ScatteringEstimate
    where
        M: Medium + ?Sized,
        D: DistanceSampler<M>,
        E: TransmittanceEstimator<M>,
        R: Rng + ?Sized,
        F: FnMut(Vec3, &mut R) -> f32,
    {
        debug_assert!(t_max >= 0.0, "t_max must be non-negative");
        let (c_tr, c_eq, use_tr, use_eq) = match self.strategy {
            LightStrategy::Transmittance => (1.0, 0.0, true, false),
            LightStrategy::Equiangular => (0.0, 1.0, false, true),
            LightStrategy::TwoSample => (1.0, 1.0, true, true),
            LightStrategy::OneSample {
                equiangular_probability: c,
            } => {
                let eq = uniform(rng) < c;
                (1.0 - c, c, !eq, eq)
            }
        };
        let mis = c_tr > 0.0 && c_eq > 0.0;
        // Equiangular sampling needs its segment, the span of the majorant pieces (where
        // mu_s can be non-zero), whenever it samples or MIS weighs with it; the pieces are
        // kept for the proxy.
        let span = if use_eq || mis {
            Span::scan(medium, ray, t_max)
        } else {
            None
        };
        let equiangular = span
            .as_ref()
            .and_then(|s| Equiangular::new(ray, light, s.t0, s.t1).ok());
        let weights = |t: f32, mu_t: f32| -> MisWeights {
            let p_eq = equiangular.map_or(0.0, |e| e.pdf_f64(t));
            let q_tr = span
                .as_ref()
                .map_or(0.0, |s| s.proxy(medium, ray, t, mu_t, self.proxy));
            mis_weights(
                self.heuristic,
                f64::from(c_tr) * q_tr,
                f64::from(c_eq) * p_eq,
            )
        };
        let mut out = ScatteringEstimate::default();
        if use_tr {
            if let FreeFlight::Collision {
                t,
                point,
                coefficients,
                weight,
            } = self.flight.sample(medium, ray, t_max, rng)
            {
                let w = if mis {
                    weights(t, coefficients.mu_t()).transmittance
                } else {
                    1.0
                };
                let albedo = coefficients.albedo();
                let value = if w > 0.0 && albedo > 0.0 {
                    // The one-sample form divides by the choice probability; with the
                    // equiangular strategy unavailable its weight is 1 and c_tr stays.
                    w * weight * albedo * in_scattered(point, rng) / c_tr
                } else {
                    0.0
                };
                out.transmittance = Some(Contribution {
                    t,
                    weight: w,
                    value,
                });
            }
        }
        if use_eq {
            if let Some(eq) = equiangular {
                let s = eq.sample(uniform(rng));
                let point = ray.at(s.t);
                let c = medium.lookup(medium.lookup_line(LookupLine::of(ray)).at(s.t));
                let w = if mis {
                    weights(s.t, c.mu_t()).equiangular
                } else {
                    1.0
                };
                let value = if w > 0.0 && c.mu_s > 0.0 && s.pdf > 0.0 {
                    let t_hat = self.transmittance.transmittance(medium, ray, s.t, rng);
                    if t_hat != 0.0 {
                        let f = f64::from(w * c.mu_s * t_hat * in_scattered(point, rng));
                        (f / (f64::from(c_eq) * eq.pdf_f64(s.t))) as f32
                    } else {
                        0.0
                    }
                } else {
                    0.0
                };
                out.equiangular = Some(Contribution {
                    t: s.t,
                    weight: w,
                    value,
                });
            }
        }
        out.value =
            out.transmittance.map_or(0.0, |c| c.value) + out.equiangular.map_or(0.0, |c| c.value);
        out
    }
}
