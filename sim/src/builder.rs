//! §3.1 / §6.1 builder: any serial `mechanics::chain::Model` (revolute and
//! prismatic joints; standard DH, modified DH or URDF-style origin + axis
//! placements) → an engine-ready [`ArmSpec`].
//!
//! The analytic library accepts any symmetric PSD inertia (lumped rotor
//! inertias, massless links); the engine needs physically realisable bodies
//! (mass > 0, principal moments > 0, triangle inequality). [`realisable_model`]
//! raises what it must, **just enough**, and returns the list of
//! [`Adjustment`]s plus the adjusted `chain::Model`, so that the analytic side
//! of a model-vs-physics comparison uses the *same* parameters as the engine
//! (mechanics/data/puma560.md). In strict mode ([`BuildOptions::strict`]) it refuses
//! instead, naming the link and the reason.
//!
//! Joint geometry: every placement of `chain` is a screw about/along a line
//! fixed in both adjacent links, A_i(q) = A_i(0) · S(axis_i, q) with the axis
//! through `anchor_i` (in Σi). For standard DH the joint is z_{i−1} through
//! Σ_{i−1}'s origin; for modified DH and origin + axis it passes through Σi's
//! origin. Both are derived here from forward kinematics at q = 0 (joint
//! offsets included), so q = 0 of the engine is q = 0 of the model.

use std::fmt;

use mechanics::chain::{Inertial, JointKind as ChainJointKind, Model};
use mechanics::kinematics::fk_all;
use nalgebra::{Matrix3, Point3, SymmetricEigen, Unit, Vector3};

use crate::arm::{ArmSpec, HandSpec, JointKind, LinkSpec};
use crate::error::SimError;

/// Options of [`ArmSpec::from_model`] / [`realisable_model`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BuildOptions {
    /// Radius of the link capsules \[m\] (collision and drawing); 0 = no link colliders.
    pub link_radius: f64,
    /// Hand collider at Σe (read by the force sensor), if any.
    pub hand: Option<HandSpec>,
    /// Refuse (error) instead of adjusting an unrealisable link.
    pub strict: bool,
    /// Mass given to a massless link \[kg\].
    pub min_mass: f64,
    /// Smallest principal moment allowed, as a fraction of the link's largest
    /// principal moment (e.g. the long-axis moment of a planar rod).
    pub min_inertia_ratio: f64,
    /// Smallest principal moment allowed, absolute [kg·m²] (for links whose
    /// inertia is all zero).
    pub min_inertia: f64,
    /// Enforce the model's finite position limits in the engine (joint-limit
    /// constraints; e.g. URDF `<limit lower upper>`).
    pub joint_limits: bool,
    /// Apply the model's viscous friction (URDF `<dynamics damping>`) as
    /// engine joint damping τ = −b q̇.
    pub joint_damping: bool,
    /// Apply the model's Coulomb friction (URDF `<dynamics friction>`, MJCF
    /// `frictionloss`) as an engine joint friction motor
    /// ([`crate::arm::LinkSpec::friction`]).
    pub joint_friction: bool,
    /// Contacts between non-adjacent links of the arm (link i with link
    /// j ≥ i + 2, the hand collider included as part of link n); adjacent
    /// links never collide ([`ArmSpec::self_collision`]).
    pub self_collision: bool,
}

impl Default for BuildOptions {
    /// Capsules of 2 cm radius, no hand collider, adjust (not strict),
    /// min mass 1e-3 kg, min principal moment max(1e-3 · largest, 1e-7 kg·m²),
    /// no engine joint limits, damping or self-collision (the model-vs-physics
    /// residuals of the catalog compare against the frictionless,
    /// unconstrained model).
    fn default() -> Self {
        BuildOptions {
            link_radius: 0.02,
            hand: None,
            strict: false,
            min_mass: 1e-3,
            min_inertia_ratio: 1e-3,
            min_inertia: 1e-7,
            joint_limits: false,
            joint_damping: false,
            joint_friction: false,
            self_collision: false,
        }
    }
}

/// Which inertial parameter an [`Adjustment`] changed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AdjustedField {
    /// The link mass \[kg\].
    Mass,
    /// A principal moment of the inertia tensor about the COM [kg·m²].
    PrincipalMoment,
}

/// One change [`realisable_model`] made to make a link a physical rigid body.
#[derive(Debug, Clone, PartialEq)]
pub struct Adjustment {
    /// Link (= joint) index, 1-based as in the textbook.
    pub link: usize,
    /// What changed.
    pub field: AdjustedField,
    /// Principal axis (unit, Σi) of the moment changed; `None` for the mass.
    pub axis: Option<Vector3<f64>>,
    /// Value before [kg or kg·m²].
    pub before: f64,
    /// Value after [kg or kg·m²].
    pub after: f64,
    /// Why.
    pub reason: &'static str,
}

impl fmt::Display for Adjustment {
    /// One line, e.g. `link 3: principal moment about (0, 0, 1) 1.25e-2 → 2.00e-2 kg·m² (triangle inequality)`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match (self.field, self.axis) {
            (AdjustedField::Mass, _) => {
                write!(f, "link {}: mass {:.3e} → {:.3e} kg ({})", self.link, self.before, self.after, self.reason)
            }
            (AdjustedField::PrincipalMoment, a) => {
                let a = a.unwrap_or_else(Vector3::zeros);
                write!(
                    f,
                    "link {}: principal moment about ({:.3}, {:.3}, {:.3}) {:.3e} → {:.3e} kg·m² ({})",
                    self.link, a.x, a.y, a.z, self.before, self.after, self.reason
                )
            }
        }
    }
}

/// The result of [`ArmSpec::from_model`]: the engine description, the model
/// the engine actually represents (use it on the analytic side) and what was
/// changed to get there.
#[derive(Debug, Clone)]
pub struct BuiltArm {
    /// Engine-neutral arm description for [`crate::ArmWorld::new`].
    pub spec: ArmSpec,
    /// The (possibly adjusted) analytic model, identical in every parameter
    /// to what the engine simulates.
    pub model: Model,
    /// Every change made (empty when the model was realisable as given).
    pub adjustments: Vec<Adjustment>,
}

/// Makes every link of `model` a physically realisable rigid body, changing
/// as little as possible: a massless link gets [`BuildOptions::min_mass`];
/// principal moments below max(ratio · largest, min) are raised to it; then,
/// if the triangle inequality I₀ + I₁ ≥ I₂ (sorted) fails, the smallest moment
/// is raised to I₂ − I₁ (or both small ones to I₂/2 if that is not enough).
/// Principal axes and the COM are kept. Returns the adjusted model (same
/// name, joints, base, tool, gravity) and the list of changes; in strict mode
/// the first needed change is an error ([`SimError::UnrealisableBody`]).
pub fn realisable_model(model: &Model, opts: &BuildOptions) -> Result<(Model, Vec<Adjustment>), SimError> {
    let mut adjustments = Vec::new();
    let mut joints = Vec::with_capacity(model.dof());
    for (k, j) in model.joints().iter().enumerate() {
        let link = k + 1;
        let before = adjustments.len();
        let inertial = realise(link, &j.inertial, opts, &mut adjustments);
        if opts.strict && adjustments.len() > before {
            let a = &adjustments[before];
            return Err(SimError::UnrealisableBody {
                link,
                reason: format!(
                    "joint '{}': needs {} — refused in strict mode (the engine needs mass > 0, principal moments > 0 and the triangle inequality)",
                    j.name,
                    a.to_string().trim_start_matches(&format!("link {link}: "))
                ),
            });
        }
        joints.push(j.clone().with_inertial(inertial));
    }
    // Same name, base, tool, gravity, named frames, locked joints and base geometry.
    let adjusted = model.to_builder().with_joints(joints).build().map_err(|e| SimError::Model { what: "adjusted model", reason: e.to_string() })?;
    Ok((adjusted, adjustments))
}

fn realise(link: usize, m: &Inertial, opts: &BuildOptions, out: &mut Vec<Adjustment>) -> Inertial {
    let mut mass = m.mass;
    if mass <= 0.0 {
        out.push(Adjustment {
            link,
            field: AdjustedField::Mass,
            axis: None,
            before: mass,
            after: opts.min_mass,
            reason: "the engine needs a mass > 0",
        });
        mass = opts.min_mass;
    }
    let sym = 0.5 * (m.inertia + m.inertia.transpose());
    let eig = SymmetricEigen::new(sym);
    let mut order = [0usize, 1, 2];
    order.sort_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]));
    let mut e: [f64; 3] = [eig.eigenvalues[order[0]], eig.eigenvalues[order[1]], eig.eigenvalues[order[2]]];
    let orig = e;
    let floor = (opts.min_inertia_ratio * e[2]).max(opts.min_inertia);
    let mut why = ["", "", ""];
    for (k, v) in e.iter_mut().enumerate() {
        if *v < floor {
            *v = floor;
            why[k] = "principal moments must be > 0 in the engine (zero means infinite inertia there)";
        }
    }
    if e[0] + e[1] < e[2] {
        let need = e[2] - e[1];
        if need <= e[1] {
            e[0] = need;
        } else {
            e[0] = e[2] / 2.0;
            e[1] = e[2] / 2.0;
            why[1] = "triangle inequality I_a + I_b ≥ I_c of a rigid body";
        }
        why[0] = "triangle inequality I_a + I_b ≥ I_c of a rigid body";
    }
    let mut changed = false;
    for k in 0..3 {
        if e[k] != orig[k] {
            changed = true;
            out.push(Adjustment {
                link,
                field: AdjustedField::PrincipalMoment,
                axis: Some(eig.eigenvectors.column(order[k]).into_owned()),
                before: orig[k],
                after: e[k],
                reason: why[k],
            });
        }
    }
    let inertia = if changed {
        let mut d = Matrix3::zeros();
        for k in 0..3 {
            let v = eig.eigenvectors.column(order[k]);
            d += v * v.transpose() * e[k];
        }
        0.5 * (d + d.transpose())
    } else {
        m.inertia
    };
    Inertial { mass, com: m.com, inertia }
}

impl ArmSpec {
    /// §3.1 the engine description of any serial chain model: link frames at
    /// q = 0, joint axes and anchors, inertial parameters (made realisable by
    /// [`realisable_model`], or refused in strict mode), gravity, base and
    /// tool, capsules of `opts.link_radius` along each link (from joint i's
    /// axis point to joint i+1's, or to the hand for link n; a ball where the
    /// two coincide) and the optional hand collider.
    ///
    /// Returns the spec together with the adjusted model to use on the
    /// analytic side and the list of adjustments (log them).
    pub fn from_model(model: &Model, opts: &BuildOptions) -> Result<BuiltArm, SimError> {
        if !(opts.link_radius.is_finite() && opts.link_radius >= 0.0) {
            return Err(SimError::InvalidOption { name: "link_radius", value: opts.link_radius, rule: "must be ≥ 0" });
        }
        let (adjusted, adjustments) = realisable_model(model, opts)?;
        let n = adjusted.dof();
        let mut data = adjusted.create_data();
        let q0 = vec![0.0; n];
        fk_all(&adjusted, &mut data, &q0).map_err(|e| SimError::Model { what: "forward kinematics", reason: e.to_string() })?;
        let iso = |t: &mechanics::transforms::Transform| t.to_isometry();
        let base = iso(&data.frames[0]);
        let hand_world = iso(&data.hand);
        let mut links = Vec::with_capacity(n);
        for i in 0..n {
            let j = &adjusted.joints()[i];
            let parent = iso(&data.frames[i]);
            let frame = iso(&data.frames[i + 1]);
            let inv = frame.inverse();
            let axis = Unit::new_normalize(inv.rotation * data.joint_axes[i]);
            let anchor = inv * Point3::from(data.joint_points[i]);
            // The capsule runs from this joint's axis point to the next joint's
            // (both fixed in Σi), or to the hand for the last link.
            let end_world = if i + 1 < n { Point3::from(data.joint_points[i + 1]) } else { Point3::from(hand_world.translation.vector) };
            let end = inv * end_world;
            let start = if j.kind == ChainJointKind::Prismatic { Point3::origin() } else { anchor };
            links.push(LinkSpec {
                joint: match j.kind {
                    ChainJointKind::Revolute => JointKind::Revolute,
                    ChainJointKind::Prismatic => JointKind::Prismatic,
                },
                placement: parent.inverse() * frame,
                axis,
                anchor,
                mass: j.inertial.mass,
                com: j.inertial.com,
                inertia: j.inertial.inertia,
                capsule: (start, end, opts.link_radius),
                geometry: j.geometry.clone(),
                limits: (opts.joint_limits && j.limits.lower.is_finite() && j.limits.upper.is_finite())
                    .then_some((j.limits.lower, j.limits.upper)),
                damping: if opts.joint_damping { j.friction.viscous } else { 0.0 },
                friction: if opts.joint_friction { j.friction.coulomb } else { 0.0 },
            });
        }
        let tool = iso(adjusted.tool());
        let spec = ArmSpec {
            gravity: base.rotation.inverse() * *adjusted.gravity(),
            base,
            links,
            tool,
            hand: opts.hand,
            self_collision: opts.self_collision,
        };
        for (i, l) in spec.links.iter().enumerate() {
            crate::arm::check_realisable(i + 1, l)?;
        }
        Ok(BuiltArm { spec, model: adjusted, adjustments })
    }
}
