//! The global-matrix formulation: kinematics, assembly, solve, and the
//! [`Formulation`](crate::system::Formulation) built on them.

pub mod assemble;
pub mod cluster;
mod field_stiffening;
pub mod flexible;
pub mod formulation;
pub mod forward;
pub mod imbalance;
pub mod kinematics;
pub mod matrices;
pub mod point_loads;
mod sincos;
mod vec3;
pub mod workspace;

pub use forward::accelerations;
pub use matrices::{global_matrices, GlobalMatrices};
pub use workspace::Workspace;
