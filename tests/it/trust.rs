//! Trust at the edges (issue 27): a plan that cannot balance, a time step the contact cannot
//! resolve, a run that leaves physics, outputs that are not plain files, study folders that
//! mix, work without a bound, overrides that set more than one key, bodies no mass could make.
//! Each test failed on the code before these checks (`2b1212c`).

use std::path::{Path, PathBuf};

use harness::{HarnessError, LoadedScenario, RunOptions};

use crate::logged;

fn out_dir(name: &str) -> PathBuf {
    crate::out_dir(&format!("trust-{name}"))
}

fn default_with(sets: &[&str]) -> LoadedScenario {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    LoadedScenario::builtin_default()
        .with_overrides(&sets)
        .unwrap()
}

fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// Item 1: longer steps on a faster cycle plan with the ZMP far outside the sole; the plan is
/// refused with the instant, the phase and the margin, and runs when the scenario asks.
#[test]
fn a_plan_that_cannot_balance_is_refused_unless_the_scenario_asks() {
    let sc = default_with(&["gait.ds=0.7", "gait.tc=0.7"]);
    let r = harness::resolve(&sc).unwrap();
    let e = harness::plan(&sc, &r).unwrap_err();
    assert_eq!(e.exit_code(), 2, "{e}");
    let msg = e.to_string();
    for n in [
        "cannot balance",
        "mm at t = ",
        "phase",
        "search.allow_negative_margin",
    ] {
        assert!(msg.contains(n), "{msg} lacks {n}");
    }
    let dir = out_dir("negative-margin");
    let sc = default_with(&[
        "gait.ds=0.7",
        "gait.tc=0.7",
        "search.allow_negative_margin=true",
    ]);
    let opts = RunOptions {
        summary: Some(dir.join("summary.json")),
        duration: Some(0.05),
        ..RunOptions::default()
    };
    let out = harness::run(&sc, &opts).unwrap();
    assert!(out.summary.allow_negative_margin);
    assert!(out.summary.min_margin_planned_m < -0.1);
    let json = std::fs::read_to_string(dir.join("summary.json")).unwrap();
    assert!(json.contains("\"allow_negative_margin\": true"), "{json}");
}

/// Item 1: every shipped scenario and every case of every shipped study plans at a margin of
/// at least zero.
#[test]
fn every_shipped_scenario_and_study_case_plans_at_a_positive_margin() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios");
    for entry in std::fs::read_dir(&root).unwrap() {
        let p = entry.unwrap().path();
        if p.extension().is_some_and(|e| e == "toml") {
            let sc = LoadedScenario::from_file(&p).unwrap();
            let r = harness::resolve(&sc).unwrap();
            let pattern = harness::plan(&sc, &r).unwrap_or_else(|e| panic!("{e}"));
            assert!(pattern.min_margin() >= 0.0, "{}", p.display());
        }
    }
    for entry in std::fs::read_dir(root.join("sweeps")).unwrap() {
        let p = entry.unwrap().path();
        let sweep = study::Sweep::from_file(&p).unwrap();
        for case in &sweep.cases {
            let mut sc = LoadedScenario::from_str(&case.scenario_text, &case.id).unwrap();
            sc.base_dir = sweep.base_dir.clone();
            let r = harness::resolve(&sc).unwrap();
            let pattern = harness::plan(&sc, &r)
                .unwrap_or_else(|e| panic!("{} {}: {e}", p.display(), case.id));
            assert!(pattern.min_margin() >= 0.0, "{} {}", p.display(), case.id);
        }
    }
}

/// Item 2a: a stiff ground at the default step is refused on both engines, with the largest
/// safe step named; a step inside that limit is accepted.
#[test]
fn the_time_step_is_checked_against_the_contact_on_both_engines() {
    for engine in ["tree", "rapier"] {
        for e_m in ["1e9", "1e10"] {
            let eng = format!("sim.engine=\"{engine}\"");
            let em = format!("contact.e_m={e_m}");
            let sc = default_with(&[&eng, &em]);
            let e = HarnessError::from(harness::resolve(&sc).unwrap_err());
            let msg = e.to_string();
            assert_eq!(e.exit_code(), 2, "{msg}");
            for n in [
                "sim.dt = 0.0005 s is too large",
                "set sim.dt <= ",
                "contact.e_m",
            ] {
                assert!(msg.contains(n), "{msg} lacks {n}");
            }
        }
    }
    let sc = default_with(&["contact.e_m=1e9", "sim.dt=0.0001"]);
    let r = harness::resolve(&sc).unwrap();
    let lim = r.contact_dt_max.unwrap();
    assert!(lim > 1e-4 && lim < 2.5e-4, "{lim}");
    // The default is inside its own limit.
    let r = harness::resolve(&LoadedScenario::builtin_default()).unwrap();
    assert!(r.sim.dt <= r.contact_dt_max.unwrap());
}

/// Item 2b: the same stiff ground run anyway (`sim.check_contact_step = false`) ends as
/// `diverged` with its reason and instant on both engines, never as a walk.
#[test]
fn a_run_that_leaves_physics_ends_as_diverged_never_walked() {
    for engine in ["tree", "rapier"] {
        let eng = format!("sim.engine=\"{engine}\"");
        let sc = default_with(&[&eng, "contact.e_m=1e10", "sim.check_contact_step=false"]);
        let dir = out_dir(&format!("diverged-{engine}"));
        let opts = RunOptions {
            duration: Some(1.0),
            ..logged(&dir)
        };
        let out = harness::run(&sc, &opts).unwrap();
        let s = &out.summary;
        assert_eq!(s.outcome, "diverged", "{engine}: {:?}", s.fall_reason);
        assert!(s.fell, "a divergence is not a walk");
        assert!(s.fall_time_s.is_some());
        assert!(out.paragraph().contains("DIVERGED"), "{}", out.paragraph());
        // The log of what happened is still valid.
        let bytes = std::fs::read(dir.join("run.mcap")).unwrap();
        assert!(mcap::Summary::read(&bytes).unwrap().is_some());
    }
}

/// Item 3: a character device is written in place and stays one; a failing device is an
/// error with its own exit code; a symbolic link keeps its place and its file is replaced;
/// a folder is refused before any work. The devices are made in the test's own folder
/// (as root; elsewhere the device part is skipped).
#[test]
fn outputs_never_replace_what_is_not_ours() {
    use std::os::unix::fs::FileTypeExt;
    let dir = out_dir("outputs");
    let sc = LoadedScenario::builtin_default();
    let run_to = |mcap: PathBuf, summary: PathBuf| {
        let opts = RunOptions {
            mcap: Some(mcap),
            summary: Some(summary),
            duration: Some(0.05),
            ..RunOptions::default()
        };
        harness::run(&sc, &opts)
    };
    let mknod = |name: &str, minor: u32| {
        std::process::Command::new("mknod")
            .arg(dir.join(name))
            .args(["c", "1", &minor.to_string()])
            .status()
            .is_ok_and(|s| s.success())
    };
    if mknod("null", 3) && mknod("full", 7) {
        run_to(dir.join("null"), dir.join("s.json")).unwrap();
        let t = std::fs::symlink_metadata(dir.join("null"))
            .unwrap()
            .file_type();
        assert!(t.is_char_device(), "the device was replaced");
        let e = run_to(dir.join("full"), dir.join("s2.json")).unwrap_err();
        assert_eq!(e.exit_code(), 3, "{e}");
        let t = std::fs::symlink_metadata(dir.join("full"))
            .unwrap()
            .file_type();
        assert!(t.is_char_device());
    } else {
        eprintln!("not root: the device part of this test is skipped");
    }
    std::fs::write(dir.join("real.mcap"), b"old").unwrap();
    std::os::unix::fs::symlink("real.mcap", dir.join("link.mcap")).unwrap();
    run_to(dir.join("link.mcap"), dir.join("s3.json")).unwrap();
    let meta = std::fs::symlink_metadata(dir.join("link.mcap")).unwrap();
    assert!(meta.file_type().is_symlink(), "the link was replaced");
    let bytes = std::fs::read(dir.join("real.mcap")).unwrap();
    assert!(
        mcap::Summary::read(&bytes).unwrap().is_some(),
        "its file is the new log"
    );
    std::fs::create_dir(dir.join("folder.mcap")).unwrap();
    let before = names(&dir);
    let e = run_to(dir.join("folder.mcap"), dir.join("s4.json")).unwrap_err();
    assert_eq!(e.exit_code(), 3, "{e}");
    assert!(e.to_string().contains("folder.mcap: is a folder"), "{e}");
    assert_eq!(names(&dir), before, "nothing written");
    assert!(names(&dir).iter().all(|n| !n.ends_with(".partial")));
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn sweep_opts() -> study::SweepOptions<'static> {
    study::SweepOptions {
        jobs: 1,
        shard: None,
        progress: None,
        stop: None,
    }
}

const BASE: &str = "[gait]\nsteps = 3\n[sim]\nsettle = 0.0\nduration = 0.05\n";

fn study(h_ao: &[f64]) -> String {
    format!(
        "name = \"t\"\nbase = \"base.toml\"\n[[axis]]\nkey = \"gait.h_ao\"\nvalues = {h_ao:?}\n"
    )
}

/// Item 4: a folder knows its study. Another study's shard, an edited case, a cut series, a
/// duplicate axis and a range whose count overflows are refused naming the case or the key;
/// a failed merge leaves no output folder.
#[test]
fn a_study_folder_knows_its_study() {
    let dir = out_dir("study");
    write(&dir, "base.toml", BASE);
    let a = study::Sweep::from_file(&write(&dir, "a.toml", &study(&[0.16, 0.2]))).unwrap();
    let b = study::Sweep::from_file(&write(&dir, "b.toml", &study(&[0.16, 0.21]))).unwrap();
    assert_ne!(a.id, b.id);
    let shared = dir.join("shared");
    let shard = |i| study::SweepOptions {
        shard: Some(study::Shard { index: i, count: 2 }),
        ..sweep_opts()
    };
    study::run_sweep(&a, &shared, &shard(0)).unwrap();
    let e = study::run_sweep(&b, &shared, &shard(1)).unwrap_err();
    assert_eq!(e.exit_code(), 2);
    assert!(e.to_string().contains("another study"), "{e}");
    assert!(!shared.join("cases/c0001").exists(), "nothing of B written");

    // A whole study, then damaged three ways.
    let whole = dir.join("whole");
    study::run_sweep(&a, &whole, &sweep_opts()).unwrap();
    study::finalize(&whole).unwrap();
    let toml = whole.join("cases/c0000/case.toml");
    let original = std::fs::read_to_string(&toml).unwrap();
    std::fs::write(&toml, original.replace("0.16", "0.2")).unwrap();
    let e = study::finalize(&whole).unwrap_err();
    assert!(
        e.to_string().contains("c0000") && e.to_string().contains("edited"),
        "{e}"
    );
    std::fs::write(&toml, &original).unwrap();
    let series = whole.join("cases/c0001/series.csv");
    let text = std::fs::read_to_string(&series).unwrap();
    std::fs::write(&series, &text[..text.len() - 7]).unwrap();
    let e = study::finalize(&whole).unwrap_err();
    assert!(
        e.to_string().contains("c0001") && e.to_string().contains("truncated"),
        "{e}"
    );
    let merged = dir.join("merged");
    let e = study::merge(std::slice::from_ref(&whole), &merged).unwrap_err();
    assert!(e.to_string().contains("c0001"), "{e}");
    assert!(!merged.exists(), "a failed merge leaves nothing");
    assert!(
        names(&dir).iter().all(|n| !n.contains("partial")),
        "{:?}",
        names(&dir)
    );
    std::fs::write(&series, &text).unwrap();
    study::merge(std::slice::from_ref(&whole), &merged).unwrap();
    assert!(merged.join("summary.csv").is_file());

    let dup = "name = \"d\"\nbase = \"base.toml\"\n[[axis]]\nkey = \"gait.h_ao\"\nvalues = [0.16]\n[[axis]]\nkey = \"gait.h_ao\"\nvalues = [0.2]\n";
    let e = study::Sweep::from_file(&write(&dir, "dup.toml", dup)).unwrap_err();
    assert!(e.to_string().contains("gait.h_ao"), "{e}");
    for range in ["[0.16, 0.2, 1e-300]", "[0, 1e300, 1]"] {
        let text = format!(
            "name = \"r\"\nbase = \"base.toml\"\n[[axis]]\nkey = \"gait.h_ao\"\nrange = {range}\n"
        );
        let e = study::Sweep::from_file(&write(&dir, "r.toml", &text)).unwrap_err();
        assert!(
            e.to_string().contains("values, allowed 1 to"),
            "{range}: {e}"
        );
    }
}

/// Item 5: the work a run asks for is estimated and bounded before it starts; no value inside
/// the documented ranges panics, aborts or hangs.
#[test]
fn the_work_of_a_run_is_bounded_before_it_starts() {
    let dir = out_dir("bounded");
    for sets in [
        &["sim.dt=1e-300"][..],
        &["sim.dt=1e-8"],
        &["sim.dt=1e-6", "sim.duration=3600"],
        &["sim.duration=3600"],
    ] {
        let sc = default_with(sets);
        let opts = logged(&dir);
        let e = harness::run(&sc, &opts).unwrap_err();
        assert_eq!(e.exit_code(), 2, "{sets:?}: {e}");
        assert!(e.to_string().contains("limits.max_"), "{sets:?}: {e}");
        assert!(names(&dir).is_empty(), "{sets:?}: nothing written");
    }
    // A limit raised by the scenario lets the run go on.
    let sc = default_with(&["limits.max_steps=1e7", "sim.duration=2000"]);
    let r = harness::resolve(&sc).unwrap();
    assert_eq!(r.limits.max_steps, 1e7);
}

/// Item 6: an override sets one key: a line break is refused; a file written with dotted keys
/// takes an override of one of them; a message names the user's own line after an override
/// added lines above it.
#[test]
fn an_override_sets_one_key_and_messages_keep_the_users_lines() {
    let sc = LoadedScenario::from_str("", "empty.toml").unwrap();
    let e = sc
        .with_overrides(&["gait.ds=0.4\ntc = 0.8".to_string()])
        .unwrap_err();
    assert!(e.to_string().contains("line break"), "{e}");
    let e = HarnessError::from(
        sc.with_overrides(&["gait.ds=0.4\n[sim]\ndt = 0.001".to_string()])
            .unwrap_err(),
    );
    assert_eq!(e.exit_code(), 2);

    let dotted =
        LoadedScenario::from_str("gait.ds = 0.45\ngait.tc = 0.9\n", "dotted.toml").unwrap();
    let set = dotted.with_overrides(&["gait.ds=0.4".to_string()]).unwrap();
    let r = harness::resolve(&set).unwrap();
    assert_eq!(r.gait.ds, 0.4);
    let set = dotted.with_overrides(&["gait.td=0.2".to_string()]).unwrap();
    assert_eq!(harness::resolve(&set).unwrap().gait.td, 0.2);

    let text = "[gait]\nds = 0.45\n\n[sim]\ndt = 5\n";
    let sc = LoadedScenario::from_str(text, "lines.toml").unwrap();
    let set = sc
        .with_overrides(&["gait.tc=0.9".to_string(), "gait.td=0.2".to_string()])
        .unwrap();
    let e = harness::resolve(&set).unwrap_err().to_string();
    assert!(e.starts_with("lines.toml: line 5: sim.dt = 5"), "{e}");
    let set = sc.with_overrides(&["gait.tc=-1".to_string()]).unwrap();
    let e = harness::resolve(&set).unwrap_err().to_string();
    assert!(
        e.starts_with("lines.toml: --set gait.tc=-1: gait.tc"),
        "{e}"
    );
}

/// Item 7: an inertia that no mass distribution has (a principal moment larger than the sum
/// of the other two) is refused naming the link.
#[test]
fn an_inertia_that_breaks_the_triangle_inequality_is_refused() {
    let dir = out_dir("inertia");
    let urdf = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets/huang2001_biped.urdf"),
    )
    .unwrap();
    let good = "<inertia ixx=\"0.005\" ixy=\"0\" ixz=\"0\" iyy=\"0.01\" iyz=\"0\" izz=\"0.012\"/>";
    assert!(urdf.contains(good));
    let bad = urdf.replacen(
        good,
        "<inertia ixx=\"0.005\" ixy=\"0\" ixz=\"0\" iyy=\"0.01\" iyz=\"0\" izz=\"0.02\"/>",
        1,
    );
    let p = write(&dir, "bad.urdf", &bad);
    let e = HarnessError::from(model::RobotModel::from_urdf_file(&p).unwrap_err());
    assert_eq!(e.exit_code(), 2);
    let msg = e.to_string();
    assert!(
        msg.contains("l_foot") && msg.contains("triangle inequality"),
        "{msg}"
    );
}
