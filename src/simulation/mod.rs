//! A running simulation: the immutable model, the state, the inputs held
//! between updates, the one formulation it integrates with, and the
//! integrator. The FMU and the command line both drive this.
//!
//! Outputs are read through [`Outputs`], which only [`Simulation::evaluate`]
//! hands out: it applies pending input changes, evaluates the formulation
//! at the current state if anything changed since the last evaluation, and
//! borrows the simulation so that nothing can change while it is read.

mod dense;
mod diagnose;
mod drift;
mod engine;
mod error_groups;
mod hinge_drives;
mod outputs;
mod ramp;
mod snapshot;

pub use diagnose::{fastest_rate, likely_cause};
pub use drift::{Conserved, Drift, DriftMonitor, DRIFT_FAILURE, DRIFT_WARNING};
pub use engine::{
    formulation_for, Engine, AUTO_RECURSIVE_MIN_BODIES, AUTO_RECURSIVE_MIN_FLEX_BODIES,
};
pub use outputs::{OutputDerivatives, Outputs, DERIVATIVE_STEP, TIME_DERIVATIVE_STEP};
pub use ramp::InputRamp;
pub use snapshot::Snapshot;

use crate::integrate::adaptive::Tolerances;
use crate::integrate::dop853::Dop853;
use crate::integrate::dopri5::Dopri5;
use crate::integrate::rk4::Rk4;
use crate::integrate::{OdeSystem, StepError};
use crate::math::rotation::quat_normalize;
use crate::model::{Channel, Method, Model};
use crate::system::{
    derivative, system_quantities, DynamicsError, Formulation, Inputs, Motion, State, StateLayout,
    SystemQuantities,
};
use crate::variables::{read_input, write_input, Var};
use std::fmt;

/// Why advancing the simulation failed; `t` is the start of the failing
/// step (after a failure the state is back at the start of the interval).
#[derive(Debug, Clone, PartialEq)]
pub enum SimError {
    Dynamics {
        t: f64,
        error: DynamicsError,
    },
    /// DOPRI5 could not meet the tolerance (or its step fell below the
    /// resolution of `t`).
    ToleranceNotMet {
        t: f64,
        h: f64,
    },
    /// The interval needs more than `integrate::MAX_STEPS_PER_CALL` steps.
    TooManySteps {
        t: f64,
        steps: f64,
    },
    /// The evaluation of the outputs at `t` failed.
    Evaluation {
        t: f64,
        error: DynamicsError,
    },
    /// A conserved quantity drifted beyond [`DRIFT_FAILURE`].
    Drift {
        t: f64,
        drift: Drift,
    },
}

impl fmt::Display for SimError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SimError::Dynamics { t, error } => write!(f, "in the step from t = {t}: {error}"),
            SimError::Evaluation { t, error } => write!(f, "at t = {t}: {error}"),
            SimError::ToleranceNotMet { t, h } => write!(
                f,
                "at t = {t}: the step fell to {h} s without meeting the solver tolerance"
            ),
            SimError::TooManySteps { t, steps } => write!(
                f,
                "at t = {t}: the interval needs {steps:.3e} steps, more than the limit of {:.0e} (solver.step too short for the span)",
                crate::integrate::MAX_STEPS_PER_CALL as f64
            ),
            SimError::Drift { t, drift } => write!(
                f,
                "at t = {t}: {} = {:.2e} exceeds {DRIFT_FAILURE:e}: the integration is not accurate",
                drift.what.name(),
                drift.value
            ),
        }
    }
}

impl SimError {
    /// Whether a step against the fastest mode may explain the failure
    /// (not a step-count limit).
    pub fn is_integration_failure(&self) -> bool {
        !matches!(
            self,
            SimError::TooManySteps { .. } | SimError::Evaluation { .. }
        )
    }
}

impl std::error::Error for SimError {}

impl SimError {
    /// The simulation's error for an integrator's.
    fn from_step(e: StepError<DynamicsError>) -> SimError {
        match e {
            StepError::Dynamics { t, error } => SimError::Dynamics { t, error },
            StepError::StepTooSmall { t, h } => SimError::ToleranceNotMet { t, h },
            StepError::TooManySteps { t, steps } => SimError::TooManySteps { t, steps },
        }
    }
}

/// The system the integrators see: dynamics plus quaternion projection.
struct Dynamics<'a> {
    model: &'a Model,
    engine: &'a mut Engine,
    inputs: &'a Inputs,
    /// Inputs ramping across the step from `t0` (docs/fmu.md), or `None`.
    ramp: Option<(&'a mut InputRamp, f64)>,
    quat_offsets: &'a [usize],
    norm_drift: &'a mut f64,
}

impl OdeSystem for Dynamics<'_> {
    type Error = DynamicsError;
    fn derivative(&mut self, t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), DynamicsError> {
        self.engine.set_time(t);
        match &mut self.ramp {
            Some((ramp, t0)) => {
                let w = ramp.at(self.inputs, t - *t0);
                derivative(self.engine, self.model, w, x, dx)
            }
            None => derivative(self.engine, self.model, self.inputs, x, dx),
        }
    }
    /// Renormalises a hinge quaternion only when its norm has drifted by
    /// more than [`QUAT_RENORM_BOUND`] (docs/solvers.md §4), so that the
    /// round-off of the division does not add up step after step; records
    /// the largest norm error.
    fn project(&mut self, x: &mut [f64]) -> bool {
        let mut changed = false;
        for &o in self.quat_offsets {
            let q = &x[o..o + 4];
            let d = ((q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt() - 1.0).abs();
            if d > *self.norm_drift {
                *self.norm_drift = d;
            }
            if d > QUAT_RENORM_BOUND {
                quat_normalize(&mut x[o..o + 4]);
                changed = true;
            }
        }
        changed
    }
}

/// The norm drift `| |q| − 1 |` beyond which a hinge quaternion is
/// renormalised after a step (docs/solvers.md §4): three orders below the
/// attitude accuracy the solvers are tuned for (1e-9 rad), so the
/// un-normalised quaternion's direction cosines are orthogonal to 2e-12,
/// and far above the round-off of one step, so that renormalisation (whose
/// division rounds every component) is rare.
pub const QUAT_RENORM_BOUND: f64 = 1e-12;

#[derive(Debug, Clone)]
enum Integrator {
    Rk4(Rk4),
    Dopri5(Dopri5),
    Dop853(Dop853),
}

impl Integrator {
    fn new(model: &Model, n: usize) -> Integrator {
        let weights = error_groups::weights(model);
        let h0 = model.solver.step;
        match model.solver.method {
            Method::Rk4 => Integrator::Rk4(Rk4::new(n)),
            Method::Dopri5 => {
                let mut d = Dopri5::new(n, h0);
                d.set_weights(weights);
                Integrator::Dopri5(d)
            }
            Method::Dop853 => {
                let mut d = Dop853::new(n, h0);
                d.set_weights(weights);
                Integrator::Dop853(d)
            }
        }
    }

    /// Drops the stored derivative and the carried round-off (the inputs
    /// or the state changed).
    fn invalidate(&mut self) {
        match self {
            Integrator::Rk4(r) => r.invalidate(),
            Integrator::Dopri5(d) => d.invalidate(),
            Integrator::Dop853(d) => d.invalidate(),
        }
    }

    /// Drops the carried round-off of the compensated update.
    fn reset_carry(&mut self) {
        match self {
            Integrator::Rk4(r) => r.reset_carry(),
            Integrator::Dopri5(d) => d.reset_carry(),
            Integrator::Dop853(d) => d.reset_carry(),
        }
    }

    /// The adaptive integrator's next trial step (0 for RK4).
    fn step_size(&self) -> f64 {
        match self {
            Integrator::Rk4(_) => 0.0,
            Integrator::Dopri5(d) => d.h,
            Integrator::Dop853(d) => d.h,
        }
    }

    fn set_step_size(&mut self, h: f64) {
        match self {
            Integrator::Rk4(_) => {}
            Integrator::Dopri5(d) => d.h = h,
            Integrator::Dop853(d) => d.h = h,
        }
    }

    /// Accepted and rejected steps since the integrator was made (RK4
    /// rejects none).
    fn step_counts(&self) -> (u64, u64) {
        match self {
            Integrator::Rk4(r) => (r.steps, 0),
            Integrator::Dopri5(d) => (d.accepted, d.rejected),
            Integrator::Dop853(d) => (d.accepted, d.rejected),
        }
    }

    /// Evaluations of the derivative since the integrator was made.
    fn evaluations(&self) -> u64 {
        match self {
            Integrator::Rk4(r) => r.evaluations,
            Integrator::Dopri5(d) => d.evaluations,
            Integrator::Dop853(d) => d.evaluations,
        }
    }
}

/// The tolerances of an adaptive solver.
fn tolerances(sol: &crate::model::schema::SolverSpec) -> Tolerances {
    Tolerances {
        rtol: sol.rtol,
        atol: sol.atol,
        h_max: sol.max_step,
        h_min: sol.min_step,
    }
}

/// A simulation of one model.
#[derive(Debug, Clone)]
pub struct Simulation {
    pub model: Model,
    state: State,
    inputs: Inputs,
    /// The formulation the integrator and the outputs use.
    engine: Engine,
    integrator: Integrator,
    quat_offsets: Vec<usize>,
    /// Largest `| |q| − 1 |` of a hinge quaternion before renormalisation.
    quat_norm_drift: f64,
    /// The state at the start of the current `advance_to`, restored when it fails.
    rollback: Vec<f64>,
    /// Inputs changed since their impulse was applied.
    inputs_pending: bool,
    /// `motion` and `quantities` are those of the current state and inputs.
    evaluated: bool,
    motion: Motion,
    quantities: SystemQuantities,
    /// Jumps of the prescribed gimbal rates (scratch of `inputs_changed`).
    gimbal_jump: Vec<f64>,
    /// The prescribed hinge coordinates (impulses, profiles).
    hinge_drives: hinge_drives::HingeDrives,
    /// The hinge drives' forces at the evaluated state (eq. (7.7)).
    tau_drive: Vec<f64>,
    drift: DriftMonitor,
    /// The state after the last step while [`Simulation::at_dense_time`]
    /// shows an interpolated one.
    held: Vec<f64>,
    /// The dense output of the last step is prepared.
    dense_ready: bool,
    /// Input slopes across a step (zero unless set).
    pub ramp: InputRamp,
}

fn zero_quantities() -> SystemQuantities {
    let z = nalgebra::Vector3::zeros();
    SystemQuantities {
        h_N: z,
        p_N: z,
        r_CN_N: z,
        kinetic: 0.0,
        potential: 0.0,
    }
}

impl Simulation {
    /// Sets up the model's initial state with zero inputs.
    ///
    /// # Panics
    /// Where [`Simulation::try_new`] fails: only for
    /// `solver.formulation = "recursive"` on a model the recursive
    /// formulation does not support (never for `global` or `auto`).
    pub fn new(model: Model) -> Simulation {
        Simulation::try_new(model).unwrap_or_else(|e| panic!("{e}"))
    }

    /// Sets up the model's initial state with zero inputs, with the
    /// formulation of `solver.formulation`; fails (with the reason) when
    /// `recursive` is asked for a model that formulation does not support.
    pub fn try_new(model: Model) -> Result<Simulation, String> {
        let engine = Engine::for_model(&model)
            .map_err(|e| format!("solver.formulation = \"recursive\": {e}"))?;
        Ok(Simulation::with_engine(model, engine))
    }

    /// A simulation that integrates with `engine` (made for `model`).
    pub fn with_engine(model: Model, engine: Engine) -> Simulation {
        let state = State::initial(&model);
        let n = state.x.len();
        let quat_offsets = model
            .bodies
            .iter()
            .filter_map(|b| b.joint.quat_offset().map(|o| b.q_offset + o))
            .collect();
        let inputs = Inputs::new(&model);
        Simulation {
            ramp: InputRamp::new(&inputs),
            inputs,
            integrator: Integrator::new(&model, n),
            motion: Motion::new(&model),
            gimbal_jump: vec![0.0; model.devices.len()],
            hinge_drives: hinge_drives::HingeDrives::new(&model),
            tau_drive: vec![0.0; model.nu],
            model,
            state,
            engine,
            quat_offsets,
            quat_norm_drift: 0.0,
            rollback: vec![0.0; n],
            held: vec![0.0; n],
            dense_ready: false,
            inputs_pending: false,
            evaluated: false,
            quantities: zero_quantities(),
            drift: DriftMonitor::default(),
        }
    }

    /// The formulation the integrator uses: `"global"` or `"recursive"`.
    pub fn formulation_in_use(&self) -> &'static str {
        self.engine.name()
    }

    pub fn layout(&self) -> StateLayout {
        self.engine.layout()
    }

    pub fn state(&self) -> &State {
        &self.state
    }

    /// The state, to change it (the outputs are evaluated anew).
    pub fn state_mut(&mut self) -> &mut State {
        self.evaluated = false;
        self.drift.restart();
        self.integrator.invalidate();
        &mut self.state
    }

    pub fn inputs(&self) -> &Inputs {
        &self.inputs
    }

    /// The inputs, to change them: the change takes effect (with the
    /// impulse of a prescribed gimbal-rate jump) at the next
    /// [`Simulation::inputs_changed`], [`Simulation::advance_to`] or
    /// [`Simulation::evaluate`].
    pub fn inputs_mut(&mut self) -> &mut Inputs {
        self.inputs_pending = true;
        self.evaluated = false;
        &mut self.inputs
    }

    /// The inputs, to change them as if the state already carried them: no
    /// impulse follows (for analyses that perturb the state and the inputs
    /// independently, such as `linearize`).
    pub fn inputs_mut_no_impulse(&mut self) -> &mut Inputs {
        self.evaluated = false;
        self.integrator.invalidate();
        &mut self.inputs
    }

    /// Sets an input variable; `false` for a variable that is not an input.
    pub fn set_input(&mut self, var: Var, value: f64) -> bool {
        write_input(self.inputs_mut(), var, value)
    }

    /// The value of an input variable (no evaluation needed).
    pub fn input(&self, var: Var) -> Option<f64> {
        read_input(&self.inputs, var)
    }

    /// Largest `| |q| − 1 |` of a hinge quaternion before renormalisation.
    pub fn quat_norm_drift(&self) -> f64 {
        self.quat_norm_drift
    }

    /// State derivative at `x` with the current inputs (the formulation in
    /// use; the outputs are not affected).
    pub fn derivative(&mut self, x: &[f64], dx: &mut [f64]) -> Result<(), DynamicsError> {
        self.engine.set_time(self.state.t);
        derivative(&mut self.engine, &self.model, &self.inputs, x, dx)
    }

    /// The evolving part of the simulation.
    pub fn snapshot(&self) -> Snapshot {
        Snapshot {
            state: self.state.clone(),
            inputs: self.inputs.clone(),
            inputs_pending: self.inputs_pending,
            quat_norm_drift: self.quat_norm_drift,
            step_size: self.integrator.step_size(),
            drift: self.drift,
        }
    }

    /// Restores a snapshot taken from a simulation of the same model
    /// (allocation-free when the sizes match).
    pub fn restore(&mut self, s: &Snapshot) {
        self.state.t = s.state.t;
        self.state.x.copy_from_slice(&s.state.x);
        self.inputs.copy_from(&s.inputs);
        self.inputs_pending = s.inputs_pending;
        self.quat_norm_drift = s.quat_norm_drift;
        self.evaluated = false;
        self.drift = s.drift;
        self.integrator.set_step_size(s.step_size);
        self.integrator.invalidate();
    }

    /// Applies pending input changes: a prescribed gimbal whose rate
    /// command changed takes the new rate through a momentum-conserving
    /// impulse (eq. (7.4)), whose work the motors do; the integrator's
    /// stored derivative is dropped. Called by [`Simulation::advance_to`]
    /// and [`Simulation::evaluate`]; call it directly to see the error at
    /// once.
    pub fn inputs_changed(&mut self) -> Result<(), SimError> {
        if !self.inputs_pending {
            return Ok(());
        }
        self.inputs_pending = false;
        self.evaluated = false;
        self.integrator.invalidate();
        let l = self.layout();
        let mut any = false;
        for (i, d) in self.model.devices.iter().enumerate() {
            let jump = self.inputs.gamma_dot_cmd[i] - self.state.x[l.gamma_dot().start + i];
            self.gimbal_jump[i] = if d.gimbal == Channel::Prescribed {
                jump
            } else {
                0.0
            };
            any |= self.gimbal_jump[i] != 0.0;
        }
        let hinge_any = self.hinge_drives.jumps(&self.inputs, &self.state.x, l).1;
        if !(any || hinge_any) {
            return Ok(());
        }
        let before = self.evaluated_quantities()?.kinetic;
        let t = self.state.t;
        let (model, x) = (&self.model, &self.state.x);
        let hinge_jump = self.hinge_drives.jumps(&self.inputs, x, l).0;
        self.engine.set_time(t);
        self.engine
            .drive_impulse(model, x, &self.inputs, &self.gimbal_jump, hinge_jump)
            .map_err(|error| SimError::Evaluation { t, error })?;
        // Δz = [Δu | Δγ̇ | ΔΩ] onto the speeds of the state (eq. (6.1)).
        let dz = self.engine.zdot();
        let x = &mut self.state.x;
        for (xi, d) in x[l.u()].iter_mut().zip(&dz[..l.nu]) {
            *xi += d;
        }
        for (xi, d) in x[l.gamma_dot()].iter_mut().zip(&dz[l.nu..l.nu + l.nd]) {
            *xi += d;
        }
        for (xi, d) in x[l.omega()].iter_mut().zip(&dz[l.nu + l.nd..]) {
            *xi += d;
        }
        for (i, d) in self.model.devices.iter().enumerate() {
            if d.gimbal == Channel::Prescribed {
                x[l.gamma_dot().start + i] = self.inputs.gamma_dot_cmd[i];
            }
        }
        self.hinge_drives.hold_commanded_rates(&self.inputs, x, l);
        self.evaluated = false;
        let after = self.evaluated_quantities()?.kinetic;
        // The motors do the impulsive work: the whole change of kinetic energy.
        self.state.x[l.w_motor()] += after - before;
        self.evaluated = false;
        Ok(())
    }

    /// Advances from the current time to exactly `t_end`, after applying
    /// pending input changes. On failure the state is left at the start
    /// time (the last successful time).
    pub fn advance_to(&mut self, t_end: f64) -> Result<(), SimError> {
        self.inputs_changed()?;
        let t0 = self.state.t;
        if t_end <= t0 {
            return Ok(());
        }
        self.evaluated = false;
        self.rollback.copy_from_slice(&self.state.x);
        let ramp_active = self.ramp.active;
        let mut sys = Dynamics {
            model: &self.model,
            engine: &mut self.engine,
            inputs: &self.inputs,
            ramp: ramp_active.then_some((&mut self.ramp, t0)),
            quat_offsets: &self.quat_offsets,
            norm_drift: &mut self.quat_norm_drift,
        };
        let sol = &self.model.solver;
        let tol = tolerances(sol);
        let x = &mut self.state.x;
        // Each call starts without carried round-off, so that restoring a
        // snapshot reproduces the following steps bit for bit.
        self.integrator.reset_carry();
        let result = match &mut self.integrator {
            Integrator::Rk4(r) => r.integrate(&mut sys, t0, t_end, x, sol.step),
            Integrator::Dopri5(d) => d.integrate(&mut sys, &tol, t0, t_end, x),
            Integrator::Dop853(d) => d.integrate(&mut sys, &tol, t0, t_end, x),
        };
        // A state that became non-finite in the last step fails here.
        let result = result.and_then(|()| match self.state.x.iter().all(|v| v.is_finite()) {
            true => Ok(()),
            false => Err(StepError::Dynamics {
                t: t_end,
                error: DynamicsError::NonFinite,
            }),
        });
        match result {
            Ok(()) => {
                self.state.t = t_end;
                if self.hinge_drives.any_profiled() {
                    let (l, x) = (self.layout(), &mut self.state.x);
                    self.hinge_drives.snap_to_profiles(&self.model, t_end, x, l);
                    self.integrator.invalidate();
                }
                if ramp_active {
                    // The inputs are the ramp's end values (the ramp goes on).
                    self.ramp.advance(&mut self.inputs, t_end - t0);
                    self.integrator.invalidate();
                }
                Ok(())
            }
            Err(e) => {
                // Back to the last successful time, `t0`.
                self.state.x.copy_from_slice(&self.rollback);
                self.integrator.invalidate();
                Err(SimError::from_step(e))
            }
        }
    }

    /// The drift monitor at the current state (docs/reliability.md): the
    /// drifts of the conserved quantities that crossed [`DRIFT_WARNING`] for
    /// the first time (each is reported once per run), or an error when one
    /// exceeds [`DRIFT_FAILURE`]. Call it at every output.
    pub fn check_drift(&mut self) -> Result<[Option<Drift>; 2], SimError> {
        let q = *self.evaluate()?.quantities();
        let w = self.layout().work_done(&self.state.x);
        let seen = self.drift.observe(&self.model, &self.inputs, &q, w);
        let mut new = [None, None];
        for (k, d) in seen.into_iter().enumerate() {
            let Some(d) = d else { continue };
            if d.value > DRIFT_FAILURE {
                let t = self.state.t;
                return Err(SimError::Drift { t, drift: d });
            }
            if d.value > DRIFT_WARNING && self.drift.first_warning(d.what) {
                new[k] = Some(d);
            }
        }
        Ok(new)
    }

    /// The largest drift the monitor has seen since the start
    /// ([`DriftMonitor::largest`]): `[|ΔH|/|H|, energy balance]`.
    pub fn largest_drift(&self) -> [Option<f64>; 2] {
        self.drift.largest()
    }

    /// Evaluates the formulation at the current state if it is not yet:
    /// accelerations, motor torques, motion and system quantities.
    fn evaluated_quantities(&mut self) -> Result<&SystemQuantities, SimError> {
        if !self.evaluated {
            let t = self.state.t;
            self.engine.set_time(t);
            let (model, x) = (&self.model, &self.state.x);
            self.engine
                .accelerations(model, x, &self.inputs)
                .map_err(|error| SimError::Evaluation { t, error })?;
            self.engine.motion(model, x, &mut self.motion);
            self.tau_drive
                .copy_from_slice(self.engine.hinge_drive_forces());
            self.quantities = system_quantities(model, &self.motion, x);
            let q = &self.quantities;
            let finite = self.engine.zdot().iter().all(|v| v.is_finite())
                && self
                    .motion
                    .torques
                    .iter()
                    .all(|m| m.u_g.is_finite() && m.u_s.is_finite())
                && q.h_N.iter().chain(q.p_N.iter()).all(|v| v.is_finite())
                && q.kinetic.is_finite()
                && q.potential.is_finite();
            if !finite {
                let error = DynamicsError::Overflow;
                return Err(SimError::Evaluation { t, error });
            }
            let w = self.engine.layout().work_done(x);
            self.drift.start(model, &self.quantities, w);
            self.evaluated = true;
        }
        Ok(&self.quantities)
    }

    /// The outputs at the current state: applies pending input changes,
    /// then evaluates (once per state and inputs).
    pub fn evaluate(&mut self) -> Result<Outputs<'_>, SimError> {
        self.inputs_changed()?;
        self.evaluated_quantities()?;
        Ok(Outputs::new(self))
    }

    /// The system quantities at the current state (see [`Simulation::evaluate`]).
    pub fn quantities(&mut self) -> Result<SystemQuantities, SimError> {
        Ok(*self.evaluate()?.quantities())
    }

    /// Restores the initial state and zero inputs.
    pub fn reset(&mut self) {
        self.state = State::initial(&self.model);
        self.inputs = Inputs::new(&self.model);
        self.ramp.clear();
        self.integrator = Integrator::new(&self.model, self.state.x.len());
        self.quat_norm_drift = 0.0;
        self.inputs_pending = false;
        self.evaluated = false;
        self.drift.restart();
    }
}
