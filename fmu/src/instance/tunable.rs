//! Tunable parameters set between steps (docs/fmu.md): a servo's
//! bandwidths and torque limits, modal damping ratios, hinge spring and
//! damper constants ([`ParamKey::tunable`]). The model is rebuilt from the
//! edited specification and the simulation continues from the same state,
//! inputs and integrator step: only the equations' constants change.
//!
//! [`ParamKey::tunable`]: gyroflex::parameters::ParamKey::tunable

use super::{DerivativeBuffers, Fault, Instance, Res};
use gyroflex::model::{Model, ModelFile};
use gyroflex::simulation::Simulation;

impl Instance {
    /// Rebuilds the model after tunable parameters changed in
    /// `stepComplete`, keeping the state; on failure (values that make no
    /// valid model, say a bandwidth of 0) the specification `before` is put
    /// back and nothing has changed. Allocates (the model is rebuilt): not
    /// the stepping path.
    pub(super) fn retune(&mut self, before: ModelFile) -> Res {
        let model = match Model::from_spec(&self.spec) {
            Ok(m) => m,
            Err(e) => {
                self.spec = before;
                return Err(Fault::error(format!(
                    "fmi2SetReal: the tunable parameters set do not make a valid model: {}",
                    e.in_file("<parameters>")
                )));
            }
        };
        let mut snapshot = self.sim.snapshot();
        // New constants (a damping, a spring) change what is conserved: the
        // drift monitor starts again from the retuned state.
        snapshot.drift = Default::default();
        let mut sim = match Simulation::try_new(model) {
            Ok(s) => s,
            Err(e) => {
                self.spec = before;
                return Err(Fault::error(format!("fmi2SetReal: {e}")));
            }
        };
        sim.restore(&snapshot);
        self.derivatives = Some(DerivativeBuffers::new(&sim, self.table.variables.len()));
        self.sim = sim;
        Ok(())
    }
}
