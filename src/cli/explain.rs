//! `shimmy explain`: the default device, the paper's S1 and S2 optima, this tool's S1 and S2
//! optima (`shimmy optimise` with its defaults, on the same gear) and the given device, each
//! taken apart by mode, admittance and energy; explain.md and the figures.
//!
//! The calls into the shared CLI option code are all in [`resolve`].

use crate::cli::DeviceArgs;
use crate::gear::model::GearModel;
use crate::gear::{self, GearParams, Layout};
use crate::report::write::OutputDir;
use crate::study::device_opt::{DeviceOptSettings, optimise_device};
use crate::study::experiment::Experiment;
use crate::study::explain::ExplainError;
use crate::study::explain::admittance::admittance;
use crate::study::explain::energy::budget;
use crate::study::explain::modes::breakdown;
use crate::study::explain::report::{self, Explained};
use crate::study::paper::{self, Case};
use clap::Args;
use model_spec::network::Device;
use std::io::Write;
use std::path::PathBuf;

/// The device expressions of the layouts.
pub const S1_EXPRESSION: &str = "spring(k) | damper(c)";
/// See [`S1_EXPRESSION`].
pub const S2_EXPRESSION: &str = "spring(k) | damper(c) | inerter(b)";

/// `shimmy explain`.
#[derive(Debug, Args)]
pub struct ExplainArgs {
    /// Also explain this layout or device expression, and the parameters.
    #[command(flatten)]
    pub what: DeviceArgs,
    /// Output directory for explain.md and the figures.
    #[arg(long, value_name = "DIR", default_value = "out")]
    pub out: PathBuf,
}

/// One device to explain: its model, its network and its labels.
pub struct Subject {
    /// Label in explain.md.
    pub label: String,
    /// Short name in figures and file names.
    pub short: String,
    /// The model.
    pub model: Box<dyn GearModel>,
    /// The device network.
    pub device: Device,
    /// The device's parameter names.
    pub params: Vec<String>,
}

fn input(e: impl std::fmt::Display) -> ExplainError {
    ExplainError::Input(e.to_string())
}

fn network(expr: &str) -> Result<(Device, Vec<String>), ExplainError> {
    let d = crate::gear::device::parse(expr).map_err(input)?;
    Ok((d.device, d.params))
}

/// A layout preset with the paper's device of `case` on gear `gear`.
pub fn paper_subject(case: Case, gear: &GearParams) -> Result<Subject, ExplainError> {
    let r = paper::reported(case);
    let p = GearParams {
        k: r.k,
        c: r.c,
        b: r.b,
        ..*gear
    };
    let (layout, expr, label, short) = match case {
        Case::S1 => (Layout::S1, S1_EXPRESSION, "S1 (the paper's optimum)", "S1"),
        Case::S2 => (Layout::S2, S2_EXPRESSION, "S2 (the paper's optimum)", "S2"),
        _ => (Layout::Default, S1_EXPRESSION, "default damper", "default"),
    };
    let (device, params) = network(expr)?;
    Ok(Subject {
        label: label.into(),
        short: short.into(),
        model: gear::preset(layout, &p)?,
        device,
        params,
    })
}

/// This tool's optimum of `layout` (S1 or S2) on gear `gear`: `shimmy optimise --layout`'s
/// defaults, from the same start. An optimum that misses a constraint is refused, not shown
/// as an optimum.
pub fn optimum_subject(
    layout: Layout,
    gear: &GearParams,
    experiment: &Experiment,
) -> Result<Subject, ExplainError> {
    let start = crate::options::layout_device(layout);
    let r = optimise_device(
        gear,
        layout,
        start,
        experiment,
        &DeviceOptSettings::default(),
    )
    .map_err(input)?;
    let (expr, label, short) = if layout.has_inerter() {
        (S2_EXPRESSION, "S2 (this tool's optimum)", "S2opt")
    } else {
        (S1_EXPRESSION, "S1 (this tool's optimum)", "S1opt")
    };
    if !r.feasible {
        return Err(input(format!(
            "{label}: the optimisation found no feasible device on this gear"
        )));
    }
    let (device, params) = network(expr)?;
    Ok(Subject {
        label: label.into(),
        short: short.into(),
        model: gear::preset(layout, &r.device.fitted_to(gear))?,
        device,
        params,
    })
}

/// The subjects of the command line: default, the paper's S1 and S2, this tool's S1 and S2,
/// then the given device (the only calls into the shared option code).
pub fn resolve(a: &ExplainArgs) -> Result<(Vec<Subject>, Experiment), ExplainError> {
    let experiment = crate::options::experiment(&a.what.params).map_err(input)?;
    let mut given = None;
    let gear = if let Some(expr) = &a.what.device {
        let m = crate::commands::device_model(expr, &a.what.params).map_err(input)?;
        let g = crate::study::experiment::gear_values(&m);
        let (device, params) = network(expr)?;
        given = Some(Subject {
            label: format!("device '{expr}'"),
            short: "given".into(),
            model: Box::new(m),
            device,
            params,
        });
        g
    } else {
        let layout = a.what.layout.unwrap_or(Layout::S2);
        let g = crate::options::gear_params(&a.what.params, layout).map_err(input)?;
        if a.what.layout.is_some() {
            let expr = if layout.has_inerter() {
                S2_EXPRESSION
            } else {
                S1_EXPRESSION
            };
            let (device, params) = network(expr)?;
            given = Some(Subject {
                label: format!("{layout} at the given values"),
                short: "given".into(),
                model: gear::preset(layout, &g)?,
                device,
                params,
            });
        }
        g
    };
    let mut subjects = vec![
        paper_subject(Case::Default, &gear)?,
        paper_subject(Case::S1, &gear)?,
        paper_subject(Case::S2, &gear)?,
        optimum_subject(Layout::S1, &gear, &experiment)?,
        optimum_subject(Layout::S2, &gear, &experiment)?,
    ];
    subjects.extend(given);
    Ok((subjects, experiment))
}

/// Explains one subject.
pub fn explain(s: &Subject, experiment: &Experiment) -> Result<Explained, ExplainError> {
    let modes = breakdown(s.model.as_ref(), experiment)?;
    let value = |n: &str| s.model.get(n);
    let admittance_of = |f: f64| admittance(&s.device, &value, 2.0 * std::f64::consts::PI * f);
    let admittance_at_mode = modes
        .dominant()
        .map_or(nalgebra::Complex::new(f64::NAN, f64::NAN), |m| {
            admittance_of(m.frequency_hz)
        });
    Ok(Explained {
        label: s.label.clone(),
        short: s.short.clone(),
        values: s
            .params
            .iter()
            .filter_map(|n| s.model.get(n).map(|v| (n.clone(), v)))
            .collect(),
        admittance: report::frequencies()
            .into_iter()
            .map(admittance_of)
            .collect(),
        energy: budget(s.model.as_ref(), &s.device, experiment).map_err(|e| e.to_string()),
        admittance_at_mode,
        modes,
    })
}

/// Runs `shimmy explain`: explain.md and the figures are computed first, then each written
/// atomically into `--out` ([`crate::report::write`]), nothing else touched; a failure before
/// the writing has replaced nothing.
pub fn run(a: &ExplainArgs, out: &mut dyn Write) -> Result<(), ExplainError> {
    let (subjects, experiment) = resolve(a)?;
    let write_error = |e: crate::report::write::WriteError| ExplainError::Io {
        path: e.path.display().to_string(),
        why: format!("cannot write: {}", e.source),
    };
    let dir = OutputDir::create(&a.out).map_err(write_error)?;
    let explained = subjects
        .iter()
        .map(|s| explain(s, &experiment))
        .collect::<Result<Vec<_>, _>>()?;
    let speed = subjects[0].model.get("V").unwrap_or(f64::NAN);
    let text = report::markdown(&explained, speed);
    let mut files = report::figures(&explained, experiment.window)?;
    files.insert(0, ("explain.md".to_string(), text.clone()));
    dir.write_all(&files).map_err(write_error)?;
    write!(out, "{text}").map_err(|e| ExplainError::Io {
        path: "stdout".into(),
        why: e.to_string(),
    })
}
