//! The built-in Fokker 100 gear with any device, derived at run time.
//!
//! The gear lives once, as the spec file `src/gear/fokker100-device.shimmy` (docs/model.md,
//! equations 6–10), which the compiled layouts of [`crate::gear::compiled`] read too, with
//! three slots, the model's name, the device's parameter declarations and the device between
//! the ε node and the ground: `network psi to ground: spring(k_psi) + node(eps) + (DEVICE)`.
//! [`fokker_spec_text`] fills them and [`fokker_spec_with`] parses the result with the one spec
//! parser (`model_syntax`); [`fokker_spec`] declares a device expression's parameters with
//! defaults by the first element that uses them (see [`device_default`]).
//!
//! [`RuntimeGear`] derives the spec once (`model_spec::derive`: Lagrange's equations and the
//! first-order form, symbolic) and evaluates A(p) by interpreting the linear form; callers
//! fetch A once per parameter set and run the solver's static-size code on it. ∂A/∂p is the
//! symbolic derivative of the same form (`model_spec::sensitivity`), differentiated once per
//! parameter on first use ([`DerivativeCache`]) and evaluated at the current values.

use crate::gear::compiled::{Fokker100S1Params, Fokker100S2Params};
use crate::gear::model::{GearModel, ModelError, unknown_param};
use model_spec::network::Device;
use model_spec::runtime::{Bound, ParamError, check_bounded};
use model_spec::sensitivity::StateMatrixDerivative;
use model_spec::spec::Spec;
use model_spec::{Reduced, SpecError};
use model_syntax::{Diagnostic, Location, ParsedDevice};
use std::cell::OnceCell;
use std::rc::Rc;

/// The gear's spec text with its slots (see the module docs).
pub const FOKKER100_TEMPLATE: &str = include_str!("fokker100-device.shimmy");

/// The device parameters of the compiled S1 layout: not gear parameters.
const COMPILED_DEVICE: [&str; 2] = ["k", "c"];

/// Names a device expression may not use as parameters: the gear's coordinates and states,
/// the ε node, time and the derived wheel spin rate.
const RESERVED: [&str; 7] = ["psi", "eta", "phi", "alpha", "eps", "t", "Omega"];

/// Why a run-time gear could not be made.
#[derive(Debug, thiserror::Error)]
pub enum RuntimeGearError {
    /// The device expression does not parse (the message gives the column).
    #[error(transparent)]
    Syntax(Diagnostic),
    /// The device uses a name that is one of the gear's coordinates or states.
    #[error("device parameter '{0}' is a coordinate or state of the gear, not a parameter")]
    ReservedName(String),
    /// The device uses a name that is one of the gear's own parameters (it would vary the
    /// gear, not the device).
    #[error("device expression, {}: device parameter `{name}` is a parameter of the gear; choose another name", column_text(*.at))]
    GearParamName {
        /// The name.
        name: String,
        /// Where it is first written in the expression.
        at: Option<Location>,
    },
    /// An element's value is outside its domain at the defaults (`model_spec::domain`).
    #[error("device expression, {}: {what} value {value:e} is outside its domain: a {what} must be {domain}", column_text(*.at))]
    Domain {
        /// Where the element is written in the expression.
        at: Option<Location>,
        /// The element (`spring`, `damper`, `inerter`).
        what: &'static str,
        /// Its value at the defaults.
        value: f64,
        /// Its domain.
        domain: model_spec::domain::Domain,
    },
    /// The gear's spec with this device does not parse (a `node(..)` marker in the wrong
    /// place, or a name the spec language reserves).
    #[error("the gear with device '{expression}' does not parse: {source}")]
    Spec {
        /// The device expression.
        expression: String,
        /// The parser's error, located in the filled-in gear spec (boxed, as for `Derive`).
        source: Box<Diagnostic>,
    },
    /// The spec does not derive (e.g. a singular mass matrix).
    #[error("the gear with device '{expression}' does not derive: {source}")]
    Derive {
        /// The device expression.
        expression: String,
        /// The derivation's error (boxed: `SpecError` is large, and this error travels in
        /// every command's `Result`).
        source: Box<SpecError>,
    },
    /// The derived model is not linear.
    #[error("the gear with device '{0}' is not linear")]
    NotLinear(String),
    /// The defaults do not give a state matrix.
    #[error(transparent)]
    Model(#[from] ModelError),
}

/// `column C` (`line L, column C` past the first line) of a device expression.
fn column_text(at: Option<Location>) -> String {
    match at {
        Some(Location { line: 1, column }) => format!("column {column}"),
        Some(Location { line, column }) => format!("line {line}, column {column}"),
        None => "at an element".to_string(),
    }
}

/// The default value of a device parameter first used by an element of kind `kind`: the
/// compiled layouts' defaults, spring 1.85e5 N m/rad and damper 7.40e3 N m s/rad (S1: the
/// paper's default damper), inerter 318.71 kg m² (S2: the paper's S2 optimum).
pub fn device_default(kind: &Device) -> f64 {
    match kind {
        Device::Spring(_) => Fokker100S1Params::default().k,
        Device::Damper(_) => Fokker100S1Params::default().c,
        _ => Fokker100S2Params::default().b,
    }
}

/// The declared domain of a device parameter first used by an element of kind `kind`: a
/// spring's stiffness is `nonnegative` (a passive device; 0 removes the spring), a damper's
/// and an inerter's are `positive` (0 can leave a node without damping or inertia).
pub fn device_bound(kind: &Device) -> Bound {
    match kind {
        Device::Spring(_) => Bound::NonNegative,
        _ => Bound::Positive,
    }
}

/// Each parameter of `d` with the element kind that first uses it (depth-first).
fn element_of_params(d: &Device, names: &[String], out: &mut Vec<(String, Device)>) {
    match d {
        Device::Spring(e) | Device::Damper(e) | Device::Inerter(e) => {
            for n in names {
                if !out.iter().any(|(m, _)| m == n) && mentions(e, n) {
                    out.push((n.clone(), d.clone()));
                }
            }
        }
        Device::Series(v) | Device::Parallel(v) => {
            v.iter().for_each(|x| element_of_params(x, names, out))
        }
        Device::Node(..) => {}
    }
}

fn mentions(e: &model_spec::spec::SpecExpr, name: &str) -> bool {
    let mut found = false;
    e.names(&mut |n, _| found |= n == name);
    found
}

/// The first element of `d` (depth-first) whose expression names `param`.
pub fn element_using(d: &Device, param: &str) -> Option<Device> {
    let mut out = Vec::new();
    element_of_params(d, &[param.to_string()], &mut out);
    out.pop().map(|(_, kind)| kind)
}

/// The gear's spec text named `name`, with the parameter entries `device_params` (spec
/// `params` entries, each ending with `,`, e.g. `k = 1.0e5 nonnegative,`) and the device
/// expression `device` between ε and the ground.
pub fn fokker_spec_text(name: &str, device_params: &str, device: &str) -> String {
    let slots = [
        ("NAME", name),
        ("DEVICE_PARAMS", device_params),
        ("DEVICE", device),
    ];
    model_syntax::include::fill(FOKKER100_TEMPLATE, &slots)
        // The compiled layouts fill the same slots of the same file, so a missing or extra
        // slot is a compile error of this crate, never a run-time one.
        .expect("the template has exactly these slots")
        .text
}

/// [`fokker_spec_text`] parsed by the spec parser (not yet derived).
pub fn fokker_spec_with(name: &str, device_params: &str, device: &str) -> Result<Spec, Diagnostic> {
    let text = fokker_spec_text(name, device_params, device);
    Ok(model_syntax::parse_named(&text, "fokker100-device.shimmy")?.spec)
}

/// The Fokker 100 spec with a parsed device between ε and the ground. Device parameters are
/// declared with [`device_default`] and [`device_bound`]; a name of the gear's own
/// parameters is refused (the device would otherwise vary the gear's structure).
pub fn fokker_spec(device: &ParsedDevice) -> Result<Spec, RuntimeGearError> {
    let gear_names: Vec<&str> = Fokker100S1Params::PARAM_NAMES
        .iter()
        .copied()
        .filter(|n| !COMPILED_DEVICE.contains(n))
        .collect();
    let mut kinds = Vec::new();
    element_of_params(&device.device, &device.params, &mut kinds);
    let mut decls = String::new();
    for (name, kind) in kinds {
        if RESERVED.contains(&name.as_str()) {
            return Err(RuntimeGearError::ReservedName(name));
        }
        if gear_names.contains(&name.as_str()) {
            return Err(RuntimeGearError::GearParamName {
                at: first_location(device, &name),
                name,
            });
        }
        let bound = match device_bound(&kind) {
            Bound::Positive => "positive",
            Bound::NonNegative => "nonnegative",
            Bound::Any => "",
        };
        // `{:?}` writes the shortest text that reads back as the same f64.
        decls.push_str(&format!(
            "{name} = {:?} {bound},\n    ",
            device_default(&kind)
        ));
    }
    fokker_spec_with("Fokker100", &decls, &device.text).map_err(|source| RuntimeGearError::Spec {
        expression: device.text.clone(),
        source: Box::new(source),
    })
}

/// Where `name` is first written in the device expression.
fn first_location(device: &ParsedDevice, name: &str) -> Option<Location> {
    let mut at = None;
    visit_exprs(&device.device, &mut |e| {
        e.names(&mut |n, o| {
            if n == name && at.is_none() {
                at = device.location(o);
            }
        })
    });
    at
}

fn visit_exprs(d: &Device, f: &mut impl FnMut(&model_spec::spec::SpecExpr)) {
    match d {
        Device::Spring(e) | Device::Damper(e) | Device::Inerter(e) => f(e),
        Device::Series(v) | Device::Parallel(v) => v.iter().for_each(|x| visit_exprs(x, f)),
        Device::Node(..) => {}
    }
}

/// The gear's network is `spring(k_psi) + node(eps) + (DEVICE)`: the device's k-th element
/// is the network's part k + 1.
const GEAR_PARTS_BEFORE_DEVICE: usize = 1;

/// The Fokker 100 gear with a device given at run time.
#[derive(Debug, Clone)]
pub struct RuntimeGear {
    expression: String,
    device_params: Vec<String>,
    reduced: Rc<Reduced>,
    params: DerivedValues,
    derivatives: DerivativeCache,
    /// Where each of `reduced.system.domains` is written, for messages.
    domain_sites: Rc<Vec<String>>,
}

impl RuntimeGear {
    /// Parses `expression`, builds the spec and derives it. The defaults must give a state
    /// matrix.
    pub fn new(expression: &str) -> Result<Self, RuntimeGearError> {
        let device = model_syntax::parse_device(expression).map_err(RuntimeGearError::Syntax)?;
        let spec = fokker_spec(&device)?;
        let part_at = |part: Option<usize>| {
            part.and_then(|k| k.checked_sub(GEAR_PARTS_BEFORE_DEVICE))
                .and_then(|k| device.element_location(k))
        };
        let reduced = model_spec::derive(&spec).map_err(|source| match source {
            SpecError::OutOfDomain {
                what,
                value,
                domain,
                device_part,
                ..
            } => RuntimeGearError::Domain {
                at: part_at(device_part),
                what,
                value,
                domain,
            },
            source => RuntimeGearError::Derive {
                expression: expression.to_string(),
                source: Box::new(source),
            },
        })?;
        if !reduced.is_linear() {
            return Err(RuntimeGearError::NotLinear(expression.to_string()));
        }
        let base = &reduced.system.params[..reduced.system.n_base];
        let bound_of = |name: &str| {
            spec.params
                .iter()
                .find(|p| p.name == name)
                .map_or(Bound::Any, |p| p.bound())
        };
        let gear = RuntimeGear {
            expression: expression.to_string(),
            device_params: device.params.clone(),
            params: DerivedValues {
                names: base.iter().map(|p| p.name.clone()).collect(),
                bounds: base.iter().map(|p| bound_of(&p.name)).collect(),
                values: reduced.system.defaults(),
            },
            derivatives: DerivativeCache::new(reduced.system.n_base),
            domain_sites: Rc::new(
                reduced
                    .system
                    .domains
                    .iter()
                    .map(|c| match part_at(c.device_part) {
                        Some(at) => format!("device expression, {}", column_text(Some(at))),
                        None => "the gear".to_string(),
                    })
                    .collect(),
            ),
            reduced: Rc::new(reduced),
        };
        gear.state_matrix()?;
        Ok(gear)
    }

    /// The device expression.
    pub fn expression(&self) -> &str {
        &self.expression
    }

    /// The device's parameters (the names in the expression), in order of appearance.
    pub fn device_params(&self) -> &[String] {
        &self.device_params
    }

    /// The run-time derivation.
    pub fn reduced(&self) -> &Reduced {
        &self.reduced
    }
}

impl GearModel for RuntimeGear {
    fn name(&self) -> String {
        format!("Fokker 100 with device '{}'", self.expression)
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
        state_matrix_rows(&self.reduced, &self.params.values, &self.name(), a)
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
}

/// The parameters of a model derived at run time: names, domains and values, in the order of
/// the derived system's base parameters (shared by [`RuntimeGear`] and the spec-file model).
#[derive(Debug, Clone)]
pub struct DerivedValues {
    /// The names, in the derived system's order.
    pub names: Vec<String>,
    /// Each one's domain.
    pub bounds: Vec<Bound>,
    /// Each one's value.
    pub values: Vec<f64>,
}

impl DerivedValues {
    /// The value of `name`, if it is one of the parameters.
    pub fn get(&self, name: &str) -> Option<f64> {
        let i = self.names.iter().position(|n| n == name)?;
        Some(self.values[i])
    }

    /// Sets `name` (which the caller has checked is a parameter) after checking its domain.
    pub fn set(&mut self, name: &str, value: f64) -> Result<(), ModelError> {
        let Some(i) = self.names.iter().position(|n| n == name) else {
            return Err(ModelError::Param(ParamError::Unknown {
                name: name.to_string(),
                suggestions: model_spec::suggest::suggest(
                    name,
                    self.names.iter().map(String::as_str),
                ),
            }));
        };
        check_bounded(name, value, self.bounds[i])?;
        self.values[i] = value;
        Ok(())
    }

    /// Sets every `(name, value)` (names the caller has checked), each within its declared
    /// bound, then checks every element value of `reduced` against its domain
    /// (`model_spec::domain`, the one rule) at the new values; `sites[i]` says where the
    /// i-th element value is written. On any failure nothing changes.
    pub fn set_checked(
        &mut self,
        values: &[(String, f64)],
        reduced: &Reduced,
        sites: &[String],
    ) -> Result<(), ModelError> {
        let before = self.values.clone();
        let result = values
            .iter()
            .try_for_each(|(n, v)| self.set(n, *v))
            .and_then(|()| check_domains(reduced, &self.values, sites));
        if result.is_err() {
            self.values = before;
        }
        result
    }
}

/// Every element value of `reduced` at the base parameter values `values` against its
/// domain; the first outside it is an error at `sites[i]`.
pub fn check_domains(
    reduced: &Reduced,
    values: &[f64],
    sites: &[String],
) -> Result<(), ModelError> {
    let all = reduced.system.param_values(values);
    let checks = &reduced.system.domains;
    match model_spec::domain::first_violation(checks, &all) {
        None => Ok(()),
        Some((c, value)) => {
            let i = checks.iter().position(|x| std::ptr::eq(x, c)).unwrap_or(0);
            Err(ModelError::OutOfDomain {
                at: sites.get(i).cloned().unwrap_or_default(),
                what: c.what,
                value,
                domain: c.domain,
            })
        }
    }
}

/// A(p) of a run-time derivation at the base parameter values `values`, row-major into `a`;
/// a singular block or a non-finite entry is an error naming `model` (and the entry).
pub fn state_matrix_rows(
    reduced: &Reduced,
    values: &[f64],
    model: &str,
    a: &mut [f64],
) -> Result<(), ModelError> {
    let fail = |why: &str| ModelError::StateMatrix {
        model: model.to_string(),
        why: why.to_string(),
    };
    let rows = reduced
        .state_matrix_at(values)
        .ok_or_else(|| fail("a mass-matrix block is singular"))?;
    let n = rows.len();
    for (i, row) in rows.iter().enumerate() {
        for (j, v) in row.iter().enumerate() {
            if !v.is_finite() {
                return Err(fail(&format!(
                    "entry ({}, {}) is not finite",
                    reduced.states[i].name, reduced.states[j].name
                )));
            }
            a[i * n + j] = *v;
        }
    }
    Ok(())
}

/// The symbolic ∂A/∂p of a run-time derivation, differentiated once per parameter on first
/// use and shared by the model's clones; evaluated at the current values on every call.
#[derive(Debug, Clone)]
pub struct DerivativeCache(Rc<Vec<OnceCell<Option<StateMatrixDerivative>>>>);

impl DerivativeCache {
    /// An empty cache for `n_base` base parameters.
    pub fn new(n_base: usize) -> Self {
        DerivativeCache(Rc::new((0..n_base).map(|_| OnceCell::new()).collect()))
    }

    /// ∂A/∂p for parameter `name` of `params` (base parameters of `reduced`, in order) at
    /// their values, row-major into `out`; a name that is not a parameter, a singular block or
    /// a non-finite entry is an error naming `model` and the parameter.
    pub fn rows(
        &self,
        reduced: &Reduced,
        params: &DerivedValues,
        name: &str,
        model: &str,
        out: &mut [f64],
    ) -> Result<(), ModelError> {
        let none = || ModelError::NoDerivative {
            model: model.to_string(),
            param: name.to_string(),
        };
        let i = params
            .names
            .iter()
            .position(|n| n == name)
            .ok_or_else(none)?;
        let d = self
            .0
            .get(i)
            .ok_or_else(none)?
            .get_or_init(|| reduced.state_matrix_derivative(i));
        let rows = d
            .as_ref()
            .and_then(|d| reduced.eval_state_matrix_derivative(d, &params.values))
            .ok_or_else(none)?;
        let n = rows.len();
        for (r, row) in rows.iter().enumerate() {
            for (c, v) in row.iter().enumerate() {
                if !v.is_finite() {
                    return Err(ModelError::StateMatrix {
                        model: model.to_string(),
                        why: format!(
                            "entry ({}, {}) of its derivative by '{name}' is not finite",
                            reduced.states[r].name, reduced.states[c].name
                        ),
                    });
                }
                out[r * n + c] = *v;
            }
        }
        Ok(())
    }
}
