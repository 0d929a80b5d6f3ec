use thiserror::Error;

/// Invalid input to the engine. Every variant names the quantity and the value, so that a
/// caller can show it to a user without knowing the engine's internals.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum DemError {
    #[error("{name} = {value} is invalid: {expected}")]
    Invalid {
        name: &'static str,
        value: f64,
        expected: &'static str,
    },
    #[error("calibration failed: {0}")]
    Calibration(String),
    /// A triangle mesh no contact can use (no triangles, no area, an index out of range), or
    /// one that cannot be what it is asked to be (an open surface as a body).
    #[error("{0}")]
    Mesh(String),
    /// A model named that is not in the list, or a combination of models that cannot work.
    #[error("{0}")]
    Model(String),
    /// The stop flag of `cancel::scope` was raised during a calibration.
    #[error("stopped by a signal")]
    Cancelled,
}

/// Check `value` against `ok`; on failure return an error that names the quantity.
pub(crate) fn check(
    name: &'static str,
    value: f64,
    ok: bool,
    expected: &'static str,
) -> Result<f64, DemError> {
    if ok && value.is_finite() {
        Ok(value)
    } else {
        Err(DemError::Invalid {
            name,
            value,
            expected,
        })
    }
}

pub(crate) fn positive(name: &'static str, value: f64) -> Result<f64, DemError> {
    check(name, value, value > 0.0, "must be a finite number > 0")
}
