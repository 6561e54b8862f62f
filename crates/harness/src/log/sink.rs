//! The log's writer thread. The recorder encodes every message on the caller's thread (the
//! simulation loop) and hands them, in batches, over a bounded queue to one thread that owns
//! the `mcap` writer: chunking, lz4 compression, CRCs and the file I/O run beside the
//! simulation instead of inside it.
//!
//! The writer receives exactly the calls it would receive without the thread, in the same
//! order, so the bytes are the same (test `log::the_threaded_writer_writes_the_same_bytes`).
//! The queue holds at most [`QUEUE`] batches of [`BATCH`] messages (some 35 ticks each), so
//! memory stays flat and the file lags the simulation by about a tenth of a second of sim; batch buffers go
//! back to the recorder for reuse, so a tick allocates nothing once they have grown. An error
//! of the writer (a full disk) ends its thread and is returned by the next call that hands it
//! work, or by [`Sink::finish`].

use std::io::{Seek, Write};
use std::sync::mpsc::{Receiver, SyncSender, sync_channel};
use std::thread::JoinHandle;

use mcap::records::{MessageHeader, Metadata};

use super::error::LogError;

/// Messages per batch: about 35 ticks of the default log (15 channels at 1 kHz, the 3-D ones at
/// 100 Hz), some 110 kB. Each hand-over may wake the sleeping writer, a system call of a few µs:
/// with 64-message batches the wake-ups were 3 % of the run (perf), with 512 under 0.5 %.
const BATCH: usize = 512;
/// Batches in flight between the recorder and the writer thread.
const QUEUE: usize = 2;

/// Messages encoded on the caller's thread: headers and their bytes back to back.
#[derive(Default)]
struct Batch {
    /// Each message's header and the end of its bytes in `bytes`.
    messages: Vec<(MessageHeader, usize)>,
    bytes: Vec<u8>,
}

impl Batch {
    fn clear(&mut self) {
        self.messages.clear();
        self.bytes.clear();
    }
}

/// Work for the writer thread, in the order the recorder was given it.
enum Work {
    Messages(Batch),
    Attachment {
        time: u64,
        name: String,
        media_type: String,
        data: Vec<u8>,
    },
    Metadata(Metadata),
}

/// The recorder's end of the writer thread.
pub(crate) struct Sink<W: Write + Seek + Send + 'static> {
    work: Option<SyncSender<Work>>,
    /// Emptied batches coming back from the writer.
    spare: Receiver<Batch>,
    thread: Option<JoinHandle<Result<mcap::Writer<W>, LogError>>>,
    batch: Batch,
}

impl<W: Write + Seek + Send + 'static> Sink<W> {
    /// Moves `mcap` (header, schemas and channels already written) to a new writer thread.
    pub(crate) fn new(mut mcap: mcap::Writer<W>) -> Result<Self, LogError> {
        let (work, inbox) = sync_channel::<Work>(QUEUE);
        let (give_back, spare) = sync_channel::<Batch>(QUEUE + 2);
        let thread = std::thread::Builder::new()
            .name("gaitlab-log".into())
            .spawn(move || {
                for w in inbox {
                    match w {
                        Work::Messages(mut b) => {
                            let mut start = 0;
                            for (header, end) in &b.messages {
                                mcap.write_to_known_channel(header, &b.bytes[start..*end])?;
                                start = *end;
                            }
                            b.clear();
                            // The recorder may have stopped asking for spares: not an error.
                            let _ = give_back.try_send(b);
                        }
                        Work::Attachment {
                            time,
                            name,
                            media_type,
                            data,
                        } => mcap.attach(&mcap::Attachment {
                            log_time: time,
                            create_time: time,
                            name,
                            media_type,
                            data: std::borrow::Cow::Owned(data),
                        })?,
                        Work::Metadata(m) => mcap.write_metadata(&m)?,
                    }
                }
                Ok(mcap)
            })
            .map_err(|e| LogError::Writer(format!("cannot start the log writer thread: {e}")))?;
        Ok(Sink {
            work: Some(work),
            spare,
            thread: Some(thread),
            batch: Batch::default(),
        })
    }

    /// Queues one message; hands the batch over when it is full.
    pub(crate) fn message(&mut self, header: MessageHeader, data: &[u8]) -> Result<(), LogError> {
        self.batch.bytes.extend_from_slice(data);
        self.batch.messages.push((header, self.batch.bytes.len()));
        if self.batch.messages.len() >= BATCH {
            self.flush()?;
        }
        Ok(())
    }

    /// Queues an attachment after the messages before it.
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

    /// Queues a metadata record after the messages before it.
    pub(crate) fn metadata(&mut self, m: Metadata) -> Result<(), LogError> {
        self.flush()?;
        self.send(Work::Metadata(m))
    }

    /// Hands the last messages over, waits for the writer and returns it (to finish the file).
    pub(crate) fn finish(mut self) -> Result<mcap::Writer<W>, LogError> {
        self.flush()?;
        self.work = None;
        self.join()
    }

    fn flush(&mut self) -> Result<(), LogError> {
        if self.batch.messages.is_empty() {
            return Ok(());
        }
        // A spare batch from the writer if one is back, else a new one (only while the
        // buffers are filling up at the start).
        let next = self.spare.try_recv().unwrap_or_default();
        let full = std::mem::replace(&mut self.batch, next);
        self.send(Work::Messages(full))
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

    fn join(&mut self) -> Result<mcap::Writer<W>, LogError> {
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
    /// A recorder dropped without `finish` (an error elsewhere) stops its thread: the queue is
    /// closed, the thread writes what it holds and ends.
    fn drop(&mut self) {
        self.work = None;
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}
