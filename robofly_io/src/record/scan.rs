//! Record-by-record reading of an MCAP file that may have been cut off at any byte: the
//! framing (opcode, length) is checked against the bytes that are really there before a
//! record is parsed, a chunk is yielded only whole (all its records parse and its CRC
//! matches), and where the file stops being valid is reported as a [`Tail`]. Every checksum
//! the file carries is verified on the way: each chunk's CRC (a chunk that fails is not
//! yielded, [`Scanner::bad_chunks`]), the data section's CRC (in the data end record), the
//! summary section's CRC (in the footer), and the opening and closing magic; a failure is
//! damage ([`Scanner::bad_checksums`]), never a silent pass.
//!
//! Memory is bounded by the largest record (a chunk or an attachment), not by the file.

use super::RecordError;
use mcap::records::{self, Record, op};
use std::collections::VecDeque;
use std::io::{Read, Seek, SeekFrom};
use std::path::{Path, PathBuf};

/// Length of the footer record plus the closing magic at the end of a complete file.
const FOOTER_AND_MAGIC: u64 = 1 + 8 + 20 + 8;

/// How an MCAP file ends.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Tail {
    /// Footer record and closing magic are present (a finished file).
    Complete,
    /// The file stops inside the record that starts at `offset` (or, at `offset` = length,
    /// between records but before the footer): what a kill leaves.
    Truncated {
        /// Byte offset of the first incomplete record.
        offset: u64,
    },
    /// The record at `offset` is complete by its length but cannot be parsed.
    Corrupt {
        /// Byte offset of the bad record.
        offset: u64,
        /// What is wrong.
        reason: String,
    },
}

impl Tail {
    /// Offset up to which the file is made of complete records (`len` for a complete file).
    pub fn valid_up_to(&self, len: u64) -> u64 {
        match self {
            Tail::Complete => len,
            Tail::Truncated { offset } | Tail::Corrupt { offset, .. } => *offset,
        }
    }
}

impl std::fmt::Display for Tail {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Tail::Complete => write!(f, "complete"),
            Tail::Truncated { offset } => write!(f, "cut off at byte {offset} (no footer)"),
            Tail::Corrupt { offset, reason } => write!(f, "bad record at byte {offset}: {reason}"),
        }
    }
}

/// A chunk that was complete by its length but did not decode (bad CRC, bad inner record).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BadChunk {
    /// Byte offset of the chunk record.
    pub offset: u64,
    /// What is wrong.
    pub reason: String,
    /// Log times (ns) of the first and last message it held, from its header (`None` if the
    /// header itself is damaged).
    pub log_times: Option<(u64, u64)>,
}

/// A checksum of a file that does not match its bytes (not a chunk: those are
/// [`BadChunk`]s).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BadChecksum {
    /// Byte offset of what it covers (0 for the opening magic and the data section).
    pub offset: u64,
    /// Which checksum and how it fails.
    pub reason: String,
}

/// One record read from a file.
#[derive(Debug)]
pub struct Scanned {
    /// Offset of the record, or of the chunk holding it.
    pub offset: u64,
    /// Whether it came from inside a chunk.
    pub in_chunk: bool,
    /// Whether it is in the summary section (after the data end record).
    pub in_summary: bool,
    /// The record.
    pub record: Record<'static>,
}

/// Reads the records of an MCAP stream of known length in file order, expanding chunks.
pub struct Scanner<R: Read> {
    input: R,
    path: PathBuf,
    len: u64,
    pos: u64,
    pending: VecDeque<Scanned>,
    buf: Vec<u8>,
    tail: Option<Tail>,
    started: bool,
    after_data_end: bool,
    /// Chunks dropped because they did not decode or failed their CRC.
    pub bad_chunks: Vec<BadChunk>,
    /// Other checksums that failed (data section, summary section, magic).
    pub bad_checksums: Vec<BadChecksum>,
    /// CRC of the bytes of the data section read so far (up to the data end record).
    data_crc: crc32fast::Hasher,
    /// CRC of the bytes of the summary section read so far (after the data end record).
    summary_crc: crc32fast::Hasher,
    /// Complete chunks read.
    pub chunks: u64,
}

impl Scanner<std::io::BufReader<std::fs::File>> {
    /// Scan a file.
    pub fn open(path: &Path) -> Result<Self, RecordError> {
        let io = |source| RecordError::Io {
            path: path.to_path_buf(),
            source,
        };
        let f = std::fs::File::open(path).map_err(io)?;
        let len = f.metadata().map_err(io)?.len();
        Ok(Scanner::new(
            std::io::BufReader::with_capacity(1 << 16, f),
            len,
            path,
        ))
    }
}

impl<R: Read> Scanner<R> {
    /// Scan `len` bytes of `input` (named `path` in errors).
    pub fn new(input: R, len: u64, path: &Path) -> Self {
        Scanner {
            input,
            path: path.to_path_buf(),
            len,
            pos: 0,
            pending: VecDeque::new(),
            buf: Vec::new(),
            tail: None,
            started: false,
            after_data_end: false,
            bad_chunks: Vec::new(),
            bad_checksums: Vec::new(),
            data_crc: crc32fast::Hasher::new(),
            summary_crc: crc32fast::Hasher::new(),
            chunks: 0,
        }
    }

    /// How the file ends; `None` until the scan is over.
    pub fn tail(&self) -> Option<&Tail> {
        self.tail.as_ref()
    }

    /// Length of the input (bytes).
    pub fn len(&self) -> u64 {
        self.len
    }

    /// Whether the input is empty.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    fn io(&self, source: std::io::Error) -> RecordError {
        RecordError::Io {
            path: self.path.clone(),
            source,
        }
    }

    fn read_exact(&mut self, n: usize) -> Result<(), RecordError> {
        self.buf.clear();
        self.buf.resize(n, 0);
        let r = self.input.read_exact(&mut self.buf);
        r.map_err(|e| self.io(e))?;
        self.pos += n as u64;
        Ok(())
    }

    /// The next record, `Ok(None)` at the end (then [`Self::tail`] says how the file ends).
    /// I/O errors are errors; damage is not, it ends the scan.
    pub fn next_record(&mut self) -> Result<Option<Scanned>, RecordError> {
        loop {
            if let Some(s) = self.pending.pop_front() {
                return Ok(Some(s));
            }
            if self.tail.is_some() {
                return Ok(None);
            }
            self.step()?;
        }
    }

    /// Read one top-level record (or the magic) and queue what it yields, or set the tail.
    fn step(&mut self) -> Result<(), RecordError> {
        let remaining = self.len - self.pos;
        if !self.started {
            let n = remaining.min(8) as usize;
            self.read_exact(n)?;
            self.data_crc.update(&self.buf);
            if self.buf[..] != mcap::MAGIC[..n] {
                // The magic with a few bits flipped, records after it: damage to report (and
                // repair); anything else is not MCAP.
                if !(n == 8 && remaining > 8 + 9 && magic_damaged(&self.buf)) {
                    return Err(RecordError::NotMcap(self.path.clone()));
                }
                self.bad_checksums.push(BadChecksum {
                    offset: 0,
                    reason: "the opening magic is damaged".into(),
                });
            }
            self.started = true;
            if n < 8 {
                self.tail = Some(Tail::Truncated { offset: 0 });
            }
            return Ok(());
        }
        let offset = self.pos;
        if remaining < 9 {
            self.tail = Some(Tail::Truncated { offset });
            return Ok(());
        }
        self.read_exact(9)?;
        let opcode = self.buf[0];
        let mut l = [0u8; 8];
        l.copy_from_slice(&self.buf[1..9]);
        let body_len = u64::from_le_bytes(l);
        if body_len > remaining - 9 {
            self.tail = Some(Tail::Truncated { offset });
            return Ok(());
        }
        let header = [self.buf[0], l[0], l[1], l[2], l[3], l[4], l[5], l[6], l[7]];
        self.read_exact(body_len as usize)?;
        self.hash_record(opcode, &header);
        let corrupt = |reason: String| Tail::Corrupt { offset, reason };
        if opcode == op::CHUNK {
            match decode_chunk(&self.buf) {
                Ok(records) => {
                    self.chunks += 1;
                    let in_summary = self.after_data_end;
                    self.pending
                        .extend(records.into_iter().map(|record| Scanned {
                            offset,
                            in_chunk: true,
                            in_summary,
                            record,
                        }));
                }
                Err((reason, log_times)) => self.bad_chunks.push(BadChunk {
                    offset,
                    reason,
                    log_times,
                }),
            }
            return Ok(());
        }
        let record = match mcap::parse_record(opcode, &self.buf) {
            Ok(r) => r.into_owned(),
            Err(e) => {
                self.tail = Some(corrupt(e.to_string()));
                return Ok(());
            }
        };
        let footer = matches!(record, Record::Footer(_));
        match &record {
            Record::DataEnd(d) => {
                let computed = self.data_crc.clone().finalize();
                if d.data_section_crc != 0 && d.data_section_crc != computed {
                    self.bad_checksums.push(BadChecksum {
                        offset: 0,
                        reason: format!(
                            "the data section fails its CRC (bytes 0..{offset}, recorded \
                             {:08x}, computed {computed:08x})",
                            d.data_section_crc
                        ),
                    });
                }
                self.after_data_end = true;
            }
            Record::Footer(f) if self.after_data_end => {
                let computed = self.summary_crc.clone().finalize();
                if f.summary_crc != 0 && f.summary_crc != computed {
                    self.bad_checksums.push(BadChecksum {
                        offset: if f.summary_start == 0 {
                            offset
                        } else {
                            f.summary_start
                        },
                        reason: format!(
                            "the summary section fails its CRC (recorded {:08x}, computed \
                             {computed:08x})",
                            f.summary_crc
                        ),
                    });
                }
            }
            _ => {}
        }
        let in_summary = self.after_data_end && !matches!(record, Record::DataEnd(_));
        self.pending.push_back(Scanned {
            offset,
            in_chunk: false,
            in_summary,
            record,
        });
        if footer {
            let after = self.pos;
            let n = (self.len - after).min(8) as usize;
            self.read_exact(n)?;
            self.tail = Some(if n == 8 && self.buf[..] == mcap::MAGIC[..] {
                Tail::Complete
            } else if self.buf[..] == mcap::MAGIC[..n] {
                Tail::Truncated { offset: after }
            } else {
                Tail::Corrupt {
                    offset: after,
                    reason: "the closing magic is damaged".into(),
                }
            });
        }
        Ok(())
    }
}

impl<R: Read> Scanner<R> {
    /// Add the record just read (its 9 header bytes and the body in `buf`) to the section
    /// CRC it belongs to: the data end record is in neither, the footer's CRC covers its own
    /// bytes up to the CRC field.
    fn hash_record(&mut self, opcode: u8, header: &[u8; 9]) {
        if opcode == op::DATA_END {
            return;
        }
        let hasher = if self.after_data_end {
            &mut self.summary_crc
        } else {
            &mut self.data_crc
        };
        hasher.update(header);
        if opcode == op::FOOTER {
            hasher.update(&self.buf[..self.buf.len().min(16)]);
        } else {
            hasher.update(&self.buf);
        }
    }
}

/// Whether 8 bytes are the MCAP magic with a few bits flipped (at most 3), not another format.
fn magic_damaged(b: &[u8]) -> bool {
    let flipped: u32 = b
        .iter()
        .zip(mcap::MAGIC.iter())
        .map(|(x, y)| (x ^ y).count_ones())
        .sum();
    (1..=3).contains(&flipped)
}

/// Why a chunk does not decode, and the log times its header gives (if it parses).
type ChunkDamage = (String, Option<(u64, u64)>);

/// All records of a chunk record body (its CRC checked), or why it does not decode.
fn decode_chunk(body: &[u8]) -> Result<Vec<Record<'static>>, ChunkDamage> {
    let (header, data) =
        match mcap::parse_record(op::CHUNK, body).map_err(|e| (e.to_string(), None))? {
            Record::Chunk { header, data } => (header, data),
            _ => return Err(("not a chunk".into(), None)),
        };
    let times = Some((header.message_start_time, header.message_end_time));
    if header.uncompressed_size > (1 << 34) {
        return Err((
            format!("implausible uncompressed size {}", header.uncompressed_size),
            times,
        ));
    }
    let reader = mcap::read::ChunkReader::new(header, &data).map_err(|e| (e.to_string(), times))?;
    let mut out = Vec::new();
    for r in reader {
        out.push(r.map_err(|e| (e.to_string(), times))?.into_owned());
    }
    Ok(out)
}

/// The summary section of a complete file, read from its end without reading the data.
#[derive(Debug, Default)]
pub struct FileSummary {
    /// Schema records.
    pub schemas: Vec<records::SchemaHeader>,
    /// Schema texts by schema id.
    pub schema_data: std::collections::HashMap<u16, Vec<u8>>,
    /// Channel records.
    pub channels: Vec<records::Channel>,
    /// The statistics record, if written.
    pub statistics: Option<records::Statistics>,
    /// Metadata index records.
    pub metadata_indexes: Vec<records::MetadataIndex>,
    /// Attachment index records.
    pub attachment_indexes: Vec<records::AttachmentIndex>,
    /// Chunk index records.
    pub chunk_indexes: Vec<records::ChunkIndex>,
}

/// Read the footer and summary section of a file. `Ok(None)` if the file does not end with a
/// valid footer, has no summary section, or the summary does not parse (then scan it).
pub fn read_summary(path: &Path) -> Result<Option<FileSummary>, RecordError> {
    let io = |source| RecordError::Io {
        path: path.to_path_buf(),
        source,
    };
    let mut f = std::fs::File::open(path).map_err(io)?;
    let len = f.metadata().map_err(io)?.len();
    if len < 8 + 9 + FOOTER_AND_MAGIC {
        return Ok(None);
    }
    let footer_at = len - FOOTER_AND_MAGIC;
    f.seek(SeekFrom::Start(footer_at)).map_err(io)?;
    let mut end = [0u8; FOOTER_AND_MAGIC as usize];
    f.read_exact(&mut end).map_err(io)?;
    if end[0] != op::FOOTER || end[1..9] != 20u64.to_le_bytes() || end[29..] != mcap::MAGIC[..] {
        return Ok(None);
    }
    let u64_at = |i: usize| {
        let mut b = [0u8; 8];
        b.copy_from_slice(&end[i..i + 8]);
        u64::from_le_bytes(b)
    };
    let summary_start = u64_at(9);
    let mut c = [0u8; 4];
    c.copy_from_slice(&end[25..29]);
    let crc = u32::from_le_bytes(c);
    if summary_start == 0 || summary_start < 8 || summary_start > footer_at {
        return Ok(None);
    }
    f.seek(SeekFrom::Start(summary_start)).map_err(io)?;
    let mut section = vec![0u8; (footer_at - summary_start) as usize];
    f.read_exact(&mut section).map_err(io)?;
    if crc != 0 {
        let mut h = crc32fast::Hasher::new();
        h.update(&section);
        h.update(&end[..25]);
        if h.finalize() != crc {
            return Ok(None);
        }
    }
    let mut s = FileSummary::default();
    let mut at = 0usize;
    while at < section.len() {
        if section.len() - at < 9 {
            return Ok(None);
        }
        let opcode = section[at];
        let mut l = [0u8; 8];
        l.copy_from_slice(&section[at + 1..at + 9]);
        let n = u64::from_le_bytes(l);
        if n > (section.len() - at - 9) as u64 {
            return Ok(None);
        }
        let body = &section[at + 9..at + 9 + n as usize];
        at += 9 + n as usize;
        let Ok(r) = mcap::parse_record(opcode, body) else {
            return Ok(None);
        };
        match r {
            Record::Schema { header, data } => {
                s.schema_data.insert(header.id, data.into_owned());
                s.schemas.push(header);
            }
            Record::Channel(c) => s.channels.push(c),
            Record::Statistics(st) => s.statistics = Some(st),
            Record::MetadataIndex(m) => s.metadata_indexes.push(m),
            Record::AttachmentIndex(a) => s.attachment_indexes.push(a),
            Record::ChunkIndex(c) => s.chunk_indexes.push(c),
            _ => {}
        }
    }
    Ok(Some(s))
}

/// Read the one record of `length` bytes (opcode and length included) at `offset`.
pub fn read_record_at(
    path: &Path,
    offset: u64,
    length: u64,
) -> Result<Record<'static>, RecordError> {
    let io = |source| RecordError::Io {
        path: path.to_path_buf(),
        source,
    };
    let mut f = std::fs::File::open(path).map_err(io)?;
    let file_len = f.metadata().map_err(io)?.len();
    let bad = |reason: &str| RecordError::Corrupt {
        path: path.to_path_buf(),
        offset,
        reason: reason.to_string(),
    };
    if length < 9 || offset.checked_add(length).is_none_or(|e| e > file_len) {
        return Err(bad("index points outside the file"));
    }
    f.seek(SeekFrom::Start(offset)).map_err(io)?;
    let mut buf = vec![0u8; length as usize];
    f.read_exact(&mut buf).map_err(io)?;
    let mut l = [0u8; 8];
    l.copy_from_slice(&buf[1..9]);
    if u64::from_le_bytes(l) != length - 9 {
        return Err(bad("index length does not match the record"));
    }
    mcap::parse_record(buf[0], &buf[9..])
        .map(Record::into_owned)
        .map_err(|e| bad(&e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn small_file() -> Vec<u8> {
        let mut out = std::io::Cursor::new(Vec::new());
        {
            let mut w = mcap::WriteOptions::new()
                .profile("ros2")
                .compression(None)
                .chunk_size(Some(64))
                .create(&mut out)
                .unwrap();
            let s = w.add_schema("a/msg/B", "ros2msg", b"int32 x").unwrap();
            let c = w.add_channel(s, "/t", "cdr", &Default::default()).unwrap();
            for i in 0..20u64 {
                let h = records::MessageHeader {
                    channel_id: c,
                    sequence: i as u32,
                    log_time: i,
                    publish_time: i,
                };
                w.write_to_known_channel(&h, &[i as u8; 16]).unwrap();
            }
            w.finish().unwrap();
        }
        out.into_inner()
    }

    fn messages(bytes: &[u8]) -> (Vec<u64>, Tail) {
        let mut s = Scanner::new(bytes, bytes.len() as u64, Path::new("mem"));
        let mut out = Vec::new();
        while let Some(r) = s.next_record().unwrap() {
            if let Record::Message { header, .. } = r.record {
                out.push(header.log_time);
            }
        }
        (out, s.tail().cloned().unwrap())
    }

    #[test]
    fn a_complete_file_scans_complete() {
        let b = small_file();
        let (m, t) = messages(&b);
        assert_eq!(m, (0..20).collect::<Vec<_>>());
        assert_eq!(t, Tail::Complete);
    }

    #[test]
    fn a_cut_file_yields_whole_chunks_only() {
        let b = small_file();
        let mut last = 0;
        for cut in 0..b.len() {
            let (m, t) = messages(&b[..cut]);
            assert!(matches!(t, Tail::Truncated { .. }), "{cut}: {t:?}");
            assert_eq!(m, (0..m.len() as u64).collect::<Vec<_>>(), "at {cut}");
            assert!(m.len() >= last, "fewer messages at a longer cut {cut}");
            last = m.len();
        }
        assert_eq!(last, 20);
    }

    #[test]
    fn a_flipped_chunk_byte_drops_that_chunk() {
        let mut b = small_file();
        // The payload of message 5 sits inside a chunk.
        let at = b.windows(16).position(|w| w == [5u8; 16]).unwrap();
        b[at] ^= 0xff;
        let mut s = Scanner::new(&b[..], b.len() as u64, Path::new("mem"));
        while s.next_record().unwrap().is_some() {}
        assert_eq!(s.bad_chunks.len(), 1);
        assert_eq!(s.tail(), Some(&Tail::Complete));
    }

    #[test]
    fn not_an_mcap_is_an_error() {
        let b = b"hello world, this is not MCAP";
        let mut s = Scanner::new(&b[..], b.len() as u64, Path::new("mem"));
        assert!(matches!(s.next_record(), Err(RecordError::NotMcap(_))));
    }
}
