//! The Campbell diagram of a wheel-speed sweep (`gyroflex modes --sweep …
//! -o FILE.svg|png`, docs/analysis.md §2.2): each tracked mode's frequency
//! against the swept speed, labelled by its dominant coordinate, with a
//! legend, units and an optional logarithmic frequency axis. Drawn with
//! plotters (the font embedded by `gyroflex plot`).

use super::modes::Sweep;
use crate::analysis::modes::ModalAnalysis;
use crate::analysis::tracking::Track;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// The tracks drawn: those among the lowest `count` frequencies at some
/// step, at most 12 (the legend's room).
pub fn drawn_tracks(tracks: &[Track], count: usize) -> Vec<usize> {
    (0..tracks.len())
        .filter(|&t| {
            tracks[t]
                .at_step
                .iter()
                .any(|k| k.is_some_and(|k| k < count))
        })
        .take(12)
        .collect()
}

/// The legend's corner: the quarter of the plot holding the fewest points
/// (frequencies on the axis's own scale).
fn emptiest_corner(
    series: &[Vec<(f64, f64)>],
    (x0, x1): (f64, f64),
    (lo, hi): (f64, f64),
    log: bool,
) -> SeriesLabelPosition {
    let y = |f: f64| {
        if log {
            f.max(f64::MIN_POSITIVE).ln()
        } else {
            f
        }
    };
    let (ylo, yhi) = if log { (y(lo), y(hi)) } else { (0.0, hi) };
    let mut count = [0usize; 4];
    for &(v, f) in series.iter().flatten() {
        let right = (v - x0) > 0.5 * (x1 - x0);
        let upper = (y(f) - ylo) > 0.5 * (yhi - ylo);
        count[usize::from(right) + 2 * usize::from(!upper)] += 1;
    }
    let best = (0..4).min_by_key(|&i| count[i]).unwrap_or(0);
    [
        SeriesLabelPosition::UpperLeft,
        SeriesLabelPosition::UpperRight,
        SeriesLabelPosition::LowerLeft,
        SeriesLabelPosition::LowerRight,
    ][best]
        .clone()
}

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    title: &str,
    sweep: &Sweep,
    steps: &[ModalAnalysis],
    tracks: &[Track],
    shown: &[usize],
    log: bool,
) -> Result<(), String> {
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    root.fill(&WHITE).map_err(e)?;
    let series: Vec<Vec<(f64, f64)>> = shown
        .iter()
        .map(|&t| {
            sweep
                .values
                .iter()
                .zip(tracks[t].frequencies(steps))
                .filter_map(|(&v, f)| f.map(|f| (v, f)))
                .collect()
        })
        .collect();
    let all = series.iter().flatten().map(|p| p.1);
    let (lo, hi) = all.fold((f64::INFINITY, 0.0f64), |(a, b), f| (a.min(f), b.max(f)));
    if !hi.is_finite() || hi <= 0.0 {
        return Err("no oscillatory mode in the sweep to plot".into());
    }
    let (x0, x1) = (sweep.values[0], sweep.values[sweep.values.len() - 1]);
    let corner = emptiest_corner(&series, (x0, x1), (lo, hi), log);
    let xlabel = format!("{} [{}]", sweep.name, sweep.unit);
    let mut builder = ChartBuilder::on(&root);
    builder
        .caption(title, ("sans-serif", 18))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(70);
    macro_rules! finish {
        ($chart:expr) => {{
            let mut chart = $chart;
            chart
                .configure_mesh()
                .x_desc(xlabel.as_str())
                .y_desc("frequency [Hz]")
                .label_style(("sans-serif", 13))
                .draw()
                .map_err(e)?;
            for (i, (pts, &t)) in series.iter().zip(shown).enumerate() {
                let color = Palette99::pick(i).to_rgba();
                let label = format!("{}: {}", t + 1, tracks[t].label);
                chart
                    .draw_series(LineSeries::new(pts.iter().copied(), color.stroke_width(2)))
                    .map_err(e)?
                    .label(label)
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 18, y)], color.stroke_width(2))
                    });
                chart
                    .draw_series(pts.iter().map(|&p| Circle::new(p, 3, color.filled())))
                    .map_err(e)?;
            }
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .label_font(("sans-serif", 12))
                .position(corner)
                .draw()
                .map_err(e)?;
        }};
    }
    if log {
        let lo = if lo > 0.0 { lo } else { hi * 1e-6 };
        finish!(builder
            .build_cartesian_2d(x0..x1, (lo / 1.5..hi * 1.5).log_scale())
            .map_err(e)?);
    } else {
        finish!(builder
            .build_cartesian_2d(x0..x1, 0.0..hi * 1.08)
            .map_err(e)?);
    }
    root.present().map_err(|e| e.to_string())
}

/// Writes the Campbell diagram to `out` (`.svg` or `.png`).
pub fn write(
    out: &Path,
    model: &str,
    sweep: &Sweep,
    steps: &[ModalAnalysis],
    tracks: &[Track],
    count: usize,
    log: bool,
) -> Result<(), String> {
    let shown = drawn_tracks(tracks, count);
    let title = format!("{model}: Campbell diagram (modes tracked by MAC)");
    super::plot::register_font()?;
    let size = (1000, 640);
    match out.extension().and_then(|x| x.to_str()) {
        Some("svg") => draw(
            SVGBackend::new(out, size).into_drawing_area(),
            &title,
            sweep,
            steps,
            tracks,
            &shown,
            log,
        ),
        Some("png") => draw(
            BitMapBackend::new(out, size).into_drawing_area(),
            &title,
            sweep,
            steps,
            tracks,
            &shown,
            log,
        ),
        _ => Err(format!("{}: expected .svg or .png", out.display())),
    }
}
