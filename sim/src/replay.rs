//! SPEC "Model vs physics" (2) trajectory replay and energy bookkeeping.
//!
//! [`Replay`] integrates the analytic model (RK4 or the engine's own
//! semi-implicit Euler, `mechanics::integrate`) from the simulation's initial
//! state under the same applied torques, step by step, and accumulates the
//! RMS / max joint error against the simulated trajectory.
//! [`EnergyLedger`] tracks E = T + V against the work the joint torques did
//! (W = Σ τ·Δq per step), so that energy drift is visible.

use mechanics::dynamics::Dynamics;
use mechanics::energy::{total_energy, EnergyWork, PotentialEnergy};
use mechanics::integrate::{Integrator, IntegratorWork};

use crate::error::SimError;

/// RMS and max joint error of a replay [rad or m].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReplaySummary {
    /// RMS over samples of ‖q_model − q_sim‖.
    pub rms: f64,
    /// Max over samples of ‖q_model − q_sim‖.
    pub max: f64,
    /// Number of samples.
    pub samples: usize,
}

/// Replays applied torques on the analytic model.
pub struct Replay<D: Dynamics> {
    integrator: Integrator,
    data: D::Data,
    work: IntegratorWork,
    q: Vec<f64>,
    qd: Vec<f64>,
    sum2: f64,
    max: f64,
    samples: usize,
}

impl<D: Dynamics> Replay<D> {
    /// Starts at (q0, q̇0) with the given scheme.
    pub fn new(model: &D, integrator: Integrator, q0: &[f64], qd0: &[f64]) -> Replay<D> {
        let n = model.dof();
        Replay {
            integrator,
            data: model.make_data(),
            work: IntegratorWork::new(n),
            q: q0.to_vec(),
            qd: qd0.to_vec(),
            sum2: 0.0,
            max: 0.0,
            samples: 0,
        }
    }

    /// Advances the model by `dt` \[s\] under `tau` (held over the step).
    pub fn step(&mut self, model: &D, tau: &[f64], dt: f64) -> Result<(), SimError> {
        self.integrator
            .step(model, &mut self.data, &mut self.work, dt, &mut self.q, &mut self.qd, tau)
            .map_err(|e| SimError::Model { what: "replay step", reason: e.to_string() })
    }

    /// Records the error against the simulated q after the same step.
    pub fn compare(&mut self, q_sim: &[f64]) -> f64 {
        let e = self.q.iter().zip(q_sim).map(|(a, b)| (a - b).powi(2)).sum::<f64>().sqrt();
        self.sum2 += e * e;
        self.max = self.max.max(e);
        self.samples += 1;
        e
    }

    /// Model state q.
    pub fn q(&self) -> &[f64] {
        &self.q
    }

    /// Model state q̇.
    pub fn qd(&self) -> &[f64] {
        &self.qd
    }

    /// RMS / max error so far.
    pub fn summary(&self) -> ReplaySummary {
        let rms = if self.samples > 0 { (self.sum2 / self.samples as f64).sqrt() } else { 0.0 };
        ReplaySummary { rms, max: self.max, samples: self.samples }
    }
}

/// §6.3 energy bookkeeping: E(t) − E(0) − W(t) where W = Σ τ·Δq is the work
/// of the joint torques (exact for a zero-order-held τ). Without friction or
/// contact it should stay near zero; its size is the integrator's drift.
pub struct EnergyLedger<D: PotentialEnergy> {
    data: D::Data,
    work: EnergyWork,
    e0: f64,
    w: f64,
    q_prev: Vec<f64>,
}

impl<D: PotentialEnergy> EnergyLedger<D> {
    /// Starts at state (q, q̇).
    pub fn new(model: &D, q: &[f64], qd: &[f64]) -> Result<EnergyLedger<D>, SimError> {
        let mut data = model.make_data();
        let mut work = EnergyWork::new(model.dof());
        let e0 = total_energy(model, &mut data, &mut work, q, qd)
            .map_err(|e| SimError::Model { what: "energy", reason: e.to_string() })?;
        Ok(EnergyLedger { data, work, e0, w: 0.0, q_prev: q.to_vec() })
    }

    /// Records one step that applied `tau` and ended in (q, q̇); returns
    /// the drift E − E0 − W \[J\].
    pub fn record(&mut self, model: &D, tau: &[f64], q: &[f64], qd: &[f64]) -> Result<f64, SimError> {
        for i in 0..q.len() {
            self.w += tau[i] * (q[i] - self.q_prev[i]);
        }
        self.q_prev.copy_from_slice(q);
        let e = total_energy(model, &mut self.data, &mut self.work, q, qd)
            .map_err(|e| SimError::Model { what: "energy", reason: e.to_string() })?;
        Ok(e - self.e0 - self.w)
    }

    /// Initial energy E0 \[J\].
    pub fn initial_energy(&self) -> f64 {
        self.e0
    }

    /// Work done by the joint torques so far \[J\].
    pub fn work(&self) -> f64 {
        self.w
    }
}
