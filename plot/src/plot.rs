//! Line and scatter plots.

use std::path::Path;

use super::Signals;
use super::axis::{self, Axis, Scale};
use super::canvas::{Svg, num};
use super::frame::{self, Area, LegendEntry, LegendPosition};
use super::style::{Colour, Dash, Marker, SeriesStyle};
use super::{FigureError, MIN_AREA, check_range, check_size, check_values, write_file};

/// A named sequence of points.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// The legend label (empty: no legend entry).
    pub name: String,
    /// x values (t in s for a time history).
    pub x: Vec<f64>,
    /// y values.
    pub y: Vec<f64>,
    /// How it is drawn.
    pub style: SeriesStyle,
}

impl Series {
    /// A line through the points.
    pub fn line(name: impl Into<String>, x: Vec<f64>, y: Vec<f64>) -> Self {
        Series {
            name: name.into(),
            x,
            y,
            style: SeriesStyle::LINE,
        }
    }

    /// Markers at the points, no line.
    pub fn markers(name: impl Into<String>, x: Vec<f64>, y: Vec<f64>) -> Self {
        Series {
            style: SeriesStyle::MARKERS,
            ..Series::line(name, x, y)
        }
    }

    /// A line with markers at the points.
    pub fn line_markers(name: impl Into<String>, x: Vec<f64>, y: Vec<f64>) -> Self {
        Series {
            style: SeriesStyle::LINE_MARKERS,
            ..Series::line(name, x, y)
        }
    }

    /// A line of one signal of a time history against t, named `name` (e.g. the case, when
    /// several cases' histories go into one plot).
    pub fn from_history(
        name: impl Into<String>,
        history: &(impl Signals + ?Sized),
        signal: &str,
    ) -> Result<Self, FigureError> {
        let values = history
            .signal_named(signal)
            .map_err(FigureError::UnknownSignal)?;
        Ok(Series::line(name, history.time().to_vec(), values.to_vec()))
    }

    /// Sets the colour (otherwise the next in the palette).
    pub fn colour(mut self, colour: Colour) -> Self {
        self.style.colour = Some(colour);
        self
    }

    /// Sets the dash pattern (otherwise the next in turn).
    pub fn dash(mut self, dash: Dash) -> Self {
        self.style.dash = Some(dash);
        self
    }

    /// Sets the marker (and turns markers on).
    pub fn marker(mut self, marker: Marker) -> Self {
        self.style.marker = Some(Some(marker));
        self
    }

    /// Sets the line width in px.
    pub fn width(mut self, width: f64) -> Self {
        self.style.width = width;
        self
    }
}

/// Whether a reference line is horizontal (at a y value) or vertical (at an x value).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Orientation {
    /// At y values, across the plot.
    Horizontal,
    /// At x values, from bottom to top.
    Vertical,
}

/// One or more straight lines across the plot sharing a style and one legend entry.
#[derive(Debug, Clone, PartialEq)]
pub struct RefLine {
    /// Horizontal or vertical.
    pub orientation: Orientation,
    /// The y (horizontal) or x (vertical) values of the lines.
    pub at: Vec<f64>,
    /// The legend label, if any.
    pub label: Option<String>,
    /// Colour.
    pub colour: Colour,
    /// Dash pattern.
    pub dash: Dash,
    /// Width, px.
    pub width: f64,
}

/// A line or scatter plot. Build it with the chained setters, then [`to_svg`](Plot::to_svg) or
/// [`write_svg`](Plot::write_svg).
///
/// Defaults: 720 × 440 px, no title, no axis labels, linear axes, x range tight around the data
/// (padded 4 % when a series has markers, so none is cut in half), y range padded 6 %, both widened to include
/// reference lines, light grid on, legend placed automatically.
#[derive(Debug, Clone, PartialEq)]
pub struct Plot {
    title: Option<String>,
    x_label: String,
    y_label: String,
    size: (f64, f64),
    x_scale: Scale,
    y_scale: Scale,
    x_range: Option<(f64, f64)>,
    y_range: Option<(f64, f64)>,
    grid: bool,
    legend: LegendPosition,
    series: Vec<Series>,
    ref_lines: Vec<RefLine>,
}

impl Default for Plot {
    fn default() -> Self {
        Plot::new()
    }
}

impl Plot {
    /// An empty plot with the defaults above.
    pub fn new() -> Self {
        Plot {
            title: None,
            x_label: String::new(),
            y_label: String::new(),
            size: (720.0, 440.0),
            x_scale: Scale::Linear,
            y_scale: Scale::Linear,
            x_range: None,
            y_range: None,
            grid: true,
            legend: LegendPosition::Auto,
            series: Vec::new(),
            ref_lines: Vec::new(),
        }
    }

    /// A plot of signals of a time history against t, x labelled `t (s)`; each signal is a line
    /// named after it.
    pub fn from_history(
        history: &(impl Signals + ?Sized),
        signals: &[&str],
    ) -> Result<Self, FigureError> {
        let mut plot = Plot::new().x_label("t (s)");
        for name in signals {
            plot.series
                .push(Series::from_history(*name, history, name)?);
        }
        Ok(plot)
    }

    /// Sets the title.
    pub fn title(mut self, title: impl Into<String>) -> Self {
        self.title = Some(title.into());
        self
    }

    /// Sets the x-axis label, with its unit, e.g. `t (s)`.
    pub fn x_label(mut self, label: impl Into<String>) -> Self {
        self.x_label = label.into();
        self
    }

    /// Sets the y-axis label, with its unit, e.g. `ψ (rad)`.
    pub fn y_label(mut self, label: impl Into<String>) -> Self {
        self.y_label = label.into();
        self
    }

    /// Sets the size in px (at least 200 × 150).
    pub fn size(mut self, width: f64, height: f64) -> Self {
        self.size = (width, height);
        self
    }

    /// Sets the x scale.
    pub fn x_scale(mut self, scale: Scale) -> Self {
        self.x_scale = scale;
        self
    }

    /// Sets the y scale.
    pub fn y_scale(mut self, scale: Scale) -> Self {
        self.y_scale = scale;
        self
    }

    /// Fixes the x range (data outside it is clipped).
    pub fn x_range(mut self, lo: f64, hi: f64) -> Self {
        self.x_range = Some((lo, hi));
        self
    }

    /// Fixes the y range (data outside it is clipped).
    pub fn y_range(mut self, lo: f64, hi: f64) -> Self {
        self.y_range = Some((lo, hi));
        self
    }

    /// Turns the light grid on or off.
    pub fn grid(mut self, on: bool) -> Self {
        self.grid = on;
        self
    }

    /// Sets where the legend goes.
    pub fn legend(mut self, position: LegendPosition) -> Self {
        self.legend = position;
        self
    }

    /// Adds a series.
    pub fn series(mut self, series: Series) -> Self {
        self.series.push(series);
        self
    }

    /// Adds a series (by reference, for loops).
    pub fn push_series(&mut self, series: Series) {
        self.series.push(series);
    }

    /// Adds an error band: horizontal dashed black lines at `lo` and `hi`, one legend entry.
    pub fn band(mut self, lo: f64, hi: f64, label: impl Into<String>) -> Self {
        self.ref_lines.push(RefLine {
            orientation: Orientation::Horizontal,
            at: vec![lo, hi],
            label: Some(label.into()),
            colour: Colour::BLACK,
            dash: Dash::LongDash,
            width: 1.2,
        });
        self
    }

    /// Adds a thin solid grey horizontal line at `y` (e.g. zero), with an optional label.
    pub fn hline(mut self, y: f64, label: Option<&str>) -> Self {
        self.ref_lines.push(RefLine {
            orientation: Orientation::Horizontal,
            at: vec![y],
            label: label.map(str::to_string),
            colour: Colour::GREY,
            dash: Dash::Solid,
            width: 1.0,
        });
        self
    }

    /// Adds a thin solid grey vertical line at `x` (e.g. Re λ = 0), with an optional label.
    pub fn vline(mut self, x: f64, label: Option<&str>) -> Self {
        self.ref_lines.push(RefLine {
            orientation: Orientation::Vertical,
            at: vec![x],
            label: label.map(str::to_string),
            colour: Colour::GREY,
            dash: Dash::Solid,
            width: 1.0,
        });
        self
    }

    /// Adds a reference line of any style.
    pub fn ref_line(mut self, line: RefLine) -> Self {
        self.ref_lines.push(line);
        self
    }

    /// Writes the SVG to `path`.
    pub fn write_svg(&self, path: &Path) -> Result<(), FigureError> {
        write_file(path, &self.to_svg()?)
    }

    fn validate(&self) -> Result<(), FigureError> {
        check_size(self.size.0, self.size.1)?;
        if self.series.iter().all(|s| s.x.is_empty()) {
            return Err(FigureError::NoData {
                title: self.title.clone(),
            });
        }
        for s in &self.series {
            if s.x.len() != s.y.len() {
                return Err(FigureError::LengthMismatch {
                    series: s.name.clone(),
                    x_len: s.x.len(),
                    y_len: s.y.len(),
                });
            }
            let what = format!("series '{}'", s.name);
            check_values(&what, "x", &s.x, self.x_scale)?;
            check_values(&what, "y", &s.y, self.y_scale)?;
        }
        for r in &self.ref_lines {
            let (axis, scale) = match r.orientation {
                Orientation::Horizontal => ("y", self.y_scale),
                Orientation::Vertical => ("x", self.x_scale),
            };
            check_values("reference line", axis, &r.at, scale)?;
        }
        if let Some(r) = self.x_range {
            check_range("x", r, self.x_scale)?;
        }
        if let Some(r) = self.y_range {
            check_range("y", r, self.y_scale)?;
        }
        Ok(())
    }

    /// The data range on one axis, including reference lines of that orientation.
    fn data_range(&self, horizontal_axis: bool) -> (f64, f64) {
        let orientation = if horizontal_axis {
            Orientation::Vertical
        } else {
            Orientation::Horizontal
        };
        let values = self
            .series
            .iter()
            .flat_map(|s| if horizontal_axis { &s.x } else { &s.y })
            .chain(
                self.ref_lines
                    .iter()
                    .filter(|r| r.orientation == orientation)
                    .flat_map(|r| &r.at),
            );
        values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
            (lo.min(v), hi.max(v))
        })
    }

    /// Renders the plot as an SVG document.
    pub fn to_svg(&self) -> Result<String, FigureError> {
        self.validate()?;
        let has_markers = self
            .series
            .iter()
            .any(|s| !s.style.line || s.style.marker.is_some());
        let x_range = self.x_range.unwrap_or_else(|| {
            let (lo, hi) = self.data_range(true);
            let pad = if has_markers || lo == hi { 0.04 } else { 0.0 };
            axis::pad_range(self.x_scale, lo, hi, pad)
        });
        let y_range = self.y_range.unwrap_or_else(|| {
            let (lo, hi) = self.data_range(false);
            axis::pad_range(self.y_scale, lo, hi, 0.06)
        });
        // Auto ranges of extreme data can overflow (e.g. ±1.7e308).
        check_range("x", x_range, self.x_scale)?;
        check_range("y", y_range, self.y_scale)?;
        let x_ticks = axis::ticks(self.x_scale, x_range.0, x_range.1, 8);
        let y_ticks = axis::ticks(self.y_scale, y_range.0, y_range.1, 7);

        let styles = self.resolved_styles();
        let entries = self.legend_entries(&styles);
        let show_legend = self.legend != LegendPosition::Hidden && !entries.is_empty();
        let legend_size = frame::legend_size(&entries);
        let right_extra = if show_legend && self.legend == LegendPosition::Outside {
            legend_size.0 + 12.0
        } else {
            0.0
        };
        let labels = frame::Labels {
            title: self.title.as_deref(),
            x: &self.x_label,
            y: &self.y_label,
        };
        let (width, height) = self.size;
        let area = frame::layout(width, height, &labels, &y_ticks, right_extra);
        // Long labels or a wide legend can leave too little room for the data.
        if area.width() < MIN_AREA || area.height() < MIN_AREA {
            return Err(FigureError::BadSize { width, height });
        }
        let x = Axis {
            scale: self.x_scale,
            lo: x_range.0,
            hi: x_range.1,
            px_lo: area.left,
            px_hi: area.right,
        };
        let y = Axis {
            scale: self.y_scale,
            lo: y_range.0,
            hi: y_range.1,
            px_lo: area.bottom,
            px_hi: area.top,
        };

        let mut svg = Svg::new(width, height);
        svg.raw(&format!(
            "<defs><clipPath id=\"plot-clip\"><rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\"/></clipPath></defs>",
            num(area.left),
            num(area.top),
            num(area.width()),
            num(area.height())
        ));
        svg.rect(
            area.left,
            area.top,
            area.width(),
            area.height(),
            "class=\"plot-area\" fill=\"none\" stroke=\"none\"",
        );
        if self.grid {
            frame::grid(&mut svg, &area, &x, &y, &x_ticks, &y_ticks);
        }
        svg.open_group("clip-path=\"url(#plot-clip)\"");
        self.draw_ref_lines(&mut svg, &area, &x, &y);
        let mut points = Vec::new();
        for (s, style) in self.series.iter().zip(&styles) {
            draw_series(&mut svg, s, style, &x, &y, &mut points);
        }
        svg.close_group();
        frame::axes(&mut svg, &area, (&x, &x_ticks), (&y, &y_ticks), &labels);
        if show_legend {
            let origin = frame::legend_origin(self.legend, &area, legend_size, &points);
            frame::legend(&mut svg, &entries, origin);
        }
        Ok(svg.finish())
    }

    /// Every series' style with its colour, dash and marker filled in turn.
    fn resolved_styles(&self) -> Vec<Resolved> {
        let (mut colours, mut dashes, mut markers) = (0usize, 0usize, 0usize);
        self.series
            .iter()
            .map(|s| {
                let colour = s.style.colour.unwrap_or_else(|| {
                    colours += 1;
                    Colour::PALETTE[(colours - 1) % Colour::PALETTE.len()]
                });
                let dash = s.style.line.then(|| {
                    s.style.dash.unwrap_or_else(|| {
                        dashes += 1;
                        Dash::CYCLE[(dashes - 1) % Dash::CYCLE.len()]
                    })
                });
                let marker = s.style.marker.map(|m| {
                    m.unwrap_or_else(|| {
                        markers += 1;
                        Marker::CYCLE[(markers - 1) % Marker::CYCLE.len()]
                    })
                });
                Resolved {
                    colour,
                    dash,
                    width: s.style.width,
                    marker,
                    marker_size: s.style.marker_size,
                }
            })
            .collect()
    }

    fn legend_entries(&self, styles: &[Resolved]) -> Vec<LegendEntry> {
        let series = self
            .series
            .iter()
            .zip(styles)
            .filter(|(s, _)| !s.name.is_empty())
            .map(|(s, r)| LegendEntry {
                label: s.name.clone(),
                colour: r.colour,
                dash: r.dash,
                width: r.width,
                marker: r.marker.map(|m| (m, r.marker_size)),
                edge: None,
            });
        let lines = self.ref_lines.iter().filter_map(|r| {
            r.label.as_ref().map(|label| LegendEntry {
                label: label.clone(),
                colour: r.colour,
                dash: Some(r.dash),
                width: r.width,
                marker: None,
                edge: None,
            })
        });
        series.chain(lines).collect()
    }

    fn draw_ref_lines(&self, svg: &mut Svg, area: &Area, x: &Axis, y: &Axis) {
        for r in &self.ref_lines {
            let dasharray = r
                .dash
                .dasharray(r.width)
                .map_or(String::new(), |d| format!(" stroke-dasharray=\"{d}\""));
            let class = if r.dash == Dash::LongDash && r.colour == Colour::BLACK {
                "band"
            } else {
                "ref-line"
            };
            let style = format!(
                "class=\"{class}\" stroke=\"{}\" stroke-width=\"{}\"{dasharray}",
                r.colour,
                num(r.width)
            );
            for &v in &r.at {
                match r.orientation {
                    Orientation::Horizontal => {
                        let py = y.map(v);
                        svg.line((area.left, py), (area.right, py), &style);
                    }
                    Orientation::Vertical => {
                        let px = x.map(v);
                        svg.line((px, area.top), (px, area.bottom), &style);
                    }
                }
            }
        }
    }
}

/// A series' style with every choice made.
struct Resolved {
    colour: Colour,
    dash: Option<Dash>,
    width: f64,
    marker: Option<Marker>,
    marker_size: f64,
}

/// Draws one series and collects its pixel points (with long segments subdivided) for the
/// legend placement.
fn draw_series(
    svg: &mut Svg,
    s: &Series,
    style: &Resolved,
    x: &Axis,
    y: &Axis,
    points: &mut Vec<(f64, f64)>,
) {
    let px: Vec<(f64, f64)> =
        s.x.iter()
            .zip(&s.y)
            .map(|(&a, &b)| (x.map(a), y.map(b)))
            .collect();
    svg.open_group(&format!(
        "class=\"series\" data-name=\"{}\"",
        super::canvas::escape(&s.name)
    ));
    if let Some(dash) = style.dash {
        let mut d = String::with_capacity(px.len() * 14);
        for (i, (a, b)) in px.iter().enumerate() {
            d.push(if i == 0 { 'M' } else { 'L' });
            d.push_str(&num(*a));
            d.push(' ');
            d.push_str(&num(*b));
        }
        let dasharray = dash
            .dasharray(style.width)
            .map_or(String::new(), |d| format!(" stroke-dasharray=\"{d}\""));
        svg.raw(&format!(
            "<path d=\"{d}\" fill=\"none\" stroke=\"{}\" stroke-width=\"{}\" stroke-linejoin=\"round\" stroke-linecap=\"butt\"{dasharray}/>",
            style.colour,
            num(style.width)
        ));
        for w in px.windows(2) {
            let (a, b) = (w[0], w[1]);
            let steps = ((b.0 - a.0).hypot(b.1 - a.1) / 4.0).ceil().min(200.0) as usize;
            for k in 0..steps.max(1) {
                let f = k as f64 / steps.max(1) as f64;
                points.push((a.0 + (b.0 - a.0) * f, a.1 + (b.1 - a.1) * f));
            }
        }
    }
    if let Some(m) = style.marker {
        for &p in &px {
            frame::marker(svg, m, p, style.marker_size, style.colour);
        }
    }
    points.extend_from_slice(&px);
    svg.close_group();
}
