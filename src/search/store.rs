//! The files of a search directory: `manifest.json` (the settings the results belong to),
//! `search.jsonl` (one [`NetworkResult`] per line, appended as each network finishes, so an
//! interrupted run resumes) and `search.json` (the whole result, written at the end); and the
//! merge of shards.

use super::network::NetworkResult;
use super::settings::SearchError;
use serde::{Deserialize, Serialize};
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
    /// Whether two manifests describe the same search apart from the shard.
    pub fn same_search(&self, other: &Manifest) -> bool {
        Manifest {
            shard_index: 0,
            shard_count: 0,
            ..self.clone()
        } == Manifest {
            shard_index: 0,
            shard_count: 0,
            ..other.clone()
        }
    }
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> SearchError + '_ {
    move |source| SearchError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// Reads a manifest.
pub fn read_manifest(dir: &Path) -> Result<Manifest, SearchError> {
    let path = dir.join(MANIFEST_FILE);
    let text = fs::read_to_string(&path).map_err(io(&path))?;
    serde_json::from_str(&text).map_err(|e| SearchError::Corrupt {
        line: e.line(),
        column: e.column(),
        why: e.to_string(),
        path,
    })
}

/// Reads every result line of `path` (a missing file is empty). Any line that is not a
/// result is an error naming its line and column: a results file is never half-trusted.
pub fn read_results(path: &Path) -> Result<Vec<NetworkResult>, SearchError> {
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
        out.push(r);
    }
    Ok(out)
}

/// Prepares `dir` for a run with `manifest`: creates it, checks it is writable, and returns
/// the results already there (with `resume`) and the results file opened for appending.
/// Without `resume`, an existing non-empty results file is an error (never overwritten); with
/// it, the manifest must match and every line must parse. Nothing is written before every
/// check has passed.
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
    let existing = read_results(&results_path)?;
    if !existing.is_empty() && !resume {
        return Err(SearchError::Mismatch {
            path: results_path,
            why: format!(
                "holds {} results already; pass --resume to continue that search or choose another --out",
                existing.len()
            ),
        });
    }
    if resume && manifest_path.exists() {
        let old = read_manifest(dir)?;
        if &old != manifest {
            return Err(SearchError::Mismatch {
                path: manifest_path,
                why: "was written by a search with other settings; --resume needs the same ones"
                    .into(),
            });
        }
    }
    let file = OpenOptions::new()
        .create(true)
        .append(true)
        .open(&results_path)
        .map_err(unwritable)?;
    let text = serde_json::to_string_pretty(manifest).expect("a manifest serialises");
    fs::write(&manifest_path, text + "\n").map_err(unwritable)?;
    Ok((existing, file))
}

/// Appends one result as one line (one write, flushed, so an interruption loses at most the
/// networks still running).
pub fn append(file: &mut File, result: &NetworkResult) -> std::io::Result<()> {
    let mut line = serde_json::to_string(result).expect("a result serialises");
    line.push('\n');
    file.write_all(line.as_bytes())?;
    file.flush()
}

/// Combines the shard directories `dirs` into the results of one run: the manifests must
/// describe one search split into N shards, each present once, and together they must hold
/// every one of the `expected` networks exactly once. Returned in enumeration order, with the
/// manifest of the whole search (shard 1/1).
pub fn merge(
    dirs: &[PathBuf],
    expected: impl Fn(&Manifest) -> usize,
) -> Result<(Manifest, Vec<NetworkResult>), SearchError> {
    let Some(first) = dirs.first() else {
        return Err(SearchError::Setting(
            "merge needs at least one directory".into(),
        ));
    };
    let base = read_manifest(first)?;
    let mut seen_shards = vec![false; base.shard_count];
    let mut all: Vec<NetworkResult> = Vec::new();
    for dir in dirs {
        let m = read_manifest(dir)?;
        let path = dir.join(MANIFEST_FILE);
        if !m.same_search(&base) || m.shard_count != base.shard_count {
            return Err(SearchError::Mismatch {
                path,
                why: format!("is not a shard of the same search as {}", first.display()),
            });
        }
        if std::mem::replace(&mut seen_shards[m.shard_index - 1], true) {
            return Err(SearchError::Mismatch {
                path,
                why: format!("shard {}/{} given twice", m.shard_index, m.shard_count),
            });
        }
        all.extend(read_results(&dir.join(RESULTS_FILE))?);
    }
    if let Some(i) = seen_shards.iter().position(|s| !s) {
        return Err(SearchError::Setting(format!(
            "shard {}/{} is missing from the merge",
            i + 1,
            base.shard_count
        )));
    }
    all.sort_by_key(|r| r.index);
    if let Some(w) = all.windows(2).find(|w| w[0].index == w[1].index) {
        return Err(SearchError::Setting(format!(
            "network {} ({}) appears twice",
            w[0].index, w[0].key
        )));
    }
    let whole = Manifest {
        shard_index: 1,
        shard_count: 1,
        ..base
    };
    let n = expected(&whole);
    if all.len() != n {
        return Err(SearchError::Setting(format!(
            "the shards hold {} of the {n} networks: finish them (--resume) before merging",
            all.len()
        )));
    }
    Ok((whole, all))
}
