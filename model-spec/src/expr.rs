//! Symbolic expressions in a canonical, expanded form.
//!
//! An [`Expr`] is a sum of terms `c · Π aᵢ^eᵢ`: a coefficient `c` (an exact rational where
//! possible, else a float, see [`Coef`]) times a monomial, a sorted product of atoms with
//! non-zero integer exponents. Atoms are symbols ([`Sym`]: parameters, generalised coordinates
//! with their time-derivative order, time), `sin`, `cos` and `sqrt` of an expression, the
//! other functions of the spec language ([`Atom::Fun`]: `tan atan tanh exp ln abs sign` of one
//! argument, `min max deadzone` of two), and *groups*: multi-term sums that can only appear
//! with a negative exponent (denominators).
//!
//! Every constructor keeps the form canonical: terms sorted by monomial with like terms
//! collected and zero terms dropped, products of sums expanded, constants folded, a group's
//! leading coefficient normalised to one, `sqrt(x)²` reduced to `x`. Two expressions that are
//! equal as polynomials in their atoms are therefore structurally equal (`==`), so
//! cancellations (`a − a = 0`) and zero tests are exact. The functions fold constants and
//! use their symmetries (odd ones take the sign of their argument out, `abs` drops it, `min`
//! and `max` sort their arguments, `deadzone(x, 0) = x`); derivatives of the nonsmooth ones
//! follow the kink convention of [`crate::spec_expr`] (the mean of the one-sided values).
//!
//! Cost: `add` merges two sorted term lists (linear), `mul` is the product of the term counts;
//! derivatives touch only terms whose atoms depend on the variable. Nothing is ever expanded
//! beyond what the result needs, so the growth for chain-like mechanical models is linear in
//! their size.

use std::cmp::Ordering;
use std::collections::BTreeSet;
use std::fmt::Write as _;
use std::rc::Rc;

pub use crate::spec_expr::Func;

/// A symbol: the leaves of an expression.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Sym {
    /// A parameter (base or derived), by index into the model's parameter table.
    Param(u32),
    /// A generalised coordinate by index, with its time-derivative order (0 = position,
    /// 1 = velocity, 2 = acceleration, ...).
    Coord(u32, u8),
    /// Time `t`.
    Time,
}

/// A numeric coefficient: an exact rational `num/den` (reduced, `den > 0`) when the value is
/// one, else a float. Floats that are exactly small dyadic rationals are stored as rationals,
/// so each value has one representation.
#[derive(Clone, Copy, Debug)]
pub enum Coef {
    /// An exact rational `num / den`, reduced, `den > 0`.
    Rat(i64, i64),
    /// A float that is not a (small) rational.
    Float(f64),
}

fn gcd(mut a: i128, mut b: i128) -> i128 {
    a = a.abs();
    b = b.abs();
    while b != 0 {
        let r = a % b;
        a = b;
        b = r;
    }
    a
}

impl Coef {
    /// The integer `n`.
    pub const fn int(n: i64) -> Coef {
        Coef::Rat(n, 1)
    }

    /// Zero.
    pub const ZERO: Coef = Coef::Rat(0, 1);
    /// One.
    pub const ONE: Coef = Coef::Rat(1, 1);

    fn rat(n: i128, d: i128) -> Coef {
        if d == 0 {
            return Coef::Float(n as f64 / 0.0);
        }
        let g = gcd(n, d).max(1);
        let (mut n, mut d) = (n / g, d / g);
        if d < 0 {
            n = -n;
            d = -d;
        }
        if n.abs() < (1i128 << 62) && d < (1i128 << 62) {
            Coef::Rat(n as i64, d as i64)
        } else {
            Coef::from_f64(n as f64 / d as f64)
        }
    }

    /// The canonical coefficient of a float: a rational if `x` is an integer or a dyadic
    /// rational with a denominator up to 2²⁰, else the float itself.
    pub fn from_f64(x: f64) -> Coef {
        if !x.is_finite() {
            return Coef::Float(x);
        }
        let mut scale = 1.0f64;
        for _ in 0..=20 {
            let y = x * scale;
            if y.fract() == 0.0 && y.abs() < 4.0e15 {
                return Coef::rat(y as i128, scale as i128);
            }
            scale *= 2.0;
        }
        Coef::Float(x)
    }

    /// The value as a float.
    pub fn to_f64(self) -> f64 {
        match self {
            Coef::Rat(n, d) => n as f64 / d as f64,
            Coef::Float(x) => x,
        }
    }

    /// Whether this is exactly zero.
    pub fn is_zero(self) -> bool {
        matches!(self, Coef::Rat(0, _)) || matches!(self, Coef::Float(x) if x == 0.0)
    }

    /// Whether this is exactly one.
    pub fn is_one(self) -> bool {
        matches!(self, Coef::Rat(1, 1))
    }

    /// Whether this is negative.
    pub fn is_negative(self) -> bool {
        self.to_f64() < 0.0
    }

    /// The sum.
    pub fn plus(self, o: Coef) -> Coef {
        match (self, o) {
            (Coef::Rat(a, b), Coef::Rat(c, d)) => Coef::rat(
                a as i128 * d as i128 + c as i128 * b as i128,
                b as i128 * d as i128,
            ),
            _ => Coef::from_f64(self.to_f64() + o.to_f64()),
        }
    }

    /// The product.
    pub fn times(self, o: Coef) -> Coef {
        match (self, o) {
            (Coef::Rat(a, b), Coef::Rat(c, d)) => {
                Coef::rat(a as i128 * c as i128, b as i128 * d as i128)
            }
            _ => Coef::from_f64(self.to_f64() * o.to_f64()),
        }
    }

    /// The negation.
    pub fn negated(self) -> Coef {
        match self {
            Coef::Rat(n, d) => Coef::Rat(-n, d),
            Coef::Float(x) => Coef::Float(-x),
        }
    }

    /// The reciprocal.
    pub fn inv(self) -> Coef {
        match self {
            Coef::Rat(n, d) => Coef::rat(d as i128, n as i128),
            Coef::Float(x) => Coef::from_f64(1.0 / x),
        }
    }

    /// The integer power.
    pub fn powi(self, n: i32) -> Coef {
        let mut r = Coef::ONE;
        let b = if n < 0 { self.inv() } else { self };
        for _ in 0..n.unsigned_abs() {
            r = r.times(b);
        }
        r
    }

    fn write(self, out: &mut String, rust: bool) {
        match self {
            Coef::Rat(n, 1) if !rust => write!(out, "{n}").unwrap(),
            Coef::Rat(n, 1) => write!(out, "{n}.0").unwrap(),
            Coef::Rat(n, d) if !rust => write!(out, "{n}/{d}").unwrap(),
            Coef::Rat(n, d) => write!(out, "({n}.0 / {d}.0)").unwrap(),
            Coef::Float(x) if rust => write!(out, "{x:?}_f64").unwrap(),
            Coef::Float(x) => write!(out, "{x:?}").unwrap(),
        }
    }
}

impl PartialEq for Coef {
    fn eq(&self, o: &Coef) -> bool {
        self.cmp(o) == Ordering::Equal
    }
}
impl Eq for Coef {}
impl PartialOrd for Coef {
    fn partial_cmp(&self, o: &Coef) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Coef {
    fn cmp(&self, o: &Coef) -> Ordering {
        match (self, o) {
            (Coef::Rat(a, b), Coef::Rat(c, d)) => {
                (*a as i128 * *d as i128).cmp(&(*c as i128 * *b as i128))
            }
            _ => self.to_f64().total_cmp(&o.to_f64()),
        }
    }
}

/// An atom: a factor of a monomial.
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Atom {
    /// A symbol.
    Sym(Sym),
    /// `sin(x)`.
    Sin(Expr),
    /// `cos(x)`.
    Cos(Expr),
    /// `sqrt(x)`, with exponent ±1 only (higher powers are folded into the argument).
    Sqrt(Expr),
    /// A multi-term sum with leading coefficient one, used with a negative exponent.
    Group(Expr),
    /// A function other than `sin`, `cos`, `sqrt` applied to its arguments (as many as its
    /// [`Func::arity`]); built by [`Expr::apply`] only.
    Fun(Func, Vec<Expr>),
}

/// A monomial: atoms sorted in canonical order, each with a non-zero integer exponent.
pub type Mono = Vec<(Atom, i32)>;

/// One term of a sum: a coefficient times a monomial (the empty monomial is the constant).
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub struct Term {
    /// The monomial.
    pub mono: Mono,
    /// Its coefficient, never zero.
    pub coef: Coef,
}

/// A symbolic expression in canonical form (see the module documentation). Cheap to clone.
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub struct Expr(Rc<Vec<Term>>);

fn mono_mul(a: &Mono, b: &Mono) -> Mono {
    let mut out = Vec::with_capacity(a.len() + b.len());
    let (mut i, mut j) = (0, 0);
    while i < a.len() && j < b.len() {
        match a[i].0.cmp(&b[j].0) {
            Ordering::Less => {
                out.push(a[i].clone());
                i += 1;
            }
            Ordering::Greater => {
                out.push(b[j].clone());
                j += 1;
            }
            Ordering::Equal => {
                let e = a[i].1 + b[j].1;
                if e != 0 {
                    out.push((a[i].0.clone(), e));
                }
                i += 1;
                j += 1;
            }
        }
    }
    out.extend_from_slice(&a[i..]);
    out.extend_from_slice(&b[j..]);
    out
}

impl Expr {
    fn from_sorted(terms: Vec<Term>) -> Expr {
        Expr(Rc::new(terms))
    }

    /// Builds a canonical sum from unsorted terms with possibly repeated monomials.
    fn collect(mut terms: Vec<Term>) -> Expr {
        terms.sort_by(|a, b| a.mono.cmp(&b.mono));
        let mut out: Vec<Term> = Vec::with_capacity(terms.len());
        for t in terms {
            match out.last_mut() {
                Some(last) if last.mono == t.mono => last.coef = last.coef.plus(t.coef),
                _ => {
                    if let Some(last) = out.last()
                        && last.coef.is_zero()
                    {
                        out.pop();
                    }
                    out.push(t)
                }
            }
        }
        if out.last().is_some_and(|t| t.coef.is_zero()) {
            out.pop();
        }
        Expr::from_sorted(out)
    }

    /// Zero.
    pub fn zero() -> Expr {
        Expr::from_sorted(Vec::new())
    }

    /// One.
    pub fn one() -> Expr {
        Expr::num(Coef::ONE)
    }

    /// A numeric constant.
    pub fn num(c: Coef) -> Expr {
        if c.is_zero() {
            Expr::zero()
        } else {
            Expr::from_sorted(vec![Term {
                mono: Vec::new(),
                coef: c,
            }])
        }
    }

    /// A numeric constant from a float.
    pub fn from_f64(x: f64) -> Expr {
        Expr::num(Coef::from_f64(x))
    }

    /// An integer constant.
    pub fn int(n: i64) -> Expr {
        Expr::num(Coef::int(n))
    }

    /// A symbol.
    pub fn sym(s: Sym) -> Expr {
        Expr::atom(Atom::Sym(s))
    }

    fn atom(a: Atom) -> Expr {
        Expr::from_sorted(vec![Term {
            mono: vec![(a, 1)],
            coef: Coef::ONE,
        }])
    }

    /// The terms of the sum, in canonical order.
    pub fn terms(&self) -> &[Term] {
        &self.0
    }

    /// Whether this is exactly zero.
    pub fn is_zero(&self) -> bool {
        self.0.is_empty()
    }

    /// The value if this is a constant.
    pub fn as_const(&self) -> Option<Coef> {
        match self.0.as_slice() {
            [] => Some(Coef::ZERO),
            [t] if t.mono.is_empty() => Some(t.coef),
            _ => None,
        }
    }

    /// The symbol if this is exactly one symbol.
    pub fn as_sym(&self) -> Option<Sym> {
        match self.0.as_slice() {
            [t] if t.coef.is_one() => match t.mono.as_slice() {
                [(Atom::Sym(s), 1)] => Some(*s),
                _ => None,
            },
            _ => None,
        }
    }

    /// The sum `self + o`.
    pub fn add(&self, o: &Expr) -> Expr {
        if self.is_zero() {
            return o.clone();
        }
        if o.is_zero() {
            return self.clone();
        }
        let (a, b) = (&self.0, &o.0);
        let mut out = Vec::with_capacity(a.len() + b.len());
        let (mut i, mut j) = (0, 0);
        while i < a.len() && j < b.len() {
            match a[i].mono.cmp(&b[j].mono) {
                Ordering::Less => {
                    out.push(a[i].clone());
                    i += 1;
                }
                Ordering::Greater => {
                    out.push(b[j].clone());
                    j += 1;
                }
                Ordering::Equal => {
                    let c = a[i].coef.plus(b[j].coef);
                    if !c.is_zero() {
                        out.push(Term {
                            mono: a[i].mono.clone(),
                            coef: c,
                        });
                    }
                    i += 1;
                    j += 1;
                }
            }
        }
        out.extend_from_slice(&a[i..]);
        out.extend_from_slice(&b[j..]);
        Expr::from_sorted(out)
    }

    /// The sum of many expressions.
    pub fn sum<I: IntoIterator<Item = Expr>>(items: I) -> Expr {
        let terms: Vec<Term> = items
            .into_iter()
            .flat_map(|e| e.0.as_ref().clone())
            .collect();
        Expr::collect(terms)
    }

    /// The negation.
    pub fn neg(&self) -> Expr {
        self.scale(Coef::int(-1))
    }

    /// The difference `self − o`.
    pub fn sub(&self, o: &Expr) -> Expr {
        self.add(&o.neg())
    }

    /// The product with a number.
    pub fn scale(&self, c: Coef) -> Expr {
        if c.is_zero() {
            return Expr::zero();
        }
        if c.is_one() {
            return self.clone();
        }
        Expr::from_sorted(
            self.0
                .iter()
                .map(|t| Term {
                    mono: t.mono.clone(),
                    coef: t.coef.times(c),
                })
                .filter(|t| !t.coef.is_zero())
                .collect(),
        )
    }

    /// Turns one (coefficient, monomial) pair into a canonical expression: folds `sqrt(x)^e`
    /// with |e| ≥ 2 into `x`, and expands groups that ended up with a positive exponent.
    fn normal_term(coef: Coef, mono: Mono) -> Expr {
        let needs = mono.iter().any(|(a, e)| match a {
            Atom::Sqrt(_) => e.abs() >= 2,
            Atom::Group(_) => *e > 0,
            _ => false,
        });
        if !needs {
            return Expr::from_sorted(vec![Term { mono, coef }]);
        }
        let mut plain = Vec::new();
        let mut extra = Vec::new();
        for (a, e) in mono {
            match &a {
                Atom::Sqrt(x) if e.abs() >= 2 => {
                    extra.push(x.powi(e / 2));
                    if e % 2 != 0 {
                        plain.push((a, e.signum()));
                    }
                }
                Atom::Group(g) if e > 0 => extra.push(g.powi(e)),
                _ => plain.push((a, e)),
            }
        }
        let mut r = Expr::from_sorted(vec![Term { mono: plain, coef }]);
        for x in extra {
            r = r.mul(&x);
        }
        r
    }

    /// The product `self · o`, expanded.
    pub fn mul(&self, o: &Expr) -> Expr {
        if self.is_zero() || o.is_zero() {
            return Expr::zero();
        }
        if let Some(c) = self.as_const() {
            return o.scale(c);
        }
        if let Some(c) = o.as_const() {
            return self.scale(c);
        }
        let mut plain = Vec::with_capacity(self.0.len() * o.0.len());
        let mut special = Vec::new();
        for a in self.0.iter() {
            for b in o.0.iter() {
                let mono = mono_mul(&a.mono, &b.mono);
                let coef = a.coef.times(b.coef);
                let e = Expr::normal_term(coef, mono);
                if e.0.len() == 1 {
                    plain.push(e.0[0].clone());
                } else {
                    special.push(e);
                }
            }
        }
        let r = Expr::collect(plain);
        if special.is_empty() {
            r
        } else {
            Expr::sum(std::iter::once(r).chain(special))
        }
    }

    /// The product of many expressions.
    pub fn product<I: IntoIterator<Item = Expr>>(items: I) -> Expr {
        items.into_iter().fold(Expr::one(), |acc, e| acc.mul(&e))
    }

    /// The integer power `self^n` (a negative power of a multi-term sum becomes a group).
    pub fn powi(&self, n: i32) -> Expr {
        if n == 0 {
            return Expr::one();
        }
        if n == 1 {
            return self.clone();
        }
        match self.0.as_slice() {
            [] => {
                if n > 0 {
                    Expr::zero()
                } else {
                    Expr::from_f64(f64::INFINITY)
                }
            }
            [t] => {
                let mono: Mono = t.mono.iter().map(|(a, e)| (a.clone(), e * n)).collect();
                Expr::normal_term(t.coef.powi(n), mono)
            }
            terms if n < 0 => {
                let lead = terms[0].coef;
                let g = self.scale(lead.inv());
                Expr::from_sorted(vec![Term {
                    mono: vec![(Atom::Group(g), n)],
                    coef: lead.powi(n),
                }])
            }
            _ => {
                let mut result = Expr::one();
                let mut base = self.clone();
                let mut k = n as u32;
                while k > 0 {
                    if k & 1 == 1 {
                        result = result.mul(&base);
                    }
                    k >>= 1;
                    if k > 0 {
                        base = base.mul(&base);
                    }
                }
                result
            }
        }
    }

    /// The quotient `self / o`.
    pub fn div(&self, o: &Expr) -> Expr {
        self.mul(&o.powi(-1))
    }

    /// `sin(self)`.
    pub fn sin(&self) -> Expr {
        if let Some(c) = self.as_const() {
            return Expr::from_f64(c.to_f64().sin());
        }
        if self.0[0].coef.is_negative() {
            return Expr::atom(Atom::Sin(self.neg())).neg();
        }
        Expr::atom(Atom::Sin(self.clone()))
    }

    /// `cos(self)`.
    pub fn cos(&self) -> Expr {
        if let Some(c) = self.as_const() {
            return Expr::from_f64(c.to_f64().cos());
        }
        if self.0[0].coef.is_negative() {
            return Expr::atom(Atom::Cos(self.neg()));
        }
        Expr::atom(Atom::Cos(self.clone()))
    }

    /// `sqrt(self)`.
    pub fn sqrt(&self) -> Expr {
        if let Some(c) = self.as_const() {
            let r = c.to_f64().sqrt();
            if let Coef::Rat(n, d) = c
                && n >= 0
            {
                let (sn, sd) = (
                    (n as f64).sqrt().round() as i64,
                    (d as f64).sqrt().round() as i64,
                );
                if sn * sn == n && sd * sd == d {
                    return Expr::num(Coef::Rat(sn, sd));
                }
            }
            return Expr::from_f64(r);
        }
        Expr::atom(Atom::Sqrt(self.clone()))
    }

    /// `f(args)` in canonical form (see the module documentation); `args` must hold
    /// [`Func::arity`] expressions.
    pub fn apply(f: Func, args: &[Expr]) -> Expr {
        assert_eq!(
            args.len(),
            f.arity(),
            "{} takes {} arguments",
            f.name(),
            f.arity()
        );
        let x = &args[0];
        match f {
            Func::Sin => return x.sin(),
            Func::Cos => return x.cos(),
            Func::Sqrt => return x.sqrt(),
            _ => {}
        }
        // Constants fold when the value is finite (ln 0 stays symbolic: evaluating it is
        // the user's mistake to see, not a coefficient to print).
        if let Some(cs) = args.iter().map(Expr::as_const).collect::<Option<Vec<_>>>() {
            let v = f.apply(cs[0].to_f64(), cs.get(1).map_or(f64::NAN, |c| c.to_f64()));
            if v.is_finite() {
                return Expr::from_f64(v);
            }
        }
        let negative = |e: &Expr| !e.is_zero() && e.0[0].coef.is_negative();
        let atom = |args: Vec<Expr>| Expr::atom(Atom::Fun(f, args));
        match f {
            // Odd functions: f(−x) = −f(x).
            Func::Tan | Func::Atan | Func::Tanh | Func::Sign if negative(x) => {
                atom(vec![x.neg()]).neg()
            }
            Func::Abs if negative(x) => atom(vec![x.neg()]),
            Func::Min | Func::Max => {
                let (a, b) = (&args[0], &args[1]);
                if a == b {
                    return a.clone();
                }
                atom(if a <= b {
                    vec![a.clone(), b.clone()]
                } else {
                    vec![b.clone(), a.clone()]
                })
            }
            Func::Deadzone if args[1].is_zero() => x.clone(),
            Func::Deadzone if negative(x) => atom(vec![x.neg(), args[1].clone()]).neg(),
            _ => atom(args.to_vec()),
        }
    }

    /// The derivative of `f(args)` by the chain rule, each argument's derivative given.
    /// Kinks take the mean of the one-sided derivatives (`sign(0) = 0`).
    fn apply_derivative(f: Func, args: &[Expr], d: &[Expr]) -> Expr {
        let (x, dx) = (&args[0], &d[0]);
        let here = || Expr::apply(f, args);
        let half = Coef::Rat(1, 2);
        match f {
            Func::Sin | Func::Cos | Func::Sqrt => {
                unreachable!("sin, cos and sqrt have atoms of their own")
            }
            // tan′ = 1 + tan², tanh′ = 1 − tanh²: polynomials in the function itself.
            Func::Tan => dx.mul(&Expr::one().add(&here().powi(2))),
            Func::Tanh => dx.mul(&Expr::one().sub(&here().powi(2))),
            Func::Atan => dx.mul(&Expr::one().add(&x.powi(2)).powi(-1)),
            Func::Exp => dx.mul(&here()),
            Func::Ln => dx.div(x),
            Func::Abs => dx.mul(&Expr::apply(Func::Sign, std::slice::from_ref(x))),
            Func::Sign => Expr::zero(),
            Func::Min | Func::Max => {
                // min/max(a, b) = (a + b)/2 ∓ |a − b|/2.
                let (da, db) = (&d[0], &d[1]);
                let s = Expr::apply(Func::Sign, &[args[0].sub(&args[1])]);
                let jump = s.mul(&da.sub(db)).scale(half);
                let mean = da.add(db).scale(half);
                if f == Func::Min {
                    mean.sub(&jump)
                } else {
                    mean.add(&jump)
                }
            }
            Func::Deadzone => {
                // Outside the gap (|x| > d) the slope is 1 in x and −sign(x) in d, inside 0.
                let w = &args[1];
                let gap = Expr::apply(Func::Abs, std::slice::from_ref(x)).sub(w);
                let outside = Expr::one()
                    .add(&Expr::apply(Func::Sign, &[gap]))
                    .scale(half);
                let sx = Expr::apply(Func::Sign, std::slice::from_ref(x));
                outside.mul(&dx.sub(&sx.mul(&d[1])))
            }
        }
    }

    /// Rebuilds the expression with every symbol `s` for which `f(s)` is `Some` replaced.
    pub fn subst(&self, f: &impl Fn(&Sym) -> Option<Expr>) -> Expr {
        let mut parts = Vec::new();
        let mut unchanged = Vec::new();
        for t in self.0.iter() {
            let mut changed = false;
            let mut factors = Vec::new();
            for (a, e) in &t.mono {
                let na = match a {
                    Atom::Sym(s) => f(s),
                    Atom::Sin(x) => Some(x.subst(f).sin()),
                    Atom::Cos(x) => Some(x.subst(f).cos()),
                    Atom::Sqrt(x) => Some(x.subst(f).sqrt()),
                    Atom::Group(x) => Some(x.subst(f)),
                    Atom::Fun(g, xs) => {
                        let xs: Vec<Expr> = xs.iter().map(|x| x.subst(f)).collect();
                        Some(Expr::apply(*g, &xs))
                    }
                };
                match na {
                    Some(na) => {
                        if na != Expr::atom(a.clone()) {
                            changed = true;
                        }
                        factors.push(na.powi(*e));
                    }
                    None => factors.push(Expr::atom(a.clone()).powi(*e)),
                }
            }
            if changed {
                parts.push(Expr::product(factors).scale(t.coef));
            } else {
                unchanged.push(t.clone());
            }
        }
        if parts.is_empty() {
            return self.clone();
        }
        Expr::sum(std::iter::once(Expr::collect(unchanged)).chain(parts))
    }

    /// Whether any symbol satisfies `pred`.
    pub fn any_sym(&self, pred: &impl Fn(&Sym) -> bool) -> bool {
        self.0.iter().any(|t| {
            t.mono.iter().any(|(a, _)| match a {
                Atom::Sym(s) => pred(s),
                Atom::Sin(x) | Atom::Cos(x) | Atom::Sqrt(x) | Atom::Group(x) => x.any_sym(pred),
                Atom::Fun(_, xs) => xs.iter().any(|x| x.any_sym(pred)),
            })
        })
    }

    /// Whether the expression depends on `s`.
    pub fn depends_on(&self, s: Sym) -> bool {
        self.any_sym(&|x| *x == s)
    }

    /// Collects the symbols into `out`.
    pub fn symbols(&self, out: &mut BTreeSet<Sym>) {
        for t in self.0.iter() {
            for (a, _) in &t.mono {
                match a {
                    Atom::Sym(s) => {
                        out.insert(*s);
                    }
                    Atom::Sin(x) | Atom::Cos(x) | Atom::Sqrt(x) | Atom::Group(x) => x.symbols(out),
                    Atom::Fun(_, xs) => xs.iter().for_each(|x| x.symbols(out)),
                }
            }
        }
    }

    /// The derivative by the chain rule, where `dsym(s)` is the derivative of the symbol `s`
    /// (`None` for zero).
    pub fn derivative(&self, dsym: &impl Fn(&Sym) -> Option<Expr>) -> Expr {
        let mut parts = Vec::new();
        for t in self.0.iter() {
            for (k, (a, e)) in t.mono.iter().enumerate() {
                let da = match a {
                    Atom::Sym(s) => match dsym(s) {
                        Some(d) => d,
                        None => continue,
                    },
                    Atom::Sin(x) => x.derivative(dsym).mul(&x.cos()),
                    Atom::Cos(x) => x.derivative(dsym).mul(&x.sin()).neg(),
                    Atom::Sqrt(x) => x
                        .derivative(dsym)
                        .mul(&Expr::atom(a.clone()).powi(-1))
                        .scale(Coef::Rat(1, 2)),
                    Atom::Group(x) => x.derivative(dsym),
                    Atom::Fun(f, xs) => {
                        let ds: Vec<Expr> = xs.iter().map(|x| x.derivative(dsym)).collect();
                        if ds.iter().all(Expr::is_zero) {
                            continue;
                        }
                        Expr::apply_derivative(*f, xs, &ds)
                    }
                };
                if da.is_zero() {
                    continue;
                }
                let mut rest = t.mono.clone();
                if *e == 1 {
                    rest.remove(k);
                } else {
                    rest[k].1 = e - 1;
                }
                let base = Expr::normal_term(t.coef.times(Coef::int(*e as i64)), rest);
                parts.push(base.mul(&da));
            }
        }
        Expr::sum(parts)
    }

    /// The partial derivative ∂/∂s.
    pub fn diff(&self, s: Sym) -> Expr {
        self.derivative(&|x| if *x == s { Some(Expr::one()) } else { None })
    }

    /// The total time derivative: each coordinate's derivative order goes up by one, `t`
    /// differentiates to one, parameters are constant.
    pub fn dt(&self) -> Expr {
        self.derivative(&|s| match s {
            Sym::Coord(i, k) => Some(Expr::sym(Sym::Coord(*i, k + 1))),
            Sym::Time => Some(Expr::one()),
            Sym::Param(_) => None,
        })
    }

    /// Evaluates with the symbol values `val`.
    pub fn eval(&self, val: &impl Fn(&Sym) -> f64) -> f64 {
        let mut total = 0.0;
        for t in self.0.iter() {
            let mut p = t.coef.to_f64();
            for (a, e) in &t.mono {
                let v = match a {
                    Atom::Sym(s) => val(s),
                    Atom::Sin(x) => x.eval(val).sin(),
                    Atom::Cos(x) => x.eval(val).cos(),
                    Atom::Sqrt(x) => x.eval(val).sqrt(),
                    Atom::Group(x) => x.eval(val),
                    Atom::Fun(f, xs) => {
                        f.apply(xs[0].eval(val), xs.get(1).map_or(f64::NAN, |y| y.eval(val)))
                    }
                };
                p *= if *e == 1 { v } else { v.powi(*e) };
            }
            total += p;
        }
        total
    }

    /// Prints the expression; `name` prints a symbol; `rust` selects valid Rust (f64 literals,
    /// `.powi`, `.sin()`) over the human-readable form.
    pub fn write(&self, out: &mut String, name: &impl Fn(&Sym) -> String, rust: bool) {
        if self.is_zero() {
            out.push_str(if rust { "0.0" } else { "0" });
            return;
        }
        // Terms sharing a denominator (the product of their negative powers) print as one
        // fraction: a/D + b/D → (a + b)/D.
        let mut buckets: Vec<(Mono, Vec<Term>)> = Vec::new();
        for t in self.0.iter() {
            let (den, rest): (Mono, Mono) = t.mono.iter().cloned().partition(|(_, e)| *e < 0);
            let term = Term {
                mono: rest,
                coef: t.coef,
            };
            match buckets.iter_mut().find(|(d, _)| *d == den) {
                Some((_, ts)) => ts.push(term),
                None => buckets.push((den, vec![term])),
            }
        }
        for (i, (den, terms)) in buckets.iter().enumerate() {
            if den.is_empty() || terms.len() == 1 {
                for (k, t) in terms.iter().enumerate() {
                    let mono = if den.is_empty() {
                        t.mono.clone()
                    } else {
                        mono_mul(&t.mono, den)
                    };
                    write_signed(out, i == 0 && k == 0, t.coef, &mono, name, rust);
                }
            } else {
                out.push_str(if i == 0 { "" } else { " + " });
                out.push('(');
                Expr::from_sorted(terms.clone()).write(out, name, rust);
                out.push(')');
                out.push_str(if rust { " / " } else { "/" });
                let factors: Vec<(&Atom, i32)> = den.iter().map(|(a, e)| (a, -e)).collect();
                let paren = factors.len() > 1 || factors[0].1 != 1;
                if paren {
                    out.push('(');
                }
                write_factors(out, &factors, name, rust);
                if paren {
                    out.push(')');
                }
            }
        }
    }

    /// The human-readable form with the given symbol names.
    pub fn to_text(&self, name: &impl Fn(&Sym) -> String) -> String {
        let mut s = String::new();
        self.write(&mut s, name, false);
        s
    }

    /// The Rust form with the given symbol names.
    pub fn to_rust(&self, name: &impl Fn(&Sym) -> String) -> String {
        let mut s = String::new();
        self.write(&mut s, name, true);
        s
    }
}

fn write_signed(
    out: &mut String,
    first: bool,
    c: Coef,
    mono: &Mono,
    name: &impl Fn(&Sym) -> String,
    rust: bool,
) {
    let neg = c.is_negative();
    if first {
        if neg {
            out.push('-');
        }
    } else {
        out.push_str(if neg { " - " } else { " + " });
    }
    write_term(out, if neg { c.negated() } else { c }, mono, name, rust);
}

fn write_atom(out: &mut String, a: &Atom, name: &impl Fn(&Sym) -> String, rust: bool) {
    let call = |out: &mut String, f: &str, x: &Expr| {
        if rust {
            out.push('(');
            x.write(out, name, rust);
            write!(out, ").{f}()").unwrap();
        } else {
            write!(out, "{f}(").unwrap();
            x.write(out, name, rust);
            out.push(')');
        }
    };
    match a {
        Atom::Sym(s) => out.push_str(&name(s)),
        Atom::Sin(x) => call(out, "sin", x),
        Atom::Cos(x) => call(out, "cos", x),
        Atom::Sqrt(x) => call(out, "sqrt", x),
        Atom::Group(x) => {
            out.push('(');
            x.write(out, name, rust);
            out.push(')');
        }
        Atom::Fun(f, xs) if rust && xs.len() == 1 && f.has_method() => call(out, f.name(), &xs[0]),
        Atom::Fun(f, xs) => {
            // `sign`, `min`, `max`, `deadzone` in Rust: model-spec's runtime functions (zero
            // sign at zero, NaN kept), by full path as the rest of the generated code.
            if rust {
                write!(out, "::model_spec::runtime::{}(", f.name()).unwrap();
            } else {
                write!(out, "{}(", f.name()).unwrap();
            }
            for (i, x) in xs.iter().enumerate() {
                if i > 0 {
                    out.push_str(", ");
                }
                x.write(out, name, rust);
            }
            out.push(')');
        }
    }
}

fn write_factors(out: &mut String, f: &[(&Atom, i32)], name: &impl Fn(&Sym) -> String, rust: bool) {
    for (i, (a, e)) in f.iter().enumerate() {
        if i > 0 {
            out.push_str(if rust { " * " } else { "*" });
        }
        write_atom(out, a, name, rust);
        if *e != 1 {
            if rust {
                write!(out, ".powi({e})").unwrap();
            } else {
                write!(out, "^{e}").unwrap();
            }
        }
    }
}

fn write_term(out: &mut String, c: Coef, mono: &Mono, name: &impl Fn(&Sym) -> String, rust: bool) {
    let num: Vec<(&Atom, i32)> = mono
        .iter()
        .filter(|(_, e)| *e > 0)
        .map(|(a, e)| (a, *e))
        .collect();
    let den: Vec<(&Atom, i32)> = mono
        .iter()
        .filter(|(_, e)| *e < 0)
        .map(|(a, e)| (a, -e))
        .collect();
    let (cn, cd) = match c {
        Coef::Rat(n, d) => (Coef::int(n), Coef::int(d)),
        f => (f, Coef::ONE),
    };
    let mut wrote = false;
    if !cn.is_one() || num.is_empty() {
        cn.write(out, rust);
        wrote = true;
    }
    if !num.is_empty() {
        if wrote {
            out.push_str(if rust { " * " } else { "*" });
        }
        write_factors(out, &num, name, rust);
    }
    if den.is_empty() && cd.is_one() {
        return;
    }
    out.push_str(if rust { " / " } else { "/" });
    let count = den.len() + usize::from(!cd.is_one());
    if count > 1 {
        out.push('(');
    }
    if !cd.is_one() {
        cd.write(out, rust);
        if !den.is_empty() {
            out.push_str(if rust { " * " } else { "*" });
        }
    }
    write_factors(out, &den, name, rust);
    if count > 1 {
        out.push(')');
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(i: u32) -> Expr {
        Expr::sym(Sym::Param(i))
    }
    fn q(i: u32) -> Expr {
        Expr::sym(Sym::Coord(i, 0))
    }
    fn names(s: &Sym) -> String {
        match s {
            Sym::Param(i) => format!("p{i}"),
            Sym::Coord(i, 0) => format!("q{i}"),
            Sym::Coord(i, k) => format!("q{i}{}", "'".repeat(*k as usize)),
            Sym::Time => "t".into(),
        }
    }

    #[test]
    fn like_terms_collect_and_cancel() {
        let a = p(0).mul(&q(0)).add(&p(0).mul(&q(0)));
        assert_eq!(a, p(0).mul(&q(0)).scale(Coef::int(2)));
        assert!(a.sub(&a).is_zero());
        // (x + y)^2 − x^2 − 2xy − y^2 = 0 exactly.
        let (x, y) = (q(0), q(1));
        let lhs = x.add(&y).powi(2);
        let rhs = x
            .powi(2)
            .add(&x.mul(&y).scale(Coef::int(2)))
            .add(&y.powi(2));
        assert!(lhs.sub(&rhs).is_zero());
        assert_eq!(lhs.terms().len(), 3);
    }

    #[test]
    fn rational_coefficients_are_exact() {
        let third = Expr::num(Coef::Rat(1, 3));
        assert_eq!(third.scale(Coef::int(3)), Expr::one());
        assert_eq!(Coef::from_f64(0.5), Coef::Rat(1, 2));
        assert_eq!(Expr::from_f64(2.5).mul(&Expr::int(2)), Expr::int(5));
    }

    #[test]
    fn division_and_groups() {
        let x = q(0);
        assert_eq!(x.mul(&x).div(&x), x);
        let s = p(0).add(&p(1));
        let inv = s.powi(-1);
        // 2/(2a + 2b) = 1/(a + b): the group's leading coefficient is normalised.
        assert_eq!(Expr::int(2).div(&s.scale(Coef::int(2))), inv);
        // Derivative of 1/(a+b) wrt a is −1/(a+b)^2.
        assert_eq!(inv.diff(Sym::Param(0)), s.powi(-2).neg());
    }

    #[test]
    fn trig_and_sqrt() {
        let x = q(0);
        assert_eq!(x.sin().diff(Sym::Coord(0, 0)), x.cos());
        assert_eq!(x.cos().diff(Sym::Coord(0, 0)), x.sin().neg());
        assert_eq!(x.sqrt().mul(&x.sqrt()), x);
        assert_eq!(Expr::int(4).sqrt(), Expr::int(2));
        // sin(−x) = −sin(x), cos(−x) = cos(x).
        assert_eq!(x.neg().sin(), x.sin().neg());
        assert_eq!(x.neg().cos(), x.cos());
    }

    #[test]
    fn time_derivative_chain_rule() {
        // d/dt (p0 q0 q1) = p0 q0' q1 + p0 q0 q1'
        let e = p(0).mul(&q(0)).mul(&q(1));
        let d = e.dt();
        let expect = p(0)
            .mul(&Expr::sym(Sym::Coord(0, 1)))
            .mul(&q(1))
            .add(&p(0).mul(&q(0)).mul(&Expr::sym(Sym::Coord(1, 1))));
        assert_eq!(d, expect);
        // d/dt sin(q0) = cos(q0) q0'
        assert_eq!(
            q(0).sin().dt(),
            q(0).cos().mul(&Expr::sym(Sym::Coord(0, 1)))
        );
        assert_eq!(
            Expr::sym(Sym::Time).powi(2).dt(),
            Expr::sym(Sym::Time).scale(Coef::int(2))
        );
    }

    #[test]
    fn substitution_and_evaluation() {
        let e = p(0).mul(&q(0).powi(2)).add(&q(0).sin());
        let s = e.subst(&|s| (*s == Sym::Coord(0, 0)).then(|| q(1).add(&Expr::one())));
        let val = |s: &Sym| match s {
            Sym::Param(0) => 3.0,
            Sym::Coord(1, 0) => 0.5,
            _ => f64::NAN,
        };
        let want = 3.0 * 1.5f64.powi(2) + 1.5f64.sin();
        assert!((s.eval(&val) - want).abs() < 1e-15);
    }

    #[test]
    fn printing() {
        let e = p(0)
            .mul(&q(0))
            .scale(Coef::Rat(-1, 2))
            .add(&p(1).div(&p(0).add(&p(1))));
        // Terms sort by monomial (symbols by index before groups), so p0*q0 comes first.
        assert_eq!(e.to_text(&names), "-p0*q0/2 + p1/(p0 + p1)");
        assert_eq!(e.to_rust(&names), "-p0 * q0 / 2.0 + p1 / (p0 + p1)");
        assert_eq!(
            q(0).powi(3).scale(Coef::from_f64(0.1)).to_rust(&names),
            "0.1_f64 * q0.powi(3)"
        );
    }
}
