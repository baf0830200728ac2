//! The state-dependent terms of the modal analysis: eq. (6.4) linearized
//! about any state (docs/analysis.md §2, (A.1), (A.2), (A.6)–(A.9)).
//!
//! `modes` writes the homogeneous linear equations about a state `(q₀, u₀)`
//! (gimbals locked, wheels at constant speed) as
//! `M δẍ + (G + D + C_v) δẋ + (K + K_v) δx = 0`, `M`, `G`, `D`, `K` of
//! eq. (6.4) at the state. With the locked system's acceleration `u̇₀`
//! there (A.7), the residual of (6.4) at fixed `u̇₀`, `γ̇₀`,
//!
//! `R(q, u) = M(q) u̇₀ + (G(q) + D) u + K δ(q) − Q_nl(q, u) − Q_ext(q, u) − B₁(q) γ̇₀`   (A.6)
//!
//! vanishes at the state, and its derivatives are the linear equations'
//! damping and stiffness (A.8):
//!
//! `C_v = ∂R/∂u − (G + D) = −∂(Q_nl + Q_ext)/∂u`,   `K_v = ∂R/∂q − K`.
//!
//! `K_v` holds the velocity stiffness of (A.1) (`∂(G u₀)/∂q`, the
//! centrifugal softening and geometric stiffness), gravity's of (A.2), the
//! rate-independent rest `−∂(Q_nl + Q_ext)(q, 0)/∂q` (device terms at zero
//! hinge rates: an imbalanced wheel's centrifugal load, a hinge servo's
//! spring), the inertial term `∂M/∂q u̇₀` of a state that is not a
//! (relative) equilibrium (A.9; frozen in time) and `K (∂δ/∂q − 1)`, a
//! quaternion spring's chart at a deflected state. About any state the
//! eigenvalues are therefore those of `linearize`'s `A` in `(δq, δu)`
//! (with the devices locked). `δq` is `linearize`'s tangent of `q` (a right
//! rotation vector per quaternion, eq. (12.1)), one per speed index.
//! Derivatives by central differences at steps `h`, `h/2` combined by
//! Richardson extrapolation (fourth order); entries below 1e-9 of the scale
//! of what is differentiated (for `K_v` the largest of `K`, of `K_v`
//! itself, of the gyroscopic forces `(|G| + |C_v|) |u₀|` and of the inertial
//! ones `|M| |u̇₀|`; the differences' round-off is ~1e-12 of it) are set to
//! zero, so a cyclic coordinate stays exactly rigid.

use super::linearize::TangentChart;
use crate::dynamics::{global_matrices, GlobalMatrices, Workspace};
use crate::model::{Channel, Model};
use crate::system::{Inputs, StateLayout};
use nalgebra::{DMatrix, DVector};

/// `K_v`, `C_v` of eq. (A.8) at state `x` (speed index × speed index),
/// and the acceleration `u̇₀` of eq. (A.7) they were taken at.
#[derive(Debug, Clone)]
pub struct VelocityTerms {
    pub k: DMatrix<f64>,
    pub c: DMatrix<f64>,
    pub u_dot: DVector<f64>,
}

/// Step of the central differences: `1e-4` on the coordinate's scale
/// (`max(1, |x|)`): the fourth-order truncation `~h⁴` and the round-off
/// `~ε/h` both stay near 1e-12 relative.
fn step(v: f64) -> f64 {
    1e-4 * v.abs().max(1.0)
}

/// The model `modes` analyses: every gimbal locked (`γ̈ = 0`) and every
/// wheel at constant speed (`Ω̇ = 0`), whatever their drive (docs/analysis.md
/// §2); the rest unchanged.
pub fn locked(model: &Model) -> Model {
    let mut m = model.clone();
    for d in &mut m.devices {
        d.gimbal = Channel::Locked;
        d.wheel = Channel::Locked;
    }
    m
}

/// The damping and stiffness terms of eq. (A.8) about `x`; `gm` the global
/// matrices there.
pub fn velocity_terms(
    model: &Model,
    x: &[f64],
    gm: &GlobalMatrices,
) -> Result<VelocityTerms, String> {
    let l = StateLayout::of(model);
    let nu = l.nu;
    let chart = TangentChart::new(model, x);
    let mut delta0 = vec![0.0; chart.n];
    chart.local(x, &mut delta0);
    // The q tangents come first, one per speed index.
    let nq_t = chart.n - (x.len() - l.nq);
    if nq_t != nu {
        return Err(format!(
            "modes: {nq_t} coordinate tangents for {nu} speeds (a hinge whose coordinates are not one per speed)"
        ));
    }
    let model = &locked(model);
    let inputs = Inputs::new(model);
    let mut ws = Workspace::new(model);
    let mut matrices = |xs: &[f64]| -> Result<GlobalMatrices, String> {
        global_matrices(model, &mut ws, xs, &inputs).map_err(|e| e.to_string())
    };
    // Eq. (A.7): the locked system's accelerations at the state (the
    // prescribed hinges' known ones included).
    let u_dot0 = matrices(x)?.u_dot;
    let gd0 = DVector::from_column_slice(&x[l.gamma_dot()]);
    // R(q, u) of eq. (A.6) without its exact linear terms (D u, and K δ
    // where δ is linear in the tangent): `s` is the tangent coordinate the
    // spring's chart term K (δ(q) − s) is taken against.
    let mut residual = |xs: &[f64], s: &DVector<f64>| -> Result<DVector<f64>, String> {
        let g = matrices(xs)?;
        let u = DVector::from_column_slice(&xs[l.u()]);
        Ok(&g.m * &u_dot0 + &g.g * &u + &g.k * (&g.deflection - s)
            - &g.q_nl
            - &g.q_ext
            - &g.b1 * &gd0)
    };
    let mut xs = x.to_vec();
    let mut delta = delta0.clone();
    let mut k = DMatrix::zeros(nu, nu);
    for i in 0..nu {
        let h = step(0.0);
        let mut central = |h: f64, xs: &mut Vec<f64>| -> Result<DVector<f64>, String> {
            let mut s = DVector::zeros(nu);
            delta[i] = h;
            s[i] = h;
            chart.retract(&delta, xs);
            let p = residual(xs, &s)?;
            delta[i] = -h;
            s[i] = -h;
            chart.retract(&delta, xs);
            let m = residual(xs, &s)?;
            delta[i] = 0.0;
            Ok((p - m) / (2.0 * h))
        };
        let d1 = central(h, &mut xs)?;
        let d2 = central(0.5 * h, &mut xs)?;
        k.set_column(i, &((d2 * 4.0 - d1) / 3.0));
    }
    chart.retract(&delta0, &mut xs);
    // C_v = ∂R/∂u − G − D = −∂(Q_nl + Q_ext)/∂u, eq. (A.8).
    let mut forces = |xs: &[f64]| -> Result<DVector<f64>, String> {
        let g = matrices(xs)?;
        Ok(g.q_nl + g.q_ext)
    };
    let mut c = DMatrix::zeros(nu, nu);
    for i in 0..nu {
        let at = l.nq + i;
        let h = step(x[at]);
        let mut central = |h: f64, xs: &mut Vec<f64>| -> Result<DVector<f64>, String> {
            xs[at] = x[at] + h;
            let p = forces(xs)?;
            xs[at] = x[at] - h;
            let m = forces(xs)?;
            xs[at] = x[at];
            Ok((p - m) / (2.0 * h))
        };
        let d1 = central(h, &mut xs)?;
        let d2 = central(0.5 * h, &mut xs)?;
        c.set_column(i, &(-(d2 * 4.0 - d1) / 3.0));
    }
    // K_v differentiates forces of size ~(|G| + |C_v|) |u₀| per unit
    // coordinate (gyroscopic and centrifugal) and ~|M| |u̇₀| (inertial), so
    // its differences' round-off is relative to those scales too, not only
    // to the elastic K (zero for a rigid spinner, whose K_v is then pure
    // round-off).
    let u0 = DVector::from_column_slice(&x[l.u()]);
    let force_scale = (gm.g.amax() + c.amax()) * u0.amax() + gm.m.amax() * u_dot0.amax();
    drop_roundoff(&mut k, gm.k.amax().max(force_scale));
    drop_roundoff(&mut c, (&gm.g + &gm.d).amax());
    Ok(VelocityTerms {
        k,
        c,
        u_dot: u_dot0,
    })
}

/// Sets the entries of `a` below 1e-9 of `max(scale, ‖a‖_max)` to zero (the
/// central differences' round-off).
fn drop_roundoff(a: &mut DMatrix<f64>, scale: f64) {
    let tol = 1e-9 * scale.max(a.amax());
    a.iter_mut()
        .filter(|v| v.abs() < tol)
        .for_each(|v| *v = 0.0);
}
