//! The progress hook: the search and the calibration report every unit of work through it, the
//! count reaching the stage's total; and the command line keeps stderr free of progress when
//! `--quiet` is given or stderr is not a terminal (here it is a pipe).

use shimmy::calibration::{self, CalibrationSettings, Config, Quantity, Target, UNKNOWNS};
use shimmy::experiment::Experiment;
use shimmy::gear::GearParams;
use shimmy::paper::{Case, Reported};
use shimmy::progress::Progress;
use shimmy::search::settings::SearchSettings;
use std::path::PathBuf;
use std::process::Command;
use std::sync::Mutex;

/// Every call a run makes on its hook, in order.
#[derive(Default)]
struct Record {
    starts: Mutex<Vec<(String, u64)>>,
    updates: Mutex<Vec<u64>>,
    notes: Mutex<Vec<String>>,
}

impl Progress for Record {
    fn start(&self, what: &str, total: u64) {
        self.starts.lock().unwrap().push((what.to_string(), total));
    }
    fn update(&self, done: u64) {
        self.updates.lock().unwrap().push(done);
    }
    fn note(&self, note: &str) {
        self.notes.lock().unwrap().push(note.to_string());
    }
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!(
        "shimmy-progress-test-{}-{name}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn the_search_counts_every_network_up_to_the_total() {
    let settings = SearchSettings {
        max_elements: 1,
        ..Default::default()
    };
    let dir = tmp("hook");
    let mut file = std::fs::File::create(dir.join("search.jsonl")).unwrap();
    let record = Record::default();
    let results = shimmy::search::run_networks(
        &settings,
        &Experiment::default(),
        &[],
        &mut file,
        Some(2),
        &record,
    )
    .unwrap();
    // One element: a spring, a damper, an inerter.
    assert_eq!(results.len(), 3);
    assert_eq!(
        *record.starts.lock().unwrap(),
        [("networks".to_string(), 3)]
    );
    // Counted under the store's lock: 1, 2, 3 whichever thread finished first.
    assert_eq!(*record.updates.lock().unwrap(), [1, 2, 3]);
    let mut notes = record.notes.lock().unwrap().clone();
    notes.sort();
    let mut keys: Vec<String> = results.iter().map(|r| r.key.clone()).collect();
    keys.sort();
    assert_eq!(notes, keys);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_calibration_counts_each_residual_evaluation_within_its_budget() {
    let exp = Experiment::default();
    let start = GearParams::default();
    // One unknown fitted to one smooth target (ψ_peak of the default device) at σ · 0.95.
    let truth = GearParams {
        sigma: start.sigma * 0.95,
        ..start
    };
    let mut target = Target {
        label: "default psi_peak".into(),
        config: Config::case(Case::Default),
        quantity: Quantity::PsiPeak,
        reported: Reported {
            value: 0.0,
            resolution: 1e-6,
        },
    };
    target.reported.value = calibration::measure(&truth, &target, &exp).unwrap();
    let settings = CalibrationSettings {
        unknowns: UNKNOWNS
            .iter()
            .copied()
            .filter(|u| u.name == "sigma")
            .collect(),
        targets: vec![target],
        ..Default::default()
    };
    let record = Record::default();
    let c = calibration::calibrate_with(&start, &exp, &settings, &record).unwrap();
    // The budget of one unknown: 100 (2 · 1 + 1) residual evaluations.
    assert_eq!(
        *record.starts.lock().unwrap(),
        [("calibration".to_string(), 300)]
    );
    let updates = record.updates.lock().unwrap().clone();
    let expected: Vec<u64> = (1..=c.evaluations as u64).map(|n| n.min(300)).collect();
    assert_eq!(updates, expected, "{}", c.status);
    assert!(c.evaluations > 1);
}

/// Runs the binary with stderr piped (not a terminal); returns (exit code, stdout, stderr).
fn shimmy(args: &[&str]) -> (Option<i32>, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_shimmy"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn a_piped_or_quiet_run_leaves_stderr_empty() {
    let dir = tmp("cli");
    for quiet in [false, true] {
        let out = dir.join(format!("search-{quiet}"));
        let out = out.to_str().unwrap();
        let mut args = vec!["search", "--max-elements", "1", "--jobs", "1", "--out", out];
        if quiet {
            args.push("--quiet");
        }
        let (code, stdout, stderr) = shimmy(&args);
        assert_eq!(code, Some(0), "{stderr}");
        assert!(!stdout.is_empty());
        assert_eq!(stderr, "", "search, quiet = {quiet}");

        let mut args = vec!["calibrate", "--json"];
        if quiet {
            args.push("--quiet");
        }
        let (code, stdout, stderr) = shimmy(&args);
        assert_eq!(code, Some(0), "{stderr}");
        assert!(stdout.contains("\"total_squared_misfit\""), "{stdout}");
        assert_eq!(stderr, "", "calibrate, quiet = {quiet}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
