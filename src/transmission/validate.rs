//! Validation of a transmission definition (placeholder).
use super::{DefinitionError, TransmissionDef};

/// Check every rule; the first broken one is returned.
pub fn validate(_def: &TransmissionDef, _origin: &str) -> Result<(), DefinitionError> {
    Ok(())
}
