//! Momentum of the moving wings: the plate's own and the fluid's added-mass impulse.
//!
//! A wing turning about its fixed joint carries the linear and angular momentum of its plate
//! (mass `m`, centroid `c`, inertia `J` about the joint, [`WingMass`]) and, in a fluid, the
//! fluid impulse of potential flow around it ([`AddedMass`]: strip theory, flat plate, Kirchhoff).
//! The inertial and added-mass loads the wings exert on the rig are minus the rate of change of
//! that total momentum `Π = (P, L_O)`, so their mean over a window `[t₀, t₁]` is exactly
//! `−(Π(t₁) − Π(t₀))/(t₁ − t₀)`: zero over exactly periodic motion, and over a window whose end
//! state differs from its start state the bias that the window leaves on a mean load.
//!
//! Everything depends on the joint angles and rates only (no accelerations), so the momentum
//! can be computed from recorded joint states of a real rig as well as of the simulator.
//!
//! ```
//! use rig_model::{HardwareConfig, WingMomentum};
//! let m = WingMomentum::new(&HardwareConfig::default()).unwrap();
//! // At rest: no momentum.
//! let rest = m.of_joints(&[0.0, 0.0, 1.5, 0.0, 0.0, 1.5], &[0.0; 6]);
//! assert_eq!(rest.linear.norm() + rest.angular.norm(), 0.0);
//! // Both wings stroking, broadside (η = 90°): momentum along the stroke.
//! let h = std::f64::consts::FRAC_PI_2;
//! let fwd = m.of_joints(&[0.0, 0.0, h, 0.0, 0.0, h], &[1.0, 0.0, 0.0, 1.0, 0.0, 0.0]);
//! assert!(fwd.linear.norm() > 0.0);
//! ```

use kinematics::frames::{WingPose, wing_pose};
use kinematics::planform::BladeElement;
use kinematics::wingbeat::{Wing, WingState};
use nalgebra::{Matrix3, Vector3};

use crate::config::{ConfigError, RigHardware};
use crate::geometry::{RigGeometry, WingMass};

/// Strip-theory added mass of one flat-plate wing turning about its joint.
///
/// Per blade element (radius `r`, chord `c`, width `Δr`, mid-chord `x_mc = (f − ½)c` ahead of
/// the span axis for a pitch axis `f` chords behind the leading edge): the flat plate's
/// `m_e = (π/4)ρc²Δr` for translation normal to the plate and `I_e = (π/128)ρc⁴Δr` for pitch
/// about the mid-chord. The normal velocity of the mid-chord is `u_n = ω_x r − ω_y x_mc`
/// (wing frame), so the fluid impulse is linear in the wing-frame angular velocity `ω`:
/// `P = Σ m_e u_n ẑ`, `L_O = A ω` with `A = Σ m_e g gᵀ + Σ I_e ŷŷᵀ`, `g = (r, −x_mc, 0)`.
/// Sources: Newman, *Marine Hydrodynamics* (1977) §4.13; Whitney & Wood 2010, *J. Fluid Mech.*
/// 660:197.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AddedMass {
    /// `Σ m_e r` (kg·m).
    pub m_r: f64,
    /// `Σ m_e x_mc` (kg·m).
    pub m_x: f64,
    /// `Σ m_e r²` (kg·m²).
    pub m_rr: f64,
    /// `Σ m_e r x_mc` (kg·m²).
    pub m_rx: f64,
    /// `Σ m_e x_mc²` (kg·m²).
    pub m_xx: f64,
    /// `Σ I_e` (kg·m²).
    pub i_pitch: f64,
}

impl AddedMass {
    /// The sums of a plate of `elements` in a fluid of density `rho_fluid` (kg/m³), pitch axis
    /// `f` chords behind the leading edge. Zero without fluid.
    pub fn plate(elements: &[BladeElement], rho_fluid: f64, f: f64) -> Self {
        let mut a = AddedMass::default();
        for e in elements {
            let m = 0.25 * std::f64::consts::PI * rho_fluid * e.chord_m * e.chord_m * e.width_m;
            let x = (f - 0.5) * e.chord_m;
            let r = e.radius_m;
            a.m_r += m * r;
            a.m_x += m * x;
            a.m_rr += m * r * r;
            a.m_rx += m * r * x;
            a.m_xx += m * x * x;
            a.i_pitch += std::f64::consts::PI / 128.0 * rho_fluid * e.chord_m.powi(4) * e.width_m;
        }
        a
    }

    /// Linear impulse `P` and angular impulse about the joint `L_O = A ω` of the fluid for a
    /// wing-frame angular velocity `w` (wing frame; kg·m/s, kg·m²/s).
    pub fn impulse_wing(&self, w: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
        let pz = self.m_r * w.x - self.m_x * w.y;
        let lx = self.m_rr * w.x - self.m_rx * w.y;
        let ly = -self.m_rx * w.x + self.m_xx * w.y + self.i_pitch * w.y;
        (Vector3::new(0.0, 0.0, pz), Vector3::new(lx, ly, 0.0))
    }

    /// The added-mass tensor `A` about the joint, wing frame (kg·m²); the fluid's kinetic
    /// energy is `½ωᵀAω`.
    pub fn tensor(&self) -> Matrix3<f64> {
        Matrix3::new(
            self.m_rr,
            -self.m_rx,
            0.0,
            -self.m_rx,
            self.m_xx + self.i_pitch,
            0.0,
            0.0,
            0.0,
            0.0,
        )
    }
}

/// Linear and angular momentum (kg·m/s, kg·m²/s), stroke-plane coordinates, angular about the
/// rig origin (the midpoint of the wing joints).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Momentum {
    /// Linear momentum `P` (kg·m/s).
    pub linear: Vector3<f64>,
    /// Angular momentum `L_O` about the rig origin (kg·m²/s).
    pub angular: Vector3<f64>,
}

impl Momentum {
    /// `[Px, Py, Pz, Lx, Ly, Lz]`.
    pub fn to_array(&self) -> [f64; 6] {
        [
            self.linear.x,
            self.linear.y,
            self.linear.z,
            self.angular.x,
            self.angular.y,
            self.angular.z,
        ]
    }
}

impl std::ops::Add for Momentum {
    type Output = Momentum;
    fn add(self, o: Momentum) -> Momentum {
        Momentum {
            linear: self.linear + o.linear,
            angular: self.angular + o.angular,
        }
    }
}

impl std::ops::Sub for Momentum {
    type Output = Momentum;
    fn sub(self, o: Momentum) -> Momentum {
        Momentum {
            linear: self.linear - o.linear,
            angular: self.angular - o.angular,
        }
    }
}

/// The momentum of both wings of a rig (plate + added mass) from their joint states.
#[derive(Debug, Clone, PartialEq)]
pub struct WingMomentum {
    geometry: RigGeometry,
    mass: WingMass,
    added: AddedMass,
}

impl WingMomentum {
    /// From the rig's hardware (wing plate, fluid, joints).
    pub fn new(cfg: &impl RigHardware) -> Result<Self, ConfigError> {
        let w = cfg.wing();
        let elements = w
            .planform
            .blade_elements(w.n_elements)
            .map_err(|e| ConfigError::Planform(e.to_string()))?;
        let f = w.pitch_axis_from_leading_edge;
        Ok(WingMomentum {
            geometry: RigGeometry::new(cfg),
            mass: WingMass::plate(&elements, w.thickness_m, w.density_kg_m3, f),
            added: AddedMass::plate(&elements, cfg.fluid().density_kg_m3, f),
        })
    }

    /// Mass properties of one wing plate.
    pub fn wing_mass(&self) -> &WingMass {
        &self.mass
    }

    /// Added mass of one wing.
    pub fn added_mass(&self) -> &AddedMass {
        &self.added
    }

    /// The plate's momentum of `wing` in `pose`: `P = R(m ω×c)`, `L_O = R(Jω) + j × P`
    /// (`j` the joint), stroke-plane coordinates about the rig origin.
    pub fn plate(&self, wing: Wing, pose: &WingPose) -> Momentum {
        let r = pose.rotation;
        let w = pose.angular_velocity_wing();
        let p = r * (w.cross(&self.mass.centroid_m) * self.mass.mass_kg);
        Momentum {
            linear: p,
            angular: r * (self.mass.inertia_joint * w) + self.joint(wing).cross(&p),
        }
    }

    /// The fluid's added-mass impulse of `wing` in `pose`, stroke-plane coordinates about the
    /// rig origin. The Kirchhoff added-mass load is minus its time derivative.
    pub fn added(&self, wing: Wing, pose: &WingPose) -> Momentum {
        let (p, l) = self.added.impulse_wing(&pose.angular_velocity_wing());
        let ps = pose.rotation * p;
        Momentum {
            linear: ps,
            angular: pose.rotation * l + self.joint(wing).cross(&ps),
        }
    }

    /// Plate + added-mass momentum of `wing` in `pose`.
    pub fn wing(&self, wing: Wing, pose: &WingPose) -> Momentum {
        self.plate(wing, pose) + self.added(wing, pose)
    }

    /// Total momentum of both wings at joint angles `position` (rad) and rates `velocity`
    /// (rad/s), each in joint order stroke, deviation, rotation of the left, then the right
    /// wing.
    pub fn of_joints(&self, position: &[f64; 6], velocity: &[f64; 6]) -> Momentum {
        Wing::BOTH
            .into_iter()
            .enumerate()
            .map(|(k, wing)| {
                let o = 3 * k;
                let mut s = WingState::default();
                s.stroke[..2].copy_from_slice(&[position[o], velocity[o]]);
                s.deviation[..2].copy_from_slice(&[position[o + 1], velocity[o + 1]]);
                s.rotation[..2].copy_from_slice(&[position[o + 2], velocity[o + 2]]);
                self.wing(wing, &wing_pose(wing, &s))
            })
            .fold(Momentum::default(), |a, b| a + b)
    }

    /// The joint of `wing`, stroke-plane coordinates (m).
    fn joint(&self, wing: Wing) -> Vector3<f64> {
        self.geometry.body.joint_stroke_m(wing)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::HardwareConfig;
    use approx::assert_relative_eq;

    #[test]
    fn a_broadside_stroke_has_the_plate_and_the_fluid_momentum_of_the_elements() {
        // Right wing at φ = θ = 0, η = 90° (plate vertical, normal along the stroke), stroke
        // rate ω: every element moves with r·ω along the normal; no fluid → plate only.
        let cfg = HardwareConfig::default();
        let m = WingMomentum::new(&cfg).unwrap();
        let el = cfg
            .wing
            .planform
            .blade_elements(cfg.wing.n_elements)
            .unwrap();
        let (rho, rho_p, t) = (
            cfg.fluid.density_kg_m3,
            cfg.wing.density_kg_m3,
            cfg.wing.thickness_m,
        );
        let omega = 0.7;
        let h = std::f64::consts::FRAC_PI_2;
        let mut s = WingState::default();
        s.rotation[0] = h;
        s.stroke[1] = omega;
        let pose = wing_pose(Wing::Right, &s);
        let got = m.wing(Wing::Right, &pose);
        // Σ (plate mass + (π/4)ρc²) Δr · r ω, along the direction of motion (ez × span).
        let dir = Vector3::z().cross(&pose.span_axis());
        let expect: f64 = el
            .iter()
            .map(|e| {
                (rho_p * t * e.chord_m + 0.25 * std::f64::consts::PI * rho * e.chord_m.powi(2))
                    * e.width_m
                    * e.radius_m
                    * omega
            })
            .sum();
        assert_relative_eq!(got.linear.dot(&dir), expect, max_relative = 1e-12);
        assert_relative_eq!(got.linear.norm(), expect, max_relative = 1e-12);
    }

    #[test]
    fn the_wings_momentum_is_zero_at_rest_and_mirror_symmetric() {
        let m = WingMomentum::new(&HardwareConfig::default()).unwrap();
        let q = [0.4, 0.1, 1.2, 0.4, 0.1, 1.2];
        assert_eq!(m.of_joints(&q, &[0.0; 6]), Momentum::default());
        // Mirror-image motion of the two wings: no sideways momentum, no roll or yaw.
        let v = [1.0, -0.3, 2.0, 1.0, -0.3, 2.0];
        let p = m.of_joints(&q, &v);
        assert!(p.linear.norm() > 0.0);
        for k in [1, 3, 5] {
            assert!(
                p.to_array()[k].abs() < 1e-15 * p.linear.norm().max(1.0),
                "{p:?}"
            );
        }
    }
}
