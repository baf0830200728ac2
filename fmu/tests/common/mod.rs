//! A minimal FMI 2.0 importer for the tests: packages a model with
//! `gyroflex::package`, unzips it, loads `binaries/linux64/<id>.so` with
//! `dlopen` and calls the entry points through `dlsym`.
#![allow(dead_code, non_snake_case, clippy::missing_transmute_annotations)]

use gyroflex::model::Model;
use gyroflex::package::{build_fmu, library, PackageOptions};
use gyroflex_fmu::fmi2::*;
use std::ffi::{c_void, CStr, CString};
use std::os::raw::{c_char, c_int};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

pub fn models() -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../models");
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    v.sort();
    assert!(!v.is_empty());
    v
}

/// The cdylib of this test's profile (`target/<profile>/`).
pub fn cdylib() -> PathBuf {
    library::candidate_dirs()
        .into_iter()
        .map(|d| d.join(library::LIBRARY_FILE))
        .find(|p| p.is_file())
        .expect("libgyroflex_fmu.so next to the test binary")
}

/// A packaged and unzipped FMU.
pub struct Unpacked {
    pub dir: tempfile::TempDir,
    pub fmu: PathBuf,
    pub root: PathBuf,
    pub model: Model,
}

pub fn package(model: &Model) -> Unpacked {
    let dir = tempfile::tempdir().unwrap();
    let fmu = dir.path().join(format!("{}.fmu", model.name));
    build_fmu(
        model,
        &fmu,
        &PackageOptions {
            library: Some(cdylib()),
        },
    )
    .unwrap();
    let root = dir.path().join("unzipped");
    let mut z = zip::ZipArchive::new(std::fs::File::open(&fmu).unwrap()).unwrap();
    z.extract(&root).unwrap();
    Unpacked {
        dir,
        fmu,
        root,
        model: model.clone(),
    }
}

impl Unpacked {
    pub fn resource_uri(&self) -> String {
        format!("file://{}", self.root.join("resources").display())
    }
    pub fn guid(&self) -> String {
        gyroflex::package::description::guid(&self.model.spec)
    }
    pub fn load(&self) -> Api {
        Api::load(
            &self
                .root
                .join("binaries/linux64")
                .join(format!("{}.so", self.model.name)),
        )
    }
}

type Logger6 = unsafe extern "C" fn(
    fmi2ComponentEnvironment,
    fmi2String,
    fmi2Status,
    fmi2String,
    fmi2String,
    *const c_char,
);

/// The entry points, looked up with dlsym.
pub struct Api {
    pub handle: *mut c_void,
    pub GetTypesPlatform: unsafe extern "C" fn() -> *const c_char,
    pub GetVersion: unsafe extern "C" fn() -> *const c_char,
    pub SetDebugLogging:
        unsafe extern "C" fn(fmi2Component, fmi2Boolean, usize, *const fmi2String) -> fmi2Status,
    pub Instantiate: unsafe extern "C" fn(
        fmi2String,
        fmi2Type,
        fmi2String,
        fmi2String,
        *const fmi2CallbackFunctions,
        fmi2Boolean,
        fmi2Boolean,
    ) -> fmi2Component,
    pub FreeInstance: unsafe extern "C" fn(fmi2Component),
    pub SetupExperiment:
        unsafe extern "C" fn(fmi2Component, fmi2Boolean, f64, f64, fmi2Boolean, f64) -> fmi2Status,
    pub EnterInitializationMode: unsafe extern "C" fn(fmi2Component) -> fmi2Status,
    pub ExitInitializationMode: unsafe extern "C" fn(fmi2Component) -> fmi2Status,
    pub Terminate: unsafe extern "C" fn(fmi2Component) -> fmi2Status,
    pub Reset: unsafe extern "C" fn(fmi2Component) -> fmi2Status,
    pub GetReal: unsafe extern "C" fn(fmi2Component, *const u32, usize, *mut f64) -> fmi2Status,
    pub GetInteger:
        unsafe extern "C" fn(fmi2Component, *const u32, usize, *mut c_int) -> fmi2Status,
    pub GetBoolean:
        unsafe extern "C" fn(fmi2Component, *const u32, usize, *mut c_int) -> fmi2Status,
    pub GetString:
        unsafe extern "C" fn(fmi2Component, *const u32, usize, *mut fmi2String) -> fmi2Status,
    pub SetReal: unsafe extern "C" fn(fmi2Component, *const u32, usize, *const f64) -> fmi2Status,
    pub SetInteger:
        unsafe extern "C" fn(fmi2Component, *const u32, usize, *const c_int) -> fmi2Status,
    pub SetBoolean:
        unsafe extern "C" fn(fmi2Component, *const u32, usize, *const c_int) -> fmi2Status,
    pub SetString:
        unsafe extern "C" fn(fmi2Component, *const u32, usize, *const fmi2String) -> fmi2Status,
    pub GetFMUstate: unsafe extern "C" fn(fmi2Component, *mut fmi2FMUstate) -> fmi2Status,
    pub SetFMUstate: unsafe extern "C" fn(fmi2Component, fmi2FMUstate) -> fmi2Status,
    pub FreeFMUstate: unsafe extern "C" fn(fmi2Component, *mut fmi2FMUstate) -> fmi2Status,
    pub SerializedFMUstateSize:
        unsafe extern "C" fn(fmi2Component, fmi2FMUstate, *mut usize) -> fmi2Status,
    pub SerializeFMUstate:
        unsafe extern "C" fn(fmi2Component, fmi2FMUstate, *mut c_char, usize) -> fmi2Status,
    pub DeSerializeFMUstate:
        unsafe extern "C" fn(fmi2Component, *const c_char, usize, *mut fmi2FMUstate) -> fmi2Status,
    pub GetDirectionalDerivative: unsafe extern "C" fn(
        fmi2Component,
        *const u32,
        usize,
        *const u32,
        usize,
        *const f64,
        *mut f64,
    ) -> fmi2Status,
    pub SetRealInputDerivatives: unsafe extern "C" fn(
        fmi2Component,
        *const u32,
        usize,
        *const c_int,
        *const f64,
    ) -> fmi2Status,
    pub GetRealOutputDerivatives: unsafe extern "C" fn(
        fmi2Component,
        *const u32,
        usize,
        *const c_int,
        *mut f64,
    ) -> fmi2Status,
    pub DoStep: unsafe extern "C" fn(fmi2Component, f64, f64, fmi2Boolean) -> fmi2Status,
    pub CancelStep: unsafe extern "C" fn(fmi2Component) -> fmi2Status,
    pub GetStatus: unsafe extern "C" fn(fmi2Component, c_int, *mut fmi2Status) -> fmi2Status,
    pub GetRealStatus: unsafe extern "C" fn(fmi2Component, c_int, *mut f64) -> fmi2Status,
    pub GetIntegerStatus: unsafe extern "C" fn(fmi2Component, c_int, *mut c_int) -> fmi2Status,
    pub GetBooleanStatus: unsafe extern "C" fn(fmi2Component, c_int, *mut c_int) -> fmi2Status,
    pub GetStringStatus: unsafe extern "C" fn(fmi2Component, c_int, *mut fmi2String) -> fmi2Status,
}

unsafe impl Send for Api {}
unsafe impl Sync for Api {}

macro_rules! sym {
    ($h:expr, $name:literal) => {{
        let s = CString::new($name).unwrap();
        let p = libc::dlsym($h, s.as_ptr());
        assert!(!p.is_null(), "symbol {} missing", $name);
        std::mem::transmute::<*mut c_void, _>(p)
    }};
}

impl Api {
    pub fn load(so: &Path) -> Api {
        let path = CString::new(so.to_str().unwrap()).unwrap();
        unsafe {
            let h = libc::dlopen(path.as_ptr(), libc::RTLD_NOW | libc::RTLD_LOCAL);
            assert!(!h.is_null(), "dlopen {}", so.display());
            Api {
                handle: h,
                GetTypesPlatform: sym!(h, "fmi2GetTypesPlatform"),
                GetVersion: sym!(h, "fmi2GetVersion"),
                SetDebugLogging: sym!(h, "fmi2SetDebugLogging"),
                Instantiate: sym!(h, "fmi2Instantiate"),
                FreeInstance: sym!(h, "fmi2FreeInstance"),
                SetupExperiment: sym!(h, "fmi2SetupExperiment"),
                EnterInitializationMode: sym!(h, "fmi2EnterInitializationMode"),
                ExitInitializationMode: sym!(h, "fmi2ExitInitializationMode"),
                Terminate: sym!(h, "fmi2Terminate"),
                Reset: sym!(h, "fmi2Reset"),
                GetReal: sym!(h, "fmi2GetReal"),
                GetInteger: sym!(h, "fmi2GetInteger"),
                GetBoolean: sym!(h, "fmi2GetBoolean"),
                GetString: sym!(h, "fmi2GetString"),
                SetReal: sym!(h, "fmi2SetReal"),
                SetInteger: sym!(h, "fmi2SetInteger"),
                SetBoolean: sym!(h, "fmi2SetBoolean"),
                SetString: sym!(h, "fmi2SetString"),
                GetFMUstate: sym!(h, "fmi2GetFMUstate"),
                SetFMUstate: sym!(h, "fmi2SetFMUstate"),
                FreeFMUstate: sym!(h, "fmi2FreeFMUstate"),
                SerializedFMUstateSize: sym!(h, "fmi2SerializedFMUstateSize"),
                SerializeFMUstate: sym!(h, "fmi2SerializeFMUstate"),
                DeSerializeFMUstate: sym!(h, "fmi2DeSerializeFMUstate"),
                GetDirectionalDerivative: sym!(h, "fmi2GetDirectionalDerivative"),
                SetRealInputDerivatives: sym!(h, "fmi2SetRealInputDerivatives"),
                GetRealOutputDerivatives: sym!(h, "fmi2GetRealOutputDerivatives"),
                DoStep: sym!(h, "fmi2DoStep"),
                CancelStep: sym!(h, "fmi2CancelStep"),
                GetStatus: sym!(h, "fmi2GetStatus"),
                GetRealStatus: sym!(h, "fmi2GetRealStatus"),
                GetIntegerStatus: sym!(h, "fmi2GetIntegerStatus"),
                GetBooleanStatus: sym!(h, "fmi2GetBooleanStatus"),
                GetStringStatus: sym!(h, "fmi2GetStringStatus"),
            }
        }
    }
}

/// One logged message.
#[derive(Debug, Clone)]
pub struct LogLine {
    pub instance: String,
    pub status: i32,
    pub category: String,
    pub format: String,
    pub message: String,
}

/// The component environment: where the logger puts messages.
#[derive(Default)]
pub struct Env {
    pub lines: Mutex<Vec<LogLine>>,
}

impl Env {
    pub fn take(&self) -> Vec<LogLine> {
        std::mem::take(&mut *self.lines.lock().unwrap())
    }
    pub fn messages(&self) -> String {
        self.take()
            .iter()
            .map(|l| l.message.clone())
            .collect::<Vec<_>>()
            .join("\n")
    }
}

unsafe fn text(p: *const c_char) -> String {
    if p.is_null() {
        "<NULL>".into()
    } else {
        CStr::from_ptr(p).to_string_lossy().into_owned()
    }
}

/// The logger: on x86_64 SysV a variadic call passes the first variadic
/// pointer in the next integer register, so a six-argument function
/// receives the `"%s"` argument as `msg`.
pub unsafe extern "C" fn capture_logger(
    env: fmi2ComponentEnvironment,
    instance: fmi2String,
    status: fmi2Status,
    category: fmi2String,
    format: fmi2String,
    msg: *const c_char,
) {
    assert!(
        !env.is_null(),
        "componentEnvironment not passed to the logger"
    );
    let env = &*(env as *const Env);
    let format = text(format);
    // Only interpret the argument when the format is the expected "%s".
    let message = if format == "%s" {
        text(msg)
    } else {
        String::new()
    };
    env.lines.lock().unwrap().push(LogLine {
        instance: text(instance),
        status,
        category: text(category),
        format,
        message,
    });
}

pub fn callbacks(env: &Env) -> fmi2CallbackFunctions {
    fmi2CallbackFunctions {
        logger: Some(unsafe {
            std::mem::transmute::<
                Logger6,
                unsafe extern "C" fn(
                    fmi2ComponentEnvironment,
                    fmi2String,
                    fmi2Status,
                    fmi2String,
                    fmi2String,
                    ...
                ),
            >(capture_logger)
        }),
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: env as *const Env as *mut c_void,
    }
}

/// An instance with its logger environment.
pub struct Inst<'a> {
    pub api: &'a Api,
    pub c: fmi2Component,
    pub env: Box<Env>,
    pub n_vars: usize,
}

unsafe impl Send for Inst<'_> {}

impl<'a> Inst<'a> {
    pub fn new(api: &'a Api, u: &Unpacked, name: &str) -> Inst<'a> {
        let env = Box::<Env>::default();
        let cb = callbacks(&env);
        let name = CString::new(name).unwrap();
        let guid = CString::new(u.guid()).unwrap();
        let uri = CString::new(u.resource_uri()).unwrap();
        let c = unsafe {
            (api.Instantiate)(
                name.as_ptr(),
                fmi2CoSimulation,
                guid.as_ptr(),
                uri.as_ptr(),
                &cb,
                fmi2False,
                fmi2True,
            )
        };
        assert!(!c.is_null(), "instantiate failed: {}", env.messages());
        let n_vars = gyroflex::parameters::FmuTable::new(&u.model)
            .variables
            .len();
        Inst {
            api,
            c,
            env,
            n_vars,
        }
    }

    pub fn setup_and_init(&self, t0: f64, stop: Option<f64>) {
        unsafe {
            assert_eq!(
                (self.api.SetupExperiment)(
                    self.c,
                    fmi2False,
                    0.0,
                    t0,
                    stop.is_some() as i32,
                    stop.unwrap_or(0.0)
                ),
                fmi2OK
            );
            assert_eq!((self.api.EnterInitializationMode)(self.c), fmi2OK);
            assert_eq!(
                (self.api.ExitInitializationMode)(self.c),
                fmi2OK,
                "{}",
                self.env.messages()
            );
        }
    }

    pub fn get(&self, vrs: &[u32]) -> Vec<f64> {
        let mut v = vec![0.0; vrs.len()];
        let s = unsafe { (self.api.GetReal)(self.c, vrs.as_ptr(), vrs.len(), v.as_mut_ptr()) };
        assert_eq!(s, fmi2OK, "{}", self.env.messages());
        v
    }

    pub fn set(&self, vrs: &[u32], vals: &[f64]) -> fmi2Status {
        unsafe { (self.api.SetReal)(self.c, vrs.as_ptr(), vrs.len(), vals.as_ptr()) }
    }

    pub fn step(&self, t: f64, h: f64) -> fmi2Status {
        unsafe { (self.api.DoStep)(self.c, t, h, fmi2True) }
    }
}

impl Drop for Inst<'_> {
    fn drop(&mut self) {
        unsafe { (self.api.FreeInstance)(self.c) }
    }
}

/// Value references of the outputs (in the CSV's column order).
pub fn output_vrs(model: &Model) -> Vec<u32> {
    gyroflex::parameters::FmuTable::new(model)
        .outputs()
        .map(|(i, _)| i as u32)
        .collect()
}

pub fn vr_of(model: &Model, name: &str) -> u32 {
    gyroflex::parameters::FmuTable::new(model)
        .find(name)
        .unwrap_or_else(|| panic!("no variable {name}")) as u32
}

/// The CLI's CSV parsed: times and rows of output values.
pub fn parse_csv(csv: &str) -> (Vec<String>, Vec<Vec<f64>>) {
    let mut lines = csv.lines();
    let header = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(|x| x.parse::<f64>().unwrap()).collect())
        .collect();
    (header, rows)
}

/// Runs an instance over the CLI's output times and returns rows
/// `[time, outputs...]`.
pub fn run_rows(inst: &Inst, model: &Model, t_end: f64) -> Vec<Vec<f64>> {
    let vrs = output_vrs(model);
    let t0 = model.simulation.t_start;
    let times = gyroflex::cli::simulate::output_times(t0, t_end, model.simulation.dt_out);
    let mut rows = Vec::new();
    let mut t_prev = t0;
    for (k, &t) in times.iter().enumerate() {
        if k > 0 {
            let s = inst.step(t_prev, t - t_prev);
            assert_eq!(s, fmi2OK, "step at {t_prev}: {}", inst.env.messages());
        }
        let mut row = vec![t];
        row.extend(inst.get(&vrs));
        rows.push(row);
        t_prev = t;
    }
    rows
}

/// Model with a shorter end time, for tests in the debug profile.
pub fn shortened(path: &Path, t_end_max: f64) -> Model {
    let m = Model::from_file(path).unwrap();
    let mut spec = m.spec.clone();
    spec.simulation.t_end = spec.simulation.t_end.min(t_end_max);
    Model::from_spec(&spec).unwrap()
}

/// `model` with the fixed-step RK4 at 1 ms, for the tests written for
/// the example models' former default (exact step counts).
#[allow(dead_code)]
pub fn with_rk4(model: &Model) -> Model {
    let mut spec = model.spec.clone();
    spec.solver.method = gyroflex::model::schema::Method::Rk4;
    spec.solver.step = 1e-3;
    Model::from_spec(&spec).unwrap()
}

/// The CLI's CSV of `model` that an FMU run with `output_interval = dt_out`
/// reproduces bit for bit: the CLI's own rows for a fixed-step method
/// (its path is the FMU's), and the rows of `run_stepped` (every row ending
/// a step, as the FMU steps to each communication point) for an adaptive
/// one, whose CLI rows are dense output between larger steps.
#[allow(dead_code)]
pub fn cli_csv_as_fmu_steps(model: &Model) -> String {
    use gyroflex::cli::simulate::{run, run_stepped, RunOptions};
    let opts = RunOptions::default();
    if model.spec.solver.method.is_adaptive() {
        run_stepped(model.clone(), &opts).unwrap()
    } else {
        run(model.clone(), &opts).unwrap()
    }
}
