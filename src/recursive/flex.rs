//! Flexible bodies in the recursion (docs/recursive.md §5): the elastic
//! kinematics of a particle or node of a body's floating frame (position,
//! shape columns, velocity and velocity-product acceleration, exact in `η`
//! with the foreshortening of geometric stiffening), the elastic rotation of
//! a node by the Cayley map and its exact rate, the rotary-inertia
//! invariants from the particles, and a small in-place Cholesky
//! factorisation for the modal block. Everything here works on slices the
//! caller preallocated: nothing allocates.

use super::spatial::skew;
use crate::flex::body::FlexBody;
use crate::flex::stiffening::SecondOrder;
use nalgebra::{DMatrix, Matrix3, Vector3};

/// `½ (G_mn + G_nm)`: the symmetric part of a foreshortening matrix, the
/// only part that enters `ηᵀ G η` (eq. (R15)).
#[inline]
fn g_sym(g: &DMatrix<f64>, m: usize, n: usize) -> f64 {
    0.5 * (g[(m, n)] + g[(n, m)])
}

/// One quadratic term `½ (ηᵀGη) d` of a point's second-order displacement
/// along the direction `d` (a beam's `−x̂`, eq. (R15); a general term's
/// `e_i`, docs/derivation.md (10.20)–(10.21)): adds `½ (ηᵀG_sη) d` to `ρ`,
/// `(G_sη)_m d` to the shape columns and `(η̇ᵀG_sη̇) d` to `β`.
fn add_quadratic(
    g: &DMatrix<f64>,
    d: Vector3<f64>,
    eta: &[f64],
    eta_d: &[f64],
    shape: &mut [Vector3<f64>],
    rho: &mut Vector3<f64>,
    beta: &mut Vector3<f64>,
) {
    let nm = eta.len();
    let (mut ege, mut edged) = (0.0, 0.0);
    for m in 0..nm {
        let (mut ge, mut gd) = (0.0, 0.0);
        for n in 0..nm {
            let gmn = g_sym(g, m, n);
            ge += gmn * eta[n];
            gd += gmn * eta_d[n];
        }
        shape[m] += d * ge;
        ege += eta[m] * ge;
        edged += eta_d[m] * gd;
    }
    *rho += d * (0.5 * ege);
    *beta += d * edged;
}

/// Elastic kinematics of a material point with undeformed position `p0`,
/// shapes `phi` and second-order term `fs`, in the body frame, eq. (R15):
/// returns `(ρ, ρ̇, β)` with `ρ = p0 + Φη − ½ (ηᵀGη) x̂`,
/// `ρ̇ = Σ_m ρ_,m η̇_m`, `β = −(η̇ᵀGη̇) x̂` (the part of `ρ̈` at `η̈ = 0`), and
/// writes the shape columns `ρ_,m = Φ_m − (G_s η)_m x̂` into `shape`; for a
/// general term (docs/derivation.md (10.20)–(10.21)) `ρ = p0 + Φη + δ`,
/// `δ_i = ½ ηᵀ𝒢_iη`, `ρ_,m = Φ_m + Σ_i (𝒢_iη)_m e_i`, `β_i = η̇ᵀ𝒢_iη̇`.
pub fn point_kinematics(
    f: &FlexBody,
    p0: &Vector3<f64>,
    phi: &[Vector3<f64>],
    fs: Option<&SecondOrder>,
    eta: &[f64],
    eta_d: &[f64],
    shape: &mut [Vector3<f64>],
) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>) {
    let nm = eta.len();
    let mut rho = *p0;
    for m in 0..nm {
        rho += phi[m] * eta[m];
        shape[m] = phi[m];
    }
    let mut beta = Vector3::zeros();
    match (f.geometric_stiffening, fs) {
        (true, Some(SecondOrder::Axis(g))) => {
            add_quadratic(g, -f.fs_axis, eta, eta_d, shape, &mut rho, &mut beta);
        }
        (true, Some(SecondOrder::General(gs))) => {
            for (g, dir) in gs.iter().zip([Vector3::x(), Vector3::y(), Vector3::z()]) {
                add_quadratic(g, dir, eta, eta_d, shape, &mut rho, &mut beta);
            }
        }
        _ => {}
    }
    let mut vel = Vector3::zeros();
    for m in 0..nm {
        vel += shape[m] * eta_d[m];
    }
    (rho, vel, beta)
}

/// Motion of a node frame relative to its body frame `B`, all in `B`
/// components, eq. (R16).
#[derive(Debug, Clone, Copy)]
pub struct NodeMotion {
    /// Elastic rotation `R(θ)`, node → body (`v_B = R v_n`).
    pub r_el: Matrix3<f64>,
    /// Node position from the body origin.
    pub rho: Vector3<f64>,
    /// Elastic angular velocity `ω_el = (θ̇ + ½ θ × θ̇)/D`.
    pub w_el: Vector3<f64>,
    /// Velocity-product parts of the node's angular acceleration and of its
    /// point's acceleration: `α_n = α_B + Σ N_ω,m η̈_m + ζ_ω`,
    /// `a_n = a_B + α_B × ρ + Σ ρ_,m η̈_m + ζ_v`.
    pub zeta_w: Vector3<f64>,
    pub zeta_v: Vector3<f64>,
}

/// Kinematics of node `k` of `f` on a body turning at `w_B` (body
/// components), eq. (R16): writes the translational columns `ρ_,m` into
/// `shape` and the rotational columns `N_ω,m = (Ψ_m + ½ θ × Ψ_m)/D` into
/// `cols_w`.
pub fn node_motion(
    f: &FlexBody,
    k: usize,
    eta: &[f64],
    eta_d: &[f64],
    w_B: &Vector3<f64>,
    shape: &mut [Vector3<f64>],
    cols_w: &mut [Vector3<f64>],
) -> NodeMotion {
    let node = &f.nodes[k];
    let nm = eta.len();
    let (rho, vel, beta) = point_kinematics(
        f,
        &node.r_NB_B,
        &node.phi,
        node.fs.as_ref(),
        eta,
        eta_d,
        shape,
    );
    let mut th = Vector3::zeros();
    let mut thd = Vector3::zeros();
    for m in 0..nm {
        th += node.psi[m] * eta[m];
        thd += node.psi[m] * eta_d[m];
    }
    // Cayley map of the Gibbs vector θ/2, eq. (R16).
    let t2 = th.norm_squared();
    let d = 1.0 + 0.25 * t2;
    let tx = skew(&th);
    let r_el = (Matrix3::identity() * (1.0 - 0.25 * t2) + th * th.transpose() * 0.5 + tx) / d;
    for m in 0..nm {
        cols_w[m] = (node.psi[m] + tx * node.psi[m] * 0.5) / d;
    }
    let w_el = (thd + th.cross(&thd) * 0.5) / d;
    // d/dt of (θ̇ + ½ θ × θ̇)/D at θ̈ = 0: −(θ·θ̇)/(2D) ω_el (θ̇ × θ̇ = 0).
    let w_el_dot = w_el * (-th.dot(&thd) / (2.0 * d));
    NodeMotion {
        r_el,
        rho,
        w_el,
        zeta_w: w_B.cross(&w_el) + w_el_dot,
        zeta_v: w_B.cross(&w_B.cross(&rho)) + w_B.cross(&vel) * 2.0 + beta,
    }
}

/// Rotary-inertia invariants of the particles, eq. (R18): `Σ I_k`,
/// `Σ I_k Ψ_k,m` and `Σ Ψ_k,mᵀ I_k Ψ_k,n` (row-major `n_m × n_m`).
pub fn rotary_invariants(f: &FlexBody) -> (Matrix3<f64>, Vec<Vector3<f64>>, Vec<f64>) {
    let nm = f.n_modes;
    let mut i_r = Matrix3::zeros();
    let mut i_psi = vec![Vector3::zeros(); nm];
    let mut psi_i_psi = vec![0.0; nm * nm];
    for p in &f.particles {
        i_r += p.I_B;
        for m in 0..nm {
            let ip = p.I_B * p.psi[m];
            i_psi[m] += ip;
            for n in 0..nm {
                psi_i_psi[n * nm + m] += p.psi[n].dot(&ip);
            }
        }
    }
    (i_r, i_psi, psi_i_psi)
}
