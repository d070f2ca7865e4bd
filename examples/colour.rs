//! Speed against accuracy of the chromatic free-flight samplers (issue 10): variance per
//! channel and per nanosecond of independent per-channel delta tracking, spectral tracking
//! (maximum and history-aware average), hero sampling with spectral MIS and Mitsuba 3's
//! single-channel `volpath` baseline, on media whose channels differ by 1x, 10x and 100x;
//! and the transmittance of every channel by the chromatic power series (CMF, cumulative) against
//! independent grey series per channel and chromatic ratio / next-flight ratio tracking.
//! Writes `docs/colour.md` and its SVG charts.
//!
//! ```text
//! cargo run --release --example colour            # 200,000 samples per cell
//! cargo run --release --example colour -- --quick # 20,000
//! ```
//!
//! The estimated quantity, per channel `c`: one bounce of a path along the ray,
//! `L_c = T_c Lo + Int_0^z T_c mu_s_c Ls dt` with `Lo = 1` behind the medium and a constant
//! in-scattered `Ls = 0.5`. With a constant albedo `a_c` its exact value is
//! `L_c = T_c + 0.5 a_c (1 - T_c)` (as `Int T mu_t dt = 1 - T`), so the reference needs only
//! `tau_c`: in closed form for the homogeneous box, by adaptive quadrature of the grid's
//! density for the cloud. A sampler's one-sample estimate is `w_c Lo` on an escape and
//! `w_c a_c Ls` on a collision.

#[path = "common/svg.rs"]
mod svg;

use glam::Vec3;
use std::fmt::Write;
use std::hint::black_box;
use std::path::PathBuf;
use std::time::Instant;
use svg::{Chart, Scale, Series};
use volumetrics::colour::{
    ChannelView, ChromaticDistanceSampler, ChromaticFreeFlight, ChromaticMedium,
    ChromaticNextFlightRatioTracking, ChromaticPowerSeriesCmf, ChromaticPowerSeriesCumulative,
    ChromaticRatioTracking, ChromaticScale, ChromaticTransmittance, HeroSpectralMis, Rgb,
    SingleChannelTracking, SpectralProbabilities, SpectralTracking, Tinted,
};
use volumetrics::distance::{DeltaFlight, DistanceSampler, FreeFlight};
use volumetrics::medium::Homogeneous;
use volumetrics::scenes::smooth_cloud;
use volumetrics::stats::{MeanVariance, integrate};
use volumetrics::transmittance::{PowerSeriesCmf, TransmittanceEstimator};
use volumetrics::{Aabb, Medium, Ray};

const ALBEDO: [f32; 3] = [0.9, 0.8, 0.7];
const LS: f32 = 0.5;
const ESTIMATORS: [&str; 5] = [
    "independent (3 delta walks)",
    "spectral tracking, max",
    "spectral tracking, average",
    "hero + spectral MIS",
    "single channel (volpath)",
];

struct Cell {
    /// Per channel: mean squared error against the reference.
    mse: [f64; 3],
    /// Per channel: the sample variance.
    variance: [f64; 3],
    /// Per channel: the largest estimate.
    max: [f64; 3],
    ns: f64,
}

fn estimate<M: ChromaticMedium<Rgb>>(
    which: usize,
    medium: &M,
    ray: &Ray,
    t_max: f32,
    rng: &mut rand_pcg::Pcg64Mcg,
) -> [f32; 3] {
    let chromatic = |f: ChromaticFreeFlight<Rgb>| -> [f32; 3] {
        match f {
            ChromaticFreeFlight::Escape { weight } => weight.to_array(),
            ChromaticFreeFlight::Collision { weight, .. } => {
                [0, 1, 2].map(|c| weight[c] * ALBEDO[c] * LS)
            }
        }
    };
    match which {
        0 => [0, 1, 2].map(|c| {
            let view = ChannelView::new(medium, c).expect("channel");
            match DeltaFlight.sample(&view, ray, t_max, rng) {
                FreeFlight::Escape { weight } => weight,
                FreeFlight::Collision { weight, .. } => weight * ALBEDO[c] * LS,
            }
        }),
        1 => chromatic(
            SpectralTracking::new(SpectralProbabilities::Max).sample(medium, ray, t_max, rng),
        ),
        2 => chromatic(
            SpectralTracking::new(SpectralProbabilities::HistoryAwareAverage)
                .sample(medium, ray, t_max, rng),
        ),
        3 => chromatic(HeroSpectralMis.sample(medium, ray, t_max, rng)),
        _ => chromatic(SingleChannelTracking.sample(medium, ray, t_max, rng)),
    }
}

/// `n` estimates of each of `count` estimators (`estimate(which, rng)`, seeds `seed + which`)
/// against `reference`: MSE, variance and largest estimate per channel, ns per estimate.
fn cells(
    count: usize,
    seed: u128,
    reference: [f64; 3],
    n: usize,
    estimate: impl Fn(usize, &mut rand_pcg::Pcg64Mcg) -> [f32; 3],
) -> Vec<Cell> {
    (0..count)
        .map(|which| {
            let mut rng = rand_pcg::Pcg64Mcg::new(seed + which as u128);
            let mut stats = [MeanVariance::default(); 3];
            let mut sq = [0.0f64; 3];
            let mut max = [0.0f64; 3];
            let start = Instant::now();
            for _ in 0..n {
                let e = black_box(estimate(which, &mut rng));
                for c in 0..3 {
                    let x = e[c] as f64;
                    stats[c].push(x);
                    sq[c] += (x - reference[c]).powi(2);
                    max[c] = max[c].max(x);
                }
            }
            let ns = start.elapsed().as_nanos() as f64 / n as f64;
            Cell {
                mse: sq.map(|s| s / n as f64),
                variance: [0, 1, 2].map(|c| stats[c].variance()),
                max,
                ns,
            }
        })
        .collect()
}

fn measure<M: ChromaticMedium<Rgb>>(
    medium: &M,
    ray: &Ray,
    t_max: f32,
    reference: [f64; 3],
    n: usize,
) -> Vec<Cell> {
    cells(ESTIMATORS.len(), 1000, reference, n, |which, rng| {
        estimate(which, medium, ray, t_max, rng)
    })
}

const TRANSMITTANCE: [&str; 5] = [
    "independent CMF (3 grey series over `ChannelView`)",
    "chromatic CMF (`ChromaticPowerSeriesCmf`)",
    "chromatic cumulative (`ChromaticPowerSeriesCumulative`)",
    "chromatic ratio tracking",
    "chromatic next-flight ratio tracking",
];

/// One estimate of `T_c` per channel by transmittance estimator `which`.
fn transmittance<M: ChromaticMedium<Rgb>>(
    which: usize,
    medium: &M,
    ray: &Ray,
    t_max: f32,
    rng: &mut rand_pcg::Pcg64Mcg,
) -> Rgb {
    match which {
        0 => Rgb::from_array([0, 1, 2].map(|c| {
            let view = ChannelView::new(medium, c).expect("channel");
            PowerSeriesCmf::default().transmittance(&view, ray, t_max, rng)
        })),
        1 => ChromaticPowerSeriesCmf::default().transmittance(medium, ray, t_max, rng),
        2 => ChromaticPowerSeriesCumulative.transmittance(medium, ray, t_max, rng),
        3 => ChromaticRatioTracking.transmittance(medium, ray, t_max, rng),
        _ => ChromaticNextFlightRatioTracking.transmittance(medium, ray, t_max, rng),
    }
}

/// Per transmittance estimator: the MSE and variance per channel against the exact `T_c`,
/// and ns per estimate.
fn measure_transmittance<M: ChromaticMedium<Rgb>>(
    medium: &M,
    ray: &Ray,
    t_max: f32,
    exact: [f64; 3],
    n: usize,
) -> Vec<Cell> {
    cells(TRANSMITTANCE.len(), 2000, exact, n, |which, rng| {
        transmittance(which, medium, ray, t_max, rng).to_array()
    })
}

fn reference(tau: [f64; 3]) -> [f64; 3] {
    [0, 1, 2].map(|c| {
        let t = (-tau[c]).exp();
        t + LS as f64 * ALBEDO[c] as f64 * (1.0 - t)
    })
}

fn main() {
    let quick = std::env::args().any(|a| a == "--quick");
    let n = if quick { 20_000 } else { 200_000 };
    let docs = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("docs");
    let ratios = [1.0f32, 10.0, 100.0];
    let mut out = String::new();
    let _ = writeln!(
        out,
        "# Colour: spectral tracking, spectral MIS and their baselines, measured\n\n\
         Generated by `cargo run --release --example colour` ({n} samples per cell; times on \
         a shared, noisy 2-core machine: compare within a table). Issue 10.\n\n\
         Quantity per channel: `L_c = T_c Lo + Int T_c mu_s_c Ls dt`, `Lo = 1`, `Ls = 0.5`, \
         albedo `(0.9, 0.8, 0.7)`; exact `L_c = T_c + 0.5 a_c (1 - T_c)`. Channels' extinction \
         `(1/r, 1/sqrt(r), 1)` times the medium's, for `r = 1, 10, 100`: the third channel is \
         the densest, the first `r` times thinner. One estimate = one free flight (three for \
         independent tracking, one grey delta walk per channel over `ChannelView`).\n\n\
         Columns: `MSE` summed over the channels, `MSE x ns` (inverse efficiency, lower is \
         better), the largest single estimate of any channel (fireflies), and the efficiency \
         gain of each sampler over independent tracking (`(MSE x ns)_indep / (MSE x ns)`).\n"
    );
    let scenes: [(&str, &str); 2] = [
        (
            "homogeneous",
            "a unit box of extinction `5 (1/r, 1/sqrt(r), 1)` (densest `tau = 5`), ray through it along z",
        ),
        (
            "cloud",
            "`scenes::smooth_cloud(32)` (global majorant) as density, channels `(1/r, 1/sqrt(r), 1)` times its `mu_t`, ray through its centre along z",
        ),
    ];
    let cloud = smooth_cloud(32)
        .with_majorant_resolution([1, 1, 1])
        .expect("majorant");
    let ray = Ray::new(Vec3::new(0.5, 0.5, -1.0), Vec3::Z).expect("ray");
    let t_max = 3.0;
    let cloud_tau = integrate(
        |t| cloud.coefficients(ray.at(t as f32)).mu_t() as f64,
        0.0,
        3.0,
        1e-9,
    )
    .value;
    let mut summary: Vec<(String, f64, f64)> = Vec::new();
    for (scene, description) in scenes {
        let _ = writeln!(out, "## {scene}\n\n{description}.\n");
        let mut mse_series: Vec<Series> = ESTIMATORS
            .iter()
            .map(|e| Series {
                name: (*e).into(),
                points: vec![],
            })
            .collect();
        let mut eff_series = mse_series.clone();
        for &r in &ratios {
            let factors = Rgb::new(1.0 / r, 1.0 / r.sqrt(), 1.0);
            let albedo = Rgb::from_array(ALBEDO);
            let (cells, tau) = if scene == "homogeneous" {
                let scale =
                    ChromaticScale::from_extinction_albedo(factors * 5.0, albedo).expect("scale");
                let medium = Tinted::new(
                    Homogeneous::bounded(0.0, 1.0, Aabb::UNIT).expect("box"),
                    scale,
                )
                .expect("medium");
                let tau = [0, 1, 2].map(|c| 5.0 * factors[c] as f64);
                (measure(&medium, &ray, t_max, reference(tau), n), tau)
            } else {
                let scale = ChromaticScale::from_extinction_albedo(factors, albedo).expect("scale");
                let medium = Tinted::new(&cloud, scale).expect("medium");
                let tau = [0, 1, 2].map(|c| cloud_tau * factors[c] as f64);
                (measure(&medium, &ray, t_max, reference(tau), n), tau)
            };
            let _ = writeln!(
                out,
                "### r = {r}: `tau = ({:.3}, {:.3}, {:.3})`\n\n\
                 | sampler | MSE (r, g, b) | MSE sum | ns | MSE x ns | largest estimate | gain vs independent |\n|---|---|---:|---:|---:|---:|---:|",
                tau[0], tau[1], tau[2]
            );
            let inv = |c: &Cell| c.mse.iter().sum::<f64>() * c.ns;
            let base = inv(&cells[0]);
            for (k, c) in cells.iter().enumerate() {
                let sum: f64 = c.mse.iter().sum();
                let _ = writeln!(
                    out,
                    "| {} | {:.2e}, {:.2e}, {:.2e} | {:.3e} | {:.0} | {:.3e} | {:.3} | {:.2}x |",
                    ESTIMATORS[k],
                    c.mse[0],
                    c.mse[1],
                    c.mse[2],
                    sum,
                    c.ns,
                    inv(c),
                    c.max.iter().fold(0.0f64, |a, b| a.max(*b)),
                    base / inv(c)
                );
                let _ = c.variance;
                mse_series[k].points.push((r as f64, sum));
                eff_series[k].points.push((r as f64, inv(c)));
            }
            let hero = &cells[3];
            summary.push((
                format!("{scene}, r = {r}"),
                cells[0].mse.iter().sum::<f64>() / hero.mse.iter().sum::<f64>(),
                base / inv(hero),
            ));
            out.push('\n');
        }
        let figure = svg::figure(&[
            Chart {
                title: format!("{scene}: MSE per estimate"),
                x_label: "channel ratio r".into(),
                y_label: "MSE summed over channels".into(),
                x_scale: Scale::Log10,
                y_scale: Scale::Log10,
                series: mse_series,
            },
            Chart {
                title: format!("{scene}: MSE x ns (lower is better)"),
                x_label: "channel ratio r".into(),
                y_label: "MSE x ns per estimate".into(),
                x_scale: Scale::Log10,
                y_scale: Scale::Log10,
                series: eff_series,
            },
        ]);
        let file = format!("colour-{scene}.svg");
        std::fs::write(docs.join(&file), figure).expect("write svg");
        let _ = writeln!(out, "![{scene}]({file})\n");
    }
    let _ = writeln!(
        out,
        "## Transmittance of every channel from one walk: the power series\n\n\
         `T_c` along the cloud's ray, channels `(1/r, 1/sqrt(r), 1)` times its `mu_t` as \
         above; MSE against `exp(-tau_c)` (the variance: every estimator is unbiased). \
         Independent CMF: the grey `PowerSeriesCmf` on each channel's `ChannelView`, under \
         the channel's own majorant (three tables, three series); chromatic CMF: one table \
         at the common rate `max_c mu_bar_c`, one order, one roulette and one set of points \
         for all channels (`ChromaticPowerSeriesCmf`); chromatic cumulative: the same points, \
         the roulette on the largest term (`ChromaticPowerSeriesCumulative`). `ratio` columns: the chromatic CMF's \
         MSE over the independent CMF's, per channel.\n"
    );
    for &r in &ratios {
        let factors = Rgb::new(1.0 / r, 1.0 / r.sqrt(), 1.0);
        let scale = ChromaticScale::from_extinction_albedo(factors, Rgb::from_array(ALBEDO))
            .expect("scale");
        let medium = Tinted::new(&cloud, scale).expect("medium");
        let tau = [0, 1, 2].map(|c| cloud_tau * factors[c] as f64);
        let cells = measure_transmittance(&medium, &ray, t_max, tau.map(|t| (-t).exp()), n);
        let _ = writeln!(
            out,
            "### r = {r}: `T = ({:.4}, {:.4}, {:.4})`\n\n\
             | estimator | MSE (r, g, b) | ns | MSE sum x ns | largest estimate | MSE ratio vs independent CMF (r, g, b) |\n|---|---|---:|---:|---:|---|",
            (-tau[0]).exp(),
            (-tau[1]).exp(),
            (-tau[2]).exp()
        );
        for (k, c) in cells.iter().enumerate() {
            let ratio = [0, 1, 2].map(|i| c.mse[i] / cells[0].mse[i]);
            let _ = writeln!(
                out,
                "| {} | {:.2e}, {:.2e}, {:.2e} | {:.0} | {:.3e} | {:.3} | {:.2}, {:.2}, {:.2} |",
                TRANSMITTANCE[k],
                c.mse[0],
                c.mse[1],
                c.mse[2],
                c.ns,
                c.mse.iter().sum::<f64>() * c.ns,
                c.max.iter().fold(0.0f64, |a, b| a.max(*b)),
                ratio[0],
                ratio[1],
                ratio[2]
            );
        }
        out.push('\n');
    }
    let _ = writeln!(
        out,
        "## Spectral MIS against independent tracking (Miller, Georgiev, Jarosz 2019)\n\n\
         | medium | MSE ratio, independent / hero MIS, per estimate | at equal time (`MSE x ns` ratio) |\n|---|---:|---:|"
    );
    for (name, mse, eff) in &summary {
        let _ = writeln!(out, "| {name} | {mse:.2} | {eff:.2} |");
    }
    let _ = writeln!(
        out,
        "\n## Reading\n\n\
         - **Miller et al.'s ~1.5x lower MSE for spectral MIS than independent tracking is \
         not confirmed on these media.** Per estimate, spectral MIS matches independent \
         tracking only where the channels agree (`r = 1`, ratio near 1); at `r = 10` and \
         `100` its MSE is 8x to 13x higher. At equal time it wins only at `r = 1` (1.3x to \
         1.9x on the box over the runs so far, about 3x on the cloud, where one walk replaces three): one distance for all \
         channels cannot give the thin channel its escape and the dense one its collision in \
         the same sample, and the balance heuristic's weights (in `[0, 3]`) carry that as \
         variance. Independent tracking gives each channel its own pdf (weight 1, near the \
         optimum for this quantity), at three walks. This page does not reproduce the paper's setting \
         (whole paths in spectral rendering, and its own baselines, not checked here); what \
         these numbers show is that against single-channel sampling (Mitsuba 3's `volpath`) \
         spectral MIS is 10x to 1000x better at `r >= 10`, and that with four wavelengths or \
         long paths the three-walk cost of independent tracking grows, which this page \
         does not measure.\n\
         - **Hero + spectral MIS and spectral tracking with history-aware average \
         probabilities coincide** (equal MSE within the sampling noise of these tables, a few percent): with weights `w_c` that are \
         pdf ratios, `P_r = sum_c w_c mu_t_c / (mu_bar sum_c w_c)` is the hero's real-event \
         probability averaged over a hero drawn in proportion to `w_c`, so the two are one \
         estimator in distribution, drawn two ways.\n\
         - **Maximum probabilities (Kutz et al.'s history-free scheme) and the single-channel \
         baseline make fireflies** as soon as channels differ (largest estimates in the \
         hundreds to thousands where the answer is below 1): the weights `mu_n / (mu_bar P_n)` \
         of a thin channel compound over many null collisions.\n\
         - **Which grey estimators extend to colour** (one walk, one weight per channel): \
         ratio and residual ratio tracking do (`ChromaticRatioTracking`, \
         `ChromaticResidualRatioTracking`), as their factors are per collision and every \
         channel can use the same tentative collisions, and so does next-flight ratio tracking \
         (`ChromaticNextFlightRatioTracking`: the next flight's escape probability at the \
         common rate is one scalar for all channels), and so does the power series CMF \
         (`ChromaticPowerSeriesCmf`: the series of every channel is expanded about the common \
         majorant depth `tau_bar`, so the Poisson order, the roulette and the points are \
         shared and only the null factors are per channel; table above: the thin channels \
         gain from the common rate's longer series at `r = 10`, and at `r = 100` the \
         thinnest carries the shared roulette's variance floor `P(N; tau_bar)^2 Var R`). \
         So does the cumulative power series (`ChromaticPowerSeriesCumulative`: one \
         roulette on the largest channel's term, every channel divided by its probability). \
         Delta tracking \
         as a transmittance estimator does not: its outcome is one binary event decided by one \
         channel (its chromatic form is spectral tracking's escape weight). Decomposition \
         tracking does not: its control collision is an analytic distance per channel, which \
         one shared distance cannot be.\n\
         - **In a renderer** the sampler is a configuration value, \
         `integrator::ChromaticFreeFlightChoice` (`hero-mis`, the default; `spectral`; \
         `spectral-max`; `single-channel`), for `PathTracer::chromatic_radiance`, which also \
         collects coloured emission (`ChromaticMedium::emission`, `colour::ChromaticEmissive`) \
         at each real collision with weight `mu_a / mu_t` per channel (`tests/colour_integrator.rs`: \
         `L_c = Le_c (1 - exp(-mu_a_c d))` through an emissive absorbing box, every sampler).\n"
    );
    std::fs::write(docs.join("colour.md"), out).expect("write colour.md");
    println!("wrote docs/colour.md");
}
