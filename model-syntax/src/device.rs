//! Device expressions on their own, such as `--device '(spring(k) | inerter(b)) + damper(c)'`
//! on a command line: exactly the network grammar a spec writes after `network A to B:`,
//!
//! ```text
//! parallel := series ('|' series)*
//! series   := item ('+' item)*
//! item     := spring(e) | damper(e) | inerter(e) | node(name) | '(' parallel ')'
//! ```
//!
//! (`|` binds looser than `+`; each `e` is a spec expression), read by the parser `model!`
//! uses ([`crate::ast`]) into model-spec's [`Device`]. A mistake is a
//! [`Diagnostic::Device`]: `device expression, column C: message`, the column counted in
//! characters from 1.

use std::str::FromStr;

use model_spec::network::Device;
use model_spec::spec::{Origin, SpecExpr};
use proc_macro2::TokenStream;

use crate::diagnostic::{Cause, Diagnostic, Location};

/// A parsed device expression.
#[derive(Clone, Debug, PartialEq)]
pub struct ParsedDevice {
    /// The expression as given.
    pub text: String,
    /// The device tree.
    pub device: Device,
    /// The names its element expressions use (its parameters), in order of first appearance.
    pub params: Vec<String>,
    /// `locations[origin.0]` is where the item with that origin was written.
    locations: Vec<Location>,
    /// Where each spring, damper and inerter was written, in the order written (depth
    /// first, as `model_spec::network::expand` expands them).
    elements: Vec<Location>,
}

impl ParsedDevice {
    /// Where the item with this origin (a name or a `node(..)` marker of the device) was
    /// written, if the parser numbered it.
    pub fn location(&self, origin: Origin) -> Option<Location> {
        self.locations.get(origin.0 as usize).copied()
    }

    /// Where the `k`-th spring, damper or inerter (from 0, in the order written) was written.
    pub fn element_location(&self, k: usize) -> Option<Location> {
        self.elements.get(k).copied()
    }
}

/// Parses a device expression such as `spring(k) | damper(c) | inerter(b)`.
pub fn parse_device(text: &str) -> Result<ParsedDevice, Diagnostic> {
    let fail = |location: Location, message: String| Diagnostic::Device {
        location,
        cause: Cause::Syntax(message),
    };
    // Unbalanced brackets first: the tokeniser would only say that it cannot split the text.
    check_brackets(text).map_err(|(location, message)| fail(location, message))?;
    let tokens = TokenStream::from_str(text).map_err(|e| {
        fail(
            Location::of(e.span()),
            format!("cannot split the text into tokens: {e}"),
        )
    })?;
    if tokens.is_empty() {
        return Err(fail(
            Location { line: 1, column: 1 },
            "empty device expression; expected `spring(..)`, `damper(..)`, `inerter(..)` or `(`"
                .to_string(),
        ));
    }
    if let Some(open) = crate::text::too_deep(&tokens) {
        return Err(fail(
            Location::of(open),
            format!(
                "brackets nest deeper than {} levels",
                crate::text::MAX_NESTING
            ),
        ));
    }
    let (device, spans, elements) = crate::ast::parse_device_tokens(tokens).map_err(|e| {
        let mut location = Location::of(e.span());
        if location.line == 0 || e.span().byte_range().is_empty() {
            // The end of the input: point just past the last character.
            location = end_of(text);
        }
        fail(location, e.to_string())
    })?;
    let mut params = Vec::new();
    collect_params(&device, &mut params);
    Ok(ParsedDevice {
        text: text.to_string(),
        device,
        params,
        locations: spans.into_iter().map(Location::of).collect(),
        elements: elements.into_iter().map(Location::of).collect(),
    })
}

/// The location just past the last character of `text`.
fn end_of(text: &str) -> Location {
    let line = text.lines().count().max(1);
    let last = text.rsplit('\n').next().unwrap_or("");
    Location {
        line,
        column: last.chars().count() + 1,
    }
}

/// The first unmatched or mismatched bracket, located.
fn check_brackets(text: &str) -> Result<(), (Location, String)> {
    let mut open: Vec<(char, Location)> = Vec::new();
    let (mut line, mut column) = (1, 0);
    for ch in text.chars() {
        if ch == '\n' {
            line += 1;
            column = 0;
            continue;
        }
        column += 1;
        let here = Location { line, column };
        match ch {
            '(' | '[' | '{' => open.push((ch, here)),
            ')' | ']' | '}' => {
                let want = match ch {
                    ')' => '(',
                    ']' => '[',
                    _ => '{',
                };
                match open.pop() {
                    Some((o, _)) if o == want => {}
                    Some((o, at)) => {
                        return Err((at, format!("`{o}` is closed by `{ch}`")));
                    }
                    None => return Err((here, format!("`{ch}` has no matching `{want}`"))),
                }
            }
            _ => {}
        }
    }
    match open.pop() {
        Some((o, at)) => Err((at, format!("`{o}` is not closed"))),
        None => Ok(()),
    }
}

/// The names of the element expressions of `d`, depth first (the order of the text).
fn collect_params(d: &Device, out: &mut Vec<String>) {
    match d {
        Device::Spring(e) | Device::Damper(e) | Device::Inerter(e) => names_of(e, out),
        Device::Series(v) | Device::Parallel(v) => v.iter().for_each(|x| collect_params(x, out)),
        Device::Node(..) => {}
    }
}

fn names_of(e: &SpecExpr, out: &mut Vec<String>) {
    e.names(&mut |n, _| {
        if !out.iter().any(|m| m == n) {
            out.push(n.to_string());
        }
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    fn column(text: &str) -> (usize, String) {
        let e = parse_device(text).unwrap_err();
        (e.location().unwrap().column, e.to_string())
    }

    #[test]
    fn precedence_and_params_in_order_of_appearance() {
        let d = parse_device("(spring(k) | inerter(b)) + damper(c)").unwrap();
        assert_eq!(d.params, ["k", "b", "c"]);
        assert!(matches!(d.device, Device::Series(ref v) if v.len() == 2));
        let d = parse_device("spring(k) + damper(c) | inerter(2 * b)").unwrap();
        assert!(matches!(d.device, Device::Parallel(ref v) if v.len() == 2));
        assert_eq!(d.params, ["k", "c", "b"]);
        let d = parse_device("spring(k2 * k1 + k2)").unwrap();
        assert_eq!(d.params, ["k2", "k1"]);
    }

    #[test]
    fn the_same_tree_as_a_network_in_a_spec() {
        // The device of a spec's `network` line and the same text on its own are one tree.
        let spec = crate::parse_spec(
            "struct M; params { k = 1.0, c = 2.0 } coordinates { q } mass 1.0 on q;
             network q to ground: spring(k) + (damper(c) | spring(2 * k));",
        )
        .unwrap()
        .spec;
        let model_spec::spec::ElementKind::Network(net) = &spec.elements[1].kind else {
            panic!("the second element is the network");
        };
        let alone = parse_device("spring(k) + (damper(c) | spring(2 * k))").unwrap();
        assert_eq!(strip(&alone.device), strip(&net.device));
    }

    /// The tree with every origin zeroed (origins number items in their own text).
    fn strip(d: &Device) -> String {
        let mut out = String::new();
        for c in format!("{d:?}").chars() {
            if !c.is_ascii_digit() {
                out.push(c);
            } else if !out.ends_with('#') {
                out.push('#');
            }
        }
        out
    }

    #[test]
    fn errors_name_the_column() {
        let (c, m) = column("spring(k) | valve(c)");
        assert_eq!(c, 13, "{m}");
        assert!(m.starts_with("device expression, column 13:"), "{m}");
        assert!(m.contains("valve"), "{m}");
        let (c, m) = column("spring(k");
        assert_eq!(c, 7, "{m}");
        assert!(m.contains("not closed"), "{m}");
        let (c, m) = column("spring(k))");
        assert_eq!(c, 10, "{m}");
        assert!(m.contains("no matching"), "{m}");
        let (c, m) = column("spring(k) |");
        assert_eq!(c, 12, "{m}");
        assert!(m.contains("at the end") || m.contains("column 12"), "{m}");
        let (c, m) = column("spring(k) damper(c)");
        assert_eq!(c, 11, "{m}");
        assert!(m.contains("after the device"), "{m}");
        let (c, m) = column("spring(k +)");
        assert_eq!(c, 11, "{m}");
        assert!(m.contains("expected"), "{m}");
        let (c, m) = column("");
        assert_eq!(c, 1, "{m}");
        assert!(m.contains("empty"), "{m}");
        let (_, m) = column("spring(k) | ∂");
        assert!(m.contains("tokens"), "{m}");
    }

    #[test]
    fn deep_expressions_are_refused_at_their_column_not_a_stack_overflow() {
        // 20 000 unary minus signs overflowed the stack (exit 134) before the depth guard.
        let text = format!("spring({}k)", "-".repeat(20_000));
        let (c, m) = column(&text);
        assert!(m.contains("nested deeper than 200"), "{m}");
        assert_eq!(c, 8 + model_spec::spec_expr::MAX_EXPR_DEPTH, "{m}");
        // A long chain of binary operators builds a tree as deep.
        let text = format!("damper(c{})", " + c".repeat(20_000));
        let (_, m) = column(&text);
        assert!(m.contains("nested deeper than 200"), "{m}");
    }

    #[test]
    fn literals_that_are_not_finite_decimals_are_refused_at_their_column() {
        for (text, col, what) in [
            ("spring(-1e400)", 9, "not a finite number"),
            ("spring(0x10)", 8, "not a plain decimal"),
            ("damper(7400u8)", 8, "not a plain decimal"),
            ("spring(k) | damper(2.0f64 * c)", 20, "not a plain decimal"),
            // `k ^ 2000000000` looped on simplification (a hang) before the bound.
            (
                "spring(k ^ 2000000000)",
                12,
                "exponent 2000000000 beyond ±64",
            ),
        ] {
            let (c, m) = column(text);
            assert_eq!(c, col, "{text}: {m}");
            assert!(m.contains(what), "{text}: {m}");
        }
    }

    #[test]
    fn element_locations_follow_the_text() {
        let d = parse_device("(spring(k) | inerter(b)) + damper(c)").unwrap();
        let cols: Vec<usize> = (0..3)
            .map(|k| d.element_location(k).unwrap().column)
            .collect();
        assert_eq!(cols, [2, 14, 28]);
        assert_eq!(d.element_location(3), None);
    }

    #[test]
    fn deep_nesting_is_refused_not_a_stack_overflow() {
        let text = format!("{}spring(k){}", "(".repeat(5000), ")".repeat(5000));
        let (c, m) = column(&text);
        assert!(m.contains("nest deeper"), "{m}");
        assert_eq!(c, crate::text::MAX_NESTING + 1);
    }
}
