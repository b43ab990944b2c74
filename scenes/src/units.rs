//! The unit of every check figure, in one table (`summary.json`,
//! `results.json` and JUnit show it beside the value and the threshold),
//! and of every other figure a `summary.json` reports (its `units` map).

/// Check names and their units: SI symbols, `1` for a dimensionless ratio,
/// `count` for a count. A redundancy check `name[variant]` takes the unit
/// of `name`. Chapter-7 scenes measure `max_tracking_error` in m (the plate
/// or body position) and say so with [`crate::runner::CheckResult::with_unit`].
const UNITS: &[(&str, &str)] = &[
    // Joint-space arm scenes (§6): relative one-step residual, joint angles, energy.
    ("max_residual_rms", "1"),
    ("max_engine_residual", "1"),
    ("max_residual", "1"),
    ("max_tracking_error", "rad"),
    ("max_replay_error", "rad"),
    ("max_energy_drift", "J"),
    // Contact tasks (§9).
    ("max_force_error_rms", "N"),
    ("max_force_steady_error", "N"),
    ("max_force_overshoot", "N"),
    ("max_tangential_error", "m"),
    ("max_tangential_rms", "m"),
    ("max_impact_peak", "N"),
    ("max_time_out_of_contact", "s"),
    ("max_abnormal_stops", "count"),
    ("max_time_to_contact", "s"),
    // Parallel and wire mechanisms (§7).
    ("max_closure_drift", "m"),
    ("max_fk_gap", "m"),
    ("max_backlash_sign_changes", "count"),
    ("min_tension", "N"),
    // Two-finger hand (§7.2).
    ("max_slip", "m"),
    ("min_cone_margin", "N"),
    ("max_prediction_error", "1"),
    ("min_lift", "m"),
    // Redundancy resolutions (§8); joint margins are fractions of the range.
    ("max_hand_error", "m"),
    ("max_orientation_error", "rad"),
    ("min_joint_margin", "1"),
    ("max_none_joint_margin", "1"),
    ("min_manipulability_ratio", "1"),
    ("min_obstacle_distance", "m"),
];

/// Units of the figures a `summary.json` reports (besides its checks, which
/// carry their own): SI symbols, `1` for a ratio, `count` for a count.
/// Names ending in `_m`, `_n` or `_s` are in m, N and s.
const FIGURE_UNITS: &[(&str, &str)] = &[
    ("duration", "s"),
    ("physics_steps", "count"),
    ("control_ticks", "count"),
    ("frames", "count"),
    ("residual_rms", "1"),
    ("residual_max", "1"),
    ("engine_residual_max", "1"),
    ("tracking_error_rms", "rad"),
    ("tracking_error_max", "rad"),
    ("replay_error_rms", "rad"),
    ("replay_error_max", "rad"),
    ("replay_hand_error_max", "m"),
    ("replay_rk4_error_max", "rad"),
    ("replay_rk4_hand_error_max", "m"),
    ("energy_drift_max", "J"),
    ("kinetic_energy_max", "J"),
    ("force_target", "N"),
    ("press_depth", "m"),
    ("force_rms_error", "N"),
    ("force_steady_error", "N"),
    ("force_steady_mean", "N"),
    ("force_overshoot", "N"),
    ("settling_time", "s"),
    ("tangential_rms", "m"),
    ("tangential_max", "m"),
    ("impact_peak", "N"),
    ("first_contact", "s"),
    ("time_out_of_contact", "s"),
    ("effort", "N²·m²·s"),
    ("abnormal_stops", "count"),
    ("torque_work", "J"),
    ("contact_work", "J"),
    ("backlash_sign_changes", "count"),
    ("backlash_sign_changes_no_preload", "count"),
    ("backlash_ticks_teeth_apart", "count"),
    ("infeasible_ticks", "count"),
    ("max_internal_wrench_residual", "1"),
    ("max_prediction_error", "1"),
    ("max_hand_error", "m"),
    ("rms_hand_error", "m"),
    ("max_orientation_error", "rad"),
    ("min_joint_margin", "1"),
    ("min_margin_joint", "count"),
    ("min_margin_time", "s"),
    ("min_manipulability", "1"),
    ("min_obstacle_distance", "m"),
    ("task_rows", "count"),
    ("workspace_feasible_fraction", "1"),
];

/// The unit of the summary figure `name` ([`FIGURE_UNITS`], then the
/// `_m` / `_n` / `_s` suffixes); `None` when unknown.
pub fn of_figure(name: &str) -> Option<&'static str> {
    if let Some((_, u)) = FIGURE_UNITS.iter().find(|(n, _)| *n == name) {
        return Some(u);
    }
    [("_m", "m"), ("_n", "N"), ("_s", "s")].iter().find(|(suffix, _)| name.ends_with(suffix)).map(|(_, u)| *u)
}

/// The unit of every numeric figure of a serialised summary (by key; the
/// `checks`, `params` and `stop_events` entries carry their own units).
/// Unknown keys map to `"?"`, which `tests/pipeline.rs` rejects.
pub fn figures_of(summary: &serde_json::Value) -> std::collections::BTreeMap<String, &'static str> {
    fn walk(v: &serde_json::Value, key: &str, out: &mut std::collections::BTreeMap<String, &'static str>) {
        match v {
            serde_json::Value::Object(o) => {
                for (k, x) in o {
                    if !["checks", "params", "stop_events", "units"].contains(&k.as_str()) {
                        walk(x, k, out);
                    }
                }
            }
            serde_json::Value::Array(a) => a.iter().for_each(|x| walk(x, key, out)),
            serde_json::Value::Number(_) if !key.is_empty() => {
                out.insert(key.to_string(), of_figure(key).unwrap_or("?"));
            }
            _ => {}
        }
    }
    let mut out = std::collections::BTreeMap::new();
    walk(summary, "", &mut out);
    out
}

/// The unit of the check `name` (`name[variant]` as `name`); `""` for a
/// name not in the table.
pub fn of(name: &str) -> &'static str {
    let base = name.split('[').next().unwrap_or(name);
    UNITS.iter().find(|(n, _)| *n == base).map_or("", |(_, u)| u)
}

/// The unit of a sweep metric: a check name ([`of`]) or a dotted path into
/// `summary.json` (the unit of its last key, [`of_figure`]); "" when unknown.
pub fn of_metric(metric: &str) -> &'static str {
    match of(metric) {
        "" => of_figure(metric.rsplit('.').next().unwrap_or(metric)).unwrap_or(""),
        u => u,
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn every_check_a_scene_file_can_set_has_a_unit() {
        // Every `[checks]` key of the catalog scenes names a unit.
        let dir = crate::catalog::default_dir();
        let mut seen = 0;
        for f in crate::catalog::scene_files(&dir).unwrap() {
            let text = std::fs::read_to_string(&f).unwrap();
            let doc: toml::Table = toml::from_str(&text).unwrap();
            if let Some(checks) = doc.get("checks").and_then(|c| c.as_table()) {
                for key in checks.keys() {
                    assert_ne!(super::of(key), "", "{}: check {key} has no unit", f.display());
                    seen += 1;
                }
            }
        }
        assert!(seen > 20, "{seen}");
        assert_eq!(super::of("max_hand_error[obstacle]"), "m");
        assert_eq!(super::of("no_such_check"), "");
    }
}
