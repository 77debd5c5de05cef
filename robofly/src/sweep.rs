//! Maneuver sweeps: the sweep definition (TOML), the conditions it expands to, and the run
//! against a rig over a transport — streamed, recorded into one rosbag2 folder, analysed.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use anyhow::Context as _;
use kinematics::fit::periodic_closure;
use kinematics::maneuver::{
    GenerateOptions, Maneuver, ManeuverModel, ManeuverRequest, RigLimits, Strength, Variant,
};
use kinematics::nondim::NondimScales;
use kinematics::quasi_steady::{BodyMotion, QsConfig, QsModel};
use kinematics::wingbeat::{Angle, Wing, Wingbeat};
use scaling::{Reynolds, Scale, ScalingPair};
use serde::{Deserialize, Serialize};

use crate::analysis::{self, ConditionInput, ConditionResult, SensorToStroke};
use crate::controller::{
    self, JOINTS, JointSetpoint, JointTrajectorySource, MotorMap, MotorMapError, SafetyLimits,
    StreamConfig, WingbeatTrajectory,
};
use crate::record::BagWriter;
use crate::rig_node::{self, ClockMode, RigNodeConfig};
use crate::transport::ros2::NetworkConfig;
use crate::transport::{Transport, TransportKind};
use crate::wire::{self, WrenchBatch};

/// Margin kept inside the rig's stroke and deviation limits when maneuvers are scaled down
/// to fit (degrees).
pub const LIMIT_MARGIN_DEG: f64 = 0.25;

/// A sweep definition, as written in `config/sweeps/*.toml`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SweepConfig {
    /// Name of the sweep (used in the output folder).
    pub name: String,
    /// Trend tables: `"e"` (Appendix E, default) or `"d"`.
    pub model: String,
    /// `"full"`, `"stroke_only"`, `"deviation_only"` or `"rotation_only"`.
    pub variant: String,
    /// Maneuver names (`fx_forward`, …); empty: all eight.
    pub maneuvers: Vec<String>,
    /// Strengths as fractions of each maneuver's maximum F*/M* (the seed's 20 steps run from
    /// 0 to the factor 1.2).
    pub fractions: Vec<f64>,
    /// Wingbeats per condition (seed §10.1: 7).
    pub wingbeats: usize,
    /// Leading wingbeats left out of the averages (seed: 3).
    pub discard: usize,
    /// Robot wingbeat frequency (Hz); absent: the Reynolds-matched frequency (r̂₂-corrected).
    pub robot_frequency_hz: Option<f64>,
    /// Time to move from the park pose into each wingbeat's start (s of robot time).
    pub blend_s: f64,
    /// Rig configuration file, relative to the sweep file.
    pub rig: PathBuf,
    /// Servo calibration tables (left, right wing), relative to the sweep file; absent: the
    /// rig configuration's own tables.
    pub servo_calibration: Option<[PathBuf; 2]>,
    /// Seed of the simulated rig's random generator.
    pub seed: u64,
    /// Control (setpoint) rate (Hz).
    pub control_rate_hz: f64,
    /// `"ros2"` (default) or `"iceoryx2"`.
    pub transport: String,
}

impl Default for SweepConfig {
    fn default() -> Self {
        SweepConfig {
            name: "sweep".into(),
            model: "e".into(),
            variant: "full".into(),
            maneuvers: Vec::new(),
            fractions: vec![0.5, 1.0],
            wingbeats: 7,
            discard: 3,
            robot_frequency_hz: None,
            blend_s: 3.0,
            rig: PathBuf::from("../rig/robofly.toml"),
            servo_calibration: None,
            seed: 1,
            control_rate_hz: 1000.0,
            transport: "ros2".into(),
        }
    }
}

/// A condition of a sweep: one wingbeat, repeated.
#[derive(Debug, Clone)]
pub struct Condition {
    /// `global` or `<maneuver>@<fraction>`.
    pub name: String,
    /// The maneuver, None for the global wingbeat (the baseline).
    pub maneuver: Option<Maneuver>,
    /// Fraction of the maximum requested.
    pub fraction: f64,
    /// Target on the maneuver's axis after rig-limit reduction (seed units).
    pub target: f64,
    /// Applied scale of the deviation.
    pub applied_scale: f64,
    /// The wingbeat at fly frequency, periodically closed.
    pub wingbeat: Wingbeat,
    /// Provenance lines (tables used, limits).
    pub notes: Vec<String>,
}

impl SweepConfig {
    /// Read and check a sweep file.
    pub fn load(path: &Path) -> anyhow::Result<SweepConfig> {
        let text =
            std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
        let c: SweepConfig =
            toml::from_str(&text).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
        c.validate()
            .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
        Ok(c)
    }

    /// Check values; the message names the key.
    pub fn validate(&self) -> Result<(), String> {
        if !matches!(self.model.as_str(), "e" | "d") {
            return Err(format!("model = {:?}: expected \"e\" or \"d\"", self.model));
        }
        self.variant_value()?;
        self.transport_kind()?;
        for m in &self.maneuvers {
            Maneuver::from_name(m).map_err(|e| format!("maneuvers: {e}"))?;
        }
        if self.fractions.is_empty() {
            return Err("fractions: at least one strength".into());
        }
        if let Some((i, f)) = self
            .fractions
            .iter()
            .enumerate()
            .find(|(_, f)| !f.is_finite())
        {
            return Err(format!("fractions[{i}] = {f} is not finite"));
        }
        if self.discard >= self.wingbeats {
            return Err(format!(
                "discard = {} must be smaller than wingbeats = {}",
                self.discard, self.wingbeats
            ));
        }
        if let Some(f) = self.robot_frequency_hz
            && !(f.is_finite() && f > 0.0)
        {
            return Err(format!("robot_frequency_hz = {f} must be positive"));
        }
        if !(self.blend_s.is_finite() && self.blend_s >= 0.5) {
            return Err(format!("blend_s = {} must be at least 0.5 s", self.blend_s));
        }
        if !(self.control_rate_hz.is_finite() && self.control_rate_hz > 0.0) {
            return Err(format!(
                "control_rate_hz = {} must be positive",
                self.control_rate_hz
            ));
        }
        Ok(())
    }

    /// The variant.
    pub fn variant_value(&self) -> Result<Variant, String> {
        Ok(match self.variant.as_str() {
            "full" => Variant::Full,
            "stroke_only" => Variant::Only(Angle::Stroke),
            "deviation_only" => Variant::Only(Angle::Deviation),
            "rotation_only" => Variant::Only(Angle::Rotation),
            v => {
                return Err(format!(
                    "variant = {v:?}: expected full, stroke_only, deviation_only or rotation_only"
                ));
            }
        })
    }

    /// The transport.
    pub fn transport_kind(&self) -> Result<TransportKind, String> {
        match self.transport.as_str() {
            "ros2" => Ok(TransportKind::Ros2),
            "iceoryx2" => Ok(TransportKind::Iceoryx2),
            t => Err(format!(
                "transport = {t:?}: expected \"ros2\" or \"iceoryx2\""
            )),
        }
    }

    /// The maneuvers of the sweep.
    pub fn maneuver_list(&self) -> Vec<Maneuver> {
        if self.maneuvers.is_empty() {
            return Maneuver::ALL.to_vec();
        }
        self.maneuvers
            .iter()
            .filter_map(|m| Maneuver::from_name(m).ok())
            .collect()
    }

    /// Expand into conditions: the global wingbeat first, then every maneuver at every
    /// fraction, limited to the rig's stroke and deviation limits.
    pub fn conditions(&self, limits: RigLimits) -> anyhow::Result<Vec<Condition>> {
        let model = if self.model == "d" {
            ManeuverModel::seed_appendix_d()
        } else {
            ManeuverModel::seed_default()
        };
        let variant = self.variant_value().map_err(anyhow::Error::msg)?;
        let opts = GenerateOptions {
            limits: Some(limits),
            ..GenerateOptions::default()
        };
        let mut out = vec![Condition {
            name: "global".into(),
            maneuver: None,
            fraction: 0.0,
            target: 0.0,
            applied_scale: 1.0,
            wingbeat: periodic_closure(&model.global)?,
            notes: vec!["global average wingbeat (Table 6.1), periodically closed".into()],
        }];
        for m in self.maneuver_list() {
            for &fraction in &self.fractions {
                let req = ManeuverRequest::single(m, Strength::FractionOfMax(fraction))
                    .with_variant(variant);
                let g = model
                    .generate(&req, &opts)
                    .with_context(|| format!("maneuver {m} at {fraction} × max"))?;
                out.push(Condition {
                    name: format!("{}@{fraction:.2}", m.name()),
                    maneuver: Some(m),
                    fraction,
                    target: g.applied.first().map_or(0.0, |a| a.1),
                    applied_scale: g.applied_scale,
                    notes: crate::commands::describe_maneuver(&g),
                    wingbeat: g.wingbeat,
                });
            }
        }
        Ok(out)
    }
}

/// The rig's own motor map (stepper indices, servo pulses through the calibration tables) as
/// the controller's [`MotorMap`].
pub struct RigMotorMap(pub sim_rig::motor_map::MotorMap);

impl MotorMap for RigMotorMap {
    fn actuators(&self, q: &[f64; JOINTS]) -> Result<(Vec<i32>, Vec<f64>), MotorMapError> {
        let mut steppers = Vec::with_capacity(2);
        let mut servos = Vec::with_capacity(4);
        for (wi, wing) in Wing::BOTH.into_iter().enumerate() {
            let o = 3 * wi;
            let name = |a: usize| wire::JOINT_NAMES[o + a];
            let idx = self.0.stroke_index(wing, q[o]).map_err(|_| MotorMapError {
                joint: name(0),
                angle_rad: q[o],
            })?;
            steppers.push(i32::try_from(idx).map_err(|_| MotorMapError {
                joint: name(0),
                angle_rad: q[o],
            })?);
            for (k, a) in [(1, Angle::Deviation), (2, Angle::Rotation)] {
                let p = self
                    .0
                    .servo_pulse(wing, a, q[o + k])
                    .map_err(|_| MotorMapError {
                        joint: name(k),
                        angle_rad: q[o + k],
                    })?;
                servos.push(p);
            }
        }
        Ok((steppers, servos))
    }
}

/// A wingbeat entered smoothly from a pose at rest: over `blend_s` the motion is
/// `q = from + s(τ)·(w(t − blend_s) − from)` with the smoothstep `s = 10τ³ − 15τ⁴ + 6τ⁵`,
/// `τ = t/blend_s`, then the wingbeat `w` itself. It starts at rest (`s = s' = s'' = 0`), meets
/// the wingbeat with matching rate and acceleration (`s = 1`, `s' = s'' = 0`), and never leaves
/// the range between the rest pose and the wingbeat's angles (no overshoot).
pub struct BlendedTrajectory {
    from: [f64; JOINTS],
    blend_s: f64,
    wingbeat: WingbeatTrajectory,
}

impl BlendedTrajectory {
    /// Blend from `from` into `wingbeat` played at `robot_frequency_hz`.
    pub fn new(
        from: [f64; JOINTS],
        blend_s: f64,
        wingbeat: &Wingbeat,
        robot_frequency_hz: f64,
    ) -> Self {
        BlendedTrajectory {
            from,
            blend_s,
            wingbeat: WingbeatTrajectory::new(wingbeat, robot_frequency_hz),
        }
    }
}

impl JointTrajectorySource for BlendedTrajectory {
    fn sample(&self, t_s: f64) -> JointSetpoint {
        let w = self.wingbeat.sample(t_s - self.blend_s);
        if t_s >= self.blend_s {
            return w;
        }
        let tt = self.blend_s;
        let tau = (t_s / tt).max(0.0);
        let s = tau * tau * tau * (10.0 + tau * (-15.0 + 6.0 * tau));
        let ds = 30.0 * tau * tau * (1.0 - tau) * (1.0 - tau) / tt;
        let dds = 60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau) / (tt * tt);
        let mut sp = JointSetpoint::default();
        for j in 0..JOINTS {
            let d = w.position[j] - self.from[j];
            sp.position[j] = self.from[j] + s * d;
            sp.velocity[j] = ds * d + s * w.velocity[j];
            sp.acceleration[j] = dds * d + 2.0 * ds * w.velocity[j] + s * w.acceleration[j];
        }
        sp
    }
}

/// Everything a finished sweep produced.
#[derive(Debug, Clone)]
pub struct SweepOutcome {
    /// The output folder.
    pub out_dir: PathBuf,
    /// The rosbag2 folder.
    pub bag_dir: PathBuf,
    /// Per-condition results.
    pub results: Vec<ConditionResult>,
    /// Robot frequency used (Hz).
    pub robot_frequency_hz: f64,
    /// Look-ahead underruns reported by the rig.
    pub underruns: u64,
    /// Wrench samples recorded.
    pub samples: usize,
}

/// Run a sweep against the built-in simulated rig and write recording and report into `out_dir`.
pub fn run(cfg: &SweepConfig, sweep_file: &Path, out_dir: &Path) -> anyhow::Result<SweepOutcome> {
    let kind = cfg.transport_kind().map_err(anyhow::Error::msg)?;
    let base = sweep_file.parent().unwrap_or(Path::new("."));
    let rig_path = base.join(&cfg.rig);
    let rig_text = std::fs::read_to_string(&rig_path)
        .with_context(|| format!("reading {}", rig_path.display()))?;
    let rig_name = rig_path.display().to_string();
    let mut rig_cfg = sim_rig::config::RigConfig::from_toml_str(&rig_text, &rig_name)?;
    if let Some(files) = &cfg.servo_calibration {
        for (wing, file) in Wing::BOTH.into_iter().zip(files) {
            let p = base.join(file);
            let text =
                std::fs::read_to_string(&p).with_context(|| format!("reading {}", p.display()))?;
            rig_cfg.load_calibration(wing, &text, &p.display().to_string())?;
        }
    }
    // The maneuver generator checks the limits on sampled peaks; keep a margin so that the
    // 1 kHz trajectory between those samples never touches the mechanical stop.
    let margin = LIMIT_MARGIN_DEG.to_radians();
    let limits = RigLimits {
        stroke_max_rad: rig_cfg.geometry.stroke_limit - margin,
        deviation_max_rad: rig_cfg.geometry.deviation_limit - margin,
    };
    let conditions = cfg.conditions(limits)?;

    // Time base: fly → robot.
    let fly_f = conditions[0].wingbeat.frequency_hz;
    let pair = ScalingPair::new(
        Scale::SEED_FLY.with_frequency_hz(fly_f)?,
        Scale::SEED_ROBOFLY,
    )?;
    let robot_f = match cfg.robot_frequency_hz {
        Some(f) => f,
        None => pair.matched_robot_frequency_hz(Reynolds::SecondMoment)?,
    };
    let pair = pair.with_robot_frequency(robot_f)?;

    std::fs::create_dir_all(out_dir).with_context(|| format!("creating {}", out_dir.display()))?;
    let bag_dir = out_dir.join("bag");
    let mut bag = BagWriter::create(&bag_dir)?;
    let sweep_toml = toml::to_string(cfg)?;
    bag.write_run_info(&rig_cfg.to_toml_string()?, Some(&sweep_toml))?;

    // The rig node in its own thread (its own DDS participant).
    let net = NetworkConfig::from_env()?;
    // In lock-step simulated time stands still while the rig waits, so a slow controller is
    // no fault of the motion; only a controller gone for half a minute is.
    let node_cfg = RigNodeConfig {
        mode: ClockMode::LockStep,
        lockstep_stall_s: 30.0,
        ..RigNodeConfig::default()
    };
    let park = node_cfg.park_pose;
    let stop = Arc::new(AtomicBool::new(false));
    let rig_thread = {
        let (stop, node_cfg, rig_cfg) = (stop.clone(), node_cfg.clone(), rig_cfg.clone());
        let seed = cfg.seed;
        std::thread::Builder::new()
            .name("rig".into())
            .spawn(move || rig_node::run_rig_sim(kind, net, &node_cfg, rig_cfg, seed, stop))?
    };
    let map = RigMotorMap(sim_rig::motor_map::MotorMap::new(&rig_cfg));
    let dt_ns = (1e9 / cfg.control_rate_hz).round() as i64;
    let env = StreamEnv {
        cfg,
        conditions: &conditions,
        map: &map,
        park,
        robot_f,
    };
    // One controller node for the whole sweep (no re-discovery between conditions).
    let result = match kind {
        TransportKind::Ros2 => crate::transport::ros2::Ros2Transport::create("controller", net)
            .map_err(anyhow::Error::from)
            .and_then(|mut t| env.stream_all(&mut t, &mut bag)),
        TransportKind::Iceoryx2 => {
            crate::transport::iox::IoxTransport::create("robofly_controller")
                .map_err(anyhow::Error::from)
                .and_then(|mut t| env.stream_all(&mut t, &mut bag))
        }
    };
    stop.store(true, Ordering::Relaxed);
    let rig_report = rig_thread
        .join()
        .map_err(|_| anyhow::anyhow!("the rig thread panicked"))?
        .context("the simulated rig node failed")?;
    let windows = result.with_context(|| {
        format!(
            "rig: {} steps, {} chunks accepted, {} refused, {} look-ahead underrun(s)",
            rig_report.steps, rig_report.chunks, rig_report.refused_chunks, rig_report.underruns
        )
    })?;
    let summary = bag.finish()?;

    // Read the recording back: the analysis uses what was recorded, nothing else.
    let samples = read_wrench_batches(&summary.mcap_path)?;
    let qs = QsModel::new(QsConfig::fly_horizontal_stroke_plane())?;
    let n_qs = 1000;
    let mut inputs = Vec::with_capacity(conditions.len());
    for (c, (from, to)) in conditions.iter().zip(&windows) {
        let mean = analysis::window_mean(&c.name, &samples, *from, *to, dt_ns)?;
        inputs.push(ConditionInput {
            name: c.name.clone(),
            maneuver: c.maneuver,
            fraction: c.fraction,
            target: c.target,
            applied_scale: c.applied_scale,
            sensor_mean: mean,
            predicted_fly: qs
                .wingbeat_average(&c.wingbeat, n_qs, &BodyMotion::STATIONARY)
                .total(),
        });
    }
    let frame = SensorToStroke::from_geometry(&sim_rig::loads::RigGeometry::new(&rig_cfg));
    let results = analysis::analyse(
        &inputs,
        &frame,
        pair.force_ratio(),
        pair.moment_ratio(),
        &NondimScales::fly(fly_f),
    )?;

    let header = vec![
        format!("sweep `{}` from {}", cfg.name, sweep_file.display()),
        format!(
            "rig: built-in simulated rig ({rig_name}), seed {}, transport {}",
            cfg.seed, cfg.transport
        ),
        format!(
            "robot frequency {robot_f:.4} Hz; force ratio {:.4e}, moment ratio {:.4e} (quasi-steady, at that frequency)",
            pair.force_ratio(),
            pair.moment_ratio()
        ),
        format!(
            "{} wingbeats per condition, the first {} discarded; recording: {}",
            cfg.wingbeats,
            cfg.discard,
            bag_dir.display()
        ),
        format!(
            "look-ahead underruns: {}; wrench samples recorded: {}",
            rig_report.underruns,
            samples.len()
        ),
    ];
    std::fs::write(
        out_dir.join("report.md"),
        analysis::render_markdown(&results, &header),
    )?;
    std::fs::write(out_dir.join("results.csv"), analysis::render_csv(&results))?;
    std::fs::write(
        out_dir.join("results.json"),
        serde_json::to_string_pretty(&results)?,
    )?;
    for m in cfg.maneuver_list() {
        std::fs::write(
            out_dir.join(format!("{}.svg", m.name())),
            analysis::render_svg(m.name(), &results),
        )?;
    }
    Ok(SweepOutcome {
        out_dir: out_dir.to_path_buf(),
        bag_dir,
        results,
        robot_frequency_hz: robot_f,
        underruns: rig_report.underruns,
        samples: samples.len(),
    })
}

/// What streaming the conditions of a sweep needs.
struct StreamEnv<'a> {
    cfg: &'a SweepConfig,
    conditions: &'a [Condition],
    map: &'a RigMotorMap,
    park: [f64; JOINTS],
    robot_f: f64,
}

impl StreamEnv<'_> {
    /// Stream every condition in turn over `t`, recording into `bag`; returns each
    /// condition's averaging window (rig time, ns).
    fn stream_all<T: Transport>(
        &self,
        t: &mut T,
        bag: &mut BagWriter,
    ) -> anyhow::Result<Vec<(i64, i64)>> {
        let (cfg, period_s) = (self.cfg, 1.0 / self.robot_f);
        let mut windows = Vec::with_capacity(self.conditions.len());
        for (i, c) in self.conditions.iter().enumerate() {
            let src = BlendedTrajectory::new(self.park, cfg.blend_s, &c.wingbeat, self.robot_f);
            let scfg = StreamConfig {
                control_rate_hz: cfg.control_rate_hz,
                duration_s: cfg.blend_s + cfg.wingbeats as f64 * period_s,
                ..StreamConfig::default()
            };
            let plan = controller::plan(&src, SafetyLimits::default(), self.map, &scfg)
                .with_context(|| format!("condition `{}`", c.name))?;
            let report = controller::stream(t, &plan, self.map, &scfg, bag)
                .with_context(|| format!("streaming condition `{}`", c.name))?;
            let from = report.start_ns
                + ((cfg.blend_s + cfg.discard as f64 * period_s) * 1e9).round() as i64;
            let to = report.start_ns
                + ((cfg.blend_s + cfg.wingbeats as f64 * period_s) * 1e9).round() as i64;
            let mut meta = std::collections::BTreeMap::new();
            meta.insert("name".to_string(), c.name.clone());
            meta.insert("start_ns".to_string(), report.start_ns.to_string());
            meta.insert("average_from_ns".to_string(), from.to_string());
            meta.insert("average_to_ns".to_string(), to.to_string());
            meta.insert("robot_frequency_hz".to_string(), self.robot_f.to_string());
            meta.insert("notes".to_string(), c.notes.join("; "));
            bag.write_metadata(&format!("condition/{i:03}"), meta)?;
            tracing::info!(condition = %c.name, setpoints = report.setpoints, "condition done");
            eprintln!(
                "[{}/{}] {} — {} setpoints streamed",
                i + 1,
                self.conditions.len(),
                c.name,
                report.setpoints
            );
            windows.push((from, to));
        }
        Ok(windows)
    }
}

/// All wrench samples of the batched topic of a recording: (rig time ns, sensor wrench).
pub fn read_wrench_batches(mcap_path: &Path) -> anyhow::Result<Vec<(i64, [f64; 6])>> {
    let bytes =
        std::fs::read(mcap_path).with_context(|| format!("reading {}", mcap_path.display()))?;
    let mut out = Vec::new();
    for m in mcap::MessageStream::new(&bytes).with_context(|| format!("{}", mcap_path.display()))? {
        let m = m.with_context(|| format!("{}", mcap_path.display()))?;
        if m.channel.topic != crate::topics::WRENCH_BATCH {
            continue;
        }
        let b: WrenchBatch = wire::decode(&m.data)?;
        let t0 = b.header.stamp.as_nanos();
        for (k, (f, q)) in b.force.iter().zip(&b.torque).enumerate() {
            out.push((
                t0 + k as i64 * i64::from(b.sample_period_ns),
                [f.x, f.y, f.z, q.x, q.y, q.z],
            ));
        }
    }
    out.sort_by_key(|s| s.0);
    out.dedup_by_key(|s| s.0);
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_sweep_expands_and_validates() {
        let c = SweepConfig {
            maneuvers: vec!["fz_up".into(), "mx".into()],
            ..SweepConfig::default()
        };
        c.validate().expect("valid");
        let conds = c.conditions(RigLimits::default()).expect("conditions");
        assert_eq!(conds.len(), 1 + 2 * 2);
        assert!(conds[0].maneuver.is_none());
        assert!(conds[1].target < 0.0, "F_z up has F* < 0");
        let bad = SweepConfig {
            discard: 7,
            ..SweepConfig::default()
        };
        assert!(bad.validate().expect_err("discard").contains("discard"));
        let bad = SweepConfig {
            maneuvers: vec!["warp".into()],
            ..SweepConfig::default()
        };
        assert!(bad.validate().expect_err("name").contains("warp"));
        let e = toml::from_str::<SweepConfig>("wingbeat = 3\n").expect_err("unknown key");
        assert!(e.to_string().contains("wingbeat"));
    }

    #[test]
    fn blend_starts_at_rest_and_meets_the_wingbeat() {
        let wb = kinematics::seed::global_wingbeat();
        let wb = periodic_closure(&wb).expect("closure");
        let park = [0.0, 0.0, 1.5, 0.0, 0.0, 1.5];
        let b = BlendedTrajectory::new(park, 3.0, &wb, 0.27);
        let s0 = b.sample(0.0);
        assert_eq!(s0.position, park);
        assert!(s0.velocity.iter().all(|v| v.abs() < 1e-12));
        let w = WingbeatTrajectory::new(&wb, 0.27).sample(0.0);
        let e = b.sample(3.0 - 1e-9);
        for j in 0..JOINTS {
            assert!((e.position[j] - w.position[j]).abs() < 1e-6);
            assert!((e.velocity[j] - w.velocity[j]).abs() < 1e-5);
            assert!((e.acceleration[j] - w.acceleration[j]).abs() < 1e-3);
        }
    }
}
