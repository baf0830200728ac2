//! The recursive O(n) formulation: forward dynamics by the articulated-body
//! algorithm over the tree (Featherstone 2008, ch. 7), an independent second
//! formulation beside the global-matrix one of [`crate::dynamics`].
//!
//! It shares with the global-matrix engine only the model, the hinge
//! kinematics of [`crate::hinge`], the hinge spring deflection
//! ([`crate::hinge::hinge_deflection`]), the state layout and the
//! inputs; every kinematic and dynamic quantity is computed here, per body
//! frame, from the equations of `docs/recursive.md` (numbered (R1)… and cited
//! beside the lines that implement them).
//!
//! A flexible body (particles, nodes, modal stiffness and damping: the
//! model's data, not the global engine's methods) adds its modal rates as
//! body-level dofs: its particles and rotary inertia give its
//! `(6+n_m)`-dimensional inertia, children and VSCMGs on its nodes move with
//! the node's elastic translation and Cayley rotation, and the modal
//! accelerations are condensed out before the hinge's (docs/recursive.md §5).
//!
//! VSCMGs enter as two extra 1-dof rotational joints per device: a massless
//! gimbal body on the node (axis ĝ) and a massless rotor body on the gimbal
//! (axis ŝ), leaves of the tree; a kinematic channel (prescribed, locked) is
//! a driven joint whose torque is an output.
//!
//! Public API: [`Workspace::new`] (or [`Workspace::try_new`], which reports a
//! model this formulation cannot handle), [`accelerations`] and
//! [`derivative`] with the signatures of their `dynamics` counterparts.

mod aba;
mod flex;
mod spatial;
mod support;

pub use aba::{accelerations, derivative, MotorTorques, Workspace};
pub use support::{check_supported, Unsupported};
