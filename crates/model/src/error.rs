use crate::side::Side;

/// Everything that can go wrong while reading a URDF into a [`crate::RobotModel`].
///
/// Every variant names the file (`source`) and the URDF element at fault.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ModelError {
    /// The file could not be read.
    #[error("{source_name}: cannot read URDF: {message}")]
    Io {
        /// File that was being read.
        source_name: String,
        /// The operating system's message.
        message: String,
    },
    /// `urdf-rs` rejected the XML.
    #[error("{source_name}: malformed URDF: {message}")]
    Parse {
        /// File that was being read.
        source_name: String,
        /// The parser's message.
        message: String,
    },
    /// One of the 12 leg joints is missing.
    #[error(
        "{source_name}: missing joint <joint name=\"{joint}\">: gaitlab needs the 12 leg joints {{l,r}}_{{hip_yaw,hip_roll,hip_pitch,knee,ankle_pitch,ankle_roll}}"
    )]
    MissingJoint {
        /// File that was being read.
        source_name: String,
        /// Name of the missing joint.
        joint: String,
    },
    /// A leg joint is not revolute, or another joint moves.
    #[error("{source_name}: <joint name=\"{joint}\"> is of type {found}: {expected}")]
    JointType {
        /// File that was being read.
        source_name: String,
        /// Offending joint.
        joint: String,
        /// Type found in the file.
        found: String,
        /// What is allowed.
        expected: String,
    },
    /// A link of the walking tree has no `<inertial>`, or a non-positive mass.
    #[error("{source_name}: <link name=\"{link}\">: {message}")]
    Inertial {
        /// File that was being read.
        source_name: String,
        /// Offending link.
        link: String,
        /// What is wrong with it.
        message: String,
    },
    /// A joint or link reference does not resolve, or the tree is not a tree.
    #[error("{source_name}: {element}: {message}")]
    Structure {
        /// File that was being read.
        source_name: String,
        /// Offending element, as `<joint name="…">` or `<link name="…">`.
        element: String,
        /// What is wrong.
        message: String,
    },
    /// The leg does not have the geometry the analytic IK needs.
    #[error("{source_name}: <joint name=\"{joint}\">: {message}")]
    LegGeometry {
        /// File that was being read.
        source_name: String,
        /// Offending joint.
        joint: String,
        /// What is wrong.
        message: String,
    },
    /// A foot has fewer than three sole contact spheres.
    #[error("{source_name}: <link name=\"{link}\">: {message}")]
    Sole {
        /// File that was being read.
        source_name: String,
        /// Foot link.
        link: String,
        /// What is wrong.
        message: String,
    },
}

/// Why the analytic leg inverse kinematics has no answer.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum IkError {
    /// The ankle is farther from the hip than the stretched leg reaches.
    #[error("{side} leg out of reach: hip-to-ankle distance {distance_m:.4} m, reach {reach_m:.4} m ({:.1} mm too far)", (distance_m - reach_m) * 1e3)]
    OutOfReach {
        /// Which leg.
        side: Side,
        /// Hip-joint centre to ankle centre, m.
        distance_m: f64,
        /// Thigh + shin, m.
        reach_m: f64,
    },
    /// The ankle is closer to the hip than the fully bent knee allows.
    #[error(
        "{side} leg too short a target: hip-to-ankle distance {distance_m:.4} m, minimum {min_m:.4} m"
    )]
    TooClose {
        /// Which leg.
        side: Side,
        /// Hip-joint centre to ankle centre, m.
        distance_m: f64,
        /// |thigh − shin|, m.
        min_m: f64,
    },
    /// A joint angle falls outside its URDF limits.
    #[error(
        "joint {joint} at {angle_rad:.4} rad is outside its limits [{lower:.4}, {upper:.4}] rad"
    )]
    JointLimit {
        /// Joint name.
        joint: &'static str,
        /// Angle the IK found, rad.
        angle_rad: f64,
        /// Lower limit, rad.
        lower: f64,
        /// Upper limit, rad.
        upper: f64,
    },
}
