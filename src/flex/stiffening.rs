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

/// The second-order displacement of a point (eq. (10.14), (10.20)):
/// a beam point's foreshortening along the body's `fs_axis` `x̂`,
/// `δ = −½ (ηᵀGη) x̂` (eq. (10.9), `𝒢_i = −x̂_i G`), kept as one matrix so
/// that the beam path costs one quadratic form; or a general node of a SID
/// or nodal body, `δ_i = ½ ηᵀ𝒢_iη` along `e_i` (`𝒢_i` symmetric).
#[derive(Debug, Clone, PartialEq)]
pub enum SecondOrder {
    /// Foreshortening matrix `G` along the body's `fs_axis` (eq. (10.9)).
    Axis(DMatrix<f64>),
    /// `[𝒢_x, 𝒢_y, 𝒢_z]` (eq. (10.20)).
    General(Box<[DMatrix<f64>; 3]>),
}

impl SecondOrder {
    /// `δ`, `δ̇` and the bias `∂²δ/∂t²|_{η̈=0}` (eq. (10.9), (10.21)).
    #[inline]
    pub fn motion(&self, axis: &Vector3<f64>, eta: &[f64], eta_d: &[f64]) -> Foreshortening {
        match self {
            SecondOrder::Axis(g) => foreshortening(axis, g, eta, eta_d),
            SecondOrder::General(g) => field_foreshortening(g, eta, eta_d),
        }
    }

    /// `∂δ/∂η_m`: `−(Gη)_m x̂` or `Σ_i (𝒢_iη)_m e_i` (eq. (10.11), (10.21)).
    #[inline]
    pub fn column(&self, axis: &Vector3<f64>, eta: &[f64], m: usize) -> Vector3<f64> {
        match self {
            SecondOrder::Axis(g) => foreshortening_column(axis, g, eta, m),
            SecondOrder::General(g) => field_column(g, eta, m),
        }
    }

    /// Whether every matrix is `n × n`.
    pub fn is_n_by_n(&self, n: usize) -> bool {
        let sq = |g: &DMatrix<f64>| g.nrows() == n && g.ncols() == n;
        match self {
            SecondOrder::Axis(g) => sq(g),
            SecondOrder::General(g) => g.iter().all(sq),
        }
    }

    /// The three matrices `𝒢_i` (eq. (10.20)): `−x̂_i G` for a beam point.
    pub fn fields(&self, axis: &Vector3<f64>) -> [DMatrix<f64>; 3] {
        match self {
            SecondOrder::Axis(g) => std::array::from_fn(|i| g * (-axis[i])),
            SecondOrder::General(g) => (**g).clone(),
        }
    }
}

/// Geometric stiffening of a SID or nodal body from its load cases
/// (docs/derivation.md eq. (10.14)–(10.18)): the geometric stiffness per
/// unit load of the 3 uniform body-force fields `b = e_i` and the 9 linear
/// ones `b = p_j e_i` (per unit mass, the body clamped at its origin), and
/// the four unit-weight points that carry the same second-order terms.
#[derive(Debug, Clone, PartialEq)]
pub struct FieldStiffening {
    /// `K_σ[e_i] = −Γ_i`, `Γ_i = ∫ 𝒢_i dm` (eq. (10.15)), n×n each.
    pub translation: [DMatrix<f64>; 3],
    /// `linear[i][j] = K_σ[p_j e_i] = −Γ_ij`, `Γ_ij = ∫ p_j 𝒢_i dm`.
    pub linear: [[DMatrix<f64>; 3]; 3],
    /// The four points of eq. (10.17): unit weight at `0, e_x, e_y, e_z`
    /// with the field `𝒢(e_j) = Γ_·j`, `𝒢(0) = Γ_· − Σ_j Γ_·j`.
    pub points: Vec<FieldPoint>,
}

/// A point of unit weight at `p` (body frame) whose second-order
/// displacement is `½ ηᵀ 𝒢_i η` along `e_i` (eq. (10.14), (10.17)).
#[derive(Debug, Clone, PartialEq)]
pub struct FieldPoint {
    pub p: Vector3<f64>,
    pub g: [DMatrix<f64>; 3],
}

impl FieldStiffening {
    /// From the geometric stiffnesses per unit load (symmetric n×n each).
    pub fn new(translation: [DMatrix<f64>; 3], linear: [[DMatrix<f64>; 3]; 3]) -> Self {
        // Γ = −K_σ (eq. (10.15)); the points of eq. (10.17).
        let gam = |k: &DMatrix<f64>| -k;
        let mut points = Vec::with_capacity(4);
        let origin: [DMatrix<f64>; 3] = std::array::from_fn(|i| {
            let mut g = gam(&translation[i]);
            for lin in &linear[i] {
                g -= gam(lin);
            }
            g
        });
        points.push(FieldPoint {
            p: Vector3::zeros(),
            g: origin,
        });
        for j in 0..3 {
            points.push(FieldPoint {
                p: Vector3::ith(j, 1.0),
                g: std::array::from_fn(|i| gam(&linear[i][j])),
            });
        }
        FieldStiffening {
            translation,
            linear,
            points,
        }
    }

    /// The load cases of particles with second-order terms: foreshortening
    /// matrices `G_k` along `axis` (a beam, eq. (10.9): `𝒢_k = −G_k x̂`),
    /// eq. (10.18): `K_σ[e_i] = Σ m_k x̂_i G_k`,
    /// `K_σ[p_j e_i] = Σ m_k p_k,j x̂_i G_k`; or general ones (eq. (10.22)):
    /// `K_σ[e_i] = −Σ m_k 𝒢_i,k`, `K_σ[p_j e_i] = −Σ m_k p_k,j 𝒢_i,k`.
    pub fn of_foreshortening<'a>(
        n: usize,
        axis: &Vector3<f64>,
        particles: impl Iterator<Item = (f64, Vector3<f64>, &'a SecondOrder)>,
    ) -> Self {
        let mut t: [DMatrix<f64>; 3] = std::array::from_fn(|_| DMatrix::zeros(n, n));
        let mut l: [[DMatrix<f64>; 3]; 3] =
            std::array::from_fn(|_| std::array::from_fn(|_| DMatrix::zeros(n, n)));
        for (m, p, so) in particles {
            match so {
                SecondOrder::Axis(g) => {
                    for i in 0..3 {
                        t[i] += g * (m * axis[i]);
                        for j in 0..3 {
                            l[i][j] += g * (m * axis[i] * p[j]);
                        }
                    }
                }
                SecondOrder::General(g) => {
                    for i in 0..3 {
                        t[i] -= &g[i] * m;
                        for j in 0..3 {
                            l[i][j] -= &g[i] * (m * p[j]);
                        }
                    }
                }
            }
        }
        FieldStiffening::new(t, l)
    }

    /// Adds the load cases of particles with second-order terms (as
    /// [`FieldStiffening::of_foreshortening`]) to these.
    pub fn add_particles<'a>(
        &mut self,
        axis: &Vector3<f64>,
        particles: impl Iterator<Item = (f64, Vector3<f64>, &'a SecondOrder)>,
    ) {
        let n = self.translation[0].nrows();
        let more = FieldStiffening::of_foreshortening(n, axis, particles);
        for i in 0..3 {
            self.translation[i] += &more.translation[i];
            for j in 0..3 {
                self.linear[i][j] += &more.linear[i][j];
            }
        }
        *self = FieldStiffening::new(self.translation.clone(), self.linear.clone());
    }

    /// Adds a point mass `m` at `p` with the second-order term `so` (a
    /// device on a node of a SID body): its terms of eq. (10.18), (10.22).
    pub fn add_point_mass(
        &mut self,
        m: f64,
        p: &Vector3<f64>,
        axis: &Vector3<f64>,
        so: &SecondOrder,
    ) {
        self.add_particles(axis, [(m, *p, so)].into_iter());
    }

    /// `K_σ[b]` of the rigid-motion field `b(p) = b0 + B p` (eq. (10.16)):
    /// `Σ_i b0_i K_σ[e_i] + Σ_ij B_ij K_σ[p_j e_i]`.
    pub fn stiffness_of(&self, b0: &Vector3<f64>, b: &nalgebra::Matrix3<f64>) -> DMatrix<f64> {
        let n = self.translation[0].nrows();
        let mut k = DMatrix::zeros(n, n);
        for i in 0..3 {
            k += &self.translation[i] * b0[i];
            for j in 0..3 {
                k += &self.linear[i][j] * b[(i, j)];
            }
        }
        k
    }
}

/// `δ = ½ ηᵀ𝒢η`, `δ̇ = ηᵀ𝒢η̇` and the bias `η̇ᵀ𝒢η̇` of a field point,
/// component by component (eq. (10.14); `𝒢_i` symmetric).
#[inline]
pub fn field_foreshortening(g: &[DMatrix<f64>; 3], eta: &[f64], eta_d: &[f64]) -> Foreshortening {
    let mut f = Foreshortening::NONE;
    for i in 0..3 {
        let (mut ege, mut eged, mut edged) = (0.0, 0.0, 0.0);
        let gi = &g[i];
        for m in 0..eta.len() {
            for n in 0..eta.len() {
                let gmn = gi[(m, n)];
                ege += eta[m] * gmn * eta[n];
                eged += eta[m] * gmn * eta_d[n];
                edged += eta_d[m] * gmn * eta_d[n];
            }
        }
        f.disp[i] = 0.5 * ege;
        f.rate[i] = eged;
        f.bias[i] = edged;
    }
    f
}

/// The partial of a field point's `δ` with respect to `η_m`, `(𝒢_i η)_m e_i`
/// (eq. (10.14)).
#[inline]
pub fn field_column(g: &[DMatrix<f64>; 3], eta: &[f64], m: usize) -> Vector3<f64> {
    Vector3::from_fn(|i, _| (0..eta.len()).map(|n| g[i][(m, n)] * eta[n]).sum())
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

    /// A beam's foreshortening written as load cases (eq. (10.18)) and
    /// back as field points (eq. (10.17)) reproduces the two mass moments
    /// of the field that the consistent terms use (eq. (10.15)),
    /// `Σ m δ` and `Σ m δ pᵀ`, at a random state: the points' sums equal
    /// the particles' to round-off (1e-13 relative).
    #[test]
    fn field_points_carry_the_particles_mass_moments() {
        let axis = Vector3::new(0.6, 0.0, 0.8);
        let g1 = DMatrix::from_row_slice(2, 2, &[2.0, 0.3, 0.3, 1.5]);
        let g2 = DMatrix::from_row_slice(2, 2, &[0.7, -0.2, -0.2, 3.0]);
        let parts = [
            (1.5, Vector3::new(1.0, 0.2, -0.4), &g1),
            (0.7, Vector3::new(-2.0, 0.5, 1.1), &g2),
        ];
        let (s1, s2) = (SecondOrder::Axis(g1.clone()), SecondOrder::Axis(g2.clone()));
        let so = [(parts[0].0, parts[0].1, &s1), (parts[1].0, parts[1].1, &s2)];
        let fsf = FieldStiffening::of_foreshortening(2, &axis, so.into_iter());
        let (eta, eta_d) = ([0.2, -0.1], [0.7, 0.4]);
        let (mut s, mut e) = (Vector3::zeros(), nalgebra::Matrix3::zeros());
        for (m, p, g) in parts {
            let d = foreshortening(&axis, g, &eta, &eta_d).disp;
            s += d * m;
            e += d * p.transpose() * m;
        }
        let (mut s2, mut e2) = (Vector3::zeros(), nalgebra::Matrix3::zeros());
        for pt in &fsf.points {
            let d = field_foreshortening(&pt.g, &eta, &eta_d).disp;
            s2 += d;
            e2 += d * pt.p.transpose();
        }
        assert!((s - s2).amax() < 1e-13 * s.amax(), "{s} vs {s2}");
        assert!((e - e2).amax() < 1e-13 * e.amax(), "{e} vs {e2}");
        // A uniform field along the axis stretches the beam: K_σ = Σ m G
        // (the axial force's stiffness, eq. (10.12)), positive definite.
        let k = fsf.stiffness_of(&axis, &nalgebra::Matrix3::zeros());
        assert!((k - (&g1 * 1.5 + &g2 * 0.7)).amax() < 1e-13);
    }
}
