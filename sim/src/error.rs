//! Typed errors of the simulation crate.

use thiserror::Error;

/// Why a simulation could not be built or continued.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SimError {
    /// An environment object cannot be built in the engine.
    #[error("environment object: {reason}")]
    InvalidObject {
        /// What is wrong.
        reason: String,
    },
    /// A link's collision geometry cannot be built in the engine.
    #[error("link {link} geometry: {reason}")]
    Geometry {
        /// Link index (1-based).
        link: usize,
        /// What is wrong.
        reason: String,
    },
    /// The model cannot be represented as a rigid body in the engine.
    #[error("link {link}: {reason}")]
    UnrealisableBody {
        /// Link index (1-based, as in the textbook).
        link: usize,
        /// What is wrong and how to fix it.
        reason: String,
    },
    /// The engine refused a joint (e.g. a loop in a serial chain).
    #[error("joint {joint}: the engine refused it ({reason})")]
    JointRejected {
        /// Joint index (1-based).
        joint: usize,
        /// Why.
        reason: &'static str,
    },
    /// A vector argument has the wrong length.
    #[error("{what} has {got} entries, expected {expected}")]
    WrongLength {
        /// Which argument.
        what: &'static str,
        /// Its length.
        got: usize,
        /// Expected length.
        expected: usize,
    },
    /// An option is out of range (e.g. dt ≤ 0).
    #[error("{name} = {value}: {rule}")]
    InvalidOption {
        /// Option name.
        name: &'static str,
        /// Its value.
        value: f64,
        /// The rule it breaks.
        rule: &'static str,
    },
    /// The state became non-finite or exceeded a sanity bound.
    #[error("simulation diverged at t = {time} s: {what}; reduce dt or the gains")]
    Diverged {
        /// Simulated time \[s\].
        time: f64,
        /// What went non-finite.
        what: String,
    },
    /// The analytic model refused a call or a rebuild.
    #[error("{what}: {reason}")]
    Model {
        /// Which operation.
        what: &'static str,
        /// The model's error message.
        reason: String,
    },
}
