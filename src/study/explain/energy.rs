//! Where the energy goes along the exact response (see [`super`]): the work of the tyre
//! forces, the energy each damper dissipates, and the balance E(T) − E(0) = W_tyre − D.
//!
//! Any device network works: the strut path ψ → k_ψ → ε → device → ground is expanded into
//! its elements as the gear's spec does, each element's stretch is a linear combination of
//! ψ, ε and the device's internal nodes, and a damper c on stretch a dissipates c (aᵀq̇)².
//! Nodes the reduction eliminated (touched by springs only) are placed where their springs
//! balance.

use super::ExplainError;
use super::admittance::eval;
use crate::gear::model::GearModel;
use crate::study::experiment::Experiment;
use model_spec::network::{self, Device, Network, Terminal};
use model_spec::origin::Origin;
use model_spec::spec::ElementKind as SpecElement;
use model_spec::spec_expr::SpecExpr;
use nalgebra::DMatrix;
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

/// One element of the strut path (k_ψ, then the device): its coefficient and its stretch as
/// a linear combination of the path's coordinates (ψ, ε and the device's internal nodes).
struct PathElement {
    kind: ElementKind,
    coefficient: f64,
    stretch: Vec<f64>,
}

#[derive(Clone, Copy, PartialEq)]
enum ElementKind {
    Spring,
    Damper,
    Inerter,
}

/// The strut path ψ → k_ψ → ε → device → ground, expanded exactly as the gear's spec writes
/// it (`network psi to ground: spring(k_psi) + node(eps) + (device)`), so that its internal
/// nodes get the model's coordinate names. Returns the coordinates and the elements.
fn strut_path(
    device: &Device,
    value: &dyn Fn(&str) -> Option<f64>,
) -> Result<(Vec<String>, Vec<PathElement>), String> {
    let net = Network {
        from: Terminal::Expr(SpecExpr::Name("psi".into(), Origin::default())),
        to: Terminal::Ground,
        device: Device::Series(vec![
            Device::Spring(SpecExpr::Name("k_psi".into(), Origin::default())),
            Device::Node("eps".into(), Origin::default()),
            device.clone(),
        ]),
    };
    // The gear's spec has one network, so its automatic node names count from 0 as here.
    let (elements, nodes) =
        network::expand(&net, Origin::default(), &mut 0).map_err(|e| format!("{e:?}"))?;
    let coords: Vec<String> = std::iter::once("psi".to_string())
        .chain(nodes.into_iter().map(|n| n.name))
        .collect();
    let mut path = Vec::new();
    for el in elements {
        let (kind, coefficient, on) = match el {
            SpecElement::Spring { k, on } => (ElementKind::Spring, k, on),
            SpecElement::Damper { c, on } => (ElementKind::Damper, c, on),
            SpecElement::Inerter { b, on } => (ElementKind::Inerter, b, on),
            _ => return Err("an element that is not a spring, damper or inerter".into()),
        };
        // The stretch is linear in the coordinates: its coefficients are its values at the
        // unit vectors.
        let stretch = (0..coords.len())
            .map(|i| eval(&on, &|n: &str| Some(f64::from(u8::from(n == coords[i])))))
            .collect();
        path.push(PathElement {
            kind,
            coefficient: eval(&coefficient, value),
            stretch,
        });
    }
    Ok((coords, path))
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

/// The path's coordinates (ψ, ε, the device's nodes) as linear functions of the state:
/// q = P x and q̇ = R x.
///
/// From a run-time derivation: a coordinate with a state is read from it, its rate from its
/// velocity state or, for a first-order one, from its row of A; an eliminated coordinate from
/// its solution (linear in the others); then the derivation's changes of coordinates for
/// singular mass matrices (q_i = q′_i + v_i u, u the group's pivot) are undone in reverse order,
/// so that P and R give the physical coordinates the elements stretch. A generated model
/// carries no derivation: each path coordinate must then be a state of that name.
struct PathCoordinates {
    position: DMatrix<f64>,
    rate: DMatrix<f64>,
}

impl PathCoordinates {
    fn new(
        model: &dyn GearModel,
        coords: &[String],
        a: &DMatrix<f64>,
        state_names: &[String],
    ) -> Result<Self, String> {
        let n = state_names.len();
        let row_of_a = |s: usize| a.row(s).clone_owned();
        let unit = |s: usize| {
            let mut r = nalgebra::RowDVector::<f64>::zeros(n);
            r[s] = 1.0;
            r
        };
        let (names, all) = match model.derivation() {
            Some(r) => derivation_coordinates(model, r, &row_of_a, &unit, n)?,
            None => {
                let mut p = DMatrix::zeros(coords.len(), n);
                let mut v = DMatrix::zeros(coords.len(), n);
                for (i, c) in coords.iter().enumerate() {
                    let s = state_names
                        .iter()
                        .position(|x| x == c)
                        .ok_or_else(|| format!("a state for the coordinate '{c}'"))?;
                    let d = state_names.iter().position(|x| *x == format!("d_{c}"));
                    p.set_row(i, &unit(s));
                    v.set_row(i, &d.map_or_else(|| row_of_a(s), unit));
                }
                (
                    coords.to_vec(),
                    PathCoordinates {
                        position: p,
                        rate: v,
                    },
                )
            }
        };
        let mut p = DMatrix::zeros(coords.len(), n);
        let mut v = DMatrix::zeros(coords.len(), n);
        for (i, c) in coords.iter().enumerate() {
            let j = names
                .iter()
                .position(|x| x == c)
                .ok_or_else(|| format!("the coordinate '{c}'"))?;
            p.set_row(i, &all.position.row(j));
            v.set_row(i, &all.rate.row(j));
        }
        Ok(PathCoordinates {
            position: p,
            rate: v,
        })
    }
}

/// Every coordinate of a run-time derivation as rows over the state (see [`PathCoordinates`]).
fn derivation_coordinates(
    model: &dyn GearModel,
    r: &model_spec::Reduced,
    row_of_a: &dyn Fn(usize) -> nalgebra::RowDVector<f64>,
    unit: &dyn Fn(usize) -> nalgebra::RowDVector<f64>,
    n: usize,
) -> Result<(Vec<String>, PathCoordinates), String> {
    use model_spec::expr::{Expr, Sym};
    let sys = &r.system;
    let base: Vec<f64> = sys.params[..sys.n_base]
        .iter()
        .map(|p| {
            model
                .get(&p.name)
                .ok_or_else(|| format!("parameter '{}'", p.name))
        })
        .collect::<Result<_, _>>()?;
    let params = sys.param_values(&base);
    let m = sys.coords.len();
    let mut position: Vec<Option<nalgebra::RowDVector<f64>>> = vec![None; m];
    let mut rate: Vec<Option<nalgebra::RowDVector<f64>>> = vec![None; m];
    for (c, [q, d]) in r.state_of.iter().enumerate() {
        if let Some(q) = *q {
            position[c] = Some(unit(q));
            rate[c] = Some(d.map_or_else(|| row_of_a(q), unit));
        }
    }
    // An eliminated coordinate's solution is linear in the others: its row is the solution
    // evaluated with each coordinate replaced by its row's k-th entry, for every state k.
    for (c, solution) in &r.eliminated {
        let mut p = nalgebra::RowDVector::<f64>::zeros(n);
        let mut v = nalgebra::RowDVector::<f64>::zeros(n);
        for k in 0..n {
            let at = |rows: &[Option<nalgebra::RowDVector<f64>>]| -> Result<f64, String> {
                // A symbol left unreplaced (a coordinate with no row yet, a rate) leaves the
                // solution non-constant: an error, never a guess.
                let e = solution.subst(&|s: &Sym| match *s {
                    Sym::Param(i) => Some(Expr::from_f64(params[i as usize])),
                    Sym::Coord(j, 0) => rows[j as usize].as_ref().map(|row| Expr::from_f64(row[k])),
                    _ => None,
                });
                match e.as_const() {
                    Some(x) => Ok(x.to_f64()),
                    _ => Err(format!(
                        "the solution of the eliminated '{}'",
                        sys.coords[*c].name
                    )),
                }
            };
            p[k] = at(&position)?;
            v[k] = at(&rate)?;
        }
        position[*c] = Some(p);
        rate[*c] = Some(v);
    }
    let mut position: Vec<nalgebra::RowDVector<f64>> = position
        .into_iter()
        .enumerate()
        .map(|(c, row)| row.ok_or_else(|| format!("the coordinate '{}'", sys.coords[c].name)))
        .collect::<Result<_, _>>()?;
    let mut rate: Vec<nalgebra::RowDVector<f64>> = rate
        .into_iter()
        .map(|row| row.expect("every coordinate with a position has a rate"))
        .collect();
    for ch in r.changes.iter().rev() {
        for (i, w) in &ch.relative {
            let w = w.to_f64();
            position[*i] = &position[*i] + &position[ch.pivot] * w;
            rate[*i] = &rate[*i] + &rate[ch.pivot] * w;
        }
    }
    Ok((
        sys.coords.iter().map(|c| c.name.clone()).collect(),
        PathCoordinates {
            position: DMatrix::from_rows(&position),
            rate: DMatrix::from_rows(&rate),
        },
    ))
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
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
    let (coords, path) = strut_path(device, &value).map_err(|e| missing(&e))?;
    if path.iter().any(|e| !e.coefficient.is_finite()) {
        return Err(missing("a finite value of every device parameter"));
    }
    let (i_psi, m1, e, f_a, f_a1, i_phi, m_f) = (
        p("I_psi_tot")?,
        p("m1")?,
        p("e")?,
        p("f_a")?,
        p("f_a1")?,
        p("I_phi")?,
        p("m_f")?,
    );
    let (k_phi, k_v, s, tau1, zeta) = (p("k_phi")?, p("k_v")?, p("s")?, p("tau1")?, p("zeta_n")?);
    let (c_psi, c_phi, c_fa, c_ma, r) = (p("c_psi")?, p("c_phi")?, p("C_Fa")?, p("C_Ma")?, p("r")?);
    let h = experiment.time_history_of(model, SAMPLES)?;
    let names = h.names();
    let at = |n: &str| names.iter().position(|x| *x == n).ok_or_else(|| missing(n));
    let (eta, phi, alpha) = (at("eta")?, at("phi")?, at("alpha")?);
    let (d_psi, d_eta, d_phi) = (at("d_psi")?, at("d_eta")?, at("d_phi")?);
    let a = model.state_matrix()?;
    let state_names: Vec<String> = names.iter().map(|n| n.to_string()).collect();
    let coordinates =
        PathCoordinates::new(model, &coords, &a, &state_names).map_err(|e| missing(&e))?;
    let apply = |m: &DMatrix<f64>, x: &[f64]| -> Vec<f64> {
        (0..m.nrows())
            .map(|i| (0..m.ncols()).map(|j| m[(i, j)] * x[j]).sum())
            .collect()
    };
    let rates = |x: &[f64]| apply(&coordinates.rate, x);
    let positions = |x: &[f64]| apply(&coordinates.position, x);
    let stored = |x: &[f64]| {
        let (dp, de, dh) = (x[d_psi], x[d_eta], x[d_phi]);
        let (q, v) = (positions(x), rates(x));
        let t = 0.5 * i_psi * dp * dp
            + m1 * e * f_a * dp * de
            + 0.5 * i_phi * (dh + f_a1 * de).powi(2)
            + 0.5 * m_f * de * de;
        let strut = 0.5 * s * (f_a1 * x[eta] + x[phi]);
        let gear_v = 0.5 * k_phi * x[phi].powi(2)
            + k_v * strut * strut
            + 0.5 * m_f * tau1 * tau1 * x[eta].powi(2);
        let path_energy: f64 = path
            .iter()
            .map(|el| match el.kind {
                ElementKind::Spring => 0.5 * el.coefficient * dot(&el.stretch, &q).powi(2),
                ElementKind::Inerter => 0.5 * el.coefficient * dot(&el.stretch, &v).powi(2),
                ElementKind::Damper => 0.0,
            })
            .sum();
        t + gear_v + path_energy
    };
    let mut series = [Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new()];
    let states: Vec<Vec<f64>> = (0..h.len()).filter_map(|i| h.sample(i)).collect();
    for x in &states {
        let (dp, de, dh) = (x[d_psi], x[d_eta], x[d_phi]);
        let v = rates(x);
        let device_power: f64 = path
            .iter()
            .filter(|el| el.kind == ElementKind::Damper)
            .map(|el| el.coefficient * dot(&el.stretch, &v).powi(2))
            .sum();
        series[0].push(device_power);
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
