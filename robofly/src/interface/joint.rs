//! Joint-space types shared by the controller and the rig.

/// Number of joints: stroke, deviation and rotation of the left, then the right wing, in
/// [`crate::wire::JOINT_NAMES`] order.
pub const JOINTS: usize = 6;

/// One joint-space setpoint.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct JointSetpoint {
    /// Joint angles (rad), in [`crate::wire::JOINT_NAMES`] order.
    pub position: [f64; JOINTS],
    /// Joint rates (rad/s).
    pub velocity: [f64; JOINTS],
    /// Joint accelerations (rad/s²).
    pub acceleration: [f64; JOINTS],
}

/// The points of a setpoint chunk by absolute rig time (ns), joints reordered by name into
/// [`crate::wire::JOINT_NAMES`] order, missing rates and accelerations taken as 0: what the
/// rig executes of it (its look-ahead buffer and the analysis of a recording read chunks with
/// this one function). `Err(reason)` for a malformed chunk (a joint missing, a point of the
/// wrong size, a value not finite, a time that overflows); the rig refuses such a chunk whole.
#[allow(clippy::needless_range_loop)]
pub fn trajectory_points(
    jt: &crate::wire::JointTrajectory,
) -> Result<Vec<(i64, JointSetpoint)>, String> {
    use crate::wire::JOINT_NAMES;
    let names: Vec<&str> = jt.joint_names.iter().map(String::as_str).collect();
    let mut idx = [0usize; JOINTS];
    for (j, name) in JOINT_NAMES.iter().enumerate() {
        idx[j] = names
            .iter()
            .position(|n| n == name)
            .ok_or_else(|| format!("joint {name} missing from joint_names {names:?}"))?;
    }
    let base = jt.header.stamp.as_nanos();
    let mut parsed = Vec::with_capacity(jt.points.len());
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
            if !(sp.position[j].is_finite()
                && sp.velocity[j].is_finite()
                && sp.acceleration[j].is_finite())
            {
                return Err(format!("point {k} joint {} is not finite", JOINT_NAMES[j]));
            }
        }
        let t = base
            .checked_add(p.time_from_start.as_nanos())
            .ok_or_else(|| format!("point {k}: time overflows"))?;
        parsed.push((t, sp));
    }
    Ok(parsed)
}

/// The setpoint at `t_ns` between the buffered points `(k0, p0)` and `(k1, p1)`,
/// `k0 < t_ns ≤ k1`: position, rate and acceleration each linear in time (how the rig executes
/// a setpoint stream at its own step rate).
#[allow(clippy::needless_range_loop)]
pub fn interpolate(
    (k0, p0): (i64, &JointSetpoint),
    (k1, p1): (i64, &JointSetpoint),
    t_ns: i64,
) -> JointSetpoint {
    let w = (t_ns - k0) as f64 / (k1 - k0) as f64;
    let mut sp = JointSetpoint::default();
    for j in 0..JOINTS {
        sp.position[j] = p0.position[j] + w * (p1.position[j] - p0.position[j]);
        sp.velocity[j] = p0.velocity[j] + w * (p1.velocity[j] - p0.velocity[j]);
        sp.acceleration[j] = p0.acceleration[j] + w * (p1.acceleration[j] - p0.acceleration[j]);
    }
    sp
}

/// A quintic blend from (p0, v0, a0) to (p1, 0, 0) over `dur_s` (s), evaluated at `t_s`
/// (clamped to `[0, dur_s]`): the smooth stop of the rig and the controller's return to the
/// park pose. Position, rate and acceleration are continuous at both ends.
// The joint loop indexes several per-joint arrays at once; an index reads clearer than zips.
#[allow(clippy::needless_range_loop)]
pub fn quintic_to_rest(
    from: &JointSetpoint,
    to: &[f64; JOINTS],
    dur_s: f64,
    t_s: f64,
) -> JointSetpoint {
    let t = t_s.clamp(0.0, dur_s);
    let d = dur_s;
    let mut out = JointSetpoint::default();
    for j in 0..JOINTS {
        let (p0, v0, a0, p1) = (
            from.position[j],
            from.velocity[j],
            from.acceleration[j],
            to[j],
        );
        let c1 = v0;
        let c2 = a0 / 2.0;
        let h = p1 - p0 - v0 * d - a0 * d * d / 2.0;
        let hv = -v0 - a0 * d;
        let ha = -a0;
        let c3 = (20.0 * h - 8.0 * hv * d + ha * d * d) / (2.0 * d.powi(3));
        let c4 = (-30.0 * h + 14.0 * hv * d - 2.0 * ha * d * d) / (2.0 * d.powi(4));
        let c5 = (12.0 * h - 6.0 * hv * d + ha * d * d) / (2.0 * d.powi(5));
        out.position[j] = p0 + t * (c1 + t * (c2 + t * (c3 + t * (c4 + t * c5))));
        out.velocity[j] = c1 + t * (2.0 * c2 + t * (3.0 * c3 + t * (4.0 * c4 + t * 5.0 * c5)));
        out.acceleration[j] = 2.0 * c2 + t * (6.0 * c3 + t * (12.0 * c4 + t * 20.0 * c5));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quintic_starts_and_ends_where_it_should() {
        let from = JointSetpoint {
            position: [0.5; JOINTS],
            velocity: [2.0; JOINTS],
            acceleration: [-3.0; JOINTS],
        };
        let to = [0.1; JOINTS];
        let a = quintic_to_rest(&from, &to, 1.0, 0.0);
        let b = quintic_to_rest(&from, &to, 1.0, 1.0);
        for j in 0..JOINTS {
            assert!((a.position[j] - 0.5).abs() < 1e-12);
            assert!((a.velocity[j] - 2.0).abs() < 1e-12);
            assert!((a.acceleration[j] + 3.0).abs() < 1e-12);
            assert!((b.position[j] - 0.1).abs() < 1e-12);
            assert!(b.velocity[j].abs() < 1e-9);
            assert!(b.acceleration[j].abs() < 1e-9);
        }
    }
}
