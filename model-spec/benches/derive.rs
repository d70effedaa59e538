//! Run-time derivation of the Fokker 100 gear with a series-parallel device between ε and the
//! ground: the shipped default device (spring ∥ damper), the slowest of the 432 five-element
//! devices, and all 432 in one pass. Run: `cargo bench -p model-spec --bench derive`.

use std::hint::black_box;
use std::time::Instant;

use criterion::{Criterion, criterion_group, criterion_main};
use model_spec::network::Device;
use model_spec::series_parallel::{Net, enumerate};
use model_spec::spec::{Spec, ex};

#[path = "../tests/fokker_layouts/mod.rs"]
mod fokker_layouts;

fn spec_of(net: &Net) -> Spec {
    let names = net.parameter_names();
    fokker_layouts::fokker_device(Some((&net.device(), &names)))
}

fn bench(c: &mut Criterion) {
    let five = enumerate(5).pop().unwrap();
    let specs: Vec<Spec> = five.iter().map(spec_of).collect();
    // Pick the slowest device by a quick pre-pass (best of 3 per device), then let criterion
    // measure it properly.
    let slowest = (0..specs.len())
        .max_by_key(|&i| {
            (0..3)
                .map(|_| {
                    let t = Instant::now();
                    black_box(model_spec::derive(&specs[i]).unwrap());
                    t.elapsed()
                })
                .min()
                .unwrap()
        })
        .unwrap();
    eprintln!(
        "slowest five-element device: {}",
        five[slowest].device_text()
    );

    let default_device = Device::Parallel(vec![Device::Spring(ex("k1")), Device::Damper(ex("c1"))]);
    let names = ["k1".to_string(), "c1".to_string()];
    let default_spec = fokker_layouts::fokker_device(Some((&default_device, &names)));

    let mut g = c.benchmark_group("derive");
    g.bench_function("fokker_default_device", |b| {
        b.iter(|| model_spec::derive(black_box(&default_spec)).unwrap())
    });
    g.bench_function("fokker_slowest_five_element_device", |b| {
        b.iter(|| model_spec::derive(black_box(&specs[slowest])).unwrap())
    });
    g.sample_size(10);
    g.bench_function("fokker_all_432_five_element_devices", |b| {
        b.iter(|| {
            for s in &specs {
                black_box(model_spec::derive(s).unwrap());
            }
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
