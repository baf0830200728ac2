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
    fn impulse(&mut self, model: &Model, x: &[f64], inputs: &Inputs, jump: &[f64]) -> Solved {
        self.drive_impulse(model, x, inputs, jump, &[])
    }

    /// As [`Formulation::impulse`], with the rates of the prescribed hinge
    /// coordinates jumping too: `hinge_jump` per hinge speed index (read
    /// on the prescribed ones; empty: no hinge jump), eq. (7.8).
    fn drive_impulse(
        &mut self,
        model: &Model,
        x: &[f64],
        inputs: &Inputs,
        jump: &[f64],
        hinge_jump: &[f64],
    ) -> Solved;

    /// Sets the time of the following evaluations: the profiles of the
    /// prescribed hinge drives read it (docs/derivation.md §7.5).
    fn set_time(&mut self, t: f64);

    /// The generalized force of each hinge drive after
    /// [`Formulation::accelerations`], per speed index (modal speeds 0):
    /// the actuator input (free), the servo's output, or the force a
    /// prescribed coordinate requires (eq. (7.7)).
    fn hinge_drive_forces(&self) -> &[f64];

    /// The motion of every body and device frame at the state of the last
    /// [`Formulation::accelerations`] call, and the motor torques, into `out`.
    fn motion(&self, model: &Model, x: &[f64], out: &mut Motion);

    /// The whole state derivative of eq. (7.3) (what [`derivative`]
    /// computes) when the formulation has a dedicated one — the rigid
    /// cluster's, docs/derivation.md §15 — writing `dx`; `None` (the
    /// default): [`derivative`] packs it from the accelerations.
    fn state_derivative_direct(
        &mut self,
        _model: &Model,
        _inputs: &Inputs,
        _x: &[f64],
        _dx: &mut [f64],
    ) -> Option<Solved> {
        None
    }

    /// The power of the external loads (origin and point loads) at the
    /// state and inputs of the last [`Formulation::accelerations`] call,
    /// `Ẇ_ext` (docs/derivation.md (13.5)).
    fn external_power(&self) -> f64;
}

/// State derivative `ẋ = f(x, inputs)` of any formulation, eq. (7.3),
/// with the hinge drives' power `Σ τ_drive,k u_k` added to the motors'
/// (eq. (7.14)). Allocation-free.
pub fn derivative<F: Formulation + ?Sized>(
    f: &mut F,
    model: &Model,
    inputs: &Inputs,
    x: &[f64],
    dx: &mut [f64],
) -> Solved {
    if let Some(r) = f.state_derivative_direct(model, inputs, x, dx) {
        return r;
    }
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
    let l = f.layout();
    dx[l.w_ext()] = f.external_power();
    let power: f64 = f
        .hinge_drive_forces()
        .iter()
        .zip(&x[l.u()])
        .map(|(t, u)| t * u)
        .sum();
    dx[l.w_motor()] += power;
    Ok(())
}
