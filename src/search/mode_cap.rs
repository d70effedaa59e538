//! The search's bound on the device's fastest mode: a gear model wrapper that refuses element
//! values whose state matrix has a mode faster than a cap.
//!
//! **Why.** The exact propagator splits the window T into n ≈ T ρ(A) / θ_max steps (ρ the
//! spectral radius, θ_max = 1), so the cost of one evaluation grows with the fastest mode. The
//! corners of the log box make modes far above the gear's (the cap refused 1.7 % of the
//! evaluations of an N ≤ 5 search); e.g. a spring of 10⁸ N m/rad on an inerter of 1 kg m²
//! rings at 10⁴ rad/s. The gear's own modes with the paper's devices are below about
//! 3·10² s⁻¹ (the S2 optimum's fastest is a 49 Hz mode, |λ| ≈ 3.1·10² s⁻¹). Towards such a
//! corner the element that sets the fast mode becomes, over the gear's time scales, rigid
//! (or absent): the device tends to its *limit network*, the network with that element
//! shorted (or removed), which the enumeration holds and the search optimises on its own.
//! Refusing modes above the cap (thirty times the gear's) thus keeps every behaviour the
//! search can rank, up to that limit, and drops the cost of resolving a microsecond time
//! scale over a 0.5 s window. A device whose optimum sits at the cap is reported with its
//! values, which show it (an element at the edge of what the cap allows).
//!
//! A refused point is a model error, so the optimisers see it as infeasible (ψ_peak = ∞),
//! never as optimal; the number of refused evaluations is counted and reported per network.

use crate::gear::model::{GearModel, ModelError, Output};
use nalgebra::DMatrix;
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Default cap on |λ| of the gear-with-device state matrix (s⁻¹): 10⁴, about thirty times the
/// fastest mode of the gear with the paper's devices (≈ 3·10² s⁻¹).
pub const DEFAULT_MAX_MODE_RATE: f64 = 1e4;

/// A model whose state matrix is refused when its spectral radius exceeds `max_rate`.
#[derive(Debug)]
pub struct ModeCapped {
    inner: Box<dyn GearModel>,
    max_rate: f64,
    refused: Arc<AtomicUsize>,
}

impl ModeCapped {
    /// Wraps `inner` with the cap `max_rate` (s⁻¹).
    pub fn new(inner: Box<dyn GearModel>, max_rate: f64) -> Self {
        ModeCapped {
            inner,
            max_rate,
            refused: Arc::new(AtomicUsize::new(0)),
        }
    }

    /// How many state matrices this model and its clones have refused.
    pub fn refused(&self) -> usize {
        self.refused.load(Ordering::Relaxed)
    }
}

/// The spectral radius of the n × n row-major matrix `a` (∞ if an eigenvalue is not finite).
pub fn spectral_radius(a: &[f64], n: usize) -> f64 {
    let m = DMatrix::from_row_slice(n, n, a);
    m.complex_eigenvalues()
        .iter()
        .map(|z| z.norm())
        .fold(0.0, |r: f64, x| {
            if x.is_finite() {
                r.max(x)
            } else {
                f64::INFINITY
            }
        })
}

impl GearModel for ModeCapped {
    fn name(&self) -> String {
        self.inner.name()
    }
    fn param_names(&self) -> Vec<String> {
        self.inner.param_names()
    }
    fn get(&self, name: &str) -> Option<f64> {
        self.inner.get(name)
    }
    fn set(&mut self, name: &str, value: f64) -> Result<(), ModelError> {
        self.inner.set(name, value)
    }
    fn state_names(&self) -> Vec<String> {
        self.inner.state_names()
    }
    fn state_count(&self) -> usize {
        self.inner.state_count()
    }
    fn state_matrix_into(&self, a: &mut [f64]) -> Result<(), ModelError> {
        self.inner.state_matrix_into(a)?;
        let rate = spectral_radius(a, self.inner.state_count());
        if rate > self.max_rate {
            self.refused.fetch_add(1, Ordering::Relaxed);
            return Err(ModelError::StateMatrix {
                model: self.inner.name(),
                why: format!(
                    "its fastest mode, {rate:.3e} 1/s, is above the search's cap of {:.3e} 1/s",
                    self.max_rate
                ),
            });
        }
        Ok(())
    }
    fn initial_state(&self) -> Vec<f64> {
        self.inner.initial_state()
    }
    fn initial_state_is_given(&self) -> bool {
        self.inner.initial_state_is_given()
    }
    fn outputs(&self) -> Vec<Output> {
        self.inner.outputs()
    }
    fn boxed_clone(&self) -> Box<dyn GearModel> {
        Box::new(ModeCapped {
            inner: self.inner.boxed_clone(),
            max_rate: self.max_rate,
            refused: Arc::clone(&self.refused),
        })
    }
}
