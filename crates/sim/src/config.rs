//! Simulation configuration: time step, gravity, contact, servo gains, fall limits.

use model::RobotModel;

use crate::contact::ContactParams;
use crate::servo::ServoGains;

/// The default time step, s (scenario key `sim.dt`): the largest step at which the explicit
/// servo with the default gains ([`ServoGains::default_for`]) keeps the light feet quiet; at
/// 1 ms the ankle servos chatter (test `robot::default_step_is_the_largest_candidate_without_chatter`,
/// `docs/contact.md`; the walk's time-step study is in `docs/performance.md`).
pub const DEFAULT_DT: f64 = 5.0e-4;

/// Standard gravity, m/s² (the model's, shared with the planner).
pub use model::STANDARD_GRAVITY;

/// When a run counts as fallen or diverged.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FallLimits {
    /// Lowest allowed height of the trunk frame origin (the hip-joint line) above the ground
    /// under it, m. Default 0.35 (standing: about 0.68).
    pub min_trunk_height: f64,
    /// Largest allowed angle between the trunk's z axis and the vertical, rad. Default 0.8.
    pub max_tilt: f64,
    /// Largest allowed linear speed of any link's centre of mass, m/s (divergence). Default 20.
    pub max_speed: f64,
    /// Largest allowed angular speed of any link, rad/s (divergence). Default 200.
    pub max_angular_speed: f64,
    /// Largest allowed joint speed as a multiple of the joint's URDF velocity limit
    /// (divergence). Default 3: a geared joint cannot reach it, and a run that does is ringing
    /// on its contact or servo, not walking.
    pub max_joint_speed_factor: f64,
    /// Largest allowed speed at which a sole sphere's contact point moves into the ground
    /// while it is within one radius of it, m/s (divergence). Default 4: a foot dropped from
    /// the trunk's height (0.8 m) meets the ground at this speed; the planned walk lands at
    /// zero speed; the default walk's touchdowns measure 0.09–0.13 m/s.
    pub max_touchdown_speed: f64,
}

impl Default for FallLimits {
    fn default() -> Self {
        FallLimits {
            min_trunk_height: 0.35,
            max_tilt: 0.8,
            max_speed: 20.0,
            max_angular_speed: 200.0,
            max_joint_speed_factor: 3.0,
            max_touchdown_speed: 4.0,
        }
    }
}

/// How [`crate::Command::Servo`] applies its PD law.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ServoMode {
    /// Explicit PD from the state at the start of the step (stable for Kd < 2I/dt).
    #[default]
    Explicit,
    /// Kp and Kd as rapier's implicit joint spring and damper (backward Euler, stable for
    /// stiff gains); the target-velocity and feed-forward terms stay explicit. The torque is
    /// reported after the step as Kp·(q_ref − q_{n+1}) + Kd·(q̇_ref − q̇_{n+1}) + τ_ff, which is
    /// what was applied. A joint whose explicit prediction exceeds 80 % of its effort limit
    /// falls back to the explicit, clipped torque for that step.
    Implicit,
}

/// The engine that steps the equations of motion of the body tree (scenario key `sim.engine`).
/// Both apply the same contact law, joint torques and implicit servo springs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Engine {
    /// rapier3d-f64's reduced-coordinate multibody (`vendor/rapier3d-f64`).
    Rapier,
    /// gaitlab's own tree dynamics (`crates/sim/src/tree.rs`): the same equations with the
    /// Coriolis terms explicit, semi-implicit Euler.
    #[default]
    Tree,
}

impl Engine {
    /// Every engine with its name (the scenario's word and the summary's `sim_engine`).
    pub const NAMED: [(&'static str, Engine); 2] =
        [("tree", Engine::Tree), ("rapier", Engine::Rapier)];

    /// The engine's name in [`Engine::NAMED`].
    pub fn name(self) -> &'static str {
        Engine::NAMED
            .iter()
            .find(|(_, e)| *e == self)
            .map_or("?", |(n, _)| n)
    }
}

/// What the URDF effort limit does to the servo's torque.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum EffortLimit {
    /// The torque is clipped to ±effort (an actuator of exactly that size): "does this
    /// actuator suffice?" runs.
    #[default]
    Clip,
    /// The torque is applied as demanded; the effort limit only marks the steps above it
    /// ([`crate::SimState::saturated`]): actuator-sizing runs that must show the demand, not
    /// the clamp.
    Report,
}

/// Everything [`crate::Simulation::new`] needs besides the robot, the ground and the start.
#[derive(Debug, Clone, PartialEq)]
pub struct SimConfig {
    /// Time step, s.
    pub dt: f64,
    /// Gravity g (acting along −z), m/s².
    pub gravity: f64,
    /// Ground contact.
    pub contact: ContactParams,
    /// Joint servo gains.
    pub gains: ServoGains,
    /// Fall and divergence detection.
    pub fall: FallLimits,
    /// Weld the trunk to the world (for bench tests of the legs); default `false`.
    pub fixed_base: bool,
    /// Servo integration (default [`ServoMode::Explicit`]).
    pub servo: ServoMode,
    /// Clip the torque at the URDF effort limit or only report it (default
    /// [`EffortLimit::Clip`]).
    pub effort_limit: EffortLimit,
    /// The dynamics engine (default [`Engine::default`]).
    pub engine: Engine,
    /// Armature per actuated joint ([`model::JOINT_NAMES`] order), kg m²: the reflected rotor
    /// inertia J_r N² of the joint's actuator, added to the joint's diagonal of the mass matrix
    /// (MuJoCo's `armature`). Default zero.
    pub armature: [f64; model::NUM_JOINTS],
}

impl SimConfig {
    /// Defaults for `model`: [`DEFAULT_DT`], standard gravity, rubber-sole contact, gains from
    /// [`ServoGains::default_for`], default fall limits, floating trunk.
    pub fn default_for(model: &RobotModel) -> SimConfig {
        SimConfig {
            dt: DEFAULT_DT,
            gravity: STANDARD_GRAVITY,
            contact: ContactParams::default(),
            gains: ServoGains::default_for(model, DEFAULT_DT),
            fall: FallLimits::default(),
            fixed_base: false,
            servo: ServoMode::Explicit,
            effort_limit: EffortLimit::Clip,
            engine: Engine::default(),
            armature: [0.0; model::NUM_JOINTS],
        }
    }
}
