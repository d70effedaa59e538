//! The robust optimisation of S2 over 10 speeds (plus the design speed) against one
//! single-speed S2 optimisation in the same run, for the ratio.
//!
//! Inputs are fixed: the shipped gear, the paper's S2 device and the default damper (with the
//! smallest inerter) as seeds, the settings' default seed for the global stage.
//!
//! Run: `cargo bench --bench robust` (figures), `cargo bench --bench robust -- --quick`.

use criterion::{Criterion, criterion_group, criterion_main};
use shimmy::device_opt::{DeviceOptSettings, optimise_device};
use shimmy::experiment::Experiment;
use shimmy::gear::{self, GearParams, Layout};
use shimmy::paper::{self, Case};
use shimmy::robust::RobustSettings;
use shimmy::robust::objective::Context;
use shimmy::robust::optimise::{Bounded, robust_optimise};
use std::hint::black_box;
use std::time::Duration;

fn with_case(case: Case) -> GearParams {
    let r = paper::reported(case);
    GearParams {
        k: r.k,
        c: r.c,
        b: r.b,
        ..GearParams::default()
    }
}

fn bench(c: &mut Criterion) {
    let settings = RobustSettings::default();
    let experiment = Experiment::default();
    let s2 = with_case(Case::S2);
    let model = gear::preset(Layout::S2, &s2).expect("S2 preset");
    let default = gear::preset(Layout::Default, &with_case(Case::Default)).expect("default");
    let ctx = Context::new(default.as_ref(), 50.0, &experiment, &settings).expect("context");
    let vary = [
        ("k", settings.spring_bounds),
        ("c", settings.damper_bounds),
        ("b", settings.inerter_bounds),
    ]
    .map(|(n, (lo, hi))| Bounded {
        name: n.into(),
        lo,
        hi,
    });
    let d = paper::reported(Case::Default);
    let seeds = vec![
        vec![s2.k, s2.c, s2.b],
        vec![d.k, d.c, settings.inerter_bounds.0],
    ];
    let dampers = vec!["c".to_string()];

    let mut g = c.benchmark_group("robust");
    g.sample_size(10).measurement_time(Duration::from_secs(20));
    g.bench_function("s2_robust_10_speeds", |bench| {
        bench.iter(|| {
            black_box(
                robust_optimise(model.as_ref(), &vary, &dampers, &seeds, &ctx, &|_| {})
                    .expect("robust optimisation"),
            )
        })
    });
    let start = shimmy::options::layout_device(Layout::S2);
    g.bench_function("s2_single_speed", |bench| {
        bench.iter(|| {
            black_box(
                optimise_device(
                    &s2,
                    Layout::S2,
                    start,
                    &experiment,
                    &DeviceOptSettings::default(),
                )
                .expect("single-speed optimisation"),
            )
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
