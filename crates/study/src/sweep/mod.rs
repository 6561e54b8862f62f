//! `gaitlab sweep`: a base scenario and a grid over any of its keys; every case planned and
//! simulated (in parallel, one simulation per thread), then tables and plots for sizing the
//! actuators (the paper's Figs. 7–9).
//!
//! Layout of the output folder:
//! - `cases/<id>/summary.json`, `cases/<id>/series.csv` (100 Hz torque and speed of every
//!   joint), `cases/<id>/case.toml` (the scenario the case ran), optional `run.mcap`;
//! - `summary.csv`, `peak_torque.svg`, `peak_speed.svg` (every step) and
//!   `peak_torque_window.svg`, `peak_speed_window.svg` (over `output.peak_window_s`), `timeseries_<joint>.svg`,
//!   `torque_speed_<joint>.svg`, written by [`finalize`] from the case files alone, so that a
//!   merge of shards gives the same bytes as one unsharded run.
//!
//! Files: `grid.rs` (the study file, its axes and cases), `cases.rs` (running them: shards,
//! threads, case folders, the manifest), `merge.rs` (shards into one folder), `tables.rs` (the
//! tables and reports, [`finalize`]), `plots.rs` (the charts).

mod cases;
mod grid;
mod merge;
mod plots;
mod tables;

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use model::{JOINT_NAMES, NUM_JOINTS};
use serde::Deserialize;

use harness::HarnessError;
use harness::LoadedScenario;
use harness::Summary;
use harness::plot::{BarChart, Chart, Series};
use harness::write_atomic;
use harness::{RunOptions, run};

pub use cases::{SIZING_SAMPLES, Shard, SweepOptions, run_sweep};
pub use grid::{BUILTIN_STUDIES, Case, CaseSets, MAX_CASES, Sweep};
pub use merge::merge;
pub use tables::{PLOT_CASES, finalize};

use cases::*;
use plots::*;
use tables::*;
