//! A hostile master (issue 6): random sequences of every exported fmi2 function with random
//! arguments, over a few instances at once, checked for "only status codes": no panic
//! crosses the boundary (it would abort this process), no fmi2Fatal (the FFI layer turns a
//! caught panic into fmi2Fatal, so one means a bug), no status outside fmi2OK..fmi2Error,
//! every logger call uses the "%s" format, strings handed back are valid C strings, and
//! fmi2Instantiate returns NULL or a working instance.
//!
//! What the random master does (a buggy but legal master, or one that passes NULL):
//! - NULL for every pointer argument, in any combination, also with n > 0;
//! - value references that exist, that do not (up to u32::MAX), of the wrong type;
//! - NaN, ±inf, ±1e300, f64::MAX, denormals, 0, -0, negative values for Reals; any i32;
//!   Booleans other than 0/1; strings that are NULL, empty, not UTF-8, `%s%n`, missing files,
//!   a malformed transmission file;
//! - calls in any state (illegal call sequences), steps with wrong communication points,
//!   zero, negative, NaN, infinite, denormal and absurd (1e300 s) step sizes;
//! - FMU states of another (live) instance, states overwritten in place, serialised states
//!   that are truncated, extended, corrupted in one byte or of another instance;
//! - wrong fmuType, GUID, resource location, instance name, NULL callback struct.
//!
//! Where the line is drawn (what it never does, because FMI 2.0 forbids the master to do it
//! and no FMU can defend against it): pass a freed or never-returned `fmi2Component` or
//! `fmi2FMUstate` (dangling pointers), arrays shorter than the count it passes, strings
//! without a terminating NUL, or a logger that is not a function. A freed instance's states
//! are freed before it (a master's duty), and every state left is freed at the end of a case.
//!
//! Budget: `PROPTEST_CASES` cases of up to 60 calls each; by default 5000 in release (about
//! 150 000 calls, ~22 s on the 2-core CI machine; 500 in a debug build). By hand, longer:
//! `scripts/fuzz.sh` (PROPTEST_CASES=100000, ~8 min) or `PROPTEST_CASES=N cargo test
//! --release --test robustness_fuzz -- --nocapture`. The run prints the status counts per
//! function and fails unless every interesting outcome was reached (a successful
//! initialisation, step, Discard, roll-back, deserialisation, rejected value...). A failure
//! prints the shrunk call sequence; `PROPTEST_RNG_SEED=n` fixes the seed.

mod robustness_support;

use std::ffi::{c_char, c_void, CStr, CString};
use std::ptr::{null, null_mut};

use proptest::prelude::*;
use proptest::test_runner::{Config as ProptestConfig, TestRunner};

use idle_rattle::fmi2::ffi::*;
use idle_rattle::fmi2::types::*;
use idle_rattle::fmi2::variables::{self, VARIABLE_COUNT};
use robustness_support::{file_uri, recording_logger, repo_resources, Recorder};

/// Cases when `PROPTEST_CASES` is not set: about 22 s in release on the 2-core CI machine
/// (4000 cases took 17.5 s); a tenth in a debug build.
const DEFAULT_CASES: u32 = if cfg!(debug_assertions) { 500 } else { 5000 };
/// Below this many cases the coverage check (every interesting status seen) is skipped.
const COVERAGE_MIN_CASES: u32 = 500;
/// Most calls in one case.
const MAX_CALLS: usize = 60;
/// Most instances alive at once.
const MAX_INSTANCES: usize = 3;

// ---------------------------------------------------------------------------------------
// The arguments
// ---------------------------------------------------------------------------------------

/// A C string argument.
#[derive(Debug, Clone)]
enum Text {
    Null,
    Bytes(Vec<u8>),
}

impl Text {
    fn s(s: &str) -> Self {
        Text::Bytes(s.as_bytes().to_vec())
    }
}

#[derive(Debug, Clone)]
enum Op {
    Instantiate {
        name: Text,
        fmu_type: u32,
        guid: Text,
        location: Text,
        callbacks: bool,
        logging_on: bool,
    },
    Free(u8),
    DebugLogging {
        c: u8,
        on: i32,
        categories: Option<Vec<Text>>,
    },
    Setup {
        c: u8,
        tolerance: Option<f64>,
        start: f64,
        stop: Option<f64>,
    },
    Enter(u8),
    Exit(u8),
    Terminate(u8),
    Reset(u8),
    GetReal {
        c: u8,
        vrs: Vec<u32>,
        null_vr: bool,
        null_values: bool,
    },
    GetInteger {
        c: u8,
        vrs: Vec<u32>,
        null_vr: bool,
        null_values: bool,
    },
    GetBoolean {
        c: u8,
        vrs: Vec<u32>,
        null_vr: bool,
        null_values: bool,
    },
    GetString {
        c: u8,
        vrs: Vec<u32>,
        null_vr: bool,
        null_values: bool,
    },
    SetReal {
        c: u8,
        vrs: Vec<u32>,
        values: Vec<f64>,
        null_vr: bool,
        null_values: bool,
    },
    SetInteger {
        c: u8,
        vrs: Vec<u32>,
        values: Vec<i32>,
        null_values: bool,
    },
    SetBoolean {
        c: u8,
        vrs: Vec<u32>,
        values: Vec<i32>,
        null_values: bool,
    },
    SetString {
        c: u8,
        vrs: Vec<u32>,
        values: Vec<Text>,
        null_values: bool,
    },
    DoStep {
        c: u8,
        at_current_time: bool,
        t: f64,
        h: f64,
        no_prior: i32,
    },
    CancelStep(u8),
    /// A well-behaved stretch: reset, setupExperiment(0), enter and exit initialisation mode.
    Init(u8),
    /// A plausible input change: oil temperature in [20, 80] °C, acceleration in ±500
    /// rad/s², speed in [70, 100] rad/s, or (which = 3, one time in two) an angle jump of
    /// 0.05 rad that the films cannot absorb (the next step is discarded).
    GoodInput {
        c: u8,
        which: u8,
        x: f64,
    },
    /// A well-behaved stretch: `n` steps of `h` from the current time, the input angle
    /// advanced by speed × h before each (consistent inputs).
    Steps {
        c: u8,
        n: u8,
        h: f64,
    },
    GetState {
        c: u8,
        null_slot: bool,
        overwrite: Option<u8>,
    },
    SetState {
        c: u8,
        state: Option<u8>,
    },
    FreeState {
        c: u8,
        null_slot: bool,
        state: Option<u8>,
    },
    Serialize {
        c: u8,
        state: Option<u8>,
        size_delta: i8,
        null_size: bool,
        null_buffer: bool,
    },
    Deserialize {
        c: u8,
        bytes: Option<u8>,
        mutation: Mutation,
        null_slot: bool,
        overwrite: Option<u8>,
    },
    /// A well-behaved round trip: serialise a state, deserialise it, set it.
    RoundTrip {
        c: u8,
        state: Option<u8>,
    },
    Status {
        c: u8,
        function: u8,
        kind: u32,
        null_value: bool,
    },
    Unsupported {
        c: u8,
        function: u8,
    },
    Platform,
}

/// What is done to a serialised state before it is handed back.
#[derive(Debug, Clone)]
enum Mutation {
    None,
    Truncate(usize),
    Extend(u8),
    FlipByte(usize, u8),
    Random(Vec<u8>),
}

fn component() -> impl Strategy<Value = u8> {
    // 255: NULL; otherwise an index into the live instances (NULL if there is none).
    prop_oneof![12 => 0u8..8, 1 => Just(255u8)]
}

fn state_index() -> impl Strategy<Value = Option<u8>> {
    prop_oneof![6 => (0u8..16).prop_map(Some), 1 => Just(None)]
}

fn value_reference() -> impl Strategy<Value = u32> {
    prop_oneof![
        8 => 0..(VARIABLE_COUNT as u32),
        1 => Just(VARIABLE_COUNT as u32),
        1 => any::<u32>(),
        1 => Just(u32::MAX),
    ]
}

fn value_references() -> impl Strategy<Value = Vec<u32>> {
    prop::collection::vec(value_reference(), 0..5)
}

fn real() -> impl Strategy<Value = f64> {
    prop_oneof![
        6 => -100.0..100.0f64,
        2 => 0.0..1e-3f64,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => Just(0.0),
        1 => Just(-0.0),
        1 => Just(1e300),
        1 => Just(-1e300),
        1 => Just(f64::MAX),
        1 => Just(f64::MIN_POSITIVE),
        1 => Just(5e-324),
        1 => Just(39.4),
        1 => Just(84.823),
        1 => Just(1e-9),
        1 => Just(1e-4),
        1 => Just(2000.0),
        1 => Just(-2000.0),
    ]
}

fn integer() -> impl Strategy<Value = i32> {
    prop_oneof![
        4 => -2i32..13,
        1 => any::<i32>(),
        1 => Just(i32::MIN),
        1 => Just(i32::MAX),
    ]
}

fn text() -> impl Strategy<Value = Text> {
    prop_oneof![
        1 => Just(Text::Null),
        1 => Just(Text::s("")),
        3 => Just(Text::s("reference-transaxle.toml")),
        1 => Just(Text::s("/nonexistent/gearbox.toml")),
        1 => Just(Text::s("%s%n%d#r1#")),
        1 => Just(Text::Bytes(vec![0xff, 0xfe, b'x'])),
        1 => Just(Text::s(MALFORMED_FILE_MARKER)),
        1 => prop::collection::vec(1u8..=255, 0..20).prop_map(Text::Bytes),
    ]
}

fn category() -> impl Strategy<Value = Text> {
    prop_oneof![
        4 => prop::sample::select(vec![
            "logStatusWarning",
            "logStatusError",
            "logStatusDiscard",
            "logStatusFatal",
            "logAll",
            "logSolver",
            "logEvents",
        ])
        .prop_map(Text::s),
        1 => Just(Text::s("logNothing")),
        1 => Just(Text::Null),
    ]
}

fn step_size() -> impl Strategy<Value = f64> {
    prop_oneof![
        8 => 1e-6..1e-4f64,
        1 => Just(0.0),
        1 => Just(-1e-4),
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(1e300),
        1 => Just(f64::MAX),
        1 => Just(5e-324),
        1 => Just(2e6),
    ]
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        3 => Just(Mutation::None),
        1 => any::<usize>().prop_map(Mutation::Truncate),
        1 => any::<u8>().prop_map(Mutation::Extend),
        2 => (any::<usize>(), 1u8..=255).prop_map(|(i, x)| Mutation::FlipByte(i, x)),
        1 => prop::collection::vec(any::<u8>(), 0..64).prop_map(Mutation::Random),
    ]
}

fn op() -> impl Strategy<Value = Op> {
    let get = || {
        (
            component(),
            value_references(),
            prop::bool::weighted(0.1),
            prop::bool::weighted(0.1),
        )
    };
    prop_oneof![
        3 => (
            prop_oneof![
                6 => Just(Text::s("fuzz")),
                1 => Just(Text::Null),
                1 => Just(Text::s("")),
                1 => Just(Text::Bytes(vec![0xc3, 0x28])),
            ],
            prop_oneof![8 => Just(fmi2Type_fmi2CoSimulation), 1 => Just(0u32), 1 => any::<u32>()],
            prop_oneof![
                8 => Just(Text::s(&variables::guid())),
                1 => Just(Text::Null),
                1 => Just(Text::s("{00000000-0000-0000-0000-000000000000}")),
            ],
            prop_oneof![
                6 => Just(Text::s(&file_uri(&repo_resources()))),
                1 => Just(Text::Null),
                1 => Just(Text::s("http://example.invalid/x")),
                1 => Just(Text::s("file://server/share")),
                1 => Just(Text::s("file:///nonexistent%20dir/%zz")),
            ],
            prop::bool::weighted(0.9),
            any::<bool>(),
        )
            .prop_map(|(name, fmu_type, guid, location, callbacks, logging_on)| Op::Instantiate {
                name,
                fmu_type,
                guid,
                location,
                callbacks,
                logging_on,
            }),
        1 => component().prop_map(Op::Free),
        1 => (
            component(),
            prop_oneof![Just(0), Just(1), any::<i32>()],
            prop::option::weighted(0.8, prop::collection::vec(category(), 0..4)),
        )
            .prop_map(|(c, on, categories)| Op::DebugLogging { c, on, categories }),
        2 => (
            component(),
            prop::option::of(real()),
            prop_oneof![4 => Just(0.0), 1 => real()],
            prop::option::weighted(0.3, real()),
        )
            .prop_map(|(c, tolerance, start, stop)| Op::Setup {
                c,
                tolerance,
                start,
                stop,
            }),
        2 => component().prop_map(Op::Enter),
        2 => component().prop_map(Op::Exit),
        1 => component().prop_map(Op::Terminate),
        4 => component().prop_map(Op::Reset),
        2 => get().prop_map(|(c, vrs, null_vr, null_values)| Op::GetReal {
            c,
            vrs,
            null_vr,
            null_values
        }),
        1 => get().prop_map(|(c, vrs, null_vr, null_values)| Op::GetInteger {
            c,
            vrs,
            null_vr,
            null_values
        }),
        1 => get().prop_map(|(c, vrs, null_vr, null_values)| Op::GetBoolean {
            c,
            vrs,
            null_vr,
            null_values
        }),
        1 => get().prop_map(|(c, vrs, null_vr, null_values)| Op::GetString {
            c,
            vrs,
            null_vr,
            null_values
        }),
        4 => (
            component(),
            prop::collection::vec((value_reference(), real()), 0..5),
            prop::bool::weighted(0.05),
            prop::bool::weighted(0.05),
        )
            .prop_map(|(c, pairs, null_vr, null_values)| {
                let (vrs, values) = pairs.into_iter().unzip();
                Op::SetReal {
                    c,
                    vrs,
                    values,
                    null_vr,
                    null_values,
                }
            }),
        1 => (
            component(),
            prop::collection::vec((value_reference(), integer()), 0..4),
            prop::bool::weighted(0.05),
        )
            .prop_map(|(c, pairs, null_values)| {
                let (vrs, values) = pairs.into_iter().unzip();
                Op::SetInteger {
                    c,
                    vrs,
                    values,
                    null_values,
                }
            }),
        1 => (
            component(),
            prop::collection::vec((value_reference(), integer()), 0..4),
            prop::bool::weighted(0.05),
        )
            .prop_map(|(c, pairs, null_values)| {
                let (vrs, values) = pairs.into_iter().unzip();
                Op::SetBoolean {
                    c,
                    vrs,
                    values,
                    null_values,
                }
            }),
        1 => (
            component(),
            prop::collection::vec((value_reference(), text()), 0..3),
            prop::bool::weighted(0.05),
        )
            .prop_map(|(c, pairs, null_values)| {
                let (vrs, values) = pairs.into_iter().unzip();
                Op::SetString {
                    c,
                    vrs,
                    values,
                    null_values,
                }
            }),
        3 => (
            component(),
            prop::bool::weighted(0.85),
            real(),
            step_size(),
            prop_oneof![Just(0), Just(1), any::<i32>()],
        )
            .prop_map(|(c, at_current_time, t, h, no_prior)| Op::DoStep {
                c,
                at_current_time,
                t,
                h,
                no_prior,
            }),
        1 => component().prop_map(Op::CancelStep),
        8 => component().prop_map(Op::Init),
        12 => (component(), 1u8..20, 1e-5..1e-4f64).prop_map(|(c, n, h)| Op::Steps { c, n, h }),
        4 => (component(), 0u8..4, 0.0..1.0f64).prop_map(|(c, which, x)| Op::GoodInput { c, which, x }),
        4 => (component(), prop::bool::weighted(0.05), prop::option::weighted(0.3, 0u8..16))
            .prop_map(|(c, null_slot, overwrite)| Op::GetState {
                c,
                null_slot,
                overwrite
            }),
        4 => (component(), state_index()).prop_map(|(c, state)| Op::SetState { c, state }),
        1 => (component(), prop::bool::weighted(0.05), state_index())
            .prop_map(|(c, null_slot, state)| Op::FreeState {
                c,
                null_slot,
                state
            }),
        2 => (
            component(),
            state_index(),
            prop_oneof![6 => Just(0i8), 1 => Just(-1i8), 1 => Just(1i8), 1 => any::<i8>()],
            prop::bool::weighted(0.05),
            prop::bool::weighted(0.05),
        )
            .prop_map(|(c, state, size_delta, null_size, null_buffer)| Op::Serialize {
                c,
                state,
                size_delta,
                null_size,
                null_buffer,
            }),
        2 => (
            component(),
            prop::option::weighted(0.9, 0u8..16),
            mutation(),
            prop::bool::weighted(0.05),
            prop::option::weighted(0.2, 0u8..16),
        )
            .prop_map(|(c, bytes, mutation, null_slot, overwrite)| Op::Deserialize {
                c,
                bytes,
                mutation,
                null_slot,
                overwrite,
            }),
        2 => (component(), 0u8..5, prop_oneof![4 => 0u32..5, 1 => any::<u32>()], prop::bool::weighted(0.1))
            .prop_map(|(c, function, kind, null_value)| Op::Status {
                c,
                function,
                kind,
                null_value
            }),
        1 => (component(), 0u8..3).prop_map(|(c, function)| Op::Unsupported { c, function }),
        3 => (component(), state_index()).prop_map(|(c, state)| Op::RoundTrip { c, state }),
        1 => Just(Op::Platform),
    ]
}

// ---------------------------------------------------------------------------------------
// The master
// ---------------------------------------------------------------------------------------

/// Stands for the path of a malformed transmission file in a generated string.
const MALFORMED_FILE_MARKER: &str = "<malformed transmission file>";

fn malformed_file() -> String {
    let path = std::env::temp_dir().join(format!(
        "idle-rattle-fuzz-{}-malformed.toml",
        std::process::id()
    ));
    if !path.is_file() {
        let text = include_str!("../resources/reference-transaxle.toml").replacen(
            "backlash_um = ",
            "backlash_um = -",
            1,
        );
        std::fs::write(&path, text).expect("write the malformed file");
    }
    path.display().to_string()
}

/// A C string that lives as long as the call.
struct CText(Option<CString>);

impl CText {
    fn new(t: &Text) -> Self {
        match t {
            Text::Null => CText(None),
            Text::Bytes(b) if b == MALFORMED_FILE_MARKER.as_bytes() => {
                CText(CString::new(malformed_file()).ok())
            }
            Text::Bytes(b) => {
                let clean: Vec<u8> = b.iter().copied().filter(|&x| x != 0).collect();
                CText(CString::new(clean).ok())
            }
        }
    }

    fn ptr(&self) -> *const c_char {
        self.0.as_ref().map_or(null(), |c| c.as_ptr())
    }
}

struct Live {
    c: fmi2Component,
    recorder: Box<Recorder>,
    _functions: Box<fmi2CallbackFunctions>,
}

struct Master {
    instances: Vec<Live>,
    /// Live FMU states, with the index of the instance that made each.
    states: Vec<(fmi2FMUstate, fmi2Component)>,
    /// Serialised states collected so far.
    buffers: Vec<Vec<u8>>,
    calls: u64,
}

/// Status counts per function over the whole run (coverage: the fuzz must reach the
/// interesting states, not only bounce off errors).
static COUNTS: std::sync::Mutex<Vec<(&'static str, [u64; 4])>> = std::sync::Mutex::new(Vec::new());

/// Every logger call recorded used the "%s" format and a `log…` category, and none was at
/// fmi2Fatal: the FMU logs at that level only for a panic caught at the C boundary (a bug),
/// which a NULL from `fmi2Instantiate` would otherwise hide, since it has no status.
fn check_messages(recorder: &Recorder) -> Result<(), TestCaseError> {
    let messages = recorder.messages.lock().map_err(|_| {
        TestCaseError::fail("logger mutex poisoned (the logger was called re-entrantly?)")
    })?;
    for m in messages.iter() {
        prop_assert_eq!(&m.format, "%s");
        prop_assert!(
            m.status <= fmi2Status_fmi2Error,
            "a logStatusFatal line (a caught panic: a bug): {:?}",
            m
        );
        prop_assert!(m.category.starts_with("log"), "{:?}", m);
    }
    Ok(())
}

fn check_status(what: &'static str, status: fmi2Status) -> Result<(), TestCaseError> {
    prop_assert!(
        status <= fmi2Status_fmi2Error,
        "{what} returned status {status} (fmi2Fatal means a panic was caught: a bug)"
    );
    if let Ok(mut counts) = COUNTS.lock() {
        let index = match counts.iter().position(|(w, _)| *w == what) {
            Some(i) => i,
            None => {
                counts.push((what, [0; 4]));
                counts.len() - 1
            }
        };
        counts[index].1[status as usize] += 1;
    }
    Ok(())
}

/// How often `what` returned `status` so far.
fn count(what: &str, status: fmi2Status) -> u64 {
    COUNTS
        .lock()
        .ok()
        .and_then(|c| {
            c.iter()
                .find(|(w, _)| *w == what)
                .map(|(_, n)| n[status as usize])
        })
        .unwrap_or(0)
}

fn pointer_or_null<T>(v: &[T], pass_null: bool) -> *const T {
    if pass_null {
        null()
    } else {
        v.as_ptr()
    }
}

fn pointer_or_null_mut<T>(v: &mut [T], pass_null: bool) -> *mut T {
    if pass_null {
        null_mut()
    } else {
        v.as_mut_ptr()
    }
}

impl Master {
    fn new() -> Self {
        Self {
            instances: Vec::new(),
            states: Vec::new(),
            buffers: Vec::new(),
            calls: 0,
        }
    }

    fn component(&self, index: u8) -> fmi2Component {
        if index == 255 || self.instances.is_empty() {
            return null_mut();
        }
        self.instances[usize::from(index) % self.instances.len()].c
    }

    fn state(&self, index: Option<u8>) -> fmi2FMUstate {
        match index {
            Some(i) if !self.states.is_empty() => self.states[usize::from(i) % self.states.len()].0,
            _ => null_mut(),
        }
    }

    fn apply(&mut self, op: &Op) -> Result<(), TestCaseError> {
        self.calls += 1;
        unsafe {
            match op {
                Op::Instantiate {
                    name,
                    fmu_type,
                    guid,
                    location,
                    callbacks,
                    logging_on,
                } => {
                    if self.instances.len() >= MAX_INSTANCES {
                        return Ok(());
                    }
                    let recorder = Box::new(Recorder::default());
                    let functions = Box::new(fmi2CallbackFunctions {
                        logger: recording_logger(),
                        allocateMemory: None,
                        freeMemory: None,
                        stepFinished: None,
                        componentEnvironment: &*recorder as *const Recorder as *mut c_void,
                    });
                    let (name, guid, location) =
                        (CText::new(name), CText::new(guid), CText::new(location));
                    let c = fmi2Instantiate(
                        name.ptr(),
                        *fmu_type,
                        guid.ptr(),
                        location.ptr(),
                        if *callbacks { &*functions } else { null() },
                        fmi2False,
                        fmi2Boolean::from(*logging_on),
                    );
                    if c.is_null() {
                        // No instance, so no status to check: a panic caught inside
                        // fmi2Instantiate shows only as its logStatusFatal line.
                        check_messages(&recorder)?;
                    } else {
                        // A returned instance must work (this call changes nothing: the same
                        // debug setting as at instantiation).
                        let s = fmi2SetDebugLogging(c, fmi2Boolean::from(*logging_on), 0, null());
                        prop_assert_eq!(s, fmi2Status_fmi2OK, "first call on a new instance");
                        self.instances.push(Live {
                            c,
                            recorder,
                            _functions: functions,
                        });
                    }
                }
                Op::Free(i) => {
                    let c = self.component(*i);
                    if c.is_null() {
                        fmi2FreeInstance(c);
                        return Ok(());
                    }
                    // A master frees its states before the instance.
                    self.free_states_of(c)?;
                    fmi2FreeInstance(c);
                    // What it logged up to and during its release, before its recorder goes.
                    if let Some(live) = self.instances.iter().find(|l| l.c == c) {
                        check_messages(&live.recorder)?;
                    }
                    self.instances.retain(|l| l.c != c);
                }
                Op::DebugLogging { c, on, categories } => {
                    let c = self.component(*c);
                    let status = match categories {
                        None => fmi2SetDebugLogging(c, *on, 2, null()),
                        Some(list) => {
                            let texts: Vec<CText> = list.iter().map(CText::new).collect();
                            let ptrs: Vec<*const c_char> = texts.iter().map(|t| t.ptr()).collect();
                            fmi2SetDebugLogging(c, *on, ptrs.len(), ptrs.as_ptr())
                        }
                    };
                    check_status("fmi2SetDebugLogging", status)?;
                }
                Op::Setup {
                    c,
                    tolerance,
                    start,
                    stop,
                } => {
                    let s = fmi2SetupExperiment(
                        self.component(*c),
                        fmi2Boolean::from(tolerance.is_some()),
                        tolerance.unwrap_or(f64::NAN),
                        *start,
                        fmi2Boolean::from(stop.is_some()),
                        stop.unwrap_or(f64::NAN),
                    );
                    check_status("fmi2SetupExperiment", s)?;
                }
                Op::Enter(c) => check_status(
                    "fmi2EnterInitializationMode",
                    fmi2EnterInitializationMode(self.component(*c)),
                )?,
                Op::Exit(c) => check_status(
                    "fmi2ExitInitializationMode",
                    fmi2ExitInitializationMode(self.component(*c)),
                )?,
                Op::Terminate(c) => {
                    check_status("fmi2Terminate", fmi2Terminate(self.component(*c)))?
                }
                Op::Reset(c) => check_status("fmi2Reset", fmi2Reset(self.component(*c)))?,
                Op::GetReal {
                    c,
                    vrs,
                    null_vr,
                    null_values,
                } => {
                    let mut out = vec![0.0; vrs.len()];
                    let s = fmi2GetReal(
                        self.component(*c),
                        pointer_or_null(vrs, *null_vr),
                        vrs.len(),
                        pointer_or_null_mut(&mut out, *null_values),
                    );
                    check_status("fmi2GetReal", s)?;
                }
                Op::GetInteger {
                    c,
                    vrs,
                    null_vr,
                    null_values,
                } => {
                    let mut out = vec![0; vrs.len()];
                    let s = fmi2GetInteger(
                        self.component(*c),
                        pointer_or_null(vrs, *null_vr),
                        vrs.len(),
                        pointer_or_null_mut(&mut out, *null_values),
                    );
                    check_status("fmi2GetInteger", s)?;
                }
                Op::GetBoolean {
                    c,
                    vrs,
                    null_vr,
                    null_values,
                } => {
                    let mut out = vec![7; vrs.len()];
                    let s = fmi2GetBoolean(
                        self.component(*c),
                        pointer_or_null(vrs, *null_vr),
                        vrs.len(),
                        pointer_or_null_mut(&mut out, *null_values),
                    );
                    check_status("fmi2GetBoolean", s)?;
                    if s == fmi2Status_fmi2OK && !*null_values {
                        prop_assert!(out.iter().all(|&b| b == 0 || b == 1), "{out:?}");
                    }
                }
                Op::GetString {
                    c,
                    vrs,
                    null_vr,
                    null_values,
                } => {
                    let mut out: Vec<fmi2String> = vec![null(); vrs.len()];
                    let s = fmi2GetString(
                        self.component(*c),
                        pointer_or_null(vrs, *null_vr),
                        vrs.len(),
                        pointer_or_null_mut(&mut out, *null_values),
                    );
                    check_status("fmi2GetString", s)?;
                    if s == fmi2Status_fmi2OK && !*null_values {
                        for p in &out {
                            prop_assert!(!p.is_null(), "fmi2GetString returned NULL");
                            let _ = CStr::from_ptr(*p).to_bytes().len();
                        }
                    }
                }
                Op::SetReal {
                    c,
                    vrs,
                    values,
                    null_vr,
                    null_values,
                } => {
                    let s = fmi2SetReal(
                        self.component(*c),
                        pointer_or_null(vrs, *null_vr),
                        vrs.len(),
                        pointer_or_null(values, *null_values),
                    );
                    check_status("fmi2SetReal", s)?;
                }
                Op::SetInteger {
                    c,
                    vrs,
                    values,
                    null_values,
                } => {
                    let s = fmi2SetInteger(
                        self.component(*c),
                        vrs.as_ptr(),
                        vrs.len(),
                        pointer_or_null(values, *null_values),
                    );
                    check_status("fmi2SetInteger", s)?;
                }
                Op::SetBoolean {
                    c,
                    vrs,
                    values,
                    null_values,
                } => {
                    let s = fmi2SetBoolean(
                        self.component(*c),
                        vrs.as_ptr(),
                        vrs.len(),
                        pointer_or_null(values, *null_values),
                    );
                    check_status("fmi2SetBoolean", s)?;
                }
                Op::SetString {
                    c,
                    vrs,
                    values,
                    null_values,
                } => {
                    let texts: Vec<CText> = values.iter().map(CText::new).collect();
                    let ptrs: Vec<fmi2String> = texts.iter().map(|t| t.ptr()).collect();
                    let s = fmi2SetString(
                        self.component(*c),
                        vrs.as_ptr(),
                        vrs.len(),
                        pointer_or_null(&ptrs, *null_values),
                    );
                    check_status("fmi2SetString", s)?;
                }
                Op::DoStep {
                    c,
                    at_current_time,
                    t,
                    h,
                    no_prior,
                } => {
                    let c = self.component(*c);
                    let mut now = *t;
                    if *at_current_time {
                        let mut last = 0.0;
                        let s =
                            fmi2GetRealStatus(c, fmi2StatusKind_fmi2LastSuccessfulTime, &mut last);
                        check_status("fmi2GetRealStatus", s)?;
                        if s == fmi2Status_fmi2OK {
                            now = last;
                        }
                    }
                    check_status("fmi2DoStep", fmi2DoStep(c, now, *h, *no_prior))?;
                }
                Op::CancelStep(c) => {
                    check_status("fmi2CancelStep", fmi2CancelStep(self.component(*c)))?
                }
                Op::Init(c) => {
                    let c = self.component(*c);
                    check_status("fmi2Reset", fmi2Reset(c))?;
                    let s = fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0);
                    check_status("fmi2SetupExperiment", s)?;
                    let s = fmi2EnterInitializationMode(c);
                    check_status("fmi2EnterInitializationMode", s)?;
                    let s = fmi2ExitInitializationMode(c);
                    check_status("fmi2ExitInitializationMode", s)?;
                }
                Op::GoodInput { c, which, x } => {
                    let c = self.component(*c);
                    let (name, value) = match which {
                        0 => ("oil_temperature", 20.0 + 60.0 * x),
                        1 => ("input_shaft.acceleration", -500.0 + 1000.0 * x),
                        2 => ("input_shaft.speed", 70.0 + 30.0 * x),
                        _ => ("input_shaft.angle", f64::NAN),
                    };
                    let vr = variables::by_name(name).map_or(0, |v| v.value_reference);
                    let value = if value.is_nan() {
                        let mut angle = 0.0;
                        let s = fmi2GetReal(c, &vr, 1, &mut angle);
                        check_status("fmi2GetReal", s)?;
                        angle + if *x < 0.5 { 0.05 } else { 0.0 }
                    } else {
                        value
                    };
                    check_status("fmi2SetReal", fmi2SetReal(c, &vr, 1, &value))?;
                }
                Op::Steps { c, n, h } => {
                    let c = self.component(*c);
                    let vrs = [
                        variables::by_name("input_shaft.angle").map_or(0, |v| v.value_reference),
                        variables::by_name("input_shaft.speed").map_or(0, |v| v.value_reference),
                    ];
                    for _ in 0..*n {
                        let mut now = 0.0;
                        let s =
                            fmi2GetRealStatus(c, fmi2StatusKind_fmi2LastSuccessfulTime, &mut now);
                        check_status("fmi2GetRealStatus", s)?;
                        let mut kinematics = [0.0; 2];
                        let s = fmi2GetReal(c, vrs.as_ptr(), 2, kinematics.as_mut_ptr());
                        check_status("fmi2GetReal", s)?;
                        if s != fmi2Status_fmi2OK {
                            break;
                        }
                        let s = fmi2DoStep(c, now, *h, fmi2False);
                        check_status("fmi2DoStep", s)?;
                        if s > fmi2Status_fmi2Warning {
                            break;
                        }
                        // The angle at the next point, from the speed (consistent).
                        let next = [kinematics[0] + kinematics[1] * h, kinematics[1]];
                        let s = fmi2SetReal(c, vrs.as_ptr(), 2, next.as_ptr());
                        check_status("fmi2SetReal", s)?;
                    }
                }
                Op::GetState {
                    c,
                    null_slot,
                    overwrite,
                } => {
                    let c = self.component(*c);
                    if *null_slot {
                        check_status("fmi2GetFMUstate", fmi2GetFMUstate(c, null_mut()))?;
                        return Ok(());
                    }
                    let existing = overwrite.map(|i| self.state(Some(i))).unwrap_or(null_mut());
                    let mut slot = existing;
                    let s = fmi2GetFMUstate(c, &mut slot);
                    check_status("fmi2GetFMUstate", s)?;
                    if existing.is_null() {
                        if s == fmi2Status_fmi2OK {
                            prop_assert!(!slot.is_null());
                            self.states.push((slot, c));
                        } else {
                            prop_assert!(slot.is_null(), "a failed call returned a state");
                        }
                    } else {
                        prop_assert!(slot == existing, "the state was to be overwritten in place");
                    }
                }
                Op::SetState { c, state } => {
                    let s = fmi2SetFMUstate(self.component(*c), self.state(*state));
                    check_status("fmi2SetFMUstate", s)?;
                }
                Op::FreeState {
                    c,
                    null_slot,
                    state,
                } => {
                    let c = self.component(*c);
                    if *null_slot {
                        check_status("fmi2FreeFMUstate", fmi2FreeFMUstate(c, null_mut()))?;
                        return Ok(());
                    }
                    let target = self.state(*state);
                    let mut slot = target;
                    let s = fmi2FreeFMUstate(c, &mut slot);
                    check_status("fmi2FreeFMUstate", s)?;
                    if s == fmi2Status_fmi2OK && !target.is_null() {
                        prop_assert!(slot.is_null(), "a freed state's slot must be NULL");
                        self.states.retain(|(p, _)| *p != target);
                    }
                }
                Op::Serialize {
                    c,
                    state,
                    size_delta,
                    null_size,
                    null_buffer,
                } => {
                    let c = self.component(*c);
                    let state = self.state(*state);
                    let mut size = 0usize;
                    let s = fmi2SerializedFMUstateSize(
                        c,
                        state,
                        if *null_size { null_mut() } else { &mut size },
                    );
                    check_status("fmi2SerializedFMUstateSize", s)?;
                    if s != fmi2Status_fmi2OK || *null_size {
                        return Ok(());
                    }
                    let len = size.saturating_add_signed(isize::from(*size_delta));
                    let mut buffer = vec![0u8; len];
                    let s = fmi2SerializeFMUstate(
                        c,
                        state,
                        if *null_buffer {
                            null_mut()
                        } else {
                            buffer.as_mut_ptr() as *mut fmi2Byte
                        },
                        len,
                    );
                    check_status("fmi2SerializeFMUstate", s)?;
                    if s == fmi2Status_fmi2OK && self.buffers.len() < 16 {
                        self.buffers.push(buffer);
                    }
                }
                Op::Deserialize {
                    c,
                    bytes,
                    mutation,
                    null_slot,
                    overwrite,
                } => {
                    let c = self.component(*c);
                    let mut data = match bytes {
                        Some(i) if !self.buffers.is_empty() => {
                            self.buffers[usize::from(*i) % self.buffers.len()].clone()
                        }
                        _ => Vec::new(),
                    };
                    match mutation {
                        Mutation::None => {}
                        Mutation::Truncate(n) => {
                            let keep = if data.is_empty() { 0 } else { n % data.len() };
                            data.truncate(keep);
                        }
                        Mutation::Extend(x) => data.push(*x),
                        Mutation::FlipByte(i, x) => {
                            if !data.is_empty() {
                                let k = i % data.len();
                                data[k] ^= x;
                            }
                        }
                        Mutation::Random(r) => data = r.clone(),
                    }
                    if *null_slot {
                        let s = fmi2DeSerializeFMUstate(
                            c,
                            data.as_ptr() as *const fmi2Byte,
                            data.len(),
                            null_mut(),
                        );
                        check_status("fmi2DeSerializeFMUstate", s)?;
                        return Ok(());
                    }
                    let existing = overwrite.map(|i| self.state(Some(i))).unwrap_or(null_mut());
                    let mut slot = existing;
                    let s = fmi2DeSerializeFMUstate(
                        c,
                        data.as_ptr() as *const fmi2Byte,
                        data.len(),
                        &mut slot,
                    );
                    check_status("fmi2DeSerializeFMUstate", s)?;
                    if existing.is_null() {
                        if s == fmi2Status_fmi2OK {
                            prop_assert!(!slot.is_null());
                            self.states.push((slot, c));
                        } else {
                            prop_assert!(slot.is_null(), "a rejected state was returned");
                        }
                    } else {
                        prop_assert!(slot == existing, "the state was to be overwritten in place");
                    }
                }
                Op::RoundTrip { c, state } => {
                    let c = self.component(*c);
                    let state = self.state(*state);
                    let mut size = 0usize;
                    let s = fmi2SerializedFMUstateSize(c, state, &mut size);
                    check_status("fmi2SerializedFMUstateSize", s)?;
                    if s != fmi2Status_fmi2OK {
                        return Ok(());
                    }
                    let mut buffer = vec![0u8; size];
                    let s =
                        fmi2SerializeFMUstate(c, state, buffer.as_mut_ptr() as *mut fmi2Byte, size);
                    check_status("fmi2SerializeFMUstate", s)?;
                    prop_assert_eq!(s, fmi2Status_fmi2OK, "serialise after a successful size");
                    let mut copy: fmi2FMUstate = null_mut();
                    let s = fmi2DeSerializeFMUstate(
                        c,
                        buffer.as_ptr() as *const fmi2Byte,
                        size,
                        &mut copy,
                    );
                    check_status("fmi2DeSerializeFMUstate", s)?;
                    prop_assert_eq!(s, fmi2Status_fmi2OK, "deserialise own bytes");
                    self.states.push((copy, c));
                    check_status("fmi2SetFMUstate", fmi2SetFMUstate(c, copy))?;
                    if self.buffers.len() < 16 {
                        self.buffers.push(buffer);
                    }
                }
                Op::Status {
                    c,
                    function,
                    kind,
                    null_value,
                } => {
                    let c = self.component(*c);
                    let s = match function {
                        0 => {
                            let mut v = 0;
                            fmi2GetStatus(c, *kind, if *null_value { null_mut() } else { &mut v })
                        }
                        1 => {
                            let mut v = 0.0;
                            fmi2GetRealStatus(
                                c,
                                *kind,
                                if *null_value { null_mut() } else { &mut v },
                            )
                        }
                        2 => {
                            let mut v = 0;
                            fmi2GetIntegerStatus(
                                c,
                                *kind,
                                if *null_value { null_mut() } else { &mut v },
                            )
                        }
                        3 => {
                            let mut v = 0;
                            fmi2GetBooleanStatus(
                                c,
                                *kind,
                                if *null_value { null_mut() } else { &mut v },
                            )
                        }
                        _ => {
                            let mut v: fmi2String = null();
                            let s = fmi2GetStringStatus(
                                c,
                                *kind,
                                if *null_value { null_mut() } else { &mut v },
                            );
                            if !v.is_null() {
                                let _ = CStr::from_ptr(v).to_bytes().len();
                            }
                            s
                        }
                    };
                    check_status("fmi2Get*Status", s)?;
                }
                Op::Unsupported { c, function } => {
                    let c = self.component(*c);
                    let s = match function {
                        0 => fmi2GetDirectionalDerivative(
                            c,
                            null(),
                            3,
                            null(),
                            3,
                            null(),
                            null_mut(),
                        ),
                        1 => fmi2SetRealInputDerivatives(c, null(), 2, null(), null()),
                        _ => fmi2GetRealOutputDerivatives(c, null(), 2, null(), null_mut()),
                    };
                    check_status("unsupported function", s)?;
                    prop_assert_eq!(s, fmi2Status_fmi2Error);
                }
                Op::Platform => {
                    prop_assert_eq!(CStr::from_ptr(fmi2GetVersion()).to_bytes(), b"2.0");
                    prop_assert_eq!(
                        CStr::from_ptr(fmi2GetTypesPlatform()).to_bytes(),
                        b"default"
                    );
                }
            }
        }
        Ok(())
    }

    /// Free the states made by `c` through `c` (or through a fresh instance, if `c` refuses).
    fn free_states_of(&mut self, c: fmi2Component) -> Result<(), TestCaseError> {
        let mine: Vec<fmi2FMUstate> = self
            .states
            .iter()
            .filter(|(_, owner)| *owner == c)
            .map(|(s, _)| *s)
            .collect();
        for state in mine {
            let mut slot = state;
            let s = unsafe { fmi2FreeFMUstate(c, &mut slot) };
            check_status("fmi2FreeFMUstate", s)?;
            if s != fmi2Status_fmi2OK {
                // The instance is in a state that cannot free (Fatal would be a bug and is
                // caught above; in Error it can): use a fresh instance.
                let helper = Self::helper_instance();
                let mut slot = state;
                let s = unsafe { fmi2FreeFMUstate(helper.c, &mut slot) };
                unsafe { fmi2FreeInstance(helper.c) };
                prop_assert_eq!(s, fmi2Status_fmi2OK);
            }
            self.states.retain(|(p, _)| *p != state);
        }
        Ok(())
    }

    fn helper_instance() -> Live {
        let recorder = Box::new(Recorder::default());
        let functions = Box::new(fmi2CallbackFunctions {
            logger: recording_logger(),
            allocateMemory: None,
            freeMemory: None,
            stepFinished: None,
            componentEnvironment: &*recorder as *const Recorder as *mut c_void,
        });
        let name = CString::new("helper").unwrap();
        let guid = CString::new(variables::guid()).unwrap();
        let c = unsafe {
            fmi2Instantiate(
                name.as_ptr(),
                fmi2Type_fmi2CoSimulation,
                guid.as_ptr(),
                null(),
                &*functions,
                fmi2False,
                fmi2False,
            )
        };
        assert!(!c.is_null());
        Live {
            c,
            recorder,
            _functions: functions,
        }
    }

    /// Every logger call of every live instance passes [`check_messages`].
    fn check_logs(&self) -> Result<(), TestCaseError> {
        for live in &self.instances {
            check_messages(&live.recorder)?;
        }
        Ok(())
    }

    /// End of a case: free every state and instance.
    fn finish(mut self) -> Result<(), TestCaseError> {
        self.check_logs()?;
        let components: Vec<fmi2Component> = self.instances.iter().map(|l| l.c).collect();
        for c in components {
            self.free_states_of(c)?;
        }
        // States whose maker was freed already were freed with it; any others (made by an
        // instance that refused to free) through a helper.
        if !self.states.is_empty() {
            let helper = Self::helper_instance();
            for (state, _) in std::mem::take(&mut self.states) {
                let mut slot = state;
                let s = unsafe { fmi2FreeFMUstate(helper.c, &mut slot) };
                prop_assert_eq!(s, fmi2Status_fmi2OK);
            }
            unsafe { fmi2FreeInstance(helper.c) };
        }
        for live in self.instances.drain(..) {
            unsafe { fmi2FreeInstance(live.c) };
        }
        Ok(())
    }
}

/// The log check refuses a logStatusFatal line, what a panic caught in `fmi2Instantiate`
/// leaves as its only trace, and passes the levels up to fmi2Error.
#[test]
fn the_log_check_refuses_a_fatal_line() {
    let line = |status, category: &str| robustness_support::Message {
        instance: "fuzz".into(),
        status,
        category: category.into(),
        format: "%s".into(),
        text: "fmi2Instantiate: internal error (panic: injected)".into(),
    };
    let recorder = Recorder::default();
    recorder
        .messages
        .lock()
        .unwrap()
        .push(line(fmi2Status_fmi2Error, "logStatusError"));
    assert!(check_messages(&recorder).is_ok());
    recorder
        .messages
        .lock()
        .unwrap()
        .push(line(fmi2Status_fmi2Fatal, "logStatusFatal"));
    let refused = check_messages(&recorder).expect_err("a fatal line must fail the case");
    assert!(refused.to_string().contains("logStatusFatal"), "{refused}");
}

#[test]
fn random_call_sequences_return_only_status_codes() {
    let cases = std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(DEFAULT_CASES);
    let config = ProptestConfig {
        cases,
        failure_persistence: None,
        max_shrink_iters: 2000,
        ..ProptestConfig::default()
    };
    let mut runner = TestRunner::new(config);
    let started = std::time::Instant::now();
    let calls = std::cell::Cell::new(0u64);
    let result = runner.run(&prop::collection::vec(op(), 1..MAX_CALLS), |ops| {
        let mut master = Master::new();
        // A first instance most of the time, so that most calls reach one.
        master.apply(&Op::Instantiate {
            name: Text::s("first"),
            fmu_type: fmi2Type_fmi2CoSimulation,
            guid: Text::s(&variables::guid()),
            location: Text::s(&file_uri(&repo_resources())),
            callbacks: true,
            logging_on: false,
        })?;
        for op in &ops {
            master.apply(op)?;
        }
        calls.set(calls.get() + master.calls);
        master.finish()
    });
    eprintln!(
        "robustness_fuzz: {cases} cases, {} calls in {:.1} s; status counts [OK, Warning, \
         Discard, Error] per function:",
        calls.get(),
        started.elapsed().as_secs_f64()
    );
    if let Ok(counts) = COUNTS.lock() {
        for (what, n) in counts.iter() {
            eprintln!("  {what:32} {n:?}");
        }
    }
    if let Err(e) = result {
        panic!("{e}");
    }
    // The run must have reached the interesting states (else it only bounced off errors).
    if cases >= COVERAGE_MIN_CASES {
        for (what, status) in [
            ("fmi2ExitInitializationMode", fmi2Status_fmi2OK),
            ("fmi2DoStep", fmi2Status_fmi2OK),
            ("fmi2DoStep", fmi2Status_fmi2Discard),
            ("fmi2DoStep", fmi2Status_fmi2Error),
            ("fmi2SetFMUstate", fmi2Status_fmi2OK),
            ("fmi2SerializeFMUstate", fmi2Status_fmi2OK),
            ("fmi2DeSerializeFMUstate", fmi2Status_fmi2OK),
            ("fmi2DeSerializeFMUstate", fmi2Status_fmi2Error),
            ("fmi2SetReal", fmi2Status_fmi2OK),
            ("fmi2SetReal", fmi2Status_fmi2Error),
        ] {
            assert!(
                count(what, status) > 0,
                "coverage: {what} never returned status {status}"
            );
        }
    }
    let _ = std::fs::remove_file(std::env::temp_dir().join(format!(
        "idle-rattle-fuzz-{}-malformed.toml",
        std::process::id()
    )));
}
