//! The geometric stiffness per unit load in the layout of SID's equations
//! of motion (Wallrapp 1994; docs/derivation.md eq. (10.30)–(10.34)): the
//! order-1 Taylor terms `Ct.M1`, `Cr.M1`, `Oe.M1` of the modal rows,
//! their geometric parts only, and the exact map to and from gyroflex's 12
//! load cases `K_σ[e_i]`, `K_σ[p_j e_i]` (eq. (10.16)).
//!
//! SID's modal rows carry, on the left side, the stiffness
//! `Σ_i a_i Ct1_i + Σ_k α_k Cr1_k + Σ_c ω_q,c Oe1_c` (eq. (10.30)), with
//! `a`, `α`, `ω` the body frame's acceleration, angular acceleration and
//! rate in body axes and `ω_q` ordered as [`OMEGA_Q`].

use nalgebra::{DMatrix, Matrix3, Vector3};

/// The centrifugal products `ω_q,c = ω_i ω_j` in SID's order (Wallrapp
/// 1994): `[ω_x², ω_y², ω_z², ω_xω_y, ω_yω_z, ω_xω_z]`, as `(i, j)`. (welib's
/// `sid.py` orders the last three `xy, xz, yz`; this file follows the
/// standard's paper.)
pub const OMEGA_Q: [(usize, usize); 6] = [(0, 0), (1, 1), (2, 2), (0, 1), (1, 2), (0, 2)];

/// `ω_q` of `ω` in the order of [`OMEGA_Q`].
pub fn omega_q(w: &Vector3<f64>) -> [f64; 6] {
    OMEGA_Q.map(|(i, j)| w[i] * w[j])
}

/// The geometric parts of SID's `Ct.M1`, `Cr.M1` and `Oe.M1`, one n×n
/// matrix (modal row, modal coordinate) per acceleration component,
/// angular-acceleration component and centrifugal product.
#[derive(Debug, Clone, PartialEq)]
pub struct SidStiffness {
    /// `Ct1[i]`: per unit translational acceleration `a_i`.
    pub ct1: [DMatrix<f64>; 3],
    /// `Cr1[k]`: per unit angular acceleration `α_k`.
    pub cr1: [DMatrix<f64>; 3],
    /// `Oe1[c]`: per unit centrifugal product `ω_q,c` ([`OMEGA_Q`]).
    pub oe1: [DMatrix<f64>; 6],
}

/// The index `k` and sign of `ε_ijk` for `i ≠ j` (`+1` for `(x, y)`, `(y, z)`,
/// `(z, x)`).
fn levi_civita(i: usize, j: usize) -> (usize, f64) {
    let k = 3 - i - j;
    let s = if (j + 3 - i) % 3 == 1 { 1.0 } else { -1.0 };
    (k, s)
}

impl SidStiffness {
    /// From gyroflex's load cases `translation[i] = K_σ[e_i]` and
    /// `linear[i][j] = K_σ[p_j e_i]`, eq. (10.31)–(10.32):
    /// `Ct1_i = −K_i`, `Cr1_k = Σ_ij ε_ijk K_ij`, and, for `ω_q,c = ω_a ω_b`,
    /// `Oe1_c = tr K_·· − K_aa` when `a = b`, `−(K_ab + K_ba)` otherwise.
    pub fn from_load_cases(
        translation: &[DMatrix<f64>; 3],
        linear: &[[DMatrix<f64>; 3]; 3],
    ) -> Self {
        let n = translation[0].nrows();
        let ct1 = std::array::from_fn(|i| -&translation[i]);
        let mut cr1: [DMatrix<f64>; 3] = std::array::from_fn(|_| DMatrix::zeros(n, n));
        for (i, row) in linear.iter().enumerate() {
            for (j, l) in row.iter().enumerate() {
                if i != j {
                    let (k, s) = levi_civita(i, j);
                    cr1[k] += l * s;
                }
            }
        }
        let oe1 = OMEGA_Q.map(|(a, b)| {
            if a == b {
                let (p, q) = ((a + 1) % 3, (a + 2) % 3);
                &linear[p][p] + &linear[q][q]
            } else {
                -(&linear[a][b] + &linear[b][a])
            }
        });
        SidStiffness { ct1, cr1, oe1 }
    }

    /// The inverse, eq. (10.33): `K_i = −Ct1_i`,
    /// `K_aa = ½ (Σ_b Oe1_bb − 2 Oe1_aa)` and, for `a ≠ b` with
    /// `ε_abk = s`, `K_ab = ½ (s Cr1_k − Oe1_ab)`.
    pub fn to_load_cases(&self) -> ([DMatrix<f64>; 3], [[DMatrix<f64>; 3]; 3]) {
        let translation = std::array::from_fn(|i| -&self.ct1[i]);
        let diag = |a: usize| {
            let (p, q) = ((a + 1) % 3, (a + 2) % 3);
            (&self.oe1[p] + &self.oe1[q] - &self.oe1[a]) * 0.5
        };
        let off = |a: usize, b: usize| {
            let c = OMEGA_Q
                .iter()
                .position(|&(i, j)| (i, j) == (a.min(b), a.max(b)))
                .expect("every pair is in OMEGA_Q");
            let (k, s) = levi_civita(a, b);
            (&self.cr1[k] * s - &self.oe1[c]) * 0.5
        };
        let linear = std::array::from_fn(|a| {
            std::array::from_fn(|b| if a == b { diag(a) } else { off(a, b) })
        });
        (translation, linear)
    }

    /// SID's stiffness of the modal rows at the frame's acceleration `a`,
    /// angular acceleration `α` and rate `ω` (body axes), eq. (10.30):
    /// `Σ_i a_i Ct1_i + Σ_k α_k Cr1_k + Σ_c ω_q,c Oe1_c`.
    pub fn stiffness_at(
        &self,
        a: &Vector3<f64>,
        alpha: &Vector3<f64>,
        w: &Vector3<f64>,
    ) -> DMatrix<f64> {
        let n = self.ct1[0].nrows();
        let mut k = DMatrix::zeros(n, n);
        for i in 0..3 {
            k += &self.ct1[i] * a[i] + &self.cr1[i] * alpha[i];
        }
        for (c, wq) in omega_q(w).into_iter().enumerate() {
            k += &self.oe1[c] * wq;
        }
        k
    }
}

/// The rigid-motion field of eq. (10.16) without gravity, `b_0 = −a`,
/// `B = −α̃ − ω̃ω̃`, for comparing eq. (10.30) with gyroflex's `K_g`.
pub fn rigid_field(
    a: &Vector3<f64>,
    alpha: &Vector3<f64>,
    w: &Vector3<f64>,
) -> (Vector3<f64>, Matrix3<f64>) {
    let (al, wx) = (crate::math::skew(alpha), crate::math::skew(w));
    (-a, -al - wx * wx)
}
