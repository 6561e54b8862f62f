use nalgebra::{Isometry3, Matrix3, Unit, Vector3};

use crate::ik::LegGeometry;
pub use crate::side::Side;

/// Number of actuated joints (6 per leg).
pub const NUM_JOINTS: usize = 12;

/// The 12 leg joints, in the order used by every joint vector in gaitlab.
pub const JOINT_NAMES: [&str; NUM_JOINTS] = [
    "l_hip_yaw",
    "l_hip_roll",
    "l_hip_pitch",
    "l_knee",
    "l_ankle_pitch",
    "l_ankle_roll",
    "r_hip_yaw",
    "r_hip_roll",
    "r_hip_pitch",
    "r_knee",
    "r_ankle_pitch",
    "r_ankle_roll",
];

/// The six joints of one leg, proximal to distal. `LegJoint as usize` is the offset inside
/// the leg's block of the joint vector.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LegJoint {
    /// Rotation about the trunk's z axis.
    HipYaw = 0,
    /// Rotation about x.
    HipRoll = 1,
    /// Rotation about y; positive swings the leg backward.
    HipPitch = 2,
    /// Rotation about y; positive bends the knee.
    Knee = 3,
    /// Rotation about y; positive lowers the toe (URDF / ROS sign, the opposite of the
    /// paper's foot angle θ_a).
    AnklePitch = 4,
    /// Rotation about x.
    AnkleRoll = 5,
}

impl LegJoint {
    /// Index of this joint of `side` in a `[f64; 12]` joint vector.
    pub fn index(self, side: Side) -> usize {
        side.index() * 6 + self as usize
    }
}

/// How a joint moves.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    /// One rotational degree of freedom about `axis`.
    Revolute,
    /// Rigid attachment (extra frames such as sensors).
    Fixed,
}

/// A URDF joint.
#[derive(Debug, Clone)]
pub struct Joint {
    /// URDF name.
    pub name: String,
    /// Revolute or fixed.
    pub kind: JointKind,
    /// Index of the parent link in [`RobotModel::links`].
    pub parent: usize,
    /// Index of the child link in [`RobotModel::links`].
    pub child: usize,
    /// `parent_from_joint`: the URDF `<origin>` (child frame at zero angle).
    pub parent_from_joint: Isometry3<f64>,
    /// Rotation axis in the joint (child) frame, unit length.
    pub axis: Unit<Vector3<f64>>,
    /// Lower position limit, rad.
    pub lower: f64,
    /// Upper position limit, rad.
    pub upper: f64,
    /// Effort limit, N·m.
    pub effort: f64,
    /// Velocity limit, rad/s.
    pub velocity: f64,
    /// Index in [`JOINT_NAMES`] for the 12 leg joints, `None` for fixed joints.
    pub actuated: Option<usize>,
}

/// A collision sphere that touches the ground (sole contact point).
#[derive(Debug, Clone)]
pub struct ContactSphere {
    /// URDF collision name, or `<link>_sphere<i>`.
    pub name: String,
    /// Centre in the link frame, m.
    pub center: Vector3<f64>,
    /// Radius, m (the `R` of the Hertz law, App. C eq. 20).
    pub radius: f64,
}

/// A rigid link.
#[derive(Debug, Clone)]
pub struct Link {
    /// URDF name (also the frame name in logs).
    pub name: String,
    /// Index of the joint whose child this link is; `None` for the root (trunk).
    pub parent_joint: Option<usize>,
    /// Mass, kg.
    pub mass: f64,
    /// Centre of mass in the link frame, m.
    pub com: Vector3<f64>,
    /// Inertia tensor about the centre of mass, in link-frame axes, kg·m²
    /// (the URDF inertial `rpy` is applied).
    pub inertia: Matrix3<f64>,
    /// Sole contact spheres (only on the feet).
    pub contacts: Vec<ContactSphere>,
}

/// The sole of a foot in the paper's terms (Fig. 1), measured from the contact spheres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SoleGeometry {
    /// l_an: height of the ankle above the sole, m.
    pub l_an: f64,
    /// l_ab: ankle to heel edge along x, m.
    pub l_ab: f64,
    /// l_af: ankle to toe edge along x, m.
    pub l_af: f64,
    /// Half of the sole width along y (outermost contact), m.
    pub half_width: f64,
    /// Lateral offset of the sole centre from the ankle along y, m.
    pub y_center: f64,
    /// Radius of the contact spheres that round the toe and heel edges, m: the planner turns
    /// the foot about their centres at toe-off and heel strike.
    pub edge_radius: f64,
}

/// The robot: kinematic tree, inertias, limits and sole contacts. Immutable after loading.
#[derive(Debug, Clone)]
pub struct RobotModel {
    /// `<robot name>`.
    pub name: String,
    /// Where it was read from (file path or [`crate::DEFAULT_URDF_NAME`]).
    pub source_name: String,
    /// The URDF text as read (logged to `/robot_description`).
    pub urdf: String,
    /// Links in topological order: the root (trunk) first, every parent before its children.
    pub links: Vec<Link>,
    /// Joints, indexed by [`Link::parent_joint`].
    pub joints: Vec<Joint>,
    /// `actuated[i]` = index in [`RobotModel::joints`] of [`JOINT_NAMES`]`[i]`.
    pub actuated: [usize; NUM_JOINTS],
    /// Foot link index per side (the child of the ankle roll joint).
    pub feet: [usize; 2],
    /// Leg dimensions for the analytic IK, per side.
    pub legs: [LegGeometry; 2],
    /// Sole geometry per side.
    pub soles: [SoleGeometry; 2],
}

impl RobotModel {
    /// Index of the root link (the trunk).
    pub const ROOT: usize = 0;

    /// Total mass, kg.
    pub fn total_mass(&self) -> f64 {
        self.links.iter().map(|l| l.mass).sum()
    }

    /// Index of a link by name.
    pub fn link_index(&self, name: &str) -> Option<usize> {
        self.links.iter().position(|l| l.name == name)
    }

    /// The URDF joint behind actuated joint `i` (order of [`JOINT_NAMES`]).
    pub fn actuated_joint(&self, i: usize) -> &Joint {
        &self.joints[self.actuated[i]]
    }

    /// Height of the trunk's mass centre above its frame origin (the hip-joint line), m.
    /// The paper's hip height H_h is measured at the trunk's mass centre (ERRATA).
    pub fn trunk_com_height(&self) -> f64 {
        self.links[Self::ROOT].com.z
    }
}
