//! One conformance suite, run against every transport: in-memory, iceoryx2 and ROS 2.
//! The ROS 2 run happens in a private network namespace with only `lo`.

use robofly::transport::{
    Qos, Transport, TransportError, iox::IoxTransport, memory::MemoryBus, memory::MemoryTransport,
    ros2::NetworkConfig, ros2::Ros2Transport, wait_for_subscribers,
};
use robofly::wire::*;
use std::time::Duration;

const DISCOVERY: Duration = Duration::from_secs(15);

fn wrench(i: u32) -> WrenchStamped {
    WrenchStamped {
        header: Header {
            stamp: Time { sec: 7, nanosec: i },
            frame_id: "ft_sensor".into(),
        },
        wrench: Wrench {
            force: Vector3 {
                x: i as f64,
                y: -1.5,
                z: 1e-9,
            },
            torque: Vector3 {
                x: 0.25,
                y: f64::MAX,
                z: -0.0,
            },
        },
    }
}

fn joint_state() -> JointState {
    JointState {
        header: Header {
            stamp: Time {
                sec: 1,
                nanosec: 999_999_999,
            },
            frame_id: String::new(),
        },
        name: JOINT_NAMES.iter().map(|s| s.to_string()).collect(),
        position: vec![0.1, 0.2, 0.3, -0.1, -0.2, -0.3],
        velocity: vec![1.0; 6],
        effort: vec![],
    }
}

fn trajectory() -> JointTrajectory {
    JointTrajectory {
        header: Header {
            stamp: Time::from_nanos(123_456_789),
            frame_id: String::new(),
        },
        joint_names: JOINT_NAMES.iter().map(|s| s.to_string()).collect(),
        points: (0..50)
            .map(|k| JointTrajectoryPoint {
                positions: vec![k as f64 * 0.01; 6],
                velocities: vec![0.5; 6],
                accelerations: vec![-0.5; 6],
                effort: vec![],
                time_from_start: Duration::from_nanos(k * 1_000_000).into_ros(),
            })
            .collect(),
    }
}

trait IntoRos {
    fn into_ros(self) -> robofly::wire::Duration;
}
impl IntoRos for Duration {
    fn into_ros(self) -> robofly::wire::Duration {
        robofly::wire::Duration::from_nanos(self.as_nanos() as i64)
    }
}

fn roundtrip<T: Transport, M: RosMessage + PartialEq + std::fmt::Debug>(
    a: &mut T,
    b: &mut T,
    topic: &str,
    msg: M,
) {
    let mut sub = b.subscriber::<M>(topic, Qos::reliable(10)).unwrap();
    let mut publ = a.publisher::<M>(topic, Qos::reliable(10)).unwrap();
    assert!(
        wait_for_subscribers(a, topic, 1, DISCOVERY),
        "{}: no subscriber on {topic}",
        a.name()
    );
    // A matched DDS reader may still miss the very first sample while the writer's
    // discovery of it completes; republish until one arrives (bounded).
    let mut got = None;
    for _ in 0..50 {
        publ.publish(&msg).unwrap();
        if let Some(m) = sub.recv_timeout(Duration::from_millis(200)).unwrap() {
            got = Some(m);
            break;
        }
    }
    assert_eq!(got.as_ref(), Some(&msg), "{}: {topic}", a.name());
}

/// The suite. `pair` makes two participants that can see each other; `prefix` keeps topic
/// names of concurrent runs apart.
fn conformance<T: Transport>(mut pair: impl FnMut() -> (T, T), prefix: &str) {
    let (mut a, mut b) = pair();
    let t = |s: &str| format!("{prefix}/{s}");

    // 1. Every message type of the interface arrives with identical values.
    roundtrip(&mut a, &mut b, &t("wrench"), wrench(3));
    roundtrip(&mut a, &mut b, &t("joint_states"), joint_state());
    roundtrip(&mut a, &mut b, &t("setpoints"), trajectory());
    roundtrip(
        &mut a,
        &mut b,
        &t("clock"),
        Clock {
            clock: Time::from_nanos(42),
        },
    );
    roundtrip(
        &mut a,
        &mut b,
        &t("diagnostics"),
        DiagnosticArray {
            header: Header::default(),
            status: vec![DiagnosticStatus {
                level: DiagnosticStatus::WARN,
                name: "robofly/rig".into(),
                message: "lost steps".into(),
                hardware_id: "robofly".into(),
                values: vec![KeyValue {
                    key: "lost_steps_left".into(),
                    value: "3".into(),
                }],
            }],
        },
    );
    roundtrip(
        &mut a,
        &mut b,
        &t("batch"),
        WrenchBatch {
            header: Header::default(),
            sample_period_ns: 1_000_000,
            first_index: u64::MAX - 1,
            force: vec![
                Vector3 {
                    x: 1.0,
                    y: 2.0,
                    z: 3.0
                };
                3
            ],
            torque: vec![Vector3::default(); 3],
        },
    );
    roundtrip(
        &mut a,
        &mut b,
        &t("actuators"),
        ActuatorTrajectory {
            header: Header::default(),
            stepper_names: vec!["left_stroke".into(), "right_stroke".into()],
            servo_names: vec!["left_deviation".into()],
            points: vec![ActuatorPoint {
                time_from_start: robofly::wire::Duration::from_nanos(5),
                stepper_index: vec![-17, i32::MAX],
                servo_pulse_us: vec![1500.25],
            }],
        },
    );

    // 2. Reliable stream: every sample, in order, to each of two subscribers.
    let topic = t("stream");
    let mut s1 = b
        .subscriber::<WrenchStamped>(&topic, Qos::reliable(1000))
        .unwrap();
    let mut s2 = b
        .subscriber::<WrenchStamped>(&topic, Qos::reliable(1000))
        .unwrap();
    let mut p = a
        .publisher::<WrenchStamped>(&topic, Qos::reliable(1000))
        .unwrap();
    assert!(
        wait_for_subscribers(&a, &topic, 2, DISCOVERY),
        "{}: two subscribers",
        a.name()
    );
    // Prime: make sure both readers are matched at the writer before counting.
    let mut primed = [false, false];
    for _ in 0..100 {
        p.publish(&wrench(u32::MAX)).unwrap();
        std::thread::sleep(Duration::from_millis(20));
        while let Some(m) = s1.try_recv().unwrap() {
            primed[0] |= m.header.stamp.nanosec == u32::MAX;
        }
        while let Some(m) = s2.try_recv().unwrap() {
            primed[1] |= m.header.stamp.nanosec == u32::MAX;
        }
        if primed == [true, true] {
            break;
        }
    }
    assert_eq!(primed, [true, true], "{}: readers never matched", a.name());
    const N: u32 = 500;
    for i in 0..N {
        p.publish(&wrench(i)).unwrap();
        if i % 50 == 49 {
            // Stay within the history depth of each reader.
            std::thread::sleep(Duration::from_millis(5));
        }
    }
    for (k, s) in [&mut s1, &mut s2].into_iter().enumerate() {
        let mut got = Vec::new();
        while got.len() < N as usize {
            match s.recv_timeout(Duration::from_secs(5)).unwrap() {
                Some(m) if m.header.stamp.nanosec == u32::MAX => continue,
                Some(m) => got.push(m.header.stamp.nanosec),
                None => break,
            }
        }
        assert_eq!(
            got,
            (0..N).collect::<Vec<_>>(),
            "{}: subscriber {k}",
            a.name()
        );
    }

    // 3. Services: a Trigger call is answered, repeatedly, with the server's values.
    let srv_name = t("rig/tare");
    let mut server = b
        .service_server::<TriggerRequest, TriggerResponse>(&srv_name, "std_srvs/srv/Trigger")
        .unwrap();
    let mut client = a
        .service_client::<TriggerRequest, TriggerResponse>(&srv_name, "std_srvs/srv/Trigger")
        .unwrap();
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let stop2 = stop.clone();
    let serve = std::thread::spawn(move || {
        let mut n = 0u32;
        while !stop2.load(std::sync::atomic::Ordering::Relaxed) {
            while let Some((id, _)) = server.try_recv_request().unwrap() {
                n += 1;
                server
                    .respond(
                        id,
                        TriggerResponse {
                            success: true,
                            message: format!("call {n}"),
                        },
                    )
                    .unwrap();
            }
            std::thread::sleep(Duration::from_micros(200));
        }
        n
    });
    let mut first = None;
    for _ in 0..30 {
        match client.call(TriggerRequest::default(), Duration::from_millis(500)) {
            Ok(r) => {
                first = Some(r);
                break;
            }
            Err(TransportError::ServiceTimeout { .. }) => continue, // discovery not done yet
            Err(e) => panic!("{}: {e}", a.name()),
        }
    }
    let first = first.unwrap_or_else(|| panic!("{}: service never answered", a.name()));
    assert!(first.success);
    let k: u32 = first.message["call ".len()..].parse().unwrap();
    let second = client
        .call(TriggerRequest::default(), Duration::from_secs(5))
        .unwrap();
    assert_eq!(second.message, format!("call {}", k + 1), "{}", a.name());
    stop.store(true, std::sync::atomic::Ordering::Relaxed);
    assert!(serve.join().unwrap() >= 2);

    // 4. A service nobody serves times out with the service named.
    let mut lonely = a
        .service_client::<TriggerRequest, TriggerResponse>(&t("nobody"), "std_srvs/srv/Trigger")
        .unwrap();
    match lonely.call(TriggerRequest::default(), Duration::from_millis(300)) {
        Err(TransportError::ServiceTimeout { service, .. }) => assert!(service.ends_with("nobody")),
        other => panic!("{}: expected timeout, got {other:?}", a.name()),
    }

    // 5. Invalid names are refused before reaching the middleware.
    assert!(matches!(
        a.publisher::<Clock>("no_slash", Qos::reliable(1)),
        Err(TransportError::BadName { .. })
    ));
    assert!(matches!(
        a.subscriber::<Clock>("/a//b", Qos::reliable(1)),
        Err(TransportError::BadName { .. })
    ));
}

#[test]
fn transport_conformance_memory() {
    let bus = MemoryBus::new();
    conformance(
        || (MemoryTransport::on(&bus), MemoryTransport::on(&bus)),
        "/conf",
    );
}

#[test]
fn transport_conformance_iceoryx2() {
    let prefix = format!("/conf_{}", std::process::id());
    conformance(
        || {
            (
                IoxTransport::create("conf_a").unwrap(),
                IoxTransport::create("conf_b").unwrap(),
            )
        },
        &prefix,
    );
}

#[test]
fn transport_conformance_ros2() {
    robofly::netns::isolated_test("transport_conformance_ros2", || {
        let net = NetworkConfig {
            domain_id: 0,
            localhost_only: true,
        };
        conformance(
            || {
                (
                    Ros2Transport::create("conf_a", net).unwrap(),
                    Ros2Transport::create("conf_b", net).unwrap(),
                )
            },
            "/conf",
        );
    });
}
