//! # solver
//!
//! The numerical engine of shimmy: integrators, exact linear propagation, response metrics,
//! stability analysis and optimisers, generic over the [`model::OdeModel`] trait that generated
//! and hand-written models implement.
#![warn(missing_docs)]

pub mod model;
pub mod optimise;

pub use model::{LinearModel, OdeModel, StateNames};
