//! Times render + read-back of the demo Puma 560 at 1280×720 in variants
//! (full, without floor, without labels, 1× MSAA) to see where time goes.
use renders::*;
use std::time::Instant;
fn time(r: &mut Renderer, l: &DrawList, c: &Camera) -> f64 {
    r.render(l, c).unwrap();
    let t0 = Instant::now();
    for _ in 0..15 { r.render(l, c).unwrap(); }
    t0.elapsed().as_secs_f64() * 1e3 / 15.0
}
fn main() {
    let (list, cam) = demo::puma560(1.0, 1280, 720);
    let mut r = Renderer::new(RendererOptions::default()).unwrap();
    println!("{}", r.adapter_summary());
    println!("full: {:.1} ms", time(&mut r, &list, &cam));
    let mut nofloor = list.clone();
    nofloor.items.retain(|it| !matches!(it.shape, Shape::Cuboid { .. }));
    println!("no floor: {:.1} ms", time(&mut r, &nofloor, &cam));
    let mut nolab = list.clone(); nolab.labels.clear();
    println!("no labels: {:.1} ms", time(&mut r, &nolab, &cam));
    println!("empty: {:.1} ms", time(&mut r, &DrawList::new(), &cam));
    let mut r1 = Renderer::new(RendererOptions { msaa: 1, ..Default::default() }).unwrap();
    println!("msaa1 full: {:.1} ms", time(&mut r1, &list, &cam));
}
