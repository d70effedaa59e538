//! Specs read at run time: the text of a spec file (exactly what is written inside
//! `model! { … }`) tokenised by proc-macro2, parsed by [`crate::ast`], validated and derived by
//! [`crate::valid`], with every error reported as `FILE:line:col: message`.

use std::path::Path;
use std::str::FromStr;

use model_spec::runtime::ParamError;
use model_spec::spec::Origin;
use model_spec::{Reduced, Spec, SpecError};
use proc_macro2::{TokenStream, TokenTree};

use crate::diagnostic::{Cause, Diagnostic, Location};

/// The deepest nesting of `()`, `[]`, `{}` a spec text may have. Real specs nest a few levels;
/// the limit keeps the recursive-descent parser and the derivation far from stack overflow
/// on hostile input.
pub const MAX_NESTING: usize = 64;

/// The file name [`parse_spec`] reports for text that has none.
pub const NO_FILE: &str = "<spec>";

/// A spec parsed from text, with the location of every item its origins refer to.
#[derive(Clone, Debug)]
pub struct ParsedSpec {
    /// The spec.
    pub spec: Spec,
    /// The file it was read from, as named by the caller (for diagnostics).
    pub file: String,
    /// `locations[origin.0]` is where the item with that origin was written.
    locations: Vec<Location>,
}

/// Parses spec text; diagnostics name the file [`NO_FILE`].
pub fn parse_spec(text: &str) -> Result<ParsedSpec, Diagnostic> {
    parse_named(text, NO_FILE)
}

/// Parses spec text read from `file` (used only in diagnostics).
pub fn parse_named(text: &str, file: &str) -> Result<ParsedSpec, Diagnostic> {
    let tokens = TokenStream::from_str(text).map_err(|e| Diagnostic::Spec {
        file: file.to_string(),
        location: Location::of(e.span()),
        cause: Cause::Syntax(format!("cannot split the text into tokens: {e}")),
    })?;
    check_nesting(&tokens, file)?;
    let model = crate::ast::parse(tokens).map_err(|e| Diagnostic::syntax(file, &e))?;
    Ok(ParsedSpec {
        locations: model.spans.iter().map(|&s| Location::of(s)).collect(),
        spec: model.spec,
        file: file.to_string(),
    })
}

/// The largest spec file read (bytes): real specs are a few kB; the bound keeps an endless
/// input (`/dev/zero`) from filling memory.
pub const MAX_SPEC_BYTES: u64 = 4 << 20;

/// Reads and parses a spec file; diagnostics name it as `path` is written. Only a regular
/// file of at most [`MAX_SPEC_BYTES`] is read: a FIFO would block the open, a device or
/// directory is no spec.
pub fn load_file(path: &Path) -> Result<ParsedSpec, Diagnostic> {
    use std::io::Read;
    let file = path.display().to_string();
    let io = |source| Diagnostic::Io {
        file: file.clone(),
        source,
    };
    let refuse = |why: String| io(std::io::Error::new(std::io::ErrorKind::InvalidInput, why));
    // Checked before opening: opening a FIFO waits for a writer.
    let meta = std::fs::metadata(path).map_err(io)?;
    if !meta.file_type().is_file() {
        return Err(refuse("not a regular file".to_string()));
    }
    let mut bytes = Vec::new();
    std::fs::File::open(path)
        .map_err(io)?
        .take(MAX_SPEC_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(io)?;
    if bytes.len() as u64 > MAX_SPEC_BYTES {
        return Err(refuse(format!("larger than {MAX_SPEC_BYTES} bytes")));
    }
    let text = String::from_utf8(bytes)
        .map_err(|_| refuse("stream did not contain valid UTF-8".to_string()))?;
    parse_named(&text, &file)
}

/// Reads, parses and derives a spec file: the whole run-time path in one call.
pub fn derive_file(path: &Path) -> Result<(ParsedSpec, Reduced), Diagnostic> {
    let parsed = load_file(path)?;
    let reduced = parsed.derive()?;
    Ok((parsed, reduced))
}

fn check_nesting(tokens: &TokenStream, file: &str) -> Result<(), Diagnostic> {
    match too_deep(tokens) {
        None => Ok(()),
        Some(open) => Err(Diagnostic::Spec {
            file: file.to_string(),
            location: Location::of(open),
            cause: Cause::Syntax(format!("brackets nest deeper than {MAX_NESTING} levels")),
        }),
    }
}

/// The opening bracket of the first group nested deeper than [`MAX_NESTING`], if any.
pub(crate) fn too_deep(tokens: &TokenStream) -> Option<proc_macro2::Span> {
    // Iterative, so that the check itself cannot overflow the stack.
    let mut stack: Vec<(proc_macro2::token_stream::IntoIter, usize)> =
        vec![(tokens.clone().into_iter(), 0)];
    while let Some((mut it, depth)) = stack.pop() {
        let Some(t) = it.next() else { continue };
        stack.push((it, depth));
        let TokenTree::Group(g) = t else { continue };
        if depth >= MAX_NESTING {
            return Some(g.span_open());
        }
        stack.push((g.stream().into_iter(), depth + 1));
    }
    None
}

impl ParsedSpec {
    /// Where the item with this origin was written (the model's name if the origin is not
    /// one the parser numbered, e.g. an item added by a program).
    pub fn location(&self, origin: Origin) -> Location {
        self.locations
            .get(origin.0 as usize)
            .or_else(|| self.locations.first())
            .copied()
            .unwrap_or_default()
    }

    /// A spec error of this spec, located at its token.
    pub fn diagnose(&self, e: SpecError) -> Diagnostic {
        Diagnostic::Spec {
            file: self.file.clone(),
            location: self.location(e.origin()),
            cause: Cause::Spec(e),
        }
    }

    /// Validates and derives the equations of motion, exactly as `model!` does at compile
    /// time.
    pub fn derive(&self) -> Result<Reduced, Diagnostic> {
        crate::valid::derive(&self.spec).map_err(|e| self.diagnose(e))
    }

    /// The default parameter values, in declaration order (the `base` of
    /// [`Reduced::state_matrix_at`] and [`Reduced::rhs_at`]).
    pub fn defaults(&self) -> Vec<f64> {
        self.spec.params.iter().map(|p| p.default).collect()
    }

    /// Checks parameter values given in declaration order: each finite and within its
    /// declared bound (`positive`, `nonnegative`), as a compiled model's `validate` does.
    pub fn check_values(&self, values: &[f64]) -> Result<(), ParamError> {
        let params = &self.spec.params;
        if values.len() != params.len() {
            return Err(ParamError::Count {
                expected: params.len(),
                got: values.len(),
            });
        }
        for (p, &v) in params.iter().zip(values) {
            model_spec::runtime::check_bounded(&p.name, v, p.bound())?;
        }
        Ok(())
    }
}
