//! `cargo bench --bench scaling`: time of one state derivative of the
//! global-matrix formulation and of the recursive one (both through
//! `gyroflex::system::derivative`) for chains and binary
//! trees of 1…256 bodies with one VSCMG on every body: rigid bodies (a free
//! root, revolute hinges of alternating axes), and flexible bodies (the same
//! hinges, each body a hub with a beam of 2 modes, children and the VSCMG on
//! the beam's nodes). Prints a Markdown table per kind, the fitted exponents
//! `t ∝ n^p` (least squares of log t against log n over n ≥ 16) and the
//! crossover size, and writes the log–log plot `docs/scaling.svg`. Then the
//! time of one communication point (one RK4 step of 1 ms plus every output
//! of the variable table) of a simulation on the flexible chain with each
//! formulation, its fitted exponent, and the plot
//! `docs/communication_point.svg` (docs/recursive.md §7).
//!
//! Timing: each figure is the median over 15 batches, each batch long enough
//! (≥ 20 ms) that timer resolution does not matter (as `benches/engine.rs`);
//! a derivative slower than 20 ms is one call per batch.

use gyroflex::examples::{rigid_tree, TREE_VSCMG};
use gyroflex::model::schema::Method;
use gyroflex::model::{load, Model};
use gyroflex::recursive;
use gyroflex::simulation::{Engine, Simulation};
use gyroflex::system::{derivative, Inputs, State};
use gyroflex::variables::VariableTable;
use std::fmt::Write as _;
use std::hint::black_box;
use std::path::PathBuf;

#[path = "common/timing.rs"]
mod timing;
use timing::time_per_call;

const SIZES: [usize; 9] = [1, 2, 4, 8, 16, 32, 64, 128, 256];

/// A model of `n` flexible bodies: body `k` is a 4 kg hub with a 0.6 m beam
/// along its x axis (2 elements, 2 modes: 8 particles, geometric
/// stiffening, 1 % damping); body `k ≥ 1` hangs by a revolute hinge about z
/// or y in turn on `parent(k)`'s beam tip, or on its mid node `n1` when it
/// is the parent's second child; every body's VSCMG sits on its own mid
/// node.
fn flex_model(n: usize, parent: impl Fn(usize) -> usize) -> Model {
    let mut t = String::from("name = \"scaling_flex\"\ngravity = [0.0, 0.0, 0.0]\n");
    let mut children = vec![0usize; n];
    for k in 0..n {
        let _ = write!(
            t,
            "[[body]]\nname = \"b{k}\"\nmass = 4.0\ncom = [0.05, 0.0, 0.0]\ninertia = [0.1, 0.12, 0.14]\n"
        );
        if k == 0 {
            t.push_str(
                "parent = \"ground\"\n[body.joint]\ntype = \"free\"\nu0 = [0.01, 0.0, 0.0, 0.01, -0.02, 0.03]\n",
            );
        } else {
            let p = parent(k);
            let node = if children[p] == 0 { "tip" } else { "n1" };
            children[p] += 1;
            let axis = ["[0.0, 0.0, 1.0]", "[0.0, 1.0, 0.0]"][k % 2];
            let _ = write!(
                t,
                "parent = \"b{p}\"\n[body.joint]\ntype = \"revolute\"\naxis = {axis}\nparent_node = \"{node}\"\nq0 = [0.1]\nu0 = [0.05]\nstiffness = [10.0]\n"
            );
        }
        t.push_str(
            "[body.flex]\nbeam = { length = 0.6, EI_y = 2.0e3, EI_z = 3.0e3, EA = 1.0e7, GJ = 1.0e3, mass_per_length = 2.0, polar_inertia_per_length = 0.001, elements = 2, modes = 2 }\ndamping_ratio = [0.01]\neta0 = [0.001, -0.002]\n",
        );
        let _ = write!(
            t,
            "[[vscmg]]\nname = \"d{k}\"\nbody = \"b{k}\"\nnode = \"n1\"\n{TREE_VSCMG}"
        );
    }
    let spec = load::parse_str(&t, load::Format::Toml, "<scaling_flex>").unwrap();
    Model::from_spec(&spec).unwrap()
}

/// Seconds per derivative (global, recursive) and the largest difference of
/// the two derivatives relative to the largest entry.
fn time_both(m: &Model) -> (f64, f64, f64) {
    let x = State::initial(m).x;
    let inputs = Inputs::new(m);
    let mut dx = vec![0.0; x.len()];
    let mut gws = Engine::global(m);
    let tg = time_per_call(|| {
        derivative(&mut gws, m, &inputs, black_box(&x), &mut dx).unwrap();
        black_box(&dx);
    });
    let dx_global = dx.clone();
    let mut rws = Engine::recursive(m).unwrap();
    let tr = time_per_call(|| {
        derivative(&mut rws, m, &inputs, black_box(&x), &mut dx).unwrap();
        black_box(&dx);
    });
    // The two timed computations are the same dynamics: they differ by
    // round-off, which grows with the condition number of the mass matrix
    // (~n⁴ for these chains: 4e7 at 32 flexible bodies); printed, and
    // checked only against gross disagreement (a modelling error is O(1)).
    let scale = dx_global.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let diff = dx_global
        .iter()
        .zip(&dx)
        .fold(0.0f64, |a, (p, q)| a.max((p - q).abs()));
    assert!(
        diff <= 1e-3 * scale,
        "{}: formulations differ by {diff:e}",
        m.name
    );
    (tg, tr, diff / scale)
}

/// Seconds per communication point of a simulation of `m` with `engine`:
/// one RK4 step of 1 ms, then every output of the variable table (the
/// evaluation at the new state, as the FMU's `fmi2DoStep` and `simulate`
/// do).
fn time_communication_point(m: &Model, engine: Engine) -> f64 {
    let mut m = m.clone();
    m.solver.method = Method::Rk4;
    m.solver.step = 1e-3;
    let outputs: Vec<_> = VariableTable::new(&m)
        .outputs()
        .map(|(_, v)| v.var)
        .collect();
    let mut sim = Simulation::with_engine(m, engine);
    let mut k = 0u64;
    time_per_call(|| {
        k += 1;
        sim.advance_to(1e-3 * k as f64).unwrap();
        let out = sim.evaluate().unwrap();
        black_box(outputs.iter().map(|&v| out.read(v)).sum::<f64>());
    })
}

/// The communication-point table of the flexible chain; returns (global,
/// recursive) seconds per point.
fn communication_points() -> (Vec<f64>, Vec<f64>) {
    println!("Communication point (RK4 step of 1 ms + all outputs), flexible chain");
    println!();
    println!("| n | outputs | global µs | recursive µs |");
    println!("|---|---|---|---|");
    let (mut g, mut r) = (Vec::new(), Vec::new());
    for &n in &SIZES {
        let chain = flex_model(n, |k| k - 1);
        let no = VariableTable::new(&chain).outputs().count();
        let tg = time_communication_point(&chain, Engine::global(&chain));
        let tr = time_communication_point(&chain, Engine::recursive(&chain).unwrap());
        println!("| {n} | {no} | {:.2} | {:.2} |", tg * 1e6, tr * 1e6);
        g.push(tg);
        r.push(tr);
    }
    println!();
    println!(
        "Fitted exponents (t ∝ n^p, n ≥ 16): global {:.2}, recursive {:.2}",
        exponent(&g),
        exponent(&r)
    );
    println!();
    (g, r)
}

/// Least-squares slope of log t against log n over n ≥ 16.
fn exponent(t: &[f64]) -> f64 {
    let pts: Vec<(f64, f64)> = SIZES
        .iter()
        .zip(t)
        .filter(|(n, _)| **n >= 16)
        .map(|(n, t)| ((*n as f64).ln(), t.ln()))
        .collect();
    let k = pts.len() as f64;
    let mx = pts.iter().map(|p| p.0).sum::<f64>() / k;
    let my = pts.iter().map(|p| p.1).sum::<f64>() / k;
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    sxy / sxx
}

/// Smallest size from which the recursive formulation is faster at every
/// measured size, by log–log interpolation between the last size where it
/// is not and the next.
fn crossover(g: &[f64], r: &[f64]) -> String {
    match (0..SIZES.len()).rev().find(|&i| r[i] >= g[i]) {
        None => format!("recursive faster at every size (from n = {})", SIZES[0]),
        Some(i) if i + 1 == SIZES.len() => "none up to 256 bodies".into(),
        Some(i) => {
            // log(r/g) changes sign between i and i+1.
            let (a, b) = ((r[i] / g[i]).ln(), (r[i + 1] / g[i + 1]).ln());
            let (la, lb) = ((SIZES[i] as f64).ln(), (SIZES[i + 1] as f64).ln());
            let n = (la + (lb - la) * a / (a - b)).exp();
            format!(
                "n ≈ {n:.1} bodies (between {} and {})",
                SIZES[i],
                SIZES[i + 1]
            )
        }
    }
}

/// A hand-written log–log plot of the four series.
#[allow(clippy::type_complexity)]
fn svg(series: &[(&str, &str, &str, f64, &[f64])]) -> String {
    let (w, h) = (700.0, 440.0);
    let (l, r, t, b) = (70.0, 200.0, 20.0, 50.0);
    let tmin = series
        .iter()
        .flat_map(|s| s.4.iter())
        .fold(f64::INFINITY, |a, &v| a.min(v));
    let tmax = series
        .iter()
        .flat_map(|s| s.4.iter())
        .fold(0.0f64, |a, &v| a.max(v));
    // Decades in µs.
    let y0 = (tmin * 1e6).log10().floor();
    let y1 = (tmax * 1e6).log10().ceil();
    let x0 = 0.0;
    let x1 = (SIZES[SIZES.len() - 1] as f64).log10();
    let px = |n: f64| l + (n.log10() - x0) / (x1 - x0) * (w - l - r);
    let py = |s: f64| t + (y1 - (s * 1e6).log10()) / (y1 - y0) * (h - t - b);
    let mut o = String::new();
    let _ = writeln!(
        o,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="sans-serif" font-size="12">"#
    );
    let _ = writeln!(o, r#"<rect width="{w}" height="{h}" fill="white"/>"#);
    // Grid and labels.
    let mut d = y0;
    while d <= y1 + 1e-9 {
        let y = py(10f64.powf(d) * 1e-6);
        let _ = writeln!(
            o,
            r##"<line x1="{l}" y1="{y:.1}" x2="{:.1}" y2="{y:.1}" stroke="#ddd"/><text x="{:.1}" y="{:.1}" text-anchor="end">{}</text>"##,
            w - r,
            l - 6.0,
            y + 4.0,
            fmt_us(10f64.powf(d))
        );
        d += 1.0;
    }
    for &n in &SIZES {
        let x = px(n as f64);
        let _ = writeln!(
            o,
            r##"<line x1="{x:.1}" y1="{t}" x2="{x:.1}" y2="{:.1}" stroke="#ddd"/><text x="{x:.1}" y="{:.1}" text-anchor="middle">{n}</text>"##,
            h - b,
            h - b + 16.0
        );
    }
    let _ = writeln!(
        o,
        r##"<rect x="{l}" y="{t}" width="{:.1}" height="{:.1}" fill="none" stroke="#000"/>"##,
        w - l - r,
        h - t - b
    );
    let _ = writeln!(
        o,
        r#"<text x="{:.1}" y="{:.1}" text-anchor="middle">bodies n (one VSCMG each)</text>"#,
        l + (w - l - r) / 2.0,
        h - 12.0
    );
    let _ = writeln!(
        o,
        r#"<text transform="translate(16 {:.1}) rotate(-90)" text-anchor="middle">time per derivative [µs]</text>"#,
        t + (h - t - b) / 2.0
    );
    for (k, (name, colour, dash, width, ts)) in series.iter().enumerate() {
        let pts: Vec<String> = SIZES
            .iter()
            .zip(ts.iter())
            .map(|(n, s)| format!("{:.1},{:.1}", px(*n as f64), py(*s)))
            .collect();
        let _ = writeln!(
            o,
            r#"<polyline points="{}" fill="none" stroke="{colour}" stroke-width="{width}" stroke-dasharray="{dash}"/>"#,
            pts.join(" ")
        );
        for p in &pts {
            let (x, y) = p.split_once(',').unwrap();
            let _ = writeln!(o, r#"<circle cx="{x}" cy="{y}" r="3" fill="{colour}"/>"#);
        }
        let ly = t + 20.0 + 22.0 * k as f64;
        let lx = w - r + 12.0;
        let _ = writeln!(
            o,
            r#"<line x1="{lx}" y1="{ly}" x2="{:.1}" y2="{ly}" stroke="{colour}" stroke-width="{width}" stroke-dasharray="{dash}"/><text x="{:.1}" y="{:.1}">{name}</text>"#,
            lx + 28.0,
            lx + 34.0,
            ly + 4.0
        );
    }
    o.push_str("</svg>\n");
    o
}

fn fmt_us(v: f64) -> String {
    if v >= 1.0 {
        format!("{v:.0}")
    } else {
        format!("{v}")
    }
}

/// Times chains and trees of `make`'s bodies; prints the table, exponents
/// and crossovers; returns (chain global, chain recursive, tree global, tree
/// recursive).
#[allow(clippy::type_complexity)]
fn run(
    title: &str,
    make: fn(usize, &dyn Fn(usize) -> usize) -> Model,
) -> (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>) {
    let mut cg = Vec::new();
    let mut cr = Vec::new();
    let mut tg = Vec::new();
    let mut tr = Vec::new();
    println!("{title}");
    println!();
    println!("| n | chain global µs | chain recursive µs | tree global µs | tree recursive µs | rel. Δẋ chain, tree |");
    println!("|---|---|---|---|---|---|");
    for &n in &SIZES {
        let chain = make(n, &|k| k - 1);
        let tree = make(n, &|k| (k - 1) / 2);
        let (a, b, e1) = time_both(&chain);
        let (c, d, e2) = time_both(&tree);
        println!(
            "| {n} | {:.2} | {:.2} | {:.2} | {:.2} | {e1:.0e}, {e2:.0e} |",
            a * 1e6,
            b * 1e6,
            c * 1e6,
            d * 1e6
        );
        cg.push(a);
        cr.push(b);
        tg.push(c);
        tr.push(d);
    }
    println!();
    println!(
        "Fitted exponents (t ∝ n^p, n ≥ 16): chain global {:.2}, chain recursive {:.2}, tree global {:.2}, tree recursive {:.2}",
        exponent(&cg),
        exponent(&cr),
        exponent(&tg),
        exponent(&tr)
    );
    println!("Crossover, chain: {}", crossover(&cg, &cr));
    println!("Crossover, tree: {}", crossover(&tg, &tr));
    println!();
    (cg, cr, tg, tr)
}

fn main() {
    let (cg, cr, tg, tr) = run("Rigid bodies, one VSCMG each", |n, p| rigid_tree(n, p));
    let (fcg, fcr, ftg, ftr) = run(
        "Flexible bodies (2 modes each), one VSCMG each on a node",
        |n, p| flex_model(n, p),
    );
    println!("Example models (models/*.toml, initial state, zero inputs)");
    println!();
    println!("| model | bodies | flexible | global µs | recursive µs |");
    println!("|---|---|---|---|---|");
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("models");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    for p in files {
        let m = Model::from_file(&p).unwrap();
        let nf = m.bodies.iter().filter(|b| b.flex.is_some()).count();
        if let Err(e) = recursive::check_supported(&m) {
            // A SID body: the recursion refuses it (docs/recursive.md §8).
            let x = State::initial(&m).x;
            let (inputs, mut dx) = (Inputs::new(&m), vec![0.0; x.len()]);
            let mut gws = Engine::global(&m);
            let g = time_per_call(|| {
                derivative(&mut gws, &m, &inputs, black_box(&x), &mut dx).unwrap();
                black_box(&dx);
            });
            println!(
                "| {} | {} | {nf} | {:.2} | – ({}) |",
                m.name,
                m.bodies.len(),
                g * 1e6,
                e.reason
            );
            continue;
        }
        let (g, r, _) = time_both(&m);
        println!(
            "| {} | {} | {nf} | {:.2} | {:.2} |",
            m.name,
            m.bodies.len(),
            g * 1e6,
            r * 1e6
        );
    }
    println!();
    let plot = svg(&[
        ("flex chain, global", "#c0392b", "none", 2.5, &fcg),
        ("flex chain, rec.", "#2471a3", "none", 2.5, &fcr),
        ("flex tree, global", "#c0392b", "6 4", 2.5, &ftg),
        ("flex tree, rec.", "#2471a3", "6 4", 2.5, &ftr),
        ("rigid chain, global", "#e6a09a", "none", 1.2, &cg),
        ("rigid chain, rec.", "#93b8d6", "none", 1.2, &cr),
        ("rigid tree, global", "#e6a09a", "6 4", 1.2, &tg),
        ("rigid tree, rec.", "#93b8d6", "6 4", 1.2, &tr),
    ]);
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("docs/scaling.svg");
    std::fs::write(&path, plot).unwrap();
    println!("Plot written to {}", path.display());
    println!();
    let (pg, pr) = communication_points();
    let plot = svg(&[
        ("flex chain, global", "#c0392b", "none", 2.5, &pg),
        ("flex chain, rec.", "#2471a3", "none", 2.5, &pr),
    ]);
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("docs/communication_point.svg");
    std::fs::write(&path, plot).unwrap();
    println!("Plot written to {}", path.display());
}
