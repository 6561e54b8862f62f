//! What a step exposes.

use model::NUM_JOINTS;
use nalgebra::{Isometry3, Vector3};

use crate::contact::ContactPoint;

/// The robot's state and measurements after a step.
///
/// Timing: `q`, `qd`, poses and velocities are those at `t`. `tau`, `power`, `saturated` and
/// `contacts` (hence `foot_wrench_world`, `zmp`, `support_polygon`, `margin`) describe what acted
/// during the step that ended at `t`, the interval [t − dt, t]: the torques applied and the
/// contact forces computed from the poses at t − dt (contact positions are those at t − dt).
/// At t = 0 no step has run: torques and contact forces are zero and `zmp` is `None`.
#[derive(Debug, Clone, PartialEq)]
pub struct SimState {
    /// Simulated time, s.
    pub t: f64,
    /// Joint angles, rad ([`model::JOINT_NAMES`] order).
    pub q: [f64; NUM_JOINTS],
    /// Joint velocities, rad/s.
    pub qd: [f64; NUM_JOINTS],
    /// Applied joint torques (after clipping at the effort limit with
    /// [`crate::EffortLimit::Clip`]), N·m.
    pub tau: [f64; NUM_JOINTS],
    /// The servo's commanded torque before any clipping at the effort limit, N·m (equal to
    /// `tau` unless the joint saturated with [`crate::EffortLimit::Clip`]).
    pub commanded: [f64; NUM_JOINTS],
    /// Mechanical power τ·q̇ per joint, W (q̇ at `t`).
    pub power: [f64; NUM_JOINTS],
    /// Whether the commanded torque exceeded the URDF effort limit in the last step (clipped
    /// with [`crate::EffortLimit::Clip`], applied anyway with [`crate::EffortLimit::Report`]).
    pub saturated: [bool; NUM_JOINTS],
    /// Number of steps per joint since the start with the commanded torque above the limit.
    pub saturation_count: [u64; NUM_JOINTS],
    /// `world_from_link` for every link, [`model::RobotModel::links`] order.
    pub world_from_link: Vec<Isometry3<f64>>,
    /// Linear velocity of every link's centre of mass, world frame, m/s.
    pub link_linear_velocity: Vec<Vector3<f64>>,
    /// Angular velocity of every link, world frame, rad/s.
    pub link_angular_velocity: Vec<Vector3<f64>>,
    /// `world_from_trunk` (the trunk frame: midpoint of the hip-joint centres).
    pub world_from_trunk: Isometry3<f64>,
    /// Linear velocity of the trunk frame origin, world frame, m/s.
    pub trunk_linear_velocity: Vector3<f64>,
    /// Angular velocity of the trunk, world frame, rad/s.
    pub trunk_angular_velocity: Vector3<f64>,
    /// Whole-body centre of mass, world frame, m.
    pub com: Vector3<f64>,
    /// Whole-body centre-of-mass velocity, m/s.
    pub com_velocity: Vector3<f64>,
    /// One entry per sole sphere (left foot's spheres first), fixed length.
    pub contacts: Vec<ContactPoint>,
    /// Per foot (left, right): resultant contact force and torque about the foot frame
    /// origin (the ankle centre), both in world-frame axes, N and N·m.
    pub foot_wrench_world: [(Vector3<f64>, Vector3<f64>); 2],
    /// Measured ZMP: the point of the horizontal plane z = z̄ (z̄ the normal-force weighted
    /// mean height of the touching spheres' contact points) about which the contact forces
    /// have no horizontal moment. Uses the full 3-D forces, so it holds on slopes and when
    /// the feet are at different heights; on level ground it is the centre of pressure.
    /// `None` when the total vertical force is below 1 N.
    pub zmp: Option<Vector3<f64>>,
    /// Convex hull (counter-clockwise, world `[x, y]`, m) of the touching contact points
    /// ([`model::polygon::convex_hull`]).
    pub support_polygon: Vec<[f64; 2]>,
    /// Signed distance from the ZMP to the support polygon's edge, m: positive inside.
    pub margin: Option<f64>,
}
