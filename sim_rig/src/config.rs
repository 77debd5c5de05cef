//! Rig configuration: serde + TOML, `deny_unknown_fields`, explicit defaults from the seed
//! (§3.2, §4.1) where it gives them. SI and radians in memory; the file is in degrees where the
//! key says so (`*_deg`), converted at load.
//!
//! The default rig file is `config/rig/robofly.toml`; the servo calibration tables are
//! `config/rig/servo_calibration_{left,right}.toml` ([`crate::calibration::WingCalibration`]).

use kinematics::planform::Planform;
use kinematics::wingbeat::{PerWing, Wing};
use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::calibration::{CalibrationError, WingCalibration};
use crate::faults::ActuatorFault;
use crate::sensor::SensorConfig;
use crate::servo::ServoConfig;
use crate::stepper::StepperConfig;

/// Errors of the rig configuration.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ConfigError {
    /// The TOML text does not parse, or has unknown or mistyped keys.
    #[error("{file}: rig configuration does not parse: {message}")]
    Parse {
        /// File (or source) name.
        file: String,
        /// Parser message (line, key).
        message: String,
    },
    /// A value is out of range.
    #[error("rig configuration key `{key}` = {value}: {reason}")]
    Invalid {
        /// Dotted key.
        key: String,
        /// The value found.
        value: String,
        /// What is allowed.
        reason: String,
    },
    /// A calibration table is invalid.
    #[error(transparent)]
    Calibration(#[from] CalibrationError),
    /// The planform is invalid.
    #[error("wing.planform: {0}")]
    Planform(String),
    /// The sensor configuration is invalid.
    #[error("sensor: {0}")]
    Sensor(String),
}

/// Geometry of the rig: wing joints, stroke plane, sensor frame, gravity, joint limits.
///
/// Frames: the **rig frame** has its origin midway between the two wing joints, `x` forward,
/// `y` towards the right wing, `z` down (it is the kinematics crate's body frame of the robot,
/// [`kinematics::frames::BodyGeometry::robot`]). The stroke-plane frame is the rig frame turned
/// about `y` by `stroke_plane_angle` (0: horizontal stroke plane, stroke axes vertical). The
/// **sensor frame** has its origin at `sensor_position_m` (rig coordinates) and axes
/// `R = R_z(yaw)·R_y(pitch)·R_x(roll)` (columns: sensor axes in rig coordinates).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GeometryConfig {
    /// Distance between the two (parallel) stroke axes (m). Seed §3.2: 0.11 m.
    pub joint_separation_m: f64,
    /// Stroke-plane angle β about the rig `y` axis (rad; `stroke_plane_angle_deg`).
    #[serde(rename = "stroke_plane_angle_deg", with = "crate::units::deg")]
    pub stroke_plane_angle: f64,
    /// Sensor origin in rig coordinates (m). Default 0.35 m above the joints.
    pub sensor_position_m: [f64; 3],
    /// Sensor orientation roll, pitch, yaw (rad; `sensor_orientation_deg`).
    #[serde(rename = "sensor_orientation_deg", with = "crate::units::deg3")]
    pub sensor_orientation: [f64; 3],
    /// Gravitational acceleration (m/s²).
    pub gravity_m_s2: f64,
    /// Direction of gravity in rig coordinates (unit vector; +z = rig level).
    pub gravity_direction: [f64; 3],
    /// Stroke limit |φ| (rad; `stroke_limit_deg`). Seed §9.3: 90°.
    #[serde(rename = "stroke_limit_deg", with = "crate::units::deg")]
    pub stroke_limit: f64,
    /// Deviation limit |θ| (rad; `deviation_limit_deg`). Seed §9.3: 30°.
    #[serde(rename = "deviation_limit_deg", with = "crate::units::deg")]
    pub deviation_limit: f64,
    /// Rotation limits η ∈ [min, max] (rad; `rotation_limits_deg`).
    #[serde(rename = "rotation_limits_deg", with = "deg2")]
    pub rotation_limits: [f64; 2],
}

mod deg2 {
    use serde::{Deserialize, Deserializer, Serialize, Serializer};
    pub fn serialize<S: Serializer>(v: &[f64; 2], s: S) -> Result<S::Ok, S::Error> {
        [v[0].to_degrees(), v[1].to_degrees()].serialize(s)
    }
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<[f64; 2], D::Error> {
        let v = <[f64; 2]>::deserialize(d)?;
        Ok([v[0].to_radians(), v[1].to_radians()])
    }
}

impl Default for GeometryConfig {
    fn default() -> Self {
        GeometryConfig {
            joint_separation_m: 0.11,
            stroke_plane_angle: 0.0,
            sensor_position_m: [0.0, 0.0, -0.35],
            sensor_orientation: [0.0, 0.0, 30f64.to_radians()],
            gravity_m_s2: 9.81,
            gravity_direction: [0.0, 0.0, 1.0],
            stroke_limit: 90f64.to_radians(),
            deviation_limit: 30f64.to_radians(),
            rotation_limits: [0.0, std::f64::consts::PI],
        }
    }
}

/// The wing: planform, plate thickness and material, blade elements.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WingConfig {
    /// Planform (chord distribution); default [`Planform::robot`] (230 mm, r̂₂² = 0.35).
    pub planform: Planform,
    /// Number of blade elements (–).
    pub n_elements: usize,
    /// Plate thickness (m). Default 3 mm acrylic.
    pub thickness_m: f64,
    /// Plate density (kg/m³). Default acrylic (PMMA), 1180 kg/m³.
    pub density_kg_m3: f64,
    /// Position of the rotation (span) axis behind the leading edge, as a fraction of the local
    /// chord (–). The chord of every element extends from `+f·c` (leading edge) to `−(1−f)·c`
    /// (trailing edge) along the wing's `x` axis.
    pub pitch_axis_from_leading_edge: f64,
}

impl Default for WingConfig {
    fn default() -> Self {
        WingConfig {
            planform: Planform::robot(),
            n_elements: 50,
            thickness_m: 3.0e-3,
            density_kg_m3: 1180.0,
            pitch_axis_from_leading_edge: 0.25,
        }
    }
}

/// The fluid in the tank (seed §3.2: mineral oil at 25 °C).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FluidConfig {
    /// Density (kg/m³). Seed: 880.
    pub density_kg_m3: f64,
    /// Kinematic viscosity (m²/s). Seed: 115·10⁻⁶.
    pub kinematic_viscosity_m2_s: f64,
}

impl Default for FluidConfig {
    fn default() -> Self {
        FluidConfig {
            density_kg_m3: 880.0,
            kinematic_viscosity_m2_s: 115e-6,
        }
    }
}

/// Switches of the truth model (see `docs/sim_rig.md` for equations and sources).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TruthConfig {
    /// Quasi-steady translational + rotational forces of the kinematics crate.
    pub quasi_steady: bool,
    /// Added mass (Sane & Dickinson 2002 form, per blade element).
    pub added_mass: bool,
    /// Chordwise centre of pressure moving with the angle of attack (Dickinson et al. 1999).
    pub moving_center_of_pressure: bool,
    /// Wagner lag of the circulatory (translational) force (Jones' two-lag form).
    pub wagner_lag: bool,
    /// Wing inertia under the wings' angular accelerations.
    pub wing_inertia: bool,
    /// Gravity and buoyancy of the wings.
    pub gravity_buoyancy: bool,
}

impl Default for TruthConfig {
    fn default() -> Self {
        TruthConfig {
            quasi_steady: true,
            added_mass: true,
            moving_center_of_pressure: true,
            wagner_lag: true,
            wing_inertia: true,
            gravity_buoyancy: true,
        }
    }
}

impl TruthConfig {
    /// Only the quasi-steady model (every extra off, no inertia, no gravity/buoyancy).
    pub fn quasi_steady_only() -> Self {
        TruthConfig {
            quasi_steady: true,
            added_mass: false,
            moving_center_of_pressure: false,
            wagner_lag: false,
            wing_inertia: false,
            gravity_buoyancy: false,
        }
    }
}

/// How the stepper of a wing is wired to the stroke angle.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct StrokeWiring {
    /// Step index at which φ = 0 (steps).
    pub zero_index: i64,
    /// +1 if the index grows with φ, −1 if it falls (a mirrored motor).
    pub direction: i8,
}

impl Default for StrokeWiring {
    fn default() -> Self {
        StrokeWiring {
            zero_index: 0,
            direction: 1,
        }
    }
}

/// Actuators of both wings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ActuatorConfig {
    /// Ideal actuators: the joints take the commanded angles at the end of every step (index ·
    /// step angle, calibration of the pulse), rates and accelerations by differences of
    /// successive commands. For load-model validation use [`crate::Rig::step_joints`].
    pub ideal: bool,
    /// Stroke stepper (both wings).
    pub stepper: StepperConfig,
    /// Stroke wiring per wing (`[actuators.stroke_wiring.left]`).
    pub stroke_wiring: PerWing<StrokeWiring>,
    /// Deviation servos (both wings).
    pub deviation_servo: ServoConfig,
    /// Rotation servos (both wings).
    pub rotation_servo: ServoConfig,
    /// Largest integration sub-step of the actuator models (s).
    pub max_substep_s: f64,
}

impl Default for ActuatorConfig {
    fn default() -> Self {
        ActuatorConfig {
            ideal: false,
            stepper: StepperConfig::default(),
            stroke_wiring: PerWing {
                left: StrokeWiring {
                    zero_index: 0,
                    direction: -1,
                },
                right: StrokeWiring::default(),
            },
            deviation_servo: ServoConfig::default(),
            rotation_servo: ServoConfig::default(),
            max_substep_s: 5e-4,
        }
    }
}

/// The whole rig.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RigConfig {
    /// Geometry and limits.
    pub geometry: GeometryConfig,
    /// Wing planform and material.
    pub wing: WingConfig,
    /// Tank fluid.
    pub fluid: FluidConfig,
    /// Truth-model switches.
    pub truth: TruthConfig,
    /// Steppers and servos.
    pub actuators: ActuatorConfig,
    /// Servo calibration per wing (normally loaded from `servo_calibration_*.toml`).
    pub calibration: PerWing<WingCalibration>,
    /// Force/torque sensor (and its faults).
    pub sensor: SensorConfig,
    /// Actuator faults.
    pub faults: Vec<ActuatorFault>,
}

impl Default for RigConfig {
    fn default() -> Self {
        RigConfig {
            geometry: GeometryConfig::default(),
            wing: WingConfig::default(),
            fluid: FluidConfig::default(),
            truth: TruthConfig::default(),
            actuators: ActuatorConfig::default(),
            calibration: PerWing {
                left: WingCalibration::default(),
                right: WingCalibration::default(),
            },
            sensor: SensorConfig::default(),
            faults: Vec::new(),
        }
    }
}

impl RigConfig {
    /// The validation configuration: every truth-model extra off, ideal sensor, ideal
    /// actuators.
    pub fn ideal_quasi_steady() -> Self {
        RigConfig {
            truth: TruthConfig::quasi_steady_only(),
            sensor: SensorConfig::ideal(),
            actuators: ActuatorConfig {
                ideal: true,
                ..ActuatorConfig::default()
            },
            ..RigConfig::default()
        }
    }

    /// Parse a rig file. `file` names the source in errors.
    pub fn from_toml_str(text: &str, file: &str) -> Result<Self, ConfigError> {
        let c: RigConfig = toml::from_str(text).map_err(|e| ConfigError::Parse {
            file: file.into(),
            message: e.to_string(),
        })?;
        c.validate()?;
        Ok(c)
    }

    /// Set the calibration of `wing` from the text of a `servo_calibration_*.toml` file.
    pub fn load_calibration(
        &mut self,
        wing: Wing,
        text: &str,
        file: &str,
    ) -> Result<(), ConfigError> {
        *self.calibration.get_mut(wing) = WingCalibration::from_toml_str(text, file)?;
        Ok(())
    }

    /// The TOML text of this configuration.
    pub fn to_toml_string(&self) -> Result<String, ConfigError> {
        toml::to_string(self).map_err(|e| ConfigError::Parse {
            file: "<serialize>".into(),
            message: e.to_string(),
        })
    }

    /// Check every value; the error names the key.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let g = &self.geometry;
        positive("geometry.joint_separation_m", g.joint_separation_m)?;
        finite("geometry.stroke_plane_angle_deg", g.stroke_plane_angle)?;
        for i in 0..3 {
            finite(
                &format!("geometry.sensor_position_m[{i}]"),
                g.sensor_position_m[i],
            )?;
            finite(
                &format!("geometry.sensor_orientation_deg[{i}]"),
                g.sensor_orientation[i],
            )?;
        }
        non_negative("geometry.gravity_m_s2", g.gravity_m_s2)?;
        let n = g
            .gravity_direction
            .iter()
            .map(|v| v * v)
            .sum::<f64>()
            .sqrt();
        if !(n.is_finite() && (n - 1.0).abs() < 1e-6) {
            return Err(invalid(
                "geometry.gravity_direction",
                n,
                "must be a unit vector",
            ));
        }
        positive("geometry.stroke_limit_deg", g.stroke_limit)?;
        positive("geometry.deviation_limit_deg", g.deviation_limit)?;
        if g.rotation_limits[0].partial_cmp(&g.rotation_limits[1]) != Some(std::cmp::Ordering::Less)
        {
            return Err(invalid(
                "geometry.rotation_limits_deg",
                g.rotation_limits[1].to_degrees(),
                "max must exceed min",
            ));
        }
        let w = &self.wing;
        if w.n_elements == 0 {
            return Err(invalid("wing.n_elements", 0.0, "must be ≥ 1"));
        }
        w.planform
            .blade_elements(w.n_elements)
            .map_err(|e| ConfigError::Planform(e.to_string()))?;
        non_negative("wing.thickness_m", w.thickness_m)?;
        non_negative("wing.density_kg_m3", w.density_kg_m3)?;
        if !(0.0..=1.0).contains(&w.pitch_axis_from_leading_edge) {
            return Err(invalid(
                "wing.pitch_axis_from_leading_edge",
                w.pitch_axis_from_leading_edge,
                "must be in [0, 1]",
            ));
        }
        non_negative("fluid.density_kg_m3", self.fluid.density_kg_m3)?;
        positive(
            "fluid.kinematic_viscosity_m2_s",
            self.fluid.kinematic_viscosity_m2_s,
        )?;
        let a = &self.actuators;
        let s = &a.stepper;
        if s.steps_per_rev == 0
            || s.full_steps_per_rev == 0
            || s.steps_per_rev % s.full_steps_per_rev != 0
        {
            return Err(invalid(
                "actuators.stepper.steps_per_rev",
                s.steps_per_rev as f64,
                "must be a positive multiple of full_steps_per_rev",
            ));
        }
        if s.full_steps_per_rev % 4 != 0 {
            return Err(invalid(
                "actuators.stepper.full_steps_per_rev",
                s.full_steps_per_rev as f64,
                "must be a multiple of 4 (two-phase hybrid stepper)",
            ));
        }
        positive("actuators.stepper.gear_ratio", s.gear_ratio)?;
        positive("actuators.stepper.max_step_rate_hz", s.max_step_rate_hz)?;
        positive("actuators.stepper.max_accel_steps_s2", s.max_accel_steps_s2)?;
        positive("actuators.stepper.holding_torque_nm", s.holding_torque_nm)?;
        non_negative("actuators.stepper.damping_ratio", s.damping_ratio)?;
        for wing in Wing::BOTH {
            let d = a.stroke_wiring.get(wing).direction;
            if d != 1 && d != -1 {
                return Err(invalid(
                    &format!("actuators.stroke_wiring.{}.direction", wing.name()),
                    d as f64,
                    "must be +1 or -1",
                ));
            }
        }
        for (name, sv) in [
            ("deviation_servo", &a.deviation_servo),
            ("rotation_servo", &a.rotation_servo),
        ] {
            let k = |f: &str| format!("actuators.{name}.{f}");
            positive(&k("pulse_min_us"), sv.pulse_min_us)?;
            if sv.pulse_max_us.partial_cmp(&sv.pulse_min_us) != Some(std::cmp::Ordering::Greater) {
                return Err(invalid(
                    &k("pulse_max_us"),
                    sv.pulse_max_us,
                    "must exceed pulse_min_us",
                ));
            }
            if !(sv.pulse_center_us >= sv.pulse_min_us && sv.pulse_center_us <= sv.pulse_max_us) {
                return Err(invalid(
                    &k("pulse_center_us"),
                    sv.pulse_center_us,
                    "must lie in [pulse_min_us, pulse_max_us]",
                ));
            }
            positive(&k("update_rate_hz"), sv.update_rate_hz)?;
            positive(&k("slew_rate_deg_s"), sv.slew_rate)?;
            positive(&k("bandwidth_hz"), sv.bandwidth_hz)?;
            positive(&k("damping_ratio"), sv.damping_ratio)?;
            non_negative(&k("deadband_us"), sv.deadband_us)?;
        }
        positive("actuators.max_substep_s", a.max_substep_s)?;
        self.sensor
            .validate()
            .map_err(|e| ConfigError::Sensor(e.to_string()))?;
        for (i, f) in self.faults.iter().enumerate() {
            f.validate(i)?;
        }
        Ok(())
    }
}

fn invalid(key: &str, value: f64, reason: &str) -> ConfigError {
    ConfigError::Invalid {
        key: key.into(),
        value: value.to_string(),
        reason: reason.into(),
    }
}

fn finite(key: &str, v: f64) -> Result<(), ConfigError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(invalid(key, v, "must be finite"))
    }
}

fn positive(key: &str, v: f64) -> Result<(), ConfigError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(invalid(key, v, "must be finite and > 0"))
    }
}

fn non_negative(key: &str, v: f64) -> Result<(), ConfigError> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(invalid(key, v, "must be finite and ≥ 0"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_round_trips_through_toml() {
        let c = RigConfig::default();
        let text = c.to_toml_string().unwrap();
        let back = RigConfig::from_toml_str(&text, "x.toml").unwrap();
        assert!((back.geometry.stroke_limit - c.geometry.stroke_limit).abs() < 1e-12);
        assert_eq!(back.actuators.stepper, c.actuators.stepper);
        assert_eq!(back.faults, c.faults);
    }

    #[test]
    fn degrees_convert_at_the_edge() {
        let c = RigConfig::from_toml_str("[geometry]\nstroke_limit_deg = 45.0\n", "x").unwrap();
        assert!((c.geometry.stroke_limit - std::f64::consts::FRAC_PI_4).abs() < 1e-15);
    }

    #[test]
    fn unknown_key_and_bad_value_are_named() {
        let e = RigConfig::from_toml_str("[geometry]\nstroke_limt_deg = 45.0\n", "rig.toml")
            .unwrap_err();
        let m = e.to_string();
        assert!(
            m.contains("rig.toml") && m.contains("stroke_limt_deg"),
            "{m}"
        );
        let e = RigConfig::from_toml_str("[actuators.stepper]\ngear_ratio = 0.0\n", "rig.toml")
            .unwrap_err();
        assert!(
            e.to_string().contains("actuators.stepper.gear_ratio"),
            "{e}"
        );
        let e = RigConfig::from_toml_str(
            "[[faults]]\nkind = \"stuck_servo\"\nstart_s = 1.0\nend_s = 0.5\nwing = \"left\"\njoint = \"rotation\"\n",
            "rig.toml",
        )
        .unwrap_err();
        assert!(e.to_string().contains("faults[0].end_s"), "{e}");
    }
}
