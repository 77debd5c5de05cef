//! Tracking error and periodicity of the executed motion, from the recording alone.
//!
//! A short sweep (global wingbeat and F_z up) over ROS 2 against the default simulated rig
//! (`config/rig/robofly.toml` with its servo calibration tables), rig node and controller as
//! separate DDS participants in a private network namespace; then the same sweep on the same
//! rig with a stepper that misses 128 microsteps (one slip: 7.2° of stroke) of the right wing
//! inside every averaging window. The analysis compares the recorded joint states with the
//! recorded setpoints and the window's end state with its start state:
//!
//! * clean rig: the stroke follows within a degree, the servos lag η by several degrees (8 Hz
//!   bandwidth, 50 Hz frames), and the executed motion repeats over whole wingbeats — the
//!   momentum left over (plate + added mass) biases the increment by a small fraction of it;
//! * faulted rig: the right stroke carries the 7.2° offset from the fault on, the left wing is
//!   untouched, and the window no longer closes — a residual momentum far above the clean one.

use robofly_core::analysis::ConditionResult;
use robofly_core::analysis::tracking::Tracking;
use robofly_core::sweep::config::SweepConfig;
use robofly_core::sweep::{SweepOutcome, SweepPlan, SweepRun};
use robofly_io::transport::ros2::NetworkConfig;
use sim_rig::config::RigConfig;
use sim_rig::faults::ActuatorFault;
use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

/// Microsteps the right stroke driver misses (a quarter of an electrical period of the
/// default stepper: 32 of 6400 per turn) and the stroke angle they leave the wing behind (°).
/// The fault shifts the stepper's field at once; 128 (a whole electrical period) would be the
/// same field and would not move the wing at all.
const LOST_STEPS: i64 = 32;
const LOST_DEG: f64 = 32.0 * 360.0 / 6400.0;
/// Sim time of the fault in each segment (s): inside the window `[blend + T, blend + 3T)`.
const FAULT_AT_S: f64 = 9.0;

fn default_rig() -> RigConfig {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../config/rig");
    let file = dir.join("robofly.toml");
    let text = std::fs::read_to_string(&file).expect("rig file");
    let mut rig = RigConfig::from_toml_str(&text, &file.display().to_string()).expect("rig");
    for (wing, name) in kinematics::wingbeat::Wing::BOTH.into_iter().zip([
        "servo_calibration_left.toml",
        "servo_calibration_right.toml",
    ]) {
        let p = dir.join(name);
        let t = std::fs::read_to_string(&p).expect("calibration");
        rig.load_calibration(wing, &t, &p.display().to_string())
            .expect("calibration table");
    }
    rig
}

fn sweep(rig: RigConfig, out: &Path) -> SweepOutcome {
    let cfg = SweepConfig {
        name: "tracking".into(),
        maneuvers: vec!["fz_up".into()],
        fractions: vec![0.5],
        wingbeats: 3,
        discard: 1,
        blend_s: 2.0,
        blend_out_s: 1.0,
        // The baseline and the maneuver: no closing baseline repeat (drift is not this
        // test's subject).
        drift_block: 0,
        // No rest for the zero before the baseline: the fault times below count from the
        // segment's start through the blend.
        tare_s: 0.0,
        ..SweepConfig::default()
    };
    let plan = SweepPlan::from_parts(cfg, rig, "tracking test".into()).expect("plan");
    let mut run = SweepRun::create(plan, out).expect("run folder");
    let ex = run.execute(
        NetworkConfig::from_env().expect("network config"),
        &Arc::new(AtomicBool::new(false)),
    );
    let o = run.finish(ex).expect("sweep");
    assert!(o.is_clean(), "{:?} {:?}", o.error, o.disturbances);
    assert_eq!(o.results.len(), 2);
    o
}

fn tracking(r: &ConditionResult) -> &Tracking {
    r.tracking.as_ref().expect("tracking")
}

#[test]
fn tracking_error_and_residual_momentum_on_the_default_rig_and_with_lost_steps() {
    robofly_tests::netns::isolated_test(
        "tracking_error_and_residual_momentum_on_the_default_rig_and_with_lost_steps",
        || {
            let tmp = tempfile::tempdir().expect("tempdir");
            let clean = sweep(default_rig(), &tmp.path().join("clean"));
            let mut faulted_rig = default_rig();
            faulted_rig.faults.push(ActuatorFault::LostSteps {
                at_s: FAULT_AT_S,
                wing: kinematics::wingbeat::Wing::Right,
                steps: LOST_STEPS,
            });
            let faulted = sweep(faulted_rig, &tmp.path().join("faulted"));
            let report = std::fs::read_to_string(tmp.path().join("clean/report.md")).expect("md");
            eprintln!("{report}");
            assert!(report.contains("## Tracking and periodicity"));
            let csv = std::fs::read_to_string(tmp.path().join("clean/results.csv")).expect("csv");
            let header: Vec<&str> = csv.lines().next().expect("header").split(',').collect();
            for c in [
                "tracking_rms_deg",
                "tracking_peak_deg",
                "resid_Fz",
                "period_angle_deg",
            ] {
                assert!(header.contains(&c), "{c} missing from {header:?}");
            }
            for line in csv.lines().skip(1) {
                assert_eq!(line.split(',').count(), header.len(), "{line}");
            }

            // Clean rig: every state of each window compared; the stepper follows the stroke
            // within a few tenths of a degree, the servos lag θ by ≈ 2° and η by ≈ 10° at the
            // peak (8 Hz bandwidth, 50 Hz frames).
            for r in &clean.results {
                let t = tracking(r);
                assert_eq!((t.samples, t.missing), (r.window.samples, 0), "{}", r.name);
                let [s_rms, d_rms, e_rms] = t.rms_per_angle_deg();
                let [s_pk, d_pk, e_pk] = t.peak_per_angle_deg();
                let all = [s_rms, d_rms, e_rms, s_pk, d_pk, e_pk];
                assert!(all.iter().all(|v| v.is_finite() && *v > 0.0), "{all:?}");
                assert!(
                    s_rms < 0.3 && s_pk < 0.6,
                    "{}: stroke {s_rms}° RMS, {s_pk}° peak",
                    r.name
                );
                assert!(d_pk < 3.0, "{}: deviation peak {d_pk}°", r.name);
                assert!(
                    (3.0..5.5).contains(&e_rms) && (8.0..12.0).contains(&e_pk),
                    "{}: rotation {e_rms}° RMS, {e_pk}° peak",
                    r.name
                );
                // Mirror-image commands, mirror-image execution, up to the quantisation of the
                // commands (microsteps; pulses through each wing's own calibration table).
                for j in 0..3 {
                    let (l, rr) = (t.rms_deg[j], t.rms_deg[j + 3]);
                    assert!(
                        (l - rr).abs() < 1e-3 * l,
                        "{}: joint {j}: {l} vs {rr}",
                        r.name
                    );
                }
                // Over whole wingbeats the executed motion nearly repeats: what is left comes
                // from the servos' 50 Hz frames, which do not divide the wingbeat period, so the
                // servos end a window at another phase of their frame than they began it (η̈ of
                // ≈ 2000°/s² over up to a 20 ms frame: tens of °/s).
                let p = t.periodicity.as_ref().expect("periodicity");
                assert!(p.max_angle_change_deg() < 0.25, "{}: {p:?}", r.name);
                assert!(p.max_rate_change_deg_s() < 50.0, "{}: {p:?}", r.name);
                let m = &p.momentum_rate;
                let (f, q) = (norm(&m[..3]), norm(&m[3..]));
                assert!(f < 1e-3 && q < 5e-5, "{}: ΔP/T {f} N, ΔL/T {q} N·m", r.name);
            }
            // The bias the residual leaves on the increment is a tiny part of it.
            let (base, fz) = (&clean.results[0], &clean.results[1]);
            let ax = fz.axis.expect("axis");
            let inc = fz.robot_mean[ax] - base.robot_mean[ax];
            let bias = rate(fz)[ax] - rate(base)[ax];
            assert!(inc.abs() > 0.1, "increment {inc} N");
            assert!(
                (bias / inc).abs() < 5e-4,
                "bias {bias} N on an increment of {inc} N"
            );

            // Lost steps inside the window: the right stroke carries the offset from the fault
            // on, the left wing is untouched, and the window no longer closes.
            let period_ns = 1e9 / clean.robot_frequency_hz;
            for (c, f) in clean.results.iter().zip(&faulted.results) {
                let (tc, tf) = (tracking(c), tracking(f));
                let pf = tf.periodicity.as_ref().expect("periodicity");
                // Rig time of the fault: the window starts blend_s + 1 wingbeat after the
                // segment, whose first step is sim time 1 ms.
                let start_ns = pf.t_start_ns as f64 - (2.0e9 + period_ns);
                let fault_ns = start_ns + FAULT_AT_S * 1e9 - 1e6;
                let after = (pf.t_end_ns as f64 - fault_ns) / (pf.t_end_ns - pf.t_start_ns) as f64;
                assert!(after > 0.2 && after < 0.8, "fault at {after} of the window");
                let want = tc.mean_deg[3] - LOST_DEG * after;
                assert!(
                    (tf.mean_deg[3] - want).abs() < 0.01,
                    "{}: right stroke mean error {}° (expected {want}°)",
                    f.name,
                    tf.mean_deg[3]
                );
                assert!(tf.peak_deg[3] > LOST_DEG + 0.5 * tc.peak_deg[3], "{tf:?}");
                assert!(tf.rms_max_deg >= tc.rms_max_deg && tf.rms_deg[3] > 5.0 * tc.rms_deg[3]);
                for j in 0..3 {
                    let (a, b) = (tc.rms_deg[j], tf.rms_deg[j]);
                    assert!((a - b).abs() <= 1e-12 * a, "left joint {j}: {a} vs {b}");
                }
                let pc = tc.periodicity.as_ref().expect("periodicity");
                let change = pf.angle_change_deg[3] - pc.angle_change_deg[3];
                assert!((change + LOST_DEG).abs() < 1e-3, "{}: {change}°", f.name);
                // The offset breaks the mirror symmetry: sideways momentum, roll and yaw, zero
                // to rounding on the clean rig, are left over in the faulted window.
                for k in [1, 3, 5] {
                    let (a, b) = (rate(c)[k].abs(), rate(f)[k].abs());
                    assert!(
                        b > 100.0 * a && b > 1e-7,
                        "{}: component {k}: {a} → {b}",
                        f.name
                    );
                }
                // Exactly: the right wing ends the window turned by the lost angle δ about its
                // stroke axis (z), so the momentum it ends with is turned too; P_z stays, and
                // |ΔP_xy| grows by 2 sin(δ/2)·|P_right,xy| ≥ 2 sin(δ/2)·|P_x|/2 (the wings' x
                // momenta are equal, their y momenta opposite).
                let t_s = (pf.t_end_ns - pf.t_start_ns) as f64 * 1e-9;
                let d: Vec<f64> = (0..3).map(|k| (rate(f)[k] - rate(c)[k]) * t_s).collect();
                let dxy = norm(&d[..2]);
                let at_least = (LOST_DEG.to_radians() / 2.0).sin() * pc.momentum_end[0].abs();
                assert!(dxy > 0.999 * at_least, "{}: {dxy} < {at_least}", f.name);
                assert!(
                    d[2].abs() < 1e-6 * dxy,
                    "{}: ΔP_z changed by {}",
                    f.name,
                    d[2]
                );
            }
        },
    );
}

fn rate(r: &ConditionResult) -> [f64; 6] {
    tracking(r)
        .periodicity
        .as_ref()
        .expect("periodicity")
        .momentum_rate
}

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}
