//! The 9-state continuation test system, shared by `benches/continuation.rs` and
//! `examples/continuation_9state.rs` (and written again, in Fortran, for AUTO-07p in
//! `benches/auto07p/gear9.f90`).
//!
//! A supercritical Hopf normal form (x₀, x₁) in μ, coupled both ways to a stable chain of 7
//! linear states z, so that every Jacobian is full and nothing is in closed form:
//! x₀′ = μx₀ − 2x₁ − r²x₀ + 0.1 z₀ x₁, x₁′ = 2x₀ + μx₁ − r²x₁ + 0.05 z₆,
//! z₀′ = −z₀ + x₀², zᵢ′ = −(1 + i/2) zᵢ + 0.3 zᵢ₋₁ (i = 1..6).

/// f(x, μ) of the system.
pub fn rhs(x: &[f64], mu: f64, out: &mut [f64]) {
    let r2 = x[0] * x[0] + x[1] * x[1];
    let z = &x[2..];
    out[0] = mu * x[0] - 2.0 * x[1] - r2 * x[0] + 0.1 * z[0] * x[1];
    out[1] = 2.0 * x[0] + mu * x[1] - r2 * x[1] + 0.05 * z[6];
    out[2] = -z[0] + x[0] * x[0];
    for i in 1..7 {
        out[2 + i] = -(1.0 + 0.5 * i as f64) * z[i] + 0.3 * z[i - 1];
    }
}
