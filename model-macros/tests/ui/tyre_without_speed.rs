use model_macros::model;

model! {
    pub struct Wheel;
    params { I = 1.0, C = 1.0e5, sigma = 0.3 }
    coordinates { psi }
    inertia I on psi;
    tyre alpha {
        relaxation sigma,
        lateral C at psi,
    }
}
fn main() {}
