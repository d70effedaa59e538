//! Why the inerter helps (`shimmy explain`): the response of the Fokker gear taken apart by
//! mode, the device's admittance, and where the energy goes.
//!
//! - **Modes** ([`modes`]): with A = V Λ V⁻¹, ψ(t) = Σₖ wₖ Re(rₖ e^{λₖ t}) (one term per real
//!   eigenvalue, wₖ = 1, and per conjugate pair, wₖ = 2; the residues rₖ from the solver's
//!   `ModalDecomposition::output_terms`). Mode k's share of ψ_peak is its term at the peak time
//!   over ψ there (the shares sum to 1); its share of ψ(t) is its L² norm over the window
//!   over the sum of the modes' L² norms.
//! - **Admittance** ([`admittance`]): Y(jω) = torque / relative angular velocity of the device:
//!   k/(jω) for a spring, c for a damper, jωb for an inerter; parallel elements add
//!   admittances, series elements add impedances 1/Y. A phase of −90° is spring-like, 0°
//!   damper-like, +90° inerter-like.
//! - **Energy** ([`energy`]): along the exact response, the power of every damper
//!   (c ė² for a damper on stretch e; the device's elements from its network, any topology),
//!   the power of the tyre forces
//!   P_tyre = −2 α (C_Fα ẏ_c + C_Mα ψ̇), y_c = (f_a + r f_a′) η + r φ + e ψ, integrated by
//!   Simpson's rule; with the stored energy E = T + V, E(t) − E(0) = W_tyre − D (the
//!   gyroscopic coupling does no work). The initial state α(0) = 0.1 rad stores no energy
//!   (α is a first-order tyre state), so all the energy the dampers take comes through the
//!   tyre.
//!
//! [`report`] writes `explain.md` (sentences generated from the numbers) and the figures;
//! the CLI command is `crate::cli::explain`.

pub mod admittance;
pub mod energy;
pub mod modes;
pub mod report;

use crate::gear::model::ModelError;
use crate::study::experiment::ExperimentError;

/// Why `shimmy explain` failed; one line naming what failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ExplainError {
    /// The shared parameter options were rejected; the message is theirs.
    #[error("{0}")]
    Input(String),
    /// The model could not be built or set.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// The model could not be evaluated.
    #[error(transparent)]
    Experiment(#[from] ExperimentError),
    /// The state matrix has no usable eigen-decomposition (defective or nearly so).
    #[error("{device}: no modal decomposition ({why})")]
    NoModes {
        /// The device.
        device: String,
        /// Why.
        why: String,
    },
    /// The model lacks a state or parameter the energy balance needs.
    #[error("{device}: the energy balance needs '{name}', which the model does not have")]
    Missing {
        /// The device.
        device: String,
        /// The state or parameter.
        name: String,
    },
    /// A figure could not be drawn (a value it cannot show); nothing was written.
    #[error("{file}: cannot draw the figure ({why}); no file was written")]
    Figure {
        /// The figure's file name.
        file: String,
        /// Why.
        why: String,
    },
    /// A file could not be written.
    #[error("{path}: {why}")]
    Io {
        /// The file.
        path: String,
        /// The error.
        why: String,
    },
}
