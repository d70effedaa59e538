//! # model-macros
//!
//! The `model!` proc-macro: a declarative spec of a mechanical model (parameters, coordinates,
//! masses, springs, dampers, inerters, gyroscopic couplings, modal coordinates, forces,
//! straight-tangent tyres, series/parallel device networks) expands at compile time into the
//! Lagrange-derived equations of motion as compiled Rust. The spec language is documented in
//! the workspace README ("The spec language").
//!
//! Layout (after thiserror's): the crate `model-syntax` parses the input into a
//! `model_spec::Spec` with the span of every item (`ast`) and checks and derives it (`valid`:
//! typed errors become `syn::Error`s at the offending token) — the same parser and checks
//! that read spec files at run time; `expand` here emits the items with `quote!`. Nothing
//! here is specific to one model.
//!
//! The generated code uses fully qualified paths into `::nalgebra`, `::solver` and
//! `::model_spec::runtime`: the crate invoking `model!` must depend on `nalgebra`, `solver`
//! and `model-spec`.
#![warn(missing_docs)]

mod expand;

use model_syntax::{Input, valid};

use proc_macro::TokenStream;

/// Expands a model spec into a parameter struct, a model struct with its first-order
/// equations of motion, and implementations of the solver's traits. See the README.
///
/// The spec is written inside the braces, or read from a spec file with slots after the
/// struct line: `include "FILE" { SLOT { tokens } .. }`, the path relative to the invoking
/// crate's `CARGO_MANIFEST_DIR` (see `model_syntax::include`); the expansion then also holds
/// an `include_str!` of the file, so that cargo rebuilds when it changes.
#[proc_macro]
pub fn model(input: TokenStream) -> TokenStream {
    let start = std::time::Instant::now();
    let input = proc_macro2::TokenStream::from(input);
    let out = model_syntax::parse_input(input).and_then(|input| match input {
        Input::Spec(m) => valid::check(&m).map(|r| (m, r, None)),
        Input::Include(inc) => {
            let dir = std::env::var_os("CARGO_MANIFEST_DIR").unwrap_or_default();
            let file = inc.file(std::path::Path::new(&dir));
            inc.resolve(std::path::Path::new(&dir))
                .map(|(m, r)| (m, r, Some(file)))
        }
    });
    match out {
        Ok((m, r, file)) => {
            let mut tokens = expand::expand(&m, &r);
            if let Some(file) = file {
                // Ties the crate's build to the file: cargo rebuilds when it changes.
                let path = file.display().to_string();
                tokens.extend(quote::quote! { const _: &str = ::core::include_str!(#path); });
            }
            dump(&m.ident.to_string(), &tokens, start.elapsed());
            tokens.into()
        }
        Err(e) => e.into_compile_error().into(),
    }
}

/// With `SHIMMY_MODEL_DUMP=<dir>` set at compile time, writes each model's expansion to
/// `<dir>/<Model>.rs` (run `rustfmt` on it to read it) and the time the macro took
/// (parse, derivation, expansion) to `<dir>/<Model>.time`, for measuring.
fn dump(name: &str, tokens: &proc_macro2::TokenStream, took: std::time::Duration) {
    if let Some(dir) = std::env::var_os("SHIMMY_MODEL_DUMP") {
        let dir = std::path::Path::new(&dir);
        // A failed debug dump must not fail the build.
        let _ = std::fs::write(dir.join(format!("{name}.rs")), tokens.to_string());
        let _ = std::fs::write(dir.join(format!("{name}.time")), format!("{took:?}\n"));
    }
}
