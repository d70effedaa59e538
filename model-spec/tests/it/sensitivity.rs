//! ∂A/∂p of the Fokker 100 models (S1 without, S2 with inerter) from
//! `Reduced::state_matrix_derivative_at`, against central finite differences of
//! `Reduced::state_matrix_at`, for every base parameter at random parameter points.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::fokker_layouts;
use fokker_layouts::{NAMES, fokker};
use model_spec::spec::{ElementKind, Spec, ex};

#[test]
fn state_matrix_derivative_matches_central_differences() {
    let mut rng = ChaCha8Rng::seed_from_u64(17);
    for inerter in [false, true] {
        let red = model_spec::reduce::derive(&fokker(inerter)).unwrap();
        assert!(red.is_linear());
        for _draw in 0..5 {
            let base: Vec<f64> = (0..NAMES.len())
                .map(|_| rng.random_range(0.5..2.0))
                .collect();
            for (i, name) in NAMES.iter().enumerate() {
                let da = red.state_matrix_derivative_at(&base, i).unwrap();
                // Central differences, h = 1e-5 p: truncation O(h²)·|∂³A| ~ 1e-10 and round-off
                // ε|A|/h ~ 1e-10 for entries of order 1–100 at parameters in [0.5, 2]; 1e-6
                // (absolute plus relative) is far above both and far below any wrong term.
                let h = 1e-5 * base[i];
                let mut up = base.clone();
                up[i] += h;
                let mut down = base.clone();
                down[i] -= h;
                let (ap, am) = (
                    red.state_matrix_at(&up).unwrap(),
                    red.state_matrix_at(&down).unwrap(),
                );
                for r in 0..da.len() {
                    for c in 0..da.len() {
                        let fd = (ap[r][c] - am[r][c]) / (2.0 * h);
                        assert!(
                            (da[r][c] - fd).abs() <= 1e-6 * (1.0 + fd.abs()),
                            "inerter {inerter}, ∂A[{r}][{c}]/∂{name}: {} vs fd {fd}",
                            da[r][c]
                        );
                    }
                }
            }
        }
        // Not a base parameter (the derived Omega): no derivative.
        assert!(
            red.state_matrix_derivative_at(&vec![1.0; NAMES.len()], NAMES.len())
                .is_none()
        );
    }
}

/// A chain of masses with springs and inerters between neighbours (as in chain.rs): the
/// tridiagonal mass matrix makes the reduction take the numeric-block path J z = R, which the
/// Fokker models (reduced symbolically) do not exercise.
fn chain(n: usize) -> Spec {
    let mut s = Spec::new("Chain");
    s.param("m", 2.0);
    s.param("k", 3.0);
    s.param("b", 0.5);
    let names: Vec<String> = (0..n).map(|i| format!("x{i}")).collect();
    let refs: Vec<&str> = names.iter().map(|s| s.as_str()).collect();
    s.coords(&refs);
    for i in 0..n {
        s.add(ElementKind::Mass {
            m: ex("m"),
            on: ex(&names[i]),
        });
        let stretch = if i == 0 {
            names[0].clone()
        } else {
            format!("{} - {}", names[i], names[i - 1])
        };
        s.add(ElementKind::Spring {
            k: ex("k"),
            on: ex(&stretch),
        });
        if i > 0 {
            s.add(ElementKind::Inerter {
                b: ex("b"),
                on: ex(&stretch),
            });
        }
    }
    s
}

#[test]
fn numeric_block_derivative_matches_hand_and_differences() {
    let n = 12;
    let red = model_spec::derive(&chain(n)).unwrap();
    assert_eq!(red.numeric.len(), 1, "the numeric path must be exercised");
    let base = [2.0, 3.0, 0.5];
    let a = red.state_matrix_at(&base).unwrap();
    // Hand: A's acceleration rows are −M⁻¹K with K ∝ k and M independent of k, so
    // ∂A/∂k = A/k on those rows and 0 on the kinematic rows (whose entries are constants).
    let dk = red.state_matrix_derivative_at(&base, 1).unwrap();
    for r in 0..2 * n {
        for c in 0..2 * n {
            let hand = if a[r][c] == 1.0 || a[r][c] == 0.0 {
                0.0
            } else {
                a[r][c] / 3.0
            };
            assert!((dk[r][c] - hand).abs() <= 1e-12, "∂A[{r}][{c}]/∂k");
        }
    }
    // Every parameter against central differences (same budget as for the Fokker models).
    for i in 0..3 {
        let da = red.state_matrix_derivative_at(&base, i).unwrap();
        let h = 1e-5 * base[i];
        let mut up = base;
        up[i] += h;
        let mut down = base;
        down[i] -= h;
        let (ap, am) = (
            red.state_matrix_at(&up).unwrap(),
            red.state_matrix_at(&down).unwrap(),
        );
        for r in 0..2 * n {
            for c in 0..2 * n {
                let fd = (ap[r][c] - am[r][c]) / (2.0 * h);
                assert!(
                    (da[r][c] - fd).abs() <= 1e-6 * (1.0 + fd.abs()),
                    "param {i} [{r}][{c}]"
                );
            }
        }
    }
}
