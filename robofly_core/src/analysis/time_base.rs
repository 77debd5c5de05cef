//! The time base of a sweep and the fly ↔ robot scaling it implies, built from the rig's own
//! configuration: the robot side of the [`ScalingPair`] is the rig's wing planform and tank
//! fluid (`[wing]`, `[fluid]` of the rig file), the fly side the planform of the quasi-steady
//! prediction in air.
//!
//! The robot runs at the seed's published 0.26 Hz unless the sweep says otherwise
//! (`robot_frequency_hz`, or `robot_frequency = "matched"` for the r̂₂-corrected Reynolds
//! match). Running off the match is reported, not hidden ([`TimeBase`]): the Reynolds numbers
//! of both sides, their ratio and the matched frequency. Measured loads convert to the fly with
//! the quasi-steady ratios at the frequency actually run.
//!
//! The fly of the prediction has its wing joints as far apart, relative to the wing length, as
//! the rig's ([`fly_prediction_config`]), so that measured and predicted moments about the
//! joint midpoint (M_x, M_z) are comparable under the moment ratio.

use kinematics::quasi_steady::QsConfig;
use nalgebra::Vector3;
use rig_model::{RigGeometry, RigHardware};

use super::reference::MomentReference;
use scaling::{Fluid, Reynolds, Scale, ScalingError, ScalingPair};
use serde::Serialize;

/// The robot's default wingbeat frequency (Hz): the seed's published operating point (§3.2).
/// The r̂₂-corrected Reynolds match of the seed's numbers is 0.269 Hz, 3.5 % higher.
pub const DEFAULT_ROBOT_FREQUENCY_HZ: f64 = 0.26;

/// The Reynolds number used for matching and for the mismatch report: `n r̂₂² R² / ν`.
pub const REYNOLDS: Reynolds = Reynolds::SecondMoment;

/// Where a sweep's robot frequency came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FrequencySource {
    /// Neither key given: [`DEFAULT_ROBOT_FREQUENCY_HZ`].
    Default,
    /// `robot_frequency_hz` of the sweep.
    RobotFrequencyHz,
    /// `robot_frequency = "matched"`: the r̂₂-corrected Reynolds match of the rig and the fly.
    Matched,
}

impl FrequencySource {
    /// How the report names it.
    pub fn describe(self) -> &'static str {
        match self {
            FrequencySource::Default => "default: the seed's published operating frequency",
            FrequencySource::RobotFrequencyHz => "robot_frequency_hz of the sweep",
            FrequencySource::Matched => "robot_frequency = \"matched\": the Reynolds match",
        }
    }
}

/// The fly side of a sweep's scaling pair: the planform of the quasi-steady prediction
/// ([`QsConfig::fly_horizontal_stroke_plane`]) in air ([`Fluid::AIR_25C`]) at `frequency_hz`.
pub fn fly_scale(frequency_hz: f64) -> Result<Scale, ScalingError> {
    let qs = QsConfig::fly_horizontal_stroke_plane();
    let air = Fluid::new(
        Fluid::AIR_25C.kinematic_viscosity_m2_s,
        qs.fluid_density_kg_m3,
    )?;
    Scale::from_planform(&qs.planform, frequency_hz, air).map_err(|e| e.prefixed("fly"))
}

/// The robot side: the rig's wing planform (`[wing]`) in the rig's fluid (`[fluid]`) at
/// `frequency_hz` ([`Scale::from_planform`]). Errors name the side and the field.
pub fn robot_scale(rig: &impl RigHardware, frequency_hz: f64) -> Result<Scale, ScalingError> {
    let f = rig.fluid();
    let fluid =
        Fluid::new(f.kinematic_viscosity_m2_s, f.density_kg_m3).map_err(|e| e.prefixed("robot"))?;
    Scale::from_planform(&rig.wing().planform, frequency_hz, fluid).map_err(|e| e.prefixed("robot"))
}

/// The fly at `fly_frequency_hz` and the rig at `robot_frequency_hz`.
pub fn rig_pair(
    rig: &impl RigHardware,
    fly_frequency_hz: f64,
    robot_frequency_hz: f64,
) -> Result<ScalingPair, ScalingError> {
    ScalingPair::new(
        fly_scale(fly_frequency_hz)?,
        robot_scale(rig, robot_frequency_hz)?,
    )
}

/// The quasi-steady model of the prediction at fly scale: the seed's fly in air, stroke plane
/// horizontal, body stationary, moments about the midpoint of the joints — with the joints as
/// far apart as the rig's scaled by the length ratio (0.11 m / 76.7 = 1.43 mm for the seed's
/// rig, where the fly default has 1.0 mm). The measured moments are referred to the rig's
/// joint midpoint in its stroke-plane frame; with geometrically similar joint spacing both sides
/// carry the same moment arm per unit wing length, and M_x, M_z compare under the moment ratio.
pub fn fly_prediction_config(rig: &impl RigHardware, pair: &ScalingPair) -> QsConfig {
    let mut c = QsConfig::fly_horizontal_stroke_plane();
    let joint = RigGeometry::new(rig).body.right_joint_body_m;
    c.geometry.right_joint_body_m = joint / pair.length_ratio();
    c.reference_point_body_m = None;
    c
}

/// [`fly_prediction_config`] with its moments about `reference`: the fly's joint midpoint plus
/// the point's offset in the fly's wing lengths — the same point of the fly as
/// [`rig_reference_m`] is of the rig.
pub fn fly_prediction_config_about(
    rig: &impl RigHardware,
    pair: &ScalingPair,
    reference: &MomentReference,
) -> QsConfig {
    let mut c = fly_prediction_config(rig, pair);
    if !reference.is_joint_midpoint() {
        c.reference_point_body_m = Some(
            c.geometry.joint_midpoint_body_m()
                + Vector3::from(reference.from_joints_r) * c.planform.length_m,
        );
    }
    c
}

/// The moment reference point of `reference` on the rig: the rig's joint midpoint plus the
/// offset in the rig's wing lengths, rig coordinates (m).
pub fn rig_reference_m(rig: &impl RigHardware, reference: &MomentReference) -> Vector3<f64> {
    RigGeometry::new(rig).body.joint_midpoint_body_m()
        + Vector3::from(reference.from_joints_r) * rig.wing().planform.length_m
}

/// The time base of a sweep as reported in `report.md`, `results.json` and `results.csv`: the
/// frequency run, where it came from, the Reynolds mismatch against the fly and the ratios the
/// measured loads were converted with.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TimeBase {
    /// Robot wingbeat frequency run (Hz).
    pub robot_frequency_hz: f64,
    /// Where it came from.
    pub frequency_source: FrequencySource,
    /// The r̂₂-corrected Reynolds-matched robot frequency of this rig and fly (Hz).
    pub matched_frequency_hz: f64,
    /// Fly wingbeat frequency (Hz).
    pub fly_frequency_hz: f64,
    /// The fly's Reynolds number `n r̂₂² R² / ν` (–).
    pub reynolds_fly: f64,
    /// The robot's Reynolds number at the frequency run (–).
    pub reynolds_robot: f64,
    /// `reynolds_robot / reynolds_fly` (–; 1 when matched).
    pub reynolds_ratio: f64,
    /// Quasi-steady force ratio robot/fly at the frequency run (–).
    pub force_ratio: f64,
    /// Moment ratio robot/fly at the frequency run (–).
    pub moment_ratio: f64,
    /// Length ratio robot/fly (–).
    pub length_ratio: f64,
}

impl TimeBase {
    /// The time base of `pair` (robot at the frequency run) from `source`.
    pub fn new(pair: &ScalingPair, source: FrequencySource) -> Result<Self, ScalingError> {
        let m = pair.reynolds_mismatch(REYNOLDS)?;
        Ok(TimeBase {
            robot_frequency_hz: pair.robot.frequency_hz,
            frequency_source: source,
            matched_frequency_hz: pair.matched_robot_frequency_hz(REYNOLDS)?,
            fly_frequency_hz: pair.fly.frequency_hz,
            reynolds_fly: m.fly,
            reynolds_robot: m.robot,
            reynolds_ratio: m.ratio,
            force_ratio: pair.force_ratio(),
            moment_ratio: pair.moment_ratio(),
            length_ratio: pair.length_ratio(),
        })
    }

    /// `robot / fly − 1` of the Reynolds numbers (–).
    pub fn reynolds_mismatch(&self) -> f64 {
        self.reynolds_ratio - 1.0
    }

    /// One line for the report and the sweep's closing line, e.g. "robot 0.2600 Hz (default:
    /// …); Reynolds number n r̂₂² R²/ν robot 41.86, fly 43.34: ratio 0.966 (−3.4 %); matched
    /// frequency 0.2692 Hz".
    pub fn summary(&self) -> String {
        format!(
            "robot {:.4} Hz ({}); Reynolds number n r̂₂² R²/ν robot {:.2}, fly {:.2}: ratio {:.3} \
             ({:+.1} %); Reynolds-matched frequency {:.4} Hz (robot_frequency = \"matched\")",
            self.robot_frequency_hz,
            self.frequency_source.describe(),
            self.reynolds_robot,
            self.reynolds_fly,
            self.reynolds_ratio,
            100.0 * self.reynolds_mismatch(),
            self.matched_frequency_hz
        )
    }

    /// CSV column names of [`TimeBase::csv_values`].
    pub const CSV_COLUMNS: [&'static str; 8] = [
        "robot_frequency_hz",
        "frequency_source",
        "matched_frequency_hz",
        "reynolds_robot",
        "reynolds_fly",
        "reynolds_ratio",
        "force_ratio",
        "moment_ratio",
    ];

    /// The CSV fields (same order as [`TimeBase::CSV_COLUMNS`]).
    pub fn csv_values(&self) -> Vec<String> {
        let source = match self.frequency_source {
            FrequencySource::Default => "default",
            FrequencySource::RobotFrequencyHz => "robot_frequency_hz",
            FrequencySource::Matched => "matched",
        };
        vec![
            self.robot_frequency_hz.to_string(),
            source.to_string(),
            self.matched_frequency_hz.to_string(),
            format!("{:e}", self.reynolds_robot),
            format!("{:e}", self.reynolds_fly),
            self.reynolds_ratio.to_string(),
            format!("{:e}", self.force_ratio),
            format!("{:e}", self.moment_ratio),
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use kinematics::planform::Planform;
    use sim_rig::config::RigConfig;

    fn rel(a: f64, b: f64) -> f64 {
        (a / b - 1.0).abs()
    }

    /// The default rig is the seed's RoboFly: the pair equals the seed's constants.
    #[test]
    fn default_rig_reproduces_the_seed_robot() {
        let rig = RigConfig::default();
        let r = robot_scale(&rig, 0.26).unwrap();
        let s = Scale::SEED_ROBOFLY;
        assert_eq!(r.wing_length_m, s.wing_length_m);
        assert!((r.r2_sq - s.r2_sq).abs() < 1e-9, "{}", r.r2_sq);
        assert_eq!(r.fluid, s.fluid);
        assert_eq!(r.frequency_hz, s.frequency_hz);
        let pair = rig_pair(&rig, 189.0, 0.26).unwrap();
        let seed = ScalingPair::seed();
        for (a, b) in [
            (pair.force_ratio(), seed.force_ratio()),
            (pair.moment_ratio(), seed.moment_ratio()),
            (pair.length_ratio(), seed.length_ratio()),
            (
                pair.matched_robot_frequency_hz(REYNOLDS).unwrap(),
                seed.matched_robot_frequency_hz(REYNOLDS).unwrap(),
            ),
        ] {
            assert!(rel(a, b) < 1e-9, "{a} vs {b}");
        }
        let tb = TimeBase::new(&pair, FrequencySource::Default).unwrap();
        assert!((tb.matched_frequency_hz - 0.2692).abs() < 5e-4);
        assert!((tb.reynolds_mismatch() + 0.034).abs() < 1e-3);
        assert!(
            (tb.force_ratio - 42_664.0).abs() < 5.0,
            "{}",
            tb.force_ratio
        );
        let line = tb.summary();
        assert!(
            line.contains("robot 0.2600 Hz")
                && line.contains("ratio 0.966 (-3.4 %)")
                && line.contains("0.2692 Hz"),
            "{line}"
        );
    }

    /// Changing the rig's wing length or fluid changes the pair as the scaling laws say.
    #[test]
    fn rig_wing_and_fluid_drive_the_pair() {
        let base = RigConfig::default();
        let p0 = rig_pair(&base, 189.0, 0.26).unwrap();
        let f0 = p0.matched_robot_frequency_hz(REYNOLDS).unwrap();
        let re0 = p0.reynolds_mismatch(REYNOLDS).unwrap().robot;

        // A wing k times longer (same shape): Re ∝ R², F ∝ R⁴ at a fixed frequency; the
        // matched frequency ∝ 1/R², where the force ratio ∝ n² R⁴ is unchanged.
        let k = 1.2;
        let mut rig = base.clone();
        rig.wing.planform = Planform::robot().scaled_to_length(0.230 * k);
        let p = rig_pair(&rig, 189.0, 0.26).unwrap();
        assert!(rel(p.length_ratio(), k * p0.length_ratio()) < 1e-12);
        assert!(rel(p.force_ratio(), k.powi(4) * p0.force_ratio()) < 1e-9);
        assert!(rel(p.moment_ratio(), k.powi(5) * p0.moment_ratio()) < 1e-9);
        let re = p.reynolds_mismatch(REYNOLDS).unwrap().robot;
        assert!(rel(re, k * k * re0) < 1e-9);
        let f = p.matched_robot_frequency_hz(REYNOLDS).unwrap();
        assert!(rel(f, f0 / (k * k)) < 1e-9);
        let m = p.with_robot_frequency(f).unwrap();
        let m0 = p0.with_robot_frequency(f0).unwrap();
        assert!(rel(m.force_ratio(), m0.force_ratio()) < 1e-9);

        // A fluid twice as viscous: Re halves, the matched frequency doubles; the force ratio at
        // a fixed frequency does not change, at the matched frequency it grows 4×.
        let mut rig = base.clone();
        rig.fluid.kinematic_viscosity_m2_s *= 2.0;
        let p = rig_pair(&rig, 189.0, 0.26).unwrap();
        assert!(rel(p.reynolds_mismatch(REYNOLDS).unwrap().robot, 0.5 * re0) < 1e-12);
        let f = p.matched_robot_frequency_hz(REYNOLDS).unwrap();
        assert!(rel(f, 2.0 * f0) < 1e-12);
        assert!(rel(p.force_ratio(), p0.force_ratio()) < 1e-12);
        assert!(rel(p.force_ratio_at(f).unwrap(), 4.0 * m0.force_ratio()) < 1e-9);

        // A denser fluid: force ratio ∝ ρ, Reynolds number unchanged.
        let mut rig = base.clone();
        rig.fluid.density_kg_m3 = 960.0;
        let p = rig_pair(&rig, 189.0, 0.26).unwrap();
        assert!(rel(p.force_ratio(), 960.0 / 880.0 * p0.force_ratio()) < 1e-12);
        assert_eq!(p.reynolds_mismatch(REYNOLDS).unwrap().robot, re0);

        // A planform with its area further out (r̂₂² 0.40 instead of 0.35): the matched
        // frequency falls by 0.35/0.40, the force ratio at a fixed frequency grows by 0.40/0.35.
        let mut rig = base.clone();
        let pf = Planform::robot();
        rig.wing.planform = Planform::beta_matched(pf.length_m, pf.area_m2, 0.40).unwrap();
        let p = rig_pair(&rig, 189.0, 0.26).unwrap();
        let f = p.matched_robot_frequency_hz(REYNOLDS).unwrap();
        assert!(rel(f, f0 * 0.35 / 0.40) < 1e-8);
        assert!(rel(p.force_ratio(), p0.force_ratio() * 0.40 / 0.35) < 1e-8);

        // A fluid the rig file would accept but scaling cannot (density 0) names the side.
        let mut rig = base;
        rig.fluid.density_kg_m3 = 0.0;
        let e = rig_pair(&rig, 189.0, 0.26).unwrap_err();
        assert_eq!(e.parameter(), "robot.fluid.density_kg_m3");
    }

    /// Like with like: the prediction's fly given the rig's own planform (scaled down) is the
    /// rig's quasi-steady model scaled by the pair, all six components of a roll and a yaw
    /// maneuver to 1e-9 — moments included, because its joints are the rig's scaled by the length
    /// ratio. With the fly's default joints (1.0 mm apart) M_x and M_z differ.
    #[test]
    fn prediction_is_the_rig_scaled_down() {
        use kinematics::fit::periodic_closure;
        use kinematics::maneuver::{
            GenerateOptions, Maneuver, ManeuverModel, ManeuverRequest, Strength,
        };
        use kinematics::quasi_steady::{BodyMotion, QsModel};
        use kinematics::wrench::Wrench;
        let rig = RigConfig::ideal_quasi_steady();
        let pair = rig_pair(&rig, 189.0, 0.26).unwrap();
        let model = ManeuverModel::seed_default();
        let global = periodic_closure(&model.global).unwrap();
        let robot = QsModel::new(sim_rig::loads::LoadModel::qs_config(&rig)).unwrap();
        let mut fly_cfg = fly_prediction_config(&rig, &pair);
        fly_cfg.planform = rig
            .wing
            .planform
            .clone()
            .scaled_to_length(rig.wing.planform.length_m / pair.length_ratio());
        let default_joints = QsConfig {
            planform: fly_cfg.planform.clone(),
            ..QsConfig::fly_horizontal_stroke_plane()
        };
        let fly = QsModel::new(fly_cfg).unwrap();
        let fly_default_joints = QsModel::new(default_joints).unwrap();
        let mean = |m: &QsModel, wb: &kinematics::wingbeat::Wingbeat, f: f64| {
            let mut wb = wb.clone();
            wb.frequency_hz = f;
            m.wingbeat_average(&wb, 500, &BodyMotion::STATIONARY)
                .total()
        };
        let increment = |m: &QsModel, wb: &kinematics::wingbeat::Wingbeat, f: f64| {
            mean(m, wb, f) - mean(m, &global, f)
        };
        for maneuver in [Maneuver::Mx, Maneuver::Mz] {
            let req = ManeuverRequest::single(maneuver, Strength::FractionOfMax(0.5));
            let wb = model
                .generate(&req, &GenerateOptions::default())
                .unwrap()
                .wingbeat;
            let r = increment(&robot, &wb, 0.26);
            let scaled = Wrench {
                force_n: r.force_n / pair.force_ratio(),
                moment_nm: r.moment_nm / pair.moment_ratio(),
            };
            // The pair's force ratio carries r̂₂²_robot/r̂₂²_fly; this fly has the robot's.
            let k = pair.robot.r2_sq / pair.fly.r2_sq;
            let f = increment(&fly, &wb, 189.0) * (1.0 / k);
            let (a, b) = (scaled.to_array(), f.to_array());
            let big = a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let moment = b[3..].iter().fold(0.0f64, |m, v| m.max(v.abs()));
            for i in 0..6 {
                let tol = 1e-9 * if i < 3 { big } else { moment };
                assert!(
                    (a[i] - b[i]).abs() < tol,
                    "{maneuver} {i}: {} vs {}",
                    a[i],
                    b[i]
                );
            }
            let d = increment(&fly_default_joints, &wb, 189.0) * (1.0 / k);
            let axis = if maneuver == Maneuver::Mx { 3 } else { 5 };
            let off = (d.to_array()[axis] / a[axis] - 1.0).abs();
            assert!(off > 0.05, "{maneuver}: default joints off by only {off}");
        }
    }

    /// A moment reference off the joints is the same point of the fly and of the rig: the
    /// rig's quasi-steady ΔM about [`rig_reference_m`] scaled by the pair is the prediction's
    /// about [`fly_prediction_config_about`]'s point (1e-9), and differs from the one about
    /// the joints by `−p × ΔF`.
    #[test]
    fn reference_point_is_the_same_point_of_fly_and_rig() {
        use kinematics::fit::periodic_closure;
        use kinematics::maneuver::{
            GenerateOptions, Maneuver, ManeuverModel, ManeuverRequest, Strength,
        };
        use kinematics::quasi_steady::{BodyMotion, QsModel};
        let rig = RigConfig::ideal_quasi_steady();
        let pair = rig_pair(&rig, 189.0, 0.26).unwrap();
        let reference = MomentReference {
            name: "c.g. (test)".into(),
            from_joints_r: [-0.05, 0.0, 0.3],
        };
        let model = ManeuverModel::seed_default();
        let global = periodic_closure(&model.global).unwrap();
        let mut robot_cfg = sim_rig::loads::LoadModel::qs_config(&rig);
        robot_cfg.reference_point_body_m = Some(rig_reference_m(&rig, &reference));
        let robot = QsModel::new(robot_cfg).unwrap();
        let mut fly_cfg = fly_prediction_config_about(&rig, &pair, &reference);
        fly_cfg.planform = rig
            .wing
            .planform
            .clone()
            .scaled_to_length(rig.wing.planform.length_m / pair.length_ratio());
        let fly = QsModel::new(fly_cfg.clone()).unwrap();
        fly_cfg.reference_point_body_m = None;
        let fly_joints = QsModel::new(fly_cfg).unwrap();
        let increment = |m: &QsModel, wb: &kinematics::wingbeat::Wingbeat, f: f64| {
            let mean = |wb: &kinematics::wingbeat::Wingbeat| {
                let mut wb = wb.clone();
                wb.frequency_hz = f;
                m.wingbeat_average(&wb, 500, &BodyMotion::STATIONARY)
                    .total()
            };
            mean(wb) - mean(&global)
        };
        let req = ManeuverRequest::single(Maneuver::FxForward, Strength::FractionOfMax(1.0));
        let wb = model
            .generate(&req, &GenerateOptions::default())
            .unwrap()
            .wingbeat;
        let k = pair.robot.r2_sq / pair.fly.r2_sq;
        let r = increment(&robot, &wb, 0.26);
        let f = increment(&fly, &wb, 189.0) * (1.0 / k);
        let my_robot = r.moment_nm.y / pair.moment_ratio();
        assert!(
            (my_robot - f.moment_nm.y).abs() < 1e-9 * f.moment_nm.y.abs(),
            "{my_robot} vs {}",
            f.moment_nm.y
        );
        // About the joints the same wingbeat's ΔM_y differs by (p × ΔF)_y, p in metres.
        let j = increment(&fly_joints, &wb, 189.0) * (1.0 / k);
        let p = Vector3::from(reference.from_joints_r)
            * (rig.wing.planform.length_m / pair.length_ratio());
        let shifted = super::super::reference::about(&j, &p);
        assert!((shifted.moment_nm.y - f.moment_nm.y).abs() < 1e-9 * f.moment_nm.y.abs());
        let change = (j.moment_nm.y / f.moment_nm.y - 1.0).abs();
        assert!(change > 0.05, "the point moves ΔM_y by only {change}");
    }

    /// The prediction's joints sit at the rig's spacing scaled by the length ratio.
    #[test]
    fn prediction_joints_are_the_rigs_scaled() {
        let rig = RigConfig::default();
        let pair = rig_pair(&rig, 189.0, 0.26).unwrap();
        let c = fly_prediction_config(&rig, &pair);
        let y = c.geometry.right_joint_body_m;
        assert!((y.y - 0.055 * 3.0 / 230.0).abs() < 1e-15, "{y:?}");
        assert_eq!((y.x, y.z), (0.0, 0.0));
        assert_eq!(c.geometry.stroke_plane.angle_rad, 0.0);
        // Relative to the wing length, as on the rig: 0.11 m / 0.23 m.
        let spacing = 2.0 * y.y / c.planform.length_m;
        assert!((spacing - 0.11 / 0.23).abs() < 1e-12);
    }
}
