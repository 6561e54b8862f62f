//! Bad input: clear errors naming file, line, key and range; exit code 2; no panic; nothing written.

use std::path::Path;

use harness::{HarnessError, LoadedScenario, RunOptions};
use proptest::prelude::*;

fn err_of(text: &str) -> HarnessError {
    let sc = match LoadedScenario::from_str(text, "bad.toml") {
        Ok(sc) => sc,
        Err(e) => return e.into(),
    };
    match harness::resolve(&sc) {
        Ok(_) => panic!("accepted: {text}"),
        Err(e) => e.into(),
    }
}

fn check(text: &str, needles: &[&str]) {
    let e = err_of(text);
    assert_eq!(e.exit_code(), 2, "{e}");
    let msg = e.to_string();
    assert!(msg.starts_with("bad.toml"), "names the file: {msg}");
    for n in needles {
        assert!(msg.contains(n), "{msg:?} lacks {n:?}");
    }
}

#[test]
fn every_shipped_scenario_resolves() {
    for entry in std::fs::read_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios")).unwrap() {
        let p = entry.unwrap().path();
        if p.extension().is_some_and(|e| e == "toml") {
            let sc = LoadedScenario::from_file(&p).unwrap();
            harness::resolve(&sc).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
        }
    }
    for entry in
        std::fs::read_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/sweeps")).unwrap()
    {
        let p = entry.unwrap().path();
        study::Sweep::from_file(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    }
}

#[test]
fn builtin_default_is_the_level_ground_file() {
    let a = LoadedScenario::builtin_default();
    let b = LoadedScenario::from_file(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../scenarios/level_ground.toml"
    )))
    .unwrap();
    assert_eq!(a.text, b.text);
    let (ra, rb) = (harness::resolve(&a).unwrap(), harness::resolve(&b).unwrap());
    assert_eq!(ra.gait, rb.gait);
    assert_eq!(ra.sim, rb.sim);
}

#[test]
fn unknown_key_names_line_and_key() {
    check("[gait]\nds = 0.5\ntdd = 0.2\n", &["line 3", "tdd"]);
    check("[gaitt]\n", &["line 1", "gaitt"]);
}

#[test]
fn wrong_type_names_line() {
    check("[gait]\n\nds = \"long\"\n", &["line 3"]);
}

#[test]
fn ranges_name_key_and_allowed_range() {
    check(
        "[gait]\ntd = 0.95\n",
        &["line 2", "gait.td = 0.95", "(0, 0.9)"],
    );
    check("[gait]\ntm = 0.1\n", &["gait.tm", "td < tm < tc"]);
    check("[gait]\nq_b = -1.7\n", &["gait.q_b", "(-1.5, 1.5)"]);
    check("[gait]\nq_f = 1.6\n", &["gait.q_f"]);
    check("[gait]\nh_ao = 0.05\n", &["gait.h_ao", "l_an"]);
    check("[gait]\nh_hmax = 1.2\n", &["gait.h_hmax", "reach"]);
    check("[gait]\nds = 1.3\n", &["gait.ds", "reach"]);
    check("[gait]\nsteps = 0\n", &["gait.steps", "3 to 1000"]);
    check("[contact]\ne_m = -1\n", &["contact.e_m"]);
    check("[contact]\ncr = 1.5\n", &["contact.cr", "[0, 1]"]);
    check("[contact]\nmu = 0\n", &["contact.mu"]);
    check("[sim]\ndt = 0\n", &["sim.dt"]);
    check("[sim]\nservo = \"fast\"\n", &["sim.servo", "\"implicit\""]);
    check(
        "[search]\nresolution = 0.00001\n",
        &["search.resolution", "200 grid points"],
    );
    check(
        "[search]\nx_sd = 0.1\nx_ed = 0.1\ny_sd = 0.05\n",
        &[
            "search.x_sd, search.x_ed, search.y_sd, search.y_ed",
            "missing search.y_ed",
        ],
    );
    check(
        "[search]\nx_sd = 0.1\nx_ed = 0.3\ny_sd = 0.05\ny_ed = 0.05\n",
        &["line 3", "search.x_ed = 0.3", "(0, 0.25)"],
    );
    check(
        "[search]\ny_ms = 0.01\n",
        &["line 2", "search.y_ms", "lateral_mid_knot"],
    );
    check(
        "[search]\nfamily = \"cosine\"\n",
        &["search.family", "\"paper\", \"lateral_mid_knot\""],
    );
    check(
        "[servo]\nkd = { hip_yaw = 1000.0 }\n",
        &["servo.kd.hip_yaw", "2 I / dt"],
    );
    check(
        "[terrain]\nkind = \"moon\"\n",
        &["terrain.kind", "\"flat\""],
    );
}

/// The Kd bound 2 I / dt is the explicit servo's stability limit; the implicit servo (backward
/// Euler) has none, so a Kd the explicit servo refuses is taken and applied with it.
#[test]
fn only_the_explicit_servo_bounds_kd() {
    check(
        "[servo]\nkd = { ankle_pitch = 300.0 }\n",
        &["servo.kd.ankle_pitch", "2 I / dt"],
    );
    let sc = LoadedScenario::from_str(
        "[sim]\nservo = \"implicit\"\n[servo]\nkd = { ankle_pitch = 300.0 }\n",
        "ok.toml",
    )
    .unwrap();
    let r = harness::resolve(&sc).unwrap();
    assert_eq!(r.sim.gains.kd[4], 300.0);
    assert_eq!(r.sim.gains.kd[10], 300.0);
    check(
        "[sim]\nservo = \"implicit\"\n[servo]\nkd = { ankle_pitch = 2e6 }\n",
        &["servo.kd.ankle_pitch", "1000000"],
    );
}

#[test]
fn bad_urdf_is_an_input_error() {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("bad-urdf");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(
        dir.join("robot.urdf"),
        model::DEFAULT_URDF.replace("name=\"l_knee\"", "name=\"knee_l\""),
    )
    .unwrap();
    std::fs::write(dir.join("s.toml"), "[robot]\nurdf = \"robot.urdf\"\n").unwrap();
    let sc = LoadedScenario::from_file(&dir.join("s.toml")).unwrap();
    let e = HarnessError::from(harness::resolve(&sc).unwrap_err());
    assert_eq!(e.exit_code(), 2);
    assert!(
        e.to_string().contains("robot.urdf") && e.to_string().contains("l_knee"),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_input_writes_nothing_and_keeps_existing_outputs() {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("nothing-written");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let mcap = dir.join("run.mcap");
    std::fs::write(&mcap, b"previous").unwrap();
    let sc = LoadedScenario::from_str("[gait]\ntd = 2.0\n", "bad.toml").unwrap();
    let opts = RunOptions {
        mcap: Some(mcap.clone()),
        summary: Some(dir.join("summary.json")),
        ..RunOptions::default()
    };
    let e = harness::run(&sc, &opts).unwrap_err();
    assert_eq!(e.exit_code(), 2);
    assert_eq!(std::fs::read(&mcap).unwrap(), b"previous");
    assert!(!dir.join("summary.json").exists());
    let leftovers: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(leftovers.len(), 1, "{leftovers:?}");
    std::fs::remove_dir_all(&dir).unwrap();
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 3000, ..ProptestConfig::default() })]

    /// Arbitrary bytes never panic the scenario parser or the range checks.
    #[test]
    fn scenario_parser_never_panics(bytes in proptest::collection::vec(any::<u8>(), 0..400)) {
        let text = String::from_utf8_lossy(&bytes);
        if let Ok(sc) = LoadedScenario::from_str(&text, "fuzz.toml") {
            let _ = harness::resolve(&sc);
        }
    }

    /// Scenario-shaped text with random keys and values never panics either.
    #[test]
    fn scenario_values_never_panic(
        section in prop::sample::select(vec!["gait", "contact", "sim", "search", "terrain", "servo", "output"]),
        key in "[a-z_]{1,12}",
        value in prop_oneof![any::<f64>().prop_map(|v| format!("{v:?}")), any::<i64>().prop_map(|v| v.to_string()), "\"[a-z]{0,8}\"".prop_map(|s| s)],
    ) {
        let text = format!("[{section}]\n{key} = {value}\n");
        if let Ok(sc) = LoadedScenario::from_str(&text, "fuzz.toml") {
            let _ = harness::resolve(&sc);
        }
    }

    /// Arbitrary bytes, and the shipped URDF with random bytes flipped, never panic the URDF loader.
    #[test]
    fn urdf_loader_never_panics(bytes in proptest::collection::vec(any::<u8>(), 0..300), flips in proptest::collection::vec((0usize..10_000, any::<u8>()), 1..8)) {
        let _ = model::RobotModel::from_urdf_str(&String::from_utf8_lossy(&bytes), "fuzz.urdf");
        let mut u = model::DEFAULT_URDF.as_bytes().to_vec();
        for (i, b) in flips {
            let n = u.len();
            u[i % n] = b;
        }
        let _ = model::RobotModel::from_urdf_str(&String::from_utf8_lossy(&u), "fuzz.urdf");
    }
}

#[test]
fn a_swing_through_an_obstacle_is_rejected() {
    let obstacle =
        "[[terrain.patch]]\nx_min = 0.85\nx_max = 0.95\ny_min = -0.5\ny_max = -0.02\nz0 = 0.06\n";
    let plan = |h_ao: f64| {
        let sc = LoadedScenario::from_str(
            &format!("[gait]\nh_ao = {h_ao}\n{obstacle}"),
            "obstacle.toml",
        )
        .unwrap();
        let r = harness::resolve(&sc).unwrap();
        harness::plan(&sc, &r)
    };
    let e = plan(0.16).unwrap_err();
    assert_eq!(e.exit_code(), 2);
    let msg = e.to_string();
    assert!(
        msg.contains("obstacle.toml")
            && msg.contains("gait.h_ao = 0.16")
            && msg.contains("raise h_ao"),
        "{msg}"
    );
    assert!(plan(0.23).is_ok());
}

/// Every numeric key of the built-in default scenario (`gaitlab scenario --print-default`),
/// given a string, NaN or infinity, is refused with a message that names the file and the
/// dotted key (type errors as well as range errors).
#[test]
fn every_numeric_key_named_when_given_a_string_nan_or_inf() {
    let text = harness::DEFAULT_SCENARIO_TOML;
    let mut section = String::new();
    let mut tried = 0;
    for (i, line) in text.lines().enumerate() {
        let t = line.trim();
        if t.starts_with('[') {
            section = t.trim_matches(|c| c == '[' || c == ']').to_string();
            continue;
        }
        if t.starts_with('#') || !t.contains('=') {
            continue;
        }
        let (key, rest) = t.split_once('=').unwrap();
        let value = rest.split('#').next().unwrap().trim();
        if value.parse::<f64>().is_err() {
            continue;
        }
        let dotted = if section.is_empty() {
            key.trim().to_string()
        } else {
            format!("{section}.{}", key.trim())
        };
        for bad in ["\"abc\"", "nan", "inf", "-inf"] {
            let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
            lines[i] = format!("{} = {bad}", key.trim());
            let e = err_of(&lines.join("\n"));
            assert_eq!(e.exit_code(), 2, "{e}");
            let msg = e.to_string();
            assert!(
                msg.starts_with("bad.toml") && msg.contains(&dotted),
                "{dotted} = {bad}: {msg}"
            );
            tried += 1;
        }
    }
    println!("{tried} bad values tried");
    assert!(tried >= 4 * 20, "only {tried} cases");
}

/// `--set KEY=VALUE` (`LoadedScenario::with_overrides`): applied like a line of the file, in an
/// existing or a new section, checked like the file (the key named in the message), and
/// recorded.
#[test]
fn overrides_are_applied_and_checked_like_the_file() {
    let base = LoadedScenario::builtin_default();
    let sets = [
        "gait.h_ao=0.2".to_string(),
        "sim.servo=implicit".to_string(),
        "name=override-test".to_string(),
    ];
    let sc = base.with_overrides(&sets).unwrap();
    let r = harness::resolve(&sc).unwrap();
    assert_eq!(r.gait.h_ao, 0.2);
    assert_eq!(r.sim.servo, sim::ServoMode::Implicit);
    assert_eq!(sc.name(), "override-test");
    assert_eq!(sc.overrides, sets);
    // A section the file does not have is added.
    let text = "[gait]\nsteps = 4\n";
    let small = LoadedScenario::from_str(text, "small.toml").unwrap();
    let sc = small.with_overrides(&["contact.mu=0.6".into()]).unwrap();
    assert_eq!(harness::resolve(&sc).unwrap().sim.contact.mu, 0.6);
    // Keys of an array of tables below a section are not the section's: in `obstacle.toml`
    // the `[[terrain.patch]]` after `[gait]` keeps its x_min, and a new gait key goes to
    // `[gait]`.
    let obstacle = LoadedScenario::from_file(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../scenarios/obstacle.toml"
    )))
    .unwrap();
    let before = harness::resolve(&obstacle).unwrap();
    let sc = obstacle.with_overrides(&["gait.x_min=0.3".into()]);
    assert!(sc.is_err(), "x_min is not a gait key: {sc:?}");
    let sc = obstacle.with_overrides(&["gait.ds=0.45".into()]).unwrap();
    let after = harness::resolve(&sc).unwrap();
    assert_eq!(after.gait.ds, 0.45);
    assert_eq!(after.terrain, before.terrain);
    // Bad values and keys are refused with the key named.
    for (set, needle) in [
        ("gait.h_ao=abc", "gait.h_ao"),
        ("gait.td=0.95", "gait.td"),
        ("gait.steps=nan", "gait.steps"),
        ("control.k_zz=1", "k_zz"),
        ("gait.h_ao", "KEY=VALUE"),
        ("servo.kp.knee=1.0", "inline table"),
    ] {
        let e = HarnessError::from(match base.with_overrides(&[set.to_string()]) {
            Err(e) => e,
            Ok(sc) => harness::resolve(&sc).expect_err(set),
        });
        assert_eq!(e.exit_code(), 2);
        assert!(e.to_string().contains(needle), "{set}: {e}");
    }
}

/// `gaitlab bench` runs the studies built into the binary: they are the files of
/// `scenarios/sweeps`, case for case.
#[test]
fn the_built_in_studies_are_the_shipped_files() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    for (name, _) in study::BUILTIN_STUDIES {
        let file =
            study::Sweep::from_file(&root.join(format!("scenarios/sweeps/{name}.toml"))).unwrap();
        let built_in = study::Sweep::builtin(name).unwrap();
        assert_eq!(file.name, built_in.name);
        assert_eq!(file.keys, built_in.keys);
        assert_eq!(file.cases.len(), built_in.cases.len(), "{name}");
        for (a, b) in file.cases.iter().zip(&built_in.cases) {
            assert_eq!(a.scenario_text, b.scenario_text, "{name} {}", a.id);
        }
    }
    let e = study::Sweep::builtin("fig10").unwrap_err().to_string();
    assert!(e.contains("fig7_foot_clearance"), "{e}");
}

/// A rule owned by the planner is checked where the file is read, with its key and line:
/// `q_b` = -1.52 (inside the old scenario check |q_b| < pi/2, outside the planner's 1.5) and
/// two steps from feet apart (the planner takes it; the scenario check used to refuse it).
#[test]
fn the_planners_rules_are_the_scenarios() {
    check(
        "[gait]\nq_b = -1.52\n",
        &["line 2", "gait.q_b", "-1.52", "1.5"],
    );
    check("[gait]\nq_f = 1.5\n", &["line 2", "gait.q_f", "1.5"]);
    check(
        "[gait]\nsteps = 2\n",
        &["line 2", "gait.steps", "3 to 1000"],
    );
    let sc = LoadedScenario::from_str("[gait]\nsteps = 2\nstart_stance = \"apart\"\n", "t.toml")
        .unwrap();
    let r = harness::resolve(&sc).expect("two steps from feet apart are a walk");
    assert_eq!(r.gait.steps, 2);
    assert_eq!(planner::min_steps(planner::Stance::FeetApart), 1);
}

/// Every key of the commented default scenario (`gaitlab scenario --print-default`, the keys
/// set and the ones shown commented out) is documented in `docs/scenarios.md`, or for the
/// controller and the contact in `docs/control.md` / `docs/contact.md`: a new key without
/// its documentation fails here.
#[test]
fn every_default_key_is_documented() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let docs: String = ["docs/scenarios.md", "docs/control.md", "docs/contact.md"]
        .iter()
        .map(|f| std::fs::read_to_string(root.join(f)).unwrap())
        .collect();
    let mut section = String::new();
    let mut missing = Vec::new();
    let mut seen = 0;
    for line in harness::DEFAULT_SCENARIO_TOML.lines() {
        let l = line.trim();
        if let Some(name) = l.strip_prefix('[').and_then(|r| r.strip_suffix(']')) {
            section = name.to_string();
            continue;
        }
        let l = l.trim_start_matches('#').trim_start();
        let Some((key, _)) = l.split_once('=') else {
            continue;
        };
        let key = key.trim();
        if section.is_empty()
            || key.is_empty()
            || !key
                .chars()
                .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_')
        {
            continue;
        }
        seen += 1;
        let dotted = format!("`{section}.{key}`");
        if !docs.contains(&format!("`{key}`")) && !docs.contains(&dotted) {
            missing.push(format!("{section}.{key}"));
        }
    }
    assert!(seen > 40, "only {seen} keys read from the default scenario");
    assert!(missing.is_empty(), "undocumented keys: {missing:?}");
}

#[test]
fn fixed_hip_keys_hold_the_searched_optimum() {
    // `search.x_sd` … `y_ed` skip the search: given the default plan's own optimum they give
    // the same walk, which is how a study holds the hip motion while another key changes.
    let base = LoadedScenario::builtin_default();
    let searched = harness::plan(&base, &harness::resolve(&base).unwrap()).unwrap();
    let h = searched.optimum();
    let sets = [
        format!("search.x_sd={}", h.x_sd),
        format!("search.x_ed={}", h.x_ed),
        format!("search.y_sd={}", h.y_sd),
        format!("search.y_ed={}", h.y_ed),
    ];
    let sc = base.with_overrides(&sets).unwrap();
    let r = harness::resolve(&sc).unwrap();
    assert_eq!(r.gait.search.fixed, Some(h));
    let fixed = harness::plan(&sc, &r).unwrap();
    assert_eq!(fixed.search_evaluations(), 1);
    assert!(searched.search_evaluations() > 100);
    for i in 0..=200 {
        let t = fixed.duration() * i as f64 / 200.0;
        let (a, b) = (searched.sample(t), fixed.sample(t));
        assert_eq!(a.q, b.q, "t = {t}");
        assert_eq!(a.margin, b.margin, "t = {t}");
    }
}

#[test]
fn the_held_hip_studies_hold_what_their_files_say() {
    // fig7_hip_held / fig9_hip_held run two cases with one hip motion (controlled experiments
    // for docs/actuator-sizing.md). Fig. 7's is the search's choice for H_ao = 0.23 m, and both
    // studies' plans must keep a positive margin, or the comparison is between a stable and an
    // unstable plan. When the planner changes, this says the files need new values.
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let plan_of = |text: &str| {
        let sc = LoadedScenario::from_str(text, "case.toml").unwrap();
        let r = harness::resolve(&sc).unwrap();
        (r.gait.search.fixed, harness::plan(&sc, &r).unwrap())
    };
    for name in ["fig7_hip_held", "fig9_hip_held"] {
        let sweep =
            study::Sweep::from_file(&root.join(format!("scenarios/sweeps/{name}.toml"))).unwrap();
        assert_eq!(sweep.cases.len(), 2);
        let plans: Vec<_> = sweep
            .cases
            .iter()
            .map(|c| {
                // The case text's relative paths resolve from the sweeps folder; the cases here
                // use the built-in robot, so the text alone is enough.
                plan_of(&c.scenario_text)
            })
            .collect();
        let held = plans[0].0.expect("hip held");
        for (fixed, p) in &plans {
            assert_eq!(*fixed, Some(held), "{name}: one hip for both cases");
            assert!(p.min_margin() > 0.0, "{name}: margin {}", p.min_margin());
        }
        if name == "fig7_hip_held" {
            let searched = LoadedScenario::builtin_default()
                .with_overrides(&["gait.h_ao=0.23".into()])
                .unwrap();
            let p = harness::plan(&searched, &harness::resolve(&searched).unwrap()).unwrap();
            assert_eq!(p.optimum(), held, "the 0.23 m case's searched hip");
        }
    }
}

#[test]
fn the_flat_toe_off_keeps_a_lower_hip_in_the_auto_height_study() {
    // fig9_hip_auto tests the paper's explanation of Fig. 9(a): the flat toe-off (q_b = 0)
    // cannot keep the hip as high as q_b = -0.2. The planner's highest feasible heights must
    // show it, or the study compares nothing.
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let sweep = study::Sweep::from_file(&root.join("scenarios/sweeps/fig9_hip_auto.toml")).unwrap();
    let heights: Vec<(f64, f64)> = sweep
        .cases
        .iter()
        .map(|c| {
            let sc = LoadedScenario::from_str(&c.scenario_text, "case.toml").unwrap();
            let p = harness::plan(&sc, &harness::resolve(&sc).unwrap()).unwrap();
            assert!(p.min_margin() > 0.0);
            p.hip_heights()
        })
        .collect();
    println!(
        "auto hip heights: q_b = 0 {:?}, q_b = -0.2 {:?}",
        heights[0], heights[1]
    );
    assert!(heights[0].0 + 0.005 < heights[1].0, "{heights:?}");
    assert!(heights[1].0 < 0.9 && heights[0].0 > 0.83, "{heights:?}");
}

/// A range axis through zero gives 0 exactly (its rounding to 12 significant digits once
/// scaled 0 by an infinite factor: NaN, refused as out of range; and would keep 5.55e-17).
#[test]
fn a_range_axis_through_zero_gives_zero() {
    let dir = crate::out_dir("range_zero");
    let path = dir.join("s.toml");
    std::fs::write(
        &path,
        "name = \"z\"\n[[axis]]\nkey = \"gait.q_f\"\nrange = [-0.1, 0.1, 0.05]\n",
    )
    .unwrap();
    let sweep = study::Sweep::from_file(&path).unwrap();
    let values: Vec<&str> = sweep.cases.iter().map(|c| c.values[0].1.as_str()).collect();
    assert_eq!(values, ["-0.1", "-0.05", "0.0", "0.05", "0.1"]);
    std::fs::write(
        &path,
        "name = \"z\"\n[[axis]]\nkey = \"gait.q_f\"\nrange = [-0.3, 0.3, 0.1]\n",
    )
    .unwrap();
    let sweep = study::Sweep::from_file(&path).unwrap();
    let values: Vec<&str> = sweep.cases.iter().map(|c| c.values[0].1.as_str()).collect();
    assert_eq!(values, ["-0.3", "-0.2", "-0.1", "0.0", "0.1", "0.2", "0.3"]);
}
