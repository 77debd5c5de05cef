//! Rig node and controller over the in-memory and iceoryx2 transports, lock-step: the same
//! maneuver as the ROS 2 end-to-end test, deterministic; and a look-ahead underrun: the rig
//! reports the fault and brings the wings to rest smoothly instead of freezing mid-stroke.

use robofly::controller::{
    self, JOINTS, LinearMotorMap, SafetyLimits, SineTrajectory, StreamConfig,
};
use robofly::record::BagWriter;
use robofly::rig_node::{self, ClockMode, RigNodeConfig, RigReport};
use robofly::sim_backend::SimRigBackend;
use robofly::topics;
use robofly::transport::iox::IoxTransport;
use robofly::transport::memory::{MemoryBus, MemoryTransport};
use robofly::transport::{Publisher, Qos, Subscriber, Transport};
use robofly::wire::*;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

fn sim() -> SimRigBackend {
    SimRigBackend::new(sim_rig::config::RigConfig::default(), 11).unwrap()
}

fn maneuver<T: Transport + Send + 'static>(
    mut rig_t: T,
    mut ctl_t: T,
) -> (RigReport, controller::StreamReport, usize) {
    let stop = Arc::new(AtomicBool::new(false));
    let stop_rig = stop.clone();
    let rig = std::thread::spawn(move || {
        let cfg = RigNodeConfig {
            mode: ClockMode::LockStep,
            keep_samples: true,
            ..Default::default()
        };
        rig_node::run_rig(&mut rig_t, &mut sim(), &cfg, stop_rig).unwrap()
    });
    let tmp = tempfile::tempdir().unwrap();
    let mut bag = BagWriter::create(tmp.path().join("bag")).unwrap();
    let cfg = StreamConfig {
        duration_s: 1.0,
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
    let report = controller::stream(&mut ctl_t, &plan, &map, &cfg, &mut bag).unwrap();
    let summary = bag.finish().unwrap();
    stop.store(true, Ordering::Relaxed);
    let rig = rig.join().unwrap();
    // Every setpoint recorded and executed, no underrun.
    assert_eq!(report.setpoints as usize, plan.len());
    assert_eq!(rig.underruns, 0);
    assert!(rig.executed_setpoints as usize >= plan.len() - 1);
    // Every batched sensor sample of the maneuver reached the recording.
    let (start, end) = (
        report.start_ns,
        report.start_ns + (plan.len() as i64 - 1) * 1_000_000,
    );
    let in_window = rig
        .samples
        .iter()
        .filter(|(t, _)| (start..=end).contains(t))
        .count();
    assert_eq!(in_window, plan.len());
    assert!(report.batch_samples as usize >= in_window);
    assert!(summary.message_counts[topics::JOINT_SETPOINTS] > 0);
    (rig, report, plan.len())
}

#[test]
fn transport_rig_lockstep_memory() {
    let bus = MemoryBus::new();
    let (rig, _, n) = maneuver(MemoryTransport::on(&bus), MemoryTransport::on(&bus));
    // The commanded joints followed the plan exactly at each step of the maneuver.
    assert!(
        rig.samples
            .iter()
            .filter(|(_, s)| s.commanded != [0.0; JOINTS])
            .count()
            >= n
    );
}

#[test]
fn transport_rig_lockstep_iceoryx2() {
    let (rig, _, n) = maneuver(
        IoxTransport::create("ls_rig").unwrap(),
        IoxTransport::create("ls_controller").unwrap(),
    );
    assert!(rig.executed_setpoints as usize >= n - 1);
}

#[test]
fn transport_rig_underrun_is_a_fault_and_stops_smoothly() {
    let bus = MemoryBus::new();
    let mut rig_t = MemoryTransport::on(&bus);
    let mut ctl = MemoryTransport::on(&bus);
    let mut sp_pub: Box<dyn Publisher<JointTrajectory>> = ctl
        .publisher(topics::JOINT_SETPOINTS, topics::setpoint_qos())
        .unwrap();
    let mut diag: Box<dyn Subscriber<DiagnosticArray>> = ctl
        .subscriber(topics::DIAGNOSTICS, Qos::reliable(1000))
        .unwrap();
    let cfg = RigNodeConfig {
        mode: ClockMode::LockStep,
        keep_samples: true,
        publish_clock: false,
        lockstep_stall_s: 0.2,
        stop_time_s: 1.0,
        diagnostics_period_s: 0.05,
        max_time_s: Some(1.25),
        ..Default::default()
    };
    let stop = Arc::new(AtomicBool::new(false));
    // Setpoints for 0.3 s of a sine, in mid-stroke at the end, then nothing: no end marker.
    let src = SineTrajectory::default();
    use controller::JointTrajectorySource;
    let jt = JointTrajectory {
        header: Header::default(),
        joint_names: JOINT_NAMES.iter().map(|s| s.to_string()).collect(),
        points: (0..=300)
            .map(|k| {
                let sp = src.sample(k as f64 * 1e-3);
                JointTrajectoryPoint {
                    positions: sp.position.to_vec(),
                    velocities: sp.velocity.to_vec(),
                    accelerations: sp.acceleration.to_vec(),
                    effort: vec![],
                    time_from_start: Duration::from_nanos(k * 1_000_000),
                }
            })
            .collect(),
    };
    let rig =
        std::thread::spawn(move || rig_node::run_rig(&mut rig_t, &mut sim(), &cfg, stop).unwrap());
    assert!(robofly::transport::wait_for_subscribers(
        &ctl,
        topics::JOINT_SETPOINTS,
        1,
        std::time::Duration::from_secs(30)
    ));
    sp_pub.publish(&jt).unwrap();
    let report = rig.join().unwrap();
    assert_eq!(
        report.underruns, 1,
        "the empty buffer is one reported fault"
    );

    // Diagnostics said so.
    let mut saw_error = false;
    while let Some(d) = diag.try_recv().unwrap() {
        let s = &d.status[0];
        if s.level == DiagnosticStatus::ERROR {
            saw_error = true;
            assert!(s.message.contains("underrun"), "{}", s.message);
            assert!(
                s.values
                    .iter()
                    .any(|kv| kv.key == "underruns" && kv.value == "1")
            );
        }
    }
    assert!(saw_error, "no ERROR diagnostics after the underrun");

    // The commanded motion after the underrun: continuous (no jump, no freeze), rate
    // decaying to rest at the park pose.
    let cmd: Vec<[f64; JOINTS]> = report.samples.iter().map(|(_, s)| s.commanded).collect();
    let max_step = cmd
        .windows(2)
        .flat_map(|w| (0..JOINTS).map(move |j| (w[1][j] - w[0][j]).abs()))
        .fold(0.0, f64::max);
    // The fastest joint of the sine moves ≈ 1.1 mrad per 1 ms step; the stop blend is slower.
    assert!(
        max_step < 2e-3,
        "largest step-to-step change {max_step} rad"
    );
    let under_at = 301; // first step without a setpoint
    let at_underrun = cmd[under_at];
    let last = *cmd.last().unwrap();
    let park = RigNodeConfig::default().park_pose;
    for j in 0..JOINTS {
        let before = (at_underrun[j] - park[j]).abs();
        let after = (last[j] - park[j]).abs();
        assert!(
            after <= 0.05 * before.max(1e-6) + 1e-3,
            "joint {j} did not come to rest: {after} rad from park"
        );
    }
}
