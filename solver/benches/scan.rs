//! The adaptive stability scan over 1–1e4 m/s on the hand Fokker copy (target ≤ 50 ms), with
//! the old fixed 101-point scan and one spectrum as yardsticks for ratios.

#[path = "../tests/common/gear.rs"]
mod gear;

use criterion::{Criterion, criterion_group, criterion_main};
use gear::Gear;
use solver::{CriticalSpeedSettings, ScanSettings, critical_speed, eigenvalues, scan_stability};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let a_of = |v: f64| {
        Gear {
            v,
            ..Gear::default()
        }
        .state_matrix()
    };
    let settings = ScanSettings::default();
    let mut g = c.benchmark_group("stability scan");
    g.sample_size(20);
    g.bench_function("scan_stability 1-1e4 m/s (Fokker copy)", |b| {
        b.iter(|| scan_stability(a_of, black_box(1.0), black_box(1e4), &settings).unwrap())
    });
    g.bench_function("old critical_speed 101 points 1-1e4 m/s", |b| {
        b.iter(|| {
            critical_speed(
                a_of,
                black_box(1.0),
                black_box(1e4),
                &CriticalSpeedSettings::default(),
            )
            .unwrap()
        })
    });
    g.bench_function("one spectrum (build A + eigenvalues)", |b| {
        b.iter(|| eigenvalues(&a_of(black_box(500.0))).unwrap())
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
