//! The sync log: one record per controller period k with (k, t_k, y_k, u_k), appended as the
//! run goes (docs/protocol.md).
//!
//! Layout: the 8-byte magic `RUBSIMLG`, then frames. A frame is the payload length (u32 LE),
//! the postcard-encoded payload, and the CRC-32 of the payload (u32 LE). The first frame is the
//! [`LogHeader`] (with the number of periods the run plans), then one [`LogFrame::Record`] per
//! period k = 0, 1, 2, … in order, and last the [`LogFrame::End`] the writer adds when the run
//! stops, whatever stopped it. A crash loses at most the frame being written; a truncated or
//! corrupted frame, a record out of order (dropped, swapped, duplicated) and a log that ends
//! without its end frame are each reported with the frame's index, and every frame before still
//! reads.

use std::io::{Read, Write};

use serde::{Deserialize, Serialize};

use crate::{ActuatorCommand, SensorFrame, PROTOCOL_VERSION};

/// First bytes of every sync log.
pub const MAGIC: &[u8; 8] = b"RUBSIMLG";

/// Largest payload a frame may announce: anything longer is corruption, not a record.
const MAX_PAYLOAD: u32 = 4096;

/// What the log was recorded with.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LogHeader {
    /// [`PROTOCOL_VERSION`] of the writer.
    pub protocol_version: u32,
    /// FNV-1a 64 of the resolved scenario text (see [`scenario_hash`]).
    pub scenario_hash: u64,
    /// Controller period ΔtC [s].
    pub dt_controller: f64,
    /// Plant steps per controller period N.
    pub steps_per_period: u64,
    /// Controller periods the run plans: a complete log holds this many records.
    pub periods: u64,
}

/// A frame after the header.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum LogFrame {
    /// One controller period.
    Record(LogRecord),
    /// The last frame: how many records the writer wrote, and whether the run reached its end.
    End {
        /// Records written before this frame.
        records: u64,
        /// The run ran every planned period.
        complete: bool,
    },
}

/// One controller period: the frame y_k the plant published at t_k and the command it applies
/// from t_{k+1}: the controller's answer u_k, or, when u_k missed its deadline in a real-time
/// run with the miss policy hold, the command held from before (docs/realtime.md).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LogRecord {
    /// Sensor frame y_k (its k and t are the record's).
    pub frame: SensorFrame,
    /// The command applied over [t_{k+1}, t_{k+2}]: u_k, or the held one (its own k then is older).
    pub command: ActuatorCommand,
    /// u_k was not there at t_{k+1}: `command` is the last one applied, held for another period.
    pub held: bool,
}

/// FNV-1a, 64 bit, of the resolved scenario text: the same scenario gives the same hash on every
/// machine and in every run.
pub fn scenario_hash(text: &str) -> u64 {
    text.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3))
}

/// Why a log cannot be read further.
#[derive(Debug, thiserror::Error)]
pub enum LogError {
    /// An I/O error while reading the log.
    #[error("i/o: {0}")]
    Io(#[from] std::io::Error),
    /// The first 8 bytes are missing or are not [`MAGIC`].
    #[error("not a rubsim sync log (bad magic)")]
    BadMagic,
    /// The log ends inside a frame, or has no header: the writer stopped while writing it.
    #[error("frame {index} at byte {offset}: truncated (the writer stopped while writing it)")]
    Truncated {
        /// Index of the frame (0 the header, then the records).
        index: u64,
        /// Byte offset of the frame's start in the log, magic included.
        offset: u64,
    },
    /// A frame's stored CRC-32 does not match its payload: the frame is corrupted.
    #[error("frame {index} at byte {offset}: checksum mismatch (stored {stored:#010x}, computed {computed:#010x})")]
    Checksum {
        /// Index of the frame (0 the header, then the records).
        index: u64,
        /// Byte offset of the frame's start in the log, magic included.
        offset: u64,
        /// CRC-32 stored after the payload.
        stored: u32,
        /// CRC-32 of the payload as read.
        computed: u32,
    },
    /// A frame announces a payload length of 0 or above 4096 bytes (`MAX_PAYLOAD`): corruption, not a record.
    #[error("frame {index} at byte {offset}: implausible length {length}")]
    Length {
        /// Index of the frame (0 the header, then the records).
        index: u64,
        /// Byte offset of the frame's start in the log, magic included.
        offset: u64,
        /// The payload length announced [bytes].
        length: u32,
    },
    /// A frame's payload passes its checksum but does not decode (postcard) as a header or record.
    #[error("frame {index} at byte {offset}: cannot decode: {message}")]
    Decode {
        /// Index of the frame (0 the header, then the records).
        index: u64,
        /// Byte offset of the frame's start in the log, magic included.
        offset: u64,
        /// postcard's error message.
        message: String,
    },
    /// A record's period index is not the next one: a record was dropped, swapped or duplicated.
    #[error("frame {index} at byte {offset}: record of period k = {found} where k = {expected} belongs")]
    OutOfOrder {
        /// Index of the frame (0 the header, then the records).
        index: u64,
        /// Byte offset of the frame's start in the log, magic included.
        offset: u64,
        /// The period index the order asks for.
        expected: u64,
        /// The record's period index.
        found: u64,
    },
    /// The log ends after a record without the end frame: the writer stopped (was killed) or the
    /// log was cut at a frame boundary.
    #[error("the log ends after {records} records without its end frame: cut, or its writer was killed")]
    Unfinished {
        /// Records read.
        records: u64,
    },
    /// The end frame counts other records than the log holds, or frames follow it.
    #[error("frame {index} at byte {offset}: {problem}")]
    BadEnd {
        /// Index of the frame (0 the header, then the records).
        index: u64,
        /// Byte offset of the frame's start in the log, magic included.
        offset: u64,
        /// What is wrong with it.
        problem: String,
    },
    /// The header's protocol version is not this reader's [`PROTOCOL_VERSION`].
    #[error("log written with protocol version {found}, this reader speaks {expected}")]
    Version {
        /// The writer's protocol version, from the header.
        found: u32,
        /// This reader's [`PROTOCOL_VERSION`].
        expected: u32,
    },
}

/// Appends frames; each frame goes to the writer in one `write_all`, whole. The writer flushes
/// when told ([`Self::flush`]) and after the end frame: a reader of a log cut anywhere finds
/// whole frames up to the cut.
pub struct LogWriter<W: Write> {
    out: W,
    buffer: Vec<u8>,
}

impl<W: Write> LogWriter<W> {
    /// Writes the magic and the header, flushed.
    pub fn new(mut out: W, header: &LogHeader) -> std::io::Result<Self> {
        out.write_all(MAGIC)?;
        let mut w = Self { out, buffer: Vec::with_capacity(256) };
        w.frame(header)?;
        w.flush()?;
        Ok(w)
    }

    /// Appends one record.
    pub fn append(&mut self, record: &LogRecord) -> std::io::Result<()> {
        self.frame(&LogFrame::Record(*record))
    }

    /// Closes the log with its end frame: `records` written, and whether the run is complete;
    /// flushes.
    pub fn end(&mut self, records: u64, complete: bool) -> std::io::Result<()> {
        self.frame(&LogFrame::End { records, complete })?;
        self.flush()
    }

    /// Flushes the frames written so far.
    pub fn flush(&mut self) -> std::io::Result<()> {
        self.out.flush()
    }

    fn frame(&mut self, value: &impl Serialize) -> std::io::Result<()> {
        self.buffer.clear();
        self.buffer.extend_from_slice(&[0; 4]);
        let payload = postcard::to_extend(value, std::mem::take(&mut self.buffer))
            .map_err(|e| std::io::Error::other(e.to_string()))?;
        self.buffer = payload;
        let length = (self.buffer.len() - 4) as u32;
        self.buffer[..4].copy_from_slice(&length.to_le_bytes());
        let crc = crc32fast::hash(&self.buffer[4..]);
        self.buffer.extend_from_slice(&crc.to_le_bytes());
        self.out.write_all(&self.buffer)
    }

    /// The underlying writer.
    pub fn into_inner(self) -> W {
        self.out
    }
}

/// Reads a log frame by frame, verifying each and the order of the records.
pub struct LogReader<R: Read> {
    input: R,
    offset: u64,
    index: u64,
    /// Records read so far: the period index the next record must have.
    records: u64,
    /// The end frame, once read: (records, complete).
    end: Option<(u64, bool)>,
    /// The log's header.
    pub header: LogHeader,
}

impl<R: Read> LogReader<R> {
    /// Reads and checks the magic and the header (including the protocol version).
    pub fn new(mut input: R) -> Result<Self, LogError> {
        let mut magic = [0u8; 8];
        input.read_exact(&mut magic).map_err(|_| LogError::BadMagic)?;
        if &magic != MAGIC {
            return Err(LogError::BadMagic);
        }
        let mut reader =
            Self { input, offset: 8, index: 0, records: 0, end: None, header: LogHeader::default_unread() };
        let header: LogHeader = reader.next_frame()?.ok_or(LogError::Truncated { index: 0, offset: 8 })?;
        if header.protocol_version != PROTOCOL_VERSION {
            return Err(LogError::Version { found: header.protocol_version, expected: PROTOCOL_VERSION });
        }
        reader.header = header;
        Ok(reader)
    }

    /// The next record; `None` after the end frame. Records must come in period order.
    pub fn next_record(&mut self) -> Result<Option<LogRecord>, LogError> {
        let (index, offset) = (self.index, self.offset);
        match (self.end, self.next_frame::<LogFrame>()?) {
            (None, None) => Err(LogError::Unfinished { records: self.records }),
            (Some(_), None) => Ok(None),
            (Some(_), Some(_)) => {
                Err(LogError::BadEnd { index, offset, problem: "a frame after the end frame".into() })
            }
            (None, Some(LogFrame::Record(record))) => {
                if record.frame.k != self.records {
                    return Err(LogError::OutOfOrder { index, offset, expected: self.records, found: record.frame.k });
                }
                self.records += 1;
                Ok(Some(record))
            }
            (None, Some(LogFrame::End { records, complete })) => {
                if records != self.records {
                    let problem = format!("the end frame counts {records} records, the log holds {}", self.records);
                    return Err(LogError::BadEnd { index, offset, problem });
                }
                self.end = Some((records, complete));
                self.next_record()
            }
        }
    }

    /// After the last record: whether the run ran every period it planned.
    pub fn complete(&self) -> Option<bool> {
        self.end.map(|(_, complete)| complete)
    }

    fn next_frame<T: for<'de> Deserialize<'de>>(&mut self) -> Result<Option<T>, LogError> {
        let (index, offset) = (self.index, self.offset);
        let mut length = [0u8; 4];
        match read_fully(&mut self.input, &mut length)? {
            0 => return Ok(None),
            4 => {}
            _ => return Err(LogError::Truncated { index, offset }),
        }
        let length = u32::from_le_bytes(length);
        if length == 0 || length > MAX_PAYLOAD {
            return Err(LogError::Length { index, offset, length });
        }
        let mut payload = vec![0u8; length as usize + 4];
        if read_fully(&mut self.input, &mut payload)? != payload.len() {
            return Err(LogError::Truncated { index, offset });
        }
        let (data, crc) = payload.split_at(length as usize);
        let stored = u32::from_le_bytes(crc.try_into().expect("four bytes"));
        let computed = crc32fast::hash(data);
        if stored != computed {
            return Err(LogError::Checksum { index, offset, stored, computed });
        }
        let (value, rest) =
            postcard::take_from_bytes(data).map_err(|e| LogError::Decode { index, offset, message: e.to_string() })?;
        // A frame is one value: bytes after it are not ours, however well their checksum agrees.
        if !rest.is_empty() {
            let message = format!("{} bytes after the value", rest.len());
            return Err(LogError::Decode { index, offset, message });
        }
        self.offset += 8 + length as u64;
        self.index += 1;
        Ok(Some(value))
    }
}

impl LogHeader {
    fn default_unread() -> Self {
        Self { protocol_version: 0, scenario_hash: 0, dt_controller: 0.0, steps_per_period: 0, periods: 0 }
    }
}

/// Reads until `buf` is full or the input ends; returns the bytes read.
fn read_fully(input: &mut impl Read, buf: &mut [u8]) -> std::io::Result<usize> {
    let mut filled = 0;
    while filled < buf.len() {
        match input.read(&mut buf[filled..])? {
            0 => break,
            n => filled += n,
        }
    }
    Ok(filled)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn header() -> LogHeader {
        LogHeader {
            protocol_version: PROTOCOL_VERSION,
            scenario_hash: scenario_hash("x = 1"),
            dt_controller: 1e-4,
            steps_per_period: 10,
            periods: 1000,
        }
    }

    fn record(k: u64) -> LogRecord {
        let t = k as f64 * 1e-4;
        LogRecord {
            frame: SensorFrame {
                k,
                t,
                rotor_x: 1e-4 * t.sin(),
                rotor_y: -0.0,
                ring_x: f64::MIN_POSITIVE,
                ring_y: 3.0,
                encoder_angle: 52.3 * t,
            },
            command: ActuatorCommand { k, current_x: 0.1, current_y: -1.0 / 3.0, phase: 2 },
            held: k % 7 == 3,
        }
    }

    fn log(n: u64) -> Vec<u8> {
        let mut w = LogWriter::new(Vec::new(), &header()).unwrap();
        for k in 0..n {
            w.append(&record(k)).unwrap();
        }
        w.end(n, false).unwrap();
        w.into_inner()
    }

    fn read_all(bytes: &[u8]) -> (Vec<LogRecord>, Option<LogError>) {
        let mut r = LogReader::new(bytes).unwrap();
        let mut out = Vec::new();
        loop {
            match r.next_record() {
                Ok(Some(rec)) => out.push(rec),
                Ok(None) => return (out, None),
                Err(e) => return (out, Some(e)),
            }
        }
    }

    #[test]
    fn records_round_trip_bit_for_bit() {
        let bytes = log(100);
        let (records, error) = read_all(&bytes);
        assert!(error.is_none());
        assert_eq!(records.len(), 100);
        for (k, r) in records.iter().enumerate() {
            let expected = record(k as u64);
            assert_eq!(r.frame.rotor_y.to_bits(), expected.frame.rotor_y.to_bits(), "sign of zero");
            assert_eq!(r, &expected);
        }
        assert_eq!(LogReader::new(&bytes[..]).unwrap().header, header());
    }

    /// The byte ranges of the frames after the magic: header, records, end.
    fn frames(bytes: &[u8]) -> Vec<std::ops::Range<usize>> {
        let mut out = Vec::new();
        let mut at = 8;
        while at < bytes.len() {
            let length = u32::from_le_bytes(bytes[at..at + 4].try_into().unwrap()) as usize;
            out.push(at..at + 8 + length);
            at += 8 + length;
        }
        out
    }

    #[test]
    fn a_truncated_last_record_is_detected_and_the_rest_reads() {
        let bytes = log(10);
        let f = frames(&bytes);
        let last_record = f[10].clone();
        for cut in 1..last_record.len() {
            let (records, error) = read_all(&bytes[..last_record.end - cut]);
            assert_eq!(records.len(), 9, "cut {cut}");
            assert!(matches!(error, Some(LogError::Truncated { index: 10, .. })), "cut {cut}: {error:?}");
        }
    }

    /// A log cut exactly between two frames is not clean: its end frame is missing.
    #[test]
    fn a_log_cut_at_a_frame_boundary_is_unfinished() {
        let bytes = log(10);
        let f = frames(&bytes);
        for kept in [0, 5, 10] {
            let (records, error) = read_all(&bytes[..f[kept].end]);
            assert_eq!(records.len(), kept);
            assert!(matches!(error, Some(LogError::Unfinished { records }) if records == kept as u64), "{error:?}");
        }
        let (records, error) = read_all(&bytes);
        assert_eq!((records.len(), error.is_none()), (10, true));
    }

    /// Dropped, swapped and duplicated records are reported at the first frame out of order.
    #[test]
    fn records_out_of_order_are_named_with_their_frame() {
        let bytes = log(10);
        let f = frames(&bytes);
        let splice = |order: &[usize]| {
            let mut out = bytes[..8].to_vec();
            for &i in order {
                out.extend_from_slice(&bytes[f[i].clone()]);
            }
            out
        };
        let end = f.len() - 1;
        // Frame i holds period i − 1.
        let dropped = splice(&[0, 1, 2, 3, 5, 6, 7, 8, 9, 10, end]);
        let swapped = splice(&[0, 1, 2, 4, 3, 5, 6, 7, 8, 9, 10, end]);
        let duplicated = splice(&[0, 1, 2, 3, 3, 4, 5, 6, 7, 8, 9, 10, end]);
        for (name, log, expected, found) in
            [("dropped", dropped, 3, 4), ("swapped", swapped, 2, 3), ("duplicated", duplicated, 3, 2)]
        {
            let (records, error) = read_all(&log);
            assert_eq!(records.len() as u64, expected, "{name}");
            assert!(
                matches!(error, Some(LogError::OutOfOrder { expected: e, found: k, .. }) if e == expected && k == found),
                "{name}: {error:?}"
            );
        }
    }

    #[test]
    fn an_end_frame_that_miscounts_or_is_followed_is_refused() {
        let mut w = LogWriter::new(Vec::new(), &header()).unwrap();
        w.append(&record(0)).unwrap();
        w.end(2, true).unwrap();
        let (_, error) = read_all(&w.into_inner());
        assert!(matches!(error, Some(LogError::BadEnd { .. })), "{error:?}");
        let mut w = LogWriter::new(Vec::new(), &header()).unwrap();
        w.end(0, false).unwrap();
        w.append(&record(0)).unwrap();
        let (_, error) = read_all(&w.into_inner());
        assert!(matches!(error, Some(LogError::BadEnd { .. })), "{error:?}");
    }

    /// A record with bytes appended and its length and checksum made to match (issue 31, item
    /// 11) was read as the record: now it is a decode error at its frame.
    #[test]
    fn trailing_bytes_in_a_frame_are_refused_whatever_its_checksum() {
        let bytes = log(10);
        let f = frames(&bytes);
        let record = f[5].clone();
        let mut data = bytes[record.start + 4..record.end - 4].to_vec();
        data.extend_from_slice(&[0xAB, 0xCD]);
        let mut crafted = bytes[..record.start].to_vec();
        crafted.extend_from_slice(&(data.len() as u32).to_le_bytes());
        crafted.extend_from_slice(&data);
        crafted.extend_from_slice(&crc32fast::hash(&data).to_le_bytes());
        crafted.extend_from_slice(&bytes[record.end..]);
        let (records, error) = read_all(&crafted);
        assert_eq!(records.len(), 4);
        assert!(
            matches!(&error, Some(LogError::Decode { index: 5, message, .. }) if message == "2 bytes after the value"),
            "{error:?}"
        );
    }

    #[test]
    fn a_flipped_bit_is_a_checksum_error_at_its_record() {
        let mut bytes = log(10);
        let at = frames(&bytes)[10].end - 30;
        bytes[at] ^= 0x10;
        let (records, error) = read_all(&bytes);
        assert_eq!(records.len(), 9);
        assert!(matches!(error, Some(LogError::Checksum { index: 10, .. })), "{error:?}");
    }

    #[test]
    fn other_files_and_versions_are_rejected() {
        assert!(matches!(LogReader::new(&b"not a log at all"[..]), Err(LogError::BadMagic)));
        let mut w =
            LogWriter::new(Vec::new(), &LogHeader { protocol_version: PROTOCOL_VERSION + 1, ..header() }).unwrap();
        w.append(&record(0)).unwrap();
        let bytes = w.into_inner();
        assert!(matches!(LogReader::new(&bytes[..]), Err(LogError::Version { .. })));
    }

    #[test]
    fn the_scenario_hash_is_fnv1a() {
        // Reference values of FNV-1a 64.
        assert_eq!(scenario_hash(""), 0xcbf29ce484222325);
        assert_eq!(scenario_hash("a"), 0xaf63dc4c8601ec8c);
    }
}
