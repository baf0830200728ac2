//! The packaged FMU loaded through dlopen by a host written here.

mod common;

use common::*;
use gyroflex::cli::simulate::{run, RunOptions};
use gyroflex::model::Model;
use gyroflex::simulation::Simulation;
use gyroflex_fmu::fmi2::*;
use std::ffi::{CStr, CString};
use std::ptr::{null, null_mut};

/// End time of the runs (debug builds are slow).
const T_END: f64 = 1.0;

/// The built-in bus with RK4 at 1 ms, as these tests were written (its
/// file's default, DOP853, is covered by the every-model test above).
fn bus() -> Model {
    let p = models()
        .into_iter()
        .find(|p| p.ends_with("bus_4vscmg.toml"))
        .unwrap();
    with_rk4(&shortened(&p, T_END))
}

#[test]
fn every_model_through_dlopen_matches_the_cli_bit_for_bit() {
    for path in models() {
        let model = shortened(&path, T_END);
        let csv = cli_csv_as_fmu_steps(&model);
        let (header, expected) = parse_csv(&csv);
        let u = package(&model);
        let api = u.load();
        let inst = Inst::new(&api, &u, "host");
        inst.setup_and_init(model.simulation.t_start, Some(model.simulation.t_end));
        let rows = run_rows(&inst, &model, model.simulation.t_end);
        assert_eq!(rows.len(), expected.len(), "{}", path.display());
        for (r, e) in rows.iter().zip(&expected) {
            for (k, (a, b)) in r.iter().zip(e).enumerate() {
                assert_eq!(
                    a.to_bits(),
                    b.to_bits(),
                    "{}: {} at t = {}: FMU {a}, CLI {b}",
                    path.display(),
                    header[k],
                    e[0]
                );
            }
        }
        assert!(inst.env.take().iter().all(|l| l.status == fmi2OK));
    }
}

#[test]
fn types_platform_and_version() {
    let u = package(&bus());
    let api = u.load();
    unsafe {
        assert_eq!(
            CStr::from_ptr((api.GetTypesPlatform)()).to_str(),
            Ok("default")
        );
        assert_eq!(CStr::from_ptr((api.GetVersion)()).to_str(), Ok("2.0"));
    }
}

#[test]
fn state_machine_misuse_returns_error_and_logs_why() {
    let model = bus();
    let u = package(&model);
    let api = u.load();
    let inst = Inst::new(&api, &u, "misuse");
    let out = output_vrs(&model);
    let mut v = [0.0];
    unsafe {
        // doStep before initialization.
        assert_eq!(inst.step(0.0, 0.1), fmi2Error);
        let log = inst.env.take();
        assert!(
            log.iter().any(|l| l.status == fmi2Error
                && l.message
                    .contains("fmi2DoStep is not allowed in state instantiated")),
            "{log:?}"
        );
        assert_eq!((api.Reset)(inst.c), fmi2OK);
        // getReal in instantiated.
        assert_eq!(
            (api.GetReal)(inst.c, out.as_ptr(), 1, v.as_mut_ptr()),
            fmi2Error
        );
        assert!(inst
            .env
            .messages()
            .contains("not allowed in state instantiated"));
        assert_eq!((api.Reset)(inst.c), fmi2OK);
        // exitInitializationMode without enter.
        assert_eq!((api.ExitInitializationMode)(inst.c), fmi2Error);
        assert!(inst.env.messages().contains("fmi2ExitInitializationMode"));
        // After an error only reset/free/getters: setupExperiment is refused.
        assert_eq!(
            (api.SetupExperiment)(inst.c, 0, 0.0, 0.0, 0, 0.0),
            fmi2Error
        );
        assert!(inst.env.messages().contains("in state error"));
        assert_eq!((api.Reset)(inst.c), fmi2OK);
        inst.setup_and_init(0.0, None);
        // setupExperiment after initialization.
        assert_eq!(
            (api.SetupExperiment)(inst.c, 0, 0.0, 0.0, 0, 0.0),
            fmi2Error
        );
        assert_eq!((api.Reset)(inst.c), fmi2OK);
        inst.setup_and_init(0.0, None);
        // Setting an output.
        assert_eq!(inst.set(&out[..1], &[1.0]), fmi2Error);
        assert!(inst
            .env
            .messages()
            .contains("is not an input or a parameter"));
        assert_eq!((api.Reset)(inst.c), fmi2OK);
        inst.setup_and_init(0.0, None);
        // A fixed parameter after initialization.
        let p = vr_of(&model, "cmg1.Omega0");
        assert_eq!(inst.set(&[p], &[1.0]), fmi2Error);
        assert!(inst.env.messages().contains("fixed parameter"));
        assert_eq!((api.Reset)(inst.c), fmi2OK);
        inst.setup_and_init(0.0, None);
        // doStep after terminate; cancelStep without a pending step.
        assert_eq!((api.Terminate)(inst.c), fmi2OK);
        assert_eq!(inst.step(0.0, 0.1), fmi2Error);
        assert!(inst.env.messages().contains("in state terminated"));
        assert_eq!((api.CancelStep)(inst.c), fmi2Error);
        assert!(inst
            .env
            .messages()
            .contains("fmi2CancelStep is not allowed"));
        // Terminate twice.
        assert_eq!((api.Reset)(inst.c), fmi2OK);
        inst.setup_and_init(0.0, None);
        assert_eq!((api.Terminate)(inst.c), fmi2OK);
        assert_eq!((api.Terminate)(inst.c), fmi2Error);
    }
}

fn outputs_after_steps(inst: &Inst, vrs: &[u32], t0: f64, h: f64, n: usize) -> Vec<Vec<f64>> {
    (0..n)
        .map(|k| {
            let t = t0 + k as f64 * h;
            assert_eq!(inst.step(t, h), fmi2OK, "{}", inst.env.messages());
            inst.get(vrs)
        })
        .collect()
}

fn bits(rows: &[Vec<f64>]) -> Vec<Vec<u64>> {
    rows.iter()
        .map(|r| r.iter().map(|x| x.to_bits()).collect())
        .collect()
}

#[test]
fn get_set_and_serialized_fmu_state_reproduce_the_following_outputs_bit_for_bit() {
    for path in models() {
        let model = shortened(&path, T_END);
        let u = package(&model);
        let api = u.load();
        let a = Inst::new(&api, &u, "a");
        a.setup_and_init(0.0, None);
        let vrs = output_vrs(&model);
        let h = 0.05;
        outputs_after_steps(&a, &vrs, 0.0, h, 3);
        // An input set before saving (if the model has one).
        let table = gyroflex::parameters::FmuTable::new(&model);
        if let Some((vr, _)) = table.inputs().next() {
            assert_eq!(a.set(&[vr as u32], &[0.01]), fmi2OK);
        }
        let t_save = 3.0 * h;
        let mut st: fmi2FMUstate = null_mut();
        unsafe {
            assert_eq!((api.GetFMUstate)(a.c, &mut st), fmi2OK);
            assert!(!st.is_null());
        }
        let first = outputs_after_steps(&a, &vrs, t_save, h, 4);
        unsafe { assert_eq!((api.SetFMUstate)(a.c, st), fmi2OK) };
        let again = outputs_after_steps(&a, &vrs, t_save, h, 4);
        assert_eq!(bits(&first), bits(&again), "{}", path.display());

        // Serialize, deserialize into another instance, continue there.
        let mut size = 0usize;
        let mut buf;
        unsafe {
            assert_eq!((api.SerializedFMUstateSize)(a.c, st, &mut size), fmi2OK);
            buf = vec![0 as std::os::raw::c_char; size];
            assert_eq!(
                (api.SerializeFMUstate)(a.c, st, buf.as_mut_ptr(), size),
                fmi2OK
            );
            // A wrong size is refused.
            assert_eq!(
                (api.SerializeFMUstate)(a.c, st, buf.as_mut_ptr(), size - 1),
                fmi2Error
            );
            assert!(a.env.messages().contains("expected size"));
            assert_eq!((api.FreeFMUstate)(a.c, &mut st), fmi2OK);
            assert!(st.is_null());
        }
        let b = Inst::new(&api, &u, "b");
        b.setup_and_init(0.0, None);
        let mut st2: fmi2FMUstate = null_mut();
        unsafe {
            assert_eq!(
                (api.DeSerializeFMUstate)(b.c, buf.as_ptr(), size, &mut st2),
                fmi2OK
            );
            assert_eq!((api.SetFMUstate)(b.c, st2), fmi2OK);
        }
        let from_bytes = outputs_after_steps(&b, &vrs, t_save, h, 4);
        assert_eq!(bits(&first), bits(&from_bytes), "{}", path.display());
        // Corrupt bytes are refused with a log line.
        unsafe {
            let mut st3: fmi2FMUstate = null_mut();
            buf[3] ^= 0x55;
            assert_eq!(
                (api.DeSerializeFMUstate)(b.c, buf.as_ptr(), size, &mut st3),
                fmi2Error
            );
            assert!(st3.is_null());
            assert!(b.env.messages().contains("bad header"));
            assert_eq!((api.FreeFMUstate)(b.c, &mut st2), fmi2OK);
        }
    }
}

#[test]
fn fmu_state_saved_before_a_parameter_change_restores_the_old_parameters() {
    let model = bus();
    let u = package(&model);
    let api = u.load();
    let a = Inst::new(&api, &u, "a");
    let omega = vr_of(&model, "cmg1.Omega");
    let p = vr_of(&model, "cmg1.Omega0");
    unsafe {
        assert_eq!((api.SetupExperiment)(a.c, 0, 0.0, 0.0, 0, 0.0), fmi2OK);
        assert_eq!((api.EnterInitializationMode)(a.c), fmi2OK);
        let mut st: fmi2FMUstate = null_mut();
        assert_eq!((api.GetFMUstate)(a.c, &mut st), fmi2OK);
        assert_eq!(a.set(&[p], &[500.0]), fmi2OK);
        assert_eq!(a.get(&[omega]), vec![500.0]);
        assert_eq!((api.SetFMUstate)(a.c, st), fmi2OK);
        assert_eq!(a.get(&[p]), vec![600.0]);
        assert_eq!((api.ExitInitializationMode)(a.c), fmi2OK);
        assert_eq!(a.get(&[omega]), vec![600.0]);
        assert_eq!((api.FreeFMUstate)(a.c, &mut st), fmi2OK);
    }
}

/// `model` with the named parameters set as the FMU would set them.
fn with_parameters(model: &Model, names: &[&str], values: &[f64]) -> Model {
    let mut spec = model.spec.clone();
    for (n, v) in names.iter().zip(values) {
        let key = gyroflex::parameters::parameters(&spec)
            .into_iter()
            .find(|p| p.name == *n)
            .unwrap()
            .key;
        key.set(&mut spec, *v);
    }
    Model::from_spec(&spec).unwrap()
}

#[test]
fn parameters_set_before_initialization_take_effect_and_match_the_cli() {
    let model = bus();
    let u = package(&model);
    let api = u.load();
    let inst = Inst::new(&api, &u, "params");
    let names = ["cmg1.Omega0", "bus.joint.u0[4]", "cmg2.I_Ws", "bus.mass"];
    let values = [450.0, 0.02, 0.06, 480.0];
    let vrs: Vec<u32> = names.iter().map(|n| vr_of(&model, n)).collect();
    let edited = with_parameters(&model, &names, &values);
    let (_, expected) = parse_csv(&run(edited.clone(), &RunOptions::default()).unwrap());
    unsafe {
        // Set in instantiated and in initialization mode.
        assert_eq!(inst.set(&vrs[..2], &values[..2]), fmi2OK);
        assert_eq!((api.SetupExperiment)(inst.c, 0, 0.0, 0.0, 0, 0.0), fmi2OK);
        assert_eq!((api.EnterInitializationMode)(inst.c), fmi2OK);
        assert_eq!(inst.set(&vrs[2..], &values[2..]), fmi2OK);
        assert_eq!((api.ExitInitializationMode)(inst.c), fmi2OK);
    }
    assert_eq!(inst.get(&vrs), values.to_vec());
    let rows = run_rows(&inst, &model, model.simulation.t_end);
    assert_eq!(bits(&rows), bits(&expected));
}

/// A servo's wheel-speed command left at its start follows a changed
/// `Omega0` (Inputs::new: commands equal the initial rates, so a servo
/// holds its initial motion), as in the CLI on the edited model; a command
/// the host set keeps its value. Before this, the FMU servoed the wheel
/// back to the model file's `Omega0`.
#[test]
fn an_unset_servo_command_follows_a_changed_initial_speed() {
    let p = models()
        .into_iter()
        .find(|p| p.ends_with("bus_4vscmg_servo.toml"))
        .unwrap();
    let model = shortened(&p, T_END);
    let u = package(&model);
    let api = u.load();
    let inst = Inst::new(&api, &u, "servo-omega0");
    let names = ["cmg1.Omega0", "cmg2.Omega0"];
    let values = [560.0, 640.0];
    let vrs: Vec<u32> = names.iter().map(|n| vr_of(&model, n)).collect();
    let cmd2 = vr_of(&model, "cmg2.Omega_cmd");
    let edited = with_parameters(&model, &names, &values);
    let mut inputs = gyroflex::system::Inputs::new(&edited);
    inputs.omega_cmd[1] = 600.0;
    let expected = {
        let mut sim = Simulation::new(edited.clone());
        *sim.inputs_mut() = inputs;
        let omega: Vec<u32> = (1..=4)
            .map(|k| vr_of(&model, &format!("cmg{k}.Omega")))
            .collect();
        let table = gyroflex::variables::VariableTable::new(&edited);
        let vars: Vec<_> = (1..=4)
            .map(|k| table.variables[table.find(&format!("cmg{k}.Omega")).unwrap()].var)
            .collect();
        sim.advance_to(model.simulation.t_end).unwrap();
        let out = sim.evaluate().unwrap();
        (
            omega,
            vars.iter().map(|&v| out.read(v)).collect::<Vec<f64>>(),
        )
    };
    unsafe {
        assert_eq!((api.SetupExperiment)(inst.c, 0, 0.0, 0.0, 0, 0.0), fmi2OK);
        assert_eq!((api.EnterInitializationMode)(inst.c), fmi2OK);
        assert_eq!(inst.set(&vrs, &values), fmi2OK);
        // The host holds cmg2 at the file's speed: its command stays 600.
        assert_eq!(inst.set(&[cmd2], &[600.0]), fmi2OK);
        assert_eq!((api.ExitInitializationMode)(inst.c), fmi2OK);
    }
    let cmd1 = vr_of(&model, "cmg1.Omega_cmd");
    assert_eq!(inst.get(&[cmd1, cmd2]), vec![560.0, 600.0]);
    let t_end = model.simulation.t_end;
    assert_eq!(inst.step(0.0, t_end), fmi2OK, "{}", inst.env.messages());
    let got = inst.get(&expected.0);
    // One communication step over the run, as the engine's advance_to:
    // the same integration, so equal to round-off of the step split.
    for (g, w) in got.iter().zip(&expected.1) {
        assert!(
            (g - w).abs() < 1e-9 * w.abs(),
            "{got:?} vs {:?}",
            expected.1
        );
    }
    // cmg1 spins at its new speed, cmg2 is servoed toward 600 from 640.
    assert!((got[0] - 560.0).abs() < 1.0, "{got:?}");
    assert!(got[1] < 640.0 - 1e-3, "{got:?}");
}

/// Flexible-body parameters through the FMU: a beam's stiffness (the modes
/// are regenerated at fmi2ExitInitializationMode), an initial modal
/// coordinate and a damping ratio; the run equals the CLI's on the edited
/// model bit for bit.
#[test]
fn flexible_body_parameters_regenerate_the_modes_and_match_the_cli() {
    let p = models()
        .into_iter()
        .find(|p| p.ends_with("bus_4vscmg_flex_arrays.toml"))
        .unwrap();
    let model = shortened(&p, T_END);
    let u = package(&model);
    let api = u.load();
    let inst = Inst::new(&api, &u, "flex-params");
    let names = [
        "array_left.flex.beam.EI_y",
        "array_left.flex.eta0[1]",
        "array_right.flex.damping_ratio[2]",
    ];
    let values = [3000.0, 0.02, 0.01];
    let vrs: Vec<u32> = names.iter().map(|n| vr_of(&model, n)).collect();
    let edited = with_parameters(&model, &names, &values);
    // The file's DOP853: the CLI's rows with every row ending a step.
    let (_, expected) = parse_csv(&cli_csv_as_fmu_steps(&edited));
    let (_, unedited) = parse_csv(&cli_csv_as_fmu_steps(&model));
    assert_ne!(bits(&expected), bits(&unedited));
    unsafe {
        assert_eq!((api.SetupExperiment)(inst.c, 0, 0.0, 0.0, 0, 0.0), fmi2OK);
        assert_eq!((api.EnterInitializationMode)(inst.c), fmi2OK);
        assert_eq!(inst.set(&vrs, &values), fmi2OK);
        assert_eq!((api.ExitInitializationMode)(inst.c), fmi2OK);
    }
    assert_eq!(inst.get(&vrs), values.to_vec());
    let rows = run_rows(&inst, &model, model.simulation.t_end);
    assert_eq!(bits(&rows), bits(&expected));
}

#[test]
fn invalid_parameters_are_reported_at_exit_initialization_mode() {
    let model = bus();
    let u = package(&model);
    let api = u.load();
    let inst = Inst::new(&api, &u, "bad-params");
    let mass = vr_of(&model, "bus.mass");
    unsafe {
        assert_eq!((api.EnterInitializationMode)(inst.c), fmi2OK);
        // NaN and infinity are refused on the spot.
        assert_eq!(inst.set(&[mass], &[f64::NAN]), fmi2Error);
        assert!(inst.env.messages().contains("expected a finite value"));
        assert_eq!((api.Reset)(inst.c), fmi2OK);
        assert_eq!((api.EnterInitializationMode)(inst.c), fmi2OK);
        // A negative mass is found when the model is rebuilt.
        assert_eq!(inst.set(&[mass], &[-1.0]), fmi2OK);
        assert_eq!((api.ExitInitializationMode)(inst.c), fmi2Error);
        let msg = inst.env.messages();
        assert!(
            msg.contains("mass") && msg.contains("expected a finite mass > 0"),
            "{msg}"
        );
        // Reset brings back the start values.
        assert_eq!((api.Reset)(inst.c), fmi2OK);
    }
    inst.setup_and_init(0.0, None);
    assert_eq!(inst.get(&[mass]), vec![500.0]);
}

#[test]
fn a_failed_step_is_discarded_with_the_last_successful_time_and_reset_clears_it() {
    let model = bus();
    let u = package(&model);
    let api = u.load();
    let inst = Inst::new(&api, &u, "discard");
    inst.setup_and_init(0.0, None);
    let vrs = output_vrs(&model);
    let h = 0.1;
    let before = outputs_after_steps(&inst, &vrs, 0.0, h, 2);
    let t1 = 2.0 * h;
    // A torque that overflows the state within the step.
    let ug = vr_of(&model, "cmg1.u_g_cmd");
    assert_eq!(inst.set(&[ug], &[1e308]), fmi2OK);
    let mut t = f64::NAN;
    unsafe {
        assert_eq!(inst.step(t1, h), fmi2Discard);
        let log = inst.env.take();
        assert!(
            log.iter()
                .any(|l| l.status == fmi2Discard && l.message.contains("failed")),
            "{log:?}"
        );
        assert_eq!(
            (api.GetRealStatus)(inst.c, fmi2LastSuccessfulTime, &mut t),
            fmi2OK
        );
        assert_eq!(t, t1);
        let mut terminated = 7;
        assert_eq!(
            (api.GetBooleanStatus)(inst.c, fmi2Terminated, &mut terminated),
            fmi2OK
        );
        assert_eq!(terminated, fmi2False);
        let mut st = fmi2OK;
        assert_eq!(
            (api.GetStatus)(inst.c, fmi2DoStepStatus, &mut st),
            fmi2Discard
        );
        // The time output is still the last successful time.
        assert_eq!(inst.get(&[0]), vec![t1]);
        // No further steps in stepFailed.
        assert_eq!(inst.step(t1, h), fmi2Error);
        // Reset clears everything: a new run reproduces the first.
        assert_eq!((api.Reset)(inst.c), fmi2OK);
    }
    inst.setup_and_init(0.0, None);
    assert_eq!(inst.get(&[ug]), vec![0.0]);
    let after = outputs_after_steps(&inst, &vrs, 0.0, h, 2);
    assert_eq!(bits(&before), bits(&after));
    unsafe {
        assert_eq!((api.Terminate)(inst.c), fmi2OK);
        assert_eq!((api.Reset)(inst.c), fmi2OK);
    }
    inst.setup_and_init(0.0, None);
    assert_eq!(
        bits(&outputs_after_steps(&inst, &vrs, 0.0, h, 2)),
        bits(&before)
    );
}

#[test]
fn two_instances_in_two_threads_match_the_cli() {
    let model = bus();
    let (_, expected) = parse_csv(&run(model.clone(), &RunOptions::default()).unwrap());
    let u = package(&model);
    let api = u.load();
    std::thread::scope(|s| {
        let handles: Vec<_> = (0..2)
            .map(|k| {
                let (api, u, model) = (&api, &u, &model);
                s.spawn(move || {
                    let inst = Inst::new(api, u, &format!("thread{k}"));
                    inst.setup_and_init(0.0, None);
                    run_rows(&inst, model, model.simulation.t_end)
                })
            })
            .collect();
        for h in handles {
            assert_eq!(bits(&h.join().unwrap()), bits(&expected));
        }
    });
}

#[test]
fn null_pointers_unknown_references_and_bad_values_are_errors_with_a_log_line() {
    let model = bus();
    let u = package(&model);
    let api = u.load();
    let inst = Inst::new(&api, &u, "errors");
    inst.setup_and_init(0.0, None);
    let mut v = [0.0f64; 2];
    let vr = [1u32, 2];
    unsafe {
        // NULL component: an error (there is no logger to report to).
        assert_eq!(
            (api.GetReal)(null_mut(), vr.as_ptr(), 2, v.as_mut_ptr()),
            fmi2Error
        );
        assert_eq!(inst.step(0.0, 0.0), fmi2Error);
        assert_eq!((api.DoStep)(null_mut(), 0.0, 0.1, 0), fmi2Error);
        assert_eq!((api.Reset)(null_mut()), fmi2Error);
        assert_eq!((api.Terminate)(null_mut()), fmi2Error);
        assert_eq!(
            (api.SetReal)(null_mut(), vr.as_ptr(), 2, v.as_ptr()),
            fmi2Error
        );
        (api.FreeInstance)(null_mut());
        let _ = inst.env.take();
        let reset_and_init = || {
            assert_eq!((api.Reset)(inst.c), fmi2OK);
            inst.setup_and_init(0.0, None);
        };
        // NULL arrays with nvr > 0.
        assert_eq!((api.GetReal)(inst.c, null(), 2, v.as_mut_ptr()), fmi2Error);
        assert!(inst.env.messages().contains("vr is NULL"));
        reset_and_init();
        assert_eq!((api.GetReal)(inst.c, vr.as_ptr(), 2, null_mut()), fmi2Error);
        assert!(inst.env.messages().contains("value is NULL"));
        reset_and_init();
        assert_eq!((api.SetReal)(inst.c, vr.as_ptr(), 2, null()), fmi2Error);
        assert!(inst.env.messages().contains("value is NULL"));
        reset_and_init();
        // nvr = 0 with NULL arrays is fine.
        assert_eq!((api.GetReal)(inst.c, null(), 0, null_mut()), fmi2OK);
        // Unknown value reference.
        let bad = [inst.n_vars as u32 + 5];
        assert_eq!(
            (api.GetReal)(inst.c, bad.as_ptr(), 1, v.as_mut_ptr()),
            fmi2Error
        );
        assert!(inst.env.messages().contains("unknown value reference"));
        reset_and_init();
        // Only the Enumerations are Integer variables; no Boolean variables.
        let mut iv = [0i32];
        assert_eq!(
            (api.GetInteger)(inst.c, vr.as_ptr(), 1, iv.as_mut_ptr()),
            fmi2Error
        );
        assert!(inst.env.messages().contains("is not an Integer variable"));
        reset_and_init();
        assert_eq!(
            (api.SetBoolean)(inst.c, vr.as_ptr(), 1, iv.as_ptr()),
            fmi2Error
        );
        assert!(inst.env.messages().contains("no Boolean variables"));
        reset_and_init();
        // Step sizes <= 0, NaN.
        for h in [0.0, -0.1, f64::NAN, f64::INFINITY] {
            assert_eq!(inst.step(0.0, h), fmi2Error, "h = {h}");
            assert!(inst.env.messages().contains("communicationStepSize"));
            reset_and_init();
        }
        // NaN and infinite inputs.
        let input = vr_of(&model, "cmg1.u_g_cmd");
        for x in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            assert_eq!(inst.set(&[input], &[x]), fmi2Error);
            assert!(inst.env.messages().contains("expected a finite value"));
            reset_and_init();
        }
        assert_eq!(inst.get(&[input]), vec![0.0]);
        // Directional derivatives: of outputs by inputs only.
        let mut d = [0.0];
        let u_g = vr_of(&model, "cmg1.u_g");
        assert_eq!(
            (api.GetDirectionalDerivative)(
                inst.c,
                [u_g].as_ptr(),
                1,
                [input].as_ptr(),
                1,
                [2.0].as_ptr(),
                d.as_mut_ptr()
            ),
            fmi2OK
        );
        // Torque drive: u_g is its command, so the derivative is exactly the
        // direction (a central difference of a linear function, round-off
        // ~1e-16 / 1e-3).
        assert!((d[0] - 2.0).abs() < 1e-12, "{}", d[0]);
        assert_eq!(
            (api.GetDirectionalDerivative)(
                inst.c,
                vr.as_ptr(),
                1,
                vr.as_ptr(),
                1,
                d.as_ptr(),
                d.as_mut_ptr()
            ),
            fmi2Error
        );
        assert!(inst.env.messages().contains("is not an input"));
        reset_and_init();
        // Input derivatives: order 1 of an input; output derivatives: order
        // 1 of an output.
        let order = [1];
        assert_eq!(
            (api.SetRealInputDerivatives)(inst.c, [input].as_ptr(), 1, order.as_ptr(), d.as_ptr()),
            fmi2OK
        );
        assert_eq!(
            (api.SetRealInputDerivatives)(inst.c, [input].as_ptr(), 1, [2].as_ptr(), d.as_ptr()),
            fmi2Error
        );
        assert!(inst.env.messages().contains("expected order 1"));
        reset_and_init();
        assert_eq!(
            (api.GetRealOutputDerivatives)(inst.c, vr.as_ptr(), 1, order.as_ptr(), d.as_mut_ptr()),
            fmi2OK
        );
        assert_eq!(
            (api.GetRealOutputDerivatives)(
                inst.c,
                [input].as_ptr(),
                1,
                order.as_ptr(),
                d.as_mut_ptr()
            ),
            fmi2Error
        );
        assert!(inst.env.messages().contains("is not an output"));
        reset_and_init();
        // Unknown log category.
        let cat = CString::new("noSuchCategory").unwrap();
        let cats = [cat.as_ptr()];
        assert_eq!(
            (api.SetDebugLogging)(inst.c, 1, 1, cats.as_ptr()),
            fmi2Error
        );
        assert!(inst.env.messages().contains("unknown log category"));
        reset_and_init();
        let cat = CString::new("logAll").unwrap();
        let cats = [cat.as_ptr()];
        assert_eq!((api.SetDebugLogging)(inst.c, 0, 1, cats.as_ptr()), fmi2OK);
        assert_eq!((api.SetDebugLogging)(inst.c, 1, 0, null()), fmi2OK);
    }
}

#[test]
fn the_communication_point_is_compared_with_a_tolerance() {
    let model = bus();
    let u = package(&model);
    let api = u.load();
    let inst = Inst::new(&api, &u, "tolerance");
    inst.setup_and_init(0.0, Some(1.0));
    // An importer that accumulates t += h drifts by ulps: accepted.
    let h = 0.1;
    let mut t = 0.0;
    for _ in 0..10 {
        assert_eq!(inst.step(t, h), fmi2OK, "{}", inst.env.messages());
        t += h;
    }
    assert_ne!(
        t, 1.0,
        "the accumulated time should have drifted for this test"
    );
    assert!((inst.get(&[0])[0] - 1.0).abs() < 1e-12);
    // A communication point that is really elsewhere is refused.
    assert_eq!((unsafe { (api.Reset)(inst.c) }), fmi2OK);
    inst.setup_and_init(0.0, Some(1.0));
    assert_eq!(inst.step(0.0, h), fmi2OK);
    assert_eq!(inst.step(0.1 + 1e-6, h), fmi2Error);
    assert!(inst
        .env
        .messages()
        .contains("expected currentCommunicationPoint"));
    // Beyond the stop time.
    assert_eq!((unsafe { (api.Reset)(inst.c) }), fmi2OK);
    inst.setup_and_init(0.0, Some(1.0));
    assert_eq!(inst.step(0.0, 1.5), fmi2Error);
    assert!(inst.env.messages().contains("stopTime"));
}

#[test]
fn logger_is_called_with_the_component_environment_and_percent_s() {
    let model = bus();
    let u = package(&model);
    let api = u.load();
    let inst = Inst::new(&api, &u, "inst%d%n");
    // A message that contains format directives from the caller.
    let cat = CString::new("%s%s%n%n").unwrap();
    let cats = [cat.as_ptr()];
    unsafe {
        assert_eq!(
            (api.SetDebugLogging)(inst.c, 1, 1, cats.as_ptr()),
            fmi2Error
        );
    }
    let log = inst.env.take();
    // Every call used "%s" (the info line of fmi2Instantiate included).
    assert!(log.len() >= 2, "{log:?}");
    assert!(log.iter().all(|l| l.format == "%s"), "{log:?}");
    let l = log.last().unwrap();
    assert_eq!(l.instance, "inst%d%n");
    assert_eq!(l.status, fmi2Error);
    assert_eq!(l.category, "logStatusError");
    assert!(l.message.contains("\"%s%s%n%n\""), "{}", l.message);
}

#[test]
fn a_null_logger_is_never_called() {
    let model = bus();
    let u = package(&model);
    let api = u.load();
    let env = Env::default();
    let mut cb = callbacks(&env);
    cb.logger = None;
    let name = CString::new("quiet").unwrap();
    let guid = CString::new(u.guid()).unwrap();
    let uri = CString::new(u.resource_uri()).unwrap();
    unsafe {
        let c = (api.Instantiate)(
            name.as_ptr(),
            fmi2CoSimulation,
            guid.as_ptr(),
            uri.as_ptr(),
            &cb,
            0,
            1,
        );
        assert!(!c.is_null());
        assert_eq!((api.DoStep)(c, 0.0, 0.1, 0), fmi2Error);
        (api.FreeInstance)(c);
        // Instantiation failures with no logger: NULL, no crash.
        let bad = CString::new("{wrong}").unwrap();
        let c = (api.Instantiate)(
            name.as_ptr(),
            fmi2CoSimulation,
            bad.as_ptr(),
            uri.as_ptr(),
            &cb,
            0,
            1,
        );
        assert!(c.is_null());
        // NULL callbacks struct.
        let c = (api.Instantiate)(
            name.as_ptr(),
            fmi2CoSimulation,
            guid.as_ptr(),
            uri.as_ptr(),
            null(),
            0,
            1,
        );
        assert!(c.is_null());
    }
}

fn try_instantiate(api: &Api, env: &Env, guid: &str, uri: &str, kind: fmi2Type) -> fmi2Component {
    let cb = callbacks(env);
    let name = CString::new("inst").unwrap();
    let guid = CString::new(guid).unwrap();
    let uri = CString::new(uri).unwrap();
    unsafe { (api.Instantiate)(name.as_ptr(), kind, guid.as_ptr(), uri.as_ptr(), &cb, 0, 0) }
}

#[test]
fn resource_locations_in_every_uri_form_and_instantiation_failures() {
    let model = bus();
    let u = package(&model);
    let api = u.load();
    let env = Env::default();
    // A copy of the unzipped FMU under a path with a space and non-ASCII.
    let odd = u.dir.path().join("dir with space é");
    std::fs::create_dir_all(odd.join("resources")).unwrap();
    std::fs::copy(
        u.root.join("resources/model.json"),
        odd.join("resources/model.json"),
    )
    .unwrap();
    let res = odd.join("resources");
    let plain = res.to_str().unwrap().to_string();
    let encoded: String = plain
        .bytes()
        .map(|b| match b {
            b'a'..=b'z' | b'A'..=b'Z' | b'0'..=b'9' | b'/' | b'-' | b'_' | b'.' => {
                (b as char).to_string()
            }
            _ => format!("%{b:02X}"),
        })
        .collect();
    assert!(encoded.contains("%20") && encoded.contains("%C3%A9"));
    for uri in [
        format!("file://{encoded}"),
        format!("file:{encoded}"),
        format!("file://localhost{encoded}"),
        format!("file://{encoded}/"),
    ] {
        let c = try_instantiate(&api, &env, &u.guid(), &uri, fmi2CoSimulation);
        assert!(!c.is_null(), "{uri}: {}", env.messages());
        unsafe { (api.FreeInstance)(c) };
    }
    let guid = u.guid();
    let cases: Vec<(String, String, fmi2Type, &str)> = vec![
        (
            guid.clone(),
            u.resource_uri(),
            fmi2ModelExchange,
            "co-simulation only",
        ),
        (
            "{00000000-0000-0000-0000-000000000000}".into(),
            u.resource_uri(),
            fmi2CoSimulation,
            "GUID mismatch",
        ),
        (
            guid.clone(),
            format!("file://{}", u.dir.path().display()),
            fmi2CoSimulation,
            "cannot read the model",
        ),
        (
            guid.clone(),
            "http://example.com/resources".into(),
            fmi2CoSimulation,
            "expected a file URI",
        ),
        (
            guid.clone(),
            "file://otherhost/resources".into(),
            fmi2CoSimulation,
            "local file URI",
        ),
    ];
    for (g, uri, kind, why) in cases {
        let c = try_instantiate(&api, &env, &g, &uri, kind);
        assert!(c.is_null(), "{uri}");
        let m = env.messages();
        assert!(m.contains(why), "expected \"{why}\" in {m}");
    }
    // A corrupt model file (with its own GUID: the GUID is compared
    // before the text is parsed).
    let corrupt = "{ \"name\": 3 ";
    std::fs::write(odd.join("resources/model.json"), corrupt).unwrap();
    let c = try_instantiate(
        &api,
        &env,
        &gyroflex::fmi_meta::guid_of_json(corrupt),
        &format!("file://{encoded}"),
        fmi2CoSimulation,
    );
    assert!(c.is_null());
    assert!(env.messages().contains("corrupt model"));
    // With the packaged GUID it is refused for the GUID.
    let c = try_instantiate(
        &api,
        &env,
        &guid,
        &format!("file://{encoded}"),
        fmi2CoSimulation,
    );
    assert!(c.is_null());
    assert!(env.messages().contains("GUID mismatch"));
}

#[test]
fn strings_from_get_string_stay_valid_until_the_next_call() {
    let model = bus();
    let u = package(&model);
    let api = u.load();
    let inst = Inst::new(&api, &u, "strings");
    inst.setup_and_init(0.0, None);
    let name = vr_of(&model, "info.model_name");
    let version = vr_of(&model, "info.engine_version");
    let mut p: [fmi2String; 2] = [null(); 2];
    unsafe {
        assert_eq!(
            (api.GetString)(inst.c, [name, version].as_ptr(), 2, p.as_mut_ptr()),
            fmi2OK
        );
        // Other calls in between.
        assert_eq!(inst.step(0.0, 0.1), fmi2OK);
        inst.get(&output_vrs(&model));
        assert_eq!(CStr::from_ptr(p[0]).to_str(), Ok("bus_4vscmg"));
        assert_eq!(CStr::from_ptr(p[1]).to_str(), Ok(env!("CARGO_PKG_VERSION")));
        // A real variable is not a string.
        let mut q = [null()];
        assert_eq!(
            (api.GetString)(inst.c, [1].as_ptr(), 1, q.as_mut_ptr()),
            fmi2Error
        );
        assert!(inst.env.messages().contains("is not a String variable"));
        // A string constant cannot be set.
        assert_eq!((api.Reset)(inst.c), fmi2OK);
        let s = CString::new("x").unwrap();
        assert_eq!(
            (api.SetString)(inst.c, [name].as_ptr(), 1, [s.as_ptr()].as_ptr()),
            fmi2Error
        );
    }
}

/// `fmi2SetupExperiment`'s tolerance sets the adaptive integrator's
/// relative tolerance: the FMU then reproduces the CLI run of the model
/// with `solver.rtol` at that value bit for bit (and differs from the run
/// at the model's own tolerance). With RK4 it is ignored; a tolerance that
/// is not finite and positive is an error.
#[test]
fn the_experiment_tolerance_sets_the_adaptive_integrators_rtol() {
    use gyroflex::model::schema::Method;
    let base = bus();
    let mut spec = base.spec.clone();
    spec.solver.method = Method::Dopri5;
    spec.solver.rtol = 1e-5;
    spec.solver.atol = 1e-12;
    let model = Model::from_spec(&spec).unwrap();
    spec.solver.rtol = 1e-11;
    let tight = Model::from_spec(&spec).unwrap();
    use gyroflex::cli::simulate::run_stepped;
    let (_, own) = parse_csv(&run_stepped(model.clone(), &RunOptions::default()).unwrap());
    let (_, expected) = parse_csv(&run_stepped(tight, &RunOptions::default()).unwrap());
    assert_ne!(bits(&own), bits(&expected));
    let u = package(&model);
    let api = u.load();
    let inst = Inst::new(&api, &u, "tolerance");
    unsafe {
        assert_eq!(
            (api.SetupExperiment)(inst.c, fmi2True, -1.0, 0.0, fmi2False, 0.0),
            fmi2Error
        );
        assert!(inst
            .env
            .messages()
            .contains("expected a finite tolerance > 0"));
        // After fmi2Error the state machine allows reset, not a new setup.
        assert_eq!((api.Reset)(inst.c), fmi2OK);
        assert_eq!(
            (api.SetupExperiment)(inst.c, fmi2True, 1e-11, 0.0, fmi2False, 0.0),
            fmi2OK
        );
        assert_eq!((api.EnterInitializationMode)(inst.c), fmi2OK);
        assert_eq!((api.ExitInitializationMode)(inst.c), fmi2OK);
    }
    let rows = run_rows(&inst, &model, model.simulation.t_end);
    assert_eq!(bits(&rows), bits(&expected));
    // RK4: the tolerance changes nothing.
    let rk4 = bus();
    let (_, expected) = parse_csv(&run(rk4.clone(), &RunOptions::default()).unwrap());
    let u = package(&rk4);
    let api = u.load();
    let inst = Inst::new(&api, &u, "tolerance-rk4");
    unsafe {
        assert_eq!(
            (api.SetupExperiment)(inst.c, fmi2True, 1e-3, 0.0, fmi2False, 0.0),
            fmi2OK
        );
        assert_eq!((api.EnterInitializationMode)(inst.c), fmi2OK);
        assert_eq!((api.ExitInitializationMode)(inst.c), fmi2OK);
    }
    let rows = run_rows(&inst, &rk4, rk4.simulation.t_end);
    assert_eq!(bits(&rows), bits(&expected));
}
