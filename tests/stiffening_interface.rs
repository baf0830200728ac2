//! Interface loads stiffen SID and nodal bodies through their nodes'
//! second-order displacement `δ_i = ½ ηᵀ𝒢_iη` (docs/derivation.md
//! (10.20)–(10.23); the node field `second_order`, SID's `phi.M1`).
//!
//! A stiffened beam exported as SID invariants or nodal data whose nodes
//! give `second_order = −x̂_i G_n` (not the beam's single-axis
//! `foreshortening`) is the beam's Lagrangian, interface loads included, so
//! it must reproduce the beam exactly: accelerations, trajectories and
//! spinning frequencies. With generic symmetric `𝒢` at loaded nodes the
//! system stays Lagrangian (conservation; both formulations agree; the
//! SID body's device load cases (10.22) equal the nodal body's device
//! particle). Bad node data are refused with one-line errors.

mod common;
use common::*;
use gyroflex::analysis::modes::modal_analysis;
use gyroflex::dynamics;
use gyroflex::flex::body::FlexBody;
use gyroflex::flex::stiffening::SecondOrder;
use gyroflex::model::flex_build::build_flex;
use gyroflex::model::geometric_stiffness::geometric_stiffness_spec;
use gyroflex::model::schema::{FlexSpec, ModeSpec, ModelFile, NodalSpec, NodeSpec};
use gyroflex::model::sid::sid_spec;
use gyroflex::model::{load::Format, Model};
use gyroflex::recursive;
use gyroflex::simulation::{Engine, Simulation};
use gyroflex::system::{Inputs, StateLayout};
use nalgebra::{DMatrix, Vector3};

type Rows = Vec<Vec<f64>>;

/// The flexible data of body `i` of `s`, built.
fn flex_body(s: &ModelFile, i: usize) -> FlexBody {
    let b = &s.bodies[i];
    let hinge = Vector3::from(b.joint.child_frame.position);
    build_flex(&format!("body[{i}]"), b.flex.as_ref().unwrap(), &hinge).unwrap()
}

fn rows(m: &DMatrix<f64>) -> Rows {
    (0..m.nrows())
        .map(|i| (0..m.ncols()).map(|j| m[(i, j)]).collect())
        .collect()
}

/// A beam node's `second_order`, `𝒢_i = −x̂_i G_n` (eq. (10.20) with
/// (10.9)); `None` for a node without foreshortening.
fn beam_second_order(fb: &FlexBody, k: usize) -> Option<Vec<Rows>> {
    match fb.nodes[k].fs.as_ref()? {
        SecondOrder::Axis(g) => Some((0..3).map(|i| rows(&(g * -fb.fs_axis[i]))).collect()),
        SecondOrder::General(_) => panic!("a beam node foreshortens along its axis"),
    }
}

/// `s` with body `i`'s beam replaced by its SID invariants and load cases
/// (`gyroflex invariants`' data, eq. (10.18)), its nodes carrying
/// `second_order` (`node_term`: `true` the beam's `−x̂_i G_n`, `false`
/// nothing) instead of `foreshortening`.
fn as_sid(s: &ModelFile, i: usize, node_term: bool) -> ModelFile {
    let fb = flex_body(s, i);
    let mut sid = sid_spec(&fb);
    assert!(sid.foreshortening_axis.is_some() && sid.geometric_stiffness.is_some());
    sid.foreshortening_axis = None;
    for (k, n) in sid.nodes.iter_mut().enumerate() {
        assert!(n.foreshortening.is_some());
        n.foreshortening = None;
        n.second_order = beam_second_order(&fb, k).filter(|_| node_term);
    }
    let mut out = s.clone();
    let f = out.bodies[i].flex.as_mut().unwrap();
    f.sid = Some(sid);
    f.beam = None;
    f.geometric_stiffening = None;
    out
}

/// `s` with body `i`'s beam replaced by nodal data: its nodes (massless,
/// with `second_order` `−x̂_i G_n`) and its particles as nodes (their mass
/// is the body's, stiffened by the load cases of eq. (10.18)).
fn as_nodal(s: &ModelFile, i: usize) -> ModelFile {
    let fb = flex_body(s, i);
    let nm = fb.n_modes;
    let mut nodes = Vec::new();
    let mut phi: Vec<Vec<[f64; 3]>> = vec![Vec::new(); nm];
    let mut psi: Vec<Vec<[f64; 3]>> = vec![Vec::new(); nm];
    let arr = |v: &Vector3<f64>| [v.x, v.y, v.z];
    for (k, n) in fb.nodes.iter().enumerate() {
        nodes.push(NodeSpec {
            name: n.name.clone(),
            position: arr(&n.r_NB_B),
            mass: 0.0,
            inertia: [0.0; 3],
            inertia_products: [0.0; 3],
            second_order: beam_second_order(&fb, k),
        });
        for m in 0..nm {
            phi[m].push(arr(&n.phi[m]));
            psi[m].push(arr(&n.psi[m]));
        }
    }
    for (k, p) in fb.particles.iter().enumerate() {
        let ib = &p.I_B;
        nodes.push(NodeSpec {
            name: format!("particle{k}"),
            position: arr(&p.r_PB_B),
            mass: p.mass,
            inertia: [ib[(0, 0)], ib[(1, 1)], ib[(2, 2)]],
            inertia_products: [ib[(0, 1)], ib[(0, 2)], ib[(1, 2)]],
            second_order: None,
        });
        for m in 0..nm {
            phi[m].push(arr(&p.phi[m]));
            psi[m].push(arr(&p.psi[m]));
        }
    }
    let modes = (0..nm)
        .map(|m| ModeSpec {
            frequency: None,
            stiffness: Some(fb.stiffness[(m, m)]),
            phi: phi[m].clone(),
            psi: Some(psi[m].clone()),
        })
        .collect();
    let mut out = s.clone();
    let f: &mut FlexSpec = out.bodies[i].flex.as_mut().unwrap();
    f.nodal = Some(NodalSpec {
        nodes,
        modes,
        geometric_stiffness: geometric_stiffness_spec(&fb),
        ksigma: None,
    });
    f.beam = None;
    f.geometric_stiffening = None;
    out
}

/// A free-floating hub (with a VSCMG) carrying a stiffened beam on a
/// revolute hinge, the beam along the general axis (1, 2, 2)/3 (no body
/// axis), with a rigid arm on a revolute hinge at its tip node, a VSCMG
/// (2 kg) on its middle node `n3` and a point load at node `n4`: every kind
/// of interface load. Gravity on or off.
fn interface_text(gravity: bool) -> String {
    interface_text_at(gravity, "n3")
}

/// [`interface_text`] with the beam's VSCMG on node `device_node`.
fn interface_text_at(gravity: bool, device_node: &str) -> String {
    let g = if gravity {
        "[0.4, -9.81, 1.3]"
    } else {
        "[0.0, 0.0, 0.0]"
    };
    format!(
        r#"
name = "interface_loads"
gravity = {g}
[[body]]
name = "hub"
parent = "ground"
mass = 40.0
inertia = [6.0, 7.0, 8.0]
[body.joint]
type = "free"
u0 = [0.1, -0.2, 2.0, 0.0, 0.0, 0.0]
[[body]]
name = "beam"
parent = "hub"
mass = 0.0
inertia = [0.0, 0.0, 0.0]
loads = [ {{ name = "p", node = "n4" }} ]
[body.joint]
type = "revolute"
axis = [0.0, 0.0, 1.0]
parent_frame = {{ position = [0.5, 0.2, 0.0] }}
u0 = [0.3]
[body.flex]
beam = {{ length = 3.0, EI_y = 900.0, EI_z = 600.0, EA = 1.0e7, GJ = 400.0, mass_per_length = 1.5, polar_inertia_per_length = 1.0e-3, elements = 6, modes = 5, axis = [0.3333333333333333, 0.6666666666666666, 0.6666666666666666], y_axis = [0.6666666666666666, -0.6666666666666666, 0.3333333333333333] }}
eta0 = [0.02, -0.01, 0.015, 0.005, -0.01]
sensors = ["tip"]
[[body]]
name = "arm"
parent = "beam"
mass = 3.0
com = [0.2, 0.0, 0.0]
inertia = [0.01, 0.05, 0.05]
[body.joint]
type = "revolute"
axis = [0.0, 0.0, 1.0]
parent_node = "tip"
u0 = [0.5]
[[vscmg]]
name = "cmg"
body = "hub"
gimbal_axis = [1.0, 0.0, 0.0]
spin_axis = [0.0, 1.0, 0.0]
mass = 2.0
I_Gg = 0.01
I_Ws = 0.02
I_Wt = 0.01
Omega0 = 300.0
[[vscmg]]
name = "cmg_mid"
body = "beam"
node = "{device_node}"
gimbal_axis = [0.0, 0.0, 1.0]
spin_axis = [0.6, 0.8, 0.0]
mass = 2.0
I_Gg = 0.01
I_Ws = 0.02
I_Wt = 0.01
Omega0 = 200.0
"#
    )
}

/// Random state of `m` with the modal coordinates scaled to ±0.02: the
/// stiffening's validity, docs/derivation.md (10.13) (at ±0.05, the scale
/// of tests/stiffening_sid.rs, some states of this beam, which carries
/// 5 kg of arm and device, leave it: the beam model's own second-order
/// mass matrix is then not positive definite).
fn state(m: &Model, rng: &mut Rng) -> Vec<f64> {
    let mut x = random_state(m, rng, 300.0);
    for b in &m.bodies {
        if let Some(f) = &b.flex {
            for v in &mut x[f.q_offset..f.q_offset + f.n_modes] {
                *v *= 0.02;
            }
        }
    }
    x
}

fn inf(v: impl IntoIterator<Item = f64>) -> f64 {
    v.into_iter().fold(0.0, |a, b| a.max(b.abs()))
}

/// A random force (O(20) N) and torque (O(3) N m) at every load point.
fn random_loads(m: &Model, rng: &mut Rng) -> Inputs {
    let mut inp = Inputs::new(m);
    let mut v = |s: f64| Vector3::new(rng.uniform(), rng.uniform(), rng.uniform()) * s;
    for l in 0..m.n_loads() {
        inp.load_f[l] = v(20.0);
        inp.load_t[l] = v(3.0);
    }
    inp
}

/// `ż` of every model at `x` (global, then recursive), relative to the
/// first model's global `ż`: the largest differences over `n` random
/// states and loads (`[global…, recursive…]`, the first entry zero).
fn zdot_diffs(models: &[&Model], n: usize, seed: u64) -> (Vec<f64>, Vec<f64>) {
    let mut rng = Rng::new(seed);
    let mut gw: Vec<dynamics::Workspace> =
        models.iter().map(|m| dynamics::Workspace::new(m)).collect();
    let mut rw: Vec<recursive::Workspace> = models
        .iter()
        .map(|m| recursive::Workspace::new(m))
        .collect();
    let (mut eg, mut er) = (vec![0.0f64; models.len()], vec![0.0f64; models.len()]);
    for _ in 0..n {
        let x = state(models[0], &mut rng);
        let inp = random_loads(models[0], &mut rng);
        for (k, m) in models.iter().enumerate() {
            let eta = &x[m.bodies[1].flex.as_ref().unwrap().q_offset..][..5];
            dynamics::accelerations(m, &mut gw[k], &x, &inp)
                .unwrap_or_else(|e| panic!("model {k} global at η = {eta:?}: {e:?}"));
            recursive::accelerations(m, &mut rw[k], &x, &inp)
                .unwrap_or_else(|e| panic!("model {k} recursive at η = {eta:?}: {e:?}"));
        }
        let db = gw[0].zdot.clone();
        let scale = inf(db.iter().copied());
        let diff = |o: &[f64]| inf(db.iter().zip(o).map(|(a, b)| a - b)) / scale;
        for k in 0..models.len() {
            eg[k] = eg[k].max(diff(&gw[k].zdot));
            er[k] = er[k].max(diff(&rw[k].zdot));
        }
    }
    (eg, er)
}

/// (a) Exactness. The oblique beam with its three interface loads, its SID
/// export and its nodal export whose nodes give `second_order = −x̂_i G_n`
/// (eq. (10.20)) give the beam's `ż` at 50 random states and random point
/// loads, in both formulations, to 1e-11 relative: the same Lagrangian
/// (the node terms (10.21) are the beam's (10.9) written per axis, the
/// device's load cases (10.22) the beam's (10.18)), so they differ by the
/// round-off of the mass-matrix solve, O(κ ε) with κ ~ 1e3, as in
/// tests/stiffening_sid.rs. If the node terms were wrong (sign, axis,
/// missing bias or shape column) or the device's mass did not add its
/// load cases, they would differ by what the SID body without node terms
/// differs, > 1e-8 relative (measured and asserted).
#[test]
fn beam_exported_with_second_order_nodes_equals_the_beam_at_random_states() {
    let s = spec_from_str(&interface_text(true));
    let (beam, sid, nodal, bare) = (
        build(&s),
        build(&as_sid(&s, 1, true)),
        build(&as_nodal(&s, 1)),
        build(&as_sid(&s, 1, false)),
    );
    let f = sid.bodies[1].flex.as_ref().unwrap();
    assert!(f.geometric_stiffening);
    assert!(f
        .nodes
        .iter()
        .all(|n| matches!(n.fs, Some(SecondOrder::General(_)))));
    // `gyroflex invariants` of the nodal body writes the nodes' term back.
    let back = sid_spec(nodal.bodies[1].flex.as_ref().unwrap());
    assert!(back.nodes.iter().any(|n| n.second_order.is_some()));
    assert!(back.nodes.iter().all(|n| n.foreshortening.is_none()));
    let (eg, er) = zdot_diffs(&[&beam, &sid, &nodal, &bare], 50, 11);
    println!(
        "max rel Δż vs the beam: global SID {:.2e}, nodal {:.2e}; recursive beam {:.2e}, SID {:.2e}, nodal {:.2e}; SID without node terms up to {:.2e} (global), {:.2e} (recursive)",
        eg[1], eg[2], er[0], er[1], er[2], eg[3], er[3]
    );
    for (label, e) in [
        ("global SID", eg[1]),
        ("global nodal", eg[2]),
        ("recursive beam", er[0]),
        ("recursive SID", er[1]),
        ("recursive nodal", er[2]),
    ] {
        assert!(e < 1e-11, "{label}: {e:e}");
    }
    // The SID body without node terms: the worst state is what counts for
    // "exercised"; the least is not asserted (a state may load the nodes
    // little), only the largest.
    assert!(eg[3] > 1e-8 && er[3] > 1e-8, "{:e} {:e}", eg[3], er[3]);
}

/// State history of `m` sampled every 0.1 s to `t_end` with a constant
/// point load.
fn history(m: Model, engine: Engine, t_end: f64) -> Vec<Vec<f64>> {
    let mut sim = Simulation::with_engine(m, engine);
    sim.inputs_mut().load_f[0] = Vector3::new(8.0, -15.0, 5.0);
    sim.inputs_mut().load_t[0] = Vector3::new(0.5, 1.0, -2.0);
    let mut out = Vec::new();
    for k in 1..=(t_end / 0.1).round() as usize {
        sim.advance_to(k as f64 * 0.1).unwrap();
        out.push(sim.state().x.clone());
    }
    out
}

/// Largest difference of two histories relative to the first's peak.
fn history_diff(a: &[Vec<f64>], b: &[Vec<f64>]) -> f64 {
    let peak = inf(a.iter().flatten().copied());
    inf(a
        .iter()
        .flatten()
        .zip(b.iter().flatten())
        .map(|(x, y)| x - y))
        / peak
}

/// (a) A short simulation (2 s, DOPRI5 rtol 1e-10, gravity, a constant
/// point load): the SID and nodal bodies with `second_order` nodes follow
/// the beam's trajectory to 1e-8 of the state's peak in both formulations
/// (their right-hand sides differ by ~1e-13 relative, the step-size
/// control carries that along; measured well below). The SID body without
/// the node terms departs by > 1e-6 (asserted: the interface loads'
/// stiffening is visible in the motion).
#[test]
fn beam_exported_with_second_order_nodes_follows_the_beams_trajectory() {
    let s = with_dopri(spec_from_str(&interface_text(true)), 1e-10, 1e-10);
    let (beam, sid, nodal, bare) = (
        build(&s),
        build(&as_sid(&s, 1, true)),
        build(&as_nodal(&s, 1)),
        build(&as_sid(&s, 1, false)),
    );
    let t = 2.0;
    let hb = history(beam.clone(), Engine::global(&beam), t);
    let hrb = history(beam.clone(), Engine::recursive(&beam).unwrap(), t);
    let d = [
        history_diff(&hb, &history(sid.clone(), Engine::global(&sid), t)),
        history_diff(&hb, &history(nodal.clone(), Engine::global(&nodal), t)),
        history_diff(
            &hrb,
            &history(sid.clone(), Engine::recursive(&sid).unwrap(), t),
        ),
        history_diff(
            &hrb,
            &history(nodal.clone(), Engine::recursive(&nodal).unwrap(), t),
        ),
    ];
    let db = history_diff(&hb, &history(bare.clone(), Engine::global(&bare), t));
    println!(
        "2 s vs the beam: global SID {:.2e}, nodal {:.2e}; recursive SID {:.2e}, nodal {:.2e}; SID without node terms {db:.2e}",
        d[0], d[1], d[2], d[3]
    );
    for e in d {
        assert!(e < 1e-8, "{d:?}");
    }
    assert!(db > 1e-6, "{db:e}");
}

/// A random symmetric matrix of the size of the PSD `g`: entries
/// `0.02 r √(g_mm g_nn)`, `r` uniform in ±1 (indefinite, not a beam's).
/// Transverse second-order terms at the tip couple the modes with the
/// hub's rotation through the 3.5 m lever arm; at 0.1 instead of 0.02 the
/// consistent mass matrix of (10.10) leaves its validity (10.13) at some
/// random states (not positive definite), as a beam's does at large slopes.
fn random_sym(rng: &mut Rng, g: &DMatrix<f64>) -> Rows {
    let n = g.nrows();
    let mut m = vec![vec![0.0; n]; n];
    for i in 0..n {
        for j in 0..=i {
            let v = 0.02 * rng.uniform() * (g[(i, i)] * g[(j, j)]).sqrt();
            m[i][j] = v;
            m[j][i] = v;
        }
    }
    m
}

/// `s` (already SID or nodal at body 1) with a generic symmetric
/// `second_order` at the node `tip` (the arm's hinge and the device),
/// drawn from `seed`, of the size of the beam's `G_tip` ([`random_sym`]).
fn with_generic_terms(mut s: ModelFile, seed: u64, g_tip: &DMatrix<f64>) -> ModelFile {
    let f = s.bodies[1].flex.as_mut().unwrap();
    let mut rng = Rng::new(seed);
    let terms: Vec<Rows> = (0..3).map(|_| random_sym(&mut rng, g_tip)).collect();
    if let Some(sid) = f.sid.as_mut() {
        for n in sid.nodes.iter_mut().filter(|n| n.name == "tip") {
            n.second_order = Some(terms.clone());
        }
    }
    if let Some(nodal) = f.nodal.as_mut() {
        for n in nodal.nodes.iter_mut().filter(|n| n.name == "tip") {
            n.second_order = Some(terms.clone());
        }
    }
    s
}

/// Largest relative drifts of |H|, p and E over `t_end`, sampled every
/// 0.5 s (as tests/stiffening_sid.rs).
fn drifts(mut sim: Simulation, t_end: f64) -> (f64, f64, f64) {
    let q0 = sim.quantities().unwrap();
    let h_scale = q0.h_N.norm();
    let p_scale = q0.p_N.norm().max(1e-3 * h_scale);
    let e_scale = q0.kinetic.abs() + q0.potential.abs();
    let (mut dh, mut dp, mut de) = (0.0f64, 0.0f64, 0.0f64);
    for k in 1..=(t_end / 0.5).round() as usize {
        sim.advance_to(k as f64 * 0.5).unwrap();
        let q = sim.quantities().unwrap();
        dh = dh.max((q.h_N - q0.h_N).norm() / h_scale);
        dp = dp.max((q.p_N - q0.p_N).norm() / p_scale);
        de = de.max((q.energy() - q0.energy()).abs() / e_scale);
    }
    (dh, dp, de)
}

/// (b) Consistency with a generic `𝒢`: random symmetric `second_order`
/// (of the size of the beam's `G_tip`, indefinite: [`random_sym`]) at the
/// tip node, which carries the arm and a VSCMG, on a free-floating,
/// torque-free, undamped system without
/// gravity, as a SID body (the device's mass in the field, eq. (10.22))
/// and as nodal data (the device's mass a particle with the node's term,
/// (10.10) with (10.21)).
/// 1. Both formulations and both bodies give the same `ż` at 50 random
///    states to 1e-11 relative (round-off, as above): the SID field's
///    device load cases equal the nodal body's device particle, and the
///    recursion's node kinematics (R15) the global one's.
/// 2. Angular and linear momentum and energy are conserved over 5 s with
///    DOP853 at rtol = atol = 1e-12 to 1e-10 (the bound of
///    tests/physics_conservation.rs): a wrong rate, bias or shape column
///    of (10.21), or observers that miss the node terms, make the
///    equations non-Lagrangian and drift by far more.
/// 3. The generic terms act: `ż` differs from the beam-derived terms' by
///    > 1e-6 relative.
#[test]
fn generic_second_order_terms_conserve_momentum_and_energy_in_both_formulations() {
    let base = torque_free(spec_from_str(&interface_text_at(false, "tip")));
    let g_tip = flex_body(&base, 1);
    let k = g_tip.node_index("tip").unwrap();
    let g = match g_tip.nodes[k].fs.as_ref().unwrap() {
        SecondOrder::Axis(g) => g.clone(),
        SecondOrder::General(_) => unreachable!(),
    };
    let beamlike = build(&as_sid(&base, 1, true));
    let sid_s = with_generic_terms(as_sid(&base, 1, true), 21, &g);
    let nodal_s = with_generic_terms(as_nodal(&base, 1), 21, &g);
    let (sid, nodal) = (build(&sid_s), build(&nodal_s));
    let (eg, er) = zdot_diffs(&[&sid, &nodal, &beamlike], 50, 3);
    println!(
        "generic 𝒢 (max |G_tip| {:.3}), max rel Δż vs global SID: global nodal {:.2e}; recursive SID {:.2e}, nodal {:.2e}; beam-derived terms up to {:.2e}",
        g.amax(), eg[1], er[0], er[1], eg[2]
    );
    assert!(
        eg[1] < 1e-11 && er[0] < 1e-11 && er[1] < 1e-11,
        "{eg:?} {er:?}"
    );
    assert!(eg[2] > 1e-6, "{:e}", eg[2]);
    let dop = |mut s: ModelFile| {
        s.solver.method = gyroflex::model::schema::Method::Dop853;
        s.solver.rtol = 1e-12;
        s.solver.atol = 1e-12;
        s.solver.step = 1e-4;
        s.solver.max_step = 0.05;
        build(&s)
    };
    let (sid, nodal) = (dop(sid_s), dop(nodal_s));
    let t_end = 5.0;
    let runs = [
        (
            "SID global",
            drifts(
                Simulation::with_engine(sid.clone(), Engine::global(&sid)),
                t_end,
            ),
        ),
        (
            "SID recursive",
            drifts(
                Simulation::with_engine(sid.clone(), Engine::recursive(&sid).unwrap()),
                t_end,
            ),
        ),
        (
            "nodal global",
            drifts(
                Simulation::with_engine(nodal.clone(), Engine::global(&nodal)),
                t_end,
            ),
        ),
        (
            "nodal recursive",
            drifts(
                Simulation::with_engine(nodal.clone(), Engine::recursive(&nodal).unwrap()),
                t_end,
            ),
        ),
    ];
    for (label, d) in runs {
        println!("{label}: dH {:.2e} dp {:.2e} dE {:.2e}", d.0, d.1, d.2);
        assert!(d.0 < 1e-10, "{label}: angular momentum drift {:e}", d.0);
        assert!(d.1 < 1e-10, "{label}: linear momentum drift {:e}", d.1);
        assert!(d.2 < 1e-10, "{label}: energy drift {:e}", d.2);
    }
}

/// The rotating cantilever of tests/rotating_beam.rs (20 elements, 20
/// modes, L = 1, ρA = 1) with a 0.5 kg tip mass, a rigid body fixed at its
/// tip node.
fn spinning_with_tip_mass() -> ModelFile {
    spec_from_str(&format!(
        "{}{}",
        spinning_beam_toml(20),
        r#"
[[body]]
name = "tip_mass"
parent = "beam"
mass = 0.5
inertia = [1.0e-4, 1.0e-4, 1.0e-4]
[body.joint]
type = "fixed"
parent_node = "tip"
"#
    ))
}

/// Sorted frequencies [Hz] of `m` about the steady spin `λ` (the hub's
/// rate, rad/s).
fn freqs(m: &Model, lam: f64) -> Vec<f64> {
    let mut x = gyroflex::system::State::initial(m).x;
    x[StateLayout::of(m).nq] = lam;
    let mut f: Vec<f64> = modal_analysis(m, &x)
        .unwrap()
        .modes
        .iter()
        .map(|md| md.frequency_hz)
        .collect();
    f.sort_by(f64::total_cmp);
    f
}

/// (c) Physical: the spinning cantilever with a tip mass (the tip mass's
/// centrifugal pull `m Ω² L` is a load transmitted at the tip node), given
/// as SID invariants or nodal data whose nodes carry the beam's
/// `second_order` (`−x̂_i G_n`): `modes` about the steady spin (λ = 0, 2,
/// 4, 8, 12 rad/s) gives the stiffened beam model's frequencies (the
/// beam's node foreshortening, eq. (10.9)), all 20, to 1e-10 relative (the
/// same Lagrangian, linearized by the same central differences; round-off
/// ~1e-13 of the forces over the step). Without `second_order` the tip
/// mass's pull does not stiffen the SID body: its oscillatory frequencies
/// differ from the beam's by more than 1 % at λ = 8 (measured and printed,
/// with the number of oscillatory modes: a mode that the missing
/// stiffening leaves statically unstable has a real eigenvalue and is not
/// listed, so the sorted lists may then pair different modes).
#[test]
fn spinning_cantilever_with_tip_mass_has_the_beams_frequencies() {
    let s = spinning_with_tip_mass();
    let (beam, sid, nodal, bare) = (
        build(&s),
        build(&as_sid(&s, 1, true)),
        build(&as_nodal(&s, 1)),
        build(&as_sid(&s, 1, false)),
    );
    let mut worst = 0.0f64;
    for lam in [0.0, 2.0, 4.0, 8.0, 12.0] {
        let fb = freqs(&beam, lam);
        for m in [&sid, &nodal] {
            let fo = freqs(m, lam);
            assert_eq!(fb.len(), fo.len(), "λ = {lam}");
            for (a, b) in fb.iter().zip(&fo) {
                worst = worst.max((a - b).abs() / a);
            }
        }
        if lam == 8.0 {
            let fl = freqs(&bare, lam);
            let d = fb
                .iter()
                .zip(&fl)
                .map(|(a, b)| (a - b).abs() / a)
                .fold(0.0, f64::max);
            println!(
                "λ = 8: lowest beam {:.6} Hz ({} oscillatory modes), without second_order {:.6} Hz ({}); largest relative difference {d:.3e}",
                fb[0], fb.len(), fl[0], fl.len()
            );
            assert!(d > 1e-2, "{d:e}");
        }
    }
    println!("worst relative frequency difference (SID, nodal) vs beam {worst:.2e}");
    assert!(worst < 1e-10, "{worst:e}");
}

// ---- bad node data ---------------------------------------------------------

/// A nodal body of two modes with load cases (`gs = false`: without), node
/// `a` carrying `so` as its `second_order`.
fn nodal_model(so: &str, gs: bool) -> String {
    let i2 = "[[1.0, 0.1], [0.1, 2.0]]";
    let g = if gs {
        format!(
            ", geometric_stiffness = {{ translation = [{i2}, {i2}, {i2}], linear = [[{i2}, {i2}, {i2}], [{i2}, {i2}, {i2}], [{i2}, {i2}, {i2}]] }}"
        )
    } else {
        String::new()
    };
    format!(
        r#"
name = "so_errors"
[[body]]
name = "hub"
parent = "ground"
mass = 10.0
inertia = [1.0, 1.0, 1.0]
[body.joint]
type = "revolute"
axis = [0.0, 0.0, 1.0]
[[body]]
name = "panel"
parent = "hub"
mass = 0.0
inertia = [0.0, 0.0, 0.0]
[body.joint]
type = "fixed"
[body.flex]
nodal = {{ nodes = [
  {{ name = "root", position = [0.0, 0.0, 0.0] }},
  {{ name = "a", position = [1.0, 0.0, 0.0], mass = 2.0, second_order = {so} }},
  {{ name = "b", position = [2.0, 0.0, 0.0], mass = 1.0 }},
], modes = [
  {{ frequency = 1.0, phi = [[0.0, 0.0, 0.0], [0.0, 0.3, 0.0], [0.0, 1.0, 0.0]] }},
  {{ frequency = 3.0, phi = [[0.0, 0.0, 0.0], [0.0, 0.0, 0.4], [0.0, 0.0, 1.0]] }},
]{g} }}
"#
    )
}

/// The error of `text`: one line naming the file `<so>`, at `path`,
/// containing "expected" and each of `parts`.
fn assert_error(text: &str, path: &str, parts: &[&str]) {
    let e = Model::from_str(text, Format::Toml, "<so>").expect_err("must be rejected");
    let line = e.to_string();
    println!("{line}");
    assert!(line.starts_with("<so>: "), "{line}");
    assert!(!line.contains('\n'), "{line}");
    assert_eq!(e.path, path, "{line}");
    assert!(line.contains("expected"), "{line}");
    for p in parts {
        assert!(line.contains(p), "{line:?} lacks {p:?}");
    }
}

const I2: &str = "[[1.0, 0.1], [0.1, 2.0]]";

/// (d) A good `second_order` loads (symmetrised: an asymmetry of 1e-12
/// relative is accepted and removed); counts, sizes, finiteness, symmetry
/// and the need for `geometric_stiffness` are checked, each error at the
/// field.
#[test]
fn nodal_second_order_is_validated() {
    let near = "[[1.0, 0.1], [0.100000000001, 2.0]]";
    let m = Model::from_str(
        &nodal_model(&format!("[{I2}, {near}, {I2}]"), true),
        Format::Toml,
        "<so>",
    )
    .unwrap();
    let f = m.bodies[1].flex.as_ref().unwrap();
    match f.nodes[1].fs.as_ref().unwrap() {
        SecondOrder::General(g) => {
            assert_eq!(g[1][(0, 1)], g[1][(1, 0)]);
            assert!((g[1][(0, 1)] - 0.1000000000005).abs() < 1e-15);
        }
        SecondOrder::Axis(_) => panic!("a general node term"),
    }
    // The node's own particle keeps ρ = p + Φη (its stiffening is the
    // body's load cases).
    assert!(f.particles.iter().all(|p| p.fs.is_none()));
    let p = "body[1].flex.nodal.nodes[1].second_order";
    assert_error(
        &nodal_model(&format!("[{I2}, {I2}]"), true),
        p,
        &["3 matrices", "found 2"],
    );
    assert_error(
        &nodal_model(&format!("[{I2}, [[1.0, 0.1]], {I2}]"), true),
        &format!("{p}[1]"),
        &["one row per mode", "2 modes", "found 1"],
    );
    assert_error(
        &nodal_model(&format!("[{I2}, {I2}, [[1.0, 0.1], [0.1]]]"), true),
        &format!("{p}[2][1]"),
        &["one value per mode", "found 1"],
    );
    assert_error(
        &nodal_model(&format!("[{I2}, {I2}, [[1.0, nan], [nan, 2.0]]]"), true),
        &format!("{p}[2][0]"),
        &["finite", "NaN"],
    );
    assert_error(
        &nodal_model(&format!("[[[1.0, 0.1], [0.3, 2.0]], {I2}, {I2}]"), true),
        &format!("{p}[0]"),
        &["symmetric matrix", "0.3"],
    );
    assert_error(
        &nodal_model(&format!("[{I2}, {I2}, {I2}]"), false),
        p,
        &[
            "geometric stiffness per unit load",
            "nodal.geometric_stiffness",
        ],
    );
}

/// (d) In a SID file: `second_order` together with `foreshortening` on a
/// node, a bad count, and `second_order` without `geometric_stiffness`
/// are refused; each error names the model file, `sid_file`, the SID file
/// and the field in it.
#[test]
fn bad_second_order_in_a_sid_file_names_the_file_and_field() {
    let s = spec_from_str(&interface_text(false));
    let fb = flex_body(&s, 1);
    let good = serde_json::to_value(sid_spec(&fb)).unwrap();
    let so = serde_json::to_value(beam_second_order(&fb, 2).unwrap()).unwrap();
    let strip = |v: &mut serde_json::Value| {
        v.as_object_mut().unwrap().remove("foreshortening_axis");
        for n in v["nodes"].as_array_mut().unwrap() {
            n.as_object_mut().unwrap().remove("foreshortening");
        }
    };
    let cases: Vec<(&str, &str, serde_json::Value)> = vec![
        (
            "nodes[2].second_order",
            "either foreshortening or second_order",
            {
                let mut v = good.clone();
                v["nodes"][2]["second_order"] = so.clone();
                v
            },
        ),
        ("nodes[2].second_order", "3 matrices", {
            let mut v = good.clone();
            strip(&mut v);
            v["nodes"][2]["second_order"] = serde_json::json!([so[0], so[1]]);
            v
        }),
        (
            "nodes[2].second_order",
            "geometric stiffness per unit load",
            {
                let mut v = good.clone();
                strip(&mut v);
                v.as_object_mut().unwrap().remove("geometric_stiffness");
                v["nodes"][2]["second_order"] = so.clone();
                v
            },
        ),
    ];
    let text = interface_text(false);
    let start = text.find("beam = {").unwrap();
    let end = start + text[start..].find('\n').unwrap();
    for (at, part, v) in cases {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("beam.json"), v.to_string()).unwrap();
        let m = dir.path().join("m.toml");
        let t = format!("{}sid_file = \"beam.json\"{}", &text[..start], &text[end..]);
        std::fs::write(&m, t).unwrap();
        let e = Model::from_file(&m).expect_err(at);
        let line = e.to_string();
        println!("{line}");
        assert_eq!(e.file, m.display().to_string(), "{line}");
        assert_eq!(e.path, "body[1].flex.sid_file", "{line}");
        assert!(
            line.contains(&format!("beam.json\" at {at}: expected")),
            "{line}"
        );
        assert!(line.contains(part), "{line:?} lacks {part:?}");
    }
}
