//! URDF import: the shipped Puma 560 URDF equals the DH builtin (FK, limits,
//! gravity torques, i.e. masses and COMs); fixed joints merge; a tree becomes
//! the chain root → tip with off-chain frames and locked fingers folded
//! (mass, COM and M(q) against hand-computed values); closed loops, two roots,
//! mimic joints on the chain and unsupported joints are refused by name;
//! package:// resolution through each search mechanism; STL, OBJ, DAE and
//! glTF/GLB meshes with scale (glTF turned from +Y up to +Z up, node
//! transforms applied); `<visual>` shapes with their material or mesh-file
//! colours, a missing visual mesh as one warning.

mod common;

use common::{random_q, Rng};
use mechanics::chain::builtins as b;
use mechanics::chain::Data;
use mechanics::statics::gravity_torques;
use mechanics::package::{PackagePaths, ResolveError};
use mechanics::urdf::{from_urdf_file, from_urdf_str, load_urdf, parse_urdf, UrdfError, UrdfOptions};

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
fn branching_trees_without_tip_closed_loops_and_unsupported_joints_are_refused() {
    // A branching tree is now a chain by choice (issue 17): without a tip the error lists the candidates.
    let tree = robot(&["base", "a", "b"], &[joint("j1", "revolute", "base", "a", 0.0), joint("j2", "revolute", "base", "b", 0.0)]);
    match from_urdf_str(&tree) {
        Err(UrdfError::NoTip { root, candidates }) => assert!(root == "base" && candidates == ["a (1 joints)", "b (1 joints)"]),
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

#[test]
fn duplicate_link_and_joint_names_are_refused() {
    // Two links named `a`: a HashMap of links would silently keep one of them.
    let links = robot(&["base", "a", "a"], &[joint("j1", "revolute", "base", "a", 0.0)]);
    let err = from_urdf_str(&links).unwrap_err();
    assert!(matches!(err, UrdfError::Duplicate { what: "link", ref name, count: 2 } if name == "a"), "{err:?}");
    assert!(err.to_string().contains("link name `a` is used 2 times"), "{err}");
    let joints = robot(&["base", "a", "b"], &[joint("j", "revolute", "base", "a", 0.0), joint("j", "revolute", "a", "b", 0.1)]);
    let err = from_urdf_str(&joints).unwrap_err();
    assert!(matches!(err, UrdfError::Duplicate { what: "joint", ref name, count: 2 } if name == "j"), "{err:?}");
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
    // The root's box is base geometry; link 1 holds a's box and cylinder and b's mesh (moved by f1).
    assert_eq!(m.base_geometry().len(), 1);
    assert_eq!(m.base_geometry()[0].geometry, Geometry::Box { size: Vector3::new(1.0, 1.0, 1.0) });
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

    // Meshes that cannot be found or read are skipped with a warning naming the link and file
    // (issue 17: geometry never blocks the kinematics; this used to be an error).
    for (file, why) in [
        ("package://arm/meshes/tri.stl", "package `arm` not found"),
        ("meshes/tri.ply", "unsupported mesh format"),
        ("meshes/missing.stl", "cannot read"),
    ] {
        let bad = text.replace("meshes/tri.stl", file);
        std::fs::write(&path, &bad).unwrap();
        let imp = load_urdf(&path, &UrdfOptions::default()).unwrap();
        assert_eq!(imp.model.joints()[0].geometry.len(), 2, "mesh skipped");
        assert_eq!(imp.warnings.len(), 1, "{:?}", imp.warnings);
        let msg = &imp.warnings[0];
        assert!(msg.contains("link `b`") && msg.contains(file) && msg.contains(why), "{msg}");
    }
    let imp = parse_urdf(&text, None, &UrdfOptions::default()).unwrap();
    assert!(imp.warnings[0].contains("no folder"), "{:?}", imp.warnings);
    // Degenerate shapes in published files are skipped with a warning (this used to be an error).
    let degenerate = text.replace(r#"<sphere radius="0.04"/>"#, r#"<sphere radius="0"/>"#).replace(r#"<box size="1 1 1"/>"#, r#"<box size="1 0 1"/>"#);
    std::fs::write(&path, &degenerate).unwrap();
    let imp = load_urdf(&path, &UrdfOptions::default()).unwrap();
    assert!(imp.model.joints()[1].geometry.is_empty() && imp.model.base_geometry().is_empty());
    assert_eq!(imp.warnings.len(), 2, "{:?}", imp.warnings);
    assert!(imp.warnings.iter().any(|w| w.contains("link `c`: collision sphere radius = 0")), "{:?}", imp.warnings);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A one-joint arm with a massless `tool0`, a camera fixed off the chain and
/// two fingers (the second a mimic of the first).
const TREE: &str = r#"<robot name="tree">
  <link name="base"/>
  <link name="l1"><inertial><origin xyz="0.1 0 0"/><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/></inertial></link>
  <link name="tool0"/>
  <link name="camera"><inertial><origin xyz="0.05 0 0"/><mass value="0.3"/><inertia ixx="0.001" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.003"/></inertial></link>
  <link name="fl"><inertial><mass value="0.2"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="2e-4"/></inertial></link>
  <link name="fr"><inertial><mass value="0.2"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="2e-4"/></inertial></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><origin xyz="0 0 0.1"/><axis xyz="0 0 1"/><limit lower="-2" upper="2" effort="5" velocity="1"/><dynamics damping="0.7" friction="0.1"/></joint>
  <joint name="tool" type="fixed"><parent link="l1"/><child link="tool0"/><origin xyz="0.5 0 0"/></joint>
  <joint name="cam" type="fixed"><parent link="l1"/><child link="camera"/><origin xyz="0.2 0.1 0" rpy="0 0 1.5707963267948966"/></joint>
  <joint name="fj" type="prismatic"><parent link="l1"/><child link="fl"/><origin xyz="0.4 0 0"/><axis xyz="0 1 0"/><limit lower="0" upper="0.04" effort="20" velocity="0.2"/></joint>
  <joint name="fj2" type="prismatic"><parent link="l1"/><child link="fr"/><origin xyz="0.4 0 0"/><axis xyz="0 -1 0"/><limit lower="0" upper="0.04" effort="20" velocity="0.2"/><mimic joint="fj"/></joint>
</robot>"#;

fn tree(tip: &str, locked: &[(&str, f64)]) -> Result<mechanics::urdf::UrdfImport, UrdfError> {
    let opts = UrdfOptions {
        tip: Some(tip.into()),
        locked: locked.iter().map(|(n, q)| (n.to_string(), *q)).collect(),
        ..Default::default()
    };
    parse_urdf(TREE, None, &opts)
}

#[test]
fn tip_picks_the_chain_and_off_chain_frames_and_locked_fingers_fold_into_it() {
    let imp = tree("tool0", &[("fj", 0.01)]).unwrap();
    assert!(imp.warnings.is_empty(), "{:?}", imp.warnings);
    let m = &imp.model;
    assert_eq!(m.dof(), 1);
    assert_eq!(m.joints()[0].friction, mechanics::chain::Friction { viscous: 0.7, coulomb: 0.1 });
    // Locked: fj at the stated 0.01 m, its mimic fj2 following it; both listed with their mass.
    let locked: Vec<(&str, f64, usize, f64)> = m.locked_joints().iter().map(|l| (l.name.as_str(), l.position, l.link, l.mass)).collect();
    assert_eq!(locked, [("fj", 0.01, 1, 0.2), ("fj2", 0.01, 1, 0.2)]);
    // Folded link 1: l1 + camera + both fingers. Camera COM (0.05, 0, 0) yawed 90° → (0.2, 0.15, 0);
    // fingers at (0.4, ±0.01, 0).
    let l = &m.joints()[0].inertial;
    assert!((l.mass - 1.7).abs() < 1e-15);
    let com = nalgebra::Vector3::new(0.1 + 0.3 * 0.2 + 0.2 * 0.4 * 2.0, 0.3 * 0.15, 0.0) / 1.7;
    assert!((l.com - com).norm() < 1e-15, "{:?} vs {com:?}", l.com);
    // M(q) about the vertical joint axis: Σ (Izz_i + m_i (x_i² + y_i²)), the camera's Izz after the yaw.
    let analytic = (0.02 + 1.0 * 0.01) + (0.003 + 0.3 * (0.04 + 0.0225)) + 2.0 * (2e-4 + 0.2 * (0.16 + 1e-4));
    for q in [0.0, 0.7, -1.9] {
        let mq = m.inertia(&[q]).unwrap()[(0, 0)];
        assert!((mq - analytic).abs() < 1e-15, "M({q}) = {mq}, analytic {analytic}");
    }
    // The whole tree's COM at q equals the chain's: Rz(q) · com + (0, 0, 0.1).
    let q = 0.7;
    let mut d = m.create_data();
    mechanics::kinematics::fk_all(m, &mut d, &[q]).unwrap();
    let world = d.frames[1].transform_point(&l.com);
    let expect = mechanics::transforms::rot_z(q) * com + nalgebra::Vector3::new(0.0, 0.0, 0.1);
    assert!((world - expect).norm() < 1e-15);
    // The hand is tool0; tool0, camera and the fingers are named frames of link 1.
    assert!((m.tool().pos - nalgebra::Vector3::new(0.5, 0.0, 0.0)).norm() < 1e-15);
    let hand = m.frame_pose(&d, "tool0").unwrap();
    assert!(hand.max_abs_diff(&d.hand) < 1e-15);
    let f = m.frame("fr").unwrap();
    assert_eq!(f.link, 1);
    assert!((f.pose.pos - nalgebra::Vector3::new(0.4, -0.01, 0.0)).norm() < 1e-15);
    assert_eq!(m.frame("base").unwrap().link, 0);
    // Default lock position 0: both fingers at (0.4, 0, 0).
    let m0 = tree("camera", &[]).unwrap().model;
    assert_eq!(m0.locked_joints()[1].position, 0.0);
    assert!((m0.joints()[0].inertial.com.y - 0.045 / 1.7).abs() < 1e-15);
    // The hand is the camera now (its yaw included).
    assert!((m0.tool().rot * nalgebra::Vector3::x() - nalgebra::Vector3::y()).norm() < 1e-15);
}

#[test]
fn tree_errors_list_candidate_tips_and_refuse_mimic_on_chain_bad_locks_and_two_roots() {
    let e = parse_urdf(TREE, None, &UrdfOptions::default()).unwrap_err();
    let msg = e.to_string();
    assert!(msg.contains("--tip LINK") && msg.contains("tool0 (1 joints), camera (1 joints), fl (2 joints), fr (2 joints)"), "{msg}");
    let e = tree("fr", &[]).unwrap_err();
    assert!(matches!(e, UrdfError::MimicOnChain { ref joint, ref leader } if joint == "fj2" && leader == "fj"), "{e}");
    // Tip fl puts fj on the chain; its mimic fj2 cannot be locked then.
    let e = tree("fl", &[]).unwrap_err();
    assert!(matches!(e, UrdfError::MimicOfChainJoint { ref joint, .. } if joint == "fj2"), "{e}");
    let e = tree("tool0", &[("j1", 0.1)]).unwrap_err().to_string();
    assert!(e.contains("`j1`") && e.contains("is a joint of the chain"), "{e}");
    let e = tree("tool0", &[("nope", 0.0)]).unwrap_err().to_string();
    assert!(e.contains("`nope`") && e.contains("[fj, fj2]"), "{e}");
    let e = tree("nolink", &[]).unwrap_err().to_string();
    assert!(e.contains("tip link `nolink`") && e.contains("camera"), "{e}");
    let opts = UrdfOptions { root: Some("l1".into()), tip: Some("tool0".into()), ..Default::default() };
    assert!(matches!(parse_urdf(TREE, None, &opts), Err(UrdfError::NoChain { .. })));
    // Two roots are refused unless one is chosen; the other tree is then ignored, with a warning.
    let two = TREE.replace("<link name=\"base\"/>", "<link name=\"base\"/><link name=\"lonely\"/>");
    let e = parse_urdf(&two, None, &UrdfOptions { tip: Some("tool0".into()), ..Default::default() }).unwrap_err();
    assert!(matches!(e, UrdfError::Roots { ref roots } if roots == &["base", "lonely"]), "{e}");
    assert!(e.to_string().contains("--root"));
    let opts = UrdfOptions { root: Some("base".into()), tip: Some("tool0".into()), ..Default::default() };
    let imp = parse_urdf(&two, None, &opts).unwrap();
    assert_eq!(imp.model.dof(), 1);
    assert!(imp.warnings[0].contains("ignored: lonely"), "{:?}", imp.warnings);
    // A revolute joint without <limit> gets a warning.
    let nolimit = TREE.replace(r#"<limit lower="-2" upper="2" effort="5" velocity="1"/>"#, "");
    let imp = parse_urdf(&nolimit, None, &UrdfOptions { tip: Some("tool0".into()), ..Default::default() }).unwrap();
    assert!(imp.warnings[0].contains("joint `j1`: revolute without <limit"), "{:?}", imp.warnings);
    assert!(imp.model.joints()[0].limits.lower.is_infinite() && imp.model.joints()[0].limits.effort.is_infinite());
}

/// A fresh temporary folder for one test.
fn temp_dir(tag: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("mechlab-urdf-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

const TETRA_OBJ: &str = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";

/// A COLLADA file with one triangle (1, 0, 0), (0, 2, 0), (0, 0, 3) in centimetres.
const TRI_DAE: &str = r##"<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset><unit name="centimeter" meter="0.01"/><up_axis>Z_UP</up_axis></asset>
  <library_geometries>
    <geometry id="tri" name="tri"><mesh>
      <source id="tri-pos"><float_array id="tri-pos-array" count="9">1 0 0 0 2 0 0 0 3</float_array>
        <technique_common><accessor source="#tri-pos-array" count="3" stride="3"><param name="X" type="float"/><param name="Y" type="float"/><param name="Z" type="float"/></accessor></technique_common></source>
      <vertices id="tri-vtx"><input semantic="POSITION" source="#tri-pos"/></vertices>
      <triangles count="1"><input semantic="VERTEX" source="#tri-vtx" offset="0"/><p>0 1 2</p></triangles>
    </mesh></geometry>
  </library_geometries>
  <library_visual_scenes><visual_scene id="scene"><node id="n"><instance_geometry url="#tri"/></node></visual_scene></library_visual_scenes>
  <scene><instance_visual_scene url="#scene"/></scene>
</COLLADA>"##;

#[test]
fn obj_and_dae_meshes_load_with_their_units_and_scale() {
    let dir = temp_dir("meshes");
    std::fs::write(dir.join("tetra.obj"), TETRA_OBJ).unwrap();
    std::fs::write(dir.join("tri.dae"), TRI_DAE).unwrap();
    let (v, t) = mechanics::mesh::read_mesh(&dir.join("tetra.obj")).unwrap();
    assert_eq!(t.len(), 4);
    let max = v.iter().fold(nalgebra::Vector3::zeros(), |a: nalgebra::Vector3<f64>, p| a.sup(&p.coords));
    assert_eq!(max, nalgebra::Vector3::new(1.0, 1.0, 1.0));
    let (v, t) = mechanics::mesh::read_mesh(&dir.join("tri.dae")).unwrap();
    assert_eq!(t.len(), 1);
    let mut got: Vec<[f64; 3]> = t[0].iter().map(|&i| v[i as usize].coords.into()).collect();
    got.sort_by(|a, b| a.partial_cmp(b).unwrap());
    let want = [[0.0, 0.0, 0.03], [0.0, 0.02, 0.0], [0.01, 0.0, 0.0]];
    for (g, w) in got.iter().zip(&want) {
        for k in 0..3 {
            assert!((g[k] - w[k]).abs() < 1e-8, "COLLADA unit applied: {got:?}");
        }
    }
    // Through a URDF, with scale: OBJ in mm, DAE doubled.
    let text = TREE
        .replace(r#"<link name="tool0"/>"#, r#"<link name="tool0"><collision><geometry><mesh filename="tetra.obj" scale="0.001 0.001 0.001"/></geometry></collision><collision><geometry><mesh filename="file://tri.dae" scale="2 2 2"/></geometry></collision></link>"#);
    let opts = UrdfOptions { tip: Some("tool0".into()), ..Default::default() };
    let imp = parse_urdf(&text, Some(&dir), &opts).unwrap();
    assert!(imp.warnings.is_empty(), "{:?}", imp.warnings);
    let g = &imp.model.joints()[0].geometry;
    assert_eq!(g.len(), 2);
    use mechanics::chain::Geometry;
    let Geometry::Mesh { vertices, .. } = &g[0].geometry else { panic!() };
    assert!((vertices.iter().map(|p| p.x).fold(0.0, f64::max) - 0.001).abs() < 1e-12);
    assert!((g[0].origin.pos.x - 0.5).abs() < 1e-15, "tool0's mesh sits at tool0");
    let Geometry::Mesh { vertices, .. } = &g[1].geometry else { panic!() };
    assert!((vertices.iter().map(|p| p.z).fold(0.0, f64::max) - 0.06).abs() < 1e-8, "f32 file precision");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn package_urls_resolve_through_package_path_ros_package_path_and_ament_prefix_path() {
    let dir = temp_dir("packages");
    // ROS_PACKAGE_PATH root: a package found by its package.xml name (folder named otherwise) ...
    let ros = dir.join("ws");
    let by_xml = ros.join("src/arm_description_folder");
    std::fs::create_dir_all(by_xml.join("meshes")).unwrap();
    std::fs::write(by_xml.join("package.xml"), "<package format=\"3\">\n  <name> arm_pkg </name>\n</package>").unwrap();
    std::fs::write(by_xml.join("meshes/tetra.obj"), TETRA_OBJ).unwrap();
    // ... a package inside a package is not one (as rospack) ...
    std::fs::create_dir_all(by_xml.join("nested_pkg")).unwrap();
    // ... and a folder of the package's name without package.xml.
    std::fs::create_dir_all(ros.join("other/plain_pkg")).unwrap();
    // AMENT_PREFIX_PATH: PREFIX/share/PKG.
    let prefix = dir.join("install");
    std::fs::create_dir_all(prefix.join("share/ament_pkg")).unwrap();
    let ros_env = format!("{}:{}", dir.join("nowhere").display(), ros.display());
    let paths = PackagePaths::default().with_env(Some(&ros_env), Some(prefix.to_str().unwrap()));
    assert_eq!(paths.find_package("arm_pkg").unwrap(), by_xml);
    assert_eq!(paths.find_package("plain_pkg").unwrap(), ros.join("other/plain_pkg"));
    assert_eq!(paths.find_package("ament_pkg").unwrap(), prefix.join("share/ament_pkg"));
    assert!(paths.find_package("nested_pkg").is_err());
    // --package-path / scene package_path: the same search, before the environment.
    let explicit = PackagePaths::explicit(vec![dir.clone()]);
    assert_eq!(explicit.find_package("arm_pkg").unwrap(), by_xml);
    assert_eq!(
        explicit.resolve("package://arm_pkg/meshes/tetra.obj", &dir).unwrap(),
        by_xml.join("meshes/tetra.obj")
    );
    // Unresolved: the package and every place searched are named.
    match paths.find_package("zzz") {
        Err(e @ ResolveError::PackageNotFound { .. }) => {
            let msg = e.to_string();
            assert!(msg.contains("package `zzz` not found"), "{msg}");
            assert!(msg.contains(&format!("ROS_PACKAGE_PATH {}", ros.display())), "{msg}");
            assert!(msg.contains(&format!("AMENT_PREFIX_PATH {}", prefix.join("share/zzz").display())), "{msg}");
            assert!(msg.contains("--package-path"), "{msg}");
        }
        other => panic!("{other:?}"),
    }
    // End to end: a package:// mesh of a URDF found through ROS_PACKAGE_PATH.
    let text = TREE.replace(r#"<link name="tool0"/>"#, r#"<link name="tool0"><collision><geometry><mesh filename="package://arm_pkg/meshes/tetra.obj"/></geometry></collision></link>"#);
    let opts = UrdfOptions { tip: Some("tool0".into()), packages: paths, ..Default::default() };
    let imp = parse_urdf(&text, Some(&dir), &opts).unwrap();
    assert!(imp.warnings.is_empty(), "{:?}", imp.warnings);
    assert_eq!(imp.model.joints()[0].geometry.len(), 1);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A binary glTF (.glb) holding one triangle (0, 0, 0), (1, 0, 0), (0, 1, 0)
/// (glTF +Y up) under a node translated by (0, 0, 2), with a material of
/// base colour (0.2, 0.4, 0.6, 1), and an image that is not there (textures
/// are not read: Drake's textured meshes give KTX2 images the reader has no
/// decoder for).
fn triangle_glb() -> Vec<u8> {
    let mut bin: Vec<u8> = Vec::new();
    for v in [0.0f32, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0] {
        bin.extend(v.to_le_bytes());
    }
    for i in [0u16, 1, 2, 0] {
        bin.extend(i.to_le_bytes()); // the last index pads to 4 bytes
    }
    let json = r#"{"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],
      "images":[{"uri":"not_there.ktx2"}],
      "nodes":[{"mesh":0,"translation":[0,0,2]}],
      "meshes":[{"primitives":[{"attributes":{"POSITION":0},"indices":1,"material":0}]}],
      "materials":[{"pbrMetallicRoughness":{"baseColorFactor":[0.2,0.4,0.6,1]}}],
      "accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]},
                   {"bufferView":1,"componentType":5123,"count":3,"type":"SCALAR"}],
      "bufferViews":[{"buffer":0,"byteOffset":0,"byteLength":36},{"buffer":0,"byteOffset":36,"byteLength":6}],
      "buffers":[{"byteLength":44}]}"#;
    let mut json = json.as_bytes().to_vec();
    while !json.len().is_multiple_of(4) {
        json.push(b' ');
    }
    let total = 12 + 8 + json.len() + 8 + bin.len();
    let mut out = Vec::new();
    out.extend(b"glTF");
    out.extend(2u32.to_le_bytes());
    out.extend((total as u32).to_le_bytes());
    out.extend((json.len() as u32).to_le_bytes());
    out.extend(b"JSON");
    out.extend(&json);
    out.extend((bin.len() as u32).to_le_bytes());
    out.extend(b"BIN\0");
    out.extend(&bin);
    out
}

#[test]
fn gltf_and_glb_meshes_load_turned_to_z_up_with_node_transforms_and_colours() {
    let dir = temp_dir("gltf");
    std::fs::write(dir.join("tri.glb"), triangle_glb()).unwrap();
    let parts = mechanics::mesh::read_mesh_parts(&dir.join("tri.glb")).unwrap();
    assert_eq!(parts.len(), 1);
    // glTF's linear base colour, sRGB-encoded (0.2 ↦ 0.4845, 0.4 ↦ 0.6652, 0.6 ↦ 0.7977).
    let c = parts[0].rgba.unwrap();
    for (got, want) in c.iter().zip([0.48453, 0.66519, 0.79774, 1.0]) {
        assert!((got - want).abs() < 1e-4, "{c:?}");
    }
    let (v, t) = &parts[0].mesh;
    assert_eq!(t, &vec![[0, 1, 2]]);
    // glTF (x, y, z) ↦ (x, −z, y) after the node's translation (0, 0, 2): (0, −2, 0), (1, −2, 0), (0, −2, 1).
    let want = [[0.0, -2.0, 0.0], [1.0, -2.0, 0.0], [0.0, -2.0, 1.0]];
    for (p, w) in v.iter().zip(&want) {
        assert!((p.coords - nalgebra::Vector3::from(*w)).norm() < 1e-12, "{v:?}");
    }
    // read_mesh merges the same (collision use).
    assert_eq!(mechanics::mesh::read_mesh(&dir.join("tri.glb")).unwrap(), parts[0].mesh);
    // A truncated file is an error naming the file, not a panic.
    std::fs::write(dir.join("bad.glb"), &triangle_glb()[..40]).unwrap();
    let e = mechanics::mesh::read_mesh(&dir.join("bad.glb")).unwrap_err().to_string();
    assert!(e.contains("bad.glb"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn visuals_carry_their_material_colours_and_a_missing_visual_mesh_is_a_warning() {
    use mechanics::chain::Geometry;
    let dir = temp_dir("visuals");
    std::fs::write(dir.join("tri.glb"), triangle_glb()).unwrap();
    std::fs::write(dir.join("tetra.obj"), format!("mtllib tetra.mtl\nusemtl red\n{TETRA_OBJ}")).unwrap();
    std::fs::write(dir.join("tetra.mtl"), "newmtl red\nKd 0.9 0.1 0.05\n").unwrap();
    let text = TREE
        .replace(
            "<robot name=\"tree\">",
            "<robot name=\"tree\"><material name=\"steel\"><color rgba=\"0.3 0.3 0.35 1\"/></material>",
        )
        .replace(
            r#"<link name="tool0"/>"#,
            r#"<link name="tool0">
                 <visual><geometry><box size="0.1 0.2 0.3"/></geometry><material name="steel"/></visual>
                 <visual><origin xyz="0 0 0.1"/><geometry><mesh filename="tri.glb" scale="2 2 2"/></geometry></visual>
                 <visual><geometry><mesh filename="tetra.obj"/></geometry></visual>
                 <visual><geometry><sphere radius="0.05"/></geometry><material name="inline"><color rgba="0 1 0 1"/></material></visual>
               </link>"#,
        );
    assert!(text.contains("steel"), "the test robot's root tag changed");
    let opts = UrdfOptions { tip: Some("tool0".into()), ..Default::default() };
    let imp = parse_urdf(&text, Some(&dir), &opts).unwrap();
    assert!(imp.warnings.is_empty(), "{:?}", imp.warnings);
    let v = &imp.model.joints()[0].visuals;
    assert_eq!(v.len(), 4);
    // Robot-level material by name; placed at tool0 (0.5 m along l1).
    assert_eq!(v[0].rgba, Some([0.3, 0.3, 0.35, 1.0]));
    assert_eq!(v[0].shape.geometry, Geometry::Box { size: nalgebra::Vector3::new(0.1, 0.2, 0.3) });
    assert!((v[0].shape.origin.pos.x - 0.5).abs() < 1e-15);
    // No material: the glTF's own base colour; scale applied to the turned vertices.
    assert!((v[1].rgba.unwrap()[2] - 0.79774).abs() < 1e-4);
    let Geometry::Mesh { vertices, .. } = &v[1].shape.geometry else { panic!() };
    assert!((vertices[2].coords - nalgebra::Vector3::new(0.0, -4.0, 2.0)).norm() < 1e-12, "{vertices:?}");
    assert!((v[1].shape.origin.pos.z - 0.1).abs() < 1e-15);
    // The OBJ's own Kd; an inline colour.
    let kd = v[2].rgba.expect("Kd of the .mtl");
    assert!((kd[0] - 0.9).abs() < 1e-6 && (kd[1] - 0.1).abs() < 1e-6 && (kd[2] - 0.05).abs() < 1e-6, "{kd:?}");
    assert_eq!(v[3].rgba, Some([0.0, 1.0, 0.0, 1.0]));
    // Visuals are drawing only: no collision geometry appeared.
    assert!(imp.model.joints()[0].geometry.is_empty());

    // A missing visual mesh: one summary warning naming the link; the model loads.
    let missing = text.replace("tri.glb", "gone.glb");
    let imp = parse_urdf(&missing, Some(&dir), &opts).unwrap();
    assert_eq!(imp.warnings.len(), 1, "{:?}", imp.warnings);
    assert!(imp.warnings[0].contains("1 visual shape(s) skipped (links tool0)") && imp.warnings[0].contains("gone.glb"), "{}", imp.warnings[0]);
    assert_eq!(imp.model.joints()[0].visuals.len(), 3);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn elements_of_other_xml_namespaces_are_cut_out_with_one_warning() {
    // Drake's extensions, as in its atlas and franka URDFs: inside a collision mesh and at the top.
    let dir = temp_dir("namespaces");
    std::fs::write(dir.join("tetra.obj"), TETRA_OBJ).unwrap();
    let text = TREE
        .replace("<robot name=\"tree\">", "<robot name=\"tree\" xmlns:drake=\"http://drake.mit.edu\"><drake:collision_filter_group name=\"g\"><drake:member link=\"l1\"/></drake:collision_filter_group>")
        .replace(r#"<link name="tool0"/>"#, r#"<link name="tool0"><collision><geometry><mesh filename="tetra.obj"><drake:declare_convex/></mesh></geometry></collision></link>"#);
    let opts = UrdfOptions { tip: Some("tool0".into()), ..Default::default() };
    let imp = parse_urdf(&text, Some(&dir), &opts).unwrap();
    assert_eq!(imp.warnings, ["2 element(s) of other XML namespaces ignored: <drake:collision_filter_group>, <drake:declare_convex>"]);
    assert_eq!(imp.model.joints()[0].geometry.len(), 1, "the mesh around the cut element is read");
    // The same robot without the extensions is the same model.
    let plain = parse_urdf(&TREE.replace(r#"<link name="tool0"/>"#, r#"<link name="tool0"><collision><geometry><mesh filename="tetra.obj"/></geometry></collision></link>"#), Some(&dir), &opts).unwrap();
    assert_eq!(plain.model, imp.model);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn an_empty_robot_is_refused_by_name_and_a_mimic_of_an_undeclared_joint_is_locked_with_a_warning() {
    // example-robot-data's ur3.urdf holds only a comment.
    let e = parse_urdf("<robot xmlns:xacro=\"http://wiki.ros.org/xacro\"><!-- nothing --></robot>", None, &UrdfOptions::default()).unwrap_err();
    assert!(e.to_string().contains("declares no <link>"), "{e}");
    // A finger mimicking a joint the file does not have (a typo in alex_psyonic_hands.urdf): locked at its offset.
    let text = TREE.replace(r#"<mimic joint="fj"/>"#, r#"<mimic joint="no_such_joint" offset="0.01"/>"#);
    let imp = parse_urdf(&text, None, &UrdfOptions { tip: Some("tool0".into()), ..Default::default() }).unwrap();
    assert!(imp.warnings.iter().any(|w| w.contains("`fj2` mimics `no_such_joint`, which the file does not declare")), "{:?}", imp.warnings);
    let fj2 = imp.model.locked_joints().iter().find(|l| l.name == "fj2").unwrap();
    assert_eq!(fj2.position, 0.01);
}
