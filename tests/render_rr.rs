//! Frames show the physics where the analytic model says it is: the projected
//! FK hand point lies within 3 px of the end of the rendered hand capsule, for
//! two poses; and a frame is not blank.

use mechanics::arms::PlanarRr;
use nalgebra::{Point3, Vector2};
use renders::{Camera, Renderer, RendererOptions};

const W: u32 = 640;
const H: u32 = 480;

/// Pixels of link 2 (orange: red well above blue).
fn is_link2(p: &renders::image::Rgba<u8>) -> bool {
    let [r, g, b, _] = p.0;
    r as i32 - b as i32 > 80 && r > g
}

fn check_pose(renderer: &mut Renderer, arm: &PlanarRr, q: [f64; 2]) {
    let radius = 0.025;
    let f = arm.frames(&q);
    let list = scenes::draw::planar_arm(&[f.link1, f.link2], None, &[arm.l1, arm.l2], radius);
    let camera = Camera::planar_xy(Point3::origin(), 1.15 * (arm.l1 + arm.l2));
    let img = renderer.render(&list, &camera).unwrap();
    let non_white = img.pixels().filter(|p| p.0[0] < 250 || p.0[1] < 250 || p.0[2] < 250).count();
    assert!(non_white > 1000, "frame nearly blank: {non_white} px");

    let hand = arm.hand_position(&q);
    let (hx, hy) = camera.project(&Point3::new(hand.x, hand.y, 0.0), W, H);
    let elbow = f.link2.translation.vector;
    let (ex, ey) = camera.project(&Point3::new(elbow.x, elbow.y, 0.0), W, H);
    let dir = Vector2::new(hx - ex, hy - ey).normalize();
    let px_per_m = H as f64 / (2.0 * 1.15 * (arm.l1 + arm.l2));
    let r_px = radius * px_per_m;
    // The capsule's far end along the link, and the lateral centre of its cap.
    let mut far = f64::MIN;
    let pixels: Vec<(f64, f64)> = img
        .enumerate_pixels()
        .filter(|(_, _, p)| is_link2(p))
        .map(|(x, y, _)| {
            let d = Vector2::new(x as f64 + 0.5 - ex, y as f64 + 0.5 - ey);
            (d.dot(&dir), d.x * -dir.y + d.y * dir.x)
        })
        .inspect(|(along, _)| far = far.max(*along))
        .collect();
    assert!(pixels.len() > 200, "link 2 not visible");
    let cap: Vec<f64> = pixels.iter().filter(|(a, _)| *a > far - r_px).map(|(_, l)| *l).collect();
    let lateral = cap.iter().sum::<f64>() / cap.len() as f64;
    let hand_along = Vector2::new(hx - ex, hy - ey).norm();
    let end_along = far - r_px;
    let err = ((end_along - hand_along).powi(2) + lateral.powi(2)).sqrt();
    eprintln!("q = {q:?}: hand at ({hx:.1}, {hy:.1}) px, capsule end off by {err:.2} px");
    assert!(err <= 3.0, "capsule end {err:.2} px from the FK hand point");
}

#[test]
fn rendered_hand_matches_forward_kinematics() {
    let mut renderer = Renderer::new(RendererOptions { width: W, height: H, msaa: 4, background: renders::Color::WHITE })
        .expect("a wgpu adapter (see README: mesa-vulkan-drivers or Mesa EGL)");
    let arm = PlanarRr::default();
    check_pose(&mut renderer, &arm, [0.4, 0.9]);
    check_pose(&mut renderer, &arm, [-2.0, -1.3]);
}
