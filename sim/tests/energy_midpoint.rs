//! Issue 19: the engine's joint-space midpoint integrator (the patched rapier,
//! third_party/PATCHES.md) keeps the energy of a free swing at a 1 ms step,
//! its one-step residual against the analytic model still shrinks with dt,
//! and the engine-exact residual (a model of the engine's own step, midpoint
//! or Euler) is round-off on every serial catalog arm while a 1e-6 mass error
//! shows.

mod common;

use common::{built, rms_residual_with, start_state, SmoothTorques};
use mechanics::dynamics::Dynamics;
use mechanics::energy::{total_energy, EnergyWork};
use sim::{ArmWorld, EngineStepResidual, Integrator, OneStepResidual, StepOptions};

/// Engine-exact residual bound at 1 ms (round-off).
const ENGINE_EXACT: f64 = 1e-9;

/// Free swing (τ = 0) for `seconds` at dt = 1 ms, one physics step per tick:
/// (final, largest) |E − E₀| as a fraction of `scale(model)`.
fn swing(name: &str, integrator: Integrator, q0: &[f64], seconds: f64, e_scale: impl Fn(f64, f64) -> f64) -> (f64, f64) {
    let b = built(name);
    let m = &b.model;
    let n = q0.len();
    let dt = 1e-3;
    let mut w = ArmWorld::new(&b.spec, StepOptions { dt, substeps: 1 }, q0, &vec![0.0; n]).unwrap();
    w.set_integrator(integrator);
    assert_eq!(w.integrator(), integrator);
    let mut data = m.make_data();
    let mut ew = EnergyWork::new(n);
    let e0 = total_energy(m, &mut data, &mut ew, q0, &vec![0.0; n]).unwrap();
    let (mut q, mut qd, tau) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let (mut worst, mut last, mut e_min) = (0.0f64, 0.0, e0);
    for _ in 0..(seconds / dt).round() as usize {
        w.step(&tau).unwrap();
        w.joint_positions(&mut q);
        w.joint_velocities(&mut qd);
        let e = total_energy(m, &mut data, &mut ew, &q, &qd).unwrap();
        let pot = total_energy(m, &mut data, &mut ew, &q, &vec![0.0; n]).unwrap();
        e_min = e_min.min(pot);
        last = e - e0;
        worst = worst.max(last.abs());
    }
    let s = e_scale(e0, e_min);
    (last / s, worst / s)
}

#[test]
fn free_rr_swing_keeps_energy_at_1ms() {
    let b = built("planar_rr");
    let (m, mut data, mut ew) = (&b.model, b.model.make_data(), EnergyWork::new(2));
    // As model_vs_physics.rs: energy above the hanging configuration.
    let e_hang = total_energy(m, &mut data, &mut ew, &[-std::f64::consts::FRAC_PI_2, 0.0], &[0.0, 0.0]).unwrap();
    let q0 = [0.8, -0.4];
    let (last, worst) = swing("planar_rr", Integrator::Midpoint, &q0, 5.0, |e0, _| e0 - e_hang);
    let (old_last, _) = swing("planar_rr", Integrator::SemiImplicit, &q0, 5.0, |e0, _| e0 - e_hang);
    let (euler_last, euler_worst) = swing("planar_rr", Integrator::Euler, &q0, 5.0, |e0, _| e0 - e_hang);
    eprintln!(
        "RR free swing 5 s at 1 ms: midpoint E − E0 = {:+.4} % (largest |ΔE| {:.4} %); Euler {:+.3} % (largest {:.3} %); rapier's semi-implicit {:+.3} %",
        100.0 * last,
        100.0 * worst,
        100.0 * euler_last,
        100.0 * euler_worst,
        100.0 * old_last
    );
    assert!(worst <= 5e-3, "midpoint: |ΔE| reached {:.3} % (bound 0.5 %)", 100.0 * worst);
    assert!(old_last < -0.05, "rapier's scheme is expected to dissipate (got {:+.3} %)", 100.0 * old_last);
    // Euler (MuJoCo's scheme) drifts at O(dt) too, but without the implicit
    // Coriolis block's damping. MuJoCo's Euler on this swing
    // (tools/reference_benches/README.md): largest |E − E0| 5.31 % on the
    // way; the same scheme here must match it to 1 % of it (its loss at 5 s
    // is checked in model_vs_physics.rs).
    assert!((euler_worst - 0.0531).abs() <= 0.01 * 0.0531, "Euler: largest |ΔE| {:.3} % (MuJoCo's Euler: 5.31 %)", 100.0 * euler_worst);
    assert!(euler_last < 0.0, "Euler: E − E0 = {:+.3} %", 100.0 * euler_last);
    assert!(euler_worst < 0.5 * old_last.abs(), "Euler's |ΔE| {:.3} % is not below half of rapier's {:.3} %", 100.0 * euler_worst, 100.0 * old_last);
}

#[test]
fn free_puma_swing_keeps_energy_at_1ms() {
    // Released at rest from the test pose: energy measured against the
    // largest potential drop on the way (E0 − min V), i.e. ≈ the peak kinetic energy.
    let (q0, _) = start_state("puma560");
    let (last, worst) = swing("puma560", Integrator::Midpoint, &q0, 5.0, |e0, v_min| e0 - v_min);
    eprintln!("Puma 560 free swing 5 s at 1 ms: midpoint E − E0 = {:+.4} % (largest |ΔE| {:.4} %) of E0 − min V", 100.0 * last, 100.0 * worst);
    assert!(worst <= 5e-3, "midpoint: |ΔE| reached {:.3} % (bound 0.5 %)", 100.0 * worst);
}

#[test]
fn midpoint_residual_against_the_analytic_model_halves_with_dt() {
    for name in ["planar_rr", "puma560"] {
        let b = built(name);
        let (q0, qd0) = start_state(name);
        let r: Vec<f64> = [1e-3, 5e-4, 2.5e-4]
            .iter()
            .map(|&dt| rms_residual_with(Integrator::Midpoint, &b.model, &b.spec, &q0, &qd0, dt, 0.5))
            .collect();
        eprintln!("{name}: midpoint one-step residual at 1, 0.5, 0.25 ms: {:.3e} {:.3e} {:.3e}", r[0], r[1], r[2]);
        assert!(r[0] <= 1e-2, "{name}: {:.3e}", r[0]);
        assert!(r[0] / r[1] >= 1.8 && r[1] / r[2] >= 1.8, "{name}: does not shrink linearly: {r:?}");
    }
}

/// Largest engine-exact residual over 0.5 s of smooth torques at 1 ms, the
/// engine built from `spec` stepping by `integrator`, the model the arm's own.
fn max_engine_residual(name: &str, spec: &sim::ArmSpec, integrator: Integrator) -> f64 {
    let b = built(name);
    let m = &b.model;
    let (q0, qd0) = start_state(name);
    let n = q0.len();
    let dt = 1e-3;
    let mut w = ArmWorld::new(spec, StepOptions { dt, substeps: 1 }, &q0, &qd0).unwrap();
    w.set_integrator(integrator);
    let torques = SmoothTorques::new(m, &q0, 7);
    let mut res = EngineStepResidual::new(m, integrator);
    // The runner's path: the same residual after the one-step one, reusing its q̈₀.
    let (mut start, mut after) = (OneStepResidual::new(m), EngineStepResidual::new(m, integrator));
    let (mut q, mut qd, mut q1, mut qd1, mut tau) = (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let mut worst = 0.0f64;
    for k in 0..500 {
        w.joint_positions(&mut q);
        w.joint_velocities(&mut qd);
        torques.at(m, k as f64 * dt, &q, &mut tau);
        w.step(&tau).unwrap();
        w.joint_positions(&mut q1);
        w.joint_velocities(&mut qd1);
        let r = res.sample(m, &q, &qd, &tau, &q1, &qd1, dt).unwrap();
        start.sample(m, &q, &qd, &tau, &qd1, dt).unwrap();
        let reused = after.sample_after(&start, m, &q, &qd, &tau, &q1, &qd1, dt).unwrap();
        assert_eq!(r, reused, "{name}, {integrator:?}, step {k}: sample_after differs from sample");
        worst = worst.max(r.relative);
    }
    worst
}

#[test]
fn engine_exact_residual_is_round_off_and_sees_a_1e6_mass_error() {
    for integrator in [Integrator::Midpoint, Integrator::Euler] {
        for name in ["planar_rr", "spatial_rrr", "puma560", "panda"] {
            let b = built(name);
            let exact = max_engine_residual(name, &b.spec, integrator);
            let k = (1..b.spec.links.len())
                .max_by(|&i, &j| b.spec.links[i].mass.total_cmp(&b.spec.links[j].mass))
                .unwrap();
            let mut heavy = b.spec.clone();
            heavy.links[k].mass *= 1.0 + 1e-6;
            let off = max_engine_residual(name, &heavy, integrator);
            eprintln!(
                "{name}, {integrator:?}: max engine-exact residual at 1 ms {exact:.2e}; link {} mass +1e-6 in the engine: {off:.2e}",
                k + 1
            );
            assert!(exact <= ENGINE_EXACT, "{name}, {integrator:?}: engine-exact residual {exact:.3e} > {ENGINE_EXACT:.0e}");
            assert!(off > ENGINE_EXACT, "{name}, {integrator:?}: a 1e-6 mass error gave only {off:.3e}");
        }
    }
}

/// The Euler model is not rapier's implicit-Coriolis step: against it that
/// scheme leaves an O(dt) residual, far above round-off (so the check above
/// tells the schemes apart).
#[test]
fn engine_exact_residual_tells_rapiers_scheme_from_euler() {
    let b = built("puma560");
    let r = max_engine_residual("puma560", &b.spec, Integrator::SemiImplicit);
    eprintln!("puma560: rapier's semi-implicit step against the Euler model: {r:.2e}");
    assert!(r > 1e3 * ENGINE_EXACT, "{r:.3e}");
}

/// `sample_after` with a one-step residual made for another model, or wrong
/// lengths, is an error naming what is wrong, not a panic.
#[test]
fn sample_after_refuses_a_workspace_of_another_model() {
    let (rr, puma) = (built("planar_rr").model, built("puma560").model);
    let mut start = OneStepResidual::new(&rr);
    let (q, z) = ([0.1, 0.2], [0.0; 2]);
    start.sample(&rr, &q, &z, &z, &z, 1e-3).unwrap();
    let mut res = EngineStepResidual::new(&puma, Integrator::Euler);
    let q6 = [0.0; 6];
    let e = res.sample_after(&start, &puma, &q6, &q6, &q6, &q6, &q6, 1e-3).unwrap_err().to_string();
    assert!(e.contains("one-step residual"), "{e}");
    let mut res = EngineStepResidual::new(&rr, Integrator::Euler);
    let e = res.sample_after(&start, &rr, &q, &q6, &q, &q, &q, 1e-3).unwrap_err().to_string();
    assert!(e.contains("qd"), "{e}");
}
