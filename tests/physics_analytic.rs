//! Contract §7.5: analytic cases — the torque-free axisymmetric gyrostat,
//! a physical pendulum carrying a rotor, and a spring–mass on a prismatic
//! hinge (undamped and damped), each against its closed form.

mod common;
use common::*;
use gyroflex::simulation::Simulation;
use gyroflex::variables::VariableTable;

fn output(sim: &mut Simulation, name: &str) -> f64 {
    let table = VariableTable::new(&sim.model);
    let v = table.variables[table.find(name).unwrap()].var;
    sim.evaluate().unwrap().read(v)
}

/// An axisymmetric body (transverse inertia I_t, axial I_a, both including
/// the wheel assembly) with a wheel of spin inertia I_Ws along the symmetry
/// axis at relative speed Ω: ω_z and Ω stay constant, and the transverse
/// angular velocity rotates in the body at λ = ((I_a − I_t) ω_z + I_Ws Ω)/I_t.
/// DOPRI5 at 1e-12 over 20 s (~30 turns of the transverse vector): global
/// error ~1e-11 of |ω|; bound 1e-9.
#[test]
fn torque_free_axisymmetric_gyrostat_matches_closed_form() {
    let text = r#"
name = "gyrostat"
[solver]
method = "dopri5"
rtol = 1e-12
atol = 1e-12
max_step = 0.01
[[body]]
name = "hub"
parent = "ground"
mass = 100.0
inertia = [30.0, 30.0, 50.0]
[body.joint]
type = "free"
u0 = [0.0, 0.0, 0.0, 0.05, -0.02, 0.3]
[[vscmg]]
name = "wheel"
body = "hub"
gimbal_axis = [1.0, 0.0, 0.0]
spin_axis = [0.0, 0.0, 1.0]
mass = 5.0
I_Gs = 0.01
I_Gt = 0.02
I_Gg = 0.02
I_Ws = 0.2
I_Wt = 0.1
Omega0 = 50.0
kind = "reaction_wheel"
"#;
    let model = build(&spec_from_str(text));
    let (it, ia) = (30.0 + 0.02 + 0.1, 50.0 + 0.01 + 0.2);
    let (i_ws, om) = (0.2, 50.0);
    let (wx0, wy0, wz) = (0.05f64, -0.02f64, 0.3f64);
    let lambda = ((ia - it) * wz + i_ws * om) / it;
    let mut sim = Simulation::new(model);
    for k in 1..=20 {
        let t = k as f64;
        sim.advance_to(t).unwrap();
        let (c, s) = ((lambda * t).cos(), (lambda * t).sin());
        let wx = wx0 * c - wy0 * s;
        let wy = wx0 * s + wy0 * c;
        let got = [
            output(&mut sim, "hub.omega[1]"),
            output(&mut sim, "hub.omega[2]"),
            output(&mut sim, "hub.omega[3]"),
        ];
        let err = ((got[0] - wx).powi(2) + (got[1] - wy).powi(2) + (got[2] - wz).powi(2)).sqrt();
        assert!(
            err < 1e-9 * 0.3,
            "t = {t}: ω {got:?} vs closed form [{wx}, {wy}, {wz}]"
        );
        assert!((output(&mut sim, "wheel.Omega") - om).abs() < 1e-9 * om);
    }
}

/// Complete elliptic integral of the first kind by the arithmetic–geometric
/// mean: K(k) = π / (2 AGM(1, √(1 − k²))).
fn elliptic_k(k: f64) -> f64 {
    let (mut a, mut b) = (1.0f64, (1.0 - k * k).sqrt());
    for _ in 0..40 {
        let (an, bn) = (0.5 * (a + b), (a * b).sqrt());
        a = an;
        b = bn;
    }
    std::f64::consts::PI / (2.0 * a)
}

/// A physical pendulum (revolute hinge, gravity) released from θ0 = 1 rad
/// returns to θ0 with zero rate after its exact period
/// T = 4 √(I_eff / (m g L)) K(sin(θ0/2)). It carries a rotor spinning about
/// the hinge axis with zero motor torque: the rotor's absolute spin stays
/// constant, so the effective inertia is the pendulum's about the hinge plus
/// only the gimbal's I_Gs, not I_Ws. Bound 1e-8 rad after one period with
/// DOPRI5 at 1e-12.
#[test]
fn pendulum_with_rotor_has_the_exact_period() {
    let (m_b, m_d, l, ic, i_gs, i_ws): (f64, f64, f64, f64, f64, f64) =
        (2.0, 0.5, 0.8, 0.01, 0.003, 0.02);
    let text = format!(
        r#"
name = "pendulum"
gravity = [0.0, 0.0, -9.81]
[solver]
method = "dopri5"
rtol = 1e-12
atol = 1e-12
max_step = 0.01
[[body]]
name = "bob"
parent = "ground"
mass = {m_b}
inertia = [{ic}, {ic}, {ic}]
[body.joint]
type = "revolute"
axis = [1.0, 0.0, 0.0]
child_frame = {{ position = [0.0, 0.0, {l}] }}
q0 = [1.0]
[[vscmg]]
name = "rotor"
body = "bob"
gimbal_axis = [0.0, 1.0, 0.0]
spin_axis = [1.0, 0.0, 0.0]
mass = {m_d}
I_Gs = {i_gs}
I_Gt = 0.001
I_Gg = 0.001
I_Ws = {i_ws}
I_Wt = 0.01
Omega0 = 100.0
kind = "reaction_wheel"
"#
    );
    let model = build(&spec_from_str(&text));
    let m = m_b + m_d;
    let i_eff = ic + m * l * l + i_gs;
    let period = 4.0 * (i_eff / (m * 9.81 * l)).sqrt() * elliptic_k((0.5f64).sin());
    let mut sim = Simulation::new(model);
    let spin0 = 100.0;
    sim.advance_to(0.5 * period).unwrap();
    let th_half = output(&mut sim, "bob.joint.q[1]");
    assert!(
        (th_half + 1.0).abs() < 1e-8,
        "θ(T/2) = {th_half}, expected -1"
    );
    sim.advance_to(period).unwrap();
    let th = output(&mut sim, "bob.joint.q[1]");
    let w = output(&mut sim, "bob.joint.u[1]");
    assert!((th - 1.0).abs() < 1e-8, "θ(T) = {th}");
    assert!(w.abs() < 1e-7, "θ̇(T) = {w}");
    // Absolute rotor spin θ̇ + Ω is conserved (zero wheel torque).
    let om = output(&mut sim, "rotor.Omega");
    assert!(
        (om + w - spin0).abs() < 1e-8 * spin0,
        "absolute spin {}",
        om + w
    );
    // Mid-swing (θ̇ ≠ 0) too.
    sim.advance_to(1.25 * period).unwrap();
    let (om, w) = (
        output(&mut sim, "rotor.Omega"),
        output(&mut sim, "bob.joint.u[1]"),
    );
    assert!(w.abs() > 0.1);
    assert!((om + w - spin0).abs() < 1e-8 * spin0);
}

fn spring_mass(damping: f64) -> Simulation {
    let text = format!(
        r#"
name = "spring_mass"
[solver]
method = "dopri5"
rtol = 1e-12
atol = 1e-13
max_step = 0.01
[[body]]
name = "mass"
parent = "ground"
mass = 2.0
inertia = [0.1, 0.1, 0.1]
[body.joint]
type = "prismatic"
axis = [0.0, 0.6, 0.8]
q0 = [0.1]
u0 = [-0.3]
stiffness = [50.0]
damping = [{damping}]
rest = [0.02]
"#
    );
    Simulation::new(build(&spec_from_str(&text)))
}

/// x(t) − x_rest = A cos ωt + B sin ωt with ω = √(k/m); bound 1e-10 m over
/// 10 s (~11 periods) with DOPRI5 at 1e-12 / 1e-13.
#[test]
fn spring_mass_on_prismatic_hinge_oscillates_at_sqrt_k_over_m() {
    let mut sim = spring_mass(0.0);
    let w = (50.0f64 / 2.0).sqrt();
    for k in 1..=20 {
        let t = 0.5 * k as f64;
        sim.advance_to(t).unwrap();
        let x = 0.02 + 0.08 * (w * t).cos() + (-0.3 / w) * (w * t).sin();
        let got = output(&mut sim, "mass.joint.q[1]");
        assert!((got - x).abs() < 1e-10, "t = {t}: {got} vs {x}");
        // The body origin moves along the axis.
        let z = output(&mut sim, "mass.r[3]");
        assert!((z - 0.8 * got).abs() < 1e-14);
    }
}

/// Underdamped: x − x_rest = e^{−ζω t}(A cos ω_d t + B sin ω_d t),
/// ω_d = ω √(1 − ζ²), ζ = c / (2 √(k m)). Same bound.
#[test]
fn damped_spring_mass_decays_as_closed_form() {
    let c = 2.0;
    let mut sim = spring_mass(c);
    let (k, m) = (50.0f64, 2.0f64);
    let w = (k / m).sqrt();
    let zeta = c / (2.0 * (k * m).sqrt());
    let wd = w * (1.0 - zeta * zeta).sqrt();
    let (a, v0) = (0.08, -0.3);
    let b = (v0 + zeta * w * a) / wd;
    for i in 1..=20 {
        let t = 0.5 * i as f64;
        sim.advance_to(t).unwrap();
        let x = 0.02 + (-zeta * w * t).exp() * (a * (wd * t).cos() + b * (wd * t).sin());
        let got = output(&mut sim, "mass.joint.q[1]");
        assert!((got - x).abs() < 1e-10, "t = {t}: {got} vs {x}");
    }
}
