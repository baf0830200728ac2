//! Inputs that ramp across a step (FMI 2.0 `fmi2SetRealInputDerivatives`,
//! docs/fmu.md): `w(t) = w + ẇ (t − t₀)` from the start `t₀` of the step,
//! for the integrator's stages. One function gives the inputs at a time.

use crate::system::Inputs;

/// The slopes `ẇ` of the inputs (zero: held), with scratch for the inputs at
/// a stage time.
#[derive(Debug, Clone)]
pub struct InputRamp {
    pub slopes: Inputs,
    at: Inputs,
    /// Some slope is non-zero.
    pub active: bool,
}

/// Every value of the inputs, in one fixed order (for elementwise maps).
fn values(w: &Inputs) -> impl Iterator<Item = &f64> {
    w.u_g_cmd
        .iter()
        .chain(&w.u_s_cmd)
        .chain(&w.gamma_dot_cmd)
        .chain(&w.omega_cmd)
        .chain(&w.omega_dot_cmd)
        .chain(&w.tau)
        .chain(&w.u_cmd)
        .chain(&w.q_cmd)
        .chain(w.f_ext.iter().flat_map(|v| v.iter()))
        .chain(w.t_ext.iter().flat_map(|v| v.iter()))
        .chain(w.load_f.iter().flat_map(|v| v.iter()))
        .chain(w.load_t.iter().flat_map(|v| v.iter()))
}

fn values_mut(w: &mut Inputs) -> impl Iterator<Item = &mut f64> {
    w.u_g_cmd
        .iter_mut()
        .chain(w.u_s_cmd.iter_mut())
        .chain(w.gamma_dot_cmd.iter_mut())
        .chain(w.omega_cmd.iter_mut())
        .chain(w.omega_dot_cmd.iter_mut())
        .chain(w.tau.iter_mut())
        .chain(w.u_cmd.iter_mut())
        .chain(w.q_cmd.iter_mut())
        .chain(w.f_ext.iter_mut().flat_map(|v| v.iter_mut()))
        .chain(w.t_ext.iter_mut().flat_map(|v| v.iter_mut()))
        .chain(w.load_f.iter_mut().flat_map(|v| v.iter_mut()))
        .chain(w.load_t.iter_mut().flat_map(|v| v.iter_mut()))
}

impl InputRamp {
    /// No ramp (every slope 0) for inputs shaped like `w`.
    pub fn new(w: &Inputs) -> InputRamp {
        let mut slopes = w.clone();
        values_mut(&mut slopes).for_each(|v| *v = 0.0);
        InputRamp {
            at: slopes.clone(),
            slopes,
            active: false,
        }
    }

    /// Sets every slope to 0.
    pub fn clear(&mut self) {
        values_mut(&mut self.slopes).for_each(|v| *v = 0.0);
        self.active = false;
    }

    /// After a slope was written: whether any is non-zero.
    pub fn refresh(&mut self) {
        self.active = values(&self.slopes).any(|&v| v != 0.0);
    }

    /// The inputs at `dt` after the start of the ramp, `w + ẇ dt`
    /// (allocation-free).
    pub fn at(&mut self, w: &Inputs, dt: f64) -> &Inputs {
        self.at.copy_from(w);
        for (a, s) in values_mut(&mut self.at).zip(values(&self.slopes)) {
            *a += s * dt;
        }
        &self.at
    }

    /// Moves `w` along the ramp by `dt` (the end of a step).
    pub fn advance(&self, w: &mut Inputs, dt: f64) {
        for (a, s) in values_mut(w).zip(values(&self.slopes)) {
            *a += s * dt;
        }
    }
}
