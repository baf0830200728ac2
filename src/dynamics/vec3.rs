//! Three-vectors as plain `[f64; 3]` for the rigid cluster's derivative
//! (`cluster.rs`, docs/derivation.md §15): straight-line scalar arithmetic,
//! each function the obvious formula in the obvious order (the same
//! order as nalgebra's, so that results agree bit for bit).

pub type A3 = [f64; 3];

#[inline(always)]
pub fn dot(a: &A3, b: &A3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

#[inline(always)]
pub fn cross(a: &A3, b: &A3) -> A3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

#[inline(always)]
pub fn add(a: &A3, b: &A3) -> A3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

#[inline(always)]
pub fn sub(a: &A3, b: &A3) -> A3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

#[inline(always)]
pub fn scale(a: &A3, k: f64) -> A3 {
    [a[0] * k, a[1] * k, a[2] * k]
}

/// `m a` for a row-major `m`.
#[inline(always)]
pub fn mul(m: &[A3; 3], a: &A3) -> A3 {
    [dot(&m[0], a), dot(&m[1], a), dot(&m[2], a)]
}

/// `mᵀ a` for a row-major `m`.
#[inline(always)]
pub fn mul_t(m: &[A3; 3], a: &A3) -> A3 {
    [
        m[0][0] * a[0] + m[1][0] * a[1] + m[2][0] * a[2],
        m[0][1] * a[0] + m[1][1] * a[1] + m[2][1] * a[2],
        m[0][2] * a[0] + m[1][2] * a[1] + m[2][2] * a[2],
    ]
}

pub fn of(v: &nalgebra::Vector3<f64>) -> A3 {
    [v.x, v.y, v.z]
}

pub fn to_v(a: &A3) -> nalgebra::Vector3<f64> {
    nalgebra::Vector3::new(a[0], a[1], a[2])
}

/// Rows of a nalgebra matrix.
pub fn rows(m: &nalgebra::Matrix3<f64>) -> [A3; 3] {
    [
        [m[(0, 0)], m[(0, 1)], m[(0, 2)]],
        [m[(1, 0)], m[(1, 1)], m[(1, 2)]],
        [m[(2, 0)], m[(2, 1)], m[(2, 2)]],
    ]
}

/// `Err` when an entry of `x` is NaN or infinite: its exponent bits all
/// set. Branch-free over the slice (an or of masks), so that it vectorises.
#[inline]
pub fn all_finite(x: &[f64]) -> bool {
    const EXP: u64 = 0x7ff0_0000_0000_0000;
    let bad = x
        .iter()
        .fold(0u64, |m, v| m | u64::from(v.to_bits() & EXP == EXP));
    bad == 0
}
