//! A particle-based (beam or nodal) body rewritten in invariant (SID) form
//! with its stiffening carried by field points (docs/derivation.md
//! eq. (10.17)–(10.18), §11): the same Lagrangian, so a stiffened beam can
//! take the invariants path of the global formulation.

use super::body::FlexBody;
use super::invariants::ModalInvariants;
use super::stiffening::FieldStiffening;

impl FlexBody {
    /// The invariant form the formulations assemble a beam or nodal body
    /// through (`dynamics::Workspace::invariant_form`, the recursion's
    /// `Workspace`), built once with the workspace so that no particle is
    /// summed in the stepping path: [`FlexBody::in_invariant_form`] when
    /// it is exact, `None` for a SID body (already in that form) and for a
    /// stiffened body with both load cases and foreshortening particles
    /// (`in_invariant_form` keeps the load cases alone; no model builds
    /// one, and it keeps the particle path).
    pub fn invariant_form(&self) -> Option<FlexBody> {
        let both = self.geometric_stiffening
            && self.field.is_some()
            && self.particles.iter().any(|p| p.fs.is_some());
        (self.invariants.is_none() && !both).then(|| self.in_invariant_form())
    }

    /// This body with its particles replaced by their modal invariants
    /// (eq. (11.1)–(11.2)) and, when it is stiffened, their foreshortening
    /// by its load cases (eq. (10.18)) and field points (eq. (10.17)):
    /// the particle sums of §10 to round-off. Call it on the body as the
    /// model built it, with the masses of the devices on its nodes already
    /// among its particles (each with its node's foreshortening), so that
    /// their inertial loads stiffen it as before. The nodes keep their
    /// foreshortening kinematics (eq. (10.9)), so the loads transmitted at
    /// them (children's hinges, devices, point loads) stiffen the body as
    /// on the particle path (a general node's term, eq. (10.20), as well).
    /// A SID body is returned unchanged.
    pub fn in_invariant_form(&self) -> FlexBody {
        if self.invariants.is_some() {
            return self.clone();
        }
        let mut out = self.clone();
        let inv = ModalInvariants::from_particles(self);
        let second_order = || {
            self.particles
                .iter()
                .filter_map(|p| p.fs.as_ref().map(|g| (p.mass, p.r_PB_B, g)))
        };
        if self.geometric_stiffening && self.field.is_none() {
            out.field = Some(FieldStiffening::of_foreshortening(
                self.n_modes,
                &self.fs_axis,
                second_order(),
            ));
        } else if let (true, Some(field)) = (self.geometric_stiffening, out.field.as_mut()) {
            // A nodal body's own load cases, and those of the device masses
            // on its nodes with a second-order term (eq. (10.22)).
            if second_order().next().is_some() {
                field.add_particles(&self.fs_axis, second_order());
            }
        }
        out.particles = Vec::new();
        out.invariants = Some(inv);
        // Modal mass from the invariants (eq. (11.5)); the rotary
        // invariants live in `inv` (eq. (11.2)).
        out.finish();
        out
    }
}
