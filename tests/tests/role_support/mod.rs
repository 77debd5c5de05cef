//! Shared by the tests that run robofly as separate processes: the repository root, a short
//! sweep file, and the role entry point (the test binary re-executed as `robofly ARGS…`).

#![allow(dead_code)] // each test file uses a part

use clap::Parser as _;
use std::path::{Path, PathBuf};

/// The repository root.
pub fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// A short sweep `dir/<name>.toml` on the default rig: the baseline, `maneuvers` at
/// `fraction` and the baseline again, 3 wingbeats each (the first discarded).
pub fn short_sweep(dir: &Path, name: &str, maneuvers: &[&str], fraction: f64) -> PathBuf {
    let rig = repo().join("config/rig/robofly.toml");
    let text = format!(
        "name = {name:?}\nmaneuvers = {maneuvers:?}\nfractions = [{fraction:?}]\nwingbeats = 3\n\
         discard = 1\nblend_s = 1.0\nblend_out_s = 1.0\nrig = {:?}\n",
        rig.display().to_string()
    );
    let p = dir.join(format!("{name}.toml"));
    std::fs::write(&p, text).expect("write sweep");
    p
}

/// Runs `robofly ARGS…` (tab-separated, a trailing tab ignored) in this process, as `main`
/// would, and exits with its code.
pub fn run_role(args: &str) -> ! {
    let args = args.strip_suffix('\t').unwrap_or(args);
    let argv = std::iter::once("robofly").chain(args.split('\t'));
    let cli = robofly::cli::Cli::parse_from(argv);
    exit_as_robofly(robofly::commands::run(cli.command))
}

/// Exit as `robofly` does with `result`: 0, or the error on stderr and its exit code.
pub fn exit_as_robofly(result: anyhow::Result<()>) -> ! {
    let code = match result {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("error: {e:#}");
            e.downcast_ref::<robofly::commands::sweep::SweepFailure>()
                .map_or(1, |f| i32::from(f.exit_code()))
        }
    };
    std::process::exit(code);
}
