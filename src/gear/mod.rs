//! The gear models: the built-in Fokker 100 specs compiled by `model!` ([`compiled`]), the
//! same gear with any device derived at run time ([`runtime`], from a device expression
//! parsed by [`device`]), a whole model read from a spec file ([`spec_file`]), and the one abstraction the study runs them through
//! ([`model::GearModel`]).

pub mod compiled;
pub mod device;
pub mod model;
pub mod params;
pub mod runtime;
pub mod spec_file;

pub use compiled::*;
pub use params::{GearParams, Layout};

use model::{Compiled, GearModel, ModelError};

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

/// The built-in Fokker 100 gear as a [`GearModel`] for a layout preset, with every value of
/// `p` that the layout uses: `default` and `s1` are one topology (spring ∥ damper, the
/// compiled S1 spec), `s2` adds the inerter (the compiled S2 spec). The values are checked
/// against the spec's physical domains; the error names the first offending parameter.
pub fn preset(layout: Layout, p: &GearParams) -> Result<Box<dyn GearModel>, ModelError> {
    // One build from all values at once (the optimisers' hot path), not one per `set`.
    Ok(match layout {
        Layout::Default | Layout::S1 => Box::new(Compiled::<Fokker100S1>::with_params(
            generated_params!(Fokker100S1Params, p),
        )?),
        Layout::S2 => Box::new(Compiled::<Fokker100S2>::with_params(generated_params!(
            Fokker100S2Params,
            p,
            b
        ))?),
    })
}
