//! Geometric stiffening of SID and nodal bodies from their geometric
//! stiffness per unit load (docs/derivation.md eq. (10.14)–(10.18)).
//!
//! A stiffened beam exported by `gyroflex invariants` (its 12 load cases
//! computed from its own foreshortening, eq. (10.18)) and re-read as SID
//! invariants, or as nodal data (its particles as nodes, with the same
//! load cases), has the same Lagrangian as the beam to round-off: the
//! field points of eq. (10.17) carry exactly the particles' second-order
//! terms. So the three bodies must give the same accelerations at random
//! states, the same spin-up trajectory and the same rotating-beam
//! frequencies; a SID body without them diverges; energy and momentum of a
//! free-floating spinning body with a stiffened SID appendage are
//! conserved; the recursive formulation agrees for the nodal and the SID
//! body, and its spin-up through the SID file equals its beam's; and bad
//! load cases are refused with one-line errors.

mod common;
use common::*;
use gyroflex::analysis::modes::modal_analysis;
use gyroflex::dynamics;
use gyroflex::flex::body::FlexBody;
use gyroflex::model::flex_build::build_flex;
use gyroflex::model::geometric_stiffness::geometric_stiffness_spec;
use gyroflex::model::schema::{FlexSpec, ModeSpec, ModelFile, NodalSpec, NodeSpec};
use gyroflex::model::sid::sid_spec;
use gyroflex::model::{load::Format, Model};
use gyroflex::recursive;
use gyroflex::simulation::{Engine, Simulation};
use gyroflex::system::{quantities_at, Inputs, StateLayout};
use nalgebra::Vector3;

/// The flexible data of body `i` of `s`, built.
fn flex_body(s: &ModelFile, i: usize) -> FlexBody {
    let b = &s.bodies[i];
    let hinge = Vector3::from(b.joint.child_frame.position);
    build_flex(&format!("body[{i}]"), b.flex.as_ref().unwrap(), &hinge).unwrap()
}

/// `s` with body `i`'s beam replaced by its SID invariants with its load
/// cases (`gyroflex invariants`' data, eq. (10.18)); `stiffened` sets
/// `geometric_stiffening` (`None`: the default, on with load cases).
fn as_sid(s: &ModelFile, i: usize, stiffened: Option<bool>) -> ModelFile {
    let fb = flex_body(s, i);
    let mut out = s.clone();
    let f = out.bodies[i].flex.as_mut().unwrap();
    let sid = sid_spec(&fb);
    assert!(
        sid.geometric_stiffness.is_some(),
        "a stiffened beam exports its load cases"
    );
    f.sid = Some(sid);
    f.beam = None;
    f.geometric_stiffening = stiffened;
    out
}

/// `s` with body `i`'s beam replaced by nodal data: its nodes (massless)
/// and particles as nodes, its (diagonal) modal stiffness, and the load
/// cases of its foreshortening (eq. (10.18)).
fn as_nodal(s: &ModelFile, i: usize) -> ModelFile {
    let fb = flex_body(s, i);
    let nm = fb.n_modes;
    let mut nodes = Vec::new();
    let mut phi: Vec<Vec<[f64; 3]>> = vec![Vec::new(); nm];
    let mut psi: Vec<Vec<[f64; 3]>> = vec![Vec::new(); nm];
    let arr = |v: &Vector3<f64>| [v.x, v.y, v.z];
    for n in &fb.nodes {
        nodes.push(NodeSpec {
            name: n.name.clone(),
            position: arr(&n.r_NB_B),
            mass: 0.0,
            inertia: [0.0; 3],
            inertia_products: [0.0; 3],
            second_order: None,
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
        .map(|m| {
            for n in 0..nm {
                assert!(m == n || fb.stiffness[(m, n)] == 0.0, "beam K is diagonal");
            }
            ModeSpec {
                frequency: None,
                stiffness: Some(fb.stiffness[(m, m)]),
                phi: phi[m].clone(),
                psi: Some(psi[m].clone()),
            }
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
/// revolute hinge, the beam's axis oblique in its frame, gravity on: every
/// load of the field (gravity, translational, Euler and centrifugal
/// accelerations of the body frame, eq. (10.16)) is exercised.
fn floating_beam(gravity: bool) -> ModelFile {
    spec_from_str(&floating_beam_text(gravity))
}

fn floating_beam_text(gravity: bool) -> String {
    let g = if gravity {
        "[0.4, -9.81, 1.3]"
    } else {
        "[0.0, 0.0, 0.0]"
    };
    format!(
        r#"
name = "floating_beam"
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
[body.joint]
type = "revolute"
axis = [0.0, 0.0, 1.0]
parent_frame = {{ position = [0.5, 0.2, 0.0] }}
u0 = [0.3]
[body.flex]
beam = {{ length = 3.0, EI_y = 900.0, EI_z = 600.0, EA = 1.0e7, GJ = 400.0, mass_per_length = 1.5, polar_inertia_per_length = 1.0e-3, elements = 6, modes = 5, axis = [0.6, 0.8, 0.0], y_axis = [-0.8, 0.6, 0.0], point_masses = [{{ position = 3.0, mass = 0.8, inertia = [0.01, 0.02, 0.02] }}] }}
eta0 = [0.02, -0.01, 0.015, 0.005, -0.01]
sensors = ["tip"]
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
"#
    )
}

/// Random state of `m` with the modal coordinates scaled to ±0.05 (the
/// stiffening's validity, docs/derivation.md (10.13)).
fn state(m: &Model, rng: &mut Rng) -> Vec<f64> {
    let mut x = random_state(m, rng, 300.0);
    for b in &m.bodies {
        if let Some(f) = &b.flex {
            for v in &mut x[f.q_offset..f.q_offset + f.n_modes] {
                *v *= 0.05;
            }
        }
    }
    x
}

fn inf(v: impl IntoIterator<Item = f64>) -> f64 {
    v.into_iter().fold(0.0, |a, b| a.max(b.abs()))
}

/// The beam, its SID export and its nodal export give the same state
/// accelerations at 50 random states (global formulation), and the recursive
/// formulation gives it for the nodal body, the SID body (docs/recursive.md
/// (R36)–(R38) with the field points) and the beam. Tolerance
/// 1e-11 relative: the three are the same Lagrangian written with
/// different sums (particle by particle, or the mass moments of
/// eq. (10.15) on four field points), so they differ by round-off of the
/// mass-matrix solve, O(κ ε) with κ(M) ~ 1e3 here, as in
/// tests/recursive_agreement.rs. The stiffening matters at these states:
/// the SID body without it differs by > 1e-6 (measured and asserted).
#[test]
fn beam_sid_and_nodal_agree_at_random_states_in_both_formulations() {
    let s = floating_beam(true);
    let beam = build(&s);
    let sid = build(&as_sid(&s, 1, None));
    let nodal = build(&as_nodal(&s, 1));
    let linear = build(&as_sid(&s, 1, Some(false)));
    assert!(sid.bodies[1].flex.as_ref().unwrap().geometric_stiffening);
    assert!(nodal.bodies[1].flex.as_ref().unwrap().geometric_stiffening);
    let mut rng = Rng::new(7);
    let inp = Inputs::new(&beam);
    let (mut e_sid, mut e_nodal, mut e_rec, mut e_rec_beam) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    let mut e_lin = f64::INFINITY;
    let mut ws: Vec<dynamics::Workspace> = [&beam, &sid, &nodal, &linear]
        .map(dynamics::Workspace::new)
        .into();
    let mut rws = recursive::Workspace::new(&nodal);
    let mut rws_b = recursive::Workspace::new(&beam);
    let mut rws_s = recursive::Workspace::new(&sid);
    let mut e_rec_sid = 0.0f64;
    for _ in 0..50 {
        let x = state(&beam, &mut rng);
        for (w, m) in ws.iter_mut().zip([&beam, &sid, &nodal, &linear]) {
            dynamics::accelerations(m, w, &x, &inp).unwrap();
        }
        recursive::accelerations(&nodal, &mut rws, &x, &inp).unwrap();
        recursive::accelerations(&beam, &mut rws_b, &x, &inp).unwrap();
        recursive::accelerations(&sid, &mut rws_s, &x, &inp).unwrap();
        let db = &ws[0].zdot;
        let scale = inf(db.iter().copied());
        let diff = |o: &[f64]| inf(db.iter().zip(o).map(|(a, b)| a - b)) / scale;
        e_sid = e_sid.max(diff(&ws[1].zdot));
        e_nodal = e_nodal.max(diff(&ws[2].zdot));
        e_lin = e_lin.min(diff(&ws[3].zdot));
        e_rec = e_rec.max(diff(&rws.zdot));
        e_rec_beam = e_rec_beam.max(diff(&rws_b.zdot));
        e_rec_sid = e_rec_sid.max(diff(&rws_s.zdot));
    }
    println!(
        "max rel Δẋ: SID {e_sid:.2e}, nodal {e_nodal:.2e}, recursive nodal {e_rec:.2e}, recursive beam {e_rec_beam:.2e}, recursive SID {e_rec_sid:.2e}; SID without stiffening ≥ {e_lin:.2e}"
    );
    assert!(e_rec_sid < 1e-11, "recursive SID: {e_rec_sid:e}");
    assert!(e_sid < 1e-11, "SID: {e_sid:e}");
    assert!(e_nodal < 1e-11, "nodal: {e_nodal:e}");
    assert!(e_rec < 1e-11, "recursive nodal: {e_rec:e}");
    assert!(e_rec_beam < 1e-11, "recursive beam: {e_rec_beam:e}");
    assert!(e_lin > 1e-6, "the stiffening is exercised: {e_lin:e}");
}

/// The modal coordinates of body `j` sampled every 0.1 s to `t_end`, or
/// the time the run failed or diverged (|η| > 50, tip deflections of tens
/// of metres on the 10 m beam).
fn eta_history(m: Model, engine: Engine, j: usize, t_end: f64) -> (Vec<Vec<f64>>, Option<f64>) {
    let f = m.bodies[j].flex.clone().unwrap();
    let mut sim = Simulation::with_engine(m, engine);
    let mut out = Vec::new();
    let n = (t_end / 0.1).round() as usize;
    for k in 1..=n {
        let t = k as f64 * 0.1;
        if sim.advance_to(t).is_err() {
            return (out, Some(t));
        }
        let eta = sim.state().x[f.q_offset..f.q_offset + f.n_modes].to_vec();
        if eta.iter().any(|v| !v.is_finite() || v.abs() > 50.0) {
            return (out, Some(t));
        }
        out.push(eta);
    }
    (out, None)
}

/// Largest difference of two histories relative to the first's peak.
fn history_diff(a: &[Vec<f64>], b: &[Vec<f64>]) -> f64 {
    let peak = inf(a.iter().flatten().copied());
    let d = inf(a
        .iter()
        .flatten()
        .zip(b.iter().flatten())
        .map(|(x, y)| x - y));
    d / peak
}

/// The Kane–Ryan–Banerjee spin-up (`models/spin_up.toml`: 6 rad/s, above
/// the first bending frequency, hub angle prescribed) with the beam
/// exported by `gyroflex invariants` and re-read from its SID file, and as
/// nodal data with its load cases: the 30 s history of all four modal
/// coordinates equals the beam body's to 1e-9 of its peak (the same
/// Lagrangian, eq. (10.17): the right-hand sides differ by round-off,
/// ~1e-13 relative, which the adaptive DOPRI5 at rtol 1e-9 carries along
/// without amplification over 300 outputs; measured below). The SID file
/// read with `geometric_stiffening = false` is the linear model, which
/// diverges (|η| > 50 before 30 s), as the beam without stiffening does
/// (tests/spin_up.rs). The same holds in the recursion (docs/recursive.md
/// (R36)–(R38)): its SID-file history equals its beam's to 1e-9 of the
/// peak, and its linear SID body diverges.
#[test]
fn spin_up_through_sid_file_and_nodal_data_reproduces_the_stiffened_beam() {
    let dir = tempfile::tempdir().unwrap();
    let src = models_dir().join("spin_up.toml");
    let json = dir.path().join("beam_sid.json");
    let msg = gyroflex::cli::invariants::run(&src, "beam", &json).unwrap();
    assert!(msg.contains("geometric stiffness per unit load"), "{msg}");
    let text = std::fs::read_to_string(&src).unwrap();
    let start = text.find("beam = {").unwrap();
    let end = start + text[start..].find('\n').unwrap();
    let sid_text = format!(
        "{}sid_file = \"beam_sid.json\"{}",
        &text[..start],
        &text[end..]
    );
    let sid_path = dir.path().join("spin_up_sid.toml");
    std::fs::write(&sid_path, &sid_text).unwrap();
    let lin_path = dir.path().join("spin_up_sid_linear.toml");
    std::fs::write(
        &lin_path,
        sid_text.replace(
            "geometric_stiffening = true",
            "geometric_stiffening = false",
        ),
    )
    .unwrap();
    let beam = Model::from_file(&src).unwrap();
    let sid = Model::from_file(&sid_path).unwrap();
    let nodal = build(&as_nodal(&spec(&src), 1));
    let lin = Model::from_file(&lin_path).unwrap();
    let t_end = 30.0;
    let (hb, fb) = eta_history(beam.clone(), Engine::global(&beam), 1, t_end);
    let (hs, fs) = eta_history(sid.clone(), Engine::global(&sid), 1, t_end);
    let (hn, fnod) = eta_history(nodal.clone(), Engine::global(&nodal), 1, t_end);
    let (hr, fr) = eta_history(nodal.clone(), Engine::recursive(&nodal).unwrap(), 1, t_end);
    let (hrb, frb) = eta_history(beam.clone(), Engine::recursive(&beam).unwrap(), 1, t_end);
    let (hrs, frs) = eta_history(sid.clone(), Engine::recursive(&sid).unwrap(), 1, t_end);
    let (_, fl) = eta_history(lin.clone(), Engine::global(&lin), 1, t_end);
    let (_, frl) = eta_history(lin.clone(), Engine::recursive(&lin).unwrap(), 1, t_end);
    assert_eq!((fb, fs, fnod, fr), (None, None, None, None));
    assert_eq!((frb, frs), (None, None));
    // The recursion: the SID file against the beam, both recursive.
    let drs = history_diff(&hrb, &hrs);
    println!("spin-up 30 s in the recursion: SID file {drs:.2e} of the beam's peak; linear SID diverged at {frl:?} s");
    assert!(drs < 1e-9, "{drs:e}");
    assert!(
        frl.is_some_and(|t| t < t_end),
        "the linear SID body must diverge in the recursion"
    );
    let (ds, dn, dr) = (
        history_diff(&hb, &hs),
        history_diff(&hb, &hn),
        history_diff(&hb, &hr),
    );
    let peak = inf(hb.iter().flatten().copied());
    println!(
        "spin-up 30 s, peak |η| {peak:.4}: SID file {ds:.2e}, nodal {dn:.2e}, nodal recursive {dr:.2e} of the peak; linear SID diverged at {fl:?} s"
    );
    assert!(ds < 1e-9 && dn < 1e-9 && dr < 1e-9, "{ds:e} {dn:e} {dr:e}");
    assert!(
        fl.is_some_and(|t| t < t_end),
        "the linear SID body must diverge"
    );
}

/// The rotating cantilever of tests/rotating_beam.rs, 20 elements and 20
/// modes ([`common::spinning_beam_toml`]).
fn spinning_beam_text() -> String {
    spinning_beam_toml(20)
}

fn spinning_beam() -> ModelFile {
    spec_from_str(&spinning_beam_text())
}

/// `modes` about the steadily spinning state (nondimensional spin λ = 0 …
/// 12) gives the SID body (the beam exported with its load cases) the
/// beam body's frequencies, all 20, to 1e-10 relative (measured ~2e-14): the same Lagrangian
/// (eq. (10.17)), linearized by the same Richardson-extrapolated central
/// differences of `Q_nl` (docs/analysis.md §2), whose round-off (~1e-12 of
/// the forces, divided by the step) is what separates them. The beam's
/// frequencies match the series solution of the rotating Euler–Bernoulli
/// beam to 1e-4 (tests/rotating_beam.rs); the flapwise ones rise with λ
/// (the stiffening acts). Without the load cases (the linear SID body) the
/// flapwise bending, which the in-plane centrifugal field does not soften,
/// keeps its frequency at rest (to 1e-6, λ = 4), while the stiffened
/// body's lowest frequency (now the chordwise one, `ω_c² = ω_f² − Ω²`) is
/// above it by > 5 %.
#[test]
fn rotating_beam_frequencies_of_the_sid_body_equal_the_beams() {
    let s = spinning_beam();
    let (beam, sid, lin) = (
        build(&s),
        build(&as_sid(&s, 1, None)),
        build(&as_sid(&s, 1, Some(false))),
    );
    let freqs = |m: &Model, lam: f64| {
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
    };
    let mut worst = 0.0f64;
    let rest = freqs(&sid, 0.0)[0];
    for lam in [0.0, 2.0, 4.0, 8.0, 12.0] {
        let (fb, fs) = (freqs(&beam, lam), freqs(&sid, lam));
        assert_eq!(fb.len(), fs.len(), "λ = {lam}");
        for (a, b) in fb.iter().zip(&fs) {
            worst = worst.max((a - b).abs() / a);
        }
        if lam == 4.0 {
            let fl = freqs(&lin, lam);
            println!(
                "λ = 4: lowest SID {:.6} Hz, linear SID {:.6} Hz, at rest {rest:.6} Hz",
                fs[0], fl[0]
            );
            assert!((fl[0] - rest).abs() < 1e-6 * rest, "{} vs {rest}", fl[0]);
            assert!(fs[0] > 1.05 * rest, "{} vs {rest}", fs[0]);
        }
    }
    println!("worst relative frequency difference SID vs beam {worst:.2e}");
    assert!(worst < 1e-10, "{worst:e}");
}

/// Largest relative drifts of |H|, p and E over `t_end` (as
/// tests/physics_conservation.rs), sampled every 0.5 s, and the history of
/// the appendage's modal coordinates.
fn conservation(mut sim: Simulation, t_end: f64) -> ((f64, f64, f64), Vec<Vec<f64>>) {
    let f = sim.model.bodies[1].flex.clone().unwrap();
    let q0 = sim.quantities().unwrap();
    let h_scale = q0.h_N.norm();
    let p_scale = q0.p_N.norm().max(1e-3 * h_scale);
    let e_scale = q0.kinetic.abs() + q0.potential.abs();
    let (mut dh, mut dp, mut de) = (0.0f64, 0.0f64, 0.0f64);
    let mut hist = Vec::new();
    for k in 1..=(t_end / 0.5).round() as usize {
        sim.advance_to(k as f64 * 0.5).unwrap();
        let q = sim.quantities().unwrap();
        dh = dh.max((q.h_N - q0.h_N).norm() / h_scale);
        dp = dp.max((q.p_N - q0.p_N).norm() / p_scale);
        de = de.max((q.energy() - q0.energy()).abs() / e_scale);
        hist.push(sim.state().x[f.q_offset..f.q_offset + f.n_modes].to_vec());
    }
    ((dh, dp, de), hist)
}

/// Torque-free, undamped, without gravity: a free-floating hub spinning at
/// 2 rad/s with a VSCMG (300 rad/s) and the stiffened SID appendage (the
/// exported oblique beam with a tip mass, hinged and swinging), and the
/// same with the nodal export and with the SID body through the recursive
/// formulation, conserve
/// angular and linear momentum and energy to 1e-10 over 10 s with DOPRI5 at
/// rtol = atol = 1e-12 (the bound and argument of
/// tests/physics_conservation.rs; the observers add the field points'
/// `Ṙ·Ḋ`, `−g·D`, `Ḋ` and angular-momentum terms, eq. (10.19)). The
/// stiffening is exercised: the modal history differs from the linear SID
/// body's by > 1e-3 of its peak.
#[test]
fn spinning_free_floating_body_with_stiffened_sid_appendage_conserves_momentum_and_energy() {
    let s = with_dopri(torque_free(floating_beam(false)), 1e-12, 1e-12);
    let sid = build(&as_sid(&s, 1, None));
    let nodal = build(&as_nodal(&s, 1));
    let lin = build(&as_sid(&s, 1, Some(false)));
    let t_end = 10.0;
    let global = Simulation::with_engine(sid.clone(), Engine::global(&sid));
    let (ds, hs) = conservation(global, t_end);
    let rec = Simulation::with_engine(nodal.clone(), Engine::recursive(&nodal).unwrap());
    let (dn, hn) = conservation(rec, t_end);
    let rec_sid = Simulation::with_engine(sid.clone(), Engine::recursive(&sid).unwrap());
    let (dr, hr) = conservation(rec_sid, t_end);
    println!(
        "SID (recursive): dH {:.2e} dp {:.2e} dE {:.2e}",
        dr.0, dr.1, dr.2
    );
    let (_, hl) = conservation(Simulation::new(lin), t_end);
    println!(
        "SID (global): dH {:.2e} dp {:.2e} dE {:.2e}",
        ds.0, ds.1, ds.2
    );
    println!(
        "nodal (recursive): dH {:.2e} dp {:.2e} dE {:.2e}",
        dn.0, dn.1, dn.2
    );
    for (label, d) in [("SID", ds), ("nodal", dn), ("SID recursive", dr)] {
        assert!(d.0 < 1e-10, "{label}: angular momentum drift {:e}", d.0);
        assert!(d.1 < 1e-10, "{label}: linear momentum drift {:e}", d.1);
        assert!(d.2 < 1e-10, "{label}: energy drift {:e}", d.2);
    }
    let (d_sn, d_lin) = (history_diff(&hs, &hn), history_diff(&hs, &hl));
    let d_sr = history_diff(&hs, &hr);
    println!("modal history: nodal vs SID {d_sn:.2e}, SID recursive vs global {d_sr:.2e}, linear vs stiffened {d_lin:.2e}");
    assert!(d_lin > 1e-3, "{d_lin:e}");
    assert!(d_sn < 1e-8, "{d_sn:e}");
    assert!(d_sr < 1e-8, "{d_sr:e}");
}

// ---- bad geometric stiffness ----------------------------------------------

/// A nodal body of two modes whose `[body.flex]` ends with `extra` and whose
/// nodal data end with `gs` (e.g. `, geometric_stiffness = {…}`).
fn nodal_model(gs: &str, extra: &str) -> String {
    format!(
        r#"
name = "gs_errors"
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
{extra}
nodal = {{ nodes = [
  {{ name = "root", position = [0.0, 0.0, 0.0] }},
  {{ name = "a", position = [1.0, 0.0, 0.0], mass = 2.0 }},
  {{ name = "b", position = [2.0, 0.0, 0.0], mass = 1.0 }},
], modes = [
  {{ frequency = 1.0, phi = [[0.0, 0.0, 0.0], [0.0, 0.3, 0.0], [0.0, 1.0, 0.0]] }},
  {{ frequency = 3.0, phi = [[0.0, 0.0, 0.0], [0.0, 0.0, 0.4], [0.0, 0.0, 1.0]] }},
]{gs} }}
"#
    )
}

const I2: &str = "[[1.0, 0.1], [0.1, 2.0]]";

/// `translation` and `linear` with `t` and `l` in place of their matrices.
fn gs(t: [&str; 3], l: [[&str; 3]; 3]) -> String {
    let rows: Vec<String> = l.iter().map(|r| format!("[{}]", r.join(", "))).collect();
    format!(
        ", geometric_stiffness = {{ translation = [{}], linear = [{}] }}",
        t.join(", "),
        rows.join(", ")
    )
}

fn good_gs() -> String {
    gs([I2; 3], [[I2; 3]; 3])
}

/// The error of `text`: one line naming the file `<gs>`, at `path`,
/// containing "expected" and each of `parts`.
fn assert_error(text: &str, path: &str, parts: &[&str]) {
    let e = Model::from_str(text, Format::Toml, "<gs>").expect_err("must be rejected");
    let line = e.to_string();
    assert!(line.starts_with("<gs>: "), "{line}");
    assert!(!line.contains('\n'), "{line}");
    assert_eq!(e.path, path, "{line}");
    assert!(line.contains("expected"), "{line}");
    for p in parts {
        assert!(line.contains(p), "{line:?} lacks {p:?}");
    }
}

#[test]
fn good_geometric_stiffness_loads_and_stiffens_by_default() {
    let m = Model::from_str(&nodal_model(&good_gs(), ""), Format::Toml, "<gs>").unwrap();
    let f = m.bodies[1].flex.as_ref().unwrap();
    assert!(f.geometric_stiffening && f.field.is_some());
    let m = Model::from_str(
        &nodal_model(&good_gs(), "geometric_stiffening = false"),
        Format::Toml,
        "<gs>",
    )
    .unwrap();
    assert!(!m.bodies[1].flex.as_ref().unwrap().geometric_stiffening);
}

#[test]
fn stiffening_without_geometric_stiffness_is_refused() {
    assert_error(
        &nodal_model("", "geometric_stiffening = true"),
        "body[1].flex.geometric_stiffening",
        &["nodal.geometric_stiffness", "found true"],
    );
}

#[test]
fn geometric_stiffness_counts_are_checked() {
    let p = "body[1].flex.nodal.geometric_stiffness";
    assert_error(
        &nodal_model(&gs([I2, I2, ""], [[I2; 3]; 3]).replace(", ]", "]"), ""),
        &format!("{p}.translation"),
        &["3 matrices", "found 2"],
    );
    let two_rows =
        gs([I2; 3], [[I2; 3]; 3]).replace(&format!("linear = [[{I2}, {I2}, {I2}], "), "linear = [");
    assert_error(
        &nodal_model(&two_rows, ""),
        &format!("{p}.linear"),
        &["3 rows of 3 matrices", "found 2 rows"],
    );
    let short = gs([I2; 3], [[I2; 3], [I2, I2, "[[1.0, 0.1]]"], [I2; 3]]);
    assert_error(
        &nodal_model(&short, ""),
        &format!("{p}.linear[1][2]"),
        &["one row per mode", "2 modes", "found 1"],
    );
    let narrow = gs(["[[1.0], [0.1]]", I2, I2], [[I2; 3]; 3]);
    assert_error(
        &nodal_model(&narrow, ""),
        &format!("{p}.translation[0][0]"),
        &["one value per mode", "found 1"],
    );
}

#[test]
fn geometric_stiffness_symmetry_and_finiteness_are_checked() {
    let p = "body[1].flex.nodal.geometric_stiffness";
    let asym = gs([I2, "[[1.0, 0.1], [0.3, 2.0]]", I2], [[I2; 3]; 3]);
    assert_error(
        &nodal_model(&asym, ""),
        &format!("{p}.translation[1]"),
        &["symmetric matrix", "0.3"],
    );
    let nan = gs(
        [I2; 3],
        [[I2; 3], [I2; 3], [I2, "[[1.0, nan], [nan, 2.0]]", I2]],
    );
    assert_error(
        &nodal_model(&nan, ""),
        &format!("{p}.linear[2][1][0]"),
        &["finite", "NaN"],
    );
}

/// In a SID file: the error names the model file, the `sid_file` field,
/// the SID file and the field in it.
#[test]
fn bad_geometric_stiffness_in_a_sid_file_names_the_file_and_field() {
    let dir = tempfile::tempdir().unwrap();
    let s = spinning_beam();
    let mut v = serde_json::to_value(sid_spec(&flex_body(&s, 1))).unwrap();
    v["geometric_stiffness"]["linear"][0][1][3][4] = 7.5.into();
    std::fs::write(dir.path().join("beam.json"), v.to_string()).unwrap();
    let text = spinning_beam_text();
    let start = text.find("beam = {").unwrap();
    let end = start + text[start..].find('\n').unwrap();
    let text = format!("{}sid_file = \"beam.json\"{}", &text[..start], &text[end..]);
    let m = dir.path().join("m.toml");
    std::fs::write(&m, text).unwrap();
    let e = Model::from_file(&m).expect_err("asymmetric load case");
    let line = e.to_string();
    assert_eq!(e.file, m.display().to_string(), "{line}");
    assert_eq!(e.path, "body[1].flex.sid_file", "{line}");
    assert!(line.contains("beam.json"), "{line}");
    assert!(line.contains("geometric_stiffness.linear[0][1]"), "{line}");
    assert!(line.contains("symmetric"), "{line}");
    println!("{line}");
}

/// A stiffened beam in invariant form (`FlexBody::in_invariant_form`: its
/// particles as modal invariants, their foreshortening as load cases and
/// field points, eq. (10.17)–(10.18)), in `models/tree8_flexible.toml` with
/// gravity: its beams carry a prismatic hinge at a tip node, a spherical
/// one at a mid node and VSCMGs on nodes (interface loads, which the nodes'
/// own foreshortening kinematics transmit, and device masses among the
/// particles with their node's foreshortening). At 50 random states the
/// accelerations equal the particle path's to 1e-11 relative, and momenta
/// and energies to 1e-12 (the round-off arguments of
/// tests/recursive_agreement.rs and tests/sid_invariants.rs), so a
/// stiffened beam may take the invariants path.
#[test]
fn stiffened_beams_in_invariant_form_equal_their_particles() {
    let mut s = spec_named("tree8_flexible");
    s.gravity = [0.4, -9.81, 1.3];
    let a = build(&s);
    let mut b = a.clone();
    let mut n_stiff = 0;
    for body in b.bodies.iter_mut() {
        if let Some(f) = body.flex.as_mut() {
            n_stiff += usize::from(f.geometric_stiffening && f.field.is_none());
            *f = f.in_invariant_form();
            assert!(f.particles.is_empty() && f.invariants.is_some());
        }
    }
    assert!(n_stiff >= 2, "stiffened beams: {n_stiff}");
    let (mut wa, mut wb) = (dynamics::Workspace::new(&a), dynamics::Workspace::new(&b));
    let inputs = Inputs::new(&a);
    let mut rng = Rng::new(5);
    let (mut e_acc, mut e_q) = (0.0f64, 0.0f64);
    for _ in 0..50 {
        let x = state(&a, &mut rng);
        dynamics::accelerations(&a, &mut wa, &x, &inputs).unwrap();
        dynamics::accelerations(&b, &mut wb, &x, &inputs).unwrap();
        let scale = inf(wa.zdot.iter().copied());
        e_acc = e_acc.max(inf(wa.zdot.iter().zip(&wb.zdot).map(|(p, q)| p - q)) / scale);
        let (qa, qb) = (quantities_at(&wa, &a, &x), quantities_at(&wb, &b, &x));
        for e in [
            (qa.h_N - qb.h_N).norm() / qa.h_N.norm(),
            (qa.p_N - qb.p_N).norm() / qa.p_N.norm(),
            (qa.kinetic - qb.kinetic).abs() / qa.kinetic,
            (qa.potential - qb.potential).abs() / qa.potential.abs(),
        ] {
            e_q = e_q.max(e);
        }
    }
    println!("invariant form vs particles: accelerations {e_acc:.2e}, momenta/energy {e_q:.2e}");
    assert!(e_acc < 1e-11, "{e_acc:e}");
    assert!(e_q < 1e-12, "{e_q:e}");
}

/// Interface loads on a SID body: the floating beam with a rigid arm on a
/// revolute hinge at its node `n3` and a VSCMG (2 kg) on its tip node. Its
/// SID export carries the nodes' foreshortening matrices and axis
/// (eq. (10.9)), and the device's mass adds its load cases to the field
/// (eq. (10.18)), so the SID body equals the beam at 50 random states to
/// 1e-11 relative (the round-off bound above), interface loads included;
/// without the nodes' foreshortening the accelerations differ by > 1e-8
/// relative (asserted: the interface loads' stiffening is exercised).
#[test]
fn interface_loads_stiffen_a_sid_body_through_its_nodes_foreshortening() {
    let text = floating_beam_text(true)
        + r#"
[[body]]
name = "arm"
parent = "beam"
mass = 3.0
com = [0.2, 0.0, 0.0]
inertia = [0.01, 0.05, 0.05]
[body.joint]
type = "revolute"
axis = [0.0, 0.0, 1.0]
parent_node = "n3"
u0 = [0.5]
[[vscmg]]
name = "cmg_tip"
body = "beam"
node = "tip"
gimbal_axis = [0.0, 0.0, 1.0]
spin_axis = [0.6, 0.8, 0.0]
mass = 2.0
I_Gg = 0.01
I_Ws = 0.02
I_Wt = 0.01
Omega0 = 200.0
"#;
    let s = spec_from_str(&text);
    let sid_s = as_sid(&s, 1, None);
    let sid_spec_1 = sid_s.bodies[1].flex.as_ref().unwrap().sid.as_ref().unwrap();
    assert!(sid_spec_1.foreshortening_axis.is_some());
    assert!(sid_spec_1.nodes.iter().any(|n| n.foreshortening.is_some()));
    let mut bare = sid_s.clone();
    let sp = bare.bodies[1].flex.as_mut().unwrap().sid.as_mut().unwrap();
    sp.foreshortening_axis = None;
    for n in sp.nodes.iter_mut() {
        n.foreshortening = None;
    }
    let (beam, sid, bare) = (build(&s), build(&sid_s), build(&bare));
    let mut ws: Vec<dynamics::Workspace> =
        [&beam, &sid, &bare].map(dynamics::Workspace::new).into();
    let inp = Inputs::new(&beam);
    let mut rng = Rng::new(17);
    let (mut e_sid, mut e_bare) = (0.0f64, f64::INFINITY);
    for _ in 0..50 {
        let x = state(&beam, &mut rng);
        for (w, m) in ws.iter_mut().zip([&beam, &sid, &bare]) {
            dynamics::accelerations(m, w, &x, &inp).unwrap();
        }
        let db = &ws[0].zdot;
        let scale = inf(db.iter().copied());
        let diff = |o: &[f64]| inf(db.iter().zip(o).map(|(a, b)| a - b)) / scale;
        e_sid = e_sid.max(diff(&ws[1].zdot));
        e_bare = e_bare.min(diff(&ws[2].zdot));
    }
    println!("interface loads: SID with node foreshortening {e_sid:.2e}, without ≥ {e_bare:.2e}");
    assert!(e_sid < 1e-11, "{e_sid:e}");
    assert!(e_bare > 1e-8, "{e_bare:e}");
}

/// The nodes' foreshortening in a SID file: a node's matrix needs the
/// unit `foreshortening_axis` and the body's `geometric_stiffness`; the
/// axis alone is refused; each error names the SID file and the field.
#[test]
fn bad_node_foreshortening_in_a_sid_file_names_the_file_and_field() {
    let s = floating_beam(false);
    let good = serde_json::to_value(sid_spec(&flex_body(&s, 1))).unwrap();
    assert!(good["nodes"][2]["foreshortening"].is_array());
    type Edit = fn(&mut serde_json::Value);
    let cases: [(&str, &str, Edit); 4] = [
        ("foreshortening_axis", "unit vector", |v| {
            v["foreshortening_axis"] = serde_json::json!([0.6, 0.8, 0.1])
        }),
        ("foreshortening_axis", "the axis [x, y, z]", |v| {
            v.as_object_mut().unwrap().remove("foreshortening_axis");
        }),
        ("geometric_stiffness", "whose nodes foreshorten", |v| {
            v.as_object_mut().unwrap().remove("geometric_stiffness");
        }),
        (
            "foreshortening_axis",
            "nodes with a foreshortening matrix",
            |v| {
                for n in v["nodes"].as_array_mut().unwrap() {
                    n.as_object_mut().unwrap().remove("foreshortening");
                }
            },
        ),
    ];
    for (at, part, edit) in cases {
        let mut v = good.clone();
        edit(&mut v);
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("beam.json"), v.to_string()).unwrap();
        let text = floating_beam_text(false);
        let start = text.find("beam = {").unwrap();
        let end = start + text[start..].find('\n').unwrap();
        let m = dir.path().join("m.toml");
        let t = format!("{}sid_file = \"beam.json\"{}", &text[..start], &text[end..]);
        std::fs::write(&m, t).unwrap();
        let e = Model::from_file(&m).expect_err(at);
        let line = e.to_string();
        assert_eq!(e.path, "body[1].flex.sid_file", "{line}");
        assert!(
            line.contains(&format!("beam.json\" at {at}: expected")),
            "{line}"
        );
        assert!(line.contains(part), "{line:?} lacks {part:?}");
    }
}

/// The load cases that `gyroflex invariants` writes for a beam (eq. (10.18),
/// from the foreshortening of its Gauss particles) are the textbook
/// geometric (differential) stiffness of the axial force of the load case,
/// `K_σ,mn = ∫ N(x) (v_m′ v_n′ + w_m′ w_n′) dx` (eq. (10.16) with (10.12)),
/// computed here independently from the nodal values and slopes of the
/// modes (Hermite cubics, 5-point Gauss per element): for the spin-up beam
/// (root on the axis, axis x, L = 10 m, ρA = 1.2 kg/m) the uniform field
/// along the axis, `N = ρA (L − x)`, is `translation[0]`, and the linear
/// field `b = x e_x` (the centrifugal load per ω²), `N = ρA (L² − x²)/2`,
/// is `linear[0][0]`. Both integrands are polynomials that both
/// quadratures integrate exactly, so they agree to round-off (1e-12 of the
/// largest entry); the field across the axis (`translation[1]`) gives no
/// axial force and is zero.
#[test]
fn a_beams_load_cases_are_its_axial_forces_differential_stiffness() {
    let s = spec(&models_dir().join("spin_up.toml"));
    let fb = flex_body(&s, 1);
    let gs = geometric_stiffness_spec(&fb).unwrap();
    let (l, rho_a, ne, nm) = (10.0, 1.2, 10usize, fb.n_modes);
    let node = |k: usize| &fb.nodes[fb.node_index(&format!("n{k}")).unwrap()];
    let gauss5 = [
        (-0.906_179_845_938_664, 0.236_926_885_056_189_1),
        (-0.538_469_310_105_683_1, 0.478_628_670_499_366_5),
        (0.0, 0.568_888_888_888_888_9),
        (0.538_469_310_105_683_1, 0.478_628_670_499_366_5),
        (0.906_179_845_938_664, 0.236_926_885_056_189_1),
    ];
    let (mut k_u, mut k_c) = (vec![vec![0.0; nm]; nm], vec![vec![0.0; nm]; nm]);
    for e in 0..ne {
        let (a, b) = (node(e), node(e + 1));
        let (xa, h) = (a.r_NB_B.x, b.r_NB_B.x - a.r_NB_B.x);
        for (g, wg) in gauss5 {
            let sg = 0.5 * (g + 1.0);
            let x = xa + sg * h;
            let dh = [
                -6.0 * sg + 6.0 * sg * sg,
                1.0 - 4.0 * sg + 3.0 * sg * sg,
                6.0 * sg - 6.0 * sg * sg,
                -2.0 * sg + 3.0 * sg * sg,
            ];
            // v′ from v and θz = v′, w′ from w and θy = −w′ (eq. (10.5)).
            let slope = |m: usize| {
                let v = (dh[0] * a.phi[m].y
                    + dh[1] * h * a.psi[m].z
                    + dh[2] * b.phi[m].y
                    + dh[3] * h * b.psi[m].z)
                    / h;
                let w = (dh[0] * a.phi[m].z - dh[1] * h * a.psi[m].y + dh[2] * b.phi[m].z
                    - dh[3] * h * b.psi[m].y)
                    / h;
                (v, w)
            };
            let (n_u, n_c) = (rho_a * (l - x), rho_a * (l * l - x * x) / 2.0);
            for m in 0..nm {
                for n in 0..nm {
                    let ((vm, wm), (vn, wn)) = (slope(m), slope(n));
                    let d = 0.5 * wg * h * (vm * vn + wm * wn);
                    k_u[m][n] += n_u * d;
                    k_c[m][n] += n_c * d;
                }
            }
        }
    }
    let scale = inf(k_u.iter().flatten().copied());
    let diff = |a: &[Vec<f64>], b: &[Vec<f64>]| {
        inf(a
            .iter()
            .flatten()
            .zip(b.iter().flatten())
            .map(|(x, y)| x - y))
            / scale
    };
    let (du, dc) = (diff(&gs.translation[0], &k_u), diff(&gs.linear[0][0], &k_c));
    let across = inf(gs.translation[1].iter().flatten().copied()) / scale;
    println!("load cases vs ∫ N v′v′ dx: uniform {du:.2e}, linear {dc:.2e}; across {across:.1e}");
    assert!(du < 1e-12 && dc < 1e-12, "{du:e} {dc:e}");
    assert!(across < 1e-14, "{across:e}");
}
