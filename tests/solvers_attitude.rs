//! No attitude round-off floor (docs/solvers.md §4): with the compensated
//! state update and renormalisation only beyond a norm drift of 1e-12, a
//! body turning at a constant rate keeps its attitude to round-off however
//! many steps it takes.

mod common;
use common::*;
use gyroflex::math::rotation::{quat_from_axis_angle, quat_mul, Quat};
use gyroflex::simulation::Simulation;
use nalgebra::Vector3;

/// A torque-free body with isotropic inertia: its rate stays constant, its
/// attitude is `q0 ⊗ exp(ω t / 2)` in closed form.
const SPINNER: &str = r#"
name = "spinner"
gravity = [0.0, 0.0, 0.0]
[solver]
method = "rk4"
step = 0.001
[[body]]
name = "rotor"
parent = "ground"
mass = 10.0
inertia = [2.0, 2.0, 2.0]
[body.joint]
type = "free"
q0 = [0.0, 0.0, 0.0, 0.8, 0.36, -0.48, 0.0]
u0 = [0.0, 0.0, 0.0, 0.01, -0.02, 0.015]
"#;

/// The angle [rad] of the rotation between the state's attitude (normalised)
/// and the exact one at time `t`.
fn attitude_error(sim: &Simulation) -> f64 {
    let b = &sim.model.bodies[0];
    let o = b.q_offset + b.joint.quat_offset().unwrap();
    let x = &sim.state().x;
    let n = (x[o] * x[o] + x[o + 1] * x[o + 1] + x[o + 2] * x[o + 2] + x[o + 3] * x[o + 3]).sqrt();
    let q: Quat = [x[o] / n, x[o + 1] / n, x[o + 2] / n, x[o + 3] / n];
    let q0: Quat = [0.8, 0.36, -0.48, 0.0];
    let omega = Vector3::new(0.01, -0.02, 0.015);
    let t = sim.state().t;
    let exact = quat_mul(
        &q0,
        &quat_from_axis_angle(&omega.normalize(), omega.norm() * t),
    );
    let d = quat_mul(&[exact[0], -exact[1], -exact[2], -exact[3]], &q);
    2.0 * (d[1] * d[1] + d[2] * d[2] + d[3] * d[3])
        .sqrt()
        .atan2(d[0].abs())
}

/// 10^6 RK4 steps of 1 ms at |ω| = 0.027 rad/s: the truncation error is
/// ~1e-17 rad in all (|ω h|^5 per step), so what is left is round-off,
/// which must stay at the level of one step's (≤ 1e-13 rad; the closed
/// form itself rounds the 27 rad angle to ~1e-15), and not grow from 10^5
/// to 10^6 steps by more than a few ulps of the angle (a floor that grows
/// with the number of steps would grow tenfold).
#[test]
fn attitude_error_stays_at_round_off_over_a_million_steps() {
    let mut sim = Simulation::new(build(&spec_from_str(SPINNER)));
    sim.advance_to(100.0).unwrap();
    let e5 = attitude_error(&sim);
    sim.advance_to(1000.0).unwrap();
    let e6 = attitude_error(&sim);
    eprintln!("attitude error after 1e5 steps {e5:.2e} rad, after 1e6 steps {e6:.2e} rad");
    assert!(e6 <= 1e-13, "after 1e6 steps: {e6:e} rad");
    assert!(e6 <= e5 + 2e-14, "grew from {e5:e} to {e6:e} rad");
}

/// The same with DOP853 at rtol 1e-12: its steps are long (the motion is
/// a pure rotation), and the error stays at round-off too.
#[test]
fn dop853_attitude_error_stays_at_round_off() {
    let mut s = spec_from_str(SPINNER);
    s.solver.method = gyroflex::model::Method::Dop853;
    s.solver.rtol = 1e-12;
    s.solver.atol = 1e-14;
    s.solver.max_step = 0.01;
    let mut sim = Simulation::new(build(&s));
    sim.advance_to(1000.0).unwrap();
    let e = attitude_error(&sim);
    eprintln!("DOP853 attitude error after 1e5 steps of 10 ms: {e:.2e} rad");
    assert!(sim.derivative_evaluations() > 1_000_000, "steps of 10 ms");
    assert!(e <= 1e-13, "{e:e} rad");
}
