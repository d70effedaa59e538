//! Validation: the checks of a parsed spec and its derivation by model-spec, with every
//! typed error turned into a located one at the offending token. Both the macro and the
//! run-time loader call [`derive()`], so a mistake gives one message either way.

use model_spec::{Reduced, Spec, SpecError};
use proc_macro2::Span;

use crate::ast::Model;

/// Derives the equations of motion (model-spec checks the defaults' bounds first).
pub fn derive(spec: &Spec) -> Result<Reduced, SpecError> {
    model_spec::derive(spec)
}

/// Derives the model, or the compile error of its first mistake at its token.
pub fn check(model: &Model) -> syn::Result<Reduced> {
    derive(&model.spec).map_err(|e| to_syn(model, &e))
}

/// The token a spec error points at: the span of its origin, else the model's name.
pub fn span_of(model: &Model, e: &SpecError) -> Span {
    model
        .spans
        .get(e.origin().0 as usize)
        .copied()
        .unwrap_or_else(|| model.ident.span())
}

fn to_syn(model: &Model, e: &SpecError) -> syn::Error {
    syn::Error::new(span_of(model, e), e.to_string())
}
