//! Spec files with slots, and `model! { .. include "FILE" { .. } }`: one spec written once in a
//! file and used both at compile time and at run time.
//!
//! A *template* is spec text in which a slot is a word of capitals and underscores between
//! at-signs (`@NAME@`, `@DEVICE@`). [`fill`] replaces every slot by its text and keeps, for
//! every character of the result, where it came from ([`Filled::place`]), so that a
//! diagnostic of the filled text points back at the template's `line:column` or into the slot.
//!
//! The macro form reads such a file at compile time:
//!
//! ```text
//! model_macros::model! {
//!     /// Doc comments of the generated struct.
//!     pub struct Fokker100S1;
//!     include "src/gear/fokker100-device.shimmy" {
//!         DEVICE_PARAMS { k = 1.85e5 [N m/rad] nonnegative, c = 7.40e3 positive, }
//!         DEVICE { spring(k) | damper(c) }
//!     }
//! }
//! ```
//!
//! The path is resolved against the invoking crate's `CARGO_MANIFEST_DIR`; `@NAME@` is the
//! struct's name and every other slot of the file must be given (and only those), each as its
//! name and a braced group of tokens. The filled text is parsed, validated and derived exactly
//! as a spec file is at run time ([`crate::text`]); a mistake in the file's own text is a
//! compile error at the path literal reading `FILE:line:col: message`, one in a slot's tokens a
//! compile error at that token. The macro emits an `include_str!` of the file so that cargo
//! rebuilds the crate when the file changes.

use std::ops::Range;
use std::path::{Path, PathBuf};

use model_spec::Reduced;
use proc_macro2::{Delimiter, Span, TokenStream, TokenTree};
use syn::{Attribute, Ident, LitStr, Visibility};

use crate::ast::Model;
use crate::diagnostic::{Diagnostic, Location};

/// The slot the macro fills with the struct's name.
pub const NAME_SLOT: &str = "NAME";

/// A slot of a template: its name and the byte range of `@NAME@` in the text.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Slot {
    /// The word between the at-signs.
    pub name: String,
    /// Where `@NAME@` stands, in bytes.
    pub range: Range<usize>,
}

/// The slots of `template`, in order of appearance (a name may appear more than once).
pub fn slots(template: &str) -> Vec<Slot> {
    let bytes = template.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'@' {
            let end = bytes[i + 1..]
                .iter()
                .position(|&b| !(b.is_ascii_uppercase() || b == b'_'))
                .map_or(bytes.len(), |n| i + 1 + n);
            if end > i + 1 && bytes.get(end) == Some(&b'@') {
                out.push(Slot {
                    name: template[i + 1..end].to_string(),
                    range: i..end + 1,
                });
                i = end + 1;
                continue;
            }
        }
        i += 1;
    }
    out
}

/// Why a template could not be filled.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum FillError {
    /// A slot of the template has no text.
    #[error("the slot `@{0}@` is not given")]
    Missing(String),
    /// A text was given for a slot the template does not have.
    #[error("the template has no slot `@{name}@` (its slots: {})", list(.slots))]
    Unknown {
        /// The name given.
        name: String,
        /// The template's slots.
        slots: Vec<String>,
    },
}

fn list(names: &[String]) -> String {
    if names.is_empty() {
        return "none".to_string();
    }
    names
        .iter()
        .map(|n| format!("`@{n}@`"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Where a character of a filled template came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Place {
    /// The template's own text, at this location (line 0: the end of the input).
    Template(Location),
    /// The text of the slot given as `values[slot]` to [`fill`], at this byte offset in it.
    Slot {
        /// The index of the slot's value.
        slot: usize,
        /// The byte offset within the slot's text.
        offset: usize,
    },
}

#[derive(Clone, Debug)]
enum Source {
    Template(usize),
    Slot(usize),
}

/// A filled template and the origin of each of its pieces.
#[derive(Clone, Debug)]
pub struct Filled {
    /// The text with every slot replaced.
    pub text: String,
    template: String,
    /// (start in `text`, where it came from), in order; each piece runs to the next's start.
    pieces: Vec<(usize, Source)>,
}

/// Replaces every slot of `template` by the text given for its name in `values`. Every slot
/// must be given, and nothing else.
pub fn fill(template: &str, values: &[(&str, &str)]) -> Result<Filled, FillError> {
    let found = slots(template);
    if let Some((name, _)) = values
        .iter()
        .find(|(name, _)| !found.iter().any(|s| s.name == *name))
    {
        let mut names: Vec<String> = Vec::new();
        for s in &found {
            if !names.contains(&s.name) {
                names.push(s.name.clone());
            }
        }
        return Err(FillError::Unknown {
            name: name.to_string(),
            slots: names,
        });
    }
    let mut text = String::with_capacity(template.len());
    let mut pieces = Vec::new();
    let mut at = 0;
    for s in &found {
        let Some(i) = values.iter().position(|(name, _)| *name == s.name) else {
            return Err(FillError::Missing(s.name.clone()));
        };
        pieces.push((text.len(), Source::Template(at)));
        text.push_str(&template[at..s.range.start]);
        pieces.push((text.len(), Source::Slot(i)));
        text.push_str(values[i].1);
        at = s.range.end;
    }
    pieces.push((text.len(), Source::Template(at)));
    text.push_str(&template[at..]);
    Ok(Filled {
        text,
        template: template.to_string(),
        pieces,
    })
}

/// The byte offset of `at` (line and character column from 1) in `text`, if it is in it.
fn offset_of(text: &str, at: Location) -> Option<usize> {
    if at.line == 0 {
        return None;
    }
    let mut start = 0;
    for _ in 1..at.line {
        start += text[start..].find('\n')? + 1;
    }
    let line = &text[start..];
    let line = &line[..line.find('\n').unwrap_or(line.len())];
    let column = line
        .char_indices()
        .nth(at.column.saturating_sub(1))
        .map_or(line.len(), |(b, _)| b);
    Some(start + column)
}

/// The location (line and character column from 1) of the byte offset `offset` of `text`.
fn location_of(text: &str, offset: usize) -> Location {
    let before = &text[..offset.min(text.len())];
    let line_start = before.rfind('\n').map_or(0, |n| n + 1);
    Location {
        line: before.matches('\n').count() + 1,
        column: before[line_start..].chars().count() + 1,
    }
}

impl Filled {
    /// Where the character at `at` of the filled text came from.
    pub fn place(&self, at: Location) -> Place {
        let Some(offset) = offset_of(&self.text, at) else {
            return Place::Template(Location::default());
        };
        // The last piece starting at or before the offset (an empty piece yields to the next).
        let i = self.pieces.partition_point(|(start, _)| *start <= offset);
        let (start, source) = &self.pieces[i.saturating_sub(1)];
        match source {
            Source::Template(from) => {
                Place::Template(location_of(&self.template, from + (offset - start)))
            }
            Source::Slot(slot) => Place::Slot {
                slot: *slot,
                offset: offset - start,
            },
        }
    }
}

/// `include "FILE" { SLOT { .. } .. }` after the struct line of a `model!` input.
pub struct Include {
    /// Outer attributes of the model struct (its doc comments).
    pub attrs: Vec<Attribute>,
    /// Its visibility.
    pub vis: Visibility,
    /// Its name (the file's `@NAME@`).
    pub ident: Ident,
    /// The file, as written (relative to the manifest directory).
    pub path: LitStr,
    /// Each given slot: its name and its tokens.
    pub slots: Vec<(Ident, TokenStream)>,
}

/// A slot's tokens as text, with the span of each top-level token and its byte range.
struct SlotText {
    text: String,
    tokens: Vec<(Range<usize>, Span)>,
    whole: Span,
}

impl SlotText {
    fn of(stream: &TokenStream, whole: Span) -> SlotText {
        let mut text = String::new();
        let mut tokens = Vec::new();
        for tt in stream.clone() {
            let start = text.len();
            text.push_str(&tt.to_string());
            tokens.push((start..text.len(), tt.span()));
            // Joint punctuation (`:` of `:=`) stays joint; everything else is spaced.
            if !matches!(&tt, TokenTree::Punct(p) if p.spacing() == proc_macro2::Spacing::Joint) {
                text.push(' ');
            }
        }
        SlotText {
            text,
            tokens,
            whole,
        }
    }

    fn span_at(&self, offset: usize) -> Span {
        self.tokens
            .iter()
            .find(|(r, _)| r.contains(&offset))
            .map_or(self.whole, |(_, s)| *s)
    }
}

/// Switches proc-macro2 to its own tokeniser while alive, so that text tokenised inside the
/// macro keeps its lines and columns (the compiler's would all be the call site's). It uses
/// `proc_macro2::fallback::force`, public but hidden from proc-macro2's docs (Cargo.lock pins
/// the version); only plain data (the spec and its locations) leaves the guarded region.
struct Fallback;

impl Fallback {
    fn force() -> Fallback {
        proc_macro2::fallback::force();
        Fallback
    }
}

impl Drop for Fallback {
    fn drop(&mut self) {
        proc_macro2::fallback::unforce();
    }
}

impl Include {
    /// The file's path: `path` joined to `manifest_dir`.
    pub fn file(&self, manifest_dir: &Path) -> PathBuf {
        manifest_dir.join(self.path.value())
    }

    /// Reads the file, fills its slots, parses, validates and derives it. The model carries
    /// this invocation's attributes, visibility and name; errors are at the path literal
    /// (`FILE:line:col: message`) or at the slot token they concern.
    pub fn resolve(&self, manifest_dir: &Path) -> syn::Result<(Model, Reduced)> {
        let shown = self.path.value();
        let here = self.path.span();
        let file = self.file(manifest_dir);
        let template = std::fs::read_to_string(&file)
            .map_err(|e| syn::Error::new(here, format!("{shown}: cannot read the spec: {e}")))?;
        let name = self.ident.to_string();
        if let Some((slot, _)) = self.slots.iter().find(|(s, _)| s == NAME_SLOT) {
            return Err(syn::Error::new(
                slot.span(),
                format!("`@{NAME_SLOT}@` is the struct's name; it cannot be given as a slot"),
            ));
        }
        let mut seen: Vec<String> = Vec::new();
        for (slot, _) in &self.slots {
            let s = slot.to_string();
            if seen.contains(&s) {
                return Err(syn::Error::new(
                    slot.span(),
                    format!("the slot `{s}` is given twice"),
                ));
            }
            seen.push(s);
        }
        let texts: Vec<SlotText> = self
            .slots
            .iter()
            .map(|(slot, tokens)| SlotText::of(tokens, slot.span()))
            .collect();
        let names: Vec<String> = self.slots.iter().map(|(s, _)| s.to_string()).collect();
        let mut values: Vec<(&str, &str)> = names
            .iter()
            .zip(&texts)
            .map(|(n, t)| (n.as_str(), t.text.as_str()))
            .collect();
        let has_name = slots(&template).iter().any(|s| s.name == NAME_SLOT);
        if has_name {
            values.push((NAME_SLOT, &name));
        }
        let filled = fill(&template, &values).map_err(|e| {
            let span = match &e {
                FillError::Unknown { name, .. } => self
                    .slots
                    .iter()
                    .find(|(s, _)| s == name)
                    .map_or(here, |(s, _)| s.span()),
                FillError::Missing(_) => here,
            };
            syn::Error::new(span, format!("{shown}: {e}"))
        })?;
        let locate = |d: &Diagnostic| -> syn::Error {
            let message = d.message();
            match d.location().map(|at| filled.place(at)) {
                Some(Place::Slot { slot, offset }) if slot < texts.len() => {
                    syn::Error::new(texts[slot].span_at(offset), message)
                }
                Some(Place::Slot { .. }) => syn::Error::new(self.ident.span(), message),
                Some(Place::Template(at)) if at.line > 0 => syn::Error::new(
                    here,
                    format!("{shown}:{}:{}: {message}", at.line, at.column),
                ),
                _ => syn::Error::new(here, format!("{shown}: at the end: {message}")),
            }
        };
        let parsed = {
            let _fallback = Fallback::force();
            crate::text::parse_named(&filled.text, &shown)
        }
        .map_err(|d| locate(&d))?;
        if parsed.spec.name != name {
            let at = parsed.location(parsed.spec.origin);
            return Err(syn::Error::new(
                here,
                format!(
                    "{shown}:{}:{}: the file names its model `{}`, not `{name}`; write `@{NAME_SLOT}@` there",
                    at.line, at.column, parsed.spec.name
                ),
            ));
        }
        let reduced = parsed.derive().map_err(|d| locate(&d))?;
        let model = Model {
            attrs: self.attrs.clone(),
            vis: self.vis.clone(),
            ident: self.ident.clone(),
            spec: parsed.spec,
            spans: Vec::new(),
        };
        Ok((model, reduced))
    }
}

/// Parses `include "FILE" { SLOT { .. } .. }` (after the struct line) into an [`Include`].
pub(crate) fn parse_include(
    input: syn::parse::ParseStream,
    attrs: Vec<Attribute>,
    vis: Visibility,
    ident: Ident,
) -> syn::Result<Include> {
    input.parse::<Ident>()?; // `include`, peeked by the caller
    let path: LitStr = input.parse()?;
    let mut slots = Vec::new();
    if input.peek(syn::token::Brace) {
        let content;
        syn::braced!(content in input);
        while !content.is_empty() {
            let slot: Ident = content.parse().map_err(|e| {
                syn::Error::new(e.span(), "expected a slot name, e.g. `DEVICE { .. }`")
            })?;
            let group: proc_macro2::Group = content
                .parse()
                .map_err(|e| syn::Error::new(e.span(), format!("expected `{slot} {{ .. }}`")))?;
            if group.delimiter() != Delimiter::Brace {
                return Err(syn::Error::new(
                    group.span(),
                    format!("expected `{slot} {{ .. }}`"),
                ));
            }
            slots.push((slot, group.stream()));
        }
    }
    if input.peek(syn::Token![;]) {
        input.parse::<syn::Token![;]>()?;
    }
    if !input.is_empty() {
        return Err(input.error(
            "nothing may follow an `include`: the spec is the file's, with its slots filled",
        ));
    }
    Ok(Include {
        attrs,
        vis,
        ident,
        path,
        slots,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const T: &str = "pub struct @NAME@;\nparams { a = 1.0, @P@\n b = 2.0 }\n";

    #[test]
    fn slots_are_found_in_order() {
        let s = slots(T);
        let names: Vec<&str> = s.iter().map(|s| s.name.as_str()).collect();
        assert_eq!(names, ["NAME", "P"]);
        assert_eq!(&T[s[1].range.clone()], "@P@");
        // An at-sign that does not close a word of capitals is text.
        assert!(slots("a @ b @lower@ @A b@").is_empty());
    }

    #[test]
    fn fill_maps_every_place_back() {
        let f = fill(T, &[("NAME", "Osc"), ("P", "k = 3.0,\nc = 4.0,")]).unwrap();
        assert_eq!(
            f.text,
            "pub struct Osc;\nparams { a = 1.0, k = 3.0,\nc = 4.0,\n b = 2.0 }\n"
        );
        let at = |line, column| f.place(Location { line, column });
        // `Osc` is the NAME slot's text; the `;` after it is the template's column 18.
        assert_eq!(at(1, 12), Place::Slot { slot: 0, offset: 0 });
        assert_eq!(
            at(1, 15),
            Place::Template(Location {
                line: 1,
                column: 18
            })
        );
        // `c` on the second line of the P slot's text: byte 9 of it.
        assert_eq!(at(3, 1), Place::Slot { slot: 1, offset: 9 });
        // `b` of the template's third line, shifted by the slot's extra line.
        assert_eq!(at(4, 2), Place::Template(Location { line: 3, column: 2 }));
        assert_eq!(at(0, 0), Place::Template(Location::default()));
    }

    #[test]
    fn fill_refuses_missing_and_unknown_slots() {
        assert_eq!(
            fill(T, &[("NAME", "Osc")]).unwrap_err(),
            FillError::Missing("P".into())
        );
        let e = fill(T, &[("NAME", "Osc"), ("P", ""), ("Q", "")]).unwrap_err();
        assert_eq!(
            e.to_string(),
            "the template has no slot `@Q@` (its slots: `@NAME@`, `@P@`)"
        );
    }
}
