//! Cost of one simulation step of the Table I biped: standing, and a walking-like sway
//! (sinusoidal servo targets), plus the pieces (rapier alone, explicit contact damping).
//!
//! Run with `cargo bench -p sim --bench step`.

use criterion::{Criterion, criterion_group, criterion_main};
use model::{LegJoint, NUM_JOINTS, RobotModel, Side, Terrain};
use nalgebra::Isometry3;
use sim::{Command, Mechanism, SimConfig, Simulation, World};

fn crouch() -> [f64; NUM_JOINTS] {
    let mut q = [0.0; NUM_JOINTS];
    for s in Side::BOTH {
        q[LegJoint::HipPitch.index(s)] = -0.3;
        q[LegJoint::Knee.index(s)] = 0.6;
        q[LegJoint::AnklePitch.index(s)] = -0.3;
    }
    q
}

fn sim(cfg: SimConfig) -> Simulation {
    let model = RobotModel::default_biped();
    Simulation::new(
        &model,
        &Terrain::flat(),
        cfg,
        Isometry3::translation(0.0, 0.0, 0.9),
        &crouch(),
    )
    .expect("biped builds")
}

/// Sway targets at time t: hip/ankle roll in opposition (1 Hz) and a knee bob (2 Hz).
fn sway(t: f64, q: &mut [f64; NUM_JOINTS], qd: &mut [f64; NUM_JOINTS]) {
    *q = crouch();
    *qd = [0.0; NUM_JOINTS];
    let w = 2.0 * std::f64::consts::PI;
    let a = 0.03;
    for s in Side::BOTH {
        q[LegJoint::HipRoll.index(s)] += a * (w * t).sin();
        qd[LegJoint::HipRoll.index(s)] += a * w * (w * t).cos();
        q[LegJoint::AnkleRoll.index(s)] -= a * (w * t).sin();
        qd[LegJoint::AnkleRoll.index(s)] -= a * w * (w * t).cos();
        for (j, k) in [
            (LegJoint::HipPitch, -1.0),
            (LegJoint::Knee, 2.0),
            (LegJoint::AnklePitch, -1.0),
        ] {
            q[j.index(s)] += k * a * (2.0 * w * t).sin();
            qd[j.index(s)] += k * a * 2.0 * w * (2.0 * w * t).cos();
        }
    }
}

fn bench(c: &mut Criterion) {
    let model = RobotModel::default_biped();
    let hold = crouch();
    let zero = [0.0; NUM_JOINTS];

    let mut s = sim(SimConfig::default_for(&model));
    c.bench_function("stand/step", |b| {
        b.iter(|| {
            let _ = s.step(Command::Servo {
                q: &hold,
                qd: &zero,
                tau_ff: None,
            });
        })
    });

    let mut cfg = SimConfig::default_for(&model);
    cfg.contact.implicit_damping = false;
    let mut s = sim(cfg);
    c.bench_function("stand/step_explicit_damping", |b| {
        b.iter(|| {
            let _ = s.step(Command::Servo {
                q: &hold,
                qd: &zero,
                tau_ff: None,
            });
        })
    });

    let mut s = sim(SimConfig::default_for(&model));
    let (mut q, mut qd) = ([0.0; NUM_JOINTS], [0.0; NUM_JOINTS]);
    c.bench_function("sway/step", |b| {
        b.iter(|| {
            sway(s.state().t, &mut q, &mut qd);
            if s.step(Command::Servo {
                q: &q,
                qd: &qd,
                tau_ff: None,
            })
            .is_err()
            {
                s = sim(SimConfig::default_for(&model));
            }
        })
    });

    // Each engine alone: the same 13 bodies and 12 joints, no contact spheres, no gravity (so
    // nothing falls), zero torques.
    let mut mech = Mechanism::from_model(&model, false);
    for b in &mut mech.bodies {
        b.spheres.clear();
    }
    for (name, engine) in [
        ("tree_only/world_step", sim::Engine::Tree),
        ("rapier_only/world_step", sim::Engine::Rapier),
    ] {
        let mut w = World::new_with(
            engine,
            &mech,
            &Terrain::flat(),
            sim::ContactParams::default(),
            sim::DEFAULT_DT,
            0.0,
            &Isometry3::translation(0.0, 0.0, 0.9),
            &crouch(),
        )
        .expect("world builds");
        c.bench_function(name, |b| b.iter(|| w.step(&zero)));
    }
}

#[allow(
    missing_docs,
    reason = "criterion_group! generates an undocumented pub fn"
)]
mod group {
    use super::*;
    criterion_group!(benches, bench);
}
use group::benches;
criterion_main!(benches);
