//! `shimmy simulate|optimise|stability --spec FILE`: the subcommands on a whole model read
//! from a spec file ([`crate::gear::spec_file::SpecFileGear`]). The JSON keys are those of the
//! built-in layouts; `lambda_max` and `v1_max` appear only where the model defines Λ and v₁.

use super::options::{CliError, experiment};
use super::options::{min_damping, parse_vary, speed_range};
use super::output::{
    OptimumView, constraints_text, merge_keys, report_optimum, report_stability, stage_rows,
};
use super::{OptimiseArgs, ParamArgs, SimulateArgs, StabilityArgs};
use crate::gear::model::GearModel;
use crate::gear::spec_file::SpecFileGear;
use crate::study;
use crate::study::device_opt::{self, DeviceOptSettings};
use serde_json::json;
use std::io::Write;
use std::path::Path;

/// The model of the spec file at `path`, measured at `output`, its parameters from the file's
/// defaults, `--params FILE` and `--set`s, in that order.
pub fn spec_model(
    path: &Path,
    output: Option<&str>,
    args: &ParamArgs,
) -> Result<SpecFileGear, CliError> {
    let mut m = match output {
        Some(o) => SpecFileGear::load(path, o),
        None => SpecFileGear::load_unmeasured(path),
    }?;
    super::options::apply_param_args(&mut m, args)?;
    Ok(m)
}

fn model_json(m: &SpecFileGear) -> serde_json::Value {
    json!({ "spec": m.file(), "model": m.name(), "output": m.output_coordinate() })
}

/// `shimmy simulate --spec FILE`.
pub fn simulate(a: &SimulateArgs, path: &Path, out: &mut dyn Write) -> Result<(), CliError> {
    let m = spec_model(path, Some(&a.output), &a.params)?;
    // What a scale failure is blamed against: the file's own values.
    let base = SpecFileGear::load(path, &a.output)?;
    let mut keys = json!({ "layout": "spec" });
    merge_keys(&mut keys, model_json(&m));
    let header = format!("{}, output '{}'", m.name(), m.output_coordinate());
    super::model_commands::simulate_model(a, &m, &base, keys, &header, "", out)
}

/// `shimmy optimise --spec FILE --vary NAME=LO:HI ...`.
pub fn optimise(a: &OptimiseArgs, path: &Path, out: &mut dyn Write) -> Result<(), CliError> {
    let m = spec_model(path, Some(&a.output), &a.params)?;
    if a.vary.is_empty() {
        return Err(CliError::Usage(format!(
            "{}: give the parameters to optimise with --vary NAME=LO:HI (a spec file does not say which are the device's)",
            m.file()
        )));
    }
    let t_max = super::options::t_settle_max(a.t_settle_max)?;
    let bound = super::options::second_peak_bound(a.second_peak.as_deref(), None)?;
    let vary = a
        .vary
        .iter()
        .map(|v| parse_vary(v, &m))
        .collect::<Result<Vec<_>, _>>()?;
    let exp = experiment(&a.params)?;
    let settings = DeviceOptSettings {
        t_settle_max: t_max,
        second_peak_max: bound,
        ..Default::default()
    };
    let r = device_opt::optimise_model(&m, &vary, &exp, &settings)?;
    report_optimum(
        out,
        a.json,
        json!({ "layout": "spec", "spec": m.file(), "model": m.name(), "output": m.output_coordinate(), "kkt": r.kkt }),
        &OptimumView {
            label: m.name(),
            unit: "",
            flat_device: false,
            values: r.values.clone(),
            metrics: &r.metrics,
            feasible: r.feasible,
            evaluations: r.evaluations,
            stages: stage_rows(&r.stages),
            constraints: constraints_text(a.t_settle_max, bound),
            bound,
            t_settle_max: a.t_settle_max,
        },
    )
}

/// `shimmy stability --spec FILE`.
pub fn stability(a: &StabilityArgs, path: &Path, out: &mut dyn Write) -> Result<(), CliError> {
    let m = spec_model(path, None, &a.params)?;
    let range = speed_range(&a.speed_range)?;
    let margin = min_damping(a.min_damping)?;
    let scan = study::stability_scan_of_margin(&m, range, margin).map_err(CliError::from)?;
    report_stability(
        out,
        a.json,
        json!({ "layout": "spec", "spec": m.file(), "model": m.name() }),
        &m.name(),
        m.get("V").unwrap_or(f64::NAN),
        range,
        &scan,
    )
}
