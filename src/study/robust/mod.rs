//! Robust design of the shimmy device over the landing roll-out (`shimmy robust`).
//!
//! The single-speed problem of the paper (minimise ψ_peak at V = 50 m/s subject to
//! t_settle ≤ 0.110 s) becomes, over a grid of speeds V₁ … V_n spanning the roll-out,
//!
//! min over the device values p of  max_i ψ_peak(p; V_i)
//!
//! subject to
//!
//! - t_settle(p; V_d) ≤ t_max at the design speed V_d (the gear's `V`, 50 m/s by default);
//! - t_settle(p; V_i) ≤ t_settle(default device; V_i) at every other grid speed where the
//!   default device settles in the window (where it does not, nothing is worse);
//! - every mode's damping ratio ≥ ζ_min at **every** speed of the range, certified by the
//!   adaptive scan `solver::scan_stability` (not only at the grid points);
//! - the device with every damper parameter scaled by the degradation factor δ (leakage of a
//!   hydraulic damper) stable (ζ ≥ 0) at every speed of the range, by the same scan.
//!
//! The values are searched in log coordinates within the single-speed optimiser's physical
//! bounds. The scheme is global then local: the compared devices of the same topology and
//! seeded log-uniform points are evaluated, pattern search runs from the best few, Nelder–Mead
//! from the best of those (both with the solver's augmented-Lagrangian constraint handling).
//! The reported optimum is re-evaluated by DP5 at every grid speed and must agree with the
//! exact propagator to 1e-6.
//!
//! Modules: [`settings`] (the problem's settings and limits), [`error`], [`objective`] (one
//! device over the grid and its constraints), [`optimise`] (the scheme and its status),
//! [`report`] (table, JSON, figure); the CLI command is `crate::cli::robust`.

pub mod error;
pub mod objective;
pub mod optimise;
pub mod report;
pub mod settings;

pub use error::RobustError;
pub use objective::{DeviceEvaluation, SpeedPoint};
pub use optimise::{RobustOptimum, RobustStatus, robust_optimise};
pub use settings::RobustSettings;
