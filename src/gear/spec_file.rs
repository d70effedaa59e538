//! A whole model written in a spec file (the `model!` syntax, the part inside the braces),
//! parsed and derived at run time by `model-syntax`, behind [`GearModel`].
//!
//! The file says everything but which coordinate is measured: [`SpecFileGear::load`] takes
//! it (the CLI's `--output`, default `psi`) and defines the output `psi` of the study as that
//! coordinate's displacement state. Λ and v₁ are defined as for the built-in gear wherever the
//! file has the states and parameters they need (`phi`, `eta`, `k_v`, `s`, `F_z0`, `f_a1`;
//! `alpha`, `sigma`), and are absent otherwise. Parameters are the file's (derived ones are
//! not settable); each value is checked against the file's bound (`positive`, `nonnegative`).
//!
//! Every error names the file, and, where it comes from the file, the token as
//! `FILE:line:col` ([`model_syntax::Diagnostic`]).

use crate::gear::model::{GearModel, ModelError, Output, fokker_outputs, unknown_param};
use crate::gear::runtime::{DerivativeCache, DerivedValues};
use model_spec::Reduced;
use model_spec::runtime::suggest;
use model_syntax::{Diagnostic, Location, ParsedSpec};
use std::path::Path;
use std::rc::Rc;

/// Why a spec-file model could not be made.
#[derive(Debug, thiserror::Error)]
pub enum SpecFileError {
    /// The file could not be read, or does not parse, validate or derive.
    #[error(transparent)]
    Spec(#[from] Diagnostic),
    /// The derived model is not linear (the study needs x′ = A x).
    #[error("{file}:{}:{}: the model `{name}` is not linear; the study needs x' = A x", .at.line, .at.column)]
    NotLinear {
        /// The file.
        file: String,
        /// Where the model's name is written.
        at: Location,
        /// The model's name.
        name: String,
    },
    /// The output is not a state of the derived model.
    #[error("{file}: --output '{name}' is not a state of the model{}", hint(.suggestions, .coordinates))]
    UnknownOutput {
        /// The file.
        file: String,
        /// The name asked for.
        name: String,
        /// Close names.
        suggestions: Vec<String>,
        /// Every state.
        coordinates: Vec<String>,
    },
    /// The defaults give no state matrix (a singular block, a non-finite entry).
    #[error("{file}:{}:{}: at the file's defaults: {source}", .at.line, .at.column)]
    AtDefaults {
        /// The file.
        file: String,
        /// Where the model's name is written.
        at: Location,
        /// What failed.
        source: ModelError,
    },
}

fn hint(suggestions: &[String], coordinates: &[String]) -> String {
    let list = |v: &[String]| {
        v.iter()
            .map(|s| format!("`{s}`"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    if suggestions.is_empty() {
        format!(" (its states: {})", list(coordinates))
    } else {
        format!("; did you mean {}?", list(suggestions))
    }
}

/// A model read from a spec file and derived at run time.
#[derive(Debug, Clone)]
pub struct SpecFileGear {
    file: String,
    model_name: String,
    reduced: Rc<Reduced>,
    params: DerivedValues,
    derivatives: DerivativeCache,
    output: String,
    output_state: usize,
    /// `FILE:line:col` of each of `reduced.system.domains`, for messages.
    domain_sites: Rc<Vec<String>>,
}

impl SpecFileGear {
    /// Reads, parses and derives the spec file at `path`; `output` is the measured coordinate.
    pub fn load(path: &Path, output: &str) -> Result<Self, SpecFileError> {
        let parsed = model_syntax::load_file(path)?;
        Self::from_parsed(&parsed, Some(output))
    }

    /// [`SpecFileGear::load`] for uses that measure no output (the stability scan): the
    /// output `psi` is the first state.
    pub fn load_unmeasured(path: &Path) -> Result<Self, SpecFileError> {
        let parsed = model_syntax::load_file(path)?;
        Self::from_parsed(&parsed, None)
    }

    /// Parses and derives spec text; diagnostics name it `file`.
    pub fn from_text(text: &str, file: &str, output: &str) -> Result<Self, SpecFileError> {
        let parsed = model_syntax::parse_named(text, file)?;
        Self::from_parsed(&parsed, Some(output))
    }

    /// Derives a parsed spec; `output` is the measured state (`None`: the first).
    pub fn from_parsed(parsed: &ParsedSpec, output: Option<&str>) -> Result<Self, SpecFileError> {
        let reduced = parsed.derive()?;
        let at = parsed.location(parsed.spec.origin);
        let file = parsed.file.clone();
        if !reduced.is_linear() {
            return Err(SpecFileError::NotLinear {
                file,
                at,
                name: parsed.spec.name.clone(),
            });
        }
        // Coordinates' displacement states carry the coordinate's name; tyre states and
        // network nodes that stay states can be measured too.
        let states = reduced.state_names();
        let output = output.unwrap_or_else(|| states.first().map_or("", String::as_str));
        let Some(output_state) = states.iter().position(|c| c == output) else {
            return Err(SpecFileError::UnknownOutput {
                file,
                name: output.to_string(),
                suggestions: suggest(output, states.iter().map(String::as_str)),
                coordinates: states,
            });
        };
        let domain_sites = reduced
            .system
            .domains
            .iter()
            .map(|c| {
                let at = parsed.location(c.origin);
                format!("{file}:{}:{}", at.line, at.column)
            })
            .collect();
        let gear = SpecFileGear {
            domain_sites: Rc::new(domain_sites),
            model_name: parsed.spec.name.clone(),
            params: DerivedValues {
                names: parsed.spec.params.iter().map(|p| p.name.clone()).collect(),
                bounds: parsed.spec.params.iter().map(|p| p.bound()).collect(),
                values: parsed.defaults(),
            },
            derivatives: DerivativeCache::new(reduced.system.n_base),
            reduced: Rc::new(reduced),
            output: output.to_string(),
            output_state,
            file: file.clone(),
        };
        gear.state_matrix()
            .map_err(|source| SpecFileError::AtDefaults { file, at, source })?;
        Ok(gear)
    }

    /// The file, as named by the caller.
    pub fn file(&self) -> &str {
        &self.file
    }

    /// The measured coordinate.
    pub fn output_coordinate(&self) -> &str {
        &self.output
    }

    /// The run-time derivation.
    pub fn reduced(&self) -> &Reduced {
        &self.reduced
    }
}

impl GearModel for SpecFileGear {
    fn name(&self) -> String {
        format!("{} ({})", self.model_name, self.file)
    }
    fn param_names(&self) -> Vec<String> {
        self.params.names.clone()
    }
    fn get(&self, name: &str) -> Option<f64> {
        self.params.get(name)
    }
    fn set(&mut self, name: &str, value: f64) -> Result<(), ModelError> {
        if !self.params.names.iter().any(|n| n == name) {
            return Err(unknown_param(self, name));
        }
        self.params.set_checked(
            &[(name.to_string(), value)],
            &self.reduced,
            &self.domain_sites,
        )
    }
    fn set_all(&mut self, values: &[(String, f64)]) -> Result<(), ModelError> {
        if let Some((n, _)) = values.iter().find(|(n, _)| !self.params.names.contains(n)) {
            return Err(unknown_param(self, n));
        }
        self.params
            .set_checked(values, &self.reduced, &self.domain_sites)
    }
    fn state_names(&self) -> Vec<String> {
        self.reduced.state_names()
    }
    fn state_count(&self) -> usize {
        self.reduced.states.len()
    }
    fn state_matrix_into(&self, a: &mut [f64]) -> Result<(), ModelError> {
        crate::gear::runtime::state_matrix_rows(&self.reduced, &self.params.values, &self.name(), a)
    }
    fn state_matrix_derivative_into(&self, name: &str, out: &mut [f64]) -> Result<(), ModelError> {
        self.derivatives
            .rows(&self.reduced, &self.params, name, &self.name(), out)
    }
    fn initial_state(&self) -> Vec<f64> {
        self.reduced.initial.clone()
    }
    fn derivation(&self) -> Option<&model_spec::Reduced> {
        Some(&self.reduced)
    }
    fn boxed_clone(&self) -> Box<dyn GearModel> {
        Box::new(self.clone())
    }
    fn initial_state_is_given(&self) -> bool {
        true
    }
    fn outputs(&self) -> Vec<Output> {
        let mut weights = vec![0.0; self.state_count()];
        weights[self.output_state] = 1.0;
        let mut outs = vec![Output {
            name: "psi",
            weights,
        }];
        outs.extend(fokker_outputs(self).into_iter().filter(|o| o.name != "psi"));
        outs
    }
}
