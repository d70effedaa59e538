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
//! | `Rate { state: s, rate: e }` | a first-order state s with ṡ = e |
//! | `Network` | see [`crate::network`] |

use crate::device::Network;
use crate::error::SpecError;
pub use crate::origin::Origin;
use crate::runtime::Bound;
pub use crate::spec_expr::{BinOp, Func, SpecExpr, ex};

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
    /// Whether it must be strictly positive (`positive`).
    pub positive: bool,
    /// Whether it must be zero or positive (`nonnegative`, e.g. a damping that may be off).
    pub nonnegative: bool,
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

/// A straight-tangent tyre model (docs/model.md eq 9 and the tyre forces):
/// a first-order deflection-angle state α with
/// σ α̇ + V α = V h + ẏ_c − a ḣ, and generalised forces
/// Q_q = −n (C_Fα ∂y_c/∂q + C_Mα ∂h/∂q) α on every coordinate q. With a force law
/// (`lateral_force F_y at y_c`, `aligning_moment M_z on h`, any expressions of α and the
/// other states, e.g. a saturating C_Fα α_s tanh(α/α_s)) the forces are
/// Q_q = −n (F_y ∂y_c/∂q + M_z ∂h/∂q) instead; the linear law is F_y = C_Fα α, M_z = C_Mα α.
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
    /// A lateral force law F_y and y_c (instead of `lateral`).
    pub lateral_force: Option<(SpecExpr, SpecExpr)>,
    /// An aligning moment law M_z and h (instead of `aligning`).
    pub aligning_moment: Option<(SpecExpr, SpecExpr)>,
}

/// What an element contributes (see the module documentation for the energies).
// A tyre's fields make its variant large; a spec holds a handful of elements and is read
// once, so boxing it would only cost every builder an indirection.
#[allow(clippy::large_enum_variant)]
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
    /// A first-order state with an explicit rate law ṡ = rate (for a tyre or any other
    /// first-order law written by hand).
    Rate {
        /// The state's name (a new coordinate).
        state: String,
        /// Where it was named.
        state_origin: Origin,
        /// ṡ: any expression of parameters, states, `dot(q)` of coordinates and `t`.
        rate: SpecExpr,
    },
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

impl Param {
    /// The sign constraint its value must meet.
    pub fn bound(&self) -> Bound {
        if self.positive {
            Bound::Positive
        } else if self.nonnegative {
            Bound::NonNegative
        } else {
            Bound::Any
        }
    }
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
            nonnegative: false,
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
