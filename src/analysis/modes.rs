//! Gyroelastic modal analysis at one state (docs/analysis.md §2).
//!
//! With the gimbals locked (`γ̇ = γ̈ = 0`) and the wheels at constant speed
//! (`Ω̇ = 0`), the homogeneous part of eq. (6.4) in the deflection
//! coordinates `x` (one per speed index, `ẋ = u`) is
//!
//! `M ẍ + (G + D) ẋ + K x = 0`,
//!
//! `M` symmetric positive definite, `G` skew-symmetric (the wheels'
//! gyroscopic coupling, linear in `Ω`), `D`, `K` the hinge and modal damping
//! and stiffness, plus the rest of eq. (6.4) linearized about the state by
//! [`super::moving_state`] (eqs. (A.6)–(A.9): the velocity stiffness and
//! Coriolis coupling of (A.1), gravity's (A.2), the rate-independent device
//! terms and the inertial `∂M/∂q u̇₀` of a non-equilibrium state, frozen in
//! time), so that about any state the eigenvalues are those of
//! `linearize`'s `A` (its `(δq, δu)` block, devices locked). Ignorable
//! coordinates (a free body's inertial translation) are eliminated first,
//! eq. (A.10).
//!
//! The quadratic problem is solved on its own frequency scale (docs/analysis.md
//! §2.1): first the undamped problem `K φ = ω² M φ` (symmetric, Cholesky of
//! `M`), mass-normalised `Φ`, modal coordinates `x = Φ ξ`:
//!
//! `ξ̈ + C̃ ξ̇ + Ω² ξ = 0`,  `C̃ = Φᵀ (G + D) Φ`,  `Ω = diag(ω)`.
//!
//! Modal coordinates with `ω² ≤ 1e3 n ε ω_max²` (the symmetric solve's
//! round-off: `K` singular, e.g. the hinge coordinates of a free or
//! spherical joint without springs, or a spring network with a rigid
//! motion) are rigid: the equations depend on their rates only, so their
//! positions are left out of the first-order state, which removes the
//! defective (Jordan) zero eigenvalues that round-off would perturb by √ε.
//! The others (`E`) enter scaled by their frequency:
//!
//! `y = [Ω_E ξ_E; ξ̇]`, `A = [[0, Ω_E S_E], [−S_Eᵀ Ω_E, −C̃]]`
//!
//! so that `‖A‖ ~ ω_max` (not `ω_max²` as in `[x; ẋ]`): an eigenvalue is
//! zero when `|λ| ≤ 1e3 dim ε ‖A‖_F` (its round-off), which a physical
//! mode many decades below the stiffest one is not. `A`'s eigenvalues
//! (faer's real non-symmetric eigendecomposition) are those of the
//! quadratic problem apart from one zero per rigid coordinate.

use crate::dynamics::{global_matrices, Workspace};
use crate::math::definite_eigen::definite_eigen;
use crate::model::Model;
use crate::system::Inputs;
use nalgebra::{Complex, DMatrix, DVector};

/// One oscillatory mode (eigenvalue with positive imaginary part; its
/// conjugate is the same mode).
#[derive(Debug, Clone)]
pub struct Mode {
    /// Damped frequency `Im λ / 2π` [Hz].
    pub frequency_hz: f64,
    /// Undamped natural frequency `|λ| / 2π` [Hz].
    pub natural_frequency_hz: f64,
    /// `−Re λ / |λ|` (negative: the mode grows).
    pub damping_ratio: f64,
    /// Eigenvalue `λ` of the first-order form [1/s].
    pub eigenvalue: Complex<f64>,
    /// Deflection shape `x` (per speed index), scaled so that its largest
    /// component is 1 (real).
    pub shape: DVector<Complex<f64>>,
    /// Coordinates carrying most of the mode's kinetic energy, with their
    /// share `Re(x̄_k (M x)_k) / xᴴ M x` (at least 5 %, at most four,
    /// largest first).
    pub dominant: Vec<(String, f64)>,
}

/// All eigenvalues at one state, sorted into modes.
#[derive(Debug, Clone)]
pub struct ModalAnalysis {
    /// Oscillatory modes, by increasing frequency.
    pub modes: Vec<Mode>,
    /// Number of zero eigenvalues of the `2n` problem (rigid-body motion:
    /// one per cyclic coordinate plus the zero rates of the rest).
    pub zero_frequency: usize,
    /// The zero eigenvalues as computed (their round-off, within the zero
    /// tolerance), then an exact 0 for each rigid coordinate [1/s].
    pub zeros: Vec<Complex<f64>>,
    /// Non-zero real eigenvalues (overdamped or divergent motion) [1/s].
    pub aperiodic: Vec<f64>,
    /// Names of the coordinates `x` (per speed index).
    pub labels: Vec<String>,
}

/// The oscillatory modes of `model` at state `x` (zero-frequency and
/// aperiodic eigenvalues left out; [`modal_analysis`] reports them).
///
/// ```
/// use gyroflex::analysis::modes::gyroelastic_modes;
/// use gyroflex::system::State;
/// let model = gyroflex::model::Model::from_str(r#"
/// name = "hub"
/// [[body]]
/// name = "hub"
/// parent = "ground"
/// mass = 10.0
/// inertia = [2.0, 3.0, 4.0]
/// [body.joint]
/// type = "spherical"
/// [[vscmg]]
/// name = "w"
/// body = "hub"
/// position = [0.0, 0.0, 0.0]
/// gimbal_axis = [1.0, 0.0, 0.0]
/// spin_axis = [0.0, 0.0, 1.0]
/// mass = 0.0
/// I_Gg = 0.01
/// I_Gt = 0.01
/// I_Ws = 0.1
/// Omega0 = 100.0
/// drive = "torque"
/// "#, gyroflex::model::load::Format::Toml, "<doc>").unwrap();
/// let modes = gyroelastic_modes(&model, &State::initial(&model).x).unwrap();
/// // Nutation of a gyrostat at rest: λ = h / √(I₁ I₂), h = 0.1 · 100,
/// // I₁ = 2 + I_Gg, I₂ = 3 + I_Gt (transverse axis ĝ × ŝ = −y).
/// let nutation = 10.0 / (2.01f64 * 3.01).sqrt();
/// assert_eq!(modes.len(), 1);
/// assert!((modes[0].frequency_hz * 2.0 * std::f64::consts::PI - nutation).abs() < 1e-10 * nutation);
/// ```
pub fn gyroelastic_modes(model: &Model, x: &[f64]) -> Result<Vec<Mode>, String> {
    Ok(modal_analysis(model, x)?.modes)
}

/// The full eigen-analysis of `model` at state `x` (see the module
/// documentation).
pub fn modal_analysis(model: &Model, x: &[f64]) -> Result<ModalAnalysis, String> {
    let mut ws = Workspace::new(model);
    let gm = global_matrices(model, &mut ws, x, &Inputs::new(model)).map_err(|e| e.to_string())?;
    // The rest of (6.4) linearized about the state (eqs. (A.6)–(A.8)),
    // folded into the damping and stiffness before the prescribed hinge
    // speeds are constrained, eq. (7.13).
    let v = super::moving_state::velocity_terms(model, x, &gm)?;
    let (d, k) = (&gm.d + &v.c, &gm.k + &v.k);
    let gm = crate::dynamics::GlobalMatrices { d, k, ..gm };
    let (gm, labels) =
        super::constrained::constrain_matrices(model, gm, super::deflection_labels(model));
    quadratic_modes(&gm.m, &(&gm.g + &gm.d), &gm.k, &labels)
}

/// Relative round-off of the symmetric and non-symmetric eigen-solves
/// (`1e3 · size · ε`, docs/analysis.md §2.1).
fn roundoff(size: usize) -> f64 {
    1e3 * size as f64 * f64::EPSILON
}

/// An undamped modal basis of `(K, M)`: the columns of `Φ = L⁻ᵀ V`
/// (Cholesky `M = L Lᵀ`, `V` the eigenvectors of `L⁻¹ K L⁻ᵀ`), each scaled
/// to `φᵀ M φ = 1`. It need not be exactly orthogonal: the problem is
/// transformed with it exactly (§2.1).
fn undamped_basis(m: &DMatrix<f64>, k: &DMatrix<f64>) -> Result<DMatrix<f64>, String> {
    let chol = m
        .clone()
        .cholesky()
        .ok_or("the mass matrix is not positive definite")?;
    let (_, mut phi) = definite_eigen(&chol.l(), k).ok_or("the mass matrix is singular")?;
    for mut col in phi.column_iter_mut() {
        let mm = (col.transpose() * m * &col)[(0, 0)];
        col /= mm.sqrt();
    }
    Ok(phi)
}

/// The eigen-analysis of `M ẍ + C ẋ + K x = 0` without ignorable
/// coordinates (§2.1).
fn solve_quadratic(
    m: &DMatrix<f64>,
    c: &DMatrix<f64>,
    k: &DMatrix<f64>,
    labels: &[String],
) -> Result<ModalAnalysis, String> {
    let n = m.nrows();
    // The basis from K's symmetric part (K_v of a moving state need not be
    // symmetric); the problem is transformed with it exactly.
    let phi = undamped_basis(m, &((k + k.transpose()) * 0.5))?;
    // The problem in x = Φ ξ, exactly: M̃ ξ̈ + C̃ ξ̇ + K̃ ξ = 0.
    let (mt, ct, kt) = (
        phi.transpose() * m * &phi,
        phi.transpose() * c * &phi,
        phi.transpose() * k * &phi,
    );
    let mt_inv = mt
        .cholesky()
        .ok_or("the mass matrix is not positive definite")?
        .inverse();
    // Each coordinate's frequency scale: the Rayleigh quotient √|K̃ᵢᵢ/M̃ᵢᵢ|
    // (accurate for the low modes, whose eigenvalues from the symmetric
    // solve carry an absolute error ~ε ω_max²).
    let w: Vec<f64> = (0..n).map(|i| kt[(i, i)].abs().sqrt()).collect();
    let w_max = w.iter().fold(0.0f64, |a, &b| a.max(b));
    let rigid_below = roundoff(2 * n) * w_max;
    let elastic: Vec<usize> = (0..n).filter(|&i| w[i] > rigid_below).collect();
    let ne = elastic.len();
    // y = [Ω_E ξ_E; ξ̇]: A = [[0, Ω_E S_E], [−M̃⁻¹ K̃_·E Ω_E⁻¹, −M̃⁻¹ C̃]].
    let mk = &mt_inv * kt.select_columns(&elastic);
    let mc = &mt_inv * &ct;
    let dim = ne + n;
    let a = faer::Mat::<f64>::from_fn(dim, dim, |i, j| match (i < ne, j < ne) {
        (true, true) => 0.0,
        (true, false) => {
            if j - ne == elastic[i] {
                w[elastic[i]]
            } else {
                0.0
            }
        }
        (false, true) => -mk[(i - ne, j)] / w[elastic[j]],
        (false, false) => -mc[(i - ne, j - ne)],
    });
    let tol = roundoff(dim) * w_max.max(mc.norm()).max(f64::MIN_POSITIVE);
    let evd = a
        .eigen()
        .map_err(|e| format!("eigendecomposition failed: {e:?}"))?;
    let s = evd.S().column_vector();
    let u = evd.U();
    let phi_c = phi.map(|v| Complex::new(v, 0.0));
    let mut modes = Vec::new();
    let mut zero = n - ne;
    let mut aperiodic = Vec::new();
    let mut zeros = Vec::new();
    for i in 0..dim {
        let lam = Complex::new(s[i].re, s[i].im);
        if lam.norm() <= tol {
            zero += 1;
            zeros.push(lam);
            continue;
        }
        if lam.im.abs() <= tol {
            aperiodic.push(lam.re);
            continue;
        }
        if lam.im < 0.0 {
            continue;
        }
        // ξ = ξ̇ / λ from the rate part of the eigenvector, x = Φ ξ.
        let xi = DVector::from_fn(n, |r, _| {
            let e = u[(ne + r, i)];
            Complex::new(e.re, e.im) / lam
        });
        let mut shape = &phi_c * xi;
        let dominant = normalise_and_share(&mut shape, m, labels);
        let two_pi = 2.0 * std::f64::consts::PI;
        modes.push(Mode {
            frequency_hz: lam.im / two_pi,
            natural_frequency_hz: lam.norm() / two_pi,
            damping_ratio: -lam.re / lam.norm(),
            eigenvalue: lam,
            shape,
            dominant,
        });
    }
    modes.sort_by(|p, q| p.frequency_hz.total_cmp(&q.frequency_hz));
    aperiodic.sort_by(f64::total_cmp);
    zeros.extend(std::iter::repeat_n(Complex::new(0.0, 0.0), n - ne));
    Ok(ModalAnalysis {
        modes,
        zero_frequency: zero,
        zeros,
        aperiodic,
        labels: labels.to_vec(),
    })
}

/// Scales `shape` to a largest component of 1 and returns its dominant
/// coordinates: the kinetic-energy shares `Re(x̄_k (M x)_k) / xᴴ M x`
/// (≥ 5 %, at most four, largest first; the largest one if none is).
fn normalise_and_share(
    shape: &mut DVector<Complex<f64>>,
    m: &DMatrix<f64>,
    labels: &[String],
) -> Vec<(String, f64)> {
    let n = shape.len();
    let big = shape
        .iter()
        .copied()
        .max_by(|p, q| p.norm().total_cmp(&q.norm()))
        .unwrap_or(Complex::new(1.0, 0.0));
    shape.iter_mut().for_each(|z| *z /= big);
    let mc_shape = m.map(|v| Complex::new(v, 0.0)) * &*shape;
    let total: f64 = (0..n).map(|r| (shape[r].conj() * mc_shape[r]).re).sum();
    let mut share: Vec<(String, f64)> = (0..n)
        .map(|r| {
            (
                labels[r].clone(),
                (shape[r].conj() * mc_shape[r]).re / total,
            )
        })
        .collect();
    share.sort_by(|p, q| q.1.abs().total_cmp(&p.1.abs()));
    let mut dominant: Vec<(String, f64)> = share
        .iter()
        .take(4)
        .filter(|w| w.1.abs() >= 0.05)
        .cloned()
        .collect();
    if dominant.is_empty() {
        dominant.push(share[0].clone());
    }
    dominant
}

/// `A_ab` of a matrix: the rows `a`, columns `b`.
fn block(a: &DMatrix<f64>, rows: &[usize], cols: &[usize]) -> DMatrix<f64> {
    DMatrix::from_fn(rows.len(), cols.len(), |i, j| a[(rows[i], cols[j])])
}

/// `X − P` with the columns where the difference cancels (below 1e-9 of
/// `|X| + |P|` in that column: the inputs' differences' round-off, eq.
/// (A.10)) set exactly to zero.
fn cancel(x: &DMatrix<f64>, p: &DMatrix<f64>) -> DMatrix<f64> {
    let mut r = x - p;
    for j in 0..r.ncols() {
        let size = x.column(j).amax() + p.column(j).amax();
        if p.column(j).amax() > 0.0 && r.column(j).amax() <= 1e-9 * size {
            r.column_mut(j).fill(0.0);
        }
    }
    r
}

/// Modes of `M ẍ + C ẋ + K x = 0` (`M` symmetric positive definite), named
/// by `labels` (see the module documentation). Ignorable coordinates (a
/// zero column in both `K` and `C`: neither their position nor their rate
/// enters, e.g. a free body's translation in the inertial frame) are
/// eliminated first, eq. (A.10): each gives two exact zero eigenvalues, and
/// the rest is the reduced problem, whose shapes are expanded back.
pub fn quadratic_modes(
    m: &DMatrix<f64>,
    c: &DMatrix<f64>,
    k: &DMatrix<f64>,
    labels: &[String],
) -> Result<ModalAnalysis, String> {
    let n = m.nrows();
    let zero_col = |a: &DMatrix<f64>, j: usize| a.column(j).iter().all(|v| *v == 0.0);
    let (ig, fr): (Vec<usize>, Vec<usize>) =
        (0..n).partition(|&j| zero_col(k, j) && zero_col(c, j));
    if ig.is_empty() || fr.is_empty() {
        return solve_quadratic(m, c, k, labels);
    }
    // Eq. (A.10): ẍ_I = −M_II⁻¹ (M_IF ẍ_F + C_IF ẋ_F + K_IF x_F), and the
    // Schur complement on F.
    let m_ii = block(m, &ig, &ig)
        .cholesky()
        .ok_or("the mass matrix is not positive definite")?;
    let m_fi = block(m, &fr, &ig);
    let s = |a: &DMatrix<f64>| m_fi.clone() * m_ii.solve(&block(a, &ig, &fr));
    let m_r = block(m, &fr, &fr) - s(m);
    let m_r = (&m_r + m_r.transpose()) * 0.5;
    let c_r = cancel(&block(c, &fr, &fr), &s(c));
    let k_r = cancel(&block(k, &fr, &fr), &s(k));
    let fr_labels: Vec<String> = fr.iter().map(|&j| labels[j].clone()).collect();
    let mut a = solve_quadratic(&m_r, &c_r, &k_r, &fr_labels)?;
    let cx = |a: &DMatrix<f64>| a.map(|v| Complex::new(v, 0.0));
    let (m_if, c_if, k_if) = (
        cx(&block(m, &ig, &fr)),
        cx(&block(c, &ig, &fr)),
        cx(&block(k, &ig, &fr)),
    );
    let m_ii_inv = cx(&m_ii.inverse());
    for md in &mut a.modes {
        let lam = md.eigenvalue;
        let x_f = &md.shape;
        let x_i = -(&m_ii_inv * ((&m_if + &c_if / lam + &k_if / (lam * lam)) * x_f));
        let mut shape = DVector::from_element(n, Complex::new(0.0, 0.0));
        for (r, &j) in fr.iter().enumerate() {
            shape[j] = x_f[r];
        }
        for (r, &j) in ig.iter().enumerate() {
            shape[j] = x_i[r];
        }
        md.dominant = normalise_and_share(&mut shape, m, labels);
        md.shape = shape;
    }
    a.zero_frequency += 2 * ig.len();
    a.zeros
        .extend(std::iter::repeat_n(Complex::new(0.0, 0.0), 2 * ig.len()));
    a.labels = labels.to_vec();
    Ok(a)
}
