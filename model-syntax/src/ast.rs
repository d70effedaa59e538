//! The parser: tokens of the spec language into a [`model_spec::Spec`] plus the Rust-side
//! items (attributes, visibility, name) and the span of every item the spec's origins refer
//! to. The same code reads the `model!` macro's input and a spec file's text (tokenised by
//! proc-macro2 outside a macro), so both see one grammar and the same messages.

use model_spec::network::{Device, Network, Terminal};
use model_spec::spec::{
    BinOp, Coordinate, DerivedParam, Element, ElementKind, Func, Initial, Origin, Param, Spec,
    SpecExpr, Tyre,
};
use model_spec::spec_expr::MAX_EXPR_DEPTH;
use proc_macro2::{Span, TokenStream, TokenTree};
use syn::parse::{ParseStream, Parser};
use syn::{
    Attribute, Ident, LitFloat, LitInt, LitStr, Token, Visibility, braced, bracketed, parenthesized,
};

mod kw {
    syn::custom_keyword!(params);
    syn::custom_keyword!(coordinates);
    syn::custom_keyword!(initial);
    syn::custom_keyword!(positive);
    syn::custom_keyword!(nonnegative);
    syn::custom_keyword!(on);
    syn::custom_keyword!(at);
    syn::custom_keyword!(couples);
    syn::custom_keyword!(with);
    syn::custom_keyword!(to);
    syn::custom_keyword!(ground);
    syn::custom_keyword!(node);
    syn::custom_keyword!(include);
}

/// The element keywords, for the "unknown element" message.
pub const ELEMENTS: &[&str] = &[
    "mass",
    "inertia",
    "coupling",
    "spring",
    "damper",
    "inerter",
    "gyroscopic",
    "modal",
    "force",
    "tyre",
    "network",
    "rate",
];

/// A parsed spec: `model!`'s input, or a spec file.
pub struct Model {
    /// Outer attributes of the model struct (its doc comments).
    pub attrs: Vec<Attribute>,
    /// Its visibility.
    pub vis: Visibility,
    /// Its name.
    pub ident: Ident,
    /// The spec.
    pub spec: Spec,
    /// `spans[origin.0]` is where the item with that origin was written.
    pub spans: Vec<Span>,
}

struct Cx {
    spans: Vec<Span>,
    /// The keyword of every spring, damper and inerter of a device, in the order written.
    elements: Vec<Span>,
    /// Unary minus signs open around the current token (bounded by [`MAX_EXPR_DEPTH`]).
    nesting: usize,
}

/// The depth guard of the expression parser: a tree or a chain of unary minus signs deeper
/// than [`MAX_EXPR_DEPTH`] is refused at `span` (recursive walks of deeper trees could
/// overflow the stack).
fn too_deep(span: Span) -> syn::Error {
    syn::Error::new(
        span,
        format!("expression nested deeper than {MAX_EXPR_DEPTH} levels"),
    )
}

impl Cx {
    fn origin(&mut self, span: Span) -> Origin {
        self.spans.push(span);
        Origin(self.spans.len() as u32 - 1)
    }
}

/// Parses the tokens of a spec (the `model!` input, i.e. the part inside its braces).
pub fn parse(tokens: TokenStream) -> syn::Result<Model> {
    let mut cx = Cx {
        spans: Vec::new(),
        elements: Vec::new(),
        nesting: 0,
    };
    let (attrs, vis, ident, spec) =
        (|input: ParseStream| parse_model(input, &mut cx)).parse2(tokens)?;
    Ok(Model {
        attrs,
        vis,
        ident,
        spec,
        spans: cx.spans,
    })
}

/// A `model!` input: a spec written out, or an `include` of a spec file with slots
/// ([`crate::include`]).
pub enum Input {
    /// The spec itself.
    Spec(Model),
    /// `include "FILE" { .. }` after the struct line.
    Include(crate::include::Include),
}

/// Parses a `model!` input: the struct line, then either the spec's items or one `include`.
pub fn parse_input(tokens: TokenStream) -> syn::Result<Input> {
    let include = (|input: ParseStream| {
        let attrs = input.call(Attribute::parse_outer)?;
        let vis: Visibility = input.parse()?;
        input.parse::<Token![struct]>()?;
        let ident: Ident = input.parse()?;
        input.parse::<Token![;]>()?;
        if input.peek(kw::include) && input.peek2(LitStr) {
            let inc = crate::include::parse_include(input, attrs, vis, ident);
            // The include's own error, not the spec parser's "unknown element `include`".
            input.parse::<TokenStream>()?;
            Ok(Some(inc))
        } else {
            input.parse::<TokenStream>()?;
            Ok(None)
        }
    })
    .parse2(tokens.clone());
    match include {
        Ok(Some(inc)) => inc.map(Input::Include),
        // Not an include (or a broken struct line): the spec parser gives the message.
        _ => parse(tokens).map(Input::Spec),
    }
}

fn parse_model(
    input: ParseStream,
    cx: &mut Cx,
) -> syn::Result<(Vec<Attribute>, Visibility, Ident, Spec)> {
    let attrs = input.call(Attribute::parse_outer)?;
    let vis: Visibility = input.parse()?;
    input.parse::<Token![struct]>()?;
    let ident: Ident = input.parse()?;
    input.parse::<Token![;]>()?;
    let mut spec = Spec::new(&ident.to_string());
    spec.origin = cx.origin(ident.span());
    while !input.is_empty() {
        if input.peek(kw::params) {
            input.parse::<kw::params>()?;
            let content;
            braced!(content in input);
            while !content.is_empty() {
                parse_param(&content, cx, &mut spec)?;
                if content.is_empty() {
                    break;
                }
                content.parse::<Token![,]>()?;
            }
        } else if input.peek(kw::coordinates) {
            input.parse::<kw::coordinates>()?;
            let content;
            braced!(content in input);
            while !content.is_empty() {
                let attrs = content.call(Attribute::parse_outer)?;
                let name: Ident = content.parse()?;
                let description = if content.peek(LitStr) {
                    Some(content.parse::<LitStr>()?.value())
                } else {
                    doc_text(&attrs)
                };
                spec.coords.push(Coordinate {
                    name: name.to_string(),
                    description,
                    origin: cx.origin(name.span()),
                });
                if content.is_empty() {
                    break;
                }
                content.parse::<Token![,]>()?;
            }
        } else if input.peek(kw::initial) {
            input.parse::<kw::initial>()?;
            let content;
            braced!(content in input);
            while !content.is_empty() {
                let name: Ident = content.parse()?;
                content.parse::<Token![=]>()?;
                let value = parse_number(&content, "an initial value", Some(&name))?;
                spec.initial.push(Initial {
                    state: name.to_string(),
                    value,
                    origin: cx.origin(name.span()),
                });
                if content.is_empty() {
                    break;
                }
                content.parse::<Token![,]>()?;
            }
        } else {
            let el = parse_element(input, cx)?;
            spec.elements.push(el);
        }
    }
    Ok((attrs, vis, ident, spec))
}

fn doc_text(attrs: &[Attribute]) -> Option<String> {
    let mut lines = Vec::new();
    for a in attrs {
        if a.path().is_ident("doc")
            && let syn::Meta::NameValue(nv) = &a.meta
            && let syn::Expr::Lit(syn::ExprLit {
                lit: syn::Lit::Str(s),
                ..
            }) = &nv.value
        {
            lines.push(s.value().trim().to_string());
        }
    }
    if lines.is_empty() {
        None
    } else {
        Some(lines.join(" "))
    }
}

/// A number literal, optionally negated: decimal, without a type suffix (`7400u8`) or a
/// radix prefix (`0x10`), and finite as an f64 (`1e400` is not); `what` and the item it
/// belongs to, `owner`, name it in errors.
fn parse_number(input: ParseStream, what: &str, owner: Option<&Ident>) -> syn::Result<f64> {
    let neg = input.peek(Token![-]);
    if neg {
        input.parse::<Token![-]>()?;
    }
    let (v, span, text, suffix) = if input.peek(LitFloat) {
        let lit = input.parse::<LitFloat>()?;
        let v = lit.base10_parse::<f64>()?;
        (v, lit.span(), lit.to_string(), lit.suffix().to_string())
    } else if input.peek(LitInt) {
        let lit = input.parse::<LitInt>()?;
        let v = lit.base10_parse::<f64>()?;
        (v, lit.span(), lit.to_string(), lit.suffix().to_string())
    } else {
        return Err(input.error(format!("expected a number ({what})")));
    };
    let what = match owner {
        Some(o) => format!("{what} `{o}`"),
        None => what.to_string(),
    };
    let radix = ["0x", "0o", "0b"]
        .iter()
        .any(|p| text.to_ascii_lowercase().starts_with(p));
    if !suffix.is_empty() || radix {
        return Err(syn::Error::new(
            span,
            format!(
                "`{text}` is not a plain decimal number ({what}); write it without a type suffix or radix prefix"
            ),
        ));
    }
    if !v.is_finite() {
        return Err(syn::Error::new(
            span,
            format!("`{text}` is not a finite number ({what})"),
        ));
    }
    Ok(if neg { -v } else { v })
}

fn parse_unit(input: ParseStream) -> syn::Result<Option<String>> {
    if !input.peek(syn::token::Bracket) {
        return Ok(None);
    }
    let content;
    bracketed!(content in input);
    let tokens: TokenStream = content.parse()?;
    let mut s = String::new();
    let mut glue = true;
    for t in tokens {
        match &t {
            TokenTree::Punct(p) => {
                s.push(p.as_char());
                glue = true;
            }
            other => {
                if !glue {
                    s.push(' ');
                }
                s.push_str(&other.to_string());
                glue = false;
            }
        }
    }
    Ok(Some(s))
}

fn parse_param(input: ParseStream, cx: &mut Cx, spec: &mut Spec) -> syn::Result<()> {
    let attrs = input.call(Attribute::parse_outer)?;
    let name: Ident = input.parse()?;
    let origin = cx.origin(name.span());
    let derived = input.peek(Token![:]) && input.peek2(Token![=]);
    let expr = if derived {
        input.parse::<Token![:]>()?;
        input.parse::<Token![=]>()?;
        Some(parse_expr(input, cx)?)
    } else {
        None
    };
    let mut default = None;
    if !derived {
        if !input.peek(Token![=]) {
            return Err(syn::Error::new(
                name.span(),
                format!(
                    "parameter `{name}` needs a default value: `{name} = <number>` (or `{name} := <expression>` for a derived parameter)"
                ),
            ));
        }
        input.parse::<Token![=]>()?;
        default = Some(parse_number(
            input,
            "the default value of a parameter",
            Some(&name),
        )?);
    }
    let unit = parse_unit(input)?;
    let mut bound: Option<(&str, Span)> = None;
    while input.peek(kw::positive) || input.peek(kw::nonnegative) {
        let (word, span) = if input.peek(kw::positive) {
            ("positive", input.parse::<kw::positive>()?.span)
        } else {
            ("nonnegative", input.parse::<kw::nonnegative>()?.span)
        };
        if let Some((first, _)) = bound {
            return Err(syn::Error::new(
                span,
                format!("parameter `{name}` is already declared `{first}`"),
            ));
        }
        bound = Some((word, span));
    }
    let positive = matches!(bound, Some(("positive", _)));
    let nonnegative = matches!(bound, Some(("nonnegative", _)));
    let description = if input.peek(LitStr) {
        Some(input.parse::<LitStr>()?.value())
    } else {
        doc_text(&attrs)
    };
    match expr {
        Some(expr) => {
            if let Some((word, _)) = bound {
                return Err(syn::Error::new(
                    name.span(),
                    format!("a derived parameter cannot carry `{word}`"),
                ));
            }
            spec.derived.push(DerivedParam {
                name: name.to_string(),
                expr,
                unit,
                description,
                origin,
            })
        }
        None => spec.params.push(Param {
            name: name.to_string(),
            default: default.expect("parsed above"),
            unit,
            description,
            positive,
            nonnegative,
            origin,
        }),
    }
    Ok(())
}

/// `sum := product (('+'|'-') product)*`, `product := unary (('*'|'/') unary)*`,
/// `unary := '-' unary | power`, `power := atom ('^' ['-'] int)?`,
/// `atom := number | name | f '(' sum (',' sum)* ')' | '(' sum ')'` (`f` a
/// [`Func`](model_spec::spec::Func) with its number of arguments, or `dot`/`ddot` of a name).
fn parse_expr(input: ParseStream, cx: &mut Cx) -> syn::Result<SpecExpr> {
    let mut e = parse_product(input, cx)?;
    let mut depth = e.depth();
    loop {
        let at = input.span();
        let op = if input.peek(Token![+]) {
            input.parse::<Token![+]>()?;
            BinOp::Add
        } else if input.peek(Token![-]) {
            input.parse::<Token![-]>()?;
            BinOp::Sub
        } else {
            return Ok(e);
        };
        let r = parse_product(input, cx)?;
        depth = 1 + depth.max(r.depth());
        if depth > MAX_EXPR_DEPTH {
            return Err(too_deep(at));
        }
        e = e.bin(op, r);
    }
}

fn parse_product(input: ParseStream, cx: &mut Cx) -> syn::Result<SpecExpr> {
    let mut e = parse_unary(input, cx)?;
    let mut depth = e.depth();
    loop {
        let at = input.span();
        let op = if input.peek(Token![*]) {
            input.parse::<Token![*]>()?;
            BinOp::Mul
        } else if input.peek(Token![/]) {
            input.parse::<Token![/]>()?;
            BinOp::Div
        } else {
            return Ok(e);
        };
        let r = parse_unary(input, cx)?;
        depth = 1 + depth.max(r.depth());
        if depth > MAX_EXPR_DEPTH {
            return Err(too_deep(at));
        }
        e = e.bin(op, r);
    }
}

fn parse_unary(input: ParseStream, cx: &mut Cx) -> syn::Result<SpecExpr> {
    if input.peek(Token![-]) {
        let at = input.span();
        input.parse::<Token![-]>()?;
        cx.nesting += 1;
        if cx.nesting > MAX_EXPR_DEPTH {
            return Err(too_deep(at));
        }
        let x = parse_unary(input, cx);
        cx.nesting -= 1;
        return Ok(SpecExpr::Neg(Box::new(x?)));
    }
    let base = parse_atom(input, cx)?;
    if input.peek(Token![^]) {
        input.parse::<Token![^]>()?;
        let neg = input.peek(Token![-]);
        if neg {
            input.parse::<Token![-]>()?;
        }
        if !input.peek(LitInt) {
            return Err(input.error("expected an integer exponent"));
        }
        let lit = input.parse::<LitInt>()?;
        let n: i32 = lit.base10_parse()?;
        if n.unsigned_abs() > model_spec::spec_expr::MAX_EXPONENT.unsigned_abs() {
            return Err(syn::Error::new(
                lit.span(),
                format!(
                    "exponent {n} beyond ±{}",
                    model_spec::spec_expr::MAX_EXPONENT
                ),
            ));
        }
        return Ok(SpecExpr::Pow(Box::new(base), if neg { -n } else { n }));
    }
    Ok(base)
}

fn parse_atom(input: ParseStream, cx: &mut Cx) -> syn::Result<SpecExpr> {
    if input.peek(syn::token::Paren) {
        let content;
        parenthesized!(content in input);
        let e = parse_expr(&content, cx)?;
        if !content.is_empty() {
            return Err(content.error("unexpected token in expression"));
        }
        return Ok(e);
    }
    if input.peek(LitFloat) || input.peek(LitInt) {
        return Ok(SpecExpr::Num(parse_number(input, "a number", None)?));
    }
    if input.peek(Ident) {
        let name: Ident = input.parse()?;
        let s = name.to_string();
        let func = Func::from_name(&s);
        let is_call = input.peek(syn::token::Paren);
        if is_call && let Some(f) = func {
            return parse_call(input, cx, f, &name);
        }
        if is_call && func.is_none() && s != "dot" && s != "ddot" {
            let known = Func::ALL.iter().map(|f| f.name()).chain(["dot", "ddot"]);
            let near = model_spec::suggest::suggest(&s, known.clone());
            let hint = if near.is_empty() {
                format!(
                    "; the functions are {}",
                    known.collect::<Vec<_>>().join(", ")
                )
            } else {
                model_spec::suggest::did_you_mean(&near)
            };
            return Err(syn::Error::new(
                name.span(),
                format!("unknown function `{s}`{hint}"),
            ));
        }
        if is_call && (s == "dot" || s == "ddot") {
            let content;
            parenthesized!(content in input);
            let q: Ident = content.parse()?;
            let order = if s == "dot" { 1 } else { 2 };
            return Ok(SpecExpr::Deriv(q.to_string(), order, cx.origin(q.span())));
        }
        return Ok(SpecExpr::Name(s, cx.origin(name.span())));
    }
    Err(input.error("expected a number, a name or `(`"))
}

/// `f(a, b, ..)` after the name `f`: its arguments, checked for number (an error at the
/// name) and, for `deadzone`, a literal negative width (an error at the width).
fn parse_call(input: ParseStream, cx: &mut Cx, f: Func, name: &Ident) -> syn::Result<SpecExpr> {
    let content;
    parenthesized!(content in input);
    let mut args = Vec::new();
    let mut spans = Vec::new();
    while !content.is_empty() {
        spans.push(content.span());
        args.push(parse_expr(&content, cx)?);
        if content.is_empty() {
            break;
        }
        content.parse::<Token![,]>()?;
    }
    if args.len() != f.arity() {
        let msg = model_spec::spec_expr::wrong_arity(f, args.len());
        return Err(syn::Error::new(name.span(), msg));
    }
    model_spec::spec_expr::call(f, args).map_err(|m| syn::Error::new(spans[1], m))
}

fn parse_element(input: ParseStream, cx: &mut Cx) -> syn::Result<Element> {
    let key: Ident = input.parse().map_err(|e| {
        syn::Error::new(
            e.span(),
            "expected `params`, `coordinates`, `initial` or an element",
        )
    })?;
    let origin = cx.origin(key.span());
    let k = key.to_string();
    let kind = match k.as_str() {
        "mass" | "inertia" | "spring" | "damper" | "inerter" => {
            let coef = parse_expr(input, cx)?;
            input.parse::<kw::on>()?;
            let on = parse_expr(input, cx)?;
            match k.as_str() {
                "mass" | "inertia" => ElementKind::Mass { m: coef, on },
                "spring" => ElementKind::Spring { k: coef, on },
                "damper" => ElementKind::Damper { c: coef, on },
                _ => ElementKind::Inerter { b: coef, on },
            }
        }
        "coupling" => {
            let m = parse_expr(input, cx)?;
            input.parse::<kw::on>()?;
            let a = parse_expr(input, cx)?;
            input.parse::<Token![,]>()?;
            let b = parse_expr(input, cx)?;
            ElementKind::Coupling { m, a, b }
        }
        "gyroscopic" => {
            let g = parse_expr(input, cx)?;
            input.parse::<kw::couples>()?;
            let a = parse_expr(input, cx)?;
            input.parse::<kw::with>()?;
            let w = parse_expr(input, cx)?;
            ElementKind::Gyroscopic { g, a, w }
        }
        "force" => {
            let value = parse_expr(input, cx)?;
            input.parse::<kw::on>()?;
            let q: Ident = input.parse()?;
            ElementKind::Force {
                value,
                coord: q.to_string(),
                coord_origin: cx.origin(q.span()),
            }
        }
        "modal" => {
            let q: Ident = input.parse()?;
            let coord_origin = cx.origin(q.span());
            let content;
            braced!(content in input);
            let (mut mass, mut omega, mut zeta) = (None, None, None);
            while !content.is_empty() {
                let field: Ident = content.parse()?;
                let slot = match field.to_string().as_str() {
                    "mass" => &mut mass,
                    "frequency" => &mut omega,
                    "damping" => &mut zeta,
                    _ => {
                        return Err(syn::Error::new(
                            field.span(),
                            "unknown modal field; expected `mass`, `frequency` or `damping`",
                        ));
                    }
                };
                if slot.is_some() {
                    return Err(syn::Error::new(
                        field.span(),
                        format!("`{field}` given twice"),
                    ));
                }
                *slot = Some(parse_expr(&content, cx)?);
                separator(&content)?;
            }
            let need = |x: Option<SpecExpr>, f: &str| {
                x.ok_or_else(|| {
                    syn::Error::new(q.span(), format!("modal coordinate `{q}` needs `{f}`"))
                })
            };
            ElementKind::Modal {
                coord: q.to_string(),
                coord_origin,
                mass: need(mass, "mass")?,
                omega: need(omega, "frequency")?,
                zeta: need(zeta, "damping")?,
            }
        }
        "tyre" => {
            let state: Ident = input.parse()?;
            let content;
            braced!(content in input);
            let mut t = Tyre {
                state: state.to_string(),
                count: None,
                relaxation: None,
                speed: None,
                half_contact: None,
                lateral: None,
                aligning: None,
                lateral_force: None,
                aligning_moment: None,
            };
            while !content.is_empty() {
                let field: Ident = content.parse()?;
                let dup = || syn::Error::new(field.span(), format!("`{field}` given twice"));
                match field.to_string().as_str() {
                    "count" | "relaxation" | "speed" | "half_contact" => {
                        let slot = match field.to_string().as_str() {
                            "count" => &mut t.count,
                            "relaxation" => &mut t.relaxation,
                            "speed" => &mut t.speed,
                            _ => &mut t.half_contact,
                        };
                        if slot.is_some() {
                            return Err(dup());
                        }
                        *slot = Some(parse_expr(&content, cx)?);
                    }
                    "lateral" => {
                        if t.lateral.is_some() {
                            return Err(dup());
                        }
                        let cf = parse_expr(&content, cx)?;
                        content.parse::<kw::at>()?;
                        t.lateral = Some((cf, parse_expr(&content, cx)?));
                    }
                    "aligning" => {
                        if t.aligning.is_some() {
                            return Err(dup());
                        }
                        let cm = parse_expr(&content, cx)?;
                        content.parse::<kw::on>()?;
                        t.aligning = Some((cm, parse_expr(&content, cx)?));
                    }
                    "lateral_force" | "aligning_moment" => {
                        let lateral = field == "lateral_force";
                        let (slot, other, link) = if lateral {
                            (&mut t.lateral_force, t.lateral.is_some(), "lateral")
                        } else {
                            (&mut t.aligning_moment, t.aligning.is_some(), "aligning")
                        };
                        if slot.is_some() {
                            return Err(dup());
                        }
                        if other {
                            return Err(syn::Error::new(
                                field.span(),
                                format!(
                                    "tyre `{state}` gives both `{field}` and `{link}`; use one"
                                ),
                            ));
                        }
                        let law = parse_expr(&content, cx)?;
                        let target = if lateral {
                            content.parse::<kw::at>()?;
                            parse_expr(&content, cx)?
                        } else {
                            content.parse::<kw::on>()?;
                            parse_expr(&content, cx)?
                        };
                        *slot = Some((law, target));
                    }
                    _ => {
                        return Err(syn::Error::new(
                            field.span(),
                            "unknown tyre field; expected `count`, `relaxation`, `speed`, `half_contact`, `lateral`, `aligning`, `lateral_force` or `aligning_moment`",
                        ));
                    }
                }
                separator(&content)?;
            }
            // The tyre's origin is its state name, so tyre errors point there.
            let el = Element {
                kind: ElementKind::Tyre(t),
                origin: cx.origin(state.span()),
            };
            if input.peek(Token![;]) {
                input.parse::<Token![;]>()?;
            }
            return Ok(el);
        }
        "rate" => {
            let state: Ident = input.parse()?;
            input.parse::<Token![=]>()?;
            ElementKind::Rate {
                state: state.to_string(),
                state_origin: cx.origin(state.span()),
                rate: parse_expr(input, cx)?,
            }
        }
        "network" => {
            let from = parse_terminal(input, cx)?;
            input.parse::<kw::to>()?;
            let to = parse_terminal(input, cx)?;
            input.parse::<Token![:]>()?;
            let device = parse_parallel(input, cx)?;
            ElementKind::Network(Network { from, to, device })
        }
        _ => {
            let near = model_spec::suggest::suggest(&k, ELEMENTS.iter().copied());
            let hint = match near.first() {
                Some(n) => format!("; did you mean `{n}`?"),
                None => format!("; expected one of {}", ELEMENTS.join(", ")),
            };
            return Err(syn::Error::new(
                key.span(),
                format!("unknown element `{k}`{hint}"),
            ));
        }
    };
    if matches!(kind, ElementKind::Modal { .. }) {
        if input.peek(Token![;]) {
            input.parse::<Token![;]>()?;
        }
    } else {
        input.parse::<Token![;]>()?;
    }
    Ok(Element { kind, origin })
}

fn separator(content: ParseStream) -> syn::Result<()> {
    if content.is_empty() {
        return Ok(());
    }
    if content.peek(Token![,]) {
        content.parse::<Token![,]>()?;
    } else {
        content.parse::<Token![;]>()?;
    }
    Ok(())
}

fn parse_terminal(input: ParseStream, cx: &mut Cx) -> syn::Result<Terminal> {
    if input.peek(kw::ground) {
        input.parse::<kw::ground>()?;
        return Ok(Terminal::Ground);
    }
    Ok(Terminal::Expr(parse_expr(input, cx)?))
}

/// Parses a device expression on its own: exactly the grammar that follows
/// `network A to B:` in a spec (the tokens of the whole input, with no `;`). Returns the
/// device, the span of every item its origins number and the keyword of every spring,
/// damper and inerter in the order written.
pub fn parse_device_tokens(tokens: TokenStream) -> syn::Result<(Device, Vec<Span>, Vec<Span>)> {
    let mut cx = Cx {
        spans: Vec::new(),
        elements: Vec::new(),
        nesting: 0,
    };
    let device = (|input: ParseStream| {
        let d = parse_parallel(input, &mut cx)?;
        if !input.is_empty() {
            return Err(input.error(
                "unexpected token after the device; join devices with `+` (series) or `|` (parallel)",
            ));
        }
        Ok(d)
    })
    .parse2(tokens)?;
    Ok((device, cx.spans, cx.elements))
}

/// `parallel := series ('|' series)*`, `series := item ('+' item)*`,
/// `item := spring(e) | damper(e) | inerter(e) | node(name) | '(' parallel ')'`.
fn parse_parallel(input: ParseStream, cx: &mut Cx) -> syn::Result<Device> {
    let mut items = vec![parse_series(input, cx)?];
    while input.peek(Token![|]) && !input.peek(Token![||]) {
        input.parse::<Token![|]>()?;
        items.push(parse_series(input, cx)?);
    }
    Ok(if items.len() == 1 {
        items.pop().unwrap()
    } else {
        Device::Parallel(items)
    })
}

fn parse_series(input: ParseStream, cx: &mut Cx) -> syn::Result<Device> {
    let mut items = vec![parse_device(input, cx)?];
    while input.peek(Token![+]) {
        input.parse::<Token![+]>()?;
        items.push(parse_device(input, cx)?);
    }
    Ok(if items.len() == 1 {
        items.pop().unwrap()
    } else {
        Device::Series(items)
    })
}

fn parse_device(input: ParseStream, cx: &mut Cx) -> syn::Result<Device> {
    let content;
    if input.peek(syn::token::Paren) {
        parenthesized!(content in input);
        let d = parse_parallel(&content, cx)?;
        if !content.is_empty() {
            return Err(content.error("unexpected token in device"));
        }
        return Ok(d);
    }
    let key: Ident = input.parse().map_err(|e| {
        syn::Error::new(
            e.span(),
            "expected `spring(..)`, `damper(..)`, `inerter(..)`, `node(..)` or `(`",
        )
    })?;
    let k = key.to_string();
    if !matches!(k.as_str(), "spring" | "damper" | "inerter" | "node") {
        let near = model_spec::suggest::suggest(&k, ["spring", "damper", "inerter", "node"]);
        let hint = if near.is_empty() {
            "; expected `spring`, `damper`, `inerter` or `node`".to_string()
        } else {
            model_spec::suggest::did_you_mean(&near)
        };
        return Err(syn::Error::new(
            key.span(),
            format!("unknown device `{k}`{hint}"),
        ));
    }
    parenthesized!(content in input);
    if k == "node" {
        let name: Ident = content.parse()?;
        return Ok(Device::Node(name.to_string(), cx.origin(name.span())));
    }
    cx.elements.push(key.span());
    let e = parse_expr(&content, cx)?;
    if !content.is_empty() {
        return Err(content.error("unexpected token in device"));
    }
    Ok(match k.as_str() {
        "spring" => Device::Spring(e),
        "damper" => Device::Damper(e),
        _ => Device::Inerter(e),
    })
}
