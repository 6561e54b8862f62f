//! `ros2msg` schema texts for every message type gaitlab logs.
//!
//! A schema is the main `.msg` definition followed by every type it depends on, each after a
//! line of 80 `=` and a `MSG: pkg/Type` line (the layout rosbag2 writes and the Foxglove, MCAP
//! Python and Rerun readers parse). Field types are written fully qualified (`std_msgs/Header`)
//! so no reader has to resolve package-relative names. The definitions are the ROS 2 Humble
//! ones, comments and default values dropped; constants are kept where readers show them.

/// One `.msg` definition and the definitions its fields use directly.
#[derive(Debug)]
pub(crate) struct MsgDef {
    /// Full ROS 2 name, `pkg/msg/Type`.
    pub(crate) name: &'static str,
    /// The definition's lines (fields and constants).
    pub(crate) text: &'static str,
    /// Types used by the fields, in the order of first use.
    pub(crate) deps: &'static [&'static MsgDef],
}

impl MsgDef {
    /// The complete schema text: this definition, then every transitive dependency once, in
    /// depth-first order of first use (deterministic).
    pub(crate) fn schema_text(&'static self) -> String {
        let mut order: Vec<&'static MsgDef> = Vec::new();
        collect_deps(self, &mut order);
        let mut out = String::from(self.text);
        for d in order {
            out.push_str(SEPARATOR);
            out.push_str("\nMSG: ");
            out.push_str(&d.name.replacen("/msg/", "/", 1));
            out.push('\n');
            out.push_str(d.text);
        }
        out
    }
}

/// Appends the dependencies of `def` not yet in `order`, depth first.
fn collect_deps(def: &'static MsgDef, order: &mut Vec<&'static MsgDef>) {
    for &dep in def.deps {
        if !order.iter().any(|o| o.name == dep.name) {
            order.push(dep);
            collect_deps(dep, order);
        }
    }
}

/// The line between definitions in a `ros2msg` schema: 80 `=`.
const SEPARATOR: &str =
    "================================================================================";

/// `builtin_interfaces/msg/Time`.
pub(crate) static TIME: MsgDef = MsgDef {
    name: "builtin_interfaces/msg/Time",
    text: "int32 sec\nuint32 nanosec\n",
    deps: &[],
};

/// `std_msgs/msg/Header`.
pub(crate) static HEADER: MsgDef = MsgDef {
    name: "std_msgs/msg/Header",
    text: "builtin_interfaces/Time stamp\nstring frame_id\n",
    deps: &[&TIME],
};

/// `std_msgs/msg/String`.
pub(crate) static STRING: MsgDef = MsgDef {
    name: "std_msgs/msg/String",
    text: "string data\n",
    deps: &[],
};

/// `geometry_msgs/msg/Vector3`.
pub(crate) static VECTOR3: MsgDef = MsgDef {
    name: "geometry_msgs/msg/Vector3",
    text: "float64 x\nfloat64 y\nfloat64 z\n",
    deps: &[],
};

/// `geometry_msgs/msg/Quaternion`.
pub(crate) static QUATERNION: MsgDef = MsgDef {
    name: "geometry_msgs/msg/Quaternion",
    text: "float64 x\nfloat64 y\nfloat64 z\nfloat64 w\n",
    deps: &[],
};

/// `geometry_msgs/msg/Transform`.
pub(crate) static TRANSFORM: MsgDef = MsgDef {
    name: "geometry_msgs/msg/Transform",
    text: "geometry_msgs/Vector3 translation\ngeometry_msgs/Quaternion rotation\n",
    deps: &[&VECTOR3, &QUATERNION],
};

/// `geometry_msgs/msg/TransformStamped`.
pub(crate) static TRANSFORM_STAMPED: MsgDef = MsgDef {
    name: "geometry_msgs/msg/TransformStamped",
    text: "std_msgs/Header header\nstring child_frame_id\ngeometry_msgs/Transform transform\n",
    deps: &[&HEADER, &TRANSFORM],
};

/// `tf2_msgs/msg/TFMessage`.
pub(crate) static TF_MESSAGE: MsgDef = MsgDef {
    name: "tf2_msgs/msg/TFMessage",
    text: "geometry_msgs/TransformStamped[] transforms\n",
    deps: &[&TRANSFORM_STAMPED],
};

/// `sensor_msgs/msg/JointState`.
pub(crate) static JOINT_STATE: MsgDef = MsgDef {
    name: "sensor_msgs/msg/JointState",
    text: "std_msgs/Header header\nstring[] name\nfloat64[] position\nfloat64[] velocity\nfloat64[] effort\n",
    deps: &[&HEADER],
};

/// `geometry_msgs/msg/Point`.
pub(crate) static POINT: MsgDef = MsgDef {
    name: "geometry_msgs/msg/Point",
    text: "float64 x\nfloat64 y\nfloat64 z\n",
    deps: &[],
};

/// `geometry_msgs/msg/PointStamped`.
pub(crate) static POINT_STAMPED: MsgDef = MsgDef {
    name: "geometry_msgs/msg/PointStamped",
    text: "std_msgs/Header header\ngeometry_msgs/Point point\n",
    deps: &[&HEADER, &POINT],
};

/// `geometry_msgs/msg/Wrench`.
pub(crate) static WRENCH: MsgDef = MsgDef {
    name: "geometry_msgs/msg/Wrench",
    text: "geometry_msgs/Vector3 force\ngeometry_msgs/Vector3 torque\n",
    deps: &[&VECTOR3],
};

/// `geometry_msgs/msg/WrenchStamped`.
pub(crate) static WRENCH_STAMPED: MsgDef = MsgDef {
    name: "geometry_msgs/msg/WrenchStamped",
    text: "std_msgs/Header header\ngeometry_msgs/Wrench wrench\n",
    deps: &[&HEADER, &WRENCH],
};

/// `sensor_msgs/msg/PointField`, with its datatype constants.
pub(crate) static POINT_FIELD: MsgDef = MsgDef {
    name: "sensor_msgs/msg/PointField",
    text: "uint8 INT8=1\nuint8 UINT8=2\nuint8 INT16=3\nuint8 UINT16=4\nuint8 INT32=5\n\
           uint8 UINT32=6\nuint8 FLOAT32=7\nuint8 FLOAT64=8\n\
           string name\nuint32 offset\nuint8 datatype\nuint32 count\n",
    deps: &[],
};

/// `sensor_msgs/msg/PointCloud2`.
pub(crate) static POINT_CLOUD2: MsgDef = MsgDef {
    name: "sensor_msgs/msg/PointCloud2",
    text: "std_msgs/Header header\nuint32 height\nuint32 width\n\
           sensor_msgs/PointField[] fields\nbool is_bigendian\nuint32 point_step\n\
           uint32 row_step\nuint8[] data\nbool is_dense\n",
    deps: &[&HEADER, &POINT_FIELD],
};

/// `geometry_msgs/msg/Point32`.
pub(crate) static POINT32: MsgDef = MsgDef {
    name: "geometry_msgs/msg/Point32",
    text: "float32 x\nfloat32 y\nfloat32 z\n",
    deps: &[],
};

/// `geometry_msgs/msg/Polygon`.
pub(crate) static POLYGON: MsgDef = MsgDef {
    name: "geometry_msgs/msg/Polygon",
    text: "geometry_msgs/Point32[] points\n",
    deps: &[&POINT32],
};

/// `geometry_msgs/msg/PolygonStamped`.
pub(crate) static POLYGON_STAMPED: MsgDef = MsgDef {
    name: "geometry_msgs/msg/PolygonStamped",
    text: "std_msgs/Header header\ngeometry_msgs/Polygon polygon\n",
    deps: &[&HEADER, &POLYGON],
};

/// `gaitlab_msgs/msg/Margin`: a stability margin with its time stamp.
pub(crate) static MARGIN: MsgDef = MsgDef {
    name: "gaitlab_msgs/msg/Margin",
    text: "# Stability margin: distance from the ZMP to the nearest edge of the support polygon,\n\
           # m, positive when the ZMP is inside the polygon.\n\
           std_msgs/Header header\nfloat64 margin\n",
    deps: &[&HEADER],
};

/// `rcl_interfaces/msg/Log`, with its severity constants.
pub(crate) static LOG: MsgDef = MsgDef {
    name: "rcl_interfaces/msg/Log",
    text: "uint8 DEBUG=10\nuint8 INFO=20\nuint8 WARN=30\nuint8 ERROR=40\nuint8 FATAL=50\n\
           builtin_interfaces/Time stamp\nuint8 level\nstring name\nstring msg\nstring file\n\
           string function\nuint32 line\n",
    deps: &[&TIME],
};

#[cfg(test)]
mod tests {
    use super::*;

    static ALL: [&MsgDef; 9] = [
        &STRING,
        &TF_MESSAGE,
        &JOINT_STATE,
        &POINT_STAMPED,
        &WRENCH_STAMPED,
        &POINT_CLOUD2,
        &POLYGON_STAMPED,
        &MARGIN,
        &LOG,
    ];

    /// Every non-primitive field type of every section must have its own `MSG:` section.
    #[test]
    fn every_schema_carries_all_its_dependencies() {
        const PRIMITIVES: [&str; 9] = [
            "bool", "uint8", "int32", "uint32", "float32", "float64", "string", "byte", "int8",
        ];
        for def in ALL {
            let text = def.schema_text();
            let defined: Vec<&str> = text
                .lines()
                .filter_map(|l| l.strip_prefix("MSG: "))
                .collect();
            for line in text.lines() {
                let line = line.trim();
                if line.is_empty() || line.starts_with('#') || line.starts_with("MSG: ") {
                    continue;
                }
                if line.starts_with("=====") {
                    assert_eq!(line.len(), 80, "{}: separator length", def.name);
                    continue;
                }
                let ty = line
                    .split_whitespace()
                    .next()
                    .unwrap()
                    .trim_end_matches("[]");
                if PRIMITIVES.contains(&ty) {
                    continue;
                }
                assert!(
                    defined.contains(&ty),
                    "{}: {ty} used but not defined in\n{text}",
                    def.name
                );
            }
            let mut sorted = defined.clone();
            sorted.sort_unstable();
            sorted.dedup();
            assert_eq!(
                sorted.len(),
                defined.len(),
                "{}: a dependency is repeated",
                def.name
            );
        }
    }

    #[test]
    fn joint_state_schema_is_the_documented_text() {
        let want = "std_msgs/Header header\nstring[] name\nfloat64[] position\nfloat64[] velocity\n\
                    float64[] effort\n\
                    ================================================================================\n\
                    MSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n\
                    ================================================================================\n\
                    MSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n";
        assert_eq!(JOINT_STATE.schema_text(), want);
    }
}
