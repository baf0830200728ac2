//! The recursive O(n) formulation: forward dynamics by the articulated-body
//! algorithm over the tree (Featherstone 2008, ch. 7), an independent second
//! formulation beside the global-matrix one (the `dynamics` module).
//!
//! It shares with the global-matrix engine only the formulation-neutral
//! core of [`crate::system`] (state layout, inputs, the drive laws, the
//! [`Formulation`](crate::system::Formulation) trait), the model, and the
//! hinge kinematics of [`crate::hinge`]; every kinematic and dynamic
//! quantity is computed here, per body frame, from the equations of
//! `docs/recursive.md` (numbered (R1)… and cited beside the lines that
//! implement them).
//!
//! A flexible body (particles or modal invariants, nodes, modal stiffness
//! and damping: the model's data, not the global engine's methods) adds its
//! modal rates as body-level dofs: its particles and rotary inertia, or its
//! invariants, give its `(6+n_m)`-dimensional inertia, children and VSCMGs on its nodes move with
//! the node's elastic translation and Cayley rotation, and the modal
//! accelerations are condensed out before the hinge's (docs/recursive.md §5).
//!
//! VSCMGs enter as two extra 1-dof rotational joints per device: a massless
//! gimbal body on the node (axis ĝ) and a massless rotor body on the gimbal
//! (axis ŝ), leaves of the tree; a kinematic channel (prescribed, locked) is
//! a driven joint whose torque is an output.
//!
//! Public API: [`Workspace::try_new`] (which reports a model this
//! formulation cannot handle) and the [`Formulation`](crate::system::Formulation)
//! implementation of [`Workspace`]; [`accelerations`] directly.

mod aba;
mod flex;
mod formulation;
mod invariant_body;
mod leaf;
mod load;
mod modal;
mod observe;
mod point_loads;
mod spatial;
mod support;
mod wheel_leaf;
mod workspace;

pub use aba::accelerations;
pub use support::{check_supported, Unsupported};
pub use workspace::Workspace;
