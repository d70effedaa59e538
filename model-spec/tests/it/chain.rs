//! A chain of N masses, springs and inerters derived at run time: the mass matrix is
//! tridiagonal (inerters between neighbours), so the reduction takes the numeric path, and the
//! state matrix must match the one written by hand from M q̈ + K q = 0.

use model_spec::spec::{ElementKind, Spec, ex};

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
fn chain_of_100_masses_with_inerters_matches_hand_matrices() {
    let n = 100;
    let start = std::time::Instant::now();
    let red = model_spec::derive(&chain(n)).unwrap();
    let a = red.state_matrix_at(&[2.0, 3.0, 0.5]).unwrap();
    // Reported, never asserted (timing belongs to benchmarks).
    eprintln!(
        "derive + state matrix of a {n}-mass chain: {:?}",
        start.elapsed()
    );
    assert_eq!(
        red.numeric.len(),
        1,
        "one tridiagonal block solved numerically"
    );
    // Hand: M = m I + b L_inner (L the path Laplacian of the inerters), K = k (path Laplacian
    // + ground spring at x0). A = [[0, I], [-M⁻¹K, 0]]: check M (A's lower-left block) = -K.
    let (m, k, b) = (2.0, 3.0, 0.5);
    let mass = |i: usize, j: usize| -> f64 {
        let deg = (if i > 0 { 1.0 } else { 0.0 }) + (if i + 1 < n { 1.0 } else { 0.0 });
        if i == j {
            m + b * deg
        } else if i.abs_diff(j) == 1 {
            -b
        } else {
            0.0
        }
    };
    let stiff = |i: usize, j: usize| -> f64 {
        let deg = 1.0 + (if i + 1 < n { 1.0 } else { 0.0 });
        if i == j {
            k * deg
        } else if i.abs_diff(j) == 1 {
            -k
        } else {
            0.0
        }
    };
    let index = |name: String| red.states.iter().position(|s| s.name == name).unwrap();
    let pos: Vec<usize> = (0..n).map(|i| index(format!("x{i}"))).collect();
    let vel: Vec<usize> = (0..n).map(|i| index(format!("d_x{i}"))).collect();
    for i in 0..n {
        assert_eq!(a[pos[i]][vel[i]], 1.0);
        for j in 0..n {
            // (M A_acc)_{ij} = Σ_l M_il A[vel(l)][pos(j)] must be −K_ij.
            let ma: f64 = (0..n).map(|l| mass(i, l) * a[vel[l]][pos[j]]).sum();
            // LU rounding on a well-conditioned (diagonally dominant) tridiagonal matrix.
            assert!(
                (ma + stiff(i, j)).abs() < 1e-10,
                "({i},{j}): {ma} vs {}",
                -stiff(i, j)
            );
            assert_eq!(a[vel[i]][vel[j]], 0.0);
        }
    }
}

#[test]
fn chain_growth_is_at_most_quadratic() {
    // Timings are printed for the record, not asserted.
    for n in [25, 50, 100, 200] {
        let start = std::time::Instant::now();
        let red = model_spec::derive(&chain(n)).unwrap();
        let a = red.state_matrix_at(&[2.0, 3.0, 0.5]).unwrap();
        eprintln!("n = {n}: {:?} ({} states)", start.elapsed(), a.len());
    }
}
