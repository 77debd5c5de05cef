//! How well the rig executed the commanded motion over each averaging window, and how
//! periodic the executed motion was — from the recording alone (the setpoints the controller
//! sent and the joint states the rig published), so that it works for a real rig's bag too.
//!
//! * **Tracking error.** Every recorded joint state inside the window is compared with the
//!   commanded joint angles at its time: the recorded setpoint chunks read and interpolated
//!   exactly as the rig's look-ahead buffer executes them
//!   ([`robofly_io::joint::trajectory_points`], [`robofly_io::joint::interpolate`]).
//!   RMS, peak and mean of `executed − commanded` per joint.
//! * **Periodicity.** The inertial loads of the wings (plate and potential-flow added mass) are
//!   minus the rate of change of the wings' momentum `Π = (P, L_O)`; their mean over a window of
//!   length `T` is exactly `−ΔΠ/T`. Over exactly periodic motion it is zero; the executed
//!   state at the window's end differs from its start by whatever the actuators did not
//!   repeat, and `ΔΠ/T` ([`rig_model::WingMomentum`] at the two states) is the bias that leaves
//!   on the window's mean force and moment (robot scale, stroke-plane frame about the joint
//!   midpoint, like `robot_mean`).

use rig_model::WingMomentum;

use super::WindowSpan;
use serde::{Deserialize, Serialize};
use thiserror::Error;

use robofly_io::joint::{JOINTS, JointSetpoint, Knot, interpolate, trajectory_points};
use robofly_io::record::{BagMessage, RecordError};
use robofly_io::wire::{JOINT_NAMES, JointState, JointStateBatch, JointTrajectory, RosMessage};

/// One recorded joint state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointSample {
    /// Rig time (ns).
    pub t_ns: i64,
    /// Executed joint angles (rad), [`JOINT_NAMES`] order.
    pub position: [f64; JOINTS],
    /// Executed joint rates (rad/s); NaN where the rig did not publish them.
    pub velocity: [f64; JOINTS],
}

/// The commanded and executed joint motion around one averaging window, each in time order.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RecordedJoints {
    /// The setpoint points sent (absolute rig time, ns); a later point at the same time
    /// replaces an earlier one, as in the rig's buffer.
    pub setpoints: Vec<Knot>,
    /// The joint states published.
    pub states: Vec<JointSample>,
}

impl RecordedJoints {
    /// Sort by time; of two setpoints (or states) at one time the later recorded one stays.
    fn sort(&mut self) {
        self.setpoints.reverse();
        self.setpoints.sort_by_key(|p| p.0);
        self.setpoints.dedup_by_key(|p| p.0);
        self.states.reverse();
        self.states.sort_by_key(|s| s.t_ns);
        self.states.dedup_by_key(|s| s.t_ns);
    }
}

/// The joint states a recorded message carries, in [`JOINT_NAMES`] order: every state of a
/// `robofly_msgs/msg/JointStateBatch` (what a sweep records), or the one of a
/// `sensor_msgs/msg/JointState` (what a viewer topic or another rig driver records). States
/// with a joint missing are left out; a batch whose arrays disagree with its names is an error.
pub fn joint_samples(m: &BagMessage) -> Result<Vec<JointSample>, RecordError> {
    if m.channel.type_name == JointStateBatch::type_name() {
        if robofly_io::wire::is_float64_joint_state_schema(&m.channel.schema_text) {
            let b = robofly_io::wire::JointStateBatchF64::decode(&m.data)?;
            let (t0, dt) = (b.header.stamp.as_nanos(), b.sample_period_ns);
            batch_samples(m, &b.name, t0, dt, &b.position, &b.velocity)
        } else {
            let b: JointStateBatch = m.decode()?;
            let (t0, dt) = (b.header.stamp.as_nanos(), b.sample_period_ns);
            batch_samples(m, &b.name, t0, dt, &b.position, &b.velocity)
        }
    } else {
        let js: JointState = m.decode()?;
        Ok(joint_sample(&js).into_iter().collect())
    }
}

/// The states of a joint-state batch (either value type) in [`JOINT_NAMES`] order; a batch
/// whose arrays do not agree with its names is an error naming the topic and time.
fn batch_samples<T: Copy + Into<f64>>(
    m: &BagMessage,
    names: &[String],
    t0: i64,
    dt: u32,
    position: &[T],
    velocity: &[T],
) -> Result<Vec<JointSample>, RecordError> {
    let n = names.len();
    if !position.is_empty()
        && (n == 0 || position.len() % n != 0 || velocity.len() != position.len())
    {
        return Err(RecordError::BadMessage {
            topic: m.topic().to_string(),
            log_time_ns: m.log_time_ns,
            reason: format!(
                "{n} names but {} positions and {} velocities",
                position.len(),
                velocity.len()
            ),
        });
    }
    let order: Option<Vec<usize>> = JOINT_NAMES
        .iter()
        .map(|j| names.iter().position(|n| n == j))
        .collect();
    let Some(order) = order else {
        return Ok(Vec::new());
    };
    Ok(position
        .chunks_exact(n)
        .zip(velocity.chunks_exact(n))
        .enumerate()
        .map(|(k, (p, v))| JointSample {
            t_ns: t0 + k as i64 * i64::from(dt),
            position: std::array::from_fn(|j| p[order[j]].into()),
            velocity: std::array::from_fn(|j| v[order[j]].into()),
        })
        .collect())
}

/// The joint state `m` in [`JOINT_NAMES`] order (joints by name; without names, in the
/// published order), or `None` if a joint is missing.
fn joint_sample(m: &JointState) -> Option<JointSample> {
    let mut s = JointSample {
        t_ns: m.header.stamp.as_nanos(),
        position: [f64::NAN; JOINTS],
        velocity: [f64::NAN; JOINTS],
    };
    for (j, name) in JOINT_NAMES.iter().enumerate() {
        let i = if m.name.is_empty() {
            j
        } else {
            m.name.iter().position(|n| n == name)?
        };
        s.position[j] = *m.position.get(i)?;
        s.velocity[j] = m.velocity.get(i).copied().unwrap_or(f64::NAN);
    }
    Some(s)
}

/// Rig time kept around a window (ns): setpoints before it for the interpolation bracket, the
/// end state after it. A window is complete once a joint state this far past its end is read.
const MARGIN_NS: i64 = 500_000_000;

/// [`track`] for every window of `windows` from a bag folder's setpoints (`setpoint_topic`)
/// and joint states (`state_topic`), in one pass over the bag. Each window reads only its own
/// file (a condition rerun into a later file after a kill is read from that file only), and
/// only the messages around it are held, one window at a time: memory does not grow with
/// the bag. Chunks the rig would refuse (malformed) are left out, as the rig leaves them out.
pub fn track_windows(
    bag_dir: &std::path::Path,
    setpoint_topic: &str,
    state_topic: &str,
    windows: &[(&str, WindowSpan)],
    dt_ns: i64,
    momentum: &WingMomentum,
) -> Result<Vec<Result<Tracking, TrackingError>>, robofly_io::record::RecordError> {
    let reader = robofly_io::record::BagReader::open(bag_dir)?;
    let mut out: Vec<Option<Result<Tracking, TrackingError>>> = vec![None; windows.len()];
    // The windows of each file by start, and the longest, to find those near a time fast.
    let mut by_file: std::collections::BTreeMap<usize, Vec<usize>> = Default::default();
    for (k, w) in windows.iter().enumerate() {
        by_file.entry(w.1.file_index).or_default().push(k);
    }
    for ks in by_file.values_mut() {
        ks.sort_by_key(|&k| windows[k].1.window_ns.0);
    }
    let longest = windows
        .iter()
        .map(|w| w.1.window_ns.1 - w.1.window_ns.0)
        .max()
        .unwrap_or(0);
    let near = |file: usize, t: i64| -> Vec<usize> {
        let Some(ks) = by_file.get(&file) else {
            return Vec::new();
        };
        let j = ks.partition_point(|&k| windows[k].1.window_ns.0 - MARGIN_NS <= t);
        ks[..j]
            .iter()
            .rev()
            .take_while(|&&k| windows[k].1.window_ns.0 + longest + MARGIN_NS > t)
            .copied()
            .filter(|&k| t < windows[k].1.window_ns.1 + MARGIN_NS)
            .collect()
    };
    let mut open: std::collections::BTreeMap<usize, RecordedJoints> = Default::default();
    let finish = |k: usize, mut rec: RecordedJoints, out: &mut [Option<_>]| {
        rec.sort();
        let w = &windows[k];
        out[k] = Some(track(
            w.0,
            &rec,
            w.1.window_ns.0,
            w.1.window_ns.1,
            dt_ns,
            momentum,
        ));
    };
    let mut file = usize::MAX;
    for m in reader.messages() {
        let m = m?;
        if m.file_index != file {
            // A new file: the windows of the previous one are complete.
            for (k, rec) in std::mem::take(&mut open) {
                finish(k, rec, &mut out);
            }
            file = m.file_index;
        }
        if m.topic() == setpoint_topic {
            let jt: JointTrajectory = m.decode()?;
            let Ok(points) = trajectory_points(&jt) else {
                continue;
            };
            for p in points {
                for k in near(file, p.0) {
                    if out[k].is_none() {
                        open.entry(k).or_default().setpoints.push(p);
                    }
                }
            }
        } else if m.topic() == state_topic {
            for s in joint_samples(&m)? {
                // A state this far past a window's end completes it.
                let done: Vec<usize> = open
                    .keys()
                    .copied()
                    .filter(|&k| s.t_ns >= windows[k].1.window_ns.1 + MARGIN_NS)
                    .collect();
                for k in done {
                    let rec = open.remove(&k).unwrap_or_default();
                    finish(k, rec, &mut out);
                }
                for k in near(file, s.t_ns) {
                    if out[k].is_none() {
                        open.entry(k).or_default().states.push(s);
                    }
                }
            }
        }
    }
    for (k, rec) in open {
        finish(k, rec, &mut out);
    }
    Ok(windows
        .iter()
        .zip(out)
        .map(|(w, r)| {
            r.unwrap_or_else(|| {
                track(
                    w.0,
                    &RecordedJoints::default(),
                    w.1.window_ns.0,
                    w.1.window_ns.1,
                    dt_ns,
                    momentum,
                )
            })
        })
        .collect())
}

/// The commanded setpoint at `t_ns` from time-ordered `points`, as the rig's look-ahead
/// buffer computes it: the point at `t_ns` itself, else on the spline between the bracketing
/// points, else (before the first point) the first point; `None` after the last point.
pub fn commanded_at(points: &[Knot], t_ns: i64) -> Option<JointSetpoint> {
    let i = points.partition_point(|p| p.0 < t_ns);
    let (k1, p1, s1) = points.get(i)?;
    if *k1 == t_ns || i == 0 {
        return Some(*p1);
    }
    let (k0, p0, s0) = &points[i - 1];
    Some(interpolate((*s0).min(*s1), (*k0, p0), (*k1, p1), t_ns))
}

/// Errors of the tracking analysis.
#[derive(Debug, Error, Clone, PartialEq, Serialize, Deserialize)]
pub enum TrackingError {
    /// No joint state with a commanded setpoint lies in the window.
    #[error(
        "condition `{condition}`: no recorded joint state with a commanded setpoint in {from_s:.3}–{to_s:.3} s (rig time)"
    )]
    NoStates {
        /// Condition name.
        condition: String,
        /// Window start (s).
        from_s: f64,
        /// Window end (s).
        to_s: f64,
    },
}

/// How periodic the executed motion was over a window: its end state against its start state.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Periodicity {
    /// Rig time of the start state (ns): the first joint state in the window.
    pub t_start_ns: i64,
    /// Rig time of the end state (ns): the joint state at the window's end (or the last one
    /// before it).
    pub t_end_ns: i64,
    /// Executed angle at the end minus at the start, per joint (°).
    pub angle_change_deg: [f64; JOINTS],
    /// Executed rate at the end minus at the start, per joint (°/s).
    pub rate_change_deg_s: [f64; JOINTS],
    /// Momentum of both wings (plate + added mass) at the start: `[P (kg·m/s), L_O (kg·m²/s)]`,
    /// stroke-plane frame about the joint midpoint.
    pub momentum_start: [f64; 6],
    /// The same at the end.
    pub momentum_end: [f64; 6],
    /// `ΔΠ/T = (Π_end − Π_start)/(t_end − t_start)`: `[ΔP/T (N), ΔL/T (N·m)]`. The window's
    /// mean measured load contains `−ΔΠ/T` of inertial and added-mass load.
    pub momentum_rate: [f64; 6],
}

impl Periodicity {
    /// Largest |angle change| over the joints (°).
    pub fn max_angle_change_deg(&self) -> f64 {
        max_abs(&self.angle_change_deg)
    }
    /// Largest |rate change| over the joints (°/s).
    pub fn max_rate_change_deg_s(&self) -> f64 {
        max_abs(&self.rate_change_deg_s)
    }
}

/// Tracking error and periodicity of one condition's averaging window.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Tracking {
    /// Joint states compared.
    pub samples: usize,
    /// Joint states expected at the rig's step rate but not recorded (or not commanded).
    pub missing: usize,
    /// RMS of executed − commanded per joint (°), [`JOINT_NAMES`] order.
    pub rms_deg: [f64; JOINTS],
    /// Peak |executed − commanded| per joint (°).
    pub peak_deg: [f64; JOINTS],
    /// Mean of executed − commanded per joint (°): an offset (lost steps, a trim) rather than
    /// a lag.
    pub mean_deg: [f64; JOINTS],
    /// Largest RMS over the joints (°).
    pub rms_max_deg: f64,
    /// Largest peak over the joints (°).
    pub peak_max_deg: f64,
    /// End state against start state; `None` when the window has fewer than two states.
    pub periodicity: Option<Periodicity>,
}

impl Tracking {
    /// RMS per angle (stroke, deviation, rotation), the larger of the two wings (°).
    pub fn rms_per_angle_deg(&self) -> [f64; 3] {
        per_angle(&self.rms_deg)
    }
    /// Peak per angle (stroke, deviation, rotation), the larger of the two wings (°).
    pub fn peak_per_angle_deg(&self) -> [f64; 3] {
        per_angle(&self.peak_deg)
    }
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m: f64, x| m.max(x.abs()))
}

fn per_angle(v: &[f64; JOINTS]) -> [f64; 3] {
    [0, 1, 2].map(|a| v[a].abs().max(v[a + 3].abs()))
}

/// The momentum rate of a window from its start and end joint states (see [`Periodicity`]).
pub fn periodicity(start: &JointSample, end: &JointSample, momentum: &WingMomentum) -> Periodicity {
    let p0 = momentum.of_joints(&start.position, &start.velocity);
    let p1 = momentum.of_joints(&end.position, &end.velocity);
    let t = (end.t_ns - start.t_ns) as f64 * 1e-9;
    let (a, b) = (p0.to_array(), p1.to_array());
    Periodicity {
        t_start_ns: start.t_ns,
        t_end_ns: end.t_ns,
        angle_change_deg: std::array::from_fn(|j| {
            (end.position[j] - start.position[j]).to_degrees()
        }),
        rate_change_deg_s: std::array::from_fn(|j| {
            (end.velocity[j] - start.velocity[j]).to_degrees()
        }),
        momentum_start: a,
        momentum_end: b,
        momentum_rate: std::array::from_fn(|k| (b[k] - a[k]) / t),
    }
}

/// Tracking error over the window `from_ns ≤ t < to_ns` (joint states every `dt_ns`) of the
/// recorded joints `rec`, and the window's periodicity: start state = the first joint state
/// in the window, end state = the one at `to_ns` (within a step), else the last before it.
pub fn track(
    condition: &str,
    rec: &RecordedJoints,
    from_ns: i64,
    to_ns: i64,
    dt_ns: i64,
    momentum: &WingMomentum,
) -> Result<Tracking, TrackingError> {
    let states = &rec.states;
    let lo = states.partition_point(|s| s.t_ns < from_ns);
    let hi = states.partition_point(|s| s.t_ns < to_ns);
    let mut n = 0usize;
    let (mut sq, mut sum, mut peak) = ([0.0; JOINTS], [0.0; JOINTS], [0.0f64; JOINTS]);
    for s in &states[lo..hi] {
        let Some(c) = commanded_at(&rec.setpoints, s.t_ns) else {
            continue;
        };
        n += 1;
        for j in 0..JOINTS {
            let e = (s.position[j] - c.position[j]).to_degrees();
            sq[j] += e * e;
            sum[j] += e;
            peak[j] = peak[j].max(e.abs());
        }
    }
    if n == 0 {
        return Err(TrackingError::NoStates {
            condition: condition.into(),
            from_s: from_ns as f64 * 1e-9,
            to_s: to_ns as f64 * 1e-9,
        });
    }
    let expected = ((to_ns - from_ns) as f64 / dt_ns as f64).round().max(0.0) as usize;
    let rms_deg = sq.map(|v| (v / n as f64).sqrt());
    let end = match states.get(hi) {
        Some(s) if s.t_ns - to_ns < dt_ns => Some(s),
        _ => states[lo..hi].last(),
    };
    let start = &states[lo];
    let periodicity = end
        .filter(|e| e.t_ns > start.t_ns)
        .map(|e| periodicity(start, e, momentum));
    Ok(Tracking {
        samples: n,
        missing: expected.saturating_sub(n),
        rms_deg,
        peak_deg: peak,
        mean_deg: sum.map(|v| v / n as f64),
        rms_max_deg: max_abs(&rms_deg),
        peak_max_deg: max_abs(&peak),
        periodicity,
    })
}

/// CSV columns of [`csv_values`].
pub const CSV_COLUMNS: [&str; 16] = [
    "tracking_rms_deg",
    "tracking_peak_deg",
    "tracking_rms_stroke_deg",
    "tracking_rms_deviation_deg",
    "tracking_rms_rotation_deg",
    "tracking_peak_stroke_deg",
    "tracking_peak_deviation_deg",
    "tracking_peak_rotation_deg",
    "period_angle_deg",
    "period_rate_deg_s",
    "resid_Fx",
    "resid_Fy",
    "resid_Fz",
    "resid_Mx",
    "resid_My",
    "resid_Mz",
];

/// The [`CSV_COLUMNS`] fields of one condition (empty without tracking).
pub fn csv_values(t: Option<&Tracking>) -> Vec<String> {
    let Some(t) = t else {
        return vec![String::new(); CSV_COLUMNS.len()];
    };
    let mut v = vec![t.rms_max_deg, t.peak_max_deg];
    v.extend(t.rms_per_angle_deg());
    v.extend(t.peak_per_angle_deg());
    match &t.periodicity {
        Some(p) => {
            v.push(p.max_angle_change_deg());
            v.push(p.max_rate_change_deg_s());
            v.extend(p.momentum_rate);
        }
        None => v.extend([f64::NAN; 8]),
    }
    v.iter().map(|x| format!("{x:e}")).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use robofly_io::joint::Spline;
    use robofly_io::wire::{Duration, Header, JointTrajectoryPoint, Time};

    fn sp(position: [f64; JOINTS]) -> JointSetpoint {
        JointSetpoint {
            position,
            ..Default::default()
        }
    }

    fn momentum() -> WingMomentum {
        WingMomentum::new(&rig_model::HardwareConfig::default()).expect("momentum")
    }

    #[test]
    fn a_known_offset_gives_its_rms_and_peak_exactly() {
        // Setpoints every 1 ms, ramps in multiples of 2⁻⁸ rad (exact in binary); the executed
        // joints are offset by known amounts (also exact).
        let offsets = [0.125, -0.0625, 0.25, 0.0, 0.03125, -0.5];
        let rec = RecordedJoints {
            setpoints: (0..1000)
                .map(|k| {
                    (
                        k * 1_000_000,
                        sp([k as f64 / 256.0; JOINTS]),
                        Spline::Linear,
                    )
                })
                .collect(),
            states: (0..1000)
                .map(|k| JointSample {
                    t_ns: k * 1_000_000,
                    position: std::array::from_fn(|j| k as f64 / 256.0 + offsets[j]),
                    velocity: [0.0; JOINTS],
                })
                .collect(),
        };
        let t = track("c", &rec, 100_000_000, 900_000_000, 1_000_000, &momentum()).expect("track");
        assert_eq!((t.samples, t.missing), (800, 0));
        for (j, o) in offsets.iter().enumerate() {
            let d = o.to_degrees();
            assert_eq!(t.peak_deg[j], d.abs(), "peak {j}");
            assert!((t.rms_deg[j] - d.abs()).abs() <= 1e-12 * d.abs(), "rms {j}");
            assert!((t.mean_deg[j] - d).abs() <= 1e-12 * d.abs(), "mean {j}");
        }
        assert_eq!(t.peak_max_deg, 0.5f64.to_degrees());
        // Per angle: the larger of the two wings (rotation: the right wing's 0.5 rad).
        assert_eq!(t.rms_per_angle_deg()[2], t.rms_deg[5]);
        assert_eq!(
            t.peak_per_angle_deg(),
            [0.125, 0.0625, 0.5].map(f64::to_degrees)
        );
        // The window's end state is the one at `to` (within a step), its start the first in it.
        let p = t.periodicity.expect("periodicity");
        assert_eq!((p.t_start_ns, p.t_end_ns), (100_000_000, 900_000_000));
        assert!((p.angle_change_deg[0] - (800.0f64 / 256.0).to_degrees()).abs() < 1e-12);
        // A window with no joint state is an error, not a zero.
        assert!(
            track(
                "c",
                &rec,
                2_000_000_000,
                3_000_000_000,
                1_000_000,
                &momentum()
            )
            .is_err()
        );
    }

    #[test]
    fn a_sine_error_between_sparse_setpoints_has_rms_a_over_root_two() {
        // Setpoints every 10 ms on a straight line (the rig interpolates them linearly, so the
        // commanded angle at every 1 ms state is the line itself); the executed angle is the
        // line plus a·sin over whole periods of 100 states.
        let a = 0.01;
        let line = |t_ns: i64| 0.3 + 2e-10 * t_ns as f64;
        let rec = RecordedJoints {
            setpoints: (0..=100)
                .map(|k| {
                    let t = k * 10_000_000;
                    (t, sp([line(t); JOINTS]), Spline::Linear)
                })
                .collect(),
            states: (0..1000)
                .map(|k| {
                    let t = k * 1_000_000;
                    let e = a * (2.0 * std::f64::consts::PI * k as f64 / 100.0).sin();
                    JointSample {
                        t_ns: t,
                        position: [line(t) + e; JOINTS],
                        velocity: [0.0; JOINTS],
                    }
                })
                .collect(),
        };
        let t = track("c", &rec, 0, 1_000_000_000, 1_000_000, &momentum()).expect("track");
        let want = (a / 2f64.sqrt()).to_degrees();
        for j in 0..JOINTS {
            assert!(
                (t.rms_deg[j] - want).abs() < 1e-9 * want,
                "{}",
                t.rms_deg[j]
            );
            assert!((t.peak_deg[j] - a.to_degrees()).abs() < 1e-9 * want);
            assert!(t.mean_deg[j].abs() < 1e-9 * want);
        }
    }

    #[test]
    fn commanded_setpoints_are_those_the_rigs_buffer_executes() {
        // One recorded chunk, read by the rig's buffer and by the analysis, at on-grid and
        // off-grid times.
        let jt = JointTrajectory {
            header: Header {
                stamp: Time::from_nanos(5_000_000),
                frame_id: String::new(),
            },
            // Another joint order than JOINT_NAMES: both must map by name.
            joint_names: JOINT_NAMES.iter().rev().map(|s| s.to_string()).collect(),
            points: (0..20)
                .map(|k| JointTrajectoryPoint {
                    positions: (0..JOINTS)
                        .map(|j| (0.37 * k as f64 + j as f64).sin())
                        .collect(),
                    velocities: vec![0.1 * k as f64; JOINTS],
                    accelerations: vec![],
                    effort: vec![],
                    time_from_start: Duration::from_nanos(k * 3_000_000),
                })
                .collect(),
        };
        let pts = trajectory_points(&jt).expect("chunk");
        for t in (5_000_000..62_000_000).step_by(700_001) {
            let mut buf = crate::rig::buffer::LookaheadBuffer::default();
            buf.insert(&jt).expect("insert");
            assert_eq!(commanded_at(&pts, t), buf.take_at(t), "t = {t}");
        }
        assert_eq!(commanded_at(&pts, 62_000_001), None);
    }

    #[test]
    fn windows_read_from_a_bag_equal_the_in_memory_analysis() {
        // Two segments recorded as the controller records them (setpoint chunks of 20 points
        // ahead of the states), a third window that is in no file, and a condition's window in
        // a second file; track_windows holds one window at a time and must agree with track.
        use robofly_io::wire::{Duration, Header, JointTrajectoryPoint, Time};
        let tmp = tempfile::tempdir().expect("tempdir");
        let dir = tmp.path().join("bag");
        let topics = robofly_io::topics::Topics::default();
        let m = momentum();
        let cmd = |t: i64| std::array::from_fn(|j| 0.2 * (1e-9 * t as f64 + j as f64).sin());
        // The rerun in the second file tracks worse: a window must read its own file only.
        let exe = |t: i64, file: usize| -> [f64; JOINTS] {
            let c: [f64; JOINTS] = cmd(t);
            let a = 0.01 * (1 + file) as f64;
            std::array::from_fn(|j| c[j] + a * (3e-9 * t as f64 + j as f64).cos())
        };
        let segments = [
            (1_000_000_000i64, 3_000_000_000i64),
            (5_000_000_000, 7_000_000_000),
        ];
        let mut expected = Vec::new();
        for (file, segs) in [(0, &segments[..]), (1, &segments[..1])] {
            let mut bag = if file == 0 {
                robofly_io::record::BagWriter::create(&dir).expect("bag")
            } else {
                robofly_io::record::BagWriter::append(&dir).expect("bag")
            };
            crate::controller::stream::add_recorded_topics(&mut bag, &topics).expect("topics");
            for &(start, end) in segs {
                let mut mem = RecordedJoints::default();
                let mut t = start;
                while t <= end {
                    let jt = JointTrajectory {
                        header: Header {
                            stamp: Time::from_nanos(t),
                            frame_id: String::new(),
                        },
                        joint_names: JOINT_NAMES.iter().map(|s| s.to_string()).collect(),
                        points: (0..20)
                            .map(|k| JointTrajectoryPoint {
                                positions: cmd(t + k * 1_000_000).to_vec(),
                                velocities: vec![0.0; JOINTS],
                                accelerations: vec![],
                                effort: vec![],
                                time_from_start: Duration::from_nanos(k * 1_000_000),
                            })
                            .collect(),
                    };
                    bag.write(&topics.joint_setpoints, t as u64, &jt)
                        .expect("write");
                    mem.setpoints
                        .extend(trajectory_points(&jt).expect("points"));
                    // The rig's 20 steps of the chunk, as one recorded batch.
                    let mut batch = JointStateBatch {
                        header: Header {
                            stamp: Time::from_nanos(t),
                            frame_id: String::new(),
                        },
                        sample_period_ns: 1_000_000,
                        first_index: (t / 1_000_000) as u64,
                        name: JOINT_NAMES.iter().map(|s| s.to_string()).collect(),
                        ..Default::default()
                    };
                    for k in 0..20 {
                        let ts = t + k * 1_000_000;
                        // As recorded: float32 values.
                        let f32_of = |a: [f64; JOINTS]| a.map(|x| f64::from(x as f32));
                        let s = JointSample {
                            t_ns: ts,
                            position: f32_of(exe(ts, file)),
                            velocity: f32_of(cmd(ts)),
                        };
                        batch.position.extend(s.position.iter().map(|x| *x as f32));
                        batch.velocity.extend(s.velocity.iter().map(|x| *x as f32));
                        mem.states.push(s);
                    }
                    bag.write(&topics.joint_state_batch, t as u64, &batch)
                        .expect("write");
                    t += 20_000_000;
                }
                let (from, to) = (start + 500_000_000, end - 500_000_000);
                expected.push((
                    (
                        format!("c{start}/{file}"),
                        WindowSpan {
                            file_index: file,
                            window_ns: (from, to),
                            segment_ns: (start, end),
                            zero_ns: None,
                        },
                    ),
                    track("", &mem, from, to, 1_000_000, &m).expect("track"),
                ));
            }
            bag.finish().expect("finish");
        }
        let mut named: Vec<(String, WindowSpan)> = expected.iter().map(|e| e.0.clone()).collect();
        named.push((
            "nowhere".into(),
            WindowSpan {
                file_index: 0,
                window_ns: (20_000_000_000, 21_000_000_000),
                segment_ns: (20_000_000_000, 21_000_000_000),
                zero_ns: None,
            },
        ));
        let windows: Vec<(&str, WindowSpan)> =
            named.iter().map(|(n, w)| (n.as_str(), *w)).collect();
        let got = track_windows(
            &dir,
            &topics.joint_setpoints,
            &topics.joint_state_batch,
            &windows,
            1_000_000,
            &m,
        )
        .expect("bag");
        assert_eq!(got.len(), 4);
        for ((_, want), got) in expected.iter().zip(&got) {
            let got = got.as_ref().expect("tracked");
            assert_eq!(got, want);
            assert!(got.samples == 1000 && got.rms_max_deg > 0.1, "{got:?}");
        }
        assert!(matches!(&got[3], Err(TrackingError::NoStates { .. })));
    }

    /// Joint states of a closed wingbeat at `f_hz` every 1 ms from `t0_ns`, `n` of them.
    fn wingbeat_states(f_hz: f64, t0_ns: i64, n: i64) -> Vec<JointSample> {
        let mut wb =
            kinematics::fit::periodic_closure(&kinematics::seed::global_wingbeat()).expect("wb");
        wb.frequency_hz = f_hz;
        (0..n)
            .map(|k| {
                let t_ns = t0_ns + k * 1_000_000;
                let mut s = JointSample {
                    t_ns,
                    position: [0.0; JOINTS],
                    velocity: [0.0; JOINTS],
                };
                for (w, wing) in kinematics::wingbeat::Wing::BOTH.into_iter().enumerate() {
                    let st = wb.wing_state(wing, t_ns as f64 * 1e-9);
                    for (a, angle) in kinematics::wingbeat::Angle::ALL.into_iter().enumerate() {
                        s.position[3 * w + a] = st.get(angle)[0];
                        s.velocity[3 * w + a] = st.get(angle)[1];
                    }
                }
                s
            })
            .collect()
    }

    #[test]
    fn exactly_periodic_motion_leaves_no_residual_momentum() {
        // 0.25 Hz: a period is 4000 states; the window holds two whole periods.
        let m = momentum();
        let states = wingbeat_states(0.25, 1_000_000_000, 8001);
        let rec = RecordedJoints {
            setpoints: states
                .iter()
                .map(|s| (s.t_ns, sp(s.position), Spline::Linear))
                .collect(),
            states: states.clone(),
        };
        let t = track("c", &rec, 1_000_000_000, 9_000_000_000, 1_000_000, &m).expect("track");
        assert_eq!(t.rms_max_deg, 0.0);
        let p = t.periodicity.expect("periodicity");
        assert_eq!((p.t_start_ns, p.t_end_ns), (1_000_000_000, 9_000_000_000));
        // The momentum over the wingbeat, for scale.
        let scale = states
            .iter()
            .map(|s| {
                let a = m.of_joints(&s.position, &s.velocity).to_array();
                a.iter().fold(0.0f64, |x, y| x.max(y.abs()))
            })
            .fold(0.0, f64::max);
        assert!(scale > 1e-3, "momentum scale {scale}");
        let dt = 8.0;
        for k in 0..6 {
            assert!(
                (p.momentum_rate[k] * dt).abs() < 1e-9 * scale,
                "{k}: ΔΠ = {} against {scale}",
                p.momentum_rate[k] * dt
            );
        }
        assert!(p.max_angle_change_deg() < 1e-9 && p.max_rate_change_deg_s() < 1e-9);
    }

    #[test]
    fn a_known_stroke_rate_change_gives_its_momentum_rate() {
        // Both wings broadside (η = 90°) at φ = θ = 0; at the end both stroke rates are δ
        // higher. Every blade element then gains the momentum (plate + (π/4)ρc²)Δr·rδ along
        // the stroke, the two wings in the same direction (mirror-image motion).
        let cfg = rig_model::HardwareConfig::default();
        let m = WingMomentum::new(&cfg).expect("momentum");
        let h = std::f64::consts::FRAC_PI_2;
        let q = [0.0, 0.0, h, 0.0, 0.0, h];
        let delta = 0.2;
        let v0 = [0.3, 0.0, 0.0, 0.3, 0.0, 0.0];
        let start = JointSample {
            t_ns: 0,
            position: q,
            velocity: v0,
        };
        let end = JointSample {
            t_ns: 4_000_000_000,
            position: q,
            velocity: [0.3 + delta, 0.0, 0.0, 0.3 + delta, 0.0, 0.0],
        };
        let p = periodicity(&start, &end, &m);
        let el = cfg
            .wing
            .planform
            .blade_elements(cfg.wing.n_elements)
            .expect("elements");
        let per_wing: f64 = el
            .iter()
            .map(|e| {
                (cfg.wing.density_kg_m3 * cfg.wing.thickness_m * e.chord_m
                    + 0.25 * std::f64::consts::PI * cfg.fluid.density_kg_m3 * e.chord_m.powi(2))
                    * e.width_m
                    * e.radius_m
                    * delta
            })
            .sum();
        let want = 2.0 * per_wing / 4.0;
        let r = p.momentum_rate;
        assert!(
            (r[0].abs() - want).abs() < 1e-12 * want,
            "{r:?} against {want}"
        );
        assert!(
            r[1].abs() < 1e-12 * want && r[2].abs() < 1e-12 * want,
            "{r:?}"
        );
        // No roll or yaw from mirror-image motion (the chordwise offsets of the plate's mass
        // and of the fluid's mid-chord, vertical when broadside, do give a pitch term).
        assert!(
            r[3].abs() < 1e-12 * want && r[5].abs() < 1e-12 * want,
            "{r:?}"
        );
        assert_eq!(p.rate_change_deg_s[0], delta.to_degrees());
        assert_eq!(p.angle_change_deg, [0.0; JOINTS]);
    }
}
