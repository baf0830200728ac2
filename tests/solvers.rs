//! The Dormand–Prince pairs and their dense outputs on problems with known
//! solutions (docs/solvers.md §2): the tableaus satisfy their order
//! conditions, the global error of a fixed step falls at the pair's order,
//! the dense output falls at its order between the steps.

use gyroflex::integrate::adaptive::{Adaptive, Pair, Tolerances};
use gyroflex::integrate::dop853::{Dop853Pair, BHH, ER};
use gyroflex::integrate::dopri5::{Dopri5Pair, E};
use gyroflex::integrate::tableau::conditions::{nested_defect, quadrature_defect, row_sum_defect};
use gyroflex::integrate::tableau::Tableau;
use gyroflex::integrate::OdeSystem;

/// A smooth nonlinear problem with a closed-form solution: `ẏ1 = y2,
/// ẏ2 = −y1` (a rotation) coupled to `ẏ3 = y2 y3`, so that `y1 = sin t`,
/// `y2 = cos t`, `y3 = exp(sin t)`.
struct Smooth;

impl OdeSystem for Smooth {
    type Error = ();
    fn derivative(&mut self, _t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), ()> {
        dx[0] = x[1];
        dx[1] = -x[0];
        dx[2] = x[1] * x[2];
        Ok(())
    }
    fn project(&mut self, _x: &mut [f64]) -> bool {
        false
    }
}

fn exact(t: f64) -> [f64; 3] {
    [t.sin(), t.cos(), t.sin().exp()]
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// Tolerances that accept every step: the pair runs at the fixed step `h`.
fn fixed(h: f64) -> Tolerances {
    Tolerances {
        rtol: 1e30,
        atol: 1e30,
        h_max: h,
        h_min: 0.0,
    }
}

/// The error at t = 2 of `Adaptive<P>` at the fixed step `h`.
fn global_error<P: Pair>(h: f64) -> f64 {
    let mut x = exact(0.0);
    let mut a = Adaptive::<P>::new(3, h);
    a.integrate(&mut Smooth, &fixed(h), 0.0, 2.0, &mut x)
        .unwrap();
    max_diff(&x, &exact(2.0))
}

/// The largest dense-output error inside the steps of one run at the fixed
/// step `h` (θ = 0.1, 0.3, …, 0.9 of every step).
fn dense_error<P: Pair>(h: f64) -> f64 {
    let mut a = Adaptive::<P>::new(3, h);
    let tol = fixed(h);
    let (mut t, mut worst, mut out) = (0.0, 0.0f64, [0.0; 3]);
    while t < 2.0 - 1e-12 {
        // Each step restarts from the exact solution, so that the dense
        // output's own error is measured, not the propagated one.
        let mut x = exact(t);
        a.invalidate();
        let t1 = a.step(&mut Smooth, &tol, t, 2.0, &mut x).unwrap();
        a.prepare_dense(&mut Smooth).unwrap();
        for m in 0..5 {
            let tm = t + (0.1 + 0.2 * m as f64) * (t1 - t);
            a.interpolate(tm, &mut out);
            worst = worst.max(max_diff(&out, &exact(tm)));
        }
        t = t1;
    }
    worst
}

/// `log2(e(h)/e(h/2))` averaged over two halvings from `h`.
fn observed_order(e: impl Fn(f64) -> f64, h: f64) -> f64 {
    let (e1, e2, e3) = (e(h), e(h / 2.0), e(h / 4.0));
    eprintln!("errors {e1:.3e} {e2:.3e} {e3:.3e}");
    0.5 * ((e1 / e2).log2() + (e2 / e3).log2())
}

/// The quadrature conditions `Σ b_i c_i^(q−1) = 1/q` up to the order, the
/// tall-tree conditions `Σ b_i a_ij c_j^(q−1) = 1/(q(q+1))`, and the row
/// sums `Σ_j a_ij = c_i`, to round-off of the printed digits (the DOP853
/// coefficients are given to 30 digits, so 1e-14 is a wrong digit).
fn check_conditions(tab: &Tableau, order: u32) {
    let rows = row_sum_defect(tab);
    let quad = quadrature_defect(tab, tab.b, order);
    let nested = nested_defect(tab, tab.b, order);
    eprintln!("row sums {rows:.1e}, quadrature {quad:.1e}, nested {nested:.1e}");
    assert!(rows < 1e-14, "row sums off by {rows:e}");
    assert!(quad < 1e-14, "quadrature conditions off by {quad:e}");
    assert!(nested < 1e-14, "tall-tree conditions off by {nested:e}");
    // One order more fails: the conditions measure something.
    assert!(quadrature_defect(tab, tab.b, order + 1) > 1e-6);
}

#[test]
fn dopri5_tableau_meets_the_order_5_conditions() {
    check_conditions(&Dopri5Pair::TABLEAU, 5);
    // b − b̂ integrates polynomials of degree < 4 to zero (b̂ has order 4).
    for q in 1..=4 {
        let s: f64 = E
            .iter()
            .map(|&(i, e)| e * Dopri5Pair::TABLEAU.c[i].powi(q - 1))
            .sum();
        assert!(s.abs() < 1e-15, "E, q = {q}: {s:e}");
    }
}

#[test]
fn dop853_tableau_meets_the_order_8_conditions() {
    check_conditions(&Dop853Pair::TABLEAU, 8);
    let c = Dop853Pair::TABLEAU.c;
    // The fifth-order error weights integrate degree < 5 to zero; the
    // third-order formula bhh integrates degree < 3 exactly.
    for q in 1..=5 {
        let s: f64 = ER.iter().map(|&(i, e)| e * c[i].powi(q - 1)).sum();
        assert!(s.abs() < 1e-13, "ER, q = {q}: {s:e}");
    }
    for q in 1..=3 {
        let s: f64 = BHH.iter().map(|&(i, b)| b * c[i].powi(q - 1)).sum();
        assert!((s - 1.0 / q as f64).abs() < 1e-14, "BHH, q = {q}: {s:e}");
    }
}

/// Step halving on the smooth problem: DOPRI5's global error falls at
/// order 5 (observed within [4.6, 5.6]: the asymptotic regime with room
/// for the next term), DOP853's at order 8 (within [7.4, 8.8]); the steps
/// are chosen so that the smallest error is far above round-off (≥ 1e-13).
#[test]
fn global_error_falls_at_the_order_of_the_pair() {
    let p5 = observed_order(global_error::<Dopri5Pair>, 0.1);
    let p8 = observed_order(global_error::<Dop853Pair>, 0.4);
    eprintln!("observed orders: DOPRI5 {p5:.2}, DOP853 {p8:.2}");
    assert!((4.6..5.6).contains(&p5), "DOPRI5 order {p5}");
    assert!((7.4..8.8).contains(&p8), "DOP853 order {p8}");
}

/// The dense outputs' local error inside a step falls as h^(p+1) for an
/// interpolant of order p: DOPRI5's (order 4) by ≥ 2^4.5 per halving,
/// DOP853's (order 7) by ≥ 2^7.5, so that a wrong digit in a dense
/// coefficient (which leaves a lower-order term) is caught.
#[test]
fn dense_output_error_falls_at_its_order() {
    let d5 = observed_order(dense_error::<Dopri5Pair>, 0.2);
    let d8 = observed_order(dense_error::<Dop853Pair>, 0.4);
    eprintln!("dense orders: DOPRI5 {d5:.2}, DOP853 {d8:.2}");
    assert!(d5 > 4.5, "DOPRI5 dense order {d5}");
    assert!(d8 > 7.5, "DOP853 dense order {d8}");
}

/// At the tolerance the adaptive pairs meet it: the global error at t = 2
/// at rtol = atol = 1e-10 is below 1e-8 for both (error proportionality:
/// the global error is a modest multiple of the local tolerance on this
/// non-stiff problem), and DOP853 needs fewer evaluations than DOPRI5.
#[test]
fn adaptive_pairs_meet_their_tolerance() {
    let tol = Tolerances {
        rtol: 1e-10,
        atol: 1e-10,
        h_max: 1.0,
        h_min: 0.0,
    };
    let mut evals = Vec::new();
    for run in 0..2 {
        let mut x = exact(0.0);
        let n = if run == 0 {
            let mut a = Adaptive::<Dopri5Pair>::new(3, 1e-3);
            a.integrate(&mut Smooth, &tol, 0.0, 2.0, &mut x).unwrap();
            a.evaluations
        } else {
            let mut a = Adaptive::<Dop853Pair>::new(3, 1e-3);
            a.integrate(&mut Smooth, &tol, 0.0, 2.0, &mut x).unwrap();
            a.evaluations
        };
        let e = max_diff(&x, &exact(2.0));
        eprintln!("run {run}: error {e:.2e}, {n} evaluations");
        assert!(e < 1e-8, "error {e}");
        evals.push(n);
    }
    assert!(evals[1] < evals[0], "{evals:?}");
}
