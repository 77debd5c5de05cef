//! Test fluids: kinematic viscosity and density.

use serde::{Deserialize, Serialize};

use crate::error::{ScalingError, positive};

/// A Newtonian fluid as far as dynamic scaling needs it.
///
/// Deserialising validates the values (finite, > 0) and rejects unknown fields.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "FluidRepr")]
pub struct Fluid {
    /// Kinematic viscosity ν (m²/s).
    pub kinematic_viscosity_m2_s: f64,
    /// Density ρ (kg/m³).
    pub density_kg_m3: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FluidRepr {
    kinematic_viscosity_m2_s: f64,
    density_kg_m3: f64,
}

impl TryFrom<FluidRepr> for Fluid {
    type Error = ScalingError;
    fn try_from(r: FluidRepr) -> Result<Self, Self::Error> {
        Fluid::new(r.kinematic_viscosity_m2_s, r.density_kg_m3)
    }
}

impl Fluid {
    /// Air at 25 °C as in the seed (§3.2): ν = 15.7·10⁻⁶ m²/s, ρ = 1.18 kg/m³.
    pub const AIR_25C: Fluid = Fluid {
        kinematic_viscosity_m2_s: 15.7e-6,
        density_kg_m3: 1.18,
    };

    /// The RoboFly's mineral oil at 25 °C as in the seed (§3.2): ν = 115·10⁻⁶ m²/s,
    /// ρ = 880 kg/m³.
    pub const MINERAL_OIL_25C: Fluid = Fluid {
        kinematic_viscosity_m2_s: 115e-6,
        density_kg_m3: 880.0,
    };

    /// A validated fluid: both values finite and > 0.
    pub fn new(kinematic_viscosity_m2_s: f64, density_kg_m3: f64) -> Result<Self, ScalingError> {
        let f = Fluid {
            kinematic_viscosity_m2_s,
            density_kg_m3,
        };
        f.validate()?;
        Ok(f)
    }

    /// Check the fields (finite, > 0); the error names the field.
    pub fn validate(&self) -> Result<(), ScalingError> {
        positive(
            "fluid.kinematic_viscosity_m2_s",
            self.kinematic_viscosity_m2_s,
        )?;
        positive("fluid.density_kg_m3", self.density_kg_m3)?;
        Ok(())
    }

    /// Dynamic viscosity μ = ρ ν (Pa·s).
    pub fn dynamic_viscosity_pa_s(&self) -> f64 {
        self.density_kg_m3 * self.kinematic_viscosity_m2_s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_are_valid_and_match_the_seed() {
        assert!(Fluid::AIR_25C.validate().is_ok());
        assert!(Fluid::MINERAL_OIL_25C.validate().is_ok());
        assert_eq!(Fluid::MINERAL_OIL_25C.kinematic_viscosity_m2_s, 115e-6);
        assert_eq!(Fluid::AIR_25C.density_kg_m3, 1.18);
        let mu = Fluid::MINERAL_OIL_25C.dynamic_viscosity_pa_s();
        assert!((mu - 0.1012).abs() < 1e-12);
    }

    #[test]
    fn errors_name_the_field() {
        let e = Fluid::new(-1.0, 1.0).unwrap_err();
        assert_eq!(e.parameter(), "fluid.kinematic_viscosity_m2_s");
        assert!(matches!(e, ScalingError::NonPositive { .. }));
        let e = Fluid::new(1e-6, f64::NAN).unwrap_err();
        assert_eq!(e.parameter(), "fluid.density_kg_m3");
        assert!(matches!(e, ScalingError::NonFinite { .. }));
    }
}
