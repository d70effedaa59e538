//! `shimmy search`: bad input is refused before any work and loses nothing; shards merged
//! equal one run; resume completes a cut run to the same result; a device with a cyclic motion
//! (zero eigenvalue) is judged on ψ alone; the ranking's near-tie rule.
//!
//! Searches here are 1-element (3 networks) so that the suite stays short; the full N = 5 run
//! is the bench `search` and the command in BENCHMARKS.md.

use clap::Parser;
use shimmy::cli::Cli;
use shimmy::gear::model::GearModel;
use shimmy::gear::runtime::RuntimeGear;
use shimmy::search::network::{NetworkResult, NetworkStatus, optimise_network};
use shimmy::search::rank::rank;
use shimmy::search::settings::SearchSettings;
use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("shimmy-search-test-{}-{name}", std::process::id()));
    let _ = fs::remove_dir_all(&d);
    d
}

fn run(args: &[&str]) -> Result<String, String> {
    let mut full = vec!["shimmy", "search"];
    full.extend_from_slice(args);
    if args.first() != Some(&"merge") {
        full.push("--quiet");
    }
    let cli = Cli::try_parse_from(full).map_err(|e| e.to_string())?;
    let mut out = Vec::new();
    shimmy::commands::run(cli.command, &mut out).map_err(|e| e.to_string())?;
    Ok(String::from_utf8(out).unwrap())
}

fn networks(dir: &Path) -> serde_json::Value {
    let text = fs::read_to_string(dir.join("search.json")).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    // The timing differs between runs; everything else must not.
    for n in v["networks"].as_array_mut().unwrap() {
        n.as_object_mut().unwrap().remove("timing");
    }
    serde_json::json!({"networks": v["networks"], "ranking": v["ranking"]})
}

#[test]
fn bad_input_is_refused_before_any_work() {
    let out = tmp("bad");
    let o = out.to_str().unwrap();
    for (args, needle) in [
        (vec!["--max-elements", "0", "--out", o], "--max-elements"),
        (vec!["--max-elements", "8", "--out", o], "--max-elements"),
        (
            vec!["--max-elements", "1", "--shard", "0/4", "--out", o],
            "--shard '0/4'",
        ),
        (
            vec!["--max-elements", "1", "--shard", "5/4", "--out", o],
            "--shard '5/4'",
        ),
        (
            vec!["--max-elements", "1", "--shard", "x", "--out", o],
            "--shard 'x'",
        ),
        (
            vec!["--max-elements", "1", "--set", "nonsense=1", "--out", o],
            "nonsense",
        ),
        (
            vec!["--max-elements", "1", "--speed=-3", "--out", o],
            "--speed",
        ),
        (
            vec!["--max-elements", "1", "--jobs", "0", "--out", o],
            "--jobs",
        ),
        (
            vec!["--max-elements", "1", "--max-mode-rate", "inf", "--out", o],
            "--max-mode-rate",
        ),
        (
            vec!["--max-elements", "1", "--max-mode-rate=-1e300", "--out", o],
            "--max-mode-rate",
        ),
    ] {
        let e = run(&args).expect_err(&format!("{args:?} must fail"));
        assert!(
            e.contains(needle),
            "{args:?}: error '{e}' does not name {needle}"
        );
        assert!(
            !out.exists(),
            "{args:?}: wrote {} before refusing",
            out.display()
        );
    }
}

#[test]
fn unwritable_out_is_refused() {
    let dir = tmp("unwritable");
    fs::create_dir_all(&dir).unwrap();
    // A directory cannot be made under a regular file, whoever runs the test.
    let file = dir.join("a-file");
    fs::write(&file, "keep me\n").unwrap();
    let out = file.join("out");
    let e = run(&["--max-elements", "1", "--out", out.to_str().unwrap()]).unwrap_err();
    assert!(e.contains("not writable") && e.contains("a-file"), "{e}");
    assert_eq!(fs::read_to_string(&file).unwrap(), "keep me\n");
}

#[test]
fn corrupt_or_existing_results_are_never_overwritten() {
    let dir = tmp("corrupt");
    fs::create_dir_all(&dir).unwrap();
    let results = dir.join("search.jsonl");
    let garbage = "{\"index\": 0, \"key\": \"k\"\nnot json at all\n";
    fs::write(&results, garbage).unwrap();
    let d = dir.to_str().unwrap();
    let e = run(&["--max-elements", "1", "--out", d, "--resume"]).unwrap_err();
    assert!(
        e.contains("search.jsonl:1:"),
        "error names the file and line: {e}"
    );
    let e = run(&["--max-elements", "1", "--out", d]).unwrap_err();
    assert!(e.contains("search.jsonl"), "{e}");
    assert_eq!(
        fs::read_to_string(&results).unwrap(),
        garbage,
        "nothing lost"
    );
    assert!(!dir.join("manifest.json").exists());
}

#[test]
fn two_shards_merged_equal_one_run_and_resume_completes_a_cut_run() {
    let whole = tmp("whole");
    let (a, b, merged) = (tmp("shard-a"), tmp("shard-b"), tmp("merged"));
    let s = |p: &PathBuf| p.to_str().unwrap().to_string();
    let table = run(&["--max-elements", "1", "--out", &s(&whole)]).unwrap();
    assert!(table.contains("3 networks"), "{table}");
    run(&["--max-elements", "1", "--shard", "1/2", "--out", &s(&a)]).unwrap();
    // A merge with a shard missing is refused.
    let e = run(&["merge", &s(&a), "--out", &s(&merged)]).unwrap_err();
    assert!(e.contains("shard 2/2 is missing"), "{e}");
    run(&["--max-elements", "1", "--shard", "2/2", "--out", &s(&b)]).unwrap();
    run(&["merge", &s(&a), &s(&b), "--out", &s(&merged)]).unwrap();
    assert_eq!(networks(&merged), networks(&whole));

    // Cut the whole run after its first result, resume it: the same result.
    let cut = tmp("cut");
    fs::create_dir_all(&cut).unwrap();
    fs::copy(whole.join("manifest.json"), cut.join("manifest.json")).unwrap();
    let first = fs::read_to_string(whole.join("search.jsonl")).unwrap();
    let first = first.lines().next().unwrap().to_string() + "\n";
    fs::write(cut.join("search.jsonl"), &first).unwrap();
    run(&["--max-elements", "1", "--out", &s(&cut), "--resume"]).unwrap();
    assert!(
        fs::read_to_string(cut.join("search.jsonl"))
            .unwrap()
            .starts_with(&first)
    );
    assert_eq!(networks(&cut), networks(&whole));
    // Other settings on resume are refused.
    let e = run(&[
        "--max-elements",
        "1",
        "--seed",
        "7",
        "--out",
        &s(&cut),
        "--resume",
    ])
    .unwrap_err();
    assert!(e.contains("other settings"), "{e}");
}

/// S(c,b), damper in series with an inerter: the node between them has no spring, so A has a
/// zero eigenvalue (the node's angle is cyclic). ψ does not see it (k_ψ holds ψ), so the device
/// is optimised and ranked on ψ like any other: it must come out feasible and DP5-verified.
#[test]
fn search_cyclic() {
    let nets = shimmy::search::networks(2);
    let (i, net) = nets
        .iter()
        .enumerate()
        .find(|(_, n)| n.key() == "S(c,b)")
        .unwrap();
    let r = optimise_network(i, net, &SearchSettings::default(), &Default::default());
    assert_eq!(r.status, NetworkStatus::Feasible, "{r:?}");
    assert!(r.dp5.as_ref().unwrap().agrees);
    let mut m = RuntimeGear::new(&r.expression).unwrap();
    for (n, v) in &r.values {
        m.set(n, *v).unwrap();
    }
    let a = m.state_matrix().unwrap();
    let eig = a.complex_eigenvalues();
    let scale = eig.iter().map(|z| z.norm()).fold(0.0, f64::max);
    // Zero up to rounding of the eigen-solver (1e-9 of the largest modulus).
    assert!(eig.iter().any(|z| z.norm() < 1e-9 * scale), "{eig}");
}

fn result(key: &str, psi: f64, second: f64, t: f64, status: NetworkStatus) -> NetworkResult {
    NetworkResult {
        index: 0,
        key: key.into(),
        expression: String::new(),
        elements: 1,
        composition: [1, 0, 0],
        values: BTreeMap::new(),
        psi_peak: Some(psi),
        t_settle: Some(t),
        second_peak: Some(second),
        feasible: status == NetworkStatus::Feasible,
        evaluations: 1,
        status,
        dp5: None,
        message: String::new(),
        seed: 0,
        refused: 0,
        timing: Default::default(),
    }
}

/// Hand-made results: A and B are within 0.1 % (B's smaller second peak wins), C is 0.2 %
/// above A (its own group, despite the smallest second peak), D is infeasible and lower.
#[test]
fn ranking_breaks_near_ties_by_second_peak() {
    let rs = vec![
        result("A", 0.0100000, 0.004, 0.10, NetworkStatus::Feasible),
        result("B", 0.0100090, 0.003, 0.10, NetworkStatus::Feasible),
        result("C", 0.0100200, 0.001, 0.10, NetworkStatus::Feasible),
        result("D", 0.0090000, 0.001, 0.20, NetworkStatus::Infeasible),
        result("E", 0.0100050, 0.003, 0.09, NetworkStatus::Feasible),
    ];
    let keys: Vec<&str> = rank(&rs)
        .order
        .iter()
        .map(|&i| rs[i].key.as_str())
        .collect();
    // E ties B on second peak and settles sooner.
    assert_eq!(keys, ["E", "B", "A", "C", "D"]);
}

/// The fastest-mode cap must not touch the paper's devices: S1, S2, S1†, S2† and the default
/// damper on the gear, as `spring | damper | inerter`, keep their fastest mode a factor of
/// several below the cap (the margin is what lets the search reach them and their neighbours).
#[test]
fn mode_cap_keeps_the_paper_devices() {
    use shimmy::paper::Case;
    use shimmy::search::mode_cap::{DEFAULT_MAX_MODE_RATE, spectral_radius};
    for case in [
        Case::Default,
        Case::S1,
        Case::S2,
        Case::S1Dagger,
        Case::S2Dagger,
    ] {
        let d = shimmy::study::paper_device(case);
        // S1 and the default have no inerter: their own network, spring ∥ damper.
        let expr = if d.b > 0.0 {
            "spring(k) | damper(c) | inerter(b)"
        } else {
            "spring(k) | damper(c)"
        };
        let mut m = RuntimeGear::new(expr).unwrap();
        m.set("k", d.k).unwrap();
        m.set("c", d.c).unwrap();
        if d.b > 0.0 {
            m.set("b", d.b).unwrap();
        }
        let n = m.state_count();
        let mut a = vec![0.0; n * n];
        m.state_matrix_into(&mut a).unwrap();
        let rate = spectral_radius(&a, n);
        assert!(
            rate < DEFAULT_MAX_MODE_RATE / 3.0,
            "{case:?}: fastest mode {rate:.3e} 1/s too close to the cap"
        );
    }
}

/// A fast mode is refused with a message naming the cap, and the refusal is counted; the
/// same device at a moderate value is accepted. A damper c alone between the massless ε node
/// and the ground relaxes ε against the structural spring k_ψ = 6.45e5 N m/rad at the rate
/// k_ψ / c (by hand, independent of the code under test): 6.45e4 1/s for c = 10, above the
/// 1e4 1/s cap; 645 1/s for c = 1e3, below it.
#[test]
fn mode_cap_refuses_a_stiff_corner() {
    use shimmy::search::mode_cap::{DEFAULT_MAX_MODE_RATE, ModeCapped};
    let plain = RuntimeGear::new("damper(c1)").unwrap();
    let mut m = ModeCapped::new(Box::new(plain), DEFAULT_MAX_MODE_RATE);
    let exp = shimmy::experiment::Experiment::default();
    m.set("c1", 10.0).unwrap();
    let e = exp.psi_of(&m).unwrap_err().to_string();
    assert!(e.contains("fastest mode") && e.contains("cap"), "{e}");
    assert_eq!(m.refused(), 1);
    m.set("c1", 1e3).unwrap();
    let psi = exp.psi_of(&m).unwrap();
    assert!(psi.peak.is_finite() && psi.peak > 0.0);
    assert_eq!(m.refused(), 1);
}
