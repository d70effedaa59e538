//! `include "FILE" { SLOT { .. } }`, the form `model!` reads a spec file with: the filled file
//! derives like the same text written inline, and every mistake is named, in the file's own
//! text as `FILE:line:col`, in a slot at the slot's token.

use std::path::PathBuf;
use std::str::FromStr;

use model_syntax::{Input, parse_input, parse_spec};
use proc_macro2::TokenStream;

/// A template: a damped oscillator whose spring is a slot.
const OSC: &str = "pub struct @NAME@;
params {
    m = 2.0 [kg] positive,
    @SPRING_PARAMS@
    c = 0.1 nonnegative,
}
coordinates { x }
mass m on x;
@SPRING@
damper c on x;
";

/// A fresh directory holding `osc.shimmy` with `text`.
fn dir_with(name: &str, text: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!(
        "model-syntax-include-{}-{name}",
        std::process::id()
    ));
    std::fs::create_dir_all(&d).unwrap();
    std::fs::write(d.join("osc.shimmy"), text).unwrap();
    d
}

fn include(input: &str) -> model_syntax::include::Include {
    match parse_input(TokenStream::from_str(input).unwrap()) {
        Ok(Input::Include(inc)) => inc,
        Ok(Input::Spec(_)) => panic!("parsed as a spec"),
        Err(e) => panic!("{e}"),
    }
}

const GOOD: &str = r#"
    /// The oscillator.
    pub struct Osc;
    include "osc.shimmy" {
        SPRING_PARAMS { k = 8.0 [N/m] "stiffness", }
        SPRING { spring k on x; }
    }
"#;

#[test]
fn an_included_file_derives_like_the_same_spec_inline() {
    let dir = dir_with("good", OSC);
    let (model, reduced) = include(GOOD).resolve(&dir).unwrap();
    assert_eq!(model.ident.to_string(), "Osc");
    assert_eq!(model.attrs.len(), 1);
    let names: Vec<&str> = model.spec.params.iter().map(|p| p.name.as_str()).collect();
    assert_eq!(names, ["m", "k", "c"]);
    assert_eq!(model.spec.params[1].unit.as_deref(), Some("N/m"));
    assert_eq!(
        model.spec.params[1].description.as_deref(),
        Some("stiffness")
    );
    let inline = parse_spec(
        "pub struct Osc; params { m = 2.0 positive, k = 8.0, c = 0.1 nonnegative }
         coordinates { x } mass m on x; spring k on x; damper c on x;",
    )
    .unwrap()
    .derive()
    .unwrap();
    let at = [2.0, 8.0, 0.4];
    assert_eq!(reduced.state_matrix_at(&at), inline.state_matrix_at(&at));
    assert_eq!(
        reduced.state_matrix_at(&at).unwrap(),
        vec![vec![0.0, 1.0], vec![-4.0, -0.2]]
    );
}

fn err(name: &str, file: &str, input: &str) -> String {
    let dir = dir_with(name, file);
    include(input)
        .resolve(&dir)
        .err()
        .expect("must fail")
        .to_string()
}

#[test]
fn a_mistake_in_the_file_names_its_line_and_column() {
    // `damper c on y`: line 10, column 13 of the file, whatever the slots hold.
    let bad = OSC.replace("damper c on x;", "damper c on y;");
    let e = err("file", &bad, GOOD);
    assert!(e.starts_with("osc.shimmy:10:13: "), "{e}");
    assert!(e.contains("`y`"), "{e}");
    // A syntax error after a slot that filled two lines: still the file's own line.
    let bad = OSC.replace("mass m on x;", "mass m on x x;");
    let two_lines = GOOD.replace(
        "SPRING_PARAMS { k = 8.0 [N/m] \"stiffness\", }",
        "SPRING_PARAMS { k = 8.0 [N/m] \"stiff\nness\", }",
    );
    let e = err("syntax", &bad, &two_lines);
    // Line 8 of the file (line 9 of the filled text).
    assert!(e.starts_with("osc.shimmy:8:13: expected `;`"), "{e}");
}

#[test]
fn a_mistake_in_a_slot_is_reported_at_the_slot() {
    let e = err(
        "slot",
        OSC,
        &GOOD.replace("spring k on x;", "sprung k on x;"),
    );
    assert!(e.starts_with("unknown element `sprung`"), "{e}");
    assert!(!e.contains("osc.shimmy"), "{e}");
}

#[test]
fn missing_unknown_and_unreadable_are_named() {
    let e = err(
        "missing",
        OSC,
        &GOOD.replace("SPRING { spring k on x; }", ""),
    );
    assert_eq!(e, "osc.shimmy: the slot `@SPRING@` is not given");
    let e = err(
        "unknown",
        OSC,
        &GOOD.replace("SPRING {", "DAMPER { } SPRING {"),
    );
    assert_eq!(
        e,
        "osc.shimmy: the template has no slot `@DAMPER@` (its slots: `@NAME@`, `@SPRING_PARAMS@`, `@SPRING@`)"
    );
    let e = err(
        "name",
        OSC,
        &GOOD.replace("SPRING {", "NAME { X } SPRING {"),
    );
    assert!(e.contains("`@NAME@` is the struct's name"), "{e}");
    let e = err(
        "twice",
        OSC,
        &GOOD.replace("SPRING {", "SPRING { } SPRING {"),
    );
    assert_eq!(e, "the slot `SPRING` is given twice");
    let dir = dir_with("unreadable", OSC);
    let e = include(&GOOD.replace("osc.shimmy", "none.shimmy"))
        .resolve(&dir)
        .err()
        .unwrap()
        .to_string();
    assert!(e.starts_with("none.shimmy: cannot read the spec: "), "{e}");
    // A file that names its model itself must name it as the macro does.
    let e = err("named", &OSC.replace("@NAME@", "Other"), GOOD);
    assert!(
        e.starts_with("osc.shimmy:1:12: the file names its model `Other`, not `Osc`"),
        "{e}"
    );
}

#[test]
fn nothing_may_follow_an_include() {
    let input = format!("{GOOD} mass m on x;");
    let e = parse_input(TokenStream::from_str(&input).unwrap())
        .err()
        .expect("must fail")
        .to_string();
    assert!(e.starts_with("nothing may follow an `include`"), "{e}");
}
