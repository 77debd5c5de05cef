//! Joint trajectories as functions of robot time: a wingbeat on the robot time base, test
//! sinusoids, and a wingbeat entered smoothly from rest.

// Joint loops index several per-joint arrays at once; indices read clearer than zips.
#![allow(clippy::needless_range_loop)]

use kinematics::wingbeat::{Angle, Wing, Wingbeat};
use robofly_io::joint::{JOINTS, JointSetpoint};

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

/// A wingbeat entered smoothly from a pose at rest: over `blend_s` the motion is
/// `q = from + s(τ)·(w(t − blend_s) − from)` with the smoothstep `s = 10τ³ − 15τ⁴ + 6τ⁵`,
/// `τ = t/blend_s`, then the wingbeat `w` itself. It starts at rest (`s = s' = s'' = 0`), meets
/// the wingbeat with matching rate and acceleration (`s = 1`, `s' = s'' = 0`), and never leaves
/// the range between the rest pose and the wingbeat's angles (no overshoot).
pub struct BlendedTrajectory {
    from: [f64; JOINTS],
    blend_s: f64,
    wingbeat: WingbeatTrajectory,
}

impl BlendedTrajectory {
    /// Blend from `from` into `wingbeat` played at `robot_frequency_hz`.
    pub fn new(
        from: [f64; JOINTS],
        blend_s: f64,
        wingbeat: &Wingbeat,
        robot_frequency_hz: f64,
    ) -> Self {
        BlendedTrajectory {
            from,
            blend_s,
            wingbeat: WingbeatTrajectory::new(wingbeat, robot_frequency_hz),
        }
    }
}

impl JointTrajectorySource for BlendedTrajectory {
    fn sample(&self, t_s: f64) -> JointSetpoint {
        let w = self.wingbeat.sample(t_s - self.blend_s);
        if t_s >= self.blend_s {
            return w;
        }
        let tt = self.blend_s;
        let tau = (t_s / tt).max(0.0);
        let s = tau * tau * tau * (10.0 + tau * (-15.0 + 6.0 * tau));
        let ds = 30.0 * tau * tau * (1.0 - tau) * (1.0 - tau) / tt;
        let dds = 60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau) / (tt * tt);
        let mut sp = JointSetpoint::default();
        for j in 0..JOINTS {
            let d = w.position[j] - self.from[j];
            sp.position[j] = self.from[j] + s * d;
            sp.velocity[j] = ds * d + s * w.velocity[j];
            sp.acceleration[j] = dds * d + 2.0 * ds * w.velocity[j] + s * w.acceleration[j];
        }
        sp
    }
}

/// One segment of a stream: a wingbeat entered smoothly from the park pose
/// ([`BlendedTrajectory`]) over `blend_s`, played for `wingbeats` periods, then faded back to
/// rest in the park pose over `blend_out_s`: `q = park + (1 − s(τ))·(w(t) − park)` with the
/// same smoothstep `s` as the blend in — the mirror image of entering, so it never leaves the
/// range between the park pose and the wingbeat's angles (no overshoot past a joint limit)
/// and ends at rest (`s = 1`, `s' = s'' = 0`).
pub struct SegmentTrajectory {
    /// Rest in the park pose before the blend (s).
    rest_s: f64,
    blended: BlendedTrajectory,
    park: [f64; JOINTS],
    out_at_s: f64,
    blend_out_s: f64,
}

impl SegmentTrajectory {
    /// The segment of `wingbeat` at `robot_frequency_hz` (Hz) from and to `park` (rad).
    pub fn new(
        park: [f64; JOINTS],
        blend_s: f64,
        wingbeat: &Wingbeat,
        robot_frequency_hz: f64,
        wingbeats: usize,
        blend_out_s: f64,
    ) -> Self {
        SegmentTrajectory {
            rest_s: 0.0,
            blended: BlendedTrajectory::new(park, blend_s, wingbeat, robot_frequency_hz),
            park,
            out_at_s: blend_s + wingbeats as f64 / robot_frequency_hz,
            blend_out_s,
        }
    }

    /// The same segment after `rest_s` (s) at rest in the park pose (the sensor's zero is
    /// taken there).
    pub fn after_rest(self, rest_s: f64) -> Self {
        SegmentTrajectory {
            rest_s: rest_s.max(0.0),
            ..self
        }
    }

    /// Length of the segment (s of robot time).
    pub fn duration_s(&self) -> f64 {
        self.rest_s + self.out_at_s + self.blend_out_s
    }
}

impl JointTrajectorySource for SegmentTrajectory {
    fn sample(&self, t_s: f64) -> JointSetpoint {
        if t_s < self.rest_s {
            return JointSetpoint {
                position: self.park,
                ..JointSetpoint::default()
            };
        }
        let t_s = t_s - self.rest_s;
        let w = self.blended.sample(t_s);
        if t_s <= self.out_at_s {
            return w;
        }
        let tt = self.blend_out_s;
        let tau = ((t_s - self.out_at_s) / tt).min(1.0);
        let s = tau * tau * tau * (10.0 + tau * (-15.0 + 6.0 * tau));
        let ds = 30.0 * tau * tau * (1.0 - tau) * (1.0 - tau) / tt;
        let dds = 60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau) / (tt * tt);
        let (g, dg, ddg) = (1.0 - s, -ds, -dds);
        let mut sp = JointSetpoint::default();
        for j in 0..JOINTS {
            let d = w.position[j] - self.park[j];
            sp.position[j] = self.park[j] + g * d;
            sp.velocity[j] = dg * d + g * w.velocity[j];
            sp.acceleration[j] = ddg * d + 2.0 * dg * w.velocity[j] + g * w.acceleration[j];
        }
        sp
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use kinematics::fit::periodic_closure;

    #[test]
    fn blend_starts_at_rest_and_meets_the_wingbeat() {
        let wb = kinematics::seed::global_wingbeat();
        let wb = periodic_closure(&wb).expect("closure");
        let park = [0.0, 0.0, 1.5, 0.0, 0.0, 1.5];
        let b = BlendedTrajectory::new(park, 3.0, &wb, 0.27);
        let s0 = b.sample(0.0);
        assert_eq!(s0.position, park);
        assert!(s0.velocity.iter().all(|v| v.abs() < 1e-12));
        let w = WingbeatTrajectory::new(&wb, 0.27).sample(0.0);
        let e = b.sample(3.0 - 1e-9);
        for j in 0..JOINTS {
            assert!((e.position[j] - w.position[j]).abs() < 1e-6);
            assert!((e.velocity[j] - w.velocity[j]).abs() < 1e-5);
            assert!((e.acceleration[j] - w.acceleration[j]).abs() < 1e-3);
        }
    }

    #[test]
    fn a_segment_ends_at_rest_in_the_park_pose_without_a_jump() {
        let wb = periodic_closure(&kinematics::seed::global_wingbeat()).expect("closure");
        let park = [0.0, 0.0, 1.5, 0.0, 0.0, 1.5];
        let s = SegmentTrajectory::new(park, 3.0, &wb, 0.26, 2, 2.0);
        let t_out = 3.0 + 2.0 / 0.26;
        assert!((s.duration_s() - (t_out + 2.0)).abs() < 1e-12);
        let (a, b) = (s.sample(t_out - 1e-7), s.sample(t_out + 1e-7));
        for j in 0..JOINTS {
            assert!((a.position[j] - b.position[j]).abs() < 1e-5);
            assert!((a.velocity[j] - b.velocity[j]).abs() < 1e-4);
        }
        let end = s.sample(s.duration_s());
        for j in 0..JOINTS {
            assert!((end.position[j] - park[j]).abs() < 1e-12);
            assert!(end.velocity[j].abs() < 1e-9 && end.acceleration[j].abs() < 1e-9);
        }
        // With a rest first: at rest in the park pose through it, then the same segment, late.
        let r = SegmentTrajectory::new(park, 3.0, &wb, 0.26, 2, 2.0).after_rest(2.0);
        assert!((r.duration_s() - (s.duration_s() + 2.0)).abs() < 1e-12);
        for t in [0.0, 1.0, 1.999] {
            let p = r.sample(t);
            assert_eq!(p.position, park);
            assert!(p.velocity.iter().chain(&p.acceleration).all(|v| *v == 0.0));
        }
        for t in [2.0, 3.5, 9.0, r.duration_s()] {
            assert_eq!(r.sample(t).position, s.sample(t - 2.0).position);
        }
    }
}
