//! Precomputed modal invariants (SID form, docs/derivation.md §11):
//! validation of a [`SidSpec`] into a [`FlexBody`], and the inverse, the
//! SID file of a beam or nodal body (`gyroflex invariants`).

use super::error::{check_finite, err, ModelError};
use super::schema::{SidNodeSpec, SidSpec, StiffnessLayout};
use crate::flex::body::{FlexBody, FlexNode};
use crate::flex::invariants::ModalInvariants;
use crate::flex::stiffening::SecondOrder;
use nalgebra::{DMatrix, Matrix3, Vector3};

fn count(path: &str, what: &str, n: usize, found: usize) -> Result<(), ModelError> {
    if n != found {
        return Err(err(
            path,
            format!("expected {what} ({n} modes), found {found}"),
        ));
    }
    Ok(())
}

fn mat3(path: &str, m: &[[f64; 3]; 3]) -> Result<Matrix3<f64>, ModelError> {
    for r in m {
        check_finite(path, r)?;
    }
    Ok(Matrix3::from_fn(|i, j| m[i][j]))
}

/// Relative asymmetry accepted in a matrix that must be symmetric (data
/// written with ~16 significant digits is symmetric to ~1e-16; 1e-9 leaves
/// room for data exported in single precision or with fewer digits).
const SYM_TOL: f64 = 1e-9;

/// Relative size of a negative eigenvalue accepted in a matrix that must
/// be positive semi-definite (round-off of the data, as `SYM_TOL`).
const PSD_TOL: f64 = 1e-9;

fn symmetric(path: &str, m: &DMatrix<f64>) -> Result<(), ModelError> {
    let scale = m.amax();
    for i in 0..m.nrows() {
        for j in 0..i {
            if (m[(i, j)] - m[(j, i)]).abs() > SYM_TOL * scale {
                return Err(err(
                    path,
                    format!(
                        "expected a symmetric matrix, found [{i}][{j}] = {} but [{j}][{i}] = {}",
                        m[(i, j)],
                        m[(j, i)]
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// Smallest eigenvalue of the symmetric part of `m`, relative to the largest
/// magnitude.
fn min_eig_rel(m: &DMatrix<f64>) -> (f64, f64) {
    if m.nrows() == 0 {
        return (0.0, 0.0);
    }
    let s = (m + m.transpose()) * 0.5;
    let e = nalgebra::SymmetricEigen::new(s).eigenvalues;
    let (lo, hi) = (e.min(), e.abs().max());
    (lo, if hi > 0.0 { lo / hi } else { 0.0 })
}

pub(super) fn psd(path: &str, what: &str, m: &DMatrix<f64>) -> Result<(), ModelError> {
    let (lo, rel) = min_eig_rel(m);
    if rel < -PSD_TOL {
        return Err(err(
            path,
            format!("expected a positive semi-definite {what}, found the eigenvalue {lo:e}"),
        ));
    }
    Ok(())
}

fn dm3(m: &Matrix3<f64>) -> DMatrix<f64> {
    DMatrix::from_fn(3, 3, |i, j| m[(i, j)])
}

/// The nodes of a SID body.
fn nodes(path: &str, ns: &[SidNodeSpec], nm: usize) -> Result<Vec<FlexNode>, ModelError> {
    if ns.is_empty() {
        return Err(err(
            format!("{path}.nodes"),
            "expected at least one node (the inboard hinge's), found none",
        ));
    }
    let mut out = Vec::with_capacity(ns.len());
    let mut seen = std::collections::HashSet::with_capacity(ns.len());
    for (k, n) in ns.iter().enumerate() {
        let p = format!("{path}.nodes[{k}]");
        super::limits::name_length(&format!("{p}.name"), &n.name)?;
        if !seen.insert(n.name.as_str()) {
            return Err(err(
                format!("{p}.name"),
                format!("expected a unique node name, found \"{}\" twice", n.name),
            ));
        }
        check_finite(&format!("{p}.position"), &n.position)?;
        count(
            &format!("{p}.phi"),
            "one [x, y, z] per mode",
            nm,
            n.phi.len(),
        )?;
        let mut phi = Vec::with_capacity(nm);
        for v in &n.phi {
            check_finite(&format!("{p}.phi"), v)?;
            phi.push(Vector3::from(*v));
        }
        let psi = match &n.psi {
            Some(ps) => {
                count(&format!("{p}.psi"), "one [x, y, z] per mode", nm, ps.len())?;
                let mut psi = Vec::with_capacity(nm);
                for v in ps {
                    check_finite(&format!("{p}.psi"), v)?;
                    psi.push(Vector3::from(*v));
                }
                psi
            }
            None => vec![Vector3::zeros(); nm],
        };
        let fs = match (&n.foreshortening, &n.second_order) {
            (Some(_), Some(_)) => {
                return Err(err(
                    format!("{p}.second_order"),
                    "expected either foreshortening or second_order on a node, found both",
                ))
            }
            (Some(rows), None) => Some(SecondOrder::Axis(square(
                &format!("{p}.foreshortening"),
                rows,
                nm,
            )?)),
            (None, Some(g)) => Some(second_order(&format!("{p}.second_order"), g, nm)?),
            (None, None) => None,
        };
        out.push(FlexNode {
            name: n.name.clone(),
            r_NB_B: Vector3::from(n.position),
            phi,
            psi,
            fs,
        });
    }
    Ok(out)
}

/// A node's `second_order = [𝒢_x, 𝒢_y, 𝒢_z]` at `path` (eq. (10.20)):
/// three finite symmetric `nm × nm` matrices, symmetrised.
pub(super) fn second_order(
    path: &str,
    g: &[Vec<Vec<f64>>],
    nm: usize,
) -> Result<SecondOrder, ModelError> {
    if g.len() != 3 {
        return Err(err(
            path,
            format!(
                "expected 3 matrices [G_x, G_y, G_z] (one per body axis), found {}",
                g.len()
            ),
        ));
    }
    let mut out: [DMatrix<f64>; 3] = std::array::from_fn(|_| DMatrix::zeros(0, 0));
    for (i, rows) in g.iter().enumerate() {
        out[i] = square(&format!("{path}[{i}]"), rows, nm)?;
    }
    Ok(SecondOrder::General(Box::new(out)))
}

/// A node with a general second-order term (eq. (10.20)) needs the body's
/// geometric stiffness per unit load (`field`): the error at the first
/// such node's `second_order` otherwise (`nodes_path` its table).
pub(super) fn second_order_needs_field(
    nodes_path: &str,
    field_path: &str,
    body: &FlexBody,
) -> Result<(), ModelError> {
    let first = body
        .nodes
        .iter()
        .position(|n| matches!(n.fs, Some(SecondOrder::General(_))));
    match (first, &body.field) {
        (Some(k), None) => Err(err(
            format!("{nodes_path}[{k}].second_order"),
            format!(
                "expected the body's geometric stiffness per unit load ({}) for a node with a second-order term, found none",
                field_path.trim_start_matches('.')
            ),
        )),
        _ => Ok(()),
    }
}

/// Validates SID data at `path` (e.g. `body[1].flex.sid`) into a body
/// (stiffness, frequencies, modal mass; damping and initial values are the
/// caller's). The constrained-mode check needs the hinge and is separate.
pub fn sid_body(path: &str, s: &SidSpec) -> Result<FlexBody, ModelError> {
    let nm = s.shape_integral.len();
    super::limits::flex_sizes(path, "shape_integral", nm, s.nodes.len())?;
    let (inertia, rotary_inertia) = rigid_integrals(path, s)?;
    let (rotary_shape, rotary_shape_shape) = rotary_shapes(path, s, nm)?;
    let inv = ModalInvariants::new(
        s.mass,
        Vector3::from(s.first_moment),
        inertia,
        rotary_inertia,
        shape_integrals(path, s, nm)?,
        position_shapes(path, s, nm)?,
        shape_products(path, s, nm)?,
        rotary_shape,
        rotary_shape_shape,
    );
    let modal_mass = inv.modal_mass();
    check_modal_mass(&format!("{path}.shape_product_integral"), &modal_mass)?;
    moment_matrix(path, &inv)?;
    let stiffness = modal_stiffness(path, s, &modal_mass)?;
    let nodes = nodes(path, &s.nodes, nm)?;
    // ω_m = √(K_mm / M_mm), eq. (10.8) (the natural frequency for diagonal
    // K and M, the Rayleigh quotient of mode m otherwise).
    let omega = (0..nm)
        .map(|m| (stiffness[(m, m)] / modal_mass[(m, m)]).sqrt())
        .collect();
    let mut body = FlexBody::new(nm, Vec::new(), nodes, stiffness, omega, Some(inv));
    if let Some(g) = &s.geometric_stiffness {
        let gp = format!("{path}.geometric_stiffness");
        body.field = Some(super::geometric_stiffness::field_stiffening(&gp, g, nm)?);
    }
    if let Some(k) = &s.ksigma {
        super::prestress::apply(&format!("{path}.ksigma"), k, &mut body)?;
    }
    node_foreshortening(path, s, &mut body)?;
    second_order_needs_field(
        &format!("{path}.nodes"),
        &format!("{path}.geometric_stiffness"),
        &body,
    )?;
    Ok(body)
}

/// The nodes' foreshortening (eq. (10.9)): with any node's `foreshortening`,
/// a unit `foreshortening_axis` and the body's `geometric_stiffness` are
/// required; the axis alone is an error too.
fn node_foreshortening(path: &str, s: &SidSpec, body: &mut FlexBody) -> Result<(), ModelError> {
    let any = body
        .nodes
        .iter()
        .any(|n| matches!(n.fs, Some(SecondOrder::Axis(_))));
    let ap = format!("{path}.foreshortening_axis");
    match (&s.foreshortening_axis, any) {
        (None, false) => Ok(()),
        (Some(_), false) => Err(err(
            ap,
            "expected nodes with a foreshortening matrix for a foreshortening_axis, found none",
        )),
        (None, true) => Err(err(
            ap,
            "expected the axis [x, y, z] along which the nodes with a foreshortening matrix shorten, found none",
        )),
        (Some(a), true) => {
            check_finite(&ap, a)?;
            let x = Vector3::from(*a);
            if (x.norm() - 1.0).abs() > 1e-9 {
                return Err(err(
                    ap,
                    format!("expected a unit vector, found |axis| = {}", x.norm()),
                ));
            }
            if body.field.is_none() {
                return Err(err(
                    format!("{path}.geometric_stiffness"),
                    "expected the geometric stiffness per unit load of a body whose nodes foreshorten, found none",
                ));
            }
            body.fs_axis = x;
            Ok(())
        }
    }
}

/// The rigid-body integrals (eq. (11.1)): mass `> 0`, finite first moment,
/// and the symmetric positive semi-definite inertia `J_0` about the body
/// origin and rotary inertia `Σ I_k` (zero when absent).
fn rigid_integrals(path: &str, s: &SidSpec) -> Result<(Matrix3<f64>, Matrix3<f64>), ModelError> {
    if !(s.mass.is_finite() && s.mass > 0.0) {
        return Err(err(
            format!("{path}.mass"),
            format!("expected a finite mass > 0 [kg], found {}", s.mass),
        ));
    }
    check_finite(&format!("{path}.first_moment"), &s.first_moment)?;
    let inertia = symmetric_psd3(&format!("{path}.inertia"), "inertia tensor", &s.inertia)?;
    let rotary_inertia = match &s.rotary_inertia {
        Some(r) => symmetric_psd3(&format!("{path}.rotary_inertia"), "rotary inertia", r)?,
        None => Matrix3::zeros(),
    };
    Ok((inertia, rotary_inertia))
}

/// A finite, symmetric, positive semi-definite 3×3 matrix (`what` names it
/// in messages), symmetrized.
fn symmetric_psd3(path: &str, what: &str, m: &[[f64; 3]; 3]) -> Result<Matrix3<f64>, ModelError> {
    let m = mat3(path, m)?;
    symmetric(path, &dm3(&m))?;
    psd(path, what, &dm3(&m))?;
    Ok((m + m.transpose()) * 0.5)
}

/// Per mode `A_m = Σ m Φ_m` (eq. (11.2)).
fn shape_integrals(path: &str, s: &SidSpec, nm: usize) -> Result<Vec<Vector3<f64>>, ModelError> {
    let mut shape = Vec::with_capacity(nm);
    for v in &s.shape_integral {
        check_finite(&format!("{path}.shape_integral"), v)?;
        shape.push(Vector3::from(*v));
    }
    Ok(shape)
}

/// Per mode `P_m = Σ m p Φ_mᵀ` (eq. (11.2)).
fn position_shapes(path: &str, s: &SidSpec, nm: usize) -> Result<Vec<Matrix3<f64>>, ModelError> {
    let pp = format!("{path}.position_shape_integral");
    count(
        &pp,
        "one 3×3 matrix per mode",
        nm,
        s.position_shape_integral.len(),
    )?;
    s.position_shape_integral
        .iter()
        .map(|m| mat3(&pp, m))
        .collect()
}

/// Per pair `Q_mn = Σ m Φ_m Φ_nᵀ` (eq. (11.2)), index `m * nm + n`:
/// `Q_nm = Q_mnᵀ`, and the Gram matrix `Σ m [Φ_1; …; Φ_n][…]ᵀ` is PSD.
fn shape_products(path: &str, s: &SidSpec, nm: usize) -> Result<Vec<Matrix3<f64>>, ModelError> {
    let qp = format!("{path}.shape_product_integral");
    count(
        &qp,
        "one row of 3×3 matrices per mode",
        nm,
        s.shape_product_integral.len(),
    )?;
    let mut shape_shape = Vec::with_capacity(nm * nm);
    for (m, row) in s.shape_product_integral.iter().enumerate() {
        count(
            &format!("{qp}[{m}]"),
            "one 3×3 matrix per mode",
            nm,
            row.len(),
        )?;
        for q in row {
            shape_shape.push(mat3(&format!("{qp}[{m}]"), q)?);
        }
    }
    let mut gram = DMatrix::zeros(3 * nm, 3 * nm);
    for m in 0..nm {
        for n in 0..nm {
            let q = &shape_shape[m * nm + n];
            gram.view_mut((3 * m, 3 * n), (3, 3)).copy_from(q);
        }
    }
    let scale = gram.amax();
    for m in 0..nm {
        for n in 0..=m {
            let d = (shape_shape[n * nm + m] - shape_shape[m * nm + n].transpose()).amax();
            if d > SYM_TOL * scale {
                return Err(err(
                    &qp,
                    format!("expected [{n}][{m}] to be the transpose of [{m}][{n}] (∫ Φ_m Φ_nᵀ dm), found a difference of {d:e}"),
                ));
            }
        }
    }
    psd(
        &qp,
        "matrix of shape products (∫ Φ Φᵀ dm over all modes)",
        &gram,
    )?;
    Ok(shape_shape)
}

/// Per mode `Σ I Ψ_m` and the PSD matrix `Σ Ψᵀ I Ψ` (eq. (11.2)); zero
/// when absent.
fn rotary_shapes(
    path: &str,
    s: &SidSpec,
    nm: usize,
) -> Result<(Vec<Vector3<f64>>, DMatrix<f64>), ModelError> {
    let rsp = format!("{path}.rotary_shape_integral");
    let rotary_shape = match &s.rotary_shape_integral {
        Some(v) => {
            count(&rsp, "one [x, y, z] per mode", nm, v.len())?;
            v.iter()
                .map(|x| check_finite(&rsp, x).map(|_| Vector3::from(*x)))
                .collect::<Result<Vec<_>, _>>()?
        }
        None => vec![Vector3::zeros(); nm],
    };
    let rpp = format!("{path}.rotary_shape_product_integral");
    let rotary_shape_shape = match &s.rotary_shape_product_integral {
        Some(rows) => square(&rpp, rows, nm)?,
        None => DMatrix::zeros(nm, nm),
    };
    psd(&rpp, "matrix (Σ Ψᵀ I Ψ)", &rotary_shape_shape)?;
    Ok((rotary_shape, rotary_shape_shape))
}

/// The modal mass (eq. (11.5)) is positive definite: every mode moves some
/// mass and no mode is a combination of the others. `qp` is the path of
/// the shape products.
fn check_modal_mass(qp: &str, modal_mass: &DMatrix<f64>) -> Result<(), ModelError> {
    for m in 0..modal_mass.nrows() {
        if modal_mass[(m, m)].is_nan() || modal_mass[(m, m)] <= 0.0 {
            return Err(err(
                format!("{qp}[{m}][{m}]"),
                format!(
                    "expected a mode that moves some mass (modal mass > 0), found modal mass {}",
                    modal_mass[(m, m)]
                ),
            ));
        }
    }
    let (lo, rel) = min_eig_rel(modal_mass);
    if rel <= PSD_TOL {
        return Err(err(
            qp,
            format!("expected a positive definite modal mass (tr ∫ Φ_m Φ_nᵀ dm + Σ Ψᵀ I Ψ), found the eigenvalue {lo:e} (linearly dependent modes)"),
        ));
    }
    Ok(())
}

/// The modal stiffness: given as a PSD matrix, or from frequencies as the
/// diagonal `K_mm = (2π f)² M_mm` (eq. (10.8)); exactly one of the two.
fn modal_stiffness(
    path: &str,
    s: &SidSpec,
    modal_mass: &DMatrix<f64>,
) -> Result<DMatrix<f64>, ModelError> {
    let nm = modal_mass.nrows();
    match (&s.modal_stiffness, &s.frequencies) {
        (Some(k), None) => {
            let kp = format!("{path}.modal_stiffness");
            let k = square(&kp, k, nm)?;
            psd(&kp, "modal stiffness", &k)?;
            Ok(k)
        }
        (None, Some(f)) => {
            let fp = format!("{path}.frequencies");
            count(&fp, "one frequency [Hz] per mode", nm, f.len())?;
            if let Some(x) = f.iter().find(|x| !(x.is_finite() && **x >= 0.0)) {
                return Err(err(
                    &fp,
                    format!("expected finite frequencies >= 0 [Hz], found {x}"),
                ));
            }
            Ok(DMatrix::from_fn(nm, nm, |m, n| {
                if m == n {
                    // K_mm = (2π f)² M_mm, eq. (10.8).
                    (2.0 * std::f64::consts::PI * f[m]).powi(2) * modal_mass[(m, m)]
                } else {
                    0.0
                }
            }))
        }
        (Some(_), Some(_)) => Err(err(
            path,
            "expected either modal_stiffness or frequencies, found both",
        )),
        (None, None) => Err(err(
            path,
            "expected modal_stiffness or frequencies [Hz], found neither",
        )),
    }
}

/// An n×n symmetric matrix given as rows (finite, symmetric to `SYM_TOL`),
/// symmetrized.
pub(super) fn square(path: &str, rows: &[Vec<f64>], n: usize) -> Result<DMatrix<f64>, ModelError> {
    count(path, "one row per mode", n, rows.len())?;
    for (i, r) in rows.iter().enumerate() {
        count(&format!("{path}[{i}]"), "one value per mode", n, r.len())?;
        check_finite(&format!("{path}[{i}]"), r)?;
    }
    let m = DMatrix::from_fn(n, n, |i, j| rows[i][j]);
    symmetric(path, &m)?;
    Ok((&m + m.transpose()) * 0.5)
}

/// The moment matrix `Z = Σ m [1; p; Φ_1 … Φ_n][…]ᵀ` of a mass
/// distribution is positive semi-definite (eq. (11.8)); invariants that are
/// each plausible but belong to no mass distribution fail here.
fn moment_matrix(path: &str, inv: &ModalInvariants) -> Result<(), ModelError> {
    let nm = inv.n_modes();
    // Rotary part: Σ_k Lᵀ I_k L with L = [1 | Ψ_1 … Ψ_n] is PSD too.
    let mut r = DMatrix::zeros(3 + nm, 3 + nm);
    r.view_mut((0, 0), (3, 3)).copy_from(&inv.rotary_inertia);
    for m in 0..nm {
        for i in 0..3 {
            r[(i, 3 + m)] = inv.rotary_shape[m][i];
            r[(3 + m, i)] = inv.rotary_shape[m][i];
        }
        for n in 0..nm {
            r[(3 + m, 3 + n)] = inv.rotary_shape_shape[(m, n)];
        }
    }
    let (lo, rel) = min_eig_rel(&r);
    if rel < -PSD_TOL {
        return Err(err(
            path,
            format!("expected rotary invariants of rotary inertias (the matrix [Σ I, Σ IΨ; Σ ΨᵀI, Σ ΨᵀIΨ] positive semi-definite: rotary_inertia, rotary_shape_integral and rotary_shape_product_integral together), found the eigenvalue {lo:e}"),
        ));
    }
    let d = 4 + 3 * nm;
    let mut z = DMatrix::zeros(d, d);
    z[(0, 0)] = inv.mass;
    // Σ m p pᵀ = ½ tr(J_t) 1 − J_t of the translational inertia
    // J_t = J_0 − Σ I_k.
    let jt = inv.inertia - inv.rotary_inertia;
    let p0 = Matrix3::identity() * (0.5 * jt.trace()) - jt;
    z.view_mut((1, 1), (3, 3)).copy_from(&p0);
    for i in 0..3 {
        z[(0, 1 + i)] = inv.first_moment[i];
        z[(1 + i, 0)] = inv.first_moment[i];
    }
    for m in 0..nm {
        let o = 4 + 3 * m;
        for i in 0..3 {
            z[(0, o + i)] = inv.shape[m][i];
            z[(o + i, 0)] = inv.shape[m][i];
        }
        z.view_mut((1, o), (3, 3)).copy_from(&inv.position_shape[m]);
        z.view_mut((o, 1), (3, 3))
            .copy_from(&inv.position_shape[m].transpose());
        for n in 0..nm {
            let on = 4 + 3 * n;
            z.view_mut((o, on), (3, 3))
                .copy_from(&inv.shape_shape[m * nm + n]);
        }
    }
    // Scale-free: S^{-1/2} Z S^{-1/2} with one scale per block (mass,
    // position, each mode), so that units do not matter.
    let p_scale = p0.trace().max(0.0);
    let mut scale = vec![inv.mass, p_scale, p_scale, p_scale];
    for m in 0..nm {
        let t = inv.shape_shape[m * nm + m].trace().max(0.0);
        scale.extend([t, t, t]);
    }
    for x in scale.iter_mut() {
        *x = if *x > 0.0 { 1.0 / x.sqrt() } else { 1.0 };
    }
    for i in 0..d {
        for j in 0..d {
            z[(i, j)] *= scale[i] * scale[j];
        }
    }
    let (lo, _) = min_eig_rel(&z);
    if lo < -PSD_TOL {
        return Err(err(
            path,
            format!("expected invariants of a mass distribution (moment matrix Σ m [1; p; Φ][1; p; Φ]ᵀ positive semi-definite), found the normalised eigenvalue {lo:e}"),
        ));
    }
    Ok(())
}

fn rows3(m: &Matrix3<f64>) -> [[f64; 3]; 3] {
    [
        [m[(0, 0)], m[(0, 1)], m[(0, 2)]],
        [m[(1, 0)], m[(1, 1)], m[(1, 2)]],
        [m[(2, 0)], m[(2, 1)], m[(2, 2)]],
    ]
}

fn arr3(v: &Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

/// The SID data of a body: its invariants (from its particles, eq. (11.1)
/// –(11.2), without foreshortening), modal stiffness, nodes and, when it
/// is stiffened, its geometric stiffness per unit load (eq. (10.18)), in
/// gyroflex's layout; its pre-stress when it has one.
pub fn sid_spec(body: &FlexBody) -> SidSpec {
    sid_spec_in(body, StiffnessLayout::Gyroflex)
}

/// [`sid_spec`] with the geometric stiffness in `layout` (eq. (10.31)–
/// (10.32) for SID's).
pub fn sid_spec_in(body: &FlexBody, layout: StiffnessLayout) -> SidSpec {
    let inv = ModalInvariants::from_particles(body);
    let (ksigma, stiffness) = super::prestress::prestress_spec(body);
    let nm = body.n_modes;
    let nonzero_rot =
        inv.rotary_shape.iter().any(|v| v.amax() > 0.0) || inv.rotary_shape_shape.amax() > 0.0;
    SidSpec {
        mass: inv.mass,
        first_moment: arr3(&inv.first_moment),
        inertia: rows3(&inv.inertia),
        rotary_inertia: (inv.rotary_inertia.amax() > 0.0).then(|| rows3(&inv.rotary_inertia)),
        shape_integral: inv.shape.iter().map(arr3).collect(),
        position_shape_integral: inv.position_shape.iter().map(rows3).collect(),
        shape_product_integral: (0..nm)
            .map(|m| {
                (0..nm)
                    .map(|n| rows3(&inv.shape_shape[m * nm + n]))
                    .collect()
            })
            .collect(),
        rotary_shape_integral: nonzero_rot.then(|| inv.rotary_shape.iter().map(arr3).collect()),
        rotary_shape_product_integral: nonzero_rot.then(|| {
            (0..nm)
                .map(|m| (0..nm).map(|n| inv.rotary_shape_shape[(m, n)]).collect())
                .collect()
        }),
        modal_stiffness: Some(
            (0..nm)
                .map(|m| (0..nm).map(|n| stiffness[(m, n)]).collect())
                .collect(),
        ),
        frequencies: None,
        geometric_stiffness: super::geometric_stiffness::geometric_stiffness_spec_in(body, layout),
        ksigma,
        foreshortening_axis: body
            .nodes
            .iter()
            .find_map(|n| node_fs(body, n))
            .map(|_| arr3(&body.fs_axis)),
        nodes: body
            .nodes
            .iter()
            .map(|n| SidNodeSpec {
                name: n.name.clone(),
                position: arr3(&n.r_NB_B),
                phi: n.phi.iter().map(arr3).collect(),
                psi: n
                    .psi
                    .iter()
                    .any(|v| v.amax() > 0.0)
                    .then(|| n.psi.iter().map(arr3).collect()),
                foreshortening: node_fs(body, n),
                second_order: node_second_order(body, n),
            })
            .collect(),
    }
}

/// A stiffened beam's node foreshortening matrix as rows (eq. (10.9)), for
/// its SID file; `None` for other bodies.
fn node_fs(body: &FlexBody, n: &FlexNode) -> Option<Vec<Vec<f64>>> {
    match n.fs.as_ref().filter(|_| body.geometric_stiffening)? {
        SecondOrder::Axis(g) => Some(rows_of(g)),
        SecondOrder::General(_) => None,
    }
}

/// A SID or nodal body's node `second_order` (eq. (10.20)) as rows, for
/// its SID file; `None` for other nodes.
fn node_second_order(body: &FlexBody, n: &FlexNode) -> Option<Vec<Vec<Vec<f64>>>> {
    match n.fs.as_ref().filter(|_| body.geometric_stiffening)? {
        SecondOrder::Axis(_) => None,
        SecondOrder::General(g) => Some(g.iter().map(rows_of).collect()),
    }
}

fn rows_of(g: &DMatrix<f64>) -> Vec<Vec<f64>> {
    (0..g.nrows())
        .map(|i| (0..g.ncols()).map(|j| g[(i, j)]).collect())
        .collect()
}
