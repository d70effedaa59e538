//! The subcommands' work on any gear model, whatever the options made it from (a layout,
//! `--device`, `--spec`): one `simulate` and the wording of a diverging response.

use super::SimulateArgs;
use super::options::{CliError, blame, check_step_budget, experiment, method};
use super::output::{merge_keys, num, print_json, write_csv, write_line};
use crate::cli::MethodArg;
use crate::gear::model::{FixedLinear, GearModel};
use crate::study;
use crate::study::experiment::Experiment;
use serde_json::json;
use std::io::Write;

/// One `simulate` on any model: its metrics (Λ_max and v₁_max where it defines them) and
/// eigenvalues, as JSON (`keys` first) or as text under `header`; a DP5/RK4 run that stopped
/// early is printed PARTIAL and refused unless `--allow-partial`. `base` is what a scale
/// failure is blamed against; `unit` is ψ's (" rad", or "" for a spec file's coordinate).
pub fn simulate_model(
    a: &SimulateArgs,
    model: &dyn GearModel,
    base: &dyn GearModel,
    keys: serde_json::Value,
    header: &str,
    unit: &str,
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
    if a.json {
        let mut v = json!({
            "psi_peak": m.psi_peak,
            "t_psi_peak": m.t_psi_peak,
            "t_settle": m.t_settle,
            "band": m.band,
            "second_peak": m.second_peak,
            "status": if m.is_complete() { "complete" } else { "partial" },
            "status_detail": m.status.to_string(),
            "t_reached": m.status.stopped_at(),
            "eigenvalues": eigenvalues,
        });
        if let Some(l) = lambda_max {
            v["lambda_max"] = json!(l);
        }
        if let Some(x) = v1_max {
            v["v1_max"] = json!(x);
        }
        merge_keys(&mut v, keys);
        print_json(out, &v)?;
    } else {
        let status = if m.is_complete() {
            "complete".to_string()
        } else {
            format!("PARTIAL: {}", m.status)
        };
        write_line(out, header)?;
        write_line(out, &format!("status      {status}"))?;
        write_line(
            out,
            &format!(
                "psi_peak    {}{unit} at {} s",
                num(m.psi_peak, 6),
                num(m.t_psi_peak, 4)
            ),
        )?;
        write_line(
            out,
            &format!(
                "t_settle    {} (band ±{}{unit})",
                match (m.is_complete(), m.t_settle) {
                    (false, _) => "unknown (the run stopped early)".to_string(),
                    (true, None) => "not settled in the window".to_string(),
                    (true, Some(t)) => format!("{t:.5} s"),
                },
                num(m.band, 5)
            ),
        )?;
        write_line(out, &format!("second peak {}{unit}", num(m.second_peak, 6)))?;
        if let Some(l) = lambda_max {
            write_line(out, &format!("lambda_max  {} %", num(100.0 * l, 3)))?;
        }
        if let Some(x) = v1_max {
            write_line(out, &format!("v1_max      {} m", num(x, 6)))?;
        }
        let max_re = eigenvalues
            .iter()
            .map(|z| z[0])
            .fold(f64::NEG_INFINITY, f64::max);
        write_line(
            out,
            &format!(
                "max Re(eigenvalue) {} 1/s ({})",
                num(max_re, 3),
                if max_re < 0.0 { "stable" } else { "UNSTABLE" }
            ),
        )?;
    }
    if m.is_complete() || a.allow_partial {
        Ok(())
    } else {
        Err(CliError::Partial {
            status: m.status.to_string(),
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
