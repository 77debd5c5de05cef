//! The point the moments of a sweep are taken about.
//!
//! A moment depends on its reference point: about a point `P` at `p` from the one it was
//! computed about, `M_P = M − p × F`. The seed sums its quasi-steady moments about the fly's
//! c.g. with the wing joints at `J_L`, `J_R` from it (§4, §7.1) but gives no number for
//! them, and does not say about which point the RoboFly's sensor moments were taken. The
//! analysis therefore makes the point explicit: by default the midpoint of the wing joints
//! (the rig origin, where the seed's geometry puts the body origin), or any point given
//! relative to it in wing lengths `R`, in the seed's body axes (x to the head, y to the
//! right, z ventral) — the same fraction of `R` on the fly and on the robot, so a point of
//! the fly is the same point of the geometrically scaled robot. A pure wing-force change
//! `ΔF_x` moves a maneuver's `ΔM_y` by `−(Δz) ΔF_x` under a vertical shift `Δz`; the report
//! prints the point and, when it is not the joint midpoint, `M_y` about both.

use kinematics::wrench::Wrench;
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// Largest distance of a reference point from the joint midpoint, in wing lengths: a fly's
/// c.g. is within a body length (≈ one wing length) of its wing joints.
pub const MAX_OFFSET_R: f64 = 2.0;

/// The moment reference point of a sweep (`[moment_reference]` in the sweep file).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MomentReference {
    /// What the point is, as the report prints it (e.g. `"c.g. (assumed)"`).
    pub name: String,
    /// The point relative to the midpoint of the wing joints, in wing lengths `R`, body axes
    /// (x to the head, y to the right, z ventral); the key is `from_joints_R`.
    #[serde(rename = "from_joints_R")]
    pub from_joints_r: [f64; 3],
}

/// Name of the default reference point.
pub const JOINT_MIDPOINT: &str = "joint midpoint";

impl Default for MomentReference {
    fn default() -> Self {
        MomentReference {
            name: JOINT_MIDPOINT.into(),
            from_joints_r: [0.0; 3],
        }
    }
}

impl MomentReference {
    /// Whether this is the midpoint of the wing joints (the default).
    pub fn is_joint_midpoint(&self) -> bool {
        self.from_joints_r == [0.0; 3]
    }

    /// Check the values; the message names the key (`moment_reference.…`) and the bound.
    pub fn validate(&self) -> Result<(), String> {
        if self.name.trim().is_empty() || self.name.len() > 80 {
            return Err(format!(
                "moment_reference.name = {:?}: give 1-80 characters (the report prints it)",
                self.name
            ));
        }
        for (i, v) in self.from_joints_r.iter().enumerate() {
            if !(v.is_finite() && v.abs() <= MAX_OFFSET_R) {
                return Err(format!(
                    "moment_reference.from_joints_R[{i}] = {v}: a reference point must be \
                     within ±{MAX_OFFSET_R} wing lengths of the wing joints"
                ));
            }
        }
        if self.is_joint_midpoint() && self.name != JOINT_MIDPOINT {
            return Err(format!(
                "moment_reference.name = {:?} with from_joints_R = [0, 0, 0]: that point is the \
                 {JOINT_MIDPOINT}; give its offset or leave the name out",
                self.name
            ));
        }
        Ok(())
    }

    /// One line for reports: the point and where it is.
    pub fn describe(&self) -> String {
        if self.is_joint_midpoint() {
            format!("moments about the {JOINT_MIDPOINT} (the rig origin)")
        } else {
            let [x, y, z] = self.from_joints_r;
            format!(
                "moments about the {} at ({x:+.3}, {y:+.3}, {z:+.3}) R from the {JOINT_MIDPOINT} \
                 (body axes: x to the head, y right, z ventral)",
                self.name
            )
        }
    }
}

/// The same load about a point at `offset_m` from the one it is given about (same axes):
/// the force is unchanged, `M' = M − offset × F`.
pub fn about(w: &Wrench, offset_m: &Vector3<f64>) -> Wrench {
    Wrench {
        force_n: w.force_n,
        moment_nm: w.moment_nm - offset_m.cross(&w.force_n),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_force_through_the_new_point_has_no_moment_about_it() {
        // A force F applied at p has moment p × F about the origin and none about p.
        let p = Vector3::new(0.02, -0.01, 0.05);
        let f = Vector3::new(0.3, -1.1, 2.0);
        let w = Wrench {
            force_n: f,
            moment_nm: p.cross(&f),
        };
        let at_p = about(&w, &p);
        assert!(at_p.moment_nm.norm() < 1e-15, "{:?}", at_p.moment_nm);
        assert_eq!(at_p.force_n, f);
        // And back: the shift is a group action (shift by p then by −p is the identity).
        let back = about(&at_p, &-p);
        assert!((back.moment_nm - w.moment_nm).norm() < 1e-15);
    }

    #[test]
    fn a_vertical_shift_moves_pitch_by_minus_dz_times_fx() {
        // Seed body axes, z ventral: a point Δz below the joints gives
        // M_y' = M_y − (p × F)_y = M_y − (p_z F_x − p_x F_z) = M_y − Δz F_x.
        let p = Vector3::new(0.0, 0.0, 0.2);
        let w = Wrench {
            force_n: Vector3::new(1.5, 0.0, -3.0),
            moment_nm: Vector3::new(0.0, 0.7, 0.0),
        };
        let m = about(&w, &p).moment_nm;
        assert!((m.y - (0.7 - 0.2 * 1.5)).abs() < 1e-15, "{m:?}");
        assert_eq!((m.x, m.z), (0.0, 0.0));
    }

    #[test]
    fn bad_points_are_refused_by_key() {
        let mut r = MomentReference {
            name: "c.g.".into(),
            from_joints_r: [0.0, f64::NAN, 0.1],
        };
        let e = r.validate().expect_err("NaN");
        assert!(e.contains("moment_reference.from_joints_R[1] = NaN"), "{e}");
        r.from_joints_r = [0.0, 0.0, 3.0];
        assert!(
            r.validate()
                .expect_err("far")
                .contains("from_joints_R[2] = 3")
        );
        r.from_joints_r = [0.0; 3];
        assert!(r.validate().expect_err("named").contains("joint midpoint"));
        assert!(MomentReference::default().validate().is_ok());
    }
}
