//! Determinism (two identical runs → bit-identical state sequences), replay of
//! the applied torques on the analytic model (RK4 and semi-implicit Euler), and
//! energy bookkeeping.

mod common;
#[path = "common/puma.rs"]
#[allow(dead_code)]
mod puma;

use common::{built, start_state, SmoothTorques};
use mechanics::integrate::Integrator;
use sim::{ArmWorld, EnergyLedger, Replay, StepOptions};

fn run(wall: bool) -> Vec<u64> {
    let mut p = puma::puma_ct(wall);
    let mut log = Vec::new();
    for _ in 0..400 {
        p.tick();
        let r = p.rig.readings();
        log.extend(r.q.iter().chain(&r.qd).chain(r.wrench.iter()).map(|v| v.to_bits()));
        let mut q = [0.0; 6];
        p.rig.world.joint_positions(&mut q);
        log.extend(q.iter().map(|v| v.to_bits()));
    }
    log
}

#[test]
fn two_identical_runs_are_bit_identical() {
    for wall in [false, true] {
        let a = run(wall);
        let b = run(wall);
        assert_eq!(a.len(), b.len());
        let first = a.iter().zip(&b).position(|(x, y)| x != y);
        assert!(first.is_none(), "wall = {wall}: runs differ at entry {first:?}");
    }
    // The wall run really touches: a nonzero force reading.
    let mut p = puma::puma_ct(true);
    for _ in 0..300 {
        p.tick();
    }
    let f = p.rig.readings().wrench.fixed_rows::<3>(0).norm();
    eprintln!("puma560 wall press: |f_sensor| = {f:.3} N after 0.3 s");
    assert!(f > 1.0);
}

/// `step_ct/puma560_{free,wall}` (issue 19's tick) time the twin's default
/// engine scheme, whatever that default is.
#[test]
fn the_plain_step_ct_cases_are_the_default_integrator() {
    let plain: Vec<_> = puma::STEP_CT_CASES.iter().filter(|(name, ..)| !name.contains("_midpoint") && !name.contains("_semi")).collect();
    assert_eq!(plain.len(), 2);
    for (name, _, integrator) in plain {
        assert_eq!(*integrator, sim::Integrator::default(), "{name}");
    }
}

#[test]
fn replay_on_the_analytic_model_tracks_the_engine() {
    for name in ["planar_rr", "puma560"] {
        let b = built(name);
        let (q0, qd0) = start_state(name);
        let n = q0.len();
        let dt = 1e-3;
        let mut w = ArmWorld::new(&b.spec, StepOptions { dt, substeps: 1 }, &q0, &qd0).unwrap();
        let torques = SmoothTorques::new(&b.model, &q0, 11);
        let mut sie = Replay::new(&b.model, Integrator::SemiImplicitEuler, &q0, &qd0);
        let mut rk4 = Replay::new(&b.model, Integrator::Rk4, &q0, &qd0);
        let (mut q, mut tau) = (vec![0.0; n], vec![0.0; n]);
        for k in 0..500 {
            w.joint_positions(&mut q);
            torques.at(&b.model, k as f64 * dt, &q, &mut tau);
            w.step(&tau).unwrap();
            sie.step(&b.model, &tau, dt).unwrap();
            rk4.step(&b.model, &tau, dt).unwrap();
            w.joint_positions(&mut q);
            sie.compare(&q);
            rk4.compare(&q);
        }
        let (s, r) = (sie.summary(), rk4.summary());
        eprintln!(
            "{name} replay 0.5 s at 1 ms: semi-implicit Euler RMS {:.2e} max {:.2e} rad; RK4 RMS {:.2e} max {:.2e} rad",
            s.rms, s.max, r.rms, r.max
        );
        // The engine's own scheme (semi-implicit Euler) follows it closer than RK4
        // (which converges to the continuous solution: its error is the engine's O(dt)).
        assert!(s.rms < r.rms && s.max < 1e-2 && r.max < 5e-2, "{name}: {s:?} {r:?}");
    }
}

#[test]
fn energy_ledger_balances_work_and_energy() {
    let b = built("planar_rr");
    let (q0, qd0) = start_state("planar_rr");
    let dt = 1e-3;
    let mut w = ArmWorld::new(&b.spec, StepOptions { dt, substeps: 1 }, &q0, &qd0).unwrap();
    let torques = SmoothTorques::new(&b.model, &q0, 5);
    let mut ledger = EnergyLedger::new(&b.model, &q0, &qd0).unwrap();
    let (mut q, mut qd, mut tau) = (vec![0.0; 2], vec![0.0; 2], vec![0.0; 2]);
    let mut worst: f64 = 0.0;
    for k in 0..1000 {
        w.joint_positions(&mut q);
        torques.at(&b.model, k as f64 * dt, &q, &mut tau);
        w.step(&tau).unwrap();
        w.joint_positions(&mut q);
        w.joint_velocities(&mut qd);
        worst = worst.max(ledger.record(&b.model, &tau, &q, &qd).unwrap().abs());
    }
    eprintln!("RR energy bookkeeping 1 s at 1 ms: max |E − E0 − W| = {worst:.3e} J (W = {:.3} J)", ledger.work());
    assert!(worst < 0.1 * ledger.work().abs().max(1.0));
}
