//! §7.1 physics twin of the 3-RRR planar parallel-link mechanism
//! ([`mechanics::parallel::Parallel3Rrr`]): the engine world, its torque
//! inputs and its measurements. Physics only; the closed loops on it (circle
//! tracking, redundant actuation) are in `scenes/src/loops/`.
//!
//! # Topology (notes/rapier-0.36.md §4)
//! One reduced-coordinate multibody rooted on the fixed base (world frame = Σ0,
//! plane x–y, z the plane normal): three chains base → proximal link i →
//! distal link i (revolute joints about z at Bᵢ and Eᵢ), and the plate hung on
//! chain 0 by a third revolute joint at C₀. Chains 1 and 2 are closed on the
//! plate by two impulse joints locking only the in-plane translations
//! (`LIN_X | LIN_Y`, frames with z along the plane normal), so the closure is
//! not redundant with the revolute constraints. Every multibody joint axis is
//! along z, so the tree — plate included — cannot leave the plane; the
//! out-of-plane pose of the plate is nevertheless reported by
//! [`ParallelWorld::plate_out_of_plane`].
//!
//! # Bodies and coordinates
//! Proximal link i: frame at Bᵢ, x along the link; its joint coordinate is the
//! active angle θᵢ (from the x-axis of Σ0, as in `mechanics`). Distal link i:
//! frame at Eᵢ, x along the link, coordinate αᵢ (elbow angle relative to the
//! proximal link). Plate: frame at its centre (= COM), coordinate relative to
//! distal link 0. Mass properties are set exactly from the analytic model
//! (m, lg, I about z; the out-of-plane moments, which do not act on planar
//! motion, are positive placeholders), no colliders (but the plate's optional
//! tool, [`ParallelWorld::set_plate_tool`]), multibody damping zero,
//! no sleeping. Joint torques are the joints' generalised forces (the patched
//! rapier's `Multibody::joint_forces_mut`).


use mechanics::parallel::{Branches, Parallel3Rrr, PlanarPose};
use nalgebra::{Vector2, Vector3};
use rapier3d_f64::prelude::*;

use crate::convert::vec_to_glam;
use crate::error::SimError;
use crate::Material;

/// Engine settings of the 3-RRR twin (§7.1). The closure drift falls about
/// 4× per halving of the substep (notes/rapier-0.36.md §2, five-bar).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParallelOptions {
    /// Physics (and control) time step \[s\].
    pub dt: f64,
    /// rapier substeps per step (`num_solver_iterations`), ≥ 1.
    pub substeps: usize,
}

impl Default for ParallelOptions {
    /// dt = 1 ms, 2 substeps.
    fn default() -> Self {
        ParallelOptions { dt: 1e-3, substeps: 2 }
    }
}

/// Everything a renderer needs to draw the 3-RRR at one instant, in world
/// (Σ0) coordinates [m, rad]. Segment i of `proximal` is Bᵢ → Eᵢ, of `distal`
/// Eᵢ → tip of distal link i (which coincides with Cᵢ up to the closure gap).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParallelDrawState {
    /// Base (active) joints Bᵢ.
    pub base_joints: [Vector2<f64>; 3],
    /// Elbows Eᵢ (measured, from the physics bodies).
    pub elbows: [Vector2<f64>; 3],
    /// Tips of the distal links (measured).
    pub distal_tips: [Vector2<f64>; 3],
    /// Plate joints Cᵢ = p + R(φ) pᵢ on the measured plate (the plate triangle).
    pub plate_joints: [Vector2<f64>; 3],
    /// Measured plate pose.
    pub plate: PlanarPose,
}

/// A rapier world holding the 3-RRR (module doc).
pub struct ParallelWorld {
    model: Parallel3Rrr,
    world: PhysicsWorld,
    distal: [RigidBodyHandle; 3],
    plate: RigidBodyHandle,
    /// Joint handles: proximal, distal (per arm), then the plate joint.
    joints: [MultibodyJointHandle; 7],
    dof: [usize; 7],
    time: f64,
    plate_phi: f64,
    /// Joint torques of the last step in the order of `Torques6` [N·m].
    applied: [f64; 6],
    /// The base-joint torques of the last step (θ₀, θ₁, θ₂) [N·m].
    applied_base: [f64; 3],
    /// The plate's tool collider ([`ParallelWorld::set_plate_tool`]), if any.
    tool: Option<ColliderHandle>,
}

fn revolute_z(anchor1: Vector3<f64>, anchor2: Vector3<f64>) -> GenericJoint {
    // Free DoF = joint frame's local X; rotate X onto z.
    let r = Rotation::from_rotation_arc(Vector::X, Vector::Z);
    GenericJointBuilder::new(JointAxesMask::LOCKED_REVOLUTE_AXES)
        .local_frame1(Pose::from_parts(vec_to_glam(&anchor1), r))
        .local_frame2(Pose::from_parts(vec_to_glam(&anchor2), r))
        .contacts_enabled(false)
        .build()
}

fn planar_mp(com_x: f64, mass: f64, izz: f64) -> MassProperties {
    // Out-of-plane moments: positive placeholders satisfying the triangle inequality.
    MassProperties::new(Vector::new(com_x, 0.0, 0.0), mass, Vector::new(0.5 * izz, 0.5 * izz + 1e-12, izz))
}

fn v3(v: &Vector2<f64>) -> Vector3<f64> {
    Vector3::new(v.x, v.y, 0.0)
}

impl ParallelWorld {
    /// Builds the twin of `model` with the plate at `pose` (velocity `pose_dot`
    /// [m/s, m/s, rad/s]) on sub-arm `branches`. Errors: invalid options,
    /// massless links (the engine needs m > 0), an unreachable pose, or the
    /// engine refusing a joint.
    pub fn new(
        model: &Parallel3Rrr,
        opts: ParallelOptions,
        pose: &PlanarPose,
        pose_dot: &Vector3<f64>,
        branches: Branches,
    ) -> Result<ParallelWorld, SimError> {
        if !(opts.dt.is_finite() && opts.dt > 0.0) {
            return Err(SimError::InvalidOption { name: "dt", value: opts.dt, rule: "must be > 0" });
        }
        if opts.substeps == 0 {
            return Err(SimError::InvalidOption { name: "substeps", value: 0.0, rule: "must be ≥ 1" });
        }
        for (i, a) in model.arms().iter().enumerate() {
            for (m, inertia, k) in [(a.m1, a.i1, 2 * i + 1), (a.m2, a.i2, 2 * i + 2)] {
                if !(m > 0.0 && inertia > 0.0) {
                    return Err(SimError::UnrealisableBody {
                        link: k,
                        reason: format!("mass {m} kg, inertia {inertia} kg·m²: the engine needs both > 0"),
                    });
                }
            }
        }
        let state = model
            .state_from_plate(pose, pose_dot, branches)
            .map_err(|e| SimError::Model { what: "3-RRR initial state", reason: e.to_string() })?;

        let g = model.gravity();
        let mut world = crate::arm::physics_world(&Vector3::new(g.x, g.y, 0.0), opts.dt, opts.substeps);

        let base = world.insert_body(RigidBodyBuilder::fixed());
        let arms = *model.arms();
        let dynamic = |mp: MassProperties| RigidBodyBuilder::dynamic().additional_mass_properties(mp).can_sleep(false);
        let mut proximal = [base; 3];
        let mut distal = [base; 3];
        let rejected = |j: usize| SimError::JointRejected { joint: j, reason: "loop or second parent" };
        let mut joints = Vec::with_capacity(7);
        for (i, a) in arms.iter().enumerate() {
            proximal[i] = world.insert_body(dynamic(planar_mp(a.lg1, a.m1, a.i1)));
            distal[i] = world.insert_body(dynamic(planar_mp(a.lg2, a.m2, a.i2)));
            joints.push(
                world
                    .multibody_joints
                    .insert(base, proximal[i], revolute_z(v3(&a.base), Vector3::zeros()), true)
                    .ok_or(rejected(2 * i + 1))?,
            );
            joints.push(
                world
                    .multibody_joints
                    .insert(proximal[i], distal[i], revolute_z(Vector3::new(a.l1, 0.0, 0.0), Vector3::zeros()), true)
                    .ok_or(rejected(2 * i + 2))?,
            );
        }
        let ip = model.plate_inertia();
        let plate = world.insert_body(dynamic(MassProperties::new(
            Vector::ZERO,
            model.plate_mass(),
            Vector::new(0.5 * ip, 0.5 * ip + 1e-12, ip),
        )));
        joints.push(
            world
                .multibody_joints
                .insert(distal[0], plate, revolute_z(Vector3::new(arms[0].l2, 0.0, 0.0), v3(&arms[0].plate_point)), true)
                .ok_or(rejected(7))?,
        );
        for i in 1..3 {
            let closure = GenericJointBuilder::new(JointAxesMask::LIN_X | JointAxesMask::LIN_Y)
                .local_frame1(Pose::from_translation(Vector::new(arms[i].l2, 0.0, 0.0)))
                .local_frame2(Pose::from_translation(vec_to_glam(&v3(&arms[i].plate_point))))
                .contacts_enabled(false)
                .build();
            world.impulse_joints.insert(distal[i], plate, closure, true);
        }
        let joints: [MultibodyJointHandle; 7] = joints.try_into().expect("7 joints");
        {
            let (mb, _) = world.multibody_joints.get_mut(joints[0]).expect("joint exists");
            mb.forward_kinematics(&world.bodies, true);
            mb.damping_mut().fill(0.0);
            mb.set_self_contacts_enabled(false);
        }
        let mut dof = [0; 7];
        for (k, &h) in joints.iter().enumerate() {
            let (mb, id) = world.multibody_joints.get(h).expect("joint exists");
            dof[k] = mb.link(id).expect("link exists").assembly_id();
        }
        let mut pw = ParallelWorld {
            model: model.clone(),
            world,
            distal,
            plate,
            joints,
            dof,
            time: 0.0,
            plate_phi: pose.phi,
            applied: [0.0; 6],
            applied_base: [0.0; 3],
            tool: None,
        };
        // Joint coordinates and rates: θᵢ, αᵢ, and the plate's relative angle.
        let (q, qd) = (state.q, state.qd);
        let mut qj = [0.0; 7];
        let mut qdj = [0.0; 7];
        for i in 0..3 {
            qj[2 * i] = q[2 * i];
            qj[2 * i + 1] = q[2 * i + 1];
            qdj[2 * i] = qd[2 * i];
            qdj[2 * i + 1] = qd[2 * i + 1];
        }
        qj[6] = q[8] - q[0] - q[1];
        qdj[6] = qd[8] - qd[0] - qd[1];
        for k in 0..7 {
            let (mb, id) = pw.world.multibody_joints.get_mut(pw.joints[k]).expect("joint exists");
            let link = mb.link_mut(id).expect("link exists");
            let dq = qj[k] - link.joint().coords()[3];
            link.joint.apply_displacement(&[dq]);
            mb.generalized_velocity_mut()[pw.dof[k]] = qdj[k];
        }
        let (mb, _) = pw.world.multibody_joints.get_mut(pw.joints[0]).expect("joint exists");
        mb.forward_kinematics(&pw.world.bodies, false);
        mb.update_rigid_bodies(&mut pw.world.bodies, true);
        Ok(pw)
    }

    /// Gives the plate a tool: a massless ball of `radius` \[m\] at `offset`
    /// \[m\] from the plate centre in the plate frame, in the plane, with
    /// material `mat`, which touches the fixed boxes of
    /// [`ParallelWorld::add_static_box`] (§9 contact tasks on the plate; the
    /// plate's links themselves collide with nothing). Replaces an earlier
    /// tool. Errors on a radius that is not > 0 or an offset not finite.
    pub fn set_plate_tool(&mut self, radius: f64, offset: Vector2<f64>, mat: Material) -> Result<(), SimError> {
        if !(offset.x.is_finite() && offset.y.is_finite()) {
            return Err(SimError::InvalidOption { name: "plate tool offset", value: offset.norm(), rule: "must be finite" });
        }
        if !(radius.is_finite() && radius > 0.0) {
            return Err(SimError::InvalidOption { name: "plate tool radius", value: radius, rule: "must be > 0" });
        }
        if let Some(old) = self.tool.take() {
            self.world.remove_collider(old);
        }
        let ball = ColliderBuilder::ball(radius)
            .translation(Vector::new(offset.x, offset.y, 0.0))
            .density(0.0)
            .friction(mat.friction)
            .restitution(mat.restitution);
        self.tool = Some(self.world.insert_collider(ball, Some(self.plate)));
        Ok(())
    }

    /// Adds a fixed box of half extents `half` \[m\] at `pose` (Σ0) with
    /// material `mat`, which the plate's tool touches.
    pub fn add_static_box(&mut self, pose: &nalgebra::Isometry3<f64>, half: &Vector3<f64>, mat: Material) -> Result<(), SimError> {
        if !(half.iter().all(|h| h.is_finite() && *h > 0.0)) {
            return Err(SimError::InvalidOption { name: "box size", value: half.min() * 2.0, rule: "object dimensions must be > 0" });
        }
        let b = self.world.insert_body(RigidBodyBuilder::fixed().pose(crate::convert::pose_to_glam(pose)));
        let c = ColliderBuilder::cuboid(half.x, half.y, half.z).friction(mat.friction).restitution(mat.restitution);
        self.world.insert_collider(c, Some(b));
        Ok(())
    }

    /// §5 planar contact wrench the plate's tool exerts **on the
    /// environment** over the last step, summed over its contacts (normal +
    /// friction impulses / dt): (f_x, f_y) \[N\] and the moment m_z \[N·m\]
    /// about the plate centre, Σ0 axes. Zero without a tool or contact.
    /// Allocation-free.
    pub fn plate_contact_wrench(&self) -> Vector3<f64> {
        let Some(tool) = self.tool else { return Vector3::zeros() };
        let o = self.world.bodies[self.plate].translation();
        let (f, m) = crate::arm::contact_wrench_on_environment(&self.world, tool, o, self.dt());
        Vector3::new(f.x, f.y, m.z)
    }

    /// The analytic model this twin was built from.
    pub fn model(&self) -> &Parallel3Rrr {
        &self.model
    }

    /// Simulated time \[s\].
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Physics step \[s\].
    pub fn dt(&self) -> f64 {
        self.world.integration_parameters.dt
    }

    fn coord(&self, k: usize) -> f64 {
        let (mb, id) = self.world.multibody_joints.get(self.joints[k]).expect("joint exists");
        mb.link(id).expect("link exists").joint().coords()[3]
    }

    fn rate(&self, k: usize) -> f64 {
        let (mb, _) = self.world.multibody_joints.get(self.joints[k]).expect("joint exists");
        mb.generalized_velocity()[self.dof[k]]
    }

    /// Measured active angles θᵢ \[rad\] (unwrapped joint coordinates, Σ0 x-axis reference).
    pub fn active_angles(&self) -> [f64; 3] {
        [self.coord(0), self.coord(2), self.coord(4)]
    }

    /// Measured active rates θ̇ᵢ [rad/s] (generalised velocities, final after the step).
    pub fn active_rates(&self) -> [f64; 3] {
        [self.rate(0), self.rate(2), self.rate(4)]
    }

    /// Measured elbow angles αᵢ \[rad\].
    pub fn elbow_angles(&self) -> [f64; 3] {
        [self.coord(1), self.coord(3), self.coord(5)]
    }

    fn body_point(&self, h: RigidBodyHandle, local: Vector3<f64>) -> Vector2<f64> {
        let p = self.world.bodies[h].position().transform_point(vec_to_glam(&local));
        Vector2::new(p.x, p.y)
    }

    /// Measured plate pose (x, y, φ) in Σ0 [m, m, rad]; φ unwrapped continuously
    /// from the initial pose.
    pub fn plate_pose(&self) -> PlanarPose {
        let p = self.world.bodies[self.plate].position();
        let xa = p.rotation * Vector::X;
        PlanarPose::new(p.translation.x, p.translation.y, self.plate_phi + mechanics::parallel::wrap_angle(xa.y.atan2(xa.x) - self.plate_phi))
    }

    /// Out-of-plane deviation of the plate: (|z| \[m\], tilt of its normal from z \[rad\]).
    pub fn plate_out_of_plane(&self) -> (f64, f64) {
        let p = self.world.bodies[self.plate].position();
        let n = p.rotation * Vector::Z;
        (p.translation.z.abs(), (n.x * n.x + n.y * n.y).sqrt().min(1.0).asin())
    }

    /// Loop-closure error \[m\]: max over the two impulse-closed sub-arms (1, 2)
    /// of the distance between the distal-link tip and its plate joint Cᵢ (world).
    /// (Sub-arm 0 carries the plate in the tree and is closed exactly.)
    pub fn closure_error(&self) -> f64 {
        let arms = self.model.arms();
        (1..3)
            .map(|i| {
                let tip = self.world.bodies[self.distal[i]].position().transform_point(Vector::new(arms[i].l2, 0.0, 0.0));
                let c = self.world.bodies[self.plate].position().transform_point(vec_to_glam(&v3(&arms[i].plate_point)));
                (tip - c).length()
            })
            .fold(0.0, f64::max)
    }

    /// Drawable state in world coordinates (see [`ParallelDrawState`]).
    pub fn draw_state(&self) -> ParallelDrawState {
        let arms = self.model.arms();
        let plate = self.plate_pose();
        ParallelDrawState {
            base_joints: arms.map(|a| a.base),
            elbows: [0, 1, 2].map(|i| self.body_point(self.distal[i], Vector3::zeros())),
            distal_tips: [0, 1, 2].map(|i| self.body_point(self.distal[i], Vector3::new(arms[i].l2, 0.0, 0.0))),
            plate_joints: self.model.plate_joints(&plate),
            plate,
        }
    }

    /// One physics step with active torques τ [N·m] about +z on the three base
    /// joints (their generalised forces; the elbows get none). Errors if the
    /// state becomes non-finite.
    pub fn step(&mut self, tau: &[f64; 3]) -> Result<(), SimError> {
        self.applied = [tau[0], 0.0, tau[1], 0.0, tau[2], 0.0];
        self.applied_base = *tau;
        self.set_joint_forces();
        self.world.step();
        self.time += self.dt();
        self.plate_phi = self.plate_pose().phi;
        let (mb, _) = self.world.multibody_joints.get(self.joints[0]).expect("joint exists");
        if mb.generalized_velocity().iter().any(|v| !v.is_finite()) {
            return Err(SimError::Diverged { time: self.time, what: "3-RRR joint velocity is not finite".into() });
        }
        Ok(())
    }

    /// Measured elbow rates α̇ᵢ [rad/s] (generalised velocities, final after the step).
    pub fn elbow_rates(&self) -> [f64; 3] {
        [self.rate(1), self.rate(3), self.rate(5)]
    }

    /// §8.3 one physics step with all six joints actuated: torques τ [N·m] about
    /// +z in the order (θ₀, α₀, θ₁, α₁, θ₂, α₂) of
    /// `mechanics::actuation::Torques6`, each the generalised force of its
    /// joint. The plate joints stay passive. Errors if the state becomes
    /// non-finite.
    pub fn step_all_joints(&mut self, tau: &[f64; 6]) -> Result<(), SimError> {
        self.applied = *tau;
        self.applied_base = [tau[0], tau[2], tau[4]];
        self.set_joint_forces();
        self.world.step();
        self.time += self.dt();
        self.plate_phi = self.plate_pose().phi;
        let (mb, _) = self.world.multibody_joints.get(self.joints[0]).expect("joint exists");
        if mb.generalized_velocity().iter().any(|v| !v.is_finite()) {
            return Err(SimError::Diverged { time: self.time, what: "3-RRR joint velocity is not finite".into() });
        }
        Ok(())
    }

    /// `applied` (θ₀, α₀, θ₁, α₁, θ₂, α₂) as the six joints' generalised forces
    /// (the patched rapier's `Multibody::joint_forces_mut`), held over the step.
    fn set_joint_forces(&mut self) {
        for (k, &t) in self.applied.iter().enumerate() {
            let (mb, _) = self.world.multibody_joints.get_mut(self.joints[k]).expect("joint exists");
            mb.joint_forces_mut()[self.dof[k]] = t;
        }
    }

    /// Measured angle \[rad\] and rate [rad/s] of joint `joint` in the order
    /// (θ₀, α₀, θ₁, α₁, θ₂, α₂) of `mechanics::actuation::Torques6` (even:
    /// base joint, odd: elbow); panics for `joint` ≥ 6.
    pub fn joint_coordinate(&self, joint: usize) -> (f64, f64) {
        let i = joint / 2;
        if joint.is_multiple_of(2) {
            (self.active_angles()[i], self.active_rates()[i])
        } else {
            (self.elbow_angles()[i], self.elbow_rates()[i])
        }
    }

    /// Joint torques of the last step [N·m] in the order (θ₀, α₀, θ₁, α₁, θ₂,
    /// α₂) of `mechanics::actuation::Torques6` (elbows 0 after [`Self::step`]).
    pub fn applied_torques(&self) -> &[f64; 6] {
        &self.applied
    }

    /// The underlying rapier world (read-only).
    pub fn physics(&self) -> &PhysicsWorld {
        &self.world
    }
}


/// §1 the 3-RRR as the hardware chain sees it: its three actuated base
/// joints θᵢ \[rad\], torques [N·m] (the §8.3 six-joint form is
/// [`crate::actuation::RedundantPlant`]).
impl crate::rig::Plant for ParallelWorld {
    fn dof(&self) -> usize {
        3
    }
    fn dt(&self) -> f64 {
        ParallelWorld::dt(self)
    }
    fn time(&self) -> f64 {
        ParallelWorld::time(self)
    }
    fn joint_positions(&self, q: &mut [f64]) {
        q.copy_from_slice(&self.active_angles());
    }
    fn joint_velocities(&self, qd: &mut [f64]) {
        qd.copy_from_slice(&self.active_rates());
    }
    fn step(&mut self, effort: &[f64]) -> Result<(), SimError> {
        let tau: [f64; 3] = effort.try_into().map_err(|_| SimError::WrongLength { what: "3-RRR base torques", got: effort.len(), expected: 3 })?;
        ParallelWorld::step(self, &tau)
    }
    fn applied_efforts(&self) -> &[f64] {
        &self.applied_base
    }
    /// The plate frame (origin at the plate centre, z the plane normal), Σ0,
    /// when the plate has a tool ([`ParallelWorld::set_plate_tool`]): the end
    /// effector whose contacts the force sensor and the Rig's contact-work
    /// book read. `None` without a tool (nothing to touch, nothing to meter).
    fn end_effector_pose(&self) -> Option<nalgebra::Isometry3<f64>> {
        self.tool?;
        let p = self.plate_pose();
        Some(nalgebra::Isometry3::new(Vector3::new(p.x, p.y, 0.0), Vector3::new(0.0, 0.0, p.phi)))
    }
    /// [`ParallelWorld::plate_contact_wrench`] as [f; m] about the plate
    /// centre in plate axes.
    fn end_effector_wrench(&self) -> nalgebra::Vector6<f64> {
        let w = self.plate_contact_wrench();
        let f = nalgebra::Rotation2::new(self.plate_pose().phi).inverse() * w.xy();
        nalgebra::Vector6::new(f.x, f.y, 0.0, 0.0, 0.0, w.z)
    }
}
