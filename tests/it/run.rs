//! Whole runs: the default walk, logs read back, falls, interrupts, determinism, sweeps.

use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};

use harness::{LoadedScenario, RunOptions};

use crate::{logged, out_dir, run_sweep_file};

/// Channel name → message count, read back with the `mcap` crate.
fn channel_counts(path: &Path) -> std::collections::BTreeMap<String, u64> {
    let bytes = std::fs::read(path).unwrap();
    let summary = mcap::Summary::read(&bytes)
        .unwrap()
        .expect("summary section");
    let stats = summary.stats.expect("statistics");
    summary
        .channels
        .values()
        .map(|c| {
            (
                c.topic.clone(),
                stats
                    .channel_message_counts
                    .get(&c.id)
                    .copied()
                    .unwrap_or(0),
            )
        })
        .collect()
}

fn run(
    text: &str,
    dir: &Path,
    duration: Option<f64>,
    stop: Option<&AtomicBool>,
) -> harness::RunOutcome {
    let sc = LoadedScenario::from_str(text, "test.toml").unwrap();
    let opts = RunOptions {
        duration,
        stop,
        ..logged(dir)
    };
    harness::run(&sc, &opts).unwrap()
}

#[test]
fn default_walk_completes_and_logs() {
    let dir = out_dir("default_walk");
    let sc = LoadedScenario::builtin_default();
    let opts = logged(&dir);
    let out = harness::run(&sc, &opts).unwrap();
    let s = &out.summary;
    assert!(!s.fell, "fell: {:?} at {:?}", s.fall_reason, s.fall_time_s);
    assert_eq!(s.steps_completed, 10);
    // Ten steps of 0.5 m, the first and last half steps: the trunk travels about 4.5 m.
    assert!(
        s.distance_m > 4.0 && s.distance_m < 5.0,
        "distance {}",
        s.distance_m
    );
    assert!(s.min_margin_planned_m > 0.0);
    let counts = channel_counts(&dir.join("run.mcap"));
    let ticks = counts["/joint_states"];
    // One tick per millisecond and the start at t = 0.
    assert_eq!(ticks, (s.duration_s / 1e-3).round() as u64 + 1);
    for topic in [
        "/tf",
        "/joint_states/planned",
        "/zmp/planned",
        "/zmp/measured",
        "/contact/l_foot",
        "/contact/r_foot",
    ] {
        assert!(counts[topic] > 0, "{topic}");
    }
    assert_eq!(counts["/robot_description"], 1);
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    for key in [
        "gaitlab_version",
        "scenario",
        "fell",
        "fall_time_s",
        "fall_reason",
        "duration_s",
        "distance_m",
        "steps_planned",
        "steps_completed",
        "min_margin_planned_m",
        "min_margin_measured_m",
        "zmp_rms_error_m",
        "joints",
    ] {
        assert!(json.get(key).is_some(), "summary.json lacks {key}");
    }
    assert_eq!(json["joints"].as_object().unwrap().len(), 12);
    // The steady steps' windowed peaks: inside the whole run's, and there (the start from rest
    // sets the left knee's whole-run peak, so for it the two differ).
    for (name, j) in &s.joints {
        let (steady, all) = (j.peak_torque_window_steady_nm, j.peak_torque_window_nm);
        assert!(steady > 0.0 && steady <= all, "{name}: {steady} vs {all}");
        assert!(j.peak_speed_window_steady_rad_s > 0.0, "{name}");
    }
    let knee = &s.joints["l_knee"];
    assert!(
        knee.peak_torque_window_steady_nm < knee.peak_torque_window_nm - 5.0,
        "{knee:?}"
    );
    // One touchdown per step (the last half step included), alternating feet, each within
    // 0.15 s before and 3 ms after the planned heel strike of its step (the plan lands at T_c
    // after the step's heel-off; the swing height follows the stance foot so that the heel
    // meets the ground at the planned instant, and the last one touches four 0.5 ms steps
    // after it, 0.2 mm of heel height at its 0.1 m/s approach), at a speed into the ground
    // between 0 and 1 m/s.
    let pattern = harness::plan(&sc, &harness::resolve(&sc).unwrap()).unwrap();
    let g = pattern.gait();
    assert_eq!(s.touchdowns.len(), 10, "{:?}", s.touchdowns);
    for (k, td) in s.touchdowns.iter().enumerate() {
        let strike = pattern.step_time(k) + g.tc;
        assert!(
            td.t_s <= strike + 0.003 && td.t_s > strike - 0.15,
            "touchdown {k} at {} s, planned heel strike {strike} s",
            td.t_s
        );
        assert!(
            td.normal_speed_m_s > 0.0 && td.normal_speed_m_s < 1.0,
            "{td:?}"
        );
        if k > 0 {
            assert_ne!(td.foot, s.touchdowns[k - 1].foot);
        }
    }
    // Reproducibility records: the version and the content hashes of scenario and URDF.
    assert_eq!(json["gaitlab_version"], env!("CARGO_PKG_VERSION"));
    assert_eq!(
        json["scenario_sha256"],
        harness::sha256_hex(harness::DEFAULT_SCENARIO_TOML.as_bytes())
    );
    assert_eq!(
        json["urdf_sha256"],
        harness::sha256_hex(model::DEFAULT_URDF.as_bytes())
    );
    assert_eq!(json["sim_engine"], "tree");
}

#[test]
fn same_inputs_same_bytes() {
    let (a, b) = (out_dir("det_a"), out_dir("det_b"));
    run("", &a, Some(1.5), None);
    run("", &b, Some(1.5), None);
    for f in ["run.mcap", "summary.json"] {
        assert_eq!(
            std::fs::read(a.join(f)).unwrap(),
            std::fs::read(b.join(f)).unwrap(),
            "{f} differs"
        );
    }
}

/// sha256 of the built-in default walk's MCAP log and summary.json, 1.5 s of it. A change of these bytes is a
/// decision to make visibly: when this test fails, check that the change is intended (a
/// physics, planner, controller or log-format change), paste the printed values here and say
/// why in the commit. (Floating point through the C library's sin / cos: a new toolchain or
/// libm may change the last bits and so the digest; the determinism test above still holds.)
const GOLDEN_MCAP_SHA256: &str = "cdcad6672081846aa4cd24aaf64ecfc69008dcfae410cc708b0a41a4295906e8";
const GOLDEN_SUMMARY_SHA256: &str =
    "205d0f1f6f3aca6858546994c738e00fba1c55794f53676108488afd4ee63c26";

#[test]
fn golden_digest_of_a_short_default_walk() {
    let dir = out_dir("golden");
    let opts = RunOptions {
        duration: Some(1.5),
        ..logged(&dir)
    };
    harness::run(&LoadedScenario::builtin_default(), &opts).unwrap();
    let mcap = harness::sha256_hex(&std::fs::read(dir.join("run.mcap")).unwrap());
    let summary = harness::sha256_hex(&std::fs::read(dir.join("summary.json")).unwrap());
    assert!(
        mcap == GOLDEN_MCAP_SHA256 && summary == GOLDEN_SUMMARY_SHA256,
        "the default walk's bytes changed; if intended, set in tests/it/run.rs:\n\
         const GOLDEN_MCAP_SHA256: &str = \"{mcap}\";\n\
         const GOLDEN_SUMMARY_SHA256: &str = \"{summary}\";"
    );
}

#[test]
fn a_fall_is_reported_and_the_log_stays_valid() {
    let dir = out_dir("fall");
    // Almost no joint stiffness: the robot collapses.
    let text = "[servo]\nkp = { hip_pitch = 5.0, knee = 5.0, ankle_pitch = 5.0 }\n";
    let out = run(text, &dir, Some(3.0), None);
    let s = &out.summary;
    assert!(s.fell);
    let t = s.fall_time_s.unwrap();
    assert!(t > 0.0 && t < 3.0);
    // The reason names the limit crossed and what preceded it.
    let why = s.fall_reason.as_deref().unwrap();
    for part in ["trunk", "support polygon", "slip", "limit"] {
        assert!(why.contains(part), "{why}");
    }
    let counts = channel_counts(&dir.join("run.mcap"));
    assert!(counts["/events"] >= 1);
    // The start at t = 0 and one message per completed 1 ms control tick; the tick in which
    // the fall is detected (the simulator may run several steps per tick) is not logged.
    assert_eq!(counts["/joint_states"], (t / 1e-3 - 1e-6).ceil() as u64);
}

#[test]
fn an_interrupted_run_leaves_a_valid_log() {
    let dir = out_dir("interrupt");
    let stop = AtomicBool::new(false);
    let sc = LoadedScenario::builtin_default();
    let flag = |t: f64, _total: f64| {
        if t >= 0.5 {
            stop.store(true, Ordering::Relaxed);
        }
    };
    let opts = RunOptions {
        stop: Some(&stop),
        progress: Some(&flag),
        ..logged(&dir)
    };
    let out = harness::run(&sc, &opts).unwrap();
    assert!(out.interrupted);
    let counts = channel_counts(&dir.join("run.mcap"));
    assert!(
        counts["/joint_states"] >= 500 && counts["/joint_states"] < 700,
        "{counts:?}"
    );
}

#[test]
fn merged_shards_equal_an_unsharded_sweep() {
    let dir = out_dir("sweep");
    write_sweep_files(
        &dir,
        "[gait]\nsteps = 3\n[sim]\nsettle = 0.2\n",
        "name = \"t\"\nbase = \"base.toml\"\n[[axis]]\nkey = \"gait.h_ao\"\nvalues = [0.16, 0.20, 0.23]\n",
    );
    let sweep = study::Sweep::from_file(&dir.join("s.toml")).unwrap();
    let all = dir.join("all");
    study::run_sweep(
        &sweep,
        &all,
        &study::SweepOptions {
            jobs: 2,
            shard: None,
            progress: None,
            stop: None,
        },
    )
    .unwrap();
    let mut shards = Vec::new();
    for i in 0..2 {
        let d = dir.join(format!("shard{i}"));
        study::run_sweep(
            &sweep,
            &d,
            &study::SweepOptions {
                jobs: 1,
                shard: Some(study::Shard { index: i, count: 2 }),
                progress: None,
                stop: None,
            },
        )
        .unwrap();
        shards.push(d);
    }
    let merged = dir.join("merged");
    study::merge(&shards, &merged).unwrap();
    let csv = std::fs::read_to_string(all.join("summary.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 3 * 12, "{csv}");
    // A shard alone has no tables (its folder lacks the other cases), and says so.
    assert!(!shards[0].join("summary.csv").exists());
    // Two shards sharing one folder, run at the same time (a job array on one volume): the
    // one that completes the study writes the tables, the same bytes as an unsharded run.
    let shared = dir.join("shared");
    let reports: Vec<String> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..2)
            .map(|i| {
                let (sweep, shared) = (&sweep, &shared);
                scope.spawn(move || {
                    study::run_sweep(
                        sweep,
                        shared,
                        &study::SweepOptions {
                            jobs: 1,
                            shard: Some(study::Shard { index: i, count: 2 }),
                            progress: None,
                            stop: None,
                        },
                    )
                    .unwrap()
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    assert!(
        reports.iter().any(|r| r.contains("tables written")),
        "{reports:?}"
    );
    for f in [
        "summary.csv",
        "peak_torque.svg",
        "peak_speed.svg",
        "torque_speed_l_knee.svg",
        "timeseries_l_knee_torque.svg",
        "cases/c0002/summary.json",
    ] {
        for other in [&merged, &shared] {
            assert_eq!(
                std::fs::read(all.join(f)).unwrap(),
                std::fs::read(other.join(f)).unwrap(),
                "{f} differs in {}",
                other.display()
            );
        }
    }
    // Merging an incomplete set of shards is refused, naming the missing cases.
    let e = study::merge(&shards[..1], &dir.join("half")).unwrap_err();
    assert!(e.to_string().contains("c0001"), "{e}");
}

/// `dir/weak.urdf`: the shipped robot with knees of `effort` N m.
fn write_weak_knees(dir: &Path, effort: u32) {
    let urdf = model::DEFAULT_URDF.replace(
        r#"<limit lower="0.0" upper="2.6" effort="400" velocity="12"/>"#,
        &format!(r#"<limit lower="0.0" upper="2.6" effort="{effort}" velocity="12"/>"#),
    );
    assert_ne!(urdf, model::DEFAULT_URDF);
    std::fs::write(dir.join("weak.urdf"), urdf).unwrap();
}

#[test]
fn a_saturation_storm_is_flagged() {
    let dir = out_dir("storm");
    // Knees of 40 N m cannot hold the 0.82 m crouch: they saturate for good.
    write_weak_knees(&dir, 40);
    std::fs::write(dir.join("s.toml"), "[robot]\nurdf = \"weak.urdf\"\n").unwrap();
    let sc = LoadedScenario::from_file(&dir.join("s.toml")).unwrap();
    let opts = RunOptions {
        duration: Some(2.0),
        ..logged(&dir)
    };
    let out = harness::run(&sc, &opts).unwrap();
    let knees: Vec<_> = out
        .saturation_storms
        .iter()
        .filter(|(i, _)| model::JOINT_NAMES[*i].ends_with("knee"))
        .collect();
    assert!(!knees.is_empty(), "{:?}", out.saturation_storms);
    assert!(
        out.summary.joints["l_knee"].saturations as f64 * sim::DEFAULT_DT >= harness::STORM_TIME
    );
    if out.summary.fell {
        assert!(
            out.summary
                .fall_reason
                .as_deref()
                .unwrap()
                .contains("saturation storm")
        );
    }
    assert!(channel_counts(&dir.join("run.mcap"))["/events"] >= 2);
    // The saturation events carry the torque the servo commanded, above the 40 N m limit (the
    // applied, clipped one is exactly 40).
    let bytes = std::fs::read(dir.join("run.mcap")).unwrap();
    let mut commanded = Vec::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        let text = String::from_utf8_lossy(&m.data);
        if m.channel.topic == "/events"
            && let Some(rest) = text.split("knee torque saturated: commanded ").nth(1)
        {
            let v: f64 = rest.split(' ').next().unwrap().parse().unwrap();
            commanded.push(v);
        }
    }
    assert!(!commanded.is_empty());
    assert!(commanded.iter().all(|v| v.abs() > 40.0), "{commanded:?}");
}

#[test]
fn an_unclipped_study_reports_the_demand_above_the_limit() {
    // Knees of 100 N m: the default walk needs about 190 N m there. A study with
    // `[set.sim] effort_limit = "report"` applies and reports the demand, counted against the
    // limit; the same walk with the limit clipping shows the limit itself.
    let dir = out_dir("demand");
    write_weak_knees(&dir, 100);
    write_sweep_files(
        &dir,
        "[robot]\nurdf = \"weak.urdf\"\n[gait]\nsteps = 3\n[sim]\nsettle = 0.2\n",
        "name = \"demand\"\nbase = \"base.toml\"\n[set.sim]\neffort_limit = \"report\"\n[[axis]]\nkey = \"gait.h_ao\"\nvalues = [0.16]\n",
    );
    let out = dir.join("out");
    run_sweep_file(&dir.join("s.toml"), &out);
    let text = std::fs::read_to_string(out.join("cases/c0000/summary.json")).unwrap();
    let s: harness::Summary = serde_json::from_str(&text).unwrap();
    assert_eq!(s.effort_limit, "report");
    let knee = &s.joints["l_knee"];
    assert!(knee.peak_torque_nm > 150.0, "{knee:?}");
    assert!(knee.peak_torque_window_nm > 100.0, "{knee:?}");
    assert!(knee.time_above_effort_s > 0.1, "{knee:?}");
    assert!(
        (knee.worst_effort_excess_nm - (knee.peak_torque_nm - 100.0)).abs() < 1e-9,
        "{knee:?}"
    );
    let sizing = std::fs::read_to_string(out.join("sizing.md")).unwrap();
    let row = sizing
        .lines()
        .find(|l| l.starts_with("| l_knee |"))
        .unwrap();
    assert!(row.contains("| 100 / 12 |") && row.contains('*'), "{row}");
    let csv = std::fs::read_to_string(out.join("sizing.csv")).unwrap();
    assert!(csv.contains("l_knee,peak_torque_nm,"), "{csv}");

    // Clipped: the knee shows its limit, and the steps above it are the clipped ones.
    let sc = LoadedScenario::from_str(
        &std::fs::read_to_string(dir.join("base.toml")).unwrap(),
        "clip.toml",
    )
    .unwrap();
    let mut sc = sc;
    sc.base_dir = dir.clone();
    let clipped = harness::run(&sc, &RunOptions::default()).unwrap().summary;
    assert_eq!(clipped.effort_limit, "clip");
    let k = &clipped.joints["l_knee"];
    assert!((k.peak_torque_nm - 100.0).abs() < 1e-9, "{k:?}");
    assert!(
        k.saturations > 0 && k.worst_effort_excess_nm == 0.0,
        "{k:?}"
    );
}

/// A sweep refuses an outcome in its folder that no run of its study wrote, and a rerun resumes: complete cases are kept, not run again.
#[test]
fn a_sweep_refuses_a_case_folder_it_did_not_write_and_resumes_its_own() {
    let dir = out_dir("sweep_rerun");
    write_sweep_files(
        &dir,
        "[gait]\nsteps = 3\n[sim]\nsettle = 0.2\n",
        "name = \"t\"\nbase = \"base.toml\"\n[[axis]]\nkey = \"gait.h_ao\"\nvalues = [0.16]\n",
    );
    let out = dir.join("out");
    // An outcome that no run of this study wrote (no record of the study beside it).
    std::fs::create_dir_all(out.join("cases/c0000")).unwrap();
    std::fs::write(
        out.join("cases/c0000/error.txt"),
        "no feasible walking pattern\n",
    )
    .unwrap();
    let sweep = study::Sweep::from_file(&dir.join("s.toml")).unwrap();
    let opts = study::SweepOptions {
        jobs: 1,
        shard: None,
        progress: None,
        stop: None,
    };
    let e = study::run_sweep(&sweep, &out, &opts).unwrap_err();
    assert!(e.to_string().contains("c0000"), "{e}");
    std::fs::remove_dir_all(&out).unwrap();
    run_sweep_file(&dir.join("s.toml"), &out);
    let csv = std::fs::read_to_string(out.join("summary.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 12, "{csv}");
    // A rerun finds the case complete and does not run it again: same bytes.
    let before = std::fs::read(out.join("cases/c0000/summary.json")).unwrap();
    let modified = std::fs::metadata(out.join("cases/c0000/summary.json"))
        .unwrap()
        .modified()
        .unwrap();
    run_sweep_file(&dir.join("s.toml"), &out);
    assert_eq!(
        std::fs::read(out.join("cases/c0000/summary.json")).unwrap(),
        before
    );
    let again = std::fs::metadata(out.join("cases/c0000/summary.json"))
        .unwrap()
        .modified()
        .unwrap();
    assert_eq!(modified, again, "the complete case was not run again");
    // A summary another build wrote (a field this build writes missing) is named as such.
    let text = String::from_utf8(before).unwrap();
    let mut json: serde_json::Value = serde_json::from_str(&text).unwrap();
    json.as_object_mut().unwrap().remove("fell");
    std::fs::write(out.join("cases/c0000/summary.json"), json.to_string()).unwrap();
    let e = study::run_sweep(&sweep, &out, &opts).unwrap_err();
    assert!(
        e.to_string().contains("another gaitlab version") && e.to_string().contains("c0000"),
        "{e}"
    );
}

/// A study of more than `PLOT_CASES` cases gets the sizing tables and one torque–speed
/// envelope per plotted joint instead of a bar, a line and a point set per case.
#[test]
fn a_large_study_plots_envelopes_not_every_case() {
    let dir = out_dir("sweep_large");
    let n = study::PLOT_CASES + 1;
    write_sweep_files(
        &dir,
        "[gait]\nsteps = 3\n[sim]\nsettle = 0.1\n",
        &format!(
            "name = \"large\"\nbase = \"base.toml\"\nplot_joints = [\"l_knee\"]\n[[axis]]\nkey = \"gait.h_ao\"\nrange = [0.14, {}, 0.002]\n",
            0.14 + 0.002 * (n - 1) as f64 + 1e-6
        ),
    );
    let out = dir.join("out");
    let sweep = study::Sweep::from_file(&dir.join("s.toml")).unwrap();
    assert_eq!(sweep.cases.len(), n);
    study::run_sweep(
        &sweep,
        &out,
        &study::SweepOptions {
            jobs: 2,
            shard: None,
            progress: None,
            stop: None,
        },
    )
    .unwrap();
    assert!(!out.join("peak_torque.svg").exists());
    assert!(!out.join("timeseries_l_knee_torque.svg").exists());
    let svg = std::fs::read_to_string(out.join("torque_speed_l_knee.svg")).unwrap();
    assert!(svg.contains(&format!("envelope of {n} cases")), "{svg}");
    // Two envelope lines and the limit box, not a dot per operating point.
    assert_eq!(svg.matches("<circle").count(), 0);
    assert_eq!(svg.matches("<polyline").count(), 3);
    assert!(
        std::fs::read_to_string(out.join("sizing.md"))
            .unwrap()
            .contains("l_knee")
    );
}

/// A sweep test's two files in `dir`: the base scenario `base.toml` and the sweep `s.toml`.
fn write_sweep_files(dir: &Path, base: &str, sweep: &str) {
    std::fs::write(dir.join("base.toml"), base).unwrap();
    std::fs::write(dir.join("s.toml"), sweep).unwrap();
}

/// The largest touchdown speed into the ground of a run of `sc` with `sets` applied, the number
/// of touchdowns and the larger raw knee torque peak.
fn hardest_touchdown(sc: &LoadedScenario, sets: &[&str], name: &str) -> (f64, usize, f64) {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let sc = sc.with_overrides(&sets).unwrap();
    let dir = out_dir(name);
    let opts = RunOptions {
        summary: Some(dir.join("summary.json")),
        ..RunOptions::default()
    };
    let out = harness::run(&sc, &opts).unwrap();
    let s = &out.summary;
    assert!(
        !s.fell && s.steps_completed == s.steps_planned,
        "{name}: {s:?}"
    );
    let max = s
        .touchdowns
        .iter()
        .map(|t| t.normal_speed_m_s)
        .fold(0.0, f64::max);
    let knee = s.joints["l_knee"]
        .peak_torque_nm
        .max(s.joints["r_knee"].peak_torque_nm);
    (max, s.touchdowns.len(), knee)
}

/// Issue 13: the heel strikes are softened at their cause, the stance foot's real pose (sunk
/// into the sole, tilted) that made the heel land early while still descending. With the
/// landing-height correction and the ramped servo target (the defaults) the default walk lands
/// below 0.16 m/s and the rough terrain below 0.25 m/s; without them (the old behaviour) the
/// default walk hits at 0.221 m/s. Measured: 0.132 / 0.197 against 0.221 m/s
/// (docs/control.md, *Landing height*). On the rough terrain the clearance guard's lift rises
/// at a limited rate: its one-tick jumps at toe-off had clipped a knee at 400 N m (now 183).
#[test]
fn heels_land_softly_when_the_swing_height_follows_the_stance_foot() {
    let level = LoadedScenario::builtin_default();
    let (soft, n, _) = hardest_touchdown(&level, &[], "land_soft");
    assert_eq!(n, 10);
    let old = ["control.landing_height=false", "sim.servo_target=\"hold\""];
    let (hard, _, _) = hardest_touchdown(&level, &old, "land_hard");
    println!("default walk, hardest touchdown: {soft:.3} m/s (without: {hard:.3} m/s)");
    assert!(soft < 0.16 && hard > 0.2, "{soft} vs {hard}");
    let rough = LoadedScenario::from_file(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../scenarios/rough_terrain.toml"
    )))
    .unwrap();
    let (rough_soft, n, knee) = hardest_touchdown(&rough, &[], "land_rough");
    println!(
        "rough terrain, hardest touchdown: {rough_soft:.3} m/s over {n} touchdowns; knee peak {knee:.1} N m"
    );
    assert!(rough_soft < 0.25 && n == 10, "{rough_soft} over {n}");
    assert!(knee < 300.0, "knee peak {knee} N m");
}

/// The measured margin at the first toe-off from feet together (t ≈ 1.08 s) was set by the
/// paper's splined toe pivot pressing the rear toe up to 2 mm into the ground: the stiff servo
/// pushed the toe down, the rear foot kept 165–250 N on its toe, ahead of the planned ZMP, and
/// the robot rolled back onto the stance heel (docs/control.md, *Pivot guard*). Keeping the
/// planned pivot on the ground removes it. Measured: default walk 15.4 mm (9.7 without the
/// guard), stairs 7.7 mm (0.0, the ZMP on the polygon's edge, without).
#[test]
fn the_first_toe_off_keeps_its_margin_when_the_pivot_stays_on_the_ground() {
    let margin = |sc: &LoadedScenario, sets: &[&str], name: &str| {
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        let sc = sc.with_overrides(&sets).unwrap();
        let opts = RunOptions {
            summary: Some(out_dir(name).join("summary.json")),
            ..RunOptions::default()
        };
        let s = harness::run(&sc, &opts).unwrap().summary;
        assert!(!s.fell && s.steps_completed == s.steps_planned, "{name}");
        s.min_margin_measured_m
            .expect("the feet touched the ground")
    };
    let level = LoadedScenario::builtin_default();
    let with = margin(&level, &[], "pivot_on");
    let without = margin(&level, &["control.pivot_guard=false"], "pivot_off");
    let stairs = LoadedScenario::from_file(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../scenarios/stairs_up.toml"
    )))
    .unwrap();
    let stairs_with = margin(&stairs, &[], "pivot_stairs");
    println!(
        "measured minimum margin: default walk {with:.4} m (without the guard {without:.4} m), stairs {stairs_with:.4} m"
    );
    assert!(with > 0.013 && without < 0.012, "{with} vs {without}");
    assert!(stairs_with > 0.005, "stairs {stairs_with}");
}

/// The default walk on the two engines (gaitlab's tree dynamics and rapier's multibody, the
/// same contact law, servo and controller): the same outcome, both knees' RMS and 10 ms-window
/// peak torque within 5 %, the ZMP rms error within 2 mm (issue 14's tolerances for a change
/// of the simulator). The two integrate the Coriolis terms differently (explicit / rapier's
/// semi-implicit with its energy guard), so they are not expected to agree to the bit.
#[test]
fn the_tree_engine_walks_the_default_walk_as_rapier_does() {
    let base = LoadedScenario::builtin_default();
    let mut out = Vec::new();
    for engine in ["tree", "rapier"] {
        let sc = base
            .with_overrides(&[format!("sim.engine={engine}")])
            .unwrap();
        let r = harness::run(&sc, &RunOptions::default()).unwrap();
        out.push(r.summary);
    }
    let (t, r) = (&out[0], &out[1]);
    assert_eq!(
        (t.sim_engine.as_str(), r.sim_engine.as_str()),
        ("tree", "rapier")
    );
    for s in [t, r] {
        assert!(!s.fell, "{:?} at {:?}", s.fall_reason, s.fall_time_s);
        assert_eq!(s.steps_completed, s.steps_planned);
    }
    let (zt, zr) = (t.zmp_rms_error_m.unwrap(), r.zmp_rms_error_m.unwrap());
    eprintln!("ZMP rms error: tree {zt:.4} m, rapier {zr:.4} m");
    assert!((zt - zr).abs() < 0.002, "ZMP rms {zt} vs {zr}");
    for knee in ["l_knee", "r_knee"] {
        let (a, b) = (&t.joints[knee], &r.joints[knee]);
        for (what, x, y) in [
            ("RMS", a.rms_torque_nm, b.rms_torque_nm),
            (
                "10 ms peak",
                a.peak_torque_window_nm,
                b.peak_torque_window_nm,
            ),
        ] {
            eprintln!("{knee} {what}: tree {x:.2} N m, rapier {y:.2} N m");
            assert!((x - y).abs() < 0.05 * y, "{knee} {what}: {x} vs {y}");
        }
    }
}

/// The support-phase events of every shipped scenario's log number their steps as the plan does:
/// double support 0, single 0, double 1, single 1, …, single K−1, then the final double support
/// of step K−1 (at 8.100 s the default walk once logged "step 7: double support" for step 8's).
#[test]
fn every_scenarios_phase_events_number_their_steps_in_order() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    for name in ["level_ground", "rough_terrain", "stairs_up", "obstacle"] {
        let dir = out_dir(&format!("phases_{name}"));
        let sc = LoadedScenario::from_file(&root.join(format!("scenarios/{name}.toml"))).unwrap();
        let o = harness::run(&sc, &logged(&dir)).unwrap();
        let k = o.summary.steps_planned;
        let bytes = std::fs::read(dir.join("run.mcap")).unwrap();
        let got: Vec<String> = gaitlab_tests::read_events(&bytes)
            .into_iter()
            .filter(|(_, n, _)| n == "gaitlab.phase")
            .map(|(_, _, m)| m)
            .collect();
        let mut want = vec!["step 0: double support".to_string()];
        for s in 0..k {
            if s > 0 {
                want.push(format!("step {s}: double support"));
            }
            // Step s swings the right foot when s is even (the left foot supports).
            let foot = if s % 2 == 0 { "left" } else { "right" };
            want.push(format!("step {s}: single support on the {foot} foot"));
        }
        want.push(format!("step {}: double support", k - 1));
        assert_eq!(got, want, "{name}");
    }
}

/// `/joint_states/planned` carries the controller's feed-forward torque as its effort: while
/// the robot stands in the first 0.2 s (the plan barely moves), the quasi-static torque of the
/// planned posture is what the servos apply to hold it, joint by joint; an open-loop run sends
/// none, and its planned effort is NaN.
#[test]
fn the_planned_effort_is_the_feed_forward_torque() {
    let dir = out_dir("planned_effort");
    run("", &dir, Some(0.2), None);
    let bytes = std::fs::read(dir.join("run.mcap")).unwrap();
    let planned = gaitlab_tests::read_joint_states(&bytes, "/joint_states/planned");
    let measured = gaitlab_tests::read_joint_states(&bytes, "/joint_states");
    assert_eq!(planned.len(), measured.len());
    assert!(
        planned[0].3.iter().all(|x| x.is_nan()),
        "no command at t = 0"
    );
    let mut worst = (0.0f64, 0.0f64);
    for (p, m) in planned.iter().zip(&measured).skip(50) {
        assert_eq!(p.0, m.0);
        for i in 0..12 {
            assert!(p.3[i].is_finite());
            worst.0 = worst.0.max((p.3[i] - m.3[i]).abs());
            worst.1 = worst.1.max(m.3[i].abs());
        }
    }
    eprintln!(
        "standing: max |feed-forward − applied| {:.2} N m of max |applied| {:.2} N m",
        worst.0, worst.1
    );
    assert!(worst.1 > 20.0 && worst.0 < 0.1 * worst.1, "{worst:?}");

    let open = out_dir("planned_effort_open_loop");
    run(
        "[control]\nstabilizer = false\nfeedforward = false\n",
        &open,
        Some(0.05),
        None,
    );
    let bytes = std::fs::read(open.join("run.mcap")).unwrap();
    let planned = gaitlab_tests::read_joint_states(&bytes, "/joint_states/planned");
    assert!(planned.len() > 10);
    assert!(planned.iter().all(|p| p.3.iter().all(|x| x.is_nan())));
}
