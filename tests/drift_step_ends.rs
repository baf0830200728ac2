//! The drift monitor on the command line's dense rows (docs/solvers.md
//! §3a): it is checked on the integrator's own states (step ends), not on
//! the dense output between them. The spin-up from rest at a loose
//! DOP853 tolerance shows why: at t = 0.1 s, inside a step from 0.043 to
//! 0.160 s, the interpolated energy balance is off by ~1e-11 J — 2 % of
//! the energy reached then (6.4e-10 J) — while at the step ends it closes
//! to ~1e-15 J; a genuinely inaccurate integration still fails or warns.

use gyroflex::cli::simulate::{run_to, Observer, RunOptions};
use gyroflex::model::{Method, Model};
use gyroflex::simulation::Simulation;

fn spin_up(method: Method, rtol: f64, step: f64) -> Model {
    let mut m = Model::from_file(std::path::Path::new("models/spin_up.toml")).unwrap();
    m.solver.method = method;
    m.solver.rtol = rtol;
    m.solver.atol = 1e-3 * rtol;
    m.solver.step = step;
    m.solver.max_step = 1.0;
    m
}

/// The warnings of `gyroflex simulate`'s loop on `m` (dense rows), or
/// its error.
fn run(m: Model) -> Result<Vec<String>, String> {
    let mut warnings = Vec::new();
    let mut out = Vec::new();
    let mut obs = Observer {
        warn: &mut |w| warnings.push(w),
        note: &mut |_| {},
        progress: &mut |_| {},
    };
    run_to(m, &RunOptions::default(), &mut out, &mut obs)?;
    Ok(warnings)
}

/// `|Δ(E − W)| / E` at `t`, from the dense output of the step that
/// contains it and at a step's end.
fn balance(sim: &mut Simulation, t: f64, dense: bool) -> f64 {
    let l = sim.layout();
    let (e, w) = if dense {
        sim.at_dense_time(t, |s| {
            let q = s.quantities().unwrap();
            (q.energy(), l.work_done(&s.state().x))
        })
        .unwrap()
    } else {
        let q = sim.quantities().unwrap();
        (q.energy(), l.work_done(&sim.state().x))
    };
    // From rest: E₀ = W₀ = 0.
    (e - w).abs() / e
}

/// The cause: DOP853 at rtol 1e-4 steps over t = 0.1 s; there the dense
/// output's balance is > 1e-3 relative (measured 1.7e-2: the interpolation
/// error of `W_motor`, a quantity that grows as ~t⁷ from rest, relative to
/// its value inside the step), while at every step end up to there it
/// stays below the monitor's warning level 1e-4 (measured ≤ 6.8e-5, at
/// rtol 1e-4).
#[test]
fn the_dense_output_not_the_integration_breaks_the_balance_early_in_a_spin_up() {
    let mut sim = Simulation::new(spin_up(Method::Dop853, 1e-4, 1e-3));
    let mut ends = Vec::new();
    loop {
        let t0 = sim.state().t;
        let t1 = sim.step_toward(30.0).unwrap();
        if t1 > 0.01 {
            ends.push(balance(&mut sim, t1, false));
        }
        if t0 < 0.1 && t1 > 0.1 {
            let d = balance(&mut sim, 0.1, true);
            println!(
                "step {t0:.3}..{t1:.3}: dense balance at 0.1 s {d:.2e}, step end {:.2e}",
                ends.last().unwrap()
            );
            assert!(d > 1e-3, "{d:e}");
            break;
        }
    }
    for e in &ends {
        assert!(*e < gyroflex::simulation::DRIFT_WARNING, "{ends:?}");
    }
}

/// The spin-up at DOP853 rtol 1e-4 (the example's setting) runs through
/// `gyroflex simulate`'s loop without a warning; RK4 at 0.1 s (h|λ| =
/// 3.4 for the fastest mode, 34 1/s: beyond RK4's stability) still fails
/// on the energy balance (measured 1.6e-1 > 5e-2 at t = 0.1 s), and DOP853
/// at rtol 1e-2 still warns (measured 7.5e-4 > 1e-4 at t = 0.259 s, a step
/// end). Broken once (the
/// step-end check removed, so that nothing is checked inside steps) the
/// rtol-1e-2 warning is gone.
#[test]
fn the_monitor_on_step_ends_accepts_the_spin_up_and_still_catches_inaccurate_runs() {
    let w = run(spin_up(Method::Dop853, 1e-4, 1e-3)).unwrap();
    assert!(w.is_empty(), "{w:?}");
    let e = run(spin_up(Method::Rk4, 1e-4, 0.1)).unwrap_err();
    println!("rk4 0.1 s: {e}");
    assert!(
        e.contains("energy balance") && e.contains("exceeds 5e-2"),
        "{e}"
    );
    let w = run(spin_up(Method::Dop853, 1e-2, 1e-3)).unwrap();
    println!("dop853 1e-2: {w:?}");
    assert!(w.iter().any(|w| w.contains("energy balance")), "{w:?}");
}
