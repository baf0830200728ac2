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
