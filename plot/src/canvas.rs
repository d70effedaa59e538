//! A minimal SVG writer: escaped text, compact numbers, and a text-width estimate for layout.

use std::fmt::Write;

/// The font stack of every figure (DejaVu Sans has every Greek letter and sub/superscript used).
pub(crate) const FONT_FAMILY: &str = "DejaVu Sans, Helvetica, Arial, sans-serif";

/// A pixel coordinate or length, two decimals at most, trailing zeros dropped.
pub(crate) fn num(v: f64) -> String {
    let mut s = format!("{v:.2}");
    if s.contains('.') {
        while s.ends_with('0') {
            s.pop();
        }
        if s.ends_with('.') {
            s.pop();
        }
    }
    if s == "-0" { "0".to_string() } else { s }
}

/// XML-escaped text for content and attribute values.
pub(crate) fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c => out.push(c),
        }
    }
    out
}

/// Approximate width in px of `s` set in DejaVu Sans at `size` px (average advance widths per
/// character class; enough to size margins and the legend box).
pub(crate) fn text_width(s: &str, size: f64) -> f64 {
    // DejaVu Sans advance widths, in em, rounded up.
    s.chars()
        .map(|c| match c {
            'i' | 'j' | 'l' | '.' | ',' | ':' | ';' | '\'' | '|' | '!' => 0.32,
            ' ' => 0.33,
            'f' | 't' | 'r' | '(' | ')' | '[' | ']' | '-' => 0.42,
            'm' | 'w' | 'M' | 'W' | '%' => 0.98,
            '±' | '×' | '−' | '+' | '=' | '<' | '>' => 0.84,
            c if c.is_ascii_digit() => 0.64,
            c if c.is_uppercase() => 0.74,
            '⁰'..='⁹' | '¹' | '²' | '³' | '⁻' | '₀'..='₉' => 0.42,
            _ => 0.63,
        })
        .sum::<f64>()
        * size
}

/// Horizontal anchor of a text.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Anchor {
    Start,
    Middle,
    End,
}

/// An SVG document being written.
pub(crate) struct Svg {
    out: String,
}

impl Svg {
    pub(crate) fn new(width: f64, height: f64) -> Self {
        let mut out = String::new();
        let (w, h) = (num(width), num(height));
        let _ = writeln!(
            out,
            "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n\
             <svg xmlns=\"http://www.w3.org/2000/svg\" version=\"1.1\" width=\"{w}\" height=\"{h}\" \
             viewBox=\"0 0 {w} {h}\" font-family=\"{FONT_FAMILY}\">\n\
             <rect x=\"0\" y=\"0\" width=\"{w}\" height=\"{h}\" fill=\"#ffffff\"/>"
        );
        Svg { out }
    }

    /// Appends raw, already escaped markup.
    pub(crate) fn raw(&mut self, markup: &str) {
        self.out.push_str(markup);
        self.out.push('\n');
    }

    pub(crate) fn open_group(&mut self, attributes: &str) {
        self.raw(&format!("<g {attributes}>"));
    }

    pub(crate) fn close_group(&mut self) {
        self.raw("</g>");
    }

    /// A line segment; `extra` is further attributes (already escaped).
    pub(crate) fn line(&mut self, (x1, y1): (f64, f64), (x2, y2): (f64, f64), extra: &str) {
        self.raw(&format!(
            "<line x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" {extra}/>",
            num(x1),
            num(y1),
            num(x2),
            num(y2)
        ));
    }

    pub(crate) fn rect(&mut self, x: f64, y: f64, w: f64, h: f64, extra: &str) {
        self.raw(&format!(
            "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" {extra}/>",
            num(x),
            num(y),
            num(w),
            num(h)
        ));
    }

    /// A text at (x, y) (baseline), optionally rotated about that point by `rotate` degrees.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn text(
        &mut self,
        (x, y): (f64, f64),
        s: &str,
        size: f64,
        anchor: Anchor,
        rotate: Option<f64>,
        extra: &str,
    ) {
        let anchor = match anchor {
            Anchor::Start => "start",
            Anchor::Middle => "middle",
            Anchor::End => "end",
        };
        let transform = rotate.map_or(String::new(), |r| {
            format!(" transform=\"rotate({} {} {})\"", num(r), num(x), num(y))
        });
        self.raw(&format!(
            "<text x=\"{}\" y=\"{}\" font-size=\"{}\" text-anchor=\"{anchor}\"{transform} {extra}>{}</text>",
            num(x),
            num(y),
            num(size),
            escape(s)
        ));
    }

    pub(crate) fn finish(mut self) -> String {
        self.out.push_str("</svg>\n");
        self.out
    }
}
