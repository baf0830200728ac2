//! Point loads in the recursion (docs/recursive.md §10): a force and
//! torque at a point of a rigid body or a node of a flexible body become a
//! spatial force at the body origin and, on a flexible body, modal forces
//! through the node's shape columns, eq. (R27); their power and the origin
//! loads' is `Ẇ_ext`, eq. (R28).

use super::flex::node_motion;
use super::spatial::{ang, join};
use super::workspace::Workspace;
use crate::model::{LoadFrame, LoadPoint, LoadSite, Model};
use crate::system::Inputs;
use nalgebra::{Matrix3, Vector3, Vector6};

/// Spatial velocity `[ω; v_B]` of body `j` in its frame, its parent's
/// done (eq. (R26)).
fn body_velocity(model: &Model, ws: &Workspace, j: usize, x: &[f64]) -> Vector6<f64> {
    let v_c = match model.bodies[j].parent {
        Some(p) => ws.bodies[p].vel,
        None => Vector6::zeros(),
    };
    super::observe::spatial_velocity(model, ws, j, x, &v_c)
}

/// The load's force and torque in body components: `R F` for a
/// body-fixed load (`R` the node's elastic rotation, `1` at a rigid
/// point), `C_N_Bᵀ F` for an inertial one.
fn in_body(
    load: &LoadPoint,
    r: &Matrix3<f64>,
    c_n_b: &Matrix3<f64>,
    inputs: &Inputs,
) -> (Vector3<f64>, Vector3<f64>) {
    let (f, t) = (inputs.load_f[load.index], inputs.load_t[load.index]);
    match load.frame {
        LoadFrame::Body => (r * f, r * t),
        LoadFrame::Inertial => (c_n_b.transpose() * f, c_n_b.transpose() * t),
    }
}

/// Body `j`'s external loads under `inputs`: stores its spatial velocity,
/// subtracts the point loads' spatial force `[ρ × F + T; F]` from its bias
/// `p` and adds their modal forces `ρ_,m·F + N_ω,m·T` to `Q_η` (eq.
/// (R27)), and adds the power of its point and origin loads to
/// `ws.ext_power` (eq. (R28)). Call after the body's own bias forces.
pub(super) fn add_point_loads(
    model: &Model,
    ws: &mut Workspace,
    j: usize,
    x: &[f64],
    inputs: &Inputs,
) {
    let vel = body_velocity(model, ws, j, x);
    ws.bodies[j].vel = vel;
    let body = &model.bodies[j];
    let (w, v) = (ang(&vel), Vector3::new(vel[3], vel[4], vel[5]));
    let mut power = 0.0;
    if body.external_load {
        power += inputs.f_ext[j].dot(&v) + inputs.t_ext[j].dot(&w);
    }
    let c_n_b = ws.bodies[j].C_N_B;
    let mut wrench = Vector6::zeros();
    for load in &body.loads {
        match load.site {
            LoadSite::Point(p) => {
                let (f, t) = in_body(load, &Matrix3::identity(), &c_n_b, inputs);
                wrench += join(&(p.cross(&f) + t), &f);
                power += f.dot(&(v + w.cross(&p))) + t.dot(&w);
            }
            LoadSite::Node(k) => {
                let (fb, fi) = (body.flex.as_ref().unwrap(), ws.bodies[j].flex.unwrap());
                let eta = &x[fb.q_offset..fb.q_offset + fb.n_modes];
                let eta_d = &x[ws.layout.nq + fb.u_offset..][..fb.n_modes];
                let fs = &mut ws.flex[fi];
                let nm = node_motion(fb, k, eta, eta_d, &w, &mut fs.shape, &mut fs.shape_w);
                let (f, t) = in_body(load, &nm.r_el, &c_n_b, inputs);
                wrench += join(&(nm.rho.cross(&f) + t), &f);
                // v_n = v_B + ω × ρ + Σ ρ_,m η̇_m, ω_n = ω + ω_el (eq. (R16)).
                let mut v_n = v + w.cross(&nm.rho);
                for m in 0..fb.n_modes {
                    fs.qe[m] += fs.shape[m].dot(&f) + fs.shape_w[m].dot(&t);
                    v_n += fs.shape[m] * eta_d[m];
                }
                power += f.dot(&v_n) + t.dot(&(w + nm.w_el));
            }
        }
    }
    ws.bodies[j].pa -= wrench;
    ws.ext_power += power;
}
