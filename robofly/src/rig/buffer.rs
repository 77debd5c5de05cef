//! The rig's look-ahead buffer: setpoint chunks merged by absolute rig time, executed one
//! step at a time with linear interpolation between buffered points.

use super::JointSetpoint;
use crate::interface::joint::{interpolate, trajectory_points};
use crate::wire::JointTrajectory;
use std::collections::BTreeMap;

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
    /// Merge a chunk. Returns the number of points, or `Err(reason)` if it is malformed (then
    /// nothing of it is merged).
    pub fn insert(&mut self, jt: &JointTrajectory) -> Result<usize, String> {
        let parsed = trajectory_points(jt)?;
        let n = parsed.len();
        self.points.extend(parsed);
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
            Some((k0, p0)) if k1 > k0 => Some(interpolate((k0, &p0), (k1, &p1), t_ns)),
            _ => Some(p1),
        }
    }

    /// Whether the first buffered point lies after `t_ns`.
    pub fn starts_after(&self, t_ns: i64) -> bool {
        self.points
            .first_key_value()
            .is_some_and(|(k, _)| *k > t_ns)
    }

    /// Whether the buffer is empty.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// Drop everything, including the end-of-stream mark.
    pub fn clear(&mut self) {
        self.points.clear();
        self.end_of_stream = false;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::wire::{Duration, Header, JOINT_NAMES, JointTrajectoryPoint, Time};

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
        // A chunk with one bad point is refused as a whole.
        let mut nan = jt.clone();
        nan.header.stamp = Time::from_nanos(5_000_000);
        nan.points[1].velocities = vec![f64::NAN; 6];
        assert!(b.insert(&nan).is_err());
        assert!(!b.covers(5_000_000));
    }
}
