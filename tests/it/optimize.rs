//! `gaitlab optimize` on a small problem: the search keeps its constraints, a rerun in the same
//! folder computes nothing and writes the same files, a bad problem names the field.

use std::path::Path;

use crate::out_dir;

fn problem(dir: &Path, evaluations: usize) -> study::Problem {
    let text = format!(
        r#"
name = "small"
set = ["gait.steps=3", "sim.settle=0.2"]
[[variable]]
key = "gait.h_ao"
min = 0.12
max = 0.22
[[variable]]
key = "gait.q_f"
min = 0.0
max = 0.4
[objective]
figure = "peak_torque_window"
joint = "knee"
[constraints]
min_margin_planned = 0.02
[search]
evaluations = {evaluations}
population = 4
seed = 7
sigma = 0.2
[confirm]
set = ["gait.steps=4"]
engines = ["tree", "rapier"]
"#
    );
    let path = dir.join("p.toml");
    std::fs::write(&path, text).unwrap();
    study::Problem::from_file(&path).unwrap()
}

#[test]
fn the_search_keeps_its_constraints_and_resumes_identically() {
    let dir = out_dir("optimize_small");
    let p = problem(&dir, 12);
    let a = study::optimize(&p, &dir.join("out"), &Default::default()).unwrap();
    assert!(a.evaluations.len() >= 12, "{}", a.evaluations.len());
    // Every evaluation and the four confirmations (two engines, reference and optimum).
    assert_eq!(a.simulated, a.evaluations.len() + 4);
    let best = a.best.as_ref().expect("a feasible pattern");
    assert!(best.feasible && best.outcome == "walked");
    assert!(best.margin_planned.unwrap() >= 0.02);
    assert!(best.score <= a.reference.score || !a.reference.feasible);
    for (x, v) in best.x.iter().zip(&p.file.variable) {
        assert!(
            (v.min..=v.max).contains(x),
            "{x} outside [{}, {}]",
            v.min,
            v.max
        );
    }
    // The confirmations: the reference and the optimum walked again per engine, each the same
    // figure as a plain run of that scenario.
    assert_eq!(a.confirmations.len(), 2);
    for (c, engine) in a.confirmations.iter().zip(["tree", "rapier"]) {
        assert_eq!(c.engine, engine);
        for (e, x) in [(&c.reference, &a.reference.x), (&c.best, &best.x)] {
            let mut sets: Vec<String> = vec![
                "gait.steps=3".into(),
                "sim.settle=0.2".into(),
                "gait.steps=4".into(),
                format!("sim.engine={engine:?}"),
            ];
            for (v, val) in p.file.variable.iter().zip(x) {
                sets.push(format!("{}={val:?}", v.key));
            }
            let sc = harness::LoadedScenario::builtin_default()
                .with_overrides(&sets)
                .unwrap();
            let o = harness::run(&sc, &harness::RunOptions::default()).unwrap();
            let knee = ["l_knee", "r_knee"]
                .map(|j| {
                    o.summary.sizing.as_ref().unwrap().joints[j]
                        .demand
                        .peak_torque_window_nm
                        .value
                })
                .into_iter()
                .fold(f64::NAN, f64::max);
            assert_eq!(e.objective, Some(knee), "{engine}");
            assert_eq!(o.summary.sim_engine, engine);
        }
    }
    let report = std::fs::read_to_string(dir.join("out/report.md")).unwrap();
    assert!(
        report.contains("| engine | reference: objective |"),
        "{report}"
    );
    let before = std::fs::read(dir.join("out/evaluations.csv")).unwrap();
    let b = study::optimize(&p, &dir.join("out"), &Default::default()).unwrap();
    assert_eq!(b.simulated, 0, "a rerun reads every evaluation back");
    assert_eq!(
        std::fs::read(dir.join("out/evaluations.csv")).unwrap(),
        before
    );
    assert_eq!(b.best.unwrap().x, best.x);
    let front = std::fs::read_to_string(dir.join("out/pareto.csv")).unwrap();
    assert!(front.starts_with("knee_peak_window_nm,margin_planned_m,gait.h_ao,gait.q_f\n"));
}

#[test]
fn a_bad_problem_names_the_field() {
    let dir = out_dir("optimize_bad");
    let path = dir.join("p.toml");
    let write = |t: &str| std::fs::write(&path, t).unwrap();
    let base = "name = \"b\"\n[objective]\nfigure = \"peak_torque_window\"\njoint = \"knee\"\n[search]\nevaluations = 10\n";
    write(&format!(
        "{base}[[variable]]\nkey = \"gait.h_ao\"\nmin = 0.3\nmax = 0.2\n"
    ));
    let e = study::Problem::from_file(&path).unwrap_err().to_string();
    assert!(
        e.contains("variable[0] (gait.h_ao)") && e.contains("min < max"),
        "{e}"
    );
    write(&format!(
        "{base}[[variable]]\nkey = \"gait.h_ao\"\nmin = 0.05\nmax = 0.2\n"
    ));
    let e = study::Problem::from_file(&path).unwrap_err().to_string();
    assert!(
        e.contains("the bound 0.05") && e.contains("gait.h_ao = 0.05"),
        "{e}"
    );
    write(&format!(
        "{base}[[variable]]\nkey = \"gait.no_such_key\"\nmin = 0.1\nmax = 0.2\n"
    ));
    assert!(study::Problem::from_file(&path).is_err());
    write(
        "name = \"b\"\n[objective]\nfigure = \"peak_torque_window\"\n[search]\nevaluations = 10\n[[variable]]\nkey = \"gait.h_ao\"\nmin = 0.12\nmax = 0.2\n",
    );
    let e = study::Problem::from_file(&path).unwrap_err().to_string();
    assert!(e.contains("objective.joint"), "{e}");
    write(
        "name = \"b\"\n[objective]\nfigure = \"peak_torque_window\"\njoint = \"knee\"\n[search]\nevaluations = 10\n[[variable]]\nkey = \"gait.h_ao\"\nmin = 0.12\nmax = 0.2\n[confirm]\nengines = [\"mujoco\"]\n",
    );
    let e = study::Problem::from_file(&path).unwrap_err().to_string();
    assert!(
        e.contains("[confirm] on engine \"mujoco\"") && e.contains("sim.engine"),
        "{e}"
    );
}
