//! Stepping with the integrator's own steps and reading the state between
//! them from the dense output (docs/solvers.md §2): the command line's
//! output rows, whose interval does not constrain the step.

use super::{tolerances, Dynamics, Integrator, SimError, Simulation};
use crate::integrate::StepError;
use crate::system::DynamicsError;

impl Simulation {
    /// One step of the integrator from the current time toward `t_stop`,
    /// never beyond it, after applying pending input changes: RK4's fixed
    /// step (shortened to end on `t_stop`, see [`Simulation::rk4_shortened`]),
    /// or the adaptive solver's natural step (clipped to `t_stop`). Returns
    /// the time reached. On failure the state is back at the step's start.
    pub fn step_toward(&mut self, t_stop: f64) -> Result<f64, SimError> {
        self.inputs_changed()?;
        let t0 = self.state.t;
        if t_stop <= t0 {
            return Ok(t0);
        }
        self.evaluated = false;
        self.rollback.copy_from_slice(&self.state.x);
        let mut sys = Dynamics {
            model: &self.model,
            engine: &mut self.engine,
            inputs: &self.inputs,
            // The dense path (the CLI's rows) holds the inputs; input ramps
            // are the FMU's, through `advance_to`.
            ramp: None,
            quat_offsets: &self.quat_offsets,
            norm_drift: &mut self.quat_norm_drift,
        };
        let sol = &self.model.solver;
        let x = &mut self.state.x;
        let result = match &mut self.integrator {
            Integrator::Rk4(r) => {
                let (h, end) = r.next_step(t0, t_stop, sol.step);
                r.step(&mut sys, t0, x, h).map(|()| end)
            }
            Integrator::Dopri5(d) => d.step(&mut sys, &tolerances(sol), t0, t_stop, x),
            Integrator::Dop853(d) => d.step(&mut sys, &tolerances(sol), t0, t_stop, x),
        };
        let result = result.and_then(|t| match x.iter().all(|v| v.is_finite()) {
            true => Ok(t),
            false => Err(StepError::Dynamics {
                t: t0,
                error: DynamicsError::NonFinite,
            }),
        });
        match result {
            Ok(t) => {
                self.state.t = t;
                self.dense_ready = false;
                Ok(t)
            }
            Err(e) => {
                self.state.x.copy_from_slice(&self.rollback);
                self.integrator.invalidate();
                Err(SimError::from_step(e))
            }
        }
    }

    /// Runs `f` on the simulation with its state moved to `t`, inside the
    /// last step of [`Simulation::step_toward`], from the integrator's dense
    /// output; the state after the step is back when `f` returns. The
    /// inputs must not change in `f` (they are held over the step).
    pub fn at_dense_time<R>(
        &mut self,
        t: f64,
        f: impl FnOnce(&mut Simulation) -> R,
    ) -> Result<R, SimError> {
        if t == self.state.t {
            return Ok(f(self));
        }
        self.prepare_dense()?;
        self.held.copy_from_slice(&self.state.x);
        let t_end = self.state.t;
        match &self.integrator {
            Integrator::Rk4(r) => r.interpolate(t, &self.held, &mut self.state.x),
            Integrator::Dopri5(d) => d.interpolate(t, &mut self.state.x),
            Integrator::Dop853(d) => d.interpolate(t, &mut self.state.x),
        }
        self.state.t = t;
        self.evaluated = false;
        let r = f(self);
        self.state.x.copy_from_slice(&self.held);
        self.state.t = t_end;
        self.evaluated = false;
        Ok(r)
    }

    /// The extra derivatives the dense output of the last step needs (once
    /// per step).
    fn prepare_dense(&mut self) -> Result<(), SimError> {
        if self.dense_ready {
            return Ok(());
        }
        let mut sys = Dynamics {
            model: &self.model,
            engine: &mut self.engine,
            inputs: &self.inputs,
            // The dense path (the CLI's rows) holds the inputs; input ramps
            // are the FMU's, through `advance_to`.
            ramp: None,
            quat_offsets: &self.quat_offsets,
            norm_drift: &mut self.quat_norm_drift,
        };
        let x = &self.state.x;
        let r = match &mut self.integrator {
            Integrator::Rk4(r) => r.prepare_dense(&mut sys, x),
            Integrator::Dopri5(d) => d.prepare_dense(&mut sys),
            Integrator::Dop853(d) => d.prepare_dense(&mut sys),
        };
        r.map_err(SimError::from_step)?;
        self.dense_ready = true;
        Ok(())
    }

    /// The first RK4 step that was shortened to end an interval, `(t, h)`
    /// (`None` with the adaptive solvers, whose steps adapt anyway).
    pub fn rk4_shortened(&self) -> Option<(f64, f64)> {
        match &self.integrator {
            Integrator::Rk4(r) => r.shortened,
            _ => None,
        }
    }

    /// Evaluations of the state derivative by the integrator so far.
    pub fn derivative_evaluations(&self) -> u64 {
        self.integrator.evaluations()
    }

    /// The integrator's accepted and rejected steps so far (RK4: its
    /// steps, none rejected).
    pub fn step_counts(&self) -> (u64, u64) {
        self.integrator.step_counts()
    }
}
