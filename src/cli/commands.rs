//! The subcommands of the `shimmy` CLI, as library functions (so tests can call them).
//!
//! Every failure is a [`CliError`](enum@CliError): one line for the user, exit code 2 from `main`.
//!
//! Parameters are checked before any work: the physical domains the spec declares
//! ([`crate::gear::preset`], in [`super::options::gear_params`]), the layout's names (`b` only for S2), and the scale of the state
//! matrix ([`solver::guard::check_matrix_scale`]: no entry beyond 1e±100, where nalgebra's
//! balancing and exponentiation stop being reliable). A scale failure is attributed to
//! parameters by resetting each one the user changed to its default, one at a time: those whose
//! reset alone brings A back into range are named; if no single reset does, every changed
//! parameter of extreme magnitude (beyond 1e±20), or else every changed one, is named.
//!
//! Results that are not what was asked for exit with code 2 too, after printing them marked:
//! a DP5/RK4 run that stopped early (PARTIAL, unless `--allow-partial`) and an optimisation that
//! found no feasible device (INFEASIBLE on the first line).

use super::model_commands::{diverging_wording, simulate_model};
pub use super::options::{CliError, experiment, gear_params, layout_device};
use super::options::{
    apply_param_args, check_step_budget, checked_layout_model, layout_base, layout_model,
    min_damping, second_peak_bound, t_settle_max,
};
pub use super::output::num;
use super::output::{
    FlatDevice, OptimiseReport, StabilityReport, Subject, Values, print_json, write_line,
};

use super::{CalibrateArgs, Command, OptimiseArgs, ParamArgs, SimulateArgs, StabilityArgs};
use crate::gear::GearParams;
use crate::gear::Layout;
use crate::gear::model::GearModel;
use crate::gear::runtime::RuntimeGear;
use crate::study;
use crate::study::calibration::{self, CalibrationSettings};
use crate::study::device_opt::{self, DeviceOptSettings};
use crate::study::paper::Case;
use serde::Serialize;
use std::io::Write;

/// Runs one subcommand, writing its output to `out`.
pub fn run(command: Command, out: &mut dyn Write) -> Result<(), CliError> {
    match command {
        Command::Reproduce(a) => super::reproduce::run(&a, out),
        Command::Simulate(a) => simulate(&a, out),
        Command::Optimise(a) => optimise(&a, out),
        Command::Stability(a) => stability(&a, out),
        Command::Calibrate(a) => calibrate(&a, out),
        Command::Search(a) => super::search::run(&a, out),
        Command::Robust(a) => Ok(super::robust::run(&a, out)?),
        Command::Explain(a) => Ok(super::explain::run(&a, out)?),
    }
}

/// `shimmy simulate`.
pub fn simulate(a: &SimulateArgs, out: &mut dyn Write) -> Result<(), CliError> {
    if let Some(path) = &a.spec {
        return super::spec_commands::simulate(a, path, out);
    }
    if let Some(expr) = &a.device {
        let m = device_model(expr, &a.params)?;
        let base = RuntimeGear::new(expr)?;
        let device = device_values(&m);
        let subject = Subject {
            expression: Some(m.expression().to_string()),
            flat: Some(FlatDevice {
                k: m.get("k"),
                c: m.get("c"),
                b: m.get("b"),
            }),
            device: Some(device),
            ..Subject::layout("device")
        };
        return simulate_model(a, &m, &base, subject, &device_line(&m), " rad", out);
    }
    let layout = a.layout;
    let p = gear_params(&a.params, layout)?;
    let model = layout_model(&p, layout)?;
    let b = if layout.has_inerter() { p.b } else { 0.0 };
    let subject = Subject {
        flat: Some(FlatDevice {
            k: Some(p.k),
            c: Some(p.c),
            b: Some(b),
        }),
        ..Subject::layout(layout.name())
    };
    let header = format!(
        "layout {layout}: k = {:.4e}, c = {:.4e}{}",
        p.k,
        p.c,
        if layout.has_inerter() {
            format!(", b = {b:.4e}")
        } else {
            String::new()
        }
    );
    simulate_model(
        a,
        model.as_ref(),
        layout_base(layout).as_ref(),
        subject,
        &header,
        " rad",
        out,
    )
}

/// `shimmy optimise`.
pub fn optimise(a: &OptimiseArgs, out: &mut dyn Write) -> Result<(), CliError> {
    if let Some(path) = &a.spec {
        return super::spec_commands::optimise(a, path, out);
    }
    if a.device.is_none() && !a.vary.is_empty() {
        return Err(CliError::Usage(
            "--vary needs --device or --spec (a layout's device parameters are fixed)".into(),
        ));
    }
    let layout = match (&a.device, a.layout) {
        (Some(expr), _) => return optimise_device_expr(a, expr, out),
        (None, Some(l)) => l,
        (None, None) => return Err(CliError::Usage("give --layout or --device".into())),
    };
    if layout == Layout::Default {
        return Err(CliError::Usage(
            "layout 'default' has fixed device values; optimise 's1' or 's2'".into(),
        ));
    }
    let gear = gear_params(&a.params, layout)?;
    check_step_budget(
        layout_model(&gear, layout)?.as_ref(),
        layout_base(layout).as_ref(),
    )?;
    let exp = experiment(&a.params)?;
    let t_max = t_settle_max(a.t_settle_max)?;
    let paper = || -> Result<f64, CliError> {
        let case = if layout == Layout::S1 {
            Case::S1Dagger
        } else {
            Case::S2Dagger
        };
        let p = study::paper_device(case).fitted_to(&gear);
        Ok(exp.psi(&p, layout)?.second_peak)
    };
    let bound = second_peak_bound(a.second_peak, Some(&paper))?;
    let settings = DeviceOptSettings {
        t_settle_max: t_max,
        second_peak_max: bound,
        ..Default::default()
    };
    let start = study::paper_device(Case::Default);
    let r = device_opt::optimise_device(&gear, layout, start, &exp, &settings)
        .map_err(CliError::from)?;
    let values = |d: &device_opt::Device| {
        let mut v = vec![("k".to_string(), d.k), ("c".to_string(), d.c)];
        if layout.has_inerter() {
            v.push(("b".to_string(), d.b));
        }
        v
    };
    let stages = r
        .stages
        .iter()
        .map(|s| device_opt::NamedStage {
            name: s.name,
            values: values(&s.device),
            psi_peak: s.psi_peak,
            max_violation: s.max_violation,
            evaluations: s.evaluations,
            status: s.status.clone(),
        })
        .collect();
    let kkt = r.kkt.clone();
    OptimiseReport {
        kkt,
        ..OptimiseReport::new(
            Subject::layout(layout.name()),
            layout.name().to_string(),
            Values(values(&r.device)),
            &r.metrics,
            r.feasible,
            r.evaluations,
            stages,
            a.t_settle_max,
            bound,
            true,
        )
    }
    .print(out, a.json)
}

/// `shimmy stability`.
pub fn stability(a: &StabilityArgs, out: &mut dyn Write) -> Result<(), CliError> {
    if let Some(path) = &a.spec {
        return super::spec_commands::stability(a, path, out);
    }
    if let Some(expr) = &a.device {
        return stability_device(a, expr, out);
    }
    let layout = a.layout;
    let gear = gear_params(&a.params, layout)?;
    let range = (a.speed_range.lo, a.speed_range.hi);
    for (end, v) in [("lower", range.0), ("upper", range.1)] {
        checked_layout_model(
            &GearParams { V: v, ..gear },
            layout,
            &format!("--speed-range {end} end {v:e} m/s: "),
        )?;
    }
    let margin = min_damping(a.min_damping)?;
    let model = layout_model(&gear, layout)?;
    let scan = study::stability_scan_of_margin(model.as_ref(), range, margin).map_err(|e| {
        diverging_wording(e.to_string(), model.as_ref(), layout_base(layout).as_ref())
    })?;
    StabilityReport::new(
        Subject::layout(layout.name()),
        layout.name(),
        gear.V,
        range,
        scan,
    )
    .print(out, a.json)
}

/// `shimmy calibrate`.
pub fn calibrate(a: &CalibrateArgs, out: &mut dyn Write) -> Result<(), CliError> {
    let start = gear_params(&a.params, Layout::Default)?;
    let exp = experiment(&a.params)?;
    let mut settings = CalibrationSettings::default();
    if let Some(n) = a.global {
        settings.least_squares = calibration::global_settings(n).map_err(CliError::from)?;
    }
    if let Some(n) = a.max_evaluations {
        settings.least_squares.max_evaluations = Some(n as usize);
    }
    let bar = super::progress::Bar::new(a.quiet);
    let c = calibration::calibrate_with(&start, &exp, &settings, &bar).map_err(CliError::from)?;
    drop(bar);
    let report = CalibrateReport {
        params: Values(
            settings
                .unknowns
                .iter()
                .map(|u| {
                    let value = c.params.get(u.name).unwrap_or(f64::NAN);
                    (u.name.to_string(), value)
                })
                .collect(),
        ),
        provenance: CALIBRATION_PROVENANCE,
        status: c.status.clone(),
        complete: c.converged,
        evaluations: c.evaluations,
        total_squared_misfit_start: calibration::total_squared_misfit(&c.start_fits),
        total_squared_misfit: calibration::total_squared_misfit(&c.fits),
        fits: c.fits.iter().map(FitReport::of).collect(),
        singular_values: c.singular_values.clone(),
        start_fits: c.start_fits.iter().map(FitReport::of).collect(),
    };
    if let Some(path) = &a.write {
        let text = serde_json::to_string_pretty(&report).map_err(CliError::from)?;
        crate::report::write::write_atomic(path, (text + "\n").as_bytes())?;
    }
    if a.json {
        print_json(out, &report)?;
    } else {
        report.write_text(out)?;
    }
    if !report.complete {
        // Printed (and written) marked; the exit code says it is not an identified set.
        return Err(CliError::Incomplete {
            what: "the calibration".to_string(),
            why: format!("it stopped without converging ({})", report.status),
        });
    }
    Ok(())
}

/// What `calibrate --write` files say about themselves.
const CALIBRATION_PROVENANCE: &str = "shimmy calibrate: bounded Levenberg-Marquardt (Clarabel QP steps) on the paper's reported numbers, misfits in half-units of each number's last printed digit";

/// `shimmy calibrate`'s result, also the file `--write` writes (its `params` table is
/// readable by `--params`; the other keys are its provenance and residuals).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CalibrateReport {
    /// The identified unknowns, by name.
    pub params: Values,
    /// How they were identified.
    pub provenance: &'static str,
    /// The least-squares run's status, iterations and evaluations, as reported.
    pub status: String,
    /// Whether the run converged; `false` (printed INCOMPLETE, exit code 2) when it stopped on
    /// a cap, so that the values are only the best point reached.
    pub complete: bool,
    /// Residual evaluations used.
    pub evaluations: usize,
    /// Σ misfit² at the start.
    pub total_squared_misfit_start: f64,
    /// Σ misfit² at the result.
    pub total_squared_misfit: f64,
    /// Every target's fit at the result.
    pub fits: Vec<FitReport>,
    /// Singular values of the residual Jacobian at the result (identifiability).
    pub singular_values: Vec<f64>,
    /// Every target's fit at the start (text only).
    #[serde(skip)]
    pub start_fits: Vec<FitReport>,
}

/// One target's fit in a [`CalibrateReport`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FitReport {
    /// The target's label.
    pub target: String,
    /// The reported value.
    pub paper: f64,
    /// Ours (`None` if the model rejected the parameters).
    pub ours: Option<f64>,
    /// The misfit in half-units of the last printed digit.
    pub misfit_half_units: Option<f64>,
}

impl FitReport {
    fn of(f: &calibration::Fit) -> Self {
        FitReport {
            target: f.label.clone(),
            paper: f.paper,
            ours: f.ours,
            misfit_half_units: f.misfit,
        }
    }
}

impl CalibrateReport {
    /// The text output: the status, the table of fits (start and result), the total misfits
    /// and the identified values.
    pub fn write_text(&self, out: &mut dyn Write) -> Result<(), CliError> {
        write_line(
            out,
            &format!(
                "{}{} ({} evaluations)",
                if self.complete { "" } else { "INCOMPLETE: " },
                self.status,
                self.evaluations
            ),
        )?;
        write_line(
            out,
            &format!(
                "{:22} {:>10} {:>10} {:>8} {:>10} {:>8}",
                "target", "paper", "start", "misfit", "fitted", "misfit"
            ),
        )?;
        for (s, f) in self.start_fits.iter().zip(&self.fits) {
            write_line(
                out,
                &format!(
                    "{:22} {:>10.5} {:>10.5} {:>+8.2} {:>10.5} {:>+8.2}",
                    f.target,
                    f.paper,
                    s.ours.unwrap_or(f64::NAN),
                    s.misfit_half_units.unwrap_or(f64::NAN),
                    f.ours.unwrap_or(f64::NAN),
                    f.misfit_half_units.unwrap_or(f64::NAN)
                ),
            )?;
        }
        write_line(
            out,
            &format!(
                "total squared misfit: start {:.4}, fitted {:.4}",
                self.total_squared_misfit_start, self.total_squared_misfit
            ),
        )?;
        for (name, value) in &self.params.0 {
            write_line(out, &format!("  {name:10} {value:.6e}"))?;
        }
        Ok(())
    }
}

/// The built-in gear with device `expr`, its parameters from the spec's defaults,
/// `--params FILE` and `--set`s, in that order. Every name must be a parameter of this model.
pub fn device_model(expr: &str, args: &ParamArgs) -> Result<RuntimeGear, CliError> {
    let mut m = RuntimeGear::new(expr)?;
    apply_param_args(&mut m, args)?;
    Ok(m)
}

/// The device's values by name.
fn device_values(m: &RuntimeGear) -> Values {
    Values(
        m.device_params()
            .iter()
            .map(|n| (n.clone(), m.get(n).unwrap_or(f64::NAN)))
            .collect(),
    )
}

fn device_line(m: &RuntimeGear) -> String {
    let values: Vec<String> = m
        .device_params()
        .iter()
        .map(|n| format!("{n} = {:.4e}", m.get(n).unwrap_or(f64::NAN)))
        .collect();
    format!("device '{}': {}", m.expression(), values.join(", "))
}

/// `shimmy optimise --device EXPR`.
fn optimise_device_expr(a: &OptimiseArgs, expr: &str, out: &mut dyn Write) -> Result<(), CliError> {
    let m = device_model(expr, &a.params)?;
    check_step_budget(&m, &RuntimeGear::new(expr).map_err(CliError::from)?)?;
    let exp = experiment(&a.params)?;
    let t_max = t_settle_max(a.t_settle_max)?;
    let bound = second_peak_bound(a.second_peak, None)?;
    let settings = DeviceOptSettings {
        t_settle_max: t_max,
        second_peak_max: bound,
        ..Default::default()
    };
    let vary = if a.vary.is_empty() {
        let parsed = crate::gear::device::parse(expr).map_err(CliError::from)?;
        m.device_params()
            .iter()
            .map(|n| {
                let element = crate::gear::runtime::element_using(&parsed.device, n)
                    .unwrap_or_else(|| parsed.device.clone());
                device_opt::default_vary(n, &element, &settings)
            })
            .collect()
    } else {
        super::options::check_device_vary(&a.vary, &m)?
    };
    let r = device_opt::optimise_model(&m, &vary, &exp, &settings)?;
    // Every device parameter: the varied ones at the optimum, the others as set.
    let values: Vec<(String, f64)> = m
        .device_params()
        .iter()
        .map(|n| {
            let v = r
                .values
                .iter()
                .find(|(name, _)| name == n)
                .map_or(m.get(n).unwrap_or(f64::NAN), |(_, v)| *v);
            (n.clone(), v)
        })
        .collect();
    let kkt = r.kkt.clone();
    OptimiseReport {
        kkt,
        ..OptimiseReport::new(
            Subject {
                expression: Some(expr.to_string()),
                ..Subject::layout("device")
            },
            format!("device '{expr}'"),
            Values(values),
            &r.metrics,
            r.feasible,
            r.evaluations,
            r.stages,
            a.t_settle_max,
            bound,
            true,
        )
    }
    .print(out, a.json)
}

/// `shimmy stability --device EXPR`.
fn stability_device(a: &StabilityArgs, expr: &str, out: &mut dyn Write) -> Result<(), CliError> {
    let m = device_model(expr, &a.params)?;
    let range = (a.speed_range.lo, a.speed_range.hi);
    let margin = min_damping(a.min_damping)?;
    let scan = study::stability_scan_of_margin(&m, range, margin).map_err(CliError::from)?;
    let subject = Subject {
        expression: Some(expr.to_string()),
        device: Some(device_values(&m)),
        ..Subject::layout("device")
    };
    let v = m.get("V").unwrap_or(f64::NAN);
    StabilityReport::new(subject, &format!("device '{expr}'"), v, range, scan).print(out, a.json)
}
