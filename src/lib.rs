//! # shimmy
//!
//! The Fokker 100 main-landing-gear model, the paper's study and its report.
#![warn(missing_docs)]
