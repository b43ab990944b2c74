//! The Puma 560 computed-torque rig shared by the determinism test and the
//! `step` bench: adjusted puma560 with a ball hand, encoders, a noisy force
//! sensor, optionally a wall 1 mm in front of the hand at qn, and
//! mechanics::control::JointComputedTorque at 1 kHz.

use mechanics::chain::builtins::{puma560, PUMA560_QN};
use mechanics::chain::Model;
use mechanics::control::{Controller, JointComputedTorque, Reference, SensedState};
use mechanics::kinematics::jacobian;
use nalgebra::{Isometry3, Vector3};
use sim::{
    Adc, ActuatorBank, ArmSpec, ArmWorld, BuildOptions, Encoder, ForceSensor, HandShape, HandSpec, JointSensors,
    Material, Rig, StepOptions, VelocitySource,
};

/// The `step_ct` bench cases (criterion's `sim/benches/step.rs` and
/// `tools/reference_benches/ours`): name, wall push, engine integrator — the
/// twin's default (Euler, MuJoCo's scheme), then the midpoint and rapier's
/// implicit-Coriolis ones (issue 19).
pub const STEP_CT_CASES: [(&str, bool, sim::Integrator); 6] = [
    ("puma560_free", false, sim::Integrator::Euler),
    ("puma560_wall", true, sim::Integrator::Euler),
    ("puma560_free_midpoint", false, sim::Integrator::Midpoint),
    ("puma560_wall_midpoint", true, sim::Integrator::Midpoint),
    ("puma560_free_semi_implicit", false, sim::Integrator::SemiImplicit),
    ("puma560_wall_semi_implicit", true, sim::Integrator::SemiImplicit),
];

/// Everything one control tick needs (preallocated).
pub struct PumaCt {
    pub rig: Rig,
    pub model: Model,
    pub kin: mechanics::chain::Data,
    pub ct: JointComputedTorque,
    pub sensed: SensedState,
    pub reference: Reference,
    pub tau: Vec<f64>,
    pub push: f64,
    pub k: usize,
}

pub fn puma_ct(wall: bool) -> PumaCt {
    let hand = HandSpec { shape: HandShape::Ball { radius: 0.03 }, material: Material { friction: 0.5, restitution: 0.0 } };
    let b = ArmSpec::from_model(&puma560(), &BuildOptions { hand: Some(hand), ..BuildOptions::default() }).unwrap();
    let q0 = PUMA560_QN.to_vec();
    let mut w = ArmWorld::new(&b.spec, StepOptions { dt: 1e-3, substeps: 1 }, &q0, &[0.0; 6]).unwrap();
    if wall {
        let p = w.hand_pose().translation.vector;
        let face = p.x + 0.03 + 1e-3;
        w.add_static_box(&Isometry3::translation(face + 0.05, p.y, p.z), &Vector3::new(0.05, 0.3, 0.3), Material::default());
    }
    let enc = Encoder::new(1000, 4, 50.0).unwrap();
    let sensors = JointSensors::new(vec![Some(enc); 6], VelocitySource::Engine);
    let adc = Adc::new(16, 200.0, 0.05).unwrap();
    let madc = Adc::new(16, 20.0, 0.005).unwrap();
    let fs = ForceSensor::new(Some(adc), Some(madc), 42);
    let rig = Rig::new(w, ActuatorBank::ideal(6), sensors, Some(fs), None, 1).unwrap();
    let model = b.model;
    PumaCt {
        rig,
        kin: model.create_data(),
        ct: JointComputedTorque::critically_damped(model.clone(), 20.0).unwrap(),
        model,
        sensed: SensedState::new(6),
        reference: Reference::zeros(6),
        tau: vec![0.0; 6],
        push: if wall { 20.0 } else { 0.0 },
        k: 0,
    }
}

/// The bench state: [`puma_ct`] stepped by `integrator`, after 300 ticks (0.3 s;
/// with the wall, the hand pressing it). Every `step_ct` / `step_engine` bench
/// starts here.
pub fn puma_ct_warm(wall: bool, integrator: sim::Integrator) -> PumaCt {
    let mut p = puma_ct(wall);
    p.rig.world.set_integrator(integrator);
    for _ in 0..300 {
        p.tick();
    }
    p
}

impl PumaCt {
    /// One 1 kHz tick: reference, CT torque (+ Jᵀ f push toward the wall), rig tick.
    pub fn tick(&mut self) {
        let t = self.k as f64 * 1e-3;
        self.k += 1;
        let (s, c) = (2.0 * t).sin_cos();
        for i in 0..6 {
            let a = if self.push > 0.0 { 0.0 } else { 0.2 };
            self.reference.joint.q[i] = PUMA560_QN[i] + a * s;
            self.reference.joint.qd[i] = 2.0 * a * c;
            self.reference.joint.qdd[i] = -4.0 * a * s;
        }
        let r = self.rig.readings();
        self.sensed.t = t;
        self.sensed.q.copy_from_slice(&r.q);
        self.sensed.qd.copy_from_slice(&r.qd);
        self.ct.update(1e-3, &self.sensed, &self.reference, &mut self.tau).unwrap();
        if self.push > 0.0 {
            let j = jacobian(&self.model, &mut self.kin, &r.q).unwrap();
            for i in 0..6 {
                self.tau[i] += j[(0, i)] * self.push;
            }
        }
        self.rig.tick(&self.tau, None).unwrap();
    }
}
