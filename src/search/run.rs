//! Running a search: the networks of a shard not yet done, optimised in parallel (rayon, on
//! `jobs` threads or the global pool), each result appended to the JSON-lines store as it
//! finishes, progress reported through [`Progress`] (one stage, `"networks"`, of as many
//! units as networks to run).

use super::network::{NetworkResult, optimise_network};
use super::settings::{SearchError, SearchSettings};
use super::{networks, store};
use crate::progress::Progress;
use crate::study::experiment::Experiment;
use model_spec::series_parallel::Net;
use rayon::prelude::*;
use std::sync::Mutex;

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
    let mut results = match jobs {
        Some(j) => rayon::ThreadPoolBuilder::new()
            .num_threads(j)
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
