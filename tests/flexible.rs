//! Flexible bodies (contract §3, §7): a body whose particles carry the mass
//! equals the rigid body; a cantilever vibrates at its clamped frequency;
//! energy decays by exactly the modal damping's dissipation; a VSCMG on a
//! node excites the mode its torque projects on.

mod common;
use common::*;
use gyroflex::simulation::Simulation;
use gyroflex::variables::VariableTable;

fn output(sim: &mut Simulation, name: &str) -> f64 {
    let table = VariableTable::new(&sim.model);
    let v = table.variables[table.find(name).unwrap_or_else(|| panic!("no {name}"))].var;
    sim.evaluate().unwrap().read(v)
}

const RIGID_BODY: &str = r#"
name = "rigid"
[solver]
method = "rk4"
step = 0.002
[[body]]
name = "hub"
parent = "ground"
mass = 50.0
com = [0.1, -0.05, 0.2]
inertia = [4.0, 5.0, 6.0]
inertia_products = [0.3, -0.2, 0.1]
[body.joint]
type = "free"
u0 = [0.1, 0.0, -0.2, 0.3, -0.5, 0.8]
[[body]]
name = "arm"
parent = "hub"
mass = 5.0
com = [0.5, 0.0, 0.0]
inertia = [0.01, 0.45, 0.45]
[body.joint]
type = "revolute"
axis = [0.0, 0.0, 1.0]
parent_frame = { position = [0.4, 0.0, 0.0] }
u0 = [0.7]
stiffness = [3.0]
"#;

/// The same arm as three lumped nodes (and zero modes) whose masses and
/// rotary inertias add up to the rigid arm's mass, centre of mass and
/// inertia: m = 5 kg, c = (0.5, 0, 0), and about the centre
/// I_yy = I_zz = 2 · 2.5 · 0.3² = 0.45, I_xx = 2 · 0.005 = 0.01.
const FLEX_ARM: &str = r#"
[[body]]
name = "arm"
parent = "hub"
mass = 0.0
inertia = [0.0, 0.0, 0.0]
[body.joint]
type = "revolute"
axis = [0.0, 0.0, 1.0]
parent_frame = { position = [0.4, 0.0, 0.0] }
u0 = [0.7]
stiffness = [3.0]
[body.flex]
nodal = { nodes = [
  { name = "root", position = [0.0, 0.0, 0.0] },
  { name = "a", position = [0.2, 0.0, 0.0], mass = 2.5, inertia = [0.005, 0.0, 0.0] },
  { name = "b", position = [0.8, 0.0, 0.0], mass = 2.5, inertia = [0.005, 0.0, 0.0] },
], modes = [] }
"#;

/// Rigid part versus particles with the same mass properties:
/// trajectories agree to round-off (1e-12 over 2 s: the two paths sum the
/// same terms in another order).
#[test]
fn flexible_body_without_modes_behaves_exactly_like_the_rigid_body() {
    let rigid = build(&spec_from_str(RIGID_BODY));
    let hub_only = RIGID_BODY[..RIGID_BODY.find("[[body]]\nname = \"arm\"").unwrap()].to_string();
    let flex = build(&spec_from_str(&format!("{hub_only}{FLEX_ARM}")));
    assert!(flex.bodies[1].flex.is_some());
    let (mut a, mut b) = (Simulation::new(rigid), Simulation::new(flex));
    for k in 1..=10 {
        let t = 0.2 * k as f64;
        a.advance_to(t).unwrap();
        b.advance_to(t).unwrap();
        let d = a
            .state()
            .x
            .iter()
            .zip(&b.state().x)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
        assert!(d < 1e-12, "t = {t}: states differ by {d}");
        let (qa, qb) = (a.quantities().unwrap(), b.quantities().unwrap());
        assert!((qa.h_N - qb.h_N).norm() < 1e-12 * qa.h_N.norm());
        assert!((qa.energy() - qb.energy()).abs() < 1e-12 * qa.energy());
    }
}

fn cantilever(extra: &str) -> String {
    format!(
        r#"
name = "cantilever"
[solver]
method = "dopri5"
rtol = 1e-11
atol = 1e-13
max_step = 0.005
[[body]]
name = "beam"
parent = "ground"
mass = 0.0
inertia = [0.0, 0.0, 0.0]
[body.joint]
type = "fixed"
[body.flex]
beam = {{ length = 2.0, EI_y = 200.0, EI_z = 300.0, EA = 1.0e6, GJ = 150.0, mass_per_length = 1.5, polar_inertia_per_length = 0.002, elements = 20, modes = 6 }}
sensors = ["tip"]
{extra}
"#
    )
}

/// A cantilever on a fixed base released in its first mode vibrates at the
/// clamped frequency ω1 = 1.8751² √(EI/(ρA L⁴)): the period measured from
/// the zero crossings of the simulated tip displacement (interpolated
/// linearly between 0.2 ms samples, error ~1e-6 of the period) matches
/// Euler–Bernoulli theory within 1e-4 (FE error at 20 elements ~5e-8), and
/// the motion stays in that mode (others < 1e-9).
#[test]
fn cantilever_on_a_fixed_base_vibrates_at_its_clamped_frequency() {
    // The linear modal model: foreshortening couples the modes at second
    // order in the amplitude and is switched off for this check.
    let model = build(&spec_from_str(&cantilever(
        "eta0 = [0.01, 0.0, 0.0, 0.0, 0.0, 0.0]\ngeometric_stiffening = false",
    )));
    let f = model.bodies[0].flex.as_ref().unwrap();
    // Mode 1 bends about the weaker axis (EI_y = 200: displacement along z).
    let w_theory = 1.875104068711961f64.powi(2) * (200.0f64 / (1.5 * 16.0)).sqrt();
    assert!(
        (f.omega[0] - w_theory).abs() < 1e-4 * w_theory,
        "FE ω1 {} vs {w_theory}",
        f.omega[0]
    );
    let mut sim = Simulation::new(model);
    let dt = 2e-4;
    let mut prev = output(&mut sim, "beam.tip.disp[3]");
    let mut crossings = Vec::new();
    let mut worst_other = 0.0f64;
    for k in 1..=((3.0 * 2.0 * std::f64::consts::PI / w_theory) / dt) as usize {
        let t = k as f64 * dt;
        sim.advance_to(t).unwrap();
        let z = output(&mut sim, "beam.tip.disp[3]");
        if prev > 0.0 && z <= 0.0 || prev < 0.0 && z >= 0.0 {
            crossings.push(t - dt + dt * prev / (prev - z));
        }
        prev = z;
        for m in 2..=6 {
            worst_other = worst_other.max(output(&mut sim, &format!("beam.eta[{m}]")).abs());
        }
    }
    assert!(crossings.len() >= 4, "{crossings:?}");
    let period =
        (crossings[crossings.len() - 1] - crossings[0]) / ((crossings.len() - 1) as f64 / 2.0);
    let w_sim = 2.0 * std::f64::consts::PI / period;
    assert!(
        (w_sim - w_theory).abs() < 1e-4 * w_theory,
        "simulated ω {w_sim} vs theory {w_theory}"
    );
    assert!(worst_other < 1e-9, "other modes moved: {worst_other}");
}

/// With modal damping, dE/dt = −η̇ᵀ D η̇ (no other dissipation, no work).
/// The dissipated energy is integrated by the trapezoid rule on 1 ms
/// samples (relative error ~(ω h)²/12 ≈ 1e-5 for the fastest mode kept);
/// bound 1e-4 of the energy lost, which is itself > 1 % of the energy.
#[test]
fn energy_decays_by_the_modal_damping_dissipation() {
    let mut s = torque_free(spec_named("bus_4vscmg_flex_arrays"));
    for b in &mut s.bodies {
        if let Some(f) = &mut b.flex {
            f.damping_ratio = Some(vec![0.02]);
            f.eta0 = Some(vec![0.05, 0.02, 0.0, 0.0]);
        }
    }
    let s = with_dopri(s, 1e-12, 1e-12);
    let model = build(&s);
    let mut sim = Simulation::new(model);
    let e0 = sim.quantities().unwrap().energy();
    let power = |sim: &Simulation| -> f64 {
        let l = sim.layout();
        let mut p = 0.0;
        for b in &sim.model.bodies {
            if let Some(f) = &b.flex {
                let ed = &sim.state().x[l.nq + f.u_offset..l.nq + f.u_offset + f.n_modes];
                for m in 0..f.n_modes {
                    for n in 0..f.n_modes {
                        p += ed[m] * f.damping[(m, n)] * ed[n];
                    }
                }
            }
        }
        p
    };
    let h = 1e-3;
    let mut dissipated = 0.0;
    let mut p_prev = power(&sim);
    for k in 1..=5000 {
        sim.advance_to(k as f64 * h).unwrap();
        let p = power(&sim);
        dissipated += 0.5 * h * (p + p_prev);
        p_prev = p;
    }
    let e = sim.quantities().unwrap().energy();
    let lost = e0 - e;
    // The decay is real: the arrays start with ≈ ½ Σ ω² η0² ≈ 0.04 J of
    // vibration energy, most of which ζ = 0.02 removes in 5 s.
    assert!(lost > 0.01, "no decay: {lost} J");
    assert!(
        (lost - dissipated).abs() < 1e-4 * lost,
        "lost {lost} vs dissipated {dissipated}"
    );
}

/// A VSCMG at the tip of a cantilever along x: a wheel torque about the
/// spin axis reacts on the node. With the spin axis along the beam (x) it
/// twists the beam: only the torsion mode responds; with the spin axis
/// along z it bends the beam in the x–y plane: only the modes with tip
/// motion along y respond. The others stay at the integrator's error
/// (atol 1e-13 on η, i.e. < 1e-7 of the excited amplitude ~5e-6).
#[test]
fn vscmg_on_a_flexible_node_excites_the_mode_its_torque_projects_on() {
    for (spin, gimbal) in [
        ([1.0, 0.0, 0.0], [0.0, 0.0, 1.0]),
        ([0.0, 0.0, 1.0], [1.0, 0.0, 0.0]),
    ] {
        let text = cantilever(&format!(
            r#"
[[vscmg]]
name = "tip_wheel"
body = "beam"
node = "tip"
gimbal_axis = {gimbal:?}
spin_axis = {spin:?}
mass = 0.2
I_Gs = 0.0
I_Gt = 0.0
I_Gg = 0.0
I_Ws = 0.001
I_Wt = 0.0005
Omega0 = 0.0
kind = "reaction_wheel"
"#
        ));
        let model = build(&spec_from_str(&text));
        let f = model.bodies[0].flex.as_ref().unwrap().clone();
        let tip = f.node_index("tip").unwrap();
        let mut sim = Simulation::new(model);
        sim.inputs_mut().u_s_cmd[0] = 0.01;
        sim.inputs_changed().unwrap();
        sim.advance_to(0.3).unwrap();
        let eta: Vec<f64> = (0..f.n_modes)
            .map(|m| sim.state().x[f.q_offset + m])
            .collect();
        let excited: Vec<bool> = (0..f.n_modes)
            .map(|m| {
                let n = &f.nodes[tip];
                if spin[0] == 1.0 {
                    n.psi[m].x.abs() > 1e-6 // torsion modes
                } else {
                    n.phi[m].y.abs() > 1e-6 // bending in x–y
                }
            })
            .collect();
        let amp = (0..f.n_modes)
            .filter(|&m| excited[m])
            .map(|m| eta[m].abs())
            .fold(0.0, f64::max);
        let other = (0..f.n_modes)
            .filter(|&m| !excited[m])
            .map(|m| eta[m].abs())
            .fold(0.0, f64::max);
        assert!(
            amp > 1e-6,
            "spin {spin:?}: the expected mode did not respond ({amp})"
        );
        assert!(
            other < 1e-7 * amp,
            "spin {spin:?}: other modes {other} vs {amp}"
        );
        assert!(excited.iter().any(|e| *e) && excited.iter().any(|e| !*e));
    }
}

/// The space robot's scripted manoeuvre (models/space_robot_joint_trajectory.csv:
/// servo shoulder and wrist trajectories, elbow torques and CMG gimbal-rate
/// commands, all internal): the arms swing by more than 0.5 rad while the system's
/// momentum stays constant. RK4 at 0.5 ms does not conserve momentum
/// exactly; its drift over 10 s is ~3e-9 of |H| here, bound 1e-7.
#[test]
fn space_robot_manoeuvre_moves_the_arms_and_conserves_momentum() {
    use gyroflex::cli::simulate::{run, RunOptions};
    let dir = models_dir();
    let model = gyroflex::model::Model::from_file(&dir.join("space_robot.toml")).unwrap();
    let inputs = gyroflex::csv::read_inputs(&dir.join("space_robot_joint_trajectory.csv")).unwrap();
    let opts = RunOptions {
        t_end: None,
        dt_out: Some(0.5),
        inputs: Some(inputs),
        ..RunOptions::default()
    };
    let text = run(model, &opts).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    let col = |n: &str| header.iter().position(|h| *h == n).unwrap();
    let (h, q) = (
        [col("system.H[1]"), col("system.H[2]"), col("system.H[3]")],
        col("upper_a.joint.q[1]"),
    );
    let h0: Vec<f64> = h.iter().map(|&c| rows[0][c]).collect();
    let norm = h0.iter().map(|v| v * v).sum::<f64>().sqrt();
    let mut swing = 0.0f64;
    for r in &rows {
        let d = h
            .iter()
            .zip(&h0)
            .map(|(&c, v0)| (r[c] - v0).powi(2))
            .sum::<f64>()
            .sqrt();
        assert!(d < 1e-7 * norm, "t = {}: momentum moved by {d}", r[0]);
        swing = swing.max(r[q].abs());
    }
    assert!(swing > 0.5, "the shoulder swung only {swing} rad");
}
