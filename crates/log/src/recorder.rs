//! The streaming MCAP writer: channels are declared once, then every tick is checked and
//! copied by the [`Recorder`] and encoded by its [`Core`] (`core.rs`) into one reused buffer and
//! the `mcap` crate's chunked writer, on a thread of their own ([`super::sink`]).

use std::collections::BTreeMap;
use std::io::{Seek, Write};

use model::RobotModel;

use super::core::{Core, check_event, check_links, stamp};
use super::error::LogError;
use super::options::RecorderOptions;
use super::sink::Sink;
use super::tick::{LogEvent, LogTick};
use super::topic::Topic;

/// Writes a gaitlab MCAP log: ROS 2 message types (`ros2msg` schemas, `cdr` messages) on the
/// channels of [`Topic`], stamped with sim time.
///
/// Memory is flat in the length of the run: the `mcap` writer holds at most one chunk, and the
/// recorder copies and encodes into buffers it reuses, so a tick allocates nothing once the
/// buffers have grown. The encoder and the `mcap` writer (CDR, chunks, lz4, CRCs, I/O) run on a
/// thread of their own, fed in order; output depends only on the inputs (no clock, no hash
/// order): the same calls give the same bytes.
pub struct Recorder<W: Write + Seek + Send + 'static> {
    sink: Sink<W>,
    /// Links of the model (every tick must give a pose for each).
    link_count: usize,
    epoch_offset_ns: u64,
    /// Sim time of the last tick and of the last event, ns (each stream must not go back).
    last_tick_ns: u64,
    last_event_ns: u64,
    ticks: u64,
}

impl<W: Write + Seek + Send + 'static> std::fmt::Debug for Recorder<W> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Recorder")
            .field("links", &self.link_count)
            .field("ticks", &self.ticks)
            .field("last_tick_s", &(self.last_tick_ns as f64 * 1e-9))
            .finish_non_exhaustive()
    }
}

impl<W: Write + Seek + Send + 'static> Recorder<W> {
    /// Starts a log on `writer`: writes the header, schemas and channels, and the URDF on
    /// `/robot_description` at sim time 0, then hands the encoder to the writer thread.
    pub fn new(writer: W, model: &RobotModel, opts: RecorderOptions) -> Result<Self, LogError> {
        let core = Core::new(writer, model, opts)?;
        let epoch_offset_ns = core.epoch_offset_ns;
        Ok(Recorder {
            sink: Sink::new(core)?,
            link_count: model.links.len(),
            epoch_offset_ns,
            last_tick_ns: 0,
            last_event_ns: 0,
            ticks: 0,
        })
    }

    /// Number of ticks accepted so far (checked and queued for the writer thread).
    pub fn ticks(&self) -> u64 {
        self.ticks
    }

    /// Logs one tick: `/tf` (at the tf rate), joint states measured and planned, ZMPs, the
    /// centre of mass, contact wrenches, margins, and at the viz rate `/viz/zmp` and the support
    /// polygons. Absent measured values (`None`) are not written. The tick is checked here
    /// (errors name it) and copied; the writer thread encodes it.
    pub fn tick(&mut self, tick: &LogTick<'_>) -> Result<(), LogError> {
        check_links(tick, self.link_count)?;
        let (ns, _) = stamp(self.epoch_offset_ns, tick.t, self.last_tick_ns)?;
        self.last_tick_ns = ns;
        self.sink.tick(tick)?;
        self.ticks += 1;
        Ok(())
    }

    /// Logs an event on `/events` at sim time `t`. Events must come in time order among
    /// themselves; they may lie before the last tick (a fall found after the fact).
    pub fn event(&mut self, t: f64, ev: &LogEvent) -> Result<(), LogError> {
        check_event(t, ev)?;
        let (ns, _) = stamp(self.epoch_offset_ns, t, self.last_event_ns)?;
        self.last_event_ns = ns;
        self.sink.event(t, ev)
    }

    /// Attaches a file to the log (for example the scenario TOML a run was made from), with
    /// sim time `t` as its log and creation time. Attachments sit between chunks, so write
    /// them at the start or the end of a run.
    pub fn attach(
        &mut self,
        t: f64,
        name: &str,
        media_type: &str,
        data: &[u8],
    ) -> Result<(), LogError> {
        let (ns, _) = stamp(self.epoch_offset_ns, t, 0)?;
        let time = self.epoch_offset_ns + ns;
        self.sink.attachment(time, name, media_type, data)
    }

    /// Writes a static scene at sim time 0 on one of the scene topics ([`Topic::VizTerrain`],
    /// [`Topic::VizFootholds`], [`Topic::VizTrunkPath`], [`Topic::VizComPath`]): a point cloud
    /// in `world`, m. Write it before the first tick after the start.
    pub fn scene(&mut self, topic: Topic, points: &[[f64; 3]]) -> Result<(), LogError> {
        if !matches!(
            topic,
            Topic::VizTerrain | Topic::VizFootholds | Topic::VizTrunkPath | Topic::VizComPath
        ) {
            return Err(LogError::Writer(format!(
                "{topic} is not a scene topic (/viz/terrain, /viz/footholds, /viz/trunk_path, /viz/com_path)"
            )));
        }
        if let Some(p) = points.iter().find(|p| !p.iter().all(|x| x.is_finite())) {
            return Err(LogError::Writer(format!(
                "{topic}: a point is not finite: {p:?}"
            )));
        }
        let pts = points
            .iter()
            .map(|p| p.map(|x| x as f32))
            .collect::<Vec<_>>();
        self.sink.scene(topic, pts)
    }

    /// Writes a metadata record: named string pairs (for example the gaitlab version and the
    /// scenario name). `BTreeMap` keeps the output order deterministic.
    pub fn metadata(
        &mut self,
        name: &str,
        entries: &BTreeMap<String, String>,
    ) -> Result<(), LogError> {
        self.sink.metadata(mcap::records::Metadata {
            name: name.to_string(),
            metadata: entries.clone(),
        })
    }

    /// Writes the summary section and footer and returns the underlying writer (flush it if
    /// it buffers).
    pub fn finish(self) -> Result<W, LogError> {
        self.sink.finish()?.finish()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::{due, period_ns};
    use crate::tick::SupportPhase;
    use model::NUM_JOINTS;
    use nalgebra::{Isometry3, Vector3};

    /// A non-zero epoch, so that the recorder's own time arithmetic (attachments) shows.
    const EPOCH: u64 = 1_700_000_000_000_000_000;

    fn opts() -> RecorderOptions {
        RecorderOptions {
            epoch_offset_ns: EPOCH,
            ..RecorderOptions::default()
        }
    }

    /// The recorder hands its calls to the encoder on the writer thread in their order: the
    /// file is the one the encoder writes alone, byte for byte (more ticks than a batch, every
    /// field with its own numbers, events between ticks and one earlier than the last tick, an
    /// attachment after queued ticks, then an event and metadata).
    #[test]
    fn the_writer_thread_writes_what_the_encoder_writes() {
        let model = RobotModel::default_biped();
        let poly = [[0.0, 0.0], [0.2, 0.0], [0.2, 0.1], [0.0, 0.1]];
        let mut meta = BTreeMap::new();
        meta.insert("scenario".to_string(), "test".to_string());
        let end = LogEvent::Info("end".into());
        let threaded = {
            let mut rec =
                Recorder::new(std::io::Cursor::new(Vec::new()), &model, opts()).expect("recorder");
            feed(&model, &poly, |t, tick, ev| {
                match tick {
                    Some(tick) => rec.tick(tick),
                    None => rec.event(t, ev.expect("event")),
                }
                .expect("logged")
            });
            rec.attach(0.5, "a.toml", "text/plain", b"x = 1")
                .expect("attach");
            rec.event(0.3, &end).expect("event");
            rec.metadata("run", &meta).expect("metadata");
            rec.finish().expect("finished").into_inner()
        };
        let alone = {
            let mut core =
                Core::new(std::io::Cursor::new(Vec::new()), &model, opts()).expect("encoder");
            feed(&model, &poly, |t, tick, ev| {
                match tick {
                    Some(tick) => core.tick(tick),
                    None => core.event(t, ev.expect("event")),
                }
                .expect("logged")
            });
            let time = EPOCH + 500_000_000;
            let (name, media) = ("a.toml".to_string(), "text/plain".to_string());
            core.attach(time, name, media, b"x = 1".to_vec())
                .expect("attach");
            core.event(0.3, &end).expect("event");
            let m = mcap::records::Metadata {
                name: "run".into(),
                metadata: meta.clone(),
            };
            core.metadata(&m).expect("metadata");
            core.finish().expect("finished").into_inner()
        };
        assert!(threaded.len() > 20_000, "{} bytes", threaded.len());
        assert!(
            threaded == alone,
            "{} vs {} bytes",
            threaded.len(),
            alone.len()
        );
    }

    /// 300 ticks of a moving biped at 1 kHz, an event every 50 ticks and one late.
    fn feed(
        model: &RobotModel,
        poly: &[[f64; 2]],
        mut log: impl FnMut(f64, Option<&LogTick<'_>>, Option<&LogEvent>),
    ) {
        for k in 0..300usize {
            let t = k as f64 * 1e-3;
            // Every field its own numbers, so that a field copied into another's place shows.
            let wave = |a: f64, w: f64| -> [f64; NUM_JOINTS] {
                std::array::from_fn(|i| a * (t * w + i as f64).sin())
            };
            let (q, qd, tau) = (wave(0.1, 7.0), wave(0.7, 5.0), wave(10.0, 3.0));
            let (q_planned, qd_planned) = (wave(0.09, 6.0), wave(0.6, 4.0));
            let poses = model.forward_kinematics(&Isometry3::translation(0.3 * t, 0.0, 0.7), &q);
            let z_planned = Vector3::new(0.3 * t, 0.01, 0.0);
            let z_measured = Vector3::new(0.3 * t + 0.004, -0.002, 0.001);
            let measured: Vec<[f64; 2]> = poly.iter().map(|p| [p[0] + 0.01, p[1]]).collect();
            let tick = LogTick {
                t,
                world_from_link: &poses,
                q: &q,
                qd: &qd,
                tau: &tau,
                q_planned: &q_planned,
                qd_planned: &qd_planned,
                tau_planned: (k % 5 != 0).then_some(&tau),
                zmp_measured: (k % 7 != 0).then_some(z_measured),
                zmp_planned: z_planned,
                foot_wrench_in_foot: [
                    (
                        Vector3::new(1.0, 2.0, 300.0 + t),
                        Vector3::new(0.1, 0.0, 0.0),
                    ),
                    (
                        Vector3::new(-1.0, 3.0, 200.0 - t),
                        Vector3::new(0.0, 0.2, 0.0),
                    ),
                ],
                // Empty on some of the 100 Hz viz ticks (k % 30 == 0), not on the others.
                support_polygon_measured: if k % 30 == 0 { &[] } else { &measured },
                support_polygon_planned: poly,
                margin_measured: (k % 7 != 0).then_some(0.02 + t),
                margin_planned: 0.03 - t,
            };
            log(t, Some(&tick), None);
            if k % 50 == 49 {
                let ev = LogEvent::Phase {
                    step: k / 50,
                    phase: SupportPhase::Double,
                };
                log(t, None, Some(&ev));
            }
            if k == 220 {
                // After the last event (0.199 s), before this tick.
                log(0.21, None, Some(&LogEvent::Info("late".into())));
            }
        }
    }

    #[test]
    fn decimation_keeps_one_tick_per_period() {
        let mut next = 0;
        let period = 10_000_000; // 100 Hz
        let kept: Vec<u64> = (0..50u64)
            .map(|k| k * 1_000_000) // 1 kHz ticks
            .filter(|&ns| due(ns, period, &mut next))
            .collect();
        assert_eq!(
            kept,
            vec![0, 10_000_000, 20_000_000, 30_000_000, 40_000_000]
        );
        // a coarse tick rate keeps every tick
        let mut next = 0;
        assert!((0..5u64).all(|k| due(k * 50_000_000, period, &mut next)));
    }

    #[test]
    fn rates_must_be_positive() {
        assert!(period_ns("viz_rate_hz", 0.0).is_err());
        assert!(period_ns("viz_rate_hz", f64::NAN).is_err());
        assert_eq!(period_ns("viz_rate_hz", 100.0).unwrap(), 10_000_000);
        assert_eq!(period_ns("tf_rate_hz", 3.0).unwrap(), 333_333_333);
    }
}
