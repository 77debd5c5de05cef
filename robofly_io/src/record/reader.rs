//! [`BagReader`]: the messages, metadata records and attachments of a bag folder across all
//! its files, in file order. Messages are streamed one file at a time, a chunk at a time:
//! memory does not grow with the bag.

use super::RecordError;
use super::info;
use super::scan::{self, Scanner, Tail};
use crate::wire::{self, RosMessage};
use mcap::records::Record;
use std::collections::{BTreeMap, HashMap};
use std::io::BufReader;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// A channel (topic) of a bag file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BagChannel {
    /// Topic (ROS name).
    pub topic: String,
    /// ROS type (the schema name), empty without a schema.
    pub type_name: String,
    /// The schema's text (`ros2msg` definition), empty without a schema.
    pub schema_text: String,
    /// Message encoding (`cdr`).
    pub message_encoding: String,
    /// Channel metadata (`offered_qos_profiles`).
    pub metadata: BTreeMap<String, String>,
}

/// One message of a bag.
#[derive(Debug, Clone)]
pub struct BagMessage {
    /// Index of its file in [`BagReader::files`].
    pub file_index: usize,
    /// Its channel.
    pub channel: Arc<BagChannel>,
    /// Sequence number given by the writer.
    pub sequence: u32,
    /// Log time (ns).
    pub log_time_ns: u64,
    /// Publish time (ns).
    pub publish_time_ns: u64,
    /// Serialized payload (encapsulation header + CDR).
    pub data: Vec<u8>,
}

impl BagMessage {
    /// Its topic.
    pub fn topic(&self) -> &str {
        &self.channel.topic
    }

    /// Decode the payload as `M`.
    pub fn decode<M: RosMessage>(&self) -> Result<M, RecordError> {
        Ok(wire::decode(&self.data)?)
    }

    /// Decode the payload as a `WrenchBatch` (also of the layout older recordings hold) and
    /// check it: an inconsistent batch is an error naming the topic and time.
    pub fn wrench_batch(&self) -> Result<wire::WrenchBatch, RecordError> {
        let b = wire::decode_wrench_batch(&self.data)?;
        match b.inconsistency() {
            None => Ok(b),
            Some(reason) => Err(RecordError::BadMessage {
                topic: self.topic().to_string(),
                log_time_ns: self.log_time_ns,
                reason,
            }),
        }
    }
}

/// An MCAP metadata record of a bag.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BagMetadata {
    /// Index of its file in [`BagReader::files`].
    pub file_index: usize,
    /// Record name (`robofly.run`, `condition/003`).
    pub name: String,
    /// Its string map.
    pub entries: BTreeMap<String, String>,
}

/// An attachment of a bag.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BagAttachment {
    /// Index of its file in [`BagReader::files`].
    pub file_index: usize,
    /// Name (`config/run.toml`).
    pub name: String,
    /// Media type.
    pub media_type: String,
    /// Log time (ns).
    pub log_time_ns: u64,
    /// Creation time (ns).
    pub create_time_ns: u64,
    /// Content.
    pub data: Vec<u8>,
}

/// Reads a bag folder (or a single `.mcap` file). Every file must be complete: a damaged
/// file ends the iteration with [`RecordError::NeedsRepair`].
#[derive(Debug, Clone)]
pub struct BagReader {
    dir: PathBuf,
    files: Vec<PathBuf>,
}

impl BagReader {
    /// Open a bag folder (its files in the order of `metadata.yaml`, then any other
    /// `*.mcap`) or one `.mcap` file.
    pub fn open(path: impl AsRef<Path>) -> Result<Self, RecordError> {
        let path = path.as_ref();
        if path.is_file() {
            return Ok(BagReader {
                dir: path.parent().unwrap_or(Path::new(".")).to_path_buf(),
                files: vec![path.to_path_buf()],
            });
        }
        if !path.is_dir() {
            return Err(RecordError::NotABag(path.to_path_buf()));
        }
        let files = info::bag_files(path)?;
        if files.is_empty() {
            return Err(RecordError::NotABag(path.to_path_buf()));
        }
        Ok(BagReader {
            dir: path.to_path_buf(),
            files,
        })
    }

    /// The bag folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The `.mcap` files in bag order.
    pub fn files(&self) -> &[PathBuf] {
        &self.files
    }

    /// All messages in file order (within a file, in write order).
    pub fn messages(&self) -> Messages {
        Messages {
            files: self.files.clone(),
            next_file: 0,
            current: None,
            done: false,
        }
    }

    /// All metadata records in file order. Read through the summary's metadata index where
    /// there is one (the data is not read).
    pub fn metadata(&self) -> Result<Vec<BagMetadata>, RecordError> {
        let mut out = Vec::new();
        for (file_index, path) in self.files.iter().enumerate() {
            let summary = scan::read_summary(path)?;
            let indexed = summary.as_ref().filter(|s| {
                s.statistics
                    .as_ref()
                    .is_some_and(|st| st.metadata_count as usize == s.metadata_indexes.len())
            });
            if let Some(s) = indexed {
                for m in &s.metadata_indexes {
                    match scan::read_record_at(path, m.offset, m.length)? {
                        Record::Metadata(r) => out.push(BagMetadata {
                            file_index,
                            name: r.name,
                            entries: r.metadata,
                        }),
                        _ => return Err(not_at_index(path, m.offset, "metadata")),
                    }
                }
                continue;
            }
            scan_records(path, |r| {
                if let Record::Metadata(m) = r {
                    out.push(BagMetadata {
                        file_index,
                        name: m.name,
                        entries: m.metadata,
                    });
                }
            })?;
        }
        Ok(out)
    }

    /// The topics of every file's channels (from the summary section, or by scanning a file
    /// without one).
    pub fn topics(&self) -> Result<std::collections::BTreeSet<String>, RecordError> {
        let mut out = std::collections::BTreeSet::new();
        for path in &self.files {
            if let Some(s) = scan::read_summary(path)?
                && !s.channels.is_empty()
            {
                out.extend(s.channels.into_iter().map(|c| c.topic));
                continue;
            }
            scan_records(path, |r| {
                if let Record::Channel(c) = r {
                    out.insert(c.topic);
                }
            })?;
        }
        Ok(out)
    }

    /// The last metadata record named `name` (a resumed condition is recorded again later).
    pub fn metadata_named(&self, name: &str) -> Result<Option<BagMetadata>, RecordError> {
        Ok(self.metadata()?.into_iter().rev().find(|m| m.name == name))
    }

    /// All attachments in file order (through the attachment index where there is one).
    pub fn attachments(&self) -> Result<Vec<BagAttachment>, RecordError> {
        let mut out = Vec::new();
        for (file_index, path) in self.files.iter().enumerate() {
            let summary = scan::read_summary(path)?;
            let indexed = summary.as_ref().filter(|s| {
                s.statistics
                    .as_ref()
                    .is_some_and(|st| st.attachment_count as usize == s.attachment_indexes.len())
            });
            let push = |out: &mut Vec<BagAttachment>, r: Record<'static>| {
                if let Record::Attachment { header, data, .. } = r {
                    out.push(BagAttachment {
                        file_index,
                        name: header.name,
                        media_type: header.media_type,
                        log_time_ns: header.log_time,
                        create_time_ns: header.create_time,
                        data: data.into_owned(),
                    });
                    true
                } else {
                    false
                }
            };
            if let Some(s) = indexed {
                for a in &s.attachment_indexes {
                    let r = scan::read_record_at(path, a.offset, a.length)?;
                    if !push(&mut out, r) {
                        return Err(not_at_index(path, a.offset, "attachment"));
                    }
                }
                continue;
            }
            scan_records(path, |r| {
                push(&mut out, r);
            })?;
        }
        Ok(out)
    }
}

fn not_at_index(path: &Path, offset: u64, what: &str) -> RecordError {
    RecordError::Corrupt {
        path: path.to_path_buf(),
        offset,
        reason: format!("the summary's {what} index does not point at a {what} record"),
    }
}

/// Call `f` with every data-section record of a file; the file must be complete.
fn scan_records(path: &Path, mut f: impl FnMut(Record<'static>)) -> Result<(), RecordError> {
    let mut sc = Scanner::open(path)?;
    while let Some(s) = sc.next_record()? {
        if !s.in_summary {
            f(s.record);
        }
    }
    check_complete(path, &sc)
}

fn check_complete<R: std::io::Read>(path: &Path, sc: &Scanner<R>) -> Result<(), RecordError> {
    check_checksums(path, sc)?;
    let tail = sc.tail().cloned().unwrap_or(Tail::Truncated { offset: 0 });
    if tail != Tail::Complete {
        return Err(RecordError::NeedsRepair {
            file: path.to_path_buf(),
            tail,
        });
    }
    Ok(())
}

/// The first checksum failure the scan has met so far, as an error naming the file.
fn check_checksums<R: std::io::Read>(path: &Path, sc: &Scanner<R>) -> Result<(), RecordError> {
    let what = if let Some(b) = sc.bad_chunks.first() {
        format!("the chunk at byte {} fails: {}", b.offset, b.reason)
    } else if let Some(b) = sc.bad_checksums.first() {
        format!("{} (byte {})", b.reason, b.offset)
    } else {
        return Ok(());
    };
    Err(RecordError::Checksum {
        file: path.to_path_buf(),
        what,
    })
}

struct FileMessages {
    index: usize,
    path: PathBuf,
    scanner: Scanner<BufReader<std::fs::File>>,
    schemas: HashMap<u16, (String, String)>,
    channels: HashMap<u16, Arc<BagChannel>>,
}

/// Iterator over the messages of a bag ([`BagReader::messages`]). Holds one file open at a
/// time; after an error it yields nothing more.
pub struct Messages {
    files: Vec<PathBuf>,
    next_file: usize,
    current: Option<FileMessages>,
    done: bool,
}

impl Messages {
    fn next_inner(&mut self) -> Result<Option<BagMessage>, RecordError> {
        loop {
            let Some(cur) = self.current.as_mut() else {
                let Some(path) = self.files.get(self.next_file) else {
                    return Ok(None);
                };
                self.current = Some(FileMessages {
                    index: self.next_file,
                    path: path.clone(),
                    scanner: Scanner::open(path)?,
                    schemas: HashMap::new(),
                    channels: HashMap::new(),
                });
                self.next_file += 1;
                continue;
            };
            let next = cur.scanner.next_record()?;
            // A damaged chunk is an error where it is met: the messages after it would
            // otherwise be read as if the ones in it had never been recorded.
            check_checksums(&cur.path, &cur.scanner)?;
            let Some(s) = next else {
                check_complete(&cur.path, &cur.scanner)?;
                self.current = None;
                continue;
            };
            if s.in_summary {
                continue;
            }
            match s.record {
                Record::Schema { header, data } => {
                    let text = String::from_utf8_lossy(&data).into_owned();
                    cur.schemas.insert(header.id, (header.name, text));
                }
                Record::Channel(c) => {
                    let (type_name, schema_text) =
                        cur.schemas.get(&c.schema_id).cloned().unwrap_or_default();
                    cur.channels.insert(
                        c.id,
                        Arc::new(BagChannel {
                            topic: c.topic,
                            type_name,
                            schema_text,
                            message_encoding: c.message_encoding,
                            metadata: c.metadata,
                        }),
                    );
                }
                Record::Message { header, data } => {
                    let Some(channel) = cur.channels.get(&header.channel_id) else {
                        return Err(RecordError::Corrupt {
                            path: cur.path.clone(),
                            offset: s.offset,
                            reason: format!("message on unknown channel {}", header.channel_id),
                        });
                    };
                    return Ok(Some(BagMessage {
                        file_index: cur.index,
                        channel: channel.clone(),
                        sequence: header.sequence,
                        log_time_ns: header.log_time,
                        publish_time_ns: header.publish_time,
                        data: data.into_owned(),
                    }));
                }
                _ => {}
            }
        }
    }
}

impl Iterator for Messages {
    type Item = Result<BagMessage, RecordError>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.done {
            return None;
        }
        match self.next_inner() {
            Ok(Some(m)) => Some(Ok(m)),
            Ok(None) => {
                self.done = true;
                None
            }
            Err(e) => {
                self.done = true;
                Some(Err(e))
            }
        }
    }
}

/// Wrench samples: (rig time ns, sensor wrench `[fx, fy, fz, tx, ty, tz]` in N and N·m).
pub type WrenchSamples = Vec<(i64, [f64; 6])>;

/// Wrench samples (rig time ns, sensor wrench `[fx, fy, fz, tx, ty, tz]` in N and N·m) of the
/// batched topic ([`crate::topics::WRENCH_BATCH`]), one vector per file of the bag, each
/// sorted by time with duplicate times removed. A resumed sweep restarts the rig clock, so
/// samples of different files must not be mixed: take a condition's samples from the file
/// its `condition/NNN` record is in ([`BagMetadata::file_index`]).
pub fn read_wrench_batches_by_file(
    path: impl AsRef<Path>,
) -> Result<Vec<WrenchSamples>, RecordError> {
    let reader = BagReader::open(path)?;
    let mut out: Vec<WrenchSamples> = vec![Vec::new(); reader.files().len()];
    for m in reader.messages() {
        let m = m?;
        if m.topic() != crate::topics::WRENCH_BATCH {
            continue;
        }
        let b = m.wrench_batch()?;
        let samples = &mut out[m.file_index];
        samples.extend(b.samples().map(|(t, w, _)| (t, w)));
    }
    for s in &mut out {
        s.sort_by_key(|s| s.0);
        s.dedup_by_key(|s| s.0);
    }
    Ok(out)
}

/// All wrench samples of the batched topic of a bag folder (or `.mcap` file), over all
/// files, sorted by time with duplicate times removed: what `sweep::read_wrench_batches`
/// returns for a single-file bag.
pub fn read_wrench_batches(path: impl AsRef<Path>) -> Result<WrenchSamples, RecordError> {
    let mut all: WrenchSamples = read_wrench_batches_by_file(path)?
        .into_iter()
        .flatten()
        .collect();
    all.sort_by_key(|s| s.0);
    all.dedup_by_key(|s| s.0);
    Ok(all)
}
