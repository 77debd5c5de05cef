//! Simulated 6-axis force/torque transducer, modelled the way labs use them.
//!
//! Signal chain, per simulation step (simulated time only, no wall clock):
//!
//! 1. true wrench in the sensor frame (N, N·m) → **mount resonance** (second order per axis,
//!    unit DC gain; the loaded plate rings on the transducer's stiffness);
//! 2. \+ **bias**: power-up offset, random walk, temperature term `k · ΔT(t)`, and drifting-bias
//!    faults (in output-axis units, so they map into the gauges like a load); `ΔT` and the
//!    faults at the absolute rig time, which survives a restart of the simulator
//!    ([`ForceTorqueSensor::set_time_origin_s`]);
//! 3. → six **gauge voltages** through the sensitivity `S = C⁻¹` of the 6×6 calibration matrix
//!    `C` (ATI-style; [`Calibration::from_ati_xml`] or the default matrix);
//! 4. → analog **anti-alias low-pass** per gauge channel (first order, or second-order
//!    Butterworth);
//! 5. sampled at `sample_rate_hz` (default 1 kHz, up to 10 kHz); with **sequential sampling**
//!    gauge `i` is converted `i · channel_skew_s` after the sample instant (linear interpolation
//!    inside the simulation step);
//! 6. \+ **white noise** per output axis (σ in N, N·m, as data sheets give resolution), plus
//!    noise-burst faults; saturation faults force channels to the rail;
//! 7. → **ADC**: quantisation to `2·range/2^bits`, clamp to the range, **saturation flag per
//!    gauge channel**;
//! 8. − **tare** (gauge-space bias, the mean of N samples at rest, as the hardware does it) →
//!    `wrench = C · (gauges − tare)`; per-axis `over_range` flags against the rated ranges.
//!
//! Faults are configured ([`Fault`]): dropout for an interval (no samples; the next one carries
//! `dropped = true` and the lost sequence numbers), noise burst, saturation, drifting bias.
//!
//! Determinism: a seeded ChaCha20 generator (one stream for measurement noise, one for the bias
//! random walk); the same configuration, seed and inputs give bit-identical samples.
//!
//! ```
//! use sim_rig::sensor::{ForceTorqueSensor, SensorConfig};
//! let mut s = ForceTorqueSensor::new(SensorConfig::ideal(), 7)?;
//! let dt = 1e-4;
//! let mut got = None;
//! for n in 0..=10 {
//!     if let Some(sample) = s.step([0.1, 0.2, 0.3, 0.01, 0.02, 0.03], n as f64 * dt, dt) {
//!         got = Some(sample);
//!     }
//! }
//! let sample = got.expect("a 1 kHz sample within 1 ms");
//! assert!((sample.wrench[2] - 0.3).abs() < 1e-12);
//! # Ok::<(), sim_rig::sensor::SensorError>(())
//! ```

#![allow(clippy::needless_range_loop)] // fixed 6-axis loops read clearer with indices

pub mod calibration;
pub mod config;
mod filter;
mod off_or_table;

use std::collections::VecDeque;

use nalgebra::{Matrix6, Vector6};
use rand::SeedableRng;
use rand_chacha::ChaCha20Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

pub use calibration::{AXES, Calibration};
pub use config::{
    AdcConfig, BiasConfig, Fault, LowPassConfig, MAX_SAMPLE_RATE_HZ, ResonanceConfig, SensorConfig,
    TemperatureProfile,
};
use filter::{FirstOrder, SecondOrder};

/// Errors of the sensor model.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SensorError {
    /// A configuration field is out of range.
    #[error("sensor config `{field}` = {value}: {reason}")]
    Config {
        /// The field, e.g. `faults[1].end_s`.
        field: String,
        /// The offending value.
        value: f64,
        /// What is required.
        reason: &'static str,
    },
    /// A calibration file is malformed.
    #[error("{file}: calibration entry `{entry}`: {message}")]
    CalFile {
        /// File name as given to the parser.
        file: String,
        /// The element/axis/attribute, e.g. `UserAxis Fy values`.
        entry: String,
        /// What is wrong.
        message: String,
    },
    /// The calibration matrix cannot be inverted.
    #[error("calibration matrix from `{origin}` is singular")]
    SingularCalibration {
        /// Where the matrix came from.
        origin: String,
    },
    /// A step input is invalid (time or step not finite, step ≤ 0, wrench not finite).
    #[error("sensor step input `{input}` = {value} is invalid: {reason}")]
    Step {
        /// `t_s`, `dt_s` or `wrench[i]`.
        input: String,
        /// The offending value.
        value: f64,
        /// What is required.
        reason: &'static str,
    },
}

/// One delivered sample.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SensorSample {
    /// Nominal sample instant (s) = `sequence / sample_rate_hz`; gauge `i` was converted
    /// `i · channel_skew_s` later.
    pub t_s: f64,
    /// Sample number `k` on the acquisition clock (gaps after a dropout).
    pub sequence: i64,
    /// Calibrated, tared wrench Fx, Fy, Fz (N), Tx, Ty, Tz (N·m) in the sensor frame.
    pub wrench: [f64; 6],
    /// Converted gauge voltages before tare (V).
    pub raw_gauges: [f64; 6],
    /// Gauge channel at (or beyond) the ADC range, or forced there by a fault.
    pub saturated: [bool; 6],
    /// Output axis beyond the rated range of the calibration, judged on the whole (untared)
    /// load on the transducer: a tare does not add capacity.
    pub over_range: [bool; 6],
    /// One or more samples were lost immediately before this one.
    pub dropped: bool,
    /// A tare was collecting while this sample was taken (its wrench uses the previous tare).
    pub tare_in_progress: bool,
    /// Transducer temperature relative to its reference (K).
    pub temperature_delta_k: f64,
}

impl SensorSample {
    /// Whether any gauge channel saturated.
    pub fn any_saturated(&self) -> bool {
        self.saturated.iter().any(|s| *s)
    }
}

/// Result of a tare: statistics of the N samples at rest.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TareResult {
    /// Number of samples averaged.
    pub n: usize,
    /// Mean gauge voltages (V): the new gauge-space bias.
    pub mean_gauges_v: [f64; 6],
    /// Sample standard deviation of the gauge voltages (V).
    pub std_gauges_v: [f64; 6],
    /// The mean as a wrench, `C · mean` (N, N·m): the removed static load plus offset.
    pub mean_wrench: [f64; 6],
    /// Sample standard deviation of the per-sample wrench `C · g` (N, N·m). A σ well above the
    /// configured noise means the rig was not at rest.
    pub std_wrench: [f64; 6],
    /// Samples in the tare with a saturated channel (the tare is then not trustworthy).
    pub saturated_samples: usize,
    /// First and last sample instants (s).
    pub t_start_s: f64,
    /// Last sample instant (s).
    pub t_end_s: f64,
}

/// Progress of a tare.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TareState {
    /// No tare requested since the last completed one (or ever).
    Idle,
    /// Collecting `target` samples, `collected` so far.
    Collecting {
        /// Samples requested.
        target: usize,
        /// Samples collected.
        collected: usize,
    },
}

#[derive(Debug, Clone)]
struct TareAccumulator {
    target: usize,
    n: usize,
    mean_g: [f64; 6],
    m2_g: [f64; 6],
    mean_w: [f64; 6],
    m2_w: [f64; 6],
    saturated: usize,
    t_start: f64,
    t_end: f64,
}

impl TareAccumulator {
    fn new(target: usize) -> Self {
        TareAccumulator {
            target,
            n: 0,
            mean_g: [0.0; 6],
            m2_g: [0.0; 6],
            mean_w: [0.0; 6],
            m2_w: [0.0; 6],
            saturated: 0,
            t_start: 0.0,
            t_end: 0.0,
        }
    }

    fn add(&mut self, t: f64, g: &[f64; 6], w: &[f64; 6], saturated: bool) {
        if self.n == 0 {
            self.t_start = t;
        }
        self.t_end = t;
        self.n += 1;
        let n = self.n as f64;
        for i in 0..6 {
            let d = g[i] - self.mean_g[i];
            self.mean_g[i] += d / n;
            self.m2_g[i] += d * (g[i] - self.mean_g[i]);
            let d = w[i] - self.mean_w[i];
            self.mean_w[i] += d / n;
            self.m2_w[i] += d * (w[i] - self.mean_w[i]);
        }
        if saturated {
            self.saturated += 1;
        }
    }

    fn result(&self) -> TareResult {
        let var = |m2: f64| {
            if self.n > 1 {
                (m2 / (self.n - 1) as f64).sqrt()
            } else {
                0.0
            }
        };
        TareResult {
            n: self.n,
            mean_gauges_v: self.mean_g,
            std_gauges_v: self.m2_g.map(var),
            mean_wrench: self.mean_w,
            std_wrench: self.m2_w.map(var),
            saturated_samples: self.saturated,
            t_start_s: self.t_start,
            t_end_s: self.t_end,
        }
    }
}

#[derive(Debug, Clone)]
enum AntiAlias {
    First([FirstOrder; 6]),
    Second(Box<[SecondOrder; 6]>),
}

#[derive(Debug, Clone)]
struct Running {
    resonance: Option<[SecondOrder; 6]>,
    anti_alias: Option<AntiAlias>,
    t_prev: f64,
    g_prev: [f64; 6],
    next_k: i64,
    captured: [Option<f64>; 6],
}

/// The simulated transducer. See the [module docs](self) for the signal chain.
#[derive(Debug, Clone)]
pub struct ForceTorqueSensor {
    config: SensorConfig,
    calibration: Calibration,
    c: Matrix6<f64>,
    s: Matrix6<f64>,
    rng_noise: ChaCha20Rng,
    rng_walk: ChaCha20Rng,
    walk: [f64; 6],
    run: Option<Running>,
    gap: bool,
    ready: VecDeque<SensorSample>,
    tare_gauges: [f64; 6],
    tare_acc: Option<TareAccumulator>,
    last_tare: Option<TareResult>,
    rejected_steps: u64,
    /// Absolute rig time of this sensor's `t = 0` (s): see [`ForceTorqueSensor::set_time_origin_s`].
    time_origin_s: f64,
}

impl ForceTorqueSensor {
    /// A sensor with `config` (validated) and RNG `seed`.
    pub fn new(config: SensorConfig, seed: u64) -> Result<Self, SensorError> {
        config.validate()?;
        let calibration = config.calibration.clone().unwrap_or_default();
        let s = calibration.sensitivity()?;
        let c = calibration.matrix6();
        let mut rng_noise = ChaCha20Rng::seed_from_u64(seed);
        rng_noise.set_stream(1);
        let mut rng_walk = ChaCha20Rng::seed_from_u64(seed);
        rng_walk.set_stream(2);
        Ok(ForceTorqueSensor {
            config,
            calibration,
            c,
            s,
            rng_noise,
            rng_walk,
            walk: [0.0; 6],
            run: None,
            gap: false,
            ready: VecDeque::new(),
            tare_gauges: [0.0; 6],
            tare_acc: None,
            last_tare: None,
            rejected_steps: 0,
            time_origin_s: 0.0,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &SensorConfig {
        &self.config
    }

    /// The calibration in use.
    pub fn calibration(&self) -> &Calibration {
        &self.calibration
    }

    /// Sample period 1/fs (s).
    pub fn sample_period_s(&self) -> f64 {
        1.0 / self.config.sample_rate_hz
    }

    /// Advance the transducer to simulated time `t_s` (s), the end of a step of `dt_s` (s), with
    /// the true wrench at `t_s` in the sensor frame (N, N·m). Returns the oldest sample that
    /// has become due, if any.
    ///
    /// The filters are discretised exactly for an input linear across the step, so any `dt_s`
    /// is accurate for inputs that are smooth on that scale. With `dt_s > 1/sample_rate_hz`
    /// several samples can become due at once: the rest wait in a queue, see [`ForceTorqueSensor::pop_ready`]. Invalid input (non-finite, or
    /// `dt_s ≤ 0`) leaves the sensor unchanged and counts in
    /// [`ForceTorqueSensor::rejected_steps`]; [`ForceTorqueSensor::try_step`] reports it.
    pub fn step(&mut self, true_wrench: [f64; 6], t_s: f64, dt_s: f64) -> Option<SensorSample> {
        match self.try_step(true_wrench, t_s, dt_s) {
            Ok(s) => s,
            Err(_) => {
                self.rejected_steps += 1;
                self.ready.pop_front()
            }
        }
    }

    /// [`ForceTorqueSensor::step`] that reports invalid input as an error.
    pub fn try_step(
        &mut self,
        true_wrench: [f64; 6],
        t_s: f64,
        dt_s: f64,
    ) -> Result<Option<SensorSample>, SensorError> {
        let bad = |input: String, value: f64, reason| SensorError::Step {
            input,
            value,
            reason,
        };
        if !t_s.is_finite() {
            return Err(bad("t_s".into(), t_s, "must be finite"));
        }
        if !(dt_s.is_finite() && dt_s > 0.0) {
            return Err(bad("dt_s".into(), dt_s, "must be finite and > 0"));
        }
        for (i, v) in true_wrench.iter().enumerate() {
            if !v.is_finite() {
                return Err(bad(format!("wrench[{i}]"), *v, "must be finite"));
            }
        }
        if let Some(r) = &self.run
            && t_s <= r.t_prev
        {
            return Err(bad("t_s".into(), t_s, "must increase from step to step"));
        }
        self.advance(true_wrench, t_s, dt_s);
        Ok(self.ready.pop_front())
    }

    /// Take the next queued sample (when one step made several due).
    pub fn pop_ready(&mut self) -> Option<SensorSample> {
        self.ready.pop_front()
    }

    /// Number of queued samples.
    pub fn ready_len(&self) -> usize {
        self.ready.len()
    }

    /// Steps rejected by [`ForceTorqueSensor::step`] for invalid input.
    pub fn rejected_steps(&self) -> u64 {
        self.rejected_steps
    }

    /// Start a tare over the next `n_samples` delivered samples (dropped samples do not count).
    /// When they are in, their mean gauge voltages become the gauge-space bias subtracted from
    /// every later sample, and [`ForceTorqueSensor::last_tare`] holds the statistics. A tare
    /// started while another is collecting restarts it.
    pub fn start_tare(&mut self, n_samples: usize) -> Result<(), SensorError> {
        if n_samples == 0 {
            return Err(SensorError::Config {
                field: "tare.n_samples".into(),
                value: 0.0,
                reason: "must be ≥ 1",
            });
        }
        self.tare_acc = Some(TareAccumulator::new(n_samples));
        Ok(())
    }

    /// Progress of the tare.
    pub fn tare_state(&self) -> TareState {
        match &self.tare_acc {
            None => TareState::Idle,
            Some(a) => TareState::Collecting {
                target: a.target,
                collected: a.n,
            },
        }
    }

    /// Statistics of the last completed tare.
    pub fn last_tare(&self) -> Option<&TareResult> {
        self.last_tare.as_ref()
    }

    /// The gauge-space bias being subtracted (V).
    pub fn tare_gauges_v(&self) -> [f64; 6] {
        self.tare_gauges
    }

    /// Set the gauge-space bias directly (V), e.g. restored from a previous session.
    pub fn set_tare_gauges_v(&mut self, gauges_v: [f64; 6]) -> Result<(), SensorError> {
        for (i, v) in gauges_v.iter().enumerate() {
            if !v.is_finite() {
                return Err(SensorError::Config {
                    field: format!("tare_gauges_v[{i}]"),
                    value: *v,
                    reason: "must be finite",
                });
            }
        }
        self.tare_gauges = gauges_v;
        Ok(())
    }

    /// Place this sensor's clock on the rig's: its `t = 0` is the absolute rig time
    /// `t0_s` (s). The temperature term `k · ΔT`, the drifting-bias faults and the intervals of
    /// every fault are functions of the absolute time `t0_s + t`, so a simulator restarted for
    /// each segment of a stream (with the segment's start as origin) sees the same slow drift a
    /// transducer powered on through the whole run would. The bias random walk and the sample
    /// grid stay on the sensor's own clock. Default 0.
    pub fn set_time_origin_s(&mut self, t0_s: f64) -> Result<(), SensorError> {
        if !t0_s.is_finite() {
            return Err(SensorError::Config {
                field: "time_origin_s".into(),
                value: t0_s,
                reason: "must be finite",
            });
        }
        self.time_origin_s = t0_s;
        Ok(())
    }

    /// Absolute rig time of this sensor's `t = 0` (s).
    pub fn time_origin_s(&self) -> f64 {
        self.time_origin_s
    }

    /// Remove the tare (bias = 0) and cancel a collecting one.
    pub fn clear_tare(&mut self) {
        self.tare_gauges = [0.0; 6];
        self.tare_acc = None;
    }

    fn bias(&mut self, t_local: f64, dt: f64) -> [f64; 6] {
        // Slow terms follow the absolute rig time.
        let t = self.time_origin_s + t_local;
        let b = &self.config.bias;
        let dtemp = b.temperature.delta_k(t);
        let sq = dt.sqrt();
        let mut out = [0.0; 6];
        for (i, o) in out.iter_mut().enumerate() {
            let sigma = b.random_walk_per_sqrt_s[i];
            if sigma > 0.0 {
                let z: f64 = StandardNormal.sample(&mut self.rng_walk);
                self.walk[i] += sigma * sq * z;
            }
            *o = b.initial[i] + self.walk[i] + b.temperature_coeff_per_k[i] * dtemp;
        }
        for f in &self.config.faults {
            if let Fault::DriftingBias {
                start_s,
                end_s,
                rate_per_s,
            } = f
                && t > *start_s
            {
                let dur = t.min(*end_s) - start_s;
                for i in 0..6 {
                    out[i] += rate_per_s[i] * dur;
                }
            }
        }
        out
    }

    fn advance(&mut self, w: [f64; 6], t: f64, dt: f64) {
        let bias = self.bias(t, dt);
        let first = self.run.is_none();
        if first {
            let resonance = self.config.mount_resonance.map(|r| {
                w.map(|x| SecondOrder::at_rest(r.natural_frequency_hz, r.damping_ratio, x))
            });
            let loaded: [f64; 6] = std::array::from_fn(|i| w[i] + bias[i]);
            let a = self.gauges_of(&loaded);
            let anti_alias = self.config.anti_alias.map(|lp| match lp.order {
                1 => AntiAlias::First(a.map(|x| FirstOrder::at_rest(lp.cutoff_hz, x))),
                _ => AntiAlias::Second(Box::new(a.map(|x| {
                    SecondOrder::at_rest(lp.cutoff_hz, std::f64::consts::FRAC_1_SQRT_2, x)
                }))),
            });
            let fs = self.config.sample_rate_hz;
            let t0 = t - dt;
            let next_k = (t0 * fs + 1e-6).floor() as i64 + 1;
            self.run = Some(Running {
                resonance,
                anti_alias,
                t_prev: t0,
                g_prev: a,
                next_k,
                captured: [None; 6],
            });
        }
        // Split borrows: take the running state out, put it back at the end.
        let Some(mut run) = self.run.take() else {
            return;
        };
        let wm: [f64; 6] = match &mut run.resonance {
            Some(r) => std::array::from_fn(|i| r[i].step(w[i], dt)),
            None => w,
        };
        let loaded: [f64; 6] = std::array::from_fn(|i| wm[i] + bias[i]);
        let a = self.gauges_of(&loaded);
        let g: [f64; 6] = match &mut run.anti_alias {
            Some(AntiAlias::First(f)) => std::array::from_fn(|i| f[i].step(a[i], dt)),
            Some(AntiAlias::Second(f)) => std::array::from_fn(|i| f[i].step(a[i], dt)),
            None => a,
        };
        let fs = self.config.sample_rate_hz;
        let skew = self.config.channel_skew_s;
        let eps = 1e-9 / fs;
        let span = t - run.t_prev;
        loop {
            let tk = run.next_k as f64 / fs;
            for ch in 0..6 {
                if run.captured[ch].is_none() {
                    let tau = tk + ch as f64 * skew;
                    if tau <= t + eps {
                        let wgt = ((tau - run.t_prev) / span).clamp(0.0, 1.0);
                        run.captured[ch] = Some(run.g_prev[ch] + wgt * (g[ch] - run.g_prev[ch]));
                    }
                }
            }
            if run.captured.iter().all(Option::is_some) {
                let vals = run.captured.map(|v| v.unwrap_or(0.0));
                self.finalize(run.next_k, tk, vals);
                run.next_k += 1;
                run.captured = [None; 6];
            } else {
                break;
            }
        }
        run.t_prev = t;
        run.g_prev = g;
        self.run = Some(run);
    }

    fn gauges_of(&self, wrench: &[f64; 6]) -> [f64; 6] {
        let v = self.s * Vector6::from_column_slice(wrench);
        std::array::from_fn(|i| v[i])
    }

    fn finalize(&mut self, k: i64, tk: f64, mut g: [f64; 6]) {
        // Fault intervals and the temperature are on the absolute rig clock.
        let tk_abs = self.time_origin_s + tk;
        // Noise is drawn for every sample instant, delivered or not, so that a dropout does not
        // shift the noise of later samples.
        let mut sigma = self.config.noise_std;
        for f in &self.config.faults {
            if let Fault::NoiseBurst { noise_std, .. } = f
                && f.active(tk_abs)
            {
                for i in 0..6 {
                    sigma[i] = sigma[i].hypot(noise_std[i]);
                }
            }
        }
        let z: [f64; 6] = std::array::from_fn(|_| StandardNormal.sample(&mut self.rng_noise));
        let n: [f64; 6] = std::array::from_fn(|i| sigma[i] * z[i]);
        if sigma.iter().any(|s| *s > 0.0) {
            let gn = self.gauges_of(&n);
            for i in 0..6 {
                g[i] += gn[i];
            }
        }
        if self
            .config
            .faults
            .iter()
            .any(|f| matches!(f, Fault::Dropout { .. }) && f.active(tk_abs))
        {
            self.gap = true;
            return;
        }
        let mut saturated = [false; 6];
        let rail = self.config.adc.map_or(10.0, |a| a.range_v);
        for f in &self.config.faults {
            if let Fault::Saturation { channels, .. } = f
                && f.active(tk_abs)
            {
                for i in 0..6 {
                    if channels[i] {
                        g[i] = rail;
                        saturated[i] = true;
                    }
                }
            }
        }
        if let Some(adc) = self.config.adc {
            let lsb = adc.lsb_v();
            let max_code = 2f64.powi(adc.bits as i32 - 1) - 1.0;
            let min_code = -(max_code + 1.0);
            for i in 0..6 {
                let code = (g[i] / lsb).round();
                let clamped = code.clamp(min_code, max_code);
                if clamped != code || code == max_code || code == min_code {
                    saturated[i] = true;
                }
                g[i] = clamped * lsb;
            }
        }
        let tared: [f64; 6] = std::array::from_fn(|i| g[i] - self.tare_gauges[i]);
        let wv = self.c * Vector6::from_column_slice(&tared);
        let wrench: [f64; 6] = std::array::from_fn(|i| wv[i]);
        // The rated range is the transducer's load capacity: it applies to the whole load on
        // it (untared), not to the reading after a tare took a preload away.
        let wa = self.c * Vector6::from_column_slice(&g);
        let wabs: [f64; 6] = std::array::from_fn(|i| wa[i]);
        let over_range: [bool; 6] =
            std::array::from_fn(|i| wabs[i].abs() > self.calibration.max[i]);
        let tare_in_progress = self.tare_acc.is_some();
        if let Some(acc) = &mut self.tare_acc {
            acc.add(tk, &g, &wabs, saturated.iter().any(|s| *s));
            if acc.n >= acc.target {
                let r = acc.result();
                self.tare_gauges = r.mean_gauges_v;
                self.last_tare = Some(r);
                self.tare_acc = None;
            }
        }
        self.ready.push_back(SensorSample {
            t_s: tk,
            sequence: k,
            wrench,
            raw_gauges: g,
            saturated,
            over_range,
            dropped: std::mem::take(&mut self.gap),
            tare_in_progress,
            temperature_delta_k: self.config.bias.temperature.delta_k(tk_abs),
        });
    }
}

#[cfg(test)]
mod tests;
