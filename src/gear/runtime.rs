//! The built-in Fokker 100 gear with any device, derived at run time.
//!
//! [`fokker_spec`] writes the same spec as `model!` compiles in [`crate::gear::compiled`]
//! (docs/model.md, equations 6–10), with the device expression between the ε node and the
//! ground: `network psi to ground: spring(k_psi) + node(eps) + (DEVICE)`. The gear's
//! parameters and defaults are the compiled S1 model's (one source of truth); the device's
//! parameters are the names in the expression, with defaults by the first element that uses
//! them (see [`device_default`]).
//!
//! [`RuntimeGear`] derives the spec once (`model_spec::derive`: Lagrange's equations and the
//! first-order form, symbolic) and evaluates A(p) by interpreting the linear form; callers
//! fetch A once per parameter set and run the solver's static-size code on it.

use crate::gear::compiled::Fokker100S1Params;
use crate::gear::device::{self, DeviceExpr, DeviceSyntaxError};
use crate::gear::model::{GearModel, ModelError, unknown_param};
use model_spec::network::{Device, Network, Terminal};
use model_spec::runtime::check_value;
use model_spec::spec::{ElementKind, Origin, Spec, SpecExpr, Tyre};
use model_spec::{Reduced, SpecError};
use std::rc::Rc;

/// The gear's own parameters that must be strictly positive (as in the compiled specs).
const POSITIVE: [&str; 7] = ["I_psi_tot", "I_phi", "m_f", "r", "sigma", "F_z0", "V"];

/// The device parameters of the compiled S1 layout: not gear parameters.
const COMPILED_DEVICE: [&str; 2] = ["k", "c"];

/// Why a run-time gear could not be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RuntimeGearError {
    /// The device expression does not parse.
    #[error(transparent)]
    Syntax(#[from] DeviceSyntaxError),
    /// The device uses a name that is one of the gear's coordinates or states.
    #[error("device parameter '{0}' is a coordinate or state of the gear, not a parameter")]
    ReservedName(String),
    /// The spec does not derive (e.g. a singular mass matrix).
    #[error("the gear with device '{expression}' does not derive: {source}")]
    Derive {
        /// The device expression.
        expression: String,
        /// The derivation's error.
        source: SpecError,
    },
    /// The derived model is not linear.
    #[error("the gear with device '{0}' is not linear")]
    NotLinear(String),
    /// The defaults do not give a state matrix.
    #[error(transparent)]
    Model(#[from] ModelError),
}

/// The default value of a device parameter first used by an element of kind `kind`:
/// spring 1.85e5 N m/rad and damper 7.40e3 N m s/rad (the paper's default damper), inerter
/// 318.71 kg m² (the paper's S2 optimum).
pub fn device_default(kind: &Device) -> f64 {
    match kind {
        Device::Spring(_) => 1.85e5,
        Device::Damper(_) => 7.40e3,
        _ => 318.71,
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

/// The first element of `d` (depth-first) whose expression names `param`.
pub fn element_using(d: &Device, param: &str) -> Option<Device> {
    let mut out = Vec::new();
    element_of_params(d, &[param.to_string()], &mut out);
    out.pop().map(|(_, kind)| kind)
}

fn mentions(e: &SpecExpr, name: &str) -> bool {
    match e {
        SpecExpr::Num(_) => false,
        SpecExpr::Name(n, _) | SpecExpr::Deriv(n, _, _) => n == name,
        SpecExpr::Neg(a) | SpecExpr::Pow(a, _) | SpecExpr::Call(_, a) => mentions(a, name),
        SpecExpr::Bin(_, a, b) => mentions(a, name) || mentions(b, name),
    }
}

fn ex(text: &str) -> SpecExpr {
    // The gear's expressions are literals of this module; a typo is a programming error
    // caught by every test that builds a run-time gear.
    SpecExpr::parse(text, Origin::default()).unwrap_or(SpecExpr::Num(f64::NAN))
}

/// The Fokker 100 spec with device `device` between ε and the ground. Device parameters that
/// are not gear parameters are declared with [`device_default`]; dampers' and inerters'
/// parameters must be positive.
pub fn fokker_spec(device: &DeviceExpr) -> Result<Spec, RuntimeGearError> {
    let gear = Fokker100S1Params::default();
    let mut s = Spec::new("Fokker100");
    let gear_names: Vec<&str> = Fokker100S1Params::PARAM_NAMES
        .iter()
        .copied()
        .filter(|n| !COMPILED_DEVICE.contains(n))
        .collect();
    for &name in &gear_names {
        let p = s.param(name, gear.get(name).unwrap_or(f64::NAN));
        p.positive = POSITIVE.contains(&name);
    }
    let mut kinds = Vec::new();
    element_of_params(&device.device, &device.params, &mut kinds);
    for (name, kind) in kinds {
        if ["psi", "eta", "phi", "alpha", "eps", "t", "Omega"].contains(&name.as_str()) {
            return Err(RuntimeGearError::ReservedName(name));
        }
        if gear_names.contains(&name.as_str()) {
            continue;
        }
        let p = s.param(&name, device_default(&kind));
        p.positive = !matches!(kind, Device::Spring(_));
    }
    s.derived("Omega", "V / r")
        .map_err(|source| RuntimeGearError::Derive {
            expression: device.text.clone(),
            source,
        })?;
    s.coords(&["psi", "eta", "phi"]);
    s.add(ElementKind::Mass {
        m: ex("I_psi_tot"),
        on: ex("psi"),
    });
    s.add(ElementKind::Coupling {
        m: ex("m1 * e * f_a"),
        a: ex("psi"),
        b: ex("eta"),
    });
    s.add(ElementKind::Mass {
        m: ex("I_phi"),
        on: ex("phi + f_a1 * eta"),
    });
    s.add(ElementKind::Modal {
        coord: "eta".into(),
        coord_origin: Origin(0),
        mass: ex("m_f"),
        omega: ex("tau1"),
        zeta: ex("zeta_n"),
    });
    s.add(ElementKind::Spring {
        k: ex("k_phi"),
        on: ex("phi"),
    });
    s.add(ElementKind::Spring {
        k: ex("2 * k_v"),
        on: ex("s / 2 * (f_a1 * eta + phi)"),
    });
    s.add(ElementKind::Damper {
        c: ex("c_psi"),
        on: ex("psi"),
    });
    s.add(ElementKind::Damper {
        c: ex("c_phi"),
        on: ex("phi"),
    });
    s.add(ElementKind::Gyroscopic {
        g: ex("2 * I_yb * Omega"),
        a: ex("psi"),
        w: ex("f_a1 * eta + phi"),
    });
    s.add(ElementKind::Tyre(Tyre {
        state: "alpha".into(),
        count: Some(ex("2")),
        relaxation: Some(ex("sigma")),
        speed: Some(ex("V")),
        half_contact: Some(ex("a")),
        lateral: Some((ex("C_Fa"), ex("(f_a + r * f_a1) * eta + r * phi + e * psi"))),
        aligning: Some((ex("C_Ma"), ex("psi"))),
    }));
    s.add(ElementKind::Network(Network {
        from: Terminal::Expr(ex("psi")),
        to: Terminal::Ground,
        device: Device::Series(vec![
            Device::Spring(ex("k_psi")),
            Device::Node("eps".into(), Origin(0)),
            device.device.clone(),
        ]),
    }));
    s.initial("alpha", 0.1);
    Ok(s)
}

/// The Fokker 100 gear with a device given at run time.
#[derive(Debug, Clone)]
pub struct RuntimeGear {
    expression: String,
    device_params: Vec<String>,
    reduced: Rc<Reduced>,
    names: Vec<String>,
    positive: Vec<bool>,
    values: Vec<f64>,
}

impl RuntimeGear {
    /// Parses `expression`, builds the spec and derives it. The defaults must give a state
    /// matrix.
    pub fn new(expression: &str) -> Result<Self, RuntimeGearError> {
        let device = device::parse(expression)?;
        let spec = fokker_spec(&device)?;
        let reduced = model_spec::derive(&spec).map_err(|source| RuntimeGearError::Derive {
            expression: expression.to_string(),
            source,
        })?;
        if !reduced.is_linear() {
            return Err(RuntimeGearError::NotLinear(expression.to_string()));
        }
        let base = &reduced.system.params[..reduced.system.n_base];
        let gear = RuntimeGear {
            expression: expression.to_string(),
            device_params: device.params.clone(),
            names: base.iter().map(|p| p.name.clone()).collect(),
            positive: base.iter().map(|p| p.positive).collect(),
            values: reduced.system.defaults(),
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
        self.names.clone()
    }
    fn get(&self, name: &str) -> Option<f64> {
        let i = self.names.iter().position(|n| n == name)?;
        Some(self.values[i])
    }
    fn set(&mut self, name: &str, value: f64) -> Result<(), ModelError> {
        let Some(i) = self.names.iter().position(|n| n == name) else {
            return Err(unknown_param(self, name));
        };
        check_value(name, value, self.positive[i])?;
        self.values[i] = value;
        Ok(())
    }
    fn state_names(&self) -> Vec<String> {
        self.reduced.state_names()
    }
    fn state_count(&self) -> usize {
        self.reduced.states.len()
    }
    fn state_matrix_into(&self, a: &mut [f64]) -> Result<(), ModelError> {
        state_matrix_rows(&self.reduced, &self.values, &self.name(), a)
    }
    fn initial_state(&self) -> Vec<f64> {
        self.reduced.initial.clone()
    }
    fn boxed_clone(&self) -> Box<dyn GearModel> {
        Box::new(self.clone())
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
