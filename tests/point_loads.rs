//! Point loads (docs/derivation.md §13, docs/recursive.md §10): forces and
//! torques at a node of a flexible body or a point of a rigid body, in the
//! body or the inertial frame. Their generalized force is Φᵀ F + Ψᵀ T on the
//! modes and F, r × F + T on the rigid speeds; a free body's accelerations
//! are F/m and I⁻¹(r × F); the momenta change at the rate of the loads;
//! E − W_motor − W_ext is conserved; both formulations agree.

mod common;

use common::{build, random_state, spec_from_str, spec_named, Rng};
use gyroflex::dynamics::kinematics::cayley;
use gyroflex::dynamics::{self, global_matrices};
use gyroflex::model::schema::{LoadFrame, LoadSpec, ModelFile};
use gyroflex::model::{LoadSite, Model};
use gyroflex::recursive;
use gyroflex::simulation::{Engine, Simulation};
use gyroflex::system::{derivative, system_quantities, Formulation, Inputs, Motion, StateLayout};
use gyroflex::variables::{Causality, Var, VariableTable};
use nalgebra::{Matrix3, Vector3};

/// A rigid free bus (spinning about z) carrying a flexible beam on a fixed
/// hinge at `[1, 0, 0]`; the bus has an inertial-frame thruster at a point
/// off its centre of mass, the beam a body-frame load at its tip.
const BUS_AND_BEAM: &str = r#"
name = "bus_and_beam"
[solver]
method = "dopri5"
rtol = 1e-11
atol = 1e-12
[[body]]
name = "bus"
parent = "ground"
mass = 500.0
inertia = [400.0, 300.0, 350.0]
inertia_products = [5.0, -3.0, 2.0]
loads = [ { name = "thruster", position = [0.2, 1.0, -0.3], frame = "inertial" } ]
[body.joint]
type = "free"
u0 = [0.0, 0.0, 0.0, 0.01, -0.02, 0.1]
[[body]]
name = "beam"
parent = "bus"
mass = 0.0
inertia = [0.0, 0.0, 0.0]
loads = [ { name = "tip", node = "tip", frame = "body" } ]
[body.joint]
type = "fixed"
parent_frame = { position = [1.0, 0.0, 0.0] }
[body.flex]
beam = { length = 4.0, EI_y = 2.0e3, EI_z = 3.0e3, EA = 1.0e7, GJ = 1.0e3, mass_per_length = 2.0, polar_inertia_per_length = 0.01, elements = 4, modes = 3 }
"#;

/// A rigid free body with its centre of mass at its origin.
const RIGID: &str = r#"
name = "rigid"
[[body]]
name = "box"
parent = "ground"
mass = 12.0
inertia = [3.0, 4.0, 5.0]
inertia_products = [0.3, -0.2, 0.1]
loads = [
  { name = "p_body", position = [0.4, -0.7, 0.25], frame = "body" },
  { name = "p_inertial", position = [-0.3, 0.5, 0.6], frame = "inertial" },
]
[body.joint]
type = "free"
"#;

fn load_spec(
    name: &str,
    node: Option<&str>,
    position: Option<[f64; 3]>,
    frame: LoadFrame,
) -> LoadSpec {
    LoadSpec {
        name: name.into(),
        node: node.map(Into::into),
        position,
        frame,
    }
}

/// `tree8_flexible` (rigid and flexible bodies, beams with foreshortening,
/// nodal data, hinges and VSCMGs on nodes) with point loads on rigid points
/// and flexible nodes in both frames.
fn tree8_with_loads() -> ModelFile {
    let mut s = spec_named("tree8_flexible");
    let body = |s: &mut ModelFile, n: &str| s.bodies.iter().position(|b| b.name == n).unwrap();
    let base = body(&mut s, "base");
    s.bodies[base].loads = vec![
        load_spec(
            "thruster",
            None,
            Some([0.3, -0.4, 0.2]),
            LoadFrame::Inertial,
        ),
        load_spec("arm", None, Some([-0.5, 0.1, 0.7]), LoadFrame::Body),
    ];
    let b2 = body(&mut s, "b2");
    s.bodies[b2].loads = vec![
        load_spec("tip", Some("tip"), None, LoadFrame::Body),
        load_spec("mid", Some("n1"), None, LoadFrame::Inertial),
    ];
    let b3 = body(&mut s, "b3");
    s.bodies[b3].loads = vec![load_spec(
        "end",
        None,
        Some([0.4, 0.0, 0.1]),
        LoadFrame::Body,
    )];
    let b4 = body(&mut s, "b4");
    s.bodies[b4].loads = vec![load_spec("top", Some("top"), None, LoadFrame::Body)];
    let b6 = body(&mut s, "b6");
    s.bodies[b6].loads = vec![load_spec("tip", Some("tip"), None, LoadFrame::Inertial)];
    s
}

fn random_vector(rng: &mut Rng, scale: f64) -> Vector3<f64> {
    Vector3::new(rng.uniform(), rng.uniform(), rng.uniform()) * scale
}

/// Random forces (O(10) N) and torques (O(3) N m) at every load point and
/// body origin.
fn random_loads(m: &Model, rng: &mut Rng) -> Inputs {
    let mut inp = Inputs::new(m);
    for j in 0..m.bodies.len() {
        inp.f_ext[j] = random_vector(rng, 10.0);
        inp.t_ext[j] = random_vector(rng, 3.0);
    }
    for l in 0..m.n_loads() {
        inp.load_f[l] = random_vector(rng, 10.0);
        inp.load_t[l] = random_vector(rng, 3.0);
    }
    inp
}

fn index_of(m: &Model, body: &str, load: &str) -> (usize, usize) {
    let j = m.body_index(body).unwrap();
    let l = m.bodies[j].loads.iter().find(|l| l.name == load).unwrap();
    (j, l.index)
}

/// A tip force and torque on the undeformed beam (η = 0: no
/// foreshortening, `R(θ) = 1`) of a bus at rest in its initial attitude:
/// the modal rows of `Q_ext` are `Φ_tipᵀ F + Ψ_tipᵀ T` with `Φ`, `Ψ` read
/// from the body's node data, and the bus's free-hinge rows `F` and
/// `r_tip × F + T` (about the bus origin; `ṙ` in N and `ω` in the bus frame,
/// which coincide with N at the identity attitude). Round-off only: 1e-12
/// relative to |Q|.
#[test]
fn a_tip_force_enters_the_modes_through_the_mode_shapes() {
    let m = build(&spec_from_str(BUS_AND_BEAM));
    let mut x = gyroflex::system::State::initial(&m).x;
    let l = StateLayout::of(&m);
    x[l.u()].fill(0.0);
    let mut inp = Inputs::new(&m);
    let (jb, tip) = index_of(&m, "beam", "tip");
    let f = Vector3::new(1.5, -20.0, 7.0);
    let t = Vector3::new(0.3, 2.0, -1.1);
    inp.load_f[tip] = f;
    inp.load_t[tip] = t;
    let gm = global_matrices(&m, &mut dynamics::Workspace::new(&m), &x, &inp).unwrap();
    let beam = &m.bodies[jb];
    let fb = beam.flex.as_ref().unwrap();
    let LoadSite::Node(k) = beam.loads[0].site else {
        panic!("the tip load sits on a node")
    };
    let node = &fb.nodes[k];
    let scale = gm.q_ext.amax();
    for mo in 0..fb.n_modes {
        let want = node.phi[mo].dot(&f) + node.psi[mo].dot(&t);
        let got = gm.q_ext[fb.u_offset + mo];
        assert!(
            (got - want).abs() < 1e-12 * scale,
            "mode {mo}: {got} vs {want}"
        );
        assert!(want.abs() > 1e-3 * scale, "mode {mo} is loaded");
    }
    // The bus's rows: F and (r_tip × F + T), r_tip from the bus origin.
    let r_tip = Vector3::new(1.0, 0.0, 0.0) + node.r_NB_B;
    let moment = r_tip.cross(&f) + t;
    for i in 0..3 {
        assert!((gm.q_ext[i] - f[i]).abs() < 1e-12 * scale, "force {i}");
        assert!(
            (gm.q_ext[3 + i] - moment[i]).abs() < 1e-12 * scale,
            "moment {i}"
        );
    }
}

/// The power `Ẇ_ext` the formulations integrate equals `Q_extᵀ u` from the
/// generalized forces (computed apart, from the partial velocities) at a
/// random state, deformed and moving, with every kind of load. Both are the
/// same sum of O(10 · 10) terms: round-off 1e-12 relative to Σ|Q_k u_k|.
#[test]
fn the_power_of_the_loads_is_their_generalized_force_times_the_speeds() {
    // Without gravity, which Q_ext holds too.
    let mut s = tree8_with_loads();
    s.gravity = [0.0; 3];
    let m = build(&s);
    let mut rng = Rng::new(5);
    let l = StateLayout::of(&m);
    for _ in 0..20 {
        let x = random_state(&m, &mut rng, 100.0);
        let inp = random_loads(&m, &mut rng);
        let mut ws = dynamics::Workspace::new(&m);
        let gm = global_matrices(&m, &mut ws, &x, &inp).unwrap();
        let u = &x[l.u()];
        // Q_ext holds the hinge actuators too (zero here: tau = 0).
        let qu: f64 = gm.q_ext.iter().zip(u).map(|(q, v)| q * v).sum();
        let scale: f64 = gm.q_ext.iter().zip(u).map(|(q, v)| (q * v).abs()).sum();
        let p = ws.external_power();
        assert!(
            (p - qu).abs() < 1e-12 * scale,
            "{p} vs {qu} (scale {scale})"
        );
    }
}

/// A force at a point of a rigid free body at rest, in any attitude, with
/// its centre of mass at its origin: `a = F_N/m` and `α = I⁻¹ (r × F_B)`
/// (body frame), for a body-fixed and an inertial load, by both
/// formulations. Round-off only: 1e-13 relative.
#[test]
fn a_force_at_a_point_of_a_rigid_body_gives_the_analytic_accelerations() {
    let m = build(&spec_from_str(RIGID));
    let l = StateLayout::of(&m);
    let b = &m.bodies[0];
    let i_inv = b.I_C_B.try_inverse().unwrap();
    let mut rng = Rng::new(11);
    for _ in 0..5 {
        let mut x = random_state(&m, &mut rng, 0.0);
        x[l.u()].fill(0.0);
        let q = &x[3..7];
        let c = gyroflex::math::rotation::quat_to_matrix(&[q[0], q[1], q[2], q[3]]);
        for (which, frame) in [(0, LoadFrame::Body), (1, LoadFrame::Inertial)] {
            let mut inp = Inputs::new(&m);
            let f = random_vector(&mut rng, 10.0);
            inp.load_f[which] = f;
            let LoadSite::Point(r) = b.loads[which].site else {
                panic!("a rigid point")
            };
            assert_eq!(b.loads[which].frame, frame);
            let (f_n, f_b) = match frame {
                LoadFrame::Body => (c * f, f),
                LoadFrame::Inertial => (f, c.transpose() * f),
            };
            let a = f_n / b.mass;
            let alpha = i_inv * r.cross(&f_b);
            let mut engines = [Engine::global(&m), Engine::recursive(&m).unwrap()];
            for e in engines.iter_mut() {
                e.accelerations(&m, &x, &inp).unwrap();
                let z = e.zdot();
                let scale = a.norm().max(alpha.norm());
                for i in 0..3 {
                    assert!((z[i] - a[i]).abs() < 1e-13 * scale, "{frame:?}: a {i}");
                    assert!(
                        (z[3 + i] - alpha[i]).abs() < 1e-13 * scale,
                        "{frame:?}: α {i}"
                    );
                }
            }
        }
    }
}

/// A body spinning at ω about its symmetry axis z (Ixx = Iyy, no torque:
/// the force acts at the centre of mass) under a constant force of 1 N:
/// body-fixed, its inertial direction turns with the body and
/// `v(t) = (sin ωt, 1 − cos ωt, 0)/(mω)`; inertial, it keeps its direction
/// and `v(t) = (t/m, 0, 0)`. DOPRI5 at rtol 1e-11: 1e-8 relative to F t/m.
#[test]
fn a_body_fixed_load_turns_with_the_body_and_an_inertial_one_does_not() {
    let text = r#"
name = "spinner"
[solver]
method = "dopri5"
rtol = 1e-11
atol = 1e-13
[[body]]
name = "wheel"
parent = "ground"
mass = 4.0
inertia = [2.0, 2.0, 3.0]
loads = [
  { name = "fixed", position = [0.0, 0.0, 0.0], frame = "body" },
  { name = "inertial", position = [0.0, 0.0, 0.0], frame = "inertial" },
]
[body.joint]
type = "free"
u0 = [0.0, 0.0, 0.0, 0.0, 0.0, 2.0]
"#;
    let m = build(&spec_from_str(text));
    let (w, mass, t_end): (f64, f64, f64) = (2.0, 4.0, 3.0);
    for (which, want) in [
        (
            0,
            Vector3::new((w * t_end).sin(), 1.0 - (w * t_end).cos(), 0.0) / (mass * w),
        ),
        (1, Vector3::new(t_end / mass, 0.0, 0.0)),
    ] {
        for engine in [Engine::global(&m), Engine::recursive(&m).unwrap()] {
            let mut sim = Simulation::with_engine(m.clone(), engine);
            sim.inputs_mut().load_f[which] = Vector3::new(1.0, 0.0, 0.0);
            sim.inputs_changed().unwrap();
            sim.advance_to(t_end).unwrap();
            let v = Vector3::from_column_slice(&sim.state().x[m.nq..m.nq + 3]);
            let err = (v - want).norm() / (t_end / mass);
            assert!(
                err < 1e-8,
                "load {which}: v = {v}, expected {want} ({err:e})"
            );
        }
    }
}

/// Inertial-frame force and torque of every load at state `x` (point
/// loads at their deformed points) and their points, for the momentum
/// balance.
fn inertial_loads(
    m: &Model,
    x: &[f64],
    inp: &Inputs,
    mo: &Motion,
) -> Vec<(Vector3<f64>, Vector3<f64>, Vector3<f64>)> {
    let mut out = Vec::new();
    for (j, b) in m.bodies.iter().enumerate() {
        let bm = &mo.bodies[j];
        let c = bm.C_N_B;
        out.push((bm.r_BN_N, c * inp.f_ext[j], c * inp.t_ext[j]));
        for ld in &b.loads {
            let (r, c_load) = match ld.site {
                LoadSite::Point(p) => (bm.r_BN_N + c * p, c),
                LoadSite::Node(k) => {
                    let f = b.flex.as_ref().unwrap();
                    let n = &f.nodes[k];
                    let eta = &x[f.q_offset..f.q_offset + f.n_modes];
                    let rho = f.point_position(&n.r_NB_B, &n.phi, n.fs.as_ref(), eta);
                    let th = (0..f.n_modes).fold(Vector3::zeros(), |a, i| a + n.psi[i] * eta[i]);
                    (bm.r_BN_N + c * rho, c * cayley(&th).0)
                }
            };
            let (f, t) = (inp.load_f[ld.index], inp.load_t[ld.index]);
            let rot: Matrix3<f64> = match ld.frame {
                LoadFrame::Body => c_load,
                LoadFrame::Inertial => Matrix3::identity(),
            };
            out.push((r, rot * f, rot * t));
        }
    }
    out
}

/// Linear momentum and angular momentum about the system centre of mass
/// at `x` (the global formulation's motion).
fn momenta(
    m: &Model,
    ws: &mut dynamics::Workspace,
    x: &[f64],
    inp: &Inputs,
) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>, Motion) {
    ws.accelerations(m, x, inp).unwrap();
    let mut mo = Motion::new(m);
    ws.motion(m, x, &mut mo);
    let q = system_quantities(m, &mo, x);
    (q.p_N, q.h_N, q.r_CN_N, mo)
}

/// With no gravity, the momenta of the tree change only through the
/// external loads: `ṗ = Σ F` and `Ḣ_c = Σ (r − r_c) × F + T` about the
/// system centre of mass, the rates by central differences along `ẋ`
/// (h = 1e-6: truncation ~1e-12; round-off ~1e-16 |H|/h with |H| up to
/// ~1e3 with the wheels at up to 50 rad/s: measured ≤ 1e-7 of the loads).
/// Bound 1e-6 relative to Σ(|F| + |T|) (a load on the wrong point or in the
/// wrong frame is off by O(1)).
#[test]
fn the_momenta_change_at_the_rate_of_the_loads() {
    let mut s = tree8_with_loads();
    s.gravity = [0.0; 3];
    let m = build(&s);
    let l = StateLayout::of(&m);
    let mut rng = Rng::new(17);
    let mut ws = dynamics::Workspace::new(&m);
    for _ in 0..5 {
        let mut x = random_state(&m, &mut rng, 50.0);
        for b in &m.bodies {
            if let Some(f) = &b.flex {
                x[f.q_offset..f.q_offset + f.n_modes]
                    .iter_mut()
                    .for_each(|v| *v *= 0.2);
            }
        }
        let inp = random_loads(&m, &mut rng);
        let mut dx = vec![0.0; l.len()];
        derivative(&mut ws, &m, &inp, &x, &mut dx).unwrap();
        let (_, _, r_c, mo) = momenta(&m, &mut ws, &x, &inp);
        let h = 1e-6;
        let along = |s: f64| -> Vec<f64> { x.iter().zip(&dx).map(|(a, d)| a + s * d).collect() };
        let (pp, hp, _, _) = momenta(&m, &mut ws, &along(h), &inp);
        let (pm, hm, _, _) = momenta(&m, &mut ws, &along(-h), &inp);
        let (p_dot, h_dot) = ((pp - pm) / (2.0 * h), (hp - hm) / (2.0 * h));
        let loads = inertial_loads(&m, &x, &inp, &mo);
        let force: Vector3<f64> = loads.iter().map(|(_, f, _)| f).sum();
        let moment: Vector3<f64> = loads.iter().map(|(r, f, t)| (r - r_c).cross(f) + t).sum();
        let scale: f64 = loads.iter().map(|(_, f, t)| f.norm() + t.norm()).sum();
        println!(
            "momentum rates: |Δṗ|/scale {:e}, |ΔḢ|/scale {:e}",
            (p_dot - force).norm() / scale,
            (h_dot - moment).norm() / scale
        );
        assert!(
            (p_dot - force).norm() < 1e-6 * scale,
            "ṗ {p_dot} vs ΣF {force}"
        );
        assert!(
            (h_dot - moment).norm() < 1e-6 * scale,
            "Ḣ {h_dot} vs ΣM {moment}"
        );
    }
}

/// The bus spins while its thruster fires in a fixed inertial direction
/// and a body-fixed tip force bends the beam, for 5 s at rtol 1e-11: the
/// loads do work of the order of the kinetic energy, and `E − W_motor −
/// W_ext` stays constant to 1e-8 of max(|E₀|, T, |W|) (the drift monitor's
/// measure; measured 4e-13, W_ext 56 J), by both formulations. The monitor watches
/// the balance (not "n/a") and no longer `H`.
#[test]
fn the_energy_balance_counts_the_work_of_the_loads() {
    let m = build(&spec_from_str(BUS_AND_BEAM));
    let (_, thr) = index_of(&m, "bus", "thruster");
    let (_, tip) = index_of(&m, "beam", "tip");
    for engine in [Engine::global(&m), Engine::recursive(&m).unwrap()] {
        let mut sim = Simulation::with_engine(m.clone(), engine);
        let e0 = sim.evaluate().unwrap().quantities().energy();
        sim.inputs_mut().load_f[thr] = Vector3::new(40.0, -20.0, 10.0);
        sim.inputs_mut().load_t[thr] = Vector3::new(0.0, 0.0, 2.0);
        sim.inputs_mut().load_f[tip] = Vector3::new(0.0, 3.0, -2.0);
        sim.inputs_changed().unwrap();
        let mut worst = 0.0f64;
        for k in 1..=50 {
            sim.advance_to(0.1 * k as f64).unwrap();
            sim.check_drift().unwrap();
            let q = *sim.evaluate().unwrap().quantities();
            let x = &sim.state().x;
            let l = sim.layout();
            let w = l.work_done(x);
            let scale = e0.abs().max(q.kinetic).max(w.abs());
            worst = worst.max(((q.energy() - w) - e0).abs() / scale);
        }
        let x = &sim.state().x;
        let l = sim.layout();
        let (w_ext, e) = (x[l.w_ext()], sim.evaluate().unwrap().quantities().energy());
        assert!(
            w_ext.abs() > 0.5 * (e - e0).abs() && (e - e0).abs() > 10.0,
            "W_ext {w_ext}, ΔE {}",
            e - e0
        );
        println!(
            "{}: balance drift {worst:e}, W_ext {w_ext:.3} J",
            sim.formulation_in_use()
        );
        assert!(
            worst < 1e-8,
            "{}: balance drift {worst:e}",
            sim.formulation_in_use()
        );
        let [h, bal] = sim.largest_drift();
        assert!(h.is_none(), "H is not conserved under loads");
        assert!(bal.is_some_and(|b| b < 1e-8), "{bal:?}");
    }
}

/// Both formulations at random states of the tree with loads on rigid
/// points and flexible nodes (beams with foreshortening, nodal data),
/// origin loads, gravity and hinge dampers: accelerations agree to 1e-11
/// relative (the bound of tests/recursive_agreement.rs, same argument), and
/// the loads' power to 1e-11 relative to the sum of the load terms' sizes.
#[test]
fn both_formulations_agree_with_point_loads() {
    let mut s = tree8_with_loads();
    s.gravity = [0.4, -9.81, 1.3];
    for b in s.bodies.iter_mut() {
        let nu = gyroflex::model::Joint::dims(b.joint.kind).1;
        if nu > 0 {
            b.joint.damping = Some(vec![0.3; nu]);
        }
    }
    let m = build(&s);
    let l = StateLayout::of(&m);
    let mut gws = dynamics::Workspace::new(&m);
    let mut rws = recursive::Workspace::new(&m);
    let mut rng = Rng::new(23);
    let (mut worst_z, mut worst_p) = (0.0f64, 0.0f64);
    for _ in 0..50 {
        let mut x = random_state(&m, &mut rng, 300.0);
        for b in &m.bodies {
            if let Some(f) = &b.flex {
                x[f.q_offset..f.q_offset + f.n_modes]
                    .iter_mut()
                    .for_each(|v| *v *= 0.2);
            }
        }
        for (i, d) in m.devices.iter().enumerate() {
            if d.gimbal == gyroflex::model::Channel::Locked {
                x[l.gamma_dot().start + i] = 0.0;
            }
        }
        let inp = random_loads(&m, &mut rng);
        let (mut dg, mut dr) = (vec![0.0; l.len()], vec![0.0; l.len()]);
        derivative(&mut gws, &m, &inp, &x, &mut dg).unwrap();
        derivative(&mut rws, &m, &inp, &x, &mut dr).unwrap();
        let zs = gws.zdot.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let dz = gws
            .zdot
            .iter()
            .zip(&rws.zdot)
            .fold(0.0f64, |a, (g, r)| a.max((g - r).abs()));
        worst_z = worst_z.max(dz / zs);
        // Σ |F||v| + |T||ω| bounds the power's terms: |u|∞ ~ 1, arms ≲ 3 m.
        let loads: f64 = inp
            .load_f
            .iter()
            .chain(&inp.f_ext)
            .map(|f| f.norm())
            .sum::<f64>()
            * 5.0
            + inp
                .load_t
                .iter()
                .chain(&inp.t_ext)
                .map(|t| t.norm())
                .sum::<f64>();
        worst_p = worst_p.max((dg[l.w_ext()] - dr[l.w_ext()]).abs() / loads);
    }
    println!("point loads: max ‖Δż‖/‖ż‖ {worst_z:e}, max ΔẆ_ext/scale {worst_p:e}");
    assert!(worst_z < 1e-11, "accelerations differ by {worst_z:e}");
    assert!(worst_p < 1e-11, "powers differ by {worst_p:e}");
}

/// The variable table has the inputs `<body>.<point>.F[i]` and `T[i]` (N,
/// N.m, in the load's frame) and the output `system.W_ext`; writing an input
/// by name sets the load.
#[test]
fn the_loads_are_fmu_inputs_and_w_ext_an_output() {
    let m = build(&spec_from_str(BUS_AND_BEAM));
    let t = VariableTable::new(&m);
    let (_, tip) = index_of(&m, "beam", "tip");
    for (name, var, unit) in [
        ("beam.tip.F[2]", Var::LoadForce(tip, 1), "N"),
        ("beam.tip.T[3]", Var::LoadTorque(tip, 2), "N.m"),
        ("bus.thruster.F[1]", Var::LoadForce(0, 0), "N"),
    ] {
        let v = &t.variables[t.find(name).unwrap_or_else(|| panic!("{name}"))];
        assert_eq!(
            (v.var, v.causality, v.unit),
            (var, Causality::Input, unit),
            "{name}"
        );
    }
    assert!(t.variables[t.find("beam.tip.F[1]").unwrap()]
        .description
        .contains("node-frame x"));
    assert!(t.variables[t.find("bus.thruster.F[1]").unwrap()]
        .description
        .contains("inertial-frame x"));
    let w = &t.variables[t.find("system.W_ext").unwrap()];
    assert_eq!(
        (w.var, w.causality, w.unit),
        (Var::SysWExt, Causality::Output, "J")
    );
    let mut inp = Inputs::new(&m);
    assert!(gyroflex::variables::write_input(
        &mut inp,
        Var::LoadTorque(tip, 2),
        4.5
    ));
    assert_eq!(inp.load_t[tip], Vector3::new(0.0, 0.0, 4.5));
}

/// `gyroflex simulate --input` drives a load from a CSV column: 20 N along
/// inertial x at a point of the rigid box (origin at its centre of mass,
/// at rest) from t = 0.5 s leaves it at rest until 0.5 s and gives it
/// 20 · 0.5 / m at 1 s (a constant force: exact for the integrator to
/// round-off, bound 1e-9 relative), and `system.W_ext` is in the output.
#[test]
fn a_csv_column_drives_a_load() {
    let dir = tempfile::tempdir().unwrap();
    let model = dir.path().join("m.toml");
    std::fs::write(&model, RIGID).unwrap();
    let inp = dir.path().join("in.csv");
    std::fs::write(&inp, "time,box.p_inertial.F[1]\n0.0,0.0\n0.5,20.0\n").unwrap();
    let out = dir.path().join("r.csv");
    let st = std::process::Command::new(env!("CARGO_BIN_EXE_gyroflex"))
        .arg("simulate")
        .arg(&model)
        .args(["--t-end", "1.0", "--dt-out", "0.25", "--quiet", "--input"])
        .arg(&inp)
        .arg("-o")
        .arg(&out)
        .status()
        .unwrap();
    assert!(st.success());
    let text = std::fs::read_to_string(&out).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    let col = |n: &str| {
        header
            .iter()
            .position(|h| *h == n)
            .unwrap_or_else(|| panic!("{n}"))
    };
    let (vx, w) = (col("box.v[1]"), col("system.W_ext"));
    let want = 20.0 * 0.5 / 12.0;
    assert_eq!(rows[2][0], 0.5);
    assert_eq!(rows[2][vx], 0.0, "moved before the load");
    assert_eq!(rows[2][w], 0.0);
    assert!(
        (rows[4][vx] - want).abs() < 1e-9 * want,
        "{} vs {want}",
        rows[4][vx]
    );
    assert!(
        rows[4][w] > 0.5 * 12.0 * want * want * 0.999,
        "W_ext {}",
        rows[4][w]
    );
}

/// Malformed `loads` entries are refused with the field and what was
/// expected.
#[test]
fn malformed_loads_are_refused_with_the_field_and_the_expectation() {
    let cases = [
        (
            r#"{ name = "tip", node = "nowhere" }"#,
            1,
            "body[1].loads[0].node",
            "expected the name of a node of \"beam\"",
        ),
        (
            r#"{ name = "tip", position = [1.0, 0.0, 0.0] }"#,
            1,
            "body[1].loads[0].position",
            "expected a node (not a position)",
        ),
        (
            r#"{ name = "tip" }"#,
            1,
            "body[1].loads[0].node",
            "found none",
        ),
        (
            r#"{ name = "p", node = "tip" }"#,
            0,
            "body[0].loads[0].node",
            "expected no node on the rigid body",
        ),
        (
            r#"{ name = "p" }"#,
            0,
            "body[0].loads[0].position",
            "expected a position",
        ),
        (
            r#"{ name = "joint", position = [0.0, 0.0, 0.0] }"#,
            0,
            "body[0].loads[0].name",
            "reserved",
        ),
        (
            r#"{ name = "a b", position = [0.0, 0.0, 0.0] }"#,
            0,
            "body[0].loads[0].name",
            "expected a name of letters",
        ),
        (
            r#"{ name = "thruster", position = [0.0, 0.0, 0.0] }"#,
            0,
            "body[0].loads[1].name",
            "already used at body[0].loads[0]",
        ),
    ];
    for (entry, body, path, msg) in cases {
        let text = if body == 0 {
            BUS_AND_BEAM.replace(
                r#"loads = [ { name = "thruster", position = [0.2, 1.0, -0.3], frame = "inertial" } ]"#,
                &if entry.contains("thruster") {
                    format!(r#"loads = [ {{ name = "thruster", position = [0.2, 1.0, -0.3] }}, {entry} ]"#)
                } else {
                    format!("loads = [ {entry} ]")
                },
            )
        } else {
            BUS_AND_BEAM.replace(
                r#"loads = [ { name = "tip", node = "tip", frame = "body" } ]"#,
                &format!("loads = [ {entry} ]"),
            )
        };
        let e = Model::from_str(&text, gyroflex::model::load::Format::Toml, "m.toml").unwrap_err();
        assert_eq!(e.path, path, "{entry}: {e:?}");
        assert!(e.message.contains(msg), "{entry}: {}", e.message);
    }
    let bad_frame = BUS_AND_BEAM.replace(r#"frame = "inertial""#, r#"frame = "world""#);
    let e = Model::from_str(&bad_frame, gyroflex::model::load::Format::Toml, "m.toml").unwrap_err();
    assert!(e.to_string().contains("world"), "{e}");
}
