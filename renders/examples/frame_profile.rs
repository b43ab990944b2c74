//! Where the time of a `frame/puma560_720p` frame goes: render + read-back
//! of an empty list, the floor grid alone and the full demo Puma 560, with
//! 4× MSAA and without, on the adapter `WGPU_BACKEND` picks.
//! `cargo run --release -p renders --example frame_profile [frames]`.

use renders::*;
use std::time::Instant;

/// Mean render + read-back time [ms] over `n` frames cycling through `scenes`.
fn time(r: &mut Renderer, scenes: &[(DrawList, Camera)], n: usize) -> f64 {
    for (list, cam) in scenes.iter().cycle().take(5) {
        r.render(list, cam).unwrap();
    }
    let t0 = Instant::now();
    for (list, cam) in scenes.iter().cycle().take(n) {
        r.render(list, cam).unwrap();
    }
    t0.elapsed().as_secs_f64() * 1e3 / n as f64
}

fn main() {
    let (w, h) = (1280, 720);
    let n = std::env::args().nth(1).map_or(60, |s| s.parse().expect("frame count"));
    for msaa in [4, 1] {
        let mut r = Renderer::new(RendererOptions { msaa, ..RendererOptions::default() }).expect("adapter");
        let full: Vec<(DrawList, Camera)> = (0..16).map(|i| demo::puma560(i as f64 * 0.1, w, h)).collect();
        let cam = full[0].1;
        let mut floor = DrawList::new();
        floor.floor_grid(&nalgebra::Isometry3::identity(), 0.8, 0.2, Color::rgb(0.93, 0.93, 0.93), Color::rgb(0.72, 0.72, 0.72));
        println!(
            "{} {msaa}x: empty {:.2} ms, floor {:.2} ms, full {:.2} ms",
            r.adapter_summary(),
            time(&mut r, &[(DrawList::new(), cam)], n),
            time(&mut r, &[(floor, cam)], n),
            time(&mut r, &full, n)
        );
    }
}
