//! The integrators: RK4's global error falls at fourth order, DOPRI5 meets
//! its tolerance and stops exactly at requested times, quaternions stay
//! normalised.

mod common;
use common::*;
use gyroflex::simulation::Simulation;

fn final_state(s: &gyroflex::model::ModelFile, t: f64) -> Vec<f64> {
    let mut sim = Simulation::new(build(s));
    sim.advance_to(t).unwrap();
    sim.state().x.clone()
}

fn err(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// Halving the RK4 step divides the error at t = 2 s by 2^4 = 16 (the
/// reference is DOPRI5 at 1e-13, whose error is far below RK4's at these
/// steps). The ratio must lie in [13, 19]: the asymptotic regime, with room
/// for the next-order term.
#[test]
fn rk4_error_falls_at_fourth_order() {
    let base = torque_free(spec_named("bus_4vscmg_panels"));
    let reference = final_state(&with_dopri(base.clone(), 1e-13, 1e-14), 2.0);
    let e: Vec<f64> = [0.01, 0.005, 0.0025]
        .iter()
        .map(|&h| err(&final_state(&with_rk4(base.clone(), h), 2.0), &reference))
        .collect();
    let (r1, r2) = (e[0] / e[1], e[1] / e[2]);
    eprintln!("errors {e:?}, ratios {r1:.2} {r2:.2}");
    assert!(e[2] > 1e-12, "RK4 error too small to measure: {}", e[2]);
    assert!((13.0..19.0).contains(&r1), "ratio {r1}");
    assert!((13.0..19.0).contains(&r2), "ratio {r2}");
}

/// DOPRI5's global error shrinks with the tolerance: at rtol = 1e-6 and
/// 1e-9 the error over 2 s is within 100× the tolerance (global error
/// accumulates over ~100 steps), and the tighter run is more accurate.
#[test]
fn dopri5_error_follows_tolerance() {
    let base = torque_free(spec_named("bus_4vscmg_panels"));
    let reference = final_state(&with_dopri(base.clone(), 1e-13, 1e-14), 2.0);
    let scale = reference.iter().map(|v| v.abs()).fold(0.0, f64::max);
    let mut last = f64::INFINITY;
    for tol in [1e-6, 1e-9] {
        let e = err(
            &final_state(&with_dopri(base.clone(), tol, tol), 2.0),
            &reference,
        ) / scale;
        assert!(e < 100.0 * tol, "tol {tol}: error {e}");
        assert!(e < last);
        last = e;
    }
}

/// Output times are hit exactly, whatever the internal step.
#[test]
fn integration_stops_exactly_at_requested_times() {
    for s in [
        with_dopri(spec_named("bus_4vscmg"), 1e-8, 1e-10),
        with_rk4(spec_named("bus_4vscmg"), 0.003),
    ] {
        let mut sim = Simulation::new(build(&s));
        for t in [0.1, 0.1234567, 0.5, 1.0 / 3.0 + 0.5, 2.0] {
            sim.advance_to(t).unwrap();
            assert_eq!(sim.state().t, t);
        }
    }
}

/// Hinge quaternions are renormalised after a step whose norm drift
/// exceeds `QUAT_RENORM_BOUND` (docs/solvers.md §4): their norm is 1 to
/// within the bound (plus the round-off of computing it), and the drift
/// before renormalisation is reported and small.
#[test]
fn quaternions_stay_normalised_and_drift_is_reported() {
    use gyroflex::simulation::QUAT_RENORM_BOUND;
    let mut sim = Simulation::new(build(&with_rk4(spec_named("tree8_all_hinges"), 0.005)));
    sim.advance_to(5.0).unwrap();
    for b in &sim.model.bodies {
        if let Some(o) = b.joint.quat_offset() {
            let q = &sim.state().x[b.q_offset + o..b.q_offset + o + 4];
            let n = q.iter().map(|v| v * v).sum::<f64>().sqrt();
            assert!((n - 1.0).abs() <= QUAT_RENORM_BOUND + 4.0 * f64::EPSILON);
        }
    }
    // The steps of 5 ms drift by more than the bound: renormalisation ran.
    assert!(sim.quat_norm_drift() > QUAT_RENORM_BOUND);
    assert!(
        sim.quat_norm_drift() > 0.0 && sim.quat_norm_drift() < 1e-8,
        "{}",
        sim.quat_norm_drift()
    );
}
