//! Eigenvalues of a small real matrix on the stack: Hessenberg reduction, then Francis
//! double-shift QR, with no heap allocation (the modal evaluator's hot path).
//!
//! ## The maths
//! 1. Reduction to upper Hessenberg form H = L⁻¹ B L by stabilised elementary similarity
//!    transformations (Gaussian elimination with row/column interchanges, EISPACK `elmhes`):
//!    every multiplier is at most 1 in magnitude, which is what makes it stable on a balanced B.
//! 2. The real eigenvalues and conjugate pairs of H by the implicit double-shift QR iteration
//!    (Francis; EISPACK `hqr`): each sweep chases a 3 × 1 Householder bulge down the Hessenberg
//!    band; a subdiagonal entry is set to zero once it is below round-off against its diagonal
//!    neighbours, |h_{l,l−1}| + s = s with s = |h_{l−1,l−1}| + |h_{l,l}|, which splits off a 1 × 1
//!    (real) or 2 × 2 (pair) block. Exceptional shifts at iterations 10 and 20 break cycles.
//!
//! The QR iteration is backward stable: the computed eigenvalues are exact for some B + E
//! with ‖E‖ ~ ε‖B‖. Each eigenvalue gets at most [`MAX_QR_ITERATIONS`] sweeps, so the loop is
//! bounded; past that [`real_eigenvalues`] returns `None`.

use nalgebra::{Complex, SMatrix};

/// Largest number of QR sweeps spent on one eigenvalue (EISPACK's limit).
pub const MAX_QR_ITERATIONS: usize = 30;

/// The eigenvalues of `b` as (re, im); conjugate pairs are adjacent, the member with
/// im > 0 first, and the two are exact conjugates. `None` if an eigenvalue needs more than
/// [`MAX_QR_ITERATIONS`] sweeps or a value is not finite.
///
/// `b` should be balanced first (its entries within about 10^±150, so that products of two
/// entries stay finite).
pub(crate) fn real_eigenvalues<const N: usize>(
    b: &SMatrix<f64, N, N>,
) -> Option<[Complex<f64>; N]> {
    // Row-major working copy, 1-based through `at!` so the classical index algebra reads as
    // written in EISPACK.
    let mut a = [[0.0f64; N]; N];
    for (i, row) in a.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v = b[(i, j)];
        }
    }
    macro_rules! at {
        ($i:expr, $j:expr) => {
            a[$i - 1][$j - 1]
        };
    }
    let n = N;

    // 1. elmhes.
    for m in 2..n {
        let mut x = 0.0f64;
        let mut i = m;
        for j in m..=n {
            if at!(j, m - 1).abs() > x.abs() {
                x = at!(j, m - 1);
                i = j;
            }
        }
        if i != m {
            for j in (m - 1)..=n {
                let t = at!(i, j);
                at!(i, j) = at!(m, j);
                at!(m, j) = t;
            }
            for j in 1..=n {
                let t = at!(j, i);
                at!(j, i) = at!(j, m);
                at!(j, m) = t;
            }
        }
        if x != 0.0 {
            for i in (m + 1)..=n {
                let mut y = at!(i, m - 1);
                if y != 0.0 {
                    y /= x;
                    at!(i, m - 1) = y;
                    for j in m..=n {
                        at!(i, j) -= y * at!(m, j);
                    }
                    for j in 1..=n {
                        at!(j, m) += y * at!(j, i);
                    }
                }
            }
        }
    }
    // The multipliers elmhes leaves below the subdiagonal are not part of H.
    for i in 3..=n {
        for j in 1..=(i - 2) {
            at!(i, j) = 0.0;
        }
    }

    // 2. hqr.
    let mut wr = [0.0f64; N];
    let mut wi = [0.0f64; N];
    let mut anorm = 0.0;
    for i in 1..=n {
        for j in i.saturating_sub(1).max(1)..=n {
            anorm += at!(i, j).abs();
        }
    }
    if !anorm.is_finite() {
        return None;
    }
    let mut nn = n;
    let mut t = 0.0;
    while nn >= 1 {
        let mut its = 0;
        loop {
            // Look for a single small subdiagonal element.
            let mut l = nn;
            while l >= 2 {
                let mut s = at!(l - 1, l - 1).abs() + at!(l, l).abs();
                if s == 0.0 {
                    s = anorm;
                }
                if at!(l, l - 1).abs() + s == s {
                    at!(l, l - 1) = 0.0;
                    break;
                }
                l -= 1;
            }
            let mut x = at!(nn, nn);
            if l == nn {
                // One root found.
                wr[nn - 1] = x + t;
                wi[nn - 1] = 0.0;
                nn -= 1;
                break;
            }
            let mut y = at!(nn - 1, nn - 1);
            let mut w = at!(nn, nn - 1) * at!(nn - 1, nn);
            if l == nn - 1 {
                // Two roots found.
                let p = 0.5 * (y - x);
                let q = p * p + w;
                let z = q.abs().sqrt();
                x += t;
                if q >= 0.0 {
                    let z = p + z.copysign(p);
                    wr[nn - 2] = x + z;
                    wr[nn - 1] = if z != 0.0 { x - w / z } else { x + z };
                    wi[nn - 2] = 0.0;
                    wi[nn - 1] = 0.0;
                } else {
                    wr[nn - 2] = x + p;
                    wr[nn - 1] = x + p;
                    wi[nn - 2] = z;
                    wi[nn - 1] = -z;
                }
                nn = nn.saturating_sub(2);
                break;
            }
            if its == MAX_QR_ITERATIONS {
                return None;
            }
            if its == 10 || its == 20 {
                // Exceptional shift.
                t += x;
                for i in 1..=nn {
                    at!(i, i) -= x;
                }
                let s = at!(nn, nn - 1).abs() + at!(nn - 1, nn - 2).abs();
                x = 0.75 * s;
                y = x;
                w = -0.4375 * s * s;
            }
            its += 1;
            // Form the shift and look for two consecutive small subdiagonal elements.
            let (mut p, mut q, mut r);
            let mut m = nn - 2;
            loop {
                let z = at!(m, m);
                let rr = x - z;
                let ss = y - z;
                p = (rr * ss - w) / at!(m + 1, m) + at!(m, m + 1);
                q = at!(m + 1, m + 1) - z - rr - ss;
                r = at!(m + 2, m + 1);
                let s = p.abs() + q.abs() + r.abs();
                p /= s;
                q /= s;
                r /= s;
                if m == l {
                    break;
                }
                let u = at!(m, m - 1).abs() * (q.abs() + r.abs());
                let v = p.abs() * (at!(m - 1, m - 1).abs() + z.abs() + at!(m + 1, m + 1).abs());
                if u + v == v {
                    break;
                }
                m -= 1;
            }
            if !(p.is_finite() && q.is_finite() && r.is_finite()) {
                return None;
            }
            for i in (m + 2)..=nn {
                at!(i, i - 2) = 0.0;
                if i != m + 2 {
                    at!(i, i - 3) = 0.0;
                }
            }
            // The double QR step on rows l..nn and columns m..nn.
            let mut k = m;
            while k < nn {
                if k != m {
                    p = at!(k, k - 1);
                    q = at!(k + 1, k - 1);
                    r = if k != nn - 1 { at!(k + 2, k - 1) } else { 0.0 };
                    x = p.abs() + q.abs() + r.abs();
                    if x != 0.0 {
                        p /= x;
                        q /= x;
                        r /= x;
                    }
                }
                let s = (p * p + q * q + r * r).sqrt().copysign(p);
                if s != 0.0 {
                    if k == m {
                        if l != m {
                            at!(k, k - 1) = -at!(k, k - 1);
                        }
                    } else {
                        at!(k, k - 1) = -s * x;
                    }
                    p += s;
                    x = p / s;
                    y = q / s;
                    let z = r / s;
                    q /= p;
                    r /= p;
                    for j in k..=nn {
                        let mut pp = at!(k, j) + q * at!(k + 1, j);
                        if k != nn - 1 {
                            pp += r * at!(k + 2, j);
                            at!(k + 2, j) -= pp * z;
                        }
                        at!(k + 1, j) -= pp * y;
                        at!(k, j) -= pp * x;
                    }
                    let mmin = if nn < k + 3 { nn } else { k + 3 };
                    for i in l..=mmin {
                        let mut pp = x * at!(i, k) + y * at!(i, k + 1);
                        if k != nn - 1 {
                            pp += z * at!(i, k + 2);
                            at!(i, k + 2) -= pp * r;
                        }
                        at!(i, k + 1) -= pp * q;
                        at!(i, k) -= pp;
                    }
                }
                k += 1;
            }
            if l >= nn - 1 {
                break;
            }
        }
    }
    let out: [Complex<f64>; N] = std::array::from_fn(|k| Complex::new(wr[k], wi[k]));
    if out.iter().all(|z| z.re.is_finite() && z.im.is_finite()) {
        Some(out)
    } else {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sorted(mut v: Vec<Complex<f64>>) -> Vec<Complex<f64>> {
        v.sort_by(|a, b| a.re.total_cmp(&b.re).then(a.im.total_cmp(&b.im)));
        v
    }

    #[test]
    fn companion_matrix_roots() {
        // x⁴ − 10x³ + 35x² − 50x + 24 = (x−1)(x−2)(x−3)(x−4): companion matrix, known roots.
        let b = SMatrix::<f64, 4, 4>::new(
            10.0, -35.0, 50.0, -24.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0,
        );
        let ev = sorted(real_eigenvalues(&b).unwrap().to_vec());
        for (k, z) in ev.iter().enumerate() {
            // Roots of a well-separated quartic: error ~ ε‖B‖ times a condition of ~10³.
            assert!((z.re - (k + 1) as f64).abs() < 1e-11 && z.im == 0.0, "{z}");
        }
    }

    #[test]
    fn rotation_blocks_give_exact_conjugate_pairs() {
        // Block diagonal [[−1, 5], [−5, −1]] ⊕ [[−2, 3], [−3, −2]] ⊕ [−7], mixed by a fixed
        // similarity so that the QR sweeps have work to do; eigenvalues −1 ± 5i, −2 ± 3i, −7.
        let d = SMatrix::<f64, 5, 5>::from_row_slice(&[
            -1.0, 5.0, 0.0, 0.0, 0.0, -5.0, -1.0, 0.0, 0.0, 0.0, 0.0, 0.0, -2.0, 3.0, 0.0, 0.0,
            0.0, -3.0, -2.0, 0.0, 0.0, 0.0, 0.0, 0.0, -7.0,
        ]);
        let s = SMatrix::<f64, 5, 5>::from_fn(|i, j| {
            if i == j {
                2.0
            } else {
                0.3 * (i + 2 * j) as f64 / 7.0
            }
        });
        let b = s * d * s.try_inverse().unwrap();
        let ev = real_eigenvalues(&b).unwrap();
        for k in 0..5 {
            if ev[k].im > 0.0 {
                assert_eq!(ev[k + 1], ev[k].conj());
            }
        }
        let want = [
            Complex::new(-7.0, 0.0),
            Complex::new(-2.0, -3.0),
            Complex::new(-2.0, 3.0),
            Complex::new(-1.0, -5.0),
            Complex::new(-1.0, 5.0),
        ];
        for (z, w) in sorted(ev.to_vec()).iter().zip(want) {
            // Well-conditioned eigenvalues of a matrix of norm ~10: 1e-12 absolute.
            assert!((z - w).norm() < 1e-12, "{z} vs {w}");
        }
    }

    #[test]
    fn non_finite_input_is_none_not_a_hang() {
        let mut b = SMatrix::<f64, 3, 3>::identity();
        b[(1, 2)] = f64::NAN;
        assert!(real_eigenvalues(&b).is_none());
        let z = SMatrix::<f64, 3, 3>::zeros();
        assert_eq!(real_eigenvalues(&z).unwrap(), [Complex::new(0.0, 0.0); 3]);
    }
}
