//! The encoder behind a [`super::Recorder`]: the MCAP channels, their sequence numbers and
//! rates, and the CDR encoding of every tick and event into the `mcap` crate's chunked writer.
//! It runs on the log's writer thread ([`super::sink`]); the checks of a tick's time and shape
//! are shared with the recorder, which runs them before a tick leaves the caller's thread.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::io::{Seek, Write};

use model::{JOINT_NAMES, NUM_JOINTS, RobotModel, Side};
use nalgebra::{Isometry3, Point3, Vector3};

use super::cdr::{CdrWriter, Stamp};
use super::encode::{self, Level, WORLD_FRAME};
use super::error::LogError;
use super::options::{LogCompression, RecorderOptions};
use super::tick::{LogEvent, LogTick, SupportPhase};
use super::topic::Topic;

/// Largest sim time accepted, s (keeps `t · 10⁹` far from `u64` overflow).
const MAX_SIM_TIME_S: f64 = 1e9;

/// The encoder behind a [`Recorder`], on the log's writer thread: channels, sequence numbers,
/// rates and the reused buffers, writing straight into the `mcap` writer.
pub(crate) struct Core<W: Write + Seek> {
    out: mcap::Writer<W>,
    /// MCAP channel id per topic, indexed like [`Topic::ALL`].
    channel: [u16; Topic::COUNT],
    /// Next message sequence number per topic.
    sequence: [u32; Topic::COUNT],
    cdr: CdrWriter,
    /// Event text, reused.
    text: String,
    /// Parent link of each link; `None` for the root.
    link_parent: Vec<Option<usize>>,
    /// `/tf` and the joint states, encoded once and refilled every tick.
    tf_layout: encode::Layout,
    joint_state_layout: encode::Layout,
    /// Mass (kg) and centre of mass (link frame, m) of each link, for `/com`.
    link_mass: Vec<(f64, Vector3<f64>)>,
    /// Frame name of each foot `[left, right]`.
    foot_frame: [String; 2],
    /// Link index and l_an (ankle height above the sole, m) of each foot, for the centre of
    /// pressure of `/viz/contact_forces`.
    foot_link: [(usize, f64); 2],
    /// Points of `/viz/contact_forces`, reused.
    force_points: Vec<[f32; 3]>,
    /// URDF effort limit of each actuated joint, N·m.
    effort_limit: [f64; NUM_JOINTS],
    pub(super) epoch_offset_ns: u64,
    /// `/tf` period in sim ns; `None` = every tick.
    tf_period_ns: Option<u64>,
    viz_period_ns: u64,
    next_tf_ns: u64,
    next_viz_ns: u64,
    /// Sim time of the last tick, ns (ticks must not go back in time).
    last_tick_ns: u64,
    /// Sim time of the last event, ns (events must not go back in time; they may be earlier
    /// than the last tick, e.g. a fall detected after the fact).
    last_event_ns: u64,
}

/// A tick must carry one pose per link.
pub(crate) fn check_links(tick: &LogTick<'_>, links: usize) -> Result<(), LogError> {
    if tick.world_from_link.len() != links {
        return Err(LogError::LinkCount {
            t_s: tick.t,
            expected: links,
            got: tick.world_from_link.len(),
        });
    }
    Ok(())
}

/// A saturation event must name a joint.
pub(crate) fn check_event(t: f64, ev: &LogEvent) -> Result<(), LogError> {
    if let LogEvent::Saturation { joint, .. } = ev {
        if *joint >= NUM_JOINTS {
            return Err(LogError::JointIndex {
                t_s: t,
                joint: *joint,
            });
        }
    }
    Ok(())
}

/// Checks sim time `t` against the previous time `previous_ns` of its stream; returns its sim
/// ns and its stamp (`epoch_offset_ns` + sim time).
pub(crate) fn stamp(
    epoch_offset_ns: u64,
    t: f64,
    previous_ns: u64,
) -> Result<(u64, Stamp), LogError> {
    if !(0.0..=MAX_SIM_TIME_S).contains(&t) {
        return Err(LogError::BadTime {
            t_s: t,
            reason: "sim time must be finite and in [0, 1e9] s",
        });
    }
    let ns = (t * 1e9).round() as u64;
    if ns < previous_ns {
        return Err(LogError::TimeBackwards {
            t_s: t,
            previous_s: previous_ns as f64 * 1e-9,
        });
    }
    let stamp = epoch_offset_ns
        .checked_add(ns)
        .and_then(Stamp::from_ns)
        .ok_or(LogError::BadTime {
            t_s: t,
            reason: "epoch offset + sim time exceeds the int32 seconds of a ROS 2 stamp",
        })?;
    Ok((ns, stamp))
}

impl<W: Write + Seek> Core<W> {
    /// Writes the header, schemas and channels, and the URDF on `/robot_description` at sim
    /// time 0.
    pub(crate) fn new(
        writer: W,
        model: &RobotModel,
        opts: RecorderOptions,
    ) -> Result<Self, LogError> {
        let tf_period_ns = opts
            .tf_rate_hz
            .map(|r| period_ns("tf_rate_hz", r))
            .transpose()?;
        let viz_period_ns = period_ns("viz_rate_hz", opts.viz_rate_hz)?;
        if opts.chunk_size == 0 {
            return Err(LogError::Option {
                option: "chunk_size",
                value: 0.0,
                expected: "at least 1 byte",
            });
        }
        Stamp::from_ns(opts.epoch_offset_ns).ok_or(LogError::Option {
            option: "epoch_offset_ns",
            value: opts.epoch_offset_ns as f64,
            expected: "below 2^31 s (ROS 2 time stamps are int32 seconds)",
        })?;

        let compression = match opts.compression {
            LogCompression::None => None,
            LogCompression::Lz4 => Some(mcap::Compression::Lz4),
        };
        let mut mcap = mcap::WriteOptions::new()
            .compression(compression)
            .chunk_size(Some(opts.chunk_size))
            .profile("ros2")
            .library(concat!("gaitlab ", env!("CARGO_PKG_VERSION")))
            .disable_seeking(!opts.seekable)
            .create(writer)?;

        let mut schema_ids: BTreeMap<&'static str, u16> = BTreeMap::new();
        let mut channel = [0u16; Topic::COUNT];
        let no_metadata = BTreeMap::new();
        for topic in Topic::ALL {
            let def = topic.def();
            let sid = match schema_ids.get(def.name) {
                Some(&id) => id,
                None => {
                    let id = mcap.add_schema(def.name, "ros2msg", def.schema_text().as_bytes())?;
                    schema_ids.insert(def.name, id);
                    id
                }
            };
            channel[topic.index()] = mcap.add_channel(sid, topic.name(), "cdr", &no_metadata)?;
        }

        let link_names: Vec<String> = model.links.iter().map(|l| l.name.clone()).collect();
        let link_parent: Vec<Option<usize>> = model
            .links
            .iter()
            .map(|l| l.parent_joint.map(|j| model.joints[j].parent))
            .collect();
        let tf_layout = encode::Layout::tf(&link_names, &link_parent);
        let link_mass = model.links.iter().map(|l| (l.mass, l.com)).collect();
        let foot_frame = Side::BOTH.map(|s| model.links[model.feet[s.index()]].name.clone());
        let effort_limit = std::array::from_fn(|i| model.actuated_joint(i).effort);

        let mut rec = Core {
            out: mcap,
            channel,
            sequence: [0; Topic::COUNT],
            cdr: CdrWriter::with_capacity(model.urdf.len() + 16),
            text: String::with_capacity(256),
            link_parent,
            tf_layout,
            joint_state_layout: encode::Layout::joint_state(),
            link_mass,
            foot_frame,
            foot_link: Side::BOTH.map(|s| (model.feet[s.index()], model.soles[s.index()].l_an)),
            force_points: Vec::new(),
            effort_limit,
            epoch_offset_ns: opts.epoch_offset_ns,
            tf_period_ns,
            viz_period_ns,
            next_tf_ns: 0,
            next_viz_ns: 0,
            last_tick_ns: 0,
            last_event_ns: 0,
        };
        encode::string(&mut rec.cdr, &model.urdf);
        rec.write(Topic::RobotDescription, 0)?;
        Ok(rec)
    }

    /// Encodes and writes one tick ([`Recorder::tick`]).
    pub(crate) fn tick(&mut self, tick: &LogTick<'_>) -> Result<(), LogError> {
        check_links(tick, self.link_parent.len())?;
        let (ns, stamp) = stamp(self.epoch_offset_ns, tick.t, self.last_tick_ns)?;
        self.last_tick_ns = ns;

        let tf_due = match self.tf_period_ns {
            None => true,
            Some(period) => due(ns, period, &mut self.next_tf_ns),
        };
        if tf_due {
            encode::tf_in(
                &mut self.cdr,
                &self.tf_layout,
                stamp,
                &self.link_parent,
                tick.world_from_link,
            );
            self.write(Topic::Tf, ns)?;
        }

        let js = &self.joint_state_layout;
        encode::joint_state_in(&mut self.cdr, js, stamp, tick.q, tick.qd, Some(tick.tau));
        self.write(Topic::JointStates, ns)?;
        let js = &self.joint_state_layout;
        encode::joint_state_in(
            &mut self.cdr,
            js,
            stamp,
            tick.q_planned,
            tick.qd_planned,
            tick.tau_planned,
        );
        self.write(Topic::JointStatesPlanned, ns)?;

        if let Some(z) = &tick.zmp_measured {
            encode::point_stamped(&mut self.cdr, stamp, WORLD_FRAME, z);
            self.write(Topic::ZmpMeasured, ns)?;
        }
        encode::point_stamped(&mut self.cdr, stamp, WORLD_FRAME, &tick.zmp_planned);
        self.write(Topic::ZmpPlanned, ns)?;

        let com = center_of_mass(&self.link_mass, tick.world_from_link);
        encode::point_stamped(&mut self.cdr, stamp, WORLD_FRAME, &com);
        self.write(Topic::Com, ns)?;
        let viz_com = [com.x as f32, com.y as f32, com.z as f32];

        for side in Side::BOTH {
            let (force, torque) = &tick.foot_wrench_in_foot[side.index()];
            let frame = &self.foot_frame[side.index()];
            encode::wrench_stamped(&mut self.cdr, stamp, frame, force, torque);
            let topic = match side {
                Side::Left => Topic::ContactLeft,
                Side::Right => Topic::ContactRight,
            };
            self.write(topic, ns)?;
        }

        if let Some(m) = tick.margin_measured {
            encode::margin(&mut self.cdr, stamp, m);
            self.write(Topic::MarginMeasured, ns)?;
        }
        encode::margin(&mut self.cdr, stamp, tick.margin_planned);
        self.write(Topic::MarginPlanned, ns)?;

        if due(ns, self.viz_period_ns, &mut self.next_viz_ns) {
            encode::zmp_cloud(
                &mut self.cdr,
                stamp,
                tick.zmp_measured.as_ref(),
                &tick.zmp_planned,
            );
            self.write(Topic::VizZmp, ns)?;
            // Polygons are drawn in the plane of their ZMP (the ground under the support).
            let z_measured = tick.zmp_measured.map_or(tick.zmp_planned.z, |z| z.z);
            encode::polygon_stamped(
                &mut self.cdr,
                stamp,
                tick.support_polygon_measured,
                z_measured,
            );
            self.write(Topic::SupportPolygonMeasured, ns)?;
            encode::polygon_stamped(
                &mut self.cdr,
                stamp,
                tick.support_polygon_planned,
                tick.zmp_planned.z,
            );
            self.write(Topic::SupportPolygonPlanned, ns)?;
            encode::point_cloud(&mut self.cdr, stamp, &[viz_com]);
            self.write(Topic::VizCom, ns)?;
            let mut pts = std::mem::take(&mut self.force_points);
            pts.clear();
            for (side, &(link, l_an)) in self.foot_link.iter().enumerate() {
                force_arrow(
                    &tick.world_from_link[link],
                    l_an,
                    &tick.foot_wrench_in_foot[side],
                    &mut pts,
                );
            }
            encode::point_cloud(&mut self.cdr, stamp, &pts);
            self.force_points = pts;
            self.write(Topic::VizContactForces, ns)?;
        }
        Ok(())
    }

    /// Writes a static point cloud on `topic` at sim time 0 ([`Recorder::scene`]).
    pub(crate) fn scene(&mut self, topic: Topic, points: &[[f32; 3]]) -> Result<(), LogError> {
        let stamp = Stamp::from_ns(self.epoch_offset_ns).expect("checked in new");
        encode::point_cloud(&mut self.cdr, stamp, points);
        self.write(topic, 0)
    }

    /// Encodes and writes one event ([`Recorder::event`]).
    pub(crate) fn event(&mut self, t: f64, ev: &LogEvent) -> Result<(), LogError> {
        check_event(t, ev)?;
        let (ns, stamp) = stamp(self.epoch_offset_ns, t, self.last_event_ns)?;
        self.last_event_ns = ns;
        self.text.clear();
        let (level, name) = match ev {
            LogEvent::Phase { step, phase } => {
                let _ = match phase {
                    SupportPhase::Double => write!(self.text, "step {step}: double support"),
                    SupportPhase::Single { support } => {
                        write!(
                            self.text,
                            "step {step}: single support on the {support} foot"
                        )
                    }
                };
                (Level::Info, "gaitlab.phase")
            }
            LogEvent::Saturation { joint, torque } => {
                let _ = write!(
                    self.text,
                    "{} torque saturated: commanded {torque:.3} N·m, limit {:.3} N·m",
                    JOINT_NAMES[*joint], self.effort_limit[*joint]
                );
                (Level::Warn, "gaitlab.saturation")
            }
            LogEvent::Fall { reason } => {
                let _ = write!(self.text, "fall: {reason}");
                (Level::Error, "gaitlab.fall")
            }
            LogEvent::Info(s) => {
                self.text.push_str(s);
                (Level::Info, "gaitlab.info")
            }
            LogEvent::Warning(s) => {
                self.text.push_str(s);
                (Level::Warn, "gaitlab.warning")
            }
        };
        encode::log(&mut self.cdr, stamp, level, name, &self.text);
        self.write(Topic::Events, ns)
    }

    /// Writes an attachment at epoch time `time` ns ([`Recorder::attach`]).
    pub(crate) fn attach(
        &mut self,
        time: u64,
        name: String,
        media_type: String,
        data: Vec<u8>,
    ) -> Result<(), LogError> {
        self.out.attach(&mcap::Attachment {
            log_time: time,
            create_time: time,
            name,
            media_type,
            data: std::borrow::Cow::Owned(data),
        })?;
        Ok(())
    }

    /// Writes a metadata record ([`Recorder::metadata`]).
    pub(crate) fn metadata(&mut self, m: &mcap::records::Metadata) -> Result<(), LogError> {
        self.out.write_metadata(m)?;
        Ok(())
    }

    /// Writes the summary section and footer and returns the underlying writer.
    pub(crate) fn finish(mut self) -> Result<W, LogError> {
        self.out.finish()?;
        Ok(self.out.into_inner())
    }

    /// Writes the encoded buffer on `topic` at sim time `ns`.
    fn write(&mut self, topic: Topic, ns: u64) -> Result<(), LogError> {
        let i = topic.index();
        let time = self.epoch_offset_ns + ns;
        let header = mcap::records::MessageHeader {
            channel_id: self.channel[i],
            sequence: self.sequence[i],
            log_time: time,
            publish_time: time,
        };
        self.sequence[i] = self.sequence[i].wrapping_add(1);
        self.out.write_to_known_channel(&header, self.cdr.bytes())?;
        Ok(())
    }
}

/// Newtons per metre of a `/viz/contact_forces` arrow (the weight, 797 N, is 0.53 m).
const FORCE_SCALE_N_PER_M: f64 = 1500.0;
/// Points per arrow.
const ARROW_POINTS: usize = 24;

/// The points of a foot's contact-force arrow: from the centre of pressure on the sole's plane
/// (l_an below the ankle, along the foot's z) along the force, 1 m per
/// [`FORCE_SCALE_N_PER_M`]. None for a foot that carries under 10 N along its sole normal.
fn force_arrow(
    world_from_foot: &Isometry3<f64>,
    l_an: f64,
    (force, torque): &(Vector3<f64>, Vector3<f64>),
    out: &mut Vec<[f32; 3]>,
) {
    // In the foot frame the sole is the plane z = -l_an; the wrench is about the origin.
    // The point c on it where the force alone gives the torque: τ = c × f.
    if force.z < 10.0 {
        return;
    }
    let h = -l_an;
    let cx = (h * force.x - torque.y) / force.z;
    let cy = (torque.x + h * force.y) / force.z;
    let c = world_from_foot * Point3::new(cx, cy, h);
    let f = world_from_foot.rotation * force;
    for k in 0..=ARROW_POINTS {
        let p = c.coords + f * (k as f64 / ARROW_POINTS as f64 / FORCE_SCALE_N_PER_M);
        out.push([p.x as f32, p.y as f32, p.z as f32]);
    }
}

/// Whole-body centre of mass in the world frame, m: `Σ m_i · (world_from_link_i · c_i) / Σ m_i`.
fn center_of_mass(
    link_mass: &[(f64, Vector3<f64>)],
    world_from_link: &[Isometry3<f64>],
) -> Vector3<f64> {
    let mut sum = Vector3::zeros();
    let mut total = 0.0;
    for ((m, c), pose) in link_mass.iter().zip(world_from_link) {
        sum += *m * (pose * Point3::from(*c)).coords;
        total += m;
    }
    sum / total
}

/// Period of a rate in ns, or an option error.
pub(super) fn period_ns(option: &'static str, rate_hz: f64) -> Result<u64, LogError> {
    if !(rate_hz.is_finite() && rate_hz > 0.0 && rate_hz <= 1e9) {
        return Err(LogError::Option {
            option,
            value: rate_hz,
            expected: "a rate in (0, 1e9] Hz",
        });
    }
    Ok(((1e9 / rate_hz).round() as u64).max(1))
}

/// Whether a decimated channel is due at `ns`; if so, moves `next` to the following multiple
/// of `period` after `ns`.
pub(super) fn due(ns: u64, period: u64, next: &mut u64) -> bool {
    if ns < *next {
        return false;
    }
    *next = (ns / period + 1) * period;
    true
}
