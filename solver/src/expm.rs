//! The matrix exponential of a small stack matrix, for the exact propagator's Φ = e^{Bh}.
//!
//! ## The maths
//! With s = max(0, ⌈log₂ ‖X‖₁⌉), the scaled Y = X/2ˢ has ‖Y‖₁ ≤ 1, and e^X = (e^Y)^{2ˢ}. e^Y is
//! the Taylor polynomial Σ_{j≤m} Yʲ/j! with the smallest m whose tail bound
//! ‖Y‖^{m+1}/(m+1)! · e^{‖Y‖} is below ε/4 (the same rule as the in-step Taylor series of
//! [`crate::linear`], so m = 18 at ‖Y‖₁ = 1 and the truncation error is below round-off),
//! evaluated by Paterson–Stockmeyer: with the powers Y², Y³, Y⁴ formed once,
//! p(Y) = Σₖ Bₖ(Y) (Y⁴)ᵏ, each Bₖ a cubic in Y, by Horner in Y⁴. For m = 18 that is 3 + 4 = 7
//! matrix products (Horner in Y would take 18), then s squarings. (When m is a multiple of 4
//! the last block is a scalar and its product by Y⁴ could be saved; that happens only at
//! small norms, where the products are few anyway.)
//!
//! The exact propagator chooses h so that ‖Bh‖₁ ≤ θ_max ≤ 4, so s ≤ 2 (s = 0 at the default
//! θ_max = 1). Everything is on the stack: the propagator's set-up allocates nothing.
//!
//! ## Reference
//! N. J. Higham, *Functions of Matrices: Theory and Computation*, SIAM 2008, §4.2
//! (Paterson–Stockmeyer) and §10.3 (scaling and squaring).

use nalgebra::SMatrix;

use crate::guard::norm_1;
use crate::kernel::{add_scaled, mat_mul};
use crate::poly::MAX_COEFFS;

/// Block size q of the Paterson–Stockmeyer scheme: powers Y … Y^q are formed once.
const BLOCK: usize = 4;

/// The smallest Taylor degree m whose tail bound θ^{m+1}/(m+1)! · e^θ is below ε/4.
pub(crate) fn taylor_degree(theta: f64) -> usize {
    let target = 0.25 * f64::EPSILON * (-theta).exp();
    let mut term = 1.0; // θ^j / j!
    for j in 1..MAX_COEFFS {
        term *= theta / j as f64;
        if term <= target {
            return j - 1;
        }
    }
    MAX_COEFFS - 1
}

/// e^X by scaling, Paterson–Stockmeyer Taylor and squaring (module docs). X must be finite
/// with ‖X‖₁ ≤ 2⁵⁰ (the propagator's steps give ‖X‖₁ ≤ 4); larger norms are clamped to 50
/// squarings, far beyond any use here.
pub(crate) fn expm<const N: usize>(x: &SMatrix<f64, N, N>) -> SMatrix<f64, N, N> {
    let norm = norm_1(x);
    let s = if norm > 1.0 {
        (norm.log2().ceil() as i32).clamp(0, 50)
    } else {
        0
    };
    let y = (x * 2f64.powi(-s)).data.0;
    let m = taylor_degree(norm * 2f64.powi(-s)).max(1);
    // Taylor coefficients 1/j!.
    let mut coeff = [0.0; MAX_COEFFS];
    coeff[0] = 1.0;
    for j in 1..=m {
        coeff[j] = coeff[j - 1] / j as f64;
    }
    // powers[l − 1] = Yˡ for l = 1 … q (only those the degree needs).
    let mut powers = [y; BLOCK];
    for l in 2..=BLOCK.min(m) {
        powers[l - 1] = mat_mul(&powers[l - 2], &y);
    }
    // p += Bₖ(Y) = Σ_{l<q} a_{kq+l} Yˡ (the last block takes the remaining coefficients).
    let add_block = |p: &mut [[f64; N]; N], k: usize| {
        for l in 0..BLOCK {
            let j = k * BLOCK + l;
            if j > m {
                break;
            }
            if l == 0 {
                for (i, col) in p.iter_mut().enumerate() {
                    col[i] += coeff[j];
                }
            } else {
                add_scaled(p, &powers[l - 1], coeff[j]);
            }
        }
    };
    // Horner in Y^q: p = (… (B_r Y^q + B_{r−1}) Y^q + …) + B₀.
    let r = m / BLOCK;
    let mut p = [[0.0; N]; N];
    add_block(&mut p, r);
    for k in (0..r).rev() {
        p = mat_mul(&p, &powers[BLOCK - 1]);
        add_block(&mut p, k);
    }
    for _ in 0..s {
        p = mat_mul(&p, &p);
    }
    SMatrix::from_data(nalgebra::ArrayStorage(p))
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{DMatrix, Matrix2, Matrix3};

    #[test]
    fn taylor_degree_is_the_smallest_below_round_off() {
        // Independent check of the stopping rule θ^{m+1}/(m+1)! · e^θ ≤ ε/4 at θ = 1:
        // 1/19! · e = 2.2e-17 ≤ 5.6e-17 but 1/18! · e = 4.2e-16 > 5.6e-17, so m = 18.
        assert_eq!(taylor_degree(1.0), 18);
        assert_eq!(taylor_degree(0.0), 0);
        for theta in [0.1, 0.5, 1.0, 2.0, 4.0] {
            let m = taylor_degree(theta);
            let tail =
                |m: usize| (1..=m + 1).fold(1.0, |acc, j| acc * theta / j as f64) * theta.exp();
            assert!(tail(m) <= 0.25 * f64::EPSILON, "θ = {theta}, m = {m}");
            assert!(
                m == 0 || tail(m - 1) > 0.25 * f64::EPSILON,
                "θ = {theta}, m = {m}"
            );
            assert!(m < MAX_COEFFS);
        }
    }

    #[test]
    fn rotation_generator_gives_cos_and_sin() {
        // e^{[[0, −w], [w, 0]]} = [[cos w, −sin w], [sin w, cos w]], exactly known.
        for w in [0.0, 0.3, 1.0, 2.5, 4.0, 17.0] {
            let e = expm(&Matrix2::new(0.0, -w, w, 0.0));
            let (s, c) = f64::sin_cos(w);
            // Round-off only: a few ulps per product, times 2ˢ squarings at the larger w.
            let tol = 1e-15 * (1.0 + w);
            assert!((e[(0, 0)] - c).abs() < tol, "w = {w}: {}", e[(0, 0)] - c);
            assert!((e[(1, 0)] - s).abs() < tol, "w = {w}: {}", e[(1, 0)] - s);
            assert!((e[(0, 1)] + s).abs() < tol);
        }
    }

    #[test]
    fn jordan_block_gives_the_exact_nilpotent_series() {
        // X = λI + Nil with Nil the 3 × 3 shift: e^X = e^λ (I + Nil + Nil²/2), exactly known.
        for lambda in [-3.0, -0.5, 0.0, 0.7] {
            let x = Matrix3::new(lambda, 1.0, 0.0, 0.0, lambda, 1.0, 0.0, 0.0, lambda);
            let e = expm(&x);
            let el = f64::exp(lambda);
            let expect = Matrix3::new(el, el, 0.5 * el, 0.0, el, el, 0.0, 0.0, el);
            assert!(
                (e - expect).abs().max() < 4e-16 * el.max(1.0) * 4.0,
                "λ = {lambda}"
            );
        }
    }

    #[test]
    fn agrees_with_nalgebra_on_non_normal_matrices() {
        // nalgebra's scaling-and-squaring Padé (an independent algorithm) on seeded
        // non-normal 9 × 9 matrices of 1-norm up to 4: agreement to a few ulps of ‖e^X‖.
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0x2545_f491);
        let mut next = || rng.random_range(-0.5..0.5);
        for trial in 0..50 {
            let mut x = SMatrix::<f64, 9, 9>::from_fn(|_, _| next());
            // Strongly non-normal: scale the upper triangle up.
            for i in 0..9 {
                for j in i + 1..9 {
                    x[(i, j)] *= 8.0;
                }
            }
            let target = 0.25 + 3.75 * (trial as f64 / 49.0);
            x *= target / norm_1(&x);
            let ours = expm(&x);
            let theirs = DMatrix::from_column_slice(9, 9, x.as_slice()).exp();
            let scale = theirs.abs().max();
            let diff = (0..81)
                .map(|i| (ours.as_slice()[i] - theirs.as_slice()[i]).abs())
                .fold(0.0, f64::max);
            // Both are accurate to ~κ·ε; 1e-13 relative leaves room for the squarings.
            assert!(
                diff <= 1e-13 * scale,
                "trial {trial}: {diff:e} of {scale:e}"
            );
        }
    }
}
