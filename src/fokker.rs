//! Building a Fokker 100 gear model for a layout, from either implementation.
//!
//! The study runs on the code generated from the specs in [`crate::gear`]; the hand-written
//! model of [`crate::hand`] is the reference it is checked and benchmarked against. Both sit
//! behind [`GearModel`], an enum over the concrete models (8 states for the default and S1
//! layouts, 9 for S2), and [`with_gear_model!`](crate::with_gear_model) runs the same generic
//! code on whichever one it holds.

use crate::gear::{
    Fokker100Default, Fokker100DefaultParams, Fokker100S1, Fokker100S1Params, Fokker100S2,
    Fokker100S2Params,
};
use crate::gear::{GearParams, Layout};
use crate::hand::{FokkerS1, FokkerS2};
use model_spec::runtime::ParamError;
use solver::StateNames;

/// Which implementation of the model equations runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Backend {
    /// The code generated at compile time from the spec (the product).
    #[default]
    Generated,
    /// The hand-written equations 6–10 (the reference).
    Hand,
}

/// A built gear model of one layout.
#[derive(Debug, Clone)]
pub enum GearModel {
    /// Hand-written, default or S1 layout.
    HandS1(FokkerS1),
    /// Hand-written, S2 layout.
    HandS2(FokkerS2),
    /// Generated, default layout.
    GenDefault(Fokker100Default),
    /// Generated, S1 layout.
    GenS1(Fokker100S1),
    /// Generated, S2 layout.
    GenS2(Fokker100S2),
}

/// Runs `$body` with `$m` bound to the concrete model inside a [`GearModel`].
#[macro_export]
macro_rules! with_gear_model {
    ($model:expr, $m:ident => $body:expr) => {
        match $model {
            $crate::fokker::GearModel::HandS1($m) => $body,
            $crate::fokker::GearModel::HandS2($m) => $body,
            $crate::fokker::GearModel::GenDefault($m) => $body,
            $crate::fokker::GearModel::GenS1($m) => $body,
            $crate::fokker::GearModel::GenS2($m) => $body,
        }
    };
}

/// Builds the model of `layout` with parameters `p`; the error names the offending parameter.
pub fn build(p: &GearParams, layout: Layout, backend: Backend) -> Result<GearModel, String> {
    match (backend, layout) {
        (Backend::Hand, Layout::Default | Layout::S1) => FokkerS1::build(p).map(GearModel::HandS1),
        (Backend::Hand, Layout::S2) => FokkerS2::build(p).map(GearModel::HandS2),
        (Backend::Generated, Layout::Default) => {
            Fokker100Default::build(p).map(GearModel::GenDefault)
        }
        (Backend::Generated, Layout::S1) => Fokker100S1::build(p).map(GearModel::GenS1),
        (Backend::Generated, Layout::S2) => Fokker100S2::build(p).map(GearModel::GenS2),
    }
}

/// The generated parameter struct `$ty` with every field copied from `GearParams` `$p`
/// (both use docs/model.md's names, so a renamed field is a compile error here).
macro_rules! generated_params {
    ($ty:ident, $p:expr $(, $extra:ident)*) => {
        $ty {
            I_psi_tot: $p.I_psi_tot, m1: $p.m1, e: $p.e, s: $p.s, f_a: $p.f_a, f_a1: $p.f_a1,
            I_phi: $p.I_phi, m_f: $p.m_f, I_yb: $p.I_yb, r: $p.r, C_Fa: $p.C_Fa,
            C_Ma: $p.C_Ma, sigma: $p.sigma, a: $p.a, F_z0: $p.F_z0, c_psi: $p.c_psi,
            c_phi: $p.c_phi, k_v: $p.k_v, k_psi: $p.k_psi, k_phi: $p.k_phi, tau1: $p.tau1,
            zeta_n: $p.zeta_n, V: $p.V, k: $p.k, c: $p.c $(, $extra: $p.$extra)*
        }
    };
}

/// Checks `p` against the physical domains the layout's spec declares (`positive`,
/// `nonnegative`, finite), naming the first offending parameter. The spec in
/// [`crate::gear`] is the one place these domains are written.
pub fn check_domains(p: &GearParams, layout: Layout) -> Result<(), String> {
    match layout {
        Layout::Default => generated_params!(Fokker100DefaultParams, p).validate(),
        Layout::S1 => generated_params!(Fokker100S1Params, p).validate(),
        Layout::S2 => generated_params!(Fokker100S2Params, p, b).validate(),
    }
    .map_err(|e| match e {
        // The CLI's wording: names in single quotes, physical meaning stated.
        ParamError::NotPositive { name, value } => {
            format!("parameter '{name}' must be positive (its physical domain), got {value:e}")
        }
        ParamError::Negative { name, value } => {
            format!("parameter '{name}' must be nonnegative (its physical domain), got {value:e}")
        }
        other => other.to_string(),
    })
}

/// A concrete gear model that can be rebuilt from parameters (for sweeps over a parameter,
/// such as the speed in a stability scan).
pub trait GearBuild: Sized {
    /// Builds the model; the error names the offending parameter.
    fn build(p: &GearParams) -> Result<Self, String>;
}

impl GearBuild for FokkerS1 {
    fn build(p: &GearParams) -> Result<Self, String> {
        FokkerS1::new(p).map_err(|e| e.to_string())
    }
}

impl GearBuild for FokkerS2 {
    fn build(p: &GearParams) -> Result<Self, String> {
        FokkerS2::new(p).map_err(|e| e.to_string())
    }
}

impl GearBuild for Fokker100Default {
    fn build(p: &GearParams) -> Result<Self, String> {
        Fokker100Default::new(generated_params!(Fokker100DefaultParams, p))
            .map_err(|e| e.to_string())
    }
}

impl GearBuild for Fokker100S1 {
    fn build(p: &GearParams) -> Result<Self, String> {
        Fokker100S1::new(generated_params!(Fokker100S1Params, p)).map_err(|e| e.to_string())
    }
}

impl GearBuild for Fokker100S2 {
    fn build(p: &GearParams) -> Result<Self, String> {
        Fokker100S2::new(generated_params!(Fokker100S2Params, p, b)).map_err(|e| e.to_string())
    }
}

/// The index of state `name` in `m`'s state vector.
///
/// Every Fokker model has the states psi, eta, phi, alpha and eps; asking for another is a
/// programming error, reported rather than panicking.
pub fn index<M: StateNames + ?Sized>(m: &M, name: &str) -> Result<usize, String> {
    m.state_index(name)
        .ok_or_else(|| format!("the model has no state called '{name}'"))
}

/// Weights of Λ = ½ k_v s (φ + f_a′ η) / F_z0 on the states φ and η.
pub fn lambda_weights(p: &GearParams) -> [(&'static str, f64); 2] {
    let g = 0.5 * p.k_v * p.s / p.F_z0;
    [("phi", g), ("eta", g * p.f_a1)]
}
