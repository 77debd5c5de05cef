//! The rig as a ROS 2 node (any [`Transport`]): executes time-stamped joint setpoints from a
//! look-ahead buffer, publishes force/torque, joint states, diagnostics and `/clock`, and
//! serves tare, park and emergency stop.
//!
//! * **Look-ahead buffer.** Setpoint chunks (`JointTrajectory`) are merged into a buffer
//!   keyed by absolute rig time; each rig step executes the setpoint at the current time,
//!   linearly interpolated between buffered points. Network jitter up to the look-ahead
//!   never reaches the motion.
//! * **Underrun.** When a stream is active and the buffer holds nothing at or after the
//!   current time, the rig reports an underrun fault (diagnostics, counter) and brings the
//!   wings to rest smoothly: a quintic blend from the current position, rate and
//!   acceleration to the park pose with zero rate and acceleration, over `stop_time_s`.
//! * **Time.** Real-time mode steps on the wall clock (rig time = UNIX time); lock-step mode
//!   starts at 0 and advances one step whenever the buffer covers the next step, as fast as
//!   the controller keeps it fed (so as fast as controller and recorder keep up).
//!
//! The physics is behind [`RigBackend`] (the `sim_rig` simulator, or real hardware).

// Joint loops index several per-joint arrays at once; indices read clearer than zips.
#![allow(clippy::needless_range_loop)]

use crate::controller::{JOINTS, JointSetpoint};
use crate::topics;
use crate::transport::{Publisher, ServiceServer, Subscriber, Transport, TransportError};
use crate::wire::*;
use std::collections::BTreeMap;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration as StdDuration, Instant, SystemTime, UNIX_EPOCH};

/// One rig step's measurements.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RigSample {
    /// Measured joint angles (rad).
    pub position: [f64; JOINTS],
    /// Measured joint rates (rad/s).
    pub velocity: [f64; JOINTS],
    /// Force in the sensor frame (N), after tare.
    pub force: [f64; 3],
    /// Torque in the sensor frame (N·m), after tare.
    pub torque: [f64; 3],
    /// Steps lost by each stroke stepper so far (left, right).
    pub lost_steps: [i64; 2],
    /// Whether any actuator or the sensor saturated in this step.
    pub saturated: bool,
    /// The joint setpoint the rig executed in this step (rad), filled in by the node.
    pub commanded: [f64; JOINTS],
}

/// The physics of the rig: the simulator or the hardware driver.
pub trait RigBackend: Send {
    /// Advance by `dt_s` (s) following `setpoint` and return the measurements at the end.
    fn step(&mut self, setpoint: &JointSetpoint, dt_s: f64) -> RigSample;
    /// Zero the F/T sensor at the current load.
    fn tare(&mut self);
}

/// A backend whose joints follow the setpoint exactly and whose sensor measures the inertial
/// reaction of the wing drives (`I · q̈` about each joint axis, projected on the sensor
/// axes). It is for transport and interface tests, not a fluid model: the loads of wings in
/// oil come from `sim_rig`.
#[derive(Debug, Clone)]
pub struct TrackingBackend {
    /// Drive inertia about each joint axis (kg·m²).
    pub inertia: [f64; JOINTS],
    offset_force: [f64; 3],
    offset_torque: [f64; 3],
    last: RigSample,
}

impl Default for TrackingBackend {
    fn default() -> Self {
        TrackingBackend {
            inertia: [2e-3, 1e-3, 5e-4, 2e-3, 1e-3, 5e-4],
            offset_force: [0.0; 3],
            offset_torque: [0.0; 3],
            last: RigSample::default(),
        }
    }
}

impl RigBackend for TrackingBackend {
    fn step(&mut self, sp: &JointSetpoint, _dt_s: f64) -> RigSample {
        let i = &self.inertia;
        let a = &sp.acceleration;
        // Stroke about z, deviation about x, rotation about y of each wing; the right wing's
        // axes are mirrored in y.
        let torque = [
            -(i[1] * a[1] + i[4] * a[4]) - self.offset_torque[0],
            -(i[2] * a[2] - i[5] * a[5]) - self.offset_torque[1],
            -(i[0] * a[0] - i[3] * a[3]) - self.offset_torque[2],
        ];
        // Force from the wing-root lever arm (0.05 m) of the stroke reaction.
        let force = [
            0.0 - self.offset_force[0],
            (i[0] * a[0] + i[3] * a[3]) / 0.05 - self.offset_force[1],
            0.0 - self.offset_force[2],
        ];
        self.last = RigSample {
            position: sp.position,
            velocity: sp.velocity,
            force,
            torque,
            lost_steps: [0, 0],
            saturated: false,
            commanded: sp.position,
        };
        self.last
    }
    fn tare(&mut self) {
        for k in 0..3 {
            self.offset_force[k] += self.last.force[k];
            self.offset_torque[k] += self.last.torque[k];
        }
    }
}

/// How rig time advances.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ClockMode {
    /// Wall-clock real time; rig time = UNIX time.
    RealTime,
    /// Simulated time from 0, one step as soon as the buffer covers it.
    LockStep,
}

/// Rig node parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct RigNodeConfig {
    /// Sensor and step rate (Hz); default 1000.
    pub sensor_rate_hz: f64,
    /// Clock mode.
    pub mode: ClockMode,
    /// Publish `/clock`; default true.
    pub publish_clock: bool,
    /// Samples per `WrenchBatch`; default 10.
    pub batch: usize,
    /// Duration of the smooth stop after an underrun or park (s); default 1.0.
    pub stop_time_s: f64,
    /// Duration of the stop after an emergency stop (s); default 0.2.
    pub estop_time_s: f64,
    /// Park pose (rad).
    pub park_pose: [f64; JOINTS],
    /// Diagnostics period (s of rig time); default 0.5.
    pub diagnostics_period_s: f64,
    /// Lock-step: an active stream that leaves the buffer empty for this long (wall s) is an
    /// underrun; default 2.0.
    pub lockstep_stall_s: f64,
    /// Stop the node after this much rig time (s); `None` = until stopped.
    pub max_time_s: Option<f64>,
    /// Keep every sample the rig produced in the report (for tests and benchmarks).
    pub keep_samples: bool,
}

impl Default for RigNodeConfig {
    fn default() -> Self {
        RigNodeConfig {
            sensor_rate_hz: 1000.0,
            mode: ClockMode::RealTime,
            publish_clock: true,
            batch: 10,
            stop_time_s: 1.0,
            estop_time_s: 0.2,
            park_pose: [
                0.0,
                0.0,
                std::f64::consts::FRAC_PI_2,
                0.0,
                0.0,
                std::f64::consts::FRAC_PI_2,
            ],
            diagnostics_period_s: 0.5,
            lockstep_stall_s: 2.0,
            max_time_s: None,
            keep_samples: false,
        }
    }
}

/// Errors of the rig node.
#[derive(Debug, thiserror::Error)]
pub enum RigError {
    /// The transport failed.
    #[error(transparent)]
    Transport(#[from] TransportError),
    /// The simulated rig could not be built from its configuration.
    #[error("simulated rig: {0}")]
    Sim(#[from] sim_rig::rig::RigError),
    /// A configuration value is out of range.
    #[error("rig node config: {key} = {value} is invalid: {reason}")]
    Config {
        /// Key.
        key: &'static str,
        /// Value.
        value: f64,
        /// Reason.
        reason: &'static str,
    },
}

/// What the rig did.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RigReport {
    /// Steps taken.
    pub steps: u64,
    /// Look-ahead underruns (faults).
    pub underruns: u64,
    /// Setpoint chunks accepted.
    pub chunks: u64,
    /// Setpoint chunks refused (bad joint names or sizes, or while e-stopped).
    pub refused_chunks: u64,
    /// Setpoints executed from the buffer.
    pub executed_setpoints: u64,
    /// Service requests answered.
    pub service_calls: u64,
    /// Every sample with its rig time (ns), when `keep_samples`.
    pub samples: Vec<(i64, RigSample)>,
    /// Lateness of each real-time step behind its schedule (ns), when `keep_samples`.
    pub tick_lateness_ns: Vec<i64>,
    /// For each accepted setpoint chunk, when `keep_samples`: (stamp of its first point,
    /// UNIX wall time of its arrival at the rig) (ns).
    pub chunk_arrivals: Vec<(i64, i64)>,
}

#[derive(Debug, Clone, Copy, PartialEq)]
#[allow(clippy::large_enum_variant)] // a few hundred bytes on the stack of one loop
enum Motion {
    Idle,
    Tracking,
    Stopping {
        t0_ns: i64,
        from: JointSetpoint,
        to: [f64; JOINTS],
        dur_s: f64,
    },
    EStopped,
}

/// A quintic blend from (p0, v0, a0) to (p1, 0, 0) over `dur` — the smooth stop.
fn quintic(from: &JointSetpoint, to: &[f64; JOINTS], dur: f64, t: f64) -> JointSetpoint {
    let t = t.clamp(0.0, dur);
    let mut out = JointSetpoint::default();
    for j in 0..JOINTS {
        let (p0, v0, a0, p1) = (
            from.position[j],
            from.velocity[j],
            from.acceleration[j],
            to[j],
        );
        let t_ = dur;
        let c0 = p0;
        let c1 = v0;
        let c2 = a0 / 2.0;
        let h = p1 - p0 - v0 * t_ - a0 * t_ * t_ / 2.0;
        let hv = -v0 - a0 * t_;
        let ha = -a0;
        let c3 = (20.0 * h - 8.0 * hv * t_ + ha * t_ * t_) / (2.0 * t_.powi(3));
        let c4 = (-30.0 * h + 14.0 * hv * t_ - 2.0 * ha * t_ * t_) / (2.0 * t_.powi(4));
        let c5 = (12.0 * h - 6.0 * hv * t_ + ha * t_ * t_) / (2.0 * t_.powi(5));
        out.position[j] = c0 + t * (c1 + t * (c2 + t * (c3 + t * (c4 + t * c5))));
        out.velocity[j] = c1 + t * (2.0 * c2 + t * (3.0 * c3 + t * (4.0 * c4 + t * 5.0 * c5)));
        out.acceleration[j] = 2.0 * c2 + t * (6.0 * c3 + t * (12.0 * c4 + t * 20.0 * c5));
    }
    out
}

/// How long a lock-step rig waits for a reliable reader before it gives up (wall time).
pub const LOCKSTEP_PUBLISH_PATIENCE: StdDuration = StdDuration::from_secs(30);

/// A publisher that, when `retry` is set, retries a publish that would block (a reliable
/// reader behind) every millisecond for up to [`LOCKSTEP_PUBLISH_PATIENCE`].
struct Patient<M> {
    inner: Box<dyn Publisher<M>>,
    retry: bool,
}

impl<M: Send> Publisher<M> for Patient<M> {
    fn publish(&mut self, msg: &M) -> Result<(), TransportError> {
        let t0 = Instant::now();
        loop {
            match self.inner.publish(msg) {
                Err(TransportError::WouldBlock { .. })
                    if self.retry && t0.elapsed() < LOCKSTEP_PUBLISH_PATIENCE =>
                {
                    std::thread::sleep(StdDuration::from_millis(1));
                }
                r => return r,
            }
        }
    }
}

fn patient<M: Send + 'static>(inner: Box<dyn Publisher<M>>, retry: bool) -> Box<dyn Publisher<M>> {
    Box::new(Patient { inner, retry })
}

/// The setpoint buffer: absolute rig time (ns) → setpoint.
#[derive(Debug, Default)]
pub struct LookaheadBuffer {
    points: BTreeMap<i64, JointSetpoint>,
    /// The controller announced the end of its stream (an empty chunk): running out of
    /// points is then the planned end, not an underrun.
    pub end_of_stream: bool,
    /// An underrun happened: setpoint chunks are refused until the controller sends an
    /// end-of-stream chunk or the park service is called, so that a late stream never
    /// jerks the wings from the rest pose back into mid-stroke.
    pub fault_latched: bool,
}

impl LookaheadBuffer {
    /// Merge a chunk. Returns `Err(reason)` if it is malformed.
    pub fn insert(&mut self, jt: &JointTrajectory) -> Result<usize, String> {
        let names: Vec<&str> = jt.joint_names.iter().map(String::as_str).collect();
        let mut idx = [0usize; JOINTS];
        for (j, name) in JOINT_NAMES.iter().enumerate() {
            idx[j] = names
                .iter()
                .position(|n| n == name)
                .ok_or_else(|| format!("joint {name} missing from joint_names {names:?}"))?;
        }
        let base = jt.header.stamp.as_nanos();
        let mut n = 0;
        for (k, p) in jt.points.iter().enumerate() {
            if p.positions.len() != names.len() {
                return Err(format!(
                    "point {k} has {} positions for {} joints",
                    p.positions.len(),
                    names.len()
                ));
            }
            let get = |v: &Vec<f64>, i: usize| v.get(i).copied().unwrap_or(0.0);
            let mut sp = JointSetpoint::default();
            for j in 0..JOINTS {
                sp.position[j] = p.positions[idx[j]];
                sp.velocity[j] = get(&p.velocities, idx[j]);
                sp.acceleration[j] = get(&p.accelerations, idx[j]);
                if !sp.position[j].is_finite() {
                    return Err(format!("point {k} joint {} is not finite", JOINT_NAMES[j]));
                }
            }
            self.points.insert(base + p.time_from_start.as_nanos(), sp);
            n += 1;
        }
        Ok(n)
    }

    /// Buffered time ahead of `now_ns` (s), 0 if empty or behind.
    pub fn level_s(&self, now_ns: i64) -> f64 {
        self.points
            .last_key_value()
            .map_or(0.0, |(k, _)| ((*k - now_ns).max(0)) as f64 * 1e-9)
    }

    /// Whether the buffer holds a point at or after `t_ns`.
    pub fn covers(&self, t_ns: i64) -> bool {
        self.points
            .last_key_value()
            .is_some_and(|(k, _)| *k >= t_ns)
    }

    /// Setpoint at `t_ns`, interpolated linearly between the bracketing points, or `None`
    /// if the buffer does not reach `t_ns`. Points before the bracket are dropped.
    pub fn take_at(&mut self, t_ns: i64) -> Option<JointSetpoint> {
        let (&k1, &p1) = self.points.range(t_ns..).next()?;
        let before = self.points.range(..t_ns).next_back().map(|(k, p)| (*k, *p));
        // Drop everything strictly before the lower bracket.
        if let Some((k0, _)) = before {
            self.points = self.points.split_off(&k0);
        }
        match before {
            _ if k1 == t_ns => Some(p1),
            Some((k0, p0)) if k1 > k0 => {
                let w = (t_ns - k0) as f64 / (k1 - k0) as f64;
                let mut sp = JointSetpoint::default();
                for j in 0..JOINTS {
                    sp.position[j] = p0.position[j] + w * (p1.position[j] - p0.position[j]);
                    sp.velocity[j] = p0.velocity[j] + w * (p1.velocity[j] - p0.velocity[j]);
                    sp.acceleration[j] =
                        p0.acceleration[j] + w * (p1.acceleration[j] - p0.acceleration[j]);
                }
                Some(sp)
            }
            _ => Some(p1),
        }
    }

    /// Whether the first buffered point lies after `t_ns`.
    pub fn starts_after(&self, t_ns: i64) -> bool {
        self.points
            .first_key_value()
            .is_some_and(|(k, _)| *k > t_ns)
    }

    /// Drop everything.
    pub fn clear(&mut self) {
        self.points.clear();
    }
}

fn wall_ns() -> i64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as i64)
}

/// Run the rig node on `t` until `stop` is set or `max_time_s` of rig time has passed.
pub fn run_rig<T: Transport, B: RigBackend>(
    t: &mut T,
    backend: &mut B,
    cfg: &RigNodeConfig,
    stop: Arc<AtomicBool>,
) -> Result<RigReport, RigError> {
    if !(cfg.sensor_rate_hz > 0.0 && cfg.sensor_rate_hz <= 1e5) {
        return Err(RigError::Config {
            key: "sensor_rate_hz",
            value: cfg.sensor_rate_hz,
            reason: "must be in (0, 100000]",
        });
    }
    if cfg.batch == 0 {
        return Err(RigError::Config {
            key: "batch",
            value: 0.0,
            reason: "must be at least 1",
        });
    }
    let dt_ns = (1e9 / cfg.sensor_rate_hz).round() as i64;
    let dt_s = dt_ns as f64 * 1e-9;

    // In lock-step a reliable reader that falls behind holds the simulation back (simulated
    // time simply waits) instead of failing the node.
    let lockstep = cfg.mode == ClockMode::LockStep;
    let mut wrench_pub = patient(
        t.publisher::<WrenchStamped>(topics::WRENCH, topics::wrench_qos())?,
        lockstep,
    );
    let mut batch_pub = patient(
        t.publisher::<WrenchBatch>(topics::WRENCH_BATCH, topics::batch_qos())?,
        lockstep,
    );
    let mut js_pub = patient(
        t.publisher::<JointState>(topics::JOINT_STATES, topics::joint_state_qos())?,
        lockstep,
    );
    let mut diag_pub = patient(
        t.publisher::<DiagnosticArray>(topics::DIAGNOSTICS, topics::diagnostics_qos())?,
        lockstep,
    );
    let mut clock_pub: Option<Box<dyn Publisher<Clock>>> = if cfg.publish_clock {
        Some(patient(
            t.publisher(topics::CLOCK, topics::clock_qos())?,
            lockstep,
        ))
    } else {
        None
    };
    let mut sp_sub: Box<dyn Subscriber<JointTrajectory>> =
        t.subscriber(topics::JOINT_SETPOINTS, topics::setpoint_qos())?;
    let mut tare_srv: Box<dyn ServiceServer<TriggerRequest, TriggerResponse>> =
        t.service_server(topics::TARE, topics::TRIGGER)?;
    let mut park_srv: Box<dyn ServiceServer<TriggerRequest, TriggerResponse>> =
        t.service_server(topics::PARK, topics::TRIGGER)?;
    let mut estop_srv: Box<dyn ServiceServer<TriggerRequest, TriggerResponse>> =
        t.service_server(topics::EMERGENCY_STOP, topics::TRIGGER)?;

    let mut report = RigReport::default();
    let mut buffer = LookaheadBuffer::default();
    let mut motion = Motion::Idle;
    let mut last_sp = JointSetpoint {
        position: cfg.park_pose,
        ..Default::default()
    };
    let mut batch = WrenchBatch {
        header: Header {
            stamp: Time::default(),
            frame_id: topics::SENSOR_FRAME.into(),
        },
        sample_period_ns: dt_ns as u32,
        first_index: 0,
        force: Vec::with_capacity(cfg.batch),
        torque: Vec::with_capacity(cfg.batch),
    };
    let mut lost_steps: [i64; 2];
    let mut saturations = 0u64;
    let mut last_fault = String::from("none");

    let wall_start = Instant::now();
    let t0_ns = match cfg.mode {
        ClockMode::RealTime => wall_ns(),
        ClockMode::LockStep => 0,
    };
    let mut now_ns = t0_ns;
    let mut next_diag_ns = t0_ns;
    let diag_ns = (cfg.diagnostics_period_s * 1e9) as i64;
    let mut step: u64 = 0;
    let mut stall_since: Option<Instant> = None;
    let mut last_clock_wall = Instant::now() - StdDuration::from_secs(1);
    if let Some(p) = clock_pub.as_mut() {
        p.publish(&Clock {
            clock: Time::from_nanos(now_ns),
        })?;
    }

    while !stop.load(Ordering::Relaxed) {
        if let Some(max) = cfg.max_time_s
            && (now_ns - t0_ns) as f64 * 1e-9 >= max
        {
            break;
        }
        let target_ns = now_ns + dt_ns;
        // --- receive setpoints and service calls ---------------------------------------
        while let Some(m) = sp_sub.try_recv()? {
            accept_chunk(m, &mut buffer, &mut motion, &mut report, cfg.keep_samples);
        }
        if cfg.mode == ClockMode::LockStep
            && motion == Motion::Tracking
            && !buffer.end_of_stream
            && !buffer.covers(target_ns)
        {
            // Wait for the controller, but not forever.
            let since = *stall_since.get_or_insert_with(Instant::now);
            if since.elapsed().as_secs_f64() < cfg.lockstep_stall_s {
                if let Some(m) = sp_sub.recv_timeout(StdDuration::from_millis(1))? {
                    accept_chunk(m, &mut buffer, &mut motion, &mut report, cfg.keep_samples);
                }
                if last_clock_wall.elapsed() > StdDuration::from_millis(50)
                    && let Some(p) = clock_pub.as_mut()
                {
                    p.publish(&Clock {
                        clock: Time::from_nanos(now_ns),
                    })?;
                    last_clock_wall = Instant::now();
                }
                if !buffer.covers(target_ns) {
                    handle_services(
                        &mut [&mut tare_srv, &mut park_srv, &mut estop_srv],
                        backend,
                        &mut motion,
                        &mut buffer,
                        &last_sp,
                        now_ns,
                        cfg,
                        &mut report,
                    )?;
                    continue;
                }
            }
        }
        stall_since = None;
        if cfg.mode == ClockMode::LockStep && motion == Motion::Idle {
            // Nothing to do yet: keep announcing the clock, do not advance.
            if let Some(m) = sp_sub.recv_timeout(StdDuration::from_millis(1))? {
                accept_chunk(m, &mut buffer, &mut motion, &mut report, cfg.keep_samples);
            }
            if last_clock_wall.elapsed() > StdDuration::from_millis(50)
                && let Some(p) = clock_pub.as_mut()
            {
                p.publish(&Clock {
                    clock: Time::from_nanos(now_ns),
                })?;
                last_clock_wall = Instant::now();
            }
            handle_services(
                &mut [&mut tare_srv, &mut park_srv, &mut estop_srv],
                backend,
                &mut motion,
                &mut buffer,
                &last_sp,
                now_ns,
                cfg,
                &mut report,
            )?;
            if motion == Motion::Idle {
                continue;
            }
        }
        handle_services(
            &mut [&mut tare_srv, &mut park_srv, &mut estop_srv],
            backend,
            &mut motion,
            &mut buffer,
            &last_sp,
            now_ns,
            cfg,
            &mut report,
        )?;

        // --- real-time pacing ----------------------------------------------------------
        if cfg.mode == ClockMode::RealTime {
            let due = wall_start + StdDuration::from_nanos((target_ns - t0_ns) as u64);
            let now = Instant::now();
            if due > now {
                std::thread::sleep(due - now);
            }
            if cfg.keep_samples {
                report
                    .tick_lateness_ns
                    .push(Instant::now().saturating_duration_since(due).as_nanos() as i64);
            }
        }
        now_ns = target_ns;

        // --- choose the setpoint of this step --------------------------------------------
        let sp = match motion {
            Motion::Idle | Motion::EStopped => last_sp,
            // Before the first buffered point: hold the pose (the stream has not started).
            Motion::Tracking if buffer.starts_after(now_ns) => last_sp,
            Motion::Tracking => match buffer.take_at(now_ns) {
                Some(sp) => {
                    report.executed_setpoints += 1;
                    sp
                }
                None => {
                    if buffer.end_of_stream {
                        buffer.end_of_stream = false;
                    } else {
                        report.underruns += 1;
                        buffer.fault_latched = true;
                        buffer.clear();
                        last_fault =
                            format!("look-ahead underrun at t = {:.6} s", now_ns as f64 * 1e-9);
                    }
                    motion = Motion::Stopping {
                        t0_ns: now_ns - dt_ns,
                        from: last_sp,
                        to: cfg.park_pose,
                        dur_s: cfg.stop_time_s,
                    };
                    quintic(&last_sp, &cfg.park_pose, cfg.stop_time_s, dt_s)
                }
            },
            Motion::Stopping {
                t0_ns: s0,
                from,
                to,
                dur_s,
            } => {
                let ts = (now_ns - s0) as f64 * 1e-9;
                if ts >= dur_s {
                    motion = Motion::Idle;
                }
                quintic(&from, &to, dur_s, ts)
            }
        };
        last_sp = sp;
        let mut s = backend.step(&sp, dt_s);
        s.commanded = sp.position;
        step += 1;
        report.steps = step;
        lost_steps = s.lost_steps;
        if s.saturated {
            saturations += 1;
        }
        if cfg.keep_samples {
            report.samples.push((now_ns, s));
        }

        // --- publish ---------------------------------------------------------------------
        let header = Header {
            stamp: Time::from_nanos(now_ns),
            frame_id: topics::SENSOR_FRAME.into(),
        };
        let wrench = Wrench {
            force: Vector3 {
                x: s.force[0],
                y: s.force[1],
                z: s.force[2],
            },
            torque: Vector3 {
                x: s.torque[0],
                y: s.torque[1],
                z: s.torque[2],
            },
        };
        wrench_pub.publish(&WrenchStamped {
            header: header.clone(),
            wrench,
        })?;
        if batch.force.is_empty() {
            batch.header.stamp = header.stamp;
            batch.first_index = step - 1;
        }
        batch.force.push(wrench.force);
        batch.torque.push(wrench.torque);
        if batch.force.len() >= cfg.batch {
            batch_pub.publish(&batch)?;
            batch.force.clear();
            batch.torque.clear();
        }
        js_pub.publish(&JointState {
            header: Header {
                stamp: header.stamp,
                frame_id: String::new(),
            },
            name: JOINT_NAMES.iter().map(|s| s.to_string()).collect(),
            position: s.position.to_vec(),
            velocity: s.velocity.to_vec(),
            effort: vec![],
        })?;
        if let Some(p) = clock_pub.as_mut() {
            p.publish(&Clock {
                clock: header.stamp,
            })?;
            last_clock_wall = Instant::now();
        }
        if now_ns >= next_diag_ns {
            next_diag_ns = now_ns + diag_ns;
            diag_pub.publish(&diagnostics(
                now_ns,
                &motion,
                buffer.level_s(now_ns),
                report.underruns,
                lost_steps,
                saturations,
                &last_fault,
                buffer.fault_latched,
            ))?;
        }
    }
    if !batch.force.is_empty() {
        batch_pub.publish(&batch)?;
    }
    Ok(report)
}

fn accept_chunk(
    m: JointTrajectory,
    buffer: &mut LookaheadBuffer,
    motion: &mut Motion,
    report: &mut RigReport,
    keep: bool,
) {
    if *motion == Motion::EStopped {
        report.refused_chunks += 1;
        return;
    }
    if m.points.is_empty() {
        // End of stream: run out the buffer, then come to rest without a fault. After an
        // underrun it acknowledges the fault instead.
        if buffer.fault_latched {
            buffer.fault_latched = false;
        } else {
            buffer.end_of_stream = true;
        }
        report.chunks += 1;
        return;
    }
    if buffer.fault_latched {
        report.refused_chunks += 1;
        return;
    }
    buffer.end_of_stream = false;
    match buffer.insert(&m) {
        Ok(_) => {
            report.chunks += 1;
            if keep {
                report
                    .chunk_arrivals
                    .push((m.header.stamp.as_nanos(), wall_ns()));
            }
            if matches!(*motion, Motion::Idle) {
                *motion = Motion::Tracking;
            }
        }
        Err(_) => report.refused_chunks += 1,
    }
}

#[allow(clippy::too_many_arguments)]
fn handle_services<B: RigBackend>(
    servers: &mut [&mut Box<dyn ServiceServer<TriggerRequest, TriggerResponse>>; 3],
    backend: &mut B,
    motion: &mut Motion,
    buffer: &mut LookaheadBuffer,
    last_sp: &JointSetpoint,
    now_ns: i64,
    cfg: &RigNodeConfig,
    report: &mut RigReport,
) -> Result<(), TransportError> {
    for (k, srv) in servers.iter_mut().enumerate() {
        while let Some((id, _req)) = srv.try_recv_request()? {
            report.service_calls += 1;
            let resp = match k {
                0 => {
                    backend.tare();
                    TriggerResponse {
                        success: true,
                        message: "F/T sensor tared at the current load".into(),
                    }
                }
                1 => {
                    if *motion == Motion::EStopped {
                        TriggerResponse {
                            success: false,
                            message: "emergency-stopped: restart the rig node to recover".into(),
                        }
                    } else {
                        buffer.clear();
                        buffer.fault_latched = false;
                        *motion = Motion::Stopping {
                            t0_ns: now_ns,
                            from: *last_sp,
                            to: cfg.park_pose,
                            dur_s: cfg.stop_time_s,
                        };
                        TriggerResponse {
                            success: true,
                            message: format!("parking in {:.3} s", cfg.stop_time_s),
                        }
                    }
                }
                _ => {
                    buffer.clear();
                    *motion = Motion::EStopped;
                    TriggerResponse {
                        success: true,
                        message: "emergency stop: motion halted, setpoints refused".into(),
                    }
                }
            };
            srv.respond(id, resp)?;
        }
    }
    Ok(())
}

#[allow(clippy::too_many_arguments)]
fn diagnostics(
    now_ns: i64,
    motion: &Motion,
    level_s: f64,
    underruns: u64,
    lost: [i64; 2],
    saturations: u64,
    last_fault: &str,
    fault_latched: bool,
) -> DiagnosticArray {
    let state = match motion {
        Motion::Idle => "idle",
        Motion::Tracking => "tracking",
        Motion::Stopping { .. } => "stopping",
        Motion::EStopped => "emergency_stop",
    };
    let level = if *motion == Motion::EStopped || underruns > 0 {
        DiagnosticStatus::ERROR
    } else if lost != [0, 0] || saturations > 0 {
        DiagnosticStatus::WARN
    } else {
        DiagnosticStatus::OK
    };
    let kv = |k: &str, v: String| KeyValue {
        key: k.into(),
        value: v,
    };
    DiagnosticArray {
        header: Header {
            stamp: Time::from_nanos(now_ns),
            frame_id: String::new(),
        },
        status: vec![DiagnosticStatus {
            level,
            name: "robofly/rig".into(),
            message: if underruns > 0 {
                format!("{underruns} look-ahead underrun(s); last: {last_fault}")
            } else {
                state.into()
            },
            hardware_id: "robofly".into(),
            values: vec![
                kv("state", state.into()),
                kv("buffer_level_s", format!("{level_s:.6}")),
                kv("underruns", underruns.to_string()),
                kv("lost_steps_left", lost[0].to_string()),
                kv("lost_steps_right", lost[1].to_string()),
                kv("saturated_steps", saturations.to_string()),
                kv("last_fault", last_fault.into()),
                kv("fault_latched", fault_latched.to_string()),
            ],
        }],
    }
}

/// Run the simulated rig (`sim_rig` with `rig`, noise seed `seed`) as a node named
/// `/robofly/rig` on the chosen transport until `stop` is set (or `cfg.max_time_s`).
/// For ROS 2, `net` gives the domain and localhost-only mode.
pub fn run_rig_sim(
    kind: crate::transport::TransportKind,
    net: crate::transport::ros2::NetworkConfig,
    cfg: &RigNodeConfig,
    rig: sim_rig::config::RigConfig,
    seed: u64,
    stop: Arc<AtomicBool>,
) -> Result<RigReport, RigError> {
    let mut backend = crate::sim_backend::SimRigBackend::new(rig, seed)?;
    match kind {
        crate::transport::TransportKind::Ros2 => {
            let mut t = crate::transport::ros2::Ros2Transport::create("rig", net)?;
            run_rig(&mut t, &mut backend, cfg, stop)
        }
        crate::transport::TransportKind::Iceoryx2 => {
            let mut t = crate::transport::iox::IoxTransport::create("robofly_rig")?;
            run_rig(&mut t, &mut backend, cfg, stop)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quintic_stop_starts_and_ends_where_it_should() {
        let from = JointSetpoint {
            position: [0.5; JOINTS],
            velocity: [2.0; JOINTS],
            acceleration: [-3.0; JOINTS],
        };
        let to = [0.1; JOINTS];
        let a = quintic(&from, &to, 1.0, 0.0);
        let b = quintic(&from, &to, 1.0, 1.0);
        for j in 0..JOINTS {
            assert!((a.position[j] - 0.5).abs() < 1e-12);
            assert!((a.velocity[j] - 2.0).abs() < 1e-12);
            assert!((a.acceleration[j] + 3.0).abs() < 1e-12);
            assert!((b.position[j] - 0.1).abs() < 1e-12);
            assert!(b.velocity[j].abs() < 1e-9);
            assert!(b.acceleration[j].abs() < 1e-9);
        }
    }

    #[test]
    fn a_latched_underrun_refuses_chunks_until_end_of_stream() {
        let mut b = LookaheadBuffer {
            fault_latched: true,
            ..Default::default()
        };
        let mut motion = Motion::Idle;
        let mut report = RigReport::default();
        let chunk = JointTrajectory {
            header: Header::default(),
            joint_names: JOINT_NAMES.iter().map(|s| s.to_string()).collect(),
            points: vec![JointTrajectoryPoint {
                positions: vec![0.0; 6],
                ..Default::default()
            }],
        };
        accept_chunk(chunk.clone(), &mut b, &mut motion, &mut report, false);
        assert_eq!((report.refused_chunks, motion), (1, Motion::Idle));
        let eos = JointTrajectory {
            points: vec![],
            ..chunk.clone()
        };
        accept_chunk(eos, &mut b, &mut motion, &mut report, false);
        assert!(!b.fault_latched && !b.end_of_stream);
        accept_chunk(chunk, &mut b, &mut motion, &mut report, false);
        assert_eq!((report.refused_chunks, motion), (1, Motion::Tracking));
    }

    #[test]
    fn buffer_interpolates_and_reports_underrun() {
        let mut b = LookaheadBuffer::default();
        let jt = JointTrajectory {
            header: Header {
                stamp: Time::from_nanos(1_000_000),
                frame_id: String::new(),
            },
            joint_names: JOINT_NAMES.iter().map(|s| s.to_string()).collect(),
            points: (0..2)
                .map(|k| JointTrajectoryPoint {
                    positions: vec![k as f64; 6],
                    velocities: vec![],
                    accelerations: vec![],
                    effort: vec![],
                    time_from_start: Duration::from_nanos(k * 1_000_000),
                })
                .collect(),
        };
        assert_eq!(b.insert(&jt).unwrap(), 2);
        assert!((b.level_s(1_000_000) - 0.001).abs() < 1e-12);
        let mid = b.take_at(1_500_000).unwrap();
        assert!((mid.position[3] - 0.5).abs() < 1e-12);
        assert!(b.take_at(2_000_000).is_some());
        assert!(b.take_at(2_000_001).is_none());
        let mut bad = jt.clone();
        bad.joint_names.pop();
        assert!(b.insert(&bad).is_err());
    }
}
