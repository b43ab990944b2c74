//! The closed loops of the non-serial mechanisms on their `sim` twins, one
//! control tick per physics step, all driven by the one loop [`run`]:
//! sense (the `[hardware]` encoders, [`crate::hardware::Chain::sense`]) →
//! control ([`ClosedLoop::control`], the mechanism's law) → actuate + step +
//! sense (the one tick function of every mechanism, `sim::Rig::tick`, on the
//! twin's `sim::Plant`, [`crate::hardware::Chain::tick_torques`]) → record
//! ([`ClosedLoop::record`]) → observe. The serial-arm loops of `runner` and
//! `contact` tick through the same `sim::Rig`. `sim` keeps the physics
//! (worlds, torque inputs, measurements); the laws and records live here.
//! Each loop hands every tick's sample to an observer (`run_*_observed`),
//! which the scene runners (`chapter7`, `gripper`) use to record and guard
//! the run as it comes.
//!
//! - [`parallel`]: §7.1 3-RRR circle tracking (IK + PD or computed torque).
//! - [`actuation`]: §8.3 3-RRR with actuated elbows (minimum norm, internal
//!   force, preload against a backlash band).
//! - [`wire`]: §7.3 wire body on a figure eight (tension distribution).
//! - [`gripper`]: §7.2 two-finger gripper, grasp and lift (force control).

pub mod actuation;
pub mod gripper;
pub mod parallel;
pub mod wire;

use std::ops::ControlFlow;

use mechanics::control::SensedState;
use sim::{Plant, Rig, SimError};

use crate::hardware::Chain;

/// A mechanism's closed loop as the one loop [`run`] drives it: its law on
/// the sensed joint state and its record of each tick.
pub trait ClosedLoop {
    /// The twin.
    type Plant: Plant;
    /// One tick's record (the state at the end of the step).
    type Sample;
    /// The law at time `t` \[s\]: efforts `tau` [N·m or N] of the actuated
    /// joints from what the encoders read (`sensed`). `plant` is there only
    /// for what a mechanism measures besides its joints (the gripper's object
    /// tracker) and for loads it applies to its environment.
    fn control(&mut self, t: f64, sensed: &SensedState, plant: &mut Self::Plant, tau: &mut [f64]) -> Result<(), SimError>;
    /// The record of the tick that started at `t` \[s\], after the step: the
    /// law saw `sensed` and commanded `tau`.
    fn record(&mut self, t: f64, sensed: &SensedState, tau: &[f64], plant: &Self::Plant) -> Result<Self::Sample, SimError>;
}

/// The one loop of every §7/§8.3 mechanism: `ticks` control ticks of `dt`
/// \[s\] on `rig` through `chain` (module doc); each tick's sample goes to
/// `observe`, and `ControlFlow::Break` ends the run after that tick.
/// Allocates its buffers once.
pub fn run<L: ClosedLoop>(
    lp: &mut L,
    rig: &mut Rig<L::Plant>,
    chain: &Chain,
    dt: f64,
    ticks: usize,
    observe: &mut dyn FnMut(&L::Sample) -> ControlFlow<()>,
) -> Result<(), SimError> {
    let n = rig.world.dof();
    let mut sensed = SensedState::new(n);
    let (mut tau, mut input) = (vec![0.0; n], vec![0.0; n]);
    for k in 0..ticks {
        let t = k as f64 * dt;
        Chain::sense(rig, t, &mut sensed);
        lp.control(t, &sensed, &mut rig.world, &mut tau)?;
        chain.tick_torques(rig, &tau, &sensed, &mut input)?;
        let sample = lp.record(t, &sensed, &tau, &rig.world)?;
        if observe(&sample).is_break() {
            break;
        }
    }
    Ok(())
}
