//! Validation of a SID or nodal body's pre-stress `ksigma` (SID's
//! `ksigma.M0`, `ksigma.M1`; docs/derivation.md eq. (10.35)–(10.37)) into
//! its [`Prestress`], with `K_σ1` added to the body's stiffness, and the
//! inverse for `gyroflex invariants`.

use super::error::{check_finite, err, ModelError};
use super::schema::PrestressSpec;
use crate::flex::body::FlexBody;
use crate::flex::prestress::Prestress;
use nalgebra::DMatrix;

/// Applies `ksigma` at `path` (e.g. `body[1].flex.sid.ksigma`) to `body`,
/// whose `stiffness` is its elastic `K`: `m0` has one finite value per mode,
/// `m1` is n×n symmetric (then symmetrised) and `K + K_σ1` positive
/// semi-definite (a pre-stress that buckles the body is outside the linear
/// modal model). `stiffness` becomes `K + K_σ1` (eq. (10.36)) and the
/// frequencies `ω_m = √(K_eff,mm / M_mm)` (eq. (10.8) with `K_eff`), so
/// that damping ratios refer to the pre-stressed body.
pub fn apply(path: &str, spec: &PrestressSpec, body: &mut FlexBody) -> Result<(), ModelError> {
    let nm = body.n_modes;
    let force = match &spec.m0 {
        Some(v) => {
            let p = format!("{path}.m0");
            if v.len() != nm {
                return Err(err(
                    &p,
                    format!(
                        "expected one value per mode ({nm} modes), found {}",
                        v.len()
                    ),
                ));
            }
            check_finite(&p, v)?;
            v.clone()
        }
        None => vec![0.0; nm],
    };
    let stiffness = match &spec.m1 {
        Some(rows) => super::sid::square(&format!("{path}.m1"), rows, nm)?,
        None => DMatrix::zeros(nm, nm),
    };
    let k_eff = &body.stiffness + &stiffness;
    super::sid::psd(
        &format!("{path}.m1"),
        "modal stiffness K + K_σ1 (the pre-stressed body must not buckle)",
        &k_eff,
    )?;
    body.stiffness = k_eff;
    for m in 0..nm {
        body.omega[m] = (body.stiffness[(m, m)] / body.modal_mass[(m, m)]).sqrt();
    }
    body.prestress = Some(Prestress { force, stiffness });
    Ok(())
}

/// The pre-stress of `body` for its SID file, and its elastic stiffness
/// `K = stiffness − K_σ1` (to round-off of the sum).
pub fn prestress_spec(body: &FlexBody) -> (Option<PrestressSpec>, DMatrix<f64>) {
    match &body.prestress {
        None => (None, body.stiffness.clone()),
        Some(p) => {
            let nm = body.n_modes;
            let spec = PrestressSpec {
                m0: Some(p.force.clone()),
                m1: Some(
                    (0..nm)
                        .map(|m| (0..nm).map(|n| p.stiffness[(m, n)]).collect())
                        .collect(),
                ),
            };
            (Some(spec), &body.stiffness - &p.stiffness)
        }
    }
}
