//! Issue #5 item 2 and 4: `linearize` against central differences of the
//! nonlinear model for every example model, against closed forms (the
//! pendulum) and against the linear spacecraft equations built from the
//! global matrices (docs/derivation.md §12).

mod common;
use common::*;
use gyroflex::analysis::linearize::{
    inverse_right_jacobian, linearize, linearize_with_inputs, quat_exp, StateSpace, TangentChart,
};
use gyroflex::dynamics::{global_matrices, Workspace};
use gyroflex::math::rotation::{quat_conj, quat_mul, quat_to_rotation_vector};
use gyroflex::model::schema::DriveMode;
use gyroflex::model::Model;
use gyroflex::simulation::Simulation;
use gyroflex::system::{Inputs, State, StateLayout};
use gyroflex::variables::{write_input, VariableTable};
use nalgebra::{DMatrix, Vector3};

/// Plain central differences of `f̃` (the chart's tangent rate of the
/// engine's `ẋ`) and of the outputs, at step `h` relative to each
/// direction's value (at least `h` absolute): `(A, B, C, D)` before the
/// impulse transformation of eq. (12.4).
fn central_differences(model: &Model, ss: &StateSpace, h: f64) -> [DMatrix<f64>; 4] {
    let chart = TangentChart::new(model, &ss.x0);
    let table = VariableTable::new(model);
    let inputs: Vec<_> = table.inputs().map(|(_, v)| v.var).collect();
    let outputs: Vec<_> = table.outputs().map(|(_, v)| v.var).collect();
    let mut sim = Simulation::new(model.clone());
    let l = StateLayout::of(model);
    let (n, ni, no) = (chart.n, inputs.len(), outputs.len());
    let mut eval = |delta: &[f64], dw: &[f64]| -> (Vec<f64>, Vec<f64>) {
        let mut x = ss.x0.clone();
        chart.retract(delta, &mut x);
        for k in 0..ni {
            write_input(sim.inputs_mut_no_impulse(), inputs[k], ss.w0[k] + dw[k]);
        }
        let mut xd = vec![0.0; l.len()];
        sim.derivative(&x, &mut xd).unwrap();
        let mut f = vec![0.0; n];
        chart.tangent_rate(&x, &xd, &mut f);
        sim.state_mut().x.copy_from_slice(&x);
        let out = sim.evaluate().unwrap();
        let y = outputs.iter().map(|&v| out.read(v)).collect();
        (f, y)
    };
    let mut base = vec![0.0; n];
    chart.local(&ss.x0, &mut base);
    let mut values = vec![0.0; n];
    {
        // Operating values of the linear coordinates set the step scale.
        let full = gyroflex::analysis::linearize::full_state_labels(model);
        for (t, lab) in chart.labels.iter().enumerate() {
            if let Some(i) = full.iter().position(|f| f == lab) {
                values[t] = ss.x0[i];
            }
        }
    }
    let mut out = [
        DMatrix::zeros(n, n),
        DMatrix::zeros(n, ni),
        DMatrix::zeros(no, n),
        DMatrix::zeros(no, ni),
    ];
    for k in 0..n {
        let s = h * values[k].abs().max(1.0);
        let mut d = vec![0.0; n];
        d[k] = s;
        let (fp, yp) = eval(&d, &vec![0.0; ni]);
        d[k] = -s;
        let (fm, ym) = eval(&d, &vec![0.0; ni]);
        for i in 0..n {
            out[0][(i, k)] = (fp[i] - fm[i]) / (2.0 * s);
        }
        for i in 0..no {
            out[2][(i, k)] = (yp[i] - ym[i]) / (2.0 * s);
        }
    }
    for k in 0..ni {
        let s = h * ss.w0[k].abs().max(1.0);
        let mut w = vec![0.0; ni];
        w[k] = s;
        let (fp, yp) = eval(&vec![0.0; n], &w);
        w[k] = -s;
        let (fm, ym) = eval(&vec![0.0; n], &w);
        for i in 0..n {
            out[1][(i, k)] = (fp[i] - fm[i]) / (2.0 * s);
        }
        for i in 0..no {
            out[3][(i, k)] = (yp[i] - ym[i]) / (2.0 * s);
        }
    }
    out
}

fn has_prescribed_gimbal(model: &Model) -> bool {
    model
        .devices
        .iter()
        .any(|d| d.gimbal == gyroflex::model::Channel::Prescribed)
}

/// Largest entry difference relative to the larger matrix's largest entry
/// (at least 1).
fn rel_diff(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
    (a - b).amax() / a.amax().max(b.amax()).max(1.0)
}

/// Central differences at h = 1e-5 (relative) carry a truncation error
/// h²/6·|f'''| ~ 1e-11 and a round-off error ε|f|/h ~ 1e-11 of the scale
/// of the entries; observed differences are at most 1.2e-9 (outputs with
/// wheels at 300 rad/s, whose third derivatives exceed the entries). The
/// bound 1e-7 leaves a factor of 100 over that, while an error in a
/// Jacobian column, an input map or an output map is of order one.
const FD_BOUND: f64 = 1e-7;

fn check_against_central_differences(model: &Model, state: &State, what: &str) {
    let ss = linearize(model, state).unwrap();
    assert!(
        ss.error_estimate < 1e-9,
        "{what}: Richardson error estimate {}",
        ss.error_estimate
    );
    let [a, b, c, d] = central_differences(model, &ss, 1e-5);
    for (name, x, y) in [
        ("A", &ss.a, &a),
        ("B", &ss.b, &b),
        ("C", &ss.c, &c),
        ("D", &ss.d, &d),
    ] {
        let r = rel_diff(x, y);
        assert!(r < FD_BOUND, "{what}: {name} differs by {r:.2e}");
        assert!(x.amax() > 0.0, "{what}: {name} is zero");
    }
}

#[test]
fn every_example_model_matches_central_differences() {
    for path in example_models() {
        let model = Model::from_file(&path).unwrap();
        assert!(!has_prescribed_gimbal(&model));
        // A prescribed hinge coordinate leaves the state space (constrained,
        // tests/drives.rs); the full-chart differences here do not apply.
        if !gyroflex::system::drive::prescribed_speeds(&model).is_empty() {
            continue;
        }
        check_against_central_differences(
            &model,
            &State::initial(&model),
            &path.display().to_string(),
        );
    }
}

/// A random, fast-rotating state of the 8-body tree (every hinge kind,
/// quaternions far from the identity, wheels at up to 300 rad/s).
#[test]
fn random_state_of_the_tree_matches_central_differences() {
    let model = build(&spec_named("tree8_all_hinges"));
    let mut rng = Rng::new(17);
    let x = random_state(&model, &mut rng, 300.0);
    check_against_central_differences(&model, &State { t: 0.0, x }, "tree8 random");
}

/// The chart's rate formula (12.2) against a central difference in time of
/// the chart itself: `δθ(x + τẋ)`.
#[test]
fn rotation_chart_rate_is_the_time_derivative_of_the_chart() {
    let q0 = quat_exp(&Vector3::new(0.4, -1.1, 0.7));
    for th in [
        Vector3::new(0.3, 0.2, -0.5),
        Vector3::new(1e-6, 0.0, 2e-6),
        Vector3::new(-2.0, 0.5, 1.0),
    ] {
        let q = quat_mul(&q0, &quat_exp(&th));
        let omega = Vector3::new(0.7, -0.2, 1.3);
        let qd = gyroflex::math::rotation::quat_derivative(&q, &omega);
        let rate = inverse_right_jacobian(&th) * omega;
        let tau = 1e-6;
        let chart = |s: f64| {
            let qs = [
                q[0] + s * qd[0],
                q[1] + s * qd[1],
                q[2] + s * qd[2],
                q[3] + s * qd[3],
            ];
            let n = qs.iter().map(|v| v * v).sum::<f64>().sqrt();
            let qs = qs.map(|v| v / n);
            quat_to_rotation_vector(&quat_mul(&quat_conj(&q0), &qs))
        };
        let fd = (chart(tau) - chart(-tau)) / (2.0 * tau);
        // The chart is a chart: θ of q0 ⊗ exp(θ) is θ.
        assert!((chart(0.0) - th).norm() < 1e-12 * th.norm().max(1.0));
        // O(τ²) truncation and ε/τ round-off: ~1e-10.
        assert!((fd - rate).norm() < 1e-8, "θ = {th:?}: {fd:?} vs {rate:?}");
    }
}

/// A physical pendulum: 2 kg, centre of mass 0.7 m below a revolute hinge
/// about z, central inertia 0.3 kg m² about that axis.
const PENDULUM: &str = r#"
name = "pendulum"
gravity = [0.0, -9.81, 0.0]
[[body]]
name = "rod"
parent = "ground"
mass = 2.0
com = [0.0, -0.7, 0.0]
inertia = [0.2, 0.1, 0.3]
[body.joint]
type = "revolute"
axis = [0.0, 0.0, 1.0]
"#;

/// A physical pendulum (mass m, centre of mass at distance l below a
/// revolute hinge, central inertia I_c about the hinge axis) hanging at
/// rest: `A = [[0, 1], [−m g l / (I_c + m l²), 0]]`, and the angle output
/// is the angle.
#[test]
fn pendulum_linearizes_to_the_closed_form() {
    let model = build(&spec_from_str(PENDULUM));
    let ss = linearize(&model, &State::initial(&model)).unwrap();
    let iq = ss
        .state_labels
        .iter()
        .position(|s| s == "rod.joint.q[1]")
        .unwrap();
    let iu = ss
        .state_labels
        .iter()
        .position(|s| s == "rod.joint.u[1]")
        .unwrap();
    let w2 = 2.0 * 9.81 * 0.7 / (0.3 + 2.0 * 0.49);
    assert!((ss.a[(iq, iu)] - 1.0).abs() < 1e-12);
    assert!(ss.a[(iq, iq)].abs() < 1e-12);
    assert!(
        (ss.a[(iu, iq)] + w2).abs() < 1e-9 * w2,
        "{} vs {}",
        ss.a[(iu, iq)],
        -w2
    );
    assert!(ss.a[(iu, iu)].abs() < 1e-12);
    // The hinge torque enters as 1/I_O.
    let it = ss
        .input_labels
        .iter()
        .position(|s| s == "rod.joint.tau[1]")
        .unwrap();
    assert!((ss.b[(iu, it)] - 1.0 / (0.3 + 2.0 * 0.49)).abs() < 1e-9);
    let yq = ss
        .output_labels
        .iter()
        .position(|s| s == "rod.joint.q[1]")
        .unwrap();
    assert!((ss.c[(yq, iq)] - 1.0).abs() < 1e-12);
}

/// About a trim: a constant hinge torque τ holds the pendulum at θ* with
/// m g l sin θ* = τ; there `A[u, q] = −m g l cos θ* / I_O`. The operating
/// input comes through `linearize_with_inputs`.
#[test]
fn pendulum_about_a_trim_torque() {
    let model = build(&spec_from_str(PENDULUM));
    let (mgl, i_o) = (2.0 * 9.81 * 0.7, 0.3 + 2.0 * 0.49);
    let theta: f64 = 0.6;
    let tau = mgl * theta.sin();
    let mut st = State::initial(&model);
    st.x[0] = theta;
    let trim = [("rod.joint.tau[1]".to_string(), tau)];
    let ss = linearize_with_inputs(&model, &st, &trim).unwrap();
    let (iq, iu) = (0, 1);
    assert_eq!(ss.state_labels[iq], "rod.joint.q[1]");
    // θ* is an equilibrium under the trim torque.
    let want = -mgl * theta.cos() / i_o;
    assert!((ss.a[(iu, iq)] - want).abs() < 1e-9 * want.abs());
    let bad = [("rod.joint.tau[9]".to_string(), 1.0)];
    let err = linearize_with_inputs(&model, &st, &bad).unwrap_err();
    assert!(err.contains("rod.joint.tau[9]"), "{err}");
}

/// Issue #5 item 4: the bus with two flexible arrays and four VSCMGs in
/// prescribed mode (gimbal rates and wheel accelerations commanded), at
/// rest with constant wheel speeds and gimbal angles. With `z` the speeds,
/// `δ` their deflection coordinates, and the global matrices at the
/// nominal state, eq. (12.7)–(12.9):
///
/// `δ̇ = δu = δũ + M⁻¹B₂ δγ̇_c`,
/// `δũ̇ = −M⁻¹K δ − M⁻¹(G + D) δũ + M⁻¹(B₁ − (G + D) M⁻¹B₂) δγ̇_c + M⁻¹B₃ δΩ̇_c`,
/// `δγ̇ = δγ̇_c`, `δΩ̇ = δΩ̇_c`.
///
/// The general linearization (differences of the nonlinear engine) must
/// reproduce these blocks: bound 1e-8 of the largest entry (the Richardson
/// estimate's error is ~1e-12; M⁻¹ has condition ~1e4).
#[test]
fn spacecraft_with_flexible_arrays_and_vscmgs_matches_the_linear_equations() {
    let mut s = spec_named("bus_4vscmg_flex_arrays");
    for d in &mut s.vscmgs {
        d.drive = DriveMode::Prescribed;
        d.gamma0 = 0.3;
    }
    let model = build(&s);
    let l = StateLayout::of(&model);
    let mut st = State::initial(&model);
    for v in &mut st.x[l.u()] {
        *v = 0.0;
    }
    for b in &model.bodies {
        if let Some(f) = &b.flex {
            for v in &mut st.x[f.q_offset..f.q_offset + f.n_modes] {
                *v = 0.0;
            }
        }
    }
    for v in &mut st.x[l.gamma_dot()] {
        *v = 0.0;
    }
    let ss = linearize(&model, &st).unwrap();
    let mut ws = Workspace::new(&model);
    let gm = global_matrices(&model, &mut ws, &st.x, &Inputs::new(&model)).unwrap();
    let (nu, nd) = (l.nu, l.nd);
    let minv = gm.m.clone().try_inverse().unwrap();
    let gd = &gm.g + &gm.d;
    // Tangent state order: [δ (nu) | u (nu) | γ | γ̇ | Ω | W_motor | W_ext].
    assert_eq!(ss.state_labels.len(), 2 * nu + 3 * nd + 2);
    let (o_u, o_g, o_gd, o_om) = (nu, 2 * nu, 2 * nu + nd, 2 * nu + 2 * nd);
    let n = o_om + nd; // without W_motor, W_ext
    let mut a = DMatrix::zeros(n, n);
    for i in 0..nu {
        a[(i, o_u + i)] = 1.0;
    }
    a.view_mut((o_u, 0), (nu, nu)).copy_from(&(-&minv * &gm.k));
    a.view_mut((o_u, o_u), (nu, nu)).copy_from(&(-&minv * &gd));
    a.view_mut((o_u, o_gd), (nu, nd))
        .copy_from(&(&minv * &gm.b1));
    for i in 0..nd {
        a[(o_g + i, o_gd + i)] = 1.0;
    }
    let ss_a = ss.a.view((0, 0), (n, n)).into_owned();
    let r = rel_diff(&ss_a, &a);
    assert!(r < 1e-8, "A differs from eq. (12.8) by {r:.2e}");
    // Input columns: γ̇_c and Ω̇_c of each device.
    let col = |name: &str| ss.input_labels.iter().position(|s| s == name).unwrap();
    let m_b2 = &minv * &gm.b2;
    let b_gd = &minv * (&gm.b1 - &gd * &m_b2);
    let m_b3 = &minv * &gm.b3;
    for (i, d) in model.devices.iter().enumerate() {
        let mut want_g = DMatrix::zeros(n, 1);
        let mut want_o = DMatrix::zeros(n, 1);
        for r in 0..nu {
            want_g[(r, 0)] = m_b2[(r, i)];
            want_g[(o_u + r, 0)] = b_gd[(r, i)];
            want_o[(o_u + r, 0)] = m_b3[(r, i)];
        }
        want_g[(o_g + i, 0)] = 1.0;
        want_o[(o_om + i, 0)] = 1.0;
        let kg = col(&format!("{}.gamma_dot_cmd", d.name));
        let ko = col(&format!("{}.Omega_dot_cmd", d.name));
        let got_g = ss.b.view((0, kg), (n, 1)).into_owned();
        let got_o = ss.b.view((0, ko), (n, 1)).into_owned();
        assert!(rel_diff(&got_g, &want_g) < 1e-8, "{}: B γ̇_c", d.name);
        assert!(rel_diff(&got_o, &want_o) < 1e-8, "{}: B Ω̇_c", d.name);
        // The impulse map: δu jumps by M⁻¹B₂ Δγ̇_c, γ̇ by Δγ̇_c.
        for r in 0..nu {
            assert!((ss.e[(o_u + r, kg)] - m_b2[(r, i)]).abs() < 1e-9 * m_b2.amax());
        }
        assert_eq!(ss.e[(o_gd + i, kg)], 1.0);
    }
    // The structure of eq. (12.8): the gyroscopic coupling of the wheels
    // is present (G ≠ 0 at Ω ≠ 0) and the gimbal angles do not enter at rest.
    assert!(gm.g.amax() > 0.0);
    assert!(ss.a.view((0, o_g), (n, nd)).amax() < 1e-9);
}

/// `gyroflex linearize` writes the labelled model; the JSON holds A with
/// its labels and the operating point.
#[test]
fn cli_writes_the_state_space_model() {
    let dir = std::env::temp_dir().join(format!("gyroflex-lin-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("lin.json");
    let st = std::process::Command::new(env!("CARGO_BIN_EXE_gyroflex"))
        .args(["linearize", "-o"])
        .arg(&out)
        .status()
        .unwrap();
    assert!(st.success());
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    let text = v.to_string();
    for key in [
        "\"A\"",
        "\"B\"",
        "\"C\"",
        "\"D\"",
        "\"E\"",
        "\"x0\"",
        "bus.joint.theta[1]",
    ] {
        assert!(text.contains(key), "{key} missing");
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// The chart's rate (12.2) about a moving reference is the time derivative
/// of the attitude error `exp(δθ(s)) = q₀⁻¹ ⊗ q(s) ⊗ exp(−ω₀ s)` (the error
/// about `q_ref(s) = q₀ ⊗ exp(ω₀ s)`, in the operating body frame), and it
/// vanishes at the operating point itself.
#[test]
fn rotation_chart_rate_follows_the_moving_reference() {
    let model = build(&spec_from_str(&gyrostat_toml("spherical", "")));
    let l = StateLayout::of(&model);
    let q0 = quat_exp(&Vector3::new(0.4, -1.1, 0.7));
    let omega0 = Vector3::new(0.3, -0.5, 1.7);
    let mut x0 = State::initial(&model).x;
    x0[..4].copy_from_slice(&q0);
    x0[l.u()].copy_from_slice(omega0.as_slice());
    let chart = TangentChart::new(&model, &x0);
    let mut xd0 = vec![0.0; l.len()];
    xd0[..4].copy_from_slice(&gyroflex::math::rotation::quat_derivative(&q0, &omega0));
    let mut f0 = vec![0.0; chart.n];
    chart.tangent_rate(&x0, &xd0, &mut f0);
    assert!(f0[..3].iter().all(|v| v.abs() < 1e-15), "{f0:?}");
    for th in [Vector3::new(0.3, 0.2, -0.5), Vector3::new(-2.0, 0.5, 1.0)] {
        let mut delta = vec![0.0; chart.n];
        delta[..3].copy_from_slice(th.as_slice());
        let mut x = x0.clone();
        chart.retract(&delta, &mut x);
        let q = [x[0], x[1], x[2], x[3]];
        let omega = Vector3::new(0.7, -0.2, 1.3);
        let qd = gyroflex::math::rotation::quat_derivative(&q, &omega);
        let mut xd = vec![0.0; l.len()];
        xd[..4].copy_from_slice(&qd);
        let mut f = vec![0.0; chart.n];
        chart.tangent_rate(&x, &xd, &mut f);
        let error = |s: f64| {
            let qs = [
                q[0] + s * qd[0],
                q[1] + s * qd[1],
                q[2] + s * qd[2],
                q[3] + s * qd[3],
            ];
            let n = qs.iter().map(|v| v * v).sum::<f64>().sqrt();
            let qs = qs.map(|v| v / n);
            let back = quat_exp(&(-s * omega0));
            quat_to_rotation_vector(&quat_mul(&quat_mul(&quat_conj(&q0), &qs), &back))
        };
        let tau = 1e-6;
        let fd = (error(tau) - error(-tau)) / (2.0 * tau);
        let got = Vector3::new(f[0], f[1], f[2]);
        // O(τ²) truncation and ε/τ round-off: ~1e-10.
        assert!((fd - got).norm() < 1e-8, "θ = {th:?}: {fd:?} vs {got:?}");
    }
}

/// Issue #13 item 3: about a steadily spinning gyrostat the attitude chart
/// adds no eigenvalues. Euler's equations `I ω̇ + ω × (I ω + h ŝ) = 0` with
/// the wheel's absolute axial momentum `h = I_Ws (ω₃ + Ω₀)` give one
/// nutation pair `±iλ`, `λ = |(I₃ − I₁) ω₃ + h| / I₁` (I₃ the body's axial
/// inertia without the wheel's); every other eigenvalue (attitude, axial
/// spin, wheel, position) is zero. The body-frame chart about a fixed
/// reference would add `±i|ω|/2`, i.e. 0.5 rad/s here, far above the bound.
#[test]
fn spinning_gyrostat_linearizes_to_its_nutation_pair_only() {
    for hinge in ["spherical", "free"] {
        let model = build(&spec_from_str(&gyrostat_toml(hinge, "")));
        let l = StateLayout::of(&model);
        let mut st = State::initial(&model);
        let q = if hinge == "free" { 3 } else { 0 };
        let w = l.nq + if hinge == "free" { 3 } else { 0 };
        st.x[q..q + 4].copy_from_slice(&quat_exp(&Vector3::new(0.9, -0.4, 2.1)));
        let w3 = 1.0;
        st.x[w + 2] = w3;
        let ss = linearize(&model, &st).unwrap();
        let lambda = gyrostat_nutation(w3);
        let eig = ss.a.clone().complex_eigenvalues();
        let mut oscillatory: Vec<f64> = eig
            .iter()
            .map(|e| e.im)
            .filter(|v| v.abs() > 1e-6)
            .collect();
        oscillatory.sort_by(f64::total_cmp);
        assert_eq!(oscillatory.len(), 2, "{hinge}: {eig:?}");
        // The linearization's error estimate is ~1e-12 relative; the
        // eigenvalue of a simple pair inherits it.
        for v in &oscillatory {
            assert!(
                (v.abs() - lambda).abs() < 1e-8 * lambda,
                "{hinge}: {v} vs {lambda}"
            );
        }
        // The rest are zero: the bound is the finite-difference error of
        // A's entries (~1e-12 of ‖A‖ ≈ λ), amplified at most to its square
        // root by the nilpotent (defective) zero blocks.
        for e in eig.iter().filter(|e| e.im.abs() <= 1e-6) {
            assert!(e.norm() < 1e-5 * lambda, "{hinge}: {e}");
        }
    }
}
