//! SPEC "Model vs physics" for every reference arm built by `ArmSpec::from_model`
//! (planar_pp, planar_rp, planar_rr, spatial_rrr, puma560 adjusted): the
//! one-step residual under random smooth torques is ≤ 1e-2 at 1 ms and shrinks
//! at least linearly with dt; a 1 % mass error on the engine side leaves a
//! floor; g(q) holds every arm still.

mod common;

use common::{built, gravity, rms_residual, start_state};
use sim::{ArmWorld, Integrator, StepOptions};

const ARMS: [&str; 5] = ["planar_pp", "planar_rp", "planar_rr", "spatial_rrr", "puma560"];
const DTS: [f64; 3] = [1e-3, 5e-4, 2.5e-4];
/// Below this the residual is round-off (the engine integrates the model exactly).
const ROUND_OFF: f64 = 1e-9;

fn check_arm(name: &str) {
    let b = built(name);
    let (q0, qd0) = start_state(name);
    let r: Vec<f64> = DTS.iter().map(|&dt| rms_residual(&b.model, &b.spec, &q0, &qd0, dt, 0.5)).collect();
    eprintln!(
        "{name}: one-step RMS residual at dt = 1, 0.5, 0.25 ms: {:.3e} {:.3e} {:.3e} (ratios {:.2}, {:.2})",
        r[0], r[1], r[2], r[0] / r[1], r[1] / r[2]
    );
    assert!(r[0] <= 1e-2, "{name}: residual at 1 ms = {:.3e} > 1e-2", r[0]);
    if r[0] > ROUND_OFF {
        assert!(r[0] / r[1] >= 1.8 && r[1] / r[2] >= 1.8, "{name}: residual does not shrink linearly: {r:?}");
    }
    // 1 % heavier link (the heaviest beyond link 1, whose COM may sit on a
    // fixed axis) in the engine only: a floor.
    let k = (1..b.spec.links.len())
        .max_by(|&i, &j| b.spec.links[i].mass.total_cmp(&b.spec.links[j].mass))
        .unwrap();
    let mut heavy = b.spec.clone();
    heavy.links[k].mass *= 1.01;
    let p: Vec<f64> = DTS.iter().map(|&dt| rms_residual(&b.model, &heavy, &q0, &qd0, dt, 0.5)).collect();
    eprintln!(
        "{name}: link {} mass +1 % in the engine: {:.3e} {:.3e} {:.3e} (ratio {:.2} at the last halving)",
        k + 1,
        p[0],
        p[1],
        p[2],
        p[1] / p[2]
    );
    assert!(p[1] / p[2] < 1.5, "{name}: perturbed residual kept shrinking: {p:?}");
    assert!(p[2] > 3.0 * r[2].max(ROUND_OFF), "{name}: perturbed {:.3e} not above exact {:.3e}", p[2], r[2]);
}

#[test]
fn residual_planar_pp() {
    check_arm("planar_pp");
}

#[test]
fn residual_planar_rp() {
    check_arm("planar_rp");
}

#[test]
fn residual_planar_rr() {
    check_arm("planar_rr");
}

#[test]
fn residual_spatial_rrr() {
    check_arm("spatial_rrr");
}

#[test]
fn residual_puma560_adjusted() {
    check_arm("puma560");
}

#[test]
fn gravity_compensation_holds_every_arm_still() {
    for name in ARMS {
        let b = built(name);
        let (q0, _) = start_state(name);
        let n = q0.len();
        let mut w = ArmWorld::new(&b.spec, StepOptions::default(), &q0, &vec![0.0; n]).unwrap();
        let mut q = vec![0.0; n];
        for _ in 0..2000 {
            w.joint_positions(&mut q);
            w.step(&gravity(&b.model, &q)).unwrap();
        }
        w.joint_positions(&mut q);
        let drift = q.iter().zip(&q0).map(|(a, b)| (a - b).powi(2)).sum::<f64>().sqrt();
        eprintln!("{name}: drift under g(q) over 2 s at 1 ms: {drift:.3e}");
        assert!(drift <= 1e-6, "{name}: drift {drift:.3e} over 2 s");
        // Without it the arm moves (planar_pp's joint 1 is horizontal: check joint 2).
        let mut w = ArmWorld::new(&b.spec, StepOptions::default(), &q0, &vec![0.0; n]).unwrap();
        for _ in 0..200 {
            w.step(&vec![0.0; n]).unwrap();
        }
        w.joint_positions(&mut q);
        let moved = q.iter().zip(&q0).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        assert!(moved > 1e-3, "{name}: did not fall without g(q)");
    }
}

/// Energy lost (fraction of E0 − E_min) by the RR arm swinging freely for 5 s.
fn rr_swing_loss(integrator: Integrator, dt: f64, substeps: usize) -> f64 {
    use mechanics::dynamics::Dynamics;
    use mechanics::energy::{total_energy, EnergyWork};
    let b = built("planar_rr");
    let m = &b.model;
    let (q0, qd0) = (vec![0.8, -0.4], vec![0.0, 0.0]);
    let mut w = ArmWorld::new(&b.spec, StepOptions { dt, substeps }, &q0, &qd0).unwrap();
    w.set_integrator(integrator);
    let mut data = m.make_data();
    let mut ew = EnergyWork::new(2);
    let e0 = total_energy(m, &mut data, &mut ew, &q0, &qd0).unwrap();
    // Energy measured from the lowest configuration (hanging straight down).
    let e_min = total_energy(m, &mut data, &mut ew, &[-std::f64::consts::FRAC_PI_2, 0.0], &[0.0, 0.0]).unwrap();
    let steps = (5.0 / dt).round() as usize;
    for _ in 0..steps {
        w.step(&[0.0, 0.0]).unwrap();
    }
    let (mut q, mut qd) = (vec![0.0; 2], vec![0.0; 2]);
    w.joint_positions(&mut q);
    w.joint_velocities(&mut qd);
    let e = total_energy(m, &mut data, &mut ew, &q, &qd).unwrap();
    (e0 - e) / (e0 - e_min)
}

/// rapier's multibody step treats the Coriolis/centrifugal term linearly
/// implicitly (M̃ = M + dt·∂h/∂q̇ terms), which dissipates energy at
/// O(physics step): the RR arm loses ≈ 11.5 % in 5 s at 1 ms with 1 substep
/// (the model-vs-physics scenes), 2.1 % with 4, 0.54 % with 10 and 0.083 %
/// with 50 substeps (20 µs physics step inside the 1 kHz tick, 0.44 s wall
/// for 5 s) — with this scheme the SPEC bound (≤ 0.1 %) needs the 20 µs
/// physics step; the catalog's `rr_computed_torque` meets it at 1 ms with the
/// midpoint integrator instead (tests/closed_loop_rr.rs). MuJoCo's
/// Euler loses 2.5 % on the same swing at 1 ms (RK4: 0 %;
/// tools/reference_benches), and so does the engine's [`Integrator::Euler`]
/// (the twins' default), which is the same scheme. The losses are printed and
/// guarded.
#[test]
fn passive_swing_rr_keeps_energy() {
    let loss: Vec<f64> = [1, 4, 50].iter().map(|&n| rr_swing_loss(Integrator::SemiImplicit, 1e-3, n)).collect();
    let euler = [rr_swing_loss(Integrator::Euler, 1e-3, 1), rr_swing_loss(Integrator::Euler, 1e-3, 50)];
    eprintln!(
        "RR passive swing 5 s at a 1 ms step: rapier's scheme loses {:.3} % (1 substep), {:.3} % (4), {:.4} % (50 substeps = 20 µs); Euler {:.3} % (1), {:.4} % (50)",
        loss[0] * 100.0,
        loss[1] * 100.0,
        loss[2] * 100.0,
        euler[0] * 100.0,
        euler[1] * 100.0
    );
    assert!(loss[2].abs() <= 1e-3, "energy loss {:.3e} with 50 substeps", loss[2]);
    assert!(loss[0] > loss[1] && loss[1] > loss[2], "loss must fall with the physics step: {loss:?}");
    assert!(loss[0] > 0.0 && loss[0] < 0.15, "energy loss at 1 ms, 1 substep {:.3e} (known ≈ 0.115)", loss[0]);
    // MuJoCo 4.0.1's Euler on the same swing (tools/reference_benches/README.md, energy_rr.py):
    // 2.49 % at 1 ms, 0.170 % at 20 µs. The same scheme must lose the same, to 1 % of it.
    for (ours, mujoco, step) in [(euler[0], 0.0249, "1 ms"), (euler[1], 0.00170, "20 µs")] {
        assert!((ours - mujoco).abs() <= 0.01 * mujoco, "Euler's loss at {step}: {ours:.4e}, MuJoCo's {mujoco:.4e}");
    }
}
