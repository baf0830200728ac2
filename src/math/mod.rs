//! Small rotation and linear-algebra helpers with the project's conventions.

pub mod cholesky;
pub mod definite_eigen;
pub mod rotation;

pub use nalgebra::{Matrix3, Vector3};

/// Skew-symmetric cross-product matrix: `skew(a) b = a × b`.
pub fn skew(a: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -a.z, a.y, a.z, 0.0, -a.x, -a.y, a.x, 0.0)
}
