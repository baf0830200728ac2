//! Hinges: the `[body.joint]` table resolved into a [`Joint`]
//! (docs/model-format.md "`[body.joint]`", "Frame table", "Hinge kinds";
//! docs/derivation.md §3).

use super::super::error::{err, ModelError};
use super::super::schema::{JointKind, JointSpec};
use super::drives::build_drives;
use super::fields::{any_perpendicular, fmt_vec, frame, unit_quat, unit_vector, vec_len, UNIT_TOL};
use super::{Body, Joint};
use crate::math::rotation::quat_to_matrix;
use nalgebra::Vector3;

/// Offset of the quaternion within the coordinates of a hinge of `kind`.
pub(super) fn quat_offset(kind: JointKind) -> Option<usize> {
    match kind {
        JointKind::Spherical => Some(0),
        JointKind::Free => Some(3),
        _ => None,
    }
}

/// Per-speed values of a hinge (`u0`, `stiffness`, `damping`) and its
/// per-coordinate spring rest values.
struct HingeLists {
    u0: Vec<f64>,
    stiffness: Vec<f64>,
    damping: Vec<f64>,
    rest: Vec<f64>,
}

/// The hinge at `path`; a `parent_node` is resolved later by
/// [`attach_to_parent_node`], once the parent is built.
pub(super) fn build_joint(path: &str, j: &JointSpec) -> Result<Joint, ModelError> {
    let (nq, nu) = Joint::dims(j.kind);
    let (axis, axis2) = hinge_axes(path, j)?;
    let axis3 = axis.cross(&axis2);
    let (r_FmP_P, q_P_Fm) = frame(&format!("{path}.parent_frame"), &j.parent_frame)?;
    let (r_FB_B, q_B_F) = frame(&format!("{path}.child_frame"), &j.child_frame)?;
    let quat_off = quat_offset(j.kind);
    let q0 = initial_coordinates(path, j, nq, quat_off)?;
    let lists = hinge_lists(path, j, nq, nu)?;
    if let Some(off) = quat_off {
        check_quaternion_spring(path, j, off, &lists)?;
    }
    let actuated = j.actuated.unwrap_or(j.kind != JointKind::Free);
    let drives = build_drives(path, j, nu, &q0, &lists.u0)?;
    Ok(Joint {
        kind: j.kind,
        axis,
        axis2,
        axis3,
        r_FmP_P,
        C_P_Fm: quat_to_matrix(&q_P_Fm),
        q_P_Fm,
        r_FB_B,
        C_B_F: quat_to_matrix(&q_B_F),
        q_B_F,
        nq,
        nu,
        q0,
        u0: lists.u0,
        stiffness: lists.stiffness,
        rest: lists.rest,
        damping: lists.damping,
        actuated,
        drives,
        parent_node: None,
    })
}

/// `axis` (default z) and `axis2` (required for a universal hinge, else
/// any perpendicular direction), unit and perpendicular.
fn hinge_axes(path: &str, j: &JointSpec) -> Result<(Vector3<f64>, Vector3<f64>), ModelError> {
    let axis = match j.axis {
        Some(a) => unit_vector(&format!("{path}.axis"), a)?,
        None => Vector3::z(),
    };
    let needs_axis2 = j.kind == JointKind::Universal;
    let axis2 = match (j.axis2, needs_axis2) {
        (Some(a), _) => {
            let a2 = unit_vector(&format!("{path}.axis2"), a)?;
            if a2.dot(&axis).abs() > UNIT_TOL {
                return Err(err(
                    format!("{path}.axis2"),
                    format!(
                        "expected a direction perpendicular to axis, found a cosine of {} between them",
                        a2.dot(&axis)
                    ),
                ));
            }
            a2
        }
        (None, true) => {
            return Err(err(
                format!("{path}.axis2"),
                "expected the second axis of a universal hinge, found none",
            ))
        }
        (None, false) => any_perpendicular(&axis),
    };
    Ok((axis, axis2))
}

/// `q0` (default zero with an identity quaternion), its quaternion entries
/// normalized; an error on them names the entries when the quaternion does
/// not come first.
fn initial_coordinates(
    path: &str,
    j: &JointSpec,
    nq: usize,
    quat_off: Option<usize>,
) -> Result<Vec<f64>, ModelError> {
    let mut q0 = match &j.q0 {
        None => {
            let mut default_q0 = vec![0.0; nq];
            if let Some(off) = quat_off {
                default_q0[off] = 1.0;
            }
            default_q0
        }
        Some(_) => vec_len(&format!("{path}.q0"), &j.q0, nq, j.kind, true)?,
    };
    if let Some(off) = quat_off {
        let q = unit_quat(
            &format!("{path}.q0"),
            [q0[off], q0[off + 1], q0[off + 2], q0[off + 3]],
        )
        .map_err(|e| {
            if off == 0 {
                e
            } else {
                ModelError {
                    message: e.message.replacen(
                        "a unit quaternion",
                        &format!("a unit quaternion in entries {}..{}", off + 1, off + 4),
                        1,
                    ),
                    ..e
                }
            }
        })?;
        q0[off..off + 4].copy_from_slice(&q);
    }
    Ok(q0)
}

/// `u0`, `stiffness`, `damping` (per speed) and `rest` (per coordinate),
/// with non-negative stiffness and damping (eq. (3.4)).
fn hinge_lists(path: &str, j: &JointSpec, nq: usize, nu: usize) -> Result<HingeLists, ModelError> {
    let u0 = vec_len(&format!("{path}.u0"), &j.u0, nu, j.kind, false)?;
    let stiffness = vec_len(
        &format!("{path}.stiffness"),
        &j.stiffness,
        nu,
        j.kind,
        false,
    )?;
    let damping = vec_len(&format!("{path}.damping"), &j.damping, nu, j.kind, false)?;
    let rest = vec_len(&format!("{path}.rest"), &j.rest, nq, j.kind, true)?;
    for (name, v) in [("stiffness", &stiffness), ("damping", &damping)] {
        if let Some(x) = v.iter().find(|x| **x < 0.0) {
            return Err(err(
                format!("{path}.{name}"),
                format!("expected values >= 0, found {x}"),
            ));
        }
    }
    Ok(HingeLists {
        u0,
        stiffness,
        damping,
        rest,
    })
}

/// Rotational spring on a quaternion hinge (quaternion at `off`): torque
/// −k θ with θ the rotation vector, conservative only when isotropic
/// (eq. (3.5)), resting at the identity.
fn check_quaternion_spring(
    path: &str,
    j: &JointSpec,
    off: usize,
    lists: &HingeLists,
) -> Result<(), ModelError> {
    let rot_off = if j.kind == JointKind::Free { 3 } else { 0 };
    let k = &lists.stiffness[rot_off..rot_off + 3];
    if k.iter().any(|x| (x - k[0]).abs() > 1e-12 * k[0].abs()) {
        return Err(err(
            format!("{path}.stiffness"),
            format!(
                "expected equal stiffness on the three rotational speeds of a quaternion hinge (an isotropic spring), found {}",
                fmt_vec(k)
            ),
        ));
    }
    if lists.rest[off..off + 4].iter().any(|x| *x != 0.0) && j.rest.is_some() {
        return Err(err(
            format!("{path}.rest"),
            "expected 0 for the quaternion entries (rotational springs rest at the identity), found non-zero values",
        ));
    }
    Ok(())
}

/// Places `F_{j-}` of the hinge of the body at `p` (file path) on the node
/// `parent_node` of its flexible parent (docs/model-format.md "Flexible
/// bodies"; docs/derivation.md §10).
pub(super) fn attach_to_parent_node(
    p: &str,
    j: &JointSpec,
    parent: Option<&Body>,
    joint: &mut Joint,
) -> Result<(), ModelError> {
    let Some(name) = &j.parent_node else {
        return Ok(());
    };
    let jp = format!("{p}.joint.parent_node");
    let pb: &Body = match parent {
        Some(pb) => pb,
        None => {
            return Err(err(
                jp,
                format!("expected no node on the ground, found \"{name}\""),
            ))
        }
    };
    let fb = pb.flex.as_ref().ok_or_else(|| {
        err(
            &jp,
            format!(
                "expected no node on the rigid parent \"{}\", found \"{name}\"",
                pb.name
            ),
        )
    })?;
    let k = fb.node_index(name).ok_or_else(|| {
        err(
            &jp,
            format!(
                "expected the name of a node of \"{}\", found \"{name}\"",
                pb.name
            ),
        )
    })?;
    if j.parent_frame.position != [0.0; 3] {
        return Err(err(
            format!("{p}.joint.parent_frame.position"),
            "expected no position when parent_node is given (F_{j-} sits at the node), found one",
        ));
    }
    joint.r_FmP_P = fb.nodes[k].r_NB_B;
    joint.parent_node = Some(k);
    Ok(())
}
