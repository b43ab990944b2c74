//! Render + read-back time of the `frame/puma560_720p` frames (the criterion
//! bench's 16 poses of the demo Puma 560 at 1280×720, 4× MSAA on the adapter
//! `WGPU_BACKEND` picks), for timing ours next to MuJoCo's offscreen frame in
//! one session (`tools/reference_benches/mujoco/frame_ab.py`).
//!
//! * `frame_time [rounds]`: after 4 warm-up frames, `rounds` rounds of the 16
//!   frames; prints the wall-clock median and minimum of the rounds' mean
//!   frame time and the process's CPU time per frame (all threads, so the
//!   rasteriser's worker threads too).
//! * `frame_time --serve`: prints `ready`, then renders one round per line
//!   read from stdin and answers `<wall ms> <cpu ms>` per frame, so that a
//!   driver can interleave it round by round with another renderer.
//!
//! `cargo run --release -p renders --example frame_time [rounds | --serve]`
use renders::*;
use std::io::BufRead;
use std::time::Instant;

/// CPU time of this process so far, s: the sum over its threads of
/// `/proc/self/task/*/schedstat`'s run time (ns resolution); 0 elsewhere.
fn cpu_seconds() -> f64 {
    let Ok(tasks) = std::fs::read_dir("/proc/self/task") else { return 0.0 };
    let ns: u64 = tasks
        .filter_map(|t| std::fs::read_to_string(t.ok()?.path().join("schedstat")).ok())
        .filter_map(|s| s.split_whitespace().next()?.parse::<u64>().ok())
        .sum();
    ns as f64 * 1e-9
}

/// Renders the 16 frames once: (wall, CPU) ms per frame.
fn round(r: &mut Renderer, frames: &[(DrawList, Camera)]) -> (f64, f64) {
    let (t0, c0) = (Instant::now(), cpu_seconds());
    for (list, cam) in frames {
        r.render(list, cam).unwrap();
    }
    let n = frames.len() as f64;
    (t0.elapsed().as_secs_f64() * 1e3 / n, (cpu_seconds() - c0) * 1e3 / n)
}

fn main() {
    let arg = std::env::args().nth(1);
    let (w, h) = (1280, 720);
    let frames: Vec<(DrawList, Camera)> = (0..16).map(|i| demo::puma560(i as f64 * 0.1, w, h)).collect();
    let mut r = Renderer::new(RendererOptions::default()).expect("adapter");
    for (list, cam) in frames.iter().take(4) {
        r.render(list, cam).unwrap();
    }
    if arg.as_deref() == Some("--serve") {
        println!("ready {}", r.adapter_summary());
        for line in std::io::stdin().lock().lines() {
            if line.is_err() {
                break;
            }
            let (wall, cpu) = round(&mut r, &frames);
            println!("{wall:.4} {cpu:.4}");
        }
        return;
    }
    let rounds: usize = arg.map_or(7, |s| s.parse().expect("rounds"));
    let (mut wall, mut cpu): (Vec<f64>, Vec<f64>) = (0..rounds.max(1)).map(|_| round(&mut r, &frames)).unzip();
    wall.sort_by(f64::total_cmp);
    cpu.sort_by(f64::total_cmp);
    println!(
        "ours {} frame/puma560_720p: wall median {:.2} ms [min {:.2}]  cpu median {:.2} [min {:.2}]",
        r.adapter_summary(),
        wall[wall.len() / 2],
        wall[0],
        cpu[cpu.len() / 2],
        cpu[0]
    );
}
