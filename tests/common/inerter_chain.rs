//! Five masses, neighbours joined by springs and inerters, each sprung to ground: a 5 × 5
//! mass-matrix block the generated code solves numerically. Shared by
//! `spec_numeric_blocks.rs` (against M q̈ = F by hand) and `refine_kkt.rs` (∂A/∂p).

use model_macros::model;

model! {
    /// Five masses, neighbours joined by springs and inerters, each sprung to ground.
    pub struct InerterChain;
    params { m = 1.2, b = 0.4, k = 30.0, k0 = 5.0 }
    coordinates { x0, x1, x2, x3, x4 }
    mass m on x0; mass m on x1; mass m on x2; mass m on x3; mass m on x4;
    spring k0 on x0; spring k0 on x1; spring k0 on x2; spring k0 on x3; spring k0 on x4;
    network x0 to x1: spring(k) | inerter(b);
    network x1 to x2: spring(k) | inerter(b);
    network x2 to x3: spring(k) | inerter(b);
    network x3 to x4: spring(k) | inerter(b);
}
