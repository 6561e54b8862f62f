//! Errors of the MCAP recorder.

/// Why a log could not be written.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum LogError {
    /// The MCAP writer failed (usually an I/O error of the underlying file); the message
    /// carries the cause (e.g. "No space left on device").
    #[error("MCAP write failed: {}", with_causes(.0))]
    Mcap(#[from] mcap::McapError),
    /// The log's writer thread could not start, panicked or stopped early.
    #[error("MCAP writer thread: {0}")]
    Writer(String),
    /// A recorder option is out of range.
    #[error("recorder option {option} = {value} is invalid: {expected}")]
    Option {
        /// Option name, as in [`super::RecorderOptions`].
        option: &'static str,
        /// The value given.
        value: f64,
        /// What is allowed.
        expected: &'static str,
    },
    /// A sim time is negative, not finite, or too large for a ROS 2 time stamp.
    #[error("sim time {t_s} s cannot be logged: {reason}")]
    BadTime {
        /// The offending sim time, s.
        t_s: f64,
        /// What is wrong with it.
        reason: &'static str,
    },
    /// Ticks must come in time order, and so must events (MCAP readers require `log_time` to
    /// be non-decreasing per channel).
    #[error("sim time {t_s} s is before the previous one of its kind, {previous_s} s")]
    TimeBackwards {
        /// The new sim time, s.
        t_s: f64,
        /// The last sim time written, s.
        previous_s: f64,
    },
    /// A tick does not carry one pose per model link.
    #[error("tick at {t_s} s has {got} link poses, the model has {expected} links")]
    LinkCount {
        /// Sim time of the tick, s.
        t_s: f64,
        /// Number of links of the model.
        expected: usize,
        /// Number of poses given.
        got: usize,
    },
    /// A saturation event names a joint index outside `0..12`.
    #[error("saturation event at {t_s} s names joint index {joint}; there are 12 joints")]
    JointIndex {
        /// Sim time of the event, s.
        t_s: f64,
        /// The index given.
        joint: usize,
    },
}

/// An error's message followed by those of its sources (the `mcap` crate's I/O error names
/// only its kind; the operating system's reason is its source).
fn with_causes(e: &dyn std::error::Error) -> String {
    let mut text = e.to_string();
    let mut source = e.source();
    while let Some(s) = source {
        let t = s.to_string();
        if !text.contains(&t) {
            text.push_str(": ");
            text.push_str(&t);
        }
        source = s.source();
    }
    text
}
