//! [`BagWriter`]: writes a rosbag2 folder so that it survives the writer's death.
//!
//! * `metadata.yaml` exists from [`BagWriter::create`] on and is rewritten (atomically) when
//!   a topic is added, at every [`BagWriter::checkpoint`] and at the end;
//! * a chunk is closed once it holds [`BagOptions::chunk_bytes`] or has been open for
//!   [`BagOptions::max_chunk_age`], so a kill loses at most the open chunk;
//! * [`BagWriter::checkpoint`] closes the chunk, flushes and fsyncs: everything written before
//!   it survives a SIGKILL (and a power cut) and is recovered by [`super::repair_bag`];
//! * dropping the writer without [`BagWriter::finish`] (an error path, a panic) finishes the
//!   bag all the same: summary, footer, `metadata.yaml`;
//! * [`BagWriter::append`] continues a bag in a new file `<stem>_<n>.mcap`.

use super::info::{self, FileStats, TopicStats};
use super::inspect::{self, ChannelDef};
use super::scan::Tail;
use super::{BagSummary, RecordError};
use crate::wire::{self, RosMessage};
use std::borrow::Cow;
use std::collections::{BTreeMap, HashMap};
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// How a bag is written.
#[derive(Debug, Clone, PartialEq)]
pub struct BagOptions {
    /// Target uncompressed size of an MCAP chunk (bytes): a chunk is closed once it is
    /// larger. A kill loses at most the open chunk.
    pub chunk_bytes: u64,
    /// Longest a chunk stays open (wall-clock time since its first record), so that a slow
    /// stream loses at most this much to a kill. `None`: only `chunk_bytes` closes chunks.
    pub max_chunk_age: Option<Duration>,
    /// Compress chunks with zstd; default true (every MCAP reader, rosbag2's `mcap` storage
    /// plugin and the Python `mcap`/`rosbags` packages read it). False writes plain chunks.
    pub zstd: bool,
}

impl Default for BagOptions {
    fn default() -> Self {
        BagOptions {
            chunk_bytes: 1 << 20,
            max_chunk_age: Some(Duration::from_secs(1)),
            zstd: true,
        }
    }
}

struct TopicEntry {
    channel_id: u16,
    type_name: String,
    qos_yaml: String,
    type_hash: String,
    /// Messages in this file.
    count: u64,
}

type McapWriter = mcap::Writer<BufWriter<File>>;

/// Writes one rosbag2 folder (`metadata.yaml` + one or more `.mcap` files).
pub struct BagWriter {
    dir: PathBuf,
    file_name: String,
    mcap_path: PathBuf,
    writer: Option<McapWriter>,
    /// Second handle on the .mcap file (fsync; holds the lock).
    file: File,
    options: BagOptions,
    /// Files of the bag before this one (append).
    previous: Vec<FileStats>,
    topics: HashMap<String, TopicEntry>,
    order: Vec<String>,
    sequence: u32,
    bounds: Option<(u64, u64)>,
    chunk_opened: Option<Instant>,
    finished: bool,
}

impl BagWriter {
    /// Create the bag folder `dir` (must not exist) with `<dirname>_0.mcap` inside, with the
    /// default [`BagOptions`].
    pub fn create(dir: impl AsRef<Path>) -> Result<Self, RecordError> {
        Self::create_with(dir, BagOptions::default())
    }

    /// Create the bag folder `dir` (must not exist) with `<dirname>_0.mcap` inside.
    /// `metadata.yaml` is written at once.
    pub fn create_with(dir: impl AsRef<Path>, options: BagOptions) -> Result<Self, RecordError> {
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
        let w = Self::open_file(&dir, format!("{stem}_0.mcap"), Vec::new(), options)?;
        w.write_yaml(false)?;
        Ok(w)
    }

    /// Open the existing bag folder `dir` for appending, with the default [`BagOptions`].
    pub fn append(dir: impl AsRef<Path>) -> Result<Self, RecordError> {
        Self::append_with(dir, BagOptions::default())
    }

    /// Open the existing bag folder `dir` for appending: a new file `<stem>_<n>.mcap` (n one
    /// past the highest file number) is added to the bag. Every topic of the earlier files is
    /// declared again in the new file (same type, schema and QoS), so adding it again with
    /// [`Self::add_topic`] is a no-op. `metadata.yaml` lists all files and counts all
    /// messages. Every file must be complete: after a kill run [`super::repair_bag`] first
    /// ([`RecordError::NeedsRepair`] otherwise).
    pub fn append_with(dir: impl AsRef<Path>, options: BagOptions) -> Result<Self, RecordError> {
        let dir = dir.as_ref().to_path_buf();
        if !dir.is_dir() {
            return Err(RecordError::NotABag(dir));
        }
        let files = info::bag_files(&dir)?;
        if files.is_empty() {
            return Err(RecordError::NotABag(dir));
        }
        let mut previous = Vec::new();
        let mut defs: Vec<ChannelDef> = Vec::new();
        for f in &files {
            ensure_unlocked(f)?;
            let r = inspect::inspect_file(f)?;
            if r.tail != Tail::Complete || !r.bad_chunks.is_empty() {
                return Err(RecordError::NeedsRepair {
                    file: f.clone(),
                    tail: r.tail,
                });
            }
            previous.push(r.stats);
            defs.extend(r.channels);
        }
        let stem = stem_of(&files[0], &dir);
        let mut n = files
            .iter()
            .map(|f| info::file_number(f))
            .filter(|&k| k != u64::MAX)
            .max()
            .map_or(files.len() as u64, |k| k + 1);
        while dir.join(format!("{stem}_{n}.mcap")).exists() {
            n += 1;
        }
        let mut w = Self::open_file(&dir, format!("{stem}_{n}.mcap"), previous, options)?;
        for d in defs {
            if !w.topics.contains_key(&d.topic) {
                w.register(&d)?;
            }
        }
        w.write_yaml(true)?;
        Ok(w)
    }

    fn open_file(
        dir: &Path,
        file_name: String,
        previous: Vec<FileStats>,
        options: BagOptions,
    ) -> Result<Self, RecordError> {
        let mcap_path = dir.join(&file_name);
        let io = |source| RecordError::Io {
            path: mcap_path.clone(),
            source,
        };
        let file = File::options()
            .write(true)
            .create_new(true)
            .open(&mcap_path)
            .map_err(io)?;
        if !try_lock(&file).map_err(io)? {
            return Err(RecordError::InUse(mcap_path));
        }
        let handle = file.try_clone().map_err(io)?;
        let mut writer = mcap::WriteOptions::new()
            .profile("ros2")
            .library(concat!("robofly ", env!("CARGO_PKG_VERSION")))
            .compression(options.zstd.then_some(mcap::Compression::Zstd))
            // Level 1 in the writing thread: a tenth faster sweep for 5 % more bytes than the
            // default level 3 with worker threads (docs/benchmarks.md).
            .compression_level(1)
            .compression_threads(0)
            .chunk_size(Some(options.chunk_bytes.max(1)))
            .create(BufWriter::with_capacity(1 << 16, file))
            .map_err(|source| RecordError::Mcap {
                path: mcap_path.clone(),
                source,
            })?;
        // The magic and header on disk from the start: an empty bag is a valid MCAP prefix.
        writer.flush().map_err(|source| RecordError::Mcap {
            path: mcap_path.clone(),
            source,
        })?;
        Ok(BagWriter {
            dir: dir.to_path_buf(),
            file_name,
            mcap_path,
            writer: Some(writer),
            file: handle,
            options,
            previous,
            topics: HashMap::new(),
            order: Vec::new(),
            sequence: 0,
            bounds: None,
            chunk_opened: None,
            finished: false,
        })
    }

    fn mcap_err(&self, source: mcap::McapError) -> RecordError {
        RecordError::Mcap {
            path: self.mcap_path.clone(),
            source,
        }
    }

    fn io_err(&self, source: std::io::Error) -> RecordError {
        RecordError::Io {
            path: self.mcap_path.clone(),
            source,
        }
    }

    fn mcap(&mut self) -> Result<&mut McapWriter, RecordError> {
        self.writer.as_mut().ok_or(RecordError::Finished)
    }

    /// The bag folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The .mcap file being written.
    pub fn mcap_path(&self) -> &Path {
        &self.mcap_path
    }

    /// Add a topic of type `M` (ROS name, e.g. `/robofly/wrench`). `qos_yaml` is the
    /// rosbag2 `offered_qos_profiles` text (may be empty). Adding the same topic again with
    /// the same type is a no-op. A new topic rewrites `metadata.yaml`.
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
        self.register(&ChannelDef {
            topic: topic.into(),
            type_name,
            schema_encoding: "ros2msg".into(),
            schema: M::schema_text().into_bytes(),
            message_encoding: "cdr".into(),
            metadata: BTreeMap::from([
                ("offered_qos_profiles".to_string(), qos_yaml.to_string()),
                (inspect::TOPIC_TYPE_HASH.to_string(), M::type_hash()),
            ]),
        })?;
        self.write_yaml(false)
    }

    /// Declare a schema and channel in the current file.
    fn register(&mut self, d: &ChannelDef) -> Result<(), RecordError> {
        let w = self.mcap()?;
        let r = w.add_schema(&d.type_name, &d.schema_encoding, &d.schema);
        let schema_id = r.map_err(|e| self.mcap_err(e))?;
        let w = self.mcap()?;
        let r = w.add_channel(schema_id, &d.topic, &d.message_encoding, &d.metadata);
        let channel_id = r.map_err(|e| self.mcap_err(e))?;
        self.topics.insert(
            d.topic.clone(),
            TopicEntry {
                channel_id,
                type_name: d.type_name.clone(),
                qos_yaml: d.qos_yaml().to_string(),
                type_hash: d.type_hash(),
                count: 0,
            },
        );
        self.order.push(d.topic.clone());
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
        let header = mcap::records::MessageHeader {
            channel_id: entry.channel_id,
            sequence: self.sequence,
            log_time: log_time_ns,
            publish_time: log_time_ns,
        };
        let r = self.mcap()?.write_to_known_channel(&header, payload);
        r.map_err(|e| self.mcap_err(e))?;
        if let Some(e) = self.topics.get_mut(topic) {
            e.count += 1;
        }
        self.sequence = self.sequence.wrapping_add(1);
        self.bounds = Some(match self.bounds {
            None => (log_time_ns, log_time_ns),
            Some((a, b)) => (a.min(log_time_ns), b.max(log_time_ns)),
        });
        if let Some(age) = self.options.max_chunk_age {
            let now = Instant::now();
            match self.chunk_opened {
                None => self.chunk_opened = Some(now),
                Some(t) if now.duration_since(t) >= age => {
                    let r = self.mcap()?.flush();
                    r.map_err(|e| self.mcap_err(e))?;
                    self.chunk_opened = None;
                }
                Some(_) => {}
            }
        }
        Ok(())
    }

    /// Store a string map as an MCAP metadata record named `name` (closes the open chunk).
    pub fn write_metadata(
        &mut self,
        name: &str,
        entries: BTreeMap<String, String>,
    ) -> Result<(), RecordError> {
        let r = self.mcap()?.write_metadata(&mcap::records::Metadata {
            name: name.to_string(),
            metadata: entries,
        });
        self.chunk_opened = None;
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
        let r = self.mcap()?.attach(&mcap::Attachment {
            log_time: log_time_ns,
            create_time: log_time_ns,
            name: name.to_string(),
            media_type: media_type.to_string(),
            data: Cow::Borrowed(data),
        });
        self.chunk_opened = None;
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

    /// Messages on `topic` in the whole bag so far (earlier files included).
    pub fn count(&self, topic: &str) -> u64 {
        let before: u64 = self
            .previous
            .iter()
            .flat_map(|f| &f.topics)
            .filter(|t| t.name == topic)
            .map(|t| t.count)
            .sum();
        before + self.topics.get(topic).map_or(0, |e| e.count)
    }

    /// Make everything written so far durable: close the open chunk, flush, fsync the file,
    /// rewrite `metadata.yaml` (fsynced). After a SIGKILL (or a power cut) at any later
    /// moment, [`super::repair_bag`] recovers at least everything written before this call.
    /// Costs one chunk close and two fsyncs (milliseconds); call it at natural boundaries
    /// (the end of a sweep condition), not per message.
    pub fn checkpoint(&mut self) -> Result<(), RecordError> {
        let r = self.mcap()?.flush();
        r.map_err(|e| self.mcap_err(e))?;
        self.chunk_opened = None;
        self.file.sync_data().map_err(|e| self.io_err(e))?;
        self.write_yaml(true)
    }

    fn current_stats(&self) -> FileStats {
        FileStats {
            name: self.file_name.clone(),
            messages: self.topics.values().map(|e| e.count).sum(),
            bounds: self.bounds,
            topics: self
                .order
                .iter()
                .filter_map(|t| self.topics.get(t).map(|e| (t, e)))
                .map(|(t, e)| TopicStats {
                    name: t.clone(),
                    type_name: e.type_name.clone(),
                    qos_yaml: e.qos_yaml.clone(),
                    type_hash: e.type_hash.clone(),
                    count: e.count,
                })
                .collect(),
        }
    }

    fn all_stats(&self) -> Vec<FileStats> {
        let mut all = self.previous.clone();
        all.push(self.current_stats());
        all
    }

    fn write_yaml(&self, sync: bool) -> Result<(), RecordError> {
        let state = if self.writer.is_some() {
            "recording"
        } else {
            "finished"
        };
        let text = info::render(&self.all_stats(), state)?;
        info::write_atomically(&self.dir, &text, sync)
    }

    fn finish_inner(&mut self) -> Result<BagSummary, RecordError> {
        let mut result = Ok(());
        if let Some(mut w) = self.writer.take() {
            result = w.finish().map(|_| ()).map_err(|e| self.mcap_err(e));
            if result.is_ok() {
                result = w
                    .into_inner()
                    .into_inner()
                    .map_err(|e| self.io_err(e.into_error()))
                    .and_then(|f| f.sync_all().map_err(|e| self.io_err(e)));
            }
        }
        // metadata.yaml even when the .mcap could not be finished (repair can still recover
        // its complete chunks, and the folder stays a rosbag2 folder).
        let yaml = self.write_yaml(true);
        unlock(&self.file);
        self.finished = true;
        result?;
        yaml?;
        let all = self.all_stats();
        let (start_ns, end_ns) = info::merge_bounds(&all).unwrap_or((0, 0));
        Ok(BagSummary {
            dir: self.dir.clone(),
            mcap_path: self.mcap_path.clone(),
            files: all.iter().map(|f| self.dir.join(&f.name)).collect(),
            message_counts: info::merge_topics(&all)
                .into_iter()
                .map(|t| (t.name, t.count))
                .collect(),
            start_ns,
            duration_ns: end_ns - start_ns,
        })
    }

    /// Finish the .mcap file (summary, indexes, footer), fsync it and write `metadata.yaml`.
    /// Dropping the writer does the same, but cannot report errors.
    pub fn finish(mut self) -> Result<BagSummary, RecordError> {
        self.finish_inner()
    }
}

impl Drop for BagWriter {
    fn drop(&mut self) {
        if self.finished {
            return;
        }
        match self.finish_inner() {
            Ok(s) => tracing::warn!(
                bag = %s.dir.display(),
                "recording dropped without finish(); bag finished on drop"
            ),
            Err(e) => tracing::error!(bag = %self.dir.display(), "cannot finish the bag: {e}"),
        }
    }
}

/// The stem of a bag's file names: `bag_0.mcap` → `bag`; else the folder name.
fn stem_of(first: &Path, dir: &Path) -> String {
    first
        .file_stem()
        .and_then(|s| s.to_str())
        .and_then(|s| s.rsplit_once('_'))
        .filter(|(_, n)| n.parse::<u64>().is_ok())
        .map(|(s, _)| s.to_string())
        .or_else(|| dir.file_name().map(|s| s.to_string_lossy().into_owned()))
        .unwrap_or_else(|| "robofly".into())
}

/// Take an exclusive advisory lock (`flock`) on `file` without waiting; false if another
/// process holds it. The kernel drops the lock when the holder dies, even by SIGKILL.
pub(crate) fn try_lock(file: &File) -> std::io::Result<bool> {
    use std::os::fd::AsRawFd;
    // SAFETY: flock on a file descriptor that `file` keeps open for the duration of the call.
    let r = unsafe { libc::flock(file.as_raw_fd(), libc::LOCK_EX | libc::LOCK_NB) };
    if r == 0 {
        return Ok(true);
    }
    let e = std::io::Error::last_os_error();
    if e.raw_os_error() == Some(libc::EWOULDBLOCK) {
        Ok(false)
    } else {
        Err(e)
    }
}

/// Release the lock of [`try_lock`] explicitly. Closing the descriptor is not enough: a child
/// that another thread forks at that moment holds a copy of the descriptor (and with it the
/// lock, which belongs to the open file) until its `exec` closes it, and a writer or probe
/// started in between would find the file "in use".
pub(crate) fn unlock(file: &File) {
    use std::os::fd::AsRawFd;
    // SAFETY: flock on a file descriptor that `file` keeps open for the duration of the call.
    // Unlocking a file this process does not lock is a no-op.
    unsafe { libc::flock(file.as_raw_fd(), libc::LOCK_UN) };
}

/// Fail with [`RecordError::InUse`] if a live writer holds `path` (the probe's lock is
/// released again at once).
pub(crate) fn ensure_unlocked(path: &Path) -> Result<(), RecordError> {
    let io = |source| RecordError::Io {
        path: path.to_path_buf(),
        source,
    };
    let f = File::open(path).map_err(io)?;
    if try_lock(&f).map_err(io)? {
        unlock(&f);
        Ok(())
    } else {
        Err(RecordError::InUse(path.to_path_buf()))
    }
}
