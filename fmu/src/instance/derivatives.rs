//! `fmi2GetDirectionalDerivative` (docs/fmu.md): the derivatives of the
//! outputs by the inputs at the current communication point, from the
//! engine's central difference ([`Simulation::output_input_derivative`],
//! exact up to round-off for this FMU's outputs, which are at most quadratic
//! in the inputs at a fixed state). A co-simulation FMU exposes no
//! continuous states, so the knowns are inputs and the unknowns outputs.
//! Nothing is allocated once the instance is set up.
//!
//! [`Simulation::output_input_derivative`]: gyroflex::simulation::Simulation::output_input_derivative

use super::{Fault, Instance, Res};
use crate::fmi2::fmi2ValueReference;
use crate::machine::State;
use gyroflex::parameters::{FmuCausality, FmuKind};
use gyroflex::simulation::OutputDerivatives;
use gyroflex::variables::Var;

/// Buffers of the derivative calls, sized once per model.
#[derive(Debug, Clone)]
pub struct DerivativeBuffers {
    pub scratch: OutputDerivatives,
    unknowns: Vec<Var>,
    knowns: Vec<Var>,
    dw: Vec<f64>,
}

impl DerivativeBuffers {
    pub fn new(sim: &gyroflex::simulation::Simulation, n_variables: usize) -> DerivativeBuffers {
        DerivativeBuffers {
            scratch: OutputDerivatives::new(sim, n_variables),
            unknowns: Vec::with_capacity(n_variables),
            knowns: Vec::with_capacity(n_variables),
            dw: Vec::with_capacity(n_variables),
        }
    }
}

const F: &str = "fmi2GetDirectionalDerivative";

impl Instance {
    /// The variable of value reference `vr` if its causality is `want`.
    fn var_with(&self, vr: fmi2ValueReference, want: FmuCausality, what: &str) -> Res<Var> {
        let i = self.variable(vr)?;
        let v = &self.table.variables[i];
        match (v.causality, v.kind) {
            (c, FmuKind::Var(var)) if c == want => Ok(var),
            _ => Err(Fault::error(format!(
                "{F}: {} (value reference {vr}) is not {what}",
                v.name
            ))),
        }
    }

    /// `dvUnknown = (∂y/∂u) dvKnown` for outputs `unknowns` and inputs
    /// `knowns` (a known listed twice counts with the sum of its entries).
    pub fn directional_derivative(
        &mut self,
        unknowns: &[fmi2ValueReference],
        knowns: &[fmi2ValueReference],
        dv_known: &[f64],
        dv_unknown: &mut [f64],
    ) -> Res {
        if let Some(x) = dv_known.iter().find(|x| !x.is_finite()) {
            return Err(Fault::error(format!(
                "{F}: expected finite dvKnown, found {x}"
            )));
        }
        if self.state == State::InitializationMode {
            self.apply_parameters()?;
        }
        let mut b = self
            .derivatives
            .take()
            .ok_or_else(|| Fault::error(format!("{F}: no buffers (internal error)")))?;
        let r = self.directional_derivative_with(&mut b, unknowns, knowns, dv_known, dv_unknown);
        self.derivatives = Some(b);
        r
    }

    fn directional_derivative_with(
        &mut self,
        b: &mut DerivativeBuffers,
        unknowns: &[fmi2ValueReference],
        knowns: &[fmi2ValueReference],
        dv_known: &[f64],
        dv_unknown: &mut [f64],
    ) -> Res {
        b.knowns.clear();
        b.dw.clear();
        for (&vr, &d) in knowns.iter().zip(dv_known) {
            let var = self.var_with(
                vr,
                FmuCausality::Input,
                "an input (the knowns of this co-simulation FMU are its inputs)",
            )?;
            match b.knowns.iter().position(|&k| k == var) {
                Some(k) => b.dw[k] += d,
                None => {
                    b.knowns.push(var);
                    b.dw.push(d);
                }
            }
        }
        let chunk = b.unknowns.capacity().max(1);
        for (u, out) in unknowns.chunks(chunk).zip(dv_unknown.chunks_mut(chunk)) {
            b.unknowns.clear();
            for &vr in u {
                let var = self.var_with(
                    vr,
                    FmuCausality::Output,
                    "an output (the unknowns of this co-simulation FMU are its outputs)",
                )?;
                b.unknowns.push(var);
            }
            self.sim
                .output_input_derivative(&b.unknowns, &b.knowns, &b.dw, out, &mut b.scratch)
                .map_err(|e| Fault::error(format!("{F}: cannot evaluate the outputs: {e}")))?;
        }
        Ok(())
    }
}

impl Instance {
    /// `fmi2SetRealInputDerivatives`: first derivatives of inputs, with
    /// which they ramp across the following steps (`w(t) = w + ẇ (t − t₀)`,
    /// until `fmi2SetReal` sets the input again, which holds it). A
    /// prescribed gimbal rate cannot ramp (its jumps are impulses, and a
    /// ramp would be a prescribed gimbal acceleration the engine does not
    /// take): refused.
    pub fn set_input_derivatives(
        &mut self,
        vrs: &[fmi2ValueReference],
        orders: &[i32],
        values: &[f64],
    ) -> Res {
        const G: &str = "fmi2SetRealInputDerivatives";
        for ((&vr, &order), &x) in vrs.iter().zip(orders).zip(values) {
            let i = self.variable(vr)?;
            let v = &self.table.variables[i];
            let var = match (v.causality, v.kind) {
                (FmuCausality::Input, FmuKind::Var(var)) => var,
                _ => {
                    return Err(Fault::error(format!(
                        "{G}: {} (value reference {vr}) is not an input",
                        v.name
                    )))
                }
            };
            if order != 1 {
                return Err(Fault::error(format!(
                    "{G}: {}: expected order 1 (inputs ramp linearly across a step), found {order}",
                    v.name
                )));
            }
            if !x.is_finite() {
                return Err(Fault::error(format!(
                    "{G}: {}: expected a finite derivative, found {x}",
                    v.name
                )));
            }
            if let Var::GimbalRateCmd(d) = var {
                if self.sim.model.devices[d].gimbal == gyroflex::model::Channel::Prescribed {
                    return Err(Fault::error(format!(
                        "{G}: {}: a prescribed gimbal rate cannot ramp (it is held; its changes are impulses)",
                        v.name
                    )));
                }
            }
        }
        for (&vr, &x) in vrs.iter().zip(values) {
            if let Some(FmuKind::Var(var)) = self.table.variables.get(vr as usize).map(|v| v.kind) {
                gyroflex::variables::write_input(&mut self.sim.ramp.slopes, var, x);
            }
        }
        self.sim.ramp.refresh();
        Ok(())
    }

    /// `fmi2GetRealOutputDerivatives` (order 1): `dy/dt` of outputs at the
    /// current state, the inputs ramping with their derivatives
    /// ([`Simulation::output_time_derivative`], a central difference along
    /// the state derivative, about 1e-11 of the output's scale).
    ///
    /// [`Simulation::output_time_derivative`]: gyroflex::simulation::Simulation::output_time_derivative
    pub fn output_derivatives(
        &mut self,
        vrs: &[fmi2ValueReference],
        orders: &[i32],
        values: &mut [f64],
    ) -> Res {
        const G: &str = "fmi2GetRealOutputDerivatives";
        if let Some(&o) = orders.iter().find(|&&o| o != 1) {
            return Err(Fault::error(format!(
                "{G}: expected order 1 (maxOutputDerivativeOrder=\"1\"), found {o}"
            )));
        }
        let mut b = self
            .derivatives
            .take()
            .ok_or_else(|| Fault::error(format!("{G}: no buffers (internal error)")))?;
        let r = self.output_derivatives_with(&mut b, vrs, values);
        self.derivatives = Some(b);
        r
    }

    fn output_derivatives_with(
        &mut self,
        b: &mut DerivativeBuffers,
        vrs: &[fmi2ValueReference],
        values: &mut [f64],
    ) -> Res {
        b.knowns.clear();
        b.dw.clear();
        for (_, v) in self.table.inputs() {
            if let FmuKind::Var(var) = v.kind {
                let slope =
                    gyroflex::variables::read_input(&self.sim.ramp.slopes, var).unwrap_or(0.0);
                if slope != 0.0 {
                    b.knowns.push(var);
                    b.dw.push(slope);
                }
            }
        }
        let chunk = b.unknowns.capacity().max(1);
        for (u, out) in vrs.chunks(chunk).zip(values.chunks_mut(chunk)) {
            b.unknowns.clear();
            for &vr in u {
                let i = self.variable(vr)?;
                let v = &self.table.variables[i];
                match (v.causality, v.kind) {
                    (FmuCausality::Output, FmuKind::Var(var)) => b.unknowns.push(var),
                    _ => {
                        return Err(Fault::error(format!(
                        "fmi2GetRealOutputDerivatives: {} (value reference {vr}) is not an output",
                        v.name
                    )))
                    }
                }
            }
            self.sim
                .output_time_derivative(&b.unknowns, &b.knowns, &b.dw, out, &mut b.scratch)
                .map_err(|e| {
                    Fault::error(format!(
                        "fmi2GetRealOutputDerivatives: cannot evaluate: {e}"
                    ))
                })?;
        }
        Ok(())
    }
}
