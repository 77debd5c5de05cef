//! Criterion benchmarks of the kinematics crate. Figures go to docs/benchmarks.md.
//!
//! Run: `cargo bench -p kinematics --bench kinematics`.
//!
//! The `cpu_time/…` group repeats the main QS benchmarks measuring the benchmark thread's CPU
//! time (Linux `/proc/thread-self/schedstat`) instead of wall time, so that figures taken on a
//! shared, loaded machine still say what one core does.
use std::hint::black_box;

use criterion::measurement::{Measurement, ValueFormatter};
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use kinematics::frames::wing_pose;
use kinematics::quasi_steady::{BodyMotion, QsConfig, QsModel};
use kinematics::wingbeat::{Wing, WingState, Wingbeat};

fn legendre(c: &mut Criterion) {
    c.bench_function("legendre_p14_d4", |b| {
        b.iter(|| kinematics::legendre::basis_with_derivatives(14, 4, black_box(0.3)))
    });
}

/// A smooth wingbeat with fly-like amplitudes at 189 Hz.
fn test_wingbeat() -> Wingbeat {
    let mut wb = Wingbeat::sinusoidal(1.1, 0.54);
    wb.frequency_hz = 189.0;
    for w in [&mut wb.wings.left, &mut wb.wings.right] {
        w.deviation.down = vec![-0.05, 0.03, -0.08];
        w.deviation.up = vec![-0.15, -0.05, 0.12];
        w.rotation.down = vec![2.2, -0.2, -0.4];
        w.rotation.up = vec![0.8, -0.2, 0.3];
    }
    wb
}

/// CPU time of the calling thread (ns) from `/proc/thread-self/schedstat` (0 if unavailable).
fn thread_cpu_ns() -> u64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next().and_then(|v| v.parse().ok()))
        .unwrap_or(0)
}

/// Criterion measurement: thread CPU time in ns.
struct CpuTime;

struct CpuTimeFormatter;

impl ValueFormatter for CpuTimeFormatter {
    fn scale_values(&self, typical: f64, values: &mut [f64]) -> &'static str {
        let (k, unit) = if typical < 1e3 {
            (1.0, "ns(cpu)")
        } else if typical < 1e6 {
            (1e-3, "µs(cpu)")
        } else {
            (1e-6, "ms(cpu)")
        };
        values.iter_mut().for_each(|v| *v *= k);
        unit
    }
    fn scale_throughputs(&self, _typical: f64, t: &Throughput, values: &mut [f64]) -> &'static str {
        let n = match t {
            Throughput::Elements(n) | Throughput::Bytes(n) | Throughput::BytesDecimal(n) => *n,
            _ => 1,
        } as f64;
        // ns per iteration → million items per CPU second.
        values.iter_mut().for_each(|v| *v = n / *v * 1e3);
        "Melem/s(cpu)"
    }
    fn scale_for_machines(&self, _values: &mut [f64]) -> &'static str {
        "ns"
    }
}

impl Measurement for CpuTime {
    type Intermediate = u64;
    type Value = u64;
    fn start(&self) -> u64 {
        thread_cpu_ns()
    }
    fn end(&self, i: u64) -> u64 {
        thread_cpu_ns().saturating_sub(i)
    }
    fn add(&self, a: &u64, b: &u64) -> u64 {
        a + b
    }
    fn zero(&self) -> u64 {
        0
    }
    fn to_f64(&self, v: &u64) -> f64 {
        *v as f64
    }
    fn formatter(&self) -> &dyn ValueFormatter {
        &CpuTimeFormatter
    }
}

fn quasi_steady_cpu(c: &mut Criterion<CpuTime>) {
    let model = QsModel::new(QsConfig::fly()).expect("fly defaults are valid");
    let wb = test_wingbeat();
    let n_samples = 1000;
    let states: Vec<(WingState, WingState)> = wb
        .sample(n_samples)
        .into_iter()
        .map(|(_, l, r)| (l, r))
        .collect();
    let n_el = model.elements().len() as u64;
    let body = BodyMotion::STATIONARY;
    let mut g = c.benchmark_group("cpu_time");
    g.throughput(Throughput::Elements(2 * n_samples as u64 * n_el));
    g.bench_function("wingbeat_2x1000x50_states_given", |b| {
        b.iter(|| {
            let mut fz = 0.0;
            for (l, r) in &states {
                fz += model.wing_loads(Wing::Left, l, &body).total().force_n.z;
                fz += model.wing_loads(Wing::Right, r, &body).total().force_n.z;
            }
            black_box(fz)
        })
    });
    g.bench_function("wingbeat_average_2x1000x50", |b| {
        b.iter(|| model.wingbeat_average(black_box(&wb), n_samples, &body))
    });
    g.finish();
}

fn quasi_steady(c: &mut Criterion) {
    let model = QsModel::new(QsConfig::fly()).expect("fly defaults are valid");
    let wb = test_wingbeat();
    let n_samples = 1000;
    let states: Vec<(WingState, WingState)> = wb
        .sample(n_samples)
        .into_iter()
        .map(|(_, l, r)| (l, r))
        .collect();
    let n_el = model.elements().len() as u64;
    let body = BodyMotion::STATIONARY;

    let mut g = c.benchmark_group("quasi_steady");
    g.throughput(Throughput::Elements(n_el));
    let s = states[137].1;
    g.bench_function("wing_loads_50_elements", |b| {
        b.iter(|| model.wing_loads(Wing::Right, black_box(&s), black_box(&body)))
    });
    g.bench_function("for_each_element_exact_50_elements", |b| {
        b.iter(|| {
            model.for_each_element(Wing::Right, black_box(&s), black_box(&body), |e| {
                black_box(e);
            })
        })
    });

    // One wingbeat: 2 wings × 1000 samples × 50 elements = 100 000 element evaluations,
    // angles precomputed (the per-time-step cost of a simulated rig).
    g.throughput(Throughput::Elements(2 * n_samples as u64 * n_el));
    g.bench_function("wingbeat_2x1000x50_states_given", |b| {
        b.iter(|| {
            let mut fz = 0.0;
            for (l, r) in &states {
                fz += model.wing_loads(Wing::Left, l, &body).total().force_n.z;
                fz += model.wing_loads(Wing::Right, r, &body).total().force_n.z;
            }
            black_box(fz)
        })
    });
    // Same including the Legendre evaluation of the angles.
    g.bench_function("wingbeat_average_2x1000x50", |b| {
        b.iter(|| model.wingbeat_average(black_box(&wb), n_samples, &body))
    });
    g.finish();

    c.bench_function("wing_pose", |b| {
        b.iter(|| wing_pose(Wing::Left, black_box(&s)))
    });
}

/// Generating a maneuver wingbeat (a = a_glob + b·F*, rig-limit check, periodic closure).
fn maneuver(c: &mut Criterion) {
    use kinematics::maneuver::{
        GenerateOptions, Maneuver, ManeuverModel, ManeuverRequest, Strength,
    };
    let model = ManeuverModel::seed_default();
    let mut g = c.benchmark_group("maneuver");
    let req = ManeuverRequest::single(Maneuver::FzUp, Strength::FractionOfMax(0.5));
    let no_limits = GenerateOptions {
        limits: None,
        ..GenerateOptions::default()
    };
    g.bench_function("generate_closed_no_limit_check", |b| {
        b.iter(|| model.generate(black_box(&req), &no_limits))
    });
    g.bench_function("generate_closed_with_rig_limits", |b| {
        b.iter(|| model.generate(black_box(&req), &GenerateOptions::default()))
    });
    let limited = ManeuverRequest::single(Maneuver::FzUp, Strength::FractionOfMax(1.2));
    g.bench_function("generate_closed_limit_reduction", |b| {
        b.iter(|| model.generate(black_box(&limited), &GenerateOptions::default()))
    });
    g.finish();
}

criterion_group!(benches, legendre, quasi_steady, maneuver);
criterion_group! {
    name = cpu;
    config = Criterion::default().with_measurement(CpuTime);
    targets = quasi_steady_cpu
}
criterion_main!(benches, cpu);
