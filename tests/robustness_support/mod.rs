//! Shared harness of the robustness tests (`tests/robustness_*.rs`): one FMU instance driven
//! through the exported `extern "C"` functions, as a master would drive the shared library,
//! with a C-ABI logger callback that records every message.
#![allow(dead_code)]

use std::ffi::{c_char, c_void, CStr, CString};
use std::path::{Path, PathBuf};
use std::ptr::{null, null_mut};
use std::sync::Mutex;

use idle_rattle::fmi2::ffi::*;
use idle_rattle::fmi2::types::*;
use idle_rattle::fmi2::variables::{self, Causality, VarType};
use idle_rattle::simulation::Inputs;

pub const OK: fmi2Status = fmi2Status_fmi2OK;
pub const WARNING: fmi2Status = fmi2Status_fmi2Warning;
pub const DISCARD: fmi2Status = fmi2Status_fmi2Discard;
pub const ERROR: fmi2Status = fmi2Status_fmi2Error;
pub const FATAL: fmi2Status = fmi2Status_fmi2Fatal;

/// One message received by the logger.
#[derive(Debug, Clone)]
pub struct Message {
    pub instance: String,
    pub status: fmi2Status,
    pub category: String,
    pub format: String,
    pub text: String,
}

#[derive(Default)]
pub struct Recorder {
    pub messages: Mutex<Vec<Message>>,
}

unsafe fn c_text(p: *const c_char) -> String {
    if p.is_null() {
        "<NULL>".into()
    } else {
        unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
    }
}

/// The recording logger. FMI's logger is variadic; Rust cannot define a variadic function,
/// so this takes the one `const char*` vararg the FMU passes after its "%s" format as a sixth
/// fixed argument (on the x86-64 System V and AArch64 Linux ABIs the first six integer or
/// pointer arguments travel in the same registers either way). The format is recorded, and
/// the tests check it is always "%s".
extern "C" fn record(
    env: fmi2ComponentEnvironment,
    instance: fmi2String,
    status: fmi2Status,
    category: fmi2String,
    format: fmi2String,
    arg: *const c_char,
) {
    let Some(recorder) = (unsafe { (env as *const Recorder).as_ref() }) else {
        return;
    };
    let message = unsafe {
        Message {
            instance: c_text(instance),
            status,
            category: c_text(category),
            format: c_text(format),
            text: c_text(arg),
        }
    };
    if let Ok(mut m) = recorder.messages.lock() {
        m.push(message);
    }
}

type FixedLogger = extern "C" fn(
    fmi2ComponentEnvironment,
    fmi2String,
    fmi2Status,
    fmi2String,
    fmi2String,
    *const c_char,
);

pub fn recording_logger() -> fmi2CallbackLogger {
    // SAFETY: see `record`.
    Some(unsafe {
        std::mem::transmute::<
            FixedLogger,
            unsafe extern "C" fn(
                fmi2ComponentEnvironment,
                fmi2String,
                fmi2Status,
                fmi2String,
                fmi2String,
                ...
            ),
        >(record as FixedLogger)
    })
}

pub fn repo_resources() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("resources")
}

/// `file://` URI of a directory, percent-encoding everything but unreserved characters and '/'.
pub fn file_uri(dir: &Path) -> String {
    let mut s = String::from("file://");
    for b in dir.to_string_lossy().as_bytes() {
        if b.is_ascii_alphanumeric() || b"/-._~".contains(b) {
            s.push(*b as char);
        } else {
            s.push_str(&format!("%{b:02X}"));
        }
    }
    s
}

pub fn vr(name: &str) -> fmi2ValueReference {
    variables::by_name(name)
        .map(|v| v.value_reference)
        .unwrap_or_else(|| panic!("no variable {name}"))
}

/// Value references of the five inputs, in [`Fmu::set_inputs`] order.
pub fn input_vrs() -> [fmi2ValueReference; 5] {
    [
        vr("input_shaft.angle"),
        vr("input_shaft.speed"),
        vr("input_shaft.acceleration"),
        vr("input_shaft.jerk"),
        vr("oil_temperature"),
    ]
}

/// An instance with its recorder and callback struct.
pub struct Fmu {
    pub c: fmi2Component,
    pub recorder: Box<Recorder>,
    _functions: Box<fmi2CallbackFunctions>,
    /// [`input_vrs`], looked up once (the lookup by name allocates).
    inputs: [fmi2ValueReference; 5],
}

impl Fmu {
    /// Instantiate with the repository's resources directory; `logging_on` switches the debug
    /// categories (logAll, logSolver, logEvents) on.
    pub fn new(name: &str, logging_on: bool) -> Self {
        let recorder = Box::new(Recorder::default());
        let functions = Box::new(fmi2CallbackFunctions {
            logger: recording_logger(),
            allocateMemory: None,
            freeMemory: None,
            stepFinished: None,
            componentEnvironment: &*recorder as *const Recorder as *mut c_void,
        });
        let name = CString::new(name).unwrap();
        let guid = CString::new(variables::guid()).unwrap();
        let location = CString::new(file_uri(&repo_resources())).unwrap();
        let c = unsafe {
            fmi2Instantiate(
                name.as_ptr(),
                fmi2Type_fmi2CoSimulation,
                guid.as_ptr(),
                location.as_ptr(),
                &*functions,
                fmi2False,
                if logging_on { fmi2True } else { fmi2False },
            )
        };
        assert!(!c.is_null(), "fmi2Instantiate failed: {:?}", recorder);
        Self {
            c,
            recorder,
            _functions: functions,
            inputs: input_vrs(),
        }
    }

    /// Only the given debug categories on (the status categories stay on).
    pub fn debug_categories(&self, categories: &[&str]) {
        let owned: Vec<CString> = categories
            .iter()
            .map(|c| CString::new(*c).unwrap())
            .collect();
        let ptrs: Vec<*const c_char> = owned.iter().map(|c| c.as_ptr()).collect();
        let s = unsafe { fmi2SetDebugLogging(self.c, fmi2True, ptrs.len(), ptrs.as_ptr()) };
        assert_eq!(s, OK, "{:?}", self.messages());
    }

    pub fn messages(&self) -> Vec<Message> {
        self.recorder.messages.lock().unwrap().clone()
    }

    pub fn clear(&self) {
        self.recorder.messages.lock().unwrap().clear();
    }

    /// Messages with this status and category.
    pub fn messages_with(&self, status: fmi2Status, category: &str) -> Vec<String> {
        self.messages()
            .into_iter()
            .filter(|m| m.status == status && m.category == category)
            .map(|m| m.text)
            .collect()
    }

    pub fn set_real(&self, name: &str, value: f64) -> fmi2Status {
        unsafe { fmi2SetReal(self.c, &vr(name), 1, &value) }
    }

    pub fn set_string(&self, name: &str, value: &str) -> fmi2Status {
        let v = CString::new(value).unwrap();
        let p = v.as_ptr();
        unsafe { fmi2SetString(self.c, &vr(name), 1, &p) }
    }

    pub fn get_real(&self, name: &str) -> f64 {
        let mut v = f64::NAN;
        let s = unsafe { fmi2GetReal(self.c, &vr(name), 1, &mut v) };
        assert_eq!(s, OK, "fmi2GetReal({name}): {:?}", self.messages());
        v
    }

    pub fn get_boolean(&self, name: &str) -> bool {
        let mut v = -1;
        let s = unsafe { fmi2GetBoolean(self.c, &vr(name), 1, &mut v) };
        assert_eq!(s, OK, "fmi2GetBoolean({name}): {:?}", self.messages());
        v != 0
    }

    /// Set the five inputs (angle, speed, acceleration, jerk, oil temperature).
    pub fn set_inputs(&self, inputs: &Inputs) -> fmi2Status {
        let vrs = self.inputs;
        let values = [
            inputs.angle,
            inputs.speed,
            inputs.acceleration,
            inputs.jerk,
            inputs.oil_temperature,
        ];
        unsafe { fmi2SetReal(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
    }

    /// setupExperiment(start), the inputs, enter and exit initialisation mode.
    pub fn init(&self, start: f64, inputs: &Inputs) -> fmi2Status {
        unsafe {
            let s = fmi2SetupExperiment(self.c, fmi2False, 0.0, start, fmi2False, 0.0);
            if s != OK {
                return s;
            }
            let s = fmi2EnterInitializationMode(self.c);
            if s != OK {
                return s;
            }
            let s = self.set_inputs(inputs);
            if s != OK {
                return s;
            }
            fmi2ExitInitializationMode(self.c)
        }
    }

    /// Set `inputs` and step from `t` by `h`.
    pub fn step(&self, t: f64, h: f64, inputs: &Inputs) -> fmi2Status {
        let s = self.set_inputs(inputs);
        if s != OK {
            return s;
        }
        unsafe { fmi2DoStep(self.c, t, h, fmi2False) }
    }

    pub fn last_successful_time(&self) -> f64 {
        let mut t = f64::NAN;
        let s = unsafe { fmi2GetRealStatus(self.c, fmi2StatusKind_fmi2LastSuccessfulTime, &mut t) };
        assert_eq!(s, OK, "{:?}", self.messages());
        t
    }

    pub fn get_state(&self) -> fmi2FMUstate {
        let mut state: fmi2FMUstate = null_mut();
        let s = unsafe { fmi2GetFMUstate(self.c, &mut state) };
        assert_eq!(s, OK, "{:?}", self.messages());
        state
    }

    pub fn set_state(&self, state: fmi2FMUstate) {
        let s = unsafe { fmi2SetFMUstate(self.c, state) };
        assert_eq!(s, OK, "{:?}", self.messages());
    }

    pub fn free_state(&self, mut state: fmi2FMUstate) {
        let s = unsafe { fmi2FreeFMUstate(self.c, &mut state) };
        assert_eq!(s, OK, "{:?}", self.messages());
    }

    /// Every Real, Integer and Boolean output as (name, value as f64).
    pub fn outputs(&self) -> Vec<(String, f64)> {
        let mut out = Vec::new();
        for v in variables::VARIABLES
            .iter()
            .filter(|v| v.causality == Causality::Output)
        {
            let value = unsafe {
                match v.var_type {
                    VarType::Real => {
                        let mut x = 0.0;
                        assert_eq!(fmi2GetReal(self.c, &v.value_reference, 1, &mut x), OK);
                        x
                    }
                    VarType::Integer => {
                        let mut x = 0;
                        assert_eq!(fmi2GetInteger(self.c, &v.value_reference, 1, &mut x), OK);
                        f64::from(x)
                    }
                    VarType::Boolean => {
                        let mut x = 0;
                        assert_eq!(fmi2GetBoolean(self.c, &v.value_reference, 1, &mut x), OK);
                        f64::from(x)
                    }
                    _ => continue,
                }
            };
            out.push((v.full_name(), value));
        }
        out
    }
}

impl Drop for Fmu {
    fn drop(&mut self) {
        unsafe { fmi2FreeInstance(self.c) };
    }
}

impl std::fmt::Debug for Recorder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.messages.lock() {
            Ok(m) => write!(f, "{:?}", *m),
            Err(_) => write!(f, "<poisoned>"),
        }
    }
}

/// A NUL-free C string pointer that stays valid for the program (test helper).
pub fn leak_c(text: &str) -> *const c_char {
    CString::new(text).unwrap().into_raw()
}

/// NULL as an `fmi2String`.
pub const NULL_STRING: fmi2String = null();
