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
mod resolve;
mod run;
mod scenario;
mod summary;

pub use bench::{BENCH_TABLE_HEADER, BenchPart, bench, median};
pub use control::{
    ControlParams, ControlTerms, Controller, OpenLoop, ServoCommand, WalkController,
};
pub use error::{HarnessError, num_text};
pub use model_report::model_summary;
pub use observe::{
    AIRBORNE_TIME, Liftoff, SAMPLE_COLUMNS, STORM_TIME, SeriesRow, SizingSamples, Touchdown,
    TouchdownMeter,
};
pub use output::{OutputWriter, PendingFile, check_folder, check_target, write_atomic};
pub use plan_output::{csv_header, pattern_csv, pattern_plots, plan_to_files};
pub use resolve::{Resolved, resolve};
pub use run::{RunOptions, RunOutcome, check_plan, check_work, plan, run, sha256_hex, simulate};
pub use scenario::{LoadedScenario, ScenarioFile, read_text, toml_error};
pub use summary::{JointStats, JointSummary, Summary};

/// The built-in default scenario (the paper's Fig. 5), as commented TOML: the text of
/// `scenarios/level_ground.toml`, which `gaitlab run` uses when given no scenario.
pub const DEFAULT_SCENARIO_TOML: &str = include_str!("../../../scenarios/level_ground.toml");
