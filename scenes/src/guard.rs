//! The divergence guard every runner calls once per control tick: joint
//! state, applied torques, sensed wrenches, energy and the controller's
//! output must be finite, and joint speeds and energy must stay within bounds
//! derived from the scene. A breach stops the run with
//! [`SceneError::Diverged`] naming the tick, the time, the quantity and a
//! likely cause with a fix (most often a step `dt` too long for the fastest
//! closed-loop period, §6.3 integration).
//!
//! Which bounds each kind checks: serial arms (joint-space, contact and
//! redundancy runs) — finite state, torques and controller output, joint
//! speeds ([`Guard::speeds`]) and the §6.3 energy balance ([`Guard::energy`]);
//! the 3-RRR, wire body and gripper twins keep no energy ledger, so their
//! bound is on motion — the plate, body or object within [`BOUND_FACTOR`] ×
//! the task's size of its reference ([`Guard::deviation`]), where a blow-up
//! shows first.

use crate::error::SceneError;

/// Most entries reserved up front for a per-tick series (longer runs grow
/// the vectors as they go: no allocation proportional to a huge `duration`
/// before the first tick), and the most points a plotted series keeps
/// ([`plot_stride`]).
pub const RESERVE_MAX: usize = 1 << 16;

/// Control ticks between the samples a plotted series keeps for a run of
/// `ticks` ticks: 1 up to [`RESERVE_MAX`] ticks, else the smallest k with
/// ⌈ticks / k⌉ ≤ [`RESERVE_MAX`] (the full-rate record is `log.csv`), so
/// plot memory does not grow with `duration`.
pub fn plot_stride(ticks: usize) -> usize {
    ticks.div_ceil(RESERVE_MAX).max(1)
}

/// Adapts a per-sample step that may fail (guard checks, a log row, a
/// frame) into an observer of a `sim` run (e.g.
/// `loops::parallel::run_circle_observed`): the first error is kept in
/// `failure` and ends the run after that tick.
pub fn until_error<'a, S>(
    failure: &'a mut Option<SceneError>,
    mut step: impl FnMut(&S) -> Result<(), SceneError> + 'a,
) -> impl FnMut(&S) -> std::ops::ControlFlow<()> + 'a {
    move |s| match step(s) {
        Ok(()) => std::ops::ControlFlow::Continue(()),
        Err(e) => {
            *failure = Some(e);
            std::ops::ControlFlow::Break(())
        }
    }
}

/// How many times the scene's own scale a bound allows.
pub const BOUND_FACTOR: f64 = 100.0;

/// Per-tick divergence checks of one run (see the module docs).
#[derive(Debug, Clone)]
pub struct Guard {
    scene: String,
    /// Control tick period \[s\] (tick → time).
    tick_period: f64,
    /// Physics step \[s\].
    dt: f64,
    /// Fastest natural period of the closed loop \[s\], when known.
    natural_period: Option<f64>,
    /// Largest allowed |joint speed| \[rad/s or m/s\].
    speed_limit: f64,
    /// Why `speed_limit` is what it is (for the message).
    speed_basis: String,
}

impl Guard {
    /// A guard of scene `scene` ticking every `tick_period` s with physics
    /// step `dt` s; no speed bound until set.
    pub fn new(scene: &str, tick_period: f64, dt: f64) -> Guard {
        Guard {
            scene: scene.into(),
            tick_period,
            dt,
            natural_period: None,
            speed_limit: f64::INFINITY,
            speed_basis: String::new(),
        }
    }

    /// Records the fastest natural period `period` \[s\] of the closed loop
    /// (e.g. 2π/max(√kp, kv) for computed torque), used to explain a breach.
    pub fn with_natural_period(mut self, period: f64) -> Guard {
        if period.is_finite() && period > 0.0 {
            self.natural_period = Some(period);
        }
        self
    }

    /// Bounds joint speeds to [`BOUND_FACTOR`] × `reference_peak` (floored at
    /// 1 rad/s, so a hold scene still has a bound); `basis` names the scale.
    pub fn with_speed_scale(mut self, reference_peak: f64, basis: &str) -> Guard {
        let peak = if reference_peak.is_finite() { reference_peak.max(1.0) } else { 1.0 };
        self.speed_limit = BOUND_FACTOR * peak;
        self.speed_basis = format!("{BOUND_FACTOR} × max(1, {basis} {reference_peak:.3e})");
        self
    }

    /// Time of control tick `tick` \[s\].
    fn time(&self, tick: usize) -> f64 {
        tick as f64 * self.tick_period
    }

    /// The likely cause of a divergence and its fix.
    fn cause(&self) -> String {
        match self.natural_period {
            Some(p) if self.dt > p / 20.0 => format!(
                "likely cause: dt = {} s is {:.3}× the fastest natural period {:.3e} s of the closed loop; try dt <= {:.1e} s (period / 20)",
                self.dt,
                self.dt / p,
                p,
                p / 20.0
            ),
            _ => format!(
                "likely cause: forces, gains or masses too large or too small for the model at dt = {} s; try smaller forces or gains, or a smaller dt",
                self.dt
            ),
        }
    }

    fn diverged(&self, tick: usize, what: String) -> SceneError {
        SceneError::Diverged {
            scene: self.scene.clone(),
            message: format!("diverged at tick {tick} (t = {:.6} s): {what}; {}", self.time(tick), self.cause()),
        }
    }

    /// Every entry of `values` (the `quantity`, e.g. "joint angles q") is finite.
    pub fn finite(&self, tick: usize, quantity: &str, values: &[f64]) -> Result<(), SceneError> {
        match values.iter().position(|v| !v.is_finite()) {
            None => Ok(()),
            Some(i) => Err(self.diverged(tick, format!("{quantity}[{}] = {} is not finite", i + 1, values[i]))),
        }
    }

    /// The distance `deviation` \[m\] of a body from its reference (e.g. the
    /// 3-RRR plate from its circle) is finite and within [`BOUND_FACTOR`] ×
    /// `scale` \[m\], `basis` naming the scale: a body a hundred times its
    /// task's size away from its reference has diverged.
    pub fn deviation(&self, tick: usize, quantity: &str, deviation: f64, scale: f64, basis: &str) -> Result<(), SceneError> {
        self.finite(tick, quantity, &[deviation])?;
        let limit = BOUND_FACTOR * scale;
        if deviation > limit {
            return Err(self.diverged(
                tick,
                format!("{quantity} = {deviation:.3e} m exceeds the bound {limit:.3e} m ({BOUND_FACTOR} × {basis} {scale:.3e} m)"),
            ));
        }
        Ok(())
    }

    /// Joint speeds `qd` are finite and within the speed bound.
    pub fn speeds(&self, tick: usize, qd: &[f64]) -> Result<(), SceneError> {
        self.finite(tick, "joint speeds q̇", qd)?;
        match qd.iter().position(|v| v.abs() > self.speed_limit) {
            None => Ok(()),
            Some(i) => Err(self.diverged(
                tick,
                format!(
                    "joint {} speed |q̇| = {:.3e} exceeds the bound {:.3e} ({})",
                    i + 1,
                    qd[i].abs(),
                    self.speed_limit,
                    self.speed_basis
                ),
            )),
        }
    }

    /// The energy `energy` \[J\] is finite, and its change from `initial`
    /// stays within [`BOUND_FACTOR`] × (|`work`| + |`initial`| + 1 J), `work`
    /// being the work put in so far (§6.3 energy balance: ΔE = W).
    pub fn energy(&self, tick: usize, energy: f64, initial: f64, work: f64) -> Result<(), SceneError> {
        self.finite(tick, "energy E", &[energy])?;
        let change = (energy - initial).abs();
        let limit = BOUND_FACTOR * (work.abs() + initial.abs() + 1.0);
        if change > limit {
            return Err(self.diverged(
                tick,
                format!("energy changed by {change:.3e} J, beyond the bound {limit:.3e} J ({BOUND_FACTOR}× the work put in plus the initial energy)"),
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn breaches_name_tick_time_quantity_and_cause() {
        let g = Guard::new("s", 1e-3, 1.0).with_natural_period(2.0 * std::f64::consts::PI / 100.0).with_speed_scale(0.5, "peak");
        assert!(g.speeds(3, &[0.0, 99.0]).is_ok());
        let e = g.speeds(3, &[0.0, 101.0]).unwrap_err().to_string();
        assert!(e.contains("tick 3") && e.contains("t = 0.003") && e.contains("joint 2") && e.contains("try dt <= 3.1e-3"), "{e}");
        let e = g.finite(7, "torques τ", &[1.0, f64::NAN]).unwrap_err().to_string();
        assert!(e.contains("torques τ[2] = NaN"), "{e}");
        let e = g.energy(1, f64::INFINITY, 0.0, 0.0).unwrap_err().to_string();
        assert!(e.contains("energy E"), "{e}");
    }

    #[test]
    fn energy_bound_is_scale_times_factor() {
        let g = Guard::new("s", 1e-3, 1e-4);
        assert!(g.energy(0, 999.0, 0.0, 9.0).is_ok());
        let e = g.energy(0, 1001.0, 0.0, 9.0).unwrap_err().to_string();
        assert!(e.contains("beyond the bound 1.000e3 J") && e.contains("smaller dt"), "{e}");
    }

    #[test]
    fn plot_stride_keeps_at_most_reserve_max_points() {
        assert_eq!(plot_stride(0), 1);
        assert_eq!(plot_stride(RESERVE_MAX), 1);
        assert_eq!(plot_stride(RESERVE_MAX + 1), 2);
        for ticks in [RESERVE_MAX + 1, 3 * RESERVE_MAX, 1_000_000_000] {
            let k = plot_stride(ticks);
            assert!(ticks.div_ceil(k) <= RESERVE_MAX && ticks.div_ceil(k - 1) > RESERVE_MAX, "{ticks}: {k}");
        }
    }

    #[test]
    fn deviation_bound_is_scale_times_factor() {
        let g = Guard::new("s", 1e-3, 1e-3);
        assert!(g.deviation(3, "plate distance", 2.9, 0.03, "the circle radius").is_ok());
        let e = g.deviation(3, "plate distance", 3.1, 0.03, "the circle radius").unwrap_err().to_string();
        assert!(e.contains("tick 3") && e.contains("plate distance = 3.100e0 m exceeds the bound 3.000e0 m"), "{e}");
        assert!(g.deviation(3, "plate distance", f64::NAN, 0.03, "r").unwrap_err().to_string().contains("not finite"));
    }
}
