//! `[hardware]`: the §1 controller hardware chain of a scene (any mechanism) —
//! driver amplifiers (torque / velocity / position type with their inner
//! loops and effort limits), D/A converters and encoders with a pulse
//! counter — and the [`CommandAdapter`] that hands a law's output to the
//! drivers. Absent keys mean ideal parts: a torque driver of unit gain, no
//! D/A, exact joint angles and the engine's joint velocities. The hand force
//! sensor (`[force_sensor]`) and the abnormal-stop limits (`[safety]`) are
//! built here too, so every run has the same chain ([`sim::Rig`]).

use mechanics::control::{CommandKind, SensedState};
use serde::Deserialize;
use sim::actuators::{Actuator, ActuatorBank, Dac, Driver, DriverMode};
use sim::safety::{Maintenance, SafetyLimits};
use sim::{Plant, Rig};
use sim::sensors::{Adc, Encoder, ForceSensor, JointSensors, VelocitySource};

use crate::error::SceneError;
use crate::scene::{ForceSensorSpec, Safety};

/// `[hardware]` (SPEC §1). Per-joint values are lists of 1 entry (every
/// joint) or n entries.
#[derive(Debug, Clone, Default, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Hardware {
    /// `[hardware.driver]`: amplifier type and inner-loop gains (absent: ideal torque drivers).
    #[serde(default)]
    pub driver: Option<DriverSpec>,
    /// `[hardware.dac]`: D/A converter between controller and drivers (absent: none).
    #[serde(default)]
    pub dac: Option<DacSpec>,
    /// `[hardware.encoder]`: joint encoders read by a pulse counter (absent: exact angles).
    #[serde(default)]
    pub encoder: Option<EncoderSpec>,
}

/// `[hardware.driver]`: §1 driver amplifier of every joint.
#[derive(Debug, Clone, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct DriverSpec {
    /// `"torque"` (τ = gain · u, u in N·m), `"velocity"` (PI inner loop
    /// τ = kv (u − q̇) + ki ∫(u − q̇) dt, u in rad/s) or `"position"` (PD
    /// inner loop τ = kp (u − q) − kd q̇, u in rad).
    #[serde(rename = "type")]
    pub kind: String,
    /// Torque type: torque per command unit [N·m per N·m] (default 1).
    pub gain: Option<Vec<f64>>,
    /// Velocity type: proportional gain [N·m·s/rad] (required).
    pub kv: Option<Vec<f64>>,
    /// Velocity type: integral gain [N·m/rad] (default 0).
    pub ki: Option<Vec<f64>>,
    /// Position type: stiffness [N·m/rad] (required).
    pub kp: Option<Vec<f64>>,
    /// Position type: damping [N·m·s/rad] (default 0).
    pub kd: Option<Vec<f64>>,
    /// Saturation |τ| ≤ effort_limit [N·m] (default: none).
    pub effort_limit: Option<Vec<f64>>,
}

/// `[hardware.dac]`: §1 D/A converter of every joint's command.
#[derive(Debug, Clone, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct DacSpec {
    /// Resolution \[bits\], 2…32.
    pub bits: u32,
    /// Full scale ± [command units: N·m, rad/s or rad by driver type].
    pub range: Vec<f64>,
}

/// `[hardware.encoder]`: §1 incremental encoder + pulse counter of every joint.
#[derive(Debug, Clone, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct EncoderSpec {
    /// Pulses per motor revolution (per channel), ≥ 1.
    pub pulses_per_rev: u32,
    /// Edge decoding 1, 2 or 4 (default 4).
    #[serde(default = "four")]
    pub decoding: u32,
    /// Motor turns per joint turn (default 1).
    pub gear_ratio: Option<Vec<f64>>,
    /// Joint velocity reading: `"difference"` of successive counts over the
    /// control period (default) or `"engine"` (an ideal tachometer).
    #[serde(default = "difference")]
    pub velocity: String,
}

fn four() -> u32 {
    4
}

fn difference() -> String {
    "difference".into()
}

/// Driver types a `[hardware.driver] type` may name.
pub const DRIVER_TYPES: [&str; 3] = ["torque", "velocity", "position"];

/// Expands a 1-or-n list to n entries, or names the field and the rule.
fn per_joint(
    path: &std::path::Path,
    field: &str,
    v: Option<&Vec<f64>>,
    default: f64,
    n: usize,
    rule: fn(f64) -> bool,
    rule_text: &str,
) -> Result<Vec<f64>, SceneError> {
    let out = match v {
        None => vec![default; n],
        Some(v) if v.len() == 1 => vec![v[0]; n],
        Some(v) if v.len() == n => v.clone(),
        Some(v) => return Err(SceneError::invalid(path, field, format!("{v:?}"), format!("needs 1 or {n} entries (one per joint)"))),
    };
    if let Some(x) = out.iter().find(|x| !rule(**x)) {
        return Err(SceneError::invalid(path, field, x, rule_text));
    }
    Ok(out)
}

fn finite_non_negative(x: f64) -> bool {
    x.is_finite() && x >= 0.0
}

fn positive_or_infinite(x: f64) -> bool {
    x > 0.0
}

fn positive(x: f64) -> bool {
    x.is_finite() && x > 0.0
}

/// The hardware chain of one run, built from a scene.
#[derive(Debug, Clone)]
pub struct Chain {
    /// D/A + drivers.
    pub actuators: ActuatorBank,
    /// Encoders and velocity reading.
    pub sensors: JointSensors,
    /// How a law's output becomes the drivers' input.
    pub adapter: CommandAdapter,
    /// The abnormal stop of `[safety]`, if the scene has one ([`Chain::with_safety`]).
    pub maintenance: Option<Maintenance>,
}

impl Chain {
    /// The chain with the abnormal stop `maintenance` ([`maintenance`]).
    pub fn with_safety(mut self, maintenance: Option<Maintenance>) -> Chain {
        self.maintenance = maintenance;
        self
    }

    /// The §1 rig of `plant` with this chain's D/A, drivers, encoders and
    /// abnormal stop (one physics step per control tick, no force sensor):
    /// what the loops of `crate::loops` tick through (`crate::loops::run`).
    pub fn rig<P: Plant>(&self, plant: P) -> Result<Rig<P>, sim::SimError> {
        Rig::new(plant, self.actuators.clone(), self.sensors.clone(), None, self.maintenance.clone(), 1)
    }

    /// What a law sees at time `t` \[s\]: the rig's readings after the last
    /// tick (encoder-quantised joint variables and their velocities).
    pub fn sense<P: Plant>(rig: &Rig<P>, t: f64, sensed: &mut SensedState) {
        let r = rig.readings();
        sensed.t = t;
        sensed.q.copy_from_slice(&r.q);
        sensed.qd.copy_from_slice(&r.qd);
    }
}

impl Hardware {
    /// Checks and builds the chain for `n` joints; errors name `hardware.<field>`.
    pub fn build(&self, path: &std::path::Path, n: usize) -> Result<Chain, SceneError> {
        let sim_err = |field: &str, e: sim::SimError| SceneError::invalid(path, field, "value", e.to_string());
        let mut modes = vec![DriverMode::Torque { gain: 1.0 }; n];
        let mut limits = vec![f64::INFINITY; n];
        if let Some(d) = &self.driver {
            let f = |k: &str| format!("hardware.driver.{k}");
            limits = per_joint(path, &f("effort_limit"), d.effort_limit.as_ref(), f64::INFINITY, n, positive_or_infinite, "must be > 0")?;
            let given = |k: &str, v: &Option<Vec<f64>>| {
                if v.is_some() {
                    Err(SceneError::invalid(path, &f(k), "given", format!("not a gain of a {:?}-type driver", d.kind)))
                } else {
                    Ok(())
                }
            };
            match d.kind.as_str() {
                "torque" => {
                    for (k, v) in [("kv", &d.kv), ("ki", &d.ki), ("kp", &d.kp), ("kd", &d.kd)] {
                        given(k, v)?;
                    }
                    let g = per_joint(path, &f("gain"), d.gain.as_ref(), 1.0, n, positive, "must be finite and > 0")?;
                    modes = g.into_iter().map(|gain| DriverMode::Torque { gain }).collect();
                }
                "velocity" => {
                    for (k, v) in [("gain", &d.gain), ("kp", &d.kp), ("kd", &d.kd)] {
                        given(k, v)?;
                    }
                    let kv = d.kv.as_ref().ok_or_else(|| {
                        SceneError::invalid(path, &f("kv"), "missing", "a velocity-type driver needs its loop gain kv [N·m·s/rad]")
                    })?;
                    let kv = per_joint(path, &f("kv"), Some(kv), 0.0, n, positive, "must be finite and > 0")?;
                    let ki = per_joint(path, &f("ki"), d.ki.as_ref(), 0.0, n, finite_non_negative, "must be finite and >= 0")?;
                    modes = kv.into_iter().zip(ki).map(|(kv, ki)| DriverMode::Velocity { kv, ki }).collect();
                }
                "position" => {
                    for (k, v) in [("gain", &d.gain), ("kv", &d.kv), ("ki", &d.ki)] {
                        given(k, v)?;
                    }
                    let kp = d.kp.as_ref().ok_or_else(|| {
                        SceneError::invalid(path, &f("kp"), "missing", "a position-type driver needs its loop stiffness kp [N·m/rad]")
                    })?;
                    let kp = per_joint(path, &f("kp"), Some(kp), 0.0, n, positive, "must be finite and > 0")?;
                    let kd = per_joint(path, &f("kd"), d.kd.as_ref(), 0.0, n, finite_non_negative, "must be finite and >= 0")?;
                    modes = kp.into_iter().zip(kd).map(|(kp, kd)| DriverMode::Position { kp, kd }).collect();
                }
                other => {
                    return Err(SceneError::invalid(path, &f("type"), format!("{other:?}"), format!("one of {}", DRIVER_TYPES.join(", "))))
                }
            }
        }
        let dacs: Vec<Option<Dac>> = match &self.dac {
            None => vec![None; n],
            Some(d) => {
                if !(2..=32).contains(&d.bits) {
                    return Err(SceneError::invalid(path, "hardware.dac.bits", d.bits, "must be in 2..=32"));
                }
                let r = per_joint(path, "hardware.dac.range", Some(&d.range), 0.0, n, positive, "must be finite and > 0")?;
                let mut v = Vec::with_capacity(n);
                for x in r {
                    v.push(Some(Dac::new(d.bits, x).map_err(|e| sim_err("hardware.dac", e))?));
                }
                v
            }
        };
        let mut actuators = Vec::with_capacity(n);
        for i in 0..n {
            let driver = Driver::new(modes[i], limits[i]).map_err(|e| sim_err("hardware.driver", e))?;
            actuators.push(Actuator { dac: dacs[i], driver });
        }
        let sensors = match &self.encoder {
            None => JointSensors::exact(n),
            Some(e) => {
                let velocity = match e.velocity.as_str() {
                    "difference" => VelocitySource::Difference,
                    "engine" => VelocitySource::Engine,
                    other => {
                        return Err(SceneError::invalid(
                            path,
                            "hardware.encoder.velocity",
                            format!("{other:?}"),
                            "one of difference, engine",
                        ))
                    }
                };
                let gear = per_joint(path, "hardware.encoder.gear_ratio", e.gear_ratio.as_ref(), 1.0, n, positive, "must be finite and > 0")?;
                let mut enc = Vec::with_capacity(n);
                for g in gear {
                    enc.push(Some(Encoder::new(e.pulses_per_rev, e.decoding, g).map_err(|x| sim_err("hardware.encoder", x))?));
                }
                JointSensors::new(enc, velocity)
            }
        };
        Ok(Chain { actuators: ActuatorBank::new(actuators), sensors, adapter: CommandAdapter { modes }, maintenance: None })
    }

    /// The chain for the actuated joints `joints` with the abnormal stop of
    /// `safety` (checked against what those joints allow; errors name
    /// `hardware.<key>` or `safety.<key>`): the one way every scene kind
    /// builds its §1 chain.
    pub fn chain(&self, path: &std::path::Path, safety: Option<&Safety>, joints: &ActuatedJoints<'_>) -> Result<Chain, SceneError> {
        let chain = self.build(path, joints.ranges.len())?;
        let Some(s) = safety else { return Ok(chain) };
        s.check(path, joints.ranges, joints.no_ranges, joints.no_hand_force)?;
        let m = maintenance(Some(s), joints.ranges).map_err(|e| SceneError::invalid(path, "safety", "table", e.to_string()))?;
        Ok(chain.with_safety(m))
    }

    /// Whether every part is ideal (nothing given).
    pub fn is_ideal(&self) -> bool {
        self.driver.is_none() && self.dac.is_none() && self.encoder.is_none()
    }
}

/// The §1 hand force sensor of `[force_sensor]` (absent: ideal).
pub fn force_sensor(spec: Option<&ForceSensorSpec>) -> Result<ForceSensor, sim::SimError> {
    Ok(match spec {
        None => ForceSensor::ideal(),
        Some(fs) => {
            let adc = |range: Option<f64>, noise: f64| -> Result<Option<Adc>, sim::SimError> {
                match (fs.bits, range) {
                    (Some(bits), Some(r)) => Ok(Some(Adc::new(bits, r, noise)?)),
                    _ => Ok(None),
                }
            };
            ForceSensor::new(adc(fs.range, fs.noise_std)?, adc(fs.moment_range, 0.0)?, fs.seed)
        }
    })
}

/// Refuses `checks.max_abnormal_stops` in a scene without `[safety]` (of
/// the file `path`): it would count stops that can never happen.
pub fn check_stop_limit(path: &std::path::Path, safety: Option<&Safety>, max_abnormal_stops: Option<f64>) -> Result<(), SceneError> {
    if safety.is_none() && max_abnormal_stops.is_some() {
        return Err(SceneError::invalid(path, "checks.max_abnormal_stops", "set", "counts the stops of [safety]: add a [safety] table or drop the check"));
    }
    Ok(())
}

/// The check `name` (`max_abnormal_stops`, or a §8 variant's `max_abnormal_stops[<variant>]`)
/// on a run's `stops` abnormal stops, in a scene with `[safety]`: at most `allowed` (default
/// 0, so a stop fails the run). `None` without `[safety]`: there is no monitor, so no stop
/// can happen (and [`check_stop_limit`] refuses the key).
pub fn stop_check(name: impl Into<String>, safety: bool, stops: usize, allowed: Option<f64>) -> Option<crate::runner::CheckResult> {
    safety.then(|| crate::runner::CheckResult::new(name, stops as f64, allowed.unwrap_or(0.0), true).with_unit("count"))
}

/// What `[safety]` may watch on a mechanism's actuated joints.
#[derive(Debug, Clone, Copy)]
pub struct ActuatedJoints<'a> {
    /// Position range [lower, upper] of each joint [rad or m] (infinite where it has none).
    pub ranges: &'a [(f64, f64)],
    /// The fix when `joint_limit` is given but no joint has a finite range.
    pub no_ranges: &'a str,
    /// Why `hand_force` is refused, for a mechanism without a hand force sensor.
    pub no_hand_force: Option<&'a str>,
}

/// The position range [lower, upper] [rad or m] of each joint of the arm
/// `model` (infinite where it has no finite limits): what
/// `[safety] joint_limit` watches.
pub fn joint_ranges(model: &mechanics::chain::Model) -> Vec<(f64, f64)> {
    model
        .joints()
        .iter()
        .map(|j| if j.limits.is_bounded() { (j.limits.lower, j.limits.upper) } else { (f64::NEG_INFINITY, f64::INFINITY) })
        .collect()
}

/// The §1 maintenance function of `[safety]` for actuated joints with the
/// position ranges `ranges` ([`joint_ranges`] of an arm; infinite for the
/// joints of the §7 mechanisms) (absent: none); `joint_limit` watches the
/// finite ranges, shrunk by its margin.
pub fn maintenance(spec: Option<&Safety>, ranges: &[(f64, f64)]) -> Result<Option<Maintenance>, sim::SimError> {
    let Some(s) = spec else { return Ok(None) };
    let n = ranges.len();
    let mut lim = SafetyLimits::none(n);
    if let Some(m) = s.joint_limit.and_then(|j| j.margin()) {
        for (i, &(lo, hi)) in ranges.iter().enumerate() {
            if lo.is_finite() && hi.is_finite() {
                lim.position[i] = (lo + m, hi - m);
            }
        }
    }
    if let Some(f) = s.hand_force {
        lim.hand_force = f;
    }
    if let Some(e) = &s.effort {
        lim.effort = e.clone();
    }
    if let Some(v) = &s.velocity {
        lim.velocity = v.clone();
    }
    Ok(Some(Maintenance::new(lim, n)?))
}

/// Hands a law's output to the drivers (SPEC §1). A law whose output is of
/// the drivers' own kind passes through. A torque law on velocity- or
/// position-type drivers sends the set-point whose inner-loop output is the
/// wanted torque at the *sensed* state, using the amplifier's known gains:
/// velocity type u = q̇_s + τ/kv, position type u = q_s + (τ + kd q̇_s)/kp,
/// torque type u = τ/gain. The drivers close their loops on the true state,
/// so encoder quantisation, the differenced velocity, the D/A and a
/// velocity loop's integral action (ki > 0 adds ki ∫ τ/kv) show in the
/// applied torque. A position or velocity law needs drivers of that type.
#[derive(Debug, Clone)]
pub struct CommandAdapter {
    modes: Vec<DriverMode>,
}

impl CommandAdapter {
    /// The command kind the drivers take (all joints have one type).
    pub fn driver_kind(&self) -> CommandKind {
        match self.modes.first() {
            Some(DriverMode::Velocity { .. }) => CommandKind::Velocity,
            Some(DriverMode::Position { .. }) => CommandKind::Position,
            _ => CommandKind::Torque,
        }
    }

    /// Whether a law with output `kind` can drive these drivers.
    pub fn accepts(&self, kind: CommandKind) -> bool {
        kind == CommandKind::Torque || kind == self.driver_kind()
    }

    /// Writes the drivers' input for law output `u` of kind `kind` at the
    /// sensed state `s` into `out` (no allocation).
    pub fn adapt(&self, kind: CommandKind, u: &[f64], s: &SensedState, out: &mut [f64]) {
        for i in 0..out.len() {
            out[i] = match (kind, self.modes[i]) {
                (CommandKind::Torque, DriverMode::Torque { gain: 1.0 }) => u[i],
                (CommandKind::Torque, DriverMode::Torque { gain }) => u[i] / gain,
                (CommandKind::Torque, DriverMode::Velocity { kv, .. }) => s.qd[i] + u[i] / kv,
                (CommandKind::Torque, DriverMode::Position { kp, kd }) => s.q[i] + (u[i] + kd * s.qd[i]) / kp,
                _ => u[i],
            };
        }
    }
}
