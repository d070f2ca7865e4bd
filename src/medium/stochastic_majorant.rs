use crate::Ray;
use crate::medium::{MajorantSegment, Medium, forward_lookups, forward_optical_depth};
use crate::random::{mix64, unit_from_24_bits};
use std::fmt;
use std::sync::atomic::{AtomicU64, Ordering};

/// A majorant guessed from a few lookups, for media whose own bound is unknown or not
/// trusted: the fallback issue 14 attributes to Blender Cycles (a few density samples along
/// the ray's extent in the medium, their maximum scaled, with a floor; Cycles' own code was
/// not checked). Each call of [`Medium::majorants`] returns **one** piece over the extent of
/// `inner`'s pieces along the ray, `[t_0, t_1]`, with
///
/// ```text
/// mu_bar = max(floor, scale max_i mu_t(x(t_i))),   t_i = t_0 + (i + u_i) / n (t_1 - t_0),  i < n
/// ```
///
/// (`n = samples` stratified points, `u_i` fresh jitter per call) and minorant `0`.
///
/// **Biased for estimators that need a true bound.** The guess misses narrow peaks, so
/// `mu_bar < mu_t` somewhere with a probability that depends on the medium: delta tracking
/// then clamps its acceptance at `1` and overestimates `T`, and so does every tracker whose
/// mean relies on the bound. Ratio tracking, weighted delta tracking's escape weight, the
/// unidirectional estimator and [`crate::transmittance::ProgressiveNullTracking`]'s signed
/// weights stay unbiased under *any* positive majorant, this random one included (it is drawn
/// before, and independently of, the walk's collisions), at a variance that grows where it
/// underestimates. `tests/unknown_majorant.rs` and `docs/unknown-majorant.md` measure both.
///
/// **Cost.** `samples` lookups per majorant query, before the walk starts. They are lookups
/// of `inner`: wrap the inner medium, `StochasticMajorant::new(Counting::new(medium), ..)`, to
/// count them with the estimator's (a [`crate::counting::Counting`] outside this wrapper
/// counts only the walk's).
///
/// **Determinism.** `majorants` takes no generator, so the jitter comes from a counter of
/// calls hashed (SplitMix64, Steele, Lea, Flood 2014): a single-threaded run is reproducible;
/// shared by threads, which call gets which jitter depends on the schedule. Pieces of `inner`
/// that are infinite (a constant medium without bounds) pass through unchanged: no finite set
/// of samples covers them, and they are constant by contract.
///
/// ```
/// use glam::Vec3;
/// use volumetrics::counting::Counting;
/// use volumetrics::medium::{Homogeneous, StochasticMajorant};
/// use volumetrics::{Aabb, Medium, Ray};
///
/// let fog = Counting::new(Homogeneous::bounded(0.5, 0.5, Aabb::UNIT).unwrap());
/// let guessed = StochasticMajorant::new(fog, 4, 1.5, 0.05).unwrap();
/// let ray = Ray::new(Vec3::new(0.5, 0.5, -1.0), Vec3::Z).unwrap();
/// let piece = guessed.majorants(&ray, 0.0, 5.0).next().unwrap();
/// // Four lookups of mu_t = 1, scaled by 1.5, over the box (t in [1, 2]).
/// assert_eq!((piece.t_min, piece.t_max, piece.majorant, piece.minorant), (1.0, 2.0, 1.5, 0.0));
/// assert_eq!(guessed.inner().lookups(), 4);
/// ```
#[derive(Debug)]
pub struct StochasticMajorant<M> {
    inner: M,
    samples: u32,
    scale: f32,
    floor: f32,
    calls: AtomicU64,
}

/// Why a [`StochasticMajorant`] could not be built.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StochasticMajorantError {
    /// The number of samples is `0` or above [`StochasticMajorant::MAX_SAMPLES`].
    InvalidSamples,
    /// The scale is not finite and `> 0`.
    InvalidScale,
    /// The floor is not finite and `>= 0`.
    InvalidFloor,
}

impl fmt::Display for StochasticMajorantError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::InvalidSamples => "stochastic majorant samples must lie in 1..=1024",
            Self::InvalidScale => "stochastic majorant scale must be finite and > 0",
            Self::InvalidFloor => "stochastic majorant floor must be finite and >= 0",
        })
    }
}

impl std::error::Error for StochasticMajorantError {}

impl<M> StochasticMajorant<M> {
    /// The most lookups one majorant query may make (`1024`).
    pub const MAX_SAMPLES: u32 = 1024;

    /// `inner` with its majorants replaced by `max(floor, scale max of samples lookups)` per
    /// query: `1 <= samples <= 1024`, `scale` finite and `> 0`, `floor` finite and `>= 0`.
    pub fn new(
        inner: M,
        samples: u32,
        scale: f32,
        floor: f32,
    ) -> Result<Self, StochasticMajorantError> {
        if samples == 0 || samples > Self::MAX_SAMPLES {
            return Err(StochasticMajorantError::InvalidSamples);
        }
        if !(scale.is_finite() && scale > 0.0) {
            return Err(StochasticMajorantError::InvalidScale);
        }
        if !(floor.is_finite() && floor >= 0.0) {
            return Err(StochasticMajorantError::InvalidFloor);
        }
        Ok(Self {
            inner,
            samples,
            scale,
            floor,
            calls: AtomicU64::new(0),
        })
    }

    /// The wrapped medium.
    pub fn inner(&self) -> &M {
        &self.inner
    }

    /// Lookups per majorant query.
    pub fn samples(&self) -> u32 {
        self.samples
    }

    /// The scale on the samples' maximum.
    pub fn scale(&self) -> f32 {
        self.scale
    }

    /// The floor of the majorant.
    pub fn floor(&self) -> f32 {
        self.floor
    }
}

/// The majorant pieces of a [`StochasticMajorant`]: its one guessed piece, or the inner
/// medium's pieces where they are infinite.
#[derive(Debug)]
pub enum StochasticMajorants<I> {
    /// The guessed piece (taken once).
    Guessed(Option<MajorantSegment>),
    /// The inner medium's pieces, unchanged.
    Inner(I),
}

impl<I: Iterator<Item = MajorantSegment>> Iterator for StochasticMajorants<I> {
    type Item = MajorantSegment;

    #[inline]
    fn next(&mut self) -> Option<MajorantSegment> {
        match self {
            Self::Guessed(piece) => piece.take(),
            Self::Inner(pieces) => pieces.next(),
        }
    }
}

impl<M: Medium> Medium for StochasticMajorant<M> {
    type Majorants<'a>
        = StochasticMajorants<M::Majorants<'a>>
    where
        M: 'a;

    forward_lookups!(inner);

    fn majorants(&self, ray: &Ray, t_min: f32, t_max: f32) -> Self::Majorants<'_> {
        // Only the inner medium's extent along the ray is trusted.
        let mut pieces = self.inner.majorants(ray, t_min, t_max);
        let Some(first) = pieces.next() else {
            return StochasticMajorants::Guessed(None);
        };
        let t_end = pieces.last().map_or(first.t_max, |p| p.t_max);
        let length = t_end - first.t_min;
        if !length.is_finite() {
            return StochasticMajorants::Inner(self.inner.majorants(ray, t_min, t_max));
        }
        let call = self.calls.fetch_add(1, Ordering::Relaxed);
        let n = self.samples as f32;
        // Sampled where the walk will look up: on the inner medium's lookup line.
        let line = self.inner.lookup_line(super::LookupLine::of(ray));
        let max = (0..self.samples).fold(0.0f32, |max, i| {
            let h = mix64(call.wrapping_mul(u64::from(Self::MAX_SAMPLES)) ^ u64::from(i));
            let u = unit_from_24_bits((h >> 40) as u32);
            let t = (first.t_min + (i as f32 + u) / n * length).min(t_end);
            max.max(self.inner.lookup(line.at(t)).mu_t())
        });
        StochasticMajorants::Guessed(Some(MajorantSegment {
            t_min: first.t_min,
            t_max: t_end,
            majorant: (self.scale * max).max(self.floor).min(f32::MAX),
            minorant: 0.0,
        }))
    }
}

forward_optical_depth!(StochasticMajorant, inner);
