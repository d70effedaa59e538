use model_macros::model;

model! {
    pub struct Osc;
    params { m = 1.0, k = 4.0, g = 0.1 }
    coordinates { q }
    mass m on q;
    spring k on q;
    force -g * ddot(q)^2 on q;
}
fn main() {}
