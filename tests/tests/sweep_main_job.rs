//! The main job end to end: a maneuver sweep over ROS 2 (rig node and controller as separate
//! DDS participants, in a private network namespace), recorded and analysed from the recording.
//!
//! On the ideal rig (quasi-steady loads only, ideal actuators and sensor) the measured ΔF*,
//! scaled back to the fly, must reproduce the quasi-steady prediction on the maneuver's axis;
//! the only difference left is the robot wing's planform (r̂₂² 0.35 against the fly's 0.40).

use robofly::sweep::{SweepConfig, SweepPlan, SweepRun};
use robofly::transport::ros2::NetworkConfig;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

#[test]
fn sweep_over_ros2_on_the_ideal_rig_reproduces_the_quasi_steady_prediction() {
    robofly::netns::isolated_test(
        "sweep_over_ros2_on_the_ideal_rig_reproduces_the_quasi_steady_prediction",
        || {
            let tmp = tempfile::tempdir().expect("tempdir");
            let rig = sim_rig::config::RigConfig::ideal_quasi_steady();
            std::fs::write(
                tmp.path().join("rig.toml"),
                rig.to_toml_string().expect("toml"),
            )
            .expect("write rig");
            let cfg = SweepConfig {
                name: "test".into(),
                maneuvers: vec!["fz_up".into(), "mz".into()],
                fractions: vec![0.5],
                wingbeats: 3,
                discard: 1,
                rig: "rig.toml".into(),
                ..SweepConfig::default()
            };
            let sweep_file = tmp.path().join("sweep.toml");
            std::fs::write(&sweep_file, toml::to_string(&cfg).expect("toml")).expect("write sweep");
            let loaded = SweepConfig::load(&sweep_file).expect("load");
            assert_eq!(loaded, cfg);
            let out = tmp.path().join("out");
            let plan = SweepPlan::load(&sweep_file).expect("sweep plan");
            assert_eq!(plan.cfg, cfg);
            let mut run = SweepRun::create(plan, &out).expect("sweep run folder");
            let ex = run.execute(
                NetworkConfig::from_env().expect("network config"),
                &Arc::new(AtomicBool::new(false)),
            );
            let o = run.finish(ex).expect("sweep");

            assert_eq!(o.error, None);
            assert!(!o.interrupted);
            assert_eq!(o.underruns, 0);
            assert!(!o.disturbances.any(), "{:?}", o.disturbances);
            assert!(o.is_clean());
            assert_eq!(o.results.len(), 3, "global + 2 maneuvers");
            // Forces differ by the planforms only; moments also by the joint spacing relative
            // to the wing length (fly: 1.0 mm on a 3.0 mm wing, robot: 0.11 m on 0.23 m).
            for r in o.results.iter().filter(|r| r.maneuver.is_some()) {
                let ax = r.axis.expect("axis");
                let tol = if ax < 3 { 0.05 } else { 0.15 };
                let (meas, qs) = (r.measured_star[ax], r.predicted_star[ax]);
                assert!(
                    meas.signum() == qs.signum() && ((meas - qs) / qs).abs() < tol,
                    "{}: measured {meas:e} against QS {qs:e}",
                    r.name
                );
            }
            // F_z up on the ideal rig: symmetric kinematics give no lateral force, roll or yaw —
            // up to the quantisation of the commands (stepper steps, servo pulses), which the
            // two wings see with opposite signs.
            let fz = &o.results[1];
            assert_eq!(fz.maneuver.as_deref(), Some("fz_up"));
            let on_axis = fz.measured_star[2].abs();
            for k in [1, 3, 5] {
                assert!(
                    fz.measured_star[k].abs() < 1e-4 * on_axis,
                    "component {k}: {:e}",
                    fz.measured_star[k]
                );
            }
            // Report files and the rosbag2 folder.
            for f in [
                "report.md",
                "results.csv",
                "results.json",
                "fz_up.svg",
                "mz.svg",
                "bag/metadata.yaml",
            ] {
                assert!(out.join(f).is_file(), "{f} missing");
            }
            let report = std::fs::read_to_string(out.join("report.md")).expect("report");
            assert!(report.contains("## fz_up") && report.contains("## mz"));
            // The truth decomposition: every condition's replay equals its recording bit for
            // bit, and on the ideal rig the quasi-steady term is the whole measurement.
            let dec =
                std::fs::read_to_string(out.join("decomposition.csv")).expect("decomposition");
            let mut rows = 0;
            for line in dec.lines().skip(1) {
                let f: Vec<&str> = line.split(',').collect();
                assert_eq!(f.len(), 10, "{line}");
                assert_eq!(f[9], "true", "replay differs: {line}");
                let v: Vec<f64> = f[2..9].iter().map(|x| x.parse().expect("number")).collect();
                for (k, term) in v[1..6].iter().enumerate() {
                    assert_eq!(*term, 0.0, "term {} of an ideal rig: {line}", k + 1);
                }
                let r = o
                    .results
                    .iter()
                    .find(|r| r.name == f[0])
                    .expect("condition");
                let comp = ["Fx*", "Fy*", "Fz*", "Mx*", "My*", "Mz*"]
                    .iter()
                    .position(|c| *c == f[1])
                    .expect("component");
                let meas = r.measured_star[comp];
                // What the ideal transducer adds is its sampling of the 1 kHz steps (the
                // sample instants against the step ends): < 1e-3 of the condition's largest
                // increment.
                let scale = r.measured_star.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
                assert!(
                    (v[0] - meas).abs() <= 1e-3 * scale,
                    "QS term {} against measured {meas:e} (largest {scale:e}): {line}",
                    v[0]
                );
                rows += 1;
            }
            assert_eq!(rows, 3 * 6);
            // Every sensor sample of every condition's window was in the recording (the
            // analysis refuses gaps); the count covers all three conditions.
            assert!(o.samples > 3 * 3 * 3000, "{} samples", o.samples);
        },
    );
}
