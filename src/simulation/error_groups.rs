//! The state group of every component of the state vector, for the error
//! norm of the adaptive solvers (docs/solvers.md §3).

use crate::integrate::weights::{ErrorWeights, StateGroup};
use crate::model::Model;
use crate::system::StateLayout;

/// The group of each component of `x = [q | u | γ | γ̇ | Ω | W_motor]`.
pub fn groups(model: &Model) -> Vec<StateGroup> {
    let l = StateLayout::of(model);
    let mut g = vec![StateGroup::HingeCoordinate; l.len()];
    for i in l.u() {
        g[i] = StateGroup::Rate;
    }
    for b in &model.bodies {
        if let Some(o) = b.joint.quat_offset() {
            let s = b.q_offset + o;
            g[s..s + 4].fill(StateGroup::Attitude);
        }
        if let Some(f) = &b.flex {
            g[f.q_offset..f.q_offset + f.n_modes].fill(StateGroup::Modal);
            let u = l.nq + f.u_offset;
            g[u..u + f.n_modes].fill(StateGroup::Modal);
        }
    }
    g[l.gamma()].fill(StateGroup::GimbalAngle);
    g[l.gamma_dot()].fill(StateGroup::GimbalRate);
    g[l.omega()].fill(StateGroup::WheelSpeed);
    g[l.w_motor()] = StateGroup::MotorWork;
    g
}

/// The error weights of the model's state (eq. (S4)).
pub fn weights(model: &Model) -> ErrorWeights {
    ErrorWeights::of_groups(&groups(model))
}
