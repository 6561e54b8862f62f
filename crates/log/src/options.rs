//! Recorder settings: message rates, compression, time base.

/// Chunk compression of the MCAP file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum LogCompression {
    /// Uncompressed chunks (about 3× larger than lz4).
    None,
    /// LZ4 frame compression (the default; Foxglove and Rerun both read it).
    #[default]
    Lz4,
}

/// Settings of a [`super::Recorder`]. `RecorderOptions::default()` is what `gaitlab run` uses.
#[derive(Debug, Clone, PartialEq)]
pub struct RecorderOptions {
    /// Rate of `/tf`, Hz; `None` (the default) logs every tick. A rate writes the first tick
    /// and then the first tick at or after each multiple of the period in sim time.
    pub tf_rate_hz: Option<f64>,
    /// Rate of the 3-D-only channels `/viz/zmp` and `/support_polygon/{measured,planned}`,
    /// Hz. Default 100.
    pub viz_rate_hz: f64,
    /// Chunk compression. Default [`LogCompression::Lz4`].
    pub compression: LogCompression,
    /// Target uncompressed chunk size, bytes. Default 1 MiB (1 048 576).
    pub chunk_size: u64,
    /// Epoch time of sim time 0, ns: every `log_time`, `publish_time` and `header.stamp` is
    /// `epoch_offset_ns + round(t · 10⁹)`. Default [`DEFAULT_EPOCH_OFFSET_NS`].
    pub epoch_offset_ns: u64,
    /// Whether the writer may seek back over what it wrote (default `true`); `false` for a
    /// stream such as a FIFO, where the MCAP writer buffers each chunk in memory instead.
    pub seekable: bool,
}

/// Default epoch of sim time 0: the Unix epoch itself, so every timestamp *is* sim time in ns,
/// as in a simulator's `/clock` (ROS `use_sim_time` logs start near 0 too). Viewers that read
/// `log_time` as a date then show elapsed time: Rerun's time axis reads 00:00:01, 00:00:02 …
/// (its date part is 1970-01-01), Foxglove's seconds display reads sim seconds. Fixed, so that
/// logs are reproducible byte for byte.
pub const DEFAULT_EPOCH_OFFSET_NS: u64 = 0;

/// Default rate of the 3-D-only channels, Hz.
pub const DEFAULT_VIZ_RATE_HZ: f64 = 100.0;

impl Default for RecorderOptions {
    fn default() -> Self {
        RecorderOptions {
            tf_rate_hz: None,
            viz_rate_hz: DEFAULT_VIZ_RATE_HZ,
            compression: LogCompression::Lz4,
            chunk_size: 1 << 20,
            epoch_offset_ns: DEFAULT_EPOCH_OFFSET_NS,
            seekable: true,
        }
    }
}
