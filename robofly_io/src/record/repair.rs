//! Recovery of a bag whose writer died: every complete record of a damaged `.mcap` (cut off
//! at any byte, a chunk that does not decode) is copied, in order, into a new valid file;
//! the damaged original is kept beside it; `metadata.yaml` is rewritten from the files.
//!
//! A chunk that fails its CRC is dropped with its messages, and so is every metadata record
//! that describes messages logged in its span (a record with `start_ns` and `end_ns` entries,
//! such as a sweep's `condition/NNN`): what such a record vouches for is no longer all there,
//! so the record goes, and a resume runs that part again.

use super::RecordError;
use super::info::{self, FileStats, TopicStats};
use super::inspect;
use super::scan::{BadChecksum, BadChunk, Scanner, Tail};
use super::writer::ensure_unlocked;
use mcap::records::Record;
use std::collections::{BTreeMap, HashMap};
use std::io::{Read, Seek, Write};
use std::path::{Path, PathBuf};

/// Records copied (or found, for an intact file).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct RecordCounts {
    /// Schema records.
    pub schemas: u64,
    /// Channel records.
    pub channels: u64,
    /// Messages.
    pub messages: u64,
    /// Metadata records.
    pub metadata: u64,
    /// Attachments.
    pub attachments: u64,
}

/// What [`recover`] kept and dropped.
#[derive(Debug, Clone)]
pub struct Recovered {
    /// Records kept.
    pub kept: RecordCounts,
    /// Complete chunks read.
    pub chunks: u64,
    /// Chunks that were complete by length but did not decode or failed their CRC (dropped
    /// with their records).
    pub bad_chunks: Vec<BadChunk>,
    /// Other checksums of the input that failed (data section, summary section, magic).
    pub bad_checksums: Vec<BadChecksum>,
    /// Metadata records dropped because they describe messages of a dropped chunk (their
    /// names: `condition/003`).
    pub dropped_records: Vec<String>,
    /// Messages whose channel record was lost (dropped).
    pub orphan_messages: u64,
    /// Other records that could not be carried over (conflicting schema or channel ids,
    /// unknown opcodes).
    pub other_dropped: u64,
    /// How the input ended.
    pub tail: Tail,
    /// Input length (bytes).
    pub input_bytes: u64,
    /// Counts and times of what was kept (`name` empty).
    pub stats: FileStats,
}

impl Recovered {
    /// Bytes after the last complete record (lost).
    pub fn dropped_bytes(&self) -> u64 {
        self.input_bytes - self.tail.valid_up_to(self.input_bytes)
    }
}

/// Copy every complete record of the MCAP stream `input` (`len` bytes, possibly cut off at
/// any byte, without summary or footer) into a new, valid MCAP written to `output`: schemas,
/// channels, the messages of every chunk that decodes, metadata records and attachments, in
/// their order, with fresh chunks, indexes, summary and footer. `chunk_bytes` is the target
/// chunk size of the output. The input must start with (a prefix of) the MCAP magic.
pub fn recover<R: Read, W: Write + Seek>(
    input: R,
    len: u64,
    name: &Path,
    output: W,
    chunk_bytes: u64,
) -> Result<Recovered, RecordError> {
    let mut sc = Scanner::new(input, len, name);
    let mcap_err = |source| RecordError::Mcap {
        path: name.to_path_buf(),
        source,
    };
    let first = sc.next_record()?;
    let (profile, library) = match &first {
        Some(s) => match &s.record {
            Record::Header(h) => (h.profile.clone(), h.library.clone()),
            _ => ("ros2".to_string(), String::new()),
        },
        None => ("ros2".to_string(), String::new()),
    };
    let library = if library.is_empty() {
        concat!("robofly ", env!("CARGO_PKG_VERSION"), " (repaired)").to_string()
    } else {
        format!(
            "{library} (repaired by robofly {})",
            env!("CARGO_PKG_VERSION")
        )
    };
    let mut w = mcap::WriteOptions::new()
        .profile(profile)
        .library(library)
        .compression(Some(mcap::Compression::Zstd))
        .chunk_size(Some(chunk_bytes.max(1)))
        .create(output)
        .map_err(mcap_err)?;
    let mut kept = RecordCounts::default();
    let mut orphan_messages = 0u64;
    let mut other_dropped = 0u64;
    let mut schemas: HashMap<u16, String> = HashMap::new();
    // channel id -> (topic, type, qos)
    let mut channels: BTreeMap<u16, (String, String, String)> = BTreeMap::new();
    let mut counts: BTreeMap<u16, u64> = BTreeMap::new();
    let mut bounds: Option<(u64, u64)> = None;
    let mut lost = LostSpans::default();
    let mut dropped_records = Vec::new();
    let mut next = first;
    while let Some(s) = next {
        lost.update(&sc.bad_chunks, &s.record);
        if !s.in_summary {
            match s.record {
                Record::Schema { header, data } => {
                    // A repeated definition is allowed by MCAP; the writer checks it is equal.
                    match w.add_schema_with_id(header.id, &header.name, &header.encoding, &data) {
                        Ok(_) => {
                            if schemas.insert(header.id, header.name).is_none() {
                                kept.schemas += 1;
                            }
                        }
                        Err(_) => other_dropped += 1,
                    }
                }
                Record::Channel(c) => {
                    let known = c.schema_id == 0 || schemas.contains_key(&c.schema_id);
                    if !known {
                        other_dropped += 1;
                    } else {
                        match w.add_channel_with_id(
                            c.id,
                            c.schema_id,
                            &c.topic,
                            &c.message_encoding,
                            &c.metadata,
                        ) {
                            Ok(_) => {
                                let ty = schemas.get(&c.schema_id).cloned().unwrap_or_default();
                                let qos = c
                                    .metadata
                                    .get("offered_qos_profiles")
                                    .cloned()
                                    .unwrap_or_default();
                                if channels.insert(c.id, (c.topic, ty, qos)).is_none() {
                                    kept.channels += 1;
                                }
                            }
                            Err(_) => other_dropped += 1,
                        }
                    }
                }
                Record::Message { header, data } => {
                    if channels.contains_key(&header.channel_id) {
                        w.write_to_known_channel(&header, &data).map_err(mcap_err)?;
                        kept.messages += 1;
                        *counts.entry(header.channel_id).or_default() += 1;
                        let t = header.log_time;
                        bounds = Some(bounds.map_or((t, t), |(a, b)| (a.min(t), b.max(t))));
                    } else {
                        orphan_messages += 1;
                    }
                }
                Record::Metadata(m) if lost.covers(&m.metadata) => dropped_records.push(m.name),
                Record::Metadata(m) => {
                    w.write_metadata(&m).map_err(mcap_err)?;
                    kept.metadata += 1;
                }
                Record::Attachment { header, data, .. } => {
                    w.attach(&mcap::Attachment {
                        log_time: header.log_time,
                        create_time: header.create_time,
                        name: header.name,
                        media_type: header.media_type,
                        data,
                    })
                    .map_err(mcap_err)?;
                    kept.attachments += 1;
                }
                Record::Unknown { .. } => other_dropped += 1,
                // Indexes, statistics, data end, footer: rebuilt by the writer.
                _ => {}
            }
        }
        next = sc.next_record()?;
    }
    w.finish().map_err(mcap_err)?;
    let mut topics: Vec<TopicStats> = Vec::new();
    for (id, (topic, ty, qos)) in &channels {
        let n = counts.get(id).copied().unwrap_or(0);
        match topics.iter_mut().find(|t| &t.name == topic) {
            Some(t) => t.count += n,
            None => topics.push(TopicStats {
                name: topic.clone(),
                type_name: ty.clone(),
                qos_yaml: qos.clone(),
                type_hash: String::new(),
                count: n,
            }),
        }
    }
    Ok(Recovered {
        kept,
        chunks: sc.chunks,
        bad_chunks: sc.bad_chunks.clone(),
        bad_checksums: sc.bad_checksums.clone(),
        dropped_records,
        orphan_messages,
        other_dropped,
        tail: sc.tail().cloned().unwrap_or(Tail::Truncated { offset: 0 }),
        input_bytes: len,
        stats: FileStats {
            name: String::new(),
            messages: kept.messages,
            bounds,
            topics,
        },
    })
}

/// The log-time spans (ns) of the dropped chunks met so far: from a chunk's header, or, where
/// the header is damaged too, from the last message before it to the first message after it.
#[derive(Debug, Default)]
struct LostSpans {
    /// Bad chunks accounted for.
    seen: usize,
    spans: Vec<(u64, u64)>,
    /// A chunk without times: its span starts at the last message time before it and ends
    /// at the next message's.
    open_from: Option<u64>,
    last_time: u64,
}

impl LostSpans {
    /// Account for the bad chunks met before `next`, the record the scan yields now.
    fn update(&mut self, bad: &[BadChunk], next: &Record<'_>) {
        for b in &bad[self.seen..] {
            match b.log_times {
                Some(span) => self.spans.push(span),
                None => {
                    self.open_from.get_or_insert(self.last_time);
                }
            }
        }
        self.seen = bad.len();
        if let Record::Message { header, .. } = next {
            if let Some(from) = self.open_from.take() {
                self.spans.push((from, header.log_time));
            }
            self.last_time = header.log_time;
        }
    }

    /// Whether a metadata record's `start_ns`..`end_ns` overlaps a lost span.
    fn covers(&self, entries: &BTreeMap<String, String>) -> bool {
        let get = |k: &str| entries.get(k).and_then(|v| v.parse::<i64>().ok());
        let (Some(a), Some(b)) = (get("start_ns"), get("end_ns")) else {
            return false;
        };
        let (a, b) = (a.max(0) as u64, b.max(0) as u64);
        self.spans.iter().any(|&(x, y)| x <= b && a <= y) || self.open_from.is_some_and(|x| x <= b)
    }
}

/// What repair did to one file.
#[derive(Debug, Clone)]
pub enum FileAction {
    /// The file was complete and undamaged; left as it was.
    Intact,
    /// The file was rewritten; the damaged original is kept at `damaged`.
    Rewritten {
        /// Where the original went.
        damaged: PathBuf,
        /// What was kept and dropped.
        recovered: Box<Recovered>,
    },
}

/// One file of a [`RepairReport`].
#[derive(Debug, Clone)]
pub struct FileRepair {
    /// The file.
    pub path: PathBuf,
    /// What was done.
    pub action: FileAction,
    /// Messages in the file now.
    pub messages: u64,
}

/// What [`repair_bag`] did.
#[derive(Debug, Clone)]
pub struct RepairReport {
    /// The bag folder.
    pub dir: PathBuf,
    /// Every file in bag order.
    pub files: Vec<FileRepair>,
    /// Whether `metadata.yaml` was missing or disagreed with the files before.
    pub metadata_was_stale: bool,
}

impl RepairReport {
    /// Whether anything was changed.
    pub fn changed(&self) -> bool {
        self.metadata_was_stale
            || self
                .files
                .iter()
                .any(|f| matches!(f.action, FileAction::Rewritten { .. }))
    }
}

impl std::fmt::Display for RepairReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(f, "bag {}:", self.dir.display())?;
        for r in &self.files {
            let name = r
                .path
                .file_name()
                .map(|n| n.to_string_lossy())
                .unwrap_or_default();
            match &r.action {
                FileAction::Intact => writeln!(f, "  {name}: intact, {} messages", r.messages)?,
                FileAction::Rewritten { damaged, recovered } => {
                    let k = &recovered.kept;
                    writeln!(
                        f,
                        "  {name}: {}; rewritten, original kept as {}",
                        recovered.tail,
                        damaged
                            .file_name()
                            .map(|n| n.to_string_lossy())
                            .unwrap_or_default()
                    )?;
                    writeln!(
                        f,
                        "    kept {} messages, {} schemas, {} channels, {} metadata records, \
                         {} attachments from {} complete chunks",
                        k.messages,
                        k.schemas,
                        k.channels,
                        k.metadata,
                        k.attachments,
                        recovered.chunks
                    )?;
                    writeln!(
                        f,
                        "    dropped {} trailing bytes, {} bad chunk(s), {} orphan message(s), \
                         {} other record(s)",
                        recovered.dropped_bytes(),
                        recovered.bad_chunks.len(),
                        recovered.orphan_messages,
                        recovered.other_dropped
                    )?;
                    for b in &recovered.bad_checksums {
                        writeln!(f, "    damaged: {} (byte {})", b.reason, b.offset)?;
                    }
                    for b in &recovered.bad_chunks {
                        writeln!(
                            f,
                            "    dropped the chunk at byte {}: {}",
                            b.offset, b.reason
                        )?;
                    }
                    if !recovered.dropped_records.is_empty() {
                        writeln!(
                            f,
                            "    dropped {} record(s) whose messages were in a dropped chunk: {} \
                             (a sweep's `--resume` runs them again)",
                            recovered.dropped_records.len(),
                            recovered.dropped_records.join(", ")
                        )?;
                    }
                }
            }
        }
        writeln!(
            f,
            "  metadata.yaml: {}",
            if self.metadata_was_stale {
                "rewritten (was missing or stale)"
            } else {
                "rewritten (was up to date)"
            }
        )
    }
}

fn unique_damaged_name(path: &Path) -> PathBuf {
    let base = format!("{}.damaged", path.display());
    let mut p = PathBuf::from(&base);
    let mut k = 1;
    while p.exists() {
        p = PathBuf::from(format!("{base}.{k}"));
        k += 1;
    }
    p
}

/// Repair one `.mcap` file in place if it is damaged: the recovered file is written beside
/// it, fsynced, the original is linked (or copied) to `<file>.damaged`, and the recovered
/// file is renamed over the original, so that at every moment `<file>` is either the old or
/// the new file.
pub fn repair_file(path: &Path) -> Result<FileRepair, RecordError> {
    ensure_unlocked(path)?;
    let report = inspect::verify_file(path)?;
    if report.is_complete() {
        return Ok(FileRepair {
            path: path.to_path_buf(),
            action: FileAction::Intact,
            messages: report.stats.messages,
        });
    }
    let io = |p: &Path| {
        let p = p.to_path_buf();
        move |source| RecordError::Io { path: p, source }
    };
    let tmp = PathBuf::from(format!("{}.repair-tmp", path.display()));
    let input = std::fs::File::open(path).map_err(io(path))?;
    let len = input.metadata().map_err(io(path))?.len();
    let recovered = {
        let out = std::fs::File::create(&tmp).map_err(io(&tmp))?;
        let mut out = std::io::BufWriter::new(out);
        let r = recover(
            std::io::BufReader::with_capacity(1 << 16, input),
            len,
            path,
            &mut out,
            super::BagOptions::default().chunk_bytes,
        );
        let r = match r {
            Ok(r) => r,
            Err(e) => {
                drop(out);
                let _ = std::fs::remove_file(&tmp);
                return Err(e);
            }
        };
        let f = out.into_inner().map_err(|e| io(&tmp)(e.into_error()))?;
        f.sync_all().map_err(io(&tmp))?;
        r
    };
    let damaged = unique_damaged_name(path);
    if std::fs::hard_link(path, &damaged).is_err() {
        std::fs::copy(path, &damaged).map_err(io(&damaged))?;
    }
    std::fs::rename(&tmp, path).map_err(io(path))?;
    if let Some(dir) = path.parent() {
        info::sync_dir(dir)?;
    }
    Ok(FileRepair {
        path: path.to_path_buf(),
        action: FileAction::Rewritten {
            damaged,
            recovered: Box::new(recovered.clone()),
        },
        messages: recovered.kept.messages,
    })
}

/// Repair a bag folder after its writer died or a bit of it rotted: every `.mcap` file that
/// is cut off or fails a checksum (each is read whole and verified) is rewritten with all its
/// complete, undamaged records ([`repair_file`]) and `metadata.yaml` is rewritten from the
/// files (counts, times, every file listed). A complete bag is left as it is (only
/// `metadata.yaml` is rewritten). Fails with [`RecordError::InUse`] while a writer is alive.
pub fn repair_bag(dir: impl AsRef<Path>) -> Result<RepairReport, RecordError> {
    let dir = dir.as_ref();
    if !dir.is_dir() {
        return Err(RecordError::NotABag(dir.to_path_buf()));
    }
    let before = inspect::verify_bag(dir)?;
    let metadata_was_stale = !matches!(before.yaml, inspect::YamlState::Agrees { .. });
    let mut files = Vec::new();
    for f in &before.files {
        files.push(repair_file(&f.path)?);
    }
    let any_rewritten = files
        .iter()
        .any(|f| matches!(f.action, FileAction::Rewritten { .. }));
    let mut stats = Vec::new();
    for f in &files {
        stats.push(inspect::inspect_file(&f.path)?.stats);
    }
    let state = if any_rewritten || metadata_was_stale {
        "repaired"
    } else {
        match &before.yaml {
            inspect::YamlState::Agrees { state } if !state.is_empty() && state != "recording" => {
                state.as_str()
            }
            _ => "finished",
        }
    };
    info::write_atomically(dir, &info::render(&stats, state)?, true)?;
    Ok(RepairReport {
        dir: dir.to_path_buf(),
        files,
        metadata_was_stale,
    })
}
