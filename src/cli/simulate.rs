//! `gyroflex simulate`: integrate a model and stream the outputs as CSV
//! (docs/user-guide.md): one row per output time, written as it is
//! computed, so memory does not grow with the run; on failure the rows
//! before it stay, followed by a `# incomplete: …` line.

use crate::csv::{write_row, InputTable};
use crate::integrate::MAX_STEPS_PER_CALL;
use crate::model::{Method, Model};
use crate::simulation::{likely_cause, SimError, Simulation, DRIFT_WARNING};
use crate::variables::{Var, VariableTable};
use std::io::Write;

/// Options of one run.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    pub t_end: Option<f64>,
    pub dt_out: Option<f64>,
    pub inputs: Option<InputTable>,
}

pub use super::progress::{Progress, RunSummary};

/// What a run reports besides the CSV: the drift monitor's warnings and
/// its progress after every row written.
pub struct Observer<'a> {
    pub warn: &'a mut dyn FnMut(String),
    pub progress: &'a mut dyn FnMut(&Progress),
}

impl Observer<'_> {
    /// Calls `f` with an observer that ignores everything.
    pub fn silent<R>(f: impl FnOnce(&mut Observer) -> R) -> R {
        f(&mut Observer {
            warn: &mut |_| {},
            progress: &mut |_| {},
        })
    }
}

/// Output times `t0 + k·dt` up to and including `t_end` (a last sliver
/// shorter than 1e-9·dt is merged).
pub fn output_times(t0: f64, t_end: f64, dt: f64) -> Vec<f64> {
    OutputTimes::new(t0, t_end, dt).collect()
}

/// The output times of [`output_times`], one at a time.
#[derive(Debug, Clone)]
struct OutputTimes {
    t0: f64,
    t_end: f64,
    dt: f64,
    k: u64,
    done: bool,
}

impl OutputTimes {
    fn new(t0: f64, t_end: f64, dt: f64) -> Self {
        OutputTimes {
            t0,
            t_end,
            dt,
            k: 0,
            done: false,
        }
    }
}

impl Iterator for OutputTimes {
    type Item = f64;
    fn next(&mut self) -> Option<f64> {
        if self.done {
            return None;
        }
        let t = self.t0 + self.k as f64 * self.dt;
        self.k += 1;
        if t >= self.t_end - 1e-9 * self.dt {
            self.done = true;
            return Some(self.t_end);
        }
        Some(t)
    }
}

/// Runs a simulation and returns the CSV text (for tests and small runs;
/// [`run_to`] streams).
pub fn run(model: Model, opts: &RunOptions) -> Result<String, String> {
    let mut out = Vec::new();
    Observer::silent(|obs| run_to(model, opts, &mut out, obs))?;
    String::from_utf8(out).map_err(|e| e.to_string())
}

/// The span, output step and step count of a run, checked against the
/// limits (docs/model-format.md, "Limits").
fn checked_span(model: &Model, opts: &RunOptions) -> Result<(f64, f64, f64), String> {
    let t0 = model.simulation.t_start;
    let t_end = opts.t_end.unwrap_or(model.simulation.t_end);
    let dt = opts.dt_out.unwrap_or(model.simulation.dt_out);
    if !(t_end.is_finite() && t_end > t0) {
        return Err(format!(
            "--t-end: expected a finite time > t_start = {t0}, found {t_end}"
        ));
    }
    if !(dt.is_finite() && dt > 0.0) {
        return Err(format!("--dt-out: expected a step > 0, found {dt}"));
    }
    let limit = MAX_STEPS_PER_CALL as f64;
    if (t_end - t0) / dt > limit {
        return Err(format!(
            "--dt-out: expected a step ≥ {:e} (at most {limit:e} output rows), found {dt}",
            (t_end - t0) / limit
        ));
    }
    let steps = (t_end - t0) / model.solver.step;
    if model.solver.method == Method::Rk4 && steps > limit {
        return Err(format!(
            "solver.step: expected a step ≥ {:e} s (at most {limit:e} RK4 steps over {} s), found {:e}",
            (t_end - t0) / limit,
            t_end - t0,
            model.solver.step
        ));
    }
    Ok((t0, t_end, dt))
}

/// A failure's message with its likely cause (the step against the fastest
/// mode at the last good state).
fn explained(sim: &Simulation, e: &SimError) -> String {
    if e.is_integration_failure() {
        format!("{e}; {}", likely_cause(&sim.model, sim.state()))
    } else {
        e.to_string()
    }
}

/// Runs a simulation, writing the CSV to `out` row by row; `obs.warn`
/// receives the drift monitor's warnings, `obs.progress` is called after
/// every row. On failure the rows written stay, a last line
/// `# incomplete: …` says why, and the error is returned.
pub fn run_to(
    model: Model,
    opts: &RunOptions,
    out: &mut dyn Write,
    obs: &mut Observer,
) -> Result<RunSummary, String> {
    let (t0, t_end, dt) = checked_span(&model, opts)?;
    let table = VariableTable::new(&model);
    let cols = match &opts.inputs {
        Some(inputs) => inputs.input_vars(&table)?,
        None => Vec::new(),
    };
    let outputs: Vec<_> = table.outputs().map(|(_, v)| v.var).collect();
    let io = |e: std::io::Error| format!("cannot write the output: {e}");
    let mut line = String::from("time");
    for (_, v) in table.outputs() {
        line.push(',');
        line.push_str(&v.name);
    }
    line.push('\n');
    out.write_all(line.as_bytes()).map_err(io)?;
    let mut sim = Simulation::try_new(model)?;
    let rows: &[(f64, Vec<f64>)] = opts.inputs.as_ref().map_or(&[], |i| &i.rows);
    let mut next_row = 0;
    let mut vals = vec![0.0; outputs.len() + 1];
    let mut written = 0u64;
    for t_out in OutputTimes::new(t0, t_end, dt) {
        let step = advance_with_inputs(&mut sim, &cols, rows, &mut next_row, t_out)
            .and_then(|()| {
                for d in sim.check_drift()?.into_iter().flatten() {
                    (obs.warn)(format!(
                        "at t = {}: {} = {:.2e} exceeds {DRIFT_WARNING:e}: the integration is inaccurate; {}",
                        sim.state().t,
                        d.what.name(),
                        d.value,
                        likely_cause(&sim.model, sim.state())
                    ));
                }
                Ok(())
            });
        if let Err(e) = step {
            let msg = explained(&sim, &e);
            let _ = writeln!(out, "# incomplete: {msg}");
            let _ = out.flush();
            return Err(msg);
        }
        let o = sim.evaluate().map_err(|e| e.to_string())?;
        vals[0] = o.state().t;
        for (k, &var) in outputs.iter().enumerate() {
            vals[k + 1] = o.read(var);
        }
        line.clear();
        write_row(&mut line, &vals);
        out.write_all(line.as_bytes()).map_err(io)?;
        written += 1;
        (obs.progress)(&Progress {
            t: vals[0],
            t_start: t0,
            t_end,
            rows: written,
        });
    }
    out.flush().map_err(io)?;
    Ok(RunSummary {
        rows: written,
        t_start: t0,
        t_end,
        drift: sim.largest_drift(),
    })
}

/// Advances to `t_out` through the input rows due before it (each row's
/// values take effect at its time).
fn advance_with_inputs(
    sim: &mut Simulation,
    cols: &[Var],
    rows: &[(f64, Vec<f64>)],
    next_row: &mut usize,
    t_out: f64,
) -> Result<(), SimError> {
    let apply_due = |sim: &mut Simulation, next_row: &mut usize| {
        let t = sim.state().t;
        while *next_row < rows.len() && rows[*next_row].0 <= t + 1e-12 * t.abs().max(1.0) {
            for (c, &var) in cols.iter().enumerate() {
                sim.set_input(var, rows[*next_row].1[c]);
            }
            *next_row += 1;
        }
    };
    loop {
        apply_due(sim, next_row);
        let t_next = match rows.get(*next_row) {
            Some((tr, _)) if *tr < t_out => *tr,
            _ => t_out,
        };
        sim.advance_to(t_next)?;
        if t_next >= t_out {
            break;
        }
    }
    apply_due(sim, next_row);
    sim.inputs_changed()
}

/// `gyroflex simulate` as the command line runs it: the CSV to `output`
/// (standard output without one); on stderr the progress line when stderr
/// is a terminal, then one summary line ([`super::progress`]), neither
/// with `quiet`. Warnings and errors are printed either way; `file` names
/// the model in them.
pub fn command(
    model: Model,
    file: &str,
    opts: &RunOptions,
    output: Option<&std::path::Path>,
    quiet: bool,
) -> Result<(), String> {
    use super::progress::{cpu_time, summary_text, ProgressLine};
    use std::io::IsTerminal;
    let line =
        std::cell::RefCell::new(ProgressLine::new(!quiet && std::io::stderr().is_terminal()));
    let mut warn = |w: String| {
        line.borrow_mut().clear();
        eprintln!("warning: {file}: {w}");
    };
    let mut progress = |p: &Progress| line.borrow_mut().update(p);
    let mut obs = Observer {
        warn: &mut warn,
        progress: &mut progress,
    };
    let (done, dest) = match output {
        Some(p) => {
            // The folder the user names is made if missing (`-o out/x.csv`).
            if let Some(dir) = p.parent().filter(|d| !d.as_os_str().is_empty()) {
                std::fs::create_dir_all(dir)
                    .map_err(|e| format!("{}: cannot make the folder: {e}", dir.display()))?;
            }
            let f = std::fs::File::create(p)
                .map_err(|e| format!("{}: cannot write: {e}", p.display()))?;
            let mut w = std::io::BufWriter::new(f);
            (
                run_to(model, opts, &mut w, &mut obs),
                p.display().to_string(),
            )
        }
        None => {
            let stdout = std::io::stdout();
            let mut w = std::io::BufWriter::new(stdout.lock());
            (
                run_to(model, opts, &mut w, &mut obs),
                "standard output".into(),
            )
        }
    };
    line.borrow_mut().clear();
    let summary = done.map_err(|e| format!("{file}: {e}"))?;
    if !quiet {
        eprintln!("{}", summary_text(&dest, &summary, cpu_time()));
    }
    Ok(())
}
