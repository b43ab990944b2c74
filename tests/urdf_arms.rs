//! The real arm descriptions shipped unedited under `scenes/robots/` (UR5 and
//! Franka Panda from example-robot-data, KUKA iiwa 14 from Drake's models)
//! load with a chosen tip, their meshes found through `package://`, and match
//! Pinocchio 4.1 on the same files (FK, J, M, g, RNEA; values and the script
//! that made them in `tools/urdf_reference.{json,py}`).

use std::path::{Path, PathBuf};

use mechanics::package::PackagePaths;
use mechanics::urdf::{load_urdf, UrdfError, UrdfOptions};
use serde_json::Value;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).to_path_buf()
}

fn reference() -> Value {
    serde_json::from_str(&std::fs::read_to_string(root().join("tools/urdf_reference.json")).unwrap()).unwrap()
}

fn options(tip: Option<&str>) -> UrdfOptions {
    UrdfOptions {
        tip: tip.map(String::from),
        packages: PackagePaths::explicit(vec![root().join("scenes/robots")]),
        ..Default::default()
    }
}

fn close(what: &str, got: f64, want: f64) {
    assert!((got - want).abs() <= 1e-9 + 1e-8 * want.abs(), "{what}: mechlab {got} vs pinocchio {want}");
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect()
}

#[test]
fn shipped_arms_match_pinocchio_fk_jacobian_inertia_gravity_rnea() {
    let r = reference();
    let arms = r["arms"].as_array().unwrap();
    assert_eq!(arms.len(), 3);
    for arm in arms {
        let name = arm["name"].as_str().unwrap();
        let path = root().join("scenes/robots").join(arm["urdf"].as_str().unwrap());
        let imp = load_urdf(&path, &options(arm["tip"].as_str())).unwrap();
        // The shipped subsets leave the UR5's and Panda's visual meshes out (size):
        // one note each, and their links are drawn from the collision meshes. The
        // iiwa's file has Drake's extensions (collision filter groups, rotor inertias): one note.
        let want = if name == "iiwa14" { "element(s) of other XML namespaces ignored: <drake:" } else { "visual shape(s) skipped" };
        assert!(imp.warnings.len() == 1 && imp.warnings[0].contains(want), "{name}: {:?}", imp.warnings);
        let m = &imp.model;
        let n = arm["dof"].as_u64().unwrap() as usize;
        assert_eq!(m.dof(), n, "{name}");
        let names: Vec<&str> = m.joints().iter().map(|j| j.name.as_str()).collect();
        let want: Vec<&str> = arm["joints"].as_array().unwrap().iter().map(|j| j.as_str().unwrap()).collect();
        assert_eq!(names, want, "{name}");
        let locked: Vec<&str> = m.locked_joints().iter().map(|l| l.name.as_str()).collect();
        let want: Vec<&str> = arm["locked"].as_array().unwrap().iter().map(|j| j.as_str().unwrap()).collect();
        assert_eq!(locked, want, "{name}");
        for s in arm["samples"].as_array().unwrap() {
            let (q, qd, qdd) = (floats(&s["q"]), floats(&s["qd"]), floats(&s["qdd"]));
            let fk = m.fkine(&q).unwrap().to_homogeneous();
            let jac = m.jacob0(&q).unwrap();
            let mm = m.inertia(&q).unwrap();
            let g = m.gravload(&q).unwrap();
            let tau = m.rne(&q, &qd, &qdd).unwrap();
            for r in 0..4 {
                for c in 0..4 {
                    close(&format!("{name} fk[{r}][{c}]"), fk[(r, c)], s["fk"][r][c].as_f64().unwrap());
                }
            }
            for r in 0..6 {
                for c in 0..n {
                    close(&format!("{name} J[{r}][{c}]"), jac[(r, c)], s["jacobian"][r][c].as_f64().unwrap());
                }
            }
            for r in 0..n {
                for c in 0..n {
                    close(&format!("{name} M[{r}][{c}]"), mm[(r, c)], s["inertia"][r][c].as_f64().unwrap());
                }
                close(&format!("{name} g[{r}]"), g[r], s["gravity"][r].as_f64().unwrap());
                close(&format!("{name} rnea[{r}]"), tau[r], s["rnea"][r].as_f64().unwrap());
            }
        }
    }
}

#[test]
fn shipped_arms_without_tip_list_their_candidate_tips_and_read_their_meshes() {
    for (file, tips) in [
        ("example-robot-data/robots/ur_description/urdf/ur5_robot.urdf", &["ee_link (6 joints)", "tool0 (6 joints)"][..]),
        (
            "example-robot-data/robots/panda_description/urdf/panda.urdf",
            &["panda_hand_tcp (7 joints)", "panda_leftfinger (8 joints)", "panda_rightfinger (8 joints)"][..],
        ),
        ("iiwa14/iiwa14_spheres_collision.urdf", &["iiwa_link_ee_kuka (7 joints)", "iiwa_link_ee (7 joints)"][..]),
    ] {
        let path = root().join("scenes/robots").join(file);
        match load_urdf(&path, &options(None)) {
            Err(UrdfError::NoTip { mut candidates, .. }) => {
                candidates.sort();
                let mut want: Vec<String> = tips.iter().map(|s| s.to_string()).collect();
                want.sort();
                assert_eq!(candidates, want, "{file}");
            }
            other => panic!("{file}: {other:?}"),
        }
    }
    // UR5: every link's STL collision mesh is read through package://example-robot-data,
    // the base's included (it used to be dropped).
    let ur5 = load_urdf(root().join("scenes/robots/example-robot-data/robots/ur_description/urdf/ur5_robot.urdf"), &options(Some("tool0")))
        .unwrap()
        .model;
    assert_eq!(ur5.base_geometry().len(), 1);
    // One STL per link; wrist 3 also holds ee_link's 1 cm box (folded through its fixed joint).
    let counts: Vec<usize> = ur5.joints().iter().map(|j| j.geometry.len()).collect();
    assert_eq!(counts, [1, 1, 1, 1, 1, 2]);
    assert!(matches!(ur5.joints()[0].geometry[0].geometry, mechanics::chain::Geometry::Mesh { ref triangles, .. } if triangles.len() > 100));
    assert!(ur5.frame("tool0").is_some() && ur5.frame("ee_link").is_some());
    // Without the package path the meshes are skipped with warnings naming the package; the dynamics are unchanged.
    let bare = load_urdf(
        root().join("scenes/robots/example-robot-data/robots/ur_description/urdf/ur5_robot.urdf"),
        &UrdfOptions { tip: Some("tool0".into()), ..Default::default() },
    )
    .unwrap();
    // 7 collision meshes, and one summary of the 7 visual meshes (drawn from the collision shapes instead).
    assert_eq!(bare.warnings.len(), 8, "{:?}", bare.warnings);
    assert!(bare.warnings[0].contains("package `example-robot-data` not found"), "{}", bare.warnings[0]);
    assert!(bare.warnings[7].starts_with("7 visual shape(s) skipped (links base_link, shoulder_link"), "{}", bare.warnings[7]);
    let q = [0.3, -1.1, 0.8, 0.2, -0.5, 1.3];
    assert_eq!(bare.model.rne(&q, &q, &q).unwrap(), ur5.rne(&q, &q, &q).unwrap());
}

#[test]
fn panda_catalog_scene_from_the_published_urdf_tracks_and_lists_its_locked_fingers() {
    use scenes::runner::FrameRenderer;
    use scenes::{run_scene, RunOptions, Scene, SceneFile};
    let scene = Scene::load(&root().join("scenes/catalog/panda_urdf_computed_torque.toml")).unwrap();
    let out = tempfile::tempdir().unwrap();
    let opts = RunOptions { out: out.path().to_path_buf(), frames: false };
    let s = run_scene(&scene, &opts, &mut FrameRenderer::default(), &mut |_| {}).unwrap();
    eprintln!("panda (URDF): {:?} {:?}", s.metrics, s.model_notes);
    assert!(s.passed);
    assert!(s.metrics.tracking_error_max <= 1e-3);
    assert_eq!(s.model_notes.len(), 3, "{:?}", s.model_notes);
    assert!(s.model_notes[0].starts_with("11 visual shape(s) skipped"), "{}", s.model_notes[0]);
    assert!(s.model_notes[1].contains("panda_finger_joint1") && s.model_notes[1].contains("folded into link 7"));
    assert!(s.adjustments.is_empty(), "{:?}", s.adjustments);
}

#[test]
fn iiwa14_visuals_are_drakes_gltf_meshes_in_their_colours_on_their_collision_spheres() {
    use mechanics::chain::Geometry;
    let imp = load_urdf(root().join("scenes/robots/iiwa14/iiwa14_spheres_collision.urdf"), &options(Some("iiwa_link_ee"))).unwrap();
    assert_eq!(imp.warnings, ["15 element(s) of other XML namespaces ignored: <drake:collision_filter_group>, <drake:gear_ratio>, <drake:rotor_inertia>"]);
    let m = &imp.model;
    assert!(!m.base_visuals().is_empty(), "link_0 is drawn from its glTF");
    let kuka_orange = [1.0, 0.4237, 0.0]; // glTF (1, 0.15, 0) linear, sRGB-encoded
    let mut orange = 0;
    for (i, j) in m.joints().iter().enumerate() {
        assert!(!j.visuals.is_empty(), "link {} has visuals", i + 1);
        // Every collision sphere's centre lies inside the box of the link's visual
        // vertices: the glTF +Y-up meshes are turned to the URDF's +Z up
        // (unturned, the spheres along a link's z would fall outside).
        let (mut lo, mut hi) = (nalgebra::Vector3::repeat(f64::INFINITY), nalgebra::Vector3::repeat(f64::NEG_INFINITY));
        for v in &j.visuals {
            let Geometry::Mesh { vertices, .. } = &v.shape.geometry else { panic!("link {}: a glTF mesh", i + 1) };
            for p in vertices {
                let w = v.shape.origin.to_isometry() * p;
                lo = lo.inf(&w.coords);
                hi = hi.sup(&w.coords);
            }
            let c = v.rgba.expect("glTF material colour");
            orange += usize::from((0..3).all(|k| (c[k] - kuka_orange[k]).abs() < 1e-3));
        }
        let spheres: Vec<_> = j.geometry.iter().filter(|g| matches!(g.geometry, Geometry::Sphere { .. })).collect();
        assert!(!spheres.is_empty(), "link {}", i + 1);
        for g in spheres {
            let c = g.origin.pos;
            assert!((0..3).all(|k| c[k] >= lo[k] - 0.01 && c[k] <= hi[k] + 0.01), "link {}: sphere at {c:?} outside the visual box {lo:?}–{hi:?}", i + 1);
        }
    }
    assert_eq!(orange, 3, "links 2, 4 and 6 have an orange part");

    // Drawn: the frame's solids carry the description's colours, the base
    // is link_0's mesh (no block), and a render shows them: the links add
    // thousands of grey pixels (Drake's grey, sRGB 0.48) that the links'
    // collision spheres (in the palette colours) do not have.
    let built = sim::ArmSpec::from_model(m, &sim::builder::BuildOptions::default()).unwrap();
    let shapes = scenes::draw::ArmShapes::of(&built.spec, m);
    assert!(!shapes.base.is_empty() && shapes.links.iter().all(|l| !l.visuals.is_empty()));
    let q = [0.3, 0.6, 0.0, -1.2, 0.0, 0.8, 0.0];
    let mut d = mechanics::chain::Data::new(m);
    mechanics::kinematics::fk::fk_all(m, &mut d, &q).unwrap();
    let links: Vec<nalgebra::Isometry3<f64>> = d.frames[1..].iter().map(|f| f.to_isometry()).collect();
    let base = d.frames[0].to_isometry();
    let grey_pixels = |shapes: &scenes::draw::ArmShapes| {
        let list = scenes::draw::inset_list(&base, &links, &links, shapes, 0.04, nalgebra::Vector3::zeros());
        let mut pts = shapes.base_corners(&base);
        for (s, p) in shapes.links.iter().zip(&links) {
            pts.extend(s.corners(p, 0.04));
        }
        let camera = scenes::draw::spatial_camera(&pts, 320, 240);
        let mut r = renders::Renderer::new(renders::RendererOptions { width: 320, height: 240, msaa: 4, background: renders::Color::WHITE }).unwrap();
        let img = r.render(&list, &camera).unwrap();
        img.pixels().filter(|p| {
            let [r, g, b, _] = p.0.map(i32::from);
            (r - g).abs() < 14 && (g - b).abs() < 14 && (60..200).contains(&r)
        }).count()
    };
    let drawn = grey_pixels(&shapes);
    let mut plain = shapes.clone();
    for l in &mut plain.links {
        l.visuals.clear();
    }
    let collision = grey_pixels(&plain);
    eprintln!("iiwa 14 at 320×240: {drawn} grey pixels with the links drawn from their glTF visuals, {collision} from their collision spheres");
    assert!(drawn > collision + 3000 && drawn > 3 * collision, "{drawn} vs {collision}");
}
