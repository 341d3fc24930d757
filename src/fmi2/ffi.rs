//! Every exported function of the FMI 2.0 common and co-simulation sets, and nothing else.
//!
//! Each function is a few lines: check the pointers it is given, convert them into Rust slices
//! and strings, and delegate to [`Instance`] inside `catch_unwind`, so that no panic crosses
//! the C boundary (a caught panic logs under `logStatusFatal`, puts the instance into the
//! Fatal state and returns `fmi2Fatal`; in `fmi2Instantiate`, which has no instance yet, it
//! logs through the master's callbacks and returns NULL). A NULL `fmi2Component` returns `fmi2Error` (there is
//! no logger to tell); any other NULL argument is logged and returns `fmi2Error`.
//!
//! Safety contract of every function (hence no per-function `# Safety` section): the pointers
//! are those the FMI 2.0 standard describes for that argument — `c` is NULL or a component
//! returned by `fmi2Instantiate` and not yet freed; arrays hold the stated number of elements;
//! strings are NUL-terminated; an `fmi2FMUstate` is NULL or was produced by this FMU.
//!
//! With the cargo feature `fault-injection` (for tests; the shipped FMU is built without it),
//! the caught bodies start by panicking on request (`inject_fault`).
#![allow(non_snake_case, clippy::missing_safety_doc)]

use std::any::Any;
use std::ffi::CStr;
use std::panic::{catch_unwind, AssertUnwindSafe};

use super::types as sys;
use sys::{
    fmi2Boolean, fmi2Byte, fmi2CallbackFunctions, fmi2Component, fmi2FMUstate, fmi2Integer,
    fmi2Real, fmi2Status, fmi2StatusKind, fmi2String, fmi2Type, fmi2ValueReference,
};

use super::instance::{mask, CText, FmuState, Instance, InstantiateArgs};
use super::logger::{LogCategory, Logger, Status};
use super::model::IdleRattle;
use super::state::SNAPSHOT_MAGIC;
use super::variables;

type Inst = Instance<IdleRattle>;
type State = FmuState<IdleRattle>;

/// The exported symbols: the FMI 2.0 common and co-simulation function sets.
pub const EXPORTED_FUNCTIONS: [&str; 34] = [
    "fmi2GetTypesPlatform",
    "fmi2GetVersion",
    "fmi2SetDebugLogging",
    "fmi2Instantiate",
    "fmi2FreeInstance",
    "fmi2SetupExperiment",
    "fmi2EnterInitializationMode",
    "fmi2ExitInitializationMode",
    "fmi2Terminate",
    "fmi2Reset",
    "fmi2GetReal",
    "fmi2GetInteger",
    "fmi2GetBoolean",
    "fmi2GetString",
    "fmi2SetReal",
    "fmi2SetInteger",
    "fmi2SetBoolean",
    "fmi2SetString",
    "fmi2GetFMUstate",
    "fmi2SetFMUstate",
    "fmi2FreeFMUstate",
    "fmi2SerializedFMUstateSize",
    "fmi2SerializeFMUstate",
    "fmi2DeSerializeFMUstate",
    "fmi2GetDirectionalDerivative",
    "fmi2SetRealInputDerivatives",
    "fmi2GetRealOutputDerivatives",
    "fmi2DoStep",
    "fmi2CancelStep",
    "fmi2GetStatus",
    "fmi2GetRealStatus",
    "fmi2GetIntegerStatus",
    "fmi2GetBooleanStatus",
    "fmi2GetStringStatus",
];

const ANY_STATE: u16 = u16::MAX;

fn panic_text(payload: &(dyn Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown payload".to_string()
    }
}

/// The environment variable of the `fault-injection` feature: the name of the exported
/// function (`fmi2DoStep`, `fmi2Instantiate`, …) whose caught body is to panic.
#[cfg(feature = "fault-injection")]
pub const INJECT_PANIC_ENV: &str = "IDLE_RATTLE_INJECT_PANIC";

/// Test hook of the `fault-injection` feature (never in the shipped FMU): panic with
/// `injected fault in <function>` when [`INJECT_PANIC_ENV`] is `function`. Called first
/// inside the `catch_unwind` of [`with_instance`] and [`instantiate_guarded`], so that
/// `fmu-build/tests/panic_guard.rs` can show that the binary as linked for the FMU (zig's
/// unwinder, no libgcc_s) catches a panic in an export.
#[cfg(feature = "fault-injection")]
fn inject_fault(function: &str) {
    if std::env::var_os(INJECT_PANIC_ENV).is_some_and(|name| name == function) {
        panic!("injected fault in {function}");
    }
}

/// The live instance behind `c`, if any.
unsafe fn instance<'a>(c: fmi2Component) -> Option<&'a mut Inst> {
    // SAFETY: per the module contract, `c` is NULL or one of our boxed instances.
    let inst = unsafe { (c as *mut Inst).as_mut() }?;
    inst.is_live().then_some(inst)
}

/// Run `body` on the instance behind `c`, catching panics.
unsafe fn with_instance(
    c: fmi2Component,
    function: &str,
    body: impl FnOnce(&mut Inst) -> Status,
) -> fmi2Status {
    // SAFETY: forwarded contract.
    let Some(inst) = (unsafe { instance(c) }) else {
        return sys::fmi2Status_fmi2Error;
    };
    match catch_unwind(AssertUnwindSafe(|| {
        #[cfg(feature = "fault-injection")]
        inject_fault(function);
        body(&mut *inst)
    })) {
        Ok(status) => status.to_fmi(),
        Err(payload) => {
            let text = panic_text(payload.as_ref());
            let _ = catch_unwind(AssertUnwindSafe(|| inst.on_panic(function, &text)));
            sys::fmi2Status_fmi2Fatal
        }
    }
}

/// Run `body`, the work of `fmi2Instantiate`, catching panics. A caught panic is reported as
/// one `logStatusFatal` line naming `fmi2Instantiate` and the panic message, through the
/// master's logger when `functions` has one (there is no instance to log through yet), and
/// gives NULL.
fn instantiate_guarded(
    functions: Option<&fmi2CallbackFunctions>,
    instance_name: Option<&str>,
    body: impl FnOnce() -> fmi2Component,
) -> fmi2Component {
    match catch_unwind(AssertUnwindSafe(|| {
        #[cfg(feature = "fault-injection")]
        inject_fault("fmi2Instantiate");
        body()
    })) {
        Ok(c) => c,
        Err(payload) => {
            let text = panic_text(payload.as_ref());
            let _ = catch_unwind(AssertUnwindSafe(|| {
                Logger::new(functions, instance_name.unwrap_or("?"), false).log(
                    Status::Fatal,
                    LogCategory::StatusFatal,
                    &format!(
                        "fmi2Instantiate: internal error (panic: {text}); no instance was created"
                    ),
                );
            }));
            std::ptr::null_mut()
        }
    }
}

/// Log a NULL (or oversized) argument and fail.
fn bad_argument(inst: &mut Inst, function: &str, argument: &str) -> Status {
    let message = format!("{function}: argument `{argument}` is NULL or invalid");
    inst.call(function, ANY_STATE, |i| {
        i.logger().error(&message);
        Status::Error
    })
}

/// An input array of `n` elements (`n == 0` accepts NULL).
unsafe fn slice_in<'a, T>(p: *const T, n: usize) -> Option<&'a [T]> {
    if n == 0 {
        return Some(&[]);
    }
    if p.is_null() || n > isize::MAX as usize / std::mem::size_of::<T>().max(1) {
        return None;
    }
    // SAFETY: non-NULL, and the caller promises `n` elements.
    Some(unsafe { std::slice::from_raw_parts(p, n) })
}

/// An output array of `n` elements (`n == 0` accepts NULL).
unsafe fn slice_out<'a, T>(p: *mut T, n: usize) -> Option<&'a mut [T]> {
    if n == 0 {
        return Some(&mut []);
    }
    if p.is_null() || n > isize::MAX as usize / std::mem::size_of::<T>().max(1) {
        return None;
    }
    // SAFETY: non-NULL, and the caller promises `n` writable elements.
    Some(unsafe { std::slice::from_raw_parts_mut(p, n) })
}

/// A C string as UTF-8 (`None` for NULL or invalid UTF-8).
unsafe fn text<'a>(s: fmi2String) -> Option<&'a str> {
    // SAFETY: as `c_text`'s.
    unsafe { c_text(s) }.text()
}

/// A C string argument: NULL, not UTF-8, or its text.
unsafe fn c_text<'a>(s: fmi2String) -> CText<'a> {
    if s.is_null() {
        return CText::Null;
    }
    // SAFETY: non-NULL and NUL-terminated per the contract.
    match unsafe { CStr::from_ptr(s) }.to_str() {
        Ok(t) => CText::Text(t),
        Err(_) => CText::NotUtf8,
    }
}

/// A snapshot pointer handed back by the master, if it is one of ours.
unsafe fn snapshot<'a>(s: fmi2FMUstate) -> Option<&'a mut State> {
    // SAFETY: per the contract, NULL or a state produced by this FMU.
    let state = unsafe { (s as *mut State).as_mut() }?;
    (state.magic == SNAPSHOT_MAGIC).then_some(state)
}

#[no_mangle]
pub extern "C" fn fmi2GetTypesPlatform() -> *const std::ffi::c_char {
    c"default".as_ptr()
}

#[no_mangle]
pub extern "C" fn fmi2GetVersion() -> *const std::ffi::c_char {
    c"2.0".as_ptr()
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetDebugLogging(
    c: fmi2Component,
    loggingOn: fmi2Boolean,
    nCategories: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    unsafe {
        with_instance(c, "fmi2SetDebugLogging", |inst| {
            let Some(raw) = slice_in(categories, nCategories) else {
                return bad_argument(inst, "fmi2SetDebugLogging", "categories");
            };
            let names: Option<Vec<&str>> = raw.iter().map(|&s| text(s)).collect();
            match names {
                Some(names) => inst.set_debug_logging(loggingOn != 0, &names),
                None => bad_argument(inst, "fmi2SetDebugLogging", "categories[i]"),
            }
        })
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Instantiate(
    instanceName: fmi2String,
    fmuType: fmi2Type,
    fmuGUID: fmi2String,
    fmuResourceLocation: fmi2String,
    functions: *const fmi2CallbackFunctions,
    visible: fmi2Boolean,
    loggingOn: fmi2Boolean,
) -> fmi2Component {
    let _ = visible;
    // SAFETY: NULL or a valid callback struct, copied before this call returns.
    let functions = unsafe { functions.as_ref() };
    // SAFETY: strings per the contract.
    let (name, guid, location) = unsafe {
        (
            text(instanceName),
            c_text(fmuGUID),
            c_text(fmuResourceLocation),
        )
    };
    instantiate_guarded(functions, name, || {
        let Some(name) = name.filter(|n| !n.is_empty()) else {
            Logger::new(functions, "?", true)
                .error("fmi2Instantiate: instanceName is NULL, empty or not UTF-8");
            return std::ptr::null_mut();
        };
        if functions.is_none() {
            return std::ptr::null_mut();
        }
        let expected_guid = variables::guid();
        let args = InstantiateArgs {
            instance_name: name,
            is_co_simulation: fmuType == sys::fmi2Type_fmi2CoSimulation,
            guid,
            expected_guid: &expected_guid,
            resource_location: location,
            functions,
            logging_on: loggingOn != 0,
        };
        match Inst::instantiate(args) {
            Some(boxed) => Box::into_raw(boxed) as fmi2Component,
            None => std::ptr::null_mut(),
        }
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2FreeInstance(c: fmi2Component) {
    // SAFETY: forwarded contract.
    if let Some(inst) = unsafe { instance(c) } {
        let _ = catch_unwind(AssertUnwindSafe(|| {
            inst.call("fmi2FreeInstance", ANY_STATE, |_| Status::Ok);
            inst.retire();
            // SAFETY: `c` came from Box::into_raw in fmi2Instantiate and is live.
            drop(unsafe { Box::from_raw(c as *mut Inst) });
        }));
    }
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
    unsafe {
        with_instance(c, "fmi2SetupExperiment", |inst| {
            inst.setup_experiment(
                (toleranceDefined != 0).then_some(tolerance),
                startTime,
                (stopTimeDefined != 0).then_some(stopTime),
            )
        })
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2EnterInitializationMode(c: fmi2Component) -> fmi2Status {
    unsafe {
        with_instance(c, "fmi2EnterInitializationMode", |i| {
            i.enter_initialization_mode()
        })
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2ExitInitializationMode(c: fmi2Component) -> fmi2Status {
    unsafe {
        with_instance(c, "fmi2ExitInitializationMode", |i| {
            i.exit_initialization_mode()
        })
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Terminate(c: fmi2Component) -> fmi2Status {
    unsafe { with_instance(c, "fmi2Terminate", |i| i.terminate()) }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Reset(c: fmi2Component) -> fmi2Status {
    unsafe { with_instance(c, "fmi2Reset", |i| i.reset()) }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetReal(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Real,
) -> fmi2Status {
    unsafe {
        with_instance(c, "fmi2GetReal", |inst| {
            match (slice_in(vr, nvr), slice_out(value, nvr)) {
                (Some(vr), Some(value)) => inst.get_real(vr, value),
                _ => bad_argument(inst, "fmi2GetReal", "vr/value"),
            }
        })
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetInteger(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Integer,
) -> fmi2Status {
    unsafe {
        with_instance(c, "fmi2GetInteger", |inst| {
            match (slice_in(vr, nvr), slice_out(value, nvr)) {
                (Some(vr), Some(value)) => inst.get_integer(vr, value),
                _ => bad_argument(inst, "fmi2GetInteger", "vr/value"),
            }
        })
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetBoolean(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    unsafe {
        with_instance(c, "fmi2GetBoolean", |inst| {
            match (slice_in(vr, nvr), slice_out(value, nvr)) {
                (Some(vr), Some(value)) => inst.get_boolean(vr, value),
                _ => bad_argument(inst, "fmi2GetBoolean", "vr/value"),
            }
        })
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetString(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2String,
) -> fmi2Status {
    unsafe {
        with_instance(c, "fmi2GetString", |inst| {
            let (Some(vr), Some(value)) = (slice_in(vr, nvr), slice_out(value, nvr)) else {
                return bad_argument(inst, "fmi2GetString", "vr/value");
            };
            let status = inst.get_string(vr);
            if status == Status::Ok {
                for (out, s) in value.iter_mut().zip(inst.returned_strings()) {
                    *out = s.as_ptr();
                }
            }
            status
        })
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetReal(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Real,
) -> fmi2Status {
    unsafe {
        with_instance(c, "fmi2SetReal", |inst| {
            match (slice_in(vr, nvr), slice_in(value, nvr)) {
                (Some(vr), Some(value)) => inst.set_real(vr, value),
                _ => bad_argument(inst, "fmi2SetReal", "vr/value"),
            }
        })
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetInteger(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Integer,
) -> fmi2Status {
    unsafe {
        with_instance(c, "fmi2SetInteger", |inst| {
            match (slice_in(vr, nvr), slice_in(value, nvr)) {
                (Some(vr), Some(value)) => inst.set_integer(vr, value),
                _ => bad_argument(inst, "fmi2SetInteger", "vr/value"),
            }
        })
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetBoolean(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Boolean,
) -> fmi2Status {
    unsafe {
        with_instance(c, "fmi2SetBoolean", |inst| {
            match (slice_in(vr, nvr), slice_in(value, nvr)) {
                (Some(vr), Some(value)) => inst.set_boolean(vr, value),
                _ => bad_argument(inst, "fmi2SetBoolean", "vr/value"),
            }
        })
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetString(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2String,
) -> fmi2Status {
    unsafe {
        with_instance(c, "fmi2SetString", |inst| {
            let (Some(vr), Some(raw)) = (slice_in(vr, nvr), slice_in(value, nvr)) else {
                return bad_argument(inst, "fmi2SetString", "vr/value");
            };
            let values: Vec<Option<&str>> = raw.iter().map(|&s| text(s)).collect();
            inst.set_string(vr, &values)
        })
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetFMUstate(
    c: fmi2Component,
    FMUstate: *mut fmi2FMUstate,
) -> fmi2Status {
    unsafe {
        with_instance(c, "fmi2GetFMUstate", |inst| {
            let Some(slot) = FMUstate.as_mut() else {
                return bad_argument(inst, "fmi2GetFMUstate", "FMUstate");
            };
            if slot.is_null() {
                let (status, created) = inst.get_fmu_state(None);
                if let Some(boxed) = created {
                    *slot = Box::into_raw(boxed) as fmi2FMUstate;
                }
                status
            } else {
                match snapshot(*slot) {
                    Some(existing) => inst.get_fmu_state(Some(existing)).0,
                    None => bad_argument(inst, "fmi2GetFMUstate", "*FMUstate"),
                }
            }
        })
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetFMUstate(c: fmi2Component, FMUstate: fmi2FMUstate) -> fmi2Status {
    unsafe {
        with_instance(c, "fmi2SetFMUstate", |inst| {
            inst.set_fmu_state(snapshot(FMUstate).map(|s| &*s))
        })
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2FreeFMUstate(
    c: fmi2Component,
    FMUstate: *mut fmi2FMUstate,
) -> fmi2Status {
    unsafe {
        with_instance(c, "fmi2FreeFMUstate", |inst| {
            let Some(slot) = FMUstate.as_mut() else {
                return bad_argument(inst, "fmi2FreeFMUstate", "FMUstate");
            };
            if slot.is_null() {
                return inst.free_fmu_state();
            }
            let Some(state) = snapshot(*slot) else {
                return bad_argument(inst, "fmi2FreeFMUstate", "*FMUstate");
            };
            let status = inst.free_fmu_state();
            if status == Status::Ok {
                state.magic = 0;
                drop(Box::from_raw(*slot as *mut State));
                *slot = std::ptr::null_mut();
            }
            status
        })
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
    c: fmi2Component,
    FMUstate: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    unsafe {
        with_instance(c, "fmi2SerializedFMUstateSize", |inst| {
            match size.as_mut() {
                Some(size) => inst.serialized_size(snapshot(FMUstate).map(|s| &*s), size),
                None => bad_argument(inst, "fmi2SerializedFMUstateSize", "size"),
            }
        })
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SerializeFMUstate(
    c: fmi2Component,
    FMUstate: fmi2FMUstate,
    serializedState: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    unsafe {
        with_instance(c, "fmi2SerializeFMUstate", |inst| {
            match slice_out(serializedState as *mut u8, size) {
                Some(buffer) => inst.serialize(snapshot(FMUstate).map(|s| &*s), buffer),
                None => bad_argument(inst, "fmi2SerializeFMUstate", "serializedState"),
            }
        })
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
    c: fmi2Component,
    serializedState: *const fmi2Byte,
    size: usize,
    FMUstate: *mut fmi2FMUstate,
) -> fmi2Status {
    unsafe {
        with_instance(c, "fmi2DeSerializeFMUstate", |inst| {
            let (Some(bytes), Some(slot)) = (
                slice_in(serializedState as *const u8, size),
                FMUstate.as_mut(),
            ) else {
                return bad_argument(inst, "fmi2DeSerializeFMUstate", "serializedState/FMUstate");
            };
            let (status, created) = inst.deserialize(bytes);
            if let Some(boxed) = created {
                match snapshot(*slot) {
                    // Overwrite a state the master passes back in.
                    Some(existing) => *existing = *boxed,
                    None => *slot = Box::into_raw(boxed) as fmi2FMUstate,
                }
            }
            status
        })
    }
}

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
    let _ = (
        vUnknown_ref,
        nUnknown,
        vKnown_ref,
        nKnown,
        dvKnown,
        dvUnknown,
    );
    unsafe {
        with_instance(c, "fmi2GetDirectionalDerivative", |inst| {
            inst.unsupported(
                "fmi2GetDirectionalDerivative",
                mask::DIRECTIONAL_DERIVATIVE,
                "the FMU declares providesDirectionalDerivative=\"false\"",
            )
        })
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    order: *const fmi2Integer,
    value: *const fmi2Real,
) -> fmi2Status {
    let _ = (vr, nvr, order, value);
    unsafe {
        with_instance(c, "fmi2SetRealInputDerivatives", |inst| {
            inst.unsupported(
                "fmi2SetRealInputDerivatives",
                mask::SET_REAL_INPUT_DERIVATIVES,
                "the FMU declares canInterpolateInputs=\"false\"; set input_shaft.acceleration \
                 and input_shaft.jerk, which extrapolate the input shaft inside the step",
            )
        })
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    order: *const fmi2Integer,
    value: *mut fmi2Real,
) -> fmi2Status {
    let _ = (vr, nvr, order, value);
    unsafe {
        with_instance(c, "fmi2GetRealOutputDerivatives", |inst| {
            inst.unsupported(
                "fmi2GetRealOutputDerivatives",
                mask::GET_REAL_OUTPUT_DERIVATIVES,
                "the FMU declares maxOutputDerivativeOrder=\"0\"",
            )
        })
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2DoStep(
    c: fmi2Component,
    currentCommunicationPoint: fmi2Real,
    communicationStepSize: fmi2Real,
    noSetFMUStatePriorToCurrentPoint: fmi2Boolean,
) -> fmi2Status {
    // Accepted and ignored: states are cheap values, nothing is freed early.
    let _ = noSetFMUStatePriorToCurrentPoint;
    unsafe {
        with_instance(c, "fmi2DoStep", |inst| {
            inst.do_step(currentCommunicationPoint, communicationStepSize)
        })
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2CancelStep(c: fmi2Component) -> fmi2Status {
    unsafe { with_instance(c, "fmi2CancelStep", |i| i.cancel_step()) }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Status,
) -> fmi2Status {
    unsafe {
        with_instance(c, "fmi2GetStatus", |inst| match value.as_mut() {
            Some(out) => {
                let mut status = Status::Ok;
                let result = inst.get_status(s, &mut status);
                if result == Status::Ok {
                    *out = status.to_fmi();
                }
                result
            }
            None => bad_argument(inst, "fmi2GetStatus", "value"),
        })
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Real,
) -> fmi2Status {
    unsafe {
        with_instance(c, "fmi2GetRealStatus", |inst| match value.as_mut() {
            Some(out) => inst.get_real_status(s, out),
            None => bad_argument(inst, "fmi2GetRealStatus", "value"),
        })
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetIntegerStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Integer,
) -> fmi2Status {
    let _ = value;
    unsafe { with_instance(c, "fmi2GetIntegerStatus", |inst| inst.get_integer_status(s)) }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetBooleanStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    unsafe {
        with_instance(c, "fmi2GetBooleanStatus", |inst| match value.as_mut() {
            Some(out) => {
                let mut flag = false;
                let result = inst.get_boolean_status(s, &mut flag);
                if result == Status::Ok {
                    *out = fmi2Boolean::from(flag);
                }
                result
            }
            None => bad_argument(inst, "fmi2GetBooleanStatus", "value"),
        })
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetStringStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2String,
) -> fmi2Status {
    unsafe {
        with_instance(c, "fmi2GetStringStatus", |inst| {
            if let Some(out) = value.as_mut() {
                *out = c"".as_ptr();
            }
            inst.get_string_status(s)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::{AtomicUsize, Ordering};

    static FATAL_LINES: AtomicUsize = AtomicUsize::new(0);

    /// A logger that counts `logStatusFatal` lines. FMI's logger is variadic; the FMU always
    /// passes one `const char*` after its "%s" format, which a sixth fixed argument receives on
    /// the x86-64 and AArch64 Linux ABIs (as in tests/fmi_abi.rs).
    extern "C" fn count_fatal(
        _env: sys::fmi2ComponentEnvironment,
        _instance: fmi2String,
        status: fmi2Status,
        _category: fmi2String,
        _format: fmi2String,
        _text: *const std::ffi::c_char,
    ) {
        if status == sys::fmi2Status_fmi2Fatal {
            FATAL_LINES.fetch_add(1, Ordering::SeqCst);
        }
    }

    type Fixed = extern "C" fn(
        sys::fmi2ComponentEnvironment,
        fmi2String,
        fmi2Status,
        fmi2String,
        fmi2String,
        *const std::ffi::c_char,
    );

    /// Callbacks with `logger` (one fixed argument for the variadic text, see `count_fatal`)
    /// and the environment pointer `environment`, no memory functions.
    fn callbacks(logger: Fixed, environment: *mut std::ffi::c_void) -> fmi2CallbackFunctions {
        fmi2CallbackFunctions {
            // SAFETY: see `count_fatal`: the FMU passes exactly one text argument, which the
            // sixth fixed parameter receives on the supported ABIs.
            logger: Some(unsafe {
                std::mem::transmute::<
                    Fixed,
                    unsafe extern "C" fn(
                        sys::fmi2ComponentEnvironment,
                        fmi2String,
                        fmi2Status,
                        fmi2String,
                        fmi2String,
                        ...
                    ),
                >(logger)
            }),
            allocateMemory: None,
            freeMemory: None,
            stepFinished: None,
            componentEnvironment: environment,
        }
    }

    /// No panic crosses the C boundary: a panic inside the body of an exported function is
    /// caught by the shared wrapper every export uses, logged under logStatusFatal, and
    /// returned as fmi2Fatal; the instance is then Fatal (only free is useful) and the process
    /// lives on.
    #[test]
    fn a_panic_inside_an_export_is_caught_and_becomes_fatal() {
        let functions = callbacks(count_fatal as Fixed, std::ptr::null_mut());
        let guid = std::ffi::CString::new(variables::guid()).unwrap();
        // SAFETY: valid arguments per FMI 2.0.
        let c = unsafe {
            fmi2Instantiate(
                c"panic-test".as_ptr(),
                sys::fmi2Type_fmi2CoSimulation,
                guid.as_ptr(),
                std::ptr::null(),
                &functions,
                0,
                0,
            )
        };
        assert!(!c.is_null());
        let before = FATAL_LINES.load(Ordering::SeqCst);
        let hook = std::panic::take_hook();
        std::panic::set_hook(Box::new(|_| {}));
        // SAFETY: `c` is a live instance.
        let status = unsafe { with_instance(c, "fmi2Test", |_| panic!("injected fault")) };
        std::panic::set_hook(hook);
        assert_eq!(status, sys::fmi2Status_fmi2Fatal);
        assert_eq!(FATAL_LINES.load(Ordering::SeqCst), before + 1);
        // The instance is Fatal now: a call that its earlier state (Instantiated) allowed is
        // refused, freeing works.
        // SAFETY: `c` is still a valid pointer (Fatal instances are freed by the master).
        let setup = unsafe { fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0) };
        assert_eq!(setup, sys::fmi2Status_fmi2Error);
        unsafe { fmi2FreeInstance(c) };
    }

    /// (status, category, text) of every message, collected through `componentEnvironment`.
    type Lines = std::sync::Mutex<Vec<(fmi2Status, String, String)>>;

    /// A logger that records into the [`Lines`] behind the environment pointer (same ABI
    /// reasoning as `count_fatal`).
    extern "C" fn record(
        env: sys::fmi2ComponentEnvironment,
        _instance: fmi2String,
        status: fmi2Status,
        category: fmi2String,
        _format: fmi2String,
        text: *const std::ffi::c_char,
    ) {
        // SAFETY: the test passes a `Lines` that outlives the call; category and text are
        // NUL-terminated strings from the FMU's logger.
        let (lines, category, text) = unsafe {
            (
                &*(env as *const Lines),
                CStr::from_ptr(category).to_string_lossy().into_owned(),
                CStr::from_ptr(text).to_string_lossy().into_owned(),
            )
        };
        if let Ok(mut lines) = lines.lock() {
            lines.push((status, category, text));
        }
    }

    /// fmi2Instantiate has no instance to put into the Fatal state: a panic in its body is
    /// caught by the wrapper `fmi2Instantiate` runs its body in, reported as one
    /// logStatusFatal line naming the function and the panic message through the master's
    /// logger, and gives NULL (the process lives on).
    #[test]
    fn a_panic_inside_instantiate_is_logged_and_gives_null() {
        let lines: Lines = std::sync::Mutex::new(Vec::new());
        let functions = callbacks(
            record as Fixed,
            &lines as *const Lines as *mut std::ffi::c_void,
        );
        let c = instantiate_guarded(Some(&functions), Some("instantiate-panic"), || {
            panic!("injected fault in instantiate")
        });
        assert!(c.is_null());
        let lines = lines.lock().map(|l| l.clone()).unwrap_or_default();
        assert_eq!(
            lines,
            [(
                sys::fmi2Status_fmi2Fatal,
                "logStatusFatal".to_string(),
                "fmi2Instantiate: internal error (panic: injected fault in instantiate); no \
                 instance was created"
                    .to_string()
            )]
        );
        // Without callbacks there is no one to tell, and still no crash.
        let c = instantiate_guarded(None, None, || panic!("unheard"));
        assert!(c.is_null());
    }
}
