//! The one description of the robot that the planner and the simulator share.
//!
//! [`RobotModel`] is read from a URDF (with `urdf-rs`, by our own code so that inertial `rpy`
//! and effort / velocity limits survive) and is immutable afterwards. It knows the kinematic
//! tree, every link's mass, centre of mass and full inertia tensor, the 12 leg joints with their
//! limits, and the sole contact spheres of each foot. On top of it: forward kinematics,
//! whole-body centre of mass, and an analytic 6-DOF leg inverse kinematics.
//!
//! Frames: x forward, y left, z up; SI units and radians everywhere. Joint vectors are
//! `[f64; 12]` in the order of [`JOINT_NAMES`].

mod error;
mod ik;
mod kinematics;
pub mod polygon;
mod robot;
mod side;
mod terrain;
mod urdf;

pub use error::{IkError, ModelError};
pub use ik::{ARC_BAND, LegArcs, LegFrames, LegGeometry, LegLinks};
pub use kinematics::LinkPoses;
pub use robot::{
    ContactSphere, JOINT_NAMES, Joint, JointKind, LegJoint, Link, NUM_JOINTS, RobotModel, Side,
    SoleGeometry,
};
pub use terrain::{Patch, Surface, Terrain};

/// Gravitational acceleration g, m/s²: the one value the planner (its ZMP, eqs. 13–14) and the
/// simulator (its world) both use.
pub const STANDARD_GRAVITY: f64 = 9.81;

/// The shipped Table I biped (`assets/huang2001_biped.urdf`), embedded in the binary.
pub const DEFAULT_URDF: &str = include_str!("../../../assets/huang2001_biped.urdf");

/// File name under which the embedded default URDF is reported in messages.
pub const DEFAULT_URDF_NAME: &str = "assets/huang2001_biped.urdf";
