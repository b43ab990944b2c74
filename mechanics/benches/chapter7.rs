//! Criterion benches of §7 parallel mechanisms (targets from issue 8):
//! `parallel_fk_all/3rrr` (every assembly mode, ≤ 50 µs), `parallel_ik/3rrr`
//! (one branch combination, ≤ 100 ns), `wire_tensions/planar_4` (exact
//! tension distribution, ≤ 5 µs), `grasp_forces/two_finger` (clarabel QP,
//! ≤ 200 µs).

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use mechanics::hand::two_finger_hand;
use mechanics::parallel::{parallel_3rrr, Branch, Branches, PlanarPose};
use mechanics::wire::{wire_planar_4, TensionObjective};

fn bench(c: &mut Criterion) {
    let m = parallel_3rrr();
    let pose = PlanarPose::new(0.02, -0.01, 0.1);
    let br = Branches([Branch::Plus; 3]);
    let theta = m.ik(&pose, br).unwrap();
    c.benchmark_group("parallel_fk_all").bench_function("3rrr", |b| b.iter(|| black_box(m.fk_all(black_box(&theta)))));
    c.benchmark_group("parallel_ik").bench_function("3rrr", |b| b.iter(|| m.ik(black_box(&pose), black_box(br)).unwrap()));

    let wm = wire_planar_4();
    let wp = PlanarPose::new(0.1, 0.05, 0.05);
    let w = wm.gravity_wrench();
    c.benchmark_group("wire_tensions")
        .bench_function("planar_4", |b| b.iter(|| wm.tensions(black_box(&wp), black_box(&w), TensionObjective::MinNorm).unwrap()));

    let hand = two_finger_hand();
    let g = hand.nominal_grasp().unwrap();
    let hw = hand.gravity_wrench();
    c.benchmark_group("grasp_forces")
        .bench_function("two_finger", |b| b.iter(|| hand.grasp_forces(black_box(&g), black_box(&hw)).unwrap()));
}

criterion_group!(benches, bench);
criterion_main!(benches);
