//! One abstraction for a gear model, whatever made it: [`GearModel`].
//!
//! A model is a linear system x′ = A(p) x with named parameters p and named states. The study
//! needs of it only: its parameters by name (get, set with validation), its state names, its
//! state matrix at the current parameters, its initial state and the outputs it defines as
//! weight vectors over the states (y = wᵀ x): ψ, the tyre-pressure ratio
//! Λ = ½ k_v s (φ + f_a′ η) / F_z0 and the tyre deflection v₁ = σ α, each where the model has
//! the states and parameters it needs.
//!
//! The trait is object-safe so that compile-time models ([`Compiled`], from `model!`) and
//! run-time models ([`crate::gear::runtime::RuntimeGear`]) sit behind one `Box<dyn GearModel>`.
//! The hot path stays on static sizes: callers fetch A once per parameter set and dispatch
//! once on the state count with [`with_state_count!`](crate::with_state_count), running the
//! solver's `SMatrix` code on a [`FixedLinear`].
//!
//! New capabilities are added as provided methods, so existing implementations keep
//! compiling: ∂A/∂p ([`GearModel::state_matrix_derivative_into`], exact, derived symbolically
//! by `model!` for compiled models and from the run-time derivation otherwise) is one.

use model_spec::runtime::{ParamError, suggest};
use nalgebra::{DMatrix, SMatrix, SVector};
use solver::{LinearModel, OdeModel};
use std::fmt;

/// The largest state count the static-size dispatch covers.
pub const MAX_STATES: usize = 16;

/// Why a model could not be built, set or evaluated.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ModelError {
    /// A parameter value was rejected (unknown name, not finite, not positive).
    #[error(transparent)]
    Param(#[from] ParamError),
    /// The state matrix does not exist at these parameters (a singular block).
    #[error("the state matrix of {model} cannot be formed at these parameters: {why}")]
    StateMatrix {
        /// The model's name.
        model: String,
        /// What failed.
        why: String,
    },
    /// An element's value is outside its element's domain at these parameters
    /// (`model_spec::domain`).
    #[error("{at}: {what} value {value:e} is outside its domain: a {what} must be {domain}")]
    OutOfDomain {
        /// Where the element is written (a device's column, a spec file's line:col).
        at: String,
        /// The element or field (`spring`, `modal mass`, ...).
        what: &'static str,
        /// Its value at these parameters.
        value: f64,
        /// Its domain.
        domain: model_spec::domain::Domain,
    },
    /// More states than the static-size dispatch covers.
    #[error("the model has {0} states; at most {MAX_STATES} are supported")]
    TooManyStates(usize),
    /// An output the study needs is not defined by this model.
    #[error("the model defines no output '{0}' (it lacks the states or parameters it needs)")]
    NoOutput(&'static str),
    /// The model gives no exact ∂A/∂p for this parameter (not one of its parameters, or a
    /// model without symbolic derivatives).
    #[error("{model} gives no exact state-matrix derivative for parameter '{param}'")]
    NoDerivative {
        /// The model's name.
        model: String,
        /// The parameter.
        param: String,
    },
}

/// A linear output y = Σ wᵢ xᵢ.
#[derive(Debug, Clone, PartialEq)]
pub struct Output {
    /// Its name: `psi`, `lambda` or `v1`.
    pub name: &'static str,
    /// One weight per state, in state order.
    pub weights: Vec<f64>,
}

/// A linear gear model with named parameters and states.
pub trait GearModel: fmt::Debug {
    /// What the model is, for messages (e.g. `Fokker100S1` or the device expression).
    fn name(&self) -> String;
    /// The settable parameter names, in declaration order.
    fn param_names(&self) -> Vec<String>;
    /// The value of parameter `name`, if the model has it.
    fn get(&self, name: &str) -> Option<f64>;
    /// Sets parameter `name` to `value`. The error names the parameter: unknown (with the
    /// names it could be), not finite, or not positive where the spec requires it.
    fn set(&mut self, name: &str, value: f64) -> Result<(), ModelError>;
    /// The state names, in state-vector order.
    fn state_names(&self) -> Vec<String>;
    /// The state matrix A at the current parameters, row-major into `a` (n × n).
    fn state_matrix_into(&self, a: &mut [f64]) -> Result<(), ModelError>;
    /// The spec's initial state.
    fn initial_state(&self) -> Vec<f64>;
    /// A boxed copy (for sweeps that vary one parameter of a copy).
    fn boxed_clone(&self) -> Box<dyn GearModel>;

    /// True if the study must start from [`GearModel::initial_state`] (a spec file's
    /// `initial` block) rather than its own α(0).
    fn initial_state_is_given(&self) -> bool {
        false
    }

    /// The run-time derivation the model evaluates, if it has one (models derived at run
    /// time do; generated ones carry no symbolic form). Lets a study read the derivation's
    /// coordinates behind the states (e.g. the energy budget of `shimmy explain`).
    fn derivation(&self) -> Option<&model_spec::Reduced> {
        None
    }

    /// The number of states.
    fn state_count(&self) -> usize {
        self.state_names().len()
    }

    /// The state matrix A as a dynamic matrix.
    fn state_matrix(&self) -> Result<DMatrix<f64>, ModelError> {
        let n = self.state_count();
        let mut a = vec![0.0; n * n];
        self.state_matrix_into(&mut a)?;
        Ok(DMatrix::from_row_slice(n, n, &a))
    }

    /// The outputs this model defines (ψ, Λ and v₁, each where its states and parameters
    /// exist).
    fn outputs(&self) -> Vec<Output> {
        fokker_outputs(self)
    }

    /// ∂A/∂p for parameter `name` at the current parameters, row-major into `out` (n × n),
    /// exact (from the symbolic A). The default: [`ModelError::NoDerivative`].
    fn state_matrix_derivative_into(&self, name: &str, out: &mut [f64]) -> Result<(), ModelError> {
        let _ = out;
        Err(ModelError::NoDerivative {
            model: self.name(),
            param: name.to_string(),
        })
    }

    /// Sets several parameters; the first failure is returned.
    fn set_all(&mut self, values: &[(String, f64)]) -> Result<(), ModelError> {
        for (name, value) in values {
            self.set(name, *value)?;
        }
        Ok(())
    }
}

impl Clone for Box<dyn GearModel> {
    fn clone(&self) -> Self {
        self.boxed_clone()
    }
}

/// The output called `name` of `model`.
pub fn output(model: &dyn GearModel, name: &'static str) -> Result<Output, ModelError> {
    model
        .outputs()
        .into_iter()
        .find(|o| o.name == name)
        .ok_or(ModelError::NoOutput(name))
}

/// ψ, Λ and v₁ for any model with the Fokker gear's state and parameter names.
pub(crate) fn fokker_outputs<M: GearModel + ?Sized>(m: &M) -> Vec<Output> {
    let names = m.state_names();
    let n = names.len();
    let at = |s: &str| names.iter().position(|x| x == s);
    let mut outs = Vec::new();
    if let Some(i) = at("psi") {
        let mut w = vec![0.0; n];
        w[i] = 1.0;
        outs.push(Output {
            name: "psi",
            weights: w,
        });
    }
    if let (Some(phi), Some(eta), Some(k_v), Some(s), Some(f_z0), Some(f_a1)) = (
        at("phi"),
        at("eta"),
        m.get("k_v"),
        m.get("s"),
        m.get("F_z0"),
        m.get("f_a1"),
    ) {
        let g = 0.5 * k_v * s / f_z0;
        let mut w = vec![0.0; n];
        w[phi] += g;
        w[eta] += g * f_a1;
        outs.push(Output {
            name: "lambda",
            weights: w,
        });
    }
    if let (Some(alpha), Some(sigma)) = (at("alpha"), m.get("sigma")) {
        let mut w = vec![0.0; n];
        w[alpha] = sigma;
        outs.push(Output {
            name: "v1",
            weights: w,
        });
    }
    outs
}

/// A linear model given by its state matrix: the static-size carrier the solver runs on.
#[derive(Debug, Clone, PartialEq)]
pub struct FixedLinear<const N: usize> {
    /// The state matrix.
    pub a: SMatrix<f64, N, N>,
}

impl<const N: usize> FixedLinear<N> {
    /// From a row-major slice of N² entries.
    pub fn from_row_slice(a: &[f64]) -> Self {
        FixedLinear {
            a: SMatrix::from_row_slice(a),
        }
    }

    /// The state matrix of `model`, fetched once.
    pub fn of(model: &dyn GearModel) -> Result<Self, ModelError> {
        let mut a = vec![0.0; N * N];
        model.state_matrix_into(&mut a)?;
        Ok(Self::from_row_slice(&a))
    }
}

impl<const N: usize> OdeModel<N> for FixedLinear<N> {
    fn rhs(&self, _t: f64, x: &SVector<f64, N>, dx: &mut SVector<f64, N>) {
        self.a.mul_to(x, dx);
    }

    fn jacobian(&self, _t: f64, _x: &SVector<f64, N>) -> SMatrix<f64, N, N> {
        self.a
    }
}

impl<const N: usize> LinearModel<N> for FixedLinear<N> {
    fn state_matrix(&self) -> SMatrix<f64, N, N> {
        self.a
    }
}

/// Runs `$body` with the const `$N` equal to the run-time state count `$n` (1..=16), or
/// evaluates to `Err(ModelError::TooManyStates(n))`; `$body` must be a `Result` whose error
/// converts from [`ModelError`].
#[macro_export]
macro_rules! with_state_count {
    ($n:expr, $N:ident => $body:expr) => {
        $crate::with_state_count!(@arms $n, $N, $body,
            1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16)
    };
    (@arms $n:expr, $N:ident, $body:expr, $($k:literal)*) => {
        match $n {
            $($k => {
                const $N: usize = $k;
                $body
            })*
            other => Err($crate::gear::model::ModelError::TooManyStates(other).into()),
        }
    };
}

/// A model generated by `model!`: what [`Compiled`] needs of it. Implemented for the
/// built-in gears by [`compiled_gear_model!`](crate::compiled_gear_model); one line per
/// new compile-time topology.
pub trait CompiledSpec: Clone + fmt::Debug + 'static {
    /// The generated parameter struct.
    type Params: Clone + fmt::Debug + 'static;
    /// The number of states.
    const N: usize;
    /// The struct's name.
    const NAME: &'static str;
    /// The parameter names.
    fn param_names() -> &'static [&'static str];
    /// The state names.
    fn state_names() -> &'static [&'static str];
    /// The defaults.
    fn default_params() -> Self::Params;
    /// Parameter `name`.
    fn get(p: &Self::Params, name: &str) -> Option<f64>;
    /// Sets parameter `name` (unknown names are an error).
    fn set(p: &mut Self::Params, name: &str, value: f64) -> Result<(), ParamError>;
    /// Validates and precomputes.
    fn build(p: Self::Params) -> Result<Self, ParamError>;
    /// A, row-major.
    fn state_matrix_rows(&self, a: &mut [f64]);
    /// ∂A/∂p for parameter index `param` (of [`CompiledSpec::param_names`]), row-major; false
    /// if there is none (index out of range, singular block).
    fn state_matrix_derivative_rows(&self, param: usize, a: &mut [f64]) -> bool;
    /// The initial state.
    fn initial(&self) -> Vec<f64>;
}

/// Implements [`CompiledSpec`] for types generated by `model!`:
/// `compiled_gear_model!(Fokker100S1, Fokker100S1Params);`.
#[macro_export]
macro_rules! compiled_gear_model {
    ($($ty:ident, $params:ident);* $(;)?) => {$(
        impl $crate::gear::model::CompiledSpec for $ty {
            type Params = $params;
            const N: usize = $ty::N_STATES;
            const NAME: &'static str = stringify!($ty);
            fn param_names() -> &'static [&'static str] { $params::PARAM_NAMES }
            fn state_names() -> &'static [&'static str] { $ty::STATE_NAMES }
            fn default_params() -> $params { $params::default() }
            fn get(p: &$params, name: &str) -> Option<f64> { p.get(name) }
            fn set(p: &mut $params, name: &str, value: f64)
                -> Result<(), ::model_spec::runtime::ParamError> { p.set(name, value) }
            fn build(p: $params) -> Result<Self, ::model_spec::runtime::ParamError> { $ty::new(p) }
            fn state_matrix_rows(&self, a: &mut [f64]) {
                let m = self.state_matrix();
                for i in 0..$ty::N_STATES {
                    for j in 0..$ty::N_STATES {
                        a[i * $ty::N_STATES + j] = m[(i, j)];
                    }
                }
            }
            fn state_matrix_derivative_rows(&self, param: usize, a: &mut [f64]) -> bool {
                let Some(m) = self.state_matrix_derivative(param) else {
                    return false;
                };
                for i in 0..$ty::N_STATES {
                    for j in 0..$ty::N_STATES {
                        a[i * $ty::N_STATES + j] = m[(i, j)];
                    }
                }
                true
            }
            fn initial(&self) -> Vec<f64> { self.initial_state().iter().copied().collect() }
        }
    )*};
}

/// A compile-time model behind [`GearModel`]: its parameters and the model built from them
/// (rebuilt, validated, on every `set`).
#[derive(Debug, Clone)]
pub struct Compiled<M: CompiledSpec> {
    params: M::Params,
    model: M,
}

impl<M: CompiledSpec> Compiled<M> {
    /// The model at its spec's defaults.
    pub fn new() -> Result<Self, ModelError> {
        Self::with_params(M::default_params())
    }

    /// The model at `params`.
    pub fn with_params(params: M::Params) -> Result<Self, ModelError> {
        let model = M::build(params.clone())?;
        Ok(Compiled { params, model })
    }

    /// The concrete generated model.
    pub fn inner(&self) -> &M {
        &self.model
    }
}

impl<M: CompiledSpec> GearModel for Compiled<M> {
    fn name(&self) -> String {
        M::NAME.to_string()
    }
    fn param_names(&self) -> Vec<String> {
        M::param_names().iter().map(|s| s.to_string()).collect()
    }
    fn get(&self, name: &str) -> Option<f64> {
        M::get(&self.params, name)
    }
    fn set(&mut self, name: &str, value: f64) -> Result<(), ModelError> {
        let mut p = self.params.clone();
        M::set(&mut p, name, value)?;
        self.model = M::build(p.clone())?;
        self.params = p;
        Ok(())
    }
    fn set_all(&mut self, values: &[(String, f64)]) -> Result<(), ModelError> {
        // One validated build for the whole set (an optimiser sets every variable per call).
        let mut p = self.params.clone();
        for (name, value) in values {
            M::set(&mut p, name, *value)?;
        }
        self.model = M::build(p.clone())?;
        self.params = p;
        Ok(())
    }
    fn state_names(&self) -> Vec<String> {
        M::state_names().iter().map(|s| s.to_string()).collect()
    }
    fn state_count(&self) -> usize {
        M::N
    }
    fn state_matrix_into(&self, a: &mut [f64]) -> Result<(), ModelError> {
        self.model.state_matrix_rows(a);
        Ok(())
    }
    fn state_matrix_derivative_into(&self, name: &str, out: &mut [f64]) -> Result<(), ModelError> {
        let i = M::param_names().iter().position(|n| *n == name);
        if i.is_some_and(|i| self.model.state_matrix_derivative_rows(i, out)) {
            return Ok(());
        }
        Err(ModelError::NoDerivative {
            model: M::NAME.to_string(),
            param: name.to_string(),
        })
    }
    fn initial_state(&self) -> Vec<f64> {
        self.model.initial()
    }
    fn boxed_clone(&self) -> Box<dyn GearModel> {
        Box::new(self.clone())
    }
}

/// The error for a name that is not a parameter of `model`, with the names it could be.
pub fn unknown_param(model: &dyn GearModel, name: &str) -> ModelError {
    let names = model.param_names();
    ModelError::Param(ParamError::Unknown {
        name: name.to_string(),
        suggestions: suggest(name, names.iter().map(String::as_str)),
    })
}
