//! §1 maintenance function: the abnormal stop. Configurable limits (joint
//! range, joint speed, effort, hand force, tracking error); when one is
//! exceeded the driver outputs are cut and the event is logged with its time
//! and cause. The check is latched: the first event stays until
//! [`Maintenance::reset`].

use std::fmt;

use crate::error::SimError;

/// Limits watched by the maintenance function (∞ / empty where none).
#[derive(Debug, Clone, PartialEq)]
pub struct SafetyLimits {
    /// Joint range [lower, upper] per joint [rad or m].
    pub position: Vec<(f64, f64)>,
    /// Largest |q̇| per joint [rad/s or m/s].
    pub velocity: Vec<f64>,
    /// Largest |τ| the drivers are asked for, per joint [N·m or N].
    pub effort: Vec<f64>,
    /// Largest hand force magnitude ‖f‖ \[N\].
    pub hand_force: f64,
    /// Largest |q_d − q| per joint [rad or m].
    pub tracking_error: Vec<f64>,
}

impl SafetyLimits {
    /// No limits for n joints.
    pub fn none(n: usize) -> SafetyLimits {
        SafetyLimits {
            position: vec![(f64::NEG_INFINITY, f64::INFINITY); n],
            velocity: vec![f64::INFINITY; n],
            effort: vec![f64::INFINITY; n],
            hand_force: f64::INFINITY,
            tracking_error: vec![f64::INFINITY; n],
        }
    }

    /// The model's own joint limits (position, velocity, effort; §3 conventions).
    pub fn from_model(model: &mechanics::chain::Model) -> SafetyLimits {
        let mut s = SafetyLimits::none(model.dof());
        for (i, j) in model.joints().iter().enumerate() {
            s.position[i] = (j.limits.lower, j.limits.upper);
            s.velocity[i] = j.limits.velocity;
            s.effort[i] = j.limits.effort;
        }
        s
    }

    fn check_len(&self, n: usize) -> Result<(), SimError> {
        for (what, got) in [
            ("safety.position", self.position.len()),
            ("safety.velocity", self.velocity.len()),
            ("safety.effort", self.effort.len()),
            ("safety.tracking_error", self.tracking_error.len()),
        ] {
            if got != n {
                return Err(SimError::WrongLength { what, got, expected: n });
            }
        }
        Ok(())
    }
}

/// Why the abnormal stop fired. Joint indices are 1-based.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StopCause {
    /// Joint left its range.
    Position {
        /// Joint (1-based).
        joint: usize,
        /// Measured q [rad or m].
        value: f64,
        /// Lower limit.
        lower: f64,
        /// Upper limit.
        upper: f64,
    },
    /// Joint too fast.
    Velocity {
        /// Joint (1-based).
        joint: usize,
        /// Measured q̇.
        value: f64,
        /// Limit.
        limit: f64,
    },
    /// Driver asked for too much torque.
    Effort {
        /// Joint (1-based).
        joint: usize,
        /// Demanded τ.
        value: f64,
        /// Limit.
        limit: f64,
    },
    /// Hand force too large.
    HandForce {
        /// Measured ‖f‖ \[N\].
        value: f64,
        /// Limit \[N\].
        limit: f64,
    },
    /// Tracking error too large.
    TrackingError {
        /// Joint (1-based).
        joint: usize,
        /// |q_d − q|.
        value: f64,
        /// Limit.
        limit: f64,
    },
}

/// One abnormal-stop event.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StopEvent {
    /// Simulated time \[s\].
    pub time: f64,
    /// Cause.
    pub cause: StopCause,
}

impl fmt::Display for StopEvent {
    /// e.g. `t = 0.1230 s: abnormal stop, joint 2 velocity -3.20000 outside ±3`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.describe(&[]))
    }
}

impl StopEvent {
    /// The event in words, the joint named from `names` (the model's joint
    /// names, base to tip) when there is one: e.g. `t = 0.1230 s: abnormal
    /// stop, joint 2 (shoulder_lift_joint) position 1.60000 outside
    /// [-1.50000, 1.50000]`.
    pub fn describe(&self, names: &[String]) -> String {
        let joint = |j: usize| match names.get(j.wrapping_sub(1)) {
            Some(n) => format!("joint {j} ({n})"),
            None => format!("joint {j}"),
        };
        let what = match self.cause {
            StopCause::Position { joint: j, value, lower, upper } => {
                format!("{} position {value:.5} outside [{lower:.5}, {upper:.5}]", joint(j))
            }
            // Signed values against a symmetric band: `-3.20000 outside ±3`, not `-3.2 > 3`.
            StopCause::Velocity { joint: j, value, limit } => format!("{} velocity {value:.5} outside ±{limit}", joint(j)),
            StopCause::Effort { joint: j, value, limit } => format!("{} effort {value:.5} outside ±{limit}", joint(j)),
            StopCause::HandForce { value, limit } => format!("hand force {value:.5} N > {limit} N"),
            StopCause::TrackingError { joint: j, value, limit } => format!("{} tracking error {value:.5} > {limit}", joint(j)),
        };
        format!("t = {:.4} s: abnormal stop, {what}", self.time)
    }
}

/// What the monitor sees at one check.
#[derive(Debug, Clone, Copy)]
pub struct Observation<'a> {
    /// Simulated time \[s\].
    pub time: f64,
    /// Measured q.
    pub q: &'a [f64],
    /// Measured q̇.
    pub qd: &'a [f64],
    /// Torques demanded of the drivers.
    pub effort: &'a [f64],
    /// Measured hand force magnitude \[N\].
    pub hand_force: f64,
    /// Reference q_d, if the controller follows one.
    pub reference: Option<&'a [f64]>,
}

/// §1 the maintenance monitor: checks the limits, latches the first event.
#[derive(Debug, Clone, PartialEq)]
pub struct Maintenance {
    /// The limits.
    pub limits: SafetyLimits,
    event: Option<StopEvent>,
}

impl Maintenance {
    /// A monitor for n joints; errors if a limit list has the wrong length.
    pub fn new(limits: SafetyLimits, n: usize) -> Result<Maintenance, SimError> {
        limits.check_len(n)?;
        Ok(Maintenance { limits, event: None })
    }

    /// The latched event, if the stop has fired.
    pub fn event(&self) -> Option<&StopEvent> {
        self.event.as_ref()
    }

    /// Re-arms the monitor.
    pub fn reset(&mut self) {
        self.event = None;
    }

    /// Checks one observation; returns the new event when one fires now.
    pub fn check(&mut self, o: &Observation) -> Option<StopEvent> {
        if self.event.is_some() {
            return None;
        }
        let l = &self.limits;
        let mut cause = None;
        for i in 0..o.q.len() {
            let (lo, hi) = l.position[i];
            if o.q[i] < lo || o.q[i] > hi {
                cause = Some(StopCause::Position { joint: i + 1, value: o.q[i], lower: lo, upper: hi });
            } else if o.qd[i].abs() > l.velocity[i] {
                cause = Some(StopCause::Velocity { joint: i + 1, value: o.qd[i], limit: l.velocity[i] });
            } else if o.effort[i].abs() > l.effort[i] {
                cause = Some(StopCause::Effort { joint: i + 1, value: o.effort[i], limit: l.effort[i] });
            } else if let Some(r) = o.reference {
                let e = (r[i] - o.q[i]).abs();
                if e > l.tracking_error[i] {
                    cause = Some(StopCause::TrackingError { joint: i + 1, value: e, limit: l.tracking_error[i] });
                }
            }
            if cause.is_some() {
                break;
            }
        }
        if cause.is_none() && o.hand_force > l.hand_force {
            cause = Some(StopCause::HandForce { value: o.hand_force, limit: l.hand_force });
        }
        let ev = cause.map(|cause| StopEvent { time: o.time, cause });
        self.event = ev;
        ev
    }
}
