//! §1 the controller-to-joint hardware chain: an optional D/A converter
//! (bits, ±range, saturation) feeding a driver amplifier of **torque-**,
//! **velocity-** or **position-control type**, each with its own inner loop,
//! gains, effort limit and saturation.
//!
//! The controller's command is in the driver's input units: N·m (or N) for a
//! torque-type driver, rad/s (m/s) for velocity type, rad (m) for position
//! type. The D/A, when present, quantises and saturates that command (its
//! range is in the same units). The drivers' inner loops run at the physics
//! rate on the motor's own feedback (the true joint state: an analogue
//! tachometer/servo loop), the command being held over a control tick.

use crate::error::SimError;

/// §1 D/A converter: `bits`-bit two's-complement codes spanning ±`range`
/// (command units); output = code · LSB with LSB = range / 2^(bits−1), code
/// rounded to nearest and saturated to [−2^(bits−1), 2^(bits−1) − 1].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dac {
    /// Resolution \[bits\], 1…32.
    pub bits: u32,
    /// Full-scale range ± [command units].
    pub range: f64,
}

impl Dac {
    /// Checks bits ∈ 1…32 and range > 0.
    pub fn new(bits: u32, range: f64) -> Result<Dac, SimError> {
        if !(1..=32).contains(&bits) {
            return Err(SimError::InvalidOption { name: "dac.bits", value: bits as f64, rule: "must be in 1..=32" });
        }
        if !(range.is_finite() && range > 0.0) {
            return Err(SimError::InvalidOption { name: "dac.range", value: range, rule: "must be > 0" });
        }
        Ok(Dac { bits, range })
    }

    /// One code step [command units].
    pub fn lsb(&self) -> f64 {
        self.range / (1u64 << (self.bits - 1)) as f64
    }

    /// Largest output (the top code) [command units].
    pub fn max_output(&self) -> f64 {
        self.lsb() * ((1u64 << (self.bits - 1)) as f64 - 1.0)
    }

    /// Converts a command: round to the nearest code, saturate at the range.
    pub fn convert(&self, u: f64) -> f64 {
        let half = (1u64 << (self.bits - 1)) as f64;
        let code = if u.is_nan() { 0.0 } else { (u / self.lsb()).round().clamp(-half, half - 1.0) };
        code * self.lsb()
    }
}

/// §1 driver-amplifier type and its inner-loop gains.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DriverMode {
    /// Torque (current) control: τ = gain · u.
    Torque {
        /// Torque per command unit (1 when the command is in N·m or N).
        gain: f64,
    },
    /// Velocity control with a PI inner loop: τ = kv (u − q̇) + ki ∫(u − q̇) dt
    /// (u in rad/s or m/s; integration stops while saturated: anti-windup).
    Velocity {
        /// Proportional gain [N·m·s/rad or N·s/m].
        kv: f64,
        /// Integral gain [N·m/rad or N/m].
        ki: f64,
    },
    /// Position control with a PD inner loop: τ = kp (u − q) − kd q̇ (u in rad or m).
    Position {
        /// Stiffness [N·m/rad or N/m].
        kp: f64,
        /// Damping [N·m·s/rad or N·s/m].
        kd: f64,
    },
}

/// §1 a driver amplifier: mode, effort limit (saturation) and the inner-loop state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Driver {
    /// Type and gains.
    pub mode: DriverMode,
    /// Saturation |τ| ≤ effort_limit [N·m or N] (∞ for none).
    pub effort_limit: f64,
    integral: f64,
}

/// Output of one driver evaluation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DriverOutput {
    /// What the inner loop asked for before saturation [N·m or N].
    pub demanded: f64,
    /// What the driver applies after saturation [N·m or N].
    pub applied: f64,
}

impl Driver {
    /// A driver; gains and the limit must be finite and ≥ 0 (limit > 0, ∞ allowed).
    pub fn new(mode: DriverMode, effort_limit: f64) -> Result<Driver, SimError> {
        let gains: [(&'static str, f64); 2] = match mode {
            DriverMode::Torque { gain } => [("driver.gain", gain), ("driver.gain", gain)],
            DriverMode::Velocity { kv, ki } => [("driver.kv", kv), ("driver.ki", ki)],
            DriverMode::Position { kp, kd } => [("driver.kp", kp), ("driver.kd", kd)],
        };
        for (name, g) in gains {
            if !(g.is_finite() && g >= 0.0) {
                return Err(SimError::InvalidOption { name, value: g, rule: "must be finite and ≥ 0" });
            }
        }
        if !(effort_limit > 0.0) {
            return Err(SimError::InvalidOption { name: "driver.effort_limit", value: effort_limit, rule: "must be > 0" });
        }
        Ok(Driver { mode, effort_limit, integral: 0.0 })
    }

    /// A torque-type driver with unit gain and no effort limit (the ideal actuator).
    pub fn ideal_torque() -> Driver {
        Driver { mode: DriverMode::Torque { gain: 1.0 }, effort_limit: f64::INFINITY, integral: 0.0 }
    }

    /// One inner-loop evaluation for command `u`, joint state (q, q̇) and the
    /// inner-loop period `dt` \[s\].
    pub fn output(&mut self, u: f64, q: f64, qd: f64, dt: f64) -> DriverOutput {
        let demanded = match self.mode {
            DriverMode::Torque { gain } => gain * u,
            DriverMode::Velocity { kv, ki } => {
                let e = u - qd;
                let t = kv * e + ki * (self.integral + e * dt);
                if t.abs() <= self.effort_limit {
                    self.integral += e * dt;
                }
                t
            }
            DriverMode::Position { kp, kd } => kp * (u - q) - kd * qd,
        };
        let applied = demanded.clamp(-self.effort_limit, self.effort_limit);
        DriverOutput { demanded, applied }
    }

    /// Clears the inner-loop state (integrator).
    pub fn reset(&mut self) {
        self.integral = 0.0;
    }
}

/// One joint's actuator: optional D/A, then the driver.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Actuator {
    /// D/A converter between controller and driver, if any.
    pub dac: Option<Dac>,
    /// The driver amplifier.
    pub driver: Driver,
}

impl Actuator {
    /// An ideal torque actuator (no D/A, unit gain, no limit).
    pub fn ideal() -> Actuator {
        Actuator { dac: None, driver: Driver::ideal_torque() }
    }
}

/// The actuators of all n joints, with the driver-output cut used by the
/// abnormal stop (§1 maintenance function). Allocation-free per call.
#[derive(Debug, Clone, PartialEq)]
pub struct ActuatorBank {
    /// One actuator per joint, joint 1…n.
    pub actuators: Vec<Actuator>,
    enabled: bool,
    demanded: Vec<f64>,
    converted: Vec<f64>,
}

impl ActuatorBank {
    /// A bank of the given actuators, enabled.
    pub fn new(actuators: Vec<Actuator>) -> ActuatorBank {
        let n = actuators.len();
        ActuatorBank { actuators, enabled: true, demanded: vec![0.0; n], converted: vec![0.0; n] }
    }

    /// n ideal torque actuators.
    pub fn ideal(n: usize) -> ActuatorBank {
        ActuatorBank::new(vec![Actuator::ideal(); n])
    }

    /// Number of joints.
    pub fn len(&self) -> usize {
        self.actuators.len()
    }

    /// Whether the bank has no actuator.
    pub fn is_empty(&self) -> bool {
        self.actuators.is_empty()
    }

    /// Whether the driver outputs are live (false after an abnormal stop).
    pub fn enabled(&self) -> bool {
        self.enabled
    }

    /// Cuts (false) or restores (true) every driver output; restoring also
    /// clears the inner-loop integrators.
    pub fn set_enabled(&mut self, on: bool) {
        if on && !self.enabled {
            for a in &mut self.actuators {
                a.driver.reset();
            }
        }
        self.enabled = on;
    }

    /// Passes each command through its D/A (once per control tick): the held
    /// driver inputs are then [`ActuatorBank::converted`].
    pub fn latch(&mut self, command: &[f64]) {
        for (i, a) in self.actuators.iter().enumerate() {
            self.converted[i] = match a.dac {
                Some(d) => d.convert(command[i]),
                None => command[i],
            };
        }
    }

    /// The driver inputs after the D/A, as latched by [`ActuatorBank::latch`].
    pub fn converted(&self) -> &[f64] {
        &self.converted
    }

    /// The inner loops' demanded torques (before saturation) of the last [`ActuatorBank::drive`].
    pub fn demanded(&self) -> &[f64] {
        &self.demanded
    }

    /// Runs every driver on the latched inputs at joint state (q, q̇) with
    /// inner-loop period `dt`, writing the applied torques into `tau`
    /// (all zero when the outputs are cut).
    pub fn drive(&mut self, q: &[f64], qd: &[f64], dt: f64, tau: &mut [f64]) {
        for (i, a) in self.actuators.iter_mut().enumerate() {
            let o = a.driver.output(self.converted[i], q[i], qd[i], dt);
            self.demanded[i] = o.demanded;
            tau[i] = if self.enabled { o.applied } else { 0.0 };
        }
    }
}
