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
pub use params::{GearParamError, GearParams, Layout};

use model::{Compiled, GearModel, ModelError};

/// The built-in Fokker 100 gear as a [`GearModel`] for a layout preset, with every value of
/// `p` that the layout uses: `default` and `s1` are one topology (spring ∥ damper, the
/// compiled S1 spec), `s2` adds the inerter (the compiled S2 spec).
pub fn preset(layout: Layout, p: &GearParams) -> Result<Box<dyn GearModel>, ModelError> {
    let mut m: Box<dyn GearModel> = match layout {
        Layout::Default | Layout::S1 => Box::new(Compiled::<Fokker100S1>::new()?),
        Layout::S2 => Box::new(Compiled::<Fokker100S2>::new()?),
    };
    let names = m.param_names();
    for (name, value) in p.values() {
        if names.iter().any(|n| n == name) {
            m.set(name, value)?;
        }
    }
    Ok(m)
}
