//! The binary under a real SIGINT / SIGTERM: the run stops, the MCAP log is finalised and
//! valid, and the exit code is 1.

use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::time::Duration;

fn interrupted_run_is_valid(signal: &str) {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("signal-{signal}"));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let mcap = dir.join("run.mcap");
    let mut child = Command::new(env!("CARGO_BIN_EXE_gaitlab"))
        .args(["run", "--duration", "600", "-o"])
        .arg(&mcap)
        .arg("--summary")
        .arg(dir.join("summary.json"))
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    // Wait until the log has started (the plan takes a few tens of milliseconds).
    let partial = dir.join(".run.mcap.partial");
    for _ in 0..600 {
        if partial.exists() {
            break;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    std::thread::sleep(Duration::from_millis(300));
    let status = Command::new("kill")
        .args([signal, &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    let out = child.wait().unwrap();
    assert_eq!(out.code(), Some(1), "exit status {out:?}");
    let bytes = std::fs::read(&mcap).expect("the log is renamed into place");
    let summary = mcap::Summary::read(&bytes)
        .unwrap()
        .expect("a finalised log has a summary section");
    let stats = summary.stats.expect("statistics");
    assert!(stats.message_count > 0);
    // Every message decodes as a record of the file (CRCs and chunk indexes are consistent).
    let mut n = 0u64;
    for message in mcap::MessageStream::new(&bytes).unwrap() {
        message.unwrap();
        n += 1;
    }
    assert_eq!(n, stats.message_count);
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
