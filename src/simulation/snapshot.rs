//! Everything that evolves in a simulation, as a value and as bytes (the
//! FMU's `fmi2GetFMUstate` and serialization, docs/fmu.md).

use super::drift::{DriftMonitor, DRIFT_VALUES};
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
    /// The drift monitor's reference and watches (docs/reliability.md), so
    /// that a restored run's drift is measured from its own start.
    pub drift: DriftMonitor,
}

const SNAPSHOT_MAGIC: &[u8; 8] = b"GYFXSNP3";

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

/// The vector inputs in serialized order: origin forces and torques, then
/// the point loads' forces and torques.
fn vector_inputs(i: &Inputs) -> impl Iterator<Item = &nalgebra::Vector3<f64>> {
    i.f_ext
        .iter()
        .chain(&i.t_ext)
        .chain(&i.load_f)
        .chain(&i.load_t)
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
        for f in vector_inputs(&self.inputs) {
            v.extend_from_slice(f.as_slice());
        }
        v.push(if self.inputs_pending { 1.0 } else { 0.0 });
        v.push(self.quat_norm_drift);
        v.push(self.step_size);
        v.extend_from_slice(&self.drift.to_values());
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
            drift: DriftMonitor::default(),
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
        let loads = i.f_ext.iter_mut().chain(i.t_ext.iter_mut());
        for f in loads.chain(i.load_f.iter_mut()).chain(i.load_t.iter_mut()) {
            let mut v = [0.0; 3];
            fill(&mut v);
            *f = Vector3::from(v);
        }
        let mut tail = [0.0; 3];
        fill(&mut tail);
        s.inputs_pending = tail[0] != 0.0;
        s.quat_norm_drift = tail[1];
        s.step_size = tail[2];
        let mut drift = [0.0; DRIFT_VALUES];
        fill(&mut drift);
        s.drift = DriftMonitor::from_values(&drift)?;
        s.validate()?;
        Ok(s)
    }

    /// Whether the snapshot holds what a simulation can: a finite time,
    /// finite state and inputs, a finite drift and DOPRI5 step `>= 0`
    /// (bytes from elsewhere may hold anything; restoring NaN would
    /// propagate it, docs/fmu.md).
    pub fn validate(&self) -> Result<(), String> {
        let t = self.state.t;
        if !t.is_finite() {
            return Err(format!("the time is not finite ({t})"));
        }
        if let Some((k, x)) = self
            .state
            .x
            .iter()
            .enumerate()
            .find(|(_, x)| !x.is_finite())
        {
            return Err(format!("state entry {k} is not finite ({x})"));
        }
        let loads = vector_inputs(&self.inputs);
        let inputs = input_arrays(&self.inputs)
            .into_iter()
            .flatten()
            .chain(loads.flat_map(|f| f.iter()));
        if let Some((k, x)) = inputs.enumerate().find(|(_, x)| !x.is_finite()) {
            return Err(format!(
                "input {k} (in serialized order) is not finite ({x})"
            ));
        }
        for (what, x) in [
            ("quaternion norm drift", self.quat_norm_drift),
            ("integrator step", self.step_size),
        ] {
            if !(x.is_finite() && x >= 0.0) {
                return Err(format!("the {what} is not finite and >= 0 ({x})"));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::simulation::Simulation;

    /// Bytes of a snapshot with one value replaced: `at` counts the
    /// serialized values from the time (0).
    fn with_value(bytes: &[u8], at: usize, x: f64) -> Vec<u8> {
        let mut b = bytes.to_vec();
        b[24 + 8 * at..32 + 8 * at].copy_from_slice(&x.to_le_bytes());
        b
    }

    #[test]
    fn from_bytes_refuses_non_finite_times_states_inputs_and_steps() {
        let model = crate::examples::builtin().unwrap();
        let sim = Simulation::new(model.clone());
        let snap = sim.snapshot();
        let bytes = snap.to_bytes();
        assert_eq!(Snapshot::from_bytes(&bytes, &model), Ok(snap.clone()));
        let nx = snap.state.x.len();
        // Serialized values before the drift monitor's.
        let n = bytes.len() / 8 - 3 - DRIFT_VALUES;
        let cases = [
            (0, "the time is not finite"),
            (1, "state entry 0 is not finite"),
            (nx, "state entry"),
            (nx + 1, "input 0 (in serialized order) is not finite"),
            (n - 4, "input"),
            (n - 2, "the quaternion norm drift"),
            (n - 1, "the integrator step"),
        ];
        for (at, want) in cases {
            for x in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                let e = Snapshot::from_bytes(&with_value(&bytes, at, x), &model).unwrap_err();
                assert!(e.starts_with(want), "value {at} = {x}: {e}");
            }
        }
        let e = Snapshot::from_bytes(&with_value(&bytes, n - 1, -1.0), &model).unwrap_err();
        assert!(e.starts_with("the integrator step"), "{e}");
        // The pending flag (n - 3 is the last input) takes any value.
        assert!(Snapshot::from_bytes(&with_value(&bytes, n - 3, 1.0), &model).is_ok());
    }
    /// A snapshot carries the drift monitor: a run restored to a state of
    /// its own past measures its drift from the run's start, as the run
    /// that was never restored does. With the monitor restarted at the
    /// restore (the old behaviour) the reference would be the restored
    /// state and the two drift figures would differ.
    #[test]
    fn a_restored_run_keeps_the_drift_reference_of_its_start() {
        let model = crate::examples::builtin().unwrap();
        let mut a = Simulation::new(model.clone());
        let mut b = Simulation::new(model.clone());
        for sim in [&mut a, &mut b] {
            sim.advance_to(0.5).unwrap();
            sim.check_drift().unwrap();
            sim.advance_to(1.0).unwrap();
            sim.check_drift().unwrap();
        }
        // b goes on, returns to its state at 1 s through bytes, and both go on.
        let saved = b.snapshot().to_bytes();
        b.advance_to(1.5).unwrap();
        b.restore(&Snapshot::from_bytes(&saved, &model).unwrap());
        for sim in [&mut a, &mut b] {
            sim.advance_to(2.0).unwrap();
            sim.check_drift().unwrap();
        }
        assert_eq!(a.snapshot(), b.snapshot());
        let [h, e] = a.largest_drift();
        assert!(h.unwrap() > 0.0 && e.unwrap() > 0.0, "{h:?} {e:?}");
        assert_eq!(a.largest_drift(), b.largest_drift());
    }

    /// Drift-monitor values a monitor cannot hold are refused by name.
    #[test]
    fn from_bytes_refuses_drift_values_a_monitor_cannot_hold() {
        let model = crate::examples::builtin().unwrap();
        let mut sim = Simulation::new(model.clone());
        sim.advance_to(0.1).unwrap();
        sim.check_drift().unwrap();
        let bytes = sim.snapshot().to_bytes();
        let d = bytes.len() / 8 - 3 - DRIFT_VALUES;
        assert_eq!(
            Snapshot::from_bytes(&bytes, &model).unwrap().drift,
            sim.snapshot().drift
        );
        let cases = [
            (d, 2.0, "the drift monitor's started flag"),
            (d + 1, f64::NAN, "the drift monitor's reference"),
            (d + 4, f64::INFINITY, "the drift monitor's reference"),
            (d + 5, 0.5, "the drift monitor's momentum watched flag"),
            (d + 7, -1.0, "the drift monitor's momentum scale"),
            (d + 12, f64::NAN, "the drift monitor's energy largest drift"),
        ];
        for (at, x, want) in cases {
            let e = Snapshot::from_bytes(&with_value(&bytes, at, x), &model).unwrap_err();
            assert!(e.starts_with(want), "value {at} = {x}: {e}");
        }
    }
}
