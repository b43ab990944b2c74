//! §1 the simulated controller hardware around a twin: a control tick
//! (e.g. 1 kHz) over one or more physics steps; per physics step the
//! drivers' inner loops turn the held (D/A-converted) command into joint
//! torques; at the end of the tick the encoders, the force sensor and the
//! maintenance monitor are read. The controller sees only
//! [`Rig::readings`], never engine internals. Allocation-free per tick.
//!
//! [`Rig::tick`] is the one tick function of every mechanism: any twin that
//! shows its actuated joints as a [`Plant`] runs through it — the serial arm
//! ([`ArmWorld`]), the §7.1 3-RRR ([`crate::parallel::ParallelWorld`]), its
//! §8.3 six-joint form ([`crate::actuation::RedundantPlant`]), the §7.3 wire
//! body ([`crate::wire::WireWorld`], joints = winches) and the §7.2 gripper
//! ([`crate::gripper::GripperWorld`], joints = finger joints).

use nalgebra::{Isometry3, Vector6};

use crate::actuators::ActuatorBank;
use crate::arm::ArmWorld;
use crate::error::SimError;
use crate::safety::{Maintenance, Observation, StopEvent};
use crate::sensors::{ForceSensor, JointSensors};

/// §1 a twin as the hardware chain sees it: its n actuated joints (variables
/// in rad or m, efforts in N·m or N, in the twin's joint order), advanced one
/// physics step at a time with the efforts held over the step. What a
/// [`Rig`] needs to run the twin; no method may allocate.
pub trait Plant {
    /// Number of actuated joints n.
    fn dof(&self) -> usize;
    /// Physics step \[s\].
    fn dt(&self) -> f64;
    /// Simulated time \[s\].
    fn time(&self) -> f64;
    /// True joint variables [rad or m] into `q` (length n).
    fn joint_positions(&self, q: &mut [f64]);
    /// True joint velocities [rad/s or m/s] into `qd` (length n).
    fn joint_velocities(&self, qd: &mut [f64]);
    /// One physics step with joint efforts `effort` [N·m or N] held over it.
    fn step(&mut self, effort: &[f64]) -> Result<(), SimError>;
    /// The efforts the twin applied over the last step [N·m or N] (after its
    /// own limits, e.g. a wire's max(t, 0)).
    fn applied_efforts(&self) -> &[f64];
    /// Pose of the force-sensed end effector in Σ0, for a twin that has one
    /// (the serial arm's hand); `None` otherwise.
    fn end_effector_pose(&self) -> Option<Isometry3<f64>> {
        None
    }
    /// Contact wrench [f \[N\]; m \[N·m\]] of the end effector on its
    /// environment, about its origin, in Σe (zero without contact or without
    /// an end effector).
    fn end_effector_wrench(&self) -> Vector6<f64> {
        Vector6::zeros()
    }
}

impl Plant for ArmWorld {
    fn dof(&self) -> usize {
        ArmWorld::dof(self)
    }
    fn dt(&self) -> f64 {
        ArmWorld::dt(self)
    }
    fn time(&self) -> f64 {
        ArmWorld::time(self)
    }
    fn joint_positions(&self, q: &mut [f64]) {
        ArmWorld::joint_positions(self, q)
    }
    fn joint_velocities(&self, qd: &mut [f64]) {
        ArmWorld::joint_velocities(self, qd)
    }
    fn step(&mut self, effort: &[f64]) -> Result<(), SimError> {
        ArmWorld::step(self, effort)
    }
    fn applied_efforts(&self) -> &[f64] {
        self.applied_torques()
    }
    fn end_effector_pose(&self) -> Option<Isometry3<f64>> {
        Some(self.hand_pose())
    }
    fn end_effector_wrench(&self) -> Vector6<f64> {
        self.hand_contact_wrench()
    }
}

/// What the controller may read after a tick.
#[derive(Debug, Clone, PartialEq)]
pub struct Readings {
    /// Time at the end of the tick \[s\].
    pub time: f64,
    /// Measured joint variables [rad or m] (encoder-quantised where fitted).
    pub q: Vec<f64>,
    /// Measured joint velocities [rad/s or m/s].
    pub qd: Vec<f64>,
    /// Pulse-counter values.
    pub counts: Vec<i64>,
    /// Hand wrench [f; m] in Σe (after the A/D), zero without a force sensor.
    pub wrench: Vector6<f64>,
    /// Whether the driver outputs are live (false after an abnormal stop).
    pub drives_on: bool,
}

/// §6.3 work done on the arm since the rig was built, summed per physics
/// step: by the joint torques, W_τ = Σ τ·Δq, and by the contacts on the hand,
/// W_c = −Σ (f·Δp + m·Δθ) with (f, m) the hand's contact wrench on the
/// environment (about the hand origin, Σe) and (Δp, Δθ) the hand's
/// displacement and small rotation over the step, in Σe \[J\]. With the arm's
/// E = T + V, E − E0 − W_τ − W_c is the integration drift.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Work {
    /// Work of the applied joint torques/forces \[J\].
    pub torque: f64,
    /// Work of the contact forces on the hand collider \[J\] (negative when
    /// friction dissipates).
    pub contact: f64,
}

/// One physics step as [`Rig::tick_observed`] shows it.
pub struct PhysicsStep<'a, P: Plant = ArmWorld> {
    /// Joint variables at the start of the step [rad or m] (true, not sensed).
    pub q: &'a [f64],
    /// Joint velocities at the start of the step [rad/s or m/s].
    pub qd: &'a [f64],
    /// Joint torques/forces the drivers applied over the step [N·m or N].
    pub tau: &'a [f64],
    /// The world after the step.
    pub world: &'a P,
}

/// A twin (by default the serial arm) plus its hardware chain.
pub struct Rig<P: Plant = ArmWorld> {
    /// The physics world (tests and drawing may look; controllers must not).
    pub world: P,
    /// Actuators (D/A + drivers).
    pub actuators: ActuatorBank,
    /// Joint sensors.
    pub sensors: JointSensors,
    /// Hand force sensor, if fitted.
    pub force_sensor: Option<ForceSensor>,
    /// Maintenance monitor, if fitted.
    pub maintenance: Option<Maintenance>,
    steps_per_tick: usize,
    q: Vec<f64>,
    qd: Vec<f64>,
    tau: Vec<f64>,
    q_after: Vec<f64>,
    work: Work,
    readings: Readings,
    events: Vec<StopEvent>,
}

impl<P: Plant> Rig<P> {
    /// A rig running `steps_per_tick` physics steps per control tick; the
    /// sensors are read once at construction.
    pub fn new(
        world: P,
        actuators: ActuatorBank,
        sensors: JointSensors,
        force_sensor: Option<ForceSensor>,
        maintenance: Option<Maintenance>,
        steps_per_tick: usize,
    ) -> Result<Rig<P>, SimError> {
        let n = world.dof();
        if actuators.len() != n {
            return Err(SimError::WrongLength { what: "actuators", got: actuators.len(), expected: n });
        }
        if sensors.encoders.len() != n {
            return Err(SimError::WrongLength { what: "encoders", got: sensors.encoders.len(), expected: n });
        }
        if steps_per_tick == 0 {
            return Err(SimError::InvalidOption { name: "steps_per_tick", value: 0.0, rule: "must be ≥ 1" });
        }
        let mut rig = Rig {
            world,
            actuators,
            sensors,
            force_sensor,
            maintenance,
            steps_per_tick,
            q: vec![0.0; n],
            qd: vec![0.0; n],
            tau: vec![0.0; n],
            q_after: vec![0.0; n],
            work: Work::default(),
            readings: Readings {
                time: 0.0,
                q: vec![0.0; n],
                qd: vec![0.0; n],
                counts: vec![0; n],
                wrench: Vector6::zeros(),
                drives_on: true,
            },
            events: Vec::with_capacity(4),
        };
        rig.sense(0.0);
        Ok(rig)
    }

    /// A rig with ideal torque actuators and exact sensors (and an ideal
    /// force sensor), one step per tick.
    pub fn ideal(world: P) -> Rig<P> {
        let n = world.dof();
        Rig::new(world, ActuatorBank::ideal(n), JointSensors::exact(n), Some(ForceSensor::ideal()), None, 1)
            .expect("consistent sizes")
    }

    /// Control period \[s\] (physics dt × steps per tick).
    pub fn tick_period(&self) -> f64 {
        self.world.dt() * self.steps_per_tick as f64
    }

    /// The sensor readings after the last tick.
    pub fn readings(&self) -> &Readings {
        &self.readings
    }

    /// Abnormal-stop events so far.
    pub fn events(&self) -> &[StopEvent] {
        &self.events
    }

    /// One control tick: the command (driver input units, see
    /// [`crate::actuators`]) goes through the D/A and is held while the
    /// drivers run for each physics step; then sensors and the maintenance
    /// monitor are read (`reference` = q_d for the tracking-error limit).
    /// Returns the stop event if one fired in this tick.
    pub fn tick(&mut self, command: &[f64], reference: Option<&[f64]>) -> Result<Option<StopEvent>, SimError> {
        self.tick_observed(command, reference, &mut |_| {})
    }

    /// [`Rig::tick`], calling `observe` after every physics step with the
    /// step's start state, the torques applied over it and the world after
    /// it (model-vs-physics residuals, energy books; the observer must not
    /// change the world).
    pub fn tick_observed(
        &mut self,
        command: &[f64],
        reference: Option<&[f64]>,
        observe: &mut dyn FnMut(&PhysicsStep<P>),
    ) -> Result<Option<StopEvent>, SimError> {
        let n = self.world.dof();
        if command.len() != n {
            return Err(SimError::WrongLength { what: "command", got: command.len(), expected: n });
        }
        self.actuators.latch(command);
        let dt = self.world.dt();
        let mut wrench_after = None;
        for _ in 0..self.steps_per_tick {
            self.world.joint_positions(&mut self.q);
            self.world.joint_velocities(&mut self.qd);
            self.actuators.drive(&self.q, &self.qd, dt, &mut self.tau);
            let hand_before = self.world.end_effector_pose();
            self.world.step(&self.tau)?;
            wrench_after = self.meter_work(hand_before.as_ref());
            observe(&PhysicsStep { q: &self.q, qd: &self.qd, tau: &self.tau, world: &self.world });
        }
        let period = self.tick_period();
        // The world is as `meter_work` left it after the last step: its joint
        // read-back (`q_after`) and hand wrench are this tick's true state.
        self.q.copy_from_slice(&self.q_after);
        self.sense_at(period, wrench_after);
        let mut fired = None;
        if let Some(m) = self.maintenance.as_mut() {
            let r = &self.readings;
            let o = Observation {
                time: r.time,
                q: &r.q,
                qd: &r.qd,
                effort: self.actuators.demanded(),
                hand_force: r.wrench.fixed_rows::<3>(0).norm(),
                reference,
            };
            if let Some(ev) = m.check(&o) {
                self.actuators.set_enabled(false);
                self.readings.drives_on = false;
                self.events.push(ev);
                fired = Some(ev);
            }
        }
        Ok(fired)
    }

    /// Work done on the arm so far ([`Work`]).
    pub fn work(&self) -> Work {
        self.work
    }

    /// Adds the last physics step's torque and contact work; returns the end
    /// effector's wrench after the step when it read it.
    fn meter_work(&mut self, hand_before: Option<&Isometry3<f64>>) -> Option<Vector6<f64>> {
        self.world.joint_positions(&mut self.q_after);
        let applied = self.world.applied_efforts();
        for i in 0..self.q.len() {
            self.work.torque += applied[i] * (self.q_after[i] - self.q[i]);
        }
        let hand_before = hand_before?;
        let w = self.world.end_effector_wrench();
        if w != Vector6::zeros() {
            let Some(after) = self.world.end_effector_pose() else { return Some(w) };
            let dp = after.rotation.inverse() * (after.translation.vector - hand_before.translation.vector);
            let dtheta = (hand_before.rotation.inverse() * after.rotation).scaled_axis();
            self.work.contact -= w.fixed_rows::<3>(0).dot(&dp) + w.fixed_rows::<3>(3).dot(&dtheta);
        }
        Some(w)
    }

    fn sense(&mut self, period: f64) {
        self.world.joint_positions(&mut self.q);
        self.sense_at(period, None);
    }

    /// Reads the sensors on the world's current state, `self.q` already
    /// holding its joint variables; `wrench`: the end effector's wrench in
    /// this state when already read.
    fn sense_at(&mut self, period: f64, wrench: Option<Vector6<f64>>) {
        self.world.joint_velocities(&mut self.qd);
        self.sensors.read(&self.q, &self.qd, period);
        let r = &mut self.readings;
        r.time = self.world.time();
        r.q.copy_from_slice(self.sensors.q());
        r.qd.copy_from_slice(self.sensors.qd());
        r.counts.copy_from_slice(self.sensors.counts());
        if let Some(fs) = self.force_sensor.as_mut() {
            let w = wrench.unwrap_or_else(|| self.world.end_effector_wrench());
            r.wrench = *fs.read(&w);
        }
        r.drives_on = self.actuators.enabled();
    }
}
