//! §5 statics against physics: the RR arm's ball hand presses a wall with a
//! Jᵀ-mapped force; the force sensor reads back J⁻ᵀ(τ − g) at steady state,
//! normal and friction components; the abnormal stop fires on the hand force.

mod common;

use mechanics::chain::builtins;
use mechanics::kinematics::{fk_all, jacobian};
use nalgebra::{Isometry3, Matrix2, Vector2, Vector3};
use sim::{
    ActuatorBank, ArmSpec, ArmWorld, BuildOptions, ForceSensor, HandShape, HandSpec, JointSensors, Maintenance, Material,
    Rig, SafetyLimits, StepOptions, StopCause,
};

const RADIUS: f64 = 0.03;

/// RR arm with a ball hand and a wall 1 mm in front of the hand along +x.
fn setup(q0: [f64; 2]) -> (mechanics::chain::Model, ArmWorld) {
    let m = builtins::planar_rr();
    let hand = HandSpec { shape: HandShape::Ball { radius: RADIUS }, material: Material { friction: 0.5, restitution: 0.0 } };
    let b = ArmSpec::from_model(&m, &BuildOptions { hand: Some(hand), ..BuildOptions::default() }).unwrap();
    let mut w = ArmWorld::new(&b.spec, StepOptions::default(), &q0, &[0.0, 0.0]).unwrap();
    let p = w.hand_pose().translation.vector;
    let face = p.x + RADIUS + 1e-3;
    w.add_static_box(&Isometry3::translation(face + 0.05, p.y, 0.0), &Vector3::new(0.05, 0.3, 0.3), Material { friction: 0.5, restitution: 0.0 });
    (b.model, w)
}

/// τ = g(q) + J_xyᵀ f − 2 q̇ from the current state.
fn torque(model: &mechanics::chain::Model, data: &mut mechanics::chain::Data, q: &[f64], qd: &[f64], f: &Vector2<f64>) -> [f64; 2] {
    let g = common::gravity(model, q);
    let j = jacobian(model, data, q).unwrap();
    let jxy = Matrix2::new(j[(0, 0)], j[(0, 1)], j[(1, 0)], j[(1, 1)]);
    let t = jxy.transpose() * f;
    [g[0] + t[0] - 2.0 * qd[0], g[1] + t[1] - 2.0 * qd[1]]
}

#[test]
fn hand_force_sensor_reads_the_statics_force() {
    for f in [Vector2::new(10.0, 0.0), Vector2::new(10.0, -3.0)] {
        let (model, mut w) = setup([0.3, 1.2]);
        let mut data = model.create_data();
        let (mut q, mut qd) = ([0.0; 2], [0.0; 2]);
        let mut tau = [0.0; 2];
        for _ in 0..1500 {
            w.joint_positions(&mut q);
            w.joint_velocities(&mut qd);
            tau = torque(&model, &mut data, &q, &qd, &f);
            w.step(&tau).unwrap();
        }
        // Statics force from the applied torque at the step's start state.
        let g = common::gravity(&model, &q);
        let j = jacobian(&model, &mut data, &q).unwrap();
        let jxy = Matrix2::new(j[(0, 0)], j[(0, 1)], j[(1, 0)], j[(1, 1)]);
        let f_statics = jxy.transpose().try_inverse().unwrap() * Vector2::new(tau[0] - g[0], tau[1] - g[1]);
        let wrench = w.hand_contact_wrench();
        let rot = w.hand_pose().rotation;
        let fw = rot * Vector3::new(wrench[0], wrench[1], wrench[2]);
        let mw = rot * Vector3::new(wrench[3], wrench[4], wrench[5]);
        // §5 with the full wrench at the hand origin: τ − g = J_vᵀ f + J_ωᵀ m.
        let mut jt_w = [0.0; 2];
        for c in 0..2 {
            for r in 0..3 {
                jt_w[c] += j[(r, c)] * fw[r] + j[(r + 3, c)] * mw[r];
            }
        }
        let tg = Vector2::new(tau[0] - g[0], tau[1] - g[1]);
        let werr = (Vector2::new(jt_w[0], jt_w[1]) - tg).norm() / tg.norm();
        let err = (Vector2::new(fw.x, fw.y) - f_statics).norm() / f_statics.norm();
        eprintln!(
            "wall press f = ({}, {}) N: sensor f (world) ({:.6}, {:.6}) N, m_z {:.6} N·m; J⁻ᵀ(τ − g) = ({:.6}, {:.6}); |Jᵀw − (τ − g)|/|τ − g| = {werr:.2e}; |f − J⁻ᵀ(τ − g)|/|f| = {err:.2e}",
            f.x, f.y, fw.x, fw.y, mw.z, f_statics.x, f_statics.y
        );
        assert!(werr <= 1e-3, "wrench statics error {werr:.3e}");
        assert!(fw.z.abs() < 1e-9);
        if f.y == 0.0 {
            // Pure normal push: no moment at the ball centre, and f = J⁻ᵀ(τ − g).
            assert!(err <= 1e-3, "relative error {err:.3e}");
            assert!(mw.norm() < 1e-9 * f.norm());
        } else {
            // Friction holds the tangential load (|f_t| ≤ μ f_n) and its lever arm shows as m_z.
            assert!(fw.y.abs() <= 0.5 * fw.x && fw.y < -1.0 && mw.z.abs() > 1e-3);
        }
        fk_all(&model, &mut data, &q).unwrap();
    }
}

#[test]
fn abnormal_stop_fires_on_hand_force() {
    let (model, w) = setup([0.3, 1.2]);
    let mut limits = SafetyLimits::none(2);
    limits.hand_force = 5.0;
    let maint = Maintenance::new(limits, 2).unwrap();
    let mut rig = Rig::new(w, ActuatorBank::ideal(2), JointSensors::exact(2), Some(ForceSensor::ideal()), Some(maint), 1).unwrap();
    let mut data = model.create_data();
    let mut cause = None;
    for _ in 0..2000 {
        let r = rig.readings().clone();
        let tau = torque(&model, &mut data, &r.q, &r.qd, &Vector2::new(10.0, 0.0));
        if let Some(ev) = rig.tick(&tau, None).unwrap() {
            eprintln!("{ev}");
            cause = Some(ev.cause);
            break;
        }
    }
    assert!(matches!(cause, Some(StopCause::HandForce { .. })), "{cause:?}");
    for _ in 0..2000 {
        rig.tick(&[5.0, 5.0], None).unwrap();
        assert_eq!(rig.world.applied_torques(), &[0.0, 0.0]);
    }
    let r = rig.readings();
    assert!(r.q.iter().chain(&r.qd).all(|v| v.is_finite()) && r.qd.iter().all(|v| v.abs() < 30.0));
}

#[test]
fn link_overlaps_report_a_link_inside_a_box_at_the_start() {
    // q0 = 0: the RR arm lies along +x, link capsules of radius 0.02 m on y = 0.
    let (_, mut w) = setup([0.0, 0.0]);
    let x1 = w.link_pose(1).translation.vector.x; // joint 2 (start of link 2)
    let x2 = w.hand_pose().translation.vector.x; // hand (end of link 2)
    // The setup's wall sits beyond the hand (1 mm clear of the ball): no link touches it.
    assert!(w.link_overlaps(1e-9).is_empty(), "{:?}", w.link_overlaps(1e-9));
    // A box over link 2's middle whose lower face is 1 cm above the link's
    // axis: the 2 cm capsule goes 1 cm into it.
    let id = w.add_static_box(
        &Isometry3::translation(0.5 * (x1 + x2), 0.05, 0.0),
        &Vector3::new(0.02, 0.04, 0.1),
        Material { friction: 0.5, restitution: 0.0 },
    );
    let found = w.link_overlaps(1e-9);
    assert_eq!(found.len(), 1, "{found:?}");
    let (link, obj, depth) = found[0];
    assert_eq!((link, obj), (1, id));
    assert!((depth - 0.01).abs() < 1e-6, "depth {depth}");
}
