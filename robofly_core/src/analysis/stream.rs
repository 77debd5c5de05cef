//! One pass over a recording that hands each averaging window's samples to its consumer as
//! soon as the window is complete, so the analysis holds the windows being filled — never the
//! whole bag. Memory is independent of the recording's length.
//!
//! The rig's batches arrive in time order (one reliable writer per topic), so a window is
//! complete once both streams it needs have passed its end in its file, or its file ends.
//! Each window's samples and joint states are put in time order and a sample recorded twice
//! is kept once (as [`super::read_samples_by_file`] does for the whole bag); a sample that
//! arrives for a window already handed out is an error, never a silent omission.

use std::collections::BTreeMap;
use std::path::Path;

use super::Sample;
use super::WindowSpan;
use super::static_load::Pose;
use super::tracking::joint_samples;
use robofly_io::record::{BagReader, RecordError};

/// What a window's consumer gets: its samples and (if asked for) joint states, in time order.
#[derive(Debug, Clone, Copy)]
pub struct WindowData<'a> {
    /// The F/T samples with `from ≤ t < to`.
    pub samples: &'a [Sample],
    /// The joint angles with `from ≤ t < to` ([`robofly_io::wire::JOINT_NAMES`] order).
    pub joints: &'a [Pose],
}

/// What the pass saw of the whole recording.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct StreamSummary {
    /// Distinct F/T samples of the batch topic, over all files.
    pub samples: usize,
}

/// Errors of [`stream_windows`].
#[derive(Debug, thiserror::Error)]
pub enum StreamError {
    /// Reading the bag failed.
    #[error(transparent)]
    Record(#[from] RecordError),
    /// A sample came after its window had been handed out (the topic is out of time order).
    #[error(
        "{topic} in {file}: a sample at {t_s:.6} s arrived after its window (up to {to_s:.6} s) \
         was complete; the recording is not in time order"
    )]
    OutOfOrder {
        /// Topic.
        topic: String,
        /// The bag file.
        file: String,
        /// The sample's rig time (s).
        t_s: f64,
        /// The window's end (s).
        to_s: f64,
    },
    /// The consumer failed.
    #[error(transparent)]
    Consumer(#[from] anyhow::Error),
}

#[derive(Default)]
struct Open {
    samples: Vec<Sample>,
    joints: Vec<Pose>,
}

/// Read the bag folder once and call `consume(k, data)` for every window `k` of `windows`,
/// each when complete: its samples of the batch topic `wrench_topic` and, with `joint_topic`,
/// its joint states (a `robofly_msgs/msg/JointStateBatch` or `sensor_msgs/msg/JointState`
/// topic). A window of a file that holds no sample of it is handed out empty at the file's
/// end, so the consumer decides what a gap means. Returns the count of distinct samples.
pub fn stream_windows(
    bag_dir: &Path,
    wrench_topic: &str,
    joint_topic: Option<&str>,
    windows: &[WindowSpan],
    mut consume: impl FnMut(usize, WindowData<'_>) -> anyhow::Result<()>,
) -> Result<StreamSummary, StreamError> {
    let reader = BagReader::open(bag_dir)?;
    let files = reader.files().to_vec();
    // Per file: its windows by start.
    let mut by_file: BTreeMap<usize, Vec<usize>> = BTreeMap::new();
    for (k, w) in windows.iter().enumerate() {
        by_file.entry(w.file_index).or_default().push(k);
    }
    for ks in by_file.values_mut() {
        ks.sort_by_key(|&k| (windows[k].window_ns.0, windows[k].window_ns.1));
    }
    let mut open: BTreeMap<usize, Open> = BTreeMap::new();
    let mut done = vec![false; windows.len()];
    // Per file: the newest sample time seen (distinct samples are counted as they pass it).
    let mut newest: Vec<i64> = vec![i64::MIN; files.len()];
    let mut summary = StreamSummary::default();
    // High-water marks of the two streams in the current file.
    let (mut wrench_hw, mut joint_hw) = (i64::MIN, i64::MIN);
    let mut file = usize::MAX;
    let hand_out = |k: usize,
                    mut o: Open,
                    done: &mut Vec<bool>,
                    consume: &mut dyn FnMut(usize, WindowData<'_>) -> anyhow::Result<()>|
     -> Result<(), StreamError> {
        o.samples.sort_by_key(|s| s.t_ns);
        o.samples.dedup_by_key(|s| s.t_ns);
        o.joints.sort_by_key(|p| p.0);
        o.joints.dedup_by_key(|p| p.0);
        done[k] = true;
        consume(
            k,
            WindowData {
                samples: &o.samples,
                joints: &o.joints,
            },
        )?;
        Ok(())
    };
    let out_of_order = |topic: &str, file: usize, t: i64, k: usize| StreamError::OutOfOrder {
        topic: topic.to_string(),
        file: files
            .get(file)
            .map_or_else(String::new, |p| p.display().to_string()),
        t_s: t as f64 * 1e-9,
        to_s: windows[k].window_ns.1 as f64 * 1e-9,
    };
    let empty: Vec<usize> = Vec::new();
    for m in reader.messages() {
        let m = m?;
        let is_wrench = m.topic() == wrench_topic;
        let is_joint = joint_topic.is_some_and(|j| m.topic() == j);
        if !is_wrench && !is_joint {
            continue;
        }
        if m.file_index != file {
            // A new file: the windows of the previous one are complete.
            let left: Vec<usize> = by_file
                .get(&file)
                .unwrap_or(&empty)
                .iter()
                .copied()
                .filter(|&k| !done[k])
                .collect();
            for k in left {
                let o = open.remove(&k).unwrap_or_default();
                hand_out(k, o, &mut done, &mut consume)?;
            }
            file = m.file_index;
            (wrench_hw, joint_hw) = (i64::MIN, i64::MIN);
        }
        let ks = by_file.get(&file).unwrap_or(&empty);
        // The windows of this file that contain `t` (windows rarely overlap; a linear scan
        // from the first window that can contain `t` is short).
        let containing = |t: i64| {
            let first = ks.partition_point(|&k| windows[k].window_ns.1 <= t);
            ks[first..]
                .iter()
                .copied()
                .take_while(move |&k| windows[k].window_ns.0 <= t)
                .filter(move |&k| t < windows[k].window_ns.1)
        };
        if is_wrench {
            let b = m.wrench_batch()?;
            for (t, wrench, flags) in b.samples() {
                if t > newest[file] {
                    newest[file] = t;
                    summary.samples += 1;
                }
                wrench_hw = wrench_hw.max(t);
                for k in containing(t) {
                    if done[k] {
                        return Err(out_of_order(wrench_topic, file, t, k));
                    }
                    open.entry(k).or_default().samples.push(Sample {
                        t_ns: t,
                        wrench,
                        flags,
                    });
                }
            }
        } else {
            for s in joint_samples(&m)? {
                joint_hw = joint_hw.max(s.t_ns);
                for k in containing(s.t_ns) {
                    if done[k] {
                        return Err(out_of_order(m.topic(), file, s.t_ns, k));
                    }
                    open.entry(k).or_default().joints.push((s.t_ns, s.position));
                }
            }
        }
        // Windows both streams have passed are complete.
        let passed = if joint_topic.is_some() {
            wrench_hw.min(joint_hw)
        } else {
            wrench_hw
        };
        let ready: Vec<usize> = ks
            .iter()
            .copied()
            .take_while(|&k| windows[k].window_ns.1 <= passed)
            .filter(|&k| !done[k])
            .collect();
        for k in ready {
            let o = open.remove(&k).unwrap_or_default();
            hand_out(k, o, &mut done, &mut consume)?;
        }
    }
    // The last file's windows, and windows of files without any message of the topics.
    for k in 0..windows.len() {
        if !done[k] {
            let o = open.remove(&k).unwrap_or_default();
            hand_out(k, o, &mut done, &mut consume)?;
        }
    }
    Ok(summary)
}

#[cfg(test)]
mod tests {
    use super::*;
    use robofly_io::record::BagWriter;
    use robofly_io::topics;
    use robofly_io::wire::WrenchBatch;
    use robofly_io::wire::{Header, JOINT_NAMES, JointStateBatch, Time, Vector3};

    const DT: i64 = 1_000_000;

    fn write_bag(dir: &Path, batches: &[(i64, usize)], joints: bool) {
        let mut w = BagWriter::create(dir).expect("bag");
        w.add_topic::<WrenchBatch>(topics::WRENCH_BATCH, "")
            .unwrap();
        w.add_topic::<JointStateBatch>(topics::JOINT_STATE_BATCH, "")
            .unwrap();
        for &(first, n) in batches {
            let t0 = first * DT;
            let v = |k: usize| Vector3 {
                x: (first as usize + k) as f64,
                y: 0.0,
                z: 0.0,
            };
            let header = Header {
                stamp: Time::from_nanos(t0),
                frame_id: topics::SENSOR_FRAME.into(),
            };
            w.write(
                topics::WRENCH_BATCH,
                t0 as u64,
                &WrenchBatch {
                    header: header.clone(),
                    sample_period_ns: DT as u32,
                    first_index: first as u64,
                    force: (0..n).map(v).collect(),
                    torque: (0..n).map(v).collect(),
                    ..Default::default()
                },
            )
            .unwrap();
            if joints {
                w.write(
                    topics::JOINT_STATE_BATCH,
                    t0 as u64,
                    &JointStateBatch {
                        header,
                        sample_period_ns: DT as u32,
                        first_index: first as u64,
                        name: JOINT_NAMES.iter().map(|s| s.to_string()).collect(),
                        position: (0..n * 6)
                            .map(|i| (first as usize * 6 + i) as f32)
                            .collect(),
                        velocity: vec![0.0; n * 6],
                    },
                )
                .unwrap();
            }
        }
        w.finish().unwrap();
    }

    /// Per window handed out: its index, sample times and joint-state times (ms).
    type Got = Vec<(usize, Vec<i64>, Vec<i64>)>;

    fn collect(
        dir: &Path,
        windows: &[WindowSpan],
        joints: bool,
    ) -> Result<(StreamSummary, Got), StreamError> {
        let mut got = Vec::new();
        let s = stream_windows(
            dir,
            topics::WRENCH_BATCH,
            joints.then_some(topics::JOINT_STATE_BATCH),
            windows,
            |k, d| {
                got.push((
                    k,
                    d.samples.iter().map(|s| s.t_ns / DT).collect(),
                    d.joints.iter().map(|p| p.0 / DT).collect(),
                ));
                Ok(())
            },
        )?;
        Ok((s, got))
    }

    fn span(from: i64, to: i64) -> WindowSpan {
        WindowSpan {
            file_index: 0,
            window_ns: (from * DT, to * DT),
            segment_ns: (from * DT, to * DT),
            zero_ns: None,
        }
    }

    #[test]
    fn each_window_gets_exactly_its_samples_as_soon_as_it_is_complete() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().join("bag");
        // Samples 0..100 in batches of 10, one repeated batch (a duplicate is kept once).
        let mut batches: Vec<(i64, usize)> = (0..10).map(|b| (b * 10, 10)).collect();
        batches.insert(5, (40, 10));
        write_bag(&dir, &batches, true);
        let windows = [span(35, 62), span(5, 15), span(90, 100), span(200, 210)];
        let (summary, got) = collect(&dir, &windows, true).unwrap();
        assert_eq!(summary.samples, 100);
        // In order of completion: the window ending first comes first; the one past the
        // recording's end comes at the end, empty.
        let order: Vec<usize> = got.iter().map(|g| g.0).collect();
        assert_eq!(order, [1, 0, 2, 3]);
        for (k, samples, joints) in &got {
            let w = windows[*k];
            let expect: Vec<i64> = (w.window_ns.0 / DT..(w.window_ns.1 / DT).min(100)).collect();
            assert_eq!(samples, &expect, "window {k}");
            assert_eq!(joints, &expect, "window {k} joints");
        }
        // The joint values are the batch's, in JOINT_NAMES order.
        let mut first_pose = None;
        stream_windows(
            &dir,
            topics::WRENCH_BATCH,
            Some(topics::JOINT_STATE_BATCH),
            &[span(7, 8)],
            |_, d| {
                first_pose = Some(d.joints[0].1);
                Ok(())
            },
        )
        .unwrap();
        assert_eq!(first_pose, Some([42.0, 43.0, 44.0, 45.0, 46.0, 47.0]));
    }

    #[test]
    fn a_sample_after_its_window_was_handed_out_is_an_error() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().join("bag");
        write_bag(&dir, &[(0, 10), (10, 10), (3, 1)], false);
        let e = collect(&dir, &[span(0, 5)], false).expect_err("out of order");
        assert!(
            matches!(e, StreamError::OutOfOrder { .. }) && e.to_string().contains("bag_0.mcap"),
            "{e}"
        );
    }

    #[test]
    fn a_consumer_error_stops_the_pass() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().join("bag");
        write_bag(&dir, &[(0, 10), (10, 10)], false);
        let mut calls = 0;
        let e = stream_windows(
            &dir,
            topics::WRENCH_BATCH,
            None,
            &[span(0, 5), span(5, 10)],
            |_, _| {
                calls += 1;
                anyhow::bail!("no")
            },
        )
        .expect_err("consumer error");
        assert_eq!(calls, 1);
        assert_eq!(e.to_string(), "no");
    }
}
