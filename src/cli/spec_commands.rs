//! `shimmy simulate|optimise|stability --spec FILE`: the subcommands on a whole model read
//! from a spec file ([`crate::gear::spec_file::SpecFileGear`]). The JSON keys are those of the
//! built-in layouts; `lambda_max` and `v1_max` appear only where the model defines Λ and v₁.

use super::options::{CliError, experiment};
use super::options::{check_vary, min_damping};
use super::output::{OptimiseReport, StabilityReport, Subject, Values};
use super::{OptimiseArgs, ParamArgs, SimulateArgs, StabilityArgs};
use crate::gear::model::GearModel;
use crate::gear::spec_file::SpecFileGear;
use crate::study;
use crate::study::device_opt::{self, DeviceOptSettings};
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

/// The keys of a spec file's model: `layout` "spec", the file, the model and (when measured)
/// the output coordinate.
fn spec_subject(m: &SpecFileGear, with_output: bool) -> Subject {
    Subject {
        spec: Some(m.file().to_string()),
        model: Some(m.name()),
        output: with_output.then(|| m.output_coordinate().to_string()),
        ..Subject::layout("spec")
    }
}

/// `shimmy simulate --spec FILE`.
pub fn simulate(a: &SimulateArgs, path: &Path, out: &mut dyn Write) -> Result<(), CliError> {
    let m = spec_model(path, Some(&a.output), &a.params)?;
    // What a scale failure is blamed against: the file's own values.
    let base = SpecFileGear::load(path, &a.output)?;
    let header = format!("{}, output '{}'", m.name(), m.output_coordinate());
    super::model_commands::simulate_model(a, &m, &base, spec_subject(&m, true), &header, "", out)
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
    let bound = super::options::second_peak_bound(a.second_peak, None)?;
    let vary = check_vary(&a.vary, &m)?;
    let exp = experiment(&a.params)?;
    let settings = DeviceOptSettings {
        t_settle_max: t_max,
        second_peak_max: bound,
        ..Default::default()
    };
    let r = device_opt::optimise_model(&m, &vary, &exp, &settings)?;
    let report = OptimiseReport {
        unit: "",
        kkt: r.kkt.clone(),
        ..OptimiseReport::new(
            spec_subject(&m, true),
            m.name(),
            Values(r.values.clone()),
            &r.metrics,
            r.feasible,
            r.evaluations,
            r.stages.clone(),
            a.t_settle_max,
            bound,
            false,
        )
    };
    report.print(out, a.json)
}

/// `shimmy stability --spec FILE`.
pub fn stability(a: &StabilityArgs, path: &Path, out: &mut dyn Write) -> Result<(), CliError> {
    let m = spec_model(path, None, &a.params)?;
    let range = (a.speed_range.lo, a.speed_range.hi);
    let margin = min_damping(a.min_damping)?;
    let scan = study::stability_scan_of_margin(&m, range, margin).map_err(CliError::from)?;
    let v = m.get("V").unwrap_or(f64::NAN);
    let report = StabilityReport::new(spec_subject(&m, false), &m.name(), v, range, scan);
    report.print(out, a.json)
}
