//! Conservation laws on the real robot (the shipped Table I biped as a free multibody, no
//! ground contact): with internal joint torques only, the whole-body mass centre stays put and
//! the linear and angular momenta stay constant; in free flight the mass centre follows the
//! parabola of the integrator whatever the robot does with its joints; and none of this
//! depends on where the root body's frame is relative to its mass centre.
//!
//! The integrator (rapier's semi-implicit Euler in joint coordinates) conserves momentum only
//! to first order in dt: the Coriolis terms are taken at the start of the step. So the tests
//! ask for what a correct first-order integrator gives, a small drift that halves when dt
//! halves. A position error such as integrating the root about the wrong point drifts at a
//! rate independent of dt and fails both parts. These are the checks that caught rapier 0.36.1
//! integrating a free multibody root about its frame origin while its velocity is its mass
//! centre's (`vendor/README.md`).

use model::{LegJoint, NUM_JOINTS, RobotModel, Side, Terrain};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use sim::{ContactParams, Engine, JointSpec, Mechanism, World};

use crate::common::crouch;

/// The simulator's default step, s.
const DT: f64 = 5e-4;
/// Simulated time of each run, s.
const SECONDS: f64 = 2.0;

/// The shipped biped without its sole spheres (no contact can happen).
fn free_biped() -> Mechanism {
    let mut mech = Mechanism::from_model(&RobotModel::default_biped(), false);
    for b in &mut mech.bodies {
        b.spheres.clear();
    }
    mech
}

/// The same robot with the root body's frame moved by `offset` (root frame axes): the root's
/// mass centre and every child joint are re-expressed in the moved frame, so the bodies, their
/// masses and their joints are physically unchanged. Returns the mechanism and the pose of the
/// moved frame in the old one.
fn with_root_frame_moved(mut mech: Mechanism, offset: Vector3<f64>) -> (Mechanism, Isometry3<f64>) {
    mech.bodies[0].com -= offset;
    for b in &mut mech.bodies[1..] {
        match &mut b.joint {
            JointSpec::Revolute {
                parent: 0,
                parent_from_joint,
                ..
            }
            | JointSpec::Fixed {
                parent: 0,
                parent_from_joint,
            } => parent_from_joint.translation.vector -= offset,
            _ => {}
        }
    }
    (
        mech,
        Isometry3::from_parts(Translation3::from(offset), UnitQuaternion::identity()),
    )
}

/// Whole-body mass centre, linear momentum and angular momentum about the mass centre, from
/// the bodies' poses and velocities as rapier holds them.
fn momenta(w: &World) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>) {
    let mut m_total = 0.0;
    let mut c = Vector3::zeros();
    let mut p = Vector3::zeros();
    for b in 0..w.num_bodies() {
        let m = w.body_mass(b);
        m_total += m;
        c += m * w.body_com(b);
        p += m * w.body_velocity(b).0;
    }
    c /= m_total;
    let mut l = Vector3::zeros();
    for b in 0..w.num_bodies() {
        let (v, om) = w.body_velocity(b);
        l += w.body_mass(b) * (w.body_com(b) - c).cross(&v) + w.body_inertia_world(b) * om;
    }
    (c, p, l)
}

fn total_mass(w: &World) -> f64 {
    (0..w.num_bodies()).map(|b| w.body_mass(b)).sum()
}

/// Internal torques that swing both legs and turn the hips and ankles about every axis, with
/// joint speeds up to about 5 rad/s (those of a walk).
fn torques(t: f64) -> [f64; NUM_JOINTS] {
    let mut tau = [0.0; NUM_JOINTS];
    let w = 2.0 * std::f64::consts::PI;
    for (k, s) in Side::BOTH.into_iter().enumerate() {
        let ph = k as f64 * 1.3;
        tau[LegJoint::HipYaw.index(s)] = 0.1 * (w * t + ph).sin();
        tau[LegJoint::HipRoll.index(s)] = 0.4 * (1.5 * w * t + ph).sin();
        tau[LegJoint::HipPitch.index(s)] = 2.0 * (w * t + ph).sin();
        tau[LegJoint::Knee.index(s)] = 1.0 * (0.7 * w * t + ph).cos();
        tau[LegJoint::AnklePitch.index(s)] = 0.2 * (2.0 * w * t).sin();
        tau[LegJoint::AnkleRoll.index(s)] = 0.1 * (1.7 * w * t + ph).sin();
    }
    tau
}

fn world(engine: Engine, mech: &Mechanism, dt: f64, gravity: f64, root: &Isometry3<f64>) -> World {
    World::new_with(
        engine,
        mech,
        &Terrain::flat(),
        ContactParams::default(),
        dt,
        gravity,
        root,
        &crouch(),
    )
    .unwrap()
}

/// The largest departures from the conservation laws over one run.
#[derive(Debug, Clone, Copy)]
struct Drift {
    /// Mass centre from where it should be, m.
    com: f64,
    /// Linear momentum from what it should be, kg·m/s.
    p: f64,
    /// Angular momentum about the mass centre from its value after the first step, kg·m²/s.
    l: f64,
}

/// Runs `SECONDS` at step `dt` with the internal [`torques`], under `gravity`, starting with the
/// root's mass centre moving at `v0` and turning at `omega` and every joint at 0.3 rad/s. The
/// mass centre must follow the integrator's parabola (semi-implicit Euler: v_n = v₁ − g·(n−1)·dt,
/// x_n = x₁ + Σ v_k·dt, counted from the state after the first step), the momentum must change
/// by M·g per second, the angular momentum about the mass centre not at all.
fn drift(
    engine: Engine,
    mech: &Mechanism,
    root: &Isometry3<f64>,
    dt: f64,
    gravity: f64,
    v0: Vector3<f64>,
    omega: Vector3<f64>,
) -> Drift {
    let mut w = world(engine, mech, dt, gravity, root);
    let qd0 = if v0 == Vector3::zeros() && omega == Vector3::zeros() {
        [0.0; NUM_JOINTS]
    } else {
        [0.3; NUM_JOINTS]
    };
    assert!(w.set_velocities(&v0, &omega, &qd0));
    w.step(&torques(0.0));
    let m = total_mass(&w);
    let (c1, p1, l1) = momenta(&w);
    let v1 = p1 / m;
    let g = Vector3::new(0.0, 0.0, -gravity);
    let mut d = Drift {
        com: 0.0,
        p: 0.0,
        l: 0.0,
    };
    let steps = (SECONDS / dt).round() as usize;
    for n in 1..steps {
        w.step(&torques(n as f64 * dt));
        let k = n as f64;
        let c_expected = c1 + v1 * (k * dt) + g * (dt * dt * k * (k + 1.0) / 2.0);
        let p_expected = p1 + m * g * (k * dt);
        let (c, p, l) = momenta(&w);
        d.com = d.com.max((c - c_expected).norm());
        d.p = d.p.max((p - p_expected).norm());
        d.l = d.l.max((l - l1).norm());
    }
    d
}

/// At the default step the drift stays below `bound`, and at half the step each part of it
/// halves (first order, 0.4–0.6): what a consistent integrator gives.
fn assert_first_order(
    what: &str,
    mech: &Mechanism,
    root: &Isometry3<f64>,
    gravity: f64,
    v0: Vector3<f64>,
    omega: Vector3<f64>,
    bound: Drift,
) {
    for engine in [Engine::Tree, Engine::Rapier] {
        assert_first_order_on(engine, what, mech, root, gravity, v0, omega, bound);
    }
}

#[allow(clippy::too_many_arguments)]
fn assert_first_order_on(
    engine: Engine,
    what: &str,
    mech: &Mechanism,
    root: &Isometry3<f64>,
    gravity: f64,
    v0: Vector3<f64>,
    omega: Vector3<f64>,
    bound: Drift,
) {
    let what = &format!("{what} ({engine:?})");
    let a = drift(engine, mech, root, DT, gravity, v0, omega);
    let b = drift(engine, mech, root, DT / 2.0, gravity, v0, omega);
    eprintln!("{what}: dt {DT}: {a:?}; dt {}: {b:?}", DT / 2.0);
    assert!(
        a.com < bound.com,
        "{what}: the mass centre drifted {:e} m (bound {:e})",
        a.com,
        bound.com
    );
    assert!(
        a.p < bound.p,
        "{what}: the momentum drifted {:e} kg m/s (bound {:e})",
        a.p,
        bound.p
    );
    assert!(
        a.l < bound.l,
        "{what}: the angular momentum drifted {:e} kg m^2/s (bound {:e})",
        a.l,
        bound.l
    );
    for (name, x, y) in [
        ("mass centre", a.com, b.com),
        ("momentum", a.p, b.p),
        ("angular momentum", a.l, b.l),
    ] {
        let ratio = y / x;
        assert!(
            (0.4..=0.6).contains(&ratio),
            "{what}: halving dt changed the {name} drift by {ratio:.3} ({x:e} -> {y:e}), not by one half"
        );
    }
}

/// Bound at the default step with internal torques only, on both engines: the measured drifts
/// over 2 s (tree 2.4e-4 m, 2.8e-2 kg·m/s, 4.8e-3 kg·m²/s; rapier 1.8e-4 m, 1.9e-2 kg·m/s,
/// 2.5e-3 kg·m²/s; docs/simulator.md) with a factor of 1.25 to 2. Before
/// the root-integration fix the mass centre moved 0.11 m here (0.49 m with ten times the
/// torques).
const BOUND: Drift = Drift {
    com: 4e-4,
    p: 4e-2,
    l: 6e-3,
};

/// Bound at the default step in free flight, spinning at about 2 rad/s: measured over 2 s
/// 7.7e-3 m, 0.98 kg·m/s, 0.40 kg·m²/s (tree), 8.6e-3 m, 1.0 kg·m/s, 0.32 kg·m²/s (rapier) (the first-order error grows with the spin's centripetal
/// terms), with a factor of about 2. Before the fix the mass centre left its parabola by 0.5 m.
const BOUND_SPINNING: Drift = Drift {
    com: 2e-2,
    p: 2.0,
    l: 0.6,
};

#[test]
fn internal_torques_leave_the_mass_centre_and_the_momenta_unchanged() {
    let root = Isometry3::translation(0.0, 0.0, 5.0);
    assert_first_order(
        "zero gravity",
        &free_biped(),
        &root,
        0.0,
        Vector3::zeros(),
        Vector3::zeros(),
        BOUND,
    );
}

/// The trunk's frame 0.4 m ahead of, 0.3 m right of and 1 m above its mass centre.
const FAR: Vector3<f64> = Vector3::new(0.4, -0.3, 1.0);

#[test]
fn a_root_frame_far_from_its_mass_centre_changes_nothing() {
    let (moved, shift) = with_root_frame_moved(free_biped(), FAR);
    let root = Isometry3::from_parts(
        Translation3::new(0.0, 0.0, 5.0),
        UnitQuaternion::from_euler_angles(0.2, -0.1, 0.3),
    );
    // Both descriptions of the same robot move the same way, body for body.
    for engine in [Engine::Tree, Engine::Rapier] {
        frames_agree(engine, &moved, &root, &shift);
    }
    assert_first_order(
        "zero gravity, root frame far away",
        &moved,
        &(root * shift),
        0.0,
        Vector3::zeros(),
        Vector3::zeros(),
        BOUND,
    );
}

/// The robot described with its root frame at `root` and the same robot with the frame moved
/// (`moved` placed at `root * shift`) move the same way, body for body.
fn frames_agree(engine: Engine, moved: &Mechanism, root: &Isometry3<f64>, shift: &Isometry3<f64>) {
    let mut a = world(engine, &free_biped(), DT, 9.81, root);
    let mut b = world(engine, moved, DT, 9.81, &(root * shift));
    let omega = Vector3::new(1.0, 2.0, -0.5);
    let v0 = Vector3::new(0.3, -0.2, 4.0);
    // The root mass centre's velocity is the same for both frames (it is the same point).
    assert!(a.set_velocities(&v0, &omega, &[0.3; NUM_JOINTS]));
    assert!(b.set_velocities(&v0, &omega, &[0.3; NUM_JOINTS]));
    let mut worst = 0.0f64;
    for n in 0..(SECONDS / DT).round() as usize {
        let tau = torques(n as f64 * DT);
        a.step(&tau);
        b.step(&tau);
        for k in 0..a.num_bodies() {
            worst = worst.max((a.body_com(k) - b.body_com(k)).norm());
        }
    }
    eprintln!("{engine:?}: moved vs original: {worst:e} m");
    assert!(
        worst < 1e-9,
        "{engine:?}: the two frames disagree by {worst:e} m"
    );
}

#[test]
fn spinning_free_flight_follows_the_parabola() {
    let root = Isometry3::translation(0.0, 0.0, 5.0);
    let v0 = Vector3::new(0.3, -0.2, 4.0);
    let omega = Vector3::new(1.0, 2.0, -0.5);
    assert_first_order(
        "free flight",
        &free_biped(),
        &root,
        9.81,
        v0,
        omega,
        BOUND_SPINNING,
    );
}

#[test]
fn spinning_free_flight_follows_the_parabola_with_the_root_frame_far_away() {
    let (moved, shift) = with_root_frame_moved(free_biped(), -FAR);
    let root = Isometry3::translation(0.0, 0.0, 5.0) * shift;
    let v0 = Vector3::new(0.3, -0.2, 4.0);
    let omega = Vector3::new(1.0, 2.0, -0.5);
    assert_first_order(
        "free flight, root frame far away",
        &moved,
        &root,
        9.81,
        v0,
        omega,
        BOUND_SPINNING,
    );
}
