//! `cargo bench --bench accuracy`: work–precision of every solver
//! (docs/solvers.md §5–§7). For each case — the torqued bus (`bus_4vscmg`
//! with constant motor torques, `benches/data/bus_4vscmg_torques.csv`), the
//! flexible-array bus, the space robot with its servo joint trajectory
//! (`models/space_robot_joint_trajectory.csv`) and the stiffened beam
//! spin-up — it runs `gyroflex simulate`'s own loop
//! (`cli::simulate::run_to`, dense output rows) at a ladder of settings,
//! measures the largest gimbal-angle error and attitude error of the base
//! body over the output rows (the spin-up: the beam tip's displacement)
//! against a converged reference (DOP853 at rtol 1e-13, cross-checked by
//! RK4 with Richardson extrapolation), and the CPU time (median of 5 runs
//! for the bus, 3 for the others). Prints a Markdown table per case, the
//! cheapest setting per accuracy level and the spin-up's CPU per simulated
//! second at 1e-6 m, writes `docs/work_precision.svg`; then the bus's
//! derivative (operation count, time, Gflop/s) and the goal: the whole
//! `gyroflex simulate` process (start-up and output included) on the
//! torqued bus, median of 11 runs of the child's CPU time (`getrusage`).

use gyroflex::cli::simulate::{run_to, Observer, RunOptions};
use gyroflex::csv::read_inputs;
use gyroflex::model::{Method, Model};
use std::path::{Path, PathBuf};

#[path = "common/timing.rs"]
mod timing;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// What a case's error is measured on.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Metric {
    /// Every gimbal angle [rad] and the base body's attitude [rad].
    GimbalsAttitude,
    /// The displacement of the sensor `tip` [m] (the spin-up's beam tip);
    /// its second figure is 0.
    Tip,
}

/// One work–precision case.
struct Case {
    name: &'static str,
    model: &'static str,
    inputs: Option<&'static str>,
    /// The settings tried: (method, RK4 step or adaptive rtol).
    ladder: Vec<(Method, f64)>,
    metric: Metric,
}

/// A setting's measured cost and errors.
#[derive(Debug, Clone, Copy)]
struct Point {
    method: Method,
    value: f64,
    cpu: f64,
    gimbal: f64,
    attitude: f64,
}

/// The model of `case` with one solver setting (atol = 1e-3 rtol).
fn with_setting(case: &Case, method: Method, value: f64) -> Model {
    let mut m = Model::from_file(&root().join(case.model)).unwrap();
    m.solver.method = method;
    if method == Method::Rk4 {
        m.solver.step = value;
    } else {
        m.solver.rtol = value;
        m.solver.atol = 1e-3 * value;
        m.solver.step = 1e-3;
        // No cap below 1 s: the dense output serves the rows, so the
        // tolerance, not the file's `max_step` (the spin-up's 0.01, the
        // default 0.1), sets the step.
        m.solver.max_step = 1.0;
    }
    m
}

/// The CSV rows `gyroflex simulate` writes for `model`.
fn rows(case: &Case, model: Model) -> (Vec<String>, Vec<Vec<f64>>) {
    try_rows(case, model).unwrap()
}

/// The rows, or why the run failed (a setting too loose for the drift
/// monitor).
fn try_rows(case: &Case, model: Model) -> Result<(Vec<String>, Vec<Vec<f64>>), String> {
    let opts = RunOptions {
        t_end: None,
        dt_out: None,
        inputs: case.inputs.map(|p| read_inputs(&root().join(p)).unwrap()),
        ..RunOptions::default()
    };
    let mut out = Vec::new();
    Observer::silent(|obs| run_to(model, &opts, &mut out, obs))?;
    let text = String::from_utf8(out).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(String::from).collect();
    let data = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    Ok((header, data))
}

/// The columns compared: every gimbal angle, the base body's quaternion.
fn columns(header: &[String]) -> (Vec<usize>, [usize; 4]) {
    let gimbals = (0..header.len())
        .filter(|&i| header[i].ends_with(".gamma"))
        .collect();
    let q0 = header.iter().position(|h| h.ends_with(".quat[1]")).unwrap();
    (gimbals, [q0, q0 + 1, q0 + 2, q0 + 3])
}

/// The case's two errors of run `a` against `b` over their rows.
fn errors_of(case: &Case, header: &[String], a: &[Vec<f64>], b: &[Vec<f64>]) -> (f64, f64) {
    match case.metric {
        Metric::GimbalsAttitude => errors(header, a, b),
        Metric::Tip => {
            let cols: Vec<usize> = (0..header.len())
                .filter(|&i| header[i].contains(".tip.disp["))
                .collect();
            assert_eq!(cols.len(), 3, "a sensor `tip` with disp[1..3]");
            let mut e = 0.0f64;
            for (ra, rb) in a.iter().zip(b) {
                let d2: f64 = cols.iter().map(|&i| (ra[i] - rb[i]).powi(2)).sum();
                e = e.max(d2.sqrt());
            }
            (e, 0.0)
        }
    }
}

/// The largest gimbal-angle difference and the largest rotation angle
/// between the attitudes of two runs over their rows.
fn errors(header: &[String], a: &[Vec<f64>], b: &[Vec<f64>]) -> (f64, f64) {
    let (g, q) = columns(header);
    let (mut eg, mut ea) = (0.0f64, 0.0f64);
    for (ra, rb) in a.iter().zip(b) {
        for &i in &g {
            eg = eg.max((ra[i] - rb[i]).abs());
        }
        let p = [ra[q[0]], ra[q[1]], ra[q[2]], ra[q[3]]];
        let r = [rb[q[0]], rb[q[1]], rb[q[2]], rb[q[3]]];
        ea = ea.max(rotation_between(&p, &r));
    }
    (eg, ea)
}

/// The angle [rad] of the rotation `p* ⊗ r` between two attitudes (each
/// normalised): `2 atan2(|vec|, |scalar|)`, accurate for small angles.
fn rotation_between(p: &[f64; 4], r: &[f64; 4]) -> f64 {
    use gyroflex::math::rotation::{quat_mul, quat_norm};
    let (np, nr) = (quat_norm(p), quat_norm(r));
    let pc = [p[0] / np, -p[1] / np, -p[2] / np, -p[3] / np];
    let ru = [r[0] / nr, r[1] / nr, r[2] / nr, r[3] / nr];
    let d = quat_mul(&pc, &ru);
    2.0 * (d[1] * d[1] + d[2] * d[2] + d[3] * d[3])
        .sqrt()
        .atan2(d[0].abs())
}

/// Process CPU time [s] of this process so far.
fn cpu_now() -> f64 {
    let mut u: libc::rusage = unsafe { std::mem::zeroed() };
    unsafe { libc::getrusage(libc::RUSAGE_SELF, &mut u) };
    let t = |v: libc::timeval| v.tv_sec as f64 + v.tv_usec as f64 * 1e-6;
    t(u.ru_utime) + t(u.ru_stime)
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.partial_cmp(b).unwrap());
    v[v.len() / 2]
}

/// Measures one setting: median CPU of `runs` runs, errors against
/// `reference`; the error of a failed run.
fn measure(
    case: &Case,
    m: Method,
    v: f64,
    reference: &[Vec<f64>],
    runs: usize,
) -> Result<Point, String> {
    let mut cpu = Vec::new();
    let mut last = None;
    for _ in 0..runs {
        let model = with_setting(case, m, v);
        let t = cpu_now();
        let r = try_rows(case, model)?;
        cpu.push(cpu_now() - t);
        last = Some(r);
    }
    let (header, data) = last.unwrap();
    let (gimbal, attitude) = errors_of(case, &header, &data, reference);
    Ok(Point {
        method: m,
        value: v,
        cpu: median(cpu),
        gimbal,
        attitude,
    })
}

fn main() {
    let filter = std::env::args().skip(1).find(|a| !a.starts_with('-'));
    if filter.as_deref() == Some("goal-errors") {
        goal_errors();
        return;
    }
    let mut svg_series = Vec::new();
    let mut summary = Vec::new();
    for case in cases() {
        if filter.as_deref().is_some_and(|f| !case.name.contains(f)) {
            continue;
        }
        let points = run_case(&case);
        if case.metric == Metric::Tip {
            print_spin_up_cost(&case, &points);
        } else {
            summary.push((case.name, cheapest(&points)));
        }
        svg_series.push((case.name, points));
    }
    print_cheapest(&summary);
    if filter.as_deref().is_none_or(|f| "torqued bus".contains(f)) {
        bus_derivative_rate();
    }
    if filter.is_none() {
        let path = root().join("docs/work_precision.svg");
        std::fs::write(&path, svg(&svg_series)).unwrap();
        println!("\nwrote {}", path.display());
    }
    if filter.as_deref().is_none_or(|f| "torqued bus".contains(f)) {
        let best = summary
            .iter()
            .find(|(name, _)| *name == "torqued bus")
            .and_then(|(_, b)| b[2]);
        process_goal(best);
    }
}

fn cases() -> Vec<Case> {
    let adaptive = |m: Method, tols: &[f64]| tols.iter().map(move |&t| (m, t)).collect::<Vec<_>>();
    let rk4 = |hs: &[f64]| hs.iter().map(|&h| (Method::Rk4, h)).collect::<Vec<_>>();
    let mut bus = rk4(&[2e-3, 1e-3, 5e-4, 2.5e-4]);
    bus.extend(adaptive(Method::Dopri5, &[1e-6, 1e-8, 1e-10, 1e-12]));
    bus.extend(adaptive(
        Method::Dop853,
        &[1e-6, 1e-7, 1e-8, 1e-9, 2e-10, 1e-10, 5e-11, 1e-11, 1e-12],
    ));
    let mut other = rk4(&[2e-3, 1e-3, 5e-4]);
    other.extend(adaptive(Method::Dopri5, &[1e-6, 1e-8, 1e-10]));
    other.extend(adaptive(Method::Dop853, &[1e-6, 1e-8, 1e-10, 1e-12]));
    let mut spin = rk4(&[4e-2, 2e-2, 1e-2, 5e-3]);
    spin.extend(adaptive(Method::Dopri5, &[1e-4, 1e-5, 1e-6, 1e-8]));
    spin.extend(adaptive(
        Method::Dop853,
        &[1e-3, 1e-4, 1e-5, 1e-6, 1e-8, 1e-10],
    ));
    vec![
        Case {
            name: "torqued bus",
            model: "models/bus_4vscmg.toml",
            inputs: Some("benches/data/bus_4vscmg_torques.csv"),
            ladder: bus,
            metric: Metric::GimbalsAttitude,
        },
        Case {
            name: "flexible arrays",
            model: "models/bus_4vscmg_flex_arrays.toml",
            inputs: None,
            ladder: other.clone(),
            metric: Metric::GimbalsAttitude,
        },
        Case {
            name: "space robot",
            model: "models/space_robot.toml",
            inputs: Some("models/space_robot_joint_trajectory.csv"),
            ladder: other,
            metric: Metric::GimbalsAttitude,
        },
        Case {
            name: "spin-up",
            model: "models/spin_up.toml",
            inputs: None,
            ladder: spin,
            metric: Metric::Tip,
        },
    ]
}

/// The reference, its cross-check, and every setting of the ladder.
fn run_case(case: &Case) -> Vec<Point> {
    let (header, reference) = rows(case, with_setting(case, Method::Dop853, 1e-13));
    // Cross-check: RK4 at h and h/2, Richardson-extrapolated
    // (y_h/2 + (y_h/2 − y_h)/15), against the reference.
    let h = if case.metric == Metric::Tip {
        1e-3
    } else {
        2.5e-4
    };
    let (_, a) = rows(case, with_setting(case, Method::Rk4, h));
    let (_, b) = rows(case, with_setting(case, Method::Rk4, h / 2.0));
    let rich: Vec<Vec<f64>> = a
        .iter()
        .zip(&b)
        .map(|(ra, rb)| ra.iter().zip(rb).map(|(x, y)| y + (y - x) / 15.0).collect())
        .collect();
    let (cg, ca) = errors_of(case, &header, &rich, &reference);
    println!("\n### {}\n", case.name);
    let (e1, e2) = match case.metric {
        Metric::GimbalsAttitude => ("gimbal error [rad]", "attitude error [rad]"),
        Metric::Tip => ("tip error [m]", "–"),
    };
    println!(
        "reference DOP853 rtol 1e-13; RK4 {h:e}/{:e} s Richardson-extrapolated differs by {cg:.1e} ({e1}), {ca:.1e} ({e2})\n",
        h / 2.0
    );
    println!("| method | step / rtol | CPU [ms] | {e1} | {e2} |");
    println!("|---|---|---|---|---|");
    let runs = if case.name == "torqued bus" { 5 } else { 3 };
    let mut points = Vec::new();
    for &(m, v) in &case.ladder {
        let p = match measure(case, m, v, &reference, runs) {
            Ok(p) => p,
            Err(e) => {
                println!(
                    "| {} | {v:e} | failed: {} | | |",
                    m.name(),
                    e.replace('|', "/")
                );
                continue;
            }
        };
        println!(
            "| {} | {:e} | {:.1} | {:.1e} | {:.1e} |",
            m.name(),
            v,
            p.cpu * 1e3,
            p.gimbal,
            p.attitude
        );
        points.push(p);
    }
    points
}

/// The accuracy levels of the summary (gimbal-angle error, rad), with the
/// attitude error required 100× smaller (the goal's ratio).
const LEVELS: [f64; 4] = [1e-3, 1e-5, 1e-7, 1e-9];

/// The cheapest setting meeting each level.
fn cheapest(points: &[Point]) -> Vec<Option<Point>> {
    LEVELS
        .iter()
        .map(|&l| {
            points
                .iter()
                .filter(|p| p.gimbal <= l && p.attitude <= 0.01 * l)
                .min_by(|a, b| a.cpu.partial_cmp(&b.cpu).unwrap())
                .copied()
        })
        .collect()
}

fn print_cheapest(summary: &[(&str, Vec<Option<Point>>)]) {
    println!(
        "\n### Cheapest setting per accuracy level (gimbal error ≤ level, attitude ≤ level/100)\n"
    );
    let head: Vec<String> = LEVELS.iter().map(|l| format!("{l:e} rad")).collect();
    println!("| case | {} |", head.join(" | "));
    println!("|---|{}", "---|".repeat(LEVELS.len()));
    for (name, best) in summary {
        let cells: Vec<String> = best
            .iter()
            .map(|p| match p {
                Some(p) => format!("{} {:e} ({:.1} ms)", p.method.name(), p.value, p.cpu * 1e3),
                None => "—".into(),
            })
            .collect();
        println!("| {name} | {} |", cells.join(" | "));
    }
}

/// The spin-up's cheapest setting with the tip within 1e-6 m of the
/// reference over the rows, and its CPU per simulated second (issue #14:
/// ≤ 1 ms).
fn print_spin_up_cost(case: &Case, points: &[Point]) {
    let span = Model::from_file(&root().join(case.model))
        .map(|m| m.simulation.t_end - m.simulation.t_start)
        .unwrap();
    let best = points
        .iter()
        .filter(|p| p.gimbal <= 1e-6)
        .min_by(|a, b| a.cpu.partial_cmp(&b.cpu).unwrap());
    match best {
        Some(p) => println!(
            "\nspin-up, tip error ≤ 1e-6 m: cheapest {} {:e} ({:.1e} m), {:.1} ms CPU, {:.2} ms per simulated second",
            p.method.name(),
            p.value,
            p.gimbal,
            p.cpu * 1e3,
            p.cpu * 1e3 / span
        ),
        None => println!("\nspin-up: no setting of the ladder reaches 1e-6 m"),
    }
}

/// Floating-point operations of one derivative of the rigid bus
/// (`bus_4vscmg`: a free body, 6 hinge speeds, `nd` VSCMGs on rigid
/// points, every channel driven), which takes the rigid cluster's path
/// (`dynamics::cluster`, docs/derivation.md §15), counted from that code and
/// `system::state` with add, subtract, multiply, divide and square root one
/// operation each and `sin_cos` two (the libm call costs ~110 instructions:
/// counted as work the arithmetic needs, not as its cost). Building blocks:
/// dot3 5, cross 9, 3×3 matrix–vector 15, outer product 9, quaternion to
/// matrix 39, `q ⊗ [0, ω]/2` 24. (The general path's count was 3,489,
/// docs/solvers.md §7.) Returns the total and the parts.
fn bus_flops(nd: usize) -> (usize, Vec<(&'static str, usize)>) {
    // The rigid cluster's derivative (docs/derivation.md §15) as the bus
    // takes it: a free hinge with identity frames, decoupled (15.8), no
    // gravity, the origin load input zero (its terms skipped), every
    // channel torque-driven. Counted from `dynamics/cluster.rs` as
    // executed (a negation counts as one operation).
    // Eq. (15.1)–(15.2): C(q) 39; a_C^b = ω × (ω × r) 18.
    let body = 39 + 18;
    // Eq. (15.3)–(15.4) per device: sin_cos 2, axes 18, h 36, γ̇ ω × ĝ 12
    // (α^b = 0, so ĝ·(α^b + γ̇ ω × ĝ) = 0 is not formed), ŝ·acc 5, ḣ^b 34
    // and its sum 3, 𝒬_γ, 𝒬_Ω 8, the eliminated channels' torque 16,
    // I_red += κ ŝŝᵀ (lower triangle) 15, the back substitution (15.6) 18.
    let devices = nd * (2 + 18 + 36 + 12 + 5 + 34 + 3 + 8 + 16 + 15 + 18);
    // Eq. (15.5): τ_red (ω × I_C ω, the sums) 33; f_C = −m a_C 6.
    let forces = 33 + 6;
    // Eq. (15.8): c × F_O and τ_red − c × F_O 12, the 3 × 3 Cholesky and
    // solve 32, a = (f_C + F_O)/m − α × r and C a 33.
    let solve = 12 + 32 + 33;
    // Eq. (7.3), packed by `cluster::pack`: the quaternion rate
    // ½ q ⊗ [0, ω] 25, the motor power 4 per device (the free hinge has no
    // drive power).
    let state = 25 + 4 * nd;
    let parts = vec![
        ("kinematics, body (15.1)-(15.2)", body),
        ("devices (15.3)-(15.4), (15.6)", devices),
        ("forces (15.5)", forces),
        ("decoupled solve (15.8)", solve),
        ("state derivative (7.3)", state),
    ];
    (parts.iter().map(|p| p.1).sum(), parts)
}

/// The CPU's clock from `/proc/cpuinfo` (`cpu MHz` of the first core), if
/// it is there.
fn cpu_mhz() -> Option<f64> {
    let info = std::fs::read_to_string("/proc/cpuinfo").ok()?;
    info.lines()
        .find(|l| l.starts_with("cpu MHz"))?
        .split(':')
        .nth(1)?
        .trim()
        .parse()
        .ok()
}

/// The bus's derivative: its operation count ([`bus_flops`]), its time
/// (median of 15 batches) and the rate achieved.
fn bus_derivative_rate() {
    use gyroflex::system::{derivative, Inputs};
    let m = Model::from_file(&root().join("models/bus_4vscmg.toml")).unwrap();
    let x = gyroflex::system::State::initial(&m).x;
    let mut inputs = Inputs::new(&m);
    inputs.u_g_cmd.iter_mut().for_each(|v| *v = 0.01);
    inputs.u_s_cmd.iter_mut().for_each(|v| *v = 0.002);
    let mut dx = vec![0.0; x.len()];
    let mut ws = gyroflex::dynamics::Workspace::new(&m);
    let t = timing::time_per_call(|| {
        derivative(&mut ws, &m, &inputs, std::hint::black_box(&x), &mut dx).unwrap();
    });
    let (total, parts) = bus_flops(m.devices.len());
    println!("\n### The bus's derivative: arithmetic and rate\n");
    println!("| part | floating-point operations |");
    println!("|---|---|");
    for (name, f) in &parts {
        println!("| {name} | {f} |");
    }
    println!("| total | {total} |");
    let per_ns = total as f64 / (t * 1e9);
    println!(
        "\n{:.3} µs per derivative (the cluster's, median of 15 batches): {per_ns:.2} operations per ns",
        t * 1e6,
    );
    // Scalar peak: a Zen 2 core (this machine's EPYC) issues at most 4
    // scalar double operations per cycle (2 multiply/FMA and 2 add pipes);
    // straight-line dependent code reaches far less (the latencies).
    match cpu_mhz() {
        Some(mhz) => {
            let per_cycle = per_ns / (mhz * 1e-3);
            println!(
                "at the {mhz:.0} MHz of /proc/cpuinfo: {per_cycle:.2} operations per cycle, \
                 {:.0} % of the scalar peak of 4 per cycle",
                per_cycle / 4.0 * 100.0
            );
        }
        None => println!("(no `cpu MHz` in /proc/cpuinfo: the rate per cycle is not known)"),
    }
}

/// The goal: process CPU of `gyroflex simulate` on the torqued bus at the
/// cheapest setting meeting 1e-7 rad / 1e-9 rad (`best`, from the table)
/// and its neighbours, median of 11 child processes each; the start-up
/// alone (`gyroflex check`: loading, parsing and building the model), and
/// the derivative evaluations of the run.
fn process_goal(best: Option<Point>) {
    let exe = env!("CARGO_BIN_EXE_gyroflex");
    let model = root().join("models/bus_4vscmg.toml");
    let inputs = root().join("benches/data/bus_4vscmg_torques.csv");
    println!("\n### Goal: whole `gyroflex simulate` process, torqued bus, 20 s at 10 Hz\n");
    println!("| setting | process CPU [ms], median of 11 | real-time factor |");
    println!("|---|---|---|");
    let mut settings = vec![(Method::Dop853, 1e-10), (Method::Dop853, 2e-10)];
    if let Some(p) = best {
        settings.retain(|s| *s != (p.method, p.value));
        settings.insert(0, (p.method, p.value));
    }
    for (method, value) in settings {
        let out = std::env::temp_dir().join("gyroflex-accuracy-goal.csv");
        let cpu: Vec<f64> = (0..11)
            .map(|_| child_cpu(exe, &model, &inputs, method, value, &out))
            .collect();
        let m = median(cpu);
        println!(
            "| {} {value:e} | {:.1} | {:.0} |",
            method.name(),
            m * 1e3,
            20.0 / m
        );
    }
    let check: Vec<f64> = (0..11)
        .map(|_| {
            let before = children_cpu();
            let st = std::process::Command::new(exe)
                .arg("check")
                .arg(&model)
                .stdout(std::process::Stdio::null())
                .status()
                .unwrap();
            assert!(st.success());
            children_cpu() - before
        })
        .collect();
    println!(
        "\nstart-up alone (`gyroflex check`, median of 11): {:.2} ms",
        median(check) * 1e3
    );
    if let Some(p) = best {
        let n = evaluations(p.method, p.value);
        println!(
            "{} {:e}: {n} derivative evaluations over the run",
            p.method.name(),
            p.value
        );
    }
}

/// `cargo bench --bench accuracy -- goal-errors`: the goal setting's
/// (DOP853 at rtol 1e-10) gimbal and attitude errors against the converged
/// reference (DOP853 at 1e-13) and its derivative evaluations, without the
/// timings and the other cases (a few seconds).
fn goal_errors() {
    let case = &cases()[0];
    let (header, reference) = rows(case, with_setting(case, Method::Dop853, 1e-13));
    for value in [2e-10, 1e-10] {
        let (_, a) = rows(case, with_setting(case, Method::Dop853, value));
        let (eg, ea) = errors(&header, &a, &reference);
        let n = evaluations(Method::Dop853, value);
        println!(
            "torqued bus, dop853 {value:e}: gimbal error {eg:.2e} rad (goal 1e-7), attitude error {ea:.2e} rad (goal 1e-9), {n} derivative evaluations"
        );
    }
}

/// Derivative evaluations of the torqued bus's run at one setting: the
/// integrator's own steps to 20 s and the dense output of every 0.1 s row
/// (as `gyroflex simulate` takes them; the rows' output evaluation is not
/// counted).
fn evaluations(method: Method, value: f64) -> u64 {
    let case = &cases()[0];
    let mut sim = gyroflex::simulation::Simulation::new(with_setting(case, method, value));
    let i = sim.inputs_mut();
    i.u_g_cmd.iter_mut().for_each(|v| *v = 0.01);
    i.u_s_cmd.iter_mut().for_each(|v| *v = 0.002);
    let mut k = 1;
    while sim.state().t < 20.0 - 1e-12 {
        let t = sim.step_toward(20.0).unwrap();
        while k <= 200 && 0.1 * k as f64 <= t + 1e-12 {
            sim.at_dense_time(0.1 * k as f64, |_| ()).unwrap();
            k += 1;
        }
    }
    sim.derivative_evaluations()
}

/// CPU time [s] of the finished child processes so far.
fn children_cpu() -> f64 {
    let mut u: libc::rusage = unsafe { std::mem::zeroed() };
    unsafe { libc::getrusage(libc::RUSAGE_CHILDREN, &mut u) };
    let t = |v: libc::timeval| v.tv_sec as f64 + v.tv_usec as f64 * 1e-6;
    t(u.ru_utime) + t(u.ru_stime)
}

/// CPU time [s] of one `gyroflex simulate` child process.
fn child_cpu(exe: &str, model: &Path, inputs: &Path, method: Method, rtol: f64, out: &Path) -> f64 {
    let (rtol, atol) = (format!("{rtol:e}"), format!("{:e}", rtol * 1e-3));
    let before = children_cpu();
    let status = std::process::Command::new(exe)
        .args([
            "simulate",
            "-q",
            "--method",
            method.name(),
            "--rtol",
            &rtol,
            "--atol",
            &atol,
        ])
        .arg(model)
        .arg("--input")
        .arg(inputs)
        .arg("-o")
        .arg(out)
        .status()
        .unwrap();
    assert!(status.success());
    children_cpu() - before
}

/// The log–log work–precision plot: one panel per case, gimbal-angle error
/// against CPU time, one line per method.
fn svg(series: &[(&str, Vec<Point>)]) -> String {
    let (pw, ph, m) = (360.0, 300.0, 50.0);
    let w = pw * series.len() as f64;
    let mut o = format!(
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{ph}" viewBox="0 0 {w} {ph}" font-family="sans-serif" font-size="11">"#
    );
    o.push_str(r#"<rect width="100%" height="100%" fill="white"/>"#);
    let colours = [
        (Method::Rk4, "#1f77b4"),
        (Method::Dopri5, "#2ca02c"),
        (Method::Dop853, "#d62728"),
    ];
    for (k, (name, points)) in series.iter().enumerate() {
        let x0 = k as f64 * pw;
        let finite: Vec<&Point> = points.iter().filter(|p| p.gimbal > 0.0).collect();
        let lx = |c: f64| c.log10();
        let (xmin, xmax) = bounds(finite.iter().map(|p| lx(p.cpu * 1e3)));
        let (ymin, ymax) = bounds(finite.iter().map(|p| p.gimbal.log10()));
        let px = |v: f64| x0 + m + (v - xmin) / (xmax - xmin) * (pw - 1.5 * m);
        let py = |v: f64| ph - m - (v - ymin) / (ymax - ymin) * (ph - 1.8 * m);
        o.push_str(&format!(
            r#"<rect x="{}" y="{}" width="{}" height="{}" fill="none" stroke="black"/><text x="{}" y="18" text-anchor="middle" font-size="13">{name}</text>"#,
            x0 + m, 0.8 * m, pw - 1.5 * m, ph - 1.8 * m, x0 + m + 0.5 * (pw - 1.5 * m)
        ));
        for e in (xmin.floor() as i32)..=(xmax.ceil() as i32) {
            let v = e as f64;
            if v >= xmin && v <= xmax {
                o.push_str(&format!(
                    r#"<text x="{}" y="{}" text-anchor="middle">1e{e}</text>"#,
                    px(v),
                    ph - m + 14.0
                ));
            }
        }
        for e in (ymin.floor() as i32)..=(ymax.ceil() as i32) {
            let v = e as f64;
            if v >= ymin && v <= ymax {
                o.push_str(&format!(
                    r#"<text x="{}" y="{}" text-anchor="end">1e{e}</text>"#,
                    x0 + m - 4.0,
                    py(v) + 4.0
                ));
            }
        }
        o.push_str(&format!(
            r#"<text x="{}" y="{}" text-anchor="middle">CPU per run [ms]</text>"#,
            x0 + m + 0.5 * (pw - 1.5 * m),
            ph - 12.0
        ));
        if k == 0 {
            o.push_str(&format!(r#"<text x="12" y="{}" transform="rotate(-90 12 {})" text-anchor="middle">max error: gimbal angle [rad], spin-up tip [m]</text>"#, ph / 2.0, ph / 2.0));
        }
        for (j, &(method, colour)) in colours.iter().enumerate() {
            let pts: Vec<String> = finite
                .iter()
                .filter(|p| p.method == method)
                .map(|p| format!("{:.1},{:.1}", px(lx(p.cpu * 1e3)), py(p.gimbal.log10())))
                .collect();
            o.push_str(&format!(
                r#"<polyline fill="none" stroke="{colour}" stroke-width="1.5" points="{}"/>"#,
                pts.join(" ")
            ));
            for p in &pts {
                let (x, y) = p.split_once(',').unwrap();
                o.push_str(&format!(
                    r#"<circle cx="{x}" cy="{y}" r="2.5" fill="{colour}"/>"#
                ));
            }
            o.push_str(&format!(
                r#"<text x="{}" y="{}" fill="{colour}">{}</text>"#,
                x0 + pw - 0.5 * m - 45.0,
                0.8 * m + 14.0 + 13.0 * j as f64,
                method.name()
            ));
        }
    }
    o.push_str("</svg>\n");
    o
}

fn bounds(v: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = v.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
        (a.min(x), b.max(x))
    });
    (lo - 0.1, hi + 0.1)
}
