//! A valid spec compiles in a crate that depends only on model-macros, model-spec, nalgebra
//! and solver, and its generated model behaves as m ẍ + c ẋ + k x = 0.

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

fn main() {
    let model = Oscillator::new(OscillatorParams::default()).unwrap();
    assert_eq!(model.state_names(), ["x", "d_x"]);
    let a = LinearModel::state_matrix(&model);
    // Hand: ẍ = −(k/m) x − (c/m) ẋ.
    assert_eq!((a[(0, 0)], a[(0, 1)], a[(1, 0)], a[(1, 1)]), (0.0, 1.0, -4.0, -0.2));
    let x = model.initial_state();
    let mut dx = nalgebra::SVector::<f64, 2>::zeros();
    OdeModel::rhs(&model, 0.0, &x, &mut dx);
    assert_eq!(dx[1], -0.4);
    assert!(OscillatorParams::default().set("mm", 1.0).is_err());
}
