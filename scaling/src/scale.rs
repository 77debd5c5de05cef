//! One side of a dynamic-scaling pair: a wing of a given size and planform flapping at a given
//! frequency in a given fluid.

use serde::{Deserialize, Serialize};

use kinematics::planform::Planform;

use crate::error::{ScalingError, positive};
use crate::fluid::Fluid;

/// How the Reynolds number of a flapping wing is defined.
///
/// All three are linear in the wingbeat frequency, so matching any of them fixes the robot's
/// frequency; they differ in which geometric factors enter. See `docs/scaling.md`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "snake_case")]
pub enum Reynolds {
    /// The seed's definition (§3.2): `Re = n R² / ν`. Ignores the planform.
    Seed,
    /// The seed's definition weighted by the planform's normalised second moment of area:
    /// `Re = n r̂₂² R² / ν`. Matching this number is what the seed's r̂₂ correction intends
    /// (a wing whose area sits further inboard, i.e. a smaller r̂₂², must flap faster); it gives
    /// the published ≈ 0.26 Hz (0.269 Hz).
    SecondMoment,
    /// The customary mean-chord, mean-tip-velocity Reynolds number `Re = Ū_tip c̄ / ν` with
    /// `Ū_tip = 2 Φ n R` and `c̄ = S / R = R / AR`.
    MeanChordTip {
        /// Peak-to-peak stroke amplitude Φ (rad), the same for both sides of a pair.
        stroke_amplitude_rad: f64,
    },
}

/// One side of a scaling pair (the fly, or the robot).
///
/// Deserialising validates the values and rejects unknown fields; `aspect_ratio` may be omitted
/// (it defaults to [`Scale::DEFAULT_ASPECT_RATIO`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "ScaleRepr")]
pub struct Scale {
    /// Wing length R, base to tip (m).
    pub wing_length_m: f64,
    /// Normalised second moment of wing area r̂₂² = ∫ c r² dr / (S R²) (dimensionless, in (0, 1]).
    pub r2_sq: f64,
    /// Wingbeat frequency n (Hz).
    pub frequency_hz: f64,
    /// Single-wing aspect ratio AR = R² / S (dimensionless); sets the wing area S = R² / AR.
    /// Only the fly/robot ratio of this matters.
    pub aspect_ratio: f64,
    /// The fluid the wing flaps in.
    pub fluid: Fluid,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ScaleRepr {
    wing_length_m: f64,
    r2_sq: f64,
    frequency_hz: f64,
    #[serde(default = "default_aspect_ratio")]
    aspect_ratio: f64,
    fluid: Fluid,
}

fn default_aspect_ratio() -> f64 {
    Scale::DEFAULT_ASPECT_RATIO
}

impl TryFrom<ScaleRepr> for Scale {
    type Error = ScalingError;
    fn try_from(r: ScaleRepr) -> Result<Self, Self::Error> {
        Scale::new(r.wing_length_m, r.r2_sq, r.frequency_hz, r.fluid)?
            .with_aspect_ratio(r.aspect_ratio)
    }
}

impl Scale {
    /// Aspect ratio R²/S of the *Drosophila hydei* wing of the seed: R = 3.0 mm, S ≈ 2.66 mm²
    /// (from the seed's wing-mass relation), AR = 9 / 2.66 ≈ 3.38.
    pub const DEFAULT_ASPECT_RATIO: f64 = 9.0 / 2.66;

    /// The seed's fruit fly (*D. hydei*, §3.2): R = 3 mm, r̂₂² = 0.40, n = 189 Hz, air at 25 °C.
    pub const SEED_FLY: Scale = Scale {
        wing_length_m: 3.0e-3,
        r2_sq: 0.40,
        frequency_hz: 189.0,
        aspect_ratio: Self::DEFAULT_ASPECT_RATIO,
        fluid: Fluid::AIR_25C,
    };

    /// The seed's RoboFly (§3.2): R = 230 mm, r̂₂² = 0.35 (basal notch), the published
    /// n = 0.26 Hz, mineral oil at 25 °C. The seed does not give the robot's wing area: the fly's
    /// aspect ratio is assumed (geometric similarity apart from the notch).
    pub const SEED_ROBOFLY: Scale = Scale {
        wing_length_m: 0.230,
        r2_sq: 0.35,
        frequency_hz: 0.26,
        aspect_ratio: Self::DEFAULT_ASPECT_RATIO,
        fluid: Fluid::MINERAL_OIL_25C,
    };

    /// The scale of a wing with planform `planform` flapping at `frequency_hz` in `fluid`
    /// (validated like [`Scale::new`]).
    ///
    /// The wing length is measured from the joint (the rotation axis) to the tip,
    /// `R = r₀ + L`, and `r̂₂²` and the aspect ratio are taken about the joint:
    /// `r̂₂² = ∫ c r² dr / (S R²) = (r₀² + 2 r₀ L r̂₁ + L² r̂₂²(root)) / R²`, `AR = R² / S`, so that
    /// `S r̂₂² R²` is exactly the planform factor of the quasi-steady translational force. With
    /// no root offset these are the planform's own `L`, `r̂₂²` and `L² / S`.
    pub fn from_planform(
        planform: &Planform,
        frequency_hz: f64,
        fluid: Fluid,
    ) -> Result<Self, ScalingError> {
        let (r0, l, area) = (planform.root_offset_m, planform.length_m, planform.area_m2);
        positive("planform.area_m2", area)?;
        let r = r0 + l;
        let second_moment = r0 * r0 + 2.0 * r0 * l * planform.r_hat(1) + l * l * planform.r2_sq();
        Scale::new(r, second_moment / (r * r), frequency_hz, fluid)?.with_aspect_ratio(r * r / area)
    }

    /// A validated scale with [`Scale::DEFAULT_ASPECT_RATIO`].
    ///
    /// Errors name the bad field: lengths, frequency > 0 and finite, `r2_sq` in (0, 1].
    pub fn new(
        wing_length_m: f64,
        r2_sq: f64,
        frequency_hz: f64,
        fluid: Fluid,
    ) -> Result<Self, ScalingError> {
        let s = Scale {
            wing_length_m,
            r2_sq,
            frequency_hz,
            aspect_ratio: Self::DEFAULT_ASPECT_RATIO,
            fluid,
        };
        s.validate()?;
        Ok(s)
    }

    /// The same scale with another aspect ratio R²/S (validated: finite, > 0).
    pub fn with_aspect_ratio(mut self, aspect_ratio: f64) -> Result<Self, ScalingError> {
        positive("aspect_ratio", aspect_ratio)?;
        self.aspect_ratio = aspect_ratio;
        Ok(self)
    }

    /// The same scale at another wingbeat frequency (validated: finite, > 0).
    pub fn with_frequency_hz(mut self, frequency_hz: f64) -> Result<Self, ScalingError> {
        positive("frequency_hz", frequency_hz)?;
        self.frequency_hz = frequency_hz;
        Ok(self)
    }

    /// Check all fields; the error names the field (`wing_length_m`, `r2_sq`, `frequency_hz`,
    /// `aspect_ratio`, `fluid.…`).
    pub fn validate(&self) -> Result<(), ScalingError> {
        positive("wing_length_m", self.wing_length_m)?;
        positive("r2_sq", self.r2_sq)?;
        if self.r2_sq > 1.0 {
            return Err(ScalingError::OutOfRange {
                parameter: "r2_sq".to_owned(),
                value: self.r2_sq,
                min: 0.0,
                max: 1.0,
            });
        }
        positive("frequency_hz", self.frequency_hz)?;
        positive("aspect_ratio", self.aspect_ratio)?;
        self.fluid.validate()
    }

    /// Wing area S = R² / AR (m²).
    pub fn wing_area_m2(&self) -> f64 {
        self.wing_length_m * self.wing_length_m / self.aspect_ratio
    }

    /// Mean chord c̄ = S / R (m).
    pub fn mean_chord_m(&self) -> f64 {
        self.wing_length_m / self.aspect_ratio
    }

    /// Wingbeat period 1/n (s).
    pub fn period_s(&self) -> f64 {
        1.0 / self.frequency_hz
    }

    /// Reynolds number per hertz of wingbeat frequency, `Re / n` (s), for `definition`.
    ///
    /// Errors if a [`Reynolds::MeanChordTip`] amplitude is not finite and > 0.
    pub fn reynolds_per_hz(&self, definition: Reynolds) -> Result<f64, ScalingError> {
        let r2 = self.wing_length_m * self.wing_length_m;
        let nu = self.fluid.kinematic_viscosity_m2_s;
        Ok(match definition {
            Reynolds::Seed => r2 / nu,
            Reynolds::SecondMoment => self.r2_sq * r2 / nu,
            Reynolds::MeanChordTip {
                stroke_amplitude_rad,
            } => {
                positive("stroke_amplitude_rad", stroke_amplitude_rad)?;
                2.0 * stroke_amplitude_rad * self.wing_length_m * self.mean_chord_m() / nu
            }
        })
    }

    /// Reynolds number at this scale's own frequency, for `definition` (dimensionless).
    pub fn reynolds(&self, definition: Reynolds) -> Result<f64, ScalingError> {
        Ok(self.frequency_hz * self.reynolds_per_hz(definition)?)
    }

    /// The quasi-steady translational force scale `ρ n² R⁴ r̂₂² / AR` (N per unit force
    /// coefficient and per unit squared stroke amplitude): the same wingbeat angles and force
    /// coefficients give forces proportional to it.
    pub fn force_scale_n(&self) -> f64 {
        let r = self.wing_length_m;
        self.fluid.density_kg_m3
            * self.frequency_hz
            * self.frequency_hz
            * r
            * r
            * r
            * r
            * self.r2_sq
            / self.aspect_ratio
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seed_presets_validate() {
        assert!(Scale::SEED_FLY.validate().is_ok());
        assert!(Scale::SEED_ROBOFLY.validate().is_ok());
        assert!((Scale::SEED_FLY.wing_area_m2() - 2.66e-6).abs() < 1e-12);
    }

    /// The seed's planforms give the seed's scales; a root offset moves R and r̂₂² to the joint.
    #[test]
    fn scale_from_planform() {
        let robot = Scale::from_planform(&Planform::robot(), 0.26, Fluid::MINERAL_OIL_25C).unwrap();
        assert_eq!(robot.wing_length_m, Scale::SEED_ROBOFLY.wing_length_m);
        assert!((robot.r2_sq - Scale::SEED_ROBOFLY.r2_sq).abs() < 1e-9);
        assert_eq!(robot.fluid, Scale::SEED_ROBOFLY.fluid);
        let fly = Scale::from_planform(&Planform::fly(), 189.0, Fluid::AIR_25C).unwrap();
        assert!((fly.r2_sq - 0.40).abs() < 1e-9);
        // The default robot wing keeps the fly's aspect ratio.
        assert!((robot.aspect_ratio / fly.aspect_ratio - 1.0).abs() < 1e-12);
        assert!((fly.wing_area_m2() - Planform::fly().area_m2).abs() < 1e-18);
        // Root offset: S r̂₂² R² is the second moment of area about the joint (quadrature).
        let pf = Planform::robot().with_root_offset(0.02);
        let s = Scale::from_planform(&pf, 0.26, Fluid::MINERAL_OIL_25C).unwrap();
        assert!((s.wing_length_m - 0.25).abs() < 1e-15);
        let el = pf.blade_elements(4000).unwrap();
        let i2: f64 = el
            .iter()
            .map(|e| e.chord_m * e.width_m * e.radius_m.powi(2))
            .sum();
        let ours = s.r2_sq * s.wing_area_m2() * s.wing_length_m.powi(2);
        assert!((ours / i2 - 1.0).abs() < 1e-5, "{ours} vs {i2}");
        let e = Scale::from_planform(&Planform::robot(), 0.0, Fluid::AIR_25C).unwrap_err();
        assert_eq!(e.parameter(), "frequency_hz");
    }

    #[test]
    fn seed_reynolds_of_the_fly() {
        // 189 · (3e-3)² / 15.7e-6 = 108.3
        let re = Scale::SEED_FLY.reynolds(Reynolds::Seed).unwrap();
        assert!((re - 108.343_949).abs() < 1e-5, "{re}");
        let re2 = Scale::SEED_FLY.reynolds(Reynolds::SecondMoment).unwrap();
        assert!((re2 - 0.4 * re).abs() < 1e-9);
    }

    #[test]
    fn errors_name_the_field() {
        let e = Scale::new(0.0, 0.4, 1.0, Fluid::AIR_25C).unwrap_err();
        assert_eq!(e.parameter(), "wing_length_m");
        let e = Scale::new(1.0, 1.5, 1.0, Fluid::AIR_25C).unwrap_err();
        assert!(matches!(e, ScalingError::OutOfRange { .. }));
        assert_eq!(e.parameter(), "r2_sq");
        let e = Scale::new(1.0, 0.4, f64::INFINITY, Fluid::AIR_25C).unwrap_err();
        assert_eq!(e.parameter(), "frequency_hz");
        let e = Scale::SEED_FLY.with_aspect_ratio(-3.0).unwrap_err();
        assert_eq!(e.parameter(), "aspect_ratio");
        let e = Scale::SEED_FLY
            .reynolds(Reynolds::MeanChordTip {
                stroke_amplitude_rad: f64::NAN,
            })
            .unwrap_err();
        assert_eq!(e.parameter(), "stroke_amplitude_rad");
    }
}
