//! # model-macros
//!
//! The `model!` proc-macro.
