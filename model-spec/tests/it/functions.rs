//! The functions of the spec language in the symbolic engine: values, canonical forms, the
//! symbolic derivative of every function against central differences away from kinks, the
//! one-sided derivatives at kinks (the convention: their mean), printing and parsing, the
//! CSE program, and the exact Jacobians of a derived model (and of a linear one, where
//! ∂f/∂x must be A).

use model_spec::cse::Program;
use model_spec::expr::{Expr, Func, Sym};
use model_spec::spec::{ElementKind, Spec, SpecExpr, ex};
use model_spec::spec_expr::Func as SpecFunc;

fn x() -> Expr {
    Expr::sym(Sym::Param(0))
}
fn y() -> Expr {
    Expr::sym(Sym::Param(1))
}
fn at(e: &Expr, a: f64, b: f64) -> f64 {
    e.eval(&|s| match s {
        Sym::Param(0) => a,
        Sym::Param(1) => b,
        _ => f64::NAN,
    })
}
fn f(func: Func, args: &[Expr]) -> Expr {
    Expr::apply(func, args)
}

/// Every function applied to composite arguments (so the chain rule is exercised too).
fn cases() -> Vec<(&'static str, Expr)> {
    let u = x().mul(&y()).add(&Expr::from_f64(0.25)); // x y + 1/4
    let v = x().sub(&y().scale(model_spec::expr::Coef::Rat(1, 2)));
    vec![
        ("tan", f(Func::Tan, std::slice::from_ref(&u))),
        ("atan", f(Func::Atan, std::slice::from_ref(&u))),
        ("tanh", f(Func::Tanh, std::slice::from_ref(&u))),
        ("exp", f(Func::Exp, std::slice::from_ref(&u))),
        ("ln", f(Func::Ln, &[x().powi(2).add(&Expr::int(1))])),
        ("abs", f(Func::Abs, std::slice::from_ref(&v))),
        ("sign", f(Func::Sign, std::slice::from_ref(&v)).mul(&x())),
        ("min", f(Func::Min, &[u.clone(), v.clone()])),
        ("max", f(Func::Max, &[u.clone(), v.clone()])),
        ("deadzone", f(Func::Deadzone, &[v.clone(), y().powi(2)])),
        (
            "sin cos sqrt",
            x().sin()
                .mul(&y().cos())
                .add(&y().powi(2).add(&Expr::int(1)).sqrt()),
        ),
    ]
}

/// Points where no argument sits within 1e-3 of a kink of the cases above.
const POINTS: [(f64, f64); 6] = [
    (0.3, 0.7),
    (-0.6, 0.4),
    (1.1, -0.9),
    (-0.2, -1.3),
    (0.05, 0.5),
    (0.8, 0.2),
];

#[test]
fn derivatives_match_central_differences_away_from_kinks() {
    // h = 1e-6: the central difference's error is h² |f‴| / 6 + ε |f| / h ≈ 1e-12 + 2e-10 for
    // these O(1) functions (tan's argument stays below 1.4, away from its pole), so 1e-7
    // (1 + |f′|) bounds it; a wrong rule is off by O(1).
    let h = 1e-6;
    for (name, e) in cases() {
        let (dx, dy) = (e.diff(Sym::Param(0)), e.diff(Sym::Param(1)));
        for (a, b) in POINTS {
            let cx = (at(&e, a + h, b) - at(&e, a - h, b)) / (2.0 * h);
            let cy = (at(&e, a, b + h) - at(&e, a, b - h)) / (2.0 * h);
            let (gx, gy) = (at(&dx, a, b), at(&dy, a, b));
            assert!(
                (gx - cx).abs() <= 1e-7 * (1.0 + cx.abs()),
                "{name}: d/dx at ({a}, {b}) = {gx}, central difference {cx}"
            );
            assert!(
                (gy - cy).abs() <= 1e-7 * (1.0 + cy.abs()),
                "{name}: d/dy at ({a}, {b}) = {gy}, central difference {cy}"
            );
        }
    }
}

#[test]
fn kinks_take_the_mean_of_the_one_sided_derivatives() {
    // One-sided quotients with h = 1e-7 have error h |f″|/2, zero here (every side is linear
    // near the kink), so 1e-9 is rounding only: ε |f| / h ≈ 2e-9 at worst for |f| ≈ 1;
    // 1e-8 bounds it.
    let h = 1e-7;
    let one_sided = |e: &Expr, a: f64, b: f64| {
        let r = (at(e, a + h, b) - at(e, a, b)) / h;
        let l = (at(e, a, b) - at(e, a - h, b)) / h;
        (l, r)
    };
    let d = 0.3;
    let kinks: Vec<(&str, Expr, f64, f64, f64, f64)> = vec![
        // (name, expression, point, expected left slope, expected right slope)
        ("abs at 0", f(Func::Abs, &[x()]), 0.0, 0.0, -1.0, 1.0),
        (
            "deadzone at +d",
            f(Func::Deadzone, &[x(), Expr::from_f64(d)]),
            d,
            0.0,
            0.0,
            1.0,
        ),
        (
            "deadzone at -d",
            f(Func::Deadzone, &[x(), Expr::from_f64(d)]),
            -d,
            0.0,
            1.0,
            0.0,
        ),
        (
            "min at a = b",
            f(Func::Min, &[x(), y().scale(model_spec::expr::Coef::int(2))]),
            0.8,
            0.4,
            1.0,
            0.0,
        ),
        (
            "max at a = b",
            f(Func::Max, &[x(), y().scale(model_spec::expr::Coef::int(2))]),
            0.8,
            0.4,
            0.0,
            1.0,
        ),
    ];
    for (name, e, a, b, left, right) in kinks {
        let (l, r) = one_sided(&e, a, b);
        assert!(
            (l - left).abs() < 1e-8 && (r - right).abs() < 1e-8,
            "{name}: {l}, {r}"
        );
        let sym = at(&e.diff(Sym::Param(0)), a, b);
        assert_eq!(
            sym,
            0.5 * (left + right),
            "{name}: symbolic derivative at the kink"
        );
    }
    // sign: zero derivative on both sides and at the jump; sign(0) = 0.
    let s = f(Func::Sign, &[x()]);
    assert!(s.diff(Sym::Param(0)).is_zero());
    assert_eq!(at(&s, 0.0, 0.0), 0.0);
    assert_eq!((at(&s, -2.0, 0.0), at(&s, 3.0, 0.0)), (-1.0, 1.0));
    // The deadzone's width derivative: −sign(x) outside the gap, 0 inside, −1/2 at x = d.
    let dz = f(Func::Deadzone, &[y(), x()]);
    let dw = dz.diff(Sym::Param(0));
    assert_eq!((at(&dw, 0.3, 0.5), at(&dw, 0.3, -0.5)), (-1.0, 1.0));
    assert_eq!(at(&dw, 0.3, 0.1), 0.0);
    assert_eq!(at(&dw, 0.3, 0.3), -0.5);
}

#[test]
fn values_and_canonical_forms() {
    let dz = |a: f64, w: f64| at(&f(Func::Deadzone, &[x(), y()]), a, w);
    assert_eq!(
        (dz(0.5, 0.2), dz(-0.5, 0.2), dz(0.1, 0.2)),
        (0.3, -0.3, 0.0)
    );
    assert!((dz(0.1, 0.2) == 0.0) && dz(0.2, 0.2) == 0.0 && dz(f64::NAN, 0.2).is_nan());
    // A negative width has no meaning: NaN, never a value that looks right.
    assert!(dz(0.5, -0.1).is_nan());
    assert!(at(&f(Func::Min, &[x(), y()]), f64::NAN, 1.0).is_nan());
    // Symmetries and folding.
    assert_eq!(f(Func::Tanh, &[x().neg()]), f(Func::Tanh, &[x()]).neg());
    assert_eq!(f(Func::Atan, &[x().neg()]), f(Func::Atan, &[x()]).neg());
    assert_eq!(f(Func::Abs, &[x().neg()]), f(Func::Abs, &[x()]));
    assert_eq!(f(Func::Min, &[x(), y()]), f(Func::Min, &[y(), x()]));
    assert_eq!(f(Func::Max, &[x(), x()]), x());
    assert_eq!(f(Func::Deadzone, &[x(), Expr::zero()]), x());
    assert_eq!(
        f(Func::Deadzone, &[x().neg(), y()]),
        f(Func::Deadzone, &[x(), y()]).neg()
    );
    assert_eq!(f(Func::Exp, &[Expr::zero()]), Expr::one());
    assert_eq!(f(Func::Ln, &[Expr::one()]), Expr::zero());
    // ln 0 is not a finite constant: it stays symbolic (and evaluates to −∞).
    assert!(f(Func::Ln, &[Expr::zero()]).as_const().is_none());
    // Substitution rebuilds the canonical form: abs(x) with x → −y is abs(y).
    let e = f(Func::Abs, &[x()]).subst(&|s| (*s == Sym::Param(0)).then(|| y().neg()));
    assert_eq!(e, f(Func::Abs, &[y()]));
}

#[test]
fn text_and_rust_forms() {
    let name = |s: &Sym| match s {
        Sym::Param(0) => "x".to_string(),
        Sym::Param(1) => "y".to_string(),
        _ => "?".to_string(),
    };
    let e = f(Func::Deadzone, &[x(), y()]).add(&f(Func::Tanh, &[x()]));
    assert_eq!(e.to_text(&name), "tanh(x) + deadzone(x, y)");
    assert_eq!(
        e.to_rust(&name),
        "(x).tanh() + ::model_spec::runtime::deadzone(x, y)"
    );
    // Every printed case parses back (as spec text) to the same value.
    let mut spec = Spec::new("P");
    spec.param("x", 0.0);
    spec.param("y", 0.0);
    spec.coords(&["q"]);
    spec.add(ElementKind::Mass {
        m: ex("1"),
        on: ex("q"),
    });
    let sys = model_spec::lagrange::System::build(&spec).unwrap();
    for (label, e) in cases() {
        let text = e.to_text(&name);
        let back = sys.expr(&text).unwrap();
        for (a, b) in POINTS {
            let (u, v) = (at(&e, a, b), at(&back, a, b));
            assert!((u - v).abs() <= 1e-14 * u.abs().max(1.0), "{label}: {text}");
        }
    }
}

#[test]
fn the_cse_program_evaluates_every_function() {
    let es: Vec<Expr> = cases().into_iter().map(|(_, e)| e).collect();
    let derivs: Vec<Expr> = es.iter().map(|e| e.diff(Sym::Param(0))).collect();
    let all: Vec<Expr> = es.iter().chain(&derivs).cloned().collect();
    let prog = Program::compile(&all);
    for (a, b) in POINTS {
        let got = prog.eval(&|s| match s {
            Sym::Param(0) => a,
            Sym::Param(1) => b,
            _ => f64::NAN,
        });
        for (e, g) in all.iter().zip(&got) {
            // Reassociation: a few roundings apart.
            let want = at(e, a, b);
            assert!(
                (g - want).abs() <= 1e-13 * want.abs().max(1.0),
                "{g} vs {want}"
            );
        }
    }
}

#[test]
fn the_text_parser_checks_calls() {
    let err = |t: &str| {
        SpecExpr::parse(t, Default::default())
            .unwrap_err()
            .to_string()
    };
    assert!(
        err("min(a)").contains("`min` takes 2 arguments (`min(a, b)`), got 1"),
        "{}",
        err("min(a)")
    );
    assert!(err("tanh(a, b)").contains("`tanh` takes 1 argument (`tanh(x)`), got 2"));
    assert!(err("deadzone(x, -0.1)").contains("must not be negative, got -0.1"));
    assert!(err("foo(x)").contains("unknown function `foo`"));
    assert_eq!(
        ex("max(a, 2 * b)"),
        SpecExpr::Call2(SpecFunc::Max, Box::new(ex("a")), Box::new(ex("2 * b")))
    );
    // A width that is not a literal is checked when evaluated (NaN if negative).
    assert!(SpecExpr::parse("deadzone(x, -g)", Default::default()).is_ok());
}

/// A nonlinear model with every function derives; its exact Jacobians match central
/// differences of its rhs; a linear model's ∂f/∂x by the same route is A.
#[test]
// Index loops over states and parameters read like the matrices they check.
#[allow(clippy::needless_range_loop)]
fn derived_jacobians_are_exact() {
    let mut s = Spec::new("N");
    s.param("m", 1.2);
    s.param("k", 3.0);
    s.param("g", 0.05);
    s.param("F", 0.2);
    s.derived("w", "sqrt(k / m)").unwrap();
    s.coords(&["q", "r"]);
    let add = |s: &mut Spec, kind| {
        s.add(kind);
    };
    add(
        &mut s,
        ElementKind::Mass {
            m: ex("m"),
            on: ex("q"),
        },
    );
    add(
        &mut s,
        ElementKind::Mass {
            m: ex("m"),
            on: ex("atan(r) + 0.1 * q"),
        },
    );
    add(
        &mut s,
        ElementKind::Spring {
            k: ex("k"),
            on: ex("deadzone(q, g)"),
        },
    );
    add(
        &mut s,
        ElementKind::Spring {
            k: ex("k * (1 + tanh(r)^2)"),
            on: ex("r"),
        },
    );
    add(
        &mut s,
        ElementKind::Force {
            value: ex(
                "-F * tanh(dot(q) / 0.1) + 0.1 * w * exp(-r^2) * ln(2 + q^2) - 0.05 * abs(r) * sign(dot(r)) + 0.1 * min(q, r) - 0.1 * max(q, -r) + 0.01 * tan(0.2 * q)",
            ),
            coord: "q".into(),
            coord_origin: Default::default(),
        },
    );
    let red = model_spec::derive(&s).unwrap();
    assert!(!red.is_linear());
    let base = [1.2, 3.0, 0.05, 0.2];
    let h = 1e-6;
    for x in [
        [0.3, -0.2, 0.4, 0.5],
        [-0.7, 0.6, -0.3, 0.2],
        [0.9, 0.1, 0.02, -0.8],
    ] {
        let j = red.jacobian_at(&base, 0.0, &x).unwrap();
        let dp = red.param_jacobian_at(&base, 0.0, &x).unwrap();
        // Central differences as above (1e-7 relative bound; kinks ≥ 0.01 away).
        for c in 0..4 {
            let (mut xp, mut xm) = (x, x);
            xp[c] += h;
            xm[c] -= h;
            let (fp, fm) = (
                red.rhs_at(&base, 0.0, &xp).unwrap(),
                red.rhs_at(&base, 0.0, &xm).unwrap(),
            );
            for i in 0..4 {
                let cd = (fp[i] - fm[i]) / (2.0 * h);
                assert!(
                    (cd - j[i][c]).abs() <= 1e-7 * (1.0 + cd.abs()),
                    "J[{i}][{c}] {} vs {cd}",
                    j[i][c]
                );
            }
            let (mut bp, mut bm) = (base, base);
            bp[c] += h;
            bm[c] -= h;
            let (fp, fm) = (
                red.rhs_at(&bp, 0.0, &x).unwrap(),
                red.rhs_at(&bm, 0.0, &x).unwrap(),
            );
            for i in 0..4 {
                let cd = (fp[i] - fm[i]) / (2.0 * h);
                assert!(
                    (cd - dp[i][c]).abs() <= 1e-7 * (1.0 + cd.abs()),
                    "dp[{i}][{c}] {} vs {cd}",
                    dp[i][c]
                );
            }
        }
    }

    // A linear oscillator: ∂f/∂x = A exactly (the same expressions), ∂f/∂p = (∂A/∂p) x.
    let mut l = Spec::new("L");
    l.param("m", 2.0);
    l.param("k", 5.0);
    l.param("c", 0.3);
    l.coords(&["q"]);
    l.add(ElementKind::Mass {
        m: ex("m"),
        on: ex("q"),
    });
    l.add(ElementKind::Spring {
        k: ex("k"),
        on: ex("q"),
    });
    l.add(ElementKind::Damper {
        c: ex("c"),
        on: ex("q"),
    });
    let red = model_spec::derive(&l).unwrap();
    let base = [2.0, 5.0, 0.3];
    let x = [0.4, -1.1];
    assert_eq!(
        red.jacobian_at(&base, 0.0, &x).unwrap(),
        red.state_matrix_at(&base).unwrap()
    );
    let dp = red.param_jacobian_at(&base, 0.0, &x).unwrap();
    for p in 0..3 {
        let da = red.state_matrix_derivative_at(&base, p).unwrap();
        for i in 0..2 {
            let want: f64 = (0..2).map(|k| da[i][k] * x[k]).sum();
            assert!((dp[i][p] - want).abs() <= 1e-15 * want.abs().max(1.0));
        }
    }
}
