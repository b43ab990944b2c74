//! The one loop of every run, [`run`], and the closed loops of the
//! non-serial mechanisms it drives. Per control tick: sense
//! ([`ClosedLoop::sense`]: the `[hardware]` encoders, plus the force sensor
//! where a loop has one) → start-of-tick books and guards
//! ([`ClosedLoop::begin`]) → the law ([`ClosedLoop::control`], on the sensed
//! state only) → driver inputs ([`crate::hardware::CommandAdapter`]) → D/A,
//! driver inner loops and physics step(s) (the one tick function of every
//! mechanism, `sim::Rig::tick_observed`, on the twin's `sim::Plant`; each
//! physics step to [`ClosedLoop::step`]) → sensors and abnormal stop →
//! record ([`ClosedLoop::record`]) → observe. Every scene kind is a
//! `ClosedLoop`: the serial arm's joint-space task (`crate::runner`: model
//! replays and residuals per physics step), its §9 contact task
//! (`crate::contact`: force figures) and its §8 redundancy variants
//! (`crate::redundancy`), and the mechanisms of this folder. `sim` keeps
//! the physics (worlds, torque inputs, measurements); the laws and records
//! live in `scenes`. The loops below hand every tick's sample to an observer
//! (`run_*_observed`), which the scene runners (`chapter7`, `gripper`) use
//! to record and guard the run as it comes.
//!
//! - [`parallel`]: §7.1 3-RRR circle tracking (IK + PD or computed torque),
//!   and the plate's tool pressing a wall (§9 hybrid position/force control).
//! - [`actuation`]: §8.3 3-RRR with actuated elbows (minimum norm, internal
//!   force, preload against a backlash band).
//! - [`wire`]: §7.3 wire body on a figure eight (tension distribution).
//! - [`gripper`]: §7.2 two-finger gripper, grasp and lift (force control).

pub mod actuation;
pub mod laws;
pub mod gripper;
pub mod parallel;
pub mod wire;

use std::ops::ControlFlow;
use std::sync::RwLock;

use mechanics::control::{CommandKind, SensedState};
use sim::{Plant, PhysicsStep, Rig, SimError, StopEvent};

use crate::hardware::{Chain, CommandAdapter};

/// Time logged after an abnormal stop before a run ends \[s\] (shows the
/// cut drivers): the contact task and every loop of this folder
/// ([`ClosedLoop::begin`]'s default) coast this long.
pub const STOP_COAST: f64 = 0.05;

/// Whether the coast after `rig`'s first abnormal stop is over at time `t`
/// \[s\] ([`STOP_COAST`] after the stop, to the nearest tick): the run ends there.
pub fn coast_over<P: Plant>(rig: &Rig<P>, t: f64) -> bool {
    rig.events().first().is_some_and(|stop| t + 0.5 * rig.tick_period() >= stop.time + STOP_COAST)
}

/// A mechanism's closed loop as the one loop [`run`] drives it: what it
/// senses, its law on the sensed state, and its record of each tick. Only
/// [`ClosedLoop::control`] and [`ClosedLoop::record`] are required; the
/// other hooks default to a torque law on the encoder readings that keeps no
/// books between ticks.
pub trait ClosedLoop {
    /// The twin.
    type Plant: Plant;
    /// One tick's record (the state at the end of the step).
    type Sample;
    /// What a law, a record or a guard of this loop fails with.
    type Error;

    /// What the law's output `u` is (joint torques unless the law says
    /// otherwise, e.g. joint velocities for a velocity-type driver); the
    /// hardware chain's [`CommandAdapter`] turns it into driver inputs.
    fn command_kind(&self) -> CommandKind {
        CommandKind::Torque
    }

    /// What the law sees at time `t` \[s\]: by default the encoder readings
    /// after the last tick ([`Chain::sense`]); a loop with more sensors (the
    /// wrist force sensor) adds their readings.
    fn sense(&mut self, rig: &Rig<Self::Plant>, t: f64, sensed: &mut SensedState) -> Result<(), Self::Error> {
        Chain::sense(rig, t, sensed);
        Ok(())
    }

    /// The state at the start of tick `tick` (time `t` \[s\]), before the
    /// law: guards, frames and the books kept of the start state. Called once
    /// more after the last tick (`tick` = the run's tick count, the end
    /// state), with no law or step after it, unless the run ended early
    /// (`observe` broke it, or a hook failed). `ControlFlow::Break` ends the
    /// run here (e.g. the drivers were cut and the coast is over). By
    /// default the run ends [`STOP_COAST`] after the first abnormal stop.
    fn begin(&mut self, tick: usize, t: f64, sensed: &SensedState, rig: &Rig<Self::Plant>) -> Result<ControlFlow<()>, Self::Error> {
        let _ = (tick, sensed);
        Ok(if coast_over(rig, t) { ControlFlow::Break(()) } else { ControlFlow::Continue(()) })
    }

    /// The law at time `t` \[s\]: its output `u` (one entry per actuated
    /// joint, in the units of [`ClosedLoop::command_kind`]; N·m or N for
    /// torques) from what the sensors read (`sensed`). `plant` is there only
    /// for what a mechanism measures besides its joints (the gripper's object
    /// tracker) and for loads it applies to its environment.
    fn control(&mut self, t: f64, sensed: &SensedState, plant: &mut Self::Plant, u: &mut [f64]) -> Result<(), Self::Error>;

    /// The joint reference q_d [rad or m] of this tick (one entry per
    /// actuated joint), for the abnormal-stop tracking-error limit (`None`:
    /// no such limit).
    fn reference(&self) -> Option<&[f64]> {
        None
    }

    /// One physics step of the tick, as it happens (model-vs-physics
    /// residuals and energy books per step).
    fn step(&mut self, step: &PhysicsStep<'_, Self::Plant>) -> Result<(), Self::Error> {
        let _ = step;
        Ok(())
    }

    /// The record of the tick that started at `t` \[s\], after its physics
    /// steps: the law saw `sensed` and commanded `u`; `fired` is the
    /// abnormal stop this tick raised, if any.
    fn record(&mut self, t: f64, sensed: &SensedState, u: &[f64], rig: &Rig<Self::Plant>, fired: Option<&StopEvent>) -> Result<Self::Sample, Self::Error>;
}

/// The one loop of every run: `ticks` control ticks on `rig`, each one
/// sense ([`ClosedLoop::sense`]) → start-of-tick books
/// ([`ClosedLoop::begin`]) → law ([`ClosedLoop::control`]) → driver inputs
/// (`adapter`, [`CommandAdapter::adapt`]) → D/A, drivers and physics steps
/// (`sim::Rig::tick_observed`, each step to [`ClosedLoop::step`]) → sensors
/// → record ([`ClosedLoop::record`], its sample to `observe`), then the end
/// state once more to `begin`. `ControlFlow::Break` from `begin` or
/// `observe` ends the run; `sim_err` names a physics or hardware error in the
/// loop's terms. Allocates its buffers once.
pub fn run<L: ClosedLoop>(
    lp: &mut L,
    rig: &mut Rig<L::Plant>,
    adapter: &CommandAdapter,
    ticks: usize,
    sim_err: &dyn Fn(SimError) -> L::Error,
    observe: &mut dyn FnMut(&L::Sample) -> ControlFlow<()>,
) -> Result<(), L::Error> {
    let n = rig.world.dof();
    let period = rig.tick_period();
    let mut sensed = SensedState::new(n);
    let (mut u, mut input, mut q_ref) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    for tick in 0..=ticks {
        let t = tick as f64 * period;
        lp.sense(rig, t, &mut sensed)?;
        if lp.begin(tick, t, &sensed, rig)?.is_break() || tick == ticks {
            break;
        }
        lp.control(t, &sensed, &mut rig.world, &mut u)?;
        adapter.adapt(lp.command_kind(), &u, &sensed, &mut input);
        let reference = lp.reference().map(|r| {
            q_ref.copy_from_slice(r);
            &q_ref[..]
        });
        let mut step_err = None;
        let fired = rig
            .tick_observed(&input, reference, &mut |step| {
                if step_err.is_none() {
                    step_err = lp.step(step).err();
                }
            })
            .map_err(sim_err)?;
        if let Some(e) = step_err {
            return Err(e);
        }
        let sample = lp.record(t, &sensed, &u, rig, fired.as_ref())?;
        if observe(&sample).is_break() {
            break;
        }
    }
    Ok(())
}

/// One law in a mechanism's registry ([`Laws`]): the name a scene's
/// `[controller] kind` gives, its book section and formula, and how one run
/// builds it from the mechanism's gains `G` (`L` is the mechanism's law
/// trait, e.g. [`parallel::PlateLaw`]).
pub struct LawEntry<L: ?Sized + 'static, G: 'static> {
    /// Name in `[controller] kind` (and of the table `[controller.<name>]`).
    pub name: &'static str,
    /// Book section, e.g. `"§7.1 + §9 (a)"`.
    pub section: &'static str,
    /// One line: the law.
    pub summary: &'static str,
    /// Builds the law for one run.
    pub build: fn(&G) -> Box<L>,
}

impl<L: ?Sized, G> Clone for LawEntry<L, G> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<L: ?Sized, G> Copy for LawEntry<L, G> {}

/// A mechanism's §7 laws: the ones shipped with mechlab (one line each in
/// the mechanism's `LAWS`) and any a program or test adds at run time
/// ([`Laws::register`]). A law is one file in `scenes/src/loops/laws/`
/// implementing the mechanism's law trait (with its `pub mod` line there),
/// plus its line in `LAWS`: no loop or runner edit.
pub struct Laws<L: ?Sized + 'static, G: 'static> {
    shipped: &'static [LawEntry<L, G>],
    extra: RwLock<Vec<LawEntry<L, G>>>,
}

impl<L: ?Sized, G> Laws<L, G> {
    /// The registry of the `shipped` laws.
    pub const fn new(shipped: &'static [LawEntry<L, G>]) -> Self {
        Laws { shipped, extra: RwLock::new(Vec::new()) }
    }

    /// Adds a law for this process, replacing a registered or shipped law
    /// of the same name; scenes loaded afterwards may name it.
    pub fn register(&self, entry: LawEntry<L, G>) {
        let mut extra = self.extra.write().unwrap_or_else(std::sync::PoisonError::into_inner);
        extra.retain(|e| e.name != entry.name);
        extra.push(entry);
    }

    /// Every law: the shipped ones, then the registered ones.
    pub fn entries(&self) -> Vec<LawEntry<L, G>> {
        let extra = self.extra.read().unwrap_or_else(std::sync::PoisonError::into_inner);
        self.shipped.iter().copied().filter(|s| !extra.iter().any(|e| e.name == s.name)).chain(extra.iter().copied()).collect()
    }

    /// The law named `name`.
    pub fn find(&self, name: &str) -> Option<LawEntry<L, G>> {
        self.entries().into_iter().find(|e| e.name == name)
    }

    /// The names of every law.
    pub fn names(&self) -> Vec<&'static str> {
        self.entries().into_iter().map(|e| e.name).collect()
    }

    /// The law `name` built from `gains`; an unknown name is an error that lists the laws.
    pub fn build(&self, name: &str, gains: &G) -> Result<Box<L>, SimError> {
        match self.find(name) {
            Some(e) => Ok((e.build)(gains)),
            None => Err(SimError::Model { what: "§7 law", reason: format!("no law {name:?}; the mechanism's laws are {:?}", self.names()) }),
        }
    }
}
