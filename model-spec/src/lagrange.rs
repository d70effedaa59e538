//! Name resolution, energies and Lagrange's equations.
//!
//! [`System::build`] resolves a [`Spec`]'s names into symbols, expands its networks, and sums
//! the elements' contributions into the kinetic energy T, the potential energy V, the
//! dissipation function D and the generalised forces Q. [`System::equations`] then gives, for
//! every mechanical coordinate q,
//!
//! E_q = d/dt(∂T/∂q̇) − ∂T/∂q + ∂V/∂q + ∂D/∂q̇ − Q_q = 0,
//!
//! and for every tyre state α the straight-tangent relaxation equation
//! E_α = σ α̇ + V α − V h − ẏ_c + a ḣ = 0.

use std::collections::HashMap;

use crate::domain::{Domain, DomainCheck};
use crate::error::SpecError;
use crate::expr::{Coef, Expr, Sym};
use crate::network;
use crate::spec::{BinOp, ElementKind, Func, Initial, Origin, Spec, SpecExpr};
use crate::suggest::suggest;

/// A resolved parameter (base or derived).
#[derive(Clone, Debug)]
pub struct ParamInfo {
    /// Its name.
    pub name: String,
    /// Default value (base parameters; NaN for derived ones).
    pub default: f64,
    /// Unit.
    pub unit: Option<String>,
    /// Description.
    pub description: Option<String>,
    /// Positivity constraint.
    pub positive: bool,
    /// The definition of a derived parameter, over parameters before it.
    pub derived: Option<Expr>,
    /// Its declaration.
    pub origin: Origin,
}

/// What kind of coordinate this is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CoordKind {
    /// Declared in `coordinates`.
    User,
    /// An internal node of a network.
    Node,
    /// A tyre's deflection-angle state.
    Tyre,
    /// A first-order state with an explicit rate law (`rate s = e`).
    Rate,
}

/// A resolved coordinate.
#[derive(Clone, Debug)]
pub struct CoordInfo {
    /// Its name.
    pub name: String,
    /// Its kind.
    pub kind: CoordKind,
    /// Its declaration.
    pub origin: Origin,
}

/// One element's resolved contribution (kept to attribute errors to elements).
#[derive(Clone, Debug)]
pub struct Contribution {
    /// The element.
    pub origin: Origin,
    /// Kinetic energy.
    pub t: Expr,
    /// Potential energy.
    pub v: Expr,
    /// Dissipation function.
    pub d: Expr,
    /// Generalised forces (coordinate index, force).
    pub q: Vec<(usize, Expr)>,
}

/// A resolved first-order equation: a tyre's, or a rate law's.
#[derive(Clone, Debug)]
pub struct TyreEq {
    /// Index of its state among the coordinates.
    pub state: usize,
    /// The residual σ α̇ + V α − V h − ẏ_c + a ḣ (a tyre), or ṡ − e (a rate law ṡ = e).
    pub residual: Expr,
    /// The tyre's element.
    pub origin: Origin,
}

/// A spec with names resolved and energies summed.
#[derive(Clone, Debug)]
pub struct System {
    /// The model's name.
    pub name: String,
    /// Base parameters, then derived ones; `Sym::Param(i)` refers to `params[i]`.
    pub params: Vec<ParamInfo>,
    /// How many of `params` are base parameters.
    pub n_base: usize,
    /// Coordinates (declared, network nodes, tyre states); `Sym::Coord(i, k)` refers to
    /// `coords[i]`.
    pub coords: Vec<CoordInfo>,
    /// Kinetic energy T.
    pub kinetic: Expr,
    /// Potential energy V.
    pub potential: Expr,
    /// Dissipation function D.
    pub dissipation: Expr,
    /// Generalised forces, one per coordinate (zero for tyre states).
    pub forces: Vec<Expr>,
    /// First-order equations: the tyres' and the rate laws'.
    pub tyres: Vec<TyreEq>,
    /// Per-element contributions.
    pub contributions: Vec<Contribution>,
    /// Initial values.
    pub initial: Vec<Initial>,
    /// The spec's origin.
    pub origin: Origin,
    /// Every element value with its domain ([`crate::domain`]), in element order.
    pub domains: Vec<DomainCheck>,
}

#[derive(Clone, Copy, PartialEq)]
enum Ctx {
    /// Inside derived parameter `i`: only parameters before it.
    Derived(usize),
    /// A coefficient or force: anything.
    Any,
    /// A coordinate expression: unknown names are unknown coordinates.
    OnCoord,
}

struct Resolver {
    names: HashMap<String, Sym>,
    params: Vec<String>,
    coords: Vec<String>,
}

impl Resolver {
    fn resolve(&self, e: &SpecExpr, ctx: Ctx) -> Result<Expr, SpecError> {
        Ok(match e {
            SpecExpr::Num(x) => Expr::from_f64(*x),
            SpecExpr::Name(n, o) => self.name(n, *o, 0, ctx)?,
            SpecExpr::Deriv(n, k, o) => self.name(n, *o, *k, ctx)?,
            SpecExpr::Neg(x) => self.resolve(x, ctx)?.neg(),
            SpecExpr::Pow(x, n) => self.resolve(x, ctx)?.powi(*n),
            SpecExpr::Call(f, x) => {
                let x = self.resolve(x, ctx)?;
                match f {
                    Func::Sin => x.sin(),
                    Func::Cos => x.cos(),
                    Func::Sqrt => x.sqrt(),
                    f => Expr::apply(*f, &[x]),
                }
            }
            SpecExpr::Call2(f, a, b) => {
                Expr::apply(*f, &[self.resolve(a, ctx)?, self.resolve(b, ctx)?])
            }
            SpecExpr::Bin(op, a, b) => {
                let (a, b) = (self.resolve(a, ctx)?, self.resolve(b, ctx)?);
                match op {
                    BinOp::Add => a.add(&b),
                    BinOp::Sub => a.sub(&b),
                    BinOp::Mul => a.mul(&b),
                    BinOp::Div => a.div(&b),
                }
            }
        })
    }

    fn name(&self, n: &str, o: Origin, order: u8, ctx: Ctx) -> Result<Expr, SpecError> {
        let sym = match self.names.get(n) {
            Some(s) => *s,
            None if n == "t" && order == 0 => Sym::Time,
            None => {
                let all = self
                    .params
                    .iter()
                    .chain(self.coords.iter())
                    .map(|s| s.as_str());
                return Err(if ctx == Ctx::OnCoord || order > 0 {
                    SpecError::UnknownCoordinate {
                        name: n.into(),
                        origin: o,
                        suggestions: suggest(n, self.coords.iter().map(|s| s.as_str())),
                    }
                } else {
                    SpecError::Undefined {
                        name: n.into(),
                        origin: o,
                        suggestions: suggest(n, all),
                    }
                });
            }
        };
        if let Ctx::Derived(i) = ctx {
            match sym {
                Sym::Param(j) if (j as usize) < i => {}
                Sym::Param(_) => {
                    return Err(SpecError::DerivedOrder {
                        name: self.params[i].clone(),
                        uses: n.into(),
                        origin: o,
                    });
                }
                _ => {
                    return Err(SpecError::NotParametric {
                        name: self.params[i].clone(),
                        uses: n.into(),
                        origin: o,
                    });
                }
            }
        }
        match sym {
            Sym::Coord(i, _) => Ok(Expr::sym(Sym::Coord(i, order))),
            _ if order > 0 => Err(SpecError::UnknownCoordinate {
                name: n.into(),
                origin: o,
                suggestions: suggest(n, self.coords.iter().map(|s| s.as_str())),
            }),
            s => Ok(Expr::sym(s)),
        }
    }

    fn on(&self, e: &SpecExpr, element: Origin) -> Result<Expr, SpecError> {
        let x = self.resolve(e, Ctx::OnCoord)?;
        if !x.any_sym(&|s| matches!(s, Sym::Coord(..))) {
            return Err(SpecError::NoCoordinate {
                origin: e.first_origin().unwrap_or(element),
            });
        }
        Ok(x)
    }
}

fn half() -> Coef {
    Coef::Rat(1, 2)
}

impl System {
    /// Resolves and sums a spec (see the module documentation).
    pub fn build(spec: &Spec) -> Result<System, SpecError> {
        check_depths(spec)?;
        let mut names: HashMap<String, Sym> = HashMap::new();
        let mut params = Vec::new();
        let declare = |names: &mut HashMap<String, Sym>, n: &str, s: Sym, o: Origin| {
            if n == "t" {
                return Err(SpecError::Reserved {
                    name: n.into(),
                    origin: o,
                });
            }
            if names.insert(n.to_string(), s).is_some() {
                Err(SpecError::Duplicate {
                    name: n.into(),
                    origin: o,
                })
            } else {
                Ok(())
            }
        };
        for p in &spec.params {
            if !p.default.is_finite() {
                return Err(SpecError::NonFiniteDefault {
                    name: p.name.clone(),
                    origin: p.origin,
                });
            }
            if p.positive && p.default <= 0.0 {
                return Err(SpecError::DefaultNotPositive {
                    name: p.name.clone(),
                    value: p.default,
                    origin: p.origin,
                });
            }
            if p.nonnegative && p.default < 0.0 {
                return Err(SpecError::DefaultNegative {
                    name: p.name.clone(),
                    value: p.default,
                    origin: p.origin,
                });
            }
            declare(
                &mut names,
                &p.name,
                Sym::Param(params.len() as u32),
                p.origin,
            )?;
            params.push(ParamInfo {
                name: p.name.clone(),
                default: p.default,
                unit: p.unit.clone(),
                description: p.description.clone(),
                positive: p.positive,
                derived: None,
                origin: p.origin,
            });
        }
        let n_base = params.len();
        for d in &spec.derived {
            declare(
                &mut names,
                &d.name,
                Sym::Param(params.len() as u32),
                d.origin,
            )?;
            params.push(ParamInfo {
                name: d.name.clone(),
                default: f64::NAN,
                unit: d.unit.clone(),
                description: d.description.clone(),
                positive: false,
                derived: None,
                origin: d.origin,
            });
        }
        // Coordinates: declared ones, then network nodes and tyre states in element order.
        let mut coords: Vec<CoordInfo> = Vec::new();
        for c in &spec.coords {
            declare(
                &mut names,
                &c.name,
                Sym::Coord(coords.len() as u32, 0),
                c.origin,
            )?;
            coords.push(CoordInfo {
                name: c.name.clone(),
                kind: CoordKind::User,
                origin: c.origin,
            });
        }
        let mut counter = 0usize;
        // Each element with its origin and, for a network's part, its index in the device.
        let mut elements: Vec<(ElementKind, Origin, Option<usize>)> = Vec::new();
        for el in &spec.elements {
            match &el.kind {
                ElementKind::Network(net) => {
                    let (parts, nodes) = network::expand(net, el.origin, &mut counter)?;
                    for n in nodes {
                        declare(
                            &mut names,
                            &n.name,
                            Sym::Coord(coords.len() as u32, 0),
                            n.origin,
                        )?;
                        coords.push(CoordInfo {
                            name: n.name,
                            kind: CoordKind::Node,
                            origin: n.origin,
                        });
                    }
                    elements.extend(
                        parts
                            .into_iter()
                            .enumerate()
                            .map(|(k, p)| (p, el.origin, Some(k))),
                    );
                }
                ElementKind::Tyre(t) => {
                    declare(
                        &mut names,
                        &t.state,
                        Sym::Coord(coords.len() as u32, 0),
                        el.origin,
                    )?;
                    coords.push(CoordInfo {
                        name: t.state.clone(),
                        kind: CoordKind::Tyre,
                        origin: el.origin,
                    });
                    elements.push((el.kind.clone(), el.origin, None));
                }
                ElementKind::Rate {
                    state,
                    state_origin,
                    ..
                } => {
                    declare(
                        &mut names,
                        state,
                        Sym::Coord(coords.len() as u32, 0),
                        *state_origin,
                    )?;
                    coords.push(CoordInfo {
                        name: state.clone(),
                        kind: CoordKind::Rate,
                        origin: *state_origin,
                    });
                    elements.push((el.kind.clone(), el.origin, None));
                }
                k => elements.push((k.clone(), el.origin, None)),
            }
        }
        if coords.is_empty() {
            return Err(SpecError::NoCoordinates {
                origin: spec.origin,
            });
        }
        let r = Resolver {
            names,
            params: params.iter().map(|p| p.name.clone()).collect(),
            coords: coords.iter().map(|c| c.name.clone()).collect(),
        };
        for (i, d) in spec.derived.iter().enumerate() {
            params[n_base + i].derived = Some(r.resolve(&d.expr, Ctx::Derived(n_base + i))?);
        }
        let coord_index = |name: &str, o: Origin| -> Result<usize, SpecError> {
            match r.names.get(name) {
                Some(Sym::Coord(i, _)) => Ok(*i as usize),
                _ => Err(SpecError::UnknownCoordinate {
                    name: name.into(),
                    origin: o,
                    suggestions: suggest(name, r.coords.iter().map(|s| s.as_str())),
                }),
            }
        };
        let n = coords.len();
        let mut contributions = Vec::new();
        let mut tyres = Vec::new();
        let mut domains = Vec::new();
        for (kind, origin, part) in &elements {
            let origin = *origin;
            // The one rule of `crate::domain`: each value of this element with its domain.
            let mut domain =
                |what: &'static str, e: &SpecExpr, d: Domain| -> Result<(), SpecError> {
                    domains.push(DomainCheck {
                        what,
                        domain: d,
                        value: r.resolve(e, Ctx::Any)?,
                        origin: e.first_origin().unwrap_or(origin),
                        device_part: *part,
                    });
                    Ok(())
                };
            let in_network = part.is_some();
            match kind {
                ElementKind::Mass { m, .. } => domain("mass", m, Domain::Positive)?,
                ElementKind::Spring { k, .. } => domain("spring", k, Domain::NonNegative)?,
                ElementKind::Damper { c, .. } => domain(
                    "damper",
                    c,
                    if in_network {
                        Domain::Positive
                    } else {
                        Domain::NonNegative
                    },
                )?,
                ElementKind::Inerter { b, .. } => domain("inerter", b, Domain::Positive)?,
                ElementKind::Modal {
                    mass, omega, zeta, ..
                } => {
                    domain("modal mass", mass, Domain::Positive)?;
                    domain("modal frequency", omega, Domain::NonNegative)?;
                    domain("modal damping", zeta, Domain::NonNegative)?;
                }
                ElementKind::Tyre(t) => {
                    let fields = [
                        ("tyre count", &t.count, Domain::PositiveInteger),
                        ("tyre relaxation length", &t.relaxation, Domain::Positive),
                        ("tyre speed", &t.speed, Domain::Positive),
                        (
                            "tyre half contact length",
                            &t.half_contact,
                            Domain::NonNegative,
                        ),
                    ];
                    for (what, e, d) in fields {
                        if let Some(e) = e {
                            domain(what, e, d)?;
                        }
                    }
                }
                _ => {}
            }
            let mut c = Contribution {
                origin,
                t: Expr::zero(),
                v: Expr::zero(),
                d: Expr::zero(),
                q: Vec::new(),
            };
            let any = |e: &SpecExpr| r.resolve(e, Ctx::Any);
            match kind {
                ElementKind::Mass { m, on } => {
                    c.t = any(m)?.mul(&r.on(on, origin)?.dt().powi(2)).scale(half())
                }
                ElementKind::Inerter { b, on } => {
                    c.t = any(b)?.mul(&r.on(on, origin)?.dt().powi(2)).scale(half())
                }
                ElementKind::Coupling { m, a, b } => {
                    c.t = any(m)?
                        .mul(&r.on(a, origin)?.dt())
                        .mul(&r.on(b, origin)?.dt());
                }
                ElementKind::Spring { k, on } => {
                    c.v = any(k)?.mul(&r.on(on, origin)?.powi(2)).scale(half())
                }
                ElementKind::Damper { c: cc, on } => {
                    c.d = any(cc)?.mul(&r.on(on, origin)?.dt().powi(2)).scale(half());
                }
                ElementKind::Modal {
                    coord,
                    coord_origin,
                    mass,
                    omega,
                    zeta,
                } => {
                    let i = coord_index(coord, *coord_origin)?;
                    let (m, w, z) = (any(mass)?, any(omega)?, any(zeta)?);
                    let q = Expr::sym(Sym::Coord(i as u32, 0));
                    let qd = Expr::sym(Sym::Coord(i as u32, 1));
                    c.t = m.mul(&qd.powi(2)).scale(half());
                    c.v = m.mul(&w.powi(2)).mul(&q.powi(2)).scale(half());
                    c.d = m.mul(&z).mul(&w).mul(&qd.powi(2));
                }
                ElementKind::Force {
                    value,
                    coord,
                    coord_origin,
                } => {
                    c.q.push((coord_index(coord, *coord_origin)?, any(value)?));
                }
                ElementKind::Gyroscopic { g, a, w } => {
                    let (g, a, w) = (any(g)?, r.on(a, origin)?, r.on(w, origin)?);
                    let (ad, wd) = (a.dt(), w.dt());
                    for i in 0..n {
                        let s = Sym::Coord(i as u32, 0);
                        let f = a.diff(s).mul(&wd).sub(&w.diff(s).mul(&ad));
                        if !f.is_zero() {
                            c.q.push((i, g.mul(&f)));
                        }
                    }
                }
                ElementKind::Tyre(t) => {
                    let need = |x: &Option<SpecExpr>, field: &'static str| match x {
                        Some(x) => Ok(x.clone()),
                        None if field == "speed" => Err(SpecError::TyreWithoutSpeed {
                            state: t.state.clone(),
                            origin,
                        }),
                        None => Err(SpecError::TyreMissing {
                            state: t.state.clone(),
                            field,
                            origin,
                        }),
                    };
                    let speed = any(&need(&t.speed, "speed")?)?;
                    let sigma = any(&need(&t.relaxation, "relaxation")?)?;
                    let twice = |field, other| SpecError::TyreLawTwice {
                        state: t.state.clone(),
                        field,
                        other,
                        origin,
                    };
                    if t.lateral.is_some() && t.lateral_force.is_some() {
                        return Err(twice("lateral_force", "lateral"));
                    }
                    if t.aligning.is_some() && t.aligning_moment.is_some() {
                        return Err(twice("aligning_moment", "aligning"));
                    }
                    // Force laws (F at y) are kept apart, so that the linear law's forces
                    // are formed exactly as before.
                    let mut laws: Vec<(Expr, Expr)> = Vec::new();
                    let (cf, yc) = match (&t.lateral, &t.lateral_force) {
                        (Some((cf, yc)), _) => (any(cf)?, r.on(yc, origin)?),
                        (None, Some((fy, yc))) => {
                            let yc = r.on(yc, origin)?;
                            laws.push((any(fy)?, yc.clone()));
                            (Expr::zero(), yc)
                        }
                        (None, None) => {
                            return Err(SpecError::TyreMissing {
                                state: t.state.clone(),
                                field: "lateral",
                                origin,
                            });
                        }
                    };
                    let (cm, h) = match (&t.aligning, &t.aligning_moment) {
                        (Some((cm, h)), _) => (any(cm)?, r.on(h, origin)?),
                        (None, Some((mz, h))) => {
                            let h = r.on(h, origin)?;
                            laws.push((any(mz)?, h.clone()));
                            (Expr::zero(), h)
                        }
                        (None, None) => (Expr::zero(), Expr::zero()),
                    };
                    let half_contact = match &t.half_contact {
                        Some(a) => any(a)?,
                        None => Expr::zero(),
                    };
                    let count = match &t.count {
                        Some(nn) => any(nn)?,
                        None => Expr::one(),
                    };
                    let state = coords
                        .iter()
                        .position(|c| c.name == t.state)
                        .expect("declared above");
                    let alpha = Expr::sym(Sym::Coord(state as u32, 0));
                    for i in 0..n {
                        let s = Sym::Coord(i as u32, 0);
                        let f = cf.mul(&yc.diff(s)).add(&cm.mul(&h.diff(s)));
                        if !f.is_zero() {
                            c.q.push((i, count.mul(&f).mul(&alpha).neg()));
                        }
                        // Force laws: Q_q += −n F ∂y/∂q for each law F at y.
                        for (law, at) in &laws {
                            let f = law.mul(&at.diff(s));
                            if !f.is_zero() {
                                c.q.push((i, count.mul(&f).neg()));
                            }
                        }
                    }
                    let residual = Expr::sum([
                        sigma.mul(&Expr::sym(Sym::Coord(state as u32, 1))),
                        speed.mul(&alpha),
                        speed.mul(&h).neg(),
                        yc.dt().neg(),
                        half_contact.mul(&h.dt()),
                    ]);
                    tyres.push(TyreEq {
                        state,
                        residual,
                        origin,
                    });
                }
                ElementKind::Rate {
                    state,
                    state_origin,
                    rate,
                } => {
                    let k = coords
                        .iter()
                        .position(|c| &c.name == state)
                        .expect("declared above");
                    let e = any(rate)?;
                    if e.any_sym(&|s| matches!(s, Sym::Coord(j, o) if *j as usize == k && *o > 0)) {
                        return Err(SpecError::RateUsesItself {
                            state: state.clone(),
                            origin: *state_origin,
                        });
                    }
                    tyres.push(TyreEq {
                        state: k,
                        residual: Expr::sym(Sym::Coord(k as u32, 1)).sub(&e),
                        origin,
                    });
                }
                ElementKind::Network(_) => unreachable!("networks were expanded above"),
            }
            contributions.push(c);
        }
        let kinetic = Expr::sum(contributions.iter().map(|c| c.t.clone()));
        let potential = Expr::sum(contributions.iter().map(|c| c.v.clone()));
        let dissipation = Expr::sum(contributions.iter().map(|c| c.d.clone()));
        let mut forces = vec![Vec::new(); n];
        for c in &contributions {
            for (i, f) in &c.q {
                forces[*i].push(f.clone());
            }
        }
        let forces = forces.into_iter().map(Expr::sum).collect();
        let system = System {
            name: spec.name.clone(),
            params,
            n_base,
            coords,
            kinetic,
            potential,
            dissipation,
            forces,
            tyres,
            contributions,
            initial: spec.initial.clone(),
            origin: spec.origin,
            domains,
        };
        system.check_defaults()?;
        Ok(system)
    }

    /// The defaults give a model: every derived parameter and initial value finite, every
    /// element value in its domain ([`crate::domain`]); each error at its own item.
    fn check_defaults(&self) -> Result<(), SpecError> {
        let vals = self.param_values(&self.defaults());
        for (p, v) in self.params[self.n_base..].iter().zip(&vals[self.n_base..]) {
            if !v.is_finite() {
                return Err(SpecError::NonFiniteDerived {
                    name: p.name.clone(),
                    value: *v,
                    origin: p.origin,
                });
            }
        }
        if let Some(init) = self.initial.iter().find(|i| !i.value.is_finite()) {
            return Err(SpecError::NonFiniteInitial {
                state: init.state.clone(),
                origin: init.origin,
            });
        }
        match crate::domain::first_violation(&self.domains, &vals) {
            Some((c, value)) => Err(SpecError::OutOfDomain {
                what: c.what,
                value,
                domain: c.domain,
                origin: c.origin,
                device_part: c.device_part,
            }),
            None => Ok(()),
        }
    }

    /// Lagrange's equation of coordinate `i` from the given energies and force.
    pub fn lagrange(i: usize, t: &Expr, v: &Expr, d: &Expr, q: &Expr) -> Expr {
        let (pos, vel) = (Sym::Coord(i as u32, 0), Sym::Coord(i as u32, 1));
        Expr::sum([
            t.diff(vel).dt(),
            t.diff(pos).neg(),
            v.diff(pos),
            d.diff(vel),
            q.neg(),
        ])
    }

    /// The equations E_i = 0, one per coordinate (see the module documentation).
    pub fn equations(&self) -> Vec<Expr> {
        let mut eqs: Vec<Expr> = (0..self.coords.len())
            .map(|i| match self.coords[i].kind {
                CoordKind::Tyre => Expr::zero(),
                _ => System::lagrange(
                    i,
                    &self.kinetic,
                    &self.potential,
                    &self.dissipation,
                    &self.forces[i],
                ),
            })
            .collect();
        for t in &self.tyres {
            eqs[t.state] = t.residual.clone();
        }
        eqs
    }

    /// The printable name of a symbol: parameters and coordinates by name, `q'` and `q''`
    /// for derivatives, `t` for time.
    pub fn sym_name(&self, s: &Sym) -> String {
        match s {
            Sym::Param(i) => self.params[*i as usize].name.clone(),
            Sym::Coord(i, k) => format!(
                "{}{}",
                self.coords[*i as usize].name,
                "'".repeat(*k as usize)
            ),
            Sym::Time => "t".into(),
        }
    }

    /// The values of all parameters (base then derived) from the base values, derived ones
    /// evaluated in order.
    pub fn param_values(&self, base: &[f64]) -> Vec<f64> {
        let mut v: Vec<f64> = base[..self.n_base].to_vec();
        for p in &self.params[self.n_base..] {
            let x = p.derived.as_ref().map_or(f64::NAN, |e| {
                e.eval(&|s| match s {
                    Sym::Param(j) => v[*j as usize],
                    _ => f64::NAN,
                })
            });
            v.push(x);
        }
        v
    }

    /// Parses and resolves an expression over this system's names (parameters, derived
    /// parameters, coordinates with `dot(..)`/`ddot(..)`, `t`), e.g. to compare derived
    /// equations with ones typed by hand.
    pub fn expr(&self, text: &str) -> Result<Expr, SpecError> {
        let mut names = HashMap::new();
        for (i, p) in self.params.iter().enumerate() {
            names.insert(p.name.clone(), Sym::Param(i as u32));
        }
        for (i, c) in self.coords.iter().enumerate() {
            names.insert(c.name.clone(), Sym::Coord(i as u32, 0));
        }
        let r = Resolver {
            names,
            params: self.params.iter().map(|p| p.name.clone()).collect(),
            coords: self.coords.iter().map(|c| c.name.clone()).collect(),
        };
        r.resolve(&SpecExpr::parse(text, Origin::default())?, Ctx::Any)
    }

    /// The default base-parameter values.
    pub fn defaults(&self) -> Vec<f64> {
        self.params[..self.n_base]
            .iter()
            .map(|p| p.default)
            .collect()
    }
}

/// Refuses expression and device trees deeper than [`crate::spec_expr::MAX_EXPR_DEPTH`] (or
/// with an exponent beyond [`crate::spec_expr::MAX_EXPONENT`], reported the same way)
/// before any recursive walk meets them (the parsers refuse such text already; a program can
/// still build one). Measured without recursion.
fn check_depths(spec: &Spec) -> Result<(), SpecError> {
    use crate::device::{Device, Terminal};
    use crate::spec_expr::MAX_EXPR_DEPTH;
    let deep = |e: &SpecExpr| {
        e.depth() > MAX_EXPR_DEPTH
            || e.max_exponent() > crate::spec_expr::MAX_EXPONENT.unsigned_abs()
    };
    let too_deep = |origin| Err(SpecError::TooDeep { origin });
    for d in &spec.derived {
        if deep(&d.expr) {
            return too_deep(d.origin);
        }
    }
    for el in &spec.elements {
        let mut exprs: Vec<&SpecExpr> = Vec::new();
        match &el.kind {
            ElementKind::Mass { m: a, on: b }
            | ElementKind::Spring { k: a, on: b }
            | ElementKind::Damper { c: a, on: b }
            | ElementKind::Inerter { b: a, on: b } => exprs.extend([a, b]),
            ElementKind::Coupling { m, a, b } => exprs.extend([m, a, b]),
            ElementKind::Gyroscopic { g, a, w } => exprs.extend([g, a, w]),
            ElementKind::Modal {
                mass, omega, zeta, ..
            } => exprs.extend([mass, omega, zeta]),
            ElementKind::Force { value, .. } => exprs.push(value),
            ElementKind::Tyre(t) => {
                exprs.extend(
                    [&t.count, &t.relaxation, &t.speed, &t.half_contact]
                        .into_iter()
                        .flatten(),
                );
                for (a, b) in [
                    &t.lateral,
                    &t.aligning,
                    &t.lateral_force,
                    &t.aligning_moment,
                ]
                .into_iter()
                .flatten()
                {
                    exprs.extend([a, b]);
                }
            }
            ElementKind::Rate { rate, .. } => exprs.push(rate),
            ElementKind::Network(net) => {
                for t in [&net.from, &net.to] {
                    if let Terminal::Expr(e) = t {
                        exprs.push(e);
                    }
                }
                // The device tree, walked with an explicit stack.
                let mut stack = vec![(&net.device, 1usize)];
                while let Some((d, depth)) = stack.pop() {
                    if depth > MAX_EXPR_DEPTH {
                        return too_deep(el.origin);
                    }
                    match d {
                        Device::Spring(e) | Device::Damper(e) | Device::Inerter(e) => exprs.push(e),
                        Device::Series(v) | Device::Parallel(v) => {
                            stack.extend(v.iter().map(|x| (x, depth + 1)))
                        }
                        Device::Node(..) => {}
                    }
                }
            }
        }
        if let Some(e) = exprs.into_iter().find(|e| deep(e)) {
            return too_deep(e.first_origin().unwrap_or(el.origin));
        }
    }
    Ok(())
}
