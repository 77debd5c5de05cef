//! The truth model of the loads on the sensor.
//!
//! Per wing, in stroke-plane coordinates about the wing joint, then summed in the rig frame and
//! transformed to the sensor frame ([`RigGeometry::to_sensor`]):
//!
//! * **Quasi-steady** translational + rotational forces: [`kinematics::quasi_steady::QsModel`],
//!   unchanged (with every extra off the rig's hydrodynamic load *is* the QS prediction).
//! * **Moving centre of pressure** (Dickinson, Lehmann & Sane 1999, Science 284:1954): the
//!   translational force of each element acts at `x̂_cp = 0.82·α̂/π + 0.05` chords behind the
//!   leading edge instead of on the span axis: extra pitching moment `−c(f − x̂_cp)·F_z` about
//!   the span axis per element (`f`: pitch axis behind the leading edge, in chords).
//! * **Wagner lag** of the circulatory (translational) load, wing frame: every change of the
//!   QS translational load builds up with Wagner's indicial function in R. T. Jones' (1938)
//!   form `Φ(s) = 1 − 0.165e^{−0.0455s} − 0.335e^{−0.3s}` (half at once, the rest through two
//!   first-order lags), over semichords travelled `ds/dt = 2U(r₂)/c̄`.
//! * **Added mass** (Sane & Dickinson 2002, J. Exp. Biol. 205:1087, their eq. for `F_a`,
//!   per element): normal force `−(π/4)ρc²Δr·u̇_n` at mid-chord, with `u̇_n` the rate of the
//!   normal velocity of the mid-chord point in the wing frame, `u̇_n = ω̇_x r − ω̇_y x_mc`
//!   (wing-frame components; the centripetal terms cancel), plus the pure pitching couple
//!   `−(π/128)ρc⁴Δr·ω̇_y`. For a flat stroke with pitch this is S&D's
//!   `ρπc²/4·(φ̈ sin α + φ̇ α̇ cos α)·r` and `−ρπc³/16·α̈` terms (axis at quarter chord).
//! * **Wing inertia**: `F = −m a_c`, `M_O = −(J ω̇ + ω × Jω)` (Euler, wing frame, about the
//!   joint) with the plate's mass and inertia tensor from the planform.
//! * **Gravity and buoyancy**: `(m − ρ_f V) g` at the plate's centroid.

use kinematics::frames::WingPose;
use kinematics::quasi_steady::{
    BodyMotion, CoefficientTable, ForceCoefficients, QsConfig, QsModel, RotationalRate, SEED_C_ROT,
};
use kinematics::wingbeat::{PerWing, Wing, WingState};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::config::{ConfigError, RigConfig};
pub use rig_model::geometry::{RigGeometry, WingMass, Wrench};

/// The per-wing contributions at one instant (stroke-plane coordinates, about the rig origin).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct LoadParts {
    /// Quasi-steady (translational + rotational), after the Wagner lag and centre-of-pressure
    /// terms when they are on (N, N·m).
    pub hydrodynamic: Wrench,
    /// Added mass (N, N·m).
    pub added_mass: Wrench,
    /// Wing inertia (N, N·m).
    pub inertia: Wrench,
    /// Gravity and buoyancy (N, N·m).
    pub gravity_buoyancy: Wrench,
}

impl LoadParts {
    /// Sum of all parts.
    pub fn total(&self) -> Wrench {
        self.hydrodynamic + self.added_mass + self.inertia + self.gravity_buoyancy
    }
}

/// Precomputed truth model.
#[derive(Debug, Clone)]
pub struct LoadModel {
    truth: crate::config::TruthConfig,
    geometry: RigGeometry,
    qs: Option<QsModel>,
    table: CoefficientTable,
    mass: WingMass,
    rho_fluid: f64,
    /// Centre-of-pressure sums `Σ ½ρcΔr·r²·c(f − 0.05)` and `Σ ½ρcΔr·r²·(−0.82c/π)`.
    cop: [f64; 2],
    /// Added-mass sums in the wing frame: Σk r, Σk x, Σk r², Σk r x, Σk x², couple.
    am: [f64; 6],
    /// Wagner: r₂ (m) and mean chord c̄ (m).
    r2_m: f64,
    mean_chord_m: f64,
    /// Wagner state per wing (translational force and joint moment, wing frame).
    lag: PerWing<WagnerState>,
}

/// R. T. Jones' (1938) approximation of Wagner's function,
/// `Φ(s) = 1 − 0.165 e^{−0.0455 s} − 0.335 e^{−0.3 s}`, `s` in semichords travelled.
const WAGNER_A: [f64; 2] = [0.165, 0.335];
const WAGNER_B: [f64; 2] = [0.0455, 0.3];

/// Lag states of the six wing-frame translational components.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct WagnerState {
    prev: [f64; 6],
    y1: [f64; 6],
    y2: [f64; 6],
}

/// `e^{−x}` for `x ≥ 0`; a 5th-order series below 0.01 (error < 2·10⁻¹⁵), `exp` above.
#[inline]
fn exp_neg(x: f64) -> f64 {
    if x < 0.01 {
        1.0 - x * (1.0 - x * (0.5 - x * (1.0 / 6.0 - x * (1.0 / 24.0 - x / 120.0))))
    } else {
        (-x).exp()
    }
}

/// Fast `atan(q)` for `q ∈ [0, 1]` (absolute error < 2·10⁻⁶ rad).
fn atan01(q: f64) -> f64 {
    let q2 = q * q;
    q * (0.999_977_26
        + q2 * (-0.332_623_47
            + q2 * (0.193_543_46 + q2 * (-0.116_432_87 + q2 * (0.052_653_32 - 0.011_721_20 * q2)))))
}

impl LoadModel {
    /// Build from the rig configuration.
    pub fn new(cfg: &RigConfig) -> Result<Self, ConfigError> {
        let geometry = RigGeometry::new(cfg);
        let rho = cfg.fluid.density_kg_m3;
        let elements = cfg
            .wing
            .planform
            .blade_elements(cfg.wing.n_elements)
            .map_err(|e| ConfigError::Planform(e.to_string()))?;
        let qs = if rho > 0.0 {
            Some(
                QsModel::new(Self::qs_config(cfg))
                    .map_err(|e| ConfigError::Planform(e.to_string()))?,
            )
        } else {
            None
        };
        let f = cfg.wing.pitch_axis_from_leading_edge;
        let mass = WingMass::plate(&elements, cfg.wing.thickness_m, cfg.wing.density_kg_m3, f);
        let mut cop = [0.0; 2];
        for e in &elements {
            let k = 0.5 * rho * e.chord_m * e.width_m * e.radius_m * e.radius_m;
            cop[0] += k * e.chord_m * (f - 0.05);
            cop[1] += k * (-e.chord_m * 0.82 / std::f64::consts::PI);
        }
        let mut am = [0.0; 6];
        for e in &elements {
            let k = -0.25 * std::f64::consts::PI * rho * e.chord_m * e.chord_m * e.width_m;
            let x = (f - 0.5) * e.chord_m;
            let r = e.radius_m;
            am[0] += k * r;
            am[1] += k * x;
            am[2] += k * r * r;
            am[3] += k * r * x;
            am[4] += k * x * x;
            am[5] += -std::f64::consts::PI / 128.0 * rho * e.chord_m.powi(4) * e.width_m;
        }
        let pf = &cfg.wing.planform;
        Ok(LoadModel {
            truth: cfg.truth.clone(),
            geometry,
            qs,
            table: CoefficientTable::new(
                &ForceCoefficients::default(),
                CoefficientTable::DEFAULT_INTERVALS,
            ),
            mass,
            rho_fluid: rho,
            cop,
            am,
            r2_m: pf.root_offset_m + pf.r_hat(2) * pf.length_m,
            mean_chord_m: pf.area_m2 / pf.length_m,
            lag: PerWing::default(),
        })
    }

    /// The kinematics crate's QS configuration that the rig uses (fluid, planform, elements,
    /// joints, stroke plane; moments about the rig origin). Requires a fluid density > 0.
    pub fn qs_config(cfg: &RigConfig) -> QsConfig {
        let g = RigGeometry::new(cfg);
        QsConfig {
            fluid_density_kg_m3: cfg.fluid.density_kg_m3,
            planform: cfg.wing.planform.clone(),
            n_elements: cfg.wing.n_elements,
            c_rot: SEED_C_ROT,
            rotational_rate: RotationalRate::EtaDot,
            coefficients: ForceCoefficients::default(),
            geometry: g.body,
            reference_point_body_m: Some(Vector3::zeros()),
        }
    }

    /// The geometry.
    pub fn geometry(&self) -> &RigGeometry {
        &self.geometry
    }
    /// Mass properties of one wing.
    pub fn wing_mass(&self) -> &WingMass {
        &self.mass
    }

    /// Reset the Wagner state (as after a long rest).
    pub fn reset(&mut self) {
        self.lag = PerWing::default();
    }

    /// Moment of inertia of `pose`'s wing about its stroke axis (kg·m²).
    pub fn stroke_axis_inertia(&self, pose: &WingPose) -> f64 {
        let a = pose.rotation.transpose() * Vector3::z();
        (a.transpose() * self.mass.inertia_joint * a)[0]
    }

    /// Added-mass moment of inertia of `pose`'s wing about its stroke axis (kg·m²; 0 with the
    /// added-mass term off): the part of the added-mass moment proportional to φ̈, which the
    /// stepper model carries as inertia (implicitly) rather than as a delayed load.
    pub fn stroke_axis_added_inertia(&self, pose: &WingPose) -> f64 {
        if !self.truth.added_mass || self.rho_fluid <= 0.0 {
            return 0.0;
        }
        let a = pose.rotation.transpose() * Vector3::z();
        let am = &self.am;
        let mx = a.x * am[2] - a.y * am[3];
        let my = -(a.x * am[3] - a.y * am[4]) + am[5] * a.y;
        -(mx * a.x + my * a.y)
    }

    /// Loads of `wing` in pose `pose` (joint angles `state`), advancing the Wagner state by
    /// `dt_s` (s). Stroke-plane coordinates, moments about the rig origin.
    pub fn wing_parts(
        &mut self,
        wing: Wing,
        state: &WingState,
        pose: &WingPose,
        dt_s: f64,
    ) -> LoadParts {
        let t = &self.truth;
        let joint = self.geometry.body.stroke_plane.body_to_stroke()
            * self.geometry.body.joint_body_m(wing);
        let r = pose.rotation;
        let mut parts = LoadParts::default();
        let wagner = t.wagner_lag;
        let cop_on = t.moving_center_of_pressure;
        if let (true, Some(qs)) = (t.quasi_steady, &self.qs) {
            let l = qs.wing_loads_with_pose(wing, state, pose, &BodyMotion::STATIONARY);
            if !wagner && !cop_on {
                let tot = l.total();
                parts.hydrodynamic = Wrench {
                    force: tot.force_n,
                    moment: tot.moment_nm,
                };
            } else {
                // Translational part in the wing frame about the joint.
                let ft = l.translational.force_n;
                let mt = l.translational.moment_nm - joint.cross(&ft);
                let mut fw = r.transpose() * ft;
                let mut mw = r.transpose() * mt;
                if cop_on {
                    mw.y += self.cop_moment(pose);
                }
                if wagner {
                    let st = self.lag.get_mut(wing);
                    let v = pose.angular_velocity.cross(&(pose.span_axis() * self.r2_m));
                    let ds = 2.0 * v.norm() / self.mean_chord_m * dt_s;
                    let (e1, e2) = (exp_neg(WAGNER_B[0] * ds), exp_neg(WAGNER_B[1] * ds));
                    let target = [fw.x, fw.y, fw.z, mw.x, mw.y, mw.z];
                    let mut out = [0.0; 6];
                    for i in 0..6 {
                        // Indicial response 1 − A₁e^{−b₁s} − A₂e^{−b₂s} to each change.
                        let d = target[i] - st.prev[i];
                        st.y1[i] = st.y1[i] * e1 + WAGNER_A[0] * d;
                        st.y2[i] = st.y2[i] * e2 + WAGNER_A[1] * d;
                        st.prev[i] = target[i];
                        out[i] = target[i] - st.y1[i] - st.y2[i];
                    }
                    fw = Vector3::new(out[0], out[1], out[2]);
                    mw = Vector3::new(out[3], out[4], out[5]);
                }
                let f = r * fw;
                let m = r * mw + joint.cross(&f);
                let rot = l.rotational;
                parts.hydrodynamic = Wrench {
                    force: f + rot.force_n,
                    moment: m + rot.moment_nm,
                };
            }
        }
        let aw = pose.angular_acceleration_wing();
        if t.added_mass && self.rho_fluid > 0.0 {
            let a = &self.am;
            let fz = aw.x * a[0] - aw.y * a[1];
            let mx = aw.x * a[2] - aw.y * a[3];
            let my = -(aw.x * a[3] - aw.y * a[4]) + a[5] * aw.y;
            let f = r * Vector3::new(0.0, 0.0, fz);
            let m = r * Vector3::new(mx, my, 0.0) + joint.cross(&f);
            parts.added_mass = Wrench {
                force: f,
                moment: m,
            };
        }
        let c_w = self.mass.centroid_m;
        if t.wing_inertia && self.mass.mass_kg > 0.0 {
            let ww = pose.angular_velocity_wing();
            let a_c = aw.cross(&c_w) + ww.cross(&ww.cross(&c_w));
            let j = &self.mass.inertia_joint;
            let dh = j * aw + ww.cross(&(j * ww));
            let f = r * (-a_c * self.mass.mass_kg);
            let m = r * (-dh) + joint.cross(&f);
            parts.inertia = Wrench {
                force: f,
                moment: m,
            };
        }
        if t.gravity_buoyancy {
            let net = self.mass.mass_kg - self.rho_fluid * self.mass.volume_m3;
            let f = self.geometry.gravity_stroke * net;
            let m = (joint + r * c_w).cross(&f);
            parts.gravity_buoyancy = Wrench {
                force: f,
                moment: m,
            };
        }
        parts
    }

    /// Extra pitching moment (wing `y`) of the moving centre of pressure (N·m).
    ///
    /// The rig's body is stationary, so every element's chord-plane velocity is `r·b` with
    /// `b = ω × y_w`: the angle of attack, `C_L` and `C_D` are the same for all elements and the
    /// element normal force is `½ρcΔr·r²·G` with
    /// `G = |b|(|b_x| sgn(−b_z) C_L − C_D b_z)` (the QS formula). The sum over elements then
    /// reduces to two precomputed planform sums.
    fn cop_moment(&self, pose: &WingPose) -> f64 {
        let xw = pose.chord_axis();
        let zw = pose.normal_axis();
        let b = pose.angular_velocity.cross(&pose.span_axis());
        let (bx, bz) = (b.dot(&xw), b.dot(&zw));
        let ax = bx.abs();
        let az = bz.abs();
        let big = ax.max(az);
        if big == 0.0 {
            return 0.0;
        }
        let (cl, cd) = self.table.from_velocity(bx, bz);
        let u = (bx * bx + bz * bz).sqrt();
        let g = u * (ax.copysign(-bz) * cl - cd * bz);
        let at = atan01(ax.min(az) / big);
        let alpha = if az > ax {
            std::f64::consts::FRAC_PI_2 - at
        } else {
            at
        };
        // Σ −(x_cp − axis)·F_z, x_cp − axis = c(f − x̂_cp), x̂_cp = 0.82 α̂/π + 0.05.
        -g * (self.cop[0] + self.cop[1] * alpha)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exp_series() {
        for i in 0..=200 {
            let x = i as f64 * 1e-4;
            assert!((exp_neg(x) - (-x).exp()).abs() < 4e-15);
        }
    }

    #[test]
    fn atan_approximation() {
        for i in 0..=1000 {
            let q = i as f64 / 1000.0;
            assert!((atan01(q) - q.atan()).abs() < 2e-6);
        }
    }

    #[test]
    fn centre_of_pressure_moment_matches_element_sum() {
        use kinematics::frames::wing_pose;
        use kinematics::wingbeat::Wingbeat;
        let cfg = RigConfig::default();
        let model = LoadModel::new(&cfg).unwrap();
        let qs = QsModel::new(LoadModel::qs_config(&cfg)).unwrap();
        let mut wb = Wingbeat::sinusoidal(1.0, 0.5);
        wb.frequency_hz = 0.26;
        let f = cfg.wing.pitch_axis_from_leading_edge;
        for k in 0..40 {
            let t = 0.1 + k as f64 * 0.09;
            for w in Wing::BOTH {
                let s = wb.wing_state(w, t);
                let pose = wing_pose(w, &s);
                let zw = pose.normal_axis();
                let mut brute = 0.0;
                qs.for_each_element(w, &s, &BodyMotion::STATIONARY, |e| {
                    let xcp = 0.82 * e.alpha_acute_rad / std::f64::consts::PI + 0.05;
                    brute -= e.element.chord_m * (f - xcp) * e.force_translational_n.dot(&zw);
                });
                let fast = model.cop_moment(&pose);
                assert!(
                    (fast - brute).abs() <= 1e-4 * brute.abs().max(1e-6),
                    "{fast} vs {brute}"
                );
            }
        }
    }
}
