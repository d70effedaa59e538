//! Fuzz test of the `shimmy` binary: hostile `--set` values, parameter files, option values,
//! `--device` expressions and `--spec` files.
//!
//! Every case runs the built binary as a subprocess with a 5 s limit. The property, for every
//! case:
//! - the run ends within 5 s (no hang) with exit code 0 or 2, and never panics; the 5 s are
//!   the child's CPU time where the system reports it (Linux), so that a loaded machine (CI
//!   beside other builds) does not turn a slow case into a "hang", with a wall-clock bound of
//!   [`WALL_LIMIT`] for a child that waits without computing;
//! - exit 2 comes with an error whose first line starts with `error:` and which is that one
//!   line (clap's argument errors may add their usage hint);
//! - exit 0 prints no `NaN`, no `inf` and no number of more than 30 digits;
//! - judged by meaning (an oracle written from the physics, independent of the code):
//!   a negative value for a parameter that physics keeps ≥ 0 (masses, inertias, stiffnesses,
//!   tyre slopes, σ, r, V, F_z0, τ₁, ζ, the device's k, c, b, ...), a NaN or infinite value, an
//!   unknown name or `b` on a layout without an inerter is refused with exit 2 and, when it is
//!   the only odd input, the error names the parameter; an extreme magnitude (beyond 1e±100)
//!   that is refused names the parameter; a `simulate` that exits 0 without `--allow-partial`
//!   reports status `complete`; an `optimise` that exits 0 is feasible and says so; a device
//!   expression broken on purpose is refused naming `device expression` (with its column), a
//!   spec file of random bytes is refused naming the file.
//!
//! Seeded: the seed is `SHIMMY_FUZZ_SEED` (a u64; a fixed default otherwise, so CI is
//! reproducible) and is printed with the failing case, as a shell command line to rerun.
//! `SHIMMY_FUZZ_CASES` scales the number of cases (default 1.0 = 905 cases).

use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestCaseError, TestError, TestRng, TestRunner};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

/// A run must end within this (the issue's bound) of CPU time; the normal run takes well
/// under 1 s.
const TIME_LIMIT: Duration = Duration::from_secs(5);

/// A run must end within this wall-clock time even if it computes nothing (a wait).
const WALL_LIMIT: Duration = Duration::from_secs(60);

/// The CPU time (user + system) child `pid` has used, from `/proc/PID/stat` (fields 14 and 15
/// in clock ticks of 1/100 s, Linux's USER_HZ); `None` where the system does not report it.
fn cpu_time(pid: u32) -> Option<Duration> {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    // The command name (field 2) is in parentheses and may hold spaces: split after it.
    let rest = &stat[stat.rfind(')')? + 2..];
    let fields: Vec<&str> = rest.split_whitespace().collect();
    let ticks: u64 = fields.get(11)?.parse::<u64>().ok()? + fields.get(12)?.parse::<u64>().ok()?;
    Some(Duration::from_millis(ticks * 10))
}

/// The default seed: fixed so that CI runs the same cases every time.
const DEFAULT_SEED: u64 = 0x5eed_1313;

/// Every parameter name of the Fokker gear (docs: the README's list).
const NAMES: [&str; 26] = [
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

/// Parameters physics keeps ≥ 0: masses, inertias, stiffnesses, dampers, tyre slopes, lengths
/// that are distances (r, σ, a, s), V, F_z0, τ₁ (a frequency), ζ and every device value
/// (a passive device). Only the trail e and the mode-shape values f_a, f_a1 may take any sign.
const NONNEGATIVE: [&str; 23] = [
    "I_psi_tot",
    "m1",
    "s",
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

/// Parameters that must be strictly positive (they divide or are the scale of a mode).
const POSITIVE: [&str; 7] = ["I_psi_tot", "I_phi", "m_f", "sigma", "r", "F_z0", "V"];

#[derive(Debug, Clone, Copy, PartialEq)]
enum Layout {
    Default,
    S1,
    S2,
}

impl Layout {
    fn arg(self) -> &'static str {
        match self {
            Layout::Default => "default",
            Layout::S1 => "s1",
            Layout::S2 => "s2",
        }
    }
}

#[derive(Debug, Clone)]
enum Sub {
    Simulate {
        layout: Layout,
        method: &'static str,
        json: bool,
        allow_partial: bool,
    },
    Optimise {
        layout: Layout,
        json: bool,
        t_settle_max: Option<String>,
        /// `Some(None)`: the flag alone (the paper's bound).
        second_peak: Option<Option<String>>,
    },
    Stability {
        layout: Layout,
        json: bool,
        speed_range: Option<String>,
    },
    /// `simulate --device EXPR`: an expression drawn from the device grammar (element values
    /// names or literal magnitudes from 0 to 1e±300), or one broken on purpose.
    Device {
        expr: String,
        /// Broken on purpose: must be refused with the expression's column.
        malformed: bool,
        json: bool,
    },
    /// `simulate --spec FILE` (the case's file): random bytes, or the shipped spec file with
    /// random edits.
    SpecFile {
        /// Random bytes: must be refused, naming the file.
        random: bool,
        json: bool,
    },
}

/// A parameter file: its extension and its bytes.
#[derive(Debug, Clone)]
struct ParamFile {
    ext: &'static str,
    bytes: Vec<u8>,
    /// The file gives one name (or the `params` table) twice: it must be refused.
    duplicate: bool,
}

#[derive(Debug, Clone)]
struct Case {
    sub: Sub,
    sets: Vec<(String, String)>,
    band_ref: Option<String>,
    file: Option<ParamFile>,
}

/// How the oracle reads one `--set` value.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Kind {
    /// Finite, inside the domain, magnitude within 1e±100 (or 0).
    Plain,
    /// Finite, inside the domain, magnitude beyond 1e±100.
    Extreme,
    /// Must be refused: outside the domain, not finite, not a number, unknown name.
    Refused,
    /// Either verdict may be right, so no name is demanded when one is present: zero where
    /// physics allows ≥ 0 but the model may need > 0, or a large-but-finite magnitude
    /// (beyond 1e±20) that can itself be the cause of a refusal.
    Zero,
}

fn layout_has(layout: Layout, name: &str) -> bool {
    name != "b" || layout == Layout::S2
}

fn classify(layout: Layout, name: &str, value: &str) -> Kind {
    if !NAMES.contains(&name) || !layout_has(layout, name) {
        return Kind::Refused;
    }
    let Ok(v) = value.trim().parse::<f64>() else {
        return Kind::Refused;
    };
    if !v.is_finite()
        || (v < 0.0 && NONNEGATIVE.contains(&name))
        || (v == 0.0 && POSITIVE.contains(&name))
    {
        return Kind::Refused;
    }
    if v == 0.0 && NONNEGATIVE.contains(&name) {
        return Kind::Zero;
    }
    if v != 0.0 && !(1e-100..=1e100).contains(&v.abs()) {
        Kind::Extreme
    } else if v != 0.0 && !(1e-20..=1e20).contains(&v.abs()) {
        Kind::Zero
    } else {
        Kind::Plain
    }
}

impl Case {
    fn layout(&self) -> Layout {
        match &self.sub {
            Sub::Simulate { layout, .. }
            | Sub::Optimise { layout, .. }
            | Sub::Stability { layout, .. } => *layout,
            Sub::Device { .. } | Sub::SpecFile { .. } => Layout::Default,
        }
    }

    /// The effective `--set` values: the last one of each name wins for the oracle (the CLI
    /// may also refuse a repeated name, which is an exit 2 the oracle allows).
    fn repeated_name(&self) -> bool {
        let mut seen = std::collections::HashSet::new();
        !self.sets.iter().all(|(n, _)| seen.insert(n.clone()))
    }

    /// True when every input except the `--set`s is a plain, valid one.
    fn options_plain(&self) -> bool {
        let plain_sub = match &self.sub {
            Sub::Simulate { .. } => true,
            Sub::Optimise {
                layout,
                t_settle_max,
                second_peak,
                ..
            } => *layout != Layout::Default && t_settle_max.is_none() && second_peak.is_none(),
            Sub::Stability { speed_range, .. } => speed_range.is_none(),
            Sub::Device { malformed, .. } => !malformed,
            Sub::SpecFile { .. } => false,
        };
        plain_sub && self.band_ref.is_none() && self.file.is_none() && !self.repeated_name()
    }

    fn args(&self, file: Option<&Path>) -> Vec<String> {
        let mut a: Vec<String> = Vec::new();
        let s = |x: &str| x.to_string();
        match &self.sub {
            Sub::Device { expr, json, .. } => {
                a.extend([s("simulate"), format!("--device={expr}")]);
                if *json {
                    a.push(s("--json"));
                }
            }
            Sub::SpecFile { json, .. } => {
                a.push(s("simulate"));
                if let Some(path) = file {
                    a.extend([s("--spec"), path.display().to_string()]);
                }
                if *json {
                    a.push(s("--json"));
                }
                return a;
            }
            Sub::Simulate {
                layout,
                method,
                json,
                allow_partial,
            } => {
                a.extend([s("simulate"), s("--layout"), s(layout.arg())]);
                a.extend([s("--method"), s(method)]);
                if *json {
                    a.push(s("--json"));
                }
                if *allow_partial {
                    a.push(s("--allow-partial"));
                }
            }
            Sub::Optimise {
                layout,
                json,
                t_settle_max,
                second_peak,
            } => {
                a.extend([s("optimise"), s("--layout"), s(layout.arg())]);
                if *json {
                    a.push(s("--json"));
                }
                if let Some(t) = t_settle_max {
                    a.extend([s("--t-settle-max"), t.clone()]);
                }
                match second_peak {
                    None => {}
                    Some(None) => a.push(s("--second-peak")),
                    Some(Some(v)) => a.extend([s("--second-peak"), v.clone()]),
                }
            }
            Sub::Stability {
                layout,
                json,
                speed_range,
            } => {
                a.extend([s("stability"), s("--layout"), s(layout.arg())]);
                if *json {
                    a.push(s("--json"));
                }
                if let Some(r) = speed_range {
                    a.extend([s("--speed-range"), r.clone()]);
                }
            }
        }
        if let Some(b) = &self.band_ref {
            a.extend([s("--band-ref"), b.clone()]);
        }
        if let Some(path) = file {
            a.push(s("--params"));
            a.push(path.display().to_string());
        }
        for (n, v) in &self.sets {
            a.push(format!("--set={n}={v}"));
        }
        a
    }
}

/// A number as text: plain magnitudes, huge, tiny, negative, zero, and the non-numbers.
fn value_text() -> impl Strategy<Value = String> {
    let mantissa = 1.0f64..10.0;
    prop_oneof![
        4 => (mantissa.clone(), -3i32..8).prop_map(|(m, e)| format!("{m:.4}e{e}")),
        2 => (mantissa.clone(), 100i32..309).prop_map(|(m, e)| format!("{m:.3}e{e}")),
        2 => (mantissa.clone(), -308i32..-100).prop_map(|(m, e)| format!("{m:.3}e{e}")),
        1 => (mantissa.clone(), 8i32..100).prop_map(|(m, e)| format!("{m:.3}e{e}")),
        1 => (mantissa.clone(), -100i32..-3).prop_map(|(m, e)| format!("{m:.3}e{e}")),
        3 => (mantissa, -3i32..309).prop_map(|(m, e)| format!("-{m:.3}e{e}")),
        1 => Just("0".to_string()),
        1 => Just("-0".to_string()),
        2 => prop::sample::select(vec![
            "NaN", "nan", "inf", "-inf", "1e400", "-1e400", "", "abc", "1e", "0x10", "--", "1,5",
            "5e-324", "1.7976931348623157e308",
        ])
        .prop_map(str::to_string),
    ]
}

fn name() -> impl Strategy<Value = String> {
    prop_oneof![
        12 => prop::sample::select(NAMES.to_vec()).prop_map(str::to_string),
        1 => prop::sample::select(vec!["sigm", "K", "Omega", "eps", "", "c c", "b="])
            .prop_map(str::to_string),
    ]
}

fn layout() -> impl Strategy<Value = Layout> {
    prop::sample::select(vec![Layout::Default, Layout::S1, Layout::S2])
}

/// `--set` values on `simulate` and `stability` (cheap runs) and sometimes `optimise`.
fn sets_case() -> impl Strategy<Value = Case> {
    let sub = prop_oneof![
        6 => (layout(), prop::sample::select(vec!["exact", "exact", "dp5", "rk4"]), any::<bool>(), prop::bool::weighted(0.2))
            .prop_map(|(layout, method, json, allow_partial)| Sub::Simulate { layout, method, json, allow_partial }),
        2 => (layout(), any::<bool>()).prop_map(|(layout, json)| Sub::Stability { layout, json, speed_range: None }),
        1 => (prop::sample::select(vec![Layout::S1, Layout::S2]), any::<bool>())
            .prop_map(|(layout, json)| Sub::Optimise { layout, json, t_settle_max: None, second_peak: None }),
    ];
    (sub, prop::collection::vec((name(), value_text()), 1..=3)).prop_map(|(sub, sets)| Case {
        sub,
        sets,
        band_ref: None,
        file: None,
    })
}

/// A random JSON tree whose keys are mostly parameter names.
fn json_tree() -> impl Strategy<Value = serde_json::Value> {
    use serde_json::Value;
    let leaf = prop_oneof![
        6 => value_text().prop_map(|t| match t.parse::<f64>() {
            Ok(v) if v.is_finite() => serde_json::Number::from_f64(v).map_or(Value::Null, Value::Number),
            _ => Value::String(t),
        }),
        1 => any::<bool>().prop_map(Value::Bool),
        1 => Just(Value::Null),
        1 => "[a-z]{0,5}".prop_map(Value::String),
        1 => any::<i64>().prop_map(|i| Value::Number(i.into())),
    ];
    leaf.prop_recursive(3, 24, 6, |inner| {
        prop_oneof![
            prop::collection::vec(inner.clone(), 0..4).prop_map(Value::Array),
            prop::collection::vec(
                (
                    prop_oneof![4 => name(), 1 => Just("params".to_string())],
                    inner
                ),
                0..6
            )
            .prop_map(|kv| Value::Object(kv.into_iter().collect())),
        ]
    })
}

fn file_strategy() -> impl Strategy<Value = ParamFile> {
    let object = |tree: serde_json::Value| match tree {
        serde_json::Value::Object(m) => m,
        other => [("params".to_string(), other)].into_iter().collect(),
    };
    prop_oneof![
        // Random bytes, under either extension.
        2 => (prop::collection::vec(any::<u8>(), 0..200), prop::bool::ANY)
            .prop_map(|(bytes, toml)| ParamFile { ext: if toml { "toml" } else { "json" }, bytes, duplicate: false }),
        3 => json_tree().prop_map(move |t| ParamFile {
            ext: "json",
            bytes: serde_json::to_vec_pretty(&object(t)).unwrap(),
            duplicate: false,
        }),
        3 => json_tree().prop_map(move |t| {
            // TOML has no null; a tree that holds one is written as JSON under .toml.
            let m = object(t);
            let bytes = toml::to_string(&m)
                .map(String::into_bytes)
                .unwrap_or_else(|_| serde_json::to_vec(&m).unwrap());
            ParamFile { ext: "toml", bytes, duplicate: false }
        }),
        // Hand-made edge cases: BOM, duplicate keys, two `params` objects, huge values.
        2 => (prop::sample::select(NAMES.to_vec()), value_text(), 0usize..5).prop_map(|(n, v, form)| {
            let text = match form {
                0 => format!("\u{feff}{{\"{n}\": {v}}}"),
                1 => format!("{{\"{n}\": 1.0, \"{n}\": {v}}}"),
                2 => format!("{{\"params\": {{\"{n}\": 1.0}}, \"params\": {{\"{n}\": {v}}}}}"),
                3 => format!("{n} = {v}\n"),
                _ => format!("[params]\n{n} = {v}\n[params]\n{n} = 2.0\n"),
            };
            ParamFile {
                ext: if form >= 3 { "toml" } else { "json" },
                bytes: text.into_bytes(),
                duplicate: matches!(form, 1 | 2 | 4),
            }
        }),
    ]
}

fn files_case() -> impl Strategy<Value = Case> {
    (
        layout(),
        prop::sample::select(vec!["exact", "dp5"]),
        any::<bool>(),
        file_strategy(),
    )
        .prop_map(|(layout, method, json, file)| Case {
            sub: Sub::Simulate {
                layout,
                method,
                json,
                allow_partial: false,
            },
            sets: Vec::new(),
            band_ref: None,
            file: Some(file),
        })
}

/// Option values: band references, settling limits, second-peak bounds, speed ranges.
fn options_case() -> impl Strategy<Value = Case> {
    let band = prop_oneof![
        1 => Just(None),
        1 => prop::sample::select(vec!["paper", "computed", "Paper", "x"]).prop_map(|s| Some(s.to_string())),
        3 => value_text().prop_map(Some),
    ];
    let sub = prop_oneof![
        2 => (prop::sample::select(vec![Layout::S1, Layout::S2, Layout::Default]), any::<bool>(),
              prop::option::of(value_text()),
              prop::option::of(prop::option::of(value_text())))
            .prop_map(|(layout, json, t_settle_max, second_peak)| Sub::Optimise { layout, json, t_settle_max, second_peak }),
        2 => (layout(), any::<bool>(), (value_text(), value_text()), 0usize..4)
            .prop_map(|(layout, json, (a, b), form)| Sub::Stability {
                layout,
                json,
                speed_range: Some(match form {
                    0 => format!("{a}:{b}"),
                    1 => format!("1:{b}"),
                    2 => format!("{a}:150"),
                    _ => a,
                }),
            }),
        1 => (layout(), any::<bool>()).prop_map(|(layout, json)| Sub::Simulate { layout, json, method: "exact", allow_partial: false }),
    ];
    (sub, band).prop_map(|(sub, band_ref)| Case {
        sub,
        sets: Vec::new(),
        band_ref,
        file: None,
    })
}

/// An element value: a parameter name (its default) or a literal magnitude from 0 to 1e±300.
fn element_value(k: usize) -> impl Strategy<Value = String> {
    prop_oneof![
        3 => Just(format!("x{k}")),
        2 => (1.0f64..10.0, -6i32..7).prop_map(|(m, e)| format!("{m:.3}e{e}")),
        1 => (1.0f64..10.0, prop_oneof![-308i32..-100, 100i32..308]).prop_map(|(m, e)| format!("{m:.3}e{e}")),
        1 => Just("0".to_string()),
    ]
}

/// A device of up to `depth` levels of series (`+`) and parallel (`|`) combinations.
fn device_expr() -> impl Strategy<Value = String> {
    let leaf = (
        prop::sample::select(vec!["spring", "damper", "inerter"]),
        0usize..1000,
    )
        .prop_flat_map(|(kind, k)| {
            element_value(k).prop_map(move |v| {
                // Names as the project writes them (k, c, b and a number), so that a name's
                // default is its kind's.
                let prefix = match kind {
                    "spring" => "k",
                    "damper" => "c",
                    _ => "b",
                };
                let v = match v.strip_prefix('x') {
                    Some(k) => format!("{prefix}{k}"),
                    None => v,
                };
                format!("{kind}({v})")
            })
        });
    leaf.prop_recursive(3, 8, 3, |inner| {
        (prop::collection::vec(inner, 2..=3), any::<bool>()).prop_map(|(items, series)| {
            format!("({})", items.join(if series { " + " } else { " | " }))
        })
    })
}

/// Breaks a well-formed device expression: an unknown element, a dangling operator, an
/// unclosed or stray bracket, a missing value, two devices without an operator, a stray
/// character.
fn broken(expr: String, how: usize, at: usize) -> String {
    let cut = expr
        .char_indices()
        .map(|(i, _)| i)
        .nth(at % expr.chars().count().max(1))
        .unwrap_or(0);
    match how {
        0 => format!("sprung(1) + {expr}"),
        8 => format!("{expr} | valve(2)"),
        1 => format!("{expr} |"),
        2 => format!("({expr}"),
        3 => format!("{expr})"),
        4 => expr.replacen("(", "()", 1),
        5 => format!("{expr} {expr}"),
        6 => format!("{}@{}", &expr[..cut], &expr[cut..]),
        7 => "+".to_string(),
        9 => format!("{expr} + damper()"),
        _ => String::new(),
    }
}

fn device_case() -> impl Strategy<Value = Case> {
    (
        device_expr(),
        prop::option::weighted(0.3, (0usize..11, any::<usize>())),
        any::<bool>(),
    )
        .prop_map(|(expr, breaking, json)| {
            let malformed = breaking.is_some();
            let expr = match breaking {
                Some((how, at)) => broken(expr, how, at),
                None => expr,
            };
            Case {
                sub: Sub::Device {
                    expr,
                    malformed,
                    json,
                },
                sets: Vec::new(),
                band_ref: None,
                file: None,
            }
        })
}

/// The shipped spec file, the seed of the edited spec files.
const SHIPPED_SPEC: &str = include_str!("../../examples/specs/fokker100-s2.shimmy");

fn spec_file_case() -> impl Strategy<Value = Case> {
    let edit = (0usize..4, any::<usize>(), any::<u8>(), 0usize..40);
    let bytes = prop_oneof![
        1 => prop::collection::vec(any::<u8>(), 0..200).prop_map(|b| (b, true)),
        3 => prop::collection::vec(edit, 1..4).prop_map(|edits| {
            let mut b = SHIPPED_SPEC.as_bytes().to_vec();
            for (how, at, byte, len) in edits {
                let i = at % (b.len() + 1);
                match how {
                    // Overwrite, insert, delete a run, truncate.
                    0 if i < b.len() => b[i] = byte,
                    1 => b.insert(i, byte),
                    2 => {
                        let end = (i + len).min(b.len());
                        b.drain(i..end);
                    }
                    _ => b.truncate(i.max(b.len() / 2)),
                }
            }
            (b, false)
        }),
    ];
    (bytes, any::<bool>()).prop_map(|((bytes, random), json)| Case {
        sub: Sub::SpecFile { random, json },
        sets: Vec::new(),
        band_ref: None,
        // The bytes travel as the case's file, written next to the others.
        file: Some(ParamFile {
            ext: "shimmy",
            bytes,
            duplicate: false,
        }),
    })
}

struct Outcome {
    code: Option<i32>,
    stdout: String,
    stderr: String,
    /// CPU time used (wall time where the system does not report it).
    elapsed: Duration,
}

fn scratch_dir() -> PathBuf {
    let dir = std::env::temp_dir().join(format!("shimmy-fuzz-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Runs the binary with a time limit; output goes to files so a full pipe never blocks it.
fn run(case: &Case) -> (Vec<String>, Result<Outcome, String>) {
    static COUNTER: AtomicUsize = AtomicUsize::new(0);
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let dir = scratch_dir();
    let file = case.file.as_ref().map(|f| {
        let path = dir.join(format!("case{n}.{}", f.ext));
        std::fs::write(&path, &f.bytes).unwrap();
        path
    });
    let args = case.args(file.as_deref());
    let (out_path, err_path) = (
        dir.join(format!("case{n}.out")),
        dir.join(format!("case{n}.err")),
    );
    let (status, outcome) = spawn_bounded(&args, &dir, &out_path, &err_path);
    for p in [Some(out_path), Some(err_path), file].into_iter().flatten() {
        let _ = std::fs::remove_file(p);
    }
    match status {
        None => (
            args,
            Err(format!(
                "no result within {TIME_LIMIT:?} of CPU time or {WALL_LIMIT:?} (hang)"
            )),
        ),
        Some(_) => (args, Ok(outcome)),
    }
}

/// The longest run of digits in `text` (a 300-digit decimal is unreadable output).
fn longest_digit_run(text: &str) -> usize {
    text.split(|c: char| !c.is_ascii_digit())
        .map(str::len)
        .max()
        .unwrap_or(0)
}

fn has_word(text: &str, word: &str) -> bool {
    text.split(|c: char| !c.is_alphanumeric() && c != '_')
        .any(|w| w == word)
}

/// The property; `Err` names what went wrong.
fn check(case: &Case, o: &Outcome) -> Result<(), String> {
    let err = o.stderr.trim_end();
    if err.contains("panicked") || err.contains("RUST_BACKTRACE") {
        return Err(format!("panic: {err}"));
    }
    if o.elapsed > TIME_LIMIT {
        return Err(format!("took {:?}", o.elapsed));
    }
    let layout = case.layout();
    let kinds: Vec<(&str, Kind)> = case
        .sets
        .iter()
        .map(|(n, v)| (n.as_str(), classify(layout, n, v)))
        .collect();
    let refused: Vec<&str> = kinds
        .iter()
        .filter(|(_, k)| *k == Kind::Refused)
        .map(|(n, _)| *n)
        .collect();
    let extreme: Vec<&str> = kinds
        .iter()
        .filter(|(_, k)| *k == Kind::Extreme)
        .map(|(n, _)| *n)
        .collect();
    match o.code {
        Some(2) => {
            let first = err.lines().next().unwrap_or("");
            if !first.starts_with("error:") || first.len() <= "error:".len() + 1 {
                return Err(format!("exit 2 without an 'error: ...' line: {err:?}"));
            }
            // clap's argument errors end with its standard hint; the error itself is line one.
            let clap_usage =
                err.contains("Usage:") || err.ends_with("For more information, try '--help'.");
            if !clap_usage && err.lines().count() != 1 {
                return Err(format!("exit 2 with a multi-line error: {err:?}"));
            }
            // The only odd input must be named (only when the option values are plain, so
            // nothing else could have been the first error).
            let ambiguous = kinds.iter().any(|(_, k)| *k == Kind::Zero);
            let lone = |names: &[&str]| names.len() == 1 && case.options_plain() && !ambiguous;
            if lone(&refused)
                && !refused[0].is_empty()
                && extreme.is_empty()
                && !err.contains(refused[0])
            {
                return Err(format!("the error does not name '{}': {err}", refused[0]));
            }
            // A run refused as partial (a DP5/RK4 run that stopped early) is refused for that.
            if let Sub::Device {
                malformed: true, ..
            } = &case.sub
                && !err.contains("device expression")
            {
                return Err(format!(
                    "a malformed device is refused without its column: {err}"
                ));
            }
            if let Sub::SpecFile { .. } = &case.sub
                && !err.contains(".shimmy")
            {
                return Err(format!(
                    "a bad spec file is refused without naming it: {err}"
                ));
            }
            let partial = err.contains("--allow-partial");
            if refused.is_empty() && lone(&extreme) && !partial && !err.contains(extreme[0]) {
                return Err(format!(
                    "an extreme value of '{}' is refused without naming it: {err}",
                    extreme[0]
                ));
            }
            Ok(())
        }
        Some(0) => {
            if let Some(name) = refused.first() {
                return Err(format!("'{name}' should have been refused, but exit 0"));
            }
            match &case.sub {
                Sub::Device {
                    malformed: true, ..
                } => return Err("a malformed device expression was accepted".into()),
                Sub::SpecFile { random: true, .. } => {
                    return Err("a spec file of random bytes was accepted".into());
                }
                _ => {}
            }
            if case.file.as_ref().is_some_and(|f| f.duplicate) {
                return Err("a file giving a name twice was accepted".into());
            }
            let out = &o.stdout;
            if has_word(out, "NaN") || has_word(out, "inf") || has_word(out, "nan") {
                return Err(format!("non-finite value printed: {out}"));
            }
            if longest_digit_run(out) > 30 {
                return Err(format!("a number of more than 30 digits printed: {out}"));
            }
            let json = match &case.sub {
                Sub::Simulate { json, .. }
                | Sub::Optimise { json, .. }
                | Sub::Stability { json, .. }
                | Sub::Device { json, .. }
                | Sub::SpecFile { json, .. } => *json,
            };
            let value: Option<serde_json::Value> = if json {
                Some(serde_json::from_str(out).map_err(|e| format!("invalid JSON ({e}): {out}"))?)
            } else {
                None
            };
            match &case.sub {
                Sub::Simulate {
                    allow_partial: false,
                    ..
                } => {
                    let complete = match &value {
                        Some(v) => v.get("status").and_then(|s| s.as_str()) == Some("complete"),
                        None => !out.contains("PARTIAL") && out.contains("complete"),
                    };
                    if !complete {
                        return Err(format!("simulate exit 0 without a complete status: {out}"));
                    }
                }
                Sub::Optimise { .. } => {
                    let feasible = match &value {
                        Some(v) => v.get("feasible").and_then(|f| f.as_bool()) == Some(true),
                        None => !out.contains("INFEASIBLE"),
                    };
                    if !feasible {
                        return Err(format!("optimise exit 0 with an infeasible result: {out}"));
                    }
                }
                _ => {}
            }
            Ok(())
        }
        other => Err(format!("exit code {other:?} (stderr: {err})")),
    }
}

fn seed() -> u64 {
    std::env::var("SHIMMY_FUZZ_SEED")
        .ok()
        .and_then(|s| s.trim().parse().ok())
        .unwrap_or(DEFAULT_SEED)
}

fn cases(base: u32) -> u32 {
    let scale: f64 = std::env::var("SHIMMY_FUZZ_CASES")
        .ok()
        .and_then(|s| s.trim().parse().ok())
        .unwrap_or(1.0);
    ((f64::from(base) * scale).round() as u32).max(1)
}

fn shell_line(args: &[String]) -> String {
    let quoted: Vec<String> = args
        .iter()
        .map(|a| format!("'{}'", a.replace('\'', "'\\''")))
        .collect();
    format!("shimmy {}", quoted.join(" "))
}

/// Runs `strategy` for `base` cases (scaled by `SHIMMY_FUZZ_CASES`) from this test's seed.
fn fuzz(test: &str, base: u32, strategy: impl Strategy<Value = Case>) {
    // Each test gets its own stream from the one seed, so they can run in parallel.
    let seed = seed();
    let mut bytes = [0u8; 32];
    bytes[..8].copy_from_slice(&seed.to_le_bytes());
    bytes[8..8 + test.len().min(24)].copy_from_slice(&test.as_bytes()[..test.len().min(24)]);
    let config = Config {
        cases: cases(base),
        failure_persistence: None,
        // Each shrink step is a subprocess: bounded so a failure is reported in seconds.
        max_shrink_iters: 64,
        ..Config::default()
    };
    let mut runner =
        TestRunner::new_with_rng(config, TestRng::from_seed(RngAlgorithm::ChaCha, &bytes));
    // SHIMMY_FUZZ_SURVEY=1: record every failing case instead of stopping at the first, and
    // print them by kind (to list what a change breaks or fixes); the test then fails if any.
    let survey = std::env::var_os("SHIMMY_FUZZ_SURVEY").is_some();
    let failures = std::sync::Mutex::new(Vec::<(String, String)>::new());
    let result = runner.run(&strategy, |case| {
        let (args, outcome) = run(&case);
        let verdict = outcome.and_then(|o| check(&case, &o));
        if survey {
            if let Err(why) = &verdict {
                failures
                    .lock()
                    .unwrap()
                    .push((why.clone(), shell_line(&args)));
            }
            return Ok(());
        }
        verdict.map_err(|why| {
            let file = case
                .file
                .as_ref()
                .map(|f| {
                    format!(
                        "\n  with the --params file ({}): {:?}",
                        f.ext,
                        String::from_utf8_lossy(&f.bytes)
                    )
                })
                .unwrap_or_default();
            TestCaseError::fail(format!("{why}\n  rerun: {}{file}", shell_line(&args)))
        })
    });
    let failures = failures.into_inner().unwrap();
    if !failures.is_empty() {
        let mut kinds: std::collections::BTreeMap<String, Vec<&(String, String)>> =
            Default::default();
        for f in &failures {
            let kind: String = f.0.chars().take(40).collect();
            kinds.entry(kind).or_default().push(f);
        }
        for (kind, list) in &kinds {
            eprintln!(
                "{test}: {} x {kind}...\n    e.g. {}\n    {}",
                list.len(),
                list[0].1,
                list[0].0.lines().next().unwrap_or("")
            );
        }
        panic!(
            "fuzz_cli::{test}: {} failing cases (SHIMMY_FUZZ_SEED={seed})",
            failures.len()
        );
    }
    match result {
        Ok(()) => {}
        Err(TestError::Fail(why, _)) => {
            panic!("fuzz_cli::{test} failed (SHIMMY_FUZZ_SEED={seed}): {why}")
        }
        Err(TestError::Abort(why)) => {
            panic!("fuzz_cli::{test} aborted (SHIMMY_FUZZ_SEED={seed}): {why}")
        }
    }
}

#[test]
fn fuzz_set_values() {
    fuzz("set_values", 260, sets_case());
}

#[test]
fn fuzz_parameter_files() {
    fuzz("parameter_files", 150, files_case());
}

#[test]
fn fuzz_option_values() {
    fuzz("option_values", 150, options_case());
}

#[test]
fn fuzz_device_expressions() {
    fuzz("device_expressions", 100, device_case());
}

// --- Issue 21: hostile element values and names, and spec files with non-finite defaults or
// values outside their domains. Each case must be refused (exit 2, one `error:` line, the
// generic checks of `check`) with a message containing the case's needle.

/// A device each of whose cases must be refused, with the words the error must contain:
/// negative, zero and non-finite literals, suffixed or radix literals, a gear parameter's
/// name, a value outside its element's domain through a name, and deep unary nesting.
fn hostile_device() -> impl Strategy<Value = (String, &'static str)> {
    let element = || prop::sample::select(vec!["spring", "damper", "inerter"]);
    let gear = prop::sample::select(vec!["k_psi", "V", "sigma", "I_psi_tot", "c_psi", "r", "m1"]);
    let literal = prop::sample::select(vec!["0x10", "7400u8", "1.5f64", "0b101", "12i32", "0o7"]);
    prop_oneof![
        (element(), 1e-3f64..1e6)
            .prop_map(|(e, v)| (format!("spring(k) | {e}(-{v:.4})"), "outside its domain")),
        (element(), 0usize..50)
            .prop_map(|(e, k)| (format!("{e}(-x{k}) | damper(c)"), "outside its domain")),
        prop::sample::select(vec!["damper", "inerter"])
            .prop_map(|e| (format!("spring(k) + {e}(0)"), "outside its domain")),
        (element(), 309i32..5000, any::<bool>()).prop_map(|(e, x, neg)| {
            (
                format!("{e}({}1e{x})", if neg { "-" } else { "" }),
                "not a finite number",
            )
        }),
        (element(), literal)
            .prop_map(|(e, l)| (format!("spring(k) | {e}({l})"), "not a plain decimal")),
        (element(), gear).prop_map(|(e, g)| (
            format!("{e}(2 * {g}) | damper(c)"),
            "is a parameter of the gear"
        )),
        (element(), 201usize..30_000)
            .prop_map(|(e, n)| (format!("{e}({}k)", "-".repeat(n)), "nested deeper than 200")),
    ]
}

/// A small spec file with one hostile edit, and the words its error must contain.
fn hostile_spec() -> impl Strategy<Value = (String, &'static str)> {
    let spec = |params: &str, elements: &str| {
        format!(
            "pub struct M;\nparams {{ m = 2.0 [kg] positive, k = 8.0e3, V = 50.0 [m/s] positive{params} }}\ncoordinates {{ psi }}\n{elements}\n"
        )
    };
    let ok = "mass m on psi;\nspring k on psi;\ndamper 3.0 on psi;";
    prop_oneof![
        (1e-3f64..1e6).prop_map(move |v| (spec("", &format!("mass -{v:.4} on psi;\nspring k on psi;")), "mass value")),
        Just(()).prop_map(move |()| (spec(", w := k / (m - m)", &format!("{ok}\nspring w on psi;")), "derived parameter `w` is not finite")),
        (309i32..5000).prop_map(move |x| (spec("", &format!("{ok}\ninitial {{ psi = 1e{x} }}")), "not a finite number")),
        (309i32..5000).prop_map(move |x| (spec(&format!(", s = 1e{x}"), ok), "not a finite number")),
        (1e-3f64..1e3).prop_map(move |v| (spec("", &format!("{ok}\nmodal psi {{ mass -{v:.3}, frequency 2.0, damping 0.1 }}")), "modal mass value")),
        (1i32..100).prop_map(move |n| (spec("", &format!("{ok}\ntyre alpha {{ count -{n}, relaxation 0.3, speed V, lateral 1.0e3 at psi }}")), "tyre count value")),
        (1e-3f64..1.0).prop_map(move |v| (spec("", &format!("{ok}\ntyre alpha {{ count 2, relaxation -{v:.4}, speed V, lateral 1.0e3 at psi }}")), "tyre relaxation length value")),
        Just(()).prop_map(move |()| (spec("", &format!("{ok}\nnetwork psi to ground: spring(k) + node(t) + damper(m);")), "`t` is time")),
        (201usize..30_000).prop_map(move |n| (spec("", &format!("mass {}m on psi;\nspring k on psi;", "-".repeat(n))), "nested deeper than 200")),
    ]
}

/// Runs `base` cases (scaled by `SHIMMY_FUZZ_CASES`) of `strategy` from this test's seed;
/// each must pass `check` and be refused with exit 2 and an error containing its needle.
fn fuzz_refused(test: &str, base: u32, strategy: impl Strategy<Value = (Case, &'static str)>) {
    let seed = seed();
    let mut bytes = [0u8; 32];
    bytes[..8].copy_from_slice(&seed.to_le_bytes());
    bytes[8..8 + test.len().min(24)].copy_from_slice(&test.as_bytes()[..test.len().min(24)]);
    let config = Config {
        cases: cases(base),
        failure_persistence: None,
        max_shrink_iters: 16,
        ..Config::default()
    };
    let mut runner =
        TestRunner::new_with_rng(config, TestRng::from_seed(RngAlgorithm::ChaCha, &bytes));
    let result = runner.run(&strategy, |(case, needle)| {
        let (args, outcome) = run(&case);
        let verdict = outcome.and_then(|o| {
            check(&case, &o)?;
            let err = o.stderr.trim_end();
            if o.code != Some(2) || !err.contains(needle) {
                return Err(format!(
                    "not refused with '{needle}': exit {:?}, {err}",
                    o.code
                ));
            }
            Ok(())
        });
        verdict.map_err(|why| TestCaseError::fail(format!("{why}\n  rerun: {}", shell_line(&args))))
    });
    if let Err(e) = result {
        panic!("fuzz_cli::{test} failed (SHIMMY_FUZZ_SEED={seed}): {e}");
    }
}

#[test]
fn fuzz_hostile_device_values_and_names() {
    let strategy = (hostile_device(), any::<bool>()).prop_map(|((expr, needle), json)| {
        let case = Case {
            // Not malformed in the grammar's sense: the refusal is the domain's or the name's.
            sub: Sub::Device {
                expr,
                malformed: false,
                json,
            },
            sets: Vec::new(),
            band_ref: None,
            file: None,
        };
        (case, needle)
    });
    fuzz_refused("hostile_device", 40, strategy);
}

#[test]
fn fuzz_spec_files_with_non_finite_values_or_bad_domains() {
    let strategy = (hostile_spec(), any::<bool>()).prop_map(|((text, needle), json)| {
        let case = Case {
            sub: Sub::SpecFile {
                random: false,
                json,
            },
            sets: Vec::new(),
            band_ref: None,
            file: Some(ParamFile {
                ext: "shimmy",
                bytes: text.into_bytes(),
                duplicate: false,
            }),
        };
        (case, needle)
    });
    fuzz_refused("hostile_spec", 30, strategy);
}

// --- end of issue 21's model cases.

#[test]
fn fuzz_spec_files() {
    fuzz("spec_files", 80, spec_file_case());
}

// ---------------------------------------------------------------------------------------------
// Issue 21, the output side: search stores and manifests (corrupt, foreign, duplicated lines),
// `search merge`, `--shard`, `--jobs`, robust/explain option values and output-folder
// collisions. Same bounds as above (CPU time per child, exit 0 or 2 with one `error:` line);
// the oracle: a store that belongs to another search, or a line that is not this search's,
// is refused; an invalid `--shard`/`--jobs` is refused naming it; no run changes a file it
// did not write.

/// Spawns the binary in `dir` with `args`, output to the two files, within [`TIME_LIMIT`] of
/// CPU time (or [`WALL_LIMIT`]); the exit status (`None`: killed as a hang) and the outcome.
fn spawn_bounded(
    args: &[String],
    dir: &Path,
    out_path: &Path,
    err_path: &Path,
) -> (Option<std::process::ExitStatus>, Outcome) {
    let start = Instant::now();
    let mut child = Command::new(env!("CARGO_BIN_EXE_shimmy"))
        .args(args)
        .current_dir(dir)
        .stdin(Stdio::null())
        .stdout(std::fs::File::create(out_path).unwrap())
        .stderr(std::fs::File::create(err_path).unwrap())
        .spawn()
        .expect("the shimmy binary starts");
    let mut cpu = None;
    let status = loop {
        // The CPU time before the child is reaped (after, /proc no longer has it).
        if let Some(used) = cpu_time(child.id()) {
            cpu = Some(used);
        }
        if let Some(status) = child.try_wait().unwrap() {
            break Some(status);
        }
        let used = cpu_time(child.id()).unwrap_or_else(|| start.elapsed());
        if used > TIME_LIMIT || start.elapsed() > WALL_LIMIT {
            cpu = Some(used);
            let _ = child.kill();
            let _ = child.wait();
            break None;
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    let elapsed = cpu.unwrap_or_else(|| start.elapsed());
    let read =
        |p: &Path| String::from_utf8_lossy(&std::fs::read(p).unwrap_or_default()).into_owned();
    let outcome = Outcome {
        code: status.and_then(|s| s.code()),
        stdout: read(out_path),
        stderr: read(err_path),
        elapsed,
    };
    (status, outcome)
}

/// Runs `args` in a fresh folder made by `setup`; the outcome, or why it hung.
fn run_in(setup: impl FnOnce(&Path), args: &[String]) -> Result<(PathBuf, Outcome), String> {
    static COUNTER: AtomicUsize = AtomicUsize::new(0);
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let dir = scratch_dir().join(format!("out-case{n}"));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    setup(&dir);
    let (o, e) = (dir.join(".stdout"), dir.join(".stderr"));
    let (status, outcome) = spawn_bounded(args, &dir, &o, &e);
    let _ = std::fs::remove_file(o);
    let _ = std::fs::remove_file(e);
    match status {
        None => Err(format!(
            "no result within {TIME_LIMIT:?} of CPU time or {WALL_LIMIT:?} (hang)"
        )),
        Some(_) => Ok((dir, outcome)),
    }
}

/// The property every run has: no panic, within the bound, exit 0 or 2, and exit 2 with one
/// `error:` line.
fn well_behaved(o: &Outcome) -> Result<(), String> {
    let err = o.stderr.trim_end();
    if err.contains("panicked") || err.contains("RUST_BACKTRACE") {
        return Err(format!("panic: {err}"));
    }
    if o.elapsed > TIME_LIMIT {
        return Err(format!("took {:?}", o.elapsed));
    }
    match o.code {
        Some(0) => Ok(()),
        Some(2) if err.starts_with("error:") && err.lines().count() == 1 => Ok(()),
        Some(2) => Err(format!("exit 2 without a one-line error: {err}")),
        other => Err(format!("exit code {other:?} (stderr: {err})")),
    }
}

/// Runs `strategy`'s cases through `check` (the seed and case scaling of [`fuzz`]).
fn fuzz_cases<T: std::fmt::Debug>(
    test: &str,
    base: u32,
    strategy: impl Strategy<Value = T>,
    check: impl Fn(&T) -> Result<(), String>,
) {
    let seed = seed();
    let mut bytes = [0u8; 32];
    bytes[..8].copy_from_slice(&seed.to_le_bytes());
    bytes[8..8 + test.len().min(24)].copy_from_slice(&test.as_bytes()[..test.len().min(24)]);
    let config = Config {
        cases: cases(base),
        failure_persistence: None,
        max_shrink_iters: 32,
        ..Config::default()
    };
    let mut runner =
        TestRunner::new_with_rng(config, TestRng::from_seed(RngAlgorithm::ChaCha, &bytes));
    if let Err(e) = runner.run(&strategy, |case| check(&case).map_err(TestCaseError::fail)) {
        panic!("fuzz_cli::{test} failed (SHIMMY_FUZZ_SEED={seed}): {e}");
    }
}

fn strings(v: &[&str]) -> Vec<String> {
    v.iter().map(|s| s.to_string()).collect()
}

/// A finished search of 1 element (3 networks), made once per test process.
fn template_store() -> &'static Path {
    static STORE: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
    STORE.get_or_init(|| {
        let dir = scratch_dir().join("template-store");
        let _ = std::fs::remove_dir_all(&dir);
        let status = Command::new(env!("CARGO_BIN_EXE_shimmy"))
            .args(["search", "--max-elements", "1", "--quiet", "--out"])
            .arg(&dir)
            .stdout(Stdio::null())
            .status()
            .unwrap();
        assert!(status.success(), "the template search runs");
        dir
    })
}

fn copy_store(to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for name in ["manifest.json", "search.jsonl"] {
        std::fs::copy(template_store().join(name), to.join(name)).unwrap();
    }
}

/// What is done to a copy of the template store.
#[derive(Debug, Clone)]
enum StoreEdit {
    Intact,
    DropManifest,
    /// A manifest field set to another value (JSON text): a foreign search.
    Field(&'static str, &'static str),
    /// The manifest replaced by these bytes.
    ManifestBytes(Vec<u8>),
    /// One result line written twice.
    DuplicateLine(usize),
    /// One line's network index set to this (JSON text).
    LineIndex(usize, &'static str),
    /// One line's key changed.
    LineKey(usize),
    /// The results cut after this many bytes.
    Truncate(usize),
    /// These bytes appended to the results.
    Append(Vec<u8>),
}

impl StoreEdit {
    /// Whether the store no longer belongs to the template's search as it is.
    fn foreign(&self) -> bool {
        matches!(
            self,
            StoreEdit::DropManifest
                | StoreEdit::Field(..)
                | StoreEdit::DuplicateLine(_)
                | StoreEdit::LineKey(_)
        )
    }

    fn apply(&self, dir: &Path) {
        let results = dir.join("search.jsonl");
        let lines: Vec<String> = std::fs::read_to_string(&results)
            .unwrap()
            .lines()
            .map(str::to_string)
            .collect();
        let write_lines = |ls: &[String]| {
            std::fs::write(
                &results,
                ls.iter().map(|l| format!("{l}\n")).collect::<String>(),
            )
            .unwrap()
        };
        let edit_line = |i: usize, f: &dyn Fn(&mut serde_json::Value)| {
            let mut ls = lines.clone();
            let i = i % ls.len();
            let mut v: serde_json::Value = serde_json::from_str(&ls[i]).unwrap();
            f(&mut v);
            ls[i] = v.to_string();
            write_lines(&ls);
        };
        match self {
            StoreEdit::Intact => {}
            StoreEdit::DropManifest => std::fs::remove_file(dir.join("manifest.json")).unwrap(),
            StoreEdit::Field(name, value) => {
                let p = dir.join("manifest.json");
                let mut m: serde_json::Value =
                    serde_json::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap();
                m[*name] = serde_json::from_str(value).unwrap();
                std::fs::write(p, m.to_string()).unwrap();
            }
            StoreEdit::ManifestBytes(b) => std::fs::write(dir.join("manifest.json"), b).unwrap(),
            StoreEdit::DuplicateLine(i) => {
                let mut ls = lines.clone();
                ls.push(lines[i % lines.len()].clone());
                write_lines(&ls);
            }
            StoreEdit::LineIndex(i, to) => {
                edit_line(*i, &|v| v["index"] = serde_json::from_str(to).unwrap())
            }
            StoreEdit::LineKey(i) => edit_line(*i, &|v| v["key"] = "P(k,k)".into()),
            StoreEdit::Truncate(n) => {
                let text = std::fs::read(&results).unwrap();
                std::fs::write(&results, &text[..n % (text.len() + 1)]).unwrap();
            }
            StoreEdit::Append(b) => {
                let mut text = std::fs::read(&results).unwrap();
                text.extend_from_slice(b);
                std::fs::write(&results, text).unwrap();
            }
        }
    }
}

fn store_edit() -> impl Strategy<Value = StoreEdit> {
    // Every value differs from the template's (max_elements 1, seed 0, starts 8, shard 1/1).
    let field = prop::sample::select(vec![
        ("shard_index", "0"),
        ("shard_index", "2"),
        ("shard_index", "18446744073709551615"),
        ("shard_count", "0"),
        ("shard_count", "2"),
        ("shard_count", "1000001"),
        ("shard_count", "1000000000000000"),
        ("shard_count", "18446744073709551615"),
        ("max_elements", "0"),
        ("max_elements", "2"),
        ("max_elements", "8"),
        ("max_elements", "1000000000"),
        ("seed", "1"),
        ("starts", "9"),
        ("shard_index", "-1"),
        ("max_elements", "\"two\""),
    ]);
    prop_oneof![
        Just(StoreEdit::Intact),
        Just(StoreEdit::DropManifest),
        field.prop_map(|(n, v)| StoreEdit::Field(n, v)),
        prop::collection::vec(any::<u8>(), 0..64).prop_map(StoreEdit::ManifestBytes),
        (0usize..3).prop_map(StoreEdit::DuplicateLine),
        (
            0usize..3,
            prop::sample::select(vec![
                "0",
                "1",
                "2",
                "3",
                "1000",
                "18446744073709551615",
                "-1"
            ])
        )
            .prop_map(|(i, to)| StoreEdit::LineIndex(i, to)),
        (0usize..3).prop_map(StoreEdit::LineKey),
        any::<usize>().prop_map(StoreEdit::Truncate),
        prop::collection::vec(any::<u8>(), 1..40).prop_map(StoreEdit::Append),
    ]
}

#[test]
fn fuzz_search_stores() {
    let jobs = prop::sample::select(vec![None, Some("1"), Some("2"), Some("0"), Some("257")]);
    let command = (any::<bool>(), any::<bool>(), 1u8..=2, jobs);
    fuzz_cases(
        "search_stores",
        40,
        (store_edit(), command),
        |(edit, (merge, twice, max_elements, jobs))| {
            let args: Vec<String> = if *merge {
                let mut a = strings(&["search", "merge", "s", "--out", "m"]);
                if *twice {
                    a.push("s".into());
                }
                a
            } else {
                let mut a = strings(&["search", "--resume", "--out", "s", "--quiet"]);
                a.extend(["--max-elements".to_string(), max_elements.to_string()]);
                if let Some(j) = jobs {
                    a.extend(["--jobs".to_string(), j.to_string()]);
                }
                a
            };
            let shown = format!("{edit:?}: {}", shell_line(&args));
            let (dir, o) = run_in(
                |d| {
                    copy_store(&d.join("s"));
                    edit.apply(&d.join("s"));
                },
                &args,
            )
            .map_err(|e| format!("{e}: {shown}"))?;
            well_behaved(&o).map_err(|e| format!("{e}: {shown}"))?;
            let bad_jobs = !*merge && matches!(jobs, Some("0") | Some("257"));
            let must_refuse =
                edit.foreign() || (*merge && *twice) || (!*merge && *max_elements != 1) || bad_jobs;
            if must_refuse && o.code != Some(2) {
                return Err(format!("accepted (exit {:?}): {shown}", o.code));
            }
            if bad_jobs && !o.stderr.contains("--jobs") {
                return Err(format!("the error does not name --jobs: {}", o.stderr));
            }
            if matches!(edit, StoreEdit::Intact) && !must_refuse && o.code != Some(0) {
                return Err(format!("an intact store refused: {}: {shown}", o.stderr));
            }
            let _ = std::fs::remove_dir_all(dir);
            Ok(())
        },
    );
}

/// Text for `--shard`: I/N from interesting numbers, or something else.
fn shard_text() -> impl Strategy<Value = String> {
    let n = prop::sample::select(vec![
        "0",
        "1",
        "2",
        "3",
        "999999",
        "1000000",
        "1000001",
        "18446744073709551615",
        "18446744073709551616",
        "-1",
        " 2",
        "1e3",
        "",
    ]);
    prop_oneof![
        4 => (n.clone(), n).prop_map(|(i, c)| format!("{i}/{c}")),
        1 => "[0-9/a-z -]{0,8}",
    ]
}

/// The oracle's own reading of `--shard`: 1 ≤ I ≤ N ≤ 1 000 000 (the README's rule).
fn shard_valid(text: &str) -> bool {
    let Some((i, n)) = text.split_once('/') else {
        return false;
    };
    match (i.trim().parse::<u128>(), n.trim().parse::<u128>()) {
        (Ok(i), Ok(n)) => 1 <= i && i <= n && n <= 1_000_000,
        _ => false,
    }
}

#[test]
fn fuzz_shard_and_jobs() {
    let jobs = prop::sample::select(vec![
        None,
        Some("1"),
        Some("3"),
        Some("256"),
        Some("257"),
        Some("0"),
        Some("1000000"),
        Some("-2"),
        Some("x"),
    ]);
    fuzz_cases(
        "shard_and_jobs",
        30,
        (shard_text(), jobs),
        |(shard, jobs)| {
            let mut args = strings(&["search", "--max-elements", "1", "--out", "s", "--quiet"]);
            args.push(format!("--shard={shard}"));
            if let Some(j) = jobs {
                args.push(format!("--jobs={j}"));
            }
            let shown = shell_line(&args);
            let (dir, o) = run_in(|_| {}, &args).map_err(|e| format!("{e}: {shown}"))?;
            well_behaved(&o).map_err(|e| format!("{e}: {shown}"))?;
            let jobs_valid =
                jobs.is_none_or(|j| j.parse::<u32>().is_ok_and(|j| (1..=256).contains(&j)));
            let valid = shard_valid(shard) && jobs_valid;
            match (valid, o.code) {
                (true, Some(0)) => {}
                (false, Some(2)) => {
                    let named = (!shard_valid(shard) && o.stderr.contains("--shard"))
                        || (!jobs_valid && o.stderr.contains("--jobs"));
                    if !named {
                        return Err(format!(
                            "the error names neither option: {}: {shown}",
                            o.stderr
                        ));
                    }
                }
                (v, c) => return Err(format!("valid = {v} but exit {c:?}: {}: {shown}", o.stderr)),
            }
            let _ = std::fs::remove_dir_all(dir);
            Ok(())
        },
    );
}

/// Where `--out` points: a fresh folder, an existing file, a folder holding the user's file
/// and a search store, or a nested path.
#[derive(Debug, Clone, Copy)]
enum OutTarget {
    Fresh,
    File,
    Shared,
    Nested,
}

#[test]
fn fuzz_robust_explain_options_and_out() {
    let value = |v: Vec<&'static str>| prop::option::of(prop::sample::select(v));
    let options = (
        value(vec!["0", "1", "2", "3", "201", "x", "-1"]),
        value(vec![
            "5:80", "50:60", "80:5", "0:10", "-5:5", "5:5", "1e400:2", "a:b", "40:90",
        ]),
        value(vec!["0", "0.02", "0.99", "1", "-0.1", "nan"]),
        value(vec!["0.5", "1", "0", "1.5", "inf"]),
    );
    let target = prop::sample::select(vec![
        OutTarget::Fresh,
        OutTarget::File,
        OutTarget::Shared,
        OutTarget::Nested,
    ]);
    let command = prop::sample::select(vec!["robust s1", "robust s2", "explain", "explain s1"]);
    fuzz_cases(
        "robust_explain_options",
        25,
        (command, options, target),
        |(command, (speeds, range, zeta, degraded), target)| {
            let mut words = command.split(' ');
            let sub = words.next().unwrap();
            let mut args = vec![sub.to_string()];
            if let Some(layout) = words.next() {
                args.extend(["--layout".to_string(), layout.to_string()]);
            }
            if sub == "robust" {
                args.push("--quiet".into());
                for (opt, v) in [
                    ("--speeds", speeds),
                    ("--speed-range", range),
                    ("--min-damping", zeta),
                    ("--degraded", degraded),
                ] {
                    if let Some(v) = v {
                        args.push(format!("{opt}={v}"));
                    }
                }
            }
            let out = match target {
                OutTarget::Fresh => "o",
                OutTarget::File => "taken.txt",
                OutTarget::Shared => "shared",
                OutTarget::Nested => "a/b/c",
            };
            args.extend(["--out".to_string(), out.to_string()]);
            let shown = shell_line(&args);
            let (dir, o) = run_in(
                |d| {
                    std::fs::write(d.join("taken.txt"), "mine\n").unwrap();
                    copy_store(&d.join("shared"));
                    std::fs::write(d.join("shared/precious.txt"), "x\n").unwrap();
                },
                &args,
            )
            .map_err(|e| format!("{e}: {shown}"))?;
            well_behaved(&o).map_err(|e| format!("{e}: {shown}"))?;
            // Nothing the run did not write has changed.
            let same =
                |p: &str, want: &[u8]| std::fs::read(dir.join(p)).ok().as_deref() == Some(want);
            let template = |n: &str| std::fs::read(template_store().join(n)).unwrap();
            if !same("taken.txt", b"mine\n")
                || !same("shared/precious.txt", b"x\n")
                || !same("shared/manifest.json", &template("manifest.json"))
                || !same("shared/search.jsonl", &template("search.jsonl"))
            {
                return Err(format!("a file the run did not write changed: {shown}"));
            }
            if matches!(target, OutTarget::File) && o.code != Some(2) {
                return Err(format!("--out naming a file accepted: {shown}"));
            }
            if o.code == Some(0) {
                for n in std::fs::read_dir(dir.join(out)).unwrap() {
                    let n = n.unwrap().file_name().to_string_lossy().into_owned();
                    if n.contains(".tmp-") {
                        return Err(format!("temporary file {n} left: {shown}"));
                    }
                }
            }
            let _ = std::fs::remove_dir_all(dir);
            Ok(())
        },
    );
}
