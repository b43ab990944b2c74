//! One 1 kHz control tick of the Puma 560 (adjusted): physics step (1 substep),
//! encoders, noisy force sensor and computed-torque controller
//! (mechanics::control::JointComputedTorque), free and pressing a wall; plus the
//! bare engine step in the same closed-loop state for the overhead ratio; the
//! tick again with the engine's midpoint integrator (`*_midpoint`) and with
//! rapier's own implicit-Coriolis one (`*_semi_implicit`).

use criterion::{criterion_group, criterion_main, Criterion};

#[path = "../tests/common/puma.rs"]
mod puma;

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("step_ct");
    for (id, wall, integrator) in puma::STEP_CT_CASES {
        let mut p = puma::puma_ct_warm(wall, integrator);
        g.bench_function(id, |b| b.iter(|| p.tick()));
    }
    g.finish();
    // The engine's own step in the same closed-loop state, for the tick
    // overhead: each iteration runs one untimed tick (which keeps the loop,
    // and the hand on the wall, as in step_ct) and times one more physics
    // step under that tick's torque. (Stepping with one torque held for the
    // whole measurement lets the arm drift off the wall, which is cheaper.)
    let mut g = c.benchmark_group("step_engine");
    for (id, wall) in [("puma560_free", false), ("puma560_wall", true)] {
        let mut p = puma::puma_ct_warm(wall, sim::Integrator::default());
        g.bench_function(id, |b| {
            b.iter_custom(|iters| {
                let mut timed = std::time::Duration::ZERO;
                for _ in 0..iters {
                    p.tick();
                    let t0 = std::time::Instant::now();
                    p.rig.world.step(&p.tau).unwrap();
                    timed += t0.elapsed();
                }
                timed
            })
        });
    }
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30).warm_up_time(std::time::Duration::from_millis(500)).measurement_time(std::time::Duration::from_secs(2));
    targets = bench
}
criterion_main!(benches);
