//! What the recorder is given: one [`LogTick`] per control tick and occasional [`LogEvent`]s.

use model::{NUM_JOINTS, Side};
use nalgebra::{Isometry3, Vector3};

/// Everything logged at one tick, borrowed from the caller (the recorder copies nothing).
///
/// Joint vectors are in [`model::JOINT_NAMES`] order; SI units and radians.
#[derive(Debug, Clone, Copy)]
pub struct LogTick<'a> {
    /// Sim time, s (≥ 0, non-decreasing from tick to tick).
    pub t: f64,
    /// `world_from_link` of every link, indexed like [`model::RobotModel::links`].
    pub world_from_link: &'a [Isometry3<f64>],
    /// Measured joint angles, rad.
    pub q: &'a [f64; NUM_JOINTS],
    /// Measured joint speeds, rad/s.
    pub qd: &'a [f64; NUM_JOINTS],
    /// Applied (after saturation) joint torques, N·m.
    pub tau: &'a [f64; NUM_JOINTS],
    /// Planned joint angles, rad.
    pub q_planned: &'a [f64; NUM_JOINTS],
    /// Planned joint speeds, rad/s.
    pub qd_planned: &'a [f64; NUM_JOINTS],
    /// Feed-forward joint torques the controller sent with the planned targets, N·m (`None`:
    /// it sent none, e.g. open loop; logged as NaN).
    pub tau_planned: Option<&'a [f64; NUM_JOINTS]>,
    /// ZMP measured from the contact forces, world frame, m; `None` while no foot touches.
    pub zmp_measured: Option<Vector3<f64>>,
    /// ZMP of the plan, world frame, m.
    pub zmp_planned: Vector3<f64>,
    /// Contact wrench on each foot `[left, right]`: (force N, torque N·m about the link
    /// origin), both in that foot's link frame.
    pub foot_wrench_in_foot: [(Vector3<f64>, Vector3<f64>); 2],
    /// Measured support polygon, world x-y vertices, m (may be empty).
    pub support_polygon_measured: &'a [[f64; 2]],
    /// Planned support polygon, world x-y vertices, m.
    pub support_polygon_planned: &'a [[f64; 2]],
    /// Measured stability margin, m (positive inside); `None` when undefined.
    pub margin_measured: Option<f64>,
    /// Planned stability margin, m.
    pub margin_planned: f64,
}

/// Which feet carry the robot.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SupportPhase {
    /// Both feet on the ground.
    Double,
    /// One foot on the ground.
    Single {
        /// The supporting foot.
        support: Side,
    },
}

/// Something that happens at one instant, logged on `/events` as `rcl_interfaces/msg/Log`.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum LogEvent {
    /// A support phase begins (level INFO).
    Phase {
        /// Step number, counted from 0.
        step: usize,
        /// The phase that begins.
        phase: SupportPhase,
    },
    /// A joint torque was clipped at its URDF effort limit (level WARN). The limit is taken
    /// from the model.
    Saturation {
        /// Joint index in [`model::JOINT_NAMES`].
        joint: usize,
        /// The torque the controller asked for, N·m.
        torque: f64,
    },
    /// The robot fell (level ERROR).
    Fall {
        /// Why the run counts this as a fall.
        reason: String,
    },
    /// A note (level INFO).
    Info(String),
    /// Something a user should look at (level WARN).
    Warning(String),
}
