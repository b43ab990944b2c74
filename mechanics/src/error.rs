//! Typed errors of the analytic library.

use thiserror::Error;

/// An error in a model's parameters or in the arguments given to it.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ModelError {
    /// A parameter breaks a physical rule (e.g. a negative mass).
    #[error("{name} = {value}: {rule}")]
    InvalidParameter {
        /// Parameter name as the user wrote it (e.g. `m2`).
        name: String,
        /// The offending value.
        value: f64,
        /// The rule it breaks, phrased as the fix (e.g. "mass must be > 0").
        rule: &'static str,
    },
    /// A vector argument has the wrong length.
    #[error("{what} has {got} entries, expected {expected}")]
    WrongLength {
        /// Which argument (e.g. `q`).
        what: &'static str,
        /// Its length.
        got: usize,
        /// The model's expected length.
        expected: usize,
    },
    /// A matrix that must be inverted is singular (e.g. M(q) not positive definite).
    #[error("{0} is singular or not positive definite")]
    Singular(&'static str),
    /// A target the mechanism cannot reach (e.g. a Delta platform position
    /// outside every leg's reach, or active angles no platform closes).
    #[error("{target} is unreachable: {reason}")]
    Unreachable {
        /// The target as the user gave it, with its unit (e.g. `Delta platform position (0, 0, -2) m`).
        target: String,
        /// Why, with the numbers (e.g. which leg falls short and by how much).
        reason: String,
    },
}

/// Checks that `value` is finite and strictly positive.
pub(crate) fn positive(name: &str, value: f64) -> Result<(), ModelError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(ModelError::InvalidParameter { name: name.to_string(), value, rule: "must be a finite number > 0" })
    }
}

/// Checks that `value` is finite and ≥ 0.
pub(crate) fn non_negative(name: &str, value: f64) -> Result<(), ModelError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(ModelError::InvalidParameter { name: name.to_string(), value, rule: "must be a finite number >= 0" })
    }
}

/// Checks that `value` is finite.
pub(crate) fn finite(name: &str, value: f64) -> Result<(), ModelError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(ModelError::InvalidParameter { name: name.to_string(), value, rule: "must be a finite number" })
    }
}
