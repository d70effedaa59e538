//! # model-syntax
//!
//! The one grammar of shimmy's spec language, and its one parser: the `model!` macro of
//! `model-macros` calls it on its input tokens at compile time, and a program calls it on the
//! text of a spec file at run time ([`load_file`], [`parse_spec`]). Both run the same
//! validation and derivation ([`valid::derive`]), so a mistake gives the same message either
//! way: as a compile error at the token, or as `FILE:line:col: message` ([`Diagnostic`]).
//!
//! A spec file holds exactly what is written inside `model! { … }`:
//!
//! ```text
//! pub struct Osc;
//! params { m = 1.0 [kg] positive, k = 4.0 [N/m], c = 0.1 [N s/m] nonnegative }
//! coordinates { q }
//! mass m on q;
//! spring k on q;
//! damper c on q;
//! ```
//!
//! Layout (after thiserror's, data flowing one way): [`ast`] parses tokens into a
//! `model_spec::Spec` with the span of every item its origins number, [`valid`] checks and
//! derives it, [`text`] reads spec text (tokenised by proc-macro2 with `span-locations`, which
//! gives every token its line and column), [`device`] reads a device expression on its own
//! (the network grammar after `network A to B:`, e.g. a command line's `--device`),
//! [`diagnostic`] renders located errors, [`mod@include`] fills a spec file's slots (`@NAME@`) and
//! reads one into `model!` at compile time (`include "FILE" { SLOT { .. } }`). The
//! macro's code generation lives in `model-macros`.
#![warn(missing_docs)]

pub mod ast;
pub mod device;
pub mod diagnostic;
pub mod include;
pub mod text;
pub mod valid;

pub use ast::{Input, Model, parse, parse_input};
pub use device::{ParsedDevice, parse_device};
pub use diagnostic::{Cause, Diagnostic, Location};
pub use text::{ParsedSpec, derive_file, load_file, parse_named, parse_spec};
