//! Typed errors of spec validation and derivation.
//!
//! Every error carries the [`Origin`] of the offending spec item (a name, an element, a
//! coordinate), so that the `model!` macro can point at the token the user wrote.

use crate::domain::Domain;
use crate::origin::Origin;

use crate::suggest::did_you_mean as hint;

/// A mistake in a spec, found while validating or deriving it.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SpecError {
    /// A name in an expression is neither a parameter, a derived parameter, a coordinate nor `t`.
    #[error("undefined name `{name}`{}", hint(suggestions))]
    Undefined {
        /// The name as written.
        name: String,
        /// Where it was written.
        origin: Origin,
        /// Defined names close to it.
        suggestions: Vec<String>,
    },
    /// A name is defined twice (parameters, derived parameters, coordinates, nodes and states
    /// share one namespace).
    #[error("`{name}` is defined twice")]
    Duplicate {
        /// The name.
        name: String,
        /// The second definition.
        origin: Origin,
    },
    /// An element acts on a name that is not a coordinate.
    #[error("`{name}` is not a coordinate{}", hint(suggestions))]
    UnknownCoordinate {
        /// The name as written.
        name: String,
        /// Where it was written.
        origin: Origin,
        /// Coordinates close to it.
        suggestions: Vec<String>,
    },
    /// An element's coordinate expression contains no coordinate at all.
    #[error("this element acts on no coordinate")]
    NoCoordinate {
        /// The element.
        origin: Origin,
    },
    /// A derived parameter uses itself or one defined after it.
    #[error("derived parameter `{name}` uses {}", if name == uses { "itself".to_string() } else { format!("`{uses}`, which is defined after it") })]
    DerivedOrder {
        /// The derived parameter.
        name: String,
        /// The name it may not use.
        uses: String,
        /// Where `uses` was written.
        origin: Origin,
    },
    /// A parameter expression (a derived parameter, a coefficient) depends on the state or time.
    #[error("`{name}` must depend on parameters only, but uses `{uses}`")]
    NotParametric {
        /// What must be parametric (a derived parameter, "a coefficient").
        name: String,
        /// The state or time name it uses.
        uses: String,
        /// Where `uses` was written.
        origin: Origin,
    },
    /// A parameter's default value is not finite.
    #[error("the default of `{name}` is not a finite number")]
    NonFiniteDefault {
        /// The parameter.
        name: String,
        /// Its definition.
        origin: Origin,
    },
    /// A parameter's default value violates its positivity constraint.
    #[error("parameter `{name}` is declared positive but its default is {value}")]
    DefaultNotPositive {
        /// The parameter.
        name: String,
        /// The default.
        value: f64,
        /// Its definition.
        origin: Origin,
    },
    /// A parameter declared `nonnegative` has a negative default.
    #[error("parameter `{name}` is declared nonnegative but its default is {value:?}")]
    DefaultNegative {
        /// The parameter.
        name: String,
        /// The default.
        value: f64,
        /// Its definition.
        origin: Origin,
    },
    /// A tyre has no speed: its relaxation equation σ α̇ + V α = … needs one.
    #[error("tyre `{state}` has no speed (add `speed <expression>`)")]
    TyreWithoutSpeed {
        /// The tyre's state name.
        state: String,
        /// The tyre.
        origin: Origin,
    },
    /// A tyre lacks another required field.
    #[error("tyre `{state}` has no `{field}`")]
    TyreMissing {
        /// The tyre's state name.
        state: String,
        /// The missing field.
        field: &'static str,
        /// The tyre.
        origin: Origin,
    },
    /// A tyre gives both forms of one law (`lateral` and `lateral_force`, or `aligning`
    /// and `aligning_moment`).
    #[error("tyre `{state}` gives both `{field}` and `{other}`; use one")]
    TyreLawTwice {
        /// The tyre's state name.
        state: String,
        /// The field that is in excess.
        field: &'static str,
        /// The field it excludes.
        other: &'static str,
        /// The tyre.
        origin: Origin,
    },
    /// A rate law uses the rate (or a higher derivative) of its own state.
    #[error("the rate law of `{state}` uses `dot({state})`; write ṡ = f(states, t) without it")]
    RateUsesItself {
        /// The state.
        state: String,
        /// Its name in the rate law.
        origin: Origin,
    },
    /// A coordinate appears in no energy with inertia, damping or stiffness.
    #[error("coordinate `{coord}` has neither inertia, damping nor stiffness")]
    Unconstrained {
        /// The coordinate.
        coord: String,
        /// Its declaration.
        origin: Origin,
    },
    /// The mass matrix (more generally: the matrix of the highest derivatives) is singular.
    #[error("the mass matrix of {} is singular", coords.join(", "))]
    SingularMassMatrix {
        /// The coordinates of the singular block.
        coords: Vec<String>,
        /// The first coordinate's declaration.
        origin: Origin,
    },
    /// An element makes the equations nonlinear in the accelerations (or the first-order
    /// rates), which the reduction to first-order form cannot solve.
    #[error("this element makes the equation of `{coord}` nonlinear in the accelerations")]
    NonlinearInAccelerations {
        /// The coordinate whose equation is nonlinear.
        coord: String,
        /// The offending element.
        origin: Origin,
    },
    /// A massless, undamped node's equation is not linear in its position.
    #[error("node `{coord}` is held only by springs but its equation is nonlinear in it")]
    NotEliminable {
        /// The node.
        coord: String,
        /// Its declaration.
        origin: Origin,
    },
    /// A derivative higher than the second would appear in the equations.
    #[error("`{name}` would need a derivative of order above two")]
    DerivativeTooHigh {
        /// The coordinate.
        name: String,
        /// The offending element.
        origin: Origin,
    },
    /// A named node stands where no junction is (at the end of a series or in a parallel).
    #[error("node `{name}` must stand between two devices of a series")]
    MisplacedNode {
        /// The node name.
        name: String,
        /// Where it was written.
        origin: Origin,
    },
    /// An initial value names no state.
    #[error("`{name}` is not a state{}", hint(suggestions))]
    UnknownState {
        /// The name.
        name: String,
        /// Where it was written.
        origin: Origin,
        /// States close to it.
        suggestions: Vec<String>,
    },
    /// The spec declares no coordinate.
    #[error("the spec declares no coordinate")]
    NoCoordinates {
        /// The spec's name.
        origin: Origin,
    },
    /// An expression tree deeper than [`crate::spec_expr::MAX_EXPR_DEPTH`] (built by a
    /// program; the parsers refuse such text as they read it).
    #[error(
        "expression nested deeper than {} levels",
        crate::spec_expr::MAX_EXPR_DEPTH
    )]
    TooDeep {
        /// The item holding the expression.
        origin: Origin,
    },
    /// An element's value is outside its element's domain at the defaults
    /// ([`crate::domain`]).
    #[error("{what} value {value:e} is outside its domain: a {what} must be {domain}")]
    OutOfDomain {
        /// The element or field (`spring`, `modal mass`, `tyre count`, ...).
        what: &'static str,
        /// Its value at the defaults.
        value: f64,
        /// Its domain.
        domain: Domain,
        /// Where its expression (or the element) was written.
        origin: Origin,
        /// For an element of a network: its index among the network's springs, dampers and
        /// inerters ([`crate::domain::DomainCheck::device_part`]).
        device_part: Option<usize>,
    },
    /// A derived parameter is not finite at the defaults.
    #[error("derived parameter `{name}` is not finite at the defaults ({value})")]
    NonFiniteDerived {
        /// The derived parameter.
        name: String,
        /// Its value.
        value: f64,
        /// Its declaration.
        origin: Origin,
    },
    /// An initial value is not finite.
    #[error("the initial value of `{state}` is not a finite number")]
    NonFiniteInitial {
        /// The state.
        state: String,
        /// Where it was written.
        origin: Origin,
    },
    /// A name the spec language reserves (`t` is time).
    #[error(
        "`{name}` is time and cannot name a parameter, coordinate or node; choose another name"
    )]
    Reserved {
        /// The name.
        name: String,
        /// Where it was declared.
        origin: Origin,
    },
    /// An expression could not be parsed (run-time text parser only).
    #[error("cannot parse expression `{text}`: {reason}")]
    Parse {
        /// The text.
        text: String,
        /// What is wrong.
        reason: String,
        /// Given by the caller of the parser.
        origin: Origin,
    },
}

impl SpecError {
    /// The origin of the offending spec item.
    pub fn origin(&self) -> Origin {
        use SpecError::*;
        match self {
            Undefined { origin, .. }
            | Duplicate { origin, .. }
            | UnknownCoordinate { origin, .. }
            | NoCoordinate { origin }
            | DerivedOrder { origin, .. }
            | NotParametric { origin, .. }
            | NonFiniteDefault { origin, .. }
            | DefaultNotPositive { origin, .. }
            | DefaultNegative { origin, .. }
            | TyreWithoutSpeed { origin, .. }
            | TyreMissing { origin, .. }
            | TyreLawTwice { origin, .. }
            | RateUsesItself { origin, .. }
            | Unconstrained { origin, .. }
            | SingularMassMatrix { origin, .. }
            | NonlinearInAccelerations { origin, .. }
            | NotEliminable { origin, .. }
            | DerivativeTooHigh { origin, .. }
            | MisplacedNode { origin, .. }
            | UnknownState { origin, .. }
            | NoCoordinates { origin }
            | TooDeep { origin }
            | OutOfDomain { origin, .. }
            | NonFiniteDerived { origin, .. }
            | NonFiniteInitial { origin, .. }
            | Reserved { origin, .. }
            | Parse { origin, .. } => *origin,
        }
    }
}
