//! §3.3 inverse kinematics: FK∘IK round trips over ≥ 1000 random
//! configurations per closed form (every branch reproduces the pose to 1e-9,
//! right branch counts away from singularities), numerical IK on Puma 560 and
//! Panda, and `Unreachable` beyond reach.

mod common;

use std::f64::consts::PI;

use common::{random_q, Rng};
use mechanics::arms::PlanarRr;
use mechanics::chain::builtins::{self as b, SpatialRrrParams};
use mechanics::ik::closed_form::{self, Puma560Params};
use mechanics::ik::numerical::{solve, IkOptions, IkTarget};
use mechanics::ik::IkError;
use mechanics::transforms::{wrap_angle, Transform};
use nalgebra::{Vector2, Vector3};

fn contains<const N: usize>(sols: &[[f64; N]], q: &[f64]) -> bool {
    sols.iter().any(|s| s.iter().zip(q).all(|(a, b)| wrap_angle(a - b).abs() < 1e-7))
}

fn distinct<const N: usize>(sols: &[[f64; N]]) -> bool {
    (0..sols.len()).all(|i| (i + 1..sols.len()).all(|k| sols[i].iter().zip(&sols[k]).any(|(a, b)| wrap_angle(a - b).abs() > 1e-6)))
}

#[test]
fn ik_planar_pp_rp_rr_round_trip() {
    let mut rng = Rng(31);
    let (pp, rp, rr_model) = (b::planar_pp(), b::planar_rp(), b::planar_rr());
    let rr = PlanarRr::default();
    for _ in 0..1000 {
        let q = [rng.range(-1.0, 1.0), rng.range(0.05, 1.0)];
        let p = pp.fkine(&q).unwrap().pos.xy();
        let sols = closed_form::planar_pp(&p);
        assert_eq!(sols.len(), 1);
        assert!((pp.fkine(&sols[0]).unwrap().pos.xy() - p).norm() < 1e-15);

        let q = [rng.range(-PI, PI), rng.range(0.05, 1.0)];
        let p = rp.fkine(&q).unwrap().pos.xy();
        let sols = closed_form::planar_rp(&p);
        assert_eq!(sols.len(), 2);
        assert!(contains(&sols, &q));
        for s in &sols {
            assert!((rp.fkine(s).unwrap().pos.xy() - p).norm() < 1e-9);
        }

        let q = [rng.range(-PI, PI), rng.range(-PI, PI)];
        if q[1].sin().abs() < 1e-3 {
            continue;
        }
        let t = rr_model.fkine(&q).unwrap();
        let sols = closed_form::planar_rr(rr.l1, rr.l2, &t.pos.xy()).unwrap();
        assert_eq!(sols.len(), 2, "elbow up and down");
        assert!(sols[0][1] > 0.0 && sols[1][1] < 0.0);
        assert!(contains(&sols, &q));
        for s in &sols {
            // Planar: the position fixes the pose up to the hand angle, which differs per branch.
            assert!((rr_model.fkine(s).unwrap().pos - t.pos).norm() < 1e-9);
        }
    }
    // Boundary: one solution; beyond reach: Unreachable with the distance.
    let sols = closed_form::planar_rr(rr.l1, rr.l2, &Vector2::new(rr.l1 + rr.l2, 0.0)).unwrap();
    assert_eq!(sols.len(), 1);
    match closed_form::planar_rr(rr.l1, rr.l2, &Vector2::new(1.0, 0.0)) {
        Err(IkError::Unreachable { best_residual, .. }) => assert!((best_residual - 0.3).abs() < 1e-12),
        other => panic!("{other:?}"),
    }
    assert!(closed_form::planar_rr(rr.l1, rr.l2, &Vector2::new(0.05, 0.0)).is_err());
}

#[test]
fn ik_spatial_rrr_returns_four_branches() {
    let m = b::spatial_rrr();
    let p = SpatialRrrParams::default();
    let mut rng = Rng(32);
    let mut checked = 0;
    while checked < 1000 {
        let q = [rng.range(-PI, PI), rng.range(-PI, PI), rng.range(-PI, PI)];
        let t = m.fkine(&q).unwrap();
        if q[2].sin().abs() < 1e-3 || t.pos.xy().norm() < 1e-3 {
            continue; // elbow stretched/folded or hand on the q1 axis
        }
        checked += 1;
        let sols = closed_form::spatial_rrr(&p, &t.pos).unwrap();
        assert_eq!(sols.len(), 4);
        assert!(distinct(&sols) && contains(&sols, &q));
        for s in &sols {
            assert!((m.fkine(s).unwrap().pos - t.pos).norm() < 1e-9);
        }
    }
    assert!(matches!(closed_form::spatial_rrr(&p, &Vector3::new(2.0, 0.0, 0.4)), Err(IkError::Unreachable { .. })));
}

#[test]
fn ik_returns_all_branches_puma560() {
    let m = b::puma560();
    let p = Puma560Params::default();
    let mut rng = Rng(33);
    let mut checked = 0;
    while checked < 2000 {
        let q: Vec<f64> = (0..6).map(|_| rng.range(-PI, PI)).collect();
        // Away from singularities: wrist (s5), elbow (stretched), shoulder (wrist centre on the z0 axis).
        let beta = 0.4318f64.atan2(0.0203);
        let wrist_c = m.fkine_all(&q).unwrap()[4].pos;
        let off_axis = (wrist_c.xy().norm_squared() - 0.15005f64.powi(2)).max(0.0).sqrt();
        if q[4].sin().abs() < 1e-3 || (q[2] + beta).sin().abs() < 1e-3 || off_axis < 1e-3 {
            continue;
        }
        checked += 1;
        let t = m.fkine(&q).unwrap();
        let sols = closed_form::puma560(&p, &t).unwrap();
        assert_eq!(sols.len(), 8, "q = {q:?}");
        assert!(distinct(&sols));
        assert!(contains(&sols, &q), "q = {q:?} not among {sols:?}");
        for s in &sols {
            assert!(m.fkine(s).unwrap().max_abs_diff(&t) < 1e-9);
        }
    }
    // Base and tool transforms are honoured.
    let base = Transform::translation(0.1, -0.2, 0.3) * Transform::rz(0.4);
    let tool = Transform::tz(0.1) * Transform::rx(0.2);
    let moved = m.to_builder().base(base).tool(tool).build().unwrap();
    let params = Puma560Params { base, tool, ..p };
    let q = [0.3, 0.5, -1.0, 0.4, 0.8, -0.6];
    let t = moved.fkine(&q).unwrap();
    let sols = closed_form::puma560(&params, &t).unwrap();
    assert_eq!(sols.len(), 8);
    assert!(contains(&sols, &q));
    // Beyond reach.
    assert!(matches!(closed_form::puma560(&p, &Transform::translation(2.0, 0.0, 0.5)), Err(IkError::Unreachable { .. })));
}

#[test]
fn numerical_ik_converges_for_reachable_targets_puma560_and_panda() {
    for (m, seed) in [(b::puma560(), 41u64), (b::panda(), 42u64)] {
        let mut rng = Rng(seed);
        let opts = IkOptions::default();
        let mid: Vec<f64> = m.joints().iter().map(|j| 0.5 * (j.limits.lower + j.limits.upper)).collect();
        for _ in 0..20 {
            let q = random_q(&m, &mut rng);
            let target = m.fkine(&q).unwrap();
            let sol = solve(&m, &target, &mid, &opts).unwrap_or_else(|e| panic!("{}: {e}", m.name()));
            assert!(sol.residual <= 1e-10);
            assert!(m.within_limits(&sol.q, 1e-12), "{}", m.name());
            assert!(m.fkine(&sol.q).unwrap().max_abs_diff(&target) < 1e-9);
        }
        // Position only.
        let q = random_q(&m, &mut rng);
        let target = m.fkine(&q).unwrap();
        let pos_opts = IkOptions { target: IkTarget::Position, ..IkOptions::default() };
        let sol = solve(&m, &target, &mid, &pos_opts).unwrap();
        assert!((m.fkine(&sol.q).unwrap().pos - target.pos).norm() < 1e-9);
    }
}

#[test]
fn numerical_ik_reports_unreachable_beyond_reach() {
    for m in [b::puma560(), b::panda()] {
        let target = Transform::translation(3.0, 0.0, 0.5);
        let opts = IkOptions { restarts: 3, ..IkOptions::default() };
        let q0 = vec![0.0; m.dof()];
        match solve(&m, &target, &q0, &opts) {
            Err(IkError::Unreachable { best_residual, best_q }) => {
                assert!(best_residual > 1.5, "{}", m.name());
                assert_eq!(best_q.len(), m.dof());
            }
            other => panic!("{}: expected Unreachable, got {other:?}", m.name()),
        }
    }
    let m = b::puma560();
    assert!(matches!(solve(&m, &Transform::identity(), &[0.0; 3], &IkOptions::default()), Err(IkError::Model(_))));
}

/// Every solution of `solve_all` reproduces the target (position, or the
/// whole pose when `full_pose`), the solutions are distinct, there are
/// `count` of them, and the configuration that made the target is one of them.
fn assert_closed_form(model: &mechanics::chain::Model, q: &[f64], count: usize, full_pose: bool) {
    use mechanics::ik::{solve_all, IkMethod};
    let target = model.fkine(q).unwrap();
    let (method, sols) = solve_all(model, &target).unwrap();
    assert_eq!(method, IkMethod::ClosedForm, "{}: closed form expected", model.name());
    assert_eq!(sols.len(), count, "{}: {sols:?}", model.name());
    for s in &sols {
        let t = model.fkine(s).unwrap();
        let err = if full_pose { t.max_abs_diff(&target) } else { (t.pos - target.pos).abs().max() };
        assert!(err < 1e-9, "{}: branch {s:?} misses the target by {err:e}", model.name());
    }
    assert!(
        sols.iter().any(|s| s.iter().zip(q).all(|(a, b)| wrap_angle(a - b).abs() < 1e-7)),
        "{}: the generating q {q:?} is not among {sols:?}",
        model.name()
    );
}

#[test]
fn closed_form_is_chosen_by_structure_with_the_models_own_lengths() {
    use mechanics::chain::{Joint, Model, Placement};
    use mechanics::transforms::Rpy;
    // A re-dimensioned spatial RRR (once reported a reachable target as unreachable).
    let rrr = b::spatial_rrr_with(SpatialRrrParams { l1: 0.55, l2: 0.62, l3: 0.41 }).unwrap();
    assert_closed_form(&rrr, &[0.4, 0.3, -0.9], 4, false);
    // The same arm under another name, on a tilted, shifted base.
    let base = Transform::from_xyz_rpy(Vector3::new(0.2, -0.1, 0.3), Rpy::new(0.3, -0.2, 0.7));
    let moved = rrr.joints().iter().cloned().fold(Model::builder("my_arm").base(base), |m, j| m.joint(j)).build().unwrap();
    assert_closed_form(&moved, &[-1.1, 0.8, 1.2], 4, false);
    // A URDF-style RR (origin + axis), joint 2 axis flipped, a joint offset, a tool.
    let rr = Model::builder("urdf_rr")
        .base(Transform::from_xyz_rpy(Vector3::new(0.0, 0.0, 0.5), Rpy::new(std::f64::consts::FRAC_PI_2, 0.0, 0.0)))
        .joint(Joint::revolute("a", Placement::origin_axis(Transform::identity(), Vector3::z())).with_offset(0.3))
        .joint(Joint::revolute("b", Placement::origin_axis(Transform::translation(0.7, 0.1, 0.05), -Vector3::z())))
        .tool(Transform::translation(0.35, -0.2, 0.0))
        .build()
        .unwrap();
    assert_closed_form(&rr, &[0.5, -1.2], 2, false);
    // PP with skewed axes and RP with the hand beyond the slide's zero.
    let pp = Model::builder("pp")
        .joint(Joint::prismatic("x", Placement::origin_axis(Transform::translation(0.1, 0.2, 0.0), Vector3::new(1.0, 0.2, 0.0))))
        .joint(Joint::prismatic("y", Placement::origin_axis(Transform::identity(), Vector3::y())))
        .build()
        .unwrap();
    assert_closed_form(&pp, &[0.3, -0.4], 1, false);
    let rp = Model::builder("rp")
        .joint(Joint::revolute("t", Placement::origin_axis(Transform::identity(), Vector3::z())))
        .joint(Joint::prismatic("r", Placement::origin_axis(Transform::translation(0.25, 0.0, 0.1), Vector3::x())))
        .build()
        .unwrap();
    assert_closed_form(&rp, &[2.0, 0.15], 2, false);
    // A Puma-pattern arm with other lengths, θ offsets and d6.
    let dh = [(0.5, 0.0, PI / 2.0), (0.0, 0.6, 0.0), (0.12, 0.05, -PI / 2.0), (0.55, 0.0, PI / 2.0), (0.0, 0.0, -PI / 2.0), (0.08, 0.0, 0.0)];
    let puma_like = dh
        .iter()
        .enumerate()
        .fold(Model::builder("six_r"), |m, (i, &(d, a, alpha))| {
            m.joint(Joint::revolute(format!("j{i}"), Placement::standard_dh(a, alpha, d, 0.0)).with_offset(0.1 * i as f64))
        })
        .build()
        .unwrap();
    assert_closed_form(&puma_like, &[0.3, -0.5, 0.4, 0.6, -0.7, 0.2], 8, true);
}

#[test]
fn arms_outside_the_closed_forms_fall_back_to_numerical_ik() {
    use mechanics::chain::{Joint, Model, Placement};
    use mechanics::ik::{solve_all, IkMethod, Structure};
    // RR with non-parallel axes: no planar closed form.
    let skew = Model::builder("planar_rr")
        .joint(Joint::revolute("a", Placement::origin_axis(Transform::identity(), Vector3::z())))
        .joint(Joint::revolute("b", Placement::origin_axis(Transform::translation(0.5, 0.0, 0.0), Vector3::x())))
        .tool(Transform::translation(0.0, 0.3, 0.0))
        .build()
        .unwrap();
    assert!(Structure::recognise(&skew).is_none(), "named planar_rr but not planar");
    let target = skew.fkine(&[0.3, 0.4]).unwrap();
    let (method, sols) = solve_all(&skew, &target).unwrap();
    assert_eq!(method, IkMethod::Numerical);
    assert!((skew.fkine(&sols[0]).unwrap().pos - target.pos).norm() < 1e-6);
    // A spatial RRR with a lateral hand offset is not the §3.2.2 arm.
    let offset = b::spatial_rrr().to_builder().tool(Transform::translation(0.0, 0.0, 0.05)).build().unwrap();
    assert!(Structure::recognise(&offset).is_none());
    // Out of reach of the re-dimensioned arm: Unreachable with the distance.
    let rrr = b::spatial_rrr_with(SpatialRrrParams { l1: 0.55, l2: 0.62, l3: 0.41 }).unwrap();
    match solve_all(&rrr, &Transform::translation(1.5, 0.0, 0.55)) {
        Err(IkError::Unreachable { best_residual, .. }) => assert!((best_residual - (1.5 - 1.03)).abs() < 1e-9, "{best_residual}"),
        other => panic!("expected Unreachable, got {other:?}"),
    }
}
