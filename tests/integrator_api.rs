//! The renderer-facing API: seeding, run-time choices, re-placing grids, the `.vol`
//! placement conventions, emission wrappers and the camera. Exact checks, no statistics.

use glam::{Vec2, Vec3};
use rand::Rng;
use std::collections::HashSet;
use volumetrics::distance::DistanceSampler;
use volumetrics::integrator::{FreeFlightChoice, PinholeCamera, TransmittanceChoice, path_rng};
use volumetrics::medium::{DensityScale, Emissive, Grid, Homogeneous};
use volumetrics::random::uniform;
use volumetrics::transmittance::{RatioTracking, TransmittanceEstimator};
use volumetrics::{Aabb, Medium, Ray, scenes};

#[test]
fn pcg64mcg_seeds_2k_and_2k_plus_1_are_one_stream() {
    // The trap path_rng exists for: the MCG forces its state odd.
    for k in 0..100u128 {
        let mut a = rand_pcg::Pcg64Mcg::new(2 * k);
        let mut b = rand_pcg::Pcg64Mcg::new(2 * k + 1);
        for _ in 0..16 {
            assert_eq!(a.next_u64(), b.next_u64());
        }
    }
}

#[test]
fn path_rng_gives_every_pixel_and_sample_its_own_stream() {
    let mut firsts = HashSet::new();
    for pixel in 0..4096 {
        for sample in 0..8 {
            let mut rng = path_rng(1, pixel, sample);
            assert!(
                firsts.insert([rng.next_u64(), rng.next_u64()]),
                "pixel {pixel} sample {sample} repeats a stream"
            );
        }
    }
    // Another seed, other streams.
    let mut rng = path_rng(2, 0, 0);
    assert!(!firsts.contains(&[rng.next_u64(), rng.next_u64()]));
}

#[test]
fn every_choice_name_parses_and_round_trips() {
    for name in TransmittanceChoice::NAMES {
        assert_eq!(name.parse::<TransmittanceChoice>().unwrap().name(), *name);
    }
    for name in FreeFlightChoice::NAMES {
        assert_eq!(name.parse::<FreeFlightChoice>().unwrap().name(), *name);
    }
    let e = "woodcock".parse::<FreeFlightChoice>().unwrap_err();
    assert!(e.to_string().contains("decomposition"), "{e}");
}

#[test]
fn a_choice_makes_the_same_estimates_as_the_estimator_it_holds() {
    let cloud = scenes::smooth_cloud(16);
    let ray = Ray::new(Vec3::new(-0.5, 0.45, 0.5), Vec3::new(1.0, 0.1, 0.05)).unwrap();
    let chosen: TransmittanceChoice = "ratio".parse().unwrap();
    let (mut a, mut b) = (path_rng(3, 0, 0), path_rng(3, 0, 0));
    for _ in 0..1000 {
        let direct = RatioTracking::default().transmittance(&cloud, &ray, 3.0, &mut a);
        assert_eq!(chosen.transmittance(&cloud, &ray, 3.0, &mut b), direct);
    }
    let sampler: FreeFlightChoice = "delta".parse().unwrap();
    for _ in 0..1000 {
        let direct = volumetrics::distance::DeltaFlight.sample(&cloud, &ray, 3.0, &mut a);
        assert_eq!(sampler.sample(&cloud, &ray, 3.0, &mut b), direct);
    }
}

fn points() -> Vec<Vec3> {
    let mut rng = path_rng(4, 0, 0);
    (0..2000)
        .map(|_| {
            Vec3::new(uniform(&mut rng), uniform(&mut rng), uniform(&mut rng)) * 3.0
                - Vec3::splat(0.5)
        })
        .collect()
}

#[test]
fn with_bounds_and_with_scale_equal_a_grid_built_there() {
    let cloud = scenes::smooth_cloud(12);
    let bounds = Aabb::new(Vec3::new(-0.5, 0.0, 0.25), Vec3::new(2.5, 1.5, 2.0)).unwrap();
    let scale = DensityScale::from_extinction_albedo(7.0, 0.8).unwrap();
    let moved = cloud.clone().with_bounds(bounds).with_scale(scale).unwrap();
    let built = Grid::new(cloud.resolution(), cloud.voxels().to_vec(), bounds, scale).unwrap();
    for p in points() {
        assert_eq!(moved.coefficients(p), built.coefficients(p), "at {p}");
    }
    assert_eq!(moved.majorant_grid().cells(), built.majorant_grid().cells());
    assert_eq!(
        moved.majorant_grid().bounds(),
        built.majorant_grid().bounds()
    );
}

#[test]
fn homogeneous_from_a_scale_matches_bounded() {
    let scale = DensityScale::new(0.25, 1.5).unwrap();
    let a = Homogeneous::from_scale(scale).with_bounds(Aabb::UNIT);
    assert_eq!(a, Homogeneous::bounded(0.25, 1.5, Aabb::UNIT).unwrap());
}

/// The issue's `.vol` example: a 4x1x1 grid of densities 1, 2, 3, 4 with the file box
/// `[0, 2] x [0, 1] x [0, 1]`.
fn issue_vol() -> Vec<u8> {
    let scale = DensityScale::new(0.0, 1.0).unwrap();
    let b = Aabb::new(Vec3::ZERO, Vec3::new(2.0, 1.0, 1.0)).unwrap();
    let mut file = Vec::new();
    Grid::new([4, 1, 1], vec![1.0, 2.0, 3.0, 4.0], b, scale)
        .unwrap()
        .write_vol(&mut file)
        .unwrap();
    file
}

#[test]
fn vol_placement_in_the_file_box_and_mitsubas_default() {
    let scale = DensityScale::new(0.0, 1.0).unwrap();
    let at = |g: &Grid, x: f32| g.density(Vec3::new(x, 0.5, 0.5));
    let xs = [0.25, 0.5, 0.75, 1.25, 1.75];
    // The crate's reading: the grid fills the file's box (Mitsuba's use_grid_bbox = true).
    let file_box = Grid::read_vol(issue_vol().as_slice(), scale).unwrap();
    assert_eq!(xs.map(|x| at(&file_box, x)), [1.0, 1.5, 2.0, 3.0, 4.0]);
    // Mitsuba 3's default: the file's box ignored, the grid in the unit cube of the shape's
    // transform (identity here). Inside the unit cube Mitsuba's 1.5, 2.5, 3.5; outside it
    // the crate's grid is vacuum, where Mitsuba's shape (the unit cube) never looks up.
    let unit = file_box.with_bounds(Aabb::UNIT);
    assert_eq!(xs.map(|x| at(&unit, x)), [1.5, 2.5, 3.5, 0.0, 0.0]);
}

#[test]
fn emissive_changes_emission_and_nothing_else() {
    let cloud = scenes::smooth_cloud(16);
    let glow = Emissive::new(&cloud, |p: Vec3| 2.0 * p.x);
    let ray = Ray::new(Vec3::new(-0.5, 0.45, 0.5), Vec3::X).unwrap();
    let (mut a, mut b) = (path_rng(5, 0, 0), path_rng(5, 0, 0));
    for _ in 0..500 {
        assert_eq!(
            RatioTracking::default().transmittance(&glow, &ray, 3.0, &mut a),
            RatioTracking::default().transmittance(&cloud, &ray, 3.0, &mut b)
        );
    }
    assert_eq!(glow.emission(Vec3::new(0.5, 0.0, 0.0)), 1.0);
    assert_eq!(cloud.emission(Vec3::new(0.5, 0.0, 0.0)), 0.0);
}

#[test]
fn camera_rays_are_unit_and_symmetric() {
    let camera =
        PinholeCamera::new(Vec3::new(0.0, 0.0, -2.0), Vec3::ZERO, Vec3::Y, 60.0, [4, 2]).unwrap();
    let left = camera.ray([0, 0], Vec2::splat(-0.5)).direction();
    let right = camera.ray([3, 1], Vec2::splat(0.5)).direction();
    assert!((left.length() - 1.0).abs() < 1e-6);
    // Opposite image corners mirror each other through the view axis.
    assert!((left.x + right.x).abs() < 1e-6 && (left.y + right.y).abs() < 1e-6);
    assert!(left.y > 0.0, "the top row looks up");
    // Vertical field of view: the top edge is 30 degrees above the axis.
    let top = camera.ray([2, 0], Vec2::new(-0.5, -0.5)).direction();
    assert!((top.y.atan2(top.z).to_degrees() - 30.0).abs() < 1e-3);
    assert!(PinholeCamera::new(Vec3::ZERO, Vec3::ZERO, Vec3::Y, 60.0, [4, 2]).is_err());
    assert!(PinholeCamera::new(Vec3::ZERO, Vec3::Y, Vec3::Y, 60.0, [4, 2]).is_err());
}
