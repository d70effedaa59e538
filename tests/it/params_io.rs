//! Parameter files and `--set` arguments: happy paths, and every error with its exact position.
//!
//! Expected lines and columns are counted by hand from the literal inputs (1-based, columns in
//! characters); the comment beside each says which character is meant.

use std::path::{Path, PathBuf};

use shimmy::params_io::{
    Format, Location, ParamsError, SetProblem, apply_overrides, detect_format, load_file,
    parse_set, parse_sets, parse_str, suggest, unknown_name_message,
};

/// The parameter names of docs/model.md.
const KNOWN: &[&str] = &[
    "I_psi_tot",
    "m1",
    "e",
    "s",
    "f_a",
    "f_a1",
    "I_phi",
    "m_f",
    "I_yb",
    "r",
    "C_Fa",
    "C_Ma",
    "sigma",
    "a",
    "F_z0",
    "c_psi",
    "c_phi",
    "k_v",
    "k_psi",
    "k_phi",
    "tau1",
    "zeta_n",
    "V",
    "k",
    "c",
    "b",
];

fn toml(text: &str) -> Result<Vec<(String, f64)>, ParamsError> {
    parse_str(text, Format::Toml, Path::new("gear.toml"), KNOWN)
}

fn json(text: &str) -> Result<Vec<(String, f64)>, ParamsError> {
    parse_str(text, Format::Json, Path::new("gear.json"), KNOWN)
}

fn at(path: &str, line: usize, column: usize) -> Location {
    Location::File {
        path: PathBuf::from(path),
        line,
        column,
    }
}

fn pairs(list: &[(&str, f64)]) -> Vec<(String, f64)> {
    list.iter().map(|(n, v)| (n.to_string(), *v)).collect()
}

/// A scratch file in the system's temporary directory, removed on drop.
struct TempFile(PathBuf);

impl TempFile {
    fn new(name: &str, contents: &str) -> Self {
        let path =
            std::env::temp_dir().join(format!("shimmy-params-{}-{name}", std::process::id()));
        std::fs::write(&path, contents).expect("write temp file");
        TempFile(path)
    }
}

impl Drop for TempFile {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
    }
}

#[test]
fn toml_flat_table_in_file_order() {
    let got =
        toml("sigma = 0.3732\nC_Fa = 2.203e6\nk = 185000\nb = 0x10\n# comment\nV = -1_000.5\n")
            .unwrap();
    // File order, not alphabetical; integers (decimal and hex) become floats.
    assert_eq!(
        got,
        pairs(&[
            ("sigma", 0.3732),
            ("C_Fa", 2.203e6),
            ("k", 185000.0),
            ("b", 16.0),
            ("V", -1000.5)
        ])
    );
}

#[test]
fn toml_params_table_ignores_other_tables() {
    let text =
        "source = \"calibration\"\n[params]\ntau1 = 72.0\ne = 0.02874\n[residuals]\npeak = \"x\"\n";
    assert_eq!(
        toml(text).unwrap(),
        pairs(&[("tau1", 72.0), ("e", 0.02874)])
    );
}

#[test]
fn json_flat_object_and_params_object() {
    let got = json("{\n  \"m1\": 576.6,\n  \"I_psi_tot\": 72.23, \"f_a\": 1\n}").unwrap();
    assert_eq!(
        got,
        pairs(&[("m1", 576.6), ("I_psi_tot", 72.23), ("f_a", 1.0)])
    );
    let got =
        json(r#"{"note": "id by LSQ", "params": {"r": 0.4356, "a": -1.5E-1}, "x": [1, {"y": 2}]}"#)
            .unwrap();
    assert_eq!(got, pairs(&[("r", 0.4356), ("a", -0.15)]));
}

#[test]
fn load_file_by_extension_and_by_sniffing() {
    let t = TempFile::new("a.toml", "k = 1.85e5\nc = 7.40e3\n");
    assert_eq!(
        load_file(&t.0, KNOWN).unwrap(),
        pairs(&[("k", 1.85e5), ("c", 7.40e3)])
    );
    let j = TempFile::new("a.json", "{\"k\": 1.11e5}");
    assert_eq!(load_file(&j.0, KNOWN).unwrap(), pairs(&[("k", 1.11e5)]));
    // No known extension: a leading '{' means JSON, anything else TOML.
    let sj = TempFile::new("a.params", "  {\"b\": 318.71}");
    assert_eq!(load_file(&sj.0, KNOWN).unwrap(), pairs(&[("b", 318.71)]));
    let st = TempFile::new("b.params", "b = 144.85");
    assert_eq!(load_file(&st.0, KNOWN).unwrap(), pairs(&[("b", 144.85)]));
    assert_eq!(detect_format(Path::new("x.JSON"), "k = 1"), Format::Json);
    assert_eq!(detect_format(Path::new("x.toml"), "{}"), Format::Toml);
}

#[test]
fn unreadable_file_names_path_and_os_reason() {
    let path =
        std::env::temp_dir().join(format!("shimmy-params-{}-missing.toml", std::process::id()));
    let err = load_file(&path, KNOWN).unwrap_err();
    let ParamsError::Read { path: p, source } = &err else {
        panic!("expected Read, got {err:?}");
    };
    assert_eq!(p, &path);
    assert_eq!(source.kind(), std::io::ErrorKind::NotFound);
    let msg = err.to_string();
    assert!(
        msg.starts_with(&format!(
            "cannot read parameter file '{}': ",
            path.display()
        )),
        "{msg}"
    );
    assert!(!msg.contains('\n'));
}

#[test]
fn malformed_toml_position() {
    // Line 2 is `k = ` with nothing after '=': the parser stops at the line end, column 5.
    let err = toml("sigma = 1\nk = \nc = 2\n").unwrap_err();
    match &err {
        ParamsError::Malformed {
            format,
            line,
            column,
            ..
        } => {
            assert_eq!((*format, *line, *column), (Format::Toml, 2, 5));
        }
        other => panic!("expected Malformed, got {other:?}"),
    }
    assert!(
        err.to_string()
            .starts_with("gear.toml:2:5: malformed TOML parameter file: ")
    );
    // An unclosed table header: `[params` on line 1, the error is at its end, column 8.
    let err = toml("[params\nk = 1\n").unwrap_err();
    assert!(
        matches!(
            err,
            ParamsError::Malformed {
                line: 1,
                column: 8,
                ..
            }
        ),
        "{err:?}"
    );
}

#[test]
fn malformed_json_position_in_characters() {
    // Line 2 is ` "k": }`: the '}' where a value should be is column 7.
    let err = json("{\"sigma\": 1,\n \"k\": }").unwrap_err();
    assert!(
        matches!(
            err,
            ParamsError::Malformed {
                format: Format::Json,
                line: 2,
                column: 7,
                ..
            }
        ),
        "{err:?}"
    );
    assert_eq!(
        err.to_string(),
        "gear.json:2:7: malformed JSON parameter file: expected value"
    );
    // Non-ASCII before the error: `{"ψ": 1 "k": 2}`; the quote of "k", where a comma is missing,
    // is byte column 10 but character column 9 (ψ is two bytes in UTF-8).
    let err = json("{\"ψ\": 1 \"k\": 2}").unwrap_err();
    assert!(
        matches!(
            err,
            ParamsError::Malformed {
                line: 1,
                column: 9,
                ..
            }
        ),
        "{err:?}"
    );
    // Unterminated object: the end of input is line 3, column 1.
    let err = json("{\"sigma\": 1,\n \"k\": 2\n").unwrap_err();
    assert!(
        matches!(
            err,
            ParamsError::Malformed {
                line: 3,
                column: 1,
                ..
            }
        ),
        "{err:?}"
    );
}

#[test]
fn json_top_level_must_be_an_object() {
    let err = json("\n  [1, 2]").unwrap_err();
    assert_eq!(
        err.to_string(),
        "gear.json:2:3: expected a table of name = number pairs, found an array"
    );
}

#[test]
fn value_that_is_not_a_number() {
    // `k = "1.85e5"`: the string starts at column 5.
    let err = toml("c = 1\nk = \"1.85e5\"\n").unwrap_err();
    assert_eq!(
        err.to_string(),
        "gear.toml:2:5: parameter 'k' must be a number, found a string"
    );
    // `[b]` is a table where a number is expected; its value span starts at the header.
    let err = toml("k = 1\n[b]\nx = 1\n").unwrap_err();
    assert!(
        matches!(&err, ParamsError::NotANumber { name, found, .. } if name == "b" && found == "a table"),
        "{err:?}"
    );
    // `  "c": true`: the value is column 8.
    let err = json("{\n  \"c\": true\n}").unwrap_err();
    assert_eq!(
        err.to_string(),
        "gear.json:2:8: parameter 'c' must be a number, found a boolean"
    );
    let err = json("{\"c\": null}").unwrap_err();
    assert!(matches!(err, ParamsError::NotANumber { .. }), "{err:?}");
}

#[test]
fn value_that_is_not_finite() {
    // `sigma = nan`: value at column 9.
    let err = toml("sigma = nan\n").unwrap_err();
    assert_eq!(
        err.to_string(),
        "gear.toml:1:9: parameter 'sigma' is not a finite number (nan)"
    );
    let err = toml("k = 1\nc = -inf\n").unwrap_err();
    assert!(
        matches!(&err, ParamsError::NotFinite { location, name, value }
            if *location == at("gear.toml", 2, 5) && name == "c" && value == "-inf"),
        "{err:?}"
    );
    // Overflowing literals are not finite either (TOML and JSON); in ` "k": 1e400` the value is
    // column 7.
    let err = toml("k = 1e400\n").unwrap_err();
    assert!(matches!(err, ParamsError::NotFinite { .. }), "{err:?}");
    let err = json("{\"sigma\": 1,\n \"k\": 1e400}").unwrap_err();
    assert_eq!(
        err.to_string(),
        "gear.json:2:7: parameter 'k' is not a finite number (1e400)"
    );
}

#[test]
fn unknown_name_suggests_nearest() {
    let err = toml("k = 1\nsigm = 0.3\n").unwrap_err();
    assert_eq!(
        err.to_string(),
        "gear.toml:2:1: unknown parameter 'sigm' (did you mean 'sigma'?)"
    );
    let ParamsError::Unknown {
        location,
        suggestions,
        ..
    } = &err
    else {
        panic!("expected Unknown, got {err:?}");
    };
    assert_eq!(location, &at("gear.toml", 2, 1));
    assert_eq!(suggestions, &["sigma"]);
    // Case only: `v` → `V`, even though one-letter names `k`, `c` are one edit away too.
    let err = json("{ \"v\": 50 }").unwrap_err();
    assert_eq!(
        err.to_string(),
        "gear.json:1:3: unknown parameter 'v' (did you mean 'V'?)"
    );
    // Nothing near: the full list is given.
    let err = parse_set("wheelbase=3", KNOWN).unwrap_err();
    let msg = err.to_string();
    assert!(
        msg.starts_with(
            "--set wheelbase=3: unknown parameter 'wheelbase' (expected one of: I_psi_tot, m1,"
        ),
        "{msg}"
    );
}

#[test]
fn suggestions() {
    assert_eq!(suggest("sigm", KNOWN), ["sigma"]);
    assert_eq!(suggest("SIGMA", KNOWN), ["sigma"]);
    // A transposition costs one edit.
    assert_eq!(suggest("tua1", KNOWN), ["tau1"]);
    // The completion I_psi_tot first, then the names one substitution away in list order
    // (I_phi, c_psi, k_psi), cut at three.
    assert_eq!(suggest("I_psi", KNOWN), ["I_psi_tot", "I_phi", "c_psi"]);
    assert_eq!(suggest("c_fa", KNOWN), ["C_Fa"]);
    assert!(suggest("wheelbase", KNOWN).is_empty());
    // An exact name suggests nothing but its neighbours, never itself.
    assert!(!suggest("k_psi", KNOWN).contains(&"k_psi".to_string()));
    assert_eq!(
        unknown_name_message("layout", "s3", &["default", "s1", "s2"]),
        "unknown layout 's3' (expected one of: default, s1, s2)"
    );
    assert_eq!(
        unknown_name_message("parameter", "zeta", KNOWN),
        "unknown parameter 'zeta' (did you mean 'zeta_n'?)"
    );
}

#[test]
fn duplicate_names() {
    let err = toml("sigma = 1\nk = 2\nsigma = 2\n").unwrap_err();
    assert_eq!(
        err.to_string(),
        "gear.toml:3:1: parameter 'sigma' is given twice (first at gear.toml:1:1)"
    );
    // The second "sigma" key starts at column 14 of `{"sigma": 1, "sigma": 2}`.
    let err = json(r#"{"sigma": 1, "sigma": 2}"#).unwrap_err();
    assert!(
        matches!(&err, ParamsError::Duplicate { location, name, first }
            if *location == at("gear.json", 1, 14) && name == "sigma" && *first == at("gear.json", 1, 2)),
        "{err:?}"
    );
    let err = toml("s = 1\n[params]\ns = 2\n s = 3\n").unwrap_err();
    assert!(
        matches!(&err, ParamsError::Duplicate { location, name, first }
            if *location == at("gear.toml", 4, 2) && name == "s" && *first == at("gear.toml", 3, 1)),
        "{err:?}"
    );
}

#[test]
fn set_arguments() {
    assert_eq!(
        parse_set("sigma=0.5", KNOWN).unwrap(),
        ("sigma".to_string(), 0.5)
    );
    assert_eq!(
        parse_set(" tau1 = 452.39 ", KNOWN).unwrap(),
        ("tau1".to_string(), 452.39)
    );
    let malformed = |arg: &str| match parse_set(arg, KNOWN).unwrap_err() {
        ParamsError::MalformedSet { arg: a, problem } => {
            assert_eq!(a, arg);
            problem
        }
        other => panic!("expected MalformedSet, got {other:?}"),
    };
    assert_eq!(malformed("sigma"), SetProblem::MissingEquals);
    assert_eq!(malformed(" =3"), SetProblem::EmptyName);
    assert_eq!(
        malformed("k=1.8.5"),
        SetProblem::BadNumber {
            value: "1.8.5".into()
        }
    );
    assert_eq!(malformed("k="), SetProblem::BadNumber { value: "".into() });
    assert_eq!(
        parse_set("k=abc", KNOWN).unwrap_err().to_string(),
        "malformed --set 'k=abc': 'abc' is not a number"
    );
    assert_eq!(
        parse_set("k=NaN", KNOWN).unwrap_err().to_string(),
        "--set k=NaN: parameter 'k' is not a finite number (NaN)"
    );
    assert_eq!(
        parse_set("kk=3", KNOWN).unwrap_err().to_string(),
        "--set kk=3: unknown parameter 'kk' (did you mean 'k'?)"
    );
}

#[test]
fn several_set_arguments_and_overrides() {
    let sets = parse_sets(&["k=2e5", "b=100"], KNOWN).unwrap();
    assert_eq!(sets, pairs(&[("k", 2e5), ("b", 100.0)]));
    let err = parse_sets(&["k=2e5", "c=1", "k=3"], KNOWN).unwrap_err();
    assert_eq!(
        err.to_string(),
        "--set k=3: parameter 'k' is given twice (first at --set k=2e5)"
    );
    let mut base = pairs(&[("k", 1.85e5), ("c", 7.4e3)]);
    apply_overrides(&mut base, &sets);
    assert_eq!(base, pairs(&[("k", 2e5), ("c", 7.4e3), ("b", 100.0)]));
}

#[test]
fn every_message_is_one_line() {
    let errors = [
        toml("k = \"a\nb\"").unwrap_err(),
        toml("[[x]]\n[x]\n").unwrap_err(),
        json("{\"k\": \"\\q\"}").unwrap_err(),
    ];
    for err in errors {
        assert!(!err.to_string().contains('\n'), "{err}");
    }
}

#[test]
fn parameter_outside_the_params_table() {
    // `k = 1` before `[params]` would be ignored: an error at its key, line 1 column 1.
    let err = toml("k = 1\n[params]\nc = 2\n").unwrap_err();
    assert_eq!(
        err.to_string(),
        "gear.toml:1:1: parameter 'k' is outside the params table, where it would be ignored"
    );
    // In JSON the key "b" after the params object starts at column 22.
    let err = json(r#"{"params": {"c": 2}, "b": 1}"#).unwrap_err();
    assert!(
        matches!(&err, ParamsError::OutsideParams { location, name }
            if *location == at("gear.json", 1, 22) && name == "b"),
        "{err:?}"
    );
}
