//! The crate's one error type.

/// Everything that can stop a simulation.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SimError {
    /// A configuration value is out of its valid range.
    #[error("invalid simulation config: {field} = {value}: {message}")]
    Config {
        /// Name of the offending field.
        field: &'static str,
        /// Its value.
        value: f64,
        /// What is allowed.
        message: String,
    },
    /// The mechanism description is inconsistent (bad parent index, several roots, ...).
    #[error("invalid mechanism: body {body}: {message}")]
    Mechanism {
        /// Index of the offending body.
        body: usize,
        /// What is wrong.
        message: String,
    },
    /// The robot fell: trunk too low or too tilted.
    #[error("robot fell at t = {t:.4} s: {reason}")]
    Fell {
        /// Simulated time of the detection, s.
        t: f64,
        /// Which limit was crossed, with the numbers.
        reason: String,
    },
    /// The simulation diverged: non-finite state or exploding velocity.
    #[error("simulation diverged at t = {t:.4} s: {reason}")]
    Diverged {
        /// Simulated time of the detection, s.
        t: f64,
        /// What was found, with the numbers.
        reason: String,
    },
}
