//! The state update `x ← x + h·Δ` with compensated (Kahan) summation
//! (docs/solvers.md §4, eq. (S6)): the low-order bits each addition drops
//! are carried in `carry` and added back at the next step, so the round-off
//! of a long run stays at a few ulps instead of growing with the number of
//! steps.

/// `x_new = x + (h·dir + carry)`, with the new carry `(h·dir + carry) −
/// (x_new − x)`; `x_new` and `carry_new` are written, `x` and `carry` are
/// read (so a rejected step leaves both untouched).
pub fn add_step(
    x: &[f64],
    carry: &[f64],
    h: f64,
    dir: &[f64],
    x_new: &mut [f64],
    carry_new: &mut [f64],
) {
    for i in 0..x.len() {
        let inc = h * dir[i] + carry[i];
        let sum = x[i] + inc;
        carry_new[i] = inc - (sum - x[i]);
        x_new[i] = sum;
    }
}

#[cfg(test)]
mod tests {
    use super::add_step;

    /// Adding 1e-17 to 1.0 ten million times: plain summation never moves
    /// (1e-17 is below half an ulp of 1), compensated summation reaches
    /// 1 + 1e-10 to within one ulp.
    #[test]
    fn compensated_sum_keeps_increments_below_an_ulp() {
        let (mut x, mut c) = ([1.0], [0.0]);
        let (mut xn, mut cn) = ([0.0], [0.0]);
        let mut plain = 1.0f64;
        for _ in 0..10_000_000 {
            add_step(&x, &c, 1e-17, &[1.0], &mut xn, &mut cn);
            x = xn;
            c = cn;
            plain += 1e-17;
        }
        assert_eq!(plain, 1.0);
        assert!((x[0] - (1.0 + 1e-10)).abs() <= f64::EPSILON, "{}", x[0]);
    }
}
