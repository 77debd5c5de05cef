//! The simulated rig node and the controller, as separate DDS participants, run a short
//! maneuver over ROS 2 (in a private network namespace). The recording holds every setpoint
//! and every sensor sample of the maneuver without gaps, and its wrench equals the rig's own
//! output; an independent reader (Python `rosbags`) agrees. The per-sample wrench topic
//! (best effort, live only: not recorded) carries the rig's exact values.
// Test code: an unwrap that fails is a failed test.
#![allow(clippy::unwrap_used)]

use robofly_core::controller::{
    self, Controller, LinearMotorMap, Segment, SegmentReport, StreamConfig,
};
use robofly_core::rig::sim_backend::SimRigBackend;
use robofly_core::rig::{ClockMode, RigNodeConfig, RigReport, RigSample};
use robofly_io::record::BagWriter;
use robofly_io::topics;
use robofly_io::transport::Transport;
use robofly_io::transport::ros2::{NetworkConfig, Ros2Transport};
use robofly_io::wire::*;
use robofly_tests::rig::{RigThread, read_topic, wait_matched_sub};
use std::collections::BTreeMap;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

const NET: NetworkConfig = NetworkConfig {
    domain_id: 0,
    localhost_only: true,
};

struct Run {
    rig: RigReport,
    stream: SegmentReport,
    plan_len: usize,
    /// What arrived on `/robofly/wrench` (live, best effort).
    singles: Vec<WrenchStamped>,
    counts: BTreeMap<String, u64>,
    dir: std::path::PathBuf,
    _tmp: tempfile::TempDir,
}

fn run(mode: ClockMode, duration_s: f64) -> Run {
    let rig = RigThread::spawn(
        Ros2Transport::create("rig", NET).unwrap(),
        SimRigBackend::new(sim_rig::config::RigConfig::default(), 7).unwrap(),
        RigNodeConfig {
            mode,
            keep_samples: true,
            ..Default::default()
        },
    );
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("maneuver");
    let mut bag = BagWriter::create(&dir).unwrap();
    controller::stream::add_recorded_topics(&mut bag, &robofly_io::topics::Topics::default())
        .unwrap();
    bag.write_run_info("[maneuver]\nkind = \"sine\"\n", None)
        .unwrap();
    let cfg = StreamConfig::default();
    let map = LinearMotorMap::default();
    let plan = robofly_tests::rig::sine_plan(&map, cfg.control_rate_hz, duration_s);
    let mut t = Ros2Transport::create("controller", NET).unwrap();
    // A viewer of the per-sample wrench topic, on the controller's participant.
    let mut wrench = t
        .subscriber::<WrenchStamped>(topics::WRENCH, topics::wrench_qos_reader())
        .unwrap();
    let mut ctl = Controller::new(t, cfg, "end-to-end".into()).unwrap();
    ctl.expect_rig_writers(rig.ids);
    ctl.connect().unwrap();
    wait_matched_sub(&*wrench, 1, "the /robofly/wrench viewer");
    let start_ns = match mode {
        ClockMode::LockStep => 1_000_000_000,
        // Rig time is UNIX time on the rig's own 1 ms grid: start half a second after a sample
        // the rig has just published, so that setpoint stamps and rig steps coincide.
        ClockMode::RealTime => {
            let mut w = wrench
                .recv_timeout(robofly_tests::rig::DISCOVERY)
                .unwrap()
                .expect("no wrench from the real-time rig");
            // The newest one: older samples may wait in the queue.
            while let Some(newer) = wrench.try_recv().unwrap() {
                w = newer;
            }
            w.header.stamp.as_nanos() + 500_000_000
        }
    };
    let done = Arc::new(AtomicBool::new(false));
    let viewer = {
        let done = done.clone();
        std::thread::spawn(move || {
            let mut got = Vec::new();
            while !done.load(Ordering::Relaxed) {
                if let Some(m) = wrench
                    .recv_timeout(std::time::Duration::from_millis(5))
                    .unwrap()
                {
                    got.push(m);
                }
            }
            while let Some(m) = wrench.try_recv().unwrap() {
                got.push(m);
            }
            got
        })
    };
    let seg = Segment {
        index: 0,
        seed: 7,
        start_ns,
        reset: true,
    };
    let stream = ctl
        .run_segment(&seg, &plan, &map, &mut bag, &AtomicBool::new(false))
        .unwrap();
    assert!(!ctl.disturbances().any(), "{:?}", ctl.disturbances());
    let summary = bag.finish().unwrap();
    let rig = rig.stop();
    done.store(true, Ordering::Relaxed);
    let singles = viewer.join().unwrap();
    drop(ctl);
    Run {
        rig,
        stream,
        plan_len: plan.len(),
        singles,
        counts: summary.message_counts,
        dir,
        _tmp: tmp,
    }
}

fn check(r: &Run) {
    let dt = 1_000_000i64;
    let start = r.stream.start_ns;
    let end = start + (r.plan_len as i64 - 1) * dt;
    assert_eq!(r.stream.end_ns, end);

    // Every setpoint, once, on the 1 kHz grid, in order.
    let chunks: Vec<JointTrajectory> = read_topic(&r.dir, topics::JOINT_SETPOINTS);
    let stamps: Vec<i64> = chunks
        .iter()
        .flat_map(|c| {
            let base = c.header.stamp.as_nanos();
            c.points
                .iter()
                .map(move |p| base + p.time_from_start.as_nanos())
        })
        .collect();
    assert_eq!(stamps.len(), r.plan_len);
    assert!(
        stamps
            .iter()
            .enumerate()
            .all(|(k, s)| *s == start + k as i64 * dt)
    );
    let acts: Vec<ActuatorTrajectory> = read_topic(&r.dir, topics::ACTUATOR_SETPOINTS);
    assert_eq!(
        acts.iter().map(|a| a.points.len()).sum::<usize>(),
        r.plan_len
    );

    // The rig executed all of them, with no underrun.
    assert_eq!(r.rig.underruns, 0, "look-ahead underruns");
    assert_eq!(r.rig.refused_chunks, 0);
    assert_eq!(r.rig.foreign_chunks, 0);
    assert!(r.rig.executed_setpoints >= r.plan_len as u64 - 1);

    // Every sensor sample of the maneuver is in the recording (batched topic, reliable),
    // without gaps, equal to the rig's own output.
    let rig_samples: BTreeMap<i64, RigSample> = r.rig.samples.iter().copied().collect();
    let batches: Vec<WrenchBatch> = read_topic(&r.dir, topics::WRENCH_BATCH);
    let mut recorded = BTreeMap::new();
    let mut last_index: Option<u64> = None;
    for b in &batches {
        if let Some(li) = last_index {
            assert_eq!(b.first_index, li + 1, "gap in wrench batches");
        }
        // The simulated transducer's batches come in the gauge form (ADC codes): decoded,
        // they must be the rig's own samples bit for bit.
        assert!(
            b.is_gauge_form(),
            "batch at {:?} not in the gauge form",
            b.header.stamp
        );
        for (ns, w, _) in b.samples() {
            assert!(
                recorded.insert(ns, w).is_none(),
                "sample at {ns} ns recorded twice"
            );
        }
        last_index = Some(b.first_index + b.len() as u64 - 1);
    }
    let mut n = 0;
    for (ns, s) in rig_samples.range(start..=end) {
        let w = recorded
            .get(ns)
            .unwrap_or_else(|| panic!("rig sample at {ns} ns missing from the recording"));
        assert_eq!(w[..3], s.force, "force at {ns}");
        assert_eq!(w[3..], s.torque, "torque at {ns}");
        n += 1;
    }
    assert_eq!(n, r.plan_len, "one sensor sample per setpoint period");
    // The motion followed the setpoints: the rig's joints at each setpoint stamp.
    let plan_pos: Vec<f64> = chunks
        .iter()
        .flat_map(|c| c.points.iter().map(|p| p.positions[0]))
        .collect();
    for (k, s) in stamps.iter().zip(&plan_pos) {
        assert_eq!(rig_samples[k].commanded[0], *s);
    }
    // The per-sample topic is not recorded from the wire: the bag holds every batched sample
    // again decoded as `WrenchStamped` on it (N, N·m), one per sample, for the ROS 2 tools.
    assert_eq!(
        r.counts.get(topics::WRENCH).copied().unwrap_or(0),
        recorded.len() as u64
    );
    assert_eq!(
        r.counts.get(robofly_io::names::CLOCK).copied().unwrap_or(0),
        0
    );
    assert!(!r.singles.is_empty(), "no /robofly/wrench sample arrived");
    for w in &r.singles {
        let ns = w.header.stamp.as_nanos();
        let s = rig_samples
            .get(&ns)
            .unwrap_or_else(|| panic!("/robofly/wrench at {ns} ns is no rig sample"));
        let v = &w.wrench;
        assert_eq!([v.force.x, v.force.y, v.force.z], s.force, "at {ns}");
        assert_eq!([v.torque.x, v.torque.y, v.torque.z], s.torque, "at {ns}");
        assert_eq!(w.header.frame_id, "robofly/ft_sensor");
    }
    // Joint states and diagnostics were recorded too.
    assert!(!read_topic::<JointStateBatch>(&r.dir, topics::JOINT_STATE_BATCH).is_empty());
    assert!(!read_topic::<DiagnosticArray>(&r.dir, topics::DIAGNOSTICS).is_empty());

    // An independent reader sees the same setpoints and samples.
    if let Some(py) = robofly_tests::ros2::python(&["rosbags", "mcap", "mcap_ros2"]) {
        let out = std::process::Command::new(py)
            .arg(robofly_tests::ros2::script("read_bag.py"))
            .arg(&r.dir)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        assert_eq!(
            v["rosbags"]["setpoints"].as_u64().unwrap(),
            r.plan_len as u64
        );
        let batch = v["rosbags"]["batch"].as_array().unwrap();
        assert_eq!(batch.len(), recorded.len());
        // The gauge form decoded independently (Python, its own summation): the rig's
        // samples to rounding.
        for row in batch {
            let ns = row[1].as_i64().unwrap();
            for (j, want) in recorded[&ns].iter().enumerate() {
                let got = row[2 + j].as_f64().unwrap();
                assert!(
                    (got - want).abs() <= 1e-12 * (1.0 + want.abs()),
                    "{ns} ns component {j}: {got} vs {want}"
                );
            }
        }
    }
}

#[test]
fn ros2_end_to_end_real_time() {
    robofly_tests::netns::isolated_test("ros2_end_to_end_real_time", || {
        let r = run(ClockMode::RealTime, 1.0);
        check(&r);
    });
}

#[test]
fn ros2_end_to_end_lock_step() {
    robofly_tests::netns::isolated_test("ros2_end_to_end_lock_step", || {
        let r = run(ClockMode::LockStep, 2.0);
        check(&r);
    });
}
