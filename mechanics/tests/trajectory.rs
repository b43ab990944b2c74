//! §9 reference generators: derivatives against finite differences, limits
//! of trapezoidal profiles, continuity of hand paths, and the guarded move's
//! switch at the force threshold.

use mechanics::control::Reference;
use mechanics::trajectory::*;
use mechanics::transforms::{rot_x, rot_z, rotation_vector, Transform};
use nalgebra::{Vector3, Vector6};

const H: f64 = 1e-6;

fn check_scaling(s: &TimeScaling) {
    let t_end = s.duration();
    for k in 1..200 {
        let t = t_end * k as f64 / 200.0 + 1e-4; // avoid exact switch instants
        let (a, _, _) = s.sample(t - H);
        let (_, ds, dds) = s.sample(t);
        let (c, _, _) = s.sample(t + H);
        let (_, da, _) = s.sample(t - H);
        let (_, dc, _) = s.sample(t + H);
        assert!(((c - a) / (2.0 * H) - ds).abs() < 1e-6, "ṡ at {t}");
        // Sample times avoid the trapezoid's corners (s̈ jumps there).
        assert!(((dc - da) / (2.0 * H) - dds).abs() < 1e-3, "s̈ at {t}");
    }
    assert_eq!(s.sample(-1.0), (0.0, 0.0, 0.0));
    assert_eq!(s.sample(t_end + 1.0), (1.0, 0.0, 0.0));
}

#[test]
fn time_scalings_derivatives_match_finite_differences() {
    check_scaling(&TimeScaling::quintic(1.3).unwrap());
    check_scaling(&TimeScaling::trapezoid(0.5, 0.3, 1.0).unwrap()); // trapezoid
    check_scaling(&TimeScaling::trapezoid(0.05, 0.3, 1.0).unwrap()); // triangle
}

#[test]
fn trapezoid_respects_velocity_and_acceleration_limits() {
    let (d, v, a) = (0.5, 0.3, 1.0);
    let s = TimeScaling::trapezoid(d, v, a).unwrap();
    // Shortest time: d/v + v/a.
    assert!((s.duration() - (d / v + v / a)).abs() < 1e-12);
    let (mut vmax, mut amax) = (0.0f64, 0.0f64);
    for k in 0..=10_000 {
        let (_, ds, dds) = s.sample(s.duration() * k as f64 / 10_000.0);
        vmax = vmax.max(ds * d);
        amax = amax.max(dds.abs() * d);
    }
    assert!(vmax <= v * (1.0 + 1e-12) && vmax > 0.999 * v, "v {vmax}");
    assert!(amax <= a * (1.0 + 1e-12), "a {amax}");
    // Triangle: v_max never reached, a respected.
    let tri = TimeScaling::trapezoid(0.05, 0.3, 1.0).unwrap();
    assert!((tri.duration() - 2.0 * (0.05f64 / 1.0).sqrt()).abs() < 1e-12);

    // Synchronised joint move: every joint within its limits, one finishes at a limit.
    let from = vec![0.0, 1.0, -0.5];
    let to = vec![1.2, 0.8, 0.5];
    let vl = [1.0, 0.1, 2.0];
    let al = [3.0, 0.5, 1.5];
    let mv = JointMove::trapezoid(from.clone(), to.clone(), &vl, &al).unwrap();
    let mut r = JointReference::zeros(3);
    let (mut vm, mut am) = ([0.0f64; 3], [0.0f64; 3]);
    for k in 0..=20_000 {
        mv.sample_into(mv.end_time() * k as f64 / 20_000.0, &mut r);
        for i in 0..3 {
            vm[i] = vm[i].max(r.qd[i].abs());
            am[i] = am[i].max(r.qdd[i].abs());
        }
    }
    for i in 0..3 {
        assert!(vm[i] <= vl[i] * (1.0 + 1e-12) && am[i] <= al[i] * (1.0 + 1e-12), "joint {i}: {vm:?} {am:?}");
    }
    assert!((0..3).any(|i| vm[i] > 0.999 * vl[i] || am[i] > 0.999 * al[i]), "not time-optimal");
    mv.sample_into(mv.end_time() + 0.1, &mut r);
    assert_eq!(r.q, to);
}

#[test]
fn joint_moves_derivatives_match_finite_differences() {
    for mv in [
        JointMove::quintic(vec![0.1, -0.3], vec![0.9, 0.4], 1.1).unwrap().starting_at(0.2),
        JointMove::trapezoid(vec![0.1, -0.3], vec![0.9, 0.4], &[0.5, 0.5], &[2.0, 2.0]).unwrap(),
    ] {
        let (mut a, mut b, mut c) = (JointReference::zeros(2), JointReference::zeros(2), JointReference::zeros(2));
        for k in 1..50 {
            let t = mv.end_time() * k as f64 / 50.0 + 1.3e-4;
            mv.sample_into(t - H, &mut a);
            mv.sample_into(t, &mut b);
            mv.sample_into(t + H, &mut c);
            for i in 0..2 {
                assert!(((c.q[i] - a.q[i]) / (2.0 * H) - b.qd[i]).abs() < 1e-6);
                assert!(((c.qd[i] - a.qd[i]) / (2.0 * H) - b.qdd[i]).abs() < 1e-3);
            }
        }
    }
}

fn fd_hand(path: &HandPath, t: f64) {
    let (mut a, mut b, mut c) = (HandReference::default(), HandReference::default(), HandReference::default());
    path.sample_into(t - H, &mut a);
    path.sample_into(t, &mut b);
    path.sample_into(t + H, &mut c);
    let v = (c.position - a.position) / (2.0 * H);
    // ω from R(t+h) R(t−h)ᵀ ≈ exp(2h ω̂).
    let w = rotation_vector(&(c.rotation * a.rotation.transpose())) / (2.0 * H);
    let fd_twist = Vector6::new(v.x, v.y, v.z, w.x, w.y, w.z);
    assert!((fd_twist - b.velocity).norm() < 1e-6, "twist at {t}: {fd_twist:?} vs {:?}", b.velocity);
    let acc = (c.velocity - a.velocity) / (2.0 * H);
    assert!((acc - b.acceleration).norm() < 1e-3, "accel at {t}");
}

#[test]
fn hand_path_lines_circles_holds_derivatives_match_finite_differences() {
    let start = Transform::new(rot_x(0.3), Vector3::new(0.5, 0.0, 0.3));
    let target = Transform::new(rot_z(0.8) * rot_x(-0.2), Vector3::new(0.4, 0.2, 0.5));
    let path = HandPath::starting_at(&start)
        .line_to(&target, Timing::Quintic(1.2))
        .unwrap()
        .hold(0.3)
        .unwrap()
        .circle(Vector3::new(0.3, 0.2, 0.5), Vector3::z(), 1.5 * std::f64::consts::PI, Timing::Trapezoid { v_max: 0.3, a_max: 1.0 })
        .unwrap()
        .line_to(&start, Timing::Trapezoid { v_max: 0.2, a_max: 0.8 })
        .unwrap();
    let t_end = path.duration();
    for k in 1..120 {
        fd_hand(&path, t_end * k as f64 / 120.0 + 1.7e-4);
    }
    // Ends are exact; the circle keeps its radius and ends where it should.
    let mut r = HandReference::default();
    path.sample_into(1.2, &mut r);
    assert!((r.position - target.pos).norm() < 1e-12 && (r.rotation - target.rot).abs().max() < 1e-12);
    let (t_circle, _) = path.segments().nth(2).unwrap();
    let (t_next, _) = path.segments().nth(3).unwrap();
    for k in 0..=20 {
        path.sample_into(t_circle + (t_next - t_circle) * k as f64 / 20.0, &mut r);
        let d = r.position - Vector3::new(0.3, 0.2, 0.5);
        assert!((d.norm() - 0.1).abs() < 1e-12 && d.z.abs() < 1e-12);
    }
    path.sample_into(t_end + 1.0, &mut r);
    assert!((r.position - start.pos).norm() < 1e-12 && r.velocity == Vector6::zeros());
    path.sample_into(-1.0, &mut r);
    assert_eq!(r.position, start.pos);
}

/// A spring wall at distance `gap` ahead along d: the sensed force fᵀd = k · penetration.
fn wall_reading(position: Vector3<f64>, d: Vector3<f64>, start: Vector3<f64>, gap: f64) -> Vector6<f64> {
    let pen = ((position - start).dot(&d) - gap).max(0.0);
    let f = d * (1e4 * pen);
    Vector6::new(f.x, f.y, f.z, 0.0, 0.0, 0.0)
}

#[test]
fn guarded_move_switches_at_the_force_threshold_then_holds() {
    let start = Transform::translation(0.4, 0.0, 0.2);
    let d = Vector3::new(0.0, 0.0, -1.0);
    let mut gm = GuardedMove::new(&start, d * 3.0, 0.05, 0.5, 0.3, 2.0).unwrap();
    gm.hold_force = 10.0;
    gm.force_ramp = 0.2;
    gm.press_depth = 0.001;
    let mut r = Reference::zeros(6);
    r.hand.position = start.pos;
    let dt = 1e-3;
    let gap = 0.08;
    let mut switched_at = None;
    let mut last_force_below = true;
    for k in 0..4000 {
        let t = k as f64 * dt;
        // The "sensor" sees the wall at the reference position of the previous tick (ideal tracking).
        let w = wall_reading(r.hand.position, d, start.pos, gap);
        let f_along = w.fixed_rows::<3>(0).dot(&d);
        let before = gm.phase();
        let phase = gm.update(t, Some(&w), &mut r);
        if let (GuardPhase::Approach, GuardPhase::Contact { t: tc, position }) = (before, phase) {
            assert!(f_along >= 2.0 && last_force_below, "switched below the threshold");
            assert_eq!(tc, t);
            switched_at = Some((t, position));
        }
        if matches!(phase, GuardPhase::Approach) {
            assert!(f_along < 2.0);
            assert_eq!(r.force, Vector6::zeros());
        }
        last_force_below = f_along < 2.0;
        if k == 0 {
            assert!((r.hand.position - start.pos).norm() < 1e-12);
        }
    }
    let (tc, pc) = switched_at.expect("never switched");
    // The wall starts 0.08 m ahead; the threshold (2 N at 1e4 N/m) 0.2 mm further.
    let travelled = (pc - start.pos).dot(&d);
    assert!((travelled - (gap + 2e-4)).abs() < 1e-4, "switched after {travelled} m");
    // Holding: at rest at the latched point + press depth; force ramped to 10 N along d.
    assert!((r.hand.position - (pc + d * 0.001)).norm() < 1e-12 && r.hand.velocity == Vector6::zeros());
    assert!((r.force.fixed_rows::<3>(0) - d * 10.0).norm() < 1e-12);
    assert!(tc > 0.0);

    // No wall within max_travel: Missed, holding at the end of travel.
    gm.reset();
    let mut r = Reference::zeros(6);
    let mut phase = GuardPhase::Approach;
    for k in 0..10_000 {
        phase = gm.update(k as f64 * dt, Some(&Vector6::zeros()), &mut r);
    }
    assert!(matches!(phase, GuardPhase::Missed { .. }));
    assert!((r.hand.position - (start.pos + d * 0.3)).norm() < 1e-12);
}

#[test]
fn force_profile_ramps_and_holds() {
    let p = ForceProfile { target: Vector6::new(0.0, 0.0, -10.0, 0.0, 0.0, 0.0), start: 1.0, ramp: 0.5 };
    assert_eq!(p.sample(0.5), Vector6::zeros());
    assert!((p.sample(1.25)[2] + 5.0).abs() < 1e-12);
    assert_eq!(p.sample(2.0)[2], -10.0);
}
