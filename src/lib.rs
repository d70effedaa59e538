//! # shimmy
//!
//! The Fokker 100 main-landing-gear model, the paper's study and its report.
#![warn(missing_docs)]

pub mod calibration;
pub mod cli;
pub mod commands;
pub mod device_opt;
pub mod experiment;
pub mod explain;
pub mod fokker;
pub mod gear;
pub mod hand;
pub mod options;
pub mod paper;
pub mod params_io;
pub mod report;
pub mod reproduce;
pub mod robust;
pub mod search;
pub mod spec_commands;
pub mod study;
