//! # model-spec
//!
//! The spec data model and the symbolic engine of shimmy.
#![warn(missing_docs)]
