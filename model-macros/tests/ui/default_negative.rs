use model_macros::model;

model! {
    pub struct Osc;
    params { m = 1.0 [kg], c = -0.5 [N s/m] nonnegative }
    coordinates { q }
    mass m on q;
    damper c on q;
}
fn main() {}
