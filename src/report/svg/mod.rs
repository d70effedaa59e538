//! Publication-style figures as SVG, written by hand (no plotting dependency).
//!
//! - [`Plot`]: line and scatter plots of named [`Series`] on linear or log axes, with reference
//!   lines ([`Plot::band`] draws an error band as two dashed black lines with one legend entry,
//!   [`Plot::hline`], [`Plot::vline`]). Time histories (ψ(t) against the ±0.0015 rad band, v₁(t)),
//!   the largest eigenvalue real part against speed, and root loci (markers in the complex
//!   plane with the imaginary axis as the stability boundary) are all plots.
//! - [`HeatMap`]: a value over a grid of two parameters, coloured by a [`ColourMap`] with a
//!   colour bar, optional contour lines at given levels (the zero contour of the largest real
//!   part is the stability boundary) and labelled points (e.g. the paper's device).
//!
//! Both are validated builders: every input is checked when the figure is rendered, and bad
//! data (mismatched lengths, NaN or ∞, non-positive values on a log axis, an empty figure) give
//! a [`FigureError`] naming the series and sample. Series take colours from the Okabe–Ito
//! palette and dash patterns in turn so that curves stay distinct in grey-scale print.
//!
//! Contours are traced by marching squares on the grid of cell centres, interpolating linearly
//! between centres (in log coordinates on a log axis); saddle cells are resolved by the mean of
//! their four corners.

mod axis;
mod canvas;
mod contour;
mod frame;
mod heatmap;
mod plot;
mod style;

pub use axis::Scale;
pub use frame::LegendPosition;
pub use heatmap::HeatMap;
pub use plot::{Orientation, Plot, RefLine, Series};
pub use style::{Colour, ColourMap, Dash, Marker, SeriesStyle};

use std::path::{Path, PathBuf};

/// An error rendering or writing a figure.
#[derive(Debug, thiserror::Error)]
pub enum FigureError {
    /// Nothing to draw.
    #[error("figure{} has no data to plot", title_suffix(.title))]
    NoData {
        /// The figure's title, if any.
        title: Option<String>,
    },
    /// A series' x and y differ in length.
    #[error("series '{series}' has {x_len} x values but {y_len} y values")]
    LengthMismatch {
        /// The series.
        series: String,
        /// Number of x values.
        x_len: usize,
        /// Number of y values.
        y_len: usize,
    },
    /// A NaN or infinite value.
    #[error("{what}: {axis} value at index {index} is not finite ({value})")]
    NonFinite {
        /// The series (`series 'name'`), or `reference line`, `x grid`, `heat map`, `contour`.
        what: String,
        /// `x`, `y`, `cell` (a heat-map value) or `level` (a contour level).
        axis: &'static str,
        /// 0-based index.
        index: usize,
        /// The value.
        value: f64,
    },
    /// A value ≤ 0 on a log axis.
    #[error("{what}: {axis} value at index {index} is {value}, not positive, on a log axis")]
    NotPositive {
        /// As in [`FigureError::NonFinite`].
        what: String,
        /// `x` or `y`.
        axis: &'static str,
        /// 0-based index.
        index: usize,
        /// The value.
        value: f64,
    },
    /// An axis range that is empty, reversed, not finite (or too wide to subtract), or not
    /// positive on a log axis.
    #[error("{axis} range [{lo}, {hi}] is not a valid range for its scale")]
    BadRange {
        /// `x`, `y` or `colour`.
        axis: &'static str,
        /// Lower end.
        lo: f64,
        /// Upper end.
        hi: f64,
    },
    /// A figure too small to hold its labels (at least 200 × 150 px, and a plot area of at least
    /// 60 × 60 px once the labels, legend and colour bar have their room).
    #[error("figure size {width} × {height} px is too small for its labels and data")]
    BadSize {
        /// Width, px.
        width: f64,
        /// Height, px.
        height: f64,
    },
    /// A heat map's grid and values disagree, or a grid is not strictly increasing.
    #[error("heat map grid: {0}")]
    BadGrid(String),
    /// A signal asked for by name is not in the history.
    #[error("{0}")]
    UnknownSignal(String),
    /// The SVG file could not be written.
    #[error("cannot write figure '{}': {source}", .path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
}

fn title_suffix(title: &Option<String>) -> String {
    title.as_ref().map_or(String::new(), |t| format!(" '{t}'"))
}

/// Minimum plot-area width and height, px.
const MIN_AREA: f64 = 60.0;

/// Minimum figure size, px.
const MIN_SIZE: (f64, f64) = (200.0, 150.0);

fn check_size(width: f64, height: f64) -> Result<(), FigureError> {
    let ok = width.is_finite() && height.is_finite() && width >= MIN_SIZE.0 && height >= MIN_SIZE.1;
    if ok {
        Ok(())
    } else {
        Err(FigureError::BadSize { width, height })
    }
}

fn write_file(path: &Path, svg: &str) -> Result<(), FigureError> {
    std::fs::write(path, svg).map_err(|source| FigureError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// Checks that every value is finite (and positive on a log scale).
fn check_values(
    what: &str,
    axis: &'static str,
    values: &[f64],
    scale: Scale,
) -> Result<(), FigureError> {
    for (index, &value) in values.iter().enumerate() {
        if !value.is_finite() {
            return Err(FigureError::NonFinite {
                what: what.to_string(),
                axis,
                index,
                value,
            });
        }
        if scale == Scale::Log10 && value <= 0.0 {
            return Err(FigureError::NotPositive {
                what: what.to_string(),
                axis,
                index,
                value,
            });
        }
    }
    Ok(())
}

fn check_range(axis: &'static str, (lo, hi): (f64, f64), scale: Scale) -> Result<(), FigureError> {
    let ok = (hi - lo).is_finite() && lo < hi && (scale == Scale::Linear || lo > 0.0);
    if ok {
        Ok(())
    } else {
        Err(FigureError::BadRange { axis, lo, hi })
    }
}
