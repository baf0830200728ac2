//! Precomputed modal invariants of a flexible body in the style of the
//! Standard Input Data (SID) of flexible multibody codes (Wallrapp 1994),
//! docs/derivation.md §11.
//!
//! The invariants are the mass integrals of the particle sums of §10 taken
//! to second order in `η`, which is exact for points that move as
//! `ρ = p + Φη` (no foreshortening): with them the mass matrix, the
//! generalized forces, the momenta and the kinetic energy of the body are
//! those of the particles to round-off. All quantities are in body axes,
//! about the body origin. The sums over the particles of a beam or nodal
//! body are in [`super::particle_invariants`].

use nalgebra::{DMatrix, Matrix3, Vector3};

/// `a` with `a × b = axial(M)` for `M = Σ m a bᵀ`: the vector
/// `ε_ijk M_jk` (eq. (11.4)).
#[inline]
pub fn axial(m: &Matrix3<f64>) -> Vector3<f64> {
    Vector3::new(
        m[(1, 2)] - m[(2, 1)],
        m[(2, 0)] - m[(0, 2)],
        m[(0, 1)] - m[(1, 0)],
    )
}

/// The modal invariants of one body (eq. (11.1)–(11.3)).
#[derive(Debug, Clone, PartialEq)]
pub struct ModalInvariants {
    /// `m = Σ m_k` [kg] (SID `m`).
    pub mass: f64,
    /// `c = Σ m_k p_k` [kg m] (SID `mc0`).
    pub first_moment: Vector3<f64>,
    /// `J_0 = Σ m_k (|p_k|² 1 − p_k p_kᵀ) + Σ I_k` about the body origin,
    /// rotary inertia included (SID `I0`).
    pub inertia: Matrix3<f64>,
    /// `Σ I_k`, the rotary part of `inertia` (for validation only: the
    /// dynamics use the total).
    pub rotary_inertia: Matrix3<f64>,
    /// Per mode `A_m = Σ m_k Φ_k,m` (SID `Ct0`, `mc1`).
    pub shape: Vec<Vector3<f64>>,
    /// Per mode `P_m = Σ m_k p_k Φ_k,mᵀ` (SID `I1`, `Cr0`, `Gr0`).
    pub position_shape: Vec<Matrix3<f64>>,
    /// Per pair `Q_mn = Σ m_k Φ_k,m Φ_k,nᵀ`, index `m * n_modes + n`
    /// (SID `I2`, `Ct1`, `Cr1`, `Ge0`; `tr Q_mn` is the translational modal
    /// mass).
    pub shape_shape: Vec<Matrix3<f64>>,
    /// Per mode `Σ I_k Ψ_k,m` (rotary part of SID `Cr0`).
    pub rotary_shape: Vec<Vector3<f64>>,
    /// `(ΨᵀIΨ)_mn = Σ Ψ_k,mᵀ I_k Ψ_k,n` (rotary part of SID `Me0`).
    pub rotary_shape_shape: DMatrix<f64>,
    /// Derived, per mode: `B_m⁰ = Σ m p × Φ_m + Σ I Ψ_m = axial(P_m) +
    /// Σ I Ψ_m`, the rotational participation at `η = 0` (eq. (11.4)).
    pub moment0: Vec<Vector3<f64>>,
    /// Derived, per pair: `X_nm = Σ m Φ_n × Φ_m = axial(Q_nm)`, index
    /// `n * n_modes + m` (eq. (11.4)).
    pub cross: Vec<Vector3<f64>>,
    /// Derived, per mode: `J_1,m = 2 tr(P_m) 1 − P_m − P_mᵀ` (eq. (11.3)).
    pub inertia1: Vec<Matrix3<f64>>,
}

impl ModalInvariants {
    /// Invariants with the given primary data; fills the derived ones.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        mass: f64,
        first_moment: Vector3<f64>,
        inertia: Matrix3<f64>,
        rotary_inertia: Matrix3<f64>,
        shape: Vec<Vector3<f64>>,
        position_shape: Vec<Matrix3<f64>>,
        shape_shape: Vec<Matrix3<f64>>,
        rotary_shape: Vec<Vector3<f64>>,
        rotary_shape_shape: DMatrix<f64>,
    ) -> ModalInvariants {
        let mut inv = ModalInvariants {
            mass,
            first_moment,
            inertia,
            rotary_inertia,
            shape,
            position_shape,
            shape_shape,
            rotary_shape,
            rotary_shape_shape,
            moment0: Vec::new(),
            cross: Vec::new(),
            inertia1: Vec::new(),
        };
        inv.derive();
        inv
    }

    pub fn n_modes(&self) -> usize {
        self.shape.len()
    }

    /// Recomputes the derived invariants from the primary ones.
    fn derive(&mut self) {
        let nm = self.n_modes();
        self.moment0 = (0..nm)
            .map(|m| axial(&self.position_shape[m]) + self.rotary_shape[m])
            .collect();
        self.cross = self.shape_shape.iter().map(axial).collect();
        self.inertia1 = self
            .position_shape
            .iter()
            .map(|p| Matrix3::identity() * (2.0 * p.trace()) - p - p.transpose())
            .collect();
    }

    /// Adds a point mass at `p` with shapes `phi` (a VSCMG on a node).
    pub fn add_point_mass(&mut self, p: &Vector3<f64>, phi: &[Vector3<f64>], mass: f64) {
        let nm = self.n_modes();
        self.mass += mass;
        self.first_moment += p * mass;
        self.inertia += (Matrix3::identity() * p.norm_squared() - p * p.transpose()) * mass;
        for a in 0..nm {
            self.shape[a] += phi[a] * mass;
            self.position_shape[a] += p * phi[a].transpose() * mass;
            for b in 0..nm {
                self.shape_shape[a * nm + b] += phi[a] * phi[b].transpose() * mass;
            }
        }
        self.derive();
    }

    /// Modal mass `M_mn = tr Q_mn + (ΨᵀIΨ)_mn` (eq. (11.5)).
    pub fn modal_mass(&self) -> DMatrix<f64> {
        let nm = self.n_modes();
        DMatrix::from_fn(nm, nm, |m, n| {
            self.shape_shape[m * nm + n].trace() + self.rotary_shape_shape[(m, n)]
        })
    }

    /// The deformed-body sums at `η`, `η̇` (body axes, eq. (11.3), (11.6)):
    /// `s = Σ mρ`, `ṡ = Σ mρ̇`, `J = Σ m(|ρ|²1 − ρρᵀ) + Σ I`,
    /// `N = Σ m ρ ρ̇ᵀ` and `h_el = Σ m ρ × ρ̇ + Σ IΨ η̇ = vee(Nᵀ − N) + Σ IΨ η̇`
    /// (eq. (11.6)).
    #[inline]
    pub fn deformed(&self, eta: &[f64], eta_d: &[f64]) -> Deformed {
        let nm = eta.len();
        let mut s = self.first_moment;
        let mut s_dot = Vector3::zeros();
        let mut j = self.inertia;
        let mut n_mat = Matrix3::zeros();
        let mut y = Matrix3::zeros();
        let mut rot_h = Vector3::zeros();
        for m in 0..nm {
            s += self.shape[m] * eta[m];
            s_dot += self.shape[m] * eta_d[m];
            j += self.inertia1[m] * eta[m];
            n_mat += self.position_shape[m] * eta_d[m];
            rot_h += self.rotary_shape[m] * eta_d[m];
            for n in 0..nm {
                let q = &self.shape_shape[m * nm + n];
                y += q * (eta[m] * eta[n]);
                n_mat += q * (eta[m] * eta_d[n]);
            }
        }
        j += Matrix3::identity() * y.trace() - y;
        // Σ m ρ × ρ̇ = vee(Σ m (ρ̇ρᵀ − ρρ̇ᵀ)) = vee(Nᵀ − N), since
        // [a × b]× = b aᵀ − a bᵀ; plus the rotary part Σ IΨ η̇.
        let h_el = Vector3::new(
            n_mat[(1, 2)] - n_mat[(2, 1)],
            n_mat[(2, 0)] - n_mat[(0, 2)],
            n_mat[(0, 1)] - n_mat[(1, 0)],
        ) + rot_h;
        Deformed {
            s,
            s_dot,
            j,
            n: n_mat,
            h_el,
        }
    }

    /// `B_m(η) = B_m⁰ + Σ_n η_n X_nm`: `Σ m ρ × Φ_m + Σ IΨ_m` (eq. (11.4)).
    #[inline]
    pub fn moment(&self, eta: &[f64], m: usize) -> Vector3<f64> {
        let nm = eta.len();
        let mut b = self.moment0[m];
        for n in 0..nm {
            b += self.cross[n * nm + m] * eta[n];
        }
        b
    }

    /// `R_m(η) = Σ m Φ_m ρᵀ = P_mᵀ + Σ_n η_n Q_mn` (eq. (11.7)).
    #[inline]
    pub fn shape_position(&self, eta: &[f64], m: usize) -> Matrix3<f64> {
        let nm = eta.len();
        let mut r = self.position_shape[m].transpose();
        for n in 0..nm {
            r += self.shape_shape[m * nm + n] * eta[n];
        }
        r
    }
}

/// Sums of a deformed SID body at one state, body axes (eq. (11.3), (11.6)).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Deformed {
    /// `s = Σ m ρ = c + Σ A_m η_m`.
    pub s: Vector3<f64>,
    /// `ṡ = Σ m ρ̇ = Σ A_m η̇_m`.
    pub s_dot: Vector3<f64>,
    /// Inertia about the body origin, rotary inertia included.
    pub j: Matrix3<f64>,
    /// `N = Σ m ρ ρ̇ᵀ`.
    pub n: Matrix3<f64>,
    /// `h_el = Σ m ρ × ρ̇ + Σ I Ψ η̇ = Σ_m B_m(η) η̇_m`.
    pub h_el: Vector3<f64>,
}
