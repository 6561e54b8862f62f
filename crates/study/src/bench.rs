//! `gaitlab bench`'s study rows: wall-clock timings of the paper's three actuator studies
//! (the optimizer's row is [`crate::optimize::bench_optimize`]). Timings go here, never into
//! tests.

use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

use harness::{HarnessError, median};

use crate::sweep::{BUILTIN_STUDIES, Sweep, SweepOptions, run_sweep};

/// The three studies `gaitlab bench` times: read from `studies_dir`
/// (`fig7_foot_clearance.toml`, …) or, without it, the ones embedded in the binary. Read
/// before any timing runs, so a missing or bad file fails first.
pub fn load_studies(studies_dir: Option<&Path>) -> Result<Vec<Sweep>, HarnessError> {
    BUILTIN_STUDIES
        .iter()
        .map(|(name, _)| match studies_dir {
            Some(dir) => Sweep::from_file(&dir.join(format!("{name}.toml"))),
            None => Sweep::builtin(name),
        })
        .collect()
}

/// Times each of `sweeps` (from [`load_studies`]) `repeats` times into `scratch` and returns
/// the rows of `gaitlab bench`'s table ([`harness::BENCH_TABLE_HEADER`]).
pub fn bench_studies(
    sweeps: Vec<Sweep>,
    scratch: &Path,
    jobs: usize,
    repeats: usize,
) -> Result<String, HarnessError> {
    let repeats = repeats.max(1);
    let mut out = String::new();
    let mut total = 0.0;
    for ((name, _), sweep) in BUILTIN_STUDIES.iter().zip(sweeps) {
        let mut ts = Vec::new();
        let dir = scratch.join(name);
        for _ in 0..repeats {
            // Every repeat runs every case: a folder left by an earlier repeat, or by an earlier
            // build, would be resumed (or refused) instead of timed.
            clear_study_folder(&dir)?;
            let t0 = Instant::now();
            run_sweep(
                &sweep,
                &dir,
                &SweepOptions {
                    stop: None,
                    jobs,
                    shard: None,
                    progress: None,
                },
            )?;
            ts.push(t0.elapsed().as_secs_f64());
        }
        let t = median(ts);
        total += t;
        let _ = writeln!(
            out,
            "| study {name} ({} cases, {jobs} threads) | {repeats} | {t:.2} s wall |",
            sweep.cases.len()
        );
    }
    let _ = writeln!(
        out,
        "| the three studies together | {repeats} | {total:.2} s wall |"
    );
    Ok(out)
}

/// Removes the study folder `dir` of an earlier timing (one with a `sweep.json`); a missing
/// folder is fine, and anything else at `dir` is refused rather than removed.
fn clear_study_folder(dir: &Path) -> Result<(), HarnessError> {
    if !dir.exists() {
        return Ok(());
    }
    if !dir.join("sweep.json").is_file() {
        return Err(HarnessError::input(format!(
            "{}: not a study folder of `gaitlab bench` (no sweep.json): choose another --scratch",
            dir.display()
        )));
    }
    std::fs::remove_dir_all(dir).map_err(|e| HarnessError::io(dir, e))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A timing starts from nothing: an earlier study folder is removed, anything else refused.
    #[test]
    fn only_a_study_folder_is_cleared() {
        let root = std::env::temp_dir().join(format!("gaitlab-bench-clear-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&root);
        assert!(
            clear_study_folder(&root).is_ok(),
            "a missing folder is fine"
        );
        std::fs::create_dir_all(root.join("cases")).unwrap();
        std::fs::write(root.join("notes.txt"), "mine").unwrap();
        let e = clear_study_folder(&root).unwrap_err();
        assert!(e.to_string().contains("no sweep.json"), "{e}");
        assert!(root.join("notes.txt").is_file(), "nothing removed");
        std::fs::write(root.join("sweep.json"), "{}").unwrap();
        clear_study_folder(&root).unwrap();
        assert!(!root.exists());
    }
}
