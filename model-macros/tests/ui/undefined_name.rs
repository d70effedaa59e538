use model_macros::model;

model! {
    pub struct Osc;
    params { m = 1.0 [kg], k = 4.0 [N/m] }
    coordinates { q }
    mass m on q;
    spring k_x on q;
}
fn main() {}
