//! # gyroflex-fmu
//!
//! The FMI 2.0 co-simulation interface of the gyroflex engine, as a shared
//! library (`libgyroflex_fmu.so`, renamed `<modelIdentifier>.so` by
//! `gyroflex build`). Every entry point is a thin `extern "C"` wrapper that
//! checks its pointers, then calls a safe method of [`instance::Instance`]
//! inside `catch_unwind`: a panic is logged, returns `fmi2Fatal` and poisons
//! that instance only (its state becomes `fatal`).
//!
//! # Safety
//!
//! The functions are called by an FMI importer under the FMI 2.0 rules:
//! a non-NULL `fmi2Component` was returned by `fmi2Instantiate` and not
//! freed; arrays have the lengths passed with them; an `fmi2FMUstate` came
//! from this FMU. NULL components and NULL arrays are detected and reported
//! with `fmi2Error`.
#![allow(non_snake_case, non_upper_case_globals, clippy::missing_safety_doc)]

pub mod fmi2;
pub mod instance;
pub mod machine;
pub mod uri;

use fmi2::*;
use instance::{Fault, Instance, Logger, Res, Saved};
use machine::{Func, State};
use std::ffi::CStr;
use std::os::raw::c_char;
use std::panic::{catch_unwind, AssertUnwindSafe};

fn panic_message(p: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = p.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = p.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown panic".into()
    }
}

/// Runs `f` on the instance behind `c`, catching panics.
unsafe fn with(c: fmi2Component, func: Func, f: impl FnOnce(&mut Instance) -> Res) -> fmi2Status {
    if c.is_null() {
        // No instance, so no logger to report to.
        return fmi2Error;
    }
    let inst = c as *mut Instance;
    let r = catch_unwind(AssertUnwindSafe(|| {
        let i = &mut *inst;
        let r = f(i);
        i.finish(r)
    }));
    match r {
        Ok(s) => s,
        Err(p) => {
            let i = &mut *inst;
            i.state = State::Fatal;
            let msg = format!(
                "{}: internal error (panic: {}); this instance is unusable, free it",
                func.name(),
                panic_message(p.as_ref())
            );
            let _ = catch_unwind(AssertUnwindSafe(|| i.log(fmi2Fatal, &msg)));
            fmi2Fatal
        }
    }
}

/// A slice from a C array, or a fault for NULL with `n > 0`.
unsafe fn slice<'a, T>(p: *const T, n: usize, what: &str) -> Res<&'a [T]> {
    if n == 0 {
        Ok(&[])
    } else if p.is_null() {
        Err(Fault::error(format!(
            "{what} is NULL but its length is {n}"
        )))
    } else {
        Ok(std::slice::from_raw_parts(p, n))
    }
}

unsafe fn slice_mut<'a, T>(p: *mut T, n: usize, what: &str) -> Res<&'a mut [T]> {
    if n == 0 {
        Ok(&mut [])
    } else if p.is_null() {
        Err(Fault::error(format!(
            "{what} is NULL but its length is {n}"
        )))
    } else {
        Ok(std::slice::from_raw_parts_mut(p, n))
    }
}

unsafe fn out_ptr<'a, T>(p: *mut T, what: &str) -> Res<&'a mut T> {
    p.as_mut()
        .ok_or_else(|| Fault::error(format!("{what} is NULL")))
}

unsafe fn c_str<'a>(p: fmi2String) -> Option<&'a str> {
    if p.is_null() {
        None
    } else {
        CStr::from_ptr(p).to_str().ok()
    }
}

// ---- Common functions -------------------------------------------------

#[no_mangle]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    TYPES_PLATFORM.as_ptr()
}

#[no_mangle]
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    VERSION.as_ptr()
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetDebugLogging(
    c: fmi2Component,
    loggingOn: fmi2Boolean,
    nCategories: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    with(c, Func::SetDebugLogging, |i| {
        let cats = slice(categories, nCategories, "categories")?;
        let mut names = Vec::with_capacity(cats.len());
        for &p in cats {
            names.push(c_str(p).ok_or_else(|| {
                Fault::error("fmi2SetDebugLogging: a category is NULL or not UTF-8")
            })?);
        }
        i.set_debug_logging(loggingOn != fmi2False, &names)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Instantiate(
    instanceName: fmi2String,
    fmuType: fmi2Type,
    fmuGUID: fmi2String,
    fmuResourceLocation: fmi2String,
    functions: *const fmi2CallbackFunctions,
    _visible: fmi2Boolean,
    loggingOn: fmi2Boolean,
) -> fmi2Component {
    let Some(cb) = functions.as_ref() else {
        return std::ptr::null_mut();
    };
    let logger = Logger {
        logger: cb.logger,
        env: cb.componentEnvironment,
    };
    let r = catch_unwind(AssertUnwindSafe(|| {
        let name = c_str(instanceName).unwrap_or("");
        let cname = std::ffi::CString::new(name).unwrap_or_default();
        let fail = |msg: String| {
            logger.log(&cname, fmi2Error, c"logStatusError", &msg);
            std::ptr::null_mut()
        };
        if instanceName.is_null() {
            return fail("fmi2Instantiate: instanceName is NULL".into());
        }
        if fmuType != fmi2CoSimulation {
            return fail(format!(
                "fmi2Instantiate: this FMU supports co-simulation only (fmuType = fmi2CoSimulation = 1), found fmuType = {fmuType}"
            ));
        }
        let Some(guid) = c_str(fmuGUID) else {
            return fail("fmi2Instantiate: fmuGUID is NULL or not UTF-8".into());
        };
        let Some(loc) = c_str(fmuResourceLocation) else {
            return fail("fmi2Instantiate: fmuResourceLocation is NULL or not UTF-8".into());
        };
        match Instance::new(name, guid, loc, logger, loggingOn != fmi2False) {
            Ok(inst) => {
                if inst.log_all() {
                    inst.log(fmi2OK, &format!("instantiated from {loc}"));
                }
                Box::into_raw(Box::new(inst)) as fmi2Component
            }
            Err(e) => fail(format!("fmi2Instantiate: {e}")),
        }
    }));
    r.unwrap_or_else(|p| {
        logger.log(
            c"",
            fmi2Fatal,
            c"logStatusError",
            &format!(
                "fmi2Instantiate: internal error (panic: {})",
                panic_message(p.as_ref())
            ),
        );
        std::ptr::null_mut()
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2FreeInstance(c: fmi2Component) {
    if c.is_null() {
        return;
    }
    let b = Box::from_raw(c as *mut Instance);
    let _ = catch_unwind(AssertUnwindSafe(move || drop(b)));
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetupExperiment(
    c: fmi2Component,
    toleranceDefined: fmi2Boolean,
    tolerance: fmi2Real,
    startTime: fmi2Real,
    stopTimeDefined: fmi2Boolean,
    stopTime: fmi2Real,
) -> fmi2Status {
    with(c, Func::SetupExperiment, |i| {
        i.setup_experiment(
            startTime,
            (stopTimeDefined != fmi2False).then_some(stopTime),
            (toleranceDefined != fmi2False).then_some(tolerance),
        )
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2EnterInitializationMode(c: fmi2Component) -> fmi2Status {
    with(c, Func::EnterInitializationMode, |i| {
        i.enter_initialization_mode()
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2ExitInitializationMode(c: fmi2Component) -> fmi2Status {
    with(c, Func::ExitInitializationMode, |i| {
        i.exit_initialization_mode()
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Terminate(c: fmi2Component) -> fmi2Status {
    with(c, Func::Terminate, |i| i.terminate())
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Reset(c: fmi2Component) -> fmi2Status {
    with(c, Func::Reset, |i| i.reset())
}

// ---- Getting and setting variables ------------------------------------

#[no_mangle]
pub unsafe extern "C" fn fmi2GetReal(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Real,
) -> fmi2Status {
    with(c, Func::Get, |i| {
        let vrs = slice(vr, nvr, "fmi2GetReal: vr")?;
        let out = slice_mut(value, nvr, "fmi2GetReal: value")?;
        i.get_real(vrs, out)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetInteger(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Integer,
) -> fmi2Status {
    with(c, Func::Get, |i| {
        let vrs = slice(vr, nvr, "fmi2GetInteger: vr")?;
        slice_mut(value, nvr, "fmi2GetInteger: value")?;
        i.no_variables_of_type("Integer", vrs, false)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetBoolean(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    with(c, Func::Get, |i| {
        let vrs = slice(vr, nvr, "fmi2GetBoolean: vr")?;
        slice_mut(value, nvr, "fmi2GetBoolean: value")?;
        i.no_variables_of_type("Boolean", vrs, false)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetString(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2String,
) -> fmi2Status {
    with(c, Func::Get, |i| {
        let vrs = slice(vr, nvr, "fmi2GetString: vr")?;
        let out = slice_mut(value, nvr, "fmi2GetString: value")?;
        i.get_string(vrs, out)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetReal(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Real,
) -> fmi2Status {
    with(c, Func::Set, |i| {
        let vrs = slice(vr, nvr, "fmi2SetReal: vr")?;
        let vals = slice(value, nvr, "fmi2SetReal: value")?;
        i.set_real(vrs, vals)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetInteger(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Integer,
) -> fmi2Status {
    with(c, Func::Set, |i| {
        let vrs = slice(vr, nvr, "fmi2SetInteger: vr")?;
        slice(value, nvr, "fmi2SetInteger: value")?;
        i.no_variables_of_type("Integer", vrs, true)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetBoolean(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Boolean,
) -> fmi2Status {
    with(c, Func::Set, |i| {
        let vrs = slice(vr, nvr, "fmi2SetBoolean: vr")?;
        slice(value, nvr, "fmi2SetBoolean: value")?;
        i.no_variables_of_type("Boolean", vrs, true)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetString(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2String,
) -> fmi2Status {
    with(c, Func::Set, |i| {
        let vrs = slice(vr, nvr, "fmi2SetString: vr")?;
        slice(value, nvr, "fmi2SetString: value")?;
        i.set_string(vrs)
    })
}

// ---- FMU state ----------------------------------------------------------

#[no_mangle]
pub unsafe extern "C" fn fmi2GetFMUstate(
    c: fmi2Component,
    FMUstate: *mut fmi2FMUstate,
) -> fmi2Status {
    with(c, Func::GetFMUstate, |i| {
        let slot = out_ptr(FMUstate, "fmi2GetFMUstate: FMUstate")?;
        let saved = i.save()?;
        if slot.is_null() {
            *slot = Box::into_raw(Box::new(saved)) as fmi2FMUstate;
        } else {
            // Overwrite the state the importer passed back.
            *(*slot as *mut Saved) = saved;
        }
        Ok(())
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetFMUstate(c: fmi2Component, FMUstate: fmi2FMUstate) -> fmi2Status {
    with(c, Func::SetFMUstate, |i| {
        let s = (FMUstate as *const Saved)
            .as_ref()
            .ok_or_else(|| Fault::error("fmi2SetFMUstate: FMUstate is NULL"))?;
        i.restore(s)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2FreeFMUstate(
    c: fmi2Component,
    FMUstate: *mut fmi2FMUstate,
) -> fmi2Status {
    with(c, Func::FreeFMUstate, |i| {
        i.check(Func::FreeFMUstate)?;
        let slot = out_ptr(FMUstate, "fmi2FreeFMUstate: FMUstate")?;
        if !slot.is_null() {
            drop(Box::from_raw(*slot as *mut Saved));
            *slot = std::ptr::null_mut();
        }
        Ok(())
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
    c: fmi2Component,
    FMUstate: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    with(c, Func::SerializedFMUstateSize, |i| {
        i.check(Func::SerializedFMUstateSize)?;
        let s = (FMUstate as *const Saved)
            .as_ref()
            .ok_or_else(|| Fault::error("fmi2SerializedFMUstateSize: FMUstate is NULL"))?;
        *out_ptr(size, "fmi2SerializedFMUstateSize: size")? = s.to_bytes().len();
        Ok(())
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SerializeFMUstate(
    c: fmi2Component,
    FMUstate: fmi2FMUstate,
    serializedState: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    with(c, Func::SerializeFMUstate, |i| {
        i.check(Func::SerializeFMUstate)?;
        let s = (FMUstate as *const Saved)
            .as_ref()
            .ok_or_else(|| Fault::error("fmi2SerializeFMUstate: FMUstate is NULL"))?;
        let bytes = s.to_bytes();
        if size != bytes.len() {
            return Err(Fault::error(format!(
                "fmi2SerializeFMUstate: expected size = {} (fmi2SerializedFMUstateSize), found {size}",
                bytes.len()
            )));
        }
        let out = slice_mut(serializedState as *mut u8, size, "serializedState")?;
        out.copy_from_slice(&bytes);
        Ok(())
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
    c: fmi2Component,
    serializedState: *const fmi2Byte,
    size: usize,
    FMUstate: *mut fmi2FMUstate,
) -> fmi2Status {
    with(c, Func::DeSerializeFMUstate, |i| {
        let bytes = slice(serializedState as *const u8, size, "serializedState")?;
        let slot = out_ptr(FMUstate, "fmi2DeSerializeFMUstate: FMUstate")?;
        let saved = i.deserialize(bytes)?;
        if slot.is_null() {
            *slot = Box::into_raw(Box::new(saved)) as fmi2FMUstate;
        } else {
            *(*slot as *mut Saved) = saved;
        }
        Ok(())
    })
}

// ---- Optional capabilities not offered --------------------------------

#[no_mangle]
pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
    c: fmi2Component,
    _vUnknown_ref: *const fmi2ValueReference,
    _nUnknown: usize,
    _vKnown_ref: *const fmi2ValueReference,
    _nKnown: usize,
    _dvKnown: *const fmi2Real,
    _dvUnknown: *mut fmi2Real,
) -> fmi2Status {
    with(c, Func::GetDirectionalDerivative, |i| {
        i.unsupported(
            Func::GetDirectionalDerivative,
            "not provided (providesDirectionalDerivative=\"false\")",
        )
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    _nvr: usize,
    _order: *const fmi2Integer,
    _value: *const fmi2Real,
) -> fmi2Status {
    with(c, Func::SetRealInputDerivatives, |i| {
        i.unsupported(
            Func::SetRealInputDerivatives,
            "inputs are held constant over a step (canInterpolateInputs=\"false\")",
        )
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    _nvr: usize,
    _order: *const fmi2Integer,
    _value: *mut fmi2Real,
) -> fmi2Status {
    with(c, Func::GetRealOutputDerivatives, |i| {
        i.unsupported(
            Func::GetRealOutputDerivatives,
            "output derivatives are not provided (maxOutputDerivativeOrder=\"0\")",
        )
    })
}

// ---- Co-simulation ------------------------------------------------------

#[no_mangle]
pub unsafe extern "C" fn fmi2DoStep(
    c: fmi2Component,
    currentCommunicationPoint: fmi2Real,
    communicationStepSize: fmi2Real,
    _noSetFMUStatePriorToCurrentPoint: fmi2Boolean,
) -> fmi2Status {
    with(c, Func::DoStep, |i| {
        i.do_step(currentCommunicationPoint, communicationStepSize)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2CancelStep(c: fmi2Component) -> fmi2Status {
    with(c, Func::CancelStep, |i| {
        i.check(Func::CancelStep)?;
        Ok(())
    })
}

fn status_unavailable(kind: fmi2StatusKind, what: &str) -> Res {
    let k = match kind {
        fmi2DoStepStatus => "fmi2DoStepStatus",
        fmi2PendingStatus => "fmi2PendingStatus",
        fmi2LastSuccessfulTime => "fmi2LastSuccessfulTime",
        fmi2Terminated => "fmi2Terminated",
        _ => "an unknown status kind",
    };
    Err(Fault::discard(format!(
        "{what}: {k} ({kind}) is not available from this FMU (fmi2DoStep never returns fmi2Pending)"
    )))
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Status,
) -> fmi2Status {
    with(c, Func::GetStatus, |i| {
        i.check(Func::GetStatus)?;
        out_ptr(value, "fmi2GetStatus: value")?;
        status_unavailable(s, "fmi2GetStatus")
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Real,
) -> fmi2Status {
    with(c, Func::GetStatus, |i| {
        let out = out_ptr(value, "fmi2GetRealStatus: value")?;
        if s == fmi2LastSuccessfulTime {
            *out = i.last_successful_time()?;
            Ok(())
        } else {
            i.check(Func::GetStatus)?;
            status_unavailable(s, "fmi2GetRealStatus")
        }
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetIntegerStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Integer,
) -> fmi2Status {
    with(c, Func::GetStatus, |i| {
        i.check(Func::GetStatus)?;
        out_ptr(value, "fmi2GetIntegerStatus: value")?;
        status_unavailable(s, "fmi2GetIntegerStatus")
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetBooleanStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    with(c, Func::GetStatus, |i| {
        i.check(Func::GetStatus)?;
        let out = out_ptr(value, "fmi2GetBooleanStatus: value")?;
        if s == fmi2Terminated {
            // The slave never asks to end the simulation.
            *out = fmi2False;
            Ok(())
        } else {
            status_unavailable(s, "fmi2GetBooleanStatus")
        }
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetStringStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2String,
) -> fmi2Status {
    with(c, Func::GetStatus, |i| {
        i.check(Func::GetStatus)?;
        out_ptr(value, "fmi2GetStringStatus: value")?;
        status_unavailable(s, "fmi2GetStringStatus")
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Mutex;

    static LOG: Mutex<Vec<(fmi2Status, String)>> = Mutex::new(Vec::new());

    /// A logger that records status and message. On x86_64 SysV a variadic
    /// call passes the first variadic pointer in the next integer register,
    /// so a six-argument function receives the `"%s"` argument as `msg` (as
    /// in `fmu/tests/common`).
    unsafe extern "C" fn record(
        _env: fmi2ComponentEnvironment,
        _name: fmi2String,
        status: fmi2Status,
        _category: fmi2String,
        _format: fmi2String,
        msg: *const c_char,
    ) {
        LOG.lock()
            .unwrap()
            .push((status, CStr::from_ptr(msg).to_string_lossy().into_owned()));
    }

    /// A panic inside an entry point is caught: the call returns
    /// `fmi2Fatal`, the logger gets the panic's message, the instance's
    /// state becomes fatal and every later call but fmi2FreeInstance is an
    /// error instead of undefined behaviour.
    #[test]
    fn a_panic_becomes_fmi2fatal_with_a_log_line_and_poisons_the_instance() {
        let model = gyroflex::examples::builtin().unwrap();
        type Six = unsafe extern "C" fn(
            fmi2ComponentEnvironment,
            fmi2String,
            fmi2Status,
            fmi2String,
            fmi2String,
            *const c_char,
        );
        let logger = Logger {
            // SAFETY: see `record`.
            logger: Some(unsafe {
                std::mem::transmute::<
                    Six,
                    unsafe extern "C" fn(
                        fmi2ComponentEnvironment,
                        fmi2String,
                        fmi2Status,
                        fmi2String,
                        fmi2String,
                        ...
                    ),
                >(record)
            }),
            env: std::ptr::null_mut(),
        };
        let inst = Box::new(Instance::from_model(
            "panicky",
            "guid".into(),
            model,
            logger,
            true,
        ));
        let c = Box::into_raw(inst) as fmi2Component;
        unsafe {
            let prev = std::panic::take_hook();
            std::panic::set_hook(Box::new(|_| {}));
            let s = with(c, Func::DoStep, |_| panic!("injected failure"));
            std::panic::set_hook(prev);
            assert_eq!(s, fmi2Fatal);
            let log = LOG.lock().unwrap().clone();
            assert!(
                log.iter().any(|(st, m)| *st == fmi2Fatal
                    && m.contains("injected failure")
                    && m.contains("fmi2DoStep")),
                "{log:?}"
            );
            assert_eq!((*(c as *mut Instance)).state, State::Fatal);
            let s = with(c, Func::Terminate, |i| i.terminate());
            assert_ne!(s, fmi2OK);
            drop(Box::from_raw(c as *mut Instance));
        }
    }
}
