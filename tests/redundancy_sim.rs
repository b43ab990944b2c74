//! §8 kinematic redundancy with physics behind it: the resolved-acceleration
//! law of `mechanics::control` with the §8 SVD pseudo-inverse and secondary
//! objectives (τ from RNEA) drives the rapier twin of a
//! redundant arm; a secondary objective moves the joints through the null
//! space while the hand stays put.

use mechanics::chain::{builtins, Model};
use mechanics::control::RedundantResolvedAcceleration;
use mechanics::redundancy::{JointLimitCriterion, Secondary};
use mechanics::trajectory::HandReference;
use sim::builder::BuildOptions;
use sim::{ArmSpec, ArmWorld, StepOptions};

/// `model` with position limits ±`limit` on every joint.
fn with_limits(model: &Model, limit: f64) -> Model {
    let mut b = Model::builder("planar_rrr_limited").gravity(*model.gravity()).base(*model.base()).tool(*model.tool());
    for j in model.joints() {
        b = b.joint(j.clone().with_position_limits(-limit, limit));
    }
    b.build().unwrap()
}

/// Runs `seconds` of null-space motion at 1 kHz; returns (largest joint
/// displacement \[rad\], largest hand drift \[m\]).
fn null_space_run<const M: usize, const N: usize>(
    model: &Model,
    rows: [usize; M],
    q0: [f64; N],
    secondary: Secondary,
    seconds: f64,
) -> (f64, f64) {
    let built = ArmSpec::from_model(model, &BuildOptions::default()).unwrap();
    let model = &built.model; // the engine's (realisable) parameters on the analytic side too
    let mut world = ArmWorld::new(&built.spec, StepOptions::default(), &q0, &[0.0; N]).unwrap();
    let hold = model.fkine(&q0).unwrap();
    let mut ctrl =
        RedundantResolvedAcceleration::<M, N>::redundant(model.clone(), rows, 400.0, 40.0, 2.0).unwrap().with_secondary(secondary);
    let (mut q, mut qd, mut tau) = ([0.0; N], [0.0; N], [0.0; N]);
    let (mut moved, mut drift) = (0.0f64, 0.0f64);
    let reference = HandReference::hold(&hold);
    for _ in 0..(seconds * 1000.0) as usize {
        world.joint_positions(&mut q);
        world.joint_velocities(&mut qd);
        ctrl.tick(&q, &qd, &reference, &mut tau).unwrap();
        world.step(&tau).unwrap();
        world.joint_positions(&mut q);
        for i in 0..N {
            moved = moved.max((q[i] - q0[i]).abs());
        }
        let p = model.fkine(&q).unwrap().pos;
        let err = if M == 2 { (p - hold.pos).xy().norm() } else { (p - hold.pos).norm() };
        drift = drift.max(err);
    }
    (moved, drift)
}

#[test]
fn null_space_motion_of_planar_rrr_in_sim_keeps_the_hand_still() {
    let model = with_limits(&builtins::planar_rrr(), 2.5);
    let secondary = Secondary::none().with_joint_limits(400.0, JointLimitCriterion::Centering);
    let (moved, drift) = null_space_run::<2, 3>(&model, [0, 1], [1.8, -1.9, 2.0], secondary, 3.0);
    eprintln!("planar_rrr: joints moved {moved:.3} rad, hand drift {drift:.2e} m");
    assert!(moved >= 0.5, "joints moved only {moved} rad");
    assert!(drift <= 1e-4, "hand drifted {drift} m");
}

#[test]
fn null_space_motion_of_panda_in_sim_keeps_the_hand_still() {
    let model = builtins::panda();
    let secondary = Secondary::none().with_joint_limits(2000.0, JointLimitCriterion::Centering);
    let q0 = [1.0, 0.5, 1.0, -1.0, -1.5, 1.0, -2.0];
    let (moved, drift) = null_space_run::<6, 7>(&model, [0, 1, 2, 3, 4, 5], q0, secondary, 3.0);
    eprintln!("panda: joints moved {moved:.3} rad, hand drift {drift:.2e} m");
    assert!(moved >= 0.5, "joints moved only {moved} rad");
    assert!(drift <= 1e-4, "hand drifted {drift} m");
}
