//! Estimators of transmittance `T(x, y) = exp(-tau(x, y))`.
//!
//! Each estimator is a small value type; [`TransmittanceEstimator`] is generic over the
//! medium so that the type system says what an estimator needs: [`Analytic`] takes only media
//! with a closed-form optical depth, the trackers take any [`Medium`].
//!
//! | estimator | unbiased | range | cost |
//! |---|---|---|---|
//! | [`Analytic`] | exact | `[0, 1]` | no lookups |
//! | [`DeltaTracking`] (track length) | yes, if the majorant bounds | `{0, 1}` | lookups to the first real collision |
//! | [`RatioTracking`] | yes, any positive majorant | `[0, 1]` when the majorant bounds | `Int mu_bar dt` lookups on average |
//! | [`ResidualRatioTracking`] | yes, any control | `[0, 1]` when the control is a lower bound; above it, unbounded (factors up to `2`) | `Int (mu_bar - mu_c) dt` on average |
//! | [`TrackLength`] | the literature's name for [`DeltaTracking`] (a type alias) | | |
//! | [`NextFlightRatioTracking`] | yes, any positive majorant | **not** `[0, 1]`: `[0, 1 + k]` when the majorant bounds (`k` its tentative collisions; 5.6 measured) | `Int mu_bar dt` over varying pieces |
//! | [`PowerSeriesCmf`] | yes, any positive majorant | **not** `[0, 1]`: `[0, 1 + R max_k P(k; tau_bar)]` when the majorant bounds (`R` its roulette terms) | `N(level) ~ tau_bar + z sqrt(tau_bar)` over varying pieces, plus roulette |
//! | [`PowerSeriesCumulative`] | yes, any positive majorant | **not** `[0, 1]`: `[0, 1 + R exp(-tau_bar)]` when the majorant bounds (`R` its roulette terms) | until the unnormalised terms drop below 1 (`~ e tau_bar` when loose) |
//! | [`UnbiasedRayMarching`] | yes | unbounded (rarely outside `[0, 1]`) | `(1 + 0.319) M(tau_c)`: `~5` at `tau_c = 1`, `~20` at `10` |
//! | [`PowerSeriesNextFlight`] | yes, any positive majorant | **not** `[0, 1]`: `[0, N + 1]` when the majorant bounds (`N ~ Poisson(tau_bar)` its terms) | `tau_bar` lookups on average, as ratio tracking |
//! | [`Unidirectional`] | yes, any positive majorant | **not** `[0, 1]`: `[0, (k + 2) / 2]` when the majorant bounds | `tau_bar` lookups on average |
//! | [`Bidirectional`] | yes, any positive majorant | **not** `[0, 1]` | `2 tau_bar` lookups, `O(m n)` arithmetic (unidirectional beyond `tau_bar = 2^8`) |
//! | [`DebiasedRayMarching`] | yes (Riemann-integrable `mu_t`; levels beyond `2^20` points dropped with probability `< 3^-14`) | unbounded (signed corrections) | `N_0 (1 - p) / (1 - 2p)`: `2 N_0 ~ N_CMF` at `p = 1/3` |
//! | [`ShadowRayMarching`] | yes, any bounded `mu_t`, any step count | unbounded (signed corrections) | `N / (1 - q)`, `N = min(ceil(Int (mu_bar - mu_min)), 128)`: `2 N` at `q = 1/2` |
//! | [`JackknifeRayMarching`] | **no**: bias `~ -T s^4 / 16` (`s^2` a march's variance), exact on constant extinction | `[-1/2, 1]` | `2 M ~ N_CMF`, deterministic |
//! | [`RayMarching`] | **no**: jittered overestimates `T` (Jensen), fixed has the midpoint rule's `O(h^2)` | `[0, 1]` | the step count, deterministic |
//! | [`ProgressiveNullTracking`] | signed weights: yes, any positive majorant (given the learned one); clamped: **no** until the learned majorant bounds (consistent) | signed: unbounded where the majorant is low; clamped: `[0, 1]` | `s r Int mu_bar dt` (`r` the learned scale, `s` the sampling fraction) |
//! | [`RegularTracking`] | exact on constant pieces, residual ratio tracking elsewhere | `[0, 1]` | none on constant pieces |
//!
//! Ranges are those of single estimates; the means are `T`. Estimators whose estimates can
//! exceed `1` must not be clamped to `[0, 1]` by a renderer: the clamp biases them low
//! (`tests/hardening.rs` measures estimates above `1` for each, with correct means).

mod analytic;
mod chance;
mod debiased_ray_marching;
pub(crate) mod delta;
mod elementary_means;
mod georgiev;
mod jackknife;
mod next_flight;
pub(crate) mod pieces;
pub(crate) mod power_series_cmf;
pub(crate) mod power_series_cumulative;
mod progressive;
mod ratio;
mod ray_marching;
mod regular;
mod residual_ratio;
mod roulette;
mod shadow_ray_marching;
pub(crate) mod thinned_delta;
mod track_length;
mod unbiased_ray_marching;

pub use analytic::Analytic;
pub use debiased_ray_marching::{DebiasedRayMarching, DebiasedRayMarchingError};
pub use delta::DeltaTracking;
pub use georgiev::{Bidirectional, PowerSeriesNextFlight, Unidirectional};
pub use jackknife::{JackknifeError, JackknifeRayMarching};
pub use next_flight::NextFlightRatioTracking;
pub use power_series_cmf::{PowerSeriesCmf, PowerSeriesCmfError};
pub use power_series_cumulative::PowerSeriesCumulative;
pub use progressive::{
    Learning, NullWeights, ProgressiveNullTracking, ProgressiveNullTrackingError,
};
pub use ratio::RatioTracking;
pub use ray_marching::{RayMarching, RayMarchingError, Steps};
pub use regular::RegularTracking;
pub use residual_ratio::{Control, ControlError, ResidualRatioTracking};
pub use roulette::{Roulette, RouletteError};
pub use shadow_ray_marching::ShadowRayMarching;
pub use track_length::TrackLength;
pub use unbiased_ray_marching::{UnbiasedRayMarching, UnbiasedRayMarchingError};

use crate::Ray;
use crate::medium::Medium;
use rand::Rng;

/// An estimator of the transmittance `T = exp(-tau)` along `ray` over `[0, t_max]`.
///
/// `t_max` may be `f32::INFINITY`. An estimate is a random variable whose mean is `T` (for
/// the unbiased estimators); it never fails once the estimator is built.
///
/// **An invalid `t_max`** (NaN or negative, `-inf` included) is an empty segment, for every
/// estimator and every free-flight sampler of the crate alike (the one definition; tests in
/// `tests/hardening.rs`): transmittance exactly `1`, a free flight an escape of weight `1`,
/// and no lookups. (`-0.0` is a valid, empty segment, with the same answers.)
///
/// **Work beyond any budget** (a non-constant majorant piece whose majorant optical depth
/// exceeds [`crate::track::MAX_MAJORANT_DEPTH`], `2^20`) is answered as opaque: `0`, and a
/// free flight an escape of weight `0`; see [`crate::track`].
pub trait TransmittanceEstimator<M: Medium + ?Sized> {
    /// One estimate of `T(ray.at(0), ray.at(t_max))`.
    fn transmittance<R: Rng + ?Sized>(&self, medium: &M, ray: &Ray, t_max: f32, rng: &mut R)
    -> f32;
}
