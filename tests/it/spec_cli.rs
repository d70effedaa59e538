//! `shimmy simulate|optimise|stability --spec FILE` and the stability scan's intervals,
//! through the binary.

use serde_json::Value;
use std::process::{Command, Output};

const S2: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/examples/specs/fokker100-s2.shimmy"
);

fn shimmy(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_shimmy"))
        .args(args)
        .output()
        .expect("the binary runs")
}

fn json(args: &[&str]) -> Value {
    let o = shimmy(args);
    assert!(
        o.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    serde_json::from_slice(&o.stdout).expect("JSON")
}

fn error(args: &[&str]) -> String {
    let o = shimmy(args);
    assert_eq!(o.status.code(), Some(2), "{args:?}");
    let e = String::from_utf8_lossy(&o.stderr).to_string();
    assert_eq!(e.lines().count(), 1, "{args:?}: one line, got {e}");
    e
}

#[test]
fn the_s2_spec_file_gives_the_compiled_layouts_metrics() {
    let file = json(&["simulate", "--spec", S2, "--json"]);
    let layout = json(&["simulate", "--layout", "s2", "--json"]);
    for key in [
        "psi_peak",
        "t_psi_peak",
        "t_settle",
        "second_peak",
        "lambda_max",
        "v1_max",
        "band",
    ] {
        let (a, b) = (file[key].as_f64().unwrap(), layout[key].as_f64().unwrap());
        // The same spec through model! and at run time: A agrees to 1e-12 (tests/spec_file.rs),
        // the same solver runs on it, so the metrics agree to the same relative 1e-12.
        assert!(
            (a - b).abs() <= 1e-12 * b.abs(),
            "{key}: spec {a}, layout {b}"
        );
    }
}

#[test]
fn a_spec_without_the_fokker_states_has_no_lambda_or_v1() {
    let dir = std::env::temp_dir().join(format!("shimmy-spec-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("osc.shimmy");
    std::fs::write(
        &path,
        "pub struct Osc;\nparams { m = 1.0 positive, k = 4.0, c = 0.4 }\ncoordinates { q }\nmass m on q;\nspring k on q;\ndamper c on q;\ninitial { q = 0.1 }\n",
    )
    .unwrap();
    let p = path.to_str().unwrap();
    let v = json(&["simulate", "--spec", p, "--output", "q", "--json"]);
    // q(0) = 0.1 from the file's initial block, released at rest: the peak is the start.
    assert!((v["psi_peak"].as_f64().unwrap() - 0.1).abs() < 1e-12, "{v}");
    assert!(
        v.get("lambda_max").is_none() && v.get("v1_max").is_none(),
        "{v}"
    );
    // ω² = k/m = 4, ζ = c / (2 √(k m)) = 0.1: the eigenvalues are −0.2 ± 1.98997 i.
    let eig = v["eigenvalues"].as_array().unwrap();
    assert!(
        eig.iter()
            .all(|z| (z[0].as_f64().unwrap() + 0.2).abs() < 1e-12),
        "{v}"
    );
    let e = error(&["simulate", "--spec", p, "--output", "qq"]);
    assert!(e.contains("'qq'") && e.contains("`q`"), "{e}");
    let e = error(&["simulate", "--spec", p, "--output", "q", "--set", "m=-1"]);
    assert!(e.contains("`m`") || e.contains("'m'"), "{e}");
    let e = error(&["optimise", "--spec", p, "--output", "q"]);
    assert!(e.contains("--vary"), "{e}");
    let e = error(&["optimise", "--spec", p, "--output", "q", "--vary", "cc=1:2"]);
    assert!(e.contains("cc"), "{e}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn malformed_spec_files_are_one_located_error() {
    let dir = std::env::temp_dir().join(format!("shimmy-spec-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for (text, at) in [
        (
            "pub struct X;\nparams { m = -1.0 positive }\ncoordinates { q }\nmass m on q;\n",
            ":2:",
        ),
        (
            "pub struct X;\nparams { m = 1.0 }\ncoordinates { q }\nmass mm on q;\n",
            ":4:",
        ),
        (
            "pub struct X;\nparams { m = 1.0 }\ncoordinates { q }\nmas m on q;\n",
            ":4:1",
        ),
    ] {
        let path = dir.join("bad.shimmy");
        std::fs::write(&path, text).unwrap();
        let p = path.to_str().unwrap();
        for cmd in ["simulate", "stability"] {
            let e = error(&[cmd, "--spec", p]);
            assert!(e.contains(&format!("bad.shimmy{at}")), "{text}: {e}");
        }
    }
    let e = error(&["simulate", "--spec", "/nonexistent/x.shimmy"]);
    assert!(e.contains("x.shimmy"), "{e}");
    std::fs::remove_dir_all(&dir).ok();
}

fn max_re(v: &Value) -> f64 {
    v["eigenvalues"]
        .as_array()
        .unwrap()
        .iter()
        .map(|z| z[0].as_f64().unwrap())
        .fold(f64::NEG_INFINITY, f64::max)
}

#[test]
fn the_scan_reports_the_band_that_closes_again() {
    // Independent of the scan: the eigenvalues at single speeds. The default gear is unstable
    // at 500 m/s and stable again at 5 000 m/s.
    let at = |v: &str| {
        json(&[
            "stability",
            "--set",
            &format!("V={v}"),
            "--speed-range",
            "1:2",
            "--json",
        ])
    };
    assert!(max_re(&at("500")) > 0.0);
    assert!(max_re(&at("5000")) < 0.0);
    assert!(max_re(&at("100")) < 0.0);
    let s = json(&["stability", "--speed-range", "1:1e4", "--json"]);
    let bands = s["unstable_intervals"].as_array().unwrap();
    assert_eq!(bands.len(), 1, "{s}");
    let (lo, hi) = (bands[0][0].as_f64().unwrap(), bands[0][1].as_f64().unwrap());
    assert!(
        lo > 100.0 && lo < 500.0 && hi > 500.0 && hi < 5000.0,
        "{lo}..{hi}"
    );
    // Each end is a zero of max Re λ: just inside the band unstable, just outside stable.
    for (v, unstable) in [
        (lo * 0.999, false),
        (lo * 1.001, true),
        (hi * 0.999, true),
        (hi * 1.001, false),
    ] {
        assert_eq!(max_re(&at(&v.to_string())) > 0.0, unstable, "V = {v}");
    }
    assert_eq!(s["complete"], Value::Bool(true), "{s}");
    // Over 1:1e6 the band around 500 m/s is found too (the scan may stop at its evaluation
    // cap; it must then say so, in the JSON it still prints and by exit code 2).
    let o = shimmy(&["stability", "--speed-range", "1:1e6", "--json"]);
    let w: Value = serde_json::from_slice(&o.stdout).expect("JSON, complete or not");
    let expected_code = if w["complete"] == Value::Bool(true) {
        0
    } else {
        2
    };
    assert_eq!(o.status.code(), Some(expected_code), "{w}");
    let found = w["unstable_intervals"]
        .as_array()
        .unwrap()
        .iter()
        .any(|b| b[0].as_f64().unwrap() < 500.0 && b[1].as_f64().unwrap() > 500.0);
    assert!(found, "{w}");
    if w["complete"] == Value::Bool(false) {
        assert!(w["status"].as_str().unwrap().contains("cut short"), "{w}");
    }
    let d = json(&[
        "stability",
        "--device",
        "spring(k) | damper(c)",
        "--speed-range",
        "1:1e4",
        "--json",
    ]);
    // The run-time derivation of the same gear: A agrees to a few ulps, the crossings to the
    // scan's relative tolerance 1e-10; 1e-9 relative leaves room for both.
    let (dv, sv) = (&d["unstable_intervals"][0], &s["unstable_intervals"][0]);
    for k in 0..2 {
        let (a, b) = (dv[k].as_f64().unwrap(), sv[k].as_f64().unwrap());
        assert!((a - b).abs() <= 1e-9 * b, "{a} vs {b}");
    }
    let f = json(&[
        "stability",
        "--spec",
        S2,
        "--speed-range",
        "1:1e4",
        "--json",
    ]);
    assert!(
        !f["unstable_intervals"].as_array().unwrap().is_empty(),
        "{f}"
    );
    let e = error(&["stability", "--min-damping", "1.5"]);
    assert!(e.contains("--min-damping"), "{e}");
}
