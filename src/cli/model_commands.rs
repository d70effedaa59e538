//! The subcommands' work on any gear model, whatever the options made it from (a layout,
//! `--device`, `--spec`): one `simulate` and the wording of a diverging response.

use super::SimulateArgs;
use super::options::{CliError, blame, check_step_budget, experiment, method};
use super::output::{SimulateReport, Subject, num, print_json, write_csv};
use crate::cli::MethodArg;
use crate::gear::model::{FixedLinear, GearModel};
use crate::study;
use crate::study::experiment::Experiment;
use std::io::Write;

/// One `simulate` on any model: its metrics (Λ_max and v₁_max where it defines them) and
/// eigenvalues, as JSON (the keys of `subject` first) or as text under `header`; a DP5/RK4 run
/// that stopped early is printed PARTIAL and refused unless `--allow-partial`. `base` is what
/// a scale failure is blamed against; `unit` is ψ's (" rad", or "" for a spec file's
/// coordinate).
pub fn simulate_model(
    a: &SimulateArgs,
    model: &dyn GearModel,
    base: &dyn GearModel,
    subject: Subject,
    header: &str,
    unit: &'static str,
    out: &mut dyn Write,
) -> Result<(), CliError> {
    let exp = Experiment {
        method: method(a.method),
        ..experiment(&a.params)?
    };
    if a.method == MethodArg::Exact {
        check_step_budget(model, base)?;
    }
    let (m, lambda_max, v1_max) = exp
        .evaluate_defined(model)
        .map_err(|e| diverging_wording(e.to_string(), model, base))?;
    let eigenvalues = eigenvalues_of(model)?;
    if let Some(path) = &a.csv {
        let h = exp.time_history_of(model, study::HISTORY_SAMPLES)?;
        write_csv(&h, path)?;
    }
    let report = SimulateReport {
        header: header.to_string(),
        unit,
        ..SimulateReport::new(subject, &m, lambda_max, v1_max, eigenvalues)
    };
    if a.json {
        print_json(out, &report)?;
    } else {
        report.write_text(out)?;
    }
    if report.is_complete() || a.allow_partial {
        Ok(())
    } else {
        Err(CliError::Partial {
            status: report.status_detail,
        })
    }
}

/// The eigenvalues of `model`'s state matrix, as (re, im) pairs.
pub fn eigenvalues_of(model: &dyn GearModel) -> Result<Vec<[f64; 2]>, CliError> {
    let eig: Result<Vec<[f64; 2]>, CliError> = crate::with_state_count!(model.state_count(), N => {
        let lin = FixedLinear::<N>::of(model)?;
        Ok(solver::stability::eigenvalues(&lin.a)
            .map(|v| v.iter().map(|z| [z.re, z.im]).collect())
            .unwrap_or_default())
    });
    let eig = eig?;
    if eig.is_empty() {
        return Err(CliError::Usage(format!(
            "{}: the eigenvalues of the state matrix could not be computed",
            model.name()
        )));
    }
    Ok(eig)
}

/// A solver failure on a response, worded for the user: a non-finite state of a gear whose
/// eigenvalues say it is unstable is the instability itself, not an internal fault.
pub fn diverging_wording(text: String, model: &dyn GearModel, base: &dyn GearModel) -> CliError {
    // A matrix that leaves the range along the way (checked up front at the model's own
    // values) still names the parameters.
    if text.contains("state matrix") {
        return blame(model, base, &text, "");
    }
    let v = model.get("V").unwrap_or(f64::NAN);
    if (text.contains("not finite") || text.contains("without bound"))
        && let Ok(scan) = study::stability_scan_of(model, (v * 0.999, v * 1.001))
    {
        let max_re = scan
            .eigenvalues
            .iter()
            .map(|z| z[0])
            .fold(f64::NEG_INFINITY, f64::max);
        if max_re >= 0.0 {
            return CliError::Unstable {
                max_re: num(max_re, 3),
            };
        }
    }
    CliError::Usage(text)
}
