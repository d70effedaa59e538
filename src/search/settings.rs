//! Settings of a structure search, the shard a run covers, and the search's errors.

use super::mode_cap::DEFAULT_MAX_MODE_RATE;
use crate::device_opt::DeviceOptSettings;
use std::path::PathBuf;

/// The largest element count a search accepts: 7 elements already give tens of thousands of
/// networks (a cluster job); beyond that the enumeration itself outgrows memory.
pub const MAX_ELEMENTS: usize = 7;

/// Settings of a search; [`SearchSettings::default`] is the paper's problem with N = 4.
#[derive(Debug, Clone, PartialEq)]
pub struct SearchSettings {
    /// Networks of 1..=`max_elements` elements; default 4.
    pub max_elements: usize,
    /// Gear values set on every model before optimising (e.g. `V`), by name; default none.
    pub gear_values: Vec<(String, f64)>,
    /// Halton starts of the global stage (the box centre is tried besides); default 8.
    pub starts: usize,
    /// The run's seed, combined with each network's key; default 0.
    pub seed: u64,
    /// The shard of the networks this run covers; default all (1/1).
    pub shard: Shard,
    /// Cap on the fastest mode |λ| of the gear with the device (s⁻¹): element values above it
    /// are refused as outside the search ([`super::mode_cap`]); default
    /// [`DEFAULT_MAX_MODE_RATE`] = 1e4.
    pub max_mode_rate: f64,
    /// Constraints, element bounds and local stages. Defaults: t_settle ≤ 0.110 s, no second
    /// peak bound, springs 1e3–1e8 N m/rad, dampers 1e2–1e6 N m s/rad, inerters 1–1e4 kg m²
    /// (each several decades, log-scaled), and the local stages of [`local_stages`].
    pub optimiser: DeviceOptSettings,
}

impl Default for SearchSettings {
    fn default() -> Self {
        SearchSettings {
            max_elements: 4,
            gear_values: Vec::new(),
            starts: 8,
            seed: 0,
            shard: Shard::ALL,
            max_mode_rate: DEFAULT_MAX_MODE_RATE,
            optimiser: local_stages(),
        }
    }
}

/// The device optimiser's settings with the local stages' tolerances tied to the ranking:
/// the pattern search stops at a mesh of 1e-4 of the log box (a 0.1 % step in a value over
/// 5 decades) and a ψ_peak change of 1e-5 ψ_nominal, a hundredth of the 0.1 % near-tie
/// width, instead of MATLAB's 1e-6; Nelder–Mead and the refinement (exact gradients, KKT to
/// 1e-6) then polish from there with their defaults. No iteration trace is recorded.
pub fn local_stages() -> DeviceOptSettings {
    let mut o = DeviceOptSettings::default();
    o.pattern.mesh_tolerance = 1e-4;
    o.pattern.step_tolerance = 1e-4;
    o.pattern.function_tolerance = 1e-5;
    o.pattern.record_trace = false;
    if let Some(nm) = o.nelder_mead.as_mut() {
        nm.record_trace = false;
    }
    o
}

impl SearchSettings {
    /// Checks every setting; the error names the offending one.
    pub fn validate(&self) -> Result<(), SearchError> {
        if self.max_elements == 0 || self.max_elements > MAX_ELEMENTS {
            return Err(SearchError::MaxElements(self.max_elements));
        }
        let r = self.max_mode_rate;
        if !(r.is_finite() && r > 0.0) {
            return Err(SearchError::Setting(format!(
                "--max-mode-rate must be a positive rate in 1/s, got {r}"
            )));
        }
        let t = self.optimiser.t_settle_max;
        if !(t.is_finite() && t > 0.0) {
            return Err(SearchError::Setting(format!(
                "--t-settle-max must be a positive time in s, got {t}"
            )));
        }
        if let Some(b) = self.optimiser.second_peak_max
            && !(b.is_finite() && b > 0.0)
        {
            return Err(SearchError::Setting(format!(
                "--second-peak must be a positive amplitude in rad, got {b}"
            )));
        }
        for (name, (lo, hi)) in [
            ("spring", self.optimiser.k_bounds),
            ("damper", self.optimiser.c_bounds),
            ("inerter", self.optimiser.b_bounds),
        ] {
            if !(lo > 0.0 && lo < hi && hi.is_finite()) {
                return Err(SearchError::Setting(format!(
                    "{name} bounds must satisfy 0 < lo < hi < inf, got {lo}..{hi}"
                )));
            }
        }
        Ok(())
    }
}

/// Shard `index` of `count` (1-based): network number i (0-based, in enumeration order) belongs
/// to shard (i mod count) + 1, so the shards interleave and take equal work.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// 1..=count.
    pub index: usize,
    /// Number of shards (≥ 1).
    pub count: usize,
}

/// The most shards a search may be split into: a million array tasks is beyond any cluster
/// job, and the merge keeps one flag per shard.
pub const MAX_SHARDS: usize = 1_000_000;

impl Shard {
    /// The whole search.
    pub const ALL: Shard = Shard { index: 1, count: 1 };

    /// Shard `index` of `count`, checked: 1 ≤ index ≤ count ≤ [`MAX_SHARDS`]; the error
    /// says which bound is broken.
    pub fn new(index: usize, count: usize) -> Result<Shard, String> {
        if count == 0 || count > MAX_SHARDS {
            return Err(format!(
                "the shard count must be 1 to {MAX_SHARDS}, got {count}"
            ));
        }
        if index == 0 || index > count {
            return Err(format!(
                "the shard index must be 1 to the count {count}, got {index}"
            ));
        }
        Ok(Shard { index, count })
    }

    /// Parses `I/N` with 1 ≤ I ≤ N ≤ [`MAX_SHARDS`].
    pub fn parse(text: &str) -> Result<Shard, SearchError> {
        let bad = |why: String| SearchError::Shard {
            text: text.to_string(),
            why,
        };
        let (i, n) = text
            .split_once('/')
            .ok_or_else(|| bad("not of the form I/N".into()))?;
        let number = |s: &str| {
            s.trim()
                .parse::<usize>()
                .map_err(|_| bad(format!("'{}' is not a whole number", s.trim())))
        };
        let (index, count) = (number(i)?, number(n)?);
        Shard::new(index, count).map_err(bad)
    }

    /// Whether network number `i` (0-based, in enumeration order) is in this shard.
    pub fn contains(&self, i: usize) -> bool {
        i % self.count + 1 == self.index
    }
}

/// Why a search could not start or continue.
#[derive(Debug, thiserror::Error)]
pub enum SearchError {
    /// `--max-elements` out of 1..=7.
    #[error("--max-elements must be between 1 and {MAX_ELEMENTS}, got {0}")]
    MaxElements(usize),
    /// A shard that is not I/N with 1 ≤ I ≤ N ≤ [`MAX_SHARDS`].
    #[error("--shard '{text}': {why} (expected I/N with 1 <= I <= N <= {MAX_SHARDS}, e.g. 1/4)")]
    Shard {
        /// The text given.
        text: String,
        /// What is wrong with it.
        why: String,
    },
    /// Any other bad setting.
    #[error("{0}")]
    Setting(String),
    /// The output directory cannot be created or written.
    #[error("output directory '{path}' is not writable: {source}")]
    Unwritable {
        /// The directory.
        path: PathBuf,
        /// What the system said.
        source: std::io::Error,
    },
    /// A results file is not valid JSON lines of network results.
    #[error("{path}:{line}:{column}: not a search result line: {why}")]
    Corrupt {
        /// The file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// The parser's message.
        why: String,
    },
    /// A result line that does not belong where it is (another enumeration or shard, or a
    /// network given twice).
    #[error("{}:{line}: {why}", path.display())]
    BadLine {
        /// The file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// What is wrong.
        why: String,
    },
    /// A results file belongs to a search with other settings.
    #[error("{path}: {why}")]
    Mismatch {
        /// The file.
        path: PathBuf,
        /// What differs.
        why: String,
    },
    /// Appending a result to the store failed.
    #[error("writing {}: {source}", super::store::RESULTS_FILE)]
    Append {
        /// What the system said.
        source: std::io::Error,
    },
    /// Reading or writing failed.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// What the system said.
        source: std::io::Error,
    },
}
