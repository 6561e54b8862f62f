//! Cross-crate integration tests live in `it/`. This library holds what they share: a reader of
//! gaitlab's MCAP logs written independently of the recorder (its own CDR decoding), so that a
//! test can check the physics on what a user would open in a viewer.

use std::collections::BTreeMap;

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion, Vector3};

/// A little-endian CDR reader (alignment counted after the 4-byte encapsulation header).
struct Cdr<'a> {
    b: &'a [u8],
    p: usize,
}

impl<'a> Cdr<'a> {
    fn new(b: &'a [u8]) -> Cdr<'a> {
        assert_eq!(&b[..4], &[0, 1, 0, 0], "CDR little-endian encapsulation");
        Cdr { b, p: 4 }
    }
    fn take(&mut self, n: usize, align: usize) -> &'a [u8] {
        self.p += (align - (self.p - 4) % align) % align;
        let s = &self.b[self.p..self.p + n];
        self.p += n;
        s
    }
    fn u32(&mut self) -> u32 {
        u32::from_le_bytes(self.take(4, 4).try_into().unwrap())
    }
    fn f64(&mut self) -> f64 {
        f64::from_le_bytes(self.take(8, 8).try_into().unwrap())
    }
    fn string(&mut self) -> String {
        let n = self.u32() as usize;
        let s = self.take(n, 1);
        String::from_utf8(s[..n - 1].to_vec()).unwrap()
    }
    fn v3(&mut self) -> Vector3<f64> {
        Vector3::new(self.f64(), self.f64(), self.f64())
    }
    /// `std_msgs/Header`: the stamp is skipped (the log time is the same), the frame returned.
    fn header(&mut self) -> String {
        self.take(8, 4);
        self.string()
    }
}

/// One logged instant of a run, decoded from `/tf`, `/com` and `/contact/{l,r}_foot`.
#[derive(Debug, Clone)]
pub struct LoggedStep {
    /// Sim time, s.
    pub t: f64,
    /// `world_from_link` by link name, composed from `/tf`.
    pub poses: BTreeMap<String, Isometry3<f64>>,
    /// `/com`, world frame, m.
    pub com: Vector3<f64>,
    /// Ground force on each foot (left, right), world axes, N.
    pub force: [Vector3<f64>; 2],
    /// Ground moment on each foot about its frame origin, world axes, N·m.
    pub moment: [Vector3<f64>; 2],
}

/// Reads the instants of a gaitlab log that carry `/tf`, `/com` and both contact wrenches, in
/// time order. `epoch_ns` is the log's epoch of sim time 0.
pub fn read_steps(bytes: &[u8], epoch_ns: u64) -> Vec<LoggedStep> {
    #[derive(Default)]
    struct Partial {
        tf: Vec<(String, String, Isometry3<f64>)>,
        com: Option<Vector3<f64>>,
        wrench: [Option<(Vector3<f64>, Vector3<f64>)>; 2],
    }
    let mut by_time: BTreeMap<u64, Partial> = BTreeMap::new();
    for m in mcap::MessageStream::new(bytes).unwrap() {
        let m = m.unwrap();
        let topic = m.channel.topic.as_str();
        match topic {
            "/tf" => {
                let mut c = Cdr::new(&m.data);
                let n = c.u32();
                let p = by_time.entry(m.log_time).or_default();
                for _ in 0..n {
                    let parent = c.header();
                    let child = c.string();
                    let t = c.v3();
                    let (x, y, z, w) = (c.f64(), c.f64(), c.f64(), c.f64());
                    let r = UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z));
                    p.tf.push((
                        parent,
                        child,
                        Isometry3::from_parts(Translation3::from(t), r),
                    ));
                }
            }
            "/com" => {
                let mut c = Cdr::new(&m.data);
                c.header();
                by_time.entry(m.log_time).or_default().com = Some(c.v3());
            }
            "/contact/l_foot" | "/contact/r_foot" => {
                let mut c = Cdr::new(&m.data);
                c.header();
                let k = usize::from(topic == "/contact/r_foot");
                let (f, tq) = (c.v3(), c.v3());
                by_time.entry(m.log_time).or_default().wrench[k] = Some((f, tq));
            }
            _ => {}
        }
    }
    let mut out = Vec::with_capacity(by_time.len());
    for (time, p) in by_time {
        let (Some(com), [Some(wl), Some(wr)]) = (p.com, p.wrench) else {
            continue;
        };
        if p.tf.is_empty() {
            continue;
        }
        let mut poses = BTreeMap::new();
        poses.insert("world".to_string(), Isometry3::identity());
        for (parent, child, parent_from_child) in &p.tf {
            let world_from_parent = poses[parent];
            poses.insert(child.clone(), world_from_parent * parent_from_child);
        }
        poses.remove("world");
        let feet = ["l_foot", "r_foot"];
        let w = [wl, wr];
        let rot = |k: usize| poses[feet[k]].rotation;
        let force = [0, 1].map(|k| rot(k) * w[k].0);
        let moment = [0, 1].map(|k| rot(k) * w[k].1);
        out.push(LoggedStep {
            t: (time - epoch_ns) as f64 * 1e-9,
            poses,
            com,
            force,
            moment,
        });
    }
    out
}

/// The `/events` messages of a gaitlab log (`rcl_interfaces/msg/Log`): (log time ns, name,
/// text), in log order.
pub fn read_events(bytes: &[u8]) -> Vec<(u64, String, String)> {
    let mut out = Vec::new();
    for m in mcap::MessageStream::new(bytes).unwrap() {
        let m = m.unwrap();
        if m.channel.topic != "/events" {
            continue;
        }
        let mut c = Cdr::new(&m.data);
        c.take(8, 4); // stamp
        c.take(1, 1); // level
        let name = c.string();
        let msg = c.string();
        out.push((m.log_time, name, msg));
    }
    out
}

/// One `sensor_msgs/msg/JointState` message of a gaitlab log: log time ns, then position,
/// velocity and effort in the logged joint order.
pub type LoggedJointState = (u64, [f64; 12], [f64; 12], [f64; 12]);

/// The messages of the JointState channel `topic` (`/joint_states`, `/joint_states/planned`).
pub fn read_joint_states(bytes: &[u8], topic: &str) -> Vec<LoggedJointState> {
    let mut out = Vec::new();
    for m in mcap::MessageStream::new(bytes).unwrap() {
        let m = m.unwrap();
        if m.channel.topic != topic {
            continue;
        }
        let mut c = Cdr::new(&m.data);
        c.header();
        let names = c.u32();
        for _ in 0..names {
            c.string();
        }
        let mut arrays = [[0.0; 12]; 3];
        for a in &mut arrays {
            assert_eq!(c.u32(), 12, "{topic}: arrays of 12");
            for x in a.iter_mut() {
                *x = c.f64();
            }
        }
        out.push((m.log_time, arrays[0], arrays[1], arrays[2]));
    }
    out
}
