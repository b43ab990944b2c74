//! §2 transforms: elementary rotations, homogeneous inverse, RPY and Z-Y-Z
//! round trips (including within 1e-7 of gimbal lock), angle-axis.

mod common;

use std::f64::consts::{FRAC_PI_2, PI};

use common::Rng;
use mechanics::transforms::*;
use nalgebra::{Matrix3, Unit, Vector3};

fn max_diff(a: &Matrix3<f64>, b: &Matrix3<f64>) -> f64 {
    (a - b).abs().max()
}

#[test]
fn elementary_rotations_match_angle_axis() {
    let mut rng = Rng(7);
    for _ in 0..100 {
        let a = rng.range(-PI, PI);
        assert!(max_diff(&rot_x(a), &rot_from_angle_axis(&Vector3::x_axis(), a)) < 1e-15);
        assert!(max_diff(&rot_y(a), &rot_from_angle_axis(&Vector3::y_axis(), a)) < 1e-15);
        assert!(max_diff(&rot_z(a), &rot_from_angle_axis(&Vector3::z_axis(), a)) < 1e-15);
    }
    // Rz(90°) maps x to y.
    let v = rot_z(FRAC_PI_2) * Vector3::x();
    assert!((v - Vector3::y()).norm() < 1e-15);
}

#[test]
fn homogeneous_inverse_and_composition() {
    let mut rng = Rng(8);
    for _ in 0..200 {
        let t = Transform::from_xyz_rpy(
            Vector3::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(-1.0, 1.0)),
            Rpy::new(rng.range(-PI, PI), rng.range(-1.5, 1.5), rng.range(-PI, PI)),
        );
        assert!((t * t.inverse()).max_abs_diff(&Transform::identity()) < 1e-14);
        let h = t.to_homogeneous();
        assert!((h.try_inverse().unwrap() - t.inverse().to_homogeneous()).abs().max() < 1e-13);
        let p = Vector3::new(0.3, -0.2, 0.9);
        // Point vs vector: a point picks up the translation, a free vector does not.
        assert!((t.transform_point(&p) - (t.rot * p + t.pos)).norm() < 1e-15);
        assert!((t.inverse().transform_point(&t.transform_point(&p)) - p).norm() < 1e-14);
        assert!((t.transform_vector(&p) - t.rot * p).norm() < 1e-15);
        assert!(Transform::from_homogeneous(&h).max_abs_diff(&t) == 0.0);
        assert!(Transform::from_isometry(&t.to_isometry()).max_abs_diff(&t) < 1e-14);
    }
}

#[test]
fn rpy_round_trip_including_near_gimbal_lock() {
    let mut rng = Rng(9);
    let mut pitches: Vec<f64> = (0..1000).map(|_| rng.range(-FRAC_PI_2, FRAC_PI_2)).collect();
    for d in [0.0, 1e-12, 1e-9, 1e-7, 3e-8] {
        pitches.push(FRAC_PI_2 - d);
        pitches.push(-FRAC_PI_2 + d);
    }
    for &pitch in &pitches {
        let rpy = Rpy::new(rng.range(-PI, PI), pitch, rng.range(-PI, PI));
        let r = rot_from_rpy(rpy);
        let back = rpy_from_rot(&r);
        assert!(max_diff(&rot_from_rpy(back), &r) < 1e-9, "rpy {rpy:?} -> {back:?}");
        assert!(back.pitch.abs() <= FRAC_PI_2 + 1e-15);
        // Away from the lock the angles themselves come back.
        if pitch.cos() > 1e-3 {
            assert!((back.roll - rpy.roll).abs() < 1e-9 && (back.yaw - rpy.yaw).abs() < 1e-9);
        }
    }
    // Exactly at the lock: roll is set to 0 and yaw carries the rotation.
    let r = rot_from_rpy(Rpy::new(0.4, FRAC_PI_2, 1.0));
    let back = rpy_from_rot(&r);
    assert!(back.roll == 0.0 || max_diff(&rot_from_rpy(back), &r) < 1e-9);
    assert!(max_diff(&rot_from_rpy(back), &r) < 1e-9);
    // RPY matches its definition Rz Ry Rx.
    let rpy = Rpy::new(0.3, -0.7, 2.1);
    assert!(max_diff(&rot_from_rpy(rpy), &(rot_z(2.1) * rot_y(-0.7) * rot_x(0.3))) < 1e-15);
}

#[test]
fn zyz_round_trip_including_near_gimbal_lock() {
    let mut rng = Rng(10);
    let mut thetas: Vec<f64> = (0..1000).map(|_| rng.range(0.0, PI)).collect();
    for d in [0.0, 1e-12, 1e-9, 1e-7, 3e-8] {
        thetas.push(d);
        thetas.push(PI - d);
    }
    for &theta in &thetas {
        let e = EulerZyz::new(rng.range(-PI, PI), theta, rng.range(-PI, PI));
        let r = rot_from_zyz(e);
        let back = zyz_from_rot(&r);
        assert!(max_diff(&rot_from_zyz(back), &r) < 1e-9, "zyz {e:?} -> {back:?}");
        assert!((0.0..=PI).contains(&back.theta));
        if theta.sin() > 1e-3 {
            assert!((back.phi - e.phi).abs() < 1e-9 && (back.psi - e.psi).abs() < 1e-9);
        }
    }
}

#[test]
fn angle_axis_round_trip_including_zero_and_pi() {
    let mut rng = Rng(11);
    for k in 0..1000 {
        let axis = Unit::new_normalize(Vector3::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(-1.0, 1.0)));
        let angle = match k {
            0 => 1e-10,
            1 => PI,
            2 => PI - 1e-9,
            _ => rng.range(1e-6, PI),
        };
        let r = rot_from_angle_axis(&axis, angle);
        let (a2, ang2) = angle_axis_from_rot(&r).unwrap();
        assert!(max_diff(&rot_from_angle_axis(&a2, ang2), &r) < 1e-12, "angle {angle}");
        assert!((ang2 - angle).abs() < 1e-8);
    }
    assert!(angle_axis_from_rot(&Matrix3::identity()).is_none());
    assert!((wrap_angle(3.0 * PI) - PI).abs() < 1e-12 && (wrap_angle(-0.5) + 0.5).abs() < 1e-15);
}

/// The one pose error: a desired pose reached from T by a translation d and
/// a rotation θ about the reference-frame axis k (R_d = Rot(k, θ) R) gives
/// e = [d; θ k] exactly, for any start pose and any θ ∈ (0, π); zero error
/// for equal poses.
#[test]
fn pose_error_is_the_translation_and_the_rotation_vector_about_reference_axes() {
    let mut rng = Rng(13);
    let unit = |rng: &mut Rng| Unit::new_normalize(Vector3::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(-1.0, 1.0)));
    for _ in 0..200 {
        let current = Transform::new(rot_from_angle_axis(&unit(&mut rng), rng.range(0.0, PI)), Vector3::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(-1.0, 1.0)));
        let (k, theta) = (unit(&mut rng), rng.range(1e-6, PI - 1e-3));
        let d = Vector3::new(rng.range(-0.5, 0.5), rng.range(-0.5, 0.5), rng.range(-0.5, 0.5));
        let desired = Transform::new(rot_from_angle_axis(&k, theta) * current.rot, current.pos + d);
        let e = pose_error(&desired, &current);
        assert!((e.fixed_rows::<3>(0) - d).norm() < 1e-15);
        assert!((e.fixed_rows::<3>(3) - k.into_inner() * theta).norm() < 1e-9, "θ = {theta}");
        assert_eq!(pose_error(&current, &current).norm(), 0.0);
    }
}
