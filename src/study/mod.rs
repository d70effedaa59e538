//! The study on any gear model ([`crate::gear::model::GearModel`]): what the paper asks of a
//! gear and its device, as data for [`crate::report`] and [`crate::cli`].
//!
//! - [`experiment`]: the paper's experiment, α(0) = 0.1 rad, the 0.5 s response and its
//!   metrics ψ_peak, t_settle, second peak, Λ_max, v₁;
//! - [`device_opt`]: minimise ψ_peak over named device parameters subject to
//!   t_settle ≤ t_max (and the † second-peak bound);
//! - [`certified`]: that problem in minimax form for the refinement stage, with exact
//!   gradients and a KKT certificate;
//! - [`stability`]: eigenvalues, modes, the critical speed and stability maps;
//! - [`calibration`]: the unknown parameters identified from the paper's reported numbers;
//! - [`paper`]: those reported numbers;
//! - [`reproduce`](mod@reproduce): the paper's whole study on the built-in gear's layout presets.
//!
//! Data flows one way: gear model → solver → these modules; none of them uses the CLI or
//! the report.

pub mod calibration;
pub mod certified;
pub mod device_opt;
pub mod experiment;
pub mod explain;
pub mod paper;
pub mod reproduce;
pub mod robust;
pub mod stability;

pub use reproduce::*;
pub use stability::*;
