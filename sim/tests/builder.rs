//! `ArmSpec::from_model`: placements (standard DH, modified DH, origin + axis)
//! reproduce the model's link frames, Puma 560 is adjusted with a logged note
//! (or refused in strict mode), a prismatic joint moves by the analytic amount,
//! and a URDF box link collides as that box (not the default capsule).

mod common;

use mechanics::chain::builtins;
use mechanics::kinematics::fk_all;
use nalgebra::{Isometry3, Vector3};
use sim::{AdjustedField, ArmSpec, ArmWorld, BuildOptions, Material, StepOptions};

#[test]
fn engine_link_frames_match_model_fk() {
    for name in ["planar_pp", "planar_rp", "planar_rr", "spatial_rrr", "planar_rrr", "puma560", "panda"] {
        let m = builtins::by_name(name).unwrap();
        let b = ArmSpec::from_model(&m, &BuildOptions::default()).unwrap();
        let n = m.dof();
        let mut rng = sim::Rng::new(3);
        let q: Vec<f64> = (0..n).map(|_| rng.uniform() - 0.5).collect();
        let w = ArmWorld::new(&b.spec, StepOptions::default(), &q, &vec![0.0; n]).unwrap();
        let mut d = b.model.create_data();
        fk_all(&b.model, &mut d, &q).unwrap();
        let mut err: f64 = 0.0;
        for (i, pose) in w.link_poses().iter().enumerate() {
            let t = d.frames[i + 1].to_isometry();
            err = err.max((pose.translation.vector - t.translation.vector).norm());
            err = err.max(pose.rotation.angle_to(&t.rotation));
        }
        let he = (w.hand_pose().translation.vector - d.hand.pos).norm();
        eprintln!("{name}: max link-frame error engine vs fk_all {err:.2e}, hand {he:.2e}");
        assert!(err < 1e-12 && he < 1e-12, "{name}: frames differ by {err:.3e} / hand {he:.3e}");
    }
}

#[test]
fn puma560_is_adjusted_with_a_note_and_refused_in_strict_mode() {
    let m = builtins::puma560();
    let b = ArmSpec::from_model(&m, &BuildOptions::default()).unwrap();
    for a in &b.adjustments {
        eprintln!("puma560 adjustment: {a}");
    }
    let links: Vec<usize> = b.adjustments.iter().map(|a| a.link).collect();
    assert!(links.iter().all(|&l| l == 1 || l == 3), "only links 1 and 3 change: {links:?}");
    assert!(b.adjustments.iter().any(|a| a.link == 1 && a.field == AdjustedField::Mass));
    assert!(b.adjustments.iter().any(|a| a.link == 3 && a.field == AdjustedField::PrincipalMoment));
    // Link 3 raised just enough: its new moments satisfy the triangle inequality with equality.
    let e = b.model.joints()[2].inertial.inertia.symmetric_eigenvalues();
    let mut e: Vec<f64> = e.iter().copied().collect();
    e.sort_by(f64::total_cmp);
    assert!((e[0] + e[1] - e[2]).abs() < 1e-12, "{e:?}");
    // Untouched links are bit-identical.
    for i in [1, 3, 4, 5] {
        assert_eq!(b.model.joints()[i].inertial, m.joints()[i].inertial, "link {}", i + 1);
    }
    let err = ArmSpec::from_model(&m, &BuildOptions { strict: true, ..BuildOptions::default() }).unwrap_err();
    eprintln!("strict: {err}");
    assert!(err.to_string().starts_with("link 1:"), "{err}");
    // A realisable model is not touched.
    let s = ArmSpec::from_model(&builtins::panda(), &BuildOptions { strict: true, ..BuildOptions::default() }).unwrap();
    assert!(s.adjustments.is_empty());
    assert_eq!(s.model, builtins::panda());
}

#[test]
fn prismatic_joint_moves_by_the_analytic_amount() {
    // planar_pp, vertical plane: g(q) = (0, m2 g) holds joint 2; a force F on
    // joint 1 accelerates both links: q̈1 = F / (m1 + m2).
    let b = common::built("planar_pp");
    let m1 = b.model.joints()[0].inertial.mass;
    let m2 = b.model.joints()[1].inertial.mass;
    let g = b.model.gravity().norm();
    let (f, dt, steps) = (3.0, 1e-3, 1000usize);
    let mut w = ArmWorld::new(&b.spec, StepOptions { dt, substeps: 1 }, &[0.1, 0.2], &[0.0, 0.0]).unwrap();
    for _ in 0..steps {
        w.step(&[f, m2 * g]).unwrap();
    }
    let mut q = [0.0; 2];
    w.joint_positions(&mut q);
    let a = f / (m1 + m2);
    // Semi-implicit Euler: Δq = a dt² N(N+1)/2; the continuous ½ a T² differs by O(dt).
    let discrete = a * dt * dt * (steps * (steps + 1)) as f64 / 2.0;
    let continuous = 0.5 * a * (steps as f64 * dt).powi(2);
    eprintln!("prismatic: Δq1 = {:.9} m, analytic (symplectic Euler) {discrete:.9}, ½aT² {continuous:.9}; Δq2 = {:.2e}", q[0] - 0.1, q[1] - 0.2);
    assert!((q[0] - 0.1 - discrete).abs() < 1e-9 * discrete);
    assert!((q[0] - 0.1 - continuous).abs() < 2e-3 * continuous);
    assert!((q[1] - 0.2).abs() < 1e-9);
}

/// A one-link arm (joint about y, gravity −z) whose link is the URDF box
/// 0.4 × 0.04 × 0.1 m (centred 0.2 m along x), or, without `<collision>`, the
/// default 2 cm capsule along it (to the tool 0.4 m out), dropped onto a table whose top is 0.1 m
/// below the joint; returns the angle it comes to rest at \[rad\].
fn rest_angle_on_table(with_box: bool) -> f64 {
    let collision = if with_box {
        r#"<collision><origin xyz="0.2 0 0" rpy="0 0 0"/><geometry><box size="0.4 0.04 0.1"/></geometry></collision>"#
    } else {
        ""
    };
    let urdf = format!(
        r#"<robot name="bar"><link name="base"/><link name="bar"><inertial><origin xyz="0.2 0 0" rpy="0 0 0"/><mass value="1"/><inertia ixx="0.001" ixy="0" ixz="0" iyy="0.014" iyz="0" izz="0.014"/></inertial>{collision}</link><joint name="q1" type="continuous"><parent link="base"/><child link="bar"/><origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/></joint><link name="tip"/><joint name="tool" type="fixed"><parent link="bar"/><child link="tip"/><origin xyz="0.4 0 0" rpy="0 0 0"/></joint></robot>"#
    );
    let model = mechanics::urdf::from_urdf_str(&urdf).unwrap();
    let b = ArmSpec::from_model(&model, &BuildOptions::default()).unwrap();
    assert_eq!(b.spec.links[0].geometry.len(), usize::from(with_box));
    let mut w = ArmWorld::new(&b.spec, StepOptions::default(), &[0.0], &[0.0]).unwrap();
    let table = Material { friction: 0.5, restitution: 0.0 };
    w.add_static_box(&Isometry3::translation(0.5, 0.0, -0.15), &Vector3::new(0.5, 0.3, 0.05), table);
    for _ in 0..3000 {
        w.step(&[0.0]).unwrap();
    }
    let mut q = [0.0];
    w.joint_positions(&mut q);
    q[0]
}

#[test]
fn urdf_box_link_collides_as_a_box() {
    // Rotating by θ about y lowers the box's far bottom corner (0.4, −0.05) to
    // z = −0.4 sin θ − 0.05 cos θ: it rests where that is −0.1. A capsule of
    // radius r along the link rests at 0.4 sin θ = 0.1 − r.
    let solve = |f: &dyn Fn(f64) -> f64| {
        let (mut lo, mut hi) = (0.0f64, 0.5f64);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if f(mid) < 0.0 { lo = mid } else { hi = mid }
        }
        lo
    };
    let box_theta = solve(&|t: f64| 0.4 * t.sin() + 0.05 * t.cos() - 0.1);
    let capsule_theta = solve(&|t: f64| 0.4 * t.sin() + 0.02 - 0.1);
    let (with_box, capsule) = (rest_angle_on_table(true), rest_angle_on_table(false));
    eprintln!(
        "rest angle: box link {:.3}° (analytic {:.3}°), capsule link {:.3}° (analytic {:.3}°)",
        with_box.to_degrees(),
        box_theta.to_degrees(),
        capsule.to_degrees(),
        capsule_theta.to_degrees()
    );
    assert!((with_box - box_theta).abs() < 0.2f64.to_radians(), "box link rests at {with_box}, expected {box_theta}");
    assert!((capsule - capsule_theta).abs() < 0.2f64.to_radians(), "capsule link rests at {capsule}, expected {capsule_theta}");
}

/// A one-link arm turning about the vertical z axis (gravity does no work):
/// 1 kg with its COM 0.2 m out, I_zz = 0.014 + 1 · 0.2² = 0.054 kg·m² about
/// the joint; URDF limits ±0.5 rad and `<dynamics damping="0.02">`.
fn turntable(opts: &BuildOptions) -> (ArmWorld, f64) {
    let urdf = r#"<robot name="turntable"><link name="base"/><link name="bar"><inertial><origin xyz="0.2 0 0"/><mass value="1"/><inertia ixx="0.001" ixy="0" ixz="0" iyy="0.014" iyz="0" izz="0.014"/></inertial></link>
        <joint name="q1" type="revolute"><parent link="base"/><child link="bar"/><axis xyz="0 0 1"/><limit lower="-0.5" upper="0.5" effort="10" velocity="5"/><dynamics damping="0.02"/></joint></robot>"#;
    let model = mechanics::urdf::from_urdf_str(urdf).unwrap();
    let b = ArmSpec::from_model(&model, opts).unwrap();
    (ArmWorld::new(&b.spec, StepOptions::default(), &[0.0], &[0.0]).unwrap(), 0.054)
}

#[test]
fn urdf_joint_limits_stop_a_driven_joint_at_the_limit_when_enabled() {
    let run = |joint_limits: bool| {
        let (mut w, _) = turntable(&BuildOptions { joint_limits, ..BuildOptions::default() });
        let mut q = [0.0];
        let mut peak = 0.0f64;
        for _ in 0..1000 {
            w.step(&[1.0]).unwrap(); // 1 N·m for 1 s: ½ (τ/I) t² = 9.3 rad without the limit
            w.joint_positions(&mut q);
            peak = peak.max(q[0]);
        }
        (q[0], peak)
    };
    let (free, _) = run(false);
    let (limited, peak) = run(true);
    eprintln!("driven past +0.5 rad: free q = {free:.3} rad, limited q = {limited:.5} rad (peak {peak:.5})");
    assert!(free > 9.0);
    assert!((limited - 0.5).abs() < 5e-3 && peak < 0.51, "limited {limited}, peak {peak}");
}

#[test]
fn urdf_damping_slows_a_free_spin_by_the_analytic_amount_when_enabled() {
    let (b, dt, steps) = (0.02f64, 1e-3f64, 1000usize);
    let spin = |joint_damping: bool| {
        let (mut w, _) = turntable(&BuildOptions { joint_damping, ..BuildOptions::default() });
        w.set_state(&[0.0], &[1.0]).unwrap();
        for _ in 0..steps {
            w.step(&[0.0]).unwrap();
        }
        let mut qd = [0.0];
        w.joint_velocities(&mut qd);
        qd[0]
    };
    let i: f64 = 0.054;
    // Implicit damping: ω_{k+1} = ω_k / (1 + dt b / I); continuous: ω(T) = exp(−b T / I).
    let discrete = (1.0 + dt * b / i).powi(-(steps as i32));
    let continuous = (-b * steps as f64 * dt / i).exp();
    let (free, damped) = (spin(false), spin(true));
    eprintln!("free spin 1 rad/s after 1 s: undamped {free:.9}, damped {damped:.9}, implicit Euler {discrete:.9}, exp(−bT/I) {continuous:.9}");
    assert!((free - 1.0).abs() < 1e-9);
    assert!((damped - discrete).abs() < 1e-9, "{damped} vs {discrete}");
    assert!((damped - continuous).abs() < 2e-4 * continuous);
}

#[test]
fn urdf_coulomb_friction_holds_a_small_torque_and_opposes_a_large_one_when_enabled() {
    // The turntable bar with <dynamics friction="0.1">: I = 0.054 kg·m² about the axis.
    let urdf = r#"<robot name="turntable"><link name="base"/><link name="bar"><inertial><origin xyz="0.2 0 0"/><mass value="1"/><inertia ixx="0.001" ixy="0" ixz="0" iyy="0.014" iyz="0" izz="0.014"/></inertial></link>
        <joint name="q1" type="continuous"><parent link="base"/><child link="bar"/><axis xyz="0 0 1"/><dynamics friction="0.1"/></joint></robot>"#;
    let model = mechanics::urdf::from_urdf_str(urdf).unwrap();
    let (fc, i) = (0.1f64, 0.054f64);
    let run = |joint_friction: bool, tau: f64, qd0: f64, steps: usize| {
        let b = ArmSpec::from_model(&model, &BuildOptions { joint_friction, ..BuildOptions::default() }).unwrap();
        let mut w = ArmWorld::new(&b.spec, StepOptions::default(), &[0.0], &[qd0]).unwrap();
        for _ in 0..steps {
            w.step(&[tau]).unwrap();
        }
        let mut qd = [0.0];
        w.joint_velocities(&mut qd);
        qd[0]
    };
    // |τ| < f_c: the joint sticks (it would spin up to τT/I = 0.93 rad/s without friction).
    let (free, stuck) = (run(false, 0.05, 0.0, 1000), run(true, 0.05, 0.0, 1000));
    // |τ| > f_c: it accelerates at (τ − f_c)/I.
    let slid = run(true, 0.3, 0.0, 1000);
    // Spinning at 1 rad/s with no torque: it stops after I ω / f_c = 0.54 s and stays stopped.
    let (half, stopped) = (run(true, 0.0, 1.0, 270), run(true, 0.0, 1.0, 1000));
    eprintln!("Coulomb joint friction 0.1 N·m: 0.05 N·m for 1 s → {stuck:.2e} rad/s (frictionless {free:.4}); 0.3 N·m → {slid:.5} (analytic {:.5}); spin-down from 1 rad/s: {half:.4} at 0.27 s (analytic 0.5), {stopped:.2e} at 1 s", (0.3 - fc) / i);
    assert!((free - 0.05 / i).abs() < 1e-6);
    assert!(stuck.abs() < 1e-6, "{stuck}");
    assert!((slid - (0.3 - fc) / i).abs() < 1e-3 * (0.3 - fc) / i, "{slid}");
    assert!((half - (1.0 - fc / i * 0.27)).abs() < 5e-3, "{half}");
    assert!(stopped.abs() < 1e-6, "{stopped}");
}
