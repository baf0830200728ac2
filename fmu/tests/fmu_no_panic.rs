//! No panic is reachable from an entry point with what the importer
//! controls: a model whose chosen formulation cannot run it is refused by
//! `fmi2Instantiate` (NULL, `fmi2Error` logged, no panic), a parameter
//! choosing it by `fmi2ExitInitializationMode`, and a serialized state
//! with a value no parameter can take by `fmi2SetFMUstate` — each with
//! `fmi2Error` and a log line, never `fmi2Fatal`.

mod common;

use common::*;
use gyroflex::model::schema::Formulation;
use gyroflex::model::Model;
use gyroflex_fmu::fmi2::*;
use gyroflex_fmu::instance::{Instance, Logger};
use std::ffi::CString;
use std::ptr::null_mut;

/// A model the recursion refuses (`recursive::Unsupported`): the
/// flexible-array bus with a fully coupled imbalanced wheel on a flexible
/// node (docs/recursive.md §4), with `formulation`.
fn refused_model(formulation: Formulation) -> Model {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../models/bus_4vscmg_flex_arrays.toml");
    let mut text = std::fs::read_to_string(path).unwrap();
    text.push_str(
        r#"
[[vscmg]]
name = "imbalanced"
body = "array_left"
node = "tip"
gimbal_axis = [0.0, 0.0, 1.0]
spin_axis = [1.0, 0.0, 0.0]
mass = 2.0
wheel_mass = 1.0
I_Gg = 0.01
I_Ws = 0.02
I_Wt = 0.01
Omega0 = 300.0
imbalance = { model = "fully_coupled", U_s = 1.0e-4, U_d = 2.0e-5 }
"#,
    );
    let mut spec =
        gyroflex::model::load::parse_str(&text, gyroflex::model::load::Format::Toml, "<refused>")
            .unwrap();
    spec.solver.formulation = formulation;
    let m = Model::from_spec(&spec).unwrap();
    assert!(gyroflex::recursive::Workspace::try_new(&m).is_err());
    m
}

#[test]
fn the_recursion_on_a_model_it_refuses_is_not_a_runnable_model() {
    let m = refused_model(Formulation::Recursive);
    assert!(gyroflex::simulation::formulation_for(&m).is_err());
    assert!(gyroflex::package::check_runnable(&m).is_err());
    let e = Instance::try_from_model(
        "a",
        "{guid}".into(),
        m,
        Logger {
            logger: None,
            env: null_mut(),
        },
        false,
    )
    .err()
    .expect("refused");
    assert!(e.contains("solver.formulation"), "{e}");
}

#[test]
fn instantiate_refuses_a_model_its_formulation_cannot_run_with_an_error_line() {
    // Packaging refuses the model, so write its JSON into the FMU of the
    // same model with the global formulation.
    let global = refused_model(Formulation::Global);
    let recursive = refused_model(Formulation::Recursive);
    let err = gyroflex::package::build_fmu(
        &recursive,
        &std::env::temp_dir().join("never-written.fmu"),
        &gyroflex::package::PackageOptions {
            library: Some(cdylib()),
        },
    )
    .unwrap_err();
    assert!(err.contains("solver.formulation"), "{err}");
    let mut u = package(&global);
    std::fs::write(
        u.root.join("resources/model.json"),
        gyroflex::package::description::canonical_json(&recursive.spec),
    )
    .unwrap();
    u.model = recursive;
    let api = u.load();
    let env = Env::default();
    let cb = callbacks(&env);
    let (n, g) = (
        CString::new("refused").unwrap(),
        CString::new(u.guid()).unwrap(),
    );
    let r = CString::new(u.resource_uri()).unwrap();
    let c = unsafe { (api.Instantiate)(n.as_ptr(), 1, g.as_ptr(), r.as_ptr(), &cb, 0, 0) };
    assert!(c.is_null());
    let log = env.take();
    assert_eq!(log.len(), 1, "{log:?}");
    assert_eq!(log[0].status, fmi2Error, "{log:?}");
    assert_eq!(log[0].category, "logStatusError");
    assert!(log[0].message.starts_with("fmi2Instantiate: "), "{log:?}");
    assert!(log[0].message.contains("recursive"), "{log:?}");
    assert!(!log[0].message.contains("panic"), "{log:?}");
}

#[test]
fn a_formulation_parameter_it_cannot_run_is_an_error_and_reset_recovers() {
    let model = refused_model(Formulation::Global);
    let u = package(&model);
    let api = u.load();
    let inst = Inst::new(&api, &u, "param");
    let f = vr_of(&model, "solver.formulation");
    unsafe {
        assert_eq!((api.SetupExperiment)(inst.c, 0, 0.0, 0.0, 0, 0.0), fmi2OK);
        assert_eq!((api.EnterInitializationMode)(inst.c), fmi2OK);
        // An Enumeration: set as an Integer, 1 = recursive.
        assert_eq!(
            (api.SetInteger)(inst.c, [f].as_ptr(), 1, [1].as_ptr()),
            fmi2OK
        );
        assert_eq!((api.ExitInitializationMode)(inst.c), fmi2Error);
        let log = inst.env.take();
        assert!(
            log.iter().any(|l| l.status == fmi2Error
                && l.message.contains("recursive")
                && !l.message.contains("panic")),
            "{log:?}"
        );
        assert_eq!((api.Reset)(inst.c), fmi2OK);
    }
    inst.setup_and_init(0.0, None);
    assert_eq!(inst.step(0.0, 0.01), fmi2OK);
}

#[test]
fn a_serialized_state_with_an_impossible_parameter_value_is_an_error() {
    let model = Model::from_file(
        &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../models/bus_4vscmg.toml"),
    )
    .unwrap();
    let u = package(&model);
    let api = u.load();
    let inst = Inst::new(&api, &u, "state");
    inst.setup_and_init(0.0, None);
    let table = gyroflex::parameters::FmuTable::new(&model);
    let k = table
        .params()
        .position(|(_, _, v)| v.name == "solver.formulation")
        .unwrap();
    unsafe {
        let mut st: fmi2FMUstate = null_mut();
        assert_eq!((api.GetFMUstate)(inst.c, &mut st), fmi2OK);
        let mut size = 0usize;
        assert_eq!((api.SerializedFMUstateSize)(inst.c, st, &mut size), fmi2OK);
        let mut buf = vec![0 as std::os::raw::c_char; size];
        assert_eq!(
            (api.SerializeFMUstate)(inst.c, st, buf.as_mut_ptr(), size),
            fmi2OK
        );
        // Magic, GUID length and text, two flag bytes, three times, the
        // parameter count, then the parameters.
        let at = 8 + 8 + u.guid().len() + 2 + 3 * 8 + 8 + 8 * k;
        let code = f64::from_le_bytes(std::array::from_fn(|i| buf[at + i] as u8));
        assert_eq!(code, 2.0, "solver.formulation = auto");
        for (i, b) in 7.0f64.to_le_bytes().into_iter().enumerate() {
            buf[at + i] = b as std::os::raw::c_char;
        }
        let mut bad: fmi2FMUstate = null_mut();
        assert_eq!(
            (api.DeSerializeFMUstate)(inst.c, buf.as_ptr(), size, &mut bad),
            fmi2OK
        );
        assert_eq!((api.SetFMUstate)(inst.c, bad), fmi2Error);
        let log = inst.env.take();
        assert!(
            log.iter().any(|l| l.status == fmi2Error
                && l.message.starts_with("fmi2SetFMUstate: solver.formulation")),
            "{log:?}"
        );
        // The instance is in error, not fatal: a good state still restores.
        assert_eq!((api.SetFMUstate)(inst.c, st), fmi2OK);
        assert_eq!(inst.step(0.0, 0.01), fmi2OK);
        assert_eq!((api.FreeFMUstate)(inst.c, &mut bad), fmi2OK);
        assert_eq!((api.FreeFMUstate)(inst.c, &mut st), fmi2OK);
    }
}
