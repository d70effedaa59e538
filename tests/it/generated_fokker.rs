//! The generated Fokker 100 models against the hand-written reference (`tests/common/hand.rs`, typed
//! from docs/model.md's equations independently of the spec and the macro).

use crate::hand;
use nalgebra::DMatrix;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use shimmy::gear::params::state_names;
use shimmy::gear::{
    Fokker100Default, Fokker100DefaultParams, Fokker100S1, Fokker100S1Params, Fokker100S2,
    Fokker100S2Params,
};
use shimmy::gear::{GearParams, Layout};
use solver::{OdeModel, StateNames};

/// Relative agreement demanded of every entry: both sides evaluate the same closed-form
/// coefficients in f64 (the generated one from the symbolic adjugate of the 3×3 mass
/// matrix, the hand one from nalgebra's numeric inverse), so only rounding separates them.
const REL: f64 = 1e-12;

fn set_all(set: &mut dyn FnMut(&str, f64) -> bool, p: &GearParams) {
    for (name, value) in p.values() {
        if !set(name, value) {
            // Only the inerter's b may be absent (Default and S1 have no inerter).
            assert_eq!(name, "b", "generated params lack {name}");
            assert_eq!(value, 0.0, "b must be zero for a layout without inerter");
        }
    }
}

fn generated(p: &GearParams, layout: Layout) -> (DMatrix<f64>, &'static [&'static str]) {
    match layout {
        Layout::Default => {
            let mut g = Fokker100DefaultParams::default();
            set_all(&mut |n, v| g.set(n, v).is_ok(), p);
            let m = Fokker100Default::new(g).unwrap();
            (
                DMatrix::from_iterator(8, 8, m.state_matrix().iter().copied()),
                m.state_names(),
            )
        }
        Layout::S1 => {
            let mut g = Fokker100S1Params::default();
            set_all(&mut |n, v| g.set(n, v).is_ok(), p);
            let m = Fokker100S1::new(g).unwrap();
            (
                DMatrix::from_iterator(8, 8, m.state_matrix().iter().copied()),
                m.state_names(),
            )
        }
        Layout::S2 => {
            let mut g = Fokker100S2Params::default();
            set_all(&mut |n, v| g.set(n, v).is_ok(), p);
            let m = Fokker100S2::new(g).unwrap();
            (
                DMatrix::from_iterator(9, 9, m.state_matrix().iter().copied()),
                m.state_names(),
            )
        }
    }
}

/// Compares by state name, so the two state orders may differ.
fn compare(p: &GearParams, layout: Layout, what: &str) {
    let (a, names) = generated(p, layout);
    let h = hand::state_matrix(p, layout).unwrap();
    let hn = state_names(layout);
    assert_eq!(names.len(), hn.len(), "{layout}: state count");
    for (i, ni) in names.iter().enumerate() {
        let hi = hn
            .iter()
            .position(|x| x == ni)
            .unwrap_or_else(|| panic!("hand has no state {ni}"));
        for (j, nj) in names.iter().enumerate() {
            let hj = hn.iter().position(|x| x == nj).unwrap();
            let (g, r) = (a[(i, j)], h[(hi, hj)]);
            assert!(
                (g - r).abs() <= REL * r.abs().max(g.abs()),
                "{layout} {what}: A[{ni}, {nj}] generated {g:e} hand {r:e}"
            );
        }
    }
}

fn s2_defaults() -> GearParams {
    // The paper's S2 optimum, as the generated S2's defaults.
    GearParams {
        k: 2.90e6,
        c: 1.50e4,
        b: 318.71,
        ..GearParams::default()
    }
}

#[test]
fn state_matrices_match_hand_at_nominal_parameters() {
    compare(&GearParams::default(), Layout::Default, "nominal");
    compare(&GearParams::default(), Layout::S1, "nominal");
    compare(&s2_defaults(), Layout::S2, "nominal");
}

#[test]
fn state_matrices_match_hand_at_random_parameters() {
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    for draw in 0..100 {
        for layout in Layout::ALL {
            let base = if layout == Layout::S2 {
                s2_defaults()
            } else {
                GearParams::default()
            };
            let mut p = base;
            let mut fields: Vec<(&str, f64)> = base.values().to_vec();
            for (_, v) in fields.iter_mut() {
                *v *= rng.random_range(0.5..2.0);
            }
            for (name, v) in fields {
                let slot = match name {
                    "I_psi_tot" => &mut p.I_psi_tot,
                    "m1" => &mut p.m1,
                    "e" => &mut p.e,
                    "s" => &mut p.s,
                    "f_a" => &mut p.f_a,
                    "f_a1" => &mut p.f_a1,
                    "I_phi" => &mut p.I_phi,
                    "m_f" => &mut p.m_f,
                    "I_yb" => &mut p.I_yb,
                    "r" => &mut p.r,
                    "C_Fa" => &mut p.C_Fa,
                    "C_Ma" => &mut p.C_Ma,
                    "sigma" => &mut p.sigma,
                    "a" => &mut p.a,
                    "F_z0" => &mut p.F_z0,
                    "c_psi" => &mut p.c_psi,
                    "c_phi" => &mut p.c_phi,
                    "k_v" => &mut p.k_v,
                    "k_psi" => &mut p.k_psi,
                    "k_phi" => &mut p.k_phi,
                    "tau1" => &mut p.tau1,
                    "zeta_n" => &mut p.zeta_n,
                    "V" => &mut p.V,
                    "k" => &mut p.k,
                    "c" => &mut p.c,
                    "b" => &mut p.b,
                    other => panic!("unexpected parameter {other}"),
                };
                *slot = v;
            }
            compare(&p, layout, &format!("draw {draw}"));
        }
    }
}

#[test]
fn rhs_is_the_state_matrix_times_x() {
    let m = Fokker100S2::new(Fokker100S2Params::default()).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let x = nalgebra::SVector::<f64, 9>::from_fn(|_, _| rng.random_range(-1.0..1.0));
    let mut dx = nalgebra::SVector::<f64, 9>::zeros();
    OdeModel::rhs(&m, 0.0, &x, &mut dx);
    let want = m.state_matrix() * x;
    // Same products summed in a different order: rounding only.
    assert!((dx - want).norm() <= 1e-12 * want.norm());
    assert_eq!(OdeModel::jacobian(&m, 0.0, &x), m.state_matrix());
}

#[test]
fn generated_api_names_states_and_initial_values() {
    let m = Fokker100S1::new(Fokker100S1Params::default()).unwrap();
    assert_eq!(Fokker100S1::N_STATES, 8);
    assert_eq!(Fokker100S2::N_STATES, 9);
    assert_eq!(Fokker100S1::STATE_NAMES, state_names(Layout::S1));
    let x0 = m.initial_state();
    // docs/model.md's experiment: alpha(0) = 0.1 rad, every other state zero.
    for (i, n) in Fokker100S1::STATE_NAMES.iter().enumerate() {
        assert_eq!(x0[i], if *n == "alpha" { 0.1 } else { 0.0 });
    }
    let mut x = x0;
    Fokker100S1::set_initial(&mut x, "eps", 0.2).unwrap();
    assert_eq!(x[m.state_index("eps").unwrap()], 0.2);
    let err = Fokker100S1::set_initial(&mut x, "alpa", 0.2).unwrap_err();
    assert_eq!(
        err.to_string(),
        "unknown state `alpa`; did you mean `alpha`?"
    );
    assert!(Fokker100S1::equations().contains("first-order form"));
}

#[test]
fn params_reject_bad_values_by_name() {
    let mut p = Fokker100S1Params::default();
    assert_eq!(p.get("k_psi"), Some(6.45e5));
    assert_eq!(p.get("Omega"), None, "derived parameters are not settable");
    let e = p.set("k_pis", 1.0).unwrap_err();
    assert_eq!(
        e.to_string(),
        "unknown parameter `k_pis`; did you mean `k_psi`?"
    );
    let e = p.set("sigma", -1.0).unwrap_err();
    assert_eq!(e.to_string(), "parameter `sigma` must be positive, got -1");
    let e = p.set("e", f64::NAN).unwrap_err();
    assert!(e.to_string().contains("`e` is not finite"));
    p.r = 0.0;
    assert!(Fokker100S1::new(p).is_err(), "r = 0 violates positivity");
    assert_eq!(Fokker100S1Params::PARAM_NAMES.len(), 25);
    assert_eq!(Fokker100S2Params::PARAM_NAMES.len(), 26);
}

#[test]
fn energies_match_model_md() {
    let p = Fokker100S2Params::default();
    let m = Fokker100S2::new(p).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    for _ in 0..20 {
        let x = nalgebra::SVector::<f64, 9>::from_fn(|_, _| rng.random_range(-0.1..0.1));
        let s = |n: &str| x[m.state_index(n).unwrap()];
        let (psi, eta, phi, eps) = (s("psi"), s("eta"), s("phi"), s("eps"));
        let (dpsi, deta, dphi, deps) = (s("d_psi"), s("d_eta"), s("d_phi"), s("d_eps"));
        // docs/model.md, "Read as energies".
        let t = 0.5 * p.I_psi_tot * dpsi * dpsi
            + p.m1 * p.e * p.f_a * dpsi * deta
            + 0.5 * p.m_f * deta * deta
            + 0.5 * p.I_phi * (dphi + p.f_a1 * deta).powi(2)
            + 0.5 * p.b * deps * deps;
        let v = 0.5 * p.tau1 * p.tau1 * p.m_f * eta * eta
            + 0.5 * p.k_phi * phi * phi
            + 2.0 * 0.5 * p.k_v * (p.s / 2.0 * (p.f_a1 * eta + phi)).powi(2)
            + 0.5 * p.k_psi * (psi - eps).powi(2)
            + 0.5 * p.k * eps * eps;
        // Sums of a few positive and mixed-sign products: rounding only.
        assert!(
            (m.kinetic_energy(&x) - t).abs() <= 1e-12 * t.abs().max(1e-12),
            "T"
        );
        assert!(
            (m.potential_energy(&x) - v).abs() <= 1e-12 * v.abs().max(1e-12),
            "V"
        );
    }
}
