//! Criterion benches (issue 6): `frame/puma560_720p` = render + read-back of
//! one 1280×720 4×MSAA frame of the demo Puma 560 (ghost, triads, arrow,
//! 600-point trail, floor grid, labels; ≈ 7 k triangles, the trail decimated to 15 points); `png/720p` = PNG
//! encoding of one such frame (in memory); `frame/puma560_720p_shadow` = the
//! same frame with the optional soft ground shadow. After them, the sustained rate of
//! 100 frames through a [`FrameSink`] (rendering overlapped with read-back
//! and PNG encoding on a worker thread) is printed as `sustained: … fps`.
//!
//! `cargo bench -p renders --bench render` (set `WGPU_BACKEND=gl|vulkan`).

use criterion::{criterion_group, Criterion};
use renders::*;
use std::time::{Duration, Instant};

fn benches(c: &mut Criterion) {
    let (w, h) = (1280, 720);
    let mut r = Renderer::new(RendererOptions::default()).expect("adapter");
    eprintln!("adapter: {}", r.adapter_summary());
    let scenes: Vec<(DrawList, Camera)> = (0..16).map(|i| demo::puma560(i as f64 * 0.1, w, h)).collect();
    let img = r.render(&scenes[0].0, &scenes[0].1).unwrap();
    eprintln!("puma560_720p: {} triangles", r.last_triangle_count());
    let mut i = 0;
    c.benchmark_group("frame").sample_size(20).measurement_time(Duration::from_secs(4)).bench_function("puma560_720p", |b| {
        b.iter(|| {
            i = (i + 1) % scenes.len();
            r.render(&scenes[i].0, &scenes[i].1).unwrap()
        })
    });
    // The same frames with the (optional) soft ground shadow, for its cost.
    let shadowed: Vec<(DrawList, Camera)> = (0..16).map(|i| demo::puma560_with_shadow(i as f64 * 0.1, w, h)).collect();
    c.benchmark_group("frame").sample_size(20).measurement_time(Duration::from_secs(4)).bench_function("puma560_720p_shadow", |b| {
        b.iter(|| {
            i = (i + 1) % shadowed.len();
            r.render(&shadowed[i].0, &shadowed[i].1).unwrap()
        })
    });
    let mut buf = Vec::with_capacity(1 << 20);
    c.benchmark_group("png").sample_size(20).measurement_time(Duration::from_secs(3)).bench_function("720p", |b| {
        b.iter(|| {
            buf.clear();
            encode_png(&img, &mut buf).unwrap();
            buf.len()
        })
    });
    eprintln!("png/720p: {} bytes per frame", buf.len());

    // Sustained throughput, 100 frames to files.
    let dir = std::env::temp_dir().join(format!("renders-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut sink = FrameSink::new(r);
    let t0 = Instant::now();
    for k in 0..100 {
        let (l, cam) = &scenes[k % scenes.len()];
        sink.render_to_file(l, cam, dir.join(format!("{k:06}.png"))).unwrap();
    }
    let (_, n) = sink.finish().unwrap();
    let dt = t0.elapsed().as_secs_f64();
    println!("sustained: {n} frames (1280x720, 4x MSAA, PNG files) in {dt:.2} s = {:.1} fps", n as f64 / dt);
    std::fs::remove_dir_all(&dir).unwrap();
}

criterion_group!(group, benches);

fn main() {
    group();
    Criterion::default().configure_from_args().final_summary();
}
