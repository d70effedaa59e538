//! `shimmy search` and `shimmy search merge`: arguments, the parallel run with progress, and
//! the ranking table.

use super::ParamArgs;
use super::options::{CliError, experiment};
use super::params_io;
use super::values::{self, Checked, SecondPeak};
use crate::gear::model::GearModel;
use crate::gear::runtime::RuntimeGear;
use crate::report::write::OutputDir;
use crate::search::network::{NetworkResult, NetworkStatus};
use crate::search::rank::{Ranking, pareto, rank};
use crate::search::settings::{SearchError, SearchSettings, Shard};
use crate::search::store::{self, Manifest};
use crate::study::{self, paper};
use clap::{Args, Subcommand};
use serde::Serialize;
use std::io::Write;
use std::path::{Path, PathBuf};

/// `shimmy search`.
#[derive(Debug, Args)]
#[command(args_conflicts_with_subcommands = true)]
pub struct SearchArgs {
    /// `merge`: combine shard directories.
    #[command(subcommand)]
    pub merge: Option<SearchCommand>,
    /// Search every network of 1..=N elements (1 to 7).
    #[arg(long = "max-elements", value_name = "N")]
    pub max_elements: Option<usize>,
    /// Settling-time limit (s).
    #[arg(long = "t-settle-max", value_name = "S", default_value_t = paper::T_SETTLE_MAX)]
    pub t_settle_max: f64,
    /// Also restrict the second peak (the † problem): with no value, to the second peak of
    /// the paper's S2† device on this gear; with a value, to that bound in rad.
    #[arg(
        long = "second-peak",
        value_name = "RAD",
        num_args = 0..=1,
        default_missing_value = "paper",
        value_parser = Checked(values::second_peak)
    )]
    pub second_peak: Option<SecondPeak>,
    /// Forward speed V (m/s); default the gear's.
    #[arg(long, value_name = "V")]
    pub speed: Option<f64>,
    /// Parameter options (gear values only: the device values are what is searched).
    #[command(flatten)]
    pub params: ParamArgs,
    /// Worker threads, 1 to 256; a run starts at most one per network to run and at most 4
    /// per available core. Default: all cores.
    #[arg(long, value_name = "J")]
    pub jobs: Option<usize>,
    /// Run seed (combined with each network's key).
    #[arg(long, value_name = "K", default_value_t = 0)]
    pub seed: u64,
    /// Starts of the global stage per network (points of a shifted Halton sequence).
    #[arg(long, value_name = "M", default_value_t = 8)]
    pub starts: usize,
    /// Refuse element values whose fastest mode |λ| exceeds this (1/s): above it the
    /// device acts like its limit network, which is searched itself.
    #[arg(long = "max-mode-rate", value_name = "R", default_value_t = crate::search::mode_cap::DEFAULT_MAX_MODE_RATE)]
    pub max_mode_rate: f64,
    /// Run only shard I of N (1-based), e.g. a Slurm array task.
    #[arg(long, value_name = "I/N", default_value = "1/1")]
    pub shard: String,
    /// Output directory (manifest.json, search.jsonl, search.json, figures).
    #[arg(long, value_name = "DIR", default_value = "search")]
    pub out: PathBuf,
    /// Continue the search in --out, skipping the networks already done.
    #[arg(long)]
    pub resume: bool,
    /// Print one JSON object instead of the ranking table.
    #[arg(long)]
    pub json: bool,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

/// Subcommands of `shimmy search`.
#[derive(Debug, Subcommand)]
pub enum SearchCommand {
    /// Combine the shard directories of one search into the result of one run.
    Merge(MergeArgs),
}

/// `shimmy search merge`.
#[derive(Debug, Args)]
pub struct MergeArgs {
    /// The shard directories.
    #[arg(required = true, value_name = "DIR")]
    pub dirs: Vec<PathBuf>,
    /// Where to write search.json and the figures.
    #[arg(long, value_name = "DIR", default_value = "search")]
    pub out: PathBuf,
    /// Print one JSON object instead of the ranking table.
    #[arg(long)]
    pub json: bool,
}

fn search_err(e: SearchError) -> CliError {
    CliError::msg(e)
}

/// The device the paper's S2 layout stands for, as a run-time expression.
const S2_EXPRESSION: &str = "spring(k) | damper(c) | inerter(b)";

/// The gear names a search may set (the gear's parameters, without any device's).
fn gear_names() -> Result<Vec<String>, CliError> {
    let probe = RuntimeGear::new("spring(k)").map_err(CliError::msg)?;
    Ok(probe
        .param_names()
        .into_iter()
        .filter(|n| !probe.device_params().contains(n))
        .collect())
}

/// The gear values of `--params`, `--set` and `--speed`, in that order, checked by name.
fn gear_values(a: &SearchArgs) -> Result<Vec<(String, f64)>, CliError> {
    let known = gear_names()?;
    let known: Vec<&str> = known.iter().map(String::as_str).collect();
    let mut values = match &a.params.params {
        Some(path) => params_io::load_file(path, &known).map_err(CliError::msg)?,
        None => Vec::new(),
    };
    let sets = params_io::parse_sets(&a.params.set, &known).map_err(CliError::msg)?;
    params_io::apply_overrides(&mut values, &sets);
    if let Some(v) = a.speed {
        if !(v.is_finite() && v > 0.0) {
            return Err(CliError(format!(
                "--speed must be a positive speed in m/s, got {v}"
            )));
        }
        params_io::apply_overrides(&mut values, &[("V".to_string(), v)]);
    }
    let mut probe = RuntimeGear::new("spring(k)").map_err(CliError::msg)?;
    for (n, v) in &values {
        probe.set(n, *v).map_err(CliError::msg)?;
    }
    Ok(values)
}

/// The paper-device model `expression` with the run's gear values and device `device`.
fn paper_model(
    expression: &str,
    gear: &[(String, f64)],
    device: &[(&str, f64)],
) -> Result<RuntimeGear, CliError> {
    let mut m = RuntimeGear::new(expression).map_err(CliError::msg)?;
    for (n, v) in gear {
        m.set(n, *v).map_err(CliError::msg)?;
    }
    for (n, v) in device {
        m.set(n, *v).map_err(CliError::msg)?;
    }
    Ok(m)
}

/// The settings `a` asks for, checked before any work (errors name the option).
pub fn settings(a: &SearchArgs) -> Result<(SearchSettings, Manifest), CliError> {
    let max_elements = a
        .max_elements
        .ok_or_else(|| CliError("give --max-elements N (1 to 7)".into()))?;
    let shard = Shard::parse(&a.shard).map_err(search_err)?;
    crate::search::run::check_jobs(a.jobs).map_err(search_err)?;
    let gear = gear_values(a)?;
    let exp = experiment(&a.params)?;
    let second_peak_max = match a.second_peak {
        None => None,
        Some(SecondPeak::Bound(x)) => Some(x),
        Some(SecondPeak::Paper) => {
            let d = study::paper_device(paper::Case::S2Dagger);
            let m = paper_model(S2_EXPRESSION, &gear, &[("k", d.k), ("c", d.c), ("b", d.b)])?;
            Some(exp.psi_of(&m).map_err(CliError::msg)?.second_peak)
        }
    };
    let mut s = SearchSettings {
        max_elements,
        gear_values: gear.clone(),
        starts: a.starts,
        seed: a.seed,
        shard,
        max_mode_rate: a.max_mode_rate,
        ..Default::default()
    };
    s.optimiser.t_settle_max = a.t_settle_max;
    s.optimiser.second_peak_max = second_peak_max;
    s.validate().map_err(search_err)?;
    let manifest = Manifest {
        max_elements,
        seed: a.seed,
        starts: a.starts,
        shard_index: shard.index,
        shard_count: shard.count,
        t_settle_max: a.t_settle_max,
        second_peak_max,
        bounds: [
            s.optimiser.k_bounds,
            s.optimiser.c_bounds,
            s.optimiser.b_bounds,
        ],
        max_mode_rate: a.max_mode_rate,
        gear_values: gear,
        band_ref: a.params.band_ref.text.clone(),
    };
    Ok((s, manifest))
}

/// `shimmy search`.
pub fn run(a: &SearchArgs, out: &mut dyn Write) -> Result<(), CliError> {
    if let Some(SearchCommand::Merge(m)) = &a.merge {
        return merge(m, out);
    }
    let (settings, manifest) = settings(a)?;
    let exp = experiment(&a.params)?;
    let (done, mut file) = store::prepare(&a.out, &manifest, a.resume).map_err(search_err)?;
    let bar = super::progress::Bar::new(a.quiet);
    let new = crate::search::run_networks(&settings, &exp, &done, &mut file, a.jobs, &bar)
        .map_err(search_err)?;
    drop(bar);
    let mut all: Vec<NetworkResult> = done.into_iter().chain(new).collect();
    all.sort_by_key(|r| r.index);
    finish(&a.out, &manifest, &all, a.json, out)
}

/// `shimmy search merge`.
fn merge(m: &MergeArgs, out: &mut dyn Write) -> Result<(), CliError> {
    let (manifest, all) = store::merge(&m.dirs).map_err(search_err)?;
    finish(&m.out, &manifest, &all, m.json, out)
}

/// The whole result (search.json and `--json`): settings, every network, the ranking and the
/// Pareto sets, networks named by key; the text output is its ranking [`table`].
#[derive(Debug, Serialize)]
pub struct SearchSummary<'a> {
    /// The run's settings.
    pub settings: &'a Manifest,
    /// Every network's result, in enumeration order.
    pub networks: &'a [NetworkResult],
    /// Every network, best first.
    pub ranking: Vec<&'a str>,
    /// The best feasible network of each element count.
    pub best_by_elements: Vec<BestByElements<'a>>,
    /// The best feasible network of each inerter count.
    pub best_by_inerters: Vec<BestByInerters<'a>>,
    /// The best feasible network of each composition (#k, #c, #b).
    pub best_by_composition: Vec<BestByComposition<'a>>,
    /// The Pareto set of (ψ_peak, second peak).
    pub pareto_second_peak: Vec<&'a str>,
    /// The Pareto set of (ψ_peak, t_settle).
    pub pareto_t_settle: Vec<&'a str>,
    /// The ranking by index, for the table.
    #[serde(skip)]
    pub order: &'a Ranking,
}

/// The best network of an element count.
#[derive(Debug, Serialize)]
pub struct BestByElements<'a> {
    /// The element count.
    pub elements: usize,
    /// The network's key.
    pub key: &'a str,
}

/// The best network of an inerter count.
#[derive(Debug, Serialize)]
pub struct BestByInerters<'a> {
    /// The inerter count.
    pub inerters: usize,
    /// The network's key.
    pub key: &'a str,
}

/// The best network of a composition.
#[derive(Debug, Serialize)]
pub struct BestByComposition<'a> {
    /// The counts of springs, dampers and inerters.
    pub composition: [usize; 3],
    /// The network's key.
    pub key: &'a str,
}

/// The summary of `all` ranked as `ranking`.
pub fn summary<'a>(
    manifest: &'a Manifest,
    all: &'a [NetworkResult],
    ranking: &'a Ranking,
) -> SearchSummary<'a> {
    let key = |i: usize| all[i].key.as_str();
    let keys = |ix: &[usize]| ix.iter().map(|&i| key(i)).collect::<Vec<_>>();
    SearchSummary {
        settings: manifest,
        networks: all,
        ranking: keys(&ranking.order),
        best_by_elements: ranking
            .best_by_elements
            .iter()
            .map(|&(elements, i)| BestByElements {
                elements,
                key: key(i),
            })
            .collect(),
        best_by_inerters: ranking
            .best_by_inerters
            .iter()
            .map(|&(inerters, i)| BestByInerters {
                inerters,
                key: key(i),
            })
            .collect(),
        best_by_composition: ranking
            .best_by_composition
            .iter()
            .map(|&(composition, i)| BestByComposition {
                composition,
                key: key(i),
            })
            .collect(),
        pareto_second_peak: keys(&pareto(all, |r| r.second_peak)),
        pareto_t_settle: keys(&pareto(all, |r| r.t_settle)),
        order: ranking,
    }
}

fn finish(
    dir: &Path,
    manifest: &Manifest,
    all: &[NetworkResult],
    as_json: bool,
    out: &mut dyn Write,
) -> Result<(), CliError> {
    let ranking = rank(all);
    let value = summary(manifest, all, &ranking);
    // Everything is computed before anything is written; each file then replaces only its
    // own name ([`crate::report::write`]).
    let mut files = vec![(
        store::SUMMARY_FILE.to_string(),
        serde_json::to_string_pretty(&value).map_err(CliError::msg)? + "\n",
    )];
    if manifest.shard_count == 1 {
        files.extend(
            crate::search::figures::all_figures(manifest, all, &ranking).map_err(CliError::msg)?,
        );
    }
    OutputDir::create(dir)?.write_all(&files)?;
    if as_json {
        let line = serde_json::to_string(&value).map_err(CliError::msg)?;
        return writeln!(out, "{line}").map_err(CliError::msg);
    }
    table(value.networks, value.order, out).map_err(CliError::msg)
}

fn values_text(r: &NetworkResult) -> String {
    r.values
        .iter()
        .map(|(n, v)| format!("{n}={v:.4e}"))
        .collect::<Vec<_>>()
        .join(" ")
}

fn row(rank: usize, r: &NetworkResult) -> String {
    let f = |v: Option<f64>| v.map_or("-".into(), |x| format!("{x:.6}"));
    let status = match r.status {
        NetworkStatus::Feasible => "feasible",
        NetworkStatus::Infeasible => "INFEASIBLE",
        NetworkStatus::Unverified => "UNVERIFIED (DP5 disagrees)",
        NetworkStatus::Failed => "FAILED",
    };
    format!(
        "{rank:>4}  {:<22} psi_peak {:>9}  2nd {:>9}  t_settle {:>8}  {:>5} ev  {status}  {}",
        r.key,
        f(r.psi_peak),
        f(r.second_peak),
        r.t_settle.map_or("unsettled".into(), |t| format!("{t:.5}")),
        r.evaluations,
        values_text(r)
    )
}

/// The ranking table: top 20, the best of each element count and composition, the Pareto
/// sets, and every network that is not verified feasible.
pub fn table(all: &[NetworkResult], ranking: &Ranking, out: &mut dyn Write) -> std::io::Result<()> {
    let pos = |i: usize| ranking.order.iter().position(|&j| j == i).unwrap_or(0) + 1;
    let feasible = all
        .iter()
        .filter(|r| r.status == NetworkStatus::Feasible)
        .count();
    writeln!(
        out,
        "{} networks, {feasible} feasible; ranked on psi_peak, near-ties (0.1 %) by second peak then t_settle",
        all.len()
    )?;
    writeln!(out, "top 20:")?;
    for &i in ranking.order.iter().take(20) {
        writeln!(out, "{}", row(pos(i), &all[i]))?;
    }
    writeln!(out, "best of each element count:")?;
    for (_, i) in &ranking.best_by_elements {
        writeln!(out, "{}", row(pos(*i), &all[*i]))?;
    }
    writeln!(out, "best of each composition (#k, #c, #b):")?;
    for (c, i) in &ranking.best_by_composition {
        writeln!(
            out,
            "  ({}, {}, {}) {}",
            c[0],
            c[1],
            c[2],
            row(pos(*i), &all[*i])
        )?;
    }
    for (name, set) in [
        ("second peak", pareto(all, |r| r.second_peak)),
        ("t_settle", pareto(all, |r| r.t_settle)),
    ] {
        writeln!(out, "Pareto set of (psi_peak, {name}):")?;
        for i in set {
            writeln!(out, "{}", row(pos(i), &all[i]))?;
        }
    }
    let bad: Vec<usize> = ranking
        .order
        .iter()
        .copied()
        .filter(|&i| all[i].status != NetworkStatus::Feasible)
        .collect();
    if !bad.is_empty() {
        writeln!(out, "not verified feasible ({}):", bad.len())?;
        for i in bad {
            writeln!(out, "{}  {}", row(pos(i), &all[i]), all[i].message)?;
        }
    }
    Ok(())
}
