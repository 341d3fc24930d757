//! Logging through the master's `fmi2CallbackLogger`.
//!
//! - The callback fields and the instance name are copied at instantiation; nothing of the
//!   importer's memory is kept.
//! - The logger is a variadic C function: it is always called with the format `"%s"` and the
//!   message as the single vararg, so a message containing `%` is never interpreted. User text
//!   is never passed as the format.
//! - FMI 2.0 gives `#` a meaning in messages (`#r12#` refers to the Real with value reference
//!   12, `##` is a literal `#`): every `#` that does not start such a value-reference escape is
//!   doubled.
//! - Categories ([`LOG_CATEGORIES`], also the `<LogCategories>` of the model description) are
//!   switched by `fmi2SetDebugLogging`. A message of category `c` reaches the master when `c`
//!   is enabled; naming `logAll` in `fmi2SetDebugLogging` switches every category (so a
//!   category switched off afterwards stays off: `logAll` is not a second switch read beside
//!   each category's own). At instantiation every category is enabled when `loggingOn` is
//!   true; when it is false only the status categories are (`logStatusWarning`,
//!   `logStatusDiscard`, `logStatusError`, `logStatusFatal`: the master always learns why a
//!   call did not return fmi2OK, as with the Reference FMUs), and the master can switch those
//!   off too by naming them in `fmi2SetDebugLogging(fmi2False, ...)`. `loggingOn` is "debug
//!   logging": the trace (`logAll`), the solver (`logSolver`) and the event (`logEvents`)
//!   messages; see [`Logger::set_debug_logging`] for the rules.

use std::cell::RefCell;
use std::ffi::{CStr, CString};
use std::fmt;

use super::types as sys;
use sys::{fmi2CallbackFunctions, fmi2CallbackLogger, fmi2ComponentEnvironment, fmi2Status};

/// FMI status as a Rust enum (ordered by severity).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Status {
    Ok,
    Warning,
    Discard,
    Error,
    Fatal,
    Pending,
}

impl Status {
    /// The C value.
    pub fn to_fmi(self) -> fmi2Status {
        match self {
            Status::Ok => sys::fmi2Status_fmi2OK,
            Status::Warning => sys::fmi2Status_fmi2Warning,
            Status::Discard => sys::fmi2Status_fmi2Discard,
            Status::Error => sys::fmi2Status_fmi2Error,
            Status::Fatal => sys::fmi2Status_fmi2Fatal,
            Status::Pending => sys::fmi2Status_fmi2Pending,
        }
    }

    /// From the C value (unknown values map to `Error`).
    pub fn from_fmi(status: fmi2Status) -> Self {
        match status {
            sys::fmi2Status_fmi2OK => Status::Ok,
            sys::fmi2Status_fmi2Warning => Status::Warning,
            sys::fmi2Status_fmi2Discard => Status::Discard,
            sys::fmi2Status_fmi2Fatal => Status::Fatal,
            sys::fmi2Status_fmi2Pending => Status::Pending,
            _ => Status::Error,
        }
    }
}

/// The log categories of this FMU.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LogCategory {
    StatusWarning,
    StatusError,
    StatusDiscard,
    StatusFatal,
    All,
    Solver,
    Events,
}

/// Name and description of a log category.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LogCategoryInfo {
    pub category: LogCategory,
    pub name: &'static CStr,
    pub description: &'static str,
}

/// Every category, in `<LogCategories>` order (index = `LogCategory as usize`).
pub static LOG_CATEGORIES: [LogCategoryInfo; 7] = [
    LogCategoryInfo {
        category: LogCategory::StatusWarning,
        name: c"logStatusWarning",
        description: "Calls that return fmi2Warning",
    },
    LogCategoryInfo {
        category: LogCategory::StatusError,
        name: c"logStatusError",
        description: "Calls that return fmi2Error (illegal call sequence, invalid value, ...)",
    },
    LogCategoryInfo {
        category: LogCategory::StatusDiscard,
        name: c"logStatusDiscard",
        description: "fmi2DoStep returning fmi2Discard (the model cannot continue)",
    },
    LogCategoryInfo {
        category: LogCategory::StatusFatal,
        name: c"logStatusFatal",
        description: "Calls that return fmi2Fatal (internal failure)",
    },
    LogCategoryInfo {
        category: LogCategory::All,
        name: c"logAll",
        description: "Every message, including the trace of each FMI call",
    },
    LogCategoryInfo {
        category: LogCategory::Solver,
        name: c"logSolver",
        description: "Integrator diagnostics: substeps per communication step",
    },
    LogCategoryInfo {
        category: LogCategory::Events,
        name: c"logEvents",
        description: "Impacts and lubrication-regime warnings",
    },
];

impl LogCategory {
    /// The category's name as a C string.
    pub fn name(self) -> &'static CStr {
        LOG_CATEGORIES[self as usize].name
    }

    /// The category named `name`.
    pub fn from_name(name: &str) -> Option<Self> {
        LOG_CATEGORIES
            .iter()
            .find(|c| c.name.to_bytes() == name.as_bytes())
            .map(|c| c.category)
    }

    /// Whether this is one of the `logStatus...` categories.
    pub fn is_status(self) -> bool {
        matches!(
            self,
            LogCategory::StatusWarning
                | LogCategory::StatusError
                | LogCategory::StatusDiscard
                | LogCategory::StatusFatal
        )
    }

    /// The category of a message whose status is `status` (non-OK statuses have their own).
    pub fn for_status(status: Status, otherwise: LogCategory) -> Self {
        match status {
            Status::Warning => LogCategory::StatusWarning,
            Status::Discard => LogCategory::StatusDiscard,
            Status::Error => LogCategory::StatusError,
            Status::Fatal => LogCategory::StatusFatal,
            Status::Ok | Status::Pending => otherwise,
        }
    }
}

/// Double every `#` that does not start a value-reference escape `#<r|i|b|s><digits>#`.
pub fn escape_hashes(message: &str) -> String {
    let mut out = Vec::with_capacity(message.len() + 8);
    escape_hashes_into(message, &mut out);
    out.pop(); // the NUL
    String::from_utf8(out).unwrap_or_default()
}

/// [`escape_hashes`] of `message` into `out` (cleared first) as a C string: interior NUL bytes
/// become `?` and a NUL ends it. `out` keeps its capacity, so a message no longer than the
/// longest one before costs no allocation.
fn escape_hashes_into(message: &str, out: &mut Vec<u8>) {
    out.clear();
    let bytes = message.as_bytes();
    let mut i = 0;
    while let Some(&b) = bytes.get(i) {
        match b {
            b'#' => {
                let escape_len = value_reference_escape_len(&bytes[i..]);
                if escape_len > 0 {
                    out.extend_from_slice(&bytes[i..i + escape_len]);
                    i += escape_len;
                    continue;
                }
                out.extend_from_slice(b"##");
            }
            0 => out.push(b'?'),
            _ => out.push(b),
        }
        i += 1;
    }
    out.push(0);
}

/// Length of a `#r12#` escape at the start of `bytes`, 0 if there is none.
fn value_reference_escape_len(bytes: &[u8]) -> usize {
    if !matches!(bytes.get(1), Some(b'r' | b'i' | b'b' | b's')) {
        return 0;
    }
    let digits = bytes
        .iter()
        .skip(2)
        .take_while(|b| b.is_ascii_digit())
        .count();
    if digits > 0 && bytes.get(2 + digits) == Some(&b'#') {
        3 + digits
    } else {
        0
    }
}

/// The instance's logger: the copied callback and the category switches.
#[derive(Debug)]
pub struct Logger {
    callback: fmi2CallbackLogger,
    environment: fmi2ComponentEnvironment,
    instance_name: CString,
    enabled: [bool; LOG_CATEGORIES.len()],
    /// The message being sent, formatted and escaped, kept between messages: once they have
    /// grown to the longest message, sending one allocates nothing (issue 5: no heap
    /// allocation inside `fmi2DoStep`, with logging on as well as off).
    buffers: RefCell<MessageBuffers>,
}

/// See [`Logger::buffers`].
#[derive(Debug, Default)]
struct MessageBuffers {
    formatted: String,
    sent: Vec<u8>,
}

/// The bytes [`Logger::buffers`] hold from instantiation: every message of a doStep (the
/// trace, logSolver's and logEvents' lines, 60–330 bytes) fits, so none of them allocates.
const MESSAGE_CAPACITY: usize = 1024;

impl MessageBuffers {
    fn with_capacity(bytes: usize) -> Self {
        MessageBuffers {
            formatted: String::with_capacity(bytes),
            sent: Vec::with_capacity(bytes + 16),
        }
    }
}

impl Clone for Logger {
    /// The same callback, name and switches, with buffers of its own.
    fn clone(&self) -> Self {
        Logger {
            callback: self.callback,
            environment: self.environment,
            instance_name: self.instance_name.clone(),
            enabled: self.enabled,
            buffers: RefCell::new(MessageBuffers::with_capacity(MESSAGE_CAPACITY)),
        }
    }
}

impl Logger {
    /// Copy the logger callback and environment out of `functions` (which may be `None`: no
    /// logging) and set the categories from `logging_on` (see the module doc).
    pub fn new(
        functions: Option<&fmi2CallbackFunctions>,
        instance_name: &str,
        logging_on: bool,
    ) -> Self {
        let (callback, environment) = match functions {
            Some(f) => (f.logger, f.componentEnvironment),
            None => (None, std::ptr::null_mut()),
        };
        let mut enabled = [logging_on; LOG_CATEGORIES.len()];
        for status_category in [
            LogCategory::StatusWarning,
            LogCategory::StatusDiscard,
            LogCategory::StatusError,
            LogCategory::StatusFatal,
        ] {
            enabled[status_category as usize] = true;
        }
        Self {
            callback,
            environment,
            instance_name: to_c_string(instance_name),
            enabled,
            buffers: RefCell::new(MessageBuffers::with_capacity(MESSAGE_CAPACITY)),
        }
    }

    /// Whether a message of `category` would reach the master (check this before formatting
    /// a message on a hot path).
    pub fn enabled(&self, category: LogCategory) -> bool {
        self.callback.is_some() && self.category_on(category)
    }

    /// The category's own switch (whether or not the master gave a logger callback).
    fn category_on(&self, category: LogCategory) -> bool {
        self.enabled[category as usize]
    }

    /// `fmi2SetDebugLogging`. The debug categories (`logAll`, `logSolver`, `logEvents`):
    /// on with no list → all on; on with a list → exactly the listed ones on (FMI 2.0: "only
    /// debug messages according to the categories argument shall be output"); off with no
    /// list → all off; off with a list → the listed ones off. The status categories
    /// (`logStatus...`) are switched only when listed by name (or all on with on and no
    /// list), so that warnings and errors keep reaching the master unless it asks otherwise.
    /// Listing `logAll` lists every category (status ones included): on with `logAll` → all
    /// on, off with `logAll` → all off. A later call can then switch single categories off
    /// again, and they stay off. An unknown category name is an error (nothing is changed).
    pub fn set_debug_logging(&mut self, on: bool, categories: &[&str]) -> Result<(), String> {
        let mut chosen = Vec::with_capacity(categories.len());
        for name in categories {
            match LogCategory::from_name(name) {
                Some(c) => chosen.push(c),
                None => {
                    let known: Vec<&str> = LOG_CATEGORIES
                        .iter()
                        .map(|c| c.name.to_str().unwrap_or("?"))
                        .collect();
                    return Err(format!(
                        "fmi2SetDebugLogging: unknown log category \"{name}\" (known: {})",
                        known.join(", ")
                    ));
                }
            }
        }
        let all_listed = chosen.contains(&LogCategory::All);
        for info in LOG_CATEGORIES.iter() {
            let c = info.category;
            let listed = all_listed || chosen.contains(&c);
            let slot = &mut self.enabled[c as usize];
            *slot = match (on, chosen.is_empty(), c.is_status()) {
                (true, true, _) => true,
                (true, false, false) => listed,
                (false, true, false) => false,
                (_, _, _) if listed => on,
                (_, _, _) => *slot,
            };
        }
        Ok(())
    }

    /// Send `message` with `status` under `category` (non-OK statuses always use their own
    /// `logStatus...` category), if enabled.
    pub fn log(&self, status: Status, category: LogCategory, message: &str) {
        self.log_args(status, category, format_args!("{message}"));
    }

    /// [`Logger::log`] of a message given as `format_args!`, formatted (only when it will be
    /// sent) into the logger's kept buffers, so that a message allocates nothing once the
    /// buffers have grown to it. A message sent while another is being sent (a master whose
    /// callback calls back into the FMU) uses buffers of its own.
    pub fn log_args(&self, status: Status, category: LogCategory, message: fmt::Arguments) {
        let category = LogCategory::for_status(status, category);
        if !self.enabled(category) {
            return;
        }
        let Some(callback) = self.callback else {
            return;
        };
        let mut own = MessageBuffers::default();
        let mut kept = self.buffers.try_borrow_mut();
        let buffers = match kept.as_deref_mut() {
            Ok(buffers) => buffers,
            Err(_) => &mut own,
        };
        buffers.formatted.clear();
        if fmt::write(&mut buffers.formatted, message).is_err() {
            buffers
                .formatted
                .push_str("(a log message that could not be formatted)");
        }
        escape_hashes_into(&buffers.formatted, &mut buffers.sent);
        // SAFETY: the callback is the master's fmi2CallbackLogger, called with valid
        // NUL-terminated strings that outlive the call (`sent` ends in the NUL that
        // `escape_hashes_into` put there), the format "%s" and exactly one `const char*`
        // vararg that matches it.
        unsafe {
            callback(
                self.environment,
                self.instance_name.as_ptr(),
                status.to_fmi(),
                category.name().as_ptr(),
                c"%s".as_ptr(),
                buffers.sent.as_ptr().cast::<std::ffi::c_char>(),
            );
        }
    }

    /// Log an error (category logStatusError).
    pub fn error(&self, message: &str) {
        self.log(Status::Error, LogCategory::StatusError, message);
    }

    /// Log an OK-status trace message under `logAll`.
    pub fn trace(&self, message: &str) {
        self.log(Status::Ok, LogCategory::All, message);
    }
}

/// A C string from text; interior NUL bytes become `?`.
pub fn to_c_string(text: &str) -> CString {
    CString::new(text.replace('\0', "?")).unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hashes_are_doubled_except_value_reference_escapes() {
        assert_eq!(escape_hashes("a#b"), "a##b");
        assert_eq!(escape_hashes("#r12# is 3"), "#r12# is 3");
        assert_eq!(escape_hashes("##"), "####");
        assert_eq!(escape_hashes("#r# #x1# #r1"), "##r## ##x1## ##r1");
        assert_eq!(escape_hashes("100% #i7#!"), "100% #i7#!");
        assert_eq!(escape_hashes("µm #"), "µm ##");
    }

    #[test]
    fn categories_have_the_brief_names() {
        let names: Vec<&str> = LOG_CATEGORIES
            .iter()
            .map(|c| c.name.to_str().unwrap_or(""))
            .collect();
        assert_eq!(
            names,
            [
                "logStatusWarning",
                "logStatusError",
                "logStatusDiscard",
                "logStatusFatal",
                "logAll",
                "logSolver",
                "logEvents"
            ]
        );
        for (i, c) in LOG_CATEGORIES.iter().enumerate() {
            assert_eq!(c.category as usize, i);
        }
    }

    #[test]
    fn unknown_category_changes_nothing() {
        let mut l = Logger::new(None, "x", false);
        let before = l.enabled;
        assert!(l.set_debug_logging(true, &["logSolver", "nope"]).is_err());
        assert_eq!(l.enabled, before);
    }

    #[test]
    fn set_debug_logging_semantics() {
        use LogCategory::*;
        let on = |l: &Logger| -> Vec<LogCategory> {
            LOG_CATEGORIES
                .iter()
                .map(|c| c.category)
                .filter(|&c| l.enabled[c as usize])
                .collect()
        };
        let mut l = Logger::new(None, "x", false);
        let status = vec![StatusWarning, StatusError, StatusDiscard, StatusFatal];
        assert_eq!(on(&l), status, "loggingOn = false at instantiation");
        assert_eq!(l.set_debug_logging(true, &[]), Ok(()));
        assert_eq!(on(&l).len(), 7);
        assert_eq!(l.set_debug_logging(true, &["logEvents"]), Ok(()));
        assert_eq!(
            on(&l),
            [status.clone(), vec![Events]].concat(),
            "only the listed debug one"
        );
        assert_eq!(l.set_debug_logging(false, &[]), Ok(()));
        assert_eq!(on(&l), status, "debug off, status kept");
        assert_eq!(l.set_debug_logging(false, &["logStatusWarning"]), Ok(()));
        assert_eq!(on(&l), vec![StatusError, StatusDiscard, StatusFatal]);
        assert_eq!(
            l.set_debug_logging(true, &["logStatusWarning", "logSolver"]),
            Ok(())
        );
        assert_eq!(
            on(&l),
            vec![
                StatusWarning,
                StatusError,
                StatusDiscard,
                StatusFatal,
                Solver
            ]
        );
    }

    /// `logAll` switches every category, and a category switched off after it stays off
    /// (the switch is the category's own, not "own or logAll").
    #[test]
    fn log_all_then_one_off_stays_off() {
        use LogCategory::*;
        let mut l = Logger::new(None, "x", false);
        assert_eq!(l.set_debug_logging(true, &["logAll"]), Ok(()));
        assert!(LOG_CATEGORIES.iter().all(|c| l.category_on(c.category)));
        assert_eq!(l.set_debug_logging(false, &["logSolver"]), Ok(()));
        assert!(
            !l.category_on(Solver),
            "logSolver switched off under logAll"
        );
        assert!(l.category_on(All) && l.category_on(Events));
        assert_eq!(l.set_debug_logging(false, &["logStatusWarning"]), Ok(()));
        assert!(!l.category_on(StatusWarning));
        assert!(l.category_on(StatusError));
        assert_eq!(l.set_debug_logging(false, &["logAll"]), Ok(()));
        assert!(LOG_CATEGORIES.iter().all(|c| !l.category_on(c.category)));
        // With no callback nothing is ever sent, whatever the switches say.
        assert_eq!(l.set_debug_logging(true, &[]), Ok(()));
        assert!(!l.enabled(StatusError));
    }
}
