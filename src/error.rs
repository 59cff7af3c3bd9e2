//! The one error shape for an input value outside what it accepts: which field, what it held,
//! what is accepted. Every room that validates input returns it; the scene adds file and line.

/// An input value outside its accepted range.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{field} = {value}: {accepted}")]
pub struct FieldError {
    /// Path of the field as the scene file spells it (`atmosphere.constituents[1].phase.g`).
    pub field: String,
    /// The offending value, as text.
    pub value: String,
    /// What the field accepts ("accepted: -1 < g < 1").
    pub accepted: String,
}

impl FieldError {
    /// The error of `field` holding `value`, which accepts `accepted`.
    pub fn new(
        field: impl Into<String>,
        value: impl std::fmt::Display,
        accepted: impl Into<String>,
    ) -> Self {
        FieldError {
            field: field.into(),
            value: value.to_string(),
            accepted: accepted.into(),
        }
    }
}

/// Checks that `value` is finite and within `[min, max]`, naming `field` otherwise.
pub fn check_range(field: &str, value: f64, min: f64, max: f64) -> Result<(), FieldError> {
    if value.is_finite() && value >= min && value <= max {
        Ok(())
    } else {
        Err(FieldError::new(
            field,
            value,
            format!("accepted: finite, in [{min}, {max}]"),
        ))
    }
}

/// Checks that an integer `value` is within `[min, max]`, naming `field` otherwise.
pub fn check_count(field: &str, value: u64, min: u64, max: u64) -> Result<(), FieldError> {
    if value >= min && value <= max {
        Ok(())
    } else {
        Err(FieldError::new(
            field,
            value,
            format!("accepted: an integer in [{min}, {max}]"),
        ))
    }
}
