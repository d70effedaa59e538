//! The spec's device grammar as text, for devices given at run time (`--device EXPR`):
//!
//! ```text
//! parallel := series ('|' series)*
//! series   := item ('+' item)*
//! item     := spring(e) | damper(e) | inerter(e) | '(' parallel ')'
//! ```
//!
//! (`|` binds looser than `+`, as in `model!`.) Each `e` is a spec expression
//! (`model_spec::spec::SpecExpr::parse`); its names are the device's parameters. `node(..)`
//! is not accepted: the built-in gear names its own node ε.

use model_spec::network::Device;
use model_spec::spec::{Origin, SpecExpr};
use std::collections::BTreeSet;

/// A device expression that does not parse; `column` counts characters from 1.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("device expression, column {column}: {message}")]
pub struct DeviceSyntaxError {
    /// Where (1-based character column of the expression).
    pub column: usize,
    /// What is wrong.
    pub message: String,
}

/// A parsed device and the parameter names it uses, in order of first appearance.
#[derive(Debug, Clone, PartialEq)]
pub struct DeviceExpr {
    /// The expression as given.
    pub text: String,
    /// The device tree.
    pub device: Device,
    /// The names in its element expressions.
    pub params: Vec<String>,
}

/// Parses a device expression such as `spring(k) | damper(c) | inerter(b)`.
pub fn parse(text: &str) -> Result<DeviceExpr, DeviceSyntaxError> {
    let mut p = Parser {
        s: text.as_bytes(),
        i: 0,
        params: Vec::new(),
    };
    let device = p.parallel()?;
    p.ws();
    if p.i < p.s.len() {
        return Err(p.err("unexpected character after the device"));
    }
    Ok(DeviceExpr {
        text: text.to_string(),
        device,
        params: p.params,
    })
}

struct Parser<'a> {
    s: &'a [u8],
    i: usize,
    params: Vec<String>,
}

impl Parser<'_> {
    fn err(&self, message: &str) -> DeviceSyntaxError {
        DeviceSyntaxError {
            column: self.i + 1,
            message: message.to_string(),
        }
    }

    fn ws(&mut self) {
        while self.i < self.s.len() && self.s[self.i].is_ascii_whitespace() {
            self.i += 1;
        }
    }

    fn eat(&mut self, c: u8) -> bool {
        self.ws();
        if self.s.get(self.i) == Some(&c) {
            self.i += 1;
            true
        } else {
            false
        }
    }

    fn parallel(&mut self) -> Result<Device, DeviceSyntaxError> {
        let mut items = vec![self.series()?];
        while self.eat(b'|') {
            items.push(self.series()?);
        }
        Ok(if items.len() == 1 {
            items.remove(0)
        } else {
            Device::Parallel(items)
        })
    }

    fn series(&mut self) -> Result<Device, DeviceSyntaxError> {
        let mut items = vec![self.item()?];
        while self.eat(b'+') {
            items.push(self.item()?);
        }
        Ok(if items.len() == 1 {
            items.remove(0)
        } else {
            Device::Series(items)
        })
    }

    fn item(&mut self) -> Result<Device, DeviceSyntaxError> {
        if self.eat(b'(') {
            let d = self.parallel()?;
            if !self.eat(b')') {
                return Err(self.err("expected `)`"));
            }
            return Ok(d);
        }
        self.ws();
        let start = self.i;
        while self.i < self.s.len()
            && (self.s[self.i].is_ascii_alphanumeric() || self.s[self.i] == b'_')
        {
            self.i += 1;
        }
        let key = std::str::from_utf8(&self.s[start..self.i]).unwrap_or_default();
        let make: fn(SpecExpr) -> Device = match key {
            "spring" => Device::Spring,
            "damper" => Device::Damper,
            "inerter" => Device::Inerter,
            "" => {
                return Err(self.err("expected `spring(..)`, `damper(..)`, `inerter(..)` or `(`"));
            }
            other => {
                self.i = start;
                return Err(self.err(&format!(
                    "unknown element `{other}`; expected `spring`, `damper` or `inerter`"
                )));
            }
        };
        if !self.eat(b'(') {
            return Err(self.err(&format!("expected `(` after `{key}`")));
        }
        // The argument runs to the matching parenthesis.
        let arg_start = self.i;
        let mut depth = 1usize;
        while self.i < self.s.len() {
            match self.s[self.i] {
                b'(' => depth += 1,
                b')' => {
                    depth -= 1;
                    if depth == 0 {
                        break;
                    }
                }
                _ => {}
            }
            self.i += 1;
        }
        if depth != 0 {
            return Err(self.err(&format!("`{key}(` is not closed")));
        }
        let arg = std::str::from_utf8(&self.s[arg_start..self.i]).unwrap_or_default();
        let expr = SpecExpr::parse(arg, Origin::default()).map_err(|e| DeviceSyntaxError {
            column: arg_start + 1,
            message: format!("in `{key}({arg})`: {e}"),
        })?;
        self.i += 1;
        let mut names = BTreeSet::new();
        collect_names(&expr, &mut names);
        // Keep the order of appearance in the text, not alphabetical.
        let mut found: Vec<(usize, String)> = names
            .into_iter()
            .map(|n| (arg.find(n.as_str()).unwrap_or(0), n))
            .collect();
        found.sort();
        for (_, n) in found {
            if !self.params.contains(&n) {
                self.params.push(n);
            }
        }
        Ok(make(expr))
    }
}

fn collect_names(e: &SpecExpr, out: &mut BTreeSet<String>) {
    match e {
        SpecExpr::Num(_) => {}
        SpecExpr::Name(n, _) | SpecExpr::Deriv(n, _, _) => {
            out.insert(n.clone());
        }
        SpecExpr::Neg(a) | SpecExpr::Pow(a, _) | SpecExpr::Call(_, a) => collect_names(a, out),
        SpecExpr::Bin(_, a, b) => {
            collect_names(a, out);
            collect_names(b, out);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn precedence_and_params() {
        let d = parse("(spring(k) | inerter(b)) + damper(c)").unwrap();
        assert_eq!(d.params, ["k", "b", "c"]);
        assert!(matches!(d.device, Device::Series(ref v) if v.len() == 2));
        let d = parse("spring(k) + damper(c) | inerter(2 * b)").unwrap();
        assert!(matches!(d.device, Device::Parallel(ref v) if v.len() == 2));
        assert_eq!(d.params, ["k", "c", "b"]);
    }

    #[test]
    fn errors_name_the_column() {
        let e = parse("spring(k) | valve(c)").unwrap_err();
        assert_eq!(e.column, 13, "{e}");
        assert!(e.message.contains("valve"), "{e}");
        assert!(
            parse("spring(k")
                .unwrap_err()
                .message
                .contains("not closed")
        );
        assert!(parse("spring(k) |").is_err());
        assert!(parse("spring(k) damper(c)").is_err());
        assert!(parse("").is_err());
        assert!(parse("spring(k +)").unwrap_err().message.contains("spring"));
    }
}
