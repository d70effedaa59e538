//! `shimmy reproduce`: the whole study, printed as the paper's tables and written to a folder:
//! `results.json`, CSV time histories and SVG figures equivalent to the paper's Figures 6–9,
//! plus the geometry sweeps and a stability plot.

use super::ReproduceArgs;
use super::options::{self, CliError};
use crate::gear::{GearParams, Layout};
use crate::report::svg::{ColourMap, HeatMap, LegendPosition, Plot, Scale, Series};
use crate::report::table::{CaseRow, CaseTable, Comparison, ComparisonTable, Pair};
use crate::report::write::OutputDir;
use crate::report::{self};
use crate::study::device_opt::Device;
use crate::study::experiment::TimeHistory;
use crate::study::paper::{self, Case};
use crate::study::{self, CaseResult, StudyResults};
use serde::Serialize;
use std::collections::BTreeMap;
use std::io::Write;
use std::time::Instant;

/// Runs `shimmy reproduce`.
///
/// Output ([`crate::report::write`]): `--out` is created if missing (before any work, so an
/// unwritable destination fails at once); every file is computed first, then each is written
/// atomically over its own name. Nothing else in the folder is touched, and a run that fails
/// has replaced nothing.
pub fn run(args: &ReproduceArgs, out: &mut dyn Write) -> Result<(), CliError> {
    let start = Instant::now();
    let gear = options::gear_params(&args.params, Layout::Default)?;
    options::check_step_budget(
        options::layout_model(&gear, Layout::Default)?.as_ref(),
        options::layout_base(Layout::Default).as_ref(),
    )?;
    let exp = options::experiment(&args.params)?;
    let dir = OutputDir::create(&args.out)?;
    let quiet = args.quiet;
    let mut progress = |what: &str| {
        if !quiet {
            eprintln!("[{:6.2} s] {what}", start.elapsed().as_secs_f64());
        }
    };
    let results = study::reproduce(&gear, &exp, &mut progress).map_err(CliError::from)?;
    let mut files = vec![("results.json".to_string(), json_text(&results, &gear)?)];
    for (name, _, h) in &results.histories {
        files.push((format!("history_{name}.csv"), csv_with_v1(h, &gear)?));
    }
    files.extend(figures(&results, &gear)?);
    progress("writing results");
    dir.write_all(&files)?;
    print_tables(&results, out)?;
    writeln!(
        out,
        "\nwrote results.json, CSV time histories and SVG figures to {} in {:.2} s",
        args.out.display(),
        start.elapsed().as_secs_f64()
    )
    .map_err(CliError::from)?;
    verdict(&results)
}

/// The run's exit: written and printed in full, but an infeasible case (marked INFEASIBLE in
/// the tables) or a stability scan that was cut short or left uncertified (its status says
/// so) makes it an error, exit code 2.
fn verdict(r: &StudyResults) -> Result<(), CliError> {
    let infeasible: Vec<&str> = r
        .cases
        .iter()
        .filter(|c| !c.feasible)
        .map(|c| c.label)
        .collect();
    if !infeasible.is_empty() {
        return Err(CliError::Incomplete {
            what: "the study".into(),
            why: format!(
                "INFEASIBLE: no device met the constraints in {} (the rows so marked show the least-violating point)",
                infeasible.join(", ")
            ),
        });
    }
    if !r.stability.complete {
        return Err(CliError::Incomplete {
            what: "the study's stability scan".into(),
            why: super::output::incomplete_scan_reason(&r.stability.status),
        });
    }
    Ok(())
}

fn case(r: &StudyResults, c: Case) -> &CaseResult {
    // `reproduce` computes every case, in Case::ALL's order.
    &r.cases[Case::ALL.iter().position(|x| *x == c).unwrap_or(0)]
}

fn row(c: &CaseResult) -> CaseRow {
    CaseRow {
        // An infeasible case's device is the least-violating point found, not an optimum.
        case: if c.feasible {
            c.label.to_string()
        } else {
            format!("{} INFEASIBLE", c.label)
        },
        psi_peak: Pair::new(c.psi_peak, c.paper.psi_peak),
        t_settle: Pair {
            ours: c.t_settle,
            paper: Some(c.paper.t_settle),
        },
        improvement: if c.key == "default" {
            Pair::default()
        } else {
            Pair::new(c.improvement_percent, c.paper.improvement_percent)
        },
        device: Some(Device {
            k: c.k,
            c: c.c,
            b: c.b,
        }),
        paper_device: Some(Device {
            k: c.paper.k,
            c: c.paper.c,
            b: c.paper.b,
        }),
    }
}

fn print_tables(r: &StudyResults, out: &mut dyn Write) -> Result<(), CliError> {
    let t2 = CaseTable::new("Table 2: optimisation under t_settle <= 0.110 s (ours | paper)")
        .row(row(case(r, Case::Default)))
        .row(row(case(r, Case::S1)))
        .row(row(case(r, Case::S2)));
    let t3 = CaseTable::new("Table 3: with the second peak also restricted (ours | paper)")
        .row(row(case(r, Case::Default)))
        .row(row(case(r, Case::S1Dagger)))
        .row(row(case(r, Case::S2Dagger)));
    let mut devices = CaseTable::new("The paper's devices evaluated on our gear (ours | paper)");
    for c in &r.cases {
        let mut row = row(c);
        row.case = c.label.to_string();
        row.psi_peak.ours = Some(c.paper_device.psi_peak);
        row.t_settle.ours = c.paper_device.t_settle;
        row.improvement = Pair::default();
        row.device = row.paper_device;
        devices = devices.row(row);
    }
    let default_peak = case(r, Case::Default).psi_peak;
    let half_s = r.sweep_s.scale.iter().position(|s| (s - 0.5).abs() < 1e-12);
    let mut other = ComparisonTable::new("Other reported numbers").row(Comparison::new(
        "max Lambda (default)",
        "%",
        Pair::new(
            100.0 * case(r, Case::Default).lambda_max,
            100.0 * paper::LAMBDA_MAX.value,
        ),
    ));
    if let Some(i) = half_s {
        other = other.row(Comparison::new(
            "psi_peak at t_s* = 0.5",
            "rad",
            Pair::new(r.sweep_s.psi_peak[i], 0.0145),
        ));
    }
    other = other
        .row(Comparison::new(
            "psi_peak at t_e* = 0",
            "rad",
            Pair::new(r.psi_peak_e_removed, 0.0129),
        ))
        .row(Comparison::new(
            "improvement, e removed (vs our default)",
            "%",
            Pair::new(
                100.0 * (default_peak - r.psi_peak_e_removed) / default_peak,
                14.0,
            ),
        ));
    writeln!(out, "{t2}\n{t3}\n{devices}\n{other}").map_err(CliError::from)?;
    let infeasible: Vec<&str> = r
        .cases
        .iter()
        .filter(|c| !c.feasible)
        .map(|c| c.label)
        .collect();
    if !infeasible.is_empty() {
        writeln!(
            out,
            "INFEASIBLE: {}: no device met the constraints; the rows so marked show the least-violating point found, not an optimum",
            infeasible.join(", ")
        )
        .map_err(CliError::from)?;
    }
    for c in &r.cases[1..] {
        writeln!(
            out,
            "{:4} {} evaluations{}: {}",
            c.label,
            c.evaluations,
            c.second_peak_bound.map_or(String::new(), |b| format!(
                " (second peak <= {b:.5} rad: the paper's {} device on this gear)",
                c.label
            )),
            c.stages
                .iter()
                .map(|s| format!("{} {:.6}", s.0, s.1))
                .collect::<Vec<_>>()
                .join(" -> ")
        )
        .map_err(CliError::from)?;
    }
    for (name, c) in [("s1_dagger", Case::S1Dagger), ("s2_dagger", Case::S2Dagger)] {
        if let Some(d) = v1_difference(r, name) {
            writeln!(
                out,
                "tyre v1: {} differs from the default by at most {:.1} % of the default's max |v1|",
                case(r, c).label,
                100.0 * d
            )
            .map_err(CliError::from)?;
        }
    }
    writeln!(out, "stability (default device): {}", r.stability.status).map_err(CliError::from)
}

/// max_t |v₁(case) − v₁(default)| / max_t |v₁(default)| (v₁ = σ α: σ cancels).
fn v1_difference(r: &StudyResults, name: &str) -> Option<f64> {
    let base = history(r, "default")?.signal("alpha")?;
    let other = history(r, name)?.signal("alpha")?;
    let scale = base.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    let diff = base
        .iter()
        .zip(other)
        .fold(0.0_f64, |m, (a, b)| m.max((a - b).abs()));
    (scale > 0.0).then(|| diff / scale)
}

/// `results.json`: every case by its key, the sweeps, the stability map and scan, the band and
/// the parameters used.
#[derive(Debug, Serialize)]
pub struct ResultsFile<'a> {
    /// Every case of Tables 2 and 3, by key.
    #[serde(flatten)]
    pub cases: BTreeMap<&'static str, &'a CaseResult>,
    /// The geometry sweeps.
    pub sweeps: Sweeps<'a>,
    /// max Re λ over speed × damping.
    pub stability_map: &'a study::StabilityMapData,
    /// The default device's stability scan.
    pub stability: &'a study::StabilityScan,
    /// The settling band's half-width (rad).
    pub band: f64,
    /// The gear parameters used, by name.
    #[serde(serialize_with = "by_name")]
    pub parameters: [(&'static str, f64); 26],
}

/// The geometry sweeps of `results.json`.
#[derive(Debug, Serialize)]
pub struct Sweeps<'a> {
    /// The t_s* sweep.
    pub t_s: &'a study::Sweep,
    /// The t_e* sweep.
    pub t_e: &'a study::Sweep,
    /// ψ_peak with the trail removed (t_e* = 0) (rad).
    pub psi_peak_e_removed: f64,
}

fn by_name<S: serde::Serializer>(
    values: &[(&'static str, f64); 26],
    s: S,
) -> Result<S::Ok, S::Error> {
    s.collect_map(values.iter().map(|(n, v)| (n, v)))
}

fn json_text(r: &StudyResults, gear: &GearParams) -> Result<String, CliError> {
    let file = ResultsFile {
        cases: r.cases.iter().map(|c| (c.key, c)).collect(),
        sweeps: Sweeps {
            t_s: &r.sweep_s,
            t_e: &r.sweep_e,
            psi_peak_e_removed: r.psi_peak_e_removed,
        },
        stability_map: &r.stability_map,
        stability: &r.stability,
        band: r.band,
        parameters: gear.values(),
    };
    Ok(serde_json::to_string_pretty(&file).map_err(CliError::from)? + "\n")
}

fn csv_with_v1(h: &TimeHistory, gear: &GearParams) -> Result<String, CliError> {
    let mut rh = h.clone();
    if let Some(alpha) = h.signal("alpha") {
        rh.push("v1", alpha.iter().map(|a| gear.sigma * a).collect())
            .map_err(CliError::from)?;
    }
    Ok(report::csv::to_string(&rh))
}

fn history<'a>(r: &'a StudyResults, name: &str) -> Option<&'a TimeHistory> {
    r.histories
        .iter()
        .find(|(n, _, _)| n == name)
        .map(|(_, _, h)| h)
}

fn psi_series(r: &StudyResults, name: &str, label: &str) -> Option<Series> {
    let h = history(r, name)?;
    Some(Series::line(
        label,
        h.t().to_vec(),
        h.signal("psi")?.to_vec(),
    ))
}

/// The figures, as (file name, SVG text).
fn figures(r: &StudyResults, gear: &GearParams) -> Result<Vec<(String, String)>, CliError> {
    let mut files = Vec::new();
    let mut fig = |plot: Plot, file: &str| -> Result<(), CliError> {
        files.push((file.to_string(), plot.to_svg()?));
        Ok(())
    };
    let band = r.band;
    let psi_plot = |title: &str, names: &[(&str, String)]| {
        let mut p = Plot::new()
            .title(title)
            .x_label("t [s]")
            .y_label("ψ [rad]")
            .legend(LegendPosition::TopRight)
            .band(-band, band, format!("±{band} rad error band"));
        for (name, label) in names {
            if let Some(s) = psi_series(r, name, label) {
                p.push_series(s);
            }
        }
        p
    };
    let label = |c: Case| {
        let cr = case(r, c);
        format!("{} (ψ_peak {:.4} rad)", cr.label, cr.psi_peak)
    };
    fig(
        psi_plot(
            "Figure 6: ψ(t) with the wheel distance scaled (default damper)",
            &[
                ("ts_0.5", "t_s* = 0.5".into()),
                ("default", "t_s* = 1".into()),
                ("ts_1.5", "t_s* = 1.5".into()),
            ],
        ),
        "fig6_wheel_distance.svg",
    )?;
    fig(
        psi_plot(
            "Figure 7: ψ(t), default and optimised devices (t_settle ≤ 0.110 s)",
            &[
                ("default", label(Case::Default)),
                ("s1", label(Case::S1)),
                ("s2", label(Case::S2)),
            ],
        ),
        "fig7_optimised.svg",
    )?;
    fig(
        psi_plot(
            "Figure 8: ψ(t) with the second peak restricted",
            &[
                ("default", label(Case::Default)),
                ("s1_dagger", label(Case::S1Dagger)),
                ("s2_dagger", label(Case::S2Dagger)),
            ],
        ),
        "fig8_second_peak.svg",
    )?;
    let mut v1 = Plot::new()
        .title("Figure 9: tyre lateral deflection v₁ = σ α")
        .x_label("t [s]")
        .y_label("v₁ [m]")
        .legend(LegendPosition::TopRight);
    for (name, c) in [
        ("default", Case::Default),
        ("s1_dagger", Case::S1Dagger),
        ("s2_dagger", Case::S2Dagger),
    ] {
        if let Some((h, alpha)) = history(r, name).and_then(|h| Some((h, h.signal("alpha")?))) {
            v1.push_series(Series::line(
                case(r, c).label,
                h.t().to_vec(),
                alpha.iter().map(|a| gear.sigma * a).collect(),
            ));
        }
    }
    fig(v1, "fig9_tyre_v1.svg")?;
    let geometry = Plot::new()
        .title("Geometry benchmark: ψ_peak with s or e scaled (default damper)")
        .x_label("scale factor t*")
        .y_label("ψ_peak [rad]")
        .legend(LegendPosition::TopLeft)
        .series(Series::line_markers(
            "wheel distance s (t_s*)",
            r.sweep_s.scale.clone(),
            r.sweep_s.psi_peak.clone(),
        ))
        .series(Series::line_markers(
            "mechanical trail e (t_e*)",
            r.sweep_e.scale.clone(),
            r.sweep_e.psi_peak.clone(),
        ));
    fig(geometry, "geometry_sweeps.svg")?;
    let mut stab = Plot::new()
        .title("Stability: least-damped mode against speed (default damper)")
        .x_label("V [m/s]")
        .y_label("max Re λ [1/s]")
        .legend(LegendPosition::BottomRight)
        .series(Series::line(
            "max Re λ",
            r.stability.speed.clone(),
            r.stability.max_real_part.clone(),
        ))
        .hline(0.0, Some("stability boundary"));
    if let Some(v) = r.stability.critical_speed {
        stab = stab.vline(v, Some("critical speed"));
    }
    fig(stab, "stability.svg")?;
    let m = &r.stability_map;
    let map = HeatMap::new(m.speed.clone(), m.c.clone(), m.max_real_part.clone())
        .title("Stability map: max Re λ over speed × device damping (default spring k)")
        .x_label("V [m/s]")
        .y_label("c [N m s/rad]")
        .value_label("max Re λ [1/s]")
        .y_scale(Scale::Log10)
        .colour_map(ColourMap::Diverging { centre: 0.0 })
        .contour(0.0, Some("stability boundary"))
        .point(gear.V, case(r, Case::Default).c, "default device");
    files.push(("stability_map.svg".to_string(), map.to_svg()?));
    Ok(files)
}
