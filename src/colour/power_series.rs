//! The chromatic power series (CMF and cumulative): every channel's series from one set of
//! points.

use super::{Channels, ChromaticMedium, ChromaticSegment, ChromaticTransmittance};
use crate::Ray;
use crate::medium::{Coarseness, LookupLine, MajorantSegment};
use crate::random::uniform;
use crate::transmittance::pieces::{Piece, Pieces};
use crate::transmittance::power_series_cmf::{SeriesTerm, cmf_sum};
use crate::transmittance::power_series_cumulative::cumulative_sum;
use crate::transmittance::{PowerSeriesCmf, PowerSeriesCmfError};
use rand::Rng;

/// The power-series CMF estimator of every channel at once (Georgiev, Misso, Hachisuka,
/// Nowrouzezahrai, Krivanek, Jarosz 2019, "Integral formulations of volumetric
/// transmittance"; the grey [`PowerSeriesCmf`]), on one table of pieces at the common rate
/// `mu_bar = max_c mu_bar_c`:
///
/// ```text
/// T_c = exp(-tau_const_c) exp(-tau_bar) Sum_k (1/k!) (Int (mu_bar - mu_t_c) ds)^k
///     ~ exp(-tau_const_c) Sum_k (P(k; tau_bar) / Q_k) prod_{j=1}^{k} (1 - mu_t_c(x_j) / mu_bar(x_j))
/// ```
///
/// **What the channels share.** The expansion of channel `c` is about the *common* majorant
/// depth `tau_bar = Int mu_bar ds` over the varying pieces, not about its own `tau_bar_c`:
/// the identity `exp(-tau_c) = exp(-tau_bar) exp(Int (mu_bar - mu_t_c))` holds for any
/// `mu_bar`, and with the common one the Poisson weights `P(k; tau_bar)`, the order `N`
/// (the smallest with `P(K <= N; tau_bar) >= level`), the roulette beyond it (`Q_k =
/// prod_{j=N+1}^{k} min(1, tau_bar / j)`) and the points `x_j ~ mu_bar / tau_bar` are the
/// same for every channel. Only the null factors `f_jc = 1 - mu_t_c(x_j) / mu_bar(x_j)`
/// differ, one lookup of every channel per point. Each channel's estimate is then exactly
/// the grey [`PowerSeriesCmf`] of that channel under the looser majorant `mu_bar >=
/// mu_bar_c`, hence **unbiased per channel**. Pieces constant in *every* channel are taken
/// in closed form (`tau_const_c`, per channel); a piece varying in some channel is sampled
/// for all, and a channel constant there gets the constant factor `1 - mu_c / mu_bar`.
///
/// **What the common majorant does to each channel.** Cost: every channel pays the largest
/// channel's `N + Sum_{k > N} Q_k` lookups (`N ~ tau_bar + z(level) sqrt(tau_bar)`), one
/// lookup of all channels per point. Variance: channel `c`'s factors lie in
/// `[1 - mu_bar_c / mu_bar, 1]`, with `Var f_jc = Var_x(mu_t_c) / mu_bar^2` (`x ~ mu_bar /
/// tau_bar`), so a channel below the largest gets more terms of smaller spread than under
/// its own majorant, which helps where its own series is short and noisy. But the order and
/// the roulette are the largest channel's, and they set a **floor**: for a channel with
/// factors `1` (no extinction on the varying pieces; nearly so for a channel far below the
/// largest) every roulette term adds exactly `P(N; tau_bar)` (`P(k) / Q_k = P(N)` once
/// `N >= tau_bar`), so its estimate is `P(K <= N) + R P(N; tau_bar)`, mean `1`, variance
///
/// ```text
/// Var = P(N; tau_bar)^2 Var R,    P(R >= m) = Q_{N+m}
/// ```
///
/// (at level `0.9`: `1.3e-3` at `tau_bar = 0.15`, `6.0e-3` at `2`, `9.4e-3` at `6`, `7.4e-3` at
/// `15`, `6.7e-3` at `100`), where under its own majorant such a channel would be exact or
/// nearly so. Measured on a cloud (`docs/colour.md`, `tau = 6` in the densest channel): at
/// channel ratio `10` the thin channels' MSE is `0.14` and `0.22` of independent grey series
/// over [`ChannelView`](super::ChannelView)s, at `100` the thinnest channel's is `2.5` times
/// theirs (the floor) and the middle one's `0.14`; the densest channel's is the same. One
/// series costs `0.3` to `0.5` of the time of three where the channels agree, `0.6` to
/// `0.85` where the thin channels' own series are short (two runs on a loaded machine). Where the floor matters (channels 100x
/// apart), [`ChromaticPowerSeriesCumulative`] has none: its roulette runs on the largest
/// term, the thinnest channel's.
///
/// **Range** (per channel, as the grey estimator's with the common `tau_bar`): when the
/// pieces bound every channel, the factors are in `[0, 1]` (`mu_t_c / mu_bar` is one
/// rounded division of `mu_t_c <= mu_bar`), the deterministic terms sum to at most
/// `P(K <= N) <= 1` and each roulette term adds at most `max_k P(k; tau_bar)`: an estimate
/// lies in `[0, 1 + R max_k P(k; tau_bar)]` with `R` its roulette terms. It can exceed `1`;
/// the mean is `T_c`, do not clamp. Never negative, never NaN.
///
/// The series stops early once every channel's product is `0` (a factor `0` in every
/// channel). Beyond the walk's budget (`tau_bar > 2^20`) the estimate is `0`, as
/// [`crate::track`] answers. Terms are `f32` lanes, the Poisson weights `f64` in log space.
///
/// ```
/// use glam::Vec3;
/// use volumetrics::colour::{ChromaticPowerSeriesCmf, ChromaticScale, ChromaticTransmittance, Rgb, Tinted};
/// use volumetrics::medium::{DensityScale, Procedural};
/// use volumetrics::{Aabb, Ray};
///
/// // A ramp d(x) = x across the unit box, extinction (0.5, 1, 2) per unit density:
/// // tau_c = sigma_t_c / 2.
/// let ramp = Procedural::new(|p: Vec3| p.x, Aabb::UNIT, 1.0, DensityScale::new(0.0, 1.0).unwrap())
///     .unwrap();
/// let scale = ChromaticScale::new(Rgb::ZERO, Rgb::new(0.5, 1.0, 2.0)).unwrap();
/// let medium = Tinted::new(ramp, scale).unwrap();
/// let ray = Ray::new(Vec3::new(-1.0, 0.5, 0.5), Vec3::X).unwrap();
/// let estimator = ChromaticPowerSeriesCmf::new(0.9).unwrap();
/// let mut rng = rand_pcg::Pcg64Mcg::new(2);
/// let n = 20_000;
/// let mean = (0..n)
///     .map(|_| estimator.transmittance(&medium, &ray, 3.0, &mut rng))
///     .fold(Rgb::ZERO, |a, b| a + b) / n as f32;
/// let exact = Rgb::new((-0.25f32).exp(), (-0.5f32).exp(), (-1.0f32).exp());
/// assert!((mean - exact).abs().max_element() < 0.01);
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ChromaticPowerSeriesCmf {
    grey: PowerSeriesCmf,
}

impl ChromaticPowerSeriesCmf {
    /// Terms up to the order where the Poisson CMF of the common `tau_bar` reaches `level`,
    /// in `(0, 1)`, exactly; roulette beyond ([`PowerSeriesCmf::new`]).
    pub fn new(level: f32) -> Result<Self, PowerSeriesCmfError> {
        PowerSeriesCmf::new(level).map(Self::from)
    }

    /// The CMF level.
    pub fn level(&self) -> f32 {
        self.grey.level()
    }
}

impl From<PowerSeriesCmf> for ChromaticPowerSeriesCmf {
    /// The chromatic estimator at the grey one's level.
    fn from(grey: PowerSeriesCmf) -> Self {
        Self { grey }
    }
}

/// The power-series cumulative estimator of every channel at once (Georgiev, Misso,
/// Hachisuka, Nowrouzezahrai, Krivanek, Jarosz 2019; the grey
/// [`crate::transmittance::PowerSeriesCumulative`]), on the pieces at the common rate
/// `mu_bar = max_c mu_bar_c` (at [`Coarseness::COARSEST`], as the grey estimator):
///
/// ```text
/// T_c ~ exp(-tau_const_c) exp(-tau_bar) Sum_k W_kc,   W_kc = prod_{j=1}^{k} (tau_bar / j) (1 - mu_t_c(x_j) / mu_bar(x_j))
/// ```
///
/// As in [`ChromaticPowerSeriesCmf`], the series of every channel is expanded about the
/// common `tau_bar`, and the points `x_j ~ mu_bar / tau_bar` are shared. The roulette is
/// shared too: with the next terms in hand, the sum goes on with probability
/// `p = min(1, max_c |W_kc|)` and every channel of a survivor is divided by `p`. The
/// probability depends only on the past, so each channel stays **unbiased**; it is the
/// largest term's, so the channel with the largest terms (the thinnest: its factors are
/// nearest `1`) decides how long the series runs, and a denser channel's terms ride along
/// at no extra lookups. Terms are kept as one log scale and per-channel mantissas (`W_kc =
/// exp(ln_w) w_c`, `max_c |w_c| = 1`), so `tau_bar = 1e4` is finite.
///
/// **Range** (per channel): when the pieces bound every channel, the terms before the
/// roulette sum to at most `exp(-tau_bar) Sum_k tau_bar^k / k! = 1` in every channel, and each
/// surviving roulette term adds at most `exp(-tau_bar)` (every channel's `|W_kc|` is at most
/// the largest, `1` after the division): an estimate lies in `[0, 1 + R exp(-tau_bar)]` with
/// `R` its roulette terms, never negative. The mean is `T_c`; do not clamp.
///
/// Cost: as the grey estimator of the *thinnest* channel under the common majorant: about
/// `e tau_bar f` lookups for a mean null factor `f` of that channel (the roulette starts once
/// its terms drop below `1`), one lookup of every channel per point.
///
/// ```
/// use glam::Vec3;
/// use volumetrics::colour::{ChromaticPowerSeriesCumulative, ChromaticScale, ChromaticTransmittance, Rgb, Tinted};
/// use volumetrics::medium::{DensityScale, Procedural};
/// use volumetrics::{Aabb, Ray};
///
/// let ramp = Procedural::new(|p: Vec3| p.x, Aabb::UNIT, 1.0, DensityScale::new(0.0, 1.0).unwrap())
///     .unwrap();
/// let scale = ChromaticScale::new(Rgb::ZERO, Rgb::new(0.5, 1.0, 2.0)).unwrap();
/// let medium = Tinted::new(ramp, scale).unwrap();
/// let ray = Ray::new(Vec3::new(-1.0, 0.5, 0.5), Vec3::X).unwrap();
/// let mut rng = rand_pcg::Pcg64Mcg::new(4);
/// let n = 20_000;
/// let mean = (0..n)
///     .map(|_| ChromaticPowerSeriesCumulative.transmittance(&medium, &ray, 3.0, &mut rng))
///     .fold(Rgb::ZERO, |a, b| a + b) / n as f32;
/// let exact = Rgb::new((-0.25f32).exp(), (-0.5f32).exp(), (-1.0f32).exp());
/// assert!((mean - exact).abs().max_element() < 0.01);
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ChromaticPowerSeriesCumulative;

impl<C: Channels> Piece for ChromaticSegment<C> {
    type Depth = C;

    #[inline(always)]
    fn scalar(&self) -> MajorantSegment {
        ChromaticSegment::scalar(self)
    }

    #[inline]
    fn add_constant_depth(&self, depth: C) -> C {
        let length = self.length();
        // 0 * inf is 0 (a channel without extinction transmits forever), mu * inf is inf.
        depth
            + C::from_fn(|i| {
                let mu = self.minorant.channel(i).max(0.0);
                if mu > 0.0 { mu * length } else { 0.0 }
            })
    }

    #[inline]
    fn transmittance_of(depth: C) -> (C, bool) {
        let t = C::from_fn(|i| (-depth.channel(i)).exp());
        (t, t.max_channel() == 0.0)
    }

    #[inline(always)]
    fn empty() -> Self {
        Self::default()
    }
}

impl<C: Channels> SeriesTerm for C {
    #[inline(always)]
    fn zero() -> Self {
        C::splat_channels(0.0)
    }

    #[inline(always)]
    fn one() -> Self {
        C::splat_channels(1.0)
    }

    #[inline(always)]
    fn times(self, other: Self) -> Self {
        self * other
    }

    #[inline(always)]
    fn plus_scaled(self, term: Self, w: f64) -> Self {
        self + term * w as f32
    }

    #[inline(always)]
    fn is_zero(&self) -> bool {
        self.abs_channels().max_channel() == 0.0
    }

    #[inline(always)]
    fn normalised(self) -> (Self, f64) {
        let m = self.abs_channels().max_channel();
        (self / C::splat_channels(m), m as f64)
    }
}

/// The pieces of `medium` along `ray` at `coarseness` for a chromatic series, with the
/// constant pieces' transmittance per channel (`Err(T)` where no lookup is needed or
/// allowed), and the null factors `1 - mu_t_c(x) / mu_bar(x)` at `x ~ mu_bar / tau_bar`, one
/// lookup of every channel.
fn series<C: Channels, M: ChromaticMedium<C> + ?Sized>(
    medium: &M,
    ray: &Ray,
    t_max: f32,
    coarseness: Coarseness,
) -> Result<(Pieces<ChromaticSegment<C>>, C), C> {
    Pieces::collect_from(ray, t_max, |ray, t_max| {
        medium.majorants_with(ray, 0.0, t_max, coarseness)
    })
    .for_series()
}

/// One null factor per channel at the point of majorant depth `u tau_bar` (`u` in `[0, 1)`):
/// every factor in `[0, 1]` when the piece bounds every channel (`mu_t_c / mu_bar` is one
/// rounded division of `mu_t_c <= mu_bar`).
#[inline]
fn null_factors<C: Channels, M: ChromaticMedium<C> + ?Sized>(
    pieces: &Pieces<ChromaticSegment<C>>,
    medium: &M,
    u: f32,
) -> C {
    let (segment, t, majorant) = pieces.at_depth(u as f64 * pieces.varying_majorant_depth());
    // On the medium's lookup line ([`ChromaticMedium::lookup_line`]) of the pieces' ray.
    let line = medium.lookup_line(LookupLine::of(pieces.ray()));
    let mu_t = medium.lookup(line.at(t)).mu_t();
    crate::checks::check_majorant(mu_t.max_channel(), &segment.scalar());
    C::splat_channels(1.0) - mu_t / C::splat_channels(majorant as f32)
}

impl<C: Channels, M: ChromaticMedium<C> + ?Sized> ChromaticTransmittance<C, M>
    for ChromaticPowerSeriesCmf
{
    fn transmittance<R: Rng + ?Sized>(&self, medium: &M, ray: &Ray, t_max: f32, rng: &mut R) -> C {
        let (pieces, constant) = match series(medium, ray, t_max, Coarseness::FINEST) {
            Ok(p) => p,
            Err(t) => return t,
        };
        let lambda = pieces.varying_majorant_depth();
        let sum = cmf_sum(lambda, self.grey.level(), rng, |rng| {
            null_factors(&pieces, medium, uniform(rng))
        });
        constant * sum
    }
}

impl<C: Channels, M: ChromaticMedium<C> + ?Sized> ChromaticTransmittance<C, M>
    for ChromaticPowerSeriesCumulative
{
    fn transmittance<R: Rng + ?Sized>(&self, medium: &M, ray: &Ray, t_max: f32, rng: &mut R) -> C {
        let (pieces, constant) = match series(medium, ray, t_max, Coarseness::COARSEST) {
            Ok(p) => p,
            Err(t) => return t,
        };
        let lambda = pieces.varying_majorant_depth();
        let sum = cumulative_sum(lambda, rng, |rng| {
            null_factors(&pieces, medium, uniform(rng))
        });
        constant * sum
    }
}
