//! The run-time entry: spec text parsed, validated and derived, with located errors for bad
//! input (never a panic), and the `nonnegative` bound checked on values.

use model_spec::runtime::ParamError;
use model_syntax::{Diagnostic, Location, parse_named, parse_spec};

const OSC: &str = "pub struct Osc;
params { m = 2.0 [kg] positive, k = 8.0 [N/m], c = 0.0 [N s/m] nonnegative }
coordinates { x }
mass m on x;
spring k on x;
damper c on x;
";

#[test]
fn a_spec_text_derives_to_the_hand_state_matrix() {
    let parsed = parse_spec(OSC).unwrap();
    assert_eq!(parsed.spec.name, "Osc");
    let red = parsed.derive().unwrap();
    let a = red.state_matrix_at(&[2.0, 8.0, 0.4]).unwrap();
    // Hand: ẍ = −(k/m) x − (c/m) ẋ; every entry is exact in binary.
    assert_eq!(a, vec![vec![0.0, 1.0], vec![-4.0, -0.2]]);
}

fn err(text: &str) -> Diagnostic {
    parse_named(text, "bad.shimmy")
        .and_then(|p| p.derive().map(|_| p))
        .expect_err("must fail")
}

#[test]
fn syntax_errors_name_file_line_and_column() {
    let d = err("pub struct Osc;\nparams { m = heavy }\n");
    assert_eq!(
        d.to_string(),
        "bad.shimmy:2:14: expected a number (the default value of a parameter)"
    );
    // A lexer error (an unterminated string).
    let d = err("pub struct Osc;\nparams { m = 1.0 \"mass }\n");
    assert!(d.to_string().starts_with("bad.shimmy:"), "{d}");
    // Every truncation of a valid spec: a located message naming the file, never a panic.
    for cut in 0..OSC.find("mass").unwrap() {
        let d = err(&OSC[..cut]);
        assert!(d.to_string().starts_with("bad.shimmy:"), "cut {cut}: {d}");
        assert!(!d.message().is_empty());
    }
    let d = err("pub struct Osc;\nparams { m = 1.0 positive nonnegative }\n");
    assert_eq!(
        d.to_string(),
        "bad.shimmy:2:27: parameter `m` is already declared `positive`"
    );
}

#[test]
fn deep_nesting_is_refused_not_overflowed() {
    let deep = format!(
        "pub struct Osc; params {{ m = 1.0 }} coordinates {{ x }} mass {}m{} on x;",
        "(".repeat(100_000),
        ")".repeat(100_000)
    );
    let d = parse_spec(&deep).unwrap_err();
    assert!(d.message().contains("nest deeper than 64"), "{d}");
    assert_eq!(d.location().map(|l| l.line), Some(1));
    // Just inside the limit (the element's parentheses are the only brackets at depth 1..60).
    let fine = format!(
        "pub struct Osc; params {{ m = 1.0 }} coordinates {{ x }} mass {}m{} on x;",
        "(".repeat(60),
        ")".repeat(60)
    );
    assert!(parse_spec(&fine).unwrap().derive().is_ok());
}

#[test]
fn extreme_magnitudes_are_accepted_or_named() {
    let huge = OSC.replace("k = 8.0", "k = 1e300");
    let red = parse_spec(&huge).unwrap().derive().unwrap();
    let a = red.state_matrix_at(&[1e300, 1e300, 1e-300]).unwrap();
    // k/m = 1 and c/m = 1e-600 (underflows to 0) by hand.
    assert_eq!(a, vec![vec![0.0, 1.0], vec![-1.0, -0.0]]);
    let d = err(&OSC.replace("k = 8.0", "k = 1e400"));
    assert!(d.message().contains("`k`"), "{d}");
}

#[test]
fn nonnegative_bounds_defaults_and_values() {
    let d = err(&OSC.replace("c = 0.0", "c = -1e-300"));
    assert_eq!(
        d.to_string(),
        "bad.shimmy:2:48: parameter `c` is declared nonnegative but its default is -1e-300"
    );
    let parsed = parse_spec(OSC).unwrap();
    assert_eq!(parsed.check_values(&[2.0, -8.0, 0.0]), Ok(()));
    assert_eq!(
        parsed.check_values(&[2.0, 8.0, -1.0]),
        Err(ParamError::Negative {
            name: "c".into(),
            value: -1.0
        })
    );
    assert!(matches!(
        parsed.check_values(&[0.0, 8.0, 0.0]),
        Err(ParamError::NotPositive { .. })
    ));
    assert!(matches!(
        parsed.check_values(&[2.0]),
        Err(ParamError::Count { .. })
    ));
}

#[test]
fn a_missing_file_is_named() {
    let d = model_syntax::load_file(std::path::Path::new("no/such/file.shimmy")).unwrap_err();
    assert!(
        d.to_string()
            .starts_with("no/such/file.shimmy: cannot read"),
        "{d}"
    );
    assert_eq!(d.location(), None::<Location>);
}
