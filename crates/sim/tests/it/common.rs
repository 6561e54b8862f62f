//! Shared helpers for the robot tests.

use model::{LegJoint, NUM_JOINTS, RobotModel, Side, Terrain};
use nalgebra::Isometry3;
use sim::{Command, SimConfig, SimError, Simulation};

/// Crouched standing posture: hip pitch −0.3, knee 0.6, ankle pitch −0.3 rad (feet flat).
pub(crate) fn crouch() -> [f64; NUM_JOINTS] {
    let mut q = [0.0; NUM_JOINTS];
    for s in Side::BOTH {
        q[LegJoint::HipPitch.index(s)] = -0.3;
        q[LegJoint::Knee.index(s)] = 0.6;
        q[LegJoint::AnklePitch.index(s)] = -0.3;
    }
    q
}

/// The default biped standing in the crouch on flat ground.
pub(crate) fn standing(cfg: SimConfig) -> Simulation {
    let model = RobotModel::default_biped();
    Simulation::new(
        &model,
        &Terrain::flat(),
        cfg,
        Isometry3::translation(0.0, 0.0, 0.9),
        &crouch(),
    )
    .unwrap()
}

/// Holds the crouch with the servo for `steps` steps.
pub(crate) fn hold(sim: &mut Simulation, steps: usize) -> Result<(), SimError> {
    let q = crouch();
    let qd = [0.0; NUM_JOINTS];
    for _ in 0..steps {
        sim.step(Command::Servo {
            q: &q,
            qd: &qd,
            tau_ff: None,
        })?;
    }
    Ok(())
}

/// Stand `seconds`; returns (RMS foot angular velocity over the last 0.5 s, trunk horizontal
/// drift over the whole run, trunk height change over the run).
pub(crate) fn stand_stats(cfg: SimConfig, seconds: f64) -> (f64, f64, f64) {
    let model = RobotModel::default_biped();
    let dt = cfg.dt;
    let mut sim = standing(cfg);
    let p0 = sim.state().world_from_trunk.translation.vector;
    let n = (seconds / dt).round() as usize;
    let tail = (0.5 / dt).round() as usize;
    let q = crouch();
    let qd = [0.0; NUM_JOINTS];
    let mut sum = 0.0;
    let mut count = 0usize;
    for i in 0..n {
        let st = match sim.step(Command::Servo {
            q: &q,
            qd: &qd,
            tau_ff: None,
        }) {
            Ok(s) => s,
            Err(_) => return (f64::INFINITY, f64::INFINITY, f64::INFINITY),
        };
        if i >= n - tail {
            for &f in &model.feet {
                sum += st.link_angular_velocity[f].norm_squared();
                count += 1;
            }
        }
    }
    let p1 = sim.state().world_from_trunk.translation.vector;
    (
        (sum / count as f64).sqrt(),
        (p1 - p0).xy().norm(),
        p1.z - p0.z,
    )
}
