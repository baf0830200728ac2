//! Issue #11, the FMU's part: the GUID is compared before the model is
//! built, a deserialized FMU state is validated, communication points and
//! step sizes are checked against the step, every declared start is what
//! the FMU returns, Enumerations are Integers, `logAll` logs every call.

mod common;

use common::*;
use gyroflex::model::schema::Method;
use gyroflex::model::Model;
use gyroflex_fmu::fmi2::*;
use quick_xml::events::Event;
use std::collections::BTreeMap;
use std::ffi::{CStr, CString};
use std::os::raw::c_char;
use std::ptr::{null, null_mut};

fn model_file(name: &str) -> std::path::PathBuf {
    models()
        .into_iter()
        .find(|p| p.ends_with(name))
        .unwrap_or_else(|| panic!("no model {name}"))
}

/// The built-in bus with the fixed-step RK4 at 1 ms that these tests were
/// written for (its file's default is DOP853): step counts and the
/// method's enumeration value are then exact.
fn bus() -> Model {
    with_rk4(&shortened(&model_file("bus_4vscmg.toml"), 1.0))
}

fn instantiate(api: &Api, env: &Env, guid: &str, uri: &str) -> fmi2Component {
    let cb = callbacks(env);
    let name = CString::new("inst").unwrap();
    let guid = CString::new(guid).unwrap();
    let uri = CString::new(uri).unwrap();
    unsafe {
        (api.Instantiate)(
            name.as_ptr(),
            fmi2CoSimulation,
            guid.as_ptr(),
            uri.as_ptr(),
            &cb,
            0,
            0,
        )
    }
}

/// A `model.json` replaced by another model (one whose build fails, as a
/// huge one would take the host down) is refused for its GUID, without
/// building it: the error is the GUID's, not the builder's.
#[test]
fn instantiate_compares_the_guid_before_building_the_model() {
    let model = bus();
    let u = package(&model);
    let api = u.load();
    let env = Env::default();
    let mut spec = model.spec.clone();
    spec.bodies[0].mass = -1.0;
    let other = gyroflex::package::description::canonical_json(&spec);
    std::fs::write(u.root.join("resources/model.json"), &other).unwrap();
    let c = instantiate(&api, &env, &u.guid(), &u.resource_uri());
    assert!(c.is_null());
    let m = env.messages();
    assert!(m.contains("GUID mismatch"), "{m}");
    assert!(
        !m.contains("invalid model"),
        "built before the GUID check: {m}"
    );
    // The replaced file is that model: with its own GUID, the builder
    // refuses it.
    let own = gyroflex::fmi_meta::guid_of_json(&other);
    let c = instantiate(&api, &env, &own, &u.resource_uri());
    assert!(c.is_null());
    let m = env.messages();
    assert!(m.contains("invalid model") && m.contains("mass"), "{m}");
}

/// An FMU state serialized by this FMU, as bytes.
fn serialized(inst: &Inst) -> Vec<u8> {
    let api = inst.api;
    unsafe {
        let mut st: fmi2FMUstate = null_mut();
        assert_eq!((api.GetFMUstate)(inst.c, &mut st), fmi2OK);
        let mut size = 0usize;
        assert_eq!((api.SerializedFMUstateSize)(inst.c, st, &mut size), fmi2OK);
        let mut buf = vec![0 as c_char; size];
        assert_eq!(
            (api.SerializeFMUstate)(inst.c, st, buf.as_mut_ptr(), size),
            fmi2OK
        );
        assert_eq!((api.FreeFMUstate)(inst.c, &mut st), fmi2OK);
        buf.into_iter().map(|b| b as u8).collect()
    }
}

/// Offsets into a serialized FMU state (`Saved::to_bytes`, then
/// `Snapshot::to_bytes`).
struct Layout {
    machine: usize,
    stop_flag: usize,
    times: usize,
    params: usize,
    input_flags: usize,
    snapshot_t: usize,
    nx: usize,
}

fn layout(model: &Model, guid: &str) -> Layout {
    let machine = 16 + guid.len();
    let table = gyroflex::parameters::FmuTable::new(model);
    let np = table.params().count();
    let params = machine + 2 + 24 + 8;
    // The input-set flags: a count, then one byte per variable.
    let input_flags = params + 8 * np + 8;
    let snapshot = input_flags + table.variables.len() + 8;
    Layout {
        machine,
        stop_flag: machine + 1,
        times: machine + 2,
        params,
        input_flags,
        snapshot_t: snapshot + 24,
        nx: gyroflex::simulation::Simulation::new(model.clone())
            .state()
            .x
            .len(),
    }
}

fn put(b: &mut [u8], at: usize, x: f64) {
    b[at..at + 8].copy_from_slice(&x.to_le_bytes());
}

/// Deserializes and sets `bytes`: the status of each call and the log.
fn deserialize_and_set(inst: &Inst, bytes: &[u8]) -> (fmi2Status, fmi2Status, String) {
    let api = inst.api;
    unsafe {
        let mut st: fmi2FMUstate = null_mut();
        let d = (api.DeSerializeFMUstate)(
            inst.c,
            bytes.as_ptr() as *const c_char,
            bytes.len(),
            &mut st,
        );
        let s = if d == fmi2OK {
            let s = (api.SetFMUstate)(inst.c, st);
            assert_eq!((api.FreeFMUstate)(inst.c, &mut st), fmi2OK);
            s
        } else {
            assert!(st.is_null());
            fmi2Error
        };
        (d, s, inst.env.messages())
    }
}

/// NaN or infinite times, state entries, inputs and parameters, a machine
/// state that cannot be saved and a bad flag byte: each refused by
/// fmi2DeSerializeFMUstate or fmi2SetFMUstate with fmi2Error and a reason,
/// never fmi2Fatal or a panic; the good state still restores after.
#[test]
fn a_deserialized_state_is_validated() {
    let model = bus();
    let u = package(&model);
    let api = u.load();
    let inst = Inst::new(&api, &u, "validate");
    inst.setup_and_init(0.0, Some(1.0));
    assert_eq!(inst.step(0.0, 0.1), fmi2OK);
    let good = serialized(&inst);
    let l = layout(&model, &u.guid());
    let table = gyroflex::parameters::FmuTable::new(&model);
    let mass = table
        .params()
        .position(|(_, _, v)| v.name == "bus.mass")
        .unwrap();
    let input = l.snapshot_t + 8 * (1 + l.nx);
    type Edit = Box<dyn Fn(&mut Vec<u8>)>;
    let f64_at = |at: usize, x: f64| -> Edit { Box::new(move |b: &mut Vec<u8>| put(b, at, x)) };
    let byte_at = |at: usize, x: u8| -> Edit { Box::new(move |b: &mut Vec<u8>| b[at] = x) };
    let cases: Vec<(&str, Edit, &str)> = vec![
        (
            "machine = error",
            byte_at(l.machine, 32),
            "bad machine state",
        ),
        (
            "machine = fatal",
            byte_at(l.machine, 64),
            "bad machine state",
        ),
        ("machine = 3", byte_at(l.machine, 3), "bad machine state"),
        ("stop flag = 2", byte_at(l.stop_flag, 2), "stop-time flag"),
        (
            "input flag = 2",
            byte_at(l.input_flags, 2),
            "bad input flag 2",
        ),
        (
            "last successful time NaN",
            f64_at(l.times, f64::NAN),
            "last successful time is not finite",
        ),
        (
            "start time inf",
            f64_at(l.times + 8, f64::INFINITY),
            "start time is not finite",
        ),
        (
            "stop time -inf",
            f64_at(l.times + 16, f64::NEG_INFINITY),
            "stop time is not finite",
        ),
        (
            "stop before start",
            f64_at(l.times + 16, -1.0),
            "before the start",
        ),
        (
            "time NaN",
            f64_at(l.snapshot_t, f64::NAN),
            "the time is not finite",
        ),
        (
            "time inf",
            f64_at(l.snapshot_t, f64::INFINITY),
            "the time is not finite",
        ),
        (
            "state entry NaN",
            f64_at(l.snapshot_t + 8, f64::NAN),
            "state entry 0 is not finite",
        ),
        ("input NaN", f64_at(input, f64::NAN), "input 0"),
        ("input -inf", f64_at(input, f64::NEG_INFINITY), "input 0"),
        (
            "parameter NaN",
            f64_at(l.params + 8 * mass, f64::NAN),
            "bus.mass: expected a finite value",
        ),
    ];
    for (what, edit, want) in cases {
        let mut b = good.clone();
        edit(&mut b);
        let (d, s, log) = deserialize_and_set(&inst, &b);
        assert!(d == fmi2Error || s == fmi2Error, "{what}: accepted");
        assert!(log.contains(want), "{what}: expected \"{want}\" in {log}");
        assert!(!log.contains("panic"), "{what}: {log}");
        // Back to a good state: fmi2SetFMUstate is allowed in error.
        let (d, s, log) = deserialize_and_set(&inst, &good);
        assert_eq!((d, s), (fmi2OK, fmi2OK), "{what}: {log}");
    }
    assert_eq!(inst.step(0.1, 0.1), fmi2OK, "{}", inst.env.messages());
}

/// A parameter that is NaN in a state saved before initialization (where
/// parameters stay pending) is refused by fmi2SetFMUstate too.
#[test]
fn a_non_finite_parameter_in_a_state_saved_before_initialization_is_refused() {
    let model = bus();
    let u = package(&model);
    let api = u.load();
    let inst = Inst::new(&api, &u, "pending");
    let good = serialized(&inst);
    let l = layout(&model, &u.guid());
    let table = gyroflex::parameters::FmuTable::new(&model);
    let k = table
        .params()
        .position(|(_, _, v)| v.name == "cmg1.Omega0")
        .unwrap();
    let mut b = good.clone();
    put(&mut b, l.params + 8 * k, f64::INFINITY);
    let (d, s, log) = deserialize_and_set(&inst, &b);
    assert_eq!((d, s), (fmi2OK, fmi2Error), "{log}");
    assert!(
        log.contains("cmg1.Omega0: expected a finite value"),
        "{log}"
    );
    let (d, s, log) = deserialize_and_set(&inst, &good);
    assert_eq!((d, s), (fmi2OK, fmi2OK), "{log}");
    inst.setup_and_init(0.0, None);
    let p = vr_of(&model, "cmg1.Omega0");
    assert_eq!(inst.get(&[p]), vec![600.0]);
}

/// Runs `f` in a thread and fails if it takes longer than `secs` (a
/// doStep that never returns must fail the test, not hang it).
fn within<T: Send + 'static>(secs: u64, f: impl FnOnce() -> T + Send + 'static) -> T {
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(f());
    });
    rx.recv_timeout(std::time::Duration::from_secs(secs))
        .expect("the call did not return in time")
}

/// At t = 1e9 a communication point half a step away is refused (the
/// tolerance is relative to the step, not to |t| alone); a step below the
/// resolution of t and a step of an absurd number of internal steps are
/// refused at once (with start = stop = 1e300 such a doStep never
/// returned).
#[test]
fn communication_points_and_steps_are_checked_against_the_step() {
    let model = bus();
    let u = package(&model);
    let api = u.load();
    let inst = Inst::new(&api, &u, "points");
    let reset_and_init = |t0: f64, stop: Option<f64>| {
        assert_eq!(unsafe { (api.Reset)(inst.c) }, fmi2OK);
        inst.setup_and_init(t0, stop);
    };
    reset_and_init(1e9, None);
    assert_eq!(inst.step(1e9 + 0.05, 0.1), fmi2Error);
    assert!(inst
        .env
        .messages()
        .contains("expected currentCommunicationPoint = 1000000000"));
    reset_and_init(1e9, None);
    assert_eq!(inst.step(1e9, 0.1), fmi2OK, "{}", inst.env.messages());
    // The importer's time computed another way: a few ulps off.
    let t = inst.get(&[0])[0];
    let other = f64::from_bits(t.to_bits() + 2);
    assert_eq!(inst.step(other, 0.1), fmi2OK, "{}", inst.env.messages());
    // Below the resolution of t: t + h == t.
    reset_and_init(1e9, None);
    assert_eq!(inst.step(1e9, 1e-9), fmi2Error);
    assert!(inst.env.messages().contains("does not advance the time"));
    // Too many internal steps (RK4, solver.step = 1e-3).
    reset_and_init(0.0, None);
    assert_eq!(inst.step(0.0, 1e5), fmi2Error);
    let m = inst.env.messages();
    assert!(
        m.contains("internal steps") && m.contains("solver.step = 0.001"),
        "{m}"
    );
    drop(inst);
    // start = stop = 1e300: every step is refused at once.
    let u2 = package(&model);
    let done = within(60, move || {
        let api = u2.load();
        let inst = Inst::new(&api, &u2, "far");
        inst.setup_and_init(1e300, Some(1e300));
        let mut out = Vec::new();
        for h in [1e-3, 1.0, 1e285, 1e290] {
            let s = inst.step(1e300, h);
            out.push((h, s, inst.env.messages()));
            assert_eq!(unsafe { (api.Reset)(inst.c) }, fmi2OK);
            inst.setup_and_init(1e300, Some(1e300));
        }
        out
    });
    for (h, s, m) in done {
        assert_eq!(s, fmi2Error, "h = {h}: {m}");
        assert!(
            m.contains("does not advance")
                || m.contains("internal steps")
                || m.contains("stopTime"),
            "h = {h}: {m}"
        );
    }
}

/// A ScalarVariable of modelDescription.xml: value reference, type element
/// and its attributes.
#[derive(Debug, Default, Clone)]
struct Declared {
    name: String,
    vr: u32,
    ty: String,
    attrs: BTreeMap<String, String>,
}

fn attributes(e: &quick_xml::events::BytesStart) -> BTreeMap<String, String> {
    e.attributes()
        .map(|a| {
            let a = a.unwrap();
            (
                String::from_utf8(a.key.as_ref().to_vec()).unwrap(),
                a.unescape_value().unwrap().into_owned(),
            )
        })
        .collect()
}

/// The ScalarVariables, and the DefaultExperiment's attributes.
fn declared(xml: &str) -> (Vec<Declared>, BTreeMap<String, String>) {
    let mut r = quick_xml::Reader::from_str(xml);
    let (mut vars, mut de) = (Vec::<Declared>::new(), BTreeMap::new());
    let mut in_var = false;
    loop {
        let (e, empty) = match r.read_event().unwrap() {
            Event::Start(e) => (e.into_owned(), false),
            Event::Empty(e) => (e.into_owned(), true),
            Event::End(e) => {
                if e.name().as_ref() == b"ScalarVariable" {
                    in_var = false;
                }
                continue;
            }
            Event::Eof => break,
            _ => continue,
        };
        let a = attributes(&e);
        match e.name().as_ref() {
            b"ScalarVariable" => {
                vars.push(Declared {
                    name: a["name"].clone(),
                    vr: a["valueReference"].parse().unwrap(),
                    ..Default::default()
                });
                in_var = !empty;
            }
            b"DefaultExperiment" => de = a,
            n if in_var => {
                let v = vars.last_mut().unwrap();
                v.ty = String::from_utf8(n.to_vec()).unwrap();
                v.attrs = a;
            }
            _ => {}
        }
    }
    (vars, de)
}

/// Every declared start equals what the FMU returns after instantiation
/// (read in initialization mode, the first state the getters are allowed
/// in), for every variable of every example FMU; no start is infinite or
/// NaN. (In servo mode `<dev>.Omega_cmd` declared 0 while the FMU held
/// `Omega0`.)
#[test]
fn every_declared_start_is_what_the_fmu_returns_after_instantiation() {
    for path in models() {
        let model = Model::from_file(&path).unwrap();
        let u = package(&model);
        let xml = std::fs::read_to_string(u.root.join("modelDescription.xml")).unwrap();
        let (vars, _) = declared(&xml);
        let api = u.load();
        let inst = Inst::new(&api, &u, "starts");
        unsafe {
            assert_eq!((api.SetupExperiment)(inst.c, 0, 0.0, 0.0, 0, 0.0), fmi2OK);
            assert_eq!((api.EnterInitializationMode)(inst.c), fmi2OK);
        }
        let p = path.display();
        let mut checked = 0;
        for v in &vars {
            let Some(start) = v.attrs.get("start") else {
                continue;
            };
            let (vr, name) = ([v.vr], &v.name);
            match v.ty.as_str() {
                "Real" => {
                    let x: f64 = start.parse().unwrap();
                    assert!(x.is_finite(), "{p}: {name} start {start}");
                    let got = inst.get(&vr)[0];
                    assert_eq!(
                        got.to_bits(),
                        x.to_bits(),
                        "{p}: {name}: start {start}, FMU {got}"
                    );
                }
                "Enumeration" => {
                    let mut got = [0i32];
                    let s = unsafe { (api.GetInteger)(inst.c, vr.as_ptr(), 1, got.as_mut_ptr()) };
                    assert_eq!(s, fmi2OK, "{p}: {name}: {}", inst.env.messages());
                    assert_eq!(got[0].to_string(), *start, "{p}: {name}");
                }
                "String" => {
                    let mut got = [null()];
                    let s = unsafe { (api.GetString)(inst.c, vr.as_ptr(), 1, got.as_mut_ptr()) };
                    assert_eq!(s, fmi2OK, "{p}: {name}");
                    let got = unsafe { CStr::from_ptr(got[0]) }.to_str().unwrap();
                    assert_eq!(got, start, "{p}: {name}");
                }
                t => panic!("{p}: {name}: type {t}"),
            }
            checked += 1;
        }
        assert!(checked > 10, "{p}: {checked} starts");
    }
    // The servo model of the issue: Omega_cmd starts at Omega0.
    let model = Model::from_file(&model_file("space_robot.toml")).unwrap();
    let xml = gyroflex::package::description::model_description(&model);
    let (vars, _) = declared(&xml);
    let cmd = vars
        .iter()
        .find(|v| v.name.ends_with(".Omega_cmd"))
        .expect("a servo wheel");
    let dev = cmd.name.trim_end_matches(".Omega_cmd");
    let omega0 = vars
        .iter()
        .find(|v| v.name == format!("{dev}.Omega0"))
        .unwrap();
    assert_eq!(cmd.attrs["start"], omega0.attrs["start"]);
    assert_ne!(cmd.attrs["start"], "0");
}

/// DefaultExperiment declares a tolerance for DOPRI5 models only.
#[test]
fn the_default_experiment_has_a_tolerance_only_for_dopri5() {
    let rk4 = bus();
    let (_, de) = declared(&gyroflex::package::description::model_description(&rk4));
    assert!(!de.contains_key("tolerance"), "{de:?}");
    assert_eq!(
        de["stepSize"].parse::<f64>().unwrap(),
        rk4.simulation.dt_out
    );
    let mut spec = rk4.spec.clone();
    spec.solver.method = Method::Dopri5;
    spec.solver.rtol = 1e-7;
    let dopri5 = Model::from_spec(&spec).unwrap();
    let (_, de) = declared(&gyroflex::package::description::model_description(&dopri5));
    assert_eq!(de["tolerance"].parse::<f64>().unwrap(), 1e-7);
}

fn get_int(inst: &Inst, vr: u32) -> (fmi2Status, i32) {
    let mut v = [-7i32];
    let s = unsafe { (inst.api.GetInteger)(inst.c, [vr].as_ptr(), 1, v.as_mut_ptr()) };
    (s, v[0])
}

fn set_int(inst: &Inst, vr: u32, x: i32) -> fmi2Status {
    unsafe { (inst.api.SetInteger)(inst.c, [vr].as_ptr(), 1, [x].as_ptr()) }
}

/// `solver.method` and `solver.formulation` are Enumerations, read and
/// set with fmi2GetInteger/fmi2SetInteger: setting `solver.method` to
/// dopri5 gives the CLI's DOPRI5 run with every row ending a step (`run_stepped`) bit for bit; a value that is no item,
/// a Real access and an Integer access to a Real are errors.
#[test]
fn enumerations_are_integers_and_select_the_method() {
    use gyroflex::cli::simulate::{run_stepped, RunOptions};
    let model = bus();
    let u = package(&model);
    let api = u.load();
    let inst = Inst::new(&api, &u, "enums");
    let (method, formulation) = (
        vr_of(&model, "solver.method"),
        vr_of(&model, "solver.formulation"),
    );
    let reset = || assert_eq!(unsafe { (api.Reset)(inst.c) }, fmi2OK);
    unsafe {
        assert_eq!((api.SetupExperiment)(inst.c, 0, 0.0, 0.0, 0, 0.0), fmi2OK);
        assert_eq!((api.EnterInitializationMode)(inst.c), fmi2OK);
    }
    assert_eq!(get_int(&inst, method), (fmi2OK, 0));
    assert_eq!(get_int(&inst, formulation), (fmi2OK, 2));
    let mut x = [0.0];
    let s = unsafe { (api.GetReal)(inst.c, [method].as_ptr(), 1, x.as_mut_ptr()) };
    assert_eq!(s, fmi2Error);
    assert!(inst.env.messages().contains("is an Enumeration variable"));
    reset();
    assert_eq!(inst.set(&[formulation], &[1.0]), fmi2Error);
    assert!(inst.env.messages().contains("set it with fmi2SetInteger"));
    reset();
    for bad in [-1, 3, i32::MAX] {
        assert_eq!(set_int(&inst, method, bad), fmi2Error);
        let m = inst.env.messages();
        assert!(
            m.contains("solver.method: expected 0 (rk4), 1 (dopri5) or 2 (dop853)"),
            "{m}"
        );
        reset();
    }
    assert_eq!(set_int(&inst, formulation, 3), fmi2Error);
    reset();
    let (s, _) = get_int(&inst, 1);
    assert_eq!(s, fmi2Error, "GetInteger is not allowed in instantiated");
    reset();
    unsafe {
        assert_eq!((api.SetupExperiment)(inst.c, 0, 0.0, 0.0, 0, 0.0), fmi2OK);
        assert_eq!((api.EnterInitializationMode)(inst.c), fmi2OK);
    }
    assert_eq!(get_int(&inst, 1).0, fmi2Error);
    assert!(inst.env.messages().contains("is not an Integer variable"));
    reset();
    // dopri5 through fmi2SetInteger: the CLI's DOPRI5 run.
    let mut spec = model.spec.clone();
    spec.solver.method = Method::Dopri5;
    let dopri5 = Model::from_spec(&spec).unwrap();
    let csv = run_stepped(dopri5.clone(), &RunOptions::default()).unwrap();
    let (_, expected) = parse_csv(&csv);
    assert_eq!(set_int(&inst, method, 1), fmi2OK);
    inst.setup_and_init(0.0, None);
    assert_eq!(get_int(&inst, method), (fmi2OK, 1));
    assert_eq!(
        set_int(&inst, method, 0),
        fmi2Error,
        "fixed after initialization"
    );
    reset();
    assert_eq!(set_int(&inst, method, 1), fmi2OK);
    inst.setup_and_init(0.0, None);
    let rows = run_rows(&inst, &model, model.simulation.t_end);
    assert_eq!(rows.len(), expected.len());
    for (r, e) in rows.iter().zip(&expected) {
        let (r, e): (Vec<u64>, Vec<u64>) = (
            r.iter().map(|x| x.to_bits()).collect(),
            e.iter().map(|x| x.to_bits()).collect(),
        );
        assert_eq!(r, e);
    }
}

/// With debug logging on, category `logAll` logs every call (its name and
/// arguments in short), not just the instantiation; off, none.
#[test]
fn log_all_logs_every_call() {
    let model = bus();
    let u = package(&model);
    let api = u.load();
    let inst = Inst::new(&api, &u, "calls");
    let _ = inst.env.take();
    inst.setup_and_init(0.0, None);
    assert_eq!(inst.step(0.0, 0.1), fmi2OK);
    inst.get(&[0]);
    let log = inst.env.take();
    let calls: Vec<&str> = log
        .iter()
        .filter(|l| l.category == "logAll" && l.status == fmi2OK)
        .map(|l| l.message.as_str())
        .collect();
    assert_eq!(
        calls,
        [
            "fmi2SetupExperiment(toleranceDefined = 0, tolerance = 0, startTime = 0, stopTimeDefined = 0, stopTime = 0)",
            "fmi2EnterInitializationMode()",
            "fmi2ExitInitializationMode()",
            "fmi2DoStep(currentCommunicationPoint = 0, communicationStepSize = 0.1, noSetFMUStatePriorToCurrentPoint = 1)",
            "fmi2GetReal(nvr = 1)",
        ],
        "{log:?}"
    );
    unsafe {
        assert_eq!((api.SetDebugLogging)(inst.c, 0, 0, null()), fmi2OK);
    }
    assert_eq!(inst.step(0.1, 0.1), fmi2OK);
    inst.get(&[0]);
    let log = inst.env.take();
    assert_eq!(
        log.len(),
        1,
        "only the call that turned logging off: {log:?}"
    );
    assert!(log[0]
        .message
        .starts_with("fmi2SetDebugLogging(loggingOn = 0"));
}

/// The message for an unknown value reference gives the last valid one.
#[test]
fn an_unknown_value_reference_names_the_valid_range() {
    let model = bus();
    let u = package(&model);
    let api = u.load();
    let inst = Inst::new(&api, &u, "range");
    inst.setup_and_init(0.0, None);
    let n = inst.n_vars;
    let mut v = [0.0];
    let s = unsafe { (api.GetReal)(inst.c, [n as u32].as_ptr(), 1, v.as_mut_ptr()) };
    assert_eq!(s, fmi2Error);
    let m = inst.env.messages();
    assert!(
        m.contains(&format!(
            "unknown value reference {n} (this FMU has {n} variables, value references 0..={})",
            n - 1
        )),
        "{m}"
    );
}

/// A `model.json` that is not a regular file (a FIFO, whose read would
/// block until a writer comes) is refused at once.
#[test]
fn a_model_json_that_is_not_a_regular_file_is_refused_at_once() {
    let model = bus();
    let u = package(&model);
    let json = u.root.join("resources/model.json");
    std::fs::remove_file(&json).unwrap();
    let path = CString::new(json.to_str().unwrap()).unwrap();
    assert_eq!(unsafe { libc::mkfifo(path.as_ptr(), 0o600) }, 0);
    let m = within(60, move || {
        let api = u.load();
        let env = Env::default();
        let c = instantiate(&api, &env, &u.guid(), &u.resource_uri());
        assert!(c.is_null());
        env.messages()
    });
    assert!(m.contains("not a regular file"), "{m}");
}
