//! First-order states with explicit rate laws and tyres with force laws: the linear force
//! law is the linear tyre exactly, a saturating law and a rate law match right-hand sides
//! written by hand, and the misuses are typed errors.

use model_spec::SpecError;
use model_spec::spec::{ElementKind, Origin, Spec, Tyre, ex};

fn gear(tyre: Tyre) -> Spec {
    let mut s = Spec::new("G");
    for (n, v) in [
        ("I", 2.0),
        ("m", 5.0),
        ("k", 300.0),
        ("k_y", 900.0),
        ("e", 0.1),
        ("a", 0.05),
        ("V", 20.0),
        ("sigma", 0.3),
        ("C_Fa", 4.0e3),
        ("C_Ma", 60.0),
        ("a_s", 0.08),
    ] {
        s.param(n, v);
    }
    s.coords(&["psi", "y"]);
    s.add(ElementKind::Mass {
        m: ex("I"),
        on: ex("psi"),
    });
    s.add(ElementKind::Mass {
        m: ex("m"),
        on: ex("y"),
    });
    s.add(ElementKind::Spring {
        k: ex("k"),
        on: ex("psi"),
    });
    s.add(ElementKind::Spring {
        k: ex("k_y"),
        on: ex("y"),
    });
    s.add(ElementKind::Tyre(tyre));
    s
}

fn tyre() -> Tyre {
    Tyre {
        state: "alpha".into(),
        count: Some(ex("2")),
        relaxation: Some(ex("sigma")),
        speed: Some(ex("V")),
        half_contact: Some(ex("a")),
        lateral: None,
        aligning: None,
        lateral_force: None,
        aligning_moment: None,
    }
}

const BASE: [f64; 11] = [
    2.0, 5.0, 300.0, 900.0, 0.1, 0.05, 20.0, 0.3, 4.0e3, 60.0, 0.08,
];

#[test]
fn the_linear_force_law_is_the_linear_tyre() {
    let slopes = gear(Tyre {
        lateral: Some((ex("C_Fa"), ex("y + e * psi"))),
        aligning: Some((ex("C_Ma"), ex("psi"))),
        ..tyre()
    });
    let laws = gear(Tyre {
        lateral_force: Some((ex("C_Fa * alpha"), ex("y + e * psi"))),
        aligning_moment: Some((ex("C_Ma * alpha"), ex("psi"))),
        ..tyre()
    });
    let (a, b) = (
        model_spec::derive(&slopes).unwrap(),
        model_spec::derive(&laws).unwrap(),
    );
    assert!(a.is_linear() && b.is_linear());
    // The same canonical expressions, so exactly the same A.
    assert_eq!(
        a.rates
            .iter()
            .map(|r| r.clone().unwrap())
            .collect::<Vec<_>>(),
        b.rates
            .iter()
            .map(|r| r.clone().unwrap())
            .collect::<Vec<_>>()
    );
    assert_eq!(a.state_matrix_at(&BASE), b.state_matrix_at(&BASE));
}

#[test]
fn a_saturating_tyre_matches_the_hand_rhs() {
    let s = gear(Tyre {
        lateral_force: Some((ex("C_Fa * a_s * tanh(alpha / a_s)"), ex("y + e * psi"))),
        aligning_moment: Some((ex("C_Ma * a_s * tanh(alpha / a_s)"), ex("psi"))),
        ..tyre()
    });
    let red = model_spec::derive(&s).unwrap();
    assert!(!red.is_linear());
    assert_eq!(red.state_names(), ["psi", "y", "d_psi", "d_y", "alpha"]);
    let [i, m, k, k_y, e, a, v, sigma, cf, cm, a_s] = BASE;
    for x in [[0.01, -0.02, 0.3, -0.5, 0.05], [-0.2, 0.1, -1.0, 2.0, -0.3]] {
        let [psi, y, w, u, alpha] = x;
        // By hand: F = C_Fa a_s tanh(α/a_s), M = C_Ma a_s tanh(α/a_s), two tyres at
        // y_c = y + e ψ with heading h = ψ: Q_ψ = −2 (e F + M), Q_y = −2 F;
        // σ α̇ + V α = V ψ + (u + e w) − a w.
        let f = cf * a_s * (alpha / a_s).tanh();
        let mz = cm * a_s * (alpha / a_s).tanh();
        let want = [
            w,
            u,
            (-k * psi - 2.0 * (e * f + mz)) / i,
            (-k_y * y - 2.0 * f) / m,
            (v * psi + u + e * w - a * w - v * alpha) / sigma,
        ];
        let got = red.rhs_at(&BASE, 0.0, &x).unwrap();
        for (g, w) in got.iter().zip(want) {
            assert!(
                (g - w).abs() <= 1e-13 * w.abs().max(1.0),
                "{got:?} vs {want:?}"
            );
        }
    }
}

#[test]
fn a_rate_law_gives_a_first_order_state() {
    // ψ̈ = −k ψ − c λ / I … with λ̇ = V sin ψ − (V/σ) λ cos ψ + dot(psi): three states.
    let mut s = Spec::new("R");
    for (n, v) in [
        ("I", 2.0),
        ("k", 50.0),
        ("c", 3.0),
        ("V", 10.0),
        ("sigma", 0.4),
    ] {
        s.param(n, v);
    }
    s.coords(&["psi"]);
    s.add(ElementKind::Mass {
        m: ex("I"),
        on: ex("psi"),
    });
    s.add(ElementKind::Spring {
        k: ex("k"),
        on: ex("psi"),
    });
    s.add(ElementKind::Force {
        value: ex("-c * atan(lam / sigma)"),
        coord: "psi".into(),
        coord_origin: Origin(0),
    });
    s.add(ElementKind::Rate {
        state: "lam".into(),
        state_origin: Origin(0),
        rate: ex("V * sin(psi) - V / sigma * lam * cos(psi) + dot(psi)"),
    });
    let red = model_spec::derive(&s).unwrap();
    assert_eq!(red.state_names(), ["psi", "d_psi", "lam"]);
    let (i, k, c, v, sigma) = (2.0, 50.0, 3.0, 10.0, 0.4);
    let x = [0.3f64, -0.7, 0.05];
    let got = red.rhs_at(&[i, k, c, v, sigma], 0.0, &x).unwrap();
    let want = [
        x[1],
        (-k * x[0] - c * (x[2] / sigma).atan()) / i,
        v * x[0].sin() - v / sigma * x[2] * x[0].cos() + x[1],
    ];
    for (g, w) in got.iter().zip(want) {
        assert!(
            (g - w).abs() <= 1e-14 * w.abs().max(1.0),
            "{got:?} vs {want:?}"
        );
    }

    // Its own rate in its law is an error at the state.
    let mut bad = s.clone();
    bad.add(ElementKind::Rate {
        state: "mu".into(),
        state_origin: Origin(7),
        rate: ex("-dot(mu)"),
    });
    assert_eq!(
        model_spec::derive(&bad).unwrap_err(),
        SpecError::RateUsesItself {
            state: "mu".into(),
            origin: Origin(7)
        }
    );
    // A rate state's name is in the one namespace.
    let mut dup = s.clone();
    dup.add(ElementKind::Rate {
        state: "psi".into(),
        state_origin: Origin(8),
        rate: ex("1"),
    });
    assert!(matches!(
        model_spec::derive(&dup),
        Err(SpecError::Duplicate { .. })
    ));
}

#[test]
fn a_tyre_with_both_forms_of_a_law_is_an_error() {
    let s = gear(Tyre {
        lateral: Some((ex("C_Fa"), ex("y"))),
        lateral_force: Some((ex("C_Fa * alpha"), ex("y"))),
        ..tyre()
    });
    assert!(matches!(
        model_spec::derive(&s),
        Err(SpecError::TyreLawTwice {
            field: "lateral_force",
            ..
        })
    ));
}
