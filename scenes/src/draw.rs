//! What a frame shows, as a `renders` draw list: base block, link capsules and
//! joint discs of the physics body, and the analytic model as a ghost.

use nalgebra::{Isometry3, Point3, Vector3};
use renders::{Color, DrawItem, DrawList, Material, Shape, Style};

/// Colours of the physics body's links (link 1, link 2, …, cycling).
const LINK_COLORS: [Color; 3] = [
    Color { r: 0.16, g: 0.40, b: 0.72, a: 1.0 },
    Color { r: 0.90, g: 0.50, b: 0.12, a: 1.0 },
    Color { r: 0.20, g: 0.60, b: 0.35, a: 1.0 },
];
const JOINT_COLOR: Color = Color { r: 0.22, g: 0.22, b: 0.25, a: 1.0 };
const BASE_COLOR: Color = Color { r: 0.55, g: 0.55, b: 0.58, a: 1.0 };
/// The analytic model's ghost: translucent light grey with a darker rim.
pub const GHOST_COLOR: Color = Color { r: 0.62, g: 0.66, b: 0.72, a: 0.28 };

/// Colour of link `i` (0-based) of the physics body.
pub fn link_color(i: usize) -> Color {
    LINK_COLORS[i % LINK_COLORS.len()]
}

fn solid(color: Color) -> Material {
    Material { color, style: Style::Solid }
}

/// Draw list of a planar arm whose link frames are `links` (x along the link,
/// joint axis z) with lengths `lengths` and capsule radius `radius`, plus the
/// analytic model's link frames `ghost` drawn translucent over it.
pub fn planar_arm(links: &[Isometry3<f64>], ghost: Option<&[Isometry3<f64>]>, lengths: &[f64], radius: f64) -> DrawList {
    let mut list = DrawList::default();
    arm_bodies(&mut list, links, ghost, lengths, radius);
    list
}

/// A full frame: [`planar_arm`] plus the Σ0 and Σe triads (x red, y green,
/// z blue, towards the viewer), the scene title and the simulated time [s].
pub fn planar_arm_frame(
    links: &[Isometry3<f64>],
    ghost: &[Isometry3<f64>],
    lengths: &[f64],
    radius: f64,
    title: &str,
    time: f64,
) -> DrawList {
    let mut list = planar_arm(links, Some(ghost), lengths, radius);
    let triad = 3.0 * radius;
    let lift = Isometry3::translation(0.0, 0.0, 2.0 * radius);
    list.triad(&lift, 1.6 * triad, 0.12 * triad, Style::Solid);
    list.label_at(Point3::new(0.9 * triad, -1.4 * triad, 0.0), "Σ0", 16.0);
    if let (Some(last), Some(&l)) = (links.last(), lengths.last()) {
        let hand = lift * last * Isometry3::translation(l, 0.0, 0.0);
        list.triad(&hand, triad, 0.12 * triad, Style::Solid);
        let p = hand * Point3::new(0.4 * triad, 0.9 * triad, 0.0);
        list.label_at(p, "Σe", 16.0);
    }
    list.title(title, 20.0);
    list.time_stamp(time, 16.0);
    list.label(renders::Label {
        text: "solid: physics (rapier)   ghost: analytic model".into(),
        pos: renders::LabelPos::Relative { fx: 0.0, fy: 1.0, offset_px: (10.0, -10.0) },
        anchor: renders::Anchor::BottomLeft,
        size_px: 14.0,
        color: Color::DARK_GREY,
        background: None,
    });
    list
}

fn arm_bodies(list: &mut DrawList, links: &[Isometry3<f64>], ghost: Option<&[Isometry3<f64>]>, lengths: &[f64], radius: f64) {
    list.items.push(DrawItem {
        shape: Shape::Cuboid {
            pose: Isometry3::translation(0.0, 0.0, -3.0 * radius),
            half_extents: Vector3::new(2.4 * radius, 2.4 * radius, radius),
        },
        material: solid(BASE_COLOR),
    });
    let capsule = |pose: &Isometry3<f64>, l: f64| Shape::Capsule {
        a: pose * Point3::origin(),
        b: pose * Point3::new(l, 0.0, 0.0),
        radius,
    };
    for (i, (pose, &l)) in links.iter().zip(lengths).enumerate() {
        list.items.push(DrawItem { shape: capsule(pose, l), material: solid(link_color(i)) });
        let c = pose * Point3::origin();
        list.items.push(DrawItem {
            shape: Shape::Cylinder {
                a: c - Vector3::z() * 1.2 * radius,
                b: c + Vector3::z() * 1.2 * radius,
                radius: 0.6 * radius,
            },
            material: solid(JOINT_COLOR),
        });
    }
    if let Some(ghost) = ghost {
        for (pose, &l) in ghost.iter().zip(lengths) {
            let Shape::Capsule { a, b, .. } = capsule(pose, l) else { unreachable!() };
            let z = Vector3::z() * 2.0 * radius; // in front of the body, facing the camera
            list.items.push(DrawItem {
                shape: Shape::Capsule { a: a + z, b: b + z, radius: 1.15 * radius },
                material: Material { color: GHOST_COLOR, style: Style::Ghost },
            });
        }
    }
}
