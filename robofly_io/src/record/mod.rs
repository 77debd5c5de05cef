//! Recording: a rosbag2 folder (`metadata.yaml` + one or more `.mcap` files) with ROS 2 CDR
//! payloads and `ros2msg` schemas for every topic, plus the run's configuration and sweep
//! definition as MCAP metadata and attachments.
//!
//! The folder is readable by `ros2 bag info/play`, Foxglove, the Python `mcap` +
//! `mcap-ros2-support` decoders and `rosbags` (tested in `tests/tests/ros2_record_readers.rs`
//! and `tests/tests/bag_durability.rs`).
//!
//! Durability ([`BagWriter`]): `metadata.yaml` from the start, bounded chunks,
//! [`BagWriter::checkpoint`] (close chunk, fsync), finish on drop, append as a new file.
//! Recovery ([`repair_bag`]): every complete record of a file cut off at any byte.
//! Reading ([`BagReader`]): all files in order, streamed.
//!
//! ```no_run
//! use robofly_io::record::{BagReader, BagWriter, repair_bag};
//! use robofly_io::wire::Clock;
//! # fn main() -> Result<(), robofly_io::record::RecordError> {
//! let mut bag = BagWriter::create("runs/x/bag")?;
//! bag.add_topic::<Clock>("/clock", "")?;
//! bag.write("/clock", 5, &Clock::default())?;
//! bag.checkpoint()?; // survives a SIGKILL from here on
//! drop(bag); // an error path: the bag is finished all the same
//!
//! repair_bag("runs/x/bag")?; // after a kill: a no-op on a complete bag
//! let mut bag = BagWriter::append("runs/x/bag")?; // runs/x/bag/bag_1.mcap
//! bag.write("/clock", 6, &Clock::default())?;
//! bag.finish()?;
//! for m in BagReader::open("runs/x/bag")?.messages() {
//!     let m = m?;
//!     let c: Clock = m.decode()?;
//!     println!("{} {} {:?}", m.file_index, m.topic(), c);
//! }
//! # Ok(())
//! # }
//! ```

pub mod decoded;
pub mod info;
pub mod inspect;
pub mod reader;
pub mod repair;
pub mod scan;
pub mod writer;

pub use inspect::{BagStatus, FileReport, inspect_bag, verify_bag};
pub use reader::{
    BagAttachment, BagChannel, BagMessage, BagMetadata, BagReader, WrenchSamples,
    read_wrench_batches, read_wrench_batches_by_file,
};
pub use repair::{RepairReport, recover, repair_bag, repair_file};
pub use scan::Tail;
pub use writer::{BagOptions, BagWriter};

use crate::wire;
use std::collections::BTreeMap;
use std::path::PathBuf;

/// Errors of the recorder.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    /// The bag folder or a file in it could not be created, read or written.
    #[error("cannot access {path}: {source}")]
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
    /// A message could not be encoded or decoded.
    #[error(transparent)]
    Wire(#[from] wire::WireError),
    /// metadata.yaml could not be serialized.
    #[error("cannot serialize metadata.yaml: {0}")]
    Yaml(#[from] serde_yaml_ng::Error),
    /// A channel's `offered_qos_profiles` is not a YAML sequence of QoS maps.
    #[error("topic {topic}: offered_qos_profiles: {reason}")]
    BadQos {
        /// The topic.
        topic: String,
        /// What is wrong.
        reason: String,
    },
    /// metadata.yaml does not parse.
    #[error("{path} does not parse: {source}")]
    BadMetadataYaml {
        /// The file.
        path: PathBuf,
        /// Parser error.
        source: serde_yaml_ng::Error,
    },
    /// The writer was already finished (a write after a failed finish).
    #[error("the recording is already finished")]
    Finished,
    /// The path is not a bag folder (no folder, or no `.mcap` file in it).
    #[error("{0} is not a rosbag2 folder with .mcap files")]
    NotABag(PathBuf),
    /// metadata.yaml lists a file that is not there.
    #[error("metadata.yaml lists {0}, which does not exist")]
    MissingFile(PathBuf),
    /// A file does not start with the MCAP magic.
    #[error("{0} is not an MCAP file")]
    NotMcap(PathBuf),
    /// A file is not complete (its writer died) or has a damaged chunk.
    #[error("{file} is incomplete ({tail}); run `robofly bag repair` on its folder")]
    NeedsRepair {
        /// The file.
        file: PathBuf,
        /// How it ends.
        tail: Tail,
    },
    /// A checksum of a file fails (a chunk's, the data or summary section's, the magic).
    #[error(
        "{file}: {what}; `robofly bag repair` on its folder drops the damaged part and the \
         conditions it held (and `robofly sweep --resume` reruns them)"
    )]
    Checksum {
        /// The file.
        file: PathBuf,
        /// Where and which checksum.
        what: String,
    },
    /// A record that should be there is not valid.
    #[error("{path}: bad record at byte {offset}: {reason}")]
    Corrupt {
        /// The file.
        path: PathBuf,
        /// Byte offset.
        offset: u64,
        /// What is wrong.
        reason: String,
    },
    /// A message decodes but its content is inconsistent.
    #[error("{topic}, message at {log_time_ns} ns: {reason}")]
    BadMessage {
        /// Its topic.
        topic: String,
        /// Its log time (ns).
        log_time_ns: u64,
        /// What is wrong.
        reason: String,
    },
    /// A running writer holds the file.
    #[error("{0} is being written by a running process")]
    InUse(PathBuf),
}

/// What a finished recording holds.
#[derive(Debug, Clone, PartialEq)]
pub struct BagSummary {
    /// The bag folder.
    pub dir: PathBuf,
    /// The .mcap file this writer wrote (the last of [`Self::files`]).
    pub mcap_path: PathBuf,
    /// All .mcap files of the bag in order.
    pub files: Vec<PathBuf>,
    /// Messages per topic over all files.
    pub message_counts: BTreeMap<String, u64>,
    /// Earliest log time over all files (ns).
    pub start_ns: u64,
    /// Latest minus earliest log time over all files (ns).
    pub duration_ns: u64,
}

#[cfg(test)]
mod durability_tests;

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
