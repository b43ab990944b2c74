//! Criterion benches of the §6 chain dynamics, ids `<algorithm>/<arm>`,
//! arm ∈ {puma560, panda}, at a fixed random state (q within limits):
//! - `rnea/<arm>`: τ = RNEA(q, q̇, q̈) with gravity ([`rnea`]);
//! - `crba/<arm>`: M(q) by the composite-rigid-body algorithm ([`crba`]);
//! - `aba/<arm>`: q̈ = ABA(q, q̇, τ) ([`aba`]);
//! - `minv_cholesky/<arm>`: q̈ = M⁻¹(τ − h − g) by CRBA + RNEA bias + in-place
//!   Cholesky ([`forward_dynamics`] on the chain's `Dynamics` impl).
//!
//! Compare with Pinocchio 4.1 on the same machine (issue 4): Puma rnea
//! 675–687 ns, crba 304–310, aba 1430–1528; Panda rnea 793–800, crba 371–374,
//! aba 1646–1983.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use mechanics::chain::builtins::{panda, puma560};
use mechanics::chain::Model;
use mechanics::dynamics::aba::aba;
use mechanics::dynamics::crba::crba;
use mechanics::dynamics::data::DynamicsData;
use mechanics::dynamics::rnea::rnea;
use mechanics::dynamics::{forward_dynamics, ForwardDynamicsWork};
use nalgebra::DMatrix;

/// A fixed pseudo-random state: q inside the limits, q̇, q̈ in [−1, 1].
fn state(model: &Model) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let mut s: u64 = 0x2545_F491_4F6C_DD1D;
    let mut u = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    let q = model.joints().iter().map(|j| j.limits.lower + (j.limits.upper - j.limits.lower) * u()).collect();
    let n = model.dof();
    let qd = (0..n).map(|_| 2.0 * u() - 1.0).collect();
    let qdd = (0..n).map(|_| 2.0 * u() - 1.0).collect();
    (q, qd, qdd)
}

fn bench(c: &mut Criterion) {
    let arms = [("puma560", puma560()), ("panda", panda())];
    for (name, m) in &arms {
        let n = m.dof();
        let (q, qd, qdd) = state(m);
        let mut data = DynamicsData::new(m);
        let mut tau = vec![0.0; n];
        c.bench_function(&format!("rnea/{name}"), |b| {
            b.iter(|| rnea(m, &mut data, black_box(&q), black_box(&qd), black_box(&qdd), &mut tau).unwrap())
        });
        let mut mm = DMatrix::zeros(n, n);
        c.bench_function(&format!("crba/{name}"), |b| b.iter(|| crba(m, &mut data, black_box(&q), &mut mm).unwrap()));
        rnea(m, &mut data, &q, &qd, &qdd, &mut tau).unwrap();
        let mut out = vec![0.0; n];
        c.bench_function(&format!("aba/{name}"), |b| {
            b.iter(|| aba(m, &mut data, black_box(&q), black_box(&qd), black_box(&tau), &mut out).unwrap())
        });
        let mut work = ForwardDynamicsWork::new(n);
        c.bench_function(&format!("minv_cholesky/{name}"), |b| {
            b.iter(|| forward_dynamics(m, &mut data, &mut work, black_box(&q), black_box(&qd), black_box(&tau), &mut out).unwrap())
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
