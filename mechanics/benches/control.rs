//! Criterion benches of one control tick of every §9 controller on
//! `puma560` at its nominal pose, ids `ctrl/<name>/puma560` with <name> =
//! [`Controller::name`]: ik_joint_pd (a), restoring_force (b),
//! computed_torque and resolved_acceleration (c), force (d), hybrid (e),
//! impedance (f), stiffness (g). Targets (issue 7): ≤ 1 µs for (b), (d), (g);
//! ≤ 2 µs for (c), (e), (f).

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use mechanics::chain::builtins::{puma560, PUMA560_QN};
use mechanics::control::*;
use mechanics::kinematics::fk_hand;
use nalgebra::{Matrix3, Vector6};

fn controllers() -> Vec<Box<dyn Controller>> {
    let m = puma560();
    let t = TaskSpace::pose();
    let n = 6;
    vec![
        Box::new(IkJointPd::new(m.clone(), JointSource::HandIk { task: t, iterations: 1, lambda: 1e-3 }, vec![100.0; n], vec![10.0; n]).unwrap()),
        Box::new(RestoringForce::new(m.clone(), t, Vector6::repeat(500.0), vec![5.0; n]).unwrap()),
        Box::new(JointComputedTorque::critically_damped(m.clone(), 20.0).unwrap()),
        Box::new(ResolvedAcceleration::critically_damped(m.clone(), t, 20.0).unwrap()),
        Box::new(ForceControl::new(m.clone(), t, ForceGains::uniform(n, 1.0, 10.0, 50.0)).unwrap()),
        Box::new(
            HybridControl::new(m.clone(), t, Matrix3::identity(), [true, true, false, true, true, true], HybridGains::new(20.0, 1.0, 10.0, 50.0))
                .unwrap(),
        ),
        Box::new(ImpedanceControl::new(m.clone(), t, ImpedanceGains::uniform(2.0, 100.0, 500.0)).unwrap()),
        Box::new(StiffnessControl::diagonal(m, t, Vector6::repeat(500.0), vec![5.0; n]).unwrap()),
    ]
}

fn bench(c: &mut Criterion) {
    let model = puma560();
    let q = PUMA560_QN.to_vec();
    let mut s = SensedState::new(6);
    s.q.copy_from_slice(&q);
    s.qd.copy_from_slice(&[0.1, -0.2, 0.1, 0.3, -0.1, 0.2]);
    s.wrench = Some(Vector6::new(0.0, 0.0, -4.0, 0.0, 0.0, 0.0));
    let mut r = Reference::zeros(6);
    r.joint.q.copy_from_slice(&q);
    let mut hand = HandReference::hold(&fk_hand(&model, &q).unwrap());
    hand.position.x += 0.01;
    r.hand = hand;
    r.force = Vector6::new(0.0, 0.0, -5.0, 0.0, 0.0, 0.0);
    let mut g = c.benchmark_group("ctrl");
    for mut ctrl in controllers() {
        let mut u = vec![0.0; 6];
        let id = format!("{}/puma560", ctrl.name());
        g.bench_function(id, |b| {
            b.iter(|| {
                ctrl.update(1e-3, black_box(&s), black_box(&r), &mut u).unwrap();
                black_box(&u);
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
