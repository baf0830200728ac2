//! Stiffened beams take their invariant form in both formulations
//! (`FlexBody::invariant_form`, built with the workspace: the invariants of
//! the particles, docs/derivation.md (11.1)–(11.2), and their
//! foreshortening as load cases and field points, (10.17)–(10.18); the
//! recursion's (R36)–(R38)), so no particle is summed in the stepping path.
//! The particle sums (`Workspace::with_particle_sums`, eq. (10.7),
//! (10.10)–(10.11) and (R17)–(R18)) stay reachable as the reference: at
//! random states the two give the same accelerations, motor torques and
//! external power, the invariant form has the particles' momenta and
//! energies, and simulations of the spin-up and of the flexible-array bus
//! give every output variable unchanged to round-off.

mod common;

use common::{agreement_state as state, build, spec_from_str, spec_named, with_rk4, Rng};
use gyroflex::model::schema::DriveMode;
use gyroflex::model::Model;
use gyroflex::simulation::{Engine, Simulation};
use gyroflex::system::{quantities_at, Formulation, Inputs, SystemQuantities};
use gyroflex::variables::VariableTable;
use gyroflex::{dynamics, recursive};
use nalgebra::Vector3;

/// A free-floating stiffened case: a free hub (40 kg) spinning with a
/// VSCMG on it, a stiffened 4-mode beam clamped to it carrying a second
/// VSCMG (2 kg, so a point mass with its node's foreshortening) on its tip
/// node and a load point at its mid node, in gravity.
fn floating() -> Model {
    let text = r#"
name = "floating_stiffened"
gravity = [0.4, -9.81, 1.3]
[[body]]
name = "hub"
parent = "ground"
mass = 40.0
inertia = [4.0, 5.0, 6.0]
[body.joint]
type = "free"
u0 = [0.3, -0.2, 2.0, 0.1, 0.0, 0.0]
[[body]]
name = "beam"
parent = "hub"
mass = 0.0
inertia = [0.0, 0.0, 0.0]
loads = [ { name = "mid", node = "n4", frame = "body" } ]
[body.joint]
type = "fixed"
[body.flex]
beam = { length = 4.0, EI_y = 3000.0, EI_z = 1500.0, EA = 1.0e7, GJ = 1.0e3, mass_per_length = 2.0, polar_inertia_per_length = 1.0e-3, elements = 8, modes = 4 }
geometric_stiffening = true
sensors = ["tip"]
[[vscmg]]
name = "cmg_hub"
body = "hub"
gimbal_axis = [0.0, 0.0, 1.0]
spin_axis = [1.0, 0.0, 0.0]
mass = 3.0
I_Gg = 0.02
I_Ws = 0.05
I_Wt = 0.03
Omega0 = 300.0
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
    let mut s = spec_from_str(text);
    // The tip device's gimbal prescribed: its motor torque is the one the
    // motion requires, a function of the accelerations.
    s.vscmgs[1].drive = DriveMode::Prescribed;
    build(&s)
}

/// The flexible-array bus with its beams' stiffening on.
fn bus() -> Model {
    let mut s = spec_named("bus_4vscmg_flex_arrays");
    for b in &mut s.bodies {
        if let Some(f) = &mut b.flex {
            f.geometric_stiffening = Some(true);
        }
    }
    build(&s)
}

/// The three models, each with a stiffened beam given by particles.
fn models() -> Vec<(&'static str, Model)> {
    let out = vec![
        ("spin_up", build(&spec_named("spin_up"))),
        ("floating_stiffened", floating()),
        ("bus_4vscmg_flex_arrays", bus()),
    ];
    for (name, m) in &out {
        assert!(
            m.bodies.iter().any(|b| b.flex.as_ref().is_some_and(|f| {
                f.geometric_stiffening && f.particles.iter().any(|p| p.fs.is_some())
            })),
            "{name}: no stiffened particle body"
        );
    }
    out
}

/// Random inputs of O(1) (torques, rates) to O(10) (loads, wheel commands).
fn random_inputs(m: &Model, rng: &mut Rng) -> Inputs {
    let mut inp = Inputs::new(m);
    for i in 0..m.devices.len() {
        inp.u_g_cmd[i] = 0.5 * rng.uniform();
        inp.u_s_cmd[i] = 0.5 * rng.uniform();
        inp.gamma_dot_cmd[i] = rng.uniform();
        inp.omega_cmd[i] = 400.0 * rng.uniform();
        inp.omega_dot_cmd[i] = 10.0 * rng.uniform();
    }
    let v3 = |rng: &mut Rng, s: f64| Vector3::new(rng.uniform(), rng.uniform(), rng.uniform()) * s;
    for j in 0..m.bodies.len() {
        inp.f_ext[j] = v3(rng, 10.0);
        inp.t_ext[j] = v3(rng, 3.0);
    }
    for k in 0..inp.load_f.len() {
        inp.load_f[k] = v3(rng, 10.0);
        inp.load_t[k] = v3(rng, 3.0);
    }
    inp
}

fn inf(v: impl IntoIterator<Item = f64>) -> f64 {
    v.into_iter().fold(0.0, |a, b| a.max(b.abs()))
}

/// Largest relative differences of the invariant form (`fast`) from the
/// particle sums (`slow`) over `n` random states and inputs: `‖Δż‖∞/‖ż‖∞`,
/// the motor torques' `‖Δu‖∞/‖u‖∞` and the hinge drives' forces'
/// `‖Δτ‖∞/‖τ‖∞` (the torque the spin-up's prescribed hub requires, a
/// function of the accelerations).
fn compare<F: Formulation>(m: &Model, fast: &mut F, slow: &mut F, n: usize) -> [f64; 3] {
    let mut rng = Rng::new(17);
    let mut worst = [0.0f64; 3];
    for _ in 0..n {
        let x = state(m, &mut rng);
        let inp = random_inputs(m, &mut rng);
        fast.accelerations(m, &x, &inp).unwrap();
        slow.accelerations(m, &x, &inp).unwrap();
        let (a, b) = (fast.zdot(), slow.zdot());
        worst[0] = worst[0].max(inf(a.iter().zip(b).map(|(p, q)| p - q)) / inf(b.iter().copied()));
        let tq = |f: &F| -> Vec<f64> {
            (0..m.devices.len())
                .flat_map(|i| [f.motor_torques(i).u_g, f.motor_torques(i).u_s])
                .collect()
        };
        let (ta, tb) = (tq(fast), tq(slow));
        if inf(tb.iter().copied()) > 0.0 {
            let d = inf(ta.iter().zip(&tb).map(|(p, q)| p - q)) / inf(tb.iter().copied());
            worst[1] = worst[1].max(d);
        }
        let (da, db) = (fast.hinge_drive_forces(), slow.hinge_drive_forces());
        if inf(db.iter().copied()) > 0.0 {
            let d = inf(da.iter().zip(db).map(|(p, q)| p - q)) / inf(db.iter().copied());
            worst[2] = worst[2].max(d);
        }
    }
    worst
}

/// Round-off bound of the accelerations: the two paths sum the same
/// products in another order (the invariants (11.1)–(11.2) and field
/// points (10.17) are themselves sums over the particles), ~1e-15 of each
/// sum, amplified by the solve with the mass matrix, O(κ ε) with κ ~ 1e3–1e4
/// on these models (tests/recursive_agreement.rs); 1e-11 is 10–100 × that.
/// Measured: ≤ 1.5e-14. A missing or wrong term shows far above: without
/// the field points (the foreshortening dropped from the invariant form,
/// `in_invariant_form` broken once) the spin-up's accelerations differ by
/// 1.1e-2 and its hub's drive torque by 0.29, relative.
const ACC_BOUND: f64 = 1e-11;

/// Momenta and energies of the model with every beam in its invariant form
/// against the particle model's, relative: the same Lagrangian, so
/// round-off of sums of O(1e3) terms (1e-13) with margin (measured
/// ≤ 4.9e-15); without the field points (their second-order terms,
/// eq. (10.10)) the spin-up's differ by 5.3e-2.
const QUANTITY_BOUND: f64 = 1e-12;

fn in_invariant_form(m: &Model) -> Model {
    let mut out = m.clone();
    for b in &mut out.bodies {
        if let Some(f) = b.flex.as_mut() {
            if let Some(g) = f.invariant_form() {
                *f = g;
            }
        }
    }
    out
}

fn quantity_difference(a: &SystemQuantities, b: &SystemQuantities) -> f64 {
    let r = |x: f64, y: f64, s: f64| (x - y).abs() / s;
    let hs = a.h_N.norm().max(1e-300);
    let ps = a.p_N.norm().max(1e-300);
    let es = a.kinetic.abs() + a.potential.abs();
    [
        (a.h_N - b.h_N).norm() / hs,
        (a.p_N - b.p_N).norm() / ps,
        r(a.kinetic, b.kinetic, es),
        r(a.potential, b.potential, es),
    ]
    .into_iter()
    .fold(0.0, f64::max)
}

/// At 50 random states and inputs, in both formulations, the invariant
/// form's accelerations, motor torques and hinge drive forces are the particle
/// sums' within [`ACC_BOUND`], and its momenta and energies the particles'
/// within [`QUANTITY_BOUND`]; the fast workspaces do take the invariant
/// form for every beam and the reference ones do not.
#[test]
fn stiffened_beams_take_their_invariant_form_and_agree_with_the_particle_sums() {
    for (name, m) in models() {
        let beams: Vec<usize> = (0..m.bodies.len())
            .filter(|&j| {
                m.bodies[j]
                    .flex
                    .as_ref()
                    .is_some_and(|f| f.invariants.is_none())
            })
            .collect();
        let (mut gf, mut gs) = (
            dynamics::Workspace::new(&m),
            dynamics::Workspace::with_particle_sums(&m),
        );
        let (mut rf, mut rs) = (
            recursive::Workspace::new(&m),
            recursive::Workspace::with_particle_sums(&m),
        );
        for &j in &beams {
            assert!(
                gf.uses_invariant_form(j) && rf.uses_invariant_form(j),
                "{name}"
            );
            assert!(
                !gs.uses_invariant_form(j) && !rs.uses_invariant_form(j),
                "{name}"
            );
        }
        let g = compare(&m, &mut gf, &mut gs, 50);
        let r = compare(&m, &mut rf, &mut rs, 50);
        let conv = in_invariant_form(&m);
        let mut rng = Rng::new(29);
        let mut eq = 0.0f64;
        for _ in 0..50 {
            let x = state(&m, &mut rng);
            let qa = quantities_at(&dynamics::Workspace::new(&m), &m, &x);
            let qb = quantities_at(&dynamics::Workspace::new(&conv), &conv, &x);
            eq = eq.max(quantity_difference(&qa, &qb));
            let qa = quantities_at(&recursive::Workspace::new(&m), &m, &x);
            let qb = quantities_at(&recursive::Workspace::new(&conv), &conv, &x);
            eq = eq.max(quantity_difference(&qa, &qb));
        }
        println!(
            "{name}: global Δż {:.2e} Δu_motor {:.2e} Δτ_drive {:.2e}; recursive Δż {:.2e} Δu_motor {:.2e} Δτ_drive {:.2e}; momenta/energies {eq:.2e}",
            g[0], g[1], g[2], r[0], r[1], r[2]
        );
        for d in g.into_iter().chain(r) {
            assert!(d < ACC_BOUND, "{name}: {g:?} {r:?}");
        }
        assert!(eq < QUANTITY_BOUND, "{name}: {eq:e}");
    }
}

/// Every output variable over a run, per output time.
fn outputs(m: &Model, engine: Engine, t_end: f64, dt: f64) -> Vec<Vec<f64>> {
    let table = VariableTable::new(m);
    let vars: Vec<_> = table.outputs().map(|(_, v)| v.var).collect();
    let mut sim = Simulation::with_engine(m.clone(), engine);
    let n = (t_end / dt).round() as usize;
    (0..=n)
        .map(|k| {
            sim.advance_to(dt * k as f64).unwrap();
            let out = sim.evaluate().unwrap();
            vars.iter().map(|&v| out.read(v)).collect()
        })
        .collect()
}

/// The spin-up (RK4, 0.01 s, 3 s: into the spin-up, tip deflection of
/// centimetres) and the flexible-array bus (its RK4 at 1 ms, 1 s) with the
/// invariant form against the particle sums, both formulations: every
/// output variable (body and sensor motion, tip displacement, modal
/// coordinates, momenta, energies, drive torques, device outputs) agrees
/// to 1e-10 of its largest magnitude over the run (a vector's: of its
/// largest component, so that a component that stays near zero, e.g. a
/// momentum component of 1e-6 of the others, is measured against the
/// vector; floored at 1e-12 for outputs that stay at zero). The same fixed steps see derivatives that
/// differ by round-off (≤ 1e-13 relative, above), which a few hundred steps
/// of a non-chaotic run carry to ~1e-13–1e-12 (measured ≤ 1.8e-12); without
/// the field points the spin-up's modal rates differ by 2.1e-2.
#[test]
fn outputs_of_the_spin_up_and_the_flexible_bus_are_unchanged() {
    let spin = build(&with_rk4(spec_named("spin_up"), 0.01));
    let bus = build(&with_rk4(spec_named("bus_4vscmg_flex_arrays"), 1e-3));
    for (name, m, t_end) in [("spin_up", spin, 3.0), ("bus_4vscmg_flex_arrays", bus, 1.0)] {
        let table = VariableTable::new(&m);
        let names: Vec<&str> = table.outputs().map(|(_, v)| v.name.as_str()).collect();
        let runs = [
            (
                "global",
                Engine::global(&m),
                Engine::Global(Box::new(dynamics::Workspace::with_particle_sums(&m))),
            ),
            (
                "recursive",
                Engine::recursive(&m).unwrap(),
                Engine::Recursive(Box::new(recursive::Workspace::with_particle_sums(&m))),
            ),
        ];
        for (formulation, fast, slow) in runs {
            let a = outputs(&m, fast, t_end, 0.1);
            let b = outputs(&m, slow, t_end, 0.1);
            let (mut worst, mut at) = (0.0f64, 0);
            let vector = |k: usize| names[k].split('[').next().unwrap();
            for k in 0..names.len() {
                let group: Vec<usize> = (0..names.len())
                    .filter(|&i| vector(i) == vector(k))
                    .collect();
                let scale = inf(b.iter().flat_map(|row| group.iter().map(|&i| row[i]))).max(1e-12);
                let d = inf(a.iter().zip(&b).map(|(p, q)| p[k] - q[k])) / scale;
                if d > worst {
                    (worst, at) = (d, k);
                }
            }
            println!(
                "{name} ({formulation}): {} outputs, worst relative difference {worst:.2e} ({})",
                names.len(),
                names[at]
            );
            assert!(
                worst < 1e-10,
                "{name} {formulation}: {} {worst:e}",
                names[at]
            );
        }
    }
}
