//! Forward dynamics with the global matrices: motor torques from the drive
//! modes, a Cholesky solve of the mass matrix for the unknown accelerations,
//! the torques that prescribed and locked channels require, and the state
//! derivative (docs/derivation.md §7).

use super::assemble::{generalized_forces, mass_matrix, mirror_mass_matrix};
use super::flexible::add_flexible_terms;
use super::kinematics;
use super::workspace::Workspace;
use crate::math::cholesky;
use crate::model::{Channel, Model};
use crate::system::drive::applied_torques;
use crate::system::{check_finite, DynamicsError, Inputs, Solved};

/// Motor torques of the driven channels (torque and servo modes), eq. (5.8).
pub fn motor_torques(model: &Model, ws: &mut Workspace, x: &[f64], inputs: &Inputs) {
    for (i, dk) in ws.devices.iter_mut().enumerate() {
        let t = applied_torques(model, x, inputs, i);
        dk.u_g = t.u_g;
        dk.u_s = t.u_s;
    }
}

/// Known accelerations of the kinematic channels: a prescribed or locked
/// gimbal has `γ̈ = 0` between input updates (a change of the prescribed rate
/// is an impulse, see `simulation`), a prescribed wheel `Ω̇ = Ω̇_cmd`, a
/// locked wheel `Ω̇ = 0`.
fn kinematic_accelerations(model: &Model, ws: &mut Workspace, inputs: &Inputs) {
    let nu = model.nu;
    let nd = model.devices.len();
    for (i, d) in model.devices.iter().enumerate() {
        if d.gimbal.is_kinematic() {
            ws.zdot[nu + i] = 0.0;
        }
        match d.wheel {
            Channel::Prescribed => ws.zdot[nu + nd + i] = inputs.omega_dot_cmd[i],
            Channel::Locked => ws.zdot[nu + nd + i] = 0.0,
            _ => {}
        }
    }
}

/// Solves the free speeds' equations `M_ff v_f = b_f − M_fk v_k`, where
/// `v_k = ws.zdot[k]` on the kinematic indices and `b = ws.qz` (an
/// acceleration solve) or `b = 0` (an impulse), writing `v_f` into
/// `ws.zdot`.
///
/// The device block of `M` is diagonal (`M_γγ = J_g`, `M_ΩΩ = I_Ws`,
/// `M_γΩ = 0` since ĝ ⟂ ŝ), so the driven device channels are eliminated
/// first: `(M_uu − Σ_c m_c m_cᵀ / M_cc) u̇ = b_u − Σ_c m_c b_c / M_cc`, a
/// Cholesky solve of the reduced hinge-speed mass matrix, then
/// `v_c = (b_c − m_cᵀ u̇) / M_cc` (eq. (7.1)).
pub fn solve_free(ws: &mut Workspace, with_forces: bool) -> Result<(), DynamicsError> {
    let nu = ws.layout.nu;
    let nz = ws.zdot.len();
    let mz = ws.mz.as_slice();
    let chol = ws.chol.as_mut_slice();
    for a in 0..nu {
        let col_a = &mz[a * nz..a * nz + nz];
        chol[a * nu..a * nu + a + 1].copy_from_slice(&col_a[..=a]);
        let mut s = if with_forces { ws.qz[a] } else { 0.0 };
        for &k in &ws.kinematic {
            s -= col_a[k] * ws.zdot[k];
        }
        ws.rhs[a] = s;
    }
    for &c in &ws.free[nu..] {
        let col_c = &mz[c * nz..c * nz + nu];
        let inv = 1.0 / mz[c * nz + c];
        let b_c = if with_forces { ws.qz[c] } else { 0.0 };
        for a in 0..nu {
            let f = col_c[a] * inv;
            ws.rhs[a] -= f * b_c;
            let col = &mut chol[a * nu..a * nu + a + 1];
            for (x, m) in col.iter_mut().zip(col_c) {
                *x -= f * m;
            }
        }
    }
    cholesky::factor(&mut ws.chol, nu)
        .map_err(|e| DynamicsError::MassMatrixNotPositiveDefinite { pivot: e.pivot })?;
    cholesky::solve_in_place(&ws.chol, nu, &mut ws.rhs);
    ws.zdot[..nu].copy_from_slice(&ws.rhs);
    for &c in &ws.free[nu..] {
        let col_c = &mz[c * nz..c * nz + nu];
        let b_c = if with_forces { ws.qz[c] } else { 0.0 };
        let coupling: f64 = col_c.iter().zip(&ws.rhs).map(|(m, a)| m * a).sum();
        ws.zdot[c] = (b_c - coupling) / mz[c * nz + c];
    }
    Ok(())
}

/// Solves for the free accelerations with `M`, `Q` already assembled in
/// `ws` (eq. (7.1)), then the required torques of the kinematic channels,
/// eq. (7.2).
pub fn solve_assembled(model: &Model, ws: &mut Workspace) -> Result<(), DynamicsError> {
    solve_free(ws, true)?;
    let nu = model.nu;
    let nd = model.devices.len();
    let nz = ws.zdot.len();
    for &k in &ws.kinematic {
        let col_k = &ws.mz.as_slice()[k * nz..k * nz + nz];
        let tau = col_k.iter().zip(&ws.zdot).map(|(m, a)| m * a).sum::<f64>() - ws.qz[k];
        if k < nu + nd {
            ws.devices[k - nu].u_g = tau;
        } else {
            ws.devices[k - nu - nd].u_s = tau;
        }
    }
    Ok(())
}

/// Kinematics, assembly and solve: afterwards `ws.zdot` holds `[u̇ | γ̈ | Ω̇]`
/// and `ws.devices[i].u_g, u_s` the motor torques.
pub fn accelerations(model: &Model, ws: &mut Workspace, x: &[f64], inputs: &Inputs) -> Solved {
    check_finite(x)?;
    kinematics::update(model, ws, x);
    motor_torques(model, ws, x, inputs);
    mass_matrix(model, ws);
    generalized_forces(model, ws, x, inputs);
    for (j, b) in model.bodies.iter().enumerate() {
        if b.flex.is_some() {
            add_flexible_terms(model, ws, x, j);
        }
    }
    mirror_mass_matrix(ws);
    kinematic_accelerations(model, ws, inputs);
    solve_assembled(model, ws)
}
