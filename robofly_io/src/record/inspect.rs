//! What a bag folder holds and whether it is complete: per file from its summary section when
//! the file is finished (cheap), else from a scan of its complete records.

use super::RecordError;
use super::info::{self, FileStats, TopicStats};
use super::scan::{self, BadChecksum, BadChunk, Scanner, Tail};
use mcap::records::Record;
use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};

/// A channel with its schema, as needed to declare it again in another file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ChannelDef {
    /// Topic.
    pub topic: String,
    /// Schema name (the ROS type).
    pub type_name: String,
    /// Schema encoding (`ros2msg`).
    pub schema_encoding: String,
    /// Schema text.
    pub schema: Vec<u8>,
    /// Message encoding (`cdr`).
    pub message_encoding: String,
    /// Channel metadata (`offered_qos_profiles`).
    pub metadata: BTreeMap<String, String>,
}

impl ChannelDef {
    /// The rosbag2 QoS text of the channel.
    pub fn qos_yaml(&self) -> &str {
        self.metadata
            .get("offered_qos_profiles")
            .map_or("", String::as_str)
    }
    /// The channel's RIHS01 type hash: its `topic_type_hash` metadata (as rosbag2 writes it),
    /// else computed from a `ros2msg` schema; empty if neither is there.
    pub fn type_hash(&self) -> String {
        match self.metadata.get(TOPIC_TYPE_HASH) {
            Some(h) if !h.is_empty() => h.clone(),
            _ if self.schema_encoding == "ros2msg" => crate::wire::type_hash::rihs01(
                &self.type_name,
                &String::from_utf8_lossy(&self.schema),
            )
            .unwrap_or_default(),
            _ => String::new(),
        }
    }
}

/// Channel metadata key of the RIHS01 type hash (rosbag2's MCAP storage plugin).
pub const TOPIC_TYPE_HASH: &str = "topic_type_hash";

/// An attachment's name, media type and size.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct AttachmentInfo {
    /// Name.
    pub name: String,
    /// Media type.
    pub media_type: String,
    /// Size (bytes).
    pub bytes: u64,
}

/// What one `.mcap` file of a bag holds.
#[derive(Debug, Clone)]
pub struct FileReport {
    /// The file.
    pub path: PathBuf,
    /// Its size (bytes).
    pub bytes: u64,
    /// How it ends.
    pub tail: Tail,
    /// Chunks that do not decode or fail their CRC (skipped).
    pub bad_chunks: Vec<BadChunk>,
    /// Other checksums that fail (data section, summary section, magic).
    pub bad_checksums: Vec<BadChecksum>,
    /// Counts and times (of what is readable).
    pub stats: FileStats,
    /// Channels in id order.
    pub channels: Vec<ChannelDef>,
    /// Names of the metadata records in file order.
    pub metadata_names: Vec<String>,
    /// Attachments in file order.
    pub attachments: Vec<AttachmentInfo>,
    /// Complete chunks (scanned files only; from the chunk index otherwise).
    pub chunks: u64,
}

impl FileReport {
    /// Whether the file is finished and undamaged (readable by every MCAP reader). Of a file
    /// described from its summary ([`inspect_file`]) the chunks were not read: only
    /// [`verify_file`] knows.
    pub fn is_complete(&self) -> bool {
        self.tail == Tail::Complete && self.bad_chunks.is_empty() && self.bad_checksums.is_empty()
    }

    /// Every checksum failure of the file, one line each, naming the file, where, and which
    /// checksum.
    pub fn damage(&self) -> Vec<String> {
        let name = self.path.display();
        let mut out: Vec<String> = self
            .bad_checksums
            .iter()
            .map(|b| format!("{name}: {} (byte {})", b.reason, b.offset))
            .collect();
        out.extend(
            self.bad_chunks
                .iter()
                .map(|b| format!("{name}: chunk at byte {}: {}", b.offset, b.reason)),
        );
        out
    }
}

/// The size of `path` (bytes).
fn file_len(path: &Path) -> Result<u64, RecordError> {
    Ok(std::fs::metadata(path)
        .map_err(|source| RecordError::Io {
            path: path.to_path_buf(),
            source,
        })?
        .len())
}

/// Describe one file and verify every checksum in it: the whole file is read, each chunk
/// decompressed and checked against its CRC, the data and summary sections against theirs.
pub fn verify_file(path: &Path) -> Result<FileReport, RecordError> {
    let bytes = file_len(path)?;
    scan_file(path, bytes)
}

/// Describe one file: from its summary section when it is finished (cheap: no chunk is read,
/// so no chunk CRC is checked — [`verify_file`] does), else from a scan of its records.
pub fn inspect_file(path: &Path) -> Result<FileReport, RecordError> {
    let bytes = file_len(path)?;
    if let Some(s) = scan::read_summary(path)?
        && let Some(st) = &s.statistics
        && s.metadata_indexes.len() == st.metadata_count as usize
        && s.attachment_indexes.len() == st.attachment_count as usize
        && s.channels.len() >= st.channel_count as usize
        && s.schemas.len() >= usize::from(st.schema_count)
    {
        let schemas: HashMap<u16, (&str, &str)> = s
            .schemas
            .iter()
            .map(|h| (h.id, (h.name.as_str(), h.encoding.as_str())))
            .collect();
        let mut channels = s.channels.clone();
        channels.sort_by_key(|c| c.id);
        let defs: Vec<(u16, ChannelDef)> = channels
            .iter()
            .map(|c| {
                let (name, enc) = schemas.get(&c.schema_id).copied().unwrap_or(("", ""));
                (
                    c.id,
                    ChannelDef {
                        topic: c.topic.clone(),
                        type_name: name.to_string(),
                        schema_encoding: enc.to_string(),
                        schema: s.schema_data.get(&c.schema_id).cloned().unwrap_or_default(),
                        message_encoding: c.message_encoding.clone(),
                        metadata: c.metadata.clone(),
                    },
                )
            })
            .collect();
        let stats = file_stats(
            path,
            &defs,
            &st.channel_message_counts,
            (st.message_count > 0).then_some((st.message_start_time, st.message_end_time)),
        );
        return Ok(FileReport {
            path: path.to_path_buf(),
            bytes,
            tail: Tail::Complete,
            bad_chunks: Vec::new(),
            bad_checksums: Vec::new(),
            stats,
            channels: defs.into_iter().map(|(_, d)| d).collect(),
            metadata_names: s.metadata_indexes.iter().map(|m| m.name.clone()).collect(),
            attachments: s
                .attachment_indexes
                .iter()
                .map(|a| AttachmentInfo {
                    name: a.name.clone(),
                    media_type: a.media_type.clone(),
                    bytes: a.data_size,
                })
                .collect(),
            chunks: s.chunk_indexes.len() as u64,
        });
    }
    scan_file(path, bytes)
}

fn scan_file(path: &Path, bytes: u64) -> Result<FileReport, RecordError> {
    let mut sc = Scanner::open(path)?;
    let mut schemas: HashMap<u16, (String, String, Vec<u8>)> = HashMap::new();
    let mut channels: BTreeMap<u16, ChannelDef> = BTreeMap::new();
    let mut counts: BTreeMap<u16, u64> = BTreeMap::new();
    let mut bounds: Option<(u64, u64)> = None;
    let mut metadata_names = Vec::new();
    let mut attachments = Vec::new();
    while let Some(s) = sc.next_record()? {
        if s.in_summary {
            continue;
        }
        match s.record {
            Record::Schema { header, data } => {
                schemas.insert(header.id, (header.name, header.encoding, data.into_owned()));
            }
            Record::Channel(c) => {
                let (name, enc, data) = schemas.get(&c.schema_id).cloned().unwrap_or_default();
                channels.entry(c.id).or_insert(ChannelDef {
                    topic: c.topic,
                    type_name: name,
                    schema_encoding: enc,
                    schema: data,
                    message_encoding: c.message_encoding,
                    metadata: c.metadata,
                });
            }
            Record::Message { header, .. } if channels.contains_key(&header.channel_id) => {
                *counts.entry(header.channel_id).or_default() += 1;
                let t = header.log_time;
                bounds = Some(bounds.map_or((t, t), |(a, b)| (a.min(t), b.max(t))));
            }
            Record::Metadata(m) => metadata_names.push(m.name),
            Record::Attachment { header, data, .. } => attachments.push(AttachmentInfo {
                name: header.name,
                media_type: header.media_type,
                bytes: data.len() as u64,
            }),
            _ => {}
        }
    }
    let defs: Vec<(u16, ChannelDef)> = channels.into_iter().collect();
    let stats = file_stats(path, &defs, &counts, bounds);
    Ok(FileReport {
        path: path.to_path_buf(),
        bytes,
        tail: sc.tail().cloned().unwrap_or(Tail::Truncated { offset: 0 }),
        bad_chunks: sc.bad_chunks.clone(),
        bad_checksums: sc.bad_checksums.clone(),
        stats,
        channels: defs.into_iter().map(|(_, d)| d).collect(),
        metadata_names,
        attachments,
        chunks: sc.chunks,
    })
}

fn file_stats(
    path: &Path,
    defs: &[(u16, ChannelDef)],
    counts: &BTreeMap<u16, u64>,
    bounds: Option<(u64, u64)>,
) -> FileStats {
    let mut topics: Vec<TopicStats> = Vec::new();
    for (id, d) in defs {
        let n = counts.get(id).copied().unwrap_or(0);
        match topics.iter_mut().find(|t| t.name == d.topic) {
            Some(t) => t.count += n,
            None => topics.push(TopicStats {
                name: d.topic.clone(),
                type_name: d.type_name.clone(),
                qos_yaml: d.qos_yaml().to_string(),
                type_hash: d.type_hash(),
                count: n,
            }),
        }
    }
    FileStats {
        name: path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default(),
        messages: topics.iter().map(|t| t.count).sum(),
        bounds,
        topics,
    }
}

/// What `metadata.yaml` says compared with the files.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum YamlState {
    /// There is no `metadata.yaml` (rosbag2 readers cannot open the folder).
    Missing,
    /// It does not parse.
    Unreadable(String),
    /// It lists the files and counts the messages they hold.
    Agrees {
        /// `custom_data` state (`recording`, `finished`, `repaired`), empty if absent.
        state: String,
    },
    /// It disagrees with the files (stale after a kill, or files added by hand).
    Stale {
        /// Messages it counts.
        yaml_messages: u64,
        /// Files it lists.
        yaml_files: Vec<String>,
        /// `custom_data` state.
        state: String,
    },
}

/// What a bag folder holds.
#[derive(Debug, Clone)]
pub struct BagStatus {
    /// The folder.
    pub dir: PathBuf,
    /// Its files in bag order.
    pub files: Vec<FileReport>,
    /// `metadata.yaml` against the files.
    pub yaml: YamlState,
}

impl BagStatus {
    /// Whether every file is complete and `metadata.yaml` agrees with them: every rosbag2
    /// reader opens the folder as it is.
    pub fn is_complete(&self) -> bool {
        self.files.iter().all(FileReport::is_complete)
            && matches!(self.yaml, YamlState::Agrees { .. })
    }

    /// Topics over all files.
    pub fn topics(&self) -> Vec<TopicStats> {
        let stats: Vec<FileStats> = self.files.iter().map(|f| f.stats.clone()).collect();
        info::merge_topics(&stats)
    }
}

/// Describe a bag folder (or a single `.mcap` file), each finished file from its summary
/// (no chunk is read: [`verify_bag`] checks every checksum).
pub fn inspect_bag(path: &Path) -> Result<BagStatus, RecordError> {
    describe_bag(path, inspect_file)
}

/// Describe a bag folder (or a single `.mcap` file) and verify every checksum of every file
/// ([`verify_file`]): what `robofly bag info --check`, repair, resume and merge rely on.
pub fn verify_bag(path: &Path) -> Result<BagStatus, RecordError> {
    describe_bag(path, verify_file)
}

fn describe_bag(
    path: &Path,
    inspect_file: fn(&Path) -> Result<FileReport, RecordError>,
) -> Result<BagStatus, RecordError> {
    if path.is_file() {
        return Ok(BagStatus {
            dir: path.parent().unwrap_or(Path::new(".")).to_path_buf(),
            files: vec![inspect_file(path)?],
            yaml: YamlState::Missing,
        });
    }
    if !path.is_dir() {
        return Err(RecordError::NotABag(path.to_path_buf()));
    }
    let files = match info::bag_files(path) {
        Ok(f) => f,
        Err(RecordError::BadMetadataYaml { .. }) => {
            // List the .mcap files without the unreadable metadata.yaml.
            let mut v: Vec<PathBuf> = std::fs::read_dir(path)
                .map_err(|source| RecordError::Io {
                    path: path.to_path_buf(),
                    source,
                })?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.extension().is_some_and(|x| x == "mcap"))
                .collect();
            v.sort_by_key(|p| (info::file_number(p), p.clone()));
            v
        }
        Err(e) => return Err(e),
    };
    if files.is_empty() {
        return Err(RecordError::NotABag(path.to_path_buf()));
    }
    let reports = files
        .iter()
        .map(|f| inspect_file(f))
        .collect::<Result<Vec<_>, _>>()?;
    let yaml = match info::read(path) {
        Ok(None) => YamlState::Missing,
        Err(e) => YamlState::Unreadable(e.to_string()),
        Ok(Some(m)) => {
            let m = m.rosbag2_bagfile_information;
            let state = m
                .custom_data
                .as_ref()
                .and_then(|c| c.get(info::STATE_KEY))
                .cloned()
                .unwrap_or_default();
            let names: Vec<String> = reports.iter().map(|r| r.stats.name.clone()).collect();
            let total: u64 = reports.iter().map(|r| r.stats.messages).sum();
            let listed: Vec<String> = m
                .relative_file_paths
                .iter()
                .map(|p| {
                    Path::new(p)
                        .file_name()
                        .map(|n| n.to_string_lossy().into_owned())
                        .unwrap_or_default()
                })
                .collect();
            if listed == names && m.message_count == total {
                YamlState::Agrees { state }
            } else {
                YamlState::Stale {
                    yaml_messages: m.message_count,
                    yaml_files: listed,
                    state,
                }
            }
        }
    };
    Ok(BagStatus {
        dir: path.to_path_buf(),
        files: reports,
        yaml,
    })
}

fn fmt_time(ns: u64) -> String {
    format!("{}.{:09}", ns / 1_000_000_000, ns % 1_000_000_000)
}

impl std::fmt::Display for BagStatus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let stats: Vec<FileStats> = self.files.iter().map(|r| r.stats.clone()).collect();
        let total: u64 = stats.iter().map(|s| s.messages).sum();
        writeln!(f, "bag:        {}", self.dir.display())?;
        writeln!(
            f,
            "state:      {}",
            if self.is_complete() {
                "complete"
            } else {
                "INCOMPLETE (run `robofly bag repair`)"
            }
        )?;
        writeln!(f, "messages:   {total}")?;
        if let Some((a, b)) = info::merge_bounds(&stats) {
            writeln!(
                f,
                "time:       {} .. {} ({:.3} s)",
                fmt_time(a),
                fmt_time(b),
                (b - a) as f64 * 1e-9
            )?;
        }
        let yaml = match &self.yaml {
            YamlState::Missing => "missing".to_string(),
            YamlState::Unreadable(e) => format!("unreadable: {e}"),
            YamlState::Agrees { state } => format!("agrees with the files (state {state:?})"),
            YamlState::Stale {
                yaml_messages,
                yaml_files,
                state,
            } => format!(
                "STALE: lists {} file(s) and {yaml_messages} messages (state {state:?})",
                yaml_files.len()
            ),
        };
        writeln!(f, "metadata:   {yaml}")?;
        writeln!(f, "files:")?;
        for r in &self.files {
            let name = r.stats.name.as_str();
            let mut state = match &r.tail {
                Tail::Complete => "complete".to_string(),
                t => format!(
                    "INCOMPLETE, {t}; readable up to byte {}",
                    t.valid_up_to(r.bytes)
                ),
            };
            if !r.bad_chunks.is_empty() {
                state.push_str(&format!("; {} bad chunk(s)", r.bad_chunks.len()));
            }
            if !r.bad_checksums.is_empty() {
                state.push_str(&format!("; {} failed checksum(s)", r.bad_checksums.len()));
            }
            writeln!(
                f,
                "  {name}  {} bytes  {} messages  {} chunks  {state}",
                r.bytes, r.stats.messages, r.chunks
            )?;
            for d in r.damage() {
                writeln!(f, "    DAMAGED {d}")?;
            }
        }
        writeln!(f, "topics:")?;
        for t in self.topics() {
            writeln!(f, "  {}  {}  {}", t.name, t.type_name, t.count)?;
        }
        let names: Vec<&str> = self
            .files
            .iter()
            .flat_map(|r| &r.metadata_names)
            .map(String::as_str)
            .collect();
        writeln!(f, "metadata records: {}", names.len())?;
        let mut groups: BTreeMap<&str, Vec<&str>> = BTreeMap::new();
        for n in &names {
            let (g, rest) = n.split_once('/').unwrap_or((n, ""));
            groups.entry(g).or_default().push(rest);
        }
        for (g, rest) in groups {
            match rest.as_slice() {
                [""] => writeln!(f, "  {g}")?,
                [first, .., last] => writeln!(f, "  {g}/{first} .. {g}/{last} ({})", rest.len())?,
                [one] => writeln!(f, "  {g}/{one}")?,
                [] => {}
            }
        }
        writeln!(f, "attachments:")?;
        for a in self.files.iter().flat_map(|r| &r.attachments) {
            writeln!(f, "  {}  {}  {} bytes", a.name, a.media_type, a.bytes)?;
        }
        Ok(())
    }
}
