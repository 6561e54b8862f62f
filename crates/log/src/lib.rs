//! The MCAP recorder: a run's log in ROS 2 message types that Foxglove and Rerun both read.
//!
//! [`Recorder`] takes plain data per control tick ([`LogTick`]) and occasional [`LogEvent`]s and
//! streams them into an MCAP file with the `mcap` crate: `ros2msg` schemas, `cdr` messages,
//! lz4 chunks of about 1 MiB, every time stamp (`log_time`, `publish_time`, `header.stamp`)
//! equal to a fixed epoch offset plus sim time. It depends only on the model, never on the
//! planner or the simulator. [`Topic`] lists the channels; `docs/logging.md` explains how to
//! open a log.

mod cdr;
mod core;
mod encode;
mod error;
mod options;
mod recorder;
mod schemas;
mod sink;
mod tick;
mod topic;

pub use error::LogError;
pub use options::{DEFAULT_EPOCH_OFFSET_NS, DEFAULT_VIZ_RATE_HZ, LogCompression, RecorderOptions};
pub use recorder::Recorder;
pub use tick::{LogEvent, LogTick, SupportPhase};
pub use topic::Topic;
