//! The command-line options shared by the subcommands (parameters, band reference, layout),
//! turned into model inputs, and the one-line user error. `commands` and `reproduce` both
//! use this module; it uses neither, so data flows one way.

pub use super::error::CliError;
use super::params_io;
use super::values::SecondPeak;
use super::{MethodArg, ParamArgs};
use crate::gear::model::{GearModel, ModelError};
use crate::gear::{self, GearParams, Layout};
use crate::study;
use crate::study::device_opt::Device;
use crate::study::device_opt::Vary;
use crate::study::experiment::Experiment;
use crate::study::paper::Case;
use model_spec::runtime::ParamError;
use nalgebra::{DMatrix, SMatrix};
use solver::integrate::{Dp5Settings, Rk4Settings};
use solver::metrics::Method;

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
        Some(path) => params_io::load_file(path, &known).map_err(CliError::from)?,
        None => Vec::new(),
    };
    let sets = params_io::parse_sets(&args.set, &known).map_err(CliError::from)?;
    params_io::apply_overrides(&mut values, &sets);
    if !layout.has_inerter() && values.iter().any(|(n, _)| n == "b") {
        return Err(CliError::Usage(format!(
            "parameter 'b' (inertance) is not in layout '{layout}': its device has no inerter (use --layout s2)"
        )));
    }
    for (name, value) in values {
        // Every name was checked against `known` by params_io.
        if !p.set(&name, value) {
            return Err(CliError::Usage(format!("unknown parameter '{name}'")));
        }
    }
    checked_layout_model(&p, layout, "")?;
    Ok(p)
}

/// The built-in gear's `layout` preset at `p`; a value outside its physical domain (the spec
/// in [`crate::gear`] is the one place they are written) is an error naming the parameter.
pub fn layout_model(p: &GearParams, layout: Layout) -> Result<Box<dyn GearModel>, CliError> {
    gear::preset(layout, p).map_err(domain_error)
}

/// The `layout` preset at the defaults with the layout's device: what a scale failure is
/// blamed against.
pub fn layout_base(layout: Layout) -> Box<dyn GearModel> {
    let p = layout_device(layout).fitted_to(&GearParams::default());
    // The defaults lie in every domain (a unit test of the gear says so).
    gear::preset(layout, &p).expect("the defaults of a built-in layout build")
}

/// A parameter outside its domain, in the CLI's wording: names in single quotes, the physical
/// meaning stated.
pub fn domain_error(e: ModelError) -> CliError {
    match e {
        ModelError::Param(ParamError::NotPositive { name, value }) => CliError::Domain {
            name,
            domain: "positive",
            value,
        },
        ModelError::Param(ParamError::Negative { name, value }) => CliError::Domain {
            name,
            domain: "nonnegative",
            value,
        },
        other => other.into(),
    }
}

/// The state matrix of `model` as the solver sees it, or why it cannot be formed.
fn state_matrix(model: &dyn GearModel) -> Result<DMatrix<f64>, String> {
    model.state_matrix().map_err(|e| e.to_string())
}

/// The scale guard's verdict on the state matrix of `model` (`None`: computable).
fn scale_error(model: &dyn GearModel) -> Option<String> {
    let a = match state_matrix(model) {
        Ok(a) => a,
        Err(e) => return Some(e),
    };
    let verdict: Result<Option<String>, ModelError> = crate::with_state_count!(a.nrows(), N => Ok(solver::guard::check_matrix_scale(
            &SMatrix::<f64, N, N>::from_iterator(a.iter().copied()),
        )
        .err()
        .map(|e| e.to_string())));
    verdict.unwrap_or_else(|e| Some(e.to_string()))
}

/// Why exact propagation of `model` would be too slow (`None`: within [`EXACT_STEP_BUDGET`]).
fn step_budget_error(model: &dyn GearModel) -> Option<String> {
    let mut b = state_matrix(model).ok()?;
    // Exact propagation takes window · ‖B‖₁ steps (B: A balanced, θ_max = 1 per step); past
    // the budget a run takes seconds, and the modes it would resolve are far above any gear's.
    // Balancing terminates only on a matrix in scale: check that first.
    if scale_error(model).is_some() {
        return None;
    }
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

/// Refuses a model whose exact propagation would exceed [`EXACT_STEP_BUDGET`], naming the
/// parameters responsible against `base` (commands that propagate exactly call it; DP5/RK4
/// have their own step bounds and report a partial run instead).
pub fn check_step_budget(model: &dyn GearModel, base: &dyn GearModel) -> Result<(), CliError> {
    match step_budget_error(model) {
        None => Ok(()),
        Some(why) => Err(blame_by(model, base, &why, "", |q| {
            step_budget_error(q).is_some()
        })),
    }
}

/// Exact steps a command may spend on one response: 5e5 steps resolve modes up to about
/// 1e6 1/s over the 0.5 s window (a real gear's fastest are below 1e4 1/s) and take well
/// under a second; beyond it a run would take many seconds.
pub const EXACT_STEP_BUDGET: f64 = 5e5;

/// Refuses a model whose state matrix is out of the computable range, naming the parameters
/// responsible against `base` (see the module docs); `context` prefixes the message.
pub fn check_scale(
    model: &dyn GearModel,
    base: &dyn GearModel,
    context: &str,
) -> Result<(), CliError> {
    match scale_error(model) {
        None => Ok(()),
        Some(why) => Err(blame(model, base, &why, context)),
    }
}

/// The error for a state matrix out of range (`why`), naming the parameters responsible.
pub fn blame(model: &dyn GearModel, base: &dyn GearModel, why: &str, context: &str) -> CliError {
    blame_by(model, base, why, context, |q| scale_error(q).is_some())
}

/// The error `why`, naming the parameters that differ from `base` and whose reset alone to
/// `base`'s value makes `fails` false; if no single reset does, those of extreme magnitude
/// (beyond 1e±20), or else every changed one.
fn blame_by(
    model: &dyn GearModel,
    base: &dyn GearModel,
    why: &str,
    context: &str,
    fails: impl Fn(&dyn GearModel) -> bool,
) -> CliError {
    let changed: Vec<(String, f64, f64)> = model
        .param_names()
        .into_iter()
        .filter_map(|n| {
            let (v, d) = (model.get(&n)?, base.get(&n)?);
            (d != v).then_some((n, v, d))
        })
        .collect();
    blame_changed(&changed, why, context, |n, d| {
        let mut q = model.boxed_clone();
        q.set(n, d).is_err() || fails(q.as_ref())
    })
}

/// The error `why` for `changed` (name, value, default) values, naming those whose reset
/// alone to the default makes `still_fails` false (see [`blame_by`]).
fn blame_changed(
    changed: &[(String, f64, f64)],
    why: &str,
    context: &str,
    still_fails: impl Fn(&str, f64) -> bool,
) -> CliError {
    let mut named: Vec<(&str, f64)> = changed
        .iter()
        .filter(|(n, _, d)| !still_fails(n, *d))
        .map(|(n, v, _)| (n.as_str(), *v))
        .collect();
    if named.is_empty() {
        named = changed
            .iter()
            .filter(|(_, v, _)| *v != 0.0 && !(1e-20..=1e20).contains(&v.abs()))
            .map(|(n, v, _)| (n.as_str(), *v))
            .collect();
    }
    if named.is_empty() {
        named = changed.iter().map(|(n, v, _)| (n.as_str(), *v)).collect();
    }
    let list = named
        .iter()
        .map(|(n, v)| format!("'{n}' = {v:.3e}"))
        .collect::<Vec<_>>()
        .join(", ");
    let who = match named.len() {
        0 => "the parameters".to_string(),
        1 => format!("parameter {list}"),
        _ => format!("parameters {list}"),
    };
    CliError::OutOfRange {
        context: context.to_string(),
        who,
        why: why.to_string(),
    }
}

/// The `layout` preset at `p`, refused by name when a value is outside its domain, or when
/// the state matrix cannot be formed or is out of the computable range (the parameters
/// responsible named against the layout's defaults); `context` prefixes the message.
pub fn checked_layout_model(
    p: &GearParams,
    layout: Layout,
    context: &str,
) -> Result<Box<dyn GearModel>, CliError> {
    // Why the preset at `q` cannot be computed (None: it can).
    let failure = |q: &GearParams| match gear::preset(layout, q) {
        Ok(m) => scale_error(m.as_ref()),
        Err(e) => Some(e.to_string()),
    };
    match gear::preset(layout, p) {
        Err(
            e @ ModelError::Param(ParamError::NotPositive { .. } | ParamError::Negative { .. }),
        ) => Err(domain_error(e)),
        result => {
            let Some(why) = failure(p) else {
                return result.map_err(CliError::from);
            };
            let base = layout_device(layout).fitted_to(&GearParams::default());
            let changed: Vec<(String, f64, f64)> = p
                .values()
                .into_iter()
                .filter_map(|(n, v)| {
                    base.get(n)
                        .filter(|d| *d != v)
                        .map(|d| (n.to_string(), v, d))
                })
                .collect();
            Err(blame_changed(&changed, &why, context, |n, d| {
                let mut q = *p;
                q.set(n, d);
                failure(&q).is_some()
            }))
        }
    }
}

/// The experiment the parameter options ask for.
pub fn experiment(args: &ParamArgs) -> Result<Experiment, CliError> {
    Ok(Experiment {
        band_reference: args.band_ref.reference,
        ..Default::default()
    })
}

/// The integration method `--method` names (RK4 at 10 µs steps).
pub fn method(arg: MethodArg) -> Method {
    match arg {
        MethodArg::Exact => Method::default(),
        MethodArg::Dp5 => Method::Dp5(Dp5Settings::default()),
        // 10 µs steps: RK4's error is then ~1e-10 of the response (see tests/it/fokker_solver.rs).
        MethodArg::Rk4 => Method::Rk4(Rk4Settings::with_step(1e-5).unwrap_or_default()),
    }
}

/// Checks `--min-damping`: a damping ratio in [0, 1).
pub fn min_damping(v: f64) -> Result<f64, CliError> {
    if (0.0..1.0).contains(&v) {
        Ok(v)
    } else {
        Err(CliError::Usage(format!(
            "--min-damping {v} is not a damping ratio in [0, 1)"
        )))
    }
}

/// Checks the names of `--vary NAME=LO:HI` (parsed by clap) against the parameters of `m`.
pub fn check_vary(vary: &[Vary], m: &dyn GearModel) -> Result<Vec<Vary>, CliError> {
    for v in vary {
        if m.get(&v.name).is_none() {
            return Err(crate::gear::model::unknown_param(m, &v.name).into());
        }
    }
    Ok(vary.to_vec())
}

/// Checks the names of `--vary NAME=LO:HI` against the device parameters of a run-time
/// device: the gear's own parameters are fixed (a device may not name them), so varying one
/// would optimise the gear and report the device unchanged.
pub fn check_device_vary(
    vary: &[Vary],
    m: &crate::gear::runtime::RuntimeGear,
) -> Result<Vec<Vary>, CliError> {
    let params = m.device_params();
    for v in vary {
        if !params.contains(&v.name) {
            let hint = model_spec::suggest::did_you_mean(&model_spec::suggest::suggest(
                &v.name,
                params.iter().map(String::as_str),
            ));
            return Err(CliError::Usage(format!(
                "--vary '{}' is not a parameter of the device '{}' (its parameters: {}){hint}",
                v.name,
                m.expression(),
                params.join(", ")
            )));
        }
    }
    Ok(vary.to_vec())
}

/// Sets `model`'s parameters from `--params FILE` and the `--set`s, in that order (every name
/// must be one of the model's), then refuses values whose state matrix cannot be formed or is
/// out of the computable range, naming the parameters responsible against the model's values
/// before the options.
pub fn apply_param_args(model: &mut dyn GearModel, args: &ParamArgs) -> Result<(), CliError> {
    let known = model.param_names();
    let mut values = match &args.params {
        Some(path) => params_io::load_file(path, &known)?,
        None => Vec::new(),
    };
    let sets = params_io::parse_sets(&args.set, &known)?;
    params_io::apply_overrides(&mut values, &sets);
    let defaults = model.boxed_clone();
    model.set_all(&values)?;
    // A --set can make a block singular or A non-finite: say so now, naming the parameter,
    // not as a NaN later.
    check_scale(model, defaults.as_ref(), "")
}

/// Checks `--t-settle-max`: a positive time in s.
pub fn t_settle_max(v: f64) -> Result<f64, CliError> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(CliError::Usage(format!(
            "--t-settle-max must be a positive time in s, got {v}"
        )))
    }
}

/// The bound `--second-peak` asks for: none, a positive amplitude in rad, or the paper's
/// (the value the option takes when given bare), which only the built-in layouts have:
/// `paper` computes it there and is `None` elsewhere.
pub fn second_peak_bound(
    asked: Option<SecondPeak>,
    paper: Option<&dyn Fn() -> Result<f64, CliError>>,
) -> Result<Option<f64>, CliError> {
    match (asked, paper) {
        (None, _) => Ok(None),
        (Some(SecondPeak::Bound(x)), _) => Ok(Some(x)),
        (Some(SecondPeak::Paper), Some(paper)) => paper().map(Some),
        (Some(SecondPeak::Paper), None) => Err(CliError::Usage(
            "--second-peak needs a bound in rad here (the paper's bound belongs to its layouts)"
                .into(),
        )),
    }
}
