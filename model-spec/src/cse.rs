//! Common-subexpression elimination: many expressions compiled into one straight-line
//! program of single operations.
//!
//! The expressions of a model's state matrix share most of their work: every entry of a
//! symbolically inverted mass block is (cofactor combination) / det, and the same products of
//! parameters recur across entries. [`Program::compile`] evaluates each shared piece once:
//!
//! 1. **Lowering** into a DAG with hash-consing (equal nodes are one node). The terms of a sum
//!    are grouped by denominator as the printed form does (a/D + b/D → (a + b)/D), the
//!    common monomial factor and the common rational coefficient of each group are taken out
//!    (Σ cᵢ g mᵢ = c g Σ (cᵢ/c) mᵢ), and a denominator becomes one reciprocal node.
//! 2. **Product sharing** (greedy pair extraction): while some pair of factors occurs in at
//!    least two products, the most frequent pair becomes a product node of its own and
//!    replaces the pair wherever it occurs. Each step removes at least one multiplication,
//!    so this terminates.
//! 3. **Scheduling**: post-order from the outputs, so every operation follows its operands;
//!    a reciprocal used by a single product is emitted as a division instead.
//!
//! The result is the same value as the expanded expression up to rounding (the operations
//! are reassociated and a shared denominator is multiplied by its reciprocal).

use std::collections::{BTreeMap, BTreeSet};

use crate::expr::{Atom, Coef, Expr, Func, Mono, Sym};

/// An operand: a constant, a symbol, or the result of an earlier operation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Operand {
    /// A numeric constant.
    Const(f64),
    /// A symbol (a parameter, in practice).
    Sym(Sym),
    /// The result of operation `k` of the program.
    Slot(usize),
}

/// One operation of a [`Program`].
#[derive(Clone, Debug, PartialEq)]
pub enum Op {
    /// `coef · Π factors / divisor` (an empty product is one).
    Product {
        /// A numeric factor.
        coef: f64,
        /// The factors.
        factors: Vec<Operand>,
        /// The divisor, if any.
        divisor: Option<Operand>,
    },
    /// `Σ cᵢ xᵢ`.
    Sum(Vec<(f64, Operand)>),
    /// `x^n`, n ≥ 2.
    Powi(Operand, i32),
    /// `sin x`.
    Sin(Operand),
    /// `cos x`.
    Cos(Operand),
    /// `√x`.
    Sqrt(Operand),
    /// Another function of the spec language ([`Atom::Fun`]) of its arguments.
    Fun(Func, Vec<Operand>),
}

/// A straight-line program computing several expressions with shared work.
#[derive(Clone, Debug, PartialEq)]
pub struct Program {
    /// The operations, each after its operands.
    pub ops: Vec<Op>,
    /// The value of each compiled expression, in the order given.
    pub outputs: Vec<Operand>,
}

#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord)]
enum Node {
    Const(Coef),
    Sym(Sym),
    /// coef · Π factors (sorted node ids).
    Prod(Coef, Vec<usize>),
    Sum(Vec<(Coef, usize)>),
    Recip(usize),
    Powi(usize, i32),
    Sin(usize),
    Cos(usize),
    Sqrt(usize),
    Fun(Func, Vec<usize>),
}

#[derive(Default)]
struct Dag {
    nodes: Vec<Node>,
    memo: BTreeMap<Node, usize>,
    exprs: BTreeMap<Expr, usize>,
}

fn gcd(a: i64, b: i64) -> i64 {
    let (mut a, mut b) = (a.unsigned_abs(), b.unsigned_abs());
    while b != 0 {
        (a, b) = (b, a % b);
    }
    a as i64
}

/// The common rational factor of the coefficients (positive gcd of numerators over lcm of
/// denominators, signed like the first), or one when a coefficient is a float.
fn coef_content(cs: &[Coef]) -> Coef {
    let mut num = 0i64;
    let mut den = 1i64;
    for c in cs {
        match *c {
            Coef::Rat(n, d) => {
                num = gcd(num, n);
                let g = gcd(den, d);
                match (den / g).checked_mul(d) {
                    Some(l) => den = l,
                    None => return Coef::ONE,
                }
            }
            Coef::Float(_) => return Coef::ONE,
        }
    }
    if num == 0 {
        return Coef::ONE;
    }
    let c = Coef::Rat(num, 1).times(Coef::Rat(1, den));
    if cs[0].is_negative() { c.negated() } else { c }
}

/// The atoms common to every monomial, each with its least exponent (all exponents positive).
fn mono_content(monos: &[&Mono]) -> Mono {
    let mut out = Mono::new();
    for (a, e) in monos[0].iter() {
        let mut least = *e;
        for m in &monos[1..] {
            match m.iter().find(|(b, _)| b == a) {
                Some((_, f)) => least = least.min(*f),
                None => {
                    least = 0;
                    break;
                }
            }
        }
        if least > 0 {
            out.push((a.clone(), least));
        }
    }
    out
}

fn mono_div(m: &Mono, g: &Mono) -> Mono {
    m.iter()
        .filter_map(|(a, e)| {
            let f = g.iter().find(|(b, _)| b == a).map_or(0, |(_, f)| *f);
            (e - f != 0).then(|| (a.clone(), e - f))
        })
        .collect()
}

impl Dag {
    fn intern(&mut self, n: Node) -> usize {
        if let Some(&i) = self.memo.get(&n) {
            return i;
        }
        self.nodes.push(n.clone());
        self.memo.insert(n, self.nodes.len() - 1);
        self.nodes.len() - 1
    }

    fn prod(&mut self, coef: Coef, mut factors: Vec<usize>) -> usize {
        factors.retain(|&f| self.nodes[f] != Node::Const(Coef::ONE));
        if factors.is_empty() {
            return self.intern(Node::Const(coef));
        }
        if factors.len() == 1 && coef.is_one() {
            return factors[0];
        }
        factors.sort_unstable();
        self.intern(Node::Prod(coef, factors))
    }

    /// A positive power of an atom.
    fn power(&mut self, a: &Atom, e: i32) -> usize {
        let base = match a {
            Atom::Sym(s) => self.intern(Node::Sym(*s)),
            Atom::Group(x) => self.expr(x),
            Atom::Sin(x) => {
                let x = self.expr(x);
                self.intern(Node::Sin(x))
            }
            Atom::Cos(x) => {
                let x = self.expr(x);
                self.intern(Node::Cos(x))
            }
            Atom::Sqrt(x) => {
                let x = self.expr(x);
                self.intern(Node::Sqrt(x))
            }
            Atom::Fun(f, xs) => {
                let xs = xs.iter().map(|x| self.expr(x)).collect();
                self.intern(Node::Fun(*f, xs))
            }
        };
        if e == 1 {
            base
        } else {
            self.intern(Node::Powi(base, e))
        }
    }

    /// The factor nodes of a monomial with positive exponents.
    fn factors(&mut self, m: &Mono) -> Vec<usize> {
        m.iter().map(|(a, e)| self.power(a, *e)).collect()
    }

    fn expr(&mut self, e: &Expr) -> usize {
        if let Some(&i) = self.exprs.get(e) {
            return i;
        }
        // Terms grouped by denominator (the product of their negative powers).
        let mut buckets: Vec<(Mono, Vec<(Coef, Mono)>)> = Vec::new();
        for t in e.terms() {
            let (den, num): (Mono, Mono) = t.mono.iter().cloned().partition(|(_, e)| *e < 0);
            let den: Mono = den.into_iter().map(|(a, e)| (a, -e)).collect();
            match buckets.iter_mut().find(|(d, _)| *d == den) {
                Some((_, ts)) => ts.push((t.coef, num)),
                None => buckets.push((den, vec![(t.coef, num)])),
            }
        }
        let mut outer: Vec<(Coef, Vec<usize>)> = Vec::new();
        for (den, terms) in &buckets {
            let coefs: Vec<Coef> = terms.iter().map(|(c, _)| *c).collect();
            let monos: Vec<&Mono> = terms.iter().map(|(_, m)| m).collect();
            let (c, g) = if terms.len() == 1 {
                (coefs[0], monos[0].clone())
            } else {
                (coef_content(&coefs), mono_content(&monos))
            };
            let mut factors = self.factors(&g);
            if terms.len() > 1 {
                let inner: Vec<(Coef, usize)> = terms
                    .iter()
                    .map(|(k, m)| {
                        let f = self.factors(&mono_div(m, &g));
                        (k.times(c.inv()), self.prod(Coef::ONE, f))
                    })
                    .collect();
                factors.push(self.intern(Node::Sum(inner)));
            }
            if !den.is_empty() {
                let d = self.factors(den);
                let d = self.prod(Coef::ONE, d);
                factors.push(self.intern(Node::Recip(d)));
            }
            outer.push((c, factors));
        }
        let id = match outer.len() {
            0 => self.intern(Node::Const(Coef::ZERO)),
            1 => {
                let (c, f) = outer.pop().expect("one bucket");
                self.prod(c, f)
            }
            _ => {
                let terms = outer
                    .into_iter()
                    .map(|(c, f)| (c, self.prod(Coef::ONE, f)))
                    .collect();
                self.intern(Node::Sum(terms))
            }
        };
        self.exprs.insert(e.clone(), id);
        id
    }

    /// The nodes reachable from `roots`.
    fn live(&self, roots: &[usize]) -> BTreeSet<usize> {
        let mut seen = BTreeSet::new();
        let mut stack: Vec<usize> = roots.to_vec();
        while let Some(n) = stack.pop() {
            if seen.insert(n) {
                stack.extend(self.children(n));
            }
        }
        seen
    }

    fn children(&self, n: usize) -> Vec<usize> {
        match &self.nodes[n] {
            Node::Const(_) | Node::Sym(_) => Vec::new(),
            Node::Prod(_, f) => f.clone(),
            Node::Sum(t) => t.iter().map(|(_, x)| *x).collect(),
            Node::Recip(x) | Node::Powi(x, _) | Node::Sin(x) | Node::Cos(x) | Node::Sqrt(x) => {
                vec![*x]
            }
            Node::Fun(_, xs) => xs.clone(),
        }
    }

    /// Greedy pair extraction over the live products (module docs, step 2).
    fn share_products(&mut self, roots: &[usize]) {
        loop {
            let live = self.live(roots);
            let mut counts: BTreeMap<(usize, usize), usize> = BTreeMap::new();
            for &p in &live {
                if let Node::Prod(_, f) = &self.nodes[p] {
                    for i in 0..f.len() {
                        for j in i + 1..f.len() {
                            *counts.entry((f[i], f[j])).or_default() += 1;
                        }
                    }
                }
            }
            // Most frequent pair; ties go to the smallest (earliest) pair, deterministically.
            let Some((&(a, b), &n)) = counts.iter().max_by(|x, y| x.1.cmp(y.1).then(y.0.cmp(x.0)))
            else {
                break;
            };
            if n < 2 {
                break;
            }
            let q = self.intern(Node::Prod(Coef::ONE, vec![a, b]));
            for &p in &live {
                if p == q {
                    continue;
                }
                if let Node::Prod(_, f) = &mut self.nodes[p]
                    && f.contains(&a)
                    && f.contains(&b)
                {
                    f.retain(|&x| x != a && x != b);
                    f.push(q);
                    f.sort_unstable();
                }
            }
        }
    }
}

struct Scheduler<'a> {
    dag: &'a Dag,
    uses: Vec<usize>,
    done: BTreeMap<usize, Operand>,
    /// Products already emitted, by (coefficient, factor nodes).
    prods: BTreeMap<(Coef, Vec<usize>), Operand>,
    ops: Vec<Op>,
}

impl Scheduler<'_> {
    fn push(&mut self, op: Op) -> Operand {
        self.ops.push(op);
        Operand::Slot(self.ops.len() - 1)
    }

    fn emit(&mut self, n: usize) -> Operand {
        if let Some(&o) = self.done.get(&n) {
            return o;
        }
        let o = match &self.dag.nodes[n] {
            Node::Const(c) => Operand::Const(c.to_f64()),
            Node::Sym(s) => Operand::Sym(*s),
            Node::Prod(c, f) if c.is_one() && f.len() == 1 => self.emit(f[0]),
            Node::Prod(c, f) => {
                let key = (*c, f.clone());
                if let Some(&o) = self.prods.get(&key) {
                    o
                } else {
                    let mut factors = Vec::new();
                    let mut divisor = None;
                    for &x in f {
                        match self.dag.nodes[x] {
                            Node::Recip(d) if divisor.is_none() && self.uses[x] == 1 => {
                                divisor = Some(self.emit(d));
                            }
                            _ => factors.push(self.emit(x)),
                        }
                    }
                    let o = self.push(Op::Product {
                        coef: c.to_f64(),
                        factors,
                        divisor,
                    });
                    self.prods.insert(key, o);
                    o
                }
            }
            Node::Sum(t) => {
                let terms = t.iter().map(|(c, x)| (c.to_f64(), self.emit(*x))).collect();
                self.push(Op::Sum(terms))
            }
            Node::Recip(x) => {
                let d = self.emit(*x);
                self.push(Op::Product {
                    coef: 1.0,
                    factors: Vec::new(),
                    divisor: Some(d),
                })
            }
            Node::Powi(x, e) => {
                let x = self.emit(*x);
                self.push(Op::Powi(x, *e))
            }
            Node::Sin(x) => {
                let x = self.emit(*x);
                self.push(Op::Sin(x))
            }
            Node::Cos(x) => {
                let x = self.emit(*x);
                self.push(Op::Cos(x))
            }
            Node::Sqrt(x) => {
                let x = self.emit(*x);
                self.push(Op::Sqrt(x))
            }
            Node::Fun(f, xs) => {
                let xs = xs.iter().map(|x| self.emit(*x)).collect();
                self.push(Op::Fun(*f, xs))
            }
        };
        self.done.insert(n, o);
        o
    }
}

impl Program {
    /// Compiles `exprs` into one program (see the module documentation).
    pub fn compile(exprs: &[Expr]) -> Program {
        let mut dag = Dag::default();
        let roots: Vec<usize> = exprs.iter().map(|e| dag.expr(e)).collect();
        dag.share_products(&roots);
        let live = dag.live(&roots);
        let mut uses = vec![0usize; dag.nodes.len()];
        for &n in &live {
            for c in dag.children(n) {
                uses[c] += 1;
            }
        }
        for &r in &roots {
            uses[r] += 1;
        }
        let mut s = Scheduler {
            dag: &dag,
            uses,
            done: BTreeMap::new(),
            prods: BTreeMap::new(),
            ops: Vec::new(),
        };
        let outputs = roots.iter().map(|&r| s.emit(r)).collect();
        Program {
            ops: s.ops,
            outputs,
        }
    }

    /// Runs the program with the symbol values `val`; the value of each output.
    pub fn eval(&self, val: &impl Fn(&Sym) -> f64) -> Vec<f64> {
        let mut slots = Vec::with_capacity(self.ops.len());
        let get = |slots: &Vec<f64>, o: &Operand| match o {
            Operand::Const(c) => *c,
            Operand::Sym(s) => val(s),
            Operand::Slot(k) => slots[*k],
        };
        for op in &self.ops {
            let v = match op {
                Op::Product {
                    coef,
                    factors,
                    divisor,
                } => {
                    let p = factors.iter().fold(*coef, |p, f| p * get(&slots, f));
                    match divisor {
                        Some(d) => p / get(&slots, d),
                        None => p,
                    }
                }
                Op::Sum(t) => t.iter().map(|(c, x)| c * get(&slots, x)).sum(),
                Op::Powi(x, n) => get(&slots, x).powi(*n),
                Op::Sin(x) => get(&slots, x).sin(),
                Op::Cos(x) => get(&slots, x).cos(),
                Op::Sqrt(x) => get(&slots, x).sqrt(),
                Op::Fun(f, xs) => f.apply(
                    get(&slots, &xs[0]),
                    xs.get(1).map_or(f64::NAN, |y| get(&slots, y)),
                ),
            };
            slots.push(v);
        }
        self.outputs.iter().map(|o| get(&slots, o)).collect()
    }

    /// The number of arithmetic operations (multiplications, divisions, additions, powers
    /// and functions), a measure of the work saved.
    pub fn op_count(&self) -> usize {
        self.ops
            .iter()
            .map(|op| match op {
                Op::Product {
                    coef,
                    factors,
                    divisor,
                } => {
                    let n = factors.len() + usize::from(*coef != 1.0 && *coef != -1.0);
                    n.saturating_sub(1) + usize::from(divisor.is_some())
                }
                Op::Sum(t) => {
                    t.len() - 1
                        + t.iter()
                            .filter(|(c, x)| {
                                *c != 1.0 && *c != -1.0 && !matches!(x, Operand::Const(_))
                            })
                            .count()
                }
                Op::Powi(_, n) => (*n as usize).saturating_sub(1),
                _ => 1,
            })
            .sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn p(i: u32) -> Expr {
        Expr::sym(Sym::Param(i))
    }

    /// The operations of evaluating each expression on its own, term by term (as printed).
    fn naive_count(es: &[Expr]) -> usize {
        es.iter()
            .map(|e| {
                e.terms()
                    .iter()
                    .map(|t| {
                        t.mono
                            .iter()
                            .map(|(_, x)| x.unsigned_abs() as usize)
                            .sum::<usize>()
                    })
                    .sum::<usize>()
                    + e.terms().len()
            })
            .sum()
    }

    /// The entries of the inverse of a symbolic 3×3 matrix [[a, b, 0], [b, c, d], [0, d, f]]
    /// times a vector (k, l, m): the shape of a mass block's rows of A.
    fn block_rows() -> Vec<Expr> {
        let (a, b, c, d, f) = (p(0), p(1), p(2), p(3), p(4));
        let (k, l, m) = (p(5), p(6), p(7));
        let det = a.mul(&c.mul(&f).sub(&d.mul(&d))).sub(&b.mul(&b).mul(&f));
        let inv = det.powi(-1);
        // Rows of adj(M) · (k, l, m)ᵀ / det, written out from the cofactors.
        let c00 = c.mul(&f).sub(&d.mul(&d));
        let c01 = b.mul(&f).neg();
        let c02 = b.mul(&d);
        let c11 = a.mul(&f);
        let c12 = a.mul(&d).neg();
        let c22 = a.mul(&c).sub(&b.mul(&b));
        let r0 = c00.mul(&k).add(&c01.mul(&l)).add(&c02.mul(&m)).mul(&inv);
        let r1 = c01.mul(&k).add(&c11.mul(&l)).add(&c12.mul(&m)).mul(&inv);
        let r2 = c02.mul(&k).add(&c12.mul(&l)).add(&c22.mul(&m)).mul(&inv);
        vec![
            det,
            r0,
            r1,
            r2,
            k.mul(&l).div(&p(8)),
            m.div(&p(8)),
            a.sin().mul(&b).sqrt(),
        ]
    }

    #[test]
    fn program_values_equal_the_expressions() {
        let es = block_rows();
        let prog = Program::compile(&es);
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        for _ in 0..200 {
            let vals: Vec<f64> = (0..9).map(|_| rng.random_range(0.5..2.0)).collect();
            let val = |s: &Sym| match s {
                Sym::Param(i) => vals[*i as usize],
                _ => f64::NAN,
            };
            let got = prog.eval(&val);
            for (e, g) in es.iter().zip(&got) {
                let want = e.eval(&val);
                // Reassociation and a shared reciprocal: a few roundings apart; 1e-12
                // relative bounds them for these well-conditioned values.
                assert!(
                    (g - want).abs() <= 1e-12 * want.abs().max(1e-300),
                    "{g} vs {want}"
                );
            }
        }
    }

    #[test]
    fn shared_work_is_done_once() {
        let es = block_rows();
        let prog = Program::compile(&es);
        // One division for the shared determinant; p8's reciprocal is used twice as well.
        let divisions = prog
            .ops
            .iter()
            .filter(|op| {
                matches!(
                    op,
                    Op::Product {
                        divisor: Some(_),
                        ..
                    }
                )
            })
            .count();
        assert_eq!(divisions, 2, "{:#?}", prog.ops);
        // Each of the four sums (det and three numerators) is formed once.
        let sums = prog
            .ops
            .iter()
            .filter(|op| matches!(op, Op::Sum(_)))
            .count();
        assert_eq!(sums, 4, "{:#?}", prog.ops);
        let (shared, naive) = (prog.op_count(), naive_count(&es));
        assert!(shared < naive, "{shared} operations against {naive}");
    }

    #[test]
    fn a_single_use_denominator_is_a_division() {
        let prog = Program::compile(&[p(0).div(&p(1).add(&p(2)))]);
        assert_eq!(
            prog.ops.last(),
            Some(&Op::Product {
                coef: 1.0,
                factors: vec![Operand::Sym(Sym::Param(0))],
                divisor: Some(Operand::Slot(0)),
            })
        );
        assert_eq!(prog.ops.len(), 2);
    }

    #[test]
    fn constants_and_symbols_need_no_operation() {
        let prog = Program::compile(&[Expr::int(3), p(4), Expr::zero()]);
        assert!(prog.ops.is_empty());
        assert_eq!(
            prog.outputs,
            vec![
                Operand::Const(3.0),
                Operand::Sym(Sym::Param(4)),
                Operand::Const(0.0)
            ]
        );
    }
}
