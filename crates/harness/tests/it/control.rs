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
    // Without the stabiliser the default walk tips over in the first steps: after 3 of its 10
    // steps, at t = 4.42 s, on the simulator with the free root integrated about its mass
    // centre (after 1 step, at 2.53 s, before that fix; issue 12, docs/control.md).
    let open = run("[control]\nstabilizer = false\n", 6.0);
    assert!(open.fell, "open loop did not fall: {open:?}");
    assert!(open.fall_time_s.unwrap() < 6.0);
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

#[test]
fn feedforward_equals_the_standing_torques_of_the_simulator() {
    // Standing still in the planned start posture, the servo's PD part dies out and the
    // torques the simulator applies are what holds the robot up: they must equal the
    // controller's quasi-static feed-forward (computed from the model, not from rapier).
    // The start excites the robot's fore-aft sway on its joint servos (the feet stay put),
    // about 2.2 Hz and 4-5 % of critical damping: ±19 N of horizontal ground force at 0.5 s,
    // ±3 N at 3 s (measured with Newton's law holding on every step), so the torques are
    // compared after 4 s.
    use harness::{ControlParams, WalkController};
    use sim::Command;
    let (r, pattern, mut simulation) = default_walk_at_rest();
    let s0 = pattern.sample(0.0);
    let params = ControlParams {
        enabled: false,
        ..ControlParams::default()
    };
    let substeps = (1e-3 / r.sim.dt).round() as usize;
    let mut ctl = WalkController::new(&r.model, params, substeps as f64 * r.sim.dt, 9.81);
    let mut ff = [0.0; 12];
    for _ in 0..4000 {
        let (q, qd) = ctl.update(&r.model, &s0, simulation.state());
        ff = *ctl.tau_ff();
        for _ in 0..substeps {
            simulation
                .step(Command::Servo {
                    q: &q,
                    qd: &qd,
                    tau_ff: Some(&ff),
                })
                .unwrap();
        }
    }
    let tau = simulation.state().tau;
    let knee = model::LegJoint::Knee.index(model::Side::Left);
    assert!(ff[knee].abs() > 50.0, "knee feed-forward {}", ff[knee]);
    for i in 0..12 {
        assert!(
            (tau[i] - ff[i]).abs() < 3.0,
            "{}: applied {:.2} N m, feed-forward {:.2} N m",
            model::JOINT_NAMES[i],
            tau[i],
            ff[i]
        );
    }
}

#[test]
fn open_loop_is_the_walking_controller_with_everything_off() {
    // `harness::run` picks `OpenLoop` for stabilizer = false with feedforward = false: over a
    // second of the planned walk it must command what the walking controller does then.
    use harness::{ControlParams, Controller, OpenLoop, WalkController};
    use sim::Command;
    let (r, pattern, mut simulation) = default_walk_at_rest();
    let params = ControlParams {
        enabled: false,
        feedforward: false,
        ..ControlParams::default()
    };
    let substeps = (1e-3 / r.sim.dt).round() as usize;
    let mut walk = WalkController::new(&r.model, params, substeps as f64 * r.sim.dt, 9.81);
    let mut open = OpenLoop;
    for k in 0..1000 {
        let reference = pattern.sample(k as f64 * 1e-3);
        let a = Controller::update(&mut walk, &r.model, &reference, simulation.state());
        let b = open.update(&r.model, &reference, simulation.state());
        assert_eq!(a, b, "tick {k}");
        for _ in 0..substeps {
            simulation
                .step(Command::Servo {
                    q: &b.q,
                    qd: &b.qd,
                    tau_ff: b.tau_ff.as_ref(),
                })
                .unwrap();
        }
    }
}

/// The built-in default scenario resolved and planned, and its simulator at the plan's start.
fn default_walk_at_rest() -> (harness::Resolved, planner::WalkingPattern, sim::Simulation) {
    let sc = LoadedScenario::builtin_default();
    let r = harness::resolve(&sc).unwrap();
    let pattern = harness::plan(&sc, &r).unwrap();
    let s0 = pattern.sample(0.0);
    let simulation = sim::Simulation::new(
        &r.model,
        &r.terrain,
        r.sim.clone(),
        s0.world_from_trunk,
        &s0.q,
    )
    .unwrap();
    (r, pattern, simulation)
}
