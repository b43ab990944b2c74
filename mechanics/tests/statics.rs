//! §4.3.2/§5.3.2 twist and wrench transfer keep power invariant; virtual work
//! τᵀq̇ = Fᵀẋ; RR singular pose needs no torque for a force along the arm;
//! gravity torques against PlanarRr, COM Jacobians and the potential energy.

mod common;

use std::f64::consts::PI;

use common::{builtins, random_q, Rng};
use mechanics::arms::PlanarRr;
use mechanics::chain::builtins as b;
use mechanics::chain::Data;
use mechanics::kinematics::fk_all;
use mechanics::kinematics::jacobian::{jacobian, point_jacobian};
use mechanics::kinematics::twist::{shift_twist, transfer_twist};
use mechanics::statics::*;
use mechanics::transforms::{Rpy, Transform};
use nalgebra::{Matrix6xX, Vector3, Vector6};

fn rand6(rng: &mut Rng) -> Vector6<f64> {
    Vector6::from_fn(|_, _| rng.range(-1.0, 1.0))
}

#[test]
fn twist_and_wrench_transfer_keep_power_invariant() {
    let mut rng = Rng(21);
    for _ in 0..1000 {
        let t = Transform::from_xyz_rpy(
            Vector3::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(-1.0, 1.0)),
            Rpy::new(rng.range(-PI, PI), rng.range(-1.5, 1.5), rng.range(-PI, PI)),
        );
        let (v, f) = (rand6(&mut rng), rand6(&mut rng));
        let (va, fa) = (transfer_twist(&t, &v), transfer_wrench(&t, &f));
        assert!((fa.dot(&va) - f.dot(&v)).abs() < 1e-14);
        // Transfer there and back is the identity.
        assert!((transfer_twist(&t.inverse(), &va) - v).norm() < 1e-14);
        assert!((transfer_wrench(&t.inverse(), &fa) - f).norm() < 1e-14);
        let r = Vector3::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(-1.0, 1.0));
        assert!((shift_wrench(&f, &r).dot(&shift_twist(&v, &r)) - f.dot(&v)).abs() < 1e-14);
    }
    // A pure rotation ω about z seen 1 m along x: v = ω × r.
    let tw = shift_twist(&Vector6::new(0.0, 0.0, 0.0, 0.0, 0.0, 2.0), &Vector3::x());
    assert!((tw.fixed_rows::<3>(0) - Vector3::new(0.0, 2.0, 0.0)).norm() < 1e-15);
}

#[test]
fn virtual_work_tau_dot_qd_equals_wrench_dot_twist() {
    let mut rng = Rng(22);
    for m in builtins() {
        let mut data = Data::new(&m);
        let mut tau = vec![0.0; m.dof()];
        for _ in 0..100 {
            let q = random_q(&m, &mut rng);
            let qd: Vec<f64> = (0..m.dof()).map(|_| rng.range(-1.0, 1.0)).collect();
            let f = rand6(&mut rng);
            hand_wrench_torques(&m, &mut data, &q, &f, &mut tau).unwrap();
            let xd = &data.jacobian * nalgebra::DVector::from_vec(qd.clone());
            let lhs: f64 = tau.iter().zip(&qd).map(|(a, b)| a * b).sum();
            assert!((lhs - f.dot(&Vector6::from_column_slice(xd.as_slice()))).abs() < 1e-12, "{}", m.name());
        }
    }
}

#[test]
fn rr_singular_pose_needs_no_torque_for_a_force_along_the_arm() {
    let m = b::planar_rr();
    let mut data = Data::new(&m);
    let mut tau = [0.0; 2];
    for q1 in [0.0f64, 0.6, -2.0] {
        let along = Vector3::new(q1.cos(), q1.sin(), 0.0) * 25.0;
        hand_wrench_torques(&m, &mut data, &[q1, 0.0], &Vector6::new(along.x, along.y, 0.0, 0.0, 0.0, 0.0), &mut tau)
            .unwrap();
        assert!(tau[0].abs() < 1e-13 && tau[1].abs() < 1e-13, "{tau:?}");
        // The force ellipsoid is unbounded along the arm.
        let jx = data.jacobian.fixed_rows::<2>(0);
        let e = force_ellipsoid(&jx);
        let k = if e.radii[0] > e.radii[1] { 0 } else { 1 };
        assert!(e.radii[k] > 1e12);
        let u = e.axes.column(k);
        assert!((u[0] * q1.cos() + u[1] * q1.sin()).abs() > 1.0 - 1e-12);
        // A force across the arm does need torque.
        let across = Vector6::new(-q1.sin(), q1.cos(), 0.0, 0.0, 0.0, 0.0);
        hand_wrench_torques(&m, &mut data, &[q1, 0.0], &across, &mut tau).unwrap();
        assert!(tau[0].abs() > 0.5);
    }
}

#[test]
fn gravity_torques_match_planar_rr_closed_form() {
    let m = b::planar_rr();
    let rr = PlanarRr::default();
    let mut data = Data::new(&m);
    let mut tau = [0.0; 2];
    let mut rng = Rng(23);
    for _ in 0..200 {
        let q = [rng.range(-PI, PI), rng.range(-PI, PI)];
        gravity_torques(&m, &mut data, &q, &mut tau).unwrap();
        let g = rr.gravity_torque(&q);
        assert!((tau[0] - g[0]).abs() < 1e-12 && (tau[1] - g[1]).abs() < 1e-12);
    }
}

#[test]
fn gravity_torques_equal_com_jacobian_sum_and_potential_gradient() {
    let mut rng = Rng(24);
    for m in builtins() {
        let mut data = Data::new(&m);
        let mut jc = Matrix6xX::zeros(m.dof());
        let mut tau = vec![0.0; m.dof()];
        let potential = |q: &[f64]| -> f64 {
            let frames = m.fkine_all(q).unwrap();
            (0..m.dof())
                .map(|i| {
                    let l = &m.joints()[i].inertial;
                    -l.mass * m.gravity().dot(&frames[i + 1].transform_point(&l.com))
                })
                .sum()
        };
        for _ in 0..30 {
            let q = random_q(&m, &mut rng);
            gravity_torques(&m, &mut data, &q, &mut tau).unwrap();
            // g(q) = −Σ J_{v,k}ᵀ m_k g.
            fk_all(&m, &mut data, &q).unwrap();
            let mut sum = nalgebra::DVector::zeros(m.dof());
            for k in 1..=m.dof() {
                let l = m.joints()[k - 1].inertial;
                point_jacobian(&m, &data, k, &l.com, &mut jc).unwrap();
                sum -= jc.fixed_rows::<3>(0).transpose() * (m.gravity() * l.mass);
            }
            for i in 0..m.dof() {
                assert!((tau[i] - sum[i]).abs() < 1e-10, "{} joint {i}", m.name());
                let h = 1e-6;
                let (mut qp, mut qm) = (q.clone(), q.clone());
                qp[i] += h;
                qm[i] -= h;
                let du = (potential(&qp) - potential(&qm)) / (2.0 * h);
                assert!((tau[i] - du).abs() < 1e-6, "{} joint {i}: {} vs {du}", m.name(), tau[i]);
            }
        }
    }
}

#[test]
fn point_wrench_torques_match_shifted_hand_wrench() {
    // A force at a point of the last link = the same force shifted to the hand origin.
    let m = b::puma560();
    let mut data = Data::new(&m);
    let mut jac = Matrix6xX::zeros(6);
    let (mut t1, mut t2) = ([0.0; 6], [0.0; 6]);
    let mut rng = Rng(25);
    for _ in 0..100 {
        let q = random_q(&m, &mut rng);
        let point = Vector3::new(0.05, -0.02, 0.1);
        let f = rand6(&mut rng);
        point_wrench_torques(&m, &mut data, &q, 6, &point, &f, &mut jac, &mut t1).unwrap();
        let x = data.frames[6].transform_point(&point);
        let at_hand = shift_wrench(&f, &(data.hand.pos - x));
        hand_wrench_torques(&m, &mut data, &q, &at_hand, &mut t2).unwrap();
        for i in 0..6 {
            assert!((t1[i] - t2[i]).abs() < 1e-12);
        }
        jacobian(&m, &mut data, &q).unwrap();
    }
}
