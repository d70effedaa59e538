use model_macros::model;

model! {
    pub struct Pair;
    params { m = 1.0, k = 4.0 }
    coordinates { q1, q2 }
    // Only the sum moves with inertia: the mass matrix m [[1, 1], [1, 1]] is singular.
    mass m on q1 + q2;
    spring k on q1;
    spring k on q2;
}
fn main() {}
