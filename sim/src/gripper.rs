//! §7.2 physics twin of the planar two-finger hand
//! ([`mechanics::hand::TwoFingerHand`]): the engine world (fingers, object,
//! pedestal), joint torques in, joint state and contact forces out. Physics
//! only; the grasp-and-lift loop is in `scenes/src/loops/gripper.rs`.
//!
//! # Model in the engine
//! World frame = Σ0 of the hand, plane x–y vertical (gravity from the model,
//! (0, −9.81)), z the plane normal.
//! - **Fingers**: two reduced-coordinate multibodies, finger k rooted on its own
//!   fixed base body at `fingers[k].base`; revolute joints about z (joint 1 at the
//!   base, joint 2 at l1 along link 1), so q1 is the angle of link 1 from +x and q2
//!   the angle of link 2 relative to link 1, as in `mechanics`. Links are uniform
//!   rods of the masses in [`GripperOptions::link_masses`] (COM at l/2,
//!   I = m l²/12; out-of-plane moments positive placeholders), set exactly as
//!   additional mass properties; multibody damping zeroed, no sleeping, no self
//!   contacts. Joint torques are the joints' generalised forces (the patched
//!   rapier's `Multibody::joint_forces_mut`), set every step.
//! - **Fingertips**: a ball collider of radius ρ = [`GripperOptions::tip_radius`]
//!   (density 0) centred at the end of link 2, i.e. at the model's FK point
//!   [`mechanics::hand::RrFinger::fk`]; it touches the object at tip + ρ n.
//! - **Object**: a dynamic body with the model's disk mass and inertia about z
//!   (out-of-plane moments positive placeholders); its collider is a ball of the
//!   disk radius (density 0), whose z = 0 section is the disk. It is kept in the
//!   plane by an impulse joint to the ground that locks translation z and the
//!   rotations about x and y (free: x, y, φ). **Not** by `locked_axes`: in rapier
//!   3d-f64 0.36.1 a multibody link's contact against a body with locked
//!   rotations (or a fixed body) loses its friction — measured: a fingertip
//!   commanded to push (1 N normal, 0.3 N tangential, μ = 0.8) slides 13 mm in
//!   40 ms at f_t/f_n ≈ 0.02, independent of substeps, PGS iterations, warm start
//!   and `friction_in_bias_pass`; with the joint guide it sticks. The guide's
//!   residual out-of-plane motion is reported ([`GripperWorld::object_out_of_plane`]).
//! - **Friction**: Coulomb, μ = model μ on fingertips and object (combine rule
//!   average of equal values = μ); restitution 0.
//! - **Pedestal**: a fixed box under the object at the start (its top at
//!   y = centre − r), touching only the object (collision groups); the object
//!   rests on it until the fingers take its weight.
//!
//! # Integration settings (stated because the force read-back depends on them)
//! `dt` = [`GripperOptions::dt`] (1 ms) with [`GripperOptions::substeps`] substeps,
//! `friction_model = Coulomb` (the default simplified model writes no
//! per-contact tangent impulse), `contact_recycling = false` (recycled
//! contacts keep frozen points and normals), CCD off (`max_ccd_substeps = 0`),
//! default contact softness. Contact force on the object from fingertip k =
//! (Σ over the solver contacts of normal and tangent impulses) / dt — rapier
//! ≥ 0.35.2 stores step-total impulses (notes §5).


use mechanics::arms::PlanarRr;
use mechanics::hand::{Grasp, HandError, TwoFingerHand};
use mechanics::parallel::{wrap_angle, Branch, PlanarPose};
use nalgebra::{Vector2, Vector3, Vector4};
use rapier3d_f64::prelude::*;
use rapier3d_f64::utils::OrthonormalBasis;

use crate::error::SimError;

/// Engine settings and the physical parts the analytic hand model does not
/// carry (link masses, fingertip size) of the twin (§7.2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GripperOptions {
    /// Physics (and control) time step \[s\].
    pub dt: f64,
    /// rapier substeps per step (`num_solver_iterations`), ≥ 1.
    pub substeps: usize,
    /// Fingertip ball radius ρ \[m\].
    pub tip_radius: f64,
    /// Masses of link 1 and link 2 of each finger \[kg\] (uniform rods).
    pub link_masses: [f64; 2],
}

impl Default for GripperOptions {
    /// dt = 1 ms, 4 substeps, ρ = 5 mm, links 30 g and 20 g.
    fn default() -> Self {
        GripperOptions { dt: 1e-3, substeps: 4, tip_radius: 0.005, link_masses: [0.03, 0.02] }
    }
}

impl GripperOptions {
    /// The analytic dynamics of finger k (§6.3 [`PlanarRr`], base at its origin):
    /// lengths from the model, uniform-rod links of [`Self::link_masses`], gravity
    /// magnitude −g_y of the model.
    pub fn finger_dynamics(&self, model: &TwoFingerHand, k: usize) -> PlanarRr {
        let f = &model.fingers[k];
        let [m1, m2] = self.link_masses;
        PlanarRr {
            l1: f.l1,
            l2: f.l2,
            m1,
            m2,
            lg1: 0.5 * f.l1,
            lg2: 0.5 * f.l2,
            i1: m1 * f.l1 * f.l1 / 12.0,
            i2: m2 * f.l2 * f.l2 / 12.0,
            gravity: -model.gravity.y,
        }
    }
}

/// One fingertip contact read back from the engine (§7.2 conventions: force
/// **on the object by finger k**, Σ0, normal nₖ from the tip centre into the object).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactReading {
    /// Contact force on the object, in-plane components \[N\].
    pub force: Vector2<f64>,
    /// Out-of-plane component of that force \[N\] (0 for an exactly planar contact).
    pub force_z: f64,
    /// Normal component f_n = f · n \[N\] (> 0 pushes into the object), n the solver's contact normal.
    pub normal: f64,
    /// Tangential component f_t = f · t, t = e_z × n \[N\].
    pub tangential: f64,
    /// Whether the solver used at least one contact point with this fingertip in the last step.
    pub active: bool,
}

/// A rapier world holding the two-finger hand, its object and the pedestal (module doc).
pub struct GripperWorld {
    model: TwoFingerHand,
    opts: GripperOptions,
    world: PhysicsWorld,
    links: [[RigidBodyHandle; 2]; 2],
    joints: [[MultibodyJointHandle; 2]; 2],
    dof: [[usize; 2]; 2],
    tips: [ColliderHandle; 2],
    object: RigidBodyHandle,
    object_collider: ColliderHandle,
    pedestal_collider: Option<ColliderHandle>,
    time: f64,
    phi: f64,
    /// External force on the object held by [`crate::rig::Plant::step`] \[N\].
    load: Vector2<f64>,
    /// Finger torques of the last step [N·m].
    applied: [f64; 4],
}

fn revolute_z(anchor1: Vector, anchor2: Vector) -> GenericJoint {
    // Free DoF = joint frame's local X; rotate X onto z.
    let r = Rotation::from_rotation_arc(Vector::X, Vector::Z);
    GenericJointBuilder::new(JointAxesMask::LOCKED_REVOLUTE_AXES)
        .local_frame1(Pose::from_parts(anchor1, r))
        .local_frame2(Pose::from_parts(anchor2, r))
        .contacts_enabled(false)
        .build()
}

fn rod_mp(l: f64, m: f64) -> MassProperties {
    let izz = m * l * l / 12.0;
    // Out-of-plane moments: positive placeholders satisfying the triangle inequality.
    MassProperties::new(Vector::new(0.5 * l, 0.0, 0.0), m, Vector::new(0.5 * izz, 0.5 * izz + 1e-12, izz))
}

const OBJECT_GROUP: Group = Group::GROUP_1;
const TIP_GROUP: Group = Group::GROUP_2;
const PEDESTAL_GROUP: Group = Group::GROUP_3;

impl GripperWorld {
    /// Builds the twin of `model` with the object centre at `object_centre` \[m\]
    /// (at rest, φ = 0), the fingers at joint angles `finger_q` \[rad\] at rest, and
    /// a pedestal under the object when `pedestal` is true. Errors: invalid
    /// options or model, in-plane gravity with an x component (the finger
    /// dynamics is the textbook −y form), the engine refusing a joint.
    pub fn new(
        model: &TwoFingerHand,
        opts: GripperOptions,
        object_centre: Vector2<f64>,
        finger_q: [[f64; 2]; 2],
        pedestal: bool,
    ) -> Result<GripperWorld, SimError> {
        if !(opts.dt.is_finite() && opts.dt > 0.0) {
            return Err(SimError::InvalidOption { name: "dt", value: opts.dt, rule: "must be > 0" });
        }
        if opts.substeps == 0 {
            return Err(SimError::InvalidOption { name: "substeps", value: 0.0, rule: "must be ≥ 1" });
        }
        if !(opts.tip_radius.is_finite() && opts.tip_radius > 0.0) {
            return Err(SimError::InvalidOption { name: "tip_radius", value: opts.tip_radius, rule: "must be > 0" });
        }
        for (i, &m) in opts.link_masses.iter().enumerate() {
            if !(m.is_finite() && m > 0.0) {
                return Err(SimError::UnrealisableBody { link: i + 1, reason: format!("finger link mass {m} kg: the engine needs m > 0") });
            }
        }
        if model.gravity.x != 0.0 {
            return Err(SimError::InvalidOption { name: "gravity x", value: model.gravity.x, rule: "the hand twin needs gravity along −y (or none)" });
        }
        model.validate().map_err(|e| SimError::Model { what: "two-finger hand", reason: e.to_string() })?;

        let gravity = Vector3::new(model.gravity.x, model.gravity.y, 0.0);
        let mut world = crate::arm::physics_world(&gravity, opts.dt, opts.substeps);

        let rejected = |j: usize| SimError::JointRejected { joint: j, reason: "loop or second parent" };
        let mut links = [[RigidBodyHandle::invalid(); 2]; 2];
        let mut joints = Vec::with_capacity(4);
        let mut tips = [ColliderHandle::invalid(); 2];
        for (k, f) in model.fingers.iter().enumerate() {
            let base = world.insert_body(RigidBodyBuilder::fixed().translation(Vector::new(f.base.x, f.base.y, 0.0)));
            let dynamic = |mp: MassProperties| RigidBodyBuilder::dynamic().additional_mass_properties(mp).can_sleep(false);
            let l1 = world.insert_body(dynamic(rod_mp(f.l1, opts.link_masses[0])));
            let l2 = world.insert_body(dynamic(rod_mp(f.l2, opts.link_masses[1])));
            tips[k] = world.insert_collider(
                ColliderBuilder::ball(opts.tip_radius)
                    .translation(Vector::new(f.l2, 0.0, 0.0))
                    .density(0.0)
                    .friction(model.mu)
                    .restitution(0.0)
                    .collision_groups(InteractionGroups::new(TIP_GROUP, OBJECT_GROUP, InteractionTestMode::And)),
                Some(l2),
            );
            let j1 = world.multibody_joints.insert(base, l1, revolute_z(Vector::ZERO, Vector::ZERO), true).ok_or(rejected(2 * k + 1))?;
            let j2 = world
                .multibody_joints
                .insert(l1, l2, revolute_z(Vector::new(f.l1, 0.0, 0.0), Vector::ZERO), true)
                .ok_or(rejected(2 * k + 2))?;
            links[k] = [l1, l2];
            joints.push([j1, j2]);
        }
        let joints: [[MultibodyJointHandle; 2]; 2] = [joints[0], joints[1]];
        let ob = &model.object;
        let object = world.insert_body(
            RigidBodyBuilder::dynamic()
                .translation(Vector::new(object_centre.x, object_centre.y, 0.0))
                .additional_mass_properties(MassProperties::new(
                    Vector::ZERO,
                    ob.mass,
                    Vector::new(0.5 * ob.inertia, 0.5 * ob.inertia + 1e-12, ob.inertia),
                ))
                .can_sleep(false),
        );
        // Planar guide (module doc): an impulse joint to the ground locking z and
        // the rotations about x and y — not `locked_axes`, with which rapier's
        // multibody contacts lose their friction.
        let ground = world.insert_body(RigidBodyBuilder::fixed().translation(Vector::new(object_centre.x, object_centre.y, 0.0)));
        let guide = GenericJointBuilder::new(JointAxesMask::LIN_Z | JointAxesMask::ANG_X | JointAxesMask::ANG_Y)
            .contacts_enabled(false)
            .build();
        world.impulse_joints.insert(ground, object, guide, true);
        let object_collider = world.insert_collider(
            ColliderBuilder::ball(ob.radius)
                .density(0.0)
                .friction(model.mu)
                .restitution(0.0)
                .collision_groups(InteractionGroups::new(OBJECT_GROUP, TIP_GROUP | PEDESTAL_GROUP, InteractionTestMode::And)),
            Some(object),
        );
        let pedestal_collider = pedestal.then(|| {
            let (hw, hh) = (0.5 * ob.radius, 0.02);
            let top = object_centre.y - ob.radius;
            let body = world.insert_body(RigidBodyBuilder::fixed().translation(Vector::new(object_centre.x, top - hh, 0.0)));
            world.insert_collider(
                ColliderBuilder::cuboid(hw, hh, 0.02)
                    .friction(model.mu)
                    .restitution(0.0)
                    .collision_groups(InteractionGroups::new(PEDESTAL_GROUP, OBJECT_GROUP, InteractionTestMode::And)),
                Some(body),
            )
        });
        let mut dof = [[0; 2]; 2];
        for k in 0..2 {
            let (mb, _) = world.multibody_joints.get_mut(joints[k][0]).expect("joint exists");
            mb.forward_kinematics(&world.bodies, true);
            mb.damping_mut().fill(0.0);
            mb.set_self_contacts_enabled(false);
            for j in 0..2 {
                let (mb, id) = world.multibody_joints.get_mut(joints[k][j]).expect("joint exists");
                let link = mb.link_mut(id).expect("link exists");
                let dq = finger_q[k][j] - link.joint().coords()[3];
                link.joint.apply_displacement(&[dq]);
                dof[k][j] = mb.link(id).expect("link exists").assembly_id();
                mb.generalized_velocity_mut()[dof[k][j]] = 0.0;
            }
            let (mb, _) = world.multibody_joints.get_mut(joints[k][0]).expect("joint exists");
            mb.forward_kinematics(&world.bodies, false);
            mb.update_rigid_bodies(&mut world.bodies, true);
        }
        Ok(GripperWorld {
            model: model.clone(),
            opts,
            world,
            links,
            joints,
            dof,
            tips,
            object,
            object_collider,
            pedestal_collider,
            time: 0.0,
            phi: 0.0,
            load: Vector2::zeros(),
            applied: [0.0; 4],
        })
    }

    /// The analytic model this twin was built from.
    pub fn model(&self) -> &TwoFingerHand {
        &self.model
    }

    /// The options it was built with.
    pub fn options(&self) -> &GripperOptions {
        &self.opts
    }

    /// Simulated time \[s\].
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Physics step \[s\].
    pub fn dt(&self) -> f64 {
        self.world.integration_parameters.dt
    }

    /// Measured joint angles of finger k, [q1, q2] \[rad\] (unwrapped joint coordinates).
    pub fn finger_q(&self, k: usize) -> [f64; 2] {
        [0, 1].map(|j| {
            let (mb, id) = self.world.multibody_joints.get(self.joints[k][j]).expect("joint exists");
            mb.link(id).expect("link exists").joint().coords()[3]
        })
    }

    /// Measured joint rates of finger k [rad/s] (generalised velocities, final after the step).
    pub fn finger_qd(&self, k: usize) -> [f64; 2] {
        let (mb, _) = self.world.multibody_joints.get(self.joints[k][0]).expect("joint exists");
        let v = mb.generalized_velocity();
        [v[self.dof[k][0]], v[self.dof[k][1]]]
    }

    /// Fingertip (ball) centres from the engine's link-2 poses, Σ0 \[m\].
    pub fn tip_centres(&self) -> [Vector2<f64>; 2] {
        [0, 1].map(|k| {
            let p = self.world.bodies[self.links[k][1]].position().transform_point(Vector::new(self.model.fingers[k].l2, 0.0, 0.0));
            Vector2::new(p.x, p.y)
        })
    }

    /// Elbow positions (joint 2) from the engine's link-2 poses, Σ0 \[m\].
    pub fn elbows(&self) -> [Vector2<f64>; 2] {
        [0, 1].map(|k| {
            let p = self.world.bodies[self.links[k][1]].position().translation;
            Vector2::new(p.x, p.y)
        })
    }

    /// Measured object pose (x, y, φ) [m, m, rad], φ unwrapped continuously.
    pub fn object_pose(&self) -> PlanarPose {
        let p = self.world.bodies[self.object].position();
        let xa = p.rotation * Vector::X;
        PlanarPose::new(p.translation.x, p.translation.y, self.phi + wrap_angle(xa.y.atan2(xa.x) - self.phi))
    }

    /// Measured object velocity (ẋ, ẏ, φ̇) [m/s, m/s, rad/s].
    pub fn object_velocity(&self) -> Vector3<f64> {
        let b = &self.world.bodies[self.object];
        Vector3::new(b.linvel().x, b.linvel().y, b.angvel().z)
    }

    /// Out-of-plane deviation of the object: (|z| \[m\], tilt of its z axis \[rad\]).
    pub fn object_out_of_plane(&self) -> (f64, f64) {
        let p = self.world.bodies[self.object].position();
        let n = p.rotation * Vector::Z;
        (p.translation.z.abs(), (n.x * n.x + n.y * n.y).sqrt().min(1.0).asin())
    }

    /// Force on the object from collider `other` over the last step \[N\] (Σ0, 3D),
    /// the solver's contact normal into the object (zero when none) and whether
    /// any solver contact was active. Allocation-free.
    fn force_on_object(&self, other: ColliderHandle) -> (Vector, Vector, bool) {
        let Some(pair) = self.world.narrow_phase.contact_pair(self.object_collider, other) else { return (Vector::ZERO, Vector::ZERO, false) };
        let object_is_1 = pair.collider1 == self.object_collider;
        let mut imp1 = Vector::ZERO;
        let mut normal_into_object = Vector::ZERO;
        let mut active = false;
        for man in pair.solver_manifolds() {
            // manifold normal: from collider 1 to collider 2; body 2 is pushed along it.
            normal_into_object = if object_is_1 { -man.data.normal } else { man.data.normal };
            // Body 1 receives impulse·(−n) + t1·λt.x + t2·λt.y (notes §5; tangent
            // basis = orthonormal_vector of −n, as in the solver).
            let d1 = -man.data.normal;
            let t1 = d1.orthonormal_vector();
            let t2 = d1.cross(t1);
            for sc in man.data.solver_contacts.iter() {
                let c = &man.points[sc.contact_indices()[0] as usize].data;
                imp1 += d1 * c.impulse + t1 * c.tangent_impulse.x + t2 * c.tangent_impulse.y;
                active = true;
            }
        }
        let on_object = if object_is_1 { imp1 } else { -imp1 };
        (on_object / self.dt(), normal_into_object, active)
    }

    /// Contact forces of both fingertips on the object over the last step
    /// (impulses / dt), decomposed along the normal the solver used in that
    /// step (the manifold normal, into the object; without an active contact the
    /// current geometric normal (object centre − tip centre)/|·|) and the
    /// tangent e_z × n. Allocation-free.
    pub fn contact_forces(&self) -> [ContactReading; 2] {
        let o = self.object_pose().position();
        let tips = self.tip_centres();
        [0, 1].map(|k| {
            let (f, ns, active) = self.force_on_object(self.tips[k]);
            let d = o - tips[k];
            let n = if active && ns.x.hypot(ns.y) > 0.5 { Vector2::new(ns.x, ns.y).normalize() } else { d / d.norm() };
            let t = Vector2::new(-n.y, n.x);
            let fp = Vector2::new(f.x, f.y);
            ContactReading { force: fp, force_z: f.z, normal: fp.dot(&n), tangential: fp.dot(&t), active }
        })
    }

    /// Force of the pedestal on the object over the last step \[N\] (zero without a pedestal).
    pub fn pedestal_force(&self) -> Vector2<f64> {
        match self.pedestal_collider {
            Some(c) => {
                let (f, _, _) = self.force_on_object(c);
                Vector2::new(f.x, f.y)
            }
            None => Vector2::zeros(),
        }
    }

    /// One physics step with finger joint torques `tau` = [finger 0 q1, q2,
    /// finger 1 q1, q2] [N·m] (generalised forces, module doc) and an external force
    /// `load` \[N\] on the object at its centre, both held over the step and
    /// cleared before the next. Errors if the state becomes non-finite.
    pub fn step(&mut self, tau: &Vector4<f64>, load: &Vector2<f64>) -> Result<(), SimError> {
        self.applied = [tau[0], tau[1], tau[2], tau[3]];
        for k in 0..2 {
            for j in 0..2 {
                let (mb, _) = self.world.multibody_joints.get_mut(self.joints[k][j]).expect("joint exists");
                mb.joint_forces_mut()[self.dof[k][j]] = tau[2 * k + j];
            }
        }
        let b = &mut self.world.bodies[self.object];
        b.reset_forces(false);
        b.reset_torques(false);
        b.add_force(Vector::new(load.x, load.y, 0.0), true);
        self.world.step();
        self.time += self.dt();
        self.phi = self.object_pose().phi;
        let v = self.object_velocity();
        let finite = v.iter().all(|x| x.is_finite()) && (0..2).all(|k| self.finger_qd(k).iter().all(|x| x.is_finite()));
        if !finite {
            return Err(SimError::Diverged { time: self.time, what: "hand or object velocity is not finite".into() });
        }
        Ok(())
    }

    /// Sets the external force on the object centre \[N\] that the
    /// [`crate::rig::Plant`] steps hold (zero until set).
    pub fn set_object_load(&mut self, load: Vector2<f64>) {
        self.load = load;
    }

    /// The underlying rapier world (read-only).
    pub fn physics(&self) -> &PhysicsWorld {
        &self.world
    }
}

/// The model's nominal grasp for an object centred at `centre`: antipodal on
/// the horizontal (contacts at 180° and 0°), fingertip ball centres ρ outside the
/// rim, elbows outside ([`Branch::Plus`], [`Branch::Minus`]) — the ghost of the
/// frames. Errors when a fingertip cannot reach.
pub fn nominal_grasp_round_tips(model: &TwoFingerHand, centre: Vector2<f64>, tip_radius: f64) -> Result<Grasp, HandError> {
    let mut big = model.clone();
    big.object.radius += tip_radius;
    let g = big.grasp_disk(centre, [std::f64::consts::PI, 0.0], [Branch::Plus, Branch::Minus])?;
    let tips = [g.contacts[0].point, g.contacts[1].point];
    Ok(model.grasp_from_tips(centre, &tips, g.finger_q))
}


/// §1 the gripper as the hardware chain sees it: its four finger joints
/// (finger 0 q1, q2, finger 1 q1, q2) \[rad\], torques [N·m]; each step holds
/// the object load of [`GripperWorld::set_object_load`].
impl crate::rig::Plant for GripperWorld {
    fn dof(&self) -> usize {
        4
    }
    fn dt(&self) -> f64 {
        GripperWorld::dt(self)
    }
    fn time(&self) -> f64 {
        GripperWorld::time(self)
    }
    fn joint_positions(&self, q: &mut [f64]) {
        for f in 0..2 {
            q[2 * f..2 * f + 2].copy_from_slice(&self.finger_q(f));
        }
    }
    fn joint_velocities(&self, qd: &mut [f64]) {
        for f in 0..2 {
            qd[2 * f..2 * f + 2].copy_from_slice(&self.finger_qd(f));
        }
    }
    fn step(&mut self, effort: &[f64]) -> Result<(), SimError> {
        if effort.len() != 4 {
            return Err(SimError::WrongLength { what: "finger torques", got: effort.len(), expected: 4 });
        }
        let load = self.load;
        GripperWorld::step(self, &Vector4::from_column_slice(effort), &load)
    }
    fn applied_efforts(&self) -> &[f64] {
        &self.applied
    }
}
