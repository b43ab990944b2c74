//! Criterion benches of §3.1 forward kinematics and §4.1 Jacobians, ids
//! `fk/<arm>` (hand pose), `fk_all/<arm>` (every link frame + joint axes),
//! `jacobian/<arm>` (FK + 6×n geometric hand Jacobian), arm ∈ {puma560, panda}.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use mechanics::chain::builtins::{panda, puma560, PANDA_QR, PUMA560_QN};
use mechanics::chain::Data;
use mechanics::kinematics::{fk_all, fk_hand, jacobian};

fn bench(c: &mut Criterion) {
    let arms = [("puma560", puma560(), PUMA560_QN.to_vec()), ("panda", panda(), PANDA_QR.to_vec())];
    let mut g = c.benchmark_group("fk");
    for (name, m, q) in &arms {
        g.bench_function(*name, |b| b.iter(|| fk_hand(black_box(m), black_box(q)).unwrap()));
    }
    g.finish();
    let mut g = c.benchmark_group("fk_all");
    for (name, m, q) in &arms {
        let mut data = Data::new(m);
        g.bench_function(*name, |b| {
            b.iter(|| {
                fk_all(black_box(m), &mut data, black_box(q)).unwrap();
                black_box(&data.hand);
            })
        });
    }
    g.finish();
    let mut g = c.benchmark_group("jacobian");
    for (name, m, q) in &arms {
        let mut data = Data::new(m);
        g.bench_function(*name, |b| {
            b.iter(|| {
                black_box(jacobian(black_box(m), &mut data, black_box(q)).unwrap());
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
