//! The closed loops of the §7 / §8.3 mechanisms on their twins
//! (`scenes/src/loops/`): 3-RRR circle tracking (loop closure, FK agreement,
//! gravity), the wire body's figure eight (unilateral tensions, refusal of an
//! infeasible reference, pretension as internal force) and the 3-RRR with
//! actuated elbows (internal force leaves the plate motion unchanged, preload
//! removes a backlash band from the tracking error).

use std::path::Path;

use mechanics::parallel::parallel_3rrr;
use mechanics::wire::{wire_planar_4, TensionObjective};
use nalgebra::{Vector2, Vector3};

use scenes::hardware::{Chain, DacSpec, EncoderSpec, Hardware};
use scenes::loops::actuation::{run_circle_redundant, InternalForce, RedundantRun, TaskGains};
use scenes::loops::parallel::{run_circle, CircleReference, ParallelGains};
use scenes::loops::wire::{check_reference, run_figure_eight, FigureEight, WireGains};
use sim::actuation::Backlash;
use sim::parallel::ParallelOptions;


/// Ideal drivers and exact angles on the three active joints.
fn ideal_chain() -> Chain {
    Hardware::default().build(Path::new("test"), 3).unwrap()
}

/// Ideal drivers and exact angles on the six joints of the redundant 3-RRR.
fn ideal_chain6() -> Chain {
    Hardware::default().build(Path::new("test"), 6).unwrap()
}

/// Ideal drivers and exact lengths on the four winches of the wire body.
fn ideal_winches() -> Chain {
    Hardware::default().build(Path::new("test"), 4).unwrap()
}

fn reference() -> CircleReference {
    CircleReference { centre: Vector2::new(0.0, 0.0), radius: 0.03, omega: std::f64::consts::PI, phi: 0.0 }
}

fn eight(centre: Vector2<f64>) -> FigureEight {
    FigureEight { centre, a: 0.10, b: 0.05, omega: 2.0 * std::f64::consts::PI / 4.0, phi: 0.0 }
}

const GAINS: TaskGains = TaskGains { kp: 400.0, kd: 40.0, law: "redundant_computed_torque" };
const OPTS: ParallelOptions = ParallelOptions { dt: 1e-3, substeps: 2 };

fn max_plate_difference(a: &RedundantRun, b: &RedundantRun) -> (f64, f64) {
    a.samples.iter().zip(&b.samples).fold((0.0f64, 0.0f64), |(dp, dphi), (x, y)| {
        (dp.max((x.plate.position() - y.plate.position()).norm()), dphi.max((x.plate.phi - y.plate.phi).abs()))
    })
}

fn torque_range(run: &RedundantRun, joint: usize) -> (f64, f64) {
    run.samples.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), s| (lo.min(s.commanded[joint]), hi.max(s.commanded[joint])))
}

#[test]
fn circle_tracking_closed_loop() {
    let model = parallel_3rrr();
    let r = reference();
    let br = model.most_dexterous_branches(&r.at(0.0).0).unwrap();
    let opts = ParallelOptions { dt: 1e-3, substeps: 2 };
    for (law, name) in [("computed_torque", "computed torque"), ("ik_joint_pd", "IK + PD")] {
        let gains = ParallelGains { kp: 150.0, kd: 3.0, law, force_gain: 0.0, force_damping: 0.0 };
        let run = run_circle(&model, opts, &r, br, gains, &ideal_chain(), 10.0).unwrap();
        println!(
            "3-RRR {name} (dt {} s, {} substeps, 10 s): closure max {:.3e} m, tracking max {:.3e} m / {:.3e} rad, \
             |p − FK(θ_meas)| max {:.3e} m, out of plane {:.1e} m / {:.1e} rad, wall {:.3} s → {:.1}× real time",
            opts.dt,
            opts.substeps,
            run.max_closure,
            run.max_tracking,
            run.max_tracking_phi,
            run.max_fk_gap,
            run.max_out_of_plane.0,
            run.max_out_of_plane.1,
            run.wall_s,
            10.0 / run.wall_s
        );
        assert_eq!(run.samples.len(), 10_000);
        assert!(run.max_closure <= 1e-5, "closure drift {}", run.max_closure);
        assert!(run.max_fk_gap <= 1e-4, "FK gap {}", run.max_fk_gap);
        assert!(run.max_out_of_plane.0 < 1e-9 && run.max_out_of_plane.1 < 1e-9);
        if law == "computed_torque" {
            assert!(run.max_tracking <= 1e-3, "tracking {}", run.max_tracking);
        }
    }
}

/// §1 the hardware chain on the 3-RRR's active joints: a 4096-pulse encoder
/// (×4 decoding, counts differenced over the 1 ms tick for the rate) and a
/// 12-bit D/A of ±2 N·m. Every angle the law sees is a whole number of counts
/// (2π/16384 rad), every torque the joints get a whole number of D/A steps
/// (2/2048 N·m); the ideal chain passes the law's torques on unchanged; the
/// quantised chain still tracks within 1 mm, but worse than the ideal one
/// (the differenced counts make a rate quantum of 0.38 rad/s); the same parts
/// on the six joints of the redundant 3-RRR quantise its torques likewise.
#[test]
fn hardware_chain_quantises_what_the_3rrr_law_sees_and_applies() {
    let model = parallel_3rrr();
    let r = reference();
    let br = model.most_dexterous_branches(&r.at(0.0).0).unwrap();
    let gains = ParallelGains { kp: 150.0, kd: 3.0, law: "computed_torque", force_gain: 0.0, force_damping: 0.0 };
    let opts = ParallelOptions::default();
    let ideal = run_circle(&model, opts, &r, br, gains, &ideal_chain(), 2.0).unwrap();
    for s in &ideal.samples {
        assert_eq!(s.applied, s.tau, "an ideal chain applies the law's torques at t = {}", s.t);
    }
    let coarse = Hardware {
        driver: None,
        dac: Some(DacSpec { bits: 12, range: vec![2.0] }),
        encoder: Some(EncoderSpec { pulses_per_rev: 4096, decoding: 4, gear_ratio: None, velocity: "difference".into() }),
    };
    let chain = coarse.build(Path::new("test"), 3).unwrap();
    let run = run_circle(&model, opts, &r, br, gains, &chain, 2.0).unwrap();
    let count = std::f64::consts::TAU / 16384.0;
    let lsb = 2.0 / 2048.0;
    let off_grid = |x: f64, step: f64| ((x / step) - (x / step).round()).abs();
    let (mut worst_angle, mut worst_torque, mut quantised) = (0.0f64, 0.0f64, 0usize);
    for s in &run.samples {
        for i in 0..3 {
            worst_angle = worst_angle.max(off_grid(s.sensed[i], count));
            worst_torque = worst_torque.max(off_grid(s.applied[i], lsb));
            quantised += usize::from(s.applied[i] != s.tau[i]);
        }
    }
    println!(
        "3-RRR, 4096×4 encoder + 12-bit D/A: tracking {:.3e} m (ideal {:.3e} m), sensed angles off the count grid ≤ {worst_angle:.1e} counts, \
         applied torques off the D/A grid ≤ {worst_torque:.1e} steps, {quantised} of {} torques changed by the D/A",
        run.max_tracking,
        ideal.max_tracking,
        3 * run.samples.len()
    );
    assert!(worst_angle < 1e-6 && worst_torque < 1e-6, "{worst_angle} / {worst_torque}");
    assert!(quantised > run.samples.len(), "the D/A changed only {quantised} torques");
    assert!(run.max_tracking <= 1e-3 && run.max_tracking > ideal.max_tracking, "{} vs {}", run.max_tracking, ideal.max_tracking);
    // The redundant 3-RRR through the same parts on its six joints: every
    // applied torque a whole number of D/A steps, still tracking within 1 mm.
    let chain6 = coarse.build(Path::new("test"), 6).unwrap();
    let red = run_circle_redundant(&model, OPTS, &r, br, GAINS, InternalForce::None, None, &chain6, 2.0, 0.0).unwrap();
    let worst6 = red.samples.iter().flat_map(|s| s.applied).map(|x| off_grid(x, lsb)).fold(0.0f64, f64::max);
    println!("redundant 3-RRR, same chain on six joints: tracking {:.3e} m, applied torques off the D/A grid ≤ {worst6:.1e} steps", red.max_tracking);
    assert!(worst6 < 1e-6 && red.max_tracking <= 1e-3, "{worst6} / {}", red.max_tracking);
}

#[test]
fn substep_study() {
    // Reported, not asserted: closure drift vs substeps at 1 ms.
    let model = parallel_3rrr();
    let r = reference();
    let br = model.most_dexterous_branches(&r.at(0.0).0).unwrap();
    for substeps in [1, 2, 4] {
        let gains = ParallelGains { kp: 150.0, kd: 3.0, law: "computed_torque", force_gain: 0.0, force_damping: 0.0 };
        let run = run_circle(&model, ParallelOptions { dt: 1e-3, substeps }, &r, br, gains, &ideal_chain(), 2.0).unwrap();
        println!("substeps {substeps}: closure max {:.3e} m, tracking {:.3e} m, wall {:.3} s / 2 s", run.max_closure, run.max_tracking, run.wall_s);
    }
}

#[test]
fn vertical_plane_computed_torque() {
    // Same mechanism in a vertical plane (gravity −y): the closed-chain inverse
    // dynamics carries the gravity load, PD only corrects.
    let model = mechanics::parallel::Parallel3RrrBuilder::new().gravity(Vector2::new(0.0, -9.81)).build().unwrap();
    let r = reference();
    let br = model.most_dexterous_branches(&r.at(0.0).0).unwrap();
    let gains = ParallelGains { kp: 150.0, kd: 3.0, law: "computed_torque", force_gain: 0.0, force_damping: 0.0 };
    let run = run_circle(&model, ParallelOptions::default(), &r, br, gains, &ideal_chain(), 4.0).unwrap();
    println!(
        "3-RRR vertical plane, computed torque (4 s): closure {:.3e} m, tracking {:.3e} m, FK gap {:.3e} m",
        run.max_closure, run.max_tracking, run.max_fk_gap
    );
    assert!(run.max_closure <= 1e-5 && run.max_tracking <= 1e-3 && run.max_fk_gap <= 1e-4);
}

#[test]
fn figure_eight_closed_loop() {
    let model = wire_planar_4();
    let (t_min, _) = model.tension_bounds();
    let gains = WireGains { kp: 400.0, kd: 40.0, objective: TensionObjective::Pretension(20.0), law: "tension_distribution" };
    let start = std::time::Instant::now();
    let run = run_figure_eight(&model, &eight(Vector2::zeros()), gains, &ideal_winches(), 1e-3, 8.0).unwrap();
    let wall = start.elapsed().as_secs_f64();
    println!(
        "wire figure-eight (dt 1 ms, 8 s): tracking max {:.3e} m / {:.3e} rad, min commanded tension {:.4} N (t_min {t_min} N), \
         min applied {:.4} N, out of plane {:.1e} m / {:.1e} rad, wall {wall:.3} s",
        run.max_tracking, run.max_tracking_phi, run.min_commanded, run.min_applied, run.max_out_of_plane.0, run.max_out_of_plane.1
    );
    assert_eq!(run.samples.len(), 8000);
    for s in &run.samples {
        for i in 0..4 {
            assert!(s.commanded[i] >= t_min, "t = {}: commanded {} < t_min", s.t, s.commanded[i]);
            assert!(s.applied[i] >= 0.0, "a wire pushed");
            assert!(s.lengths[i] > 0.0);
        }
    }
    assert!(run.max_tracking <= 1e-3, "tracking {}", run.max_tracking);
    assert!(run.max_out_of_plane.0 < 1e-12 && run.max_out_of_plane.1 < 1e-12);
}

/// The winches' chain is in the loop: with ideal parts the law sees the
/// body pose to round-off (forward kinematics of the exact lengths) and its
/// tensions are applied unchanged; with 0.1 mm length encoders (drum radius
/// 1 cm: gear ratio 100 /m, 157 pulses × 4 per motor turn) and a 10-bit D/A
/// on ±100 N, the sensed pose is off by about the length quantum, every
/// applied tension sits on the D/A grid, and the body still tracks within
/// 2 mm, worse than with ideal parts.
#[test]
fn hardware_chain_on_the_winches_quantises_what_the_wire_law_sees_and_applies() {
    let model = wire_planar_4();
    let gains = WireGains { kp: 400.0, kd: 40.0, objective: TensionObjective::Pretension(20.0), law: "tension_distribution" };
    let r = eight(Vector2::zeros());
    let ideal = run_figure_eight(&model, &r, gains, &ideal_winches(), 1e-3, 2.0).unwrap();
    // A sample's `sensed` is what the law saw at the start of its step: the previous sample's `pose`.
    let mut worst_sensed = 0.0f64;
    for (s, before) in ideal.samples[1..].iter().zip(&ideal.samples) {
        assert_eq!(s.applied, s.commanded.iter().map(|t| t.max(0.0)).collect::<Vec<_>>(), "ideal drivers apply the law's tensions at t = {}", s.t);
        worst_sensed = worst_sensed.max((s.sensed.to_vector() - before.pose.to_vector()).abs().max());
    }
    let coarse = Hardware {
        driver: None,
        dac: Some(DacSpec { bits: 10, range: vec![100.0] }),
        encoder: Some(EncoderSpec { pulses_per_rev: 157, decoding: 4, gear_ratio: Some(vec![100.0]), velocity: "difference".into() }),
    };
    let run = run_figure_eight(&model, &r, gains, &coarse.build(Path::new("test"), 4).unwrap(), 1e-3, 2.0).unwrap();
    let lsb = 100.0 / 512.0;
    let (mut off_grid, mut sensed_gap) = (0.0f64, 0.0f64);
    for (s, before) in run.samples[1..].iter().zip(&run.samples) {
        for t in &s.applied {
            off_grid = off_grid.max(((t / lsb) - (t / lsb).round()).abs());
        }
        sensed_gap = sensed_gap.max((s.sensed.position() - before.pose.position()).norm());
    }
    let quantum = std::f64::consts::TAU / (157.0 * 4.0) / 100.0;
    println!(
        "wire body, {quantum:.2e} m length quantum + 10-bit D/A: tracking {:.3e} m (ideal {:.3e} m), sensed pose off by ≤ {sensed_gap:.2e} m \
         (ideal ≤ {worst_sensed:.1e}), applied tensions off the D/A grid ≤ {off_grid:.1e} steps",
        run.max_tracking, ideal.max_tracking
    );
    assert!(worst_sensed < 1e-12, "ideal sensing: {worst_sensed:e}");
    assert!(off_grid < 1e-9, "tensions on the D/A grid: {off_grid}");
    assert!(sensed_gap > 0.1 * quantum && sensed_gap < 10.0 * quantum, "{sensed_gap:e} vs quantum {quantum:e}");
    assert!(run.max_tracking > ideal.max_tracking && run.max_tracking < 2e-3, "{} vs {}", run.max_tracking, ideal.max_tracking);
    // A chain of the wrong size is refused by name.
    let e = run_figure_eight(&model, &r, gains, &ideal_chain(), 1e-3, 0.1).unwrap_err();
    assert!(e.to_string().contains("one per wire"), "{e}");
}

#[test]
fn infeasible_reference_is_refused_before_the_run() {
    let model = wire_planar_4();
    let r = eight(Vector2::new(0.40, 0.38));
    // First infeasible tick, found independently.
    let dt = 1e-3;
    let first = (0..=8000)
        .map(|k| k as f64 * dt)
        .find(|&t| {
            let (p, _, a) = r.at(t);
            let w = model.gravity_wrench() - Vector3::new(model.mass() * a[0], model.mass() * a[1], model.inertia() * a[2]);
            !model.is_wrench_feasible(&p, &w)
        })
        .expect("this reference leaves the workspace");
    let err = check_reference(&model, &r, dt, 8.0).unwrap_err();
    let msg = err.to_string();
    println!("refused: {msg}");
    assert!(msg.contains(&r.at(first).0.to_string()), "{msg}");
    assert!(msg.contains("outside the wrench-feasible workspace"));
    let gains = WireGains { kp: 400.0, kd: 40.0, objective: TensionObjective::Pretension(20.0), law: "tension_distribution" };
    assert_eq!(run_figure_eight(&model, &r, gains, &ideal_winches(), dt, 8.0).unwrap_err(), err);
}

#[test]
fn internal_force_leaves_plate_motion_unchanged() {
    let model = parallel_3rrr();
    let r = reference();
    let br = model.most_dexterous_branches(&r.at(0.0).0).unwrap();
    let start = std::time::Instant::now();
    let base = run_circle_redundant(&model, OPTS, &r, br, GAINS, InternalForce::None, None, &ideal_chain6(), 4.0, 0.0).unwrap();
    let lam = Vector3::new(0.8, -0.5, 0.6);
    let inner = run_circle_redundant(&model, OPTS, &r, br, GAINS, InternalForce::Constant(lam), None, &ideal_chain6(), 4.0, 0.0).unwrap();
    let pre = run_circle_redundant(&model, OPTS, &r, br, GAINS, InternalForce::Preload { joint: 0, sign: 1.0, min_torque: 0.2 }, None, &ideal_chain6(), 4.0, 0.0).unwrap();
    let wall = start.elapsed().as_secs_f64();
    let (dp, dphi) = max_plate_difference(&base, &inner);
    let (dp2, dphi2) = max_plate_difference(&base, &pre);
    let norm_int = inner.samples.iter().zip(&base.samples).fold(0.0f64, |m, (a, b)| {
        m.max(a.commanded.iter().zip(&b.commanded).map(|(x, y)| (x - y) * (x - y)).sum::<f64>().sqrt())
    });
    let (lo0, hi0) = torque_range(&base, 0);
    let (lo1, hi1) = torque_range(&pre, 0);
    println!(
        "3-RRR 6 actuators, circle 4 s (3 runs, wall {wall:.2} s): min-norm tracking max {:.3e} m, closure max {:.2e} m; \
         |W(τ_mn + Nλ) − w| max {:.1e}; |Nλ| up to {norm_int:.3} N·m; plate difference with constant λ {dp:.3e} m / {dphi:.3e} rad, \
         with preload {dp2:.3e} m / {dphi2:.3e} rad; τ_θ0 min-norm ∈ [{lo0:.4}, {hi0:.4}] N·m, preloaded ∈ [{lo1:.4}, {hi1:.4}] N·m",
        base.max_tracking, base.max_closure, inner.max_wrench_residual.max(pre.max_wrench_residual)
    );
    assert!(inner.max_wrench_residual < 1e-12 && pre.max_wrench_residual < 1e-12);
    assert!(norm_int > 0.5, "internal term too small to prove anything");
    assert!(dp <= 1e-4 && dp2 <= 1e-4, "plate moved differently: {dp} / {dp2} m");
    assert!(dphi * model.char_length() <= 1e-4 && dphi2 * model.char_length() <= 1e-4);
    assert!(lo0 < 0.0 && hi0 > 0.0, "min-norm torque at θ0 should change sign on this task");
    assert!(lo1 >= 0.2 - 1e-12, "preload kept θ0 torque ≥ 0.2 N·m");
    assert!(base.max_tracking <= 1e-3);
}

#[test]
fn preload_removes_the_backlash_band_from_tracking() {
    let model = parallel_3rrr();
    let r = reference();
    let br = model.most_dexterous_branches(&r.at(0.0).0).unwrap();
    let band = 0.01;
    let bl = Backlash { joint: 0, band, stiffness: 200.0, damping: 0.45, motor_inertia: 1e-3, substeps: 10 };
    let rigid = Backlash { band: 0.0, ..bl };
    let settle = 1.0;
    let dur = 5.0;
    let pre = InternalForce::Preload { joint: 0, sign: 1.0, min_torque: 0.2 };
    let ideal = run_circle_redundant(&model, OPTS, &r, br, GAINS, InternalForce::None, Some(rigid), &ideal_chain6(), dur, settle).unwrap();
    let loose = run_circle_redundant(&model, OPTS, &r, br, GAINS, InternalForce::None, Some(bl), &ideal_chain6(), dur, settle).unwrap();
    let loaded = run_circle_redundant(&model, OPTS, &r, br, GAINS, pre, Some(bl), &ideal_chain6(), dur, settle).unwrap();
    for (name, run) in [("no backlash", &ideal), ("backlash ±b, min-norm", &loose), ("backlash ±b, preload", &loaded)] {
        println!(
            "{name}: tracking max {:.3e} m / {:.3e} rad, sign changes of τ_θ0 {}, ticks teeth apart {}, closure {:.2e} m",
            run.max_tracking, run.max_tracking_phi, run.sign_changes, run.ticks_apart, run.max_closure
        );
    }
    let (dp_loose, _) = max_plate_difference(&ideal, &loose);
    let (dp_loaded, _) = max_plate_difference(&ideal, &loaded);
    println!("band b = {band} rad (L1·b = {:.1e} m): |p − p_rigid| max {dp_loose:.3e} m without preload, {dp_loaded:.3e} m with", 0.2 * band);
    // Without preload the torque at θ0 reverses, the teeth separate and the
    // band shows: tracking error ×3 the rigid transmission's.
    assert!(loose.sign_changes >= 4 && loose.ticks_apart > 100);
    let band_excess = loose.max_tracking - ideal.max_tracking;
    assert!(band_excess > 1.0e-5 && loose.max_tracking > 2.0 * ideal.max_tracking, "band does not show: {band_excess}");
    // With preload the teeth never separate and the band is gone.
    assert_eq!(loaded.sign_changes, 0);
    assert_eq!(loaded.ticks_apart, 0);
    assert!(loaded.samples.iter().all(|s| s.commanded[0] >= 0.2 - 1e-12 && s.applied[0] > 0.0));
    assert!(loaded.max_tracking - ideal.max_tracking <= 0.05 * band_excess, "preloaded excess {}", loaded.max_tracking - ideal.max_tracking);
    assert!(dp_loaded <= 0.1 * dp_loose);
}

#[test]
fn wire_pretension_leaves_body_motion_unchanged() {
    // The wire body's internal force is the pretension λ n (W n = 0): the
    // figure-eight closed loop at two pretension levels moves the body the same.
    let model = wire_planar_4();
    let (t_min, _) = model.tension_bounds();
    let r = FigureEight { centre: Vector2::zeros(), a: 0.10, b: 0.05, omega: 2.0 * std::f64::consts::PI / 4.0, phi: 0.0 };
    let run = |t0: f64| run_figure_eight(&model, &r, WireGains { kp: 400.0, kd: 40.0, objective: TensionObjective::Pretension(t0), law: "tension_distribution" }, &ideal_winches(), 1e-3, 8.0).unwrap();
    let (lo, hi) = (run(10.0), run(40.0));
    let mut dp: f64 = 0.0;
    let mut dphi: f64 = 0.0;
    let mut dt_min = f64::INFINITY;
    for (a, b) in lo.samples.iter().zip(&hi.samples) {
        dp = dp.max((a.pose.position() - b.pose.position()).norm());
        dphi = dphi.max((a.pose.phi - b.pose.phi).abs());
        let mean = |t: &[f64]| t.iter().sum::<f64>() / t.len() as f64;
        dt_min = dt_min.min(mean(&b.commanded) - mean(&a.commanded));
        for s in [a, b] {
            assert!(s.commanded.iter().all(|&t| t >= t_min), "commanded below t_min at {}", s.t);
            assert!(s.applied.iter().all(|&t| t >= 0.0), "a wire pushed");
        }
    }
    println!(
        "wire figure-eight 8 s, pretension 10 N vs 40 N: mean tension higher by ≥ {dt_min:.2} N, body difference {dp:.3e} m / {dphi:.3e} rad; \
         tracking {:.3e} / {:.3e} m; min commanded {:.3} / {:.3} N",
        lo.max_tracking, hi.max_tracking, lo.min_commanded, hi.min_commanded
    );
    assert!(dt_min > 10.0, "the two runs do not differ in pretension");
    assert!(dp <= 1e-4 && dphi * 0.05 <= 1e-4, "body moved differently: {dp} m / {dphi} rad");
}

/// A mechanism's loop is a `ClosedLoop` (a law and a record) run by the one
/// loop `scenes::loops::run` through the one tick function: a joint PD law
/// written only here brings the 3-RRR, started with the plate moving at
/// 2 cm/s, back to its start angles through 4096×4 encoders (the plate coasts
/// off without it), and it sees only the sensed angles (their encoder grid
/// shows in what it reads).
#[test]
fn a_loop_defined_in_a_test_runs_through_the_one_loop() {
    use mechanics::control::SensedState;
    use scenes::loops::{run, ClosedLoop};
    use sim::parallel::ParallelWorld;
    use sim::{Rig, SimError, StopEvent};
    struct Hold {
        target: [f64; 3],
        lsb: f64,
        gain: f64,
        off_grid: f64,
        last: f64,
    }
    impl ClosedLoop for Hold {
        type Plant = ParallelWorld;
        type Sample = f64;
        type Error = SimError;
        fn control(&mut self, _: f64, s: &SensedState, _: &mut ParallelWorld, tau: &mut [f64]) -> Result<(), SimError> {
            for i in 0..3 {
                let k = s.q[i] / self.lsb;
                self.off_grid = self.off_grid.max((k - k.round()).abs());
                tau[i] = self.gain * (20.0 * (self.target[i] - s.q[i]) - 2.0 * s.qd[i]);
            }
            Ok(())
        }
        fn record(&mut self, _: f64, _: &SensedState, _: &[f64], rig: &Rig<ParallelWorld>, _: Option<&StopEvent>) -> Result<f64, SimError> {
            let th = rig.world.active_angles();
            let e = (0..3).map(|i| (th[i] - self.target[i]).abs()).fold(0.0, f64::max);
            self.last = e;
            Ok(e)
        }
    }
    let model = parallel_3rrr();
    let pose = mechanics::parallel::PlanarPose::new(0.01, -0.02, 0.05);
    let br = model.most_dexterous_branches(&pose).unwrap();
    let hw = Hardware { encoder: Some(EncoderSpec { pulses_per_rev: 4096, decoding: 4, gear_ratio: None, velocity: "engine".into() }), ..Hardware::default() };
    let chain = hw.build(Path::new("test"), 3).unwrap();
    let final_error = |gain: f64| {
        let world = ParallelWorld::new(&model, ParallelOptions::default(), &pose, &Vector3::new(0.02, 0.0, 0.0), br).unwrap();
        let mut rig = chain.rig(world).unwrap();
        let target = model.ik(&pose, br).unwrap();
        let mut hold = Hold { target, lsb: std::f64::consts::TAU / 16384.0, gain, off_grid: 0.0, last: 0.0 };
        let mut ticks = 0;
        run(&mut hold, &mut rig, &chain.adapter, 1000, &|e| e, &mut |_| {
            ticks += 1;
            std::ops::ControlFlow::Continue(())
        })
        .unwrap();
        assert_eq!(ticks, 1000);
        (hold.last, hold.off_grid)
    };
    let ((held, off_grid), (coasting, _)) = (final_error(1.0), final_error(0.0));
    eprintln!("test-only hold law, 1 s from 2 cm/s: angle error {held:.2e} rad (no law: {coasting:.2e} rad), sensed angles off the encoder grid by ≤ {off_grid:.1e} counts");
    assert!(held < 2e-3 && coasting > 10.0 * held, "held {held} rad vs coasting {coasting} rad");
    assert!(off_grid < 1e-6, "the law saw unquantised angles: {off_grid} counts off");
}
