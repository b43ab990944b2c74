//! §3.1 serial-chain models: joints (standard DH, modified DH or origin +
//! axis), the immutable [`Model`], the per-call workspace [`Data`], and the
//! SPEC reference mechanisms in [`builtins`].

pub mod builtins;
pub mod joint;
pub mod model;

pub use joint::{Frame, Friction, Geometry, Inertial, Joint, JointKind, LinkGeometry, Limits, LockedJoint, Placement, Visual};
pub use model::{Data, Model, ModelBuilder};
