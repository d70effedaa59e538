//! Structure search: every series-parallel device of 1…N springs, dampers and inerters,
//! optimised between the gear's ε node and the ground, and ranked.
//!
//! For each canonical network `model_spec::series_parallel::enumerate` yields, the search
//! derives the Fokker gear with that device at run time ([`crate::gear::runtime::RuntimeGear`])
//! and solves the paper's problem over the element values x (log-scaled, bounds in
//! [`SearchSettings`]):
//!
//! minimise ψ_peak(x)  subject to  t_settle(x) ≤ t_max  (and, for †, second peak ≤ bound).
//!
//! The optimiser is a seeded global stage (the geometric centre of the box and `starts` points
//! of a Halton sequence in the log box, shifted by a random vector from the network's seed:
//! low-discrepancy, so few starts cover the box evenly; the best by the usual feasible-first
//! order is kept), then the stages of [`crate::device_opt::optimise_model`]: pattern search,
//! Nelder–Mead, refinement.
//!
//! **Fastest-mode cap** ([`mode_cap`]). Element values whose gear-with-device state matrix has
//! a mode faster than `max_mode_rate` (default 10⁴ s⁻¹, about thirty times the fastest mode
//! of the gear with the paper's devices, ≈ 3·10² s⁻¹) are refused as infeasible: there the device acts like its limit network (the element
//! that sets the fast mode rigid or absent), which is searched on its own, and the exact
//! propagator's cost grows with that rate (its step count is T ρ(A)).
//! The seed of a network is derived from its canonical key and the run's seed, so a network's
//! result does not depend on which shard or thread ran it, and merged shards equal one run.
//!
//! **Cyclic motions.** 271 of the 551 networks keep a node group that no spring resists (a
//! zero eigenvalue of A, see `model_spec::reduce`). The problem above never looks at
//! eigenvalues: the constraints are on ψ(t) only, and ψ is held by the gear's own torsional
//! stiffness k_ψ, so a device coordinate drifting at constant velocity cannot keep ψ out of the
//! band. Such a device is judged on what it does to ψ, like any other; a zero eigenvalue neither
//! makes it "unstable" nor infeasible. (The test `search_cyclic` checks one.)
//!
//! **Ranking** ([`mod@rank`]): feasible first; ψ_peak; two devices within 0.1 % of each other's
//! ψ_peak are a near-tie, broken by the second peak and then t_settle. Since the first peak
//! (about 15 ms) is set by k_ψ before any device acts, the Pareto sets of (ψ_peak, second peak)
//! and (ψ_peak, t_settle) over the feasible networks are the headline.
//!
//! Every reported optimum is re-evaluated with Dormand–Prince 5(4) at tight tolerances and
//! must agree with the exact path to 1e-6 ([`network::Dp5Check`]).

pub mod figures;
pub mod mode_cap;
pub mod network;
pub mod rank;
pub mod run;
pub mod settings;
pub mod store;

pub use network::{NetworkResult, NetworkStatus, optimise_network};
pub use rank::{Ranking, pareto, rank};
pub use run::run_networks;
pub use settings::{SearchError, SearchSettings, Shard};

/// Every canonical network of 1…`max` elements, in enumeration order (all sizes in order).
pub fn networks(max: usize) -> Vec<model_spec::series_parallel::Net> {
    model_spec::series_parallel::enumerate(max)
        .into_iter()
        .flatten()
        .collect()
}
