//! The data model of a spec: parameters, derived parameters, coordinates, elements.
//!
//! A [`Spec`] is what the `model!` macro parses its input into, and what a program can build
//! at run time (with [`SpecExpr::parse`] for the expressions). Names are resolved later, by
//! [`crate::lagrange`]; each item carries an [`Origin`] so errors can point back at it.
//!
//! The energies each element contributes (ė = d/dt e, the total time derivative):
//!
//! | element | contribution |
//! |---|---|
//! | `Mass { m, on: e }` (mass or inertia) | T += ½ m ė² |
//! | `Coupling { m, a, b }` | T += m ȧ ḃ |
//! | `Inerter { b, on: e }` | T += ½ b ė² |
//! | `Spring { k, on: e }` | V += ½ k e² |
//! | `Damper { c, on: e }` | D += ½ c ė² |
//! | `Modal { coord: η, mass: m, omega: ω, zeta: ζ }` | T += ½ m η̇², V += ½ m ω² η², D += ½ (2 m ζ ω) η̇² |
//! | `Gyroscopic { g: G, a, w }` | Q_q += G (∂a/∂q ẇ − ∂w/∂q ȧ) (skew-symmetric, no work) |
//! | `Force { value: F, on: q }` | Q_q += F |
//! | `Tyre` | see [`Tyre`] |
//! | `Network` | see [`crate::network`] |

use crate::error::SpecError;
use crate::network::Network;

/// Identifies a spec item (for error reporting): the macro numbers the tokens it keeps spans
/// for; a run-time builder may use any numbering (e.g. all zero).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Default)]
pub struct Origin(pub u32);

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

/// A parameter: a value the user may set.
#[derive(Clone, Debug, PartialEq)]
pub struct Param {
    /// Its name (a Rust identifier).
    pub name: String,
    /// Its default value.
    pub default: f64,
    /// Its unit, free text (e.g. `kg m^2`).
    pub unit: Option<String>,
    /// What it is.
    pub description: Option<String>,
    /// Whether it must be strictly positive.
    pub positive: bool,
    /// Its declaration.
    pub origin: Origin,
}

/// A derived parameter: `name := expr`, evaluated in declaration order, never set.
#[derive(Clone, Debug, PartialEq)]
pub struct DerivedParam {
    /// Its name.
    pub name: String,
    /// Its definition, over parameters and earlier derived parameters.
    pub expr: SpecExpr,
    /// Its unit.
    pub unit: Option<String>,
    /// What it is.
    pub description: Option<String>,
    /// Its declaration.
    pub origin: Origin,
}

/// A generalised coordinate.
#[derive(Clone, Debug, PartialEq)]
pub struct Coordinate {
    /// Its name.
    pub name: String,
    /// What it is.
    pub description: Option<String>,
    /// Its declaration.
    pub origin: Origin,
}

/// A straight-tangent tyre model (MODEL.md eq 9 and the tyre forces):
/// a first-order deflection-angle state α with
/// σ α̇ + V α = V h + ẏ_c − a ḣ, and generalised forces
/// Q_q = −n (C_Fα ∂y_c/∂q + C_Mα ∂h/∂q) α on every coordinate q.
#[derive(Clone, Debug, PartialEq)]
pub struct Tyre {
    /// The name of the state α.
    pub state: String,
    /// Number of identical tyres n (default 1).
    pub count: Option<SpecExpr>,
    /// Relaxation length σ (required).
    pub relaxation: Option<SpecExpr>,
    /// Forward speed V (required).
    pub speed: Option<SpecExpr>,
    /// Half contact length a (default 0).
    pub half_contact: Option<SpecExpr>,
    /// Lateral force slope C_Fα and the contact point's lateral displacement y_c (required).
    pub lateral: Option<(SpecExpr, SpecExpr)>,
    /// Aligning-moment slope C_Mα and the wheel heading h (optional; without it h is taken
    /// as zero, which is only sensible for a tyre that cannot yaw).
    pub aligning: Option<(SpecExpr, SpecExpr)>,
}

/// What an element contributes (see the module documentation for the energies).
#[derive(Clone, Debug, PartialEq)]
pub enum ElementKind {
    /// A mass or inertia `m` on a coordinate expression: T += ½ m ė².
    Mass {
        /// The mass or inertia.
        m: SpecExpr,
        /// The expression it moves with.
        on: SpecExpr,
    },
    /// A kinetic coupling T += m ȧ ḃ.
    Coupling {
        /// The coefficient.
        m: SpecExpr,
        /// First expression.
        a: SpecExpr,
        /// Second expression.
        b: SpecExpr,
    },
    /// A spring V += ½ k e².
    Spring {
        /// The stiffness.
        k: SpecExpr,
        /// The stretch.
        on: SpecExpr,
    },
    /// A damper D += ½ c ė².
    Damper {
        /// The damping coefficient.
        c: SpecExpr,
        /// The stretch.
        on: SpecExpr,
    },
    /// An inerter T += ½ b ė².
    Inerter {
        /// The inertance.
        b: SpecExpr,
        /// The stretch.
        on: SpecExpr,
    },
    /// Gyroscopic coupling `g couples a with w`: Q_q += g (∂a/∂q ẇ − ∂w/∂q ȧ).
    Gyroscopic {
        /// The gyroscopic coefficient (e.g. 2 I_yb Ω for two spinning wheels).
        g: SpecExpr,
        /// The first expression (e.g. the yaw ψ).
        a: SpecExpr,
        /// The second (e.g. the roll of the spin axis f_a′ η + φ).
        w: SpecExpr,
    },
    /// A modal coordinate with modal mass, natural frequency (rad/s) and damping ratio.
    Modal {
        /// The coordinate's name.
        coord: String,
        /// Where the coordinate was named.
        coord_origin: Origin,
        /// Modal mass m.
        mass: SpecExpr,
        /// Natural frequency ω.
        omega: SpecExpr,
        /// Damping ratio ζ.
        zeta: SpecExpr,
    },
    /// A generalised force Q_q += value.
    Force {
        /// The force expression (may use coordinates, `dot(..)` and `t`).
        value: SpecExpr,
        /// The coordinate's name.
        coord: String,
        /// Where the coordinate was named.
        coord_origin: Origin,
    },
    /// A straight-tangent tyre.
    Tyre(Tyre),
    /// A device network between two nodes.
    Network(Network),
}

/// An element with its origin.
#[derive(Clone, Debug, PartialEq)]
pub struct Element {
    /// What it is.
    pub kind: ElementKind,
    /// Its keyword in the spec.
    pub origin: Origin,
}

/// An initial value of a state.
#[derive(Clone, Debug, PartialEq)]
pub struct Initial {
    /// The state name (`q`, `d_q`, a node or tyre state).
    pub state: String,
    /// The value.
    pub value: f64,
    /// Where it was written.
    pub origin: Origin,
}

/// A complete spec.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Spec {
    /// The model's name.
    pub name: String,
    /// Its origin (the name token).
    pub origin: Origin,
    /// Parameters, in declaration order.
    pub params: Vec<Param>,
    /// Derived parameters, in evaluation order.
    pub derived: Vec<DerivedParam>,
    /// Coordinates, in declaration order.
    pub coords: Vec<Coordinate>,
    /// Elements.
    pub elements: Vec<Element>,
    /// Initial values (all others are zero).
    pub initial: Vec<Initial>,
}

impl Spec {
    /// An empty spec.
    pub fn new(name: &str) -> Spec {
        Spec {
            name: name.to_string(),
            ..Spec::default()
        }
    }

    /// Adds a parameter (no unit, no description, no constraint).
    pub fn param(&mut self, name: &str, default: f64) -> &mut Param {
        let origin = Origin(self.params.len() as u32);
        self.params.push(Param {
            name: name.into(),
            default,
            unit: None,
            description: None,
            positive: false,
            origin,
        });
        self.params.last_mut().unwrap()
    }

    /// Adds a derived parameter `name := text`.
    pub fn derived(&mut self, name: &str, text: &str) -> Result<&mut Self, SpecError> {
        let expr = SpecExpr::parse(text, Origin::default())?;
        self.derived.push(DerivedParam {
            name: name.into(),
            expr,
            unit: None,
            description: None,
            origin: Origin::default(),
        });
        Ok(self)
    }

    /// Adds coordinates.
    pub fn coords(&mut self, names: &[&str]) -> &mut Self {
        for n in names {
            self.coords.push(Coordinate {
                name: n.to_string(),
                description: None,
                origin: Origin::default(),
            });
        }
        self
    }

    /// Adds an element.
    pub fn add(&mut self, kind: ElementKind) -> &mut Self {
        self.elements.push(Element {
            kind,
            origin: Origin::default(),
        });
        self
    }

    /// Sets an initial value.
    pub fn initial(&mut self, state: &str, value: f64) -> &mut Self {
        self.initial.push(Initial {
            state: state.into(),
            value,
            origin: Origin::default(),
        });
        self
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
