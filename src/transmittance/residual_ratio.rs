use super::ratio::RatioProduct;
use super::{Roulette, TransmittanceEstimator};
use crate::Ray;
use crate::medium::{Coarseness, MajorantSegment, Medium};
use crate::track::{SegmentAction, Step, TentativeCollision, TrackVisitor, WalkEnd, walk_with};
use rand::Rng;
use std::fmt;

/// The control extinction `mu_c` residual ratio tracking uses on a majorant piece.
///
/// **The safe choice is the default, [`Control::Minorant`]**: factors in `[0, 1]`, estimates
/// in `[0, 1]`, and no variance where `mu_t` sits at the minorant. A control above the
/// minorant lets factors exceed `1`, and the variance then grows *exponentially* with the
/// residual optical depth: where `mu_t` stays near its minorant over a piece of bounds
/// `[mu_min, mu_bar]` and length `L`, `Blend(f)` (`f <= 1/2`) has the relative variance
/// `exp(d f^2 / (1 - f)) - 1` per estimate, `d = (mu_bar - mu_min) L`, summed over the
/// pieces (the minorant control: `0`). For `Blend(0.5)` that is `exp(d / 2) - 1`: a
/// relative standard deviation of 2.5 at `d = 4`, 12 at `d = 10`, 150 at `d = 20`, and a
/// tail so heavy that sample means are unreliable well before. **`Blend(0.5)` is unusable
/// once `Int (mu_bar - mu_min)` along the ray exceeds about 10**: coarse majorant pieces
/// over high-contrast media (a shell of `mu_t = 1000` under one piece gave a mean of 0.0012
/// for `T = 0.987` over 50,000 estimates). It pays only on fine majorant grids, where `d` per
/// ray is small (docs/estimators.md, "Choosing the control").
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Control {
    /// `mu_c = minorant`: a lower bound, so every ratio factor lies in `[0, 1]`. The default.
    Minorant,
    /// `mu_c = minorant + f (majorant - minorant)` for a given `f` in `[0, 1]`; `0.5` is the
    /// midpoint, which halves the residual rate but lets factors reach `2` (see the type's
    /// docs for when that is unusable, in numbers).
    Blend(f32),
    /// The same `mu_c` on every piece, whatever its bounds (e.g. a mean density). A value
    /// above the true extinction is still unbiased; factors then exceed `1`.
    Fixed(f32),
}

/// Residual ratio tracking (Novak, Selle, Jarosz 2014): split `mu_t = mu_c + mu_r` with a
/// control `mu_c` constant on each majorant piece, take the control part in closed form and
/// ratio-track the residual:
///
/// ```text
/// T = exp(-tau_c) T_r,   tau_c = Int mu_c dt,
/// T_r ~ prod_i (1 - (mu_t(x_i) - mu_c) / mu_bar_r),   mu_bar_r = max(mu_bar - mu_c, mu_c - mu_min)
/// ```
///
/// `mu_bar_r` bounds `|mu_t - mu_c|` on the piece (`mu_min` its minorant), so factors lie in
/// `[0, 2]`, and in `[0, 1]` when the control is a lower bound. The estimator is unbiased for
/// any control; where the control is not a lower bound, factors leave `[0, 1]` and the
/// estimate may exceed `1`. On a constant piece (`minorant == majorant`) the residual vanishes:
/// `T = exp(-mu_t d)` exactly, with zero lookups. Expected lookups: `Int mu_bar_r dt`.
///
/// ```
/// use glam::Vec3;
/// use volumetrics::medium::Homogeneous;
/// use volumetrics::transmittance::{ResidualRatioTracking, TransmittanceEstimator};
/// use volumetrics::Ray;
///
/// let medium = Homogeneous::unbounded(0.3, 0.7).unwrap();
/// let ray = Ray::new(Vec3::ZERO, Vec3::X).unwrap();
/// let mut rng = rand_pcg::Pcg64Mcg::new(5);
/// let t = ResidualRatioTracking::default().transmittance(&medium, &ray, 2.0, &mut rng);
/// assert_eq!(t, (-2.0f32).exp()); // closed form, no lookups
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ResidualRatioTracking {
    control: Control,
    roulette: Option<Roulette>,
    coarseness: Coarseness,
}

impl ResidualRatioTracking {
    /// Residual ratio tracking with the given control and roulette; fails on an invalid
    /// control ([`Control::validated`]).
    pub fn new(control: Control, roulette: Option<Roulette>) -> Result<Self, ControlError> {
        let control = control.validated()?;
        Ok(Self {
            control,
            roulette,
            coarseness: Self::default_coarseness(control),
        })
    }

    /// The control in use.
    pub fn control(&self) -> Control {
        self.control
    }

    /// The same estimator with another roulette (`None`: never).
    pub fn with_roulette(self, roulette: Option<Roulette>) -> Self {
        Self { roulette, ..self }
    }

    /// The coarseness a control defaults to: [`Coarseness::COARSEST`] for
    /// [`Control::Minorant`] (on the measured scenes one global piece is the most efficient
    /// per nanosecond, docs/efficiency.md), [`Coarseness::FINEST`] for the others, whose
    /// control is only as good as the pieces it is computed on (a midpoint control over one
    /// global piece leaves factors up to 2 to multiply up).
    pub fn default_coarseness(control: Control) -> Coarseness {
        if control == Control::Minorant {
            Coarseness::COARSEST
        } else {
            Coarseness::FINEST
        }
    }

    /// The same estimator asking for majorant pieces at `coarseness`
    /// ([`Medium::majorants_with`]) instead of [`ResidualRatioTracking::default_coarseness`];
    /// [`Coarseness::FINEST`], or any coarseness [`Coarseness::keeping_constant`], keeps
    /// every constant piece of a medium exact (what [`super::RegularTracking`] asks for on
    /// media without point majorants: [`Coarseness::COARSEST`] keeping constant pieces apart).
    pub fn with_coarseness(self, coarseness: Coarseness) -> Self {
        Self { coarseness, ..self }
    }

    /// The coarseness of the pieces it asks for.
    pub fn coarseness(&self) -> Coarseness {
        self.coarseness
    }
}

impl Default for ResidualRatioTracking {
    /// Minorant control, default [`Roulette`].
    fn default() -> Self {
        Self {
            control: Control::Minorant,
            roulette: Some(Roulette::default()),
            coarseness: Coarseness::COARSEST,
        }
    }
}

/// Why a [`Control`] was refused: a [`Control::Blend`] fraction outside `[0, 1]` (or NaN),
/// or a [`Control::Fixed`] extinction that is negative, infinite or NaN. The one check of a
/// control, [`Control::validated`], which [`ResidualRatioTracking::new`],
/// [`UnbiasedRayMarching::new`](super::UnbiasedRayMarching::new) and
/// [`DecompositionTracking::new`](crate::distance::DecompositionTracking::new) all apply.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ControlError;

impl fmt::Display for ControlError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("the control needs a blend in [0, 1] or a finite, non-negative extinction")
    }
}

impl std::error::Error for ControlError {}

impl Control {
    /// The control itself if it is valid: a [`Control::Blend`] fraction in `[0, 1]`, a
    /// [`Control::Fixed`] extinction finite and `>= 0`. Every estimator and sampler that
    /// takes a control checks it here, at construction.
    pub fn validated(self) -> Result<Self, ControlError> {
        let valid = match self {
            Control::Minorant => true,
            Control::Blend(f) => (0.0..=1.0).contains(&f),
            Control::Fixed(mu_c) => mu_c.is_finite() && mu_c >= 0.0,
        };
        if valid { Ok(self) } else { Err(ControlError) }
    }

    /// The control extinction on `segment`.
    #[inline]
    pub fn on(&self, segment: &MajorantSegment) -> f32 {
        match *self {
            Control::Minorant => segment.minorant,
            Control::Blend(f) => segment.minorant + f * (segment.majorant - segment.minorant),
            Control::Fixed(mu_c) => mu_c,
        }
    }
}

/// The walk's state: the estimate is `product.weight * exp(ln_scale)`.
///
/// The control's closed form `exp(-tau_c)` goes into the f32 weight while the weight stays
/// well inside f32's normal range; a factor that would take it below [`DEFER_BELOW`] (a
/// control optical depth above about 69) is kept in the f64 logarithm `ln_scale` instead,
/// so that the residual factors, which exceed `1` where the control lies above the
/// minorant, can still bring the estimate back (before, `exp(-90)` underflowed the weight
/// to a denormal and the denormal stop ended the walk: mean `0` for a true `0.37`).
struct Residual {
    control: Control,
    mu_c: f32,
    product: RatioProduct,
    /// The logarithm of the scale held outside the f32 weight.
    ln_scale: f64,
    /// Whether this piece's factors can exceed `1` (the control above its minorant).
    can_grow: bool,
}

/// Below this, the control's factor and the weight are kept apart ([`Residual`]).
const DEFER_BELOW: f32 = 1e-30;

/// On a piece whose factors can grow (no denormal stop there) the weight is renormalised by
/// `2^RESCALE_BITS` when it falls below `2^-RESCALE_BITS`, and back when it rises above
/// `2^RESCALE_BITS`.
const RESCALE_BITS: i32 = 64;

impl Residual {
    /// The estimate.
    fn estimate(&self) -> f32 {
        if self.ln_scale == 0.0 {
            self.product.weight
        } else {
            (self.product.weight as f64 * self.ln_scale.exp()) as f32
        }
    }
}

impl TrackVisitor for Residual {
    #[inline]
    fn enter(&mut self, segment: &MajorantSegment) -> SegmentAction {
        let mu_c = self.control.on(segment);
        self.mu_c = mu_c;
        // exp(-tau_c) in closed form; 0 * inf (no control over an infinite piece) is 0.
        let tau_c = segment.optical_depth_of(mu_c);
        let factor = (-tau_c).exp();
        let weight = self.product.weight * factor;
        if weight.abs() >= DEFER_BELOW || !tau_c.is_finite() || weight == 0.0 && factor > 0.0 {
            self.product.weight = weight;
        } else {
            self.ln_scale -= tau_c as f64;
        }
        if self.product.weight == 0.0 {
            return SegmentAction::Stop;
        }
        // Where no factor can exceed 1 (the minorant control), an estimate below 2^-160 in
        // all is f32's 0 whatever comes: end the walk.
        if self.ln_scale < -110.0 && matches!(self.control, Control::Minorant) {
            self.product.weight = 0.0;
            return SegmentAction::Stop;
        }
        self.can_grow = mu_c > segment.minorant;
        let rate = segment.residual_majorant(mu_c);
        if rate > 0.0 {
            SegmentAction::Sample { rate }
        } else {
            SegmentAction::Skip
        }
    }

    #[inline]
    fn collide<R: Rng + ?Sized>(&mut self, c: &TentativeCollision<'_>, rng: &mut R) -> Step {
        let factor = 1.0 - (c.coefficients.mu_t() - self.mu_c) / c.rate;
        if !self.can_grow {
            return self.product.multiply(factor, rng);
        }
        // Factors up to 2: the weight may shrink and grow again, so no denormal stop (which
        // assumes it only shrinks); it is renormalised instead, and only a weight of exactly
        // 0 ends the walk.
        let product = &mut self.product;
        product.weight *= factor;
        if let Some(roulette) = &product.roulette {
            if product.weight.abs() < roulette.threshold() {
                product.weight = roulette.play(product.weight, rng);
            }
        }
        if product.weight == 0.0 {
            return Step::Stop;
        }
        // Renormalised both ways (a product of factors above 1 may also overflow f32 while
        // the scale held apart is tiny).
        let (tiny, huge) = (
            f32::from_bits(((127 - RESCALE_BITS) as u32) << 23),
            f32::from_bits(((127 + RESCALE_BITS) as u32) << 23),
        );
        let magnitude = product.weight.abs();
        if magnitude < tiny {
            product.weight *= huge;
            self.ln_scale -= RESCALE_BITS as f64 * std::f64::consts::LN_2;
        } else if magnitude > huge {
            product.weight *= tiny;
            self.ln_scale += RESCALE_BITS as f64 * std::f64::consts::LN_2;
        }
        Step::Continue
    }
}

impl<M: Medium + ?Sized> TransmittanceEstimator<M> for ResidualRatioTracking {
    #[inline]
    fn transmittance<R: Rng + ?Sized>(
        &self,
        medium: &M,
        ray: &Ray,
        t_max: f32,
        rng: &mut R,
    ) -> f32 {
        let mut residual = Residual {
            control: self.control,
            mu_c: 0.0,
            product: RatioProduct {
                weight: 1.0,
                roulette: self.roulette,
            },
            ln_scale: 0.0,
            can_grow: false,
        };
        match walk_with(medium, ray, t_max, self.coarseness, rng, &mut residual) {
            // Beyond the budget: opaque (`crate::track`'s budget).
            WalkEnd::Exhausted { .. } => 0.0,
            _ => residual.estimate(),
        }
    }
}
