//! Criterion benchmarks of the kinematics crate (filled in by the QS-load and maneuver work).
use criterion::{Criterion, criterion_group, criterion_main};

fn placeholder(c: &mut Criterion) {
    c.bench_function("legendre_p14_d4", |b| {
        b.iter(|| kinematics::legendre::basis_with_derivatives(14, 4, std::hint::black_box(0.3)))
    });
}

criterion_group!(benches, placeholder);
criterion_main!(benches);
