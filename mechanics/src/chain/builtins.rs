//! §3 reference mechanisms of SPEC as chain [`Model`]s: `one_link`,
//! `planar_pp`, `planar_rp`, `planar_rr`, `spatial_rrr`, `planar_rrr`,
//! `puma560` (mechanics/data/puma560.md) and `panda` (mechanics/data/panda.md).
//!
//! Planar arms move in the x–y plane with joint axes along +z and gravity
//! (0, −g, 0) (vertical plane, SPEC conventions); spatial arms have z up and
//! gravity (0, 0, −g). Planar links are described by [`LinkParams`].
//!
//! Numbers of the Puma 560 and Panda tables are copied verbatim from the
//! shared tables (hence `clippy::approx_constant` is allowed here).
#![allow(clippy::approx_constant)]

use std::f64::consts::FRAC_PI_2;

use nalgebra::{Matrix3, Matrix4, Vector3};

use super::joint::{Inertial, Joint, Placement};
use super::model::Model;
use crate::arms::PlanarRr;
use crate::conventions::STANDARD_GRAVITY;
use crate::error::ModelError;
use crate::transforms::Transform;

/// Names accepted by [`by_name`].
pub const BUILTIN_NAMES: &[&str] =
    &["one_link", "planar_pp", "planar_rp", "planar_rr", "spatial_rrr", "planar_rrr", "puma560", "panda"];

/// A builtin model by its SPEC name with default parameters; `None` for an unknown name.
pub fn by_name(name: &str) -> Option<Model> {
    Some(match name {
        "one_link" => one_link(),
        "planar_pp" => planar_pp(),
        "planar_rp" => planar_rp(),
        "planar_rr" => planar_rr(),
        "spatial_rrr" => spatial_rrr(),
        "planar_rrr" => planar_rrr(),
        "puma560" => puma560(),
        "panda" => panda(),
        _ => return None,
    })
}

/// One planar link: length L \[m\], mass m \[kg\], COM at lg from its joint along
/// the link \[m\], moment of inertia I about the COM around z [kg·m²].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkParams {
    /// Length L \[m\].
    pub length: f64,
    /// Mass m \[kg\].
    pub mass: f64,
    /// COM distance from the joint along the link \[m\].
    pub lg: f64,
    /// Moment of inertia about the COM around z [kg·m²].
    pub inertia: f64,
}

impl LinkParams {
    /// §6.1 uniform rod: lg = L/2, I = m L²/12.
    pub fn rod(length: f64, mass: f64) -> Self {
        LinkParams { length, mass, lg: length / 2.0, inertia: mass * length * length / 12.0 }
    }

    /// Inertial in a frame whose x axis runs along the link and whose origin is
    /// `origin_along` \[m\] from the joint (a rod: I about y and z).
    fn inertial(&self, origin_along: f64) -> Inertial {
        Inertial::diagonal(self.mass, Vector3::new(self.lg - origin_along, 0.0, 0.0), 0.0, self.inertia, self.inertia)
    }
}

fn planar_gravity() -> Vector3<f64> {
    Vector3::new(0.0, -STANDARD_GRAVITY, 0.0)
}

/// A planar chain of revolute joints about z in standard DH (a_i = L_i,
/// α = d = 0): Σi sits at the tip of link i with x along it; hand = Σn.
pub fn planar_revolute_chain(name: &str, links: &[LinkParams], gravity: Vector3<f64>) -> Result<Model, ModelError> {
    let mut b = Model::builder(name).gravity(gravity);
    for (i, l) in links.iter().enumerate() {
        crate::error::positive(&format!("L{}", i + 1), l.length)?;
        b = b.joint(
            Joint::revolute(format!("q{}", i + 1), Placement::standard_dh(l.length, 0.0, 0.0, 0.0))
                .with_inertial(l.inertial(l.length)),
        );
    }
    b.build()
}

/// §1 `one_link`: one revolute joint about z, link along x (θ from the
/// horizontal), vertical plane. Default: uniform rod L = 0.5 m, m = 1 kg.
pub fn one_link() -> Model {
    one_link_with(LinkParams::rod(0.5, 1.0), planar_gravity()).expect("valid builtin")
}

/// `one_link` with given link parameters and gravity [m/s²].
pub fn one_link_with(link: LinkParams, gravity: Vector3<f64>) -> Result<Model, ModelError> {
    planar_revolute_chain("one_link", &[link], gravity)
}

/// §3.2 `planar_pp`: joint 1 slides along x (carries both links), joint 2 along
/// y (carries link 2); hand x = q1, y = q2. Default m1 = 2 kg, m2 = 1 kg.
pub fn planar_pp() -> Model {
    planar_pp_with(2.0, 1.0, planar_gravity()).expect("valid builtin")
}

/// `planar_pp` with masses m1, m2 \[kg\] and gravity [m/s²]; link COMs at the joint frames.
pub fn planar_pp_with(m1: f64, m2: f64, gravity: Vector3<f64>) -> Result<Model, ModelError> {
    let cube = |m: f64| Inertial::diagonal(m, Vector3::zeros(), m * 0.01, m * 0.01, m * 0.01);
    Model::builder("planar_pp")
        .gravity(gravity)
        .joint(Joint::prismatic("q1", Placement::origin_axis(Transform::identity(), Vector3::x())).with_inertial(cube(m1)))
        .joint(Joint::prismatic("q2", Placement::origin_axis(Transform::identity(), Vector3::y())).with_inertial(cube(m2)))
        .build()
}

/// §3.2 `planar_rp`: joint 1 revolute about z, joint 2 prismatic along link 1;
/// q2 = r is the distance from joint 1's axis to Σ2 (= link 2's COM and the
/// hand): x = q2 cos q1, y = q2 sin q1. Default link 1 rod L = 0.4 m, m = 2 kg;
/// link 2 m = 1 kg, I2 = 0.01 kg·m².
pub fn planar_rp() -> Model {
    planar_rp_with(LinkParams::rod(0.4, 2.0), 1.0, 0.01, planar_gravity()).expect("valid builtin")
}

/// `planar_rp` with link 1 parameters, link 2 mass m2 \[kg\] and inertia I2 about its COM [kg·m²].
pub fn planar_rp_with(link1: LinkParams, m2: f64, i2: f64, gravity: Vector3<f64>) -> Result<Model, ModelError> {
    Model::builder("planar_rp")
        .gravity(gravity)
        .joint(
            Joint::revolute("q1", Placement::origin_axis(Transform::identity(), Vector3::z())).with_inertial(link1.inertial(0.0)),
        )
        .joint(
            Joint::prismatic("q2", Placement::origin_axis(Transform::identity(), Vector3::x()))
                .with_inertial(Inertial::diagonal(m2, Vector3::zeros(), 0.0, i2, i2)),
        )
        .build()
}

/// §3.2 `planar_rr` with the default [`PlanarRr`] parameters (same arm as
/// `arms::PlanarRr::default()`).
pub fn planar_rr() -> Model {
    planar_rr_from(&PlanarRr::default())
}

/// The chain model of a [`PlanarRr`] arm (gravity (0, −g, 0)).
pub fn planar_rr_from(arm: &PlanarRr) -> Model {
    let links = [
        LinkParams { length: arm.l1, mass: arm.m1, lg: arm.lg1, inertia: arm.i1 },
        LinkParams { length: arm.l2, mass: arm.m2, lg: arm.lg2, inertia: arm.i2 },
    ];
    planar_revolute_chain("planar_rr", &links, Vector3::new(0.0, -arm.gravity, 0.0)).expect("PlanarRr is validated")
}

/// §8 `planar_rrr` (redundant on a 2-D task): rods 0.4, 0.3, 0.2 m of 2, 1.5, 1 kg.
pub fn planar_rrr() -> Model {
    let links = [LinkParams::rod(0.4, 2.0), LinkParams::rod(0.3, 1.5), LinkParams::rod(0.2, 1.0)];
    planar_revolute_chain("planar_rrr", &links, planar_gravity()).expect("valid builtin")
}

/// §3.2 `spatial_rrr` lengths: L1 base height \[m\], L2, L3 arm links \[m\].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpatialRrrParams {
    /// Height of joints 2 above the base \[m\].
    pub l1: f64,
    /// Link 2 length \[m\].
    pub l2: f64,
    /// Link 3 length \[m\].
    pub l3: f64,
}

impl Default for SpatialRrrParams {
    /// L1 = 0.4 m, L2 = 0.3 m, L3 = 0.25 m.
    fn default() -> Self {
        SpatialRrrParams { l1: 0.4, l2: 0.3, l3: 0.25 }
    }
}

/// §3.2 `spatial_rrr`: q1 about z, q2 and q3 about horizontal axes;
/// x = c1(L2c2 + L3c23), y = s1(L2c2 + L3c23), z = L1 + L2s2 + L3s23.
/// Standard DH rows (a, α, d) = (0, π/2, L1), (L2, 0, 0), (L3, 0, 0); links
/// uniform rods (link 1 a 3 kg column, links 2, 3 of 2 and 1 kg).
pub fn spatial_rrr() -> Model {
    spatial_rrr_with(SpatialRrrParams::default()).expect("valid builtin")
}

/// `spatial_rrr` with given lengths \[m\].
pub fn spatial_rrr_with(p: SpatialRrrParams) -> Result<Model, ModelError> {
    crate::error::positive("L1", p.l1)?;
    crate::error::positive("L2", p.l2)?;
    crate::error::positive("L3", p.l3)?;
    let l2 = LinkParams::rod(p.l2, 2.0);
    let l3 = LinkParams::rod(p.l3, 1.0);
    // Link 1 (the column) in Σ1 (y1 = world z): COM half-way down the column.
    let column = Inertial::diagonal(3.0, Vector3::new(0.0, -p.l1 / 2.0, 0.0), 0.01, 0.005, 0.01);
    Model::builder("spatial_rrr")
        .joint(Joint::revolute("q1", Placement::standard_dh(0.0, FRAC_PI_2, p.l1, 0.0)).with_inertial(column))
        .joint(Joint::revolute("q2", Placement::standard_dh(p.l2, 0.0, 0.0, 0.0)).with_inertial(l2.inertial(p.l2)))
        .joint(Joint::revolute("q3", Placement::standard_dh(p.l3, 0.0, 0.0, 0.0)).with_inertial(l3.inertial(p.l3)))
        .build()
}

/// Puma 560 standard DH rows (d, a, α) [m, m, rad] from mechanics/data/puma560.md.
pub const PUMA560_DH: [(f64, f64, f64); 6] = [
    (0.6718299999999999, 0.0, 1.5707963267948966),
    (0.0, 0.4318, 0.0),
    (0.15005, 0.0203, -1.5707963267948966),
    (0.4318, 0.0, 1.5707963267948966),
    (0.0, 0.0, -1.5707963267948966),
    (0.0, 0.0, 0.0),
];

/// Puma 560 joint limits \[rad\] from mechanics/data/puma560.md.
pub const PUMA560_LIMITS: [(f64, f64); 6] = [
    (-2.792526803190927, 2.792526803190927),
    (-0.7853981633974483, 3.9269908169872414),
    (-3.9269908169872414, 0.7853981633974483),
    (-1.9198621771937625, 2.9670597283903604),
    (-1.7453292519943295, 1.7453292519943295),
    (-4.642575810304916, 4.642575810304916),
];

/// §3 `puma560`: exactly mechanics/data/puma560.md (standard DH, base and tool
/// identity, gravity (0, 0, −9.81), rigid-body parameters; link 1 massless with
/// Iyy = 0.35 kg·m², link 3 outside the triangle inequality — both as given).
pub fn puma560() -> Model {
    // (m, r, Ixx, Iyy, Izz) per link, link frame i.
    let inertial: [(f64, [f64; 3], [f64; 3]); 6] = [
        (0.0, [0.0, 0.0, 0.0], [0.0, 0.35, 0.0]),
        (17.4, [-0.3638, 0.006, 0.2275], [0.13, 0.524, 0.539]),
        (4.8, [-0.0203, -0.0141, 0.07], [0.066, 0.086, 0.0125]),
        (0.82, [0.0, 0.019, 0.0], [0.0018, 0.0013, 0.0018]),
        (0.34, [0.0, 0.0, 0.0], [0.0003, 0.0004, 0.0003]),
        (0.09, [0.0, 0.0, 0.032], [0.00015, 0.00015, 4e-05]),
    ];
    let mut b = Model::builder("puma560");
    for i in 0..6 {
        let (d, a, alpha) = PUMA560_DH[i];
        let (lo, hi) = PUMA560_LIMITS[i];
        let (m, r, ii) = inertial[i];
        b = b.joint(
            Joint::revolute(format!("q{}", i + 1), Placement::standard_dh(a, alpha, d, 0.0))
                .with_position_limits(lo, hi)
                .with_inertial(Inertial::diagonal(m, Vector3::from(r), ii[0], ii[1], ii[2])),
        );
    }
    b.build().expect("valid builtin")
}

/// Puma 560 named configuration qn = (0, π/4, −π, 0, π/4, 0) \[rad\].
pub const PUMA560_QN: [f64; 6] = [0.0, std::f64::consts::FRAC_PI_4, -std::f64::consts::PI, 0.0, std::f64::consts::FRAC_PI_4, 0.0];

/// Panda modified DH rows (a_{i−1}, α_{i−1}, d_i) [m, rad, m] from mechanics/data/panda.md.
pub const PANDA_MDH: [(f64, f64, f64); 7] = [
    (0.0, 0.0, 0.333),
    (0.0, -1.5707963267948966, 0.0),
    (0.0, 1.5707963267948966, 0.316),
    (0.0825, 1.5707963267948966, 0.0),
    (-0.0825, -1.5707963267948966, 0.384),
    (0.0, 1.5707963267948966, 0.0),
    (0.088, 1.5707963267948966, 0.107),
];

/// Panda joint limits \[rad\] from mechanics/data/panda.md.
pub const PANDA_LIMITS: [(f64, f64); 7] = [
    (-2.8973, 2.8973),
    (-1.7628, 1.7628),
    (-2.8973, 2.8973),
    (-3.0718, -0.0698),
    (-2.8973, 2.8973),
    (-0.0175, 3.7525),
    (-2.8973, 2.8973),
];

/// Panda named configuration qr = (0, −0.3, 0, −2.2, 0, 2.0, π/4) \[rad\].
pub const PANDA_QR: [f64; 7] = [0.0, -0.3, 0.0, -2.2, 0.0, 2.0, std::f64::consts::FRAC_PI_4];

/// §8 `panda` (the 7-DOF reference arm): exactly mechanics/data/panda.md (modified DH,
/// base identity, flange→hand tool transform, gravity (0, 0, −9.81)).
pub fn panda() -> Model {
    let inertial: [(f64, [f64; 3], [[f64; 3]; 3]); 7] = [
        (4.970684, [0.003875, 0.002081, 0.0], [[0.70337, -0.000139, 0.006772], [-0.000139, 0.70661, 0.019169], [0.006772, 0.019169, 0.009117]]),
        (0.646926, [-0.003141, -0.02872, 0.003495], [[0.007962, -0.003925, 0.010254], [-0.003925, 0.02811, 0.000704], [0.010254, 0.000704, 0.025995]]),
        (3.228604, [0.027518, 0.039252, -0.066502], [[0.037242, -0.004761, -0.011396], [-0.004761, 0.036155, -0.012805], [-0.011396, -0.012805, 0.01083]]),
        (3.587895, [-0.05317, 0.104419, 0.027454], [[0.025853, 0.007796, -0.001332], [0.007796, 0.019552, 0.008641], [-0.001332, 0.008641, 0.028323]]),
        (1.225946, [-0.011953, 0.041065, -0.038437], [[0.035549, -0.002117, -0.004037], [-0.002117, 0.029474, 0.000229], [-0.004037, 0.000229, 0.008627]]),
        (1.666555, [0.060149, -0.014117, -0.010517], [[0.001964, 0.000109, -0.001158], [0.000109, 0.004354, 0.000341], [-0.001158, 0.000341, 0.005433]]),
        (0.735522, [0.010517, -0.004252, -0.045403], [[0.012516, -0.000428, -0.001196], [-0.000428, 0.010027, -0.000741], [-0.001196, -0.000741, 0.004815]]),
    ];
    let tool = Matrix4::new(
        0.7071067811865476, 0.7071067811865475, 0.0, 0.0,
        -0.7071067811865475, 0.7071067811865476, 0.0, 0.0,
        0.0, 0.0, 1.0, 0.10300000000000001,
        0.0, 0.0, 0.0, 1.0,
    );
    let mut b = Model::builder("panda").tool(Transform::from_homogeneous(&tool));
    for i in 0..7 {
        let (a, alpha, d) = PANDA_MDH[i];
        let (lo, hi) = PANDA_LIMITS[i];
        let (m, r, ii) = inertial[i];
        let inertia = Matrix3::from_fn(|row, col| ii[row][col]);
        b = b.joint(
            Joint::revolute(format!("q{}", i + 1), Placement::modified_dh(a, alpha, d, 0.0))
                .with_position_limits(lo, hi)
                .with_inertial(Inertial::new(m, Vector3::from(r), inertia)),
        );
    }
    b.build().expect("valid builtin")
}
