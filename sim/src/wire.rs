//! §7.3 physics twin of a planar wire-driven body
//! ([`mechanics::wire::WireMechanism`]): the engine world, the wire forces and
//! the measurements. Physics only; the figure-eight loop is in
//! `scenes/src/loops/wire.rs`.
//!
//! # Model in the engine
//! One dynamic rigid body in the world x–y plane (Σ0 = world, z the plane
//! normal), frame at its centre of mass, mass and in-plane inertia I_zz set
//! exactly from the model (no collider; out-of-plane moments are positive
//! placeholders), motion locked to the plane with rapier's locked axes
//! (translation z, rotations x and y), no damping, no sleeping, in-plane
//! gravity from the model. Wire i is a **unilateral** force, re-applied every
//! step (notes/rapier-0.36.md §6): tension max(tᵢ, 0) \[N\] along the *current*
//! direction uᵢ = (Aᵢ − Pᵢ)/|Aᵢ − Pᵢ| from its attachment point Pᵢ to its anchor
//! Aᵢ, applied at Pᵢ — a wire can pull, never push. The force is held over the
//! step (zero-order hold).


use mechanics::parallel::PlanarPose;
use mechanics::wire::WireMechanism;
use nalgebra::{Vector2, Vector3};
use rapier3d_f64::prelude::*;

use crate::error::SimError;

/// Everything a renderer needs to draw the wire mechanism at one instant, in
/// world (Σ0) coordinates: wire i is the segment `attachments[i]` → `anchors[i]`,
/// to be coloured by `tensions[i]`.
#[derive(Debug, Clone, PartialEq)]
pub struct WireDrawState {
    /// Anchors Aᵢ \[m\].
    pub anchors: Vec<Vector2<f64>>,
    /// Attachment points Pᵢ on the measured body \[m\].
    pub attachments: Vec<Vector2<f64>>,
    /// Tensions applied during the last step \[N\] (≥ 0).
    pub tensions: Vec<f64>,
    /// Measured body pose.
    pub pose: PlanarPose,
}

/// A rapier world holding the wire-driven body (module doc).
pub struct WireWorld {
    model: WireMechanism,
    world: PhysicsWorld,
    body: RigidBodyHandle,
    applied: Vec<f64>,
    time: f64,
    phi: f64,
}

impl WireWorld {
    /// Builds the twin of `model` with the body at `pose` and velocity
    /// `pose_dot` [m/s, m/s, rad/s], physics step `dt` \[s\] (one substep: a
    /// free body needs no more).
    pub fn new(model: &WireMechanism, dt: f64, pose: &PlanarPose, pose_dot: &Vector3<f64>) -> Result<WireWorld, SimError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(SimError::InvalidOption { name: "dt", value: dt, rule: "must be > 0" });
        }
        let g = model.gravity();
        let mut world = crate::arm::physics_world(&Vector3::new(g.x, g.y, 0.0), dt, 1);
        let i = model.inertia();
        let mp = MassProperties::new(Vector::ZERO, model.mass(), Vector::new(0.5 * i, 0.5 * i + 1e-12, i));
        let body = world.insert_body(
            RigidBodyBuilder::dynamic()
                .translation(Vector::new(pose.x, pose.y, 0.0))
                .rotation(Vector::new(0.0, 0.0, pose.phi))
                .linvel(Vector::new(pose_dot[0], pose_dot[1], 0.0))
                .angvel(Vector::new(0.0, 0.0, pose_dot[2]))
                .additional_mass_properties(mp)
                .locked_axes(LockedAxes::TRANSLATION_LOCKED_Z | LockedAxes::ROTATION_LOCKED_X | LockedAxes::ROTATION_LOCKED_Y)
                .allow_fast_rotation(true)
                .can_sleep(false),
        );
        Ok(WireWorld { model: model.clone(), world, body, applied: vec![0.0; model.num_wires()], time: 0.0, phi: pose.phi })
    }

    /// §8.3 viscous damping of the body (rapier's implicit linear and angular
    /// damping rates [1/s], velocity scaled by 1/(1 + dt·rate) each step) — for
    /// settling to an equilibrium in a stiffness measurement; it changes no
    /// equilibrium. Zero by default (the §7.3 twin is undamped).
    pub fn set_damping(&mut self, linear: f64, angular: f64) {
        let b = &mut self.world.bodies[self.body];
        b.set_linear_damping(linear);
        b.set_angular_damping(angular);
    }

    /// §8.3 holds (`true`) or frees the body's rotation about z (rapier locked
    /// axes; the in-plane lock stays), e.g. to measure the translation block of
    /// the stiffness where the rotation alone is unstable at fixed tensions.
    pub fn hold_rotation(&mut self, hold: bool) {
        let mut axes = LockedAxes::TRANSLATION_LOCKED_Z | LockedAxes::ROTATION_LOCKED_X | LockedAxes::ROTATION_LOCKED_Y;
        if hold {
            axes |= LockedAxes::ROTATION_LOCKED_Z;
        }
        let b = &mut self.world.bodies[self.body];
        b.set_angvel(Vector::ZERO, true);
        b.set_locked_axes(axes, true);
    }

    /// The analytic model this twin was built from.
    pub fn model(&self) -> &WireMechanism {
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

    /// Measured body pose (x, y, φ) in Σ0 [m, m, rad], φ unwrapped continuously.
    pub fn pose(&self) -> PlanarPose {
        let p = self.world.bodies[self.body].position();
        let xa = p.rotation * Vector::X;
        PlanarPose::new(p.translation.x, p.translation.y, self.phi + mechanics::parallel::wrap_angle(xa.y.atan2(xa.x) - self.phi))
    }

    /// Measured body velocity (ẋ, ẏ, φ̇) [m/s, m/s, rad/s].
    pub fn velocity(&self) -> Vector3<f64> {
        let b = &self.world.bodies[self.body];
        Vector3::new(b.linvel().x, b.linvel().y, b.angvel().z)
    }

    /// Out-of-plane deviation: (|z| \[m\], tilt of the body normal from z \[rad\]).
    pub fn out_of_plane(&self) -> (f64, f64) {
        let p = self.world.bodies[self.body].position();
        let n = p.rotation * Vector::Z;
        (p.translation.z.abs(), (n.x * n.x + n.y * n.y).sqrt().min(1.0).asin())
    }

    /// Attachment points Pᵢ of the measured body in Σ0 \[m\].
    pub fn attachments(&self) -> Vec<Vector2<f64>> {
        let p = self.world.bodies[self.body].position();
        self.model
            .wires()
            .iter()
            .map(|w| {
                let q = p.transform_point(Vector::new(w.attachment.x, w.attachment.y, 0.0));
                Vector2::new(q.x, q.y)
            })
            .collect()
    }

    /// Current wire lengths |Aᵢ − Pᵢ| \[m\] of the simulated body.
    pub fn wire_lengths(&self) -> Vec<f64> {
        let mut l = vec![0.0; self.model.num_wires()];
        self.wire_lengths_into(&mut l);
        l
    }

    /// [`Self::wire_lengths`] into `out` (one entry per wire), without allocating.
    pub fn wire_lengths_into(&self, out: &mut [f64]) {
        let p = self.world.bodies[self.body].position();
        for (o, w) in out.iter_mut().zip(self.model.wires()) {
            let q = p.transform_point(Vector::new(w.attachment.x, w.attachment.y, 0.0));
            *o = (w.anchor - Vector2::new(q.x, q.y)).norm();
        }
    }

    /// Tensions applied during the last step \[N\] (each ≥ 0).
    pub fn applied_tensions(&self) -> &[f64] {
        &self.applied
    }

    /// Drawable state in world coordinates (see [`WireDrawState`]).
    pub fn draw_state(&self) -> WireDrawState {
        WireDrawState {
            anchors: self.model.wires().iter().map(|w| w.anchor).collect(),
            attachments: self.attachments(),
            tensions: self.applied.clone(),
            pose: self.pose(),
        }
    }

    /// One physics step with commanded tensions \[N\], one per wire. Each wire
    /// applies max(tᵢ, 0) along its current direction (never a push); the
    /// applied values are returned by [`Self::applied_tensions`].
    pub fn step(&mut self, tensions: &[f64]) -> Result<(), SimError> {
        self.step_with_wrench(tensions, &Vector3::zeros())
    }

    /// §8.3 one physics step with commanded tensions (as [`Self::step`]) plus an
    /// external wrench `push` = (fₓ \[N\], f_y \[N\], n [N·m]) on the body, about its
    /// centre of mass, Σ0 axes (a known small push for a stiffness measurement).
    pub fn step_with_wrench(&mut self, tensions: &[f64], push: &Vector3<f64>) -> Result<(), SimError> {
        let m = self.model.num_wires();
        if tensions.len() != m {
            return Err(SimError::WrongLength { what: "tensions", got: tensions.len(), expected: m });
        }
        let b = &mut self.world.bodies[self.body];
        let pose = *b.position();
        let com = pose.translation;
        b.reset_forces(false);
        b.reset_torques(false);
        for (i, w) in self.model.wires().iter().enumerate() {
            // Attachment point Pᵢ (as `attachments()`, without allocating per step).
            let q = pose.transform_point(Vector::new(w.attachment.x, w.attachment.y, 0.0));
            let att_i = Vector2::new(q.x, q.y);
            let d = w.anchor - att_i;
            let u = d / d.norm();
            let t = if tensions[i].is_finite() { tensions[i].max(0.0) } else { 0.0 };
            self.applied[i] = t;
            // Force at the COM plus its moment about the COM, computed here from
            // the current pose (add_force_at_point would use the body's cached
            // world COM, stale before the first step).
            let f = Vector::new(u.x * t, u.y * t, 0.0);
            let r = Vector::new(att_i.x - com.x, att_i.y - com.y, 0.0);
            b.add_force(f, true);
            b.add_torque(r.cross(f), true);
        }
        b.add_force(Vector::new(push[0], push[1], 0.0), true);
        b.add_torque(Vector::new(0.0, 0.0, push[2]), true);
        self.world.step();
        self.time += self.dt();
        self.phi = self.pose().phi;
        let v = self.velocity();
        if !v.iter().all(|x| x.is_finite()) {
            return Err(SimError::Diverged { time: self.time, what: "wire body velocity is not finite".into() });
        }
        Ok(())
    }
}


/// §1 the wire body as the hardware chain sees it: one joint per winch, its
/// variable the wire length lᵢ \[m\] (rate l̇ = −Wᵀẋ [m/s]), its effort the
/// wire tension \[N\] (applied as max(t, 0)). A tension pulls along −∇l, so
/// the rig's metered `Work::torque` = Σ t Δl is minus the wires' work on the
/// body (sim/tests/plants.rs closes ΔE = −Σ t Δl).
impl crate::rig::Plant for WireWorld {
    fn dof(&self) -> usize {
        self.model.num_wires()
    }
    fn dt(&self) -> f64 {
        WireWorld::dt(self)
    }
    fn time(&self) -> f64 {
        WireWorld::time(self)
    }
    fn joint_positions(&self, q: &mut [f64]) {
        self.wire_lengths_into(q);
    }
    fn joint_velocities(&self, qd: &mut [f64]) {
        self.model.length_rates(&self.pose(), &self.velocity(), qd);
    }
    fn step(&mut self, effort: &[f64]) -> Result<(), SimError> {
        WireWorld::step(self, effort)
    }
    fn applied_efforts(&self) -> &[f64] {
        &self.applied
    }
}
