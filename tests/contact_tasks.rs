//! §9 contact tasks on the rapier twin (issue 7 tests, sim side): the
//! catalog's contact scenes run headless through `scenes::contact::simulate`
//! with the controllers of `mechanics::control`, seeing only the sensors.

use std::path::{Path, PathBuf};

use nalgebra::Vector3;
use scenes::contact::{simulate, ContactRun};
use scenes::{Scene, SceneFile};

fn catalog(file: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/catalog").join(file)
}

fn load(file: &str) -> Scene {
    Scene::load(&catalog(file)).unwrap()
}

/// The catalog scene's text with `edits` (from, to) applied, parsed.
fn edited(file: &str, edits: &[(&str, &str)]) -> Scene {
    let path = catalog(file);
    let mut text = std::fs::read_to_string(&path).unwrap();
    for (from, to) in edits {
        assert!(text.contains(from), "{file}: no {from:?}");
        text = text.replacen(from, to, 1);
    }
    Scene::parse(&text, &path).unwrap()
}

fn run(scene: &Scene, kind: &str) -> ContactRun {
    simulate(scene, kind, &|_, _| false, &mut |_, _, _| Ok(()), &mut |_| {}, None).unwrap()
}

/// Reference penetration along −n at the last sample: −n · (p_d − p) \[m\],
/// and the normal force there \[N\].
fn final_penetration_and_force(r: &ContactRun) -> (f64, f64) {
    let k = r.log.t.len() - 1;
    let n: Vector3<f64> = r.geometry.normal;
    (-n.dot(&(r.log.hand_ref[k] - r.log.hand[k])), r.log.fn_[k])
}

#[test]
fn force_control_presses_wall_at_10n_within_2_percent_planar_rr_and_puma560() {
    for file in ["rr_press_wall.toml", "puma560_press_wall.toml"] {
        let r = run(&load(file), "force");
        let f = &r.figures;
        println!(
            "{file}: force control steady |F − 10| ≤ {:.4} N (mean {:.4} N), RMS error {:.3} N, impact {:?} N",
            f.force_steady_error, f.force_steady_mean, f.force_rms_error, f.impact_peak
        );
        assert!(f.force_steady_error <= 0.2, "{file}: steady error {}", f.force_steady_error);
        assert_eq!(f.abnormal_stops, 0);
    }
}

/// Stick-to-slip friction reversal excluded from the 5 % force band \[s\] (bounded separately).
const TRANSITION: f64 = 0.015;

#[test]
fn hybrid_keeps_5n_within_5_percent_while_tracking_line_within_2mm_planar_rr_and_puma560() {
    for file in ["rr_slide_table.toml", "puma560_slide_table.toml"] {
        let scene = load(file);
        let r = run(&scene, "hybrid");
        let t = scene.task.as_ref().unwrap();
        let slide_start = t.force_start.unwrap() + t.press_time.unwrap();
        let l = &r.log;
        // The friction force reverses when sliding starts (the contact sat at
        // the slip limit against the x correction of the press phase). The
        // hybrid law cancels the measured friction wrench — force and its
        // moment about the hand origin — but one tick late, so on RR the
        // normal force dips by ≤ 0.5 N for < 15 ms while the friction flips
        // (Puma: no dip); judged in the 5 % band from then on.
        let (mut f_worst, mut dip) = (0.0f64, 0.0f64);
        for k in 0..l.t.len() {
            if l.t[k] >= slide_start {
                dip = dip.max((l.fn_[k] - 5.0).abs());
            }
            if l.t[k] >= slide_start + TRANSITION {
                f_worst = f_worst.max((l.fn_[k] - 5.0).abs());
            }
        }
        let travelled = (l.hand[l.t.len() - 1] - l.hand[0]).dot(&Vector3::from(t.direction.unwrap()));
        println!(
            "{file}: hybrid while sliding |F_n − 5| ≤ {f_worst:.4} N ({dip:.3} N in the first {TRANSITION} s), tangential max {:.3e} m (RMS {:.3e}), travelled {travelled:.4} m",
            r.figures.tangential_max, r.figures.tangential_rms
        );
        assert!(f_worst <= 0.25, "{file}: normal force off by {f_worst} N while sliding");
        assert!(dip <= 0.5, "{file}: slide-start dip {dip} N");
        assert!(r.figures.tangential_max <= 2e-3, "{file}: tangential error {}", r.figures.tangential_max);
        assert!((travelled - 0.2).abs() < 2e-3, "{file}: travelled {travelled} m");
        // §6.3 energy bookkeeping with contacts: Coulomb friction takes about
        // μ F_n L out of the arm (more: the ball hand also turns as it slides),
        // and E − E0 − W_τ − W_c closes to 2 % of it.
        let f = &r.figures;
        let coulomb = 0.3 * 5.0 * 0.2;
        println!(
            "{file}: contact work {:.4} J (μ F_n L = {coulomb:.3} J), torque work {:.4} J, energy drift max {:.2e} J",
            f.contact_work, f.torque_work, f.energy_drift_max
        );
        assert!((0.95..1.2).contains(&(-f.contact_work / coulomb)), "{file}: contact work {} J", f.contact_work);
        assert!(f.energy_drift_max <= 0.02 * f.contact_work.abs(), "{file}: drift {} J", f.energy_drift_max);
    }
}

#[test]
fn impedance_steady_force_is_kd_times_reference_penetration_planar_rr() {
    // Kd (x_d − x) = F at rest, with x the *deformed* (compliant rapier
    // contact) hand position: SPEC §9 (f), mechanics::control::ImpedanceControl.
    let scene = load("rr_press_wall.toml");
    let r = run(&scene, "impedance");
    let kd = 500.0; // preset of planar_rr
    let (delta, f) = final_penetration_and_force(&r);
    let depth = r.figures.press_depth;
    println!(
        "impedance: F = {f:.4} N, Kd·(x_d − x) = {:.4} N (x_d − x = {:.4e} m), Kd·δ_ref (undeformed) = {:.4} N",
        kd * delta,
        delta,
        kd * depth
    );
    assert!((f - kd * delta).abs() <= 0.03 * kd * delta, "F {f} vs Kd·δ {}", kd * delta);
}

#[test]
fn stiffness_control_measured_hand_stiffness_matches_k_planar_rr_and_puma560() {
    // Small push: the wall pushes the hand back with F_n ≈ 2 N; the measured
    // stiffness F_n / (x_d − x)_n must equal K's normal entry.
    // K from the mechanism's preset (scenes/presets/<builtin>.toml).
    for (file, mech) in [("rr_press_wall.toml", "planar_rr"), ("puma560_press_wall.toml", "puma560")] {
        let k = scenes::controllers::preset(mech, "stiffness").unwrap()["k"][0].as_float().unwrap();
        let scene = edited(file, &[("force = 10.0", "force = 2.0")]);
        let r = run(&scene, "stiffness");
        let (delta, f) = final_penetration_and_force(&r);
        let k_meas = f / delta;
        let rel = (k_meas - k).abs() / k;
        println!("{file}: stiffness K = {k} N/m, measured {k_meas:.1} N/m ({:.2} %), F = {f:.4} N", 100.0 * rel);
        assert!(rel < 0.05, "{file}: measured {k_meas} N/m vs K {k}");
    }
}

#[test]
fn force_target_beyond_abnormal_stop_limit_cuts_drivers_and_ends_run() {
    let scene = edited("rr_press_wall.toml", &[("force = 10.0", "force = 20.0"), ("[task]", "[safety]\nhand_force = 15.0\n\n[task]")]);
    let r = run(&scene, "force");
    let f = &r.figures;
    println!("abnormal stop: {:?}, run ended at t = {:.3} s", f.stop_events, r.log.t.last().unwrap());
    assert_eq!(f.abnormal_stops, 1);
    assert!(f.ended_early);
    assert!(f.stop_events[0].cause.to_lowercase().contains("force"), "{:?}", f.stop_events);
    assert!(*r.log.t.last().unwrap() < scene.simulation.duration - 0.1);
    assert!(r.log.stopped.last().copied().unwrap());
    let n = r.n;
    let last_tau = &r.log.tau[r.log.tau.len() - n..];
    assert!(last_tau.iter().all(|t| *t == 0.0), "drivers still on: {last_tau:?}");
    let cut_at = f.stop_events[0].time;
    assert!(r.log.t.iter().zip(&r.log.stopped).all(|(t, s)| *s == (*t >= cut_at - 1e-9 - 1e-3)), "stop flags inconsistent");
}

#[test]
fn contact_scene_errors_name_file_and_field() {
    let path = catalog("rr_press_wall.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    let bad = text.replace("[task]\n", "[task]\nfroce = 3.0\n");
    let e = Scene::parse(&bad, &path).unwrap_err().to_string();
    assert!(e.contains("rr_press_wall.toml") && e.contains("froce"), "{e}");
    let bad = text.replace("[controller.restoring_force]\nkp = [1000.0]", "[controller.restoring_force]\nkp = [1000.0, 1.0, 2.0]");
    let e = Scene::parse(&bad, &path).unwrap_err().to_string();
    assert!(e.contains("controller.restoring_force.kp") && e.contains("1 or 2 entries"), "{e}");
    let bad = text.replace("normal = [-1.0, 0.0, 0.0]", "normal = [-0.6, 0.8, 0.0]");
    let e = Scene::parse(&bad, &path).unwrap_err().to_string();
    assert!(e.contains("task.normal"), "{e}");
    let bad = text.replace("surface = \"wall\"", "surface = \"door\"");
    let e = Scene::parse(&bad, &path).unwrap_err().to_string();
    assert!(e.contains("task.surface") && e.contains("wall"), "{e}");
}
