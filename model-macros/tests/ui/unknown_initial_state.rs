use model_macros::model;

model! {
    pub struct Osc;
    params { m = 1.0, k = 4.0 }
    coordinates { q }
    mass m on q;
    spring k on q;
    initial { d_qq = 1.0 }
}
fn main() {}
