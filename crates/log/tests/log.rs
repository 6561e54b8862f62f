//! The MCAP recorder: a synthetic 2 s log of the default biped read back with the `mcap` crate
//! and decoded by a hand-written CDR reader that shares no code with the encoder.

use std::collections::BTreeMap;
use std::f64::consts::TAU;
use std::io::{Cursor, Seek, SeekFrom, Write};
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};

use gaitlab_log::{
    DEFAULT_EPOCH_OFFSET_NS, LogCompression, LogError, LogEvent, LogTick, Recorder,
    RecorderOptions, SupportPhase, Topic,
};
use model::{JOINT_NAMES, NUM_JOINTS, RobotModel, Side};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

/// Control rate of the synthetic log, Hz.
const RATE_HZ: f64 = 1000.0;
/// Ticks in the synthetic log (2 s).
const TICKS: usize = 2000;
/// Ticks `NO_CONTACT.0 .. NO_CONTACT.1` have no measured ZMP and no measured margin.
const NO_CONTACT: (usize, usize) = (500, 600);
/// The tick whose messages are decoded (a multiple of the 100 Hz viz period).
const PROBE: usize = 1230;

/// One tick of owned synthetic data: the default biped swinging its joints sinusoidally while
/// its trunk moves forward, link poses from the model's forward kinematics.
struct Sample {
    t: f64,
    poses: Vec<Isometry3<f64>>,
    q: [f64; NUM_JOINTS],
    qd: [f64; NUM_JOINTS],
    tau: [f64; NUM_JOINTS],
    q_planned: [f64; NUM_JOINTS],
    qd_planned: [f64; NUM_JOINTS],
    zmp_measured: Option<Vector3<f64>>,
    zmp_planned: Vector3<f64>,
    wrench: [(Vector3<f64>, Vector3<f64>); 2],
    poly_measured: Vec<[f64; 2]>,
    poly_planned: Vec<[f64; 2]>,
    margin_measured: Option<f64>,
    margin_planned: f64,
}

impl Sample {
    fn new(model: &RobotModel, k: usize) -> Sample {
        let t = k as f64 / RATE_HZ;
        let w = TAU * 0.8;
        let mut q = [0.0; NUM_JOINTS];
        let mut qd = [0.0; NUM_JOINTS];
        let mut q_planned = [0.0; NUM_JOINTS];
        let mut qd_planned = [0.0; NUM_JOINTS];
        let mut tau = [0.0; NUM_JOINTS];
        for i in 0..NUM_JOINTS {
            let phase = i as f64 * 0.7;
            let (amp, bias) = if JOINT_NAMES[i].ends_with("knee") {
                (0.3, 0.6)
            } else {
                (0.2, 0.0)
            };
            q_planned[i] = bias + amp * (w * t + phase).sin();
            qd_planned[i] = amp * w * (w * t + phase).cos();
            q[i] = q_planned[i] + 0.01 * (3.0 * w * t + phase).sin();
            qd[i] = qd_planned[i] + 0.03 * w * (3.0 * w * t + phase).cos();
            tau[i] = 40.0 * (w * t + phase + 0.3).sin() + i as f64;
        }
        let world_from_trunk = Isometry3::from_parts(
            Translation3::new(0.3 * t, 0.02 * (w * t).sin(), 0.72),
            UnitQuaternion::from_euler_angles(0.01 * (w * t).cos(), 0.05 * (w * t).sin(), 0.02 * t),
        );
        let poses = model.forward_kinematics(&world_from_trunk, &q);
        let sole = |side: Side, dx: f64| -> Vec<[f64; 2]> {
            let foot = poses[model.feet[side.index()]].translation.vector;
            let s = model.soles[side.index()];
            [
                (-s.l_ab, -s.half_width),
                (s.l_af, -s.half_width),
                (s.l_af, s.half_width),
                (-s.l_ab, s.half_width),
            ]
            .iter()
            .map(|&(x, y)| [foot.x + x + dx, foot.y + y + s.y_center])
            .collect()
        };
        let contact = !(NO_CONTACT.0..NO_CONTACT.1).contains(&k);
        let zmp_planned = Vector3::new(0.3 * t + 0.01, 0.05 * (w * t).sin(), 0.0);
        Sample {
            t,
            q,
            qd,
            tau,
            q_planned,
            qd_planned,
            zmp_measured: contact
                .then(|| zmp_planned + Vector3::new(0.004 * (5.0 * t).sin(), -0.003, 0.0)),
            zmp_planned,
            wrench: [
                (
                    Vector3::new(3.0 * t, -1.0, 400.0 + 50.0 * (w * t).sin()),
                    Vector3::new(0.5, -2.0 * t, 0.1),
                ),
                (
                    Vector3::new(-2.0, 1.5 * t, 397.0 - 50.0 * (w * t).sin()),
                    Vector3::new(-0.4, 1.0, 3.0 * t),
                ),
            ],
            poly_measured: if contact {
                sole(Side::Left, 0.0)
            } else {
                Vec::new()
            },
            poly_planned: sole(Side::Right, 0.001),
            margin_measured: contact.then(|| 0.04 + 0.01 * (w * t).cos()),
            margin_planned: 0.05 - 0.02 * t,
            poses,
        }
    }

    fn tick(&self) -> LogTick<'_> {
        LogTick {
            t: self.t,
            world_from_link: &self.poses,
            q: &self.q,
            qd: &self.qd,
            tau: &self.tau,
            q_planned: &self.q_planned,
            qd_planned: &self.qd_planned,
            tau_planned: None,
            zmp_measured: self.zmp_measured,
            zmp_planned: self.zmp_planned,
            foot_wrench_in_foot: self.wrench,
            support_polygon_measured: &self.poly_measured,
            support_polygon_planned: &self.poly_planned,
            margin_measured: self.margin_measured,
            margin_planned: self.margin_planned,
        }
    }
}

/// Events of the synthetic log, by tick (written after that tick, at its time).
fn events() -> Vec<(usize, LogEvent)> {
    vec![
        (
            0,
            LogEvent::Phase {
                step: 0,
                phase: SupportPhase::Double,
            },
        ),
        (
            400,
            LogEvent::Phase {
                step: 0,
                phase: SupportPhase::Single {
                    support: Side::Left,
                },
            },
        ),
        (
            1000,
            LogEvent::Saturation {
                joint: 3,
                torque: 180.5,
            },
        ),
        (1500, LogEvent::Info("synthetic log".to_string())),
    ]
}

/// Tick of the fall event, which is written after the last tick (as a run that recognises a
/// fall late does) but stamped with this earlier tick's time.
const FALL_TICK: usize = 1990;

fn fall() -> LogEvent {
    LogEvent::Fall {
        reason: "trunk below 0.4 m".to_string(),
    }
}

/// Writes the synthetic log into `writer`.
fn write_log<W: Write + Seek + Send + 'static>(
    model: &RobotModel,
    opts: RecorderOptions,
    writer: W,
) -> W {
    let mut rec = Recorder::new(writer, model, opts).unwrap();
    // what a run attaches: its scenario and a few facts
    rec.attach(
        0.0,
        "scenario.toml",
        "application/toml",
        b"name = \"synthetic\"\n",
    )
    .unwrap();
    let facts = BTreeMap::from([("scenario".to_string(), "synthetic".to_string())]);
    rec.metadata("gaitlab", &facts).unwrap();
    for (topic, points) in scene() {
        rec.scene(topic, &points).unwrap();
    }
    let evs = events();
    for k in 0..TICKS {
        let s = Sample::new(model, k);
        rec.tick(&s.tick()).unwrap();
        for (_, ev) in evs.iter().filter(|(at, _)| *at == k) {
            rec.event(s.t, ev).unwrap();
        }
    }
    rec.event(FALL_TICK as f64 / RATE_HZ, &fall()).unwrap();
    assert_eq!(rec.ticks(), TICKS as u64);
    rec.finish().unwrap()
}

/// The static scene the synthetic log carries: a few points per scene topic.
fn scene() -> [(Topic, Vec<[f64; 3]>); 4] {
    [
        (
            Topic::VizTerrain,
            vec![[0.0, -0.2, 0.0], [0.025, -0.2, 0.0], [0.05, -0.2, 0.16]],
        ),
        (Topic::VizFootholds, vec![[0.1, 0.1, 0.0], [0.2, 0.1, 0.0]]),
        (
            Topic::VizTrunkPath,
            vec![[0.0, 0.0, 0.83], [0.02, 0.01, 0.825]],
        ),
        (Topic::VizComPath, vec![[0.01, 0.0, 0.75]]),
    ]
}

fn synthetic(opts: RecorderOptions) -> Vec<u8> {
    write_log(&RobotModel::default_biped(), opts, Cursor::new(Vec::new())).into_inner()
}

fn epoch_ns(k: usize) -> u64 {
    DEFAULT_EPOCH_OFFSET_NS + k as u64 * 1_000_000
}

// ---------------------------------------------------------------------------------------------
// An independent little-endian CDR reader (alignment counted after the 4-byte encapsulation).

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
        while (self.p - 4) % align != 0 {
            assert_eq!(self.b[self.p], 0, "padding must be zero");
            self.p += 1;
        }
        let s = &self.b[self.p..self.p + n];
        self.p += n;
        s
    }
    fn u8(&mut self) -> u8 {
        self.take(1, 1)[0]
    }
    fn boolean(&mut self) -> bool {
        match self.u8() {
            0 => false,
            1 => true,
            x => panic!("bool byte {x}"),
        }
    }
    fn u32(&mut self) -> u32 {
        u32::from_le_bytes(self.take(4, 4).try_into().unwrap())
    }
    fn i32(&mut self) -> i32 {
        i32::from_le_bytes(self.take(4, 4).try_into().unwrap())
    }
    fn f32(&mut self) -> f32 {
        f32::from_le_bytes(self.take(4, 4).try_into().unwrap())
    }
    fn f64(&mut self) -> f64 {
        f64::from_le_bytes(self.take(8, 8).try_into().unwrap())
    }
    fn string(&mut self) -> String {
        let n = self.u32() as usize;
        let s = self.take(n, 1);
        assert_eq!(s[n - 1], 0, "string NUL");
        String::from_utf8(s[..n - 1].to_vec()).unwrap()
    }
    fn f64s(&mut self) -> Vec<f64> {
        let n = self.u32();
        (0..n).map(|_| self.f64()).collect()
    }
    fn v3(&mut self) -> Vector3<f64> {
        Vector3::new(self.f64(), self.f64(), self.f64())
    }
    /// `builtin_interfaces/Time` as epoch ns.
    fn time(&mut self) -> u64 {
        let sec = self.i32();
        let nanosec = self.u32();
        assert!(nanosec < 1_000_000_000);
        sec as u64 * 1_000_000_000 + u64::from(nanosec)
    }
    /// `std_msgs/Header`.
    fn header(&mut self) -> (u64, String) {
        (self.time(), self.string())
    }
    fn done(&self) {
        assert_eq!(self.p, self.b.len(), "message fully consumed");
    }
}

/// Every message of a log, grouped by topic: (log_time, publish_time, sequence, data).
type ByTopic = BTreeMap<String, Vec<(u64, u64, u32, Vec<u8>)>>;

fn by_topic(bytes: &[u8]) -> ByTopic {
    let mut out = ByTopic::new();
    for m in mcap::MessageStream::new(bytes).unwrap() {
        let m = m.unwrap();
        out.entry(m.channel.topic.clone()).or_default().push((
            m.log_time,
            m.publish_time,
            m.sequence,
            m.data.into_owned(),
        ));
    }
    out
}

/// The message of `topic` at tick `k`.
fn at(all: &ByTopic, topic: Topic, k: usize) -> &[u8] {
    let msgs = &all[topic.name()];
    let found: Vec<_> = msgs.iter().filter(|m| m.0 == epoch_ns(k)).collect();
    assert_eq!(found.len(), 1, "{topic} at tick {k}");
    &found[0].3
}

fn assert_close(a: f64, b: f64, tol: f64, what: &str) {
    assert!((a - b).abs() <= tol, "{what}: {a} vs {b}");
}

// ---------------------------------------------------------------------------------------------

#[test]
fn summary_has_every_channel_with_the_expected_message_counts() {
    let bytes = synthetic(RecorderOptions::default());
    let summary = mcap::Summary::read(&bytes)
        .unwrap()
        .expect("summary section");
    let stats = summary.stats.as_ref().unwrap();
    assert_eq!(summary.channels.len(), Topic::COUNT);
    assert_eq!(stats.channel_count as usize, Topic::COUNT);
    assert_eq!(summary.schemas.len(), 9, "9 distinct message types");
    assert!(!summary.chunk_indexes.is_empty());
    assert!(summary.chunk_indexes.iter().all(|c| c.compression == "lz4"));
    assert!(
        summary
            .chunk_indexes
            .iter()
            .all(|c| c.uncompressed_size <= (1 << 20) + 4096)
    );

    let measured = TICKS - (NO_CONTACT.1 - NO_CONTACT.0);
    let viz = TICKS / 10; // 100 Hz of a 1 kHz log
    let expected: BTreeMap<&str, usize> = Topic::ALL
        .iter()
        .map(|&t| {
            let n = match t {
                Topic::RobotDescription => 1,
                Topic::ZmpMeasured | Topic::MarginMeasured => measured,
                Topic::VizZmp
                | Topic::SupportPolygonMeasured
                | Topic::SupportPolygonPlanned
                | Topic::VizCom
                | Topic::VizContactForces => viz,
                Topic::VizTerrain
                | Topic::VizFootholds
                | Topic::VizTrunkPath
                | Topic::VizComPath => 1,
                Topic::Events => events().len() + 1,
                _ => TICKS,
            };
            (t.name(), n)
        })
        .collect();
    let mut got = BTreeMap::new();
    for (id, ch) in &summary.channels {
        let schema = ch.schema.as_ref().unwrap();
        let topic = Topic::ALL
            .iter()
            .find(|t| t.name() == ch.topic)
            .expect("a known topic");
        assert_eq!(schema.name, topic.message_type());
        assert_eq!(schema.encoding, "ros2msg");
        assert_eq!(ch.message_encoding, "cdr");
        assert_eq!(&schema.data[..], topic.schema_text().as_bytes());
        got.insert(ch.topic.as_str(), stats.channel_message_counts[id] as usize);
    }
    assert_eq!(got, expected);
    assert_eq!(
        stats.message_count as usize,
        expected.values().sum::<usize>()
    );
    assert_eq!(stats.message_start_time, DEFAULT_EPOCH_OFFSET_NS);
    assert_eq!(stats.message_end_time, epoch_ns(TICKS - 1));

    // Stream order: per channel, times non-decreasing, publish = log time, sequences 0, 1, 2...
    for (topic, msgs) in by_topic(&bytes) {
        assert_eq!(msgs.len(), expected[topic.as_str()], "{topic}");
        for (i, m) in msgs.iter().enumerate() {
            assert_eq!(m.0, m.1, "{topic}: publish_time = log_time");
            assert_eq!(m.2 as usize, i, "{topic}: sequence");
            if i > 0 {
                assert!(m.0 >= msgs[i - 1].0, "{topic}: time order");
            }
        }
    }
}

#[test]
fn jointstate_schema_is_the_ros2_definition_with_dependencies() {
    let text = Topic::JointStates.schema_text();
    let sep = "=".repeat(80);
    assert_eq!(
        text,
        format!(
            "std_msgs/Header header\nstring[] name\nfloat64[] position\nfloat64[] velocity\nfloat64[] effort\n\
             {sep}\nMSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n\
             {sep}\nMSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n"
        )
    );
    assert!(
        Topic::VizZmp
            .schema_text()
            .contains("MSG: sensor_msgs/PointField\n")
    );
    assert!(
        Topic::Tf
            .schema_text()
            .contains("MSG: geometry_msgs/Quaternion\n")
    );
}

#[test]
fn one_message_of_each_channel_decodes_to_the_logged_values() {
    let model = RobotModel::default_biped();
    let all = by_topic(&synthetic(RecorderOptions::default()));
    let s = Sample::new(&model, PROBE);
    let stamp = epoch_ns(PROBE);
    let mut decoded = 0;

    // /robot_description
    let mut c = Cdr::new(&all[Topic::RobotDescription.name()][0].3);
    assert_eq!(c.string(), model.urdf);
    c.done();
    decoded += 1;

    // /tf: compose the parent_from_child chain back to world and compare with the FK poses.
    let mut c = Cdr::new(at(&all, Topic::Tf, PROBE));
    let n = c.u32() as usize;
    assert_eq!(n, model.links.len());
    let mut parent_of: BTreeMap<String, (String, Isometry3<f64>)> = BTreeMap::new();
    for _ in 0..n {
        let (t, parent) = c.header();
        assert_eq!(t, stamp);
        let child = c.string();
        let tr = c.v3();
        let (x, y, z, w) = (c.f64(), c.f64(), c.f64(), c.f64());
        let rot = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(w, x, y, z));
        assert_close(rot.quaternion().norm(), 1.0, 1e-12, "unit quaternion");
        parent_of.insert(child, (parent, Isometry3::from_parts(tr.into(), rot)));
    }
    c.done();
    assert_eq!(parent_of["trunk"].0, "world");
    for (li, link) in model.links.iter().enumerate() {
        let mut pose = Isometry3::identity();
        let mut frame = link.name.clone();
        while frame != "world" {
            let (parent, parent_from_child) = &parent_of[&frame];
            pose = parent_from_child * pose;
            frame = parent.clone();
        }
        let err = (pose.inverse() * s.poses[li]).to_homogeneous() - nalgebra::Matrix4::identity();
        assert!(
            err.abs().max() < 1e-12,
            "{}: TF chain vs FK, error {}",
            link.name,
            err.abs().max()
        );
    }
    decoded += 1;

    // /joint_states and /joint_states/planned
    for (topic, q, qd, effort) in [
        (Topic::JointStates, &s.q, &s.qd, s.tau.to_vec()),
        (
            Topic::JointStatesPlanned,
            &s.q_planned,
            &s.qd_planned,
            vec![f64::NAN; NUM_JOINTS],
        ),
    ] {
        let mut c = Cdr::new(at(&all, topic, PROBE));
        assert_eq!(c.header(), (stamp, String::new()));
        let names: Vec<String> = (0..c.u32()).map(|_| c.string()).collect();
        assert_eq!(names, JOINT_NAMES);
        assert_eq!(c.f64s(), q.to_vec(), "{topic} position");
        assert_eq!(c.f64s(), qd.to_vec(), "{topic} velocity");
        let got = c.f64s();
        assert_eq!(got.len(), effort.len(), "{topic} effort");
        for (g, e) in got.iter().zip(&effort) {
            assert!(
                g == e || (g.is_nan() && e.is_nan()),
                "{topic} effort {g} vs {e}"
            );
        }
        c.done();
        decoded += 1;
    }

    // ZMPs
    for (topic, p) in [
        (Topic::ZmpMeasured, s.zmp_measured.unwrap()),
        (Topic::ZmpPlanned, s.zmp_planned),
    ] {
        let mut c = Cdr::new(at(&all, topic, PROBE));
        assert_eq!(c.header(), (stamp, "world".to_string()));
        assert_eq!(c.v3(), p, "{topic}");
        c.done();
        decoded += 1;
    }

    // /com, cross-checked against the model crate's own centre of mass
    let mut c = Cdr::new(at(&all, Topic::Com, PROBE));
    assert_eq!(c.header(), (stamp, "world".to_string()));
    let com = c.v3();
    let want = model.center_of_mass(&s.poses);
    assert!((com - want).norm() < 1e-12, "/com {com} vs model {want}");
    c.done();
    decoded += 1;

    // The scene (once, at the start) and /viz/com: x y z point clouds.
    let cloud = |c: &mut Cdr, stamp_want: u64| -> Vec<[f32; 3]> {
        assert_eq!(c.header(), (stamp_want, "world".to_string()));
        assert_eq!(c.u32(), 1, "height");
        let width = c.u32() as usize;
        let fields: Vec<(String, u32, u8, u32)> = (0..c.u32())
            .map(|_| (c.string(), c.u32(), c.u8(), c.u32()))
            .collect();
        let want: Vec<(String, u32, u8, u32)> = ["x", "y", "z"]
            .iter()
            .enumerate()
            .map(|(i, n)| (n.to_string(), 4 * i as u32, 7, 1))
            .collect();
        assert_eq!(fields, want);
        assert!(!c.boolean(), "little-endian");
        assert_eq!((c.u32(), c.u32()), (12, 12 * width as u32));
        let n = c.u32() as usize;
        assert_eq!(n, 12 * width);
        let data = c.take(n, 1);
        let f = |i: usize| f32::from_le_bytes(data[4 * i..4 * i + 4].try_into().unwrap());
        let pts = (0..width)
            .map(|k| [f(3 * k), f(3 * k + 1), f(3 * k + 2)])
            .collect();
        assert!(c.boolean(), "is_dense");
        c.done();
        pts
    };
    let start = epoch_ns(0);
    for (topic, points) in scene() {
        let got = cloud(&mut Cdr::new(at(&all, topic, 0)), start);
        let want: Vec<[f32; 3]> = points.iter().map(|p| p.map(|x| x as f32)).collect();
        assert_eq!(got, want, "{topic}");
        assert_eq!(all[topic.name()].len(), 1, "{topic}: once");
        decoded += 1;
    }
    let got = cloud(&mut Cdr::new(at(&all, Topic::VizCom, PROBE)), stamp);
    assert_eq!(got, vec![[com.x as f32, com.y as f32, com.z as f32]]);
    decoded += 1;

    // /viz/contact_forces: per foot, 25 points from the centre of pressure along the force
    // (1 m per 1500 N). The centre of pressure c lies on the sole's plane (l_an below the
    // ankle) and the force applied there gives the logged torque about the ankle, in the
    // sole plane's two axes: (c × f)_x,y = τ_x,y in the foot frame.
    let got = cloud(
        &mut Cdr::new(at(&all, Topic::VizContactForces, PROBE)),
        stamp,
    );
    assert_eq!(got.len(), 2 * 25);
    for side in Side::BOTH {
        let k = side.index();
        let pose = s.poses[model.feet[k]];
        let (f, tau) = s.wrench[k];
        let pts = &got[25 * k..25 * (k + 1)];
        let p = |i: usize| Vector3::new(pts[i][0] as f64, pts[i][1] as f64, pts[i][2] as f64);
        let c_foot = pose.inverse() * nalgebra::Point3::from(p(0));
        assert!(
            (c_foot.z + model.soles[k].l_an).abs() < 1e-5,
            "{side}: on the sole plane"
        );
        let m = c_foot.coords.cross(&f);
        assert!(
            (m.x - tau.x).abs() < 1e-3 && (m.y - tau.y).abs() < 1e-3,
            "{side}: {m} vs {tau}"
        );
        let tip = p(24) - p(0);
        let fw = pose.rotation * f;
        assert!(
            (tip - fw / 1500.0).norm() < 1e-5,
            "{side}: arrow {tip} vs force {fw}"
        );
    }
    decoded += 1;

    // contact wrenches, in the foot frames
    for (topic, side) in [
        (Topic::ContactLeft, Side::Left),
        (Topic::ContactRight, Side::Right),
    ] {
        let mut c = Cdr::new(at(&all, topic, PROBE));
        let frame = &model.links[model.feet[side.index()]].name;
        assert_eq!(c.header(), (stamp, frame.clone()));
        assert_eq!(frame, &format!("{}_foot", side.prefix()));
        assert_eq!((c.v3(), c.v3()), s.wrench[side.index()], "{topic}");
        c.done();
        decoded += 1;
    }

    // /viz/zmp
    let mut c = Cdr::new(at(&all, Topic::VizZmp, PROBE));
    assert_eq!(c.header(), (stamp, "world".to_string()));
    let (height, width) = (c.u32(), c.u32());
    assert_eq!((height, width), (1, 2));
    let fields: Vec<(String, u32, u8, u32)> = (0..c.u32())
        .map(|_| (c.string(), c.u32(), c.u8(), c.u32()))
        .collect();
    let want: Vec<(String, u32, u8, u32)> = ["x", "y", "z", "intensity"]
        .iter()
        .enumerate()
        .map(|(i, n)| (n.to_string(), 4 * i as u32, 7, 1))
        .collect();
    assert_eq!(fields, want);
    assert!(!c.boolean(), "little-endian");
    let (point_step, row_step) = (c.u32(), c.u32());
    assert_eq!((point_step, row_step), (16, 32));
    let data_len = c.u32() as usize;
    assert_eq!(data_len, 32);
    let data = c.take(data_len, 1);
    let f = |i: usize| f32::from_le_bytes(data[4 * i..4 * i + 4].try_into().unwrap());
    let m = s.zmp_measured.unwrap();
    let p = s.zmp_planned;
    assert_eq!(
        (0..8).map(f).collect::<Vec<_>>(),
        vec![
            m.x as f32, m.y as f32, m.z as f32, 0.0, p.x as f32, p.y as f32, p.z as f32, 1.0
        ]
    );
    assert!(c.boolean(), "is_dense");
    c.done();
    decoded += 1;

    // support polygons (f32 vertices at the ZMP height)
    for (topic, poly, z) in [
        (Topic::SupportPolygonMeasured, &s.poly_measured, m.z),
        (Topic::SupportPolygonPlanned, &s.poly_planned, p.z),
    ] {
        let mut c = Cdr::new(at(&all, topic, PROBE));
        assert_eq!(c.header(), (stamp, "world".to_string()));
        let n = c.u32() as usize;
        assert_eq!(n, poly.len(), "{topic}");
        assert_eq!(n, 4);
        for v in poly {
            assert_eq!(
                [c.f32(), c.f32(), c.f32()],
                [v[0] as f32, v[1] as f32, z as f32],
                "{topic}"
            );
        }
        c.done();
        decoded += 1;
    }

    // margins
    for (topic, value) in [
        (Topic::MarginMeasured, s.margin_measured.unwrap()),
        (Topic::MarginPlanned, s.margin_planned),
    ] {
        let mut c = Cdr::new(at(&all, topic, PROBE));
        assert_eq!(c.header(), (stamp, String::new()));
        assert_eq!(c.f64(), value, "{topic}");
        c.done();
        decoded += 1;
    }

    // /events: the saturation at tick 1000 (rcl_interfaces/msg/Log, level WARN = 30)
    let mut c = Cdr::new(at(&all, Topic::Events, 1000));
    assert_eq!(c.time(), epoch_ns(1000));
    assert_eq!(c.u8(), 30);
    assert_eq!(c.string(), "gaitlab.saturation");
    let limit = model.actuated_joint(3).effort;
    assert_eq!(
        c.string(),
        format!("l_knee torque saturated: commanded 180.500 N·m, limit {limit:.3} N·m")
    );
    assert_eq!(
        (c.string(), c.string(), c.u32()),
        (String::new(), String::new(), 0)
    );
    c.done();
    decoded += 1;

    assert_eq!(
        decoded,
        Topic::COUNT,
        "one message of every channel decoded"
    );

    // The other events, in order, with their levels.
    let texts: Vec<(u8, String)> = all[Topic::Events.name()]
        .iter()
        .map(|m| {
            let mut c = Cdr::new(&m.3);
            c.time();
            let level = c.u8();
            c.string();
            (level, c.string())
        })
        .collect();
    assert_eq!(texts[0], (20, "step 0: double support".to_string()));
    assert_eq!(
        texts[1],
        (20, "step 0: single support on the left foot".to_string())
    );
    assert_eq!(texts[3], (20, "synthetic log".to_string()));
    assert_eq!(texts[4], (40, "fall: trunk below 0.4 m".to_string()));
    assert_eq!(
        all[Topic::Events.name()][4].0,
        epoch_ns(FALL_TICK),
        "the fall keeps its own time, before the last tick"
    );
}

#[test]
fn absent_measurements_are_not_logged_and_empty_polygons_are() {
    let all = by_topic(&synthetic(RecorderOptions::default()));
    let k = 550; // inside NO_CONTACT, a multiple of the viz period
    for topic in [Topic::ZmpMeasured, Topic::MarginMeasured] {
        assert!(
            !all[topic.name()].iter().any(|m| m.0 == epoch_ns(k)),
            "{topic} at {k}"
        );
    }
    let mut c = Cdr::new(at(&all, Topic::VizZmp, k));
    c.header();
    assert_eq!((c.u32(), c.u32()), (1, 2), "two points, measured first");
    let fields: Vec<String> = (0..c.u32())
        .map(|_| {
            let name = c.string();
            let _offset_datatype_count = (c.u32(), c.u8(), c.u32());
            name
        })
        .collect();
    assert_eq!(fields, ["x", "y", "z", "intensity"]);
    assert!(!c.boolean(), "little-endian");
    let steps = (c.u32(), c.u32());
    assert_eq!(steps, (16, 32), "point step and row step");
    let n = c.u32() as usize;
    let data = c.take(n, 1);
    let f = |i: usize| f32::from_le_bytes(data[4 * i..4 * i + 4].try_into().unwrap());
    assert!(
        (0..3).all(|i| f(i).is_nan()),
        "the absent measured ZMP is NaN"
    );
    assert_eq!(f(3), 0.0);
    assert!((4..7).all(|i| f(i).is_finite()) && f(7) == 1.0);
    assert!(!c.boolean(), "is_dense is false with a NaN point");
    let mut c = Cdr::new(at(&all, Topic::SupportPolygonMeasured, k));
    c.header();
    assert_eq!(c.u32(), 0, "empty measured polygon");
}

#[test]
fn two_writes_are_byte_identical() {
    let a = synthetic(RecorderOptions::default());
    let b = synthetic(RecorderOptions::default());
    assert!(a == b, "logs differ ({} and {} bytes)", a.len(), b.len());
    let c = synthetic(RecorderOptions {
        compression: LogCompression::None,
        ..RecorderOptions::default()
    });
    assert!(
        2 * c.len() > 3 * a.len(),
        "lz4 shrinks the log: {} vs {} bytes",
        a.len(),
        c.len()
    );
    assert_eq!(
        by_topic(&a),
        by_topic(&c),
        "same messages with and without compression"
    );
}

#[test]
fn tf_and_viz_rates_decimate_in_sim_time() {
    let opts = RecorderOptions {
        tf_rate_hz: Some(250.0),
        viz_rate_hz: 50.0,
        ..RecorderOptions::default()
    };
    let all = by_topic(&synthetic(opts));
    let times = |t: Topic| all[t.name()].iter().map(|m| m.0).collect::<Vec<_>>();
    assert_eq!(
        times(Topic::Tf),
        (0..TICKS).step_by(4).map(epoch_ns).collect::<Vec<_>>()
    );
    assert_eq!(
        times(Topic::VizZmp),
        (0..TICKS).step_by(20).map(epoch_ns).collect::<Vec<_>>()
    );
    assert_eq!(all[Topic::JointStates.name()].len(), TICKS);
}

/// A writer that counts the bytes that reach it, to see the log stream out during the run.
struct Counting {
    inner: Cursor<Vec<u8>>,
    written: Arc<AtomicU64>,
}

impl Write for Counting {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let n = self.inner.write(buf)?;
        self.written.fetch_add(n as u64, Ordering::Relaxed);
        Ok(n)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.inner.flush()
    }
}

impl Seek for Counting {
    fn seek(&mut self, pos: SeekFrom) -> std::io::Result<u64> {
        self.inner.seek(pos)
    }
}

#[test]
fn the_log_streams_out_chunk_by_chunk() {
    let model = RobotModel::default_biped();
    let written = Arc::new(AtomicU64::new(0));
    let opts = RecorderOptions {
        compression: LogCompression::None,
        ..RecorderOptions::default()
    };
    let mut rec = Recorder::new(
        Counting {
            inner: Cursor::new(Vec::new()),
            written: written.clone(),
        },
        &model,
        opts,
    )
    .unwrap();
    let mut before_finish = 0;
    for k in 0..TICKS {
        rec.tick(&Sample::new(&model, k).tick()).unwrap();
        if k == TICKS - 1 {
            before_finish = written.load(Ordering::Relaxed);
        }
    }
    let total = rec.finish().unwrap().inner.into_inner().len() as u64;
    // Uncompressed, 2 s are several 1 MiB chunks; all but the last are out before finish().
    assert!(total > 3 << 20, "{total} bytes");
    assert!(
        before_finish + (1 << 20) + (256 << 10) >= total,
        "{before_finish} of {total} bytes streamed before finish"
    );
}

#[test]
fn bad_input_is_refused_with_its_numbers() {
    let model = RobotModel::default_biped();
    let s = Sample::new(&model, 10);
    let mut rec =
        Recorder::new(Cursor::new(Vec::new()), &model, RecorderOptions::default()).unwrap();
    rec.tick(&s.tick()).unwrap();
    let earlier = Sample::new(&model, 9);
    match rec.tick(&earlier.tick()) {
        Err(LogError::TimeBackwards { t_s, previous_s }) => {
            assert_eq!(t_s, 0.009);
            assert_close(previous_s, 0.010, 1e-12, "previous");
        }
        other => panic!("{other:?}"),
    }
    let mut short = Sample::new(&model, 11);
    short.poses.pop();
    match rec.tick(&short.tick()) {
        Err(LogError::LinkCount { expected, got, .. }) => assert_eq!((expected, got), (13, 12)),
        other => panic!("{other:?}"),
    }
    assert!(matches!(
        rec.event(f64::NAN, &LogEvent::Info(String::new())),
        Err(LogError::BadTime { .. })
    ));
    assert!(matches!(
        rec.event(
            0.02,
            &LogEvent::Saturation {
                joint: 12,
                torque: 1.0
            }
        ),
        Err(LogError::JointIndex { joint: 12, .. })
    ));
    let bad = RecorderOptions {
        viz_rate_hz: 0.0,
        ..RecorderOptions::default()
    };
    assert!(matches!(
        Recorder::new(Cursor::new(Vec::new()), &model, bad),
        Err(LogError::Option {
            option: "viz_rate_hz",
            ..
        })
    ));
    // Events keep their own clock: one may lie before the last tick (a fall found after the
    // fact), but not before the previous event.
    let fall = LogEvent::Fall {
        reason: "test".to_string(),
    };
    rec.event(0.005, &fall).unwrap();
    match rec.event(0.004, &fall) {
        Err(LogError::TimeBackwards { t_s, previous_s }) => {
            assert_eq!(t_s, 0.004);
            assert_close(previous_s, 0.005, 1e-12, "previous event");
        }
        other => panic!("{other:?}"),
    }
    // The recorder still works after refusing input.
    rec.tick(&Sample::new(&model, 11).tick()).unwrap();
    let bytes = rec.finish().unwrap().into_inner();
    let all = by_topic(&bytes);
    // Every channel but the scene's four, which this log was not given.
    assert_eq!(all.len(), Topic::COUNT - 4, "every channel has a message");
    assert_eq!(all[Topic::Tf.name()].len(), 2, "the ticks at 10 and 11 ms");
    let events: Vec<u64> = all[Topic::Events.name()].iter().map(|m| m.0).collect();
    assert_eq!(events, vec![DEFAULT_EPOCH_OFFSET_NS + 5_000_000]);
}

#[test]
fn attachments_and_metadata_read_back() {
    let model = RobotModel::default_biped();
    let toml = b"[gait]\nstep_length = 0.4 # m\n";
    let mut rec =
        Recorder::new(Cursor::new(Vec::new()), &model, RecorderOptions::default()).unwrap();
    rec.attach(0.0, "scenario.toml", "application/toml", toml)
        .unwrap();
    let entries: BTreeMap<String, String> =
        [("gaitlab_version", "0.1.0"), ("scenario", "synthetic")]
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
    rec.metadata("gaitlab", &entries).unwrap();
    for k in 0..20 {
        rec.tick(&Sample::new(&model, k).tick()).unwrap();
    }
    assert!(matches!(
        rec.attach(-1.0, "x", "text/plain", b""),
        Err(LogError::BadTime { .. })
    ));
    let bytes = rec.finish().unwrap().into_inner();
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    assert_eq!(summary.attachment_indexes.len(), 1);
    let a = mcap::read::attachment(&bytes, &summary.attachment_indexes[0]).unwrap();
    assert_eq!(
        (a.name.as_str(), a.media_type.as_str()),
        ("scenario.toml", "application/toml")
    );
    assert_eq!(&a.data[..], toml);
    assert_eq!(
        (a.log_time, a.create_time),
        (DEFAULT_EPOCH_OFFSET_NS, DEFAULT_EPOCH_OFFSET_NS)
    );
    assert_eq!(summary.metadata_indexes.len(), 1);
    let m = mcap::read::metadata(&bytes, &summary.metadata_indexes[0]).unwrap();
    assert_eq!(m.name, "gaitlab");
    assert_eq!(m.metadata, entries);
    assert_eq!(by_topic(&bytes)[Topic::JointStates.name()].len(), 20);
}

/// Writes `target/log-check/synthetic.mcap` for the Python checker
/// (`bash tools/mcap_check_venv.sh target/log-check/synthetic.mcap`).
#[test]
fn writes_the_synthetic_log_for_the_viewer_check() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../target/log-check");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("synthetic.mcap");
    let file = std::io::BufWriter::new(std::fs::File::create(&path).unwrap());
    let file = write_log(
        &RobotModel::default_biped(),
        RecorderOptions::default(),
        file,
    );
    file.into_inner().unwrap().sync_all().unwrap();
    let bytes = std::fs::read(&path).unwrap();
    assert_eq!(
        bytes,
        synthetic(RecorderOptions::default()),
        "file = in-memory log"
    );
}

/// A disk that fills up after `room` bytes.
#[derive(Debug)]
struct Full {
    inner: Cursor<Vec<u8>>,
    room: usize,
}

impl Write for Full {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        if self.inner.get_ref().len() + buf.len() > self.room {
            return Err(std::io::Error::new(
                std::io::ErrorKind::StorageFull,
                "no space left on device",
            ));
        }
        self.inner.write(buf)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

impl Seek for Full {
    fn seek(&mut self, pos: SeekFrom) -> std::io::Result<u64> {
        self.inner.seek(pos)
    }
}

/// The writer thread's I/O error reaches the caller: at a later tick, or at `finish`; with and
/// without compression (the lz4 encoder sits behind an input buffer: vendor/README.md).
#[test]
fn a_write_error_of_the_writer_thread_is_returned() {
    let model = RobotModel::default_biped();
    for (compression, room) in [
        (LogCompression::None, 256 << 10),
        (LogCompression::Lz4, 16 << 10),
    ] {
        let opts = RecorderOptions {
            compression,
            chunk_size: 64 << 10,
            ..RecorderOptions::default()
        };
        let disk = Full {
            inner: Cursor::new(Vec::new()),
            room,
        };
        let mut rec = Recorder::new(disk, &model, opts).unwrap();
        let mut failed_at = None;
        for k in 0..TICKS {
            if let Err(e) = rec.tick(&Sample::new(&model, k).tick()) {
                failed_at = Some((k, e.to_string()));
                break;
            }
        }
        let message = match failed_at {
            Some((_, m)) => m,
            None => rec.finish().unwrap_err().to_string(),
        };
        assert!(
            message.contains("no space left on device"),
            "{compression:?}: {message}"
        );
    }
}
