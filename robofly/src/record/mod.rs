//! Recording: a rosbag2 folder (`metadata.yaml` + one `.mcap` file) with ROS 2 CDR payloads
//! and `ros2msg` schemas for every topic, plus the run's configuration and sweep definition
//! as MCAP metadata and attachments.
//!
//! The folder is readable by `ros2 bag info/play`, Foxglove, the Python `mcap` +
//! `mcap-ros2-support` decoders and `rosbags` (tested in `tests/tests/ros2_record_readers.rs`).

use crate::wire::{self, RosMessage};
use serde::Serialize;
use std::borrow::Cow;
use std::collections::{BTreeMap, HashMap};
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

/// Errors of the recorder.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    /// The bag folder or a file in it could not be created or written.
    #[error("cannot write {path}: {source}")]
    Io {
        /// File or folder.
        path: PathBuf,
        /// Underlying error.
        source: std::io::Error,
    },
    /// The bag folder already exists (rosbag2 refuses to overwrite, so do we).
    #[error("bag folder {0} already exists; choose another output path")]
    Exists(PathBuf),
    /// The MCAP writer failed.
    #[error("MCAP error in {path}: {source}")]
    Mcap {
        /// The .mcap file.
        path: PathBuf,
        /// Underlying error.
        source: mcap::McapError,
    },
    /// A message was written to a topic that was never added.
    #[error("topic {0} was not added to the recording (call add_topic first)")]
    UnknownTopic(String),
    /// A topic was added twice with different types.
    #[error("topic {topic} already recorded as {existing}, cannot also record {requested}")]
    TypeConflict {
        /// Topic name.
        topic: String,
        /// Type already registered.
        existing: String,
        /// Type requested now.
        requested: String,
    },
    /// A message could not be encoded.
    #[error(transparent)]
    Wire(#[from] wire::WireError),
    /// metadata.yaml could not be serialized.
    #[error("cannot serialize metadata.yaml: {0}")]
    Yaml(#[from] serde_yaml::Error),
}

struct TopicEntry {
    channel_id: u16,
    type_name: String,
    qos_yaml: String,
    count: u64,
}

/// What a finished recording holds.
#[derive(Debug, Clone, PartialEq)]
pub struct BagSummary {
    /// The bag folder.
    pub dir: PathBuf,
    /// The .mcap file.
    pub mcap_path: PathBuf,
    /// Messages per topic.
    pub message_counts: BTreeMap<String, u64>,
    /// Earliest log time (ns).
    pub start_ns: u64,
    /// Latest minus earliest log time (ns).
    pub duration_ns: u64,
}

/// Writes one rosbag2 folder.
pub struct BagWriter {
    dir: PathBuf,
    mcap_path: PathBuf,
    file_name: String,
    writer: mcap::Writer<BufWriter<File>>,
    topics: HashMap<String, TopicEntry>,
    order: Vec<String>,
    sequence: u32,
    bounds: Option<(u64, u64)>,
}

impl BagWriter {
    /// Create the bag folder `dir` (must not exist) with `<dirname>_0.mcap` inside.
    pub fn create(dir: impl AsRef<Path>) -> Result<Self, RecordError> {
        let dir = dir.as_ref().to_path_buf();
        if dir.exists() {
            return Err(RecordError::Exists(dir));
        }
        std::fs::create_dir_all(&dir).map_err(|source| RecordError::Io {
            path: dir.clone(),
            source,
        })?;
        let stem = dir
            .file_name()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "robofly".into());
        let file_name = format!("{stem}_0.mcap");
        let mcap_path = dir.join(&file_name);
        let file = File::create(&mcap_path).map_err(|source| RecordError::Io {
            path: mcap_path.clone(),
            source,
        })?;
        let writer = mcap::WriteOptions::new()
            .profile("ros2")
            .library(concat!("robofly ", env!("CARGO_PKG_VERSION")))
            .compression(None)
            .create(BufWriter::with_capacity(1 << 20, file))
            .map_err(|source| RecordError::Mcap {
                path: mcap_path.clone(),
                source,
            })?;
        Ok(BagWriter {
            dir,
            mcap_path,
            file_name,
            writer,
            topics: HashMap::new(),
            order: Vec::new(),
            sequence: 0,
            bounds: None,
        })
    }

    fn mcap_err(&self, source: mcap::McapError) -> RecordError {
        RecordError::Mcap {
            path: self.mcap_path.clone(),
            source,
        }
    }

    /// Add a topic of type `M` (ROS name, e.g. `/robofly/wrench`). `qos_yaml` is the
    /// rosbag2 `offered_qos_profiles` text (may be empty). Adding the same topic again with
    /// the same type is a no-op.
    pub fn add_topic<M: RosMessage>(
        &mut self,
        topic: &str,
        qos_yaml: &str,
    ) -> Result<(), RecordError> {
        let type_name = M::type_name();
        if let Some(e) = self.topics.get(topic) {
            if e.type_name == type_name {
                return Ok(());
            }
            return Err(RecordError::TypeConflict {
                topic: topic.into(),
                existing: e.type_name.clone(),
                requested: type_name,
            });
        }
        let schema = M::schema_text();
        let schema_id = self
            .writer
            .add_schema(&type_name, "ros2msg", schema.as_bytes())
            .map_err(|e| self.mcap_err(e))?;
        let mut meta = BTreeMap::new();
        meta.insert("offered_qos_profiles".to_string(), qos_yaml.to_string());
        let channel_id = self
            .writer
            .add_channel(schema_id, topic, "cdr", &meta)
            .map_err(|e| self.mcap_err(e))?;
        self.topics.insert(
            topic.to_string(),
            TopicEntry {
                channel_id,
                type_name,
                qos_yaml: qos_yaml.to_string(),
                count: 0,
            },
        );
        self.order.push(topic.to_string());
        Ok(())
    }

    /// Write one message, encoded as CDR, at `log_time_ns` (ns since the clock's epoch).
    pub fn write<M: RosMessage>(
        &mut self,
        topic: &str,
        log_time_ns: u64,
        msg: &M,
    ) -> Result<(), RecordError> {
        let bytes = wire::encode(msg)?;
        self.write_serialized(topic, log_time_ns, &bytes)
    }

    /// Write one already serialized payload (encapsulation header + CDR).
    pub fn write_serialized(
        &mut self,
        topic: &str,
        log_time_ns: u64,
        payload: &[u8],
    ) -> Result<(), RecordError> {
        let entry = self
            .topics
            .get_mut(topic)
            .ok_or_else(|| RecordError::UnknownTopic(topic.into()))?;
        entry.count += 1;
        let header = mcap::records::MessageHeader {
            channel_id: entry.channel_id,
            sequence: self.sequence,
            log_time: log_time_ns,
            publish_time: log_time_ns,
        };
        self.sequence = self.sequence.wrapping_add(1);
        self.bounds = Some(match self.bounds {
            None => (log_time_ns, log_time_ns),
            Some((a, b)) => (a.min(log_time_ns), b.max(log_time_ns)),
        });
        let r = self.writer.write_to_known_channel(&header, payload);
        r.map_err(|e| self.mcap_err(e))
    }

    /// Store a string map as an MCAP metadata record named `name`.
    pub fn write_metadata(
        &mut self,
        name: &str,
        entries: BTreeMap<String, String>,
    ) -> Result<(), RecordError> {
        let r = self.writer.write_metadata(&mcap::records::Metadata {
            name: name.to_string(),
            metadata: entries,
        });
        r.map_err(|e| self.mcap_err(e))
    }

    /// Store a file as an MCAP attachment (e.g. `run.toml`, `application/toml`).
    pub fn attach(
        &mut self,
        name: &str,
        media_type: &str,
        log_time_ns: u64,
        data: &[u8],
    ) -> Result<(), RecordError> {
        let r = self.writer.attach(&mcap::Attachment {
            log_time: log_time_ns,
            create_time: log_time_ns,
            name: name.to_string(),
            media_type: media_type.to_string(),
            data: Cow::Borrowed(data),
        });
        r.map_err(|e| self.mcap_err(e))
    }

    /// Store the run's configuration and sweep definition: each as an attachment
    /// (`config/run.toml`, `config/sweep.toml`) and together as the metadata record
    /// `robofly.run` (keys `config`, `sweep`, `robofly_version`).
    pub fn write_run_info(
        &mut self,
        config_toml: &str,
        sweep_toml: Option<&str>,
    ) -> Result<(), RecordError> {
        self.attach(
            "config/run.toml",
            "application/toml",
            0,
            config_toml.as_bytes(),
        )?;
        let mut meta = BTreeMap::new();
        meta.insert("config".to_string(), config_toml.to_string());
        if let Some(s) = sweep_toml {
            self.attach("config/sweep.toml", "application/toml", 0, s.as_bytes())?;
            meta.insert("sweep".to_string(), s.to_string());
        }
        meta.insert("robofly_version".into(), env!("CARGO_PKG_VERSION").into());
        self.write_metadata("robofly.run", meta)
    }

    /// Messages written so far on `topic`.
    pub fn count(&self, topic: &str) -> u64 {
        self.topics.get(topic).map_or(0, |e| e.count)
    }

    /// Finish the .mcap file (summary, indexes) and write `metadata.yaml`.
    pub fn finish(mut self) -> Result<BagSummary, RecordError> {
        let r = self.writer.finish();
        r.map_err(|e| self.mcap_err(e))?;
        let (start_ns, end_ns) = self.bounds.unwrap_or((0, 0));
        let duration_ns = end_ns - start_ns;
        let total: u64 = self.topics.values().map(|e| e.count).sum();
        let topics: Vec<TopicWithCount> = self
            .order
            .iter()
            .filter_map(|t| self.topics.get(t).map(|e| (t, e)))
            .map(|(t, e)| TopicWithCount {
                topic_metadata: TopicMetadata {
                    name: t.clone(),
                    r#type: e.type_name.clone(),
                    serialization_format: "cdr".into(),
                    offered_qos_profiles: e.qos_yaml.clone(),
                    type_description_hash: String::new(),
                },
                message_count: e.count,
            })
            .collect();
        let info = BagInfoFile {
            rosbag2_bagfile_information: BagInfo {
                version: 9,
                storage_identifier: "mcap".into(),
                duration: Nanos {
                    nanoseconds: duration_ns,
                },
                starting_time: SinceEpoch {
                    nanoseconds_since_epoch: start_ns,
                },
                message_count: total,
                topics_with_message_count: topics,
                compression_format: String::new(),
                compression_mode: String::new(),
                relative_file_paths: vec![self.file_name.clone()],
                files: vec![FileInfo {
                    path: self.file_name.clone(),
                    starting_time: SinceEpoch {
                        nanoseconds_since_epoch: start_ns,
                    },
                    duration: Nanos {
                        nanoseconds: duration_ns,
                    },
                    message_count: total,
                }],
                custom_data: BTreeMap::new(),
                ros_distro: "jazzy".into(),
            },
        };
        let yaml = serde_yaml::to_string(&info)?;
        let meta_path = self.dir.join("metadata.yaml");
        std::fs::write(&meta_path, yaml).map_err(|source| RecordError::Io {
            path: meta_path,
            source,
        })?;
        Ok(BagSummary {
            dir: self.dir.clone(),
            mcap_path: self.mcap_path.clone(),
            message_counts: self
                .topics
                .iter()
                .map(|(k, v)| (k.clone(), v.count))
                .collect(),
            start_ns,
            duration_ns,
        })
    }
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
    offered_qos_profiles: String,
    type_description_hash: String,
}
#[derive(Serialize)]
struct FileInfo {
    path: String,
    starting_time: SinceEpoch,
    duration: Nanos,
    message_count: u64,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::wire::*;

    #[test]
    fn writes_a_bag_folder_that_mcap_can_read_back() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().join("bag");
        let mut w = BagWriter::create(&dir).unwrap();
        w.add_topic::<WrenchStamped>("/robofly/wrench", "").unwrap();
        for i in 0..10u64 {
            let mut m = WrenchStamped::default();
            m.wrench.force.x = i as f64;
            w.write("/robofly/wrench", 1_000 + i, &m).unwrap();
        }
        w.write_run_info("a = 1\n", Some("b = 2\n")).unwrap();
        assert!(matches!(
            w.write("/nope", 0, &Clock::default()),
            Err(RecordError::UnknownTopic(_))
        ));
        assert!(matches!(
            w.add_topic::<Clock>("/robofly/wrench", ""),
            Err(RecordError::TypeConflict { .. })
        ));
        let s = w.finish().unwrap();
        assert_eq!(s.message_counts["/robofly/wrench"], 10);
        assert_eq!(s.duration_ns, 9);
        let yaml = std::fs::read_to_string(dir.join("metadata.yaml")).unwrap();
        assert!(yaml.contains("geometry_msgs/msg/WrenchStamped"), "{yaml}");
        let bytes = std::fs::read(&s.mcap_path).unwrap();
        let mut xs = Vec::new();
        for m in mcap::MessageStream::new(&bytes).unwrap() {
            let m = m.unwrap();
            assert_eq!(m.channel.message_encoding, "cdr");
            let ws: WrenchStamped = decode(&m.data).unwrap();
            xs.push(ws.wrench.force.x);
        }
        assert_eq!(xs, (0..10).map(|i| i as f64).collect::<Vec<_>>());
        assert!(matches!(
            BagWriter::create(&dir),
            Err(RecordError::Exists(_))
        ));
    }
}
