//! One full cost evaluation (0.5 s response of the 8-state gear + all metrics), by each method.

#[path = "../tests/common/gear.rs"]
mod gear;

use criterion::{Criterion, criterion_group, criterion_main};
use gear::{ALPHA, Gear, PSI};
use nalgebra::{SMatrix, SVector};
use solver::{
    Dp5Settings, ExactSettings, Method, OdeModel, ResponseSpec, Rk4Settings,
    evaluate_response_exact, evaluate_response_ode,
};
use std::hint::black_box;

struct Lti(SMatrix<f64, 8, 8>);
impl OdeModel<8> for Lti {
    fn rhs(&self, _t: f64, x: &SVector<f64, 8>, dx: &mut SVector<f64, 8>) {
        *dx = self.0 * x;
    }
}

fn bench(c: &mut Criterion) {
    let a = Gear::default().state_matrix();
    let spec = ResponseSpec::<8>::paper(PSI, ALPHA).unwrap();
    let exact = ExactSettings::default();
    c.bench_function("evaluate_response exact (8 states, 0.5 s)", |b| {
        b.iter(|| evaluate_response_exact(black_box(&a), black_box(&spec), &exact).unwrap())
    });
    // Including the construction of A, as an optimiser's cost evaluation does.
    c.bench_function("build A + evaluate_response exact", |b| {
        b.iter(|| {
            let g = Gear {
                k: black_box(1.85e5),
                ..Gear::default()
            };
            evaluate_response_exact(&g.state_matrix(), &spec, &exact).unwrap()
        })
    });
    c.bench_function("ExactPropagator::new only", |b| {
        b.iter(|| solver::ExactPropagator::new(black_box(&a), 0.5, &exact).unwrap())
    });
    let prop = solver::ExactPropagator::new(&a, 0.5, &exact).unwrap();
    c.bench_function("run_output, no metrics", |b| {
        b.iter(|| {
            let mut acc = 0.0;
            prop.run_output(&spec.x0, &spec.output, |s| acc += s.coeffs()[3])
                .unwrap();
            acc
        })
    });
    let model = Lti(a);
    let dp5 = Method::Dp5(Dp5Settings::with_tolerances(1e-8, 1e-11).unwrap());
    c.bench_function("evaluate_response dp5 rtol 1e-8", |b| {
        b.iter(|| evaluate_response_ode(black_box(&model), &spec, &dp5).unwrap())
    });
    let rk4 = Method::Rk4(Rk4Settings::with_step(1e-4).unwrap());
    c.bench_function("evaluate_response rk4 h 1e-4", |b| {
        b.iter(|| evaluate_response_ode(black_box(&model), &spec, &rk4).unwrap())
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
