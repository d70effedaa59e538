//! The shipped spec file `examples/specs/fokker100-s2.shimmy`, derived at run time, gives the
//! state matrix of the compiled `Fokker100S2` (the same spec through `model!`).

use model_syntax::derive_file;
use shimmy::gear::Fokker100S2;
use solver::{LinearModel, StateNames};

#[test]
fn the_s2_spec_file_reproduces_the_compiled_state_matrix() {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/specs/fokker100-s2.shimmy");
    let (parsed, reduced) = derive_file(&path).unwrap_or_else(|d| panic!("{d}"));
    assert_eq!(parsed.spec.name, "Fokker100S2");
    let compiled = Fokker100S2::new(Default::default()).unwrap();
    assert_eq!(reduced.state_names(), compiled.state_names());
    let at_run_time = reduced
        .state_matrix_at(&parsed.defaults())
        .expect("S2 is linear with a regular mass matrix");
    let at_compile_time = LinearModel::state_matrix(&compiled);
    let n = at_run_time.len();
    assert_eq!(n, 9);
    let mut worst = 0.0f64;
    for i in 0..n {
        for j in 0..n {
            let (r, c) = (at_run_time[i][j], at_compile_time[(i, j)]);
            // Same expressions, evaluated in a different order (the macro shares products
            // and inverses, the run-time path evaluates trees): a few ulps apart, so 1e-12
            // relative per entry; an exact zero must be an exact zero.
            let scale = r.abs().max(c.abs());
            let rel = if scale == 0.0 {
                0.0
            } else {
                (r - c).abs() / scale
            };
            assert!(rel <= 1e-12, "A[{i}][{j}]: run time {r:e}, compiled {c:e}");
            worst = worst.max(rel);
        }
    }
    eprintln!("largest relative difference: {worst:e}");
}
