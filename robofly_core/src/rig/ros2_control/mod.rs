//! The simulated rig in the shape of a standard ros2_control stack (`robofly rig --interface
//! ros2-control`): a `joint_trajectory_controller` (the `FollowJointTrajectory` action with
//! ros2_controllers' goal semantics — [`goal`] — its `~/joint_trajectory` topic and
//! `~/controller_state`), a `force_torque_sensor_broadcaster` (`~/wrench`,
//! `geometry_msgs/WrenchStamped`, Reliable) and a `joint_state_broadcaster` (`/joint_states`),
//! over the same simulator as the native rig node. It runs in real time on the wall clock
//! (UNIX time stamps, one update per sensor sample), never lock-step: a controller written
//! for the hardware sees the simulator exactly as it would see the rig.

pub mod goal;

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration as StdDuration, Instant};

use robofly_io::joint::{JOINTS, JointSetpoint};
use robofly_io::transport::ros2::{NetworkConfig, Ros2Transport};
use robofly_io::transport::ros2_control::{
    ControlNames, FjtServer, GoalId, GoalStatusEnum, RmwRequestId, StatePublisher, goal_key,
    state_qos, unix_ns,
};
use robofly_io::transport::{Publisher, ServiceServer, Subscriber, Transport};
use robofly_io::wire::{
    FollowJointTrajectoryFeedback, FollowJointTrajectoryResult, Header, JOINT_NAMES, JointState,
    JointTrajectory, JointTrajectoryControllerState, JointTrajectoryPoint, Time, TriggerRequest,
    TriggerResponse, Vector3, Wrench, WrenchStamped,
};

use super::{RigBackend, RigError};
use goal::{Execution, Tolerances, Verdict};

/// Configuration of the ros2_control-shaped rig.
#[derive(Debug, Clone)]
pub struct ControlRigConfig {
    /// Interface names.
    pub names: ControlNames,
    /// Node name (in `names.namespace`, or `/` at the root).
    pub node_name: String,
    /// Update and sensor rate (Hz); the rig's sensor rate.
    pub rate_hz: f64,
    /// Frame of the wrench (`header.frame_id`), the F/T sensor link of the URDF.
    pub frame_id: String,
    /// Pose held at start (rad).
    pub park_pose: [f64; JOINTS],
    /// The controller's default tolerances (its `constraints` parameters).
    pub tolerances: Tolerances,
    /// Feedback and controller-state period (s); ros2_controllers' `action_monitor_rate`
    /// default is 20 Hz.
    pub feedback_period_s: f64,
    /// Stop after this much wall time (s); `None`: until stopped.
    pub max_time_s: Option<f64>,
}

impl Default for ControlRigConfig {
    fn default() -> Self {
        ControlRigConfig {
            names: ControlNames::default(),
            node_name: "robofly_rig".into(),
            rate_hz: 1000.0,
            frame_id: "ft_sensor".into(),
            park_pose: super::RigNodeConfig::default().park_pose,
            tolerances: Tolerances::default(),
            feedback_period_s: 0.05,
            max_time_s: None,
        }
    }
}

/// What the ros2_control-shaped rig did.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct ControlRigReport {
    /// Updates (sensor samples) taken.
    pub steps: u64,
    /// Updates taken more than one period late (the process did not keep up with the wall
    /// clock; their stamps are still on the grid).
    pub late_steps: u64,
    /// Goals accepted / rejected.
    pub goals_accepted: u64,
    /// Goals rejected (with the reason logged).
    pub goals_rejected: u64,
    /// Goals that succeeded.
    pub goals_succeeded: u64,
    /// Goals aborted (path or goal tolerance).
    pub goals_aborted: u64,
    /// Goals canceled (by request or preempted).
    pub goals_canceled: u64,
    /// Trajectories from the `~/joint_trajectory` topic executed.
    pub topic_trajectories: u64,
    /// Tare requests answered.
    pub tares: u64,
}

/// A goal the server knows.
struct Known {
    id: GoalId,
    accepted: Time,
    status: GoalStatusEnum,
    result: Option<FollowJointTrajectoryResult>,
}

struct Endpoints {
    wrench: Box<dyn Publisher<WrenchStamped>>,
    joints: Box<dyn Publisher<JointState>>,
    topic: Box<dyn Subscriber<JointTrajectory>>,
    tare: Option<Box<dyn ServiceServer<TriggerRequest, TriggerResponse>>>,
    state: StatePublisher,
    action: FjtServer,
}

/// The goal bookkeeping of the action server.
#[derive(Default)]
struct Goals {
    known: BTreeMap<[u8; 16], Known>,
    /// Result requests waiting for their goal to end.
    waiting: Vec<(RmwRequestId, [u8; 16])>,
    /// The goal being executed (none: a topic trajectory or holding).
    active: Option<[u8; 16]>,
}

impl Goals {
    fn end(
        &mut self,
        key: [u8; 16],
        status: GoalStatusEnum,
        code: i32,
        msg: String,
        rep: &mut ControlRigReport,
    ) {
        if let Some(k) = self.known.get_mut(&key) {
            k.status = status;
            k.result = Some(FollowJointTrajectoryResult {
                error_code: code,
                error_string: msg,
            });
            match status {
                GoalStatusEnum::Succeeded => rep.goals_succeeded += 1,
                GoalStatusEnum::Aborted => rep.goals_aborted += 1,
                _ => rep.goals_canceled += 1,
            }
        }
        if self.active == Some(key) {
            self.active = None;
        }
    }

    fn statuses(&self) -> Vec<(GoalId, Time, GoalStatusEnum)> {
        self.known
            .values()
            .map(|k| (k.id, k.accepted, k.status))
            .collect()
    }
}

/// The rig's state between updates.
struct Loop<'a, B: RigBackend> {
    cfg: &'a ControlRigConfig,
    backend: &'a mut B,
    io: Endpoints,
    goals: Goals,
    exec: Option<Execution>,
    /// The setpoint of the last update.
    commanded: JointSetpoint,
    /// The measurement of the last update.
    actual: JointSetpoint,
    report: ControlRigReport,
    names: Vec<String>,
}

fn point(sp: &JointSetpoint) -> JointTrajectoryPoint {
    JointTrajectoryPoint {
        positions: sp.position.to_vec(),
        velocities: sp.velocity.to_vec(),
        accelerations: sp.acceleration.to_vec(),
        effort: vec![],
        time_from_start: Default::default(),
    }
}

fn diff(a: &JointSetpoint, b: &JointSetpoint) -> JointSetpoint {
    JointSetpoint {
        position: std::array::from_fn(|j| a.position[j] - b.position[j]),
        velocity: std::array::from_fn(|j| a.velocity[j] - b.velocity[j]),
        acceleration: std::array::from_fn(|j| a.acceleration[j] - b.acceleration[j]),
    }
}

impl<B: RigBackend> Loop<'_, B> {
    /// One update at rig time `t_ns`: the setpoint, the step, the publications.
    fn update(&mut self, t_ns: i64, dt_s: f64) -> Result<(), RigError> {
        let sp = match &self.exec {
            Some(ex) => ex.sample(t_ns),
            None => goal::hold(&self.commanded),
        };
        let s = self.backend.step(&sp, dt_s);
        self.commanded = sp;
        self.actual = JointSetpoint {
            position: s.position,
            velocity: s.velocity,
            acceleration: [0.0; JOINTS],
        };
        let header = Header {
            stamp: Time::from_nanos(t_ns),
            frame_id: self.cfg.frame_id.clone(),
        };
        let v = |a: [f64; 3]| Vector3 {
            x: a[0],
            y: a[1],
            z: a[2],
        };
        self.io.wrench.publish(&WrenchStamped {
            header: header.clone(),
            wrench: Wrench {
                force: v(s.force),
                torque: v(s.torque),
            },
        })?;
        self.io.joints.publish(&JointState {
            header: Header {
                frame_id: String::new(),
                ..header
            },
            name: self.names.clone(),
            position: s.position.to_vec(),
            velocity: s.velocity.to_vec(),
            effort: vec![],
        })?;
        if let Some(ex) = &self.exec {
            match ex.judge(t_ns, &sp, &self.actual) {
                Verdict::Running => {}
                v => {
                    let hold_at = match &v {
                        Verdict::Succeeded => sp,
                        _ => goal::hold(&self.actual),
                    };
                    if let Some(key) = self.goals.active {
                        let (status, code, msg) = match v {
                            Verdict::Aborted(c, m) => (GoalStatusEnum::Aborted, c, m),
                            _ => (GoalStatusEnum::Succeeded, 0, String::new()),
                        };
                        if status == GoalStatusEnum::Aborted {
                            tracing::warn!("goal aborted: {msg}");
                        }
                        self.goals.end(key, status, code, msg, &mut self.report);
                        self.publish_statuses()?;
                    }
                    self.exec = None;
                    self.commanded = goal::hold(&hold_at);
                }
            }
        }
        Ok(())
    }

    fn publish_statuses(&mut self) -> Result<(), RigError> {
        let s = self.goals.statuses();
        self.io.action.statuses(&s)?;
        Ok(())
    }

    /// Preempt what runs (a new goal or topic trajectory arrived, or a cancel).
    fn preempt(&mut self, why: &str) {
        if let Some(key) = self.goals.active {
            self.goals.end(
                key,
                GoalStatusEnum::Canceled,
                FollowJointTrajectoryResult::SUCCESSFUL,
                why.into(),
                &mut self.report,
            );
        }
        self.exec = None;
        self.commanded = goal::hold(&self.commanded);
    }

    /// Serve goals, cancels, result requests, topic trajectories and tares.
    fn serve(&mut self, now_ns: i64) -> Result<(), RigError> {
        let mut changed = false;
        while let Some(g) = self.io.action.try_goal()? {
            match goal::accept(
                &g.goal.trajectory,
                Some(&g.goal),
                &self.cfg.tolerances,
                now_ns,
                &self.commanded,
            ) {
                Ok(ex) => {
                    self.preempt("Current goal cancelled due to new incoming action.");
                    let key = goal_key(&g.id);
                    self.goals.known.insert(
                        key,
                        Known {
                            id: g.id,
                            accepted: Time::from_nanos(now_ns),
                            status: GoalStatusEnum::Executing,
                            result: None,
                        },
                    );
                    self.goals.active = Some(key);
                    self.exec = Some(ex);
                    self.report.goals_accepted += 1;
                    self.io
                        .action
                        .answer_goal(g.request, true, Time::from_nanos(now_ns))?;
                }
                Err((code, why)) => {
                    tracing::warn!(code, "goal rejected: {why}");
                    self.report.goals_rejected += 1;
                    self.io
                        .action
                        .answer_goal(g.request, false, Time::from_nanos(now_ns))?;
                }
            }
            changed = true;
        }
        while let Some((req, id, stamp)) = self.io.action.try_cancel()? {
            let all = id == [0u8; 16];
            let by_time = stamp.as_nanos() != 0;
            let hit = self.goals.active.filter(|k| {
                let accepted = self.goals.known.get(k).map_or(0, |g| g.accepted.as_nanos());
                all && !by_time || *k == id || (by_time && accepted <= stamp.as_nanos())
            });
            match hit {
                Some(key) => {
                    let info = self.goals.known.get(&key).map(|g| (g.id, g.accepted));
                    self.preempt("canceled");
                    let canceling: Vec<(GoalId, Time)> = info.into_iter().collect();
                    self.io.action.answer_cancel(req, &canceling, true)?;
                }
                None => {
                    let known = self.goals.known.contains_key(&id);
                    self.io.action.answer_cancel(req, &[], known)?;
                }
            }
            changed = true;
        }
        while let Some((req, id)) = self.io.action.try_result_request()? {
            self.goals.waiting.push((req, goal_key(&id)));
        }
        let mut still = Vec::new();
        for (req, key) in std::mem::take(&mut self.goals.waiting) {
            match self.goals.known.get(&key) {
                Some(Known {
                    result: Some(r),
                    status,
                    ..
                }) => self.io.action.send_result(req, *status, r.clone())?,
                Some(_) => still.push((req, key)),
                None => self.io.action.send_result(
                    req,
                    GoalStatusEnum::Unknown,
                    FollowJointTrajectoryResult {
                        error_code: FollowJointTrajectoryResult::INVALID_GOAL,
                        error_string: "unknown goal".into(),
                    },
                )?,
            }
        }
        self.goals.waiting = still;
        while let Some(jt) = self.io.topic.try_recv()? {
            if jt.points.is_empty() {
                // An empty trajectory stops the motion where it is.
                self.preempt("stopped by an empty trajectory");
                continue;
            }
            match goal::accept(&jt, None, &self.cfg.tolerances, now_ns, &self.commanded) {
                Ok(ex) => {
                    self.preempt("Current goal cancelled by a trajectory on the topic.");
                    self.exec = Some(ex);
                    self.report.topic_trajectories += 1;
                }
                Err((_, why)) => tracing::warn!("trajectory on the topic ignored: {why}"),
            }
            changed = true;
        }
        if let Some(srv) = self.io.tare.as_mut() {
            while let Some((id, _)) = srv.try_recv_request()? {
                self.backend.tare();
                self.report.tares += 1;
                srv.respond(
                    id,
                    TriggerResponse {
                        success: true,
                        message: "zeroed at the current load".into(),
                    },
                )?;
            }
        }
        if changed {
            self.publish_statuses()?;
        }
        Ok(())
    }

    /// Feedback of the active goal and the controller state.
    fn monitor(&mut self, t_ns: i64) -> Result<(), RigError> {
        let header = Header {
            stamp: Time::from_nanos(t_ns),
            frame_id: String::new(),
        };
        let (r, f) = (point(&self.commanded), point(&self.actual));
        let e = point(&diff(&self.commanded, &self.actual));
        self.io.state.publish(&JointTrajectoryControllerState {
            header: header.clone(),
            joint_names: self.names.clone(),
            reference: r.clone(),
            feedback: f.clone(),
            error: e.clone(),
            output: r.clone(),
            desired: r.clone(),
            actual: f.clone(),
            ..Default::default()
        })?;
        if let Some(k) = self.goals.active.and_then(|k| self.goals.known.get(&k)) {
            let id = k.id;
            self.io.action.feedback(
                id,
                FollowJointTrajectoryFeedback {
                    header,
                    joint_names: self.names.clone(),
                    desired: r,
                    actual: f,
                    error: e,
                    ..Default::default()
                },
            )?;
        }
        Ok(())
    }
}

/// Run the ros2_control-shaped simulated rig on `backend` until `stop` (or
/// `cfg.max_time_s`); `ready` is told once every endpoint exists.
pub fn run_control_rig<B: RigBackend>(
    net: NetworkConfig,
    security: Option<&robofly_io::security::SecurityConfig>,
    cfg: &ControlRigConfig,
    backend: &mut B,
    stop: &AtomicBool,
    ready: Option<std::sync::mpsc::Sender<()>>,
) -> Result<ControlRigReport, RigError> {
    if !(cfg.rate_hz >= 10.0 && cfg.rate_hz <= 10_000.0) {
        return Err(RigError::Config {
            key: "rate_hz",
            value: cfg.rate_hz,
            reason: "must be in [10, 10000] Hz",
        });
    }
    cfg.names.check()?;
    let ns = if cfg.names.namespace.is_empty() {
        "/"
    } else {
        cfg.names.namespace.as_str()
    };
    let mut t = Ros2Transport::create_in(ns, &cfg.node_name, net, security)?;
    let io = Endpoints {
        wrench: t.publisher(&cfg.names.wrench(), state_qos())?,
        joints: t.publisher(&cfg.names.joint_states(), state_qos())?,
        topic: t.subscriber(
            &cfg.names.joint_trajectory(),
            robofly_io::transport::Qos::reliable(10),
        )?,
        tare: if cfg.names.tare_service.is_empty() {
            None
        } else {
            Some(t.service_server(&cfg.names.tare_service, robofly_io::topics::TRIGGER)?)
        },
        state: t.controller_state_publisher(&cfg.names.controller_state())?,
        action: t.fjt_server(&cfg.names.action())?,
    };
    let park = JointSetpoint {
        position: cfg.park_pose,
        ..JointSetpoint::default()
    };
    let mut lp = Loop {
        cfg,
        backend,
        io,
        goals: Goals::default(),
        exec: None,
        commanded: park,
        actual: park,
        report: ControlRigReport::default(),
        names: JOINT_NAMES.iter().map(|s| s.to_string()).collect(),
    };
    if let Some(tx) = ready {
        let _ = tx.send(());
    }
    let dt_ns = (1e9 / cfg.rate_hz).round() as i64;
    let dt_s = dt_ns as f64 * 1e-9;
    let serve_every = (0.005 / dt_s).ceil().max(1.0) as u64;
    let monitor_every = (cfg.feedback_period_s / dt_s).round().max(1.0) as u64;
    let t0 = Instant::now();
    let start_ns = (unix_ns() / dt_ns + 1) * dt_ns;
    let max_steps = cfg.max_time_s.map(|s| (s / dt_s) as u64);
    let mut k: u64 = 0;
    while !stop.load(Ordering::Relaxed) && max_steps.is_none_or(|m| k < m) {
        let due = t0 + StdDuration::from_nanos(k * dt_ns as u64);
        let now = Instant::now();
        if now < due {
            let wait = due - now;
            if wait > StdDuration::from_micros(300) {
                std::thread::sleep(wait - StdDuration::from_micros(200));
            } else {
                std::thread::yield_now();
            }
            continue;
        }
        if now - due > StdDuration::from_nanos(dt_ns as u64) {
            lp.report.late_steps += 1;
        }
        let t_ns = start_ns + k as i64 * dt_ns;
        if k % serve_every == 0 {
            lp.serve(t_ns)?;
        }
        lp.update(t_ns, dt_s)?;
        if k % monitor_every == 0 {
            lp.monitor(t_ns)?;
        }
        k += 1;
        lp.report.steps = k;
    }
    Ok(lp.report)
}
