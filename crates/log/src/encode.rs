//! CDR encoders, one per logged message type, into a reused [`CdrWriter`].

use model::{JOINT_NAMES, NUM_JOINTS};
use nalgebra::{Isometry3, Vector3};

use super::cdr::{CdrWriter, Stamp};

/// Frame id of the fixed world frame (the parent of the trunk in `/tf`).
pub(crate) const WORLD_FRAME: &str = "world";

/// `sensor_msgs/msg/PointField` datatype `FLOAT32`.
const POINT_FIELD_FLOAT32: u8 = 7;

/// Bytes per point of `/viz/zmp`: x, y, z, intensity as f32.
const CLOUD_POINT_STEP: u32 = 16;

/// `std_msgs/msg/String`.
pub(crate) fn string(c: &mut CdrWriter, data: &str) {
    c.begin();
    c.string(data);
}

/// `tf2_msgs/msg/TFMessage` with one transform per link: the root from `world`, every other
/// link from its parent, `parent_from_child = world_from_parent⁻¹ · world_from_child`.
#[cfg(test)]
pub(crate) fn tf(
    c: &mut CdrWriter,
    stamp: Stamp,
    names: &[String],
    parents: &[Option<usize>],
    world_from_link: &[Isometry3<f64>],
) {
    c.begin();
    c.seq_len(names.len());
    for (li, name) in names.iter().enumerate() {
        let (frame, parent_from_child) = match parents[li] {
            Some(p) => (
                names[p].as_str(),
                world_from_link[p].inv_mul(&world_from_link[li]),
            ),
            None => (WORLD_FRAME, world_from_link[li]),
        };
        c.header(stamp, frame);
        c.string(name);
        let t = parent_from_child.translation.vector;
        let q = parent_from_child.rotation.coords; // x, y, z, w
        for x in [t.x, t.y, t.z, q.x, q.y, q.z, q.w] {
            c.f64(x);
        }
    }
}

/// A message of fixed layout (the same strings and sequence lengths every time, such as `/tf`
/// of one robot or its joint states), encoded once with zeros and refilled in place: the bytes
/// are those of encoding it afresh (test `a_refilled_layout_is_the_fresh_encoding`), without
/// re-encoding its strings every tick.
#[derive(Debug, Default)]
pub(crate) struct Layout {
    bytes: Vec<u8>,
    /// Byte offset of each stamp.
    stamps: Vec<usize>,
    /// Byte offset of each run of back-to-back `float64`s.
    runs: Vec<usize>,
}

/// Offset of the value just written (`n` bytes).
fn last(c: &CdrWriter, n: usize) -> usize {
    c.len() - n
}

impl Layout {
    /// The layout of [`tf`] for links `names` with parents `parents`.
    pub(crate) fn tf(names: &[String], parents: &[Option<usize>]) -> Layout {
        let mut c = CdrWriter::default();
        let mut l = Layout::default();
        c.begin();
        c.seq_len(names.len());
        for (li, name) in names.iter().enumerate() {
            let frame = parents[li].map_or(WORLD_FRAME, |p| names[p].as_str());
            c.stamp(Stamp { sec: 0, nanosec: 0 });
            l.stamps.push(last(&c, 8));
            c.string(frame);
            c.string(name);
            c.f64(0.0);
            l.runs.push(last(&c, 8));
            for _ in 0..6 {
                c.f64(0.0);
            }
        }
        l.bytes = c.bytes().to_vec();
        l
    }

    /// The layout of [`joint_state`].
    pub(crate) fn joint_state() -> Layout {
        let mut c = CdrWriter::default();
        let mut l = Layout::default();
        c.begin();
        c.stamp(Stamp { sec: 0, nanosec: 0 });
        l.stamps.push(last(&c, 8));
        c.string("");
        c.seq_len(JOINT_NAMES.len());
        for n in JOINT_NAMES {
            c.string(n);
        }
        for _ in 0..3 {
            c.seq_len(NUM_JOINTS);
            c.f64(0.0);
            l.runs.push(last(&c, 8));
            for _ in 1..NUM_JOINTS {
                c.f64(0.0);
            }
        }
        l.bytes = c.bytes().to_vec();
        l
    }
}

/// [`tf`] through its [`Layout::tf`].
pub(crate) fn tf_in(
    c: &mut CdrWriter,
    l: &Layout,
    stamp: Stamp,
    parents: &[Option<usize>],
    world_from_link: &[Isometry3<f64>],
) {
    c.load(&l.bytes);
    for (li, (&at, &run)) in l.stamps.iter().zip(&l.runs).enumerate() {
        let parent_from_child = match parents[li] {
            Some(p) => world_from_link[p].inv_mul(&world_from_link[li]),
            None => world_from_link[li],
        };
        let t = parent_from_child.translation.vector;
        let q = parent_from_child.rotation.coords; // x, y, z, w
        c.put_stamp(at, stamp);
        c.put_f64s(run, &[t.x, t.y, t.z, q.x, q.y, q.z, q.w]);
    }
}

/// [`joint_state`] through its [`Layout::joint_state`].
pub(crate) fn joint_state_in(
    c: &mut CdrWriter,
    l: &Layout,
    stamp: Stamp,
    position: &[f64; NUM_JOINTS],
    velocity: &[f64; NUM_JOINTS],
    effort: Option<&[f64; NUM_JOINTS]>,
) {
    c.load(&l.bytes);
    c.put_stamp(l.stamps[0], stamp);
    c.put_f64s(l.runs[0], position);
    c.put_f64s(l.runs[1], velocity);
    c.put_f64s(l.runs[2], effort.unwrap_or(&[f64::NAN; NUM_JOINTS]));
}

/// `sensor_msgs/msg/JointState` for the 12 joints; `effort` all NaN when `None` (readers
/// expect the three arrays to be as long as `name`).
#[cfg(test)]
pub(crate) fn joint_state(
    c: &mut CdrWriter,
    stamp: Stamp,
    position: &[f64; NUM_JOINTS],
    velocity: &[f64; NUM_JOINTS],
    effort: Option<&[f64; NUM_JOINTS]>,
) {
    c.begin();
    c.header(stamp, "");
    c.seq_len(JOINT_NAMES.len());
    for n in JOINT_NAMES {
        c.string(n);
    }
    c.f64_seq(position);
    c.f64_seq(velocity);
    // No effort: NaN in each of the 12 entries. ROS also allows an empty array for "not
    // available", but readers index `effort[i]` next to `position[i]` and the shared MCAP
    // checker requires all arrays 12 long (an empty one made it fail with an index error);
    // NaN gives a gap in a plot instead.
    c.f64_seq(effort.unwrap_or(&[f64::NAN; NUM_JOINTS]));
}

/// `geometry_msgs/msg/PointStamped`.
pub(crate) fn point_stamped(c: &mut CdrWriter, stamp: Stamp, frame: &str, p: &Vector3<f64>) {
    c.begin();
    c.header(stamp, frame);
    c.f64(p.x);
    c.f64(p.y);
    c.f64(p.z);
}

/// `geometry_msgs/msg/WrenchStamped`.
pub(crate) fn wrench_stamped(
    c: &mut CdrWriter,
    stamp: Stamp,
    frame: &str,
    force: &Vector3<f64>,
    torque: &Vector3<f64>,
) {
    c.begin();
    c.header(stamp, frame);
    for v in [force, torque] {
        c.f64(v.x);
        c.f64(v.y);
        c.f64(v.z);
    }
}

/// `sensor_msgs/msg/PointCloud2` of the ZMPs in `world`: fields x, y, z, intensity (f32); two
/// points, always in this order: the measured ZMP (intensity 0; NaN coordinates while no foot
/// touches the ground, so not drawn) and the planned one (intensity 1). A fixed order lets a
/// viewer style each point by its index (the Rerun blueprint colours and sizes them).
pub(crate) fn zmp_cloud(
    c: &mut CdrWriter,
    stamp: Stamp,
    measured: Option<&Vector3<f64>>,
    planned: &Vector3<f64>,
) {
    const WIDTH: u32 = 2;
    c.begin();
    c.header(stamp, WORLD_FRAME);
    c.u32(1); // height
    c.u32(WIDTH);
    c.seq_len(4);
    for (i, name) in ["x", "y", "z", "intensity"].into_iter().enumerate() {
        c.string(name);
        c.u32(4 * i as u32); // offset
        c.u8(POINT_FIELD_FLOAT32);
        c.u32(1); // count
    }
    c.bool(false); // is_bigendian
    c.u32(CLOUD_POINT_STEP);
    c.u32(CLOUD_POINT_STEP * WIDTH); // row_step
    c.u32(CLOUD_POINT_STEP * WIDTH); // data length
    let m = measured.map_or([f32::NAN; 3], |m| [m.x as f32, m.y as f32, m.z as f32]);
    let p = [planned.x as f32, planned.y as f32, planned.z as f32];
    for (xyz, intensity) in [(m, 0.0), (p, 1.0)] {
        for x in xyz.into_iter().chain([intensity]) {
            c.blob_f32(x);
        }
    }
    // is_dense is false when a point is invalid (NaN), as PointCloud2 defines it.
    c.bool(measured.is_some());
}

/// `sensor_msgs/msg/PointCloud2` of `points` in `world`: fields x, y, z (f32), one row.
pub(crate) fn point_cloud(c: &mut CdrWriter, stamp: Stamp, points: &[[f32; 3]]) {
    const STEP: u32 = 12;
    c.begin();
    c.header(stamp, WORLD_FRAME);
    c.u32(1); // height
    c.u32(points.len() as u32);
    c.seq_len(3);
    for (i, name) in ["x", "y", "z"].into_iter().enumerate() {
        c.string(name);
        c.u32(4 * i as u32); // offset
        c.u8(POINT_FIELD_FLOAT32);
        c.u32(1); // count
    }
    c.bool(false); // is_bigendian
    c.u32(STEP);
    c.u32(STEP * points.len() as u32); // row_step
    c.u32(STEP * points.len() as u32); // data length
    for p in points {
        for x in p {
            c.blob_f32(*x);
        }
    }
    c.bool(true); // is_dense: every point valid
}

/// `geometry_msgs/msg/PolygonStamped` in `world`, every vertex at height `z`.
pub(crate) fn polygon_stamped(c: &mut CdrWriter, stamp: Stamp, vertices: &[[f64; 2]], z: f64) {
    c.begin();
    c.header(stamp, WORLD_FRAME);
    c.seq_len(vertices.len());
    for v in vertices {
        c.f32(v[0] as f32);
        c.f32(v[1] as f32);
        c.f32(z as f32);
    }
}

/// `gaitlab_msgs/msg/Margin`.
pub(crate) fn margin(c: &mut CdrWriter, stamp: Stamp, margin: f64) {
    c.begin();
    c.header(stamp, "");
    c.f64(margin);
}

/// `rcl_interfaces/msg/Log` severity levels.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Level {
    /// `INFO = 20`.
    Info = 20,
    /// `WARN = 30`.
    Warn = 30,
    /// `ERROR = 40`.
    Error = 40,
}

/// `rcl_interfaces/msg/Log` from the logger `name` with the text `msg`.
pub(crate) fn log(c: &mut CdrWriter, stamp: Stamp, level: Level, name: &str, msg: &str) {
    c.begin();
    c.stamp(stamp);
    c.u8(level as u8);
    c.string(name);
    c.string(msg);
    c.string(""); // file
    c.string(""); // function
    c.u32(0); // line
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Translation3, UnitQuaternion};

    /// The refilled layouts give exactly the bytes of the fresh encoders, for any values.
    #[test]
    fn a_refilled_layout_is_the_fresh_encoding() {
        let names: Vec<String> = ["trunk", "l_hip", "l_knee", "r_hip", "r_foot_link"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        let parents = [None, Some(0), Some(1), Some(0), Some(3)];
        let tf_layout = Layout::tf(&names, &parents);
        let js_layout = Layout::joint_state();
        let (mut fresh, mut refilled) = (CdrWriter::default(), CdrWriter::default());
        for k in 0..5 {
            let x = k as f64;
            let stamp = Stamp {
                sec: 1_700_000_000 + k,
                nanosec: 123_456_789 * k as u32 % 1_000_000_000,
            };
            let poses: Vec<Isometry3<f64>> = (0..names.len())
                .map(|i| {
                    let a = x + i as f64;
                    Isometry3::from_parts(
                        Translation3::new(0.1 * a, -0.3 * a.sin(), 0.7 + a.cos()),
                        UnitQuaternion::from_euler_angles(0.2 * a, -0.1 * a, 0.05 * a * a),
                    )
                })
                .collect();
            tf(&mut fresh, stamp, &names, &parents, &poses);
            tf_in(&mut refilled, &tf_layout, stamp, &parents, &poses);
            assert_eq!(fresh.bytes(), refilled.bytes(), "tf, sample {k}");
            let q: [f64; NUM_JOINTS] = std::array::from_fn(|i| (x + i as f64).sin());
            let qd: [f64; NUM_JOINTS] = std::array::from_fn(|i| (x * i as f64).cos());
            let tau: [f64; NUM_JOINTS] = std::array::from_fn(|i| 100.0 * x - i as f64);
            for effort in [Some(&tau), None] {
                joint_state(&mut fresh, stamp, &q, &qd, effort);
                joint_state_in(&mut refilled, &js_layout, stamp, &q, &qd, effort);
                assert_eq!(fresh.bytes(), refilled.bytes(), "joint state, sample {k}");
            }
        }
    }
}
