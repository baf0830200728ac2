//! What `gyroflex simulate` tells on stderr besides warnings and errors: a
//! progress line on a terminal, redrawn a few times a second, and one
//! summary line at the end (docs/user-guide.md §1).

use std::io::Write;
use std::time::{Duration, Instant};

/// What a finished run wrote.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunSummary {
    pub rows: u64,
    pub t_start: f64,
    pub t_end: f64,
    /// The largest relative drift of the angular momentum and of the
    /// energy balance `E − W_motor − W_ext` over the run (`None` where the
    /// run does not conserve it: an external load acted, for `H`; a damper
    /// or hinge actuator, for the balance).
    pub drift: [Option<f64>; 2],
    /// The cost of the run: evaluations of the state derivative, accepted
    /// and rejected integrator steps (docs/solvers.md §8: the
    /// load-independent measure beside the CPU time).
    pub evaluations: u64,
    pub steps: u64,
    pub rejected: u64,
}

/// Where a run is, given to the progress callback after every row.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Progress {
    pub t: f64,
    pub t_start: f64,
    pub t_end: f64,
    pub rows: u64,
}

/// How often the progress line is redrawn at most.
pub const REDRAW: Duration = Duration::from_millis(250);

/// CPU time (user + system) of this process so far.
pub fn cpu_time() -> Duration {
    // SAFETY: `getrusage` writes the `rusage` it is given and nothing else;
    // a zeroed `rusage` is a valid value of that plain C struct.
    let mut u: libc::rusage = unsafe { std::mem::zeroed() };
    if unsafe { libc::getrusage(libc::RUSAGE_SELF, &mut u) } != 0 {
        return Duration::ZERO;
    }
    let tv =
        |t: libc::timeval| Duration::new(t.tv_sec.max(0) as u64, (t.tv_usec.max(0) as u32) * 1000);
    tv(u.ru_utime) + tv(u.ru_stime)
}

/// A duration in seconds, short: `0.042 s`, `12.3 s`, `4 min 05 s`.
pub fn seconds(s: f64) -> String {
    if !s.is_finite() {
        "?".into()
    } else if s < 1.0 {
        format!("{s:.3} s")
    } else if s < 100.0 {
        format!("{s:.1} s")
    } else {
        let m = (s / 60.0).floor();
        format!("{m:.0} min {:02.0} s", s - 60.0 * m)
    }
}

/// A real-time factor: `166×`, `2.5×`, `0.031×`.
pub fn factor(x: f64) -> String {
    if !x.is_finite() {
        "∞×".into()
    } else if x >= 10.0 {
        format!("{x:.0}×")
    } else if x >= 0.1 {
        format!("{x:.2}×")
    } else {
        format!("{x:.2e}×")
    }
}

/// The text of the progress line at `p`, `elapsed` after the start.
pub fn progress_text(p: &Progress, elapsed: Duration) -> String {
    let done = p.t - p.t_start;
    let span = p.t_end - p.t_start;
    let wall = elapsed.as_secs_f64();
    let speed = done / wall;
    let eta = (span - done) / speed;
    format!(
        "simulating: t = {:.3} / {} s ({:.0} %), {} real time, ETA {}",
        p.t,
        p.t_end,
        100.0 * done / span,
        factor(speed),
        if done > 0.0 { seconds(eta) } else { "?".into() }
    )
}

/// The progress line on stderr: drawn only when `shown` (stderr is a
/// terminal and not `--quiet`), at most every [`REDRAW`].
pub struct ProgressLine {
    shown: bool,
    start: Instant,
    last: Option<Instant>,
    drawn: bool,
}

impl ProgressLine {
    pub fn new(shown: bool) -> Self {
        ProgressLine {
            shown,
            start: Instant::now(),
            last: None,
            drawn: false,
        }
    }

    /// Redraws the line at `p` if the last drawing (or the start) is older
    /// than [`REDRAW`]: a run shorter than that shows no line.
    pub fn update(&mut self, p: &Progress) {
        if !self.shown {
            return;
        }
        let now = Instant::now();
        if now - self.last.unwrap_or(self.start) < REDRAW {
            return;
        }
        self.last = Some(now);
        let mut e = std::io::stderr().lock();
        let _ = write!(e, "\r\x1b[K{}", progress_text(p, now - self.start));
        let _ = e.flush();
        self.drawn = true;
    }

    /// Erases the line (before a warning, the summary or an error).
    pub fn clear(&mut self) {
        if self.drawn {
            let mut e = std::io::stderr().lock();
            let _ = write!(e, "\r\x1b[K");
            let _ = e.flush();
            self.drawn = false;
        }
    }
}

fn drift_text(d: Option<f64>) -> String {
    d.map_or_else(|| "n/a (not conserved)".into(), |x| format!("{x:.1e}"))
}

/// The summary line: where the rows went, how many, the simulated span,
/// the CPU time, the real-time factor and the largest drifts.
pub fn summary_text(dest: &str, s: &RunSummary, cpu: Duration) -> String {
    let span = s.t_end - s.t_start;
    let cpu = cpu.as_secs_f64();
    format!(
        "wrote {dest}: {} rows, t = {} .. {} s ({span} s simulated), CPU {}, real-time factor {}, \
         {} derivative evaluations, {} steps ({} rejected), \
         drift |ΔH|/|H| {}, energy balance |Δ(E − W_motor − W_ext)|/E {}",
        s.rows,
        s.t_start,
        s.t_end,
        seconds(cpu),
        factor(span / cpu),
        s.evaluations,
        s.steps,
        s.rejected,
        drift_text(s.drift[0]),
        drift_text(s.drift[1]),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn progress_text_has_time_speed_and_eta() {
        let p = Progress {
            t: 5.0,
            t_start: 0.0,
            t_end: 20.0,
            rows: 51,
        };
        let s = progress_text(&p, Duration::from_secs(1));
        assert!(s.contains("t = 5.000 / 20 s (25 %)"), "{s}");
        assert!(s.contains("5.00× real time"), "{s}");
        assert!(s.contains("ETA 3.0 s"), "{s}");
    }

    #[test]
    fn summary_text_names_every_field() {
        let s = RunSummary {
            rows: 201,
            t_start: 0.0,
            t_end: 20.0,
            drift: [Some(3.2e-12), None],
            evaluations: 1234,
            steps: 200,
            rejected: 3,
        };
        let t = summary_text("out.csv", &s, Duration::from_millis(125));
        assert!(
            t.starts_with("wrote out.csv: 201 rows, t = 0 .. 20 s"),
            "{t}"
        );
        assert!(t.contains("CPU 0.125 s, real-time factor 160×"), "{t}");
        assert!(t.contains("|ΔH|/|H| 3.2e-12"), "{t}");
        assert!(
            t.contains("1234 derivative evaluations, 200 steps (3 rejected)"),
            "{t}"
        );
        assert!(
            t.contains("|Δ(E − W_motor − W_ext)|/E n/a (not conserved)"),
            "{t}"
        );
    }

    #[test]
    fn durations_and_factors_read_well() {
        assert_eq!(seconds(0.0421), "0.042 s");
        assert_eq!(seconds(245.0), "4 min 05 s");
        assert_eq!(factor(0.05), "5.00e-2×");
        assert!(cpu_time() > Duration::ZERO);
    }
}
