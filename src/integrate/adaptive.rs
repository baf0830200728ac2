//! The adaptive driver shared by the embedded Dormand–Prince pairs
//! (docs/solvers.md §2–§5): step-size control, FSAL reuse, the compensated
//! state update, the projection after a step and the dense output of the
//! last step.

use super::compensated::add_step;
use super::tableau::{combination, eval_stages, Tableau};
use super::weights::ErrorWeights;
use super::{at, OdeSystem, StepError};

/// Settings of the adaptive integrator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerances {
    pub rtol: f64,
    pub atol: f64,
    pub h_max: f64,
    pub h_min: f64,
}

/// An embedded pair with a dense output: its tableau and the formulas that
/// differ between pairs.
pub trait Pair: Clone + std::fmt::Debug {
    /// Every stage: the main stages `0..MAIN`, then the FSAL stage `FSAL`
    /// (`f(t + h, y_new)`), then the extra stages of the dense output.
    const TABLEAU: Tableau;
    /// The stages of a step attempt.
    const MAIN: usize;
    /// The stage holding `f(t + h, y_new)` after an accepted step; inside
    /// `0..MAIN` when the pair evaluates it as part of the attempt.
    const FSAL: usize;
    /// Order of the error estimate plus one: the step factor is
    /// `0.9 err^(−1/EXPONENT_DENOMINATOR)`, eq. (S3).
    const EXPONENT_DENOMINATOR: f64;
    /// Limits of the step-size factor, eq. (S3).
    const FACTOR_RANGE: (f64, f64);
    /// Number of coefficient vectors of the dense output.
    const DENSE_TERMS: usize;

    /// The error norm of an attempt (eq. (S5) for DOPRI5, (S5') for DOP853);
    /// `dir` is `Σ b_j k_j` (the step's direction), `e` and `e2` are
    /// scratch.
    #[allow(clippy::too_many_arguments)]
    fn error(
        w: &ErrorWeights,
        tol: &Tolerances,
        h: f64,
        y: &[f64],
        y_new: &[f64],
        k: &[Vec<f64>],
        dir: &[f64],
        e: &mut [f64],
        e2: &mut [f64],
    ) -> f64;

    /// The dense-output coefficients from the stages of the last step
    /// (every stage, including the dense ones, evaluated).
    fn dense_coefficients(h: f64, y: &[f64], y_new: &[f64], k: &[Vec<f64>], r: &mut [Vec<f64>]);

    /// The dense output at `θ = (t − t_a)/h ∈ [0, 1]`.
    fn interpolate(theta: f64, r: &[Vec<f64>], out: &mut [f64]);
}

/// Where the derivative at the current state is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum First {
    /// Not evaluated (the state or the inputs changed).
    Missing,
    /// In stage 0.
    Ready,
    /// In the FSAL stage of the last step (moved at the next attempt, so
    /// that the dense output of the last step can still use stage 0).
    InFsal,
}

/// Buffers and step-size memory of one adaptive integrator.
#[derive(Debug, Clone)]
pub struct Adaptive<P: Pair> {
    k: Vec<Vec<f64>>,
    y: Vec<f64>,
    y_new: Vec<f64>,
    carry: Vec<f64>,
    carry_new: Vec<f64>,
    dir: Vec<f64>,
    tmp: Vec<f64>,
    e2: Vec<f64>,
    dense: Vec<Vec<f64>>,
    weights: ErrorWeights,
    first: First,
    /// The last accepted step: its start and length.
    last_t: f64,
    last_h: f64,
    /// Whether `dense` holds the last step's coefficients.
    dense_ready: bool,
    /// The time the last step reached, and the round-off its sum `t + h`
    /// dropped (compensated like the state, eq. (S6), so that 10^6 steps
    /// do not shift the time by 10^6 ulps).
    t_reached: f64,
    t_carry: f64,
    /// The step size to try next.
    pub h: f64,
    pub accepted: u64,
    pub rejected: u64,
    /// Evaluations of the derivative since creation.
    pub evaluations: u64,
    pair: std::marker::PhantomData<P>,
}

impl<P: Pair> Adaptive<P> {
    pub fn new(n: usize, h0: f64) -> Self {
        let v = || vec![0.0; n];
        Self {
            k: (0..P::TABLEAU.c.len()).map(|_| v()).collect(),
            y: v(),
            y_new: v(),
            carry: v(),
            carry_new: v(),
            dir: v(),
            tmp: v(),
            e2: v(),
            dense: (0..P::DENSE_TERMS).map(|_| v()).collect(),
            weights: ErrorWeights::uniform(n),
            first: First::Missing,
            last_t: 0.0,
            last_h: 0.0,
            dense_ready: false,
            t_reached: f64::NAN,
            t_carry: 0.0,
            h: h0,
            accepted: 0,
            rejected: 0,
            evaluations: 0,
            pair: std::marker::PhantomData,
        }
    }

    /// The per-group weights of the error norm (eq. (S4)).
    pub fn set_weights(&mut self, w: ErrorWeights) {
        assert_eq!(w.len(), self.y.len(), "one weight per state component");
        self.weights = w;
    }

    /// Drops the carried round-off of the compensated update (S6).
    pub fn reset_carry(&mut self) {
        self.carry.iter_mut().for_each(|c| *c = 0.0);
    }

    /// Forget the stored derivative and the carried round-off (after the
    /// state or inputs changed).
    pub fn invalidate(&mut self) {
        self.first = First::Missing;
        self.dense_ready = false;
        self.carry.iter_mut().for_each(|c| *c = 0.0);
    }

    /// The last accepted step `(t_a, h)`.
    pub fn last_step(&self) -> (f64, f64) {
        (self.last_t, self.last_h)
    }

    /// Stage 0 holds `f(t, x)`.
    fn ensure_first<S: OdeSystem>(
        &mut self,
        sys: &mut S,
        t: f64,
        x: &[f64],
    ) -> Result<(), StepError<S::Error>> {
        match self.first {
            First::Ready => {}
            First::InFsal => self.k.swap(0, P::FSAL),
            First::Missing => {
                self.evaluations += 1;
                sys.derivative(t, x, &mut self.k[0]).map_err(at(t))?;
            }
        }
        self.first = First::Ready;
        Ok(())
    }

    /// One accepted step from `(t, x)` toward `t_stop`, never beyond it
    /// (the last one clipped to end on it exactly); retries rejected
    /// attempts with a shorter step. Returns the time reached; `x` is the
    /// state there. The dense output of this step is available through
    /// [`Adaptive::interpolate`] until the next step.
    pub fn step<S: OdeSystem>(
        &mut self,
        sys: &mut S,
        tol: &Tolerances,
        t: f64,
        t_stop: f64,
        x: &mut [f64],
    ) -> Result<f64, StepError<S::Error>> {
        self.ensure_first(sys, t, x)?;
        self.dense_ready = false;
        let mut rejected_here = false;
        // The time is `t + t_off`, `t_off` the carried round-off.
        let t_off = if t == self.t_reached {
            self.t_carry
        } else {
            0.0
        };
        loop {
            let mut h = self.h.min(tol.h_max).max(tol.h_min);
            let last = t + h >= t_stop - 1e-13 * t_stop.abs().max(1.0);
            if last {
                h = (t_stop - t) - t_off;
            }
            // A step below the resolution of t is a failure, not a hang.
            if t + h == t {
                return Err(StepError::StepTooSmall { t, h });
            }
            let err = self.attempt(sys, tol, t, h, x)?;
            // Step-size factor, eq. (S3).
            let (lo, hi) = P::FACTOR_RANGE;
            let fac = if err == 0.0 {
                hi
            } else {
                (0.9 * err.powf(-1.0 / P::EXPONENT_DENOMINATOR)).clamp(lo, hi)
            };
            if err <= 1.0 {
                self.accept(sys, t, h, x)?;
                // Keep the natural step for the next call, not the clipped
                // one; no growth right after a rejection.
                let fac = if rejected_here { fac.min(1.0) } else { fac };
                if !last || fac < 1.0 {
                    self.h = h * fac;
                }
                let (t_new, carry) = if last {
                    (t_stop, 0.0)
                } else {
                    let inc = h + t_off;
                    let sum = t + inc;
                    (sum, inc - (sum - t))
                };
                self.t_reached = t_new;
                self.t_carry = carry;
                return Ok(t_new);
            }
            self.rejected += 1;
            rejected_here = true;
            self.h = h * fac.min(1.0);
            if h <= tol.h_min {
                return Err(StepError::StepTooSmall { t, h });
            }
        }
    }

    /// Evaluates the main stages of a step of `h` and returns its error
    /// norm; `y_new`, `carry_new` hold the compensated new state (S6).
    fn attempt<S: OdeSystem>(
        &mut self,
        sys: &mut S,
        tol: &Tolerances,
        t: f64,
        h: f64,
        x: &[f64],
    ) -> Result<f64, StepError<S::Error>> {
        self.y.copy_from_slice(x);
        let evaluations = &mut self.evaluations;
        let mut f = |s: f64, xs: &[f64], dx: &mut [f64]| {
            *evaluations += 1;
            sys.derivative(s, xs, dx)
        };
        let tab = &P::TABLEAU;
        eval_stages(
            &mut f,
            tab,
            1..P::MAIN,
            (t, h),
            &self.y,
            &mut self.k,
            &mut self.tmp,
        )
        .map_err(at(t))?;
        combination(tab.b, &self.k, &mut self.dir);
        add_step(
            &self.y,
            &self.carry,
            h,
            &self.dir,
            &mut self.y_new,
            &mut self.carry_new,
        );
        Ok(P::error(
            &self.weights,
            tol,
            h,
            &self.y,
            &self.y_new,
            &self.k,
            &self.dir,
            &mut self.tmp,
            &mut self.e2,
        ))
    }

    /// Takes the attempted step: the FSAL stage, the new state, its
    /// projection.
    fn accept<S: OdeSystem>(
        &mut self,
        sys: &mut S,
        t: f64,
        h: f64,
        x: &mut [f64],
    ) -> Result<(), StepError<S::Error>> {
        if P::FSAL >= P::MAIN {
            self.evaluations += 1;
            sys.derivative(t + h, &self.y_new, &mut self.k[P::FSAL])
                .map_err(at(t))?;
        }
        x.copy_from_slice(&self.y_new);
        std::mem::swap(&mut self.carry, &mut self.carry_new);
        self.first = First::InFsal;
        if sys.project(x) {
            // The projected state has another derivative, and the carried
            // round-off belongs to the state before the projection.
            self.first = First::Missing;
            self.carry.iter_mut().for_each(|c| *c = 0.0);
        }
        self.accepted += 1;
        self.last_t = t;
        self.last_h = h;
        Ok(())
    }

    /// Evaluates the extra stages of the dense output of the last step
    /// (once per step; none for DOPRI5).
    pub fn prepare_dense<S: OdeSystem>(&mut self, sys: &mut S) -> Result<(), StepError<S::Error>> {
        if self.dense_ready {
            return Ok(());
        }
        let (t, h) = (self.last_t, self.last_h);
        let evaluations = &mut self.evaluations;
        let mut f = |s: f64, xs: &[f64], dx: &mut [f64]| {
            *evaluations += 1;
            sys.derivative(s, xs, dx)
        };
        let stages = P::FSAL + 1..P::TABLEAU.c.len();
        eval_stages(
            &mut f,
            &P::TABLEAU,
            stages,
            (t, h),
            &self.y,
            &mut self.k,
            &mut self.tmp,
        )
        .map_err(at(t))?;
        P::dense_coefficients(h, &self.y, &self.y_new, &self.k, &mut self.dense);
        self.dense_ready = true;
        Ok(())
    }

    /// The state at `t` inside the last step, from its dense output
    /// (call [`Adaptive::prepare_dense`] first).
    pub fn interpolate(&self, t: f64, out: &mut [f64]) {
        debug_assert!(self.dense_ready, "prepare_dense before interpolate");
        let theta = if self.last_h > 0.0 {
            ((t - self.last_t) / self.last_h).clamp(0.0, 1.0)
        } else {
            1.0
        };
        P::interpolate(theta, &self.dense, out);
    }

    /// Integrates from `t0` to exactly `t1`, adapting the step to `tol`.
    pub fn integrate<S: OdeSystem>(
        &mut self,
        sys: &mut S,
        tol: &Tolerances,
        t0: f64,
        t1: f64,
        x: &mut [f64],
    ) -> Result<(), StepError<S::Error>> {
        let mut t = t0;
        let span = t1 - t0;
        let mut steps = 0u64;
        while t1 - t > 1e-13 * span.abs().max(t1.abs()) {
            steps += 1;
            if steps > super::MAX_STEPS_PER_CALL {
                return Err(StepError::TooManySteps {
                    t,
                    steps: steps as f64,
                });
            }
            t = self.step(sys, tol, t, t1, x)?;
        }
        Ok(())
    }
}
