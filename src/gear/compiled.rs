//! The Fokker 100 main landing gear (docs/model.md) compiled by `model!`, in three device
//! layouts.
//!
//! The gear is written once, in the spec file `src/gear/fokker100-device.shimmy`, which
//! [`fokker100!`](crate::fokker100) reads at compile time with the layout's device in its slot
//! (the same file [`crate::gear::runtime`] fills with any device at run time, and where every
//! default, unit, bound and description lives). Every term of docs/model.md's equations 6–10
//! comes from one line of that spec:
//!
//! | spec line | energy / force | docs/model.md term |
//! |---|---|---|
//! | `inertia I_psi_tot on psi` | T += ½ I_ψtot ψ̇² | I_ψtot ψ̈ (eq 6) |
//! | `coupling m1 * e * f_a on psi, eta` | T += m₁ e f_a ψ̇ η̇ | m₁ e f_a η̈ (6), m₁ e f_a ψ̈ (7) |
//! | `inertia I_phi on phi + f_a1 * eta` | T += ½ I_φ (φ̇ + f_a′ η̇)² | I_φ f_a′² η̈, I_φ f_a′ φ̈ (7); I_φ (φ̈ + f_a′ η̈) (8) |
//! | `modal eta { mass m_f, frequency tau1, damping zeta_n }` | T += ½ m_f η̇², V += ½ τ₁² m_f η², D += ½ (2 m_f ζ_n τ₁) η̇² | m_f η̈, 2 m_f ζ_n τ₁ η̇, τ₁² m_f η (7) |
//! | `spring k_phi on phi` | V += ½ k_φ φ² | k_φ φ (8) |
//! | `spring 2 * k_v on s / 2 * (f_a1 * eta + phi)` | V += 2 · ½ k_v (s/2 (f_a′ η + φ))² (two struts) | ½ k_v s² f_a′ (f_a′ η + φ) (7), ½ k_v s² (f_a′ η + φ) (8) |
//! | `damper c_psi on psi`, `damper c_phi on phi` | D += ½ c_ψ ψ̇² + ½ c_φ φ̇² | c_ψ ψ̇ (6), c_φ φ̇ (8) |
//! | `gyroscopic 2 * I_yb * Omega couples psi with f_a1 * eta + phi` | Q_ψ += 2 I_yb Ω (f_a′ η̇ + φ̇), Q_η −= 2 I_yb Ω f_a′ ψ̇, Q_φ −= 2 I_yb Ω ψ̇ | −2 I_yb Ω (f_a′ η̇ + φ̇) (6), 2 I_yb Ω f_a′ ψ̇ (7), 2 I_yb Ω ψ̇ (8) |
//! | `tyre alpha { .. }` (two tyres) | Q_q = −2 (C_Fα ∂y_c/∂q + C_Mα ∂ψ/∂q) α, y_c = (f_a + r f_a′) η + r φ + e ψ | 2 (e C_Fα + C_Mα) α (6), 2 C_Fα (f_a + r f_a′) α (7), 2 r C_Fα α (8); eq 9 |
//! | `network psi to ground: spring(k_psi) + node(eps) + (device)` | V += ½ k_ψ (ψ − ε)², plus the device between ε and ground | F_d in (6) and eq 10 |
//!
//! The device is `spring(k) | damper(c)` for [`Fokker100Default`] and [`Fokker100S1`]
//! (ε is a massless damped node: a first-order state, 8 states in all) and
//! `spring(k) | damper(c) | inerter(b)` for [`Fokker100S2`] (the inerter gives ε inertia:
//! two states `eps`, `d_eps`, 9 in all).
//!
//! Defaults: Table 1 of docs/model.md and the shipped identified set (`data/identified.json`,
//! found by `shimmy calibrate` from docs/model.md's starting point; see PARAMETERS.md). `tau1 = 72.0` is read as an angular frequency
//! in rad/s although the paper's Table 1 prints "72.0 Hz": docs/model.md ("The reading of τ₁")
//! shows that this reading fits the paper's reported results far better; the other reading
//! is `tau1 = 452.39`. Device defaults: the default damper (k = 1.85e5 N m/rad,
//! c = 7.40e3 N m s/rad) for [`Fokker100Default`] and [`Fokker100S1`] (S1 is the same
//! topology, to be optimised); the paper's reported S2 optimum (k = 2.90e6, c = 1.50e4,
//! b = 318.71 kg m²) for [`Fokker100S2`]. Physical domains, checked at construction by name:
//! masses, inertias, stiffnesses, tyre slopes, lengths r, σ, s, τ₁, V and F_z0 are `positive`;
//! the half contact length a, the structural dampers, ζ and the device's k (and c of S2) are
//! `nonnegative` (a passive device); c of Default and S1 is `positive` (it divides ε̇) and b of
//! S2 too (the inerter is ε's only inertia). Only the trail e and the mode shape f_a, f_a1 may
//! take either sign.

/// The Fokker 100 spec (docs/model.md) with the given device parameters and device network
/// between ε and the ground: `fokker100! { /// doc  Name, device_params { .. } device { .. } }`
/// declares `Name` and `NameParams` through `model!`, which reads the gear from the one spec
/// file `src/gear/fokker100-device.shimmy` at compile time (`include`, its slots
/// `@DEVICE_PARAMS@` and `@DEVICE@` filled with the two groups). The path is the shimmy
/// package's, so the macro works within this package (its library, tests, benches and
/// examples); the invoking code needs `model-macros`, `model-spec`, `nalgebra` and `solver`.
#[macro_export]
macro_rules! fokker100 {
    (
        $(#[doc = $doc:literal])*
        $name:ident,
        device_params { $($device_params:tt)* }
        device { $($device:tt)* }
    ) => {
        ::model_macros::model! {
            $(#[doc = $doc])*
            pub struct $name;

            include "src/gear/fokker100-device.shimmy" {
                DEVICE_PARAMS { $($device_params)* }
                DEVICE { $($device)* }
            }
        }
    };
}

fokker100! {
    /// The Fokker 100 gear with the default shimmy damper: spring ∥ damper,
    /// k = 1.85e5 N m/rad, c = 7.40e3 N m s/rad (docs/model.md). 8 states.
    Fokker100Default,
    device_params {
        k = 1.85e5 [N m/rad] nonnegative "device stiffness",
        c = 7.40e3 [N m s/rad] positive "device damping",
    }
    device { spring(k) | damper(c) }
}

fokker100! {
    /// Layout S1: spring ∥ damper (the topology of the default damper, whose k and c the
    /// study optimises); defaults are the default damper's. 8 states.
    Fokker100S1,
    device_params {
        k = 1.85e5 [N m/rad] nonnegative "device stiffness",
        c = 7.40e3 [N m s/rad] positive "device damping",
    }
    device { spring(k) | damper(c) }
}

fokker100! {
    /// Layout S2: spring ∥ damper ∥ inerter; defaults are the paper's reported S2 optimum
    /// k = 2.90e6 N m/rad, c = 1.50e4 N m s/rad, b = 318.71 kg m². 9 states.
    Fokker100S2,
    device_params {
        k = 2.90e6 [N m/rad] nonnegative "device stiffness",
        c = 1.50e4 [N m s/rad] nonnegative "device damping",
        b = 318.71 [kg m^2] positive "device inertance",
    }
    device { spring(k) | damper(c) | inerter(b) }
}

// The registry of compile-time topologies: one line per `model!` struct puts it behind
// `GearModel` (see `crate::gear::model::Compiled`).
crate::compiled_gear_model! {
    Fokker100Default, Fokker100DefaultParams;
    Fokker100S1, Fokker100S1Params;
    Fokker100S2, Fokker100S2Params;
}
