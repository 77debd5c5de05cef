//! The simulated rig node and the controller, as separate DDS participants, run a short
//! maneuver over ROS 2 (in a private network namespace). The recording holds every setpoint
//! and every sensor sample of the maneuver without gaps, and its wrench equals the rig's own
//! output; an independent reader (Python `rosbags`) agrees.

mod ros2_support;

use robofly::controller::{self, LinearMotorMap, SafetyLimits, SineTrajectory, StreamConfig};
use robofly::record::BagWriter;
use robofly::rig_node::{self, ClockMode, RigNodeConfig, RigReport};
use robofly::sim_backend::SimRigBackend;
use robofly::transport::ros2::{NetworkConfig, Ros2Transport};
use robofly::wire::*;
use std::collections::BTreeMap;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

const NET: NetworkConfig = NetworkConfig {
    domain_id: 0,
    localhost_only: true,
};

struct Run {
    rig: RigReport,
    stream: controller::StreamReport,
    plan_len: usize,
    dir: std::path::PathBuf,
    _tmp: tempfile::TempDir,
}

fn run(mode: ClockMode, duration_s: f64) -> Run {
    let stop = Arc::new(AtomicBool::new(false));
    let stop_rig = stop.clone();
    let rig_cfg = RigNodeConfig {
        mode,
        keep_samples: true,
        ..Default::default()
    };
    let rig = std::thread::spawn(move || {
        let mut t = Ros2Transport::create("rig", NET).unwrap();
        rig_node::run_rig(
            &mut t,
            &mut SimRigBackend::new(sim_rig::config::RigConfig::default(), 7).unwrap(),
            &rig_cfg,
            stop_rig,
        )
        .unwrap()
    });
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("maneuver");
    let mut bag = BagWriter::create(&dir).unwrap();
    bag.write_run_info("[maneuver]\nkind = \"sine\"\n", None)
        .unwrap();
    let cfg = StreamConfig {
        duration_s,
        ..Default::default()
    };
    let map = LinearMotorMap::default();
    let plan = controller::plan(
        &SineTrajectory::default(),
        SafetyLimits::default(),
        &map,
        &cfg,
    )
    .unwrap();
    let mut t = Ros2Transport::create("controller", NET).unwrap();
    let stream = controller::stream(&mut t, &plan, &map, &cfg, &mut bag).unwrap();
    bag.finish().unwrap();
    stop.store(true, Ordering::Relaxed);
    let rig = rig.join().unwrap();
    Run {
        rig,
        stream,
        plan_len: plan.len(),
        dir,
        _tmp: tmp,
    }
}

/// Decode every message of `topic` in the bag.
fn read<M: RosMessage>(dir: &std::path::Path, topic: &str) -> Vec<M> {
    let path = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.extension().is_some_and(|e| e == "mcap"))
        .unwrap();
    let bytes = std::fs::read(path).unwrap();
    mcap::MessageStream::new(&bytes)
        .unwrap()
        .map(|m| m.unwrap())
        .filter(|m| m.channel.topic == topic)
        .map(|m| decode::<M>(&m.data).unwrap())
        .collect()
}

fn check(r: &Run) {
    let dt = 1_000_000i64;
    let start = r.stream.start_ns;
    let end = start + (r.plan_len as i64 - 1) * dt;

    // Every setpoint, once, on the 1 kHz grid, in order.
    let chunks: Vec<JointTrajectory> = read(&r.dir, robofly::topics::JOINT_SETPOINTS);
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
    let acts: Vec<ActuatorTrajectory> = read(&r.dir, robofly::topics::ACTUATOR_SETPOINTS);
    assert_eq!(
        acts.iter().map(|a| a.points.len()).sum::<usize>(),
        r.plan_len
    );

    // The rig executed all of them, with no underrun.
    assert_eq!(r.rig.underruns, 0, "look-ahead underruns");
    assert_eq!(r.rig.refused_chunks, 0);
    assert!(r.rig.executed_setpoints >= r.plan_len as u64 - 1);

    // Every sensor sample of the maneuver is in the recording (batched topic, reliable),
    // without gaps, equal to the rig's own output.
    let rig_samples: BTreeMap<i64, rig_node::RigSample> = r.rig.samples.iter().copied().collect();
    let batches: Vec<WrenchBatch> = read(&r.dir, robofly::topics::WRENCH_BATCH);
    let mut recorded = BTreeMap::new();
    let mut last_index: Option<u64> = None;
    for b in &batches {
        if let Some(li) = last_index {
            assert_eq!(b.first_index, li + 1, "gap in wrench batches");
        }
        for k in 0..b.force.len() {
            let ns = b.header.stamp.as_nanos() + k as i64 * b.sample_period_ns as i64;
            recorded.insert(ns, (b.force[k], b.torque[k]));
        }
        last_index = Some(b.first_index + b.force.len() as u64 - 1);
    }
    let mut n = 0;
    for (ns, s) in rig_samples.range(start..=end) {
        let (f, q) = recorded
            .get(ns)
            .unwrap_or_else(|| panic!("rig sample at {ns} ns missing from the recording"));
        assert_eq!([f.x, f.y, f.z], s.force, "force at {ns}");
        assert_eq!([q.x, q.y, q.z], s.torque, "torque at {ns}");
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
    // The per-sample topic (sensor-data QoS, best effort): whatever arrived is exact.
    let singles: Vec<WrenchStamped> = read(&r.dir, robofly::topics::WRENCH);
    assert!(!singles.is_empty());
    for w in &singles {
        let s = rig_samples[&w.header.stamp.as_nanos()];
        assert_eq!(w.wrench.force.y, s.force[1]);
        assert_eq!(w.header.frame_id, "ft_sensor");
    }
    // Joint states and diagnostics were recorded too.
    assert!(!read::<JointState>(&r.dir, robofly::topics::JOINT_STATES).is_empty());
    assert!(!read::<DiagnosticArray>(&r.dir, robofly::topics::DIAGNOSTICS).is_empty());

    // An independent reader sees the same setpoints and samples.
    if let Some(py) = ros2_support::python(&["rosbags", "mcap", "mcap_ros2"]) {
        let out = std::process::Command::new(py)
            .arg(ros2_support::script("read_bag.py"))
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
        for row in batch {
            let ns = row[1].as_i64().unwrap();
            assert_eq!(row[2].as_f64().unwrap(), recorded[&ns].0.x);
        }
    }
}

#[test]
fn ros2_end_to_end_real_time() {
    robofly::netns::isolated_test("ros2_end_to_end_real_time", || {
        let r = run(ClockMode::RealTime, 1.0);
        check(&r);
    });
}

#[test]
fn ros2_end_to_end_lock_step() {
    robofly::netns::isolated_test("ros2_end_to_end_lock_step", || {
        let r = run(ClockMode::LockStep, 2.0);
        check(&r);
    });
}
