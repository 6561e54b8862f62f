//! The walking controller in whole runs: it is what keeps the default walk up, and its
//! scenario section is range-checked.

use harness::{LoadedScenario, RunOptions};

fn run(text: &str, duration: f64) -> harness::Summary {
    let sc = LoadedScenario::from_str(text, "control.toml").unwrap();
    let opts = RunOptions {
        duration: Some(duration),
        ..RunOptions::default()
    };
    harness::run(&sc, &opts).unwrap().summary
}

#[test]
fn open_loop_falls_where_the_stabiliser_walks() {
    // Without the stabiliser the default walk tips over in the first steps (issue 5).
    let open = run("[control]\nstabilizer = false\n", 3.5);
    assert!(open.fell, "open loop did not fall: {open:?}");
    assert!(open.fall_time_s.unwrap() < 3.5);
    // With it, the same 3.5 s hold two completed steps, no fall, no saturation.
    let closed = run("", 3.5);
    assert!(!closed.fell, "{:?}", closed.fall_reason);
    assert!(closed.steps_completed >= 2, "{}", closed.steps_completed);
    for (name, j) in &closed.joints {
        assert_eq!(j.saturations, 0, "{name} saturated");
        assert!(
            j.max_tracking_error_rad < 0.05,
            "{name}: {}",
            j.max_tracking_error_rad
        );
    }
}

#[test]
fn control_ranges_name_line_key_and_range() {
    let text = "[control]\nk_zmp = 15.0\nk_dcm = 50.0\n";
    let sc = LoadedScenario::from_str(text, "bad.toml").unwrap();
    let e = harness::resolve(&sc).unwrap_err().to_string();
    assert!(e.contains("bad.toml: line 3"), "{e}");
    assert!(e.contains("control.k_dcm = 50"), "{e}");
    assert!(e.contains("[0, 20]"), "{e}");
    let sc = LoadedScenario::from_str("[control]\nk_p = 1.0\n", "bad.toml");
    assert!(sc.is_err());
}
