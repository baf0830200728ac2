//! The formulation a simulation integrates with, chosen once from
//! `solver.formulation` (docs/recursive.md §8).

use crate::dynamics;
use crate::model::schema::Formulation as Choice;
use crate::model::Model;
use crate::recursive;
use crate::system::{Formulation, Inputs, Motion, MotorTorques, Solved, StateLayout};

/// Rigid models with at least this many bodies run the recursive
/// formulation under `formulation = "auto"` (the measured crossover of the
/// derivative cost, `docs/recursive.md` §7: rigid chain ≈ 14–17, tree ≈
/// 15–19 bodies).
pub const AUTO_RECURSIVE_MIN_BODIES: usize = 16;

/// Models with a flexible body and at least this many bodies run the
/// recursive formulation under `formulation = "auto"` (`docs/recursive.md`
/// §7–8, measured with every beam and nodal body in its invariant form:
/// instructions per derivative global / recursive, the spin-up (2 bodies)
/// 20.2 k / 31.0 k, the flexible-array bus (3) 69.6 k / 60.0 k, the space
/// robot 103.9 k / 73.0 k, the flexible tree (8) 184.5 k / 111.8 k).
pub const AUTO_RECURSIVE_MIN_FLEX_BODIES: usize = 3;

/// One formulation's workspace: the only one a simulation carries.
#[derive(Debug, Clone)]
pub enum Engine {
    Global(Box<dynamics::Workspace>),
    Recursive(Box<recursive::Workspace>),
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

impl Engine {
    /// The global-matrix formulation (every model).
    pub fn global(model: &Model) -> Engine {
        Engine::Global(Box::new(dynamics::Workspace::new(model)))
    }

    /// The recursive formulation, or why it cannot run `model`.
    pub fn recursive(model: &Model) -> Result<Engine, recursive::Unsupported> {
        recursive::Workspace::try_new(model).map(|w| Engine::Recursive(Box::new(w)))
    }

    /// The formulation `solver.formulation` asks for: `auto` picks the
    /// recursive one for rigid models from [`AUTO_RECURSIVE_MIN_BODIES`]
    /// bodies and for models with a flexible body from
    /// [`AUTO_RECURSIVE_MIN_FLEX_BODIES`] bodies (when it supports the
    /// model), the global one otherwise; `recursive` fails with the reason
    /// on a model the recursion does not support.
    pub fn for_model(model: &Model) -> Result<Engine, recursive::Unsupported> {
        match model.solver.formulation {
            Choice::Global => Ok(Engine::global(model)),
            Choice::Recursive => Engine::recursive(model),
            Choice::Auto if model.bodies.len() >= auto_threshold(model) => {
                Ok(Engine::recursive(model).unwrap_or_else(|_| Engine::global(model)))
            }
            Choice::Auto => Ok(Engine::global(model)),
        }
    }

    /// `"global"` or `"recursive"`.
    pub fn name(&self) -> &'static str {
        match self {
            Engine::Global(_) => "global",
            Engine::Recursive(_) => "recursive",
        }
    }
}

/// The formulation a simulation of `model` uses (`"global"` or
/// `"recursive"`), or why `solver.formulation = "recursive"` is refused.
pub fn formulation_for(model: &Model) -> Result<&'static str, recursive::Unsupported> {
    let use_recursion = match model.solver.formulation {
        Choice::Global => false,
        Choice::Recursive => {
            recursive::check_supported(model)?;
            true
        }
        Choice::Auto => {
            model.bodies.len() >= auto_threshold(model) && recursive::check_supported(model).is_ok()
        }
    };
    Ok(if use_recursion { "recursive" } else { "global" })
}

/// Calls `$call` on the engine's workspace: a `match`, so that the
/// integrator's derivative is monomorphised and inlined per formulation.
macro_rules! dispatch {
    ($engine:expr, $w:ident => $call:expr) => {
        match $engine {
            Engine::Global($w) => $call,
            Engine::Recursive($w) => $call,
        }
    };
}

impl Formulation for Engine {
    fn layout(&self) -> StateLayout {
        dispatch!(self, w => w.layout())
    }
    fn accelerations(&mut self, model: &Model, x: &[f64], inputs: &Inputs) -> Solved {
        dispatch!(self, w => w.accelerations(model, x, inputs))
    }
    fn zdot(&self) -> &[f64] {
        dispatch!(self, w => w.zdot())
    }
    fn state_derivative_direct(
        &mut self,
        model: &Model,
        inputs: &Inputs,
        x: &[f64],
        dx: &mut [f64],
    ) -> Option<Solved> {
        dispatch!(self, w => w.state_derivative_direct(model, inputs, x, dx))
    }
    fn motor_torques(&self, i: usize) -> MotorTorques {
        dispatch!(self, w => w.motor_torques(i))
    }
    fn drive_impulse(
        &mut self,
        model: &Model,
        x: &[f64],
        inputs: &Inputs,
        jump: &[f64],
        hinge_jump: &[f64],
    ) -> Solved {
        dispatch!(self, w => w.drive_impulse(model, x, inputs, jump, hinge_jump))
    }
    fn set_time(&mut self, t: f64) {
        dispatch!(self, w => w.set_time(t))
    }
    fn hinge_drive_forces(&self) -> &[f64] {
        dispatch!(self, w => w.hinge_drive_forces())
    }
    fn motion(&self, model: &Model, x: &[f64], out: &mut Motion) {
        dispatch!(self, w => w.motion(model, x, out))
    }
    fn external_power(&self) -> f64 {
        dispatch!(self, w => w.external_power())
    }
}
