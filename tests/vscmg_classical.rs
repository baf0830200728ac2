//! Contract §7.4: a rigid hub with four VSCMGs reproduces the classical
//! VSCMG equations (Schaub & Junkins, *Analytical Mechanics of Space
//! Systems*, ch. 4), implemented here independently in the hub frame with
//! its own integrator, over 20 s in torque mode.

mod common;
use common::*;
use gyroflex::math::rotation::{quat_derivative, quat_normalize};
use gyroflex::simulation::Simulation;
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

struct Cmg {
    g: Vector3<f64>,
    s0: Vector3<f64>,
    t0: Vector3<f64>,
    js: f64,
    jt: f64,
    jg: f64,
    iws: f64,
}

/// The classical system: hub inertia about the system centre of mass (with
/// the devices' point masses), devices' axes and inertias.
struct Classical {
    i_hub: Matrix3<f64>,
    cmg: Vec<Cmg>,
}

/// State: [q (4) | ω_B (3) | γ (n) | γ̇ (n) | Ω (n)].
impl Classical {
    fn rates(&self, x: &[f64], ug: &[f64], us: &[f64], dx: &mut [f64]) {
        let n = self.cmg.len();
        let w = Vector3::new(x[4], x[5], x[6]);
        let (gam, gd, om) = (&x[7..7 + n], &x[7 + n..7 + 2 * n], &x[7 + 2 * n..7 + 3 * n]);
        let dim = 3 + 2 * n;
        let mut a = DMatrix::zeros(dim, dim);
        let mut b = DVector::zeros(dim);
        // Total angular momentum H = I_hub ω + Σ (J ω + J_g γ̇ ĝ + I_Ws Ω ŝ).
        let mut itot = self.i_hub;
        let mut h = self.i_hub * w;
        let mut rhs = Vector3::zeros();
        for (i, c) in self.cmg.iter().enumerate() {
            let (sg, cg) = gam[i].sin_cos();
            let s = c.s0 * cg + c.t0 * sg;
            let t = c.t0 * cg - c.s0 * sg;
            let j =
                s * s.transpose() * c.js + t * t.transpose() * c.jt + c.g * c.g.transpose() * c.jg;
            itot += j;
            h += j * w + c.g * (c.jg * gd[i]) + s * (c.iws * om[i]);
            // Ḣ_B terms without ω̇, γ̈, Ω̇: J̇ ω + I_Ws Ω γ̇ t̂, with
            // J̇ = (J_s − J_t) γ̇ (t̂ ŝᵀ + ŝ t̂ᵀ).
            let jdot = (t * s.transpose() + s * t.transpose()) * ((c.js - c.jt) * gd[i]);
            rhs -= jdot * w + t * (c.iws * om[i] * gd[i]);
            for r in 0..3 {
                a[(r, 3 + i)] = c.jg * c.g[r];
                a[(r, 3 + n + i)] = c.iws * s[r];
                a[(3 + i, r)] = c.jg * c.g[r];
                a[(3 + n + i, r)] = c.iws * s[r];
            }
            let (ws, wt) = (s.dot(&w), t.dot(&w));
            // Gimbal: J_g (γ̈ + ĝᵀω̇) = u_g + (J_s − J_t) ω_s ω_t + I_Ws Ω ω_t.
            a[(3 + i, 3 + i)] = c.jg;
            b[3 + i] = ug[i] + (c.js - c.jt) * ws * wt + c.iws * om[i] * wt;
            // Wheel: I_Ws (Ω̇ + ŝᵀω̇ + γ̇ ω_t) = u_s.
            a[(3 + n + i, 3 + n + i)] = c.iws;
            b[3 + n + i] = us[i] - c.iws * gd[i] * wt;
        }
        rhs -= w.cross(&h);
        for r in 0..3 {
            for k in 0..3 {
                a[(r, k)] = itot[(r, k)];
            }
            b[r] = rhs[r];
        }
        let acc = a.lu().solve(&b).unwrap();
        let qd = quat_derivative(&[x[0], x[1], x[2], x[3]], &w);
        dx[..4].copy_from_slice(&qd);
        for r in 0..3 {
            dx[4 + r] = acc[r];
        }
        for i in 0..n {
            dx[7 + i] = gd[i];
            dx[7 + n + i] = acc[3 + i];
            dx[7 + 2 * n + i] = acc[3 + n + i];
        }
    }

    fn rk4(&self, x: &mut [f64], ug: &[f64], us: &[f64], h: f64) {
        let m = x.len();
        let (mut k1, mut k2, mut k3, mut k4) =
            (vec![0.0; m], vec![0.0; m], vec![0.0; m], vec![0.0; m]);
        let add = |x: &[f64], k: &[f64], s: f64| -> Vec<f64> {
            x.iter().zip(k).map(|(a, b)| a + s * b).collect()
        };
        self.rates(x, ug, us, &mut k1);
        self.rates(&add(x, &k1, 0.5 * h), ug, us, &mut k2);
        self.rates(&add(x, &k2, 0.5 * h), ug, us, &mut k3);
        self.rates(&add(x, &k3, h), ug, us, &mut k4);
        for i in 0..m {
            x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        quat_normalize(&mut x[..4]);
    }
}

fn shift(m: f64, d: Vector3<f64>) -> Matrix3<f64> {
    (Matrix3::identity() * d.dot(&d) - d * d.transpose()) * m
}

/// Agreement of attitude, body rates, gimbal angles and rates and wheel
/// speeds. The engine runs DOPRI5 at 1e-12, the classical model RK4 at
/// 2.5e-4 s (local error ~h^5 |∂^5 x| ≈ 1e-16 per step here); the input
/// torques change every 0.1 s, where both integrators stop. Bound 1e-9 of
/// each quantity's scale.
#[test]
fn rigid_hub_with_four_vscmgs_reproduces_the_classical_equations() {
    let s = with_dopri(spec_named("bus_4vscmg"), 1e-12, 1e-12);
    let b = &s.bodies[0];
    let [ixy, ixz, iyz] = b.inertia_products;
    let i0 = Matrix3::new(
        b.inertia[0],
        ixy,
        ixz,
        ixy,
        b.inertia[1],
        iyz,
        ixz,
        iyz,
        b.inertia[2],
    );
    let mut mtot = b.mass;
    let mut first = Vector3::from(b.com) * b.mass;
    for d in &s.vscmgs {
        mtot += d.mass;
        first += Vector3::from(d.position) * d.mass;
    }
    let c = first / mtot;
    let mut i_hub = i0 + shift(b.mass, Vector3::from(b.com) - c);
    let mut cmg = Vec::new();
    for d in &s.vscmgs {
        i_hub += shift(d.mass, Vector3::from(d.position) - c);
        let g = Vector3::from(d.gimbal_axis);
        let s0 = Vector3::from(d.spin_axis);
        cmg.push(Cmg {
            g,
            s0,
            t0: g.cross(&s0),
            js: d.i_gs + d.i_ws,
            jt: d.i_gt + d.i_wt,
            jg: d.i_gg + d.i_wt,
            iws: d.i_ws,
        });
    }
    let classical = Classical { i_hub, cmg };
    let n = 4;
    let q0 = &b.joint.q0.as_ref().unwrap()[3..7];
    let u0 = &b.joint.u0.as_ref().unwrap()[3..6];
    let mut xc = vec![0.0; 7 + 3 * n];
    xc[..4].copy_from_slice(q0);
    xc[4..7].copy_from_slice(u0);
    for (i, d) in s.vscmgs.iter().enumerate() {
        xc[7 + i] = d.gamma0;
        xc[7 + n + i] = d.gamma_dot0;
        xc[7 + 2 * n + i] = d.omega0;
    }

    let mut sim = Simulation::new(build(&s));
    let l = sim.layout();
    let (mut ug, mut us) = (vec![0.0; n], vec![0.0; n]);
    let (mut ug_c, mut us_c) = (vec![0.0; n], vec![0.0; n]);
    let mut max_err = [0.0f64; 5];
    // Torque commands from a sampled gimbal-rate and wheel-speed loop (each
    // implementation closes it on its own state, every 10 ms): open-loop
    // torques on four free gimbals make a chaotic system in which any two
    // implementations part at the rate round-off grows.
    let dt = 0.01;
    let sub = 40;
    for k in 0..2000 {
        let t = dt * k as f64;
        let x = &sim.state().x;
        for i in 0..n {
            let gd_ref = 0.3 * (0.5 * t + i as f64).sin();
            let om_ref = 600.0 + 20.0 * (0.2 * t + 2.0 * i as f64).sin();
            let jg = classical.cmg[i].jg;
            let iws = classical.cmg[i].iws;
            ug[i] = jg * 20.0 * (gd_ref - x[l.gamma_dot().start + i]);
            us[i] = iws * 5.0 * (om_ref - x[l.omega().start + i]);
            ug_c[i] = jg * 20.0 * (gd_ref - xc[7 + n + i]);
            us_c[i] = iws * 5.0 * (om_ref - xc[7 + 2 * n + i]);
        }
        sim.inputs_mut().u_g_cmd.copy_from_slice(&ug);
        sim.inputs_mut().u_s_cmd.copy_from_slice(&us);
        sim.inputs_changed().unwrap();
        sim.advance_to(t + dt).unwrap();
        for _ in 0..sub {
            classical.rk4(&mut xc, &ug_c, &us_c, dt / sub as f64);
        }
        let out = sim.evaluate().unwrap();
        let bk = &out.motion().bodies[0];
        let w_b = bk.C_N_B.transpose() * bk.omega_BN_N;
        let x = &out.state().x;
        let qe = &bk.q_N_B;
        let dq = (0..4).map(|i| (qe[i] - xc[i]).abs()).fold(0.0, f64::max);
        let dw = (0..3)
            .map(|i| (w_b[i] - xc[4 + i]).abs())
            .fold(0.0, f64::max)
            / 0.02;
        let dg = (0..n)
            .map(|i| (x[l.gamma().start + i] - xc[7 + i]).abs())
            .fold(0.0, f64::max);
        let dgd = (0..n)
            .map(|i| (x[l.gamma_dot().start + i] - xc[7 + n + i]).abs())
            .fold(0.0, f64::max)
            / 0.3;
        let dom = (0..n)
            .map(|i| (x[l.omega().start + i] - xc[7 + 2 * n + i]).abs())
            .fold(0.0, f64::max)
            / 600.0;
        for (m, e) in max_err.iter_mut().zip([dq, dw, dg, dgd, dom]) {
            *m = m.max(e);
        }
    }
    // The manoeuvre is not trivial: the gimbals moved by more than 0.1 rad.
    let moved = (0..n)
        .map(|i| (xc[7 + i] - s.vscmgs[i].gamma0).abs())
        .fold(0.0, f64::max);
    assert!(moved > 0.1, "gimbals moved only {moved}");
    eprintln!(
        "max errors: quat {:.1e} omega {:.1e} gamma {:.1e} gamma_dot {:.1e} Omega {:.1e}",
        max_err[0], max_err[1], max_err[2], max_err[3], max_err[4]
    );
    for (name, e) in ["quaternion", "omega", "gamma", "gamma_dot", "Omega"]
        .iter()
        .zip(max_err)
    {
        assert!(e < 1e-9, "{name}: relative error {e:e}");
    }
}
