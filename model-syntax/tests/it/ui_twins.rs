//! Every compile-fail case of `model-macros/tests/ui/` as a spec file gives, at run time, the
//! message of its `.stderr` at the same token, as `FILE:line:col: message`.
//!
//! The cases are read from that directory (not listed here), so a case added, changed or
//! moved to the passing tests is followed automatically. For each `X.rs` the text inside
//! `model! { … }` is written to `X.shimmy` (starting on the line after the brace), so the
//! `.stderr` line L, column C of the macro's error is line L − (line of the brace), column C
//! of the spec file. The expectation is the `.stderr` trybuild checks against the compiler,
//! not output of the code under test.

use std::path::{Path, PathBuf};

struct Case {
    name: String,
    spec: String,
    /// Line of the `{` of `model! {` in the .rs file, from 1.
    brace_line: usize,
    message: String,
    line: usize,
    column: usize,
}

fn ui_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../model-macros/tests/ui")
}

/// The text between `model! {` and its matching `}`, from the line after the brace, and
/// the brace's line. Skips braces inside string literals.
fn inside_braces(source: &str) -> (String, usize) {
    let start = source.find("model! {").expect("a model! invocation") + "model! {".len();
    let brace_line = source[..start].lines().count();
    let body = &source[start..];
    let (mut depth, mut in_str, mut end) = (1usize, false, None);
    for (i, ch) in body.char_indices() {
        match ch {
            '"' => in_str = !in_str,
            '{' if !in_str => depth += 1,
            '}' if !in_str => {
                depth -= 1;
                if depth == 0 {
                    end = Some(i);
                    break;
                }
            }
            _ => {}
        }
    }
    let body = &body[..end.expect("a closing brace")];
    let nl = body.find('\n').expect("the spec starts on the next line");
    assert!(body[..nl].trim().is_empty(), "text after `model! {{`");
    (body[nl + 1..].to_string(), brace_line)
}

fn cases() -> Vec<Case> {
    let mut out = Vec::new();
    let mut paths: Vec<PathBuf> = std::fs::read_dir(ui_dir())
        .expect("model-macros/tests/ui")
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "rs"))
        .collect();
    paths.sort();
    for rs in paths {
        let stderr = std::fs::read_to_string(rs.with_extension("stderr"))
            .unwrap_or_else(|_| panic!("{} has no .stderr", rs.display()));
        let mut lines = stderr.lines();
        let message = lines
            .next()
            .and_then(|l| l.strip_prefix("error: "))
            .expect("`error: message` first")
            .to_string();
        let at = lines
            .next()
            .and_then(|l| l.trim().strip_prefix("--> "))
            .expect("` --> file:line:col` second");
        let mut pos = at.rsplitn(3, ':');
        let column: usize = pos.next().unwrap().parse().unwrap();
        let line: usize = pos.next().unwrap().parse().unwrap();
        let (spec, brace_line) = inside_braces(&std::fs::read_to_string(&rs).unwrap());
        out.push(Case {
            name: rs.file_stem().unwrap().to_string_lossy().into_owned(),
            spec,
            brace_line,
            message,
            line,
            column,
        });
    }
    out
}

#[test]
fn every_ui_case_gives_the_same_message_at_the_same_token() {
    let cases = cases();
    // 15 cases when this was written plus `default_negative`; one (the singular mass matrix)
    // may move to the passing tests, so at least 15 must remain.
    assert!(cases.len() >= 15, "only {} UI cases found", cases.len());
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("ui_twins");
    std::fs::create_dir_all(&dir).unwrap();
    let mut failures = Vec::new();
    for c in &cases {
        let file = dir.join(format!("{}.shimmy", c.name));
        std::fs::write(&file, &c.spec).unwrap();
        let diag = match model_syntax::derive_file(&file) {
            Ok(_) => {
                failures.push(format!("{}: derived without error", c.name));
                continue;
            }
            Err(d) => d,
        };
        let want = format!(
            "{}:{}:{}: {}",
            file.display(),
            c.line - c.brace_line,
            c.column,
            c.message
        );
        if diag.to_string() != want {
            failures.push(format!("{}:\n   got  {diag}\n   want {want}", c.name));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
