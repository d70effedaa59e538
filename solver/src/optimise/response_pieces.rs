//! The pieces of a response-shaping problem for [`minimax_refine`](super::minimax_refine()):
//! minimise the peak |y| of y = c·e^{A(p)t}x₀ over [0, T] subject to a settling limit and a
//! second-peak bound, with exact gradients.
//!
//! ## Pieces
//! At a parameter point p, with the extrema tᵢ of y located by the modal evaluator:
//! - objective: |y(0)|, |y(tᵢ)| at every extremum, |y(T)|;
//! - settling limit t_settle,max = t_m (if given, t_m < T): (|y| − b)/b ≤ 0 at t_m, at every
//!   extremum after t_m and at T, which is t_settle ≤ t_m for the last-crossing definition
//!   of [`crate::metrics`] (|y| ≤ b at every extremum after t_m and at both ends of (t_m, T]);
//! - second-peak bound B (if given): (|y(tᵢ)| − B)/B ≤ 0 at every extremum after the main peak
//!   whose sign is opposite to it.
//!
//! Each piece is ±y(t) at a time t; its gradient is ±∂y(t)/∂p at fixed t from
//! [`ModalDecomposition::output_sensitivities`] with ∂A/∂p from the caller. At an extremum
//! y′(tᵢ) = 0, so this is also the total derivative of y(tᵢ(p); p) (envelope theorem); t = 0,
//! t_m and T are fixed. The constraints are divided by b and B so that their tolerance is
//! relative.
//!
//! Where A is defective or nearly so (no usable eigenvector matrix) there is no exact gradient
//! on this path: the evaluation fails with [`PieceError::NoDerivative`], which the refinement
//! reports as a failed start or a rejected trial point.

use nalgebra::SMatrix;

use super::minimax::{MinimaxProblem, Piece, PieceError, PieceKind, PieceRole};
use crate::error::SolverError;
use crate::metrics::ResponseSpec;
use crate::modal::{ModalDecomposition, ModalSettings};

/// The state matrix A(p) and its derivatives ∂A/∂pⱼ, one per parameter.
pub type MatrixAndDerivatives<const N: usize> = (SMatrix<f64, N, N>, Vec<SMatrix<f64, N, N>>);

/// A response-shaping minimax problem (module docs). `matrices(p)` returns A(p) and ∂A/∂pⱼ,
/// or an error convertible to [`PieceError`] (a [`SolverError`], or [`PieceError::Model`] from
/// a model that rejects the point).
#[derive(Debug, Clone)]
pub struct ResponseMinimax<const N: usize, F> {
    /// Initial state, output weights, window T and band b.
    pub spec: ResponseSpec<N>,
    /// t_settle,max, s (None: no settling limit).
    pub settling_limit: Option<f64>,
    /// The second-peak bound B (None: no bound).
    pub second_peak_max: Option<f64>,
    /// Modal settings (the condition limit decides where exact gradients are available).
    pub modal: ModalSettings,
    /// p ↦ (A(p), [∂A/∂pⱼ]).
    pub matrices: F,
}

impl<const N: usize, F, E> ResponseMinimax<N, F>
where
    F: FnMut(&[f64]) -> Result<MatrixAndDerivatives<N>, E>,
    E: Into<PieceError>,
{
    /// A problem with no settling limit or second-peak bound and default modal settings.
    pub fn new(spec: ResponseSpec<N>, matrices: F) -> Self {
        Self {
            spec,
            settling_limit: None,
            second_peak_max: None,
            modal: ModalSettings::default(),
            matrices,
        }
    }
}

impl<const N: usize, F, E> MinimaxProblem for ResponseMinimax<N, F>
where
    F: FnMut(&[f64]) -> Result<MatrixAndDerivatives<N>, E>,
    E: Into<PieceError>,
{
    fn evaluate(&mut self, x: &[f64], pieces: &mut Vec<Piece>) -> Result<(), PieceError> {
        pieces.clear();
        let (a, da) = (self.matrices)(x).map_err(Into::into)?;
        if da.len() != x.len() {
            return Err(SolverError::InvalidSetting {
                name: "number of state-matrix derivatives",
                value: da.len() as f64,
                reason: "must equal the number of parameters",
            }
            .into());
        }
        let spec = &self.spec;
        let dec = ModalDecomposition::new(&a, self.modal.max_condition)?
            .map_err(PieceError::NoDerivative)?;
        self.modal.validate()?;
        let analysis = dec.analyse(&a, spec, self.modal.max_step_norm)?;
        let m = &analysis.metrics;
        let window = spec.window;
        let y0 = spec.output.dot(&spec.x0);

        // (role, kind, time, y(t), offset, divisor): piece value = (|y| − offset)/divisor.
        let mut raw: Vec<(PieceRole, PieceKind, f64, f64, f64, f64)> = Vec::new();
        let obj = PieceRole::Objective;
        raw.push((obj, PieceKind::Start, 0.0, y0, 0.0, 1.0));
        for e in &analysis.extrema {
            raw.push((obj, PieceKind::Extremum, e.t, e.value, 0.0, 1.0));
        }
        raw.push((obj, PieceKind::WindowEnd, window, m.final_value, 0.0, 1.0));
        if let Some(tm) = self.settling_limit.filter(|&t| t < window) {
            let b = spec.band.max(f64::MIN_POSITIVE);
            let con = PieceRole::Constraint;
            let ym = dec.output_at(&spec.x0, &spec.output, tm);
            raw.push((con, PieceKind::SettlingLimit, tm, ym, b, b));
            for e in analysis.extrema.iter().filter(|e| e.t > tm) {
                raw.push((con, PieceKind::SettlingExtremum, e.t, e.value, b, b));
            }
            raw.push((
                con,
                PieceKind::SettlingWindowEnd,
                window,
                m.final_value,
                b,
                b,
            ));
        }
        if let Some(bound) = self.second_peak_max {
            let bound = bound.max(f64::MIN_POSITIVE);
            let after = analysis
                .extrema
                .iter()
                .filter(|e| e.t > m.peak_time && e.value * m.peak_value < 0.0);
            for e in after {
                raw.push((
                    PieceRole::Constraint,
                    PieceKind::SecondPeak,
                    e.t,
                    e.value,
                    bound,
                    bound,
                ));
            }
        }

        let times: Vec<f64> = raw.iter().map(|r| r.2).collect();
        let mut sens = vec![vec![0.0; times.len()]; x.len()];
        for (j, daj) in da.iter().enumerate() {
            dec.output_sensitivities(&spec.x0, &spec.output, daj, &times, &mut sens[j]);
        }
        for (i, &(role, kind, t, y, offset, divisor)) in raw.iter().enumerate() {
            let sign = if y < 0.0 { -1.0 } else { 1.0 };
            pieces.push(Piece {
                role,
                kind,
                branch: sign as i8,
                index: 0,
                time: Some(t),
                value: (y.abs() - offset) / divisor,
                gradient: (0..x.len()).map(|j| sign * sens[j][i] / divisor).collect(),
            });
        }
        Ok(())
    }
}
