//! Colours, line dashes, markers and colour maps.

use std::fmt;

/// An sRGB colour.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Colour(pub u8, pub u8, pub u8);

impl Colour {
    /// Black.
    pub const BLACK: Colour = Colour(0, 0, 0);
    /// Mid grey, for reference lines.
    pub const GREY: Colour = Colour(0x80, 0x80, 0x80);

    /// The colour-blind-safe palette of Okabe and Ito (2008) without its yellow, which is too
    /// light on white; series take these in turn.
    pub const PALETTE: [Colour; 7] = [
        Colour(0x00, 0x00, 0x00), // black
        Colour(0x00, 0x72, 0xB2), // blue
        Colour(0xD5, 0x5E, 0x00), // vermillion
        Colour(0x00, 0x9E, 0x73), // bluish green
        Colour(0xCC, 0x79, 0xA7), // reddish purple
        Colour(0xE6, 0x9F, 0x00), // orange
        Colour(0x56, 0xB4, 0xE9), // sky blue
    ];

    /// Linear interpolation between two colours, `f` in [0, 1].
    pub fn mix(self, other: Colour, f: f64) -> Colour {
        let f = f.clamp(0.0, 1.0);
        let lerp = |a: u8, b: u8| (f64::from(a) + (f64::from(b) - f64::from(a)) * f).round() as u8;
        Colour(
            lerp(self.0, other.0),
            lerp(self.1, other.1),
            lerp(self.2, other.2),
        )
    }
}

impl fmt::Display for Colour {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "#{:02x}{:02x}{:02x}", self.0, self.1, self.2)
    }
}

/// A line's dash pattern.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dash {
    /// Continuous.
    Solid,
    /// Medium dashes.
    Dashed,
    /// Dash, dot.
    DashDot,
    /// Dots.
    Dotted,
    /// Long dashes with wide gaps (the error band's lines).
    LongDash,
}

impl Dash {
    /// Series take these in turn, with the colours, so that curves differ in grey-scale print
    /// too. `LongDash` is kept for reference lines.
    pub const CYCLE: [Dash; 4] = [Dash::Solid, Dash::Dashed, Dash::DashDot, Dash::Dotted];

    /// The SVG `stroke-dasharray` for a line of width `w`, or `None` for solid.
    pub(crate) fn dasharray(self, w: f64) -> Option<String> {
        let pattern: &[f64] = match self {
            Dash::Solid => return None,
            Dash::Dashed => &[4.0, 2.0],
            Dash::DashDot => &[5.0, 1.8, 1.0, 1.8],
            Dash::Dotted => &[1.0, 1.6],
            Dash::LongDash => &[7.0, 4.0],
        };
        // Scale with the width (at least as for 1.5 px) so patterns stay legible.
        let scale = w.max(1.5);
        let parts: Vec<String> = pattern
            .iter()
            .map(|p| super::canvas::num(p * scale))
            .collect();
        Some(parts.join(" "))
    }
}

/// A point marker.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Marker {
    /// Filled circle.
    Circle,
    /// Filled square.
    Square,
    /// Filled triangle, point up.
    Triangle,
    /// Filled diamond.
    Diamond,
    /// Diagonal cross (×).
    Cross,
    /// Upright cross (+).
    Plus,
}

impl Marker {
    /// Markers taken in turn by marker series.
    pub const CYCLE: [Marker; 6] = [
        Marker::Circle,
        Marker::Square,
        Marker::Triangle,
        Marker::Diamond,
        Marker::Cross,
        Marker::Plus,
    ];
}

/// How a series is drawn. `None` fields take the next colour, dash or marker in turn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SeriesStyle {
    /// Draw a line through the points.
    pub line: bool,
    /// Line colour (and marker colour).
    pub colour: Option<Colour>,
    /// Dash pattern.
    pub dash: Option<Dash>,
    /// Line width in px (default 1.8).
    pub width: f64,
    /// Marker at each point, if any; `Some(None)` means "the next marker in turn".
    pub marker: Option<Option<Marker>>,
    /// Marker size (diameter) in px (default 7).
    pub marker_size: f64,
}

impl SeriesStyle {
    /// A line, no markers.
    pub const LINE: SeriesStyle = SeriesStyle {
        line: true,
        colour: None,
        dash: None,
        width: 1.8,
        marker: None,
        marker_size: 7.0,
    };
    /// Markers only, no line (a scatter plot, a root locus).
    pub const MARKERS: SeriesStyle = SeriesStyle {
        line: false,
        marker: Some(None),
        ..SeriesStyle::LINE
    };
    /// A line with markers at the points.
    pub const LINE_MARKERS: SeriesStyle = SeriesStyle {
        marker: Some(None),
        ..SeriesStyle::LINE
    };
}

impl Default for SeriesStyle {
    fn default() -> Self {
        SeriesStyle::LINE
    }
}

/// A colour map for heat maps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ColourMap {
    /// Perceptually uniform, dark blue to yellow (matplotlib's viridis).
    Viridis,
    /// Blue below `centre`, white at it, red above, symmetric about it: for signed values such
    /// as the largest eigenvalue real part (stable blue, unstable red).
    Diverging {
        /// The value shown white.
        centre: f64,
    },
}

/// viridis sampled at ten equal steps (matplotlib's `viridis(10)`).
const VIRIDIS: [Colour; 10] = [
    Colour(0x44, 0x01, 0x54),
    Colour(0x48, 0x28, 0x78),
    Colour(0x3e, 0x49, 0x89),
    Colour(0x31, 0x68, 0x8e),
    Colour(0x26, 0x82, 0x8e),
    Colour(0x1f, 0x9e, 0x89),
    Colour(0x35, 0xb7, 0x79),
    Colour(0x6e, 0xce, 0x58),
    Colour(0xb5, 0xde, 0x2b),
    Colour(0xfd, 0xe7, 0x25),
];

/// ColorBrewer RdBu, 11 classes, from blue (low) to red (high).
const BLUE_WHITE_RED: [Colour; 11] = [
    Colour(0x05, 0x30, 0x61),
    Colour(0x21, 0x66, 0xac),
    Colour(0x43, 0x93, 0xc3),
    Colour(0x92, 0xc5, 0xde),
    Colour(0xd1, 0xe5, 0xf0),
    Colour(0xf7, 0xf7, 0xf7),
    Colour(0xfd, 0xdb, 0xc7),
    Colour(0xf4, 0xa5, 0x82),
    Colour(0xd6, 0x60, 0x4d),
    Colour(0xb2, 0x18, 0x2b),
    Colour(0x67, 0x00, 0x1f),
];

impl ColourMap {
    /// The colour at `f` in [0, 1] along the map (clamped).
    pub fn at(self, f: f64) -> Colour {
        let table: &[Colour] = match self {
            ColourMap::Viridis => &VIRIDIS,
            ColourMap::Diverging { .. } => &BLUE_WHITE_RED,
        };
        let x = f.clamp(0.0, 1.0) * (table.len() - 1) as f64;
        let i = (x.floor() as usize).min(table.len() - 2);
        table[i].mix(table[i + 1], x - i as f64)
    }

    /// The value range shown: the data range for viridis; for a diverging map the range made
    /// symmetric about the centre, so the centre is white.
    pub(crate) fn range(self, lo: f64, hi: f64) -> (f64, f64) {
        match self {
            ColourMap::Viridis => (lo, hi),
            ColourMap::Diverging { centre } => {
                let half = (hi - centre).abs().max((centre - lo).abs());
                (centre - half, centre + half)
            }
        }
    }
}
