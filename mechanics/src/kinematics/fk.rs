//! §3.1 forward kinematics: the hand frame Σe = base · A1(q1) ⋯ An(qn) · tool
//! and every link frame Σi, in the reference frame. Allocation-free.

use crate::chain::{Data, Model};
use crate::error::ModelError;
use crate::transforms::Transform;

/// §3.1 hand pose Σe = base · A1 ⋯ An · tool in the reference frame (no
/// workspace needed, allocates nothing). Checks only the length of `q`.
#[inline]
pub fn fk_hand(model: &Model, q: &[f64]) -> Result<Transform, ModelError> {
    model.check_q("q", q)?;
    let mut t = *model.base();
    for (step, &qi) in model.steps.iter().zip(q) {
        step.apply(&mut t, qi);
    }
    Ok(t * *model.tool())
}

/// §3.1 forward kinematics of every frame: writes `data.frames` (Σ0…Σn),
/// `data.hand` (Σe) and the joint axes/points used by the Jacobians.
#[inline]
pub fn fk_all(model: &Model, data: &mut Data, q: &[f64]) -> Result<(), ModelError> {
    model.check_q("q", q)?;
    let mut t = *model.base();
    data.frames[0] = t;
    for (i, (step, &qi)) in model.steps.iter().zip(q).enumerate() {
        let (axis, point) = step.apply(&mut t, qi);
        data.joint_axes[i] = axis;
        data.joint_points[i] = point;
        data.frames[i + 1] = t;
    }
    data.hand = t * *model.tool();
    Ok(())
}

impl Model {
    /// §3.1 hand pose for `q` (teaching form of [`fk_hand`]).
    pub fn fkine(&self, q: &[f64]) -> Result<Transform, ModelError> {
        fk_hand(self, q)
    }

    /// §3.1 every link frame Σ0…Σn followed by the hand Σe (allocates; see
    /// [`fk_all`] for the workspace form).
    pub fn fkine_all(&self, q: &[f64]) -> Result<Vec<Transform>, ModelError> {
        let mut data = Data::new(self);
        fk_all(self, &mut data, q)?;
        let mut frames = data.frames;
        frames.push(data.hand);
        Ok(frames)
    }
}
