//! The minimax refinement on the hand-written Fokker 100 gear (tests/common/gear.rs): S1 (k, c),
//! S2 (k, c, b) and their † variants with the second-peak bound, with ∂A/∂p derived by hand
//! (A is affine in k and in 1/c resp. 1/b) and checked against central differences; the piece
//! gradients against central differences of the piece values; the certified optima against
//! seeded random samples evaluated by the independent exact propagator.

use crate::common::gear;

use gear::{ALPHA, Gear, PSI};
use nalgebra::SMatrix;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use solver::optimise::*;
use solver::{ExactSettings, ResponseSpec, SolverError, evaluate_response_exact};

/// The paper's settling limit, s, and the † second-peak bounds of README.md (rad).
const T_SETTLE_MAX: f64 = 0.110;
const S1_DAGGER_BOUND: f64 = 0.00227;
const S2_DAGGER_BOUND: f64 = 0.00604;

fn s1(x: &[f64]) -> Result<MatrixAndDerivatives<8>, SolverError> {
    let g = Gear {
        k: x[0],
        c: x[1],
        ..Gear::default()
    };
    let mut dk = SMatrix::<f64, 8, 8>::zeros();
    dk[(7, 7)] = -1.0 / g.c;
    let mut dc = SMatrix::<f64, 8, 8>::zeros();
    dc[(7, PSI)] = -g.k_psi / (g.c * g.c);
    dc[(7, 7)] = (g.k_psi + g.k) / (g.c * g.c);
    Ok((g.state_matrix(), vec![dk, dc]))
}

fn s2(x: &[f64]) -> Result<MatrixAndDerivatives<9>, SolverError> {
    let g = Gear {
        k: x[0],
        c: x[1],
        ..Gear::default()
    };
    let b = x[2];
    let mut dk = SMatrix::<f64, 9, 9>::zeros();
    dk[(8, 7)] = -1.0 / b;
    let mut dc = SMatrix::<f64, 9, 9>::zeros();
    dc[(8, 8)] = -1.0 / b;
    let mut db = SMatrix::<f64, 9, 9>::zeros();
    db[(8, PSI)] = -g.k_psi / (b * b);
    db[(8, 7)] = (g.k_psi + g.k) / (b * b);
    db[(8, 8)] = g.c / (b * b);
    Ok((g.state_matrix_s2(b), vec![dk, dc, db]))
}

fn space(n: usize) -> Space {
    let mut v = vec![Variable::log("k", 1e3, 1e8), Variable::log("c", 1e2, 1e6)];
    if n == 3 {
        v.push(Variable::log("b", 1.0, 1e4));
    }
    Space::new(v).unwrap()
}

/// Central differences of the hand ∂A/∂p: A is affine in k and rational in c and b, so a
/// relative step of 1e-6 leaves a truncation error ~1e-12 relative, far below the 1e-6 bar.
#[test]
fn hand_state_matrix_derivatives_match_central_differences() {
    let check = |f: &dyn Fn(&[f64]) -> Vec<f64>, x: &[f64], d: &[Vec<f64>]| {
        for j in 0..x.len() {
            let h = 1e-6 * x[j];
            let (mut xp, mut xm) = (x.to_vec(), x.to_vec());
            xp[j] += h;
            xm[j] -= h;
            let (fp, fm) = (f(&xp), f(&xm));
            for (i, di) in d[j].iter().enumerate() {
                let fd = (fp[i] - fm[i]) / (2.0 * h);
                assert!(
                    (fd - di).abs() <= 1e-6 * (1.0 + di.abs()),
                    "p{j} entry {i}: {fd} vs {di}"
                );
            }
        }
    };
    let x = [1.7e5, 1.8e4];
    let (_, d) = s1(&x).unwrap();
    let d: Vec<Vec<f64>> = d.iter().map(|m| m.as_slice().to_vec()).collect();
    check(&|x| s1(x).unwrap().0.as_slice().to_vec(), &x, &d);
    let x = [4.0e6, 1.7e4, 460.0];
    let (_, d) = s2(&x).unwrap();
    let d: Vec<Vec<f64>> = d.iter().map(|m| m.as_slice().to_vec()).collect();
    check(&|x| s2(x).unwrap().0.as_slice().to_vec(), &x, &d);
}

/// Exact piece gradients (envelope theorem at the extrema) against central differences of the
/// re-evaluated pieces, matched by kind and branch and nearest time. The extremum moves by
/// O(h) and y′ = 0 there, so its value changes by O(h²) beyond the gradient: with a relative
/// step 1e-5 the difference quotient is good to ~1e-8 relative; the bar is 1e-5 of the largest
/// gradient entry.
#[test]
fn piece_gradients_match_central_differences() {
    let spec = ResponseSpec::<8>::paper(PSI, ALPHA).unwrap();
    let mut p = ResponseMinimax::new(spec, s1);
    p.settling_limit = Some(T_SETTLE_MAX);
    p.second_peak_max = Some(S1_DAGGER_BOUND);
    let x = [1.7e5, 1.8e4];
    let mut base = Vec::new();
    p.evaluate(&x, &mut base).unwrap();
    assert!(
        base.iter()
            .filter(|q| q.kind == PieceKind::Extremum)
            .count()
            >= 3
    );
    assert!(base.iter().any(|q| q.kind == PieceKind::SecondPeak));
    assert!(base.iter().any(|q| q.kind == PieceKind::SettlingLimit));
    let gmax = base
        .iter()
        .flat_map(|q| q.gradient.iter().zip(&x).map(|(g, xj)| (g * xj).abs()))
        .fold(0.0, f64::max);
    for j in 0..2 {
        let h = 1e-5 * x[j];
        let (mut xp, mut xm) = (x.to_vec(), x.to_vec());
        xp[j] += h;
        xm[j] -= h;
        let (mut pp, mut pm) = (Vec::new(), Vec::new());
        p.evaluate(&xp, &mut pp).unwrap();
        p.evaluate(&xm, &mut pm).unwrap();
        for q in &base {
            let near = |list: &[Piece]| {
                list.iter()
                    .filter(|r| r.kind == q.kind && r.branch == q.branch && r.role == q.role)
                    .min_by(|a, b| {
                        (a.time.unwrap() - q.time.unwrap())
                            .abs()
                            .total_cmp(&(b.time.unwrap() - q.time.unwrap()).abs())
                    })
                    .map(|r| r.value)
                    .unwrap()
            };
            let fd = (near(&pp) - near(&pm)) / (2.0 * h);
            // Gradients per unit of relative change of p, to compare across k and c.
            let (fd, ex) = (fd * x[j], q.gradient[j] * x[j]);
            assert!(
                (fd - ex).abs() <= 1e-5 * gmax,
                "{:?} t={:?} p{j}: fd {fd} vs exact {ex}",
                q.kind,
                q.time
            );
        }
    }
}

/// Peak and feasibility by the exact propagator (independent of the modal path and of the
/// pieces): (ψ_peak, t_settle ≤ t_max and second peak ≤ bound), both within the refinement's
/// constraint tolerance 1e-6 relative (band and bound widened by 1e-6), the feasibility the
/// certificate claims.
fn exact_check<const N: usize>(a: &SMatrix<f64, N, N>, bound: Option<f64>) -> (f64, bool) {
    let mut spec = ResponseSpec::<N>::paper(PSI, ALPHA).unwrap();
    spec.band *= 1.0 + 1e-6;
    let m = evaluate_response_exact(a, &spec, &ExactSettings::default()).unwrap();
    let settles = m.settling_time().is_some_and(|t| t <= T_SETTLE_MAX);
    let second = bound.is_none_or(|b| m.second_peak <= b * (1.0 + 1e-6));
    (m.peak, settles && second)
}

fn run_case<const N: usize>(
    name: &str,
    matrices: fn(&[f64]) -> Result<MatrixAndDerivatives<N>, SolverError>,
    start: &[f64],
    bound: Option<f64>,
) -> MinimaxResult {
    let spec = ResponseSpec::<N>::paper(PSI, ALPHA).unwrap();
    let mut p = ResponseMinimax::new(spec, matrices);
    p.settling_limit = Some(T_SETTLE_MAX);
    p.second_peak_max = bound;
    let r = minimax_refine(&mut p, &space(N - 6), start, &MinimaxSettings::default()).unwrap();
    if std::env::var("MINIMAX_TRACE").is_ok() {
        for t in &r.trace {
            eprintln!("  {t:?}");
        }
    }
    eprintln!(
        "{name}: {:?} F {:.9} -> {:.9} in {} QPs at {:?}; cert {:?}",
        r.status,
        r.f_start,
        r.f,
        r.iterations,
        r.x,
        r.certificate
            .as_ref()
            .map(|c| (c.stationarity, c.complementarity, &c.pieces))
    );
    r
}

/// Never worse than a feasible start, never less feasible than an infeasible one.
fn never_worse(name: &str, r: &MinimaxResult) {
    if r.violation_start <= 1e-6 {
        assert!(
            r.f <= r.f_start && r.max_violation <= 1e-6,
            "{name}: {r:#?}"
        );
    } else {
        assert!(r.max_violation < r.violation_start, "{name}: {r:#?}");
    }
}

/// No point of `samples` seeded uniform samples in a ±5 % box around `x` is feasible and better
/// than F(x) by more than 1e-9 relative, by the exact propagator (independent of the modal path
/// and of the refinement; its metrics agree with the modal ones to 1e-10, tests/modal.rs).
fn box_check<const N: usize>(
    name: &str,
    matrices: fn(&[f64]) -> Result<MatrixAndDerivatives<N>, SolverError>,
    x: &[f64],
    bound: Option<f64>,
    samples: usize,
) {
    let (f_opt, feasible) = exact_check(&matrices(x).unwrap().0, bound);
    assert!(
        feasible,
        "{name}: the certified optimum is infeasible by the propagator"
    );
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let mut feasible_samples = 0;
    for _ in 0..samples {
        let y: Vec<f64> = x
            .iter()
            .map(|&v| v * rng.random_range(0.95..1.05))
            .collect();
        let (f, ok) = exact_check(&matrices(&y).unwrap().0, bound);
        feasible_samples += usize::from(ok);
        assert!(
            !(ok && f < f_opt * (1.0 - 1e-9)),
            "{name}: {y:?} is feasible with {f} < {f_opt}"
        );
    }
    // The check means something only if the box holds feasible points to compare with.
    assert!(
        feasible_samples >= samples / 100,
        "{name}: {feasible_samples} feasible samples"
    );
    eprintln!("{name}: {feasible_samples} of {samples} samples feasible, none better");
}

/// Issue 11 item 3 on the hand copy, S1 and S1†, from the shipped optima rounded to three
/// digits (README.md; the hand copy is not the shipped gear, so these are near-optimal starts,
/// infeasible here by a little): Converged, certificate ≤ 1e-6, ≤ 30 QPs, never worse, and the
/// 10 000-sample ±5 % box check.
#[test]
fn s1_and_s1_dagger_are_certified_local_optima() {
    for (name, start, bound) in [
        ("S1", [1.68e5, 1.82e4], None),
        ("S1†", [7.63e4, 1.30e4], Some(S1_DAGGER_BOUND)),
    ] {
        let r = run_case(name, s1, &start, bound);
        assert_eq!(r.status, MinimaxStatus::Converged, "{name}: {r:#?}");
        let c = r.certificate.as_ref().unwrap();
        assert!(
            c.stationarity <= 1e-6 && c.complementarity <= 1e-6,
            "{name}: {c:#?}"
        );
        assert!(
            r.max_violation <= 1e-6 && r.iterations <= 30,
            "{name}: {r:#?}"
        );
        never_worse(name, &r);
        box_check(name, s1, &r.x, bound, 10_000);
    }
}

/// S2 (3 parameters, from the rounded shipped optimum): certified and box-checked like S1.
#[test]
fn s2_is_a_certified_local_optimum() {
    let r = run_case("S2", s2, &[4.01e6, 1.71e4, 459.5], None);
    assert_eq!(r.status, MinimaxStatus::Converged, "S2: {r:#?}");
    let c = r.certificate.as_ref().unwrap();
    assert!(
        c.stationarity <= 1e-6 && c.complementarity <= 1e-6,
        "S2: {c:#?}"
    );
    assert!(r.max_violation <= 1e-6 && r.iterations <= 30);
    never_worse("S2", &r);
    box_check("S2", s2, &r.x, None, 10_000);
}

/// S2†: the refinement does NOT reach the certificate within 30 QPs. It follows a curved valley
/// along the settling and second-peak limits (multipliers ~1e-5) with steps ≤ 5e-4 scaled; at
/// twice that, the constraint curvature the linearisation misses breaks feasibility even after
/// the second-order correction. What must hold anyway: a named status (here MaxIterations), F
/// decreasing once feasible, never less feasible than the start.
#[test]
fn s2_dagger_is_never_worse_but_not_certified() {
    let r = run_case("S2†", s2, &[7.40e5, 1.27e4, 146.3], Some(S2_DAGGER_BOUND));
    never_worse("S2†", &r);
    assert!(r.max_violation <= 1e-6 && r.iterations <= 30);
    assert_eq!(r.status, MinimaxStatus::MaxIterations);
}
