//! `metadata.yaml`, the rosbag2 description of a bag folder: what it says (files, topics,
//! counts, times), rendered from per-file statistics, and written atomically.

use super::RecordError;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Name of the rosbag2 description file inside a bag folder.
pub const METADATA_FILE: &str = "metadata.yaml";

/// The rosbag2 metadata version written: ROS 2 Jazzy's (rosbag2 0.26; rosbags 0.11 rejects
/// 10). Its rules (rosbag2_storage `yaml.hpp`): `offered_qos_profiles` a YAML sequence of QoS
/// maps with policy names (`keep_last`, `reliable`, …), `type_description_hash` (v ≥ 7),
/// `custom_data` (v ≥ 6), `ros_distro` (v ≥ 8).
pub const VERSION: u32 = 9;

/// Key of `custom_data` holding the writer's state (`recording`, `finished`, `repaired`).
pub const STATE_KEY: &str = "robofly.state";

/// One topic of a bag, with its message count.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TopicStats {
    /// ROS name, e.g. `/robofly/wrench`.
    pub name: String,
    /// ROS type, e.g. `geometry_msgs/msg/WrenchStamped` (the MCAP schema name).
    pub type_name: String,
    /// rosbag2 `offered_qos_profiles` text (the channel's metadata; may be empty).
    pub qos_yaml: String,
    /// RIHS01 type hash (the channel's `topic_type_hash`); empty: derived from the type's
    /// definition if this crate knows the type ([`type_hash_of`]).
    pub type_hash: String,
    /// Messages on the topic.
    pub count: u64,
}

/// Statistics of one `.mcap` file of a bag.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct FileStats {
    /// File name relative to the bag folder.
    pub name: String,
    /// Messages in the file.
    pub messages: u64,
    /// Earliest and latest log time (ns), None without messages.
    pub bounds: Option<(u64, u64)>,
    /// Topics in channel order, with their counts in this file.
    pub topics: Vec<TopicStats>,
}

impl FileStats {
    /// Earliest log time (ns), 0 without messages.
    pub fn start_ns(&self) -> u64 {
        self.bounds.map_or(0, |b| b.0)
    }
    /// Latest minus earliest log time (ns), 0 without messages.
    pub fn duration_ns(&self) -> u64 {
        self.bounds.map_or(0, |(a, b)| b - a)
    }
}

/// Topics of several files merged by name (first appearance decides the order and type),
/// counts added up.
pub fn merge_topics(files: &[FileStats]) -> Vec<TopicStats> {
    let mut out: Vec<TopicStats> = Vec::new();
    for t in files.iter().flat_map(|f| &f.topics) {
        match out.iter_mut().find(|o| o.name == t.name) {
            Some(o) => o.count += t.count,
            None => out.push(t.clone()),
        }
    }
    out
}

/// Earliest and latest log time over several files.
pub fn merge_bounds(files: &[FileStats]) -> Option<(u64, u64)> {
    files
        .iter()
        .filter_map(|f| f.bounds)
        .reduce(|(a, b), (c, d)| (a.min(c), b.max(d)))
}

#[derive(Serialize)]
struct BagInfoFile {
    rosbag2_bagfile_information: BagInfo,
}
#[derive(Serialize)]
struct BagInfo {
    version: u32,
    storage_identifier: String,
    duration: Nanos,
    starting_time: SinceEpoch,
    message_count: u64,
    topics_with_message_count: Vec<TopicWithCount>,
    compression_format: String,
    compression_mode: String,
    relative_file_paths: Vec<String>,
    files: Vec<FileInfo>,
    custom_data: BTreeMap<String, String>,
    ros_distro: String,
}
#[derive(Serialize)]
struct Nanos {
    nanoseconds: u64,
}
#[derive(Serialize)]
struct SinceEpoch {
    nanoseconds_since_epoch: u64,
}
#[derive(Serialize)]
struct TopicWithCount {
    topic_metadata: TopicMetadata,
    message_count: u64,
}
#[derive(Serialize)]
struct TopicMetadata {
    name: String,
    r#type: String,
    serialization_format: String,
    offered_qos_profiles: serde_yaml_ng::Value,
    type_description_hash: String,
}
#[derive(Serialize)]
struct FileInfo {
    path: String,
    starting_time: SinceEpoch,
    duration: Nanos,
    message_count: u64,
}

/// The `metadata.yaml` text describing `files` (in bag order); `state` goes into
/// `custom_data` under [`STATE_KEY`].
pub fn render(files: &[FileStats], state: &str) -> Result<String, RecordError> {
    let (start_ns, end_ns) = merge_bounds(files).unwrap_or((0, 0));
    let topics = merge_topics(files);
    let info = BagInfoFile {
        rosbag2_bagfile_information: BagInfo {
            version: VERSION,
            storage_identifier: "mcap".into(),
            duration: Nanos {
                nanoseconds: end_ns - start_ns,
            },
            starting_time: SinceEpoch {
                nanoseconds_since_epoch: start_ns,
            },
            message_count: files.iter().map(|f| f.messages).sum(),
            topics_with_message_count: topics
                .into_iter()
                .map(|t| -> Result<_, RecordError> {
                    let qos = qos_sequence(&t.name, &t.qos_yaml)?;
                    let hash = if t.type_hash.is_empty() {
                        type_hash_of(&t.type_name)
                    } else {
                        t.type_hash
                    };
                    Ok(TopicWithCount {
                        topic_metadata: TopicMetadata {
                            name: t.name,
                            r#type: t.type_name,
                            serialization_format: "cdr".into(),
                            offered_qos_profiles: qos,
                            type_description_hash: hash,
                        },
                        message_count: t.count,
                    })
                })
                .collect::<Result<_, _>>()?,
            compression_format: String::new(),
            compression_mode: String::new(),
            relative_file_paths: files.iter().map(|f| f.name.clone()).collect(),
            files: files
                .iter()
                .map(|f| FileInfo {
                    path: f.name.clone(),
                    starting_time: SinceEpoch {
                        nanoseconds_since_epoch: f.start_ns(),
                    },
                    duration: Nanos {
                        nanoseconds: f.duration_ns(),
                    },
                    message_count: f.messages,
                })
                .collect(),
            custom_data: BTreeMap::from([(STATE_KEY.to_string(), state.to_string())]),
            ros_distro: "jazzy".into(),
        },
    };
    Ok(serde_yaml_ng::to_string(&info)?)
}

/// A channel's `offered_qos_profiles` text as the YAML sequence metadata.yaml version 9
/// holds (empty text: an empty sequence). A text that is not a sequence of maps is refused
/// naming the topic.
fn qos_sequence(topic: &str, text: &str) -> Result<serde_yaml_ng::Value, RecordError> {
    if text.trim().is_empty() {
        return Ok(serde_yaml_ng::Value::Sequence(Vec::new()));
    }
    let bad = |reason: String| RecordError::BadQos {
        topic: topic.into(),
        reason,
    };
    let v: serde_yaml_ng::Value = serde_yaml_ng::from_str(text).map_err(|e| bad(e.to_string()))?;
    match &v {
        serde_yaml_ng::Value::Sequence(s) if s.iter().all(serde_yaml_ng::Value::is_mapping) => {
            Ok(v)
        }
        _ => Err(bad("not a YAML sequence of QoS maps".into())),
    }
}

/// The RIHS01 hash of a type this crate defines (`pkg/msg/Name`), empty for another.
pub fn type_hash_of(type_name: &str) -> String {
    crate::wire::schema_text_for(&type_name.replacen("/msg/", "/", 1))
        .and_then(|schema| crate::wire::type_hash::rihs01(type_name, &schema).ok())
        .unwrap_or_default()
}

/// Write `metadata.yaml` into `dir` atomically: a temporary file in the same folder, renamed
/// over the old one, so a reader (or a kill) only ever sees the old or the new text. With
/// `sync`, the temporary file and then the folder are fsynced (survives a power cut too).
pub fn write_atomically(dir: &Path, text: &str, sync: bool) -> Result<(), RecordError> {
    crate::files::write_atomic(&dir.join(METADATA_FILE), text.as_bytes(), sync).map_err(io_error)
}

/// fsync a folder, so that renames and new files in it are durable.
pub fn sync_dir(dir: &Path) -> Result<(), RecordError> {
    crate::files::sync_dir(dir).map_err(io_error)
}

fn io_error(e: crate::files::WriteError) -> RecordError {
    RecordError::Io {
        path: e.path,
        source: e.source,
    }
}

/// What this crate reads back from a `metadata.yaml` (rosbag2 writes more; unknown keys are
/// ignored, so files written by `ros2 bag record` parse too).
#[derive(Debug, Clone, Default, Deserialize)]
pub struct BagMetadataYaml {
    /// The rosbag2 section.
    pub rosbag2_bagfile_information: BagMetadataSection,
}

/// The `rosbag2_bagfile_information` section of a `metadata.yaml`.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(default)]
pub struct BagMetadataSection {
    /// Metadata format version.
    pub version: u32,
    /// `mcap` or `sqlite3`.
    pub storage_identifier: String,
    /// Storage files in bag order, relative to the folder.
    pub relative_file_paths: Vec<String>,
    /// Messages in the bag.
    pub message_count: u64,
    /// Topics with their counts.
    pub topics_with_message_count: Vec<TopicCountYaml>,
    /// Free-form string map (`robofly.state`).
    pub custom_data: Option<BTreeMap<String, String>>,
}

/// One entry of `topics_with_message_count`.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(default)]
pub struct TopicCountYaml {
    /// The topic's metadata.
    pub topic_metadata: TopicMetadataYaml,
    /// Messages on the topic.
    pub message_count: u64,
}

/// `topic_metadata` of a topic entry.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(default)]
pub struct TopicMetadataYaml {
    /// ROS name.
    pub name: String,
    /// ROS type.
    pub r#type: String,
    /// `cdr`.
    pub serialization_format: String,
}

/// Read and parse `dir/metadata.yaml`; `Ok(None)` if there is none.
pub fn read(dir: &Path) -> Result<Option<BagMetadataYaml>, RecordError> {
    let path = dir.join(METADATA_FILE);
    let text = match std::fs::read_to_string(&path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(source) => return Err(RecordError::Io { path, source }),
    };
    serde_yaml_ng::from_str(&text)
        .map(Some)
        .map_err(|source| RecordError::BadMetadataYaml { path, source })
}

/// The `.mcap` files of a bag folder in bag order: those `metadata.yaml` lists, then any other
/// `*.mcap` in the folder (a file created after the last rewrite of `metadata.yaml`), ordered
/// by the number after the last `_` of the stem, then by name.
pub fn bag_files(dir: &Path) -> Result<Vec<PathBuf>, RecordError> {
    let listed: Vec<String> = read(dir)?
        .map(|m| m.rosbag2_bagfile_information.relative_file_paths)
        .unwrap_or_default();
    let mut out = Vec::new();
    for name in &listed {
        let name = Path::new(name)
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let p = dir.join(&name);
        if !p.is_file() {
            return Err(RecordError::MissingFile(p));
        }
        if !out.contains(&p) {
            out.push(p);
        }
    }
    let rd = std::fs::read_dir(dir).map_err(|source| RecordError::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    let mut extra = Vec::new();
    for e in rd {
        let e = e.map_err(|source| RecordError::Io {
            path: dir.to_path_buf(),
            source,
        })?;
        let p = e.path();
        if p.extension().is_some_and(|x| x == "mcap") && p.is_file() && !out.contains(&p) {
            extra.push(p);
        }
    }
    extra.sort_by_key(|p| (file_number(p), p.clone()));
    out.extend(extra);
    Ok(out)
}

/// The number after the last `_` of a file stem (`bag_12.mcap` → 12), `u64::MAX` if none.
pub fn file_number(p: &Path) -> u64 {
    p.file_stem()
        .and_then(|s| s.to_str())
        .and_then(|s| s.rsplit_once('_'))
        .and_then(|(_, n)| n.parse().ok())
        .unwrap_or(u64::MAX)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn renders_counts_and_times_over_files() {
        let t = |n: &str, c| TopicStats {
            name: n.into(),
            type_name: "std_msgs/msg/Empty".into(),
            qos_yaml: String::new(),
            type_hash: String::new(),
            count: c,
        };
        let files = vec![
            FileStats {
                name: "b_0.mcap".into(),
                messages: 3,
                bounds: Some((100, 200)),
                topics: vec![t("/a", 2), t("/b", 1)],
            },
            FileStats {
                name: "b_1.mcap".into(),
                messages: 4,
                bounds: Some((50, 400)),
                topics: vec![t("/b", 4)],
            },
        ];
        let yaml = render(&files, "finished").unwrap();
        let v: serde_yaml_ng::Value = serde_yaml_ng::from_str(&yaml).unwrap();
        let i = &v["rosbag2_bagfile_information"];
        assert_eq!(i["message_count"].as_u64(), Some(7));
        assert_eq!(
            i["starting_time"]["nanoseconds_since_epoch"].as_u64(),
            Some(50)
        );
        assert_eq!(i["duration"]["nanoseconds"].as_u64(), Some(350));
        assert_eq!(
            i["topics_with_message_count"][1]["message_count"].as_u64(),
            Some(5)
        );
        assert_eq!(i["relative_file_paths"][1].as_str(), Some("b_1.mcap"));
        assert_eq!(i["files"][0]["duration"]["nanoseconds"].as_u64(), Some(100));
        let back: BagMetadataYaml = serde_yaml_ng::from_str(&yaml).unwrap();
        assert_eq!(
            back.rosbag2_bagfile_information.relative_file_paths.len(),
            2
        );
        assert_eq!(
            back.rosbag2_bagfile_information.custom_data.unwrap()[STATE_KEY],
            "finished"
        );
    }

    #[test]
    fn file_numbers_order_files() {
        assert_eq!(file_number(Path::new("x/bag_12.mcap")), 12);
        assert_eq!(file_number(Path::new("x/bag.mcap")), u64::MAX);
    }
}
