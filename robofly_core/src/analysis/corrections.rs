//! What was taken out of each condition's measurement before the increments: the static load
//! of the wings ([`super::static_load`]) and the sensor's drift ([`super::drift`]), and how
//! the results show them (CSV columns, the report's drift table).
//!
//! With `robot_mean` the corrected mean of a result, the window's uncorrected mean is
//! `robot_mean + static_robot + zero_robot + drift_robot` (stroke-plane frame, about the rig origin), and the
//! uncorrected increment `measured_star + static_star + drift_star`.

use serde::Serialize;

use super::AXES;

/// The corrections applied to one condition.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Corrections {
    /// `"model"` (the wings' static load subtracted) or `"none"`.
    pub static_load: String,
    /// Rig time (ns) of the tare the static load is relative to; `None`: the untared zero.
    pub tare_ns: Option<i64>,
    /// Whether the rig reported its tare state during the condition (if not, the untared zero
    /// is assumed).
    pub tare_reported: bool,
    /// Mean static load subtracted: at the executed poses minus at the tare pose, stroke-plane
    /// frame about the rig origin (N, N·m). Zero with `"none"`.
    pub static_robot: [f64; 6],
    /// The static load's part of the increment, removed (seed units).
    pub static_star: [f64; 6],
    /// The sensor's zero subtracted ([`super::zero`]: taken at rest in the park pose,
    /// interpolated to the window's middle), stroke-plane frame (N, N·m); zero without one.
    pub zero_robot: [f64; 6],
    /// Rig time of the middle of the averaging window (s): where the drift is evaluated.
    pub window_mid_s: f64,
    /// Drift block of a maneuver condition (1 = between the baseline and its first repeat);
    /// `None` for a baseline, or without drift correction.
    pub drift_block: Option<usize>,
    /// Sensor drift subtracted, relative to the first baseline, stroke-plane frame (N, N·m).
    pub drift_robot: [f64; 6],
    /// The same as a part of the increment (seed units).
    pub drift_star: [f64; 6],
    /// For a repeat of the baseline: the drift across the block it closes (N, N·m).
    pub block_drift_robot: Option<[f64; 6]>,
    /// Anything the reader of the numbers should know (an open block, an unreported tare).
    pub note: Option<String>,
}

impl Default for Corrections {
    fn default() -> Self {
        Corrections {
            static_load: "none".into(),
            tare_ns: None,
            tare_reported: false,
            static_robot: [0.0; 6],
            static_star: [0.0; 6],
            zero_robot: [0.0; 6],
            window_mid_s: 0.0,
            drift_block: None,
            drift_robot: [0.0; 6],
            drift_star: [0.0; 6],
            block_drift_robot: None,
            note: None,
        }
    }
}

impl Corrections {
    /// CSV columns of [`Corrections::csv_values`].
    pub fn csv_columns() -> Vec<String> {
        let mut c: Vec<String> = vec!["static_load".into(), "tare_ns".into()];
        for p in ["static", "static_star", "zero"] {
            c.extend(AXES.iter().map(|a| format!("{p}_{a}")));
        }
        c.extend(["window_mid_s".into(), "drift_block".into()]);
        for p in ["drift", "drift_star", "block_drift"] {
            c.extend(AXES.iter().map(|a| format!("{p}_{a}")));
        }
        c
    }

    /// This condition's CSV fields, in the order of [`Corrections::csv_columns`].
    pub fn csv_values(&self) -> Vec<String> {
        let e = |v: &f64| format!("{v:e}");
        let mut f = vec![
            self.static_load.clone(),
            self.tare_ns.map(|t| t.to_string()).unwrap_or_default(),
        ];
        f.extend(
            self.static_robot
                .iter()
                .chain(&self.static_star)
                .chain(&self.zero_robot)
                .map(e),
        );
        f.push(self.window_mid_s.to_string());
        f.push(self.drift_block.map(|b| b.to_string()).unwrap_or_default());
        f.extend(self.drift_robot.iter().chain(&self.drift_star).map(e));
        match &self.block_drift_robot {
            Some(b) => f.extend(b.iter().map(e)),
            None => f.extend(std::iter::repeat_n(String::new(), 6)),
        }
        f
    }
}
