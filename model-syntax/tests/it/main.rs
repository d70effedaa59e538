//! The integration tests of the `model-syntax` crate, one module per topic (each module's docs
//! say what it checks), in one test binary.

mod functions;
mod include;
mod text;
mod ui_twins;
