//! The command-line options shared by the subcommands (parameters, band reference, layout),
//! turned into model inputs, and the one-line user error. `commands` and `reproduce` both
//! use this module; it uses neither, so data flows one way.

use crate::cli::{LayoutArg, ParamArgs};
use crate::device_opt::Device;
use crate::experiment::{BandReference, Experiment};
use crate::gear::{GearParams, Layout};
use crate::paper::Case;
use crate::params_io;
use crate::study;

/// A user-facing failure: printed as one line, exit code 2.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct CliError(pub String);

impl CliError {
    /// The error with `e`'s message.
    pub fn msg<E: std::fmt::Display>(e: E) -> Self {
        CliError(e.to_string())
    }
}

/// The layout a command-line name stands for.
pub fn layout(arg: LayoutArg) -> Layout {
    match arg {
        LayoutArg::Default => Layout::Default,
        LayoutArg::S1 => Layout::S1,
        LayoutArg::S2 => Layout::S2,
    }
}

/// The device a layout starts with: the default damper for `default` and `s1`, the paper's
/// S2 device for `s2` (S2 needs an inerter, b > 0).
pub fn layout_device(layout: Layout) -> Device {
    match layout {
        Layout::Default | Layout::S1 => study::paper_device(Case::Default),
        Layout::S2 => study::paper_device(Case::S2),
    }
}

/// Gear parameters from the defaults, the layout's device, `--params FILE` and `--set`s, in
/// that order.
pub fn gear_params(args: &ParamArgs, layout: Layout) -> Result<GearParams, CliError> {
    let mut p = layout_device(layout).fitted_to(&GearParams::default());
    let known = GearParams::NAMES;
    let mut values = match &args.params {
        Some(path) => params_io::load_file(path, &known).map_err(CliError::msg)?,
        None => Vec::new(),
    };
    let sets = params_io::parse_sets(&args.set, &known).map_err(CliError::msg)?;
    params_io::apply_overrides(&mut values, &sets);
    for (name, value) in values {
        if name == "b" && !layout.has_inerter() {
            return Err(CliError(format!(
                "parameter 'b' is not used by layout '{layout}' (it has no inerter); its device parameters are k, c"
            )));
        }
        // Every name was checked against `known` by params_io.
        if !p.set(&name, value) {
            return Err(CliError(format!("unknown parameter '{name}'")));
        }
    }
    p.validate(layout).map_err(CliError::msg)?;
    Ok(p)
}

/// The experiment the parameter options ask for.
pub fn experiment(args: &ParamArgs) -> Result<Experiment, CliError> {
    let band_reference = match args.band_ref.as_str() {
        "paper" => BandReference::Paper,
        "computed" => BandReference::ComputedDefault,
        other => match other.parse::<f64>() {
            Ok(v) if v.is_finite() && v > 0.0 => BandReference::Value(v),
            _ => {
                return Err(CliError(format!(
                    "--band-ref '{other}' is neither 'paper', 'computed' nor a positive amplitude in rad"
                )));
            }
        },
    };
    Ok(Experiment {
        band_reference,
        ..Default::default()
    })
}
