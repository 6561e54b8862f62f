//! gaitlab's harness: scenario → plan → simulation → MCAP log and summary; sweeps. It is the
//! only crate that writes files.

mod bench;
mod error;
pub use gaitlab_log as log;
mod model_report;
mod observe;
mod output;
mod plan_output;
pub mod plot;
mod run;
mod summary;

pub use bench::{BENCH_TABLE_HEADER, BenchPart, bench, median};
pub use control::{
    ControlParams, ControlTerms, Controller, OpenLoop, ServoCommand, WalkController,
};
pub use error::HarnessError;
pub use model_report::model_summary;
pub use observe::{
    AIRBORNE_TIME, Liftoff, SAMPLE_COLUMNS, STORM_TIME, SeriesRow, SizingSamples, Touchdown,
    TouchdownMeter,
};
pub use output::{OutputWriter, PendingFile, check_folder, check_target, write_atomic};
pub use plan_output::{csv_header, pattern_csv, pattern_plots, plan_to_files};
pub use run::{RunOptions, RunOutcome, check_plan, check_work, plan, run, sha256_hex, simulate};
pub use scenario::{
    DEFAULT_SCENARIO_TOML, LoadedScenario, Resolved, ScenarioError, ScenarioFile, num_text,
    read_text, resolve, toml_error,
};
pub use summary::{JointStats, JointSummary, PlannedLiftoff, PlannedPivotDig, Summary};
