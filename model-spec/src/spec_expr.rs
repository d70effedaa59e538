//! Expressions as written in a spec (names unresolved), and their text parser.
//!
//! Grammar of the text form: `sum := product (('+'|'-') product)*`,
//! `product := unary (('*'|'/') unary)*`, `unary := '-' unary | power`,
//! `power := atom ('^' ['-'] int)?`,
//! `atom := number | name | f '(' sum (',' sum)* ')' | '(' sum ')'`
//! with `f` one of `dot ddot` or a [`Func`] (`sin cos sqrt tan atan tanh exp ln abs sign`
//! of one argument, `min max deadzone` of two).
//!
//! The nonsmooth functions and their derivatives (the convention at a kink: the mean of the
//! two one-sided derivatives, which is what `sign(0) = 0` gives):
//!
//! | function | value | derivative |
//! |---|---|---|
//! | `abs(x)` | \|x\| | sign(x) ẋ (0 at x = 0) |
//! | `sign(x)` | −1, 0, 1 for x < 0, = 0, > 0 | 0 (everywhere, the jump at 0 is not a derivative) |
//! | `min(a, b)` | the smaller | (ȧ + ḃ)/2 − sign(a − b)(ȧ − ḃ)/2 |
//! | `max(a, b)` | the larger | (ȧ + ḃ)/2 + sign(a − b)(ȧ − ḃ)/2 |
//! | `deadzone(x, d)`, d ≥ 0 | 0 for \|x\| ≤ d, x − d above, x + d below (freeplay) | (1 + sign(\|x\| − d))/2 · (ẋ − sign(x) ḋ) |
//!
//! `deadzone` with a negative width is NaN when evaluated (a literal negative width is a
//! parse error); `ln` of a non-positive value is NaN or −∞, as in IEEE arithmetic.

use crate::error::SpecError;
use crate::origin::Origin;

/// The deepest expression tree a spec may hold (counting every operator and call on the way
/// from the root to a leaf). Real specs stay below 20; the bound keeps every recursive walk
/// of an expression (resolution, simplification, code generation, drop) far from stack
/// overflow on hostile input. The parsers refuse deeper text as they read it, and
/// [`crate::derive`] refuses deeper trees built by a program.
pub const MAX_EXPR_DEPTH: usize = 200;

/// The largest integer exponent |n| of `x ^ n`: real specs square or cube; a huge exponent
/// would make simplification loop n times.
pub const MAX_EXPONENT: i32 = 64;

/// A function allowed in expressions.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Func {
    /// `sin`.
    Sin,
    /// `cos`.
    Cos,
    /// `sqrt`.
    Sqrt,
    /// `tan`.
    Tan,
    /// `atan` (the one-argument arctangent, in (−π/2, π/2)).
    Atan,
    /// `tanh`.
    Tanh,
    /// `exp`.
    Exp,
    /// `ln`, the natural logarithm.
    Ln,
    /// `abs`.
    Abs,
    /// `sign`: −1, 0 or 1 (0 at 0, unlike `f64::signum`).
    Sign,
    /// `min(a, b)`.
    Min,
    /// `max(a, b)`.
    Max,
    /// `deadzone(x, d)`: freeplay of half-width d ≥ 0 (0 inside ±d, x − d above, x + d below).
    Deadzone,
}

impl Func {
    /// Every function, in declaration order.
    pub const ALL: [Func; 13] = [
        Func::Sin,
        Func::Cos,
        Func::Sqrt,
        Func::Tan,
        Func::Atan,
        Func::Tanh,
        Func::Exp,
        Func::Ln,
        Func::Abs,
        Func::Sign,
        Func::Min,
        Func::Max,
        Func::Deadzone,
    ];

    /// Its name in the spec language.
    pub fn name(self) -> &'static str {
        match self {
            Func::Sin => "sin",
            Func::Cos => "cos",
            Func::Sqrt => "sqrt",
            Func::Tan => "tan",
            Func::Atan => "atan",
            Func::Tanh => "tanh",
            Func::Exp => "exp",
            Func::Ln => "ln",
            Func::Abs => "abs",
            Func::Sign => "sign",
            Func::Min => "min",
            Func::Max => "max",
            Func::Deadzone => "deadzone",
        }
    }

    /// The function of this name, if there is one.
    pub fn from_name(name: &str) -> Option<Func> {
        Func::ALL.into_iter().find(|f| f.name() == name)
    }

    /// How many arguments it takes (1 or 2).
    pub fn arity(self) -> usize {
        match self {
            Func::Min | Func::Max | Func::Deadzone => 2,
            _ => 1,
        }
    }

    /// Whether Rust's `f64` has a method of this name with this meaning (`x.tan()`); the
    /// others are functions of [`crate::runtime`].
    pub fn has_method(self) -> bool {
        !matches!(self, Func::Sign | Func::Min | Func::Max | Func::Deadzone)
    }

    /// How it is called, for messages: `tan(x)`, `min(a, b)`, `deadzone(x, d)`.
    pub fn usage(self) -> String {
        match self {
            Func::Deadzone => "deadzone(x, d)".to_string(),
            f if f.arity() == 2 => format!("{}(a, b)", f.name()),
            f => format!("{}(x)", f.name()),
        }
    }

    /// Its value at `x` (and `y`, the second argument of a two-argument function; ignored
    /// otherwise). The one numeric definition, used by every evaluator and by generated code
    /// (through [`crate::runtime`]).
    pub fn apply(self, x: f64, y: f64) -> f64 {
        use crate::runtime as rt;
        match self {
            Func::Sin => x.sin(),
            Func::Cos => x.cos(),
            Func::Sqrt => x.sqrt(),
            Func::Tan => x.tan(),
            Func::Atan => x.atan(),
            Func::Tanh => x.tanh(),
            Func::Exp => x.exp(),
            Func::Ln => x.ln(),
            Func::Abs => x.abs(),
            Func::Sign => rt::sign(x),
            Func::Min => rt::min(x, y),
            Func::Max => rt::max(x, y),
            Func::Deadzone => rt::deadzone(x, y),
        }
    }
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
    /// `f(x)`, a one-argument function.
    Call(Func, Box<SpecExpr>),
    /// `f(a, b)`, a two-argument function (`min`, `max`, `deadzone`).
    Call2(Func, Box<SpecExpr>, Box<SpecExpr>),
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
            nesting: 0,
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
            SpecExpr::Bin(_, a, b) | SpecExpr::Call2(_, a, b) => {
                a.names(f);
                b.names(f);
            }
        }
    }

    /// Its value with names looked up by `value`: NaN where a name is unknown or the
    /// expression uses a time derivative (for parameter-only expressions such as a device's
    /// coefficients).
    pub fn eval(&self, value: &dyn Fn(&str) -> Option<f64>) -> f64 {
        match self {
            SpecExpr::Num(x) => *x,
            SpecExpr::Name(n, _) => value(n).unwrap_or(f64::NAN),
            SpecExpr::Deriv(..) => f64::NAN,
            SpecExpr::Neg(a) => -a.eval(value),
            SpecExpr::Bin(op, a, b) => {
                let (a, b) = (a.eval(value), b.eval(value));
                match op {
                    BinOp::Add => a + b,
                    BinOp::Sub => a - b,
                    BinOp::Mul => a * b,
                    BinOp::Div => a / b,
                }
            }
            SpecExpr::Pow(a, n) => a.eval(value).powi(*n),
            SpecExpr::Call(f, a) => f.apply(a.eval(value), f64::NAN),
            SpecExpr::Call2(f, a, b) => f.apply(a.eval(value), b.eval(value)),
        }
    }

    /// The value of a literal number, possibly negated (`-0.1`), if this is one.
    pub fn literal(&self) -> Option<f64> {
        match self {
            SpecExpr::Num(x) => Some(*x),
            SpecExpr::Neg(x) => x.literal().map(|v| -v),
            _ => None,
        }
    }

    /// The depth of the tree: 1 for a number or a name, one more per operator or call above
    /// it. Computed without recursion, so any tree can be measured.
    pub fn depth(&self) -> usize {
        self.measure().0
    }

    /// The largest |n| of the tree's powers `x ^ n` (0 without powers), without recursion.
    pub fn max_exponent(&self) -> u32 {
        self.measure().1
    }

    /// (depth, largest |exponent|), by an explicit stack.
    fn measure(&self) -> (usize, u32) {
        let mut deepest = 0;
        let mut exponent = 0;
        let mut stack = vec![(self, 1usize)];
        while let Some((e, d)) = stack.pop() {
            deepest = deepest.max(d);
            if let SpecExpr::Pow(_, n) = e {
                exponent = exponent.max(n.unsigned_abs());
            }
            match e {
                SpecExpr::Num(_) | SpecExpr::Name(..) | SpecExpr::Deriv(..) => {}
                SpecExpr::Neg(x) | SpecExpr::Pow(x, _) | SpecExpr::Call(_, x) => {
                    stack.push((x, d + 1))
                }
                SpecExpr::Bin(_, a, b) | SpecExpr::Call2(_, a, b) => {
                    stack.push((a, d + 1));
                    stack.push((b, d + 1));
                }
            }
        }
        (deepest, exponent)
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
    /// Unary minus signs, brackets and calls open around the current position.
    nesting: usize,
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
    /// `Bin(op, e, r)` after checking that its depth stays within [`MAX_EXPR_DEPTH`]
    /// (`depth` is e's, updated).
    fn join(
        &self,
        e: SpecExpr,
        op: BinOp,
        r: SpecExpr,
        depth: &mut usize,
    ) -> Result<SpecExpr, SpecError> {
        *depth = 1 + (*depth).max(r.depth());
        if *depth > MAX_EXPR_DEPTH {
            return Err(self.err(&format!(
                "expression nested deeper than {MAX_EXPR_DEPTH} levels"
            )));
        }
        Ok(e.bin(op, r))
    }
    /// Enters a unary minus, bracket or call: refused past [`MAX_EXPR_DEPTH`].
    fn enter(&mut self) -> Result<(), SpecError> {
        self.nesting += 1;
        if self.nesting > MAX_EXPR_DEPTH {
            return Err(self.err(&format!(
                "expression nested deeper than {MAX_EXPR_DEPTH} levels"
            )));
        }
        Ok(())
    }
    fn sum(&mut self) -> Result<SpecExpr, SpecError> {
        let mut e = self.product()?;
        let mut depth = e.depth();
        while let Some(c @ (b'+' | b'-')) = self.peek() {
            self.i += 1;
            let r = self.product()?;
            let op = if c == b'+' { BinOp::Add } else { BinOp::Sub };
            e = self.join(e, op, r, &mut depth)?;
        }
        Ok(e)
    }
    fn product(&mut self) -> Result<SpecExpr, SpecError> {
        let mut e = self.unary()?;
        let mut depth = e.depth();
        while let Some(c @ (b'*' | b'/')) = self.peek() {
            self.i += 1;
            let r = self.unary()?;
            let op = if c == b'*' { BinOp::Mul } else { BinOp::Div };
            e = self.join(e, op, r, &mut depth)?;
        }
        Ok(e)
    }
    fn unary(&mut self) -> Result<SpecExpr, SpecError> {
        if self.peek() == Some(b'-') {
            self.i += 1;
            self.enter()?;
            let x = self.unary()?;
            self.nesting -= 1;
            return Ok(SpecExpr::Neg(Box::new(x)));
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
            if n.unsigned_abs() > MAX_EXPONENT as u32 {
                return Err(self.err(&format!("exponent beyond ±{MAX_EXPONENT}")));
            }
            return Ok(SpecExpr::Pow(Box::new(base), n));
        }
        Ok(base)
    }
    fn atom(&mut self) -> Result<SpecExpr, SpecError> {
        match self.peek() {
            Some(b'(') => {
                self.i += 1;
                self.enter()?;
                let e = self.sum()?;
                self.nesting -= 1;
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
                if !v.is_finite() {
                    return Err(self.err("number is not a finite f64"));
                }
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
                    self.enter()?;
                    let mut args = vec![self.sum()?];
                    while self.peek() == Some(b',') {
                        self.i += 1;
                        args.push(self.sum()?);
                    }
                    self.nesting -= 1;
                    if self.peek() != Some(b')') {
                        return Err(self.err("expected `,` or `)`"));
                    }
                    self.i += 1;
                    if name == "dot" || name == "ddot" {
                        let order = if name == "dot" { 1 } else { 2 };
                        return match (args.pop(), args.is_empty()) {
                            (Some(SpecExpr::Name(n, o)), true) => Ok(SpecExpr::Deriv(n, order, o)),
                            _ => Err(self.err("dot/ddot take a coordinate name")),
                        };
                    }
                    let Some(f) = Func::from_name(name) else {
                        return Err(self.err(&format!("unknown function `{name}`")));
                    };
                    return call(f, args).map_err(|m| self.err(&m));
                }
                Ok(SpecExpr::Name(name.to_string(), self.origin))
            }
            _ => Err(self.err("expected a number, a name or `(`")),
        }
    }
}

/// The call `f(args)`, or why it is wrong: the wrong number of arguments, or a literal
/// negative `deadzone` width. Both parsers (this one and model-syntax's) build calls here.
pub fn call(f: Func, mut args: Vec<SpecExpr>) -> Result<SpecExpr, String> {
    if args.len() != f.arity() {
        return Err(wrong_arity(f, args.len()));
    }
    if f == Func::Deadzone
        && let Some(w) = args[1].literal()
        && w < 0.0
    {
        return Err(negative_width(w));
    }
    Ok(if f.arity() == 1 {
        SpecExpr::Call(f, Box::new(args.pop().expect("one argument")))
    } else {
        let b = args.pop().expect("two arguments");
        let a = args.pop().expect("two arguments");
        SpecExpr::Call2(f, Box::new(a), Box::new(b))
    })
}

/// The message for a call with `got` arguments.
pub fn wrong_arity(f: Func, got: usize) -> String {
    let n = f.arity();
    format!(
        "`{}` takes {n} argument{} (`{}`), got {got}",
        f.name(),
        if n == 1 { "" } else { "s" },
        f.usage()
    )
}

/// The message for a literal negative `deadzone` width.
pub fn negative_width(w: f64) -> String {
    format!("the width of `deadzone(x, d)` must not be negative, got {w}")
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

    #[test]
    fn deep_and_non_finite_text_is_refused_not_a_stack_overflow() {
        // Each of these overflowed the stack or parsed as infinity before the guards.
        for text in [
            format!("{}k", "-".repeat(20_000)),
            format!("{}k{}", "(".repeat(20_000), ")".repeat(20_000)),
            format!("k{}", " + k".repeat(20_000)),
        ] {
            let e = SpecExpr::parse(&text, Origin(0)).unwrap_err().to_string();
            assert!(e.contains("nested deeper than 200"), "{e}");
        }
        let e = SpecExpr::parse("1e400 * k", Origin(0))
            .unwrap_err()
            .to_string();
        assert!(e.contains("not a finite"), "{e}");
        // At the bound itself: accepted, and measured without recursion.
        let ok = format!("{}k", "-".repeat(MAX_EXPR_DEPTH - 1));
        assert_eq!(
            SpecExpr::parse(&ok, Origin(0)).unwrap().depth(),
            MAX_EXPR_DEPTH
        );
    }
}
