//! A model that builds may still fail at its first evaluation: a mass
//! matrix that is not positive definite at the initial configuration, or
//! finite but absurd values (`Omega0 = 1e300`, `I_Ws = 1e308`) whose
//! products overflow. [`validate_runnable`] evaluates the model once at its
//! initial state, as `gyroflex simulate` and the FMU do first, so that
//! `gyroflex check` refuses what `simulate` would refuse at `t_start`.
//!
//! This is not part of [`Model::from_spec`]: the FMU rebuilds the model
//! whenever a parameter changes, and one evaluation costs as much as a
//! step.

use super::{Model, ModelError};
use crate::simulation::Simulation;
use crate::variables::VariableTable;

/// Evaluates `model` (read from `file`, named in the error) at its initial
/// state with zero inputs: the formulation of `solver.formulation` must
/// support it, the evaluation (accelerations, motor torques, momenta and
/// energies) must succeed, the state derivative and every output variable
/// must be finite.
pub fn validate_runnable(model: &Model, file: &str) -> Result<(), ModelError> {
    initial_evaluation(model).map_err(|e| e.in_file(file))
}

fn initial_evaluation(model: &Model) -> Result<(), ModelError> {
    if let Err(e) = crate::simulation::formulation_for(model) {
        return Err(ModelError::new(
            "solver.formulation",
            format!("expected a formulation that runs this model (\"global\" or \"auto\"), found \"recursive\": {e}"),
        ));
    }
    let t0 = model.simulation.t_start;
    let refused = |what: String| {
        ModelError::new(
            "",
            format!("expected a model that can be evaluated at its initial state, found {what}"),
        )
    };
    let mut sim = Simulation::try_new(model.clone()).map_err(refused)?;
    let x = sim.state().x.clone();
    let mut dx = vec![0.0; x.len()];
    sim.derivative(&x, &mut dx)
        .map_err(|e| refused(format!("an evaluation error at t = {t0}: {e}")))?;
    if let Some(k) = dx.iter().position(|v| !v.is_finite()) {
        return Err(refused(format!(
            "a state derivative that is not finite at t = {t0} (entry {k} = {}): values too large for floating-point arithmetic",
            dx[k]
        )));
    }
    let table = VariableTable::new(model);
    let out = sim
        .evaluate()
        .map_err(|e| refused(format!("an evaluation error {e}")))?;
    for (_, v) in table.outputs() {
        let value = out.read(v.var);
        if !value.is_finite() {
            return Err(refused(format!(
                "the output {} = {value} at t = {t0}: values too large for floating-point arithmetic",
                v.name
            )));
        }
    }
    Ok(())
}
