//! Bounded Levenberg–Marquardt with Clarabel QP steps.

use nalgebra::{DMatrix, DVector};
use solver::optimise::*;

const TRUTH: [f64; 3] = [2.5, 1.3, 0.4];

fn times() -> Vec<f64> {
    (0..30).map(|i| i as f64 * 5.0 / 29.0).collect()
}

/// Noise-free data of y = a e^(−b t) + c at the true parameters.
fn data() -> Vec<f64> {
    times()
        .iter()
        .map(|t| TRUTH[0] * (-TRUTH[1] * t).exp() + TRUTH[2])
        .collect()
}

fn exp_residuals() -> ResidualFn<impl FnMut(&[f64], &mut [f64])> {
    let (ts, ys) = (times(), data());
    ResidualFn {
        num_residuals: ts.len(),
        function: move |x: &[f64], r: &mut [f64]| {
            for ((ri, t), y) in r.iter_mut().zip(&ts).zip(&ys) {
                *ri = x[0] * (-x[1] * t).exp() + x[2] - y;
            }
        },
    }
}

fn space(b_upper: f64) -> Space {
    Space::new(vec![
        Variable::log("a", 0.1, 10.0),
        Variable::log("b", 0.01, b_upper),
        Variable::linear("c", -1.0, 1.0),
    ])
    .unwrap()
}

#[test]
fn recovers_exponential_parameters_from_noise_free_data() {
    let r = least_squares(
        &mut exp_residuals(),
        &space(10.0),
        &[1.0, 0.5, 0.0],
        &LeastSquaresSettings::default(),
    )
    .unwrap();
    assert!(
        matches!(
            r.status,
            LeastSquaresStatus::Gradient | LeastSquaresStatus::Step | LeastSquaresStatus::Cost
        ),
        "{:?}",
        r.status
    );
    // Zero-residual problem: Gauss–Newton converges quadratically to the exact parameters; the
    // brief asks for 1e-6 relative.
    for (x, t) in r.x.iter().zip(TRUTH) {
        assert!(((x - t) / t).abs() < 1e-6, "{:?}", r.x);
    }
    assert!(r.cost < 1e-12);
    // Three well-determined parameters: full rank, all singular values clearly nonzero.
    assert_eq!(r.singular_values.len(), 3);
    assert!(
        r.singular_values[2] > 1e-3 * r.singular_values[0],
        "{:?}",
        r.singular_values
    );
    assert!(r.std_errors.is_some());
}

#[test]
fn respects_an_active_bound() {
    // With b ≤ 1 (truth 1.3) the solution has b = 1 and is then linear in (a, c): solve that
    // linear least-squares problem independently by the normal equations and compare.
    let r = least_squares(
        &mut exp_residuals(),
        &space(1.0),
        &[1.0, 0.5, 0.0],
        &LeastSquaresSettings::default(),
    )
    .unwrap();
    assert!(r.x[1] <= 1.0);
    // The bound is reached to the QP's interior-point margin.
    assert!((r.x[1] - 1.0).abs() < 1e-8, "{:?}", r.x);
    let (ts, ys) = (times(), data());
    let a = DMatrix::from_fn(
        ts.len(),
        2,
        |i, j| if j == 0 { (-ts[i]).exp() } else { 1.0 },
    );
    let y = DVector::from_column_slice(&ys);
    let sol = (a.transpose() * &a)
        .lu()
        .solve(&(a.transpose() * y))
        .unwrap();
    // 1e-6 relative: b's 1e-8 offset from its bound moves (a, c) by ~1e-8 as well.
    assert!(
        ((r.x[0] - sol[0]) / sol[0]).abs() < 1e-6,
        "{:?} vs {sol}",
        r.x
    );
    assert!(
        ((r.x[2] - sol[1]) / sol[1]).abs() < 1e-6,
        "{:?} vs {sol}",
        r.x
    );
}

#[test]
fn global_start_then_lm_still_recovers() {
    let settings = LeastSquaresSettings::builder()
        .global_start(
            PatternSearchSettings::builder()
                .mesh_tolerance(1e-3)
                .build()
                .unwrap(),
        )
        .build()
        .unwrap();
    let r = least_squares(
        &mut exp_residuals(),
        &space(10.0),
        &[0.2, 5.0, -0.9],
        &settings,
    )
    .unwrap();
    for (x, t) in r.x.iter().zip(TRUTH) {
        assert!(((x - t) / t).abs() < 1e-6, "{:?}", r.x);
    }
}

#[test]
fn unidentifiable_product_shows_a_zero_singular_value() {
    // r = p q t − 2 t: only the product p q is determined, so J has rank 1.
    let mut res = ResidualFn {
        num_residuals: 5,
        function: |x: &[f64], r: &mut [f64]| {
            for (i, ri) in r.iter_mut().enumerate() {
                let t = i as f64;
                *ri = x[0] * x[1] * t - 2.0 * t;
            }
        },
    };
    let sp = Space::new(vec![
        Variable::linear("p", 0.1, 10.0),
        Variable::linear("q", 0.1, 10.0),
    ])
    .unwrap();
    let r = least_squares(&mut res, &sp, &[1.0, 1.0], &LeastSquaresSettings::default()).unwrap();
    assert!((r.x[0] * r.x[1] - 2.0).abs() < 1e-8, "{:?}", r.x);
    // J = t · (q, p) scaled by the widths: one nonzero singular value; the other is zero up to
    // finite-difference round-off (~1e-10 relative).
    assert!(
        r.singular_values[1] < 1e-6 * r.singular_values[0],
        "{:?}",
        r.singular_values
    );
    assert!(r.std_errors.is_none());
}

#[test]
fn bad_input_is_a_typed_error() {
    let e = LeastSquaresSettings::builder()
        .gradient_tolerance(0.0)
        .build()
        .unwrap_err();
    assert!(matches!(
        e,
        OptimError::InvalidSetting {
            name: "gradient_tolerance",
            ..
        }
    ));
    let e = least_squares(
        &mut exp_residuals(),
        &space(10.0),
        &[20.0, 0.5, 0.0],
        &LeastSquaresSettings::default(),
    )
    .unwrap_err();
    assert!(matches!(&e, OptimError::StartOutsideBounds { variable, .. } if variable == "a"));
}

#[test]
fn non_finite_start_residuals_are_a_status() {
    let mut res = ResidualFn {
        num_residuals: 2,
        function: |_: &[f64], r: &mut [f64]| r.fill(f64::NAN),
    };
    let sp = Space::new(vec![Variable::linear("p", 0.0, 1.0)]).unwrap();
    let r = least_squares(&mut res, &sp, &[0.5], &LeastSquaresSettings::default()).unwrap();
    assert_eq!(r.status, LeastSquaresStatus::NonFiniteStart);
    assert_eq!(r.evaluations, 1);
}
