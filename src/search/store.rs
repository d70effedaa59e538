//! The files of a search directory: `manifest.json` (the settings the results belong to),
//! `search.jsonl` (one [`NetworkResult`] per line, appended as each network finishes, so an
//! interrupted run resumes) and `search.json` (the whole result, written at the end); and the
//! merge of shards.

use super::network::NetworkResult;
use super::settings::{MAX_ELEMENTS, SearchError, Shard};
use crate::report::write::write_atomic;
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::fs::{self, File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};

/// The JSON-lines results file in a search directory.
pub const RESULTS_FILE: &str = "search.jsonl";
/// The settings file in a search directory.
pub const MANIFEST_FILE: &str = "manifest.json";
/// The summary written when a search or merge completes.
pub const SUMMARY_FILE: &str = "search.json";

/// The settings that fix a search's results (everything but the parallelism).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// Largest element count.
    pub max_elements: usize,
    /// Run seed.
    pub seed: u64,
    /// Global-stage starts.
    pub starts: usize,
    /// Shard index (1-based).
    pub shard_index: usize,
    /// Shard count.
    pub shard_count: usize,
    /// t_settle limit (s).
    pub t_settle_max: f64,
    /// Second-peak bound (rad), if any.
    pub second_peak_max: Option<f64>,
    /// Spring, damper, inerter bounds.
    pub bounds: [(f64, f64); 3],
    /// Cap on the fastest mode (1/s).
    pub max_mode_rate: f64,
    /// Gear values set on every model.
    pub gear_values: Vec<(String, f64)>,
    /// Settling band reference as given (`paper`, `computed` or rad).
    pub band_ref: String,
}

impl Manifest {
    /// The settings in which `self` (what a folder holds) and `other` (what this run asks
    /// for) differ, each as `name (VALUE in the folder, VALUE now)`; the shard is compared
    /// only with `with_shard`.
    pub fn differences(&self, other: &Manifest, with_shard: bool) -> Vec<String> {
        let (Ok(serde_json::Value::Object(a)), Ok(serde_json::Value::Object(b))) =
            (serde_json::to_value(self), serde_json::to_value(other))
        else {
            return vec!["the manifest cannot be compared".into()];
        };
        a.iter()
            .filter(|(k, _)| with_shard || !k.starts_with("shard_"))
            .filter(|(k, v)| b.get(*k) != Some(*v))
            .map(|(k, v)| {
                let now = b.get(k).map_or("none".to_string(), |w| w.to_string());
                format!("{k} ({v} in the folder, {now} now)")
            })
            .collect()
    }

    /// The shard this manifest's folder holds, checked like `--shard`.
    pub fn shard(&self) -> Result<Shard, String> {
        Shard::new(self.shard_index, self.shard_count)
    }
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> SearchError + '_ {
    move |source| SearchError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// Reads a folder's manifest and checks what it says (an element count the search allows, a
/// shard with 1 ≤ I ≤ N ≤ [`super::settings::MAX_SHARDS`]): a hand-edited or foreign
/// manifest is refused, naming the file and the field, before anything is sized by it.
pub fn read_manifest(dir: &Path) -> Result<Manifest, SearchError> {
    let path = dir.join(MANIFEST_FILE);
    let text = fs::read_to_string(&path).map_err(io(&path))?;
    let m: Manifest = serde_json::from_str(&text).map_err(|e| SearchError::Corrupt {
        line: e.line(),
        column: e.column(),
        why: e.to_string(),
        path: path.clone(),
    })?;
    let bad = |why: String| SearchError::Mismatch {
        path: path.clone(),
        why,
    };
    if m.max_elements == 0 || m.max_elements > MAX_ELEMENTS {
        return Err(bad(format!(
            "max_elements must be 1 to {MAX_ELEMENTS}, got {}",
            m.max_elements
        )));
    }
    m.shard()
        .map_err(|why| bad(format!("shard_index/shard_count: {why}")))?;
    Ok(m)
}

/// One result line of a store, with where it is.
#[derive(Debug, Clone)]
pub struct Located {
    /// 1-based line in the results file.
    pub line: usize,
    /// The result.
    pub result: NetworkResult,
}

/// Reads every result line of `path` with its line number (a missing file is empty). Any line
/// that is not a result is an error naming its line and column: a results file is never
/// half-trusted.
pub fn read_located(path: &Path) -> Result<Vec<Located>, SearchError> {
    if !path.exists() {
        return Ok(Vec::new());
    }
    let text = fs::read_to_string(path).map_err(io(path))?;
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let r: NetworkResult = serde_json::from_str(line).map_err(|e| SearchError::Corrupt {
            path: path.to_path_buf(),
            line: i + 1,
            column: e.column(),
            why: e.to_string(),
        })?;
        out.push(Located {
            line: i + 1,
            result: r,
        });
    }
    Ok(out)
}

/// Reads every result line of `path` (see [`read_located`]).
pub fn read_results(path: &Path) -> Result<Vec<NetworkResult>, SearchError> {
    Ok(read_located(path)?.into_iter().map(|l| l.result).collect())
}

/// Checks the lines of one store against the enumeration `keys` (network i is `keys[i]`) and
/// the folder's `shard`; `seen` (network index → file and line) catches a network given twice,
/// in this file or an earlier one. The error names the file and line.
fn check_lines(
    path: &Path,
    lines: &[Located],
    keys: &[String],
    shard: Shard,
    seen: &mut HashMap<usize, (PathBuf, usize)>,
) -> Result<(), SearchError> {
    for l in lines {
        let (i, key) = (l.result.index, &l.result.key);
        let bad = |why: String| SearchError::BadLine {
            path: path.to_path_buf(),
            line: l.line,
            why,
        };
        match keys.get(i) {
            None => {
                return Err(bad(format!(
                    "network {i} ({key}) is not in this search's enumeration of {} networks",
                    keys.len()
                )));
            }
            Some(k) if k != key => {
                return Err(bad(format!(
                    "network {i} is {k} in this search's enumeration, the line says {key}"
                )));
            }
            Some(_) => {}
        }
        if !shard.contains(i) {
            return Err(bad(format!(
                "network {i} ({key}) belongs to shard {}/{}, not to this folder's {}/{}",
                i % shard.count + 1,
                shard.count,
                shard.index,
                shard.count
            )));
        }
        if let Some((p, line)) = seen.insert(i, (path.to_path_buf(), l.line)) {
            return Err(bad(format!(
                "network {i} ({key}) is already at {}:{line}",
                p.display()
            )));
        }
    }
    Ok(())
}

/// The canonical keys of the enumeration of 1..=`max_elements` elements, in order.
fn enumeration_keys(max_elements: usize) -> Vec<String> {
    super::networks(max_elements)
        .iter()
        .map(|n| n.key())
        .collect()
}

/// Prepares `dir` for a run with `manifest`: creates it, checks it is writable, and returns
/// the results already there (with `resume`) and the results file opened for appending.
/// Without `resume`, an existing non-empty results file is an error (never overwritten). With
/// it, the results must come with a manifest, the manifest must equal this run's (the error
/// lists every setting that differs), and every line must parse, be a network of this
/// enumeration and shard, and appear once (else `FILE:LINE`). `--resume` on a folder with no
/// results starts the search. Nothing is written before every check has passed; the manifest
/// is then written atomically.
pub fn prepare(
    dir: &Path,
    manifest: &Manifest,
    resume: bool,
) -> Result<(Vec<NetworkResult>, File), SearchError> {
    let unwritable = |source| SearchError::Unwritable {
        path: dir.to_path_buf(),
        source,
    };
    fs::create_dir_all(dir).map_err(unwritable)?;
    let results_path = dir.join(RESULTS_FILE);
    let manifest_path = dir.join(MANIFEST_FILE);
    let existing = read_located(&results_path)?;
    if !existing.is_empty() && !resume {
        return Err(SearchError::Mismatch {
            path: results_path,
            why: format!(
                "holds {} results already; pass --resume to continue that search or choose another --out",
                existing.len()
            ),
        });
    }
    if resume {
        let old = if manifest_path.exists() {
            Some(read_manifest(dir)?)
        } else {
            None
        };
        match old {
            None if !existing.is_empty() => {
                return Err(SearchError::Mismatch {
                    path: results_path,
                    why: format!(
                        "holds {} results but the folder has no {MANIFEST_FILE}: which search they belong to is unknown, so --resume cannot adopt them",
                        existing.len()
                    ),
                });
            }
            Some(old) => {
                let diff = old.differences(manifest, true);
                if !diff.is_empty() {
                    return Err(SearchError::Mismatch {
                        path: manifest_path,
                        why: format!(
                            "was written by a search with other settings; --resume needs the same ones: {}",
                            diff.join(", ")
                        ),
                    });
                }
            }
            None => {}
        }
        let shard = manifest
            .shard()
            .map_err(|why| SearchError::Setting(why.to_string()))?;
        let keys = enumeration_keys(manifest.max_elements);
        check_lines(&results_path, &existing, &keys, shard, &mut HashMap::new())?;
    }
    let file = OpenOptions::new()
        .create(true)
        .append(true)
        .open(&results_path)
        .map_err(unwritable)?;
    let text = serde_json::to_string_pretty(manifest).expect("a manifest serialises");
    write_atomic(&manifest_path, (text + "\n").as_bytes()).map_err(|e| {
        SearchError::Unwritable {
            path: e.path,
            source: e.source,
        }
    })?;
    Ok((existing.into_iter().map(|l| l.result).collect(), file))
}

/// Appends one result as one line (one write, flushed, so an interruption loses at most the
/// networks still running).
pub fn append(file: &mut File, result: &NetworkResult) -> std::io::Result<()> {
    let mut line = serde_json::to_string(result).expect("a result serialises");
    line.push('\n');
    file.write_all(line.as_bytes())?;
    file.flush()
}

/// Combines the shard directories `dirs` into the results of one run: the manifests must be
/// valid ([`read_manifest`]) and describe one search split into N shards, each present once
/// (the error lists the settings that differ); every line must be a network of that
/// enumeration, in its folder's shard, and appear once over all folders (else `FILE:LINE`);
/// together they must hold every network. Returned in enumeration order, with the manifest
/// of the whole search (shard 1/1).
pub fn merge(dirs: &[PathBuf]) -> Result<(Manifest, Vec<NetworkResult>), SearchError> {
    let Some(first) = dirs.first() else {
        return Err(SearchError::Setting(
            "merge needs at least one directory".into(),
        ));
    };
    let base = read_manifest(first)?;
    let keys = enumeration_keys(base.max_elements);
    let mut seen_shards = vec![false; base.shard_count];
    let mut seen = HashMap::new();
    let mut all: Vec<NetworkResult> = Vec::new();
    for dir in dirs {
        let m = read_manifest(dir)?;
        let path = dir.join(MANIFEST_FILE);
        let mut diff = base.differences(&m, false);
        if m.shard_count != base.shard_count {
            diff.push(format!(
                "shard_count ({} here, {} in {})",
                m.shard_count,
                base.shard_count,
                first.display()
            ));
        }
        if !diff.is_empty() {
            return Err(SearchError::Mismatch {
                path,
                why: format!(
                    "is not a shard of the same search as {}: {}",
                    first.display(),
                    diff.join(", ")
                ),
            });
        }
        // read_manifest checked 1 <= shard_index <= shard_count.
        if std::mem::replace(&mut seen_shards[m.shard_index - 1], true) {
            return Err(SearchError::Mismatch {
                path,
                why: format!("shard {}/{} given twice", m.shard_index, m.shard_count),
            });
        }
        let results_path = dir.join(RESULTS_FILE);
        let lines = read_located(&results_path)?;
        let shard = m
            .shard()
            .map_err(|why| SearchError::Setting(why.to_string()))?;
        check_lines(&results_path, &lines, &keys, shard, &mut seen)?;
        all.extend(lines.into_iter().map(|l| l.result));
    }
    if let Some(i) = seen_shards.iter().position(|s| !s) {
        return Err(SearchError::Setting(format!(
            "shard {}/{} is missing from the merge",
            i + 1,
            base.shard_count
        )));
    }
    all.sort_by_key(|r| r.index);
    let whole = Manifest {
        shard_index: 1,
        shard_count: 1,
        ..base
    };
    let n = keys.len();
    if all.len() != n {
        return Err(SearchError::Setting(format!(
            "the shards hold {} of the {n} networks: finish them (--resume) before merging",
            all.len()
        )));
    }
    Ok((whole, all))
}
