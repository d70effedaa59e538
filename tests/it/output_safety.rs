//! Issue 21, the output side, on the `shimmy` binary: no writer destroys what it did not write
//! (finding 1), a failed `explain` leaves the previous `explain.md` (8), the search store is
//! not trusted blindly (5, 6), threads and work are bounded (7) and a cut-short result exits 2
//! (8). Each run has a generous wall-clock bound, so a hang fails instead of blocking.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// A bound far above any of these runs (each is under a few seconds of CPU on its own), only
/// so that a hang fails the test instead of blocking CI.
const HANG: Duration = Duration::from_secs(300);

struct Run {
    code: Option<i32>,
    stdout: String,
    stderr: String,
}

/// Runs the binary in `dir` with output to files (a full pipe never blocks it).
fn shimmy(dir: &Path, args: &[&str]) -> Run {
    let out = dir.join(".run.out");
    let err = dir.join(".run.err");
    let mut child = Command::new(env!("CARGO_BIN_EXE_shimmy"))
        .args(args)
        .current_dir(dir)
        .stdin(Stdio::null())
        .stdout(std::fs::File::create(&out).unwrap())
        .stderr(std::fs::File::create(&err).unwrap())
        .spawn()
        .expect("the shimmy binary starts");
    let start = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if start.elapsed() > HANG {
            let _ = child.kill();
            panic!("shimmy {args:?} did not end within {HANG:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let read = |p: &Path| String::from_utf8_lossy(&std::fs::read(p).unwrap()).into_owned();
    let run = Run {
        code: status.code(),
        stdout: read(&out),
        stderr: read(&err),
    };
    std::fs::remove_file(out).unwrap();
    std::fs::remove_file(err).unwrap();
    run
}

/// A fresh scratch folder for one test.
fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("shimmy-out-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Exit 2 with one `error:` line that contains every one of `words`.
fn refused(r: &Run, words: &[&str]) {
    assert_eq!(r.code, Some(2), "stderr: {}", r.stderr);
    let line = r.stderr.trim_end();
    assert!(line.starts_with("error:"), "{line}");
    assert!(!line.contains("panicked"), "{line}");
    assert_eq!(line.lines().count(), 1, "{line}");
    for w in words {
        assert!(line.contains(w), "'{w}' not in: {line}");
    }
}

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// Finding 1. Before the fix `reproduce` moved `--out` aside and deleted it whole (with
/// `precious.txt`, a robust run's `robust.json`, a search store); now it writes its own files
/// over their names and keeps every other one.
#[test]
fn writers_keep_every_file_they_did_not_write() {
    let d = scratch("keep");
    std::fs::create_dir_all(d.join("mine")).unwrap();
    std::fs::write(d.join("mine/precious.txt"), "x\n").unwrap();
    let r = shimmy(&d, &["reproduce", "--out", "mine", "--quiet"]);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    assert_eq!(read(&d.join("mine/precious.txt")), "x\n");
    assert!(d.join("mine/results.json").is_file());

    // robust, then reproduce into the same default out/: robust.json survives.
    let r = shimmy(&d, &["robust", "--layout", "s2", "--quiet"]);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    let robust = read(&d.join("out/robust.json"));
    let r = shimmy(&d, &["reproduce", "--quiet"]);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    assert_eq!(read(&d.join("out/robust.json")), robust);
    assert!(d.join("out/results.json").is_file());

    // A search folder given to other commands keeps its store, byte for byte.
    let r = shimmy(
        &d,
        &["search", "--max-elements", "1", "--out", "s", "--quiet"],
    );
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    let store: Vec<(String, String)> = ["manifest.json", "search.jsonl", "search.json"]
        .iter()
        .map(|n| (n.to_string(), read(&d.join("s").join(n))))
        .collect();
    let figures = names(&d.join("s"));
    for args in [
        &["reproduce", "--out", "s", "--quiet"][..],
        &["explain", "--out", "s"][..],
    ] {
        let r = shimmy(&d, args);
        assert_eq!(r.code, Some(0), "{args:?}: {}", r.stderr);
    }
    for (n, text) in &store {
        assert_eq!(&read(&d.join("s").join(n)), text, "{n} changed");
    }
    // And the search's own figures are still its own (no name is shared with explain's).
    for f in &figures {
        assert!(d.join("s").join(f).exists(), "{f} lost");
    }
    let r = shimmy(
        &d,
        &[
            "search",
            "--max-elements",
            "1",
            "--out",
            "s",
            "--resume",
            "--quiet",
        ],
    );
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    // No temporary file is left anywhere.
    for dir in ["mine", "out", "s"] {
        for n in names(&d.join(dir)) {
            assert!(!n.contains(".tmp-"), "{dir}/{n} left behind");
        }
    }
    std::fs::remove_dir_all(&d).unwrap();
}

/// Finding 8 (second half). Before the fix `explain` wrote explain.md, then failed on a
/// figure it could not draw, leaving the new (broken) explain.md in place of the old one.
#[test]
fn a_failing_explain_replaces_nothing() {
    let d = scratch("explain");
    std::fs::create_dir_all(d.join("out")).unwrap();
    std::fs::write(d.join("out/explain.md"), "previous\n").unwrap();
    let r = shimmy(&d, &["explain", "--device", "spring(1e300) + damper(c)"]);
    assert_eq!(r.code, Some(2), "{}", r.stderr);
    assert_eq!(read(&d.join("out/explain.md")), "previous\n");
    assert_eq!(names(&d.join("out")), ["explain.md"]);
    std::fs::remove_dir_all(&d).unwrap();
}

/// A search of 1 element in `dir/name` (3 networks), and its folder.
fn small_search(dir: &Path, name: &str, extra: &[&str]) -> PathBuf {
    let mut args = vec!["search", "--max-elements", "1", "--out", name, "--quiet"];
    args.extend_from_slice(extra);
    let r = shimmy(dir, &args);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    dir.join(name)
}

fn edit_manifest(dir: &Path, edit: impl Fn(&mut serde_json::Value)) {
    let p = dir.join("manifest.json");
    let mut m: serde_json::Value = serde_json::from_str(&read(&p)).unwrap();
    edit(&mut m);
    std::fs::write(&p, m.to_string()).unwrap();
}

fn copy_dir(from: &Path, to: &Path) {
    let _ = std::fs::remove_dir_all(to);
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        std::fs::copy(e.path(), to.join(e.file_name())).unwrap();
    }
}

/// Findings 5 (second half) and 6. Before the fix a manifest with shard index 0, an index
/// above the count, count 0 or 1e15 made `search merge` panic (exit 101); `--shard
/// 1/18446744073709551615` was accepted; `--resume` adopted a store without a manifest or of
/// another enumeration or seed; a duplicated line or a line of another shard was merged.
#[test]
fn the_search_store_is_checked_before_it_is_used() {
    let d = scratch("store");
    let s = small_search(&d, "s", &[]);
    for (index, count, words) in [
        (0u64, 1u64, &["shard index", "got 0"][..]),
        (2, 1, &["shard index", "got 2"]),
        (1, 0, &["shard count", "got 0"]),
        (
            1,
            1_000_000_000_000_000,
            &["shard count", "1000000000000000"],
        ),
    ] {
        let z = d.join("z");
        copy_dir(&s, &z);
        edit_manifest(&z, |m| {
            m["shard_index"] = index.into();
            m["shard_count"] = count.into();
        });
        let r = shimmy(&d, &["search", "merge", "z", "--out", "m"]);
        refused(&r, words);
        assert!(r.stderr.contains("manifest.json"), "{}", r.stderr);
    }
    for shard in [
        "1/18446744073709551615",
        "0/4",
        "5/4",
        "1/0",
        "1/1000001",
        "a/2",
    ] {
        let r = shimmy(
            &d,
            &[
                "search",
                "--max-elements",
                "1",
                "--shard",
                shard,
                "--out",
                "x",
            ],
        );
        refused(&r, &["--shard"]);
    }
    // --resume: another enumeration or seed, or no manifest at all.
    for (extra, word) in [
        (&["--max-elements", "2"][..], "max_elements"),
        (&["--max-elements", "1", "--seed", "3"], "seed"),
        (
            &["--max-elements", "1", "--second-peak", "0.01"],
            "second_peak_max",
        ),
    ] {
        let mut args = vec!["search", "--out", "s", "--resume", "--quiet"];
        args.extend_from_slice(extra);
        refused(&shimmy(&d, &args), &[word, "manifest.json"]);
    }
    let n = d.join("n");
    copy_dir(&s, &n);
    std::fs::remove_file(n.join("manifest.json")).unwrap();
    let r = shimmy(
        &d,
        &["search", "--max-elements", "1", "--out", "n", "--resume"],
    );
    refused(&r, &["search.jsonl", "no manifest.json"]);
    // A duplicated line: refused with its file and line, in merge and in --resume.
    let dup = d.join("dup");
    copy_dir(&s, &dup);
    let first = read(&dup.join("search.jsonl"))
        .lines()
        .next()
        .unwrap()
        .to_string();
    let mut text = read(&dup.join("search.jsonl"));
    text.push_str(&first);
    text.push('\n');
    std::fs::write(dup.join("search.jsonl"), text).unwrap();
    refused(
        &shimmy(&d, &["search", "merge", "dup", "--out", "m"]),
        &["search.jsonl:4", "already at"],
    );
    refused(
        &shimmy(
            &d,
            &["search", "--max-elements", "1", "--out", "dup", "--resume"],
        ),
        &["search.jsonl:4"],
    );
    // A line in the wrong shard: the folder says shard 1/2, network 1 belongs to 2/2 (lines
    // are in the order the networks finished, so its line number is not fixed).
    let w = d.join("w");
    copy_dir(&s, &w);
    edit_manifest(&w, |m| m["shard_count"] = 2.into());
    refused(
        &shimmy(&d, &["search", "merge", "w", "--out", "m"]),
        &["w/search.jsonl:", "network 1 (", "belongs to shard 2/2"],
    );
    // The intact store still merges and resumes.
    let r = shimmy(&d, &["search", "merge", "s", "--out", "m"]);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    assert!(r.stdout.starts_with("3 networks"), "{}", r.stdout);
    std::fs::remove_dir_all(&d).unwrap();
}

/// Finding 7 (threads). Before the fix `--jobs 1000000` started a thousand threads (or failed
/// with "os error 11").
#[test]
fn search_threads_are_bounded() {
    let d = scratch("jobs");
    for jobs in ["1000000", "257", "0"] {
        let r = shimmy(
            &d,
            &[
                "search",
                "--max-elements",
                "1",
                "--jobs",
                jobs,
                "--out",
                "j",
            ],
        );
        refused(&r, &["--jobs", "1 to 256"]);
    }
    // Within the cap a run starts at most one thread per network: still one result each.
    let s = small_search(&d, "ok", &["--jobs", "256"]);
    assert_eq!(read(&s.join("search.jsonl")).lines().count(), 3);
    std::fs::remove_dir_all(&d).unwrap();
}

/// Finding 7 (work). Before the fix both ran for more than 30 s: a stiff gear is refused by
/// the step budget every command holds a response to, naming the parameter; a wide speed
/// range runs out the work budget and is reported cut short, exit 2, with robust.json
/// written and marked.
#[test]
fn robust_work_is_bounded() {
    let d = scratch("robust");
    let r = shimmy(&d, &["robust", "--layout", "s2", "--set", "k_psi=1e12"]);
    refused(&r, &["k_psi", "budget"]);
    let r = shimmy(
        &d,
        &[
            "robust",
            "--layout",
            "s2",
            "--speed-range",
            "0.1:1000",
            "--quiet",
        ],
    );
    refused(&r, &["CUT SHORT", "work budget"]);
    assert!(r.stdout.contains("CUT SHORT"), "{}", r.stdout);
    let doc: serde_json::Value = serde_json::from_str(&read(&d.join("out/robust.json"))).unwrap();
    assert_eq!(doc["status"], "cut_short");
    assert_eq!(doc["budget_exhausted"], true);
    std::fs::remove_dir_all(&d).unwrap();
}

/// Finding 8 (first half). Before the fix a stability scan that stopped at its evaluation cap
/// said "cut short" and exited 0. `damper(c) + inerter(b)` has a neutral eigenvalue whose sign
/// flips with rounding, so the scan may stop at its cap or, once neutral eigenvalues are
/// recognised, cover the range: either way an exit 0 must come with a complete scan, and an
/// incomplete one must exit 2, printed and marked.
#[test]
fn an_incomplete_stability_scan_exits_2() {
    let d = scratch("stab");
    let r = shimmy(
        &d,
        &["stability", "--device", "damper(c) + inerter(b)", "--json"],
    );
    let doc: serde_json::Value = serde_json::from_str(&r.stdout).expect("the scan is printed");
    let complete = doc["complete"].as_bool().unwrap();
    if complete {
        assert_eq!(r.code, Some(0), "{}", r.stderr);
    } else {
        refused(&r, &["incomplete"]);
    }
    let r = shimmy(&d, &["stability", "--device", "damper(c) + inerter(b)"]);
    if !complete {
        refused(&r, &["incomplete"]);
        assert!(r.stdout.contains("INCOMPLETE"), "{}", r.stdout);
    }
    std::fs::remove_dir_all(&d).unwrap();
}
