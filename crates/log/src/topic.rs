//! The channels of a gaitlab log: topic names and message types.

use super::schemas::{self, MsgDef};

/// One channel of the log. [`Topic::ALL`] lists them in channel-id order (ids 1, 2, ...).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
#[non_exhaustive]
pub enum Topic {
    /// `/robot_description`, `std_msgs/msg/String`: the URDF text, once, at sim time 0.
    RobotDescription,
    /// `/tf`, `tf2_msgs/msg/TFMessage`: `world → trunk` and every link from its URDF parent.
    Tf,
    /// `/joint_states`, `sensor_msgs/msg/JointState`: measured angle (rad), speed (rad/s) and
    /// applied torque (N·m) of the 12 joints.
    JointStates,
    /// `/joint_states/planned`, `sensor_msgs/msg/JointState`: planned angle and speed; `effort`
    /// is the feed-forward torque the controller sends with them, NaN when it sends none (open
    /// loop; 12 entries like the other arrays, see `encode.rs`).
    JointStatesPlanned,
    /// `/zmp/measured`, `geometry_msgs/msg/PointStamped` in `world`, m; absent while no foot
    /// touches the ground.
    ZmpMeasured,
    /// `/zmp/planned`, `geometry_msgs/msg/PointStamped` in `world`, m.
    ZmpPlanned,
    /// `/com`, `geometry_msgs/msg/PointStamped` in `world`, m: the whole-body centre of mass,
    /// computed by the recorder from the link poses and the model's link masses.
    Com,
    /// `/contact/l_foot`, `geometry_msgs/msg/WrenchStamped` in the left foot link frame (N, N·m).
    ContactLeft,
    /// `/contact/r_foot`, `geometry_msgs/msg/WrenchStamped` in the right foot link frame.
    ContactRight,
    /// `/viz/zmp`, `sensor_msgs/msg/PointCloud2` in `world`: fields `x y z intensity` (f32); two
    /// points, the measured ZMP first (intensity 0; NaN while no foot touches the ground), then
    /// the planned ZMP (intensity 1). At the viz rate.
    VizZmp,
    /// `/support_polygon/measured`, `geometry_msgs/msg/PolygonStamped` in `world`. At the viz rate.
    SupportPolygonMeasured,
    /// `/support_polygon/planned`, `geometry_msgs/msg/PolygonStamped` in `world`. At the viz rate.
    SupportPolygonPlanned,
    /// `/margin/measured`, `gaitlab_msgs/msg/Margin`, m; absent when the measured margin is.
    MarginMeasured,
    /// `/margin/planned`, `gaitlab_msgs/msg/Margin`, m.
    MarginPlanned,
    /// `/events`, `rcl_interfaces/msg/Log`: phase changes, saturations, falls, notes.
    Events,
    /// `/viz/terrain`, `sensor_msgs/msg/PointCloud2` in `world` (x y z, f32): the ground under
    /// the walk as a grid of points on its surface (2.5 cm apart), once at sim time 0.
    VizTerrain,
    /// `/viz/footholds`, `sensor_msgs/msg/PointCloud2` in `world`: the planned sole outline
    /// of every foothold (points 1 cm apart on each), once at sim time 0.
    VizFootholds,
    /// `/viz/trunk_path`, `sensor_msgs/msg/PointCloud2` in `world`: the planned path of the
    /// trunk's mass centre (the paper's hip, eqs. 7–14) at 50 Hz, once at sim time 0.
    VizTrunkPath,
    /// `/viz/com`, `sensor_msgs/msg/PointCloud2` in `world`: the whole-body centre of mass
    /// (as `/com`), one point. At the viz rate.
    VizCom,
    /// `/viz/contact_forces`, `sensor_msgs/msg/PointCloud2` in `world`: each foot's contact
    /// force as an arrow of points from its centre of pressure, 1 m per 1500 N (none for a
    /// foot carrying under 10 N). At the viz rate.
    VizContactForces,
    /// `/viz/com_path`, `sensor_msgs/msg/PointCloud2` in `world`: the planned path of the
    /// whole-body centre of mass (the plan's joint angles and trunk pose through the model's
    /// forward kinematics) at 50 Hz, once at sim time 0.
    VizComPath,
}

impl Topic {
    /// Number of channels.
    pub const COUNT: usize = 21;

    /// Every channel, in channel-id order.
    pub const ALL: [Topic; Topic::COUNT] = [
        Topic::RobotDescription,
        Topic::Tf,
        Topic::JointStates,
        Topic::JointStatesPlanned,
        Topic::ZmpMeasured,
        Topic::ZmpPlanned,
        Topic::Com,
        Topic::ContactLeft,
        Topic::ContactRight,
        Topic::VizZmp,
        Topic::SupportPolygonMeasured,
        Topic::SupportPolygonPlanned,
        Topic::MarginMeasured,
        Topic::MarginPlanned,
        Topic::Events,
        Topic::VizTerrain,
        Topic::VizFootholds,
        Topic::VizTrunkPath,
        Topic::VizCom,
        Topic::VizContactForces,
        Topic::VizComPath,
    ];

    /// The topic name, e.g. `/joint_states`.
    pub fn name(self) -> &'static str {
        match self {
            Topic::RobotDescription => "/robot_description",
            Topic::Tf => "/tf",
            Topic::JointStates => "/joint_states",
            Topic::JointStatesPlanned => "/joint_states/planned",
            Topic::ZmpMeasured => "/zmp/measured",
            Topic::ZmpPlanned => "/zmp/planned",
            Topic::Com => "/com",
            Topic::ContactLeft => "/contact/l_foot",
            Topic::ContactRight => "/contact/r_foot",
            Topic::VizZmp => "/viz/zmp",
            Topic::SupportPolygonMeasured => "/support_polygon/measured",
            Topic::SupportPolygonPlanned => "/support_polygon/planned",
            Topic::MarginMeasured => "/margin/measured",
            Topic::MarginPlanned => "/margin/planned",
            Topic::Events => "/events",
            Topic::VizTerrain => "/viz/terrain",
            Topic::VizFootholds => "/viz/footholds",
            Topic::VizTrunkPath => "/viz/trunk_path",
            Topic::VizCom => "/viz/com",
            Topic::VizContactForces => "/viz/contact_forces",
            Topic::VizComPath => "/viz/com_path",
        }
    }

    /// The ROS 2 message type, e.g. `sensor_msgs/msg/JointState` (the MCAP schema name).
    pub fn message_type(self) -> &'static str {
        self.def().name
    }

    /// The full `ros2msg` schema text (the definition and all its dependencies).
    pub fn schema_text(self) -> String {
        self.def().schema_text()
    }

    /// Index in [`Topic::ALL`].
    pub(crate) fn index(self) -> usize {
        self as usize
    }

    pub(crate) fn def(self) -> &'static MsgDef {
        match self {
            Topic::RobotDescription => &schemas::STRING,
            Topic::Tf => &schemas::TF_MESSAGE,
            Topic::JointStates | Topic::JointStatesPlanned => &schemas::JOINT_STATE,
            Topic::ZmpMeasured | Topic::ZmpPlanned | Topic::Com => &schemas::POINT_STAMPED,
            Topic::ContactLeft | Topic::ContactRight => &schemas::WRENCH_STAMPED,
            Topic::VizZmp
            | Topic::VizTerrain
            | Topic::VizFootholds
            | Topic::VizTrunkPath
            | Topic::VizCom
            | Topic::VizContactForces
            | Topic::VizComPath => &schemas::POINT_CLOUD2,
            Topic::SupportPolygonMeasured | Topic::SupportPolygonPlanned => {
                &schemas::POLYGON_STAMPED
            }
            Topic::MarginMeasured | Topic::MarginPlanned => &schemas::MARGIN,
            Topic::Events => &schemas::LOG,
        }
    }
}

impl std::fmt::Display for Topic {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn all_lists_every_topic_once_in_index_order() {
        for (i, t) in Topic::ALL.iter().enumerate() {
            assert_eq!(t.index(), i);
        }
        let mut names: Vec<&str> = Topic::ALL.iter().map(|t| t.name()).collect();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), Topic::COUNT);
    }
}
