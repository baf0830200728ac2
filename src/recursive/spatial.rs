//! Spatial algebra in a body frame, docs/recursive.md §1.
//!
//! A motion vector is `[ω; v]` (angular velocity; velocity of the body-fixed
//! point at the frame's origin), a force vector `[n; f]` (moment about the
//! origin; force), both in the frame's components. Accelerations are the
//! classical ones `[ω̇; a]` (time derivatives in N of `ω` and of the velocity
//! of the body-fixed point at the origin, in the frame's components).

use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};

/// `ã`, the cross-product matrix: `ã b = a × b`.
pub use crate::math::skew;

/// Transform of motion vectors from a parent frame P to a body frame B,
/// eq. (R2): `X = [E 0; −r̃ E  E]` with `E = C_B_P` and `r` the position of
/// B's origin from P's, in B components.
pub fn motion_transform(e: &Matrix3<f64>, r_B: &Vector3<f64>) -> Matrix6<f64> {
    let mut x = Matrix6::zeros();
    x.fixed_view_mut::<3, 3>(0, 0).copy_from(e);
    x.fixed_view_mut::<3, 3>(3, 3).copy_from(e);
    x.fixed_view_mut::<3, 3>(3, 0).copy_from(&(-skew(r_B) * e));
    x
}

/// Rigid-body spatial inertia about the body origin, eq. (R4):
/// `M = [I_C + m c̃ c̃ᵀ, m c̃; m c̃ᵀ, m 1]`.
pub fn spatial_inertia(m: f64, c: &Vector3<f64>, i_c: &Matrix3<f64>) -> Matrix6<f64> {
    let cx = skew(c);
    let mut s = Matrix6::zeros();
    s.fixed_view_mut::<3, 3>(0, 0)
        .copy_from(&(i_c + cx * cx.transpose() * m));
    s.fixed_view_mut::<3, 3>(0, 3).copy_from(&(cx * m));
    s.fixed_view_mut::<3, 3>(3, 0)
        .copy_from(&(cx.transpose() * m));
    s.fixed_view_mut::<3, 3>(3, 3)
        .copy_from(&(Matrix3::identity() * m));
    s
}

/// `[a; b]`.
pub fn join(a: &Vector3<f64>, b: &Vector3<f64>) -> Vector6<f64> {
    Vector6::new(a.x, a.y, a.z, b.x, b.y, b.z)
}

/// Angular (first three) part of a spatial vector.
pub fn ang(v: &Vector6<f64>) -> Vector3<f64> {
    Vector3::new(v[0], v[1], v[2])
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The force transform `Xᵀ` is the dual of `X`: power is invariant,
    /// `(X v)·f = v·(Xᵀ f)`, and `Xᵀ f` is the same force system moved to P
    /// (`n_P = Eᵀ n + r_P × Eᵀ f`). Round-off only: 1e-13 on O(1) values.
    #[test]
    fn force_transform_moves_moments() {
        let e = crate::math::rotation::quat_to_matrix(&[0.8, 0.36, -0.48, 0.0]);
        let r = Vector3::new(0.3, -1.2, 0.7);
        let x = motion_transform(&e, &r);
        let n = Vector3::new(0.2, 0.5, -0.1);
        let f = Vector3::new(-1.0, 0.4, 2.0);
        let fp = x.transpose() * join(&n, &f);
        let r_P = e.transpose() * r;
        let n_P = e.transpose() * n + r_P.cross(&(e.transpose() * f));
        assert!((ang(&fp) - n_P).norm() < 1e-13);
        assert!((Vector3::new(fp[3], fp[4], fp[5]) - e.transpose() * f).norm() < 1e-13);
    }
}
