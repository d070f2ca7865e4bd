//! Distance-distribution tests of the free-flight samplers with weight 1: the collision
//! distances must follow `F(t) = 1 - exp(-tau(t))` below `t_max` with escape mass
//! `exp(-tau(t_max))`, checked by a Kolmogorov-Smirnov test at `alpha = 1e-3` (critical value
//! `sqrt(-ln(alpha/2)/2) / sqrt(n)`) against closed-form `tau`, with fixed seeds.

mod samplers_support;

use samplers_support::*;
use volumetrics::Medium;
use volumetrics::distance::{
    DecompositionTracking, DeltaFlight, DistanceSampler, FreeFlight, WeightedDeltaTracking,
};
use volumetrics::medium::Homogeneous;
use volumetrics::transmittance::Control;

const N: usize = 20_000;

/// Run both exact samplers on a case: decomposition (minorant control) and weighted delta
/// tracking (default probabilities, which are delta tracking's under a bounding majorant).
fn check_case<M: Medium>(case: &Case<M>, seed: u128) {
    let decomposition = flights(
        &DecompositionTracking::default(),
        &case.medium,
        &case.ray,
        case.t_max,
        N,
        seed,
    );
    assert_exact_law(
        &format!("decomposition, {}", case.name),
        &decomposition,
        case.t_max,
        &case.transmittance,
    );
    let weighted = flights(
        &WeightedDeltaTracking::default(),
        &case.medium,
        &case.ray,
        case.t_max,
        N,
        seed + 1,
    );
    assert_exact_law(
        &format!("weighted, {}", case.name),
        &weighted,
        case.t_max,
        &case.transmittance,
    );
}

#[test]
fn homogeneous_box_follows_the_free_flight_law() {
    check_case(&homogeneous_box(), 1);
}

#[test]
fn unbounded_medium_with_infinite_t_max_always_collides_with_the_exponential_law() {
    let case = homogeneous_unbounded();
    check_case(&case, 3);
    let all = flights(
        &DecompositionTracking::default(),
        &case.medium,
        &case.ray,
        case.t_max,
        1_000,
        5,
    );
    assert!(all.iter().all(|f| !f.escaped()));
}

#[test]
fn exponential_fog_across_many_pieces_follows_the_free_flight_law() {
    let case = fog();
    let pieces = case.medium.majorants(&case.ray, 0.0, case.t_max).count();
    assert!(pieces >= 8, "the fog should give many pieces, got {pieces}");
    check_case(&case, 7);
}

#[test]
fn procedural_ramps_follow_the_free_flight_law() {
    // With a zero minorant (decomposition = delta tracking of the whole mu_t) and with a
    // positive one (a real control part).
    check_case(&ramp(0.0), 9);
    check_case(&ramp(0.5), 11);
}

#[test]
fn steps_with_a_zero_majorant_gap_follow_the_free_flight_law() {
    check_case(&steps(), 13);
}

#[test]
fn constant_steps_follow_the_free_flight_law() {
    // Decomposition crosses pieces in closed form here (no residual anywhere).
    check_case(&constant_steps(), 15);
}

#[test]
fn high_contrast_profile_follows_the_free_flight_law() {
    check_case(&high_contrast(), 17);
}

#[test]
fn control_albedo_changes_the_coefficients_not_the_law() {
    // The promised albedo is the ramp's (0.7): distances keep the law, and every collision
    // reports that albedo whether it came from the control part (no lookup) or the residual.
    let case = ramp(0.5);
    let sampler = DecompositionTracking::default()
        .with_control_albedo(0.7)
        .unwrap();
    let all = flights(&sampler, &case.medium, &case.ray, case.t_max, N, 19);
    assert_exact_law(
        "decomposition with control albedo",
        &all,
        case.t_max,
        &case.transmittance,
    );
    for f in &all {
        if let FreeFlight::Collision { coefficients, .. } = f {
            assert!((coefficients.albedo() - 0.7).abs() < 1e-5, "{f:?}");
        }
    }
}

#[test]
fn optical_depth_from_zero_to_1e4() {
    // tau = 1e4 over the box: the first collision lies within ~1e-4 of the entry.
    let dense = Case {
        name: "homogeneous, tau 1e4",
        medium: Homogeneous::bounded(0.0, 1e4, UNIT).unwrap(),
        ray: ray_along_x(-1.0),
        t_max: 3.0,
        transmittance: Box::new(|t| (-1e4 * (t - 1.0).clamp(0.0, 1.0)).exp()),
    };
    check_case(&dense, 21);
    // A ramp of total tau 1e4 (sigma_t = 2e4, d = x): many tentative collisions per flight.
    let steep = {
        use volumetrics::medium::{DensityScale, Procedural};
        let scale = DensityScale::new(0.0, 2e4).unwrap();
        Case {
            name: "ramp, tau 1e4",
            medium: Procedural::new(|p: glam::Vec3| p.x, UNIT, 1.0, scale).unwrap(),
            ray: ray_along_x(-1.0),
            t_max: 3.0,
            transmittance: Box::new(|t: f64| (-1e4 * (t - 1.0).clamp(0.0, 1.0).powi(2)).exp()),
        }
    };
    check_case(&steep, 23);
    // tau = 0: vacuum, and a zero-length segment: every flight escapes with weight 1.
    let vacuum = Homogeneous::unbounded(0.0, 0.0).unwrap();
    let ray = ray_along_x(0.0);
    for t_max in [0.0, 1.0, f32::INFINITY] {
        let decomposition = flights(
            &DecompositionTracking::default(),
            &vacuum,
            &ray,
            t_max,
            100,
            25,
        );
        let weighted = flights(
            &WeightedDeltaTracking::default(),
            &vacuum,
            &ray,
            t_max,
            100,
            25,
        );
        for f in decomposition.into_iter().chain(weighted) {
            assert_eq!(f, FreeFlight::Escape { weight: 1.0 });
        }
    }
    let thick = Homogeneous::unbounded(1.0, 1.0).unwrap();
    let ramp = ramp(0.5);
    for f in flights(
        &DecompositionTracking::default(),
        &thick,
        &ray,
        0.0,
        100,
        27,
    )
    .into_iter()
    .chain(flights(
        &WeightedDeltaTracking::default(),
        &thick,
        &ray,
        0.0,
        100,
        27,
    ))
    .chain(flights(
        &DecompositionTracking::default(),
        &ramp.medium,
        &ray,
        0.0,
        100,
        27,
    )) {
        assert_eq!(
            f,
            FreeFlight::Escape { weight: 1.0 },
            "t_max = 0 must escape"
        );
    }
}

/// Under a bounding majorant the default weighted tracker is delta tracking, draw for draw.
#[test]
fn weighted_tracking_under_a_bounding_majorant_is_delta_tracking_draw_for_draw() {
    fn same<M: Medium>(case: &Case<M>) {
        let a = flights(&DeltaFlight, &case.medium, &case.ray, case.t_max, 2_000, 29);
        let b = flights(
            &WeightedDeltaTracking::default(),
            &case.medium,
            &case.ray,
            case.t_max,
            2_000,
            29,
        );
        assert_eq!(a, b, "{}", case.name);
    }
    same(&homogeneous_box());
    same(&fog());
    same(&ramp(0.0));
    same(&steps());
    same(&high_contrast());
}

#[test]
fn constructors_validate() {
    use volumetrics::distance::{DecompositionTrackingError, EventProbabilities};
    for p in [0.0, 1.0, -0.5, 2.0, f32::NAN] {
        assert!(WeightedDeltaTracking::new(EventProbabilities::Fixed(p)).is_err());
    }
    assert!(WeightedDeltaTracking::new(EventProbabilities::Fixed(0.3)).is_ok());
    for control in [
        Control::Blend(-0.1),
        Control::Blend(1.5),
        Control::Blend(f32::NAN),
        Control::Fixed(-1.0),
        Control::Fixed(f32::INFINITY),
        Control::Fixed(f32::NAN),
    ] {
        assert_eq!(
            DecompositionTracking::new(control),
            Err(DecompositionTrackingError::InvalidControl)
        );
    }
    assert!(DecompositionTracking::new(Control::Blend(0.5)).is_ok());
    for albedo in [-0.1, 1.1, f32::NAN] {
        assert_eq!(
            DecompositionTracking::default().with_control_albedo(albedo),
            Err(DecompositionTrackingError::InvalidAlbedo)
        );
    }
}

/// The samplers are usable through the object-safe medium (`&dyn DynMedium`).
#[test]
fn samplers_work_on_dyn_media() {
    use volumetrics::medium::DynMedium;
    let case = homogeneous_box();
    let scene: Vec<Box<dyn DynMedium>> = vec![Box::new(case.medium)];
    let medium: &dyn DynMedium = &*scene[0];
    let mut rng = rand_pcg::Pcg64Mcg::new(31);
    let f = DecompositionTracking::default().sample(medium, &case.ray, case.t_max, &mut rng);
    let g = WeightedDeltaTracking::default().sample(medium, &case.ray, case.t_max, &mut rng);
    assert_eq!(f.weight(), 1.0);
    assert_eq!(g.weight(), 1.0);
}

/// The KS check has power: the same flights fail against a law 10% denser, and decomposition
/// tracking fails where a medium breaks its promise of constancy (its documented limit).
#[test]
fn the_law_check_detects_wrong_laws() {
    let case = homogeneous_box();
    let all = flights(
        &DecompositionTracking::default(),
        &case.medium,
        &case.ray,
        case.t_max,
        N,
        33,
    );
    let denser = |t: f64| (-2.2 * (t - 1.0).clamp(0.0, 1.0)).exp();
    assert!(!ks_flights(&all, case.t_max, denser).passed());
    // Bounds scaled by 0.5 on a constant piece claim mu_t = 1 where it is 2.
    let liar = Underbound {
        inner: case.medium,
        k: 0.5,
    };
    let biased = flights(
        &DecompositionTracking::default(),
        &liar,
        &case.ray,
        case.t_max,
        N,
        35,
    );
    assert!(!ks_flights(&biased, case.t_max, &case.transmittance).passed());
}

#[test]
fn grid_scenes_follow_the_free_flight_law() {
    // The crate's standard grids with their 16^3 majorant grids (per-cell minorants: the
    // setting decomposition tracking was designed for), against a quadrature reference.
    // Seeds 4 apart: `check_case` also uses `seed + 1`, and `Pcg64Mcg::new(2k)` and
    // `new(2k + 1)` are the same stream.
    use volumetrics::scenes::{high_contrast, smooth_cloud};
    check_case(
        &grid_case("smooth cloud, centre", smooth_cloud(64), 0.5, 0.5),
        41,
    );
    check_case(
        &grid_case("smooth cloud, off centre", smooth_cloud(64), 0.3, 0.6),
        45,
    );
    check_case(
        &grid_case("high contrast, centre", high_contrast(64), 0.5, 0.5),
        49,
    );
    // One global majorant: the walk's batched path (eight collisions at a time on SIMD
    // lanes) instead of the one-at-a-time walk of the sparse 16^3 cells.
    let global = smooth_cloud(64).with_majorant_resolution([1; 3]).unwrap();
    check_case(
        &grid_case("smooth cloud, global majorant", global, 0.3, 0.6),
        53,
    );
}
