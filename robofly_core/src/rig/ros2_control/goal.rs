//! What a `joint_trajectory_controller` does with a trajectory, as a pure state machine: check
//! it (accept or reject), sample it at the controller's update times, and judge it against
//! its path and goal tolerances — ros2_controllers' semantics, without the middleware.

use robofly_io::joint::{JOINTS, JointSetpoint, Knot, interpolate, trajectory_points};
use robofly_io::wire::{
    FollowJointTrajectoryGoal, FollowJointTrajectoryResult as R, JOINT_NAMES, JointTolerance,
    JointTrajectory,
};

/// Per-joint tolerances: 0 = not checked (ros2_controllers' default), as the `.msg` says.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Tolerances {
    /// |desired − actual| position (rad) while the trajectory runs.
    pub path_position: [f64; JOINTS],
    /// |last − actual| position (rad) at the end.
    pub goal_position: [f64; JOINTS],
    /// |actual rate| (rad/s) at the end.
    pub goal_velocity: [f64; JOINTS],
    /// How long after the last point the goal may still be reached (ns); 0: without limit.
    pub goal_time_ns: i64,
}

/// A trajectory being executed.
#[derive(Debug, Clone)]
pub struct Execution {
    /// Points by absolute rig time (ns), joints in `JOINT_NAMES` order.
    pub knots: Vec<Knot>,
    /// When the trajectory starts (ns): its stamp, or the arrival time for a zero stamp.
    pub start_ns: i64,
    /// The setpoint at `start_ns` from which the first point is reached.
    pub from: JointSetpoint,
    /// Tolerances in force.
    pub tol: Tolerances,
}

/// The verdict of one update.
#[derive(Debug, Clone, PartialEq)]
pub enum Verdict {
    /// Still running.
    Running,
    /// Ended within the goal tolerances.
    Succeeded,
    /// Ended with this error code and message.
    Aborted(i32, String),
}

/// Merge the goal's tolerances over the controller's defaults: 0 keeps the default, −1
/// erases it, a positive value replaces it. Unknown joints are an error.
fn merge(
    defaults: &[f64; JOINTS],
    given: &[JointTolerance],
    pick: fn(&JointTolerance) -> f64,
) -> Result<[f64; JOINTS], String> {
    let mut out = *defaults;
    for t in given {
        let j = JOINT_NAMES
            .iter()
            .position(|n| *n == t.name)
            .ok_or_else(|| format!("tolerance for unknown joint {:?}", t.name))?;
        let v = pick(t);
        if v == -1.0 {
            out[j] = 0.0;
        } else if v > 0.0 && v.is_finite() {
            out[j] = v;
        } else if v != 0.0 {
            return Err(format!(
                "tolerance {v} of joint {} is not 0, −1 or positive",
                t.name
            ));
        }
    }
    Ok(out)
}

/// Check a goal (or a `~/joint_trajectory` message with default tolerances) arriving at rig
/// time `now_ns` while the rig commands `current`: the execution, or the error code and
/// reason of a rejection.
pub fn accept(
    traj: &JointTrajectory,
    goal: Option<&FollowJointTrajectoryGoal>,
    defaults: &Tolerances,
    now_ns: i64,
    current: &JointSetpoint,
) -> Result<Execution, (i32, String)> {
    if traj.joint_names.len() != JOINTS
        || JOINT_NAMES
            .iter()
            .any(|n| !traj.joint_names.iter().any(|m| m == n))
    {
        return Err((
            R::INVALID_JOINTS,
            format!(
                "joint_names {:?} are not the controller's joints {JOINT_NAMES:?}",
                traj.joint_names
            ),
        ));
    }
    if traj.points.is_empty() {
        return Err((R::INVALID_GOAL, "the trajectory has no points".into()));
    }
    let mut stamped = traj.clone();
    let start_ns = if traj.header.stamp.as_nanos() == 0 {
        stamped.header.stamp = robofly_io::wire::Time::from_nanos(now_ns);
        now_ns
    } else {
        traj.header.stamp.as_nanos()
    };
    let knots = trajectory_points(&stamped).map_err(|e| (R::INVALID_GOAL, e))?;
    let mut prev = i64::MIN;
    for (k, (t, _, _)) in knots.iter().enumerate() {
        if *t <= prev || *t < start_ns {
            return Err((
                R::INVALID_GOAL,
                format!("point {k}: time_from_start must increase strictly from ≥ 0"),
            ));
        }
        prev = *t;
    }
    let end = knots.last().map_or(start_ns, |k| k.0);
    if end < now_ns {
        return Err((
            R::OLD_HEADER_TIMESTAMP,
            format!(
                "the trajectory ended at {:.3} s, before it arrived at {:.3} s",
                end as f64 * 1e-9,
                now_ns as f64 * 1e-9
            ),
        ));
    }
    let mut tol = *defaults;
    if let Some(g) = goal {
        let bad = |e: String| (R::INVALID_GOAL, e);
        tol.path_position =
            merge(&defaults.path_position, &g.path_tolerance, |t| t.position).map_err(bad)?;
        tol.goal_position =
            merge(&defaults.goal_position, &g.goal_tolerance, |t| t.position).map_err(bad)?;
        tol.goal_velocity =
            merge(&defaults.goal_velocity, &g.goal_tolerance, |t| t.velocity).map_err(bad)?;
        let gt = g.goal_time_tolerance.as_nanos();
        if gt > 0 {
            tol.goal_time_ns = gt;
        }
    }
    Ok(Execution {
        knots,
        start_ns,
        from: hold(current),
        tol,
    })
}

/// `sp` at rest: its position, no rate or acceleration.
pub fn hold(sp: &JointSetpoint) -> JointSetpoint {
    JointSetpoint {
        position: sp.position,
        ..JointSetpoint::default()
    }
}

impl Execution {
    /// Time of the last point (ns).
    pub fn end_ns(&self) -> i64 {
        self.knots.last().map_or(self.start_ns, |k| k.0)
    }

    /// The setpoint at rig time `t_ns`: `from` until the start, then from it to the first
    /// point and through the points (each segment by its spline), then the last point at
    /// rest.
    pub fn sample(&self, t_ns: i64) -> JointSetpoint {
        if t_ns <= self.start_ns {
            return self.from;
        }
        let k = self.knots.partition_point(|(t, _, _)| *t < t_ns);
        match (k, self.knots.get(k)) {
            (_, None) => self.knots.last().map_or(self.from, |l| hold(&l.1)),
            (0, Some((t1, p1, s))) => interpolate(*s, (self.start_ns, &self.from), (*t1, p1), t_ns),
            (k, Some((t1, p1, s))) => {
                let (t0, p0, _) = &self.knots[k - 1];
                interpolate(*s, (*t0, p0), (*t1, p1), t_ns)
            }
        }
    }

    /// Judge the update at `t_ns` with the measured `actual` state against `desired`.
    pub fn judge(&self, t_ns: i64, desired: &JointSetpoint, actual: &JointSetpoint) -> Verdict {
        let end = self.end_ns();
        if t_ns >= self.start_ns && t_ns <= end {
            for j in 0..JOINTS {
                let tol = self.tol.path_position[j];
                let e = (desired.position[j] - actual.position[j]).abs();
                if tol > 0.0 && e > tol {
                    return Verdict::Aborted(
                        R::PATH_TOLERANCE_VIOLATED,
                        format!(
                            "{}: position error {e:.5} rad beyond the path tolerance {tol} rad at {:.3} s",
                            JOINT_NAMES[j],
                            t_ns as f64 * 1e-9
                        ),
                    );
                }
            }
        }
        if t_ns < end {
            return Verdict::Running;
        }
        let last = self.knots.last().map_or(self.from, |l| l.1);
        let miss = (0..JOINTS).find_map(|j| {
            let (tp, tv) = (self.tol.goal_position[j], self.tol.goal_velocity[j]);
            let ep = (last.position[j] - actual.position[j]).abs();
            let ev = actual.velocity[j].abs();
            if tp > 0.0 && ep > tp {
                Some(format!(
                    "{}: position error {ep:.5} rad beyond the goal tolerance {tp} rad",
                    JOINT_NAMES[j]
                ))
            } else if tv > 0.0 && ev > tv {
                Some(format!(
                    "{}: rate {ev:.5} rad/s beyond the goal tolerance {tv} rad/s",
                    JOINT_NAMES[j]
                ))
            } else {
                None
            }
        });
        match miss {
            None => Verdict::Succeeded,
            Some(why) if self.tol.goal_time_ns > 0 && t_ns > end + self.tol.goal_time_ns => {
                Verdict::Aborted(
                    R::GOAL_TOLERANCE_VIOLATED,
                    format!(
                        "{why} {:.3} s after the last point",
                        (t_ns - end) as f64 * 1e-9
                    ),
                )
            }
            Some(_) => Verdict::Running,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use robofly_io::wire::{Duration, Header, JointTrajectoryPoint, Time};

    fn traj(stamp_ns: i64, points: &[(i64, f64)]) -> JointTrajectory {
        JointTrajectory {
            header: Header {
                stamp: Time::from_nanos(stamp_ns),
                frame_id: String::new(),
            },
            joint_names: JOINT_NAMES.iter().rev().map(|s| s.to_string()).collect(),
            points: points
                .iter()
                .map(|(t, x)| JointTrajectoryPoint {
                    positions: vec![*x; JOINTS],
                    time_from_start: Duration::from_nanos(*t),
                    ..Default::default()
                })
                .collect(),
        }
    }

    #[test]
    fn goals_are_refused_with_the_ros2_control_error_codes() {
        let d = Tolerances::default();
        let now = 10_000_000_000;
        let at = JointSetpoint::default();
        let mut wrong = traj(0, &[(1_000_000, 0.1)]);
        wrong.joint_names[0] = "elbow".into();
        assert_eq!(
            accept(&wrong, None, &d, now, &at).unwrap_err().0,
            R::INVALID_JOINTS
        );
        assert_eq!(
            accept(&traj(0, &[]), None, &d, now, &at).unwrap_err().0,
            R::INVALID_GOAL
        );
        let back = traj(0, &[(2_000_000, 0.1), (1_000_000, 0.2)]);
        assert_eq!(
            accept(&back, None, &d, now, &at).unwrap_err().0,
            R::INVALID_GOAL
        );
        let old = traj(now - 2_000_000_000, &[(1_000_000_000, 0.1)]);
        assert_eq!(
            accept(&old, None, &d, now, &at).unwrap_err().0,
            R::OLD_HEADER_TIMESTAMP
        );
        let mut g = FollowJointTrajectoryGoal {
            trajectory: traj(0, &[(1_000_000, 0.1)]),
            ..Default::default()
        };
        g.path_tolerance.push(JointTolerance {
            name: "tail".into(),
            position: 0.1,
            ..Default::default()
        });
        let e = accept(&g.trajectory, Some(&g), &d, now, &at).unwrap_err();
        assert!(e.0 == R::INVALID_GOAL && e.1.contains("tail"), "{e:?}");
    }

    #[test]
    fn a_trajectory_is_held_until_its_stamp_then_followed_and_judged() {
        let d = Tolerances::default();
        let now = 1_000_000_000;
        let at = JointSetpoint {
            position: [0.3; JOINTS],
            ..JointSetpoint::default()
        };
        let g = FollowJointTrajectoryGoal {
            trajectory: traj(2_000_000_000, &[(1_000_000_000, 0.5), (2_000_000_000, 0.7)]),
            path_tolerance: vec![JointTolerance {
                name: "left_stroke".into(),
                position: 0.01,
                ..Default::default()
            }],
            goal_tolerance: vec![JointTolerance {
                name: "right_rotation".into(),
                position: 0.02,
                ..Default::default()
            }],
            goal_time_tolerance: Duration::from_nanos(500_000_000),
            ..Default::default()
        };
        let ex = accept(&g.trajectory, Some(&g), &d, now, &at).unwrap();
        // Held at the current pose until the stamp, then linear (positions only) to 0.5.
        assert_eq!(ex.sample(1_500_000_000).position, [0.3; JOINTS]);
        let mid = ex.sample(2_500_000_000);
        assert!((mid.position[0] - 0.4).abs() < 1e-12, "{mid:?}");
        assert!((ex.sample(3_500_000_000).position[3] - 0.6).abs() < 1e-12);
        assert_eq!(ex.sample(9_000_000_000).position, [0.7; JOINTS]);
        // Path: 0.02 rad off on the left stroke aborts, exactly on it runs.
        let want = ex.sample(2_500_000_000);
        let mut off = want;
        off.position[0] += 0.02;
        assert_eq!(ex.judge(2_500_000_000, &want, &want), Verdict::Running);
        assert!(matches!(
            ex.judge(2_500_000_000, &want, &off),
            Verdict::Aborted(R::PATH_TOLERANCE_VIOLATED, ref s) if s.contains("left_stroke")
        ));
        // Goal: within 0.02 rad succeeds; beyond, running until the goal time, then aborts.
        let end = ex.end_ns();
        let last = ex.sample(end);
        assert_eq!(ex.judge(end, &last, &last), Verdict::Succeeded);
        let mut late = last;
        late.position[5] -= 0.05;
        assert_eq!(ex.judge(end + 100_000_000, &last, &late), Verdict::Running);
        assert!(matches!(
            ex.judge(end + 600_000_000, &last, &late),
            Verdict::Aborted(R::GOAL_TOLERANCE_VIOLATED, ref s) if s.contains("right_rotation")
        ));
        // −1 erases a default tolerance.
        let strict = Tolerances {
            goal_position: [1e-9; JOINTS],
            ..d
        };
        let erased = FollowJointTrajectoryGoal {
            goal_tolerance: JOINT_NAMES
                .iter()
                .map(|n| JointTolerance {
                    name: n.to_string(),
                    position: -1.0,
                    ..Default::default()
                })
                .collect(),
            ..g.clone()
        };
        let ex = accept(&erased.trajectory, Some(&erased), &strict, now, &at).unwrap();
        assert_eq!(ex.judge(end, &last, &late), Verdict::Succeeded);
    }
}
