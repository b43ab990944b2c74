//! §7 parallel mechanisms, analytic side: 3-RRR IK/FK of every branch and
//! assembly mode, Jacobian, both singularity types, statics by virtual work,
//! closed-chain inverse/forward dynamics; two-finger hand grasp forces, cones
//! and internal force; wire tensions, statics and the wrench-feasible workspace.

mod common;

use std::f64::consts::PI;

use common::Rng;
use mechanics::hand::{two_finger_hand, HandError};
use mechanics::parallel::{
    parallel_3rrr, Baumgarte, Branch, Branches, Parallel3Rrr, Parallel3RrrBuilder, ParallelError, PlanarPose,
    SingularityType,
};
use mechanics::wire::{wire_planar_4, TensionObjective, Wire, WireError, WireMechanism};
use nalgebra::{Vector2, Vector3, Vector4};

fn random_pose(rng: &mut Rng) -> PlanarPose {
    PlanarPose::new(rng.range(-0.06, 0.06), rng.range(-0.06, 0.06), rng.range(-0.4, 0.4))
}

fn pose_err(a: &PlanarPose, b: &PlanarPose) -> f64 {
    (a.x - b.x).abs().max((a.y - b.y).abs()).max(mechanics::parallel::wrap_angle(a.phi - b.phi).abs())
}

// ------------------------------------------------------------------ 3-RRR

#[test]
fn fk_all_recovers_pose_from_every_ik_branch_3rrr() {
    let m = parallel_3rrr();
    let mut rng = Rng(7);
    let (mut checked, mut worst, mut worst_closure, mut max_modes) = (0, 0.0f64, 0.0f64, 0);
    let mut histogram = [0usize; 9];
    for _ in 0..40 {
        let pose = random_pose(&mut rng);
        let Ok(all) = m.ik_all(&pose) else { continue };
        for theta in all {
            let modes = m.fk_all(&theta);
            assert!(modes.len() <= 6, "more than 6 assembly modes: {:?}", modes.as_slice());
            histogram[modes.len()] += 1;
            max_modes = max_modes.max(modes.len());
            let best = modes.as_slice().iter().map(|p| pose_err(p, &pose)).fold(f64::INFINITY, f64::min);
            assert!(best < 1e-9, "pose {pose} not among the {} modes for θ = {theta:?}: best error {best:e}", modes.len());
            worst = worst.max(best);
            for p in modes.as_slice() {
                let c = m.closure_residual(&theta, p);
                assert!(c <= 1e-9, "mode {p} violates closure by {c:e}");
                worst_closure = worst_closure.max(c);
            }
            checked += 1;
        }
    }
    assert!(checked >= 200, "only {checked} triples checked");
    eprintln!("fk_all: {checked} active triples, worst pose error {worst:.2e}, worst closure {worst_closure:.2e}, modes histogram {histogram:?}");
}

#[test]
fn fk_all_is_complete_against_multistart_newton_3rrr() {
    // Certificate of completeness: Newton from a 5 × 5 × 12 grid of starts finds no
    // assembly mode that the polynomial FK missed; a dissimilar base/plate
    // geometry reaches Gosselin's bound of 6 modes, never more.
    let geoms = [
        parallel_3rrr(),
        Parallel3RrrBuilder::new().plate_radius(0.15).plate_joint_offset(0.7).link_lengths(0.15, 0.3).build().unwrap(),
    ];
    let mut rng = Rng(11);
    let mut max_modes = [0; 2];
    for (gi, m) in geoms.iter().enumerate() {
        for _ in 0..80 {
            let theta = [rng.range(-PI, PI), rng.range(-PI, PI), rng.range(-PI, PI)];
            let modes = m.fk_all(&theta);
            assert!(modes.len() <= 6);
            max_modes[gi] = max_modes[gi].max(modes.len());
            for p in modes.as_slice() {
                assert!(m.closure_residual(&theta, p) <= 1e-9);
            }
            for ix in 0..5 {
                for iy in 0..5 {
                    for ip in 0..12 {
                        let start = PlanarPose::new(-0.3 + 0.15 * ix as f64, -0.3 + 0.15 * iy as f64, -3.0 + 0.5 * ip as f64);
                        if let Ok(p) = m.fk_tracking(&theta, &start) {
                            assert!(
                                modes.as_slice().iter().any(|q| pose_err(q, &p) < 1e-8),
                                "multistart found {p} missing from {:?} (θ = {theta:?})",
                                modes.as_slice()
                            );
                        }
                    }
                }
            }
        }
    }
    eprintln!("fk_all: max modes default {} / dissimilar geometry {}", max_modes[0], max_modes[1]);
    assert_eq!(max_modes[1], 6);
}

#[test]
fn fk_tracking_follows_the_mode_along_a_circle_3rrr() {
    let m = parallel_3rrr();
    let br = Branches([Branch::Plus; 3]);
    let mut prev = PlanarPose::new(0.03, 0.0, 0.0);
    let mut worst = 0.0f64;
    for k in 1..=1000 {
        let s = 2.0 * std::f64::consts::PI * k as f64 / 1000.0;
        let target = PlanarPose::new(0.03 * s.cos(), 0.03 * s.sin(), 0.1 * s.sin());
        let theta = m.ik(&target, br).unwrap();
        let got = m.fk_tracking(&theta, &prev).unwrap();
        worst = worst.max(pose_err(&got, &target));
        prev = got;
    }
    assert!(worst < 1e-9, "tracking error {worst:e}");
}

fn fd_jacobian(m: &Parallel3Rrr, theta: &[f64; 3], pose: &PlanarPose) -> nalgebra::Matrix3<f64> {
    let h = 1e-6;
    let mut j = nalgebra::Matrix3::zeros();
    for c in 0..3 {
        let (mut tp, mut tm) = (*theta, *theta);
        tp[c] += h;
        tm[c] -= h;
        let pp = m.fk_tracking(&tp, pose).unwrap().to_vector();
        let pm = m.fk_tracking(&tm, pose).unwrap().to_vector();
        j.set_column(c, &((pp - pm) / (2.0 * h)));
    }
    j
}

#[test]
fn jacobian_matches_finite_differences_3rrr() {
    let m = parallel_3rrr();
    let mut rng = Rng(3);
    let mut worst = 0.0f64;
    for _ in 0..20 {
        let pose = random_pose(&mut rng);
        for b in Branches::ALL {
            let Ok(theta) = m.ik(&pose, b) else { continue };
            if m.singularity(&theta, &pose).detect(0.05).is_some() {
                continue;
            }
            let j = m.jacobian(&theta, &pose).unwrap();
            let jf = fd_jacobian(&m, &theta, &pose);
            let err = (j - jf).abs().max() / j.abs().max().max(1.0);
            assert!(err < 1e-7, "J vs FD {err:e} at {pose} {b:?}\nJ = {j}\nFD = {jf}");
            worst = worst.max(err);
        }
    }
    eprintln!("3-RRR Jacobian vs central FD: worst {worst:.2e}");
}

#[test]
fn serial_singularity_detected_with_distance_3rrr() {
    // Sub-arm 0 (base at 90°) is stretched when |C₀ − B₀| = L1 + L2 = 0.4 m:
    // plate at (0, −0.2, 0) puts C₀ at (0, −0.1).
    let m = parallel_3rrr();
    let mut last = f64::INFINITY;
    for eps in [1e-2, 1e-4, 1e-6, 1e-10] {
        let pose = PlanarPose::new(0.0, -0.2 + eps, 0.0);
        let theta = m.ik(&pose, Branches([Branch::Plus; 3])).unwrap();
        let s = m.singularity(&theta, &pose);
        assert!(s.type1 < last, "distance must shrink towards the singularity");
        assert_eq!(s.type1_arm, 0);
        last = s.type1;
    }
    let pose = PlanarPose::new(0.0, -0.2 + 1e-10, 0.0);
    let theta = m.ik(&pose, Branches([Branch::Plus; 3])).unwrap();
    assert_eq!(m.singularity(&theta, &pose).detect(1e-4), Some(SingularityType::Serial));
    // Beyond reach: IK refuses, naming the arm.
    let err = m.ik(&PlanarPose::new(0.0, -0.21, 0.0), Branches([Branch::Plus; 3])).unwrap_err();
    assert!(matches!(err, ParallelError::Unreachable { arm: 0, .. }), "{err}");
    // Home is far from both types.
    let home = PlanarPose::default();
    let theta = m.ik(&home, Branches([Branch::Plus; 3])).unwrap();
    let s = m.singularity(&theta, &home);
    assert!(s.type1 > 0.5 && s.type2 > 0.1, "{s:?}");
    assert_eq!(s.detect(1e-3), None);
}

#[test]
fn parallel_singularity_detected_with_distance_3rrr() {
    // At φ = 2 asin(1/3) one branch puts every elbow at radius Rb on the ray
    // through its plate joint: the distal links are radial, concurrent at the
    // plate centre, det A = 0.
    let m = parallel_3rrr();
    let phi = 2.0 * (1.0f64 / 3.0).asin();
    let pose = PlanarPose::new(0.0, 0.0, phi);
    let (mut best, mut best_theta) = (f64::INFINITY, [0.0; 3]);
    for b in Branches::ALL {
        let theta = m.ik(&pose, b).unwrap();
        let s = m.singularity(&theta, &pose);
        if s.type2 < best {
            best = s.type2;
            best_theta = theta;
        }
    }
    assert!(best < 1e-12, "type-2 distance {best:e}");
    let s = m.singularity(&best_theta, &pose);
    assert_eq!(s.detect(1e-9), Some(SingularityType::Parallel));
    assert!(matches!(m.jacobian(&best_theta, &pose), Err(ParallelError::ParallelSingular { .. })));
    // The measure grows continuously away from it.
    let off = PlanarPose::new(0.0, 0.0, phi + 0.05);
    let b = m.branches_of(&best_theta, &pose);
    let theta_off = m.ik(&off, b).unwrap();
    let d_off = m.singularity(&theta_off, &off).type2;
    assert!(d_off > 1e-3 && d_off < 0.5, "type-2 distance 0.05 rad away: {d_off}");
}

#[test]
fn most_dexterous_branches_are_farthest_from_both_singularities_3rrr() {
    // Against an exhaustive search over the 8 combinations at random poses:
    // the chosen branches reach the pose and no reachable combination has a
    // larger min(type 1, type 2) distance; a pose out of reach has none.
    let m = parallel_3rrr();
    let mut rng = Rng(11);
    let margin = |pose: &PlanarPose, b: Branches| m.ik(pose, b).ok().map(|th| {
        let s = m.singularity(&th, pose);
        s.type1.min(s.type2)
    });
    let mut chosen_margins = Vec::new();
    for _ in 0..50 {
        let pose = random_pose(&mut rng);
        let best = Branches::ALL.iter().filter_map(|&b| margin(&pose, b)).fold(f64::NEG_INFINITY, f64::max);
        match m.most_dexterous_branches(&pose) {
            Some(b) => {
                let got = margin(&pose, b).expect("the chosen branches reach the pose");
                assert_eq!(got, best, "{pose}");
                chosen_margins.push(got);
            }
            None => assert_eq!(best, f64::NEG_INFINITY, "{pose}: a branch reaches it"),
        }
    }
    assert!(chosen_margins.len() >= 40 && chosen_margins.iter().all(|&g| g > 0.0), "{chosen_margins:?}");
    assert_eq!(m.most_dexterous_branches(&PlanarPose::new(5.0, 0.0, 0.0)), None);
}

#[test]
fn statics_torques_equal_virtual_work_power_3rrr() {
    let m = parallel_3rrr();
    let mut rng = Rng(5);
    let mut worst = 0.0f64;
    for _ in 0..50 {
        let pose = random_pose(&mut rng);
        let b = Branches::ALL[(rng.f64() * 8.0) as usize];
        let Ok(theta) = m.ik(&pose, b) else { continue };
        if m.singularity(&theta, &pose).detect(1e-3).is_some() {
            continue;
        }
        let f = Vector3::new(rng.range(-10.0, 10.0), rng.range(-10.0, 10.0), rng.range(-1.0, 1.0));
        let tau = m.actuator_torques(&theta, &pose, &f).unwrap();
        let thd = Vector3::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(-1.0, 1.0));
        let xd = m.jacobian(&theta, &pose).unwrap() * thd;
        let (pa, pp) = (tau.dot(&thd), f.dot(&xd));
        let err = (pa - pp).abs() / (1.0 + pp.abs());
        assert!(err < 1e-9, "τᵀθ̇ = {pa}, fᵀẋ = {pp}");
        worst = worst.max(err);
    }
    eprintln!("3-RRR virtual-work balance: worst {worst:.2e}");
}

#[test]
fn inverse_then_forward_dynamics_returns_acceleration_3rrr() {
    let models = [parallel_3rrr(), Parallel3RrrBuilder::new().gravity(Vector2::new(0.0, -9.81)).build().unwrap()];
    let mut rng = Rng(9);
    let mut worst = 0.0f64;
    for m in &models {
        for _ in 0..30 {
            let pose = random_pose(&mut rng);
            let b = Branches::ALL[(rng.f64() * 8.0) as usize];
            let Ok(theta) = m.ik(&pose, b) else { continue };
            if m.singularity(&theta, &pose).detect(1e-2).is_some() {
                continue;
            }
            let xd = Vector3::new(rng.range(-0.2, 0.2), rng.range(-0.2, 0.2), rng.range(-1.0, 1.0));
            let xdd = Vector3::new(rng.range(-2.0, 2.0), rng.range(-2.0, 2.0), rng.range(-10.0, 10.0));
            let tau = m.inverse_dynamics(&pose, &xd, &xdd, b).unwrap();
            let st = m.state_from_plate(&pose, &xd, b).unwrap();
            assert!(m.constraint(&st.q).abs().max() < 1e-14);
            assert!((m.constraint_jacobian(&st.q) * st.qd).abs().max() < 1e-13);
            let acc = m.forward_dynamics(&st, &tau, Baumgarte::default()).unwrap();
            let got = acc.qdd.fixed_rows::<3>(6).into_owned();
            let err = (got - xdd).abs().max() / xdd.abs().max().max(1.0);
            assert!(err < 1e-8, "ẍ in {xdd}, out {got}");
            worst = worst.max(err);
        }
    }
    eprintln!("3-RRR ID → FD: worst relative acceleration error {worst:.2e}");
}

fn circle(t: f64) -> (PlanarPose, Vector3<f64>, Vector3<f64>) {
    let (w, r, a) = (2.0 * std::f64::consts::PI, 0.03, 0.1);
    let (s, c) = (w * t).sin_cos();
    (
        PlanarPose::new(r * c, r * s, a * s),
        Vector3::new(-r * w * s, r * w * c, a * w * c),
        Vector3::new(-r * w * w * c, -r * w * w * s, -a * w * w * s),
    )
}

#[test]
fn computed_torque_on_forward_dynamics_tracks_and_baumgarte_bounds_closure_3rrr() {
    // Vertical 3-RRR follows a 30 mm circle for 1 s: τ = ID(reference) + PD on the
    // active joints, integrated by semi-implicit Euler at 1 ms on the
    // Lagrange-multiplier forward dynamics.
    let m = Parallel3RrrBuilder::new().gravity(Vector2::new(0.0, -9.81)).build().unwrap();
    let b = Branches([Branch::Plus; 3]);
    let run = |stab: Baumgarte| {
        let dt = 1e-3;
        let (p0, v0, _) = circle(0.0);
        let mut st = m.state_from_plate(&p0, &v0, b).unwrap();
        let (mut closure, mut track) = (0.0f64, 0.0f64);
        for k in 0..1000 {
            let (p, v, a) = circle(k as f64 * dt);
            let mut tau = m.inverse_dynamics(&p, &v, &a, b).unwrap();
            let th = m.ik(&p, b).unwrap();
            let thd = m.jacobian(&th, &p).unwrap().try_inverse().unwrap() * v;
            for i in 0..3 {
                tau[i] += 400.0 * (th[i] - st.q[2 * i]) + 40.0 * (thd[i] - st.qd[2 * i]);
            }
            let acc = m.forward_dynamics(&st, &tau, stab).unwrap();
            st.qd += dt * acc.qdd;
            st.q += dt * st.qd;
            closure = closure.max(m.constraint(&st.q).abs().max());
            track = track.max(st.plate_pose().distance(&circle((k + 1) as f64 * dt).0, 0.0));
        }
        (closure, track)
    };
    let (c_b, t_b) = run(Baumgarte::default());
    let (c_0, _) = run(Baumgarte { alpha: 0.0, beta: 0.0 });
    eprintln!("3-RRR circle 1 s at 1 ms: closure {c_b:.2e} m with Baumgarte 20/20, {c_0:.2e} m without; tracking {t_b:.2e} m");
    assert!(c_b < 5e-5 && c_b < 0.2 * c_0, "closure {c_b:e} (unstabilised {c_0:e})");
    assert!(t_b < 1e-3, "tracking {t_b:e}");
}

// ------------------------------------------------------------------ hand

#[test]
fn grasp_forces_match_analytic_antipodal_solution_hand() {
    // Antipodal horizontal grasp of weight W: each finger carries W/2 tangentially
    // and the minimum-norm normal force is max(f_min, W / (2 μ)).
    for mass in [0.1, 0.3] {
        let mut hand = two_finger_hand();
        hand.object.mass = mass;
        let g = hand.nominal_grasp().unwrap();
        let w = hand.gravity_wrench();
        let sol = hand.grasp_forces(&g, &w).unwrap();
        let weight = mass * 9.81;
        let fnorm = (weight / (2.0 * hand.mu)).max(hand.min_normal_force);
        let expected = Vector4::new(fnorm, weight / 2.0, -fnorm, weight / 2.0);
        let err = (sol.forces - expected).abs().max();
        assert!(err < 1e-6, "m = {mass}: {} vs {expected}", sol.forces);
        assert!(hand.in_cones(&g, &sol.forces, 1e-8));
        assert!((hand.grasp_matrix(&g) * sol.forces + w).abs().max() < 1e-8);
        eprintln!("hand m = {mass} kg: f = {:?}, analytic error {err:.1e}", sol.forces.as_slice());
    }
}

#[test]
fn internal_force_lies_in_null_space_of_grasp_matrix_hand() {
    let hand = two_finger_hand();
    let mut rng = Rng(21);
    for _ in 0..50 {
        let centre = Vector2::new(rng.range(-0.02, 0.02), rng.range(0.08, 0.12));
        let a0 = std::f64::consts::PI + rng.range(-0.5, 0.5);
        let a1 = rng.range(-0.5, 0.5);
        let Ok(g) = hand.grasp_disk(centre, [a0, a1], [Branch::Plus, Branch::Minus]) else { continue };
        let gm = hand.grasp_matrix(&g);
        let e = hand.internal_force(&g);
        assert!((gm * e).abs().max() < 1e-14);
        assert!((e.norm() - 1.0).abs() < 1e-14);
        // null(G) is one-dimensional and spanned by e.
        let svd = gm.transpose().svd(false, false);
        assert!(svd.singular_values.min() > 1e-6);
        // Adding squeeze keeps the object wrench.
        let f = Vector4::new(1.0, 0.2, -1.0, 0.3);
        assert!((gm * (f + 3.0 * e) - gm * f).abs().max() < 1e-13);
        // Fingertips are on the contacts.
        for k in 0..2 {
            assert!((hand.fingers[k].fk(&g.finger_q[k]) - g.contacts[k].point).norm() < 1e-14);
        }
    }
}

#[test]
fn grasp_forces_inside_cones_for_random_wrenches_hand() {
    let hand = two_finger_hand();
    let mut rng = Rng(33);
    let mut solved = 0;
    for _ in 0..40 {
        let centre = Vector2::new(rng.range(-0.01, 0.01), rng.range(0.09, 0.11));
        let g = hand.grasp_disk(centre, [std::f64::consts::PI + rng.range(-0.3, 0.3), rng.range(-0.3, 0.3)], [Branch::Plus, Branch::Minus]).unwrap();
        let w = hand.gravity_wrench() + Vector3::new(rng.range(-2.0, 2.0), rng.range(-2.0, 2.0), rng.range(-0.02, 0.02));
        match hand.grasp_forces(&g, &w) {
            Ok(sol) => {
                solved += 1;
                assert!(hand.in_cones(&g, &sol.forces, 1e-7), "outside cone: {:?}", sol);
                assert!((hand.grasp_matrix(&g) * sol.forces + w).abs().max() < 1e-7);
                for k in 0..2 {
                    assert!(sol.normal[k] >= hand.min_normal_force - 1e-7 && sol.normal[k] <= hand.max_normal_force + 1e-7);
                }
                // τ = J_hᵀ f by virtual work.
                let qd = Vector4::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(-1.0, 1.0));
                let v = hand.hand_jacobian(&g) * qd;
                assert!((sol.torques.dot(&qd) - sol.forces.dot(&v)).abs() < 1e-12);
            }
            Err(HandError::Infeasible { .. }) => {}
            Err(e) => panic!("{e}"),
        }
    }
    assert!(solved >= 30, "{solved}");
}

#[test]
fn wrench_beyond_friction_cones_reported_infeasible_hand() {
    let hand = two_finger_hand();
    let g = hand.nominal_grasp().unwrap();
    // Capacity in y: 2 μ f_max = 32 N; ask for 100 N.
    let err = hand.grasp_forces(&g, &Vector3::new(0.0, -100.0, 0.0)).unwrap_err();
    assert!(matches!(err, HandError::Infeasible { .. }), "{err}");
    assert!(err.to_string().contains("-100.0000 N"), "{err}");
    // Frictionless fingers cannot hold any weight.
    let mut slippery = two_finger_hand();
    slippery.mu = 0.0;
    assert!(matches!(slippery.grasp_forces(&g, &slippery.gravity_wrench()), Err(HandError::Infeasible { .. })));
    // Just inside the capacity it is feasible.
    assert!(hand.grasp_forces(&g, &Vector3::new(0.0, -31.0, 0.0)).is_ok());
}

// ------------------------------------------------------------------ wire

#[test]
fn tensions_at_least_t_min_and_balance_statics_wire() {
    let wm = wire_planar_4();
    let (t_min, t_max) = wm.tension_bounds();
    let w = wm.gravity_wrench();
    let mut rng = Rng(44);
    let mut n_ok = 0;
    for _ in 0..300 {
        let pose = PlanarPose::new(rng.range(-0.3, 0.3), rng.range(-0.3, 0.3), rng.range(-0.2, 0.2));
        for obj in [TensionObjective::MinNorm, TensionObjective::Pretension(30.0)] {
            match wm.tensions(&pose, &w, obj) {
                Ok(t) => {
                    n_ok += 1;
                    assert!(t.t.iter().all(|&x| x >= t_min && x <= t_max), "{:?}", t.t);
                    let tv = nalgebra::DVector::from_vec(t.t.clone());
                    let res = (wm.structure_matrix(&pose) * tv + w).abs().max();
                    assert!(res < 1e-9, "W t + w = {res:e}");
                    // Exact m = 4 solution = clarabel's QP optimum.
                    let q = wm.tensions_clarabel(&pose, &w, obj).unwrap();
                    let d = t.t.iter().zip(&q.t).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
                    assert!(d < 1e-5, "exact {:?} vs clarabel {:?}", t.t, q.t);
                }
                Err(WireError::OutsideWorkspace { .. }) => {}
                Err(e) => panic!("{e}"),
            }
        }
    }
    assert!(n_ok > 400, "{n_ok}");
}

#[test]
fn tension_margin_exact_matches_lp_wire() {
    let wm = wire_planar_4();
    let w = wm.gravity_wrench() + Vector3::new(3.0, -2.0, 0.1);
    let mut rng = Rng(45);
    for _ in 0..40 {
        let pose = PlanarPose::new(rng.range(-0.45, 0.45), rng.range(-0.45, 0.45), rng.range(-0.3, 0.3));
        let exact = wm.tension_margin(&pose, &w).unwrap();
        let lp = wm.tension_margin_clarabel(&pose, &w).unwrap();
        assert!((exact - lp).abs() < 1e-5 * (1.0 + exact.abs()), "{pose}: exact {exact} vs LP {lp}");
        assert_eq!(exact >= 0.0, wm.tensions(&pose, &w, TensionObjective::MinNorm).is_ok());
    }
}

#[test]
fn infeasible_pose_refused_with_message_naming_it_wire() {
    let wm = wire_planar_4();
    let pose = PlanarPose::new(0.44, 0.44, 0.0);
    let err = wm.tensions(&pose, &wm.gravity_wrench(), TensionObjective::MinNorm).unwrap_err();
    let msg = err.to_string();
    assert!(matches!(err, WireError::OutsideWorkspace { .. }), "{msg}");
    assert!(msg.contains("x = 0.440000 m, y = 0.440000 m"), "{msg}");
    let path = [PlanarPose::default(), PlanarPose::new(0.1, 0.0, 0.0), pose];
    let err = wm.check_poses(&path, &wm.gravity_wrench()).unwrap_err();
    assert!(matches!(err, WireError::OutsideWorkspace { pose: p, .. } if p == pose));
    assert!(wm.check_poses(&path[..2], &wm.gravity_wrench()).is_ok());
}

#[test]
fn workspace_grid_agrees_with_pointwise_feasibility_wire() {
    let wm = wire_planar_4();
    let w = wm.gravity_wrench();
    let grid = wm.workspace((-0.45, 0.45), (-0.45, 0.45), 31, 31, 0.0, &w);
    let frac = grid.feasible_fraction();
    assert!(frac > 0.2 && frac < 1.0, "feasible fraction {frac}");
    assert!(grid.feasible(15, 15), "centre must be feasible");
    for (iy, y) in grid.y.iter().enumerate().step_by(5) {
        for (ix, x) in grid.x.iter().enumerate().step_by(5) {
            let p = PlanarPose::new(*x, *y, 0.0);
            assert_eq!(grid.feasible(ix, iy), wm.tensions(&p, &w, TensionObjective::MinNorm).is_ok());
        }
    }
    assert_eq!(grid.to_csv().lines().count(), 31 * 31 + 1);
    eprintln!("wire_planar_4 wrench-feasible fraction of [-0.45, 0.45]² at φ = 0: {frac:.3}");
}

#[test]
fn five_wires_solved_by_clarabel_wire() {
    let base = wire_planar_4();
    let mut wires = base.wires().to_vec();
    wires.push(Wire { anchor: Vector2::new(0.0, 0.5), attachment: Vector2::new(0.0, 0.05) });
    let wm = WireMechanism::new(wires, base.mass(), base.inertia(), base.gravity(), 5.0, 100.0).unwrap();
    let pose = PlanarPose::new(0.05, -0.1, 0.1);
    let t = wm.tensions(&pose, &wm.gravity_wrench(), TensionObjective::MinNorm).unwrap();
    assert_eq!(t.t.len(), 5);
    assert!(t.t.iter().all(|&x| x >= 5.0));
    let res = (wm.structure_matrix(&pose) * nalgebra::DVector::from_vec(t.t) + wm.gravity_wrench()).abs().max();
    assert!(res < 1e-6, "{res:e}");
    assert!(wm.tension_margin(&pose, &wm.gravity_wrench()).unwrap() >= 0.0);
}

#[test]
fn wire_forward_kinematics_inverts_the_lengths_and_pose_rates_invert_the_length_rates_wire() {
    let wm = wire_planar_4();
    let mut rng = Rng(71);
    let (mut worst_pose, mut worst_rate, mut worst_fd) = (0.0f64, 0.0f64, 0.0f64);
    for _ in 0..300 {
        let truth = PlanarPose::new(rng.range(-0.3, 0.3), rng.range(-0.3, 0.3), rng.range(-0.3, 0.3));
        let l = wm.wire_lengths(&truth);
        // From a guess 5 cm and 0.1 rad off.
        let guess = PlanarPose::new(truth.x + 0.05, truth.y - 0.05, truth.phi + 0.1);
        let fk = wm.forward_kinematics(&l, &guess).unwrap();
        worst_pose = worst_pose.max((fk.to_vector() - truth.to_vector()).abs().max());
        // l̇ = −Wᵀ ẋ against central differences of the lengths, and back.
        let v = Vector3::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(-2.0, 2.0));
        let mut rates = [0.0; 4];
        wm.length_rates(&truth, &v, &mut rates);
        let h = 1e-6;
        let (lp, lm) = (wm.wire_lengths(&PlanarPose::from_vector(&(truth.to_vector() + v * h))), wm.wire_lengths(&PlanarPose::from_vector(&(truth.to_vector() - v * h))));
        for i in 0..4 {
            worst_fd = worst_fd.max(((lp[i] - lm[i]) / (2.0 * h) - rates[i]).abs());
        }
        worst_rate = worst_rate.max((wm.pose_rates(&truth, &rates).unwrap() - v).abs().max());
    }
    eprintln!("wire FK: max pose error {worst_pose:.2e}, rate round trip {worst_rate:.2e}, l̇ vs central differences {worst_fd:.2e}");
    assert!(worst_pose < 1e-12 && worst_rate < 1e-12 && worst_fd < 1e-8);

    // Inconsistent lengths (one wire measured 1 mm long): the least-squares pose, W (l(x) − l_m) = 0.
    let truth = PlanarPose::new(0.1, -0.05, 0.05);
    let mut l = wm.wire_lengths(&truth);
    l[2] += 1e-3;
    let fk = wm.forward_kinematics(&l, &truth).unwrap();
    let r: Vec<f64> = wm.wire_lengths(&fk).iter().zip(&l).map(|(a, b)| a - b).collect();
    let grad = wm.structure_matrix(&fk) * nalgebra::DVector::from_vec(r.clone());
    assert!(grad.abs().max() < 1e-12, "normal equations: {grad}");
    assert!((fk.position() - truth.position()).norm() < 2e-3 && r.iter().all(|x| x.abs() < 1e-3), "{fk} {r:?}");
    // A wrong count is refused by name.
    assert!(matches!(wm.forward_kinematics(&l[..3], &truth), Err(WireError::ForwardKinematics { .. })));
}
