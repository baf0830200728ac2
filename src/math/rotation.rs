//! Quaternions, scalar first `[q0, q1, q2, q3]`, rotating vectors from the
//! body (inner) frame to the outer frame: `v_outer = C(q) v_body`
//! (docs/conventions.md §4; docs/derivation.md eq. (2.1)–(2.3)).

use nalgebra::{Matrix3, Vector3};

pub type Quat = [f64; 4];

pub const QUAT_IDENTITY: Quat = [1.0, 0.0, 0.0, 0.0];

/// Hamilton product `a ⊗ b`; `C(a ⊗ b) = C(a) C(b)`.
pub fn quat_mul(a: &Quat, b: &Quat) -> Quat {
    [
        a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
        a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
        a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
        a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0],
    ]
}

pub fn quat_conj(q: &Quat) -> Quat {
    [q[0], -q[1], -q[2], -q[3]]
}

pub fn quat_norm(q: &Quat) -> f64 {
    (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt()
}

/// The rows of the direction cosine matrix `C(q)`, eq. (2.1), as arrays
/// (the rigid cluster's derivative works on `[f64; 3]`).
#[inline(always)]
pub fn quat_rows(q: &Quat) -> [[f64; 3]; 3] {
    let [w, x, y, z] = *q;
    [
        [
            1.0 - 2.0 * (y * y + z * z),
            2.0 * (x * y - w * z),
            2.0 * (x * z + w * y),
        ],
        [
            2.0 * (x * y + w * z),
            1.0 - 2.0 * (x * x + z * z),
            2.0 * (y * z - w * x),
        ],
        [
            2.0 * (x * z - w * y),
            2.0 * (y * z + w * x),
            1.0 - 2.0 * (x * x + y * y),
        ],
    ]
}

/// Direction cosine matrix `C(q)`, eq. (2.1).
pub fn quat_to_matrix(q: &Quat) -> Matrix3<f64> {
    let [r0, r1, r2] = quat_rows(q);
    Matrix3::new(
        r0[0], r0[1], r0[2], r1[0], r1[1], r1[2], r2[0], r2[1], r2[2],
    )
}

/// Quaternion of a rotation by `angle` about the unit `axis`.
pub fn quat_from_axis_angle(axis: &Vector3<f64>, angle: f64) -> Quat {
    let (s, c) = (0.5 * angle).sin_cos();
    [c, s * axis.x, s * axis.y, s * axis.z]
}

/// Kinematic equation `q̇ = ½ q ⊗ [0, ω]`, `ω` in the inner frame, eq. (2.2).
pub fn quat_derivative(q: &Quat, omega: &Vector3<f64>) -> Quat {
    let w = [0.0, omega.x, omega.y, omega.z];
    let p = quat_mul(q, &w);
    [0.5 * p[0], 0.5 * p[1], 0.5 * p[2], 0.5 * p[3]]
}

/// Rotation vector `θ = angle · axis` of `q`, angle in `[0, π]`, eq. (2.3).
/// The sign of `q` is chosen so that the shorter rotation is returned.
pub fn quat_to_rotation_vector(q: &Quat) -> Vector3<f64> {
    let (w, v) = if q[0] < 0.0 {
        (-q[0], Vector3::new(-q[1], -q[2], -q[3]))
    } else {
        (q[0], Vector3::new(q[1], q[2], q[3]))
    };
    let s = v.norm();
    if s < 1e-12 {
        // θ ≈ 2 v / w to second order.
        return v * (2.0 / w.max(1e-300));
    }
    v * (2.0 * s.atan2(w) / s)
}

/// Normalise in place; returns the norm before normalisation.
pub fn quat_normalize(q: &mut [f64]) -> f64 {
    let n = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
    if n > 0.0 {
        for x in q.iter_mut().take(4) {
            *x /= n;
        }
    }
    n
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn product_composes_rotations() {
        let a = quat_from_axis_angle(&Vector3::new(0.0, 0.6, 0.8), 0.7);
        let b = quat_from_axis_angle(&Vector3::new(1.0, 0.0, 0.0), -1.3);
        let lhs = quat_to_matrix(&quat_mul(&a, &b));
        let rhs = quat_to_matrix(&a) * quat_to_matrix(&b);
        assert!((lhs - rhs).norm() < 1e-15);
    }

    #[test]
    fn rotation_about_z_maps_x_to_y() {
        let q = quat_from_axis_angle(&Vector3::z(), std::f64::consts::FRAC_PI_2);
        let v = quat_to_matrix(&q) * Vector3::x();
        assert!((v - Vector3::y()).norm() < 1e-15);
    }

    #[test]
    fn rotation_vector_round_trip() {
        let axis = Vector3::new(1.0, -2.0, 0.5).normalize();
        for &ang in &[1e-9, 0.3, 2.0, 3.1] {
            let th = quat_to_rotation_vector(&quat_from_axis_angle(&axis, ang));
            assert!((th - axis * ang).norm() < 1e-14 * (1.0 + ang));
        }
    }
}
