//! Gyroelastic modes (`analysis::modes`): a rigid gyrostat's nutation, a
//! cantilever's clamped frequencies, and a hub with a flexible appendage
//! and a wheel against an eigen-analysis assembled here from the model's
//! data (particles, modal stiffness, device inertia) and solved another
//! way (nalgebra's Schur form of the 2n matrix); the sweep splits the
//! degenerate bending pairs of an axisymmetric system.

mod common;
use common::{gyrostat_nutation, gyrostat_toml};
use gyroflex::analysis::modes::{gyroelastic_modes, modal_analysis};
use gyroflex::cli::modes::{parse_sweep, run_sweep};
use gyroflex::model::{load::Format, Model};
use gyroflex::system::{State, StateLayout};
use nalgebra::{DMatrix, Matrix3, Vector3};
use std::f64::consts::PI;

fn model(text: &str) -> Model {
    Model::from_str(text, Format::Toml, "<test>").unwrap()
}

fn with_omega(m: &Model, omega: f64) -> Vec<f64> {
    let mut x = State::initial(m).x;
    let l = StateLayout::of(m);
    for i in l.omega() {
        x[i] = omega;
    }
    x
}

const GYROSTAT: &str = r#"
name = "gyrostat"
[[body]]
name = "hub"
parent = "ground"
mass = 30.0
com = [0.0, 0.0, 0.0]
inertia = [4.0, 5.0, 6.0]
[body.joint]
type = "spherical"
[[vscmg]]
name = "w"
body = "hub"
position = [0.0, 0.0, 0.0]
gimbal_axis = [1.0, 0.0, 0.0]
spin_axis = [0.0, 0.0, 1.0]
mass = 2.0
I_Gs = 0.02
I_Gt = 0.03
I_Gg = 0.04
I_Ws = 0.1
I_Wt = 0.06
Omega0 = 400.0
drive = "torque"
"#;

/// A rigid body on a spherical hinge at its centre of mass, at rest, with
/// a wheel (constant speed, gimbal locked) at the centre of mass spinning
/// about the principal axis z: nutation at λ = h / √(I₁ I₂), h = I_Ws Ω,
/// I₁ = 4 + J_g (gimbal axis x: I_Gg + I_Wt), I₂ = 5 + J_t (t = g × s = −y:
/// I_Gt + I_Wt). The eigenvalues of the 3×3 matrix −M⁻¹G are exact to
/// ~1e-15; 1e-10 leaves room for the assembly's sums. The other four
/// eigenvalues of the 2n = 6 problem are zero (the 3 cyclic rotations and
/// the rate about the spin axis).
#[test]
fn rigid_gyrostat_nutates_at_h_over_sqrt_i1_i2() {
    let m = model(GYROSTAT);
    for omega in [400.0, -150.0, 2000.0] {
        let a = modal_analysis(&m, &with_omega(&m, omega)).unwrap();
        let h: f64 = 0.1 * omega;
        let (i1, i2): (f64, f64) = (4.0 + 0.04 + 0.06, 5.0 + 0.03 + 0.06);
        let lam = h.abs() / (i1 * i2).sqrt();
        assert_eq!(a.modes.len(), 1, "{a:?}");
        assert_eq!(a.zero_frequency, 4);
        let w = 2.0 * PI * a.modes[0].frequency_hz;
        assert!((w - lam).abs() < 1e-10 * lam, "Ω {omega}: {w} vs {lam}");
        assert!(a.modes[0].damping_ratio.abs() < 1e-12);
        assert!(a.modes[0].dominant[0].0.starts_with("hub.joint.delta["));
    }
    // At rest the wheel gives no frequency at all.
    let a = modal_analysis(&m, &with_omega(&m, 0.0)).unwrap();
    assert!(a.modes.is_empty() && a.zero_frequency == 6);
}

fn cantilever() -> String {
    r#"
name = "cantilever"
[[body]]
name = "beam"
parent = "ground"
mass = 0.0
inertia = [0.0, 0.0, 0.0]
[body.joint]
type = "fixed"
[body.flex]
beam = { length = 2.0, EI_y = 200.0, EI_z = 300.0, EA = 1.0e6, GJ = 150.0, mass_per_length = 1.5, polar_inertia_per_length = 0.002, elements = 20, modes = 6 }
"#
    .to_string()
}

/// On a fixed base `M` is the modal mass (1 to ~1e-12, Gauss sampling is
/// exact) and `K = diag(ω²)`, so the frequencies are the generator's to
/// round-off (bound 1e-10). The five bending modes among the six equal
/// Euler–Bernoulli's (β_n L)² √(EI/(ρA L⁴)) to 1e-4 (cubic FE with 20
/// elements: error ~1e-7 for the first, ~1e-5 for the third); the sixth is
/// torsion (linear elements, not compared).
#[test]
fn cantilever_frequencies_are_the_beam_generators_and_euler_bernoullis() {
    let m = model(&cantilever());
    let modes = gyroelastic_modes(&m, &State::initial(&m).x).unwrap();
    let mut omega = m.bodies[0].flex.as_ref().unwrap().omega.clone();
    omega.sort_by(f64::total_cmp);
    assert_eq!(modes.len(), 6);
    for (md, w) in modes.iter().zip(&omega) {
        let wm = 2.0 * PI * md.frequency_hz;
        assert!((wm - w).abs() < 1e-10 * w, "{wm} vs generator {w}");
    }
    let bl = [1.875104068711961, 4.694091132974175, 7.854757438237613];
    let mut theory = Vec::new();
    for ei in [200.0f64, 300.0] {
        for b in bl {
            theory.push(b * b * (ei / (1.5 * 16.0)).sqrt());
        }
    }
    theory.sort_by(f64::total_cmp);
    // The lowest five: 1z, 1y, 2z, 2y, 3z; 3y (218) lies above torsion.
    for (md, w) in modes.iter().zip(&theory[..5]) {
        let wm = 2.0 * PI * md.frequency_hz;
        assert!((wm - w).abs() < 1e-4 * w, "{wm} vs Euler–Bernoulli {w}");
        assert!(md.dominant[0].0.starts_with("beam.eta["));
    }
}

/// A hub (principal inertia, centre of mass off the pivot) on a spherical
/// hinge, a beam clamped to it at `r0` (`beam` options), a wheel with mass
/// at `rd` spinning about z (transverse inertias J_t = J_g).
fn hub_beam(inertia: [f64; 3], com: [f64; 3], r0: [f64; 3], beam: &str, rd: [f64; 3]) -> String {
    format!(
        r#"
name = "hub_beam"
[[body]]
name = "hub"
parent = "ground"
mass = 20.0
com = {com:?}
inertia = {inertia:?}
[body.joint]
type = "spherical"
[[body]]
name = "arm"
parent = "hub"
mass = 0.0
inertia = [0.0, 0.0, 0.0]
[body.joint]
type = "fixed"
parent_frame = {{ position = {r0:?} }}
[body.flex]
beam = {{ {beam}, EA = 1.0e6, GJ = 150.0, mass_per_length = 1.5, polar_inertia_per_length = 0.002, elements = 12, modes = 6 }}
geometric_stiffening = false
[[vscmg]]
name = "w"
body = "hub"
position = {rd:?}
gimbal_axis = [1.0, 0.0, 0.0]
spin_axis = [0.0, 0.0, 1.0]
mass = 3.0
I_Gs = 0.02
I_Gt = 0.04
I_Gg = 0.04
I_Ws = 0.05
I_Wt = 0.06
Omega0 = 0.0
drive = "torque"
"#
    )
}

/// Data of `hub_beam` repeated for the hand assembly.
struct HubBeam {
    inertia: [f64; 3],
    com: [f64; 3],
    r0: [f64; 3],
    rd: [f64; 3],
}

/// Linearized hub + modal appendage + wheel, about the rest state, in the
/// coordinates [hub rotation (3, hub frame = joint speeds at the identity
/// attitude), η]: kinetic energy
/// `T = ½ ωᵀ I_O ω + ωᵀ Σ_m c_m η̇_m + ½ η̇ᵀ M_ηη η̇` with, from the
/// particles k of the beam at `p_k = r0 + r_k`,
/// `I_O = I_hub,O + J_wheel + m_w (|r_d|² − r_d r_dᵀ) + Σ m_k (|p_k|² − p_k p_kᵀ) + I_k`,
/// `c_m = Σ m_k p_k × Φ_k,m + I_k Ψ_k,m`, `M_ηη = Σ m_k Φ_kᵀ Φ_k + Ψ_kᵀ I_k Ψ_k`;
/// Euler's equation `I ω̇ + ω × h = …` gives `G_ωω = −h̃`, `h = I_Ws Ω ẑ`;
/// `K = blockdiag(0, K_ηη)` from the model's modal stiffness. Returns the
/// frequencies [rad/s] of the 2n first-order matrix by nalgebra's Schur
/// decomposition (eigenvalues with Im > 1e-3: the Jordan zeros of the
/// cyclic rotations are perturbed by ~√ε‖A‖ ≈ 1e-6 only).
fn first_principles(m: &Model, d: &HubBeam, omega: f64) -> Vec<f64> {
    let f = m.bodies[1].flex.as_ref().unwrap();
    let nm = f.n_modes;
    let n = 3 + nm;
    let skew = |v: Vector3<f64>| v.cross_matrix();
    let point =
        |mass: f64, p: Vector3<f64>| mass * (p.dot(&p) * Matrix3::identity() - p * p.transpose());
    let c = Vector3::from(d.com);
    let mut io = Matrix3::from_diagonal(&Vector3::from(d.inertia)) + point(20.0, c);
    let (g, s) = (Vector3::x(), Vector3::z());
    let t = g.cross(&s);
    let (js, jt, jg) = (0.02 + 0.05, 0.04 + 0.06, 0.04 + 0.06);
    io += js * s * s.transpose() + jt * t * t.transpose() + jg * g * g.transpose();
    io += point(3.0, Vector3::from(d.rd));
    let mut mm = DMatrix::zeros(n, n);
    let r0 = Vector3::from(d.r0);
    for pk in &f.particles {
        let p = r0 + pk.r_PB_B;
        io += point(pk.mass, p) + pk.I_B;
        for a in 0..nm {
            let ca = pk.mass * p.cross(&pk.phi[a]) + pk.I_B * pk.psi[a];
            for i in 0..3 {
                mm[(i, 3 + a)] += ca[i];
                mm[(3 + a, i)] += ca[i];
            }
            for b in 0..nm {
                mm[(3 + a, 3 + b)] +=
                    pk.mass * pk.phi[a].dot(&pk.phi[b]) + pk.psi[a].dot(&(pk.I_B * pk.psi[b]));
            }
        }
    }
    mm.view_mut((0, 0), (3, 3)).copy_from(&io);
    let mut k = DMatrix::zeros(n, n);
    k.view_mut((3, 3), (nm, nm)).copy_from(&f.stiffness);
    assert_eq!(f.damping.amax(), 0.0, "undamped model");
    let mut gm = DMatrix::zeros(n, n);
    gm.view_mut((0, 0), (3, 3))
        .copy_from(&(-skew(0.05 * omega * s)));
    let minv = mm.clone().lu().try_inverse().unwrap();
    let mut a = DMatrix::zeros(2 * n, 2 * n);
    a.view_mut((0, n), (n, n)).fill_with_identity();
    a.view_mut((n, 0), (n, n)).copy_from(&(-&minv * &k));
    a.view_mut((n, n), (n, n)).copy_from(&(-&minv * &gm));
    let mut w: Vec<f64> = a
        .complex_eigenvalues()
        .iter()
        .filter(|l| l.im > 1e-3)
        .map(|l| l.im)
        .collect();
    w.sort_by(f64::total_cmp);
    w
}

fn compare(m: &Model, d: &HubBeam, omega: f64) -> Vec<f64> {
    let modes = gyroelastic_modes(m, &with_omega(m, omega)).unwrap();
    let ours: Vec<f64> = modes.iter().map(|md| 2.0 * PI * md.frequency_hz).collect();
    let theirs = first_principles(m, d, omega);
    assert_eq!(
        ours.len(),
        theirs.len(),
        "Ω {omega}: {ours:?} vs {theirs:?}"
    );
    for (a, b) in ours.iter().zip(&theirs) {
        assert!(
            (a - b).abs() < 1e-8 * b,
            "Ω {omega}: {a} vs first principles {b}"
        );
    }
    ours
}

/// A general hub + appendage + wheel: the engine's M, G, K (from Kane's
/// partial velocities of every particle and the device's Newton–Euler
/// terms) against the hand assembly from the particles, solved by a
/// different eigen-method: two sums of the same ~10² products and two
/// backward-stable eigensolvers agree to ~1e-12 relative on these
/// well-separated eigenvalues; 1e-8 is the brief's bound. Without the
/// wheel spinning the hub rotations are rigid (6 modes); with it a
/// nutation mode appears (7).
#[test]
fn hub_with_appendage_matches_an_independent_eigen_analysis() {
    let d = HubBeam {
        inertia: [6.0, 7.0, 9.0],
        com: [0.05, -0.02, -0.1],
        r0: [0.0, 0.4, 0.0],
        rd: [0.1, 0.0, 0.05],
    };
    let m = model(&hub_beam(
        d.inertia,
        d.com,
        d.r0,
        "length = 2.0, EI_y = 200.0, EI_z = 300.0, axis = [0.0, 1.0, 0.0], y_axis = [1.0, 0.0, 0.0]",
        d.rd,
    ));
    assert_eq!(compare(&m, &d, 0.0).len(), 6);
    for omega in [300.0, -800.0, 3000.0] {
        assert_eq!(compare(&m, &d, omega).len(), 7);
    }
}

/// Axisymmetric about the spin axis (hub I_x = I_y, centre of mass, wheel
/// and beam on the z axis, EI_y = EI_z): at rest each bending mode is a
/// degenerate pair (equal to 1e-9 relative: the two bending planes are the
/// same arithmetic on permuted data); the wheel splits it into forward and
/// backward whirl, the gap growing strictly with the speed over the sweep
/// (`*.Omega=0:3000rpm:7`), and every step agrees with the first-principles
/// analysis to 1e-8.
#[test]
fn wheel_speed_splits_the_degenerate_bending_pairs() {
    let d = HubBeam {
        inertia: [6.0, 6.0, 9.0],
        com: [0.0, 0.0, -0.1],
        r0: [0.0, 0.0, 0.4],
        rd: [0.0, 0.0, 0.05],
    };
    let m = model(&hub_beam(
        d.inertia,
        d.com,
        d.r0,
        "length = 2.0, EI_y = 250.0, EI_z = 250.0, axis = [0.0, 0.0, 1.0], y_axis = [1.0, 0.0, 0.0]",
        d.rd,
    ));
    let sweep = parse_sweep(&m, "*.Omega=0:3000rpm:7").unwrap();
    assert_eq!(sweep.values.len(), 7);
    let results = run_sweep(&m, &State::initial(&m).x, &sweep).unwrap();
    let f0: Vec<f64> = results[0].modes.iter().map(|md| md.frequency_hz).collect();
    assert!(
        (f0[1] - f0[0]).abs() < 1e-9 * f0[0],
        "first bending pair at rest: {f0:?}"
    );
    let pair = f0[0];
    let mut last_gap = 0.0;
    for (k, (&v, a)) in sweep.values.iter().zip(&results).enumerate() {
        let omega = v * PI / 30.0;
        let ours = compare(&m, &d, omega);
        let mine: Vec<f64> = a
            .modes
            .iter()
            .map(|md| 2.0 * PI * md.frequency_hz)
            .collect();
        assert_eq!(ours, mine, "sweep step {k} is the analysis at that speed");
        // The two modes nearest the rest pair.
        let mut near: Vec<f64> = a.modes.iter().map(|md| md.frequency_hz).collect();
        near.sort_by(|p, q| (p - pair).abs().total_cmp(&(q - pair).abs()));
        let gap = (near[0] - near[1]).abs();
        if k > 0 {
            assert!(gap > last_gap, "step {k}: gap {gap} not above {last_gap}");
        }
        last_gap = gap;
    }
    assert!(last_gap > 1e-3 * pair, "split {last_gap} Hz of {pair} Hz");
}

// ---- zero judged on the problem's own frequency scale ---------------------

use gyroflex::analysis::modes::quadratic_modes;
use gyroflex::flex::beam::{beam_fe, family_modes, BeamPointMass, BeamSpec, ModeFamilies};

fn names(n: usize) -> Vec<String> {
    (0..n).map(|i| format!("x{i}")).collect()
}

/// A clamped cantilever with a tip mass, every DOF of its 20-element FE
/// model (120 modes), given to `quadratic_modes` as `M ẍ + K x = 0`: with
/// EA and GJ stiff (the axial family up to ~1e5 Hz, so ‖K‖/K_low ~ 1e11) and
/// with EI = 1e8, every mode is reported — none judged rigid or zero — and
/// each frequency equals the beam generator's family-by-family solve to
/// 1e-10 (measured 2.6e-12 and 8e-13: the exact modal transformation with
/// frequency-scaled coordinates keeps the low modes at relative round-off,
/// where the coupled symmetric solve alone would be off by `ε ω_max²/ω²` ≈
/// 4e-6); the old criterion (|λ| ≤ 1e-9 ‖A‖_F with `A` in `[x; ẋ]`) dropped
/// the lowest pairs of both beams.
#[test]
fn modes_never_drops_a_mode_beside_stiff_ones() {
    for (ei, ea, label) in [(1.4e4, 2.8e10, "EA = 2.8e10"), (1.0e8, 1.0e10, "EI = 1e8")] {
        let spec = BeamSpec {
            length: 10.0,
            ei_y: ei,
            ei_z: ei,
            ea,
            gj: 1.0e9,
            mass_per_length: 1.2,
            polar_inertia_per_length: 0.01,
            n_elements: 20,
            n_modes: 120,
            origin: Vector3::zeros(),
            axis: Vector3::x(),
            y_axis: Vector3::y(),
            point_masses: vec![BeamPointMass {
                position: 10.0,
                mass: 5.0,
                inertia: Vector3::zeros(),
            }],
            mounted_masses: Vec::new(),
            families: ModeFamilies::ALL,
        };
        let fe = beam_fe(&spec).unwrap();
        let reference = family_modes(&fe, 120, spec.families).unwrap();
        let c = DMatrix::zeros(120, 120);
        let a = quadratic_modes(&fe.mass, &c, &fe.stiffness, &names(120)).unwrap();
        assert_eq!(a.modes.len(), 120, "{label}: {} modes", a.modes.len());
        assert_eq!(a.zero_frequency, 0, "{label}");
        assert!(a.aperiodic.is_empty(), "{label}: {:?}", a.aperiodic);
        let two_pi = 2.0 * std::f64::consts::PI;
        let mut worst = 0.0f64;
        for (j, m) in a.modes.iter().enumerate() {
            let want = reference.omega[j] / two_pi;
            let rel = (m.frequency_hz / want - 1.0).abs();
            worst = worst.max(rel);
            assert!(
                rel < 1e-10,
                "{label}: mode {j}: {} Hz vs {want} Hz",
                m.frequency_hz
            );
        }
        println!("{label}: worst relative difference {worst:.2e}");
        println!(
            "{label}: lowest {} Hz, highest {:.3e} Hz",
            a.modes[0].frequency_hz, a.modes[119].frequency_hz
        );
    }
}

/// Zero frequencies are exact structure, not a size: two unit masses joined
/// by a spring `k` (a rigid translation and one mode at √(2k)) give one
/// mode, two zero eigenvalues (the rigid pair, whose Jordan block round-off
/// would split by √ε) and no aperiodic ones, for k from 1e-6 to 1e8; a
/// negative stiffness gives the real pair ±√|k|.
#[test]
fn zero_frequencies_are_found_at_any_stiffness_scale() {
    let m = DMatrix::<f64>::identity(2, 2);
    let c = DMatrix::zeros(2, 2);
    for k in [1e-6, 1.0, 1e8] {
        let kk = DMatrix::from_row_slice(2, 2, &[k, -k, -k, k]);
        let a = quadratic_modes(&m, &c, &kk, &names(2)).unwrap();
        assert_eq!((a.modes.len(), a.zero_frequency), (1, 2), "k = {k}");
        assert!(a.aperiodic.is_empty(), "k = {k}: {:?}", a.aperiodic);
        let w = a.modes[0].frequency_hz * 2.0 * std::f64::consts::PI;
        assert!((w / (2.0 * k).sqrt() - 1.0).abs() < 1e-12, "k = {k}: {w}");
    }
    let a = quadratic_modes(
        &DMatrix::from_element(1, 1, 1.0),
        &DMatrix::zeros(1, 1),
        &DMatrix::from_element(1, 1, -4.0),
        &names(1),
    )
    .unwrap();
    assert!(a.modes.is_empty() && a.zero_frequency == 0);
    assert_eq!(a.aperiodic.len(), 2);
    assert!((a.aperiodic[0] + 2.0).abs() < 1e-12 && (a.aperiodic[1] - 2.0).abs() < 1e-12);
}

/// About a steadily spinning state (a hub of 20 kg m² on a revolute joint
/// turning at 3 rad/s with a 2 m beam bending in and out of the plane of
/// rotation: a relative equilibrium), `modes` linearizes the velocity-
/// dependent forces (centrifugal softening, geometric stiffness, the
/// Coriolis coupling of the hub rate with the in-plane bending), so every
/// one of its eigenvalues is one of `linearize`'s `A` (central differences
/// with Richardson extrapolation, error estimate ~1e-9): 1e-6 relative.
/// Without the velocity terms the first flapwise frequency would be the
/// non-rotating one, 40 % lower at this spin (checked too).
#[test]
fn modes_about_a_spinning_state_are_the_eigenvalues_of_linearize() {
    let m = model(
        r#"
name = "spinning_hub"
[[body]]
name = "hub"
parent = "ground"
mass = 10.0
inertia = [20.0, 20.0, 20.0]
[body.joint]
type = "revolute"
axis = [0.0, 0.0, 1.0]
[[body]]
name = "beam"
parent = "hub"
mass = 0.0
inertia = [0.0, 0.0, 0.0]
[body.joint]
type = "fixed"
[body.flex]
beam = { origin = [0.5, 0.0, 0.0], length = 2.0, EI_y = 30.0, EI_z = 45.0, EA = 1.0e6, GJ = 10.0, mass_per_length = 2.0, polar_inertia_per_length = 0.0, elements = 4, modes = 4, families = ["bending_xy", "bending_xz"] }
"#,
    );
    let l = StateLayout::of(&m);
    let mut state = State::initial(&m);
    state.x[l.nq] = 3.0;
    let a = modal_analysis(&m, &state.x).unwrap();
    let ss = gyroflex::analysis::linearize::linearize(&m, &state).unwrap();
    assert!(ss.error_estimate < 1e-6, "{}", ss.error_estimate);
    // A's eigenvalues by faer's real non-symmetric solver (nalgebra's Schur
    // iteration has no iteration limit and need not converge here).
    let n = ss.a.nrows();
    let evd = faer::Mat::<f64>::from_fn(n, n, |i, j| ss.a[(i, j)])
        .eigen()
        .unwrap();
    let s = evd.S().column_vector();
    let eig: Vec<nalgebra::Complex<f64>> = (0..n)
        .map(|i| nalgebra::Complex::new(s[i].re, s[i].im))
        .collect();
    assert!(a.modes.len() >= 4, "{a:?}");
    for md in &a.modes {
        let lam = md.eigenvalue;
        let near = eig
            .iter()
            .map(|e| (e - lam).norm())
            .fold(f64::INFINITY, f64::min);
        assert!(
            near < 1e-6 * lam.norm(),
            "{lam} not in A's spectrum ({near:e})"
        );
    }
    // At rest the first flapwise (bending_xz, EI_y = 30) frequency is lower.
    let rest = modal_analysis(&m, &State::initial(&m).x).unwrap();
    let (f_rest, f_spin) = (rest.modes[0].frequency_hz, a.modes[0].frequency_hz);
    assert!(f_spin > 1.2 * f_rest, "{f_spin} vs {f_rest}");
}

/// Issue #13 item 3: about a steadily spinning gyrostat (axisymmetric body,
/// I₁ = I₂ = 30, I₃ = 50 kg m², an axial reaction wheel I_Ws = 0.8 at
/// Ω₀ = 150 rad/s, spinning at ω₃ = 1 rad/s, an arbitrary attitude) on a
/// spherical and on a free hinge, `modes` finds exactly one mode, Euler's
/// nutation `λ = |(I₃ − I₁) ω₃ + I_Ws (ω₃ + Ω₀)| / I₁` to 1e-9, and every
/// other eigenvalue zero: the attitude chart about the moving reference
/// adds none, and the velocity stiffness of a rigid spinner is exactly zero
/// (its finite differences' round-off dropped on the gyroscopic scale; left
/// in, it made a spurious 1e-7 Hz "mode").
#[test]
fn a_spinning_gyrostat_has_its_nutation_mode_only() {
    for (hinge, q0, u0) in [
        ("spherical", "[0.7921180343813394, 0.19802950859533486, -0.2970442628930023, 0.49507377148833714]", "[0.0, 0.0, 1.0]"),
        ("free", "[0.0, 0.0, 0.0, 0.7921180343813394, 0.19802950859533486, -0.2970442628930023, 0.49507377148833714]", "[0.1, 0.0, 0.0, 0.0, 0.0, 1.0]"),
    ] {
        let m = model(&gyrostat_toml(hinge, &format!("q0 = {q0}\nu0 = {u0}")));
        let a = modal_analysis(&m, &State::initial(&m).x).unwrap();
        let lambda = gyrostat_nutation(1.0);
        assert_eq!(a.modes.len(), 1, "{hinge}: {:?}", a.modes.iter().map(|m| m.frequency_hz).collect::<Vec<_>>());
        let f = a.modes[0].frequency_hz * 2.0 * PI;
        assert!((f - lambda).abs() < 1e-9 * lambda, "{hinge}: {f} vs {lambda}");
        assert!(a.aperiodic.is_empty(), "{hinge}: {:?}", a.aperiodic);
    }
}

/// A pendulum on a revolute hinge (bob 2 kg at 1.5 m, I_C = 0.01 kg m²):
/// `modes` includes gravity's stiffness (docs/analysis.md (A.2)), so
/// hanging it has one mode at `√(m g l / I_O)`, `I_O = I_C + m l²`
/// (0.4066 Hz), to 1e-8 (the Richardson differences' error is ~1e-12; the
/// 1e-8 leaves room for the eigen-solver on a 1×1 problem), and inverted
/// (q = π) an unstable aperiodic pair `±√(m g l / I_O)` instead. The same
/// hinge without gravity has no mode at all.
#[test]
fn a_pendulum_has_its_gravity_frequency() {
    let text = |q0: f64, g: f64| {
        format!(
            r#"
name = "pendulum"
gravity = [0.0, 0.0, {g}]
[[body]]
name = "bob"
parent = "ground"
mass = 2.0
com = [0.0, 0.0, -1.5]
inertia = [0.01, 0.01, 0.01]
[body.joint]
type = "revolute"
axis = [1.0, 0.0, 0.0]
q0 = [{q0}]
"#
        )
    };
    let (m, l, g): (f64, f64, f64) = (2.0, 1.5, 9.81);
    let i_o = 0.01 + m * l * l;
    let rate = (m * g * l / i_o).sqrt();
    let hanging = model(&text(0.0, -g));
    let a = modal_analysis(&hanging, &State::initial(&hanging).x).unwrap();
    assert_eq!(a.modes.len(), 1, "{:?}", a.aperiodic);
    let f = a.modes[0].frequency_hz * 2.0 * PI;
    println!(
        "hanging: ω = {f}, expected {rate}, rel {:.1e}",
        (f - rate) / rate
    );
    assert!(((f - rate) / rate).abs() < 1e-8);
    let inverted = model(&text(PI, -g));
    let a = modal_analysis(&inverted, &State::initial(&inverted).x).unwrap();
    assert!(a.modes.is_empty());
    let mut ap = a.aperiodic.clone();
    ap.sort_by(f64::total_cmp);
    println!("inverted: {ap:?}, expected ±{rate}");
    assert_eq!(ap.len(), 2);
    assert!(((ap[1] - rate) / rate).abs() < 1e-8 && ((ap[0] + rate) / rate).abs() < 1e-8);
    let weightless = model(&text(0.0, 0.0));
    let a = modal_analysis(&weightless, &State::initial(&weightless).x).unwrap();
    assert!(a.modes.is_empty() && a.aperiodic.is_empty());
}

// ---- issue #13 item 3: exact about any state ------------------------------

use gyroflex::analysis::{linearize::linearize, state_index};
use gyroflex::simulation::Simulation;
use nalgebra::Complex;

/// An example model with every device locked (`kind = "momentum_wheel"`:
/// gimbal held, wheel at constant speed, as `modes` analyses them), so that
/// `linearize`'s `A` and a simulation have `modes`' equations.
fn locked_example(name: &str, solver: Option<&str>) -> Model {
    let path = common::models_dir().join(format!("{name}.toml"));
    let mut text = std::fs::read_to_string(path)
        .unwrap()
        .replace("drive = \"torque\"", "kind = \"momentum_wheel\"");
    if let Some(s) = solver {
        text = text.replace("method = \"rk4\"\nstep = 0.001", s);
    }
    model(&text)
}

fn set(m: &Model, s: &mut State, name: &str, v: f64) {
    s.x[state_index(m, name).unwrap()] = v;
}

/// The eigenvalues of `linearize`'s `A` (faer's non-symmetric solver).
fn a_eigenvalues(m: &Model, s: &State) -> Vec<Complex<f64>> {
    let ss = linearize(m, s).unwrap();
    // Richardson's estimate relative to A's largest entry (1e-11 for the
    // balanced models, 1.3e-9 with the imbalanced wheel's 395 N load).
    assert!(ss.error_estimate < 1e-8, "{}", ss.error_estimate);
    let n = ss.a.nrows();
    let evd = faer::Mat::<f64>::from_fn(n, n, |i, j| ss.a[(i, j)])
        .eigen()
        .unwrap();
    let s = evd.S().column_vector();
    (0..n).map(|i| Complex::new(s[i].re, s[i].im)).collect()
}

/// `modes`' eigenvalues (both of each pair, and the aperiodic ones) and
/// `A`'s with `|λ| > floor` are the same set to `rel`, one for one; the
/// largest relative difference.
fn same_spectrum(m: &Model, s: &State, floor: f64, rel: f64) -> f64 {
    let a = modal_analysis(m, &s.x).unwrap();
    let mut ours: Vec<Complex<f64>> = a
        .modes
        .iter()
        .flat_map(|md| [md.eigenvalue, md.eigenvalue.conj()])
        .chain(a.aperiodic.iter().map(|&r| Complex::new(r, 0.0)))
        .filter(|l| l.norm() > floor)
        .collect();
    let theirs: Vec<Complex<f64>> = a_eigenvalues(m, s)
        .into_iter()
        .filter(|l| l.norm() > floor)
        .collect();
    assert_eq!(ours.len(), theirs.len(), "modes {ours:?}\nA {theirs:?}");
    let mut worst = 0.0f64;
    for l in &theirs {
        let (k, d) = ours
            .iter()
            .map(|o| (o - l).norm() / (l.norm() + ABS / rel))
            .enumerate()
            .min_by(|p, q| p.1.total_cmp(&q.1))
            .unwrap();
        assert!(d < rel, "A's {l} is not among modes' ({d:e})");
        worst = worst.max(d);
        ours.remove(k);
    }
    worst
}

/// Zero-eigenvalue clusters of the free bus (its attitude and translation
/// are integrators, Jordan chains at 0) are resolved by either solver only
/// to ~√(δ) ‖A‖ with δ ~ 1e-12 the differences' relative accuracy, i.e. ~2e-5
/// rad/s here; eigenvalues above 1e-4 rad/s are compared, each to
/// `rel |λ| + ABS`: a slow eigenvalue beside that cluster (the tumbling
/// bus's aperiodic 4.4e-4 /s) shares some of its absolute uncertainty
/// (measured 6.8e-9 /s, and 9e-8 /s with an imbalanced wheel's load).
const FLOOR: f64 = 1e-4;
const ABS: f64 = 2e-7;

/// `bus_4vscmg_flex_arrays` with cmg1 at 6000 rpm and the other wheels
/// stopped (the end point of docs/analysis.md §2.2's sweep), at the model's
/// own bus rates (0.01, −0.01, 0.005) rad/s and deformed, vibrating arrays:
/// not an equilibrium. Every eigenvalue of `modes` above the zero cluster
/// is one of `linearize`'s `A` (all terms, sixth-order differences) to 1e-6
/// relative (the two are central differences of the same engine, fourth
/// and sixth order, each accurate to ~1e-10; 1e-6 leaves the eigen-solves
/// room): the nutation at 9.0008 mHz (damping 3.9e-3 and an aperiodic
/// 4.4e-4 /s: frozen-time), not the 7.66 mHz of a bus at rest. Also at the
/// model's own state (all four wheels at 600 rad/s, zero total momentum).
/// Measured ≤ 3.4e-8 (relative to `|λ| + ABS/rel`). Without the terms of (A.6) that were missing (the
/// inertial `∂M/∂q u̇₀` and the rate-independent rest) the nutation was
/// 9.000594 mHz (2.2e-5 off) and the arrays' modes up to 1.3e-6 off.
#[test]
fn modes_of_the_tumbling_flexible_spacecraft_are_the_eigenvalues_of_linearize() {
    let m = locked_example("bus_4vscmg_flex_arrays", None);
    let own = State::initial(&m);
    let mut end = own.clone();
    set(&m, &mut end, "cmg1.Omega", 6000.0 * PI / 30.0);
    for d in ["cmg2", "cmg3", "cmg4"] {
        set(&m, &mut end, &format!("{d}.Omega"), 0.0);
    }
    for (label, s) in [("sweep end", &end), ("initial state", &own)] {
        let worst = same_spectrum(&m, s, FLOOR, 1e-6);
        println!("{label}: worst relative difference {worst:.1e}");
    }
    let a = modal_analysis(&m, &end.x).unwrap();
    let nutation = a.modes[0].frequency_hz;
    assert!((nutation - 9.0008e-3).abs() < 1e-7, "{nutation}");
}

/// Docs/analysis.md (A.9) at a state that is not a (relative) equilibrium:
/// `models/sada.toml` mid-manoeuvre (t = 635 s, both arrays turned to 0.7
/// rad by their prescribed drives, the left one bent `η₁ = 0.3`, the right
/// one vibrating `η̇₂ = 0.02`, the bus at its own rates, cmg1 at 6000 rpm,
/// the others stopped): `modes`' eigenvalues are `linearize`'s (a
/// frozen-time linearization, with u̇₀ the accelerations there) to 1e-6
/// relative above the zero cluster (as above; measured 7.4e-11). With
/// `u̇₀ = 0` in (A.6) (the term left out before) an array mode at 3.53 Hz is
/// off by 3.3e-6 and the test fails.
#[test]
fn modes_at_a_non_equilibrium_state_are_the_eigenvalues_of_linearize() {
    let m = locked_example("sada", None);
    let mut s = State::initial(&m);
    s.t = 635.0;
    set(&m, &mut s, "array_left.joint.q[1]", 0.7);
    set(&m, &mut s, "array_right.joint.q[1]", 0.7);
    set(&m, &mut s, "array_left.eta[1]", 0.3);
    set(&m, &mut s, "array_right.eta_dot[2]", 0.02);
    set(&m, &mut s, "cmg1.Omega", 6000.0 * PI / 30.0);
    for d in ["cmg2", "cmg3", "cmg4"] {
        set(&m, &mut s, &format!("{d}.Omega"), 0.0);
    }
    let worst = same_spectrum(&m, &s, FLOOR, 1e-6);
    println!("sada mid-manoeuvre: worst relative difference {worst:.1e}");
}

/// The frequency of the largest peak of the Hann-windowed, mean-removed
/// signal's discrete-time Fourier transform in `[lo, hi]` [Hz]: a grid of
/// 400 points, then golden-section refinement (interpolation between the
/// DFT's bins `1/T`).
fn dtft_peak(s: &[f64], dt: f64, lo: f64, hi: f64) -> f64 {
    let n = s.len();
    let mean = s.iter().sum::<f64>() / n as f64;
    let amp = |f: f64| {
        let (mut re, mut im) = (0.0, 0.0);
        for (k, v) in s.iter().enumerate() {
            let w = 0.5 - 0.5 * (2.0 * PI * k as f64 / (n - 1) as f64).cos();
            let (sn, cs) = (2.0 * PI * f * k as f64 * dt).sin_cos();
            re += w * (v - mean) * cs;
            im -= w * (v - mean) * sn;
        }
        re * re + im * im
    };
    let grid = 400;
    let df = (hi - lo) / grid as f64;
    let best = (0..=grid)
        .map(|i| lo + df * i as f64)
        .max_by(|p, q| amp(*p).total_cmp(&amp(*q)))
        .unwrap();
    let (mut a, mut b) = (best - df, best + df);
    for _ in 0..60 {
        let (m1, m2) = (a + 0.382 * (b - a), a + 0.618 * (b - a));
        if amp(m1) > amp(m2) {
            b = m2;
        } else {
            a = m1;
        }
    }
    0.5 * (a + b)
}

/// Docs/analysis.md §2.2, "which nutation is right": the nonlinear model
/// (devices locked, DOP853 at rtol 1e-11) from the bus at rest and from
/// the bus spinning at −0.01 rad/s about y (the model's own spin
/// component), each with a small transverse rate 1e-4 rad/s, cmg1 at 6000
/// rpm: the nutation frequency of the bus rate ω_x over 1000 s (7.7 and
/// 9.0 periods; the DFT's bin is 1e-3 Hz, 13 % of the frequency, the
/// interpolated peak of one tone under a Hann window is biased only by the
/// leakage of its image at −f and of the other components: ~2e-5 here)
/// equals `modes` at that state to 1e-4 relative (measured 2.5e-5 at
/// both); at rest it is the rigid estimate `h/√(I₁I₂)` in its exact form
/// for a general inertia, `√(hᵀ I_C h / det I_C)` (the gyrostat's
/// characteristic polynomial `det(λ I_C + h̃) = λ³ det I_C + λ hᵀ I_C h`),
/// with `I_C` the system's inertia about its centre of mass computed here
/// from the model's data (bus, the CMGs' point masses and inertias, the
/// arrays as uniform rods with their polar inertia): 7.66 mHz, to 1e-3
/// (the arrays' flexibility, (f_nut / f_array)² ~ 2e-4, and the FE model's
/// lumped rotary inertia; measured 1.1e-4). The spinning bus's nutation is
/// 18 % higher: Euler's `(I_y − I_t) ω_y` adds to `h`.
#[test]
fn the_nutation_is_the_simulated_one_and_the_rigid_estimate() {
    let m = locked_example(
        "bus_4vscmg_flex_arrays",
        Some("method = \"dop853\"\nrtol = 1e-11\natol = 1e-13\nmax_step = 0.05"),
    );
    let l = StateLayout::of(&m);
    let h = 0.05 * 6000.0 * PI / 30.0;
    let mut measured = Vec::new();
    for spin in [0.0, -0.01] {
        let mut s = State::initial(&m);
        for i in l.u() {
            s.x[i] = 0.0;
        }
        set(&m, &mut s, "array_left.eta[1]", 0.0);
        set(&m, &mut s, "cmg1.Omega", 6000.0 * PI / 30.0);
        for d in ["cmg2", "cmg3", "cmg4"] {
            set(&m, &mut s, &format!("{d}.Omega"), 0.0);
        }
        set(&m, &mut s, "bus.joint.u[5]", spin);
        set(&m, &mut s, "bus.joint.u[4]", 1e-4);
        let a = modal_analysis(&m, &s.x).unwrap();
        let f = a.modes[0].frequency_hz;
        let mut sim = Simulation::try_new(m.clone()).unwrap();
        sim.state_mut().x.copy_from_slice(&s.x);
        let (dt, t_end) = (0.5, 1000.0);
        let wx = l.nq + 3;
        let mut signal = vec![s.x[wx]];
        for k in 1..=(t_end / dt) as usize {
            sim.advance_to(k as f64 * dt).unwrap();
            signal.push(sim.state().x[wx]);
        }
        let f_sim = dtft_peak(&signal, dt, 0.5 * f, 1.5 * f);
        let rel = (f_sim / f - 1.0).abs();
        println!("bus spin {spin}: modes {f:.9e} Hz, simulated {f_sim:.9e} Hz, rel {rel:.1e}");
        assert!(rel < 1e-4, "spin {spin}: {f_sim} vs {f}");
        measured.push(f);
    }
    // I_C from the model's data (docs/model-format.md), about the centre of
    // mass, in the bus frame.
    let mut parts: Vec<(f64, Vector3<f64>, Matrix3<f64>)> = Vec::new();
    // `inertia_products = [Ixy, Ixz, Iyz]` are the tensor's elements.
    let bus_i = Matrix3::new(86.0, 0.5, -0.3, 0.5, 85.0, 0.2, -0.3, 0.2, 113.0);
    parts.push((500.0, Vector3::zeros(), bus_i));
    let cmg = [
        (
            [0.5, 0.0, 0.3],
            [0.8165408118857462, 0.0, 0.5772877120855479],
            [0.0, 1.0, 0.0],
        ),
        (
            [0.0, 0.5, 0.3],
            [0.0, 0.8165408118857462, 0.5772877120855479],
            [-1.0, 0.0, 0.0],
        ),
        (
            [-0.5, 0.0, 0.3],
            [-0.8165408118857462, 0.0, 0.5772877120855479],
            [0.0, -1.0, 0.0],
        ),
        (
            [0.0, -0.5, 0.3],
            [0.0, -0.8165408118857462, 0.5772877120855479],
            [1.0, 0.0, 0.0],
        ),
    ];
    for (p, g, sp) in cmg {
        let (g, sp) = (Vector3::from(g), Vector3::from(sp));
        let t = g.cross(&sp);
        // Gimbal frame I_Gs ŝŝ + I_Gt t̂t̂ + I_Gg ĝĝ, rotor I_Ws ŝŝ + I_Wt (1 − ŝŝ).
        let j = sp * sp.transpose() * (0.01 + 0.05)
            + t * t.transpose() * (0.01 + 0.03)
            + g * g.transpose() * (0.015 + 0.03);
        parts.push((8.0, Vector3::from(p), j));
    }
    // Arrays: 4 kg/m from 0.9 to 5.9 m along ±y, polar inertia 0.3 kg m²/m
    // about y; 200 slices (midpoint rule, relative error ~1e-6).
    for side in [1.0, -1.0] {
        let n = 200;
        for k in 0..n {
            let y = side * (0.9 + 5.0 * (k as f64 + 0.5) / n as f64);
            let dl = 5.0 / n as f64;
            let polar = Matrix3::new(0.0, 0.0, 0.0, 0.0, 0.3 * dl, 0.0, 0.0, 0.0, 0.0);
            parts.push((4.0 * dl, Vector3::new(0.0, y, 0.0), polar));
        }
    }
    let mass: f64 = parts.iter().map(|p| p.0).sum();
    let c = parts.iter().map(|p| p.1 * p.0).sum::<Vector3<f64>>() / mass;
    let i_c = parts.iter().fold(Matrix3::zeros(), |acc, (mi, r, j)| {
        let d = r - c;
        acc + j + (Matrix3::identity() * d.norm_squared() - d * d.transpose()) * *mi
    });
    let hv = Vector3::new(0.0, h, 0.0);
    let rigid = ((hv.transpose() * i_c * hv)[(0, 0)] / i_c.determinant()).sqrt() / (2.0 * PI);
    let rel = (measured[0] / rigid - 1.0).abs();
    println!(
        "rigid estimate {rigid:.9e} Hz, modes at rest {:.9e} Hz, rel {rel:.1e}",
        measured[0]
    );
    assert!(rel < 1e-3, "{} vs {rigid}", measured[0]);
    assert!(measured[1] > 1.15 * measured[0]);
}

/// Docs/analysis.md §2, imbalanced wheels: `modes` analyses the
/// configuration frozen at the state's wheel angle θ₀ (an imbalanced wheel
/// has no equilibrium). `linearize` has θ as a state, but with the wheel at
/// constant speed `δθ̇ = δΩ = const`: θ only feeds the other equations, so
/// `A`'s other eigenvalues are those at frozen θ. With cmg1 imbalanced
/// (fully coupled and simple models, U_s = 1e-3 kg m, U_d = 1e-4 kg m², at
/// 6000 rpm: a 395 N centrifugal load, in Q_nl(q, 0) resp. Q_ext — the
/// rate-independent device terms of (A.6)) on the tumbling flexible
/// spacecraft, `modes` equals `A` to 1e-6 above the zero cluster, as for
/// balanced wheels (measured 1.7e-7 and 4.5e-7 relative to `|λ| + ABS/rel`,
/// both the slow aperiodic eigenvalue; the oscillatory ones ≤ 1e-7).
#[test]
fn modes_with_an_imbalanced_wheel_are_those_at_its_frozen_angle() {
    for kind in ["fully_coupled", "simple"] {
        let path = common::models_dir().join("bus_4vscmg_flex_arrays.toml");
        let text = std::fs::read_to_string(path)
            .unwrap()
            .replace("drive = \"torque\"", "kind = \"momentum_wheel\"")
            .replacen(
                "Omega0 = 600.0\n",
                &format!("Omega0 = 600.0\nwheel_mass = 5.0\ntheta0 = 0.4\nimbalance = {{ model = \"{kind}\", U_s = 1.0e-3, U_d = 1.0e-4 }}\n"),
                1,
            );
        let m = model(&text);
        let mut s = State::initial(&m);
        set(&m, &mut s, "cmg1.Omega", 6000.0 * PI / 30.0);
        for d in ["cmg2", "cmg3", "cmg4"] {
            set(&m, &mut s, &format!("{d}.Omega"), 0.0);
        }
        let worst = same_spectrum(&m, &s, FLOOR, 1e-6);
        println!("{kind}: worst relative difference {worst:.1e}");
    }
}
