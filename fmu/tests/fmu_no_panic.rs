//! No panic is reachable from an entry point with what the importer
//! controls: a model whose chosen formulation cannot run it is refused by
//! the instance (`Instance::try_from_model`: an error naming
//! `solver.formulation`, no panic), and a serialized state with a value no
//! parameter can take by `fmi2SetFMUstate`, with `fmi2Error` and a log
//! line, never `fmi2Fatal`.
//!
//! Every model a model file can express runs in both formulations
//! (docs/recursive.md §4), so a `model.json` or a `solver.formulation`
//! parameter can no longer ask the recursion for a model it refuses; the
//! refusal is tested on a model changed in memory.

mod common;

use common::*;
use gyroflex::model::schema::Formulation;
use gyroflex::model::Model;
use gyroflex_fmu::fmi2::*;
use gyroflex_fmu::instance::{Instance, Logger};
use std::ptr::null_mut;

/// A model the recursion refuses (`recursive::Unsupported`): the
/// flexible-array bus whose left array carries its mass data both as
/// particles and as modal invariants (which no model file can write), with
/// `formulation`.
fn refused_model(formulation: Formulation) -> Model {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../models/bus_4vscmg_flex_arrays.toml");
    let mut spec = gyroflex::model::load::read_file(&path).unwrap();
    spec.solver.formulation = formulation;
    let mut m = Model::from_spec(&spec).unwrap();
    let b = m
        .bodies
        .iter()
        .position(|b| b.name == "array_left")
        .unwrap();
    let f = m.bodies[b].flex.as_mut().unwrap();
    f.invariants = Some(gyroflex::flex::invariants::ModalInvariants::from_particles(
        f,
    ));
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
