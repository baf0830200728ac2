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
    /// Every row ends an integrator step, as an FMU stepping from one
    /// communication point to the next (`--rows steps`): the rows an FMU
    /// run reproduces bit for bit, whatever the method. Otherwise an
    /// adaptive method's rows inside a step come from its dense output.
    pub rows_end_steps: bool,
}

pub use super::progress::{Progress, RunSummary};

/// What a run reports besides the CSV: the drift monitor's warnings and
/// its progress after every row written.
pub struct Observer<'a> {
    pub warn: &'a mut dyn FnMut(String),
    /// Notes that are not warnings (a shortened RK4 step).
    pub note: &'a mut dyn FnMut(String),
    pub progress: &'a mut dyn FnMut(&Progress),
}

impl Observer<'_> {
    /// Calls `f` with an observer that ignores everything.
    pub fn silent<R>(f: impl FnOnce(&mut Observer) -> R) -> R {
        f(&mut Observer {
            warn: &mut |_| {},
            note: &mut |_| {},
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

/// [`run`] with every row ending a step, as the FMU steps from one
/// communication point to the next: the rows an FMU run with
/// `output_interval = dt_out` reproduces bit for bit, whatever the method.
pub fn run_stepped(model: Model, opts: &RunOptions) -> Result<String, String> {
    let mut out = Vec::new();
    Observer::silent(|obs| run_rows(model, opts, &mut out, obs, Rows::EndSteps))?;
    String::from_utf8(out).map_err(|e| e.to_string())
}

/// How the rows relate to the integrator's steps.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Rows {
    /// Every row ends a step (`Simulation::advance_to`), as in the FMU.
    EndSteps,
    /// The integrator takes its own steps; rows inside a step come from
    /// its dense output.
    Dense,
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

/// The solver flags of `gyroflex simulate` (docs/solvers.md §1), each
/// overriding the model file's `[solver]` field of the same name.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct SolverFlags {
    /// Integration method: rk4, dopri5 or dop853 (default: the model's
    /// solver.method).
    #[arg(long, value_parser = parse_method)]
    pub method: Option<Method>,
    /// RK4: the fixed step; DOPRI5, DOP853: the first trial step [s].
    #[arg(long)]
    pub step: Option<f64>,
    /// Relative tolerance of DOPRI5 and DOP853.
    #[arg(long)]
    pub rtol: Option<f64>,
    /// Absolute tolerance of DOPRI5 and DOP853.
    #[arg(long)]
    pub atol: Option<f64>,
}

/// A method's word (`rk4`, `dopri5`, `dop853`).
fn parse_method(word: &str) -> Result<Method, String> {
    Method::ALL
        .iter()
        .copied()
        .find(|m| m.name() == word)
        .ok_or_else(|| {
            let words: Vec<&str> = Method::ALL.iter().map(|m| m.name()).collect();
            format!("expected one of {}, found {word:?}", words.join(", "))
        })
}

impl SolverFlags {
    /// Overrides the model's solver settings with the flags given, each
    /// checked as the model file's field is (finite and > 0).
    pub fn apply(&self, model: &mut Model) -> Result<(), String> {
        let sol = &mut model.solver;
        if let Some(m) = self.method {
            sol.method = m;
        }
        for (flag, value, field) in [
            ("--step", self.step, &mut sol.step),
            ("--rtol", self.rtol, &mut sol.rtol),
            ("--atol", self.atol, &mut sol.atol),
        ] {
            if let Some(v) = value {
                if !(v.is_finite() && v > 0.0) {
                    return Err(format!("{flag}: expected a finite value > 0, found {v}"));
                }
                *field = v;
            }
        }
        Ok(())
    }
}

/// The CSV rows being written, with the drift monitor's warnings.
struct RowWriter<'a, 'o> {
    outputs: Vec<Var>,
    vals: Vec<f64>,
    line: String,
    written: u64,
    t0: f64,
    t_end: f64,
    out: &'a mut dyn Write,
    obs: &'a mut Observer<'o>,
}

fn io_error(e: std::io::Error) -> String {
    format!("cannot write the output: {e}")
}

impl RowWriter<'_, '_> {
    /// The header line.
    fn header(&mut self, table: &VariableTable) -> Result<(), String> {
        self.line = String::from("time");
        for (_, v) in table.outputs() {
            self.line.push(',');
            self.line.push_str(&v.name);
        }
        self.line.push('\n');
        self.out.write_all(self.line.as_bytes()).map_err(io_error)
    }

    /// Checks the drift monitor at the simulation's current state and
    /// writes its row.
    fn row(&mut self, sim: &mut Simulation) -> Result<(), SimError> {
        self.check(sim)?;
        self.dense_row(sim)
    }

    /// Checks the drift monitor at the simulation's current state, which
    /// must be one the integrator stepped to (a step's end), not one of its
    /// dense output (docs/solvers.md §3a).
    fn check(&mut self, sim: &mut Simulation) -> Result<(), SimError> {
        for d in sim.check_drift()?.into_iter().flatten() {
            (self.obs.warn)(format!(
                "at t = {}: {} = {:.2e} exceeds {DRIFT_WARNING:e}: the integration is inaccurate; {}",
                sim.state().t,
                d.what.name(),
                d.value,
                likely_cause(&sim.model, sim.state())
            ));
        }
        Ok(())
    }

    /// Writes the row of the simulation's current state (a step's end or
    /// its dense output) without checking the drift monitor.
    fn dense_row(&mut self, sim: &mut Simulation) -> Result<(), SimError> {
        let o = sim.evaluate()?;
        self.vals[0] = o.state().t;
        o.read_into(&self.outputs, &mut self.vals[1..]);
        self.line.clear();
        write_row(&mut self.line, &self.vals);
        self.written += 1;
        (self.obs.progress)(&Progress {
            t: self.vals[0],
            t_start: self.t0,
            t_end: self.t_end,
            rows: self.written,
        });
        Ok(())
    }

    /// Writes the row [`RowWriter::row`] made.
    fn flush_row(&mut self) -> Result<(), String> {
        self.out.write_all(self.line.as_bytes()).map_err(io_error)
    }
}

/// Runs a simulation, writing the CSV to `out` row by row; `obs.warn`
/// receives the drift monitor's warnings, `obs.note` the note of a
/// shortened RK4 step, `obs.progress` is called after every row. With
/// DOPRI5 and DOP853 the integrator takes its own steps and a row between
/// two steps comes from the dense output (docs/solvers.md §2), the inputs
/// being held over a step; a step never crosses the time of an input row.
/// With RK4, whose step is fixed anyway, every row ends a step, so that the
/// FMU reproduces the rows bit for bit (docs/fmu.md). On failure the rows
/// written stay, a last line `# incomplete: …` says why, and the error is
/// returned.
pub fn run_to(
    model: Model,
    opts: &RunOptions,
    out: &mut dyn Write,
    obs: &mut Observer,
) -> Result<RunSummary, String> {
    let rows = match model.solver.method.is_adaptive() && !opts.rows_end_steps {
        true => Rows::Dense,
        false => Rows::EndSteps,
    };
    run_rows(model, opts, out, obs, rows)
}

/// [`run_to`] with the rows made as `mode` says.
fn run_rows(
    model: Model,
    opts: &RunOptions,
    out: &mut dyn Write,
    obs: &mut Observer,
    mode: Rows,
) -> Result<RunSummary, String> {
    let (t0, t_end, dt) = checked_span(&model, opts)?;
    let table = VariableTable::new(&model);
    let cols = match &opts.inputs {
        Some(inputs) => inputs.input_vars(&table)?,
        None => Vec::new(),
    };
    let outputs: Vec<_> = table.outputs().map(|(_, v)| v.var).collect();
    let mut w = RowWriter {
        vals: vec![0.0; outputs.len() + 1],
        outputs,
        line: String::new(),
        written: 0,
        t0,
        t_end,
        out,
        obs,
    };
    w.header(&table)?;
    let mut sim = Simulation::try_new(model)?;
    let rows: &[(f64, Vec<f64>)] = opts.inputs.as_ref().map_or(&[], |i| &i.rows);
    let mut feed = InputFeed {
        cols: &cols,
        rows,
        next: 0,
    };
    let times = OutputTimes::new(t0, t_end, dt);
    let written = match mode {
        Rows::Dense => write_all_rows(&mut sim, &mut feed, times, dt, &mut w),
        Rows::EndSteps => write_rows_ending_steps(&mut sim, &mut feed, times, &mut w),
    };
    if let Err(e) = written {
        let msg = match e {
            RunError::Sim(e) => explained(&sim, &e),
            RunError::Io(m) => return Err(m),
        };
        let _ = writeln!(w.out, "# incomplete: {msg}");
        let _ = w.out.flush();
        return Err(msg);
    }
    if let Some((t, h)) = sim.rk4_shortened() {
        (w.obs.note)(format!(
            "the RK4 step was shortened to {h:e} s at t = {t} to end on an input row or the end time (solver.step = {} s)",
            sim.model.solver.step
        ));
    }
    w.out.flush().map_err(io_error)?;
    Ok(RunSummary {
        rows: w.written,
        t_start: t0,
        t_end,
        drift: sim.largest_drift(),
        evaluations: sim.derivative_evaluations(),
        steps: sim.step_counts().0,
        rejected: sim.step_counts().1,
    })
}

/// Why writing the rows stopped.
enum RunError {
    Sim(SimError),
    Io(String),
}

impl From<SimError> for RunError {
    fn from(e: SimError) -> Self {
        RunError::Sim(e)
    }
}

/// The input rows and the next one due.
struct InputFeed<'a> {
    cols: &'a [Var],
    rows: &'a [(f64, Vec<f64>)],
    next: usize,
}

impl InputFeed<'_> {
    /// Applies the rows due at the simulation's time (each row's values
    /// take effect at its time) and their impulses.
    fn apply_due(&mut self, sim: &mut Simulation) -> Result<(), SimError> {
        let t = sim.state().t;
        while self.next < self.rows.len() && self.rows[self.next].0 <= t + 1e-12 * t.abs().max(1.0)
        {
            for (c, &var) in self.cols.iter().enumerate() {
                sim.set_input(var, self.rows[self.next].1[c]);
            }
            self.next += 1;
        }
        sim.inputs_changed()
    }

    /// The time of the next row, if any.
    fn next_time(&self) -> Option<f64> {
        self.rows.get(self.next).map(|r| r.0)
    }

    /// Advances to `t_out` through the input rows due before it, each
    /// interval ending a step.
    fn advance_to(&mut self, sim: &mut Simulation, t_out: f64) -> Result<(), SimError> {
        loop {
            self.apply_due(sim)?;
            let t_next = match self.next_time() {
                Some(tr) if tr < t_out => tr,
                _ => t_out,
            };
            sim.advance_to(t_next)?;
            if t_next >= t_out {
                break;
            }
        }
        self.apply_due(sim)
    }
}

/// Every output time ends a step ([`Rows::EndSteps`]).
fn write_rows_ending_steps(
    sim: &mut Simulation,
    feed: &mut InputFeed,
    times: OutputTimes,
    w: &mut RowWriter,
) -> Result<(), RunError> {
    for t_out in times {
        feed.advance_to(sim, t_out)?;
        w.row(sim)?;
        w.flush_row().map_err(RunError::Io)?;
    }
    Ok(())
}

/// Steps the simulation through the output times: each step ends at the
/// latest on the next input row or the end; the rows inside a step come
/// from its dense output, a row at the step's end from the state.
fn write_all_rows(
    sim: &mut Simulation,
    feed: &mut InputFeed,
    times: OutputTimes,
    dt: f64,
    w: &mut RowWriter,
) -> Result<(), RunError> {
    let t_end = times.t_end;
    let near = 1e-9 * dt;
    let mut times = times.peekable();
    feed.apply_due(sim)?;
    while let Some(&t_out) = times.peek() {
        if t_out <= sim.state().t + near {
            w.row(sim)?;
            w.flush_row().map_err(RunError::Io)?;
            times.next();
            continue;
        }
        let t_stop = feed.next_time().filter(|&tr| tr < t_end).unwrap_or(t_end);
        let t_new = sim.step_toward(t_stop)?;
        // Rows inside the step: the drift monitor is checked once, at the
        // step's end (the integrator's own state, whose accuracy the
        // tolerances control), not on the dense output, whose interpolation
        // error relative to the energies of a start from rest is
        // meaningless (docs/solvers.md §3a).
        if times.peek().is_some_and(|&t_out| t_out < t_new - near) {
            w.check(sim)?;
        }
        while let Some(&t_out) = times.peek() {
            if t_out >= t_new - near {
                break;
            }
            sim.at_dense_time(t_out, |s| w.dense_row(s))??;
            w.flush_row().map_err(RunError::Io)?;
            times.next();
        }
        feed.apply_due(sim)?;
    }
    Ok(())
}

/// What `gyroflex simulate` reports besides the CSV: `quiet` silences the
/// progress and summary lines; `stats` names a JSON file for the run's
/// cost ([`stats_json`]).
#[derive(Debug, Clone, Copy, Default)]
pub struct Report<'a> {
    pub quiet: bool,
    pub stats: Option<&'a std::path::Path>,
}

/// The run's cost as one JSON object: `derivative_evaluations`, `steps`
/// (accepted), `rejected_steps`, `cpu_s` (the process's CPU time so far,
/// user + system, model loading included), `t_start`, `t_end`, and
/// `evaluations_per_simulated_s` (docs/solvers.md §8: the load-independent
/// cost; the CPU time depends on the machine's load).
pub fn stats_json(s: &RunSummary, cpu: std::time::Duration) -> String {
    let span = s.t_end - s.t_start;
    serde_json::json!({
        "derivative_evaluations": s.evaluations,
        "steps": s.steps,
        "rejected_steps": s.rejected,
        "cpu_s": cpu.as_secs_f64(),
        "t_start": s.t_start,
        "t_end": s.t_end,
        "evaluations_per_simulated_s": s.evaluations as f64 / span,
    })
    .to_string()
}

/// `gyroflex simulate` as the command line runs it: the CSV to `output`
/// (standard output without one); on stderr the progress line when stderr
/// is a terminal, then one summary line ([`super::progress`]: rows, span,
/// CPU, derivative evaluations and steps, drifts), neither with
/// `report.quiet`; the cost as JSON to `report.stats` when given. Warnings
/// and errors are printed either way; `file` names the model in them.
pub fn command(
    model: Model,
    file: &str,
    opts: &RunOptions,
    output: Option<&std::path::Path>,
    report: Report,
) -> Result<(), String> {
    let quiet = report.quiet;
    use super::progress::{cpu_time, summary_text, ProgressLine};
    use std::io::IsTerminal;
    let line =
        std::cell::RefCell::new(ProgressLine::new(!quiet && std::io::stderr().is_terminal()));
    let mut warn = |w: String| {
        line.borrow_mut().clear();
        eprintln!("warning: {file}: {w}");
    };
    let mut note = |w: String| {
        line.borrow_mut().clear();
        eprintln!("note: {file}: {w}");
    };
    let mut progress = |p: &Progress| line.borrow_mut().update(p);
    let mut obs = Observer {
        warn: &mut warn,
        note: &mut note,
        progress: &mut progress,
    };
    let (done, dest) = match output {
        Some(p) => {
            // The folder the user names is made if missing (`-o out/x.csv`).
            super::make_parent_dir(p)?;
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
    let cpu = cpu_time();
    if let Some(p) = report.stats {
        super::make_parent_dir(p)?;
        std::fs::write(p, stats_json(&summary, cpu) + "\n")
            .map_err(|e| format!("{}: cannot write: {e}", p.display()))?;
    }
    if !quiet {
        eprintln!("{}", summary_text(&dest, &summary, cpu));
    }
    Ok(())
}
