//! Classical fourth-order Runge–Kutta with a fixed step, eq. (9.1).

use super::{OdeSystem, StepError};

/// Buffers of one RK4 integrator.
#[derive(Debug, Clone)]
pub struct Rk4 {
    k1: Vec<f64>,
    k2: Vec<f64>,
    k3: Vec<f64>,
    k4: Vec<f64>,
    tmp: Vec<f64>,
}

impl Rk4 {
    pub fn new(n: usize) -> Self {
        Self {
            k1: vec![0.0; n],
            k2: vec![0.0; n],
            k3: vec![0.0; n],
            k4: vec![0.0; n],
            tmp: vec![0.0; n],
        }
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
        sys.derivative(t, x, &mut self.k1)
            .map_err(|error| StepError::Dynamics { t, error })?;
        for i in 0..n {
            self.tmp[i] = x[i] + 0.5 * h * self.k1[i];
        }
        sys.derivative(t + 0.5 * h, &self.tmp, &mut self.k2)
            .map_err(|error| StepError::Dynamics { t, error })?;
        for i in 0..n {
            self.tmp[i] = x[i] + 0.5 * h * self.k2[i];
        }
        sys.derivative(t + 0.5 * h, &self.tmp, &mut self.k3)
            .map_err(|error| StepError::Dynamics { t, error })?;
        for i in 0..n {
            self.tmp[i] = x[i] + h * self.k3[i];
        }
        sys.derivative(t + h, &self.tmp, &mut self.k4)
            .map_err(|error| StepError::Dynamics { t, error })?;
        let h6 = h / 6.0;
        for i in 0..n {
            x[i] += h6 * (self.k1[i] + 2.0 * (self.k2[i] + self.k3[i]) + self.k4[i]);
        }
        sys.project(x);
        Ok(())
    }

    /// Integrates from `t0` to `t1` exactly, in `ceil((t1 − t0)/h_max)` equal
    /// steps (so that the end point is hit without a sliver step).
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
        // A span within 1e-9 relative of a whole number of steps takes that
        // number (communication points are compared with a tolerance).
        let ratio = span / h_max;
        let n = if (ratio - ratio.round()).abs() < 1e-9 * ratio.max(1.0) {
            ratio.round().max(1.0)
        } else {
            ratio.ceil()
        };
        if n.is_nan() || n > super::MAX_STEPS_PER_CALL as f64 {
            return Err(StepError::TooManySteps { t: t0, steps: n });
        }
        let n = n as usize;
        let h = span / n as f64;
        for k in 0..n {
            let t = t0 + k as f64 * h;
            self.step(sys, t, x, h)?;
        }
        Ok(())
    }
}
