//! §3–§4 kinematics of every builtin: FK against the textbook formulas,
//! DH conventions agreeing, geometric Jacobian and J̇ against finite
//! differences, hand-frame Jacobian, point velocities, closed-form Jacobians,
//! RPY analytic Jacobian, singularity and manipulability.

mod common;

use std::f64::consts::FRAC_PI_2;

use common::{builtins, fd_jacobian, random_q, Rng};
use mechanics::arms::PlanarRr;
use mechanics::chain::builtins::{self, PANDA_QR, PUMA560_DH, PUMA560_QN};
use mechanics::chain::{Data, Joint, Model, Placement};
use mechanics::kinematics::closed_form;
use mechanics::kinematics::jacobian::{
    analytic_jacobian_rpy, hand_acceleration, jacobian, jacobian_dot, jacobian_hand, point_jacobian, point_velocity,
    rpy_rate_matrix,
};
use mechanics::kinematics::singularity::{manipulability, singularity, task_rows, velocity_ellipsoid};
use mechanics::kinematics::{fk_all, fk_hand};
use mechanics::transforms::{rot_from_rpy, rpy_from_rot, Transform};
use nalgebra::{Matrix6xX, Vector2, Vector3};

#[test]
fn fk_matches_textbook_formulas() {
    let mut rng = Rng(1);
    let rr = PlanarRr::default();
    let m = builtins::planar_rr();
    let rrr = builtins::spatial_rrr();
    let (l1, l2, l3) = (0.4, 0.3, 0.25);
    for _ in 0..200 {
        let q = [rng.range(-3.0, 3.0), rng.range(-3.0, 3.0), rng.range(-3.0, 3.0)];
        let t = m.fkine(&q[..2]).unwrap();
        let p = rr.hand_position(&[q[0], q[1]]);
        assert!((t.pos.xy() - p).norm() < 1e-15 && t.pos.z == 0.0);
        assert!(t.max_abs_diff(&Transform::from_isometry(&rr.frames(&[q[0], q[1]]).hand)) < 1e-14);
        let t = rrr.fkine(&q).unwrap();
        let r = l2 * q[1].cos() + l3 * (q[1] + q[2]).cos();
        let expect = Vector3::new(q[0].cos() * r, q[0].sin() * r, l1 + l2 * q[1].sin() + l3 * (q[1] + q[2]).sin());
        assert!((t.pos - expect).norm() < 1e-15);
        let rp = builtins::planar_rp().fkine(&q[..2]).unwrap();
        assert!((rp.pos - Vector3::new(q[1] * q[0].cos(), q[1] * q[0].sin(), 0.0)).norm() < 1e-15);
        let pp = builtins::planar_pp().fkine(&q[..2]).unwrap();
        assert!((pp.pos - Vector3::new(q[0], q[1], 0.0)).norm() == 0.0);
    }
    // Puma 560 at qz: the arm stretched along x, hand at (a2, d3, d1 + d4) rotated … known values.
    let t = builtins::puma560().fkine(&[0.0; 6]).unwrap();
    let (d1, a2, a3, d3, d4) = (PUMA560_DH[0].0, PUMA560_DH[1].1, PUMA560_DH[2].1, PUMA560_DH[2].0, PUMA560_DH[3].0);
    assert!((t.pos - Vector3::new(a2 + a3, -d3, d1 + d4)).norm() < 1e-12, "{:?}", t.pos);
    // Corke's Panda at qz: flange at (0.088, 0, 0.926) and hand 0.103 m below it.
    let t = builtins::panda().fkine(&[0.0; 7]).unwrap();
    assert!((t.pos - Vector3::new(0.088, 0.0, 0.926 - 0.103)).norm() < 1e-12, "{:?}", t.pos);
}

#[test]
fn fk_all_frames_are_consistent_with_fk_hand() {
    let mut rng = Rng(2);
    for m in builtins() {
        let mut data = Data::new(&m);
        for _ in 0..50 {
            let q = random_q(&m, &mut rng);
            fk_all(&m, &mut data, &q).unwrap();
            let hand = fk_hand(&m, &q).unwrap();
            assert!(data.hand.max_abs_diff(&hand) < 1e-15, "{}", m.name());
            assert!(data.frames[m.dof()].max_abs_diff(&(hand * m.tool().inverse())) < 1e-14);
            assert_eq!(data.frames[0], *m.base());
            assert_eq!(m.fkine_all(&q).unwrap().len(), m.dof() + 2);
        }
    }
    let m = builtins::puma560();
    assert!(fk_hand(&m, &[0.0; 5]).is_err());
}

/// Puma 560 written three ways: standard DH (the builtin), modified DH, general origin + axis.
#[test]
fn same_arm_in_standard_and_modified_dh_gives_same_fk() {
    let std = builtins::puma560();
    // Standard → modified: row i takes (a, α) of row i−1; Tx(a6) Rx(α6) goes into the tool.
    let mut b = Model::builder("puma560_mdh");
    let mut o = Model::builder("puma560_origin");
    for i in 0..6 {
        let (a_prev, alpha_prev) = if i == 0 { (0.0, 0.0) } else { (PUMA560_DH[i - 1].1, PUMA560_DH[i - 1].2) };
        b = b.joint(Joint::revolute(format!("q{}", i + 1), Placement::modified_dh(a_prev, alpha_prev, PUMA560_DH[i].0, 0.0)));
        // Origin form: joint frame = Tz(d_{i−1}) Tx(a_{i−1}) Rx(α_{i−1}) of the previous row.
        let origin = if i == 0 {
            Transform::identity()
        } else {
            let (d, a, al) = PUMA560_DH[i - 1];
            Transform::tz(d) * Transform::tx(a) * Transform::rx(al)
        };
        o = o.joint(Joint::revolute(format!("q{}", i + 1), Placement::origin_axis(origin, Vector3::z())));
    }
    let (d6, a6, al6) = PUMA560_DH[5];
    let mdh = b.tool(Transform::tx(a6) * Transform::rx(al6)).build().unwrap();
    let gen = o.tool(Transform::tz(d6) * Transform::tx(a6) * Transform::rx(al6)).build().unwrap();
    let mut rng = Rng(3);
    for _ in 0..1000 {
        let q = random_q(&std, &mut rng);
        let t = std.fkine(&q).unwrap();
        assert!(mdh.fkine(&q).unwrap().max_abs_diff(&t) < 1e-14);
        assert!(gen.fkine(&q).unwrap().max_abs_diff(&t) < 1e-14);
        // Same geometric Jacobian too (it depends only on the hand motion).
        assert!((mdh.jacob0(&q).unwrap() - std.jacob0(&q).unwrap()).abs().max() < 1e-13);
    }
}

#[test]
fn jacobian_matches_central_finite_differences() {
    let mut rng = Rng(4);
    for m in builtins() {
        let mut data = Data::new(&m);
        for _ in 0..100 {
            let q = random_q(&m, &mut rng);
            let j = jacobian(&m, &mut data, &q).unwrap().clone();
            let fd = fd_jacobian(&m, &q, 1e-6);
            assert!((j - fd).abs().max() < 1e-6, "{} at {q:?}", m.name());
        }
    }
}

#[test]
fn hand_jacobian_is_base_jacobian_in_hand_axes() {
    let mut rng = Rng(5);
    for m in [builtins::puma560(), builtins::panda()] {
        let mut data = Data::new(&m);
        let mut je = Matrix6xX::zeros(m.dof());
        for _ in 0..100 {
            let q = random_q(&m, &mut rng);
            jacobian_hand(&m, &mut data, &q, &mut je).unwrap();
            let r = data.hand.rot;
            let j0 = &data.jacobian;
            assert!((r * je.fixed_rows::<3>(0) - j0.fixed_rows::<3>(0)).abs().max() < 1e-14);
            assert!((r * je.fixed_rows::<3>(3) - j0.fixed_rows::<3>(3)).abs().max() < 1e-14);
            assert!((m.jacobe(&q).unwrap() - &je).abs().max() == 0.0);
        }
    }
}

#[test]
fn jacobian_dot_matches_finite_differences_and_gives_hand_acceleration() {
    let mut rng = Rng(6);
    let h = 1e-6;
    for m in builtins() {
        let mut data = Data::new(&m);
        for _ in 0..50 {
            let q = random_q(&m, &mut rng);
            let qd: Vec<f64> = (0..m.dof()).map(|_| rng.range(-2.0, 2.0)).collect();
            let qdd: Vec<f64> = (0..m.dof()).map(|_| rng.range(-2.0, 2.0)).collect();
            jacobian_dot(&m, &mut data, &q, &qd).unwrap();
            let jd = data.jacobian_dot.clone();
            let qp: Vec<f64> = q.iter().zip(&qd).map(|(a, b)| a + h * b).collect();
            let qm: Vec<f64> = q.iter().zip(&qd).map(|(a, b)| a - h * b).collect();
            let fd = (m.jacob0(&qp).unwrap() - m.jacob0(&qm).unwrap()) / (2.0 * h);
            assert!((&jd - fd).abs().max() < 1e-6, "{}", m.name());
            // ẍ = J q̈ + J̇ q̇ against d/dt of the hand twist along q(t) = q + q̇t + q̈t²/2.
            let acc = hand_acceleration(&m, &mut data, &q, &qd, &qdd).unwrap();
            let twist = |t: f64| {
                let qt: Vec<f64> = (0..m.dof()).map(|i| q[i] + qd[i] * t + 0.5 * qdd[i] * t * t).collect();
                let qdt: Vec<f64> = (0..m.dof()).map(|i| qd[i] + qdd[i] * t).collect();
                m.jacob0(&qt).unwrap() * nalgebra::DVector::from_vec(qdt)
            };
            let fd_acc = (twist(h) - twist(-h)) / (2.0 * h);
            for k in 0..6 {
                assert!((acc[k] - fd_acc[k]).abs() < 1e-6, "{} row {k}", m.name());
            }
        }
    }
}

#[test]
fn point_velocity_of_any_link_matches_finite_differences() {
    let mut rng = Rng(7);
    let h = 1e-6;
    for m in [builtins::puma560(), builtins::panda(), builtins::planar_rp()] {
        let mut data = Data::new(&m);
        let mut jp = Matrix6xX::zeros(m.dof());
        for _ in 0..30 {
            let q = random_q(&m, &mut rng);
            let qd: Vec<f64> = (0..m.dof()).map(|_| rng.range(-1.0, 1.0)).collect();
            let point = Vector3::new(rng.range(-0.2, 0.2), rng.range(-0.2, 0.2), rng.range(-0.2, 0.2));
            for link in 0..=m.dof() {
                let v = point_velocity(&m, &mut data, &q, &qd, link, &point).unwrap();
                let pos = |s: f64| {
                    let qs: Vec<f64> = q.iter().zip(&qd).map(|(a, b)| a + s * b).collect();
                    m.fkine_all(&qs).unwrap()[link].transform_point(&point)
                };
                let fd = (pos(h) - pos(-h)) / (2.0 * h);
                assert!((v.fixed_rows::<3>(0) - fd).norm() < 1e-7, "{} link {link}", m.name());
                point_jacobian(&m, &data, link, &point, &mut jp).unwrap();
                let jv = &jp * nalgebra::DVector::from_vec(qd.clone());
                assert!((jv - nalgebra::DVector::from_column_slice(v.as_slice())).norm() < 1e-13);
            }
        }
    }
}

#[test]
fn closed_form_jacobians_match_geometric() {
    let mut rng = Rng(8);
    let rr = PlanarRr::default();
    for _ in 0..200 {
        let q = [rng.range(-3.0, 3.0), rng.range(-3.0, 3.0), rng.range(-3.0, 3.0)];
        let j = builtins::planar_rr().jacob0(&q[..2]).unwrap();
        let cf = closed_form::planar_rr_jacobian(rr.l1, rr.l2, &[q[0], q[1]]);
        assert!((j.fixed_view::<2, 2>(0, 0) - cf).abs().max() < 1e-15);
        assert!((cf - rr.jacobian(&[q[0], q[1]])).abs().max() < 1e-15);
        assert!((cf.determinant() - rr.l1 * rr.l2 * q[1].sin()).abs() < 1e-15);
        let j = builtins::planar_rp().jacob0(&q[..2]).unwrap();
        assert!((j.fixed_view::<2, 2>(0, 0) - closed_form::planar_rp_jacobian(&[q[0], q[1]])).abs().max() < 1e-15);
        let j = builtins::planar_pp().jacob0(&q[..2]).unwrap();
        assert!((j.fixed_view::<2, 2>(0, 0) - closed_form::planar_pp_jacobian()).abs().max() == 0.0);
        let j = builtins::spatial_rrr().jacob0(&q).unwrap();
        let cf = closed_form::spatial_rrr_jacobian(0.3, 0.25, &q);
        assert!((j.fixed_view::<3, 3>(0, 0) - cf).abs().max() < 1e-15);
        let r = 0.3 * q[1].cos() + 0.25 * (q[1] + q[2]).cos();
        assert!((cf.determinant() + r * 0.3 * 0.25 * q[2].sin()).abs() < 1e-14);
    }
}

#[test]
fn analytic_rpy_jacobian_matches_finite_differences_of_rpy() {
    let m = builtins::puma560();
    let mut rng = Rng(9);
    let h = 1e-7;
    for _ in 0..100 {
        let q = random_q(&m, &mut rng);
        let t = m.fkine(&q).unwrap();
        let rpy = rpy_from_rot(&t.rot);
        if rpy.pitch.cos() < 1e-2 {
            continue;
        }
        let ja = analytic_jacobian_rpy(&m.jacob0(&q).unwrap(), rpy).unwrap();
        for i in 0..6 {
            let (mut qp, mut qm) = (q.clone(), q.clone());
            qp[i] += h;
            qm[i] -= h;
            let (a, b) = (rpy_from_rot(&m.fkine(&qp).unwrap().rot), rpy_from_rot(&m.fkine(&qm).unwrap().rot));
            let w = |x: f64| mechanics::transforms::wrap_angle(x) / (2.0 * h);
            let fd = [w(a.roll - b.roll), w(a.pitch - b.pitch), w(a.yaw - b.yaw)];
            for k in 0..3 {
                assert!((ja[(3 + k, i)] - fd[k]).abs() < 1e-5, "joint {i} rate {k}");
            }
        }
        assert!((rot_from_rpy(rpy) - t.rot).abs().max() < 1e-12);
        assert!((rpy_rate_matrix(rpy).determinant() - rpy.pitch.cos()).abs() < 1e-14);
    }
    let singular = mechanics::transforms::Rpy::new(0.1, FRAC_PI_2, 0.2);
    assert!(analytic_jacobian_rpy(&m.jacob0(&[0.0; 6]).unwrap(), singular).is_err());
}

#[test]
fn rr_singularity_at_q2_zero_and_manipulability() {
    let m = builtins::planar_rr();
    let rr = PlanarRr::default();
    let mut data = Data::new(&m);
    for q2 in [0.0, std::f64::consts::PI] {
        jacobian(&m, &mut data, &[0.7, q2]).unwrap();
        let jx = data.jacobian.fixed_rows::<2>(0);
        let info = singularity(&jx, 1e-9);
        assert!(info.singular && info.rank == 1 && info.sigma_min < 1e-12, "{info:?}");
        assert!(manipulability(&jx) < 1e-12);
        assert_eq!(task_rows(&m, &data), &[0, 1]);
    }
    let mut rng = Rng(10);
    for _ in 0..100 {
        let q = [rng.range(-3.0, 3.0), rng.range(0.1, 3.0)];
        jacobian(&m, &mut data, &q).unwrap();
        let jx = data.jacobian.fixed_rows::<2>(0);
        let w = manipulability(&jx);
        assert!((w - rr.l1 * rr.l2 * q[1].sin().abs()).abs() < 1e-14);
        assert!(!singularity(&jx, 1e-9).singular);
        let e = velocity_ellipsoid(&jx);
        assert!((e.radii.iter().product::<f64>() - w).abs() < 1e-14);
        // Each axis u_i maps back: ‖Jᵀ u_i‖ = σ_i.
        for k in 0..2 {
            let u = e.axes.column(k);
            let jt_u = jx.transpose() * Vector2::new(u[0], u[1]);
            assert!((jt_u.norm() - e.radii[k]).abs() < 1e-12);
        }
    }
    // Puma 560: wrist singularity at q5 = 0, regular at qn.
    let p = builtins::puma560();
    let mut q = PUMA560_QN.to_vec();
    assert!(!singularity(&p.jacob0(&q).unwrap(), 1e-9).singular);
    q[4] = 0.0;
    let info = singularity(&p.jacob0(&q).unwrap(), 1e-9);
    assert!(info.singular && info.rank == 5);
    let panda = builtins::panda();
    assert!(manipulability(&panda.jacob0(&PANDA_QR).unwrap()) > 1e-3);
}

#[test]
fn builder_rejects_bad_parameters_by_name() {
    let bad = Model::builder("x")
        .joint(Joint::revolute("elbow", Placement::standard_dh(0.3, 0.0, 0.0, 0.0)).with_position_limits(1.0, -1.0))
        .build()
        .unwrap_err();
    assert!(bad.to_string().contains("elbow") && bad.to_string().contains("limits"), "{bad}");
    let inertial = mechanics::chain::Inertial::diagonal(1.0, Vector3::zeros(), -1.0, 1.0, 1.0);
    let bad = Model::builder("x")
        .joint(Joint::revolute("q1", Placement::standard_dh(0.3, 0.0, 0.0, 0.0)).with_inertial(inertial))
        .build()
        .unwrap_err();
    assert!(bad.to_string().contains("q1") && bad.to_string().contains("inertia"), "{bad}");
    // Puma link 1 (massless, inertia about y only) and link 3 (not realisable) are accepted.
    assert_eq!(builtins::puma560().joints()[0].inertial.mass, 0.0);
    let text = builtins::puma560().to_string();
    assert!(text.contains("std DH") && text.lines().count() == 7);
}
