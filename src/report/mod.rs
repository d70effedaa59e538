//! Report output, independent of the solver: plain data in, text and files out.
//!
//! - [`TimeHistory`]: the study's time history (sampled signals over time, validated once:
//!   equal lengths, finite values, non-decreasing time), re-exported here; the writers below
//!   take it as it is;
//! - [`csv`]: a time history as CSV, `t,<name1>,<name2>,…`, every number written so that it
//!   reads back to the same `f64`;
//! - [`svg`]: publication-style figures as SVG, drawn by the workspace crate `plot`: line and
//!   scatter plots (time histories with an error band, eigenvalue real parts against speed,
//!   root loci) and heat maps of a value over two parameters with contour lines (stability
//!   maps);
//! - [`table`]: terminal and Markdown tables (laid out by `tabled`) comparing our results with
//!   the paper's (its Tables 2 and 3) and a generic two-column comparison for other reported
//!   numbers;
//! - [`write`](mod@write): the one rule every output file is written by: atomically (temporary file and
//!   rename), replacing only the files the writer names, removing nothing.
//!
//! ```
//! use shimmy::report::{TimeHistory, csv, svg::{Plot, Series}};
//!
//! let t: Vec<f64> = (0..=500).map(|i| i as f64 * 1e-3).collect();
//! let psi: Vec<f64> = t.iter().map(|t| 0.015 * (-20.0 * t).exp() * (60.0 * t).sin()).collect();
//! let history = TimeHistory::new(t)?.with("psi", psi)?;
//! let text = csv::to_string(&history);
//! assert!(text.starts_with("t,psi\n0,0\n"));
//! let figure = Plot::new()
//!     .title("Torsional yaw")
//!     .x_label("t (s)")
//!     .y_label("ψ (rad)")
//!     .series(Series::from_history("default", &history, "psi")?)
//!     .band(-0.0015, 0.0015, "±10 % of ψ*_peak")
//!     .to_svg()?;
//! assert!(figure.contains("class=\"band\""));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod csv;
pub mod svg;
pub mod table;
pub mod write;

// The one time-history type is the study's (report is downstream of it); re-exported so that
// report code and its users name it from here.
pub use crate::study::experiment::{HistoryError, TimeHistory};
