//! What does not cancel in the baseline difference, taken out by the analysis of a sweep run
//! over ROS 2 (rig and controller as separate participants, in a private network namespace
//! with only `lo`), recorded and analysed from the recording.
//!
//! 1. **Static load of the wings.** Heavy wings (10× the acrylic plate's density) in a tank
//!    of next to no fluid (10⁻⁶ of the oil's density): no aerodynamic load to speak of, only
//!    weight and wing inertia. With
//!    `static_load = "model"` every increment ΔF, ΔM is zero up to the inertia of the wings over
//!    a window whose motion is not exactly periodic (estimated here from the recorded joint
//!    states: the change of the wings' momentum across the window over its length); with
//!    `static_load = "none"` the pose-dependent moment of the weight is left in, and ΔM_y is
//!    clearly not zero.
//! 2. **Sensor drift.** The same sweep on a rig whose transducer drifts linearly in rig time,
//!    and on the same rig without the drift: with the baseline repeated around each block the
//!    corrected increments equal the drift-free run's within the ADC's resolution, while the
//!    uncorrected ones are off by the drift between the condition and the first baseline.

// 6-axis loops over several arrays read clearer with indices.
#![allow(clippy::needless_range_loop)]

use robofly_core::analysis::ConditionResult;
use robofly_core::sweep::config::SweepConfig;
use robofly_core::sweep::{SweepOutcome, SweepPlan, SweepRun};
use robofly_io::transport::ros2::NetworkConfig;
use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

/// Run a sweep `cfg` on rig `rig` in `dir` (over ROS 2; the caller is in a private namespace).
fn run_sweep(dir: &Path, rig: &sim_rig::config::RigConfig, cfg: &SweepConfig) -> SweepOutcome {
    std::fs::create_dir_all(dir).expect("dir");
    std::fs::write(dir.join("rig.toml"), rig.to_toml_string().expect("toml")).expect("rig");
    let sweep_file = dir.join("sweep.toml");
    std::fs::write(&sweep_file, toml::to_string(cfg).expect("toml")).expect("sweep");
    let plan = SweepPlan::load(&sweep_file).expect("plan");
    let mut run = SweepRun::create(plan, &dir.join("out")).expect("run folder");
    let ex = run.execute(
        NetworkConfig::from_env().expect("network config"),
        &Arc::new(AtomicBool::new(false)),
    );
    let o = run.finish(ex).expect("sweep");
    assert!(o.is_clean(), "{:?} {:?}", o.error, o.disturbances);
    o
}

/// The robot-scale increments (stroke-plane frame, N and N·m) of each result against the
/// first baseline.
fn robot_increments(results: &[ConditionResult]) -> Vec<[f64; 6]> {
    let base = results[0].robot_mean;
    results
        .iter()
        .map(|r| std::array::from_fn(|i| r.robot_mean[i] - base[i]))
        .collect()
}

/// Linear and angular momentum of both wings (stroke-plane frame, about the rig origin) at
/// the joint angles and rates `q`, `dq` ([`robofly_io::wire::JOINT_NAMES`] order).
fn momentum(rig: &sim_rig::config::RigConfig, q: &[f64], dq: &[f64]) -> [f64; 6] {
    use kinematics::frames::wing_pose;
    use kinematics::wingbeat::{PerAngle, Wing};
    let statics = rig_model_static(rig);
    let m = statics.wing_mass();
    let g = rig_model::geometry::RigGeometry::new(rig);
    let to_stroke = g.stroke_to_rig.transpose();
    let mut out = [0.0; 6];
    for (w, o) in [(Wing::Left, 0), (Wing::Right, 3)] {
        let state = PerAngle {
            stroke: [q[o], dq[o], 0.0, 0.0, 0.0],
            deviation: [q[o + 1], dq[o + 1], 0.0, 0.0, 0.0],
            rotation: [q[o + 2], dq[o + 2], 0.0, 0.0, 0.0],
        };
        let pose = wing_pose(w, &state);
        let r_c = pose.rotation * m.centroid_m;
        let p = pose.angular_velocity.cross(&r_c) * m.mass_kg;
        let l_joint = pose.rotation * (m.inertia_joint * pose.angular_velocity_wing());
        let joint = to_stroke * g.body.joint_body_m(w);
        let l = l_joint + joint.cross(&p);
        for i in 0..3 {
            out[i] += p[i];
            out[3 + i] += l[i];
        }
    }
    out
}

fn rig_model_static(rig: &sim_rig::config::RigConfig) -> rig_model::StaticLoad {
    rig_model::StaticLoad::new(rig).expect("static load model")
}

/// The mean inertial load of the wings over each result's averaging window, from the
/// recorded joint states: −(momentum at the last sample − momentum a step before the first)
/// / window length.
fn inertia_over_windows(
    bag: &Path,
    rig: &sim_rig::config::RigConfig,
    results: &[ConditionResult],
    windows: &[(i64, i64)],
) -> Vec<[f64; 6]> {
    let reader = robofly_io::record::BagReader::open(bag).expect("bag");
    let mut js: Vec<(i64, Vec<f64>, Vec<f64>)> = Vec::new();
    for m in reader.messages() {
        let m = m.expect("message");
        if m.topic() == robofly_io::topics::JOINT_STATE_BATCH {
            for s in robofly_core::analysis::tracking::joint_samples(&m).expect("joint states") {
                js.push((s.t_ns, s.position.to_vec(), s.velocity.to_vec()));
            }
        }
    }
    js.sort_by_key(|s| s.0);
    let at = |k: usize| momentum(rig, &js[k].1, &js[k].2);
    results
        .iter()
        .zip(windows)
        .map(|(_, &(from, to))| {
            // The step before the window's first sample, and its last sample.
            let first = js.partition_point(|s| s.0 < from);
            let last = js.partition_point(|s| s.0 < to) - 1;
            let (a, b) = (at(first - 1), at(last));
            let len = (js[last].0 - js[first - 1].0) as f64 * 1e-9;
            std::array::from_fn(|i| -(b[i] - a[i]) / len)
        })
        .collect()
}

fn windows_of(out: &Path) -> Vec<(i64, i64)> {
    robofly_core::sweep::complete_conditions(&out.join("bag"))
        .expect("records")
        .values()
        .map(|r| r.window_ns)
        .collect()
}

#[test]
fn heavy_wings_without_fluid_give_zero_increments_once_their_weight_is_subtracted() {
    robofly_tests::netns::isolated_test(
        "heavy_wings_without_fluid_give_zero_increments_once_their_weight_is_subtracted",
        || {
            let tmp = tempfile::tempdir().expect("tempdir");
            let mut rig = sim_rig::config::RigConfig::default();
            // Next to no fluid (10⁻⁶ of the oil's density; the scaling refuses zero): every
            // fluid load scales with it and is below 10⁻⁶ N.
            rig.fluid.density_kg_m3 = 1e-3;
            rig.wing.density_kg_m3 *= 10.0;
            rig.sensor = sim_rig::sensor::SensorConfig::ideal();
            let cfg = SweepConfig {
                name: "static".into(),
                maneuvers: vec!["my_up".into(), "my_down".into(), "fz_up".into()],
                fractions: vec![1.0],
                wingbeats: 4,
                discard: 2,
                rig: "rig.toml".into(),
                ..SweepConfig::default()
            };
            assert_eq!(cfg.static_load, "model", "the default");
            let o = run_sweep(tmp.path(), &rig, &cfg);
            let out = tmp.path().join("out");
            assert_eq!(
                o.results.len(),
                5,
                "global, 3 maneuvers, the closing baseline"
            );
            let windows = windows_of(&out);
            let inertia = inertia_over_windows(&o.bag_dir, &rig, &o.results, &windows);
            let model = robot_increments(&o.results);

            // The same recording analysed with the static load left in.
            let mut plan = SweepPlan::load_run_dir(&out).expect("plan");
            plan.cfg.static_load = "none".into();
            let complete: Vec<_> = robofly_core::sweep::complete_conditions(&o.bag_dir)
                .expect("records")
                .into_iter()
                .collect();
            let by_file = robofly_core::analysis::read_samples_by_file(
                &o.bag_dir,
                robofly_io::topics::WRENCH_BATCH,
            )
            .expect("samples");
            let none = robofly_core::sweep::analyse(
                &plan,
                &complete,
                &by_file,
                &[],
                &robofly_core::analysis::static_load::PoseRecord::default(),
            )
            .expect("analysis");
            assert!(none.iter().all(|r| r.corrections.static_load == "none"));
            let left_in = robot_increments(&none);

            for (k, r) in o.results.iter().enumerate() {
                assert_eq!(r.corrections.static_load, "model");
                assert_eq!(r.corrections.tare_ns, None, "a sweep never tares");
                assert!(
                    r.corrections.tare_reported,
                    "the rig reports its tare state"
                );
                assert!(r.excluded.is_none(), "{}: {:?}", r.name, r.excluded);
                let di: [f64; 6] = std::array::from_fn(|i| inertia[k][i] - inertia[0][i]);
                eprintln!(
                    "{:>12}: ΔF,ΔM model {:+.3e} {:+.3e} {:+.3e} N {:+.3e} {:+.3e} {:+.3e} N·m; \
                     inertia estimate {:+.3e} {:+.3e} {:+.3e} N {:+.3e} {:+.3e} {:+.3e} N·m; \
                     none: ΔM_y {:+.4e} N·m, static ΔM_y {:+.4e} N·m",
                    r.name,
                    model[k][0],
                    model[k][1],
                    model[k][2],
                    model[k][3],
                    model[k][4],
                    model[k][5],
                    di[0],
                    di[1],
                    di[2],
                    di[3],
                    di[4],
                    di[5],
                    left_in[k][4],
                    r.corrections.static_robot[4] - o.results[0].corrections.static_robot[4],
                );
                for i in 0..6 {
                    // What is left is the wings' inertia over a not exactly periodic window
                    // (measured: up to 1.1·10⁻³ N and 1.5·10⁻⁴ N·m), as the change of their
                    // momentum tells it up to the 1 ms discretisation of the inertial load
                    // (measured: 2.2·10⁻⁴ N, 3·10⁻⁵ N·m).
                    let (bound, tol) = if i < 3 { (3e-3, 5e-4) } else { (5e-4, 1e-4) };
                    assert!(
                        model[k][i].abs() < bound,
                        "{} axis {i}: {:e}",
                        r.name,
                        model[k][i]
                    );
                    assert!(
                        (model[k][i] - di[i]).abs() < tol,
                        "{} axis {i}: {:e} against inertia {:e}",
                        r.name,
                        model[k][i],
                        di[i]
                    );
                    // The static load's part is what separates the two analyses.
                    let st =
                        r.corrections.static_robot[i] - o.results[0].corrections.static_robot[i];
                    assert!(
                        (left_in[k][i] - model[k][i] - st).abs() < 1e-9,
                        "{} axis {i}",
                        r.name
                    );
                }
            }
            // Left in, the weight's pitch moment does not cancel (measured: −0.153, +0.163,
            // −0.094 N·m).
            for k in 1..4 {
                assert!(
                    left_in[k][4].abs() > 0.05,
                    "{}: ΔM_y {:e} with the static load left in",
                    o.results[k].name,
                    left_in[k][4]
                );
            }
            let report = std::fs::read_to_string(out.join("report.md")).expect("report");
            assert!(report.contains("static_load = \"model\""), "{report}");
            let csv = std::fs::read_to_string(out.join("results.csv")).expect("csv");
            assert!(csv.lines().next().expect("header").contains("static_My"));
        },
    );
}

#[test]
fn a_linear_sensor_drift_is_removed_between_baseline_repeats() {
    robofly_tests::netns::isolated_test(
        "a_linear_sensor_drift_is_removed_between_baseline_repeats",
        || {
            let tmp = tempfile::tempdir().expect("tempdir");
            // The default rig, its transducer's temperature drift off (the random walk and
            // noise stay: the two runs draw the same).
            let mut steady = sim_rig::config::RigConfig::default();
            steady.sensor.bias.temperature_coeff_per_k = [0.0; 6];
            let rate = [4e-3, -2e-3, 6e-3, 4e-4, -3e-4, 2e-4];
            let mut drifting = steady.clone();
            drifting
                .sensor
                .faults
                .push(sim_rig::sensor::Fault::DriftingBias {
                    start_s: 0.0,
                    end_s: 1e6,
                    rate_per_s: rate,
                });
            let cfg = SweepConfig {
                name: "drift".into(),
                maneuvers: vec!["fz_up".into(), "my_up".into()],
                fractions: vec![1.0],
                wingbeats: 3,
                discard: 1,
                drift_block: 1,
                // The baseline repeats alone: the zeros at rest would take the sensor's drift
                // out before them (analysis::zero, its own tests).
                tare_s: 0.0,
                rig: "rig.toml".into(),
                ..SweepConfig::default()
            };
            let a = run_sweep(&tmp.path().join("steady"), &steady, &cfg);
            let b = run_sweep(&tmp.path().join("drifting"), &drifting, &cfg);
            let names: Vec<&str> = b.results.iter().map(|r| r.name.as_str()).collect();
            assert_eq!(
                names,
                ["global", "fz_up@1.00", "global#1", "my_up@1.00", "global#2"]
            );

            // The drift the sensor was given, in the results' frame (stroke plane, about the
            // joints' midpoint), per second.
            let frame = robofly_core::analysis::SensorToStroke::from_geometry(
                &rig_model::geometry::RigGeometry::new(&drifting),
            );
            let per_s = frame.apply(&rate).to_array();
            let plan = SweepPlan::load_run_dir(&b.out_dir).expect("plan");
            let scales = kinematics::nondim::NondimScales::fly(plan.fly_frequency_hz);
            let (fr, mr) = (plan.pair.force_ratio(), plan.pair.moment_ratio());
            // The sensor's drift over `dt` seconds as a part of ΔF*, ΔM*.
            let drift_star = |dt: f64| {
                let l = frame.apply(&rate.map(|v| v * dt));
                scales.star6(&kinematics::wrench::Wrench {
                    force_n: l.force_n / fr,
                    moment_nm: l.moment_nm / mr,
                })
            };
            let t0 = b.results[0].corrections.window_mid_s;
            for (ra, rb) in a.results.iter().zip(&b.results) {
                assert!(rb.excluded.is_none(), "{}: {:?}", rb.name, rb.excluded);
                let dt = rb.corrections.window_mid_s - t0;
                let expected = drift_star(dt);
                let unc_a: [f64; 6] =
                    std::array::from_fn(|i| ra.measured_star[i] + ra.corrections.drift_star[i]);
                let unc_b: [f64; 6] =
                    std::array::from_fn(|i| rb.measured_star[i] + rb.corrections.drift_star[i]);
                eprintln!(
                    "{:>11} (t = {:.1} s): corrected B − A {:?}; uncorrected B − A {:?}; \
                     expected {:?}",
                    rb.name,
                    rb.corrections.window_mid_s,
                    std::array::from_fn::<f64, 6, _>(|i| rb.measured_star[i] - ra.measured_star[i]),
                    std::array::from_fn::<f64, 6, _>(|i| unc_b[i] - unc_a[i]),
                    expected
                );
                // Forces against the largest force component of the drift, moments likewise.
                let d100 = drift_star(100.0);
                for i in 0..6 {
                    let group = if i < 3 { 0..3 } else { 3..6 };
                    let scale = d100[group].iter().fold(0.0f64, |m, v| m.max(v.abs()));
                    // Uncorrected: off by the drift since the first baseline.
                    assert!(
                        ((unc_b[i] - unc_a[i]) - expected[i]).abs() < 2e-3 * scale,
                        "{} axis {i}: uncorrected B − A {:e} against {:e}",
                        rb.name,
                        unc_b[i] - unc_a[i],
                        expected[i]
                    );
                    // Corrected: the drift-free run's numbers.
                    assert!(
                        (rb.measured_star[i] - ra.measured_star[i]).abs() < 2e-3 * scale,
                        "{} axis {i}: corrected {:e} against the drift-free {:e}",
                        rb.name,
                        rb.measured_star[i],
                        ra.measured_star[i]
                    );
                }
            }
            // Each block's drift, as the results show it.
            for k in [2, 4] {
                let (ra, rb) = (&a.results[k], &b.results[k]);
                let span = rb.corrections.window_mid_s - b.results[k - 2].corrections.window_mid_s;
                let (da, db) = (
                    ra.corrections.block_drift_robot.expect("block drift"),
                    rb.corrections.block_drift_robot.expect("block drift"),
                );
                eprintln!(
                    "block {}: drift B − A {:?} against {:?}",
                    k / 2,
                    std::array::from_fn::<f64, 6, _>(|i| db[i] - da[i]),
                    per_s.map(|v| v * span)
                );
                for i in 0..6 {
                    let want = per_s[i] * span;
                    // Within the ADC's resolution averaged over a window (measured: 8·10⁻⁵ N,
                    // 3·10⁻⁵ N·m: the force's, 0.35 m from the joints).
                    let tol = if i < 3 { 3e-4 } else { 1e-4 };
                    assert!(
                        ((db[i] - da[i]) - want).abs() < tol,
                        "block {} axis {i}: {:e} against {want:e}",
                        k / 2,
                        db[i] - da[i]
                    );
                }
            }
            let report = std::fs::read_to_string(b.out_dir.join("report.md")).expect("report");
            assert!(
                report.contains("## Sensor drift between baseline repeats"),
                "{report}"
            );
            assert!(report.contains("| 2 | global#1 | global#2 |"), "{report}");
        },
    );
}
