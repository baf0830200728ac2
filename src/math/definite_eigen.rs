//! The symmetric-definite eigenproblem `K φ = λ M φ` by the Cholesky
//! route (docs/beam.md (B.13)): `M = L Lᵀ`, the standard symmetric problem
//! `(L⁻¹ K L⁻ᵀ) ψ = λ ψ` (nalgebra's `SymmetricEigen`), `φ = L⁻ᵀ ψ`.

use nalgebra::{DMatrix, DVector, SymmetricEigen};

/// Eigenvalues (unsorted) and eigenvectors (`Φᵀ M Φ = I` to round-off) of
/// `K φ = λ M φ` for symmetric `K` and the Cholesky factor `l` of `M`;
/// `None` if `l` is singular.
pub fn definite_eigen(l: &DMatrix<f64>, k: &DMatrix<f64>) -> Option<(DVector<f64>, DMatrix<f64>)> {
    let lk = l.solve_lower_triangular(k)?;
    let a = l.solve_lower_triangular(&lk.transpose())?;
    let eig = SymmetricEigen::new((&a + a.transpose()) * 0.5);
    let phi = l.transpose().solve_upper_triangular(&eig.eigenvectors)?;
    Some((eig.eigenvalues, phi))
}
