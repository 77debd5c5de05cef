//! Configuration of the simulated F/T transducer (serde, SI units, `Default` = a realistic
//! lab sensor; [`SensorConfig::ideal`] = every imperfection off).

use serde::{Deserialize, Serialize};

use super::SensorError;
use super::calibration::Calibration;

/// Highest supported sample rate (Hz).
pub const MAX_SAMPLE_RATE_HZ: f64 = 10_000.0;

/// The transducer and its data acquisition.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SensorConfig {
    /// Sample rate of the acquisition (Hz), in (0, 10 000]. Default 1000.
    pub sample_rate_hz: f64,
    /// Sequential (multiplexed) sampling: gauge channel `i` is converted `i · channel_skew_s`
    /// after the sample instant (s). 0 = simultaneous sample-and-hold. `5 · skew` must be shorter
    /// than the sample period.
    pub channel_skew_s: f64,
    /// Calibration matrix and rated ranges; `None` = [`Calibration::default`].
    pub calibration: Option<Calibration>,
    /// Analog anti-alias low-pass on each gauge channel; `None` (`false` in a file) = none.
    #[serde(with = "super::off_or_table")]
    pub anti_alias: Option<LowPassConfig>,
    /// Mount resonance between the loaded plate and the transducer; `None` (`false` in a
    /// file) = rigid mount.
    #[serde(with = "super::off_or_table")]
    pub mount_resonance: Option<ResonanceConfig>,
    /// White measurement noise, standard deviation per output axis per sample:
    /// Fx, Fy, Fz (N), Tx, Ty, Tz (N·m).
    pub noise_std: [f64; 6],
    /// Offsets and drift of the gauge bridges (in output-axis units).
    pub bias: BiasConfig,
    /// Analog-to-digital converter; `None` (`false` in a file) = ideal (no quantisation, no
    /// range limit).
    #[serde(with = "super::off_or_table")]
    pub adc: Option<AdcConfig>,
    /// Injected faults.
    pub faults: Vec<Fault>,
}

impl Default for SensorConfig {
    fn default() -> Self {
        SensorConfig {
            sample_rate_hz: 1000.0,
            channel_skew_s: 0.0,
            calibration: None,
            anti_alias: Some(LowPassConfig::default()),
            mount_resonance: Some(ResonanceConfig::default()),
            // Gauge noise is a voltage: in output units it scales with the rated range of the
            // default transducer (130 N, 400 N, 10 N·m): 2.5e-4, 1.7e-4 and 1.25e-4 of it.
            noise_std: [0.0325, 0.0325, 0.0667, 1.25e-3, 1.25e-3, 1.25e-3],
            bias: BiasConfig::default(),
            adc: Some(AdcConfig::default()),
            faults: Vec::new(),
        }
    }
}

impl SensorConfig {
    /// Every imperfection off: no filter, rigid mount, no noise, no bias, ideal ADC, no faults,
    /// default calibration, 1 kHz. The output equals the input wrench to rounding.
    pub fn ideal() -> Self {
        SensorConfig {
            sample_rate_hz: 1000.0,
            channel_skew_s: 0.0,
            calibration: None,
            anti_alias: None,
            mount_resonance: None,
            noise_std: [0.0; 6],
            bias: BiasConfig::zero(),
            adc: None,
            faults: Vec::new(),
        }
    }

    /// Check every field; the error names it (`anti_alias.cutoff_hz`, `faults[1].end_s`, …).
    pub fn validate(&self) -> Result<(), SensorError> {
        let fs = self.sample_rate_hz;
        positive("sample_rate_hz", fs)?;
        if fs > MAX_SAMPLE_RATE_HZ {
            return Err(bad("sample_rate_hz", fs, "must be ≤ 10000 Hz"));
        }
        non_negative("channel_skew_s", self.channel_skew_s)?;
        if 5.0 * self.channel_skew_s >= 1.0 / fs {
            return Err(bad(
                "channel_skew_s",
                self.channel_skew_s,
                "5 × skew must be shorter than the sample period",
            ));
        }
        if let Some(c) = &self.calibration {
            c.sensitivity()?;
        }
        if let Some(lp) = &self.anti_alias {
            positive("anti_alias.cutoff_hz", lp.cutoff_hz)?;
            if !(lp.order == 1 || lp.order == 2) {
                return Err(bad(
                    "anti_alias.order",
                    f64::from(lp.order),
                    "must be 1 or 2",
                ));
            }
        }
        if let Some(r) = &self.mount_resonance {
            positive(
                "mount_resonance.natural_frequency_hz",
                r.natural_frequency_hz,
            )?;
            positive("mount_resonance.damping_ratio", r.damping_ratio)?;
        }
        for (i, v) in self.noise_std.iter().enumerate() {
            non_negative(&format!("noise_std[{i}]"), *v)?;
        }
        self.bias.validate()?;
        if let Some(a) = &self.adc {
            if !(1..=32).contains(&a.bits) {
                return Err(bad("adc.bits", f64::from(a.bits), "must be in 1..=32"));
            }
            positive("adc.range_v", a.range_v)?;
        }
        for (i, f) in self.faults.iter().enumerate() {
            f.validate(i)?;
        }
        Ok(())
    }
}

/// Analog anti-alias low-pass (Butterworth).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LowPassConfig {
    /// −3 dB cutoff frequency (Hz). Default 300 (below the 500 Hz Nyquist frequency of 1 kHz).
    pub cutoff_hz: f64,
    /// Filter order, 1 or 2 (2 = Butterworth, ζ = 1/√2). Default 2.
    pub order: u8,
}

impl Default for LowPassConfig {
    fn default() -> Self {
        LowPassConfig {
            cutoff_hz: 300.0,
            order: 2,
        }
    }
}

/// Second-order mount resonance applied to the wrench before the gauges.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ResonanceConfig {
    /// Natural frequency (Hz). Default 200 (a few kg of plate and motors on a stiff transducer).
    pub natural_frequency_hz: f64,
    /// Damping ratio ζ (dimensionless). Default 0.05.
    pub damping_ratio: f64,
}

impl Default for ResonanceConfig {
    fn default() -> Self {
        ResonanceConfig {
            natural_frequency_hz: 200.0,
            damping_ratio: 0.05,
        }
    }
}

/// Gauge-bridge offset and drift, expressed in output-axis units (N, N·m).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BiasConfig {
    /// Offset at power-up (unloaded reading), per axis (N, N·m). Removed by a tare.
    pub initial: [f64; 6],
    /// Random-walk intensity per axis (N/√s, N·m/√s): the bias changes by
    /// `N(0, (σ √dt)²)` per step of `dt`.
    pub random_walk_per_sqrt_s: [f64; 6],
    /// Temperature coefficient per axis (N/K, N·m/K).
    pub temperature_coeff_per_k: [f64; 6],
    /// Temperature history of the transducer relative to its tare/calibration temperature.
    pub temperature: TemperatureProfile,
}

impl Default for BiasConfig {
    fn default() -> Self {
        BiasConfig {
            initial: [0.8, -0.5, 2.0, 0.02, -0.015, 0.01],
            random_walk_per_sqrt_s: [2e-4, 2e-4, 4e-4, 5e-6, 5e-6, 5e-6],
            temperature_coeff_per_k: [4e-3, 4e-3, 1e-2, 1e-4, 1e-4, 1e-4],
            temperature: TemperatureProfile::default(),
        }
    }
}

impl BiasConfig {
    /// No offset, no drift.
    pub fn zero() -> Self {
        BiasConfig {
            initial: [0.0; 6],
            random_walk_per_sqrt_s: [0.0; 6],
            temperature_coeff_per_k: [0.0; 6],
            temperature: TemperatureProfile::constant(),
        }
    }

    fn validate(&self) -> Result<(), SensorError> {
        for i in 0..6 {
            finite(&format!("bias.initial[{i}]"), self.initial[i])?;
            non_negative(
                &format!("bias.random_walk_per_sqrt_s[{i}]"),
                self.random_walk_per_sqrt_s[i],
            )?;
            finite(
                &format!("bias.temperature_coeff_per_k[{i}]"),
                self.temperature_coeff_per_k[i],
            )?;
        }
        let t = &self.temperature;
        finite("bias.temperature.offset_k", t.offset_k)?;
        finite("bias.temperature.rate_k_per_s", t.rate_k_per_s)?;
        finite("bias.temperature.amplitude_k", t.amplitude_k)?;
        positive("bias.temperature.period_s", t.period_s)?;
        Ok(())
    }
}

/// Temperature of the transducer relative to its reference (K):
/// `ΔT(t) = offset_k + rate_k_per_s · t + amplitude_k · sin(2π t / period_s)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TemperatureProfile {
    /// Constant offset (K).
    pub offset_k: f64,
    /// Linear warm-up rate (K/s). Default 2·10⁻⁴ (0.7 K per hour of motor heat).
    pub rate_k_per_s: f64,
    /// Amplitude of a periodic swing (K), e.g. building air conditioning. Default 0.2.
    pub amplitude_k: f64,
    /// Period of the swing (s). Default 1800.
    pub period_s: f64,
}

impl Default for TemperatureProfile {
    fn default() -> Self {
        TemperatureProfile {
            offset_k: 0.0,
            rate_k_per_s: 2e-4,
            amplitude_k: 0.2,
            period_s: 1800.0,
        }
    }
}

impl TemperatureProfile {
    /// ΔT = 0 at all times.
    pub fn constant() -> Self {
        TemperatureProfile {
            offset_k: 0.0,
            rate_k_per_s: 0.0,
            amplitude_k: 0.0,
            period_s: 1.0,
        }
    }

    /// ΔT(t) (K) at simulated time `t_s` (s).
    pub fn delta_k(&self, t_s: f64) -> f64 {
        self.offset_k
            + self.rate_k_per_s * t_s
            + self.amplitude_k * (2.0 * std::f64::consts::PI * t_s / self.period_s).sin()
    }
}

/// Analog-to-digital converter of the gauge channels.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AdcConfig {
    /// Resolution (bits), 1–32. Default 16.
    pub bits: u32,
    /// Bipolar input range ±`range_v` (V). Default 10.
    pub range_v: f64,
}

impl Default for AdcConfig {
    fn default() -> Self {
        AdcConfig {
            bits: 16,
            range_v: 10.0,
        }
    }
}

impl AdcConfig {
    /// Voltage of one count (V): `2 · range_v / 2^bits`.
    pub fn lsb_v(&self) -> f64 {
        2.0 * self.range_v / 2f64.powi(self.bits as i32)
    }
}

/// A fault injected over an interval of simulated time `[start_s, end_s)`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Fault {
    /// No samples are delivered (cable or bus dropout). The next delivered sample has
    /// `dropped = true`, and its `sequence` shows how many were lost.
    Dropout {
        /// Start (s).
        start_s: f64,
        /// End (s).
        end_s: f64,
    },
    /// Extra white noise, standard deviation per axis (N, N·m), on top of `noise_std`.
    NoiseBurst {
        /// Start (s).
        start_s: f64,
        /// End (s).
        end_s: f64,
        /// Extra noise per axis (N, N·m).
        noise_std: [f64; 6],
    },
    /// Gauge channels stuck at the positive rail of the ADC range (or ±10 V without an ADC).
    Saturation {
        /// Start (s).
        start_s: f64,
        /// End (s).
        end_s: f64,
        /// Which gauge channels saturate.
        channels: [bool; 6],
    },
    /// A bias that grows linearly at `rate_per_s` between `start_s` and `end_s`, then stays.
    DriftingBias {
        /// Start (s).
        start_s: f64,
        /// End of the growth (s).
        end_s: f64,
        /// Drift rate per axis (N/s, N·m/s).
        rate_per_s: [f64; 6],
    },
}

impl Fault {
    /// The interval `[start_s, end_s)` (s).
    pub fn interval(&self) -> (f64, f64) {
        match self {
            Fault::Dropout { start_s, end_s }
            | Fault::NoiseBurst { start_s, end_s, .. }
            | Fault::Saturation { start_s, end_s, .. }
            | Fault::DriftingBias { start_s, end_s, .. } => (*start_s, *end_s),
        }
    }

    /// Whether `t_s` lies in the fault's interval.
    pub fn active(&self, t_s: f64) -> bool {
        let (a, b) = self.interval();
        t_s >= a && t_s < b
    }

    fn validate(&self, i: usize) -> Result<(), SensorError> {
        let (a, b) = self.interval();
        finite(&format!("faults[{i}].start_s"), a)?;
        finite(&format!("faults[{i}].end_s"), b)?;
        if b <= a {
            return Err(bad(
                &format!("faults[{i}].end_s"),
                b,
                "must be after start_s",
            ));
        }
        match self {
            Fault::NoiseBurst { noise_std, .. } => {
                for (j, v) in noise_std.iter().enumerate() {
                    non_negative(&format!("faults[{i}].noise_std[{j}]"), *v)?;
                }
            }
            Fault::DriftingBias { rate_per_s, .. } => {
                for (j, v) in rate_per_s.iter().enumerate() {
                    finite(&format!("faults[{i}].rate_per_s[{j}]"), *v)?;
                }
            }
            Fault::Dropout { .. } | Fault::Saturation { .. } => {}
        }
        Ok(())
    }
}

fn bad(field: &str, value: f64, reason: &'static str) -> SensorError {
    SensorError::Config {
        field: field.to_owned(),
        value,
        reason,
    }
}

fn finite(field: &str, v: f64) -> Result<(), SensorError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(bad(field, v, "must be finite"))
    }
}

fn positive(field: &str, v: f64) -> Result<(), SensorError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(bad(field, v, "must be finite and > 0"))
    }
}

fn non_negative(field: &str, v: f64) -> Result<(), SensorError> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(bad(field, v, "must be finite and ≥ 0"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_validate_and_round_trip_toml() {
        let c = SensorConfig::default();
        c.validate().unwrap();
        SensorConfig::ideal().validate().unwrap();
        let mut c2 = c.clone();
        c2.faults.push(Fault::Dropout {
            start_s: 1.0,
            end_s: 2.0,
        });
        let s = toml::to_string(&c2).unwrap();
        let back: SensorConfig = toml::from_str(&s).unwrap();
        assert_eq!(back, c2);
        let partial: SensorConfig = toml::from_str("sample_rate_hz = 5000.0").unwrap();
        assert_eq!(partial.sample_rate_hz, 5000.0);
        assert_eq!(partial.noise_std, c.noise_std);
        assert!(toml::from_str::<SensorConfig>("sample_rate = 5000.0").is_err());
    }

    #[test]
    fn errors_name_the_field() {
        let mut c = SensorConfig {
            sample_rate_hz: 20_000.0,
            ..SensorConfig::default()
        };
        let field = |c: &SensorConfig| match c.validate() {
            Err(SensorError::Config { field, .. }) => field,
            other => panic!("{other:?}"),
        };
        assert_eq!(field(&c), "sample_rate_hz");
        c.sample_rate_hz = 1000.0;
        c.channel_skew_s = 3e-4;
        assert_eq!(field(&c), "channel_skew_s");
        c.channel_skew_s = 0.0;
        c.faults.push(Fault::NoiseBurst {
            start_s: 2.0,
            end_s: 1.0,
            noise_std: [0.0; 6],
        });
        assert_eq!(field(&c), "faults[0].end_s");
        c.faults.clear();
        c.anti_alias = Some(LowPassConfig {
            cutoff_hz: 100.0,
            order: 3,
        });
        assert_eq!(field(&c), "anti_alias.order");
    }
}
