//! What the free-flight samplers cost, in lookups (coefficient evaluations), counted with a
//! local counting wrapper, with fixed seeds:
//!
//! - decomposition tracking needs no lookup for a distance on constant pieces (one for the
//!   coefficients a collision carries, none with a control albedo);
//! - the expected lookups follow the compensator of the tentative-collision process:
//!   `E[lookups] = E[Int_0^y rate dt]` (`y` the flight's end), delta tracking with the
//!   majorant, decomposition with the residual majorant plus the control's collisions, so with
//!   the minorant control both cost the same, `E[Int_0^y mu_bar dt]` (on a grid with point
//!   majorants, whose global piece both thin by the cells' bounds, `mu_bar` is the cell's);
//! - a report (run with `--nocapture`) of lookups per flight and of the MSE of the escape
//!   estimate of `T(t_max)` at equal lookups, decomposition against delta tracking.

mod samplers_support;

use samplers_support::*;
use volumetrics::distance::{DecompositionTracking, DeltaFlight, DistanceSampler, FreeFlight};
use volumetrics::medium::{Coarseness, MajorantSegment};
use volumetrics::stats::MeanVariance;
use volumetrics::{Medium, Ray};

const N: usize = 40_000;

/// Each flight with the lookups it made.
fn counted<M: Medium, S: DistanceSampler<Counting<M>>>(
    sampler: &S,
    medium: &Counting<M>,
    ray: &Ray,
    t_max: f32,
    n: usize,
    seed: u128,
) -> Vec<(FreeFlight, u64)> {
    let mut rng = rand_pcg::Pcg64Mcg::new(seed);
    (0..n)
        .map(|_| {
            medium.reset();
            let f = sampler.sample(medium, ray, t_max, &mut rng);
            (f, medium.lookups())
        })
        .collect()
}

/// Where the flight's walk ended: its collision, or `t_max`.
fn end(f: &FreeFlight, t_max: f32) -> f32 {
    match *f {
        FreeFlight::Collision { t, .. } => t,
        FreeFlight::Escape { .. } => t_max,
    }
}

/// `Int_0^y rate(segment, mu_c) dt` over the pieces whose bounds the lookups follow: at
/// `Coarseness::BALANCED`, which delta tracking and decomposition tracking walk, with `mu_c`
/// the piece's minorant; on a medium with point majorants, whose coarsest piece they walk
/// thinned by the cells' bounds (a lookup at rate `bound - mu_c`), the finest pieces (the
/// cells) with `mu_c` the coarsest piece's minorant.
fn compensator<M: Medium>(
    medium: &M,
    ray: &Ray,
    t_max: f32,
    y: f32,
    rate: impl Fn(&MajorantSegment, f32) -> f32,
) -> f64 {
    let (pieces, control): (Vec<_>, Option<f32>) = if medium.has_point_majorants() {
        let root = medium
            .single_majorant_with(ray, 0.0, t_max, Coarseness::COARSEST)
            .expect("the pyramid's root");
        let pieces = medium
            .majorants_with(ray, 0.0, t_max, Coarseness::FINEST)
            .collect();
        (pieces, Some(root.map_or(0.0, |r| r.minorant)))
    } else {
        let pieces = medium
            .majorants_with(ray, 0.0, t_max, Coarseness::BALANCED)
            .collect();
        (pieces, None)
    };
    pieces
        .iter()
        .map(|s| {
            let length = (s.t_max.min(y) - s.t_min).max(0.0) as f64;
            if length == 0.0 {
                0.0
            } else {
                rate(s, control.unwrap_or(s.minorant)) as f64 * length
            }
        })
        .sum()
}

/// The residual majorant above the control.
fn residual(s: &MajorantSegment, mu_c: f32) -> f32 {
    s.residual_majorant(mu_c)
}

#[test]
fn decomposition_needs_no_lookup_for_distances_on_constant_pieces() {
    fn check<M: Medium>(case: Case<M>, seed: u128) {
        let medium = Counting::new(case.medium);
        let plain = counted(
            &DecompositionTracking::default(),
            &medium,
            &case.ray,
            case.t_max,
            5_000,
            seed,
        );
        for (f, lookups) in &plain {
            let expected = if f.escaped() { 0 } else { 1 };
            assert_eq!(*lookups, expected, "{}: {f:?}", case.name);
        }
        let albedo = DecompositionTracking::default()
            .with_control_albedo(0.5)
            .unwrap();
        for (f, lookups) in counted(&albedo, &medium, &case.ray, case.t_max, 5_000, seed) {
            assert_eq!(lookups, 0, "{}: {f:?}", case.name);
        }
        assert!(plain.iter().any(|(f, _)| !f.escaped()));
    }
    check(constant_steps(), 201);
    check(homogeneous_box(), 203);
    check(homogeneous_unbounded(), 205);
}

#[test]
fn expected_lookups_follow_the_compensator() {
    fn check<M: Medium>(case: Case<M>, seed: u128) {
        let medium = Counting::new(case.medium);
        let (ray, t_max) = (case.ray, case.t_max);
        let assert_zero = |what: &str, mv: &MeanVariance| {
            let dev = mv.mean().abs();
            assert!(
                dev <= 4.0 * mv.standard_error(),
                "{}: {what}: mean {:.4} (se {:.4})",
                case.name,
                mv.mean(),
                mv.standard_error()
            );
        };
        // Delta tracking: lookups - Int_0^y mu_bar.
        let delta = counted(&DeltaFlight, &medium, &ray, t_max, N, seed);
        let mv: MeanVariance = delta
            .iter()
            .map(|(f, l)| {
                *l as f64
                    - compensator(medium.inner(), &ray, t_max, end(f, t_max), |s, _| {
                        s.majorant
                    })
            })
            .collect();
        assert_zero("delta - Int mu_bar", &mv);
        // Decomposition with a control albedo: lookups - Int_0^y mu_bar_r (residual only).
        let albedo = DecompositionTracking::default()
            .with_control_albedo(0.5)
            .unwrap();
        let free = counted(&albedo, &medium, &ray, t_max, N, seed + 2);
        let mv: MeanVariance = free
            .iter()
            .map(|(f, l)| {
                *l as f64 - compensator(medium.inner(), &ray, t_max, end(f, t_max), residual)
            })
            .collect();
        assert_zero("decomposition with albedo - Int mu_bar_r", &mv);
        // Plain decomposition: the same draws, plus exactly one lookup at control collisions,
        // and in all lookups - Int_0^y mu_bar, as delta tracking.
        let plain = counted(
            &DecompositionTracking::default(),
            &medium,
            &ray,
            t_max,
            N,
            seed + 2,
        );
        for ((f, l), (g, m)) in plain.iter().zip(&free) {
            assert_eq!(end(f, t_max), end(g, t_max));
            assert!(*l == *m || *l == *m + 1);
        }
        let mv: MeanVariance = plain
            .iter()
            .map(|(f, l)| {
                *l as f64
                    - compensator(medium.inner(), &ray, t_max, end(f, t_max), |s, _| {
                        s.majorant
                    })
            })
            .collect();
        assert_zero("decomposition - Int mu_bar", &mv);
    }
    check(homogeneous_box(), 211);
    check(fog(), 213);
    check(ramp(0.5), 215);
    check(steps(), 217);
    check(high_contrast(), 219);
    use volumetrics::scenes;
    check(
        grid_case("smooth cloud", scenes::smooth_cloud(64), 0.3, 0.6),
        241,
    );
    check(
        grid_case("grid high contrast", scenes::high_contrast(64), 0.5, 0.5),
        243,
    );
}

/// Lookups per flight and MSE of the escape estimate of `T(t_max)` (unbiased for all three)
/// at equal lookups: `MSE x lookups per flight`, lower is better.
#[test]
fn report_lookups_and_mse_at_equal_lookups() {
    fn row<M: Medium>(case: Case<M>, seed: u128) {
        let medium = Counting::new(case.medium);
        let truth = (case.transmittance)(case.t_max as f64);
        let albedo = DecompositionTracking::default()
            .with_control_albedo(0.7)
            .unwrap();
        let mut cost_mse = Vec::new();
        let mut lookups_per_flight = Vec::new();
        for (name, flights) in [
            (
                "delta",
                counted(&DeltaFlight, &medium, &case.ray, case.t_max, N, seed),
            ),
            (
                "decomposition",
                counted(
                    &DecompositionTracking::default(),
                    &medium,
                    &case.ray,
                    case.t_max,
                    N,
                    seed + 2,
                ),
            ),
            (
                "decomposition+albedo",
                counted(&albedo, &medium, &case.ray, case.t_max, N, seed + 4),
            ),
        ] {
            let estimate: MeanVariance = flights
                .iter()
                .map(|(f, _)| if f.escaped() { f.weight() as f64 } else { 0.0 })
                .collect();
            let lookups: MeanVariance = flights.iter().map(|(_, l)| *l as f64).collect();
            let dev = (estimate.mean() - truth).abs();
            assert!(
                dev <= 4.0 * estimate.standard_error(),
                "{name}, {}: biased",
                case.name
            );
            // MSE of one flight's estimate = its variance (unbiased).
            let mse = estimate.variance();
            cost_mse.push(mse * lookups.mean());
            lookups_per_flight.push(lookups.mean());
            println!(
                "{:<14} {name:<21} lookups/flight {:>7.3}  T {:.4} (truth {truth:.4})  MSE/flight {mse:.4e}  MSE x lookups {:.4e}",
                case.name,
                lookups.mean(),
                estimate.mean(),
                mse * lookups.mean()
            );
        }
        // The law is the same, so the MSE per flight agrees up to sampling noise and the
        // gain at equal lookups is, in expectation, the ratio of lookups.
        println!(
            "{:<14} gain at equal lookups (delta / other MSE x lookups): decomposition {:.3}, \
             decomposition+albedo {:.3}; lookup ratios {:.3}, {:.3}",
            case.name,
            cost_mse[0] / cost_mse[1],
            cost_mse[0] / cost_mse[2],
            lookups_per_flight[0] / lookups_per_flight[1],
            lookups_per_flight[0] / lookups_per_flight[2],
        );
    }
    row(fog(), 221);
    row(ramp(0.5), 227);
    row(high_contrast(), 233);
    row(steps(), 239);
    use volumetrics::scenes;
    row(
        grid_case("smooth cloud", scenes::smooth_cloud(64), 0.3, 0.6),
        245,
    );
    row(
        grid_case("smooth cloud, centre", scenes::smooth_cloud(64), 0.5, 0.5),
        247,
    );
    row(
        grid_case("grid high contrast", scenes::high_contrast(64), 0.5, 0.5),
        249,
    );
}
