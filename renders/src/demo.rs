//! Canonical demo scenes, used by the golden-image tests and the benchmarks
//! (and handy as examples of building a [`DrawList`]). World frame: Σ0 at
//! the robot base, +z up, metres.

use crate::camera::{Camera, View};
use crate::scene::{Color, DrawList, Material, Style};
use nalgebra::{Isometry3, Matrix4, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};

/// The planar RR arm (link lengths 1.0 and 0.8 m) at `q = (0.6, -0.9)` rad
/// as a solid, with its analytic model drawn as a ghost at `q + (0.08,
/// -0.1)`, triads Σ0 and Σe, labels and a title; orthographic top view
/// framed for a `width`×`height` image.
pub fn rr_arm(width: u32, height: u32) -> (DrawList, Camera) {
    let mut list = DrawList::new();
    let lens = [1.0, 0.8];
    let arm = |list: &mut DrawList, q: [f64; 2], mat: Material, joint: Material| {
        let mut p = Point3::origin();
        let mut th = 0.0;
        for i in 0..2 {
            th += q[i];
            let n = p + Vector3::new(th.cos(), th.sin(), 0.0) * lens[i];
            list.capsule(p, n, 0.05, mat);
            list.cylinder(p - Vector3::z() * 0.06, p + Vector3::z() * 0.06, 0.08, joint);
            p = n;
        }
        (p, th)
    };
    list.cuboid(Isometry3::translation(0.0, -0.15, 0.0), Vector3::new(0.2, 0.12, 0.1), Material::solid(Color::LIGHT_GREY));
    let q = [0.6, -0.9];
    let (e, th) = arm(&mut list, q, Material::solid(Color::palette(0)), Material::solid(Color::DARK_GREY));
    arm(&mut list, [q[0] + 0.08, q[1] - 0.1], Material::ghost(Color::palette(1)), Material::ghost(Color::palette(1)));
    list.triad(&Isometry3::translation(0.0, 0.0, 0.1), 0.3, 0.012, Style::Solid);
    let pe = Isometry3::from_parts(Translation3::from(e.coords + Vector3::z() * 0.1), UnitQuaternion::from_axis_angle(&Vector3::z_axis(), th));
    list.triad(&pe, 0.25, 0.01, Style::Solid);
    list.label_at(Point3::new(0.0, 0.0, 0.1), "Σ0", 18.0);
    list.label_at(e + Vector3::new(0.0, -0.12, 0.0), "Σe", 18.0);
    list.title("RR arm: physics (solid) vs model (ghost)", 20.0);
    list.time_stamp(1.25, 16.0);
    let cam = Camera::ortho_view(View::Top, &list.bounds(), width, height);
    (list, cam)
}

/// Standard DH parameters (d, a, α) of the Puma 560 (Corke's `p560`), m and rad.
pub const PUMA560_DH: [(f64, f64, f64); 6] = [
    (0.0, 0.0, std::f64::consts::FRAC_PI_2),
    (0.0, 0.4318, 0.0),
    (0.15005, 0.0203, -std::f64::consts::FRAC_PI_2),
    (0.4318, 0.0, std::f64::consts::FRAC_PI_2),
    (0.0, 0.0, -std::f64::consts::FRAC_PI_2),
    (0.0, 0.0, 0.0),
];

/// Height of the Puma's shoulder above the floor (pedestal), m.
pub const PUMA560_BASE_Z: f64 = 0.672;

/// Frames Σ0…Σ6 of the Puma 560 at joint angles `q` (rad), world frame (Σ0
/// on the pedestal top).
pub fn puma560_frames(q: &[f64; 6]) -> [Isometry3<f64>; 7] {
    let mut t = Matrix4::new_translation(&Vector3::new(0.0, 0.0, PUMA560_BASE_Z));
    let mut out = [Isometry3::identity(); 7];
    let iso = |m: &Matrix4<f64>| {
        let r = Rotation3::from_matrix_unchecked(m.fixed_view::<3, 3>(0, 0).into_owned());
        Isometry3::from_parts(Translation3::new(m[(0, 3)], m[(1, 3)], m[(2, 3)]), UnitQuaternion::from_rotation_matrix(&r))
    };
    out[0] = iso(&t);
    for i in 0..6 {
        let (d, a, al) = PUMA560_DH[i];
        let (st, ct) = q[i].sin_cos();
        let (sa, ca) = al.sin_cos();
        #[rustfmt::skip]
        let dh = Matrix4::new(
            ct, -st * ca, st * sa, a * ct,
            st, ct * ca, -ct * sa, a * st,
            0.0, sa, ca, d,
            0.0, 0.0, 0.0, 1.0,
        );
        t *= dh;
        out[i + 1] = iso(&t);
    }
    out
}

fn puma_body(list: &mut DrawList, q: &[f64; 6], link: Material, joint: Material) -> [Isometry3<f64>; 7] {
    let f = puma560_frames(q);
    let o = |i: usize| Point3::from(f[i].translation.vector);
    let z = |i: usize| f[i].rotation * Vector3::z();
    // Shoulder → elbow along the upper arm (offset by d3 along z1), elbow → wrist.
    let shoulder = o(1);
    let elbow_base = shoulder + z(1) * 0.0;
    let elbow = o(2);
    let off = z(2) * PUMA560_DH[2].0;
    list.cylinder(shoulder - z(1) * 0.12, shoulder + z(1) * 0.12, 0.1, joint);
    list.capsule(elbow_base + off, elbow + off, 0.06, link);
    list.cylinder(elbow - z(2) * 0.02 + off * 0.5, elbow + off * 1.25, 0.075, joint);
    let wrist = o(4);
    list.capsule(elbow + off, wrist, 0.045, link);
    list.sphere(wrist, 0.05, joint);
    let tool = o(6) + z(6) * 0.06;
    list.cylinder(wrist, tool, 0.025, link);
    f
}

/// A Puma 560 pose for the benchmark and golden tests, phase `t` (s) of a
/// slow joint-space motion: the robot on its pedestal over a grid floor,
/// its analytic model as a ghost, triads Σ0 and Σe, a force arrow at the
/// tool, the tool-tip trail of the last 3 s (600 points) (polyline) and labels; a
/// perspective iso view framed for `width`×`height`. At 1280×720 this is
/// about 7 k triangles (16 k before polylines were decimated to a tenth of a pixel).
pub fn puma560(t: f64, width: u32, height: u32) -> (DrawList, Camera) {
    let q_at = |s: f64| [0.4 * (0.5 * s).sin(), -0.6 + 0.3 * (0.7 * s).sin(), 0.3 + 0.2 * (0.9 * s).cos(), 0.5, 0.6 + 0.3 * s.sin(), 0.2];
    let q = q_at(t);
    let mut list = DrawList::new();
    list.cylinder(Point3::origin(), Point3::new(0.0, 0.0, PUMA560_BASE_Z - 0.1), 0.12, Material::solid(Color::LIGHT_GREY));
    let f = puma_body(&mut list, &q, Material::solid(Color::palette(0)), Material::solid(Color::DARK_GREY));
    let mut qg = q;
    qg[1] += 0.06;
    qg[2] -= 0.05;
    puma_body(&mut list, &qg, Material::ghost(Color::palette(1)), Material::ghost(Color::palette(1)));
    list.triad(&f[0], 0.3, 0.01, Style::Solid);
    let tip = |q: &[f64; 6]| {
        let f = puma560_frames(q);
        Point3::from(f[6].translation.vector) + f[6].rotation * Vector3::z() * 0.06
    };
    let e = tip(&q);
    let pe = Isometry3::from_parts(Translation3::from(e.coords), f[6].rotation);
    list.triad(&pe, 0.15, 0.007, Style::Solid);
    list.arrow(e + Vector3::new(0.0, 0.0, 0.3), e, 0.008, Material::solid(Color::palette(3)));
    let trail: Vec<Point3<f64>> = (0..600).map(|k| tip(&q_at(t - 3.0 * k as f64 / 599.0))).collect();
    list.polyline(trail, 0.006, Material::solid(Color::palette(2)));
    list.label_at(Point3::from(f[0].translation.vector), "Σ0", 18.0);
    list.label_at(e, "Σe", 18.0);
    list.label_at(e + Vector3::new(0.0, 0.0, 0.3), "F = 20 N", 16.0);
    list.title("Puma 560", 22.0);
    list.time_stamp(t, 16.0);
    // Frame the robot (not the floor) from the iso direction.
    let mut b = list.bounds();
    b.include(&Point3::new(0.0, 0.0, 0.0));
    let cam = Camera::perspective_view(View::Iso, &b, width, height, 0.6);
    list.floor_grid(&Isometry3::identity(), 0.8, 0.2, Color::rgb(0.93, 0.93, 0.93), Color::rgb(0.72, 0.72, 0.72));
    (list, cam)
}

/// [`puma560`] with the soft ground shadow on its floor (opacity 0.25).
pub fn puma560_with_shadow(t: f64, width: u32, height: u32) -> (DrawList, Camera) {
    let (mut list, cam) = puma560(t, width, height);
    // Lifted above the floor grid's lines (spacing / 80 = 2.5 mm high).
    list.ground_shadow(&Isometry3::identity(), 0.25, 0.2 / 80.0 * 1.5);
    (list, cam)
}
