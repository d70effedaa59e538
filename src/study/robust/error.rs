//! Why a robust optimisation could not run, or did not find what was asked for.

use crate::gear::model::ModelError;
use crate::study::experiment::ExperimentError;

/// Why `shimmy robust` failed. Every message is one line naming the offending option,
/// parameter or device.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RobustError {
    /// An option is out of its documented range.
    #[error("{option} {value}: {why}")]
    Setting {
        /// The option, e.g. `--speeds`.
        option: &'static str,
        /// The value given, as text.
        value: String,
        /// What it must be.
        why: String,
    },
    /// `--degraded` was given for a device that has no damper to degrade.
    #[error("--degraded: device '{0}' has no damper (no parameter used in a damper(..) element)")]
    NoDamper(String),
    /// The model has no parameter the problem needs (e.g. the speed `V`).
    #[error("the model {model} has no parameter '{name}'")]
    MissingParameter {
        /// The model's name.
        model: String,
        /// The parameter.
        name: String,
    },
    /// The shared parameter options (`--params`, `--set`, `--band-ref`) were rejected; the
    /// message is theirs.
    #[error("{0}")]
    Input(String),
    /// The model could not be built or set.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// The model could not be evaluated.
    #[error(transparent)]
    Experiment(#[from] ExperimentError),
    /// The optimiser rejected its input.
    #[error("optimiser: {0}")]
    Optimiser(#[from] solver::optimise::OptimError),
    /// The reported optimum met no constraint set (printed first, marked INFEASIBLE).
    #[error(
        "INFEASIBLE: no device met the robust constraints ({0}); the printed point is not an optimum"
    )]
    Infeasible(String),
    /// The optimisation stopped on a budget (an evaluation cap or the work budget) before
    /// its final stage converged; the best point found was printed and written, marked.
    #[error(
        "CUT SHORT: the robust optimisation stopped on its {0} before converging; the printed point is the best found, not a verified optimum"
    )]
    CutShort(String),
    /// The DP5 re-check of the reported optimum disagreed with the exact propagator.
    #[error(
        "the DP5 re-check disagrees with the exact propagator at V = {speed} m/s (relative deviation {deviation:.2e} > 1e-6)"
    )]
    Unverified {
        /// The grid speed.
        speed: f64,
        /// The deviation.
        deviation: f64,
    },
    /// A file could not be written.
    #[error("{path}: {why}")]
    Io {
        /// The file.
        path: String,
        /// The error.
        why: String,
    },
}
