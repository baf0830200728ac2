//! One FMU instance: the safe methods behind the `extern "C"` entry points.
//! An instance owns its model, simulation, buffers and callbacks; there is
//! no global mutable state, so instances in different threads are
//! independent.
#![allow(non_upper_case_globals)]

use crate::fmi2::*;
use crate::machine::{Func, State};
use gyroflex::fmi_meta::{guid_of_json, LOG_CATEGORIES};
use gyroflex::model::schema::Method;
use gyroflex::model::{Model, ModelFile};
use gyroflex::parameters::{FmuCausality, FmuKind, FmuTable, ParamKey};
use gyroflex::simulation::Simulation;
use gyroflex::simulation::{likely_cause, Snapshot, DRIFT_WARNING};
use std::ffi::{CStr, CString};

mod derivatives;
mod tunable;
use derivatives::DerivativeBuffers;

/// A failed call: the status to return and the message to log.
#[derive(Debug, Clone, PartialEq)]
pub struct Fault {
    pub status: fmi2Status,
    pub message: String,
}

impl Fault {
    pub fn error(message: impl Into<String>) -> Fault {
        Fault {
            status: fmi2Error,
            message: message.into(),
        }
    }
    pub fn discard(message: impl Into<String>) -> Fault {
        Fault {
            status: fmi2Discard,
            message: message.into(),
        }
    }
}

pub type Res<T = ()> = Result<T, Fault>;

/// The logger and its environment, copied from `fmi2CallbackFunctions`.
#[derive(Clone, Copy)]
pub struct Logger {
    pub logger: fmi2CallbackLogger,
    pub env: fmi2ComponentEnvironment,
}

// SAFETY: the logger is a C function and the environment an opaque pointer
// the importer gave this instance; the FMU only passes the environment
// back to the logger, and an instance is used by one thread at a time
// (FMI 2.0, section 2.1.5: instances may run in different threads).
unsafe impl Send for Logger {}

impl Logger {
    /// Calls the logger with `"%s"` as the format and `message` as its one
    /// argument (never a user string as the format). A NULL logger is
    /// skipped.
    pub fn log(&self, instance: &CStr, status: fmi2Status, category: &CStr, message: &str) {
        let Some(f) = self.logger else { return };
        let msg = CString::new(message.replace('\0', "\\0")).unwrap_or_default();
        // SAFETY: the importer's logger, called as fmi2CallbackLogger is
        // declared, with NUL-terminated strings living across the call.
        unsafe {
            f(
                self.env,
                instance.as_ptr(),
                status,
                category.as_ptr(),
                c"%s".as_ptr(),
                msg.as_ptr(),
            )
        }
    }
}

fn category_of(status: fmi2Status) -> &'static CStr {
    match status {
        fmi2Error | fmi2Fatal => c"logStatusError",
        fmi2Warning => c"logStatusWarning",
        fmi2Discard => c"logStatusDiscard",
        _ => c"logAll",
    }
}

/// An FMU state saved by `fmi2GetFMUstate` / read by
/// `fmi2DeSerializeFMUstate`.
#[derive(Debug, Clone, PartialEq)]
pub struct Saved {
    pub guid: String,
    pub machine: State,
    pub params: Vec<f64>,
    /// Which inputs the host has set (by variable index), see
    /// [`Instance::apply_parameters`].
    pub inputs_set: Vec<bool>,
    pub snapshot: Snapshot,
    pub last_successful_time: f64,
    pub start_time: f64,
    pub stop_time: Option<f64>,
}

const SAVED_MAGIC: &[u8; 8] = b"GYFXFMU3";

impl Saved {
    /// Bytes: magic, GUID length and text, machine state, flags, times,
    /// parameter count and values, input count and set flags, snapshot
    /// length and bytes.
    pub fn to_bytes(&self) -> Vec<u8> {
        let snap = self.snapshot.to_bytes();
        let mut o = Vec::with_capacity(64 + self.guid.len() + 8 * self.params.len() + snap.len());
        o.extend_from_slice(SAVED_MAGIC);
        o.extend_from_slice(&(self.guid.len() as u64).to_le_bytes());
        o.extend_from_slice(self.guid.as_bytes());
        o.push(self.machine as u8);
        o.push(self.stop_time.is_some() as u8);
        for x in [
            self.last_successful_time,
            self.start_time,
            self.stop_time.unwrap_or(0.0),
        ] {
            o.extend_from_slice(&x.to_le_bytes());
        }
        o.extend_from_slice(&(self.params.len() as u64).to_le_bytes());
        for p in &self.params {
            o.extend_from_slice(&p.to_le_bytes());
        }
        o.extend_from_slice(&(self.inputs_set.len() as u64).to_le_bytes());
        o.extend(self.inputs_set.iter().map(|&f| f as u8));
        o.extend_from_slice(&(snap.len() as u64).to_le_bytes());
        o.extend_from_slice(&snap);
        o
    }

    pub fn from_bytes(b: &[u8], model: &Model) -> Result<Saved, String> {
        let mut r = Reader { b, at: 0 };
        if r.take(8)? != SAVED_MAGIC {
            return Err("not a gyroflex FMU state (bad header)".into());
        }
        let n = usize::try_from(r.u64()?).map_err(|_| "bad GUID length")?;
        let guid = String::from_utf8(r.take(n)?.to_vec()).map_err(|_| "bad GUID text")?;
        // Only states fmi2GetFMUstate can save (not error or fatal).
        let machine = State::from_u8(r.u8()?)
            .filter(|&s| Func::GetFMUstate.allowed().contains(s))
            .ok_or("bad machine state")?;
        let has_stop = match r.u8()? {
            0 => false,
            1 => true,
            b => return Err(format!("bad stop-time flag {b}")),
        };
        let last_successful_time = r.f64()?;
        let start_time = r.f64()?;
        let stop = r.f64()?;
        for (what, x) in [
            ("last successful time", last_successful_time),
            ("start time", start_time),
            ("stop time", stop),
        ] {
            if !x.is_finite() {
                return Err(format!("the {what} is not finite ({x})"));
            }
        }
        if has_stop && stop < start_time {
            return Err(format!(
                "the stop time {stop} is before the start time {start_time}"
            ));
        }
        let np = usize::try_from(r.u64()?).unwrap_or(usize::MAX);
        if np > b.len() / 8 {
            return Err("bad parameter count".into());
        }
        let params = (0..np).map(|_| r.f64()).collect::<Result<Vec<_>, _>>()?;
        let ni = usize::try_from(r.u64()?).unwrap_or(usize::MAX);
        if ni > b.len() {
            return Err("bad input count".into());
        }
        let inputs_set = r
            .take(ni)?
            .iter()
            .map(|&f| match f {
                0 => Ok(false),
                1 => Ok(true),
                f => Err(format!("bad input flag {f}")),
            })
            .collect::<Result<Vec<_>, _>>()?;
        let ns = usize::try_from(r.u64()?).map_err(|_| "bad snapshot length")?;
        let snapshot = Snapshot::from_bytes(r.take(ns)?, model)?;
        if r.at != b.len() {
            return Err(format!(
                "{} bytes after the end of the state",
                b.len() - r.at
            ));
        }
        Ok(Saved {
            guid,
            machine,
            params,
            inputs_set,
            snapshot,
            last_successful_time,
            start_time,
            stop_time: has_stop.then_some(stop),
        })
    }
}

struct Reader<'a> {
    b: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize) -> Result<&'a [u8], String> {
        let end = self.at.checked_add(n).filter(|&e| e <= self.b.len());
        let end = end.ok_or_else(|| format!("the state ends early (at byte {})", self.at))?;
        let s = &self.b[self.at..end];
        self.at = end;
        Ok(s)
    }
    fn array<const N: usize>(&mut self) -> Result<[u8; N], String> {
        let at = self.at;
        self.take(N)?
            .try_into()
            .map_err(|_| format!("the state ends early (at byte {at})"))
    }
    fn u8(&mut self) -> Result<u8, String> {
        Ok(self.array::<1>()?[0])
    }
    fn u64(&mut self) -> Result<u64, String> {
        Ok(u64::from_le_bytes(self.array()?))
    }
    fn f64(&mut self) -> Result<f64, String> {
        Ok(f64::from_le_bytes(self.array()?))
    }
}

/// A fault unless `values` has one element per value reference (the entry
/// points pass both with the importer's `nvr`; the Rust API may not).
fn same_length<T>(what: &str, vrs: &[fmi2ValueReference], values: &[T]) -> Res {
    if vrs.len() == values.len() {
        Ok(())
    } else {
        Err(Fault::error(format!(
            "{what}: {} value references but {} values",
            vrs.len(),
            values.len()
        )))
    }
}

/// Whether `Simulation::restore` can copy `snap` into `sim` (it copies
/// slices, which panics on a length mismatch).
fn fits(sim: &Simulation, snap: &Snapshot) -> bool {
    let (a, b) = (sim.inputs(), &snap.inputs);
    sim.state().x.len() == snap.state.x.len()
        && a.u_g_cmd.len() == b.u_g_cmd.len()
        && a.u_s_cmd.len() == b.u_s_cmd.len()
        && a.gamma_dot_cmd.len() == b.gamma_dot_cmd.len()
        && a.omega_cmd.len() == b.omega_cmd.len()
        && a.omega_dot_cmd.len() == b.omega_dot_cmd.len()
        && a.tau.len() == b.tau.len()
        && a.f_ext.len() == b.f_ext.len()
        && a.t_ext.len() == b.t_ext.len()
        && a.load_f.len() == b.load_f.len()
        && a.load_t.len() == b.load_t.len()
}

/// Tolerance on communication points, relative to the step (see
/// [`times_match`]).
pub const TIME_TOL: f64 = 1e-9;

/// The most internal steps one `fmi2DoStep` may ask for: RK4 takes
/// `h / solver.step` of them, DOPRI5 at least `h / solver.max_step`. A
/// step asking for more is refused (docs/fmu.md): at a few microseconds an
/// internal step, ten million of them keep the host waiting for a minute.
pub const MAX_STEPS_PER_DO_STEP: f64 = 1e7;

/// Whether the times `a` and `b` are the same communication point for a
/// step `h`: within 1e-9 of the step, or within 1e-15 of the times (a few
/// ulps: rounding in the importer's time arithmetic) when that is larger.
/// The step bounds the tolerance, so that at t = 1e9 a point a tenth of a
/// step away is refused.
pub fn times_match(a: f64, b: f64, h: f64) -> bool {
    (a - b).abs() <= TIME_TOL * h.abs().max(1e-6 * a.abs().max(b.abs()))
}

/// The largest `resources/model.json` `fmi2Instantiate` reads (the
/// packaged ones are kilobytes to a few megabytes).
pub const MAX_MODEL_JSON_BYTES: u64 = 256 << 20;

/// The text of `resources/model.json`: a regular file (not a FIFO or a
/// device, which could block or never end) of at most
/// [`MAX_MODEL_JSON_BYTES`].
fn read_model_json(file: &std::path::Path) -> Result<String, String> {
    let cannot = |e: String| format!("{}: cannot read the model: {e}", file.display());
    let meta = std::fs::metadata(file).map_err(|e| cannot(e.to_string()))?;
    if !meta.is_file() {
        return Err(cannot("not a regular file".into()));
    }
    if meta.len() > MAX_MODEL_JSON_BYTES {
        return Err(cannot(format!(
            "{} bytes, more than the {MAX_MODEL_JSON_BYTES} an FMU reads",
            meta.len()
        )));
    }
    let mut text = String::new();
    use std::io::Read as _;
    std::fs::File::open(file)
        .and_then(|f| f.take(MAX_MODEL_JSON_BYTES + 1).read_to_string(&mut text))
        .map_err(|e| cannot(e.to_string()))?;
    Ok(text)
}

/// One instance.
pub struct Instance {
    pub name: CString,
    pub logger: Logger,
    pub logging_on: bool,
    /// Enabled debug categories, by index in [`LOG_CATEGORIES`].
    pub categories: [bool; LOG_CATEGORIES.len()],
    pub state: State,
    pub guid: String,
    /// The model as read from `resources/model.json` (for `fmi2Reset`).
    base_model: Model,
    /// The specification with the parameters set so far.
    spec: ModelFile,
    params_dirty: bool,
    /// Which inputs (by variable index) the host has set since
    /// instantiation or reset: the others follow their start values when
    /// parameters change before initialization ends.
    inputs_set: Vec<bool>,
    pub table: FmuTable,
    pub sim: Simulation,
    start_time: f64,
    stop_time: Option<f64>,
    last_successful_time: f64,
    /// String values by value reference, kept until the instance is freed.
    strings: Vec<Option<CString>>,
    /// Buffers of the output derivatives, made with the simulation (taken
    /// out while a derivative call runs).
    derivatives: Option<DerivativeBuffers>,
}

impl Instance {
    /// Reads the model from the resources folder and checks the GUID.
    pub fn new(
        name: &str,
        guid: &str,
        resource_location: &str,
        logger: Logger,
        logging_on: bool,
    ) -> Result<Instance, String> {
        let dir = crate::uri::resource_dir(resource_location)
            .map_err(|e| format!("fmuResourceLocation: {e}"))?;
        let file = dir.join("model.json");
        let text = read_model_json(&file)?;
        // The GUID is the hash of the file as the packager wrote it: compared
        // before the text is parsed or the model built, so that a file that
        // is not the one packaged (whatever it holds) is never built.
        let own = guid_of_json(&text);
        if own != guid {
            return Err(format!(
                "GUID mismatch: the importer passed {guid}, the model in {} has {own}",
                file.display()
            ));
        }
        let spec = gyroflex::model::load::parse_str(
            &text,
            gyroflex::model::load::Format::Json,
            &file.display().to_string(),
        )
        .map_err(|e| format!("corrupt model: {e}"))?;
        let model = Model::from_spec(&spec)
            .map_err(|e| format!("invalid model: {}", e.in_file(&file.display().to_string())))?;
        Instance::try_from_model(name, own, model, logger, logging_on)
    }

    /// An instance of an already built model (for tests of the Rust API).
    ///
    /// Panics where [`Instance::try_from_model`] fails; the entry points
    /// never call it.
    pub fn from_model(
        name: &str,
        guid: String,
        model: Model,
        logger: Logger,
        logging_on: bool,
    ) -> Instance {
        Instance::try_from_model(name, guid, model, logger, logging_on)
            .unwrap_or_else(|e| panic!("{e}"))
    }

    /// An instance of an already built model, or why its simulation cannot
    /// be set up (`solver.formulation = "recursive"` on a model that
    /// formulation does not support).
    pub fn try_from_model(
        name: &str,
        guid: String,
        model: Model,
        logger: Logger,
        logging_on: bool,
    ) -> Result<Instance, String> {
        let sim = Simulation::try_new(model.clone())?;
        let table = FmuTable::new(&model);
        let strings = table
            .variables
            .iter()
            .map(|v| match v.kind {
                FmuKind::Str(k) => {
                    Some(CString::new(k.value(&model.spec).replace('\0', "")).unwrap_or_default())
                }
                _ => None,
            })
            .collect();
        let start_time = model.simulation.t_start;
        let derivatives = Some(DerivativeBuffers::new(&sim, table.variables.len()));
        Ok(Instance {
            derivatives,
            name: CString::new(name.replace('\0', "")).unwrap_or_default(),
            logger,
            logging_on,
            categories: [logging_on; LOG_CATEGORIES.len()],
            state: State::Instantiated,
            guid,
            spec: model.spec.clone(),
            params_dirty: false,
            inputs_set: vec![false; table.variables.len()],
            start_time,
            stop_time: None,
            last_successful_time: start_time,
            strings,
            table,
            sim,
            base_model: model,
        })
    }

    /// Logs a message: errors, discards and fatal errors always (when there
    /// is a logger), the rest only with debug logging on for its category.
    pub fn log(&self, status: fmi2Status, message: &str) {
        let cat = category_of(status);
        let always = matches!(status, fmi2Error | fmi2Fatal | fmi2Discard);
        if !always {
            let idx = LOG_CATEGORIES
                .iter()
                .position(|(n, _)| n.as_bytes() == cat.to_bytes());
            if !self.logging_on || !idx.is_some_and(|i| self.categories[i]) {
                return;
            }
        }
        self.logger.log(&self.name, status, cat, message);
    }

    /// Whether debug logging of every call is on (to avoid formatting
    /// messages that would be dropped).
    pub fn log_all(&self) -> bool {
        self.logging_on && self.categories[LOG_CATEGORIES.len() - 1]
    }

    /// Turns a method's result into a status: logs a fault, and an error
    /// moves the instance to the error state.
    pub fn finish(&mut self, r: Res) -> fmi2Status {
        match r {
            Ok(()) => fmi2OK,
            Err(f) => {
                self.log(f.status, &f.message);
                if f.status == fmi2Error && self.state != State::Fatal {
                    self.state = State::Error;
                }
                f.status
            }
        }
    }

    pub fn set_debug_logging(&mut self, on: bool, categories: &[&str]) -> Res {
        self.logging_on = on;
        if categories.is_empty() {
            self.categories = [on; LOG_CATEGORIES.len()];
            return Ok(());
        }
        for c in categories {
            let i = LOG_CATEGORIES
                .iter()
                .position(|(n, _)| n == c)
                .ok_or_else(|| {
                    let known: Vec<&str> = LOG_CATEGORIES.iter().map(|(n, _)| *n).collect();
                    Fault::error(format!(
                        "fmi2SetDebugLogging: unknown log category \"{c}\" (expected one of {})",
                        known.join(", ")
                    ))
                })?;
            self.categories[i] = on;
        }
        Ok(())
    }

    /// `tolerance` (when the host defines it) becomes the relative tolerance
    /// of the adaptive integrator, as if `solver.rtol` were set; a later
    /// `fmi2SetReal` of `solver.rtol` overrides it. The fixed-step RK4 has no
    /// tolerance: it is ignored there, with an info line.
    pub fn setup_experiment(
        &mut self,
        start: f64,
        stop: Option<f64>,
        tolerance: Option<f64>,
    ) -> Res {
        if let Some(tol) = tolerance {
            if !(tol.is_finite() && tol > 0.0) {
                return Err(Fault::error(format!(
                    "fmi2SetupExperiment: expected a finite tolerance > 0, found {tol}"
                )));
            }
        }
        if !start.is_finite() {
            return Err(Fault::error(format!(
                "fmi2SetupExperiment: expected a finite startTime, found {start}"
            )));
        }
        if let Some(s) = stop {
            if !(s.is_finite() && s >= start) {
                return Err(Fault::error(format!(
                    "fmi2SetupExperiment: expected a finite stopTime >= startTime = {start}, found {s}"
                )));
            }
        }
        if let Some(tol) = tolerance {
            if self.spec.solver.method.is_adaptive() {
                self.spec.solver.rtol = tol;
                self.params_dirty = true;
            } else {
                self.log(
                    fmi2Warning,
                    &format!("fmi2SetupExperiment: tolerance {tol} ignored: solver.method is rk4 (fixed step)"),
                );
            }
        }
        self.start_time = start;
        self.stop_time = stop;
        self.sim.state_mut().t = start;
        self.last_successful_time = start;
        Ok(())
    }

    pub fn enter_initialization_mode(&mut self) -> Res {
        self.state = State::InitializationMode;
        Ok(())
    }

    /// Rebuilds the model when parameters changed, keeping the inputs.
    fn apply_parameters(&mut self) -> Res {
        if !self.params_dirty {
            return Ok(());
        }
        let model = Model::from_spec(&self.spec).map_err(|e| {
            Fault::error(format!(
                "the parameters set do not make a valid model: {}",
                e.in_file("<parameters>")
            ))
        })?;
        let inputs = self.sim.inputs().clone();
        self.sim = Simulation::try_new(model).map_err(Fault::error)?;
        self.derivatives = Some(DerivativeBuffers::new(
            &self.sim,
            self.table.variables.len(),
        ));
        // New initial state: prescribed rates take their commands again
        // (the inputs are pending). An input the host has not set follows
        // the new parameters' start (a servo's wheel-speed command is the
        // new `Omega0`); one it set keeps its value.
        let mut kept = self.sim.inputs().clone();
        for (i, v) in self.table.inputs() {
            if let (FmuKind::Var(var), true) = (v.kind, self.inputs_set[i]) {
                if let Some(now) = gyroflex::variables::read_input(&inputs, var) {
                    gyroflex::variables::write_input(&mut kept, var, now);
                }
            }
        }
        *self.sim.inputs_mut() = kept;
        self.sim.state_mut().t = self.start_time;
        self.params_dirty = false;
        Ok(())
    }

    pub fn exit_initialization_mode(&mut self) -> Res {
        self.apply_parameters()?;
        self.sim
            .evaluate()
            .map_err(|e| Fault::error(format!("fmi2ExitInitializationMode: {e}")))?;
        self.last_successful_time = self.sim.state().t;
        self.state = State::StepComplete;
        Ok(())
    }

    pub fn terminate(&mut self) -> Res {
        self.state = State::Terminated;
        Ok(())
    }

    /// Back to the state after `fmi2Instantiate`: the model as read,
    /// parameters at their start values, zero inputs, default experiment.
    pub fn reset(&mut self) -> Res {
        // The base model was accepted by fmi2Instantiate, so this does not
        // fail; if it did, nothing has changed yet.
        self.sim = Simulation::try_new(self.base_model.clone())
            .map_err(|e| Fault::error(format!("fmi2Reset: {e}")))?;
        self.spec = self.base_model.spec.clone();
        self.params_dirty = false;
        self.inputs_set.fill(false);
        self.start_time = self.base_model.simulation.t_start;
        self.stop_time = None;
        self.last_successful_time = self.start_time;
        self.state = State::Instantiated;
        Ok(())
    }

    fn variable(&self, vr: fmi2ValueReference) -> Res<usize> {
        let i = vr as usize;
        if i < self.table.variables.len() {
            Ok(i)
        } else {
            Err(Fault::error(format!(
                "unknown value reference {vr} (this FMU has {} variables, value references 0..={})",
                self.table.variables.len(),
                self.table.variables.len() - 1
            )))
        }
    }

    pub fn get_real(&mut self, vrs: &[fmi2ValueReference], values: &mut [f64]) -> Res {
        same_length("fmi2GetReal", vrs, values)?;
        let needs_outputs = vrs.iter().any(|&vr| {
            self.table
                .variables
                .get(vr as usize)
                .is_some_and(|v| v.causality == FmuCausality::Output)
        });
        if needs_outputs {
            if self.state == State::InitializationMode {
                self.apply_parameters()?;
            }
            self.sim.evaluate().map_err(|e| {
                Fault::error(format!("fmi2GetReal: cannot evaluate the outputs: {e}"))
            })?;
        }
        for (&vr, value) in vrs.iter().zip(values) {
            let i = self.variable(vr)?;
            let v = &self.table.variables[i];
            let missing = || {
                Fault::error(format!(
                    "fmi2GetReal: {} (value reference {vr}) has no value (internal error)",
                    v.name
                ))
            };
            if v.enumeration().is_some() {
                return Err(Fault::error(format!(
                    "fmi2GetReal: {} (value reference {vr}) is an Enumeration variable: read it with fmi2GetInteger",
                    v.name
                )));
            }
            *value = match v.kind {
                FmuKind::Var(gyroflex::variables::Var::Time) => self.sim.state().t,
                FmuKind::Var(var) if v.causality == FmuCausality::Input => {
                    self.sim.input(var).ok_or_else(missing)?
                }
                FmuKind::Var(var) => match self.sim.evaluate() {
                    // Evaluated above: this only reads the outputs.
                    Ok(out) => out.read(var),
                    Err(e) => {
                        return Err(Fault::error(format!(
                            "fmi2GetReal: cannot evaluate the outputs: {e}"
                        )))
                    }
                },
                FmuKind::Param(p) => p.get(&self.spec),
                FmuKind::Str(_) => {
                    return Err(Fault::error(format!(
                        "fmi2GetReal: {} (value reference {vr}) is a String variable",
                        v.name
                    )))
                }
            };
        }
        Ok(())
    }

    pub fn set_real(&mut self, vrs: &[fmi2ValueReference], values: &[f64]) -> Res {
        same_length("fmi2SetReal", vrs, values)?;
        // Check everything first: a failed call changes nothing.
        for (&vr, &x) in vrs.iter().zip(values) {
            let i = self.variable(vr)?;
            let v = &self.table.variables[i];
            match (v.causality, v.kind) {
                (FmuCausality::Input, _) => {
                    if !x.is_finite() {
                        return Err(Fault::error(format!(
                            "fmi2SetReal: {} (value reference {vr}): expected a finite value, found {x}",
                            v.name
                        )));
                    }
                }
                (FmuCausality::Parameter, FmuKind::Param(p)) if p.enumeration().is_some() => {
                    return Err(Fault::error(format!(
                        "fmi2SetReal: {} (value reference {vr}) is an Enumeration variable: set it with fmi2SetInteger",
                        v.name
                    )));
                }
                (FmuCausality::Parameter, FmuKind::Param(p)) => {
                    self.check_parameter("fmi2SetReal", vr, i, p, x)?;
                }
                _ => {
                    return Err(Fault::error(format!(
                        "fmi2SetReal: {} (value reference {vr}) is not an input or a parameter",
                        v.name
                    )))
                }
            }
        }
        // Tunable parameters set between steps: the model is rebuilt with
        // the state kept (undone if the values do not make a valid model).
        let retune = self.state == State::StepComplete
            && vrs.iter().any(|&vr| {
                matches!(
                    self.table.variables.get(vr as usize).map(|v| v.kind),
                    Some(FmuKind::Param(_))
                )
            });
        let before = retune.then(|| (self.spec.clone(), self.sim.inputs().clone()));
        for (&vr, &x) in vrs.iter().zip(values) {
            // Every reference is known and settable (checked above).
            match self.table.variables.get(vr as usize).map(|v| v.kind) {
                Some(FmuKind::Var(var)) => {
                    self.sim.set_input(var, x);
                    self.inputs_set[vr as usize] = true;
                    // Set anew, the input is held until a derivative is set.
                    gyroflex::variables::write_input(&mut self.sim.ramp.slopes, var, 0.0);
                    self.sim.ramp.refresh();
                }
                Some(FmuKind::Param(p)) => {
                    p.set(&mut self.spec, x);
                    self.params_dirty = true;
                }
                Some(FmuKind::Str(_)) | None => {}
            }
        }
        match before {
            Some((spec, inputs)) => self.retune(spec).inspect_err(|_| {
                // A failed call changes nothing: the inputs it set go back.
                *self.sim.inputs_mut() = inputs;
            }),
            None => Ok(()),
        }
    }

    /// Whether parameter `p` (variable `i`, value reference `vr`) may be
    /// set to `x` now: only before `fmi2ExitInitializationMode`, and only
    /// to a value [`ParamKey::check_value`] accepts.
    fn check_parameter(
        &self,
        f: &str,
        vr: fmi2ValueReference,
        i: usize,
        p: ParamKey,
        x: f64,
    ) -> Res {
        let name = &self.table.variables[i].name;
        let before_init = matches!(self.state, State::Instantiated | State::InitializationMode);
        let between_steps = self.state == State::StepComplete && p.tunable();
        if !before_init && !between_steps {
            let what = if p.tunable() {
                "a tunable parameter: it can be set before fmi2ExitInitializationMode and between steps (stepComplete)"
            } else {
                "a fixed parameter: it can only be set before fmi2ExitInitializationMode"
            };
            return Err(Fault::error(format!(
                "{f}: {name} (value reference {vr}) is {what}"
            )));
        }
        p.check_value(x)
            .map_err(|e| Fault::error(format!("{f}: {name} (value reference {vr}): {e}")))
    }

    /// The Enumeration parameter behind `vr`, or a fault: this FMU's Integer
    /// variables are its Enumerations (FMI 2.0 accesses them as Integers).
    fn enumeration_parameter(&self, f: &str, vr: fmi2ValueReference) -> Res<(usize, ParamKey)> {
        let i = self.variable(vr)?;
        let v = &self.table.variables[i];
        match v.kind {
            FmuKind::Param(p) if p.enumeration().is_some() => Ok((i, p)),
            _ => Err(Fault::error(format!(
                "{f}: {} (value reference {vr}) is not an Integer variable (the Integer variables of this FMU are the Enumerations solver.method and solver.formulation)",
                v.name
            ))),
        }
    }

    /// The values of Enumeration parameters.
    pub fn get_integer(&self, vrs: &[fmi2ValueReference], values: &mut [fmi2Integer]) -> Res {
        same_length("fmi2GetInteger", vrs, values)?;
        for (&vr, value) in vrs.iter().zip(values) {
            let (_, p) = self.enumeration_parameter("fmi2GetInteger", vr)?;
            // An item's value, an i32 (ParamKey::get of an Enumeration).
            *value = p.get(&self.spec) as fmi2Integer;
        }
        Ok(())
    }

    /// Sets Enumeration parameters (before fmi2ExitInitializationMode) to
    /// one of their items' values; a failed call changes nothing.
    pub fn set_integer(&mut self, vrs: &[fmi2ValueReference], values: &[fmi2Integer]) -> Res {
        same_length("fmi2SetInteger", vrs, values)?;
        for (&vr, &x) in vrs.iter().zip(values) {
            let (i, p) = self.enumeration_parameter("fmi2SetInteger", vr)?;
            self.check_parameter("fmi2SetInteger", vr, i, p, f64::from(x))?;
        }
        for (&vr, &x) in vrs.iter().zip(values) {
            let (_, p) = self.enumeration_parameter("fmi2SetInteger", vr)?;
            p.set(&mut self.spec, f64::from(x));
            self.params_dirty = true;
        }
        Ok(())
    }

    /// Checks a call on Boolean variables (this FMU has none).
    pub fn no_variables_of_type(&self, kind: &str, vrs: &[fmi2ValueReference]) -> Res {
        if let Some(&vr) = vrs.first() {
            let i = self.variable(vr)?;
            return Err(Fault::error(format!(
                "value reference {vr} ({}) is not a {kind} variable: this FMU has no {kind} variables",
                self.table.variables[i].name
            )));
        }
        Ok(())
    }

    /// Pointers to the String values; they stay valid until the instance
    /// is freed (longer than the standard's "until the next call").
    pub fn get_string(&self, vrs: &[fmi2ValueReference], out: &mut [fmi2String]) -> Res {
        same_length("fmi2GetString", vrs, out)?;
        for (&vr, out) in vrs.iter().zip(out) {
            let i = self.variable(vr)?;
            *out = match self.strings.get(i).and_then(Option::as_ref) {
                Some(s) => s.as_ptr(),
                None => {
                    return Err(Fault::error(format!(
                        "fmi2GetString: {} (value reference {vr}) is not a String variable",
                        self.table.variables[i].name
                    )))
                }
            };
        }
        Ok(())
    }

    pub fn set_string(&self, vrs: &[fmi2ValueReference]) -> Res {
        if let Some(&vr) = vrs.first() {
            let i = self.variable(vr)?;
            return Err(Fault::error(format!(
                "fmi2SetString: {} (value reference {vr}) cannot be set (String variables are constants)",
                self.table.variables[i].name
            )));
        }
        Ok(())
    }

    /// The arguments of `fmi2DoStep`: a finite step `h > 0` from the FMU's
    /// time ([`times_match`]) to a representable time after it, in no more
    /// than [`MAX_STEPS_PER_DO_STEP`] internal steps.
    fn check_step(&self, cp: f64, h: f64) -> Res {
        if !(h > 0.0 && h.is_finite()) {
            return Err(Fault::error(format!(
                "fmi2DoStep: expected communicationStepSize > 0, found {h}"
            )));
        }
        let t = self.sim.state().t;
        if !cp.is_finite() || !times_match(cp, t, h) {
            return Err(Fault::error(format!(
                "fmi2DoStep: expected currentCommunicationPoint = {t} (the FMU's time), found {cp}"
            )));
        }
        let target = cp + h;
        if !target.is_finite() || target <= cp {
            return Err(Fault::error(format!(
                "fmi2DoStep: communicationStepSize = {h} does not advance the time from {cp} (below its resolution, or beyond the largest double)"
            )));
        }
        let sol = &self.sim.model.solver;
        let (step, what) = match sol.method {
            Method::Rk4 => (sol.step, "solver.step"),
            Method::Dopri5 | Method::Dop853 => (sol.max_step, "solver.max_step"),
        };
        let n = h / step;
        if n.is_nan() || n > MAX_STEPS_PER_DO_STEP {
            return Err(Fault::error(format!(
                "fmi2DoStep: communicationStepSize = {h} takes {n:e} internal steps of at most {what} = {step} s, more than the {MAX_STEPS_PER_DO_STEP:e} one fmi2DoStep may take: use smaller communication steps"
            )));
        }
        Ok(())
    }

    pub fn do_step(&mut self, cp: f64, h: f64) -> Res {
        self.check_step(cp, h)?;
        let target = cp + h;
        if let Some(stop) = self.stop_time {
            if target > stop && !times_match(target, stop, h) {
                return Err(Fault::error(format!(
                    "fmi2DoStep: the step to {target} goes beyond stopTime = {stop}"
                )));
            }
        }
        if let Err(e) = self.sim.inputs_changed() {
            self.state = State::StepFailed;
            self.last_successful_time = self.sim.state().t;
            return Err(Fault::discard(format!(
                "fmi2DoStep: applying the inputs failed: {e}"
            )));
        }
        if let Err(e) = self.sim.advance_to(target) {
            self.state = State::StepFailed;
            self.last_successful_time = self.sim.state().t;
            let cause = match e.is_integration_failure() {
                true => format!("; {}", likely_cause(&self.sim.model, self.sim.state())),
                false => String::new(),
            };
            return Err(Fault::discard(format!(
                "fmi2DoStep from {cp} to {target} failed ({e}{cause}); the state is back at t = {}",
                self.sim.state().t
            )));
        }
        // The drift monitor (docs/reliability.md): a warning once per
        // conserved quantity, a discard beyond the failure bound.
        match self.sim.check_drift() {
            Ok(drifts) => {
                for d in drifts.into_iter().flatten() {
                    let cause = likely_cause(&self.sim.model, self.sim.state());
                    self.log(
                        fmi2Warning,
                        &format!(
                            "fmi2DoStep: at t = {target}: {} = {:.2e} exceeds {DRIFT_WARNING:e}: the integration is inaccurate; {cause}",
                            d.what.name(),
                            d.value
                        ),
                    );
                }
            }
            Err(e) => {
                self.state = State::StepFailed;
                self.last_successful_time = self.sim.state().t;
                return Err(Fault::discard(format!(
                    "fmi2DoStep: the outputs at {target}: {e}"
                )));
            }
        }
        self.last_successful_time = self.sim.state().t;
        Ok(())
    }

    pub fn last_successful_time(&self) -> f64 {
        self.last_successful_time
    }

    fn param_values(&self) -> Vec<f64> {
        self.table
            .params()
            .map(|(_, k, _)| k.get(&self.spec))
            .collect()
    }

    pub fn save(&self) -> Res<Saved> {
        Ok(Saved {
            guid: self.guid.clone(),
            machine: self.state,
            params: self.param_values(),
            inputs_set: self.inputs_set.clone(),
            snapshot: self.sim.snapshot(),
            last_successful_time: self.last_successful_time,
            start_time: self.start_time,
            stop_time: self.stop_time,
        })
    }

    pub fn restore(&mut self, s: &Saved) -> Res {
        if s.guid != self.guid {
            return Err(Fault::error(format!(
                "fmi2SetFMUstate: the state belongs to another model (GUID {}, this FMU {})",
                s.guid, self.guid
            )));
        }
        let keys: Vec<ParamKey> = self.table.params().map(|(_, k, _)| k).collect();
        if keys.len() != s.params.len() {
            return Err(Fault::error(
                "fmi2SetFMUstate: the state has a different parameter list",
            ));
        }
        // A deserialized state's values come from the importer's bytes:
        // refuse what `ParamKey::set` cannot write (it panics on an
        // Enumeration value that is no item) and what no parameter may hold
        // (NaN, an infinity but a torque limit's).
        for ((k, v), &x) in keys
            .iter()
            .zip(self.table.params().map(|p| p.2))
            .zip(&s.params)
        {
            k.check_value(x).map_err(|e| {
                let e = if k.enumeration().is_some() {
                    e
                } else {
                    format!("{}: {e}", v.name)
                };
                Fault::error(format!("fmi2SetFMUstate: {e}"))
            })?;
        }
        if self.param_values() != s.params {
            for (k, &x) in keys.iter().zip(&s.params) {
                k.set(&mut self.spec, x);
            }
            self.params_dirty = true;
        }
        // A state saved after initialization has its parameters applied; one
        // saved before keeps them pending until fmi2ExitInitializationMode.
        if !matches!(s.machine, State::Instantiated | State::InitializationMode) {
            self.apply_parameters()
                .map_err(|f| Fault::error(format!("fmi2SetFMUstate: {}", f.message)))?;
        }
        if !fits(&self.sim, &s.snapshot) {
            return Err(Fault::error(
                "fmi2SetFMUstate: the state's sizes do not match this model's",
            ));
        }
        self.sim.restore(&s.snapshot);
        if s.inputs_set.len() == self.inputs_set.len() {
            self.inputs_set.copy_from_slice(&s.inputs_set);
        }
        // The input derivatives are not part of the FMU state: held again.
        self.sim.ramp.clear();
        self.last_successful_time = s.last_successful_time;
        self.start_time = s.start_time;
        self.stop_time = s.stop_time;
        self.state = s.machine;
        Ok(())
    }

    /// A state from the importer's bytes, refused (with the reason) unless
    /// this FMU could have saved it: the GUID, the machine state (one
    /// `fmi2GetFMUstate` can save), finite times, state and inputs
    /// ([`Snapshot::validate`]). The parameter values are checked by
    /// [`Instance::restore`] (`fmi2SetFMUstate`), as for a state from
    /// `fmi2GetFMUstate`.
    pub fn deserialize(&self, bytes: &[u8]) -> Res<Saved> {
        let s = Saved::from_bytes(bytes, &self.sim.model)
            .map_err(|e| Fault::error(format!("fmi2DeSerializeFMUstate: {e}")))?;
        if s.guid != self.guid {
            return Err(Fault::error(format!(
                "fmi2DeSerializeFMUstate: the state belongs to another model (GUID {}, this FMU {})",
                s.guid, self.guid
            )));
        }
        Ok(s)
    }
}
