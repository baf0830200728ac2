//! Validation of the geometric stiffness per unit load of a SID or nodal
//! body (docs/model-format.md "Geometric stiffness"; docs/derivation.md
//! eq. (10.14)–(10.18)) into a [`FieldStiffening`], from gyroflex's layout
//! or SID's (eq. (10.30)–(10.34)), and its inverse for `gyroflex invariants`.

use super::error::{err, ModelError};
use super::schema::{GeometricStiffnessSpec, StiffnessLayout};
use crate::flex::body::FlexBody;
use crate::flex::sid_layout::SidStiffness;
use crate::flex::stiffening::FieldStiffening;
use nalgebra::DMatrix;

const AXES: [&str; 3] = ["x", "y", "z"];

/// The fields of the layout that `g` does not use, if any is given: with
/// `layout = "sid"` `translation` and `linear`, otherwise `Ct1`, `Cr1`, `Oe1`.
fn other_layout(g: &GeometricStiffnessSpec, layout: StiffnessLayout) -> Option<&'static str> {
    let given = |name, v: bool| v.then_some(name);
    match layout {
        StiffnessLayout::Sid => given("translation", !g.translation.is_empty())
            .or_else(|| given("linear", !g.linear.is_empty())),
        StiffnessLayout::Gyroflex => given("Ct1", !g.ct1.is_empty())
            .or_else(|| given("Cr1", !g.cr1.is_empty()))
            .or_else(|| given("Oe1", !g.oe1.is_empty())),
    }
}

/// `path` is the field, e.g. `body[1].flex.sid.geometric_stiffness`; `nm`
/// the body's number of modes. The layout's fields alone (the other
/// layout's are an error), their counts, finiteness and symmetry are
/// checked; SID's layout is converted by eq. (10.33).
pub fn field_stiffening(
    path: &str,
    g: &GeometricStiffnessSpec,
    nm: usize,
) -> Result<FieldStiffening, ModelError> {
    let layout = g.layout.unwrap_or(StiffnessLayout::Gyroflex);
    if let Some(f) = other_layout(g, layout) {
        return Err(err(
            format!("{path}.{f}"),
            match layout {
                StiffnessLayout::Sid => format!("expected Ct1, Cr1 and Oe1 alone with layout = \"sid\", found {f} too (give one layout)"),
                StiffnessLayout::Gyroflex => format!("expected translation and linear (layout = \"gyroflex\", the default), found {f} (SID's layout: set layout = \"sid\" and give Ct1, Cr1 and Oe1 alone)"),
            },
        ));
    }
    match layout {
        StiffnessLayout::Gyroflex => gyroflex_layout(path, g, nm),
        StiffnessLayout::Sid => sid_layout(path, g, nm),
    }
}

/// `count` symmetric n×n matrices at `path` (`what` says what each is for).
fn matrices<const N: usize>(
    path: &str,
    given: &[Vec<Vec<f64>>],
    what: &str,
    nm: usize,
) -> Result<[DMatrix<f64>; N], ModelError> {
    if given.len() != N {
        return Err(err(
            path,
            format!("expected {N} matrices ({what}), found {}", given.len()),
        ));
    }
    let mut out: [DMatrix<f64>; N] = std::array::from_fn(|_| DMatrix::zeros(0, 0));
    for (i, m) in given.iter().enumerate() {
        out[i] = super::sid::square(&format!("{path}[{i}]"), m, nm)?;
    }
    Ok(out)
}

/// SID's layout (eq. (10.30)): `Ct1` (3), `Cr1` (3), `Oe1` (6), converted
/// to the 12 load cases by eq. (10.33).
fn sid_layout(
    path: &str,
    g: &GeometricStiffnessSpec,
    nm: usize,
) -> Result<FieldStiffening, ModelError> {
    let sid = SidStiffness {
        ct1: matrices(&format!("{path}.Ct1"), &g.ct1, "per unit a_x, a_y, a_z", nm)?,
        cr1: matrices(&format!("{path}.Cr1"), &g.cr1, "per unit α_x, α_y, α_z", nm)?,
        oe1: matrices(
            &format!("{path}.Oe1"),
            &g.oe1,
            "per unit ω_x², ω_y², ω_z², ω_xω_y, ω_yω_z, ω_xω_z",
            nm,
        )?,
    };
    let (translation, linear) = sid.to_load_cases();
    Ok(FieldStiffening::new(translation, linear))
}

/// gyroflex's layout: counts (3 and 3×3 matrices, each n×n), finiteness
/// and symmetry.
fn gyroflex_layout(
    path: &str,
    g: &GeometricStiffnessSpec,
    nm: usize,
) -> Result<FieldStiffening, ModelError> {
    let tp = format!("{path}.translation");
    if g.translation.len() != 3 {
        return Err(err(
            &tp,
            format!(
                "expected 3 matrices (unit body-force fields along x, y, z), found {}",
                g.translation.len()
            ),
        ));
    }
    let lp = format!("{path}.linear");
    if g.linear.len() != 3 {
        return Err(err(
            &lp,
            format!(
                "expected 3 rows of 3 matrices (fields b = p_j e_i, row i = x, y, z), found {} rows",
                g.linear.len()
            ),
        ));
    }
    let matrix = |p: String, rows: &[Vec<f64>]| super::sid::square(&p, rows, nm);
    let mut translation: [DMatrix<f64>; 3] = std::array::from_fn(|_| DMatrix::zeros(0, 0));
    for (i, t) in g.translation.iter().enumerate() {
        translation[i] = matrix(format!("{tp}[{i}]"), t)?;
    }
    let mut linear: [[DMatrix<f64>; 3]; 3] =
        std::array::from_fn(|_| std::array::from_fn(|_| DMatrix::zeros(0, 0)));
    for (i, row) in g.linear.iter().enumerate() {
        if row.len() != 3 {
            return Err(err(
                format!("{lp}[{i}]"),
                format!(
                    "expected 3 matrices (fields b = p_x e_{a}, p_y e_{a}, p_z e_{a}), found {}",
                    row.len(),
                    a = AXES[i]
                ),
            ));
        }
        for (j, l) in row.iter().enumerate() {
            linear[i][j] = matrix(format!("{lp}[{i}][{j}]"), l)?;
        }
    }
    Ok(FieldStiffening::new(translation, linear))
}

fn rows(m: &DMatrix<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|i| (0..m.ncols()).map(|j| m[(i, j)]).collect())
        .collect()
}

/// The load cases of a body: a SID or nodal body's own, or a stiffened
/// beam's from its particles' foreshortening (eq. (10.18)); `None` for a
/// body without either.
fn load_cases(body: &FlexBody) -> Option<FieldStiffening> {
    match &body.field {
        Some(f) => Some(f.clone()),
        None if !body.geometric_stiffening => None,
        None => Some(FieldStiffening::of_foreshortening(
            body.n_modes,
            &body.fs_axis,
            body.particles
                .iter()
                .filter_map(|p| p.fs.as_ref().map(|g| (p.mass, p.r_PB_B, g))),
        )),
    }
}

/// The load cases of a body for its SID file, in gyroflex's layout.
pub fn geometric_stiffness_spec(body: &FlexBody) -> Option<GeometricStiffnessSpec> {
    geometric_stiffness_spec_in(body, StiffnessLayout::Gyroflex)
}

/// The load cases of a body for its SID file in `layout`: gyroflex's
/// `translation`, `linear` (no `layout` field), or SID's `Ct1`, `Cr1`,
/// `Oe1` by eq. (10.31)–(10.32) (`layout = "sid"`).
pub fn geometric_stiffness_spec_in(
    body: &FlexBody,
    layout: StiffnessLayout,
) -> Option<GeometricStiffnessSpec> {
    let field = load_cases(body)?;
    Some(match layout {
        StiffnessLayout::Gyroflex => GeometricStiffnessSpec {
            translation: field.translation.iter().map(rows).collect(),
            linear: field
                .linear
                .iter()
                .map(|r| r.iter().map(rows).collect())
                .collect(),
            ..Default::default()
        },
        StiffnessLayout::Sid => {
            let sid = SidStiffness::from_load_cases(&field.translation, &field.linear);
            GeometricStiffnessSpec {
                layout: Some(StiffnessLayout::Sid),
                ct1: sid.ct1.iter().map(rows).collect(),
                cr1: sid.cr1.iter().map(rows).collect(),
                oe1: sid.oe1.iter().map(rows).collect(),
                ..Default::default()
            }
        }
    })
}
