//! The parts every figure shares: margins, frame, ticks, labels, title and legend.

use super::axis::{Axis, Ticks};
use super::canvas::{Anchor, Svg, num, text_width};
use super::style::{Colour, Dash, Marker};

pub(crate) const TICK_FONT: f64 = 13.0;
pub(crate) const LABEL_FONT: f64 = 15.0;
pub(crate) const TITLE_FONT: f64 = 16.0;
pub(crate) const LEGEND_FONT: f64 = 13.0;
const TICK_LENGTH: f64 = 5.0;
const MINOR_TICK_LENGTH: f64 = 3.0;
const GRID_COLOUR: &str = "#e3e3e3";

/// The plot area in pixels.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Area {
    pub left: f64,
    pub top: f64,
    pub right: f64,
    pub bottom: f64,
}

impl Area {
    pub fn width(&self) -> f64 {
        self.right - self.left
    }

    pub fn height(&self) -> f64 {
        self.bottom - self.top
    }
}

/// The texts around the plot area.
pub(crate) struct Labels<'a> {
    pub title: Option<&'a str>,
    pub x: &'a str,
    pub y: &'a str,
}

fn widest_label(ticks: &Ticks) -> f64 {
    ticks
        .ticks
        .iter()
        .filter_map(|t| t.label.as_deref())
        .map(|l| text_width(l, TICK_FONT))
        .fold(0.0, f64::max)
}

/// The plot area of a `width` × `height` figure, leaving room for the labels and `right_extra`
/// px on the right (a colour bar, an outside legend).
pub(crate) fn layout(
    width: f64,
    height: f64,
    labels: &Labels<'_>,
    y_ticks: &Ticks,
    right_extra: f64,
) -> Area {
    let y_label_room = if labels.y.is_empty() {
        0.0
    } else {
        LABEL_FONT + 10.0
    };
    let left = 10.0 + y_label_room + widest_label(y_ticks) + 6.0 + TICK_LENGTH;
    let mut top = match labels.title {
        Some(_) => 14.0 + TITLE_FONT + 14.0,
        None => 14.0,
    };
    if y_ticks.factor.is_some() {
        top = top.max(TICK_FONT + 12.0);
    }
    let x_label_room = if labels.x.is_empty() {
        0.0
    } else {
        LABEL_FONT + 10.0
    };
    let bottom = TICK_LENGTH + 6.0 + TICK_FONT + 6.0 + x_label_room + 8.0;
    Area {
        left,
        top,
        right: width - 18.0 - right_extra,
        bottom: height - bottom,
    }
}

/// Light grid lines at the labelled ticks.
pub(crate) fn grid(svg: &mut Svg, area: &Area, x: &Axis, y: &Axis, xt: &Ticks, yt: &Ticks) {
    svg.open_group(&format!(
        "class=\"grid\" stroke=\"{GRID_COLOUR}\" stroke-width=\"0.8\""
    ));
    for t in xt.ticks.iter().filter(|t| t.label.is_some()) {
        let px = x.map(t.value);
        svg.line((px, area.top), (px, area.bottom), "");
    }
    for t in yt.ticks.iter().filter(|t| t.label.is_some()) {
        let py = y.map(t.value);
        svg.line((area.left, py), (area.right, py), "");
    }
    svg.close_group();
}

/// The frame, outward ticks, tick labels, axis labels and title.
pub(crate) fn axes(
    svg: &mut Svg,
    area: &Area,
    (x, xt): (&Axis, &Ticks),
    (y, yt): (&Axis, &Ticks),
    labels: &Labels<'_>,
) {
    svg.rect(
        area.left,
        area.top,
        area.width(),
        area.height(),
        "class=\"frame\" fill=\"none\" stroke=\"#000000\" stroke-width=\"1\"",
    );
    svg.open_group("class=\"ticks\" stroke=\"#000000\" stroke-width=\"1\"");
    for t in &xt.ticks {
        let px = x.map(t.value);
        let len = if t.label.is_some() {
            TICK_LENGTH
        } else {
            MINOR_TICK_LENGTH
        };
        svg.line((px, area.bottom), (px, area.bottom + len), "");
    }
    for t in &yt.ticks {
        let py = y.map(t.value);
        let len = if t.label.is_some() {
            TICK_LENGTH
        } else {
            MINOR_TICK_LENGTH
        };
        svg.line((area.left - len, py), (area.left, py), "");
    }
    svg.close_group();
    svg.open_group("class=\"tick-labels\" fill=\"#000000\"");
    let x_label_baseline = area.bottom + TICK_LENGTH + 4.0 + TICK_FONT;
    for t in &xt.ticks {
        if let Some(label) = &t.label {
            svg.text(
                (x.map(t.value), x_label_baseline),
                label,
                TICK_FONT,
                Anchor::Middle,
                None,
                "",
            );
        }
    }
    for t in &yt.ticks {
        if let Some(label) = &t.label {
            let py = y.map(t.value) + TICK_FONT * 0.35;
            svg.text(
                (area.left - TICK_LENGTH - 4.0, py),
                label,
                TICK_FONT,
                Anchor::End,
                None,
                "",
            );
        }
    }
    if let Some(factor) = &xt.factor {
        svg.text(
            (area.right, x_label_baseline + TICK_FONT + 4.0),
            factor,
            TICK_FONT,
            Anchor::End,
            None,
            "",
        );
    }
    if let Some(factor) = &yt.factor {
        svg.text(
            (area.left, area.top - 6.0),
            factor,
            TICK_FONT,
            Anchor::Start,
            None,
            "",
        );
    }
    svg.close_group();
    if !labels.x.is_empty() {
        let baseline = x_label_baseline + 8.0 + LABEL_FONT;
        svg.text(
            ((area.left + area.right) / 2.0, baseline),
            labels.x,
            LABEL_FONT,
            Anchor::Middle,
            None,
            "class=\"x-label\"",
        );
    }
    if !labels.y.is_empty() {
        let x = 10.0 + LABEL_FONT * 0.8;
        svg.text(
            (x, (area.top + area.bottom) / 2.0),
            labels.y,
            LABEL_FONT,
            Anchor::Middle,
            Some(-90.0),
            "class=\"y-label\"",
        );
    }
    if let Some(title) = labels.title {
        svg.text(
            ((area.left + area.right) / 2.0, 14.0 + TITLE_FONT),
            title,
            TITLE_FONT,
            Anchor::Middle,
            None,
            "class=\"title\" font-weight=\"bold\"",
        );
    }
}

/// Draws a marker centred at (x, y), filled with `colour` and edged thinly in white (so that
/// overlapping markers stay apart).
pub(crate) fn marker(svg: &mut Svg, kind: Marker, at: (f64, f64), size: f64, colour: Colour) {
    marker_with_edge(svg, kind, at, size, colour, (Colour(0xff, 0xff, 0xff), 0.6));
}

/// Draws a marker with a given edge colour and width.
pub(crate) fn marker_with_edge(
    svg: &mut Svg,
    kind: Marker,
    (x, y): (f64, f64),
    size: f64,
    colour: Colour,
    (edge, edge_width): (Colour, f64),
) {
    let r = size / 2.0;
    let fill = format!(
        "fill=\"{colour}\" stroke=\"{edge}\" stroke-width=\"{}\"",
        num(edge_width)
    );
    match kind {
        Marker::Circle => svg.raw(&format!(
            "<circle cx=\"{}\" cy=\"{}\" r=\"{}\" {fill}/>",
            num(x),
            num(y),
            num(r)
        )),
        Marker::Square => {
            let s = r * 0.9;
            svg.rect(x - s, y - s, 2.0 * s, 2.0 * s, &fill);
        }
        Marker::Triangle => {
            let s = r * 1.15;
            svg.raw(&format!(
                "<path d=\"M{} {}L{} {}L{} {}Z\" {fill}/>",
                num(x),
                num(y - s),
                num(x + s * 0.866),
                num(y + s * 0.5),
                num(x - s * 0.866),
                num(y + s * 0.5)
            ));
        }
        Marker::Diamond => {
            let s = r * 1.15;
            svg.raw(&format!(
                "<path d=\"M{} {}L{} {}L{} {}L{} {}Z\" {fill}/>",
                num(x),
                num(y - s),
                num(x + s * 0.75),
                num(y),
                num(x),
                num(y + s),
                num(x - s * 0.75),
                num(y)
            ));
        }
        Marker::Cross | Marker::Plus => {
            let s = r * 0.9;
            let stroke = format!("fill=\"none\" stroke=\"{colour}\" stroke-width=\"1.6\"");
            let d = if kind == Marker::Cross {
                format!(
                    "M{} {}L{} {}M{} {}L{} {}",
                    num(x - s),
                    num(y - s),
                    num(x + s),
                    num(y + s),
                    num(x - s),
                    num(y + s),
                    num(x + s),
                    num(y - s)
                )
            } else {
                format!(
                    "M{} {}L{} {}M{} {}L{} {}",
                    num(x - s),
                    num(y),
                    num(x + s),
                    num(y),
                    num(x),
                    num(y - s),
                    num(x),
                    num(y + s)
                )
            };
            svg.raw(&format!("<path d=\"{d}\" {stroke}/>"));
        }
    }
}

/// Where the legend goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LegendPosition {
    /// The inside corner that covers the fewest data points (ties: top right, top left, bottom
    /// right, bottom left).
    #[default]
    Auto,
    /// Inside, top right.
    TopRight,
    /// Inside, top left.
    TopLeft,
    /// Inside, bottom right.
    BottomRight,
    /// Inside, bottom left.
    BottomLeft,
    /// Outside, right of the plot area.
    Outside,
    /// No legend.
    Hidden,
}

/// One legend entry: a line sample (if `dash` is set) and/or a marker, then the label.
pub(crate) struct LegendEntry {
    pub label: String,
    pub colour: Colour,
    pub dash: Option<Dash>,
    pub width: f64,
    pub marker: Option<(Marker, f64)>,
    /// A marker edge other than the thin white one.
    pub edge: Option<(Colour, f64)>,
}

const LEGEND_PAD: f64 = 8.0;
const LEGEND_SAMPLE: f64 = 30.0;
const LEGEND_ROW: f64 = LEGEND_FONT * 1.55;

/// The legend box's size.
pub(crate) fn legend_size(entries: &[LegendEntry]) -> (f64, f64) {
    let text = entries
        .iter()
        .map(|e| text_width(&e.label, LEGEND_FONT))
        .fold(0.0, f64::max);
    (
        LEGEND_PAD * 2.0 + LEGEND_SAMPLE + 8.0 + text,
        LEGEND_PAD * 2.0 + LEGEND_ROW * entries.len() as f64 - (LEGEND_ROW - LEGEND_FONT) * 0.5,
    )
}

/// The legend's top-left corner, for an inside position; `points` are data points in px.
pub(crate) fn legend_origin(
    position: LegendPosition,
    area: &Area,
    (w, h): (f64, f64),
    points: &[(f64, f64)],
) -> (f64, f64) {
    const INSET: f64 = 8.0;
    let corner = |p: LegendPosition| match p {
        LegendPosition::TopLeft => (area.left + INSET, area.top + INSET),
        LegendPosition::BottomRight => (area.right - INSET - w, area.bottom - INSET - h),
        LegendPosition::BottomLeft => (area.left + INSET, area.bottom - INSET - h),
        LegendPosition::Outside => (area.right + 12.0, area.top),
        _ => (area.right - INSET - w, area.top + INSET),
    };
    if position != LegendPosition::Auto {
        return corner(position);
    }
    let candidates = [
        LegendPosition::TopRight,
        LegendPosition::TopLeft,
        LegendPosition::BottomRight,
        LegendPosition::BottomLeft,
    ];
    let covered = |(x0, y0): (f64, f64)| {
        points
            .iter()
            .filter(|(x, y)| {
                *x >= x0 - 4.0 && *x <= x0 + w + 4.0 && *y >= y0 - 4.0 && *y <= y0 + h + 4.0
            })
            .count()
    };
    let best = candidates
        .into_iter()
        .min_by_key(|p| covered(corner(*p)))
        .unwrap_or(LegendPosition::TopRight);
    corner(best)
}

/// Draws the legend box with its top-left corner at `origin`.
pub(crate) fn legend(svg: &mut Svg, entries: &[LegendEntry], origin: (f64, f64)) {
    let (w, h) = legend_size(entries);
    svg.open_group("class=\"legend\"");
    svg.rect(
        origin.0,
        origin.1,
        w,
        h,
        "fill=\"#ffffff\" fill-opacity=\"0.9\" stroke=\"#b0b0b0\" stroke-width=\"0.8\"",
    );
    for (i, e) in entries.iter().enumerate() {
        let centre_y = origin.1 + LEGEND_PAD + LEGEND_FONT * 0.5 + LEGEND_ROW * i as f64;
        let x0 = origin.0 + LEGEND_PAD;
        if let Some(dash) = e.dash {
            let dasharray = dash
                .dasharray(e.width)
                .map_or(String::new(), |d| format!(" stroke-dasharray=\"{d}\""));
            svg.line(
                (x0, centre_y),
                (x0 + LEGEND_SAMPLE, centre_y),
                &format!(
                    "stroke=\"{}\" stroke-width=\"{}\"{dasharray}",
                    e.colour,
                    num(e.width)
                ),
            );
        }
        if let Some((kind, size)) = e.marker {
            let at = (x0 + LEGEND_SAMPLE / 2.0, centre_y);
            match e.edge {
                Some(edge) => marker_with_edge(svg, kind, at, size, e.colour, edge),
                None => marker(svg, kind, at, size, e.colour),
            }
        }
        svg.text(
            (x0 + LEGEND_SAMPLE + 8.0, centre_y + LEGEND_FONT * 0.35),
            &e.label,
            LEGEND_FONT,
            Anchor::Start,
            None,
            "",
        );
    }
    svg.close_group();
}
