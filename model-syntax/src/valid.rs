//! Checks: runs the derivation of model-spec and turns its typed errors into compile errors
//! at the span of the offending token.

use model_spec::{Reduced, SpecError};

use crate::ast::Model;

/// Derives the model, or the compile error of its first mistake.
pub fn check(model: &Model) -> syn::Result<Reduced> {
    model_spec::derive(&model.spec).map_err(|e| to_syn(model, &e))
}

fn to_syn(model: &Model, e: &SpecError) -> syn::Error {
    let span = model
        .spans
        .get(e.origin().0 as usize)
        .copied()
        .unwrap_or_else(|| model.ident.span());
    syn::Error::new(span, e.to_string())
}
