//! Conventions shared by every module (SPEC "Conventions"), defined once here.
//!
//! - SI units (m, kg, s, N, N·m), angles in radians.
//! - Right-handed frames: Σ0 base, Σi frame of link i (after joint i), Σe hand.
//! - Planar arms move in the x–y plane of Σ0 with joint axes along +z; the
//!   textbook default is a **vertical** plane with gravity (0, −g, 0).
//! - Spatial arms: z up, gravity (0, 0, −g).
//! - Jacobian rows are ordered [v; ω] (linear first), base-frame axes unless the
//!   function name says otherwise.
//! - Joint variables q: angle for revolute joints, displacement for prismatic.

/// Standard gravitational acceleration g [m/s²] used by the builtin models.
pub const STANDARD_GRAVITY: f64 = 9.81;
