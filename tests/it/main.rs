//! Cross-crate integration tests: scenario files, bad input, runs, logs, determinism, sweeps.

mod claims;
mod input;
mod newton;
mod optimize;
mod parity;
mod run;
mod sizing;
mod trust;
mod zmp;

use std::path::{Path, PathBuf};

use harness::RunOptions;

/// A fresh, empty folder `name` for a test's outputs under cargo's test tmp folder.
fn out_dir(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Runs a sweep file into `out` on one thread.
fn run_sweep_file(file: &Path, out: &Path) {
    let sweep = study::Sweep::from_file(file).unwrap();
    study::run_sweep(
        &sweep,
        out,
        &study::SweepOptions {
            jobs: 1,
            shard: None,
            progress: None,
            stop: None,
        },
    )
    .unwrap();
}

/// Run options that write `dir/run.mcap` and `dir/summary.json`, everything else default.
fn logged(dir: &Path) -> RunOptions<'static> {
    RunOptions {
        mcap: Some(dir.join("run.mcap")),
        summary: Some(dir.join("summary.json")),
        ..RunOptions::default()
    }
}
