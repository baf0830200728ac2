//! Adaptive Dormand–Prince 5(4) with the error control of Hairer, Nørsett and
//! Wanner, *Solving ODEs I*, §II.4 (eq. (9.2)–(9.3)); the fifth-order
//! solution is propagated (local extrapolation).

use super::{OdeSystem, StepError};

const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const A71: f64 = 35.0 / 384.0;
const A73: f64 = 500.0 / 1113.0;
const A74: f64 = 125.0 / 192.0;
const A75: f64 = -2187.0 / 6784.0;
const A76: f64 = 11.0 / 84.0;
// Error coefficients: b(5) − b(4).
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;

/// Settings of the adaptive integrator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerances {
    pub rtol: f64,
    pub atol: f64,
    pub h_max: f64,
    pub h_min: f64,
}

/// Buffers and step-size memory of one DOPRI5 integrator.
#[derive(Debug, Clone)]
pub struct Dopri5 {
    k: [Vec<f64>; 7],
    y: Vec<f64>,
    y_new: Vec<f64>,
    /// The step size to try next.
    pub h: f64,
    /// Whether `k[0]` holds `f(t, x)` of the current state (FSAL).
    k1_valid: bool,
    pub accepted: u64,
    pub rejected: u64,
}

impl Dopri5 {
    pub fn new(n: usize, h0: f64) -> Self {
        Self {
            k: std::array::from_fn(|_| vec![0.0; n]),
            y: vec![0.0; n],
            y_new: vec![0.0; n],
            h: h0,
            k1_valid: false,
            accepted: 0,
            rejected: 0,
        }
    }

    /// Forget the stored derivative (after the state or inputs changed).
    pub fn invalidate(&mut self) {
        self.k1_valid = false;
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
        let n = x.len();
        let mut t = t0;
        if !self.k1_valid {
            sys.derivative(t, x, &mut self.k[0])
                .map_err(|error| StepError::Dynamics { t, error })?;
            self.k1_valid = true;
        }
        let span = t1 - t0;
        let mut steps = 0u64;
        while t1 - t > 1e-13 * span.abs().max(t1.abs()) {
            let mut h = self.h.min(tol.h_max).max(tol.h_min);
            let last = t + h >= t1 - 1e-13 * t1.abs().max(1.0);
            if last {
                h = t1 - t;
            }
            // A step below the resolution of t, or a count that would never
            // finish, is a failure, not a hang.
            if t + h == t {
                return Err(StepError::StepTooSmall { t, h });
            }
            steps += 1;
            if steps > super::MAX_STEPS_PER_CALL {
                return Err(StepError::TooManySteps {
                    t,
                    steps: steps as f64,
                });
            }
            self.y.copy_from_slice(x);
            let (k1, rest) = self.k.split_at_mut(1);
            let [k2, k3, k4, k5, k6, k7] = rest else {
                unreachable!()
            };
            let k1 = &k1[0];
            let y = &self.y;
            let yn = &mut self.y_new;
            for i in 0..n {
                yn[i] = y[i] + h * A21 * k1[i];
            }
            sys.derivative(t + C2 * h, yn, k2)
                .map_err(|error| StepError::Dynamics { t, error })?;
            for i in 0..n {
                yn[i] = y[i] + h * (A31 * k1[i] + A32 * k2[i]);
            }
            sys.derivative(t + C3 * h, yn, k3)
                .map_err(|error| StepError::Dynamics { t, error })?;
            for i in 0..n {
                yn[i] = y[i] + h * (A41 * k1[i] + A42 * k2[i] + A43 * k3[i]);
            }
            sys.derivative(t + C4 * h, yn, k4)
                .map_err(|error| StepError::Dynamics { t, error })?;
            for i in 0..n {
                yn[i] = y[i] + h * (A51 * k1[i] + A52 * k2[i] + A53 * k3[i] + A54 * k4[i]);
            }
            sys.derivative(t + C5 * h, yn, k5)
                .map_err(|error| StepError::Dynamics { t, error })?;
            for i in 0..n {
                yn[i] = y[i]
                    + h * (A61 * k1[i] + A62 * k2[i] + A63 * k3[i] + A64 * k4[i] + A65 * k5[i]);
            }
            sys.derivative(t + h, yn, k6)
                .map_err(|error| StepError::Dynamics { t, error })?;
            for i in 0..n {
                yn[i] = y[i]
                    + h * (A71 * k1[i] + A73 * k3[i] + A74 * k4[i] + A75 * k5[i] + A76 * k6[i]);
            }
            sys.derivative(t + h, yn, k7)
                .map_err(|error| StepError::Dynamics { t, error })?;
            // Error estimate, RMS norm weighted by atol + rtol·max(|y|, |y_new|).
            let mut err2 = 0.0;
            for i in 0..n {
                let e = h
                    * (E1 * k1[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i] + E7 * k7[i]);
                let sc = tol.atol + tol.rtol * y[i].abs().max(yn[i].abs());
                err2 += (e / sc) * (e / sc);
            }
            let err = (err2 / n.max(1) as f64).sqrt();
            // Step-size factor 0.9 err^(-1/5), limited to [0.2, 10].
            let fac = if err == 0.0 {
                10.0
            } else {
                (0.9 * err.powf(-0.2)).clamp(0.2, 10.0)
            };
            if err <= 1.0 {
                t = if last { t1 } else { t + h };
                x.copy_from_slice(yn);
                let changed = sys.project(x);
                if changed {
                    sys.derivative(t, x, &mut self.k[0])
                        .map_err(|error| StepError::Dynamics { t, error })?;
                } else {
                    self.k.swap(0, 6);
                }
                self.accepted += 1;
                // Keep the natural step for the next call, not the clipped one.
                if !last || fac < 1.0 {
                    self.h = h * fac;
                }
            } else {
                self.rejected += 1;
                self.h = h * fac.min(1.0);
                if h <= tol.h_min {
                    return Err(StepError::StepTooSmall { t, h });
                }
            }
        }
        Ok(())
    }
}
