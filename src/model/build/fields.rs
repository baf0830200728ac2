//! Checks of single fields of a model file (docs/model-format.md,
//! "Conventions" and "Validation rules"): unit vectors and quaternions,
//! names, inertia tensors, per-coordinate lists and frames, and the file's
//! spellings used in messages.

use super::super::error::{check_finite, err, ModelError};
use super::super::schema::{FrameSpec, JointKind};
use crate::math::rotation::{quat_norm, Quat};
use nalgebra::{Matrix3, SymmetricEigen, Vector3};

/// Relative tolerance on unit vectors, unit quaternions and perpendicularity
/// in model files: loose enough for values typed to 7 digits, tight enough to
/// catch a wrong axis.
pub(super) const UNIT_TOL: f64 = 1e-6;

/// `v` is finite and `> 0` (false for NaN).
pub(super) fn positive_finite(v: f64) -> bool {
    v.is_finite() && v > 0.0
}

/// Layout of a hinge's coordinates (`q0`, `rest`) and speeds (`u0`,
/// `stiffness`, `damping`), for messages.
fn layout(kind: JointKind, coordinates: bool) -> &'static str {
    match (kind, coordinates) {
        (JointKind::Fixed, _) => "none",
        (JointKind::Revolute, _) => "[angle]",
        (JointKind::Prismatic, _) => "[displacement]",
        (JointKind::Cylindrical, _) => "[angle, displacement]",
        (JointKind::Universal, _) => "[angle about axis, angle about axis2]",
        (JointKind::Planar, _) => "[along axis2, along axis x axis2, angle about axis]",
        (JointKind::Spherical, true) => "[q0, q1, q2, q3]",
        (JointKind::Spherical, false) => "[wx, wy, wz]",
        (JointKind::Free, true) => "[x, y, z, q0, q1, q2, q3]",
        (JointKind::Free, false) => "[vx, vy, vz, wx, wy, wz]",
    }
}

pub(super) fn fmt_vec(v: &[f64]) -> String {
    let parts: Vec<String> = v.iter().map(|x| format!("{x}")).collect();
    format!("[{}]", parts.join(", "))
}

/// A unit vector: finite, non-zero, norm 1 within [`UNIT_TOL`].
pub(super) fn unit_vector(path: &str, v: [f64; 3]) -> Result<Vector3<f64>, ModelError> {
    check_finite(path, &v)?;
    let n = Vector3::from(v).norm();
    if n == 0.0 {
        return Err(err(path, "expected a unit vector, found the zero vector"));
    }
    if (n - 1.0).abs() > UNIT_TOL {
        return Err(err(
            path,
            format!(
                "expected a unit vector, found {} with norm {n}",
                fmt_vec(&v)
            ),
        ));
    }
    Ok(Vector3::from(v) / n)
}

pub(super) fn unit_quat(path: &str, q: [f64; 4]) -> Result<Quat, ModelError> {
    check_finite(path, &q)?;
    let n = quat_norm(&q);
    if (n - 1.0).abs() > UNIT_TOL {
        return Err(err(
            path,
            format!(
                "expected a unit quaternion (scalar first), found {} with norm {n}",
                fmt_vec(&q)
            ),
        ));
    }
    Ok([q[0] / n, q[1] / n, q[2] / n, q[3] / n])
}

/// Names become parts of FMI structured names: `[A-Za-z_][A-Za-z0-9_]*`.
pub(super) fn check_name(path: &str, name: &str) -> Result<(), ModelError> {
    let mut chars = name.chars();
    let ok = match chars.next() {
        Some(c) if c.is_ascii_alphabetic() || c == '_' => {
            chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
        }
        _ => false,
    };
    if !ok {
        return Err(err(
            path,
            format!(
                "expected a name of letters, digits and '_' starting with a letter, found \"{name}\""
            ),
        ));
    }
    if name == "ground" || name == "system" {
        return Err(err(
            path,
            format!("expected a name other than the reserved \"{name}\""),
        ));
    }
    Ok(())
}

/// Inertia tensor from its diagonal and products; positive definite and
/// satisfying the triangle inequality of principal moments.
pub(super) fn inertia_tensor(
    path: &str,
    diag: [f64; 3],
    prod: [f64; 3],
) -> Result<Matrix3<f64>, ModelError> {
    check_finite(&format!("{path}.inertia"), &diag)?;
    check_finite(&format!("{path}.inertia_products"), &prod)?;
    let i = Matrix3::new(
        diag[0], prod[0], prod[1], prod[0], diag[1], prod[2], prod[1], prod[2], diag[2],
    );
    let eig = SymmetricEigen::new(i).eigenvalues;
    let (a, b, c) = (eig[0], eig[1], eig[2]);
    let scale = a.abs() + b.abs() + c.abs();
    if a <= 0.0 || b <= 0.0 || c <= 0.0 {
        return Err(err(
            format!("{path}.inertia"),
            format!(
                "expected a positive definite inertia tensor, found principal moments {}",
                fmt_vec(&[a, b, c])
            ),
        ));
    }
    let tol = 1e-12 * scale;
    if a > b + c + tol || b > a + c + tol || c > a + b + tol {
        return Err(err(
            format!("{path}.inertia"),
            format!(
                "expected principal moments satisfying the triangle inequality (each at most the sum of the other two), found {}",
                fmt_vec(&[a, b, c])
            ),
        ));
    }
    Ok(i)
}

/// "1 value", "3 values".
fn values(n: usize) -> String {
    if n == 1 {
        "1 value".into()
    } else {
        format!("{n} values")
    }
}

/// A per-coordinate (`coordinates`) or per-speed list of a hinge of `kind`
/// with `n` entries.
pub(super) fn vec_len(
    path: &str,
    v: &Option<Vec<f64>>,
    n: usize,
    kind: JointKind,
    coordinates: bool,
) -> Result<Vec<f64>, ModelError> {
    match v {
        None => Ok(vec![0.0; n]),
        Some(v) => {
            if v.len() != n {
                return Err(err(
                    path,
                    format!(
                        "expected {} {} for a {} hinge, found {}",
                        values(n),
                        layout(kind, coordinates),
                        kind.name(),
                        values(v.len())
                    ),
                ));
            }
            check_finite(path, v)?;
            Ok(v.clone())
        }
    }
}

pub(super) fn frame(path: &str, f: &FrameSpec) -> Result<(Vector3<f64>, Quat), ModelError> {
    check_finite(&format!("{path}.position"), &f.position)?;
    let q = unit_quat(&format!("{path}.orientation"), f.orientation)?;
    Ok((Vector3::from(f.position), q))
}

/// A unit vector perpendicular to `a`.
pub(super) fn any_perpendicular(a: &Vector3<f64>) -> Vector3<f64> {
    let trial = if a.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    (trial - a * a.dot(&trial)).normalize()
}
