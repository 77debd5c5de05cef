//! Body, stroke-plane and wing frames; wing orientation, angular velocity and angular
//! acceleration from the kinematic angles (φ, θ, η) and their time derivatives.
//!
//! # Frames (all right-handed, SI)
//! * **Body frame** `b` (seed §4.1): origin at the body reference point (the seed's c.g.),
//!   `x` forward (towards the head), `y` to the right (left joint → right joint), `z` ventral.
//! * **Stroke-plane frame** `s` (seed §4.3): the body frame turned about its `y` axis by the
//!   stroke-plane angle β (seed: β = −55°, i.e. the stroke-plane axes are the body axes pitched
//!   55° nose-down). Coordinates transform as `v_s = R_strk · v_b` with the seed's
//!   `R_strk = [[cos β, 0, −sin β], [0, 1, 0], [sin β, 0, cos β]]`. In hovering the stroke plane
//!   is roughly horizontal: `x_s` forward, `y_s` right, `z_s` down (gravity along `+z_s`).
//! * **Wing frame** `w` (one per wing, origin at the wing joint): `x_w` along the chord towards
//!   the leading edge, `y_w` along the span from root to tip, `z_w = x_w × y_w`.
//!   This is *not* the seed's wing frame: the seed's Appendix B uses sign flips per wing and a
//!   printed `R₁₈₀ = diag(1, −1, 1)`, which is a reflection, not a rotation. This module builds
//!   one consistent convention instead (the project's `INDEX.md`).
//!
//! # Kinematic angles (right wing)
//! The wing orientation in the stroke-plane frame is the Euler sequence
//!
//! ```text
//! R_sw,right(φ, θ, η) = R_z(φ) · R_x(−θ) · R_y(π − η)       (columns: x_w, y_w, z_w in s)
//! ```
//!
//! with `R_a(γ)` the right-handed rotation by γ about axis `a`. Hence
//! * span `y_w = (−sin φ cos θ, cos φ cos θ, −sin θ)`: φ > 0 puts the tip behind (towards
//!   `−x_s`, dorsal side), θ > 0 lifts it above the stroke plane (towards `−z_s`);
//! * at φ = θ = 0 the leading-edge chord direction is `x_w = (−cos η, 0, −sin η)`: η is measured
//!   from `−x_s` towards `−z_s` (up). η = 90° is a vertical chord with the leading edge up;
//!   the global wingbeat's η ≈ 126° in the downstroke (chord 54° from the stroke plane, leading
//!   edge forward and up) and ≈ 45° in the upstroke (leading edge backward and up).
//!
//! # Left wing: mirror image
//! With the reflection through the body symmetry plane `M = diag(1, −1, 1)` (the same matrix in
//! body and stroke-plane coordinates, since the stroke plane turns about `y`), the left wing
//! with angles (φ, θ, η) is the mirror image of the right wing with the same angles:
//! every point `p` of the right wing maps to `M p`. Its frame keeps the same meaning
//! (`x_w` leading edge, `y_w` root → tip, `z_w = x_w × y_w`), which makes it
//!
//! ```text
//! R_sw,left = M · R_sw,right · D,   D = diag(1, 1, −1)   (a proper rotation: det = +1)
//! ω_left    = −M · ω_right,        ω̇_left = −M · ω̇_right  (angular velocity is a pseudovector)
//! ```
//!
//! So the table coefficients give the geometric angles of either wing directly.
//!
//! # Angular velocity and acceleration (analytic)
//! For the right wing, with `x' = R_z(φ) e_x` and `y' = R_z(φ) R_x(−θ) e_y = y_w`:
//!
//! ```text
//! ω = φ̇ e_z − θ̇ x' − η̇ y_w
//! ω̇ = φ̈ e_z − θ̈ x' − η̈ y_w − θ̇ (φ̇ e_z × x') − η̇ ((φ̇ e_z − θ̇ x') × y_w)
//! ```
//!
//! in stroke-plane coordinates (relative to the body). Wing-frame components are `Rᵀω`, `Rᵀω̇`
//! (the frame rotates with ω, so `d(Rᵀω)/dt = Rᵀω̇`). Tests check `Ṙ Rᵀ = [ω]×` by finite
//! differences.

use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

use crate::wingbeat::{Wing, WingState};

/// The seed's stroke-plane angle β = −55° (§4.3), in radians.
pub const SEED_STROKE_PLANE_ANGLE_RAD: f64 = -55.0 * std::f64::consts::PI / 180.0;

/// Reflection through the body symmetry plane (`y → −y`), in body or stroke-plane coordinates.
pub fn mirror_matrix() -> Matrix3<f64> {
    Matrix3::from_diagonal(&Vector3::new(1.0, -1.0, 1.0))
}

/// Mirror a polar vector (position, velocity, force) through the body symmetry plane.
pub fn mirror_vector(v: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(v.x, -v.y, v.z)
}

/// Mirror a pseudovector (angular velocity, moment) through the body symmetry plane:
/// `−M v`.
pub fn mirror_pseudovector(v: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(-v.x, v.y, -v.z)
}

/// Right-handed rotation matrix about `x` by `a` (rad).
pub fn rot_x(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
}

/// Right-handed rotation matrix about `y` by `a` (rad).
pub fn rot_y(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c)
}

/// Right-handed rotation matrix about `z` by `a` (rad).
pub fn rot_z(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

/// The stroke plane: a fixed tilt of the stroke-plane frame about the body `y` axis.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StrokePlane {
    /// Stroke-plane angle β (rad); the seed's −55° is [`SEED_STROKE_PLANE_ANGLE_RAD`].
    pub angle_rad: f64,
}

impl Default for StrokePlane {
    fn default() -> Self {
        StrokePlane {
            angle_rad: SEED_STROKE_PLANE_ANGLE_RAD,
        }
    }
}

impl StrokePlane {
    /// A stroke plane at angle `angle_rad` (rad).
    pub fn new(angle_rad: f64) -> Self {
        StrokePlane { angle_rad }
    }

    /// The seed's `R_strk`: transforms coordinates from the body to the stroke-plane frame,
    /// `v_s = R_strk v_b`.
    pub fn body_to_stroke(&self) -> Matrix3<f64> {
        let (s, c) = self.angle_rad.sin_cos();
        Matrix3::new(c, 0.0, -s, 0.0, 1.0, 0.0, s, 0.0, c)
    }

    /// `R_strkᵀ`: transforms coordinates from the stroke-plane to the body frame.
    pub fn stroke_to_body(&self) -> Matrix3<f64> {
        self.body_to_stroke().transpose()
    }
}

/// Where the wings attach to the body and how the stroke plane is tilted.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BodyGeometry {
    /// The stroke plane (tilt about body `y`).
    pub stroke_plane: StrokePlane,
    /// Right wing joint position relative to the body origin, in body coordinates (m).
    /// The left joint is its mirror image `(x, −y, z)`.
    pub right_joint_body_m: Vector3<f64>,
}

impl BodyGeometry {
    /// The fly (Drosophila hydei) of the seed: β = −55°. The seed gives no numeric joint
    /// location (§4.1 only says the joints are tracked per video); this default assumes the
    /// joints 0.5 mm either side of the symmetry plane, level with the body origin.
    pub fn fly() -> Self {
        BodyGeometry {
            stroke_plane: StrokePlane::default(),
            right_joint_body_m: Vector3::new(0.0, 0.5e-3, 0.0),
        }
    }

    /// The RoboFly rig (§3.2): stroke axes parallel and 0.11 m apart, stroke plane horizontal
    /// and coincident with the "body" (rig) frame, β = 0.
    pub fn robot() -> Self {
        BodyGeometry {
            stroke_plane: StrokePlane::new(0.0),
            right_joint_body_m: Vector3::new(0.0, 0.055, 0.0),
        }
    }

    /// Joint position of `wing` relative to the body origin, body coordinates (m).
    pub fn joint_body_m(&self, wing: Wing) -> Vector3<f64> {
        match wing {
            Wing::Right => self.right_joint_body_m,
            Wing::Left => mirror_vector(&self.right_joint_body_m),
        }
    }

    /// Joint position of `wing` relative to the body origin, stroke-plane coordinates (m).
    pub fn joint_stroke_m(&self, wing: Wing) -> Vector3<f64> {
        self.stroke_plane.body_to_stroke() * self.joint_body_m(wing)
    }

    /// Midpoint of the two wing joints, body coordinates (m): the default load reference point.
    pub fn joint_midpoint_body_m(&self) -> Vector3<f64> {
        Vector3::new(self.right_joint_body_m.x, 0.0, self.right_joint_body_m.z)
    }
}

/// Orientation and motion of one wing relative to the body, in stroke-plane coordinates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WingPose {
    /// Which wing.
    pub wing: Wing,
    /// Rotation wing → stroke plane (`v_s = R v_w`); columns are `x_w` (leading-edge chord
    /// direction), `y_w` (span, root → tip), `z_w = x_w × y_w`, in stroke-plane coordinates.
    pub rotation: Matrix3<f64>,
    /// Wing angular velocity relative to the body, stroke-plane coordinates (rad/s).
    pub angular_velocity: Vector3<f64>,
    /// Wing angular acceleration relative to the body, stroke-plane coordinates (rad/s²).
    pub angular_acceleration: Vector3<f64>,
}

impl WingPose {
    /// Leading-edge chord direction `x_w` (unit, stroke-plane coordinates).
    pub fn chord_axis(&self) -> Vector3<f64> {
        self.rotation.column(0).into_owned()
    }
    /// Span direction `y_w`, root → tip (unit, stroke-plane coordinates).
    pub fn span_axis(&self) -> Vector3<f64> {
        self.rotation.column(1).into_owned()
    }
    /// Wing normal `z_w = x_w × y_w` (unit, stroke-plane coordinates).
    pub fn normal_axis(&self) -> Vector3<f64> {
        self.rotation.column(2).into_owned()
    }
    /// Angular velocity in wing-frame coordinates (rad/s).
    pub fn angular_velocity_wing(&self) -> Vector3<f64> {
        self.rotation.transpose() * self.angular_velocity
    }
    /// Angular acceleration in wing-frame coordinates (rad/s²).
    pub fn angular_acceleration_wing(&self) -> Vector3<f64> {
        self.rotation.transpose() * self.angular_acceleration
    }
    /// Rotation wing → body for a given stroke plane (`v_b = R_strkᵀ R v_w`).
    pub fn rotation_body(&self, plane: &StrokePlane) -> Matrix3<f64> {
        plane.stroke_to_body() * self.rotation
    }
    /// Angular velocity in body coordinates (rad/s).
    pub fn angular_velocity_body(&self, plane: &StrokePlane) -> Vector3<f64> {
        plane.stroke_to_body() * self.angular_velocity
    }
    /// Angular acceleration in body coordinates (rad/s²).
    pub fn angular_acceleration_body(&self, plane: &StrokePlane) -> Vector3<f64> {
        plane.stroke_to_body() * self.angular_acceleration
    }
}

/// Rotation wing → stroke plane of `wing` at angles φ, θ, η (rad).
pub fn wing_rotation(wing: Wing, phi: f64, theta: f64, eta: f64) -> Matrix3<f64> {
    let r = rot_z(phi) * rot_x(-theta) * rot_y(std::f64::consts::PI - eta);
    match wing {
        Wing::Right => r,
        Wing::Left => mirror_left(&r),
    }
}

/// `M R D` for `M = diag(1,−1,1)`, `D = diag(1,1,−1)`.
fn mirror_left(r: &Matrix3<f64>) -> Matrix3<f64> {
    let mut m = *r;
    for j in 0..3 {
        m[(1, j)] = -m[(1, j)];
    }
    for i in 0..3 {
        m[(i, 2)] = -m[(i, 2)];
    }
    m
}

/// Pose (orientation, angular velocity and acceleration relative to the body) of `wing`
/// from its angles and their time derivatives (`state.*[0..3]`: rad, rad/s, rad/s²).
pub fn wing_pose(wing: Wing, state: &WingState) -> WingPose {
    let [phi, dphi, ddphi, ..] = state.stroke;
    let [theta, dtheta, ddtheta, ..] = state.deviation;
    let [eta, deta, ddeta, ..] = state.rotation;
    let (sp, cp) = phi.sin_cos();
    let (st, ct) = theta.sin_cos();
    let ez = Vector3::new(0.0, 0.0, 1.0);
    let xp = Vector3::new(cp, sp, 0.0);
    let yw = Vector3::new(-sp * ct, cp * ct, -st);
    let omega = ez * dphi - xp * dtheta - yw * deta;
    let w1 = ez * dphi;
    let w2 = w1 - xp * dtheta;
    let omega_dot =
        ez * ddphi - xp * ddtheta - yw * ddeta - w1.cross(&xp) * dtheta - w2.cross(&yw) * deta;
    let r = wing_rotation(Wing::Right, phi, theta, eta);
    match wing {
        Wing::Right => WingPose {
            wing,
            rotation: r,
            angular_velocity: omega,
            angular_acceleration: omega_dot,
        },
        Wing::Left => WingPose {
            wing,
            rotation: mirror_left(&r),
            angular_velocity: mirror_pseudovector(&omega),
            angular_acceleration: mirror_pseudovector(&omega_dot),
        },
    }
}

/// Geometric angle of attack of a chord moving with velocity `velocity` (any frame, with
/// `chord` the leading-edge chord direction and `span` the span direction in the same frame):
/// the angle (rad, in `[0, π]`) between the chord-normal-plane part of the velocity and the
/// leading-edge direction. `0` means leading edge first, `π/2` broadside.
pub fn angle_of_attack(velocity: &Vector3<f64>, chord: &Vector3<f64>, span: &Vector3<f64>) -> f64 {
    let normal = chord.cross(span);
    let ux = velocity.dot(chord);
    let uz = velocity.dot(&normal);
    uz.abs().atan2(ux)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::wingbeat::{PerAngle, Wingbeat};
    use approx::assert_relative_eq;
    use proptest::prelude::*;
    use std::f64::consts::PI;

    fn state(phi: [f64; 3], theta: [f64; 3], eta: [f64; 3]) -> WingState {
        let d = |a: [f64; 3]| [a[0], a[1], a[2], 0.0, 0.0];
        PerAngle {
            stroke: d(phi),
            deviation: d(theta),
            rotation: d(eta),
        }
    }

    /// State along a smooth test trajectory `a(t) = a0 + a1 t + a2 t² + a3 sin(t)`.
    fn traj(c: &[[f64; 4]; 3], t: f64) -> WingState {
        let f = |k: &[f64; 4]| {
            [
                k[0] + k[1] * t + k[2] * t * t + k[3] * t.sin(),
                k[1] + 2.0 * k[2] * t + k[3] * t.cos(),
                2.0 * k[2] - k[3] * t.sin(),
                0.0,
                0.0,
            ]
        };
        PerAngle {
            stroke: f(&c[0]),
            deviation: f(&c[1]),
            rotation: f(&c[2]),
        }
    }

    fn skew_to_vec(m: &Matrix3<f64>) -> Vector3<f64> {
        Vector3::new(
            0.5 * (m[(2, 1)] - m[(1, 2)]),
            0.5 * (m[(0, 2)] - m[(2, 0)]),
            0.5 * (m[(1, 0)] - m[(0, 1)]),
        )
    }

    #[test]
    fn stroke_plane_matches_seed_matrix() {
        let p = StrokePlane::default();
        let r = p.body_to_stroke();
        let b = SEED_STROKE_PLANE_ANGLE_RAD;
        assert_relative_eq!(r[(0, 2)], -b.sin());
        assert_relative_eq!(r[(2, 0)], b.sin());
        // Stroke-plane x axis in body coordinates: forward and ventral (body pitched up).
        let xs_in_b = p.stroke_to_body() * Vector3::x();
        assert!(xs_in_b.x > 0.5 && xs_in_b.z > 0.8);
        assert_relative_eq!(r.determinant(), 1.0, epsilon = 1e-12);
    }

    #[test]
    fn angle_meaning_right_wing() {
        // φ > 0: tip behind; θ > 0: tip above the stroke plane (−z).
        let r = wing_rotation(Wing::Right, 0.5, 0.0, 1.0);
        assert!(r.column(1)[0] < 0.0 && r.column(1)[1] > 0.0);
        let r = wing_rotation(Wing::Right, 0.0, 0.3, 1.0);
        assert!(r.column(1)[2] < 0.0);
        // η from −x towards −z.
        let r = wing_rotation(Wing::Right, 0.0, 0.0, 126f64.to_radians());
        let c = r.column(0);
        assert!(c[0] > 0.0 && c[2] < 0.0);
        assert_relative_eq!(c[2].atan2(c[0]), -54f64.to_radians(), epsilon = 1e-12);
        for w in Wing::BOTH {
            let r = wing_rotation(w, 0.3, -0.2, 2.0);
            assert_relative_eq!(r.determinant(), 1.0, epsilon = 1e-12);
            assert_relative_eq!(
                (r.transpose() * r - Matrix3::identity()).norm(),
                0.0,
                epsilon = 1e-12
            );
        }
    }

    #[test]
    fn left_wing_is_mirror_image() {
        let s = state([0.7, 3.0, -20.0], [-0.2, 1.5, 4.0], [2.1, -9.0, 30.0]);
        let r = wing_pose(Wing::Right, &s);
        let l = wing_pose(Wing::Left, &s);
        // Points (a chord-offset point and the tip) map through M.
        let p_w = Vector3::new(0.3e-3, 2.0e-3, 0.0);
        assert_relative_eq!(
            l.rotation * p_w,
            mirror_vector(&(r.rotation * p_w)),
            epsilon = 1e-15
        );
        assert!(l.span_axis().y < 0.0 && r.span_axis().y > 0.0);
        // Velocity of a wing point is mirrored too.
        let v_r = r.angular_velocity.cross(&(r.rotation * p_w));
        let v_l = l.angular_velocity.cross(&(l.rotation * p_w));
        assert_relative_eq!(v_l, mirror_vector(&v_r), epsilon = 1e-12);
        // Left tip behind for φ > 0 as well.
        assert!(l.span_axis().x < 0.0);
    }

    #[test]
    fn global_wingbeat_like_aoa() {
        // Downstroke: wing moves forward (+x), η = 126° → AoA 54°.
        let r = wing_rotation(Wing::Right, 0.0, 0.0, 126f64.to_radians());
        let a = angle_of_attack(
            &Vector3::new(1.0, 0.0, 0.0),
            &r.column(0).into(),
            &r.column(1).into(),
        );
        assert_relative_eq!(a, 54f64.to_radians(), epsilon = 1e-12);
        // Upstroke: wing moves backward, η = 45° → AoA 45°.
        let r = wing_rotation(Wing::Right, 0.0, 0.0, 45f64.to_radians());
        let a = angle_of_attack(
            &Vector3::new(-1.0, 0.0, 0.0),
            &r.column(0).into(),
            &r.column(1).into(),
        );
        assert_relative_eq!(a, 45f64.to_radians(), epsilon = 1e-12);
    }

    #[test]
    fn sinusoidal_wingbeat_downstroke_moves_forward() {
        // φ decreases in the downstroke (tip moves from behind to in front).
        let wb = Wingbeat::sinusoidal(1.0, 0.5);
        let s = wb.wing_state(Wing::Right, 0.1);
        let p = wing_pose(Wing::Right, &s);
        let tip_vel = p.angular_velocity.cross(&p.span_axis());
        assert!(tip_vel.x > 0.0);
    }

    #[test]
    fn pure_stroke_rate_is_about_z() {
        let s = state([0.2, 5.0, 0.0], [0.0, 0.0, 0.0], [PI / 2.0, 0.0, 0.0]);
        let p = wing_pose(Wing::Right, &s);
        assert_relative_eq!(p.angular_velocity, Vector3::new(0.0, 0.0, 5.0));
        let p = wing_pose(Wing::Left, &s);
        assert_relative_eq!(p.angular_velocity, Vector3::new(0.0, 0.0, -5.0));
    }

    fn coeffs() -> impl Strategy<Value = [[f64; 4]; 3]> {
        let c = || {
            (-1.5f64..1.5, -3.0f64..3.0, -2.0f64..2.0, -1.0f64..1.0)
                .prop_map(|(a, b, c, d)| [a, b, c, d])
        };
        (c(), c(), c()).prop_map(|(a, b, c)| [a, b, c])
    }

    proptest! {
        #[test]
        fn angular_velocity_matches_finite_difference(c in coeffs(), t in -2.0f64..2.0,
                                                       left in any::<bool>()) {
            let wing = if left { Wing::Left } else { Wing::Right };
            let h = 1e-5;
            let pose = wing_pose(wing, &traj(&c, t));
            let rp = wing_pose(wing, &traj(&c, t + h)).rotation;
            let rm = wing_pose(wing, &traj(&c, t - h)).rotation;
            let rdot = (rp - rm) / (2.0 * h);
            let w_fd = skew_to_vec(&(rdot * pose.rotation.transpose()));
            prop_assert!((w_fd - pose.angular_velocity).norm() < 1e-7 * (1.0 + pose.angular_velocity.norm()),
                "fd {w_fd:?} vs {:?}", pose.angular_velocity);
            // Angular acceleration vs finite difference of ω.
            let wp = wing_pose(wing, &traj(&c, t + h)).angular_velocity;
            let wm = wing_pose(wing, &traj(&c, t - h)).angular_velocity;
            let wdot_fd = (wp - wm) / (2.0 * h);
            prop_assert!((wdot_fd - pose.angular_acceleration).norm()
                < 1e-6 * (1.0 + pose.angular_acceleration.norm()),
                "fd {wdot_fd:?} vs {:?}", pose.angular_acceleration);
        }

        #[test]
        fn mirror_symmetry_of_pose(c in coeffs(), t in -2.0f64..2.0) {
            let s = traj(&c, t);
            let r = wing_pose(Wing::Right, &s);
            let l = wing_pose(Wing::Left, &s);
            let m = mirror_matrix();
            prop_assert!((l.rotation - m * r.rotation * Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, -1.0))).norm() < 1e-14);
            prop_assert!((l.angular_velocity + m * r.angular_velocity).norm() < 1e-12);
            prop_assert!((l.angular_acceleration + m * r.angular_acceleration).norm() < 1e-12);
            prop_assert!((l.rotation.determinant() - 1.0).abs() < 1e-12);
        }
    }
}
