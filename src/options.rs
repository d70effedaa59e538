//! The command-line options shared by the subcommands (parameters, band reference, layout),
//! turned into model inputs, and the one-line user error. `commands` and `reproduce` both
//! use this module; it uses neither, so data flows one way.

use crate::cli::{LayoutArg, ParamArgs};
use crate::device_opt::Device;
use crate::experiment::{BandReference, Experiment};
use crate::fokker;
use crate::gear::{GearParams, Layout};
use crate::paper::Case;
use crate::params_io;
use crate::study;
use nalgebra::SMatrix;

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
    if !layout.has_inerter() && values.iter().any(|(n, _)| n == "b") {
        return Err(CliError(format!(
            "parameter 'b' (inertance) is not in layout '{layout}': its device has no inerter (use --layout s2)"
        )));
    }
    for (name, value) in values {
        // Every name was checked against `known` by params_io.
        if !p.set(&name, value) {
            return Err(CliError(format!("unknown parameter '{name}'")));
        }
    }
    fokker::check_domains(&p, layout).map_err(CliError)?;
    p.validate(layout).map_err(CliError::msg)?;
    check_scale(&p, layout, "")?;
    Ok(p)
}

/// The scale guard's verdict on the state matrix of `p` (`None`: computable).
fn scale_error(p: &GearParams, layout: Layout) -> Option<String> {
    let a = match crate::hand::state_matrix(p, layout) {
        Ok(a) => a,
        Err(e) => return Some(e.to_string()),
    };
    let verdict = match layout {
        Layout::Default | Layout::S1 => solver::guard::check_matrix_scale(
            &SMatrix::<f64, 8, 8>::from_iterator(a.iter().copied()),
        ),
        Layout::S2 => solver::guard::check_matrix_scale(&SMatrix::<f64, 9, 9>::from_iterator(
            a.iter().copied(),
        )),
    };
    verdict.err().map(|e| e.to_string())
}

/// Why exact propagation of `p` would be too slow (`None`: within [`EXACT_STEP_BUDGET`]).
fn step_budget_error(p: &GearParams, layout: Layout) -> Option<String> {
    let mut b = crate::hand::state_matrix(p, layout).ok()?;
    // Exact propagation takes window · ‖B‖₁ steps (B: A balanced, θ_max = 1 per step); past
    // the budget a run takes seconds, and the modes it would resolve are far above any gear's.
    // Balancing terminates here: the scale check has passed.
    nalgebra::linalg::balancing::balance_parlett_reinsch(&mut b);
    let norm = b
        .column_iter()
        .map(|c| c.iter().map(|x| x.abs()).sum::<f64>())
        .fold(0.0, f64::max);
    let steps = solver::metrics::PAPER_WINDOW * norm;
    (steps > EXACT_STEP_BUDGET).then(|| {
        format!(
            "its fastest dynamics (balanced norm {norm:.3e} 1/s) need {steps:.2e} exact steps over the window, above the budget {EXACT_STEP_BUDGET:e}"
        )
    })
}

/// Refuses parameters whose exact propagation would exceed [`EXACT_STEP_BUDGET`], naming the
/// parameters responsible (commands that propagate exactly call it; DP5/RK4 have their own
/// step bounds and report a partial run instead).
pub fn check_step_budget(p: &GearParams, layout: Layout) -> Result<(), CliError> {
    match step_budget_error(p, layout) {
        None => Ok(()),
        Some(why) => Err(blame_by(p, layout, &why, "", |q| {
            step_budget_error(q, layout).is_some()
        })),
    }
}

/// Exact steps a command may spend on one response: 5e5 steps resolve modes up to about
/// 1e6 1/s over the 0.5 s window (a real gear's fastest are below 1e4 1/s) and take well
/// under a second; beyond it a run would take many seconds.
pub const EXACT_STEP_BUDGET: f64 = 5e5;

/// Refuses parameters whose state matrix is out of the computable range, naming the
/// parameters responsible (see the module docs); `context` prefixes the message.
pub fn check_scale(p: &GearParams, layout: Layout, context: &str) -> Result<(), CliError> {
    match scale_error(p, layout) {
        None => Ok(()),
        Some(why) => Err(blame(p, layout, &why, context)),
    }
}

/// The error for a state matrix out of range (`why`), naming the parameters responsible.
pub fn blame(p: &GearParams, layout: Layout, why: &str, context: &str) -> CliError {
    blame_by(p, layout, why, context, |q| {
        scale_error(q, layout).is_some()
    })
}

/// The error `why`, naming the changed parameters whose reset alone makes `fails` false.
fn blame_by(
    p: &GearParams,
    layout: Layout,
    why: &str,
    context: &str,
    fails: impl Fn(&GearParams) -> bool,
) -> CliError {
    let base = layout_device(layout).fitted_to(&GearParams::default());
    let changed: Vec<(&str, f64, f64)> = p
        .values()
        .into_iter()
        .filter_map(|(n, v)| base.get(n).filter(|d| *d != v).map(|d| (n, v, d)))
        .collect();
    let mut named: Vec<(&str, f64)> = changed
        .iter()
        .filter(|(n, _, d)| {
            let mut q = *p;
            q.set(n, *d);
            !fails(&q)
        })
        .map(|(n, v, _)| (*n, *v))
        .collect();
    if named.is_empty() {
        named = changed
            .iter()
            .filter(|(_, v, _)| *v != 0.0 && !(1e-20..=1e20).contains(&v.abs()))
            .map(|(n, v, _)| (*n, *v))
            .collect();
    }
    if named.is_empty() {
        named = changed.iter().map(|(n, v, _)| (*n, *v)).collect();
    }
    let list = named
        .iter()
        .map(|(n, v)| format!("'{n}' = {v:e}"))
        .collect::<Vec<_>>()
        .join(", ");
    let who = match named.len() {
        0 => "the parameters".to_string(),
        1 => format!("parameter {list}"),
        _ => format!("parameters {list}"),
    };
    CliError(format!(
        "{context}{who} out of the range the model can be computed in ({why})"
    ))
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
