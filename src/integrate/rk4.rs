//! Classical fourth-order Runge–Kutta with a fixed step, eq. (9.1), with
//! the compensated state update (docs/solvers.md §4) and a cubic Hermite
//! dense output (docs/solvers.md §2, eq. (S2'')).
//!
//! The step is the one asked for: an interval that is not a whole number
//! of steps ends with one shorter step (docs/solvers.md §1), which
//! [`Rk4::shortened`] records.

use super::compensated::add_step;
use super::{at, OdeSystem, StepError};

/// Buffers of one RK4 integrator.
#[derive(Debug, Clone)]
pub struct Rk4 {
    k1: Vec<f64>,
    k2: Vec<f64>,
    k3: Vec<f64>,
    k4: Vec<f64>,
    tmp: Vec<f64>,
    dir: Vec<f64>,
    y: Vec<f64>,
    carry: Vec<f64>,
    carry_new: Vec<f64>,
    /// `f` at the end of the last step (the next step's `k1`).
    f_end: Vec<f64>,
    /// Whether `k1` holds `f(t, x)` of the current state.
    k1_valid: bool,
    last_t: f64,
    last_h: f64,
    /// The first shortened last step of an interval: `(t, h)`.
    pub shortened: Option<(f64, f64)>,
    /// The step grid `origin + k h` of [`Rk4::next_step`], and the time its
    /// last step reached (a step from elsewhere starts a new grid).
    grid_origin: f64,
    grid_steps: f64,
    grid_end: f64,
    /// Evaluations of the derivative since creation.
    pub evaluations: u64,
    /// Steps taken since creation.
    pub steps: u64,
}

impl Rk4 {
    pub fn new(n: usize) -> Self {
        let v = || vec![0.0; n];
        Self {
            k1: v(),
            k2: v(),
            k3: v(),
            k4: v(),
            tmp: v(),
            dir: v(),
            y: v(),
            carry: v(),
            carry_new: v(),
            f_end: v(),
            k1_valid: false,
            last_t: 0.0,
            last_h: 0.0,
            shortened: None,
            grid_origin: 0.0,
            grid_steps: 0.0,
            grid_end: f64::NAN,
            evaluations: 0,
            steps: 0,
        }
    }

    /// Drops the carried round-off of the compensated update (S6).
    pub fn reset_carry(&mut self) {
        self.carry.iter_mut().for_each(|c| *c = 0.0);
    }

    /// Forget the stored derivative and the carried round-off (the state or
    /// the inputs changed).
    pub fn invalidate(&mut self) {
        self.k1_valid = false;
        self.carry.iter_mut().for_each(|c| *c = 0.0);
    }

    /// One step of size `h` from `(t, x)`; `x` is replaced by the new state.
    pub fn step<S: OdeSystem>(
        &mut self,
        sys: &mut S,
        t: f64,
        x: &mut [f64],
        h: f64,
    ) -> Result<(), StepError<S::Error>> {
        let n = x.len();
        if !self.k1_valid {
            self.evaluations += 1;
            sys.derivative(t, x, &mut self.k1).map_err(at(t))?;
        }
        self.k1_valid = false;
        self.y.copy_from_slice(x);
        for i in 0..n {
            self.tmp[i] = x[i] + 0.5 * h * self.k1[i];
        }
        sys.derivative(t + 0.5 * h, &self.tmp, &mut self.k2)
            .map_err(at(t))?;
        for i in 0..n {
            self.tmp[i] = x[i] + 0.5 * h * self.k2[i];
        }
        sys.derivative(t + 0.5 * h, &self.tmp, &mut self.k3)
            .map_err(at(t))?;
        for i in 0..n {
            self.tmp[i] = x[i] + h * self.k3[i];
        }
        sys.derivative(t + h, &self.tmp, &mut self.k4)
            .map_err(at(t))?;
        self.evaluations += 3;
        self.steps += 1;
        for i in 0..n {
            self.dir[i] = (self.k1[i] + 2.0 * (self.k2[i] + self.k3[i]) + self.k4[i]) / 6.0;
        }
        add_step(&self.y, &self.carry, h, &self.dir, x, &mut self.carry_new);
        std::mem::swap(&mut self.carry, &mut self.carry_new);
        if sys.project(x) {
            self.carry.iter_mut().for_each(|c| *c = 0.0);
        }
        self.last_t = t;
        self.last_h = h;
        Ok(())
    }

    /// The next step from `t` toward `t_stop` with the fixed step `h`, as
    /// `(length, end time)`: the ends lie on the grid `t_a + k h` from the
    /// time `t_a` where the stepping started (so they do not drift by
    /// accumulated round-off); the step that would pass `t_stop` is
    /// shortened to end on it, and recorded in [`Rk4::shortened`] unless
    /// within 1e-9 h of a whole step.
    pub fn next_step(&mut self, t: f64, t_stop: f64, h: f64) -> (f64, f64) {
        if t != self.grid_end {
            self.grid_origin = t;
            self.grid_steps = 0.0;
        }
        let candidate = self.grid_origin + (self.grid_steps + 1.0) * h;
        let (len, end) = if candidate >= t_stop - 1e-9 * h {
            let rest = t_stop - t;
            if rest < h * (1.0 - 1e-9) && self.shortened.is_none() {
                self.shortened = Some((t, rest));
            }
            (rest, t_stop)
        } else {
            self.grid_steps += 1.0;
            (candidate - t, candidate)
        };
        self.grid_end = end;
        (len, end)
    }

    /// Integrates from `t0` to `t1` exactly in steps of `h_max`, the last
    /// one shortened to end on `t1` (a span within 1e-9 of a whole number
    /// of steps takes that number).
    pub fn integrate<S: OdeSystem>(
        &mut self,
        sys: &mut S,
        t0: f64,
        t1: f64,
        x: &mut [f64],
        h_max: f64,
    ) -> Result<(), StepError<S::Error>> {
        let span = t1 - t0;
        if span <= 0.0 {
            return Ok(());
        }
        let n = (span / h_max * (1.0 - 1e-9)).ceil();
        if n.is_nan() || n > super::MAX_STEPS_PER_CALL as f64 {
            return Err(StepError::TooManySteps { t: t0, steps: n });
        }
        // Each call starts its own grid at t0, so that a call's steps do not
        // depend on the calls before it (snapshots restore bit for bit).
        self.grid_end = f64::NAN;
        let mut t = t0;
        while t < t1 {
            let (h, end) = self.next_step(t, t1, h_max);
            self.step(sys, t, x, h)?;
            t = end;
        }
        Ok(())
    }

    /// Evaluates `f` at the end of the last step for the dense output; it
    /// is also the next step's `k1`.
    pub fn prepare_dense<S: OdeSystem>(
        &mut self,
        sys: &mut S,
        x: &[f64],
    ) -> Result<(), StepError<S::Error>> {
        if self.k1_valid {
            return Ok(());
        }
        let t = self.last_t + self.last_h;
        self.evaluations += 1;
        sys.derivative(t, x, &mut self.f_end).map_err(at(t))?;
        // k1 still holds f at the step's start until it is swapped in.
        std::mem::swap(&mut self.f_end, &mut self.k1);
        self.k1_valid = true;
        Ok(())
    }

    /// The cubic Hermite interpolant of the last step at `t` (eq. (S2''))
    /// from the start `(y, f_a)` and end `(x, f_b)`; call
    /// [`Rk4::prepare_dense`] first.
    pub fn interpolate(&self, t: f64, x: &[f64], out: &mut [f64]) {
        let h = self.last_h;
        let s = if h > 0.0 {
            ((t - self.last_t) / h).clamp(0.0, 1.0)
        } else {
            1.0
        };
        // After prepare_dense, f_end holds f_a and k1 holds f_b.
        let (fa, fb) = (&self.f_end, &self.k1);
        let h00 = (1.0 + 2.0 * s) * (1.0 - s) * (1.0 - s);
        let h10 = s * (1.0 - s) * (1.0 - s);
        let h01 = s * s * (3.0 - 2.0 * s);
        let h11 = s * s * (s - 1.0);
        for i in 0..out.len() {
            out[i] = h00 * self.y[i] + h * h10 * fa[i] + h01 * x[i] + h * h11 * fb[i];
        }
    }
}
