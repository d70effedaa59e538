//! Where the energy goes along the exact response (see [`super`]): the work of the tyre
//! forces, the energy each damper dissipates, and the balance E(T) − E(0) = W_tyre − D.
//!
//! The device's dampers are taken to act on ε̇ (the device between ε and the ground), which
//! holds when every damper is an element of the device's top-level parallel combination (S1,
//! S2 and any `a | b | ...` of single elements); other devices are refused by name.

use super::ExplainError;
use super::admittance::eval;
use crate::gear::model::GearModel;
use crate::study::experiment::Experiment;
use model_spec::network::Device;
use serde::Serialize;

/// Samples of the window for the quadrature (odd, for Simpson's rule): 2.5e-5 s apart over
/// 0.5 s, so the fastest gear mode (about 150 1/s) turns by 0.004 rad per step and the
/// rule's error, O((ω h)⁴), is below 1e-9 of the integrals.
pub const SAMPLES: usize = 20_001;

/// The energy budget of one response (J).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct EnergyBudget {
    /// Dissipated by the device's dampers.
    pub device_dampers: f64,
    /// Dissipated by the torsional-yaw damping c_ψ.
    pub c_psi: f64,
    /// Dissipated by the torsional-roll damping c_φ.
    pub c_phi: f64,
    /// Dissipated by the lateral mode's damping 2 m_f ζ_n τ₁.
    pub lateral_mode: f64,
    /// Work done on the gear by the tyre forces.
    pub tyre_work: f64,
    /// Stored energy T + V at t = 0.
    pub stored_initial: f64,
    /// Stored energy T + V at the window's end.
    pub stored_final: f64,
    /// E(T) − E(0) − (W_tyre − D): zero up to quadrature error.
    pub residual: f64,
}

impl EnergyBudget {
    /// Everything dissipated.
    pub fn dissipated(&self) -> f64 {
        self.device_dampers + self.c_psi + self.c_phi + self.lateral_mode
    }
}

/// The spring, damper and inerter coefficients acting on ε̇ (summed), or `None` if `device`
/// is not a parallel combination of single elements.
pub fn parallel_coefficients(
    device: &Device,
    value: &dyn Fn(&str) -> Option<f64>,
) -> Option<[f64; 3]> {
    let items: Vec<&Device> = match device {
        Device::Parallel(v) => v.iter().collect(),
        d => vec![d],
    };
    let mut kcb = [0.0; 3];
    for d in items {
        match d {
            Device::Spring(e) => kcb[0] += eval(e, value),
            Device::Damper(e) => kcb[1] += eval(e, value),
            Device::Inerter(e) => kcb[2] += eval(e, value),
            _ => return None,
        }
    }
    Some(kcb)
}

/// Simpson's rule over equally spaced samples `y` (odd count) with spacing `h`.
fn simpson(y: &[f64], h: f64) -> f64 {
    let n = y.len() - 1;
    let s: f64 = y
        .iter()
        .enumerate()
        .map(|(i, v)| {
            let w = if i == 0 || i == n {
                1.0
            } else if i % 2 == 1 {
                4.0
            } else {
                2.0
            };
            w * v
        })
        .sum();
    s * h / 3.0
}

/// The energy budget of `model`'s response with `device` between ε and the ground.
pub fn budget(
    model: &dyn GearModel,
    device: &Device,
    experiment: &Experiment,
) -> Result<EnergyBudget, ExplainError> {
    let missing = |name: &str| ExplainError::Missing {
        device: model.name(),
        name: name.to_string(),
    };
    let p = |name: &str| model.get(name).ok_or_else(|| missing(name));
    let value = |n: &str| model.get(n);
    let [k, c, b] = parallel_coefficients(device, &value)
        .ok_or_else(|| missing("a device whose dampers all act on ε (a parallel combination)"))?;
    let (i_psi, m1, e, f_a, f_a1, i_phi, m_f) = (
        p("I_psi_tot")?,
        p("m1")?,
        p("e")?,
        p("f_a")?,
        p("f_a1")?,
        p("I_phi")?,
        p("m_f")?,
    );
    let (k_phi, k_v, s, tau1, zeta, k_psi) = (
        p("k_phi")?,
        p("k_v")?,
        p("s")?,
        p("tau1")?,
        p("zeta_n")?,
        p("k_psi")?,
    );
    let (c_psi, c_phi, c_fa, c_ma, r) = (p("c_psi")?, p("c_phi")?, p("C_Fa")?, p("C_Ma")?, p("r")?);
    let h = experiment.time_history_of(model, SAMPLES)?;
    let names = h.names();
    let at = |n: &str| names.iter().position(|x| *x == n).ok_or_else(|| missing(n));
    let (psi, eta, phi, eps, alpha) =
        (at("psi")?, at("eta")?, at("phi")?, at("eps")?, at("alpha")?);
    let (d_psi, d_eta, d_phi) = (at("d_psi")?, at("d_eta")?, at("d_phi")?);
    let d_eps = names.iter().position(|x| *x == "d_eps");
    let a = model.state_matrix()?;
    let n = names.len();
    // ε̇: its own state when the inerter makes ε second order, else row ε of A x.
    let eps_rate = |x: &[f64]| match d_eps {
        Some(i) => x[i],
        None => (0..n).map(|j| a[(eps, j)] * x[j]).sum(),
    };
    let stored = |x: &[f64]| {
        let (dp, de, dh, dv) = (x[d_psi], x[d_eta], x[d_phi], eps_rate(x));
        let t = 0.5 * i_psi * dp * dp
            + m1 * e * f_a * dp * de
            + 0.5 * i_phi * (dh + f_a1 * de).powi(2)
            + 0.5 * m_f * de * de
            + 0.5 * b * dv * dv;
        let strut = 0.5 * s * (f_a1 * x[eta] + x[phi]);
        let v = 0.5 * k_phi * x[phi].powi(2)
            + k_v * strut * strut
            + 0.5 * m_f * tau1 * tau1 * x[eta].powi(2)
            + 0.5 * k_psi * (x[psi] - x[eps]).powi(2)
            + 0.5 * k * x[eps].powi(2);
        t + v
    };
    let mut series = [Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new()];
    let states: Vec<Vec<f64>> = (0..h.len()).filter_map(|i| h.sample(i)).collect();
    for x in &states {
        let (dp, de, dh, dv) = (x[d_psi], x[d_eta], x[d_phi], eps_rate(x));
        series[0].push(c * dv * dv);
        series[1].push(c_psi * dp * dp);
        series[2].push(c_phi * dh * dh);
        series[3].push(2.0 * m_f * zeta * tau1 * de * de);
        let yc = (f_a + r * f_a1) * de + r * dh + e * dp;
        series[4].push(-2.0 * x[alpha] * (c_fa * yc + c_ma * dp));
    }
    let dt = h.t()[1] - h.t()[0];
    let [device_dampers, c_psi_d, c_phi_d, lateral, tyre] = series.map(|y| simpson(&y, dt));
    let first = states.first().map(|x| stored(x)).unwrap_or(0.0);
    let last = states.last().map(|x| stored(x)).unwrap_or(0.0);
    let dissipated = device_dampers + c_psi_d + c_phi_d + lateral;
    Ok(EnergyBudget {
        device_dampers,
        c_psi: c_psi_d,
        c_phi: c_phi_d,
        lateral_mode: lateral,
        tyre_work: tyre,
        stored_initial: first,
        stored_final: last,
        residual: (last - first) - (tyre - dissipated),
    })
}
