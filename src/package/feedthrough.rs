//! Which outputs depend directly on which inputs: the `dependencies` of
//! `ModelStructure/Outputs` (docs/fmu.md).
//!
//! An output depends on an input at the same instant when the input enters
//! its evaluation: a motor torque on its command (torque drive, the servo law
//! (5.8)), the speeds and everything computed from them on a prescribed
//! gimbal rate (the impulse (7.4)), a required torque ((5.6)–(5.7)) on every
//! force. Rather than restating those rules, the packager probes the
//! evaluation itself: the derivative of every output by every input
//! ([`Simulation::output_input_derivative`]) at two generic states (turned
//! gimbals, moving bodies, inputs off their held values, from a fixed
//! pseudo-random sequence). An output depends on an input when that
//! derivative is above round-off ([`NOISE`]) at one of them (two states make
//! an accidental zero — a quadratic at its vertex — unlikely).

use crate::model::{Channel, Model};
use crate::parameters::{FmuKind, FmuTable};
use crate::simulation::{OutputDerivatives, Simulation};
use crate::system::StateLayout;
use crate::variables::Var;

/// A derivative below `NOISE · max(1, |y|) / max(1, |u|)` is round-off, not
/// a dependency: an input can enter an output's evaluation and cancel (a
/// prescribed gimbal's impulse conserves `system.H` and `system.p`, which
/// then move by ~1e-12 per unit of the rate). The round-off of the
/// derivative (relative step 1e-3) is ~1e-16 / 1e-3 of what the output is
/// computed from; the smallest true dependency of the examples is ~1e-8 (a
/// bus's inertial z velocity on a gimbal's impulse, through the centre of
/// mass's small offset).
const NOISE: f64 = 1e-9;

/// A small deterministic pseudo-random sequence in `[-1, 1)` (xorshift64).
struct Sequence(u64);

impl Sequence {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }
}

/// Moves the simulation to a generic state: hinge coordinates (quaternions
/// normalized again), gimbal angles, free gimbal rates, free wheel speeds
/// and hinge speeds perturbed, every input moved
/// a little off the state's rate (by far less than a servo needs to reach a
/// torque limit of the examples' size).
fn generic_state(sim: &mut Simulation, seed: u64) {
    let mut r = Sequence(seed);
    let model = sim.model.clone();
    let l = StateLayout::of(&model);
    let x = &mut sim.state_mut().x;
    // A generic attitude and configuration too: at the identity, say, the
    // inertial z velocity of a bus does not see a gimbal's impulse.
    for k in 0..l.nq {
        x[k] += 0.05 * r.next();
    }
    for b in &model.bodies {
        if let Some(o) = b.joint.quat_offset() {
            let q = &mut x[b.q_offset + o..b.q_offset + o + 4];
            let n = q.iter().map(|v| v * v).sum::<f64>().sqrt();
            q.iter_mut().for_each(|v| *v /= n);
        }
    }
    for k in l.u() {
        x[k] += 0.05 * r.next();
    }
    for (i, d) in model.devices.iter().enumerate() {
        x[l.gamma().start + i] += 0.5 * r.next();
        if d.gimbal != Channel::Locked {
            x[l.gamma_dot().start + i] += 0.05 * r.next();
        }
        if d.wheel != Channel::Locked {
            x[l.omega().start + i] += 5.0 * r.next();
        }
    }
    let state = sim.state().x.clone();
    let inputs = sim.inputs_mut();
    for (i, _) in model.devices.iter().enumerate() {
        inputs.gamma_dot_cmd[i] = state[l.gamma_dot().start + i] + 1e-3 * r.next();
        inputs.omega_cmd[i] = state[l.omega().start + i] + 1e-3 * r.next();
        inputs.u_g_cmd[i] = 1e-3 * r.next();
        inputs.u_s_cmd[i] = 1e-3 * r.next();
        inputs.omega_dot_cmd[i] = 1e-3 * r.next();
    }
    for v in inputs.tau.iter_mut() {
        *v = 1e-3 * r.next();
    }
    let loads = inputs.load_f.iter_mut().chain(inputs.load_t.iter_mut());
    for f in inputs
        .f_ext
        .iter_mut()
        .chain(inputs.t_ext.iter_mut())
        .chain(loads)
    {
        for v in f.iter_mut() {
            *v = 1e-3 * r.next();
        }
    }
}

/// For each output of `table` (in order), the value references of the
/// inputs it depends on directly; `None` when the model cannot be simulated
/// here (then every output may depend on every input).
pub fn output_dependencies(model: &Model, table: &FmuTable) -> Option<Vec<Vec<usize>>> {
    let var_of = |v: &crate::parameters::FmuVariable| match v.kind {
        FmuKind::Var(var) => Some(var),
        _ => None,
    };
    let outputs: Vec<Var> = table.outputs().filter_map(|(_, v)| var_of(v)).collect();
    let inputs: Vec<(usize, Var)> = table
        .inputs()
        .filter_map(|(vr, v)| var_of(v).map(|var| (vr, var)))
        .collect();
    let mut deps = vec![Vec::new(); outputs.len()];
    let mut column = vec![0.0; outputs.len()];
    for seed in [0x9E37_79B9_7F4A_7C15, 0xD1B5_4A32_D192_ED03] {
        let mut sim = Simulation::try_new(model.clone()).ok()?;
        generic_state(&mut sim, seed);
        let mut scratch = OutputDerivatives::new(&sim, outputs.len());
        let y: Vec<f64> = {
            let o = sim.evaluate().ok()?;
            outputs.iter().map(|&v| o.read(v).abs().max(1.0)).collect()
        };
        for &(vr, var) in &inputs {
            let u = crate::variables::read_input(sim.inputs(), var)?
                .abs()
                .max(1.0);
            sim.output_input_derivative(&outputs, &[var], &[1.0], &mut column, &mut scratch)
                .ok()?;
            for ((d, &c), &y) in deps.iter_mut().zip(&column).zip(&y) {
                if c.abs() * u > NOISE * y && !d.contains(&vr) {
                    d.push(vr);
                }
            }
        }
    }
    for d in &mut deps {
        d.sort_unstable();
    }
    Some(deps)
}
