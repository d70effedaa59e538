//! ψ(t) by modal decomposition and each mode's share of it (see [`super`]).

use super::ExplainError;
use crate::gear::model::{FixedLinear, GearModel, output};
use crate::study::experiment::Experiment;
use nalgebra::{Complex, SVector};
use serde::Serialize;
use solver::ModalDecomposition;

/// Largest condition number κ₁(V) of the eigenvector matrix accepted (the solver's default):
/// the modal sum then loses at most ~1e-11 of the amplitudes to round-off.
pub const MAX_CONDITION: f64 = 1e5;

/// Samples of the window for the L² shares (Simpson's rule; odd).
pub const SHARE_SAMPLES: usize = 4001;

/// One mode's part in ψ(t).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ModeShare {
    /// The eigenvalue λ (1/s), the member with Im λ ≥ 0 of a pair: [re, im].
    pub eigenvalue: [f64; 2],
    /// Damped frequency |Im λ| / 2π (Hz).
    pub frequency_hz: f64,
    /// Damping ratio −Re λ / |λ|.
    pub damping_ratio: f64,
    /// The residue rₖ: [re, im].
    pub residue: [f64; 2],
    /// 1 for a real eigenvalue, 2 for a pair.
    pub weight: f64,
    /// Its term at the peak time over ψ there.
    pub peak_share: f64,
    /// Its L² norm over the window over the sum of the modes' L² norms.
    pub l2_share: f64,
}

impl ModeShare {
    /// The mode's term of ψ at time t.
    pub fn at(&self, t: f64) -> f64 {
        let l = Complex::new(self.eigenvalue[0], self.eigenvalue[1]);
        let r = Complex::new(self.residue[0], self.residue[1]);
        self.weight * (r * (l * t).exp()).re
    }
}

/// ψ(t) taken apart by mode.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModalBreakdown {
    /// ψ_peak by exact propagation (rad).
    pub psi_peak: f64,
    /// Its time (s).
    pub t_peak: f64,
    /// ψ at the peak, signed (rad).
    pub psi_at_peak: f64,
    /// The modes, largest share of ψ_peak (in magnitude) first.
    pub modes: Vec<ModeShare>,
}

impl ModalBreakdown {
    /// Σₖ of the modes' terms at t: ψ(t) by the modal sum.
    pub fn psi_at(&self, t: f64) -> f64 {
        self.modes.iter().map(|m| m.at(t)).sum()
    }

    /// The mode contributing most to ψ_peak.
    pub fn dominant(&self) -> Option<&ModeShare> {
        self.modes.first()
    }
}

/// The modal breakdown of ψ for `model` under `experiment` (its α(0), its window).
pub fn breakdown(
    model: &dyn GearModel,
    experiment: &Experiment,
) -> Result<ModalBreakdown, ExplainError> {
    let metrics = experiment.psi_of(model)?;
    let psi = output(model, "psi")?;
    let names = model.state_names();
    let alpha = names
        .iter()
        .position(|n| n == "alpha")
        .ok_or_else(|| ExplainError::Missing {
            device: model.name(),
            name: "alpha".into(),
        })?;
    let terms: Vec<(Complex<f64>, Complex<f64>, f64)> = crate::with_state_count!(model.state_count(), N => {
        let a = FixedLinear::<N>::of(model)?.a;
        let dec = ModalDecomposition::new(&a, MAX_CONDITION)
            .map_err(|e| ExplainError::NoModes { device: model.name(), why: e.to_string() })?
            .map_err(|why| ExplainError::NoModes { device: model.name(), why: format!("{why:?}") })?;
        let mut x0 = SVector::<f64, N>::zeros();
        x0[alpha] = experiment.alpha0;
        let c = SVector::<f64, N>::from_column_slice(&psi.weights);
        Ok::<_, ExplainError>(dec.output_terms(&x0, &c))
    })?;
    let t_peak = metrics.peak_time;
    let mut modes: Vec<ModeShare> = terms
        .iter()
        .map(|&(r, l, w)| ModeShare {
            eigenvalue: [l.re, l.im],
            frequency_hz: l.im.abs() / (2.0 * std::f64::consts::PI),
            damping_ratio: if l.norm() > 0.0 {
                -l.re / l.norm()
            } else {
                0.0
            },
            residue: [r.re, r.im],
            weight: w,
            peak_share: 0.0,
            l2_share: 0.0,
        })
        .collect();
    let psi_at_peak = metrics.peak_value;
    for m in &mut modes {
        m.peak_share = m.at(t_peak) / psi_at_peak;
    }
    // L² norms by Simpson's rule on SHARE_SAMPLES points.
    let n = SHARE_SAMPLES - 1;
    let h = experiment.window / n as f64;
    let norms: Vec<f64> = modes
        .iter()
        .map(|m| {
            let s: f64 = (0..=n)
                .map(|i| {
                    let w = if i == 0 || i == n {
                        1.0
                    } else if i % 2 == 1 {
                        4.0
                    } else {
                        2.0
                    };
                    w * m.at(i as f64 * h).powi(2)
                })
                .sum();
            (s * h / 3.0).sqrt()
        })
        .collect();
    let total: f64 = norms.iter().sum();
    for (m, n) in modes.iter_mut().zip(&norms) {
        m.l2_share = n / total;
    }
    modes.sort_by(|a, b| b.peak_share.abs().total_cmp(&a.peak_share.abs()));
    Ok(ModalBreakdown {
        psi_peak: metrics.peak,
        t_peak,
        psi_at_peak,
        modes,
    })
}
