//! Generated versus hand-written Fokker 100 models, side by side in one group per task:
//! `rhs` evaluation, building the state matrix from parameters, one full cost evaluation (the
//! 0.5 s response and all its ψ metrics) with each integration method, and optimisations.
//!
//! Inputs are seeded (a fixed state drawn by ChaCha8 from seed 2024) and every model is built
//! outside the timed closure unless building it is what is timed.
//!
//! The hand-written reference is `tests/common/hand.rs`, included here with `#[path]` (the
//! product does not contain it); the optimisation group runs it through the study's
//! [`GearModel`] trait by a small adapter, so both sides take the same optimiser path.
//!
//! Run: `cargo bench --bench models` (figures), `cargo bench --bench models -- --quick` (CI).

#[path = "../tests/common/hand.rs"]
mod hand;

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use hand::{FokkerS1, FokkerS2};
use nalgebra::SVector;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use shimmy::device_opt::{self, DeviceOptSettings, Vary};
use shimmy::experiment::Experiment;
use shimmy::gear::model::{CompiledSpec, GearModel, ModelError};
use shimmy::gear::{Fokker100Default, Fokker100S1, Fokker100S2};
use shimmy::gear::{GearParams, Layout};
use shimmy::paper::Case;
use shimmy::study;
use solver::integrate::{Dp5Settings, Rk4Settings};
use solver::metrics::{self, Method, ResponseSpec};
use solver::{LinearModel, OdeModel, StateNames};
use std::hint::black_box;

/// The gear with a layout's reference device (default damper; the paper's S2 for S2).
fn gear(layout: Layout) -> GearParams {
    let case = if layout == Layout::S2 {
        Case::S2
    } else {
        Case::Default
    };
    study::paper_device(case).fitted_to(&GearParams::default())
}

/// The generated parameter struct of `M` with every value of `p` that `M` has.
fn generated_params<M: CompiledSpec>(p: &GearParams) -> M::Params {
    let mut q = M::default_params();
    for (name, value) in p.values() {
        if M::get(&q, name).is_some() {
            M::set(&mut q, name, value).unwrap();
        }
    }
    q
}

/// The generated model `M` at `p`.
fn generated<M: CompiledSpec>(p: &GearParams) -> M {
    M::build(generated_params::<M>(p)).unwrap()
}

/// The hand-written reference behind the study's trait: its parameters are `GearParams`'s,
/// its state matrix the hand-typed one.
#[derive(Debug, Clone)]
struct HandGear {
    p: GearParams,
    layout: Layout,
}

impl GearModel for HandGear {
    fn name(&self) -> String {
        format!("hand {}", self.layout)
    }
    fn param_names(&self) -> Vec<String> {
        GearParams::NAMES.iter().map(|s| s.to_string()).collect()
    }
    fn get(&self, name: &str) -> Option<f64> {
        self.p.get(name)
    }
    fn set(&mut self, name: &str, value: f64) -> Result<(), ModelError> {
        self.p.set(name, value);
        Ok(())
    }
    fn state_names(&self) -> Vec<String> {
        shimmy::gear::params::state_names(self.layout)
            .iter()
            .map(|s| s.to_string())
            .collect()
    }
    fn state_matrix_into(&self, a: &mut [f64]) -> Result<(), ModelError> {
        let m = hand::state_matrix(&self.p, self.layout).map_err(|e| ModelError::StateMatrix {
            model: self.name(),
            why: e.to_string(),
        })?;
        let n = m.nrows();
        for i in 0..n {
            for j in 0..n {
                a[i * n + j] = m[(i, j)];
            }
        }
        Ok(())
    }
    fn initial_state(&self) -> Vec<f64> {
        Vec::new()
    }
    fn boxed_clone(&self) -> Box<dyn GearModel> {
        Box::new(self.clone())
    }
}

fn random_state<const N: usize>() -> SVector<f64, N> {
    let mut rng = ChaCha8Rng::seed_from_u64(2024);
    SVector::from_fn(|_, _| rng.random_range(-0.1..0.1))
}

fn bench_rhs_of<const N: usize, M: OdeModel<N>>(
    c: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
    id: BenchmarkId,
    m: &M,
) {
    let x = random_state::<N>();
    let mut dx = SVector::<f64, N>::zeros();
    c.bench_with_input(id, &x, |b, x| {
        b.iter(|| {
            m.rhs(0.0, black_box(x), &mut dx);
            black_box(&dx);
        })
    });
}

fn rhs(c: &mut Criterion) {
    let mut g = c.benchmark_group("rhs");
    let (p1, p2) = (gear(Layout::S1), gear(Layout::S2));
    bench_rhs_of(
        &mut g,
        BenchmarkId::new("generated", "default"),
        &generated::<Fokker100Default>(&p1),
    );
    bench_rhs_of(
        &mut g,
        BenchmarkId::new("hand", "default"),
        &FokkerS1::new(&p1).unwrap(),
    );
    bench_rhs_of(
        &mut g,
        BenchmarkId::new("generated", "s1"),
        &generated::<Fokker100S1>(&p1),
    );
    bench_rhs_of(
        &mut g,
        BenchmarkId::new("hand", "s1"),
        &FokkerS1::new(&p1).unwrap(),
    );
    bench_rhs_of(
        &mut g,
        BenchmarkId::new("generated", "s2"),
        &generated::<Fokker100S2>(&p2),
    );
    bench_rhs_of(
        &mut g,
        BenchmarkId::new("hand", "s2"),
        &FokkerS2::new(&p2).unwrap(),
    );
    g.finish();
}

fn state_matrix(c: &mut Criterion) {
    let mut g = c.benchmark_group("state_matrix");
    let (p1, p2) = (gear(Layout::S1), gear(Layout::S2));
    // The generated side builds from its own parameter struct (filled outside the timing),
    // as the study's presets do; the hand side from `GearParams`.
    let (q0, q1, q2) = (
        generated_params::<Fokker100Default>(&p1),
        generated_params::<Fokker100S1>(&p1),
        generated_params::<Fokker100S2>(&p2),
    );
    g.bench_function(BenchmarkId::new("generated", "default"), |b| {
        b.iter(|| black_box(Fokker100Default::new(black_box(q0)).unwrap().state_matrix()))
    });
    g.bench_function(BenchmarkId::new("hand", "default"), |b| {
        b.iter(|| black_box(FokkerS1::new(black_box(&p1)).unwrap().state_matrix()))
    });
    g.bench_function(BenchmarkId::new("generated", "s1"), |b| {
        b.iter(|| black_box(Fokker100S1::new(black_box(q1)).unwrap().state_matrix()))
    });
    g.bench_function(BenchmarkId::new("hand", "s1"), |b| {
        b.iter(|| black_box(FokkerS1::new(black_box(&p1)).unwrap().state_matrix()))
    });
    g.bench_function(BenchmarkId::new("generated", "s2"), |b| {
        b.iter(|| black_box(Fokker100S2::new(black_box(q2)).unwrap().state_matrix()))
    });
    g.bench_function(BenchmarkId::new("hand", "s2"), |b| {
        b.iter(|| black_box(FokkerS2::new(black_box(&p2)).unwrap().state_matrix()))
    });
    g.finish();
}

/// The paper's ψ experiment on `m`: α(0) = 0.1 rad, output ψ, 0.5 s, band ±0.0015 rad.
fn psi_spec<const N: usize, M: StateNames>(m: &M) -> ResponseSpec<N> {
    ResponseSpec::paper(
        m.state_index("psi").unwrap(),
        m.state_index("alpha").unwrap(),
    )
    .unwrap()
}

fn bench_cost_of<const N: usize, M: LinearModel<N> + StateNames>(
    g: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
    backend: &str,
    layout: &str,
    m: &M,
) {
    let spec = psi_spec(m);
    let methods = [
        ("exact", Method::default()),
        (
            "dp5_rtol1e-8",
            Method::Dp5(Dp5Settings::with_tolerances(1e-8, 1e-12).unwrap()),
        ),
        (
            "rk4_h1e-4",
            Method::Rk4(Rk4Settings::with_step(1e-4).unwrap()),
        ),
    ];
    for (name, method) in methods {
        g.bench_function(BenchmarkId::new(format!("{backend}/{name}"), layout), |b| {
            b.iter(|| black_box(metrics::evaluate_response(m, black_box(&spec), &method).unwrap()))
        });
    }
}

fn cost_evaluation(c: &mut Criterion) {
    let mut g = c.benchmark_group("cost_evaluation");
    let (p1, p2) = (gear(Layout::S1), gear(Layout::S2));
    bench_cost_of(
        &mut g,
        "generated",
        "default",
        &generated::<Fokker100Default>(&p1),
    );
    bench_cost_of(&mut g, "hand", "default", &FokkerS1::new(&p1).unwrap());
    bench_cost_of(&mut g, "generated", "s1", &generated::<Fokker100S1>(&p1));
    bench_cost_of(&mut g, "hand", "s1", &FokkerS1::new(&p1).unwrap());
    bench_cost_of(&mut g, "generated", "s2", &generated::<Fokker100S2>(&p2));
    bench_cost_of(&mut g, "hand", "s2", &FokkerS2::new(&p2).unwrap());
    g.finish();
}

/// The study's device optimiser (`optimise_model`, as `optimise_device` calls it) on the
/// generated preset and on the hand-written reference, both behind `GearModel`.
fn optimisation(c: &mut Criterion) {
    let mut g = c.benchmark_group("optimisation");
    g.sample_size(10);
    let exp = Experiment::default();
    let settings = DeviceOptSettings::default();
    for (layout, name) in [(Layout::S1, "s1"), (Layout::S2, "s2")] {
        // optimise_device's start: the default damper, b from the settings for S2.
        let mut p = study::paper_device(Case::Default).fitted_to(&GearParams::default());
        let mut vary = vec![
            Vary::new("k", settings.k_bounds),
            Vary::new("c", settings.c_bounds),
        ];
        if layout.has_inerter() {
            p.b = settings.b_start;
            vary.push(Vary::new("b", settings.b_bounds));
        }
        let models: [(&str, Box<dyn GearModel>); 2] = [
            ("generated", shimmy::gear::preset(layout, &p).unwrap()),
            ("hand", Box::new(HandGear { p, layout })),
        ];
        for (bname, model) in &models {
            g.bench_function(BenchmarkId::new(*bname, name), |b| {
                b.iter(|| {
                    black_box(
                        device_opt::optimise_model(model.as_ref(), &vary, &exp, &settings).unwrap(),
                    )
                })
            });
        }
    }
    g.finish();
}

/// One cost evaluation (set the device values, A, the 0.5 s exact response and its ψ metrics)
/// through `GearModel`: the run-time-derived gear on the S1/S2 expressions against the
/// compiled preset, both behind the trait, and the layout path the study's optimiser uses.
fn runtime_cost(c: &mut Criterion) {
    use shimmy::gear::model::GearModel;
    use shimmy::gear::runtime::RuntimeGear;
    let mut g = c.benchmark_group("runtime_cost");
    let exp = Experiment::default()
        .resolved(&GearParams::default())
        .unwrap();
    for (layout, expr) in [
        (Layout::S1, "spring(k) | damper(c)"),
        (Layout::S2, "spring(k) | damper(c) | inerter(b)"),
    ] {
        let p = gear(layout);
        let mut runtime = RuntimeGear::new(expr).unwrap();
        let mut compiled = shimmy::gear::preset(layout, &p).unwrap();
        let dev: Vec<(&str, f64)> = [("k", p.k), ("c", p.c), ("b", p.b)]
            .into_iter()
            .filter(|(n, _)| runtime.get(n).is_some())
            .collect();
        let name = layout.name();
        g.bench_function(BenchmarkId::new("runtime", name), |b| {
            b.iter(|| {
                for (n, v) in &dev {
                    runtime.set(n, *v).unwrap();
                }
                black_box(exp.psi_of(&runtime).unwrap())
            })
        });
        g.bench_function(BenchmarkId::new("compiled", name), |b| {
            b.iter(|| {
                for (n, v) in &dev {
                    compiled.set(n, *v).unwrap();
                }
                black_box(exp.psi_of(compiled.as_ref()).unwrap())
            })
        });
        g.bench_function(BenchmarkId::new("layout", name), |b| {
            b.iter(|| black_box(exp.psi(black_box(&p), layout).unwrap()))
        });
    }
    g.finish();
}

criterion_group!(
    benches,
    rhs,
    state_matrix,
    cost_evaluation,
    optimisation,
    runtime_cost
);
criterion_main!(benches);
