//! Issue 11 (hardening): one test per reproducer, each of which failed before its fix.
//! Closed-form ground truth; statistical checks with fixed seeds and exact binomial tests
//! at 4 sigma.

use glam::{Affine3A, Mat3, Vec3};
use volumetrics::colour::{
    Channels, ChromaticPowerSeriesCmf, ChromaticRatioTracking, ChromaticScale,
    ChromaticTransmittance, Rgb, Tinted,
};
use volumetrics::distance::{AnalyticFlight, DistanceSampler};
use volumetrics::medium::{
    Coarseness, DensityScale, ExponentialFog, Grid, Medium, OpticalDepth, Procedural, SparseGrid,
    Transformed,
};
use volumetrics::stats::{MeanVariance, Significance, binomial_test};
use volumetrics::transmittance::{
    Analytic, DeltaTracking, PowerSeriesCmf, RatioTracking, TransmittanceEstimator,
    UnbiasedRayMarching,
};
use volumetrics::{Aabb, Ray};

fn four_sigma() -> Significance {
    Significance::sigmas(4.0).unwrap()
}

/// Item 1: a descending ray into fog that thickens downward has `mu_t ~ 0` where it enters
/// (`exp(-800)` underflows even in f64) and `phi(x) ~ inf`: `tau` was NaN. Now it is
/// `(a / b) (exp(-b h_end) - exp(-b h_start))` in closed form, and the flight collides with
/// probability `1 - exp(-tau)`.
#[test]
fn fog_descending_ray_has_finite_exact_optical_depth() {
    let fog = ExponentialFog::new(1.0, 10.0, 0.5, 0.0, 1000.0).unwrap();
    let ray = Ray::new(Vec3::new(0.0, 80.0, 0.0), -Vec3::Y).unwrap();
    // Down to the ground at h = 0: tau = (1 / 10) (1 - exp(-800)) = 0.1.
    let tau = fog.optical_depth(&ray, 0.0, f32::INFINITY);
    assert!((tau - 0.1).abs() < 1e-7, "tau = {tau}");
    // Stretches ending anywhere: tau(0, t) = (exp(-10 (80 - t)) - exp(-800)) / 10.
    for t in [0.5f32, 40.0, 79.0, 79.9, 80.0] {
        let exact = ((-10.0 * (80.0 - t as f64)).exp() - (-800.0f64).exp()) / 10.0;
        let tau = fog.optical_depth(&ray, 0.0, t) as f64;
        assert!(
            (tau - exact).abs() <= 1e-6 * exact + 1e-30,
            "t = {t}: {tau} vs {exact}"
        );
        let back = fog.invert_optical_depth(&ray, 0.0, tau as f32);
        // (At t = 80 the whole ray's depth: its inverse may round past the ground.)
        if tau > 0.0 && t < 80.0 {
            let back = back.expect("the ray reaches this depth");
            assert!((back - t).abs() <= 1e-4 * t.max(1.0), "t = {t}: {back}");
        }
    }
    let mut rng = rand_pcg::Pcg64Mcg::new(1);
    let t = Analytic.transmittance(&fog, &ray, f32::INFINITY, &mut rng);
    assert!((t - (-0.1f32).exp()).abs() < 1e-6, "T = {t}");
    // The flight collides with probability 1 - exp(-0.1) = 9.5%, always above the ground
    // at a point of non-zero extinction.
    let n = 20_000u64;
    let mut collisions = 0u64;
    for _ in 0..n {
        let flight = AnalyticFlight.sample(&fog, &ray, f32::INFINITY, &mut rng);
        assert_eq!(flight.weight(), 1.0);
        if let volumetrics::distance::FreeFlight::Collision {
            t, coefficients, ..
        } = flight
        {
            assert!((0.0..=80.0).contains(&t), "t = {t}");
            assert!(coefficients.mu_t() > 0.0);
            collisions += 1;
        }
    }
    let test = binomial_test(collisions, n, 1.0 - (-0.1f64).exp(), four_sigma());
    assert!(test.passed(), "{test}");
}

/// Item 10: a ray with a subnormal y-direction crosses the fog's slab planes at distances
/// beyond f32's range. It got one non-constant majorant piece running to infinity (the
/// contract allows that only for constant pieces); the crossing is now held at `f32::MAX`.
#[test]
fn fog_nearly_horizontal_ray_has_finite_varying_pieces() {
    let fog = ExponentialFog::new(1.0, 0.5, 0.9, 0.0, 10.0).unwrap();
    for dy in [1e-40f32, -1e-40, 1e-38, -1e-30, f32::from_bits(1)] {
        let ray = Ray::from_unit(Vec3::new(0.0, 0.5, 0.0), Vec3::new(1.0, dy, 0.0));
        let pieces: Vec<_> = fog.majorants(&ray, 0.0, f32::INFINITY).collect();
        assert!(!pieces.is_empty());
        for p in &pieces {
            assert!(
                p.is_constant() || p.t_max.is_finite(),
                "dy = {dy}: {p:?} is varying and unbounded"
            );
            assert!(p.majorant.is_finite() && p.minorant <= p.majorant);
        }
        let tau = fog.optical_depth(&ray, 0.0, f32::INFINITY);
        assert!(!tau.is_nan(), "dy = {dy}");
    }
}

/// Item 4: `Procedural`'s majorant was `(sigma_a + sigma_s) max`, one rounding fewer than a
/// lookup's `sigma_a d + sigma_s d`, and could sit an ulp below it. Now both bounds are
/// computed as the lookup is, so every lookup at `d <= max` lies under the majorant, bit for
/// bit; the same holds of every medium's majorant (checked here on random scales).
#[test]
fn procedural_majorant_bounds_its_own_f32_lookups() {
    let scale = DensityScale::new(1.0, 0.029515294).unwrap();
    let max = 1e6f32;
    let medium = Procedural::new(|_| 1e6, Aabb::UNIT, max, scale).unwrap();
    let ray = Ray::new(Vec3::new(-1.0, 0.5, 0.5), Vec3::X).unwrap();
    let piece = medium.majorants(&ray, 0.0, 3.0).next().unwrap();
    let lookup = medium.coefficients(Vec3::splat(0.5)).mu_t();
    assert!(lookup <= piece.majorant, "{lookup} > {}", piece.majorant);
    // Weighted delta tracking's weight is exactly 1 under a bounding majorant.
    let mut rng = rand_pcg::Pcg64Mcg::new(4);
    let sampler = volumetrics::distance::WeightedDeltaTracking::default();
    for _ in 0..100 {
        let w = sampler.sample(&medium, &ray, 3.0, &mut rng).weight();
        assert_eq!(w, 1.0);
    }
    // Random scales and densities: the bound holds at every density up to the declared max.
    let mut rng = rand_pcg::Pcg64Mcg::new(5);
    let mut u = || volumetrics::random::uniform(&mut rng);
    for _ in 0..20_000 {
        let (a, s) = (10f32.powf(8.0 * u() - 4.0), 10f32.powf(8.0 * u() - 4.0));
        let scale = DensityScale::new(a, s).unwrap();
        let max = 10f32.powf(12.0 * u() - 6.0);
        let medium = Procedural::new(|p: Vec3| p.x, Aabb::UNIT, max, scale)
            .unwrap()
            .with_min_density(max * u())
            .unwrap();
        let piece = medium.majorants(&ray, 0.0, 3.0).next().unwrap();
        for d in [max, max * u()] {
            let mu_t = scale.mu_t_at(d);
            assert!(
                mu_t <= piece.majorant,
                "{scale:?} {d}: {mu_t} > {}",
                piece.majorant
            );
        }
    }
}

/// Item 7: coefficients valid one by one whose sum overflows made `mu_t` or a majorant
/// infinite (ratio tracking then returned 1 for an opaque medium). Every constructor now
/// refuses them with a typed error, `.vol` data included.
#[test]
fn overflowing_coefficient_sums_are_refused() {
    use volumetrics::canonical::{Constant, Slab, SlabError};
    use volumetrics::medium::{
        DensityScaleError, ExponentialFogError, Grid, GridError, Homogeneous, HomogeneousError,
        ProceduralError, VolError,
    };
    let big = 3e38f32;
    assert_eq!(
        Homogeneous::unbounded(big, big),
        Err(HomogeneousError::Overflow)
    );
    assert_eq!(
        Homogeneous::bounded(big, big, Aabb::UNIT),
        Err(HomogeneousError::Overflow)
    );
    assert!(Homogeneous::unbounded(big, 0.0).is_ok());
    assert_eq!(
        DensityScale::new(big, big),
        Err(DensityScaleError::Overflow)
    );
    let scale = DensityScale::new(1.0, 1.0).unwrap();
    assert_eq!(
        Procedural::new(|_| 1.0, Aabb::UNIT, 2e38, scale).err(),
        Some(ProceduralError::Overflow)
    );
    assert!(Procedural::new(|_| 1.0, Aabb::UNIT, 1e38, scale).is_ok());
    assert_eq!(
        Grid::new([2, 1, 1], vec![1.0, 2e38], Aabb::UNIT, scale).err(),
        Some(GridError::Overflow)
    );
    // One voxel at f32::MAX / 2 under sigma_t = 2: mu_t = f32::MAX, but the trilinear
    // majorant three ulps above it is not finite.
    let half = DensityScale::new(0.0, 2.0).unwrap();
    assert_eq!(
        Grid::new([2, 1, 1], vec![0.0, f32::MAX / 2.0], Aabb::UNIT, half).err(),
        Some(GridError::Overflow)
    );
    // Re-scaling a valid grid is checked as building it is (it was not: a majorant of
    // `inf` from `Grid::with_scale`).
    let dense = Grid::new([2, 1, 1], vec![1.0, 1e30], Aabb::UNIT, scale).unwrap();
    let huge = DensityScale::new(0.0, 1e10).unwrap();
    assert_eq!(
        dense.clone().with_scale(huge).err(),
        Some(GridError::Overflow)
    );
    let rescaled = dense
        .with_scale(DensityScale::new(0.0, 1e5).unwrap())
        .unwrap();
    assert!(rescaled.majorant_grid().max_majorant().is_finite());
    assert_eq!(
        ExponentialFog::new(f32::MAX, 0.0, 0.5, 0.0, 1.0),
        Err(ExponentialFogError::Overflow)
    );
    assert_eq!(
        Slab::new(Constant::new(1e39, 1.0).unwrap(), 0.5).err(),
        Some(SlabError::Overflow)
    );
    // A .vol file whose densities overflow under the scale it is read with.
    let mut bytes = b"VOL\x03".to_vec();
    bytes.extend(1i32.to_le_bytes());
    for n in [1i32, 1, 1, 1] {
        bytes.extend(n.to_le_bytes());
    }
    for c in [0f32, 0.0, 0.0, 1.0, 1.0, 1.0] {
        bytes.extend(c.to_le_bytes());
    }
    bytes.extend(2e38f32.to_le_bytes());
    assert!(matches!(
        Grid::read_vol(&bytes[..], scale),
        Err(VolError::InvalidGrid(GridError::Overflow))
    ));
    assert!(Grid::read_vol(&bytes[..], DensityScale::new(0.5, 0.5).unwrap()).is_ok());
}

/// Item 8: majorant-grid resolutions that would allocate gigabytes (and abort) are a typed
/// error, returned at once; scenes above their maximum resolution likewise.
#[test]
fn absurd_majorant_grid_resolutions_are_refused_before_allocating() {
    use volumetrics::medium::{Grid, MajorantGrid, MajorantGridError};
    let scale = DensityScale::new(0.0, 1.0).unwrap();
    let one = Grid::new([1, 1, 1], vec![1.0], Aabb::UNIT, scale).unwrap();
    let start = std::time::Instant::now();
    for resolution in [
        [1290; 3],
        [i32::MAX as usize, 1, 1],
        [100_000_000, 1, 1],
        [usize::MAX, 2, 1],
        [1 << 13, 1 << 12, 1],
    ] {
        assert_eq!(
            one.clone().with_majorant_resolution(resolution).err(),
            Some(MajorantGridError::TooLarge),
            "{resolution:?}"
        );
    }
    assert!(start.elapsed().as_secs_f64() < 1.0);
    // Up to 2^24 cells, or the voxel count, is fine.
    assert!(
        one.clone()
            .with_majorant_resolution([1 << 12, 1 << 12, 1])
            .is_ok()
    );
    let voxels = Grid::new([64, 64, 64], vec![1.0; 1 << 18], Aabb::UNIT, scale).unwrap();
    assert!(MajorantGrid::new(&voxels, [64, 64, 64]).is_ok());
    assert_eq!(MajorantGrid::MAX_CELLS, 1 << 24);
    use volumetrics::scenes::{MAX_RESOLUTION, SceneError, try_high_contrast, try_smooth_cloud};
    assert_eq!(
        try_smooth_cloud(4096).err(),
        Some(SceneError::TooLarge { resolution: 4096 })
    );
    assert!(try_high_contrast(MAX_RESOLUTION + 1).is_err());
    assert_eq!(try_smooth_cloud(4).unwrap().resolution(), [4; 3]);
}

/// Item 9: `Cosine::new(1, 0, 1e300, 1e300, 1)` counted its extrema in i64: an overflow
/// (debug) and a loop of 2^64 iterations (release). Now it returns at once, and the bounds
/// of any stretch still bound the profile.
#[test]
fn cosine_with_astronomical_phase_returns_at_once() {
    use volumetrics::canonical::{Cosine, Profile};
    let start = std::time::Instant::now();
    for (s, k) in [
        (1e300, 1e300),
        (1e300, 0.0),
        (1.0, 1e300),
        (1e300, -1e300),
        (1e17, 1e16),
    ] {
        let p = Cosine::new(1.0, 0.5, s, k, 1.0).unwrap();
        assert!(p.breakpoints().len() <= 256);
        let (lo, hi) = p.bounds(0.0, 1.0);
        assert!(lo <= hi && lo >= 0.0 && hi <= 1.5, "{lo} {hi}");
        for x in [0.0, 0.25, 0.5, 1.0] {
            let mu = p.mu_t(x);
            assert!(
                lo <= mu && mu <= hi,
                "s = {s}, k = {k}: {mu} outside [{lo}, {hi}]"
            );
        }
    }
    assert!(Cosine::new(1.0, 0.0, 1e300, 1e300, 1.0).is_ok());
    assert!(start.elapsed().as_secs_f64() < 1.0);
    // Ordinary profiles keep their extrema as breakpoints.
    let p = Cosine::new(1.0, 0.5, 2.0 * std::f64::consts::PI, 0.0, 1.0).unwrap();
    assert_eq!(p.breakpoints(), &[0.5]);
}

/// Every transmittance estimator and free-flight sampler of the crate, by name, on `medium`:
/// `n` estimates each; returns `(name, mean)` and asserts every estimate is finite.
fn every_estimator<M: Medium>(medium: &M, ray: &Ray, t_max: f32, n: usize) -> Vec<(String, f64)> {
    use volumetrics::distance::{DecompositionTracking, DeltaFlight, WeightedDeltaTracking};
    use volumetrics::transmittance::{
        DeltaTracking, NextFlightRatioTracking, PowerSeriesCmf, PowerSeriesCumulative,
        RatioTracking, RayMarching, RegularTracking, ResidualRatioTracking, UnbiasedRayMarching,
    };
    let mut rng = rand_pcg::Pcg64Mcg::new(77);
    let mut out = Vec::new();
    let mut run = |name: &str, f: &mut dyn FnMut(&mut rand_pcg::Pcg64Mcg) -> f32| {
        let mut sum = 0.0f64;
        for _ in 0..n {
            let x = f(&mut rng);
            assert!(x.is_finite(), "{name}: {x}");
            sum += x as f64;
        }
        out.push((name.to_string(), sum / n as f64));
    };
    run("delta", &mut |r| {
        DeltaTracking.transmittance(medium, ray, t_max, r)
    });
    run("ratio", &mut |r| {
        RatioTracking::without_roulette().transmittance(medium, ray, t_max, r)
    });
    run("residual", &mut |r| {
        ResidualRatioTracking::default().transmittance(medium, ray, t_max, r)
    });
    run("next-flight", &mut |r| {
        NextFlightRatioTracking::default().transmittance(medium, ray, t_max, r)
    });
    run("power-series CMF", &mut |r| {
        PowerSeriesCmf::default().transmittance(medium, ray, t_max, r)
    });
    run("power-series cumulative", &mut |r| {
        PowerSeriesCumulative.transmittance(medium, ray, t_max, r)
    });
    run("unbiased ray marching", &mut |r| {
        UnbiasedRayMarching::default().transmittance(medium, ray, t_max, r)
    });
    run("ray marching", &mut |r| {
        RayMarching::new(volumetrics::transmittance::Steps::Count(16), true)
            .unwrap()
            .transmittance(medium, ray, t_max, r)
    });
    run("regular", &mut |r| {
        RegularTracking::default().transmittance(medium, ray, t_max, r)
    });
    let mut flight =
        |name: &str,
         f: &mut dyn FnMut(&mut rand_pcg::Pcg64Mcg) -> volumetrics::distance::FreeFlight| {
            let mut escaped = 0.0f64;
            for _ in 0..n {
                let flight = f(&mut rng);
                let w = flight.weight();
                assert!(w.is_finite(), "{name}: weight {w}");
                if let volumetrics::distance::FreeFlight::Collision {
                    t, coefficients, ..
                } = flight
                {
                    assert!((0.0..=t_max).contains(&t), "{name}: t = {t}");
                    assert!(coefficients.mu_t().is_finite());
                } else {
                    escaped += w as f64;
                }
            }
            out.push((name.to_string(), escaped / n as f64));
        };
    flight("delta flight", &mut |r| {
        DeltaFlight.sample(medium, ray, t_max, r)
    });
    flight("weighted delta", &mut |r| {
        WeightedDeltaTracking::default().sample(medium, ray, t_max, r)
    });
    flight("decomposition", &mut |r| {
        DecompositionTracking::default().sample(medium, ray, t_max, r)
    });
    out
}

/// Items 5 and 6: work beyond any budget. A 4^3 grid with one voxel at 1e30 under one
/// global majorant (ratio and delta tracking stalled), a procedural medium of majorant
/// 1e16 and a plausible fog of majorant optical depth 4e18 (the power-series order search
/// looped): every estimator and sampler returns at once, with the documented answer,
/// opaque (transmittance 0, escapes of weight 0), exact to f32 where the medium is dense.
#[test]
fn work_beyond_the_budget_returns_at_once_as_documented() {
    use volumetrics::medium::Grid;
    use volumetrics::track::MAX_MAJORANT_DEPTH;
    let start = std::time::Instant::now();
    let mut voxels = vec![0.0f32; 64];
    voxels[21] = 1e30;
    let scale = DensityScale::new(0.0, 1.0).unwrap();
    let spiky = Grid::new([4, 4, 4], voxels, Aabb::UNIT, scale)
        .unwrap()
        .with_majorant_resolution([1, 1, 1])
        .unwrap();
    let ray = Ray::new(Vec3::new(-1.0, 0.9, 0.9), Vec3::X).unwrap();
    let results = every_estimator(&spiky, &ray, f32::INFINITY, 50);
    for (name, mean) in &results {
        // Walk-based estimators and the power series: beyond the budget, opaque.
        if !name.contains("ray marching") {
            assert_eq!(*mean, 0.0, "{name}");
        }
    }
    let dense = Procedural::new(|_| 1e16, Aabb::UNIT, 1e16, scale).unwrap();
    let through = Ray::new(Vec3::new(-1.0, 0.5, 0.5), Vec3::X).unwrap();
    for (name, mean) in every_estimator(&dense, &through, 5.0, 50) {
        // T = exp(-1e16) = 0 exactly in f32.
        assert!(mean.abs() <= 1e-30, "{name}: {mean}");
    }
    let fog = ExponentialFog::new(0.001, 0.5, 0.5, -100.0, -99.0).unwrap();
    let up = Ray::new(Vec3::new(0.0, -101.0, 0.0), Vec3::new(0.1, 1.0, 0.0)).unwrap();
    assert!(fog.optical_depth(&up, 0.0, f32::INFINITY) as f64 > MAX_MAJORANT_DEPTH as f64);
    for (name, mean) in every_estimator(&fog, &up, f32::INFINITY, 50) {
        assert!(mean.abs() <= 1e-30, "{name}: {mean}");
    }
    assert!(
        start.elapsed().as_secs_f64() < 20.0,
        "{:?}",
        start.elapsed()
    );
}

/// Item 2: a small medium far from the ray's origin. The walk stepped `t` in f32, so at
/// `t ~ 1e6` the spacing of `t` (0.0625) swallowed the free paths (majorant 40: delta 0.297,
/// ratio 0.290 for an exact 0.368; at 4e6, 0.002), and a far oblique ray never returned. The
/// walk now re-bases such rays next to the medium.
#[test]
fn far_rays_are_unbiased_and_return() {
    use volumetrics::distance::DeltaFlight;
    use volumetrics::medium::Homogeneous;
    use volumetrics::transmittance::{DeltaTracking, RatioTracking};
    let scale = DensityScale::new(0.0, 1.0).unwrap();
    let unit = Procedural::new(|_| 1.0, Aabb::UNIT, 40.0, scale).unwrap();
    let exact = (-1.0f64).exp();
    for distance in [1e6f32, 4e6, 3e7] {
        let ray = Ray::new(Vec3::new(-distance, 0.5, 0.5), Vec3::X).unwrap();
        let mut rng = rand_pcg::Pcg64Mcg::new(12);
        let n = 20_000u64;
        let hits = (0..n)
            .filter(|_| DeltaTracking.transmittance(&unit, &ray, f32::INFINITY, &mut rng) == 1.0)
            .count() as u64;
        let test = binomial_test(hits, n, exact, four_sigma());
        assert!(test.passed(), "delta at {distance}: {test}");
        // Ratio tracking without roulette: factors 39/40, the estimate's variance is
        // E[T^2] - T^2 with E[T^2] = exp(-2 + 1/40) (a Poisson product): 4 sigma.
        let (mut sum, mut sq) = (0.0f64, 0.0f64);
        for _ in 0..n {
            let t = RatioTracking::without_roulette().transmittance(
                &unit,
                &ray,
                f32::INFINITY,
                &mut rng,
            ) as f64;
            sum += t;
            sq += t * t;
        }
        let mean = sum / n as f64;
        let variance = (-2.0f64 + 1.0 / 40.0).exp() - exact * exact;
        assert!(
            (mean - exact).abs() <= 4.0 * (variance / n as f64).sqrt(),
            "ratio at {distance}: {mean} vs {exact} ({})",
            sq / n as f64
        );
    }
    // The far oblique ray: it never returned from delta tracking.
    let medium = Homogeneous::bounded(0.66567916, 29.90366, Aabb::UNIT).unwrap();
    let ray = Ray::from_unit(
        Vec3::new(-8.528566e6, -5.219402e6, 1.4628723e5),
        Vec3::new(0.8528566, 0.5219402, -0.014628634),
    );
    let start = std::time::Instant::now();
    let mut rng = rand_pcg::Pcg64Mcg::new(13);
    for _ in 0..1000 {
        let _ = DeltaTracking.transmittance(&medium, &ray, f32::INFINITY, &mut rng);
        let _ = DeltaFlight.sample(&medium, &ray, f32::INFINITY, &mut rng);
    }
    assert!(start.elapsed().as_secs_f64() < 5.0);
    // A unit box 1e7 away: the f32 clip gives it a length of 2.0 (the spacing of t there is
    // 1), the re-based walk its true length, so residual ratio tracking (the closed form on
    // a constant piece) returns exp(-mu_t L) with L from an f64 slab test.
    let d = Vec3::new(1.0, 0.31, 0.17).normalize();
    let origin = Vec3::splat(0.5) - d * 1e7;
    let ray = Ray::from_unit(origin, d);
    let medium = Homogeneous::bounded(0.0, 1.0, Aabb::UNIT).unwrap();
    let length = f64_clip_length(&ray, Aabb::UNIT);
    assert!(length > 1.0 && length < 1.25, "{length}");
    let t = volumetrics::transmittance::ResidualRatioTracking::default().transmittance(
        &medium,
        &ray,
        f32::INFINITY,
        &mut rng,
    ) as f64;
    assert!(
        (t - (-length).exp()).abs() < 1e-3,
        "{t} vs {}",
        (-length).exp()
    );
    let analytic = Analytic.transmittance(&medium, &ray, f32::INFINITY, &mut rng) as f64;
    assert!(
        (analytic - (-length).exp()).abs() < 1e-3,
        "{analytic} vs {}",
        (-length).exp()
    );
}

/// The length of the ray inside `b`, by the slab test in f64.
fn f64_clip_length(ray: &Ray, b: Aabb) -> f64 {
    let (o, d) = (ray.origin().as_dvec3(), ray.direction().as_dvec3());
    let (lo, hi) = (b.min().as_dvec3(), b.max().as_dvec3());
    let (mut t0, mut t1) = (0.0f64, f64::INFINITY);
    for a in 0..3 {
        let (p, q) = ((lo[a] - o[a]) / d[a], (hi[a] - o[a]) / d[a]);
        t0 = t0.max(p.min(q));
        t1 = t1.min(p.max(q));
    }
    (t1 - t0).max(0.0)
}

/// Item 13: an invalid `t_max` (NaN, negative) meant different things to different
/// estimators (NaN acted as infinity on a bounded medium, gave T = 1 on an unbounded one).
/// It is now an empty segment for all of them (`TransmittanceEstimator`'s docs): T = 1, and
/// every flight an escape of weight 1.
#[test]
fn invalid_t_max_is_an_empty_segment_everywhere() {
    use volumetrics::distance::{DistanceSampler, FreeFlight};
    use volumetrics::medium::Homogeneous;
    let ray = Ray::new(Vec3::new(-1.0, 0.5, 0.5), Vec3::X).unwrap();
    let bounded = Homogeneous::bounded(0.5, 1.5, Aabb::UNIT).unwrap();
    let unbounded = Homogeneous::unbounded(0.5, 1.5).unwrap();
    let scale = DensityScale::new(0.5, 1.5).unwrap();
    let procedural = Procedural::new(|p: Vec3| p.x, Aabb::UNIT, 1.0, scale).unwrap();
    let fog = ExponentialFog::new(1.0, 0.5, 0.5, 0.0, 1.0).unwrap();
    for t_max in [f32::NAN, -1.0, f32::NEG_INFINITY, -1e-30, -0.0] {
        for (name, mean) in every_estimator(&procedural, &ray, t_max, 20)
            .into_iter()
            .chain(every_estimator(&bounded, &ray, t_max, 20))
            .chain(every_estimator(&unbounded, &ray, t_max, 20))
            .chain(every_estimator(&fog, &ray, t_max, 20))
        {
            assert_eq!(mean, 1.0, "{name}, t_max {t_max}");
        }
        let mut rng = rand_pcg::Pcg64Mcg::new(3);
        for medium in [&bounded, &unbounded] {
            assert_eq!(Analytic.transmittance(medium, &ray, t_max, &mut rng), 1.0);
            assert_eq!(
                AnalyticFlight.sample(medium, &ray, t_max, &mut rng),
                FreeFlight::Escape { weight: 1.0 }
            );
        }
        assert_eq!(Analytic.transmittance(&fog, &ray, t_max, &mut rng), 1.0);
    }
}

/// Item 12: residual ratio tracking and unbiased ray marching accepted `Blend(NaN)`,
/// `Fixed(-1)` and `Fixed(inf)` (and returned NaN), while decomposition tracking refused
/// them. One check, `Control::validated`, now serves all three.
#[test]
fn every_control_taker_refuses_the_same_invalid_controls() {
    use volumetrics::distance::DecompositionTracking;
    use volumetrics::transmittance::{
        Control, ControlError, ResidualRatioTracking, UnbiasedRayMarching, UnbiasedRayMarchingError,
    };
    let invalid = [
        Control::Blend(f32::NAN),
        Control::Blend(-0.1),
        Control::Blend(1.5),
        Control::Fixed(-1.0),
        Control::Fixed(f32::INFINITY),
        Control::Fixed(f32::NAN),
    ];
    for c in invalid {
        assert_eq!(c.validated(), Err(ControlError), "{c:?}");
        assert_eq!(ResidualRatioTracking::new(c, None), Err(ControlError));
        assert_eq!(
            UnbiasedRayMarching::new(c),
            Err(UnbiasedRayMarchingError::InvalidControl)
        );
        assert_eq!(
            UnbiasedRayMarching::with_lookups_per_estimate(c, 4),
            Err(UnbiasedRayMarchingError::InvalidControl)
        );
        assert!(DecompositionTracking::new(c).is_err());
    }
    for c in [
        Control::Minorant,
        Control::Blend(0.0),
        Control::Blend(1.0),
        Control::Fixed(0.0),
        Control::Fixed(f32::MAX),
    ] {
        assert_eq!(c.validated(), Ok(c));
        assert!(ResidualRatioTracking::new(c, None).is_ok());
        assert!(UnbiasedRayMarching::new(c).is_ok());
        assert!(DecompositionTracking::new(c).is_ok());
    }
}

/// Item 14: residual ratio tracking multiplied the weight by `exp(-tau_c)` first; past
/// `tau_c ~ 87.3` that is a denormal, and the denormal stop (which assumes the weight only
/// shrinks, while residual factors exceed 1 where the control lies above mu_t) ended the
/// walk: mean 0. Now the control's factor is kept in log space until the factors are in.
#[test]
fn residual_ratio_tracking_survives_a_control_optical_depth_above_87() {
    use volumetrics::counting::Counting;
    use volumetrics::transmittance::{Control, ResidualRatioTracking};
    let scale = DensityScale::new(0.0, 1.0).unwrap();
    let ray = Ray::new(Vec3::new(-1.0, 0.5, 0.5), Vec3::X).unwrap();
    // The case: mu_t = 1, bound 250, Fixed(90). Each estimate is exactly
    // exp(-90) f^K with f = 1 + 89/160 and K its number of lookups.
    let medium = Counting::new(Procedural::new(|_| 1.0, Aabb::UNIT, 250.0, scale).unwrap());
    let estimator = ResidualRatioTracking::new(Control::Fixed(90.0), None).unwrap();
    let mut rng = rand_pcg::Pcg64Mcg::new(14);
    let f = 1.0 + 89.0 / 160.0f64;
    for _ in 0..200 {
        let before = medium.counts().lookups;
        let t = estimator.transmittance(&medium, &ray, 3.0, &mut rng) as f64;
        let k = (medium.counts().lookups - before) as f64;
        let exact = (-90.0 + k * f.ln()).exp();
        assert!(
            (t - exact).abs() <= 1e-5 * exact + 1e-44,
            "K = {k}: {t} vs {exact}"
        );
    }
    // Unbiased where the variance is workable: bound 4000, Fixed(90) (tau_c = 90), whose
    // relative variance is exp((mu_c - mu_t)^2 L / rate) - 1 = exp(89^2 / 3910) - 1.
    let medium = Procedural::new(|_| 1.0, Aabb::UNIT, 4000.0, scale).unwrap();
    let n = 20_000;
    let exact = (-1.0f64).exp();
    let mut sum = 0.0;
    for _ in 0..n {
        sum += estimator.transmittance(&medium, &ray, 3.0, &mut rng) as f64;
    }
    let mean = sum / n as f64;
    let variance = exact * exact * ((89.0f64 * 89.0 / 3910.0).exp() - 1.0);
    let sigma = (variance / n as f64).sqrt();
    assert!(
        (mean - exact).abs() <= 4.0 * sigma,
        "{mean} vs {exact} (sigma {sigma})"
    );
    // The minorant control on a dense piece still ends at once with exp(-tau) = 0.
    let dense = Procedural::new(|_| 1e5, Aabb::UNIT, 1e5, scale).unwrap();
    let t = ResidualRatioTracking::default().transmittance(&dense, &ray, 3.0, &mut rng);
    assert_eq!(t, 0.0);
}

/// Item 11: the docs promised estimates in `[0, 1]` under a bounding majorant, but
/// next-flight ratio tracking and both power series exceed 1 (with correct means). The
/// ranges now documented hold estimate by estimate, values above 1 occur, and the means are
/// `T` (4 standard errors).
#[test]
fn documented_ranges_of_the_estimators_that_exceed_one() {
    use volumetrics::counting::Counting;
    use volumetrics::transmittance::{
        NextFlightRatioTracking, PowerSeriesCmf, PowerSeriesCumulative,
    };
    let scale = DensityScale::new(0.0, 1.0).unwrap();
    // A thin medium (tau = 0.2) under a loose bounding majorant (tau_bar = 1.0).
    let medium = Counting::new(Procedural::new(|_| 0.2, Aabb::UNIT, 1.0, scale).unwrap());
    let ray = Ray::new(Vec3::new(-1.0, 0.5, 0.5), Vec3::X).unwrap();
    let (tau_bar, exact) = (1.0f64, (-0.2f64).exp());
    let max_pmf = (-tau_bar).exp(); // P(0) = P(1) = exp(-1) at tau_bar = 1
    let mut rng = rand_pcg::Pcg64Mcg::new(11);
    let n = 40_000;
    type Bound = fn(f64, f64, f64) -> f64;
    let cases: [(&str, Bound); 3] = [
        ("next-flight", |k, _, _| 1.0 + k),
        ("power-series CMF", |r, pmf, _| 1.0 + r * pmf),
        ("power-series cumulative", |r, _, e| 1.0 + r * e),
    ];
    for (name, bound) in cases {
        let (mut sum, mut sq, mut above) = (0.0f64, 0.0f64, 0usize);
        for _ in 0..n {
            let before = medium.counts().lookups;
            let t = match name {
                "next-flight" => NextFlightRatioTracking::without_roulette()
                    .transmittance(&medium, &ray, 3.0, &mut rng),
                "power-series CMF" => {
                    PowerSeriesCmf::default().transmittance(&medium, &ray, 3.0, &mut rng)
                }
                _ => PowerSeriesCumulative.transmittance(&medium, &ray, 3.0, &mut rng),
            } as f64;
            let lookups = (medium.counts().lookups - before) as f64;
            // (Roulette terms and tentative collisions are at most the lookups.)
            let limit = bound(lookups, max_pmf, (-tau_bar).exp());
            assert!(
                t >= 0.0 && t <= limit * (1.0 + 1e-6),
                "{name}: {t} outside [0, {limit}]"
            );
            above += (t > 1.0) as usize;
            sum += t;
            sq += t * t;
        }
        let mean = sum / n as f64;
        let se = ((sq / n as f64 - mean * mean) / n as f64).sqrt();
        assert!(above > 0, "{name}: no estimate above 1");
        assert!(
            (mean - exact).abs() <= 4.0 * se,
            "{name}: {mean} vs {exact} (se {se})"
        );
    }
}

/// Item 3 (in part): `AnalyticFlight` returned collisions where `mu_t = 0` for rays entering
/// a dense box along an edge or through a corner (the entry point rounds outside the box).
/// `Homogeneous`'s inverse optical depth now returns a distance whose f32 point lies in the
/// box.
#[test]
fn analytic_flights_into_edges_and_corners_collide_inside_the_medium() {
    use volumetrics::distance::FreeFlight;
    use volumetrics::medium::Homogeneous;
    let medium = Homogeneous::bounded(0.0, 1e4, Aabb::UNIT).unwrap();
    let mut rng = rand_pcg::Pcg64Mcg::new(33);
    let u = |r: &mut rand_pcg::Pcg64Mcg| volumetrics::random::uniform(r);
    let (mut collisions, mut vacuum) = (0, 0);
    for i in 0..20_000 {
        // A point on an edge or a corner of the unit box, approached obliquely.
        let mut target = Vec3::new(u(&mut rng), u(&mut rng), u(&mut rng));
        for a in 0..3 {
            if (i >> a) & 1 == 1 || a == i % 3 {
                target[a] = if u(&mut rng) < 0.5 { 0.0 } else { 1.0 };
            }
        }
        let d = Vec3::new(u(&mut rng), u(&mut rng), u(&mut rng)) * 2.0 - 1.0;
        let Ok(ray) = Ray::new(target - d * (1.0 + 3.0 * u(&mut rng)), d) else {
            continue;
        };
        if let FreeFlight::Collision { coefficients, .. } =
            AnalyticFlight.sample(&medium, &ray, f32::INFINITY, &mut rng)
        {
            collisions += 1;
            vacuum += (coefficients.mu_t() == 0.0) as usize;
        }
    }
    assert!(collisions > 1000, "{collisions}");
    assert_eq!(vacuum, 0, "{vacuum} of {collisions} collisions in vacuum");
}

/// Found by the torture suite: a horizontal fog ray's constant piece promised
/// `mu_t = a exp(-b h)` while its lookups compute `mu_a + mu_s` (an ulp above): ratio
/// tracking's factor came out `-1.2e-7`. And decomposition tracking on a medium of subnormal
/// extinction placed its control collision at `t = inf`.
#[test]
fn torture_findings_horizontal_fog_and_subnormal_control() {
    use volumetrics::distance::{DecompositionTracking, FreeFlight};
    use volumetrics::medium::Homogeneous;
    let mut rng = rand_pcg::Pcg64Mcg::new(8459);
    for albedo in [0.1f32, 0.3, 0.7, 0.9, 0.123_456] {
        for h in [0.3254099f32, 0.5, 0.77, 1.0] {
            let fog = ExponentialFog::new(3.7, 0.8, albedo, 0.0, 2.0).unwrap();
            let ray = Ray::from_unit(Vec3::new(6.1, h, 2.3), Vec3::new(-0.0, -0.0, 1.0));
            let piece = fog.majorants(&ray, 0.0, 10.0).next().unwrap();
            assert!(piece.is_constant());
            let lookup = fog.coefficients(ray.at(1.0)).mu_t();
            assert_eq!(lookup, piece.majorant, "albedo {albedo}, h {h}");
        }
    }
    let faint = Homogeneous::unbounded(f32::from_bits(3), 0.0).unwrap();
    let ray = Ray::new(Vec3::ZERO, Vec3::X).unwrap();
    for _ in 0..100 {
        match DecompositionTracking::default().sample(&faint, &ray, f32::INFINITY, &mut rng) {
            FreeFlight::Collision { t, point, .. } => {
                assert!(t.is_finite() && point.is_finite(), "collision at {t}")
            }
            FreeFlight::Escape { weight } => assert_eq!(weight, 1.0),
        }
    }
}

/// Item 2 for the estimators that place their own lookups (power series, ray marching):
/// their piece table is re-based next to a far medium as the walk is, so a smooth medium
/// `1e6` away gives the same answers as one at the origin.
#[test]
fn far_rays_for_the_piece_based_estimators() {
    use volumetrics::transmittance::{PowerSeriesCmf, RayMarching, Steps};
    let scale = DensityScale::new(0.0, 1.0).unwrap();
    // A ramp d = x - x_min across a unit box, tau = 1/2 along x.
    for offset in [0.0f32, 1e6, 8e6] {
        let b = Aabb::new(
            Vec3::new(offset, 0.0, 0.0),
            Vec3::new(offset + 1.0, 1.0, 1.0),
        )
        .unwrap();
        let ramp =
            Procedural::new(move |p: Vec3| (p.x - offset).clamp(0.0, 1.0), b, 1.0, scale).unwrap();
        let ray = Ray::new(Vec3::new(-1e6, 0.5, 0.5), Vec3::X).unwrap();
        let mut rng = rand_pcg::Pcg64Mcg::new(21);
        // The midpoint rule of a linear ramp is exact: 1/2.
        let fixed = RayMarching::new(Steps::Count(64), false).unwrap();
        let t = fixed.transmittance(&ramp, &ray, f32::INFINITY, &mut rng) as f64;
        assert!((t - (-0.5f64).exp()).abs() < 1e-3, "offset {offset}: {t}");
        let n = 20_000;
        let (mut sum, mut sq) = (0.0f64, 0.0f64);
        for _ in 0..n {
            let t = PowerSeriesCmf::default().transmittance(&ramp, &ray, f32::INFINITY, &mut rng)
                as f64;
            sum += t;
            sq += t * t;
        }
        let mean = sum / n as f64;
        let se = ((sq / n as f64 - mean * mean) / n as f64).sqrt();
        assert!(
            (mean - (-0.5f64).exp()).abs() <= 4.0 * se + 1e-6,
            "offset {offset}: {mean}"
        );
    }
}

/// Decomposition tracking (minorant control) on `medium`, a thin box `[0, 1] x [0, 1e-5] x
/// [0, 1]`, along 4000 random rays through it (2 flights each): `(flights, weights != 1,
/// lowest weight)`.
fn decomposition_weights_on_a_thin_box<M: Medium>(medium: &M) -> (usize, usize, f32) {
    use volumetrics::distance::DecompositionTracking;
    let mut rng = rand_pcg::Pcg64Mcg::new(3);
    let mut u = move || volumetrics::random::uniform(&mut rng);
    let mut flights = rand_pcg::Pcg64Mcg::new(4);
    let sampler = DecompositionTracking::default();
    let (mut checked, mut bad, mut lowest) = (0, 0, 1.0f32);
    for _ in 0..4000 {
        let target = Vec3::new(u(), 1e-5 * u(), u());
        let d = Vec3::new(u() - 0.5, u() - 0.5, u() - 0.5);
        let Ok(ray) = Ray::new(target - d.normalize_or_zero() * (0.5 + u()), d) else {
            continue;
        };
        for _ in 0..2 {
            let w = sampler
                .sample(medium, &ray, f32::INFINITY, &mut flights)
                .weight();
            checked += 1;
            bad += (w != 1.0) as usize;
            lowest = lowest.min(w);
        }
    }
    (checked, bad, lowest)
}

/// Item 3: decomposition tracking's minorant control gave weights down to -4 on thin boxes
/// and grazing rays, where lookups round outside the box and read vacuum, below the
/// minorant: across a box `1e-5` thick, the f32 distances near 1 are `1.2e-7` apart, and the
/// points of the clipped stretch's first and last distances may round outside. Procedural
/// media narrow their piece to the distances whose f32 points lie in the box
/// (`Aabb::clip_inside`): every weight is 1.
#[test]
fn decomposition_weights_stay_one_on_thin_boxes_and_grazing_rays() {
    let scale = DensityScale::new(0.2, 0.8).unwrap();
    let b = Aabb::new(Vec3::ZERO, Vec3::new(1.0, 1e-5, 1.0)).unwrap();
    let procedural = Procedural::new(|_| 1e5, b, 2e5, scale)
        .unwrap()
        .with_min_density(1e5)
        .unwrap();
    let (checked, bad, lowest) = decomposition_weights_on_a_thin_box(&procedural);
    assert_eq!(
        bad, 0,
        "{bad} of {checked} weights differ from 1 (lowest {lowest})"
    );
}

/// Item 3 for grids: a thin `2^3` grid of voxels alternating `1e5` and `2e5` (every cell's
/// minorant `1e5`, less three ulps), under its `2^3` majorant grid and under one global majorant: a lookup
/// whose f32 point rounds outside the box read vacuum, below the piece's minorant (19 of
/// 8000 weights differed from 1, down to -3). The majorant grid's clip is narrowed to the
/// distances whose f32 points lie in the box, as `Procedural`'s.
#[test]
fn decomposition_weights_stay_one_on_thin_grids_and_grazing_rays() {
    use volumetrics::medium::Grid;
    let scale = DensityScale::new(0.2, 0.8).unwrap();
    let b = Aabb::new(Vec3::ZERO, Vec3::new(1.0, 1e-5, 1.0)).unwrap();
    let voxels = (0..8u32)
        .map(|i| {
            if (i ^ (i >> 1) ^ (i >> 2)) & 1 == 0 {
                1e5
            } else {
                2e5
            }
        })
        .collect();
    let grid = Grid::new([2; 3], voxels, b, scale).unwrap();
    for cells in [[2; 3], [1; 3]] {
        let grid = grid.clone().with_majorant_resolution(cells).unwrap();
        let minorant = grid.majorant_grid().cell([0; 3]).unwrap().minorant;
        assert!((0.99e5..=1e5).contains(&minorant), "{minorant}");
        let (checked, bad, lowest) = decomposition_weights_on_a_thin_box(&grid);
        assert_eq!(
            bad, 0,
            "{cells:?} cells: {bad} of {checked} weights differ from 1 (lowest {lowest})"
        );
    }
}

/// Found by the torture run (case 73958): a `4^3` grid in a box `0.004` to `0.09` wide at
/// `17820`, where one ulp of a coordinate is `0.002` and a lookup's continuous index is off by
/// up to two voxels, under `3^3` majorant cells: lookups read voxels outside their cell's
/// footprint (`13.5` where the piece promised `6.25`) and next-flight ratio tracking returned
/// `-0.18`. The trilinear footprint is now widened by what rounding can move an index there.
#[test]
fn majorant_cells_bound_lookups_in_a_box_a_few_ulps_wide() {
    use volumetrics::medium::Grid;
    use volumetrics::transmittance::NextFlightRatioTracking;
    let voxels = vec![
        0.7381511,
        1.192211e-39,
        0.63840425,
        2.042364e-39,
        0.94816345,
        9.251814e-39,
        0.0,
        8.505384,
        4.0965537e-5,
        28.144953,
        2.457963e-39,
        0.0,
        0.5762011,
        5.27075e-40,
        0.0,
        39714.96,
        1.660927e-39,
        6.5006394,
        0.0005002771,
        0.0,
        9.769485e-9,
        0.0,
        0.6144123,
        0.0,
        0.0,
        10.85186,
        5.339241e-39,
        4.0799264e-10,
        5.035535e-39,
        1.1647645e-38,
        4.196567e-8,
        0.40939045,
        0.0,
        1.1054468e-5,
        0.50316244,
        1.371922e-39,
        0.0,
        0.0,
        1.989692e-39,
        0.0,
        5.331464e-39,
        8.584298e-39,
        0.055499554,
        0.2819615,
        1.810934e-39,
        0.6293521,
        1.628179e-9,
        0.0,
        0.0,
        1.1446102e-38,
        0.0,
        0.0,
        8.144588e-10,
        8.339252e-39,
        0.0,
        132.65814,
        2.851621e-39,
        7.760214e-10,
        8.856035e-39,
        0.0,
        766288.9,
        17472.791,
        9.00833e-39,
        6.739974e-39,
    ];
    let b = Aabb::new(
        Vec3::new(17820.48, 17820.486, 17820.443),
        Vec3::new(17820.496, 17820.49, 17820.533),
    )
    .unwrap();
    let scale = DensityScale::new(0.94260377, 0.019406365).unwrap();
    let grid = Grid::new([4; 3], voxels, b, scale)
        .unwrap()
        .with_majorant_resolution([3; 3])
        .unwrap();
    let ray = Ray::new(
        Vec3::new(17819.627, 17820.488, 17820.625),
        Vec3::new(0.9782511, -3.0078854e-5, -0.20742448),
    )
    .unwrap();
    // Every f32 distance of every piece: its lookup is at most the piece's majorant.
    let mut checked = 0;
    for piece in grid.majorants(&ray, 0.0, f32::INFINITY) {
        let mut t = piece.t_min;
        while t < piece.t_max {
            let mu_t = grid.coefficients(ray.at(t)).mu_t();
            assert!(mu_t <= piece.majorant, "{mu_t} > {} at {t}", piece.majorant);
            checked += 1;
            t = f32::from_bits(t.to_bits() + 1);
        }
    }
    assert!(checked > 100, "{checked}");
    let mut rng = rand_pcg::Pcg64Mcg::new(73958);
    for _ in 0..2000 {
        let t =
            NextFlightRatioTracking::default().transmittance(&grid, &ray, f32::INFINITY, &mut rng);
        assert!(t >= 0.0, "{t}");
    }
}

/// The torture suite's cost (its 10^6-case run took about 3 h, 70% of it in the ray
/// marchers' `2^20`-point combs on thick cases): a march now stops once its partial sum
/// makes `exp(-X)` exactly `0` in f64 whatever the rest of the comb, so on a thick medium
/// the marchers give the same estimate (0) at a small fraction of the lookups.
#[test]
fn ray_marchers_stop_their_combs_where_the_estimate_is_decided() {
    use volumetrics::counting::Counting;
    use volumetrics::transmittance::{
        DebiasedRayMarching, JackknifeRayMarching, RayMarching, ShadowRayMarching,
        UnbiasedRayMarching,
    };
    let scale = DensityScale::new(0.5, 0.5).unwrap();
    // mu_t = 5e5 under a bound of 1e6 over the unit box: tau = 5e5, control depth 5e5, combs
    // of 2.5e5 to 3.8e5 points before.
    let thick = Counting::new(Procedural::new(|_| 5e5, Aabb::UNIT, 1e6, scale).unwrap());
    let ray = Ray::new(Vec3::new(-1.0, 0.5, 0.5), Vec3::X).unwrap();
    let mut rng = rand_pcg::Pcg64Mcg::new(29);
    // 2^20 steps of about 1e-6: 0.5 of optical depth per step, 1500 steps to saturate.
    let marcher =
        RayMarching::new(volumetrics::transmittance::Steps::Count(1 << 20), true).unwrap();
    type Estimate<'a> = &'a dyn Fn(&mut rand_pcg::Pcg64Mcg) -> f32;
    let estimators: [(&str, Estimate, u64); 5] = [
        (
            "jackknife",
            &|g| JackknifeRayMarching::default().transmittance(&thick, &ray, 5.0, g),
            2 * 1501,
        ),
        (
            "debiased",
            &|g| DebiasedRayMarching::default().transmittance(&thick, &ray, 5.0, g),
            8 * 1501,
        ),
        (
            "unbiased",
            &|g| UnbiasedRayMarching::default().transmittance(&thick, &ray, 5.0, g),
            2 * 751,
        ),
        (
            "shadow",
            &|g| ShadowRayMarching::default().transmittance(&thick, &ray, 5.0, g),
            751,
        ),
        (
            "ray marching",
            &|g| marcher.transmittance(&thick, &ray, 5.0, g),
            1501,
        ),
    ];
    for (name, estimate, mean_bound) in estimators {
        thick.reset();
        let n = 200;
        for _ in 0..n {
            assert_eq!(estimate(&mut rng), 0.0, "{name}");
        }
        let mean = thick.lookups() as f64 / n as f64;
        println!("MARCH: {name}: {mean} lookups per estimate");
        // (The bound: about `cap / (mu_t h)` points per march; the unbiased estimator's
        // higher orders, one estimate in ten, march a few more combs.)
        assert!(
            mean <= mean_bound as f64 * 1.5,
            "{name}: {mean} lookups per estimate"
        );
    }
    // Mixed marches: a spike of mu_t = 1e7 over 1e-3 of the ray, marched by the jackknife
    // with 4 points, which hit it with probability q = 0.004. A hit saturates (X = 2.5e6)
    // and a miss is exactly 0, so the estimates are exactly 1 (both miss), -1/2 (one hits:
    // 2 exp(-X/2) - (0 + 1) / 2 with exp(-X/2) = 0 in f64) or 0 (both hit).
    let spike = Procedural::new(
        |p: Vec3| if (p.x - 0.5).abs() < 5e-4 { 1e7 } else { 0.0 },
        Aabb::UNIT,
        1e7,
        scale,
    )
    .unwrap();
    let jackknife = JackknifeRayMarching::new(Some(4)).unwrap();
    let n = 200_000;
    let (mut sum, mut sum_sq) = (0.0f64, 0.0f64);
    for _ in 0..n {
        let t = jackknife.transmittance(&spike, &ray, 5.0, &mut rng);
        assert!(t == 1.0 || t == -0.5 || t == 0.0, "{t}");
        sum += t as f64;
        sum_sq += (t as f64).powi(2);
    }
    let q = 0.004f64;
    let exact = (1.0 - q).powi(2) - q * (1.0 - q);
    let mean = sum / n as f64;
    let sigma = ((sum_sq / n as f64 - mean * mean) / n as f64).sqrt();
    assert!(
        (mean - exact).abs() < 4.0 * sigma,
        "{mean} vs {exact} (sigma {sigma})"
    );
}

/// Item 15: `Control::Blend(0.5)` is unbiased, but where `mu_t` sits at its piece's minorant
/// its relative variance is `exp(d f^2 / (1 - f)) - 1 = exp(d / 2) - 1` with `d = Int (mu_bar -
/// mu_min)` (the documented rule for when a control is unusable), while the default, the
/// minorant control, has none. Here `d = 1`: the border-clamped half of a two-voxel grid
/// (`mu_t = 1` exactly) under one majorant cell `[1, 3]`, crossed over a length of `0.5`.
#[test]
fn blend_control_variance_follows_its_documented_closed_form_and_the_default_is_safe() {
    use volumetrics::medium::Grid;
    use volumetrics::transmittance::{Control, ResidualRatioTracking};
    assert_eq!(
        ResidualRatioTracking::default().control(),
        Control::Minorant
    );
    let b = Aabb::new(Vec3::ZERO, Vec3::new(1.0, 0.5, 1.0)).unwrap();
    let scale = DensityScale::new(0.0, 1.0).unwrap();
    let grid = Grid::new([2, 1, 1], vec![1.0, 3.0], b, scale)
        .unwrap()
        .with_majorant_resolution([1, 1, 1])
        .unwrap();
    // x = 0.1 lies before the first voxel centre: mu_t = 1 all along the ray.
    let ray = Ray::new(Vec3::new(0.1, -1.0, 0.5), Vec3::Y).unwrap();
    let exact = (-0.5f64).exp();
    let (n, d) = (1_000_000, 1.0f64);
    let mut rng = rand_pcg::Pcg64Mcg::new(31);
    let moments = |estimator: &ResidualRatioTracking, rng: &mut rand_pcg::Pcg64Mcg| {
        let (mut s1, mut s2) = (0.0f64, 0.0f64);
        for _ in 0..n {
            let t = estimator.transmittance(&grid, &ray, 5.0, rng) as f64;
            s1 += t;
            s2 += t * t;
        }
        (s1 / n as f64, s2 / n as f64)
    };
    let blend = ResidualRatioTracking::new(Control::Blend(0.5), None).unwrap();
    let (mean, second) = moments(&blend, &mut rng);
    // Predicted: E[w^2] = T^2 exp(d / 2); E[w^4] = T^4 exp(lambda (2^4 - 1) - 4 lambda (2 - 1))
    // with lambda = mu_bar_r L = 0.5 tentative collisions, each a factor 2.
    let predicted_second = exact * exact * (d / 2.0).exp();
    let fourth = exact.powi(4) * (0.5f64 * 15.0 - 0.5 * 4.0).exp();
    let sigma_mean = ((predicted_second - exact * exact) / n as f64).sqrt();
    let sigma_second = ((fourth - predicted_second * predicted_second) / n as f64).sqrt();
    assert!((mean - exact).abs() < 4.0 * sigma_mean, "{mean} vs {exact}");
    assert!(
        (second - predicted_second).abs() < 4.0 * sigma_second,
        "E[T^2] {second} vs {predicted_second} (sigma {sigma_second})"
    );
    let relative_variance = second / (mean * mean) - 1.0;
    println!(
        "ITEM 15: Blend(0.5) relative variance {relative_variance:.4} (exp(d / 2) - 1 = {:.4})",
        (d / 2.0).exp() - 1.0
    );
    // The minorant control: every factor 1 - (mu_t - mu_min) / mu_bar_r with mu_t at the
    // minorant (within the three ulps the trilinear bounds are widened by): no variance.
    let (mean, second) = moments(&ResidualRatioTracking::default(), &mut rng);
    assert!((mean - exact).abs() < 1e-6, "{mean}");
    assert!(second / (mean * mean) - 1.0 < 1e-9);
}

/// The torture suite's case 370325 (the eighth session's shard): a ray grazing the upper x
/// face of a box two ulps wide, far from the origin. The DDA's crossing of that face rounded
/// before the clip's end, and the walk ended there, giving the rest of the ray (every z cell)
/// the first cell's bound: lookups of 3.7e7 under a majorant of 98, ratio tracking `-inf`.
/// Every piece, flat and from the pyramid, now bounds the lookups along it, and ratio
/// tracking stays in `[0, 1]`.
#[test]
fn a_ray_grazing_a_face_a_few_ulps_wide_keeps_its_bounds() {
    let b = Aabb::new(
        Vec3::new(902.5683, -2531.821, 902.2488),
        Vec3::new(902.5684, 4336.958, 902.88794),
    )
    .unwrap();
    #[rustfmt::skip]
    let voxels: Vec<f32> = vec![
        4.054776e-39, 5.872e-39, 2.740931e-39, 0.33624423, 0.2268548, 0.0, 0.91354734,
        5.717581e-39, 0.31430757, 9.157138e-39, 4.103421e-39, 0.24236685, 0.0, 0.0,
        1.7799777e-6, 0.0, 0.0, 7.190388e-39, 7.9714217, 0.07641441, 0.0, 0.0, 0.0, 0.0,
        0.7081367, 1.586457e-9, 0.81623554, 0.0, 2.55526e-39, 0.38101292, 8.996141e-39,
        0.814876, 1637.1825, 0.58816147, 0.0, 0.0, 0.45230234, 1.451461e-39, 122.09088,
        0.9581716, 0.0, 0.0, 3.299359e-39, 0.0, 7.2415954e-5, 9.729752e-39, 1.6196614e-7,
        3.94921e-39, 0.04992515, 2.5257492e-9, 0.0, 0.0, 0.0, 0.15531057, 0.57217586,
        0.78212845, 4.465246e-39, 0.75545865, 2339940.5, 0.14361364, 0.5568407, 65313856.0,
        0.0, 0.26197994, 0.48075154, 6166.065, 0.0, 0.0, 259191.52, 1.0643623e-38, 0.0,
        2.008672e-39, 0.96063006, 0.0, 0.27850688, 0.0, 0.0, 0.10589755, 0.0, 0.121447384,
        5.351504e-39, 8.497213e-39, 0.006610611, 1.1307062e-38, 0.5482991, 4.42453e-39, 0.0,
        29003750.0, 0.0, 0.4969312, 9.539187e-39, 0.0, 0.12537724, 1.0454395, 0.0, 0.7560076,
        0.006591511, 0.0, 0.0, 0.5543988, 0.3071674, 0.0, 0.010798991, 1.1307684e-9,
        8.845761e-39, 8.032837e-39, 9.643416, 9.308742e-39, 4.5220213e-7, 411.12137,
        1.4722053e-6, 0.6532718, 0.89623505, 0.0, 833165500.0, 0.0, 4.791828e-7, 1.1460866e-38,
        0.52541506, 1.0088228e-38, 0.00015819256, 0.0, 0.16056567, 0.0, 71697670.0,
    ];
    let scale = DensityScale::new(0.48683608, 0.3196192).unwrap();
    let dense = Grid::new([5, 5, 5], voxels, b, scale).unwrap();
    let sparse = SparseGrid::from_dense(&dense)
        .with_majorant_resolution([5, 5, 5])
        .unwrap();
    let ray = Ray::new(
        Vec3::new(902.5679, 2200.402, -171.23486),
        Vec3::new(5.019691e-7, 0.0, 1.0),
    )
    .unwrap();
    for c in [Coarseness::FINEST, Coarseness::BALANCED] {
        let mut pieces = 0;
        for s in sparse.majorants_with(&ray, 0.0, f32::INFINITY, c) {
            pieces += 1;
            for k in 0..=1000 {
                let t = s.t_min + (s.t_max - s.t_min) * k as f32 / 1000.0;
                let mu = sparse.coefficients(ray.at(t)).mu_t();
                assert!(mu <= s.majorant, "{c:?}: mu_t {mu} above {s:?} at t = {t}");
            }
        }
        assert!(pieces > 1, "{c:?}: the ray crosses several z cells");
        for seed in 0..64 {
            let estimator = RatioTracking::default().with_coarseness(c);
            for t in [
                estimator.transmittance(
                    &sparse,
                    &ray,
                    f32::INFINITY,
                    &mut rand_pcg::Pcg64Mcg::new(seed),
                ),
                estimator.transmittance(
                    &dense,
                    &ray,
                    f32::INFINITY,
                    &mut rand_pcg::Pcg64Mcg::new(seed),
                ),
            ] {
                assert!((0.0..=1.0).contains(&t), "{c:?}: {t}");
            }
        }
    }
}

/// The far placed grid of [`a_medium_placed_far_out_is_looked_up_on_its_local_line`]: an
/// 8^3 trilinear grid of high contrast (one voxel in five dense) in the unit box, placed by
/// the skewed map of torture case 732206, at `translation`.
fn placed_contrast_grid(translation: Vec3) -> Transformed<Grid> {
    let voxels: Vec<f32> = (0..512u32)
        .map(|i| {
            let h = i.wrapping_mul(2_654_435_761) >> 8;
            let u = h as f32 / (1 << 24) as f32;
            if h % 5 == 0 { 40.0 * u } else { 0.5 * u }
        })
        .collect();
    let scale = DensityScale::new(0.5, 1.5).unwrap();
    let grid = Grid::new([8; 3], voxels, Aabb::UNIT, scale).unwrap();
    let matrix = Mat3::from_cols(
        Vec3::new(0.5626, 0.6228, -0.1184),
        Vec3::new(-0.2514, -0.2534, 0.0441),
        Vec3::new(-0.0255, 0.0500, 0.1418),
    );
    Transformed::new(grid, Affine3A::from_mat3_translation(matrix, translation)).unwrap()
}

/// Item 2, for media placed by a map: torture case 732206 (10^6 run, shard 368312..791352).
/// A grid placed 1e5 from the world origin was looked up at world points `o + t d`, which
/// `f32` rounds there to a lattice of spacing 0.0078, about a third of a cell of this
/// grid; mapped to the local frame they left the cells whose majorants the pieces of the
/// exact local line carry, and ratio tracking at balanced pieces returned -0.32. The walk
/// now computes every lookup point on the local line `L o + t L d`, with `L o` mapped in
/// `f64` ([`Medium::lookup_line`]). The same line relative to the medium, placed at the
/// origin and far out, gives estimates in their documented ranges whose means agree with an
/// independent midpoint quadrature of `tau` along the exact local line, to 4 sigma: grey
/// ratio tracking (finest and balanced pieces) and delta tracking on the walk, the
/// power-series CMF and unbiased ray marching on the pieces read once, RGB ratio tracking
/// and the RGB power-series CMF on a tinted grid.
#[test]
fn a_medium_placed_far_out_is_looked_up_on_its_local_line() {
    let far_translation = Vec3::new(97_034.555, 97_034.555, 97_034.555);
    let near = placed_contrast_grid(Vec3::ZERO);
    let far = placed_contrast_grid(far_translation);
    let to_world = Affine3A::from_mat3_translation(
        Mat3::from_cols(
            Vec3::new(0.5626, 0.6228, -0.1184),
            Vec3::new(-0.2514, -0.2534, 0.0441),
            Vec3::new(-0.0255, 0.0500, 0.1418),
        ),
        Vec3::ZERO,
    );
    let local_from_world = to_world.as_daffine3().inverse();
    let centre = to_world.transform_point3(Vec3::splat(0.5));
    let directions = [
        Vec3::new(0.97794175, 0.041969474, 0.20461845),
        Vec3::new(-0.3, 0.9, 0.2),
        Vec3::new(0.1, -0.2, 0.95),
        Vec3::new(0.6, 0.6, -0.5),
    ];
    for d in directions {
        let d = d.normalize();
        // The far origin in f32, and the same point relative to the medium near the origin
        // (the difference of two f32 within a factor 2 of each other is exact).
        let far_origin = far_translation + (centre - 2.0 * d);
        let offset = far_origin - far_translation;
        let far_ray = Ray::from_unit(far_origin, d);
        let near_ray = Ray::from_unit(offset, d);
        // tau along the exact local line `L offset + t L d`, by the midpoint rule.
        let lo = local_from_world.transform_point3(offset.as_dvec3());
        let ld = local_from_world.transform_vector3(d.as_dvec3());
        let (mut t0, mut t1) = (0.0f64, f64::INFINITY);
        for a in 0..3 {
            let (s0, s1) = ((0.0 - lo[a]) / ld[a], (1.0 - lo[a]) / ld[a]);
            t0 = t0.max(s0.min(s1));
            t1 = t1.min(s0.max(s1));
        }
        assert!(t0 < t1, "the ray crosses the box");
        let steps = 200_000;
        let h = (t1 - t0) / steps as f64;
        let tau: f64 = (0..steps)
            .map(|j| {
                let q = lo + ld * (t0 + (j as f64 + 0.5) * h);
                near.inner().coefficients(q.as_vec3()).mu_t() as f64 * h
            })
            .sum();
        let exact = (-tau).exp();
        assert!(
            exact > 0.02 && exact < 0.98,
            "T = {exact}: a test with contrast"
        );
        // The walk (ratio tracking at both coarsenesses) and the pieces read once (the
        // power-series CMF's null factors, unbiased ray marching's comb).
        type Estimate<'a> = &'a dyn Fn(&Transformed<Grid>, &Ray, &mut rand_pcg::Pcg64Mcg) -> f32;
        let balanced = RatioTracking::default().with_coarseness(Coarseness::BALANCED);
        let estimators: [(&str, Estimate, bool); 4] = [
            (
                "ratio, balanced",
                &|m, r, rng| balanced.transmittance(m, r, f32::INFINITY, rng),
                true,
            ),
            (
                "ratio",
                &|m, r, rng| RatioTracking::default().transmittance(m, r, f32::INFINITY, rng),
                true,
            ),
            (
                "power-series CMF",
                &|m, r, rng| PowerSeriesCmf::default().transmittance(m, r, f32::INFINITY, rng),
                false,
            ),
            (
                "unbiased ray marching",
                &|m, r, rng| UnbiasedRayMarching::default().transmittance(m, r, f32::INFINITY, rng),
                true,
            ),
        ];
        for (name, estimator, in_unit_range) in estimators {
            for (placement, medium, ray) in [("near", &near, &near_ray), ("far", &far, &far_ray)] {
                let mut stats = MeanVariance::default();
                for seed in 0..20_000u128 {
                    let mut rng = rand_pcg::Pcg64Mcg::new(seed);
                    let t = estimator(medium, ray, &mut rng);
                    assert!(t.is_finite(), "{name}, {placement}, {d}: estimate {t}");
                    if in_unit_range {
                        assert!(
                            (0.0..=1.0).contains(&t),
                            "{name}, {placement}, {d}: estimate {t} outside [0, 1]"
                        );
                    }
                    stats.push(t as f64);
                }
                let sigma = stats.standard_error().max(1e-6);
                assert!(
                    (stats.mean() - exact).abs() < 4.0 * sigma,
                    "{name}, {placement}, {d}: mean {} vs T = {exact} (sigma {sigma})",
                    stats.mean()
                );
            }
        }
        // Tinted (the chromatic walk looks up on the line too): `mu_t_c = s_c mu_t`, so
        // `T_c = exp(-s_c tau)`.
        let s = Rgb::new(0.5, 1.0, 2.0);
        for (placement, medium, ray) in [("near", &near, &near_ray), ("far", &far, &far_ray)] {
            let tinted = Tinted::new(medium, ChromaticScale::new(Rgb::ZERO, s).unwrap()).unwrap();
            // Ratio tracking on the chromatic walk, the power series on the pieces read once.
            type EstimateRgb<'a> = &'a dyn Fn(&mut rand_pcg::Pcg64Mcg) -> Rgb;
            let estimators: [(&str, EstimateRgb); 2] = [
                ("rgb ratio", &|rng| {
                    ChromaticRatioTracking.transmittance(&tinted, ray, f32::INFINITY, rng)
                }),
                ("rgb power-series CMF", &|rng| {
                    ChromaticPowerSeriesCmf::default().transmittance(
                        &tinted,
                        ray,
                        f32::INFINITY,
                        rng,
                    )
                }),
            ];
            for (name, estimate) in estimators {
                let mut stats = [MeanVariance::default(); 3];
                for seed in 0..20_000u128 {
                    let t = estimate(&mut rand_pcg::Pcg64Mcg::new(seed));
                    for (c, stat) in stats.iter_mut().enumerate() {
                        let t = t.channel(c);
                        assert!(t.is_finite(), "{name}, {placement}, {d}: {t}");
                        if name == "rgb ratio" {
                            assert!((0.0..=1.0).contains(&t), "{name}, {placement}, {d}: {t}");
                        }
                        stat.push(t as f64);
                    }
                }
                for (c, stat) in stats.iter().enumerate() {
                    let exact = (-(s.channel(c) as f64) * tau).exp();
                    let sigma = stat.standard_error().max(1e-6);
                    assert!(
                        (stat.mean() - exact).abs() < 4.0 * sigma,
                        "{name} {c}, {placement}, {d}: mean {} vs T = {exact} (sigma {sigma})",
                        stat.mean()
                    );
                }
            }
        }
        for (placement, medium, ray) in [("near", &near, &near_ray), ("far", &far, &far_ray)] {
            let escapes = (0..20_000u128)
                .filter(|&seed| {
                    let mut rng = rand_pcg::Pcg64Mcg::new(seed);
                    DeltaTracking.transmittance(medium, ray, f32::INFINITY, &mut rng) == 1.0
                })
                .count() as u64;
            let test = binomial_test(escapes, 20_000, exact, four_sigma());
            assert!(test.passed(), "delta, {placement}, {d}: {test:?}");
        }
    }
}
