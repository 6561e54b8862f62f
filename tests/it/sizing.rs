//! Actuator sizing in a run: `[actuators]` names from the shipped catalog or the scenario's
//! own, the verdicts in `summary.json`, and the errors of a bad assignment.

use harness::{LoadedScenario, RunOptions};

use crate::{logged, out_dir, run_sweep_file};

/// A user catalog entry: a motor of 0.5 N m continuous / 2 N m peak behind a 100:1 gearbox.
const USER_CATALOG: &str = r#"
[[actuator]]
name = "user-100"
source = "https://example.invalid/test-entry"
[actuator.motor]
peak_torque_nm = 2.0
continuous_torque_nm = 0.5
no_load_speed_rad_s = 600.0
stall_torque_nm = 4.0
rotor_inertia_kg_m2 = 2.0e-5
torque_constant_nm_a = 0.1
resistance_ohm = 0.3
[actuator.gearbox]
ratio = 100.0
efficiency = 0.8
rated_output_torque_nm = 60.0
peak_output_torque_nm = 150.0
"#;

fn run_in(dir: &std::path::Path, text: &str) -> Result<harness::RunOutcome, String> {
    let path = dir.join("s.toml");
    std::fs::write(&path, text).unwrap();
    let sc = LoadedScenario::from_file(&path).map_err(|e| e.to_string())?;
    let opts = RunOptions {
        duration: Some(2.5),
        ..logged(dir)
    };
    harness::run(&sc, &opts).map_err(|e| e.to_string())
}

#[test]
fn assigned_actuators_give_a_verdict_per_joint() {
    let dir = out_dir("sizing_verdict");
    std::fs::write(dir.join("mine.toml"), USER_CATALOG).unwrap();
    let shipped = actuator::Catalog::builtin();
    let first = shipped.names()[0].to_string();
    let text = format!(
        "[actuators]\ncatalog = \"mine.toml\"\nknee = \"user-100\"\nhip_pitch = \"{first}\"\n"
    );
    // First with the actuators outside the dynamics: the gearbox carries the joint torque.
    let outside = run_in(&dir, &format!("{text}in_dynamics = false\n")).unwrap();
    let knee = &outside.summary.sizing.as_ref().unwrap().joints["l_knee"];
    let v = knee.verdict.as_ref().unwrap();
    let by_gear = knee.demand.peak_torque_window_nm.value / 150.0;
    assert!(v.peak.ratio >= by_gear - 1e-12, "{v:?}");
    // Then inside (the default): the knee carries the rotor's 0.2 kg m² and its servo damping
    // is raised to the joint's inertia with it, so the run differs.
    let out = run_in(&dir, &text).unwrap();
    let sizing = out.summary.sizing.as_ref().unwrap();
    let knee = &sizing.joints["l_knee"];
    let v = knee.verdict.as_ref().unwrap();
    assert_eq!(v.actuator, "user-100");
    let d = &knee.demand;
    assert!((v.reflected_inertia_kg_m2 - 0.2).abs() < 1e-12);
    assert!(
        out.summary.joints["l_knee"].servo_kd > outside.summary.joints["l_knee"].servo_kd,
        "{} vs {}",
        out.summary.joints["l_knee"].servo_kd,
        outside.summary.joints["l_knee"].servo_kd
    );
    assert!(
        d.rms_torque.steady_nm
            != outside.summary.sizing.as_ref().unwrap().joints["l_knee"]
                .demand
                .rms_torque
                .steady_nm
    );
    // The same windowed peak as the joint statistics' own (a separate computation).
    let js = &out.summary.joints["l_knee"];
    assert!(
        (d.peak_torque_window_nm.value - js.peak_torque_window_nm).abs() < 1e-9,
        "{} vs {}",
        d.peak_torque_window_nm.value,
        js.peak_torque_window_nm
    );
    assert_eq!(
        sizing.joints["r_hip_pitch"]
            .verdict
            .as_ref()
            .unwrap()
            .actuator,
        first
    );
    assert!(sizing.joints["l_hip_yaw"].verdict.is_none());
    // The sizing figures are in summary.json as written.
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(
        json["sizing"]["joints"]["l_knee"]["verdict"]["actuator"],
        "user-100"
    );
}

#[test]
fn a_bad_assignment_names_the_file_the_key_and_the_choices() {
    let dir = out_dir("sizing_bad");
    let e = run_in(&dir, "[actuators]\nknee = \"no-such-motor\"\n").unwrap_err();
    assert!(
        e.contains("s.toml")
            && e.contains("line 2")
            && e.contains("actuators.knee")
            && e.contains("no such actuator")
            && e.contains(actuator::Catalog::builtin().names()[0]),
        "{e}"
    );
    std::fs::write(
        dir.join("bad.toml"),
        USER_CATALOG.replace("efficiency = 0.8", "efficiency = 1.5"),
    )
    .unwrap();
    let e = run_in(&dir, "[actuators]\ncatalog = \"bad.toml\"\n").unwrap_err();
    assert!(
        e.contains("bad.toml") && e.contains("gearbox.efficiency") && e.contains("(0, 1]"),
        "{e}"
    );
    assert!(!dir.join("summary.json").exists());
}

/// A study's sizing figures recomputed from what it wrote: every simulator step's torque and
/// speed in `sizing_samples.f64`, by an implementation of the figures written here apart from
/// `crates/actuator` (trailing window, RMS by part, envelope bands, positive work).
#[test]
fn a_studys_figures_are_recomputed_from_its_written_samples() {
    let dir = out_dir("sizing_recompute");
    std::fs::write(
        dir.join("base.toml"),
        "[gait]\nsteps = 3\n[sim]\nsettle = 0.3\n[actuators]\nhip_pitch = \"hds-sha32-51\"\n",
    )
    .unwrap();
    std::fs::write(
        dir.join("s.toml"),
        "name = \"recompute\"\nbase = \"base.toml\"\n[[axis]]\nkey = \"gait.h_ao\"\nvalues = [0.16]\n",
    )
    .unwrap();
    let out = dir.join("out");
    run_sweep_file(&dir.join("s.toml"), &out);
    // sizing.md gives the hip pitch actuator's verdict over the cases.
    let md = std::fs::read_to_string(out.join("sizing.md")).unwrap();
    let row = md
        .lines()
        .skip_while(|l| !l.starts_with("## Actuator verdicts"))
        .find(|l| l.starts_with("| l_hip_pitch | hds-sha32-51 |"))
        .unwrap_or_else(|| panic!("{md}"));
    assert!(row.contains(" of 1 |") && row.contains(" at "), "{row}");
    let case = out.join("cases/c0000");
    let s: harness::Summary =
        serde_json::from_str(&std::fs::read_to_string(case.join("summary.json")).unwrap()).unwrap();
    let sizing = s.sizing.as_ref().unwrap();
    let bytes = std::fs::read(case.join(study::SIZING_SAMPLES)).unwrap();
    let cols = harness::SAMPLE_COLUMNS;
    assert_eq!(bytes.len() % (8 * cols), 0);
    let rows: Vec<Vec<f64>> = bytes
        .chunks(8 * cols)
        .map(|r| {
            r.chunks(8)
                .map(|b| f64::from_le_bytes(b.try_into().unwrap()))
                .collect()
        })
        .collect();
    let dt = sizing.sampled_every_s;
    // One row per simulator step of the run.
    assert_eq!(rows.len() as f64, (s.duration_s / dt).round());
    let n = (sizing.window_s / dt).round() as usize;
    for (j, name) in model::JOINT_NAMES.iter().enumerate() {
        let tau: Vec<f64> = rows.iter().map(|r| r[2 + j]).collect();
        let qd: Vec<f64> = rows.iter().map(|r| r[2 + 12 + j]).collect();
        let steady: Vec<bool> = rows.iter().map(|r| r[1] == 1.0).collect();
        let mean = |x: &[f64], k: usize| {
            let lo = (k + 1).saturating_sub(n);
            x[lo..=k].iter().sum::<f64>() / (k + 1 - lo) as f64
        };
        let tw: Vec<f64> = (0..tau.len()).map(|k| mean(&tau, k)).collect();
        let qw: Vec<f64> = (0..qd.len()).map(|k| mean(&qd, k)).collect();
        let peak_w = tw.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let (ss, ns) = tau
            .iter()
            .zip(&steady)
            .filter(|(_, s)| **s)
            .fold((0.0, 0usize), |(a, c), (v, _)| (a + v * v, c + 1));
        let rms = (ss / ns as f64).sqrt();
        let work: f64 = (0..tau.len())
            .filter(|&k| steady[k])
            .map(|k| (tau[k] * qd[k]).max(0.0) * dt)
            .sum();
        let p: Vec<f64> = (0..tau.len()).map(|k| tau[k] * qd[k]).collect();
        let p_steady_w = (0..p.len())
            .filter(|&k| steady[k])
            .map(|k| mean(&p, k))
            .fold(0.0f64, f64::max);
        let d = &sizing.joints[*name].demand;
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * (1.0 + a.abs().max(b.abs()));
        assert!(
            close(peak_w, d.peak_torque_window_nm.value),
            "{name}: {peak_w} vs {:?}",
            d.peak_torque_window_nm
        );
        assert!(
            close(rms, d.rms_torque.steady_nm),
            "{name}: {rms} vs {}",
            d.rms_torque.steady_nm
        );
        assert!(
            close(p_steady_w, d.power.motoring_peak_window_steady_w.value),
            "{name}: {p_steady_w} vs {:?}",
            d.power.motoring_peak_window_steady_w
        );
        assert!(
            close(work, d.power.positive_work_steady_j),
            "{name}: {work} vs {}",
            d.power.positive_work_steady_j
        );
        // Each envelope band: the largest windowed torque among the steps whose windowed
        // speed falls in it.
        for b in &d.envelope {
            let want = (0..tw.len())
                .filter(|&k| {
                    let w = qw[k].abs();
                    let last = b.speed_max_rad_s > d.peak_speed_window_rad_s.value;
                    w >= b.speed_min_rad_s && (w < b.speed_max_rad_s || last)
                })
                .map(|k| tw[k].abs())
                .fold(0.0f64, f64::max);
            assert!(close(want, b.peak_torque_nm), "{name} band {b:?}: {want}");
        }
    }
}
