//! The root of a model file: its name, gravity, `[simulation]` and
//! `[solver]` settings (docs/model-format.md "Root", "`[simulation]`",
//! "`[solver]`"), and the names of bodies and devices, which must be unique
//! because they become FMI structured names.

use super::super::error::{check_finite, err, ModelError};
use super::super::schema::ModelFile;
use super::fields::{check_name, positive_finite};

/// The root fields: name, gravity, time span, solver settings and at least
/// one body.
pub(super) fn check_root(spec: &ModelFile) -> Result<(), ModelError> {
    // The model name is the FMU's modelIdentifier too: the same rule as
    // for the names of bodies and devices applies.
    check_name("name", &spec.name)?;
    check_finite("gravity", &spec.gravity)?;
    check_simulation(spec)?;
    check_solver(spec)?;
    if spec.bodies.is_empty() {
        return Err(err("body", "expected at least one body, found none"));
    }
    Ok(())
}

/// `[simulation]`: finite times, `t_end > t_start`, `dt_out > 0`.
fn check_simulation(spec: &ModelFile) -> Result<(), ModelError> {
    let sim = &spec.simulation;
    check_finite("simulation.t_start", &[sim.t_start])?;
    check_finite("simulation.t_end", &[sim.t_end])?;
    check_finite("simulation.dt_out", &[sim.dt_out])?;
    if sim.t_end <= sim.t_start {
        return Err(err(
            "simulation.t_end",
            format!(
                "expected a value > t_start = {}, found {}",
                sim.t_start, sim.t_end
            ),
        ));
    }
    if sim.dt_out <= 0.0 {
        return Err(err(
            "simulation.dt_out",
            format!("expected a value > 0, found {}", sim.dt_out),
        ));
    }
    Ok(())
}

/// `[solver]`: every step size and tolerance finite and `> 0`.
fn check_solver(spec: &ModelFile) -> Result<(), ModelError> {
    let sol = &spec.solver;
    for (name, v) in [
        ("step", sol.step),
        ("rtol", sol.rtol),
        ("atol", sol.atol),
        ("max_step", sol.max_step),
        ("min_step", sol.min_step),
    ] {
        if !positive_finite(v) {
            return Err(err(
                format!("solver.{name}"),
                format!("expected a finite value > 0, found {v}"),
            ));
        }
    }
    Ok(())
}

/// Names: valid and unique across bodies and devices (bodies first, in
/// file order, then devices).
pub(super) fn check_names(spec: &ModelFile) -> Result<(), ModelError> {
    let bodies = spec
        .bodies
        .iter()
        .enumerate()
        .map(|(i, b)| (format!("body[{i}].name"), b.name.as_str()));
    let devices = spec
        .vscmgs
        .iter()
        .enumerate()
        .map(|(i, d)| (format!("vscmg[{i}].name"), d.name.as_str()));
    let mut names: Vec<(&str, String)> = Vec::new();
    for (p, name) in bodies.chain(devices) {
        check_name(&p, name)?;
        if let Some((_, first)) = names.iter().find(|(n, _)| *n == name) {
            return Err(err(
                p,
                format!("expected a unique name, found \"{name}\" already used at {first}"),
            ));
        }
        names.push((name, p));
    }
    Ok(())
}
