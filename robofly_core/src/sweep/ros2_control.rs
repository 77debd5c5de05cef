//! A sweep against a standard ros2_control rig (`robofly sweep --rig ros2-control`): each
//! condition's planned joint trajectory goes to the `joint_trajectory_controller` as one
//! `FollowJointTrajectory` goal (or on its `~/joint_trajectory` topic), the loads come from
//! the `force_torque_sensor_broadcaster`'s `WrenchStamped`, the joints from `/joint_states`.
//! Real time only: the goal is stamped a lead ahead of the newest sample's stamp (rig
//! clock), windows follow the samples' header stamps, and before each condition the sensor
//! is zeroed at rest in the park pose — by its tare service where the rig has one,
//! otherwise by subtracting the mean of the samples measured there (what the seed's
//! operators did).
//!
//! The recording holds what the analysis reads of any rig: the goal's points as
//! `JointTrajectory` chunks, the samples repacked into `WrenchBatch` (tared) and
//! `JointStateBatch` runs of consecutive stamps, the zero as the rig's tare report on
//! `/diagnostics`. Latency (receipt − stamp) and clock offset (rig − controller, from the
//! goals' round trips) are measured and written to `ros2_control.toml` in the run folder.

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration as StdDuration, Instant};

use anyhow::Context as _;
use serde::{Deserialize, Serialize};

use robofly_io::joint::JOINTS;
use robofly_io::record::BagWriter;
use robofly_io::topics::Topics;
use robofly_io::transport::ros2::{NetworkConfig, Ros2Transport};
use robofly_io::transport::ros2_control::{ControlNames, FjtClient, GoalStatusEnum, unix_ns};
use robofly_io::transport::{Publisher, Qos, ServiceClient, Subscriber, Transport};
use robofly_io::wire::*;

use super::plan::SweepPlan;
use super::records::ConditionRecord;
use super::run::{ConditionDone, Execution};
use crate::controller::{PlannedPoint, RigMotorMap};

/// A batch of joint states: first stamp (ns), first index, (position, velocity) per state.
type JointBatch = (i64, u64, Vec<([f32; JOINTS], [f32; JOINTS])>);

/// The sweep section `[ros2_control]`: the rig's names (defaults as ros2_controllers name
/// them) and how the sweep drives it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Ros2ControlSettings {
    /// Namespace of the controller manager (`""`: the root).
    pub namespace: String,
    /// The `joint_trajectory_controller`'s name.
    pub trajectory_controller: String,
    /// The `force_torque_sensor_broadcaster`'s name.
    pub ft_broadcaster: String,
    /// The joint states, relative to the namespace.
    pub joint_states: String,
    /// A `std_srvs/srv/Trigger` that zeroes the sensor (absolute); empty: the sweep measures
    /// the zero at rest in the park pose.
    pub tare_service: String,
    /// Send the trajectories on `~/joint_trajectory` instead of the action (no result, no
    /// tolerances; the end is known from the samples only).
    pub use_topic: bool,
    /// Rest in the park pose before the zero of each condition (s).
    pub settle_s: f64,
    /// Samples averaged for the zero (s).
    pub zero_s: f64,
    /// How far ahead of the newest sample's stamp a goal is stamped (s).
    pub goal_lead_s: f64,
    /// Path tolerance of every joint (rad); 0: the controller's own.
    pub path_tolerance_rad: f64,
    /// Goal tolerance of every joint (rad); 0: the controller's own.
    pub goal_tolerance_rad: f64,
    /// Time after the last point the goal may still be reached (s); 0: the controller's own.
    pub goal_time_tolerance_s: f64,
    /// How long the rig may show no new sample before the sweep fails (s).
    pub rig_timeout_s: f64,
}

impl Default for Ros2ControlSettings {
    fn default() -> Self {
        let n = ControlNames::default();
        Ros2ControlSettings {
            namespace: n.namespace,
            trajectory_controller: n.trajectory_controller,
            ft_broadcaster: n.ft_broadcaster,
            joint_states: n.joint_states,
            tare_service: n.tare_service,
            use_topic: false,
            settle_s: 1.0,
            zero_s: 0.5,
            goal_lead_s: 0.5,
            path_tolerance_rad: 0.0,
            goal_tolerance_rad: 0.0,
            goal_time_tolerance_s: 0.0,
            rig_timeout_s: 20.0,
        }
    }
}

impl Ros2ControlSettings {
    /// The interface names.
    pub fn names(&self) -> ControlNames {
        ControlNames {
            namespace: self.namespace.clone(),
            trajectory_controller: self.trajectory_controller.clone(),
            ft_broadcaster: self.ft_broadcaster.clone(),
            joint_states: self.joint_states.clone(),
            tare_service: self.tare_service.clone(),
        }
    }

    /// Every value in range, or the key named.
    pub fn check(&self) -> Result<(), String> {
        self.names()
            .check()
            .map_err(|e| format!("[ros2_control]: {e}"))?;
        for (key, v, lo, hi) in [
            ("settle_s", self.settle_s, 0.0, 600.0),
            ("zero_s", self.zero_s, 0.01, 600.0),
            ("goal_lead_s", self.goal_lead_s, 0.05, 60.0),
            ("path_tolerance_rad", self.path_tolerance_rad, 0.0, 10.0),
            ("goal_tolerance_rad", self.goal_tolerance_rad, 0.0, 10.0),
            (
                "goal_time_tolerance_s",
                self.goal_time_tolerance_s,
                0.0,
                600.0,
            ),
            ("rig_timeout_s", self.rig_timeout_s, 0.1, 3600.0),
        ] {
            if !(v.is_finite() && v >= lo && v <= hi) {
                return Err(format!(
                    "[ros2_control] {key} = {v} must be in [{lo}, {hi}]"
                ));
            }
        }
        Ok(())
    }
}

/// What the run measured of the rig's timing (written to `ros2_control.toml`).
#[derive(Debug, Clone, Default, Serialize)]
pub struct Timing {
    /// Rig clock − controller clock (ms), from the goal round trip with the shortest RTT.
    pub clock_offset_ms: f64,
    /// That round trip (ms): the offset's uncertainty is half of it.
    pub offset_rtt_ms: f64,
    /// Receipt − stamp − offset of the wrench samples (ms): median, 99th percentile, max.
    pub latency_p50_ms: f64,
    /// 99th percentile.
    pub latency_p99_ms: f64,
    /// Largest.
    pub latency_max_ms: f64,
    /// Wrench samples received.
    pub wrench_samples: u64,
    /// Joint states received.
    pub joint_states: u64,
    /// Places where consecutive wrench stamps were not one sensor period apart (a lost sample
    /// or a late clock): each starts a new batch in the recording.
    pub wrench_gaps: u64,
    /// The same for joint states.
    pub joint_gaps: u64,
    /// Per condition: the zero subtracted (N, N·m) and how it was taken.
    pub zeros: BTreeMap<String, String>,
}

/// Consecutive stamps of one stream, repacked into a batch for the recording.
struct Packer<T> {
    period_ns: i64,
    first_ns: i64,
    next_ns: i64,
    index: u64,
    items: Vec<T>,
    gaps: u64,
}

impl<T> Packer<T> {
    fn new(period_ns: i64) -> Self {
        Packer {
            period_ns,
            first_ns: 0,
            next_ns: i64::MIN,
            index: 0,
            items: Vec::new(),
            gaps: 0,
        }
    }
    /// Add a sample at `t_ns`; returns the batch to write first when `t_ns` does not continue
    /// the current run or the batch is full.
    fn push(&mut self, t_ns: i64, item: T) -> Option<(i64, u64, Vec<T>)> {
        let mut out = None;
        let continues = t_ns
            .checked_sub(self.next_ns)
            .is_some_and(|d| d.abs() <= self.period_ns / 2);
        if !self.items.is_empty() && (!continues || self.items.len() >= 100) {
            if !continues {
                self.gaps += 1;
            }
            out = self.take();
        }
        if self.items.is_empty() {
            self.first_ns = t_ns;
        }
        self.items.push(item);
        self.next_ns = t_ns + self.period_ns;
        out
    }
    fn take(&mut self) -> Option<(i64, u64, Vec<T>)> {
        if self.items.is_empty() {
            return None;
        }
        let items = std::mem::take(&mut self.items);
        let first = self.index;
        self.index += items.len() as u64;
        Some((self.first_ns, first, items))
    }
}

struct Io {
    action: Option<FjtClient>,
    topic: Option<Box<dyn Publisher<JointTrajectory>>>,
    tare: Option<Box<dyn ServiceClient<TriggerRequest, TriggerResponse>>>,
    wrench: Box<dyn Subscriber<WrenchStamped>>,
    joints: Box<dyn Subscriber<JointState>>,
}

/// The receiving side: samples into the bag, the zero, the timing.
struct Rx<'a> {
    bag: &'a mut BagWriter,
    topics: &'a Topics,
    frame: String,
    wrench: Packer<[f64; 6]>,
    joints: Packer<([f32; JOINTS], [f32; JOINTS])>,
    /// The zero in force (subtracted before recording).
    zero: [f64; 6],
    /// Raw samples since `collect_from` (for a zero), with the joint positions.
    collect_from: Option<i64>,
    collected: Vec<[f64; 6]>,
    collected_pose: Vec<[f64; JOINTS]>,
    newest_wrench: i64,
    newest_joint: i64,
    latency_ns: Vec<i64>,
    timing: Timing,
}

fn vec6(w: &Wrench) -> [f64; 6] {
    [
        w.force.x, w.force.y, w.force.z, w.torque.x, w.torque.y, w.torque.z,
    ]
}

fn joint_order(names: &[String]) -> Option<[usize; JOINTS]> {
    let mut idx = [0usize; JOINTS];
    for (j, n) in JOINT_NAMES.iter().enumerate() {
        idx[j] = names.iter().position(|m| m == n)?;
    }
    Some(idx)
}

impl Rx<'_> {
    fn write_wrench(&mut self, batch: Option<(i64, u64, Vec<[f64; 6]>)>) -> anyhow::Result<()> {
        let Some((t0, first, items)) = batch else {
            return Ok(());
        };
        let v = |a: &[f64; 6], o: usize| Vector3 {
            x: a[o],
            y: a[o + 1],
            z: a[o + 2],
        };
        let b = WrenchBatch {
            header: Header {
                stamp: Time::from_nanos(t0),
                frame_id: self.frame.clone(),
            },
            sample_period_ns: self.wrench.period_ns as u32,
            first_index: first,
            force: items.iter().map(|a| v(a, 0)).collect(),
            torque: items.iter().map(|a| v(a, 3)).collect(),
            ..WrenchBatch::default()
        };
        self.bag
            .write(&self.topics.wrench_batch, t0.max(0) as u64, &b)?;
        Ok(())
    }

    fn write_joints(&mut self, batch: Option<JointBatch>) -> anyhow::Result<()> {
        let Some((t0, first, items)) = batch else {
            return Ok(());
        };
        let b = JointStateBatch {
            header: Header {
                stamp: Time::from_nanos(t0),
                frame_id: String::new(),
            },
            sample_period_ns: self.joints.period_ns as u32,
            first_index: first,
            name: JOINT_NAMES.iter().map(|s| s.to_string()).collect(),
            position: items.iter().flat_map(|(p, _)| *p).collect(),
            velocity: items.iter().flat_map(|(_, v)| *v).collect(),
        };
        self.bag
            .write(&self.topics.joint_state_batch, t0.max(0) as u64, &b)?;
        Ok(())
    }

    /// Drain both subscribers (waiting up to 1 ms for the first wrench sample).
    fn pump(&mut self, io: &mut Io, offset_ns: i64) -> anyhow::Result<bool> {
        let mut got = false;
        let mut item = io.wrench.recv_timeout(StdDuration::from_millis(1))?;
        while let Some(m) = item.take() {
            got = true;
            let t = m.header.stamp.as_nanos();
            let raw = vec6(&m.wrench);
            self.latency_ns.push(unix_ns() - t + offset_ns);
            self.timing.wrench_samples += 1;
            self.newest_wrench = self.newest_wrench.max(t);
            if self.frame.is_empty() {
                self.frame = m.header.frame_id.clone();
            }
            if self.collect_from.is_some_and(|f| t >= f) {
                self.collected.push(raw);
            }
            let tared: [f64; 6] = std::array::from_fn(|i| raw[i] - self.zero[i]);
            let b = self.wrench.push(t, tared);
            self.write_wrench(b)?;
            item = io.wrench.try_recv()?;
        }
        while let Some(m) = io.joints.try_recv()? {
            got = true;
            let Some(idx) = joint_order(&m.name) else {
                anyhow::bail!(
                    "joint state with names {:?}: not the rig's joints {JOINT_NAMES:?}",
                    m.name
                );
            };
            let t = m.header.stamp.as_nanos();
            let get = |v: &[f64], j: usize| v.get(idx[j]).copied().unwrap_or(f64::NAN);
            let p: [f64; JOINTS] = std::array::from_fn(|j| get(&m.position, j));
            let v: [f64; JOINTS] = std::array::from_fn(|j| get(&m.velocity, j));
            self.timing.joint_states += 1;
            self.newest_joint = self.newest_joint.max(t);
            if self.collect_from.is_some_and(|f| t >= f) {
                self.collected_pose.push(p);
            }
            let b = self
                .joints
                .push(t, (p.map(|x| x as f32), v.map(|x| x as f32)));
            self.write_joints(b)?;
        }
        Ok(got)
    }

    fn flush(&mut self) -> anyhow::Result<()> {
        let b = self.wrench.take();
        self.write_wrench(b)?;
        let b = self.joints.take();
        self.write_joints(b)
    }
}

/// What the run needs of its [`super::SweepRun`].
pub(super) struct Job<'a> {
    pub plan: &'a SweepPlan,
    pub bag: &'a mut BagWriter,
    pub topics: &'a Topics,
    pub out_dir: &'a Path,
    pub pending: &'a [usize],
    pub on_condition: &'a mut dyn FnMut(&ConditionDone),
    pub park: [f64; JOINTS],
}

/// Run the pending conditions against the ros2_control rig; never returns early without
/// bringing the wings to rest (a canceled goal holds them where they are).
pub(super) fn execute(
    job: Job<'_>,
    settings: &Ros2ControlSettings,
    net: NetworkConfig,
    stop: &AtomicBool,
) -> Execution {
    let mut ex = Execution::default();
    if let Err(e) = drive(job, settings, net, stop, &mut ex) {
        let interrupted = e.chain().any(|c| c.to_string() == "interrupted");
        ex.interrupted = interrupted;
        if !interrupted {
            ex.error = Some(format!("{e:#}"));
        }
    }
    ex
}

fn connect(t: &mut Ros2Transport, s: &Ros2ControlSettings) -> anyhow::Result<Io> {
    let n = s.names();
    let mut io = Io {
        action: if s.use_topic {
            None
        } else {
            Some(t.fjt_client(&n.action())?)
        },
        topic: if s.use_topic {
            Some(t.publisher(&n.joint_trajectory(), Qos::reliable(10))?)
        } else {
            None
        },
        tare: if n.tare_service.is_empty() {
            None
        } else {
            Some(t.service_client(&n.tare_service, robofly_io::topics::TRIGGER)?)
        },
        wrench: t.subscriber(&n.wrench(), Qos::reliable(10_000))?,
        joints: t.subscriber(&n.joint_states(), Qos::reliable(10_000))?,
    };
    let timeout = StdDuration::from_secs_f64(s.rig_timeout_s.max(20.0));
    let deadline = Instant::now() + timeout;
    let wait = |what: &str, ok: &dyn Fn(&Io) -> bool, io: &Io| -> anyhow::Result<()> {
        while !ok(io) {
            anyhow::ensure!(
                Instant::now() < deadline,
                "no ros2_control rig: {what} did not match within {timeout:?}; is the rig running (same domain, names as in [ros2_control])?"
            );
            std::thread::sleep(StdDuration::from_millis(5));
        }
        Ok(())
    };
    wait(
        &format!("the wrench ({})", n.wrench()),
        &|io| io.wrench.matched() > 0,
        &io,
    )?;
    wait(
        &format!("the joint states ({})", n.joint_states()),
        &|io| io.joints.matched() > 0,
        &io,
    )?;
    if let Some(p) = &io.topic {
        let _ = p;
        wait(
            &format!("the trajectory topic ({})", n.joint_trajectory()),
            &|io| io.topic.as_ref().is_some_and(|p| p.matched() > 0),
            &io,
        )?;
    }
    if let Some(a) = &io.action {
        anyhow::ensure!(
            a.wait_ready(deadline.saturating_duration_since(Instant::now())),
            "no ros2_control rig: the action {} is not served",
            n.action()
        );
    }
    if let Some(c) = io.tare.as_mut() {
        anyhow::ensure!(
            c.wait_ready(deadline.saturating_duration_since(Instant::now())),
            "the tare service {} is not served",
            n.tare_service
        );
    }
    Ok(io)
}

fn trajectory(points: &[PlannedPoint], start_ns: i64, dt_ns: i64) -> JointTrajectory {
    JointTrajectory {
        header: Header {
            stamp: Time::from_nanos(start_ns),
            frame_id: String::new(),
        },
        joint_names: JOINT_NAMES.iter().map(|s| s.to_string()).collect(),
        points: points
            .iter()
            .enumerate()
            .map(|(k, (sp, _, _))| JointTrajectoryPoint {
                positions: sp.position.to_vec(),
                velocities: sp.velocity.to_vec(),
                accelerations: sp.acceleration.to_vec(),
                effort: vec![],
                time_from_start: Duration::from_nanos(k as i64 * dt_ns),
            })
            .collect(),
    }
}

fn tolerances(v: f64, f: impl Fn(f64) -> JointTolerance) -> Vec<JointTolerance> {
    if v > 0.0 {
        JOINT_NAMES
            .iter()
            .map(|n| JointTolerance {
                name: n.to_string(),
                ..f(v)
            })
            .collect()
    } else {
        Vec::new()
    }
}

/// One goal (or topic trajectory) run to its end; returns (start, end) rig time (ns).
struct Goal<'a> {
    s: &'a Ros2ControlSettings,
    stop: &'a AtomicBool,
    offset_ns: i64,
    best_rtt_ns: i64,
}

impl Goal<'_> {
    /// Take what has arrived; fail when nothing has for `timeout` since `last`.
    fn pump_within(
        &self,
        rx: &mut Rx,
        io: &mut Io,
        last: &mut Instant,
        timeout: StdDuration,
    ) -> anyhow::Result<()> {
        if rx.pump(io, self.offset_ns)? {
            *last = Instant::now();
        } else {
            anyhow::ensure!(
                last.elapsed() < timeout,
                "the rig published no sample for {timeout:?} (newest at {:.3} s)",
                rx.newest_wrench as f64 * 1e-9
            );
        }
        Ok(())
    }

    fn wait_samples(
        &self,
        rx: &mut Rx,
        io: &mut Io,
        until: &dyn Fn(&Rx) -> bool,
    ) -> anyhow::Result<()> {
        let timeout = StdDuration::from_secs_f64(self.s.rig_timeout_s);
        let mut last = Instant::now();
        while !until(rx) {
            anyhow::ensure!(!self.stop.load(Ordering::Relaxed), "interrupted");
            self.pump_within(rx, io, &mut last, timeout)?;
        }
        Ok(())
    }

    fn run(
        &mut self,
        rx: &mut Rx,
        io: &mut Io,
        points: &[PlannedPoint],
        dt_ns: i64,
        chunk_topic: Option<&str>,
    ) -> anyhow::Result<(i64, i64)> {
        // A first sample fixes the rig's clock.
        self.wait_samples(rx, io, &|rx| {
            rx.newest_wrench > i64::MIN && rx.newest_joint > i64::MIN
        })?;
        let lead = (self.s.goal_lead_s * 1e9) as i64;
        let start_ns = (rx.newest_wrench + lead).div_euclid(dt_ns) * dt_ns;
        let end_ns = start_ns + (points.len() as i64 - 1) * dt_ns;
        let jt = trajectory(points, start_ns, dt_ns);
        if let Some(topic) = chunk_topic {
            // The setpoints as the analysis reads them: chunks of the goal.
            for (c, part) in jt
                .points
                .chunks(crate::controller::stream::LOCK_STEP_CHUNK)
                .enumerate()
            {
                let t0 = start_ns + (c * crate::controller::stream::LOCK_STEP_CHUNK) as i64 * dt_ns;
                let base = part[0].time_from_start.as_nanos();
                let chunk = JointTrajectory {
                    header: Header {
                        stamp: Time::from_nanos(t0),
                        frame_id: String::new(),
                    },
                    joint_names: jt.joint_names.clone(),
                    points: part
                        .iter()
                        .map(|p| JointTrajectoryPoint {
                            time_from_start: Duration::from_nanos(
                                p.time_from_start.as_nanos() - base,
                            ),
                            ..p.clone()
                        })
                        .collect(),
                };
                rx.bag.write(topic, t0.max(0) as u64, &chunk)?;
            }
        }
        let Some(client) = io.action.as_mut() else {
            let p = io.topic.as_mut().context("no trajectory topic")?;
            p.publish(&jt)?;
            self.wait_samples(rx, io, &|rx| {
                rx.newest_wrench >= end_ns && rx.newest_joint >= end_ns
            })?;
            return Ok((start_ns, end_ns));
        };
        let goal = FollowJointTrajectoryGoal {
            trajectory: jt,
            path_tolerance: tolerances(self.s.path_tolerance_rad, |v| JointTolerance {
                position: v,
                ..Default::default()
            }),
            goal_tolerance: tolerances(self.s.goal_tolerance_rad, |v| JointTolerance {
                position: v,
                ..Default::default()
            }),
            goal_time_tolerance: Duration::from_nanos((self.s.goal_time_tolerance_s * 1e9) as i64),
            ..Default::default()
        };
        let sent = client.send_goal(goal, StdDuration::from_secs(10))?;
        anyhow::ensure!(
            sent.accepted,
            "the joint_trajectory_controller rejected the goal (see the rig's log for the reason)"
        );
        let rtt = sent.answered_ns - sent.sent_ns;
        if rtt < self.best_rtt_ns {
            self.best_rtt_ns = rtt;
            self.offset_ns = sent.stamp.as_nanos() - (sent.sent_ns + rtt / 2);
        }
        let req = client.request_result(sent.id)?;
        let mut result = None;
        let timeout = StdDuration::from_secs_f64(self.s.rig_timeout_s);
        let mut last = Instant::now();
        while result.is_none() || rx.newest_wrench < end_ns || rx.newest_joint < end_ns {
            if self.stop.load(Ordering::Relaxed) {
                if let Some(c) = io.action.as_mut() {
                    let _ = c.cancel(sent.id, StdDuration::from_secs(2));
                }
                anyhow::bail!("interrupted");
            }
            self.pump_within(rx, io, &mut last, timeout)?;
            let c = io.action.as_mut().context("action client")?;
            let _ = c.poll_feedback(sent.id)?;
            if result.is_none() {
                result = c.poll_result(req)?;
            }
            if let Some((status, r)) = &result
                && *status != GoalStatusEnum::Succeeded
            {
                anyhow::bail!(
                    "the goal ended {status:?} with error code {}: {}",
                    r.error_code,
                    r.error_string
                );
            }
        }
        Ok((start_ns, end_ns))
    }
}

fn drive(
    job: Job<'_>,
    s: &Ros2ControlSettings,
    net: NetworkConfig,
    stop: &AtomicBool,
    ex: &mut Execution,
) -> anyhow::Result<()> {
    s.check().map_err(anyhow::Error::msg)?;
    let plan = job.plan;
    let ns = if s.namespace.is_empty() {
        "/"
    } else {
        s.namespace.as_str()
    };
    let mut t = Ros2Transport::create_in(ns, "robofly_sweep", net, None)?;
    let mut io = connect(&mut t, s)?;
    let period_ns = (1e9 / plan.rig.sensor.sample_rate_hz).round() as i64;
    let mut rx = Rx {
        bag: job.bag,
        topics: job.topics,
        frame: String::new(),
        wrench: Packer::new(period_ns),
        joints: Packer::new(period_ns),
        zero: [0.0; 6],
        collect_from: None,
        collected: Vec::new(),
        collected_pose: Vec::new(),
        newest_wrench: i64::MIN,
        newest_joint: i64::MIN,
        latency_ns: Vec::new(),
        timing: Timing::default(),
    };
    let mut g = Goal {
        s,
        stop,
        offset_ns: 0,
        best_rtt_ns: i64::MAX,
    };
    let map = RigMotorMap(rig_model::motor_map::MotorMap::new(&plan.rig));
    let dt_ns = (1e9 / plan.cfg.control_rate_hz).round() as i64;
    // Bring the wings to the park pose first (a real rig starts wherever it was left).
    let rest = robofly_io::joint::JointSetpoint {
        position: job.park,
        ..Default::default()
    };
    let to_park: [PlannedPoint; 2] = [
        (rest, Vec::new(), Vec::new()),
        (rest, Vec::new(), Vec::new()),
    ];
    g.run(&mut rx, &mut io, &to_park, 2_000_000_000, None)
        .context("moving to the park pose")?;
    let r = run_conditions(
        job.pending,
        plan,
        &map,
        job.park,
        &mut g,
        &mut rx,
        &mut io,
        dt_ns,
        job.on_condition,
        ex,
    );
    rx.flush()?;
    finish_timing(&mut rx, &g, job.out_dir)?;
    r
}

#[allow(clippy::too_many_arguments)]
fn run_conditions(
    pending: &[usize],
    plan: &SweepPlan,
    map: &RigMotorMap,
    park: [f64; JOINTS],
    g: &mut Goal,
    rx: &mut Rx,
    io: &mut Io,
    dt_ns: i64,
    on_condition: &mut dyn FnMut(&ConditionDone),
    ex: &mut Execution,
) -> anyhow::Result<()> {
    for &i in pending {
        let sch = &plan.schedule[i];
        let points = plan.plan_condition(i, map, park)?;
        let how = zero(g, rx, io)?;
        let samples_before = rx.timing.wrench_samples;
        let tare_ns = rx.newest_wrench;
        let pose = mean_pose(&rx.collected_pose);
        let (start_ns, end_ns) = g
            .run(
                rx,
                io,
                &points,
                dt_ns,
                Some(&rx.topics.joint_setpoints.clone()),
            )
            .with_context(|| format!("condition `{}`", sch.name))?;
        rx.flush()?;
        // The zero as the rig's tare report: the analysis takes the static load relative to
        // the pose it was measured in.
        let report = DiagnosticArray {
            header: Header {
                stamp: Time::from_nanos(start_ns),
                frame_id: String::new(),
            },
            status: vec![DiagnosticStatus {
                level: DiagnosticStatus::OK,
                name: rx.topics.status_name.clone(),
                message: how.clone(),
                hardware_id: "ros2_control".into(),
                values: vec![
                    KeyValue {
                        key: "tare_ns".into(),
                        value: tare_ns.to_string(),
                    },
                    KeyValue {
                        key: "tare_pose_rad".into(),
                        value: pose.map(|p| p.to_string()).join(","),
                    },
                ],
            }],
        };
        rx.bag
            .write(&rx.topics.diagnostics, start_ns.max(0) as u64, &report)?;
        rx.timing.zeros.insert(sch.name.clone(), how);
        let shift = start_ns - sch.start_ns;
        let record = ConditionRecord {
            index: i,
            name: sch.name.clone(),
            segment_ns: (start_ns, end_ns),
            window_ns: (sch.window_ns.0 + shift, sch.window_ns.1 + shift),
            // The zero of this path is the rest before each condition, reported as a tare
            // (above), not the sweep's zero windows.
            zero_ns: None,
            seed: None,
            robot_frequency_hz: Some(plan.robot_frequency_hz),
            samples: Some(rx.timing.wrench_samples - samples_before),
            notes: plan.conditions[i].notes.join("; "),
        };
        rx.bag
            .write_metadata(&ConditionRecord::record_name(i), record.to_metadata())?;
        rx.bag.checkpoint()?;
        ex.completed.push(i);
        on_condition(&ConditionDone {
            index: i,
            total: plan.conditions.len(),
            name: sch.name.clone(),
            setpoints: points.len() as u64,
            samples: rx.timing.wrench_samples - samples_before,
            wingbeats: plan.cfg.wingbeats,
            rig_s: (end_ns - start_ns) as f64 * 1e-9,
        });
    }
    Ok(())
}

fn mean_pose(p: &[[f64; JOINTS]]) -> [f64; JOINTS] {
    let n = p.len().max(1) as f64;
    std::array::from_fn(|j| p.iter().map(|x| x[j]).sum::<f64>() / n)
}

/// Rest, then zero the sensor; returns how.
fn zero(g: &Goal, rx: &mut Rx, io: &mut Io) -> anyhow::Result<String> {
    let settle = (g.s.settle_s * 1e9) as i64;
    let from = rx.newest_wrench.saturating_add(settle);
    g.wait_samples(rx, io, &|rx| rx.newest_wrench >= from)?;
    rx.collected.clear();
    rx.collected_pose.clear();
    let zero_ns = (g.s.zero_s * 1e9) as i64;
    let t0 = rx.newest_wrench + 1;
    rx.collect_from = Some(t0);
    if let Some(c) = io.tare.as_mut() {
        let r = c.call(TriggerRequest::default(), StdDuration::from_secs(5))?;
        anyhow::ensure!(r.success, "the tare service refused: {}", r.message);
        rx.zero = [0.0; 6];
        // The pose of the tare: the joints over the next zero_s.
        g.wait_samples(rx, io, &|rx| rx.newest_wrench >= t0 + zero_ns)?;
        rx.collect_from = None;
        return Ok(format!("the rig's tare service: {}", r.message));
    }
    g.wait_samples(rx, io, &|rx| rx.newest_wrench >= t0 + zero_ns)?;
    rx.collect_from = None;
    let n = rx.collected.len();
    anyhow::ensure!(n > 0, "no sample to measure the zero from");
    rx.zero = std::array::from_fn(|i| rx.collected.iter().map(|w| w[i]).sum::<f64>() / n as f64);
    Ok(format!(
        "zero of {n} samples at rest in the park pose subtracted: [{}]",
        rx.zero.map(|x| format!("{x:.6}")).join(", ")
    ))
}

fn finish_timing(rx: &mut Rx, g: &Goal, out_dir: &Path) -> anyhow::Result<()> {
    let mut lat = std::mem::take(&mut rx.latency_ns);
    lat.sort_unstable();
    let q = |f: f64| {
        lat.get(((lat.len() as f64 - 1.0) * f).round().max(0.0) as usize)
            .map_or(f64::NAN, |v| *v as f64 * 1e-6)
    };
    let t = &mut rx.timing;
    t.latency_p50_ms = q(0.5);
    t.latency_p99_ms = q(0.99);
    t.latency_max_ms = q(1.0);
    t.clock_offset_ms = g.offset_ns as f64 * 1e-6;
    t.offset_rtt_ms = if g.best_rtt_ns == i64::MAX {
        f64::NAN
    } else {
        g.best_rtt_ns as f64 * 1e-6
    };
    t.wrench_gaps = rx.wrench.gaps;
    t.joint_gaps = rx.joints.gaps;
    progress!(
        "ros2_control rig: clock offset {:+.3} ms (±{:.3}), latency p50 {:.3} ms, p99 {:.3} ms, max {:.3} ms; {} wrench samples ({} gaps), {} joint states ({} gaps)",
        t.clock_offset_ms,
        t.offset_rtt_ms / 2.0,
        t.latency_p50_ms,
        t.latency_p99_ms,
        t.latency_max_ms,
        t.wrench_samples,
        t.wrench_gaps,
        t.joint_states,
        t.joint_gaps
    );
    let p = out_dir.join(FILE);
    std::fs::write(&p, toml::to_string(t)?).with_context(|| format!("writing {}", p.display()))?;
    Ok(())
}

/// The timing file of a run against a ros2_control rig.
pub const FILE: &str = "ros2_control.toml";

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn consecutive_stamps_pack_into_batches_and_a_gap_starts_a_new_one() {
        let mut p = Packer::<u8>::new(1_000_000);
        assert!(p.push(5_000_000, 0).is_none());
        assert!(p.push(6_000_100, 1).is_none()); // jitter within half a period
        let (t0, first, items) = p.push(9_000_000, 2).expect("a gap flushes");
        assert_eq!((t0, first, items.len()), (5_000_000, 0, 2));
        assert_eq!(p.gaps, 1);
        let (t0, first, items) = p.take().expect("the rest");
        assert_eq!((t0, first, items), (9_000_000, 2, vec![2]));
        // A full batch is flushed without counting a gap.
        for k in 0..101 {
            let _ = p.push(20_000_000 + k * 1_000_000, 0);
        }
        assert_eq!(p.gaps, 1);
        assert_eq!(p.index, 103);
    }

    #[test]
    fn settings_name_their_bad_key() {
        let s = Ros2ControlSettings {
            zero_s: 0.0,
            ..Default::default()
        };
        assert!(s.check().unwrap_err().contains("zero_s"));
        let s = Ros2ControlSettings {
            ft_broadcaster: "a b".into(),
            ..Default::default()
        };
        assert!(s.check().unwrap_err().contains("ros2_control"));
        Ros2ControlSettings::default().check().unwrap();
    }
}
