//! A running simulation: the immutable model, the state, the inputs held
//! between updates, the workspace and the integrator. The FMU and the
//! command line both drive this.

use crate::dynamics::forward::solve_free;
use crate::dynamics::{
    accelerations, derivative, system_quantities, DynamicsError, Inputs, State, StateLayout,
    SystemQuantities, Workspace,
};
use crate::integrate::dopri5::{Dopri5, Tolerances};
use crate::integrate::rk4::Rk4;
use crate::integrate::{OdeSystem, StepError};
use crate::math::rotation::quat_normalize;
use crate::model::schema::Formulation;
use crate::model::{Channel, Method, Model};
use crate::recursive;
use std::fmt;

/// Why advancing the simulation failed.
#[derive(Debug, Clone, PartialEq)]
pub enum SimError {
    Dynamics {
        t: f64,
        error: DynamicsError,
    },
    /// DOPRI5 could not meet the tolerance.
    ToleranceNotMet {
        t: f64,
        h: f64,
    },
}

impl fmt::Display for SimError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SimError::Dynamics { t, error } => write!(f, "at t = {t}: {error}"),
            SimError::ToleranceNotMet { t, h } => write!(
                f,
                "at t = {t}: the step fell to {h} s without meeting the solver tolerance"
            ),
        }
    }
}

impl std::error::Error for SimError {}

/// Rigid models with at least this many bodies run the recursive
/// formulation under `formulation = "auto"` (the measured crossover of the
/// derivative cost, `docs/recursive.md` §7: rigid chain ≈ 14–17, tree ≈
/// 15–19 bodies).
pub const AUTO_RECURSIVE_MIN_BODIES: usize = 16;

/// Models with a flexible body and at least this many bodies run the
/// recursive formulation under `formulation = "auto"`: every such model
/// (`docs/recursive.md` §7: with flexible bodies the recursion is faster at
/// every measured size, 17 % for one body, 18–27 % on the flexible example
/// models of 3–8 bodies).
pub const AUTO_RECURSIVE_MIN_FLEX_BODIES: usize = 1;

/// The system the integrators see: dynamics plus quaternion projection.
struct Dynamics<'a> {
    model: &'a Model,
    ws: &'a mut Workspace,
    /// `Some`: the recursive formulation computes the derivative.
    rec: Option<&'a mut recursive::Workspace>,
    inputs: &'a Inputs,
    quat_offsets: &'a [usize],
    norm_drift: &'a mut f64,
}

impl OdeSystem for Dynamics<'_> {
    type Error = DynamicsError;
    fn derivative(&mut self, _t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), DynamicsError> {
        match self.rec.as_deref_mut() {
            Some(rws) => recursive::derivative(self.model, rws, self.inputs, x, dx),
            None => derivative(self.model, self.ws, self.inputs, x, dx),
        }
    }
    fn project(&mut self, x: &mut [f64]) -> bool {
        // Renormalise each hinge quaternion; record the largest norm error.
        for &o in self.quat_offsets {
            let n = quat_normalize(&mut x[o..o + 4]);
            let d = (n - 1.0).abs();
            if d > *self.norm_drift {
                *self.norm_drift = d;
            }
        }
        !self.quat_offsets.is_empty()
    }
}

#[derive(Debug, Clone)]
enum Integrator {
    Rk4(Rk4),
    Dopri5(Dopri5),
}

/// A simulation of one model.
#[derive(Debug, Clone)]
pub struct Simulation {
    pub model: Model,
    pub state: State,
    pub inputs: Inputs,
    pub ws: Workspace,
    /// The recursive formulation's workspace when the integrator uses it
    /// (`solver.formulation`); `ws` still serves the outputs and impulses.
    rec: Option<recursive::Workspace>,
    integrator: Integrator,
    quat_offsets: Vec<usize>,
    /// Largest `| |q| − 1 |` of a hinge quaternion before renormalisation.
    pub quat_norm_drift: f64,
    /// The state at the start of the current `advance_to`, restored when it fails.
    rollback: Vec<f64>,
}

/// Everything that evolves in a [`Simulation`]: restoring a snapshot makes
/// the following steps reproduce bit for bit.
#[derive(Debug, Clone, PartialEq)]
pub struct Snapshot {
    pub state: State,
    pub inputs: Inputs,
    pub quat_norm_drift: f64,
    /// DOPRI5's next trial step (unused with RK4).
    pub step_size: f64,
}

const SNAPSHOT_MAGIC: &[u8; 8] = b"GYFXSNP1";

impl Snapshot {
    /// Serialises to bytes: magic, lengths, then little-endian `f64`s.
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut v: Vec<f64> = Vec::new();
        v.push(self.state.t);
        v.extend_from_slice(&self.state.x);
        let i = &self.inputs;
        for a in [
            &i.u_g_cmd,
            &i.u_s_cmd,
            &i.gamma_dot_cmd,
            &i.omega_cmd,
            &i.omega_dot_cmd,
            &i.tau,
        ] {
            v.extend_from_slice(a);
        }
        for f in i.f_ext.iter().chain(i.t_ext.iter()) {
            v.extend_from_slice(f.as_slice());
        }
        v.push(self.quat_norm_drift);
        v.push(self.step_size);
        let mut out = Vec::with_capacity(8 + 16 + 8 * v.len());
        out.extend_from_slice(SNAPSHOT_MAGIC);
        out.extend_from_slice(&(self.state.x.len() as u64).to_le_bytes());
        out.extend_from_slice(&(v.len() as u64).to_le_bytes());
        for x in v {
            out.extend_from_slice(&x.to_le_bytes());
        }
        out
    }

    /// Reads bytes written by [`Snapshot::to_bytes`] for the same model.
    pub fn from_bytes(bytes: &[u8], model: &Model) -> Result<Snapshot, String> {
        let template = Snapshot {
            state: State::initial(model),
            inputs: Inputs::new(model),
            quat_norm_drift: 0.0,
            step_size: 0.0,
        };
        if bytes.len() < 24 || &bytes[..8] != SNAPSHOT_MAGIC {
            return Err("not a gyroflex state (bad header)".into());
        }
        let nx = u64::from_le_bytes(bytes[8..16].try_into().unwrap()) as usize;
        let nv = u64::from_le_bytes(bytes[16..24].try_into().unwrap()) as usize;
        let expect_nv = template.to_bytes().len() / 8 - 3;
        if nx != template.state.x.len() || nv != expect_nv || bytes.len() != 24 + 8 * nv {
            return Err(format!(
                "the state was saved from another model (sizes {nx}/{nv}, expected {}/{expect_nv})",
                template.state.x.len()
            ));
        }
        let vals: Vec<f64> = bytes[24..]
            .chunks_exact(8)
            .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
            .collect();
        let mut it = vals.into_iter();
        let mut take = |n: usize| -> Vec<f64> { it.by_ref().take(n).collect() };
        let mut s = template;
        s.state.t = take(1)[0];
        s.state.x = take(nx);
        let nd = model.devices.len();
        s.inputs.u_g_cmd = take(nd);
        s.inputs.u_s_cmd = take(nd);
        s.inputs.gamma_dot_cmd = take(nd);
        s.inputs.omega_cmd = take(nd);
        s.inputs.omega_dot_cmd = take(nd);
        s.inputs.tau = take(model.nu);
        let nb = model.bodies.len();
        for k in 0..2 * nb {
            let v = take(3);
            let v = nalgebra::Vector3::new(v[0], v[1], v[2]);
            if k < nb {
                s.inputs.f_ext[k] = v;
            } else {
                s.inputs.t_ext[k - nb] = v;
            }
        }
        s.quat_norm_drift = take(1)[0];
        s.step_size = take(1)[0];
        Ok(s)
    }
}

/// The recursive workspace `formulation` asks for: `Err` with the reason
/// when `recursive` is asked for a model it does not support.
fn choose_formulation(
    model: &Model,
) -> Result<Option<recursive::Workspace>, recursive::Unsupported> {
    match model.solver.formulation {
        Formulation::Global => Ok(None),
        Formulation::Recursive => recursive::Workspace::try_new(model).map(Some),
        Formulation::Auto => Ok(if model.bodies.len() >= auto_threshold(model) {
            recursive::Workspace::try_new(model).ok()
        } else {
            None
        }),
    }
}

/// The number of bodies from which `auto` picks the recursive formulation:
/// [`AUTO_RECURSIVE_MIN_FLEX_BODIES`] for a model with a flexible body,
/// [`AUTO_RECURSIVE_MIN_BODIES`] for a rigid one.
fn auto_threshold(model: &Model) -> usize {
    if model.bodies.iter().any(|b| b.flex.is_some()) {
        AUTO_RECURSIVE_MIN_FLEX_BODIES
    } else {
        AUTO_RECURSIVE_MIN_BODIES
    }
}

/// The formulation a simulation of `model` uses (`"global"` or
/// `"recursive"`), or why `solver.formulation = "recursive"` is refused.
/// `auto` picks the recursive one for rigid models from
/// [`AUTO_RECURSIVE_MIN_BODIES`] bodies and for models with a flexible body
/// from [`AUTO_RECURSIVE_MIN_FLEX_BODIES`] bodies, the global one below.
pub fn formulation_for(model: &Model) -> Result<&'static str, recursive::Unsupported> {
    Ok(match choose_formulation(model)? {
        Some(_) => "recursive",
        None => "global",
    })
}

impl Simulation {
    /// Sets up the model's initial state with zero inputs.
    ///
    /// Panics where [`Simulation::try_new`] fails: only for
    /// `solver.formulation = "recursive"` on a model the recursive
    /// formulation does not support (never for `global` or `auto`).
    pub fn new(model: Model) -> Simulation {
        Simulation::try_new(model).unwrap_or_else(|e| panic!("{e}"))
    }

    /// Sets up the model's initial state with zero inputs, with the
    /// formulation of `solver.formulation`; fails (with the reason) when
    /// `recursive` is asked for a model that formulation does not support.
    pub fn try_new(model: Model) -> Result<Simulation, String> {
        let rec = choose_formulation(&model)
            .map_err(|e| format!("solver.formulation = \"recursive\": {e}"))?;
        let state = State::initial(&model);
        let inputs = Inputs::new(&model);
        let ws = Workspace::new(&model);
        let n = state.x.len();
        let integrator = match model.solver.method {
            Method::Rk4 => Integrator::Rk4(Rk4::new(n)),
            Method::Dopri5 => Integrator::Dopri5(Dopri5::new(n, model.solver.step)),
        };
        let quat_offsets = model
            .bodies
            .iter()
            .filter_map(|b| b.joint.quat_offset().map(|o| b.q_offset + o))
            .collect();
        Ok(Simulation {
            model,
            state,
            inputs,
            ws,
            rec,
            integrator,
            quat_offsets,
            quat_norm_drift: 0.0,
            rollback: vec![0.0; n],
        })
    }

    /// The formulation the integrator uses: `"global"` or `"recursive"`.
    pub fn formulation_in_use(&self) -> &'static str {
        if self.rec.is_some() {
            "recursive"
        } else {
            "global"
        }
    }

    /// The evolving part of the simulation.
    pub fn snapshot(&self) -> Snapshot {
        Snapshot {
            state: self.state.clone(),
            inputs: self.inputs.clone(),
            quat_norm_drift: self.quat_norm_drift,
            step_size: match &self.integrator {
                Integrator::Rk4(_) => 0.0,
                Integrator::Dopri5(d) => d.h,
            },
        }
    }

    /// Restores a snapshot taken from a simulation of the same model
    /// (allocation-free when the sizes match).
    pub fn restore(&mut self, s: &Snapshot) {
        self.state.t = s.state.t;
        self.state.x.copy_from_slice(&s.state.x);
        self.inputs.copy_from(&s.inputs);
        self.quat_norm_drift = s.quat_norm_drift;
        if let Integrator::Dopri5(d) = &mut self.integrator {
            d.h = s.step_size;
            d.invalidate();
        }
    }

    pub fn layout(&self) -> StateLayout {
        self.ws.layout
    }

    /// Call after changing `inputs`: a prescribed gimbal whose rate command
    /// changed takes the new rate through a momentum-conserving impulse
    /// (eq. (7.4)); the integrator's stored derivative is dropped.
    pub fn inputs_changed(&mut self) -> Result<(), SimError> {
        if let Integrator::Dopri5(d) = &mut self.integrator {
            d.invalidate();
        }
        let l = self.ws.layout;
        let nu = l.nu;
        let mut any = false;
        for (i, d) in self.model.devices.iter().enumerate() {
            if d.gimbal == Channel::Prescribed
                && self.state.x[l.gamma_dot().start + i] != self.inputs.gamma_dot_cmd[i]
            {
                any = true;
            }
        }
        if !any {
            return Ok(());
        }
        let t = self.state.t;
        let map = |error| SimError::Dynamics { t, error };
        accelerations(&self.model, &mut self.ws, &self.state.x, &self.inputs).map_err(map)?;
        let before = system_quantities(&self.model, &self.ws, &self.state.x).kinetic;
        // Jumps of the kinematic speeds: Δγ̇ for prescribed gimbals, 0 else.
        let ws = &mut self.ws;
        for &k in &ws.kinematic {
            ws.zdot[k] = 0.0;
        }
        for (i, d) in self.model.devices.iter().enumerate() {
            if d.gimbal == Channel::Prescribed {
                ws.zdot[nu + i] =
                    self.inputs.gamma_dot_cmd[i] - self.state.x[l.gamma_dot().start + i];
            }
        }
        // M_ff Δz_f = −M_fk Δz_k (no impulsive force on the free speeds).
        solve_free(ws, false).map_err(map)?;
        let x = &mut self.state.x;
        for &a in ws.free.iter() {
            let idx = if a < nu {
                l.nq + a
            } else if a < nu + l.nd {
                l.gamma_dot().start + (a - nu)
            } else {
                l.omega().start + (a - nu - l.nd)
            };
            x[idx] += ws.zdot[a];
        }
        for (i, d) in self.model.devices.iter().enumerate() {
            if d.gimbal == Channel::Prescribed {
                x[l.gamma_dot().start + i] = self.inputs.gamma_dot_cmd[i];
            }
        }
        accelerations(&self.model, &mut self.ws, &self.state.x, &self.inputs).map_err(map)?;
        let after = system_quantities(&self.model, &self.ws, &self.state.x).kinetic;
        // The motors do the impulsive work: the whole change of kinetic energy.
        self.state.x[l.w_motor()] += after - before;
        Ok(())
    }

    /// Advances from `state.t` to exactly `t_end`. On failure the state is
    /// left at the start time (the last successful time).
    pub fn advance_to(&mut self, t_end: f64) -> Result<(), SimError> {
        let t0 = self.state.t;
        if t_end <= t0 {
            return Ok(());
        }
        self.rollback.copy_from_slice(&self.state.x);
        let mut sys = Dynamics {
            model: &self.model,
            ws: &mut self.ws,
            rec: self.rec.as_mut(),
            inputs: &self.inputs,
            quat_offsets: &self.quat_offsets,
            norm_drift: &mut self.quat_norm_drift,
        };
        let sol = &self.model.solver;
        let result = match &mut self.integrator {
            Integrator::Rk4(r) => r.integrate(&mut sys, t0, t_end, &mut self.state.x, sol.step),
            Integrator::Dopri5(d) => {
                let tol = Tolerances {
                    rtol: sol.rtol,
                    atol: sol.atol,
                    h_max: sol.max_step,
                    h_min: sol.min_step,
                };
                d.integrate(&mut sys, t0, t_end, &mut self.state.x, &tol)
            }
        };
        match result {
            Ok(()) => {
                self.state.t = t_end;
                Ok(())
            }
            Err(e) => {
                // Back to the last successful time, `t0`.
                self.state.x.copy_from_slice(&self.rollback);
                if let Integrator::Dopri5(d) = &mut self.integrator {
                    d.invalidate();
                }
                Err(match e {
                    StepError::Dynamics(error) => SimError::Dynamics { t: t0, error },
                    StepError::StepTooSmall { t, h } => SimError::ToleranceNotMet { t, h },
                })
            }
        }
    }

    /// Evaluates accelerations, motor torques and kinematics at the current
    /// state into the workspace, and returns the system quantities.
    pub fn evaluate(&mut self) -> Result<SystemQuantities, SimError> {
        let t = self.state.t;
        accelerations(&self.model, &mut self.ws, &self.state.x, &self.inputs)
            .map_err(|error| SimError::Dynamics { t, error })?;
        Ok(system_quantities(&self.model, &self.ws, &self.state.x))
    }

    /// Restores the initial state and zero inputs.
    pub fn reset(&mut self) {
        *self = Simulation::new(self.model.clone());
    }
}
