//! The FMI 2.0 co-simulation layer, structured like the Modelica Association's Reference FMUs:
//!
//! - [`variables`]: THE variable table (value references, get/set dispatch, units, types, GUID);
//! - [`model`]: the IdleRattle model adapter (parameters, inputs, outputs ↔ [`crate::simulation`]);
//! - [`instance`]: the generic instance (state machine, status escalation, time handling);
//! - [`logger`]: logging through the master's callback, with categories;
//! - [`state`]: FMU-state snapshots and their versioned, GUID-checked serialisation;
//! - [`types`]: the FMI 2.0 C types;
//! - [`ffi`]: every exported `fmi2...` function (null checks, panic guard, delegate).
//!
//! No physics here: the model is reached only through [`crate::simulation::Simulation`].

pub mod ffi;
pub mod instance;
pub mod logger;
pub mod model;
pub mod state;
pub mod types;
pub mod variables;

pub use ffi::EXPORTED_FUNCTIONS;
pub use variables::{guid, MODEL_IDENTIFIER, VARIABLES};
