//! A reader that goes away early (`shimmy simulate --json | head -c1`) is not an error of the
//! run: the binary ends quietly with exit code 0, no panic (exit 101) and no error line.
//!
//! The read end of the child's stdout is closed right after the spawn, before the run has
//! written anything (every command computes first and prints at the end), so its first
//! write meets a closed pipe.

use std::process::{Command, Stdio};

fn run_with_closed_stdout(args: &[&str]) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_shimmy"))
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the binary starts");
    drop(child.stdout.take());
    let o = child.wait_with_output().expect("the binary ends");
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "{args:?}: {stderr}");
    assert!(stderr.is_empty(), "{args:?}: {stderr}");
}

#[test]
fn a_closed_stdout_ends_the_run_quietly() {
    run_with_closed_stdout(&["simulate", "--json"]);
    run_with_closed_stdout(&["simulate"]);
    run_with_closed_stdout(&["simulate", "--device", "spring(k) | damper(c)", "--json"]);
    run_with_closed_stdout(&["stability", "--json"]);
}

#[test]
fn an_error_still_says_so_with_a_closed_stdout() {
    // Nothing is written to stdout before the error: the exit code stays 2.
    let mut child = Command::new(env!("CARGO_BIN_EXE_shimmy"))
        .args(["simulate", "--set", "k=-1"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the binary starts");
    drop(child.stdout.take());
    let o = child.wait_with_output().expect("the binary ends");
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.starts_with("error:") && stderr.contains("'k'"),
        "{stderr}"
    );
}
