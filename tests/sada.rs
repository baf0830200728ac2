//! `models/sada.toml` (issue #12 item 4): the bus with four VSCMGs and two
//! flexible solar arrays turned by prescribed-rate drives at orbit rate,
//! with thrusters on the bus and load points at the array tips — every new
//! feature of the issue in one model: the two formulations agree on it, and
//! its energy balance `E − W_motor − W_ext` closes while thrusters fire and
//! a tip load acts.

mod common;
use common::*;
use gyroflex::dynamics;
use gyroflex::recursive;
use gyroflex::simulation::Simulation;
use gyroflex::system::{derivative, Formulation, StateLayout};
use nalgebra::Vector3;

/// One turn in 95 min: the drive's rate is 2π/5700 s.
#[test]
fn the_arrays_turn_once_per_orbit() {
    let m = build(&spec_named("sada"));
    for name in ["array_left", "array_right"] {
        let j = m.body_index(name).unwrap();
        match &m.bodies[j].joint.drives[0] {
            gyroflex::model::HingeDrive::Prescribed(gyroflex::model::Profile::ConstantRate {
                rate,
                ..
            }) => assert!((rate * 5700.0 - 2.0 * std::f64::consts::PI).abs() < 1e-12),
            d => panic!("{name}: {d:?}"),
        }
    }
}

/// Random states, times and loads (thrusters, tip loads, hinge and device
/// torques): the global-matrix and recursive accelerations, required drive
/// torques and external powers agree to 1e-11 relative (round-off of two
/// different factorizations: ~1e-14).
#[test]
fn both_formulations_agree_on_the_sada_model() {
    let m = build(&spec_named("sada"));
    let l = StateLayout::of(&m);
    let mut gws = dynamics::Workspace::new(&m);
    let mut rws = recursive::Workspace::new(&m);
    let mut rng = Rng::new(95);
    let mut worst = 0.0f64;
    for _ in 0..30 {
        let mut x = random_state(&m, &mut rng, 600.0);
        for b in &m.bodies {
            if let Some(f) = &b.flex {
                // Small slopes: the second-order stiffening mass matrix is
                // definite only there (docs/derivation.md §10).
                x[f.q_offset..f.q_offset + f.n_modes]
                    .iter_mut()
                    .for_each(|v| *v *= 0.02);
            }
        }
        let mut inp = gyroflex::system::Inputs::new(&m);
        for l in 0..m.n_loads() {
            inp.load_f[l] = Vector3::new(rng.uniform(), rng.uniform(), rng.uniform()) * 20.0;
            inp.load_t[l] = Vector3::new(rng.uniform(), rng.uniform(), rng.uniform()) * 2.0;
        }
        for i in 0..m.devices.len() {
            inp.u_g_cmd[i] = rng.uniform();
            inp.u_s_cmd[i] = 0.1 * rng.uniform();
        }
        let t = 100.0 * rng.uniform().abs();
        gws.set_time(t);
        rws.set_time(t);
        let (mut dg, mut dr) = (vec![0.0; l.len()], vec![0.0; l.len()]);
        derivative(&mut gws, &m, &inp, &x, &mut dg).unwrap();
        derivative(&mut rws, &m, &inp, &x, &mut dr).unwrap();
        let scale = dg.iter().fold(1e-300f64, |a, v| a.max(v.abs()));
        let dx = dg
            .iter()
            .zip(&dr)
            .fold(0.0f64, |a, (g, r)| a.max((g - r).abs()));
        let ts = gws
            .hinge_drive_forces()
            .iter()
            .fold(1e-300f64, |a, v| a.max(v.abs()));
        let dt = gws
            .hinge_drive_forces()
            .iter()
            .zip(rws.hinge_drive_forces())
            .fold(0.0f64, |a, (g, r)| a.max((g - r).abs()));
        worst = worst.max(dx / scale).max(dt / ts);
    }
    println!("sada: formulations differ by {worst:e}");
    assert!(worst < 1e-11, "{worst:e}");
}

/// Undamped (the arrays' structural damping off), the thruster pair fires
/// for 1 s and a tip force pushes one array for 2 s while the drives turn
/// the arrays: `E − W_motor − W_ext` stays at its start to 1e-6 of the
/// loads' work `W_ext` (0.49 J; RK4 at 1 ms over 3 s with E = 36 kJ mostly
/// in the wheels: truncation and round-off ~1e-9 J; the drives' work is in
/// `W_motor`, the loads' in `W_ext`).
#[test]
fn the_energy_balance_closes_with_drives_thrusters_and_tip_loads() {
    let mut s = undamped(spec_named("sada"));
    s.simulation.t_end = 3.0;
    let m = build(&s);
    let l = StateLayout::of(&m);
    let mut sim = Simulation::new(m.clone());
    let table = gyroflex::variables::VariableTable::new(&m);
    let var = |n: &str| table.variables[table.find(n).unwrap()].var;
    let (e, wm, we) = (var("system.E"), var("system.W_motor"), var("system.W_ext"));
    let balance = |sim: &mut Simulation| {
        let o = sim.evaluate().unwrap();
        (o.read(e) - o.read(wm) - o.read(we), o.read(we))
    };
    let (b0, _) = balance(&mut sim);
    let px = m.bodies[0]
        .loads
        .iter()
        .find(|p| p.name == "thruster_px")
        .unwrap()
        .index;
    let mx = m.bodies[0]
        .loads
        .iter()
        .find(|p| p.name == "thruster_mx")
        .unwrap()
        .index;
    let tip = m.bodies[m.body_index("array_left").unwrap()].loads[0].index;
    let mut worst = 0.0f64;
    let mut w_ext = 0.0;
    for k in 1..=30 {
        let t = 0.1 * k as f64;
        let firing = t <= 1.0 + 1e-9;
        let inp = sim.inputs_mut();
        inp.load_f[px] = Vector3::new(0.0, 0.0, if firing { 20.0 } else { 0.0 });
        inp.load_f[mx] = Vector3::new(0.0, 0.0, if firing { -20.0 } else { 0.0 });
        inp.load_f[tip] = Vector3::new(if t <= 2.0 + 1e-9 { 2.0 } else { 0.0 }, 0.0, 0.0);
        sim.advance_to(t).unwrap();
        let (b, w) = balance(&mut sim);
        worst = worst.max((b - b0).abs());
        w_ext = w;
    }
    println!("sada: energy balance drift {worst:e} J, W_ext = {w_ext} J");
    assert!(w_ext.abs() > 0.1, "the loads did work: {w_ext}");
    assert!(worst < 1e-6 * w_ext.abs(), "{worst:e} J");
    assert_eq!(sim.state().x.len(), l.len());
}
