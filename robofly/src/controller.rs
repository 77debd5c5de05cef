//! Controller side of the rig interface: wingbeat → robot time base → joint trajectory at
//! the control rate → actuator setpoints (motor map) → safety filter → streaming.
//!
//! The controller follows the rig's clock (`/clock`): it keeps the setpoints it has sent
//! `lookahead` ahead of the rig time, in chunks of `chunk` points
//! (`trajectory_msgs/msg/JointTrajectory` on `/robofly/joint_setpoints`, and the same points
//! at actuator level as `robofly_msgs/msg/ActuatorTrajectory` on
//! `/robofly/actuator_setpoints`). Every chunk it publishes goes into the recording, as does
//! every sensor message it receives.

// Joint loops index several per-joint arrays at once; indices read clearer than zips.
#![allow(clippy::needless_range_loop)]

use crate::record::{BagWriter, RecordError};
use crate::topics;
use crate::transport::{Publisher, Subscriber, Transport, TransportError};
use crate::wire::{self, *};
use kinematics::wingbeat::{Angle, Wing, Wingbeat};
use std::time::{Duration as StdDuration, Instant};

/// Joint order on every topic: see [`wire::JOINT_NAMES`].
pub const JOINTS: usize = 6;

/// One joint-space setpoint.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct JointSetpoint {
    /// Joint angles (rad), in [`wire::JOINT_NAMES`] order.
    pub position: [f64; JOINTS],
    /// Joint rates (rad/s).
    pub velocity: [f64; JOINTS],
    /// Joint accelerations (rad/s²).
    pub acceleration: [f64; JOINTS],
}

/// A source of joint setpoints as a function of robot time.
pub trait JointTrajectorySource: Send {
    /// Setpoint at robot time `t_s` (s) since the start of the maneuver.
    fn sample(&self, t_s: f64) -> JointSetpoint;
}

/// A wingbeat played on the robot time base: the wingbeat's angles with its frequency
/// replaced by the robot frequency (from the `scaling` crate), so that rates scale by
/// `f_robot / f_fly` and accelerations by its square.
#[derive(Debug, Clone)]
pub struct WingbeatTrajectory {
    wingbeat: Wingbeat,
}

impl WingbeatTrajectory {
    /// Play `wingbeat` at `robot_frequency_hz` (Hz).
    pub fn new(wingbeat: &Wingbeat, robot_frequency_hz: f64) -> Self {
        let mut w = wingbeat.clone();
        w.frequency_hz = robot_frequency_hz;
        WingbeatTrajectory { wingbeat: w }
    }
}

impl JointTrajectorySource for WingbeatTrajectory {
    fn sample(&self, t_s: f64) -> JointSetpoint {
        let mut sp = JointSetpoint::default();
        for (wi, wing) in [Wing::Left, Wing::Right].into_iter().enumerate() {
            let st = self.wingbeat.wing_state(wing, t_s);
            for (ai, a) in Angle::ALL.into_iter().enumerate() {
                let d = st.get(a);
                let j = wi * 3 + ai;
                sp.position[j] = d[0];
                sp.velocity[j] = d[1];
                sp.acceleration[j] = d[2];
            }
        }
        sp
    }
}

/// Independent sinusoids per joint, `q_j(t) = offset_j + amplitude_j · sin(2π f t + phase_j)`:
/// smooth test and benchmark motion.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SineTrajectory {
    /// Mean angle (rad).
    pub offset: [f64; JOINTS],
    /// Amplitude (rad).
    pub amplitude: [f64; JOINTS],
    /// Frequency (Hz).
    pub frequency_hz: f64,
    /// Phase (rad).
    pub phase: [f64; JOINTS],
}

impl Default for SineTrajectory {
    /// ±60° stroke, ±10° deviation, 90° ± 40° rotation at 0.26 Hz, wings in phase.
    fn default() -> Self {
        let d = std::f64::consts::PI / 180.0;
        SineTrajectory {
            offset: [0.0, 0.0, 90.0 * d, 0.0, 0.0, 90.0 * d],
            amplitude: [60.0 * d, 10.0 * d, 40.0 * d, 60.0 * d, 10.0 * d, 40.0 * d],
            frequency_hz: 0.26,
            phase: [0.0, 1.0, 1.5, 0.0, 1.0, 1.5],
        }
    }
}

impl JointTrajectorySource for SineTrajectory {
    fn sample(&self, t_s: f64) -> JointSetpoint {
        let w = std::f64::consts::TAU * self.frequency_hz;
        let mut sp = JointSetpoint::default();
        for j in 0..JOINTS {
            let (s, c) = (w * t_s + self.phase[j]).sin_cos();
            sp.position[j] = self.offset[j] + self.amplitude[j] * s;
            sp.velocity[j] = self.amplitude[j] * w * c;
            sp.acceleration[j] = -self.amplitude[j] * w * w * s;
        }
        sp
    }
}

/// Position, rate and acceleration limits of each joint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SafetyLimits {
    /// Lowest joint angle (rad).
    pub position_min: [f64; JOINTS],
    /// Highest joint angle (rad).
    pub position_max: [f64; JOINTS],
    /// Largest |rate| (rad/s).
    pub rate_max: [f64; JOINTS],
    /// Largest |acceleration| (rad/s²).
    pub accel_max: [f64; JOINTS],
}

impl Default for SafetyLimits {
    /// Generous limits of the RoboFly rig: stroke ±100°, deviation ±45°, rotation 0…180°,
    /// 10 rad/s and 100 rad/s² on every joint.
    fn default() -> Self {
        let d = std::f64::consts::PI / 180.0;
        let lo = [-100.0 * d, -45.0 * d, 0.0, -100.0 * d, -45.0 * d, 0.0];
        let hi = [
            100.0 * d,
            45.0 * d,
            180.0 * d,
            100.0 * d,
            45.0 * d,
            180.0 * d,
        ];
        SafetyLimits {
            position_min: lo,
            position_max: hi,
            rate_max: [10.0; JOINTS],
            accel_max: [100.0; JOINTS],
        }
    }
}

/// Which limit a setpoint broke.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LimitKind {
    /// Joint angle outside `[position_min, position_max]`.
    Position,
    /// |rate| above `rate_max` (commanded, or from consecutive positions).
    Rate,
    /// |acceleration| above `accel_max`.
    Acceleration,
    /// Not a finite number.
    NotFinite,
}

/// A setpoint refused by the safety filter.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error(
    "safety filter refused setpoint at t = {time_s:.6} s: joint {joint} {kind:?} = {value:.6} exceeds limit {limit:.6} (SI units: rad, rad/s, rad/s²)"
)]
pub struct SafetyError {
    /// Robot time of the setpoint (s).
    pub time_s: f64,
    /// Joint name.
    pub joint: &'static str,
    /// Broken limit.
    pub kind: LimitKind,
    /// Offending value (rad, rad/s or rad/s²).
    pub value: f64,
    /// The limit (rad, rad/s or rad/s²).
    pub limit: f64,
}

/// Refuses setpoints beyond position, rate or acceleration limits. Also checks the rate
/// implied by consecutive positions, so a jump between two valid points is refused too.
#[derive(Debug, Clone)]
pub struct SafetyFilter {
    limits: SafetyLimits,
    last: Option<(f64, [f64; JOINTS])>,
}

impl SafetyFilter {
    /// A filter with `limits`.
    pub fn new(limits: SafetyLimits) -> Self {
        SafetyFilter { limits, last: None }
    }

    /// Check one setpoint at robot time `t_s`; on success it becomes the reference for the
    /// next finite-difference check.
    pub fn check(&mut self, t_s: f64, sp: &JointSetpoint) -> Result<(), SafetyError> {
        let l = &self.limits;
        for j in 0..JOINTS {
            let joint = wire::JOINT_NAMES[j];
            let err = |kind, value, limit| SafetyError {
                time_s: t_s,
                joint,
                kind,
                value,
                limit,
            };
            let (p, v, a) = (sp.position[j], sp.velocity[j], sp.acceleration[j]);
            if !(p.is_finite() && v.is_finite() && a.is_finite()) {
                return Err(err(LimitKind::NotFinite, p + v + a, 0.0));
            }
            if p < l.position_min[j] {
                return Err(err(LimitKind::Position, p, l.position_min[j]));
            }
            if p > l.position_max[j] {
                return Err(err(LimitKind::Position, p, l.position_max[j]));
            }
            if v.abs() > l.rate_max[j] {
                return Err(err(LimitKind::Rate, v, l.rate_max[j]));
            }
            if a.abs() > l.accel_max[j] {
                return Err(err(LimitKind::Acceleration, a, l.accel_max[j]));
            }
            if let Some((t0, p0)) = self.last
                && t_s > t0
            {
                let fd = (p - p0[j]) / (t_s - t0);
                // 1 % slack: a finite difference of a trajectory at its rate limit overshoots
                // the limit by O(dt²·jerk) only.
                if fd.abs() > l.rate_max[j] * 1.01 {
                    return Err(err(LimitKind::Rate, fd, l.rate_max[j]));
                }
            }
        }
        self.last = Some((t_s, sp.position));
        Ok(())
    }
}

/// Joint angles → actuator setpoints of the RoboFly rig: one stepper per stroke joint, one
/// servo per deviation and rotation joint.
pub trait MotorMap: Send {
    /// Stepper axis names (one stepper per stroke joint on the RoboFly).
    fn stepper_names(&self) -> Vec<String> {
        vec!["left_stroke".into(), "right_stroke".into()]
    }
    /// Servo axis names (one servo per deviation and rotation joint).
    fn servo_names(&self) -> Vec<String> {
        [
            "left_deviation",
            "left_rotation",
            "right_deviation",
            "right_rotation",
        ]
        .map(String::from)
        .to_vec()
    }
    /// Actuator setpoint for joint angles `q` (rad).
    fn actuators(&self, q: &[f64; JOINTS]) -> Result<(Vec<i32>, Vec<f64>), MotorMapError>;
}

/// A joint angle the motor map cannot reach.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("motor map: joint {joint} angle {angle_rad:.6} rad is outside the actuator's range")]
pub struct MotorMapError {
    /// Joint name.
    pub joint: &'static str,
    /// Requested angle (rad).
    pub angle_rad: f64,
}

/// Linear motor map: stepper index = round(φ · steps_per_rad); servo pulse =
/// centre + angle · us_per_rad (per servo), within `[pulse_min_us, pulse_max_us]`.
#[derive(Debug, Clone, PartialEq)]
pub struct LinearMotorMap {
    /// Stepper steps per radian of stroke (steps/rad).
    pub steps_per_rad: f64,
    /// Servo pulse at angle zero (µs), per servo (left dev, left rot, right dev, right rot).
    pub servo_centre_us: [f64; 4],
    /// Servo pulse per radian (µs/rad).
    pub servo_us_per_rad: [f64; 4],
    /// Shortest accepted pulse (µs).
    pub pulse_min_us: f64,
    /// Longest accepted pulse (µs).
    pub pulse_max_us: f64,
}

impl Default for LinearMotorMap {
    /// 1/16 microstepping of a 200-step motor through a 1:1 drive (509.3 steps/rad); servos
    /// 1500 µs centre (rotation servos centred at 90°), 10 µs/° (572.96 µs/rad), 500–2500 µs.
    fn default() -> Self {
        let us_per_rad = 10.0 * 180.0 / std::f64::consts::PI;
        LinearMotorMap {
            steps_per_rad: 3200.0 / std::f64::consts::TAU,
            servo_centre_us: [
                1500.0,
                1500.0 - us_per_rad * std::f64::consts::FRAC_PI_2,
                1500.0,
                1500.0 - us_per_rad * std::f64::consts::FRAC_PI_2,
            ],
            servo_us_per_rad: [us_per_rad; 4],
            pulse_min_us: 500.0,
            pulse_max_us: 2500.0,
        }
    }
}

impl MotorMap for LinearMotorMap {
    fn actuators(&self, q: &[f64; JOINTS]) -> Result<(Vec<i32>, Vec<f64>), MotorMapError> {
        let mut steppers = Vec::with_capacity(2);
        for j in [0usize, 3] {
            let s = (q[j] * self.steps_per_rad).round();
            if !s.is_finite() || s.abs() > i32::MAX as f64 {
                return Err(MotorMapError {
                    joint: wire::JOINT_NAMES[j],
                    angle_rad: q[j],
                });
            }
            steppers.push(s as i32);
        }
        let mut servos = Vec::with_capacity(4);
        for (k, j) in [1usize, 2, 4, 5].into_iter().enumerate() {
            let p = self.servo_centre_us[k] + q[j] * self.servo_us_per_rad[k];
            if !(self.pulse_min_us..=self.pulse_max_us).contains(&p) {
                return Err(MotorMapError {
                    joint: wire::JOINT_NAMES[j],
                    angle_rad: q[j],
                });
            }
            servos.push(p);
        }
        Ok((steppers, servos))
    }
}

/// Streaming parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct StreamConfig {
    /// Control rate (Hz); default 1000.
    pub control_rate_hz: f64,
    /// Setpoints kept ahead of the rig clock (s); default 0.2, at least 0.1.
    pub lookahead_s: f64,
    /// Points per chunk; default 20.
    pub chunk: usize,
    /// Maneuver length (s of robot time).
    pub duration_s: f64,
    /// Seconds of rig time after the last setpoint during which sensor data is still
    /// recorded; default 0.05.
    pub tail_s: f64,
    /// After the stream, keep receiving sensor data for this long (wall s), so that
    /// messages in flight reach the recording; default 0.3.
    pub drain_s: f64,
    /// Give up if the rig clock does not appear or stops advancing for this long (wall s).
    pub rig_timeout_s: f64,
}

impl Default for StreamConfig {
    fn default() -> Self {
        StreamConfig {
            control_rate_hz: 1000.0,
            lookahead_s: 0.2,
            chunk: 20,
            duration_s: 1.0,
            tail_s: 0.05,
            drain_s: 0.3,
            rig_timeout_s: 10.0,
        }
    }
}

/// Errors of streaming.
#[derive(Debug, thiserror::Error)]
pub enum StreamError {
    /// A setpoint broke a limit; nothing beyond it was sent.
    #[error(transparent)]
    Safety(#[from] SafetyError),
    /// The motor map could not map a setpoint.
    #[error(transparent)]
    MotorMap(#[from] MotorMapError),
    /// The transport failed.
    #[error(transparent)]
    Transport(#[from] TransportError),
    /// The recording failed.
    #[error(transparent)]
    Record(#[from] RecordError),
    /// A configuration value is out of range.
    #[error("stream config: {key} = {value} is invalid: {reason}")]
    Config {
        /// Key.
        key: &'static str,
        /// Value.
        value: f64,
        /// Reason.
        reason: &'static str,
    },
    /// The rig reported a latched fault (look-ahead underrun or emergency stop).
    #[error("rig fault: {0}; the rig refuses setpoints until it is parked or acknowledged")]
    RigFault(String),
    /// The rig clock did not advance.
    #[error("rig clock did not advance for {0:?}; is the rig running?")]
    RigTimeout(StdDuration),
}

/// What a stream did.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct StreamReport {
    /// Setpoints sent.
    pub setpoints: u64,
    /// Chunks sent.
    pub chunks: u64,
    /// Rig time of the first setpoint (ns).
    pub start_ns: i64,
    /// Wrench samples received (individual topic).
    pub wrench_samples: u64,
    /// Wrench samples received in batches.
    pub batch_samples: u64,
    /// Joint state messages received.
    pub joint_states: u64,
    /// For each chunk: (stamp of its first point, UNIX wall time just before publishing) (ns).
    pub chunk_sent: Vec<(i64, i64)>,
}

/// One planned control period: joint setpoint, stepper indices (steps), servo pulses (µs).
pub type PlannedPoint = (JointSetpoint, Vec<i32>, Vec<f64>);

/// Build all setpoints of a maneuver (checked by the safety filter and mapped to actuators)
/// before anything is sent: a refused setpoint refuses the whole maneuver.
pub fn plan(
    source: &dyn JointTrajectorySource,
    limits: SafetyLimits,
    map: &dyn MotorMap,
    cfg: &StreamConfig,
) -> Result<Vec<PlannedPoint>, StreamError> {
    if !(cfg.control_rate_hz > 0.0 && cfg.control_rate_hz <= 1e5) {
        return Err(StreamError::Config {
            key: "control_rate_hz",
            value: cfg.control_rate_hz,
            reason: "must be in (0, 100000]",
        });
    }
    if !(cfg.duration_s > 0.0 && cfg.duration_s.is_finite()) {
        return Err(StreamError::Config {
            key: "duration_s",
            value: cfg.duration_s,
            reason: "must be positive",
        });
    }
    let n = (cfg.duration_s * cfg.control_rate_hz).round() as usize + 1;
    let dt = 1.0 / cfg.control_rate_hz;
    let mut filter = SafetyFilter::new(limits);
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        let t = i as f64 * dt;
        let sp = source.sample(t);
        filter.check(t, &sp)?;
        let (st, sv) = map.actuators(&sp.position)?;
        out.push((sp, st, sv));
    }
    Ok(out)
}

/// Topics the controller records, with their QoS.
pub fn add_recorded_topics(bag: &mut BagWriter) -> Result<(), RecordError> {
    bag.add_topic::<JointTrajectory>(
        topics::JOINT_SETPOINTS,
        &topics::setpoint_qos().rosbag2_yaml(),
    )?;
    bag.add_topic::<ActuatorTrajectory>(
        topics::ACTUATOR_SETPOINTS,
        &topics::setpoint_qos().rosbag2_yaml(),
    )?;
    bag.add_topic::<WrenchStamped>(topics::WRENCH, &topics::wrench_qos().rosbag2_yaml())?;
    bag.add_topic::<WrenchBatch>(topics::WRENCH_BATCH, &topics::batch_qos().rosbag2_yaml())?;
    bag.add_topic::<JointState>(
        topics::JOINT_STATES,
        &topics::joint_state_qos().rosbag2_yaml(),
    )?;
    bag.add_topic::<DiagnosticArray>(
        topics::DIAGNOSTICS,
        &topics::diagnostics_qos().rosbag2_yaml(),
    )?;
    bag.add_topic::<Clock>(topics::CLOCK, &topics::clock_qos().rosbag2_yaml())?;
    Ok(())
}

fn unix_ns() -> i64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as i64)
}

fn nonneg(ns: i64) -> u64 {
    ns.max(0) as u64
}

/// Stream a planned maneuver to the rig over `t` and record everything into `bag`.
///
/// Waits for the rig clock, starts the maneuver `lookahead_s` after the first clock value it
/// sees, keeps the sent setpoints `lookahead_s` ahead of the clock, and returns once the rig
/// clock has passed the last setpoint by `tail_s`.
pub fn stream<T: Transport>(
    t: &mut T,
    plan: &[PlannedPoint],
    map: &dyn MotorMap,
    cfg: &StreamConfig,
    bag: &mut BagWriter,
) -> Result<StreamReport, StreamError> {
    if cfg.lookahead_s < 0.1 {
        return Err(StreamError::Config {
            key: "lookahead_s",
            value: cfg.lookahead_s,
            reason: "the rig needs at least 0.1 s of look-ahead",
        });
    }
    if cfg.chunk == 0 {
        return Err(StreamError::Config {
            key: "chunk",
            value: 0.0,
            reason: "must be at least 1",
        });
    }
    let mut joint_pub: Box<dyn Publisher<JointTrajectory>> =
        t.publisher(topics::JOINT_SETPOINTS, topics::setpoint_qos())?;
    let mut act_pub: Box<dyn Publisher<ActuatorTrajectory>> =
        t.publisher(topics::ACTUATOR_SETPOINTS, topics::setpoint_qos())?;
    let mut clock_sub: Box<dyn Subscriber<Clock>> =
        t.subscriber(topics::CLOCK, topics::clock_qos())?;
    let mut wrench_sub: Box<dyn Subscriber<WrenchStamped>> =
        t.subscriber(topics::WRENCH, topics::wrench_qos_reader())?;
    let mut batch_sub: Box<dyn Subscriber<WrenchBatch>> =
        t.subscriber(topics::WRENCH_BATCH, topics::batch_qos())?;
    let mut js_sub: Box<dyn Subscriber<JointState>> =
        t.subscriber(topics::JOINT_STATES, topics::joint_state_qos())?;
    let mut diag_sub: Box<dyn Subscriber<DiagnosticArray>> =
        t.subscriber(topics::DIAGNOSTICS, topics::diagnostics_qos())?;
    add_recorded_topics(bag)?;

    let timeout = StdDuration::from_secs_f64(cfg.rig_timeout_s);
    let dt_ns = (1e9 / cfg.control_rate_hz).round() as i64;
    let lookahead_ns = (cfg.lookahead_s * 1e9).round() as i64;
    let tail_ns = (cfg.tail_s * 1e9).round() as i64;

    // Wait for the rig to match our setpoint topic and publish its clock.
    crate::transport::wait_for_subscribers(t, topics::JOINT_SETPOINTS, 1, timeout);
    let first = clock_sub
        .recv_timeout(timeout)?
        .ok_or(StreamError::RigTimeout(timeout))?;
    bag.write(topics::CLOCK, nonneg(first.clock.as_nanos()), &first)?;
    let mut now_ns = first.clock.as_nanos();
    let start_ns = now_ns + lookahead_ns;
    let end_ns = start_ns + (plan.len().saturating_sub(1)) as i64 * dt_ns;
    let mut report = StreamReport {
        start_ns,
        ..Default::default()
    };
    let mut next = 0usize;
    let mut last_progress = Instant::now();
    let mut sent_end = false;

    loop {
        // Send every chunk whose first point lies within the look-ahead window.
        while next < plan.len() && start_ns + next as i64 * dt_ns <= now_ns + lookahead_ns {
            let end = (next + cfg.chunk).min(plan.len());
            let chunk_start = start_ns + next as i64 * dt_ns;
            let stamp = Time::from_nanos(chunk_start);
            let header = Header {
                stamp,
                frame_id: String::new(),
            };
            let mut jt = JointTrajectory {
                header: header.clone(),
                joint_names: JOINT_NAMES.iter().map(|s| s.to_string()).collect(),
                points: Vec::with_capacity(end - next),
            };
            let mut at = ActuatorTrajectory {
                header,
                stepper_names: map.stepper_names(),
                servo_names: map.servo_names(),
                points: Vec::with_capacity(end - next),
            };
            for (k, (sp, st, sv)) in plan[next..end].iter().enumerate() {
                let tfs = Duration::from_nanos(k as i64 * dt_ns);
                jt.points.push(JointTrajectoryPoint {
                    positions: sp.position.to_vec(),
                    velocities: sp.velocity.to_vec(),
                    accelerations: sp.acceleration.to_vec(),
                    effort: vec![],
                    time_from_start: tfs,
                });
                at.points.push(ActuatorPoint {
                    time_from_start: tfs,
                    stepper_index: st.clone(),
                    servo_pulse_us: sv.clone(),
                });
            }
            report.chunk_sent.push((chunk_start, unix_ns()));
            joint_pub.publish(&jt)?;
            act_pub.publish(&at)?;
            bag.write(topics::JOINT_SETPOINTS, nonneg(chunk_start), &jt)?;
            bag.write(topics::ACTUATOR_SETPOINTS, nonneg(chunk_start), &at)?;
            report.setpoints += (end - next) as u64;
            report.chunks += 1;
            next = end;
        }
        // Record sensor data.
        while let Some(m) = wrench_sub.try_recv()? {
            bag.write(topics::WRENCH, nonneg(m.header.stamp.as_nanos()), &m)?;
            report.wrench_samples += 1;
        }
        while let Some(m) = batch_sub.try_recv()? {
            bag.write(topics::WRENCH_BATCH, nonneg(m.header.stamp.as_nanos()), &m)?;
            report.batch_samples += m.force.len() as u64;
        }
        while let Some(m) = js_sub.try_recv()? {
            bag.write(topics::JOINT_STATES, nonneg(m.header.stamp.as_nanos()), &m)?;
            report.joint_states += 1;
        }
        while let Some(m) = diag_sub.try_recv()? {
            bag.write(topics::DIAGNOSTICS, nonneg(m.header.stamp.as_nanos()), &m)?;
            // A latched rig fault (underrun, e-stop) ends the stream: the rig refuses
            // further setpoints, so going on would only record a maneuver that did not run.
            if let Some(st) = m.status.iter().find(|st| {
                st.level == DiagnosticStatus::ERROR
                    && st.values.iter().any(|kv| {
                        (kv.key == "fault_latched" && kv.value == "true")
                            || (kv.key == "state" && kv.value == "emergency_stop")
                    })
            }) {
                return Err(StreamError::RigFault(st.message.clone()));
            }
        }
        if next >= plan.len() && !sent_end {
            // An empty chunk marks the end of the stream: the rig runs out its buffer and
            // comes to rest without reporting an underrun.
            let end = JointTrajectory {
                header: Header {
                    stamp: Time::from_nanos(end_ns),
                    frame_id: String::new(),
                },
                joint_names: JOINT_NAMES.iter().map(|s| s.to_string()).collect(),
                points: vec![],
            };
            joint_pub.publish(&end)?;
            bag.write(topics::JOINT_SETPOINTS, nonneg(end_ns), &end)?;
            sent_end = true;
        }
        if next >= plan.len() && now_ns >= end_ns + tail_ns {
            break;
        }
        // Advance with the rig clock.
        match clock_sub.recv_timeout(StdDuration::from_millis(1))? {
            Some(c) => {
                bag.write(topics::CLOCK, nonneg(c.clock.as_nanos()), &c)?;
                if c.clock.as_nanos() > now_ns {
                    now_ns = c.clock.as_nanos();
                    last_progress = Instant::now();
                }
                while let Some(c) = clock_sub.try_recv()? {
                    bag.write(topics::CLOCK, nonneg(c.clock.as_nanos()), &c)?;
                    now_ns = now_ns.max(c.clock.as_nanos());
                }
            }
            None => {
                if last_progress.elapsed() > timeout {
                    return Err(StreamError::RigTimeout(timeout));
                }
            }
        }
    }
    let drain_until = Instant::now() + StdDuration::from_secs_f64(cfg.drain_s.max(0.0));
    while Instant::now() < drain_until {
        let mut any = false;
        while let Some(m) = wrench_sub.try_recv()? {
            bag.write(topics::WRENCH, nonneg(m.header.stamp.as_nanos()), &m)?;
            report.wrench_samples += 1;
            any = true;
        }
        while let Some(m) = batch_sub.try_recv()? {
            bag.write(topics::WRENCH_BATCH, nonneg(m.header.stamp.as_nanos()), &m)?;
            report.batch_samples += m.force.len() as u64;
            any = true;
        }
        while let Some(m) = js_sub.try_recv()? {
            bag.write(topics::JOINT_STATES, nonneg(m.header.stamp.as_nanos()), &m)?;
            report.joint_states += 1;
            any = true;
        }
        while let Some(m) = diag_sub.try_recv()? {
            bag.write(topics::DIAGNOSTICS, nonneg(m.header.stamp.as_nanos()), &m)?;
        }
        while let Some(c) = clock_sub.try_recv()? {
            bag.write(topics::CLOCK, nonneg(c.clock.as_nanos()), &c)?;
        }
        if !any {
            std::thread::sleep(StdDuration::from_millis(1));
        }
    }
    Ok(report)
}

/// [`stream`] on the chosen transport, as a node named `/robofly/controller`.
pub fn stream_on(
    kind: crate::transport::TransportKind,
    net: crate::transport::ros2::NetworkConfig,
    plan: &[PlannedPoint],
    map: &dyn MotorMap,
    cfg: &StreamConfig,
    bag: &mut BagWriter,
) -> Result<StreamReport, StreamError> {
    match kind {
        crate::transport::TransportKind::Ros2 => {
            let mut t = crate::transport::ros2::Ros2Transport::create("controller", net)?;
            stream(&mut t, plan, map, cfg, bag)
        }
        crate::transport::TransportKind::Iceoryx2 => {
            let mut t = crate::transport::iox::IoxTransport::create("robofly_controller")?;
            stream(&mut t, plan, map, cfg, bag)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn safety_filter_refuses_with_the_joint_named() {
        let mut f = SafetyFilter::new(SafetyLimits::default());
        let mut sp = JointSetpoint::default();
        sp.position[2] = 1.0;
        sp.position[5] = 1.0;
        f.check(0.0, &sp).unwrap();
        let mut bad = sp;
        bad.position[4] = 1.0; // right_deviation 57° > 45°
        let e = f.check(0.001, &bad).unwrap_err();
        assert_eq!(e.joint, "right_deviation");
        assert_eq!(e.kind, LimitKind::Position);
        let mut jump = sp;
        jump.position[0] = 0.5; // 0.5 rad in 1 ms = 500 rad/s
        let e = f.check(0.001, &jump).unwrap_err();
        assert_eq!((e.joint, e.kind), ("left_stroke", LimitKind::Rate));
        let mut acc = sp;
        acc.acceleration[3] = 1e4;
        let e = f.check(0.001, &acc).unwrap_err();
        assert_eq!(e.kind, LimitKind::Acceleration);
        let mut nan = sp;
        nan.velocity[1] = f64::NAN;
        assert_eq!(f.check(0.001, &nan).unwrap_err().kind, LimitKind::NotFinite);
    }

    #[test]
    fn plan_of_a_sinusoidal_wingbeat_passes_and_maps() {
        let wb = Wingbeat::sinusoidal(1.0, 0.5);
        let src = WingbeatTrajectory::new(&wb, 0.25);
        let cfg = StreamConfig {
            duration_s: 0.5,
            ..Default::default()
        };
        let p = plan(
            &src,
            SafetyLimits::default(),
            &LinearMotorMap::default(),
            &cfg,
        )
        .unwrap();
        assert_eq!(p.len(), 501);
        // At t = 0 the stroke is at +amp (start of the downstroke).
        assert!((p[0].0.position[0] - 1.0).abs() < 1e-9);
        assert_eq!(
            p[0].1[0],
            (1.0f64 * 3200.0 / std::f64::consts::TAU).round() as i32
        );
    }

    #[test]
    fn plan_refuses_a_too_fast_wingbeat() {
        let wb = Wingbeat::sinusoidal(1.0, 0.5);
        let src = WingbeatTrajectory::new(&wb, 5.0); // 20 rad/s stroke rate
        let e = plan(
            &src,
            SafetyLimits::default(),
            &LinearMotorMap::default(),
            &StreamConfig::default(),
        )
        .unwrap_err();
        assert!(
            matches!(
                e,
                StreamError::Safety(SafetyError {
                    kind: LimitKind::Rate,
                    ..
                })
            ),
            "{e}"
        );
    }
}
