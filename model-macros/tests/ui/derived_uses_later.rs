use model_macros::model;

model! {
    pub struct Osc;
    params { m = 1.0, k = 4.0, w2 := w * w, w := k / m }
    coordinates { q }
    mass m on q;
    spring k on q;
}
fn main() {}
