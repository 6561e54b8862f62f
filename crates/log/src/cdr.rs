//! A plain little-endian CDR encoder (the XCDR1 byte layout that ROS 2 `cdr` channels use).
//!
//! Every message starts with the 4-byte encapsulation header `00 01 00 00` (CDR,
//! little-endian). Primitives are aligned to their own size, counted from the first byte after
//! that header. Strings are a `u32` length that counts a trailing NUL, the bytes, then the NUL.
//! Sequences are a `u32` element count followed by the elements. The buffer is reused from one
//! message to the next, so encoding does not allocate once it has grown to the largest message.

/// The encapsulation header of a little-endian plain CDR payload.
const ENCAPSULATION_LE: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

/// `builtin_interfaces/msg/Time`: seconds and nanoseconds of an epoch time.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Stamp {
    /// Whole seconds since the Unix epoch.
    pub(crate) sec: i32,
    /// Nanoseconds within the second, `0..1_000_000_000`.
    pub(crate) nanosec: u32,
}

impl Stamp {
    /// Splits epoch nanoseconds; `None` when the seconds do not fit the ROS 2 `int32`.
    pub(crate) fn from_ns(ns: u64) -> Option<Stamp> {
        let sec = i32::try_from(ns / 1_000_000_000).ok()?;
        Some(Stamp {
            sec,
            nanosec: (ns % 1_000_000_000) as u32,
        })
    }
}

/// A reusable CDR output buffer.
#[derive(Debug, Default)]
pub(crate) struct CdrWriter {
    buf: Vec<u8>,
}

impl CdrWriter {
    /// An empty writer with room for `capacity` bytes.
    pub(crate) fn with_capacity(capacity: usize) -> CdrWriter {
        CdrWriter {
            buf: Vec::with_capacity(capacity),
        }
    }

    /// Starts a new message: clears the buffer and writes the encapsulation header.
    pub(crate) fn begin(&mut self) {
        self.buf.clear();
        self.buf.extend_from_slice(&ENCAPSULATION_LE);
    }

    /// The encoded message, encapsulation header included.
    pub(crate) fn bytes(&self) -> &[u8] {
        &self.buf
    }

    /// Bytes written so far, encapsulation header included.
    pub(crate) fn len(&self) -> usize {
        self.buf.len()
    }

    /// Replaces the message by `bytes` (a whole message, encapsulation header included).
    pub(crate) fn load(&mut self, bytes: &[u8]) {
        self.buf.clear();
        self.buf.extend_from_slice(bytes);
    }

    /// Overwrites the stamp written at byte `at` (as [`CdrWriter::stamp`] wrote it there).
    pub(crate) fn put_stamp(&mut self, at: usize, stamp: Stamp) {
        self.buf[at..at + 4].copy_from_slice(&stamp.sec.to_le_bytes());
        self.buf[at + 4..at + 8].copy_from_slice(&stamp.nanosec.to_le_bytes());
    }

    /// Overwrites the `float64`s written back to back from byte `at`.
    pub(crate) fn put_f64s(&mut self, at: usize, v: &[f64]) {
        for (dst, x) in self.buf[at..at + 8 * v.len()].chunks_exact_mut(8).zip(v) {
            dst.copy_from_slice(&x.to_le_bytes());
        }
    }

    /// Pads with zeros to a multiple of `n` bytes after the encapsulation header.
    fn align(&mut self, n: usize) {
        let pos = self.buf.len() - ENCAPSULATION_LE.len();
        let pad = (n - pos % n) % n;
        self.buf.resize(self.buf.len() + pad, 0);
    }

    /// `uint8` / `byte`.
    pub(crate) fn u8(&mut self, v: u8) {
        self.buf.push(v);
    }

    /// `bool` (one byte, 0 or 1).
    pub(crate) fn bool(&mut self, v: bool) {
        self.buf.push(u8::from(v));
    }

    /// `uint32`.
    pub(crate) fn u32(&mut self, v: u32) {
        self.align(4);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    /// `int32`.
    pub(crate) fn i32(&mut self, v: i32) {
        self.align(4);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    /// `float32`.
    pub(crate) fn f32(&mut self, v: f32) {
        self.align(4);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    /// `float64`.
    pub(crate) fn f64(&mut self, v: f64) {
        self.align(8);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    /// A sequence length (`u32`); the caller writes the elements.
    pub(crate) fn seq_len(&mut self, n: usize) {
        self.u32(u32::try_from(n).expect("CDR sequence longer than u32::MAX"));
    }

    /// `string`.
    pub(crate) fn string(&mut self, s: &str) {
        self.seq_len(s.len() + 1);
        self.buf.extend_from_slice(s.as_bytes());
        self.buf.push(0);
    }

    /// `float64[]`.
    #[cfg(test)]
    pub(crate) fn f64_seq(&mut self, v: &[f64]) {
        self.seq_len(v.len());
        for &x in v {
            self.f64(x);
        }
    }

    /// Raw little-endian `float32` bytes inside a `uint8[]` blob (no alignment).
    pub(crate) fn blob_f32(&mut self, v: f32) {
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    /// `builtin_interfaces/Time`.
    pub(crate) fn stamp(&mut self, stamp: Stamp) {
        self.i32(stamp.sec);
        self.u32(stamp.nanosec);
    }

    /// `std_msgs/Header`: stamp and frame id.
    pub(crate) fn header(&mut self, stamp: Stamp, frame_id: &str) {
        self.stamp(stamp);
        self.string(frame_id);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn alignment_counts_from_after_the_encapsulation_header() {
        let mut c = CdrWriter::default();
        c.begin();
        c.u8(7);
        c.f64(1.5);
        c.u8(1);
        c.u32(9);
        let b = c.bytes();
        assert_eq!(&b[..4], &ENCAPSULATION_LE);
        assert_eq!(b[4], 7);
        assert!(
            b[5..12].iter().all(|&x| x == 0),
            "7 bytes of padding before the f64"
        );
        assert_eq!(&b[12..20], &1.5f64.to_le_bytes());
        assert_eq!(b[20], 1);
        assert_eq!(&b[24..28], &9u32.to_le_bytes());
        assert_eq!(b.len(), 28);
    }

    #[test]
    fn strings_count_their_nul() {
        let mut c = CdrWriter::default();
        c.begin();
        c.string("ab");
        assert_eq!(c.bytes(), &[0, 1, 0, 0, 3, 0, 0, 0, b'a', b'b', 0]);
        c.begin();
        c.string("");
        assert_eq!(c.bytes(), &[0, 1, 0, 0, 1, 0, 0, 0, 0]);
    }

    #[test]
    fn stamps_split_epoch_nanoseconds() {
        let s = Stamp::from_ns(1_000_000_001_500_000_000).unwrap();
        assert_eq!(
            s,
            Stamp {
                sec: 1_000_000_001,
                nanosec: 500_000_000
            }
        );
        assert_eq!(Stamp::from_ns(1 << 62), None);
    }
}
