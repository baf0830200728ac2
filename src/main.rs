//! `gyroflex`: check and simulate multibody models with VSCMGs, and package
//! them as FMI 2.0 co-simulation FMUs.

use clap::{Parser, Subcommand};
use gyroflex::cli::{
    build, check, invariants, linearize, load_model, load_runnable_model, matrices, modes, plot,
    simulate, ssp, variables,
};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "gyroflex",
    version,
    about = "Flexible multibody systems with VSCMGs as FMI 2.0 co-simulation FMUs"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// The arguments of `gyroflex simulate`.
#[derive(clap::Args)]
struct SimulateArgs {
    model: Option<PathBuf>,
    /// End time [s] (default: the model's simulation.t_end).
    #[arg(long)]
    t_end: Option<f64>,
    /// Output interval [s] (default: the model's simulation.dt_out).
    #[arg(long)]
    dt_out: Option<f64>,
    /// CSV of inputs: `time` then input names, held between rows.
    #[arg(long)]
    input: Option<PathBuf>,
    /// Output CSV (default: standard output).
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// No progress line and no summary line on stderr (warnings and
    /// errors still appear).
    #[arg(short, long)]
    quiet: bool,
    /// `steps`: every row ends an integrator step, as an FMU stepping
    /// at the output interval (its rows reproduced bit for bit);
    /// `dense` (default): an adaptive method's rows inside a step come
    /// from its dense output (RK4 rows always end steps).
    #[arg(long, value_parser = ["dense", "steps"], default_value = "dense")]
    rows: String,
    /// Write the run's cost as JSON to this file: derivative evaluations,
    /// accepted and rejected steps, CPU time, simulated span (also with
    /// --quiet; docs/solvers.md §8).
    #[arg(long, value_name = "FILE")]
    stats: Option<PathBuf>,
    #[command(flatten)]
    solver: simulate::SolverFlags,
}

#[derive(Subcommand)]
enum Command {
    /// Validate a model and print a summary (built-in example without MODEL).
    Check { model: Option<PathBuf> },
    /// Simulate a model and write the outputs as CSV.
    Simulate(SimulateArgs),
    /// Package a model as an FMI 2.0 co-simulation FMU (built-in example
    /// without MODEL).
    Build {
        model: Option<PathBuf>,
        /// The FMU to write (default: <model name>.fmu).
        #[arg(short, long)]
        output: Option<PathBuf>,
        /// The libgyroflex_fmu.so to bundle (default: the one next to this
        /// executable, built with cargo if absent).
        #[arg(long)]
        library: Option<PathBuf>,
    },
    /// Package a model's FMU and a controller FMU as an SSP 1.0 closed loop
    /// (.ssp: SystemStructure.ssd, resources/plant.fmu,
    /// resources/controller.fmu; docs/control.md).
    Ssp {
        model: Option<PathBuf>,
        /// The controller FMU (e.g. `python -m gyroflex.controller_fmu build`).
        #[arg(long)]
        controller: PathBuf,
        /// The .ssp to write.
        #[arg(short, long)]
        output: PathBuf,
        /// `auto` (controller inputs from the plant outputs of the same
        /// names, controller outputs to the plant inputs of the same names)
        /// or a file of `element.variable -> element.variable` lines.
        #[arg(long, default_value = "auto")]
        connect: String,
        /// The DefaultExperiment's stop time [s] (default: the model's
        /// simulation.t_end).
        #[arg(long)]
        stop_time: Option<f64>,
        /// A parameter value the package carries, `element.variable=value`
        /// (e.g. `plant.cmg1.gamma0=1.62`, `controller.omega_n=0.3`);
        /// repeatable.
        #[arg(long = "parameter", value_name = "ELEMENT.VARIABLE=VALUE")]
        parameters: Vec<String>,
        /// The libgyroflex_fmu.so to bundle (as for `build`).
        #[arg(long)]
        library: Option<PathBuf>,
    },
    /// Write the labelled global matrices M, G, D, K, B_1, B_2, B_3, Q_nl,
    /// Q_ext at the initial (or a given) state as .json, .npz or .mat.
    Matrices {
        model: Option<PathBuf>,
        /// State as JSON: {"t": .., "x": [..]} or {"<state variable>": value, ..}.
        #[arg(long)]
        state: Option<PathBuf>,
        /// Output file; the format follows the extension (.json, .npz, .mat).
        #[arg(short, long)]
        output: PathBuf,
    },
    /// Linear state-space model A, B, C, D (inputs and outputs those of the
    /// FMU, quaternions as rotation vectors) about the initial or a given
    /// state, as .json, .npz or .mat.
    Linearize {
        model: Option<PathBuf>,
        /// State as JSON (as for `matrices`).
        #[arg(long)]
        state: Option<PathBuf>,
        /// Operating inputs as JSON: {"<input name>": value, ..} (default:
        /// zero torques and loads, commands holding the state's rates).
        #[arg(long)]
        inputs: Option<PathBuf>,
        /// Output file; the format follows the extension (.json, .npz, .mat).
        #[arg(short, long)]
        output: PathBuf,
    },
    /// Write the modal invariants (SID form) of a beam or nodal body as a
    /// JSON file for `flex.sid_file`.
    Invariants {
        model: PathBuf,
        /// The flexible body.
        #[arg(long)]
        body: String,
        /// The JSON file to write.
        #[arg(short, long)]
        output: PathBuf,
        /// The layout of the geometric stiffness: gyroflex's 12 load cases
        /// (`translation`, `linear`) or SID's `Ct1`, `Cr1`, `Oe1`
        /// (docs/model-format.md "Geometric stiffness per unit load").
        #[arg(long, value_parser = ["gyroflex", "sid"], default_value = "gyroflex")]
        layout: String,
    },
    /// Plot time histories of a result CSV: stacked panels by quantity and
    /// unit, SVG or PNG.
    Plot {
        /// The result CSV (`time` first, as `simulate` and fmpy write it).
        result: PathBuf,
        /// Glob patterns of the columns (`*.gamma`, `bus.omega[*]`; default:
        /// every `*.gamma`, `*.Omega` and `*.omega[*]`).
        patterns: Vec<String>,
        /// The model of the result, for the units of the axes.
        #[arg(long)]
        model: Option<PathBuf>,
        /// The plot to write: `.svg` or `.png`.
        #[arg(short, long)]
        output: PathBuf,
    },
    /// Every variable of the model's FMU: name, causality, variability,
    /// unit, start value and description, as in modelDescription.xml.
    Variables {
        model: Option<PathBuf>,
        /// JSON instead of a text table.
        #[arg(long)]
        json: bool,
    },
    /// Gyroelastic modes (gimbals locked, wheels at constant speed), or a
    /// sweep of wheel speeds.
    Modes {
        model: Option<PathBuf>,
        /// State as JSON (as for `matrices`).
        #[arg(long)]
        state: Option<PathBuf>,
        /// Wheel-speed sweep: <dev>.Omega=START:STOP:N or *.Omega=..., units rad/s or rpm.
        #[arg(long)]
        sweep: Option<String>,
        /// Number of frequencies in the sweep table (and the lowest tracked
        /// modes drawn).
        #[arg(long, default_value_t = 6)]
        count: usize,
        /// Output files, by extension: .json or .csv (every eigenvalue and
        /// labelled shape), .svg or .png (with --sweep: the Campbell
        /// diagram). Repeat -o for several.
        #[arg(short, long)]
        output: Vec<PathBuf>,
        /// Logarithmic frequency axis in the Campbell diagram.
        #[arg(long)]
        log: bool,
    },
}

/// The model file's name for messages (the built-in example's without one).
fn file_label(model: Option<&std::path::Path>) -> String {
    model.map_or_else(
        || gyroflex::examples::BUILTIN_NAME.to_string(),
        |p| p.display().to_string(),
    )
}

/// `gyroflex simulate`.
fn simulate_command(a: SimulateArgs) -> Result<(), String> {
    let mut m = load_runnable_model(a.model.as_deref())?;
    a.solver.apply(&mut m)?;
    let inputs = match a.input {
        Some(p) => Some(gyroflex::csv::read_inputs(&p)?),
        None => None,
    };
    let opts = simulate::RunOptions {
        t_end: a.t_end,
        dt_out: a.dt_out,
        inputs,
        rows_end_steps: a.rows == "steps",
    };
    let file = file_label(a.model.as_deref());
    let report = simulate::Report {
        quiet: a.quiet,
        stats: a.stats.as_deref(),
    };
    simulate::command(m, &file, &opts, a.output.as_deref(), report)
}

fn run(cli: Cli) -> Result<(), String> {
    match cli.command {
        Command::Check { model } => {
            let m = load_runnable_model(model.as_deref())?;
            emit(&check::summary(&m));
            Ok(())
        }
        Command::Simulate(args) => simulate_command(args),
        Command::Build {
            model,
            output,
            library,
        } => {
            let m = load_model(model.as_deref()).map_err(|e| e.to_string())?;
            let file = file_label(model.as_deref());
            eprintln!(
                "{}",
                build::run(&m, &file, output.as_deref(), library.as_deref())?
            );
            Ok(())
        }
        Command::Ssp {
            model,
            controller,
            output,
            connect,
            stop_time,
            parameters,
            library,
        } => {
            let m = load_model(model.as_deref()).map_err(|e| e.to_string())?;
            let file = file_label(model.as_deref());
            let args = ssp::SspArgs {
                controller: &controller,
                out: &output,
                connect: Some(connect.as_str()),
                stop_time,
                parameters: &parameters,
                library: library.as_deref(),
            };
            eprintln!("{}", ssp::run(&m, &file, &args)?);
            Ok(())
        }
        Command::Matrices {
            model,
            state,
            output,
        } => {
            let m = load_model(model.as_deref()).map_err(|e| e.to_string())?;
            eprintln!("{}", matrices::run(&m, state.as_deref(), &output)?);
            Ok(())
        }
        Command::Linearize {
            model,
            state,
            inputs,
            output,
        } => {
            let m = load_model(model.as_deref()).map_err(|e| e.to_string())?;
            eprintln!(
                "{}",
                linearize::run(&m, state.as_deref(), inputs.as_deref(), &output)?
            );
            Ok(())
        }
        Command::Invariants {
            model,
            body,
            output,
            layout,
        } => {
            let layout = if layout == "sid" {
                gyroflex::model::schema::StiffnessLayout::Sid
            } else {
                gyroflex::model::schema::StiffnessLayout::Gyroflex
            };
            eprintln!("{}", invariants::run_in(&model, &body, &output, layout)?);
            Ok(())
        }
        Command::Plot {
            result,
            patterns,
            model,
            output,
        } => {
            eprintln!(
                "{}",
                plot::command(&result, &patterns, model.as_deref(), &output)?
            );
            Ok(())
        }
        Command::Variables { model, json } => {
            let m = load_model(model.as_deref()).map_err(|e| e.to_string())?;
            emit(&variables::run(&m, json));
            Ok(())
        }
        Command::Modes {
            model,
            state,
            sweep,
            count,
            output,
            log,
        } => {
            let m = load_model(model.as_deref()).map_err(|e| e.to_string())?;
            emit(&modes::run(
                &m,
                state.as_deref(),
                sweep.as_deref(),
                count,
                &output,
                log,
            )?);
            Ok(())
        }
    }
}

/// Writes a command's text to stdout; a reader that went away (`| head`)
/// ends the output quietly instead of a panic (`print!` panics on EPIPE).
fn emit(text: &str) {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    let _ = out.write_all(text.as_bytes()).and_then(|()| out.flush());
}

fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
