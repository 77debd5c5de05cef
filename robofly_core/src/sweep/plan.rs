//! The plan of a sweep: everything derived from its definition and rig file before anything
//! moves ([`SweepPlan`]), the run folder's file names ([`files`]) and the shards of a sweep
//! ([`Shard`]).

use std::path::{Path, PathBuf};

use anyhow::Context as _;
use kinematics::maneuver::RigLimits;
use kinematics::wingbeat::Wing;
use scaling::ScalingPair;

use crate::analysis::time_base::{self, TimeBase};
use crate::builtin::ConfigPath;
use crate::controller::{self, RigMotorMap, SafetyLimits, SegmentTrajectory};
use robofly_io::files::write_atomic;

use super::config::{self, Condition, LIMIT_MARGIN_DEG, SweepConfig};
use super::schedule::{Scheduled, bracket_with_baselines, schedule};

/// Everything derived from a sweep definition before anything moves.
#[derive(Debug, Clone)]
pub struct SweepPlan {
    /// The definition.
    pub cfg: SweepConfig,
    /// The rig configuration (servo calibration tables included).
    pub rig: sim_rig::config::RigConfig,
    /// Where the definition came from (for the report).
    pub source: String,
    /// The conditions, the global wingbeat first.
    pub conditions: Vec<Condition>,
    /// Their timeline.
    pub schedule: Vec<Scheduled>,
    /// Fly wingbeat frequency (Hz).
    pub fly_frequency_hz: f64,
    /// Robot wingbeat frequency (Hz).
    pub robot_frequency_hz: f64,
    /// Fly ↔ robot scaling at the robot frequency: the rig's wing and fluid against the fly of
    /// the prediction.
    pub pair: ScalingPair,
    /// The robot frequency's source, the Reynolds mismatch and the ratios (reported).
    pub time_base: TimeBase,
}

/// File names of a run folder.
pub mod files {
    /// The effective sweep definition (rig = `rig.toml`).
    pub const SWEEP: &str = "sweep.toml";
    /// The effective rig configuration.
    pub const RIG: &str = "rig.toml";
    /// The rosbag2 folder.
    pub const BAG: &str = "bag";
    /// `I/N` when the folder holds one shard of a sweep (`robofly sweep --shard`).
    pub const SHARD: &str = "shard";
}

/// The `index`-th (1-based) of `count` deterministic slices of a sweep's conditions: condition
/// `i` belongs to shard `i mod count + 1`. Every condition's timeline and seeds come from the
/// sweep alone, so a condition recorded in any shard is the one an unsharded run records.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// 1 ..= count.
    pub index: usize,
    /// Number of shards, ≥ 1.
    pub count: usize,
}

impl Shard {
    /// Whether condition `i` is in this shard.
    pub fn contains(&self, i: usize) -> bool {
        i % self.count + 1 == self.index
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl std::str::FromStr for Shard {
    type Err = String;
    fn from_str(text: &str) -> Result<Self, String> {
        let bad = || format!("`{text}`: a shard is I/N with 1 ≤ I ≤ N ≤ 100000, e.g. 2/4");
        let (i, n) = text.trim().split_once('/').ok_or_else(bad)?;
        let (index, count) = (
            i.trim().parse::<usize>().map_err(|_| bad())?,
            n.trim().parse::<usize>().map_err(|_| bad())?,
        );
        if index == 0 || index > count || count > 100_000 {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }
}

/// The conditions of `n` still to run: not in `done`, and in `shard` if there is one.
pub(super) fn pending_of(n: usize, done: &[usize], shard: Option<Shard>) -> Vec<usize> {
    (0..n)
        .filter(|i| !done.contains(i) && shard.is_none_or(|s| s.contains(*i)))
        .collect()
}

impl SweepPlan {
    /// Sensor → stroke-plane frame of the analysis, moments about the sweep's reference point
    /// on the rig ([`crate::analysis::reference`]).
    pub fn frame(&self) -> crate::analysis::SensorToStroke {
        crate::analysis::SensorToStroke::from_geometry(&rig_model::RigGeometry::new(&self.rig))
            .about(time_base::rig_reference_m(
                &self.rig,
                &self.cfg.moment_reference,
            ))
    }

    /// The quasi-steady prediction's configuration: the fly with the rig's joint spacing,
    /// moments about the same point of the fly as [`SweepPlan::frame`]'s of the rig.
    pub fn prediction_config(&self) -> kinematics::quasi_steady::QsConfig {
        time_base::fly_prediction_config_about(&self.rig, &self.pair, &self.cfg.moment_reference)
    }

    /// Load a sweep file and the rig configuration it names (relative to it); every error
    /// names the file and the key. A path that is not on disk but names a built-in file, or
    /// `builtin:NAME`, reads the copy embedded in the binary ([`crate::builtin`]).
    pub fn load(sweep_file: &Path) -> anyhow::Result<Self> {
        let sweep = ConfigPath::resolve(sweep_file)?;
        let cfg = SweepConfig::from_toml_str(&sweep.read()?, &sweep.to_string())?;
        let rig_path = sweep
            .join(&cfg.rig)
            .with_context(|| format!("key `rig` of {sweep}"))?;
        let rig_text = rig_path
            .read()
            .with_context(|| format!("key `rig` of {sweep}"))?;
        let mut rig = sim_rig::config::RigConfig::from_toml_str(&rig_text, &rig_path.to_string())?;
        if let Some(files) = &cfg.servo_calibration {
            for (wing, file) in Wing::BOTH.into_iter().zip(files) {
                let p = sweep
                    .join(file)
                    .and_then(|p| Ok((p.read()?, p)))
                    .with_context(|| format!("key `servo_calibration` of {sweep}"))?;
                rig.load_calibration(wing, &p.0, &p.1.to_string())?;
            }
        }
        Self::from_parts(cfg, rig, sweep.to_string())
    }

    /// The plan of a run folder written by [`SweepRun::create`](super::SweepRun::create) (for `--resume`).
    pub fn load_run_dir(dir: &Path) -> anyhow::Result<Self> {
        let p = dir.join(files::SWEEP);
        if !p.exists() {
            anyhow::bail!(
                "{} is not a sweep run folder: {} is missing",
                dir.display(),
                files::SWEEP
            );
        }
        Self::load(&p)
    }

    /// Build the plan from a checked definition and a rig configuration.
    pub fn from_parts(
        cfg: SweepConfig,
        rig: sim_rig::config::RigConfig,
        source: String,
    ) -> anyhow::Result<Self> {
        // The rig steps at its sensor rate and executes the setpoints on the spline through
        // them; the setpoints must land on its steps for every segment to start and end on one.
        let ratio = rig.sensor.sample_rate_hz / cfg.control_rate_hz;
        let ctl_ns = (1e9 / cfg.control_rate_hz).round() as i64;
        let step_ns = (1e9 / rig.sensor.sample_rate_hz).round() as i64;
        if ratio < 1.0 - 1e-9 || ctl_ns % step_ns != 0 {
            anyhow::bail!(
                "{source}: control_rate_hz = {} must divide the rig's sensor rate \
                 ([sensor] sample_rate_hz = {} Hz) into whole steps (e.g. {} or {} Hz)",
                cfg.control_rate_hz,
                rig.sensor.sample_rate_hz,
                rig.sensor.sample_rate_hz,
                rig.sensor.sample_rate_hz / 10.0
            );
        }
        // The maneuver generator checks the limits on sampled peaks; keep a margin so that the
        // control-rate trajectory between those samples never touches the mechanical stop.
        let margin = LIMIT_MARGIN_DEG.to_radians();
        let limits = RigLimits {
            stroke_max_rad: rig.geometry.stroke_limit - margin,
            deviation_max_rad: rig.geometry.deviation_limit - margin,
        };
        // The baseline repeated around every block of maneuver conditions (drift brackets).
        let conditions = bracket_with_baselines(cfg.conditions(limits)?, cfg.drift_block);
        let fly_f = conditions[0].wingbeat.frequency_hz;
        // The robot side of the pair is the rig's own wing and fluid.
        let (freq_source, given) = cfg.robot_frequency_source();
        let pair = time_base::rig_pair(
            &rig,
            fly_f,
            given.unwrap_or(config::DEFAULT_ROBOT_FREQUENCY_HZ),
        )
        .context("scaling the rig's [wing] and [fluid] against the fly")?;
        let robot_f = match given {
            Some(f) => f,
            None => {
                let f = pair.matched_robot_frequency_hz(time_base::REYNOLDS)?;
                anyhow::ensure!(
                    (config::MIN_ROBOT_FREQUENCY_HZ..=config::MAX_ROBOT_FREQUENCY_HZ).contains(&f),
                    "robot_frequency = \"matched\": the Reynolds-matched frequency of this rig's \
                     wing and fluid is {f} Hz, outside [{}, {}] Hz",
                    config::MIN_ROBOT_FREQUENCY_HZ,
                    config::MAX_ROBOT_FREQUENCY_HZ
                );
                f
            }
        };
        let pair = pair.with_robot_frequency(robot_f)?;
        let time_base = TimeBase::new(&pair, freq_source)?;
        let schedule = schedule(&cfg, &conditions, robot_f);
        Ok(SweepPlan {
            cfg,
            rig,
            source,
            conditions,
            schedule,
            fly_frequency_hz: fly_f,
            robot_frequency_hz: robot_f,
            pair,
            time_base,
        })
    }

    /// Write the effective definition and rig configuration into `dir`, so that the run can
    /// be resumed (or repeated) from the folder alone.
    pub(super) fn write_into(&self, dir: &Path) -> anyhow::Result<()> {
        let cfg = SweepConfig {
            rig: PathBuf::from(files::RIG),
            servo_calibration: None,
            ..self.cfg.clone()
        };
        write_atomic(
            &dir.join(files::SWEEP),
            toml::to_string(&cfg)?.as_bytes(),
            false,
        )?;
        write_atomic(
            &dir.join(files::RIG),
            self.rig.to_toml_string()?.as_bytes(),
            false,
        )?;
        Ok(())
    }

    /// The planned joint trajectory of condition `i` (checked by the safety filter, mapped).
    pub(super) fn plan_condition(
        &self,
        i: usize,
        map: &RigMotorMap,
        park: [f64; robofly_io::joint::JOINTS],
    ) -> anyhow::Result<Vec<controller::PlannedPoint>> {
        let c = &self.conditions[i];
        let src = SegmentTrajectory::new(
            park,
            self.cfg.blend_s,
            &c.wingbeat,
            self.robot_frequency_hz,
            self.cfg.wingbeats,
            self.cfg.blend_out_s,
        )
        .after_rest(self.cfg.rest_before(c));
        controller::plan(
            &src,
            SafetyLimits::default(),
            map,
            self.cfg.control_rate_hz,
            src.duration_s(),
        )
        .with_context(|| format!("condition `{}`", c.name))
    }
}
