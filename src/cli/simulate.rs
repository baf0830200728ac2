//! `gyroflex simulate`: integrate a model and write the outputs as CSV.

use crate::csv::{write_row, InputTable};
use crate::model::Model;
use crate::simulation::Simulation;
use crate::variables::VariableTable;

/// Options of one run.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    pub t_end: Option<f64>,
    pub dt_out: Option<f64>,
    pub inputs: Option<InputTable>,
}

/// Output times `t0 + k·dt` up to and including `t_end` (a last sliver
/// shorter than 1e-9·dt is merged).
pub fn output_times(t0: f64, t_end: f64, dt: f64) -> Vec<f64> {
    let mut ts = Vec::new();
    let mut k = 0u64;
    loop {
        let t = t0 + k as f64 * dt;
        if t >= t_end - 1e-9 * dt {
            ts.push(t_end);
            break;
        }
        ts.push(t);
        k += 1;
    }
    ts
}

/// Runs a simulation and returns the CSV text.
pub fn run(model: Model, opts: &RunOptions) -> Result<String, String> {
    let table = VariableTable::new(&model);
    let t0 = model.simulation.t_start;
    let t_end = opts.t_end.unwrap_or(model.simulation.t_end);
    let dt = opts.dt_out.unwrap_or(model.simulation.dt_out);
    if t_end.is_nan() || t_end <= t0 {
        return Err(format!(
            "--t-end: expected a time > t_start = {t0}, found {t_end}"
        ));
    }
    if dt.is_nan() || dt <= 0.0 {
        return Err(format!("--dt-out: expected a step > 0, found {dt}"));
    }
    // Map input columns to variables.
    let mut cols = Vec::new();
    if let Some(inp) = &opts.inputs {
        for name in &inp.names {
            let idx = table
                .inputs()
                .find(|(_, v)| &v.name == name)
                .map(|(i, _)| i)
                .ok_or_else(|| {
                    let known: Vec<&str> = table.inputs().map(|(_, v)| v.name.as_str()).collect();
                    format!(
                        "input column \"{name}\": expected one of the model's inputs [{}]",
                        known.join(", ")
                    )
                })?;
            cols.push(table.variables[idx].var);
        }
    }
    let outputs: Vec<_> = table.outputs().map(|(_, v)| v.var).collect();
    let mut text = String::from("time");
    for (_, v) in table.outputs() {
        text.push(',');
        text.push_str(&v.name);
    }
    text.push('\n');

    let mut sim = Simulation::try_new(model)?;
    let rows: &[(f64, Vec<f64>)] = opts.inputs.as_ref().map_or(&[], |i| &i.rows);
    let mut next_row = 0;
    let apply_due = |sim: &mut Simulation, next_row: &mut usize| -> Result<(), String> {
        let t = sim.state().t;
        while *next_row < rows.len() && rows[*next_row].0 <= t + 1e-12 * t.abs().max(1.0) {
            for (c, &var) in cols.iter().enumerate() {
                sim.set_input(var, rows[*next_row].1[c]);
            }
            *next_row += 1;
        }
        Ok(())
    };
    let mut vals = vec![0.0; outputs.len() + 1];
    for &t_out in &output_times(t0, t_end, dt) {
        // Advance through input changes up to this output time.
        loop {
            apply_due(&mut sim, &mut next_row)?;
            let t_next = match rows.get(next_row) {
                Some((tr, _)) if *tr < t_out => *tr,
                _ => t_out,
            };
            sim.advance_to(t_next).map_err(|e| e.to_string())?;
            if t_next >= t_out {
                break;
            }
        }
        apply_due(&mut sim, &mut next_row)?;
        let out = sim.evaluate().map_err(|e| e.to_string())?;
        vals[0] = out.state().t;
        for (k, &var) in outputs.iter().enumerate() {
            vals[k + 1] = out.read(var);
        }
        write_row(&mut text, &vals);
    }
    Ok(text)
}
