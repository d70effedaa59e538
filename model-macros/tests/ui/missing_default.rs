use model_macros::model;

model! {
    pub struct Osc;
    params { m [kg], k = 4.0 }
    coordinates { q }
    mass m on q;
    spring k on q;
}
fn main() {}
