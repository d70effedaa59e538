//! The subcommands of the `shimmy` CLI, as library functions (so tests can call them).
//!
//! Every failure is a [`CliError`]: one line for the user, exit code 2 from `main`.
//!
//! Parameters are checked before any work: the physical domains the spec declares
//! ([`crate::fokker::check_domains`], in [`crate::options::gear_params`]), the layout's names (`b` only for S2), and the scale of the state
//! matrix ([`solver::guard::check_matrix_scale`]: no entry beyond 1e±100, where nalgebra's
//! balancing and exponentiation stop being reliable). A scale failure is attributed to
//! parameters by resetting each one the user changed to its default, one at a time: those whose
//! reset alone brings A back into range are named; if no single reset does, every changed
//! parameter of extreme magnitude (beyond 1e±20), or else every changed one, is named.
//!
//! Results that are not what was asked for exit with code 2 too, after printing them marked:
//! a DP5/RK4 run that stopped early (PARTIAL, unless `--allow-partial`) and an optimisation that
//! found no feasible device (INFEASIBLE on the first line).

pub use crate::options::{CliError, experiment, gear_params, layout, layout_device};
use crate::options::{blame, check_scale, check_step_budget};

use crate::calibration::{self, CalibrationSettings};
use crate::cli::{
    CalibrateArgs, Command, MethodArg, OptimiseArgs, ParamArgs, SimulateArgs, StabilityArgs,
};
use crate::device_opt::{self, DeviceOptSettings, Vary};
use crate::experiment::Experiment;
use crate::experiment::ExperimentError;
use crate::gear::GearParams;
use crate::gear::Layout;
use crate::gear::model::GearModel;
use crate::gear::runtime::RuntimeGear;
use crate::paper::Case;
use crate::params_io;
use crate::study;
use serde_json::json;
use solver::integrate::{Dp5Settings, Rk4Settings};
use solver::metrics::Method;
use std::io::Write;

/// Runs one subcommand, writing its output to `out`.
pub fn run(command: Command, out: &mut dyn Write) -> Result<(), CliError> {
    match command {
        Command::Reproduce(a) => crate::reproduce::run(&a, out),
        Command::Simulate(a) => simulate(&a, out),
        Command::Optimise(a) => optimise(&a, out),
        Command::Stability(a) => stability(&a, out),
        Command::Calibrate(a) => calibrate(&a, out),
        Command::Search(a) => crate::search::command::run(&a, out),
        Command::Robust(a) => crate::robust::command::run(&a, out).map_err(CliError::msg),
        Command::Explain(a) => crate::explain::command::run(&a, out).map_err(CliError::msg),
    }
}

/// A number for text output: plain decimals for ordinary magnitudes, scientific notation
/// beyond them (never a 300-digit decimal).
pub fn num(v: f64, decimals: usize) -> String {
    if v == 0.0 || (1e-4..1e7).contains(&v.abs()) {
        format!("{v:.decimals$}")
    } else {
        format!("{v:.4e}")
    }
}

pub(crate) fn method(arg: MethodArg) -> Method {
    match arg {
        MethodArg::Exact => Method::default(),
        MethodArg::Dp5 => Method::Dp5(Dp5Settings::default()),
        // 10 µs steps: RK4's error is then ~1e-10 of the response (see tests/fokker_solver.rs).
        MethodArg::Rk4 => Method::Rk4(Rk4Settings::with_step(1e-5).unwrap_or_default()),
    }
}

pub(crate) fn print_json(out: &mut dyn Write, value: &serde_json::Value) -> Result<(), CliError> {
    let text = serde_json::to_string_pretty(value).map_err(CliError::msg)?;
    writeln!(out, "{text}").map_err(CliError::msg)
}

pub(crate) fn write_line(out: &mut dyn Write, line: &str) -> Result<(), CliError> {
    writeln!(out, "{line}").map_err(CliError::msg)
}

/// `shimmy simulate`.
pub fn simulate(a: &SimulateArgs, out: &mut dyn Write) -> Result<(), CliError> {
    if let Some(path) = &a.spec {
        return crate::spec_commands::simulate(a, path, out);
    }
    if let Some(expr) = &a.device {
        return simulate_device(a, expr, out);
    }
    let layout = layout(a.layout);
    let p = gear_params(&a.params, layout)?;
    let exp = Experiment {
        method: method(a.method),
        ..experiment(&a.params)?
    };
    if a.method == MethodArg::Exact {
        check_step_budget(&p, layout)?;
    }
    let m = exp
        .evaluate(&p, layout)
        .map_err(|e| diverging_wording(e, &p, layout))?;
    let status = if m.is_complete() {
        "complete".to_string()
    } else {
        format!("PARTIAL: {}", m.status)
    };
    let scan = study::stability_scan(&p, layout, (p.V * 0.999, p.V * 1.001))
        .map_err(|e| diverging_wording(ExperimentError::Params(e.to_string()), &p, layout))?;
    if let Some(path) = &a.csv {
        let h = exp
            .time_history(&p, layout, study::HISTORY_SAMPLES)
            .map_err(CliError::msg)?;
        crate::reproduce::write_csv(&h, path)?;
    }
    if a.json {
        print_json(
            out,
            &json!({
                "layout": layout.name(),
                "k": p.k, "c": p.c, "b": if layout.has_inerter() { p.b } else { 0.0 },
                "psi_peak": m.psi_peak,
                "t_psi_peak": m.t_psi_peak,
                "t_settle": m.t_settle,
                "band": m.band,
                "second_peak": m.second_peak,
                "lambda_max": m.lambda_max,
                "v1_max": m.v1_max,
                "status": if m.is_complete() { "complete" } else { "partial" },
                "status_detail": m.status.to_string(),
                "t_reached": m.status.stopped_at(),
                "eigenvalues": scan.eigenvalues,
            }),
        )?;
    } else {
        write_line(
            out,
            &format!(
                "layout {layout}: k = {:.4e}, c = {:.4e}{}",
                p.k,
                p.c,
                if layout.has_inerter() {
                    format!(", b = {:.4e}", p.b)
                } else {
                    String::new()
                }
            ),
        )?;
        write_line(out, &format!("status      {status}"))?;
        write_line(
            out,
            &format!(
                "psi_peak    {} rad at {} s",
                num(m.psi_peak, 6),
                num(m.t_psi_peak, 4)
            ),
        )?;
        write_line(
            out,
            &format!(
                "t_settle    {} (band ±{} rad)",
                match (m.is_complete(), m.t_settle) {
                    (false, _) => "unknown (the run stopped early)".to_string(),
                    (true, None) => "not settled in the window".to_string(),
                    (true, Some(t)) => format!("{t:.5} s"),
                },
                num(m.band, 5)
            ),
        )?;
        write_line(out, &format!("second peak {} rad", num(m.second_peak, 6)))?;
        write_line(
            out,
            &format!("lambda_max  {} %", num(100.0 * m.lambda_max, 3)),
        )?;
        let max_re = scan
            .eigenvalues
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
        Err(CliError(format!(
            "the integration {} (pass --allow-partial to accept it, or use --method exact)",
            m.status
        )))
    }
}

/// A solver failure on a response, worded for the user: a non-finite state of a gear whose
/// eigenvalues say it is unstable is the instability itself, not an internal fault.
fn diverging_wording(e: ExperimentError, p: &GearParams, layout: Layout) -> CliError {
    // `text` is dropped below when the eigenvalues explain it better.
    let text = e.to_string();
    // The generated model's matrix can leave the range where the reference's (checked up
    // front) did not, near the limits; the error still names the parameters.
    if text.contains("state matrix") {
        return blame(p, layout, &text, "");
    }
    if (text.contains("not finite") || text.contains("without bound"))
        && let Ok(scan) = study::stability_scan(p, layout, (p.V * 0.999, p.V * 1.001))
    {
        let max_re = scan
            .eigenvalues
            .iter()
            .map(|z| z[0])
            .fold(f64::NEG_INFINITY, f64::max);
        if max_re >= 0.0 {
            return CliError(format!(
                "the gear is unstable for these parameters (max Re(eigenvalue) = {} 1/s): \
                 its response grows past what can be computed",
                num(max_re, 3)
            ));
        }
    }
    CliError(text)
}

/// `shimmy optimise`.
pub fn optimise(a: &OptimiseArgs, out: &mut dyn Write) -> Result<(), CliError> {
    if let Some(path) = &a.spec {
        return crate::spec_commands::optimise(a, path, out);
    }
    if a.device.is_none() && !a.vary.is_empty() {
        return Err(CliError(
            "--vary needs --device or --spec (a layout's device parameters are fixed)".into(),
        ));
    }
    let layout = match (&a.device, a.layout) {
        (Some(expr), _) => return optimise_device_expr(a, expr, out),
        (None, Some(l)) => layout(l),
        (None, None) => return Err(CliError("give --layout or --device".into())),
    };
    if layout == Layout::Default {
        return Err(CliError(
            "layout 'default' has fixed device values; optimise 's1' or 's2'".into(),
        ));
    }
    let gear = gear_params(&a.params, layout)?;
    check_step_budget(&gear, layout)?;
    let exp = experiment(&a.params)?;
    if !(a.t_settle_max.is_finite() && a.t_settle_max > 0.0) {
        return Err(CliError(format!(
            "--t-settle-max must be a positive time in s, got {}",
            a.t_settle_max
        )));
    }
    let bound = match a.second_peak.as_deref() {
        None => None,
        Some("paper") => {
            let case = if layout == Layout::S1 {
                Case::S1Dagger
            } else {
                Case::S2Dagger
            };
            let p = study::paper_device(case).fitted_to(&gear);
            Some(exp.psi(&p, layout).map_err(CliError::msg)?.second_peak)
        }
        Some(v) => match v.parse::<f64>() {
            Ok(x) if x.is_finite() && x > 0.0 => Some(x),
            _ => {
                return Err(CliError(format!(
                    "--second-peak '{v}' is not a positive amplitude in rad"
                )));
            }
        },
    };
    let settings = DeviceOptSettings {
        t_settle_max: a.t_settle_max,
        second_peak_max: bound,
        ..Default::default()
    };
    let start = study::paper_device(Case::Default);
    let r = device_opt::optimise_device(&gear, layout, start, &exp, &settings)
        .map_err(CliError::msg)?;
    let constraints = format!(
        "t_settle <= {} s{}",
        num(a.t_settle_max, 5),
        bound.map_or(String::new(), |b| format!(
            ", second peak <= {} rad",
            num(b, 6)
        ))
    );
    if a.json {
        print_json(
            out,
            &json!({
                "layout": layout.name(),
                "status": if r.feasible { "feasible" } else { "infeasible" },
                "feasible": r.feasible,
                "k": r.device.k, "c": r.device.c, "b": r.device.b,
                "psi_peak": r.metrics.psi_peak,
                "t_settle": r.metrics.t_settle,
                "second_peak": r.metrics.second_peak,
                "second_peak_bound": bound,
                "t_settle_max": a.t_settle_max,
                "evaluations": r.evaluations,
                "stages": r.stages.iter().map(|s| json!({
                    "name": s.name, "k": s.device.k, "c": s.device.c, "b": s.device.b,
                    "psi_peak": s.psi_peak, "max_violation": s.max_violation,
                    "evaluations": s.evaluations, "status": s.status,
                })).collect::<Vec<_>>(),
            }),
        )?;
    } else {
        if !r.feasible {
            write_line(
                out,
                &format!(
                    "INFEASIBLE ({layout}): no device met {constraints}; the best point found is not an optimum"
                ),
            )?;
        }
        for s in &r.stages {
            write_line(
                out,
                &format!(
                    "{:15} psi_peak {} rad  violation {:.2e}  {:4} evaluations  {}",
                    s.name,
                    num(s.psi_peak, 6),
                    s.max_violation,
                    s.evaluations,
                    s.status
                ),
            )?;
        }
        write_line(
            out,
            &format!(
                "{} ({}): k = {:.4e}, c = {:.4e}{}",
                if r.feasible {
                    "optimum"
                } else {
                    "least-violating point (INFEASIBLE)"
                },
                layout,
                r.device.k,
                r.device.c,
                if layout.has_inerter() {
                    format!(", b = {:.4e}", r.device.b)
                } else {
                    String::new()
                }
            ),
        )?;
        write_line(
            out,
            &format!(
                "psi_peak {} rad, t_settle {}, second peak {} rad; {}",
                num(r.metrics.psi_peak, 6),
                r.metrics
                    .t_settle
                    .map_or("not settled".into(), |t| format!("{t:.5} s")),
                num(r.metrics.second_peak, 6),
                if r.feasible {
                    format!("feasible ({constraints})")
                } else {
                    format!("INFEASIBLE: violates {constraints}")
                }
            ),
        )?;
    }
    if r.feasible {
        Ok(())
    } else {
        Err(CliError(format!(
            "INFEASIBLE: no {layout} device met {constraints} (the printed point is not an optimum)"
        )))
    }
}

/// Parses `A:B` into an increasing pair of positive speeds.
pub fn speed_range(text: &str) -> Result<(f64, f64), CliError> {
    let bad = || {
        CliError(format!(
            "--speed-range '{text}' is not A:B with 0 < A < B (two positive speeds in m/s)"
        ))
    };
    let (a, b) = text.split_once(':').ok_or_else(bad)?;
    let (a, b): (f64, f64) = (
        a.trim().parse().map_err(|_| bad())?,
        b.trim().parse().map_err(|_| bad())?,
    );
    if a > 0.0 && a < b && b.is_finite() {
        Ok((a, b))
    } else {
        Err(bad())
    }
}

/// `shimmy stability`.
pub fn stability(a: &StabilityArgs, out: &mut dyn Write) -> Result<(), CliError> {
    if let Some(path) = &a.spec {
        return crate::spec_commands::stability(a, path, out);
    }
    if let Some(expr) = &a.device {
        return stability_device(a, expr, out);
    }
    let layout = layout(a.layout);
    let gear = gear_params(&a.params, layout)?;
    let range = speed_range(&a.speed_range)?;
    for (end, v) in [("lower", range.0), ("upper", range.1)] {
        let at = GearParams { V: v, ..gear };
        check_scale(&at, layout, &format!("--speed-range {end} end {v:e} m/s: "))?;
    }
    let margin = min_damping(a.min_damping)?;
    let scan = study::stability_scan_margin(&gear, layout, range, margin)
        .map_err(|e| diverging_wording(ExperimentError::Params(e.to_string()), &gear, layout))?;
    if a.json {
        print_json(
            out,
            &json!({
                "layout": layout.name(),
                "speed": gear.V,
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
            }),
        )
    } else {
        write_line(
            out,
            &format!("modes at V = {} m/s ({layout}):", num(gear.V, 3)),
        )?;
        for md in &scan.modes {
            write_line(
                out,
                &format!(
                    "  {:>9} Hz   damping ratio {:>8}   Re {:>10} 1/s",
                    num(md.frequency_hz, 3),
                    num(md.damping_ratio, 4),
                    num(md.real_part, 3)
                ),
            )?;
        }
        write_scan(out, range, &scan)
    }
}

/// Checks `--min-damping`: a damping ratio in [0, 1).
pub fn min_damping(v: f64) -> Result<f64, CliError> {
    if (0.0..1.0).contains(&v) {
        Ok(v)
    } else {
        Err(CliError(format!(
            "--min-damping {v} is not a damping ratio in [0, 1)"
        )))
    }
}

/// The scan's verdict: the stable and unstable intervals, then one line per crossing speed.
pub fn write_scan(
    out: &mut dyn Write,
    range: (f64, f64),
    scan: &study::StabilityScan,
) -> Result<(), CliError> {
    write_line(
        out,
        &format!(
            "speed range {}..{} m/s: {}",
            num(range.0, 3),
            num(range.1, 3),
            scan.status
        ),
    )?;
    for c in &scan.crossings {
        write_line(
            out,
            &format!(
                "  crossing at {} m/s ({})",
                num(c.speed, 6),
                if c.becomes_unstable {
                    "unstable above"
                } else {
                    "stable above"
                }
            ),
        )?;
    }
    Ok(())
}

/// `shimmy calibrate`.
pub fn calibrate(a: &CalibrateArgs, out: &mut dyn Write) -> Result<(), CliError> {
    let start = gear_params(&a.params, Layout::Default)?;
    let exp = experiment(&a.params)?;
    let mut settings = CalibrationSettings::default();
    if let Some(n) = a.global {
        settings.least_squares = calibration::global_settings(n).map_err(CliError::msg)?;
    }
    let c = calibration::calibrate(&start, &exp, &settings).map_err(CliError::msg)?;
    let fits_json = |fits: &[calibration::Fit]| {
        fits.iter()
            .map(|f| json!({"target": f.label, "paper": f.paper, "ours": f.ours, "misfit_half_units": f.misfit}))
            .collect::<Vec<_>>()
    };
    let unknowns: serde_json::Map<String, serde_json::Value> = settings
        .unknowns
        .iter()
        .map(|u| (u.name.to_string(), json!(c.params.get(u.name))))
        .collect();
    let report = json!({
        "params": unknowns,
        "provenance": "shimmy calibrate: bounded Levenberg-Marquardt (Clarabel QP steps) on the paper's reported numbers, misfits in half-units of each number's last printed digit",
        "status": c.status,
        "evaluations": c.evaluations,
        "total_squared_misfit_start": calibration::total_squared_misfit(&c.start_fits),
        "total_squared_misfit": calibration::total_squared_misfit(&c.fits),
        "fits": fits_json(&c.fits),
        "singular_values": c.singular_values,
    });
    if let Some(path) = &a.write {
        let text = serde_json::to_string_pretty(&report).map_err(CliError::msg)?;
        std::fs::write(path, text + "\n")
            .map_err(|e| CliError(format!("cannot write {}: {e}", path.display())))?;
    }
    if a.json {
        return print_json(out, &report);
    }
    write_line(
        out,
        &format!("{} ({} evaluations)", c.status, c.evaluations),
    )?;
    write_line(
        out,
        &format!(
            "{:22} {:>10} {:>10} {:>8} {:>10} {:>8}",
            "target", "paper", "start", "misfit", "fitted", "misfit"
        ),
    )?;
    for (s, f) in c.start_fits.iter().zip(&c.fits) {
        write_line(
            out,
            &format!(
                "{:22} {:>10.5} {:>10.5} {:>+8.2} {:>10.5} {:>+8.2}",
                f.label,
                f.paper,
                s.ours.unwrap_or(f64::NAN),
                s.misfit.unwrap_or(f64::NAN),
                f.ours.unwrap_or(f64::NAN),
                f.misfit.unwrap_or(f64::NAN)
            ),
        )?;
    }
    write_line(
        out,
        &format!(
            "total squared misfit: start {:.4}, fitted {:.4}",
            calibration::total_squared_misfit(&c.start_fits),
            calibration::total_squared_misfit(&c.fits)
        ),
    )?;
    for u in &settings.unknowns {
        write_line(
            out,
            &format!(
                "  {:10} {:.6e}",
                u.name,
                c.params.get(u.name).unwrap_or(f64::NAN)
            ),
        )?;
    }
    Ok(())
}

/// The built-in gear with device `expr`, its parameters from the spec's defaults,
/// `--params FILE` and `--set`s, in that order. Every name must be a parameter of this model.
pub fn device_model(expr: &str, args: &ParamArgs) -> Result<RuntimeGear, CliError> {
    let mut m = RuntimeGear::new(expr).map_err(CliError::msg)?;
    let known = m.param_names();
    let mut values = match &args.params {
        Some(path) => params_io::load_file(path, &known).map_err(CliError::msg)?,
        None => Vec::new(),
    };
    let sets = params_io::parse_sets(&args.set, &known).map_err(CliError::msg)?;
    params_io::apply_overrides(&mut values, &sets);
    m.set_all(&values).map_err(CliError::msg)?;
    Ok(m)
}

/// The device's values by name, as a JSON object.
fn device_json(m: &RuntimeGear) -> serde_json::Value {
    let map: serde_json::Map<String, serde_json::Value> = m
        .device_params()
        .iter()
        .map(|n| (n.clone(), json!(m.get(n))))
        .collect();
    serde_json::Value::Object(map)
}

fn device_line(m: &RuntimeGear) -> String {
    let values: Vec<String> = m
        .device_params()
        .iter()
        .map(|n| format!("{n} = {:.4e}", m.get(n).unwrap_or(f64::NAN)))
        .collect();
    format!("device '{}': {}", m.expression(), values.join(", "))
}

/// `shimmy simulate --device EXPR`.
fn simulate_device(a: &SimulateArgs, expr: &str, out: &mut dyn Write) -> Result<(), CliError> {
    let m = device_model(expr, &a.params)?;
    let exp = Experiment {
        method: method(a.method),
        ..experiment(&a.params)?
    };
    let metrics = exp.evaluate_of(&m).map_err(CliError::msg)?;
    let v = m.get("V").unwrap_or(f64::NAN);
    let scan = study::stability_scan_of(&m, (v * 0.999, v * 1.001)).map_err(CliError::msg)?;
    if let Some(path) = &a.csv {
        let h = exp
            .time_history_of(&m, study::HISTORY_SAMPLES)
            .map_err(CliError::msg)?;
        crate::reproduce::write_csv(&h, path)?;
    }
    if a.json {
        return print_json(
            out,
            &json!({
                "layout": "device",
                "expression": m.expression(),
                "device": device_json(&m),
                "k": m.get("k"), "c": m.get("c"), "b": m.get("b"),
                "psi_peak": metrics.psi_peak,
                "t_psi_peak": metrics.t_psi_peak,
                "t_settle": metrics.t_settle,
                "band": metrics.band,
                "second_peak": metrics.second_peak,
                "lambda_max": metrics.lambda_max,
                "v1_max": metrics.v1_max,
                "eigenvalues": scan.eigenvalues,
            }),
        );
    }
    write_line(out, &device_line(&m))?;
    write_line(
        out,
        &format!(
            "psi_peak    {:.6} rad at {:.4} s",
            metrics.psi_peak, metrics.t_psi_peak
        ),
    )?;
    write_line(
        out,
        &format!(
            "t_settle    {} (band ±{:.5} rad)",
            metrics
                .t_settle
                .map_or("not settled in the window".into(), |t| format!("{t:.5} s")),
            metrics.band
        ),
    )?;
    write_line(out, &format!("second peak {:.6} rad", metrics.second_peak))?;
    write_line(
        out,
        &format!("lambda_max  {:.3} %", 100.0 * metrics.lambda_max),
    )
}

/// Parses `--vary NAME=LO:HI` against the device's parameters.
fn parse_vary(text: &str, m: &RuntimeGear) -> Result<Vary, CliError> {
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

/// `shimmy optimise --device EXPR`.
fn optimise_device_expr(a: &OptimiseArgs, expr: &str, out: &mut dyn Write) -> Result<(), CliError> {
    let m = device_model(expr, &a.params)?;
    let exp = experiment(&a.params)?;
    if !(a.t_settle_max.is_finite() && a.t_settle_max > 0.0) {
        return Err(CliError(format!(
            "--t-settle-max must be a positive time in s, got {}",
            a.t_settle_max
        )));
    }
    let bound = match a.second_peak.as_deref() {
        None => None,
        Some("paper") => {
            return Err(CliError(
                "--second-peak needs a bound in rad with --device (the paper's bound belongs to its layouts)".into(),
            ));
        }
        Some(v) => match v.parse::<f64>() {
            Ok(x) if x.is_finite() && x > 0.0 => Some(x),
            _ => {
                return Err(CliError(format!(
                    "--second-peak '{v}' is not a positive amplitude in rad"
                )));
            }
        },
    };
    let settings = DeviceOptSettings {
        t_settle_max: a.t_settle_max,
        second_peak_max: bound,
        ..Default::default()
    };
    let vary = if a.vary.is_empty() {
        let parsed = crate::gear::device::parse(expr).map_err(CliError::msg)?;
        m.device_params()
            .iter()
            .map(|n| {
                let element = crate::gear::runtime::element_using(&parsed.device, n)
                    .unwrap_or_else(|| parsed.device.clone());
                device_opt::default_vary(n, &element, &settings)
            })
            .collect()
    } else {
        a.vary
            .iter()
            .map(|v| parse_vary(v, &m))
            .collect::<Result<Vec<_>, _>>()?
    };
    let r = device_opt::optimise_model(&m, &vary, &exp, &settings).map_err(CliError::msg)?;
    let values: serde_json::Map<String, serde_json::Value> = m
        .device_params()
        .iter()
        .map(|n| {
            let v = r
                .values
                .iter()
                .find(|(name, _)| name == n)
                .map_or(m.get(n), |(_, v)| Some(*v));
            (n.clone(), json!(v))
        })
        .collect();
    let value = |n: &str| values.get(n).cloned().unwrap_or(serde_json::Value::Null);
    if a.json {
        return print_json(
            out,
            &json!({
                "layout": "device",
                "expression": expr,
                "device": values.clone(),
                "k": value("k"), "c": value("c"), "b": value("b"),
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
            }),
        );
    }
    for s in &r.stages {
        write_line(
            out,
            &format!(
                "{:15} psi_peak {:.6} rad  violation {:.2e}  {:4} evaluations  {}",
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
        &format!("optimum (device '{expr}'): {}", shown.join(", ")),
    )?;
    write_line(
        out,
        &format!(
            "psi_peak {:.6} rad, t_settle {}, second peak {:.6} rad; {}",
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

/// `shimmy stability --device EXPR`.
fn stability_device(a: &StabilityArgs, expr: &str, out: &mut dyn Write) -> Result<(), CliError> {
    let m = device_model(expr, &a.params)?;
    let range = speed_range(&a.speed_range)?;
    let margin = min_damping(a.min_damping)?;
    let scan = study::stability_scan_of_margin(&m, range, margin).map_err(CliError::msg)?;
    let v = m.get("V").unwrap_or(f64::NAN);
    if a.json {
        return print_json(
            out,
            &json!({
                "layout": "device",
                "expression": expr,
                "device": device_json(&m),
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
            }),
        );
    }
    write_line(out, &format!("modes at V = {v} m/s (device '{expr}'):"))?;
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
