//! Writes the demo scenes (and their triangle counts) to a directory for a
//! visual check: `cargo run -p renders --release --example gallery -- out/`.

use renders::*;

fn main() -> Result<(), RenderError> {
    let out = std::path::PathBuf::from(std::env::args().nth(1).unwrap_or_else(|| "/tmp".into()));
    let mut r = Renderer::new(RendererOptions::default())?;
    let (list, cam) = demo::rr_arm(1280, 720);
    save_png_atomic(&r.render(&list, &cam)?, &out.join("rr_arm.png"))?;
    println!("rr_arm: {} triangles", r.last_triangle_count());
    let (list, cam) = demo::puma560(1.0, 1280, 720);
    save_png_atomic(&r.render(&list, &cam)?, &out.join("puma560.png"))?;
    println!("puma560: {} triangles", r.last_triangle_count());
    Ok(())
}
