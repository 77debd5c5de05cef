//! Names and QoS of every topic and service of the rig interface
//! (documented in `docs/ros2-interface.md`).

use crate::transport::Qos;

/// `geometry_msgs/msg/WrenchStamped`, one per F/T sample, sensor frame, N and N·m.
pub const WRENCH: &str = "/robofly/wrench";
/// `robofly_msgs/msg/WrenchBatch`, consecutive F/T samples (high-rate form).
pub const WRENCH_BATCH: &str = "/robofly/wrench_batch";
/// `sensor_msgs/msg/JointState`, measured joint angles (rad) and rates (rad/s).
pub const JOINT_STATES: &str = "/robofly/joint_states";
/// `trajectory_msgs/msg/JointTrajectory`, commanded joint setpoints (chunks).
pub const JOINT_SETPOINTS: &str = "/robofly/joint_setpoints";
/// `robofly_msgs/msg/ActuatorTrajectory`, actuator-level setpoints (chunks).
pub const ACTUATOR_SETPOINTS: &str = "/robofly/actuator_setpoints";
/// `diagnostic_msgs/msg/DiagnosticArray`, rig health.
pub const DIAGNOSTICS: &str = "/robofly/diagnostics";
/// `rosgraph_msgs/msg/Clock`, rig time.
pub const CLOCK: &str = "/clock";
/// `std_srvs/srv/Trigger`: zero the F/T sensor.
pub const TARE: &str = "/robofly/rig/tare";
/// `std_srvs/srv/Trigger`: bring the wings smoothly to the park pose.
pub const PARK: &str = "/robofly/rig/park";
/// `std_srvs/srv/Trigger`: emergency stop (fast stop, then refuse setpoints).
pub const EMERGENCY_STOP: &str = "/robofly/rig/emergency_stop";
/// `robofly_msgs/srv/BeginSegment`: the controller announces the next segment of its stream
/// and binds the rig to its setpoint writer.
pub const BEGIN_SEGMENT: &str = "/robofly/rig/begin_segment";
/// Service type of [`BEGIN_SEGMENT`].
pub const BEGIN_SEGMENT_TYPE: &str = "robofly_msgs/srv/BeginSegment";
/// Service type of the three rig services.
pub const TRIGGER: &str = "std_srvs/srv/Trigger";
/// F/T sensor frame.
pub const SENSOR_FRAME: &str = "ft_sensor";

/// Wrench: ROS 2 sensor-data QoS (BestEffort, Volatile, KeepLast(5)).
pub const fn wrench_qos() -> Qos {
    Qos::sensor_data()
}
/// Reader side of the wrench topic in the controller/recorder: BestEffort, deeper queue.
pub const fn wrench_qos_reader() -> Qos {
    Qos {
        depth: 1000,
        ..Qos::sensor_data()
    }
}
/// Wrench batches: Reliable, KeepLast(100).
pub const fn batch_qos() -> Qos {
    Qos::reliable(100)
}
/// Joint states: Reliable, KeepLast(1000) (BestEffort readers match too).
pub const fn joint_state_qos() -> Qos {
    Qos::reliable(1000)
}
/// Setpoint chunks: Reliable, KeepLast(100).
pub const fn setpoint_qos() -> Qos {
    Qos::reliable(100)
}
/// Diagnostics: Reliable, KeepLast(10).
pub const fn diagnostics_qos() -> Qos {
    Qos::reliable(10)
}
/// Clock: Reliable, KeepLast(100) (a BestEffort `/clock` reader, as in rclcpp, matches).
pub const fn clock_qos() -> Qos {
    Qos::reliable(100)
}
