//! Issue 13 item by item, on the `shimmy` binary: no hang, no wrong answer with exit 0, no
//! non-physical input accepted. Each run has a time limit, so a hang fails instead of blocking.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

/// Far above a normal run (< 1 s); the issue's bound for any input.
const LIMIT: Duration = Duration::from_secs(5);

fn shimmy_in(dir: Option<&Path>, args: &[&str], limit: Duration) -> Output {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_shimmy"));
    cmd.args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    if let Some(d) = dir {
        cmd.current_dir(d);
    }
    let mut child = cmd.spawn().expect("the shimmy binary starts");
    let start = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > limit {
            let _ = child.kill();
            panic!("shimmy {args:?} did not end within {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    child.wait_with_output().unwrap()
}

fn shimmy(args: &[&str]) -> Output {
    shimmy_in(None, args, LIMIT)
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Exit 2, one `error:` line containing every needle, no panic.
fn assert_refused(o: &Output, needles: &[&str]) {
    let err = stderr(o);
    assert_eq!(
        o.status.code(),
        Some(2),
        "stdout: {}\nstderr: {err}",
        stdout(o)
    );
    assert!(err.starts_with("error: "), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    for n in needles {
        assert!(err.contains(n), "expected '{n}' in: {err}");
    }
}

fn scratch(name: &str) -> PathBuf {
    let dir =
        std::env::temp_dir().join(format!("shimmy-reliability-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

// Item 1: extreme magnitudes end at once with an error naming the parameter.

#[test]
fn extreme_parameters_are_refused_by_name() {
    for (args, name) in [
        (vec!["simulate", "--set", "k=1e160"], "'k'"),
        (vec!["simulate", "--set", "c=1e-200"], "'c'"),
        (
            vec!["optimise", "--layout", "s1", "--set", "C_Fa=1e200"],
            "'C_Fa'",
        ),
        (vec!["stability", "--set", "sigma=1e-308"], "'sigma'"),
        (
            vec!["simulate", "--method", "rk4", "--set", "k_phi=1.9e234"],
            "'k_phi'",
        ),
    ] {
        let o = shimmy(&args);
        assert_refused(&o, &[name, "out of the range"]);
        // The old wording named a setting the user never set.
        assert!(!stderr(&o).contains("window"), "{}", stderr(&o));
    }
}

#[test]
fn an_extreme_speed_range_names_the_option() {
    let o = shimmy(&["stability", "--speed-range", "1:1e308"]);
    assert_refused(&o, &["--speed-range", "upper end"]);
}

// Item 2: a run that stopped early is never printed as complete.

#[test]
fn a_cut_short_dp5_run_is_marked_partial_and_exits_2() {
    let o = shimmy(&["simulate", "--set", "c=1e-3", "--method", "dp5"]);
    assert_refused(&o, &["--allow-partial", "stopped early"]);
    assert!(stdout(&o).contains("PARTIAL"), "{}", stdout(&o));
    assert!(stdout(&o).contains("t_settle    unknown"), "{}", stdout(&o));

    let o = shimmy(&[
        "simulate",
        "--set",
        "c=1e-3",
        "--method",
        "dp5",
        "--allow-partial",
        "--json",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["status"], "partial");
    // It stopped inside the 0.5 s window.
    let t = v["t_reached"].as_f64().unwrap();
    assert!(t > 0.0 && t < 0.5, "t_reached {t}");
}

#[test]
fn a_whole_run_says_complete() {
    let o = shimmy(&["simulate", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["status"], "complete");
    assert!(v["t_reached"].is_null());
}

// Item 3: physically forbidden values are refused by name.

#[test]
fn non_physical_values_are_refused_by_name() {
    for (args, needles) in [
        (vec!["simulate", "--set", "m1=-578"], vec!["m1", "positive"]),
        (
            vec!["simulate", "--set", "C_Fa=-2e6"],
            vec!["C_Fa", "positive"],
        ),
        (
            vec!["simulate", "--set", "tau1=-72"],
            vec!["tau1", "positive"],
        ),
        (
            vec!["simulate", "--set", "zeta_n=-0.1"],
            vec!["zeta_n", "nonnegative"],
        ),
        (
            vec!["simulate", "--layout", "s2", "--set", "c=-1e4"],
            vec!["'c'", "nonnegative"],
        ),
        (
            vec!["simulate", "--layout", "s2", "--set", "k=-1"],
            vec!["'k'", "nonnegative"],
        ),
        (
            vec!["simulate", "--layout", "s1", "--set", "b=-5"],
            vec!["'b'", "s1"],
        ),
        (
            vec!["simulate", "--layout", "default", "--set", "b=100"],
            vec!["'b'"],
        ),
    ] {
        assert_refused(&shimmy(&args), &needles);
    }
}

#[test]
fn zero_is_accepted_where_the_domain_is_nonnegative() {
    // ζ = 0 (an undamped lateral mode) and a device without a spring (k = 0) are physical.
    let o = shimmy(&["simulate", "--set", "zeta_n=0", "--set", "k=0", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
}

// Item 4: infeasible results are never presented as optima.

#[test]
fn an_infeasible_optimisation_says_so_first_and_exits_2() {
    let o = shimmy(&["optimise", "--layout", "s1", "--t-settle-max", "0.01"]);
    assert_refused(&o, &["INFEASIBLE"]);
    let out = stdout(&o);
    assert!(
        out.lines().next().unwrap_or("").starts_with("INFEASIBLE"),
        "{out}"
    );
    assert!(!out.contains("optimum ("), "{out}");

    let o = shimmy(&[
        "optimise",
        "--layout",
        "s1",
        "--t-settle-max",
        "0.01",
        "--json",
    ]);
    assert_eq!(o.status.code(), Some(2));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["feasible"], false);
    assert_eq!(v["status"], "infeasible");
}

#[test]
fn reproduce_marks_infeasible_rows() {
    let dir = scratch("infeasible");
    let out = dir.join("out");
    let o = shimmy_in(
        None,
        &[
            "reproduce",
            "--quiet",
            "--set",
            "V=500",
            "--out",
            out.to_str().unwrap(),
        ],
        Duration::from_secs(120),
    );
    // An infeasible case is a result that is not what was asked for: printed and written,
    // marked, and exit code 2 (issue 21, finding 8).
    assert_refused(&o, &["INFEASIBLE"]);
    let text = stdout(&o);
    let results: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("results.json")).unwrap()).unwrap();
    // Every case results.json calls infeasible is marked in the tables, and only those.
    let mut infeasible = 0;
    for key in ["s1", "s2", "s1_dagger", "s2_dagger"] {
        if results[key]["feasible"] == false {
            infeasible += 1;
        }
    }
    assert!(
        infeasible > 0,
        "V = 500 m/s was infeasible for some case when the issue was filed"
    );
    let marked = text.lines().filter(|l| l.contains(" INFEASIBLE")).count();
    assert_eq!(marked, infeasible, "{text}");
    assert!(text.contains("INFEASIBLE: "), "{text}");
    let _ = std::fs::remove_dir_all(&dir);
}

// Item 5: negative numbers are option values, judged on their meaning.

#[test]
fn negative_option_values_are_judged_not_taken_for_flags() {
    for (args, needle) in [
        (vec!["simulate", "--band-ref", "-0.001"], "--band-ref"),
        (
            vec!["optimise", "--layout", "s1", "--t-settle-max", "-1"],
            "--t-settle-max",
        ),
        (
            vec!["optimise", "--layout", "s1", "--second-peak", "-0.001"],
            "--second-peak",
        ),
        (vec!["stability", "--speed-range", "-5:5"], "--speed-range"),
    ] {
        let o = shimmy(&args);
        assert_refused(&o, &[needle, "positive"]);
        assert!(
            !stderr(&o).contains("unexpected argument"),
            "{}",
            stderr(&o)
        );
    }
    let o = shimmy(&["stability", "--speed-range", "-5:5"]);
    assert!(stderr(&o).contains("0 < A < B"), "{}", stderr(&o));
}

// Item 6: output is atomic.

#[test]
fn an_unwritable_out_fails_before_any_work() {
    let dir = scratch("unwritable");
    let file = dir.join("a-file");
    std::fs::write(&file, "not a folder").unwrap();
    let under_file = file.join("out");
    // Without --quiet the study would print progress lines first.
    for out in [&under_file, &file] {
        let o = shimmy(&["reproduce", "--out", out.to_str().unwrap()]);
        assert_refused(&o, &["cannot write to"]);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn reproduce_replaces_only_its_own_files() {
    // Issue 21, finding 1: `--out` used to be replaced whole, deleting whatever else it held.
    let dir = scratch("atomic");
    let out = dir.join("out");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("stale.txt"), "the user's own file").unwrap();
    std::fs::write(out.join("results.json"), "old").unwrap();
    let o = shimmy_in(
        None,
        &["reproduce", "--quiet", "--out", out.to_str().unwrap()],
        Duration::from_secs(120),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert_ne!(
        std::fs::read_to_string(out.join("results.json")).unwrap(),
        "old"
    );
    assert_eq!(
        std::fs::read_to_string(out.join("stale.txt")).unwrap(),
        "the user's own file"
    );
    let leftovers: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .chain(std::fs::read_dir(&out).unwrap())
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with('.'))
        .collect();
    assert!(leftovers.is_empty(), "temporary files left: {leftovers:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_failing_reproduce_leaves_the_old_out_untouched() {
    let dir = scratch("keep");
    let out = dir.join("out");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("results.json"), "old").unwrap();
    // Refused at the parameters: nothing may be written.
    let o = shimmy(&[
        "reproduce",
        "--out",
        out.to_str().unwrap(),
        "--set",
        "m1=-1",
    ]);
    assert_refused(&o, &["m1"]);
    assert_eq!(
        std::fs::read_to_string(out.join("results.json")).unwrap(),
        "old"
    );
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1);
    let _ = std::fs::remove_dir_all(&dir);
}

// Item 7: the smaller ones.

#[test]
fn huge_values_print_in_scientific_notation() {
    let o = shimmy(&["simulate", "--band-ref", "1e300"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    let longest = out
        .split(|c: char| !c.is_ascii_digit())
        .map(str::len)
        .max()
        .unwrap_or(0);
    assert!(longest < 20, "{out}");
    assert!(out.contains("1.0000e299"), "{out}");
}

#[test]
fn a_stiff_unstable_gear_is_called_unstable() {
    let o = shimmy(&["simulate", "--set", "I_psi_tot=1e-6"]);
    match o.status.code() {
        Some(0) => assert!(stdout(&o).contains("UNSTABLE"), "{}", stdout(&o)),
        _ => assert_refused(&o, &["unstable"]),
    }
    assert!(!stderr(&o).contains("state component"), "{}", stderr(&o));
}

#[test]
fn two_params_objects_in_json_are_refused() {
    let dir = scratch("dup");
    let path = dir.join("p.json");
    std::fs::write(
        &path,
        r#"{"params": {"sigma": 0.3}, "params": {"sigma": 0.4}}"#,
    )
    .unwrap();
    let o = shimmy(&["simulate", "--params", path.to_str().unwrap()]);
    assert_refused(&o, &["'params' is given twice", "p.json:1:"]);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_byte_order_mark_in_json_is_ignored() {
    let dir = scratch("bom");
    let path = dir.join("p.json");
    std::fs::write(&path, "\u{feff}{\"sigma\": -0.3}").unwrap();
    // The value is read (and then judged), not refused as a syntax error.
    let o = shimmy(&["simulate", "--params", path.to_str().unwrap()]);
    assert_refused(&o, &["sigma", "positive"]);
    std::fs::write(&path, "\u{feff}{\"sigma\": 0.3732179389176278}").unwrap();
    let o = shimmy(&["simulate", "--params", path.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let _ = std::fs::remove_dir_all(&dir);
}

/// A calibration stopped by its evaluation cap is printed (and written) marked INCOMPLETE and
/// exits with 2; the default run converges (step test after 7 iterations) and exits 0. Before
/// the fix a capped run printed its status string only and exited 0.
#[test]
fn a_calibration_stopped_by_its_cap_exits_2_marked() {
    let o = shimmy(&["calibrate", "--max-evaluations", "3", "--json", "--quiet"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("\"complete\": false"), "{out}");
    assert!(
        stderr(&o).contains("calibration is incomplete"),
        "{}",
        stderr(&o)
    );
    assert_eq!(stderr(&o).lines().count(), 1, "{}", stderr(&o));

    let o = shimmy(&["calibrate", "--max-evaluations", "3", "--quiet"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).starts_with("INCOMPLETE: "));

    let o = shimmy(&["calibrate", "--json", "--quiet"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("\"complete\": true"));

    let o = shimmy(&["calibrate", "--max-evaluations", "0"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
}
