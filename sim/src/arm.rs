//! A serial arm as a rapier reduced-coordinate multibody rooted on a fixed base.
//!
//! [`ArmSpec`] is the engine-neutral description (joint placements, axes,
//! inertial parameters, link capsules) built from a `mechanics` model;
//! [`ArmWorld`] is the rapier world holding it. Joint i connects link i−1
//! (the fixed base for i = 1) to link i; its coordinate q_i is 0 when link i's
//! frame equals `placement` in link i−1's frame.

use mechanics::arms::PlanarRr;
use mechanics::chain::{Geometry, LinkGeometry};
use nalgebra::{Isometry3, Matrix3, Point3, SymmetricEigen, Unit, UnitQuaternion, Vector3};
use rapier3d_f64::prelude::*;
use rapier3d_f64::utils::OrthonormalBasis;

use crate::convert::{mat_to_glam, pose_from_glam, pose_to_glam, vec_from_glam, vec_to_glam};
use crate::error::SimError;

/// Kind of a one-DOF joint.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    /// Rotation about the axis; q in rad, actuation a torque [N·m].
    Revolute,
    /// Translation along the axis; q in m, actuation a force \[N\].
    Prismatic,
}

/// One link of a serial arm and the joint that moves it (engine-neutral).
#[derive(Debug, Clone, PartialEq)]
pub struct LinkSpec {
    /// Joint type.
    pub joint: JointKind,
    /// Pose of this link's frame at q = 0, in the previous link's frame (Σ0 for link 1).
    pub placement: Isometry3<f64>,
    /// Joint axis, unit, in this link's frame (positive q turns/moves about/along it).
    pub axis: Unit<Vector3<f64>>,
    /// A point on the joint axis, in this link's frame \[m\] (the origin for
    /// modified DH and URDF placements; for standard DH the joint sits on
    /// z_{i−1}, i.e. at Σ_{i−1}'s origin seen from Σ_i).
    pub anchor: Point3<f64>,
    /// Link mass \[kg\]; must be > 0 for the engine.
    pub mass: f64,
    /// Centre of mass in this link's frame \[m\].
    pub com: Vector3<f64>,
    /// Inertia tensor about the COM, this link's frame axes [kg·m²]; must be
    /// physically realisable (positive principal moments, triangle inequality).
    pub inertia: Matrix3<f64>,
    /// Collision/drawing capsule (end points in this link's frame \[m\], radius
    /// \[m\]), used when `geometry` is empty.
    pub capsule: (Point3<f64>, Point3<f64>, f64),
    /// The model's collision/drawing shapes in this link's frame (URDF
    /// `<collision>`); when given they replace the capsule. Meshes collide as
    /// their convex hull (a moving link needs a solid shape; a triangle soup
    /// has no inside and two soups do not collide).
    pub geometry: Vec<LinkGeometry>,
    /// Position limits [lower, upper] enforced by the engine as joint-limit
    /// constraints [rad or m]; `None`: free.
    pub limits: Option<(f64, f64)>,
    /// Viscous joint damping b (τ = −b q̇, integrated implicitly by the engine)
    /// [N·m·s/rad or N·s/m].
    pub damping: f64,
    /// Coulomb joint friction f_c [N·m or N] (§6 friction): a velocity motor
    /// with target 0 and at most f_c, solved with the contacts, so the joint
    /// sticks while |τ| ≤ f_c and slides against f_c otherwise. 0: none.
    pub friction: f64,
}

/// Collision shape of the hand (end effector), attached to link n at the hand
/// frame Σe. It carries no mass (the model's link n inertial already holds the
/// hand's mass).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum HandShape {
    /// A ball of this radius \[m\] centred at Σe's origin.
    Ball {
        /// Radius \[m\].
        radius: f64,
    },
    /// A capsule along Σe's z axis, centred at Σe's origin.
    Capsule {
        /// Half length of the segment \[m\].
        half_length: f64,
        /// Radius \[m\].
        radius: f64,
    },
}

/// Surface material of a collider: Coulomb friction coefficient μ and
/// restitution e (rapier combines two colliders' values by their average).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Material {
    /// Coulomb friction coefficient μ (≥ 0).
    pub friction: f64,
    /// Coefficient of restitution e ∈ [0, 1].
    pub restitution: f64,
}

impl Default for Material {
    /// μ = 0.5, e = 0 (rapier's defaults).
    fn default() -> Self {
        Material { friction: 0.5, restitution: 0.0 }
    }
}

/// The hand collider: shape and material.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HandSpec {
    /// Shape, placed at the hand frame Σe.
    pub shape: HandShape,
    /// Material.
    pub material: Material,
}

/// A serial arm for the engine: gravity, base pose, links from base to hand,
/// the hand frame and an optional hand collider.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmSpec {
    /// Gravitational acceleration in Σ0 [m/s²].
    pub gravity: Vector3<f64>,
    /// Pose of Σ0 in the world.
    pub base: Isometry3<f64>,
    /// Links 1…n.
    pub links: Vec<LinkSpec>,
    /// Pose of the hand frame Σe in Σn (the model's tool transform).
    pub tool: Isometry3<f64>,
    /// Hand collider (read by the force sensor), if any.
    pub hand: Option<HandSpec>,
    /// Contacts between non-adjacent links (rapier multibody self-contacts;
    /// link i and link i + 1 never collide: their joint disables contacts).
    /// The hand collider counts as part of link n. Off: links pass through
    /// each other (only the environment collides with them).
    pub self_collision: bool,
}

impl ArmSpec {
    /// The planar RR arm of [`PlanarRr`] in the x–y plane, gravity −y.
    ///
    /// The planar model only defines the inertia about z; the engine needs a
    /// full tensor, so link i gets I_yy = I_zz = I_i and I_xx = 1e-3 I_i (about
    /// the link's long axis). Neither of the extra moments affects motion in
    /// the plane (joint axes stay along z), so both sides describe the same
    /// system. `radius` is the drawn/collision capsule radius \[m\].
    pub fn planar_rr(arm: &PlanarRr, radius: f64) -> ArmSpec {
        let link = |placement: Isometry3<f64>, l: f64, m: f64, lg: f64, i: f64| LinkSpec {
            joint: JointKind::Revolute,
            placement,
            axis: Vector3::z_axis(),
            anchor: Point3::origin(),
            mass: m,
            com: Vector3::new(lg, 0.0, 0.0),
            inertia: Matrix3::from_diagonal(&Vector3::new(1e-3 * i, i, i)),
            capsule: (Point3::origin(), Point3::new(l, 0.0, 0.0), radius),
            geometry: Vec::new(),
            limits: None,
            damping: 0.0,
            friction: 0.0,
        };
        ArmSpec {
            gravity: Vector3::new(0.0, -arm.gravity, 0.0),
            base: Isometry3::identity(),
            links: vec![
                link(Isometry3::identity(), arm.l1, arm.m1, arm.lg1, arm.i1),
                link(Isometry3::translation(arm.l1, 0.0, 0.0), arm.l2, arm.m2, arm.lg2, arm.i2),
            ],
            tool: Isometry3::translation(arm.l2, 0.0, 0.0),
            hand: None,
            self_collision: false,
        }
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.links.len()
    }
}

/// Engine settings of one physics step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepOptions {
    /// Physics time step \[s\].
    pub dt: f64,
    /// rapier substeps (`num_solver_iterations`). With 1, the engine's step
    /// matches M, h, g evaluated at the start of the step (notes/rapier-0.36.md).
    pub substeps: usize,
}

impl Default for StepOptions {
    /// dt = 1 ms, one substep.
    fn default() -> Self {
        StepOptions { dt: 1e-3, substeps: 1 }
    }
}

/// How the engine integrates the arm's joint-space dynamics over one physics
/// step (the patched rapier's `MultibodyIntegrator`, third_party/PATCHES.md).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Integrator {
    /// rapier's own scheme: semi-implicit Euler, q̇⁺ = q̇ + dt·q̈,
    /// q⁺ = q + dt·q̇⁺, with the Coriolis/centrifugal term linearly implicit
    /// ((M + dt·∂h/∂q̇) q̈ = τ − h − g). Dissipates energy at O(dt): a free RR
    /// swing loses 11.5 % in 5 s at 1 ms.
    SemiImplicit,
    /// Explicit midpoint (second-order Runge–Kutta) in joint space, all
    /// forces explicit: q̈₀ = M⁻¹(τ − h − g) at (q, q̇), q̈₁ the same at
    /// q_m = q + dt/2·q̇, q̇_m = q̇ + dt/2·q̈₀; q̇⁺ = q̇ + dt·q̈₁,
    /// q⁺ = q + dt·q̇_m (contact impulses added to both). Joint efforts are
    /// held as generalised forces over the step. Energy drift O(dt²); twice
    /// the dynamics work.
    /// [`crate::EngineStepResidual`] reproduces it with `mechanics`.
    Midpoint,
    /// Semi-implicit (symplectic) Euler with all forces explicit, MuJoCo's
    /// default `Euler`: q̈ = M⁻¹(τ − h − g) at (q, q̇), q̇⁺ = q̇ + dt·q̈
    /// (contact impulses added), q⁺ = q + dt·q̇⁺. One dynamics evaluation per
    /// step and no Coriolis block (≈ 20 % less work than `SemiImplicit`); a
    /// free RR swing loses 2.5 % in 5 s at 1 ms, as in MuJoCo. The one-step
    /// residual ([`crate::OneStepResidual`]) is round-off. The default. Like
    /// MuJoCo's, it is explicit in the velocity-product terms: a link driven
    /// to |q̇|·dt near 1 (a light wrist under a torque held for seconds) makes
    /// the step diverge, reported as [`crate::SimError::Diverged`], where
    /// `SemiImplicit` damps it.
    #[default]
    Euler,
}

impl From<Integrator> for MultibodyIntegrator {
    fn from(integrator: Integrator) -> MultibodyIntegrator {
        match integrator {
            Integrator::SemiImplicit => MultibodyIntegrator::SemiImplicitCoriolis,
            Integrator::Midpoint => MultibodyIntegrator::ExplicitMidpoint,
            Integrator::Euler => MultibodyIntegrator::ExplicitEuler,
        }
    }
}

/// Checks that an inertia tensor is a physical rigid body: symmetric, positive
/// principal moments, triangle inequality I_a + I_b ≥ I_c.
pub(crate) fn check_realisable(link: usize, spec: &LinkSpec) -> Result<(), SimError> {
    let bad = |reason: String| Err(SimError::UnrealisableBody { link, reason });
    if !(spec.mass.is_finite() && spec.mass > 0.0) {
        return bad(format!("mass = {}: the engine needs a mass > 0", spec.mass));
    }
    let i = spec.inertia;
    if (i - i.transpose()).abs().max() > 1e-12 * i.abs().max().max(1e-300) {
        return bad("inertia tensor is not symmetric".into());
    }
    let e = SymmetricEigen::new(i).eigenvalues;
    let (a, b, c) = (e[0], e[1], e[2]);
    if a.min(b).min(c) <= 0.0 {
        return bad(format!("principal moments {a:.3e}, {b:.3e}, {c:.3e} kg·m²: all must be > 0 in the engine"));
    }
    let tol = 1e-12 * (a + b + c);
    if a + b < c - tol || b + c < a - tol || c + a < b - tol {
        return bad(format!("principal moments {a:.3e}, {b:.3e}, {c:.3e} kg·m² break the triangle inequality"));
    }
    Ok(())
}

/// Handle of an environment object added to an [`ArmWorld`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ObjectId(pub(crate) RigidBodyHandle, pub(crate) ColliderHandle);

/// A rapier world holding one serial arm as a reduced-coordinate multibody,
/// its optional hand collider and a static/dynamic environment.
///
/// Contact settings for force sensing (notes/rapier-0.36.md §5): friction model
/// Coulomb (friction impulses are written back), contact recycling off, CCD off.
pub struct ArmWorld {
    world: PhysicsWorld,
    kinds: Vec<JointKind>,
    /// Link body handles, link 1…n.
    links: Vec<RigidBodyHandle>,
    /// Joint handles (= the child link's handle in rapier).
    joints: Vec<MultibodyJointHandle>,
    /// Index of each joint's DoF in the multibody's generalised vectors.
    dof_index: Vec<usize>,
    /// Each joint's child link id in the (one) multibody.
    link_ids: Vec<usize>,
    /// Hand frame Σe in Σn.
    tool: Isometry3<f64>,
    /// The hand collider, if any.
    hand: Option<ColliderHandle>,
    /// Torques applied in the last step [N·m or N].
    applied: Vec<f64>,
    time: f64,
}

/// Collision groups of the arm's own colliders (links and hand) when
/// self-collision is off: members of group 32 only, colliding with every group
/// but 32, so pairs within the arm are never created by the broad phase.
const ARM_GROUPS: InteractionGroups =
    InteractionGroups::new(Group::GROUP_32, Group::ALL.difference(Group::GROUP_32), InteractionTestMode::And);

impl ArmWorld {
    /// Builds the world: fixed base, links with exact mass properties
    /// (massless colliders), joint damping and limits as the spec says (none
    /// by default), no sleeping, no CCD, and the
    /// initial state (q0, q̇0) set through the joint coordinates.
    pub fn new(spec: &ArmSpec, opts: StepOptions, q0: &[f64], qd0: &[f64]) -> Result<ArmWorld, SimError> {
        let n = spec.dof();
        if n == 0 {
            return Err(SimError::WrongLength { what: "links", got: 0, expected: 1 });
        }
        if q0.len() != n {
            return Err(SimError::WrongLength { what: "q0", got: q0.len(), expected: n });
        }
        if qd0.len() != n {
            return Err(SimError::WrongLength { what: "qd0", got: qd0.len(), expected: n });
        }
        if !(opts.dt.is_finite() && opts.dt > 0.0) {
            return Err(SimError::InvalidOption { name: "dt", value: opts.dt, rule: "must be > 0" });
        }
        if opts.substeps == 0 {
            return Err(SimError::InvalidOption { name: "substeps", value: 0.0, rule: "must be ≥ 1" });
        }
        for (i, l) in spec.links.iter().enumerate() {
            check_realisable(i + 1, l)?;
            if (l.axis.norm() - 1.0).abs() > 1e-9 {
                return Err(SimError::InvalidOption { name: "link axis norm", value: l.axis.norm(), rule: "must be 1" });
            }
        }

        let mut world = physics_world(&(spec.base.rotation * spec.gravity), opts.dt, opts.substeps);

        let base = world.insert_body(RigidBodyBuilder::fixed().pose(pose_to_glam(&spec.base)));
        // Without self-collision no two of the arm's colliders may ever touch
        // (rapier filters such a pair in the narrow phase, every step). Put
        // them in a group of their own that they do not collide with, so the
        // broad phase never makes those pairs; environment objects (default
        // groups) still collide with every link and the hand.
        let groups = if spec.self_collision { InteractionGroups::all() } else { ARM_GROUPS };
        let mut links = Vec::with_capacity(n);
        let mut joints = Vec::with_capacity(n);
        let mut parent = base;
        let mut parent_pose = spec.base;
        for (i, l) in spec.links.iter().enumerate() {
            let pose = parent_pose * l.placement;
            let mp = MassProperties::with_inertia_matrix(vec_to_glam(&l.com), l.mass, mat_to_glam(&l.inertia));
            let body = world.insert_body(
                RigidBodyBuilder::dynamic()
                    .pose(pose_to_glam(&pose))
                    .additional_mass_properties(mp)
                    .can_sleep(false),
            );
            let (a, b, r) = l.capsule;
            if !l.geometry.is_empty() {
                for g in &l.geometry {
                    let c = collider(g, true).map_err(|reason| SimError::Geometry { link: i + 1, reason })?;
                    world.insert_collider(c.collision_groups(groups), Some(body));
                }
            } else if r > 0.0 {
                world.insert_collider(
                    ColliderBuilder::capsule_from_endpoints(vec_to_glam(&a.coords), vec_to_glam(&b.coords), r)
                        .density(0.0)
                        .collision_groups(groups),
                    Some(body),
                );
            }
            // The free DoF of a rapier joint is its frame's local X: rotate X
            // onto the axis, at a point of the axis (the anchor).
            let to_axis = UnitQuaternion::rotation_between(&Vector3::x(), &l.axis)
                .unwrap_or_else(|| UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::PI));
            let frame2 = Isometry3::from_parts(nalgebra::Translation3::from(l.anchor.coords), to_axis);
            let frame1 = l.placement * frame2;
            let locked = match l.joint {
                JointKind::Revolute => JointAxesMask::LOCKED_REVOLUTE_AXES,
                JointKind::Prismatic => JointAxesMask::LOCKED_PRISMATIC_AXES,
            };
            let mut joint = GenericJointBuilder::new(locked)
                .local_frame1(pose_to_glam(&frame1))
                .local_frame2(pose_to_glam(&frame2))
                .contacts_enabled(false);
            if let Some((lo, hi)) = l.limits {
                if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
                    return Err(SimError::InvalidOption { name: "link limits", value: hi - lo, rule: "must be finite with lower <= upper" });
                }
                let free = match l.joint {
                    JointKind::Revolute => JointAxis::AngX,
                    JointKind::Prismatic => JointAxis::LinX,
                };
                joint = joint.limits(free, [lo, hi]);
            }
            if !(l.friction.is_finite() && l.friction >= 0.0) {
                return Err(SimError::InvalidOption { name: "link friction", value: l.friction, rule: "must be ≥ 0" });
            }
            if l.friction > 0.0 {
                let free = match l.joint {
                    JointKind::Revolute => JointAxis::AngX,
                    JointKind::Prismatic => JointAxis::LinX,
                };
                // Drive the joint rate to 0 as stiffly as the solver allows, with at most f_c.
                joint = joint.motor_model(free, MotorModel::ForceBased).motor_velocity(free, 0.0, 1e9).motor_max_force(free, l.friction);
            }
            let joint = joint.build();
            let h = world
                .multibody_joints
                .insert(parent, body, joint, true)
                .ok_or(SimError::JointRejected { joint: i + 1, reason: "loop or second parent" })?;
            links.push(body);
            joints.push(h);
            parent = body;
            parent_pose = pose;
        }
        let hand = spec.hand.map(|hs| {
            let b = match hs.shape {
                HandShape::Ball { radius } => ColliderBuilder::ball(radius),
                HandShape::Capsule { half_length, radius } => ColliderBuilder::capsule_z(half_length, radius),
            };
            world.insert_collider(
                b.position(pose_to_glam(&spec.tool))
                    .density(0.0)
                    .friction(hs.material.friction)
                    .restitution(hs.material.restitution)
                    .collision_groups(groups),
                Some(parent),
            )
        });

        let mut arm = ArmWorld {
            world,
            kinds: spec.links.iter().map(|l| l.joint).collect(),
            links,
            joints,
            dof_index: Vec::with_capacity(n),
            link_ids: Vec::with_capacity(n),
            tool: spec.tool,
            hand,
            applied: vec![0.0; n],
            time: 0.0,
        };
        arm.init_multibody(spec.self_collision);
        for (i, l) in spec.links.iter().enumerate() {
            if !(l.damping.is_finite() && l.damping >= 0.0) {
                return Err(SimError::InvalidOption { name: "link damping", value: l.damping, rule: "must be ≥ 0" });
            }
            let (mb, _) = arm.world.multibody_joints.get_mut(arm.joints[0]).expect("joint 1 exists");
            mb.damping_mut()[arm.dof_index[i]] = l.damping;
        }
        arm.set_state(q0, qd0)?;
        Ok(arm)
    }

    fn init_multibody(&mut self, self_collision: bool) {
        let bodies = &self.world.bodies;
        let (mb, _) = self.world.multibody_joints.get_mut(self.joints[0]).expect("joint 1 exists");
        mb.forward_kinematics(bodies, true);
        mb.damping_mut().fill(0.0);
        // Self-contacts: rapier filters a pair of links of one multibody when
        // the multibody's flag is off, or when the two are joined by a joint
        // built with `contacts_enabled(false)` (every joint here), so with the
        // flag on exactly the non-adjacent pairs collide.
        mb.set_self_contacts_enabled(self_collision);
        for &h in &self.joints {
            let (mb, id) = self.world.multibody_joints.get(h).expect("joint exists");
            self.dof_index.push(mb.link(id).expect("link exists").assembly_id());
            self.link_ids.push(id);
        }
    }

    /// Sets the joint state (q [rad or m], q̇ [rad/s or m/s]) through the joint
    /// coordinates and re-poses every link (the engine has no pose setter for
    /// links; notes/rapier-0.36.md §2).
    pub fn set_state(&mut self, q: &[f64], qd: &[f64]) -> Result<(), SimError> {
        let n = self.dof();
        if q.len() != n {
            return Err(SimError::WrongLength { what: "q", got: q.len(), expected: n });
        }
        if qd.len() != n {
            return Err(SimError::WrongLength { what: "qd", got: qd.len(), expected: n });
        }
        for (i, &h) in self.joints.iter().enumerate() {
            let (mb, id) = self.world.multibody_joints.get_mut(h).expect("joint exists");
            let link = mb.link_mut(id).expect("link exists");
            let dq = q[i] - coord(self.kinds[i], link.joint());
            link.joint.apply_displacement(&[dq]);
            mb.generalized_velocity_mut()[self.dof_index[i]] = qd[i];
        }
        let (mb, _) = self.world.multibody_joints.get_mut(self.joints[0]).expect("joint 1 exists");
        mb.forward_kinematics(&self.world.bodies, false);
        mb.update_rigid_bodies(&mut self.world.bodies, true);
        Ok(())
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.links.len()
    }

    /// Simulated time \[s\].
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Physics time step \[s\].
    pub fn dt(&self) -> f64 {
        self.world.integration_parameters.dt
    }

    /// The engine's joint-space integrator ([`Integrator::Euler`] unless set).
    pub fn integrator(&self) -> Integrator {
        match self.world.integration_parameters.multibody_integrator {
            MultibodyIntegrator::SemiImplicitCoriolis => Integrator::SemiImplicit,
            MultibodyIntegrator::ExplicitMidpoint => Integrator::Midpoint,
            MultibodyIntegrator::ExplicitEuler => Integrator::Euler,
        }
    }

    /// Selects the engine's joint-space integrator for the following steps.
    pub fn set_integrator(&mut self, integrator: Integrator) {
        self.world.integration_parameters.multibody_integrator = integrator.into();
    }

    /// Joint kinds, joint 1…n.
    pub fn joint_kinds(&self) -> &[JointKind] {
        &self.kinds
    }

    /// Writes the joint coordinates q (after the last step) into `q`.
    pub fn joint_positions(&self, q: &mut [f64]) {
        // All joints are in the multibody of joint 1 (one lookup, then by link id).
        let (mb, _) = self.world.multibody_joints.get(self.joints[0]).expect("joint 1 exists");
        for (i, &id) in self.link_ids.iter().enumerate() {
            q[i] = coord(self.kinds[i], mb.link(id).expect("link exists").joint());
        }
    }

    /// Writes the joint velocities q̇ (the engine's authoritative generalised
    /// velocity, not the lagging link velocities) into `qd`.
    pub fn joint_velocities(&self, qd: &mut [f64]) {
        let (mb, _) = self.world.multibody_joints.get(self.joints[0]).expect("joint 1 exists");
        let v = mb.generalized_velocity();
        for (i, &a) in self.dof_index.iter().enumerate() {
            qd[i] = v[a];
        }
    }

    /// The joint torques/forces applied during the last step [N·m or N].
    pub fn applied_torques(&self) -> &[f64] {
        &self.applied
    }

    /// Pose of each link frame in the world (final after the last step).
    pub fn link_poses(&self) -> Vec<Isometry3<f64>> {
        self.links.iter().map(|&h| pose_from_glam(self.world.bodies[h].position())).collect()
    }

    /// Pose of link `link`'s frame (0-based index) in the world.
    pub fn link_pose(&self, link: usize) -> Isometry3<f64> {
        pose_from_glam(self.world.bodies[self.links[link]].position())
    }

    /// Pose of the hand frame Σe in the world.
    pub fn hand_pose(&self) -> Isometry3<f64> {
        self.link_pose(self.dof() - 1) * self.tool
    }

    /// Applies joint torques/forces `tau` (N·m for revolute, N for prismatic)
    /// as the joints' generalised forces, held constant over one physics
    /// step, and advances the world by dt. Allocation-free.
    pub fn step(&mut self, tau: &[f64]) -> Result<(), SimError> {
        let n = self.dof();
        if tau.len() != n {
            return Err(SimError::WrongLength { what: "tau", got: tau.len(), expected: n });
        }
        // The efforts are the joints' generalised forces (the patched rapier's
        // `Multibody::joint_forces_mut`): a torque about a revolute joint's axis, a force along
        // a prismatic one's, held in joint space over the step.
        let (mb, _) = self.world.multibody_joints.get_mut(self.joints[0]).expect("joint 1 exists");
        let forces = mb.joint_forces_mut();
        for (&dof, &t) in self.dof_index.iter().zip(tau) {
            forces[dof] = t;
        }
        self.applied.copy_from_slice(tau);
        self.advance()
    }

    /// The physics step itself, after the efforts are applied.
    fn advance(&mut self) -> Result<(), SimError> {
        self.world.step();
        self.time += self.dt();
        let (mb, _) = self.world.multibody_joints.get(self.joints[0]).expect("joint 1 exists");
        if mb.generalized_velocity().iter().any(|v| !v.is_finite()) {
            return Err(SimError::Diverged { time: self.time, what: "joint velocity is not finite".into() });
        }
        Ok(())
    }

    /// World-frame position of a point given in link `link`'s frame (0-based link index) \[m\].
    pub fn link_point(&self, link: usize, p: &Point3<f64>) -> Point3<f64> {
        let pose = self.world.bodies[self.links[link]].position();
        Point3::from(vec_from_glam(pose.transform_point(vec_to_glam(&p.coords))))
    }

    /// Adds a fixed box (wall, table) of half extents `half` \[m\] at `pose`
    /// (world frame) with material `mat`.
    pub fn add_static_box(&mut self, pose: &Isometry3<f64>, half: &Vector3<f64>, mat: Material) -> ObjectId {
        self.add_static(pose, &Geometry::Box { size: half * 2.0 }, mat).expect("a box always builds")
    }

    /// Adds a dynamic box of half extents `half` \[m\] and mass `mass` \[kg\]
    /// (uniform density) at `pose` (world frame) with material `mat`.
    pub fn add_dynamic_box(
        &mut self,
        pose: &Isometry3<f64>,
        half: &Vector3<f64>,
        mass: f64,
        mat: Material,
    ) -> Result<ObjectId, SimError> {
        self.add_dynamic(pose, &Geometry::Box { size: half * 2.0 }, mass, mat)
    }

    /// Adds a fixed environment object of shape `shape` (box, cylinder along
    /// its z, capsule, sphere or triangle mesh, as for link geometry) at
    /// `pose` (world frame) with material `mat`. Errors on a mesh the engine
    /// cannot build.
    pub fn add_static(&mut self, pose: &Isometry3<f64>, shape: &Geometry, mat: Material) -> Result<ObjectId, SimError> {
        let collider = object_collider(shape, mat)?;
        let b = self.world.insert_body(RigidBodyBuilder::fixed().pose(pose_to_glam(pose)));
        let c = self.world.insert_collider(collider, Some(b));
        Ok(ObjectId(b, c))
    }

    /// Adds a dynamic environment object of shape `shape` and mass `mass`
    /// \[kg\] (uniform density: the engine computes COM and inertia from the
    /// shape) at `pose` (world frame) with material `mat`.
    pub fn add_dynamic(&mut self, pose: &Isometry3<f64>, shape: &Geometry, mass: f64, mat: Material) -> Result<ObjectId, SimError> {
        if !(mass.is_finite() && mass > 0.0) {
            return Err(SimError::InvalidOption { name: "object mass", value: mass, rule: "must be > 0" });
        }
        if matches!(shape, Geometry::Mesh { .. }) {
            return Err(SimError::InvalidObject { reason: "a dynamic object needs a solid shape (box, cylinder, capsule, sphere), not a mesh".into() });
        }
        let collider = object_collider(shape, mat)?.mass(mass);
        let b = self.world.insert_body(RigidBodyBuilder::dynamic().pose(pose_to_glam(pose)).can_sleep(false));
        let c = self.world.insert_collider(collider, Some(b));
        Ok(ObjectId(b, c))
    }

    /// Pose of an environment object in the world.
    pub fn object_pose(&self, id: ObjectId) -> Isometry3<f64> {
        pose_from_glam(self.world.bodies[id.0].position())
    }

    /// §5 contact wrench the hand collider exerts **on the environment**,
    /// summed over all its contacts in the last step (normal + friction
    /// impulses / dt), as (f \[N\], m [N·m]) about the hand frame's origin,
    /// expressed in the hand frame Σe. With τ = Jᵀ f at rest, this f is the
    /// statics force: f = J⁻ᵀ(τ − g). Zero without a hand collider or contact.
    /// Allocation-free.
    pub fn hand_contact_wrench(&self) -> nalgebra::Vector6<f64> {
        let mut out = nalgebra::Vector6::zeros();
        let Some(hand) = self.hand else { return out };
        // No solver contact: the sums below are exactly zero (and so is their
        // rotation into Σe), so skip the hand pose.
        let touching = self
            .world
            .narrow_phase
            .contact_pairs_with(hand)
            .any(|pair| pair.solver_manifolds().iter().any(|man| !man.data.solver_contacts.is_empty()));
        if !touching {
            return out;
        }
        let dt = self.dt();
        let hand_pose = self.hand_pose();
        let (f, m) = contact_wrench_on_environment(&self.world, hand, vec_to_glam(&hand_pose.translation.vector), dt);
        let r = hand_pose.rotation.inverse();
        let fl = r * vec_from_glam(f);
        let ml = r * vec_from_glam(m);
        out.fixed_rows_mut::<3>(0).copy_from(&fl);
        out.fixed_rows_mut::<3>(3).copy_from(&ml);
        out
    }

    /// Links (0-based index) whose geometry penetrates a fixed environment
    /// object in the current state, each with the object's handle and the
    /// largest penetration depth \[m\] (> `tolerance`); the hand collider is
    /// not a link here. Uses the links' current poses (call after
    /// [`ArmWorld::new`] or [`ArmWorld::set_state`], before any step) —
    /// e.g. to warn that a run starts with an arm link inside a wall.
    pub fn link_overlaps(&self, tolerance: f64) -> Vec<(usize, ObjectId, f64)> {
        let mut out = Vec::new();
        let fixed: Vec<(ColliderHandle, &Collider)> = self
            .world
            .colliders
            .iter()
            .filter(|(_, c)| c.parent().is_some_and(|b| self.world.bodies[b].is_fixed()))
            .collect();
        for (i, &link) in self.links.iter().enumerate() {
            let body = &self.world.bodies[link];
            for &lc in body.colliders() {
                if Some(lc) == self.hand {
                    continue;
                }
                let c = &self.world.colliders[lc];
                let pose = *body.position() * c.position_wrt_parent().copied().unwrap_or_default();
                for &(oh, o) in &fixed {
                    let parent = o.parent().expect("filtered on a parent");
                    let opose = *self.world.bodies[parent].position() * o.position_wrt_parent().copied().unwrap_or_default();
                    let Ok(Some(contact)) = rapier3d_f64::parry::query::contact(&pose, c.shape(), &opose, o.shape(), 0.0) else {
                        continue;
                    };
                    let depth = -contact.dist;
                    if depth > tolerance {
                        match out.iter_mut().find(|(l, id, _): &&mut (usize, ObjectId, f64)| *l == i && id.1 == oh) {
                            Some(entry) => entry.2 = entry.2.max(depth),
                            None => out.push((i, ObjectId(parent, oh), depth)),
                        }
                    }
                }
            }
        }
        out
    }

    /// Signed distance \[m\] between the colliders of links `a` and `b`
    /// (0-based; link n's include the hand collider) in the current state:
    /// the smallest over their collider pairs, negative = penetration depth.
    /// `None` when either link has no collider. For self-collision checks
    /// and tests; not allocation-free.
    pub fn link_distance(&self, a: usize, b: usize) -> Option<f64> {
        let world_pose = |c: &Collider| {
            let body = &self.world.bodies[c.parent().expect("link collider has a parent")];
            *body.position() * c.position_wrt_parent().copied().unwrap_or_default()
        };
        let (ba, bb) = (&self.world.bodies[self.links[a]], &self.world.bodies[self.links[b]]);
        let mut best: Option<f64> = None;
        for &ca in ba.colliders() {
            let ca = &self.world.colliders[ca];
            for &cb in bb.colliders() {
                let cb = &self.world.colliders[cb];
                let d = match rapier3d_f64::parry::query::contact(&world_pose(ca), ca.shape(), &world_pose(cb), cb.shape(), f64::MAX) {
                    Ok(Some(c)) => c.dist,
                    _ => match rapier3d_f64::parry::query::distance(&world_pose(ca), ca.shape(), &world_pose(cb), cb.shape()) {
                        Ok(d) => d.distance,
                        Err(_) => continue,
                    },
                };
                best = Some(best.map_or(d, |b| b.min(d)));
            }
        }
        best
    }

    /// Pairs of non-adjacent links (0-based, i < j − 1) whose colliders
    /// overlap by more than `tolerance` \[m\] in the current state, with the
    /// depth: with [`ArmSpec::self_collision`] on, such a pair is pushed
    /// apart at the first step (a model whose collision shapes overlap at
    /// this pose, e.g. convex hulls of concave links).
    pub fn self_overlaps(&self, tolerance: f64) -> Vec<(usize, usize, f64)> {
        let n = self.dof();
        let mut out = Vec::new();
        for i in 0..n {
            for j in i + 2..n {
                if let Some(d) = self.link_distance(i, j) {
                    if -d > tolerance {
                        out.push((i, j, -d));
                    }
                }
            }
        }
        out
    }

    /// The underlying rapier world (read-only), for drawing and diagnostics.
    pub fn physics(&self) -> &PhysicsWorld {
        &self.world
    }
}

/// The fastest approach \[m/s\] of two colliders that every twin's contacts
/// catch before they touch. With CCD off, rapier's speculative contacts are
/// the only guard against a step that moves a body into another: a pair
/// closer than the prediction distance gets contact rows that limit its
/// closing speed to distance / dt. The twins set that distance to
/// `MAX_APPROACH_SPEED · dt` (5 mm at 1 kHz) instead of rapier's fixed 2 cm,
/// which is tuned for 60 Hz games: at 1 kHz 2 cm gave contacts to every link
/// within 2 cm of a wall (eight idle solver contacts beside the hand's one in
/// the Puma wall push of `sim/tests/common/puma.rs`), each solved in every
/// iteration with zero impulse. An approach faster than this penetrates for
/// one step (by up to (v − 5 m/s)·dt) and is pushed out by the next
/// (`sim/tests/environment.rs` drops a ball on both sides of the bound).
pub const MAX_APPROACH_SPEED: f64 = 5.0;

/// A rapier world with the integration settings every twin of this crate
/// uses: gravity `gravity` [m/s², world frame], step `dt` [s] with `substeps`
/// solver iterations, CCD off (`max_ccd_substeps = 0`), speculative contacts
/// within [`MAX_APPROACH_SPEED`]` · dt`, and, for contact
/// forces read back from impulses, Coulomb friction (the simplified default
/// model writes no per-contact tangent impulse) without contact recycling
/// (recycled contacts keep frozen points and normals).
pub(crate) fn physics_world(gravity: &Vector3<f64>, dt: f64, substeps: usize) -> PhysicsWorld {
    let mut world = PhysicsWorld::new();
    world.gravity = vec_to_glam(gravity);
    let p = &mut world.integration_parameters;
    p.dt = dt;
    p.num_solver_iterations = substeps;
    p.max_ccd_substeps = 0;
    p.contact_recycling = false;
    p.friction_model = FrictionModel::Coulomb;
    p.normalized_prediction_distance = MAX_APPROACH_SPEED * dt / p.length_unit;
    p.multibody_integrator = Integrator::default().into();
    world
}

/// A massless collider for one piece of link geometry, placed in the link
/// frame (parry's cylinder runs along y, the model's along z). A mesh is its
/// convex hull on a `moving` body, a triangle mesh on a fixed one.
fn collider(g: &LinkGeometry, moving: bool) -> Result<ColliderBuilder, String> {
    let mut pose = g.origin.to_isometry();
    let builder = match &g.geometry {
        Geometry::Box { size } => ColliderBuilder::cuboid(0.5 * size.x, 0.5 * size.y, 0.5 * size.z),
        Geometry::Cylinder { radius, length } => {
            pose *= UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_2);
            ColliderBuilder::cylinder(0.5 * length, *radius)
        }
        Geometry::Capsule { radius, length } => ColliderBuilder::capsule_z(0.5 * length, *radius),
        Geometry::Sphere { radius } => ColliderBuilder::ball(*radius),
        Geometry::Mesh { vertices, triangles } => {
            let v: Vec<_> = vertices.iter().map(|p| vec_to_glam(&p.coords)).collect();
            if moving {
                ColliderBuilder::convex_hull(&v).ok_or_else(|| "mesh: no convex hull (flat or degenerate)".to_string())?
            } else {
                ColliderBuilder::trimesh(v, triangles.clone()).map_err(|e| format!("triangle mesh: {e}"))?
            }
        }
    };
    Ok(builder.position(pose_to_glam(&pose)).density(0.0))
}

/// The collider of an environment object of `shape` (centred on its body) with material `mat`.
fn object_collider(shape: &Geometry, mat: Material) -> Result<ColliderBuilder, SimError> {
    let g = LinkGeometry { origin: mechanics::transforms::Transform::identity(), geometry: shape.clone() };
    for (what, v) in match shape {
        Geometry::Box { size } => vec![("box size", size.min())],
        Geometry::Cylinder { radius, length } | Geometry::Capsule { radius, length } => vec![("radius", *radius), ("length", *length)],
        Geometry::Sphere { radius } => vec![("radius", *radius)],
        Geometry::Mesh { .. } => vec![],
    } {
        if !(v.is_finite() && v > 0.0) {
            return Err(SimError::InvalidOption { name: what, value: v, rule: "object dimensions must be > 0" });
        }
    }
    let builder = collider(&g, false).map_err(|reason| SimError::InvalidObject { reason })?;
    Ok(builder.friction(mat.friction).restitution(mat.restitution))
}

/// The force \[N\] and the moment about `o` [N·m] (world axes) that
/// `collider` exerted **on the environment** over the last step of `dt` \[s\],
/// summed over its contacts (normal + friction impulses / dt). Allocation-free.
pub(crate) fn contact_wrench_on_environment(world: &PhysicsWorld, collider: ColliderHandle, o: Vector, dt: f64) -> (Vector, Vector) {
    let (mut f, mut m) = (Vector::ZERO, Vector::ZERO);
    for pair in world.narrow_phase.contact_pairs_with(collider) {
        let is_1 = pair.collider1 == collider;
        for man in pair.solver_manifolds() {
            let d1 = -man.data.normal;
            let t1 = d1.orthonormal_vector();
            let t2 = d1.cross(t1);
            for sc in man.data.solver_contacts.iter() {
                let c = &man.points[sc.contact_indices()[0] as usize].data;
                let imp1 = d1 * c.impulse + t1 * c.tangent_impulse.x + t2 * c.tangent_impulse.y;
                // Force ON the environment BY the collider = −(impulse on it)/dt.
                let on_env = if is_1 { -imp1 } else { imp1 } / dt;
                let (p1, p2) = man.data.solver_contact_world_points(sc, &world.bodies);
                let p = (p1 + p2) * 0.5;
                f += on_env;
                m += (p - o).cross(on_env);
            }
        }
    }
    (f, m)
}

/// The joint coordinate of a one-DOF rapier joint (unwrapped angle, or displacement).
fn coord(kind: JointKind, joint: &MultibodyJoint) -> f64 {
    match kind {
        JointKind::Revolute => joint.coords()[3],
        JointKind::Prismatic => joint.coords()[0],
    }
}
