//! A [`TimeHistory`] as CSV (RFC 4180): a header `t,<name1>,<name2>,…` and one row per sample.
//!
//! Numbers are written in Rust's shortest round-trip form (plain decimals between 10⁻⁵ and 10¹⁶,
//! otherwise scientific, e.g. `1.5e-7`), so reading a file back gives the very same `f64`s.
//! Names containing a comma, a quote or a line break are quoted, quotes doubled.

use std::io::{self, Write};
use std::path::{Path, PathBuf};

use crate::study::experiment::{HistoryError, TimeHistory};

/// An error writing or reading CSV.
#[derive(Debug, thiserror::Error)]
pub enum CsvError {
    /// The file could not be written or read.
    #[error("cannot {action} '{}': {source}", .path.display())]
    Io {
        /// `"write"` or `"read"`.
        action: &'static str,
        /// The file.
        path: PathBuf,
        /// The operating system's reason.
        source: io::Error,
    },
    /// The text is not a time-history CSV.
    #[error("line {line}: {message}")]
    Parse {
        /// 1-based line.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// The columns do not form a valid time history.
    #[error("{0}")]
    History(#[from] HistoryError),
}

/// Writes `history` as CSV to any writer.
pub fn write<W: Write>(history: &TimeHistory, mut out: W) -> io::Result<()> {
    let mut header = String::from("t");
    for (name, _) in history.signals() {
        header.push(',');
        header.push_str(&quote(name));
    }
    writeln!(out, "{header}")?;
    let mut row = String::new();
    for (i, t) in history.t().iter().enumerate() {
        row.clear();
        row.push_str(&number(*t));
        for (_, values) in history.signals() {
            row.push(',');
            row.push_str(&number(values[i]));
        }
        writeln!(out, "{row}")?;
    }
    out.flush()
}

/// The CSV text of `history`.
pub fn to_string(history: &TimeHistory) -> String {
    let mut buf = Vec::new();
    write(history, &mut buf).expect("writing to a Vec cannot fail");
    String::from_utf8(buf).expect("CSV text is UTF-8")
}

/// Writes `history` as CSV to the file at `path`, atomically ([`super::write::write_atomic`]:
/// a reader never sees a half-written file, a failed write leaves the old one).
pub fn write_file(history: &TimeHistory, path: &Path) -> Result<(), CsvError> {
    super::write::write_atomic(path, to_string(history).as_bytes()).map_err(|e| CsvError::Io {
        action: "write",
        path: path.to_path_buf(),
        source: e.source,
    })
}

/// Parses CSV text as written by [`write()`]: a header whose first column is `t`, then rows of
/// numbers (blank lines at the end are ignored).
pub fn parse(text: &str) -> Result<TimeHistory, CsvError> {
    let mut lines = text.lines().enumerate().map(|(i, l)| (i + 1, l));
    let (_, header) = lines.next().ok_or_else(|| CsvError::Parse {
        line: 1,
        message: "empty input, expected a header 't,…'".into(),
    })?;
    let names = split_fields(header).map_err(|message| CsvError::Parse { line: 1, message })?;
    if names.first().map(String::as_str) != Some("t") {
        return Err(CsvError::Parse {
            line: 1,
            message: format!("the first column must be 't', found '{}'", names[0]),
        });
    }
    let mut columns: Vec<Vec<f64>> = vec![Vec::new(); names.len()];
    for (line, text) in lines {
        if text.trim().is_empty() {
            continue;
        }
        let fields: Vec<&str> = text.split(',').collect();
        if fields.len() != names.len() {
            return Err(CsvError::Parse {
                line,
                message: format!("{} fields, the header has {}", fields.len(), names.len()),
            });
        }
        for (column, field) in columns.iter_mut().zip(&fields) {
            let value = field.trim().parse::<f64>().map_err(|_| CsvError::Parse {
                line,
                message: format!("'{field}' is not a number"),
            })?;
            column.push(value);
        }
    }
    let mut columns = columns.into_iter();
    let mut history = TimeHistory::new(columns.next().unwrap_or_default())?;
    for (name, values) in names.into_iter().skip(1).zip(columns) {
        history.push(name, values)?;
    }
    Ok(history)
}

/// Reads a CSV file written by [`write_file`].
pub fn read_file(path: &Path) -> Result<TimeHistory, CsvError> {
    let text = std::fs::read_to_string(path).map_err(|source| CsvError::Io {
        action: "read",
        path: path.to_path_buf(),
        source,
    })?;
    parse(&text)
}

/// The shortest text that parses back to `v`, without an exponent for ordinary magnitudes.
fn number(v: f64) -> String {
    let magnitude = v.abs();
    if v == 0.0 || (1e-5..1e16).contains(&magnitude) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

fn quote(name: &str) -> String {
    if name.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", name.replace('"', "\"\""))
    } else {
        name.to_string()
    }
}

/// Splits a header line into fields, honouring RFC 4180 quotes.
fn split_fields(line: &str) -> Result<Vec<String>, String> {
    let mut fields = Vec::new();
    let mut chars = line.chars().peekable();
    loop {
        let mut field = String::new();
        if chars.peek() == Some(&'"') {
            chars.next();
            loop {
                match chars.next() {
                    Some('"') if chars.peek() == Some(&'"') => {
                        chars.next();
                        field.push('"');
                    }
                    Some('"') => break,
                    Some(c) => field.push(c),
                    None => return Err("unterminated quoted name in the header".into()),
                }
            }
            if !matches!(chars.peek(), None | Some(',')) {
                return Err(format!("text after the quoted name \"{field}\""));
            }
        } else {
            while let Some(&c) = chars.peek() {
                if c == ',' {
                    break;
                }
                field.push(c);
                chars.next();
            }
        }
        fields.push(field);
        if chars.next().is_none() {
            return Ok(fields);
        }
    }
}
