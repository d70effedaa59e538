//! The functions of the spec language through the one parser: calls with the wrong number
//! of arguments, a literal negative `deadzone` width and an unknown function are errors at
//! `line:col` of the offending token; a spec using every function derives.

use model_syntax::{Diagnostic, parse_named};

fn err(text: &str) -> Diagnostic {
    parse_named(text, "f.shimmy")
        .and_then(|p| p.derive().map(|_| p))
        .expect_err("must fail")
}

const HEAD: &str =
    "pub struct F;\nparams { k = 1.0, g = 0.1 nonnegative }\ncoordinates { x }\nmass 1 on x;\n";

#[test]
fn wrong_calls_are_located() {
    let d = err(&format!("{HEAD}spring k on min(x);\n"));
    assert_eq!(
        d.to_string(),
        "f.shimmy:5:13: `min` takes 2 arguments (`min(a, b)`), got 1"
    );
    let d = err(&format!("{HEAD}spring k on tanh(x, g);\n"));
    assert_eq!(
        d.to_string(),
        "f.shimmy:5:13: `tanh` takes 1 argument (`tanh(x)`), got 2"
    );
    let d = err(&format!("{HEAD}spring k on\n  deadzone(x, -0.25);\n"));
    assert_eq!(
        d.to_string(),
        "f.shimmy:6:15: the width of `deadzone(x, d)` must not be negative, got -0.25"
    );
    let d = err(&format!("{HEAD}spring k on tahn(x);\n"));
    assert_eq!(
        d.to_string(),
        "f.shimmy:5:13: unknown function `tahn`; did you mean `tan` or `tanh`?"
    );
    let d = err(&format!("{HEAD}spring k on sign();\n"));
    assert_eq!(
        d.to_string(),
        "f.shimmy:5:13: `sign` takes 1 argument (`sign(x)`), got 0"
    );
}

#[test]
fn every_function_parses_and_derives() {
    let text = format!(
        "{HEAD}spring k on deadzone(x, g) + 0.1 * tan(x) + 0.1 * atan(x) + 0.1 * tanh(x);\n\
         force -exp(-x^2) * ln(2 + x^2) * abs(x) * sign(dot(x)) + min(x, g) - max(x, -g) on x;\n"
    );
    let parsed = parse_named(&text, "f.shimmy").unwrap();
    let red = parsed.derive().unwrap();
    assert!(!red.is_linear());
    // Hand-evaluated: at x = 0.5, ẋ = 0.2 with k = 1, g = 0.1, the rate of ẋ is
    // −k e e′ + F with e = deadzone(x, g) + 0.1 (tan x + atan x + tanh x).
    let (x, v, g) = (0.5f64, 0.2f64, 0.1f64);
    let e = (x - g) + 0.1 * (x.tan() + x.atan() + x.tanh());
    let de = 1.0 + 0.1 * (1.0 + x.tan().powi(2) + 1.0 / (1.0 + x * x) + 1.0 - x.tanh().powi(2));
    let force = -(-x * x).exp() * (2.0 + x * x).ln() * x.abs() * v.signum() + x.min(g) - x.max(-g);
    let want = -e * de + force;
    let got = red.rhs_at(&[1.0, 0.1], 0.0, &[x, v]).unwrap();
    assert_eq!(got[0], v);
    assert!(
        (got[1] - want).abs() <= 1e-14 * want.abs().max(1.0),
        "{} vs {want}",
        got[1]
    );
}
