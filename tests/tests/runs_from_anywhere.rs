//! `robofly sweep` and `robofly rig` with their default files run from a working directory
//! outside the checkout: the defaults are the copies built into the binary.
//!
//! * `robofly rig` (no `--config`) starts, publishes and stops cleanly.
//! * `robofly sweep` (no sweep file) loads the built-in default sweep, creates its run folder
//!   with the effective `sweep.toml` and `rig.toml` (the built-in rig with the built-in
//!   calibration tables), starts, and ends in order on SIGTERM.
//!
//! The processes are re-executions of this test binary in a role, with their working
//! directory in an empty temporary folder, in a private network namespace with only `lo`.

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const ROLE: &str = "ROBOFLY_ANYWHERE_ROLE";

fn in_dir(dir: &std::path::Path, test: &str, args: &[&str]) -> Command {
    let mut c = Command::new(std::env::current_exe().expect("current exe"));
    c.args(["--exact", test, "--nocapture", "--test-threads=1"])
        .env(ROLE, args.join("\t"))
        .current_dir(dir)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    c
}

#[test]
fn rig_and_sweep_run_outside_the_checkout() {
    const TEST: &str = "rig_and_sweep_run_outside_the_checkout";
    if robofly_tests::role::isolate(ROLE, TEST).is_some() {
        return;
    }
    let cwd = tempfile::tempdir().expect("tempdir");
    assert!(!cwd.path().join("config").exists());
    let rig = in_dir(cwd.path(), TEST, &["rig", "--max-time-s", "0.5"])
        .output()
        .expect("rig");
    let err = String::from_utf8_lossy(&rig.stderr);
    assert!(
        rig.status.success(),
        "robofly rig from {:?}:\n{err}",
        cwd.path()
    );
    assert!(err.contains("robofly rig: node /robofly/rig"), "{err}");

    let out = cwd.path().join("run");
    let mut sweep = in_dir(cwd.path(), TEST, &["sweep", "-q", "--out", "run"])
        .spawn()
        .expect("sweep");
    // The run folder appears once the definition, the rig and the calibrations are loaded.
    let start = Instant::now();
    while !out.join("rig.toml").exists() {
        if let Some(status) = sweep.try_wait().expect("try_wait") {
            let o = sweep.wait_with_output().expect("output");
            panic!(
                "robofly sweep exited with {status} before its run folder:\n{}",
                String::from_utf8_lossy(&o.stderr)
            );
        }
        assert!(start.elapsed() < Duration::from_secs(600), "no run folder");
        std::thread::sleep(Duration::from_millis(100));
    }
    let killed = Command::new("kill")
        .args(["-TERM", &sweep.id().to_string()])
        .status()
        .expect("kill");
    assert!(killed.success());
    let o = sweep.wait_with_output().expect("sweep");
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(
        o.status.code(),
        Some(143),
        "ended in order by SIGTERM:\n{err}"
    );
    let sweep_toml = std::fs::read_to_string(out.join("sweep.toml")).expect("sweep.toml");
    assert!(sweep_toml.contains("name = \"default\""), "{sweep_toml}");
    // The effective rig is the built-in rig with the built-in calibration tables: the plan of
    // the checkout's default sweep.
    let plan = robofly_core::sweep::SweepPlan::load(
        &robofly_tests::repo().join("config/sweeps/default.toml"),
    )
    .expect("the checkout's default sweep");
    assert_eq!(
        std::fs::read_to_string(out.join("rig.toml")).expect("rig.toml"),
        plan.rig.to_toml_string().expect("toml")
    );
}
