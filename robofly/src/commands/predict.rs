//! `robofly predict`: quasi-steady loads of a wingbeat at fly or robot scale, per sample (CSV)
//! and averaged over the wingbeat.

use std::fmt::Write as _;
use std::io::Write as _;

use anyhow::Context as _;
use kinematics::quasi_steady::{BodyMotion, QsConfig, QsModel};
use kinematics::wingbeat::Wingbeat;
use kinematics::wrench::Wrench;
use scaling::{Reynolds, Scale, ScalingPair};
use serde::Serialize;

use crate::cli::{PredictArgs, ScaleChoice};
use crate::commands::common::resolve;

/// Wingbeat-averaged prediction.
#[derive(Debug, Clone, Serialize)]
pub struct Prediction {
    /// `"fly"` or `"robot"`.
    pub scale: &'static str,
    /// Wingbeat frequency used (Hz).
    pub frequency_hz: f64,
    /// Fluid density (kg/m³).
    pub fluid_density_kg_m3: f64,
    /// Wing length (m).
    pub wing_length_m: f64,
    /// Whether the rotational force is included.
    pub rotational: bool,
    /// Average `[Fx, Fy, Fz, Mx, My, Mz]` (N, N·m), stroke-plane frame, about the midpoint
    /// of the wing joints.
    pub mean: [f64; 6],
    /// Average of the translational part only.
    pub mean_translational: [f64; 6],
    /// How the wingbeat was made.
    pub provenance: Vec<String>,
}

/// Most blade-element evaluations per wing of one command, `--samples × --elements`
/// (10⁸: about a minute on one core); beyond it the command would appear to hang.
pub const MAX_ELEMENT_EVALUATIONS: usize = 100_000_000;

/// Check `--samples` and `--elements`, each in its range and their product within
/// [`MAX_ELEMENT_EVALUATIONS`]. The command line checks each on its own already; this covers
/// the library entry points and the product.
pub fn check_work(samples: usize, min_samples: usize, elements: usize) -> anyhow::Result<()> {
    let max_samples = crate::cli::MAX_SAMPLES;
    let max_elements = kinematics::planform::MAX_BLADE_ELEMENTS;
    anyhow::ensure!(
        (min_samples..=max_samples).contains(&samples),
        "--samples {samples}: use {min_samples}..={max_samples} samples per wingbeat"
    );
    anyhow::ensure!(
        (1..=max_elements).contains(&elements),
        "--elements {elements}: use 1..={max_elements} blade elements per wing"
    );
    anyhow::ensure!(
        samples.saturating_mul(elements) <= MAX_ELEMENT_EVALUATIONS,
        "--samples {samples} × --elements {elements} = {:e} blade-element evaluations per wing \
         exceed {MAX_ELEMENT_EVALUATIONS:e}: lower one of them",
        samples.saturating_mul(elements) as f64
    );
    Ok(())
}

/// The QS model and wingbeat at the chosen scale.
pub fn setup(args: &PredictArgs, wb: &Wingbeat) -> anyhow::Result<(QsModel, Wingbeat)> {
    check_work(args.samples, 2, args.elements)?;
    let (mut config, wb) = match args.scale {
        ScaleChoice::Fly => (QsConfig::fly(), wb.clone()),
        ScaleChoice::Robot => {
            let fly = Scale::SEED_FLY.with_frequency_hz(wb.frequency_hz)?;
            let pair = ScalingPair::new(fly, Scale::SEED_ROBOFLY)?
                .with_matched_robot_frequency(Reynolds::SecondMoment)?;
            (QsConfig::robot(), pair.wingbeat_to_robot(wb)?)
        }
    };
    config.n_elements = args.elements;
    if args.translational_only {
        config.c_rot = 0.0;
    }
    Ok((QsModel::new(config)?, wb))
}

/// Compute the prediction; optionally write per-sample rows to `csv`.
pub fn predict(
    args: &PredictArgs,
    wb: &Wingbeat,
    provenance: Vec<String>,
    csv: Option<&mut dyn std::io::Write>,
) -> anyhow::Result<Prediction> {
    let (model, wb) = setup(args, wb)?;
    let series = model.wingbeat_series(&wb, args.samples, &BodyMotion::STATIONARY);
    if let Some(out) = csv {
        let mut out = crate::wingbeat_io::csv_writer(out);
        out.write_record([
            "t_s",
            "phase",
            "fx_n",
            "fy_n",
            "fz_n",
            "mx_nm",
            "my_nm",
            "mz_nm",
            "fx_trans_n",
            "fy_trans_n",
            "fz_trans_n",
            "left_fx_n",
            "left_fy_n",
            "left_fz_n",
            "right_fx_n",
            "right_fy_n",
            "right_fz_n",
        ])?;
        for s in &series {
            let (tr, rot) = s.sum();
            let tot = (tr + rot).to_array();
            let l = s.wings.left.total().force_n;
            let r = s.wings.right.total().force_n;
            let mut row = vec![
                format!("{:.9e}", s.t_s),
                format!("{:.6}", s.t_s * wb.frequency_hz),
            ];
            row.extend(tot.iter().map(|v| format!("{v:.9e}")));
            row.extend(
                [tr.force_n.x, tr.force_n.y, tr.force_n.z]
                    .iter()
                    .map(|v| format!("{v:.9e}")),
            );
            row.extend(
                [l.x, l.y, l.z, r.x, r.y, r.z]
                    .iter()
                    .map(|v| format!("{v:.9e}")),
            );
            out.write_record(&row)?;
        }
        out.flush()?;
    }
    let n = series.len() as f64;
    let (mut tr, mut tot) = (Wrench::ZERO, Wrench::ZERO);
    for s in &series {
        let (t, r) = s.sum();
        tr += t;
        tot += t + r;
    }
    let cfg = model.config();
    Ok(Prediction {
        scale: match args.scale {
            ScaleChoice::Fly => "fly",
            ScaleChoice::Robot => "robot",
        },
        frequency_hz: wb.frequency_hz,
        fluid_density_kg_m3: cfg.fluid_density_kg_m3,
        wing_length_m: cfg.planform.length_m,
        rotational: !args.translational_only,
        mean: (tot * (1.0 / n)).to_array(),
        mean_translational: (tr * (1.0 / n)).to_array(),
        provenance,
    })
}

/// Render the averages as text.
pub fn render(p: &Prediction) -> String {
    let mut s = String::new();
    for line in &p.provenance {
        let _ = writeln!(s, "# {line}");
    }
    let _ = writeln!(
        s,
        "scale {} · f = {:.4} Hz · ρ = {} kg/m³ · R = {:.4} m · {}",
        p.scale,
        p.frequency_hz,
        p.fluid_density_kg_m3,
        p.wing_length_m,
        if p.rotational {
            "translational + rotational"
        } else {
            "translational only"
        }
    );
    let _ = writeln!(
        s,
        "wingbeat average, stroke-plane frame, about the midpoint of the wing joints:"
    );
    let names = [
        "Fx (N)",
        "Fy (N)",
        "Fz (N)",
        "Mx (N·m)",
        "My (N·m)",
        "Mz (N·m)",
    ];
    let _ = writeln!(s, "{:<10} {:>14} {:>14}", "", "total", "translational");
    for ((name, total), trans) in names.iter().zip(&p.mean).zip(&p.mean_translational) {
        let _ = writeln!(s, "{name:<10} {total:>14.5e} {trans:>14.5e}");
    }
    s
}

/// Run `robofly predict`.
pub fn run(args: &PredictArgs) -> anyhow::Result<()> {
    let r = resolve(&args.source)?;
    // Refuse bad arguments before `--csv` creates its file.
    setup(args, &r.wingbeat)?;
    let p = match &args.csv {
        Some(path) => {
            let f = std::fs::File::create(path)
                .with_context(|| format!("creating {}", path.display()))?;
            let mut w = std::io::BufWriter::new(f);
            let p = predict(args, &r.wingbeat, r.provenance, Some(&mut w))?;
            w.flush()
                .with_context(|| format!("writing {}", path.display()))?;
            p
        }
        None => predict(args, &r.wingbeat, r.provenance, None)?,
    };
    print!("{}", text(args, &p)?);
    Ok(())
}

/// What `robofly predict` prints of a prediction: the JSON (`--json`) or the table.
pub fn text(args: &PredictArgs, p: &Prediction) -> anyhow::Result<String> {
    Ok(if args.json {
        format!("{}\n", serde_json::to_string_pretty(p)?)
    } else {
        render(p)
    })
}
