//! Shared helpers of the sim integration tests.
#![allow(dead_code)]

use mechanics::chain::{builtins, Model};
use mechanics::dynamics::Dynamics;
use nalgebra::{DMatrix, DVector};
use sim::{ArmSpec, ArmWorld, BuildOptions, BuiltArm, Integrator, OneStepResidual, StepOptions};

/// A builtin built for the engine with default options (adjusted where needed).
pub fn built(name: &str) -> BuiltArm {
    let m = builtins::by_name(name).unwrap_or_else(|| panic!("unknown builtin {name}"));
    ArmSpec::from_model(&m, &BuildOptions::default()).unwrap()
}

/// Test start state per builtin (q0, q̇0).
pub fn start_state(name: &str) -> (Vec<f64>, Vec<f64>) {
    match name {
        "planar_pp" => (vec![0.1, 0.2], vec![0.3, -0.2]),
        "planar_rp" => (vec![0.3, 0.25], vec![1.0, 0.1]),
        "planar_rr" => (vec![0.3, -0.5], vec![1.0, -2.0]),
        "spatial_rrr" => (vec![0.2, 0.5, -0.8], vec![0.5, -0.5, 1.0]),
        "puma560" => (vec![0.1, 0.785, -3.0, 0.2, 0.785, 0.1], vec![0.3, -0.2, 0.4, 0.5, -0.5, 0.6]),
        "panda" => (
            mechanics::chain::builtins::PANDA_QR.to_vec(),
            vec![0.4, -0.3, 0.5, 0.2, -0.6, 0.3, 0.7],
        ),
        _ => panic!("no start state for {name}"),
    }
}

/// g(q) of a model (allocates; tests only).
pub fn gravity(model: &Model, q: &[f64]) -> Vec<f64> {
    let mut d = model.make_data();
    let mut out = DVector::zeros(model.dof());
    model.bias_into(&mut d, q, &vec![0.0; q.len()], &mut out);
    out.as_slice().to_vec()
}

/// Diagonal of M(q).
pub fn mass_diag(model: &Model, q: &[f64]) -> Vec<f64> {
    let mut d = model.make_data();
    let n = model.dof();
    let mut m = DMatrix::zeros(n, n);
    model.mass_matrix_into(&mut d, q, &mut m);
    (0..n).map(|i| m[(i, i)]).collect()
}

/// Random smooth torques: g(q) plus, per joint, three seeded sinusoids of
/// amplitude ≈ M_ii(q0) · 4 rad/s².
pub struct SmoothTorques {
    amp: Vec<f64>,
    freq: Vec<[f64; 3]>,
    phase: Vec<[f64; 3]>,
}

impl SmoothTorques {
    pub fn new(model: &Model, q0: &[f64], seed: u64) -> Self {
        let mut rng = sim::Rng::new(seed);
        let md = mass_diag(model, q0);
        let n = model.dof();
        let mut freq = Vec::new();
        let mut phase = Vec::new();
        for _ in 0..n {
            freq.push([0.0; 3].map(|_: f64| 1.0 + 6.0 * rng.uniform()));
            phase.push([0.0; 3].map(|_: f64| std::f64::consts::TAU * rng.uniform()));
        }
        SmoothTorques { amp: md.iter().map(|m| 4.0 * m / 3.0).collect(), freq, phase }
    }

    pub fn at(&self, model: &Model, t: f64, q: &[f64], tau: &mut [f64]) {
        let g = gravity(model, q);
        for i in 0..tau.len() {
            let s: f64 = (0..3).map(|k| (self.freq[i][k] * t + self.phase[i][k]).sin()).sum();
            tau[i] = g[i] + self.amp[i] * s;
        }
    }
}

/// RMS relative one-step residual over `duration` at `dt` (1 substep), the
/// engine built from `spec`, the residual taken against `model`.
pub fn rms_residual(model: &Model, spec: &ArmSpec, q0: &[f64], qd0: &[f64], dt: f64, duration: f64) -> f64 {
    rms_residual_with(Integrator::SemiImplicit, model, spec, q0, qd0, dt, duration)
}

/// [`rms_residual`] with the engine's joint-space integrator chosen.
pub fn rms_residual_with(
    integrator: Integrator,
    model: &Model,
    spec: &ArmSpec,
    q0: &[f64],
    qd0: &[f64],
    dt: f64,
    duration: f64,
) -> f64 {
    let n = model.dof();
    let mut w = ArmWorld::new(spec, StepOptions { dt, substeps: 1 }, q0, qd0).unwrap();
    w.set_integrator(integrator);
    let mut res = OneStepResidual::new(model);
    let torques = SmoothTorques::new(model, q0, 7);
    let (mut q, mut qd, mut qd1, mut tau) = (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let steps = (duration / dt).round() as usize;
    let mut sum = 0.0;
    for k in 0..steps {
        w.joint_positions(&mut q);
        w.joint_velocities(&mut qd);
        torques.at(model, k as f64 * dt, &q, &mut tau);
        w.step(&tau).unwrap();
        w.joint_velocities(&mut qd1);
        sum += res.sample(model, &q, &qd, &tau, &qd1, dt).unwrap().relative.powi(2);
    }
    (sum / steps as f64).sqrt()
}
