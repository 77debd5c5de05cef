//! `robofly scale`: the dynamic-scaling table between the fly in air and the robot in oil.

use std::fmt::Write as _;

use scaling::{Reynolds, Scale, ScalingPair};
use serde::Serialize;

use crate::cli::ScaleArgs;

/// The figures `robofly scale` prints.
#[derive(Debug, Clone, Serialize)]
pub struct ScaleReport {
    /// The pair at the robot's operating frequency.
    pub pair: ScalingPair,
    /// Whether the robot frequency is the Reynolds-matched one (`true`) or given explicitly.
    pub matched: bool,
    /// The seed's printed frequency formula (Hz) — 0.206 Hz with the seed's numbers.
    pub seed_printed_frequency_hz: f64,
    /// The r̂₂-corrected Reynolds-matched robot frequency (Hz) — 0.269 Hz for the seed.
    pub matched_frequency_hz: f64,
    /// Reynolds number (seed definition n R²/ν) of the fly.
    pub reynolds_fly: f64,
    /// Reynolds number (seed definition) of the robot at its operating frequency.
    pub reynolds_robot: f64,
    /// Relative mismatch of the r̂₂-weighted Reynolds number (robot/fly − 1).
    pub reynolds_mismatch_second_moment: f64,
    /// The seed's printed force ratio (exact-matching assumption) ≈ 3.50·10⁴.
    pub seed_printed_force_ratio: f64,
    /// Quasi-steady force ratio robot/fly at the operating frequency.
    pub force_ratio: f64,
    /// Moment ratio robot/fly.
    pub moment_ratio: f64,
    /// Time ratio robot/fly.
    pub time_ratio: f64,
    /// Velocity ratio robot/fly.
    pub velocity_ratio: f64,
    /// Power ratio robot/fly.
    pub power_ratio: f64,
}

/// Compute the report.
pub fn report(args: &ScaleArgs) -> anyhow::Result<ScaleReport> {
    let fly = Scale::SEED_FLY.with_frequency_hz(args.fly_frequency_hz)?;
    let base = ScalingPair::new(fly, Scale::SEED_ROBOFLY)?;
    let matched_frequency_hz = base.matched_robot_frequency_hz(Reynolds::SecondMoment)?;
    let (pair, matched) = match args.robot_frequency_hz {
        Some(f) => (base.with_robot_frequency(f)?, false),
        None => (base.with_robot_frequency(matched_frequency_hz)?, true),
    };
    Ok(ScaleReport {
        pair,
        matched,
        seed_printed_frequency_hz: pair.seed_printed_frequency_hz(),
        matched_frequency_hz,
        reynolds_fly: pair.fly.reynolds(Reynolds::Seed)?,
        reynolds_robot: pair.robot.reynolds(Reynolds::Seed)?,
        reynolds_mismatch_second_moment: pair
            .reynolds_mismatch(Reynolds::SecondMoment)?
            .relative_error,
        seed_printed_force_ratio: pair.seed_printed_force_ratio(),
        force_ratio: pair.force_ratio(),
        moment_ratio: pair.moment_ratio(),
        time_ratio: pair.time_ratio(),
        velocity_ratio: pair.velocity_ratio(),
        power_ratio: pair.power_ratio(),
    })
}

/// Render the report as an aligned text table.
pub fn render(r: &ScaleReport) -> String {
    let mut s = String::new();
    let (f, ro) = (&r.pair.fly, &r.pair.robot);
    let _ = writeln!(s, "{:<40} {:>14} {:>14}", "", "fly (air)", "robot (oil)");
    let _ = writeln!(
        s,
        "{:<40} {:>14.4} {:>14.4}",
        "wing length R (mm)",
        f.wing_length_m * 1e3,
        ro.wing_length_m * 1e3
    );
    let _ = writeln!(s, "{:<40} {:>14.3} {:>14.3}", "r̂₂² (-)", f.r2_sq, ro.r2_sq);
    let _ = writeln!(
        s,
        "{:<40} {:>14.4} {:>14.4}",
        "frequency (Hz)", f.frequency_hz, ro.frequency_hz
    );
    let _ = writeln!(
        s,
        "{:<40} {:>14.4e} {:>14.4e}",
        "kinematic viscosity ν (m²/s)",
        f.fluid.kinematic_viscosity_m2_s,
        ro.fluid.kinematic_viscosity_m2_s
    );
    let _ = writeln!(
        s,
        "{:<40} {:>14.3} {:>14.3}",
        "density ρ (kg/m³)", f.fluid.density_kg_m3, ro.fluid.density_kg_m3
    );
    let _ = writeln!(
        s,
        "{:<40} {:>14.2} {:>14.2}",
        "Reynolds number n R²/ν (-)", r.reynolds_fly, r.reynolds_robot
    );
    let _ = writeln!(s);
    let source = if r.matched {
        "Reynolds-matched (r̂₂-corrected)"
    } else {
        "given"
    };
    let _ = writeln!(s, "robot frequency: {:.4} Hz ({source})", ro.frequency_hz);
    let _ = writeln!(
        s,
        "  seed's printed formula            {:>12.4} Hz (r̂₂ ratio upside down)",
        r.seed_printed_frequency_hz
    );
    let _ = writeln!(
        s,
        "  r̂₂-corrected Reynolds match       {:>12.4} Hz",
        r.matched_frequency_hz
    );
    let _ = writeln!(
        s,
        "  r̂₂²-weighted Reynolds mismatch    {:>+12.2} %",
        100.0 * r.reynolds_mismatch_second_moment
    );
    let _ = writeln!(s);
    let _ = writeln!(s, "ratios robot / fly at {:.4} Hz", ro.frequency_hz);
    let _ = writeln!(
        s,
        "  force (quasi-steady ρ n² R⁴ r̂₂² S/R²) {:>12.4e}",
        r.force_ratio
    );
    let _ = writeln!(
        s,
        "  force (seed's printed formula)        {:>12.4e}",
        r.seed_printed_force_ratio
    );
    let _ = writeln!(
        s,
        "  moment                                {:>12.4e}",
        r.moment_ratio
    );
    let _ = writeln!(
        s,
        "  time                                  {:>12.4e}",
        r.time_ratio
    );
    let _ = writeln!(
        s,
        "  velocity                              {:>12.4e}",
        r.velocity_ratio
    );
    let _ = writeln!(
        s,
        "  power                                 {:>12.4e}",
        r.power_ratio
    );
    s
}

/// What `robofly scale` prints (the JSON or the table), and the report.
pub fn output(args: &ScaleArgs) -> anyhow::Result<(String, ScaleReport)> {
    let r = report(args)?;
    let text = if args.json {
        format!("{}\n", serde_json::to_string_pretty(&r)?)
    } else {
        render(&r)
    };
    Ok((text, r))
}

/// Run `robofly scale`.
pub fn run(args: &ScaleArgs) -> anyhow::Result<()> {
    print!("{}", output(args)?.0);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seed_figures_appear_in_the_table() {
        let r = report(&ScaleArgs {
            robot_frequency_hz: None,
            fly_frequency_hz: 189.0,
            json: false,
        })
        .expect("report");
        assert!((r.seed_printed_frequency_hz - 0.206).abs() < 1e-3);
        assert!((r.pair.robot.frequency_hz - 0.269).abs() < 1e-3);
        assert!((r.seed_printed_force_ratio / 3.5e4 - 1.0).abs() < 0.01);
        let text = render(&r);
        assert!(text.contains("0.2061") && text.contains("0.2692"), "{text}");
        let r = report(&ScaleArgs {
            robot_frequency_hz: Some(0.26),
            fly_frequency_hz: 189.0,
            json: true,
        })
        .expect("report");
        assert!(!r.matched && (r.reynolds_mismatch_second_moment + 0.034).abs() < 2e-3);
        assert!(
            report(&ScaleArgs {
                robot_frequency_hz: Some(-1.0),
                fly_frequency_hz: 189.0,
                json: true
            })
            .is_err()
        );
    }
}
