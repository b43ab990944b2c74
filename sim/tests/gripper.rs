//! §7.2 hand twin, open loop: the statics of the contact (τ = J(c)ᵀ f gives
//! the measured contact force; friction holds the fingertip: no gross slide)
//! and the round-fingertip geometry of the built world.

use mechanics::hand::two_finger_hand;
use nalgebra::{Vector2, Vector4};
use sim::gripper::{nominal_grasp_round_tips, GripperOptions, GripperWorld};

#[test]
fn contact_statics_and_sticking_friction_hand() {
    // A heavy object (100 kg, so that it stays put on its pedestal) pressed by
    // both fingertips with f_n = 1 N and f_t = 0.3 N (upward) each, μ = 0.8:
    // open-loop torques τ = J(c)ᵀ f + g(q), re-computed from the measured grasp
    // every step.
    let mut model = two_finger_hand();
    model.object.mass = 100.0;
    model.object.inertia = 0.5 * 100.0 * 0.03 * 0.03;
    let opts = GripperOptions::default();
    let o = Vector2::new(0.0, 0.07);
    let g0 = nominal_grasp_round_tips(&model, o, opts.tip_radius).unwrap();
    let mut w = GripperWorld::new(&model, opts, o, g0.finger_q, true).unwrap();
    let tips0 = w.tip_centres();
    for k in 0..2 {
        assert!((tips0[k] - model.fingers[k].fk(&g0.finger_q[k])).norm() < 1e-12);
        assert!(((tips0[k] - o).norm() - (model.object.radius + opts.tip_radius)).abs() < 1e-12);
    }
    let dynk = [opts.finger_dynamics(&model, 0), opts.finger_dynamics(&model, 1)];
    let (mut max_err, mut max_move, mut max_z) = (0.0f64, 0.0f64, 0.0f64);
    let mut mid = [Vector2::zeros(); 2];
    for step in 0..500 {
        let tips = w.tip_centres();
        let q = [w.finger_q(0), w.finger_q(1)];
        let g = model.grasp_from_tips(w.object_pose().position(), &tips, q);
        let mut f = Vector4::zeros();
        for k in 0..2 {
            let c = g.contacts[k];
            let up = if k == 0 { 1.0 } else { -1.0 }; // t₀ = +y, t₁ = −y
            let v = 1.0 * c.normal + 0.3 * up * c.tangent();
            f[2 * k] = v.x;
            f[2 * k + 1] = v.y;
        }
        let mut tau = model.contact_torques(&g, &f);
        for k in 0..2 {
            let gq = dynk[k].gravity_torque(&q[k]);
            tau[2 * k] += gq.x;
            tau[2 * k + 1] += gq.y;
        }
        w.step(&tau, &Vector2::zeros()).unwrap();
        let rel = |w: &GripperWorld| w.tip_centres().map(|t| t - w.object_pose().position());
        if step == 249 {
            mid = rel(&w);
        }
        let r = w.contact_forces();
        for k in 0..2 {
            assert!(r[k].active, "step {step}: fingertip {k} lost contact");
            max_err = max_err.max((r[k].force - Vector2::new(f[2 * k], f[2 * k + 1])).norm());
            // Tangential displacement of the fingertip (the normal one is the contact's compliance).
            let t0 = g0.contacts[k].tangent();
            let o_now = w.object_pose().position();
            max_move = max_move.max(((w.tip_centres()[k] - o_now) - (tips0[k] - o)).dot(&t0).abs());
            max_z = max_z.max(r[k].force_z.abs());
        }
    }
    let now = w.tip_centres().map(|t| t - w.object_pose().position());
    let late = (0..2).map(|k| (now[k] - mid[k]).norm()).fold(0.0, f64::max);
    eprintln!("contact statics: fingertip motion relative to the object over the last 0.25 s {late:.3e} m");
    eprintln!("contact statics: max |f_meas − f_cmd| = {max_err:.3e} N, tangential fingertip displacement {max_move:.3e} m, out-of-plane force {max_z:.1e} N");
    assert!(max_z < 1e-3, "out-of-plane contact force {max_z} N");
    assert!(max_err < 0.01, "force error {max_err} N");
    // Open loop (no damping, no object pose loop) the fingertips creep slowly
    // (printed above); a body with locked axes instead lets them slide 13 mm
    // in 40 ms (sim::gripper module doc).
    assert!(max_move < 5e-4, "fingertip slid {max_move} m: friction did not hold");
}

#[test]
fn hand_world_refuses_bad_options_hand() {
    let model = two_finger_hand();
    let g = nominal_grasp_round_tips(&model, Vector2::new(0.0, 0.07), 0.005).unwrap();
    let bad = GripperOptions { tip_radius: 0.0, ..GripperOptions::default() };
    assert!(GripperWorld::new(&model, bad, Vector2::new(0.0, 0.07), g.finger_q, true).is_err());
    let bad = GripperOptions { link_masses: [0.0, 0.02], ..GripperOptions::default() };
    assert!(GripperWorld::new(&model, bad, Vector2::new(0.0, 0.07), g.finger_q, true).is_err());
}
