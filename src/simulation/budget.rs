//! The error budget of a simulated rig: the errors a real system has and an exact simulation
//! does not (estimated rather than true intrinsics and extrinsics, an imperfect reference, the
//! UAV's motion, the thermal scene in time, the LiDAR's beam). Each term is switchable; see
//! [`ErrorBudget`].

use serde::Serialize;

/// Which error terms a simulation applies, and how large each is.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ErrorBudget {}

impl ErrorBudget {
    /// No term: exact intrinsics, extrinsics and reference, a still rig (the simulation before
    /// the budget).
    pub fn none() -> ErrorBudget {
        ErrorBudget {}
    }
}

impl Default for ErrorBudget {
    /// Every term on, at the magnitudes their sources give.
    fn default() -> ErrorBudget {
        ErrorBudget {}
    }
}
