use model_macros::model;

model! {
    pub struct Floating;
    params { b = 1.0, k = 4.0 }
    coordinates { q1, q2 }
    // q1 and q2 are joined only by an inerter and a spring: their common motion q1 + q2 meets
    // no inertia, damping or stiffness, so the pencil M s² + C s + K is singular (det ≡ 0).
    inerter b on q1 - q2;
    spring k on q1 - q2;
}
fn main() {}
