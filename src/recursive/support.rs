//! Which models the recursion handles: rigid bodies and flexible bodies
//! given by particles or by modal invariants (SID form) on hinges of every
//! kind, hinges and VSCMGs on flexible nodes,
//! VSCMGs on any body. Anything else is refused rather than silently
//! ignored.
//!
//! The check is structural and conservative, and explicit: every record the
//! recursion reads (model, body, hinge, device, flexible body, particle,
//! node) is destructured here **field by field, without `..`**, so a field
//! added to one of them does not compile until this module says what it does
//! with it (reads it, ignores it for a stated reason, or refuses a model that
//! uses it). On top of that, the state layout used by `system::derivative`
//! must be exactly hinge coordinates body by body, then modal coordinates
//! body by body, then the devices; a flexible body must carry its mass as
//! particles or as modal invariants (not both) with consistent dimensions,
//! and its stored rotary invariants must be those of its particles.

use super::flex::rotary_invariants;
use crate::flex::body::{FlexBody, FlexNode, Particle};
use crate::flex::invariants::ModalInvariants;
use crate::model::{Body, Device, Joint, Model};
use crate::system::StateLayout;
use std::fmt;

/// Why a model cannot be run by the recursive formulation.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Unsupported {
    pub reason: String,
}

impl fmt::Display for Unsupported {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "the recursive formulation does not support this model: {}",
            self.reason
        )
    }
}

impl std::error::Error for Unsupported {}

fn refuse<T>(reason: String) -> Result<T, Unsupported> {
    Err(Unsupported { reason })
}

/// `Ok` when every part of `model` is one the recursion implements.
pub fn check_supported(model: &Model) -> Result<(), Unsupported> {
    let Model {
        name: _,
        description: _,
        bodies,
        devices,
        gravity: _,
        nq,
        nu,
        // Output span and integrator settings; the spec the model was built
        // from (its content is in the built fields read here).
        simulation: _,
        solver: _,
        spec: _,
    } = model;
    let (mut hq, mut hu) = (0, 0);
    for (j, b) in bodies.iter().enumerate() {
        let Body {
            name,
            parent,
            mass: _,
            r_CB_B: _,
            I_C_B: _,
            joint,
            q_offset,
            u_offset,
            // Kane-method bookkeeping of the global engine (which speeds move
            // the body); the recursion follows `parent` instead.
            support: _,
            external_load: _,
            // Read through `Device::body`.
            devices: _,
            file_index: _,
            flex: _,
            // Point loads act through the spatial force and modal rows.
            loads: _,
        } = b;
        if parent.is_some_and(|p| p >= j) {
            return refuse(format!("body {name} is numbered before its parent"));
        }
        if *q_offset != hq || *u_offset != hu {
            return refuse(format!(
                "the coordinates of {name} are not numbered consecutively by hinge (extra coordinates between hinges)"
            ));
        }
        check_joint(model, b, joint)?;
        hq += joint.nq;
        hu += joint.nu;
    }
    // Modal coordinates follow all hinge coordinates, body by body.
    let (mut mq, mut mu) = (hq, hu);
    for (j, b) in bodies.iter().enumerate() {
        if let Some(f) = &b.flex {
            check_flex(&format!("body {} ({})", j, b.name), f)?;
            if f.q_offset != mq || f.u_offset != mu {
                return refuse(format!(
                    "the modal coordinates of {} are not where the recursion expects them (after all hinges, body by body)",
                    b.name
                ));
            }
            mq += f.n_modes;
            mu += f.n_modes;
        }
    }
    if mq != *nq || mu != *nu {
        return refuse(format!(
            "the model has {nq} coordinates and {nu} speeds, its hinges and modes {mq} and {mu} (coordinates other than hinge and modal coordinates)"
        ));
    }
    for d in devices {
        check_device(model, d)?;
    }
    let l = StateLayout::of(model);
    // …, γ, γ̇, Ω per device, θ per imbalanced device, then W_motor and W_ext.
    let n_theta = devices.iter().filter(|d| d.imbalance.is_some()).count();
    let expected = mq + mu + 3 * devices.len() + n_theta + 2;
    if l.len() != expected {
        return refuse(format!(
            "the state has {} entries, bodies, modes and devices account for {expected}",
            l.len()
        ));
    }
    Ok(())
}

fn check_joint(model: &Model, b: &Body, j: &Joint) -> Result<(), Unsupported> {
    let Joint {
        // Read through `hinge_motion` (kind, axes, nq, nu).
        kind: _,
        axis: _,
        axis2: _,
        axis3: _,
        r_FmP_P: _,
        // The matrices are read; the quaternions are the same rotations.
        q_P_Fm: _,
        C_P_Fm: _,
        r_FB_B: _,
        q_B_F: _,
        C_B_F: _,
        nq: _,
        nu: _,
        // Initial state (in `State::initial`).
        q0: _,
        u0: _,
        stiffness,
        rest: _,
        damping,
        actuated: _,
        // Read per speed by the passes (hybrid dynamics, docs/recursive.md §11).
        drives: _,
        parent_node,
    } = j;
    if stiffness.len() < j.nu || damping.len() < j.nu {
        return refuse(format!(
            "the hinge of {} has fewer spring or damper values than speeds",
            b.name
        ));
    }
    if let Some(k) = parent_node {
        let Some(f) = b.parent.and_then(|p| model.bodies[p].flex.as_ref()) else {
            return refuse(format!(
                "the hinge of {} sits on a node of a parent that is not flexible",
                b.name
            ));
        };
        if *k >= f.nodes.len() {
            return refuse(format!(
                "the hinge of {} names node {k}, which does not exist",
                b.name
            ));
        }
    }
    Ok(())
}

fn check_device(model: &Model, d: &Device) -> Result<(), Unsupported> {
    let Device {
        name,
        body,
        // The mass is in the body's (or a node particle's) mass properties.
        r_NB_B: _,
        g_B: _,
        s0_B: _,
        t0_B: _,
        mass: _,
        i_gs: _,
        i_gt: _,
        i_gg: _,
        i_ws: _,
        i_wt: _,
        j_s: _,
        j_t: _,
        j_g: _,
        // Initial state.
        gamma0: _,
        gamma_dot0: _,
        omega0: _,
        // Kind and drive are expressed by the two channels.
        kind: _,
        drive: _,
        gimbal: _,
        wheel: _,
        servo: _,
        node,
        // In the body's mass properties with the rest of `mass` (a
        // balanced or simple-model rotor), and the initial θ.
        wheel_mass: _,
        theta0: _,
        // Both imbalance models, on rigid points and on flexible nodes: the
        // simple model's loads are point loads (docs/recursive.md §10), the
        // fully coupled wheel a 6-D leaf (§12, eq. (R32)–(R42)).
        imbalance: _,
    } = d;
    if *body >= model.bodies.len() {
        return refuse(format!("device {name} sits on a body that does not exist"));
    }
    if let Some(k) = node {
        match &model.bodies[*body].flex {
            Some(f) if *k < f.nodes.len() => {}
            _ => {
                return refuse(format!(
                    "device {name} sits on node {k}, which is not a node of a flexible body"
                ))
            }
        }
    }
    Ok(())
}

/// A flexible body given by particles or by modal invariants, as
/// `docs/derivation.md` §10–§11 and `docs/recursive.md` §5 describe it.
fn check_flex(what: &str, f: &FlexBody) -> Result<(), Unsupported> {
    let FlexBody {
        n_modes,
        particles,
        nodes,
        stiffness,
        damping,
        // Reporting (and damping ratios at build time): the dynamics take
        // the modal mass from the particles.
        modal_mass: _,
        omega: _,
        // Sensors are observed, not part of the dynamics.
        sensors: _,
        // Initial state.
        eta0: _,
        eta_dot0: _,
        geometric_stiffening: _,
        fs_axis: _,
        q_offset: _,
        u_offset: _,
        rot_inertia,
        rot_psi,
        rot_psi_psi,
        invariants,
        field,
        // Pre-stress (eq. (10.35)–(10.37)): `K_σ1` is in `stiffness`, the
        // force `−k_σ0` is added in the modal rows (R19).
        prestress: _,
        // A field added to `FlexBody` must be named above (and handled) for
        // this to compile.
    } = f;
    let nm = *n_modes;
    // Mass data: particles (eq. (R17)–(R18)) or precomputed SID-style
    // invariants (docs/derivation.md §11, eq. (R36)–(R38)), not both (the
    // global engine reads the invariants alone when they are given).
    match invariants {
        Some(inv) => {
            if !particles.is_empty() {
                return refuse(format!(
                    "{what} has both particles and modal invariants (SID form); its mass data must be one or the other"
                ));
            }
            check_invariants(what, nm, inv)?;
        }
        None if particles.is_empty() && (nm > 0 || rot_inertia.amax() > 0.0) => {
            return refuse(format!(
                "{what} is flexible without particles or modal invariants (its mass data are given neither way)"
            ));
        }
        None => {}
    }
    let square = |m: &nalgebra::DMatrix<f64>| m.nrows() == nm && m.ncols() == nm;
    // Field stiffening (eq. (10.17)): read by `modal.rs`, n×n per point.
    let field_ok = field
        .as_ref()
        .is_none_or(|fs| fs.points.iter().all(|p| p.g.iter().all(square)));
    if !field_ok {
        return refuse(format!("{what}: its geometric stiffness is not {nm}×{nm}"));
    }
    if !square(stiffness) || !square(damping) {
        return refuse(format!(
            "{what}: modal stiffness or damping is not {nm}×{nm}"
        ));
    }
    for p in particles {
        let Particle {
            r_PB_B: _,
            mass: _,
            I_B: _,
            phi,
            psi,
            fs,
        } = p;
        if phi.len() != nm || psi.len() != nm || fs.as_ref().is_some_and(|g| !g.is_n_by_n(nm)) {
            return refuse(format!(
                "{what}: a particle's shapes do not have {nm} modes"
            ));
        }
    }
    for n in nodes {
        let FlexNode {
            name,
            r_NB_B: _,
            phi,
            psi,
            fs,
        } = n;
        if phi.len() != nm || psi.len() != nm || fs.as_ref().is_some_and(|g| !g.is_n_by_n(nm)) {
            return refuse(format!(
                "{what}: node {name}'s shapes do not have {nm} modes"
            ));
        }
    }
    // The recursion uses the rotary invariants of the particles; stored
    // invariants that differ mean rotary inertia the particles do not carry
    // (a SID body has none here: its `invariants` carry it, so they must
    // be zero).
    let (i_r, i_psi, psi_i_psi) = rotary_invariants(f);
    let scale = 1.0 + i_r.amax();
    let mut dev = (i_r - rot_inertia).amax();
    if rot_psi.len() != nm || rot_psi_psi.nrows() != nm || rot_psi_psi.ncols() != nm {
        dev = f64::INFINITY;
    } else {
        for m in 0..nm {
            dev = dev.max((i_psi[m] - rot_psi[m]).amax());
            for n in 0..nm {
                dev = dev.max((psi_i_psi[m * nm + n] - rot_psi_psi[(m, n)]).abs());
            }
        }
    }
    // (A NaN deviation is refused too.)
    if dev.is_nan() || dev > 1e-9 * scale {
        return refuse(format!(
            "{what}: its rotary-inertia invariants are not those of its particles"
        ));
    }
    Ok(())
}

/// Modal invariants the recursion can read (eq. (R36)–(R38)): every array
/// has `n_m` modes, and the derived invariants (eq. (11.3)–(11.4)) are
/// those of the primary ones, since the recursion reads both.
fn check_invariants(what: &str, nm: usize, inv: &ModalInvariants) -> Result<(), Unsupported> {
    let ModalInvariants {
        mass,
        first_moment,
        inertia,
        // Validation only (its terms are inside `inertia`, eq. (11.2)).
        rotary_inertia,
        shape,
        position_shape,
        shape_shape,
        rotary_shape,
        rotary_shape_shape,
        // Derived; compared with their recomputation below.
        moment0: _,
        cross: _,
        inertia1: _,
    } = inv;
    let dims = shape.len() == nm
        && position_shape.len() == nm
        && shape_shape.len() == nm * nm
        && rotary_shape.len() == nm
        && rotary_shape_shape.nrows() == nm
        && rotary_shape_shape.ncols() == nm;
    if !dims {
        return refuse(format!(
            "{what}: its modal invariants do not have {nm} modes"
        ));
    }
    let again = ModalInvariants::new(
        *mass,
        *first_moment,
        *inertia,
        *rotary_inertia,
        shape.clone(),
        position_shape.clone(),
        shape_shape.clone(),
        rotary_shape.clone(),
        rotary_shape_shape.clone(),
    );
    if again != *inv {
        return refuse(format!(
            "{what}: its derived modal invariants are not those of its primary ones"
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{DMatrix, Matrix3, Vector3};

    fn body() -> FlexBody {
        let particle = Particle {
            r_PB_B: Vector3::new(1.0, 0.0, 0.0),
            mass: 2.0,
            I_B: Matrix3::identity() * 0.1,
            phi: vec![Vector3::new(0.0, 1.0, 0.0)],
            psi: vec![Vector3::new(0.0, 0.0, 1.0)],
            fs: None,
        };
        FlexBody::new(
            1,
            vec![particle],
            Vec::new(),
            DMatrix::identity(1, 1),
            vec![1.0],
            None,
        )
    }

    /// A particle body is accepted; one without particles (mass data given
    /// otherwise), with mismatched dimensions, or with rotary invariants its
    /// particles do not have, is refused with the reason.
    #[test]
    fn flexible_bodies_without_consistent_particles_are_refused() {
        assert!(check_flex("b", &body()).is_ok());
        let mut f = body();
        f.particles.clear();
        let e = check_flex("b", &f).unwrap_err();
        assert!(e.reason.contains("without particles"), "{}", e.reason);
        let mut f = body();
        f.rot_inertia[(0, 0)] += 1.0;
        let e = check_flex("b", &f).unwrap_err();
        assert!(e.reason.contains("rotary"), "{}", e.reason);
        let mut f = body();
        f.particles[0].phi.push(Vector3::zeros());
        assert!(check_flex("b", &f).is_err());
        let mut f = body();
        f.stiffness = DMatrix::identity(2, 2);
        assert!(check_flex("b", &f).is_err());
    }

    /// The body as modal invariants (SID form) is accepted; with its
    /// particles kept as well, with an invariant of the wrong size, or with
    /// a derived invariant that is not its primary ones', it is refused.
    #[test]
    fn sid_bodies_are_accepted_and_inconsistent_invariants_refused() {
        let sid = body().in_invariant_form();
        assert!(sid.invariants.is_some() && sid.particles.is_empty());
        assert!(check_flex("b", &sid).is_ok());
        let mut f = sid.clone();
        f.particles = body().particles;
        f.finish();
        let e = check_flex("b", &f).unwrap_err();
        assert!(e.reason.contains("both particles"), "{}", e.reason);
        let mut f = sid.clone();
        f.invariants.as_mut().unwrap().shape.push(Vector3::zeros());
        let e = check_flex("b", &f).unwrap_err();
        assert!(e.reason.contains("1 modes"), "{}", e.reason);
        let mut f = sid.clone();
        f.invariants.as_mut().unwrap().cross[0].x += 1e-3;
        let e = check_flex("b", &f).unwrap_err();
        assert!(e.reason.contains("derived"), "{}", e.reason);
    }
}
