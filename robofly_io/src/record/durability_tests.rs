//! Durability, recovery, append and reading of bags (pure Rust; the Python readers are in
//! `tests/tests/bag_durability.rs`).

use super::*;
use crate::wire::{Header, Time, Vector3, Wrench, WrenchBatch, WrenchStamped};
use std::path::Path;

const TOPIC: &str = "/robofly/wrench";

fn msg(i: u64) -> WrenchStamped {
    WrenchStamped {
        header: Header {
            stamp: Time::from_nanos(i as i64),
            frame_id: "s".into(),
        },
        wrench: Wrench {
            force: Vector3 {
                x: i as f64,
                y: 0.0,
                z: 0.0,
            },
            torque: Vector3::default(),
        },
    }
}

fn small_chunks() -> BagOptions {
    BagOptions {
        chunk_bytes: 512,
        max_chunk_age: None,
        ..BagOptions::default()
    }
}

fn yaml(dir: &Path) -> serde_yaml_ng::Value {
    let text = std::fs::read_to_string(dir.join("metadata.yaml")).expect("metadata.yaml");
    serde_yaml_ng::from_str(&text).expect("metadata.yaml parses")
}

fn indices(dir: &Path) -> Vec<(usize, u64)> {
    BagReader::open(dir)
        .unwrap()
        .messages()
        .map(|m| {
            let m = m.unwrap();
            (
                m.file_index,
                m.decode::<WrenchStamped>().unwrap().wrench.force.x as u64,
            )
        })
        .collect()
}

#[test]
fn metadata_yaml_exists_and_parses_right_after_creation() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("bag");
    let mut w = BagWriter::create(&dir).unwrap();
    let v = yaml(&dir);
    let i = &v["rosbag2_bagfile_information"];
    assert_eq!(i["version"].as_u64(), Some(9));
    assert_eq!(i["storage_identifier"].as_str(), Some("mcap"));
    assert_eq!(i["relative_file_paths"][0].as_str(), Some("bag_0.mcap"));
    assert_eq!(i["message_count"].as_u64(), Some(0));
    assert_eq!(
        i["custom_data"][info::STATE_KEY].as_str(),
        Some("recording")
    );
    w.add_topic::<WrenchStamped>(TOPIC, "").unwrap();
    let v = yaml(&dir);
    assert_eq!(
        v["rosbag2_bagfile_information"]["topics_with_message_count"][0]["topic_metadata"]["type"]
            .as_str(),
        Some("geometry_msgs/msg/WrenchStamped")
    );
    for i in 0..5 {
        w.write(TOPIC, i, &msg(i)).unwrap();
    }
    w.checkpoint().unwrap();
    assert_eq!(
        yaml(&dir)["rosbag2_bagfile_information"]["message_count"].as_u64(),
        Some(5)
    );
    // The magic and header are on disk from the start.
    let bytes = std::fs::read(dir.join("bag_0.mcap")).unwrap();
    assert_eq!(&bytes[..8], mcap::MAGIC);
    w.finish().unwrap();
}

#[test]
fn a_dropped_writer_leaves_a_complete_bag() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("bag");
    {
        let mut w = BagWriter::create_with(&dir, small_chunks()).unwrap();
        w.add_topic::<WrenchStamped>(TOPIC, "").unwrap();
        for i in 0..50 {
            w.write(TOPIC, 1000 + i, &msg(i)).unwrap();
        }
        w.write_metadata("condition/000", BTreeMap::from([("a".into(), "1".into())]))
            .unwrap();
        // No finish(): an error path returns early.
    }
    let status = inspect_bag(&dir).unwrap();
    assert!(status.is_complete(), "{status}");
    let bytes = std::fs::read(dir.join("bag_0.mcap")).unwrap();
    assert!(mcap::Summary::read(&bytes).unwrap().is_some());
    assert_eq!(indices(&dir), (0..50).map(|i| (0, i)).collect::<Vec<_>>());
    let v = yaml(&dir);
    assert_eq!(
        v["rosbag2_bagfile_information"]["message_count"].as_u64(),
        Some(50)
    );
    assert_eq!(
        v["rosbag2_bagfile_information"]["duration"]["nanoseconds"].as_u64(),
        Some(49)
    );
    assert_eq!(
        v["rosbag2_bagfile_information"]["custom_data"][info::STATE_KEY].as_str(),
        Some("finished")
    );
    let r = BagReader::open(&dir).unwrap();
    assert_eq!(
        r.metadata_named("condition/000").unwrap().unwrap().entries["a"],
        "1"
    );
    // Repair leaves a complete bag alone.
    let rep = repair_bag(&dir).unwrap();
    assert!(!rep.changed(), "{rep}");
}

/// What a SIGKILL leaves: the file as the kernel has it, without the writer's buffers. The
/// writer is leaked (no Drop), and the bytes are copied to another folder (the leaked writer
/// still holds its lock on the original).
fn killed_copy(w: BagWriter, to: &Path) {
    let dir = w.dir().to_path_buf();
    std::mem::forget(w);
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(&dir).unwrap() {
        let p = e.unwrap().path();
        std::fs::copy(&p, to.join(p.file_name().unwrap())).unwrap();
    }
}

#[test]
fn after_a_kill_repair_keeps_everything_before_the_checkpoint() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("bag");
    let mut w = BagWriter::create_with(&dir, small_chunks()).unwrap();
    w.add_topic::<WrenchStamped>(TOPIC, "").unwrap();
    w.write_run_info("a = 1\n", None).unwrap();
    for i in 0..100 {
        w.write(TOPIC, i, &msg(i)).unwrap();
    }
    w.write_metadata("condition/000", BTreeMap::new()).unwrap();
    w.checkpoint().unwrap();
    for i in 100..113 {
        w.write(TOPIC, i, &msg(i)).unwrap();
    }
    let killed = tmp.path().join("killed");
    killed_copy(w, &killed);
    assert!(!inspect_bag(&killed).unwrap().is_complete());
    assert!(matches!(
        BagReader::open(&killed).unwrap().messages().last(),
        Some(Err(RecordError::NeedsRepair { .. }))
    ));
    let rep = repair_bag(&killed).unwrap();
    assert!(rep.changed());
    let text = rep.to_string();
    assert!(text.contains("rewritten"), "{text}");
    assert!(killed.join("bag_0.mcap.damaged").exists());
    let got = indices(&killed);
    assert!(
        got.len() >= 100,
        "lost messages before the checkpoint: {}",
        got.len()
    );
    assert_eq!(
        got,
        (0..got.len() as u64).map(|i| (0, i)).collect::<Vec<_>>()
    );
    let status = inspect_bag(&killed).unwrap();
    assert!(status.is_complete(), "{status}");
    let v = yaml(&killed);
    assert_eq!(
        v["rosbag2_bagfile_information"]["message_count"].as_u64(),
        Some(got.len() as u64)
    );
    let r = BagReader::open(&killed).unwrap();
    assert!(r.metadata_named("condition/000").unwrap().is_some());
    assert!(r.metadata_named("robofly.run").unwrap().is_some());
    assert_eq!(r.attachments().unwrap()[0].data, b"a = 1\n");
    // Repairing again changes nothing.
    assert!(!repair_bag(&killed).unwrap().changed());
}

#[test]
fn a_live_writer_is_not_repaired_or_appended_to() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("bag");
    let w = BagWriter::create(&dir).unwrap();
    assert!(matches!(repair_bag(&dir), Err(RecordError::InUse(_))));
    assert!(matches!(
        BagWriter::append(&dir),
        Err(RecordError::InUse(_))
    ));
    drop(w);
    // The writer unlocks the file explicitly when it finishes: a child that another test
    // thread forks meanwhile (it runs `ip`, `python`, …) holds a copy of the descriptor until
    // its exec, but no longer the lock.
    BagWriter::append(&dir).expect("append after the writer is gone");
}

/// A forked child that has not exec'd yet holds a copy of the writer's descriptor; the
/// finished writer must not leave the lock with it.
#[test]
fn a_forked_child_does_not_keep_the_lock() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("bag");
    let w = BagWriter::create(&dir).unwrap();
    // SAFETY: the child only sleeps and exits (async-signal-safe calls), never returns into
    // the test harness.
    let pid = unsafe { libc::fork() };
    assert!(pid >= 0, "fork");
    if pid == 0 {
        // SAFETY: in the forked child: only async-signal-safe calls, and `_exit` never returns.
        unsafe {
            libc::sleep(3);
            libc::_exit(0);
        }
    }
    w.finish().unwrap();
    let appended = BagWriter::append(&dir);
    // SAFETY: `pid` is our own child; killing and reaping it touches no memory of ours.
    unsafe {
        libc::kill(pid, libc::SIGKILL);
        libc::waitpid(pid, std::ptr::null_mut(), 0);
    }
    appended.expect("append while a fork of the writer's process still holds its descriptor");
}

#[test]
fn append_adds_a_file_and_reads_back_in_order() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("run");
    let mut w = BagWriter::create_with(&dir, small_chunks()).unwrap();
    w.add_topic::<WrenchStamped>(TOPIC, "- depth: 7\n").unwrap();
    for i in 0..30 {
        w.write(TOPIC, 500 + i, &msg(i)).unwrap();
    }
    w.write_metadata("condition/000", BTreeMap::new()).unwrap();
    w.write_run_info("a = 1\n", None).unwrap();
    w.finish().unwrap();

    let mut w = BagWriter::append_with(&dir, small_chunks()).unwrap();
    assert_eq!(w.mcap_path(), dir.join("run_1.mcap"));
    assert_eq!(w.count(TOPIC), 30);
    // The topic is declared again in the new file; adding it again is a no-op, another type
    // is refused.
    w.add_topic::<WrenchStamped>(TOPIC, "- depth: 7\n").unwrap();
    assert!(matches!(
        w.add_topic::<WrenchBatch>(TOPIC, ""),
        Err(RecordError::TypeConflict { .. })
    ));
    for i in 30..50 {
        // A resumed rig clock restarts: times overlap the first file.
        w.write(TOPIC, 100 + i, &msg(i)).unwrap();
    }
    w.write_metadata("condition/001", BTreeMap::new()).unwrap();
    let s = w.finish().unwrap();
    assert_eq!(s.files.len(), 2);
    assert_eq!(s.message_counts[TOPIC], 50);
    assert_eq!(s.start_ns, 130);
    assert_eq!(s.duration_ns, 529 - 130);

    let got = indices(&dir);
    let want: Vec<(usize, u64)> = (0..30)
        .map(|i| (0, i))
        .chain((30..50).map(|i| (1, i)))
        .collect();
    assert_eq!(got, want);
    let v = yaml(&dir);
    let i = &v["rosbag2_bagfile_information"];
    assert_eq!(i["message_count"].as_u64(), Some(50));
    assert_eq!(i["relative_file_paths"].as_sequence().unwrap().len(), 2);
    assert_eq!(i["files"][0]["message_count"].as_u64(), Some(30));
    assert_eq!(i["files"][1]["message_count"].as_u64(), Some(20));
    assert_eq!(
        i["files"][1]["starting_time"]["nanoseconds_since_epoch"].as_u64(),
        Some(130)
    );
    assert_eq!(
        i["topics_with_message_count"][0]["message_count"].as_u64(),
        Some(50)
    );
    assert_eq!(
        i["topics_with_message_count"][0]["topic_metadata"]["offered_qos_profiles"][0]["depth"]
            .as_u64(),
        Some(7)
    );
    let r = BagReader::open(&dir).unwrap();
    let names: Vec<(usize, String)> = r
        .metadata()
        .unwrap()
        .into_iter()
        .map(|m| (m.file_index, m.name))
        .collect();
    assert_eq!(
        names,
        vec![
            (0, "condition/000".to_string()),
            (0, "robofly.run".to_string()),
            (1, "condition/001".to_string())
        ]
    );
    assert!(inspect_bag(&dir).unwrap().is_complete());
}

#[test]
fn append_refuses_a_damaged_bag_until_repaired() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("bag");
    let mut w = BagWriter::create_with(&dir, small_chunks()).unwrap();
    w.add_topic::<WrenchStamped>(TOPIC, "").unwrap();
    for i in 0..40 {
        w.write(TOPIC, i, &msg(i)).unwrap();
    }
    w.checkpoint().unwrap();
    let killed = tmp.path().join("k");
    killed_copy(w, &killed);
    assert!(matches!(
        BagWriter::append(&killed),
        Err(RecordError::NeedsRepair { .. })
    ));
    repair_bag(&killed).unwrap();
    let mut w = BagWriter::append(&killed).unwrap();
    w.write(TOPIC, 40, &msg(40)).unwrap();
    w.finish().unwrap();
    let got = indices(&killed);
    assert_eq!(got.len(), 41);
    assert_eq!(got.last(), Some(&(1, 40)));
}

#[test]
fn wrench_batches_are_read_per_file_and_merged() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("bag");
    let batch = |t0: i64, x: f64| WrenchBatch {
        header: Header {
            stamp: Time::from_nanos(t0),
            frame_id: "s".into(),
        },
        sample_period_ns: 10,
        first_index: 0,
        force: vec![Vector3 { x, y: 0.0, z: 0.0 }; 3],
        torque: vec![Vector3::default(); 3],
        ..Default::default()
    };
    let mut w = BagWriter::create(&dir).unwrap();
    w.add_topic::<WrenchBatch>(crate::topics::WRENCH_BATCH, "")
        .unwrap();
    w.write(crate::topics::WRENCH_BATCH, 0, &batch(100, 1.0))
        .unwrap();
    w.write(crate::topics::WRENCH_BATCH, 0, &batch(100, 1.0))
        .unwrap();
    w.finish().unwrap();
    let mut w = BagWriter::append(&dir).unwrap();
    w.write(crate::topics::WRENCH_BATCH, 0, &batch(0, 2.0))
        .unwrap();
    w.finish().unwrap();
    let per = read_wrench_batches_by_file(&dir).unwrap();
    assert_eq!(per.len(), 2);
    assert_eq!(
        per[0].iter().map(|s| s.0).collect::<Vec<_>>(),
        [100, 110, 120]
    );
    assert_eq!(per[1][0], (0, [2.0, 0.0, 0.0, 0.0, 0.0, 0.0]));
    let all = read_wrench_batches(&dir).unwrap();
    assert_eq!(
        all.iter().map(|s| s.0).collect::<Vec<_>>(),
        [0, 10, 20, 100, 110, 120]
    );
    // A single file works too.
    assert_eq!(
        read_wrench_batches(dir.join("bag_0.mcap")).unwrap().len(),
        3
    );
}

/// A small bag (several chunks, metadata records and attachments between them) as bytes,
/// with the messages, metadata names and attachment names in write order.
/// Messages (log time, payload), metadata record names, attachment names.
type Contents = (Vec<(u64, Vec<u8>)>, Vec<String>, Vec<String>);

fn small_bag() -> (Vec<u8>, Contents) {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("bag");
    let mut w = BagWriter::create_with(
        &dir,
        BagOptions {
            chunk_bytes: 300,
            max_chunk_age: None,
            ..BagOptions::default()
        },
    )
    .unwrap();
    w.add_topic::<WrenchStamped>(TOPIC, "").unwrap();
    w.add_topic::<crate::wire::Clock>("/clock", "").unwrap();
    let mut msgs = Vec::new();
    let mut meta = Vec::new();
    let mut att = Vec::new();
    w.attach("config/run.toml", "application/toml", 0, b"x = 1\n")
        .unwrap();
    att.push("config/run.toml".to_string());
    for i in 0..24u64 {
        let m = msg(i);
        w.write(TOPIC, i, &m).unwrap();
        msgs.push((i, crate::wire::encode(&m).unwrap()));
        if i % 5 == 4 {
            let c = crate::wire::Clock {
                clock: Time::from_nanos(i as i64),
            };
            w.write("/clock", i, &c).unwrap();
            msgs.push((i, crate::wire::encode(&c).unwrap()));
        }
        if i % 8 == 7 {
            let name = format!("condition/{i:03}");
            w.write_metadata(&name, BTreeMap::from([("i".into(), i.to_string())]))
                .unwrap();
            meta.push(name);
        }
        if i == 12 {
            w.attach("mid.bin", "application/octet-stream", i, &[7u8; 40])
                .unwrap();
            att.push("mid.bin".to_string());
        }
    }
    w.finish().unwrap();
    (
        std::fs::read(dir.join("bag_0.mcap")).unwrap(),
        (msgs, meta, att),
    )
}

/// Read a recovered MCAP with the mcap crate itself (the independent check that it is valid).
fn read_back(bytes: &[u8]) -> Contents {
    let summary = mcap::Summary::read(bytes).unwrap().expect("summary");
    let msgs = mcap::MessageStream::new(bytes)
        .unwrap()
        .map(|m| {
            let m = m.unwrap();
            (m.log_time, m.data.into_owned())
        })
        .collect();
    let meta = summary
        .metadata_indexes
        .iter()
        .map(|i| mcap::read::metadata(bytes, i).unwrap().name)
        .collect();
    let att = summary
        .attachment_indexes
        .iter()
        .map(|i| mcap::read::attachment(bytes, i).unwrap().name)
        .collect();
    (msgs, meta, att)
}

#[test]
fn recovery_at_every_cut_keeps_a_prefix_of_whole_records() {
    let (bytes, (msgs, meta, att)) = small_bag();
    assert!(
        bytes.len() > 2000,
        "{} bytes: make the bag larger",
        bytes.len()
    );
    let mut last = (0, 0, 0);
    let mut chunk_counts = std::collections::BTreeSet::new();
    for cut in 0..=bytes.len() {
        let input = &bytes[..cut];
        let mut out = std::io::Cursor::new(Vec::new());
        let r = recover(input, cut as u64, Path::new("mem"), &mut out, 1 << 20)
            .unwrap_or_else(|e| panic!("cut at {cut}: {e}"));
        let out = out.into_inner();
        let (m, md, at) = read_back(&out);
        // Exactly a prefix of what was written: nothing partial, nothing reordered.
        assert_eq!(&msgs[..m.len()], &m[..], "messages, cut at {cut}");
        assert_eq!(&meta[..md.len()], &md[..], "metadata, cut at {cut}");
        assert_eq!(&att[..at.len()], &at[..], "attachments, cut at {cut}");
        assert_eq!(r.kept.messages as usize, m.len());
        assert_eq!(r.stats.messages as usize, m.len());
        // Never less at a later cut.
        assert!(
            m.len() >= last.0 && md.len() >= last.1 && at.len() >= last.2,
            "at {cut}"
        );
        last = (m.len(), md.len(), at.len());
        chunk_counts.insert(r.chunks);
        if cut < bytes.len() {
            assert!(!matches!(r.tail, Tail::Complete), "cut at {cut}");
        }
    }
    assert_eq!(last, (msgs.len(), meta.len(), att.len()));
    assert!(chunk_counts.len() > 4, "too few chunks: {chunk_counts:?}");
}

#[test]
fn recovery_of_a_file_without_its_header_writes_an_empty_valid_mcap() {
    for cut in [0usize, 3, 8, 12] {
        let (bytes, ..) = small_bag();
        let mut out = std::io::Cursor::new(Vec::new());
        let r = recover(&bytes[..cut], cut as u64, Path::new("m"), &mut out, 1 << 20).unwrap();
        assert_eq!(r.kept, repair::RecordCounts::default());
        let (m, ..) = read_back(&out.into_inner());
        assert!(m.is_empty());
    }
    let junk = b"definitely not an MCAP file";
    let mut out = std::io::Cursor::new(Vec::new());
    assert!(matches!(
        recover(
            &junk[..],
            junk.len() as u64,
            Path::new("j"),
            &mut out,
            1 << 20
        ),
        Err(RecordError::NotMcap(_))
    ));
}

#[test]
fn old_chunks_are_closed_by_age() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("bag");
    let mut w = BagWriter::create_with(
        &dir,
        BagOptions {
            chunk_bytes: 1 << 30,
            max_chunk_age: Some(std::time::Duration::ZERO),
            ..BagOptions::default()
        },
    )
    .unwrap();
    w.add_topic::<WrenchStamped>(TOPIC, "").unwrap();
    for i in 0..6 {
        w.write(TOPIC, i, &msg(i)).unwrap();
    }
    // Without a checkpoint, what a kill leaves already holds the closed chunks.
    let killed = tmp.path().join("k");
    killed_copy(w, &killed);
    repair_bag(&killed).unwrap();
    assert_eq!(indices(&killed).len(), 6);
}

/// A finished bag of 100 messages in small chunks with the records `condition/000`
/// (messages 0..=49) and `condition/001` (50..=99), each written after its messages' chunks.
fn bag_with_two_conditions(dir: &Path) -> PathBuf {
    let mut w = BagWriter::create_with(dir, small_chunks()).unwrap();
    w.add_topic::<WrenchStamped>(TOPIC, "").unwrap();
    for (k, (a, b)) in [(0u64, 49u64), (50, 99)].into_iter().enumerate() {
        for i in a..=b {
            w.write(TOPIC, i, &msg(i)).unwrap();
        }
        w.checkpoint().unwrap();
        let meta = std::collections::BTreeMap::from([
            ("start_ns".to_string(), a.to_string()),
            ("end_ns".to_string(), b.to_string()),
        ]);
        w.write_metadata(&format!("condition/{k:03}"), meta)
            .unwrap();
        w.checkpoint().unwrap();
    }
    w.finish().unwrap().mcap_path
}

fn flip_bit(path: &Path, at: u64) {
    let mut b = std::fs::read(path).unwrap();
    b[at as usize] ^= 0x10;
    std::fs::write(path, b).unwrap();
}

fn metadata_names(dir: &Path) -> Vec<String> {
    BagReader::open(dir)
        .unwrap()
        .metadata()
        .unwrap()
        .into_iter()
        .map(|m| m.name)
        .collect()
}

#[test]
fn a_flipped_bit_inside_a_chunk_is_found_named_and_repaired_with_its_condition() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("bag");
    let file = bag_with_two_conditions(&dir);
    let summary = scan::read_summary(&file).unwrap().unwrap();
    // A chunk holding messages of the second condition only.
    let chunk = summary
        .chunk_indexes
        .iter()
        .find(|c| c.message_start_time >= 60 && c.message_end_time <= 90)
        .expect("a chunk inside the second condition")
        .clone();
    flip_bit(&file, chunk.chunk_start_offset + chunk.chunk_length / 2);

    // The summary is intact: only reading the chunks finds the damage.
    assert!(inspect_bag(&dir).unwrap().is_complete());
    let status = verify_bag(&dir).unwrap();
    assert!(!status.is_complete());
    // The chunk fails, and with it the data section's CRC, which covers every byte of it.
    let damage = status.files[0].damage();
    assert_eq!(damage.len(), 2, "{damage:?}");
    assert!(
        damage[0].contains("data section fails its CRC"),
        "{damage:?}"
    );
    assert!(
        damage[1].contains("bag_0.mcap")
            && damage[1].contains(&format!("chunk at byte {}", chunk.chunk_start_offset)),
        "{damage:?}"
    );
    let shown = status.to_string();
    assert!(
        shown.contains("INCOMPLETE") && shown.contains("DAMAGED"),
        "{shown}"
    );

    // A reader stops at the damaged chunk with an error naming the file and the chunk.
    let err = BagReader::open(&dir)
        .unwrap()
        .messages()
        .find_map(Result::err)
        .expect("the damaged chunk is an error");
    let text = err.to_string();
    assert!(matches!(err, RecordError::Checksum { .. }), "{text}");
    assert!(
        text.contains("bag_0.mcap") && text.contains(&chunk.chunk_start_offset.to_string()),
        "{text}"
    );

    // Repair drops the chunk and the record of the condition whose messages it held.
    let report = repair_bag(&dir).unwrap();
    let repair::FileAction::Rewritten { recovered, .. } = &report.files[0].action else {
        panic!("a damaged chunk is repaired: {report}");
    };
    assert_eq!(recovered.bad_chunks.len(), 1);
    assert_eq!(recovered.dropped_records, vec!["condition/001".to_string()]);
    assert!(report.to_string().contains("condition/001"), "{report}");
    assert!(verify_bag(&dir).unwrap().is_complete());
    assert_eq!(metadata_names(&dir), vec!["condition/000".to_string()]);
    let kept = indices(&dir);
    assert_eq!(
        kept.iter().filter(|(_, i)| *i < 50).count(),
        50,
        "the first condition's messages are all kept"
    );
    assert!(kept.len() < 100);
    // Now intact: a second repair changes nothing.
    assert!(matches!(
        repair_bag(&dir).unwrap().files[0].action,
        repair::FileAction::Intact
    ));
}

#[test]
fn a_flipped_bit_in_the_opening_magic_is_found_and_repaired() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("bag");
    let file = bag_with_two_conditions(&dir);
    flip_bit(&file, 3);
    let status = verify_bag(&dir).unwrap();
    assert!(!status.is_complete());
    let damage = status.files[0].damage().join("\n");
    assert!(damage.contains("opening magic"), "{damage}");
    assert!(damage.contains("data section fails its CRC"), "{damage}");
    let report = repair_bag(&dir).unwrap();
    assert!(matches!(
        report.files[0].action,
        repair::FileAction::Rewritten { .. }
    ));
    assert!(verify_bag(&dir).unwrap().is_complete());
    assert_eq!(indices(&dir).len(), 100);
    assert_eq!(metadata_names(&dir).len(), 2);
}

#[test]
fn a_flipped_bit_outside_the_chunks_fails_the_data_or_summary_crc() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("bag");
    let file = bag_with_two_conditions(&dir);
    let bytes = std::fs::read(&file).unwrap();
    // In the data section: the name of a metadata record (not in a chunk).
    let at = bytes
        .windows(13)
        .position(|w| w == b"condition/000")
        .expect("the record's name") as u64;
    flip_bit(&file, at + 2);
    let damage = verify_bag(&dir).unwrap().files[0].damage().join("\n");
    assert!(damage.contains("data section fails its CRC"), "{damage}");
    flip_bit(&file, at + 2);
    assert!(verify_bag(&dir).unwrap().is_complete());
    // In the summary section: the high byte of the last summary offset record's length,
    // right before the footer (still a record that parses).
    let footer_at = (bytes.len() - 8 - 29) as u64;
    assert_eq!(
        bytes[footer_at as usize - 26],
        mcap::records::op::SUMMARY_OFFSET
    );
    flip_bit(&file, footer_at - 1);
    let status = verify_bag(&dir).unwrap();
    let damage = status.files[0].damage().join("\n");
    assert!(damage.contains("summary section fails its CRC"), "{damage}");
    repair_bag(&dir).unwrap();
    assert!(verify_bag(&dir).unwrap().is_complete());
    assert_eq!(indices(&dir).len(), 100);
}
