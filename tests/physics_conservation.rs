//! Contract §7.1–7.2: conservation of momentum and energy, and energy change
//! equal to the motor work.

mod common;
use common::*;
use gyroflex::simulation::Simulation;

/// Runs `sim` to `t_end` in steps of `dt`, returning the largest relative
/// changes of |H| components (relative to |H(0)|), of p (relative to
/// the largest momentum scale), and of E − W_motor (relative to E(0)).
fn drift(sim: &mut Simulation, t_end: f64, dt: f64) -> (f64, f64, f64) {
    let q0 = sim.quantities().unwrap();
    let w0 = sim.state().x[sim.layout().w_motor()];
    let h_scale = q0.h_N.norm();
    let p_scale = q0.p_N.norm().max(1e-3 * h_scale);
    let e_scale = q0.kinetic.abs() + q0.potential.abs();
    let (mut dh, mut dp, mut de) = (0.0f64, 0.0f64, 0.0f64);
    let n = (t_end / dt).round() as usize;
    for k in 1..=n {
        sim.advance_to(k as f64 * dt).unwrap();
        let q = sim.quantities().unwrap();
        let w = sim.state().x[sim.layout().w_motor()];
        dh = dh.max((q.h_N - q0.h_N).norm() / h_scale);
        dp = dp.max((q.p_N - q0.p_N).norm() / p_scale);
        de = de.max(((q.energy() - (w - w0)) - q0.energy()).abs() / e_scale);
    }
    (dh, dp, de)
}

/// With no motor torques, no damping and no external loads, momentum and
/// energy are conserved for every example model. DOPRI5 at rtol = atol =
/// 1e-12 keeps the global error near 1e-11 over 5 s for these systems
/// (wheel speeds up to 600 rad/s, i.e. ~500 revolutions); 1e-10 is the
/// issue's bound and leaves margin for the quaternion projection.
#[test]
fn momentum_and_energy_are_conserved_torque_free() {
    for path in example_models() {
        let s = with_dopri(torque_free(spec(&path)), 1e-12, 1e-12);
        let mut sim = Simulation::new(build(&s));
        let (dh, dp, de) = drift(&mut sim, 5.0, 0.5);
        let name = path.file_name().unwrap().to_string_lossy();
        eprintln!("{name}: dH {dh:.2e} dp {dp:.2e} dE {de:.2e}");
        assert!(dh < 1e-10, "{name}: angular momentum drift {dh:e}");
        assert!(dp < 1e-10, "{name}: linear momentum drift {dp:e}");
        assert!(de < 1e-10, "{name}: energy drift {de:e}");
    }
}

/// The example models as written apart from their dampers (locked gimbals,
/// servo loops and constant-speed wheels whose motors do work): momentum is
/// still conserved and E − W_motor is constant, with the same tolerance
/// argument as above.
#[test]
fn energy_change_equals_motor_work_in_every_example() {
    for path in example_models() {
        let s = with_dopri(undamped(spec(&path)), 1e-12, 1e-12);
        let mut sim = Simulation::new(build(&s));
        let (dh, dp, de) = drift(&mut sim, 5.0, 0.5);
        let name = path.file_name().unwrap().to_string_lossy();
        assert!(dh < 1e-10, "{name}: angular momentum drift {dh:e}");
        assert!(dp < 1e-10, "{name}: linear momentum drift {dp:e}");
        assert!(de < 1e-10, "{name}: E - W_motor drift {de:e}");
    }
}

/// Motor torques (gimbal and wheel, switched every second) change the
/// energy by exactly the motor work while momentum stays constant: the
/// motors act between bodies of the system.
#[test]
fn energy_change_equals_motor_work_with_torques() {
    let s = with_dopri(torque_free(spec_named("bus_4vscmg_panels")), 1e-12, 1e-12);
    let mut sim = Simulation::new(build(&s));
    let q0 = sim.quantities().unwrap();
    let nd = sim.model.devices.len();
    let mut max_de = 0.0f64;
    let mut max_dh = 0.0f64;
    let mut total_work = 0.0f64;
    for k in 0..6 {
        for i in 0..nd {
            let sgn = if (i + k) % 2 == 0 { 1.0 } else { -1.0 };
            sim.inputs_mut().u_g_cmd[i] = 0.02 * sgn;
            sim.inputs_mut().u_s_cmd[i] = 0.05 * (1.0 + i as f64);
        }
        sim.inputs_changed().unwrap();
        sim.advance_to((k + 1) as f64).unwrap();
        let q = sim.quantities().unwrap();
        let w = sim.state().x[sim.layout().w_motor()];
        total_work = w;
        max_de = max_de.max((q.energy() - q0.energy() - w).abs() / q0.energy());
        max_dh = max_dh.max((q.h_N - q0.h_N).norm() / q0.h_N.norm());
    }
    // The test must exercise real work: at least 1e-3 of the energy.
    assert!(
        total_work.abs() > 1e-3 * q0.energy(),
        "motor work {total_work}"
    );
    assert!(max_de < 1e-10, "energy - work drift {max_de:e}");
    assert!(max_dh < 1e-10, "momentum drift {max_dh:e}");
}

/// Servo and prescribed drive modes are momentum-exact too, including the
/// impulse that a jump of a prescribed gimbal rate causes.
#[test]
fn servo_and_prescribed_modes_conserve_momentum() {
    use gyroflex::model::schema::DriveMode;
    for drive in [DriveMode::Servo, DriveMode::Prescribed] {
        let mut s = with_dopri(spec_named("bus_4vscmg"), 1e-12, 1e-12);
        for d in &mut s.vscmgs {
            d.drive = drive;
        }
        let mut sim = Simulation::new(build(&s));
        let q0 = sim.quantities().unwrap();
        for k in 0..4 {
            for i in 0..4 {
                sim.inputs_mut().gamma_dot_cmd[i] = 0.1 * ((i + k) as f64).sin();
                sim.inputs_mut().omega_cmd[i] = 600.0 + 10.0 * k as f64;
                sim.inputs_mut().omega_dot_cmd[i] = if k % 2 == 0 { 2.0 } else { -2.0 };
            }
            sim.inputs_changed().unwrap();
            sim.advance_to(0.5 * (k + 1) as f64).unwrap();
            let q = sim.quantities().unwrap();
            let w = sim.state().x[sim.layout().w_motor()];
            let dh = (q.h_N - q0.h_N).norm() / q0.h_N.norm();
            let de = (q.energy() - q0.energy() - w).abs() / q0.energy();
            assert!(dh < 1e-10, "{drive:?}: momentum drift {dh:e}");
            assert!(de < 1e-10, "{drive:?}: energy - work drift {de:e}");
        }
        if drive == DriveMode::Prescribed {
            // The gimbal rates are exactly the commands.
            let l = sim.layout();
            for i in 0..4 {
                assert_eq!(
                    sim.state().x[l.gamma_dot().start + i],
                    sim.inputs().gamma_dot_cmd[i]
                );
            }
        }
    }
}
