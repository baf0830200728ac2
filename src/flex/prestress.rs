//! Pre-stress of a SID or nodal body (SID's `ksigma`; docs/derivation.md
//! eq. (10.35)–(10.37)): the modal force `k_σ0` of the reference stresses
//! and its geometric stiffness `K_σ1`. The body's `stiffness` already holds
//! `K + K_σ1` (eq. (10.36)); the constant force and its potential are
//! added here, allocation-free, by both formulations and the observers.

use super::body::FlexBody;
use nalgebra::DMatrix;

/// `k_σ0` (per mode) and `K_σ1` (n×n, symmetric) of a pre-stressed body.
#[derive(Debug, Clone, PartialEq)]
pub struct Prestress {
    /// `k_σ0`: the modal force of the reference stresses (SID
    /// `ksigma.M0`), on the left side of the modal rows.
    pub force: Vec<f64>,
    /// `K_σ1`: their geometric stiffness (SID `ksigma.M1`), included in the
    /// body's `stiffness`.
    pub stiffness: DMatrix<f64>,
}

/// Subtracts `k_σ0` from the modal generalized forces `q` (one per mode) of
/// body `f`: the constant term `−k_σ0` of the modal rows, eq. (10.36).
/// Nothing for a body without pre-stress.
#[inline]
pub fn subtract_force(f: &FlexBody, q: &mut [f64]) {
    if let Some(p) = &f.prestress {
        for (qm, k) in q.iter_mut().zip(&p.force) {
            *qm -= k;
        }
    }
}

/// The pre-stress potential's linear part `k_σ0ᵀ η`, eq. (10.37) (its
/// quadratic part `½ ηᵀ K_σ1 η` is in `½ ηᵀ K η`); zero without pre-stress.
#[inline]
pub fn linear_potential(f: &FlexBody, eta: &[f64]) -> f64 {
    f.prestress
        .as_ref()
        .map_or(0.0, |p| p.force.iter().zip(eta).map(|(k, e)| k * e).sum())
}
