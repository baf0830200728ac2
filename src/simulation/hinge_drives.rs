//! The simulation's side of the hinge drives (docs/derivation.md §7.5):
//! the impulse when the rate command of a prescribed `input` coordinate
//! jumps (eq. (7.8)), and the profile coordinates put back on their
//! analytic profile at every communication point.

use crate::model::{HingeDrive, Model, Profile};
use crate::system::{Inputs, StateLayout};

/// Where the prescribed hinge coordinates are, and the jumps' scratch.
#[derive(Debug, Clone)]
pub(super) struct HingeDrives {
    /// Speed indices of the `input`-profile coordinates.
    input_speeds: Vec<usize>,
    /// `(q index, speed index, body, coordinate)` of the profile coordinates.
    profiled: Vec<(usize, usize, usize, usize)>,
    /// Rate jumps per speed index (empty when no coordinate reads `u_cmd`).
    jump: Vec<f64>,
}

impl HingeDrives {
    pub(super) fn new(model: &Model) -> HingeDrives {
        let (mut input_speeds, mut profiled) = (Vec::new(), Vec::new());
        for (j, b) in model.bodies.iter().enumerate() {
            for (k, d) in b.joint.drives.iter().enumerate() {
                match d {
                    HingeDrive::Prescribed(Profile::Input) => input_speeds.push(b.u_offset + k),
                    HingeDrive::Prescribed(_) => {
                        profiled.push((b.q_offset + k, b.u_offset + k, j, k))
                    }
                    _ => {}
                }
            }
        }
        let jump = if input_speeds.is_empty() {
            Vec::new()
        } else {
            vec![0.0; model.nu]
        };
        HingeDrives {
            input_speeds,
            profiled,
            jump,
        }
    }

    /// The jumps `u_cmd − u` of the input-profile coordinates at state
    /// `x` (scratch, per speed index; empty without such coordinates), and
    /// whether any is non-zero.
    pub(super) fn jumps(&mut self, inputs: &Inputs, x: &[f64], l: StateLayout) -> (&[f64], bool) {
        let mut any = false;
        for &idx in &self.input_speeds {
            self.jump[idx] = inputs.u_cmd[idx] - x[l.nq + idx];
            any |= self.jump[idx] != 0.0;
        }
        (&self.jump, any)
    }

    /// After the impulse, the input-profile rates are the commands exactly.
    pub(super) fn hold_commanded_rates(&self, inputs: &Inputs, x: &mut [f64], l: StateLayout) {
        for &idx in &self.input_speeds {
            x[l.nq + idx] = inputs.u_cmd[idx];
        }
    }

    /// Whether some coordinate follows a profile of the model file.
    pub(super) fn any_profiled(&self) -> bool {
        !self.profiled.is_empty()
    }

    /// Puts every profile coordinate's `q`, `u` on its profile at `t`
    /// (eq. (7.9)–(7.11)), so that the integration error does not add up.
    pub(super) fn snap_to_profiles(&self, model: &Model, t: f64, x: &mut [f64], l: StateLayout) {
        let tau = t - model.simulation.t_start;
        for &(qi, ui, j, k) in &self.profiled {
            if let HingeDrive::Prescribed(p) = &model.bodies[j].joint.drives[k] {
                if let Some(pt) = p.at(t, tau) {
                    x[qi] = pt.q;
                    x[l.nq + ui] = pt.u;
                }
            }
        }
    }
}
