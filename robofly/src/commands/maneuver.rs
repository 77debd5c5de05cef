//! `robofly maneuver`: write a maneuver wingbeat — coefficients (TOML/JSON) or sampled angles
//! (CSV).

use crate::cli::{ManeuverArgs, WingbeatFormat};
use crate::commands::common::{resolve, write_output};
use crate::wingbeat_io::{WingbeatFile, to_json, to_toml, write_samples_csv};

/// Render a wingbeat with provenance in the requested format.
pub fn render(
    file: &WingbeatFile,
    format: WingbeatFormat,
    samples: usize,
) -> anyhow::Result<String> {
    Ok(match format {
        WingbeatFormat::Toml => to_toml(file),
        WingbeatFormat::Json => to_json(file),
        WingbeatFormat::Csv => {
            anyhow::ensure!(
                (2..=crate::cli::MAX_SAMPLES).contains(&samples),
                "--samples {samples}: use 2..={} samples per wingbeat",
                crate::cli::MAX_SAMPLES
            );
            let mut buf = Vec::new();
            for line in &file.provenance {
                buf.extend_from_slice(format!("# {line}\n").as_bytes());
            }
            write_samples_csv(&file.wingbeat, samples, &mut buf)?;
            String::from_utf8(buf)?
        }
    })
}

/// Run `robofly maneuver`.
pub fn run(args: &ManeuverArgs) -> anyhow::Result<()> {
    let r = resolve(&args.source)?;
    for line in &r.provenance {
        tracing::info!("{line}");
    }
    let file = WingbeatFile::new(r.wingbeat, r.provenance);
    write_output(
        args.output.as_deref(),
        &render(&file, args.format, args.samples)?,
    )
}
