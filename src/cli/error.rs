//! The command line's error: printed by `main` as one line, `error: <message>`, with exit
//! code 2. Each layer's typed error converts into it by `#[from]`, so callers (and tests)
//! can match on the cause; the variants of its own are the command line's judgements.

use crate::cli::params_io::ParamsError;
use crate::gear::device::Diagnostic;
use crate::gear::model::ModelError;
use crate::gear::runtime::RuntimeGearError;
use crate::gear::spec_file::SpecFileError;
use crate::report::HistoryError;
use crate::report::csv::CsvError;
use crate::report::svg::FigureError;
use crate::study::StudyError;
use crate::study::calibration::CalibrationError;
use crate::study::device_opt::DeviceOptError;
use crate::study::experiment::ExperimentError;
use crate::study::stability::StabilityError;
use solver::optimise::OptimError;

/// A user-facing failure of a subcommand.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// An option's value, or a combination of options, the command cannot use (the message
    /// names the option).
    #[error("{0}")]
    Usage(String),
    /// A parameter file or `--set` that cannot be read (file, line and column, or the name).
    #[error(transparent)]
    Params(#[from] ParamsError),
    /// A parameter outside its physical domain.
    #[error("parameter '{name}' must be {domain} (its physical domain), got {value:e}")]
    Domain {
        /// The parameter.
        name: String,
        /// `positive` or `nonnegative`.
        domain: &'static str,
        /// The value given.
        value: f64,
    },
    /// Parameter values whose state matrix cannot be computed, with the parameters blamed.
    #[error("{context}{who} out of the range the model can be computed in ({why})")]
    OutOfRange {
        /// What was being checked (an option), or empty.
        context: String,
        /// The parameters named, with their values.
        who: String,
        /// Why the matrix is out of range.
        why: String,
    },
    /// A model that cannot be built, set or evaluated.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// A `--device` expression that does not derive (boxed: the error is large and travels in
    /// every command's `Result`).
    #[error(transparent)]
    Device(Box<RuntimeGearError>),
    /// A `--device` expression that does not parse.
    #[error(transparent)]
    DeviceSyntax(#[from] Diagnostic),
    /// A `--spec` file that cannot be read or derived.
    #[error(transparent)]
    SpecFile(#[from] SpecFileError),
    /// A response that cannot be evaluated.
    #[error(transparent)]
    Experiment(#[from] ExperimentError),
    /// A device optimisation that cannot run.
    #[error(transparent)]
    Optimisation(#[from] DeviceOptError),
    /// An optimiser's settings rejected.
    #[error(transparent)]
    Optimiser(#[from] OptimError),
    /// A stability scan or map that cannot run.
    #[error("stability: {0}")]
    Stability(#[from] StabilityError),
    /// The paper's study that cannot run.
    #[error(transparent)]
    Study(#[from] StudyError),
    /// A calibration that cannot run.
    #[error(transparent)]
    Calibration(#[from] CalibrationError),
    /// A time history the report refuses.
    #[error(transparent)]
    History(#[from] HistoryError),
    /// A CSV file that cannot be written.
    #[error(transparent)]
    Csv(#[from] CsvError),
    /// A figure that cannot be drawn or written.
    #[error(transparent)]
    Figure(#[from] FigureError),
    /// A file or folder that cannot be written.
    #[error(transparent)]
    Write(#[from] crate::report::write::WriteError),
    /// The output stream failed.
    #[error(transparent)]
    Output(#[from] std::io::Error),
    /// A result that cannot be encoded as JSON.
    #[error(transparent)]
    Json(#[from] serde_json::Error),
    /// The response diverges because the gear is unstable.
    #[error(
        "the gear is unstable for these parameters (max Re(eigenvalue) = {max_re} 1/s): its response grows past what can be computed"
    )]
    Unstable {
        /// max Re λ, as printed.
        max_re: String,
    },
    /// A DP5/RK4 run stopped early and `--allow-partial` was not given.
    #[error("the integration {status} (pass --allow-partial to accept it, or use --method exact)")]
    Partial {
        /// How it stopped.
        status: String,
    },
    /// An optimisation found no feasible point (its best point was printed, marked).
    #[error("INFEASIBLE: no {what} device met {constraints} (the printed point is not an optimum)")]
    Infeasible {
        /// The layout or device.
        what: String,
        /// The constraints, as printed.
        constraints: String,
    },
    /// A result that was printed (and written) in full but is incomplete: a scan or search
    /// that stopped at its budget, a part that could not be certified. Marked where shown;
    /// exit code 2.
    #[error("{what} is incomplete (printed, marked): {why}")]
    Incomplete {
        /// What was run.
        what: String,
        /// What is missing, in words.
        why: String,
    },
    /// A robust optimisation that cannot run, or found nothing feasible.
    #[error(transparent)]
    Robust(#[from] crate::study::robust::RobustError),
    /// An explanation that cannot be made.
    #[error(transparent)]
    Explain(#[from] crate::study::explain::ExplainError),
    /// A failure given as text by a module not yet on typed errors (the structure search).
    #[error("{0}")]
    Other(String),
}

impl CliError {
    /// The error with `e`'s message, for causes without a typed variant.
    pub fn msg<E: std::fmt::Display>(e: E) -> Self {
        CliError::Other(e.to_string())
    }
}

/// `CliError(text)`: the former tuple constructor, kept as a function so that the structure
/// search (`src/search/`, edited on another branch) compiles until it moves to the variants.
#[allow(non_snake_case)]
pub fn CliError(message: String) -> CliError {
    CliError::Other(message)
}

impl From<RuntimeGearError> for CliError {
    fn from(e: RuntimeGearError) -> Self {
        CliError::Device(Box::new(e))
    }
}
