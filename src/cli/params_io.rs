//! Parameter input for the command line: parameter files and `--set NAME=VALUE` overrides.
//!
//! A parameter file is a flat table of `name = number` pairs, in TOML or JSON:
//!
//! ```toml
//! sigma = 0.3732
//! C_Fa = 2.203e6
//! ```
//!
//! ```json
//! { "sigma": 0.3732, "C_Fa": 2.203e6 }
//! ```
//!
//! If the top level holds a table named `params` (`(params)` in TOML, `"params": {…}` in JSON),
//! only that table is read and the other top-level keys are ignored, so a file written by a
//! calibration can carry its provenance and residuals beside the values; a known parameter name
//! among those other keys is an error rather than silently ignored.
//!
//! This module knows no model: every function takes the list of known parameter names, and a
//! name outside it is an error that suggests the nearest known names. The nearness is the
//! optimal-string-alignment edit distance (insertions, deletions, substitutions and
//! transpositions of adjacent characters, each costing 1), computed case-insensitively.
//!
//! Every error is one [`ParamsError`], whose `Display` is a single line that names the offending
//! item and, for files, its `path:line:column` (1-based, columns counted in characters).
//!
//! ```
//! use std::path::Path;
//! use shimmy::params_io::{Format, apply_overrides, parse_sets, parse_str};
//!
//! let known = ["sigma", "k", "c"];
//! let mut params = parse_str("sigma = 0.3732\nk = 1.85e5\n", Format::Toml, Path::new("gear.toml"), &known)?;
//! apply_overrides(&mut params, &parse_sets(&["k=2e5"], &known)?);
//! assert_eq!(params, [("sigma".to_string(), 0.3732), ("k".to_string(), 2e5)]);
//!
//! let err = parse_str("sigm = 0.3", Format::Toml, Path::new("gear.toml"), &known).unwrap_err();
//! assert_eq!(err.to_string(), "gear.toml:1:1: unknown parameter 'sigm' (expected one of: sigma, k, c)");
//! # Ok::<(), shimmy::params_io::ParamsError>(())
//! ```

use std::fmt;
use std::path::{Path, PathBuf};

use serde::de::{Deserialize, Deserializer, MapAccess, Visitor};
use serde_json::value::RawValue;
use toml::de::{DeTable, DeValue};

/// An ordered list of `(name, value)` pairs, in the order they were given.
pub type ParamList = Vec<(String, f64)>;

/// The syntax of a parameter file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// TOML (`.toml`).
    Toml,
    /// JSON (`.json`).
    Json,
}

impl fmt::Display for Format {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Format::Toml => "TOML",
            Format::Json => "JSON",
        })
    }
}

/// Where a parameter value came from, for error messages.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Location {
    /// A position in a parameter file (1-based line and column, the column in characters).
    File {
        /// The file as the user named it.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// 1-based column, counted in characters.
        column: usize,
    },
    /// A `--set` argument, as given.
    Set {
        /// The argument text after `--set`.
        arg: String,
    },
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Location::File { path, line, column } => {
                write!(f, "{}:{line}:{column}", path.display())
            }
            Location::Set { arg } => write!(f, "--set {arg}"),
        }
    }
}

/// What is wrong with a `--set` argument.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum SetProblem {
    /// The argument has no `=`.
    MissingEquals,
    /// Nothing (or only blanks) before the `=`.
    EmptyName,
    /// The text after the `=` is not a number.
    BadNumber {
        /// The offending text.
        value: String,
    },
}

impl fmt::Display for SetProblem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SetProblem::MissingEquals => f.write_str("expected NAME=VALUE"),
            SetProblem::EmptyName => f.write_str("the parameter name before '=' is empty"),
            SetProblem::BadNumber { value } => write!(f, "'{value}' is not a number"),
        }
    }
}

/// An error reading parameters from a file or from `--set` arguments.
#[derive(Debug, thiserror::Error)]
pub enum ParamsError {
    /// The file could not be read.
    #[error("cannot read parameter file '{}': {source}", .path.display())]
    Read {
        /// The file as the user named it.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// The file is not valid TOML or JSON.
    #[error("{}:{line}:{column}: malformed {format} parameter file: {message}", .path.display())]
    Malformed {
        /// The file as the user named it.
        path: PathBuf,
        /// The syntax it was read as.
        format: Format,
        /// 1-based line of the error.
        line: usize,
        /// 1-based column of the error, in characters.
        column: usize,
        /// The parser's description.
        message: String,
    },
    /// The document is valid but its top level is not a table of names.
    #[error("{location}: expected a table of name = number pairs, found {found}")]
    NotATable {
        /// Where the top-level value starts.
        location: Location,
        /// What was found instead, e.g. "an array".
        found: String,
    },
    /// A parameter's value is not a number (a string, a table, …).
    #[error("{location}: parameter '{name}' must be a number, found {found}")]
    NotANumber {
        /// Where the value is.
        location: Location,
        /// The parameter.
        name: String,
        /// What was found instead, e.g. "a string".
        found: String,
    },
    /// A parameter's value is a number but not a finite one (NaN, ±∞, or out of range).
    #[error("{location}: parameter '{name}' is not a finite number ({value})")]
    NotFinite {
        /// Where the value is.
        location: Location,
        /// The parameter.
        name: String,
        /// The value as written.
        value: String,
    },
    /// A name that is not a known parameter.
    #[error("{location}: {}", unknown_name_message("parameter", .name, .known))]
    Unknown {
        /// Where the name is.
        location: Location,
        /// The unknown name.
        name: String,
        /// The nearest known names (possibly empty), nearest first.
        suggestions: Vec<String>,
        /// Every known name, for the message when there is no near one.
        known: Vec<String>,
    },
    /// The same parameter is given twice in one source.
    #[error("{location}: parameter '{name}' is given twice (first at {first})")]
    Duplicate {
        /// Where the second occurrence is.
        location: Location,
        /// The parameter.
        name: String,
        /// Where the first occurrence is.
        first: Location,
    },
    /// A parameter name at the top level of a file whose parameters are in a `params` table
    /// (it would be ignored).
    #[error(
        "{location}: parameter '{name}' is outside the params table, where it would be ignored"
    )]
    OutsideParams {
        /// Where the name is.
        location: Location,
        /// The parameter.
        name: String,
    },
    /// A `--set` argument that is not `NAME=VALUE` with a number.
    #[error("malformed --set '{arg}': {problem}")]
    MalformedSet {
        /// The argument text after `--set`.
        arg: String,
        /// What is wrong with it.
        problem: SetProblem,
    },
}

/// Chooses the syntax of a parameter file: by extension (`.toml`, `.json`, case-insensitive),
/// otherwise JSON if the first non-blank character is `{`, else TOML.
pub fn detect_format(path: &Path, text: &str) -> Format {
    match path
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase())
        .as_deref()
    {
        Some("toml") => Format::Toml,
        Some("json") => Format::Json,
        _ if text.trim_start().starts_with('{') => Format::Json,
        _ => Format::Toml,
    }
}

/// Reads a parameter file and returns its `(name, value)` pairs in file order.
///
/// The syntax is chosen by [`detect_format`]. Every name must be in `known` (exact,
/// case-sensitive match); every value must be a finite number.
pub fn load_file<K: AsRef<str>>(path: &Path, known: &[K]) -> Result<ParamList, ParamsError> {
    let text = std::fs::read_to_string(path).map_err(|source| ParamsError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    // A UTF-8 byte-order mark (as some Windows editors write) is not part of the content.
    let text = text.strip_prefix('\u{feff}').unwrap_or(&text);
    parse_str(text, detect_format(path, text), path, known)
}

/// Parses the text of a parameter file; `path` is used only in error messages.
pub fn parse_str<K: AsRef<str>>(
    text: &str,
    format: Format,
    path: &Path,
    known: &[K],
) -> Result<ParamList, ParamsError> {
    let file = SourceText { text, path };
    let Entries { entries, outside } = match format {
        Format::Toml => toml_entries(&file)?,
        Format::Json => json_entries(&file)?,
    };
    if let Some((name, offset)) = outside
        .into_iter()
        .find(|(n, _)| known.iter().any(|k| k.as_ref() == n))
    {
        return Err(ParamsError::OutsideParams {
            location: file.location(offset),
            name,
        });
    }
    let mut out: ParamList = Vec::with_capacity(entries.len());
    let mut first_offsets: Vec<usize> = Vec::with_capacity(entries.len());
    for entry in entries {
        if let Some(i) = out.iter().position(|(n, _)| *n == entry.name) {
            return Err(ParamsError::Duplicate {
                location: file.location(entry.key_offset),
                name: entry.name,
                first: file.location(first_offsets[i]),
            });
        }
        check_known(&entry.name, known, || file.location(entry.key_offset))?;
        let location = || file.location(entry.value_offset);
        let value = match entry.value {
            FileValue::Number(raw) => finite_number(&raw, &entry.name, location)?,
            FileValue::Other(found) => {
                return Err(ParamsError::NotANumber {
                    location: location(),
                    name: entry.name,
                    found,
                });
            }
        };
        first_offsets.push(entry.key_offset);
        out.push((entry.name, value));
    }
    Ok(out)
}

/// Parses one `--set NAME=VALUE` argument (blanks around the name and the value are ignored).
pub fn parse_set<K: AsRef<str>>(arg: &str, known: &[K]) -> Result<(String, f64), ParamsError> {
    let malformed = |problem| ParamsError::MalformedSet {
        arg: arg.to_string(),
        problem,
    };
    let (name, value) = arg
        .split_once('=')
        .ok_or_else(|| malformed(SetProblem::MissingEquals))?;
    let (name, value) = (name.trim(), value.trim());
    if name.is_empty() {
        return Err(malformed(SetProblem::EmptyName));
    }
    let location = || Location::Set {
        arg: arg.to_string(),
    };
    check_known(name, known, location)?;
    let number: f64 = value.parse().map_err(|_| {
        malformed(SetProblem::BadNumber {
            value: value.to_string(),
        })
    })?;
    if !number.is_finite() {
        return Err(ParamsError::NotFinite {
            location: location(),
            name: name.to_string(),
            value: value.to_string(),
        });
    }
    Ok((name.to_string(), number))
}

/// Parses several `--set` arguments, in order; the same name twice is an error.
pub fn parse_sets<S: AsRef<str>, K: AsRef<str>>(
    args: &[S],
    known: &[K],
) -> Result<ParamList, ParamsError> {
    let mut out: ParamList = Vec::with_capacity(args.len());
    for (i, arg) in args.iter().enumerate() {
        let (name, value) = parse_set(arg.as_ref(), known)?;
        if let Some(first) = out.iter().position(|(n, _)| *n == name) {
            return Err(ParamsError::Duplicate {
                location: Location::Set {
                    arg: args[i].as_ref().to_string(),
                },
                name,
                first: Location::Set {
                    arg: args[first].as_ref().to_string(),
                },
            });
        }
        out.push((name, value));
    }
    Ok(out)
}

/// Applies overrides (e.g. `--set` values) on top of a base list (e.g. a file's): a name already
/// in `base` gets the new value in place, a new name is appended.
pub fn apply_overrides(base: &mut ParamList, overrides: &[(String, f64)]) {
    for (name, value) in overrides {
        match base.iter_mut().find(|(n, _)| n == name) {
            Some(slot) => slot.1 = *value,
            None => base.push((name.clone(), *value)),
        }
    }
}

/// The known names nearest to `name`, at most three: a case-only match first, then
/// completions (prefix matches), then by edit distance, ties in the order of `known`.
///
/// A known name qualifies if one name is a case-insensitive prefix of the other and the shorter
/// has at least three characters, or if its case-insensitive edit distance to `name` is at most
/// `max(1, len / 3)` (len in characters of `name`) and no other known name is nearer. So a name
/// that differs only in case (distance 0) is the only suggestion besides prefix matches.
pub fn suggest<K: AsRef<str>>(name: &str, known: &[K]) -> Vec<String> {
    model_spec::suggest::suggest(name, known)
}

/// A one-line message for an unknown name of some kind, e.g.
/// `unknown parameter 'sigm' (did you mean 'sigma'?)` or
/// `unknown layout 's3' (expected one of: default, s1, s2)`.
///
/// Short lists (at most eight names) are always given in full; for longer ones the nearest names
/// from [`suggest`] are given, or the full list if none is near.
pub fn unknown_name_message<K: AsRef<str>>(kind: &str, name: &str, known: &[K]) -> String {
    const SHORT_LIST: usize = 8;
    let suggestions = suggest(name, known);
    if known.len() > SHORT_LIST && !suggestions.is_empty() {
        let quoted: Vec<String> = suggestions.iter().map(|s| format!("'{s}'")).collect();
        let alternatives = match quoted.as_slice() {
            [one] => one.clone(),
            [init @ .., last] => format!("{} or {last}", init.join(", ")),
            [] => unreachable!("suggestions is not empty"),
        };
        format!("unknown {kind} '{name}' (did you mean {alternatives}?)")
    } else {
        let all: Vec<&str> = known.iter().map(|k| k.as_ref()).collect();
        format!(
            "unknown {kind} '{name}' (expected one of: {})",
            all.join(", ")
        )
    }
}

fn check_known<K: AsRef<str>>(
    name: &str,
    known: &[K],
    location: impl FnOnce() -> Location,
) -> Result<(), ParamsError> {
    if known.iter().any(|k| k.as_ref() == name) {
        return Ok(());
    }
    Err(ParamsError::Unknown {
        location: location(),
        name: name.to_string(),
        suggestions: suggest(name, known),
        known: known.iter().map(|k| k.as_ref().to_string()).collect(),
    })
}

/// Parses a number as written in a file (TOML float or integer text, JSON number text).
fn finite_number(
    raw: &RawNumber,
    name: &str,
    location: impl FnOnce() -> Location,
) -> Result<f64, ParamsError> {
    let value = match raw {
        RawNumber::Decimal(text) => text.parse::<f64>().ok(),
        RawNumber::Integer { digits, radix: 10 } => digits.parse::<f64>().ok(),
        RawNumber::Integer { digits, radix } => {
            i128::from_str_radix(digits, *radix).ok().map(|i| i as f64)
        }
    };
    match value {
        Some(v) if v.is_finite() => Ok(v),
        _ => Err(ParamsError::NotFinite {
            location: location(),
            name: name.to_string(),
            value: raw.text().to_string(),
        }),
    }
}

/// A file's text with its name, to turn byte offsets into locations.
struct SourceText<'a> {
    text: &'a str,
    path: &'a Path,
}

impl SourceText<'_> {
    /// 1-based line and character column of a byte offset.
    fn line_column(&self, offset: usize) -> (usize, usize) {
        let mut offset = offset.min(self.text.len());
        while !self.text.is_char_boundary(offset) {
            offset -= 1;
        }
        let before = &self.text[..offset];
        let line_start = before.rfind('\n').map_or(0, |i| i + 1);
        let line = before.matches('\n').count() + 1;
        let column = before[line_start..].chars().count() + 1;
        (line, column)
    }

    fn location(&self, offset: usize) -> Location {
        let (line, column) = self.line_column(offset);
        Location::File {
            path: self.path.to_path_buf(),
            line,
            column,
        }
    }

    fn malformed(&self, format: Format, offset: usize, message: String) -> ParamsError {
        let (line, column) = self.line_column(offset);
        ParamsError::Malformed {
            path: self.path.to_path_buf(),
            format,
            line,
            column,
            message,
        }
    }

    /// Byte offset of `part`, a slice of the text (as serde_json's raw values are).
    fn offset_in(&self, part: &str) -> usize {
        let offset = (part.as_ptr() as usize).wrapping_sub(self.text.as_ptr() as usize);
        debug_assert!(offset <= self.text.len(), "a slice of the file's text");
        offset.min(self.text.len())
    }

    /// Byte offset of a 1-based line and 1-based byte column (serde_json's positions).
    fn offset_of(&self, line: usize, byte_column: usize) -> usize {
        let line_start: usize = self
            .text
            .split_inclusive('\n')
            .take(line.saturating_sub(1))
            .map(str::len)
            .sum();
        line_start + byte_column.saturating_sub(1)
    }
}

/// A number's text as written.
enum RawNumber {
    /// Decimal text accepted by `f64::from_str` (including `inf`, `nan`).
    Decimal(String),
    /// Integer digits in a radix (TOML's `0x`, `0o`, `0b` integers).
    Integer { digits: String, radix: u32 },
}

impl RawNumber {
    fn text(&self) -> &str {
        match self {
            RawNumber::Decimal(t) => t,
            RawNumber::Integer { digits, .. } => digits,
        }
    }
}

enum FileValue {
    Number(RawNumber),
    /// Not a number: what it is, with an article ("a string").
    Other(String),
}

/// A file's parameter entries, and in `params`-table mode the other top-level keys (name,
/// byte offset), which must not be parameter names.
struct Entries {
    entries: Vec<Entry>,
    outside: Vec<(String, usize)>,
}

/// One `name = value` entry of a file, with byte offsets of its key and value.
struct Entry {
    name: String,
    key_offset: usize,
    value_offset: usize,
    value: FileValue,
}

/// A parser message on one line.
fn one_line(message: &str) -> String {
    message.split_whitespace().collect::<Vec<_>>().join(" ")
}

const PARAMS_TABLE: &str = "params";

fn toml_entries(file: &SourceText<'_>) -> Result<Entries, ParamsError> {
    let root = DeTable::parse(file.text).map_err(|e| {
        let offset = e.span().map_or(0, |s| s.start);
        toml_duplicate(file, e.span().unwrap_or(0..0), e.message())
            .unwrap_or_else(|| file.malformed(Format::Toml, offset, one_line(e.message())))
    })?;
    let root = root.get_ref();
    let params = root
        .iter()
        .find(|(k, _)| k.get_ref() == PARAMS_TABLE)
        .and_then(|(_, v)| v.get_ref().as_table());
    let outside = match params {
        Some(_) => root
            .keys()
            .filter(|k| k.get_ref() != PARAMS_TABLE)
            .map(|k| (k.get_ref().to_string(), k.span().start))
            .collect(),
        None => Vec::new(),
    };
    let table = params.unwrap_or(root);
    let mut entries: Vec<Entry> = table
        .iter()
        .map(|(key, value)| Entry {
            name: key.get_ref().to_string(),
            key_offset: key.span().start,
            value_offset: value.span().start,
            value: match value.get_ref() {
                DeValue::Float(f) => FileValue::Number(RawNumber::Decimal(f.as_str().to_string())),
                DeValue::Integer(i) => FileValue::Number(RawNumber::Integer {
                    digits: i.as_str().to_string(),
                    radix: i.radix(),
                }),
                DeValue::String(_) => FileValue::Other("a string".into()),
                DeValue::Boolean(_) => FileValue::Other("a boolean".into()),
                DeValue::Datetime(_) => FileValue::Other("a date-time".into()),
                DeValue::Array(_) => FileValue::Other("an array".into()),
                DeValue::Table(_) => FileValue::Other("a table".into()),
            },
        })
        .collect();
    // The parser's map is sorted by name; the user wants file order.
    entries.sort_by_key(|e| e.key_offset);
    Ok(Entries { entries, outside })
}

/// The TOML parser reports a duplicate key as a syntax error at the second occurrence; turn it
/// into [`ParamsError::Duplicate`] with both positions when the key is a top-level or `(params)`
/// name (the recovered parse keeps the first occurrence).
fn toml_duplicate(
    file: &SourceText<'_>,
    span: std::ops::Range<usize>,
    message: &str,
) -> Option<ParamsError> {
    if !message.starts_with("duplicate key") {
        return None;
    }
    let offset = span.start;
    let name = file.text.get(span)?.trim_matches(['"', '\'']);
    let (recovered, _) = DeTable::parse_recoverable(file.text);
    let root = recovered.get_ref();
    let params = root
        .iter()
        .find(|(k, _)| k.get_ref() == PARAMS_TABLE)
        .and_then(|(_, v)| v.get_ref().as_table());
    let (key, _) = [Some(root), params]
        .into_iter()
        .flatten()
        .flat_map(|t| t.iter())
        .filter(|(k, _)| k.span().start < offset && k.get_ref() == name)
        .max_by_key(|(k, _)| k.span().start)?;
    Some(ParamsError::Duplicate {
        location: file.location(offset),
        name: key.get_ref().to_string(),
        first: file.location(key.span().start),
    })
}

fn json_entries(file: &SourceText<'_>) -> Result<Entries, ParamsError> {
    // serde_json checks the syntax and gives its position. The document is read as raw values:
    // serde_json converts no number (so an out-of-range number like 1e400 reaches our own check
    // as "not finite"), and every raw value is a slice of `file.text`, so its offset is where
    // the parser found it.
    let root: &RawValue = serde_json::from_str(file.text).map_err(|e| {
        let offset = file.offset_of(e.line(), e.column());
        let message = e.to_string();
        // serde_json appends " at line L column C"; our prefix already says where.
        let message = match message.rfind(" at line ") {
            Some(i) => message[..i].to_string(),
            None => message,
        };
        file.malformed(Format::Json, offset, one_line(&message))
    })?;
    let Some(root_members) = json_members(root) else {
        return Err(ParamsError::NotATable {
            location: file.location(file.offset_in(root.get())),
            found: json_kind(root).to_string(),
        });
    };
    let root_members = json_named(file, root_members)?;
    let mut tables = root_members.iter().filter(|m| m.key == PARAMS_TABLE);
    let params = tables.next();
    // serde_json's maps (and most readers) would keep the last of two `params` objects silently.
    if let (Some(first), Some(second)) = (params, tables.next()) {
        return Err(ParamsError::Duplicate {
            location: file.location(second.key_offset),
            name: PARAMS_TABLE.to_string(),
            first: file.location(first.key_offset),
        });
    }
    let params = params.and_then(|p| json_members(p.value));
    let (members, outside) = match params {
        Some(inner) => {
            let outside = root_members
                .iter()
                .filter(|m| m.key != PARAMS_TABLE)
                .map(|m| (m.key.clone(), m.key_offset))
                .collect();
            (json_named(file, inner)?, outside)
        }
        None => (root_members, Vec::new()),
    };
    let entries = members
        .into_iter()
        .map(|m| {
            let value = match json_kind(m.value) {
                "a number" => FileValue::Number(RawNumber::Decimal(m.value.get().to_string())),
                other => FileValue::Other(other.to_string()),
            };
            Entry {
                name: m.key,
                key_offset: m.key_offset,
                value_offset: file.offset_in(m.value.get()),
                value,
            }
        })
        .collect();
    Ok(Entries { entries, outside })
}

/// The members of a JSON object as written: every one in order, duplicates kept (a map would
/// keep only the last), keys and values as raw slices of the document.
struct JsonMembers<'a>(Vec<(&'a RawValue, &'a RawValue)>);

impl<'de> Deserialize<'de> for JsonMembers<'de> {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct Members;
        impl<'de> Visitor<'de> for Members {
            type Value = JsonMembers<'de>;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("an object")
            }
            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Self::Value, A::Error> {
                let mut members = Vec::new();
                while let Some(member) = map.next_entry()? {
                    members.push(member);
                }
                Ok(JsonMembers(members))
            }
        }
        deserializer.deserialize_map(Members)
    }
}

/// The members of `value` if it is an object (`None` otherwise).
fn json_members(value: &RawValue) -> Option<Vec<(&RawValue, &RawValue)>> {
    if json_kind(value) != "an object" {
        return None;
    }
    // The slice is valid JSON already, so an object always reads.
    serde_json::from_str::<JsonMembers<'_>>(value.get())
        .ok()
        .map(|m| m.0)
}

/// One member of a JSON object: its key (unescaped) and where it is.
struct JsonMember<'a> {
    key: String,
    key_offset: usize,
    value: &'a RawValue,
}

/// The members with their keys unescaped and located.
fn json_named<'a>(
    file: &SourceText<'_>,
    members: Vec<(&'a RawValue, &'a RawValue)>,
) -> Result<Vec<JsonMember<'a>>, ParamsError> {
    members
        .into_iter()
        .map(|(key, value)| {
            let key_offset = file.offset_in(key.get());
            let key = serde_json::from_str::<String>(key.get())
                .map_err(|e| file.malformed(Format::Json, key_offset, one_line(&e.to_string())))?;
            Ok(JsonMember {
                key,
                key_offset,
                value,
            })
        })
        .collect()
}

/// The kind of a JSON value (already checked by serde_json) from its first character, with an
/// article.
fn json_kind(value: &RawValue) -> &'static str {
    match value.get().as_bytes().first() {
        Some(b'"') => "a string",
        Some(b'{') => "an object",
        Some(b'[') => "an array",
        Some(b't' | b'f') => "a boolean",
        Some(b'n') => "null",
        Some(_) => "a number",
        None => "nothing",
    }
}
