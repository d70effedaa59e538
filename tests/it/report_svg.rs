//! SVG figures: well-formed XML, the data where it belongs, and typed errors for bad data.
//!
//! A small XML checker below parses every document (tags nest, attributes are quoted and
//! unique, text and attribute values escape `<` and `&`), and returns the elements so the tests
//! can find the series, the band lines and the plot area and check pixel positions against the
//! linear map from the axis range to the plot area, computed here independently.

use std::collections::HashMap;

use shimmy::report::TimeHistory;
use shimmy::report::svg::{
    Colour, ColourMap, Dash, FigureError, HeatMap, LegendPosition, Marker, Plot, Scale, Series,
};

/// One element: its name, attributes and direct text.
#[derive(Debug)]
struct Element {
    name: String,
    attrs: HashMap<String, String>,
    text: String,
}

impl Element {
    fn attr(&self, name: &str) -> &str {
        self.attrs
            .get(name)
            .unwrap_or_else(|| panic!("<{}> has no attribute {name}", self.name))
    }

    fn num(&self, name: &str) -> f64 {
        self.attr(name).parse().expect("numeric attribute")
    }
}

fn check_entities(s: &str) -> Result<String, String> {
    let mut out = String::new();
    let mut rest = s;
    while let Some(i) = rest.find('&') {
        out.push_str(&rest[..i]);
        let end = rest[i..].find(';').ok_or("unterminated entity")? + i;
        out.push_str(match &rest[i + 1..end] {
            "amp" => "&",
            "lt" => "<",
            "gt" => ">",
            "quot" => "\"",
            "apos" => "'",
            e => return Err(format!("unknown entity &{e};")),
        });
        rest = &rest[end + 1..];
    }
    out.push_str(rest);
    if out.contains('<') && s.contains('<') {
        return Err("raw '<' in text".into());
    }
    Ok(out)
}

/// Parses an XML document strictly enough to catch malformed output; returns the elements in
/// document order.
fn parse_xml(doc: &str) -> Result<Vec<Element>, String> {
    let mut rest = doc.trim_start();
    if let Some(r) = rest.strip_prefix("<?xml") {
        rest = &r[r.find("?>").ok_or("unterminated prolog")? + 2..];
    }
    let mut elements: Vec<Element> = Vec::new();
    let mut stack: Vec<(String, usize)> = Vec::new();
    let mut roots = 0;
    loop {
        let lt = match rest.find('<') {
            Some(i) => i,
            None => {
                if !rest.trim().is_empty() {
                    return Err(format!("text after the root: {rest:?}"));
                }
                break;
            }
        };
        let text = check_entities(&rest[..lt])?;
        match stack.last() {
            Some((_, idx)) => elements[*idx].text.push_str(&text),
            None if !text.trim().is_empty() => {
                return Err(format!("text outside the root: {text:?}"));
            }
            None => {}
        }
        rest = &rest[lt + 1..];
        let gt = rest.find('>').ok_or("unterminated tag")?;
        let tag = &rest[..gt];
        rest = &rest[gt + 1..];
        if let Some(name) = tag.strip_prefix('/') {
            let (open, _) = stack
                .pop()
                .ok_or(format!("</{name}> without an open tag"))?;
            if open != name.trim() {
                return Err(format!("</{name}> closes <{open}>"));
            }
            continue;
        }
        let self_closing = tag.ends_with('/');
        let body = tag.trim_end_matches('/');
        let name_end = body.find(char::is_whitespace).unwrap_or(body.len());
        let name = &body[..name_end];
        if name.is_empty()
            || !name
                .chars()
                .all(|c| c.is_alphanumeric() || c == '-' || c == ':')
        {
            return Err(format!("bad element name {name:?}"));
        }
        let mut attrs = HashMap::new();
        let mut a = body[name_end..].trim_start();
        while !a.is_empty() {
            let eq = a
                .find('=')
                .ok_or(format!("attribute without '=' in <{name}>"))?;
            let key = a[..eq].trim();
            if key.is_empty() || key.contains(char::is_whitespace) {
                return Err(format!("bad attribute name {key:?} in <{name}>"));
            }
            let v = a[eq + 1..].trim_start();
            let v = v
                .strip_prefix('"')
                .ok_or(format!("unquoted attribute {key} in <{name}>"))?;
            let close = v.find('"').ok_or("unterminated attribute value")?;
            let value = check_entities(&v[..close])?;
            if v[..close].contains('<') {
                return Err("raw '<' in an attribute".into());
            }
            if attrs.insert(key.to_string(), value).is_some() {
                return Err(format!("duplicate attribute {key} in <{name}>"));
            }
            a = v[close + 1..].trim_start();
        }
        if stack.is_empty() {
            roots += 1;
        }
        elements.push(Element {
            name: name.to_string(),
            attrs,
            text: String::new(),
        });
        if !self_closing {
            stack.push((name.to_string(), elements.len() - 1));
        }
    }
    if let Some((open, _)) = stack.last() {
        return Err(format!("<{open}> is never closed"));
    }
    if roots != 1 || elements.first().map(|e| e.name.as_str()) != Some("svg") {
        return Err("the document must have exactly one <svg> root".into());
    }
    Ok(elements)
}

#[test]
fn the_checker_rejects_malformed_documents() {
    assert!(parse_xml("<svg><g></svg>").is_err());
    assert!(parse_xml("<svg><text>a < b</text></svg>").is_err());
    assert!(parse_xml("<svg a=1/>").is_err());
    assert!(parse_xml("<svg a=\"1\" a=\"2\"/>").is_err());
    assert!(parse_xml("<svg>&nbsp;</svg>").is_err());
    assert!(parse_xml("<svg/><svg/>").is_err());
    assert!(parse_xml("<svg><text>a &lt; b</text></svg>").is_ok());
}

fn by_class<'a>(elements: &'a [Element], name: &str, class: &str) -> Vec<&'a Element> {
    elements
        .iter()
        .filter(|e| e.name == name && e.attrs.get("class").map(String::as_str) == Some(class))
        .collect()
}

/// The plot area rectangle: (left, top, right, bottom) in px.
fn plot_area(elements: &[Element]) -> (f64, f64, f64, f64) {
    let r = by_class(elements, "rect", "plot-area")[0];
    let (x, y) = (r.num("x"), r.num("y"));
    (x, y, x + r.num("width"), y + r.num("height"))
}

/// The points of a path made of `M`/`L` commands.
fn path_points(d: &str) -> Vec<(f64, f64)> {
    d.split(['M', 'L'])
        .filter(|s| !s.is_empty())
        .map(|p| {
            let mut it = p.split_whitespace().map(|v| v.parse::<f64>().unwrap());
            (it.next().unwrap(), it.next().unwrap())
        })
        .collect()
}

fn psi_history() -> TimeHistory {
    // A decaying oscillation sampled every 5 ms over 0.5 s (shape only, not the model).
    let t: Vec<f64> = (0..=100).map(|i| i as f64 * 0.005).collect();
    let psi = |a: f64| -> Vec<f64> {
        t.iter()
            .map(|&t| a * (-15.0 * t).exp() * (60.0 * t).sin())
            .collect()
    };
    TimeHistory::new(t.clone())
        .unwrap()
        .with("default", psi(0.018))
        .unwrap()
        .with("S1", psi(0.015))
        .unwrap()
}

#[test]
fn time_history_with_error_band() {
    let h = psi_history();
    let plot = Plot::from_history(&h, &["default", "S1"])
        .unwrap()
        .title("ψ <default & S1>")
        .y_label("ψ (rad)")
        .x_range(0.0, 0.5)
        .y_range(-0.01, 0.02)
        .band(-0.0015, 0.0015, "±10 % band");
    let svg = plot.to_svg().unwrap();
    let elements = parse_xml(&svg).unwrap_or_else(|e| panic!("malformed SVG: {e}\n{svg}"));
    let (left, top, right, bottom) = plot_area(&elements);
    let px_y = |v: f64| bottom + (v - -0.01) / (0.02 - -0.01) * (top - bottom);
    let px_x = |t: f64| left + t / 0.5 * (right - left);

    // Two band lines, dashed black, across the plot at ±0.0015 rad (coordinates are written
    // to 0.01 px).
    let band = by_class(&elements, "line", "band");
    assert_eq!(band.len(), 2);
    for (line, v) in band.iter().zip([-0.0015, 0.0015]) {
        assert_eq!(line.attr("stroke"), "#000000");
        assert!(line.attrs.contains_key("stroke-dasharray"));
        assert!((line.num("y1") - px_y(v)).abs() <= 0.006, "{line:?}");
        assert_eq!(line.num("y1"), line.num("y2"));
        assert!((line.num("x1") - left).abs() <= 0.006 && (line.num("x2") - right).abs() <= 0.006);
    }

    // Each series is a group named after it whose path passes through its samples.
    let groups = by_class(&elements, "g", "series");
    let names: Vec<&str> = groups.iter().map(|g| g.attr("data-name")).collect();
    assert_eq!(names, ["default", "S1"]);
    let paths: Vec<&Element> = elements
        .iter()
        .filter(|e| e.name == "path" && e.attrs.contains_key("stroke-linejoin"))
        .collect();
    assert_eq!(paths.len(), 2);
    let pts = path_points(paths[1].attr("d"));
    let s1 = h.signal("S1").unwrap();
    assert_eq!(pts.len(), h.len());
    for ((px, py), (t, v)) in pts.iter().zip(h.t().iter().zip(s1)) {
        assert!((px - px_x(*t)).abs() <= 0.006 && (py - px_y(*v)).abs() <= 0.006);
    }
    // The two series differ in colour and dash.
    assert_ne!(paths[0].attr("stroke"), paths[1].attr("stroke"));
    assert!(!paths[0].attrs.contains_key("stroke-dasharray"));
    assert!(paths[1].attrs.contains_key("stroke-dasharray"));

    // Title escaped and recovered; legend lists the series and the band once.
    let texts: Vec<&str> = elements
        .iter()
        .filter(|e| e.name == "text")
        .map(|e| e.text.as_str())
        .collect();
    assert!(texts.contains(&"ψ <default & S1>"));
    for label in ["default", "S1", "±10 % band", "ψ (rad)", "t (s)"] {
        assert_eq!(texts.iter().filter(|t| **t == label).count(), 1, "{label}");
    }
}

#[test]
fn stability_plots() {
    // Largest real part against speed, with the zero line; a root locus with Re λ = 0.
    let v: Vec<f64> = (1..=10).map(|i| i as f64 * 10.0).collect();
    let re: Vec<f64> = v.iter().map(|s| -9.0 + 0.1 * s).collect();
    let plot = Plot::new()
        .x_label("V (m/s)")
        .y_label("max Re λ (1/s)")
        .series(Series::line_markers("default", v.clone(), re.clone()).marker(Marker::Square))
        .hline(0.0, Some("stability boundary"))
        .legend(LegendPosition::Outside);
    let svg = plot.to_svg().unwrap();
    let elements = parse_xml(&svg).unwrap();
    let markers = elements
        .iter()
        .filter(|e| e.name == "rect" && e.attrs.get("fill").is_some_and(|f| f == "#000000"))
        .count();
    // Ten markers on the curve and one in the legend.
    assert_eq!(markers, 11);
    assert_eq!(by_class(&elements, "line", "ref-line").len(), 1);

    let locus = Plot::new()
        .x_label("Re λ (1/s)")
        .y_label("Im λ (rad/s)")
        .series(
            Series::markers(
                "λ",
                vec![-10.0, -10.0, -2.0, -2.0],
                vec![50.0, -50.0, 120.0, -120.0],
            )
            .colour(Colour(0xD5, 0x5E, 0x00)),
        )
        .vline(0.0, None);
    let elements = parse_xml(&locus.to_svg().unwrap()).unwrap();
    let circles = elements.iter().filter(|e| e.name == "circle").count();
    assert_eq!(circles, 5, "four eigenvalues and the legend's marker");
    // Markers only: no polyline for the series.
    assert!(
        !elements
            .iter()
            .any(|e| e.name == "path" && e.attrs.contains_key("stroke-linejoin"))
    );
}

#[test]
fn log_axes_label_decades() {
    let plot = Plot::new().x_scale(Scale::Log10).series(
        Series::line("k sweep", vec![1e4, 1e5, 1e6], vec![1.0, 2.0, 3.0]).dash(Dash::Dotted),
    );
    let elements = parse_xml(&plot.to_svg().unwrap()).unwrap();
    let texts: Vec<&str> = elements
        .iter()
        .filter(|e| e.name == "text")
        .map(|e| e.text.as_str())
        .collect();
    for decade in ["10⁴", "10⁵", "10⁶"] {
        assert!(texts.contains(&decade), "{texts:?}");
    }
}

#[test]
fn heat_map_with_contour_and_points() {
    // v = x − y on a 4 × 3 grid: the zero contour is the diagonal x = y.
    let x = vec![1.0, 2.0, 3.0, 4.0];
    let y = vec![1.0, 2.0, 3.0];
    let values: Vec<f64> = y
        .iter()
        .flat_map(|&b| x.iter().map(move |&a| a - b))
        .collect();
    let map = HeatMap::new(x.clone(), y.clone(), values)
        .title("stability map")
        .x_label("k (N m/rad)")
        .y_label("c (N m s/rad)")
        .value_label("max Re λ (1/s)")
        .colour_map(ColourMap::Diverging { centre: 0.0 })
        .contour(0.0, Some("stability boundary"))
        .point(2.5, 1.5, "paper");
    let svg = map.to_svg().unwrap();
    let elements = parse_xml(&svg).unwrap();
    let cells = elements
        .iter()
        .position(|e| e.name == "g" && e.attrs.get("class").is_some_and(|c| c == "cells"))
        .unwrap();
    let cell_rects = elements[cells + 1..]
        .iter()
        .take_while(|e| e.name == "rect")
        .count();
    assert_eq!(cell_rects, 12);
    // The cell at x = 4, y = 1 (value 3, the maximum) is the dark red end of the diverging map,
    // the one at x = 1, y = 3 (value −2, inside the symmetric range ±3) is blue.
    assert_eq!(elements[cells + 4].attr("fill"), "#67001f");
    let blue = &elements[cells + 9];
    let rgb = u32::from_str_radix(&blue.attr("fill")[1..], 16).unwrap();
    assert!((rgb & 0xff) > (rgb >> 16), "{rgb:06x} is not blue");
    // The contour: every point on the diagonal, in pixels of the cell centres.
    let contour = by_class(&elements, "path", "contour")[0];
    assert_eq!(contour.attr("data-level"), "0");
    let pts = path_points(contour.attr("d"));
    assert!(!pts.is_empty());
    let frame = by_class(&elements, "rect", "frame")[0];
    let (left, top, w, h) = (
        frame.num("x"),
        frame.num("y"),
        frame.num("width"),
        frame.num("height"),
    );
    // Edges half a step outside the outer centres: x ∈ [0.5, 4.5], y ∈ [0.5, 3.5].
    for (px, py) in pts {
        let xv = 0.5 + (px - left) / w * 4.0;
        let yv = 0.5 + (top + h - py) / h * 3.0;
        assert!((xv - yv).abs() < 1e-3, "({xv}, {yv}) is off the diagonal");
    }
    let texts: Vec<&str> = elements
        .iter()
        .filter(|e| e.name == "text")
        .map(|e| e.text.as_str())
        .collect();
    for t in ["stability boundary", "paper", "max Re λ (1/s)"] {
        assert!(texts.contains(&t), "{t}");
    }
}

#[test]
fn bad_figures_are_typed_errors() {
    let err = Plot::new().to_svg().unwrap_err();
    assert!(matches!(err, FigureError::NoData { .. }), "{err:?}");
    let err = Plot::new()
        .series(Series::line("S2", vec![0.0, 1.0], vec![0.0]))
        .to_svg()
        .unwrap_err();
    assert_eq!(err.to_string(), "series 'S2' has 2 x values but 1 y values");
    let err = Plot::new()
        .series(Series::line(
            "S2",
            vec![0.0, 1.0, 2.0],
            vec![0.0, 1.0, f64::NAN],
        ))
        .to_svg()
        .unwrap_err();
    assert_eq!(
        err.to_string(),
        "series 'S2': y value at index 2 is not finite (NaN)"
    );
    let err = Plot::new()
        .y_scale(Scale::Log10)
        .series(Series::line("gain", vec![0.0, 1.0], vec![1.0, 0.0]))
        .to_svg()
        .unwrap_err();
    assert!(
        matches!(
            err,
            FigureError::NotPositive {
                index: 1,
                axis: "y",
                ..
            }
        ),
        "{err:?}"
    );
    let err = Plot::new()
        .series(Series::line("a", vec![0.0, 1.0], vec![0.0, 1.0]))
        .x_range(1.0, 1.0)
        .to_svg()
        .unwrap_err();
    assert!(
        matches!(err, FigureError::BadRange { axis: "x", .. }),
        "{err:?}"
    );
    let err = Plot::new()
        .series(Series::line("a", vec![0.0, 1.0], vec![0.0, 1.0]))
        .size(50.0, 50.0)
        .to_svg()
        .unwrap_err();
    assert!(matches!(err, FigureError::BadSize { .. }), "{err:?}");
    let err = Plot::from_history(&psi_history(), &["S3"]).unwrap_err();
    assert_eq!(
        err.to_string(),
        "unknown signal 'S3' (expected one of: default, S1)"
    );
    let err = HeatMap::new(vec![1.0, 2.0], vec![1.0, 2.0], vec![0.0; 3])
        .to_svg()
        .unwrap_err();
    assert_eq!(
        err.to_string(),
        "heat map grid: 3 values for a 2 × 2 grid (4 expected)"
    );
    let err = HeatMap::new(vec![1.0, 1.0], vec![1.0, 2.0], vec![0.0; 4])
        .to_svg()
        .unwrap_err();
    assert!(matches!(err, FigureError::BadGrid(_)), "{err:?}");
    let err = HeatMap::new(
        vec![1.0, 2.0],
        vec![1.0, 2.0],
        vec![0.0, 1.0, f64::INFINITY, 0.0],
    )
    .to_svg()
    .unwrap_err();
    assert!(
        matches!(err, FigureError::NonFinite { index: 2, .. }),
        "{err:?}"
    );
}

#[test]
fn write_svg_to_a_file() {
    let path = std::env::temp_dir().join(format!("shimmy-figure-{}.svg", std::process::id()));
    let plot = Plot::from_history(&psi_history(), &["default"]).unwrap();
    plot.write_svg(&path).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    std::fs::remove_file(&path).unwrap();
    assert_eq!(text, plot.to_svg().unwrap());
    let err = plot
        .write_svg(
            &std::env::temp_dir()
                .join("shimmy-no-such-dir")
                .join("f.svg"),
        )
        .unwrap_err();
    assert!(matches!(err, FigureError::Io { .. }), "{err:?}");
}

#[test]
fn a_legend_that_leaves_no_room_is_an_error() {
    let long = "a legend label far too long to leave any room for the data in a small figure";
    let err = Plot::new()
        .series(Series::line(long, vec![0.0, 1.0], vec![0.0, 1.0]))
        .legend(LegendPosition::Outside)
        .size(400.0, 300.0)
        .to_svg()
        .unwrap_err();
    assert!(matches!(err, FigureError::BadSize { .. }), "{err:?}");
}
