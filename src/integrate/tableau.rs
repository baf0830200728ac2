//! Explicit Runge–Kutta tableaus stored by their nonzero coefficients, and
//! the one loop that evaluates a stage (docs/solvers.md §2, eq. (S1)).

/// One row of a Butcher tableau: `(j, a_ij)` for the nonzero `a_ij`.
pub type Row = &'static [(usize, f64)];

/// An explicit tableau: stage `i` is evaluated at `t + c[i] h`, at the
/// point `y + h Σ_j a[i][j] k_j` (stage 0 is `f(t, y)`, row 0 empty); the
/// solution is `y + h Σ_j b_j k_j`.
#[derive(Debug, Clone, Copy)]
pub struct Tableau {
    pub c: &'static [f64],
    pub a: &'static [Row],
    pub b: Row,
}

/// `out = y + h Σ_(j, a) ∈ row a k_j`, eq. (S1).
pub fn stage_point(y: &[f64], h: f64, row: Row, k: &[Vec<f64>], out: &mut [f64]) {
    weighted_sum(Some(y), h, row, k, out);
}

/// `out = Σ_(j, w) ∈ row w k_j` (the increment direction of a step).
pub fn combination(row: Row, k: &[Vec<f64>], out: &mut [f64]) {
    weighted_sum(None, 1.0, row, k, out);
}

/// `out_i = y_i + Σ_(j, a) ∈ row (scale a) k_j,i` (from 0 without `y`),
/// the terms added in the row's order (so the sums are those of the
/// term-by-term passes, bit for bit), in one pass over the components
/// with the row's length a compile-time constant: each component is
/// loaded, summed and stored once, not once per term.
fn weighted_sum(y: Option<&[f64]>, scale: f64, row: Row, k: &[Vec<f64>], out: &mut [f64]) {
    macro_rules! by_len {
        ($($m:literal)*) => {
            match row.len() {
                $($m => {
                    let c: [f64; $m] = std::array::from_fn(|t| scale * row[t].1);
                    let ks: [&[f64]; $m] = std::array::from_fn(|t| &k[row[t].0][..]);
                    fused::<$m>(y, &c, &ks, out)
                })*
                _ => {
                    match y {
                        Some(y) => out.copy_from_slice(y),
                        None => out.iter_mut().for_each(|o| *o = 0.0),
                    }
                    for &(j, a) in row {
                        let ca = scale * a;
                        for (o, kj) in out.iter_mut().zip(&k[j]) {
                            *o += ca * kj;
                        }
                    }
                }
            }
        };
    }
    by_len!(0 1 2 3 4 5 6 7 8 9 10 11 12)
}

#[inline(always)]
fn fused<const M: usize>(y: Option<&[f64]>, c: &[f64; M], ks: &[&[f64]; M], out: &mut [f64]) {
    let n = out.len();
    let ks: [&[f64]; M] = std::array::from_fn(|t| &ks[t][..n]);
    match y {
        Some(y) => {
            let y = &y[..n];
            for i in 0..n {
                let mut o = y[i];
                for t in 0..M {
                    o += c[t] * ks[t][i];
                }
                out[i] = o;
            }
        }
        None => {
            for (i, o) in out.iter_mut().enumerate() {
                let mut s = 0.0;
                for t in 0..M {
                    s += c[t] * ks[t][i];
                }
                *o = s;
            }
        }
    }
}

/// Evaluates `stages` of `tab` from `(t, y)` with step `h` (`step = (t,
/// h)`) into `k` (the stages before them must hold their derivatives);
/// `tmp` is scratch of the state's length.
pub fn eval_stages<E>(
    f: &mut impl FnMut(f64, &[f64], &mut [f64]) -> Result<(), E>,
    tab: &Tableau,
    stages: std::ops::Range<usize>,
    (t, h): (f64, f64),
    y: &[f64],
    k: &mut [Vec<f64>],
    tmp: &mut [f64],
) -> Result<(), E> {
    for i in stages {
        let (done, rest) = k.split_at_mut(i);
        stage_point(y, h, tab.a[i], done, tmp);
        f(t + tab.c[i] * h, tmp, &mut rest[0])?;
    }
    Ok(())
}

/// The order conditions of a tableau up to order 8 that the tests check
/// (Hairer–Nørsett–Wanner, *Solving ODEs I*, §II.2, Table 2.2): the
/// quadrature conditions `Σ b_i c_i^(q−1) = 1/q` and the simplifying
/// conditions `Σ_j a_ij = c_i`.
pub mod conditions {
    use super::Tableau;

    /// Largest `|Σ_j a_ij − c_i|` over the stages.
    pub fn row_sum_defect(tab: &Tableau) -> f64 {
        let mut worst: f64 = 0.0;
        for (i, row) in tab.a.iter().enumerate() {
            let s: f64 = row.iter().map(|&(_, a)| a).sum();
            worst = worst.max((s - tab.c[i]).abs());
        }
        worst
    }

    /// `|Σ_i b_i c_i^(q−1) − 1/q|` for `q = 1..=order`, the largest.
    pub fn quadrature_defect(tab: &Tableau, weights: super::Row, order: u32) -> f64 {
        let mut worst: f64 = 0.0;
        for q in 1..=order {
            let s: f64 = weights
                .iter()
                .map(|&(i, b)| b * tab.c[i].powi(q as i32 - 1))
                .sum();
            worst = worst.max((s - 1.0 / q as f64).abs());
        }
        worst
    }

    /// `|Σ_i b_i c_i^(q−1) − 1/q|` for the first `q` that fails by more
    /// than `tol`, or `None` when all up to `max` hold (the order of the
    /// quadrature).
    pub fn quadrature_order(tab: &Tableau, weights: super::Row, max: u32, tol: f64) -> u32 {
        for q in 1..=max {
            if quadrature_defect(tab, weights, q) > tol {
                return q - 1;
            }
        }
        max
    }

    /// `Σ_i b_i Σ_j a_ij c_j^(q−1) − 1/(q(q+1))` for `q = 1..=order−1`, the
    /// largest (the tall-tree conditions `Σ b_i a_ij c_j^(q−1) = 1/(q(q+1))`).
    pub fn nested_defect(tab: &Tableau, weights: super::Row, order: u32) -> f64 {
        let mut worst: f64 = 0.0;
        for q in 1..order {
            let mut s = 0.0;
            for &(i, b) in weights {
                for &(j, a) in tab.a[i] {
                    s += b * a * tab.c[j].powi(q as i32 - 1);
                }
            }
            let want = 1.0 / (q as f64 * (q as f64 + 1.0));
            worst = worst.max((s - want).abs());
        }
        worst
    }
}
