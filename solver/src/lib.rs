//! # solver
//!
//! The numerical engine of shimmy: integrators, exact linear propagation, response metrics,
//! stability analysis and optimisers, generic over the [`model::OdeModel`] trait that generated
//! and hand-written models implement.
//!
//! - [`integrate`]: adaptive Dormand–Prince 5(4) and fixed-step RK4 with dense output;
//! - [`linear`]: exact propagation x(t) = e^{At} x₀ of linear models;
//! - [`metrics`]: peak, extrema, second peak and settling time by root-finding on the dense
//!   solution, and the one-call [`evaluate_response`] the optimisers use;
//! - [`modal`]: the same metrics from the modal sum y(t) = Σ rₖ e^{λₖt} (one eigen-decomposition),
//!   with a documented fallback to [`linear`] for ill-conditioned eigenvectors;
//! - [`stability`]: eigenvalues, frequencies, damping ratios, critical speed, stability maps;
//! - [`continuation`]: pseudo-arclength continuation of equilibria and periodic orbits
//!   (orthogonal collocation) in one parameter, with Hopf points, l₁, folds, Floquet multipliers;
//! - [`scan`]: the adaptive stability scan that finds every crossing over a speed range;
//! - [`guard`]: scale and finiteness checks before matrix work;
//! - [`error`]: the typed errors.
//!
//! The state dimension `N` is a const generic throughout (`SVector<f64, N>`), so the stepping
//! loops run on the stack and allocate nothing.
//!
//! ## Example
//! The response metrics of a damped 10 Hz oscillator x″ + 2ζω x′ + ω² x = 0, started with
//! x′(0) = 1, by exact propagation:
//!
//! ```
//! use nalgebra::{SMatrix, SVector};
//! use solver::{ExactSettings, ResponseSpec, Settling, evaluate_response_exact};
//!
//! let (w, z) = (2.0 * std::f64::consts::PI * 10.0, 0.1);
//! let a = SMatrix::<f64, 2, 2>::new(0.0, 1.0, -w * w, -2.0 * z * w);
//! let spec = ResponseSpec {
//!     x0: SVector::<f64, 2>::new(0.0, 1.0),
//!     output: SVector::<f64, 2>::new(1.0, 0.0), // y = x
//!     window: 0.5,
//!     band: 0.0015,
//! };
//! let m = evaluate_response_exact(&a, &spec, &ExactSettings::default())?;
//! // The first extremum is at ω_d t = arccos ζ.
//! let t1 = z.acos() / (w * (1.0 - z * z).sqrt());
//! assert!((m.peak_time - t1).abs() < 1e-10);
//! assert!(matches!(m.settling, Settling::Settled { .. }));
//! # Ok::<(), solver::SolverError>(())
//! ```
#![warn(missing_docs)]

pub mod continuation;
mod eigen;
pub mod error;
mod expm;
pub mod guard;
pub mod integrate;
mod kernel;
pub mod linear;
pub mod metrics;
pub mod modal;
pub mod model;
pub mod optimise;
pub mod poly;
pub mod scan;
pub mod stability;

pub use continuation::{ContinuationError, ParamSystem};
pub use error::SolverError;
pub use integrate::{
    DenseOutput, Dp5Settings, IntegrationStats, IntegrationStatus, Rk4Settings, Segment,
    Trajectory, integrate_dp5, integrate_dp5_fixed, integrate_rk4,
};
pub use linear::{ExactPropagator, ExactSettings, ExactTrajectory, propagate_exact};
pub use metrics::{
    Extremum, ExtremumKind, Method, ResponseAnalysis, ResponseMetrics, ResponseSpec, Settling,
    analyse, evaluate_output_exact, evaluate_response, evaluate_response_exact,
    evaluate_response_ode, sample_output,
};
pub use modal::{
    FallbackReason, ModalDecomposition, ModalPath, ModalSettings, analyse_response_modal,
    evaluate_response_modal,
};
pub use model::{LinearModel, OdeModel, StateNames};
pub use poly::OutputSegment;
pub use scan::{
    Crossing, NEUTRAL_TOLERANCE, ScanSettings, ScanStatus, Spacing, StabilityInterval,
    StabilityScan, near_zero_count, scan_stability, without_neutral,
};
pub use stability::{
    CriticalSpeed, CriticalSpeedSettings, CriticalSpeedStatus, Mode, StabilityMap, critical_speed,
    eigenvalues, max_real_part, min_damping_ratio, modes, stability_map,
};
