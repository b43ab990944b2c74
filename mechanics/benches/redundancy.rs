//! Criterion benches of §8 redundancy resolution on the 7-DOF Panda (6-D
//! task) and `planar_rrr` (2-D task): ids `pinv/<arm>` (SVD-based J⁺ of the
//! task Jacobian with the report), `pinv_projector/<arm>` (J⁺ and I − J⁺J),
//! `redundancy_tick/<arm>` (one resolved-rate control tick: FK, Jacobian,
//! task error, J⁺, projector, joint-limit + manipulability gradients, q̇),
//! `redundancy_tick_accel/panda` (one resolved-acceleration tick: J, J̇q̇,
//! J⁺, projector, gradients, q̈, τ by RNEA). Targets: `pinv/panda` ≤ 2 µs,
//! `redundancy_tick/panda` ≤ 5 µs.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use mechanics::chain::builtins::{panda, planar_rrr, PANDA_QR};
use mechanics::chain::{Data, Model};
use mechanics::control::RedundantResolvedAcceleration;
use mechanics::kinematics::{fk_hand, jacobian};
use mechanics::redundancy::{task_jacobian, JointLimitCriterion, Pseudoinverse, ResolvedRate, Secondary};
use mechanics::trajectory::HandReference;
use nalgebra::{SMatrix, SVector, Vector6};

fn task_jac<const M: usize, const N: usize>(m: &Model, q: &[f64], rows: &[usize; M]) -> SMatrix<f64, M, N> {
    let mut data = Data::new(m);
    jacobian(m, &mut data, q).unwrap();
    let mut j = SMatrix::zeros();
    task_jacobian(&data, rows, &mut j);
    j
}

fn bench(c: &mut Criterion) {
    let (pa, pr) = (panda(), planar_rrr());
    let q_rrr = [0.3, 1.0, 0.8];
    let pose = [0, 1, 2, 3, 4, 5];
    let planar = [0, 1];
    let j7 = task_jac::<6, 7>(&pa, &PANDA_QR, &pose);
    let j3 = task_jac::<2, 3>(&pr, &q_rrr, &planar);

    let mut g = c.benchmark_group("pinv");
    let mut p7 = Pseudoinverse::<6, 7>::default();
    g.bench_function("panda", |b| b.iter(|| black_box(p7.compute_pinv(black_box(&j7)))));
    let mut p3 = Pseudoinverse::<2, 3>::default();
    g.bench_function("planar_rrr", |b| b.iter(|| black_box(p3.compute_pinv(black_box(&j3)))));
    g.finish();

    let mut g = c.benchmark_group("pinv_projector");
    g.bench_function("panda", |b| b.iter(|| black_box(p7.compute(black_box(&j7)))));
    g.finish();

    let sec = Secondary::none().with_joint_limits(1.0, JointLimitCriterion::Barrier).with_manipulability(1.0);
    let mut g = c.benchmark_group("redundancy_tick");
    let mut rr7 = ResolvedRate::<6, 7>::new(&pa, pose, 20.0).unwrap().with_secondary(sec);
    let target7 = fk_hand(&pa, &PANDA_QR).unwrap();
    let v6 = SVector::<f64, 6>::from([0.05, 0.0, 0.0, 0.0, 0.0, 0.0]);
    g.bench_function("panda", |b| {
        b.iter(|| black_box(rr7.tick(black_box(&pa), black_box(&PANDA_QR), &target7, &v6).unwrap().qd))
    });
    let mut rr3 = ResolvedRate::<2, 3>::new(&pr, planar, 20.0).unwrap().with_secondary(sec);
    let target3 = fk_hand(&pr, &q_rrr).unwrap();
    let v2 = SVector::<f64, 2>::from([0.05, 0.0]);
    g.bench_function("planar_rrr", |b| {
        b.iter(|| black_box(rr3.tick(black_box(&pr), black_box(&q_rrr), &target3, &v2).unwrap().qd))
    });
    g.finish();

    let mut g = c.benchmark_group("redundancy_tick_accel");
    let mut ra = RedundantResolvedAcceleration::<6, 7>::redundant(pa.clone(), pose, 400.0, 40.0, 10.0).unwrap().with_secondary(sec);
    let qd = [0.1, -0.1, 0.2, 0.05, -0.2, 0.1, 0.3];
    let reference = HandReference { velocity: Vector6::from_column_slice(v6.as_slice()), ..HandReference::hold(&target7) };
    let mut tau = [0.0; 7];
    g.bench_function("panda", |b| {
        b.iter(|| {
            ra.tick(black_box(&PANDA_QR), black_box(&qd), &reference, &mut tau).unwrap();
            black_box(tau)
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
