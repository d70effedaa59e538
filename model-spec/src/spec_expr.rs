//! Expressions as written in a spec (names unresolved), and their text parser.
//!
//! Grammar of the text form: `sum := product (('+'|'-') product)*`,
//! `product := unary (('*'|'/') unary)*`, `unary := '-' unary | power`,
//! `power := atom ('^' ['-'] int)?`, `atom := number | name | f '(' sum ')' | '(' sum ')'`
//! with `f` one of `sin cos sqrt dot ddot`.

use crate::error::SpecError;
use crate::origin::Origin;

/// A function allowed in expressions.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Func {
    /// `sin`.
    Sin,
    /// `cos`.
    Cos,
    /// `sqrt`.
    Sqrt,
}

/// A binary operator.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BinOp {
    /// `+`.
    Add,
    /// `-`.
    Sub,
    /// `*`.
    Mul,
    /// `/`.
    Div,
}

/// An unresolved expression as written in a spec.
#[derive(Clone, Debug, PartialEq)]
pub enum SpecExpr {
    /// A number.
    Num(f64),
    /// A name: a parameter, derived parameter, coordinate, or `t`.
    Name(String, Origin),
    /// `dot(q)` (order 1) or `ddot(q)` (order 2): a time derivative of a coordinate.
    Deriv(String, u8, Origin),
    /// `-x`.
    Neg(Box<SpecExpr>),
    /// `x op y`.
    Bin(BinOp, Box<SpecExpr>, Box<SpecExpr>),
    /// `x ^ n`, integer `n`.
    Pow(Box<SpecExpr>, i32),
    /// `f(x)`.
    Call(Func, Box<SpecExpr>),
}

impl SpecExpr {
    /// A name with a default origin.
    pub fn name(n: &str) -> SpecExpr {
        SpecExpr::Name(n.to_string(), Origin::default())
    }

    /// `self op o`.
    pub fn bin(self, op: BinOp, o: SpecExpr) -> SpecExpr {
        SpecExpr::Bin(op, Box::new(self), Box::new(o))
    }

    /// Parses the text form: numbers, names, `+ - * / ^` (integer exponents), parentheses,
    /// `sin cos sqrt dot ddot` calls. Every name gets `origin`.
    pub fn parse(text: &str, origin: Origin) -> Result<SpecExpr, SpecError> {
        let mut p = TextParser {
            s: text.as_bytes(),
            i: 0,
            origin,
            text,
        };
        let e = p.sum()?;
        p.ws();
        if p.i != p.s.len() {
            return Err(p.err("unexpected character"));
        }
        Ok(e)
    }

    /// Visits every name (with its origin) in the expression.
    pub fn names(&self, f: &mut impl FnMut(&str, Origin)) {
        match self {
            SpecExpr::Num(_) => {}
            SpecExpr::Name(n, o) | SpecExpr::Deriv(n, _, o) => f(n, *o),
            SpecExpr::Neg(x) | SpecExpr::Pow(x, _) | SpecExpr::Call(_, x) => x.names(f),
            SpecExpr::Bin(_, a, b) => {
                a.names(f);
                b.names(f);
            }
        }
    }

    /// The origin of the first name in the expression, if any.
    pub fn first_origin(&self) -> Option<Origin> {
        let mut o = None;
        self.names(&mut |_, x| {
            o.get_or_insert(x);
        });
        o
    }
}

struct TextParser<'a> {
    s: &'a [u8],
    i: usize,
    origin: Origin,
    text: &'a str,
}

impl TextParser<'_> {
    fn err(&self, reason: &str) -> SpecError {
        SpecError::Parse {
            text: self.text.to_string(),
            reason: format!("{reason} at byte {}", self.i),
            origin: self.origin,
        }
    }
    fn ws(&mut self) {
        while self.i < self.s.len() && self.s[self.i].is_ascii_whitespace() {
            self.i += 1;
        }
    }
    fn peek(&mut self) -> Option<u8> {
        self.ws();
        self.s.get(self.i).copied()
    }
    fn sum(&mut self) -> Result<SpecExpr, SpecError> {
        let mut e = self.product()?;
        while let Some(c @ (b'+' | b'-')) = self.peek() {
            self.i += 1;
            let r = self.product()?;
            e = e.bin(if c == b'+' { BinOp::Add } else { BinOp::Sub }, r);
        }
        Ok(e)
    }
    fn product(&mut self) -> Result<SpecExpr, SpecError> {
        let mut e = self.unary()?;
        while let Some(c @ (b'*' | b'/')) = self.peek() {
            self.i += 1;
            let r = self.unary()?;
            e = e.bin(if c == b'*' { BinOp::Mul } else { BinOp::Div }, r);
        }
        Ok(e)
    }
    fn unary(&mut self) -> Result<SpecExpr, SpecError> {
        if self.peek() == Some(b'-') {
            self.i += 1;
            return Ok(SpecExpr::Neg(Box::new(self.unary()?)));
        }
        self.power()
    }
    fn power(&mut self) -> Result<SpecExpr, SpecError> {
        let base = self.atom()?;
        if self.peek() == Some(b'^') {
            self.i += 1;
            self.ws();
            let start = self.i;
            if self.s.get(self.i) == Some(&b'-') {
                self.i += 1;
            }
            while self.i < self.s.len() && self.s[self.i].is_ascii_digit() {
                self.i += 1;
            }
            let n: i32 = self.text[start..self.i]
                .parse()
                .map_err(|_| self.err("expected an integer exponent"))?;
            return Ok(SpecExpr::Pow(Box::new(base), n));
        }
        Ok(base)
    }
    fn atom(&mut self) -> Result<SpecExpr, SpecError> {
        match self.peek() {
            Some(b'(') => {
                self.i += 1;
                let e = self.sum()?;
                if self.peek() != Some(b')') {
                    return Err(self.err("expected `)`"));
                }
                self.i += 1;
                Ok(e)
            }
            Some(c) if c.is_ascii_digit() || c == b'.' => {
                let start = self.i;
                while self.i < self.s.len()
                    && (self.s[self.i].is_ascii_digit()
                        || matches!(self.s[self.i], b'.' | b'e' | b'E')
                        || (matches!(self.s[self.i], b'+' | b'-')
                            && matches!(self.s[self.i - 1], b'e' | b'E')))
                {
                    self.i += 1;
                }
                let v: f64 = self.text[start..self.i]
                    .parse()
                    .map_err(|_| self.err("bad number"))?;
                Ok(SpecExpr::Num(v))
            }
            Some(c) if c.is_ascii_alphabetic() || c == b'_' => {
                let start = self.i;
                while self.i < self.s.len()
                    && (self.s[self.i].is_ascii_alphanumeric() || self.s[self.i] == b'_')
                {
                    self.i += 1;
                }
                let name = &self.text[start..self.i];
                if self.peek() == Some(b'(') {
                    self.i += 1;
                    let arg = self.sum()?;
                    if self.peek() != Some(b')') {
                        return Err(self.err("expected `)`"));
                    }
                    self.i += 1;
                    let f = match name {
                        "sin" => Func::Sin,
                        "cos" => Func::Cos,
                        "sqrt" => Func::Sqrt,
                        "dot" | "ddot" => {
                            let order = if name == "dot" { 1 } else { 2 };
                            return match arg {
                                SpecExpr::Name(n, o) => Ok(SpecExpr::Deriv(n, order, o)),
                                _ => Err(self.err("dot/ddot take a coordinate name")),
                            };
                        }
                        _ => return Err(self.err("unknown function")),
                    };
                    return Ok(SpecExpr::Call(f, Box::new(arg)));
                }
                Ok(SpecExpr::Name(name.to_string(), self.origin))
            }
            _ => Err(self.err("expected a number, a name or `(`")),
        }
    }
}

/// Shorthand for run-time builders: parses `text` (panics on a syntax error, so use it only
/// with literal text in tests and examples; use [`SpecExpr::parse`] otherwise).
pub fn ex(text: &str) -> SpecExpr {
    match SpecExpr::parse(text, Origin::default()) {
        Ok(e) => e,
        Err(e) => panic!("{e}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_parser_precedence() {
        let e = SpecExpr::parse("a + b * c^2 - -d / 2", Origin(0)).unwrap();
        let want = ex("a")
            .bin(
                BinOp::Add,
                ex("b").bin(BinOp::Mul, SpecExpr::Pow(Box::new(ex("c")), 2)),
            )
            .bin(
                BinOp::Sub,
                SpecExpr::Neg(Box::new(ex("d"))).bin(BinOp::Div, SpecExpr::Num(2.0)),
            );
        assert_eq!(e, want);
        assert_eq!(ex("dot(q)"), SpecExpr::Deriv("q".into(), 1, Origin(0)));
        assert_eq!(ex("1.5e-3"), SpecExpr::Num(1.5e-3));
        assert!(SpecExpr::parse("a +", Origin(0)).is_err());
        assert!(SpecExpr::parse("a ^ b", Origin(0)).is_err());
        assert!(SpecExpr::parse("foo(a)", Origin(0)).is_err());
    }
}
