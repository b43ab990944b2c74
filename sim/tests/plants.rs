//! §1 the one tick function on every twin: `Rig<P>` runs the 3-RRR (three
//! and six actuated joints, with a backlash band), the wire body and the
//! gripper exactly as it runs the serial arm. Exact sensors read each twin's
//! own joint state; a coarse D/A puts every applied effort on its grid; the
//! rig's work meter closes the wire body's energy balance.

use mechanics::hand::two_finger_hand;
use mechanics::parallel::{parallel_3rrr, PlanarPose};
use mechanics::wire::{wire_planar_4, TensionObjective};
use nalgebra::{Vector2, Vector3};
use sim::actuation::{Backlash, RedundantPlant};
use sim::gripper::{nominal_grasp_round_tips, GripperOptions, GripperWorld};
use sim::parallel::{ParallelOptions, ParallelWorld};
use sim::wire::WireWorld;
use sim::{Actuator, ActuatorBank, Dac, Driver, DriverMode, JointSensors, Plant, Rig};

/// Ticks `rig` `n` times with `effort` and checks after each tick that the
/// exact sensors read the twin's own joint state.
fn tick_and_compare<P: Plant>(name: &str, rig: &mut Rig<P>, effort: &[f64], n: usize) {
    let dof = rig.world.dof();
    let (mut q, mut qd) = (vec![0.0; dof], vec![0.0; dof]);
    for _ in 0..n {
        rig.tick(effort, None).unwrap();
        rig.world.joint_positions(&mut q);
        rig.world.joint_velocities(&mut qd);
        assert_eq!(rig.readings().q, q, "{name}: sensed q");
        assert_eq!(rig.readings().qd, qd, "{name}: sensed q̇");
        assert_eq!(rig.world.applied_efforts(), effort, "{name}: applied efforts");
        assert!((rig.readings().time - rig.world.time()).abs() < 1e-15);
    }
}

fn parallel_world() -> ParallelWorld {
    let model = parallel_3rrr();
    let pose = PlanarPose::new(0.01, -0.02, 0.05);
    let br = model.most_dexterous_branches(&pose).unwrap();
    ParallelWorld::new(&model, ParallelOptions::default(), &pose, &Vector3::zeros(), br).unwrap()
}

/// The gripper holding its object on the pedestal (the nominal grasp).
fn hand_world() -> GripperWorld {
    let model = two_finger_hand();
    let opts = GripperOptions::default();
    let o = Vector2::new(0.0, 0.07);
    let g = nominal_grasp_round_tips(&model, o, opts.tip_radius).unwrap();
    GripperWorld::new(&model, opts, o, g.finger_q, true).unwrap()
}

#[test]
fn every_twin_ticks_through_the_rig_and_its_sensors_read_its_joints() {
    let mut r = Rig::ideal(parallel_world());
    tick_and_compare("3-RRR", &mut r, &[0.05, -0.02, 0.01], 50);

    let mut r = Rig::ideal(RedundantPlant::new(parallel_world(), None).unwrap());
    tick_and_compare("3-RRR six joints", &mut r, &[0.05, 0.01, -0.02, 0.0, 0.01, -0.01], 50);

    let model = wire_planar_4();
    let pose = PlanarPose::new(0.05, -0.03, 0.02);
    let t = model.static_tensions(&pose, TensionObjective::Pretension(20.0)).unwrap();
    let mut r = Rig::ideal(WireWorld::new(&model, 1e-3, &pose, &Vector3::zeros()).unwrap());
    tick_and_compare("wire body", &mut r, &t.t, 50);
    // The joint variables are the wire lengths of the model at the body's pose.
    let l = model.wire_lengths(&r.world.pose());
    for i in 0..4 {
        assert!((r.readings().q[i] - l[i]).abs() < 1e-12);
    }

    let mut r = Rig::ideal(hand_world());
    tick_and_compare("gripper", &mut r, &[0.01, 0.0, -0.01, 0.0], 50);
}

#[test]
fn a_coarse_dac_puts_every_applied_effort_on_its_grid_on_each_twin() {
    // 8-bit D/A over ±1 N·m: a step (LSB) of 1/128 N·m.
    let dac = Dac::new(8, 1.0).unwrap();
    let driver = Driver::new(DriverMode::Torque { gain: 1.0 }, f64::INFINITY).unwrap();
    let bank = |n: usize| ActuatorBank::new(vec![Actuator { dac: Some(dac), driver }; n]);
    let on_grid = |name: &str, applied: &[f64]| {
        for &a in applied {
            let k = a / dac.lsb();
            assert!((k - k.round()).abs() < 1e-9, "{name}: {a} is not on the 8-bit grid");
        }
    };
    let command = [0.0512, -0.0203, 0.0111, 0.0071, -0.0333, 0.0042];
    let mut r = Rig::new(parallel_world(), bank(3), JointSensors::exact(3), None, None, 1).unwrap();
    r.tick(&command[..3], None).unwrap();
    on_grid("3-RRR", r.world.applied_efforts());
    assert_ne!(r.world.applied_efforts(), &command[..3]);

    // With a backlash band the link of joint 1 gets the transmission's torque, not the driver's.
    let b = Backlash { joint: 1, band: 0.01, stiffness: 50.0, damping: 0.1, motor_inertia: 1e-4, substeps: 4 };
    let mut r = Rig::new(RedundantPlant::new(parallel_world(), Some(b)).unwrap(), bank(6), JointSensors::exact(6), None, None, 1).unwrap();
    r.tick(&command, None).unwrap();
    let applied = r.world.applied_efforts().to_vec();
    on_grid("3-RRR six joints", &[applied[0], applied[2], applied[3], applied[4], applied[5]]);
    // Reversing joint 1's command opens the teeth: the motor crosses the band
    // (2b = 0.02 rad at |τ|/J_m = 203 rad/s², ~14 ms) with the link unloaded.
    let mut reversed = command;
    reversed[1] = -command[1];
    for _ in 0..5 {
        r.tick(&reversed, None).unwrap();
    }
    let gap = r.world.backlash_gap().unwrap();
    assert!(gap.abs() <= b.band, "teeth should be apart: gap {gap:e} rad");
    assert_eq!(r.world.applied_efforts()[1], 0.0, "an open band passes no torque");
    assert_ne!(dac.convert(reversed[1]), 0.0);

    let mut r = Rig::new(hand_world(), bank(4), JointSensors::exact(4), None, None, 1).unwrap();
    r.tick(&command[..4], None).unwrap();
    on_grid("gripper", r.world.applied_efforts());
}

#[test]
fn the_rig_work_meter_closes_the_wire_body_energy_balance() {
    // Tensions 10 % above the static ones at the start pose: the body moves,
    // and a tension t does work −t Δl (it pulls along −∇l), so the rig's
    // metered Σ t Δl is minus the wires' work: ΔE = −W.
    let model = wire_planar_4();
    let pose = PlanarPose::new(0.05, -0.03, 0.02);
    let t = model.static_tensions(&pose, TensionObjective::Pretension(20.0)).unwrap();
    let cmd: Vec<f64> = t.t.iter().enumerate().map(|(i, x)| x * if i == 0 { 1.1 } else { 1.0 }).collect();
    let mut r = Rig::ideal(WireWorld::new(&model, 1e-4, &pose, &Vector3::zeros()).unwrap());
    let g = model.gravity();
    let energy = |w: &WireWorld| {
        let (p, v) = (w.pose(), w.velocity());
        0.5 * model.mass() * (v.x * v.x + v.y * v.y) + 0.5 * model.inertia() * v.z * v.z - model.mass() * (g.x * p.x + g.y * p.y)
    };
    let e0 = energy(&r.world);
    for _ in 0..2000 {
        r.tick(&cmd, None).unwrap();
    }
    let (de, w) = (energy(&r.world) - e0, -r.work().torque);
    let moved = (r.world.pose().position() - pose.position()).norm();
    eprintln!("wire body, 0.2 s: moved {moved:.3e} m, ΔE = {de:.6e} J, −Σ t Δl = {w:.6e} J");
    assert!(moved > 1e-3, "the body should move under unbalanced tensions: {moved:e} m");
    assert!(w.abs() > 1e-3, "the wires should do work: {w:e} J");
    assert!((de - w).abs() <= 2e-3 * w.abs(), "ΔE = {de:e} J vs wire work {w:e} J");
}
