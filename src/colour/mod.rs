//! Colour: chromatic media, transmittance of every channel from one walk, spectral tracking
//! and spectral MIS.
//!
//! Coefficients here carry one value per channel: [`Rgb`] (three lanes of a SIMD register)
//! or a [`Spectrum4`] packet of four sampled wavelengths (the hero-wavelength layout of
//! Wilkie et al. 2014 and pbrt-v4). The tentative collisions of a walk are drawn once, at a
//! rate `mu_bar = max_c mu_bar_c` that bounds every channel, and every channel is looked up
//! at each of them; trackers return one weight per channel.
//!
//! | term | type |
//! |---|---|
//! | channels, lane-wise arithmetic | [`Channels`] ([`Rgb`] = `Vec3A`, [`Spectrum4`] = `Vec4`) |
//! | `mu_a_c`, `mu_s_c` at a point | [`ChromaticMedium::coefficients`] -> [`ChromaticCoefficients`] |
//! | per-channel bounds along a ray | [`ChromaticMedium::majorants`] -> [`ChromaticSegment`] |
//! | `tau_c` in closed form | [`ChromaticOpticalDepth`] |
//! | homogeneous, fog, procedural, grid: one density times per-channel cross-sections | [`Tinted`], [`ChromaticScale`] |
//! | three density fields, one per channel (three-channel `.vol`) | [`RgbGrid`] |
//! | coloured emission `Le_c` (source `mu_a_c Le_c`) | [`ChromaticMedium::emission`], [`ChromaticEmissive`] |
//! | one channel as a grey [`crate::Medium`] (every grey estimator on it) | [`ChannelView`] |
//! | four lookups of a batch: a lane's coefficients, or one channel's `mu_t` on four lanes | [`ChromaticLanes`] (lane-major arrays; [`ScaledDensities`], channel-major, for [`Tinted`]) |
//! | the walk | [`walk_chromatic`], [`ChromaticVisitor`] |
//! | `T_c` of every channel | [`ChromaticRatioTracking`], [`ChromaticResidualRatioTracking`], [`ChromaticNextFlightRatioTracking`], [`ChromaticPowerSeriesCmf`], [`ChromaticPowerSeriesCumulative`] (one table of pieces, not a walk) |
//! | per-channel bounds at a coarseness (a grid's pyramid) | [`ChromaticMedium::majorants_with`], forwarded by [`Tinted`], [`RgbGrid`], [`ChromaticEmissive`] and [`ChannelView`] |
//! | a whole path: flights, NEE, phase sampling, roulette, per-channel throughput | [`ChromaticPathTracer`] |
//! | one distance, per-channel weights | [`SpectralTracking`] (max, history-aware average), [`HeroSpectralMis`], [`SingleChannelTracking`] (Mitsuba 3 `volpath` baseline) |
//!
//! # Design: a second trait beside `Medium` (shared design notes, section 7)
//!
//! Three shapes were open: a generic coefficient type on [`crate::Medium`] (`f32` for grey),
//! an associated channel type, or a second trait. This module takes the **second trait**,
//! [`ChromaticMedium<C>`], for these reasons:
//!
//! - **The grey path stays the code it is.** Nothing in [`crate::Medium`],
//!   [`crate::Coefficients`], [`crate::track`] or the grey estimators changed; the grey
//!   per-collision instruction counts are the same binary code (measured with callgrind
//!   before and after, `docs/performance.md`). A generic coefficient type would have
//!   touched every signature of the crate (the four-lane [`crate::medium::Coefficients4`],
//!   the batch visitors, `FreeFlight`, the integrator layer) for a monomorphisation whose
//!   equality with today's code would have to be re-proved instruction by instruction.
//! - **The walk is reused, not copied.** [`walk_chromatic`] runs [`crate::track::walk`]
//!   itself over an adapter: the chromatic pieces become scalar pieces whose majorant is the
//!   largest channel majorant (as computed in f32: each channel bound is the same lane-wise
//!   arithmetic as the lookup, so the maximum bounds every channel bit for bit), and the
//!   chromatic lookup is made at the walk's tentative collisions, four on SIMD lanes for
//!   grids. Budget, re-basing, batching: the grey walk's, unchanged.
//! - **Grey estimators still apply to colour**, through [`ChannelView`], the grey view of one
//!   channel (with its own, tighter, bounds): independent per-channel tracking is three grey
//!   walks over three views.
//! - **Colour is a density times cross-sections in every production medium model**
//!   (pbrt-v4's `GridMedium` scales one density by `sigma_a`, `sigma_s` spectra; Mitsuba 3's
//!   `heterogeneous` medium one `density` grid by an `albedo` and a `scale`), so one wrapper,
//!   [`Tinted`], makes every grey medium chromatic: homogeneous, fog, procedural, grids.
//!
//! The cost of the choice: media with genuinely different spatial fields per channel (a
//! three-channel `.vol` file) need their own [`ChromaticMedium`] implementation ([`RgbGrid`]);
//! and code written for `Medium` does not take chromatic media directly (it takes a
//! [`ChannelView`]).
//!
//! Which grey estimators extend: ratio and residual ratio tracking do, per channel, from one
//! walk (their factors are per-collision, so every channel uses the same tentative
//! collisions), and so does next-flight ratio tracking ([`ChromaticNextFlightRatioTracking`]:
//! the next flight's escape probability is one scalar at the common rate), and so does the
//! power series (CMF) ([`ChromaticPowerSeriesCmf`]: expanded about the common majorant depth
//! `tau_bar`, so the Poisson order, the roulette and the sampled points are shared and only
//! the null factors are per channel; the thinnest channels then carry the roulette's
//! variance floor of the largest channel's `tau_bar`), and so does the cumulative power
//! series ([`ChromaticPowerSeriesCumulative`]: the same points, one roulette on the largest
//! channel's term, every channel divided by its probability). Delta tracking as a transmittance
//! estimator does not: it is a binary event decided by one channel; its chromatic form is
//! spectral tracking's escape weight. Decomposition tracking needs a per-channel control
//! collision (one analytic distance per channel), which one shared distance cannot give.

mod channels;
mod distance;
mod emissive;
mod lanes;
mod medium;
mod next_flight;
mod path;
mod power_series;
mod rgb_grid;
mod transmittance;
mod walk;

pub use channels::{Channels, Rgb, Spectrum4};
pub use distance::{
    ChromaticDistanceSampler, ChromaticFreeFlight, HeroSpectralMis, SingleChannelTracking,
    SpectralProbabilities, SpectralTracking,
};
pub use emissive::ChromaticEmissive;
pub use lanes::{ChromaticLanes, ScaledDensities};
pub use medium::{
    ChannelMajorants, ChannelView, ChromaticCoefficients, ChromaticError, ChromaticMedium,
    ChromaticOpticalDepth, ChromaticScale, ChromaticSegment, Tinted, TintedMajorants,
    scalar_lookups_x4,
};
pub use next_flight::ChromaticNextFlightRatioTracking;
pub use path::ChromaticPathTracer;
pub use power_series::{ChromaticPowerSeriesCmf, ChromaticPowerSeriesCumulative};
pub use rgb_grid::{RgbGrid, RgbGridMajorants};
pub use transmittance::{
    ChromaticRatioTracking, ChromaticResidualRatioTracking, ChromaticTransmittance,
};
pub use walk::{ChromaticBatch, ChromaticCollision, ChromaticVisitor, walk_chromatic};
