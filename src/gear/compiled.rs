//! The Fokker 100 main landing gear (docs/model.md) as `model!` specs, in three device layouts.
//!
//! Every term of docs/model.md's equations 6–10 comes from one line of the spec below:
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

/// Writes the Fokker 100 spec (docs/model.md) with the given device parameters and device
/// network between ε and the ground: `fokker100! { /// doc  Name, device_params { .. }
/// device { .. } }` declares `Name` and `NameParams` through `model!`. The invoking crate
/// needs `model-macros`, `model-spec`, `nalgebra` and `solver` as dependencies.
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

            params {
                I_psi_tot = 72.2315939306741 [kg m^2] positive "total torsional-yaw moment of inertia",
                m1 = 578.9498055237244 [kg] positive "unsprung mass",
                e = 0.02874251606728535 [m] "mechanical trail",
                s = 0.6428572012080882 [m] positive "distance between the two wheels",
                f_a = 1.0 [-] "lateral mode shape at the bottom of the leg",
                f_a1 = 1.4591492732145386 [1/m] "slope of the lateral mode shape (f_a')",
                I_phi = 47.00753974592669 [kg m^2] positive "torsional-roll moment of inertia",
                m_f = 312.0948735740018 [kg] positive "modal mass of the hanging gear",
                I_yb = 11.139723950199873 [kg m^2] positive "polar moment of inertia of wheel, tyre and brake",
                r = 0.4352122184211337 [m] positive "loaded tyre radius",
                C_Fa = 2201717.222391141 [N/rad] positive "lateral force slope per tyre",
                C_Ma = 11034.458005578434 [N m/rad] positive "aligning moment slope per tyre",
                sigma = 0.3732179389176278 [m] positive "relaxation length",
                a = 0.15774941111723714 [m] nonnegative "half contact length",
                F_z0 = 80044.53702872769 [N] positive "static vertical load per tyre",
                c_psi = 1.06e3 [N m s/rad] nonnegative "torsional-yaw damping",
                c_phi = 540.0 [N m s/rad] nonnegative "torsional-roll damping",
                k_v = 8.64e5 [N/m] positive "vertical stiffness of one shock strut",
                k_psi = 6.45e5 [N m/rad] positive "structural torsional stiffness between the sliding member and the device",
                k_phi = 2.15e6 [N m/rad] positive "torsional-roll stiffness",
                tau1 = 72.0 [rad/s] positive "lateral natural frequency (angular; Table 1 prints 72.0 Hz, see the module docs)",
                zeta_n = 0.05 [-] nonnegative "damping ratio of the lateral mode",
                V = 50.0 [m/s] positive "forward speed",
                $($device_params)*
                Omega := V / r [rad/s] "wheel spin rate",
            }

            coordinates {
                psi "torsional yaw of the sliding member about the main-fitting axis [rad]",
                eta "modal coordinate of the first lateral bending mode [m]",
                phi "torsional roll of the wheel axle about the trail [rad]",
            }

            inertia I_psi_tot on psi;
            coupling m1 * e * f_a on psi, eta;
            inertia I_phi on phi + f_a1 * eta;
            modal eta { mass m_f, frequency tau1, damping zeta_n }
            spring k_phi on phi;
            // Two shock struts s/2 either side of the axle centre.
            spring 2 * k_v on s / 2 * (f_a1 * eta + phi);
            damper c_psi on psi;
            damper c_phi on phi;
            // Both wheels spin at Omega: their angular momentum 2 I_yb Omega couples the yaw
            // with the roll of the spin axis.
            gyroscopic 2 * I_yb * Omega couples psi with f_a1 * eta + phi;

            tyre alpha {
                count 2,
                relaxation sigma,
                speed V,
                half_contact a,
                lateral C_Fa at (f_a + r * f_a1) * eta + r * phi + e * psi,
                aligning C_Ma on psi,
            }

            // psi reaches the ground through k_psi in series with the device; the node
            // between them is the paper's eps.
            network psi to ground: spring(k_psi) + node(eps) + ($($device)*);

            initial { alpha = 0.1 }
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
