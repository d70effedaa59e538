//! The integration tests of the `model-spec` crate, one module per topic (each module's docs
//! say what it checks), in one test binary.

// The Fokker 100 gear built with model-spec, shared by several modules (the bench and the root
// package's `runtime_device` tests include it too).
#[path = "../fokker_layouts/mod.rs"]
mod fokker_layouts;

mod chain;
mod errors;
mod every_network;
mod fokker_equations;
mod functions;
mod rate_laws;
mod sensitivity;
mod series_parallel;
mod singular;
