//! `robofly sweep`: a maneuver sweep against the built-in simulated rig, over real ROS 2
//! topics (in a private network namespace), recorded as a rosbag2 folder and reported.

use std::path::PathBuf;

use crate::cli::SweepArgs;
use crate::sweep::{SweepConfig, run as run_sweep};
use crate::transport::TransportKind;

/// Run `robofly sweep`.
pub fn run(args: &SweepArgs) -> anyhow::Result<()> {
    let cfg = SweepConfig::load(&args.sweep)?;
    if cfg.transport_kind().map_err(anyhow::Error::msg)? == TransportKind::Ros2
        && !args.host_network
        && !crate::netns::is_isolated()
    {
        // Replaces this process on success.
        crate::netns::reexec_isolated()?;
    }
    let out = match &args.out {
        Some(o) => o.clone(),
        None => {
            let secs = std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map_or(0, |d| d.as_secs());
            PathBuf::from("runs").join(format!("{}-{secs}", cfg.name))
        }
    };
    let o = run_sweep(&cfg, &args.sweep, &out)?;
    println!("{}", std::fs::read_to_string(o.out_dir.join("report.md"))?);
    println!(
        "sweep done: {} conditions, robot {:.4} Hz, {} wrench samples, {} underruns → {}",
        o.results.len(),
        o.robot_frequency_hz,
        o.samples,
        o.underruns,
        o.out_dir.display()
    );
    anyhow::ensure!(
        o.underruns == 0,
        "the rig reported {} look-ahead underrun(s)",
        o.underruns
    );
    Ok(())
}
