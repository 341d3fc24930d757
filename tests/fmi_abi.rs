//! The FMI 2.0 ABI of the IdleRattle FMU, exercised by calling the exported `extern "C"`
//! functions directly (as a master would through the shared library), with a C-ABI logger
//! callback that records every message.
//!
//! Run: `cargo test --test fmi_abi`.

use std::ffi::{c_void, CStr, CString};
use std::ptr::{null, null_mut};

use idle_rattle::fmi2::ffi::*;
use idle_rattle::fmi2::types::*;
use idle_rattle::fmi2::variables::{self, Causality, Start, VarType};
use idle_rattle::simulation::{Config, Inputs, Simulation};
use idle_rattle::transmission::{PetrovForm, TransmissionDef};

// ---------------------------------------------------------------------------------------
// Harness
// ---------------------------------------------------------------------------------------

// The recorder, the C-ABI logger and the small helpers are shared with the robustness tests.
mod robustness_support;
use robustness_support::{
    file_uri, recording_logger, repo_resources, vr, Message, Recorder, DISCARD, ERROR, OK, WARNING,
};

/// An instance with its recorder and callback struct (kept alive for the instance's life,
/// although the FMU copies what it needs).
struct Fmu {
    c: fmi2Component,
    recorder: Box<Recorder>,
    _functions: Box<fmi2CallbackFunctions>,
    /// Input-shaft kinematics used by `step`: angle = speed (t - start), consistent with the
    /// start value angle = 0 at the start time.
    start: std::cell::Cell<f64>,
    speed: f64,
}

impl Fmu {
    fn with(
        name: &str,
        guid: &str,
        resources: Option<&str>,
        logging_on: bool,
    ) -> (Option<Self>, Box<Recorder>) {
        let recorder = Box::new(Recorder::default());
        let functions = Box::new(fmi2CallbackFunctions {
            logger: recording_logger(),
            allocateMemory: None,
            freeMemory: None,
            stepFinished: None,
            componentEnvironment: &*recorder as *const Recorder as *mut c_void,
        });
        let name = CString::new(name).unwrap();
        let guid = CString::new(guid).unwrap();
        let location = resources.map(|r| CString::new(r).unwrap());
        let c = unsafe {
            fmi2Instantiate(
                name.as_ptr(),
                fmi2Type_fmi2CoSimulation,
                guid.as_ptr(),
                location.as_ref().map_or(null(), |l| l.as_ptr()),
                &*functions,
                fmi2False,
                if logging_on { fmi2True } else { fmi2False },
            )
        };
        // The FMU must have copied the callbacks: wipe the struct it was given (kept
        // allocated, so a non-copying FMU would read NULLs, not freed memory).
        let mut functions = functions;
        *functions = fmi2CallbackFunctions {
            logger: None,
            allocateMemory: None,
            freeMemory: None,
            stepFinished: None,
            componentEnvironment: null_mut(),
        };
        if c.is_null() {
            (None, recorder)
        } else {
            (
                Some(Self {
                    c,
                    recorder,
                    _functions: functions,
                    start: std::cell::Cell::new(0.0),
                    speed: variables::IDLE_SPEED_RAD_S,
                }),
                Box::new(Recorder::default()),
            )
        }
    }

    fn new(name: &str) -> Self {
        let uri = file_uri(&repo_resources());
        Self::with(name, &variables::guid(), Some(&uri), false)
            .0
            .expect("instantiate")
    }

    fn messages(&self) -> Vec<Message> {
        self.recorder.messages.lock().unwrap().clone()
    }

    fn clear(&self) {
        self.recorder.messages.lock().unwrap().clear();
    }

    fn logged(&self, needle: &str) -> bool {
        self.messages().iter().any(|m| m.text.contains(needle))
    }

    fn set_real(&self, name: &str, value: f64) -> fmi2Status {
        unsafe { fmi2SetReal(self.c, &vr(name), 1, &value) }
    }

    fn get_real(&self, name: &str) -> (fmi2Status, f64) {
        let mut v = f64::NAN;
        let s = unsafe { fmi2GetReal(self.c, &vr(name), 1, &mut v) };
        (s, v)
    }

    fn set_integer(&self, name: &str, value: i32) -> fmi2Status {
        unsafe { fmi2SetInteger(self.c, &vr(name), 1, &value) }
    }

    fn set_string(&self, name: &str, value: &str) -> fmi2Status {
        let v = CString::new(value).unwrap();
        let p = v.as_ptr();
        unsafe { fmi2SetString(self.c, &vr(name), 1, &p) }
    }

    fn init(&self, start: f64) -> fmi2Status {
        self.start.set(start);
        unsafe {
            let s = fmi2SetupExperiment(self.c, fmi2False, 0.0, start, fmi2False, 0.0);
            if s != OK {
                return s;
            }
            let s = fmi2EnterInitializationMode(self.c);
            if s != OK {
                return s;
            }
            fmi2ExitInitializationMode(self.c)
        }
    }

    /// One doStep from `t` with consistent input kinematics (constant speed).
    fn step(&self, t: f64, h: f64) -> fmi2Status {
        let angle = self.speed * (t - self.start.get());
        let vrs = [vr("input_shaft.angle"), vr("input_shaft.speed")];
        let values = [angle, self.speed];
        unsafe {
            let s = fmi2SetReal(self.c, vrs.as_ptr(), 2, values.as_ptr());
            if s != OK {
                return s;
            }
            fmi2DoStep(self.c, t, h, fmi2True)
        }
    }

    /// Every Real, Integer and Boolean output, as f64 bit patterns (for exact comparison).
    fn outputs(&self) -> Vec<(String, u64)> {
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
                        x.to_bits()
                    }
                    VarType::Integer => {
                        let mut x = 0;
                        assert_eq!(fmi2GetInteger(self.c, &v.value_reference, 1, &mut x), OK);
                        x as u64
                    }
                    VarType::Boolean => {
                        let mut x = 0;
                        assert_eq!(fmi2GetBoolean(self.c, &v.value_reference, 1, &mut x), OK);
                        x as u64
                    }
                    _ => unreachable!(),
                }
            };
            out.push((v.full_name(), value));
        }
        out
    }

    /// Initialise at 0 and take `n` steps of `h`; returns the outputs after each step.
    fn run(&self, n: usize, h: f64) -> Vec<Vec<(String, u64)>> {
        assert_eq!(self.init(0.0), OK, "{:?}", self.messages());
        (0..n)
            .map(|k| {
                assert_eq!(self.step(k as f64 * h, h), OK, "{:?}", self.messages());
                self.outputs()
            })
            .collect()
    }
}

impl Drop for Fmu {
    fn drop(&mut self) {
        unsafe { fmi2FreeInstance(self.c) };
    }
}

/// A named call sequence that ends in an illegal call.
type Case = (&'static str, fn(&Fmu) -> fmi2Status);

fn assert_illegal(fmu: &Fmu, status: fmi2Status, what: &str) {
    assert_eq!(status, ERROR, "{what}: expected fmi2Error");
    assert!(
        fmu.logged("illegal call sequence"),
        "{what}: no 'illegal call sequence' in {:?}",
        fmu.messages()
    );
    fmu.clear();
}

// ---------------------------------------------------------------------------------------
// Types and exports
// ---------------------------------------------------------------------------------------

/// The FMI 2.0 standard's common and co-simulation function sets (section 2.1 and 4.2 of the
/// standard), written out independently of the library's list.
const STANDARD_FUNCTIONS: [&str; 34] = [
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

/// The library's list of exported functions is the standard's. That the packaged binary
/// exports exactly this list is checked on the binary that is in the FMU, by
/// `fmu-build/tests/packaged_fmu.rs` (and by fmu-build when it packages).
#[test]
fn export_list_is_exactly_the_fmi2_functions() {
    let mut listed: Vec<&str> = EXPORTED_FUNCTIONS.to_vec();
    let mut standard: Vec<&str> = STANDARD_FUNCTIONS.to_vec();
    listed.sort();
    standard.sort();
    assert_eq!(listed, standard, "library list differs from the standard's");
}

#[test]
fn c_types_match_fmi_sys_bindings() {
    use fmi_sys::fmi2 as sys;
    use std::mem::{align_of, offset_of, size_of};
    assert_eq!(
        size_of::<fmi2CallbackFunctions>(),
        size_of::<sys::fmi2CallbackFunctions>()
    );
    assert_eq!(
        align_of::<fmi2CallbackFunctions>(),
        align_of::<sys::fmi2CallbackFunctions>()
    );
    assert_eq!(
        [
            offset_of!(fmi2CallbackFunctions, logger),
            offset_of!(fmi2CallbackFunctions, allocateMemory),
            offset_of!(fmi2CallbackFunctions, freeMemory),
            offset_of!(fmi2CallbackFunctions, stepFinished),
            offset_of!(fmi2CallbackFunctions, componentEnvironment),
        ],
        [
            offset_of!(sys::fmi2CallbackFunctions, logger),
            offset_of!(sys::fmi2CallbackFunctions, allocateMemory),
            offset_of!(sys::fmi2CallbackFunctions, freeMemory),
            offset_of!(sys::fmi2CallbackFunctions, stepFinished),
            offset_of!(sys::fmi2CallbackFunctions, componentEnvironment),
        ]
    );
    assert_eq!(size_of::<fmi2Boolean>(), size_of::<sys::fmi2Boolean>());
    assert_eq!(
        size_of::<fmi2ValueReference>(),
        size_of::<sys::fmi2ValueReference>()
    );
    assert_eq!(
        [
            fmi2Status_fmi2OK,
            fmi2Status_fmi2Warning,
            fmi2Status_fmi2Discard,
            fmi2Status_fmi2Error,
            fmi2Status_fmi2Fatal,
            fmi2Status_fmi2Pending
        ],
        [
            sys::fmi2Status_fmi2OK,
            sys::fmi2Status_fmi2Warning,
            sys::fmi2Status_fmi2Discard,
            sys::fmi2Status_fmi2Error,
            sys::fmi2Status_fmi2Fatal,
            sys::fmi2Status_fmi2Pending
        ]
    );
    assert_eq!(
        [
            fmi2StatusKind_fmi2DoStepStatus,
            fmi2StatusKind_fmi2PendingStatus,
            fmi2StatusKind_fmi2LastSuccessfulTime,
            fmi2StatusKind_fmi2Terminated
        ],
        [
            sys::fmi2StatusKind_fmi2DoStepStatus,
            sys::fmi2StatusKind_fmi2PendingStatus,
            sys::fmi2StatusKind_fmi2LastSuccessfulTime,
            sys::fmi2StatusKind_fmi2Terminated
        ]
    );
    assert_eq!(fmi2Type_fmi2CoSimulation, sys::fmi2Type_fmi2CoSimulation);
    let platform = unsafe { CStr::from_ptr(fmi2GetTypesPlatform()) };
    assert_eq!(platform.to_bytes_with_nul(), sys::fmi2TypesPlatform);
    let version = unsafe { CStr::from_ptr(fmi2GetVersion()) };
    assert_eq!(version.to_bytes_with_nul(), sys::fmi2Version);
}

// ---------------------------------------------------------------------------------------
// Instantiation
// ---------------------------------------------------------------------------------------

#[test]
fn instantiate_checks_guid_type_and_name() {
    let uri = file_uri(&repo_resources());
    let (fmu, rec) = Fmu::with(
        "wrong",
        "{00000000-0000-0000-0000-000000000000}",
        Some(&uri),
        false,
    );
    assert!(fmu.is_none(), "wrong GUID must give NULL");
    let msgs = rec.messages.lock().unwrap().clone();
    assert!(
        msgs.iter().any(|m| m.text.contains("GUID mismatch")
            && m.status == ERROR
            && m.category == "logStatusError"),
        "{msgs:?}"
    );

    // Model exchange is not offered.
    let recorder = Recorder::default();
    let functions = fmi2CallbackFunctions {
        logger: recording_logger(),
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: &recorder as *const Recorder as *mut c_void,
    };
    let guid = CString::new(variables::guid()).unwrap();
    let c = unsafe {
        fmi2Instantiate(
            c"me".as_ptr(),
            fmi2Type_fmi2ModelExchange,
            guid.as_ptr(),
            null(),
            &functions,
            0,
            0,
        )
    };
    assert!(c.is_null());
    // NULL name, NULL GUID, NULL callbacks.
    let c = unsafe {
        fmi2Instantiate(
            null(),
            fmi2Type_fmi2CoSimulation,
            guid.as_ptr(),
            null(),
            &functions,
            0,
            0,
        )
    };
    assert!(c.is_null());
    let c = unsafe {
        fmi2Instantiate(
            c"x".as_ptr(),
            fmi2Type_fmi2CoSimulation,
            null(),
            null(),
            &functions,
            0,
            0,
        )
    };
    assert!(c.is_null());
    let c = unsafe {
        fmi2Instantiate(
            c"x".as_ptr(),
            fmi2Type_fmi2CoSimulation,
            guid.as_ptr(),
            null(),
            null(),
            0,
            0,
        )
    };
    assert!(c.is_null());
    let texts: Vec<String> = recorder
        .messages
        .lock()
        .unwrap()
        .iter()
        .map(|m| m.text.clone())
        .collect();
    assert!(
        texts.iter().any(|t| t.contains("fmi2CoSimulation")),
        "{texts:?}"
    );
    assert!(
        texts.iter().any(|t| t.contains("instanceName")),
        "{texts:?}"
    );
    assert!(
        texts.iter().any(|t| t.contains("fmuGUID is NULL")),
        "{texts:?}"
    );

    // A GUID or a resource location whose bytes are not UTF-8 is said to be so (both once
    // read "is NULL" / "no fmuResourceLocation given").
    recorder.messages.lock().unwrap().clear();
    let c = unsafe {
        fmi2Instantiate(
            c"x".as_ptr(),
            fmi2Type_fmi2CoSimulation,
            c"\xff\xfe".as_ptr(),
            null(),
            &functions,
            0,
            0,
        )
    };
    assert!(c.is_null());
    let expected_guid = guid.to_str().unwrap();
    let texts_of = |r: &Recorder| -> Vec<String> {
        r.messages
            .lock()
            .unwrap()
            .iter()
            .map(|m| m.text.clone())
            .collect()
    };
    let texts = texts_of(&recorder);
    assert!(
        texts
            .iter()
            .any(|t| t.contains("fmuGUID is not UTF-8") && t.contains(expected_guid)),
        "{texts:?}"
    );
    let c = unsafe {
        fmi2Instantiate(
            c"x".as_ptr(),
            fmi2Type_fmi2CoSimulation,
            guid.as_ptr(),
            c"file:///tmp/\xff".as_ptr(),
            &functions,
            0,
            0,
        )
    };
    assert!(!c.is_null());
    let texts = texts_of(&recorder);
    assert!(
        texts
            .iter()
            .any(|t| t.contains("fmuResourceLocation is not UTF-8")),
        "{texts:?}"
    );
    unsafe { fmi2FreeInstance(c) };

    // The instance name is copied: messages carry it after the caller's string is gone.
    let fmu = Fmu::new("copied name");
    assert_eq!(fmu.set_real("wheel[1].speed", 1.0), ERROR);
    let messages = fmu.messages();
    assert!(
        messages.iter().any(|m| m.status == ERROR)
            && messages.iter().all(|m| m.instance == "copied name"),
        "{messages:?}"
    );
}

#[test]
fn resource_location_forms_and_percent_decoding() {
    // A resources directory whose path has spaces, '%' and '{', holding a transmission file
    // whose name has a space.
    let base = std::env::temp_dir().join(format!("idle rattle {}%20 % {{x}}", std::process::id()));
    let resources = base.join("resources");
    std::fs::create_dir_all(&resources).unwrap();
    std::fs::copy(
        repo_resources().join("reference-transaxle.toml"),
        resources.join("my gearbox.toml"),
    )
    .unwrap();
    let encoded = file_uri(&resources);
    assert!(encoded.starts_with("file:///") && encoded.contains("%25") && encoded.contains("%20"));
    let localhost = encoded.replacen("file://", "file://localhost", 1);
    let single_slash = encoded.replacen("file:///", "file:/", 1);
    for uri in [encoded.clone(), localhost, single_slash] {
        let (fmu, rec) = Fmu::with("res", &variables::guid(), Some(&uri), false);
        let fmu = fmu.unwrap_or_else(|| panic!("{uri}: {:?}", rec.messages.lock().unwrap()));
        assert_eq!(fmu.set_string("transmission_file", "my gearbox.toml"), OK);
        assert_eq!(fmu.init(0.0), OK, "{uri}: {:?}", fmu.messages());
    }
    std::fs::remove_dir_all(&base).ok();
}

/// A resources directory that is not there, or has no reference-transaxle.toml, is said so:
/// at fmi2Instantiate (a directory that does not exist) and at fmi2ExitInitializationMode
/// (Warning: the compiled-in copy of the reference transaxle runs, so an edited copy in the
/// extracted FMU would not be read). The shipped resources directory gives neither.
#[test]
fn a_resources_directory_without_the_reference_file_is_said_so() {
    let empty = std::env::temp_dir().join(format!("idle rattle empty {}", std::process::id()));
    std::fs::create_dir_all(&empty).unwrap();
    let missing = empty.join("no such dir");
    for (dir, exists) in [(&missing, false), (&empty, true)] {
        let uri = file_uri(dir);
        let (fmu, rec) = Fmu::with("fallback", &variables::guid(), Some(&uri), false);
        let fmu = fmu.unwrap_or_else(|| panic!("{uri}: {:?}", rec.messages.lock().unwrap()));
        assert_eq!(
            fmu.logged("which does not exist or is not a directory"),
            !exists,
            "{uri}: {:?}",
            fmu.messages()
        );
        assert_eq!(fmu.init(0.0), WARNING, "{uri}: {:?}", fmu.messages());
        let why = if exists {
            "has no such file"
        } else {
            "does not exist"
        };
        assert!(
            fmu.logged(&format!("{} {why}, so the compiled-in copy", dir.display())),
            "{uri}: {:?}",
            fmu.messages()
        );
        assert_eq!(fmu.get_real("mesh[1].effective_backlash"), (OK, 150e-6));
    }
    let shipped = Fmu::new("shipped");
    assert_eq!(shipped.init(0.0), OK, "{:?}", shipped.messages());
    assert!(!shipped.logged("compiled-in"), "{:?}", shipped.messages());
    std::fs::remove_dir_all(&empty).ok();
}

// ---------------------------------------------------------------------------------------
// State machine
// ---------------------------------------------------------------------------------------

#[test]
fn illegal_call_sequences_return_error_and_log() {
    unsafe {
        let f = Fmu::new("seq");
        assert_illegal(&f, fmi2DoStep(f.c, 0.0, 1e-4, 1), "doStep in Instantiated");
        // After an error only reset/free/get are possible: enterInitializationMode is now
        // illegal too, and reset brings back a usable instance.
        assert_illegal(&f, fmi2EnterInitializationMode(f.c), "enterInit in Error");
        // A master that cleans up after an error with fmi2Terminate (libcosim does) is told
        // the error came earlier and what it may still call.
        assert_eq!(fmi2Terminate(f.c), ERROR);
        let expected =
            "fmi2Terminate: illegal call sequence (not allowed in state Error, which an \
                        earlier fmi2Error left: only fmi2Reset, fmi2FreeInstance, \
                        fmi2SetDebugLogging, the fmi2Get functions and the FMU-state functions \
                        (fmi2SetFMUstate to roll back) are allowed)";
        assert!(f.logged(expected), "{:?}", f.messages());
        f.clear();
        assert_eq!(fmi2Reset(f.c), OK);
        assert_eq!(fmi2EnterInitializationMode(f.c), OK);

        let cases: [Case; 9] = [
            ("exitInit in Instantiated", |f| {
                fmi2ExitInitializationMode(f.c)
            }),
            ("getReal in Instantiated", |f| {
                f.get_real("wheel[1].speed").0
            }),
            ("terminate in Instantiated", |f| fmi2Terminate(f.c)),
            ("enterInit twice", |f| {
                assert_eq!(fmi2EnterInitializationMode(f.c), OK);
                fmi2EnterInitializationMode(f.c)
            }),
            ("setupExperiment in InitializationMode", |f| {
                assert_eq!(fmi2EnterInitializationMode(f.c), OK);
                fmi2SetupExperiment(f.c, 0, 0.0, 0.0, 0, 0.0)
            }),
            ("cancelStep in StepComplete", |f| {
                assert_eq!(f.init(0.0), OK);
                fmi2CancelStep(f.c)
            }),
            ("exitInit in StepComplete", |f| {
                assert_eq!(f.init(0.0), OK);
                fmi2ExitInitializationMode(f.c)
            }),
            ("doStep after terminate", |f| {
                assert_eq!(f.init(0.0), OK);
                assert_eq!(fmi2Terminate(f.c), OK);
                fmi2DoStep(f.c, 0.0, 1e-4, 1)
            }),
            ("setReal after terminate", |f| {
                assert_eq!(f.init(0.0), OK);
                assert_eq!(fmi2Terminate(f.c), OK);
                f.set_real("oil_temperature", 40.0)
            }),
        ];
        for (what, case) in cases {
            let f = Fmu::new(what);
            let status = case(&f);
            assert_illegal(&f, status, what);
        }
    }
}

#[test]
fn fixed_parameters_only_before_initialisation_inputs_always() {
    let f = Fmu::new("fixed");
    assert_eq!(f.set_real("solver.tolerance", 2e-9), OK, "Instantiated");
    unsafe { assert_eq!(fmi2EnterInitializationMode(f.c), OK) };
    assert_eq!(
        f.set_real("solver.tolerance", 3e-9),
        OK,
        "InitializationMode"
    );
    unsafe { assert_eq!(fmi2ExitInitializationMode(f.c), OK) };
    assert_eq!(f.get_real("solver.tolerance"), (OK, 3e-9));
    assert_eq!(
        f.set_real("oil_temperature", 45.0),
        OK,
        "input in StepComplete"
    );
    assert_eq!(f.set_real("solver.tolerance", 4e-9), ERROR);
    assert!(f.logged("fixed parameter"), "{:?}", f.messages());
    // Outputs and calculated parameters can never be set.
    let g = Fmu::new("outputs");
    assert_eq!(g.set_real("eigen.frequency[1]", 1.0), ERROR);
    assert!(g.logged("calculatedParameter"), "{:?}", g.messages());
}

#[test]
fn unknown_value_reference_and_wrong_type_are_errors() {
    let f = Fmu::new("vr");
    assert_eq!(f.init(0.0), OK);
    let bad = variables::VARIABLE_COUNT as u32 + 7;
    let mut x = 0.0;
    assert_eq!(unsafe { fmi2GetReal(f.c, &bad, 1, &mut x) }, ERROR);
    assert!(
        f.logged(&format!("unknown value reference {bad}")),
        "{:?}",
        f.messages()
    );

    let f = Fmu::new("vr2");
    assert_eq!(unsafe { fmi2SetReal(f.c, &bad, 1, &1.0) }, ERROR);
    assert!(f.logged("unknown value reference"));

    // A Real getter on an Integer variable.
    let f = Fmu::new("vr3");
    assert_eq!(f.init(0.0), OK);
    assert_eq!(f.get_real("mesh[1].impacts").0, ERROR);
    assert!(f.logged("of type Integer"), "{:?}", f.messages());
}

#[test]
fn null_pointers_are_errors_not_crashes() {
    unsafe {
        let n = null_mut();
        assert_eq!(fmi2DoStep(n, 0.0, 1e-4, 0), ERROR);
        assert_eq!(fmi2GetReal(n, null(), 0, null_mut()), ERROR);
        assert_eq!(fmi2SetString(n, null(), 0, null()), ERROR);
        assert_eq!(fmi2Reset(n), ERROR);
        assert_eq!(fmi2GetFMUstate(n, null_mut()), ERROR);
        fmi2FreeInstance(n);

        let f = Fmu::new("nulls");
        assert_eq!(f.init(0.0), OK);
        // nvr = 0 with NULL arrays is fine.
        assert_eq!(fmi2GetReal(f.c, null(), 0, null_mut()), OK);
        assert_eq!(fmi2GetReal(f.c, null(), 3, null_mut()), ERROR);
        assert!(f.logged("NULL"), "{:?}", f.messages());

        let f = Fmu::new("nulls2");
        assert_eq!(f.init(0.0), OK);
        assert_eq!(fmi2GetFMUstate(f.c, null_mut()), ERROR);
        let f = Fmu::new("nulls3");
        assert_eq!(f.init(0.0), OK);
        assert_eq!(fmi2SetFMUstate(f.c, null_mut()), ERROR);
        let f = Fmu::new("nulls4");
        let p: fmi2String = null();
        assert_eq!(fmi2SetString(f.c, &vr("transmission_file"), 1, &p), ERROR);
        assert!(f.logged("NULL"));
        let f = Fmu::new("nulls5");
        assert_eq!(f.init(0.0), OK);
        assert_eq!(
            fmi2GetRealStatus(f.c, fmi2StatusKind_fmi2LastSuccessfulTime, null_mut()),
            ERROR
        );
    }
}

#[test]
fn unsupported_functions_log_why_and_fail() {
    unsafe {
        let f = Fmu::new("unsupported");
        assert_eq!(f.init(0.0), OK);
        let mut dv = 0.0;
        let known = vr("input_shaft.speed");
        let unknown = vr("wheel[1].speed");
        assert_eq!(
            fmi2GetDirectionalDerivative(f.c, &unknown, 1, &known, 1, &1.0, &mut dv),
            ERROR
        );
        assert!(
            f.logged("fmi2GetDirectionalDerivative is not supported"),
            "{:?}",
            f.messages()
        );
        let f = Fmu::new("unsupported2");
        assert_eq!(f.init(0.0), OK);
        assert_eq!(fmi2SetRealInputDerivatives(f.c, &known, 1, &1, &1.0), ERROR);
        assert!(f.logged("canInterpolateInputs"));
        let f = Fmu::new("unsupported3");
        assert_eq!(f.init(0.0), OK);
        assert_eq!(
            fmi2GetRealOutputDerivatives(f.c, &unknown, 1, &1, &mut dv),
            ERROR
        );
        assert!(f.logged("maxOutputDerivativeOrder"));
    }
}

// ---------------------------------------------------------------------------------------
// Values
// ---------------------------------------------------------------------------------------

/// Every input and parameter reads back, in initialization mode, its declared start value
/// from the variable table (the modelDescription's source): the getters return the table's
/// starts. The starts themselves are checked against sources of their own: the idle point of
/// the brief, and the library's reference configuration (`Config::reference`, whose defaults
/// are written in the library, not in the table), which the parameters' starts must give
/// field for field.
#[test]
fn every_input_and_parameter_reads_back_its_declared_start() {
    let f = Fmu::new("starts");
    unsafe { assert_eq!(fmi2EnterInitializationMode(f.c), OK) };
    let mut checked = 0;
    for v in variables::VARIABLES
        .iter()
        .filter(|v| matches!(v.causality, Causality::Input | Causality::Parameter))
    {
        let name = v.full_name();
        let vr = v.value_reference;
        match (v.var_type, v.start) {
            (VarType::Real, Start::Real(start)) => {
                let (s, x) = f.get_real(&name);
                assert_eq!(s, OK, "{name}");
                assert_eq!(
                    x.to_bits(),
                    start.to_bits(),
                    "{name}: {x} against start {start}"
                );
            }
            (VarType::Integer | VarType::Enumeration, Start::Integer(start)) => {
                let mut x = 0;
                assert_eq!(unsafe { fmi2GetInteger(f.c, &vr, 1, &mut x) }, OK, "{name}");
                assert_eq!(x, start, "{name}");
            }
            (VarType::Boolean, Start::Boolean(start)) => {
                let mut x = 0;
                assert_eq!(unsafe { fmi2GetBoolean(f.c, &vr, 1, &mut x) }, OK, "{name}");
                assert_eq!(x, fmi2Boolean::from(start), "{name}");
            }
            (VarType::String, Start::String(start)) => {
                let mut x: fmi2String = null();
                assert_eq!(unsafe { fmi2GetString(f.c, &vr, 1, &mut x) }, OK, "{name}");
                assert_eq!(unsafe { CStr::from_ptr(x) }.to_str(), Ok(start), "{name}");
            }
            other => panic!("{name}: type and start {other:?}"),
        }
        checked += 1;
    }
    assert_eq!(
        checked,
        5 + 1 + 2 * 7 + 11 + 2 + 3 * 4,
        "5 inputs and 40 parameters"
    );
    // The idle point of the brief, independently of the table.
    assert_eq!(
        f.get_real("input_shaft.speed"),
        (OK, 810.0 * std::f64::consts::PI / 30.0)
    );
    assert_eq!(f.get_real("oil_temperature"), (OK, 39.4));
    // `Config` has no PartialEq; its Debug form writes every field, floats to the last bit.
    let from_table = idle_rattle::fmi2::model::Parameters::default()
        .config(TransmissionDef::reference().unwrap())
        .unwrap();
    assert_eq!(
        format!("{from_table:?}"),
        format!("{:?}", Config::reference().unwrap())
    );
}

/// The clearance overrides read back what the master set (0 = the file's value, the start);
/// the values the model uses are the calculated parameters `mesh[i].effective_backlash` and
/// `mesh[i].effective_bore_clearance`, readable in initialization mode (the read loads the
/// file) and after.
#[test]
fn clearance_overrides_and_effective_clearances() {
    let reference = TransmissionDef::reference().expect("reference transaxle");
    let f = Fmu::new("effective");
    unsafe { assert_eq!(fmi2EnterInitializationMode(f.c), OK) };
    for i in 0..7 {
        let m = i + 1;
        assert_eq!(f.get_real(&format!("mesh[{m}].backlash")), (OK, 0.0));
        assert_eq!(f.get_real(&format!("mesh[{m}].bore_clearance")), (OK, 0.0));
        assert_eq!(
            f.get_real(&format!("mesh[{m}].effective_backlash")),
            (OK, reference.pairs[i].backlash_um * 1e-6)
        );
        assert_eq!(
            f.get_real(&format!("mesh[{m}].effective_bore_clearance")),
            (OK, reference.pairs[i].bore_clearance_um * 1e-6)
        );
    }
    // A set override is read back as set, and used, already in initialization mode ...
    assert_eq!(f.set_real("mesh[3].backlash", 97e-6), OK);
    assert_eq!(f.set_real("mesh[4].bore_clearance", 23e-6), OK);
    assert_eq!(f.get_real("mesh[3].effective_backlash"), (OK, 97e-6));
    assert_eq!(f.get_real("mesh[4].effective_bore_clearance"), (OK, 23e-6));
    // ... and 0 gives the file's value back.
    assert_eq!(f.set_real("mesh[4].bore_clearance", 0.0), OK);
    assert_eq!(
        f.get_real("mesh[4].effective_bore_clearance"),
        (OK, reference.pairs[3].bore_clearance_um * 1e-6)
    );
    unsafe { assert_eq!(fmi2ExitInitializationMode(f.c), OK) };
    assert_eq!(f.get_real("mesh[3].backlash"), (OK, 97e-6));
    assert_eq!(f.get_real("mesh[3].effective_backlash"), (OK, 97e-6));
    assert_eq!(f.get_real("mesh[2].backlash"), (OK, 0.0));
    let reference_b = reference.pairs[1].backlash_um * 1e-6;
    assert_eq!(f.get_real("mesh[2].effective_backlash"), (OK, reference_b));
    // ... and what the model uses: the two flank films of a pair add up to its backlash
    // (h = b/2 ± m s, eq. 3.23–3.24 with errata 1 and 3), for the overridden mesh and for one
    // left at the file's value (the read-backs above alone would pass if the override never
    // reached the model).
    let film_sum = |m: usize| {
        let (s1, drive) = f.get_real(&format!("mesh[{m}].film_thickness"));
        let (s2, coast) = f.get_real(&format!("mesh[{m}].coast_film_thickness"));
        assert_eq!((s1, s2), (OK, OK));
        assert!(drive > 0.0 && coast > 0.0, "mesh[{m}]: {drive}, {coast}");
        drive + coast
    };
    assert!(
        (film_sum(3) - 97e-6).abs() <= 1e-12 * 97e-6,
        "{}",
        film_sum(3)
    );
    assert!(
        (film_sum(2) - reference_b).abs() <= 1e-12 * reference_b,
        "{} against {reference_b}",
        film_sum(2)
    );
    // Calculated parameters cannot be set.
    assert_eq!(f.set_real("mesh[3].effective_backlash", 97e-6), ERROR);
    assert!(f.logged("calculatedParameter"), "{:?}", f.messages());
}

/// A master that writes every parameter's (and input's) declared start value before
/// initialisation, as many do, gets exactly the run of one that writes none, also with a
/// transmission file other than the reference: FMI 2.0's initial="exact" means the start
/// value is the value the model has, so writing it changes nothing. The file here differs
/// from the reference in the 3rd pair's backlash and bore clearance, which the run must use.
#[test]
fn writing_every_declared_start_value_changes_nothing() {
    let reference_text = include_str!("../resources/reference-transaxle.toml");
    // The 3rd [[pairs]] table (after the header text and two pairs) with its backlash and
    // bore clearance changed.
    let mut blocks: Vec<String> = reference_text
        .split("[[pairs]]")
        .map(String::from)
        .collect();
    assert_eq!(blocks.len(), 8, "seven [[pairs]] tables");
    assert!(blocks[3].contains("name = \"3rd\""));
    blocks[3] = blocks[3]
        .replacen("backlash_um = 110.0", "backlash_um = 140.0", 1)
        .replacen("bore_clearance_um = 10.0", "bore_clearance_um = 25.0", 1);
    let text = blocks.join("[[pairs]]");
    assert_ne!(text, reference_text);
    let dir = std::env::temp_dir().join(format!("idle-rattle-abi-{} starts", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("other transaxle.toml");
    std::fs::write(&path, &text).unwrap();
    let parsed = TransmissionDef::load(&path).expect("the modified copy is valid");
    let reference = TransmissionDef::reference().expect("reference transaxle");
    for (k, (p, r)) in parsed.pairs.iter().zip(reference.pairs.iter()).enumerate() {
        let expected = match k {
            2 => (140.0, 25.0),
            _ => (r.backlash_um, r.bore_clearance_um),
        };
        assert_eq!((p.backlash_um, p.bore_clearance_um), expected, "pair {k}");
    }
    let file = path.to_str().unwrap();

    let plain = Fmu::new("file only");
    assert_eq!(plain.set_string("transmission_file", file), OK);
    let plain_run = plain.run(40, 1e-4);

    let all = Fmu::new("every start value");
    let mut written = 0;
    for v in variables::VARIABLES
        .iter()
        .filter(|v| matches!(v.causality, Causality::Input | Causality::Parameter))
    {
        let vr = v.value_reference;
        let status = unsafe {
            match v.start {
                Start::Real(x) => fmi2SetReal(all.c, &vr, 1, &x),
                Start::Integer(x) => fmi2SetInteger(all.c, &vr, 1, &x),
                Start::Boolean(x) => fmi2SetBoolean(all.c, &vr, 1, &fmi2Boolean::from(x)),
                // The one value this master's user chose.
                Start::String(_) => all.set_string(&v.full_name(), file),
                Start::None => panic!("{}: no start value", v.full_name()),
            }
        };
        assert_eq!(status, OK, "{}: {:?}", v.full_name(), all.messages());
        written += 1;
    }
    assert_eq!(written, 5 + 40);
    let all_run = all.run(40, 1e-4);
    assert_eq!(all_run.len(), plain_run.len());
    let first_difference =
        all_run
            .iter()
            .zip(plain_run.iter())
            .enumerate()
            .find_map(|(k, (a, b))| {
                a.iter()
                    .zip(b.iter())
                    .find(|(x, y)| x != y)
                    .map(|(x, _)| format!("step {}: `{}`", k + 1, x.0))
            });
    assert_eq!(
        first_difference, None,
        "writing the declared start values changed the run"
    );
    // The file was used, by both.
    for f in [&plain, &all] {
        // (Micrometres in the file, converted as the model converts them.)
        assert_eq!(f.get_real("mesh[3].effective_backlash"), (OK, 140.0 * 1e-6));
        assert_eq!(
            f.get_real("mesh[3].effective_bore_clearance"),
            (OK, 25.0 * 1e-6)
        );
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// A bore-clearance override reaches the Petrov drag: with the reference transaxle's textbook
/// form (eq. 3.27 as the concentric journal, errata 5: T = −2π η0 r_os³ l1 φ̇_w / C), twice the
/// clearance gives half the drag torque at the same wheel speed, and the other meshes keep
/// theirs.
#[test]
fn bore_clearance_override_scales_the_petrov_drag() {
    let reference = TransmissionDef::reference().expect("reference transaxle");
    assert_eq!(reference.drag.petrov, PetrovForm::Textbook);
    let base = Fmu::new("drag_base");
    assert_eq!(base.init(0.0), OK, "{:?}", base.messages());
    let wide = Fmu::new("drag_wide");
    let clearance = reference.pairs[1].bore_clearance_um * 1e-6;
    assert_eq!(wide.set_real("mesh[2].bore_clearance", 2.0 * clearance), OK);
    assert_eq!(wide.init(0.0), OK, "{:?}", wide.messages());
    assert_eq!(
        wide.get_real("mesh[2].bore_clearance"),
        (OK, 2.0 * clearance)
    );
    assert_eq!(
        wide.get_real("mesh[2].effective_bore_clearance"),
        (OK, 2.0 * clearance)
    );
    assert_eq!(
        base.get_real("mesh[2].effective_bore_clearance"),
        (OK, clearance)
    );
    let value = |f: &Fmu, name: String| {
        let (s, v) = f.get_real(&name);
        assert_eq!(s, OK, "{name}");
        v
    };
    for m in 1..=7 {
        let speed = format!("wheel[{m}].speed");
        assert_eq!(value(&base, speed.clone()), value(&wide, speed));
        let drag = format!("mesh[{m}].drag_torque");
        let (d_base, d_wide) = (value(&base, drag.clone()), value(&wide, drag));
        assert!(
            d_base < 0.0,
            "mesh[{m}] drag {d_base} (a forward-turning wheel)"
        );
        if m == 2 {
            let ratio = d_wide / d_base;
            assert!((ratio - 0.5).abs() < 1e-12, "mesh[2]: drag ratio {ratio}");
        } else {
            assert_eq!(d_base, d_wide, "mesh[{m}]");
        }
    }
}

#[test]
fn invalid_values_are_rejected_with_name_value_and_range_and_change_nothing() {
    let f = Fmu::new("invalid");
    assert_eq!(f.set_real("mesh[2].backlash", f64::NAN), ERROR);
    let m = f.messages();
    assert!(
        m.iter().any(|m| m.text.contains("`mesh[2].backlash` = NaN: must be finite, and 0 (use the transmission file's value) or within")
            && m.text.contains("[1e-6, 0.001] m")),
        "{m:?}"
    );
    // A dimensionless range has no unit after it (it once read "[0.1, 100] 1").
    let f = Fmu::new("invalid-dimensionless");
    assert_eq!(f.set_real("excitation.order[1].number", 0.0), ERROR);
    assert!(
        f.messages().iter().any(|m| m
            .text
            .ends_with("`excitation.order[1].number` = 0: must be within [0.1, 100]")),
        "{:?}",
        f.messages()
    );
    // NaN and ±inf are said to be so first also where the variable has a plain range
    // (docs/errors.md, "Values").
    for (name, value) in [
        ("input_shaft.speed", f64::NAN),
        ("oil_temperature", f64::NEG_INFINITY),
    ] {
        let f = Fmu::new("invalid-nan");
        assert_eq!(f.set_real(name, value), ERROR);
        assert!(
            f.logged(&format!("`{name}` = {value}: must be finite, and within [")),
            "{:?}",
            f.messages()
        );
    }
    let f = Fmu::new("invalid1");
    assert_eq!(f.set_real("mesh[2].bore_clearance", -1e-5), ERROR);
    assert!(
        f.logged("`mesh[2].bore_clearance` = -1e-5: must be 0 (use the transmission file's value) or within [1e-7, 0.001] m"),
        "{:?}",
        f.messages()
    );
    // 0 = "the file's value" is accepted (a fresh instance: the refusal put this one into
    // the Error state).
    let f = Fmu::new("invalid1b");
    assert_eq!(f.set_real("mesh[2].bore_clearance", 0.0), OK);
    let f = Fmu::new("invalid2");
    assert_eq!(f.set_integer("model.dof", 5), ERROR);
    assert!(
        f.logged("`model.dof` = 5: must be 11, 7 or 1"),
        "{:?}",
        f.messages()
    );
    let f = Fmu::new("invalid3");
    assert_eq!(f.set_integer("model.flank_model", 3), ERROR);
    assert!(
        f.logged(
            "fmi2SetInteger: `model.flank_model` = 3: must be one of 1 = two_flank, \
             2 = thesis_single_film"
        ),
        "{:?}",
        f.messages()
    );

    // Inputs: NaN/inf rejected, the whole call is atomic, the previous value stays.
    let f = Fmu::new("invalid4");
    assert_eq!(f.init(0.0), OK);
    let vrs = [vr("oil_temperature"), vr("input_shaft.speed")];
    let values = [50.0, f64::INFINITY];
    assert_eq!(
        unsafe { fmi2SetReal(f.c, vrs.as_ptr(), 2, values.as_ptr()) },
        ERROR
    );
    assert!(
        f.logged("input_shaft.speed") && f.logged("inf"),
        "{:?}",
        f.messages()
    );
    assert_eq!(f.get_real("oil_temperature"), (OK, 39.4));
    assert_eq!(
        f.get_real("input_shaft.speed"),
        (OK, variables::IDLE_SPEED_RAD_S)
    );
}

#[test]
fn unknown_transmission_file_fails_initialisation_naming_the_file() {
    let f = Fmu::new("tf");
    assert_eq!(
        f.set_string("transmission_file", "no-such-gearbox.toml"),
        OK
    );
    assert_eq!(f.init(0.0), ERROR);
    assert!(f.logged("no-such-gearbox.toml"), "{:?}", f.messages());
    // Reads stay allowed in the Error state; what was never computed reads NaN, not 0, and
    // inputs and parameters read as set.
    for name in [
        "wheel[1].speed",
        "oil_viscosity",
        "eigen.frequency[2]",
        "mesh[1].effective_backlash",
    ] {
        let mut value = 7.0; // not NaN: the FMU must write it
        let status = unsafe { fmi2GetReal(f.c, &vr(name), 1, &mut value) };
        assert!(status == OK && value.is_nan(), "{name}: {status} {value}");
    }
    assert_eq!(f.get_real("oil_temperature"), (OK, 39.4));
}

// ---------------------------------------------------------------------------------------
// Logging
// ---------------------------------------------------------------------------------------

#[test]
fn message_with_percent_and_hash_arrives_intact() {
    let f = Fmu::new("percent");
    assert_eq!(
        f.set_string("transmission_file", "gear%s%n%d#1 #r5#.toml"),
        OK
    );
    assert_eq!(f.init(0.0), ERROR);
    let m = f.messages();
    // '%' untouched; a '#' that is not a value-reference escape doubled; #r5# kept.
    assert!(
        m.iter().any(|m| m.text.contains("gear%s%n%d##1 #r5#.toml")),
        "{m:?}"
    );
    assert!(m.iter().all(|m| m.format == "%s"), "{m:?}");
}

#[test]
fn debug_logging_categories_filter_messages() {
    let f = Fmu::new("log");
    assert_eq!(f.init(0.0), OK);
    assert_eq!(f.step(0.0, 1e-4), OK);
    assert!(f.messages().is_empty(), "logging off: {:?}", f.messages());

    let solver = c"logSolver".as_ptr();
    assert_eq!(
        unsafe { fmi2SetDebugLogging(f.c, fmi2True, 1, &solver) },
        OK
    );
    assert_eq!(f.step(1e-4, 1e-4), OK);
    let m = f.messages();
    assert!(
        m.iter()
            .any(|m| m.category == "logSolver" && m.text.contains("substeps")),
        "{m:?}"
    );
    assert!(
        m.iter().all(|m| m.category == "logSolver"),
        "only logSolver enabled: {m:?}"
    );
    f.clear();

    assert_eq!(unsafe { fmi2SetDebugLogging(f.c, fmi2True, 0, null()) }, OK);
    assert_eq!(f.step(2e-4, 1e-4), OK);
    let m = f.messages();
    assert!(
        m.iter()
            .any(|m| m.category == "logAll" && m.text == "fmi2DoStep"),
        "{m:?}"
    );
    assert!(m.iter().any(|m| m.category == "logSolver"), "{m:?}");
    f.clear();

    // One category switched off while the rest (logAll included) stay on: it stays off
    // (logAll is not read as a second switch beside each category's own).
    assert_eq!(
        unsafe { fmi2SetDebugLogging(f.c, fmi2False, 1, &solver) },
        OK
    );
    assert_eq!(f.step(3e-4, 1e-4), OK);
    let m = f.messages();
    assert!(m.iter().any(|m| m.category == "logAll"), "{m:?}");
    assert!(
        m.iter().all(|m| m.category != "logSolver"),
        "logSolver switched off, yet: {m:?}"
    );
    f.clear();

    // Switching off: not even the trace of the call itself.
    assert_eq!(
        unsafe { fmi2SetDebugLogging(f.c, fmi2False, 0, null()) },
        OK
    );
    assert_eq!(f.step(4e-4, 1e-4), OK);
    assert!(f.messages().is_empty(), "{:?}", f.messages());

    // A list enables exactly the listed debug categories.
    let events = c"logEvents".as_ptr();
    assert_eq!(unsafe { fmi2SetDebugLogging(f.c, fmi2True, 0, null()) }, OK);
    f.clear();
    assert_eq!(
        unsafe { fmi2SetDebugLogging(f.c, fmi2True, 1, &events) },
        OK
    );
    assert_eq!(f.step(5e-4, 1e-4), OK);
    assert!(
        f.messages().iter().all(|m| m.category == "logEvents"),
        "{:?}",
        f.messages()
    );

    // Unknown category: error, names it; errors still reach the master with debug logging
    // off (status categories stay on unless named).
    assert_eq!(
        unsafe { fmi2SetDebugLogging(f.c, fmi2False, 0, null()) },
        OK
    );
    let bogus = c"logNothing".as_ptr();
    assert_eq!(
        unsafe { fmi2SetDebugLogging(f.c, fmi2True, 1, &bogus) },
        ERROR
    );
    assert!(
        f.logged("unknown log category \"logNothing\""),
        "{:?}",
        f.messages()
    );

    // Naming a status category switches it off.
    let g = Fmu::new("log2");
    let errors = c"logStatusError".as_ptr();
    assert_eq!(
        unsafe { fmi2SetDebugLogging(g.c, fmi2False, 1, &errors) },
        OK
    );
    assert_eq!(unsafe { fmi2DoStep(g.c, 0.0, 1e-4, 1) }, ERROR);
    assert!(g.messages().is_empty(), "{:?}", g.messages());
}

// ---------------------------------------------------------------------------------------
// Stepping and time
// ---------------------------------------------------------------------------------------

#[test]
fn do_step_rejects_nonpositive_or_nan_step() {
    for h in [0.0, -1e-4, f64::NAN, f64::INFINITY] {
        let f = Fmu::new("h");
        assert_eq!(f.init(0.0), OK);
        assert_eq!(unsafe { fmi2DoStep(f.c, 0.0, h, 1) }, ERROR, "h = {h}");
        assert!(f.logged("communicationStepSize"), "{:?}", f.messages());
    }
}

/// A positive step below the time resolution at t (t + h == t in f64) is refused naming
/// communicationStepSize and the resolution; it once failed inside the model with a message
/// about an internal `t_end`. A step just above the resolution is taken.
#[test]
fn a_step_below_the_time_resolution_is_refused_by_name() {
    let f = Fmu::new("tiny-h");
    assert_eq!(f.init(0.0), OK);
    let mut t = 0.0;
    for _ in 0..10 {
        assert_eq!(f.step(t, 1e-3), OK);
        t += 1e-3;
    }
    let ulp = t.next_up() - t; // 1.7e-18 s at t = 0.01 s
    assert!(t + 0.4 * ulp == t && t + 1e-12 > t);
    assert_eq!(f.step(t, 1e-12), OK, "{:?}", f.messages());
    let t = t + 1e-12;
    assert_eq!(f.step(t, 0.4 * (t.next_up() - t)), ERROR);
    assert!(
        f.logged("communicationStepSize = ")
            && f.logged("is below the time resolution at t = ")
            && !f.logged("t_end"),
        "{:?}",
        f.messages()
    );
}

#[test]
fn communication_steps_from_1us_to_1s() {
    let f = Fmu::new("sizes");
    assert_eq!(f.init(0.0), OK);
    let mut t = 0.0;
    for h in [1e-6, 1e-6, 1e-5, 1e-4, 1e-3, 1e-2, 1e-1, 1.0] {
        assert_eq!(f.step(t, h), OK, "h = {h}: {:?}", f.messages());
        t += h;
        let mut last = 0.0;
        unsafe { fmi2GetRealStatus(f.c, fmi2StatusKind_fmi2LastSuccessfulTime, &mut last) };
        assert!((last - t).abs() <= 1e-12 * t, "{last} vs {t}");
    }
    let mut substeps = 0;
    unsafe {
        assert_eq!(
            fmi2GetInteger(f.c, &vr("solver.substeps"), 1, &mut substeps),
            OK
        )
    };
    assert!(substeps > 1, "the 1 s step must substep inside: {substeps}");
}

#[test]
fn communication_point_tolerance_and_no_drift() {
    let f = Fmu::new("time");
    assert_eq!(f.init(0.25), OK);
    // 1000 steps of 1e-4 with the master's points computed as start + k h: all accepted,
    // and the FMU's time equals start + n h.
    for k in 0..1000 {
        let t = 0.25 + k as f64 * 1e-4;
        assert_eq!(f.step(t, 1e-4), OK, "k = {k}");
    }
    let mut last = 0.0;
    unsafe { fmi2GetRealStatus(f.c, fmi2StatusKind_fmi2LastSuccessfulTime, &mut last) };
    assert_eq!(last, 0.25 + 1000.0 * 1e-4);
    // Round-off in the master's point is accepted, a real mismatch is not.
    assert_eq!(f.step(last * (1.0 + 1e-12), 1e-4), OK);
    let now = last + 1e-4;
    assert_eq!(f.step(now + 1e-6, 1e-4), ERROR);
    assert!(f.logged("does not match"), "{:?}", f.messages());
}

#[test]
fn stop_time_is_enforced() {
    let f = Fmu::new("stop");
    unsafe {
        assert_eq!(fmi2SetupExperiment(f.c, 0, 0.0, 0.0, 1, 2e-4), OK);
        assert_eq!(fmi2EnterInitializationMode(f.c), OK);
        assert_eq!(fmi2ExitInitializationMode(f.c), OK);
    }
    assert_eq!(f.step(0.0, 1e-4), OK);
    assert_eq!(f.step(1e-4, 1e-4), OK);
    assert_eq!(f.step(2e-4, 1e-4), ERROR);
    assert!(f.logged("stopTime"));
}

#[test]
fn status_queries() {
    let f = Fmu::new("status");
    assert_eq!(f.init(0.0), OK);
    assert_eq!(f.step(0.0, 1e-4), OK);
    unsafe {
        let mut st = 99;
        assert_eq!(
            fmi2GetStatus(f.c, fmi2StatusKind_fmi2DoStepStatus, &mut st),
            OK
        );
        assert_eq!(st, OK);
        let mut t = 0.0;
        assert_eq!(
            fmi2GetRealStatus(f.c, fmi2StatusKind_fmi2LastSuccessfulTime, &mut t),
            OK
        );
        assert_eq!(t, 1e-4);
        let mut term = 7;
        assert_eq!(
            fmi2GetBooleanStatus(f.c, fmi2StatusKind_fmi2Terminated, &mut term),
            OK
        );
        assert_eq!(term, fmi2False);
        let mut i = 0;
        assert_eq!(
            fmi2GetIntegerStatus(f.c, fmi2StatusKind_fmi2DoStepStatus, &mut i),
            DISCARD
        );
        let mut s: fmi2String = null();
        assert_eq!(
            fmi2GetStringStatus(f.c, fmi2StatusKind_fmi2PendingStatus, &mut s),
            DISCARD
        );
    }
}

/// A film collapses (the pinion is moved by a jump of 0.05 rad, about 1 mm at the pitch
/// circles, far more than any backlash): fmi2Discard, LastSuccessfulTime inside the step,
/// Terminated true, no further doStep; a saved state rolls back to a usable instance.
#[test]
fn discard_when_the_model_cannot_continue() {
    let f = Fmu::new("discard");
    assert_eq!(f.init(0.0), OK);
    assert_eq!(f.step(0.0, 1e-4), OK);
    let mut saved: fmi2FMUstate = null_mut();
    unsafe { assert_eq!(fmi2GetFMUstate(f.c, &mut saved), OK) };
    let angle = variables::IDLE_SPEED_RAD_S * 1e-4 + 0.05;
    assert_eq!(f.set_real("input_shaft.angle", angle), OK);
    let status = unsafe { fmi2DoStep(f.c, 1e-4, 1e-4, 1) };
    assert_eq!(status, DISCARD, "{:?}", f.messages());
    assert!(
        f.messages()
            .iter()
            .any(|m| m.status == DISCARD && m.category == "logStatusDiscard"),
        "{:?}",
        f.messages()
    );
    unsafe {
        let mut last = -1.0;
        assert_eq!(
            fmi2GetRealStatus(f.c, fmi2StatusKind_fmi2LastSuccessfulTime, &mut last),
            OK
        );
        assert!((1e-4..2e-4).contains(&last), "last successful time {last}");
        let mut term = 0;
        assert_eq!(
            fmi2GetBooleanStatus(f.c, fmi2StatusKind_fmi2Terminated, &mut term),
            OK
        );
        assert_eq!(term, fmi2True);
        let mut st = 0;
        assert_eq!(
            fmi2GetStatus(f.c, fmi2StatusKind_fmi2DoStepStatus, &mut st),
            OK
        );
        assert_eq!(st, DISCARD);
        // Outputs can still be read.
        assert_eq!(f.get_real("wheel[1].speed").0, OK);
        // Roll back and go on.
        assert_eq!(fmi2SetFMUstate(f.c, saved), OK);
        assert_eq!(f.step(1e-4, 1e-4), OK, "{:?}", f.messages());
        assert_eq!(fmi2FreeFMUstate(f.c, &mut saved), OK);
        assert!(saved.is_null());
    }
    let g = Fmu::new("discard2");
    assert_eq!(g.init(0.0), OK);
    assert_eq!(g.set_real("input_shaft.angle", 0.05), OK);
    assert_eq!(unsafe { fmi2DoStep(g.c, 0.0, 1e-4, 1) }, DISCARD);
    let status = unsafe { fmi2DoStep(g.c, 1e-4, 1e-4, 1) };
    assert!(
        g.logged(
            "fmi2DoStep: illegal call sequence (not allowed in state StepFailed, which a \
             discarded step left: fmi2GetRealStatus(fmi2LastSuccessfulTime) says where it \
             stopped; then fmi2Terminate, fmi2Reset or fmi2SetFMUstate)"
        ),
        "{:?}",
        g.messages()
    );
    assert_illegal(&g, status, "doStep after discard");
}

// ---------------------------------------------------------------------------------------
// Reset, FMU state, instances
// ---------------------------------------------------------------------------------------

/// fmi2Reset is allowed from every state a master can reach without a panic (Instantiated,
/// InitializationMode, StepComplete, StepFailed after a Discard, Terminated, Error) and gives
/// an instance that initialises and steps; the status queries answer in StepComplete,
/// StepFailed and Terminated and are illegal calls before initialisation (FMI 2.0, section
/// 4.2.3 and the state machine of figure 10); nvr = 0 with NULL arrays is OK for every
/// getter and setter.
#[test]
fn reset_from_every_state_status_queries_by_state_and_empty_calls() {
    type Reach = fn(&Fmu);
    let states: [(&str, Reach); 6] = [
        ("Instantiated", |_| {}),
        ("InitializationMode", |f| unsafe {
            assert_eq!(
                fmi2SetupExperiment(f.c, fmi2False, 0.0, 0.0, fmi2False, 0.0),
                OK
            );
            assert_eq!(fmi2EnterInitializationMode(f.c), OK);
        }),
        ("StepComplete", |f| {
            assert_eq!(f.init(0.0), OK);
            assert_eq!(f.step(0.0, 1e-4), OK);
        }),
        ("StepFailed", |f| {
            assert_eq!(f.init(0.0), OK);
            assert_eq!(f.set_real("input_shaft.angle", 0.05), OK);
            assert_eq!(unsafe { fmi2DoStep(f.c, 0.0, 1e-4, fmi2True) }, DISCARD);
        }),
        ("Terminated", |f| {
            assert_eq!(f.init(0.0), OK);
            assert_eq!(f.step(0.0, 1e-4), OK);
            assert_eq!(unsafe { fmi2Terminate(f.c) }, OK);
        }),
        ("Error", |f| {
            assert_eq!(f.init(0.0), OK);
            assert_eq!(unsafe { fmi2DoStep(f.c, 0.0, -1.0, fmi2True) }, ERROR);
        }),
    ];
    for (name, reach) in states {
        let f = Fmu::new(name);
        reach(&f);
        unsafe {
            let mut t = f64::NAN;
            let query = fmi2GetRealStatus(f.c, fmi2StatusKind_fmi2LastSuccessfulTime, &mut t);
            match name {
                "StepComplete" | "Terminated" => {
                    assert_eq!((query, t), (OK, 1e-4), "{name}");
                }
                "StepFailed" => assert_eq!(query, OK, "{name}"),
                _ => {
                    assert_eq!(query, ERROR, "{name}: {:?}", f.messages());
                    assert!(
                        f.logged("illegal call sequence"),
                        "{name}: {:?}",
                        f.messages()
                    );
                }
            }
            if name == "Terminated" {
                let mut term = 7;
                assert_eq!(
                    fmi2GetBooleanStatus(f.c, fmi2StatusKind_fmi2Terminated, &mut term),
                    OK
                );
                let mut st = 99;
                assert_eq!(
                    fmi2GetStatus(f.c, fmi2StatusKind_fmi2DoStepStatus, &mut st),
                    OK
                );
                assert_eq!(st, OK);
                assert_eq!(
                    fmi2GetStatus(f.c, fmi2StatusKind_fmi2PendingStatus, &mut st),
                    DISCARD
                );
            }
            assert_eq!(fmi2Reset(f.c), OK, "reset from {name}: {:?}", f.messages());
        }
        assert_eq!(
            f.init(0.0),
            OK,
            "after reset from {name}: {:?}",
            f.messages()
        );
        assert_eq!(f.step(0.0, 1e-4), OK, "after reset from {name}");
        unsafe {
            assert_eq!(fmi2SetReal(f.c, null(), 0, null()), OK);
            assert_eq!(fmi2SetInteger(f.c, null(), 0, null()), OK);
            assert_eq!(fmi2SetBoolean(f.c, null(), 0, null()), OK);
            assert_eq!(fmi2SetString(f.c, null(), 0, null()), OK);
            assert_eq!(fmi2GetReal(f.c, null(), 0, null_mut()), OK);
            assert_eq!(fmi2GetInteger(f.c, null(), 0, null_mut()), OK);
            assert_eq!(fmi2GetBoolean(f.c, null(), 0, null_mut()), OK);
            assert_eq!(fmi2GetString(f.c, null(), 0, null_mut()), OK);
        }
    }
}

/// A master's experiment tolerance (fmpy's `simulate_fmu(relative_tolerance=…)`) changes
/// nothing, and a master that turned logging on is told so under logSolver.
#[test]
fn the_experiment_tolerance_is_ignored_and_says_so() {
    let run = |tolerance: Option<f64>, logging: bool| {
        let uri = file_uri(&repo_resources());
        let f = Fmu::with("tolerance", &variables::guid(), Some(&uri), logging)
            .0
            .expect("instantiate");
        unsafe {
            let (defined, value) = tolerance.map_or((fmi2False, 0.0), |t| (fmi2True, t));
            assert_eq!(
                fmi2SetupExperiment(f.c, defined, value, 0.0, fmi2False, 0.0),
                OK
            );
            assert_eq!(fmi2EnterInitializationMode(f.c), OK);
            assert_eq!(fmi2ExitInitializationMode(f.c), OK);
        }
        let outputs: Vec<_> = (0..5)
            .map(|k| {
                assert_eq!(f.step(k as f64 * 1e-4, 1e-4), OK);
                f.outputs()
            })
            .collect();
        let noted = f
            .messages()
            .iter()
            .any(|m| m.category == "logSolver" && m.text.contains("tolerance 0.001 ignored"));
        (outputs, noted)
    };
    let (plain, plain_noted) = run(None, true);
    let (with_tolerance, noted) = run(Some(1e-3), true);
    assert_eq!(plain, with_tolerance);
    assert!(noted && !plain_noted);
    let (quiet, quiet_noted) = run(Some(1e-3), false);
    assert_eq!(quiet, plain);
    assert!(!quiet_noted);
}

#[test]
fn reset_gives_a_run_identical_to_a_fresh_instance() {
    let f = Fmu::new("reset");
    assert_eq!(f.set_real("oil_temperature", 30.0), OK);
    assert_eq!(f.set_real("mesh[2].backlash", 90e-6), OK);
    let first = f.run(10, 1e-4);
    unsafe { assert_eq!(fmi2Reset(f.c), OK) };
    // Start values are back.
    unsafe { assert_eq!(fmi2EnterInitializationMode(f.c), OK) };
    assert_eq!(f.get_real("oil_temperature"), (OK, 39.4));
    let reference = TransmissionDef::reference().unwrap();
    assert_eq!(f.get_real("mesh[2].backlash"), (OK, 0.0));
    assert_eq!(
        f.get_real("mesh[2].effective_backlash"),
        (OK, reference.pairs[1].backlash_um * 1e-6)
    );
    unsafe { assert_eq!(fmi2Reset(f.c), OK) };
    let after_reset = f.run(10, 1e-4);

    let fresh = Fmu::new("fresh");
    let fresh_run = fresh.run(10, 1e-4);
    assert_eq!(after_reset, fresh_run);

    // And the same set-up as the first run reproduces it exactly.
    unsafe { assert_eq!(fmi2Reset(f.c), OK) };
    assert_eq!(f.set_real("oil_temperature", 30.0), OK);
    assert_eq!(f.set_real("mesh[2].backlash", 90e-6), OK);
    assert_eq!(f.run(10, 1e-4), first);
    assert_ne!(
        first, fresh_run,
        "the two set-ups must differ for the test to mean something"
    );
}

#[test]
fn fmu_state_roll_back_is_identical() {
    let f = Fmu::new("rollback");
    f.run(5, 1e-4);
    let mut state: fmi2FMUstate = null_mut();
    unsafe { assert_eq!(fmi2GetFMUstate(f.c, &mut state), OK) };
    assert!(!state.is_null());
    let saved_outputs = f.outputs();
    let ahead: Vec<_> = (5..10)
        .map(|k| {
            assert_eq!(f.step(k as f64 * 1e-4, 1e-4), OK);
            f.outputs()
        })
        .collect();
    unsafe { assert_eq!(fmi2SetFMUstate(f.c, state), OK) };
    assert_eq!(
        f.outputs(),
        saved_outputs,
        "outputs right after fmi2SetFMUstate"
    );
    let again: Vec<_> = (5..10)
        .map(|k| {
            assert_eq!(f.step(k as f64 * 1e-4, 1e-4), OK);
            f.outputs()
        })
        .collect();
    assert_eq!(ahead, again);
    // Overwriting an existing state in place, then freeing it.
    unsafe {
        let before = state;
        assert_eq!(fmi2GetFMUstate(f.c, &mut state), OK);
        assert_eq!(state, before);
        assert_eq!(fmi2FreeFMUstate(f.c, &mut state), OK);
        assert!(state.is_null());
    }
}

fn serialize(f: &Fmu, state: fmi2FMUstate) -> Vec<u8> {
    unsafe {
        let mut size = 0;
        assert_eq!(fmi2SerializedFMUstateSize(f.c, state, &mut size), OK);
        let mut bytes = vec![0u8; size];
        assert_eq!(
            fmi2SerializeFMUstate(f.c, state, bytes.as_mut_ptr() as *mut fmi2Byte, size),
            OK
        );
        bytes
    }
}

/// Deserialises `bytes` in `g`, sets the state and frees it.
fn restore(g: &Fmu, bytes: &[u8]) {
    let mut restored: fmi2FMUstate = null_mut();
    unsafe {
        assert_eq!(
            fmi2DeSerializeFMUstate(
                g.c,
                bytes.as_ptr() as *const fmi2Byte,
                bytes.len(),
                &mut restored
            ),
            OK,
            "{:?}",
            g.messages()
        );
        assert_eq!(fmi2SetFMUstate(g.c, restored), OK);
        assert_eq!(fmi2FreeFMUstate(g.c, &mut restored), OK);
    }
}

#[test]
fn serialize_deserialize_round_trip_continues_identically() {
    let f = Fmu::new("ser");
    assert_eq!(f.set_real("oil_temperature", 60.0), OK);
    f.run(5, 1e-4);
    let mut state: fmi2FMUstate = null_mut();
    unsafe { assert_eq!(fmi2GetFMUstate(f.c, &mut state), OK) };
    let saved_outputs = f.outputs();
    let bytes = serialize(&f, state);
    assert_eq!(&bytes[..8], b"IDLERATL");
    let ahead: Vec<_> = (5..10)
        .map(|k| {
            assert_eq!(f.step(k as f64 * 1e-4, 1e-4), OK);
            f.outputs()
        })
        .collect();

    // A fresh instance (never initialised) restores the state and continues.
    let g = Fmu::new("deser");
    restore(&g, &bytes);
    // Right after restoring (in another instance, from bytes), every output is as saved,
    // `solver.substeps` of the last interval included.
    assert_eq!(g.outputs(), saved_outputs, "outputs right after restoring");
    assert_eq!(g.get_real("oil_temperature"), (OK, 60.0));
    let continued: Vec<_> = (5..10)
        .map(|k| {
            assert_eq!(g.step(k as f64 * 1e-4, 1e-4), OK);
            g.outputs()
        })
        .collect();
    assert_eq!(ahead, continued);
    // Serialising the restored state again gives the same bytes.
    unsafe {
        let mut again: fmi2FMUstate = null_mut();
        assert_eq!(
            fmi2DeSerializeFMUstate(
                g.c,
                bytes.as_ptr() as *const fmi2Byte,
                bytes.len(),
                &mut again
            ),
            OK
        );
        assert_eq!(serialize(&g, again), bytes);
        assert_eq!(fmi2FreeFMUstate(g.c, &mut again), OK);
        assert_eq!(fmi2FreeFMUstate(f.c, &mut state), OK);
    }
}

/// The solver parameters set before initialisation travel with a serialised state: a fresh
/// instance that restores it reads them back as set (state format 8 added
/// `solver.speed_scaled_max_step`).
#[test]
fn solver_parameters_travel_with_a_serialised_state() {
    let f = Fmu::new("params");
    let switches = ["solver.jump_correction", "solver.speed_scaled_max_step"];
    for name in switches {
        assert_eq!(
            unsafe { fmi2SetBoolean(f.c, &vr(name), 1, &fmi2False) },
            OK,
            "{name}"
        );
    }
    assert_eq!(f.set_real("solver.max_step", 2e-5), OK);
    f.run(3, 1e-4);
    let mut state: fmi2FMUstate = null_mut();
    unsafe { assert_eq!(fmi2GetFMUstate(f.c, &mut state), OK) };
    let bytes = serialize(&f, state);
    let g = Fmu::new("params-restored");
    let get_boolean = |name: &str| {
        let mut x = fmi2True;
        assert_eq!(
            unsafe { fmi2GetBoolean(g.c, &vr(name), 1, &mut x) },
            OK,
            "{name}"
        );
        x
    };
    restore(&g, &bytes);
    unsafe { assert_eq!(fmi2FreeFMUstate(f.c, &mut state), OK) };
    // The restored instance has those of the saved one, not the declared starts (true).
    for name in switches {
        assert_eq!(get_boolean(name), fmi2False, "{name}");
    }
    assert_eq!(g.get_real("solver.max_step"), (OK, 2e-5));
}

#[test]
fn corrupted_truncated_and_foreign_states_are_rejected() {
    let f = Fmu::new("corrupt");
    f.run(2, 1e-4);
    let mut state: fmi2FMUstate = null_mut();
    unsafe { assert_eq!(fmi2GetFMUstate(f.c, &mut state), OK) };
    let bytes = serialize(&f, state);
    unsafe { assert_eq!(fmi2FreeFMUstate(f.c, &mut state), OK) };

    let reject = |data: &[u8], reason: &str| {
        let g = Fmu::new("reject");
        let mut s: fmi2FMUstate = null_mut();
        let status = unsafe {
            fmi2DeSerializeFMUstate(g.c, data.as_ptr() as *const fmi2Byte, data.len(), &mut s)
        };
        assert_eq!(status, ERROR, "{reason}");
        assert!(s.is_null());
        assert!(g.logged(reason), "{reason}: {:?}", g.messages());
    };
    // Corruption in the payload (last value before the checksum).
    let mut corrupt = bytes.clone();
    let n = corrupt.len();
    corrupt[n - 12] ^= 0x40;
    reject(&corrupt, "checksum");
    // Truncated.
    reject(&bytes[..bytes.len() - 3], "length");
    reject(&bytes[..10], "truncated");
    // Another GUID (checksum recomputed so that only the GUID differs).
    let mut foreign = bytes.clone();
    let guid_start = 8 + 4 + 4;
    foreign[guid_start + 1] = if foreign[guid_start + 1] == b'0' {
        b'1'
    } else {
        b'0'
    };
    let body = foreign.len() - 8;
    let sum = idle_rattle::fmi2::state::fnv1a_64(&foreign[..body]);
    foreign[body..].copy_from_slice(&sum.to_le_bytes());
    reject(&foreign, "GUID");
    // Another format version.
    let mut version = bytes.clone();
    version[8] = 77;
    reject(&version, "version 77");
    // Not a state at all.
    reject(
        b"hello world, this is not an FMU state at all......",
        "magic",
    );
}

#[test]
fn instances_are_independent_across_threads() {
    let run = |temperature: f64| {
        let f = Fmu::new(&format!("T{temperature}"));
        assert_eq!(f.set_real("oil_temperature", temperature), OK);
        f.run(8, 1e-4)
    };
    let sequential = (run(20.0), run(80.0));
    let threads = std::thread::scope(|s| {
        let a = s.spawn(|| run(20.0));
        let b = s.spawn(|| run(80.0));
        (a.join().unwrap(), b.join().unwrap())
    });
    assert_eq!(sequential, threads);
    assert_ne!(sequential.0, sequential.1);

    // Interleaved in one thread.
    let a = Fmu::new("A");
    let b = Fmu::new("B");
    assert_eq!(a.set_real("oil_temperature", 20.0), OK);
    assert_eq!(b.set_real("oil_temperature", 80.0), OK);
    assert_eq!(a.init(0.0), OK);
    assert_eq!(b.init(0.0), OK);
    let mut ra = Vec::new();
    let mut rb = Vec::new();
    for k in 0..8 {
        assert_eq!(a.step(k as f64 * 1e-4, 1e-4), OK);
        assert_eq!(b.step(k as f64 * 1e-4, 1e-4), OK);
        ra.push(a.outputs());
        rb.push(b.outputs());
    }
    assert_eq!((ra, rb), sequential);
}

/// The FMU's outputs equal the library's, driven directly with the same inputs: the adapter
/// maps every output to the right `Outputs` field and element.
#[test]
fn outputs_equal_the_library_driven_directly() {
    let f = Fmu::new("equal");
    assert_eq!(f.set_real("oil_temperature", 35.0), OK);
    let fmu_run = f.run(6, 1e-4);
    let mut sim = Simulation::new(Config::reference().unwrap()).unwrap();
    let mut inputs = Inputs {
        oil_temperature: 35.0,
        ..Inputs::default()
    };
    sim.initialize(0.0, &inputs).unwrap();
    let mut eigen = [0.0; 12];
    for (k, e) in eigen.iter_mut().enumerate() {
        *e = f.get_real(&format!("eigen.frequency[{}]", k + 1)).1;
    }
    assert_eq!(eigen, sim.natural_frequencies(&inputs).unwrap());
    for (k, fmu_outputs) in fmu_run.iter().enumerate() {
        inputs.angle = variables::IDLE_SPEED_RAD_S * k as f64 * 1e-4;
        sim.advance((k + 1) as f64 * 1e-4, &inputs).unwrap();
        let o = sim.outputs();
        let get = |name: &str| {
            fmu_outputs
                .iter()
                .find(|(n, _)| n == name)
                .map(|(_, bits)| *bits)
                .unwrap()
        };
        for i in 0..7 {
            let p = |m: &str| get(m);
            let n = i + 1;
            assert_eq!(
                p(&format!("wheel[{n}].acceleration")),
                o.wheel_acceleration[i].to_bits()
            );
            assert_eq!(p(&format!("wheel[{n}].speed")), o.wheel_speed[i].to_bits());
            assert_eq!(p(&format!("wheel[{n}].angle")), o.wheel_angle[i].to_bits());
            assert_eq!(
                p(&format!("mesh[{n}].film_thickness")),
                o.drive_film[i].to_bits()
            );
            assert_eq!(
                p(&format!("mesh[{n}].coast_film_thickness")),
                o.coast_film[i].to_bits()
            );
            assert_eq!(
                p(&format!("mesh[{n}].min_film_thickness")),
                o.min_drive_film[i].to_bits()
            );
            assert_eq!(
                p(&format!("mesh[{n}].min_coast_film_thickness")),
                o.min_coast_film[i].to_bits()
            );
            assert_eq!(p(&format!("mesh[{n}].force")), o.film_force[i].to_bits());
            assert_eq!(
                p(&format!("mesh[{n}].friction_force")),
                o.friction_force[i].to_bits()
            );
            assert_eq!(
                p(&format!("mesh[{n}].drag_torque")),
                o.drag_torque[i].to_bits()
            );
            assert_eq!(
                p(&format!("mesh[{n}].rattle_ratio")),
                o.rattle_ratio[i].to_bits()
            );
            assert_eq!(
                p(&format!("mesh[{n}].wheel_rattle_ratio")),
                o.wheel_rattle_ratio[i].to_bits()
            );
            assert_eq!(
                p(&format!("mesh[{n}].squeeze_to_roll")),
                o.squeeze_to_roll[i].to_bits()
            );
            assert_eq!(p(&format!("mesh[{n}].impacts")), o.impacts[i]);
            assert_eq!(
                p(&format!("mesh[{n}].regime_warning")),
                u64::from(o.regime_warning[i])
            );
        }
        for j in 0..2 {
            assert_eq!(
                get(&format!("shaft[{}].x", j + 1)),
                o.shaft_displacement[2 * j].to_bits()
            );
            assert_eq!(
                get(&format!("shaft[{}].y", j + 1)),
                o.shaft_displacement[2 * j + 1].to_bits()
            );
        }
        for b in 0..4 {
            assert_eq!(
                get(&format!("bearing[{}].force_x", b + 1)),
                o.bearing_force[2 * b].to_bits()
            );
            assert_eq!(
                get(&format!("bearing[{}].force_y", b + 1)),
                o.bearing_force[2 * b + 1].to_bits()
            );
        }
        assert_eq!(
            get("input_shaft.reaction_torque"),
            o.input_reaction_torque.to_bits()
        );
        assert_eq!(get("oil_viscosity"), o.oil_viscosity.to_bits());
        assert_eq!(get("solver.substeps"), o.substeps);
    }
    // The physics runs (not all zeros): some film is positive.
    assert!(sim.outputs().drive_film.iter().any(|&h| h > 0.0));
}

/// In initialization mode the initial unknowns are computed on demand from the values set so
/// far, and a later set is reflected (the lazily built model is rebuilt).
#[test]
fn initial_unknowns_follow_values_set_in_initialization_mode() {
    let f = Fmu::new("initial unknowns");
    unsafe { assert_eq!(fmi2EnterInitializationMode(f.c), OK) };
    let (status, eta_start) = f.get_real("oil_viscosity");
    assert_eq!(status, OK);
    let (status, top_mode) = f.get_real("eigen.frequency[12]");
    assert_eq!(status, OK);
    assert!(top_mode > 0.0);
    assert_eq!(f.set_real("oil_temperature", 80.0), OK);
    let (_, eta_hot) = f.get_real("oil_viscosity");
    let sim = Simulation::new(Config::reference().unwrap()).unwrap();
    assert_eq!(eta_start, sim.viscosity_at(39.4).unwrap());
    assert_eq!(eta_hot, sim.viscosity_at(80.0).unwrap());
    assert!(eta_hot < eta_start);
    // Physics-dependent: the thesis's oil, 0.05122 Pa s at 39.4 degC (section 3.8).
    assert!(
        (eta_start / 0.05122 - 1.0).abs() < 0.02,
        "eta(39.4 degC) = {eta_start}"
    );
    unsafe { assert_eq!(fmi2ExitInitializationMode(f.c), OK) };
    assert_eq!(f.get_real("oil_viscosity"), (OK, eta_hot));
}

/// A master that never sets `input_shaft.angle` (it holds the start value 0 while the speed's
/// start value turns the shaft, as `fmpy.simulate_fmu` does without an input signal): the FMU
/// integrates the angle, says so once under logStatusWarning (that step returns fmi2Warning,
/// the others fmi2OK), and its outputs equal, to rounding, those of a master that drives the
/// angle consistently (φ = ω t). Followed as given, the held angle closed a film on the second
/// step (fmi2Discard).
#[test]
fn an_angle_input_nobody_sets_is_integrated_and_reported_once() {
    let held = Fmu::new("held_angle");
    assert_eq!(held.init(0.0), OK, "{:?}", held.messages());
    let driven = Fmu::new("driven_angle");
    assert_eq!(driven.init(0.0), OK, "{:?}", driven.messages());
    let h = 1e-4;
    let mut statuses = Vec::new();
    for k in 0..200 {
        let t = k as f64 * h;
        statuses.push(unsafe { fmi2DoStep(held.c, t, h, fmi2True) });
        assert_eq!(driven.step(t, h), OK, "{:?}", driven.messages());
    }
    assert_eq!(statuses[0], OK);
    assert_eq!(statuses[1], WARNING, "{:?}", held.messages());
    assert!(statuses[2..].iter().all(|&s| s == OK), "{statuses:?}");
    let notes: Vec<String> = held
        .messages()
        .into_iter()
        .filter(|m| m.status == WARNING && m.category == "logStatusWarning")
        .map(|m| m.text)
        .collect();
    assert_eq!(notes.len(), 1, "{notes:?}");
    assert!(
        notes[0].contains("input_shaft.angle = 0 rad") && notes[0].contains("integrates the angle"),
        "{}",
        notes[0]
    );
    assert!(!driven.logged("taken as not connected"));
    for i in 1..=7 {
        for name in [
            format!("wheel[{i}].speed"),
            format!("mesh[{i}].film_thickness"),
            format!("mesh[{i}].coast_film_thickness"),
        ] {
            let (a, b) = (held.get_real(&name), driven.get_real(&name));
            assert_eq!((a.0, b.0), (OK, OK));
            assert!(
                (a.1 - b.1).abs() <= 1e-6 * b.1.abs(),
                "{name}: held {} against driven {}",
                a.1,
                b.1
            );
        }
    }
}

/// A serialised state holds a fingerprint of the transmission definition it was saved with:
/// restoring it after the file behind `transmission_file` changed (here the 3rd pair's
/// backlash) is an error that names the parameter, not a silent run of the old state on the
/// new gearbox. Restoring onto the unchanged file, or onto a copy that differs only in
/// comments and layout, works.
#[test]
fn a_state_is_not_restored_onto_a_changed_transmission_file() {
    let reference_text = include_str!("../resources/reference-transaxle.toml");
    let dir = std::env::temp_dir().join(format!("idle-rattle-abi-{} changed", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("gearbox.toml");
    std::fs::write(&path, reference_text).unwrap();
    let file = path.to_str().unwrap();

    let f = Fmu::new("saved");
    assert_eq!(f.set_string("transmission_file", file), OK);
    f.run(3, 1e-4);
    let mut state: fmi2FMUstate = null_mut();
    unsafe { assert_eq!(fmi2GetFMUstate(f.c, &mut state), OK) };
    let bytes = serialize(&f, state);
    unsafe { assert_eq!(fmi2FreeFMUstate(f.c, &mut state), OK) };

    // Comments and layout only: the same definition, restored.
    let reformatted = format!("# a comment added after saving\n\n{reference_text}\n\n# end\n");
    std::fs::write(&path, reformatted).unwrap();
    let same = Fmu::new("same definition");
    assert_eq!(same.set_string("transmission_file", file), OK);
    restore(&same, &bytes);
    assert_eq!(same.outputs(), f.outputs());

    // The free-text description changed: no value did, restored.
    let description = reference_text
        .lines()
        .find(|l| l.starts_with("description = "))
        .expect("the reference TOML has a description line");
    let redescribed = reference_text.replacen(
        description,
        "description = \"the same gearbox, described differently\"",
        1,
    );
    std::fs::write(&path, redescribed).unwrap();
    let same_values = Fmu::new("same values, new description");
    assert_eq!(same_values.set_string("transmission_file", file), OK);
    restore(&same_values, &bytes);
    assert_eq!(same_values.outputs(), f.outputs());

    // A value changed: refused, naming the parameter.
    assert!(reference_text.contains("backlash_um = 110.0"));
    let changed = reference_text.replacen("backlash_um = 110.0", "backlash_um = 111.0", 1);
    std::fs::write(&path, changed).unwrap();
    let g = Fmu::new("changed definition");
    assert_eq!(g.set_string("transmission_file", file), OK);
    let mut s: fmi2FMUstate = null_mut();
    let status = unsafe {
        fmi2DeSerializeFMUstate(g.c, bytes.as_ptr() as *const fmi2Byte, bytes.len(), &mut s)
    };
    assert_eq!(status, ERROR, "{:?}", g.messages());
    assert!(s.is_null());
    assert!(
        g.logged("`transmission_file`") && g.logged("differs from the one this FMU state"),
        "{:?}",
        g.messages()
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// The once-per-run warning that `input_shaft.angle` is taken as not driven is part of the
/// FMU state: a run restored after the warning does not warn again (as the uninterrupted
/// run does not), and one restored from before it warns at the same step.
#[test]
fn the_held_angle_warning_travels_with_a_restored_state() {
    let steps = |f: &Fmu, from: usize, to: usize| -> Vec<fmi2Status> {
        (from..to)
            .map(|k| unsafe { fmi2DoStep(f.c, k as f64 * 1e-4, 1e-4, fmi2True) })
            .collect()
    };
    let f = Fmu::new("held");
    assert_eq!(f.init(0.0), OK, "{:?}", f.messages());
    let mut before: fmi2FMUstate = null_mut();
    let first = steps(&f, 0, 1);
    unsafe { assert_eq!(fmi2GetFMUstate(f.c, &mut before), OK) };
    let before_bytes = serialize(&f, before);
    let uninterrupted = steps(&f, 1, 4);
    assert_eq!(first, vec![OK]);
    assert_eq!(uninterrupted, vec![WARNING, OK, OK], "{:?}", f.messages());
    let mut after: fmi2FMUstate = null_mut();
    unsafe { assert_eq!(fmi2GetFMUstate(f.c, &mut after), OK) };
    let after_bytes = serialize(&f, after);
    unsafe {
        assert_eq!(fmi2FreeFMUstate(f.c, &mut before), OK);
        assert_eq!(fmi2FreeFMUstate(f.c, &mut after), OK);
    }

    let restored_after = Fmu::new("restored after the warning");
    restore(&restored_after, &after_bytes);
    assert_eq!(steps(&restored_after, 4, 7), vec![OK, OK, OK]);
    assert!(
        !restored_after.logged("integrates the angle"),
        "{:?}",
        restored_after.messages()
    );

    let restored_before = Fmu::new("restored before the warning");
    restore(&restored_before, &before_bytes);
    assert_eq!(steps(&restored_before, 1, 4), uninterrupted);
    assert!(restored_before.logged("integrates the angle"));
}

/// A run that starts from rest (input speed 0, say a driveline model that cranks the
/// engine): the eigen-analysis has no steady film to linearise about there, which once failed
/// `fmi2ExitInitializationMode`. It now initialises with a warning that says why (beside the
/// seven that say each wheel starts centred in its backlash),
/// `eigen.frequency[k]` read NaN, and the run goes on: at rest the wheels stay at rest (no
/// film force, no drag, no imposed motion), and the shaft then runs up at 200 rad/s² for
/// 0.2 s (to 40 rad/s, 382 rpm) with every step OK and the wheels following it (the 1st
/// wheel's mean speed within 5 % of the pinion's over the last 0.05 s). The control: the same
/// instance type started at the idle speed initialises OK with finite frequencies.
#[test]
fn a_run_from_rest_initialises_with_a_warning_and_runs_up() {
    let control = Fmu::new("from-idle");
    assert_eq!(control.init(0.0), OK, "{:?}", control.messages());
    let (s, f2) = control.get_real("eigen.frequency[2]");
    assert!(s == OK && f2.is_finite() && f2 > 100.0, "{f2}");

    let f = Fmu::new("from-rest");
    assert_eq!(f.set_real("input_shaft.speed", 0.0), OK);
    assert_eq!(f.init(0.0), WARNING, "{:?}", f.messages());
    let warnings: Vec<_> = f
        .messages()
        .into_iter()
        .filter(|m| m.status == WARNING)
        .collect();
    // Seven from the initial film (none at rest: each wheel starts centred in its backlash),
    // then the eigen-analysis's.
    assert_eq!(warnings.len(), 8, "{warnings:?}");
    for w in &warnings[..7] {
        assert!(
            w.text.contains("no steady film at the initial speed"),
            "{w:?}"
        );
    }
    assert!(
        warnings[7]
            .text
            .contains("eigen-analysis at the initial operating point")
            && warnings[7].text.contains("read NaN"),
        "{warnings:?}"
    );
    for k in 1..=12 {
        let (s, value) = f.get_real(&format!("eigen.frequency[{k}]"));
        assert!(s == OK && value.is_nan(), "eigen.frequency[{k}] = {value}");
    }
    let h = 1e-4;
    let names = [
        "input_shaft.angle",
        "input_shaft.speed",
        "input_shaft.acceleration",
    ];
    // The shaft's angle, speed and acceleration `tau` after a run-up at `alpha` began.
    let drive = |tau: f64, alpha: f64| {
        let values = [0.5 * alpha * tau * tau, alpha * tau, alpha];
        for (name, value) in names.iter().zip(values) {
            assert_eq!(f.set_real(name, value), OK);
        }
    };
    for k in 0..100 {
        let t = k as f64 * h;
        drive(t, 0.0);
        assert_eq!(
            unsafe { fmi2DoStep(f.c, t, h, fmi2True) },
            OK,
            "{:?}",
            f.messages()
        );
    }
    for wheel in 1..=7 {
        let (_, a) = f.get_real(&format!("wheel[{wheel}].acceleration"));
        assert!(
            a.abs() < 1e-9,
            "wheel[{wheel}] at rest accelerates at {a} rad/s²"
        );
    }
    let t0 = 100.0 * h;
    let alpha = 200.0;
    // The reference transaxle's 1st pair: 13 pinion teeth, 48 wheel teeth.
    let ratio_1st = 13.0 / 48.0;
    let (mut wheel_sum, mut pinion_sum, mut n) = (0.0, 0.0, 0);
    for k in 0..2000 {
        let t = t0 + k as f64 * h;
        let tau = t - t0;
        drive(tau, alpha);
        assert_eq!(
            unsafe { fmi2DoStep(f.c, t, h, fmi2True) },
            OK,
            "t = {t}: {:?}",
            f.messages()
        );
        if k >= 1500 {
            wheel_sum += f.get_real("wheel[1].speed").1;
            pinion_sum += alpha * (tau + h) * ratio_1st;
            n += 1;
        }
    }
    let (wheel_mean, pinion_mean) = (wheel_sum / n as f64, pinion_sum / n as f64);
    assert!(
        (wheel_mean / pinion_mean - 1.0).abs() < 0.05,
        "1st wheel {wheel_mean} rad/s against its pinion's {pinion_mean} rad/s"
    );
}

/// The clearance overrides at the ends of their declared ranges ([1 µm, 1 mm] of backlash,
/// [0.1 µm, 1 mm] of bore clearance: `min_nonzero` and `max` of the modelDescription)
/// initialise on every pair of the reference transaxle, and the model takes them (a bore
/// clearance of exactly 1 mm was once refused at `fmi2ExitInitializationMode`, "must be < 1
/// mm"). An override is held to the transmission file's own rules: on a gearbox whose 1st
/// wheel has a 10 mm bore, 1 mm of bore clearance is beyond the thin-film limit of 5 % of the
/// bore radius (500 µm) and is refused at initialisation with that rule, as the same value
/// in the file would be; 0.5 mm passes.
#[test]
fn clearance_overrides_at_their_declared_ends() {
    let declared = |name: &str| {
        let v = variables::VARIABLES
            .iter()
            .find(|v| v.full_name() == name)
            .unwrap_or_else(|| panic!("{name}"));
        (v.min_nonzero.unwrap(), v.max.unwrap())
    };
    for m in 1..=7 {
        for what in ["backlash", "bore_clearance"] {
            let name = format!("mesh[{m}].{what}");
            let (lo, hi) = declared(&name);
            for value in [lo, hi] {
                let f = Fmu::new("ends");
                assert_eq!(f.set_real(&name, value), OK, "{name} = {value}");
                let status = f.init(0.0);
                assert!(
                    status == OK || status == WARNING,
                    "{name} = {value}: {:?}",
                    f.messages()
                );
                let effective = format!("mesh[{m}].effective_{what}");
                assert_eq!(f.get_real(&effective), (OK, value));
            }
        }
    }
    let text = include_str!("../resources/reference-transaxle.toml").replacen(
        "bore_radius_mm = 24.0",
        "bore_radius_mm = 10.0",
        1,
    );
    let dir = std::env::temp_dir().join(format!("idle-rattle-abi-bore-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let gearbox = dir.join("small-bore.toml");
    std::fs::write(&gearbox, text).unwrap();
    for (value, refused) in [(1e-3, true), (0.5e-3, false)] {
        let f = Fmu::new("small-bore");
        assert_eq!(
            f.set_string("transmission_file", gearbox.to_str().unwrap()),
            OK
        );
        assert_eq!(f.set_real("mesh[1].bore_clearance", value), OK);
        let status = f.init(0.0);
        if refused {
            assert_eq!(status, ERROR, "{:?}", f.messages());
            assert!(
                f.logged("`mesh[1].bore_clearance` = 0.001 m")
                    && f.logged("at most 0.05 of its bore radius, 500.0 µm"),
                "{:?}",
                f.messages()
            );
        } else {
            assert!(status == OK || status == WARNING, "{:?}", f.messages());
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// The 1-DOF model (`model.dof` = 1) integrates one pair: the other six have no film, read 0
/// and raise no `regime_warning` (they once read `true`, and `logEvents` reported each as
/// "minimum film 0.0000 um … piezoviscous (EHL) or mixed lubrication is likely"). The
/// integrated pair (the 5th) has its film and no flag at idle.
#[test]
fn pairs_the_one_dof_model_does_not_integrate_raise_no_flag() {
    let f = Fmu::new("one-dof");
    assert_eq!(f.set_integer("model.dof", 1), OK);
    assert_eq!(f.set_integer("model.single_pair", 5), OK);
    assert_eq!(unsafe { fmi2SetDebugLogging(f.c, fmi2True, 0, null()) }, OK);
    assert_eq!(f.init(0.0), OK, "{:?}", f.messages());
    for k in 0..20 {
        assert_eq!(f.step(k as f64 * 1e-4, 1e-4), OK, "{:?}", f.messages());
    }
    let flag = |m: usize| {
        let mut v = 0;
        let s =
            unsafe { fmi2GetBoolean(f.c, &vr(&format!("mesh[{m}].regime_warning")), 1, &mut v) };
        assert_eq!(s, OK);
        v
    };
    for m in 1..=7 {
        let (_, film) = f.get_real(&format!("mesh[{m}].film_thickness"));
        if m == 5 {
            assert!(film > 1e-6, "mesh[5] film {film}");
        } else {
            assert_eq!(film, 0.0, "mesh[{m}]");
        }
        assert_eq!(flag(m), fmi2False, "mesh[{m}].regime_warning");
    }
    assert!(!f.logged("regime_warning on"), "{:?}", f.messages());
}

/// A master that holds every input between updates every 10th step (1e-4 s steps, 810 rpm with
/// the 2nd order at 420 rad/s²) sends, at its first update, an angle that jumps against the
/// motion the FMU integrated from the held speed, and the film shuts: Discard (a read-only
/// probe, session 34). A smaller communication step cannot help there, so the Discard says
/// the hold built the jump and how to avoid it; a master that sends consistent inputs at every
/// step runs the same case without any.
#[test]
fn a_discard_after_held_inputs_names_the_hold() {
    let w = variables::IDLE_SPEED_RAD_S;
    let (amplitude, omega) = (420.0, 2.0 * w);
    let kinematics = |t: f64| {
        (
            w * t + amplitude / omega.powi(2) * (1.0 - (omega * t).cos()),
            w + amplitude / omega * (omega * t).sin(),
            amplitude * (omega * t).cos(),
        )
    };
    let run = |hold: usize| -> (Vec<fmi2Status>, Fmu) {
        let f = Fmu::new("hold");
        assert_eq!(f.init(0.0), OK, "{:?}", f.messages());
        let mut statuses = Vec::new();
        for k in 0..30 {
            let t = k as f64 * 1e-4;
            if k % hold == 0 {
                let (angle, speed, acceleration) = kinematics(t);
                f.set_real("input_shaft.angle", angle);
                f.set_real("input_shaft.speed", speed);
                f.set_real("input_shaft.acceleration", acceleration);
            }
            let status = unsafe { fmi2DoStep(f.c, t, 1e-4, fmi2True) };
            statuses.push(status);
            if status == DISCARD {
                break;
            }
        }
        (statuses, f)
    };
    let (statuses, held) = run(10);
    assert_eq!(statuses.last(), Some(&DISCARD), "{statuses:?}");
    assert_eq!(statuses.len(), 11, "{statuses:?}");
    assert!(
        held.logged("the 9 step(s) before this one held input_shaft.angle")
            && held.logged("no smaller step removes"),
        "{:?}",
        held.messages()
    );
    let (statuses, driven) = run(1);
    assert!(statuses.iter().all(|s| *s == OK), "{statuses:?}");
    assert!(!driven.logged("held input_shaft.angle"));
}
