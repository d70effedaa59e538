//! Where a spec item was written: the numbering every error points back with.
//!
//! The lowest module of the spec data model: errors, expressions, devices and the spec all
//! carry an [`Origin`]; this module depends on none of them.

/// Identifies a spec item (for error reporting): the macro numbers the tokens it keeps spans
/// for; a run-time builder may use any numbering (e.g. all zero).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Default)]
pub struct Origin(pub u32);
