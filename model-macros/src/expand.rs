//! Code generation: the parameter struct, the model struct, its first-order equations and
//! the solver trait impls, from a derived [`Reduced`] model.
//!
//! Every parameter-only quantity is computed once in `new`: derived parameters, the entries
//! of the state matrix A (linear models), the parameter-only coefficient of every state
//! monomial of the rates (nonlinear models) and the inverses of constant numeric mass-matrix
//! blocks. All but the derived parameters (kept as written in the spec) are evaluated by one
//! straight-line program in which shared subexpressions — a mass block's determinant, its
//! reciprocal, repeated parameter products — are computed once (`model_spec::cse`). `rhs` then does state arithmetic only: for a linear model the unrolled product of
//! A's structurally non-zero entries with x (entries ±1 without a multiplication), or a dense
//! matrix-vector product when A is large and dense.
//!
//! A linear model also gets `state_matrix_derivative(param)`: ∂A/∂p for each base parameter,
//! differentiated symbolically from A (through the derived parameters) and evaluated on call,
//! so that construction, the optimisers' hot path, costs nothing more.
//!
//! A nonlinear model gets its exact Jacobian ∂f/∂x in `jacobian` and its parameter Jacobian
//! ∂f/∂p in `param_jacobian` (`model_spec::jacobian`): each one straight-line program over
//! the states and parameters with shared subexpressions computed once, rows of numeric
//! blocks as J⁻¹ (∂r/∂v − (∂J/∂v) z) with z the block's rates from `rhs`.

use std::collections::BTreeMap;

use model_spec::Reduced;
use model_spec::cse::{Op, Operand, Program};
use model_spec::expr::{Atom, Coef, Expr, Func, Mono, Sym, Term};
use model_spec::jacobian::RateDerivative;
use model_spec::reduce::StateKind;
use proc_macro2::{Literal, TokenStream};
use quote::{format_ident, quote};

use model_spec::runtime::Bound;
use model_syntax::Model;

/// Above this many unrolled multiply-adds the linear `rhs` uses a dense product instead.
const UNROLL_MAX: usize = 1024;

fn lit(x: f64) -> TokenStream {
    let l = Literal::f64_suffixed(x.abs());
    if x.is_sign_negative() {
        quote!((-#l))
    } else {
        quote!(#l)
    }
}

/// The parameter-only expressions `new` computes, evaluated together by one CSE program.
#[derive(Default)]
struct Precomputed {
    exprs: Vec<Expr>,
}

impl Precomputed {
    /// Registers `e`; its value is output `i` of the program.
    fn add(&mut self, e: &Expr) -> usize {
        self.exprs.push(e.clone());
        self.exprs.len() - 1
    }
}

/// The program as `let` statements (`__c<k>`), and the value of each output.
fn render(
    prog: &Program,
    leaf: &impl Fn(&Sym) -> TokenStream,
) -> (Vec<TokenStream>, Vec<TokenStream>) {
    let slot = |k: usize| format_ident!("__c{}", k);
    let operand = |o: &Operand| match o {
        Operand::Const(c) => lit(*c),
        Operand::Sym(s) => leaf(s),
        Operand::Slot(k) => {
            let i = slot(*k);
            quote!(#i)
        }
    };
    let lets = prog
        .ops
        .iter()
        .enumerate()
        .map(|(k, op)| {
            let value = match op {
                Op::Product {
                    coef,
                    factors,
                    divisor,
                } => {
                    let mut fs: Vec<TokenStream> = factors.iter().map(operand).collect();
                    if fs.is_empty() || coef.abs() != 1.0 {
                        fs.insert(0, lit(coef.abs()));
                    }
                    let (first, rest) = (&fs[0], &fs[1..]);
                    let mut p = quote!(#first #(* #rest)*);
                    if let Some(d) = divisor {
                        let d = operand(d);
                        p = quote!(#p / #d);
                    }
                    if coef.is_sign_negative() {
                        quote!(-(#p))
                    } else {
                        p
                    }
                }
                Op::Sum(terms) => {
                    let mut out = TokenStream::new();
                    for (i, (c, x)) in terms.iter().enumerate() {
                        let (neg, mag) = match x {
                            Operand::Const(v) => ((c * v).is_sign_negative(), lit((c * v).abs())),
                            _ => {
                                let x = operand(x);
                                let m = if c.abs() == 1.0 {
                                    x
                                } else {
                                    let a = lit(c.abs());
                                    quote!(#a * #x)
                                };
                                (c.is_sign_negative(), m)
                            }
                        };
                        out.extend(match (i, neg) {
                            (0, false) => mag,
                            (0, true) => quote!(-#mag),
                            (_, false) => quote!(+ #mag),
                            (_, true) => quote!(- #mag),
                        });
                    }
                    out
                }
                Op::Powi(x, n) => {
                    let x = operand(x);
                    quote!(#x.powi(#n))
                }
                Op::Sin(x) => {
                    let x = operand(x);
                    quote!(#x.sin())
                }
                Op::Cos(x) => {
                    let x = operand(x);
                    quote!(#x.cos())
                }
                Op::Sqrt(x) => {
                    let x = operand(x);
                    quote!(#x.sqrt())
                }
                Op::Fun(f, xs) => fun_call(*f, &xs.iter().map(operand).collect::<Vec<_>>()),
            };
            let i = slot(k);
            quote!(let #i: f64 = #value;)
        })
        .collect();
    let outputs = prog.outputs.iter().map(operand).collect();
    (lets, outputs)
}

/// `f(args)` in Rust: an `f64` method where there is one (`x.tanh()`), else model-spec's
/// runtime function (`sign`, `min`, `max`, `deadzone`: zero sign at zero, NaN kept).
fn fun_call(f: Func, args: &[TokenStream]) -> TokenStream {
    let name = format_ident!("{}", f.name());
    match args {
        [x] if f.has_method() => quote!(#x.#name()),
        _ => quote!(::model_spec::runtime::#name(#(#args),*)),
    }
}

fn code(e: &Expr, name: &impl Fn(&Sym) -> String) -> TokenStream {
    e.to_rust(name)
        .parse()
        .expect("printed expressions are valid Rust")
}

struct Names<'a> {
    red: &'a Reduced,
}

impl Names<'_> {
    /// Parameters as the local variables of `new`.
    fn local(&self, s: &Sym) -> String {
        match s {
            Sym::Param(i) => self.red.system.params[*i as usize].name.clone(),
            _ => "f64::NAN".into(),
        }
    }

    /// Base parameters from `self.params`, derived ones from `self.derived`, states from
    /// `x`, time `t`.
    fn runtime(&self, s: &Sym) -> String {
        let sys = &self.red.system;
        match s {
            Sym::Param(i) if (*i as usize) < sys.n_base => {
                format!("self.params.{}", sys.params[*i as usize].name)
            }
            Sym::Param(i) => format!("self.derived[{}]", *i as usize - sys.n_base),
            Sym::Time => "t".into(),
            _ => match self.red.state_index(s) {
                Some(k) => format!("x[{k}]"),
                None => "f64::NAN".into(),
            },
        }
    }
}

fn param_only(a: &Atom) -> bool {
    match a {
        Atom::Sym(s) => matches!(s, Sym::Param(_)),
        Atom::Sin(x) | Atom::Cos(x) | Atom::Sqrt(x) | Atom::Group(x) => {
            !x.any_sym(&|s| !matches!(s, Sym::Param(_)))
        }
        Atom::Fun(_, xs) => xs
            .iter()
            .all(|x| !x.any_sym(&|s| !matches!(s, Sym::Param(_)))),
    }
}

/// Precomputed parameter-only coefficients, deduplicated.
struct Consts {
    list: Vec<Expr>,
    index: BTreeMap<Expr, usize>,
}

impl Consts {
    fn get(&mut self, e: Expr) -> usize {
        if let Some(&i) = self.index.get(&e) {
            return i;
        }
        self.list.push(e.clone());
        self.index.insert(e, self.list.len() - 1);
        self.list.len() - 1
    }

    /// `e` as Σ k_s · S_s(x): each state monomial S_s times its precomputed coefficient.
    fn split(&mut self, e: &Expr, names: &Names) -> TokenStream {
        let mut groups: BTreeMap<Mono, Vec<Term>> = BTreeMap::new();
        for t in e.terms() {
            let (p, s): (Mono, Mono) = t.mono.iter().cloned().partition(|(a, _)| param_only(a));
            groups.entry(s).or_default().push(Term {
                mono: p,
                coef: t.coef,
            });
        }
        let mut parts = Vec::new();
        for (state_part, coef_terms) in groups {
            let coef = Expr::sum(coef_terms.into_iter().map(|t| term_expr(t.coef, t.mono)));
            let monomial = term_expr(Coef::ONE, state_part.clone());
            let m = code(&monomial, &|s| names.runtime(s));
            let part = match coef.as_const() {
                Some(c) if state_part.is_empty() => lit(c.to_f64()),
                Some(c) if c.is_one() => m,
                Some(c) if c == Coef::int(-1) => quote!(-(#m)),
                Some(c) => {
                    let c = lit(c.to_f64());
                    quote!(#c * #m)
                }
                None => {
                    let k = self.get(coef);
                    if state_part.is_empty() {
                        quote!(self.k[#k])
                    } else {
                        quote!(self.k[#k] * #m)
                    }
                }
            };
            parts.push(part);
        }
        if parts.is_empty() {
            quote!(0.0)
        } else {
            quote!(#(#parts)+*)
        }
    }
}

fn term_expr(coef: Coef, mono: Mono) -> Expr {
    // Rebuild through the public constructors so the result is canonical.
    let mut e = Expr::num(coef);
    for (a, n) in mono {
        let base = match a {
            Atom::Sym(s) => Expr::sym(s),
            Atom::Sin(x) => x.sin(),
            Atom::Cos(x) => x.cos(),
            Atom::Sqrt(x) => x.sqrt(),
            Atom::Group(x) => x,
            Atom::Fun(f, xs) => Expr::apply(f, &xs),
        };
        e = e.mul(&base.powi(n));
    }
    e
}

/// Emits the items for a derived model.
pub fn expand(model: &Model, red: &Reduced) -> TokenStream {
    let names = Names { red };
    let sys = &red.system;
    let vis = &model.vis;
    let ident = &model.ident;
    let attrs = &model.attrs;
    let params_ident = format_ident!("{}Params", ident);
    let n = red.states.len();
    let base = &sys.params[..sys.n_base];
    let derived = &sys.params[sys.n_base..];

    // ---- parameter struct
    let fields = base.iter().map(|p| {
        let f = format_ident!("{}", p.name);
        let mut doc = p.description.clone().unwrap_or_else(|| p.name.clone());
        if let Some(u) = &p.unit {
            doc.push_str(&format!(" [{u}]"));
        }
        doc.push_str(&format!(
            " (default {:?}{})",
            p.default,
            match bound_of(model, p) {
                Bound::Positive => ", positive",
                Bound::NonNegative => ", nonnegative",
                Bound::Any => "",
            }
        ));
        quote!(#[doc = #doc] pub #f: f64,)
    });
    let defaults = base.iter().map(|p| {
        let f = format_ident!("{}", p.name);
        let v = lit(p.default);
        quote!(#f: #v,)
    });
    let pnames: Vec<&str> = base.iter().map(|p| p.name.as_str()).collect();
    let get_arms = base.iter().map(|p| {
        let f = format_ident!("{}", p.name);
        let s = &p.name;
        quote!(#s => ::core::option::Option::Some(self.#f),)
    });
    let set_arms = base.iter().map(|p| {
        let f = format_ident!("{}", p.name);
        let s = &p.name;
        let bound = bound_tokens(model, p);
        quote!(#s => {
            ::model_spec::runtime::check_bounded(#s, value, #bound)?;
            self.#f = value;
            ::core::result::Result::Ok(())
        })
    });
    let checks = base.iter().map(|p| {
        let f = format_ident!("{}", p.name);
        let s = &p.name;
        let bound = bound_tokens(model, p);
        quote!(::model_spec::runtime::check_bounded(#s, self.#f, #bound)?;)
    });
    let field_idents: Vec<_> = base.iter().map(|p| format_ident!("{}", p.name)).collect();
    let mut params_doc = format!("Parameters of [`{ident}`], with the spec's defaults.");
    if !derived.is_empty() {
        params_doc.push_str("\n\nDerived parameters (computed by the model, never set):");
        for d in derived {
            let def = d
                .derived
                .as_ref()
                .map(|e| e.to_text(&|s| sys.sym_name(s)))
                .unwrap_or_default();
            params_doc.push_str(&format!("\n- `{} = {}`", d.name, def));
            if let Some(desc) = &d.description {
                params_doc.push_str(&format!(": {desc}"));
            }
        }
    }

    // ---- construction: derived parameters, checks
    // The success path tests everything with one branch per stage (`&` of all conditions);
    // only a failure runs the checks one by one, in declaration order, to name the culprit.
    let base_ok = base.iter().map(|p| {
        let f = format_ident!("{}", p.name);
        match bound_of(model, p) {
            Bound::Positive => quote!(& #f.is_finite() & (#f > 0.0)),
            Bound::NonNegative => quote!(& #f.is_finite() & (#f >= 0.0)),
            Bound::Any => quote!(& #f.is_finite()),
        }
    });
    let derived_lets = derived.iter().map(|d| {
        let f = format_ident!("{}", d.name);
        let e = code(d.derived.as_ref().expect("derived"), &|s| names.local(s));
        quote!(let #f: f64 = #e;)
    });
    let derived_ok = derived.iter().map(|d| {
        let f = format_ident!("{}", d.name);
        quote!(& #f.is_finite())
    });
    let derived_checks = derived.iter().map(|d| {
        let f = format_ident!("{}", d.name);
        let s = &d.name;
        quote!(::model_spec::runtime::check_value(#s, #f, false)?;)
    });
    let derived_idents: Vec<_> = derived
        .iter()
        .map(|p| format_ident!("{}", p.name))
        .collect();
    let nd = derived.len();
    let mut pre = Precomputed::default();
    let det_idx: Vec<usize> = red.determinants.iter().map(|d| pre.add(&d.det)).collect();

    let state_names: Vec<&str> = red.states.iter().map(|s| s.name.as_str()).collect();
    let mut consts = Consts {
        list: Vec::new(),
        index: BTreeMap::new(),
    };
    let linear = red.linear.as_ref();

    // ---- rhs, state matrix, jacobian
    // Statements in `new` after the checks, given the values of the precomputed expressions.
    // (`constant[k]`: value `k` is a literal.)
    type Deferred = Box<dyn Fn(&[TokenStream], &[bool]) -> TokenStream>;
    let mut new_extra: Vec<Deferred> = Vec::new();
    let mut struct_fields = Vec::new();
    let mut init_fields = Vec::new();
    let rhs_body;
    let jacobian_body;
    let mut linear_items = quote!();
    if let Some(lin) = linear {
        let mut entries = Vec::new();
        let mut rows_code = Vec::new();
        let mut unrolled = 0usize;
        for (i, row) in lin.rows.iter().enumerate() {
            let mut terms = Vec::new();
            match row {
                Some(r) => {
                    for (j, e) in r.iter().enumerate() {
                        if e.is_zero() {
                            continue;
                        }
                        unrolled += 1;
                        match e.as_const() {
                            Some(c) if c.is_one() => terms.push(quote!(x[#j])),
                            Some(c) if c == Coef::int(-1) => terms.push(quote!(-x[#j])),
                            _ => terms.push(quote!(self.a[(#i, #j)] * x[#j])),
                        }
                        entries.push((i, j, pre.add(e)));
                    }
                }
                None => {
                    unrolled += n;
                    for j in 0..n {
                        terms.push(quote!(self.a[(#i, #j)] * x[#j]));
                    }
                }
            }
            let sum = if terms.is_empty() {
                quote!(0.0)
            } else {
                quote!(#(#terms)+*)
            };
            rows_code.push(quote!(dx[#i] = #sum;));
        }
        struct Block {
            m: usize,
            jm: Vec<usize>,
            rm: Vec<usize>,
            what: String,
            states: Vec<usize>,
        }
        let blocks: Vec<Block> = red
            .numeric
            .iter()
            .zip(&lin.block_jacobians)
            .map(|(b, jr)| Block {
                m: b.states.len(),
                jm: b.matrix.iter().flatten().map(|e| pre.add(e)).collect(),
                rm: jr.iter().flatten().map(|e| pre.add(e)).collect(),
                what: b.coords.join(", "),
                states: b.states.clone(),
            })
            .collect();
        new_extra.push(Box::new(move |v: &[TokenStream], constant: &[bool]| {
            let sets = entries.iter().map(|&(i, j, k)| {
                let x = &v[k];
                quote!(__a[(#i, #j)] = #x;)
            });
            let block_code = blocks.iter().map(|b| {
                let Block { m, what, .. } = b;
                let jm = b.jm.iter().map(|&k| &v[k]);
                let rm = b.rm.iter().map(|&k| &v[k]);
                let rows = b
                    .states
                    .iter()
                    .enumerate()
                    .map(|(k, s)| quote!(__a.set_row(#s, &__z.row(#k));));
                quote!({
                    let __jm = ::nalgebra::SMatrix::<f64, #m, #m>::from_row_slice(&[#(#jm),*]);
                    let __rm = ::nalgebra::SMatrix::<f64, #m, #n>::from_row_slice(&[#(#rm),*]);
                    let __z = __jm.lu().solve(&__rm).ok_or_else(|| ::model_spec::runtime::ParamError::Singular { what: #what.to_string() })?;
                    #(#rows)*
                })
            });
            // Finiteness of every computed entry (constant entries are finite literals),
            // tested on the values themselves; rows of numeric blocks on the matrix.
            let entries_ok = entries
                .iter()
                .filter(|&&(_, _, k)| !constant[k])
                .map(|&(_, _, k)| {
                    let x = &v[k];
                    quote!(& #x.is_finite())
                });
            let blocks_ok = (!blocks.is_empty()).then(|| {
                quote!(& __a.as_slice().iter().fold(true, |__ok, __x| __ok & __x.is_finite()))
            });
            quote!(
                let mut __a = ::nalgebra::SMatrix::<f64, #n, #n>::zeros();
                #(#sets)*
                #(#block_code)*
                if !(true #(#entries_ok)* #blocks_ok) {
                    for __i in 0..#n {
                        for __j in 0..#n {
                            if !__a[(__i, __j)].is_finite() {
                                return ::core::result::Result::Err(::model_spec::runtime::ParamError::NonFinite {
                                    name: ::std::format!("A[{}, {}]", Self::STATE_NAMES[__i], Self::STATE_NAMES[__j]),
                                    value: __a[(__i, __j)],
                                });
                            }
                        }
                    }
                }
            )
        }));
        struct_fields.push(quote!(a: ::nalgebra::SMatrix<f64, #n, #n>,));
        init_fields.push(quote!(a: __a,));
        rhs_body = if unrolled <= UNROLL_MAX {
            quote!(#(#rows_code)*)
        } else {
            quote!(dx.gemv(1.0, &self.a, x, 0.0);)
        };
        jacobian_body = quote!(self.a);
        let derivative = derivative_items(red);
        linear_items = quote!(
            /// The state matrix A of x′ = A x (precomputed at construction).
            pub fn state_matrix(&self) -> ::nalgebra::SMatrix<f64, #n, #n> {
                self.a
            }

            #derivative
        );
    } else {
        let mut stmts = Vec::new();
        for (i, r) in red.rates.iter().enumerate() {
            if let Some(e) = r {
                let c = consts.split(e, &names);
                stmts.push(quote!(dx[#i] = #c;));
            }
        }
        for (bi, b) in red.numeric.iter().enumerate() {
            let m = b.states.len();
            let rs: Vec<_> = b.rhs.iter().map(|e| consts.split(e, &names)).collect();
            let what = b.coords.join(", ");
            let sets = b
                .states
                .iter()
                .enumerate()
                .map(|(k, s)| quote!(dx[#s] = z[#k];));
            if b.constant {
                let f = format_ident!("jinv{}", bi);
                let local = format_ident!("__jinv{}", bi);
                let jm: Vec<usize> = b.matrix.iter().flatten().map(|e| pre.add(e)).collect();
                let (what, local_in) = (what.clone(), local.clone());
                new_extra.push(Box::new(move |v: &[TokenStream], _: &[bool]| {
                    let jm = jm.iter().map(|&k| &v[k]);
                    quote!(
                        let #local_in = ::nalgebra::SMatrix::<f64, #m, #m>::from_row_slice(&[#(#jm),*])
                            .try_inverse()
                            .ok_or_else(|| ::model_spec::runtime::ParamError::Singular { what: #what.to_string() })?;
                    )
                }));
                struct_fields.push(quote!(#f: ::nalgebra::SMatrix<f64, #m, #m>,));
                init_fields.push(quote!(#f: #local,));
                stmts.push(quote!({
                    let r = ::nalgebra::SVector::<f64, #m>::from_column_slice(&[#(#rs),*]);
                    let z = self.#f * r;
                    #(#sets)*
                }));
            } else {
                let jm: Vec<_> = b
                    .matrix
                    .iter()
                    .flatten()
                    .map(|e| consts.split(e, &names))
                    .collect();
                stmts.push(quote!({
                    let r = ::nalgebra::SVector::<f64, #m>::from_column_slice(&[#(#rs),*]);
                    let jm = ::nalgebra::SMatrix::<f64, #m, #m>::from_row_slice(&[#(#jm),*]);
                    // A mass matrix singular at this state gives NaN rates (documented).
                    let z = jm.lu().solve(&r).unwrap_or_else(|| ::nalgebra::SVector::<f64, #m>::repeat(f64::NAN));
                    #(#sets)*
                }));
            }
        }
        rhs_body = quote!(#(#stmts)*);
        // The exact ∂f/∂x and ∂f/∂p, each one straight-line program (model_spec::jacobian).
        jacobian_body = rate_derivative_body(red, &red.state_jacobian(), n, &names);
        let nb = sys.n_base;
        let dp = rate_derivative_body(red, &red.param_jacobian(), nb, &names);
        linear_items = quote!(
            /// The exact parameter Jacobian ∂f/∂p at (t, x): one column per base parameter,
            /// in the order of the parameter struct's `PARAM_NAMES` (derived parameters
            /// followed through their definitions).
            #[allow(non_snake_case, unused_variables, unused_parens, unused_mut, clippy::all)]
            pub fn param_jacobian(&self, t: f64, x: &::nalgebra::SVector<f64, #n>) -> ::nalgebra::SMatrix<f64, #n, #nb> {
                #dp
            }
        );
    }
    let nk = consts.list.len();
    let k_idx: Vec<usize> = consts.list.iter().map(|e| pre.add(e)).collect();
    // Every parameter-only value of `new`, with shared work done once (model_spec::cse).
    let prog = Program::compile(&pre.exprs);
    let (pre_lets, vals) = render(&prog, &|s| match s {
        Sym::Param(i) => {
            let f = format_ident!("{}", sys.params[*i as usize].name);
            quote!(#f)
        }
        _ => quote!(f64::NAN),
    });
    let k_values = k_idx.iter().map(|&k| &vals[k]);
    let det_ok = det_idx.iter().map(|&k| {
        let d = &vals[k];
        quote!(& (#d != 0.0) & #d.is_finite())
    });
    let det_checks = red.determinants.iter().zip(&det_idx).map(|(d, &k)| {
        let v = &vals[k];
        let what = d.coords.join(", ");
        quote!(
            if !(#v != 0.0 && #v.is_finite()) {
                return ::core::result::Result::Err(::model_spec::runtime::ParamError::Singular { what: #what.to_string() });
            }
        )
    });
    let constant: Vec<bool> = prog
        .outputs
        .iter()
        .map(|o| matches!(o, Operand::Const(_)))
        .collect();
    let new_extra: Vec<TokenStream> = new_extra.iter().map(|f| f(&vals, &constant)).collect();
    let kinetic = code(&red.kinetic, &|s| names.runtime(s));
    let potential = code(&red.potential, &|s| names.runtime(s));
    let initial = red.initial.iter().map(|v| lit(*v));
    let set_initial_arms = state_names
        .iter()
        .enumerate()
        .map(|(i, s)| quote!(#s => { x[#i] = value; ::core::result::Result::Ok(()) }));
    let equations = red.describe();

    let kinds: Vec<String> = red
        .states
        .iter()
        .map(|s| {
            let what = match s.kind {
                StateKind::Position => "position",
                StateKind::Velocity => "velocity",
                StateKind::FirstOrder => "first-order state",
            };
            format!("`{}` ({what})", s.name)
        })
        .collect();
    let model_doc = format!(
        "\n\nGenerated by `model!`: {n} states, {}. Build with [`{ident}::new`] from [`{params_ident}`]; \
         the derived equations are in [`{ident}::equations`].{}",
        kinds.join(", "),
        if linear.is_some() {
            " The model is linear: x′ = A x."
        } else {
            ""
        }
    );

    let trait_linear = if linear.is_some() {
        quote!(
            impl ::solver::LinearModel<#n> for #ident {
                fn state_matrix(&self) -> ::nalgebra::SMatrix<f64, #n, #n> {
                    self.a
                }
            }
        )
    } else {
        quote!()
    };

    quote! {
        #[doc = #params_doc]
        #[allow(non_snake_case)]
        #[derive(Debug, Clone, Copy, PartialEq)]
        #vis struct #params_ident {
            #(#fields)*
        }

        impl ::core::default::Default for #params_ident {
            fn default() -> Self {
                Self { #(#defaults)* }
            }
        }

        impl #params_ident {
            /// The parameter names, in declaration order.
            pub const PARAM_NAMES: &'static [&'static str] = &[#(#pnames),*];

            /// The value of the parameter `name`, if there is one.
            pub fn get(&self, name: &str) -> ::core::option::Option<f64> {
                match name {
                    #(#get_arms)*
                    _ => ::core::option::Option::None,
                }
            }

            /// Sets the parameter `name`; rejects unknown names (suggesting near ones),
            /// non-finite values and values violating a positivity constraint.
            pub fn set(&mut self, name: &str, value: f64) -> ::core::result::Result<(), ::model_spec::runtime::ParamError> {
                match name {
                    #(#set_arms)*
                    _ => ::core::result::Result::Err(::model_spec::runtime::unknown_param(name, Self::PARAM_NAMES)),
                }
            }

            /// Checks every value: finite, and positive or nonnegative where declared so.
            pub fn validate(&self) -> ::core::result::Result<(), ::model_spec::runtime::ParamError> {
                #(#checks)*
                ::core::result::Result::Ok(())
            }
        }

        #(#attrs)*
        #[doc = #model_doc]
        #[derive(Debug, Clone)]
        #vis struct #ident {
            params: #params_ident,
            derived: [f64; #nd],
            k: [f64; #nk],
            #(#struct_fields)*
        }

        impl #ident {
            /// The number of states.
            pub const N_STATES: usize = #n;
            /// The state names, in state-vector order.
            pub const STATE_NAMES: &'static [&'static str] = &[#(#state_names),*];

            /// Builds the model: validates the parameters and precomputes every
            /// parameter-only quantity (derived parameters, coefficients, inverses).
            #[allow(non_snake_case, unused_variables, unused_parens, clippy::all)]
            pub fn new(__params: #params_ident) -> ::core::result::Result<Self, ::model_spec::runtime::ParamError> {
                let #params_ident { #(#field_idents),* } = __params;
                if !(true #(#base_ok)*) {
                    __params.validate()?;
                }
                #(#derived_lets)*
                #(#pre_lets)*
                if !(true #(#derived_ok)* #(#det_ok)*) {
                    #(#derived_checks)*
                    #(#det_checks)*
                }
                let __derived: [f64; #nd] = [#(#derived_idents),*];
                #(#new_extra)*
                let __k: [f64; #nk] = [#(#k_values),*];
                if !__k.as_slice().iter().fold(true, |__ok, __x| __ok & __x.is_finite()) {
                    for (__i, __value) in __k.iter().enumerate() {
                        if !__value.is_finite() {
                            return ::core::result::Result::Err(::model_spec::runtime::ParamError::NonFinite {
                                name: ::std::format!("precomputed coefficient {}", __i),
                                value: *__value,
                            });
                        }
                    }
                }
                ::core::result::Result::Ok(Self { params: __params, derived: __derived, k: __k, #(#init_fields)* })
            }

            /// The parameters the model was built with.
            pub fn params(&self) -> &#params_ident {
                &self.params
            }

            /// The spec's initial state (unlisted states are zero).
            pub fn initial_state(&self) -> ::nalgebra::SVector<f64, #n> {
                ::nalgebra::SVector::<f64, #n>::from_column_slice(&[#(#initial),*])
            }

            /// Sets state `name` of `x`; rejects unknown names and non-finite values.
            pub fn set_initial(x: &mut ::nalgebra::SVector<f64, #n>, name: &str, value: f64) -> ::core::result::Result<(), ::model_spec::runtime::ParamError> {
                ::model_spec::runtime::check_value(name, value, false)?;
                match name {
                    #(#set_initial_arms)*
                    _ => ::core::result::Result::Err(::model_spec::runtime::unknown_state(name, Self::STATE_NAMES)),
                }
            }

            /// The right-hand side x′ = f(t, x), written into `dx`.
            #[inline]
            #[allow(unused_variables, clippy::all)]
            pub fn rhs(&self, t: f64, x: &::nalgebra::SVector<f64, #n>, dx: &mut ::nalgebra::SVector<f64, #n>) {
                #rhs_body
            }

            /// The Jacobian ∂f/∂x: exact (symbolic, from the spec); A for a linear model.
            #[allow(non_snake_case, unused_variables, unused_parens, unused_mut, clippy::all)]
            pub fn jacobian(&self, t: f64, x: &::nalgebra::SVector<f64, #n>) -> ::nalgebra::SMatrix<f64, #n, #n> {
                #jacobian_body
            }

            #linear_items

            /// The derivation: energies, Lagrange's equations and the first-order form.
            pub fn equations() -> &'static str {
                #equations
            }

            /// The kinetic energy T at state `x`.
            #[allow(unused_variables, clippy::all)]
            pub fn kinetic_energy(&self, x: &::nalgebra::SVector<f64, #n>) -> f64 {
                let t = 0.0f64;
                #kinetic
            }

            /// The potential energy V at state `x`.
            #[allow(unused_variables, clippy::all)]
            pub fn potential_energy(&self, x: &::nalgebra::SVector<f64, #n>) -> f64 {
                let t = 0.0f64;
                #potential
            }
        }

        impl ::solver::OdeModel<#n> for #ident {
            #[inline]
            fn rhs(&self, t: f64, x: &::nalgebra::SVector<f64, #n>, dx: &mut ::nalgebra::SVector<f64, #n>) {
                #ident::rhs(self, t, x, dx)
            }
            fn jacobian(&self, t: f64, x: &::nalgebra::SVector<f64, #n>) -> ::nalgebra::SMatrix<f64, #n, #n> {
                #ident::jacobian(self, t, x)
            }
        }

        #trait_linear

        impl ::solver::StateNames for #ident {
            fn state_names(&self) -> &'static [&'static str] {
                Self::STATE_NAMES
            }
        }
    }
}

/// The body of a function returning the evaluated [`RateDerivative`] `d` (n × `cols`) at
/// (t, x): its symbolic rows as one straight-line program (shared subexpressions once,
/// `model_spec::cse`); rows of a numeric block J z = r as J⁻¹ (∂r/∂v − (∂J/∂v) z), with z the
/// block's rates from `rhs` (the precomputed inverse when J is parameter-only). A block
/// singular at the state gives NaN rows, as `rhs` gives NaN rates.
fn rate_derivative_body(
    red: &Reduced,
    d: &RateDerivative,
    cols: usize,
    names: &Names,
) -> TokenStream {
    let n = red.states.len();
    let mut exprs: Vec<Expr> = Vec::new();
    let mut push = |e: &Expr| {
        exprs.push(e.clone());
        exprs.len() - 1
    };
    let mut entries = Vec::new();
    for (i, row) in d.rows.iter().enumerate() {
        for (j, e) in row.iter().flatten().enumerate() {
            if !e.is_zero() {
                entries.push((i, j, push(e)));
            }
        }
    }
    struct BlockIdx {
        jm: Vec<usize>,
        dr: Vec<(usize, usize, usize)>,
        dj: Vec<(usize, usize, usize, usize)>,
    }
    let mut blocks = Vec::new();
    for (b, bd) in red.numeric.iter().zip(&d.blocks) {
        let jm = if b.constant {
            Vec::new()
        } else {
            b.matrix.iter().flatten().map(&mut push).collect()
        };
        let mut dr = Vec::new();
        for (i, row) in bd.rhs.iter().enumerate() {
            for (j, e) in row.iter().enumerate() {
                if !e.is_zero() {
                    dr.push((i, j, push(e)));
                }
            }
        }
        let dj = bd
            .matrix
            .iter()
            .map(|(v, i, k, e)| (*v, *i, *k, push(e)))
            .collect();
        blocks.push(BlockIdx { jm, dr, dj });
    }
    let prog = Program::compile(&exprs);
    let (lets, vals) = render(&prog, &|s| {
        names
            .runtime(s)
            .parse::<TokenStream>()
            .expect("symbol names are valid Rust")
    });
    let sets = entries.iter().map(|&(i, j, k)| {
        let v = &vals[k];
        quote!(__d[(#i, #j)] = #v;)
    });
    let rates = (!blocks.is_empty()).then(|| {
        quote!(
            let mut __f = ::nalgebra::SVector::<f64, #n>::zeros();
            self.rhs(t, x, &mut __f);
        )
    });
    let block_code = red.numeric.iter().zip(&blocks).enumerate().map(|(bi, (b, ix))| {
        let m = b.states.len();
        let c_sets = ix.dr.iter().map(|&(i, j, k)| {
            let v = &vals[k];
            quote!(__c[(#i, #j)] = #v;)
        });
        let c_minus = ix.dj.iter().map(|&(v, i, k, e)| {
            let dj = &vals[e];
            let s = b.states[k];
            quote!(__c[(#i, #v)] -= #dj * __f[#s];)
        });
        let solve = if b.constant {
            let f = format_ident!("jinv{}", bi);
            quote!(let __y = self.#f * __c;)
        } else {
            let jm = ix.jm.iter().map(|&k| &vals[k]);
            quote!(
                let __jm = ::nalgebra::SMatrix::<f64, #m, #m>::from_row_slice(&[#(#jm),*]);
                let __y = __jm.lu().solve(&__c).unwrap_or_else(|| ::nalgebra::SMatrix::<f64, #m, #cols>::repeat(f64::NAN));
            )
        };
        let rows = b
            .states
            .iter()
            .enumerate()
            .map(|(k, s)| quote!(__d.set_row(#s, &__y.row(#k));));
        quote!({
            let mut __c = ::nalgebra::SMatrix::<f64, #m, #cols>::zeros();
            #(#c_sets)*
            #(#c_minus)*
            #solve
            #(#rows)*
        })
    });
    quote!(
        let _ = (t, x);
        let mut __d = ::nalgebra::SMatrix::<f64, #n, #cols>::zeros();
        #(#lets)*
        #(#sets)*
        #rates
        #(#block_code)*
        __d
    )
}

/// The sign constraint of a base parameter, read from the spec (the resolved parameter
/// carries only `positive`).
fn bound_of(m: &Model, p: &model_spec::lagrange::ParamInfo) -> Bound {
    m.spec
        .params
        .iter()
        .find(|q| q.name == p.name)
        .map_or(Bound::Any, |q| q.bound())
}

fn bound_tokens(m: &Model, p: &model_spec::lagrange::ParamInfo) -> TokenStream {
    match bound_of(m, p) {
        Bound::Any => quote!(::model_spec::runtime::Bound::Any),
        Bound::Positive => quote!(::model_spec::runtime::Bound::Positive),
        Bound::NonNegative => quote!(::model_spec::runtime::Bound::NonNegative),
    }
}

/// `state_matrix_derivative(param)`: ∂A/∂p for each base parameter, from the symbolic
/// derivative of A ([`Reduced::state_matrix_derivative`]) as one straight-line program per
/// parameter (shared subexpressions once, `model_spec::cse`), evaluated on call from the
/// model's parameters and derived values. Rows of numeric blocks: ∂Z = J⁻¹(∂R − ∂J Z).
fn derivative_items(red: &Reduced) -> TokenStream {
    let sys = &red.system;
    let n = red.states.len();
    let leaf = |s: &Sym| match s {
        Sym::Param(i) if (*i as usize) < sys.n_base => {
            let f = format_ident!("{}", sys.params[*i as usize].name);
            quote!(self.params.#f)
        }
        Sym::Param(i) => {
            let k = *i as usize - sys.n_base;
            quote!(self.derived[#k])
        }
        // A's coefficients are taken at t = 0, as in `new`; they hold no state.
        Sym::Time => quote!(0.0f64),
        Sym::Coord(..) => quote!(f64::NAN),
    };
    let nb = sys.n_base;
    let mut arms = Vec::new();
    for param in 0..sys.n_base {
        let Some(d) = red.state_matrix_derivative(param) else {
            continue;
        };
        let mut exprs = Vec::new();
        let mut entries = Vec::new();
        for (i, row) in d.rows.iter().enumerate() {
            for (j, e) in row.iter().flatten().enumerate() {
                if !e.is_zero() {
                    entries.push((i, j, exprs.len()));
                    exprs.push(e.clone());
                }
            }
        }
        // Per numeric block: indices of J, ∂J, R, ∂R in `exprs` (row-major).
        let lin = red
            .linear
            .as_ref()
            .expect("derivatives exist only for linear models");
        let mut blocks = Vec::new();
        for ((b, jr), (djm, drm)) in red.numeric.iter().zip(&lin.block_jacobians).zip(&d.blocks) {
            let mut add = |m: &[Vec<Expr>]| -> Vec<usize> {
                m.iter()
                    .flatten()
                    .map(|e| {
                        exprs.push(e.clone());
                        exprs.len() - 1
                    })
                    .collect()
            };
            let idx = [add(&b.matrix), add(djm), add(jr), add(drm)];
            blocks.push((b.states.clone(), idx));
        }
        if entries.is_empty() && blocks.is_empty() {
            continue;
        }
        let prog = Program::compile(&exprs);
        let (lets, vals) = render(&prog, &leaf);
        let sets = entries.iter().map(|&(i, j, k)| {
            let v = &vals[k];
            quote!(__d[(#i, #j)] = #v;)
        });
        let block_code = blocks.iter().map(|(states, idx)| {
            let m = states.len();
            let [jm, djm, rm, drm] = idx
                .clone()
                .map(|ix| ix.into_iter().map(|k| vals[k].clone()).collect::<Vec<_>>());
            let rows = states
                .iter()
                .enumerate()
                .map(|(k, s)| quote!(__d.set_row(#s, &__dz.row(#k));));
            quote!({
                let __jm = ::nalgebra::SMatrix::<f64, #m, #m>::from_row_slice(&[#(#jm),*]);
                let __djm = ::nalgebra::SMatrix::<f64, #m, #m>::from_row_slice(&[#(#djm),*]);
                let __rm = ::nalgebra::SMatrix::<f64, #m, #n>::from_row_slice(&[#(#rm),*]);
                let __drm = ::nalgebra::SMatrix::<f64, #m, #n>::from_row_slice(&[#(#drm),*]);
                let __lu = __jm.lu();
                let __z = __lu.solve(&__rm)?;
                let __dz = __lu.solve(&(__drm - __djm * __z))?;
                #(#rows)*
            })
        });
        arms.push(quote!(#param => {
            #(#lets)*
            #(#sets)*
            #(#block_code)*
        }));
    }
    quote!(
        /// ∂A/∂p at the current parameters for the base parameter `param` (its index in
        /// the parameter struct's `PARAM_NAMES`), derived symbolically from A; `None` if
        /// `param` is out of range or a numeric mass-matrix block is singular.
        #[allow(non_snake_case, unused_variables, unused_parens, unused_mut, clippy::all)]
        pub fn state_matrix_derivative(&self, param: usize) -> ::core::option::Option<::nalgebra::SMatrix<f64, #n, #n>> {
            let mut __d = ::nalgebra::SMatrix::<f64, #n, #n>::zeros();
            match param {
                #(#arms)*
                __p if __p < #nb => {}
                _ => return ::core::option::Option::None,
            }
            ::core::option::Option::Some(__d)
        }
    )
}
