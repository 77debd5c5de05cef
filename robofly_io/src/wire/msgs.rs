//! The message structs. Field order and types follow the ROS 2 `.msg` definitions exactly;
//! that order *is* the CDR layout.

use super::RosMessage;
use serde::{Deserialize, Serialize};

macro_rules! ros_message {
    ($t:ty, $pkg:literal, $name:literal) => {
        impl RosMessage for $t {
            const PACKAGE: &'static str = $pkg;
            const NAME: &'static str = $name;
        }
        impl ros2_client::Message for $t {}
    };
}

/// `builtin_interfaces/msg/Time`: a time point (ROS time, simulated or wall clock).
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Default, Serialize, Deserialize,
)]
pub struct Time {
    /// Whole seconds (s).
    pub sec: i32,
    /// Nanoseconds past `sec` (ns), `< 1e9`.
    pub nanosec: u32,
}

impl Time {
    /// From nanoseconds since the clock's epoch (ns). Negative times floor toward −∞.
    pub fn from_nanos(ns: i64) -> Self {
        let sec = ns.div_euclid(1_000_000_000);
        let nanosec = ns.rem_euclid(1_000_000_000) as u32;
        Time {
            sec: sec as i32,
            nanosec,
        }
    }
    /// Nanoseconds since the clock's epoch (ns).
    pub fn as_nanos(&self) -> i64 {
        self.sec as i64 * 1_000_000_000 + self.nanosec as i64
    }
    /// Seconds since the clock's epoch (s).
    pub fn as_secs_f64(&self) -> f64 {
        self.as_nanos() as f64 * 1e-9
    }
}

/// `builtin_interfaces/msg/Duration`.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Default, Serialize, Deserialize,
)]
pub struct Duration {
    /// Whole seconds (s).
    pub sec: i32,
    /// Nanoseconds past `sec` (ns), `< 1e9`.
    pub nanosec: u32,
}

impl Duration {
    /// From nanoseconds (ns).
    pub fn from_nanos(ns: i64) -> Self {
        let t = Time::from_nanos(ns);
        Duration {
            sec: t.sec,
            nanosec: t.nanosec,
        }
    }
    /// As nanoseconds (ns).
    pub fn as_nanos(&self) -> i64 {
        self.sec as i64 * 1_000_000_000 + self.nanosec as i64
    }
}

/// `std_msgs/msg/Header`.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Header {
    /// Acquisition time (sensor data) or execution time (setpoints).
    pub stamp: Time,
    /// Coordinate frame of the data.
    pub frame_id: String,
}

/// `geometry_msgs/msg/Vector3`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Vector3 {
    /// x component (unit given by the containing field).
    pub x: f64,
    /// y component.
    pub y: f64,
    /// z component.
    pub z: f64,
}

/// `geometry_msgs/msg/Wrench`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Wrench {
    /// Force (N).
    pub force: Vector3,
    /// Torque (N·m).
    pub torque: Vector3,
}

/// `geometry_msgs/msg/WrenchStamped`: one force/torque sample in the sensor frame.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct WrenchStamped {
    /// Sample time and sensor frame.
    pub header: Header,
    /// Force (N) and torque (N·m).
    pub wrench: Wrench,
}
ros_message!(WrenchStamped, "geometry_msgs", "WrenchStamped");

/// `geometry_msgs/msg/Quaternion`: a rotation as a unit quaternion.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Quaternion {
    /// x (vector part).
    pub x: f64,
    /// y (vector part).
    pub y: f64,
    /// z (vector part).
    pub z: f64,
    /// w (scalar part).
    pub w: f64,
}

impl Default for Quaternion {
    /// The identity rotation (`w = 1`, as the `.msg` default).
    fn default() -> Self {
        Quaternion {
            x: 0.0,
            y: 0.0,
            z: 0.0,
            w: 1.0,
        }
    }
}

/// `geometry_msgs/msg/Transform`: the pose of a child frame in its parent frame.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Transform {
    /// Child origin in parent coordinates (m).
    pub translation: Vector3,
    /// Child axes relative to the parent axes.
    pub rotation: Quaternion,
}

/// `geometry_msgs/msg/TransformStamped`: `header.frame_id` is the parent frame.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct TransformStamped {
    /// Time and parent frame.
    pub header: Header,
    /// Child frame.
    pub child_frame_id: String,
    /// Child pose in the parent frame.
    pub transform: Transform,
}

/// `tf2_msgs/msg/TFMessage`: transforms (`/tf`, `/tf_static`).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct TFMessage {
    /// The transforms.
    pub transforms: Vec<TransformStamped>,
}
ros_message!(TFMessage, "tf2_msgs", "TFMessage");

/// `sensor_msgs/msg/JointState`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct JointState {
    /// Sample time.
    pub header: Header,
    /// Joint names (`left_stroke`, `left_deviation`, `left_rotation`, `right_...`).
    pub name: Vec<String>,
    /// Joint angles (rad).
    pub position: Vec<f64>,
    /// Joint rates (rad/s).
    pub velocity: Vec<f64>,
    /// Joint torques (N·m); empty when not measured.
    pub effort: Vec<f64>,
}
ros_message!(JointState, "sensor_msgs", "JointState");

/// `trajectory_msgs/msg/JointTrajectoryPoint`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct JointTrajectoryPoint {
    /// Joint angles (rad).
    pub positions: Vec<f64>,
    /// Joint rates (rad/s).
    pub velocities: Vec<f64>,
    /// Joint accelerations (rad/s²).
    pub accelerations: Vec<f64>,
    /// Joint efforts (N·m); unused (empty).
    pub effort: Vec<f64>,
    /// Execution time relative to `header.stamp` of the trajectory.
    pub time_from_start: Duration,
}

/// `trajectory_msgs/msg/JointTrajectory`: a chunk of time-stamped joint setpoints.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct JointTrajectory {
    /// `stamp` = rig time of `time_from_start = 0`.
    pub header: Header,
    /// Joint names, in the order of the point vectors.
    pub joint_names: Vec<String>,
    /// Setpoints.
    pub points: Vec<JointTrajectoryPoint>,
}
ros_message!(JointTrajectory, "trajectory_msgs", "JointTrajectory");

/// `diagnostic_msgs/msg/KeyValue`.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct KeyValue {
    /// Key.
    pub key: String,
    /// Value (text).
    pub value: String,
}

/// `diagnostic_msgs/msg/DiagnosticStatus`.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct DiagnosticStatus {
    /// 0 OK, 1 WARN, 2 ERROR, 3 STALE.
    pub level: u8,
    /// Component name.
    pub name: String,
    /// Human-readable summary.
    pub message: String,
    /// Hardware identifier.
    pub hardware_id: String,
    /// Values.
    pub values: Vec<KeyValue>,
}

impl DiagnosticStatus {
    /// Level OK.
    pub const OK: u8 = 0;
    /// Level WARN.
    pub const WARN: u8 = 1;
    /// Level ERROR.
    pub const ERROR: u8 = 2;
    /// Level STALE.
    pub const STALE: u8 = 3;
}

/// `diagnostic_msgs/msg/DiagnosticArray`: rig health.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct DiagnosticArray {
    /// Report time.
    pub header: Header,
    /// One status per component.
    pub status: Vec<DiagnosticStatus>,
}
ros_message!(DiagnosticArray, "diagnostic_msgs", "DiagnosticArray");

/// `rosgraph_msgs/msg/Clock`: simulated time.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Clock {
    /// Current simulated time.
    pub clock: Time,
}
ros_message!(Clock, "rosgraph_msgs", "Clock");

/// `std_msgs/msg/String`.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct StringMsg {
    /// The text.
    pub data: String,
}
ros_message!(StringMsg, "std_msgs", "String");

/// `std_srvs/srv/Trigger` request (empty; rosidl adds a placeholder byte).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct TriggerRequest {
    /// Placeholder that rosidl generates for empty structures; always 0.
    pub structure_needs_at_least_one_member: u8,
}
ros_message!(TriggerRequest, "std_srvs", "Trigger_Request");

/// `std_srvs/srv/Trigger` response.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct TriggerResponse {
    /// Whether the action was carried out.
    pub success: bool,
    /// What happened, or why not.
    pub message: String,
}
ros_message!(TriggerResponse, "std_srvs", "Trigger_Response");

/// `robofly_msgs/srv/BeginSegment` request (`msg/robofly_msgs/srv/BeginSegment.srv`): the
/// controller announces the next segment of its setpoint stream.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct BeginSegmentRequest {
    /// Session token of the run.
    pub session: String,
    /// Writer id (32 hex digits) of the controller's setpoint publisher.
    pub controller_writer: String,
    /// Segment index within the session.
    pub index: u32,
    /// Seed of the segment's random streams (simulated rig).
    pub seed: u64,
    /// Rig time of the segment's first sample.
    pub start: Time,
    /// Start the segment from a fresh simulator state (lock-step).
    pub reset: bool,
}
ros_message!(BeginSegmentRequest, "robofly_msgs", "BeginSegment_Request");

/// `robofly_msgs/srv/BeginSegment` response.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct BeginSegmentResponse {
    /// Whether the rig accepted the segment.
    pub success: bool,
    /// What happened, or why not.
    pub message: String,
    /// Writer ids of the rig's publishers: wrench_batch, joint_state_batch, diagnostics, wrench.
    pub rig_writers: Vec<String>,
    /// The rig's time when it answered.
    pub now: Time,
    /// Whether the rig runs in lock-step (and honours `start`).
    pub lockstep: bool,
}
ros_message!(
    BeginSegmentResponse,
    "robofly_msgs",
    "BeginSegment_Response"
);

/// `robofly_msgs/msg/WrenchBatch`: consecutive F/T samples in one message, for high rates.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct WrenchBatch {
    /// `stamp` = time of the first sample; `frame_id` = sensor frame.
    pub header: Header,
    /// Sample period (ns).
    pub sample_period_ns: u32,
    /// Index of the first sample since the rig started (counts every sample, so a gap
    /// between batches is visible).
    pub first_index: u64,
    /// Forces (N), one per sample.
    pub force: Vec<Vector3>,
    /// Torques (N·m), one per sample.
    pub torque: Vec<Vector3>,
    /// Quality flags, one per sample ([`sample_flags`] bits); empty = all good.
    pub flags: Vec<u8>,
    /// Gauge form: six ADC codes per sample (then `force` and `torque` are empty); empty in
    /// the force/torque form.
    pub gauge_code: Vec<i32>,
    /// Gauge form: volts of one code.
    pub gauge_lsb_v: f64,
    /// Gauge form: the tare in force (six gauge volts).
    pub gauge_tare_v: Vec<f64>,
    /// Gauge form: the calibration matrix `C`, 36 values row-major (N/V, N·m/V).
    pub calibration: Vec<f64>,
}
ros_message!(WrenchBatch, "robofly_msgs", "WrenchBatch");

/// The wrench `C · (code · lsb − tare)` (N, N·m) of one sample's six gauge codes, computed
/// exactly as the simulated transducer computes its output (`sim_rig::sensor`), so that the
/// same codes give the same bits.
pub fn gauge_wrench(
    c: &nalgebra::Matrix6<f64>,
    lsb_v: f64,
    tare_v: &[f64],
    code: &[i32],
) -> [f64; 6] {
    let tared: [f64; 6] = std::array::from_fn(|i| f64::from(code[i]) * lsb_v - tare_v[i]);
    let w = c * nalgebra::Vector6::from_column_slice(&tared);
    std::array::from_fn(|i| w[i])
}

impl WrenchBatch {
    /// Whether the batch is in the gauge form.
    pub fn is_gauge_form(&self) -> bool {
        !self.gauge_code.is_empty()
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        if self.is_gauge_form() {
            self.gauge_code.len() / 6
        } else {
            self.force.len().min(self.torque.len())
        }
    }

    /// Whether it holds no sample.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Why the arrays do not make a batch, if they do not: one form only, its arrays of
    /// matching sizes, the flags empty or one per sample.
    pub fn inconsistency(&self) -> Option<String> {
        let n = self.len();
        if self.is_gauge_form() {
            if !self.force.is_empty() || !self.torque.is_empty() {
                return Some("both forms: gauge codes and force/torque".into());
            }
            if self.gauge_code.len() % 6 != 0
                || self.gauge_tare_v.len() != 6
                || self.calibration.len() != 36
                || !self.gauge_lsb_v.is_finite()
            {
                return Some(format!(
                    "gauge form with {} codes, {} tare values, {} calibration values, lsb {}",
                    self.gauge_code.len(),
                    self.gauge_tare_v.len(),
                    self.calibration.len(),
                    self.gauge_lsb_v
                ));
            }
        } else if self.force.len() != self.torque.len() {
            return Some(format!(
                "{} forces but {} torques",
                self.force.len(),
                self.torque.len()
            ));
        }
        if !self.flags.is_empty() && self.flags.len() != n {
            return Some(format!("{} flags for {n} samples", self.flags.len()));
        }
        None
    }

    /// The samples as `(stamp ns, [Fx, Fy, Fz, Tx, Ty, Tz], flags)`, in either form (of a
    /// consistent batch; see [`WrenchBatch::inconsistency`]).
    pub fn samples(&self) -> impl Iterator<Item = (i64, [f64; 6], u8)> + '_ {
        let t0 = self.header.stamp.as_nanos();
        let dt = i64::from(self.sample_period_ns);
        let c =
            (self.is_gauge_form() && self.calibration.len() == 36 && self.gauge_tare_v.len() == 6)
                .then(|| nalgebra::Matrix6::from_row_slice(&self.calibration));
        let codes = if c.is_some() {
            self.gauge_code.chunks_exact(6)
        } else {
            [].chunks_exact(6)
        };
        let ft = self
            .force
            .iter()
            .zip(&self.torque)
            .map(|(f, q)| [f.x, f.y, f.z, q.x, q.y, q.z]);
        let from_codes = codes.map(move |code| {
            gauge_wrench(
                c.as_ref().expect("gauge form"),
                self.gauge_lsb_v,
                &self.gauge_tare_v,
                code,
            )
        });
        ft.chain(from_codes).enumerate().map(move |(k, w)| {
            (
                t0 + k as i64 * dt,
                w,
                self.flags.get(k).copied().unwrap_or(0),
            )
        })
    }
}

/// The layout of `WrenchBatch` before the gauge form: what older recordings hold.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub(crate) struct WrenchBatchV1 {
    pub(crate) header: Header,
    pub(crate) sample_period_ns: u32,
    pub(crate) first_index: u64,
    pub(crate) force: Vec<Vector3>,
    pub(crate) torque: Vec<Vector3>,
    pub(crate) flags: Vec<u8>,
}

/// Decode a serialized `WrenchBatch` (encapsulation header + CDR), also of the layout older
/// recordings hold (without the gauge-form fields).
pub fn decode_wrench_batch(bytes: &[u8]) -> Result<WrenchBatch, super::WireError> {
    match super::decode::<WrenchBatch>(bytes) {
        Ok(b) => Ok(b),
        Err(e) => match super::decode_de::<WrenchBatchV1>(bytes) {
            Ok(v1) => Ok(WrenchBatch {
                header: v1.header,
                sample_period_ns: v1.sample_period_ns,
                first_index: v1.first_index,
                force: v1.force,
                torque: v1.torque,
                flags: v1.flags,
                ..WrenchBatch::default()
            }),
            Err(_) => Err(e),
        },
    }
}

/// `robofly_msgs/msg/JointStateBatch`: consecutive measured joint states, one per rig step,
/// in one message (the recorded, reliable form of `sensor_msgs/JointState`). State `k` has
/// `position[k·n .. (k+1)·n]` and `velocity[k·n .. (k+1)·n]` with `n = name.len()`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct JointStateBatch {
    /// `stamp` = time of the first state.
    pub header: Header,
    /// Step period (ns).
    pub sample_period_ns: u32,
    /// Index of the first state since the rig started (a gap between batches is visible).
    pub first_index: u64,
    /// Joint names, in the order of each state's values.
    pub name: Vec<String>,
    /// Joint angles (rad), `name.len()` per state.
    pub position: Vec<f32>,
    /// Joint rates (rad/s), `name.len()` per state.
    pub velocity: Vec<f32>,
}
ros_message!(JointStateBatch, "robofly_msgs", "JointStateBatch");

/// The layout of `JointStateBatch` before its values became `float32`: what older recordings
/// hold (their schema says `float64[] position`; [`is_float64_joint_state_schema`]).
#[derive(Debug, Clone, Default, Deserialize)]
pub struct JointStateBatchF64 {
    /// As [`JointStateBatch::header`].
    pub header: Header,
    /// As [`JointStateBatch::sample_period_ns`].
    pub sample_period_ns: u32,
    /// As [`JointStateBatch::first_index`].
    pub first_index: u64,
    /// As [`JointStateBatch::name`].
    pub name: Vec<String>,
    /// Joint angles (rad), `name.len()` per state.
    pub position: Vec<f64>,
    /// Joint rates (rad/s), `name.len()` per state.
    pub velocity: Vec<f64>,
}

impl JointStateBatchF64 {
    /// Decode one (encapsulation header + CDR).
    pub fn decode(bytes: &[u8]) -> Result<Self, super::WireError> {
        super::decode_de(bytes)
    }
}

/// Whether a recording's `ros2msg` schema text of `robofly_msgs/msg/JointStateBatch` is the
/// older `float64` layout ([`JointStateBatchF64`]).
pub fn is_float64_joint_state_schema(schema: &str) -> bool {
    schema
        .lines()
        .any(|l| l.trim_start().starts_with("float64[] position"))
}

impl JointStateBatch {
    /// Number of states.
    pub fn len(&self) -> usize {
        self.position
            .len()
            .checked_div(self.name.len())
            .unwrap_or(0)
    }

    /// Whether it holds no state.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Whether the arrays agree with the names (`position` and `velocity` hold `name.len()`
    /// values per state).
    pub fn is_consistent(&self) -> bool {
        let n = self.name.len();
        n > 0 && self.position.len() % n == 0 && self.velocity.len() == self.position.len()
    }

    /// The states as `(stamp ns, positions, velocities)`, in the batch's joint order.
    pub fn states(&self) -> impl Iterator<Item = (i64, &[f32], &[f32])> {
        let n = self.name.len().max(1);
        let t0 = self.header.stamp.as_nanos();
        let dt = i64::from(self.sample_period_ns);
        self.position
            .chunks_exact(n)
            .zip(self.velocity.chunks_exact(n))
            .enumerate()
            .map(move |(k, (p, v))| (t0 + k as i64 * dt, p, v))
    }
}

/// Bits of [`WrenchBatch::flags`].
pub mod sample_flags {
    /// A transducer channel saturated (ADC) or was over its rated range.
    pub const SENSOR_SATURATED: u8 = 1;
    /// An actuator was at a limit (servo pulse or slew limit, stepper over its rate, command
    /// beyond a mechanical limit): the wing did not follow the setpoint exactly.
    pub const ACTUATOR_LIMITED: u8 = 2;
    /// No new transducer sample: the previous one is repeated (a dropped sample).
    pub const HELD: u8 = 4;
}

/// `robofly_msgs/msg/ActuatorPoint`: one actuator-level setpoint.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct ActuatorPoint {
    /// Execution time relative to the trajectory's `header.stamp`.
    pub time_from_start: Duration,
    /// Stepper positions (steps from the home index), one per stepper.
    pub stepper_index: Vec<i32>,
    /// Servo pulse widths (µs), one per servo.
    pub servo_pulse_us: Vec<f64>,
}

/// `robofly_msgs/msg/ActuatorTrajectory`: a chunk of actuator setpoints.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct ActuatorTrajectory {
    /// `stamp` = rig time of `time_from_start = 0`.
    pub header: Header,
    /// Names of the stepper axes, in `stepper_index` order.
    pub stepper_names: Vec<String>,
    /// Names of the servo axes, in `servo_pulse_us` order.
    pub servo_names: Vec<String>,
    /// Setpoints.
    pub points: Vec<ActuatorPoint>,
}
ros_message!(ActuatorTrajectory, "robofly_msgs", "ActuatorTrajectory");

/// The six joint names, in the order used on every topic.
pub const JOINT_NAMES: [&str; 6] = [
    "left_stroke",
    "left_deviation",
    "left_rotation",
    "right_stroke",
    "right_deviation",
    "right_rotation",
];
