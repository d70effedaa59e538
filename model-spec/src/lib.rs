//! # model-spec
//!
//! The spec data model and the symbolic engine of shimmy: a mechanical model declared as
//! parameters, coordinates and elements (masses, springs, dampers, inerters, gyroscopic
//! couplings, modal coordinates, generalised forces, straight-tangent tyres, and networks of
//! springs, dampers and inerters) is turned into its energies T, V, D and forces Q, then by
//! Lagrange's equations
//!
//! d/dt(∂T/∂q̇) − ∂T/∂q + ∂V/∂q + ∂D/∂q̇ = Q
//!
//! into equations of motion, and reduced to first-order form x′ = f(x, p) (for a linear model
//! x′ = A(p) x with every entry of A a simplified expression of the parameters).
//!
//! The `model!` macro of `model-macros` runs this at compile time; a program can run it at run
//! time too ([`reduce::derive`], then [`reduce::Reduced::state_matrix_at`] or
//! [`reduce::Reduced::rhs_at`]).
//!
//! Modules, in pipeline order: [`origin`] (where an item was written), [`error`] (typed
//! errors with origins), [`domain`] (the domains of element values), [`spec_expr`] (expressions as written), [`device`] (network data),
//! [`spec`] (the data model), [`expr`] (symbolic expressions), [`network`] (series/parallel
//! devices expanded into elements), [`series_parallel`] (enumeration of every network of
//! springs, dampers and inerters up to a size), [`lagrange`] (names, energies, equations),
//! [`singular`] (changes of coordinates for singular mass and damping matrices), [`reduce`]
//! (first-order form), [`sensitivity`] (derivatives of the state matrix by a parameter),
//! [`jacobian`] (the exact ∂f/∂x and ∂f/∂p of any model, linear or not),
//! [`cse`] (shared evaluation of many expressions, for code generation), [`runtime`] (types
//! generated code uses), [`suggest`] (the nearest known names for a mistyped one).
#![warn(missing_docs)]

pub mod cse;
pub mod device;
pub mod domain;
pub mod error;
pub mod expr;
pub mod jacobian;
pub mod lagrange;
pub mod network;
pub mod origin;
pub mod reduce;
pub mod runtime;
pub mod sensitivity;
pub mod series_parallel;
pub mod singular;
pub mod spec;
pub mod spec_expr;
pub mod suggest;

pub use error::SpecError;
pub use reduce::{Reduced, derive};
pub use spec::Spec;
