//! One network of the search: derive the gear with it, optimise its element values from a
//! seeded global stage, re-check the optimum with DP5.

use super::mode_cap::ModeCapped;
use super::settings::SearchSettings;
use crate::device_opt::{self, DeviceOptSettings, Vary};
use crate::experiment::{Experiment, Metrics};
use crate::gear::model::GearModel;
use crate::gear::runtime::RuntimeGear;
use model_spec::series_parallel::{ElementKind, Net};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use solver::integrate::Dp5Settings;
use solver::metrics::Method;
use std::collections::BTreeMap;
use std::time::Instant;

/// Agreement required between the DP5 re-check and the exact path: the 1e-6, on
/// amplitudes relative to ψ_peak and on t_settle relative to t_max.
pub const DP5_AGREEMENT: f64 = 1e-6;

/// How the optimisation of one network ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum NetworkStatus {
    /// The optimum meets every constraint and the DP5 re-check agrees.
    Feasible,
    /// No point met the constraints; the least violating one is reported.
    Infeasible,
    /// The optimum meets the constraints but DP5 disagrees with the exact path by more than
    /// [`DP5_AGREEMENT`]: not trusted, ranked with the infeasible.
    Unverified,
    /// The network could not be derived or evaluated (see the message).
    Failed,
}

/// The DP5 re-evaluation of a reported optimum.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Dp5Check {
    /// ψ_peak by DP5 (rad).
    pub psi_peak: f64,
    /// Second peak by DP5 (rad).
    pub second_peak: f64,
    /// t_settle by DP5 (s), `None` if not settled in the window.
    pub t_settle: Option<f64>,
    /// Largest deviation from the exact path: |Δψ_peak|/ψ_peak, |Δsecond|/ψ_peak,
    /// |Δt_settle|/t_max (1 if only one of them settled).
    pub deviation: f64,
    /// deviation ≤ [`DP5_AGREEMENT`].
    pub agrees: bool,
}

/// The result of one network: one JSON line of `search.jsonl`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NetworkResult {
    /// Position in the enumeration (0-based, all sizes in order).
    pub index: usize,
    /// Canonical key, e.g. `S(k,P(c,b))`.
    pub key: String,
    /// The device in the spec grammar.
    pub expression: String,
    /// Number of elements.
    pub elements: usize,
    /// (#k, #c, #b).
    pub composition: [usize; 3],
    /// The optimum's element values by parameter name.
    pub values: BTreeMap<String, f64>,
    /// ψ_peak (rad); `None` if the network failed.
    pub psi_peak: Option<f64>,
    /// t_settle (s); `None` if not settled in the window or failed.
    pub t_settle: Option<f64>,
    /// Second peak (rad); `None` if the network failed.
    pub second_peak: Option<f64>,
    /// Whether the optimum meets every constraint.
    pub feasible: bool,
    /// Model evaluations over all stages (global stage included).
    pub evaluations: usize,
    /// How it ended.
    pub status: NetworkStatus,
    /// The DP5 re-check of the optimum.
    pub dp5: Option<Dp5Check>,
    /// Why it failed, or the local stages' statuses.
    pub message: String,
    /// The seed the global stage used.
    pub seed: u64,
    /// Evaluations refused by the fastest-mode cap ([`super::mode_cap`]).
    #[serde(default)]
    pub refused: usize,
    /// Where the network's time went (not part of the result: it differs between runs).
    #[serde(default)]
    pub timing: NetworkTiming,
}

/// Wall-clock time of each phase of one network (s), on the thread that ran it.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct NetworkTiming {
    /// Deriving the gear with the device at run time.
    pub derive: f64,
    /// The global stage.
    pub global: f64,
    /// Pattern search, Nelder–Mead and refinement.
    pub local: f64,
    /// The DP5 re-check of the optimum.
    pub dp5: f64,
}

/// FNV-1a of the key: a hash fixed by its definition (std's hasher may change between Rust
/// versions, and results must not).
fn fnv1a(text: &str) -> u64 {
    text.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// The seed of the network with key `key` in a run with seed `seed`.
pub fn network_seed(key: &str, seed: u64) -> u64 {
    fnv1a(key) ^ seed.wrapping_mul(0x9e37_79b9_7f4a_7c15)
}

/// The bounds of each parameter of `net`, by its element's kind.
pub fn bounds(net: &Net, settings: &SearchSettings) -> Vec<Vary> {
    net.parameter_names()
        .into_iter()
        .map(|name| {
            let (lo, hi) = match name.chars().next() {
                Some('k') => settings.optimiser.k_bounds,
                Some('c') => settings.optimiser.c_bounds,
                _ => settings.optimiser.b_bounds,
            };
            Vary { name, lo, hi }
        })
        .collect()
}

/// The element kind a parameter name stands for (`k1` spring, `c2` damper, `b1` inerter).
pub fn kind_of(name: &str) -> Option<ElementKind> {
    ElementKind::ALL
        .into_iter()
        .find(|k| name.starts_with(k.letter()))
}

/// Feasible-first order key of a point: (violation > 0, violation, ψ_peak).
fn score(m: &solver::ResponseMetrics, experiment: &Experiment, s: &SearchSettings) -> (f64, f64) {
    let t = m.settling_time().unwrap_or(experiment.window);
    let mut v = ((t - s.optimiser.t_settle_max) / s.optimiser.t_settle_max).max(0.0);
    if let Some(b) = s.optimiser.second_peak_max {
        v = v.max((m.second_peak - b) / b);
    }
    (v, m.peak)
}

fn failed(base: NetworkResult, why: String) -> NetworkResult {
    NetworkResult {
        status: NetworkStatus::Failed,
        message: why,
        ..base
    }
}

/// Optimises network number `index` of the enumeration on the gear with `settings`'s gear
/// values, under `experiment` (whose method must be the exact path, the optimisers' one).
pub fn optimise_network(
    index: usize,
    net: &Net,
    settings: &SearchSettings,
    experiment: &Experiment,
) -> NetworkResult {
    let key = net.key();
    let c = net.composition();
    let seed = network_seed(&key, settings.seed);
    let base = NetworkResult {
        index,
        key: key.clone(),
        expression: net.device_text(),
        elements: net.size(),
        composition: [c.springs, c.dampers, c.inerters],
        values: BTreeMap::new(),
        psi_peak: None,
        t_settle: None,
        second_peak: None,
        feasible: false,
        evaluations: 0,
        status: NetworkStatus::Failed,
        dp5: None,
        message: String::new(),
        seed,
        refused: 0,
        timing: NetworkTiming::default(),
    };
    let clock = Instant::now();
    let mut plain = match RuntimeGear::new(&base.expression) {
        Ok(m) => m,
        Err(e) => return failed(base, e.to_string()),
    };
    for (name, value) in &settings.gear_values {
        if let Err(e) = plain.set(name, *value) {
            return failed(base, e.to_string());
        }
    }
    let mut timing = NetworkTiming {
        derive: clock.elapsed().as_secs_f64(),
        ..Default::default()
    };
    let mut model = ModeCapped::new(Box::new(plain.clone()), settings.max_mode_rate);
    let vary = bounds(net, settings);

    // Global stage: the box centre and `starts` points of a randomly shifted Halton sequence
    // (low-discrepancy: the starts cover the box evenly), the best kept.
    let clock = Instant::now();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let shift: Vec<f64> = vary.iter().map(|_| rng.random::<f64>()).collect();
    let mut best: Option<((f64, f64), Vec<f64>)> = None;
    let mut evaluations = 0;
    for s in 0..=settings.starts {
        let x: Vec<f64> = vary
            .iter()
            .enumerate()
            .map(|(d, v)| {
                let u = if s == 0 {
                    0.5
                } else {
                    (halton(s, PRIMES[d % PRIMES.len()]) + shift[d]).fract()
                };
                (v.lo.ln() + u * (v.hi.ln() - v.lo.ln())).exp()
            })
            .collect();
        evaluations += 1;
        let ok = vary
            .iter()
            .zip(&x)
            .try_for_each(|(v, xi)| model.set(&v.name, *xi));
        if ok.is_err() {
            continue;
        }
        if let Ok(m) = experiment.psi_of(&model) {
            let sc = score(&m, experiment, settings);
            if sc.0.is_finite() && sc.1.is_finite() && best.as_ref().is_none_or(|(b, _)| sc < *b) {
                best = Some((sc, x));
            }
        }
    }
    timing.global = clock.elapsed().as_secs_f64();
    let Some((_, x0)) = best else {
        return failed(
            NetworkResult {
                evaluations,
                refused: model.refused(),
                timing,
                ..base
            },
            "no start of the global stage could be evaluated (or every one was above the fastest-mode cap)".into(),
        );
    };
    for (v, xi) in vary.iter().zip(&x0) {
        // Values in range were accepted above.
        let _ = model.set(&v.name, *xi);
    }
    let clock = Instant::now();
    let mut opt = device_opt::optimise_model(&model, &vary, experiment, &settings.optimiser);
    // The refinement's finite differences may step onto a point above the mode cap, whose
    // infinite constraint values its QP refuses: keep the earlier stages' result, labelled.
    let mut notes = Vec::new();
    if let Err(e) = &opt
        && settings.optimiser.refine.is_some()
    {
        notes.push(format!(
            "refine failed ({e}); pattern search and Nelder-Mead rerun without it, their evaluations counted once"
        ));
        let without = DeviceOptSettings {
            refine: None,
            ..settings.optimiser.clone()
        };
        opt = device_opt::optimise_model(&model, &vary, experiment, &without);
    }
    timing.local = clock.elapsed().as_secs_f64();
    let opt = match opt {
        Ok(o) => o,
        Err(e) => {
            return failed(
                NetworkResult {
                    evaluations,
                    refused: model.refused(),
                    timing,
                    ..base
                },
                e.to_string(),
            );
        }
    };
    evaluations += opt.evaluations;
    for (n, v) in &opt.values {
        let _ = plain.set(n, *v);
    }
    let clock = Instant::now();
    let dp5 = dp5_check(&plain, experiment, &opt.metrics, settings);
    timing.dp5 = clock.elapsed().as_secs_f64();
    let status = match (&dp5, opt.feasible) {
        (Err(_), _) => NetworkStatus::Unverified,
        (Ok(_), false) => NetworkStatus::Infeasible,
        (Ok(d), true) if d.agrees => NetworkStatus::Feasible,
        (Ok(_), true) => NetworkStatus::Unverified,
    };
    let mut message: Vec<String> = opt
        .stages
        .iter()
        .map(|s| format!("{}: {} ({} ev)", s.name, s.status, s.evaluations))
        .collect();
    message.extend(notes);
    match &dp5 {
        Err(e) => message.push(format!("DP5 re-check failed: {e}")),
        Ok(d) if !d.agrees => message.push(format!(
            "DP5 disagrees with the exact path by {:.2e}",
            d.deviation
        )),
        Ok(_) => {}
    }
    NetworkResult {
        values: opt.values.iter().cloned().collect(),
        psi_peak: Some(opt.metrics.psi_peak),
        t_settle: opt.metrics.t_settle,
        second_peak: Some(opt.metrics.second_peak),
        feasible: opt.feasible,
        evaluations,
        status,
        dp5: dp5.ok(),
        message: message.join("; "),
        refused: model.refused(),
        timing,
        ..base
    }
}

/// Bases of the Halton sequence, one per dimension (a network has at most 7 parameters).
const PRIMES: [u64; 7] = [2, 3, 5, 7, 11, 13, 17];

/// The `i`-th point (i ≥ 1) of the van der Corput sequence in base `b`: the digits of i in
/// base b mirrored about the radix point.
fn halton(i: usize, b: u64) -> f64 {
    let (mut i, mut f, mut r) = (i as u64, 1.0, 0.0);
    while i > 0 {
        f /= b as f64;
        r += f * (i % b) as f64;
        i /= b;
    }
    r
}

/// Re-evaluates `model` with DP5 at tolerances well below [`DP5_AGREEMENT`] and compares.
fn dp5_check(
    model: &dyn GearModel,
    experiment: &Experiment,
    exact: &Metrics,
    settings: &SearchSettings,
) -> Result<Dp5Check, String> {
    let dp5 = Dp5Settings::builder()
        .rtol(1e-11)
        .atol(1e-14)
        .max_steps(2_000_000)
        .build()
        .map_err(|e| e.to_string())?;
    let e = Experiment {
        method: Method::Dp5(dp5),
        ..*experiment
    };
    let m = e.evaluate_of(model).map_err(|e| e.to_string())?;
    let scale = exact.psi_peak.abs().max(f64::MIN_POSITIVE);
    let dt = match (m.t_settle, exact.t_settle) {
        (Some(a), Some(b)) => (a - b).abs() / settings.optimiser.t_settle_max,
        (None, None) => 0.0,
        _ => 1.0,
    };
    let deviation = ((m.psi_peak - exact.psi_peak).abs() / scale)
        .max((m.second_peak - exact.second_peak).abs() / scale)
        .max(dt);
    Ok(Dp5Check {
        psi_peak: m.psi_peak,
        second_peak: m.second_peak,
        t_settle: m.t_settle,
        deviation,
        agrees: deviation <= DP5_AGREEMENT,
    })
}
