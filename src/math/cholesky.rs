//! In-place Cholesky factorisation `A = Rᵀ R` (R upper triangular) and solve
//! on a preallocated column-major buffer, so that the stepping path never
//! allocates. Upper storage keeps every inner product on contiguous column
//! slices.

use nalgebra::DMatrix;

/// Error when the matrix is not (numerically) positive definite.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NotPositiveDefinite {
    pub pivot: usize,
    pub value: f64,
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Factorises the `n×n` matrix `a` (its upper triangle is read, the lower
/// is not referenced) in place: on return its upper triangle holds `R`.
pub fn factor(a: &mut DMatrix<f64>, n: usize) -> Result<(), NotPositiveDefinite> {
    assert!(a.nrows() == n && a.ncols() == n);
    let s = a.as_mut_slice();
    for j in 0..n {
        let (left, right) = s.split_at_mut(j * n);
        let col_j = &mut right[..n];
        for i in 0..j {
            let col_i = &left[i * n..i * n + n];
            let v = (col_j[i] - dot(&col_i[..i], &col_j[..i])) / col_i[i];
            col_j[i] = v;
        }
        let d = col_j[j] - dot(&col_j[..j], &col_j[..j]);
        if d <= 0.0 || !d.is_finite() {
            return Err(NotPositiveDefinite { pivot: j, value: d });
        }
        col_j[j] = d.sqrt();
    }
    Ok(())
}

/// Solves `Rᵀ R x = b` in place (`b` becomes `x`) with the factor of
/// [`factor`].
pub fn solve_in_place(r: &DMatrix<f64>, n: usize, b: &mut [f64]) {
    let s = r.as_slice();
    // Rᵀ y = b.
    for i in 0..n {
        let col = &s[i * n..i * n + n];
        b[i] = (b[i] - dot(&col[..i], &b[..i])) / col[i];
    }
    // R x = y, column by column.
    for i in (0..n).rev() {
        let col = &s[i * n..i * n + n];
        let xi = b[i] / col[i];
        b[i] = xi;
        for (bk, rk) in b[..i].iter_mut().zip(&col[..i]) {
            *bk -= rk * xi;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solves_a_spd_system() {
        let n = 7;
        let b = DMatrix::from_fn(n, n, |i, j| ((i * 7 + j * 3) % 5) as f64 - 2.0);
        let a = &b * b.transpose() + DMatrix::identity(n, n);
        let x_true: Vec<f64> = (0..n).map(|i| i as f64 - 1.5).collect();
        let rhs = &a * nalgebra::DVector::from_column_slice(&x_true);
        let mut l = a.clone();
        factor(&mut l, n).unwrap();
        let mut x = rhs.as_slice().to_vec();
        solve_in_place(&l, n, &mut x);
        for i in 0..n {
            assert!((x[i] - x_true[i]).abs() < 1e-12);
        }
    }

    #[test]
    fn rejects_indefinite() {
        let mut a = DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 2.0, 1.0]);
        // The second pivot is 1 − 2² < 0.
        assert_eq!(factor(&mut a, 2).unwrap_err().pivot, 1);
    }
}
