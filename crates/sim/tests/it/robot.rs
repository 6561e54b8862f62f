//! The Table I biped in the simulator: placement, standing ZMP, chatter, eq. (13)
//! cross-check, determinism, saturation, falls.

use model::{LegJoint, NUM_JOINTS, RobotModel, Side};
use nalgebra::Vector3;
use sim::{Command, ContactParams, ServoGains, SimConfig, SimError, SimState, joint_inertia};

use crate::common::{crouch, hold, stand_stats, standing};

fn mean_penetration(s: &SimState) -> f64 {
    let c: Vec<f64> = s.contacts.iter().map(|c| c.penetration).collect();
    c.iter().sum::<f64>() / c.len() as f64
}

#[test]
fn standing_robot_is_placed_at_static_penetration_and_zmp_is_under_the_com() {
    let model = RobotModel::default_biped();
    let mut cfg = SimConfig::default_for(&model);
    cfg.contact.sole = sim::Sole::Spheres;
    let mut sim = standing(cfg);
    let s0 = sim.state().clone();
    // Placed, not dropped, in static equilibrium on the sole springs: the elastic forces of
    // the 8 spheres carry the weight and their centre of pressure is under the mass centre
    // (an equal share per sphere, 2.0991 mm each, would put it under the middle of the soles,
    // 18 mm from the mass centre of this crouch).
    let p = ContactParams::default();
    let weight = model.total_mass() * 9.81;
    let mut fz = 0.0;
    let mut moment = nalgebra::Vector2::zeros();
    for c in &s0.contacts {
        assert!(c.penetration > 0.0, "a sphere does not touch: {c:?}");
        let f = p
            .normal_force(sim::Shape::Sphere(0.02), c.penetration, 0.0)
            .elastic;
        fz += f;
        moment += f * c.position.xy();
    }
    let cop = moment / fz;
    let com0 = model.center_of_mass(&s0.world_from_link);
    println!(
        "placement: penetrations {:.4}-{:.4} mm, elastic forces {fz:.3} N for a weight of {weight:.3} N, CoP - CoM {:.2e} m",
        s0.contacts
            .iter()
            .map(|c| c.penetration)
            .fold(f64::INFINITY, f64::min)
            * 1e3,
        s0.contacts
            .iter()
            .map(|c| c.penetration)
            .fold(0.0, f64::max)
            * 1e3,
        (cop - com0.xy()).norm()
    );
    assert!((fz - weight).abs() < 1e-6 * weight, "{fz} N vs {weight} N");
    assert!((cop - com0.xy()).norm() < 1e-6, "CoP {cop} vs CoM {com0}");
    let feet0: Vec<Vector3<f64>> = model
        .feet
        .iter()
        .map(|&f| s0.world_from_link[f].translation.vector)
        .collect();
    // 6 s: the servo's gravity sag (PD without feed-forward, about 3 mm) excites the robot's
    // lightly damped fore-aft sway on the default gains (about 2 Hz, 4-5 % of critical), and
    // the ZMP is compared with the static answer (4.7 mm off after 2 s, 1.6 mm after 6 s).
    hold(&mut sim, 6000).unwrap();
    let (solves, iters) = sim.world().implicit_stats();
    println!(
        "semi-implicit damping: {solves} solves, {:.2} Newton steps per solve",
        (iters - solves) as f64 / solves as f64
    );
    let s = sim.state();
    // Contact settling: mean penetration and foot heights move by far less than 1 mm.
    let settle = mean_penetration(s) - mean_penetration(&s0);
    let mut foot_move: f64 = 0.0;
    for (k, &f) in model.feet.iter().enumerate() {
        foot_move = foot_move.max((s.world_from_link[f].translation.vector - feet0[k]).norm());
    }
    println!(
        "settling: penetration {:+.4} mm, foot displacement {:.4} mm, trunk z {:+.3} mm (servo sag)",
        settle * 1e3,
        foot_move * 1e3,
        (s.world_from_trunk.translation.z - s0.world_from_trunk.translation.z) * 1e3
    );
    assert!(settle.abs() < 1e-3 && foot_move < 1e-3);
    // Static: the measured ZMP is the ground projection of the CoM.
    let zmp = s.zmp.expect("standing robot has a ZMP");
    let err = (zmp.xy() - s.com.xy()).norm();
    println!("standing ZMP - CoM projection: {:.4} mm", err * 1e3);
    assert!(err < 5e-3, "ZMP {zmp} vs CoM {}", s.com);
    assert!(s.margin.unwrap() > 0.05, "margin {:?}", s.margin);
    assert!(s.support_polygon.len() >= 4);
    // Foot wrenches carry the weight, and their torques (about the ankle centres, world axes)
    // put each foot's centre of pressure on the plane z = z_bar where the ZMP says: the
    // force-weighted mean of the two feet's CoPs is the ZMP (exact, tangential parts included).
    let fz = s.foot_wrench_world[0].0.z + s.foot_wrench_world[1].0.z;
    assert!((fz - model.total_mass() * 9.81).abs() < 1.0, "fz {fz}");
    let mut cop = nalgebra::Vector2::zeros();
    for (k, &f) in model.feet.iter().enumerate() {
        let (force, torque) = s.foot_wrench_world[k];
        // The wrench's reference point: the foot frame origin in the same state.
        let o = s.world_from_link[f].translation.vector;
        let h = o.z - zmp.z;
        let x = o.x - (torque.y + h * force.x) / force.z;
        let y = o.y + (torque.x - h * force.y) / force.z;
        cop += nalgebra::Vector2::new(x, y) * force.z / fz;
    }
    println!("foot-wrench CoP - ZMP: {:.2e} m", (cop - zmp.xy()).norm());
    assert!(
        (cop - zmp.xy()).norm() < 1e-4,
        "CoP from foot wrenches {cop} vs ZMP {zmp}"
    );
}

#[test]
fn feet_do_not_chatter_at_the_default_step() {
    let model = RobotModel::default_biped();
    let cfg = SimConfig::default_for(&model);
    assert_eq!(cfg.dt, sim::DEFAULT_DT);
    let (w, _, _) = stand_stats(cfg.clone(), 2.0);
    println!(
        "default dt {} s: RMS foot angular velocity {w:.3e} rad/s",
        cfg.dt
    );
    assert!(w < 1e-2, "feet chatter: {w} rad/s");
    // The same step with the damping terms explicit chatters: the semi-implicit treatment is
    // what allows this step.
    let mut explicit = cfg;
    explicit.contact.implicit_damping = false;
    let (we, _, _) = stand_stats(explicit, 2.0);
    println!("explicit damping at the same step: {we:.3e} rad/s");
    assert!(we > 0.1, "explicit damping unexpectedly quiet: {we}");
}

/// Joint targets of a lateral sway (hip roll and ankle roll in opposition, feet stay flat)
/// combined with a slow bob (hip, knee, ankle pitch).
fn sway(t: f64) -> ([f64; NUM_JOINTS], [f64; NUM_JOINTS]) {
    let mut q = crouch();
    let mut qd = [0.0; NUM_JOINTS];
    let w = 2.0 * std::f64::consts::PI * 1.0;
    let (a, b) = (0.03, 0.03);
    let (s, c) = ((w * t).sin(), (w * t).cos());
    let (s2, c2) = ((2.0 * w * t).sin(), (2.0 * w * t).cos());
    for side in Side::BOTH {
        q[LegJoint::HipRoll.index(side)] += a * s;
        qd[LegJoint::HipRoll.index(side)] += a * w * c;
        q[LegJoint::AnkleRoll.index(side)] -= a * s;
        qd[LegJoint::AnkleRoll.index(side)] -= a * w * c;
        for (j, k) in [
            (LegJoint::HipPitch, -1.0),
            (LegJoint::Knee, 2.0),
            (LegJoint::AnklePitch, -1.0),
        ] {
            q[j.index(side)] += k * b * s2;
            qd[j.index(side)] += k * b * 2.0 * w * c2;
        }
    }
    (q, qd)
}

/// Runs the sway for `steps` steps, calling `f` with each state.
fn run_sway(cfg: SimConfig, steps: usize, mut f: impl FnMut(&SimState)) {
    let mut sim = standing(cfg);
    let dt = sim.config().dt;
    for i in 0..steps {
        let (q, qd) = sway(i as f64 * dt);
        let s = sim
            .step(Command::Servo {
                q: &q,
                qd: &qd,
                tau_ff: None,
            })
            .unwrap();
        f(s);
    }
}

#[test]
fn measured_zmp_agrees_with_eq13_from_link_accelerations() {
    let model = RobotModel::default_biped();
    let cfg = SimConfig::default_for(&model);
    let dt = cfg.dt;
    let g = cfg.gravity;
    let mut prev: Option<SimState> = None;
    let mut worst: f64 = 0.0;
    let mut sum = 0.0;
    let mut n = 0usize;
    let mut sway_y: f64 = 0.0;
    run_sway(cfg, 2000, |s| {
        if let Some(p) = &prev
            && s.t > 0.2
        {
            // Eq. (13)/(14) with ERRATA 4, on the plane z = z_bar of the measured ZMP. The
            // contact forces of state n act over [t_{n-1}, t_n] at the poses of t_{n-1}: use
            // those positions and the accelerations (v_n - v_{n-1}) / dt.
            let zmp = s.zmp.unwrap();
            let zb = zmp.z;
            let (mut num_x, mut num_y, mut den) = (0.0, 0.0, 0.0);
            for (li, link) in model.links.iter().enumerate() {
                let m = link.mass;
                let c = model.link_com_world(li, &p.world_from_link) - Vector3::new(0.0, 0.0, zb);
                let a = (s.link_linear_velocity[li] - p.link_linear_velocity[li]) / dt;
                let r = p.world_from_link[li].rotation.to_rotation_matrix();
                let rn = s.world_from_link[li].rotation.to_rotation_matrix();
                let i0 = r.matrix() * link.inertia * r.matrix().transpose();
                let i1 = rn.matrix() * link.inertia * rn.matrix().transpose();
                let ldot =
                    (i1 * s.link_angular_velocity[li] - i0 * p.link_angular_velocity[li]) / dt;
                den += m * (a.z + g);
                num_x += m * (a.z + g) * c.x - m * a.x * c.z - ldot.y;
                num_y += m * (a.z + g) * c.y - m * a.y * c.z + ldot.x;
            }
            let eq13 = Vector3::new(num_x / den, num_y / den, zb);
            let e = (eq13.xy() - zmp.xy()).norm();
            worst = worst.max(e);
            sum += e;
            n += 1;
            sway_y = sway_y.max((zmp.y - s.com.y).abs());
        }
        prev = Some(s.clone());
    });
    println!(
        "ZMP (contact forces) vs eq. 13 (link accelerations): mean {:.4} mm, max {:.4} mm over {n} steps; dynamic ZMP-CoM offset up to {:.1} mm",
        sum / n as f64 * 1e3,
        worst * 1e3,
        sway_y * 1e3
    );
    assert!(
        sway_y > 5e-3,
        "the motion is not dynamic enough to test anything"
    );
    // Measured: mean 0.6 mm, max 3.6 mm; the largest gaps follow a sphere lifting or landing
    // (rapier's semi-implicit Coriolis terms and the body velocities taken at the new pose).
    assert!(
        sum / (n as f64) < 1e-3,
        "mean disagreement {} m",
        sum / n as f64
    );
    assert!(worst < 5e-3, "max disagreement {worst} m");
}

fn state_hash(s: &SimState, h: &mut u64) {
    let mut mix = |v: f64| {
        *h ^= v.to_bits();
        *h = h.wrapping_mul(0x100000001b3);
    };
    s.q.iter().chain(&s.qd).chain(&s.tau).for_each(|v| mix(*v));
    for p in &s.world_from_link {
        p.translation.vector.iter().for_each(|v| mix(*v));
        p.rotation.coords.iter().for_each(|v| mix(*v));
    }
    for c in &s.contacts {
        c.force.iter().for_each(|v| mix(*v));
    }
}

#[test]
fn identical_runs_are_bit_identical() {
    let model = RobotModel::default_biped();
    let run = || {
        let mut hashes = Vec::new();
        let mut h = 0xcbf29ce484222325u64;
        run_sway(SimConfig::default_for(&model), 1000, |s| {
            state_hash(s, &mut h);
            hashes.push(h);
        });
        hashes
    };
    let a = run();
    let b = run();
    assert_eq!(a.len(), 1000);
    assert!(
        a == b,
        "runs differ at step {:?}",
        a.iter().zip(&b).position(|(x, y)| x != y)
    );
    println!("final state hash {:016x}", a[999]);
}

#[test]
fn saturation_clips_the_torque_and_is_counted() {
    let model = RobotModel::default_biped();
    let mut cfg = SimConfig::default_for(&model);
    cfg.fixed_base = true;
    cfg.gravity = 0.0;
    let mut sim = sim::Simulation::new(
        &model,
        &model::Terrain::flat(),
        cfg,
        nalgebra::Isometry3::translation(0.0, 0.0, 2.0),
        &crouch(),
    )
    .unwrap();
    let knee = LegJoint::Knee.index(Side::Left);
    let effort = model.actuated_joint(knee).effort;
    // From rest, a servo asked for a 2 rad step wants Kp * 2 = 1600 N m > 400 N m.
    let mut q = crouch();
    q[knee] += 2.0;
    sim.step(Command::Servo {
        q: &q,
        qd: &[0.0; NUM_JOINTS],
        tau_ff: None,
    })
    .unwrap();
    assert_eq!(sim.state().tau[knee], effort);
    assert_eq!(sim.state().saturation_count[knee], 1);
    // Raw torque commands are clipped the same way.
    let mut tau = [0.0; NUM_JOINTS];
    tau[knee] = -1000.0;
    for _ in 0..10 {
        sim.step(Command::Torque(&tau)).unwrap();
    }
    let s = sim.state();
    assert_eq!(s.tau[knee], -effort);
    assert!(s.saturated[knee]);
    assert_eq!(s.saturation_count[knee], 11);
    assert_eq!(s.saturation_count.iter().sum::<u64>(), 11);
    assert!((s.power[knee] - s.tau[knee] * s.qd[knee]).abs() < 1e-9);
}

#[test]
fn a_limp_robot_falls_and_the_run_stops_with_time_and_reason() {
    let model = RobotModel::default_biped();
    let mut sim = standing(SimConfig::default_for(&model));
    let zero = [0.0; NUM_JOINTS];
    let mut err = None;
    for _ in 0..3000 {
        if let Err(e) = sim.step(Command::Torque(&zero)) {
            err = Some(e);
            break;
        }
    }
    let Some(SimError::Fell { t, reason }) = err else {
        panic!("expected a fall, got {err:?}");
    };
    println!("limp robot: fell at t = {t:.3} s: {reason}");
    assert!(t > 0.05 && t < 3.0);
    assert_eq!(sim.state().t, t);
    assert!(matches!(
        sim.step(Command::Torque(&zero)),
        Err(SimError::Fell { .. })
    ));
}

#[test]
fn default_gains_respect_the_explicit_damping_bound() {
    let model = RobotModel::default_biped();
    for dt in [1e-3, 5e-3] {
        let g = ServoGains::default_for(&model, dt);
        for i in 0..NUM_JOINTS {
            let inertia = joint_inertia(&model, i);
            println!(
                "dt {dt}: {} I = {inertia:.4} kg m^2, kp {:.1}, kd {:.2}",
                model::JOINT_NAMES[i],
                g.kp[i],
                g.kd[i]
            );
            assert!(
                g.kd[i] < 2.0 * inertia / dt,
                "joint {i}: kd {} I {inertia}",
                g.kd[i]
            );
            assert!(g.kp[i] * dt * dt / inertia < 1.0);
        }
    }
    // At 5 ms the light ankle-roll joints get less damping than nominal.
    let a = LegJoint::AnkleRoll.index(Side::Left);
    assert!(
        ServoGains::default_for(&model, 5e-3).kd[a] < ServoGains::default_for(&model, 1e-3).kd[a]
    );
}

#[test]
fn default_step_is_the_largest_candidate_without_chatter() {
    // The stability study behind DEFAULT_DT: stand 2 s at each candidate step (gains from
    // ServoGains::default_for at that step) and measure the RMS foot angular velocity over
    // the last 0.5 s, with the damping semi-implicit (default) and explicit.
    let model = RobotModel::default_biped();
    let mut largest_quiet = 0.0;
    for dt in [2e-3, 1.5e-3, 1e-3, 5e-4, 2.5e-4] {
        let mut row = Vec::new();
        for implicit in [true, false] {
            let mut cfg = SimConfig::default_for(&model);
            cfg.dt = dt;
            cfg.gains = ServoGains::default_for(&model, dt);
            cfg.contact.implicit_damping = implicit;
            let (w, _, _) = stand_stats(cfg, 2.0);
            if implicit && w < 1e-2 && dt > largest_quiet {
                largest_quiet = dt;
            }
            row.push(w);
        }
        println!(
            "dt {:.2} ms: RMS foot angular velocity semi-implicit {:.2e} rad/s, explicit {:.2e} rad/s",
            dt * 1e3,
            row[0],
            row[1]
        );
    }
    assert_eq!(largest_quiet, sim::DEFAULT_DT);
}

#[test]
fn zmp_is_under_the_com_when_standing_on_a_slope() {
    // Static on a 0.1 rad slope: the measured ZMP (full 3-D contact forces, horizontal
    // reference plane) is the vertical projection of the CoM, although every contact force
    // has a large tangential part.
    let model = RobotModel::default_biped();
    let slope: f64 = 0.1;
    let terrain = model::Terrain {
        patches: vec![model::Patch {
            x_min: -5.0,
            x_max: 5.0,
            y_min: -5.0,
            y_max: 5.0,
            z0: 0.0,
            x_ref: 0.0,
            slope,
        }],
    };
    // Trunk upright, feet pitched toe-up by the slope through the ankles (URDF sign: a
    // negative ankle pitch raises the toe).
    let mut q = crouch();
    for side in Side::BOTH {
        q[LegJoint::AnklePitch.index(side)] -= slope;
    }
    let mut sim = sim::Simulation::new(
        &model,
        &terrain,
        SimConfig::default_for(&model),
        nalgebra::Isometry3::translation(0.0, 0.0, 0.9),
        &q,
    )
    .unwrap();
    for c in &sim.state().contacts {
        assert!(c.penetration > 0.0, "a sphere is not on the slope: {c:?}");
    }
    // 4 s: the start excites the robot's lightly damped fore-aft sway on its servos (about
    // 2 Hz, 4-5 % of critical damping), which is not static yet after 1 s.
    for _ in 0..8000 {
        sim.step(Command::Servo {
            q: &q,
            qd: &[0.0; NUM_JOINTS],
            tau_ff: None,
        })
        .unwrap();
    }
    let s = sim.state();
    let zmp = s.zmp.unwrap();
    let err = (zmp.xy() - s.com.xy()).norm();
    let ft: f64 = s
        .contacts
        .iter()
        .map(|c| (c.force - c.force.dot(&c.normal) * c.normal).norm())
        .sum();
    println!(
        "slope {slope} rad: ZMP - CoM projection {:.3} mm, total tangential force {ft:.1} N, margin {:.1} mm",
        err * 1e3,
        s.margin.unwrap() * 1e3
    );
    assert!(ft > 50.0, "the test needs tangential forces: {ft}");
    assert!(err < 5e-3, "ZMP {zmp} vs CoM {}", s.com);
}

#[test]
fn rapier_poses_match_the_model_kinematics_for_the_measured_angles() {
    // Joint frames and angle signs: for random postures (seeded), the rapier body poses equal
    // model.forward_kinematics of the joint angles the simulator reports, at the start and
    // after the legs have swung freely for 0.3 s (fixed trunk, gravity on).
    let model = RobotModel::default_biped();
    let mut seed = 0x2545f4914f6cdd1du64;
    let mut rnd = || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    for _ in 0..3 {
        let mut q = [0.0; NUM_JOINTS];
        for (i, qi) in q.iter_mut().enumerate() {
            let j = model.actuated_joint(i);
            *qi = j.lower + (j.upper - j.lower) * (0.25 + 0.5 * rnd());
        }
        let mut cfg = SimConfig::default_for(&model);
        cfg.fixed_base = true;
        let trunk = nalgebra::Isometry3::from_parts(
            nalgebra::Translation3::new(0.3, -0.2, 2.0),
            nalgebra::UnitQuaternion::from_euler_angles(0.1, -0.2, 0.3),
        );
        let mut sim =
            sim::Simulation::new(&model, &model::Terrain::flat(), cfg, trunk, &q).unwrap();
        for phase in 0..2 {
            let s = sim.state();
            let fk = model.forward_kinematics(&s.world_from_trunk, &s.q);
            for (li, pose) in fk.iter().enumerate() {
                let d = (pose.translation.vector - s.world_from_link[li].translation.vector).norm();
                let a = pose.rotation.angle_to(&s.world_from_link[li].rotation);
                assert!(
                    d < 1e-9 && a < 1e-9,
                    "phase {phase} link {li}: {d} m, {a} rad"
                );
            }
            if phase == 0 {
                for (i, qi) in q.iter().enumerate() {
                    assert!((s.q[i] - qi).abs() < 1e-12);
                }
                for _ in 0..300 {
                    sim.step(Command::Torque(&[0.0; NUM_JOINTS])).unwrap();
                }
                assert!(
                    sim.state().qd.iter().any(|v| v.abs() > 0.1),
                    "legs did not move"
                );
            }
        }
    }
}

/// Stands 2 s; returns the mean left-knee torque over the last 0.5 s (or None on a fall).
fn mean_knee_torque(cfg: SimConfig) -> Option<f64> {
    let dt = cfg.dt;
    let mut sim = standing(cfg);
    let knee = LegJoint::Knee.index(Side::Left);
    let n = (2.0 / dt) as usize;
    let tail = (0.5 / dt) as usize;
    let mut sum = 0.0;
    let q = crouch();
    for i in 0..n {
        let s = sim
            .step(Command::Servo {
                q: &q,
                qd: &[0.0; NUM_JOINTS],
                tau_ff: None,
            })
            .ok()?;
        if i >= n - tail {
            sum += s.tau[knee];
        }
    }
    Some(sum / tail as f64)
}

#[test]
fn implicit_servo_holds_stiff_gains_at_large_steps() {
    let model = RobotModel::default_biped();
    let cfg = |dt: f64, mode: sim::ServoMode| {
        let mut c = SimConfig::default_for(&model);
        c.dt = dt;
        c.gains = ServoGains::nominal();
        c.servo = mode;
        c
    };
    // Explicit: quiet at 0.5 ms, but unstable at 1 ms with these gains.
    let (w_e05, _, _) = stand_stats(cfg(5e-4, sim::ServoMode::Explicit), 2.0);
    let (w_e1, _, _) = stand_stats(cfg(1e-3, sim::ServoMode::Explicit), 2.0);
    // Implicit: quiet at 1 and 2 ms.
    let (w_i1, _, _) = stand_stats(cfg(1e-3, sim::ServoMode::Implicit), 2.0);
    let (w_i2, _, _) = stand_stats(cfg(2e-3, sim::ServoMode::Implicit), 2.0);
    println!(
        "stiff gains, RMS foot angular velocity: explicit 0.5 ms {w_e05:.2e}, explicit 1 ms {w_e1:.2e}, implicit 1 ms {w_i1:.2e}, implicit 2 ms {w_i2:.2e} rad/s"
    );
    assert!(w_e05 < 1e-2 && w_e1 > 1.0);
    assert!(w_i1 < 1e-2 && w_i2 < 1e-2);
    // The torque the implicit servo reports is the one that acted: holding the same posture,
    // the knee carries the same static torque as with the explicit servo.
    let te = mean_knee_torque(cfg(5e-4, sim::ServoMode::Explicit)).unwrap();
    let ti = mean_knee_torque(cfg(2e-3, sim::ServoMode::Implicit)).unwrap();
    println!("static left-knee torque: explicit 0.5 ms {te:.3} N m, implicit 2 ms {ti:.3} N m");
    assert!((ti - te).abs() < 0.02 * te.abs(), "{ti} vs {te}");
}

#[test]
fn implicit_servo_falls_back_to_the_clipped_explicit_torque_near_the_limit() {
    let model = RobotModel::default_biped();
    let mut cfg = SimConfig::default_for(&model);
    cfg.fixed_base = true;
    cfg.gravity = 0.0;
    cfg.servo = sim::ServoMode::Implicit;
    let mut sim = sim::Simulation::new(
        &model,
        &model::Terrain::flat(),
        cfg,
        nalgebra::Isometry3::translation(0.0, 0.0, 2.0),
        &crouch(),
    )
    .unwrap();
    let knee = LegJoint::Knee.index(Side::Left);
    let effort = model.actuated_joint(knee).effort;
    let mut q = crouch();
    q[knee] += 2.0;
    sim.step(Command::Servo {
        q: &q,
        qd: &[0.0; NUM_JOINTS],
        tau_ff: None,
    })
    .unwrap();
    let s = sim.state();
    assert_eq!(s.tau[knee], effort);
    assert!(s.saturated[knee]);
    assert_eq!(s.saturation_count[knee], 1);
    // Small targets use the implicit spring: the reported torque is Kp (q_ref - q1) - Kd q1'.
    let hanging = || {
        sim::Simulation::new(
            &model,
            &model::Terrain::flat(),
            sim.config().clone(),
            nalgebra::Isometry3::translation(0.0, 0.0, 2.0),
            &crouch(),
        )
        .unwrap()
    };
    let mut sim2 = hanging();
    let mut q = crouch();
    q[knee] += 0.01;
    let s = sim2
        .step(Command::Servo {
            q: &q,
            qd: &[0.0; NUM_JOINTS],
            tau_ff: None,
        })
        .unwrap();
    let g = &sim.config().gains;
    assert!(!s.saturated[knee]);
    assert!(
        s.tau[knee] < g.kp[knee] * 0.01,
        "the implicit torque already sees the motion"
    );
    // The reported torques are the ones that acted: applied as plain torques from the same
    // start, they give the same step.
    let (tau, q1, qd1) = (s.tau, s.q, s.qd);
    let mut sim3 = hanging();
    let s3 = sim3.step(Command::Torque(&tau)).unwrap();
    for i in 0..NUM_JOINTS {
        assert!(
            (s3.qd[i] - qd1[i]).abs() < 1e-9 && (s3.q[i] - q1[i]).abs() < 1e-12,
            "joint {i}: q̇ {} vs {}, q {} vs {}",
            s3.qd[i],
            qd1[i],
            s3.q[i],
            q1[i]
        );
    }
}
