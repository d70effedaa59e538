//! Running a search: the networks of a shard not yet done, optimised in parallel (rayon, on
//! `jobs` threads or the global pool), each result appended to the JSON-lines store as it
//! finishes, progress reported through [`Progress`] (one stage, `"networks"`, of as many
//! units as networks to run).
//!
//! Threads are bounded ([`threads`]): `--jobs` above [`MAX_JOBS`] is refused; below it, a
//! run starts at most one thread per network to run and at most [`JOBS_PER_CORE`] per core
//! (more only share the cores and cost each its stack and model copies).

use super::network::{NetworkResult, optimise_network};
use super::settings::{SearchError, SearchSettings};
use super::{networks, store};
use crate::progress::Progress;
use crate::study::experiment::Experiment;
use model_spec::series_parallel::Net;
use rayon::prelude::*;
use std::sync::Mutex;

/// The largest `--jobs` accepted: far above any machine's useful parallelism for this work
/// (each network is CPU-bound), low enough that a typo cannot exhaust the process's threads.
pub const MAX_JOBS: usize = 256;

/// Threads per available core a run may start at most.
pub const JOBS_PER_CORE: usize = 4;

/// The threads a run with `--jobs jobs` starts for `networks` networks on a machine with
/// `cores` available cores: `jobs` capped at `networks` and at [`JOBS_PER_CORE`] × `cores`,
/// at least 1. `jobs` itself must be 1 to [`MAX_JOBS`] (checked with the settings).
pub fn threads(jobs: usize, networks: usize, cores: usize) -> usize {
    jobs.min(networks).min(JOBS_PER_CORE * cores.max(1)).max(1)
}

/// Checks `--jobs`: 1 to [`MAX_JOBS`].
pub fn check_jobs(jobs: Option<usize>) -> Result<(), SearchError> {
    match jobs {
        Some(j) if j == 0 || j > MAX_JOBS => Err(SearchError::Setting(format!(
            "--jobs must be 1 to {MAX_JOBS} worker threads, got {j}"
        ))),
        _ => Ok(()),
    }
}

/// Runs the networks of `settings`'s shard not in `done`, appending each result to `file`;
/// returns the new results in enumeration order. A failed append is reported after the run
/// (the other results are still returned by the store on `--resume`).
pub fn run_networks(
    settings: &SearchSettings,
    experiment: &Experiment,
    done: &[NetworkResult],
    file: &mut std::fs::File,
    jobs: Option<usize>,
    progress: &dyn Progress,
) -> Result<Vec<NetworkResult>, SearchError> {
    let nets = networks(settings.max_elements);
    let todo: Vec<(usize, &Net)> = nets
        .iter()
        .enumerate()
        .filter(|(i, n)| settings.shard.contains(*i) && !done.iter().any(|d| d.key == n.key()))
        .collect();
    progress.start("networks", todo.len() as u64);
    // The file, the first write error, and the count of networks finished.
    let sink = Mutex::new((file, None::<std::io::Error>, 0u64));
    let work = || -> Vec<NetworkResult> {
        todo.par_iter()
            .map(|(i, net)| {
                let r = optimise_network(*i, net, settings, experiment);
                let mut guard = sink.lock().expect("no writer panicked");
                if guard.1.is_none()
                    && let Err(e) = store::append(guard.0, &r)
                {
                    guard.1 = Some(e);
                }
                guard.2 += 1;
                progress.note(&r.key);
                progress.update(guard.2);
                r
            })
            .collect()
    };
    check_jobs(jobs)?;
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let mut results = match jobs {
        Some(j) => rayon::ThreadPoolBuilder::new()
            .num_threads(threads(j, todo.len(), cores))
            .build()
            .map_err(|e| SearchError::Setting(e.to_string()))?
            .install(work),
        None => work(),
    };
    if let Some(source) = sink.into_inner().expect("no writer panicked").1 {
        return Err(SearchError::Append { source });
    }
    results.sort_by_key(|r| r.index);
    Ok(results)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn threads_are_capped_by_the_networks_and_the_cores() {
        assert_eq!(threads(8, 3, 16), 3);
        assert_eq!(threads(200, 1000, 2), 8);
        assert_eq!(threads(2, 1000, 2), 2);
        assert_eq!(threads(5, 0, 2), 1);
        assert!(check_jobs(Some(0)).is_err());
        assert!(check_jobs(Some(MAX_JOBS + 1)).is_err());
        assert!(check_jobs(Some(MAX_JOBS)).is_ok());
        assert!(check_jobs(None).is_ok());
    }
}
