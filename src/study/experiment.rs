//! The paper's experiment on the Fokker 100 gear: α(0) = 0.1 rad, all other states 0; the
//! torsional response ψ(t) over 0 ≤ t ≤ 0.5 s and its metrics (docs/model.md, "The experiment").
//!
//! - ψ_peak = max |ψ(t)| over the window, t_ψpeak its time;
//! - t_settle: the time after which |ψ| stays within ±10 % of a reference amplitude (the
//!   paper's printed ψ*_peak = 0.015 rad by default, see [`BandReference`]);
//! - the second peak: the largest excursion of the sign opposite to the main peak, after it;
//! - Λ_max = max |Λ(t)|, Λ = ½ k_v s (φ + f_a′ η) / F_z0, the tyre-pressure ratio;
//! - v₁(t) = σ α(t), the tyre's lateral deflection.
//!
//! Every output is linear in the state, so each is a weight vector for the solver's metrics,
//! which locate peaks and band crossings by root-finding on the exact solution.

use crate::gear::model::{FixedLinear, GearModel, ModelError, Output, output};
use crate::gear::{self, GearParams, Layout};
use crate::study::paper;
use nalgebra::SVector;
use solver::SolverError;
use solver::integrate::IntegrationStatus;
use solver::metrics::{
    self, Method, PAPER_BAND_FRACTION, PAPER_INITIAL_ALPHA, PAPER_WINDOW, ResponseMetrics,
    ResponseSpec,
};

/// What the ±10 % settling band is taken around.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum BandReference {
    /// The paper's printed nominal peak of the default system, 0.015 rad.
    Paper,
    /// The default device's computed peak on the same gear parameters.
    ComputedDefault,
    /// A given amplitude in rad.
    Value(f64),
}

/// The experiment's settings; [`Experiment::default`] is the paper's.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Experiment {
    /// Window end T (s); default 0.5 s.
    pub window: f64,
    /// Initial tyre deflection angle α(0) (rad); default 0.1 rad.
    pub alpha0: f64,
    /// Band half-width as a fraction of the reference amplitude; default 0.1.
    pub band_fraction: f64,
    /// The band's reference amplitude; default [`BandReference::Paper`].
    pub band_reference: BandReference,
    /// How responses are computed; default exact propagation.
    pub method: Method,
}

impl Default for Experiment {
    fn default() -> Self {
        Experiment {
            window: PAPER_WINDOW,
            alpha0: PAPER_INITIAL_ALPHA,
            band_fraction: PAPER_BAND_FRACTION,
            band_reference: BandReference::Paper,
            method: Method::default(),
        }
    }
}

/// Why an evaluation failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ExperimentError {
    /// The model lacks a state the experiment needs (α for the initial deflection).
    #[error("the model has no state called '{0}'")]
    MissingState(&'static str),
    /// The solver rejected the problem.
    #[error("{0}")]
    Solver(#[from] SolverError),
    /// The model could not be built, set or evaluated.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// A sampled response that is not a valid time history (a non-finite sample of a
    /// diverging response, a state named `t`).
    #[error(transparent)]
    History(#[from] HistoryError),
    /// The band reference is not a positive finite amplitude.
    #[error("band reference must be a positive amplitude in rad, got {0}")]
    BadBandReference(f64),
}

/// The metrics of one response.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Metrics {
    /// ψ_peak = max |ψ| (rad).
    pub psi_peak: f64,
    /// Time of ψ_peak (s).
    pub t_psi_peak: f64,
    /// t_settle (s); `None` if |ψ| is still outside the band at the window's end.
    pub t_settle: Option<f64>,
    /// The settling band's half-width (rad).
    pub band: f64,
    /// The second peak (rad) (0 if there is none).
    pub second_peak: f64,
    /// Λ_max as a fraction (0.1753 = 17.53 %).
    pub lambda_max: f64,
    /// max |v₁| = max σ |α| (m).
    pub v1_max: f64,
    /// How the runs ended: the first of the three (ψ, Λ, v₁) that stopped early, else
    /// complete. Metrics of a partial run cover only `[0, status.stopped_at()]`.
    pub status: IntegrationStatus,
}

impl Metrics {
    /// Whether every run covered the whole window (always so for exact propagation).
    pub fn is_complete(&self) -> bool {
        self.status.is_complete()
    }
}

impl Experiment {
    /// The band's reference amplitude (rad) for gear parameters `p` (one default-device run
    /// for [`BandReference::ComputedDefault`]).
    fn band_reference(&self, p: &GearParams) -> Result<f64, ExperimentError> {
        let reference = match self.band_reference {
            BandReference::Paper => paper::PSI_PEAK_NOMINAL,
            BandReference::Value(v) => v,
            BandReference::ComputedDefault => {
                let row = paper::reported(paper::Case::Default);
                let d = GearParams {
                    k: row.k,
                    c: row.c,
                    ..*p
                };
                let fixed = Experiment {
                    band_reference: BandReference::Paper,
                    ..*self
                };
                fixed.psi(&d, Layout::Default)?.peak
            }
        };
        if !(reference.is_finite() && reference > 0.0) {
            return Err(ExperimentError::BadBandReference(reference));
        }
        Ok(reference)
    }

    /// The band's half-width (rad) for gear parameters `p`.
    pub fn band(&self, p: &GearParams) -> Result<f64, ExperimentError> {
        Ok(self.band_fraction * self.band_reference(p)?)
    }

    /// This experiment with the band reference fixed to its value on gear `p`: callers that
    /// evaluate many devices on one gear resolve it once, so that
    /// [`BandReference::ComputedDefault`] costs one run, not one per evaluation.
    pub fn resolved(&self, p: &GearParams) -> Result<Experiment, ExperimentError> {
        Ok(Experiment {
            band_reference: BandReference::Value(self.band_reference(p)?),
            ..*self
        })
    }

    /// The metrics of ψ alone on the built-in gear's `layout` preset at `p`
    /// ([`gear::preset`]; the optimisers' hot call is [`Experiment::psi_of`]).
    pub fn psi(&self, p: &GearParams, layout: Layout) -> Result<ResponseMetrics, ExperimentError> {
        self.psi_of(gear::preset(layout, p)?.as_ref())
    }

    /// Every metric of the response of the built-in gear's `layout` preset at `p`.
    pub fn evaluate(&self, p: &GearParams, layout: Layout) -> Result<Metrics, ExperimentError> {
        self.evaluate_of(gear::preset(layout, p)?.as_ref())
    }
}

/// An error building a [`TimeHistory`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum HistoryError {
    /// A signal's length differs from the time grid's.
    #[error("signal '{name}' has {found} samples but the time grid has {expected}")]
    LengthMismatch {
        /// The signal.
        name: String,
        /// Samples in the time grid.
        expected: usize,
        /// Samples in the signal.
        found: usize,
    },
    /// A time or a sample that is NaN or infinite.
    #[error("{what} at sample {index} is not finite ({value})")]
    NonFinite {
        /// `"time"` or `"signal 'name'"`.
        what: String,
        /// 0-based sample index.
        index: usize,
        /// The offending value.
        value: f64,
    },
    /// The time grid decreases somewhere.
    #[error("time decreases at sample {index} ({previous} s then {value} s)")]
    TimeDecreasing {
        /// 0-based index of the later sample.
        index: usize,
        /// The earlier time.
        previous: f64,
        /// The later, smaller time.
        value: f64,
    },
    /// Two signals with the same name.
    #[error("signal '{name}' is given twice")]
    DuplicateName {
        /// The name.
        name: String,
    },
    /// A signal with an empty name, or one named `t` (the time column).
    #[error("signal name '{name}' is not allowed (empty, or 't', the time column)")]
    BadName {
        /// The name.
        name: String,
    },
}

/// Signals sampled on one time grid (t in seconds), each with a name (a state, a CSV column, a
/// legend entry): the one time-history type, produced here ([`Experiment::time_history_of`]
/// gives one signal per state, in the model's state order) and consumed by the report (CSV,
/// figures). Every value is finite and time never decreases: checked when the data go in.
#[derive(Debug, Clone, PartialEq)]
pub struct TimeHistory {
    t: Vec<f64>,
    signals: Vec<(String, Vec<f64>)>,
}

impl TimeHistory {
    /// A history with the time grid `t` (seconds) and no signals yet.
    pub fn new(t: Vec<f64>) -> Result<Self, HistoryError> {
        check_finite("time", &t)?;
        if let Some(i) = t.windows(2).position(|w| w[1] < w[0]) {
            return Err(HistoryError::TimeDecreasing {
                index: i + 1,
                previous: t[i],
                value: t[i + 1],
            });
        }
        Ok(TimeHistory {
            t,
            signals: Vec::new(),
        })
    }

    /// Adds a signal sampled on the time grid.
    pub fn push(&mut self, name: impl Into<String>, values: Vec<f64>) -> Result<(), HistoryError> {
        let name = name.into();
        if name.is_empty() || name == "t" {
            return Err(HistoryError::BadName { name });
        }
        if self.signals.iter().any(|(n, _)| *n == name) {
            return Err(HistoryError::DuplicateName { name });
        }
        if values.len() != self.t.len() {
            return Err(HistoryError::LengthMismatch {
                name,
                expected: self.t.len(),
                found: values.len(),
            });
        }
        check_finite(&format!("signal '{name}'"), &values)?;
        self.signals.push((name, values));
        Ok(())
    }

    /// [`push`](Self::push) for chaining.
    pub fn with(mut self, name: impl Into<String>, values: Vec<f64>) -> Result<Self, HistoryError> {
        self.push(name, values)?;
        Ok(self)
    }

    /// The time grid, seconds.
    pub fn t(&self) -> &[f64] {
        &self.t
    }

    /// The signals, `(name, samples)`, in the order they were added.
    pub fn signals(&self) -> &[(String, Vec<f64>)] {
        &self.signals
    }

    /// The signals' names, in order.
    pub fn names(&self) -> Vec<&str> {
        self.signals.iter().map(|(n, _)| n.as_str()).collect()
    }

    /// The samples of the signal called `name`, if any.
    pub fn signal(&self, name: &str) -> Option<&[f64]> {
        self.signals
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, v)| v.as_slice())
    }

    /// Every signal's value at sample `i`, in signal order (for a history of every state: the
    /// state vector at `t[i]`); `None` past the end.
    pub fn sample(&self, i: usize) -> Option<Vec<f64>> {
        (i < self.t.len()).then(|| self.signals.iter().map(|(_, v)| v[i]).collect())
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// Whether there are no samples.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }
}

fn check_finite(what: &str, values: &[f64]) -> Result<(), HistoryError> {
    match values.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(HistoryError::NonFinite {
            what: what.to_string(),
            index,
            value: values[index],
        }),
        None => Ok(()),
    }
}

impl Experiment {
    /// The response of the built-in gear's `layout` preset at `p`, sampled at `samples`
    /// times over the window (see [`Experiment::time_history_of`]).
    pub fn time_history(
        &self,
        p: &GearParams,
        layout: Layout,
        samples: usize,
    ) -> Result<TimeHistory, ExperimentError> {
        self.time_history_of(gear::preset(layout, p)?.as_ref(), samples)
    }
}

/// The experiment on any [`GearModel`]: the state matrix is fetched once per call and the
/// solver runs on static sizes (one dispatch on the state count).
impl Experiment {
    /// The band's half-width (rad) for `model` (its gear values, for
    /// [`BandReference::ComputedDefault`]).
    pub fn band_of(&self, model: &dyn GearModel) -> Result<f64, ExperimentError> {
        self.band(&gear_values(model))
    }

    /// The metrics of ψ alone (the optimisers' hot call).
    pub fn psi_of(&self, model: &dyn GearModel) -> Result<ResponseMetrics, ExperimentError> {
        let band = self.band_of(model)?;
        let psi = output(model, "psi")?;
        Ok(self.run_outputs(model, &[psi], band)?.remove(0))
    }

    /// Every metric of the response of `model` (ψ, Λ and v₁); a model without Λ or v₁ is
    /// an error naming the output (see [`Experiment::evaluate_defined`] for such models).
    pub fn evaluate_of(&self, model: &dyn GearModel) -> Result<Metrics, ExperimentError> {
        match self.evaluate_defined(model)? {
            (m, Some(_), Some(_)) => Ok(m),
            (_, None, _) => Err(ModelError::NoOutput("lambda").into()),
            (_, _, None) => Err(ModelError::NoOutput("v1").into()),
        }
    }

    /// The metrics of every output `model` defines: ψ's always, Λ_max and v₁_max where the
    /// model has those outputs (`None` otherwise).
    pub fn evaluate_defined(
        &self,
        model: &dyn GearModel,
    ) -> Result<(Metrics, Option<f64>, Option<f64>), ExperimentError> {
        let band = self.band_of(model)?;
        let outs = model.outputs();
        let psi = output(model, "psi")?;
        let lambda = outs.iter().find(|o| o.name == "lambda").cloned();
        let v1 = outs.iter().find(|o| o.name == "v1").cloned();
        let mut run: Vec<Output> = vec![psi];
        run.extend(lambda.iter().cloned());
        run.extend(v1.iter().cloned());
        let r = self.run_outputs(model, &run, band)?;
        let lambda_max = lambda.as_ref().map(|_| r[1].peak);
        let v1_max = v1.as_ref().map(|_| r[run.len() - 1].peak);
        Ok((
            Metrics {
                psi_peak: r[0].peak,
                t_psi_peak: r[0].peak_time,
                t_settle: r[0].settling_time(),
                band,
                second_peak: r[0].second_peak,
                lambda_max: lambda_max.unwrap_or(f64::NAN),
                v1_max: v1_max.unwrap_or(f64::NAN),
                status: r
                    .iter()
                    .map(|m| m.status)
                    .find(|s| !s.is_complete())
                    .unwrap_or(IntegrationStatus::Completed),
            },
            lambda_max,
            v1_max,
        ))
    }

    /// The response of `model` sampled at `samples` times over the window (exact propagation).
    pub fn time_history_of(
        &self,
        model: &dyn GearModel,
        samples: usize,
    ) -> Result<TimeHistory, ExperimentError> {
        let names = model.state_names();
        let x0 = self.initial_of(model)?;
        crate::with_state_count!(model.state_count(), N => {
            use solver::DenseOutput;
            let lin = FixedLinear::<N>::of(model)?;
            let traj = solver::propagate_exact(
                &lin.a,
                &SVector::<f64, N>::from_column_slice(&x0),
                self.window,
                &solver::ExactSettings::default(),
            )?;
            let rows = traj.sample_uniform(samples);
            let mut h = TimeHistory::new(rows.iter().map(|(t, _)| *t).collect())?;
            for (j, name) in names.iter().enumerate() {
                h.push(name.as_str(), rows.iter().map(|(_, x)| x[j]).collect())?;
            }
            Ok(h)
        })
    }

    /// The paper's initial state: α(0) = `alpha0`, every other state 0; or the model's own,
    /// for a model whose file gives it ([`GearModel::initial_state_is_given`]).
    pub(crate) fn initial_of(&self, model: &dyn GearModel) -> Result<Vec<f64>, ExperimentError> {
        if model.initial_state_is_given() {
            return Ok(model.initial_state());
        }
        let names = model.state_names();
        let alpha = names
            .iter()
            .position(|n| n == "alpha")
            .ok_or(ExperimentError::MissingState("alpha"))?;
        let mut x0 = vec![0.0; names.len()];
        x0[alpha] = self.alpha0;
        Ok(x0)
    }

    fn run_outputs(
        &self,
        model: &dyn GearModel,
        outputs: &[Output],
        band: f64,
    ) -> Result<Vec<ResponseMetrics>, ExperimentError> {
        let x0 = self.initial_of(model)?;
        crate::with_state_count!(model.state_count(), N => {
            let lin = FixedLinear::<N>::of(model)?;
            let x0 = SVector::<f64, N>::from_column_slice(&x0);
            outputs
                .iter()
                .map(|o| {
                    let spec = ResponseSpec {
                        x0,
                        output: SVector::<f64, N>::from_column_slice(&o.weights),
                        window: self.window,
                        band,
                    };
                    Ok(metrics::evaluate_response(&lin, &spec, &self.method)?)
                })
                .collect()
        })
    }
}

/// The gear values of `model` as [`GearParams`] (names it lacks keep their defaults): what
/// the computed band reference needs.
pub fn gear_values(model: &dyn GearModel) -> GearParams {
    let mut p = GearParams::default();
    for name in GearParams::NAMES {
        if let Some(v) = model.get(name) {
            p.set(name, v);
        }
    }
    p
}
