//! Joint angle → motor command map: stroke angle → stepper index, deviation and rotation
//! angle → servo pulse width through the inverse calibration table. The real rig's controller
//! uses the same map, so a trajectory commanded to the simulator and to the hardware is the same
//! command stream.

use kinematics::wingbeat::{Angle, PerAngle, PerWing, Wing};
use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::calibration::WingCalibration;
use crate::config::{RigHardware, StepperConfig, StrokeWiring};

/// Errors of the motor map.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum MotorMapError {
    /// The angle is beyond the joint's mechanical limit.
    #[error(
        "{wing} wing {angle}: {value_deg:.3}° is beyond the mechanical limit [{min_deg:.3}°, {max_deg:.3}°]"
    )]
    BeyondLimit {
        /// Wing name.
        wing: &'static str,
        /// Angle name.
        angle: &'static str,
        /// Requested angle (deg).
        value_deg: f64,
        /// Lower limit (deg).
        min_deg: f64,
        /// Upper limit (deg).
        max_deg: f64,
    },
    /// No pulse of the calibration table gives this angle.
    #[error(
        "{wing} wing {angle}: {value_deg:.3}° is outside the calibrated range [{min_deg:.3}°, {max_deg:.3}°]"
    )]
    OutsideCalibration {
        /// Wing name.
        wing: &'static str,
        /// Angle name.
        angle: &'static str,
        /// Requested angle (deg).
        value_deg: f64,
        /// Lowest calibrated angle (deg).
        min_deg: f64,
        /// Highest calibrated angle (deg).
        max_deg: f64,
    },
    /// A pulse falls outside the servo's accepted range.
    #[error(
        "{wing} wing {angle}: pulse {pulse_us:.1} µs is outside the servo range [{min_us}, {max_us}] µs"
    )]
    PulseOutOfRange {
        /// Wing name.
        wing: &'static str,
        /// Angle name.
        angle: &'static str,
        /// Pulse (µs).
        pulse_us: f64,
        /// Minimum (µs).
        min_us: f64,
        /// Maximum (µs).
        max_us: f64,
    },
    /// The angle is NaN or infinite.
    #[error("{wing} wing {angle}: angle {value} is not finite")]
    NotFinite {
        /// Wing name.
        wing: &'static str,
        /// Angle name.
        angle: &'static str,
        /// Value (rad).
        value: f64,
    },
}

/// The hardware command of one wing.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct WingCommand {
    /// Absolute stepper index of the stroke motor (steps).
    pub stroke_index: i64,
    /// Deviation servo pulse width (µs).
    pub deviation_pulse_us: f64,
    /// Rotation servo pulse width (µs).
    pub rotation_pulse_us: f64,
}

/// The hardware commands of the rig.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Commands {
    /// Per wing.
    pub wings: PerWing<WingCommand>,
}

/// Joint angle ↔ motor command map.
#[derive(Debug, Clone, PartialEq)]
pub struct MotorMap {
    stepper: StepperConfig,
    wiring: PerWing<StrokeWiring>,
    calibration: PerWing<WingCalibration>,
    stroke_limit: f64,
    deviation_limit: f64,
    rotation_limits: [f64; 2],
    pulse_range: PerAngle<(f64, f64)>,
}

impl MotorMap {
    /// The map of a rig configuration.
    pub fn new(cfg: &impl RigHardware) -> Self {
        let (dev, rot, g) = (cfg.deviation_servo(), cfg.rotation_servo(), cfg.geometry());
        MotorMap {
            stepper: cfg.stepper().clone(),
            wiring: cfg.stroke_wiring().clone(),
            calibration: cfg.calibration().clone(),
            stroke_limit: g.stroke_limit,
            deviation_limit: g.deviation_limit,
            rotation_limits: g.rotation_limits,
            pulse_range: PerAngle {
                stroke: (f64::NEG_INFINITY, f64::INFINITY),
                deviation: (dev.pulse_min_us, dev.pulse_max_us),
                rotation: (rot.pulse_min_us, rot.pulse_max_us),
            },
        }
    }

    fn limits(&self, angle: Angle) -> (f64, f64) {
        match angle {
            Angle::Stroke => (-self.stroke_limit, self.stroke_limit),
            Angle::Deviation => (-self.deviation_limit, self.deviation_limit),
            Angle::Rotation => (self.rotation_limits[0], self.rotation_limits[1]),
        }
    }

    fn check(&self, wing: Wing, angle: Angle, v: f64) -> Result<(), MotorMapError> {
        if !v.is_finite() {
            return Err(MotorMapError::NotFinite {
                wing: wing.name(),
                angle: angle.name(),
                value: v,
            });
        }
        let (lo, hi) = self.limits(angle);
        if v < lo || v > hi {
            return Err(MotorMapError::BeyondLimit {
                wing: wing.name(),
                angle: angle.name(),
                value_deg: v.to_degrees(),
                min_deg: lo.to_degrees(),
                max_deg: hi.to_degrees(),
            });
        }
        Ok(())
    }

    /// Fractional stepper index of stroke angle φ (rad), without rounding (steps).
    pub fn stroke_steps(&self, wing: Wing, phi_rad: f64) -> f64 {
        let w = self.wiring.get(wing);
        phi_rad / (f64::from(w.direction) * self.stepper.wing_step_angle()) + w.zero_index as f64
    }

    /// Stepper index (nearest step) of stroke angle φ (rad).
    pub fn stroke_index(&self, wing: Wing, phi_rad: f64) -> Result<i64, MotorMapError> {
        self.check(wing, Angle::Stroke, phi_rad)?;
        Ok(self.stroke_steps(wing, phi_rad).round() as i64)
    }

    /// Stroke angle of a stepper index (rad).
    pub fn stroke_angle(&self, wing: Wing, index: i64) -> f64 {
        let w = self.wiring.get(wing);
        f64::from(w.direction) * (index - w.zero_index) as f64 * self.stepper.wing_step_angle()
    }

    /// Servo pulse (µs) of deviation θ or rotation η (rad) through the inverse calibration.
    pub fn servo_pulse(
        &self,
        wing: Wing,
        angle: Angle,
        value_rad: f64,
    ) -> Result<f64, MotorMapError> {
        self.check(wing, angle, value_rad)?;
        let cal = self.calibration.get(wing);
        let table = match angle {
            Angle::Deviation => &cal.deviation,
            Angle::Rotation => &cal.rotation,
            Angle::Stroke => {
                return Err(MotorMapError::NotFinite {
                    wing: wing.name(),
                    angle: angle.name(),
                    value: f64::NAN,
                });
            }
        };
        let p = table.pulse(value_rad).ok_or_else(|| {
            let (lo, hi) = table.angle_range();
            MotorMapError::OutsideCalibration {
                wing: wing.name(),
                angle: angle.name(),
                value_deg: value_rad.to_degrees(),
                min_deg: lo.to_degrees(),
                max_deg: hi.to_degrees(),
            }
        })?;
        let (lo, hi) = *self.pulse_range.get(angle);
        if p < lo || p > hi {
            return Err(MotorMapError::PulseOutOfRange {
                wing: wing.name(),
                angle: angle.name(),
                pulse_us: p,
                min_us: lo,
                max_us: hi,
            });
        }
        Ok(p)
    }

    /// Servo angle (rad) of a pulse width (µs) through the calibration.
    pub fn servo_angle(&self, wing: Wing, angle: Angle, pulse_us: f64) -> f64 {
        let cal = self.calibration.get(wing);
        match angle {
            Angle::Rotation => cal.rotation.angle(pulse_us),
            _ => cal.deviation.angle(pulse_us),
        }
    }

    /// The command of one wing for joint angles φ, θ, η (rad).
    pub fn wing_command(
        &self,
        wing: Wing,
        angles: &PerAngle<f64>,
    ) -> Result<WingCommand, MotorMapError> {
        Ok(WingCommand {
            stroke_index: self.stroke_index(wing, angles.stroke)?,
            deviation_pulse_us: self.servo_pulse(wing, Angle::Deviation, angles.deviation)?,
            rotation_pulse_us: self.servo_pulse(wing, Angle::Rotation, angles.rotation)?,
        })
    }

    /// The commands of both wings for joint angles (rad).
    pub fn commands(&self, angles: &PerWing<PerAngle<f64>>) -> Result<Commands, MotorMapError> {
        Ok(Commands {
            wings: PerWing {
                left: self.wing_command(Wing::Left, &angles.left)?,
                right: self.wing_command(Wing::Right, &angles.right)?,
            },
        })
    }

    /// The joint angles (rad) a wing command asks for (inverse map).
    pub fn angles_of(&self, wing: Wing, cmd: &WingCommand) -> PerAngle<f64> {
        PerAngle {
            stroke: self.stroke_angle(wing, cmd.stroke_index),
            deviation: self.servo_angle(wing, Angle::Deviation, cmd.deviation_pulse_us),
            rotation: self.servo_angle(wing, Angle::Rotation, cmd.rotation_pulse_us),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::HardwareConfig;

    #[test]
    fn limits_are_errors() {
        let m = MotorMap::new(&HardwareConfig::default());
        let e = m.stroke_index(Wing::Left, 95f64.to_radians()).unwrap_err();
        assert!(e.to_string().contains("left wing stroke"), "{e}");
        let e = m
            .servo_pulse(Wing::Right, Angle::Deviation, -31f64.to_radians())
            .unwrap_err();
        assert!(matches!(e, MotorMapError::BeyondLimit { .. }));
    }

    #[test]
    fn round_trip_within_quantisation() {
        // A grid over the joint ranges (the crate stays free of random-number dependencies).
        let cfg = HardwareConfig::default();
        let m = MotorMap::new(&cfg);
        let half_step = 0.5 * cfg.actuators.stepper.wing_step_angle() + 1e-12;
        for w in Wing::BOTH {
            for i in 0..=40 {
                for j in 0..=10 {
                    for k in 0..=10 {
                        let a = PerAngle {
                            stroke: -1.5 + 3.0 * i as f64 / 40.0 + 1e-5 * j as f64,
                            deviation: -0.5 + 0.1 * j as f64,
                            rotation: 0.2 + 0.27 * k as f64,
                        };
                        let c = m.wing_command(w, &a).unwrap();
                        let b = m.angles_of(w, &c);
                        assert!((b.stroke - a.stroke).abs() <= half_step);
                        assert!((b.deviation - a.deviation).abs() < 1e-12);
                        assert!((b.rotation - a.rotation).abs() < 1e-12);
                    }
                }
            }
        }
    }
}
