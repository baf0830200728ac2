//! Why a formulation could not compute the accelerations.

use std::fmt;

/// Why the accelerations could not be computed (either formulation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DynamicsError {
    /// The mass matrix (or an articulated inertia, in the recursion) lost
    /// positive definiteness at the given pivot: a singular configuration or
    /// non-physical parameters.
    MassMatrixNotPositiveDefinite { pivot: usize },
    /// A state or input was NaN or infinite.
    NonFinite,
    /// The evaluation overflowed: an acceleration, torque, momentum or
    /// energy is not finite although the state is (values too large).
    Overflow,
}

impl fmt::Display for DynamicsError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            DynamicsError::MassMatrixNotPositiveDefinite { pivot } => write!(
                f,
                "the mass matrix is not positive definite (pivot {pivot}): singular configuration or non-physical parameters"
            ),
            DynamicsError::NonFinite => write!(f, "a state or input is not finite"),
            DynamicsError::Overflow => write!(
                f,
                "the evaluation overflowed (an acceleration, torque, momentum or energy is not finite): a state or parameter is too large"
            ),
        }
    }
}

impl std::error::Error for DynamicsError {}

/// The outcome of a solve that writes its results into a workspace.
pub type Solved = Result<(), DynamicsError>;

/// `Err(NonFinite)` when a state entry is NaN or infinite.
pub fn check_finite(x: &[f64]) -> Solved {
    if x.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(DynamicsError::NonFinite)
    }
}
