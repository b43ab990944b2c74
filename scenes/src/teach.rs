//! §1 the teaching function: record joint waypoints from a run, and play
//! them back as a joint-space reference.
//!
//! A run whose `[output] teach = Δ` is set samples the joint angles the
//! controller sees (through the encoders, when fitted) every Δ seconds and
//! writes them to `<out>/<scene>/teach.toml`. That file is a playback
//! reference: a scene with `[reference] kind = "playback"` and
//! `file = "…/teach.toml"` (relative to the scene file) follows quintic
//! rest-to-rest segments of Δ through the taught waypoints, exactly as if
//! they had been listed in `[reference] waypoints` with `segment_time = Δ`.

use std::fmt::Write as _;
use std::path::Path;

use serde::Deserialize;

use crate::error::SceneError;

/// A taught program (`teach.toml`).
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Taught {
    /// Time between waypoints \[s\].
    pub segment_time: f64,
    /// Joint waypoints [rad or m], one per Δ from t = 0.
    pub waypoints: Vec<Vec<f64>>,
}

impl Taught {
    /// Reads a taught program; errors name the file and the fix.
    pub fn load(path: &Path) -> Result<Taught, SceneError> {
        let text = crate::error::read_text(path)?;
        toml::from_str(&text).map_err(|e| {
            SceneError::invalid(path, "teach file", "contents", format!("not a taught program (segment_time, waypoints): {}", e.message()))
        })
    }

    /// The file's text: a header saying where it came from and how to play it
    /// back, then `segment_time` and the waypoints (shortest round-trip decimals).
    pub fn to_toml(&self, scene: &str) -> String {
        let mut s = format!(
            "# Taught by mechlab from a run of scene {scene:?}: the joint angles the controller read,\n\
             # one waypoint every segment_time seconds from t = 0 (SPEC §1 teaching function).\n\
             # Play back with [reference] kind = \"playback\", file = \"<path to this file>\".\n"
        );
        let _ = writeln!(s, "segment_time = {:?}", self.segment_time);
        s.push_str("waypoints = [\n");
        for w in &self.waypoints {
            let v: Vec<String> = w.iter().map(|x| format!("{x:?}")).collect();
            let _ = writeln!(s, "    [{}],", v.join(", "));
        }
        s.push_str("]\n");
        s
    }
}

/// Records a taught program during a run: every `every` control ticks, the
/// sensed joint angles (capacity reserved up front).
#[derive(Debug, Clone)]
pub struct Recorder {
    every: usize,
    taught: Taught,
}

impl Recorder {
    /// A recorder of one waypoint per `interval` \[s\] of a loop with control
    /// period `period` \[s\] (interval rounded to whole ticks, at least one)
    /// over `ticks` ticks.
    pub fn new(interval: f64, period: f64, ticks: usize) -> Recorder {
        let every = ((interval / period).round() as usize).max(1);
        let n = ticks / every + 1;
        Recorder { every, taught: Taught { segment_time: every as f64 * period, waypoints: Vec::with_capacity(n.min(crate::guard::RESERVE_MAX)) } }
    }

    /// Offers the sensed joint angles of control tick `tick`.
    pub fn record(&mut self, tick: usize, q: &[f64]) {
        if tick.is_multiple_of(self.every) {
            self.taught.waypoints.push(q.to_vec());
        }
    }

    /// Writes `teach.toml` into the scene's output folder `dir`.
    pub fn write(&self, dir: &Path, scene: &str) -> Result<(), SceneError> {
        crate::output::write_atomic(&dir.join("teach.toml"), self.taught.to_toml(scene).as_bytes())
    }
}
