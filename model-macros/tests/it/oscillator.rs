//! A valid spec compiles and runs: its generated model behaves as m ẍ + c ẋ + k x = 0.
//!
//! An ordinary test module rather than a trybuild `pass` case: with only compile-fail cases,
//! trybuild checks its cases (`cargo check`) instead of building and linking nalgebra,
//! clarabel and solver a second time in its own target directory.

use model_macros::model;
use solver::{LinearModel, OdeModel, StateNames};

model! {
    /// A damped oscillator.
    pub struct Oscillator;
    params { m = 2.0 [kg] positive "mass", k = 8.0 [N/m] "stiffness", c = 0.4 [N s/m] "damping" }
    coordinates { x "displacement [m]" }
    mass m on x;
    spring k on x;
    damper c on x;
    initial { x = 0.1 }
}

#[test]
fn a_valid_spec_compiles_and_behaves_as_its_equation() {
    let model = Oscillator::new(OscillatorParams::default()).unwrap();
    assert_eq!(model.state_names(), ["x", "d_x"]);
    let a = LinearModel::state_matrix(&model);
    // Hand: ẍ = −(k/m) x − (c/m) ẋ.
    assert_eq!(
        (a[(0, 0)], a[(0, 1)], a[(1, 0)], a[(1, 1)]),
        (0.0, 1.0, -4.0, -0.2)
    );
    let x = model.initial_state();
    let mut dx = nalgebra::SVector::<f64, 2>::zeros();
    OdeModel::rhs(&model, 0.0, &x, &mut dx);
    assert_eq!(dx[1], -0.4);
    assert!(OscillatorParams::default().set("mm", 1.0).is_err());
}
