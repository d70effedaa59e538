//! `explain.md` (sentences generated from the numbers) and the figures: the admittance's
//! magnitude and phase against frequency with each device's dominant ψ mode marked, and ψ(t)
//! of each device with its modal terms.

use super::ExplainError;
use super::energy::EnergyBudget;
use super::modes::ModalBreakdown;
use crate::report::svg::{Dash, Plot, Scale, Series};
use nalgebra::Complex;
use std::fmt::Write as _;

/// Frequencies of the admittance figures: 0.1 to 1000 Hz, 241 points log-spaced.
pub fn frequencies() -> Vec<f64> {
    (0..=240)
        .map(|i| 10f64.powf(-1.0 + 4.0 * i as f64 / 240.0))
        .collect()
}

/// One device explained.
#[derive(Debug, Clone)]
pub struct Explained {
    /// Its label, e.g. `S2 (paper's optimum)`.
    pub label: String,
    /// Its short name, e.g. `S2`.
    pub short: String,
    /// Its values, by name.
    pub values: Vec<(String, f64)>,
    /// ψ by mode.
    pub modes: ModalBreakdown,
    /// Y(j 2π f) at [`frequencies`].
    pub admittance: Vec<Complex<f64>>,
    /// The energy budget (`None` with the reason when not computed).
    pub energy: Result<EnergyBudget, String>,
    /// Y at the dominant mode's frequency.
    pub admittance_at_mode: Complex<f64>,
}

fn figure(name: &str, plot: &Plot) -> Result<(String, String), ExplainError> {
    let svg = plot.to_svg().map_err(|e| ExplainError::Figure {
        file: name.to_string(),
        why: e.to_string(),
    })?;
    Ok((name.to_string(), svg))
}

/// The two admittance figures and one ψ(t)-by-mode figure per device, as (file name, SVG
/// text): drawn before anything is written, so a figure that cannot be drawn replaces no file.
pub fn figures(devices: &[Explained], window: f64) -> Result<Vec<(String, String)>, ExplainError> {
    let f = frequencies();
    let mut mag = Plot::new()
        .title("Device admittance: magnitude")
        .x_label("frequency (Hz)")
        .y_label("|Y(jω)| (N m s/rad)")
        .x_scale(Scale::Log10)
        .y_scale(Scale::Log10);
    let mut phase = Plot::new()
        .title("Device admittance: phase")
        .x_label("frequency (Hz)")
        .y_label("arg Y(jω) (deg)")
        .x_scale(Scale::Log10);
    for d in devices {
        mag.push_series(Series::line(
            &d.short,
            f.clone(),
            d.admittance.iter().map(|y| y.norm()).collect(),
        ));
        phase.push_series(Series::line(
            &d.short,
            f.clone(),
            d.admittance.iter().map(|y| y.arg().to_degrees()).collect(),
        ));
        if let Some(m) = d.modes.dominant() {
            let label = format!("{} mode {:.2} Hz", d.short, m.frequency_hz);
            mag = mag.vline(m.frequency_hz, Some(&label));
            phase = phase.vline(m.frequency_hz, Some(&label));
        }
    }
    let mut files = vec![
        figure("admittance_magnitude.svg", &mag)?,
        figure("admittance_phase.svg", &phase)?,
    ];
    for d in devices {
        let t: Vec<f64> = (0..=1000).map(|i| window * i as f64 / 1000.0).collect();
        let mut plot = Plot::new()
            .title(format!("ψ(t) of {} by mode", d.label))
            .x_label("t (s)")
            .y_label("ψ (rad)")
            .series(
                Series::line(
                    "ψ (sum of the modes)",
                    t.clone(),
                    t.iter().map(|&s| d.modes.psi_at(s)).collect(),
                )
                .width(2.0),
            );
        for m in d.modes.modes.iter().take(4) {
            plot.push_series(
                Series::line(
                    format!("{:.2} Hz, ζ = {:.3}", m.frequency_hz, m.damping_ratio),
                    t.clone(),
                    t.iter().map(|&s| m.at(s)).collect(),
                )
                .dash(Dash::Dashed),
            );
        }
        files.push(figure(
            &format!("psi_modes_{}.svg", d.short.to_lowercase()),
            &plot,
        )?);
    }
    Ok(files)
}

fn pct(x: f64) -> String {
    format!("{:.1} %", 100.0 * x)
}

/// The finding in numbers: the dominant ψ mode with `with` (the inerter) against `without`,
/// and the admittance phase there. Used by explain.md (and quoted in the README).
pub fn inerter_sentences(without: &Explained, with: &Explained) -> String {
    let (Some(a), Some(b)) = (without.modes.dominant(), with.modes.dominant()) else {
        return String::new();
    };
    let dz = b.damping_ratio - a.damping_ratio;
    format!(
        "The inerter changes the mode that sets ψ_peak: with {wo} it is the {fa:.2} Hz mode \
         (damping ratio {za:.3}, {sa} of ψ_peak); with {wi} the {fb:.2} Hz mode (damping ratio \
         {zb:.3}, {sb} of ψ_peak), {more} by {dz:.3}. At that mode's frequency the device's \
         admittance has phase {pb:.1}° with {wi} against {pa:.1}° with {wo} ({lead}) and \
         magnitude {mb:.3e} against {ma:.3e} N m s/rad. ψ_peak falls from {pka:.5} to {pkb:.5} rad.",
        wo = without.short,
        wi = with.short,
        fa = a.frequency_hz,
        za = a.damping_ratio,
        sa = pct(a.peak_share),
        fb = b.frequency_hz,
        zb = b.damping_ratio,
        sb = pct(b.peak_share),
        more = if dz >= 0.0 {
            "more damped"
        } else {
            "less damped"
        },
        dz = dz.abs(),
        pb = with.admittance_at_mode.arg().to_degrees(),
        pa = without.admittance_at_mode.arg().to_degrees(),
        lead = if with.admittance_at_mode.arg() > without.admittance_at_mode.arg() {
            "the inerter turns the device's force towards leading the velocity"
        } else {
            "the device's force lags the velocity more"
        },
        mb = with.admittance_at_mode.norm(),
        ma = without.admittance_at_mode.norm(),
        pka = without.modes.psi_peak,
        pkb = with.modes.psi_peak,
    )
}

/// explain.md.
pub fn markdown(devices: &[Explained], speed: f64) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# Why the inerter helps (V = {speed} m/s)\n");
    let _ = writeln!(
        s,
        "ψ(t) = Σ wₖ Re(rₖ e^(λₖ t)) from α(0) = 0.1 rad, one term per real eigenvalue and per \
         conjugate pair. A mode's share of ψ_peak is its term at the peak time over ψ there \
         (the shares sum to 100 %); its share of ψ(t) is its L² norm over the 0.5 s window \
         over the sum of the modes' L² norms. Energies are integrated along the exact \
         response (Simpson's rule, 20 001 samples); the balance E(T) − E(0) = W_tyre − D is \
         checked for each device.\n"
    );
    for d in devices {
        let vals: Vec<String> = d
            .values
            .iter()
            .map(|(n, v)| format!("{n} = {v:.4e}"))
            .collect();
        let _ = writeln!(s, "## {} ({})\n", d.label, vals.join(", "));
        let _ = writeln!(
            s,
            "ψ_peak = {:.5} rad at t = {:.4} s.\n",
            d.modes.psi_peak, d.modes.t_peak
        );
        let _ = writeln!(
            s,
            "| mode (Hz) | damping ratio | Re λ (1/s) | share of ψ_peak | share of ψ(t) (L²) |"
        );
        let _ = writeln!(s, "|---|---|---|---|---|");
        for m in &d.modes.modes {
            let _ = writeln!(
                s,
                "| {:.3} | {:.4} | {:.3} | {} | {} |",
                m.frequency_hz,
                m.damping_ratio,
                m.eigenvalue[0],
                pct(m.peak_share),
                pct(m.l2_share)
            );
        }
        if let Some(m) = d.modes.dominant() {
            let _ = writeln!(
                s,
                "\nThe {:.2} Hz mode (damping ratio {:.3}) gives {} of ψ_peak and {} of ψ(t). \
                 At its frequency the device's admittance is {:.3e} N m s/rad at {:.1}°.",
                m.frequency_hz,
                m.damping_ratio,
                pct(m.peak_share),
                pct(m.l2_share),
                d.admittance_at_mode.norm(),
                d.admittance_at_mode.arg().to_degrees()
            );
        }
        match &d.energy {
            Ok(e) => {
                let total = e.dissipated();
                let _ = writeln!(
                    s,
                    "\nThe tyre does {:.4} J of work on the gear; the device's dampers dissipate \
                     {:.4} J ({} of all dissipation), c_ψ {:.4} J ({}), c_φ {:.4} J, the lateral \
                     mode {:.4} J; {:.2e} J is still stored at the window's end (balance residual \
                     {:.1e} J).\n",
                    e.tyre_work,
                    e.device_dampers,
                    pct(e.device_dampers / total),
                    e.c_psi,
                    pct(e.c_psi / total),
                    e.c_phi,
                    e.lateral_mode,
                    e.stored_final,
                    e.residual
                );
            }
            Err(why) => {
                let _ = writeln!(s, "\nEnergy budget not computed: {why}.\n");
            }
        }
    }
    let find = |short: &str| devices.iter().find(|d| d.short == short);
    let mut heading = false;
    for (a, b, whose) in [
        ("S1opt", "S2opt", "this tool's optima"),
        ("S1", "S2", "the paper's optima"),
    ] {
        if let (Some(s1), Some(s2)) = (find(a), find(b)) {
            if !heading {
                let _ = writeln!(s, "## The finding\n");
                heading = true;
            }
            let _ = writeln!(s, "### With {whose}\n\n{}", inerter_sentences(s1, s2));
            finding_details(&mut s, s1, s2);
        }
    }
    s
}

/// The spring–inerter cancellation frequency and the energy split of an S1/S2 pair.
fn finding_details(s: &mut String, s1: &Explained, s2: &Explained) {
    let get = |d: &Explained, n: &str| d.values.iter().find(|(m, _)| m == n).map(|(_, v)| *v);
    if let (Some(k), Some(b)) = (get(s2, "k"), get(s2, "b")) {
        let _ = writeln!(
            s,
            "\n{}'s spring and inerter cancel at √(k/b)/2π = {:.2} Hz, where the device acts \
             as its damper alone; below that frequency it is a spring {:.1} times stiffer \
             than {}'s.",
            s2.short,
            (k / b).sqrt() / (2.0 * std::f64::consts::PI),
            get(s1, "k").map_or(f64::NAN, |k1| k / k1),
            s1.short,
        );
    }
    if let (Ok(e1), Ok(e2)) = (&s1.energy, &s2.energy) {
        let _ = writeln!(
            s,
            "\nThe tyre feeds {:.4} J into the gear with {} and {:.4} J with {}; the device \
             dampers take {:.4} J and {:.4} J of it.\n",
            e1.tyre_work, s1.short, e2.tyre_work, s2.short, e1.device_dampers, e2.device_dampers
        );
    }
}
