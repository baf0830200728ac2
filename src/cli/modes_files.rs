//! `gyroflex modes -o FILE.json|FILE.csv`: every eigenvalue at full
//! precision (shortest round-trip decimal), damping ratios and the labelled
//! complex mode shapes, of one analysis or of every step of a sweep with
//! the tracked mode identities (docs/analysis.md §2.2).

use super::modes::Sweep;
use crate::analysis::modes::{ModalAnalysis, Mode};
use crate::analysis::tracking::Track;
use serde_json::{json, Value};
use std::fmt::Write as _;

fn complex(z: nalgebra::Complex<f64>) -> Value {
    json!({ "re": z.re, "im": z.im })
}

fn mode_json(m: &Mode, index: usize, track: Option<usize>) -> Value {
    let mut v = json!({
        "mode": index + 1,
        "eigenvalue": complex(m.eigenvalue),
        "frequency_hz": m.frequency_hz,
        "natural_frequency_hz": m.natural_frequency_hz,
        "damping_ratio": m.damping_ratio,
        "dominant": m.dominant.iter().map(|(n, w)| json!({ "coordinate": n, "share": w })).collect::<Vec<_>>(),
        "shape": {
            "re": m.shape.iter().map(|z| z.re).collect::<Vec<_>>(),
            "im": m.shape.iter().map(|z| z.im).collect::<Vec<_>>(),
        },
    });
    if let Some(t) = track {
        v["track"] = json!(t + 1);
    }
    v
}

fn analysis_json(a: &ModalAnalysis, track_of: &dyn Fn(usize) -> Option<usize>) -> Value {
    json!({
        "zero_frequency": a.zero_frequency,
        "zero_eigenvalues": a.zeros.iter().map(|z| complex(*z)).collect::<Vec<_>>(),
        "aperiodic": a.aperiodic,
        "modes": a.modes.iter().enumerate().map(|(k, m)| mode_json(m, k, track_of(k))).collect::<Vec<_>>(),
    })
}

/// The JSON document of one analysis.
pub fn single_json(model: &str, a: &ModalAnalysis) -> String {
    let mut v = analysis_json(a, &|_| None);
    v["model"] = json!(model);
    v["coordinates"] = json!(a.labels);
    serde_json::to_string_pretty(&v).unwrap_or_default() + "\n"
}

/// The track (index into `tracks`) of mode `k` at step `s`.
fn track_at(tracks: &[Track], s: usize, k: usize) -> Option<usize> {
    tracks.iter().position(|t| t.at_step[s] == Some(k))
}

/// The JSON document of a sweep: the swept values, every step's analysis
/// (modes carrying their track), and the tracks (label and frequency per
/// step, `null` where absent).
pub fn sweep_json(model: &str, sweep: &Sweep, steps: &[ModalAnalysis], tracks: &[Track]) -> String {
    let v = json!({
        "model": model,
        "sweep": { "name": sweep.name, "unit": sweep.unit, "values": sweep.values },
        "coordinates": steps.first().map(|a| a.labels.clone()).unwrap_or_default(),
        "steps": steps.iter().enumerate().zip(&sweep.values).map(|((s, a), value)| {
            let mut v = analysis_json(a, &|k| track_at(tracks, s, k));
            v["value"] = json!(value);
            v
        }).collect::<Vec<_>>(),
        "tracks": tracks.iter().enumerate().map(|(t, tr)| json!({
            "track": t + 1,
            "label": tr.label,
            "frequency_hz": tr.frequencies(steps),
        })).collect::<Vec<_>>(),
    });
    serde_json::to_string_pretty(&v).unwrap_or_default() + "\n"
}

/// CSV header: optional sweep column and track, then the eigenvalue
/// columns and the shape's real and imaginary part per coordinate.
fn csv_header(labels: &[String], sweep: Option<&Sweep>) -> String {
    let mut s = String::new();
    if let Some(sw) = sweep {
        let _ = write!(s, "\"{} [{}]\",track,", sw.name, sw.unit);
    }
    s.push_str("kind,mode,eigenvalue_re,eigenvalue_im,frequency_hz,natural_frequency_hz,damping_ratio,dominant");
    for l in labels {
        let _ = write!(s, ",\"{l}.re\",\"{l}.im\"");
    }
    s.push('\n');
    s
}

/// CSV rows of one analysis: each mode, then each aperiodic and zero
/// eigenvalue (no shape), `prefix` the sweep columns.
fn csv_rows(
    out: &mut String,
    a: &ModalAnalysis,
    prefix: &dyn Fn(Option<usize>) -> String,
    track_of: &dyn Fn(usize) -> Option<usize>,
) {
    let n = a.labels.len();
    for (k, m) in a.modes.iter().enumerate() {
        let dom = m.dominant.first().map(|d| d.0.as_str()).unwrap_or("");
        let _ = write!(
            out,
            "{}oscillatory,{},{:?},{:?},{:?},{:?},{:?},\"{dom}\"",
            prefix(track_of(k)),
            k + 1,
            m.eigenvalue.re,
            m.eigenvalue.im,
            m.frequency_hz,
            m.natural_frequency_hz,
            m.damping_ratio
        );
        for z in m.shape.iter() {
            let _ = write!(out, ",{:?},{:?}", z.re, z.im);
        }
        out.push('\n');
    }
    let empty = ",".repeat(2 * n);
    for r in &a.aperiodic {
        let _ = writeln!(out, "{}aperiodic,,{r:?},0.0,0.0,,,{empty}", prefix(None));
    }
    for z in &a.zeros {
        let _ = writeln!(
            out,
            "{}zero,,{:?},{:?},0.0,0.0,,{empty}",
            prefix(None),
            z.re,
            z.im
        );
    }
}

/// The CSV table of one analysis.
pub fn single_csv(a: &ModalAnalysis) -> String {
    let mut s = csv_header(&a.labels, None);
    csv_rows(&mut s, a, &|_| String::new(), &|_| None);
    s
}

/// The CSV table of a sweep: every step's rows, with the swept value and
/// the mode's track.
pub fn sweep_csv(sweep: &Sweep, steps: &[ModalAnalysis], tracks: &[Track]) -> String {
    let labels = steps.first().map(|a| a.labels.clone()).unwrap_or_default();
    let mut s = csv_header(&labels, Some(sweep));
    for (st, (a, v)) in steps.iter().zip(&sweep.values).enumerate() {
        let prefix = |t: Option<usize>| match t {
            Some(t) => format!("{v:?},{},", t + 1),
            None => format!("{v:?},,"),
        };
        csv_rows(&mut s, a, &prefix, &|k| track_at(tracks, st, k));
    }
    s
}
