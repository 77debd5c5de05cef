//! Analysis of a maneuver sweep: measured loads, scaled back to the fly, against the
//! quasi-steady prediction and the maneuver's target, per maneuver and step.
//!
//! For each condition the sensor samples of whole wingbeats `discard..wingbeats` (the seed
//! §10.1 runs 7 wingbeats and drops the first 3) are averaged, transformed from the sensor
//! frame to the stroke-plane frame about the midpoint of the wing joints, and the average of
//! the global (unmodified) wingbeat is subtracted. Wing inertia averages out over whole
//! periodic wingbeats; gravity and buoyancy of the wings largely cancel in the difference
//! (what is left of them is part of the measurement, as on the real rig). The difference is
//! converted to the fly with the quasi-steady force and moment ratios at the run's *actual*
//! robot frequency ([`scaling::ScalingPair::force_ratio_at`]) and made non-dimensional as the
//! seed's §9.1 does ([`kinematics::nondim`]).
//!
//! Before that, the sweep takes out what is not aerodynamics and does not cancel in the
//! difference: the pose-dependent static load of the wings ([`static_load`]) and the sensor's
//! drift between repeats of the baseline ([`drift`]); [`corrections`] records both per
//! condition. The pair comes from the rig's own wing and fluid ([`time_base`]); [`tracking`]
//! reports how well the executed motion followed the commanded one and how periodic it was.

/// One condition's averaging window in a recording — from its `condition/NNN` record, or
/// where a plan's timeline puts it: the one window type of the analysis (the streaming pass,
/// the tracking pass, the statistics and the report read it).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct WindowSpan {
    /// The file of the bag holding the condition's record and samples.
    pub file_index: usize,
    /// The averaging window `[from, to)` (rig time, ns).
    pub window_ns: (i64, i64),
    /// The segment: its first and last setpoint (rig time, ns).
    pub segment_ns: (i64, i64),
    /// The sensor's zero taken in the segment `[from, to)` (rig time, ns; at rest in the park
    /// pose before the wingbeats, [`zero`]); `None` without one.
    #[serde(default)]
    pub zero_ns: Option<(i64, i64)>,
}

pub mod corrections;
pub mod decomposition;
pub mod drift;
pub mod reference;
pub mod static_load;
pub mod stream;
pub mod time_base;
pub mod tracking;
pub mod trend;
pub mod zero;

use kinematics::maneuver::{Axis, Maneuver};
use kinematics::nondim::NondimScales;
use kinematics::wrench::Wrench;
use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Index of an axis in `[Fx, Fy, Fz, Mx, My, Mz]`.
pub fn axis_index(a: Axis) -> usize {
    match a {
        Axis::ForceX => 0,
        Axis::ForceY => 1,
        Axis::ForceZ => 2,
        Axis::MomentX => 3,
        Axis::MomentY => 4,
        Axis::MomentZ => 5,
    }
}

/// Labels of the six components.
pub const AXES: [&str; 6] = ["Fx", "Fy", "Fz", "Mx", "My", "Mz"];

/// Errors of the analysis.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum AnalysisError {
    /// Sensor samples are missing inside an averaging window.
    #[error(
        "condition `{condition}`: {missing} of {expected} sensor samples missing in the averaging window {from_s:.3}–{to_s:.3} s (rig time)"
    )]
    Gap {
        /// Condition name.
        condition: String,
        /// Samples expected at the sensor rate.
        expected: usize,
        /// Samples not found.
        missing: usize,
        /// Window start (s).
        from_s: f64,
        /// Window end (s).
        to_s: f64,
    },
    /// The sweep has no baseline (global wingbeat) condition.
    #[error("the sweep has no baseline condition (the global wingbeat), needed for ΔF*, ΔM*")]
    NoBaseline,
}

/// Sensor-frame → stroke-plane-frame transformation of a wrench, moments about a reference
/// point: the midpoint of the wing joints (the rig origin) unless [`SensorToStroke::about`]
/// moves it ([`mod@reference`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorToStroke {
    /// Sensor axes in rig coordinates (columns).
    pub sensor_axes: Matrix3<f64>,
    /// Sensor origin in rig coordinates (m).
    pub sensor_origin_m: Vector3<f64>,
    /// Rig → stroke-plane rotation.
    pub rig_to_stroke: Matrix3<f64>,
    /// The moment reference point in rig coordinates (m); zero: the rig origin.
    pub reference_rig_m: Vector3<f64>,
}

impl SensorToStroke {
    /// From the simulated rig's geometry (the real rig's is configured the same way); moments
    /// about the rig origin.
    pub fn from_geometry(g: &rig_model::RigGeometry) -> Self {
        SensorToStroke {
            sensor_axes: g.sensor_axes,
            sensor_origin_m: g.sensor_origin,
            rig_to_stroke: g.stroke_to_rig.transpose(),
            reference_rig_m: Vector3::zeros(),
        }
    }

    /// The same transformation with moments about `point_rig_m` (rig coordinates, m).
    pub fn about(self, point_rig_m: Vector3<f64>) -> Self {
        SensorToStroke {
            reference_rig_m: point_rig_m,
            ..self
        }
    }

    /// `[Fx, Fy, Fz, Mx, My, Mz]` measured by the sensor (its axes, about its origin) → the
    /// load the wings exert, stroke-plane axes, about the reference point.
    pub fn apply(&self, w: &[f64; 6]) -> Wrench {
        let f_rig = self.sensor_axes * Vector3::new(w[0], w[1], w[2]);
        let arm = self.sensor_origin_m - self.reference_rig_m;
        let m_rig = self.sensor_axes * Vector3::new(w[3], w[4], w[5]) + arm.cross(&f_rig);
        Wrench {
            force_n: self.rig_to_stroke * f_rig,
            moment_nm: self.rig_to_stroke * m_rig,
        }
    }
}

/// One recorded F/T sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Rig time (ns).
    pub t_ns: i64,
    /// Sensor-frame wrench `[Fx, Fy, Fz, Mx, My, Mz]` (N, N·m).
    pub wrench: [f64; 6],
    /// [`robofly_io::wire::sample_flags`] bits.
    pub flags: u8,
}

/// Every F/T sample of the batch topic `topic` (e.g. `/robofly/wrench_batch`) of a bag folder,
/// one vector per file, each in time order (a sample recorded twice — a condition cut off by a
/// kill and rerun into the next file — stays in its own file).
pub fn read_samples_by_file(
    bag_dir: &std::path::Path,
    topic: &str,
) -> Result<Vec<Vec<Sample>>, robofly_io::record::RecordError> {
    let reader = robofly_io::record::BagReader::open(bag_dir)?;
    let mut out: Vec<Vec<Sample>> = vec![Vec::new(); reader.files().len()];
    for m in reader.messages() {
        let m = m?;
        if m.topic() != topic {
            continue;
        }
        let b = m.wrench_batch()?;
        let file = &mut out[m.file_index];
        file.extend(b.samples().map(|(t_ns, wrench, flags)| Sample {
            t_ns,
            wrench,
            flags,
        }));
    }
    for f in &mut out {
        f.sort_by_key(|s| s.t_ns);
        f.dedup_by_key(|s| s.t_ns);
    }
    Ok(out)
}

/// The samples of an averaging window and what is wrong with them.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Window {
    /// Mean sensor-frame wrench (N, N·m).
    pub mean: [f64; 6],
    /// Samples averaged.
    pub samples: usize,
    /// Samples with the sensor saturated or over range.
    pub sensor_saturated: usize,
    /// Samples with an actuator at a limit.
    pub actuator_limited: usize,
    /// Held (repeated) samples.
    pub held: usize,
}

impl Window {
    /// Why the window cannot be trusted, if it cannot: a saturated or over-range sensor
    /// sample, or a held (dropped) one.
    pub fn defect(&self) -> Option<String> {
        match (self.sensor_saturated, self.held) {
            (0, 0) => None,
            (s, 0) => Some(format!("{s} saturated or over-range sensor sample(s)")),
            (0, h) => Some(format!("{h} held (dropped) sample(s)")),
            (s, h) => Some(format!(
                "{s} saturated or over-range and {h} held sensor sample(s)"
            )),
        }
    }
}

/// The samples with `from_ns ≤ t < to_ns`: their mean and quality. Every sample on the
/// `dt_ns` grid must be present (a missing one is an error, never silently skipped).
pub fn window(
    condition: &str,
    samples: &[Sample],
    from_ns: i64,
    to_ns: i64,
    dt_ns: i64,
) -> Result<Window, AnalysisError> {
    use robofly_io::wire::sample_flags as f;
    let lo = samples.partition_point(|s| s.t_ns < from_ns);
    let hi = samples.partition_point(|s| s.t_ns < to_ns);
    let expected = ((to_ns - from_ns) as f64 / dt_ns as f64).round().max(0.0) as usize;
    let found = hi - lo;
    if found < expected || expected == 0 {
        return Err(AnalysisError::Gap {
            condition: condition.into(),
            expected,
            missing: expected.saturating_sub(found),
            from_s: from_ns as f64 * 1e-9,
            to_s: to_ns as f64 * 1e-9,
        });
    }
    let mut acc = [0.0; 6];
    let mut w = Window {
        mean: [0.0; 6],
        samples: found,
        sensor_saturated: 0,
        actuator_limited: 0,
        held: 0,
    };
    for s in &samples[lo..hi] {
        for (a, v) in acc.iter_mut().zip(&s.wrench) {
            *a += v;
        }
        w.sensor_saturated += usize::from(s.flags & f::SENSOR_SATURATED != 0);
        w.actuator_limited += usize::from(s.flags & f::ACTUATOR_LIMITED != 0);
        w.held += usize::from(s.flags & f::HELD != 0);
    }
    w.mean = acc.map(|v| v / found as f64);
    Ok(w)
}

/// Mean of the samples with `from_ns ≤ t < to_ns` (see [`window`]).
pub fn window_mean(
    condition: &str,
    samples: &[(i64, [f64; 6])],
    from_ns: i64,
    to_ns: i64,
    dt_ns: i64,
) -> Result<[f64; 6], AnalysisError> {
    let s: Vec<Sample> = samples
        .iter()
        .map(|&(t_ns, wrench)| Sample {
            t_ns,
            wrench,
            flags: 0,
        })
        .collect();
    Ok(window(condition, &s, from_ns, to_ns, dt_ns)?.mean)
}

/// One analysed condition of a sweep.
#[derive(Debug, Clone, Serialize)]
pub struct ConditionResult {
    /// Condition name (`global`, `fz_up@0.50`, …).
    pub name: String,
    /// The maneuver (None for the baseline).
    pub maneuver: Option<String>,
    /// Axis index of the maneuver (0–5), if any.
    pub axis: Option<usize>,
    /// Fraction of the maneuver's maximum requested.
    pub fraction: f64,
    /// The variant (`full`, `stroke_only`, `deviation_only`, `rotation_only`).
    pub variant: String,
    /// Target F*/M* on the axis after rig-limit reduction (seed units, §9.1).
    pub target: f64,
    /// Scale applied to the deviation by the rig-limit check (1 = as requested).
    pub applied_scale: f64,
    /// Mean measured robot load, stroke-plane frame, about the sweep's moment reference
    /// point (the joint midpoint unless the sweep moves it: [`mod@reference`]) (N, N·m).
    pub robot_mean: [f64; 6],
    /// Measured ΔF*, ΔM* relative to the baseline, at fly scale (seed units).
    pub measured_star: [f64; 6],
    /// Quasi-steady ΔF*, ΔM* of the same wingbeat at fly scale (seed units).
    pub predicted_star: [f64; 6],
    /// The averaging window's samples and their defects.
    pub window: Window,
    /// Why the measurement is excluded (its window, or the baseline's, has defective samples);
    /// `measured_star` is then NaN.
    pub excluded: Option<String>,
    /// The run's time base (robot frequency, Reynolds mismatch, ratios used), the same for
    /// every condition of a sweep.
    pub time_base: Option<time_base::TimeBase>,
    /// Tracking error and periodicity of the executed motion over the window
    /// ([`tracking`]); `None` without recorded joint states.
    pub tracking: Option<tracking::Tracking>,
    /// Static load and drift taken out of the measurement (`robot_mean` and `measured_star`
    /// are after them).
    pub corrections: corrections::Corrections,
    /// With a moment reference other than the joint midpoint: ΔM*_y about the joint midpoint,
    /// measured and quasi-steady (seed units), beside the reference point's in the six columns.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub my_about_joints: Option<[f64; 2]>,
}

/// Per-condition inputs to [`analyse`].
#[derive(Debug, Clone)]
pub struct ConditionInput {
    /// Condition name.
    pub name: String,
    /// The maneuver (None for the baseline).
    pub maneuver: Option<Maneuver>,
    /// Fraction of the maximum requested.
    pub fraction: f64,
    /// The variant.
    pub variant: String,
    /// Target on the axis after limit scaling (seed units).
    pub target: f64,
    /// Applied deviation scale.
    pub applied_scale: f64,
    /// The kept wingbeats' samples (sensor frame, N, N·m) and their quality.
    pub window: Window,
    /// Quasi-steady wingbeat-average load of the wingbeat at fly scale (stroke-plane frame).
    pub predicted_fly: Wrench,
}

/// Turn measured means into results: frame change, baseline subtraction, scaling to the fly
/// with `force_ratio`/`moment_ratio` (robot/fly at the run's frequency), non-dimensionalisation.
pub fn analyse(
    inputs: &[ConditionInput],
    frame: &SensorToStroke,
    force_ratio: f64,
    moment_ratio: f64,
    scales: &NondimScales,
) -> Result<Vec<ConditionResult>, AnalysisError> {
    let base = inputs
        .iter()
        .find(|c| c.maneuver.is_none())
        .ok_or(AnalysisError::NoBaseline)?;
    let base_robot = frame.apply(&base.window.mean);
    let base_pred = base.predicted_fly;
    let base_defect = base.window.defect();
    Ok(inputs
        .iter()
        .map(|c| {
            let robot = frame.apply(&c.window.mean);
            let excluded = match (c.window.defect(), &base_defect) {
                (Some(d), _) => Some(d),
                (None, Some(d)) => Some(format!("baseline: {d}")),
                (None, None) => None,
            };
            let d = robot - base_robot;
            let fly = Wrench {
                force_n: d.force_n / force_ratio,
                moment_nm: d.moment_nm / moment_ratio,
            };
            ConditionResult {
                name: c.name.clone(),
                maneuver: c.maneuver.map(|m| m.name().to_string()),
                axis: c.maneuver.map(|m| axis_index(m.axis())),
                fraction: c.fraction,
                variant: c.variant.clone(),
                target: c.target,
                applied_scale: c.applied_scale,
                robot_mean: robot.to_array(),
                measured_star: if excluded.is_some() {
                    [f64::NAN; 6]
                } else {
                    scales.star6(&fly)
                },
                predicted_star: scales.star6(&(c.predicted_fly - base_pred)),
                window: c.window,
                excluded,
                time_base: None,
                tracking: None,
                corrections: corrections::Corrections::default(),
                my_about_joints: None,
            }
        })
        .collect())
}

/// Inputs for the tests of the analysis and of the report.
#[cfg(test)]
pub(crate) mod fixtures {
    use super::*;

    /// A condition whose window mean is a pure stroke-plane `F_z` of `fz` (N), as the sensor
    /// of the default rig sees it; target −1e-4 at half strength.
    pub(crate) fn pure_fz_input(name: &str, maneuver: Option<Maneuver>, fz: f64) -> ConditionInput {
        let g = rig_model::geometry::RigGeometry::new(&sim_rig::config::RigConfig::default());
        let w = Wrench {
            force_n: Vector3::new(0.0, 0.0, fz),
            moment_nm: Vector3::zeros(),
        };
        ConditionInput {
            name: name.into(),
            maneuver,
            fraction: 0.5,
            variant: "full".into(),
            target: -1e-4,
            applied_scale: 1.0,
            window: Window {
                samples: 1,
                sensor_saturated: 0,
                actuator_limited: 0,
                held: 0,
                mean: g.to_sensor(&g.stroke_to_rig(&w)).to_array(),
            },
            predicted_fly: Wrench::ZERO,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame() -> SensorToStroke {
        let g = rig_model::geometry::RigGeometry::new(&sim_rig::config::RigConfig::default());
        SensorToStroke::from_geometry(&g)
    }

    #[test]
    fn frame_change_inverts_the_rigs_own_transform() {
        let g = rig_model::geometry::RigGeometry::new(&sim_rig::config::RigConfig::default());
        let w = kinematics::wrench::Wrench {
            force_n: Vector3::new(0.3, -1.2, 2.0),
            moment_nm: Vector3::new(0.05, 0.4, -0.2),
        };
        let s = g.to_sensor(&g.stroke_to_rig(&w));
        let back = frame().apply(&[
            s.force_n.x,
            s.force_n.y,
            s.force_n.z,
            s.moment_nm.x,
            s.moment_nm.y,
            s.moment_nm.z,
        ]);
        assert!((back.force_n - w.force_n).norm() < 1e-12);
        assert!((back.moment_nm - w.moment_nm).norm() < 1e-12);
    }

    #[test]
    fn window_mean_refuses_gaps() {
        let samples: Vec<(i64, [f64; 6])> = (0..10)
            .filter(|k| *k != 4)
            .map(|k| (k * 1000, [k as f64; 6]))
            .collect();
        let e = window_mean("c", &samples, 0, 10_000, 1000).expect_err("gap");
        assert!(
            matches!(
                e,
                AnalysisError::Gap {
                    missing: 1,
                    expected: 10,
                    ..
                }
            ),
            "{e}"
        );
        let m = window_mean("c", &samples, 5000, 10_000, 1000).expect("no gap");
        assert!((m[0] - 7.0).abs() < 1e-12);
    }

    #[test]
    fn analysis_scales_and_subtracts_the_baseline() {
        let f = frame();
        let scales = NondimScales::fly(189.0);
        let mk = fixtures::pure_fz_input;
        let inputs = vec![
            mk("global", None, -1.0),
            mk("fz_up@0.50", Some(Maneuver::FzUp), -1.5),
        ];
        let r = analyse(&inputs, &f, 1e4, 1e3, &scales).expect("analyse");
        let expect = scales.star6(&Wrench {
            force_n: Vector3::new(0.0, 0.0, -0.5 / 1e4),
            moment_nm: Vector3::zeros(),
        });
        assert!((r[1].measured_star[2] - expect[2]).abs() < 1e-12 * expect[2].abs().max(1.0));
        assert!(r[1].measured_star[2] < 0.0);
        assert_eq!(r[0].measured_star, [0.0; 6]);
        assert!(analyse(&inputs[1..], &f, 1e4, 1e3, &scales).is_err());
    }
}
