//! The likely cause of an integration failure (docs/reliability.md,
//! "Integration failures"): the fastest mode of the linearized dynamics at
//! the last good state against the step.

use crate::analysis::linearize::linearize;
use crate::model::{Method, Model};
use crate::system::State;

/// RK4's stability region reaches `h|λ| ≈ 2.8` (2.83 on the imaginary axis,
/// 2.79 on the negative real axis).
const RK4_STABILITY: f64 = 2.8;

/// Above this many states the diagnosis (a linearization and a dense
/// eigenvalue problem) is skipped: it would cost more than the run.
const MAX_DIAGNOSED_STATES: usize = 1500;

/// The largest `|λ|` of the linearized dynamics `A` at `state`.
pub fn fastest_rate(model: &Model, state: &State) -> Option<f64> {
    if state.x.len() > MAX_DIAGNOSED_STATES {
        return None;
    }
    let ss = linearize(model, state).ok()?;
    let n = ss.a.nrows();
    if n == 0 {
        return Some(0.0);
    }
    let a = faer::Mat::<f64>::from_fn(n, n, |i, j| ss.a[(i, j)]);
    let evd = a.eigen().ok()?;
    let s = evd.S().column_vector();
    let rate = (0..n).map(|i| s[i].re.hypot(s[i].im)).fold(0.0, f64::max);
    rate.is_finite().then_some(rate)
}

/// A sentence on the likely cause of a failure after the last good
/// `state`, with a suggested setting: the step against the fastest mode.
pub fn likely_cause(model: &Model, state: &State) -> String {
    let Some(rate) = fastest_rate(model, state) else {
        return "the state at the last good time could not be linearized to find the fastest mode"
            .into();
    };
    let sol = &model.solver;
    match sol.method {
        Method::Rk4 => {
            let hl = sol.step * rate;
            if hl > 0.5 * RK4_STABILITY {
                format!(
                    "likely cause: the RK4 step {} s is too long for the fastest mode, |λ| = {rate:.3e} 1/s (h|λ| = {hl:.2}; RK4 is stable up to about {RK4_STABILITY}): use solver.step ≤ {:.2e} s, or solver.method = \"dopri5\"",
                    sol.step,
                    1.0 / rate
                )
            } else {
                format!(
                    "the fastest mode, |λ| = {rate:.3e} 1/s, is resolved by the step (h|λ| = {hl:.2}): the motion itself leaves the model's valid range (a singular configuration, or non-physical parameters)"
                )
            }
        }
        Method::Dopri5 | Method::Dop853 => format!(
            "the fastest mode at the last good time has |λ| = {rate:.3e} 1/s: a stiff model needs steps near {:.2e} s; check solver.min_step, solver.rtol and the parameters",
            1.0 / rate
        ),
    }
}
