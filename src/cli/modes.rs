//! `gyroflex modes`: gyroelastic modes at one state, or a sweep of wheel
//! speeds with a table of the lowest frequencies and an optional SVG plot
//! (docs/analysis.md §2).

use super::{campbell, modes_files};
use crate::analysis::modes::{modal_analysis, ModalAnalysis};
use crate::analysis::state_index;
use crate::analysis::tracking::track_modes;
use crate::model::Model;
use std::fmt::Write as _;
use std::path::Path;

/// A wheel-speed sweep: `NAME=START:STOP:N` with `NAME` `<dev>.Omega` or
/// `*.Omega` (every wheel), the limits in rad/s or with a unit suffix
/// (`rpm`, `rad/s`) on either, `N ≥ 2` equally spaced steps.
#[derive(Debug, Clone, PartialEq)]
pub struct Sweep {
    pub name: String,
    /// State indices of the wheel speeds set at each step.
    pub indices: Vec<usize>,
    /// Speeds in the display unit, and that unit.
    pub values: Vec<f64>,
    pub unit: &'static str,
    /// Multiplier from the display unit to rad/s.
    pub to_rad_s: f64,
}

fn number_with_unit(s: &str) -> Result<(f64, Option<&'static str>), String> {
    let s = s.trim();
    let (num, unit) = if let Some(v) = s.strip_suffix("rpm") {
        (v, Some("rpm"))
    } else if let Some(v) = s.strip_suffix("rad/s") {
        (v, Some("rad/s"))
    } else {
        (s, None)
    };
    let v: f64 = num
        .trim()
        .parse()
        .map_err(|_| format!("--sweep: \"{s}\" is not a number (units: rpm, rad/s)"))?;
    Ok((v, unit))
}

/// Parses a `--sweep` argument against the model.
pub fn parse_sweep(model: &Model, spec: &str) -> Result<Sweep, String> {
    let (name, range) = spec
        .split_once('=')
        .ok_or_else(|| format!("--sweep: expected NAME=START:STOP:N, got \"{spec}\""))?;
    let parts: Vec<&str> = range.split(':').collect();
    if parts.len() != 3 {
        return Err(format!("--sweep: expected START:STOP:N, got \"{range}\""));
    }
    let (a, ua) = number_with_unit(parts[0])?;
    let (b, ub) = number_with_unit(parts[1])?;
    let unit = match (ua, ub) {
        (Some(x), Some(y)) if x != y => {
            return Err(format!("--sweep: mixed units {x} and {y}"));
        }
        (Some(x), _) | (_, Some(x)) => x,
        (None, None) => "rad/s",
    };
    let n: usize = parts[2]
        .trim()
        .parse()
        .ok()
        .filter(|&n| n >= 2)
        .ok_or_else(|| format!("--sweep: N must be an integer ≥ 2, got \"{}\"", parts[2]))?;
    let indices: Vec<usize> = if name == "*.Omega" {
        model
            .devices
            .iter()
            .filter_map(|d| state_index(model, &format!("{}.Omega", d.name)))
            .collect()
    } else if name.ends_with(".Omega") {
        state_index(model, name).into_iter().collect()
    } else {
        Vec::new()
    };
    if indices.is_empty() {
        return Err(format!(
            "--sweep: \"{name}\" is not a wheel speed of the model (use <device>.Omega or *.Omega)"
        ));
    }
    let values = (0..n)
        .map(|i| a + (b - a) * i as f64 / (n - 1) as f64)
        .collect();
    let to_rad_s = if unit == "rpm" {
        std::f64::consts::PI / 30.0
    } else {
        1.0
    };
    Ok(Sweep {
        name: name.to_string(),
        indices,
        values,
        unit,
        to_rad_s,
    })
}

/// The text report of one analysis.
pub fn report(a: &ModalAnalysis) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{} oscillatory modes; {} zero-frequency (rigid-body) eigenvalues skipped{}",
        a.modes.len(),
        a.zero_frequency,
        if a.aperiodic.is_empty() {
            String::new()
        } else {
            format!("; aperiodic eigenvalues [1/s]: {:?}", a.aperiodic)
        }
    );
    let _ = writeln!(
        s,
        "{:>4} {:>22} {:>11}  dominant coordinates (kinetic-energy share)",
        "mode", "frequency [Hz]", "damping"
    );
    for (i, m) in a.modes.iter().enumerate() {
        let dom: Vec<String> = m
            .dominant
            .iter()
            .map(|(n, w)| format!("{n} {:.0}%", 100.0 * w))
            .collect();
        let _ = writeln!(
            s,
            "{:>4} {:>22} {:>11.3e}  {}",
            i + 1,
            format!("{:.12e}", m.frequency_hz),
            m.damping_ratio,
            dom.join(", ")
        );
    }
    s
}

/// Runs the sweep: per step, the analysis with the swept wheels at that speed.
pub fn run_sweep(model: &Model, x: &[f64], sweep: &Sweep) -> Result<Vec<ModalAnalysis>, String> {
    sweep
        .values
        .iter()
        .map(|&v| {
            let mut y = x.to_vec();
            for &i in &sweep.indices {
                y[i] = v * sweep.to_rad_s;
            }
            modal_analysis(model, &y)
        })
        .collect()
}

/// The sweep table: speed, then the lowest `count` frequencies [Hz].
pub fn sweep_table(sweep: &Sweep, results: &[ModalAnalysis], count: usize) -> String {
    let mut s = String::new();
    let head = format!("{} [{}]", sweep.name, sweep.unit);
    let _ = write!(s, "{head:>20}");
    for k in 1..=count {
        let _ = write!(s, " {:>19}", format!("f{k} [Hz]"));
    }
    s.push('\n');
    for (v, a) in sweep.values.iter().zip(results) {
        let _ = write!(s, "{v:>20.6}");
        for k in 0..count {
            match a.modes.get(k) {
                Some(m) => {
                    let _ = write!(s, " {:>19}", format!("{:.12e}", m.frequency_hz));
                }
                None => {
                    let _ = write!(s, " {:>19}", "-");
                }
            }
        }
        s.push('\n');
    }
    s
}

/// What `-o FILE` writes, by the file's extension.
enum OutputKind {
    Json,
    Csv,
    Plot,
}

fn output_kind(p: &Path) -> Result<OutputKind, String> {
    match p.extension().and_then(|x| x.to_str()) {
        Some("json") => Ok(OutputKind::Json),
        Some("csv") => Ok(OutputKind::Csv),
        Some("svg") | Some("png") => Ok(OutputKind::Plot),
        _ => Err(format!(
            "{}: expected .json or .csv (the eigenvalues and shapes) or, with --sweep, .svg or .png (the Campbell diagram)",
            p.display()
        )),
    }
}

fn write_file(p: &Path, text: &str) -> Result<(), String> {
    std::fs::write(p, text).map_err(|e| format!("{}: cannot write: {e}", p.display()))
}

/// The `modes` subcommand: the report (or sweep table) as text; each
/// `outputs` file by its extension — `.json`/`.csv` every eigenvalue and
/// shape, `.svg`/`.png` the Campbell diagram of a sweep (`log`: a
/// logarithmic frequency axis).
pub fn run(
    model: &Model,
    state: Option<&Path>,
    sweep: Option<&str>,
    count: usize,
    outputs: &[std::path::PathBuf],
    log: bool,
) -> Result<String, String> {
    let kinds = outputs
        .iter()
        .map(|p| output_kind(p))
        .collect::<Result<Vec<_>, _>>()?;
    let s = super::matrices::load_state(model, state)?;
    let Some(spec) = sweep else {
        if let Some(p) = outputs
            .iter()
            .zip(&kinds)
            .find_map(|(p, k)| matches!(k, OutputKind::Plot).then_some(p))
        {
            return Err(format!(
                "{}: the Campbell diagram needs --sweep",
                p.display()
            ));
        }
        let a = modal_analysis(model, &s.x)?;
        for (p, k) in outputs.iter().zip(&kinds) {
            match k {
                OutputKind::Json => write_file(p, &modes_files::single_json(&model.name, &a))?,
                OutputKind::Csv => write_file(p, &modes_files::single_csv(&a))?,
                OutputKind::Plot => {}
            }
        }
        return Ok(report(&a));
    };
    let sw = parse_sweep(model, spec)?;
    let results = run_sweep(model, &s.x, &sw)?;
    let tracks = track_modes(&results);
    for (p, k) in outputs.iter().zip(&kinds) {
        match k {
            OutputKind::Json => write_file(
                p,
                &modes_files::sweep_json(&model.name, &sw, &results, &tracks),
            )?,
            OutputKind::Csv => write_file(p, &modes_files::sweep_csv(&sw, &results, &tracks))?,
            OutputKind::Plot => {
                campbell::write(p, &model.name, &sw, &results, &tracks, count, log)?
            }
        }
    }
    Ok(sweep_table(&sw, &results, count))
}
