//! Publication-style figures as SVG, written by hand: the drawing code of `shimmy`'s reports
//! in a crate of its own, with no dependency but `thiserror`.
//!
//! # API
//!
//! - [`Plot`]: line and scatter plots of named [`Series`] on linear or log axes
//!   ([`Scale`]), with reference lines ([`Plot::band`] draws an error band as two dashed black
//!   lines with one legend entry, [`Plot::hline`], [`Plot::vline`]) and a legend
//!   ([`LegendPosition`]). Time histories (ψ(t) against the ±0.0015 rad band, v₁(t)), the
//!   largest eigenvalue real part against speed, and root loci (markers in the complex plane
//!   with the imaginary axis as the stability boundary) are all plots. [`Series::from_history`]
//!   and [`Plot::from_history`] read any [`Signals`] (a time history's grid and named signals).
//! - [`HeatMap`]: a value over a grid of two parameters, coloured by a [`ColourMap`] with a
//!   colour bar, optional contour lines at given levels (the zero contour of the largest real
//!   part is the stability boundary) and labelled points (e.g. the paper's device).
//! - Both end in `to_svg()` (the document as a string) or `write_svg(path)`.
//!
//! # Defaults
//!
//! A [`Plot`] is 720 × 440 px with linear axes, the x range tight around the data (padded 4 %
//! when a series has markers), the y range padded 6 %, both widened to include reference lines,
//! a light grid and the legend placed where it covers least data. A [`HeatMap`] is 720 × 480 px
//! with [`ColourMap::Viridis`] over the data range (symmetric about the centre for a diverging
//! map). Series take colours from the Okabe–Ito palette and dash patterns in turn so that
//! curves stay distinct in grey-scale print. Text is set in DejaVu Sans (falling back to
//! Helvetica, Arial, sans-serif) at 13 px (ticks, legend), 15 px (axis labels), 16 px (title).
//!
//! Both are validated builders: every input is checked when the figure is rendered, and bad
//! data (mismatched lengths, NaN or ∞, non-positive values on a log axis, an empty figure) give
//! a [`FigureError`] naming the series and sample.
//!
//! Contours are traced by marching squares on the grid of cell centres, interpolating linearly
//! between centres (in log coordinates on a log axis); saddle cells are resolved by the mean of
//! their four corners.
//!
//! # Why not plotters
//!
//! plotters lays text out by measuring it with a font: its `ttf` feature needs the system's
//! fonts (font-kit, fontconfig), `ab_glyph` needs a font file bundled into the binary and
//! registered at run time, and without either it falls back to a crude estimate, 0.7 em per
//! *byte* of UTF-8, so that every ψ, Δ, −, ± or subscript (two or three bytes) is sized two or
//! three times too wide and margins and legend boxes no longer fit the labels. This crate
//! estimates DejaVu Sans advance widths per character class (enough to size margins, the
//! legend box and the colour bar) and leaves the glyphs to the SVG viewer, so figures keep
//! their layout with no font on the machine that writes them. It also writes what a reader or a
//! test can find again: each series is a `<g class="series" data-name="…">`, the band lines are
//! `class="band"`, the plot area is one rectangle, coordinates are exact to 0.01 px.
//!
//! ```
//! use plot::{Plot, Series};
//!
//! let t: Vec<f64> = (0..=500).map(|i| i as f64 * 1e-3).collect();
//! let psi: Vec<f64> = t.iter().map(|t| 0.015 * (-20.0 * t).exp() * (60.0 * t).sin()).collect();
//! let figure = Plot::new()
//!     .title("Torsional yaw")
//!     .x_label("t (s)")
//!     .y_label("ψ (rad)")
//!     .series(Series::line("default", t, psi))
//!     .band(-0.0015, 0.0015, "±10 % of ψ*_peak")
//!     .to_svg()?;
//! assert!(figure.contains("class=\"band\""));
//! # Ok::<(), plot::FigureError>(())
//! ```
#![warn(missing_docs)]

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

/// Signals sampled on one time grid: what [`Series::from_history`] and [`Plot::from_history`]
/// read (a time history implements it).
pub trait Signals {
    /// The time grid, seconds.
    fn time(&self) -> &[f64];

    /// The samples of the signal called `name`, or the message saying it is not there (which
    /// [`FigureError::UnknownSignal`] carries), e.g. naming the signals there are.
    fn signal_named(&self, name: &str) -> Result<&[f64], String>;
}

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
