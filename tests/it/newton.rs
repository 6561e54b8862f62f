//! Newton's laws on every simulator step of a logged walk, from the MCAP log alone: the
//! whole-body mass centre (`/com`) accelerates as the logged ground forces and gravity say,
//! and the angular momentum about it (from the link poses on `/tf` and the URDF's masses and
//! inertias) turns as the ground forces' moment says. Before the free root was integrated about
//! its mass centre (issue 12, `vendor/README.md`) the first was broken by a median 222 N (28 %
//! of the weight; largest 6.2 kN); the second holds either way (that bug moved the robot
//! without turning it). Now: 0.40 N and 0.085 N·m (median), printed by the test.
//!
//! Timing (docs/logging.md): a message at t carries the state at t and the forces that acted
//! over [t − dt, t]. With the simulator's semi-implicit Euler step the mass centre's second
//! difference (c_{n+1} − 2·c_n + c_{n−1})/dt² is the acceleration over [t_n, t_{n+1}], the
//! interval whose forces the message at t_{n+1} carries.

use std::path::Path;

use gaitlab_tests::{LoggedStep, read_steps};
use harness::{LoadedScenario, RunOptions};
use model::RobotModel;
use nalgebra::{Matrix3, Vector3};

/// Sorted absolute residuals and where the largest one is.
struct Residuals {
    sorted: Vec<f64>,
    worst: (f64, f64),
}

impl Residuals {
    fn new(rows: &[(f64, f64)]) -> Residuals {
        let mut sorted: Vec<f64> = rows.iter().map(|r| r.1).collect();
        sorted.sort_by(f64::total_cmp);
        let worst = rows
            .iter()
            .copied()
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .unwrap_or((0.0, 0.0));
        Residuals { sorted, worst }
    }
    fn q(&self, p: f64) -> f64 {
        let k = ((self.sorted.len() - 1) as f64 * p).round() as usize;
        self.sorted[k]
    }
    fn describe(&self, unit: &str) -> String {
        format!(
            "median {:.3} {unit}, 90th {:.3}, 99th {:.3}, largest {:.3} at t = {:.4} s",
            self.q(0.5),
            self.q(0.9),
            self.q(0.99),
            self.worst.1,
            self.worst.0
        )
    }
}

/// Angular momentum about the mass centre at step n, link velocities by backward differences
/// of the logged poses (n − 1 → n).
fn angular_momentum(model: &RobotModel, a: &LoggedStep, b: &LoggedStep) -> Vector3<f64> {
    let dt = b.t - a.t;
    let mut l = Vector3::zeros();
    for link in &model.links {
        let (pa, pb) = (a.poses[&link.name], b.poses[&link.name]);
        let ca = pa * nalgebra::Point3::from(link.com);
        let cb = pb * nalgebra::Point3::from(link.com);
        let v = (cb - ca) / dt;
        let omega = (pb.rotation * pa.rotation.inverse()).scaled_axis() / dt;
        let rb: Matrix3<f64> = pb.rotation.to_rotation_matrix().into_inner();
        let iw = rb * link.inertia * rb.transpose();
        l += link.mass * (cb.coords - b.com).cross(&v) + iw * omega;
    }
    l
}

/// Checks both laws on a log; returns (force residuals N, moment residuals N·m).
fn newton(model: &RobotModel, path: &Path, gravity: f64) -> (Residuals, Residuals) {
    let bytes = std::fs::read(path).unwrap();
    let steps = read_steps(&bytes, harness::log::DEFAULT_EPOCH_OFFSET_NS);
    assert!(steps.len() > 1000, "{} logged steps", steps.len());
    let m: f64 = model.links.iter().map(|l| l.mass).sum();
    let g = Vector3::new(0.0, 0.0, -gravity);
    let dt = steps[1].t - steps[0].t;
    let mut force = Vec::new();
    let mut moment = Vec::new();
    for n in 1..steps.len() - 1 {
        let (s0, s1, s2) = (&steps[n - 1], &steps[n], &steps[n + 1]);
        assert!(
            ((s2.t - s1.t) - dt).abs() < 1e-9 && ((s1.t - s0.t) - dt).abs() < 1e-9,
            "the log is not evenly stepped at t = {}",
            s1.t
        );
        // The first step's forces come from the initial placement; start after it.
        if n < 2 {
            continue;
        }
        let acc = (s2.com - 2.0 * s1.com + s0.com) / (dt * dt);
        let f: Vector3<f64> = s2.force.iter().sum();
        force.push((s2.t, (m * acc - f - m * g).norm()));
        // Moment of the ground forces about the mass centre at t_n; each foot's moment in the
        // log is about its frame origin at t_{n+1}.
        let mut tau = Vector3::zeros();
        for k in 0..2 {
            let o = s2.poses[["l_foot", "r_foot"][k]].translation.vector;
            tau += s2.moment[k] + (o - s1.com).cross(&s2.force[k]);
        }
        let l1 = angular_momentum(model, s0, s1);
        let l2 = angular_momentum(model, s1, s2);
        let r = ((l2 - l1) / dt - tau).norm();
        assert!(r.is_finite(), "moment residual {r} at t = {}", s2.t);
        moment.push((s2.t, r));
    }
    (Residuals::new(&force), Residuals::new(&moment))
}

#[test]
fn every_step_of_the_default_walk_obeys_newton() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("newton");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let sc = LoadedScenario::builtin_default();
    let r = harness::resolve(&sc).unwrap();
    let path = dir.join("every_step.mcap");
    let opts = RunOptions {
        mcap: Some(path.clone()),
        log_every_step: true,
        ..RunOptions::default()
    };
    let out = harness::run(&sc, &opts).unwrap();
    assert!(!out.summary.fell, "{:?}", out.summary.fall_reason);
    let (force, moment) = newton(&r.model, &path, r.sim.gravity);
    let weight = r.model.links.iter().map(|l| l.mass).sum::<f64>() * r.sim.gravity;
    println!("Newton, force: {}", force.describe("N"));
    println!(
        "Newton, moment about the mass centre: {}",
        moment.describe("N m")
    );
    assert!(
        force.q(0.5) <= 0.01 * weight,
        "M a_com - sum f - M g: {} (weight {weight:.1} N)",
        force.describe("N")
    );
    // The moment arm scale: 1 % of the weight at 1 m.
    assert!(
        moment.q(0.5) <= 0.01 * weight,
        "dL/dt - moment of the ground forces: {}",
        moment.describe("N m")
    );
}
