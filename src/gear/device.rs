//! Devices given at run time (`--device EXPR`): the spec's network grammar, read by the one
//! spec parser (`model_syntax::parse_device`, the grammar `model!` reads after
//! `network A to B:`),
//!
//! ```text
//! parallel := series ('|' series)*
//! series   := item ('+' item)*
//! item     := spring(e) | damper(e) | inerter(e) | node(name) | '(' parallel ')'
//! ```
//!
//! (`|` binds looser than `+`). Each `e` is a spec expression; its names are the device's
//! parameters. Errors name the column: `device expression, column 13: unknown device ...`.

pub use model_syntax::{Diagnostic, ParsedDevice};

/// Parses a device expression such as `spring(k) | damper(c) | inerter(b)`.
pub fn parse(text: &str) -> Result<ParsedDevice, Diagnostic> {
    model_syntax::parse_device(text)
}
