//! What a formulation of the equations of motion provides, and the one
//! state derivative built on it (docs/derivation.md §7, docs/recursive.md
//! §6). The global-matrix engine ([`crate::dynamics::Workspace`]) and the
//! recursive one ([`crate::recursive::Workspace`]) implement
//! [`Formulation`]; the simulation, the analyses and the agreement tests
//! use them only through it.

use super::error::Solved;
use super::motion::{Motion, MotorTorques};
use super::state::{state_derivative, Inputs, StateLayout};
use crate::model::Model;

/// One formulation's scratch space for one model: every method is
/// allocation-free.
pub trait Formulation {
    /// The state layout of the model this workspace was made for.
    fn layout(&self) -> StateLayout;

    /// Forward dynamics at state `x`: afterwards [`Formulation::zdot`]
    /// holds the augmented accelerations `ż = [u̇ | γ̈ | Ω̇]` and
    /// [`Formulation::motor_torques`] the applied or required motor torques
    /// (docs/derivation.md (7.1)–(7.2)).
    fn accelerations(&mut self, model: &Model, x: &[f64], inputs: &Inputs) -> Solved;

    /// The augmented accelerations (or, after [`Formulation::impulse`], the
    /// speed jumps) of the last call.
    fn zdot(&self) -> &[f64];

    /// Motor torques of device `i` after [`Formulation::accelerations`].
    fn motor_torques(&self, i: usize) -> MotorTorques;

    /// The jumps `Δz = [Δu | Δγ̇ | ΔΩ]` of the speeds when the rates of the
    /// prescribed gimbals jump by `jump` (per device; zero for the
    /// others) at configuration `x` (the impulse does not depend on the
    /// speeds or on `inputs`), with no impulsive force on the free
    /// speeds: `M_ff Δz_f = −M_fk Δz_k` (docs/derivation.md (7.4)). The
    /// result is in [`Formulation::zdot`].
    fn impulse(&mut self, model: &Model, x: &[f64], inputs: &Inputs, jump: &[f64]) -> Solved;

    /// The motion of every body and device frame at the state of the last
    /// [`Formulation::accelerations`] call, and the motor torques, into `out`.
    fn motion(&self, model: &Model, x: &[f64], out: &mut Motion);

    /// The power of the external loads (origin and point loads) at the
    /// state and inputs of the last [`Formulation::accelerations`] call,
    /// `Ẇ_ext` (docs/derivation.md (14.5)).
    fn external_power(&self) -> f64;
}

/// State derivative `ẋ = f(x, inputs)` of any formulation, eq. (7.3).
/// Allocation-free.
pub fn derivative<F: Formulation + ?Sized>(
    f: &mut F,
    model: &Model,
    inputs: &Inputs,
    x: &[f64],
    dx: &mut [f64],
) -> Solved {
    f.accelerations(model, x, inputs)?;
    let f = &*f;
    state_derivative(
        model,
        f.layout(),
        x,
        f.zdot(),
        |i| {
            let t = f.motor_torques(i);
            (t.u_g, t.u_s)
        },
        dx,
    );
    dx[f.layout().w_ext()] = f.external_power();
    Ok(())
}
