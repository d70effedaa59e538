//! Report output, independent of the solver: plain data in, text and files out.
//!
//! - [`TimeHistory`]: sampled signals over time, validated once (equal lengths, finite values,
//!   non-decreasing time), shared by the writers below;
//! - [`csv`]: a time history as CSV, `t,<name1>,<name2>,…`, every number written so that it
//!   reads back to the same `f64`;
//! - [`svg`]: publication-style figures as SVG: line and scatter plots (time histories with an
//!   error band, eigenvalue real parts against speed, root loci) and heat maps of a value over
//!   two parameters with contour lines (stability maps);
//! - [`table`]: terminal tables comparing our results with the paper's (its Tables 2 and 3) and
//!   a generic two-column comparison for other reported numbers.

pub mod csv;
mod history;
pub mod svg;
pub mod table;

pub use history::{HistoryError, TimeHistory};
