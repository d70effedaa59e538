use model_macros::model;

model! {
    pub struct Osc;
    params { m = 1.0, k = 4.0, c = 1.0 }
    coordinates { q }
    mass m on q;
    network q to ground: node(n1) + spring(k) + damper(c);
}
fn main() {}
