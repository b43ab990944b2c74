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

/// Binary STL bytes of the given triangles.
fn stl(tris: &[[[f32; 3]; 3]]) -> Vec<u8> {
    let mut b = vec![0u8; 80];
    b.extend_from_slice(&(tris.len() as u32).to_le_bytes());
    for t in tris {
        b.extend_from_slice(&[0u8; 12]);
        t.iter().flatten().for_each(|c| b.extend_from_slice(&c.to_le_bytes()));
        b.extend_from_slice(&[0u8; 2]);
    }
    b
}

#[test]
fn collision_shapes_become_link_geometry_and_fixed_children_move_into_the_parent() {
    use mechanics::chain::Geometry;
    use nalgebra::{Point3, Vector3};
    let dir = std::env::temp_dir().join(format!("mechlab-urdf-geometry-{}", std::process::id()));
    std::fs::create_dir_all(dir.join("meshes")).unwrap();
    std::fs::write(dir.join("meshes/tri.stl"), stl(&[[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]])).unwrap();
    let collision = |xyz: &str, rpy: &str, geometry: &str| {
        format!(r#"<collision><origin xyz="{xyz}" rpy="{rpy}"/><geometry>{geometry}</geometry></collision>"#)
    };
    let link = |name: &str, shapes: &[String]| {
        format!(
            r#"<link name="{name}"><inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>{}</link>"#,
            shapes.concat()
        )
    };
    let text = format!(
        r#"<robot name="g">{}{}{}{}{}{}{}</robot>"#,
        link("base", &[collision("0 0 0", "0 0 0", r#"<box size="1 1 1"/>"#)]),
        link("a", &[
            collision("0.2 0 0", "0 0 0", r#"<box size="0.4 0.05 0.1"/>"#),
            collision("0 0 0", "1.5707963267948966 0 0", r#"<cylinder radius="0.03" length="0.08"/>"#),
        ]),
        link("b", &[collision("0 0 0.1", "0 0 0", r#"<mesh filename="meshes/tri.stl" scale="2 2 2"/>"#)]),
        link("c", &[collision("0 0 0", "0 0 0", r#"<sphere radius="0.04"/>"#)]),
        joint("q1", "revolute", "base", "a", 0.0),
        joint("f1", "fixed", "a", "b", 0.4),
        joint("q2", "revolute", "b", "c", 0.1),
    );
    let path = dir.join("g.urdf");
    std::fs::write(&path, &text).unwrap();
    let m = from_urdf_file(&path).unwrap();
    // The root's box has no link to go to; link 1 holds a's box and cylinder and b's mesh (moved by f1).
    let g1 = &m.joints()[0].geometry;
    assert_eq!(g1.len(), 3);
    assert_eq!(g1[0].geometry, Geometry::Box { size: Vector3::new(0.4, 0.05, 0.1) });
    assert!((g1[0].origin.pos - Vector3::new(0.2, 0.0, 0.0)).norm() < 1e-15);
    assert_eq!(g1[1].geometry, Geometry::Cylinder { radius: 0.03, length: 0.08 });
    // rpy = (π/2, 0, 0): the cylinder's z axis lies along −y of the link frame.
    assert!((g1[1].origin.rot * Vector3::z() - Vector3::new(0.0, -1.0, 0.0)).norm() < 1e-15);
    let Geometry::Mesh { vertices, triangles } = &g1[2].geometry else { panic!("{:?}", g1[2]) };
    assert_eq!(triangles, &vec![[0, 1, 2]]);
    assert_eq!(vertices[1], Point3::new(2.0, 0.0, 0.0), "scale applied");
    assert!((g1[2].origin.pos - Vector3::new(0.4, 0.0, 0.1)).norm() < 1e-15, "fixed transform folded in");
    assert_eq!(m.joints()[1].geometry[0].geometry, Geometry::Sphere { radius: 0.04 });

    // Meshes that cannot be read are refused with the link and file named.
    for (file, why) in [("package://arm/meshes/tri.stl", "package://"), ("meshes/tri.dae", "only STL"), ("meshes/missing.stl", "cannot read")] {
        let bad = text.replace("meshes/tri.stl", file);
        std::fs::write(&path, &bad).unwrap();
        let e = from_urdf_file(&path).unwrap_err();
        assert!(matches!(e, UrdfError::Mesh { .. }), "{e}");
        let msg = e.to_string();
        assert!(msg.contains("link `b`") && msg.contains(file) && msg.contains(why), "{msg}");
    }
    let e = from_urdf_str(&text).unwrap_err().to_string();
    assert!(e.contains("from its file"), "{e}");
    let e = from_urdf_str(&text.replace(r#"<sphere radius="0.04"/>"#, r#"<sphere radius="-1"/>"#).replace(r#"<mesh filename="meshes/tri.stl" scale="2 2 2"/>"#, r#"<sphere radius="0.1"/>"#)).unwrap_err().to_string();
    assert!(e.contains("link c collision radius"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}
