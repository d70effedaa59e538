//! The integration tests of the `model-macros` crate, one module per topic (each module's docs
//! say what it checks), in one test binary.

mod nonlinear;
mod nonnegative;
mod oscillator;
mod ui;
