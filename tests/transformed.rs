//! A grid placed by a matrix (`medium::Transformed`): transmittance along world rays against
//! the optical depth integrated by quadrature in the grid's own frame,
//! `tau_world = (1 / k) Int mu_t(o_l + s d_l) ds` with `k = |L d|` (local length per world
//! length), for a rotation, a non-uniform scale with shear, and a placement far from the origin.

use glam::{Affine3A, Mat3, Quat, Vec3, Vec4};
use volumetrics::integrator::{TransmittanceChoice, path_rng};
use volumetrics::medium::Points4;
use volumetrics::medium::{DensityScale, Transformed};
use volumetrics::random::uniform;
use volumetrics::stats::{MeanVariance, integrate};
use volumetrics::transmittance::TransmittanceEstimator;
use volumetrics::{Medium, Ray, scenes};

fn check(to_world: Affine3A) {
    let cloud = scenes::smooth_cloud(24)
        .with_scale(DensityScale::new(0.0, 8.0).unwrap())
        .unwrap();
    let placed = Transformed::new(&cloud, to_world).unwrap();
    let local_from_world = to_world.inverse();
    // A world ray that is, in the grid's frame, a ray through the cloud below its core.
    let (local_origin, local_direction) = (Vec3::new(-0.5, 0.2, 0.45), Vec3::new(1.0, 0.05, 0.1));
    let ray = Ray::new(
        to_world.transform_point3(local_origin),
        to_world.transform_vector3(local_direction),
    )
    .unwrap();
    let t_max = 3.0 * to_world.transform_vector3(local_direction).length();
    let o = local_from_world.transform_point3(ray.origin());
    let v = local_from_world.transform_vector3(ray.direction());
    let k = f64::from(v.length());
    let d = v / v.length();
    let tau = integrate(
        |s| f64::from(cloud.coefficients(o + d * s as f32).mu_t()),
        0.0,
        f64::from(t_max) * k,
        1e-7,
    )
    .value
        / k;
    let expected = (-tau).exp();
    assert!(
        expected > 0.02 && expected < 0.98,
        "a ray that tests something: T = {expected}"
    );
    for name in ["delta", "ratio", "residual-ratio"] {
        let estimator: TransmittanceChoice = name.parse().unwrap();
        let mut rng = path_rng(21, 0, 0);
        let mut mv = MeanVariance::new();
        for _ in 0..40_000 {
            mv.push(f64::from(
                estimator.transmittance(&placed, &ray, t_max, &mut rng),
            ));
        }
        let z = (mv.mean() - expected) / mv.standard_error();
        assert!(
            z.abs() < 4.0,
            "{name}: {} +- {} against {expected} (z = {z:.2})",
            mv.mean(),
            mv.standard_error()
        );
    }
}

#[test]
fn rotated_and_moved() {
    let to_world = Affine3A::from_rotation_translation(
        Quat::from_euler(glam::EulerRot::XYZ, 0.4, -0.7, 1.1),
        Vec3::new(3.0, -2.0, 1.0),
    );
    check(to_world);
}

#[test]
fn sheared_and_scaled_non_uniformly() {
    let m = Mat3::from_cols(
        Vec3::new(2.0, 0.0, 0.0),
        Vec3::new(0.6, 0.5, 0.0),
        Vec3::new(0.0, 0.3, 1.5),
    );
    check(Affine3A::from_mat3_translation(
        m,
        Vec3::new(0.5, 0.0, -1.0),
    ));
}

#[test]
fn far_from_the_origin() {
    let to_world = Affine3A::from_translation(Vec3::new(2.0e4, -1.5e4, 3.0e4));
    check(to_world);
}

#[test]
fn four_lane_lookups_are_the_scalar_lookups_bit_for_bit() {
    let cloud = scenes::smooth_cloud(16);
    let m = Mat3::from_cols(
        Vec3::new(1.3, 0.2, 0.0),
        Vec3::new(-0.4, 0.9, 0.1),
        Vec3::new(0.0, 0.3, 1.1),
    );
    let placed = Transformed::new(
        &cloud,
        Affine3A::from_mat3_translation(m, Vec3::new(0.3, -0.2, 0.7)),
    )
    .unwrap();
    let mut rng = path_rng(8, 0, 0);
    for _ in 0..2000 {
        let ts = Vec4::new(
            uniform(&mut rng),
            uniform(&mut rng),
            uniform(&mut rng),
            uniform(&mut rng),
        ) * 3.0;
        let o = Vec3::new(uniform(&mut rng), uniform(&mut rng), uniform(&mut rng)) - 0.5;
        let d = Vec3::new(1.0, uniform(&mut rng), uniform(&mut rng)).normalize();
        let points = Points4::along(o, d, ts);
        let lanes = placed.coefficients_x4(&points, 4);
        for k in 0..4 {
            assert_eq!(
                lanes.lane(k),
                placed.coefficients(points.point(k)),
                "lane {k}"
            );
        }
    }
}
