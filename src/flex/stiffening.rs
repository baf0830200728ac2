//! Consistent geometric stiffening of a beam particle (docs/derivation.md
//! §10, eq. (10.10)–(10.13)).
//!
//! A beam point foreshortens by `δρ = −s x̂`, `s = ½ ηᵀ G η` (eq. (10.9)).
//! The consistent model keeps, of the kinetic and potential energy of the
//! foreshortened particle, exactly the terms of second order in the elastic
//! coordinates: the cross term `m Ṙ·δv` of the undeformed point's velocity
//! `Ṙ` with the foreshortening's velocity `δv`, and `−m g·δρ` (eq. (10.10)).
//! Its modal equations then carry the geometric stiffness of the axial
//! force that the rigid motion's inertial load (centrifugal, Euler,
//! translational, gravity) induces, `K_g = Σ_k m_k G_k x̂·(g − a_k^R)`
//! (eq. (10.12)), and the system stays Lagrangian (energy and momentum are
//! conserved to round-off).

use nalgebra::{DMatrix, Vector3};

/// The foreshortening of one particle, body components: `δρ = −s x̂`, its
/// relative rate `δρ̇ = −ṡ x̂` and the part of `δρ̈` at `η̈ = 0`,
/// `−(η̇ᵀ G η̇) x̂` (eq. (10.9)).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Foreshortening {
    pub disp: Vector3<f64>,
    pub rate: Vector3<f64>,
    pub bias: Vector3<f64>,
}

impl Foreshortening {
    pub const NONE: Foreshortening = Foreshortening {
        disp: Vector3::new(0.0, 0.0, 0.0),
        rate: Vector3::new(0.0, 0.0, 0.0),
        bias: Vector3::new(0.0, 0.0, 0.0),
    };
}

/// `δρ`, `δρ̇` and the bias of a point with foreshortening matrix `g`
/// along `axis` (eq. (10.9)): `s = ½ ηᵀGη`, `ṡ = ηᵀGη̇` (`G` symmetric).
#[inline]
pub fn foreshortening(
    axis: &Vector3<f64>,
    g: &DMatrix<f64>,
    eta: &[f64],
    eta_d: &[f64],
) -> Foreshortening {
    let (mut ege, mut eged, mut edged) = (0.0, 0.0, 0.0);
    for m in 0..eta.len() {
        for n in 0..eta.len() {
            let gmn = g[(m, n)];
            ege += eta[m] * gmn * eta[n];
            eged += eta[m] * gmn * eta_d[n];
            edged += eta_d[m] * gmn * eta_d[n];
        }
    }
    Foreshortening {
        disp: -axis * (0.5 * ege),
        rate: -axis * eged,
        bias: -axis * edged,
    }
}

/// The partial of `δρ` with respect to `η_m`, `−(G η)_m x̂` (eq. (10.11)).
#[inline]
pub fn foreshortening_column(
    axis: &Vector3<f64>,
    g: &DMatrix<f64>,
    eta: &[f64],
    m: usize,
) -> Vector3<f64> {
    let ge: f64 = (0..eta.len()).map(|n| g[(m, n)] * eta[n]).sum();
    -axis * ge
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `δρ̇` is the time derivative of `δρ` along `η(t) = η₀ + t η̇₀`, and the
    /// columns are the partials `∂δρ/∂η_m`: central differences agree to
    /// 1e-8 (step 1e-5, truncation ~h² on O(1) entries).
    #[test]
    fn rate_and_columns_are_the_derivatives_of_the_displacement() {
        let g = DMatrix::from_row_slice(2, 2, &[2.0, 0.3, 0.3, 1.5]);
        let axis = Vector3::new(0.0, 0.6, 0.8);
        let (eta, eta_d) = ([0.2, -0.1], [0.7, 0.4]);
        let f0 = foreshortening(&axis, &g, &eta, &eta_d);
        let h = 1e-5;
        let at = |t: f64| {
            let e = [eta[0] + t * eta_d[0], eta[1] + t * eta_d[1]];
            foreshortening(&axis, &g, &e, &eta_d).disp
        };
        assert!(((at(h) - at(-h)) / (2.0 * h) - f0.rate).norm() < 1e-8);
        for m in 0..2 {
            let mut e = eta;
            e[m] += h;
            let p = foreshortening(&axis, &g, &e, &eta_d).disp;
            e[m] -= 2.0 * h;
            let q = foreshortening(&axis, &g, &e, &eta_d).disp;
            let col = foreshortening_column(&axis, &g, &eta, m);
            assert!(((p - q) / (2.0 * h) - col).norm() < 1e-8);
        }
        // d²δρ/dt² at η̈ = 0 is the bias.
        let dd = (at(h) - 2.0 * at(0.0) + at(-h)) / (h * h);
        assert!((dd - f0.bias).norm() < 1e-4);
    }
}
