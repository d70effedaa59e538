//! `shimmy simulate|optimise|stability --spec FILE`: the subcommands on a whole model read
//! from a spec file ([`crate::gear::spec_file::SpecFileGear`]). The JSON keys are those of the
//! built-in layouts; `lambda_max` and `v1_max` appear only where the model defines Λ and v₁.

use crate::cli::{OptimiseArgs, ParamArgs, SimulateArgs, StabilityArgs};
use crate::commands::{min_damping, print_json, speed_range, write_line, write_scan};
use crate::device_opt::{self, DeviceOptSettings, Vary};
use crate::experiment::Experiment;
use crate::gear::model::GearModel;
use crate::gear::spec_file::SpecFileGear;
use crate::options::{CliError, experiment};
use crate::{params_io, study};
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
    }
    .map_err(CliError::msg)?;
    let known = m.param_names();
    let mut values = match &args.params {
        Some(p) => params_io::load_file(p, &known).map_err(CliError::msg)?,
        None => Vec::new(),
    };
    let sets = params_io::parse_sets(&args.set, &known).map_err(CliError::msg)?;
    params_io::apply_overrides(&mut values, &sets);
    m.set_all(&values).map_err(CliError::msg)?;
    // A --set can make a block singular: say so now, not as a NaN later.
    m.state_matrix().map_err(CliError::msg)?;
    Ok(m)
}

fn model_json(m: &SpecFileGear) -> serde_json::Value {
    json!({ "spec": m.file(), "model": m.name(), "output": m.output_coordinate() })
}

/// `shimmy simulate --spec FILE`.
pub fn simulate(a: &SimulateArgs, path: &Path, out: &mut dyn Write) -> Result<(), CliError> {
    let m = spec_model(path, Some(&a.output), &a.params)?;
    let exp = Experiment {
        method: crate::commands::method(a.method),
        ..experiment(&a.params)?
    };
    let (metrics, lambda_max, v1_max) = exp.evaluate_defined(&m).map_err(CliError::msg)?;
    let eigenvalues: Vec<[f64; 2]> = solver_eigenvalues(&m)?;
    if let Some(csv) = &a.csv {
        let h = exp
            .time_history_of(&m, study::HISTORY_SAMPLES)
            .map_err(CliError::msg)?;
        crate::reproduce::write_csv(&h, csv)?;
    }
    if a.json {
        let mut v = json!({
            "layout": "spec",
            "psi_peak": metrics.psi_peak,
            "t_psi_peak": metrics.t_psi_peak,
            "t_settle": metrics.t_settle,
            "band": metrics.band,
            "second_peak": metrics.second_peak,
            "eigenvalues": eigenvalues,
        });
        merge(&mut v, model_json(&m));
        if let Some(l) = lambda_max {
            v["lambda_max"] = json!(l);
        }
        if let Some(x) = v1_max {
            v["v1_max"] = json!(x);
        }
        return print_json(out, &v);
    }
    write_line(
        out,
        &format!("{}, output '{}'", m.name(), m.output_coordinate()),
    )?;
    write_line(
        out,
        &format!(
            "psi_peak    {:.6} at {:.4} s",
            metrics.psi_peak, metrics.t_psi_peak
        ),
    )?;
    write_line(
        out,
        &format!(
            "t_settle    {} (band ±{:.5})",
            metrics
                .t_settle
                .map_or("not settled in the window".into(), |t| format!("{t:.5} s")),
            metrics.band
        ),
    )?;
    write_line(out, &format!("second peak {:.6}", metrics.second_peak))?;
    if let Some(l) = lambda_max {
        write_line(out, &format!("lambda_max  {:.3} %", 100.0 * l))?;
    }
    if let Some(x) = v1_max {
        write_line(out, &format!("v1_max      {x:.6} m"))?;
    }
    Ok(())
}

fn merge(into: &mut serde_json::Value, from: serde_json::Value) {
    if let (Some(a), serde_json::Value::Object(b)) = (into.as_object_mut(), from) {
        a.extend(b);
    }
}

fn solver_eigenvalues(m: &SpecFileGear) -> Result<Vec<[f64; 2]>, CliError> {
    let run = || -> Result<Vec<[f64; 2]>, crate::gear::model::ModelError> {
        crate::with_state_count!(m.state_count(), N => {
            let lin = crate::gear::model::FixedLinear::<N>::of(m)?;
            Ok(solver::stability::eigenvalues(&lin.a)
                .map(|v| v.iter().map(|z| [z.re, z.im]).collect())
                .unwrap_or_default())
        })
    };
    let eig = run().map_err(CliError::msg)?;
    if eig.is_empty() {
        return Err(CliError(format!(
            "{}: the eigenvalues of the state matrix could not be computed",
            m.name()
        )));
    }
    Ok(eig)
}

/// Parses `--vary NAME=LO:HI` against the model's parameters.
fn parse_vary(text: &str, m: &SpecFileGear) -> Result<Vary, CliError> {
    let bad = || {
        CliError(format!(
            "--vary '{text}' is not NAME=LO:HI with 0 < LO < HI"
        ))
    };
    let (name, range) = text.split_once('=').ok_or_else(bad)?;
    let name = name.trim();
    if m.get(name).is_none() {
        return Err(CliError::msg(crate::gear::model::unknown_param(m, name)));
    }
    let (lo, hi) = range.split_once(':').ok_or_else(bad)?;
    let (lo, hi): (f64, f64) = (
        lo.trim().parse().map_err(|_| bad())?,
        hi.trim().parse().map_err(|_| bad())?,
    );
    if !(lo > 0.0 && lo < hi && hi.is_finite()) {
        return Err(bad());
    }
    Ok(Vary {
        name: name.to_string(),
        lo,
        hi,
    })
}

/// `shimmy optimise --spec FILE --vary NAME=LO:HI ...`.
pub fn optimise(a: &OptimiseArgs, path: &Path, out: &mut dyn Write) -> Result<(), CliError> {
    let m = spec_model(path, Some(&a.output), &a.params)?;
    if a.vary.is_empty() {
        return Err(CliError(format!(
            "{}: give the parameters to optimise with --vary NAME=LO:HI (a spec file does not say which are the device's)",
            m.file()
        )));
    }
    if !(a.t_settle_max.is_finite() && a.t_settle_max > 0.0) {
        return Err(CliError(format!(
            "--t-settle-max must be a positive time in s, got {}",
            a.t_settle_max
        )));
    }
    let bound = match a.second_peak.as_deref() {
        None => None,
        Some(v) => match v.parse::<f64>() {
            Ok(x) if x.is_finite() && x > 0.0 => Some(x),
            _ => {
                return Err(CliError(format!(
                    "--second-peak '{v}' is not a positive amplitude (the paper's bound belongs to its layouts)"
                )));
            }
        },
    };
    let vary = a
        .vary
        .iter()
        .map(|v| parse_vary(v, &m))
        .collect::<Result<Vec<_>, _>>()?;
    let exp = experiment(&a.params)?;
    let settings = DeviceOptSettings {
        t_settle_max: a.t_settle_max,
        second_peak_max: bound,
        ..Default::default()
    };
    let r = device_opt::optimise_model(&m, &vary, &exp, &settings).map_err(CliError::msg)?;
    let values: serde_json::Map<String, serde_json::Value> = r
        .values
        .iter()
        .map(|(n, v)| (n.clone(), json!(v)))
        .collect();
    if a.json {
        let mut v = json!({
            "layout": "spec",
            "device": values,
            "psi_peak": r.metrics.psi_peak,
            "t_settle": r.metrics.t_settle,
            "second_peak": r.metrics.second_peak,
            "second_peak_bound": bound,
            "t_settle_max": a.t_settle_max,
            "feasible": r.feasible,
            "evaluations": r.evaluations,
            "stages": r.stages.iter().map(|s| json!({
                "name": s.name,
                "device": s.values.iter().map(|(n, v)| (n.clone(), json!(v))).collect::<serde_json::Map<_, _>>(),
                "psi_peak": s.psi_peak, "max_violation": s.max_violation,
                "evaluations": s.evaluations, "status": s.status,
            })).collect::<Vec<_>>(),
        });
        merge(&mut v, model_json(&m));
        return print_json(out, &v);
    }
    for s in &r.stages {
        write_line(
            out,
            &format!(
                "{:15} psi_peak {:.6}  violation {:.2e}  {:4} evaluations  {}",
                s.name, s.psi_peak, s.max_violation, s.evaluations, s.status
            ),
        )?;
    }
    let shown: Vec<String> = r
        .values
        .iter()
        .map(|(n, v)| format!("{n} = {v:.4e}"))
        .collect();
    write_line(
        out,
        &format!("optimum ({}): {}", m.name(), shown.join(", ")),
    )?;
    write_line(
        out,
        &format!(
            "psi_peak {:.6}, t_settle {}, second peak {:.6}; {}",
            r.metrics.psi_peak,
            r.metrics
                .t_settle
                .map_or("not settled".into(), |t| format!("{t:.5} s")),
            r.metrics.second_peak,
            if r.feasible {
                "feasible"
            } else {
                "INFEASIBLE: no point met the constraints"
            }
        ),
    )
}

/// `shimmy stability --spec FILE`.
pub fn stability(a: &StabilityArgs, path: &Path, out: &mut dyn Write) -> Result<(), CliError> {
    let m = spec_model(path, None, &a.params)?;
    let range = speed_range(&a.speed_range)?;
    let margin = min_damping(a.min_damping)?;
    let scan = study::stability_scan_of_margin(&m, range, margin).map_err(CliError::msg)?;
    let v = m.get("V").unwrap_or(f64::NAN);
    if a.json {
        let mut j = json!({
            "layout": "spec",
            "speed": v,
            "eigenvalues": scan.eigenvalues,
            "modes": scan.modes,
            "critical_speed": scan.critical_speed,
            "status": scan.status,
            "scan": { "speed": scan.speed, "max_real_part": scan.max_real_part, "min_damping_ratio": scan.min_damping_ratio },
            "min_damping": scan.margin,
            "unstable_intervals": scan.unstable_intervals,
            "stable_intervals": scan.stable_intervals,
            "crossings": scan.crossings,
            "complete": scan.complete,
        });
        merge(&mut j, json!({ "spec": m.file(), "model": m.name() }));
        return print_json(out, &j);
    }
    write_line(out, &format!("modes at V = {v} m/s ({}):", m.name()))?;
    for md in &scan.modes {
        write_line(
            out,
            &format!(
                "  {:9.3} Hz   damping ratio {:8.4}   Re {:10.3} 1/s",
                md.frequency_hz, md.damping_ratio, md.real_part
            ),
        )?;
    }
    write_scan(out, range, &scan)
}
