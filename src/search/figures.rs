//! The search's figures (SVG): the best ψ_peak against element count and against inerter
//! count, ψ(t) of the best three beside the S1 and S2 optima, the admittance of the best
//! device, and the two Pareto sets.
//!
//! The admittance of a network (torque over relative angular velocity, N m s/rad) is
//! Y(jω) = k/(jω) for a spring, c for a damper, jωb for an inerter; parallel elements add
//! admittances, series elements add impedances 1/Y.

use super::network::{NetworkResult, NetworkStatus};
use super::rank::{Ranking, pareto};
use super::store::Manifest;
use crate::experiment::Experiment;
use crate::gear::model::GearModel;
use crate::gear::runtime::RuntimeGear;
use crate::report::svg::{FigureError, Plot, Scale, Series};
use model_spec::series_parallel::{ElementKind, Net};
use nalgebra::Complex;
use std::collections::BTreeMap;

/// Keys of the paper's layouts among the networks: S1 = spring ∥ damper, S2 = S1 ∥ inerter.
pub const S1_KEY: &str = "P(k,c)";
/// See [`S1_KEY`].
pub const S2_KEY: &str = "P(k,c,b)";

/// Samples of each ψ(t) curve.
const SAMPLES: usize = 1001;

/// Y(jω) of `net` with element values `values` (names as `Net::parameter_names`).
pub fn admittance(net: &Net, values: &BTreeMap<String, f64>, omega: f64) -> Complex<f64> {
    fn go(
        net: &Net,
        values: &BTreeMap<String, f64>,
        w: f64,
        counts: &mut [usize; 3],
    ) -> Complex<f64> {
        match net {
            Net::Element(k) => {
                counts[*k as usize] += 1;
                let name = format!("{}{}", k.letter(), counts[*k as usize]);
                let v = values.get(&name).copied().unwrap_or(f64::NAN);
                match k {
                    ElementKind::Spring => Complex::new(0.0, -v / w),
                    ElementKind::Damper => Complex::new(v, 0.0),
                    ElementKind::Inerter => Complex::new(0.0, v * w),
                }
            }
            Net::Parallel(c) => c.iter().map(|n| go(n, values, w, counts)).sum(),
            Net::Series(c) => {
                let z: Complex<f64> = c.iter().map(|n| go(n, values, w, counts).inv()).sum();
                z.inv()
            }
        }
    }
    go(net, values, omega, &mut [0; 3])
}

fn psi_curve(r: &NetworkResult, manifest: &Manifest) -> Result<(Vec<f64>, Vec<f64>), String> {
    let mut m = RuntimeGear::new(&r.expression).map_err(|e| e.to_string())?;
    let values = manifest
        .gear_values
        .iter()
        .map(|(n, v)| (n, v))
        .chain(r.values.iter());
    for (n, v) in values {
        m.set(n, *v).map_err(|e| e.to_string())?;
    }
    let h = Experiment::default()
        .time_history_of(&m, SAMPLES)
        .map_err(|e| e.to_string())?;
    let psi = h.signal("psi").ok_or("the model has no state psi")?;
    Ok((h.t().to_vec(), psi.to_vec()))
}

/// Why a figure could not be written.
#[derive(Debug, thiserror::Error)]
pub enum SearchFigureError {
    /// Rendering or writing.
    #[error(transparent)]
    Figure(#[from] FigureError),
    /// The response of a device could not be computed.
    #[error("figure of '{key}': {why}")]
    Response {
        /// The network.
        key: String,
        /// Why.
        why: String,
    },
}

/// Every figure as (file name, SVG text), drawn before anything is written (those without
/// data, e.g. no feasible network, are skipped).
pub fn all_figures(
    manifest: &Manifest,
    all: &[NetworkResult],
    ranking: &Ranking,
) -> Result<Vec<(String, String)>, SearchFigureError> {
    let mut files: Vec<(String, String)> = Vec::new();
    let mut add = |name: &str, plot: Plot| -> Result<(), SearchFigureError> {
        files.push((name.to_string(), plot.to_svg()?));
        Ok(())
    };
    let psi = |i: &usize| all[*i].psi_peak.unwrap_or(f64::NAN);
    if !ranking.best_by_elements.is_empty() {
        let (x, y): (Vec<f64>, Vec<f64>) = ranking
            .best_by_elements
            .iter()
            .map(|(n, i)| (*n as f64, psi(i)))
            .unzip();
        add(
            "best_by_elements.svg",
            Plot::new()
                .title("Best device of each element count")
                .x_label("elements")
                .y_label("ψ_peak (rad)")
                .series(Series::line_markers("best feasible", x, y)),
        )?;
        let (x, y): (Vec<f64>, Vec<f64>) = ranking
            .best_by_inerters
            .iter()
            .map(|(n, i)| (*n as f64, psi(i)))
            .unzip();
        add(
            "best_by_inerters.svg",
            Plot::new()
                .title("Best device of each inerter count")
                .x_label("inerters")
                .y_label("ψ_peak (rad)")
                .series(Series::line_markers("best feasible", x, y)),
        )?;
    }

    let feasible = |r: &&NetworkResult| r.status == NetworkStatus::Feasible;
    let mut curves: Vec<(String, &NetworkResult)> = ranking
        .order
        .iter()
        .map(|&i| &all[i])
        .filter(feasible)
        .take(3)
        .enumerate()
        .map(|(n, r)| (format!("#{} {}", n + 1, r.key), r))
        .collect();
    for (label, key) in [("S1 optimum", S1_KEY), ("S2 optimum", S2_KEY)] {
        if let Some(r) = all
            .iter()
            .find(|r| r.key == key)
            .filter(|r| r.psi_peak.is_some())
        {
            curves.push((format!("{label} {key}"), r));
        }
    }
    if !curves.is_empty() {
        let mut plot = Plot::new()
            .title("ψ(t) of the best three devices and the S1, S2 optima")
            .x_label("t (s)")
            .y_label("ψ (rad)")
            .band(-0.0015, 0.0015, "±10 % band");
        for (label, r) in &curves {
            let (t, y) = psi_curve(r, manifest).map_err(|why| SearchFigureError::Response {
                key: r.key.clone(),
                why,
            })?;
            plot.push_series(Series::line(label.clone(), t, y));
        }
        add("psi_best.svg", plot)?;
        // The first 40 ms, where the peak that bounds every device sits.
        let mut early = Plot::new()
            .title("The early peak: ψ(t) over the first 40 ms")
            .x_label("t (s)")
            .y_label("ψ (rad)")
            .x_range(0.0, 0.04);
        for (label, r) in &curves {
            let (t, y) = psi_curve(r, manifest).map_err(|why| SearchFigureError::Response {
                key: r.key.clone(),
                why,
            })?;
            let n = t.iter().take_while(|&&ti| ti <= 0.04).count();
            early.push_series(Series::line(
                label.clone(),
                t[..n].to_vec(),
                y[..n].to_vec(),
            ));
        }
        add("psi_early.svg", early)?;
    }

    if let Some(best) = ranking.order.first().map(|&i| &all[i]).filter(feasible) {
        let nets = super::networks(best.elements);
        if let Some(net) = nets.iter().find(|n| n.key() == best.key) {
            let w: Vec<f64> = (0..=200)
                .map(|i| 10f64.powf(-1.0 + 5.0 * i as f64 / 200.0))
                .collect();
            let y: Vec<Complex<f64>> = w
                .iter()
                .map(|&w| admittance(net, &best.values, w))
                .collect();
            add(
                "best_admittance_magnitude.svg",
                Plot::new()
                    .title(format!(
                        "Admittance of the best device {}: magnitude",
                        best.key
                    ))
                    .x_label("ω (rad/s)")
                    .y_label("|Y(jω)| (N m s/rad)")
                    .x_scale(Scale::Log10)
                    .y_scale(Scale::Log10)
                    .series(Series::line(
                        "|Y|",
                        w.clone(),
                        y.iter().map(|c| c.norm()).collect(),
                    )),
            )?;
            add(
                "best_admittance_phase.svg",
                Plot::new()
                    .title(format!("Admittance of the best device {}: phase", best.key))
                    .x_label("ω (rad/s)")
                    .y_label("arg Y(jω) (deg)")
                    .x_scale(Scale::Log10)
                    .series(Series::line(
                        "arg Y",
                        w,
                        y.iter().map(|c| c.arg().to_degrees()).collect(),
                    )),
            )?;
        }
    }

    for (file, name, other) in [
        (
            "pareto_second_peak.svg",
            "second peak (rad)",
            (|r: &NetworkResult| r.second_peak) as fn(&NetworkResult) -> Option<f64>,
        ),
        (
            "pareto_t_settle.svg",
            "t_settle (s)",
            |r: &NetworkResult| r.t_settle,
        ),
    ] {
        let pts: Vec<(f64, f64)> = all
            .iter()
            .filter(feasible)
            .filter_map(|r| Some((r.psi_peak?, other(r)?)))
            .collect();
        if pts.is_empty() {
            continue;
        }
        let set = pareto(all, other);
        let (fx, fy): (Vec<f64>, Vec<f64>) = set
            .iter()
            .filter_map(|&i| Some((all[i].psi_peak?, other(&all[i])?)))
            .unzip();
        let (ax, ay): (Vec<f64>, Vec<f64>) = pts.into_iter().unzip();
        add(
            file,
            Plot::new()
                .title(format!("Pareto set of (ψ_peak, {name})"))
                .x_label("ψ_peak (rad)")
                .y_label(name)
                .series(Series::markers("feasible networks", ax, ay))
                .series(Series::line_markers("Pareto set", fx, fy)),
        )?;
    }
    Ok(files)
}
