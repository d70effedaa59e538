//! The dense kernels of the exact path (M z for a column-major M × N array, the product of two
//! N × N arrays, and acc += f·M), with the same results on every x86-64 CPU and twice the width
//! where the CPU has AVX2.
//!
//! ## Why a second compilation
//! The crate is compiled for baseline x86-64 (SSE2: two f64 lanes). The kernels are axpys of
//! constant length (column j of M times zⱼ added to the result) or entrywise, so each lane is its own
//! running sum in a fixed order: compiled for AVX2 (four lanes) they do exactly the same
//! multiplications and additions in the same order, only more per instruction, and the
//! results are identical bit for bit (Rust never fuses a·b + c into an FMA by itself). The
//! AVX2 copy is chosen at run time (`is_x86_feature_detected!`, cached by the standard
//! library); other targets and CPUs use the baseline copy.

/// M z: Σⱼ (column j) zⱼ, in column order.
#[inline(always)]
fn cols_times_body<const M: usize, const N: usize>(cols: &[[f64; M]; N], z: &[f64; N]) -> [f64; M] {
    let mut out = [0.0; M];
    for (col, &zj) in cols.iter().zip(z) {
        for (o, &c) in out.iter_mut().zip(col) {
            *o += c * zj;
        }
    }
    out
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn cols_times_avx2<const M: usize, const N: usize>(cols: &[[f64; M]; N], z: &[f64; N]) -> [f64; M] {
    cols_times_body(cols, z)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn mat_mul_avx2<const N: usize>(a: &[[f64; N]; N], b: &[[f64; N]; N]) -> [[f64; N]; N] {
    std::array::from_fn(|j| cols_times_body(a, &b[j]))
}

/// M z for a column-major M × N array (`cols[j]` is column j).
#[inline]
pub(crate) fn cols_times<const M: usize, const N: usize>(
    cols: &[[f64; M]; N],
    z: &[f64; N],
) -> [f64; M] {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has AVX2, checked on the line above.
        return unsafe { cols_times_avx2(cols, z) };
    }
    cols_times_body(cols, z)
}

/// A B for column-major N × N arrays: column j of the product is A times column j of B.
#[inline]
pub(crate) fn mat_mul<const N: usize>(a: &[[f64; N]; N], b: &[[f64; N]; N]) -> [[f64; N]; N] {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has AVX2, checked on the line above.
        return unsafe { mat_mul_avx2(a, b) };
    }
    std::array::from_fn(|j| cols_times_body(a, &b[j]))
}

/// acc += f · m entrywise (one product and one sum per entry: the order cannot differ).
#[inline(always)]
fn add_scaled_body<const M: usize, const N: usize>(
    acc: &mut [[f64; M]; N],
    m: &[[f64; M]; N],
    f: f64,
) {
    for (ac, mc) in acc.iter_mut().zip(m) {
        for (a, &v) in ac.iter_mut().zip(mc) {
            *a += f * v;
        }
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn add_scaled_avx2<const M: usize, const N: usize>(
    acc: &mut [[f64; M]; N],
    m: &[[f64; M]; N],
    f: f64,
) {
    add_scaled_body(acc, m, f)
}

/// acc += f · m, entrywise.
#[inline]
pub(crate) fn add_scaled<const M: usize, const N: usize>(
    acc: &mut [[f64; M]; N],
    m: &[[f64; M]; N],
    f: f64,
) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has AVX2, checked on the line above.
        return unsafe { add_scaled_avx2(acc, m, f) };
    }
    add_scaled_body(acc, m, f)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn both_copies_agree_bit_for_bit() {
        // Seeded values of all magnitudes: the AVX2 copy must do the same arithmetic.
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0x9e37_79b9);
        let mut next = || rng.random_range(-0.5..0.5) * 10f64.powi(rng.random_range(-6..=6));
        let a: [[f64; 9]; 9] = std::array::from_fn(|_| std::array::from_fn(|_| next()));
        let b: [[f64; 9]; 9] = std::array::from_fn(|_| std::array::from_fn(|_| next()));
        let c: [[f64; 24]; 9] = std::array::from_fn(|_| std::array::from_fn(|_| next()));
        let z: [f64; 9] = std::array::from_fn(|_| next());
        let base_mm: [[f64; 9]; 9] = std::array::from_fn(|j| cols_times_body(&a, &b[j]));
        assert_eq!(mat_mul(&a, &b), base_mm);
        assert_eq!(cols_times(&c, &z), cols_times_body(&c, &z));
        assert_eq!(cols_times(&a, &z), cols_times_body(&a, &z));
        let (mut x, mut y) = (a, a);
        add_scaled(&mut x, &b, 0.37);
        add_scaled_body(&mut y, &b, 0.37);
        assert_eq!(x, y);
        // And against a plain triple loop in the same order (an independent spelling).
        for j in 0..9 {
            for i in 0..9 {
                let mut s = 0.0;
                for k in 0..9 {
                    s += a[k][i] * b[j][k];
                }
                assert_eq!(base_mm[j][i], s);
            }
        }
    }
}
