//! The consistent geometric stiffening against an independent model
//! (docs/derivation.md §10, eq. (10.10)–(10.13)): the Kane–Ryan–Banerjee
//! spin-up of a cantilever on a rotating base at Ω_s = 4, 6 and 10 rad/s.
//!
//! The reference below shares no code with the engine. It is the linear
//! floating-frame Euler–Bernoulli beam in the rotating frame with the
//! consistent geometric stiffness of the centrifugal axial force
//! `N(x) = ρA Ω² (L² − x²)/2` (root on the spin axis, bending in the plane
//! of rotation):
//!
//! `ρA (v̈ + Ω̇ x − Ω² v) + EI v'''' − (N v')' = 0`,
//!
//! discretized by its own Hermite-cubic finite elements (element matrices by
//! 5-point Gauss quadrature), reduced to its own clamped modes (symmetric
//! eigen-solve of `K φ = λ M φ`), with the base rate `Ω(t)` and `Ω̇(t)` of
//! the spin-up profile in closed form and a fixed-step RK4 integrator.
//! Both use the same mesh (10 elements) and the same number of in-plane
//! modes (6), so the comparison is of the formulations; the reference is
//! also run on 20 elements and 10 modes to show that the discretization
//! is converged at the level compared.

use gyroflex::scenarios::spin_up::{spin_up_case, SpinUpCase, T_UP};
use nalgebra::{DMatrix, DVector};

const LENGTH: f64 = 10.0;
const EI: f64 = 1.4e4;
const RHO_A: f64 = 1.2;

/// Base rate and angular acceleration of the spin-up profile,
/// θ(t) = (Ω_s/T)(t²/2 + (T/2π)² (cos(2πt/T) − 1)) for t < T.
fn base_rate(omega_s: f64, t: f64) -> (f64, f64) {
    if t >= T_UP {
        return (omega_s, 0.0);
    }
    let k = 2.0 * std::f64::consts::PI / T_UP;
    (
        omega_s / T_UP * (t - (k * t).sin() / k),
        omega_s / T_UP * (1.0 - (k * t).cos()),
    )
}

/// 5-point Gauss–Legendre on [−1, 1] (exact to degree 9).
const GAUSS5: [(f64, f64); 5] = [
    (-0.906_179_845_938_664, 0.236_926_885_056_189_1),
    (-0.538_469_310_105_683_1, 0.478_628_670_499_366_5),
    (0.0, 0.568_888_888_888_888_9),
    (0.538_469_310_105_683_1, 0.478_628_670_499_366_5),
    (0.906_179_845_938_664, 0.236_926_885_056_189_1),
];

/// Hermite cubics on an element of length `h` at `s ∈ [0, 1]`: values,
/// first and second x-derivatives, DOFs `[v_a, v'_a, v_b, v'_b]`.
fn hermite(s: f64, h: f64) -> ([f64; 4], [f64; 4], [f64; 4]) {
    let n = [
        1.0 - 3.0 * s * s + 2.0 * s * s * s,
        h * (s - 2.0 * s * s + s * s * s),
        3.0 * s * s - 2.0 * s * s * s,
        h * (-s * s + s * s * s),
    ];
    let d = [
        (-6.0 * s + 6.0 * s * s) / h,
        1.0 - 4.0 * s + 3.0 * s * s,
        (6.0 * s - 6.0 * s * s) / h,
        -2.0 * s + 3.0 * s * s,
    ];
    let dd = [
        (-6.0 + 12.0 * s) / (h * h),
        (-4.0 + 6.0 * s) / h,
        (6.0 - 12.0 * s) / (h * h),
        (-2.0 + 6.0 * s) / h,
    ];
    (n, d, dd)
}

/// The reduced rotating beam: modal stiffness `Λ`, centrifugal geometric
/// stiffness at unit rate `G`, Euler load `F` (`∫ ρA x φ dx`), tip shape.
struct Reference {
    lambda: DVector<f64>,
    kg: DMatrix<f64>,
    load: DVector<f64>,
    tip: DVector<f64>,
}

impl Reference {
    fn new(elements: usize, modes: usize) -> Reference {
        let n = 2 * elements;
        let h = LENGTH / elements as f64;
        let (mut m, mut k, mut kg): (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) = (
            DMatrix::zeros(n, n),
            DMatrix::zeros(n, n),
            DMatrix::zeros(n, n),
        );
        let mut f: DVector<f64> = DVector::zeros(n);
        for e in 0..elements {
            // Global DOF of local DOF i (root node clamped).
            let dof = |i: usize| (2 * e + i).checked_sub(2);
            for &(g, w) in &GAUSS5 {
                let s = 0.5 * (g + 1.0);
                let wx = 0.5 * w * h;
                let x = (e as f64 + s) * h;
                let axial = 0.5 * RHO_A * (LENGTH * LENGTH - x * x);
                let (nv, d, dd) = hermite(s, h);
                for i in 0..4 {
                    let Some(gi) = dof(i) else { continue };
                    f[gi] += wx * RHO_A * x * nv[i];
                    for j in 0..4 {
                        let Some(gj) = dof(j) else { continue };
                        m[(gi, gj)] += wx * RHO_A * nv[i] * nv[j];
                        k[(gi, gj)] += wx * EI * dd[i] * dd[j];
                        kg[(gi, gj)] += wx * axial * d[i] * d[j];
                    }
                }
            }
        }
        // K φ = λ M φ through M = L Lᵀ: L⁻¹ K L⁻ᵀ y = λ y, φ = L⁻ᵀ y.
        let l = m.clone().cholesky().expect("mass matrix").l();
        let l_inv: DMatrix<f64> = l.clone().try_inverse().expect("Cholesky factor");
        let a = &l_inv * &k * l_inv.transpose();
        let a = (&a + a.transpose()) * 0.5;
        let eig = a.symmetric_eigen();
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by(|&p, &q| eig.eigenvalues[p].total_cmp(&eig.eigenvalues[q]));
        let phi = DMatrix::from_fn(n, modes, |r, c| {
            (l_inv.transpose() * eig.eigenvectors.column(order[c]))[r]
        });
        Reference {
            lambda: DVector::from_fn(modes, |c, _| eig.eigenvalues[order[c]]),
            kg: phi.transpose() * kg * &phi,
            load: phi.transpose() * f,
            tip: phi.row(n - 2).transpose(),
        }
    }

    /// `η̈ = −(Λ + Ω² (G − 1)) η − Ω̇ F` (stiffening) or without `G`.
    fn accel(&self, omega_s: f64, stiff: bool, t: f64, eta: &DVector<f64>) -> DVector<f64> {
        let (w, wd) = base_rate(omega_s, t);
        let mut a = -self.lambda.component_mul(eta) + eta * (w * w) - &self.load * wd;
        if stiff {
            a -= &self.kg * eta * (w * w);
        }
        a
    }

    /// RK4 at 1 ms (the lowest mode's period is 1.65 s; `h ω ≤ 0.4` up to
    /// the highest mode kept), sampled every 5 ms: (time, tip deflection).
    fn history(&self, omega_s: f64, stiff: bool, t_end: f64) -> Vec<(f64, f64)> {
        let nm = self.lambda.len();
        let (mut q, mut v) = (DVector::zeros(nm), DVector::zeros(nm));
        let dt = 1e-3;
        let steps = (t_end / dt).round() as usize;
        let mut out = Vec::new();
        for s in 0..steps {
            let t = s as f64 * dt;
            let k1v = self.accel(omega_s, stiff, t, &q);
            let k1q = v.clone();
            let q2 = &q + &k1q * (0.5 * dt);
            let k2v = self.accel(omega_s, stiff, t + 0.5 * dt, &q2);
            let k2q = &v + &k1v * (0.5 * dt);
            let q3 = &q + &k2q * (0.5 * dt);
            let k3v = self.accel(omega_s, stiff, t + 0.5 * dt, &q3);
            let k3q = &v + &k2v * (0.5 * dt);
            let q4 = &q + &k3q * dt;
            let k4v = self.accel(omega_s, stiff, t + dt, &q4);
            let k4q = &v + &k3v * dt;
            q += (k1q + k2q * 2.0 + k3q * 2.0 + k4q) * (dt / 6.0);
            v += (k1v + k2v * 2.0 + k3v * 2.0 + k4v) * (dt / 6.0);
            if (s + 1) % 5 == 0 {
                out.push(((s + 1) as f64 * dt, self.tip.dot(&q)));
            }
        }
        out
    }
}

fn minimum(h: &[(f64, f64)]) -> f64 {
    h.iter().map(|p| p.1).fold(f64::INFINITY, f64::min)
}

/// The engine (10 elements, 6 in-plane modes, consistent stiffening)
/// against the reference on the same mesh and modes over 30 s: the minimum
/// tip deflection to 1e-4 relative and the whole history to 1e-3 of its
/// peak (the tolerances; the engine's base motion is prescribed to
/// ~1e-6 and both integrators are far more accurate than that). The
/// reference on 20 elements and 10 modes agrees with it to 1e-4 as well,
/// so the discretization compared is converged at that level.
fn compare(omega_s: f64) {
    let case = SpinUpCase {
        omega_s,
        stiffening: true,
        elements: 10,
        modes: 6,
        in_plane_only: true,
    };
    let (eng, failed) = spin_up_case(&case, 30.0);
    assert!(failed.is_none(), "Ω_s = {omega_s}: failed at {failed:?}");
    let reference = Reference::new(10, 6).history(omega_s, true, 30.0);
    let fine = Reference::new(20, 10).history(omega_s, true, 30.0);
    assert_eq!(eng.len(), reference.len());
    let (me, mr, mf) = (minimum(&eng), minimum(&reference), minimum(&fine));
    let peak = reference.iter().map(|p| p.1.abs()).fold(0.0, f64::max);
    let worst = eng
        .iter()
        .zip(&reference)
        .map(|(a, b)| {
            assert!((a.0 - b.0).abs() < 1e-9);
            (a.1 - b.1).abs()
        })
        .fold(0.0, f64::max);
    let rel_min = (me - mr).abs() / mr.abs();
    let rel_fine = (mf - mr).abs() / mr.abs();
    eprintln!(
        "Ω_s = {omega_s}: min tip engine {me:.7} m, reference {mr:.7} m (rel {rel_min:.2e}), \
         20 el/10 modes {mf:.7} m (rel {rel_fine:.2e}); history max diff {worst:.3e} m = {:.2e} of peak {peak:.5} m",
        worst / peak
    );
    assert!(rel_min < 1e-4, "minimum tip deflection off by {rel_min:e}");
    assert!(
        worst < 1e-3 * peak,
        "history off by {:e} of the peak",
        worst / peak
    );
    assert!(rel_fine < 1e-4, "reference not converged: {rel_fine:e}");
}

#[test]
fn spin_up_to_4_rad_s_matches_the_linear_beam_with_geometric_stiffness() {
    compare(4.0);
}

#[test]
fn spin_up_to_6_rad_s_matches_the_linear_beam_with_geometric_stiffness() {
    compare(6.0);
}

#[test]
fn spin_up_to_10_rad_s_matches_the_linear_beam_with_geometric_stiffness() {
    compare(10.0);
}

/// Without stiffening the engine diverges at 6 rad/s as the reference
/// without `G` does: |tip| beyond 5 m (or a failed step) within 30 s.
#[test]
fn spin_up_to_6_rad_s_without_stiffening_diverges_like_the_reference() {
    let case = SpinUpCase {
        omega_s: 6.0,
        stiffening: false,
        elements: 10,
        modes: 6,
        in_plane_only: true,
    };
    let (eng, failed) = spin_up_case(&case, 30.0);
    let worst = eng.iter().map(|p| p.1.abs()).fold(0.0, f64::max);
    let reference = Reference::new(10, 6).history(6.0, false, 30.0);
    let ref_worst = reference.iter().map(|p| p.1.abs()).fold(0.0, f64::max);
    eprintln!(
        "without stiffening: engine {worst} m (failed at {failed:?}), reference {ref_worst:e} m"
    );
    assert!(failed.is_some() || worst > 5.0, "stayed bounded: {worst} m");
    assert!(ref_worst > 5.0);
}
