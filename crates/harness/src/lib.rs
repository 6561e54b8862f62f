//! The harness: scenario → plan → simulation → MCAP log and summaries; sweeps.
//!
//! It is the only crate that writes files.

pub mod log;
mod model_report;

pub use model_report::model_summary;
