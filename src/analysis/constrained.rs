//! Prescribed hinge coordinates in the analyses (docs/derivation.md
//! eq. (7.13)): their motion is known, so `matrices`, `modes` and
//! `linearize` treat them as constrained — their rows and columns leave
//! the matrices, their states leave the state space. (Their known
//! accelerations act on the free speeds through `M_fp`, eq. (7.6): a
//! forcing, not a degree of freedom.)

use super::linearize::StateSpace;
use crate::dynamics::GlobalMatrices;
use crate::model::Model;
use crate::system::drive::prescribed_speeds;
use nalgebra::{DMatrix, DVector};

/// The speed indices that are not prescribed, ascending.
pub fn free_speeds(model: &Model) -> Vec<usize> {
    let p = prescribed_speeds(model);
    (0..model.nu).filter(|k| !p.contains(k)).collect()
}

fn rows(m: &DMatrix<f64>, keep: &[usize]) -> DMatrix<f64> {
    DMatrix::from_fn(keep.len(), m.ncols(), |i, j| m[(keep[i], j)])
}

fn square(m: &DMatrix<f64>, keep: &[usize]) -> DMatrix<f64> {
    DMatrix::from_fn(keep.len(), keep.len(), |i, j| m[(keep[i], keep[j])])
}

fn entries(v: &DVector<f64>, keep: &[usize]) -> DVector<f64> {
    DVector::from_fn(keep.len(), |i, _| v[keep[i]])
}

/// `gm` and the speed `labels` with the prescribed speeds' rows and
/// columns removed (unchanged without prescribed drives).
pub fn constrain_matrices(
    model: &Model,
    gm: GlobalMatrices,
    labels: Vec<String>,
) -> (GlobalMatrices, Vec<String>) {
    let keep = free_speeds(model);
    if keep.len() == model.nu {
        return (gm, labels);
    }
    let labels = keep.iter().map(|&k| labels[k].clone()).collect();
    let (m, g, d, k) = (
        square(&gm.m, &keep),
        square(&gm.g, &keep),
        square(&gm.d, &keep),
        square(&gm.k, &keep),
    );
    let (b1, b2, b3) = (
        rows(&gm.b1, &keep),
        rows(&gm.b2, &keep),
        rows(&gm.b3, &keep),
    );
    let (q_nl, q_ext) = (entries(&gm.q_nl, &keep), entries(&gm.q_ext, &keep));
    let (deflection, u_dot) = (entries(&gm.deflection, &keep), entries(&gm.u_dot, &keep));
    let gm = GlobalMatrices {
        m,
        g,
        d,
        k,
        b1,
        b2,
        b3,
        q_nl,
        q_ext,
        deflection,
        u_dot,
        ..gm
    };
    (gm, labels)
}

/// `ss` without the tangent states of the prescribed coordinates
/// (`<b>.joint.q[k]`, `<b>.joint.u[k]`): rows and columns of `A`, rows of
/// `B` and `E`, columns of `C` (unchanged without prescribed drives).
pub fn constrain_state_space(model: &Model, ss: StateSpace) -> StateSpace {
    let mut removed = Vec::new();
    for b in &model.bodies {
        for (k, d) in b.joint.drives.iter().enumerate() {
            if d.is_prescribed() {
                removed.push(format!("{}.joint.q[{}]", b.name, k + 1));
                removed.push(format!("{}.joint.u[{}]", b.name, k + 1));
            }
        }
    }
    if removed.is_empty() {
        return ss;
    }
    let keep: Vec<usize> = (0..ss.state_labels.len())
        .filter(|&i| !removed.contains(&ss.state_labels[i]))
        .collect();
    let cols = |m: &DMatrix<f64>| DMatrix::from_fn(m.nrows(), keep.len(), |i, j| m[(i, keep[j])]);
    StateSpace {
        state_labels: keep.iter().map(|&i| ss.state_labels[i].clone()).collect(),
        a: square(&ss.a, &keep),
        b: rows(&ss.b, &keep),
        c: cols(&ss.c),
        e: rows(&ss.e, &keep),
        ..ss
    }
}
