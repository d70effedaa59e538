//! Heat maps of a value over a grid of two parameters, with contours and labelled points.

use std::path::Path;

use super::axis::{self, Axis, Scale};
use super::canvas::{Anchor, Svg, num, text_width};
use super::frame::{self, LegendEntry, LegendPosition, TICK_FONT};
use super::style::{Colour, ColourMap, Dash, Marker};
use super::{FigureError, MIN_AREA, check_range, check_size, check_values, write_file};

/// A contour line at a level, with an optional legend label.
#[derive(Debug, Clone, PartialEq)]
struct Contour {
    level: f64,
    label: Option<String>,
    dash: Dash,
}

/// A labelled point drawn over the map (e.g. the paper's device, our optimum).
#[derive(Debug, Clone, PartialEq)]
struct Point {
    x: f64,
    y: f64,
    label: String,
    marker: Marker,
    colour: Colour,
}

/// A heat map: `values[j * x.len() + i]` is the value at `(x(i), y(j))`, the centre of a cell.
/// Cell edges lie halfway between centres (in log coordinates on a log axis), the outer ones
/// half a step beyond the outer centres.
///
/// Defaults: 720 × 480 px, linear axes, [`ColourMap::Viridis`], no contours, no points,
/// colour range the data range (made symmetric about the centre for a diverging map).
#[derive(Debug, Clone, PartialEq)]
pub struct HeatMap {
    title: Option<String>,
    x_label: String,
    y_label: String,
    value_label: String,
    size: (f64, f64),
    x: Vec<f64>,
    y: Vec<f64>,
    values: Vec<f64>,
    x_scale: Scale,
    y_scale: Scale,
    colour_map: ColourMap,
    colour_range: Option<(f64, f64)>,
    contours: Vec<Contour>,
    points: Vec<Point>,
    legend: LegendPosition,
}

impl HeatMap {
    /// A heat map of `values` (row-major, one row per `y`) over the grid `x` × `y`; both grids
    /// strictly increasing with at least two points.
    pub fn new(x: Vec<f64>, y: Vec<f64>, values: Vec<f64>) -> Self {
        HeatMap {
            title: None,
            x_label: String::new(),
            y_label: String::new(),
            value_label: String::new(),
            size: (720.0, 480.0),
            x,
            y,
            values,
            x_scale: Scale::Linear,
            y_scale: Scale::Linear,
            colour_map: ColourMap::Viridis,
            colour_range: None,
            contours: Vec::new(),
            points: Vec::new(),
            legend: LegendPosition::Auto,
        }
    }

    /// Sets the title.
    pub fn title(mut self, title: impl Into<String>) -> Self {
        self.title = Some(title.into());
        self
    }

    /// Sets the x-axis label, with its unit.
    pub fn x_label(mut self, label: impl Into<String>) -> Self {
        self.x_label = label.into();
        self
    }

    /// Sets the y-axis label, with its unit.
    pub fn y_label(mut self, label: impl Into<String>) -> Self {
        self.y_label = label.into();
        self
    }

    /// Sets the colour bar's label, with its unit, e.g. `max Re λ (1/s)`.
    pub fn value_label(mut self, label: impl Into<String>) -> Self {
        self.value_label = label.into();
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

    /// Sets the colour map.
    pub fn colour_map(mut self, map: ColourMap) -> Self {
        self.colour_map = map;
        self
    }

    /// Fixes the range of values the colours span (values outside get the end colours).
    pub fn colour_range(mut self, lo: f64, hi: f64) -> Self {
        self.colour_range = Some((lo, hi));
        self
    }

    /// Adds a contour line at `level` (solid black for the first, then dashed), with an optional
    /// legend label, e.g. `stability boundary` at 0.
    pub fn contour(mut self, level: f64, label: Option<&str>) -> Self {
        let dash = if self.contours.is_empty() {
            Dash::Solid
        } else {
            Dash::Dashed
        };
        self.contours.push(Contour {
            level,
            label: label.map(str::to_string),
            dash,
        });
        self
    }

    /// Adds a labelled point (markers in turn, filled black, white, orange in turn; white ones
    /// edged in black so they show on light cells and in the legend).
    pub fn point(mut self, x: f64, y: f64, label: impl Into<String>) -> Self {
        let n = self.points.len();
        self.points.push(Point {
            x,
            y,
            label: label.into(),
            marker: Marker::CYCLE[n % Marker::CYCLE.len()],
            colour: [Colour::BLACK, Colour(0xff, 0xff, 0xff), Colour::PALETTE[5]][n % 3],
        });
        self
    }

    /// Sets where the legend (contours and points) goes; [`LegendPosition::Outside`] is taken
    /// as top right, the colour bar being outside.
    pub fn legend(mut self, position: LegendPosition) -> Self {
        self.legend = position;
        self
    }

    /// Writes the SVG to `path`.
    pub fn write_svg(&self, path: &Path) -> Result<(), FigureError> {
        write_file(path, &self.to_svg()?)
    }

    fn validate(&self) -> Result<(), FigureError> {
        check_size(self.size.0, self.size.1)?;
        for (name, grid, scale) in [("x", &self.x, self.x_scale), ("y", &self.y, self.y_scale)] {
            if grid.len() < 2 {
                return Err(FigureError::BadGrid(format!(
                    "the {name} grid has {} points, at least 2 are needed",
                    grid.len()
                )));
            }
            check_values(&format!("{name} grid"), name, grid, scale)?;
            if let Some(i) = grid.windows(2).position(|w| w[1] <= w[0]) {
                return Err(FigureError::BadGrid(format!(
                    "the {name} grid is not strictly increasing at index {}",
                    i + 1
                )));
            }
        }
        let cells = self.x.len() * self.y.len();
        if self.values.len() != cells {
            return Err(FigureError::BadGrid(format!(
                "{} values for a {} × {} grid ({cells} expected)",
                self.values.len(),
                self.x.len(),
                self.y.len()
            )));
        }
        check_values("heat map", "cell", &self.values, Scale::Linear)?;
        if let Some(r) = self.colour_range {
            check_range("colour", r, Scale::Linear)?;
        }
        for p in &self.points {
            let what = format!("point '{}'", p.label);
            check_values(&what, "x", &[p.x], self.x_scale)?;
            check_values(&what, "y", &[p.y], self.y_scale)?;
        }
        let levels: Vec<f64> = self.contours.iter().map(|c| c.level).collect();
        check_values("contour", "level", &levels, Scale::Linear)
    }

    /// Renders the heat map as an SVG document.
    pub fn to_svg(&self) -> Result<String, FigureError> {
        self.validate()?;
        let x_edges = edges(&self.x, self.x_scale);
        let y_edges = edges(&self.y, self.y_scale);
        let (x_lo, x_hi) = (x_edges[0], x_edges[x_edges.len() - 1]);
        let (y_lo, y_hi) = (y_edges[0], y_edges[y_edges.len() - 1]);
        check_range("x", (x_lo, x_hi), self.x_scale)?;
        check_range("y", (y_lo, y_hi), self.y_scale)?;
        let x_ticks = axis::ticks(self.x_scale, x_lo, x_hi, 8);
        let y_ticks = axis::ticks(self.y_scale, y_lo, y_hi, 7);

        let (v_lo, v_hi) = self.colour_range.unwrap_or_else(|| {
            let (lo, hi) = self
                .values
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                    (a.min(v), b.max(v))
                });
            let (lo, hi) = self.colour_map.range(lo, hi);
            if lo == hi {
                axis::pad_range(Scale::Linear, lo, hi, 0.0)
            } else {
                (lo, hi)
            }
        });
        check_range("colour", (v_lo, v_hi), Scale::Linear)?;
        let bar_ticks = axis::linear_ticks(v_lo, v_hi, 6);
        let bar_label_width = bar_ticks
            .ticks
            .iter()
            .filter_map(|t| t.label.as_deref())
            .map(|l| text_width(l, TICK_FONT))
            .fold(0.0, f64::max);
        const BAR_GAP: f64 = 18.0;
        const BAR_WIDTH: f64 = 16.0;
        let value_label_room = if self.value_label.is_empty() {
            0.0
        } else {
            frame::LABEL_FONT + 12.0
        };
        let right_extra = BAR_GAP + BAR_WIDTH + 9.0 + bar_label_width + value_label_room;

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
            lo: x_lo,
            hi: x_hi,
            px_lo: area.left,
            px_hi: area.right,
        };
        let y = Axis {
            scale: self.y_scale,
            lo: y_lo,
            hi: y_hi,
            px_lo: area.bottom,
            px_hi: area.top,
        };
        let colour_of = |v: f64| self.colour_map.at((v - v_lo) / (v_hi - v_lo));

        let mut svg = Svg::new(width, height);
        svg.open_group("class=\"cells\" shape-rendering=\"crispEdges\"");
        let nx = self.x.len();
        for j in 0..self.y.len() {
            let (top, bottom) = (y.map(y_edges[j + 1]), y.map(y_edges[j]));
            for i in 0..nx {
                let (left, right) = (x.map(x_edges[i]), x.map(x_edges[i + 1]));
                // A hair wider than the cell so anti-aliasing leaves no seams.
                svg.rect(
                    left,
                    top,
                    right - left + 0.3,
                    bottom - top + 0.3,
                    &format!("fill=\"{}\"", colour_of(self.values[j * nx + i])),
                );
            }
        }
        svg.close_group();

        let cx: Vec<f64> = self.x.iter().map(|&v| x.map(v)).collect();
        let cy: Vec<f64> = self.y.iter().map(|&v| y.map(v)).collect();
        let mut occupied = Vec::new();
        for c in &self.contours {
            let mut d = String::new();
            for line in super::contour::polylines(&cx, &cy, &self.values, c.level) {
                for (k, p) in line.iter().enumerate() {
                    d.push(if k == 0 { 'M' } else { 'L' });
                    d.push_str(&format!("{} {}", num(p.0), num(p.1)));
                }
                occupied.extend(line);
            }
            let dasharray = c
                .dash
                .dasharray(1.8)
                .map_or(String::new(), |d| format!(" stroke-dasharray=\"{d}\""));
            svg.raw(&format!(
                "<path class=\"contour\" data-level=\"{}\" d=\"{d}\" fill=\"none\" stroke=\"#000000\" stroke-width=\"1.8\" stroke-linejoin=\"round\"{dasharray}/>",
                c.level
            ));
        }
        for p in &self.points {
            let at = (x.map(p.x), y.map(p.y));
            occupied.push(at);
            frame::marker_with_edge(
                &mut svg,
                p.marker,
                at,
                POINT_SIZE,
                p.colour,
                point_edge(p.colour),
            );
        }
        frame::axes(&mut svg, &area, (&x, &x_ticks), (&y, &y_ticks), &labels);
        self.colour_bar(
            &mut svg,
            &area,
            (v_lo, v_hi),
            &bar_ticks,
            BAR_GAP,
            BAR_WIDTH,
        );

        let entries: Vec<LegendEntry> = self
            .contours
            .iter()
            .filter_map(|c| {
                c.label.as_ref().map(|l| LegendEntry {
                    label: l.clone(),
                    colour: Colour::BLACK,
                    dash: Some(c.dash),
                    width: 1.8,
                    marker: None,
                    edge: None,
                })
            })
            .chain(self.points.iter().map(|p| LegendEntry {
                label: p.label.clone(),
                colour: p.colour,
                dash: None,
                width: 1.0,
                marker: Some((p.marker, POINT_SIZE)),
                edge: Some(point_edge(p.colour)),
            }))
            .collect();
        if !entries.is_empty() && self.legend != LegendPosition::Hidden {
            let position = match self.legend {
                LegendPosition::Outside => LegendPosition::TopRight,
                p => p,
            };
            let size = frame::legend_size(&entries);
            let origin = frame::legend_origin(position, &area, size, &occupied);
            frame::legend(&mut svg, &entries, origin);
        }
        Ok(svg.finish())
    }

    fn colour_bar(
        &self,
        svg: &mut Svg,
        area: &frame::Area,
        (v_lo, v_hi): (f64, f64),
        ticks: &axis::Ticks,
        gap: f64,
        bar_width: f64,
    ) {
        let left = area.right + gap;
        let mut stops = String::new();
        const STOPS: usize = 20;
        for k in 0..=STOPS {
            let f = k as f64 / STOPS as f64;
            stops.push_str(&format!(
                "<stop offset=\"{}\" stop-color=\"{}\"/>",
                num(f),
                self.colour_map.at(f)
            ));
        }
        svg.raw(&format!(
            "<defs><linearGradient id=\"colour-bar\" x1=\"0\" y1=\"1\" x2=\"0\" y2=\"0\">{stops}</linearGradient></defs>"
        ));
        svg.rect(
            left,
            area.top,
            bar_width,
            area.height(),
            "class=\"colour-bar\" fill=\"url(#colour-bar)\" stroke=\"#000000\" stroke-width=\"0.8\"",
        );
        let bar = Axis {
            scale: Scale::Linear,
            lo: v_lo,
            hi: v_hi,
            px_lo: area.bottom,
            px_hi: area.top,
        };
        let mut widest: f64 = 0.0;
        for t in &ticks.ticks {
            let py = bar.map(t.value);
            svg.line(
                (left + bar_width, py),
                (left + bar_width + 4.0, py),
                "stroke=\"#000000\" stroke-width=\"1\"",
            );
            if let Some(label) = &t.label {
                widest = widest.max(text_width(label, TICK_FONT));
                svg.text(
                    (left + bar_width + 7.0, py + TICK_FONT * 0.35),
                    label,
                    TICK_FONT,
                    Anchor::Start,
                    None,
                    "",
                );
            }
        }
        if let Some(factor) = &ticks.factor {
            svg.text(
                (left, area.top - 6.0),
                factor,
                TICK_FONT,
                Anchor::Start,
                None,
                "",
            );
        }
        for c in &self.contours {
            if c.level >= v_lo && c.level <= v_hi {
                let py = bar.map(c.level);
                svg.line(
                    (left, py),
                    (left + bar_width, py),
                    "stroke=\"#000000\" stroke-width=\"1.8\"",
                );
            }
        }
        if !self.value_label.is_empty() {
            let x = left + bar_width + 9.0 + widest + 6.0 + frame::LABEL_FONT * 0.8;
            svg.text(
                (x, (area.top + area.bottom) / 2.0),
                &self.value_label,
                frame::LABEL_FONT,
                Anchor::Middle,
                Some(-90.0),
                "class=\"value-label\"",
            );
        }
    }
}

/// Marker size of labelled points, px.
const POINT_SIZE: f64 = 10.0;

/// A white edge on a black marker, a black edge on any other.
fn point_edge(fill: Colour) -> (Colour, f64) {
    if fill == Colour::BLACK {
        (Colour(0xff, 0xff, 0xff), 1.0)
    } else {
        (Colour::BLACK, 1.2)
    }
}

/// Cell edges around strictly increasing centres, in the scale's coordinates.
fn edges(centres: &[f64], scale: Scale) -> Vec<f64> {
    let to = |v: f64| match scale {
        Scale::Linear => v,
        Scale::Log10 => v.log10(),
    };
    let from = |u: f64| match scale {
        Scale::Linear => u,
        Scale::Log10 => 10f64.powf(u),
    };
    let u: Vec<f64> = centres.iter().map(|&v| to(v)).collect();
    let n = u.len();
    let mut e = Vec::with_capacity(n + 1);
    e.push(u[0] - (u[1] - u[0]) / 2.0);
    for w in u.windows(2) {
        e.push((w[0] + w[1]) / 2.0);
    }
    e.push(u[n - 1] + (u[n - 1] - u[n - 2]) / 2.0);
    e.into_iter().map(from).collect()
}
