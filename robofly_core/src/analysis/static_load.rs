//! Weight and buoyancy of the wings, removed from the measurement with the rig model.
//!
//! A plate wing heavier than the oil pulls on the sensor with `(m − ρV)·g` at its centroid
//! (`rig_model::StaticLoad`). The force is the same in every pose and cancels in the baseline
//! difference; its moment about the sensor follows the centroid, so a maneuver that shifts the
//! mean stroke or deviation angle shifts the mean moment, most of all `M_y`. That is not
//! aerodynamics, and the analysis takes it out pose by pose: for every wrench sample the
//! static load at the joint angles the rig recorded at the same rig time, minus the static
//! load at the pose the sensor was tared in, is subtracted (sensor frame) before averaging.
//!
//! **The tare.** The rig node reports the tare in force on its diagnostics (`tare_ns`: rig
//! time of the tare request, `tare_pose_rad`: the six measured joint angles then, or `none`).
//! A sweep never tares the hardware; the simulated rig restarts its transducer with every
//! segment, so in a sweep on the built-in rig the sensor always reads against its untared zero —
//! the unloaded transducer — and the whole static load at the executed pose is what is
//! subtracted. The sensor's offset is then taken out by the zeros the sweep records at rest in
//! the park pose ([`super::zero`]). A
//! recording without tare reports (an older bag, a rig driver that does not report) is
//! treated the same way and says so; a tare inside an averaging window makes the window
//! defective.

use std::path::Path;

use kinematics::wingbeat::{Angle, PerAngle, PerWing, Wing};
use rig_model::{RigHardware, StaticLoad};

use super::Sample;
use robofly_io::record::{BagReader, RecordError};
use robofly_io::wire::DiagnosticArray;

/// What the analysis does with the static load of the wings (sweep key `static_load`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StaticLoadMode {
    /// Subtract the rig model's static load at the recorded poses (relative to the tare pose).
    Model,
    /// Leave it in the measurement.
    None,
}

impl StaticLoadMode {
    /// From the sweep key's value; the error names the key.
    pub fn from_key(value: &str) -> Result<Self, String> {
        match value {
            "model" => Ok(StaticLoadMode::Model),
            "none" => Ok(StaticLoadMode::None),
            v => Err(format!(
                "static_load = {v:?}: expected \"model\" (subtract the wings' weight and \
                 buoyancy at the recorded poses) or \"none\""
            )),
        }
    }

    /// The key's value.
    pub fn name(self) -> &'static str {
        match self {
            StaticLoadMode::Model => "model",
            StaticLoadMode::None => "none",
        }
    }
}

/// Errors of the static-load correction.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StaticLoadError {
    /// A wrench sample of an averaging window has no joint state at the same rig time.
    #[error(
        "condition `{condition}`: {missing} of {samples} wrench samples in the averaging window have no joint state at the same rig time (first at {first_s:.3} s); the static load of the wings cannot be removed (static_load = \"none\" leaves it in)"
    )]
    MissingJointStates {
        /// Condition name.
        condition: String,
        /// Samples without a joint state.
        missing: usize,
        /// Samples in the window.
        samples: usize,
        /// Rig time of the first one (s).
        first_s: f64,
    },
    /// The rig model cannot be built from the rig configuration.
    #[error("static load model: {0}")]
    Model(String),
}

/// A recorded joint state: rig time (ns) and the six joint angles (rad) in
/// [`JOINT_NAMES`](robofly_io::wire::JOINT_NAMES) order.
pub type Pose = (i64, [f64; 6]);

/// What the rig reported about the tare at one instant (a diagnostics message).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TareReport {
    /// Stamp of the report (rig time, ns).
    pub stamp_ns: i64,
    /// The tare in force then: rig time of the tare (ns) and the joint angles (rad); `None`:
    /// the untared zero.
    pub tare: Option<Pose>,
}

/// The joint states and tare reports of a bag, one vector per file, each in time order.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PoseRecord {
    /// Joint states per file.
    pub joints: Vec<Vec<Pose>>,
    /// The rig's tare reports per file.
    pub tares: Vec<Vec<TareReport>>,
}

impl PoseRecord {
    /// Read the joint states of `joint_topic` inside `windows` (rig time `[from, to)`, ns; the
    /// others are not needed) and the tare reports of the diagnostics status `status_name` on
    /// `diagnostics_topic` from a bag folder.
    pub fn read(
        bag_dir: &Path,
        joint_topic: &str,
        diagnostics_topic: &str,
        status_name: &str,
        windows: &[(i64, i64)],
    ) -> Result<Self, RecordError> {
        // Windows by start, with the latest end of any window starting at or before each one:
        // `t` is inside their union if it is before that end.
        let mut windows = windows.to_vec();
        windows.sort_unstable();
        let ends: Vec<i64> = windows
            .iter()
            .scan(i64::MIN, |m, w| {
                *m = (*m).max(w.1);
                Some(*m)
            })
            .collect();
        let inside = |t: i64| {
            let k = windows.partition_point(|w| w.0 <= t);
            k > 0 && t < ends[k - 1]
        };
        let reader = BagReader::open(bag_dir)?;
        let n = reader.files().len();
        let mut out = PoseRecord {
            joints: vec![Vec::new(); n],
            tares: vec![Vec::new(); n],
        };
        for m in reader.messages() {
            let m = m?;
            if m.topic() == joint_topic {
                for s in super::tracking::joint_samples(&m)? {
                    if inside(s.t_ns) {
                        out.joints[m.file_index].push((s.t_ns, s.position));
                    }
                }
            } else if m.topic() == diagnostics_topic {
                let d: DiagnosticArray = m.decode()?;
                for st in d.status.iter().filter(|s| s.name == status_name) {
                    let get = |k: &str| {
                        st.values
                            .iter()
                            .find(|kv| kv.key == k)
                            .map(|kv| kv.value.as_str())
                    };
                    // A rig that does not report tares says nothing: no report.
                    let Some(t) = get("tare_ns") else { continue };
                    let tare = match (t.parse::<i64>(), get("tare_pose_rad")) {
                        (Ok(t), Some(p)) => parse_pose(p).map(|p| (t, p)),
                        _ => None,
                    };
                    out.tares[m.file_index].push(TareReport {
                        stamp_ns: d.header.stamp.as_nanos(),
                        tare,
                    });
                }
            }
        }
        for f in &mut out.joints {
            f.sort_by_key(|p| p.0);
            f.dedup_by_key(|p| p.0);
        }
        for f in &mut out.tares {
            f.sort_by_key(|r| r.stamp_ns);
        }
        Ok(out)
    }
}

fn parse_pose(text: &str) -> Option<[f64; 6]> {
    let v: Vec<f64> = text
        .split(',')
        .map(|x| x.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .ok()?;
    (v.len() == 6 && v.iter().all(|x| x.is_finite())).then(|| std::array::from_fn(|i| v[i]))
}

/// The tare the averaging window `[from_ns, to_ns)` of a segment `[start_ns, end_ns]` was
/// measured against, from the rig's reports: `Ok(Some(tare))`, `Ok(None)` for the untared
/// zero, `Err(why)` if the sensor was tared inside the window. The second value says whether
/// the rig reported at all.
pub fn tare_for_window(
    reports: &[TareReport],
    segment_ns: (i64, i64),
    window_ns: (i64, i64),
) -> (Result<Option<Pose>, String>, bool) {
    let (from, to) = window_ns;
    let seg: Vec<&TareReport> = reports
        .iter()
        .filter(|r| r.stamp_ns >= segment_ns.0 && r.stamp_ns <= segment_ns.1)
        .collect();
    if seg.is_empty() {
        return (Ok(None), false);
    }
    if let Some(t) = seg
        .iter()
        .filter_map(|r| r.tare)
        .find(|(t, _)| (from..to).contains(t))
    {
        return (
            Err(format!(
                "the sensor was tared inside the averaging window (at {:.3} s)",
                t.0 as f64 * 1e-9
            )),
            true,
        );
    }
    // The report nearest before the window's end (or the segment's first one).
    let r = seg
        .iter()
        .rev()
        .find(|r| r.stamp_ns <= to)
        .unwrap_or(&seg[0]);
    (Ok(r.tare.filter(|(t, _)| *t < from)), true)
}

/// The rig model's static load of the wings as the sensor reads it.
#[derive(Debug, Clone)]
pub struct StaticModel {
    load: StaticLoad,
}

impl StaticModel {
    /// From the rig's hardware description (wing plate, fluid, gravity, geometry).
    pub fn new(cfg: &impl RigHardware) -> Result<Self, StaticLoadError> {
        StaticLoad::new(cfg)
            .map(|load| StaticModel { load })
            .map_err(|e| StaticLoadError::Model(e.to_string()))
    }

    /// Static load at the joint angles `q` ([`JOINT_NAMES`](robofly_io::wire::JOINT_NAMES) order, rad): sensor axes, about
    /// the sensor origin, `[Fx, Fy, Fz, Mx, My, Mz]` (N, N·m).
    pub fn sensor(&self, q: &[f64; 6]) -> [f64; 6] {
        let pose = PerWing::from_fn(|w| {
            let o = match w {
                Wing::Left => 0,
                Wing::Right => 3,
            };
            PerAngle::from_fn(|a| {
                q[o + match a {
                    Angle::Stroke => 0,
                    Angle::Deviation => 1,
                    Angle::Rotation => 2,
                }]
            })
        });
        self.load.static_load(&pose).to_array()
    }
}

/// The mean static load to subtract from the window `[from_ns, to_ns)`: over its wrench
/// samples, the static load at the joint angles recorded at each sample's rig time, minus the
/// static load at `tare_pose` (none: the untared zero), sensor frame (N, N·m). Subtracting it
/// from the window's mean equals subtracting it sample by sample before averaging. Every
/// sample must have its joint state.
pub fn window_static_mean(
    condition: &str,
    samples: &[Sample],
    joints: &[Pose],
    window_ns: (i64, i64),
    model: &StaticModel,
    tare_pose: Option<&[f64; 6]>,
) -> Result<[f64; 6], StaticLoadError> {
    let lo = samples.partition_point(|s| s.t_ns < window_ns.0);
    let hi = samples.partition_point(|s| s.t_ns < window_ns.1);
    let window = &samples[lo..hi];
    let mut acc = [0.0; 6];
    let mut missing = 0;
    let mut first_missing = None;
    let mut k = joints.partition_point(|p| p.0 < window_ns.0);
    for s in window {
        while k < joints.len() && joints[k].0 < s.t_ns {
            k += 1;
        }
        match joints.get(k) {
            Some((t, q)) if *t == s.t_ns => {
                let l = model.sensor(q);
                for (a, v) in acc.iter_mut().zip(l) {
                    *a += v;
                }
            }
            _ => {
                missing += 1;
                first_missing.get_or_insert(s.t_ns);
            }
        }
    }
    if missing > 0 {
        return Err(StaticLoadError::MissingJointStates {
            condition: condition.into(),
            missing,
            samples: window.len(),
            first_s: first_missing.unwrap_or(0) as f64 * 1e-9,
        });
    }
    let n = window.len().max(1) as f64;
    let at_tare = tare_pose.map_or([0.0; 6], |q| model.sensor(q));
    Ok(std::array::from_fn(|i| acc[i] / n - at_tare[i]))
}

#[cfg(test)]
#[allow(clippy::needless_range_loop)] // 6-axis loops over several arrays read clearer with indices
mod tests {
    use super::*;

    fn model() -> StaticModel {
        StaticModel::new(&sim_rig::config::RigConfig::default()).expect("model")
    }

    #[test]
    fn the_key_is_checked_by_name() {
        assert_eq!(StaticLoadMode::from_key("model"), Ok(StaticLoadMode::Model));
        assert_eq!(StaticLoadMode::from_key("none"), Ok(StaticLoadMode::None));
        let e = StaticLoadMode::from_key("tare").expect_err("unknown");
        assert!(e.contains("static_load") && e.contains("tare"), "{e}");
        assert_eq!(StaticLoadMode::Model.name(), "model");
    }

    #[test]
    fn the_window_mean_is_the_per_sample_static_load_minus_the_tare_pose() {
        let m = model();
        let pose = |k: i64| {
            let x = k as f64 * 1e-3;
            [
                0.3 * x,
                0.1 * x,
                1.5 + 0.2 * x,
                -0.3 * x,
                0.1 * x,
                1.5 - 0.2 * x,
            ]
        };
        let samples: Vec<Sample> = (0..20)
            .map(|k| Sample {
                t_ns: k * 1000,
                wrench: [0.0; 6],
                flags: 0,
            })
            .collect();
        let joints: Vec<Pose> = (0..20).map(|k| (k * 1000, pose(k))).collect();
        let tare = pose(100);
        let got = window_static_mean("c", &samples, &joints, (5000, 15_000), &m, Some(&tare))
            .expect("mean");
        let mut want = [0.0; 6];
        for k in 5..15 {
            let l = m.sensor(&pose(k));
            for i in 0..6 {
                want[i] += l[i] / 10.0;
            }
        }
        let t = m.sensor(&tare);
        for i in 0..6 {
            assert!((got[i] - (want[i] - t[i])).abs() < 1e-12, "axis {i}");
        }
        // The wings pull down on the sensor whatever the pose (acrylic is heavier than oil).
        let untared =
            window_static_mean("c", &samples, &joints, (5000, 15_000), &m, None).expect("mean");
        assert!((untared[0] - want[0]).abs() < 1e-12);
        // A sample without its joint state is an error, never skipped.
        let mut holey = joints.clone();
        holey.remove(7);
        let e =
            window_static_mean("c", &samples, &holey, (5000, 15_000), &m, None).expect_err("gap");
        assert!(
            matches!(
                e,
                StaticLoadError::MissingJointStates {
                    missing: 1,
                    samples: 10,
                    ..
                }
            ),
            "{e}"
        );
    }

    #[test]
    fn the_tare_in_force_comes_from_the_rigs_reports() {
        let p = [0.1, 0.0, 1.5, -0.1, 0.0, 1.5];
        let r = |stamp_ns, tare| TareReport { stamp_ns, tare };
        // No reports: the untared zero, and it says so.
        assert_eq!(tare_for_window(&[], (0, 100), (40, 80)), (Ok(None), false));
        let reports = [
            r(-50, Some((-60, p))),
            r(0, None),
            r(30, Some((20, p))),
            r(90, Some((20, p))),
        ];
        // A tare before the window, within the segment.
        assert_eq!(
            tare_for_window(&reports, (0, 100), (40, 80)),
            (Ok(Some((20, p))), true)
        );
        // Reports of another segment do not count; a segment untared throughout.
        assert_eq!(
            tare_for_window(&reports[..2], (0, 100), (40, 80)),
            (Ok(None), true)
        );
        // A tare inside the window is a defect.
        let (e, _) = tare_for_window(&reports, (0, 100), (10, 80));
        assert!(
            e.expect_err("inside")
                .contains("inside the averaging window")
        );
        assert_eq!(
            parse_pose("1e-3, 2, 3,4,5,6"),
            Some([1e-3, 2.0, 3.0, 4.0, 5.0, 6.0])
        );
        assert_eq!(parse_pose("none"), None);
        assert_eq!(parse_pose("1,2,3"), None);
    }
}
