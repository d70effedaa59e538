//! Timed structure search (`harness = false`): every network of ≤ 3 and ≤ 4 elements (and ≤ 5
//! with `SHIMMY_BENCH_N5=1`) optimised through the library API with the default settings, in
//! parallel over all cores, as `shimmy search` does (without its files and figures). Prints
//! networks, evaluations per network (median and total), wall and CPU time, CPU time per
//! evaluation, where the time went (derivation, global stage, local stages, DP5 re-check),
//! and the best ψ_peak of each element count.
//!
//! `cargo bench --bench search` times; under `cargo test` (no `--bench` argument) it runs
//! the three one-element networks only, so CI keeps it compiling and running.

use rayon::prelude::*;
use shimmy::experiment::Experiment;
use shimmy::search::network::{NetworkResult, NetworkStatus, optimise_network};
use shimmy::search::networks;
use shimmy::search::settings::SearchSettings;
use std::time::Instant;

/// User + system CPU time of this process (s), from `/proc/self/stat` (fields 14 and 15, in
/// clock ticks of 1/100 s, Linux's fixed USER_HZ); `NaN` elsewhere.
fn cpu_seconds() -> f64 {
    let Ok(stat) = std::fs::read_to_string("/proc/self/stat") else {
        return f64::NAN;
    };
    // The command name (field 2) is in parentheses and may hold spaces: count after it.
    let after = stat.rsplit_once(')').map_or("", |(_, rest)| rest);
    let fields: Vec<&str> = after.split_whitespace().collect();
    let ticks = |i: usize| fields.get(i).and_then(|f| f.parse::<f64>().ok());
    match (ticks(11), ticks(12)) {
        (Some(u), Some(s)) => (u + s) / 100.0,
        _ => f64::NAN,
    }
}

fn load_average() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_else(|_| "unknown".into())
}

fn run(max_elements: usize) {
    let settings = SearchSettings {
        max_elements,
        ..Default::default()
    };
    let experiment = Experiment::default();
    let nets = networks(max_elements);
    let (wall, cpu) = (Instant::now(), cpu_seconds());
    let results: Vec<NetworkResult> = nets
        .par_iter()
        .enumerate()
        .map(|(i, n)| optimise_network(i, n, &settings, &experiment))
        .collect();
    let (wall, cpu) = (wall.elapsed().as_secs_f64(), cpu_seconds() - cpu);
    let mut evals: Vec<usize> = results.iter().map(|r| r.evaluations).collect();
    evals.sort_unstable();
    let total: usize = evals.iter().sum();
    let sum = |f: fn(&NetworkResult) -> f64| results.iter().map(f).sum::<f64>();
    let count = |s: NetworkStatus| results.iter().filter(|r| r.status == s).count();
    println!(
        "search N <= {max_elements}: {} networks ({} feasible, {} infeasible, {} unverified, {} failed), load average {}",
        results.len(),
        count(NetworkStatus::Feasible),
        count(NetworkStatus::Infeasible),
        count(NetworkStatus::Unverified),
        count(NetworkStatus::Failed),
        load_average()
    );
    println!(
        "  evaluations: {total} ({} per network median, {}..{}), {} refused by the mode cap",
        evals[evals.len() / 2],
        evals[0],
        evals[evals.len() - 1],
        results.iter().map(|r| r.refused).sum::<usize>()
    );
    println!(
        "  wall {wall:.2} s, CPU {cpu:.2} s, CPU per evaluation {:.1} us",
        cpu / total as f64 * 1e6
    );
    println!(
        "  thread time: derive {:.2} s, global {:.2} s, local {:.2} s, DP5 {:.2} s",
        sum(|r| r.timing.derive),
        sum(|r| r.timing.global),
        sum(|r| r.timing.local),
        sum(|r| r.timing.dp5)
    );
    for n in 1..=max_elements {
        let best = results
            .iter()
            .filter(|r| r.elements == n && r.status == NetworkStatus::Feasible)
            .filter_map(|r| Some((r.psi_peak?, &r.key)))
            .min_by(|a, b| a.0.total_cmp(&b.0));
        if let Some((psi, key)) = best {
            println!("  best of {n} elements: {key} psi_peak {psi:.6} rad");
        }
    }
}

fn main() {
    if !std::env::args().any(|a| a == "--bench") {
        run(1);
        return;
    }
    run(3);
    run(4);
    if std::env::var_os("SHIMMY_BENCH_N5").is_some() {
        run(5);
    }
}
