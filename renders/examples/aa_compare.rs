//! The anti-aliasing methods side by side on the adapter `WGPU_BACKEND`
//! picks: quality of each against the 4× MSAA golden images
//! (`tests/golden/*.png`, 480×270: whole-image SSIM, SSIM and mean absolute
//! error over the pixels near edges, [`renders::golden::similarity`]) and
//! the render + read-back time of the 1280×720 `frame/puma560_720p` frames,
//! the methods interleaved round by round so that a busy machine slows all
//! alike (median and minimum of the rounds' means; wall clock, and the
//! process's CPU time from `/proc/self/stat` where there is one).
//!
//! `cargo run --release -p renders --example aa_compare [rounds] [frames per round]`

use renders::golden::similarity;
use renders::*;
use std::time::Instant;

/// User + system CPU time of this process so far (s), all threads; 0 where
/// `/proc/self/stat` is missing.
fn cpu_seconds() -> f64 {
    let Ok(stat) = std::fs::read_to_string("/proc/self/stat") else { return 0.0 };
    // Fields after the parenthesised command name; utime and stime are the 14th and 15th.
    let rest = stat.rsplit_once(')').map_or("", |(_, r)| r);
    let f: Vec<f64> = rest.split_whitespace().skip(11).take(2).filter_map(|v| v.parse().ok()).collect();
    f.iter().sum::<f64>() / 100.0
}

const METHODS: [Antialias; 3] = [Antialias::Msaa4, Antialias::CpuFxaa, Antialias::None];

fn main() {
    let mut args = std::env::args().skip(1);
    let rounds: usize = args.next().map_or(7, |s| s.parse().expect("rounds"));
    let per: usize = args.next().map_or(16, |s| s.parse().expect("frames per round"));
    let gpu = Gpu::new().expect("adapter");
    let golden = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden");
    let (w, h) = (480, 270);
    let scenes = [("rr_arm", demo::rr_arm(w, h)), ("puma560", demo::puma560(1.0, w, h)), ("puma560_shadow", demo::puma560_with_shadow(1.0, w, h))];
    for aa in METHODS {
        let mut r = Renderer::with_antialias(&gpu, RendererOptions::with_size(w, h), aa).unwrap();
        if aa == Antialias::Msaa4 {
            println!("adapter: {}", r.adapter_summary());
        }
        for (name, (list, cam)) in &scenes {
            let want = image::open(golden.join(format!("{name}.png"))).unwrap().to_rgba8();
            let img = r.render(list, cam).unwrap();
            let s = similarity(&img, &want).unwrap();
            println!(
                "quality {aa:?} {name}: ssim {:.4}, edge ssim {:.4}, edge mae {:.2} ({} edge px)",
                s.ssim, s.edge_ssim, s.edge_mae, s.edge_pixels
            );
        }
    }
    let (w, h) = (1280, 720);
    let frames: Vec<(DrawList, Camera)> = (0..16).map(|i| demo::puma560(i as f64 * 0.1, w, h)).collect();
    let mut rs: Vec<Renderer> = METHODS.iter().map(|&aa| Renderer::with_antialias(&gpu, RendererOptions::default(), aa).unwrap()).collect();
    let mut ms = vec![Vec::new(); METHODS.len()];
    let mut cpu = vec![Vec::new(); METHODS.len()];
    for round in 0..=rounds {
        for ((r, m), c) in rs.iter_mut().zip(&mut ms).zip(&mut cpu) {
            let (t0, c0) = (Instant::now(), cpu_seconds());
            for (list, cam) in frames.iter().cycle().take(per) {
                r.render(list, cam).unwrap();
            }
            if round > 0 {
                m.push(t0.elapsed().as_secs_f64() * 1e3 / per as f64);
                c.push((cpu_seconds() - c0) * 1e3 / per as f64);
            }
        }
    }
    for ((aa, m), c) in METHODS.iter().zip(&mut ms).zip(&mut cpu) {
        m.sort_by(f64::total_cmp);
        c.sort_by(f64::total_cmp);
        println!(
            "time {aa:?} 1280x720: wall median {:.2} ms/frame [min {:.2}, max {:.2}], cpu median {:.1} [min {:.1}] over {rounds} rounds of {per}",
            m[m.len() / 2],
            m[0],
            m[m.len() - 1],
            c[c.len() / 2],
            c[0]
        );
    }
}
