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

/// A mistake of a spec file reported at its own token (`line:col`), never at the model's name.
fn at(text: &str) -> (String, String) {
    let d = err(text);
    let l = d.location().expect("located");
    (format!("{}:{}", l.line, l.column), d.message())
}

#[test]
fn values_outside_their_domain_are_named_at_their_line_and_column() {
    // Each of these derived (or derived to a useless model) before the domain rule.
    let base = "pub struct M;
params { m = 1.0, k = 4.0, s = 0.3, V = 50.0 }
coordinates { q }
";
    let cases = [
        ("mass 0.0 on q;\nspring k on q;", "4:1", "mass value 0e0"),
        (
            "mass m on q;\nspring -1000.0 on q;",
            "5:1",
            "spring value -1e3",
        ),
        (
            "mass m on q;\nmodal q { mass -m, frequency 2.0, damping 0.1 }",
            "5:17",
            "modal mass value -1e0",
        ),
        (
            "mass m on q;\nspring k on q;\ntyre a { count -2, relaxation s, speed V, lateral 1.0 at q }",
            "6:6",
            "tyre count value -2e0",
        ),
        (
            "mass m on q;\nspring k on q;\ntyre a { count 2, relaxation -s, speed V, lateral 1.0 at q }",
            "6:31",
            "tyre relaxation length value -3e-1",
        ),
        (
            "mass m on q;\nspring k on q;\ntyre a { count 1.5, relaxation s, speed V, lateral 1.0 at q }",
            "6:6",
            "a positive integer",
        ),
        (
            "mass m on q;\nnetwork q to ground: spring(k) + damper(0.0);",
            "5:1",
            "damper value 0e0",
        ),
    ];
    for (elements, want, message) in cases {
        let (loc, m) = at(&format!("{base}{elements}\n"));
        assert_eq!(loc, want, "{elements}: {m}");
        assert!(
            m.contains(message) && m.contains("domain"),
            "{elements}: {m}"
        );
    }
}

#[test]
fn non_finite_defaults_are_named_at_their_own_item() {
    // Reported at the model's name (1:12) or without a name before.
    let (loc, m) = at("pub struct Osc;
params { m = 1.0, k = 4.0, w := k / (m - m) }
coordinates { x }
mass m on x;
spring w on x;
");
    assert_eq!(loc, "2:28", "{m}");
    assert!(m.contains("derived parameter `w` is not finite"), "{m}");
    let (loc, m) = at(&format!("{OSC}initial {{ x = 1e400 }}\n"));
    assert_eq!(loc, "7:15", "{m}");
    assert!(
        m.contains("`1e400` is not a finite number (an initial value `x`)"),
        "{m}"
    );
    for (lit, col) in [("0x10", 37), ("7400u8", 37)] {
        let (loc, m) = at(&OSC.replace("k = 8.0", &format!("k = {lit}")));
        assert_eq!(loc, format!("2:{col}"), "{m}");
        assert!(m.contains("not a plain decimal"), "{m}");
    }
}

#[test]
fn time_cannot_name_a_node_or_coordinate() {
    let (_, m) = at(
        "pub struct M; params { k = 1.0, c = 1.0 } coordinates { q } mass 1.0 on q;
network q to ground: spring(k) + node(t) + damper(c);",
    );
    assert!(m.contains("`t` is time"), "{m}");
    let (loc, m) =
        at("pub struct M; params { k = 1.0 } coordinates { t } mass 1.0 on t; spring k on t;");
    assert_eq!(loc, "1:48", "{m}");
    assert!(m.contains("`t` is time"), "{m}");
}

#[test]
fn deep_unary_minus_in_a_spec_is_refused_not_a_stack_overflow() {
    let deep = format!(
        "pub struct Osc; params {{ m = 1.0 }} coordinates {{ x }} mass {}m on x;",
        "-".repeat(20_000)
    );
    let d = parse_spec(&deep).unwrap_err();
    assert!(d.message().contains("nested deeper than 200"), "{d}");
}

#[cfg(unix)]
#[test]
fn a_fifo_or_a_directory_is_refused_without_blocking() {
    // A FIFO blocked the open forever before the regular-file check.
    let dir = std::env::temp_dir().join(format!("shimmy-text-fifo-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let fifo = dir.join("spec.fifo");
    let _ = std::fs::remove_file(&fifo);
    let made = std::process::Command::new("mkfifo").arg(&fifo).status();
    if made.is_ok_and(|s| s.success()) {
        let d = model_syntax::load_file(&fifo).unwrap_err();
        assert!(d.to_string().contains("not a regular file"), "{d}");
    }
    let d = model_syntax::load_file(&dir).unwrap_err();
    assert!(d.to_string().contains("not a regular file"), "{d}");
    let d = model_syntax::load_file(std::path::Path::new("/dev/zero")).unwrap_err();
    assert!(d.to_string().contains("not a regular file"), "{d}");
    std::fs::remove_dir_all(&dir).unwrap();
}
