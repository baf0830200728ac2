//! A flexible body as the engine sees it (docs/derivation.md §10): lumped
//! particles (mass, rotary inertia, mode shapes `Φ`, `Ψ`) that carry the
//! body's distributed mass, the attachment nodes where hinges, VSCMGs and
//! sensors sit, and the modal stiffness and damping.
//!
//! Particles move as `r_k = p_k + Φ_k η` in the body frame, exactly, so the
//! kinetic energy is that of a system of particles and momentum and energy
//! are conserved to round-off; a body given as a beam is sampled at the
//! Gauss points of its elements, which reproduces the finite-element
//! consistent mass matrix exactly (eq. (10.6)).
//!
//! A body given by precomputed modal invariants (SID form, §11) has no
//! particles: its mass integrals are in [`FlexBody::invariants`].

use super::beam::{beam_fe, element_at, family_modes, shape_matrix, BeamFe, BeamModes, BeamSpec};
use super::invariants::ModalInvariants;
use super::stiffening::{FieldPoint, FieldStiffening, Foreshortening, SecondOrder};
use nalgebra::{DMatrix, Matrix3, Vector3};

/// A mass point of a flexible body.
#[derive(Debug, Clone, PartialEq)]
pub struct Particle {
    /// Undeformed position in the body frame.
    pub r_PB_B: Vector3<f64>,
    pub mass: f64,
    /// Rotary inertia about the particle, body axes (may be zero).
    pub I_B: Matrix3<f64>,
    /// Translation and small-rotation shape per mode.
    pub phi: Vec<Vector3<f64>>,
    pub psi: Vec<Vector3<f64>>,
    /// Second-order displacement (eq. (10.9), (10.20)): a beam point's
    /// foreshortening, or a device mass on a node with a general term.
    pub fs: Option<SecondOrder>,
}

/// A named point of a flexible body where things attach or are measured.
#[derive(Debug, Clone, PartialEq)]
pub struct FlexNode {
    pub name: String,
    pub r_NB_B: Vector3<f64>,
    pub phi: Vec<Vector3<f64>>,
    pub psi: Vec<Vector3<f64>>,
    /// Second-order displacement (eq. (10.9), (10.20)): a beam node's
    /// foreshortening, or a SID or nodal node's `second_order`, if any.
    pub fs: Option<SecondOrder>,
}

/// Modal data of one flexible body.
#[derive(Debug, Clone, PartialEq)]
pub struct FlexBody {
    pub n_modes: usize,
    pub particles: Vec<Particle>,
    pub nodes: Vec<FlexNode>,
    /// Modal stiffness `K_ηη` and damping `D_ηη` (n_modes × n_modes).
    pub stiffness: DMatrix<f64>,
    pub damping: DMatrix<f64>,
    /// Modal mass `Σ m Φᵀ Φ + Σ Ψᵀ I Ψ` (for reporting and damping ratios).
    pub modal_mass: DMatrix<f64>,
    /// Natural frequencies of the body clamped at its inboard node [rad/s].
    pub omega: Vec<f64>,
    /// Indices into `nodes` of the sensor nodes.
    pub sensors: Vec<usize>,
    pub eta0: Vec<f64>,
    pub eta_dot0: Vec<f64>,
    pub geometric_stiffening: bool,
    /// Direction along which beam points foreshorten (the beam axis).
    pub fs_axis: Vector3<f64>,
    /// Offsets of the modal coordinates in `q` and rates in `u`.
    pub q_offset: usize,
    pub u_offset: usize,
    /// Rotary invariants (eq. (10.4)): `Σ I_k`, `Σ I_k Ψ_k` (per mode),
    /// `Σ Ψ_kᵀ I_k Ψ_k` of the particles (zero for a SID body, whose
    /// `invariants` carry its rotary inertia).
    pub rot_inertia: Matrix3<f64>,
    pub rot_psi: Vec<Vector3<f64>>,
    pub rot_psi_psi: DMatrix<f64>,
    /// Precomputed modal invariants (SID form, eq. (11.1)–(11.2)): `Some`
    /// for a body given that way (then `particles` is empty), `None` for
    /// beam and nodal bodies.
    pub invariants: Option<ModalInvariants>,
    /// Geometric stiffness per unit load of a SID or nodal body (eq.
    /// (10.14)–(10.18)), used when `geometric_stiffening` is set.
    pub field: Option<FieldStiffening>,
    /// Pre-stress `k_σ0`, `K_σ1` of a SID or nodal body (eq. (10.35)–
    /// (10.37)); `stiffness` then holds `K + K_σ1`.
    pub prestress: Option<super::prestress::Prestress>,
}

impl FlexBody {
    /// Its modal coordinates `η` and rates `η̇` within the state `x` of a
    /// system with `nq` coordinates (docs/conventions.md §7: `x = [q, u, …]`, the modal
    /// ones after the hinge ones in each).
    #[inline]
    pub fn modal_state<'a>(&self, x: &'a [f64], nq: usize) -> (&'a [f64], &'a [f64]) {
        let (nm, fu) = (self.n_modes, self.u_offset);
        (
            &x[self.q_offset..self.q_offset + nm],
            &x[nq + fu..nq + fu + nm],
        )
    }

    pub fn node_index(&self, name: &str) -> Option<usize> {
        self.nodes.iter().position(|n| n.name == name)
    }

    /// A body of `n_modes` modes from its mass data (particles, or the
    /// invariants of a SID body), nodes, modal stiffness and frequencies;
    /// no damping, zero initial state, offsets 0, no stiffening; the modal
    /// mass and rotary invariants filled by [`FlexBody::finish`].
    pub fn new(
        n_modes: usize,
        particles: Vec<Particle>,
        nodes: Vec<FlexNode>,
        stiffness: DMatrix<f64>,
        omega: Vec<f64>,
        invariants: Option<ModalInvariants>,
    ) -> FlexBody {
        let nm = n_modes;
        let mut body = FlexBody {
            n_modes: nm,
            particles,
            nodes,
            stiffness,
            damping: DMatrix::zeros(nm, nm),
            modal_mass: DMatrix::zeros(nm, nm),
            omega,
            sensors: Vec::new(),
            eta0: vec![0.0; nm],
            eta_dot0: vec![0.0; nm],
            geometric_stiffening: false,
            fs_axis: Vector3::zeros(),
            q_offset: 0,
            u_offset: 0,
            rot_inertia: Matrix3::zeros(),
            rot_psi: Vec::new(),
            rot_psi_psi: DMatrix::zeros(nm, nm),
            invariants,
            field: None,
            prestress: None,
        };
        body.finish();
        body
    }

    /// Fills the modal mass and rotary invariants from the particles (from
    /// the invariants, eq. (11.5), for a SID body).
    pub fn finish(&mut self) {
        let nm = self.n_modes;
        if let Some(inv) = &self.invariants {
            self.modal_mass = inv.modal_mass();
            self.rot_inertia = Matrix3::zeros();
            self.rot_psi = vec![Vector3::zeros(); nm];
            self.rot_psi_psi = DMatrix::zeros(nm, nm);
            return;
        }
        let mut mm = DMatrix::zeros(nm, nm);
        let mut ri = Matrix3::zeros();
        let mut rp = vec![Vector3::zeros(); nm];
        let mut rpp = DMatrix::zeros(nm, nm);
        for p in &self.particles {
            ri += p.I_B;
            for a in 0..nm {
                rp[a] += p.I_B * p.psi[a];
                for b in 0..nm {
                    let ip = p.I_B * p.psi[b];
                    rpp[(a, b)] += p.psi[a].dot(&ip);
                    mm[(a, b)] += p.mass * p.phi[a].dot(&p.phi[b]) + p.psi[a].dot(&ip);
                }
            }
        }
        self.modal_mass = mm;
        self.rot_inertia = ri;
        self.rot_psi = rp;
        self.rot_psi_psi = rpp;
    }

    /// Adds a point mass that moves with node `n` (a VSCMG's mass): a
    /// particle, or its share of the invariants of a SID body.
    pub fn add_point_mass(&mut self, n: usize, mass: f64) {
        let node = &self.nodes[n];
        if let Some(inv) = self.invariants.as_mut() {
            inv.add_point_mass(&node.r_NB_B, &node.phi, mass);
            // A node's mass with a second-order term adds its load cases
            // (eq. (10.18), (10.22)).
            if let (Some(field), Some(g)) = (self.field.as_mut(), node.fs.as_ref()) {
                field.add_point_mass(mass, &node.r_NB_B, &self.fs_axis, g);
            }
            self.finish();
            return;
        }
        self.particles.push(Particle {
            r_PB_B: node.r_NB_B,
            mass,
            I_B: Matrix3::zeros(),
            phi: node.phi.clone(),
            psi: node.psi.clone(),
            fs: node.fs.clone(),
        });
        self.finish();
    }

    pub fn total_mass(&self) -> f64 {
        let sid = self.invariants.as_ref().map_or(0.0, |i| i.mass);
        sid + self.particles.iter().map(|p| p.mass).sum::<f64>()
    }

    /// Body-frame offset from the origin, elastic velocity and elastic
    /// acceleration at `η̈ = 0` of a point with shapes `phi` and
    /// second-order term `fs` (eq. (10.1), (10.9), (10.21)):
    /// `ρ = p + Φη + δ`, `ρ̇ = Φη̇ + δ̇`, bias `δ̈|_{η̈=0}`; for a beam point
    /// `δ = −½ (ηᵀGη) x̂`, `δ̇ = −(ηᵀGη̇) x̂`, bias `−(η̇ᵀGη̇) x̂`.
    #[inline]
    pub fn point_motion(
        &self,
        p0: &Vector3<f64>,
        phi: &[Vector3<f64>],
        fs: Option<&SecondOrder>,
        eta: &[f64],
        eta_d: &[f64],
    ) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>) {
        let mut rho = *p0;
        let mut vel = Vector3::zeros();
        for m in 0..eta.len() {
            rho += phi[m] * eta[m];
            vel += phi[m] * eta_d[m];
        }
        let mut bias = Vector3::zeros();
        match (self.geometric_stiffening, fs) {
            (true, Some(SecondOrder::Axis(g))) => {
                let (mut ege, mut eged, mut edged) = (0.0, 0.0, 0.0);
                for m in 0..eta.len() {
                    for n in 0..eta.len() {
                        let gmn = g[(m, n)];
                        ege += eta[m] * gmn * eta[n];
                        eged += eta[m] * gmn * eta_d[n];
                        edged += eta_d[m] * gmn * eta_d[n];
                    }
                }
                rho -= self.fs_axis * (0.5 * ege);
                vel -= self.fs_axis * eged;
                bias -= self.fs_axis * edged;
            }
            (true, Some(so)) => {
                let d = so.motion(&self.fs_axis, eta, eta_d);
                rho += d.disp;
                vel += d.rate;
                bias += d.bias;
            }
            _ => {}
        }
        (rho, vel, bias)
    }

    /// Body-frame offset `p + Φη` and elastic velocity `Φη̇` of a particle
    /// without its foreshortening (eq. (10.1)); the consistent stiffening
    /// adds [`FlexBody::particle_foreshortening`] (eq. (10.10)).
    #[inline]
    pub fn linear_motion(
        p0: &Vector3<f64>,
        phi: &[Vector3<f64>],
        eta: &[f64],
        eta_d: &[f64],
    ) -> (Vector3<f64>, Vector3<f64>) {
        let mut rho = *p0;
        let mut vel = Vector3::zeros();
        for m in 0..eta.len() {
            rho += phi[m] * eta[m];
            vel += phi[m] * eta_d[m];
        }
        (rho, vel)
    }

    /// The field points of a stiffened SID or nodal body (eq. (10.17));
    /// none without stiffening or load cases.
    #[inline]
    pub fn field_points(&self) -> &[FieldPoint] {
        match (self.geometric_stiffening, &self.field) {
            (true, Some(f)) => &f.points,
            _ => &[],
        }
    }

    /// The second-order displacement of particle `p` (eq. (10.9),
    /// (10.21)), zero without stiffening or without a second-order term.
    #[inline]
    pub fn particle_foreshortening(
        &self,
        p: &Particle,
        eta: &[f64],
        eta_d: &[f64],
    ) -> Foreshortening {
        match (self.geometric_stiffening, p.fs.as_ref()) {
            (true, Some(so)) => so.motion(&self.fs_axis, eta, eta_d),
            _ => Foreshortening::NONE,
        }
    }

    /// `∂δρ/∂η_m` of particle `p`: `−(Gη)_m x̂` (eq. (10.11)) or
    /// `Σ_i (𝒢_iη)_m e_i` (eq. (10.21)), zero without stiffening.
    #[inline]
    pub fn particle_foreshortening_column(
        &self,
        p: &Particle,
        eta: &[f64],
        m: usize,
    ) -> Vector3<f64> {
        match (self.geometric_stiffening, p.fs.as_ref()) {
            (true, Some(so)) => so.column(&self.fs_axis, eta, m),
            _ => Vector3::zeros(),
        }
    }

    /// Body-frame offset `ρ = p + Φη + δ` of a point alone (eq. (10.1),
    /// (10.9), (10.21)).
    pub fn point_position(
        &self,
        p0: &Vector3<f64>,
        phi: &[Vector3<f64>],
        fs: Option<&SecondOrder>,
        eta: &[f64],
    ) -> Vector3<f64> {
        let mut rho = *p0;
        for m in 0..eta.len() {
            rho += phi[m] * eta[m];
        }
        match (self.geometric_stiffening, fs) {
            (true, Some(SecondOrder::Axis(g))) => {
                let mut ege = 0.0;
                for m in 0..eta.len() {
                    for n in 0..eta.len() {
                        ege += eta[m] * g[(m, n)] * eta[n];
                    }
                }
                rho -= self.fs_axis * (0.5 * ege);
            }
            (true, Some(SecondOrder::General(g))) => {
                for (i, gi) in g.iter().enumerate() {
                    let mut ege = 0.0;
                    for m in 0..eta.len() {
                        for n in 0..eta.len() {
                            ege += eta[m] * gi[(m, n)] * eta[n];
                        }
                    }
                    rho[i] += 0.5 * ege;
                }
            }
            _ => {}
        }
        rho
    }

    /// Shape column `∂ρ/∂η_m`: `Φ_m − (Gη)_m x̂` of a beam point (eq.
    /// (10.9)), `Φ_m + Σ_i (𝒢_iη)_m e_i` of a general one (eq. (10.21)).
    #[inline]
    pub fn point_shape(
        &self,
        phi: &[Vector3<f64>],
        fs: Option<&SecondOrder>,
        eta: &[f64],
        m: usize,
    ) -> Vector3<f64> {
        match (self.geometric_stiffening, fs) {
            (true, Some(SecondOrder::Axis(g))) => {
                let ge: f64 = (0..eta.len()).map(|n| g[(m, n)] * eta[n]).sum();
                phi[m] - self.fs_axis * ge
            }
            (true, Some(so)) => phi[m] + so.column(&self.fs_axis, eta, m),
            _ => phi[m],
        }
    }
}

/// Gauss–Legendre points on [0, 1] and weights (4 points: exact to degree 7,
/// so the cubic-times-cubic integrands of the consistent mass matrix are
/// integrated exactly), eq. (10.6).
const GAUSS4: [(f64, f64); 4] = [
    (0.069_431_844_202_973_71, 0.173_927_422_568_726_93),
    (0.330_009_478_207_571_87, 0.326_072_577_431_273_07),
    (0.669_990_521_792_428_1, 0.326_072_577_431_273_07),
    (0.930_568_155_797_026_3, 0.173_927_422_568_726_93),
];

/// Displacement and small rotation at `ξ ∈ [0, 1]` of an element of length
/// `h` from its two nodes' DOFs in local axes `[u, v, w, θx, θy, θz]`
/// (eq. (10.5)): axial and torsion linear, bending Hermite cubic with
/// `θz = dv/dx`, `θy = −dw/dx`.
fn interpolate(a: &[f64; 6], b: &[f64; 6], xi: f64, h: f64) -> (Vector3<f64>, Vector3<f64>) {
    let mut d = nalgebra::SVector::<f64, 12>::zeros();
    d.fixed_rows_mut::<6>(0).copy_from_slice(a);
    d.fixed_rows_mut::<6>(6).copy_from_slice(b);
    let y = shape_matrix(xi, h) * d;
    (
        Vector3::new(y[0], y[1], y[2]),
        Vector3::new(y[3], y[4], y[5]),
    )
}

/// The beam as a flexible body: FE modes, particles at the Gauss points of
/// every element, nodes `n0` (root, clamped) … `n<N>`, also named `root`
/// and `tip`.
pub fn beam_body(spec: &BeamSpec) -> Result<(FlexBody, BeamFe, BeamModes), String> {
    let fe = beam_fe(spec)?;
    let modes = family_modes(&fe, spec.n_modes, spec.families)?;
    let nm = spec.n_modes;
    let x = spec.axis.normalize();
    let y = spec.y_axis.normalize();
    let z = x.cross(&y);
    let shapes = BeamShapes {
        modes: &modes,
        rot: Matrix3::from_columns(&[x, y, z]),
        h: fe.element_length,
        nm,
    };
    let mut g_node = vec![DMatrix::zeros(nm, nm)];
    for e in 0..spec.n_elements {
        let next = &g_node[e] + shapes.foreshortening(e, 1.0);
        g_node.push(next);
    }
    let mut particles = shapes.particles(spec, &x, &g_node);
    particles.extend(shapes.point_masses(spec, &g_node));
    let nodes = shapes.nodes(&fe, &g_node);
    let stiffness = DMatrix::from_diagonal(&nalgebra::DVector::from_iterator(
        nm,
        modes.omega.iter().map(|w| w * w),
    ));
    let mut body = FlexBody::new(nm, particles, nodes, stiffness, modes.omega.clone(), None);
    body.geometric_stiffening = true;
    body.fs_axis = x;
    Ok((body, fe, modes))
}

/// The clamped modes of a beam in the body frame, interpolated along its
/// elements (docs/beam.md; docs/derivation.md §10).
struct BeamShapes<'a> {
    modes: &'a BeamModes,
    /// Beam axes (columns `x`, `y`, `z`) in the body frame.
    rot: Matrix3<f64>,
    /// Element length.
    h: f64,
    nm: usize,
}

impl BeamShapes<'_> {
    /// Local DOFs of node k for mode m (node 0 clamped).
    fn local(&self, k: usize, m: usize) -> [f64; 6] {
        if k == 0 {
            return [0.0; 6];
        }
        let s = &self.modes.shapes;
        let rot = self.rot;
        let r0 = 6 * (k - 1);
        let t = rot.transpose() * Vector3::new(s[(r0, m)], s[(r0 + 1, m)], s[(r0 + 2, m)]);
        let r = rot.transpose() * Vector3::new(s[(r0 + 3, m)], s[(r0 + 4, m)], s[(r0 + 5, m)]);
        [t.x, t.y, t.z, r.x, r.y, r.z]
    }

    /// Hermite slopes of every mode at `xi` along element `e`.
    fn slopes(&self, e: usize, xi: f64) -> Vec<Vector3<f64>> {
        (0..self.nm)
            .map(|m| interpolate(&self.local(e, m), &self.local(e + 1, m), xi, self.h).1)
            .collect()
    }

    /// Foreshortening, eq. (10.9): G(x)_mn = ∫ (v_m' v_n' + w_m' w_n') dξ over
    /// element `e` from its start to `xi1` (a fraction of it), with the
    /// Hermite slopes (θz = v', θy = −w'), by 3-point Gauss (exact: the
    /// integrand is of degree 4).
    fn foreshortening(&self, e: usize, xi1: f64) -> DMatrix<f64> {
        let (nm, h) = (self.nm, self.h);
        let mut g = DMatrix::zeros(nm, nm);
        let r = (0.6f64).sqrt();
        for (x, w) in [
            (0.5 - 0.5 * r, 5.0 / 18.0),
            (0.5, 8.0 / 18.0),
            (0.5 + 0.5 * r, 5.0 / 18.0),
        ] {
            let sl = self.slopes(e, x * xi1);
            for m in 0..nm {
                for n in 0..nm {
                    g[(m, n)] += w * xi1 * h * (sl[m].y * sl[n].y + sl[m].z * sl[n].z);
                }
            }
        }
        g
    }

    /// Particles at the 4 Gauss points of every element, carrying the
    /// beam's mass and polar inertia (`x` the beam axis, `g_node` the
    /// foreshortening at the nodes).
    fn particles(
        &self,
        spec: &BeamSpec,
        x: &Vector3<f64>,
        g_node: &[DMatrix<f64>],
    ) -> Vec<Particle> {
        let (nm, h, rot) = (self.nm, self.h, self.rot);
        let mut particles = Vec::new();
        for e in 0..spec.n_elements {
            for &(xi, w) in &GAUSS4 {
                let mut phi = Vec::with_capacity(nm);
                let mut psi = Vec::with_capacity(nm);
                for m in 0..nm {
                    let (d, r) = interpolate(&self.local(e, m), &self.local(e + 1, m), xi, h);
                    phi.push(rot * d);
                    psi.push(rot * r);
                }
                particles.push(Particle {
                    r_PB_B: spec.origin + x * ((e as f64 + xi) * h),
                    mass: spec.mass_per_length * h * w,
                    I_B: x * x.transpose() * (spec.polar_inertia_per_length * h * w),
                    phi,
                    psi,
                    fs: Some(SecondOrder::Axis(&g_node[e] + self.foreshortening(e, xi))),
                });
            }
        }
        particles
    }

    /// The beam's point masses as particles (eq. (B.17)): at their position,
    /// with their rotary inertia rotated to body axes and the interpolated
    /// shapes, so that their modal mass is the FE model's.
    fn point_masses(&self, spec: &BeamSpec, g_node: &[DMatrix<f64>]) -> Vec<Particle> {
        let (nm, h, rot) = (self.nm, self.h, self.rot);
        spec.point_masses
            .iter()
            .map(|pm| {
                let (e, xi) = element_at(spec, pm.position);
                let (phi, psi) = (0..nm)
                    .map(|m| {
                        let (d, r) = interpolate(&self.local(e, m), &self.local(e + 1, m), xi, h);
                        (rot * d, rot * r)
                    })
                    .unzip();
                Particle {
                    r_PB_B: spec.origin + rot.column(0) * ((e as f64 + xi) * h),
                    mass: pm.mass,
                    I_B: rot * Matrix3::from_diagonal(&pm.inertia) * rot.transpose(),
                    phi,
                    psi,
                    fs: Some(SecondOrder::Axis(&g_node[e] + self.foreshortening(e, xi))),
                }
            })
            .collect()
    }

    /// The FE nodes `n0` … `n<N>`, then copies named `root` and `tip`.
    fn nodes(&self, fe: &BeamFe, g_node: &[DMatrix<f64>]) -> Vec<FlexNode> {
        let (nm, rot) = (self.nm, self.rot);
        let n_nodes = g_node.len();
        let mut nodes = Vec::with_capacity(n_nodes + 2);
        for k in 0..n_nodes {
            let mut phi = Vec::with_capacity(nm);
            let mut psi = Vec::with_capacity(nm);
            for m in 0..nm {
                let l = self.local(k, m);
                phi.push(rot * Vector3::new(l[0], l[1], l[2]));
                psi.push(rot * Vector3::new(l[3], l[4], l[5]));
            }
            nodes.push(FlexNode {
                name: format!("n{k}"),
                r_NB_B: fe.nodes[k],
                phi,
                psi,
                fs: Some(SecondOrder::Axis(g_node[k].clone())),
            });
        }
        let mut root = nodes[0].clone();
        root.name = "root".into();
        let mut tip = nodes[n_nodes - 1].clone();
        tip.name = "tip".into();
        nodes.push(root);
        nodes.push(tip);
        nodes
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec() -> BeamSpec {
        BeamSpec {
            length: 10.0,
            ei_y: 2.0e4,
            ei_z: 3.0e4,
            ea: 1.0e7,
            gj: 1.0e4,
            mass_per_length: 2.0,
            polar_inertia_per_length: 0.01,
            n_elements: 8,
            n_modes: 6,
            origin: Vector3::new(0.2, 0.5, 0.0),
            axis: Vector3::new(0.0, 0.6, 0.8),
            y_axis: Vector3::new(1.0, 0.0, 0.0),
            point_masses: Vec::new(),
            mounted_masses: Vec::new(),
            families: Default::default(),
        }
    }

    /// The Gauss-point particles reproduce the consistent mass matrix: the
    /// modal mass of the mass-normalised FE modes is the identity, and the
    /// total mass is ρA L, both to round-off (1e-12).
    #[test]
    fn gauss_particles_reproduce_the_consistent_mass() {
        let (b, _, _) = beam_body(&spec()).unwrap();
        let eye = DMatrix::<f64>::identity(6, 6);
        assert!((&b.modal_mass - eye).amax() < 1e-12, "{}", b.modal_mass);
        assert!((b.total_mass() - 20.0).abs() < 1e-12);
    }

    /// The nodes' shapes equal the FE DOFs; the tip is the last node and
    /// the root's shapes vanish.
    #[test]
    fn nodes_carry_the_fe_shapes() {
        let (b, fe, modes) = beam_body(&spec()).unwrap();
        let tip = &b.nodes[b.node_index("tip").unwrap()];
        let r0 = 6 * (fe.nodes.len() - 2);
        for m in 0..6 {
            let t = Vector3::new(
                modes.shapes[(r0, m)],
                modes.shapes[(r0 + 1, m)],
                modes.shapes[(r0 + 2, m)],
            );
            assert!((tip.phi[m] - t).norm() < 1e-14);
            assert_eq!(b.nodes[0].phi[m], Vector3::zeros());
        }
        assert!((tip.r_NB_B - (spec().origin + spec().axis * 10.0)).norm() < 1e-12);
    }
}
