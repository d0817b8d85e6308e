//! Typed errors of the actuator crate.

use thiserror::Error;

/// A parameter that is not physical, naming its field (e.g. `drive.rotor_inertia`).
#[derive(Debug, Clone, Error, PartialEq)]
#[error("field `{field}` = {}: expected {expected}", shown(*.value))]
#[non_exhaustive]
pub struct ParamError {
    /// Dotted path of the offending field.
    pub field: String,
    /// The value found.
    pub value: f64,
    /// What a valid value looks like.
    pub expected: String,
}

impl ParamError {
    /// A new error for `field` holding `value`.
    pub fn new(field: impl Into<String>, value: f64, expected: impl Into<String>) -> Self {
        ParamError {
            field: field.into(),
            value,
            expected: expected.into(),
        }
    }

    /// The same error with `prefix` put before the field path.
    pub fn within(mut self, prefix: &str) -> Self {
        self.field = format!("{prefix}{}", self.field);
        self
    }
}

/// `x` as written, or in scientific notation where it is 10⁶ or more, or below 10⁻³ (not 0).
pub(crate) fn shown(x: f64) -> String {
    if x.is_finite() && x != 0.0 && !(1e-3..1e6).contains(&x.abs()) {
        format!("{x:e}")
    } else {
        x.to_string()
    }
}
