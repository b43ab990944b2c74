//! URDF import: the shipped Puma 560 URDF equals the DH builtin (FK, limits,
//! gravity torques, i.e. masses and COMs); fixed joints merge; branching trees,
//! closed loops and unsupported joints are refused by name.

mod common;

use common::{random_q, Rng};
use mechanics::chain::builtins as b;
use mechanics::chain::Data;
use mechanics::statics::gravity_torques;
use mechanics::urdf::{from_urdf_file, from_urdf_str, UrdfError};

fn puma_urdf() -> mechanics::chain::Model {
    from_urdf_file(concat!(env!("CARGO_MANIFEST_DIR"), "/models/puma560.urdf")).unwrap()
}

#[test]
fn puma560_urdf_fk_equals_dh_builtin() {
    let (u, dh) = (puma_urdf(), b::puma560());
    assert_eq!(u.dof(), 6);
    let mut rng = Rng(51);
    for _ in 0..1000 {
        let q = random_q(&dh, &mut rng);
        assert!(u.fkine(&q).unwrap().max_abs_diff(&dh.fkine(&q).unwrap()) < 1e-14);
        assert!((u.jacob0(&q).unwrap() - dh.jacob0(&q).unwrap()).abs().max() < 1e-13);
    }
    assert_eq!(u.lower_limits(), dh.lower_limits());
    assert_eq!(u.upper_limits(), dh.upper_limits());
    assert!(u.joints()[0].limits.effort.is_infinite());
}

#[test]
fn puma560_urdf_inertials_give_the_same_gravity_torques() {
    let (u, dh) = (puma_urdf(), b::puma560());
    let (mut du, mut dd) = (Data::new(&u), Data::new(&dh));
    let (mut tu, mut td) = ([0.0; 6], [0.0; 6]);
    let mut rng = Rng(52);
    for _ in 0..200 {
        let q = random_q(&dh, &mut rng);
        gravity_torques(&u, &mut du, &q, &mut tu).unwrap();
        gravity_torques(&dh, &mut dd, &q, &mut td).unwrap();
        for i in 0..6 {
            assert!((tu[i] - td[i]).abs() < 1e-12, "joint {i}: {} vs {}", tu[i], td[i]);
        }
    }
    // Inertia tensors are the DH ones rotated by Rx(α_i): same eigenvalues.
    for (a, b) in u.joints().iter().zip(dh.joints()) {
        let (mut ea, mut eb) = (a.inertial.inertia.symmetric_eigenvalues(), b.inertial.inertia.symmetric_eigenvalues());
        ea.as_mut_slice().sort_by(f64::total_cmp);
        eb.as_mut_slice().sort_by(f64::total_cmp);
        assert!((ea - eb).abs().max() < 1e-15);
    }
}

const LINK: &str = r#"<link name="NAME"><inertial><origin xyz="0.1 0 0" rpy="0 0 0"/><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/></inertial></link>"#;

fn joint(name: &str, kind: &str, parent: &str, child: &str, x: f64) -> String {
    format!(
        r#"<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/><origin xyz="{x} 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="10" velocity="2"/></joint>"#
    )
}

fn robot(links: &[&str], joints: &[String]) -> String {
    let links: String = links.iter().map(|l| LINK.replace("NAME", l)).collect();
    format!(r#"<robot name="t">{links}{}</robot>"#, joints.concat())
}

#[test]
fn fixed_joints_merge_into_parent_and_tool() {
    // base -q1-> a -fixed-> b -q2-> c -fixed-> tip: a planar RR with L1 = 0.3 + 0.2, L2 = 0.4.
    let text = robot(
        &["base", "a", "b", "c", "tip"],
        &[
            joint("q1", "revolute", "base", "a", 0.0),
            joint("f1", "fixed", "a", "b", 0.3),
            joint("q2", "continuous", "b", "c", 0.2),
            joint("f2", "fixed", "c", "tip", 0.4),
        ],
    );
    let m = from_urdf_str(&text).unwrap();
    assert_eq!(m.dof(), 2);
    assert!(m.joints()[1].limits.lower.is_infinite(), "continuous joint has no position limits");
    assert_eq!(m.joints()[0].limits.effort, 10.0);
    // Links a and b lumped: 2 kg, COM at the midpoint of 0.1 and 0.4.
    let l1 = &m.joints()[0].inertial;
    assert!((l1.mass - 2.0).abs() < 1e-15 && (l1.com.x - 0.25).abs() < 1e-15);
    assert!((l1.inertia[(2, 2)] - (0.04 + 2.0 * 0.15 * 0.15)).abs() < 1e-15);
    let q = [0.4, -0.9];
    let t = m.fkine(&q).unwrap();
    let rr = mechanics::arms::PlanarRr { l1: 0.5, l2: 0.4, ..Default::default() };
    assert!((t.pos.xy() - rr.hand_position(&q)).norm() < 1e-15);
}

#[test]
fn branching_trees_closed_loops_and_unsupported_joints_are_refused() {
    let tree = robot(&["base", "a", "b"], &[joint("j1", "revolute", "base", "a", 0.0), joint("j2", "revolute", "base", "b", 0.0)]);
    match from_urdf_str(&tree) {
        Err(UrdfError::Branching { link, joints }) => assert!(link == "base" && joints.len() == 2),
        other => panic!("{other:?}"),
    }
    let lp = robot(
        &["base", "a", "b"],
        &[joint("j1", "revolute", "base", "a", 0.0), joint("j2", "revolute", "a", "b", 0.1), joint("j3", "revolute", "base", "b", 0.2)],
    );
    let err = from_urdf_str(&lp).unwrap_err();
    assert!(matches!(err, UrdfError::ClosedLoop { ref link, .. } if link == "b"), "{err:?}");
    assert!(err.to_string().contains("closed loop"));
    let fl = robot(&["base", "a"], &[joint("j1", "floating", "base", "a", 0.0)]);
    assert!(matches!(from_urdf_str(&fl), Err(UrdfError::UnsupportedJoint { ref joint, .. }) if joint == "j1"));
    assert!(matches!(from_urdf_str("<robot"), Err(UrdfError::Parse { .. })));
}
