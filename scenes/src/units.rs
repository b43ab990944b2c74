//! The unit of every check figure, in one table (`summary.json`,
//! `results.json` and JUnit show it beside the value and the threshold).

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

/// The unit of the check `name` (`name[variant]` as `name`); `""` for a
/// name not in the table.
pub fn of(name: &str) -> &'static str {
    let base = name.split('[').next().unwrap_or(name);
    UNITS.iter().find(|(n, _)| *n == base).map_or("", |(_, u)| u)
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
