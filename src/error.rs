//! Errors as values. Every message names the field or variable, the value and the rule.

use crate::transmission::DefinitionError;

/// A substep that could not be completed: which mesh (if one is to blame), when, and why.
#[derive(Debug, Clone, PartialEq)]
pub struct SolverError {
    /// Simulation time of the last successful substep \[s\].
    pub time: f64,
    /// Mesh index (0..7, thesis order) when a mesh is the cause.
    pub mesh: Option<usize>,
    /// What went wrong.
    pub cause: String,
}

impl std::fmt::Display for SolverError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.mesh {
            Some(m) => write!(
                f,
                "solver stopped at t = {:.9} s, mesh {} ({}): {}",
                self.time,
                m + 1,
                crate::transmission::PAIR_NAMES[m],
                self.cause
            ),
            None => write!(
                f,
                "solver stopped at t = {:.9} s: {}",
                self.time, self.cause
            ),
        }
    }
}

/// Every error the library returns.
#[derive(Debug, Clone, PartialEq)]
pub enum Error {
    /// The transmission definition is invalid.
    Definition(DefinitionError),
    /// A configuration value, input or parameter is out of its valid range.
    Value {
        /// Name of the variable or field.
        name: String,
        /// The offending value.
        value: String,
        /// The rule it broke.
        rule: String,
    },
    /// The integrator could not continue.
    Solver(SolverError),
    /// A saved state could not be restored.
    State(String),
}

impl Error {
    /// Shorthand for [`Error::Value`].
    pub fn value(
        name: impl Into<String>,
        value: impl std::fmt::Display,
        rule: impl Into<String>,
    ) -> Self {
        Error::Value {
            name: name.into(),
            value: value.to_string(),
            rule: rule.into(),
        }
    }
}

impl std::fmt::Display for Error {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Error::Definition(e) => write!(f, "transmission definition: {e}"),
            Error::Value { name, value, rule } => write!(f, "`{name}` = {value}: {rule}"),
            Error::Solver(e) => write!(f, "{e}"),
            Error::State(s) => write!(f, "FMU state: {s}"),
        }
    }
}

impl std::error::Error for Error {}

impl From<DefinitionError> for Error {
    fn from(e: DefinitionError) -> Self {
        Error::Definition(e)
    }
}

impl From<SolverError> for Error {
    fn from(e: SolverError) -> Self {
        Error::Solver(e)
    }
}
