//! SID's own layout of the geometric stiffness (`Ct1`, `Cr1`, `Oe1`,
//! docs/derivation.md (10.30)–(10.34)) and the pre-stress `ksigma`
//! ((10.35)–(10.37)).
//!
//! The conversion and its inverse round-trip to round-off and reproduce
//! SID's stiffness (10.30) from gyroflex's `K_g` (10.16); a stiffened SID
//! body given in SID's layout equals the same body in gyroflex's layout in
//! both formulations; the sign of `Oe1` is checked independently against the
//! published rotating-cantilever frequency; a pre-stressed body deflects to
//! `−K_eff⁻¹ k_σ0`, has the frequencies of `(K + K_σ1, M)`, conserves the
//! energy with the pre-stress potential and the formulations agree; bad
//! data are refused with one-line errors naming the field.

mod common;
use common::*;
use gyroflex::analysis::linearize::linearize;
use gyroflex::analysis::modes::modal_analysis;
use gyroflex::dynamics;
use gyroflex::flex::body::FlexBody;
use gyroflex::flex::sid_layout::{omega_q, rigid_field, SidStiffness, OMEGA_Q};
use gyroflex::flex::stiffening::FieldStiffening;
use gyroflex::model::flex_build::build_flex;
use gyroflex::model::schema::{
    GeometricStiffnessSpec, ModelFile, PrestressSpec, SidSpec, StiffnessLayout,
};
use gyroflex::model::sid::sid_spec;
use gyroflex::model::{load::Format, Model};
use gyroflex::recursive;
use gyroflex::simulation::{Engine, Simulation};
use gyroflex::system::{Inputs, State, StateLayout};
use nalgebra::{DMatrix, Vector3};

fn inf(v: impl IntoIterator<Item = f64>) -> f64 {
    v.into_iter().fold(0.0, |a, b| a.max(b.abs()))
}

fn sym(rng: &mut Rng, n: usize) -> DMatrix<f64> {
    let a = DMatrix::from_fn(n, n, |_, _| rng.uniform());
    &a + a.transpose()
}

fn vec3(rng: &mut Rng) -> Vector3<f64> {
    Vector3::new(rng.uniform(), rng.uniform(), rng.uniform())
}

fn max_diff<'a>(
    a: impl IntoIterator<Item = &'a DMatrix<f64>>,
    b: impl IntoIterator<Item = &'a DMatrix<f64>>,
) -> f64 {
    a.into_iter()
        .zip(b)
        .map(|(x, y)| (x - y).amax())
        .fold(0.0, f64::max)
}

// ---- a. the map (10.31)–(10.33) ------------------------------------------

/// Random symmetric 5×5 load cases to SID's layout and back, and random
/// SID matrices to load cases and back: equal to 1e-15 of the largest entry
/// (each entry is one sum of two entries, halved: at most ~2 roundings of
/// numbers up to twice the largest, ≤ 4.4e-16 relative; the largest entry
/// of a sum of two uniforms on [-2, 2] is ~4). A wrong coefficient in
/// either direction (a sign, a swapped pair) is an O(1) difference.
#[test]
fn conversion_and_inverse_round_trip_to_round_off() {
    let mut rng = Rng::new(11);
    let n = 5;
    let mut worst = 0.0f64;
    for _ in 0..20 {
        let t: [DMatrix<f64>; 3] = std::array::from_fn(|_| sym(&mut rng, n));
        let l: [[DMatrix<f64>; 3]; 3] =
            std::array::from_fn(|_| std::array::from_fn(|_| sym(&mut rng, n)));
        let scale = inf(l.iter().flatten().chain(&t).flat_map(|m| m.iter().copied()));
        let (t2, l2) = SidStiffness::from_load_cases(&t, &l).to_load_cases();
        worst = worst.max(max_diff(&t, &t2) / scale);
        worst = worst.max(max_diff(l.iter().flatten(), l2.iter().flatten()) / scale);
        let s = SidStiffness {
            ct1: std::array::from_fn(|_| sym(&mut rng, n)),
            cr1: std::array::from_fn(|_| sym(&mut rng, n)),
            oe1: std::array::from_fn(|_| sym(&mut rng, n)),
        };
        let scale = inf(s
            .ct1
            .iter()
            .chain(&s.cr1)
            .chain(&s.oe1)
            .flat_map(|m| m.iter().copied()));
        let (t, l) = s.to_load_cases();
        let back = SidStiffness::from_load_cases(&t, &l);
        worst = worst.max(max_diff(&s.ct1, &back.ct1) / scale);
        worst = worst.max(max_diff(&s.cr1, &back.cr1) / scale);
        worst = worst.max(max_diff(&s.oe1, &back.oe1) / scale);
    }
    println!("round trip: worst {worst:.2e} of the largest entry");
    assert!(worst < 1e-15, "{worst:e}");
}

/// The defining property (10.30) = (10.16): at 50 random frame motions
/// `(a, α, ω)`, SID's stiffness `Σ a_i Ct1_i + Σ α_k Cr1_k + Σ ω_q,c Oe1_c`
/// of the converted matrices equals gyroflex's `K_g = K_σ[−a + B p]`
/// (`FieldStiffening::stiffness_of`, the engine's own sum) to 1e-14 of its
/// largest entry (sums of ~12 terms of size ≤ 8, each rounded). The
/// ordering of `ω_q` is checked by its own definition (`ω_q,c = ω_i ω_j`
/// for `OMEGA_Q[c] = (i, j)`, Wallrapp's `xx, yy, zz, xy, yz, xz`) and made
/// to matter: with welib's order (`xy, xz, yz`) the same data differ by
/// up to > 1e-2 of the largest entry over the samples (measured, asserted).
#[test]
fn sid_layout_is_the_stiffness_of_the_frame_motion() {
    assert_eq!(OMEGA_Q, [(0, 0), (1, 1), (2, 2), (0, 1), (1, 2), (0, 2)]);
    let w = Vector3::new(2.0, 3.0, 5.0);
    assert_eq!(omega_q(&w), [4.0, 9.0, 25.0, 6.0, 15.0, 10.0]);
    let mut rng = Rng::new(5);
    let n = 4;
    let t: [DMatrix<f64>; 3] = std::array::from_fn(|_| sym(&mut rng, n));
    let l: [[DMatrix<f64>; 3]; 3] =
        std::array::from_fn(|_| std::array::from_fn(|_| sym(&mut rng, n)));
    let field = FieldStiffening::new(t.clone(), l.clone());
    let sid = SidStiffness::from_load_cases(&t, &l);
    let mut welib = sid.clone();
    welib.oe1.swap(4, 5);
    let (mut worst, mut welib_max) = (0.0f64, 0.0f64);
    for _ in 0..50 {
        let (a, al, w) = (vec3(&mut rng), vec3(&mut rng), vec3(&mut rng));
        let (b0, b) = rigid_field(&a, &al, &w);
        let kg = field.stiffness_of(&b0, &b);
        let scale = kg.amax();
        worst = worst.max((sid.stiffness_at(&a, &al, &w) - &kg).amax() / scale);
        welib_max = welib_max.max((welib.stiffness_at(&a, &al, &w) - &kg).amax() / scale);
    }
    println!("SID stiffness vs K_g: worst {worst:.2e}; welib order up to {welib_max:.2e}");
    assert!(worst < 1e-14, "{worst:e}");
    assert!(welib_max > 1e-2, "{welib_max:e}");
}

// ---- b. the same body in both layouts ------------------------------------

/// tests/stiffening_sid.rs's free-floating hub (a VSCMG on it) with a
/// stiffened oblique beam (tip mass) on a revolute hinge, gravity on or
/// off: every load case of the field enters (gravity, translational, Euler
/// and centrifugal accelerations of the frame).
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

/// The flexible data of body `i` of `s`, built.
fn flex_body(s: &ModelFile, i: usize) -> FlexBody {
    let b = &s.bodies[i];
    let hinge = Vector3::from(b.joint.child_frame.position);
    build_flex(&format!("body[{i}]"), b.flex.as_ref().unwrap(), &hinge).unwrap()
}

/// `s` with body `i`'s flexible data replaced by `sid`.
fn with_sid(s: &ModelFile, i: usize, sid: SidSpec, stiffened: Option<bool>) -> ModelFile {
    let mut out = s.clone();
    let f = out.bodies[i].flex.as_mut().unwrap();
    f.sid = Some(sid);
    f.beam = None;
    f.geometric_stiffening = stiffened;
    out
}

/// Writes `model_text` and the SID file `gyroflex invariants` writes for
/// its body `body` in `layout` to `dir`, and returns the model text with
/// the body's `beam = {…}` line replaced by `sid_file = "<json>"`, and the
/// JSON text.
fn through_sid_file(
    dir: &std::path::Path,
    model_text: &str,
    body: &str,
    layout: StiffnessLayout,
) -> (std::path::PathBuf, String) {
    let src = dir.join(format!("{}.toml", layout.name()));
    std::fs::write(&src, model_text).unwrap();
    let json = dir.join(format!("{}_sid.json", layout.name()));
    let msg = gyroflex::cli::invariants::run_in(&src, body, &json, layout).unwrap();
    assert!(msg.contains("geometric stiffness per unit load"), "{msg}");
    let start = model_text.find("beam = {").unwrap();
    let end = start + model_text[start..].find('\n').unwrap();
    let text = format!(
        "{}sid_file = \"{}\"{}",
        &model_text[..start],
        json.file_name().unwrap().to_str().unwrap(),
        &model_text[end..]
    );
    let path = dir.join(format!("{}_sid.toml", layout.name()));
    std::fs::write(&path, text).unwrap();
    (path, std::fs::read_to_string(&json).unwrap())
}

/// The oblique floating beam written by `gyroflex invariants` in SID's
/// layout (`--layout sid`) and in gyroflex's, each read back through its
/// `sid_file`: at 50 random spinning, accelerating states (hub rates and
/// modal coordinates random, gravity on) the state derivatives agree to
/// 1e-13 relative in the global formulation, in the recursive one, and
/// across (the two files' load cases differ by the round-off of
/// (10.31)–(10.33), ~1e-16 of their entries; the accelerations by that
/// times the mass matrix's condition number ~1e3, and the two formulations
/// by their own round-off, which tests/stiffening_sid.rs bounds by 1e-11:
/// measured below). The stiffening is exercised: without it the body's
/// derivative differs by > 1e-6.
#[test]
fn sid_layout_body_equals_gyroflex_layout_body_in_both_formulations() {
    let dir = tempfile::tempdir().unwrap();
    let text = floating_beam_text(true);
    let (p_sid, json) = through_sid_file(dir.path(), &text, "beam", StiffnessLayout::Sid);
    assert!(json.contains("\"layout\": \"sid\"") && json.contains("\"Oe1\""));
    assert!(
        !json.contains("\"translation\""),
        "only SID's layout is written"
    );
    let (p_gx, json_gx) = through_sid_file(dir.path(), &text, "beam", StiffnessLayout::Gyroflex);
    assert!(json_gx.contains("\"translation\"") && !json_gx.contains("\"Ct1\""));
    let sid = Model::from_file(&p_sid).unwrap();
    let gx = Model::from_file(&p_gx).unwrap();
    let s = spec_from_str(&text);
    let mut lin_sid = sid_spec(&flex_body(&s, 1));
    lin_sid.geometric_stiffness = None;
    lin_sid.foreshortening_axis = None;
    lin_sid
        .nodes
        .iter_mut()
        .for_each(|n| n.foreshortening = None);
    let lin = build(&with_sid(&s, 1, lin_sid, None));
    assert!(sid.bodies[1].flex.as_ref().unwrap().geometric_stiffening);
    let inp = Inputs::new(&sid);
    let mut ws = [&sid, &gx, &lin].map(dynamics::Workspace::new);
    let mut rs = [&sid, &gx].map(recursive::Workspace::new);
    let mut rng = Rng::new(3);
    let (mut e_glob, mut e_rec, mut e_cross) = (0.0f64, 0.0f64, 0.0f64);
    let mut e_lin = f64::INFINITY;
    for _ in 0..50 {
        let mut x = random_state(&sid, &mut rng, 300.0);
        let f = sid.bodies[1].flex.as_ref().unwrap();
        x[f.q_offset..f.q_offset + f.n_modes]
            .iter_mut()
            .for_each(|v| *v *= 0.05);
        for (w, m) in ws.iter_mut().zip([&sid, &gx, &lin]) {
            dynamics::accelerations(m, w, &x, &inp).unwrap();
        }
        for (w, m) in rs.iter_mut().zip([&sid, &gx]) {
            recursive::accelerations(m, w, &x, &inp).unwrap();
        }
        let scale = inf(ws[1].zdot.iter().copied());
        let d = |a: &[f64], b: &[f64]| inf(a.iter().zip(b).map(|(p, q)| p - q)) / scale;
        e_glob = e_glob.max(d(&ws[0].zdot, &ws[1].zdot));
        e_rec = e_rec.max(d(&rs[0].zdot, &rs[1].zdot));
        e_cross = e_cross.max(d(&rs[0].zdot, &ws[1].zdot));
        e_lin = e_lin.min(d(&ws[2].zdot, &ws[1].zdot));
    }
    println!(
        "SID layout vs gyroflex layout: global {e_glob:.2e}, recursive {e_rec:.2e}, recursive SID vs global gyroflex {e_cross:.2e}; unstiffened ≥ {e_lin:.2e}"
    );
    assert!(e_glob < 1e-13, "{e_glob:e}");
    assert!(e_rec < 1e-13, "{e_rec:e}");
    assert!(e_cross < 1e-11, "{e_cross:e}");
    assert!(e_lin > 1e-6, "{e_lin:e}");
}

/// The nondimensional rotating cantilever (tests/rotating_beam.rs: 40
/// elements, 40 modes, `L = EI = ρA = 1`, zero hub radius, spin about z)
/// whose SID data carry, in SID's layout, only the stiffness per unit
/// `ω_z²`, built here independently of (10.31)–(10.33): the centrifugal
/// field of unit `ω_z` is `b = p_x e_x + p_y e_y`, which loads the beam
/// (axis x) axially by `x̂·b = p_x`, so by (10.16), (10.18)
/// `Oe1_zz = Σ_k m_k p_k,x G_k` over its particles, positive (it stretches
/// the beam). Read through a SID file, its lowest flapwise frequency at
/// `λ = 6` is the published 7.3604 (Wright et al. 1982) to 1e-4 (the
/// table's tolerance, as in tests/rotating_beam.rs), and equal to the
/// beam's to 1e-9 (the same linearization: at the steady spin only
/// `ω_z²` loads the beam). With the diagonal terms of (10.33) reversed in
/// the reader the frequency is 14.74 (measured).
#[test]
fn rotating_cantilever_through_a_sid_layout_file_has_the_published_frequency() {
    let text = spinning_beam_toml(40);
    let s = spec_from_str(&text);
    let fb = flex_body(&s, 1);
    let n = fb.n_modes;
    let mut oe_zz = DMatrix::zeros(n, n);
    for p in &fb.particles {
        if let Some(gyroflex::flex::stiffening::SecondOrder::Axis(g)) = &p.fs {
            oe_zz += g * (p.mass * p.r_PB_B.x);
        }
    }
    let rows = |m: &DMatrix<f64>| -> Vec<Vec<f64>> {
        (0..n)
            .map(|i| (0..n).map(|j| m[(i, j)]).collect())
            .collect()
    };
    let z = rows(&DMatrix::zeros(n, n));
    let mut oe1 = vec![z.clone(); 6];
    oe1[2] = rows(&oe_zz);
    let mut sid = sid_spec(&fb);
    sid.geometric_stiffness = Some(GeometricStiffnessSpec {
        layout: Some(StiffnessLayout::Sid),
        ct1: vec![z.clone(); 3],
        cr1: vec![z.clone(); 3],
        oe1,
        ..Default::default()
    });
    sid.foreshortening_axis = None;
    sid.nodes.iter_mut().for_each(|nd| nd.foreshortening = None);
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("beam_sid.json"),
        serde_json::to_string(&sid).unwrap(),
    )
    .unwrap();
    let start = text.find("beam = {").unwrap();
    let end = start + text[start..].find('\n').unwrap();
    let path = dir.path().join("spin.toml");
    std::fs::write(
        &path,
        format!(
            "{}sid_file = \"beam_sid.json\"{}",
            &text[..start],
            &text[end..]
        ),
    )
    .unwrap();
    let sid_model = Model::from_file(&path).unwrap();
    let beam = build(&s);
    let lowest_near = |m: &Model, r: f64| {
        let mut x = State::initial(m).x;
        x[StateLayout::of(m).nq] = 6.0;
        modal_analysis(m, &x)
            .unwrap()
            .modes
            .iter()
            .map(|md| 2.0 * std::f64::consts::PI * md.frequency_hz)
            .min_by(|p, q| (p - r).abs().total_cmp(&(q - r).abs()))
            .unwrap()
    };
    let published = 7.3604;
    let (fs, fb6) = (
        lowest_near(&sid_model, published),
        lowest_near(&beam, published),
    );
    let (rel_pub, rel_beam) = ((fs - published).abs() / published, (fs - fb6).abs() / fb6);
    println!("λ = 6 flapwise: SID-layout file {fs:.6}, beam {fb6:.6}, published {published}: {rel_pub:.2e}, {rel_beam:.2e}");
    assert!(rel_pub < 1e-4, "{fs} vs {published}");
    assert!(rel_beam < 1e-9, "{fs} vs {fb6}");
}

// ---- c. pre-stress (10.35)–(10.37) ----------------------------------------

/// A beam of 4 bending modes clamped to the ground (fixed joint), written
/// as SID data, with `damping` as its damping ratio.
fn clamped_text(damping: f64) -> String {
    format!(
        r#"
name = "clamped"
[[body]]
name = "panel"
parent = "ground"
mass = 0.0
inertia = [0.0, 0.0, 0.0]
[body.joint]
type = "fixed"
[body.flex]
beam = {{ length = 2.0, EI_y = 50.0, EI_z = 80.0, EA = 1.0e6, GJ = 40.0, mass_per_length = 1.2, polar_inertia_per_length = 0.0, elements = 6, modes = 4, families = ["bending_xy", "bending_xz"] }}
damping_ratio = [{damping}]
geometric_stiffening = false
"#
    )
}

/// Random pre-stress for body `fb`: `k_σ0` of up to `f0` times the
/// smallest modal stiffness per mode (a static deflection of up to ~`f0`)
/// and a symmetric `K_σ1` of up to ~`rel` times it (so `K + K_σ1` stays
/// positive definite).
fn random_prestress(fb: &FlexBody, rng: &mut Rng, f0: f64, rel: f64) -> PrestressSpec {
    let n = fb.n_modes;
    let kmin = (0..n)
        .map(|m| fb.stiffness[(m, m)])
        .fold(f64::INFINITY, f64::min);
    let f0 = f0 * kmin;
    let s = sym(rng, n) * (0.25 * rel * kmin);
    PrestressSpec {
        m0: Some((0..n).map(|_| f0 * rng.uniform()).collect()),
        m1: Some(
            (0..n)
                .map(|i| (0..n).map(|j| s[(i, j)]).collect())
                .collect(),
        ),
    }
}

/// `s` with body `i` as SID data carrying `ksigma`.
fn prestressed(s: &ModelFile, i: usize, k: PrestressSpec) -> ModelFile {
    let mut sid = sid_spec(&flex_body(s, i));
    sid.ksigma = Some(k);
    let stiffened = s.bodies[i].flex.as_ref().unwrap().geometric_stiffening;
    with_sid(s, i, sid, stiffened)
}

fn dm(rows: &[Vec<f64>]) -> DMatrix<f64> {
    DMatrix::from_fn(rows.len(), rows.len(), |i, j| rows[i][j])
}

/// The clamped body under `m0` alone (and with `m1`): at
/// `η* = −(K + K_σ1)⁻¹ k_σ0`, `η̇ = 0` both formulations give `η̈ = 0`
/// to 1e-12 of `|η̈|` at `η = 0` (round-off of the solve; the pre-stress
/// force would give O(1) there if it were missing or mis-signed); and a
/// damped run (ζ = 0.5, DOPRI5 at 1e-11, 20 s ≫ 1/(ζ ω_1) = 0.2 s) comes
/// to rest at `η*` to 1e-8 relative, in both formulations.
#[test]
fn prestressed_body_deflects_to_minus_k_inverse_k_sigma0() {
    let mut rng = Rng::new(21);
    let base = spec_from_str(&clamped_text(0.5));
    let fb = flex_body(&base, 0);
    for with_m1 in [false, true] {
        let mut k = random_prestress(&fb, &mut rng, 0.05, 1.0);
        if !with_m1 {
            k.m1 = None;
        }
        let k0 = nalgebra::DVector::from_vec(k.m0.clone().unwrap());
        let k_eff = match &k.m1 {
            Some(m1) => &fb.stiffness + dm(m1),
            None => fb.stiffness.clone(),
        };
        let eta_star = -k_eff.clone().lu().solve(&k0).unwrap();
        let m = build(&with_dopri(prestressed(&base, 0, k), 1e-11, 1e-11));
        let l = StateLayout::of(&m);
        let inp = Inputs::new(&m);
        let mut ws = dynamics::Workspace::new(&m);
        let mut rs = recursive::Workspace::new(&m);
        let mut x = State::initial(&m).x;
        x.iter_mut().for_each(|v| *v = 0.0);
        dynamics::accelerations(&m, &mut ws, &x, &inp).unwrap();
        let a0 = inf(ws.zdot[..l.nu].iter().copied());
        assert!(a0 > 1.0, "the pre-stress loads the body: {a0}");
        x[..l.nq].copy_from_slice(eta_star.as_slice());
        dynamics::accelerations(&m, &mut ws, &x, &inp).unwrap();
        recursive::accelerations(&m, &mut rs, &x, &inp).unwrap();
        let (eg, er) = (
            inf(ws.zdot[..l.nu].iter().copied()) / a0,
            inf(rs.zdot[..l.nu].iter().copied()) / a0,
        );
        let mut rest = Vec::new();
        for engine in [Engine::global(&m), Engine::recursive(&m).unwrap()] {
            let mut sim = Simulation::with_engine(m.clone(), engine);
            sim.advance_to(20.0).unwrap();
            let eta = &sim.state().x[..l.nq];
            rest.push(inf(eta.iter().zip(eta_star.iter()).map(|(a, b)| a - b)) / eta_star.amax());
        }
        println!(
            "m1 {with_m1}: |η̈(η*)| / |η̈(0)| global {eg:.2e}, recursive {er:.2e}; rest after 20 s: global {:.2e}, recursive {:.2e} of |η*| = {:.3e}",
            rest[0],
            rest[1],
            eta_star.amax()
        );
        assert!(eg < 1e-12 && er < 1e-12, "{eg:e} {er:e}");
        assert!(rest[0] < 1e-8 && rest[1] < 1e-8, "{rest:?}");
    }
}

/// The clamped, undamped body with `K_σ1`: `modes` gives the generalized
/// eigenvalues of `(K + K_σ1, M)` (`M` the modal mass of the invariants)
/// to 1e-10 relative (round-off of the two symmetric solves);
/// `gyroflex matrices`' `K` is `K + K_σ1` and its `Q_ext` is `−k_σ0` on the
/// modal rows (exactly: the same sums); `linearize`'s `∂η̈/∂η` is
/// `−M⁻¹ (K + K_σ1)` to 1e-7 of its largest entry (Richardson-extrapolated
/// central differences, docs/analysis.md). The pre-stress matters: the
/// frequencies of `(K, M)` differ by > 1e-3.
#[test]
fn prestressed_frequencies_matrices_and_linearization_use_k_plus_k_sigma1() {
    let mut rng = Rng::new(8);
    let base = spec_from_str(&clamped_text(0.0));
    let fb = flex_body(&base, 0);
    let k = random_prestress(&fb, &mut rng, 0.05, 1.0);
    let k1 = dm(k.m1.as_ref().unwrap());
    let k0 = k.m0.clone().unwrap();
    let m = build(&prestressed(&base, 0, k));
    let mm = m.bodies[0].flex.as_ref().unwrap().modal_mass.clone();
    let k_eff = &fb.stiffness + &k1;
    let freqs = |k: &DMatrix<f64>| {
        let l = mm.clone().cholesky().unwrap().l();
        let li = l.clone().try_inverse().unwrap();
        let a = &li * k * li.transpose();
        let mut f: Vec<f64> = nalgebra::SymmetricEigen::new((&a + a.transpose()) * 0.5)
            .eigenvalues
            .iter()
            .map(|w2| w2.sqrt() / (2.0 * std::f64::consts::PI))
            .collect();
        f.sort_by(f64::total_cmp);
        f
    };
    let (want, unstressed) = (freqs(&k_eff), freqs(&fb.stiffness));
    let x = State::initial(&m).x;
    let mut got: Vec<f64> = modal_analysis(&m, &x)
        .unwrap()
        .modes
        .iter()
        .map(|md| md.natural_frequency_hz)
        .collect();
    got.sort_by(f64::total_cmp);
    assert_eq!(got.len(), want.len());
    let worst = inf(got.iter().zip(&want).map(|(g, w)| (g - w) / w));
    let shift = inf(unstressed.iter().zip(&want).map(|(g, w)| (g - w) / w));
    println!("modes vs eig(K + K_σ1, M): {worst:.2e}; (K, M) differs by {shift:.2e}");
    assert!(worst < 1e-10, "{worst:e}");
    assert!(shift > 1e-3, "{shift:e}");
    let mut ws = dynamics::Workspace::new(&m);
    let gm = dynamics::global_matrices(&m, &mut ws, &x, &Inputs::new(&m)).unwrap();
    assert_eq!(gm.k, k_eff, "matrices' K is K + K_σ1");
    let q: Vec<f64> = gm.q_ext.iter().copied().collect();
    assert_eq!(
        q,
        k0.iter().map(|v| -v).collect::<Vec<_>>(),
        "Q_ext = −k_σ0"
    );
    let ss = linearize(&m, &State::initial(&m)).unwrap();
    let n = fb.n_modes;
    let want_a = -mm.clone().lu().solve(&k_eff).unwrap();
    let got_a = ss.a.view((n, 0), (n, n)).into_owned();
    let da = (&got_a - &want_a).amax() / want_a.amax();
    println!("linearize ∂η̈/∂η vs −M⁻¹(K + K_σ1): {da:.2e}");
    assert!(da < 1e-7, "{da:e}");
}

/// Torque-free, undamped, without gravity: the floating hub (VSCMG at 300
/// rad/s) with the stiffened oblique SID appendage carrying `k_σ0` and
/// `K_σ1`: over 10 s (DOPRI5 at 1e-12) the energy with the pre-stress
/// potential `k_σ0ᵀη + ½ ηᵀK_σ1η` (10.37) is conserved to 1e-10 relative
/// (tests/stiffening_sid.rs's bound) in both formulations, the drift
/// monitor reports no warning (its largest drift < 1e-9), and the two
/// formulations' modal histories agree to 1e-8 of the peak. The potential's
/// linear term matters: the energy without it varies by > 1e-6 (10⁴ times
/// the bound; the energy scale is the wheel's ~900 J).
#[test]
fn prestressed_free_floating_body_conserves_energy_with_the_prestress_potential() {
    let s = with_dopri(
        torque_free(spec_from_str(&floating_beam_text(false))),
        1e-12,
        1e-12,
    );
    let fb = flex_body(&s, 1);
    let mut rng = Rng::new(4);
    let k = random_prestress(&fb, &mut rng, 0.01, 0.5);
    let k0 = k.m0.clone().unwrap();
    let m = build(&prestressed(&s, 1, k));
    let f = m.bodies[1].flex.clone().unwrap();
    let mut hist = Vec::new();
    let mut drifts = Vec::new();
    for engine in [Engine::global(&m), Engine::recursive(&m).unwrap()] {
        let mut sim = Simulation::with_engine(m.clone(), engine);
        let lin = |sim: &Simulation| -> f64 {
            let eta = &sim.state().x[f.q_offset..f.q_offset + f.n_modes];
            k0.iter().zip(eta).map(|(a, b)| a * b).sum()
        };
        let q0 = sim.quantities().unwrap();
        let e_scale = q0.kinetic.abs() + q0.potential.abs();
        let (e0, l0) = (q0.energy(), lin(&sim));
        let (mut de, mut de_without) = (0.0f64, 0.0f64);
        let mut h = Vec::new();
        assert_eq!(sim.check_drift().unwrap(), [None, None]);
        for step in 1..=20 {
            sim.advance_to(step as f64 * 0.5).unwrap();
            let q = sim.quantities().unwrap();
            de = de.max((q.energy() - e0).abs() / e_scale);
            de_without = de_without.max((q.energy() - lin(&sim) - (e0 - l0)).abs() / e_scale);
            assert_eq!(sim.check_drift().unwrap(), [None, None], "drift monitor");
            h.push(sim.state().x[f.q_offset..f.q_offset + f.n_modes].to_vec());
        }
        let largest = sim.largest_drift();
        println!(
            "{}: energy drift {de:.2e}, without k_σ0ᵀη {de_without:.2e}; drift monitor {largest:?}",
            sim.formulation_in_use()
        );
        assert!(de < 1e-10, "{de:e}");
        assert!(de_without > 1e-6, "{de_without:e}");
        drifts.push(largest);
        hist.push(h);
    }
    for d in drifts.iter().flatten().flatten() {
        assert!(*d < 1e-9, "{drifts:?}");
    }
    let peak = inf(hist[0].iter().flatten().copied());
    let d = inf(hist[0]
        .iter()
        .flatten()
        .zip(hist[1].iter().flatten())
        .map(|(a, b)| a - b))
        / peak;
    println!("recursive vs global modal history: {d:.2e} of the peak {peak:.3e}");
    assert!(d < 1e-8, "{d:e}");
}

// ---- d. model-file errors ---------------------------------------------------

/// A nodal body of two modes (tests/stiffening_sid.rs's) whose nodal data
/// end with `extra` (e.g. `, ksigma = {…}`).
fn nodal_model(extra: &str) -> String {
    format!(
        r#"
name = "layout_errors"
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
  {{ name = "a", position = [1.0, 0.0, 0.0], mass = 2.0 }},
  {{ name = "b", position = [2.0, 0.0, 0.0], mass = 1.0 }},
], modes = [
  {{ frequency = 1.0, phi = [[0.0, 0.0, 0.0], [0.0, 0.3, 0.0], [0.0, 1.0, 0.0]] }},
  {{ frequency = 3.0, phi = [[0.0, 0.0, 0.0], [0.0, 0.0, 0.4], [0.0, 0.0, 1.0]] }},
]{extra} }}
"#
    )
}

const I2: &str = "[[1.0, 0.1], [0.1, 2.0]]";

fn list(m: &str, k: usize) -> String {
    format!("[{}]", vec![m; k].join(", "))
}

/// SID's layout with `ct`, `cr`, `oe` matrices.
fn sid_gs(ct: &str, cr: &str, oe: &str) -> String {
    format!(", geometric_stiffness = {{ layout = \"sid\", Ct1 = {ct}, Cr1 = {cr}, Oe1 = {oe} }}")
}

fn good_sid_gs() -> String {
    sid_gs(&list(I2, 3), &list(I2, 3), &list(I2, 6))
}

/// The error of `text`: one line naming `<sid>`, at `path`, starting with
/// "expected" and containing each of `parts`.
fn assert_error(text: &str, path: &str, parts: &[&str]) {
    let e = Model::from_str(text, Format::Toml, "<sid>").expect_err("must be rejected");
    let line = e.to_string();
    assert!(line.starts_with("<sid>: "), "{line}");
    assert!(!line.contains('\n'), "{line}");
    assert_eq!(e.path, path, "{line}");
    assert!(e.message.starts_with("expected"), "{line}");
    for p in parts {
        assert!(line.contains(p), "{line:?} lacks {p:?}");
    }
}

/// The good SID-layout table loads and stiffens the body with the load
/// cases of (10.33); a good `ksigma` loads into `K + K_σ1` and `k_σ0`.
#[test]
fn good_sid_layout_and_ksigma_load() {
    let m = Model::from_str(&nodal_model(&good_sid_gs()), Format::Toml, "<sid>").unwrap();
    let f = m.bodies[1].flex.as_ref().unwrap();
    assert!(f.geometric_stiffening);
    let i2 = DMatrix::from_row_slice(2, 2, &[1.0, 0.1, 0.1, 2.0]);
    let fs = f.field.as_ref().unwrap();
    // K_i = −Ct1_i; K_xx = ½ (Oe1_yy + Oe1_zz − Oe1_xx) = ½ I2; K_xy =
    // ½ (Cr1_z − Oe1_xy) = 0.
    assert_eq!(fs.translation[0], -&i2);
    assert_eq!(fs.linear[0][0], &i2 * 0.5);
    assert_eq!(fs.linear[0][1], DMatrix::zeros(2, 2));
    let k = ", ksigma = { m0 = [0.5, -0.2], m1 = [[0.3, 0.1], [0.1, 0.2]] }";
    let m = Model::from_str(&nodal_model(k), Format::Toml, "<sid>").unwrap();
    let f = m.bodies[1].flex.as_ref().unwrap();
    let p = f.prestress.as_ref().unwrap();
    assert_eq!(p.force, vec![0.5, -0.2]);
    let mass = &f.modal_mass;
    let k_el = |m: usize, hz: f64| (2.0 * std::f64::consts::PI * hz).powi(2) * mass[(m, m)];
    assert_eq!(f.stiffness[(0, 0)], k_el(0, 1.0) + 0.3);
    assert_eq!(f.stiffness[(0, 1)], 0.1);
}

#[test]
fn sid_layout_dimensions_are_checked() {
    let p = "body[1].flex.nodal.geometric_stiffness";
    assert_error(
        &nodal_model(&sid_gs(&list(I2, 2), &list(I2, 3), &list(I2, 6))),
        &format!("{p}.Ct1"),
        &["3 matrices", "a_x", "found 2"],
    );
    assert_error(
        &nodal_model(&sid_gs(&list(I2, 3), &list(I2, 3), &list(I2, 3))),
        &format!("{p}.Oe1"),
        &["6 matrices", "ω_xω_y", "found 3"],
    );
    assert_error(
        &nodal_model(&sid_gs(
            &list(I2, 3),
            "[[[1.0]], [[1.0]], [[1.0]]]",
            &list(I2, 6),
        )),
        &format!("{p}.Cr1[0]"),
        &["one row per mode", "2 modes", "found 1"],
    );
    assert_error(
        &nodal_model(&sid_gs(&list(I2, 3), &list(I2, 3), "[]")),
        &format!("{p}.Oe1"),
        &["6 matrices", "found 0"],
    );
}

#[test]
fn sid_layout_symmetry_is_checked() {
    let p = "body[1].flex.nodal.geometric_stiffness";
    let asym = "[[1.0, 0.1], [0.4, 2.0]]";
    let oe = format!("[{I2}, {I2}, {I2}, {I2}, {asym}, {I2}]");
    assert_error(
        &nodal_model(&sid_gs(&list(I2, 3), &list(I2, 3), &oe)),
        &format!("{p}.Oe1[4]"),
        &["symmetric matrix", "0.4"],
    );
}

#[test]
fn both_layouts_and_unknown_layout_are_refused() {
    let p = "body[1].flex.nodal.geometric_stiffness";
    let both = good_sid_gs().replace(" }", &format!(", translation = {} }}", list(I2, 3)));
    assert_error(
        &nodal_model(&both),
        &format!("{p}.translation"),
        &[
            "Ct1, Cr1 and Oe1 alone",
            "layout = \"sid\"",
            "found translation",
        ],
    );
    let gx_with_sid = format!(
        ", geometric_stiffness = {{ translation = {t}, linear = [{t}, {t}, {t}], Oe1 = {o} }}",
        t = list(I2, 3),
        o = list(I2, 6)
    );
    assert_error(
        &nodal_model(&gx_with_sid),
        &format!("{p}.Oe1"),
        &["translation and linear", "found Oe1", "layout = \"sid\""],
    );
    let unknown = good_sid_gs().replace("\"sid\"", "\"nastran\"");
    let e =
        Model::from_str(&nodal_model(&unknown), Format::Toml, "<sid>").expect_err("unknown layout");
    let line = e.to_string();
    println!("{line}");
    assert!(!line.contains('\n'), "{line}");
    assert_eq!(e.path, format!("{p}.layout"), "{line}");
    assert!(
        line.contains("nastran") && line.contains("sid") && line.contains("gyroflex"),
        "{line}"
    );
}

#[test]
fn ksigma_errors_name_the_field() {
    let p = "body[1].flex.nodal.ksigma";
    assert_error(
        &nodal_model(", ksigma = { m0 = [1.0] }"),
        &format!("{p}.m0"),
        &["one value per mode", "2 modes", "found 1"],
    );
    assert_error(
        &nodal_model(", ksigma = { m0 = [1.0, nan] }"),
        &format!("{p}.m0"),
        &["finite", "NaN"],
    );
    assert_error(
        &nodal_model(", ksigma = { m1 = [[1.0, 0.5], [0.2, 1.0]] }"),
        &format!("{p}.m1"),
        &["symmetric matrix", "0.2"],
    );
    assert_error(
        &nodal_model(", ksigma = { m1 = [[1.0, 0.0]] }"),
        &format!("{p}.m1"),
        &["one row per mode", "found 1"],
    );
    // Compression beyond buckling: K_11 = (2π)² · 1.09 ≈ 43, K_σ1 = −100.
    assert_error(
        &nodal_model(", ksigma = { m1 = [[-100.0, 0.0], [0.0, 0.0]] }"),
        &format!("{p}.m1"),
        &["positive semi-definite", "K + K_σ1", "found the eigenvalue"],
    );
    assert_error(
        &nodal_model(", ksigma = { m2 = [1.0, 1.0] }"),
        &format!("{p}.m2"),
        &["m0", "m1", "m2"],
    );
}

/// `gyroflex invariants … --layout sid` writes `layout = "sid"`, `Ct1`,
/// `Cr1`, `Oe1` and no `translation`; the default writes the 12 load cases
/// and no SID fields; an unknown layout is refused by the command line.
#[test]
fn invariants_command_writes_either_layout() {
    let dir = tempfile::tempdir().unwrap();
    let model = dir.path().join("m.toml");
    std::fs::write(&model, floating_beam_text(false)).unwrap();
    let run = |extra: &[&str], out: &str| {
        std::process::Command::new(env!("CARGO_BIN_EXE_gyroflex"))
            .arg("invariants")
            .arg(&model)
            .args(["--body", "beam", "-o"])
            .arg(dir.path().join(out))
            .args(extra)
            .output()
            .unwrap()
    };
    assert!(run(&["--layout", "sid"], "sid.json").status.success());
    assert!(run(&[], "gx.json").status.success());
    let sid = std::fs::read_to_string(dir.path().join("sid.json")).unwrap();
    let gx = std::fs::read_to_string(dir.path().join("gx.json")).unwrap();
    for k in ["\"layout\": \"sid\"", "\"Ct1\"", "\"Cr1\"", "\"Oe1\""] {
        assert!(sid.contains(k) && !gx.contains(k), "{k}");
    }
    for k in ["\"translation\"", "\"linear\""] {
        assert!(gx.contains(k) && !sid.contains(k), "{k}");
    }
    assert!(!run(&["--layout", "nastran"], "bad.json").status.success());
}
