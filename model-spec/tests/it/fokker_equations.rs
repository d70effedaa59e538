//! The Fokker 100 gear built at run time with model-spec: Lagrange's equations must match
//! docs/model.md eqs 6–10 term by term. The expected coefficients below are typed from docs/model.md,
//! independently of the engine; they are compared at random parameter points.

use model_spec::expr::Sym;
use model_spec::lagrange::System;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::fokker_layouts;
use fokker_layouts::{NAMES, fokker};

/// Symbols of the equations: (coordinate name, derivative order).
const SYMS: [(&str, u8); 15] = [
    ("psi", 0),
    ("eta", 0),
    ("phi", 0),
    ("alpha", 0),
    ("eps", 0),
    ("psi", 1),
    ("eta", 1),
    ("phi", 1),
    ("alpha", 1),
    ("eps", 1),
    ("psi", 2),
    ("eta", 2),
    ("phi", 2),
    ("alpha", 2),
    ("eps", 2),
];

/// docs/model.md's coefficients of equation `eq` (6–10; 10 is the node equation of ε with
/// F_d = b ε̈ + c ε̇ + k ε substituted, eq 6 with F_d = k_ψ (ψ − ε) from eq 10) on symbol `sym`.
/// Eq 9 is taken with the opposite overall sign (σ α̇ + …), as the engine writes it.
fn expected(eq: u8, sym: (&str, u8), p: &dyn Fn(&str) -> f64, inerter: bool) -> f64 {
    let om = p("V") / p("r");
    let g = 2.0 * p("I_yb") * om;
    let kv = 0.5 * p("k_v") * p("s").powi(2);
    let f1 = p("f_a1");
    match (eq, sym) {
        (6, ("psi", 2)) => p("I_psi_tot"),
        (6, ("eta", 2)) => p("m1") * p("e") * p("f_a"),
        (6, ("psi", 1)) => p("c_psi"),
        (6, ("eta", 1)) => -g * f1,
        (6, ("phi", 1)) => -g,
        (6, ("psi", 0)) => p("k_psi"),
        (6, ("eps", 0)) => -p("k_psi"),
        (6, ("alpha", 0)) => 2.0 * (p("e") * p("C_Fa") + p("C_Ma")),
        (7, ("eta", 2)) => p("m_f") + p("I_phi") * f1 * f1,
        (7, ("psi", 2)) => p("m1") * p("e") * p("f_a"),
        (7, ("phi", 2)) => p("I_phi") * f1,
        (7, ("psi", 1)) => g * f1,
        (7, ("eta", 1)) => 2.0 * p("m_f") * p("zeta_n") * p("tau1"),
        (7, ("eta", 0)) => p("tau1").powi(2) * p("m_f") + kv * f1 * f1,
        (7, ("phi", 0)) => kv * f1,
        (7, ("alpha", 0)) => 2.0 * p("C_Fa") * (p("f_a") + p("r") * f1),
        (8, ("phi", 2)) => p("I_phi"),
        (8, ("eta", 2)) => p("I_phi") * f1,
        (8, ("psi", 1)) => g,
        (8, ("phi", 1)) => p("c_phi"),
        (8, ("phi", 0)) => p("k_phi") + kv,
        (8, ("eta", 0)) => kv * f1,
        (8, ("alpha", 0)) => 2.0 * p("r") * p("C_Fa"),
        (9, ("alpha", 1)) => p("sigma"),
        (9, ("alpha", 0)) => p("V"),
        (9, ("psi", 0)) => -p("V"),
        (9, ("eta", 1)) => -(p("f_a") + p("r") * f1),
        (9, ("phi", 1)) => -p("r"),
        (9, ("psi", 1)) => -(p("e") - p("a")),
        (10, ("eps", 2)) if inerter => p("b"),
        (10, ("eps", 1)) => p("c"),
        (10, ("eps", 0)) => p("k") + p("k_psi"),
        (10, ("psi", 0)) => -p("k_psi"),
        _ => 0.0,
    }
}

#[test]
fn lagrange_equations_match_model_md_eqs_6_to_10() {
    let mut rng = ChaCha8Rng::seed_from_u64(6);
    for inerter in [false, true] {
        let sys = System::build(&fokker(inerter)).unwrap();
        let eqs = sys.equations();
        let coord = |n: &str| sys.coords.iter().position(|c| c.name == n).unwrap();
        let eq_of = [
            (6u8, "psi"),
            (7, "eta"),
            (8, "phi"),
            (9, "alpha"),
            (10, "eps"),
        ];
        for _draw in 0..20 {
            let base: Vec<f64> = (0..NAMES.len())
                .map(|_| rng.random_range(0.5..2.0))
                .collect();
            let vals = sys.param_values(&base);
            let p = |n: &str| base[NAMES.iter().position(|x| *x == n).unwrap()];
            let env_p = |s: &Sym| match s {
                Sym::Param(i) => vals[*i as usize],
                _ => 0.0,
            };
            let state: Vec<f64> = (0..SYMS.len())
                .map(|_| rng.random_range(-1.0..1.0))
                .collect();
            for (eq, name) in eq_of {
                let e = &eqs[coord(name)];
                let mut total = 0.0;
                for (k, sym) in SYMS.iter().enumerate() {
                    let s = Sym::Coord(coord(sym.0) as u32, sym.1);
                    let got = e.diff(s).eval(&env_p);
                    let want = expected(eq, *sym, &p, inerter);
                    // Coefficients are sums of a few products of O(1) numbers: 1e-12 relative
                    // allows for rounding only.
                    assert!(
                        (got - want).abs() <= 1e-12 * (1.0 + want.abs()),
                        "eq {eq} coefficient of {sym:?}: got {got}, docs/model.md {want}"
                    );
                    total += want * state[k];
                }
                // No other terms: the equation at a random state equals the sum of the
                // expected linear terms.
                let env = |s: &Sym| match s {
                    Sym::Param(i) => vals[*i as usize],
                    Sym::Coord(i, o) => SYMS
                        .iter()
                        .position(|(n, k)| coord(n) == *i as usize && k == o)
                        .map_or(f64::NAN, |k| state[k]),
                    Sym::Time => f64::NAN,
                };
                let got = e.eval(&env);
                assert!(
                    (got - total).abs() <= 1e-11 * (1.0 + total.abs()),
                    "eq {eq}: {got} vs {total}"
                );
            }
        }
    }
}

#[test]
fn state_counts_follow_the_device() {
    // Default/S1: eps is a massless damped node, first order: 8 states; S2: 9.
    let s1 = model_spec::derive(&fokker(false)).unwrap();
    assert_eq!(
        s1.state_names(),
        [
            "psi", "eta", "phi", "d_psi", "d_eta", "d_phi", "alpha", "eps"
        ]
    );
    assert!(s1.is_linear());
    let s2 = model_spec::derive(&fokker(true)).unwrap();
    assert_eq!(
        s2.state_names(),
        [
            "psi", "eta", "phi", "eps", "d_psi", "d_eta", "d_phi", "d_eps", "alpha"
        ]
    );
    assert!(s2.is_linear());
}

/// docs/model.md's equations 6–10 typed as text (eq 6 with F_d = k_ψ (ψ − ε), eq 9 multiplied
/// by −1, eq 10 with F_d = b ε̈ + c ε̇ + k ε written as the node equation of ε).
fn typed_equations(inerter: bool) -> [(&'static str, String); 5] {
    let device = if inerter {
        "b*ddot(eps) + c*dot(eps) + k*eps"
    } else {
        "c*dot(eps) + k*eps"
    };
    [
        (
            "psi",
            "I_psi_tot*ddot(psi) + m1*e*f_a*ddot(eta) + c_psi*dot(psi) - 2*I_yb*Omega*(f_a1*dot(eta) + dot(phi)) \
             + k_psi*(psi - eps) + 2*(e*C_Fa + C_Ma)*alpha"
                .into(),
        ),
        (
            "eta",
            "(m_f + I_phi*f_a1^2)*ddot(eta) + m1*e*f_a*ddot(psi) + I_phi*f_a1*ddot(phi) + 2*I_yb*Omega*f_a1*dot(psi) \
             + 2*m_f*zeta_n*tau1*dot(eta) + tau1^2*m_f*eta + 2*C_Fa*(f_a + r*f_a1)*alpha \
             + 1/2*k_v*s^2*f_a1*(f_a1*eta + phi)"
                .into(),
        ),
        (
            "phi",
            "I_phi*(ddot(phi) + f_a1*ddot(eta)) + 2*I_yb*Omega*dot(psi) + c_phi*dot(phi) + k_phi*phi \
             + 2*r*C_Fa*alpha + 1/2*k_v*s^2*(f_a1*eta + phi)"
                .into(),
        ),
        ("alpha", "-(-sigma*dot(alpha) + V*(psi - alpha) + (f_a + r*f_a1)*dot(eta) + r*dot(phi) + (e - a)*dot(psi))".into()),
        ("eps", format!("{device} - k_psi*(psi - eps)")),
    ]
}

#[test]
fn lagrange_equations_equal_model_md_symbolically() {
    for inerter in [false, true] {
        let sys = System::build(&fokker(inerter)).unwrap();
        let eqs = sys.equations();
        for (coord, text) in typed_equations(inerter) {
            let i = sys.coords.iter().position(|c| c.name == coord).unwrap();
            let typed = sys.expr(&text).unwrap();
            let diff = eqs[i].sub(&typed);
            // Canonical forms: equal polynomials are structurally equal, so the difference is
            // exactly zero, term by term.
            assert!(
                diff.is_zero(),
                "equation of {coord}: derived − docs/model.md = {}",
                diff.to_text(&|s| sys.sym_name(s))
            );
        }
    }
}
