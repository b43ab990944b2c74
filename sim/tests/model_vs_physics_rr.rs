//! SPEC "Model vs physics" for the planar RR arm: the engine and the Lagrange
//! closed forms describe the same system — the one-step residual is small and
//! shrinks at least linearly with dt, and a 1 % mass error leaves a floor.

use mechanics::arms::PlanarRr;
use sim::{ArmSpec, ArmWorld, Integrator, OneStepResidual, StepOptions};

/// Smooth, non-trivial torques exercising gravity, Coriolis and inertia terms.
fn torque(t: f64, arm: &PlanarRr, q: &[f64; 2]) -> [f64; 2] {
    let g = arm.gravity_torque(q);
    [g[0] + 3.0 * (2.1 * t).sin(), g[1] + 1.5 * (3.3 * t + 0.4).cos()]
}

/// RMS relative residual over `duration` seconds of a run at time step `dt`,
/// with the engine built from `engine_arm` and the residual taken against `model`.
fn rms_residual(model: &PlanarRr, engine_arm: &PlanarRr, integrator: Integrator, dt: f64, duration: f64) -> f64 {
    let spec = ArmSpec::planar_rr(engine_arm, 0.02);
    let mut w = ArmWorld::new(&spec, StepOptions { dt, substeps: 1 }, &[0.3, -0.5], &[1.0, -2.0]).unwrap();
    w.set_integrator(integrator);
    let mut res = OneStepResidual::new(model);
    let (mut q, mut qd, mut qd1) = ([0.0; 2], [0.0; 2], [0.0; 2]);
    let steps = (duration / dt).round() as usize;
    let mut sum = 0.0;
    for k in 0..steps {
        w.joint_positions(&mut q);
        w.joint_velocities(&mut qd);
        let tau = torque(k as f64 * dt, model, &q);
        w.step(&tau).unwrap();
        w.joint_velocities(&mut qd1);
        sum += res.sample(model, &q, &qd, &tau, &qd1, dt).unwrap().relative.powi(2);
    }
    (sum / steps as f64).sqrt()
}

/// rapier's scheme (implicit Coriolis block) differs from the start-of-step
/// model at O(dt); the default Euler step *is* that model, so its residual is
/// round-off at every dt.
#[test]
fn one_step_residual_shrinks_linearly_with_dt_rr() {
    let arm = PlanarRr::default();
    let dts = [1e-3, 5e-4, 2.5e-4];
    let r: Vec<f64> = dts.iter().map(|&dt| rms_residual(&arm, &arm, Integrator::SemiImplicit, dt, 0.5)).collect();
    let euler: Vec<f64> = dts.iter().map(|&dt| rms_residual(&arm, &arm, Integrator::Euler, dt, 0.5)).collect();
    eprintln!("RR one-step RMS relative residual at dt = 1, 0.5, 0.25 ms: rapier's scheme {r:?}; Euler {euler:?}");
    assert!(r[0] <= 1e-2, "residual at 1 ms = {:.3e} > 1e-2", r[0]);
    assert!(r[0] / r[1] >= 1.8 && r[1] / r[2] >= 1.8, "residual does not shrink linearly: {r:?}");
    assert!(euler.iter().all(|&e| e <= 1e-12), "Euler is not the start-of-step model: {euler:?}");
}

#[test]
fn one_step_residual_detects_one_percent_mass_error_rr() {
    let arm = PlanarRr::default();
    let heavier = PlanarRr { m2: arm.m2 * 1.01, ..arm };
    let r: Vec<f64> = [1e-3, 5e-4, 2.5e-4].iter().map(|&dt| rms_residual(&arm, &heavier, Integrator::SemiImplicit, dt, 0.5)).collect();
    let exact = rms_residual(&arm, &arm, Integrator::SemiImplicit, 2.5e-4, 0.5);
    eprintln!("RR residual with m2 +1 % on the engine side: {r:?} (exact model at 0.25 ms: {exact:.3e})");
    // A floor: halving dt no longer halves the residual, and it stays well above the exact one.
    assert!(r[1] / r[2] < 1.5, "perturbed residual kept shrinking: {r:?}");
    assert!(r[2] > 3.0 * exact, "perturbed residual {:.3e} not above the exact {:.3e}", r[2], exact);
}

#[test]
fn gravity_torque_holds_rr_still() {
    let arm = PlanarRr::default();
    let q0 = [0.7, -1.1];
    let mut w = ArmWorld::new(&ArmSpec::planar_rr(&arm, 0.02), StepOptions::default(), &q0, &[0.0, 0.0]).unwrap();
    let mut q = [0.0; 2];
    for _ in 0..2000 {
        w.joint_positions(&mut q);
        let g = arm.gravity_torque(&q);
        w.step(&[g[0], g[1]]).unwrap();
    }
    w.joint_positions(&mut q);
    let drift = ((q[0] - q0[0]).powi(2) + (q[1] - q0[1]).powi(2)).sqrt();
    assert!(drift <= 1e-6, "drift {drift:.3e} rad over 2 s");
    // And without it, the arm falls: the test would catch a missing torque.
    let mut w = ArmWorld::new(&ArmSpec::planar_rr(&arm, 0.02), StepOptions::default(), &q0, &[0.0, 0.0]).unwrap();
    for _ in 0..200 {
        w.step(&[0.0, 0.0]).unwrap();
    }
    w.joint_positions(&mut q);
    assert!((q[0] - q0[0]).abs() > 1e-2);
}

#[test]
fn arm_world_rejects_unrealisable_link() {
    let arm = PlanarRr { i2: 0.0, ..PlanarRr::default() };
    let err = ArmWorld::new(&ArmSpec::planar_rr(&arm, 0.02), StepOptions::default(), &[0.0; 2], &[0.0; 2])
        .err()
        .expect("zero inertia must be refused");
    assert!(err.to_string().starts_with("link 2:"), "{err}");
}
