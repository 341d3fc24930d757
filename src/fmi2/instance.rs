//! The generic FMI 2.0 co-simulation instance: state machine, status escalation, variable
//! access rules, time handling, FMU-state snapshots. The model behind it implements
//! [`FmuModel`]; the exported C functions in [`super::ffi`] only convert pointers and
//! delegate here.
//!
//! State machine (FMI 2.0 section 4.2.4, masks as in the Reference FMUs):
//! `Instantiated → (fmi2SetupExperiment) → InitializationMode → StepComplete ⇄ (fmi2DoStep)
//! → Terminated`, with `StepFailed` after `fmi2Discard`, `Error` after any `fmi2Error` and
//! `Fatal` after any `fmi2Fatal`. A call in a state that does not allow it logs "illegal call
//! sequence" and returns `fmi2Error`. In `Error` the instance can only be read, reset, freed or
//! rolled back with `fmi2SetFMUstate`.
//!
//! Time: the FMU keeps its own clock `t = origin + n·h` (re-based when the step size changes),
//! never an accumulated sum; the master's `currentCommunicationPoint` must equal it to within
//! [`TIME_TOLERANCE`] relative (to the larger of |t| and h).

use std::ffi::CString;
use std::path::PathBuf;

use super::logger::{LogCategory, Logger, Status};
use super::state::{self, ByteReader, ByteWriter, Snapshot, SNAPSHOT_MAGIC};
use super::types::fmi2CallbackFunctions;
use super::variables::{self, Causality, VarType, Variability, Variable};

/// Relative tolerance on communication points.
pub const TIME_TOLERANCE: f64 = 1e-9;

/// Largest |time| \[s\] the FMU accepts for `startTime`, `stopTime` and the end of a
/// communication step: 10⁶ s (11.6 days). At 10⁶ s one unit in the last place of an f64 is
/// 1.16e-10 s, about the integrator's smallest substep (1e-10 s), so beyond it substeps
/// would no longer advance the time; and a finite but absurd step (1e300 s) would otherwise
/// keep the integrator busy forever instead of returning a status.
pub const MAX_TIME: f64 = 1.0e6;

/// Name of the one function whose trace is written after its body.
const SET_DEBUG_LOGGING: &str = "fmi2SetDebugLogging";

/// Marks a live instance (best-effort check of the `fmi2Component` handed back by the master).
pub const INSTANCE_MAGIC: u64 = 0x4944_4c45_5241_5454; // "IDLERATT"

/// Why a model could not complete a communication step.
#[derive(Debug, Clone, PartialEq)]
pub enum StepFailure {
    /// The model cannot continue past `time` (the state is that of `time`): `fmi2Discard`.
    Discard { time: f64, message: String },
    /// Anything else: `fmi2Error`.
    Error(String),
}

/// What the generic instance needs from a model. Getters take `may_initialize`: `true` in
/// initialization mode, where reading an initial unknown may build the model first.
pub trait FmuModel: Clone + Sized {
    /// The model with every variable at its start value.
    fn new(resources: Option<PathBuf>) -> Self;
    /// `fmi2SetupExperiment`'s start time.
    fn set_start_time(&mut self, start_time: f64);
    /// Validate a value before anything is changed (message names variable, value, rule).
    fn check_real(&self, var: &Variable, value: f64) -> Result<(), String>;
    fn check_integer(&self, var: &Variable, value: i32) -> Result<(), String>;
    fn check_boolean(&self, var: &Variable, value: bool) -> Result<(), String>;
    fn check_string(&self, var: &Variable, value: &str) -> Result<(), String>;
    /// Apply a value that passed its check.
    fn set_real(&mut self, var: &Variable, value: f64);
    fn set_integer(&mut self, var: &Variable, value: i32);
    fn set_boolean(&mut self, var: &Variable, value: bool);
    fn set_string(&mut self, var: &Variable, value: &str);
    fn get_real(&mut self, var: &Variable, may_initialize: bool) -> Result<f64, String>;
    fn get_integer(&mut self, var: &Variable, may_initialize: bool) -> Result<i32, String>;
    fn get_boolean(&mut self, var: &Variable, may_initialize: bool) -> Result<bool, String>;
    fn get_string(&mut self, var: &Variable) -> Result<String, String>;
    /// `fmi2ExitInitializationMode`: build and initialise with the current values; returns
    /// `Warning` when warnings were logged.
    fn initialize(&mut self, logger: &Logger) -> Result<Status, String>;
    /// Advance to `t_end` with the current inputs; `Ok(Status::Warning)` when the step
    /// completed but a warning was logged (e.g. inconsistent inputs).
    fn advance(&mut self, t_end: f64, logger: &Logger) -> Result<Status, StepFailure>;
    /// The model's own time, once initialised.
    fn time(&self) -> Option<f64>;
    /// Serialise every value (parameters, inputs, dynamic state).
    fn write_state(&self, w: &mut ByteWriter);
    /// Rebuild a model from [`FmuModel::write_state`] bytes (using `self`'s resources).
    fn read_state(&self, r: &mut ByteReader) -> Result<Self, String>;
}

/// The FMI 2.0 co-simulation states.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ModelState {
    Instantiated,
    InitializationMode,
    StepComplete,
    StepInProgress,
    StepFailed,
    StepCanceled,
    Terminated,
    Error,
    Fatal,
}

const ALL_STATES: [ModelState; 9] = [
    ModelState::Instantiated,
    ModelState::InitializationMode,
    ModelState::StepComplete,
    ModelState::StepInProgress,
    ModelState::StepFailed,
    ModelState::StepCanceled,
    ModelState::Terminated,
    ModelState::Error,
    ModelState::Fatal,
];

impl ModelState {
    /// Bit of this state in a [`mask`].
    pub const fn bit(self) -> u16 {
        1 << self as u16
    }

    /// What a master may still call in the states it reaches only by an earlier outcome,
    /// appended to "illegal call sequence": masters that clean up after an error with
    /// fmi2Terminate (libcosim does) otherwise show a second error that reads like a new fault.
    pub const fn what_is_allowed(self) -> &'static str {
        match self {
            ModelState::Error => {
                ", which an earlier fmi2Error left: only fmi2Reset, fmi2FreeInstance, \
                 fmi2SetDebugLogging, the fmi2Get functions and the FMU-state functions \
                 (fmi2SetFMUstate to roll back) are allowed"
            }
            ModelState::Fatal => {
                ", which an earlier fmi2Fatal left: only fmi2FreeInstance is allowed"
            }
            ModelState::StepFailed => {
                ", which a discarded step left: fmi2GetRealStatus(fmi2LastSuccessfulTime) says \
                 where it stopped; then fmi2Terminate, fmi2Reset or fmi2SetFMUstate"
            }
            ModelState::Terminated => ": fmi2Reset starts a new run",
            _ => "",
        }
    }

    fn from_index(i: u8) -> Option<Self> {
        ALL_STATES.get(usize::from(i)).copied()
    }
}

/// Which states allow which call (FMI 2.0 CS state table; as `MASK_fmi2...` in the Reference
/// FMUs).
pub mod mask {
    use super::ModelState::*;

    pub const SET_DEBUG_LOGGING: u16 = Instantiated.bit()
        | InitializationMode.bit()
        | StepComplete.bit()
        | StepInProgress.bit()
        | StepFailed.bit()
        | StepCanceled.bit()
        | Terminated.bit()
        | Error.bit();
    pub const SETUP_EXPERIMENT: u16 = Instantiated.bit();
    pub const ENTER_INITIALIZATION_MODE: u16 = Instantiated.bit();
    pub const EXIT_INITIALIZATION_MODE: u16 = InitializationMode.bit();
    pub const TERMINATE: u16 = StepComplete.bit() | StepFailed.bit();
    pub const RESET: u16 = Instantiated.bit()
        | InitializationMode.bit()
        | StepComplete.bit()
        | StepFailed.bit()
        | StepCanceled.bit()
        | Terminated.bit()
        | Error.bit();
    pub const GET: u16 = InitializationMode.bit()
        | StepComplete.bit()
        | StepFailed.bit()
        | StepCanceled.bit()
        | Terminated.bit()
        | Error.bit();
    pub const SET: u16 = Instantiated.bit() | InitializationMode.bit() | StepComplete.bit();
    pub const FMU_STATE: u16 = RESET;
    pub const DIRECTIONAL_DERIVATIVE: u16 = InitializationMode.bit()
        | StepComplete.bit()
        | StepFailed.bit()
        | StepCanceled.bit()
        | Terminated.bit()
        | Error.bit();
    pub const SET_REAL_INPUT_DERIVATIVES: u16 =
        Instantiated.bit() | InitializationMode.bit() | StepComplete.bit();
    pub const GET_REAL_OUTPUT_DERIVATIVES: u16 =
        StepComplete.bit() | StepFailed.bit() | StepCanceled.bit() | Terminated.bit() | Error.bit();
    pub const DO_STEP: u16 = StepComplete.bit();
    pub const CANCEL_STEP: u16 = StepInProgress.bit();
    pub const GET_STATUS: u16 =
        StepComplete.bit() | StepInProgress.bit() | StepFailed.bit() | Terminated.bit();
}

/// The FMU's communication clock: t = origin + count · step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Clock {
    pub origin: f64,
    pub step: f64,
    pub count: u64,
}

impl Clock {
    pub fn new(origin: f64) -> Self {
        Self {
            origin,
            step: 0.0,
            count: 0,
        }
    }

    /// Current time.
    pub fn now(&self) -> f64 {
        self.origin + self.count as f64 * self.step
    }

    /// The clock after one more step of size `h`: the same step (to within
    /// [`TIME_TOLERANCE`]) continues the count, another one re-bases at the current time.
    pub fn after(&self, h: f64) -> Self {
        let same_step = self.count > 0 && (h - self.step).abs() <= TIME_TOLERANCE * self.step;
        if let (true, Some(count)) = (same_step, self.count.checked_add(1)) {
            Self { count, ..*self }
        } else {
            Self {
                origin: self.now(),
                step: h,
                count: 1,
            }
        }
    }
}

/// The FMI layer's own values (saved with the model in an FMU state).
#[derive(Debug, Clone, PartialEq)]
pub struct FmiLayer {
    pub state: ModelState,
    pub start_time: f64,
    pub stop_time: Option<f64>,
    pub clock: Clock,
    /// `fmi2LastSuccessfulTime`.
    pub last_successful_time: f64,
    /// `fmi2Terminated`: the model cannot go on.
    pub terminated: bool,
    /// `fmi2DoStepStatus`: status of the last `fmi2DoStep`.
    pub last_do_step_status: Status,
}

impl FmiLayer {
    fn new() -> Self {
        Self {
            state: ModelState::Instantiated,
            start_time: 0.0,
            stop_time: None,
            clock: Clock::new(0.0),
            last_successful_time: 0.0,
            terminated: false,
            last_do_step_status: Status::Ok,
        }
    }

    fn write(&self, w: &mut ByteWriter) {
        w.u8(self.state as u8);
        w.f64(self.start_time);
        w.opt_f64(self.stop_time);
        w.f64(self.clock.origin);
        w.f64(self.clock.step);
        w.u64(self.clock.count);
        w.f64(self.last_successful_time);
        w.bool(self.terminated);
        w.u8(self.last_do_step_status as u8);
    }

    fn read(r: &mut ByteReader) -> Result<Self, String> {
        let state_index = r.u8("FMI state")?;
        let state = ModelState::from_index(state_index)
            .ok_or_else(|| format!("invalid FMI state index {state_index}"))?;
        let start_time = r.f64("start time")?;
        let stop_time = r.opt_f64("stop time")?;
        let clock = Clock {
            origin: r.f64("clock origin")?,
            step: r.f64("clock step")?,
            count: r.u64("clock count")?,
        };
        // A clock no run could have made: the time it gives must be finite, from a finite
        // origin and a step that is positive once it has counted.
        if !(clock.origin.is_finite()
            && clock.step.is_finite()
            && clock.step >= 0.0
            && (clock.count == 0 || clock.step > 0.0)
            && clock.now().is_finite())
        {
            return Err(format!(
                "invalid clock (origin {} s, step {} s, count {})",
                clock.origin, clock.step, clock.count
            ));
        }
        let last_successful_time = r.f64("last successful time")?;
        let terminated = r.bool("terminated flag")?;
        let status_index = r.u8("doStep status")?;
        let last_do_step_status = [
            Status::Ok,
            Status::Warning,
            Status::Discard,
            Status::Error,
            Status::Fatal,
            Status::Pending,
        ]
        .get(usize::from(status_index))
        .copied()
        .ok_or_else(|| format!("invalid doStep status index {status_index}"))?;
        Ok(Self {
            state,
            start_time,
            stop_time,
            clock,
            last_successful_time,
            terminated,
            last_do_step_status,
        })
    }
}

/// An FMU state of an instance of model `M`.
pub type FmuState<M> = Snapshot<FmiLayer, M>;

/// Parse `fmuResourceLocation` into a directory: `file:/p`, `file:///p` and
/// `file://localhost/p` are accepted and percent-decoded; a plain absolute path is accepted as
/// is. On Windows also `file:///C:/dir` (→ `C:/dir`), `file://host/share/dir` (→ the UNC path
/// `//host/share/dir`, as `Path.as_uri()` writes a network share) and a plain `C:\dir`.
/// Anything else is an error naming the value. The rule is [`resource_location_bytes`].
pub fn parse_resource_location(uri: &str) -> Result<PathBuf, String> {
    resource_location_bytes(uri, cfg!(windows)).map(bytes_to_path)
}

/// The directory of `fmuResourceLocation` as bytes, by the rule of the platform (`windows`:
/// Windows' drive letters and UNC hosts; else POSIX paths, and a host other than localhost is
/// an error). A plain function of its arguments, so that both platforms' rules are tested
/// wherever the tests run.
pub fn resource_location_bytes(uri: &str, windows: bool) -> Result<Vec<u8>, String> {
    let drive_path = |p: &[u8]| {
        matches!(p, [letter, b':', ..] if letter.is_ascii_alphabetic())
            && matches!(p.get(2), None | Some(b'/') | Some(b'\\'))
    };
    let path_part = if let Some(rest) = uri.strip_prefix("file://localhost/") {
        format!("/{rest}")
    } else if let Some(rest) = uri.strip_prefix("file:///") {
        format!("/{rest}")
    } else if let Some(rest) = uri.strip_prefix("file://") {
        if windows && drive_path(rest.as_bytes()) {
            // file://C:/dir, the FMI 1.0 standard's own example form: the drive, not a host.
            return Ok(percent_decode(rest));
        }
        if windows && !rest.is_empty() && !rest.starts_with('/') {
            // file://host/share/dir: the network share //host/share/dir.
            return Ok(percent_decode(&format!("//{rest}")));
        }
        if rest.is_empty() {
            return Err(format!(
                "fmuResourceLocation \"{uri}\": no path after \"file://\" (use file:///path)"
            ));
        }
        return Err(format!(
            "fmuResourceLocation \"{uri}\": host \"{}\" is not local (use file:///path)",
            rest.split('/').next().unwrap_or("")
        ));
    } else if let Some(rest) = uri.strip_prefix("file:/") {
        format!("/{rest}")
    } else if uri.starts_with('/') || (windows && drive_path(uri.as_bytes())) {
        return Ok(uri.as_bytes().to_vec());
    } else {
        return Err(format!(
            "fmuResourceLocation \"{uri}\": not a file: URI (expected file:///path)"
        ));
    };
    let decoded = percent_decode(&path_part);
    // Windows drive letters: file:///C:/dir → C:/dir.
    if windows && drive_path(&decoded[1..]) {
        return Ok(decoded[1..].to_vec());
    }
    Ok(decoded)
}

/// Decode `%XX` escapes; a `%` not followed by two hex digits is kept literally.
pub fn percent_decode(text: &str) -> Vec<u8> {
    let bytes = text.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while let Some(&b) = bytes.get(i) {
        let hex = |k: usize| bytes.get(k).and_then(|c| (*c as char).to_digit(16));
        match (b, hex(i + 1), hex(i + 2)) {
            (b'%', Some(hi), Some(lo)) => {
                out.push((hi * 16 + lo) as u8);
                i += 3;
            }
            _ => {
                out.push(b);
                i += 1;
            }
        }
    }
    out
}

#[cfg(unix)]
fn bytes_to_path(bytes: Vec<u8>) -> PathBuf {
    use std::os::unix::ffi::OsStringExt;
    PathBuf::from(std::ffi::OsString::from_vec(bytes))
}

#[cfg(not(unix))]
fn bytes_to_path(bytes: Vec<u8>) -> PathBuf {
    PathBuf::from(String::from_utf8_lossy(&bytes).into_owned())
}

/// One FMU instance.
#[derive(Debug)]
pub struct Instance<M: FmuModel> {
    magic: u64,
    guid: String,
    resources: Option<PathBuf>,
    logger: Logger,
    layer: FmiLayer,
    model: M,
    /// Strings returned by the last `fmi2GetString` (valid until the next call).
    string_buffer: Vec<CString>,
}

/// A C string argument as the master passed it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CText<'a> {
    Null,
    /// Not NULL, but its bytes are not UTF-8.
    NotUtf8,
    Text(&'a str),
}

impl<'a> CText<'a> {
    /// The text, if there is one.
    pub fn text(self) -> Option<&'a str> {
        match self {
            CText::Text(t) => Some(t),
            CText::Null | CText::NotUtf8 => None,
        }
    }
}

/// Arguments of `fmi2Instantiate`, converted to Rust types by the FFI layer.
#[derive(Debug, Clone, Copy)]
pub struct InstantiateArgs<'a> {
    pub instance_name: &'a str,
    pub is_co_simulation: bool,
    pub guid: CText<'a>,
    pub expected_guid: &'a str,
    pub resource_location: CText<'a>,
    pub functions: Option<&'a fmi2CallbackFunctions>,
    pub logging_on: bool,
}

impl<M: FmuModel> Instance<M> {
    /// `fmi2Instantiate`: `None` (after logging why) when the call cannot be honoured.
    pub fn instantiate(args: InstantiateArgs) -> Option<Box<Self>> {
        let logger = Logger::new(args.functions, args.instance_name, args.logging_on);
        if !args.is_co_simulation {
            logger.error("fmi2Instantiate: this FMU supports only fmi2CoSimulation");
            return None;
        }
        match args.guid {
            CText::Text(g) if g == args.expected_guid => {}
            CText::Text(g) => {
                logger.error(&format!(
                    "fmi2Instantiate: GUID mismatch: the master passed {g}, this binary is {} \
                     (modelDescription.xml and binary come from different builds)",
                    args.expected_guid
                ));
                return None;
            }
            CText::Null => {
                logger.error("fmi2Instantiate: fmuGUID is NULL");
                return None;
            }
            CText::NotUtf8 => {
                logger.error(&format!(
                    "fmi2Instantiate: fmuGUID is not UTF-8 (this binary's GUID is {}: pass the \
                     guid attribute of its modelDescription.xml)",
                    args.expected_guid
                ));
                return None;
            }
        }
        let resources = match args.resource_location {
            CText::NotUtf8 => {
                logger.log(
                    Status::Warning,
                    LogCategory::StatusWarning,
                    "fmi2Instantiate: fmuResourceLocation is not UTF-8 (a URI percent-encodes \
                     every non-ASCII byte, RFC 3986), so it is not used; only absolute \
                     transmission file paths and the compiled-in reference transaxle are \
                     available",
                );
                None
            }
            CText::Null | CText::Text("") => {
                logger.log(
                    Status::Warning,
                    LogCategory::StatusWarning,
                    "fmi2Instantiate: no fmuResourceLocation given; only absolute transmission \
                     file paths and the compiled-in reference transaxle are available",
                );
                None
            }
            CText::Text(uri) => match parse_resource_location(uri) {
                Ok(p) => {
                    if !p.is_dir() {
                        logger.log(
                            Status::Warning,
                            LogCategory::StatusWarning,
                            &format!(
                                "fmi2Instantiate: fmuResourceLocation \"{uri}\" names the \
                                 directory {}, which does not exist or is not a directory: \
                                 the model cannot read its resources from there (pass the URI \
                                 of the extracted FMU's resources directory, percent-encoded)",
                                p.display()
                            ),
                        );
                    }
                    Some(p)
                }
                Err(e) => {
                    logger.log(Status::Warning, LogCategory::StatusWarning, &e);
                    None
                }
            },
        };
        if logger.enabled(LogCategory::All) {
            logger.trace(&format!(
                "fmi2Instantiate: resources directory {:?}",
                resources.as_deref()
            ));
        }
        Some(Box::new(Self {
            magic: INSTANCE_MAGIC,
            guid: args.expected_guid.to_string(),
            model: M::new(resources.clone()),
            resources,
            logger,
            layer: FmiLayer::new(),
            string_buffer: Vec::new(),
        }))
    }

    /// Whether this looks like a live instance (see [`INSTANCE_MAGIC`]).
    pub fn is_live(&self) -> bool {
        self.magic == INSTANCE_MAGIC
    }

    /// Mark as freed (before dropping).
    pub fn retire(&mut self) {
        self.magic = 0;
    }

    pub fn state(&self) -> ModelState {
        self.layer.state
    }

    pub fn logger(&self) -> &Logger {
        &self.logger
    }

    pub fn model(&self) -> &M {
        &self.model
    }

    /// Current communication time.
    pub fn time(&self) -> f64 {
        self.layer.clock.now()
    }

    /// Run `body` if the current state is in `allowed`, else log "illegal call sequence";
    /// then escalate: `Error` → state Error, `Fatal` → state Fatal.
    pub fn call(
        &mut self,
        function: &str,
        allowed: u16,
        body: impl FnOnce(&mut Self) -> Status,
    ) -> Status {
        // fmi2SetDebugLogging traces itself under the settings it installs.
        if function != SET_DEBUG_LOGGING && self.logger.enabled(LogCategory::All) {
            self.logger.trace(function);
        }
        let status = if self.layer.state.bit() & allowed == 0 {
            self.logger.error(&format!(
                "{function}: illegal call sequence (not allowed in state {:?}{})",
                self.layer.state,
                self.layer.state.what_is_allowed()
            ));
            Status::Error
        } else {
            body(self)
        };
        self.escalate(status);
        status
    }

    fn escalate(&mut self, status: Status) {
        match status {
            Status::Fatal => self.layer.state = ModelState::Fatal,
            Status::Error if self.layer.state != ModelState::Fatal => {
                self.layer.state = ModelState::Error
            }
            _ => {}
        }
    }

    /// Log an error and return `Status::Error`.
    fn fail(&self, message: &str) -> Status {
        self.logger.error(message);
        Status::Error
    }

    /// A panic was caught at the boundary: the instance is unusable.
    pub fn on_panic(&mut self, function: &str, payload: &str) {
        self.layer.state = ModelState::Fatal;
        self.logger.log(
            Status::Fatal,
            LogCategory::StatusFatal,
            &format!("{function}: internal error (panic: {payload}); the instance must be freed"),
        );
    }

    pub fn set_debug_logging(&mut self, logging_on: bool, categories: &[&str]) -> Status {
        self.call(SET_DEBUG_LOGGING, mask::SET_DEBUG_LOGGING, |inst| {
            match inst.logger.set_debug_logging(logging_on, categories) {
                Ok(()) => {
                    // Traced under the settings just installed (see `call`).
                    if inst.logger.enabled(LogCategory::All) {
                        inst.logger.trace(SET_DEBUG_LOGGING);
                    }
                    Status::Ok
                }
                Err(e) => inst.fail(&e),
            }
        })
    }

    pub fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start_time: f64,
        stop_time: Option<f64>,
    ) -> Status {
        self.call("fmi2SetupExperiment", mask::SETUP_EXPERIMENT, |inst| {
            if !(start_time.is_finite() && start_time.abs() <= MAX_TIME) {
                return inst.fail(&format!(
                    "fmi2SetupExperiment: startTime = {start_time:?} s: must be finite and within \
                     ±{MAX_TIME:e} s"
                ));
            }
            if let Some(stop) = stop_time {
                if !(stop.is_finite() && stop >= start_time && stop <= MAX_TIME) {
                    return inst.fail(&format!(
                        "fmi2SetupExperiment: stopTime = {stop:?} s: must be finite, >= \
                         startTime = {start_time:?} s and <= {MAX_TIME:e} s"
                    ));
                }
            }
            if let Some(tol) = tolerance {
                // A master's relative tolerance (fmpy's `simulate_fmu(relative_tolerance=…)`,
                // Dymola's experiment tolerance) has no meaning for an integrator whose
                // tolerance is metres of gap: say so under logSolver, which a master that
                // turns logging on sees without logAll's trace of every call.
                if inst.logger.enabled(LogCategory::Solver) {
                    inst.logger.log(
                        Status::Ok,
                        LogCategory::Solver,
                        &format!(
                            "fmi2SetupExperiment: tolerance {tol} ignored; the integrator uses \
                             the parameter solver.tolerance (metres of gap, default 1e-9 m)"
                        ),
                    );
                }
            }
            inst.layer.start_time = start_time;
            inst.layer.stop_time = stop_time;
            inst.layer.clock = Clock::new(start_time);
            inst.layer.last_successful_time = start_time;
            inst.model.set_start_time(start_time);
            Status::Ok
        })
    }

    pub fn enter_initialization_mode(&mut self) -> Status {
        self.call(
            "fmi2EnterInitializationMode",
            mask::ENTER_INITIALIZATION_MODE,
            |inst| {
                inst.layer.state = ModelState::InitializationMode;
                Status::Ok
            },
        )
    }

    pub fn exit_initialization_mode(&mut self) -> Status {
        self.call(
            "fmi2ExitInitializationMode",
            mask::EXIT_INITIALIZATION_MODE,
            |inst| match inst.model.initialize(&inst.logger) {
                Ok(status) => {
                    inst.layer.state = ModelState::StepComplete;
                    inst.layer.clock = Clock::new(inst.layer.start_time);
                    inst.layer.last_successful_time = inst.layer.start_time;
                    status
                }
                Err(e) => inst.fail(&format!("fmi2ExitInitializationMode: {e}")),
            },
        )
    }

    pub fn terminate(&mut self) -> Status {
        self.call("fmi2Terminate", mask::TERMINATE, |inst| {
            inst.layer.state = ModelState::Terminated;
            Status::Ok
        })
    }

    /// `fmi2Reset`: start values, time and every counter as after `fmi2Instantiate` (the
    /// debug-logging settings are kept).
    pub fn reset(&mut self) -> Status {
        self.call("fmi2Reset", mask::RESET, |inst| {
            inst.model = M::new(inst.resources.clone());
            inst.layer = FmiLayer::new();
            inst.string_buffer.clear();
            Status::Ok
        })
    }

    #[inline]
    fn variable(
        &self,
        function: &str,
        vr: u32,
        expected: &[VarType],
    ) -> Result<&'static Variable, String> {
        match variables::by_value_reference(vr) {
            Some(var) if expected.contains(&var.var_type) => Ok(var),
            // (The message apart, so that the lookup of every get and set stays small.)
            _ => Err(Self::variable_error(function, vr)),
        }
    }

    /// Why [`Instance::variable`] refused `vr`.
    #[cold]
    #[inline(never)]
    fn variable_error(function: &str, vr: u32) -> String {
        match variables::by_value_reference(vr) {
            None => format!(
                "{function}: unknown value reference {vr} (valid: 0..{})",
                variables::VARIABLE_COUNT.saturating_sub(1)
            ),
            Some(var) => format!(
                "{function}: value reference {vr} is `{}` of type {}",
                var.full_name(),
                var.var_type.xml_name()
            ),
        }
    }

    /// Whether `var` may be set in the current state.
    #[inline]
    fn settable(&self, function: &str, var: &Variable) -> Result<(), String> {
        let before_init = matches!(
            self.layer.state,
            ModelState::Instantiated | ModelState::InitializationMode
        );
        let ok = match (var.causality, var.variability) {
            (Causality::Input, _) => true,
            (Causality::Parameter, Variability::Tunable) => true,
            (Causality::Parameter, _) => before_init,
            (Causality::Output | Causality::CalculatedParameter, _) => false,
        };
        if ok {
            Ok(())
        } else {
            // (The message apart, so that the check of every set stays small.)
            Err(self.unsettable(function, var))
        }
    }

    /// Why [`Instance::settable`] refused `var`.
    #[cold]
    #[inline(never)]
    fn unsettable(&self, function: &str, var: &Variable) -> String {
        if matches!(
            var.causality,
            Causality::Output | Causality::CalculatedParameter
        ) {
            format!(
                "{function}: `{}` has causality {} and cannot be set",
                var.full_name(),
                var.causality.xml_name()
            )
        } else {
            format!(
                "{function}: `{}` is a {} parameter: it can be set only before \
                 fmi2ExitInitializationMode (state is {:?})",
                var.full_name(),
                var.variability.xml_name(),
                self.layer.state
            )
        }
    }

    fn may_initialize(&self) -> bool {
        self.layer.state == ModelState::InitializationMode
    }

    /// Shared body of the getters.
    fn get_values<T>(
        &mut self,
        function: &'static str,
        types: &'static [VarType],
        vrs: &[u32],
        values: &mut [T],
        mut get: impl FnMut(&mut M, &Variable, bool) -> Result<T, String>,
    ) -> Status {
        self.call(function, mask::GET, |inst| {
            if vrs.len() != values.len() {
                return inst.fail(&format!("{function}: internal: length mismatch"));
            }
            let may_initialize = inst.may_initialize();
            for (vr, out) in vrs.iter().zip(values.iter_mut()) {
                let var = match inst.variable(function, *vr, types) {
                    Ok(v) => v,
                    Err(e) => return inst.fail(&e),
                };
                match get(&mut inst.model, var, may_initialize) {
                    Ok(v) => *out = v,
                    Err(e) => return inst.fail(&format!("{function}: {e}")),
                }
            }
            Status::Ok
        })
    }

    /// Shared body of the setters: check every value first, then apply them all (a rejected
    /// call changes nothing).
    fn set_values<T: Copy>(
        &mut self,
        function: &'static str,
        types: &'static [VarType],
        vrs: &[u32],
        values: &[T],
        check: impl Fn(&M, &Variable, T) -> Result<(), String>,
        mut apply: impl FnMut(&mut M, &Variable, T),
    ) -> Status {
        self.call(function, mask::SET, |inst| {
            if vrs.len() != values.len() {
                return inst.fail(&format!("{function}: internal: length mismatch"));
            }
            for (vr, value) in vrs.iter().zip(values.iter()) {
                let checked = inst
                    .variable(function, *vr, types)
                    .and_then(|var| inst.settable(function, var).map(|()| var))
                    .and_then(|var| {
                        check(&inst.model, var, *value).map_err(|e| format!("{function}: {e}"))
                    });
                if let Err(e) = checked {
                    return inst.fail(&e);
                }
            }
            for (vr, value) in vrs.iter().zip(values.iter()) {
                if let Some(var) = variables::by_value_reference(*vr) {
                    apply(&mut inst.model, var, *value);
                }
            }
            Status::Ok
        })
    }

    pub fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Status {
        self.get_values(
            "fmi2GetReal",
            &[VarType::Real],
            vrs,
            values,
            |m, v, init| m.get_real(v, init),
        )
    }

    pub fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> Status {
        self.get_values(
            "fmi2GetInteger",
            &[VarType::Integer, VarType::Enumeration],
            vrs,
            values,
            |m, v, init| m.get_integer(v, init),
        )
    }

    pub fn get_boolean(&mut self, vrs: &[u32], values: &mut [i32]) -> Status {
        self.get_values(
            "fmi2GetBoolean",
            &[VarType::Boolean],
            vrs,
            values,
            |m, v, init| m.get_boolean(v, init).map(i32::from),
        )
    }

    /// `fmi2GetString`: the strings are kept in the instance until the next call;
    /// [`Instance::returned_strings`] gives them.
    pub fn get_string(&mut self, vrs: &[u32]) -> Status {
        let mut strings = Vec::with_capacity(vrs.len());
        let mut placeholder = vec![(); vrs.len()];
        let status = self.get_values(
            "fmi2GetString",
            &[VarType::String],
            vrs,
            &mut placeholder,
            |m, v, _| {
                strings.push(super::logger::to_c_string(&m.get_string(v)?));
                Ok(())
            },
        );
        self.string_buffer = strings;
        status
    }

    /// The strings of the last `fmi2GetString`.
    pub fn returned_strings(&self) -> &[CString] {
        &self.string_buffer
    }

    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Status {
        self.set_values(
            "fmi2SetReal",
            &[VarType::Real],
            vrs,
            values,
            |m, v, x| m.check_real(v, x),
            |m, v, x| m.set_real(v, x),
        )
    }

    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Status {
        self.set_values(
            "fmi2SetInteger",
            &[VarType::Integer, VarType::Enumeration],
            vrs,
            values,
            |m, v, x| m.check_integer(v, x),
            |m, v, x| m.set_integer(v, x),
        )
    }

    pub fn set_boolean(&mut self, vrs: &[u32], values: &[i32]) -> Status {
        self.set_values(
            "fmi2SetBoolean",
            &[VarType::Boolean],
            vrs,
            values,
            |m, v, x| m.check_boolean(v, x != 0),
            |m, v, x| m.set_boolean(v, x != 0),
        )
    }

    /// `fmi2SetString`; `None` entries are NULL or non-UTF-8 pointers from the master.
    pub fn set_string(&mut self, vrs: &[u32], values: &[Option<&str>]) -> Status {
        if let Some(i) = values.iter().position(|v| v.is_none()) {
            return self.call("fmi2SetString", mask::SET, |inst| {
                inst.fail(&format!(
                    "fmi2SetString: value {i} (value reference {}) is NULL or not UTF-8",
                    vrs.get(i).copied().unwrap_or(u32::MAX)
                ))
            });
        }
        self.set_values(
            "fmi2SetString",
            &[VarType::String],
            vrs,
            values,
            |m, v, x| m.check_string(v, x.unwrap_or_default()),
            |m, v, x| m.set_string(v, x.unwrap_or_default()),
        )
    }

    /// `fmi2DoStep`.
    pub fn do_step(&mut self, current_communication_point: f64, step_size: f64) -> Status {
        self.call("fmi2DoStep", mask::DO_STEP, |inst| {
            let status = inst.do_step_body(current_communication_point, step_size);
            inst.layer.last_do_step_status = status;
            status
        })
    }

    fn do_step_body(&mut self, t: f64, h: f64) -> Status {
        if !(h.is_finite() && h > 0.0) {
            return self.fail(&format!(
                "fmi2DoStep: communicationStepSize = {h:?}: must be finite and > 0"
            ));
        }
        let now = self.layer.clock.now();
        let tolerance = TIME_TOLERANCE * now.abs().max(h);
        if !t.is_finite() || (t - now).abs() > tolerance {
            return self.fail(&format!(
                "fmi2DoStep: currentCommunicationPoint = {t:?} does not match the FMU's time \
                 {now} (relative tolerance {TIME_TOLERANCE:e})"
            ));
        }
        let next = self.layer.clock.after(h);
        let t_end = next.now();
        if t_end <= now {
            // Positive, but below what an f64 resolves at this time: the step would end where
            // it starts (the model would otherwise refuse an interval of zero length).
            return self.fail(&format!(
                "fmi2DoStep: communicationStepSize = {h:e} s is below the time resolution at \
                 t = {now} s (the next representable time is {:e} s later): the step would \
                 end where it starts",
                now.next_up() - now
            ));
        }
        if t_end.is_nan() || t_end > MAX_TIME {
            return self.fail(&format!(
                "fmi2DoStep: communicationStepSize = {h:?} s: the step would end at {t_end:?} s, \
                 beyond the FMU's time limit {MAX_TIME:e} s (where an f64 no longer resolves \
                 the integrator's smallest substep)"
            ));
        }
        if let Some(stop) = self.layer.stop_time {
            if t_end > stop + TIME_TOLERANCE * stop.abs().max(h) {
                return self.fail(&format!(
                    "fmi2DoStep: the step to {t_end} s goes beyond stopTime = {stop} s"
                ));
            }
        }
        match self.model.advance(t_end, &self.logger) {
            Ok(status) => {
                self.layer.clock = next;
                self.layer.last_successful_time = t_end;
                status
            }
            Err(StepFailure::Discard { time, message }) => {
                self.logger.log(
                    Status::Discard,
                    LogCategory::StatusDiscard,
                    &format!(
                        "fmi2DoStep [{now}, {t_end}] s: {message}; the model cannot continue \
                         (fmi2LastSuccessfulTime = {time} s)"
                    ),
                );
                self.layer.state = ModelState::StepFailed;
                self.layer.last_successful_time = time;
                self.layer.terminated = true;
                self.layer.clock = Clock::new(time);
                Status::Discard
            }
            Err(StepFailure::Error(message)) => self.fail(&format!("fmi2DoStep: {message}")),
        }
    }

    /// `fmi2GetStatus(fmi2DoStepStatus)`; other kinds are not available (`Discard`).
    pub fn get_status(&mut self, kind: u32, value: &mut Status) -> Status {
        self.call("fmi2GetStatus", mask::GET_STATUS, |inst| {
            if kind == super::types::fmi2StatusKind_fmi2DoStepStatus {
                *value = inst.layer.last_do_step_status;
                Status::Ok
            } else {
                inst.unavailable_status("fmi2GetStatus", kind)
            }
        })
    }

    /// `fmi2GetRealStatus(fmi2LastSuccessfulTime)`.
    pub fn get_real_status(&mut self, kind: u32, value: &mut f64) -> Status {
        self.call("fmi2GetRealStatus", mask::GET_STATUS, |inst| {
            if kind == super::types::fmi2StatusKind_fmi2LastSuccessfulTime {
                *value = inst.layer.last_successful_time;
                Status::Ok
            } else {
                inst.unavailable_status("fmi2GetRealStatus", kind)
            }
        })
    }

    /// `fmi2GetIntegerStatus`: FMI 2.0 defines no integer status kind.
    pub fn get_integer_status(&mut self, kind: u32) -> Status {
        self.call("fmi2GetIntegerStatus", mask::GET_STATUS, |inst| {
            inst.unavailable_status("fmi2GetIntegerStatus", kind)
        })
    }

    /// `fmi2GetBooleanStatus(fmi2Terminated)`.
    pub fn get_boolean_status(&mut self, kind: u32, value: &mut bool) -> Status {
        self.call("fmi2GetBooleanStatus", mask::GET_STATUS, |inst| {
            if kind == super::types::fmi2StatusKind_fmi2Terminated {
                *value = inst.layer.terminated;
                Status::Ok
            } else {
                inst.unavailable_status("fmi2GetBooleanStatus", kind)
            }
        })
    }

    /// `fmi2GetStringStatus`: `fmi2PendingStatus` is never available (doStep is synchronous).
    pub fn get_string_status(&mut self, kind: u32) -> Status {
        self.call("fmi2GetStringStatus", mask::GET_STATUS, |inst| {
            inst.unavailable_status("fmi2GetStringStatus", kind)
        })
    }

    fn unavailable_status(&self, function: &str, kind: u32) -> Status {
        self.logger.log(
            Status::Discard,
            LogCategory::StatusDiscard,
            &format!(
                "{function}: status kind {kind} is not available for this function (fmi2DoStep \
                 is synchronous; kinds: 0 = DoStepStatus for fmi2GetStatus, 2 = \
                 LastSuccessfulTime for fmi2GetRealStatus, 3 = Terminated for \
                 fmi2GetBooleanStatus)"
            ),
        );
        Status::Discard
    }

    /// An optional function this FMU does not provide: log why, return `Error`.
    pub fn unsupported(&mut self, function: &str, allowed: u16, why: &str) -> Status {
        self.call(function, allowed, |inst| {
            inst.fail(&format!("{function} is not supported: {why}"))
        })
    }

    /// `fmi2CancelStep`: allowed only while a step is in progress, which never happens.
    pub fn cancel_step(&mut self) -> Status {
        self.call("fmi2CancelStep", mask::CANCEL_STEP, |_| Status::Ok)
    }

    /// `fmi2GetFMUstate`: overwrite `existing` if given, else return a new snapshot.
    pub fn get_fmu_state(
        &mut self,
        existing: Option<&mut FmuState<M>>,
    ) -> (Status, Option<Box<FmuState<M>>>) {
        let mut created = None;
        let status = self.call("fmi2GetFMUstate", mask::FMU_STATE, |inst| {
            let snapshot = Snapshot::new(inst.layer.clone(), inst.model.clone());
            match existing {
                Some(slot) => *slot = snapshot,
                None => created = Some(Box::new(snapshot)),
            }
            Status::Ok
        });
        (status, created)
    }

    /// `fmi2SetFMUstate`; `None` is a NULL or foreign pointer.
    pub fn set_fmu_state(&mut self, snapshot: Option<&FmuState<M>>) -> Status {
        self.call("fmi2SetFMUstate", mask::FMU_STATE, |inst| match snapshot {
            Some(s) if s.magic == SNAPSHOT_MAGIC => {
                inst.layer = s.layer.clone();
                inst.model = s.model.clone();
                Status::Ok
            }
            _ => inst.fail("fmi2SetFMUstate: FMUstate is NULL or not a state of this FMU"),
        })
    }

    /// `fmi2FreeFMUstate` (the FFI layer drops the box when this returns `Ok`).
    pub fn free_fmu_state(&mut self) -> Status {
        self.call("fmi2FreeFMUstate", mask::FMU_STATE, |_| Status::Ok)
    }

    fn serialize_snapshot(&self, snapshot: &FmuState<M>) -> Vec<u8> {
        state::seal(&self.guid, |w| {
            snapshot.layer.write(w);
            snapshot.model.write_state(w);
        })
    }

    /// `fmi2SerializedFMUstateSize`.
    pub fn serialized_size(&mut self, snapshot: Option<&FmuState<M>>, size: &mut usize) -> Status {
        self.call(
            "fmi2SerializedFMUstateSize",
            mask::FMU_STATE,
            |inst| match snapshot {
                Some(s) if s.magic == SNAPSHOT_MAGIC => {
                    *size = inst.serialize_snapshot(s).len();
                    Status::Ok
                }
                _ => inst.fail(
                    "fmi2SerializedFMUstateSize: FMUstate is NULL or not a state of this FMU",
                ),
            },
        )
    }

    /// `fmi2SerializeFMUstate` into `buffer`, whose length must be the serialised size.
    pub fn serialize(&mut self, snapshot: Option<&FmuState<M>>, buffer: &mut [u8]) -> Status {
        self.call(
            "fmi2SerializeFMUstate",
            mask::FMU_STATE,
            |inst| match snapshot {
                Some(s) if s.magic == SNAPSHOT_MAGIC => {
                    let bytes = inst.serialize_snapshot(s);
                    if bytes.len() != buffer.len() {
                        return inst.fail(&format!(
                            "fmi2SerializeFMUstate: size = {} but the state needs {} bytes (ask \
                         fmi2SerializedFMUstateSize)",
                            buffer.len(),
                            bytes.len()
                        ));
                    }
                    buffer.copy_from_slice(&bytes);
                    Status::Ok
                }
                _ => {
                    inst.fail("fmi2SerializeFMUstate: FMUstate is NULL or not a state of this FMU")
                }
            },
        )
    }

    /// `fmi2DeSerializeFMUstate`: a new snapshot from bytes, rejected with the reason logged.
    pub fn deserialize(&mut self, bytes: &[u8]) -> (Status, Option<Box<FmuState<M>>>) {
        let mut created = None;
        let status = self.call("fmi2DeSerializeFMUstate", mask::FMU_STATE, |inst| {
            let parsed = state::open(bytes, &inst.guid).and_then(|mut r| {
                let layer = FmiLayer::read(&mut r)?;
                let model = inst.model.read_state(&mut r)?;
                if r.remaining() != 0 {
                    return Err(format!("{} unexpected trailing bytes", r.remaining()));
                }
                Ok(Snapshot::new(layer, model))
            });
            match parsed {
                Ok(s) => {
                    created = Some(Box::new(s));
                    Status::Ok
                }
                Err(e) => inst.fail(&format!("fmi2DeSerializeFMUstate: rejected: {e}")),
            }
        });
        (status, created)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clock_counts_steps_without_drift() {
        let mut c = Clock::new(0.0);
        for _ in 0..10_000 {
            c = c.after(1e-4);
        }
        // 10 000 × 1e-4 = 1 exactly up to one rounding of the product (a running sum of
        // 1e-4 is off by about 1e-13 after as many steps, which is why the clock counts).
        assert!((c.now() - 1.0).abs() <= 2.0 * f64::EPSILON);
        // A different step re-bases at the current time.
        let c2 = c.after(0.5);
        assert_eq!((c2.origin, c2.step, c2.count), (c.now(), 0.5, 1));
        assert!((c2.now() - 1.5).abs() < 1e-15);
    }

    /// A clock at the end of its count (only a restored state can hold one) re-bases instead
    /// of overflowing; the reader refuses clocks no run could have made.
    #[test]
    fn clock_at_the_end_of_its_count_and_impossible_clocks() {
        let full = Clock {
            origin: 1.0,
            step: 1e-4,
            count: u64::MAX,
        };
        let next = full.after(1e-4);
        assert_eq!((next.origin, next.step, next.count), (full.now(), 1e-4, 1));
        let read = |clock: Clock| {
            let layer = FmiLayer {
                clock,
                ..FmiLayer::new()
            };
            let mut w = ByteWriter::new();
            layer.write(&mut w);
            let bytes = w.into_bytes();
            FmiLayer::read(&mut ByteReader::new(&bytes)).map(|l| l.clock.count)
        };
        assert_eq!(read(Clock::new(0.5)), Ok(0));
        let counted = Clock {
            origin: 0.0,
            step: 1e-4,
            count: 7,
        };
        assert_eq!(read(counted), Ok(7));
        for bad in [
            Clock::new(f64::NAN),
            Clock {
                step: f64::INFINITY,
                ..counted
            },
            Clock {
                step: 0.0,
                ..counted
            },
            Clock {
                step: -1e-4,
                ..counted
            },
            Clock {
                origin: 0.0,
                step: 1e300,
                count: u64::MAX,
            },
        ] {
            let error = read(bad).expect_err("an impossible clock must be refused");
            assert!(error.contains("invalid clock"), "{error}");
        }
    }

    #[test]
    fn resource_locations() {
        let p = |s: &str| parse_resource_location(s).map(|p| p.to_string_lossy().into_owned());
        assert_eq!(p("file:///tmp/a%20b/res").as_deref(), Ok("/tmp/a b/res"));
        assert_eq!(p("file:/tmp/x").as_deref(), Ok("/tmp/x"));
        assert_eq!(p("file://localhost/tmp/x").as_deref(), Ok("/tmp/x"));
        assert_eq!(
            p("file:///d/dir%20with%20space%20%2520%20%25/%7Bx%7D").as_deref(),
            Ok("/d/dir with space %20 %/{x}")
        );
        assert_eq!(p("file:///a/100%/b").as_deref(), Ok("/a/100%/b"));
        assert_eq!(p("/plain/path").as_deref(), Ok("/plain/path"));
        assert!(p("http://x/y").is_err_and(|e| e.contains("http://x/y")));
        // No host and no path: said so (it once read `host "" is not local`).
        assert!(
            p("file://").is_err_and(|e| e.contains("no path after")),
            "{:?}",
            p("file://")
        );
        // A host: a network share on Windows, an error elsewhere (both rules: below).
        assert_eq!(
            p("file://server/share").is_err(),
            !cfg!(windows),
            "{:?}",
            p("file://server/share")
        );
    }

    /// Both platforms' rules, wherever the tests run (the DLL's `file:///Z:/…` is also run
    /// under Wine by tests/python/test_fmu_win64.py).
    #[test]
    fn resource_locations_by_platform() {
        let at = |s: &str, windows: bool| {
            resource_location_bytes(s, windows).map(|b| String::from_utf8(b).unwrap())
        };
        let windows = |s: &str| at(s, true);
        let posix = |s: &str| at(s, false);
        assert_eq!(
            windows("file:///C:/Users/a%20b/res").as_deref(),
            Ok("C:/Users/a b/res")
        );
        assert_eq!(windows("file:/D:/x").as_deref(), Ok("D:/x"));
        assert_eq!(windows("file://localhost/C:/x").as_deref(), Ok("C:/x"));
        // The FMI 1.0 standard's example form: a drive where the host would be.
        assert_eq!(windows("file://C:/a%20b/x").as_deref(), Ok("C:/a b/x"));
        assert_eq!(windows("file:///C:").as_deref(), Ok("C:"));
        assert_eq!(
            windows("file://fileserver/share/fmu%20s/res").as_deref(),
            Ok("//fileserver/share/fmu s/res")
        );
        assert_eq!(windows("C:\\plain\\dir").as_deref(), Ok("C:\\plain\\dir"));
        assert_eq!(windows("file:///tmp/x").as_deref(), Ok("/tmp/x"));
        // A colon later in a POSIX path, or after more than one letter, is no drive.
        assert_eq!(windows("file:///ab:/x").as_deref(), Ok("/ab:/x"));
        assert!(windows("C:relative").is_err_and(|e| e.contains("C:relative")));
        assert!(windows("file://").is_err());
        // The same URIs by the POSIX rule.
        assert_eq!(
            posix("file:///C:/Users/res").as_deref(),
            Ok("/C:/Users/res")
        );
        assert!(posix("file://fileserver/share").is_err_and(|e| e.contains("fileserver")));
        assert!(posix("C:\\plain").is_err_and(|e| e.contains("not a file: URI")));
    }
}
