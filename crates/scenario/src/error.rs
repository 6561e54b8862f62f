//! Why a scenario could not be read or resolved.

/// A scenario that cannot be used: nothing was planned, simulated or written.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ScenarioError {
    /// Bad input (the scenario file, a file it names, or a value out of range).
    #[error("{message}")]
    Input {
        /// What is wrong, naming the file, the line and key, and the allowed range.
        message: String,
    },
    /// The scenario's URDF was rejected.
    #[error(transparent)]
    Model(Box<model::ModelError>),
}

impl From<model::ModelError> for ScenarioError {
    fn from(e: model::ModelError) -> Self {
        ScenarioError::Model(Box::new(e))
    }
}

impl ScenarioError {
    /// Shorthand for an input error.
    pub fn input(message: impl Into<String>) -> ScenarioError {
        ScenarioError::Input {
            message: message.into(),
        }
    }
}

/// A number for a message: plain where it reads well (0.0005, 81.2), in scientific notation
/// where it does not (1.000e9, 1.000e-300).
pub fn num_text(v: f64) -> String {
    let a = v.abs();
    if v != 0.0 && a.is_finite() && !(1e-4..1e6).contains(&a) {
        format!("{v:.3e}")
    } else {
        format!("{v}")
    }
}
