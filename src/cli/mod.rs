//! The `shimmy` command line: the argument definitions (clap) here, the subcommands in
//! [`commands`] (the built-in layouts and `--device`), [`spec_commands`] (`--spec FILE`) and
//! [`reproduce`], the work they share on any model in [`model_commands`], the options they
//! share in [`options`], the options' typed values (clap value parsers) in [`values`],
//! parameter files and `--set` in [`params_io`], and the results (`#[derive(Serialize)]`
//! structs printed as JSON or text) in [`output`]. `main.rs` parses and dispatches to
//! [`commands::run`].

pub mod commands;
pub mod error;
pub mod explain;
pub mod model_commands;
pub mod options;
pub mod output;
pub mod params_io;
pub mod progress;
pub mod reproduce;
pub mod robust;
pub mod search;
pub mod spec_commands;
pub mod values;

use crate::gear::Layout;
use clap::{Args, Parser, Subcommand, ValueEnum};
use std::path::PathBuf;
use values::{BandRef, Checked, SecondPeak, SpeedRange};

/// Landing-gear shimmy: simulate the Fokker 100 main gear, optimise its shimmy-suppression
/// device and reproduce the paper's study.
#[derive(Debug, Parser)]
#[command(name = "shimmy", version, about, long_about = None)]
pub struct Cli {
    /// What to run.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run the paper's whole study: tables, sweeps, figures, results.json.
    Reproduce(ReproduceArgs),
    /// Simulate one response (α(0) = 0.1 rad) and print its metrics.
    Simulate(SimulateArgs),
    /// Optimise the device of layout S1 or S2 (pattern search, Nelder–Mead, Clarabel refinement).
    Optimise(OptimiseArgs),
    /// Eigenvalues, damping ratios and the critical speed over a speed range.
    Stability(StabilityArgs),
    /// Identify the fifteen unknown parameters from the paper's reported numbers.
    Calibrate(CalibrateArgs),
    /// Optimise every spring/damper/inerter network of up to N elements and rank them.
    Search(search::SearchArgs),
    /// Optimise the device for the worst ψ_peak over a speed range, with a damping margin and
    /// degraded dampers (every name of a --device expression is varied).
    Robust(robust::RobustArgs),
    /// Why the inerter helps: modes, their shares of ψ, the device admittance, the energy (of
    /// the default device, the paper's S1 and S2, and a --layout or --device if given).
    Explain(explain::ExplainArgs),
}

/// Parameter options shared by every subcommand that runs the model.
#[derive(Debug, Clone, Args)]
pub struct ParamArgs {
    /// A TOML or JSON table of parameter values by docs/model.md's names (e.g. `sigma = 0.4`).
    #[arg(long, value_name = "FILE")]
    pub params: Option<PathBuf>,
    /// Override one parameter or device value: NAME=VALUE (repeatable; applied after --params).
    #[arg(long = "set", value_name = "NAME=VALUE")]
    pub set: Vec<String>,
    /// Reference amplitude of the ±10 % settling band: `paper` (0.015 rad) or `computed`, or a
    /// number in rad.
    #[arg(
        long = "band-ref",
        value_name = "paper|computed|RAD",
        default_value = "paper",
        allow_hyphen_values = true,
        value_parser = Checked(values::band_ref)
    )]
    pub band_ref: BandRef,
}

/// The device options `robust` and `explain` share: a built-in layout or a device expression,
/// and the parameter options.
#[derive(Debug, Clone, Args)]
pub struct DeviceArgs {
    /// The device layout (default and s1 are spring ∥ damper, s2 adds the inerter), at its
    /// --set values.
    #[arg(long, value_enum)]
    pub layout: Option<Layout>,
    /// A device expression of the spec's grammar between the gear's ε node and the ground,
    /// e.g. `'spring(k) | damper(c) | inerter(b)'`, at its --set values. Replaces --layout.
    #[arg(long, value_name = "EXPR", conflicts_with = "layout")]
    pub device: Option<String>,
    /// Parameter options.
    #[command(flatten)]
    pub params: ParamArgs,
}

/// `shimmy reproduce`.
#[derive(Debug, Args)]
pub struct ReproduceArgs {
    /// Output directory for results.json, CSV time histories and SVG figures.
    #[arg(long, value_name = "DIR", default_value = "out")]
    pub out: PathBuf,
    /// Parameter options.
    #[command(flatten)]
    pub params: ParamArgs,
    /// Print only the tables (no progress lines).
    #[arg(long)]
    pub quiet: bool,
}

/// `shimmy simulate`.
#[derive(Debug, Args)]
pub struct SimulateArgs {
    /// The device layout.
    #[arg(long, value_enum, default_value = "default")]
    pub layout: Layout,
    /// A device given as an expression of the spec's device grammar, placed between the
    /// built-in gear's ε node and the ground, e.g. `'spring(k) | damper(c)'`; its parameters
    /// are the names in it (set them with --set). Replaces --layout.
    #[arg(long, value_name = "EXPR", conflicts_with = "layout")]
    pub device: Option<String>,
    /// A whole model in a spec file (the `model!` syntax, the part inside the braces), derived
    /// at run time; its parameters are the file's (set them with --set/--params). Replaces
    /// --layout and --device.
    #[arg(long, value_name = "FILE", conflicts_with_all = ["layout", "device"])]
    pub spec: Option<PathBuf>,
    /// With --spec: the coordinate whose response is measured (ψ's metrics).
    #[arg(long, value_name = "NAME", default_value = "psi", requires = "spec")]
    pub output: String,
    /// Parameter options.
    #[command(flatten)]
    pub params: ParamArgs,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
    /// Write the time history (t and every state) to this CSV file.
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
    /// Integration method.
    #[arg(long, value_enum, default_value = "exact")]
    pub method: MethodArg,
    /// Accept a DP5/RK4 run that stopped early (step-size underflow, divergence, step
    /// budget): its metrics are printed marked PARTIAL with exit code 0 instead of 2.
    #[arg(long = "allow-partial")]
    pub allow_partial: bool,
}

/// How a response is computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum MethodArg {
    /// Exact propagation x(t) = e^{At} x₀ (the model is linear).
    Exact,
    /// Adaptive Dormand–Prince 5(4).
    Dp5,
    /// Fixed-step classical Runge–Kutta.
    Rk4,
}

/// `shimmy optimise`.
#[derive(Debug, Args)]
pub struct OptimiseArgs {
    /// The device layout to optimise (or give --device).
    #[arg(long, value_enum, required_unless_present_any = ["device", "spec"])]
    pub layout: Option<Layout>,
    /// A device given as an expression of the spec's device grammar, placed between the
    /// built-in gear's ε node and the ground, e.g. `'spring(k) | damper(c)'`; its parameters
    /// are the names in it (set them with --set). Replaces --layout.
    #[arg(long, value_name = "EXPR", conflicts_with = "layout")]
    pub device: Option<String>,
    /// A whole model in a spec file (the `model!` syntax, the part inside the braces), derived
    /// at run time; its parameters are the file's (set them with --set/--params). Replaces
    /// --layout and --device.
    #[arg(long, value_name = "FILE", conflicts_with_all = ["layout", "device"])]
    pub spec: Option<PathBuf>,
    /// With --spec: the coordinate whose response is measured (ψ's metrics).
    #[arg(long, value_name = "NAME", default_value = "psi", requires = "spec")]
    pub output: String,
    /// With --device: vary only this parameter, over LO:HI (repeatable). Default: every
    /// device parameter, over the range of the element that uses it (spring 1e3:1e8 N m/rad,
    /// damper 1e2:1e6 N m s/rad, inerter 1:1e4 kg m²), from its --set value or default.
    /// With --spec: required (nothing in a spec file says which parameters are the device).
    #[arg(long = "vary", value_name = "NAME=LO:HI", value_parser = Checked(values::vary))]
    pub vary: Vec<crate::study::device_opt::Vary>,
    /// Also restrict the second peak (the paper's †): with no value, to the second peak of the
    /// paper's reported † device on this gear; with a value, to that bound in rad.
    #[arg(
        long = "second-peak",
        value_name = "RAD",
        num_args = 0..=1,
        default_missing_value = "paper",
        allow_negative_numbers = true,
        value_parser = Checked(values::second_peak)
    )]
    pub second_peak: Option<SecondPeak>,
    /// Settling-time limit (s).
    #[arg(
        long = "t-settle-max",
        value_name = "S",
        default_value_t = crate::study::paper::T_SETTLE_MAX,
        allow_negative_numbers = true
    )]
    pub t_settle_max: f64,
    /// Parameter options.
    #[command(flatten)]
    pub params: ParamArgs,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
}

/// `shimmy stability`.
#[derive(Debug, Args)]
pub struct StabilityArgs {
    /// The device layout.
    #[arg(long, value_enum, default_value = "default")]
    pub layout: Layout,
    /// A device given as an expression of the spec's device grammar, placed between the
    /// built-in gear's ε node and the ground, e.g. `'spring(k) | damper(c)'`; its parameters
    /// are the names in it (set them with --set). Replaces --layout.
    #[arg(long, value_name = "EXPR", conflicts_with = "layout")]
    pub device: Option<String>,
    /// A whole model in a spec file (the `model!` syntax, the part inside the braces), derived
    /// at run time; its parameters are the file's (set them with --set/--params). Replaces
    /// --layout and --device.
    #[arg(long, value_name = "FILE", conflicts_with_all = ["layout", "device"])]
    pub spec: Option<PathBuf>,
    /// Speed range scanned for every crossing (m/s), as A:B.
    #[arg(
        long = "speed-range",
        value_name = "A:B",
        default_value = "1:150",
        allow_hyphen_values = true,
        value_parser = Checked(values::speed_range)
    )]
    pub speed_range: SpeedRange,
    /// Damping-ratio margin ζ_min in [0, 1): a speed counts as unstable where some mode's
    /// damping ratio is below it (0: the imaginary axis).
    #[arg(long = "min-damping", value_name = "ZETA", default_value_t = 0.0)]
    pub min_damping: f64,
    /// Parameter options.
    #[command(flatten)]
    pub params: ParamArgs,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
}

/// `shimmy calibrate`.
#[derive(Debug, Args)]
pub struct CalibrateArgs {
    /// Parameter options (the start of the identification).
    #[command(flatten)]
    pub params: ParamArgs,
    /// Write the identified parameter set to this JSON file (readable by `--params`).
    #[arg(long, value_name = "FILE")]
    pub write: Option<PathBuf>,
    /// Start with a global pattern search (complete poll, initial mesh 0.02 of each log
    /// range) of at most N misfit evaluations before the Levenberg–Marquardt steps.
    #[arg(long, value_name = "N")]
    pub global: Option<usize>,
    /// Stop the Levenberg–Marquardt stage once it has used N misfit evaluations (checked
    /// between iterations, so one Jacobian's 2n + 1 evaluations may run past it; default
    /// 100 (2n + 1) for n unknowns); a run stopped by this cap is printed marked INCOMPLETE and
    /// exits with 2.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=1_000_000))]
    pub max_evaluations: Option<u32>,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
    /// No progress bar on stderr (there is none either when stderr is not a terminal).
    #[arg(long)]
    pub quiet: bool,
}

/// clap's rendered usage error as the one line every `shimmy` error is: its error line and
/// any tip ("a similar argument exists: ...") in parentheses, then its help hint; the usage
/// block is dropped (`--help` shows it).
pub fn one_line(rendered: &str) -> String {
    let mut error = Vec::new();
    let mut tips = Vec::new();
    let mut hint = None;
    let mut in_usage = false;
    for line in rendered.lines().map(str::trim) {
        if line.is_empty() {
            in_usage = false;
        } else if line.starts_with("Usage:") {
            in_usage = true;
        } else if in_usage {
            // Continuation lines of a long usage.
        } else if line.starts_with("For more information") {
            hint = Some(line);
        } else if line.starts_with("tip:") {
            tips.push(line);
        } else {
            error.push(line);
        }
    }
    let mut s = error.join(" ");
    if !tips.is_empty() {
        s.push_str(&format!(" ({})", tips.join("; ")));
    }
    if let Some(h) = hint {
        s.push_str(&format!(". {h}"));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_clap_error_becomes_one_line_with_its_tip_and_hint() {
        // clap 4's rendering of a misspelt option, as printed without colour.
        let rendered = "error: unexpected argument '--layot' found\n\n  tip: a similar argument exists: '--layout'\n\nUsage: shimmy simulate --layout <LAYOUT>\n\nFor more information, try '--help'.\n";
        assert_eq!(
            one_line(rendered),
            "error: unexpected argument '--layot' found (tip: a similar argument exists: '--layout'). For more information, try '--help'."
        );
    }
}
