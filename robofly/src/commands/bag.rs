//! `robofly bag info|repair`: what a rosbag2 folder holds and whether it is complete; recovery
//! of a bag whose writer died.

use anyhow::Context as _;

use crate::cli::{BagArgs, BagCommand};
use robofly_io::record;

/// Run `robofly bag …`.
pub fn run(args: &BagArgs) -> anyhow::Result<()> {
    match &args.command {
        BagCommand::Info(a) => {
            // `--check` reads every chunk and verifies every checksum; without it the
            // summaries are enough.
            let status = if a.check {
                record::verify_bag(&a.bag)
            } else {
                record::inspect_bag(&a.bag)
            }
            .with_context(|| format!("reading {}", a.bag.display()))?;
            print!("{status}");
            if a.check && !status.is_complete() {
                let damage: Vec<String> = status.files.iter().flat_map(|f| f.damage()).collect();
                if damage.is_empty() {
                    anyhow::bail!("{} is not complete", a.bag.display());
                }
                anyhow::bail!(
                    "{} is damaged: {}; `robofly bag repair {}` drops the damaged part",
                    a.bag.display(),
                    damage.join("; "),
                    a.bag.display()
                );
            }
            Ok(())
        }
        BagCommand::Repair(a) => {
            let report = record::repair_bag(&a.bag)
                .with_context(|| format!("repairing {}", a.bag.display()))?;
            print!("{report}");
            Ok(())
        }
    }
}
