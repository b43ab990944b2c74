//! A serial arm as a rapier reduced-coordinate multibody rooted on a fixed base.
//!
//! [`ArmSpec`] is the engine-neutral description (joint placements, axes,
//! inertial parameters, link capsules) built from a `mechanics` model;
//! [`ArmWorld`] is the rapier world holding it. Joint i connects link i−1
//! (the fixed base for i = 1) to link i; its coordinate q_i is 0 when link i's
//! frame equals `placement` in link i−1's frame.

use mechanics::arms::PlanarRr;
use nalgebra::{Isometry3, Matrix3, Point3, SymmetricEigen, Unit, UnitQuaternion, Vector3};
use rapier3d_f64::prelude::*;

use crate::convert::{mat_to_glam, pose_from_glam, pose_to_glam, rot_to_glam, vec_from_glam, vec_to_glam};
use crate::error::SimError;

/// Kind of a one-DOF joint.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    /// Rotation about the axis; q in rad, actuation a torque [N·m].
    Revolute,
    /// Translation along the axis; q in m, actuation a force [N].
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
    /// Link mass [kg]; must be > 0 for the engine.
    pub mass: f64,
    /// Centre of mass in this link's frame [m].
    pub com: Vector3<f64>,
    /// Inertia tensor about the COM, this link's frame axes [kg·m²]; must be
    /// physically realisable (positive principal moments, triangle inequality).
    pub inertia: Matrix3<f64>,
    /// Collision/drawing capsule (end points in this link's frame [m], radius [m]).
    pub capsule: (Point3<f64>, Point3<f64>, f64),
}

/// A serial arm for the engine: gravity, base pose and links from base to hand.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmSpec {
    /// Gravitational acceleration in Σ0 [m/s²].
    pub gravity: Vector3<f64>,
    /// Pose of Σ0 in the world.
    pub base: Isometry3<f64>,
    /// Links 1…n.
    pub links: Vec<LinkSpec>,
}

impl ArmSpec {
    /// The planar RR arm of [`PlanarRr`] in the x–y plane, gravity −y.
    ///
    /// The planar model only defines the inertia about z; the engine needs a
    /// full tensor, so link i gets I_yy = I_zz = I_i and I_xx = 1e-3 I_i (about
    /// the link's long axis). Neither of the extra moments affects motion in
    /// the plane (joint axes stay along z), so both sides describe the same
    /// system. `radius` is the drawn/collision capsule radius [m].
    pub fn planar_rr(arm: &PlanarRr, radius: f64) -> ArmSpec {
        let link = |placement: Isometry3<f64>, l: f64, m: f64, lg: f64, i: f64| LinkSpec {
            joint: JointKind::Revolute,
            placement,
            axis: Vector3::z_axis(),
            mass: m,
            com: Vector3::new(lg, 0.0, 0.0),
            inertia: Matrix3::from_diagonal(&Vector3::new(1e-3 * i, i, i)),
            capsule: (Point3::origin(), Point3::new(l, 0.0, 0.0), radius),
        };
        ArmSpec {
            gravity: Vector3::new(0.0, -arm.gravity, 0.0),
            base: Isometry3::identity(),
            links: vec![
                link(Isometry3::identity(), arm.l1, arm.m1, arm.lg1, arm.i1),
                link(Isometry3::translation(arm.l1, 0.0, 0.0), arm.l2, arm.m2, arm.lg2, arm.i2),
            ],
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
    /// Physics time step [s].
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

/// Checks that an inertia tensor is a physical rigid body: symmetric, positive
/// principal moments, triangle inequality I_a + I_b ≥ I_c.
fn check_realisable(link: usize, spec: &LinkSpec) -> Result<(), SimError> {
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

/// A rapier world holding one serial arm as a reduced-coordinate multibody.
pub struct ArmWorld {
    world: PhysicsWorld,
    kinds: Vec<JointKind>,
    /// Link body handles, link 1…n.
    links: Vec<RigidBodyHandle>,
    /// Joint handles (= the child link's handle in rapier).
    joints: Vec<MultibodyJointHandle>,
    /// Index of each joint's DoF in the multibody's generalised vectors.
    dof_index: Vec<usize>,
    /// Joint axes in the child link's frame (glam).
    axes: Vec<Vector>,
    time: f64,
}

impl ArmWorld {
    /// Builds the world: fixed base, links with exact mass properties
    /// (massless colliders), zero joint damping, no sleeping, no CCD, and the
    /// initial state (q0, q̇0) set through the joint coordinates.
    pub fn new(spec: &ArmSpec, opts: StepOptions, q0: &[f64], qd0: &[f64]) -> Result<ArmWorld, SimError> {
        let n = spec.dof();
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
        }

        let mut world = PhysicsWorld::new();
        world.gravity = vec_to_glam(&(spec.base.rotation * spec.gravity));
        let p = &mut world.integration_parameters;
        p.dt = opts.dt;
        p.num_solver_iterations = opts.substeps;
        p.max_ccd_substeps = 0;
        p.contact_recycling = false;

        let base = world.insert_body(RigidBodyBuilder::fixed().pose(pose_to_glam(&spec.base)));
        let mut links = Vec::with_capacity(n);
        let mut joints = Vec::with_capacity(n);
        let mut axes = Vec::with_capacity(n);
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
            world.insert_collider(
                ColliderBuilder::capsule_from_endpoints(vec_to_glam(&a.coords), vec_to_glam(&b.coords), r)
                    .density(0.0),
                Some(body),
            );
            // The free DoF of a rapier joint is its frame's local X: rotate X onto the axis.
            let to_axis = UnitQuaternion::rotation_between(&Vector3::x(), &l.axis)
                .unwrap_or_else(|| UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::PI));
            let frame2 = Isometry3::from_parts(nalgebra::Translation3::identity(), to_axis);
            let frame1 = l.placement * frame2;
            let locked = match l.joint {
                JointKind::Revolute => JointAxesMask::LOCKED_REVOLUTE_AXES,
                JointKind::Prismatic => JointAxesMask::LOCKED_PRISMATIC_AXES,
            };
            let joint = GenericJointBuilder::new(locked)
                .local_frame1(pose_to_glam(&frame1))
                .local_frame2(pose_to_glam(&frame2))
                .contacts_enabled(false)
                .build();
            let h = world
                .multibody_joints
                .insert(parent, body, joint, true)
                .ok_or(SimError::JointRejected { joint: i + 1, reason: "loop or second parent" })?;
            links.push(body);
            joints.push(h);
            axes.push(rot_to_glam(&UnitQuaternion::identity()) * vec_to_glam(&l.axis));
            parent = body;
            parent_pose = pose;
        }

        let mut arm = ArmWorld {
            world,
            kinds: spec.links.iter().map(|l| l.joint).collect(),
            links,
            joints,
            dof_index: Vec::with_capacity(n),
            axes,
            time: 0.0,
        };
        arm.init_multibody(q0, qd0);
        Ok(arm)
    }

    fn init_multibody(&mut self, q0: &[f64], qd0: &[f64]) {
        let bodies = &self.world.bodies;
        {
            let (mb, _) = self.world.multibody_joints.get_mut(self.joints[0]).expect("joint 1 exists");
            mb.forward_kinematics(bodies, true);
            mb.damping_mut().fill(0.0);
            mb.set_self_contacts_enabled(false);
        }
        for (i, &h) in self.joints.iter().enumerate() {
            let (mb, id) = self.world.multibody_joints.get_mut(h).expect("joint exists");
            let link = mb.link_mut(id).expect("link exists");
            let dq = q0[i] - coord(self.kinds[i], link.joint());
            link.joint.apply_displacement(&[dq]);
            let a = mb.link(id).expect("link exists").assembly_id();
            mb.generalized_velocity_mut()[a] = qd0[i];
            self.dof_index.push(a);
        }
        let (mb, _) = self.world.multibody_joints.get_mut(self.joints[0]).expect("joint 1 exists");
        mb.forward_kinematics(&self.world.bodies, false);
        mb.update_rigid_bodies(&mut self.world.bodies, true);
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.links.len()
    }

    /// Simulated time [s].
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Physics time step [s].
    pub fn dt(&self) -> f64 {
        self.world.integration_parameters.dt
    }

    /// Writes the joint coordinates q (after the last step) into `q`.
    pub fn joint_positions(&self, q: &mut [f64]) {
        for (i, &h) in self.joints.iter().enumerate() {
            let (mb, id) = self.world.multibody_joints.get(h).expect("joint exists");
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

    /// Pose of each link frame in the world (final after the last step).
    pub fn link_poses(&self) -> Vec<Isometry3<f64>> {
        self.links.iter().map(|&h| pose_from_glam(self.world.bodies[h].position())).collect()
    }

    /// Applies joint torques/forces `tau` (N·m for revolute, N for prismatic)
    /// as equal and opposite pairs on each joint's two bodies, held constant
    /// over one physics step, and advances the world by dt.
    pub fn step(&mut self, tau: &[f64]) -> Result<(), SimError> {
        let n = self.dof();
        if tau.len() != n {
            return Err(SimError::WrongLength { what: "tau", got: tau.len(), expected: n });
        }
        for &h in &self.links {
            let b = &mut self.world.bodies[h];
            b.reset_forces(false);
            b.reset_torques(false);
        }
        for i in 0..n {
            let child = self.links[i];
            let axis = *self.world.bodies[child].rotation() * self.axes[i];
            match self.kinds[i] {
                JointKind::Revolute => {
                    self.world.bodies[child].add_torque(axis * tau[i], true);
                    if i > 0 {
                        self.world.bodies[self.links[i - 1]].add_torque(-axis * tau[i], true);
                    }
                }
                JointKind::Prismatic => {
                    let at = self.world.bodies[child].translation();
                    self.world.bodies[child].add_force_at_point(axis * tau[i], at, true);
                    if i > 0 {
                        self.world.bodies[self.links[i - 1]].add_force_at_point(-axis * tau[i], at, true);
                    }
                }
            }
        }
        self.world.step();
        self.time += self.dt();
        let (mb, _) = self.world.multibody_joints.get(self.joints[0]).expect("joint 1 exists");
        if mb.generalized_velocity().iter().any(|v| !v.is_finite()) {
            return Err(SimError::Diverged { time: self.time, what: "joint velocity is not finite".into() });
        }
        Ok(())
    }

    /// World-frame position of a point given in link `link`'s frame (0-based link index) [m].
    pub fn link_point(&self, link: usize, p: &Point3<f64>) -> Point3<f64> {
        let pose = self.world.bodies[self.links[link]].position();
        Point3::from(vec_from_glam(pose.transform_point(vec_to_glam(&p.coords))))
    }
}

/// The joint coordinate of a one-DOF rapier joint (unwrapped angle, or displacement).
fn coord(kind: JointKind, joint: &MultibodyJoint) -> f64 {
    match kind {
        JointKind::Revolute => joint.coords()[3],
        JointKind::Prismatic => joint.coords()[0],
    }
}
