//! The drift monitor (docs/reliability.md, "Integration failures"): where
//! the physics conserves them, the angular momentum about the system centre
//! of mass and the energy balance `E − W_motor − W_ext` are watched at every output,
//! so that an integration that is stable but inaccurate (a step too long for
//! a stiff spring, say) does not pass silently.

use crate::model::Model;
use crate::system::{Inputs, SystemQuantities};
use nalgebra::Vector3;

/// Relative drift from which a warning is given (once per quantity): far
/// above the drift of the example models at their own solver settings
/// (≤ 1e-7 over their runs, docs/reliability.md), far below a visibly wrong
/// result.
pub const DRIFT_WARNING: f64 = 1e-4;

/// Relative drift at which the run fails: the result is no longer the
/// model's motion.
pub const DRIFT_FAILURE: f64 = 5e-2;

/// Which conserved quantity drifted.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Conserved {
    /// `|H − H₀| / max |H|` (no external load acts).
    AngularMomentum,
    /// `|(E − W) − (E₀ − W₀)| / max(|E₀ − W₀|, T, |W|)` with `W = W_motor +
    /// W_ext` (the external loads' work counted, eq. (13.5); no hinge
    /// actuator or damper acts).
    EnergyBalance,
}

impl Conserved {
    pub fn name(self) -> &'static str {
        match self {
            Conserved::AngularMomentum => "|ΔH|/|H|",
            Conserved::EnergyBalance => "the energy balance |Δ(E − W_motor − W_ext)|/E",
        }
    }
}

/// What the monitor saw at one output.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Drift {
    pub what: Conserved,
    pub value: f64,
}

#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct Watch {
    /// Still conserved (no load that changes it has acted yet).
    on: bool,
    warned: bool,
    scale: f64,
    /// Largest relative drift seen while watched.
    largest: f64,
}

/// Reference values and the state of the warnings of one run.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct DriftMonitor {
    started: bool,
    h0: Vector3<f64>,
    balance0: f64,
    h: Watch,
    e: Watch,
}

/// No damper in the model (hinge dampers, modal damping).
fn undamped(model: &Model) -> bool {
    model.bodies.iter().all(|b| {
        b.joint.damping.iter().all(|&c| c == 0.0)
            && b.flex
                .as_ref()
                .is_none_or(|f| f.damping.iter().all(|&c| c == 0.0))
    })
}

/// Values of a [`DriftMonitor`] in a serialized state
/// ([`DriftMonitor::to_values`]).
pub const DRIFT_VALUES: usize = 13;

impl Watch {
    fn to_values(self) -> [f64; 4] {
        let flag = |b: bool| if b { 1.0 } else { 0.0 };
        [flag(self.on), flag(self.warned), self.scale, self.largest]
    }

    fn from_values(v: &[f64], what: &str) -> Result<Watch, String> {
        let flag = |x: f64, name: &str| match x {
            0.0 => Ok(false),
            1.0 => Ok(true),
            _ => Err(format!(
                "the drift monitor's {what} {name} flag is not 0 or 1 ({x})"
            )),
        };
        for (name, x) in [("scale", v[2]), ("largest drift", v[3])] {
            if !(x.is_finite() && x >= 0.0) {
                return Err(format!(
                    "the drift monitor's {what} {name} is not finite and >= 0 ({x})"
                ));
            }
        }
        Ok(Watch {
            on: flag(v[0], "watched")?,
            warned: flag(v[1], "warned")?,
            scale: v[2],
            largest: v[3],
        })
    }
}

impl DriftMonitor {
    /// The monitor as numbers, for a saved state (`Snapshot::to_bytes`):
    /// started, `H₀`, the balance's reference, then each watch (watched,
    /// warned, scale, largest drift). Restoring them makes the drift of a
    /// restored run relative to the run's own start, not to the state it
    /// was restored to.
    pub fn to_values(&self) -> [f64; DRIFT_VALUES] {
        let mut v = [0.0; DRIFT_VALUES];
        v[0] = if self.started { 1.0 } else { 0.0 };
        v[1..4].copy_from_slice(self.h0.as_slice());
        v[4] = self.balance0;
        v[5..9].copy_from_slice(&self.h.to_values());
        v[9..13].copy_from_slice(&self.e.to_values());
        v
    }

    /// The monitor from [`DriftMonitor::to_values`]'s numbers, refusing
    /// values it cannot hold (bytes from elsewhere may hold anything).
    pub fn from_values(v: &[f64; DRIFT_VALUES]) -> Result<DriftMonitor, String> {
        let started = match v[0] {
            0.0 => false,
            1.0 => true,
            x => {
                return Err(format!(
                    "the drift monitor's started flag is not 0 or 1 ({x})"
                ))
            }
        };
        if let Some(x) = v[1..5].iter().find(|x| !x.is_finite()) {
            return Err(format!("the drift monitor's reference is not finite ({x})"));
        }
        Ok(DriftMonitor {
            started,
            h0: Vector3::new(v[1], v[2], v[3]),
            balance0: v[4],
            h: Watch::from_values(&v[5..9], "momentum")?,
            e: Watch::from_values(&v[9..13], "energy")?,
        })
    }

    /// Forgets the reference (a new run, or a state set from outside).
    pub fn restart(&mut self) {
        *self = DriftMonitor::default();
    }

    /// Takes the reference values, unless it has them: the simulation calls
    /// this at every evaluation, so the reference is the first evaluated
    /// state of the run even when the first check comes after a step.
    /// `work` is `W_motor + W_ext` ([`crate::system::StateLayout::work_done`]).
    pub fn start(&mut self, model: &Model, q: &SystemQuantities, work: f64) {
        if self.started {
            return;
        }
        self.started = true;
        self.h0 = q.h_N;
        self.balance0 = q.energy() - work;
        // The simple imbalance model's loads are external (eq. (14.4)):
        // they change `H`, and their work is in `W_ext`.
        let simple_imbalance = model
            .devices
            .iter()
            .any(crate::system::imbalance::is_simple);
        self.h = Watch {
            on: !crate::system::drive::drives_against_ground(model) && !simple_imbalance,
            ..Watch::default()
        };
        self.e = Watch {
            on: undamped(model),
            ..Watch::default()
        };
    }

    /// Updates the monitor with the quantities at one output and returns
    /// the relative drift of each quantity still conserved; `work` is
    /// `W_motor + W_ext`. An external load stops the watch of `H` (it
    /// changes it) but not of the energy balance, whose `W_ext` counts its
    /// work.
    pub fn observe(
        &mut self,
        model: &Model,
        inputs: &Inputs,
        q: &SystemQuantities,
        work: f64,
    ) -> [Option<Drift>; 2] {
        let balance = q.energy() - work;
        self.start(model, q, work);
        if inputs.any_external_load() {
            self.h.on = false;
        }
        // A hinge actuator's work is in `W_motor` (eq. (7.14)), so the
        // energy balance stays watched; on a hinge to the ground its
        // reaction is external and changes `H`.
        if ground_hinge_actuated(model, inputs) {
            self.h.on = false;
        }
        self.h.scale = self.h.scale.max(q.h_N.norm()).max(self.h0.norm());
        self.e.scale = self
            .e
            .scale
            .max(self.balance0.abs())
            .max(q.kinetic.abs())
            .max(work.abs());
        let dh = (q.h_N - self.h0).norm();
        let de = (balance - self.balance0).abs();
        let drift = |what, w: &mut Watch, d: f64| {
            (w.on && w.scale > 1e-12).then(|| {
                let value = d / w.scale;
                w.largest = w.largest.max(value);
                Drift { what, value }
            })
        };
        [
            drift(Conserved::AngularMomentum, &mut self.h, dh),
            drift(Conserved::EnergyBalance, &mut self.e, de),
        ]
    }

    /// The largest relative drift seen so far of the angular momentum and
    /// of the energy balance, `None` for a quantity the run does not
    /// conserve (a load or a damper acted) or before the first output.
    pub fn largest(&self) -> [Option<f64>; 2] {
        [&self.h, &self.e].map(|w| (self.started && w.on).then_some(w.largest))
    }

    /// `true` the first time `what` exceeds [`DRIFT_WARNING`].
    pub fn first_warning(&mut self, what: Conserved) -> bool {
        let w = match what {
            Conserved::AngularMomentum => &mut self.h,
            Conserved::EnergyBalance => &mut self.e,
        };
        !std::mem::replace(&mut w.warned, true)
    }
}

/// Whether a hinge to the ground carries a non-zero actuator input.
fn ground_hinge_actuated(model: &Model, inputs: &Inputs) -> bool {
    model.bodies.iter().filter(|b| b.parent.is_none()).any(|b| {
        inputs.tau[b.u_offset..b.u_offset + b.joint.nu]
            .iter()
            .any(|&t| t != 0.0)
    })
}
