//! # shimmy
//!
//! The Fokker 100 main-landing-gear model, the paper's study and its report, in layers that
//! data flows through one way:
//!
//! - [`gear`]: gear models behind one trait ([`gear::model::GearModel`]): the built-in specs
//!   compiled by `model!`, a device derived at run time, a whole spec file;
//! - [`study`]: the experiment, device optimisation, stability, calibration and the paper's
//!   study, on any gear model (through the solver);
//! - [`report`]: tables, CSV and SVG figures from plain data;
//! - [`cli`]: the `shimmy` command line;
//! - [`search`]: the structure search over device networks;
//! - [`progress`]: the hook through which long runs report how far they are (the CLI draws
//!   it on a terminal).
#![warn(missing_docs)]

pub mod cli;
pub mod gear;
pub mod progress;
pub mod report;
pub mod search;
pub mod study;

// The modules' former top-level paths, so that code written against them (other branches of
// the repository) keeps compiling; new code uses the layered paths above.
pub use cli::{commands, options, params_io, spec_commands};
pub use study::{calibration, device_opt, experiment, explain, paper, robust};
