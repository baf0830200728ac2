//! # gyroflex-fmu
//!
//! The FMI 2.0 co-simulation interface of the gyroflex engine, as a shared
//! library (`libgyroflex_fmu.so`, renamed `<modelIdentifier>.so` by
//! `gyroflex build`). Every entry point is a thin `extern "C"` wrapper that
//! turns its pointers into references, then calls a safe method of
//! [`instance::Instance`] through [`with`]: `with` checks the function
//! against the state table ([`machine::TABLE`]), then runs the method
//! inside `catch_unwind`. A panic is logged, returns `fmi2Fatal` and poisons
//! that instance only (its state becomes `fatal`).
//!
//! # Safety
//!
//! The entry points rely on what the FMI 2.0 standard requires of the
//! importer; each `unsafe` block names the clause it depends on:
//!
//! * **(C)** a non-NULL `fmi2Component` was returned by `fmi2Instantiate`
//!   and not yet passed to `fmi2FreeInstance`, and one instance is not
//!   called from two threads at once (sections 2.1.5 and 2.1.2: the
//!   component is the FMU's, the environment only passes it back);
//! * **(A)** a non-NULL array argument points to as many elements as its
//!   length argument says (`vr`/`value` with `nvr`, `categories` with
//!   `nCategories`, `serializedState` with `size`), valid for the call and
//!   not aliasing the instance (sections 2.1.5, 2.1.7, 2.1.8);
//! * **(P)** a non-NULL output pointer (`value` of `fmi2Get*Status`,
//!   `size`, `FMUstate` of `fmi2GetFMUstate`/`fmi2DeSerializeFMUstate`/
//!   `fmi2FreeFMUstate`) points to one writable element (2.1.8, 4.2.3);
//! * **(S)** a non-NULL `fmi2FMUstate` — passed in, or in `*FMUstate` on
//!   entry — was returned by this FMU's `fmi2GetFMUstate` or
//!   `fmi2DeSerializeFMUstate` and not yet freed (2.1.8);
//! * **(T)** a non-NULL `fmi2String` argument is NUL-terminated and valid
//!   for the call (2.1.2), and `functions` of `fmi2Instantiate` points to an
//!   `fmi2CallbackFunctions` (2.1.5).
//!
//! NULL components, arrays and pointers are detected and reported with
//! `fmi2Error`.
#![deny(unsafe_op_in_unsafe_fn)]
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
use std::ptr::NonNull;

fn panic_message(p: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = p.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = p.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown panic".into()
    }
}

/// A non-NULL `fmi2Component` the importer passed in, known to be a live
/// [`Instance`] for the duration of one call.
struct Component(NonNull<Instance>);

impl Component {
    /// `None` for NULL.
    ///
    /// # Safety
    ///
    /// `c` is NULL or satisfies (C) (see the crate documentation), and no
    /// other reference to the instance exists while the `Component` lives.
    unsafe fn new(c: fmi2Component) -> Option<Component> {
        NonNull::new(c as *mut Instance).map(Component)
    }

    fn get(&mut self) -> &mut Instance {
        // SAFETY: `Component::new`'s contract: the pointer is a live
        // instance, boxed by fmi2Instantiate, and nothing else refers to it
        // during this call; the borrow is tied to `self`.
        unsafe { self.0.as_mut() }
    }
}

/// The one entry wrapper: logs the call (`call`, the function's name and
/// arguments in short) when the category `logAll` is on, checks `func`
/// against the state table in the instance's state (an out-of-order call
/// returns `fmi2Error`, logs "`<function>` is not allowed in state
/// `<state>`" and moves the instance to `error`), then runs `f`, catching
/// panics. `call` is formatted only when it is logged (no allocation
/// otherwise).
fn with(
    c: Option<Component>,
    func: Func,
    call: std::fmt::Arguments<'_>,
    f: impl FnOnce(&mut Instance) -> Res,
) -> fmi2Status {
    let Some(mut c) = c else {
        // No instance, so no logger to report to.
        return fmi2Error;
    };
    let r = catch_unwind(AssertUnwindSafe(|| {
        let i = c.get();
        if i.log_all() {
            i.log(fmi2OK, &call.to_string());
        }
        let r = func
            .check(i.state)
            .map_err(Fault::error)
            .and_then(|()| f(i));
        i.finish(r)
    }));
    match r {
        Ok(s) => s,
        Err(p) => {
            let i = c.get();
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
///
/// # Safety
///
/// `p` is NULL or points to `n` initialised elements valid and unchanged
/// for `'a` (clause (A)).
unsafe fn slice<'a, T>(p: *const T, n: usize, what: &str) -> Res<&'a [T]> {
    if n == 0 {
        Ok(&[])
    } else if p.is_null() {
        Err(Fault::error(format!(
            "{what} is NULL but its length is {n}"
        )))
    } else {
        // SAFETY: `p` is non-NULL and points to `n` elements (the caller's
        // contract); FMI arrays of `fmi2ValueReference`, `fmi2Real`, … are
        // aligned for their C type.
        Ok(unsafe { std::slice::from_raw_parts(p, n) })
    }
}

/// A mutable slice from a C array, or a fault for NULL with `n > 0`.
///
/// # Safety
///
/// `p` is NULL or points to `n` writable elements valid for `'a` and not
/// aliased by anything else used during `'a` (clause (A)).
unsafe fn slice_mut<'a, T>(p: *mut T, n: usize, what: &str) -> Res<&'a mut [T]> {
    if n == 0 {
        Ok(&mut [])
    } else if p.is_null() {
        Err(Fault::error(format!(
            "{what} is NULL but its length is {n}"
        )))
    } else {
        // SAFETY: `p` is non-NULL and points to `n` writable, unaliased
        // elements (the caller's contract).
        Ok(unsafe { std::slice::from_raw_parts_mut(p, n) })
    }
}

/// The element an output pointer points to, or a fault for NULL.
///
/// # Safety
///
/// `p` is NULL or points to one writable `T`, valid and unaliased for `'a`
/// (clause (P)).
unsafe fn out_ptr<'a, T>(p: *mut T, what: &str) -> Res<&'a mut T> {
    // SAFETY: NULL gives `None`; otherwise the caller's contract.
    unsafe { p.as_mut() }.ok_or_else(|| Fault::error(format!("{what} is NULL")))
}

/// The FMU state behind an `fmi2FMUstate`, or a fault for NULL.
///
/// # Safety
///
/// `s` is NULL or satisfies (S), and is not freed during `'a`.
unsafe fn saved<'a>(s: fmi2FMUstate, what: &str) -> Res<&'a Saved> {
    // SAFETY: NULL gives `None`; otherwise (S): `s` came from
    // `Box::<Saved>::into_raw` in `put_saved` and was not freed.
    unsafe { (s as *const Saved).as_ref() }.ok_or_else(|| Fault::error(format!("{what} is NULL")))
}

/// Stores `state` where the importer's `fmi2FMUstate` variable points:
/// a new box when it is NULL, else over the state it holds (the standard
/// lets the FMU reuse it).
///
/// # Safety
///
/// `*slot` is NULL or satisfies (S).
unsafe fn put_saved(slot: &mut fmi2FMUstate, state: Saved) {
    if slot.is_null() {
        *slot = Box::into_raw(Box::new(state)) as fmi2FMUstate;
    } else {
        // SAFETY: (S): a live `Saved` boxed by this FMU, not borrowed
        // elsewhere during the call; the old value is dropped in place.
        unsafe { *(*slot as *mut Saved) = state };
    }
}

/// The text of a C string: `None` for NULL or text that is not UTF-8.
///
/// # Safety
///
/// `p` is NULL or a NUL-terminated string valid and unchanged for `'a`
/// (clause (T)).
unsafe fn c_str<'a>(p: fmi2String) -> Option<&'a str> {
    if p.is_null() {
        None
    } else {
        // SAFETY: non-NULL, NUL-terminated and valid for `'a` (the
        // caller's contract).
        unsafe { CStr::from_ptr(p) }.to_str().ok()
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
    // SAFETY: (C) for `c`.
    let c = unsafe { Component::new(c) };
    with(
        c,
        Func::SetDebugLogging,
        format_args!("fmi2SetDebugLogging(loggingOn = {loggingOn}, nCategories = {nCategories})"),
        |i| {
            // SAFETY: (A): `categories` has `nCategories` strings.
            let cats = unsafe { slice(categories, nCategories, "categories") }?;
            let mut names = Vec::with_capacity(cats.len());
            for &p in cats {
                // SAFETY: (T): each category is a C string valid for the call.
                let name = unsafe { c_str(p) };
                names.push(name.ok_or_else(|| {
                    Fault::error("fmi2SetDebugLogging: a category is NULL or not UTF-8")
                })?);
            }
            i.set_debug_logging(loggingOn != fmi2False, &names)
        },
    )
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
    // SAFETY: (T): `functions` is NULL or points to the importer's
    // callbacks, valid for the call (the FMU copies what it keeps).
    let Some(cb) = (unsafe { functions.as_ref() }) else {
        return std::ptr::null_mut();
    };
    let logger = Logger {
        logger: cb.logger,
        env: cb.componentEnvironment,
    };
    // SAFETY: (T) for the three string arguments.
    let (name, guid, loc) = unsafe {
        (
            c_str(instanceName),
            c_str(fmuGUID),
            c_str(fmuResourceLocation),
        )
    };
    let r = catch_unwind(AssertUnwindSafe(|| {
        let cname = std::ffi::CString::new(name.unwrap_or("")).unwrap_or_default();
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
        let Some(guid) = guid else {
            return fail("fmi2Instantiate: fmuGUID is NULL or not UTF-8".into());
        };
        let Some(loc) = loc else {
            return fail("fmi2Instantiate: fmuResourceLocation is NULL or not UTF-8".into());
        };
        let name = name.unwrap_or("");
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
    // SAFETY: (C): `c` is the box fmi2Instantiate leaked and is not used
    // again by the importer after this call.
    let b = unsafe { Box::from_raw(c as *mut Instance) };
    let _ = catch_unwind(AssertUnwindSafe(move || {
        if b.log_all() {
            b.log(fmi2OK, "fmi2FreeInstance()");
        }
        drop(b)
    }));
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
    // SAFETY: (C) for `c`.
    let c = unsafe { Component::new(c) };
    with(c, Func::SetupExperiment, format_args!("fmi2SetupExperiment(toleranceDefined = {toleranceDefined}, tolerance = {tolerance}, startTime = {startTime}, stopTimeDefined = {stopTimeDefined}, stopTime = {stopTime})"), |i| {
        i.setup_experiment(
            startTime,
            (stopTimeDefined != fmi2False).then_some(stopTime),
            (toleranceDefined != fmi2False).then_some(tolerance),
        )
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2EnterInitializationMode(c: fmi2Component) -> fmi2Status {
    // SAFETY: (C) for `c`.
    let c = unsafe { Component::new(c) };
    with(
        c,
        Func::EnterInitializationMode,
        format_args!("fmi2EnterInitializationMode()"),
        |i| i.enter_initialization_mode(),
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi2ExitInitializationMode(c: fmi2Component) -> fmi2Status {
    // SAFETY: (C) for `c`.
    let c = unsafe { Component::new(c) };
    with(
        c,
        Func::ExitInitializationMode,
        format_args!("fmi2ExitInitializationMode()"),
        |i| i.exit_initialization_mode(),
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Terminate(c: fmi2Component) -> fmi2Status {
    // SAFETY: (C) for `c`.
    let c = unsafe { Component::new(c) };
    with(c, Func::Terminate, format_args!("fmi2Terminate()"), |i| {
        i.terminate()
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Reset(c: fmi2Component) -> fmi2Status {
    // SAFETY: (C) for `c`.
    let c = unsafe { Component::new(c) };
    with(c, Func::Reset, format_args!("fmi2Reset()"), |i| i.reset())
}

// ---- Getting and setting variables ------------------------------------

#[no_mangle]
pub unsafe extern "C" fn fmi2GetReal(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Real,
) -> fmi2Status {
    // SAFETY: (C) for `c`.
    let c = unsafe { Component::new(c) };
    with(
        c,
        Func::Get,
        format_args!("fmi2GetReal(nvr = {nvr})"),
        |i| {
            // SAFETY: (A): `vr` and `value` have `nvr` elements each.
            let vrs = unsafe { slice(vr, nvr, "fmi2GetReal: vr") }?;
            // SAFETY: as above; `value` is the importer's output array.
            let out = unsafe { slice_mut(value, nvr, "fmi2GetReal: value") }?;
            i.get_real(vrs, out)
        },
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetInteger(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Integer,
) -> fmi2Status {
    // SAFETY: (C) for `c`.
    let c = unsafe { Component::new(c) };
    with(
        c,
        Func::Get,
        format_args!("fmi2GetInteger(nvr = {nvr})"),
        |i| {
            // SAFETY: (A): `vr` and `value` have `nvr` elements each.
            let vrs = unsafe { slice(vr, nvr, "fmi2GetInteger: vr") }?;
            // SAFETY: as above; `value` is the importer's output array.
            let out = unsafe { slice_mut(value, nvr, "fmi2GetInteger: value") }?;
            i.get_integer(vrs, out)
        },
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetBoolean(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    // SAFETY: (C) for `c`.
    let c = unsafe { Component::new(c) };
    with(
        c,
        Func::Get,
        format_args!("fmi2GetBoolean(nvr = {nvr})"),
        |i| {
            // SAFETY: (A): `vr` and `value` have `nvr` elements each.
            let vrs = unsafe { slice(vr, nvr, "fmi2GetBoolean: vr") }?;
            // SAFETY: as above (only checked: nothing is written).
            unsafe { slice_mut(value, nvr, "fmi2GetBoolean: value") }?;
            i.no_variables_of_type("Boolean", vrs)
        },
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetString(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2String,
) -> fmi2Status {
    // SAFETY: (C) for `c`.
    let c = unsafe { Component::new(c) };
    with(
        c,
        Func::Get,
        format_args!("fmi2GetString(nvr = {nvr})"),
        |i| {
            // SAFETY: (A): `vr` and `value` have `nvr` elements each.
            let vrs = unsafe { slice(vr, nvr, "fmi2GetString: vr") }?;
            // SAFETY: as above; `value` is the importer's output array.
            let out = unsafe { slice_mut(value, nvr, "fmi2GetString: value") }?;
            i.get_string(vrs, out)
        },
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetReal(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Real,
) -> fmi2Status {
    // SAFETY: (C) for `c`.
    let c = unsafe { Component::new(c) };
    with(
        c,
        Func::Set,
        format_args!("fmi2SetReal(nvr = {nvr})"),
        |i| {
            // SAFETY: (A): `vr` and `value` have `nvr` elements each.
            let vrs = unsafe { slice(vr, nvr, "fmi2SetReal: vr") }?;
            // SAFETY: as above.
            let vals = unsafe { slice(value, nvr, "fmi2SetReal: value") }?;
            i.set_real(vrs, vals)
        },
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetInteger(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Integer,
) -> fmi2Status {
    // SAFETY: (C) for `c`.
    let c = unsafe { Component::new(c) };
    with(
        c,
        Func::Set,
        format_args!("fmi2SetInteger(nvr = {nvr})"),
        |i| {
            // SAFETY: (A): `vr` and `value` have `nvr` elements each.
            let vrs = unsafe { slice(vr, nvr, "fmi2SetInteger: vr") }?;
            // SAFETY: as above.
            let vals = unsafe { slice(value, nvr, "fmi2SetInteger: value") }?;
            i.set_integer(vrs, vals)
        },
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetBoolean(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Boolean,
) -> fmi2Status {
    // SAFETY: (C) for `c`.
    let c = unsafe { Component::new(c) };
    with(
        c,
        Func::Set,
        format_args!("fmi2SetBoolean(nvr = {nvr})"),
        |i| {
            // SAFETY: (A): `vr` and `value` have `nvr` elements each.
            let vrs = unsafe { slice(vr, nvr, "fmi2SetBoolean: vr") }?;
            // SAFETY: as above (only checked: nothing is read).
            unsafe { slice(value, nvr, "fmi2SetBoolean: value") }?;
            i.no_variables_of_type("Boolean", vrs)
        },
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetString(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2String,
) -> fmi2Status {
    // SAFETY: (C) for `c`.
    let c = unsafe { Component::new(c) };
    with(
        c,
        Func::Set,
        format_args!("fmi2SetString(nvr = {nvr})"),
        |i| {
            // SAFETY: (A): `vr` and `value` have `nvr` elements each.
            let vrs = unsafe { slice(vr, nvr, "fmi2SetString: vr") }?;
            // SAFETY: as above (only checked: the strings are not read).
            unsafe { slice(value, nvr, "fmi2SetString: value") }?;
            i.set_string(vrs)
        },
    )
}

// ---- FMU state ----------------------------------------------------------

#[no_mangle]
pub unsafe extern "C" fn fmi2GetFMUstate(
    c: fmi2Component,
    FMUstate: *mut fmi2FMUstate,
) -> fmi2Status {
    // SAFETY: (C) for `c`.
    let c = unsafe { Component::new(c) };
    with(
        c,
        Func::GetFMUstate,
        format_args!("fmi2GetFMUstate(FMUstate = {FMUstate:p})"),
        |i| {
            // SAFETY: (P): `FMUstate` points to the importer's variable.
            let slot = unsafe { out_ptr(FMUstate, "fmi2GetFMUstate: FMUstate") }?;
            let state = i.save()?;
            // SAFETY: (S) for the state `*slot` holds on entry.
            unsafe { put_saved(slot, state) };
            Ok(())
        },
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetFMUstate(c: fmi2Component, FMUstate: fmi2FMUstate) -> fmi2Status {
    // SAFETY: (C) for `c`.
    let c = unsafe { Component::new(c) };
    with(
        c,
        Func::SetFMUstate,
        format_args!("fmi2SetFMUstate(FMUstate = {FMUstate:p})"),
        |i| {
            // SAFETY: (S) for `FMUstate`.
            let s = unsafe { saved(FMUstate, "fmi2SetFMUstate: FMUstate") }?;
            i.restore(s)
        },
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi2FreeFMUstate(
    c: fmi2Component,
    FMUstate: *mut fmi2FMUstate,
) -> fmi2Status {
    // SAFETY: (C) for `c`.
    let c = unsafe { Component::new(c) };
    with(
        c,
        Func::FreeFMUstate,
        format_args!("fmi2FreeFMUstate(FMUstate = {FMUstate:p})"),
        |_| {
            // SAFETY: (P): `FMUstate` points to the importer's variable.
            let slot = unsafe { out_ptr(FMUstate, "fmi2FreeFMUstate: FMUstate") }?;
            if !slot.is_null() {
                // SAFETY: (S): `*slot` was boxed by `put_saved` and is freed once:
                // the variable is set to NULL after.
                drop(unsafe { Box::from_raw(*slot as *mut Saved) });
                *slot = std::ptr::null_mut();
            }
            Ok(())
        },
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
    c: fmi2Component,
    FMUstate: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    // SAFETY: (C) for `c`.
    let c = unsafe { Component::new(c) };
    with(
        c,
        Func::SerializedFMUstateSize,
        format_args!("fmi2SerializedFMUstateSize(FMUstate = {FMUstate:p})"),
        |_| {
            // SAFETY: (S) for `FMUstate`.
            let s = unsafe { saved(FMUstate, "fmi2SerializedFMUstateSize: FMUstate") }?;
            // SAFETY: (P): `size` points to the importer's variable.
            let out = unsafe { out_ptr(size, "fmi2SerializedFMUstateSize: size") }?;
            *out = s.to_bytes().len();
            Ok(())
        },
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SerializeFMUstate(
    c: fmi2Component,
    FMUstate: fmi2FMUstate,
    serializedState: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    // SAFETY: (C) for `c`.
    let c = unsafe { Component::new(c) };
    with(
        c,
        Func::SerializeFMUstate,
        format_args!("fmi2SerializeFMUstate(FMUstate = {FMUstate:p}, size = {size})"),
        |_| {
            // SAFETY: (S) for `FMUstate`.
            let s = unsafe { saved(FMUstate, "fmi2SerializeFMUstate: FMUstate") }?;
            let bytes = s.to_bytes();
            if size != bytes.len() {
                return Err(Fault::error(format!(
                "fmi2SerializeFMUstate: expected size = {} (fmi2SerializedFMUstateSize), found {size}",
                bytes.len()
            )));
            }
            // SAFETY: (A): `serializedState` has `size` bytes (`fmi2Byte` is
            // `c_char`, the layout of `u8`).
            let out = unsafe { slice_mut(serializedState as *mut u8, size, "serializedState") }?;
            out.copy_from_slice(&bytes);
            Ok(())
        },
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
    c: fmi2Component,
    serializedState: *const fmi2Byte,
    size: usize,
    FMUstate: *mut fmi2FMUstate,
) -> fmi2Status {
    // SAFETY: (C) for `c`.
    let c = unsafe { Component::new(c) };
    with(
        c,
        Func::DeSerializeFMUstate,
        format_args!("fmi2DeSerializeFMUstate(size = {size})"),
        |i| {
            // SAFETY: (A): `serializedState` has `size` bytes (`fmi2Byte` is
            // `c_char`, the layout of `u8`).
            let bytes = unsafe { slice(serializedState as *const u8, size, "serializedState") }?;
            // SAFETY: (P): `FMUstate` points to the importer's variable.
            let slot = unsafe { out_ptr(FMUstate, "fmi2DeSerializeFMUstate: FMUstate") }?;
            let state = i.deserialize(bytes)?;
            // SAFETY: (S) for the state `*slot` holds on entry.
            unsafe { put_saved(slot, state) };
            Ok(())
        },
    )
}

// ---- Optional capabilities: derivatives ---------------------------------

#[no_mangle]
pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
    c: fmi2Component,
    vUnknown_ref: *const fmi2ValueReference,
    nUnknown: usize,
    vKnown_ref: *const fmi2ValueReference,
    nKnown: usize,
    dvKnown: *const fmi2Real,
    dvUnknown: *mut fmi2Real,
) -> fmi2Status {
    // SAFETY: (C) for `c`.
    let c = unsafe { Component::new(c) };
    with(
        c,
        Func::GetDirectionalDerivative,
        format_args!("fmi2GetDirectionalDerivative(nUnknown = {nUnknown}, nKnown = {nKnown})"),
        |i| {
            // SAFETY: (A): `vUnknown_ref` and `dvUnknown` have `nUnknown`
            // elements, `vKnown_ref` and `dvKnown` `nKnown`.
            let unknowns = unsafe {
                slice(
                    vUnknown_ref,
                    nUnknown,
                    "fmi2GetDirectionalDerivative: vUnknown_ref",
                )
            }?;
            // SAFETY: as above.
            let knowns = unsafe {
                slice(
                    vKnown_ref,
                    nKnown,
                    "fmi2GetDirectionalDerivative: vKnown_ref",
                )
            }?;
            // SAFETY: as above.
            let dv_known =
                unsafe { slice(dvKnown, nKnown, "fmi2GetDirectionalDerivative: dvKnown") }?;
            // SAFETY: as above.
            let dv_unknown = unsafe {
                slice_mut(
                    dvUnknown,
                    nUnknown,
                    "fmi2GetDirectionalDerivative: dvUnknown",
                )
            }?;
            i.directional_derivative(unknowns, knowns, dv_known, dv_unknown)
        },
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    order: *const fmi2Integer,
    value: *const fmi2Real,
) -> fmi2Status {
    // SAFETY: (C) for `c`.
    let c = unsafe { Component::new(c) };
    with(
        c,
        Func::SetRealInputDerivatives,
        format_args!("fmi2SetRealInputDerivatives(nvr = {nvr})"),
        |i| {
            // SAFETY: (A): `vr`, `order` and `value` have `nvr` elements each.
            let vrs = unsafe { slice(vr, nvr, "fmi2SetRealInputDerivatives: vr") }?;
            // SAFETY: as above.
            let orders = unsafe { slice(order, nvr, "fmi2SetRealInputDerivatives: order") }?;
            // SAFETY: as above.
            let values = unsafe { slice(value, nvr, "fmi2SetRealInputDerivatives: value") }?;
            i.set_input_derivatives(vrs, orders, values)
        },
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    order: *const fmi2Integer,
    value: *mut fmi2Real,
) -> fmi2Status {
    // SAFETY: (C) for `c`.
    let c = unsafe { Component::new(c) };
    with(
        c,
        Func::GetRealOutputDerivatives,
        format_args!("fmi2GetRealOutputDerivatives(nvr = {nvr})"),
        |i| {
            // SAFETY: (A): `vr`, `order` and `value` have `nvr` elements each.
            let vrs = unsafe { slice(vr, nvr, "fmi2GetRealOutputDerivatives: vr") }?;
            // SAFETY: as above.
            let orders = unsafe { slice(order, nvr, "fmi2GetRealOutputDerivatives: order") }?;
            // SAFETY: as above.
            let values = unsafe { slice_mut(value, nvr, "fmi2GetRealOutputDerivatives: value") }?;
            i.output_derivatives(vrs, orders, values)
        },
    )
}

// ---- Co-simulation ------------------------------------------------------

#[no_mangle]
pub unsafe extern "C" fn fmi2DoStep(
    c: fmi2Component,
    currentCommunicationPoint: fmi2Real,
    communicationStepSize: fmi2Real,
    noSetFMUStatePriorToCurrentPoint: fmi2Boolean,
) -> fmi2Status {
    // SAFETY: (C) for `c`.
    let c = unsafe { Component::new(c) };
    with(c, Func::DoStep, format_args!("fmi2DoStep(currentCommunicationPoint = {currentCommunicationPoint}, communicationStepSize = {communicationStepSize}, noSetFMUStatePriorToCurrentPoint = {noSetFMUStatePriorToCurrentPoint})"), |i| {
        i.do_step(currentCommunicationPoint, communicationStepSize)
    })
}

/// Never reached past the state table (`CancelStep` is allowed in no
/// state this FMU enters); kept for the importer's symbol lookup.
#[no_mangle]
pub unsafe extern "C" fn fmi2CancelStep(c: fmi2Component) -> fmi2Status {
    // SAFETY: (C) for `c`.
    let c = unsafe { Component::new(c) };
    with(
        c,
        Func::CancelStep,
        format_args!("fmi2CancelStep()"),
        |_| Ok(()),
    )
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
    // SAFETY: (C) for `c`.
    let c = unsafe { Component::new(c) };
    with(
        c,
        Func::GetStatus,
        format_args!("fmi2GetStatus(s = {s})"),
        |_| {
            // SAFETY: (P): `value` points to the importer's variable.
            unsafe { out_ptr(value, "fmi2GetStatus: value") }?;
            status_unavailable(s, "fmi2GetStatus")
        },
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Real,
) -> fmi2Status {
    // SAFETY: (C) for `c`.
    let c = unsafe { Component::new(c) };
    with(
        c,
        Func::GetStatus,
        format_args!("fmi2GetRealStatus(s = {s})"),
        |i| {
            // SAFETY: (P): `value` points to the importer's variable.
            let out = unsafe { out_ptr(value, "fmi2GetRealStatus: value") }?;
            if s == fmi2LastSuccessfulTime {
                *out = i.last_successful_time();
                Ok(())
            } else {
                status_unavailable(s, "fmi2GetRealStatus")
            }
        },
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetIntegerStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Integer,
) -> fmi2Status {
    // SAFETY: (C) for `c`.
    let c = unsafe { Component::new(c) };
    with(
        c,
        Func::GetStatus,
        format_args!("fmi2GetIntegerStatus(s = {s})"),
        |_| {
            // SAFETY: (P): `value` points to the importer's variable.
            unsafe { out_ptr(value, "fmi2GetIntegerStatus: value") }?;
            status_unavailable(s, "fmi2GetIntegerStatus")
        },
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetBooleanStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    // SAFETY: (C) for `c`.
    let c = unsafe { Component::new(c) };
    with(
        c,
        Func::GetStatus,
        format_args!("fmi2GetBooleanStatus(s = {s})"),
        |_| {
            // SAFETY: (P): `value` points to the importer's variable.
            let out = unsafe { out_ptr(value, "fmi2GetBooleanStatus: value") }?;
            if s == fmi2Terminated {
                // The slave never asks to end the simulation.
                *out = fmi2False;
                Ok(())
            } else {
                status_unavailable(s, "fmi2GetBooleanStatus")
            }
        },
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetStringStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2String,
) -> fmi2Status {
    // SAFETY: (C) for `c`.
    let c = unsafe { Component::new(c) };
    with(
        c,
        Func::GetStatus,
        format_args!("fmi2GetStringStatus(s = {s})"),
        |_| {
            // SAFETY: (P): `value` points to the importer's variable.
            unsafe { out_ptr(value, "fmi2GetStringStatus: value") }?;
            status_unavailable(s, "fmi2GetStringStatus")
        },
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use machine::COLUMNS;
    use std::sync::Mutex;

    /// Status and message of each logger call, one per test.
    type Log = Mutex<Vec<(fmi2Status, String)>>;

    /// A logger that records status and message in the [`Log`] its
    /// environment points to. On x86_64 SysV a variadic
    /// call passes the first variadic pointer in the next integer register,
    /// so a six-argument function receives the `"%s"` argument as `msg` (as
    /// in `fmu/tests/common`).
    unsafe extern "C" fn record(
        env: fmi2ComponentEnvironment,
        _name: fmi2String,
        status: fmi2Status,
        _category: fmi2String,
        _format: fmi2String,
        msg: *const c_char,
    ) {
        // SAFETY: the FMU passes a NUL-terminated message living across
        // the call (`Logger::log`).
        let msg = unsafe { CStr::from_ptr(msg) };
        // SAFETY: `env` is the `Log` of `recorded_instance`, which outlives
        // the instance.
        let log = unsafe { &*(env as *const Log) };
        log.lock()
            .unwrap()
            .push((status, msg.to_string_lossy().into_owned()));
    }

    /// An instance of the built-in example whose logger is [`record`],
    /// into `log` (which must outlive it).
    fn recorded_instance(name: &str, log: &Log) -> fmi2Component {
        let model = gyroflex::examples::builtin().unwrap();
        // SAFETY: `record` has the variadic logger's first six parameters,
        // which the x86_64 SysV ABI passes the same way (see `record`); a
        // function pointer and `Option` of one have the same layout.
        let logger =
            unsafe { std::mem::transmute::<*const (), fmi2CallbackLogger>(record as *const ()) };
        let logger = Logger {
            logger,
            env: log as *const Log as fmi2ComponentEnvironment,
        };
        let inst = Instance::from_model(name, "guid".into(), model, logger, true);
        Box::into_raw(Box::new(inst)) as fmi2Component
    }

    fn component(c: fmi2Component) -> Option<Component> {
        // SAFETY: `c` comes from `recorded_instance` and is not freed yet;
        // the tests use one `Component` at a time.
        unsafe { Component::new(c) }
    }

    fn instance<'a>(c: fmi2Component) -> &'a mut Instance {
        // SAFETY: as for `component`, and no `Component` is alive.
        unsafe { &mut *(c as *mut Instance) }
    }

    fn free(c: fmi2Component) {
        // SAFETY: boxed by `recorded_instance`, freed once.
        drop(unsafe { Box::from_raw(c as *mut Instance) });
    }

    /// A panic inside an entry point is caught: the call returns
    /// `fmi2Fatal`, the logger gets the panic's message, the instance's
    /// state becomes fatal and every later call but fmi2FreeInstance is an
    /// error instead of undefined behaviour.
    #[test]
    fn a_panic_becomes_fmi2fatal_with_a_log_line_and_poisons_the_instance() {
        let log = Log::default();
        let c = recorded_instance("panicky", &log);
        // fmi2DoStep passes the state table in stepComplete.
        let i = instance(c);
        i.enter_initialization_mode().unwrap();
        i.exit_initialization_mode().unwrap();
        i.state = State::StepComplete;
        let prev = std::panic::take_hook();
        std::panic::set_hook(Box::new(|_| {}));
        let s = with(component(c), Func::DoStep, format_args!("test"), |_| {
            panic!("injected failure")
        });
        std::panic::set_hook(prev);
        assert_eq!(s, fmi2Fatal);
        let log = log.lock().unwrap().clone();
        assert!(
            log.iter().any(|(st, m)| *st == fmi2Fatal
                && m.contains("injected failure")
                && m.contains("fmi2DoStep")),
            "{log:?}"
        );
        assert_eq!(instance(c).state, State::Fatal);
        let s = with(component(c), Func::Terminate, format_args!("test"), |i| {
            i.terminate()
        });
        assert_ne!(s, fmi2OK);
        free(c);
    }

    /// The wrapper is the state check: in every state of the table, a
    /// function it does not allow returns `fmi2Error` without running,
    /// logs "`<function>` is not allowed in state `<state>`" and moves the
    /// instance to `error` (`fatal` stays `fatal`); an allowed one runs.
    #[test]
    fn with_runs_a_function_only_where_the_state_table_allows_it() {
        let log = Log::default();
        let c = recorded_instance("table", &log);
        for (f, _) in machine::TABLE {
            for (col, s) in COLUMNS.into_iter().enumerate() {
                instance(c).state = s;
                log.lock().unwrap().clear();
                let mut ran = false;
                let status = with(component(c), f, format_args!("test"), |_| {
                    ran = true;
                    Ok(())
                });
                let allowed = f.row()[col];
                assert_eq!(ran, allowed, "{f:?} in {s:?}");
                let log = log.lock().unwrap().clone();
                if allowed {
                    assert_eq!(status, fmi2OK, "{f:?} in {s:?}");
                    assert_eq!(instance(c).state, s);
                } else {
                    assert_eq!(status, fmi2Error, "{f:?} in {s:?}");
                    let want = format!("{} is not allowed in state {}", f.name(), s.name());
                    assert!(
                        log.iter().any(|(st, m)| *st == fmi2Error && *m == want),
                        "{want}: {log:?}"
                    );
                    let after = if s == State::Fatal {
                        State::Fatal
                    } else {
                        State::Error
                    };
                    assert_eq!(instance(c).state, after, "{f:?} in {s:?}");
                }
            }
        }
        free(c);
    }

    /// Two entry points called out of order, through the C interface.
    #[test]
    fn entry_points_called_out_of_order_return_fmi2error() {
        let log = Log::default();
        let c = recorded_instance("order", &log);
        let mut value = 0.0;
        let vr = 0;
        // SAFETY: `c` is live; `vr` and `value` are one element each.
        let s = unsafe { fmi2GetReal(c, &vr, 1, &mut value) };
        assert_eq!(s, fmi2Error);
        assert_eq!(instance(c).state, State::Error);
        // SAFETY: `c` is live.
        assert_eq!(unsafe { fmi2Reset(c) }, fmi2OK);
        // SAFETY: `c` is live.
        assert_eq!(unsafe { fmi2ExitInitializationMode(c) }, fmi2Error);
        let log = log.lock().unwrap().clone();
        assert!(
            log.iter().any(
                |(_, m)| m == "fmi2ExitInitializationMode is not allowed in state instantiated"
            ),
            "{log:?}"
        );
        free(c);
    }
}
