//! The slice end to end (without frames): the catalog's computed-torque scene
//! tracks its quintic within 1e-3 rad, model and physics agree (the one-step
//! residual is ≤ 1e-2 at 1 ms and shrinks linearly with dt, so does the
//! energy drift E − E0 − W), a +1 % mass error in the simulated arm leaves a
//! floor that does not shrink, the engine-exact residual is round-off and sees
//! a +1e-6 mass error, and a free swing at the scene's physics step keeps its
//! energy to 0.1 %.

use std::path::Path;

use scenes::runner::FrameRenderer;
use scenes::{run_scene, RunOptions, Scene, SceneFile, SceneSummary};

fn catalog_scene() -> Scene {
    Scene::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/catalog/rr_computed_torque.toml")).unwrap()
}

fn run(scene: &Scene) -> SceneSummary {
    let out = tempfile::tempdir().unwrap();
    let opts = RunOptions { out: out.path().to_path_buf(), frames: false };
    run_scene(scene, &opts, &mut FrameRenderer::default(), &mut |_| {}).unwrap()
}

#[test]
fn computed_torque_tracks_quintic_rr_within_1e_3() {
    let s = run(&catalog_scene());
    eprintln!("tracking max {:.3e} rad, residual RMS {:.3e}", s.metrics.tracking_error_max, s.metrics.residual_rms);
    assert!(s.metrics.tracking_error_max <= 1e-3, "{:?}", s.metrics);
    assert!(s.passed);
}

#[test]
fn residual_along_computed_torque_run_shrinks_linearly_with_dt() {
    let base = catalog_scene();
    let runs: Vec<SceneSummary> = [1e-3, 5e-4, 2.5e-4].iter().map(|&dt| run(&base.with_dt(dt))).collect();
    let r: Vec<f64> = runs.iter().map(|s| s.metrics.residual_rms).collect();
    eprintln!("RMS one-step residual (relative) at dt = 1, 0.5, 0.25 ms: {r:?}");
    assert!(r[0] <= 1e-2, "{r:?}");
    assert!(r[0] / r[1] >= 1.8 && r[1] / r[2] >= 1.8, "not linear in dt: {r:?}");
    // §6.3 bookkeeping: E − E0 − W is the engine's integration error, O(dt) too.
    let e: Vec<f64> = runs.iter().map(|s| s.metrics.energy_drift_max).collect();
    eprintln!("energy drift max |E − E0 − W| at dt = 1, 0.5, 0.25 ms: {e:?} J (peak kinetic {:.3} J)", runs[0].metrics.kinetic_energy_max);
    assert!(e[0] / e[1] >= 1.8 && e[1] / e[2] >= 1.8, "energy drift not linear in dt: {e:?}");
    assert!(e[0] < 0.05 * runs[0].metrics.kinetic_energy_max, "{e:?}");
}

#[test]
fn residual_floor_reveals_one_percent_mass_error() {
    let mut base = catalog_scene();
    base.simulation.engine.m2 = Some(1.5 * 1.01);
    let r: Vec<f64> = [1e-3, 5e-4, 2.5e-4].iter().map(|&dt| run(&base.with_dt(dt)).metrics.residual_rms).collect();
    let exact = run(&catalog_scene().with_dt(2.5e-4)).metrics.residual_rms;
    eprintln!("with engine m2 +1 %: {r:?}; exact model at 0.25 ms: {exact:.3e}");
    assert!(r[1] / r[2] < 1.5, "perturbed residual kept shrinking: {r:?}");
    assert!(r[2] > 3.0 * exact, "floor {:.3e} not above exact {exact:.3e}", r[2]);
}

#[test]
fn engine_exact_residual_is_round_off_and_sees_a_1e6_mass_error() {
    let exact = run(&catalog_scene());
    let mut base = catalog_scene();
    base.simulation.engine.m2 = Some(1.5 * (1.0 + 1e-6));
    let off = run(&base);
    let value = |s: &SceneSummary| s.checks.iter().find(|c| c.name == "max_engine_residual").map(|c| (c.value, c.pass)).unwrap();
    eprintln!("max engine-exact residual: {:?}; engine m2 +1e-6: {:?}", value(&exact), value(&off));
    assert!(exact.metrics.engine_residual_max <= 1e-9 && value(&exact).1, "{:?}", exact.metrics);
    assert!(!value(&off).1 && off.metrics.engine_residual_max > 1e-9, "{:?}", off.metrics);
}

#[test]
fn same_scene_gives_byte_identical_log_and_summary() {
    let scene = catalog_scene();
    let read = |dir: &Path, f: &str| std::fs::read(dir.join("rr_computed_torque").join(f)).unwrap();
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    for d in [&a, &b] {
        let opts = RunOptions { out: d.path().to_path_buf(), frames: false };
        run_scene(&scene, &opts, &mut FrameRenderer::default(), &mut |_| {}).unwrap();
    }
    assert_eq!(read(a.path(), "log.csv"), read(b.path(), "log.csv"));
    assert_eq!(read(a.path(), "summary.json"), read(b.path(), "summary.json"));
}

/// SPEC "Model vs physics": the RR arm swinging freely for 5 s loses ≤ 0.1 %
/// of its energy at the physics step and integrator the catalog's RR scene
/// uses (1 ms, 1 substep, midpoint; rapier's default semi-implicit Coriolis
/// term dissipates at O(dt): ≈ 11.5 % at 1 ms, see sim/tests/model_vs_physics.rs).
/// Energy is measured from the hanging rest pose.
#[test]
fn passive_swing_at_the_scenes_physics_step_keeps_energy() {
    use mechanics::dynamics::Dynamics;
    use mechanics::energy::{total_energy, EnergyWork};
    use sim::builder::{realisable_model, BuildOptions};
    let scene = catalog_scene();
    let build = BuildOptions { link_radius: scene.mechanism.link_radius, ..BuildOptions::default() };
    let spec = sim::ArmSpec::from_model(&scene.engine_model().unwrap(), &build).unwrap().spec;
    let (model, _) = realisable_model(&scene.model().unwrap(), &build).unwrap();
    let (dt, substeps) = (scene.simulation.dt, scene.simulation.substeps);
    let (q0, qd0) = ([0.8, -0.4], [0.0, 0.0]);
    let mut world = sim::ArmWorld::new(&spec, sim::StepOptions { dt, substeps }, &q0, &qd0).unwrap();
    world.set_integrator(scene.simulation.integrator.into());
    assert_eq!((dt, world.integrator()), (1e-3, sim::Integrator::Midpoint));
    let (mut data, mut ew) = (model.make_data(), EnergyWork::new(2));
    let e0 = total_energy(&model, &mut data, &mut ew, &q0, &qd0).unwrap();
    let e_rest = total_energy(&model, &mut data, &mut ew, &[-std::f64::consts::FRAC_PI_2, 0.0], &[0.0; 2]).unwrap();
    for _ in 0..(5.0 / dt).round() as usize {
        world.step(&[0.0, 0.0]).unwrap();
    }
    let (mut q, mut qd) = ([0.0; 2], [0.0; 2]);
    world.joint_positions(&mut q);
    world.joint_velocities(&mut qd);
    let loss = (e0 - total_energy(&model, &mut data, &mut ew, &q, &qd).unwrap()) / (e0 - e_rest);
    eprintln!("RR passive swing 5 s at the scene's dt = {dt:e} s, {substeps} substep(s): energy loss {:.4} %", loss * 100.0);
    assert!(loss.abs() <= 1e-3, "energy loss {loss:.3e}");
}
