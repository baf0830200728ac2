//! Time integrators on preallocated buffers (docs/solvers.md): fixed-step
//! RK4 and the adaptive Dormand–Prince pairs 5(4) and 8(5,3), each with a
//! dense output, a compensated state update and an error norm weighted per
//! state group.

pub mod adaptive;
pub mod compensated;
pub mod dop853;
pub mod dopri5;
pub mod rk4;
pub mod tableau;
pub mod weights;

/// What an integrator needs from the system it integrates.
pub trait OdeSystem {
    type Error;
    /// `dx = f(t, x)`.
    fn derivative(&mut self, t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), Self::Error>;
    /// Projection after an accepted step (quaternion renormalisation);
    /// returns whether `x` changed.
    fn project(&mut self, x: &mut [f64]) -> bool;
}

/// The most steps one `integrate` call takes (docs/model-format.md,
/// "Limits"): 1e8 RK4 steps of the built-in example are about ten minutes of
/// CPU; more is a step far too short for the span (`solver.step = 1e-15`),
/// which would never finish.
pub const MAX_STEPS_PER_CALL: u64 = 100_000_000;

/// Why a step failed.
#[derive(Debug, Clone, PartialEq)]
pub enum StepError<E> {
    /// The derivative could not be evaluated in the step from `t`.
    Dynamics { t: f64, error: E },
    /// The adaptive step fell below the minimum (or below the resolution of
    /// `t`) before meeting the tolerance.
    StepTooSmall { t: f64, h: f64 },
    /// The call would take more than [`MAX_STEPS_PER_CALL`] steps.
    TooManySteps { t: f64, steps: f64 },
}

/// Tags a derivative failure with the start of its step.
pub(crate) fn at<E>(t: f64) -> impl FnOnce(E) -> StepError<E> {
    move |error| StepError::Dynamics { t, error }
}

#[cfg(test)]
mod tests {
    use super::dopri5::{Dopri5, Tolerances};
    use super::rk4::Rk4;
    use super::*;

    /// `ẋ = −x`.
    struct Decay;
    impl OdeSystem for Decay {
        type Error = ();
        fn derivative(&mut self, _t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), ()> {
            dx[0] = -x[0];
            Ok(())
        }
        fn project(&mut self, _x: &mut [f64]) -> bool {
            false
        }
    }

    /// A span that needs more than MAX_STEPS_PER_CALL steps is refused
    /// before any step (it would never finish), and leaves `x` untouched.
    #[test]
    fn rk4_refuses_too_many_steps() {
        let mut x = [1.0];
        let r = Rk4::new(1).integrate(&mut Decay, 0.0, 1.0, &mut x, 1e-15);
        assert!(matches!(r, Err(StepError::TooManySteps { .. })), "{r:?}");
        assert_eq!(x, [1.0]);
        assert!(Rk4::new(1)
            .integrate(&mut Decay, 0.0, 1.0, &mut x, 1e-3)
            .is_ok());
    }

    /// At t = 1e300 a step of 1e-3 does not move t (its ulp is ~1e284):
    /// DOPRI5 fails with the step too small instead of looping forever.
    #[test]
    fn dopri5_fails_below_the_resolution_of_t() {
        let tol = Tolerances {
            rtol: 1e-9,
            atol: 1e-12,
            h_max: f64::INFINITY,
            h_min: 0.0,
        };
        let mut x = [1.0];
        let t0 = 1e300;
        let r = Dopri5::new(1, 1e-3).integrate(&mut Decay, &tol, t0, t0 * (1.0 + 1e-12), &mut x);
        assert!(matches!(r, Err(StepError::StepTooSmall { .. })), "{r:?}");
    }
}
