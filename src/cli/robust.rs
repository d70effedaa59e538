//! `shimmy robust`: the command-line arguments, the model and compared devices they stand
//! for, the run and its outputs.
//!
//! The calls into the shared CLI option code (`crate::options`, `crate::commands`) and the
//! single-speed optimiser (`crate::study::device_opt`) are all in [`resolve`] and
//! `single_speed`, so that they can be re-pointed in one place.

use super::progress::Bar;
use crate::cli::DeviceArgs;
use crate::cli::values::{Checked, SpeedRange, speed_pair};
use crate::gear::model::GearModel;
use crate::gear::{self, GearParams, Layout};
use crate::progress::Progress;
use crate::report::write::OutputDir;
use crate::study::experiment::Experiment;
use crate::study::paper::{self, Case};
use crate::study::robust::objective::{Context, evaluate};
use crate::study::robust::optimise::{Bounded, RobustOptimum, RobustStatus, robust_optimise};
use crate::study::robust::report::{self, Compared};
use crate::study::robust::{RobustError, RobustSettings};
use clap::{ArgGroup, Args};
use model_spec::network::Device;
use serde::Serialize;
use std::io::Write;
use std::path::PathBuf;

/// `shimmy robust`.
#[derive(Debug, Args)]
#[command(group(ArgGroup::new("subject").args(["layout", "device"]).required(true)))]
pub struct RobustArgs {
    /// The layout or device expression to optimise (one is required), and the parameters.
    #[command(flatten)]
    pub what: DeviceArgs,
    /// Speed range (m/s) as A:B, within 0.1..1000 with A < B.
    #[arg(
        long = "speed-range",
        value_name = "A:B",
        default_value = "5:80",
        allow_hyphen_values = true,
        value_parser = Checked(speed_pair)
    )]
    pub speed_range: SpeedRange,
    /// Number of evenly spaced grid speeds (2..=200); the design speed (the gear's V) is
    /// added when inside the range.
    #[arg(long, value_name = "N", default_value_t = 10)]
    pub speeds: usize,
    /// Damping-ratio margin in [0, 1) every mode must keep over the whole range.
    #[arg(
        long = "min-damping",
        value_name = "ZETA",
        default_value_t = 0.02,
        allow_negative_numbers = true
    )]
    pub min_damping: f64,
    /// Factor in (0, 1] on every damper coefficient for the degraded stability check
    /// (default 0.5; given explicitly, the device must have a damper).
    #[arg(long, value_name = "FACTOR", allow_negative_numbers = true)]
    pub degraded: Option<f64>,
    /// Settling-time limit at the design speed (s).
    #[arg(
        long = "t-settle-max",
        value_name = "S",
        default_value_t = crate::study::paper::T_SETTLE_MAX,
        allow_negative_numbers = true
    )]
    pub t_settle_max: f64,
    /// Hold t_settle at every other grid speed to the default device's own value, even where
    /// that is below --t-settle-max (default: to the larger of the two).
    #[arg(long = "strict-settle")]
    pub strict_settle: bool,
    /// Output directory for robust.json and robust_psi_peak.svg.
    #[arg(long, value_name = "DIR", default_value = "out")]
    pub out: PathBuf,
    /// Print the JSON document on stdout instead of the table.
    #[arg(long)]
    pub json: bool,
    /// No progress on stderr.
    #[arg(long)]
    pub quiet: bool,
}

/// The problem a command line stands for: the model, what is varied, its dampers, the seeds
/// and the gear the compared devices are fitted to.
pub struct Resolved {
    /// The model whose device is optimised.
    pub model: Box<dyn GearModel>,
    /// `s1`, `s2` or the device expression.
    pub name: String,
    /// The layout, `None` for a device expression.
    pub layout: Option<Layout>,
    /// The varied parameters and their bounds.
    pub vary: Vec<Bounded>,
    /// The damper parameters.
    pub dampers: Vec<String>,
    /// The gear's values (for the compiled compared devices).
    pub gear: GearParams,
    /// The experiment.
    pub experiment: Experiment,
}

fn input(e: impl std::fmt::Display) -> RobustError {
    RobustError::Input(e.to_string())
}

/// The model and problem of the command line (the only calls into the shared option code).
pub fn resolve(a: &RobustArgs, settings: &RobustSettings) -> Result<Resolved, RobustError> {
    let experiment = crate::options::experiment(&a.what.params).map_err(input)?;
    if let Some(expr) = &a.what.device {
        let m = crate::commands::device_model(expr, &a.what.params).map_err(input)?;
        let parsed = crate::gear::device::parse(expr).map_err(input)?;
        let mut vary = Vec::new();
        for n in m.device_params() {
            let element = crate::gear::runtime::element_using(&parsed.device, n);
            let (lo, hi) = match element {
                Some(Device::Spring(_)) => settings.spring_bounds,
                Some(Device::Damper(_)) => settings.damper_bounds,
                _ => settings.inerter_bounds,
            };
            vary.push(Bounded {
                name: n.clone(),
                lo,
                hi,
            });
        }
        let dampers = damper_params(&parsed.device, m.device_params());
        let gear = crate::study::experiment::gear_values(&m);
        return Ok(Resolved {
            name: expr.clone(),
            layout: None,
            vary,
            dampers,
            gear,
            experiment,
            model: Box::new(m),
        });
    }
    let layout = a.what.layout.unwrap_or(Layout::S1);
    let gear = crate::options::gear_params(&a.what.params, layout).map_err(input)?;
    let model = gear::preset(layout, &gear)?;
    let mut vary = vec![
        Bounded {
            name: "k".into(),
            lo: settings.spring_bounds.0,
            hi: settings.spring_bounds.1,
        },
        Bounded {
            name: "c".into(),
            lo: settings.damper_bounds.0,
            hi: settings.damper_bounds.1,
        },
    ];
    if layout.has_inerter() {
        vary.push(Bounded {
            name: "b".into(),
            lo: settings.inerter_bounds.0,
            hi: settings.inerter_bounds.1,
        });
    }
    Ok(Resolved {
        model,
        name: layout.name().to_string(),
        layout: Some(layout),
        vary,
        dampers: vec!["c".into()],
        gear,
        experiment,
    })
}

/// The device parameters named in a `damper(..)` element of `d`.
pub fn damper_params(d: &Device, params: &[String]) -> Vec<String> {
    fn walk(d: &Device, out: &mut Vec<String>) {
        match d {
            Device::Damper(e) => e.names(&mut |n, _| {
                if !out.iter().any(|m| m == n) {
                    out.push(n.to_string());
                }
            }),
            Device::Series(v) | Device::Parallel(v) => v.iter().for_each(|x| walk(x, out)),
            _ => {}
        }
    }
    let mut names = Vec::new();
    walk(d, &mut names);
    names.retain(|n| params.contains(n));
    names
}

/// The settings of the command line (the documented defaults where an option is absent).
pub fn settings(a: &RobustArgs) -> Result<RobustSettings, RobustError> {
    let defaults = RobustSettings::default();
    let s = RobustSettings {
        speed_range: (a.speed_range.lo, a.speed_range.hi),
        speeds: a.speeds,
        min_damping: a.min_damping,
        degraded: a.degraded.or(defaults.degraded),
        t_settle_max: a.t_settle_max,
        settle_floor_at_limit: !a.strict_settle,
        ..defaults
    };
    s.validate()?;
    Ok(s)
}

fn preset_with(
    layout: Layout,
    case: Case,
    gear: &GearParams,
) -> Result<Box<dyn GearModel>, RobustError> {
    let r = paper::reported(case);
    let p = GearParams {
        k: r.k,
        c: r.c,
        b: r.b,
        ..*gear
    };
    Ok(gear::preset(layout, &p)?)
}

fn values_of(m: &dyn GearModel, names: &[&str]) -> Vec<(String, f64)> {
    names
        .iter()
        .filter_map(|n| m.get(n).map(|v| (n.to_string(), v)))
        .collect()
}

/// The single-speed optimum of `layout` at the design speed (the only call into the
/// single-speed optimiser), as a model.
fn single_speed(
    layout: Layout,
    gear: &GearParams,
    experiment: &Experiment,
    t_settle_max: f64,
) -> Result<Box<dyn GearModel>, RobustError> {
    use crate::study::device_opt::{DeviceOptSettings, optimise_device};
    let start = crate::options::layout_device(layout);
    let s = DeviceOptSettings {
        t_settle_max,
        ..Default::default()
    };
    let r = optimise_device(gear, layout, start, experiment, &s).map_err(input)?;
    Ok(gear::preset(layout, &r.device.fitted_to(gear))?)
}

/// The single-speed optimum of a run-time device, as its values.
fn single_speed_model(r: &Resolved, t_settle_max: f64) -> Result<Vec<(String, f64)>, RobustError> {
    use crate::study::device_opt::{DeviceOptSettings, Vary, optimise_model};
    let s = DeviceOptSettings {
        t_settle_max,
        ..Default::default()
    };
    let vary: Vec<Vary> = r
        .vary
        .iter()
        .map(|b| Vary {
            name: b.name.clone(),
            lo: b.lo,
            hi: b.hi,
        })
        .collect();
    let o = optimise_model(r.model.as_ref(), &vary, &r.experiment, &s).map_err(input)?;
    Ok(o.values)
}

/// The values of `vary` in `m`, a parameter `m` lacks at its lower bound.
fn seed_of_padded(m: &dyn GearModel, vary: &[Bounded]) -> Option<Vec<f64>> {
    let x: Vec<f64> = vary
        .iter()
        .map(|b| m.get(&b.name).filter(|v| *v > 0.0).unwrap_or(b.lo))
        .collect();
    x.iter().all(|v| v.is_finite()).then_some(x)
}

/// A compared device: key, label, model, damper parameters.
type Entry = (String, String, Box<dyn GearModel>, Vec<String>);

/// Refuses, before any work, a run in which a response at an end of the speed range or at
/// the design speed would exceed the step budget every command holds a response to
/// ([`crate::options::EXACT_STEP_BUDGET`]): of the model optimised, or of the default device
/// on the same gear (every grid speed's settling reference). The error names the parameters
/// responsible (a stiff `--set k_psi=1e12`, or the speed itself).
fn check_work(a: &RobustArgs, r: &Resolved, settings: &RobustSettings) -> Result<(), RobustError> {
    let base: Box<dyn GearModel> = match (&a.what.device, r.layout) {
        (Some(expr), _) => Box::new(crate::gear::runtime::RuntimeGear::new(expr).map_err(input)?),
        (None, Some(layout)) => crate::options::layout_base(layout),
        (None, None) => return Ok(()),
    };
    let default_device = preset_with(Layout::Default, Case::Default, &r.gear)?;
    let default_base = crate::options::layout_base(Layout::Default);
    let design = r.model.get("V").unwrap_or(f64::NAN);
    for (what, model, base) in [
        ("the device optimised", r.model.as_ref(), base.as_ref()),
        (
            "the default device (the settling reference)",
            default_device.as_ref(),
            default_base.as_ref(),
        ),
    ] {
        for v in [settings.speed_range.0, settings.speed_range.1, design] {
            let mut m = model.boxed_clone();
            if m.set("V", v).is_err() {
                continue;
            }
            crate::options::check_step_budget(m.as_ref(), base)
                .map_err(|e| RobustError::Input(format!("{what} at V = {v} m/s: {e}")))?;
        }
    }
    Ok(())
}

fn write_error(e: crate::report::write::WriteError) -> RobustError {
    RobustError::Io {
        path: e.path.display().to_string(),
        why: format!("cannot write: {}", e.source),
    }
}

/// Runs `shimmy robust`: the files (robust.json, robust_psi_peak.svg) are computed first, then
/// each written atomically into `--out` ([`crate::report::write`]), nothing else touched.
pub fn run(a: &RobustArgs, out: &mut dyn Write) -> Result<(), RobustError> {
    let settings = settings(a)?;
    let r = resolve(a, &settings)?;
    if a.degraded.is_some() && r.dampers.is_empty() {
        return Err(RobustError::NoDamper(r.name.clone()));
    }
    check_work(a, &r, &settings)?;
    let mut settings = settings;
    if r.dampers.is_empty() {
        // The default degraded check needs a damper; without one there is nothing to degrade.
        settings.degraded = None;
    }
    let dir = OutputDir::create(&a.out).map_err(write_error)?;
    let design = r
        .model
        .get("V")
        .ok_or_else(|| RobustError::MissingParameter {
            model: r.model.name(),
            name: "V".into(),
        })?;
    // The study's stages on a spinner (counted in evaluations: the budget is not known).
    let progress = Bar::new(a.quiet);
    progress.start("default device", 0);
    let default_model = preset_with(Layout::Default, Case::Default, &r.gear)?;
    let ctx = Context::new(default_model.as_ref(), design, &r.experiment, &settings)?;

    // The compared devices, each judged by the same constraints (c is their damper).
    progress.start("single-speed optima", 0);
    let c = ["c".to_string()];
    let mut compared: Vec<Entry> = vec![
        (
            "default".into(),
            "default".into(),
            default_model,
            c.to_vec(),
        ),
        (
            "paper_s1".into(),
            "paper S1".into(),
            preset_with(Layout::S1, Case::S1, &r.gear)?,
            c.to_vec(),
        ),
        (
            "paper_s2".into(),
            "paper S2".into(),
            preset_with(Layout::S2, Case::S2, &r.gear)?,
            c.to_vec(),
        ),
    ];
    for (key, label, layout) in [
        ("single_speed_s1", "1-speed S1", Layout::S1),
        ("single_speed_s2", "1-speed S2", Layout::S2),
    ] {
        let m = single_speed(layout, &r.gear, &r.experiment, settings.t_settle_max)?;
        compared.push((key.into(), label.into(), m, c.to_vec()));
    }
    let names: Vec<&str> = r.vary.iter().map(|b| b.name.as_str()).collect();
    let mut seeds: Vec<Vec<f64>> = Vec::new();
    let seed_of =
        |m: &dyn GearModel| -> Option<Vec<f64>> { names.iter().map(|n| m.get(n)).collect() };
    if r.layout.is_some() {
        for (_, _, m, _) in &compared {
            if m.param_names() == r.model.param_names() {
                seeds.extend(seed_of(m.as_ref()));
            } else if let Some(x) = seed_of_padded(m.as_ref(), &r.vary) {
                // An S1 device seeds S2 with the smallest inerter.
                seeds.push(x);
            }
        }
    } else {
        seeds.extend(seed_of(r.model.as_ref()));
        let values = single_speed_model(&r, settings.t_settle_max)?;
        let mut m = r.model.boxed_clone();
        m.set_all(&values)?;
        seeds.extend(seed_of(m.as_ref()));
        compared.push((
            "single_speed_device".into(),
            "1-speed device".into(),
            m,
            r.dampers.clone(),
        ));
    }
    let compared: Vec<Compared> = compared
        .into_iter()
        .map(|(key, label, m, dampers)| {
            let values = values_of(m.as_ref(), &["k", "c", "b"]);
            let values = if key == "single_speed_device" {
                values_of(m.as_ref(), &names)
            } else {
                values
            };
            Compared {
                key,
                label,
                values,
                evaluation: evaluate(m.as_ref(), &dampers, &ctx),
            }
        })
        .collect();

    progress.start("robust optimisation", 0);
    let tick = |n: usize| progress.update(n as u64);
    let optimum = robust_optimise(r.model.as_ref(), &r.vary, &r.dampers, &seeds, &ctx, &tick)?;
    drop(progress);

    let robust_row = Compared {
        key: "robust".into(),
        label: "robust".into(),
        values: optimum.values.clone(),
        evaluation: optimum.evaluation.clone(),
    };
    let mut rows: Vec<&Compared> = compared.iter().collect();
    rows.push(&robust_row);
    let run = RunSettings {
        speed_range: settings.speed_range,
        speeds: settings.speeds,
        grid: &ctx.grid,
        design_speed: design,
        min_damping: settings.min_damping,
        degraded: settings.degraded,
        dampers: &r.dampers,
        t_settle_max: settings.t_settle_max,
        settle_floor_at_limit: settings.settle_floor_at_limit,
        grid_t_settle_limit: &ctx.reference,
        vary: &r.vary,
        seed: settings.seed,
        step_budget: settings.step_budget,
        spectrum_budget: settings.spectrum_budget,
    };
    let doc = report::document(&r.name, &optimum, &compared, &run);
    let files = [
        ("robust.json".to_string(), report::json_text(&doc)?),
        (
            "robust_psi_peak.svg".to_string(),
            report::figure_svg(&rows, design)?,
        ),
    ];
    dir.write_all(&files).map_err(write_error)?;
    let io = |e: std::io::Error| RobustError::Io {
        path: "stdout".into(),
        why: e.to_string(),
    };
    if a.json {
        let text = serde_json::to_string_pretty(&doc).map_err(input)?;
        writeln!(out, "{text}").map_err(io)?;
    } else {
        write_summary(out, &r, &optimum, &rows, design, &settings).map_err(io)?;
    }
    if optimum.budget_exhausted {
        return Err(RobustError::CutShort(format!(
            "work budget ({:e} exact-propagation steps, {} scan spectra)",
            settings.step_budget, settings.spectrum_budget
        )));
    }
    if optimum.status == RobustStatus::Infeasible {
        return Err(RobustError::Infeasible(violated(&optimum)));
    }
    if optimum.status == RobustStatus::CutShort {
        return Err(RobustError::CutShort(
            "final stage's evaluation cap".to_string(),
        ));
    }
    if !optimum.dp5.agrees {
        return Err(RobustError::Unverified {
            speed: optimum.dp5.at_speed,
            deviation: optimum.dp5.max_deviation,
        });
    }
    Ok(())
}

/// The settings of a run as `robust.json` records them.
#[derive(Debug, Serialize)]
pub struct RunSettings<'a> {
    /// The speed range (m/s).
    pub speed_range: (f64, f64),
    /// The number of evenly spaced grid speeds asked for.
    pub speeds: usize,
    /// The grid speeds (m/s), the design speed among them when inside the range.
    pub grid: &'a [f64],
    /// The design speed, the gear's V (m/s).
    pub design_speed: f64,
    /// The damping-ratio margin over the range.
    pub min_damping: f64,
    /// The factor on every damper coefficient for the degraded check, if any.
    pub degraded: Option<f64>,
    /// The damper parameters.
    pub dampers: &'a [String],
    /// The settling-time limit at the design speed (s).
    pub t_settle_max: f64,
    /// Whether the grid settling limit is at least the design limit.
    pub settle_floor_at_limit: bool,
    /// The settling limit at each grid speed (s): the default device's t_settle (raised to
    /// `t_settle_max` when `settle_floor_at_limit`), null where it does not settle.
    pub grid_t_settle_limit: &'a [Option<f64>],
    /// The varied parameters and their bounds.
    pub vary: &'a [Bounded],
    /// The run's seed.
    pub seed: u64,
    /// The work budget in exact-propagation steps.
    pub step_budget: f64,
    /// The work budget of the stability scans, in spectra.
    pub spectrum_budget: usize,
}

/// The constraints the reported point violates, in words.
fn violated(o: &RobustOptimum) -> String {
    let names = [
        "settling limit at the design speed",
        "settling no worse than the default device",
        "damping margin over the range",
        "stability with degraded dampers",
    ];
    let v: Vec<String> = names
        .iter()
        .zip(o.evaluation.constraints)
        .filter(|(_, c)| *c > 0.0)
        .map(|(n, c)| format!("{n} by {c:.3e}"))
        .collect();
    v.join("; ")
}

fn write_summary(
    out: &mut dyn Write,
    r: &Resolved,
    o: &RobustOptimum,
    rows: &[&Compared],
    design: f64,
    settings: &RobustSettings,
) -> std::io::Result<()> {
    let e = &o.evaluation;
    if o.status == RobustStatus::Infeasible {
        writeln!(
            out,
            "INFEASIBLE: no device met the robust constraints ({})",
            violated(o)
        )?;
    }
    writeln!(
        out,
        "robust optimisation of {} over {}..{} m/s ({} grid speeds, t_settle ≤ {} s at {} m/s \
         and elsewhere ≤ {}, margin ζ ≥ {}, {}): {}",
        r.name,
        settings.speed_range.0,
        settings.speed_range.1,
        e.by_speed.len(),
        settings.t_settle_max,
        design,
        if settings.settle_floor_at_limit {
            format!("max(the default device's, {} s)", settings.t_settle_max)
        } else {
            "the default device's (--strict-settle)".to_string()
        },
        settings.min_damping,
        match settings.degraded {
            Some(f) => format!("dampers {} × {f} stable", r.dampers.join(", ")),
            None => "no degraded check".into(),
        },
        o.status
    )?;
    report::write_table(out, rows, design)?;
    writeln!(
        out,
        "robust optimum: worst psi_peak {:.6} rad at {:.2} m/s; t_settle at the design speed {}",
        e.worst_psi_peak,
        e.worst_speed,
        e.design
            .t_settle
            .map_or("not settled".into(), |t| format!("{t:.5} s")),
    )?;
    writeln!(
        out,
        "critical speeds of the robust optimum (ζ = {}): {}",
        settings.min_damping,
        report::crossings_text(&e.margin_scan.crossings)
    )?;
    if let Some(d) = &e.degraded_scan {
        writeln!(
            out,
            "degraded device: critical speeds {}",
            report::crossings_text(&d.crossings)
        )?;
    }
    writeln!(
        out,
        "DP5 re-check at every grid speed: largest deviation {:.2e} ({}); {} evaluations",
        o.dp5.max_deviation,
        if o.dp5.agrees { "agrees" } else { "DISAGREES" },
        o.evaluations
    )
}
