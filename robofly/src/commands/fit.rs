//! `robofly fit`: recorded angles (CSV) → polynomial wingbeats (§6.2), optionally their
//! weighted average with periodic closure (§6.3). Each wingbeat goes to its own file, readable
//! by `--wingbeat FILE`; a summary of the residuals goes to standard output.

use std::path::{Path, PathBuf};

use anyhow::Context as _;
use kinematics::fit::{
    AverageMode, FitOptions, WingSamples, WingbeatFit, average_wingbeat, fit_wingbeats,
};
use kinematics::wingbeat::{Angle, PerAngle, PerWing, Wing, Wingbeat};

use crate::cli::{FitArgs, WingbeatFormat};
use crate::wingbeat_io::{WingbeatFile, check_wingbeat, read_angles_csv, to_json, to_toml};

/// Fit the CSV of `args.input`.
pub fn fit_file(args: &FitArgs) -> anyhow::Result<(WingbeatFit, PerAngle<usize>)> {
    anyhow::ensure!(
        args.orders.len() == 3,
        "--orders {:?}: give three orders, for φ, θ and η (e.g. 10,12,14)",
        args.orders
    );
    for (i, b) in args.boundaries.iter().enumerate() {
        anyhow::ensure!(
            b.is_finite(),
            "--boundaries: entry {i} = {b} is not a finite time (s)"
        );
    }
    let series = read_angles_csv(&args.input)?;
    let angles_rad =
        PerWing::from_fn(|w| PerAngle::from_fn(|a| series.angles.get(w).get(a).as_slice()));
    let samples = WingSamples {
        times_s: &series.t_s,
        angles_rad,
    };
    let orders = PerAngle {
        stroke: args.orders[0],
        deviation: args.orders[1],
        rotation: args.orders[2],
    };
    let fit = fit_wingbeats(&samples, &args.boundaries, orders, &FitOptions::default())
        .with_context(|| format!("fitting {}", args.input.display()))?;
    Ok((fit, orders))
}

fn write_file(
    dir: &Path,
    stem: &str,
    format: WingbeatFormat,
    file: &WingbeatFile,
) -> anyhow::Result<PathBuf> {
    let (ext, text) = match format {
        WingbeatFormat::Json => ("json", to_json(file)),
        _ => ("toml", to_toml(file)),
    };
    let path = dir.join(format!("{stem}.{ext}"));
    std::fs::write(&path, text).with_context(|| format!("writing {}", path.display()))?;
    Ok(path)
}

/// Check a fitted wingbeat before anything is written: a file `robofly fit` writes must read
/// back with `--wingbeat FILE`.
fn check_output(wb: &Wingbeat, input: &Path, what: &str) -> anyhow::Result<()> {
    check_wingbeat(wb, input).with_context(|| {
        format!(
            "fitting {}: {what} is not a usable wingbeat (nothing written)",
            input.display()
        )
    })
}

/// Run `robofly fit`.
pub fn run(args: &FitArgs) -> anyhow::Result<()> {
    anyhow::ensure!(
        args.format != WingbeatFormat::Csv,
        "--format csv: fitted coefficients are written as toml or json (sample them with `robofly maneuver --wingbeat FILE --format csv`)"
    );
    let (fit, orders) = fit_file(args)?;
    let input = args.input.display().to_string();
    // Everything is computed and checked first, so that a failure writes no file.
    for wing in Wing::BOTH {
        for angle in Angle::ALL {
            let s = fit.sequences.get(wing).get(angle);
            for (what, v) in [
                ("rms residual", s.rms_residual_rad),
                ("max residual", s.max_residual_rad),
            ] {
                anyhow::ensure!(
                    v.is_finite(),
                    "fitting {input}: {} wing {} {what} is {v} (nothing written)",
                    wing.name(),
                    angle.name()
                );
            }
        }
    }
    for (j, wb) in fit.wingbeats.iter().enumerate() {
        check_output(wb, &args.input, &format!("wingbeat {j}"))?;
    }
    let average = if args.average {
        let avg = average_wingbeat(&fit.wingbeats, AverageMode::PerWing)
            .with_context(|| format!("averaging the wingbeats fitted from {input}"))?;
        check_output(&avg, &args.input, "the average")?;
        Some(avg)
    } else {
        None
    };
    std::fs::create_dir_all(&args.out_dir)
        .with_context(|| format!("creating {}", args.out_dir.display()))?;
    for wing in Wing::BOTH {
        for angle in Angle::ALL {
            let s = fit.sequences.get(wing).get(angle);
            println!(
                "{:<5} {:<9} rms residual {:>8.4}°  max {:>8.4}°  {} samples",
                wing.name(),
                angle.name(),
                s.rms_residual_rad.to_degrees(),
                s.max_residual_rad.to_degrees(),
                s.samples_used
            );
        }
    }
    for (j, (wb, t0)) in fit.wingbeats.iter().zip(&fit.starts_s).enumerate() {
        let file = WingbeatFile::new(
            wb.clone(),
            vec![
                format!(
                    "restricted least-squares fit of {input}, wingbeat {j} starting at t = {t0} s"
                ),
                format!(
                    "orders φ {} θ {} η {}, continuous to the 4th derivative",
                    orders.stroke, orders.deviation, orders.rotation
                ),
                "not periodically closed".into(),
            ],
        );
        let p = write_file(
            &args.out_dir,
            &format!("wingbeat_{j:03}"),
            args.format,
            &file,
        )?;
        println!(
            "wingbeat {j}: f = {:.4} Hz, down_up = {:.4} → {}",
            wb.frequency_hz,
            wb.down_up,
            p.display()
        );
    }
    if let Some(avg) = average {
        let file = WingbeatFile::new(
            avg,
            vec![
                format!(
                    "weighted average (seed §6.3) of {} wingbeats fitted from {input}",
                    fit.wingbeats.len()
                ),
                "periodic closure: applied".into(),
            ],
        );
        let p = write_file(&args.out_dir, "average", args.format, &file)?;
        println!(
            "average of {} wingbeats → {}",
            fit.wingbeats.len(),
            p.display()
        );
    }
    Ok(())
}
