//! A controller checks the rig it drives: `robofly rig` publishes its description (rig file
//! with its servo calibration tables, motor map, sensor frame; latched), and `robofly sweep
//! --external-rig` compares it with its own rig file before anything moves.
//!
//! * A rig started without the sweep's servo calibration is refused, the differing keys
//!   named, exit status non-zero, no run.
//! * With `--adopt-rig` the same sweep runs with the rig's configuration: the run folder
//!   keeps the rig's description and its rig file, and the results equal an in-process sweep
//!   of the rig's configuration byte for byte.
//!
//! Rig and sweeps are separate processes (re-executions of this test binary in a role) in a
//! private network namespace with only `lo`.

use std::path::Path;
use std::process::Child;

use robofly_tests::repo;
use robofly_tests::role::{finish, short_sweep};

const ROLE: &str = "ROBOFLY_RIG_CHECK_ROLE";

fn spawn_role(test: &str, args: &[&str]) -> Child {
    robofly_tests::role::spawn_role(ROLE, test, args)
}

fn in_process_sweep(sweep: &Path, out: &Path) {
    let args = robofly::cli::SweepArgs {
        quiet: true,
        ..robofly_tests::sweep_args(sweep, Some(out))
    };
    robofly::commands::sweep::run(&args).expect("in-process sweep");
}

#[test]
fn a_rig_without_the_sweeps_calibration_is_refused_or_adopted() {
    const TEST: &str = "a_rig_without_the_sweeps_calibration_is_refused_or_adopted";
    if robofly_tests::role::isolate(ROLE, TEST).is_some() {
        return;
    }
    let tmp = tempfile::tempdir().expect("tempdir");
    // The rig's own configuration (no servo_calibration key) and the sweep with the lab's
    // calibration tables.
    let plain = short_sweep(tmp.path(), "plain", &["fz_up"], 1.0);
    let calibrated = tmp.path().join("calibrated.toml");
    let cal = |w: &str| {
        repo()
            .join(format!("config/rig/servo_calibration_{w}.toml"))
            .display()
            .to_string()
    };
    std::fs::write(
        &calibrated,
        std::fs::read_to_string(&plain)
            .expect("sweep")
            .replace("\"plain\"", "\"calibrated\"")
            + &format!(
                "servo_calibration = [{:?}, {:?}]\n",
                cal("left"),
                cal("right")
            ),
    )
    .expect("write sweep");
    in_process_sweep(&plain, &tmp.path().join("in"));

    let config = repo().join("config/rig/robofly.toml").display().to_string();
    let rig = spawn_role(TEST, &["rig", "--lock-step", "--config", &config]);
    let refused_dir = tmp.path().join("refused");
    let refused = spawn_role(
        TEST,
        &[
            "sweep",
            &calibrated.display().to_string(),
            "--external-rig",
            "-q",
            "--rig-check-timeout-s",
            "60",
            "--out",
            &refused_dir.display().to_string(),
        ],
    )
    .wait_with_output()
    .expect("wait");
    let err = String::from_utf8_lossy(&refused.stderr);
    assert!(!refused.status.success(), "a mismatch must fail:\n{err}");
    assert!(
        err.contains("is not the one of") && err.contains("calibration.left."),
        "the refusal names the differing keys:\n{err}"
    );
    assert!(
        err.lines()
            .filter(|l| l.trim_start().starts_with("calibration."))
            .count()
            > 0,
        "{err}"
    );
    assert!(!refused_dir.exists(), "nothing ran: no run folder");

    let adopted = tmp.path().join("adopted");
    let s = spawn_role(
        TEST,
        &[
            "sweep",
            &calibrated.display().to_string(),
            "--external-rig",
            "--adopt-rig",
            "-q",
            "--rig-check-timeout-s",
            "60",
            "--out",
            &adopted.display().to_string(),
        ],
    );
    let err = finish(s, "adopting sweep");
    assert!(err.contains("--adopt-rig: running with the rig's"), "{err}");
    let (_, rig_err) = robofly_tests::role::stop_rig(rig);
    assert!(rig_err.contains("/robofly/rig/description"), "{rig_err}");
    let d = std::fs::read_to_string(adopted.join("rig_description.toml")).expect("kept");
    let d = robofly_core::description::RigDescription::from_toml(&d, "rig_description.toml")
        .expect("a description");
    assert_eq!(
        std::fs::read_to_string(adopted.join("rig.toml")).expect("rig.toml"),
        d.rig,
        "the run folder's rig file is the rig's"
    );
    let results = |dir: &Path| std::fs::read_to_string(dir.join("results.csv")).expect("csv");
    assert_eq!(
        results(&adopted),
        results(&tmp.path().join("in")),
        "adopting gives the results of the rig's configuration"
    );
}
