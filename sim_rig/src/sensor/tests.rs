use super::*;
use proptest::prelude::*;

/// Run `sensor` from t = 0 to `t_end` with steps `dt`, input `f(t)`; collect the samples.
fn run(
    sensor: &mut ForceTorqueSensor,
    t_end: f64,
    dt: f64,
    mut f: impl FnMut(f64) -> [f64; 6],
) -> Vec<SensorSample> {
    let n = (t_end / dt).round() as usize;
    let mut out = Vec::new();
    for k in 1..=n {
        let t = k as f64 * dt;
        if let Some(s) = sensor.step(f(t), t, dt) {
            out.push(s);
        }
        while let Some(s) = sensor.pop_ready() {
            out.push(s);
        }
    }
    out
}

fn wave(t: f64) -> [f64; 6] {
    std::array::from_fn(|i| {
        let a = if i < 3 { 5.0 } else { 0.3 };
        a * (2.0 * std::f64::consts::PI * (0.7 + i as f64) * t + i as f64).sin()
    })
}

fn mean_std(x: impl Iterator<Item = f64> + Clone) -> (f64, f64) {
    let n = x.clone().count() as f64;
    let m = x.clone().sum::<f64>() / n;
    let v = x.map(|v| (v - m) * (v - m)).sum::<f64>() / (n - 1.0);
    (m, v.sqrt())
}

#[test]
fn ideal_sensor_reproduces_the_input() {
    let mut s = ForceTorqueSensor::new(SensorConfig::ideal(), 1).unwrap();
    let samples = run(&mut s, 2.0, 1e-4, wave);
    assert_eq!(samples.len(), 2000);
    for smp in &samples {
        let truth = wave(smp.t_s);
        for i in 0..6 {
            assert!(
                (smp.wrench[i] - truth[i]).abs() < 1e-12,
                "axis {i} at {}: {} vs {}",
                smp.t_s,
                smp.wrench[i],
                truth[i]
            );
        }
        assert!(!smp.any_saturated() && !smp.dropped);
    }
    // Sequence numbers are consecutive and t = k / fs.
    for w in samples.windows(2) {
        assert_eq!(w[1].sequence, w[0].sequence + 1);
    }
    assert!((samples[0].t_s - samples[0].sequence as f64 * 1e-3).abs() < 1e-15);
}

#[test]
fn noise_sigma_matches_config() {
    let sigma = [0.01, 0.02, 0.05, 1e-4, 2e-4, 5e-4];
    let cfg = SensorConfig {
        noise_std: sigma,
        ..SensorConfig::ideal()
    };
    let mut s = ForceTorqueSensor::new(cfg, 42).unwrap();
    let load = [1.0, -2.0, 3.0, 0.1, -0.1, 0.05];
    let samples = run(&mut s, 20.0, 1e-3, |_| load);
    assert_eq!(samples.len(), 20_000);
    for i in 0..6 {
        let (m, sd) = mean_std(samples.iter().map(|x| x.wrench[i]));
        // σ of the σ estimate ≈ σ/√(2N) = 0.5 %; allow 3 %.
        assert!(
            (sd / sigma[i] - 1.0).abs() < 0.03,
            "axis {i}: {sd} vs {}",
            sigma[i]
        );
        assert!((m - load[i]).abs() < 5.0 * sigma[i] / (20_000f64).sqrt());
    }
    // Axes are uncorrelated.
    let (m0, s0) = mean_std(samples.iter().map(|x| x.wrench[0]));
    let (m2, s2) = mean_std(samples.iter().map(|x| x.wrench[2]));
    let cov = samples
        .iter()
        .map(|x| (x.wrench[0] - m0) * (x.wrench[2] - m2))
        .sum::<f64>()
        / 19_999.0;
    assert!((cov / (s0 * s2)).abs() < 0.05);
}

#[test]
fn same_seed_bit_identical_other_seed_differs() {
    let cfg = SensorConfig {
        faults: vec![Fault::NoiseBurst {
            start_s: 0.2,
            end_s: 0.3,
            noise_std: [0.1; 6],
        }],
        ..SensorConfig::default()
    };
    let go = |seed| {
        let mut s = ForceTorqueSensor::new(cfg.clone(), seed).unwrap();
        run(&mut s, 0.5, 2e-4, wave)
    };
    let (a, b, c) = (go(9), go(9), go(10));
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(&b) {
        for i in 0..6 {
            assert_eq!(x.wrench[i].to_bits(), y.wrench[i].to_bits());
            assert_eq!(x.raw_gauges[i].to_bits(), y.raw_gauges[i].to_bits());
        }
    }
    assert!(a.iter().zip(&c).any(|(x, y)| x.wrench != y.wrench));
}

#[test]
fn saturation_flags_per_channel() {
    let cfg = SensorConfig {
        adc: Some(AdcConfig::default()),
        calibration: Some(Calibration::default_mini40_like()),
        ..SensorConfig::ideal()
    };
    let mut s = ForceTorqueSensor::new(cfg.clone(), 3).unwrap();
    // 300 N on Fz: ≈ 12.5 V on the vertical-bending gauges (0, 2, 4) only.
    let samples = run(&mut s, 0.01, 1e-4, |_| [0.0, 0.0, 300.0, 0.0, 0.0, 0.0]);
    for smp in &samples {
        assert_eq!(
            smp.saturated,
            [true, false, true, false, true, false],
            "{:?}",
            smp.raw_gauges
        );
        assert!(smp.over_range[2]);
        assert!(
            smp.wrench[2] < 300.0,
            "clipped reading must be below the truth"
        );
    }
    // Within range: no flags.
    let mut s = ForceTorqueSensor::new(cfg.clone(), 3).unwrap();
    let samples = run(&mut s, 0.01, 1e-4, |_| [5.0, -5.0, 50.0, 0.5, -0.5, 0.5]);
    assert!(
        samples
            .iter()
            .all(|x| !x.any_saturated() && !x.over_range.iter().any(|o| *o))
    );
    // Saturation fault on channels 1 and 5 between 5 and 8 ms.
    let cfg = SensorConfig {
        faults: vec![Fault::Saturation {
            start_s: 0.005,
            end_s: 0.008,
            channels: [false, true, false, false, false, true],
        }],
        ..cfg
    };
    let mut s = ForceTorqueSensor::new(cfg, 3).unwrap();
    let samples = run(&mut s, 0.012, 1e-4, |_| [1.0; 6]);
    for smp in &samples {
        let inside = smp.t_s >= 0.005 - 1e-12 && smp.t_s < 0.008 - 1e-12;
        assert_eq!(
            smp.saturated,
            [false, inside, false, false, false, inside],
            "t {}",
            smp.t_s
        );
    }
}

#[test]
fn tare_removes_a_static_load() {
    let cfg = SensorConfig {
        bias: BiasConfig {
            random_walk_per_sqrt_s: [0.0; 6],
            temperature: TemperatureProfile::constant(),
            ..BiasConfig::default()
        },
        ..SensorConfig::default()
    };
    let sigma = cfg.noise_std;
    let mut s = ForceTorqueSensor::new(cfg, 5).unwrap();
    let plate = [0.3, -0.2, -25.0, 0.4, 0.1, -0.05]; // weight of the plate and motors
    // Let the filters settle, then tare over 1000 samples at rest.
    let _ = run(&mut s, 0.1, 1e-4, |_| plate);
    s.start_tare(1000).unwrap();
    assert_eq!(
        s.tare_state(),
        TareState::Collecting {
            target: 1000,
            collected: 0
        }
    );
    let mut t = 0.1;
    let dt = 1e-4;
    let mut during = 0;
    while s.last_tare().is_none() {
        t += dt;
        if let Some(x) = s.step(plate, t, dt) {
            during += usize::from(x.tare_in_progress);
        }
    }
    assert_eq!(during, 1000);
    assert_eq!(s.tare_state(), TareState::Idle);
    let r = *s.last_tare().unwrap();
    assert_eq!(r.n, 1000);
    // The tare saw the load plus the power-up offset, with the configured noise.
    let offset = BiasConfig::default().initial;
    for i in 0..6 {
        let expect = plate[i] + offset[i];
        let tol = 5.0 * sigma[i] / 1000f64.sqrt() + 1e-3 * expect.abs().max(0.02);
        assert!(
            (r.mean_wrench[i] - expect).abs() < tol,
            "axis {i}: {} vs {expect}",
            r.mean_wrench[i]
        );
        assert!(
            (r.std_wrench[i] / sigma[i] - 1.0).abs() < 0.15,
            "axis {i} σ {}",
            r.std_wrench[i]
        );
    }
    // After the tare the static load reads zero (to noise and an ADC count).
    let after: Vec<SensorSample> = (1..=20_000)
        .filter_map(|k| s.step(plate, t + k as f64 * dt, dt))
        .collect();
    assert_eq!(after.len(), 2000);
    for i in 0..6 {
        let (m, _) = mean_std(after.iter().map(|x| x.wrench[i]));
        assert!(
            m.abs() < 6.0 * sigma[i] / 1000f64.sqrt(),
            "axis {i}: residual {m}"
        );
    }
    // And an added load reads as itself.
    let extra = [0.5, 0.0, 1.0, 0.0, 0.02, 0.0];
    let loaded: [f64; 6] = std::array::from_fn(|i| plate[i] + extra[i]);
    let t2 = t + 2.0;
    let _ = (1..=1000)
        .filter_map(|k| s.step(loaded, t2 + k as f64 * dt, dt))
        .count();
    let t3 = t2 + 0.1;
    let rd: Vec<SensorSample> = (1..=20_000)
        .filter_map(|k| s.step(loaded, t3 + k as f64 * dt, dt))
        .collect();
    for i in 0..6 {
        let (m, _) = mean_std(rd.iter().map(|x| x.wrench[i]));
        assert!(
            (m - extra[i]).abs() < 6.0 * sigma[i] / 1000f64.sqrt() + 1e-3,
            "axis {i}: {m}"
        );
    }
    assert!(s.start_tare(0).is_err());
}

#[test]
fn dropout_interval_yields_no_samples() {
    let cfg = SensorConfig {
        faults: vec![Fault::Dropout {
            start_s: 0.1,
            end_s: 0.2,
        }],
        ..SensorConfig::ideal()
    };
    let mut s = ForceTorqueSensor::new(cfg, 1).unwrap();
    let samples = run(&mut s, 0.3, 1e-4, wave);
    assert!(
        samples
            .iter()
            .all(|x| x.t_s < 0.1 - 1e-9 || x.t_s >= 0.2 - 1e-9)
    );
    assert_eq!(samples.len(), 200);
    let first_after = samples.iter().position(|x| x.t_s >= 0.2 - 1e-9).unwrap();
    let x = samples[first_after];
    assert!(x.dropped);
    assert_eq!(x.sequence - samples[first_after - 1].sequence, 101);
    assert_eq!(samples.iter().filter(|x| x.dropped).count(), 1);
}

#[test]
fn quantisation_step() {
    let adc = AdcConfig {
        bits: 12,
        range_v: 10.0,
    };
    let lsb = adc.lsb_v();
    assert!((lsb - 20.0 / 4096.0).abs() < 1e-15);
    let cfg = SensorConfig {
        adc: Some(adc),
        ..SensorConfig::ideal()
    };
    let mut s = ForceTorqueSensor::new(cfg, 1).unwrap();
    // A slow ramp on Fz: gauge voltages must be integer multiples of the LSB, and the output
    // moves in steps of C · (one LSB).
    let samples = run(&mut s, 1.0, 1e-4, |t| [0.0, 0.0, 20.0 * t, 0.0, 0.0, 0.0]);
    for x in &samples {
        for g in x.raw_gauges {
            let c = g / lsb;
            assert!(
                (c - c.round()).abs() < 1e-9,
                "{g} is not a multiple of {lsb}"
            );
        }
    }
    let mut steps: Vec<f64> = samples
        .windows(2)
        .map(|w| w[1].raw_gauges[0] - w[0].raw_gauges[0])
        .filter(|d| d.abs() > 0.0)
        .collect();
    steps.dedup_by(|a, b| (*a - *b).abs() < 1e-12);
    assert!(steps.iter().all(|d| (d.abs() / lsb).round() >= 1.0));
    // The quantisation error of the output is bounded by half an LSB per gauge through C.
    let c = Calibration::default().matrix6();
    let bound: f64 = (0..6).map(|j| c[(2, j)].abs() * lsb / 2.0).sum();
    for x in &samples {
        assert!((x.wrench[2] - 20.0 * x.t_s).abs() <= bound + 1e-12);
    }
}

fn amplitude(samples: &[SensorSample], axis: usize, f: f64, t0: f64) -> f64 {
    let w = 2.0 * std::f64::consts::PI * f;
    let pts: Vec<&SensorSample> = samples.iter().filter(|x| x.t_s >= t0).collect();
    let (mut s, mut c) = (0.0, 0.0);
    for x in &pts {
        s += x.wrench[axis] * (w * x.t_s).sin();
        c += x.wrench[axis] * (w * x.t_s).cos();
    }
    2.0 * (s * s + c * c).sqrt() / pts.len() as f64
}

#[test]
fn low_pass_attenuates_above_cutoff() {
    let cfg = SensorConfig {
        anti_alias: Some(LowPassConfig {
            cutoff_hz: 100.0,
            order: 2,
        }),
        ..SensorConfig::ideal()
    };
    for (f, expect) in [(400.0, 1.0 / (1.0f64 + 256.0).sqrt()), (10.0, 1.0)] {
        let mut s = ForceTorqueSensor::new(cfg.clone(), 1).unwrap();
        let w = 2.0 * std::f64::consts::PI * f;
        let samples = run(&mut s, 1.5, 1e-5, |t| {
            [0.0, 0.0, (w * t).sin(), 0.0, 0.0, 0.0]
        });
        let a = amplitude(&samples, 2, f, 0.5);
        assert!(
            (a / expect - 1.0).abs() < 0.05,
            "{f} Hz: gain {a} vs {expect}"
        );
    }
    // First order: −3 dB at the cutoff.
    let cfg = SensorConfig {
        anti_alias: Some(LowPassConfig {
            cutoff_hz: 100.0,
            order: 1,
        }),
        ..SensorConfig::ideal()
    };
    let mut s = ForceTorqueSensor::new(cfg, 1).unwrap();
    let w = 2.0 * std::f64::consts::PI * 100.0;
    let samples = run(&mut s, 1.5, 1e-5, |t| {
        [(w * t).sin(), 0.0, 0.0, 0.0, 0.0, 0.0]
    });
    let a = amplitude(&samples, 0, 100.0, 0.5);
    assert!((a - std::f64::consts::FRAC_1_SQRT_2).abs() < 0.02, "{a}");
}

#[test]
fn mount_resonance_rings_at_its_frequency() {
    let cfg = SensorConfig {
        sample_rate_hz: 10_000.0,
        mount_resonance: Some(ResonanceConfig {
            natural_frequency_hz: 200.0,
            damping_ratio: 0.05,
        }),
        ..SensorConfig::ideal()
    };
    let mut s = ForceTorqueSensor::new(cfg, 1).unwrap();
    let samples = run(&mut s, 0.1, 1e-5, |t| {
        [0.0, 0.0, if t > 0.01 { 10.0 } else { 0.0 }, 0.0, 0.0, 0.0]
    });
    let peak = samples.iter().map(|x| x.wrench[2]).fold(f64::MIN, f64::max);
    // Step response overshoot of ζ = 0.05: exp(−πζ/√(1−ζ²)) = 85 %.
    assert!((peak / 10.0 - 1.854).abs() < 0.02, "peak {peak}");
    // Zero up-crossings of (F − 10) give the damped period 1/(200·√(1−ζ²)).
    let ups: Vec<f64> = samples
        .windows(2)
        .filter(|w| w[0].t_s > 0.011 && w[0].wrench[2] < 10.0 && w[1].wrench[2] >= 10.0)
        .map(|w| w[1].t_s)
        .collect();
    let period = (ups[ups.len() - 1] - ups[0]) / (ups.len() - 1) as f64;
    let expect = 1.0 / (200.0 * (1.0f64 - 0.0025).sqrt());
    assert!((period / expect - 1.0).abs() < 0.01, "{period} vs {expect}");
}

#[test]
fn sequential_sampling_skew() {
    let skew = 1e-5;
    let cfg = SensorConfig {
        channel_skew_s: skew,
        ..SensorConfig::ideal()
    };
    let mut s = ForceTorqueSensor::new(cfg, 1).unwrap();
    let ramp = |t: f64| [0.0, 0.0, 100.0 * t, 0.0, 0.0, 0.0];
    let samples = run(&mut s, 0.05, 1e-6, ramp);
    let sens = Calibration::default().sensitivity().unwrap();
    for x in samples.iter().skip(1) {
        for ch in 0..6 {
            let tw = x.t_s + ch as f64 * skew;
            let expect = (0..6).map(|j| sens[(ch, j)] * ramp(tw)[j]).sum::<f64>();
            assert!((x.raw_gauges[ch] - expect).abs() < 1e-9, "ch {ch}");
        }
    }
}

#[test]
fn drifting_bias_and_temperature_term() {
    let rate = [0.0, 0.0, 0.5, 0.0, 0.01, 0.0];
    let cfg = SensorConfig {
        faults: vec![Fault::DriftingBias {
            start_s: 1.0,
            end_s: 2.0,
            rate_per_s: rate,
        }],
        bias: BiasConfig {
            temperature_coeff_per_k: [0.1, 0.0, 0.0, 0.0, 0.0, 0.0],
            temperature: TemperatureProfile {
                offset_k: 0.0,
                rate_k_per_s: 0.5,
                amplitude_k: 0.0,
                period_s: 1.0,
            },
            ..BiasConfig::zero()
        },
        ..SensorConfig::ideal()
    };
    let mut s = ForceTorqueSensor::new(cfg, 1).unwrap();
    let samples = run(&mut s, 3.0, 1e-3, |_| [0.0; 6]);
    for x in &samples {
        let grow = (x.t_s.min(2.0) - 1.0).max(0.0);
        assert!((x.wrench[2] - 0.5 * grow).abs() < 1e-9, "t {}", x.t_s);
        assert!((x.wrench[4] - 0.01 * grow).abs() < 1e-11);
        assert!((x.wrench[0] - 0.1 * 0.5 * x.t_s).abs() < 1e-9);
        assert!((x.temperature_delta_k - 0.5 * x.t_s).abs() < 1e-12);
    }
}

#[test]
fn bias_random_walk_grows_like_sqrt_time() {
    let sigma = 0.01;
    let cfg = SensorConfig {
        bias: BiasConfig {
            random_walk_per_sqrt_s: [sigma; 6],
            ..BiasConfig::zero()
        },
        ..SensorConfig::ideal()
    };
    // Across 200 seeds, the bias at t = 4 s has σ ≈ 0.01·√4 = 0.02.
    let ends: Vec<f64> = (0..200)
        .map(|seed| {
            let mut s = ForceTorqueSensor::new(cfg.clone(), seed).unwrap();
            run(&mut s, 4.0, 1e-3, |_| [0.0; 6]).last().unwrap().wrench[0]
        })
        .collect();
    let (_, sd) = mean_std(ends.iter().copied());
    assert!((sd / 0.02 - 1.0).abs() < 0.2, "{sd}");
}

#[test]
fn long_steps_queue_samples_without_loss() {
    let mut s = ForceTorqueSensor::new(SensorConfig::ideal(), 1).unwrap();
    let samples = run(&mut s, 1.0, 4.5e-3, wave);
    assert_eq!(samples.len(), 999);
    for w in samples.windows(2) {
        assert_eq!(w[1].sequence, w[0].sequence + 1);
    }
    // Invalid input is rejected and counted, not silently used.
    assert!(s.try_step([f64::NAN; 6], 2.0, 1e-3).is_err());
    assert!(s.try_step([0.0; 6], 2.0, 0.0).is_err());
    let _ = s.step([0.0; 6], 0.5, 1e-3); // time going backwards
    assert_eq!(s.rejected_steps(), 1);
}

#[test]
fn default_sensor_at_rest_is_realistic() {
    let mut s = ForceTorqueSensor::new(SensorConfig::default(), 11).unwrap();
    let samples = run(&mut s, 1.0, 1e-4, |_| [0.0; 6]);
    assert_eq!(samples.len(), 1000);
    assert!(samples.iter().all(|x| !x.any_saturated()));
    // Untared: the power-up offset shows.
    let (m, sd) = mean_std(samples.iter().map(|x| x.wrench[2]));
    assert!((m - 2.0).abs() < 0.01, "{m}");
    // The noise is the configured gauge noise, low-passed by the anti-alias filter.
    let sigma = SensorConfig::default().noise_std[2];
    assert!(sd > 0.5 * sigma && sd < 2.0 * sigma, "{sd} vs σ {sigma}");
}

#[test]
fn ati_calibration_drives_the_sensor() {
    let text = r#"<FTSensor Serial="FT7" NumGages="6">
  <Calibration ForceUnits="lbf" TorqueUnits="lbf-in">
    <UserAxis Name="Fx" values="2 0 0 0 0 0" max="10"/>
    <UserAxis Name="Fy" values="0 2 0 0 0 0" max="10"/>
    <UserAxis Name="Fz" values="0 0 4 0 0 0" max="30"/>
    <UserAxis Name="Tx" values="0 0 0 1 0 0" max="5"/>
    <UserAxis Name="Ty" values="0 0 0 0 1 0" max="5"/>
    <UserAxis Name="Tz" values="0 0 0 0 0 1" max="5"/>
  </Calibration>
</FTSensor>"#;
    let cal = Calibration::from_ati_xml(text, "ft7.cal").unwrap();
    assert!((cal.max[0] - 44.482_216_152_605).abs() < 1e-9);
    let cfg = SensorConfig {
        calibration: Some(cal),
        ..SensorConfig::ideal()
    };
    let mut s = ForceTorqueSensor::new(cfg, 1).unwrap();
    let x = run(&mut s, 0.002, 1e-4, |_| [1.0, 2.0, 3.0, 0.1, 0.2, 0.3]);
    assert!((x[0].wrench[1] - 2.0).abs() < 1e-12);
    // 2 N on Fy through 2 lbf/V is 0.2248 V on gauge 1.
    assert!((x[0].raw_gauges[1] - 2.0 / (2.0 * 4.448_221_615_260_5)).abs() < 1e-12);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]
    /// Any constant wrench within range passes the ideal sensor unchanged.
    #[test]
    fn ideal_is_identity(w in prop::array::uniform6(-30.0f64..30.0), seed in 0u64..1000) {
        let w = [w[0], w[1], w[2], w[3] / 20.0, w[4] / 20.0, w[5] / 20.0];
        let mut s = ForceTorqueSensor::new(SensorConfig::ideal(), seed).unwrap();
        let x = run(&mut s, 0.003, 1e-4, |_| w);
        prop_assert_eq!(x.len(), 3);
        for i in 0..6 {
            prop_assert!((x[2].wrench[i] - w[i]).abs() < 1e-12);
        }
    }
}

#[test]
fn over_range_is_judged_on_the_untared_load() {
    // A 100 N preload on Fz (rated ±120 N), tared away; then 30 N more: the reading is 30 N,
    // but the transducer carries 130 N and must say so. Without the preload 30 N is in range.
    let cfg = SensorConfig {
        calibration: Some(Calibration::default_mini40_like()),
        ..SensorConfig::ideal()
    };
    let mut s = ForceTorqueSensor::new(cfg.clone(), 3).unwrap();
    let mut t = 0.0;
    for k in 0..20 {
        if k == 5 {
            s.start_tare(5).unwrap();
        }
        t += 1e-3;
        s.step([0.0, 0.0, 100.0, 0.0, 0.0, 0.0], t, 1e-3);
    }
    assert_eq!(s.last_tare().map(|r| r.n), Some(5));
    let mut seen = 0;
    for _ in 0..20 {
        t += 1e-3;
        if let Some(smp) = s.step([0.0, 0.0, 130.0, 0.0, 0.0, 0.0], t, 1e-3) {
            assert!((smp.wrench[2] - 30.0).abs() < 1e-6, "{:?}", smp.wrench);
            assert_eq!(smp.over_range, [false, false, true, false, false, false]);
            seen += 1;
        }
    }
    assert!(seen > 10);
    let mut s = ForceTorqueSensor::new(cfg, 3).unwrap();
    let samples = run(&mut s, 0.01, 1e-3, |_| [0.0, 0.0, 30.0, 0.0, 0.0, 0.0]);
    assert!(samples.iter().all(|x| !x.over_range.iter().any(|o| *o)));
}

#[test]
fn slow_terms_follow_the_absolute_time_across_a_restart() {
    // A transducer powered through 0–3 s, and one restarted at 1.5 s with that origin (as a
    // simulator restarted for each segment is): the temperature term, the drifting bias and
    // the fault intervals agree at the same absolute time.
    let cfg = SensorConfig {
        faults: vec![
            Fault::DriftingBias {
                start_s: 1.0,
                end_s: 2.5,
                rate_per_s: [0.0, 0.3, 0.5, 0.0, 0.01, 0.0],
            },
            Fault::Dropout {
                start_s: 2.0,
                end_s: 2.1,
            },
        ],
        bias: BiasConfig {
            temperature_coeff_per_k: [0.1, 0.0, 0.02, 0.0, 0.0, 1e-3],
            temperature: TemperatureProfile {
                offset_k: 0.1,
                rate_k_per_s: 0.5,
                amplitude_k: 0.2,
                period_s: 1.7,
            },
            ..BiasConfig::zero()
        },
        ..SensorConfig::ideal()
    };
    let mut whole = ForceTorqueSensor::new(cfg.clone(), 1).unwrap();
    let a = run(&mut whole, 3.0, 1e-3, |_| [0.0; 6]);
    let mut restarted = ForceTorqueSensor::new(cfg, 2).unwrap();
    restarted.set_time_origin_s(1.5).unwrap();
    assert_eq!(restarted.time_origin_s(), 1.5);
    assert!(restarted.set_time_origin_s(f64::NAN).is_err());
    let b = run(&mut restarted, 1.5, 1e-3, |_| [0.0; 6]);
    let at = |t: f64| {
        a.iter()
            .find(|x| (x.t_s - t).abs() < 1e-9)
            .unwrap_or_else(|| panic!("no sample at {t}"))
    };
    let mut compared = 0;
    for x in &b {
        let y = at(x.t_s + 1.5);
        for i in 0..6 {
            assert!(
                (x.wrench[i] - y.wrench[i]).abs() < 1e-9,
                "t {} axis {i}",
                x.t_s
            );
        }
        assert!((x.temperature_delta_k - y.temperature_delta_k).abs() < 1e-12);
        compared += 1;
    }
    // The dropout 2.0–2.1 s (absolute) is 0.5–0.6 s on the restarted sensor's clock.
    assert_eq!(compared, 1500 - 100);
    assert!(b.iter().all(|x| !(0.5..0.6).contains(&x.t_s)));
    assert!(b.iter().any(|x| x.dropped));
}
