//! The harness's errors and how they map to exit codes.

/// Everything that can stop a harness command.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum HarnessError {
    /// Bad input (scenario, sweep or URDF file, or a value out of range): nothing was written.
    #[error("{message}")]
    Input {
        /// What is wrong, naming the file, the line and key, and the allowed range.
        message: String,
    },
    /// The URDF was rejected.
    #[error(transparent)]
    Model(Box<model::ModelError>),
    /// No walking pattern satisfies the parameters.
    #[error("{source_name}: no feasible walking pattern: {error}")]
    Plan {
        /// Scenario that asked for it.
        source_name: String,
        /// The planner's reason.
        error: Box<planner::PlanError>,
    },
    /// The plan exists but cannot be walked as asked: its planned ZMP leaves the support
    /// polygon, or its swing foot passes through the ground. In a study, a result of the case
    /// (like [`HarnessError::Plan`]), not an abort.
    #[error("{message}")]
    Infeasible {
        /// What is wrong, with the instant and the key to change.
        message: String,
    },
    /// Writing an output failed.
    #[error("{path}: {message}")]
    Io {
        /// File being written.
        path: String,
        /// The operating system's message.
        message: String,
    },
    /// The run started and then failed (fell, diverged or was interrupted); the log written
    /// so far is valid and the summary says why.
    #[error("{message}")]
    RunFailed {
        /// What happened, with the time.
        message: String,
    },
}

impl From<scenario::ScenarioError> for HarnessError {
    fn from(e: scenario::ScenarioError) -> Self {
        match e {
            scenario::ScenarioError::Input { message } => HarnessError::Input { message },
            scenario::ScenarioError::Model(m) => HarnessError::Model(m),
            // The enum is non-exhaustive: a future kind is bad input too.
            other => HarnessError::input(other.to_string()),
        }
    }
}

impl From<model::ModelError> for HarnessError {
    fn from(e: model::ModelError) -> Self {
        HarnessError::Model(Box::new(e))
    }
}

impl HarnessError {
    /// Process exit code: 2 for bad input (nothing written), 3 for an output that cannot be
    /// written, 1 for a run that started and then failed (fell, diverged, interrupted).
    pub fn exit_code(&self) -> u8 {
        match self {
            HarnessError::Input { .. }
            | HarnessError::Model(_)
            | HarnessError::Plan { .. }
            | HarnessError::Infeasible { .. } => 2,
            HarnessError::Io { .. } => 3,
            HarnessError::RunFailed { .. } => 1,
        }
    }

    /// Shorthand for an input error.
    pub fn input(message: impl Into<String>) -> HarnessError {
        HarnessError::Input {
            message: message.into(),
        }
    }

    /// Shorthand for an I/O error on `path`.
    pub fn io(path: &std::path::Path, e: impl std::fmt::Display) -> HarnessError {
        HarnessError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        }
    }
}
