//! Flexible bodies: finite-element generators, modal data and the modal
//! invariants of the floating-frame formulation (docs/derivation.md §10).

pub mod beam;
pub mod body;
pub mod invariant_form;
pub mod invariants;
pub mod particle_invariants;
pub mod prestress;
pub mod sid_layout;
pub mod stiffening;
