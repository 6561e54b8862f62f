//! Runs one benchmark scene for a fixed number of steps, for profilers that need a plain
//! process (`perf stat`, `valgrind --tool=callgrind`):
//!
//! `cargo build --release -p sim --example step_scene`, then
//! `target/release/examples/step_scene <implicit|explicit|implicit-servo|sway|tree|rapier|none> [steps]`
//! (`tree`, `rapier`: that engine alone, without contact spheres or gravity).

use model::{LegJoint, NUM_JOINTS, RobotModel, Side, Terrain};
use nalgebra::Isometry3;
use sim::{Command, ContactParams, Mechanism, SimConfig, Simulation, World};

fn crouch() -> [f64; NUM_JOINTS] {
    let mut q = [0.0; NUM_JOINTS];
    for s in Side::BOTH {
        q[LegJoint::HipPitch.index(s)] = -0.3;
        q[LegJoint::Knee.index(s)] = 0.6;
        q[LegJoint::AnklePitch.index(s)] = -0.3;
    }
    q
}

fn standing(model: &RobotModel, cfg: SimConfig) -> Simulation {
    Simulation::new(
        model,
        &Terrain::flat(),
        cfg,
        Isometry3::translation(0.0, 0.0, 0.9),
        &crouch(),
    )
    .expect("biped builds")
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let mode = args.get(1).map_or("implicit", String::as_str);
    let n: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(5000);
    let model = RobotModel::default_biped();
    let zero = [0.0; NUM_JOINTS];
    let hold = crouch();
    match mode {
        "none" => {}
        "tree" | "rapier" => {
            let engine = if mode == "tree" {
                sim::Engine::Tree
            } else {
                sim::Engine::Rapier
            };
            let mut mech = Mechanism::from_model(&model, false);
            for b in &mut mech.bodies {
                b.spheres.clear();
            }
            let mut w = World::new_with(
                engine,
                &mech,
                &Terrain::flat(),
                ContactParams::default(),
                sim::DEFAULT_DT,
                0.0,
                &Isometry3::translation(0.0, 0.0, 0.9),
                &zero,
            )
            .expect("world builds");
            for _ in 0..n {
                w.step(&zero);
            }
        }
        "sway" => {
            let mut s = standing(&model, SimConfig::default_for(&model));
            let w = 2.0 * std::f64::consts::PI;
            for i in 0..n {
                let t = i as f64 * sim::DEFAULT_DT;
                let (mut q, mut qd) = (crouch(), zero);
                for side in Side::BOTH {
                    for (j, k) in [(LegJoint::HipRoll, 1.0), (LegJoint::AnkleRoll, -1.0)] {
                        q[j.index(side)] += k * 0.03 * (w * t).sin();
                        qd[j.index(side)] += k * 0.03 * w * (w * t).cos();
                    }
                }
                let _ = s.step(Command::Servo {
                    q: &q,
                    qd: &qd,
                    tau_ff: None,
                });
            }
        }
        _ => {
            let mut cfg = SimConfig::default_for(&model);
            cfg.contact.implicit_damping = mode != "explicit";
            if mode == "implicit-servo" {
                cfg.servo = sim::ServoMode::Implicit;
            }
            let mut s = standing(&model, cfg);
            for _ in 0..n {
                let _ = s.step(Command::Servo {
                    q: &hold,
                    qd: &zero,
                    tau_ff: None,
                });
            }
        }
    }
}
