//! A recording written by `robofly_io::record` is readable by independent readers: the Python
//! `rosbags` package (through metadata.yaml) and `mcap` + `mcap-ros2-support`.
// One scenario end to end, read top to bottom.
#![allow(clippy::too_many_lines)]

use robofly_io::record::{BagWriter, RecordError};
use robofly_io::topics;
use robofly_io::wire::*;
use std::process::Command;

fn header(ns: i64) -> Header {
    Header {
        stamp: Time::from_nanos(ns),
        frame_id: topics::SENSOR_FRAME.into(),
    }
}

#[test]
fn ros2_recording_is_read_by_rosbags_and_mcap() {
    let Some(py) = robofly_tests::ros2::python(&["rosbags", "mcap", "mcap_ros2"]) else {
        return;
    };
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("run_0001");
    let mut bag = BagWriter::create(&dir).unwrap();
    robofly_core::controller::stream::add_recorded_topics(
        &mut bag,
        &robofly_io::topics::Topics::default(),
    )
    .unwrap();
    // The controller records the per-sample wrench (decoded from the batches) but not /clock;
    // a recorder that wants it adds it itself.
    assert!(matches!(
        bag.write(robofly_io::names::CLOCK, 0, &Clock::default()),
        Err(RecordError::UnknownTopic(_))
    ));
    bag.add_topic::<WrenchStamped>(topics::WRENCH, &topics::wrench_qos().rosbag2_yaml())
        .unwrap();
    bag.add_topic::<Clock>(
        robofly_io::names::CLOCK,
        &topics::clock_qos().rosbag2_yaml(),
    )
    .unwrap();
    let t0 = 1_700_000_000_000_000_000i64;
    let mut expected = Vec::new();
    for i in 0..200i64 {
        let w = Wrench {
            force: Vector3 {
                x: i as f64 * 0.5,
                y: -(i as f64),
                z: 1.0 / (1.0 + i as f64),
            },
            torque: Vector3 {
                x: 1e-3 * i as f64,
                y: 0.0,
                z: -2.5,
            },
        };
        let ns = t0 + i * 1_000_000;
        bag.write(
            topics::WRENCH,
            ns as u64,
            &WrenchStamped {
                header: header(ns),
                wrench: w,
            },
        )
        .unwrap();
        expected.push((ns, w));
    }
    for b in 0..20i64 {
        let ns = t0 + b * 10_000_000;
        bag.write(
            topics::WRENCH_BATCH,
            ns as u64,
            &WrenchBatch {
                header: header(ns),
                sample_period_ns: 1_000_000,
                first_index: (b * 10) as u64,
                force: expected[(b * 10) as usize..(b * 10 + 10) as usize]
                    .iter()
                    .map(|(_, w)| w.force)
                    .collect(),
                torque: expected[(b * 10) as usize..(b * 10 + 10) as usize]
                    .iter()
                    .map(|(_, w)| w.torque)
                    .collect(),
                flags: vec![],
                ..Default::default()
            },
        )
        .unwrap();
    }
    for c in 0..10i64 {
        let ns = t0 + c * 20_000_000;
        bag.write(
            topics::JOINT_SETPOINTS,
            ns as u64,
            &JointTrajectory {
                header: header(ns),
                joint_names: JOINT_NAMES.iter().map(|s| s.to_string()).collect(),
                points: (0..20)
                    .map(|k| JointTrajectoryPoint {
                        positions: vec![0.1 * k as f64; 6],
                        velocities: vec![0.0; 6],
                        accelerations: vec![0.0; 6],
                        effort: vec![],
                        time_from_start: Duration::from_nanos(k * 1_000_000),
                    })
                    .collect(),
            },
        )
        .unwrap();
        bag.write(
            topics::ACTUATOR_SETPOINTS,
            ns as u64,
            &ActuatorTrajectory {
                header: header(ns),
                stepper_names: vec!["left_stroke".into(), "right_stroke".into()],
                servo_names: vec!["left_deviation".into()],
                points: vec![ActuatorPoint {
                    time_from_start: Duration::from_nanos(0),
                    stepper_index: vec![c as i32, -(c as i32)],
                    servo_pulse_us: vec![1500.0],
                }],
            },
        )
        .unwrap();
    }
    bag.write(
        topics::JOINT_STATE_BATCH,
        t0 as u64,
        &JointStateBatch {
            header: header(t0),
            sample_period_ns: 1_000_000,
            first_index: 0,
            name: JOINT_NAMES.iter().map(|s| s.to_string()).collect(),
            position: (0..12u8).map(f32::from).collect(),
            velocity: vec![0.0; 12],
        },
    )
    .unwrap();
    bag.write(
        topics::DIAGNOSTICS,
        t0 as u64,
        &DiagnosticArray {
            header: header(t0),
            status: vec![DiagnosticStatus {
                level: 0,
                name: "robofly/rig".into(),
                message: "idle".into(),
                hardware_id: "robofly".into(),
                values: vec![],
            }],
        },
    )
    .unwrap();
    bag.write(
        robofly_io::names::CLOCK,
        t0 as u64,
        &Clock {
            clock: Time::from_nanos(t0),
        },
    )
    .unwrap();
    let config = "[rig]\nsensor_rate_hz = 1000\n";
    let sweep = "[[sweep]]\nfrequency_hz = [0.2, 0.26]\n";
    bag.write_run_info(config, Some(sweep)).unwrap();
    bag.finish().unwrap();

    let out = Command::new(&py)
        .arg(robofly_tests::ros2::script("read_bag.py"))
        .arg(&dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "read_bag.py failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();

    // rosbags: every topic, with the right type and count, values bit-exact.
    let rb = &v["rosbags"];
    assert_eq!(rb["counts"]["/robofly/wrench"], 200);
    assert_eq!(rb["counts"]["/robofly/wrench_batch"], 20);
    assert_eq!(rb["counts"]["/robofly/joint_setpoints"], 10);
    assert_eq!(rb["counts"]["/robofly/actuator_setpoints"], 10);
    assert_eq!(rb["counts"]["/robofly/joint_state_batch"], 1);
    assert_eq!(rb["counts"]["/diagnostics"], 1);
    assert_eq!(rb["counts"]["/clock"], 1);
    assert_eq!(
        rb["types"]["/robofly/wrench"],
        "geometry_msgs/msg/WrenchStamped"
    );
    assert_eq!(
        rb["types"]["/robofly/wrench_batch"],
        "robofly_msgs/msg/WrenchBatch"
    );
    assert_eq!(rb["setpoints"], 200);
    let wr = rb["wrench"].as_array().unwrap();
    for (row, (ns, w)) in wr.iter().zip(&expected) {
        let r: Vec<f64> = row
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        assert_eq!(row[0].as_i64().unwrap(), *ns);
        assert_eq!(
            &r[1..],
            &[
                w.force.x, w.force.y, w.force.z, w.torque.x, w.torque.y, w.torque.z
            ]
        );
    }
    let batch = rb["batch"].as_array().unwrap();
    assert_eq!(batch.len(), 200);
    for (k, row) in batch.iter().enumerate() {
        assert_eq!(row[0].as_u64().unwrap(), k as u64, "batch index gap");
        assert_eq!(row[1].as_i64().unwrap(), expected[k].0);
        assert_eq!(row[2].as_f64().unwrap(), expected[k].1.force.x);
    }

    // mcap + mcap-ros2-support: decodes all messages with the stored schemas; run info is
    // in the metadata record and the attachments.
    let m = &v["mcap"];
    assert_eq!(m["profile"], "ros2");
    assert_eq!(m["counts"]["/robofly/wrench"], 200);
    assert_eq!(m["counts"]["/robofly/actuator_setpoints"], 10);
    assert_eq!(
        m["schemas"]["/robofly/wrench"],
        serde_json::json!(["geometry_msgs/msg/WrenchStamped", "ros2msg", "cdr"])
    );
    assert_eq!(m["metadata"]["robofly.run"]["config"], config);
    assert_eq!(m["metadata"]["robofly.run"]["sweep"], sweep);
    let att = m["attachments"].as_array().unwrap();
    assert!(
        att.iter()
            .any(|a| a[0] == "config/run.toml" && a[2] == config)
    );
    assert!(
        att.iter()
            .any(|a| a[0] == "config/sweep.toml" && a[2] == sweep)
    );
}
