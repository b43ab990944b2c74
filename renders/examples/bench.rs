//! Renders a demo arm scene (solid + ghost + trail) at 1280×720 and reports the
//! time per frame (render + read-back) and per PNG save.
//!
//! `cargo run -p renders --release --example bench -- [out_dir]`

use renders::*;
use std::time::Instant;

fn arm(list: &mut DrawList, q: [f64; 3], mat: Material, joint: Material) -> Point3<f64> {
    let lens = [0.5, 0.4, 0.3];
    let mut p = Point3::origin();
    let mut th = 0.0;
    for i in 0..3 {
        th += q[i];
        let n = p + Vector3::new(th.cos(), th.sin(), 0.0) * lens[i];
        list.capsule(p, n, 0.035, mat);
        list.cylinder(p - Vector3::z() * 0.05, p + Vector3::z() * 0.05, 0.055, joint);
        p = n;
    }
    p
}

fn scene(t: f64) -> DrawList {
    let mut list = DrawList::new();
    list.cuboid(Isometry3::translation(0.0, -0.1, 0.0), Vector3::new(0.15, 0.1, 0.1), Material::solid(Color::LIGHT_GREY));
    let q = [0.6 + 0.3 * t.sin(), -0.8 + 0.2 * t.cos(), 0.5];
    list.triad(&Isometry3::identity(), 0.2, 0.006, Style::Solid);
    list.arrow(Point3::new(0.9, 0.6, 0.0), Point3::new(0.9, 0.3, 0.0), 0.008, Material::solid(Color::BLACK));
    arm(&mut list, q, Material::solid(Color::rgb8(0x1f, 0x77, 0xb4)), Material::solid(Color::DARK_GREY));
    arm(&mut list, [q[0] + 0.05, q[1] - 0.05, q[2]], Material::ghost(Color::ORANGE), Material::ghost(Color::ORANGE));
    for k in 0..60 {
        let s = t - k as f64 * 0.05;
        let qq = [0.6 + 0.3 * s.sin(), -0.8 + 0.2 * s.cos(), 0.5];
        let mut tmp = DrawList::new();
        let e = arm(&mut tmp, qq, Material::solid(Color::RED), Material::solid(Color::RED));
        list.sphere(e, 0.008, Material::solid(Color::rgb(0.8, 0.2, 0.2)));
    }
    list
}

fn main() -> Result<(), RenderError> {
    let out = std::path::PathBuf::from(std::env::args().nth(1).unwrap_or_else(|| "/tmp".into()));
    let mut r = Renderer::new(RendererOptions::default())?;
    println!("adapter: {}", r.adapter_summary());
    let cams = [
        ("planar", Camera::planar_xy(Point3::new(0.4, 0.3, 0.0), 0.75)),
        ("persp", Camera::perspective_z_up(Point3::new(1.2, -1.8, 1.3), Point3::new(0.4, 0.3, 0.0), 0.7)),
    ];
    for (name, cam) in &cams {
        let t0 = Instant::now();
        let img = r.render(&scene(0.0), cam)?;
        let first = t0.elapsed();
        let n = 20;
        let t0 = Instant::now();
        for i in 0..n {
            let _ = r.render(&scene(i as f64 * 0.1), cam)?;
        }
        let per = t0.elapsed().as_secs_f64() * 1e3 / n as f64;
        let t0 = Instant::now();
        let path = out.join(format!("renders_bench_{name}.png"));
        save_png_atomic(&img, &path)?;
        let png = t0.elapsed().as_secs_f64() * 1e3;
        println!(
            "{name}: {} triangles, first frame {:.1} ms, then {per:.1} ms/frame (render+readback), PNG {png:.1} ms -> {}",
            r.last_triangle_count(),
            first.as_secs_f64() * 1e3,
            path.display()
        );
    }
    Ok(())
}
