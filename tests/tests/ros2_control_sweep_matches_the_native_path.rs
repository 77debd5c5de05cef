//! The ros2_control path end to end: `robofly rig --interface ros2-control` (the simulator
//! behind a joint_trajectory_controller's action, a force_torque_sensor_broadcaster's
//! WrenchStamped and /joint_states) in one process and `robofly sweep --rig ros2-control` in
//! another complete a short sweep — the baseline, one maneuver, the baseline again, two
//! wingbeats each — in real time, every goal accepted and succeeded within the sweep's path
//! and goal tolerances; its results are those of the native (lock-step, in-process) sweep of
//! the same file within the noise of the measurement (docs/real-rig.md says why they are not
//! bit-identical).
//!
//! The test re-executes itself in a private network namespace with only `lo`; the rig and the
//! sweep are further re-executions of this test binary in a role.

use std::collections::BTreeMap;
use std::path::Path;

use robofly_tests::repo;
use robofly_tests::role::finish;

const ROLE: &str = "ROBOFLY_ROS2_CONTROL_ROLE";

fn sweep_file(dir: &Path) -> std::path::PathBuf {
    let rig = repo().join("config/rig/robofly.toml");
    let text = format!(
        "name = \"rc\"\nmaneuvers = [\"fz_up\"]\nfractions = [1.0]\nwingbeats = 2\ndiscard = 1\n\
         blend_s = 1.0\nblend_out_s = 1.0\nrig = {:?}\n\n[ros2_control]\nsettle_s = 0.5\n\
         zero_s = 0.5\npath_tolerance_rad = 0.2\ngoal_tolerance_rad = 0.05\n\
         goal_time_tolerance_s = 2.0\n",
        rig.display().to_string()
    );
    let p = dir.join("rc.toml");
    std::fs::write(&p, text).expect("write sweep");
    p
}

/// results.csv as condition → column → value.
fn results(dir: &Path) -> BTreeMap<String, BTreeMap<String, String>> {
    let text = std::fs::read_to_string(dir.join("results.csv")).expect("results.csv");
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    lines
        .map(|l| {
            let cells: Vec<&str> = l.split(',').collect();
            let row: BTreeMap<String, String> = header
                .iter()
                .zip(&cells)
                .map(|(h, c)| (h.to_string(), c.to_string()))
                .collect();
            (row["condition"].clone(), row)
        })
        .collect()
}

fn num(row: &BTreeMap<String, String>, k: &str) -> f64 {
    row[k]
        .parse()
        .unwrap_or_else(|e| panic!("{k} = {:?}: {e}", row[k]))
}

#[test]
fn ros2_control_sweep_matches_the_native_path() {
    const TEST: &str = "ros2_control_sweep_matches_the_native_path";
    if robofly_tests::role::isolate(ROLE, TEST).is_some() {
        return;
    }
    let tmp = tempfile::tempdir().expect("tempdir");
    let sweep = sweep_file(tmp.path());
    let config = repo().join("config/rig/robofly.toml").display().to_string();
    let rig = robofly_tests::role::spawn_role(
        ROLE,
        TEST,
        &["rig", "--interface", "ros2-control", "--config", &config],
    );
    let ext = tmp.path().join("rc");
    let s = robofly_tests::role::spawn_role(
        ROLE,
        TEST,
        &[
            "sweep",
            &sweep.display().to_string(),
            "--rig",
            "ros2-control",
            "--out",
            &ext.display().to_string(),
        ],
    );
    let err = finish(s, "ros2_control sweep");
    assert!(err.contains("ros2_control rig: clock offset"), "{err}");
    let (out, rig_err) = robofly_tests::role::stop_rig(rig);
    assert!(
        rig_err.contains("/joint_trajectory_controller/follow_joint_trajectory"),
        "{rig_err}"
    );
    // The park goal and one goal per condition, all accepted and succeeded.
    assert!(
        out.contains("goals 4 accepted, 0 rejected, 4 succeeded, 0 aborted, 0 canceled"),
        "{out}"
    );
    let timing: toml::Table = std::fs::read_to_string(ext.join("ros2_control.toml"))
        .expect("ros2_control.toml")
        .parse()
        .expect("toml");
    for k in ["clock_offset_ms", "latency_p50_ms", "latency_max_ms"] {
        let v = timing[k].as_float().unwrap_or(f64::NAN);
        assert!(v.is_finite(), "{k} = {v}");
    }
    // One machine, one clock: what the offset measures is the rig's stamping lag — it stamps
    // the goal's acceptance with its update time, which falls behind the wall clock when its
    // updates run late (measured under a loaded CI build: 2.12 ms with a 3.87 ms round trip).
    // A clock that is not the rig's own would be off by seconds or more.
    let off = timing["clock_offset_ms"].as_float().unwrap_or(f64::NAN);
    let rtt = timing["offset_rtt_ms"].as_float().unwrap_or(f64::NAN);
    assert!(
        off.abs() <= rtt / 2.0 + 20.0,
        "offset {off} ms, rtt {rtt} ms"
    );
    assert_eq!(timing["wrench_gaps"].as_integer(), Some(0), "{timing:?}");

    let native = tmp.path().join("native");
    let args = robofly::cli::SweepArgs {
        quiet: true,
        ..robofly_tests::sweep_args(&sweep, Some(&native))
    };
    robofly::commands::sweep::run(&args).expect("native sweep");
    let (a, b) = (results(&ext), results(&native));
    assert_eq!(
        a.keys().collect::<Vec<_>>(),
        b.keys().collect::<Vec<_>>(),
        "the same conditions"
    );
    for (cond, ra) in &a {
        let rb = &b[cond];
        assert_eq!(ra["excluded"], "", "{cond}: {ra:?}");
        for axis in ["Fx", "Fy", "Fz", "Mx", "My", "Mz"] {
            let (x, y) = (
                num(ra, &format!("robot_{axis}")),
                num(rb, &format!("robot_{axis}")),
            );
            eprintln!(
                "{cond} robot_{axis}: ros2_control {x:e}, native {y:e}, Δ {:e}",
                x - y
            );
            let (x, y) = (
                num(ra, &format!("meas_{axis}")),
                num(rb, &format!("meas_{axis}")),
            );
            eprintln!(
                "{cond} meas_{axis}: ros2_control {x:e}, native {y:e}, Δ {:e}",
                x - y
            );
        }
    }
    // The maneuver's measured F*/M* (baseline removed): within the noise of two
    // realisations of the transducer.
    let m = "fz_up@1.00";
    for axis in ["Fx", "Fy", "Fz", "Mx", "My", "Mz"] {
        let k = format!("meas_{axis}");
        let (x, y) = (num(&a[m], &k), num(&b[m], &k));
        assert!((x - y).abs() <= TOLERANCE_STAR, "{m} {k}: {x:e} vs {y:e}");
    }
    // On the maneuver's own axis the two paths agree to 1 % of the increment.
    let (x, y) = (num(&a[m], "meas_Fz"), num(&b[m], "meas_Fz"));
    assert!(
        (x - y).abs() <= 0.01 * y.abs() && y < -5e-5,
        "{m} meas_Fz: {x:e} vs {y:e}"
    );
}

/// Largest |F*/M* difference| between the two paths for one condition (seed units): two
/// realisations of the transducer's noise and bias walk, a zero taken differently (the rest
/// before each condition against the sweep's zero windows) and real-time against lock-step
/// placement. Measured 2026-12-18 (debug build, loaded 2-core VM), F_z up at full strength:
/// at most 7.4e-7 (M*_y 8.10e-6 against 8.83e-6), 2.2e-7 on F*_z (−7.946e-5 against
/// −7.968e-5, 0.3 %).
const TOLERANCE_STAR: f64 = 2e-6;
