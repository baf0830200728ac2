//! Bounded fuzzing of the FMI 2.0 API (issue #11, docs/reliability.md):
//! random call sequences over every entry point — calls out of order, bad
//! arguments, NULL where the FMU can check it, NaN and infinite values,
//! unknown value references, FMU states got, set, freed, serialized and
//! deserialized from intact, mutated and garbage bytes — on the built-in
//! example and a flexible model.
//!
//! Each sequence runs in a child process (this test binary again, running
//! only [`fuzz_child`]), so that a crash, an abort or a hang is caught: the
//! parent kills a child after a timeout. The oracle is the state table
//! (`gyroflex_fmu::machine::TABLE`) and the transitions of the standard's
//! state figure: no `fmi2OK` for a call the current state forbids, nor for
//! arguments the standard forbids; no `fmi2Fatal` (the FMU returns it only
//! for a caught panic); no status outside `fmi2Status`; no panic text in a
//! log message or on stderr; `fmi2Instantiate` with bad arguments returns
//! NULL.
//!
//! Reproducible: sequence `k` of seed `S` is the same calls every time.
//! Environment: `GYROFLEX_FUZZ_SEED` (default [`SEED`]),
//! `GYROFLEX_FUZZ_CASES` (sequences, default 1000 in release, 100 in debug),
//! `GYROFLEX_FUZZ_CALLS` (calls per sequence, default 50),
//! `GYROFLEX_FUZZ_SECONDS` (time budget: no sequence starts after it),
//! `GYROFLEX_FUZZ_CASE` (run only that sequence), `GYROFLEX_FUZZ_JOBS`
//! (children at a time, default 2). Run longer with, for example,
//! `GYROFLEX_FUZZ_CASES=20000 GYROFLEX_FUZZ_SECONDS=3600 cargo test
//! --release -p gyroflex-fmu --test fmu_fuzz -- --nocapture`.

#![allow(non_upper_case_globals)]

mod common;

use common::*;
use gyroflex::model::Model;
use gyroflex::parameters::{FmuCausality, FmuKind, FmuTable, ParamKey};
use gyroflex_fmu::fmi2::*;
use gyroflex_fmu::machine::{Func, State};
use std::ffi::{CStr, CString};
use std::os::raw::c_char;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::ptr::{null, null_mut};
use std::time::{Duration, Instant};

/// The default seed.
pub const SEED: u64 = 0x6779_726f_666c_6578;
/// Set in a child: `<fmu root>|<model id>|<seed>|<case>|<calls>`.
const CHILD: &str = "GYROFLEX_FUZZ_CHILD";

fn setting<T: std::str::FromStr>(name: &str, default: T) -> T {
    match std::env::var(name) {
        Ok(s) => s
            .parse()
            .unwrap_or_else(|_| panic!("{name}={s}: not a number")),
        Err(_) => default,
    }
}

fn seed() -> u64 {
    match std::env::var("GYROFLEX_FUZZ_SEED") {
        Ok(s) => {
            let s = s.trim_start_matches("0x");
            u64::from_str_radix(s, 16).unwrap_or_else(|_| panic!("GYROFLEX_FUZZ_SEED={s}: hex"))
        }
        Err(_) => SEED,
    }
}

/// SplitMix64.
struct Rng(u64);

impl Rng {
    fn for_case(seed: u64, case: usize) -> Rng {
        Rng(seed ^ (case as u64 + 1).wrapping_mul(0xD1B5_4A32_D192_ED03))
    }
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
    fn chance(&mut self, p: f64) -> bool {
        ((self.next() >> 11) as f64) < p * (1u64 << 53) as f64
    }
    fn pick<T: Copy>(&mut self, xs: &[T]) -> T {
        xs[self.below(xs.len())]
    }
}

/// The models fuzzed: the built-in example and a flexible body.
fn fuzzed_models() -> Vec<Model> {
    let flex = models()
        .into_iter()
        .find(|p| p.ends_with("bus_4vscmg_flex_arrays.toml"))
        .unwrap();
    vec![
        gyroflex::examples::builtin().unwrap(),
        shortened(&flex, 1.0),
    ]
}

/// One child's outcome: why it failed, if it did.
fn run_child(
    root: &Path,
    id: &str,
    seed: u64,
    case: usize,
    calls: usize,
    out: &Path,
) -> Result<Stats, String> {
    let (so, se) = (
        out.join(format!("{case}.out")),
        out.join(format!("{case}.err")),
    );
    let mut child = Command::new(std::env::current_exe().unwrap())
        .args(["fuzz_child", "--exact", "--nocapture", "--test-threads=1"])
        .env(
            CHILD,
            format!("{}|{id}|{seed:x}|{case}|{calls}", root.display()),
        )
        .env_remove("RUST_BACKTRACE")
        .stdin(Stdio::null())
        .stdout(std::fs::File::create(&so).unwrap())
        .stderr(std::fs::File::create(&se).unwrap())
        .spawn()
        .unwrap();
    let timeout = Duration::from_secs(if cfg!(debug_assertions) { 300 } else { 60 });
    let start = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break Some(s);
        }
        if start.elapsed() > timeout {
            let _ = child.kill();
            let _ = child.wait();
            break None;
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    let stdout = std::fs::read_to_string(&so).unwrap_or_default();
    let stderr = std::fs::read_to_string(&se).unwrap_or_default();
    let tail = |s: &str| {
        s.lines()
            .rev()
            .take(60)
            .collect::<Vec<_>>()
            .into_iter()
            .rev()
            .collect::<Vec<_>>()
            .join("\n")
    };
    let why = match status {
        None => format!("hang: no exit after {timeout:?}"),
        Some(s) if !s.success() => format!("exit status {s}"),
        Some(_) if stderr.contains("panicked") => "panic text on stderr".into(),
        Some(_) if !stdout.contains("fuzz case done") => "the child did not run the case".into(),
        Some(_) => {
            if std::env::var_os("GYROFLEX_FUZZ_TRACE").is_some() {
                eprintln!("{stdout}");
            }
            return Stats::parse(&stdout).ok_or_else(|| "no statistics".to_string());
        }
    };
    Err(format!(
        "{why}\n--- stdout\n{}\n--- stderr\n{}",
        tail(&stdout),
        tail(&stderr)
    ))
}

/// The parent: packages the FMUs, runs the sequences in children, reports.
#[test]
fn fmi_call_sequences_keep_to_the_state_table() {
    if std::env::var_os(CHILD).is_some() {
        return;
    }
    let seed = seed();
    let debug = cfg!(debug_assertions);
    let cases: usize = setting("GYROFLEX_FUZZ_CASES", if debug { 100 } else { 1000 });
    let calls: usize = setting("GYROFLEX_FUZZ_CALLS", 50);
    let budget = Duration::from_secs(setting(
        "GYROFLEX_FUZZ_SECONDS",
        if debug { 240 } else { 50 },
    ));
    let jobs: usize = setting("GYROFLEX_FUZZ_JOBS", 2);
    let only: Option<usize> = std::env::var("GYROFLEX_FUZZ_CASE")
        .ok()
        .map(|s| s.parse().unwrap());
    let fmus: Vec<Unpacked> = fuzzed_models().iter().map(package).collect();
    let out = tempfile::tempdir().unwrap();
    let todo: Vec<usize> = match only {
        Some(k) => vec![k],
        None => (0..cases).collect(),
    };
    let start = Instant::now();
    let next = std::sync::atomic::AtomicUsize::new(0);
    let failures = std::sync::Mutex::new(Vec::new());
    let total = std::sync::Mutex::new(Stats::default());
    let ran = std::sync::atomic::AtomicUsize::new(0);
    std::thread::scope(|s| {
        for _ in 0..jobs.max(1) {
            s.spawn(|| loop {
                let i = next.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
                if i >= todo.len() || start.elapsed() > budget {
                    break;
                }
                let case = todo[i];
                let u = &fmus[case % fmus.len()];
                match run_child(&u.root, &u.model.name, seed, case, calls, out.path()) {
                    Ok(st) => total.lock().unwrap().add(&st),
                    Err(why) => failures
                        .lock()
                        .unwrap()
                        .push((case, u.model.name.clone(), why)),
                }
                ran.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
            });
        }
    });
    let ran = ran.into_inner();
    let failures = failures.into_inner().unwrap();
    eprintln!(
        "fmu_fuzz: seed {seed:#x}: {ran} sequences of {calls} calls ({} models) in {:.1} s, {} failed",
        fmus.len(),
        start.elapsed().as_secs_f64(),
        failures.len()
    );
    let total = total.into_inner().unwrap();
    let [ok, warning, discard, error] = total.by_status;
    let states: Vec<&str> = gyroflex_fmu::machine::COLUMNS
        .iter()
        .filter(|s| total.states & **s as u8 != 0)
        .map(|s| s.name())
        .collect();
    eprintln!(
        "fmu_fuzz: statuses: {ok} fmi2OK, {warning} fmi2Warning, {discard} fmi2Discard, {error} fmi2Error; {} steps completed; states visited: {}",
        total.steps,
        states.join(", ")
    );
    let n_fail = failures.len();
    for (case, id, why) in &failures {
        eprintln!(
            "== case {case} ({id}) failed: {why}\n   rerun: GYROFLEX_FUZZ_SEED={seed:x} GYROFLEX_FUZZ_CASE={case} cargo test -p gyroflex-fmu --test fmu_fuzz -- --nocapture"
        );
    }
    assert_eq!(n_fail, 0, "{n_fail} fuzz sequences failed (above)");
    assert!(
        ran >= todo.len().min(10),
        "only {ran} sequences ran in the time budget"
    );
}

/// The child: runs one sequence when [`CHILD`] says which.
#[test]
fn fuzz_child() {
    let Ok(arg) = std::env::var(CHILD) else {
        return;
    };
    let parts: Vec<&str> = arg.split('|').collect();
    let [root, id, seed, case, calls] = parts[..] else {
        panic!("{CHILD}={arg}")
    };
    let seed = u64::from_str_radix(seed, 16).unwrap();
    let (case, calls): (usize, usize) = (case.parse().unwrap(), calls.parse().unwrap());
    println!("fuzz case {case} of seed {seed:#x} on {id}");
    let mut f = Fuzz::new(Path::new(root), id, Rng::for_case(seed, case));
    f.run(calls);
    if std::env::var_os("GYROFLEX_FUZZ_TRACE").is_some() {
        println!("{}", f.trace.join("\n"));
    }
    println!("{}", f.stats.line());
    println!("fuzz case done");
}

/// What the oracle expects of a call's status, besides the state table.
#[derive(Clone, Copy, PartialEq)]
enum Args {
    /// Arguments the standard allows: any status.
    Fine,
    /// Arguments the standard forbids (or that this FMU documents as
    /// refused): never `fmi2OK` or `fmi2Warning`.
    Bad,
}

/// The state after a call that returned `fmi2OK` or `fmi2Warning`.
#[derive(Clone, Copy)]
enum Next {
    Same,
    To(State),
}

/// The value references of the model, by kind.
struct Vars {
    n: u32,
    outputs: Vec<u32>,
    inputs: Vec<u32>,
    /// Real parameters with their start values.
    params: Vec<(u32, ParamKey, f64)>,
    enums: Vec<u32>,
    /// The item values of each of `enums`.
    enum_items: Vec<Vec<i32>>,
    strings: Vec<u32>,
}

impl Vars {
    fn new(model: &Model) -> Vars {
        let t = FmuTable::new(model);
        let mut v = Vars {
            n: t.variables.len() as u32,
            outputs: Vec::new(),
            inputs: Vec::new(),
            params: Vec::new(),
            enums: Vec::new(),
            enum_items: Vec::new(),
            strings: Vec::new(),
        };
        for (i, x) in t.variables.iter().enumerate() {
            let vr = i as u32;
            match (x.causality, x.kind) {
                (FmuCausality::Output, _) => v.outputs.push(vr),
                (FmuCausality::Input, _) => v.inputs.push(vr),
                (_, FmuKind::Param(k)) if k.enumeration().is_some() => {
                    v.enums.push(vr);
                    let items = k.enumeration().map_or(&[][..], |e| e.items);
                    v.enum_items.push(items.iter().map(|i| i.1).collect());
                }
                (_, FmuKind::Param(k)) => v.params.push((vr, k, k.get(&model.spec))),
                (_, FmuKind::Str(_)) => v.strings.push(vr),
                _ => {}
            }
        }
        v
    }
}

/// What the fuzzer knows of an FMU state: its machine state and time.
type Known = (State, Option<f64>);

/// A live FMU state and what the fuzzer knows of it.
#[derive(Clone, Copy)]
struct Handle {
    ptr: fmi2FMUstate,
    machine: State,
    t: Option<f64>,
}

struct Fuzz {
    api: Api,
    rng: Rng,
    env: Box<Env>,
    c: fmi2Component,
    state: State,
    t: Option<f64>,
    t_start: f64,
    handles: Vec<Handle>,
    blobs: Vec<(Vec<u8>, State, Option<f64>)>,
    guid: String,
    uri: String,
    vars: Vars,
    trace: Vec<String>,
    stats: Stats,
}

/// What a sequence did: calls on the instance by status (`fmi2OK` …
/// `fmi2Error`), `fmi2DoStep`s that returned `fmi2OK`, and the states
/// visited (a mask of `State` bits).
#[derive(Default, Clone, Copy)]
struct Stats {
    by_status: [u64; 4],
    steps: u64,
    states: u8,
}

impl Stats {
    fn line(&self) -> String {
        let [ok, warning, discard, error] = self.by_status;
        format!(
            "fuzz stats: {ok} {warning} {discard} {error} {} {}",
            self.steps, self.states
        )
    }

    fn parse(stdout: &str) -> Option<Stats> {
        let line = stdout
            .lines()
            .find_map(|l| l.strip_prefix("fuzz stats: "))?;
        let v: Vec<u64> = line.split(' ').filter_map(|x| x.parse().ok()).collect();
        let [ok, warning, discard, error, steps, states] = v[..] else {
            return None;
        };
        Some(Stats {
            by_status: [ok, warning, discard, error],
            steps,
            states: states as u8,
        })
    }

    fn add(&mut self, o: &Stats) {
        for (a, b) in self.by_status.iter_mut().zip(o.by_status) {
            *a += b;
        }
        self.steps += o.steps;
        self.states |= o.states;
    }
}

/// The machine state a serialized state holds (after the magic, the GUID
/// length and the GUID).
fn machine_of(blob: &[u8], guid: &str) -> Option<State> {
    blob.get(16 + guid.len()).and_then(|&b| State::from_u8(b))
}

impl Fuzz {
    fn new(root: &Path, id: &str, rng: Rng) -> Fuzz {
        let text = std::fs::read_to_string(root.join("resources/model.json")).unwrap();
        let spec = gyroflex::model::load::parse_str(
            &text,
            gyroflex::model::load::Format::Json,
            "model.json",
        )
        .unwrap();
        let model = Model::from_spec(&spec).unwrap();
        let so: PathBuf = root.join("binaries/linux64").join(format!("{id}.so"));
        Fuzz {
            api: Api::load(&so),
            rng,
            env: Box::default(),
            c: null_mut(),
            state: State::Instantiated,
            t: None,
            t_start: model.simulation.t_start,
            handles: Vec::new(),
            blobs: Vec::new(),
            guid: gyroflex::fmi_meta::guid_of_json(&text),
            uri: format!("file://{}", root.join("resources").display()),
            vars: Vars::new(&model),
            trace: Vec::new(),
            stats: Stats::default(),
        }
    }

    fn fail(&self, why: &str) -> ! {
        let trace = self
            .trace
            .iter()
            .rev()
            .take(40)
            .rev()
            .cloned()
            .collect::<Vec<_>>();
        panic!("oracle: {why}\nlast calls:\n  {}", trace.join("\n  "));
    }

    /// Log lines since the last check: none may mention a panic.
    fn check_log(&mut self) {
        for l in self.env.take() {
            if l.message.contains("panic") || l.message.contains("internal error") {
                self.fail(&format!("log line: {}", l.message));
            }
        }
    }

    /// The oracle for one call on the instance.
    fn check(&mut self, func: Func, what: String, status: fmi2Status, args: Args, next: Next) {
        self.trace
            .push(format!("[{}] {what} -> {status}", self.state.name()));
        self.check_log();
        if let Some(n) = self.stats.by_status.get_mut(status as usize) {
            *n += 1;
        }
        if func == Func::DoStep && status == fmi2OK {
            self.stats.steps += 1;
        }
        self.stats.states |= self.state as u8;
        if !(fmi2OK..=fmi2Fatal).contains(&status) {
            self.fail(&format!(
                "status {status} is not an fmi2Status this FMU may return"
            ));
        }
        if status == fmi2Fatal {
            self.fail("fmi2Fatal: a panic was caught");
        }
        let allowed = func.allowed().contains(self.state);
        if !allowed && status != fmi2Error {
            self.fail(&format!(
                "{} in state {} returned {status}, not fmi2Error",
                func.name(),
                self.state.name()
            ));
        }
        if allowed && args == Args::Bad && matches!(status, fmi2OK | fmi2Warning) {
            self.fail("a call with arguments the standard forbids returned OK");
        }
        self.state = match (status, next) {
            (fmi2Error, _) => State::Error,
            (fmi2Discard, _) if func == Func::DoStep => State::StepFailed,
            (fmi2OK | fmi2Warning, Next::To(s)) => s,
            _ => self.state,
        };
    }

    fn instantiate(&mut self, logging: bool) -> fmi2Component {
        let cb = callbacks(&self.env);
        let (n, g, u) = (c("fuzz"), c(&self.guid), c(&self.uri));
        unsafe {
            (self.api.Instantiate)(
                n.as_ptr(),
                fmi2CoSimulation,
                g.as_ptr(),
                u.as_ptr(),
                &cb,
                0,
                logging as i32,
            )
        }
    }

    /// `fmi2Instantiate` with one bad argument returns NULL.
    fn bad_instantiate(&mut self) {
        let cb = callbacks(&self.env);
        let (n, g, u) = (c("fuzz"), c(&self.guid), c(&self.uri));
        let wrong = c("{00000000-0000-0000-0000-000000000000}");
        let http = c("http://example.com/resources");
        let k = self.rng.below(6);
        let r = unsafe {
            let i = self.api.Instantiate;
            match k {
                0 => i(
                    n.as_ptr(),
                    fmi2ModelExchange,
                    g.as_ptr(),
                    u.as_ptr(),
                    &cb,
                    0,
                    1,
                ),
                1 => i(
                    n.as_ptr(),
                    fmi2CoSimulation,
                    wrong.as_ptr(),
                    u.as_ptr(),
                    &cb,
                    0,
                    1,
                ),
                2 => i(null(), fmi2CoSimulation, g.as_ptr(), u.as_ptr(), &cb, 0, 1),
                3 => i(
                    n.as_ptr(),
                    fmi2CoSimulation,
                    g.as_ptr(),
                    http.as_ptr(),
                    &cb,
                    0,
                    1,
                ),
                4 => i(n.as_ptr(), fmi2CoSimulation, null(), u.as_ptr(), &cb, 0, 1),
                _ => i(
                    n.as_ptr(),
                    fmi2CoSimulation,
                    g.as_ptr(),
                    u.as_ptr(),
                    null(),
                    0,
                    1,
                ),
            }
        };
        self.trace
            .push(format!("fmi2Instantiate(bad argument {k}) -> {r:p}"));
        self.check_log();
        if !r.is_null() {
            self.fail("fmi2Instantiate with a bad argument returned an instance");
        }
    }

    /// Frees the instance and instantiates a new one (the FMU states of
    /// the old one are dropped; serialized ones stay usable).
    fn reinstantiate(&mut self) {
        if !self.c.is_null() {
            unsafe { (self.api.FreeInstance)(self.c) };
            self.trace.push("fmi2FreeInstance".into());
        }
        unsafe { (self.api.FreeInstance)(null_mut()) };
        let logging = self.rng.chance(0.3);
        self.c = self.instantiate(logging);
        self.trace
            .push(format!("fmi2Instantiate(loggingOn = {logging})"));
        self.check_log();
        if self.c.is_null() {
            self.fail(&format!("fmi2Instantiate failed: {}", self.env.messages()));
        }
        self.state = State::Instantiated;
        self.t = Some(self.t_start);
        self.handles.clear();
    }

    fn run(&mut self, calls: usize) {
        unsafe {
            assert_eq!(CStr::from_ptr((self.api.GetVersion)()).to_str(), Ok("2.0"));
            assert_eq!(
                CStr::from_ptr((self.api.GetTypesPlatform)()).to_str(),
                Ok("default")
            );
        }
        for _ in 0..self.rng.below(3) {
            self.bad_instantiate();
        }
        self.reinstantiate();
        for _ in 0..calls {
            self.one_call();
        }
        for h in std::mem::take(&mut self.handles) {
            let mut p = h.ptr;
            let s = unsafe { (self.api.FreeFMUstate)(self.c, &mut p) };
            self.check(
                Func::FreeFMUstate,
                "fmi2FreeFMUstate (at the end)".into(),
                s,
                Args::Fine,
                Next::Same,
            );
        }
        unsafe { (self.api.FreeInstance)(self.c) };
        self.check_log();
    }

    /// The next call of an ordinary run from the modelled state, with
    /// good arguments (half the calls: so that sequences get past
    /// initialization and step, and the random calls meet every state).
    fn ordinary_call(&mut self) {
        match self.state {
            State::Instantiated if self.rng.chance(0.3) => {
                // Far from 0 too: tolerances relative to |t| show there.
                let start = self.rng.pick(&[self.t_start, self.t_start, 1e9, -5.0]);
                let s = unsafe { (self.api.SetupExperiment)(self.c, 0, 0.0, start, 0, 0.0) };
                if s == fmi2OK {
                    self.t = Some(start);
                }
                let what = format!("fmi2SetupExperiment(start {start:?})");
                self.check(Func::SetupExperiment, what, s, Args::Fine, Next::Same);
            }
            State::Instantiated => self.simple(Func::EnterInitializationMode),
            State::InitializationMode if self.rng.chance(0.2) => self.set_real(),
            State::InitializationMode => self.simple(Func::ExitInitializationMode),
            State::StepComplete => match (self.rng.below(10), self.t) {
                (0, _) | (_, None) => self.read_time(),
                (1, _) => self.set_real(),
                (2, _) => self.get_real(),
                (_, Some(t)) => {
                    let h = self.rng.pick(&[1e-3, 0.01, 0.05]);
                    // Now and then half a step away: never accepted.
                    let wrong = self.rng.chance(0.1);
                    let cp = if wrong { t + 0.5 * h } else { t };
                    let s = unsafe { (self.api.DoStep)(self.c, cp, h, fmi2True) };
                    if s == fmi2OK {
                        self.t = Some(cp + h);
                    }
                    let what = format!("fmi2DoStep({cp:?}, {h:?}, 1)");
                    let args = if wrong { Args::Bad } else { Args::Fine };
                    self.check(Func::DoStep, what, s, args, Next::To(State::StepComplete));
                }
            },
            _ if !self.handles.is_empty() && self.rng.chance(0.3) => self.set_state(),
            _ => self.simple(Func::Reset),
        }
    }

    /// One call: half ordinary, half random (weighted towards the
    /// ordinary flow too).
    fn one_call(&mut self) {
        if self.rng.chance(0.5) {
            return self.ordinary_call();
        }
        match self.rng.below(100) {
            0..=3 => self.setup_experiment(),
            4..=8 => self.simple(Func::EnterInitializationMode),
            9..=13 => self.simple(Func::ExitInitializationMode),
            14..=15 => self.simple(Func::Terminate),
            16..=21 => self.simple(Func::Reset),
            22..=35 => self.do_step(),
            36..=45 => self.get_real(),
            46..=52 => self.set_real(),
            53..=56 => self.integers(),
            57..=59 => self.booleans_and_strings(),
            60..=63 => self.get_state(),
            64..=67 => self.set_state(),
            68..=70 => self.free_state(),
            71..=75 => self.serialize(),
            76..=81 => self.deserialize(),
            82..=84 => self.status(),
            85..=87 => self.derivatives(),
            88..=90 => self.debug_logging(),
            91 => self.simple(Func::CancelStep),
            92..=93 => self.bad_instantiate(),
            94 => self.reinstantiate(),
            _ => self.read_time(),
        }
    }

    fn simple(&mut self, f: Func) {
        let api = &self.api;
        let (s, next) = unsafe {
            match f {
                Func::EnterInitializationMode => (
                    (api.EnterInitializationMode)(self.c),
                    Next::To(State::InitializationMode),
                ),
                Func::ExitInitializationMode => (
                    (api.ExitInitializationMode)(self.c),
                    Next::To(State::StepComplete),
                ),
                Func::Terminate => ((api.Terminate)(self.c), Next::To(State::Terminated)),
                Func::Reset => ((api.Reset)(self.c), Next::To(State::Instantiated)),
                _ => ((api.CancelStep)(self.c), Next::Same),
            }
        };
        // fmi2CancelStep is allowed in no state this FMU enters.
        let args = if f == Func::CancelStep {
            Args::Bad
        } else {
            Args::Fine
        };
        if f == Func::Reset && s == fmi2OK {
            self.t = Some(self.t_start);
        }
        self.check(f, f.name().into(), s, args, next);
    }

    fn time_value(&mut self) -> f64 {
        let t = self.t.unwrap_or(self.t_start);
        match self.rng.below(10) {
            0 => f64::NAN,
            1 => self
                .rng
                .pick(&[f64::INFINITY, f64::NEG_INFINITY, 1e300, -1e300]),
            2 => self.rng.pick(&[1e9, -5.0, 1e-300]),
            _ => t,
        }
    }

    fn setup_experiment(&mut self) {
        let tol_defined = self.rng.chance(0.5);
        let tol = self
            .rng
            .pick(&[1e-6, 1e-9, 0.0, -1.0, f64::NAN, f64::INFINITY]);
        let start = self.time_value();
        let stop_defined = self.rng.chance(0.5);
        let stop = start
            + self
                .rng
                .pick(&[0.3, 10.0, 0.0, -1.0, f64::NAN, f64::INFINITY]);
        let bad = (tol_defined && !(tol.is_finite() && tol > 0.0))
            || !start.is_finite()
            || (stop_defined && !(stop.is_finite() && stop >= start));
        let s = unsafe {
            (self.api.SetupExperiment)(
                self.c,
                tol_defined as i32,
                tol,
                start,
                stop_defined as i32,
                stop,
            )
        };
        if s == fmi2OK || s == fmi2Warning {
            self.t = Some(start);
        }
        let what = format!(
            "fmi2SetupExperiment({tol_defined}, {tol:?}, {start:?}, {stop_defined}, {stop:?})"
        );
        self.check(
            Func::SetupExperiment,
            what,
            s,
            if bad { Args::Bad } else { Args::Fine },
            Next::Same,
        );
    }

    fn do_step(&mut self) {
        let t = self.t.unwrap_or(self.t_start);
        let h = match self.rng.below(10) {
            0 => self
                .rng
                .pick(&[0.0, -0.1, f64::NAN, f64::INFINITY, f64::NEG_INFINITY]),
            1 => self.rng.pick(&[1e-300, 1e8, 1e300]),
            _ => self.rng.pick(&[1e-3, 0.01, 0.05]),
        };
        let (cp, wrong) = match self.rng.below(10) {
            0 => (self.rng.pick(&[f64::NAN, f64::INFINITY, -1e300]), true),
            1 => (t + self.rng.pick(&[0.5, -1.0, 3.0]), self.t.is_some()),
            2 => (f64::from_bits(t.to_bits().wrapping_add(2)), false),
            _ => (t, false),
        };
        let flag = self.rng.pick(&[fmi2True, fmi2False]);
        let s = unsafe { (self.api.DoStep)(self.c, cp, h, flag) };
        // h = 1e8 takes over 1e7 internal steps with RK4 and with DOPRI5.
        let bad = !(h > 0.0 && h.is_finite()) || wrong || h >= 1e8 || cp + h == cp;
        if s == fmi2OK {
            self.t = Some(cp + h);
        }
        let what = format!("fmi2DoStep({cp:?}, {h:?}, {flag})");
        self.check(
            Func::DoStep,
            what,
            s,
            if bad { Args::Bad } else { Args::Fine },
            Next::To(State::StepComplete),
        );
    }

    /// Value references: mostly of `pool`, some of any kind, some unknown.
    fn vrs(&mut self, pool: &[u32]) -> Vec<u32> {
        let n = self.rng.pick(&[0, 1, 1, 2, 3, 5]);
        (0..n)
            .map(|_| match self.rng.below(10) {
                0 => self.rng.pick(&[self.vars.n, self.vars.n + 1, u32::MAX]),
                1 => self.rng.below(self.vars.n as usize) as u32,
                _ if !pool.is_empty() => self.rng.pick(pool),
                _ => 0,
            })
            .collect()
    }

    fn read_time(&mut self) {
        let mut v = [0.0];
        let s = unsafe { (self.api.GetReal)(self.c, [0u32].as_ptr(), 1, v.as_mut_ptr()) };
        if s == fmi2OK {
            self.t = Some(v[0]);
        }
        self.check(
            Func::Get,
            format!("fmi2GetReal(time) = {}", v[0]),
            s,
            Args::Fine,
            Next::Same,
        );
    }

    fn get_real(&mut self) {
        let pool: Vec<u32> = [&self.vars.outputs[..], &self.vars.inputs, &[0]].concat();
        let mut pool = pool;
        pool.extend(self.vars.params.iter().map(|p| p.0));
        let vrs = self.vrs(&pool);
        let mut out = vec![0.0; vrs.len()];
        let null_vr = !vrs.is_empty() && self.rng.chance(0.05);
        let null_out = !vrs.is_empty() && self.rng.chance(0.05);
        let s = unsafe {
            (self.api.GetReal)(
                self.c,
                if null_vr { null() } else { vrs.as_ptr() },
                vrs.len(),
                if null_out {
                    null_mut()
                } else {
                    out.as_mut_ptr()
                },
            )
        };
        let not_real = |vr: &u32| {
            *vr >= self.vars.n || self.vars.enums.contains(vr) || self.vars.strings.contains(vr)
        };
        let bad = null_vr || null_out || vrs.iter().any(not_real);
        if s == fmi2OK {
            if let Some(k) = vrs.iter().position(|&v| v == 0) {
                self.t = Some(out[k]);
            }
        }
        self.check(
            Func::Get,
            format!("fmi2GetReal({vrs:?}, null {null_vr}/{null_out})"),
            s,
            if bad { Args::Bad } else { Args::Fine },
            Next::Same,
        );
    }

    /// A value for a Real: of the start's order, or special.
    fn real_value(&mut self, start: f64) -> f64 {
        match self.rng.below(10) {
            0 => self.rng.pick(&[f64::NAN, f64::INFINITY, f64::NEG_INFINITY]),
            1 => self.rng.pick(&[0.0, -1.0]),
            2 => self.rng.pick(&[1e300, -1e300, 5e-324]),
            _ => start * self.rng.pick(&[0.5, 1.0, 2.0]),
        }
    }

    fn set_real(&mut self) {
        let mut pool: Vec<u32> = self.vars.inputs.clone();
        pool.extend(self.vars.params.iter().map(|p| p.0));
        let vrs = self.vrs(&pool);
        let before_init = matches!(self.state, State::Instantiated | State::InitializationMode);
        // Tunable parameters may also be set in stepComplete (the model is
        // rebuilt then: a value that makes no valid model is refused at once).
        let between_steps = self.state == State::StepComplete;
        let mut bad = false;
        let mut vals = Vec::new();
        for &vr in &vrs {
            let param = self.vars.params.iter().find(|p| p.0 == vr).copied();
            let input = self.vars.inputs.contains(&vr);
            let scale = self.rng.pick(&[1.0, 100.0, 0.01]);
            let x = self.real_value(param.map_or(scale, |p| p.2));
            let ok_value = x.is_finite()
                || (x == f64::INFINITY && param.is_some_and(|p| p.1.accepts_infinity()));
            let settable = param.is_some_and(|p| before_init || (between_steps && p.1.tunable()));
            bad |= !(input || param.is_some()) || !ok_value || (param.is_some() && !settable);
            vals.push(x);
        }
        let no_values = !vrs.is_empty() && self.rng.chance(0.05);
        bad |= no_values;
        let p = if no_values { null() } else { vals.as_ptr() };
        let s = unsafe { (self.api.SetReal)(self.c, vrs.as_ptr(), vrs.len(), p) };
        self.check(
            Func::Set,
            format!("fmi2SetReal({vrs:?}, {vals:?}, null {no_values})"),
            s,
            if bad { Args::Bad } else { Args::Fine },
            Next::Same,
        );
    }

    /// fmi2GetInteger / fmi2SetInteger: the Enumerations.
    fn integers(&mut self) {
        let pool = self.vars.enums.clone();
        let vrs = self.vrs(&pool);
        let not_enum = vrs.iter().any(|v| !self.vars.enums.contains(v));
        if self.rng.chance(0.5) {
            let mut out = vec![0i32; vrs.len()];
            let s =
                unsafe { (self.api.GetInteger)(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
            self.check(
                Func::Get,
                format!("fmi2GetInteger({vrs:?})"),
                s,
                if not_enum { Args::Bad } else { Args::Fine },
                Next::Same,
            );
        } else {
            let vals: Vec<i32> = vrs
                .iter()
                .map(|_| self.rng.pick(&[0, 1, 1, 2, 2, 3, -1, i32::MAX, i32::MIN]))
                .collect();
            // A value that is not an item of that variable's Enumeration.
            let items_of = |vr: u32| {
                let k = self.vars.enums.iter().position(|&e| e == vr);
                k.map(|k| self.vars.enum_items[k].clone())
                    .unwrap_or_default()
            };
            let no_item = vrs
                .iter()
                .zip(&vals)
                .any(|(&vr, x)| !items_of(vr).contains(x));
            let fixed = !matches!(self.state, State::Instantiated | State::InitializationMode)
                && !vrs.is_empty();
            let bad = not_enum || no_item || fixed;
            let s =
                unsafe { (self.api.SetInteger)(self.c, vrs.as_ptr(), vrs.len(), vals.as_ptr()) };
            self.check(
                Func::Set,
                format!("fmi2SetInteger({vrs:?}, {vals:?})"),
                s,
                if bad { Args::Bad } else { Args::Fine },
                Next::Same,
            );
        }
    }

    /// fmi2Get/SetBoolean (no Boolean variables), fmi2Get/SetString (only
    /// constants).
    fn booleans_and_strings(&mut self) {
        let strings = self.vars.strings.clone();
        let vrs = self.vrs(&strings);
        let any = !vrs.is_empty();
        let api = &self.api;
        let (f, s, bad, what) = unsafe {
            match self.rng.below(4) {
                0 => {
                    let mut out = vec![0; vrs.len()];
                    (
                        Func::Get,
                        (api.GetBoolean)(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()),
                        any,
                        "fmi2GetBoolean",
                    )
                }
                1 => {
                    let vals = vec![fmi2True; vrs.len()];
                    (
                        Func::Set,
                        (api.SetBoolean)(self.c, vrs.as_ptr(), vrs.len(), vals.as_ptr()),
                        any,
                        "fmi2SetBoolean",
                    )
                }
                2 => {
                    let mut out = vec![null(); vrs.len()];
                    let s = (api.GetString)(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr());
                    if s == fmi2OK && out.iter().any(|p| p.is_null()) {
                        self.fail("fmi2GetString returned NULL with fmi2OK");
                    }
                    let bad = vrs.iter().any(|v| !strings.contains(v));
                    (Func::Get, s, bad, "fmi2GetString")
                }
                _ => {
                    let x = c("x");
                    let vals = vec![x.as_ptr(); vrs.len()];
                    (
                        Func::Set,
                        (api.SetString)(self.c, vrs.as_ptr(), vrs.len(), vals.as_ptr()),
                        any,
                        "fmi2SetString",
                    )
                }
            }
        };
        self.check(
            f,
            format!("{what}({vrs:?})"),
            s,
            if bad { Args::Bad } else { Args::Fine },
            Next::Same,
        );
    }

    fn get_state(&mut self) {
        let reuse = !self.handles.is_empty() && self.rng.chance(0.3);
        let k = self.rng.below(self.handles.len());
        let null = self.rng.chance(0.05);
        let mut slot: fmi2FMUstate = if reuse {
            self.handles[k].ptr
        } else {
            null_mut()
        };
        let machine = self.state;
        let s =
            unsafe { (self.api.GetFMUstate)(self.c, if null { null_mut() } else { &mut slot }) };
        if s == fmi2OK {
            let h = Handle {
                ptr: slot,
                machine,
                t: self.t,
            };
            if reuse {
                self.handles[k] = h;
            } else {
                self.handles.push(h);
            }
        } else if !null
            && slot
                != if reuse {
                    self.handles[k].ptr
                } else {
                    null_mut()
                }
        {
            self.fail("a failed fmi2GetFMUstate changed the importer's variable");
        }
        let what = format!("fmi2GetFMUstate(reuse {reuse}, null {null})");
        self.check(
            Func::GetFMUstate,
            what,
            s,
            if null { Args::Bad } else { Args::Fine },
            Next::Same,
        );
    }

    fn set_state(&mut self) {
        let h = if self.handles.is_empty() || self.rng.chance(0.05) {
            None
        } else {
            Some(self.handles[self.rng.below(self.handles.len())])
        };
        let s = unsafe { (self.api.SetFMUstate)(self.c, h.map_or(null_mut(), |h| h.ptr)) };
        let next = match h {
            Some(h) => {
                if s == fmi2OK {
                    self.t = h.t;
                }
                Next::To(h.machine)
            }
            None => Next::Same,
        };
        let args = if h.is_none() { Args::Bad } else { Args::Fine };
        self.check(
            Func::SetFMUstate,
            format!("fmi2SetFMUstate(null {})", h.is_none()),
            s,
            args,
            next,
        );
    }

    fn free_state(&mut self) {
        let k = (!self.handles.is_empty() && self.rng.chance(0.8))
            .then(|| self.rng.below(self.handles.len()));
        let null = self.rng.chance(0.1);
        let mut slot = k.map_or(null_mut(), |k| self.handles[k].ptr);
        let s =
            unsafe { (self.api.FreeFMUstate)(self.c, if null { null_mut() } else { &mut slot }) };
        if let (Some(k), false, true) = (k, null, s == fmi2OK) {
            if !slot.is_null() {
                self.fail("fmi2FreeFMUstate did not set the variable to NULL");
            }
            self.handles.remove(k);
        }
        let what = format!("fmi2FreeFMUstate(handle {k:?}, null {null})");
        self.check(
            Func::FreeFMUstate,
            what,
            s,
            if null { Args::Bad } else { Args::Fine },
            Next::Same,
        );
    }

    fn serialize(&mut self) {
        let h = (!self.handles.is_empty() && self.rng.chance(0.9))
            .then(|| self.handles[self.rng.below(self.handles.len())]);
        let ptr = h.map_or(null_mut(), |h| h.ptr);
        let mut size = usize::MAX;
        let null_size = self.rng.chance(0.05);
        let s = unsafe {
            (self.api.SerializedFMUstateSize)(
                self.c,
                ptr,
                if null_size { null_mut() } else { &mut size },
            )
        };
        let bad = h.is_none() || null_size;
        self.check(
            Func::SerializedFMUstateSize,
            format!("fmi2SerializedFMUstateSize = {size}"),
            s,
            if bad { Args::Bad } else { Args::Fine },
            Next::Same,
        );
        let Some(h) = h.filter(|_| s == fmi2OK) else {
            return;
        };
        let wrong = self.rng.chance(0.1);
        let n = if wrong {
            size.saturating_sub(1 + self.rng.below(8))
        } else {
            size
        };
        let mut buf = vec![0u8; n];
        let null_buf = n > 0 && self.rng.chance(0.05);
        let p = if null_buf {
            null_mut()
        } else {
            buf.as_mut_ptr() as *mut c_char
        };
        let s = unsafe { (self.api.SerializeFMUstate)(self.c, h.ptr, p, n) };
        if s == fmi2OK {
            self.blobs.push((buf, h.machine, h.t));
        }
        let bad = wrong || null_buf;
        self.check(
            Func::SerializeFMUstate,
            format!("fmi2SerializeFMUstate(size {n} of {size})"),
            s,
            if bad { Args::Bad } else { Args::Fine },
            Next::Same,
        );
    }

    /// Bytes to deserialize: intact, mutated or garbage; with what the
    /// oracle knows of them (`Some(true)`: must be accepted-able, `None`:
    /// either, `Some(false)`: must be refused).
    fn state_bytes(&mut self) -> (Vec<u8>, Option<bool>, Option<Known>) {
        if self.blobs.is_empty() || self.rng.chance(0.1) {
            let n = self.rng.pick(&[0, 1, 8, 64, 1000]);
            let mut b: Vec<u8> = (0..n).map(|_| self.rng.next() as u8).collect();
            if n >= 8 && self.rng.chance(0.5) {
                b[..8].copy_from_slice(b"GYFXFMU3");
            }
            return (b, Some(false), None);
        }
        let (mut b, machine, t) = self.blobs[self.rng.below(self.blobs.len())].clone();
        match self.rng.below(6) {
            0..=1 => (b, Some(true), Some((machine, t))),
            2 => {
                let n = self.rng.below(b.len());
                b.truncate(n);
                (b, Some(false), None)
            }
            3 => {
                b.push(self.rng.next() as u8);
                (b, Some(false), None)
            }
            _ => {
                for _ in 0..1 + self.rng.below(4) {
                    let i = self.rng.below(b.len());
                    b[i] ^= 1 << self.rng.below(8);
                }
                let m = machine_of(&b, &self.guid);
                (b, None, m.map(|m| (m, None)))
            }
        }
    }

    fn deserialize(&mut self) {
        let (bytes, known, meta) = self.state_bytes();
        let reuse = !self.handles.is_empty() && self.rng.chance(0.3);
        let k = self.rng.below(self.handles.len());
        let mut slot: fmi2FMUstate = if reuse {
            self.handles[k].ptr
        } else {
            null_mut()
        };
        let before = slot;
        let null_slot = self.rng.chance(0.05);
        let null_bytes = !bytes.is_empty() && self.rng.chance(0.05);
        let s = unsafe {
            (self.api.DeSerializeFMUstate)(
                self.c,
                if null_bytes {
                    null()
                } else {
                    bytes.as_ptr() as *const c_char
                },
                bytes.len(),
                if null_slot { null_mut() } else { &mut slot },
            )
        };
        if s == fmi2OK && !null_slot {
            let (machine, t) =
                meta.unwrap_or_else(|| self.fail("a deserialized state has no machine state"));
            let h = Handle {
                ptr: slot,
                machine,
                t,
            };
            if reuse {
                self.handles[k] = h;
            } else {
                self.handles.push(h);
            }
        } else if !null_slot && slot != before {
            self.fail("a failed fmi2DeSerializeFMUstate changed the importer's variable");
        }
        let bad = known == Some(false) || null_slot || null_bytes;
        let allowed = Func::DeSerializeFMUstate.allowed().contains(self.state);
        if known == Some(true) && allowed && !null_slot && !null_bytes && s != fmi2OK {
            self.fail(&format!(
                "an intact serialized state was refused: {}",
                self.env.messages()
            ));
        }
        let what = format!("fmi2DeSerializeFMUstate({} bytes, known {known:?}, reuse {reuse}, null {null_slot}/{null_bytes})", bytes.len());
        self.check(
            Func::DeSerializeFMUstate,
            what,
            s,
            if bad { Args::Bad } else { Args::Fine },
            Next::Same,
        );
    }

    fn status(&mut self) {
        let kind = self.rng.pick(&[
            fmi2DoStepStatus,
            fmi2PendingStatus,
            fmi2LastSuccessfulTime,
            fmi2Terminated,
            7,
            -1,
        ]);
        let null = self.rng.chance(0.1);
        let api = &self.api;
        let which = self.rng.below(5);
        let s = unsafe {
            let (mut st, mut r, mut i, mut b, mut p) = (0, 0.0, 0, 0, std::ptr::null());
            match which {
                0 => (api.GetStatus)(self.c, kind, if null { null_mut() } else { &mut st }),
                1 => (api.GetRealStatus)(self.c, kind, if null { null_mut() } else { &mut r }),
                2 => (api.GetIntegerStatus)(self.c, kind, if null { null_mut() } else { &mut i }),
                3 => (api.GetBooleanStatus)(self.c, kind, if null { null_mut() } else { &mut b }),
                _ => (api.GetStringStatus)(self.c, kind, if null { null_mut() } else { &mut p }),
            }
        };
        // Only fmi2LastSuccessfulTime (Real) and fmi2Terminated (Boolean)
        // are available: fmi2DoStep never returns fmi2Pending.
        let available = (which == 1 && kind == fmi2LastSuccessfulTime)
            || (which == 3 && kind == fmi2Terminated);
        let bad = null || !available;
        self.check(
            Func::GetStatus,
            format!("fmi2Get*Status #{which}({kind}, null {null})"),
            s,
            if bad { Args::Bad } else { Args::Fine },
            Next::Same,
        );
    }

    /// `fmi2GetDirectionalDerivative`: unknowns drawn mostly from the
    /// outputs, knowns from the inputs, directions finite or not, and now
    /// and then a NULL array. Fine only with outputs, inputs, finite
    /// directions and no NULL array of a non-zero length.
    fn directional_derivative(&mut self) {
        let outputs = self.vars.outputs.clone();
        let inputs = self.vars.inputs.clone();
        let unknowns = self.vrs(&outputs);
        let knowns = self.vrs(&inputs);
        let dv: Vec<f64> = knowns
            .iter()
            .map(|_| {
                self.rng
                    .pick(&[1.0, -0.5, 1e-3, 0.0, 1e6, f64::NAN, f64::INFINITY])
            })
            .collect();
        let mut out = vec![0.0; unknowns.len()];
        let null_out = self.rng.chance(0.05) && !unknowns.is_empty();
        let bad = null_out
            || unknowns.iter().any(|v| !outputs.contains(v))
            || knowns.iter().any(|v| !inputs.contains(v))
            || dv.iter().any(|x| !x.is_finite());
        let out_ptr = if null_out {
            null_mut()
        } else {
            out.as_mut_ptr()
        };
        let s = unsafe {
            (self.api.GetDirectionalDerivative)(
                self.c,
                unknowns.as_ptr(),
                unknowns.len(),
                knowns.as_ptr(),
                knowns.len(),
                dv.as_ptr(),
                out_ptr,
            )
        };
        if s == fmi2OK && out.iter().any(|x| !x.is_finite()) {
            self.fail("fmi2GetDirectionalDerivative returned OK with a non-finite derivative");
        }
        let what = format!(
            "fmi2GetDirectionalDerivative({unknowns:?}, {knowns:?}, {dv:?}, null out {null_out})"
        );
        let args = if bad { Args::Bad } else { Args::Fine };
        self.check(Func::GetDirectionalDerivative, what, s, args, Next::Same);
    }

    /// `fmi2SetRealInputDerivatives` and `fmi2GetRealOutputDerivatives`:
    /// references drawn mostly from the inputs (resp. outputs), orders
    /// mostly 1, values finite or not, now and then a NULL array. Fine only
    /// with inputs (outputs), order 1, finite values and no NULL array of a
    /// non-zero length (the fuzzed models have no prescribed gimbal, whose
    /// rate cannot ramp).
    fn derivatives(&mut self) {
        if self.rng.chance(0.4) {
            return self.directional_derivative();
        }
        let set = self.rng.chance(0.5);
        let pool = if set {
            self.vars.inputs.clone()
        } else {
            self.vars.outputs.clone()
        };
        let vrs = self.vrs(&pool);
        let n = vrs.len();
        let order: Vec<i32> = (0..n).map(|_| self.rng.pick(&[1, 1, 1, 1, 0, 2])).collect();
        let vals: Vec<f64> = (0..n)
            .map(|_| self.rng.pick(&[0.1, -2.0, 0.0, 1e3, f64::NAN]))
            .collect();
        let mut out = vec![0.0; n];
        let null_array = n > 0 && self.rng.chance(0.05);
        let bad = null_array
            || vrs.iter().any(|v| !pool.contains(v))
            || order.iter().any(|&o| o != 1)
            || (set && vals.iter().any(|x| !x.is_finite()));
        let api = &self.api;
        let (f, s) = unsafe {
            if set {
                let p = if null_array { null() } else { vals.as_ptr() };
                let st = (api.SetRealInputDerivatives)(self.c, vrs.as_ptr(), n, order.as_ptr(), p);
                (Func::SetRealInputDerivatives, st)
            } else {
                let p = if null_array {
                    null_mut()
                } else {
                    out.as_mut_ptr()
                };
                let st = (api.GetRealOutputDerivatives)(self.c, vrs.as_ptr(), n, order.as_ptr(), p);
                (Func::GetRealOutputDerivatives, st)
            }
        };
        if s == fmi2OK && out.iter().any(|x| !x.is_finite()) {
            self.fail("fmi2GetRealOutputDerivatives returned OK with a non-finite value");
        }
        let what = format!(
            "{}({vrs:?}, {order:?}, {vals:?}, null {null_array})",
            f.name()
        );
        let args = if bad { Args::Bad } else { Args::Fine };
        self.check(f, what, s, args, Next::Same);
    }

    fn debug_logging(&mut self) {
        let on = self.rng.chance(0.5);
        let names = [
            c("logAll"),
            c("logStatusError"),
            c("logStatusWarning"),
            c("noSuchCategory"),
        ];
        let k = self.rng.below(6);
        let (list, bad): (Vec<*const c_char>, bool) = match k {
            0 => (Vec::new(), false),
            1 => (vec![names[0].as_ptr()], false),
            2 => (vec![names[1].as_ptr(), names[2].as_ptr()], false),
            3 => (vec![names[3].as_ptr()], true),
            4 => (vec![null()], true),
            _ => (vec![names[0].as_ptr(), null()], true),
        };
        let null_list = !list.is_empty() && self.rng.chance(0.1);
        let p = if null_list { null() } else { list.as_ptr() };
        let s = unsafe { (self.api.SetDebugLogging)(self.c, on as i32, list.len(), p) };
        let what = format!("fmi2SetDebugLogging({on}, list {k}, null {null_list})");
        self.check(
            Func::SetDebugLogging,
            what,
            s,
            if bad || null_list {
                Args::Bad
            } else {
                Args::Fine
            },
            Next::Same,
        );
    }
}

fn c(s: &str) -> CString {
    CString::new(s).unwrap()
}
