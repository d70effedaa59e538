//! The `shimmy` binary: JSON output and one-line errors with exit code 2.

use std::process::{Command, Output};

fn shimmy(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_shimmy"))
        .args(args)
        .output()
        .expect("the shimmy binary runs")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A failure must be one line (plus clap's usage hint for argument errors) and exit code 2.
fn assert_user_error(o: &Output, needle: &str) {
    assert_eq!(o.status.code(), Some(2), "stderr: {}", stderr(o));
    let err = stderr(o);
    assert!(err.contains(needle), "expected '{needle}' in: {err}");
    assert!(!err.contains("panicked"), "panic: {err}");
}

/// docs/model.md's starting point as a parameter file, so that outputs can be checked against the
/// numbers docs/model.md prints for it.
fn starting_point() -> String {
    format!("{}/data/starting-point.json", env!("CARGO_MANIFEST_DIR"))
}

fn temp_file(name: &str, text: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("shimmy-cli-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn simulate_json_has_the_documented_fields() {
    let sp = starting_point();
    let o = shimmy(&["simulate", "--layout", "default", "--params", &sp, "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    for key in [
        "psi_peak",
        "t_psi_peak",
        "t_settle",
        "second_peak",
        "lambda_max",
        "eigenvalues",
    ] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    // docs/model.md's starting point: ψ_peak 0.01468 rad (printed to 4 significant digits).
    let psi = v["psi_peak"].as_f64().unwrap();
    assert!((psi - 0.01468).abs() < 0.000005, "psi_peak {psi}");
    let ev = v["eigenvalues"].as_array().unwrap();
    assert_eq!(ev.len(), 8);
    assert!(ev.iter().all(|z| z[0].as_f64().unwrap() < 0.0));
}

#[test]
fn set_overrides_a_device_value() {
    let o = shimmy(&[
        "simulate", "--layout", "s1", "--set", "k=1.11e5", "--set", "c=1.44e4", "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    // The paper's S1 device on the starting point: 0.01251 rad (docs/model.md).
    let psi = v["psi_peak"].as_f64().unwrap();
    assert!((psi - 0.01251).abs() < 0.000005, "psi_peak {psi}");
}

#[test]
fn unknown_parameter_suggests_the_nearest_name() {
    let o = shimmy(&["simulate", "--set", "sigm=0.3"]);
    assert_user_error(&o, "sigma");
    assert_eq!(stderr(&o).lines().count(), 1, "{}", stderr(&o));
}

#[test]
fn malformed_value_is_named() {
    let o = shimmy(&["simulate", "--set", "sigma=abc"]);
    assert_user_error(&o, "sigma");
}

#[test]
fn non_physical_value_is_named() {
    let o = shimmy(&["simulate", "--set", "sigma=0"]);
    assert_user_error(&o, "sigma");
    let o = shimmy(&["simulate", "--set", "V=-3"]);
    assert_user_error(&o, "'V'");
}

#[test]
fn malformed_file_reports_line_and_column() {
    let path = temp_file("bad.toml", "sigma = 0.4\nr = = 3\n");
    let o = shimmy(&["simulate", "--params", path.to_str().unwrap()]);
    assert_user_error(&o, "bad.toml:2:");
    let path = temp_file("bad.json", "{\n  \"sigma\": 0.4,\n  \"r\": ,\n}\n");
    let o = shimmy(&["simulate", "--params", path.to_str().unwrap()]);
    assert_user_error(&o, "bad.json:3:");
}

#[test]
fn unreadable_file_is_named() {
    let o = shimmy(&["simulate", "--params", "/nonexistent/params.toml"]);
    assert_user_error(&o, "/nonexistent/params.toml");
}

#[test]
fn params_file_is_applied() {
    // The starting point with the paper's S1† device, as one JSON table.
    let mut table: serde_json::Map<String, serde_json::Value> =
        serde_json::from_str(&std::fs::read_to_string(starting_point()).unwrap()).unwrap();
    table.insert("k".into(), 1.43e5.into());
    table.insert("c".into(), 1.18e4.into());
    let path = temp_file("good.json", &serde_json::Value::Object(table).to_string());
    let o = shimmy(&[
        "simulate",
        "--layout",
        "s1",
        "--params",
        path.to_str().unwrap(),
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    // The paper's S1† device on the starting point: 0.01311 rad (docs/model.md).
    assert!((v["psi_peak"].as_f64().unwrap() - 0.01311).abs() < 0.000005);
}

#[test]
fn unknown_layout_lists_the_layouts() {
    let o = shimmy(&["simulate", "--layout", "s3"]);
    assert_user_error(&o, "s3");
    assert!(stderr(&o).contains("s1"), "{}", stderr(&o));
}

#[test]
fn default_layout_cannot_be_optimised() {
    let o = shimmy(&["optimise", "--layout", "default"]);
    assert_user_error(&o, "s1");
}

#[test]
fn bad_speed_range_is_an_error() {
    let o = shimmy(&["stability", "--speed-range", "100:10"]);
    assert_user_error(&o, "speed-range");
    let o = shimmy(&["stability", "--speed-range", "0:10"]);
    assert_user_error(&o, "speed-range");
}

#[test]
fn optimise_s1_json_meets_the_constraint() {
    let o = shimmy(&["optimise", "--layout", "s1", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["feasible"], true);
    assert!(v["t_settle"].as_f64().unwrap() <= 0.110);
    // The paper's S1 optimum is 0.0125 rad; ours must be no worse (rounding ±0.00005).
    assert!(v["psi_peak"].as_f64().unwrap() <= 0.01255);
}

#[test]
fn stability_json_reports_the_critical_speed() {
    let o = shimmy(&["stability", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(v["modes"].as_array().unwrap().len() >= 4);
    assert!(v.get("critical_speed").is_some());
}

#[test]
fn clap_usage_errors_are_one_line_with_the_suggestion_and_the_help_hint() {
    for (args, needles) in [
        (
            vec!["simulate", "--layot", "s1"],
            vec!["'--layot'", "'--layout'", "try '--help'"],
        ),
        (
            vec!["simulate", "--layout", "s3"],
            vec!["'s3'", "s1", "try '--help'"],
        ),
        (
            vec!["simulat"],
            vec!["'simulat'", "'simulate'", "try '--help'"],
        ),
    ] {
        let o = shimmy(&args);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.starts_with("error: "), "{args:?}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
        for n in needles {
            assert!(err.contains(n), "{args:?}: expected {n} in {err}");
        }
    }
    // --help is an answer: exit 0, the usage on stdout.
    let o = shimmy(&["simulate", "--help"]);
    assert_eq!(o.status.code(), Some(0));
    assert!(String::from_utf8_lossy(&o.stdout).contains("Usage:"));
}
