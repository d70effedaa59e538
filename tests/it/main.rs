//! The integration tests of the `shimmy` package, one module per topic (each module's docs say
//! what it checks). One test binary instead of one per file: the crate, nalgebra, clarabel and
//! clap are linked once. Tests that run the binary use `env!("CARGO_BIN_EXE_shimmy")`; none
//! changes process-wide state (environment, working directory), so they share one process.

// Helpers shared by several modules, kept in `tests/common/` (the benches include them too).
#[path = "../common/hand.rs"]
mod hand;
#[path = "../common/inerter_chain.rs"]
mod inerter_chain;
#[path = "../common/paper_case.rs"]
mod paper_case;

mod broken_pipe;
mod calibration;
mod cli;
mod explain;
mod fokker_solver;
mod fuzz_cli;
mod generated_fokker;
mod output_safety;
mod paper_tables;
mod params_io;
mod progress;
mod refine_kkt;
mod reliability;
mod report_csv;
mod report_svg;
mod report_table;
mod robust;
mod runtime_device;
mod search;
mod spec_cli;
mod spec_file;
mod spec_numeric_blocks;
mod spec_topologies;
