//! The binary under a real SIGINT / SIGTERM: the run stops, the MCAP log is finalised and
//! valid, and the exit code is 1.

use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::time::Duration;

/// Starts a 600 s run logging to `dir/run.mcap` and returns once its log has been written
/// for a while, with the child and the log's temporary file
/// (`.run.mcap.<pid>.<n>.partial`, the process's first one).
fn start_long_run(dir: &std::path::Path) -> (std::process::Child, PathBuf) {
    let child = Command::new(env!("CARGO_BIN_EXE_gaitlab"))
        .args(["run", "--duration", "600", "-o"])
        .arg(dir.join("run.mcap"))
        .arg("--summary")
        .arg(dir.join("summary.json"))
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    // Wait until the log has started (the plan takes a few tens of milliseconds).
    let partial = dir.join(format!(".run.mcap.{}.0.partial", child.id()));
    for _ in 0..600 {
        if partial.exists() {
            break;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    std::thread::sleep(Duration::from_millis(300));
    (child, partial)
}

fn interrupted_run_is_valid(signal: &str) {
    let dir = fresh_dir(&format!("signal-{signal}"));
    let mcap = dir.join("run.mcap");
    let (mut child, _) = start_long_run(&dir);
    let status = Command::new("kill")
        .args([signal, &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    let out = child.wait().unwrap();
    assert_eq!(out.code(), Some(1), "exit status {out:?}");
    let bytes = std::fs::read(&mcap).expect("the log is renamed into place");
    assert_complete_log(&bytes);
    assert!(dir.join("summary.json").exists());
}

#[test]
fn sigint_leaves_a_valid_log() {
    interrupted_run_is_valid("-INT");
}

#[test]
fn sigterm_leaves_a_valid_log() {
    interrupted_run_is_valid("-TERM");
}

fn fresh_dir(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Every message of a complete MCAP file reads back (CRCs and chunk indexes consistent), as
/// many as its statistics say.
fn assert_complete_log(bytes: &[u8]) {
    let summary = mcap::Summary::read(bytes)
        .unwrap()
        .expect("a finalised log has a summary section");
    let stats = summary.stats.expect("statistics");
    let mut n = 0u64;
    for message in mcap::MessageStream::new(bytes).unwrap() {
        message.unwrap();
        n += 1;
    }
    assert_eq!(n, stats.message_count);
    assert!(n > 0);
}

#[test]
fn concurrent_runs_to_one_path_leave_one_complete_log() {
    let dir = fresh_dir("concurrent");
    let mcap = dir.join("run.mcap");
    let spawn = |summary: &str| {
        Command::new(env!("CARGO_BIN_EXE_gaitlab"))
            .args(["run", "--duration", "2", "-o"])
            .arg(&mcap)
            .arg("--summary")
            .arg(dir.join(summary))
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap()
    };
    let (a, b) = (spawn("a.json"), spawn("b.json"));
    for child in [a, b] {
        let out = child.wait_with_output().unwrap();
        assert_eq!(
            out.status.code(),
            Some(0),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    assert_complete_log(&std::fs::read(&mcap).unwrap());
    let left: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .flatten()
        .filter(|e| e.file_name().to_string_lossy().ends_with(".partial"))
        .collect();
    assert!(left.is_empty(), "temporary files left: {left:?}");
}

#[test]
fn the_log_and_the_summary_must_be_different_files() {
    let dir = fresh_dir("same-output");
    let out = Command::new(env!("CARGO_BIN_EXE_gaitlab"))
        .args(["run", "-o"])
        .arg(dir.join("x"))
        .arg("--summary")
        .arg(dir.join("x"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("give them different files"), "{err}");
    assert_eq!(
        std::fs::read_dir(&dir).unwrap().count(),
        0,
        "nothing is written"
    );
}

#[test]
fn a_killed_run_leaves_a_temporary_file_that_the_next_run_names() {
    let dir = fresh_dir("killed");
    let mcap = dir.join("run.mcap");
    let (mut child, partial) = start_long_run(&dir);
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(partial.exists(), "SIGKILL leaves the temporary file");
    assert!(!mcap.exists(), "and no log under the final name");
    let out = Command::new(env!("CARGO_BIN_EXE_gaitlab"))
        .args(["run", "--duration", "0.1", "-o"])
        .arg(&mcap)
        .arg("--summary")
        .arg(dir.join("summary.json"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains(&partial.file_name().unwrap().to_string_lossy().into_owned()),
        "{err}"
    );
    assert_complete_log(&std::fs::read(&mcap).unwrap());
}

/// A sweep under SIGINT stops cleanly: no new case starts, exit 1 with a message that says how
/// to resume, the finished cases kept; the same command then resumes and completes the study.
#[test]
fn sigint_stops_a_sweep_and_the_same_command_resumes_it() {
    let dir = fresh_dir("signal-sweep");
    std::fs::write(
        dir.join("s.toml"),
        "name = \"stop\"\n[set.sim]\nduration = 3.0\n[[axis]]\nkey = \"gait.h_ao\"\nrange = [0.16, 0.199, 0.001]\n",
    )
    .unwrap();
    let out = dir.join("out");
    let sweep = |jobs: &str| {
        Command::new(env!("CARGO_BIN_EXE_gaitlab"))
            .args(["sweep", "s.toml", "-o", "out", "--jobs", jobs])
            .current_dir(&dir)
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap()
    };
    let child = sweep("1");
    // Wait until a few cases are done.
    let done = |out: &std::path::Path| {
        std::fs::read_dir(out.join("cases")).map_or(0, |rd| {
            rd.filter(|e| {
                e.as_ref()
                    .is_ok_and(|e| e.path().join("series.csv").exists())
            })
            .count()
        })
    };
    for _ in 0..600 {
        if done(&out) >= 2 {
            break;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let status = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    let result = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&result.stderr);
    assert_eq!(result.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("rerun the same command to resume"),
        "{stderr}"
    );
    let kept = done(&out);
    assert!((2..40).contains(&kept), "{kept} cases done when stopped");
    assert!(
        !out.join("summary.csv").exists(),
        "no tables of a part of the study"
    );
    let result = sweep("2").wait_with_output().unwrap();
    assert_eq!(
        result.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&result.stderr)
    );
    assert_eq!(done(&out), 40);
    let csv = std::fs::read_to_string(out.join("summary.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 40 * 12);
}
