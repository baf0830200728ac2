//! Everything that evolves in a simulation, as a value and as bytes (the
//! FMU's `fmi2GetFMUstate` and serialization, docs/fmu.md).

use crate::model::Model;
use crate::system::{Inputs, State};
use nalgebra::Vector3;

/// Everything that evolves in a [`Simulation`](super::Simulation):
/// restoring a snapshot makes the following steps reproduce bit for bit.
#[derive(Debug, Clone, PartialEq)]
pub struct Snapshot {
    pub state: State,
    pub inputs: Inputs,
    /// Inputs changed since their impulse was last applied.
    pub inputs_pending: bool,
    pub quat_norm_drift: f64,
    /// DOPRI5's next trial step (unused with RK4).
    pub step_size: f64,
}

const SNAPSHOT_MAGIC: &[u8; 8] = b"GYFXSNP2";

/// The input arrays in their serialized order.
fn input_arrays(i: &Inputs) -> [&Vec<f64>; 6] {
    [
        &i.u_g_cmd,
        &i.u_s_cmd,
        &i.gamma_dot_cmd,
        &i.omega_cmd,
        &i.omega_dot_cmd,
        &i.tau,
    ]
}

impl Snapshot {
    /// Serialises to bytes: magic, lengths, then little-endian `f64`s.
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut v: Vec<f64> = Vec::new();
        v.push(self.state.t);
        v.extend_from_slice(&self.state.x);
        for a in input_arrays(&self.inputs) {
            v.extend_from_slice(a);
        }
        for f in self.inputs.f_ext.iter().chain(self.inputs.t_ext.iter()) {
            v.extend_from_slice(f.as_slice());
        }
        v.push(if self.inputs_pending { 1.0 } else { 0.0 });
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
        let mut s = Snapshot {
            state: State::initial(model),
            inputs: Inputs::new(model),
            inputs_pending: false,
            quat_norm_drift: 0.0,
            step_size: 0.0,
        };
        if bytes.len() < 24 || &bytes[..8] != SNAPSHOT_MAGIC {
            return Err("not a gyroflex state (bad header)".into());
        }
        let word = |k: usize| u64::from_le_bytes(bytes[8 * k..8 * k + 8].try_into().unwrap());
        let (nx, nv) = (word(1) as usize, word(2) as usize);
        let expect_nv = s.to_bytes().len() / 8 - 3;
        if nx != s.state.x.len() || nv != expect_nv || bytes.len() != 24 + 8 * nv {
            return Err(format!(
                "the state was saved from another model (sizes {nx}/{nv}, expected {}/{expect_nv})",
                s.state.x.len()
            ));
        }
        let mut it = bytes[24..]
            .chunks_exact(8)
            .map(|c| f64::from_le_bytes(c.try_into().unwrap()));
        let mut fill = |dst: &mut [f64]| dst.iter_mut().for_each(|d| *d = it.next().unwrap());
        fill(std::slice::from_mut(&mut s.state.t));
        fill(&mut s.state.x);
        let i = &mut s.inputs;
        for a in [
            &mut i.u_g_cmd,
            &mut i.u_s_cmd,
            &mut i.gamma_dot_cmd,
            &mut i.omega_cmd,
            &mut i.omega_dot_cmd,
            &mut i.tau,
        ] {
            fill(a);
        }
        for f in i.f_ext.iter_mut().chain(i.t_ext.iter_mut()) {
            let mut v = [0.0; 3];
            fill(&mut v);
            *f = Vector3::from(v);
        }
        let mut tail = [0.0; 3];
        fill(&mut tail);
        s.inputs_pending = tail[0] != 0.0;
        s.quat_norm_drift = tail[1];
        s.step_size = tail[2];
        Ok(s)
    }
}
