//! `gyroflex plot RESULT.csv [PATTERN …] [--model MODEL] -o FILE.svg|png`:
//! time histories of a `simulate` (or fmpy) result, in stacked panels
//! (docs/user-guide.md §1).
//!
//! Columns are chosen by glob patterns (`*` any text, `?` one character;
//! `[` and `]` are literal, so `bus.omega[*]` picks the three rates).
//! Without a pattern: every `*.gamma`, `*.Omega` and `*.omega[*]`, or every
//! column when none of these exists, at most [`MAX_SERIES`] series. One
//! panel per quantity (the name without its object and index: `gamma`,
//! `omega`, `joint.q`) and unit, so that wheel speeds and body rates do not
//! share an axis; the units come from `--model`'s variable table, else from
//! the built-in example's when the CSV is that model's, else the axis names
//! only the quantity. Drawn with `plotters`: SVG, or PNG with the embedded
//! DejaVu Sans font (`assets/fonts/`).

use crate::model::Model;
use crate::variables::VariableTable;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// At most this many series in one plot.
pub const MAX_SERIES: usize = 40;

/// The patterns used without one.
pub const DEFAULT_PATTERNS: [&str; 3] = ["*.gamma", "*.Omega", "*.omega[*]"];

static FONT: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");

/// A result CSV: the column names and the rows (`#` lines skipped).
#[derive(Debug, Clone, PartialEq)]
pub struct ResultTable {
    pub names: Vec<String>,
    pub rows: Vec<Vec<f64>>,
}

/// Reads a result CSV with `time` first.
pub fn read_result(text: &str) -> Result<ResultTable, String> {
    let mut lines = text
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty());
    let head = lines.next().ok_or("empty file: expected a header line")?;
    let names: Vec<String> = head
        .split(',')
        .map(|s| s.trim().trim_matches('"').to_string())
        .collect();
    if names.first().map(String::as_str) != Some("time") {
        return Err(format!(
            "expected the first column \"time\", found {:?}",
            names[0]
        ));
    }
    let mut rows = Vec::new();
    for (k, l) in lines.enumerate() {
        let row: Result<Vec<f64>, _> = l.split(',').map(|s| s.trim().parse::<f64>()).collect();
        let row = row.map_err(|e| format!("row {}: {e}", k + 1))?;
        if row.len() != names.len() {
            return Err(format!(
                "row {}: expected {} values, found {}",
                k + 1,
                names.len(),
                row.len()
            ));
        }
        rows.push(row);
    }
    if rows.is_empty() {
        return Err("expected at least one row".into());
    }
    Ok(ResultTable { names, rows })
}

/// Whether `name` matches the glob `pattern` (`*`, `?`; all else literal).
pub fn glob(pattern: &str, name: &str) -> bool {
    let (p, n): (Vec<char>, Vec<char>) = (pattern.chars().collect(), name.chars().collect());
    // Classic two-pointer match with backtracking to the last `*`.
    let (mut i, mut j, mut star, mut mark) = (0, 0, None, 0);
    while j < n.len() {
        if i < p.len() && (p[i] == '?' || p[i] == n[j]) {
            i += 1;
            j += 1;
        } else if i < p.len() && p[i] == '*' {
            star = Some(i);
            mark = j;
            i += 1;
        } else if let Some(s) = star {
            i = s + 1;
            mark += 1;
            j = mark;
        } else {
            return false;
        }
    }
    p[i..].iter().all(|&c| c == '*')
}

/// The columns (indices into `names`, never `time`) the patterns choose,
/// in CSV order; with no pattern, [`DEFAULT_PATTERNS`] or every column.
pub fn select(names: &[String], patterns: &[String]) -> Result<Vec<usize>, String> {
    let pick = |pats: &[&str]| -> Vec<usize> {
        (1..names.len())
            .filter(|&k| pats.iter().any(|p| glob(p, &names[k])))
            .collect()
    };
    if patterns.is_empty() {
        let chosen = pick(&DEFAULT_PATTERNS);
        return Ok(if chosen.is_empty() {
            (1..names.len()).collect()
        } else {
            chosen
        });
    }
    let pats: Vec<&str> = patterns.iter().map(String::as_str).collect();
    for p in &pats {
        if !names.iter().skip(1).any(|n| glob(p, n)) {
            return Err(format!("pattern \"{p}\" matches no column"));
        }
    }
    Ok(pick(&pats))
}

/// The quantity of a variable: its name without the object (the part
/// before the first `.`) and without its index `[k]`.
pub fn quantity(name: &str) -> &str {
    let q = name.split_once('.').map_or(name, |(_, rest)| rest);
    q.split_once('[').map_or(q, |(before, _)| before)
}

/// One panel: a y-axis label and its series (column indices).
#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    pub label: String,
    pub columns: Vec<usize>,
}

/// Groups the chosen columns into panels by quantity and unit, in the
/// order of first appearance; `unit` gives a column's unit if known.
pub fn panels(
    names: &[String],
    chosen: &[usize],
    unit: &dyn Fn(&str) -> Option<String>,
) -> Vec<Panel> {
    let mut out: Vec<(String, Panel)> = Vec::new();
    for &k in chosen {
        let q = quantity(&names[k]);
        let label = match unit(&names[k]) {
            Some(u) if !u.is_empty() && u != "1" => format!("{q} [{u}]"),
            Some(_) => format!("{q} [-]"),
            None => q.to_string(),
        };
        match out.iter_mut().find(|(l, _)| *l == label) {
            Some((_, p)) => p.columns.push(k),
            None => out.push((
                label.clone(),
                Panel {
                    label,
                    columns: vec![k],
                },
            )),
        }
    }
    out.into_iter().map(|(_, p)| p).collect()
}

/// The units of the CSV's columns: those of `model`'s variable table, else
/// of the built-in example's if the CSV's header is its header.
fn unit_table(names: &[String], model: Option<&Model>) -> Option<VariableTable> {
    let t = match model {
        Some(m) => VariableTable::new(m),
        None => {
            let t = VariableTable::new(&crate::examples::builtin().ok()?);
            let header: Vec<&str> = std::iter::once("time")
                .chain(t.outputs().map(|(_, v)| v.name.as_str()))
                .collect();
            if header != names.iter().map(String::as_str).collect::<Vec<_>>() {
                return None;
            }
            t
        }
    };
    Some(t)
}

fn range(data: &ResultTable, cols: &[usize]) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for r in &data.rows {
        for &c in cols {
            if r[c].is_finite() {
                lo = lo.min(r[c]);
                hi = hi.max(r[c]);
            }
        }
    }
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    // A constant series gets a band of ±10 % of its value (±1 at zero).
    let pad = if hi > lo {
        0.05 * (hi - lo)
    } else if lo != 0.0 {
        0.1 * lo.abs()
    } else {
        1.0
    };
    (lo - pad, hi + pad)
}

type DrawResult = Result<(), String>;

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    data: &ResultTable,
    p: &Panel,
    first: usize,
    last: bool,
) -> DrawResult {
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    let t0 = data.rows[0][0];
    let t1 = data.rows[data.rows.len() - 1][0].max(t0 + 1e-12);
    let (lo, hi) = range(data, &p.columns);
    let mut chart = ChartBuilder::on(area)
        .margin(8)
        .x_label_area_size(if last { 36 } else { 22 })
        .y_label_area_size(80)
        .build_cartesian_2d(t0..t1, lo..hi)
        .map_err(e)?;
    let mut mesh = chart.configure_mesh();
    mesh.y_desc(p.label.as_str())
        .label_style(("sans-serif", 13));
    if last {
        mesh.x_desc("time [s]");
    }
    mesh.draw().map_err(e)?;
    for (n, &c) in p.columns.iter().enumerate() {
        let color = Palette99::pick(first + n).to_rgba();
        let points = data.rows.iter().map(|r| (r[0], r[c]));
        chart
            .draw_series(LineSeries::new(points, color.stroke_width(2)))
            .map_err(e)?
            .label(data.names[c].as_str())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 18, y)], color.stroke_width(2))
            });
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 12))
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(e)
}

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    data: &ResultTable,
    panels: &[Panel],
) -> DrawResult {
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let areas = root.split_evenly((panels.len(), 1));
    let mut first = 0;
    for (k, (a, p)) in areas.iter().zip(panels).enumerate() {
        draw_panel(a, data, p, first, k + 1 == panels.len())?;
        first += p.columns.len();
    }
    root.present().map_err(|e| e.to_string())
}

/// Registers the embedded DejaVu Sans as plotters' "sans-serif".
pub fn register_font() -> Result<(), String> {
    plotters::style::register_font("sans-serif", FontStyle::Normal, FONT)
        .map_err(|_| "cannot read the embedded font".to_string())
}

/// Plots `csv` (its text) to `out` (`.svg` or `.png`); returns what it
/// wrote, and a note when the series were capped.
pub fn run(
    csv: &str,
    patterns: &[String],
    model: Option<&Model>,
    out: &Path,
) -> Result<String, String> {
    let data = read_result(csv)?;
    let mut chosen = select(&data.names, patterns)?;
    let mut note = String::new();
    if chosen.len() > MAX_SERIES {
        note = format!(
            " (the first {MAX_SERIES} of {} matching columns)",
            chosen.len()
        );
        chosen.truncate(MAX_SERIES);
    }
    let table = unit_table(&data.names, model);
    let unit = |name: &str| {
        let t = table.as_ref()?;
        t.find(name).map(|k| t.variables[k].unit.to_string())
    };
    let panels = panels(&data.names, &chosen, &unit);
    let size = (1000, 40 + 240 * panels.len() as u32);
    register_font()?;
    match out.extension().and_then(|x| x.to_str()) {
        Some("svg") => draw(
            SVGBackend::new(out, size).into_drawing_area(),
            &data,
            &panels,
        )?,
        Some("png") => draw(
            BitMapBackend::new(out, size).into_drawing_area(),
            &data,
            &panels,
        )?,
        _ => return Err(format!("{}: expected a .svg or .png file", out.display())),
    }
    Ok(format!(
        "wrote {}: {} series in {} panels{note}",
        out.display(),
        chosen.len(),
        panels.len()
    ))
}

/// `gyroflex plot` on files: reads `result` and the model at `model`
/// (for the units), writes `out`; errors name the file.
pub fn command(
    result: &Path,
    patterns: &[String],
    model: Option<&Path>,
    out: &Path,
) -> Result<String, String> {
    let m = match model {
        Some(p) => Some(Model::from_file(p).map_err(|e| e.to_string())?),
        None => None,
    };
    let text = std::fs::read_to_string(result)
        .map_err(|e| format!("{}: cannot read: {e}", result.display()))?;
    run(&text, patterns, m.as_ref(), out).map_err(|e| format!("{}: {e}", result.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn globs_take_brackets_literally() {
        assert!(glob("*.gamma", "cmg1.gamma"));
        assert!(!glob("*.gamma", "cmg1.gamma_dot"));
        assert!(glob("bus.omega[*]", "bus.omega[2]"));
        assert!(!glob("bus.omega[*]", "bus.omega_x"));
        assert!(glob("cmg?.Omega", "cmg3.Omega"));
        assert!(glob("*", "x"));
        assert!(!glob("a*b", "acbd"));
    }

    #[test]
    fn panels_group_by_quantity_and_unit() {
        let names: Vec<String> = [
            "time",
            "cmg1.gamma",
            "bus.omega[1]",
            "cmg2.gamma",
            "bus.omega[2]",
        ]
        .map(String::from)
        .to_vec();
        let unit = |n: &str| Some(if n.ends_with("gamma") { "rad" } else { "rad/s" }.to_string());
        let p = panels(&names, &[1, 2, 3, 4], &unit);
        assert_eq!(p.len(), 2);
        assert_eq!(
            p[0],
            Panel {
                label: "gamma [rad]".into(),
                columns: vec![1, 3]
            }
        );
        assert_eq!(p[1].label, "omega [rad/s]");
        assert_eq!(quantity("bus.joint.q[3]"), "joint.q");
    }

    #[test]
    fn the_default_selection_and_errors() {
        let names: Vec<String> = ["time", "a.x", "cmg1.Omega", "b.omega[1]"]
            .map(String::from)
            .to_vec();
        assert_eq!(select(&names, &[]).unwrap(), vec![2, 3]);
        let plain: Vec<String> = ["time", "a", "b"].map(String::from).to_vec();
        assert_eq!(select(&plain, &[]).unwrap(), vec![1, 2]);
        let e = select(&names, &["nope*".into()]).unwrap_err();
        assert!(e.contains("nope*"), "{e}");
        assert!(read_result("t,x\n0,1\n").unwrap_err().contains("time"));
    }
}
