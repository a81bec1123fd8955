//! The C functions of an FMI 2.0 co-simulation FMU, over
//! [`spw::export::fmu::Unit`]: pointer checks, the logger callback, and
//! nothing else. One shared library serves both units; which one an
//! instance is comes from its `resources/spw.toml`. Every failure is logged
//! through the importer's logger and answered with `fmi2Error`; a panic
//! (a bug) is caught and answered with `fmi2Fatal`.
//!
//! Each instance, and each FMU state, is a `Box` handed out as a raw pointer
//! and taken back by the matching free function.

// The names are the FMI standard's (fmi2Functions.h, fmi2FunctionTypes.h).
#![allow(
    non_snake_case,
    non_camel_case_types,
    non_upper_case_globals,
    clippy::missing_safety_doc
)]

use std::ffi::{CStr, CString, c_char, c_int, c_uint, c_void};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::PathBuf;

use spw::export::fmu::{Snapshot, Unit};

pub type fmi2Component = *mut c_void;
pub type fmi2ComponentEnvironment = *mut c_void;
pub type fmi2FMUstate = *mut c_void;
pub type fmi2ValueReference = c_uint;
pub type fmi2Real = f64;
pub type fmi2Integer = c_int;
pub type fmi2Boolean = c_int;
pub type fmi2String = *const c_char;
pub type fmi2Byte = c_char;

pub type fmi2Status = c_int;
pub const fmi2OK: fmi2Status = 0;
pub const fmi2Warning: fmi2Status = 1;
pub const fmi2Discard: fmi2Status = 2;
pub const fmi2Error: fmi2Status = 3;
pub const fmi2Fatal: fmi2Status = 4;

pub const fmi2CoSimulation: c_int = 1;
pub const fmi2True: fmi2Boolean = 1;
pub const fmi2False: fmi2Boolean = 0;

/// `fmi2StatusKind`.
pub const fmi2LastSuccessfulTime: c_int = 2;
pub const fmi2Terminated: c_int = 3;

pub type fmi2CallbackLogger = Option<
    unsafe extern "C" fn(
        fmi2ComponentEnvironment,
        fmi2String,
        fmi2Status,
        fmi2String,
        fmi2String,
        ...
    ),
>;

#[repr(C)]
pub struct fmi2CallbackFunctions {
    pub logger: fmi2CallbackLogger,
    pub allocateMemory: Option<unsafe extern "C" fn(usize, usize) -> *mut c_void>,
    pub freeMemory: Option<unsafe extern "C" fn(*mut c_void)>,
    pub stepFinished: Option<unsafe extern "C" fn(fmi2ComponentEnvironment, fmi2Status)>,
    pub componentEnvironment: fmi2ComponentEnvironment,
}

/// One instance: the unit and what the logger needs.
struct Component {
    unit: Unit,
    name: CString,
    logger: fmi2CallbackLogger,
    environment: fmi2ComponentEnvironment,
    /// `loggingOn` and the categories enabled by `fmi2SetDebugLogging`:
    /// errors, warnings, everything.
    log_error: bool,
    log_warning: bool,
    log_all: bool,
    /// The strings handed out by the last `fmi2GetString`, kept alive until
    /// the next call as the standard asks.
    strings: Vec<CString>,
    /// The end of the last successful step, s.
    last_time: f64,
}

/// Text as a C string, dropping interior NUL bytes.
fn c_string(s: &str) -> CString {
    CString::new(s.replace('\0', " ")).unwrap_or_default()
}

impl Component {
    fn log(&self, status: fmi2Status, message: &str) {
        let (on, category) = match status {
            fmi2OK => (self.log_all, c"logAll"),
            fmi2Warning => (self.log_warning || self.log_all, c"logStatusWarning"),
            _ => (self.log_error || self.log_all, c"logStatusError"),
        };
        if on {
            log_to(
                self.logger,
                self.environment,
                &self.name,
                status,
                category,
                message,
            );
        }
    }

    /// Logs an error and answers `fmi2Error`.
    fn fail(&self, e: impl std::fmt::Display) -> fmi2Status {
        self.log(fmi2Error, &e.to_string());
        fmi2Error
    }
}

/// Calls the importer's logger, if any. It is variadic (printf-like): the
/// message goes through "%s" so that a '%' in it is never read as a conversion.
fn log_to(
    logger: fmi2CallbackLogger,
    environment: fmi2ComponentEnvironment,
    name: &CStr,
    status: fmi2Status,
    category: &CStr,
    message: &str,
) {
    let Some(logger) = logger else { return };
    let text = c_string(message);
    unsafe {
        logger(
            environment,
            name.as_ptr(),
            status,
            category.as_ptr(),
            c"%s".as_ptr(),
            text.as_ptr(),
        );
    }
}

/// Runs `f` on the instance behind `c`, catching a panic.
unsafe fn with<F>(c: fmi2Component, f: F) -> fmi2Status
where
    F: FnOnce(&mut Component) -> fmi2Status,
{
    if c.is_null() {
        return fmi2Error;
    }
    let comp = unsafe { &mut *(c as *mut Component) };
    match catch_unwind(AssertUnwindSafe(|| f(&mut *comp))) {
        Ok(status) => status,
        Err(_) => {
            comp.log(
                fmi2Fatal,
                "internal error (a panic in spw): please report it with the call sequence",
            );
            fmi2Fatal
        }
    }
}

/// A slice from a C array, empty when `n` is 0 (the pointer may then be null).
unsafe fn slice<'a, T>(p: *const T, n: usize) -> Option<&'a [T]> {
    if n == 0 {
        Some(&[])
    } else if p.is_null() {
        None
    } else {
        Some(unsafe { std::slice::from_raw_parts(p, n) })
    }
}

unsafe fn slice_mut<'a, T>(p: *mut T, n: usize) -> Option<&'a mut [T]> {
    if n == 0 {
        Some(&mut [])
    } else if p.is_null() {
        None
    } else {
        Some(unsafe { std::slice::from_raw_parts_mut(p, n) })
    }
}

/// The folder of a `file:` URI (`file:///a/b`, `file:/a/b`,
/// `file://localhost/a/b`), percent-decoded.
fn resource_path(uri: &str) -> Result<PathBuf, String> {
    let rest = uri
        .strip_prefix("file://localhost")
        .or_else(|| uri.strip_prefix("file://"))
        .or_else(|| uri.strip_prefix("file:"))
        .ok_or_else(|| format!("the resource location `{uri}` is not a file: URI"))?;
    let bytes = rest.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = bytes
                .get(i + 1..i + 3)
                .and_then(|h| std::str::from_utf8(h).ok())
                .unwrap_or("");
            let v = u8::from_str_radix(hex, 16)
                .map_err(|_| format!("bad percent escape in the resource location `{uri}`"))?;
            out.push(v);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    let path = String::from_utf8(out)
        .map_err(|_| format!("the resource location `{uri}` is not UTF-8"))?;
    Ok(PathBuf::from(path))
}

unsafe fn str_arg<'a>(p: fmi2String) -> Option<&'a str> {
    if p.is_null() {
        None
    } else {
        unsafe { CStr::from_ptr(p) }.to_str().ok()
    }
}

// --- Inquire the platform and version ----------------------------------------

#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetTypesPlatform() -> fmi2String {
    c"default".as_ptr()
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetVersion() -> fmi2String {
    c"2.0".as_ptr()
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetDebugLogging(
    c: fmi2Component,
    loggingOn: fmi2Boolean,
    nCategories: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    unsafe {
        with(c, |comp| {
            let on = loggingOn != fmi2False;
            let Some(names) = slice(categories, nCategories) else {
                return comp.fail("fmi2SetDebugLogging: the categories are a null pointer");
            };
            if names.is_empty() {
                comp.log_error = on;
                comp.log_warning = on;
                comp.log_all = on;
                return fmi2OK;
            }
            for &name in names {
                match str_arg(name) {
                    Some("logStatusError") => comp.log_error = on,
                    Some("logStatusWarning") => comp.log_warning = on,
                    Some("logAll") => comp.log_all = on,
                    other => {
                        return comp.fail(format!(
                            "fmi2SetDebugLogging: unknown log category {other:?} (known: logStatusError, \
                             logStatusWarning, logAll)"
                        ));
                    }
                }
            }
            fmi2OK
        })
    }
}

// --- Creation and destruction ---------------------------------------------------

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Instantiate(
    instanceName: fmi2String,
    fmuType: c_int,
    fmuGUID: fmi2String,
    fmuResourceLocation: fmi2String,
    functions: *const fmi2CallbackFunctions,
    _visible: fmi2Boolean,
    loggingOn: fmi2Boolean,
) -> fmi2Component {
    let name = unsafe { str_arg(instanceName) }.unwrap_or("spw");
    let (logger, environment) = if functions.is_null() {
        (None, std::ptr::null_mut())
    } else {
        let f = unsafe { &*functions };
        (f.logger, f.componentEnvironment)
    };
    // Errors before the unit exists are logged straight to the logger.
    let shell = |message: String| {
        let category = c"logStatusError";
        log_to(
            logger,
            environment,
            &c_string(name),
            fmi2Error,
            category,
            &message,
        );
    };
    let made = catch_unwind(AssertUnwindSafe(|| -> Result<Box<Component>, String> {
        if fmuType != fmi2CoSimulation {
            return Err(
                "fmi2Instantiate: spw's units are co-simulation FMUs only (fmi2CoSimulation)"
                    .into(),
            );
        }
        let guid =
            unsafe { str_arg(fmuGUID) }.ok_or("fmi2Instantiate: the GUID is null or not UTF-8")?;
        let location = unsafe { str_arg(fmuResourceLocation) }.ok_or(
            "fmi2Instantiate: the resource location is null (spw's units read resources/spw.toml)",
        )?;
        let resources = resource_path(location)?;
        let unit =
            Unit::instantiate(&resources, guid).map_err(|e| format!("fmi2Instantiate: {e}"))?;
        Ok(Box::new(Component {
            unit,
            name: c_string(name),
            logger,
            environment,
            log_error: true,
            log_warning: true,
            log_all: loggingOn != fmi2False,
            strings: Vec::new(),
            last_time: 0.0,
        }))
    }));
    match made {
        Ok(Ok(comp)) => {
            comp.log(
                fmi2OK,
                &format!("instantiated the {} unit", comp.unit.part().name()),
            );
            Box::into_raw(comp) as fmi2Component
        }
        Ok(Err(message)) => {
            shell(message);
            std::ptr::null_mut()
        }
        Err(_) => {
            shell("fmi2Instantiate: internal error (a panic in spw)".into());
            std::ptr::null_mut()
        }
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2FreeInstance(c: fmi2Component) {
    if !c.is_null() {
        drop(unsafe { Box::from_raw(c as *mut Component) });
    }
}

// --- Initialisation, termination, reset --------------------------------------------

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetupExperiment(
    c: fmi2Component,
    _toleranceDefined: fmi2Boolean,
    _tolerance: fmi2Real,
    startTime: fmi2Real,
    _stopTimeDefined: fmi2Boolean,
    _stopTime: fmi2Real,
) -> fmi2Status {
    unsafe {
        with(c, |comp| {
            if !startTime.is_finite() {
                return comp.fail(format!(
                    "fmi2SetupExperiment: start time {startTime} is not finite"
                ));
            }
            comp.last_time = startTime;
            fmi2OK
        })
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2EnterInitializationMode(c: fmi2Component) -> fmi2Status {
    unsafe {
        with(c, |comp| match comp.unit.enter_initialization() {
            Ok(()) => fmi2OK,
            Err(e) => comp.fail(e),
        })
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2ExitInitializationMode(c: fmi2Component) -> fmi2Status {
    unsafe {
        with(c, |comp| match comp.unit.exit_initialization() {
            Ok(line) => {
                comp.log(fmi2OK, &line);
                fmi2OK
            }
            Err(e) => comp.fail(format!("fmi2ExitInitializationMode: {e}")),
        })
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Terminate(c: fmi2Component) -> fmi2Status {
    unsafe {
        with(c, |comp| match comp.unit.terminate() {
            Ok(()) => fmi2OK,
            Err(e) => comp.fail(e),
        })
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Reset(c: fmi2Component) -> fmi2Status {
    unsafe {
        with(c, |comp| {
            comp.unit.reset();
            comp.last_time = 0.0;
            fmi2OK
        })
    }
}

// --- Getting and setting values -------------------------------------------------------

macro_rules! getter {
    ($name:ident, $ty:ty, $get:ident, $conv:expr) => {
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $name(
            c: fmi2Component,
            vr: *const fmi2ValueReference,
            nvr: usize,
            value: *mut $ty,
        ) -> fmi2Status {
            unsafe {
                with(c, |comp| {
                    let (Some(vrs), Some(out)) = (slice(vr, nvr), slice_mut(value, nvr)) else {
                        return comp.fail(concat!(stringify!($name), ": a null array"));
                    };
                    for (r, o) in vrs.iter().zip(out.iter_mut()) {
                        match comp.unit.$get(*r) {
                            Ok(v) => *o = $conv(v),
                            Err(e) => {
                                return comp.fail(format!(concat!(stringify!($name), ": {}"), e));
                            }
                        }
                    }
                    fmi2OK
                })
            }
        }
    };
}

macro_rules! setter {
    ($name:ident, $ty:ty, $set:ident, $conv:expr) => {
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $name(
            c: fmi2Component,
            vr: *const fmi2ValueReference,
            nvr: usize,
            value: *const $ty,
        ) -> fmi2Status {
            unsafe {
                with(c, |comp| {
                    let (Some(vrs), Some(values)) = (slice(vr, nvr), slice(value, nvr)) else {
                        return comp.fail(concat!(stringify!($name), ": a null array"));
                    };
                    for (r, v) in vrs.iter().zip(values) {
                        if let Err(e) = comp.unit.$set(*r, $conv(*v)) {
                            return comp.fail(format!(concat!(stringify!($name), ": {}"), e));
                        }
                    }
                    fmi2OK
                })
            }
        }
    };
}

getter!(fmi2GetReal, fmi2Real, get_real, |v: f64| v);
getter!(fmi2GetInteger, fmi2Integer, get_integer, |v: i32| v);
getter!(fmi2GetBoolean, fmi2Boolean, get_boolean, |v: bool| v
    as fmi2Boolean);
setter!(fmi2SetReal, fmi2Real, set_real, |v: f64| v);
setter!(fmi2SetInteger, fmi2Integer, set_integer, |v: i32| v);
setter!(fmi2SetBoolean, fmi2Boolean, set_boolean, |v: c_int| v
    != fmi2False);

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetString(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2String,
) -> fmi2Status {
    unsafe {
        with(c, |comp| {
            let (Some(vrs), Some(out)) = (slice(vr, nvr), slice_mut(value, nvr)) else {
                return comp.fail("fmi2GetString: a null array");
            };
            let mut strings = Vec::with_capacity(nvr);
            for r in vrs {
                match comp.unit.get_string(*r) {
                    Ok(s) => strings.push(c_string(s)),
                    Err(e) => return comp.fail(format!("fmi2GetString: {e}")),
                }
            }
            comp.strings = strings;
            for (o, s) in out.iter_mut().zip(&comp.strings) {
                *o = s.as_ptr();
            }
            fmi2OK
        })
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetString(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2String,
) -> fmi2Status {
    unsafe {
        with(c, |comp| {
            let (Some(vrs), Some(values)) = (slice(vr, nvr), slice(value, nvr)) else {
                return comp.fail("fmi2SetString: a null array");
            };
            for (r, v) in vrs.iter().zip(values) {
                let Some(s) = str_arg(*v) else {
                    return comp.fail("fmi2SetString: a null or non-UTF-8 string");
                };
                if let Err(e) = comp.unit.set_string(*r, s) {
                    return comp.fail(format!("fmi2SetString: {e}"));
                }
            }
            fmi2OK
        })
    }
}

// --- FMU state: rollback and serialisation -----------------------------------------------

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetFMUstate(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    unsafe {
        with(c, |comp| {
            if state.is_null() {
                return comp.fail("fmi2GetFMUstate: a null pointer for the state");
            }
            let snap = comp.unit.snapshot();
            if (*state).is_null() {
                *state = Box::into_raw(Box::new(snap)) as fmi2FMUstate;
            } else {
                // A state given back to be overwritten, as the standard allows.
                *(*state as *mut Snapshot) = snap;
            }
            fmi2OK
        })
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetFMUstate(c: fmi2Component, state: fmi2FMUstate) -> fmi2Status {
    unsafe {
        with(c, |comp| {
            if state.is_null() {
                return comp.fail("fmi2SetFMUstate: a null state");
            }
            match comp.unit.restore(&*(state as *const Snapshot)) {
                Ok(()) => fmi2OK,
                Err(e) => comp.fail(format!("fmi2SetFMUstate: {e}")),
            }
        })
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2FreeFMUstate(
    c: fmi2Component,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    unsafe {
        with(c, |comp| {
            if state.is_null() {
                return comp.fail("fmi2FreeFMUstate: a null pointer");
            }
            if !(*state).is_null() {
                drop(Box::from_raw(*state as *mut Snapshot));
                *state = std::ptr::null_mut();
            }
            fmi2OK
        })
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
    c: fmi2Component,
    state: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    unsafe {
        with(c, |comp| {
            if state.is_null() || size.is_null() {
                return comp.fail("fmi2SerializedFMUstateSize: a null pointer");
            }
            *size = (*(state as *const Snapshot)).to_bytes().len();
            fmi2OK
        })
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SerializeFMUstate(
    c: fmi2Component,
    state: fmi2FMUstate,
    bytes: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    unsafe {
        with(c, |comp| {
            if state.is_null() || bytes.is_null() {
                return comp.fail("fmi2SerializeFMUstate: a null pointer");
            }
            let data = (*(state as *const Snapshot)).to_bytes();
            if data.len() != size {
                return comp.fail(format!(
                    "fmi2SerializeFMUstate: the buffer holds {size} bytes, the state {} (ask fmi2SerializedFMUstateSize)",
                    data.len()
                ));
            }
            std::ptr::copy_nonoverlapping(data.as_ptr(), bytes as *mut u8, size);
            fmi2OK
        })
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
    c: fmi2Component,
    bytes: *const fmi2Byte,
    size: usize,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    unsafe {
        with(c, |comp| {
            if state.is_null() {
                return comp.fail("fmi2DeSerializeFMUstate: a null pointer for the state");
            }
            let Some(data) = slice(bytes as *const u8, size) else {
                return comp.fail("fmi2DeSerializeFMUstate: a null buffer");
            };
            match Snapshot::from_bytes(data) {
                Ok(snap) => {
                    if (*state).is_null() {
                        *state = Box::into_raw(Box::new(snap)) as fmi2FMUstate;
                    } else {
                        *(*state as *mut Snapshot) = snap;
                    }
                    fmi2OK
                }
                Err(e) => comp.fail(format!("fmi2DeSerializeFMUstate: {e}")),
            }
        })
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
    c: fmi2Component,
    _vUnknown: *const fmi2ValueReference,
    _nUnknown: usize,
    _vKnown: *const fmi2ValueReference,
    _nKnown: usize,
    _dvKnown: *const fmi2Real,
    _dvUnknown: *mut fmi2Real,
) -> fmi2Status {
    unsafe {
        with(c, |comp| {
            comp.fail("fmi2GetDirectionalDerivative: not implemented (providesDirectionalDerivative=\"false\")")
        })
    }
}

// --- Co-simulation ---------------------------------------------------------------------

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    _nvr: usize,
    _order: *const fmi2Integer,
    _value: *const fmi2Real,
) -> fmi2Status {
    unsafe {
        with(c, |comp| {
            comp.fail("fmi2SetRealInputDerivatives: not implemented (canInterpolateInputs=\"false\": inputs are held)")
        })
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    _nvr: usize,
    _order: *const fmi2Integer,
    _value: *mut fmi2Real,
) -> fmi2Status {
    unsafe {
        with(c, |comp| {
            comp.fail(
                "fmi2GetRealOutputDerivatives: not implemented (maxOutputDerivativeOrder=\"0\")",
            )
        })
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2DoStep(
    c: fmi2Component,
    currentCommunicationPoint: fmi2Real,
    communicationStepSize: fmi2Real,
    _noSetFMUStatePriorToCurrentPoint: fmi2Boolean,
) -> fmi2Status {
    unsafe {
        with(c, |comp| {
            match comp
                .unit
                .do_step(currentCommunicationPoint, communicationStepSize)
            {
                Ok(()) => {
                    comp.last_time = currentCommunicationPoint + communicationStepSize;
                    fmi2OK
                }
                Err(e) => comp.fail(format!("fmi2DoStep: {e}")),
            }
        })
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2CancelStep(c: fmi2Component) -> fmi2Status {
    unsafe {
        with(c, |comp| {
            comp.fail("fmi2CancelStep: steps are synchronous, there is none to cancel")
        })
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetStatus(
    c: fmi2Component,
    _s: c_int,
    _value: *mut fmi2Status,
) -> fmi2Status {
    unsafe {
        with(c, |comp| {
            comp.log(
                fmi2Warning,
                "fmi2GetStatus: steps are synchronous (no pending status)",
            );
            fmi2Discard
        })
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetRealStatus(
    c: fmi2Component,
    s: c_int,
    value: *mut fmi2Real,
) -> fmi2Status {
    unsafe {
        with(c, |comp| {
            if s == fmi2LastSuccessfulTime && !value.is_null() {
                *value = comp.last_time;
                fmi2OK
            } else {
                fmi2Discard
            }
        })
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetIntegerStatus(
    c: fmi2Component,
    _s: c_int,
    _value: *mut fmi2Integer,
) -> fmi2Status {
    unsafe { with(c, |_| fmi2Discard) }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetBooleanStatus(
    c: fmi2Component,
    s: c_int,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    unsafe {
        with(c, |_| {
            if s == fmi2Terminated && !value.is_null() {
                *value = fmi2False;
                fmi2OK
            } else {
                fmi2Discard
            }
        })
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetStringStatus(
    c: fmi2Component,
    _s: c_int,
    _value: *mut fmi2String,
) -> fmi2Status {
    unsafe { with(c, |_| fmi2Discard) }
}

#[cfg(test)]
mod tests {
    use super::resource_path;

    #[test]
    fn resource_uris_of_the_usual_forms_are_understood() {
        for uri in [
            "file:///tmp/a%20b/resources",
            "file:/tmp/a%20b/resources",
            "file://localhost/tmp/a%20b/resources",
        ] {
            assert_eq!(
                resource_path(uri).unwrap().to_str(),
                Some("/tmp/a b/resources"),
                "{uri}"
            );
        }
        assert!(resource_path("http://x/y").is_err());
        assert!(resource_path("file:///a%zz").is_err());
    }
}
