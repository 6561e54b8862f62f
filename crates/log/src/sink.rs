//! The log's writer thread. The recorder checks every tick and event on the caller's thread
//! (the simulation loop), copies its numbers, and hands them, in batches, over a bounded queue
//! to one thread that owns the encoder ([`Core`]) and the `mcap` writer: CDR encoding,
//! chunking, lz4 compression, CRCs and the file I/O all run beside the simulation instead of
//! inside it.
//!
//! The encoder receives exactly the calls it would receive without the thread, in the same
//! order, so the bytes are the same (test
//! `log::recorder::tests::the_writer_thread_writes_what_the_encoder_writes`). The queue holds at
//! most [`QUEUE`] batches of [`BATCH`] ticks, so memory stays flat and the file lags the
//! simulation by a few batches (at most some 0.15 s of sim); batch buffers go back to the
//! recorder for reuse, so a tick allocates nothing once they have grown. An error of the
//! writer (a full disk) ends its thread and is returned by the next call that hands it work, or
//! by [`Sink::finish`].

use std::io::{Seek, Write};
use std::ops::Range;
use std::sync::mpsc::{Receiver, SyncSender, sync_channel};
use std::thread::JoinHandle;

use model::NUM_JOINTS;
use nalgebra::{Isometry3, Vector3};

use mcap::records::Metadata;

use super::core::Core;
use super::error::LogError;
use super::tick::{LogEvent, LogTick};
use super::topic::Topic;

/// Ticks per batch: 32 ms of the default log, some 88 kB once encoded (32.4 MB over 11 800
/// ticks, docs/performance.md); a copied tick is about 1.6 kB (712 bytes of fixed
/// fields, clippy's size of `Item`, plus the shipped biped's 13 poses of 56 bytes and the
/// polygons' points). Each hand-over may wake the sleeping writer, a system call of a few µs.
const BATCH: usize = 32;
/// Batches in flight between the recorder and the writer thread.
const QUEUE: usize = 2;
/// Items (ticks and events) after which a batch is handed over even without [`BATCH`] ticks:
/// events alone (a run that only reports) keep the batch bounded too.
const MAX_ITEMS: usize = 4 * BATCH;

/// A [`LogTick`]'s numbers, its slices kept as ranges into the batch's shared buffers.
#[derive(Debug, Clone)]
struct CopiedTick {
    t: f64,
    poses: Range<usize>,
    q: [f64; NUM_JOINTS],
    qd: [f64; NUM_JOINTS],
    tau: [f64; NUM_JOINTS],
    q_planned: [f64; NUM_JOINTS],
    qd_planned: [f64; NUM_JOINTS],
    tau_planned: Option<[f64; NUM_JOINTS]>,
    zmp_measured: Option<Vector3<f64>>,
    zmp_planned: Vector3<f64>,
    foot_wrench_in_foot: [(Vector3<f64>, Vector3<f64>); 2],
    polygon_measured: Range<usize>,
    polygon_planned: Range<usize>,
    margin_measured: Option<f64>,
    margin_planned: f64,
}

/// What the writer is to encode, in the order the recorder was given it.
#[derive(Debug, Clone)]
#[allow(
    clippy::large_enum_variant,
    reason = "items live in a reused Vec; boxing the tick would allocate on every tick, and events are rare"
)]
enum Item {
    Tick(CopiedTick),
    Event(f64, LogEvent),
}

/// Ticks and events copied on the caller's thread.
#[derive(Debug, Default)]
struct Batch {
    items: Vec<Item>,
    ticks: usize,
    poses: Vec<Isometry3<f64>>,
    points: Vec<[f64; 2]>,
}

impl Batch {
    fn clear(&mut self) {
        self.items.clear();
        self.ticks = 0;
        self.poses.clear();
        self.points.clear();
    }

    fn push_tick(&mut self, tick: &LogTick<'_>) {
        let extend = |buf: &mut Vec<[f64; 2]>, pts: &[[f64; 2]]| {
            let start = buf.len();
            buf.extend_from_slice(pts);
            start..buf.len()
        };
        let start = self.poses.len();
        self.poses.extend_from_slice(tick.world_from_link);
        let poses = start..self.poses.len();
        let polygon_measured = extend(&mut self.points, tick.support_polygon_measured);
        let polygon_planned = extend(&mut self.points, tick.support_polygon_planned);
        self.items.push(Item::Tick(CopiedTick {
            t: tick.t,
            poses,
            q: *tick.q,
            qd: *tick.qd,
            tau: *tick.tau,
            q_planned: *tick.q_planned,
            qd_planned: *tick.qd_planned,
            tau_planned: tick.tau_planned.copied(),
            zmp_measured: tick.zmp_measured,
            zmp_planned: tick.zmp_planned,
            foot_wrench_in_foot: tick.foot_wrench_in_foot,
            polygon_measured,
            polygon_planned,
            margin_measured: tick.margin_measured,
            margin_planned: tick.margin_planned,
        }));
        self.ticks += 1;
    }

    /// Encodes the batch's items into `core`, in order.
    fn write<W: Write + Seek>(&self, core: &mut Core<W>) -> Result<(), LogError> {
        for item in &self.items {
            match item {
                Item::Tick(c) => core.tick(&LogTick {
                    t: c.t,
                    world_from_link: &self.poses[c.poses.clone()],
                    q: &c.q,
                    qd: &c.qd,
                    tau: &c.tau,
                    q_planned: &c.q_planned,
                    qd_planned: &c.qd_planned,
                    tau_planned: c.tau_planned.as_ref(),
                    zmp_measured: c.zmp_measured,
                    zmp_planned: c.zmp_planned,
                    foot_wrench_in_foot: c.foot_wrench_in_foot,
                    support_polygon_measured: &self.points[c.polygon_measured.clone()],
                    support_polygon_planned: &self.points[c.polygon_planned.clone()],
                    margin_measured: c.margin_measured,
                    margin_planned: c.margin_planned,
                })?,
                Item::Event(t, ev) => core.event(*t, ev)?,
            }
        }
        Ok(())
    }
}

/// Work for the writer thread, in the order the recorder was given it.
enum Work {
    Items(Batch),
    Attachment {
        time: u64,
        name: String,
        media_type: String,
        data: Vec<u8>,
    },
    Metadata(Metadata),
    /// A static point cloud at sim time 0 ([`Core::scene`]).
    Scene(Topic, Vec<[f32; 3]>),
}

/// The recorder's end of the writer thread.
pub(crate) struct Sink<W: Write + Seek + Send + 'static> {
    work: Option<SyncSender<Work>>,
    /// Emptied batches coming back from the writer.
    spare: Receiver<Batch>,
    thread: Option<JoinHandle<Result<Core<W>, LogError>>>,
    batch: Batch,
}

impl<W: Write + Seek + Send + 'static> Sink<W> {
    /// Moves `core` (header, schemas, channels and the robot description already written) to
    /// a new writer thread.
    pub(crate) fn new(mut core: Core<W>) -> Result<Self, LogError> {
        let (work, inbox) = sync_channel::<Work>(QUEUE);
        let (give_back, spare) = sync_channel::<Batch>(QUEUE + 2);
        let thread = std::thread::Builder::new()
            .name("gaitlab-log".into())
            .spawn(move || {
                for w in inbox {
                    match w {
                        Work::Items(mut b) => {
                            b.write(&mut core)?;
                            b.clear();
                            // The recorder may have stopped asking for spares: not an error.
                            let _ = give_back.try_send(b);
                        }
                        Work::Attachment {
                            time,
                            name,
                            media_type,
                            data,
                        } => core.attach(time, name, media_type, data)?,
                        Work::Metadata(m) => core.metadata(&m)?,
                        Work::Scene(topic, points) => core.scene(topic, &points)?,
                    }
                }
                Ok(core)
            })
            .map_err(|e| LogError::Writer(format!("cannot start the log writer thread: {e}")))?;
        Ok(Sink {
            work: Some(work),
            spare,
            thread: Some(thread),
            batch: Batch::default(),
        })
    }

    /// Queues a copy of one tick; hands the batch over when it is full.
    pub(crate) fn tick(&mut self, tick: &LogTick<'_>) -> Result<(), LogError> {
        self.batch.push_tick(tick);
        if self.batch.ticks >= BATCH || self.batch.items.len() >= MAX_ITEMS {
            self.flush()?;
        }
        Ok(())
    }

    /// Queues an event after the ticks before it.
    pub(crate) fn event(&mut self, t: f64, ev: &LogEvent) -> Result<(), LogError> {
        self.batch.items.push(Item::Event(t, ev.clone()));
        if self.batch.items.len() >= MAX_ITEMS {
            self.flush()?;
        }
        Ok(())
    }

    /// Queues an attachment after the ticks and events before it.
    pub(crate) fn attachment(
        &mut self,
        time: u64,
        name: &str,
        media_type: &str,
        data: &[u8],
    ) -> Result<(), LogError> {
        self.flush()?;
        self.send(Work::Attachment {
            time,
            name: name.to_string(),
            media_type: media_type.to_string(),
            data: data.to_vec(),
        })
    }

    /// Queues a static point cloud on `topic` at sim time 0, after the items before it.
    pub(crate) fn scene(&mut self, topic: Topic, points: Vec<[f32; 3]>) -> Result<(), LogError> {
        self.flush()?;
        self.send(Work::Scene(topic, points))
    }

    /// Queues a metadata record after the ticks and events before it.
    pub(crate) fn metadata(&mut self, m: Metadata) -> Result<(), LogError> {
        self.flush()?;
        self.send(Work::Metadata(m))
    }

    /// Hands the last items over, waits for the writer and returns the encoder (to finish
    /// the file).
    pub(crate) fn finish(mut self) -> Result<Core<W>, LogError> {
        self.flush()?;
        self.work = None;
        self.join()
    }

    fn flush(&mut self) -> Result<(), LogError> {
        if self.batch.items.is_empty() {
            return Ok(());
        }
        // A spare batch from the writer if one is back, else a new one (only while the
        // buffers are filling up at the start).
        let next = self.spare.try_recv().unwrap_or_default();
        let full = std::mem::replace(&mut self.batch, next);
        self.send(Work::Items(full))
    }

    fn send(&mut self, w: Work) -> Result<(), LogError> {
        let sent = self.work.as_ref().map(|tx| tx.send(w).is_ok());
        match sent {
            Some(true) => Ok(()),
            // The writer thread has stopped: it failed, and its error says why.
            _ => {
                self.work = None;
                match self.join() {
                    Err(e) => Err(e),
                    Ok(_) => Err(LogError::Writer(
                        "the log writer thread stopped early".into(),
                    )),
                }
            }
        }
    }

    fn join(&mut self) -> Result<Core<W>, LogError> {
        let thread = self
            .thread
            .take()
            .ok_or_else(|| LogError::Writer("the log writer thread has already ended".into()))?;
        thread
            .join()
            .map_err(|_| LogError::Writer("the log writer thread panicked".into()))?
    }
}

impl<W: Write + Seek + Send + 'static> Drop for Sink<W> {
    /// A recorder dropped without `finish` (an error elsewhere) stops its thread: the batch
    /// being filled is handed over, the queue closed, and the thread writes what it holds and
    /// ends (the file is then finished by the `mcap` writer's own drop).
    fn drop(&mut self) {
        let _ = self.flush();
        self.work = None;
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}
