//! Scaling of the pipeline with model size, for two families of specs:
//!
//! - **chain**: N masses m, each joined to its predecessor (the first to the ground) by a
//!   spring k ∥ damper c ∥ inerter b; N = 2, 5, 10, 20, 50, 100 (2N states). The inerters make
//!   the mass matrix tridiagonal, so for N > 3 the reduction takes its numeric (LU) path and
//!   A = [[0, I], [−M⁻¹K, −M⁻¹C]] is dense;
//! - **gear**: the Fokker 100 gear of `src/gear.rs` whose device is M stages
//!   spring ∥ damper ∥ inerter in series, M = 1, 2, 3, 4, 6, 8, 12, 16 (N = 3M device
//!   elements, 7 + 2M states; the M device nodes form one tridiagonal block, numeric for M > 3).
//!
//! Timed (criterion groups, id = family/N):
//! - `scaling_derive`: `model_spec::derive` at run time (Lagrange's equations and the
//!   first-order form, symbolic; what `model!` does at compile time);
//! - `scaling_derive_state_matrix`: `derive` plus `Reduced::state_matrix_at` the defaults;
//! - `scaling_new`: the generated `Model::new` at the defaults (validation and the
//!   precomputed state matrix, with its LU solve);
//! - `scaling_rhs`: the generated `rhs` at a seeded random state.
//!
//! The generated models come from `model!` invocations that the root `build.rs` writes into
//! `OUT_DIR`; the same specs are built here at run time (the chain with model-spec's API, the
//! gear from the product's one gear spec text with a device slot), and before timing every
//! generated model is checked against its run-time twin (identical derivation text, same
//! state matrix at the defaults). Code size is the token count of each expansion, read
//! back from the `SHIMMY_MODEL_DUMP` files `build.rs` arranges for.
//!
//! After a full run (`cargo bench --bench scaling`) the medians, the fitted growth exponents
//! (least squares of ln t on ln N over the larger N) and the code sizes are printed as
//! Markdown and written to `<criterion dir>/scaling-summary.md`, and log–log plots to
//! `benches/figures/scaling-*.svg`. `cargo bench --bench scaling -- --quick` is the quick
//! mode; under `cargo test --benches` every benchmark runs once and nothing is written.

use criterion::measurement::WallTime;
use criterion::{BenchmarkGroup, BenchmarkId, Criterion};
use model_spec::spec::{ElementKind, Spec, ex};
use nalgebra::SVector;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use shimmy::report::svg::{Dash, LegendPosition, Marker, Plot, Scale, Series};
use solver::{LinearModel, OdeModel};
use std::hint::black_box;
use std::path::{Path, PathBuf};
use std::time::Duration;

include!(concat!(env!("OUT_DIR"), "/scaling_models.rs"));

/// Chain lengths; must match `build.rs`.
const CHAIN_SIZES: [usize; 6] = [2, 5, 10, 20, 50, 100];
/// Device stages of the gear family; must match `build.rs`.
const GEAR_STAGES: [usize; 8] = [1, 2, 3, 4, 6, 8, 12, 16];
/// The exponent is fitted over sizes at least this large (chain: masses; gear: elements).
const FIT_FROM_CHAIN: usize = 10;
const FIT_FROM_GEAR: usize = 9;

const GROUPS: [&str; 4] = [
    "scaling_derive",
    "scaling_derive_state_matrix",
    "scaling_new",
    "scaling_rhs",
];

/// The chain spec of `build.rs`, built at run time.
fn chain_spec(n: usize) -> Spec {
    let mut s = Spec::new(&format!("Chain{n}"));
    for (p, v) in [("m", 2.0), ("k", 3.0), ("c", 0.1), ("b", 0.5)] {
        s.param(p, v);
    }
    let names: Vec<String> = (0..n).map(|i| format!("x{i}")).collect();
    let refs: Vec<&str> = names.iter().map(String::as_str).collect();
    s.coords(&refs);
    for (i, name) in names.iter().enumerate() {
        let stretch = if i == 0 {
            name.clone()
        } else {
            format!("{name} - x{}", i - 1)
        };
        s.add(ElementKind::Mass {
            m: ex("m"),
            on: ex(name),
        });
        s.add(ElementKind::Spring {
            k: ex("k"),
            on: ex(&stretch),
        });
        s.add(ElementKind::Damper {
            c: ex("c"),
            on: ex(&stretch),
        });
        s.add(ElementKind::Inerter {
            b: ex("b"),
            on: ex(&stretch),
        });
    }
    s.initial(&names[n - 1], 0.01);
    s
}

/// The gear spec of `build.rs` (Fokker 100, M device stages), from the product's one gear
/// spec text with a device slot (`shimmy::gear::runtime::fokker_spec_with`).
fn gear_spec(m: usize) -> Spec {
    let f = m as f64;
    let mut params = String::new();
    let mut device = Vec::new();
    for i in 1..=m {
        // As build.rs writes them: `{:?}` reads back as the same f64.
        params.push_str(&format!(
            "k{i} = {:?}, c{i} = {:?}, b{i} = {:?} positive,\n",
            2.90e6 * f,
            1.50e4 * f,
            318.71 * f
        ));
        device.push(format!("(spring(k{i}) | damper(c{i}) | inerter(b{i}))"));
    }
    shimmy::gear::runtime::fokker_spec_with(&format!("Gear{m}"), &params, &device.join(" + "))
        .expect("the gear spec text parses")
}

/// The run-time derivation of `spec`, its default parameters and its state matrix there.
fn derive_at_defaults(spec: &Spec) -> (model_spec::Reduced, Vec<f64>, Vec<Vec<f64>>) {
    let red = model_spec::derive(spec).expect("the scaling specs are valid");
    let defaults = red.system.defaults();
    let a = red
        .state_matrix_at(&defaults)
        .expect("the scaling specs are linear and non-singular at their defaults");
    (red, defaults, a)
}

/// Checks a generated model against the run-time derivation of the same spec: identical
/// derivation text and the same state matrix at the defaults.
fn check_twin<const N: usize, M: LinearModel<N>>(model: &M, equations: &str, spec: &Spec) {
    let (red, _, a) = derive_at_defaults(spec);
    assert_eq!(
        equations,
        red.describe(),
        "{}: build.rs and the run-time builder disagree",
        spec.name
    );
    let g = model.state_matrix();
    assert_eq!(a.len(), N, "{}: state count", spec.name);
    for (i, row) in a.iter().enumerate() {
        // Both sides solve the same well-conditioned (diagonally dominant) block by LU, in
        // different implementations: they agree to rounding, relative to the row's size.
        let scale = row.iter().fold(1e-300f64, |m, x| m.max(x.abs()));
        for (j, &x) in row.iter().enumerate() {
            assert!(
                (g[(i, j)] - x).abs() <= 1e-9 * scale,
                "{}: A[{i},{j}] generated {} vs run time {x}",
                spec.name,
                g[(i, j)]
            );
        }
    }
}

/// A fixed state drawn by ChaCha8 from seed 2024 (as `benches/models.rs`).
fn random_state<const N: usize>() -> SVector<f64, N> {
    let mut rng = ChaCha8Rng::seed_from_u64(2024);
    SVector::from_fn(|_, _| rng.random_range(-0.1..0.1))
}

/// A stage of the pipeline, timed in its own criterion group (see [`GROUPS`]).
#[derive(Clone, Copy, PartialEq)]
enum Stage {
    Derive,
    DeriveStateMatrix,
    New,
    Rhs,
}

const STAGES: [Stage; 4] = [
    Stage::Derive,
    Stage::DeriveStateMatrix,
    Stage::New,
    Stage::Rhs,
];

/// Benches one stage of one generated model at size `size` of `family`; before the first
/// stage, checks the model against its run-time twin.
fn bench_model<const N: usize, M: LinearModel<N> + OdeModel<N>>(
    g: &mut BenchmarkGroup<'_, WallTime>,
    stage: Stage,
    (family, size): (&str, usize),
    spec: &Spec,
    equations: &str,
    build: impl Fn() -> M,
) {
    let id = BenchmarkId::new(family, size);
    match stage {
        Stage::Derive => {
            check_twin(&build(), equations, spec);
            g.bench_function(id, |b| {
                b.iter(|| black_box(model_spec::derive(black_box(spec)).unwrap()))
            });
        }
        Stage::DeriveStateMatrix => {
            g.bench_function(id, |b| {
                b.iter(|| black_box(derive_at_defaults(black_box(spec)).2))
            });
        }
        Stage::New => {
            g.bench_function(id, |b| b.iter(|| black_box(build())));
        }
        Stage::Rhs => {
            let model = build();
            let x = random_state::<N>();
            let mut dx = SVector::<f64, N>::zeros();
            g.bench_function(id, |b| {
                b.iter(|| {
                    model.rhs(0.0, black_box(&x), &mut dx);
                    black_box(&dx);
                })
            });
        }
    }
}

/// Benches one stage of every generated model: `family, size, Type, spec` per line.
macro_rules! bench_models {
    ($g:expr, $stage:expr; $($family:literal, $size:expr, $ty:ident, $spec:expr;)*) => {
        $(bench_model(
            $g,
            $stage,
            ($family, $size),
            &$spec,
            $ty::equations(),
            || $ty::new(Default::default()).expect("defaults are valid"),
        );)*
    };
}

fn scaling(c: &mut Criterion) {
    for (stage, name) in STAGES.into_iter().zip(GROUPS) {
        let mut g = c.benchmark_group(name);
        g.warm_up_time(Duration::from_secs(1));
        if matches!(stage, Stage::Derive | Stage::DeriveStateMatrix) {
            // Derivations of the large specs take a good fraction of a second per iteration.
            g.sample_size(20).measurement_time(Duration::from_secs(3));
        } else {
            g.measurement_time(Duration::from_secs(2));
        }
        bench_models! { &mut g, stage;
            "chain", 2, Chain2, chain_spec(2);
            "chain", 5, Chain5, chain_spec(5);
            "chain", 10, Chain10, chain_spec(10);
            "chain", 20, Chain20, chain_spec(20);
            "chain", 50, Chain50, chain_spec(50);
            "chain", 100, Chain100, chain_spec(100);
            "gear", 3, Gear1, gear_spec(1);
            "gear", 6, Gear2, gear_spec(2);
            "gear", 9, Gear3, gear_spec(3);
            "gear", 12, Gear4, gear_spec(4);
            "gear", 18, Gear6, gear_spec(6);
            "gear", 24, Gear8, gear_spec(8);
            "gear", 36, Gear12, gear_spec(12);
            "gear", 48, Gear16, gear_spec(16);
        }
        g.finish();
    }
}

// ---------------------------------------------------------------- summary (full runs only)

/// Criterion's output directory, found as criterion finds it.
fn criterion_dir() -> PathBuf {
    if let Some(home) = std::env::var_os("CRITERION_HOME") {
        return PathBuf::from(home);
    }
    if let Some(target) = std::env::var_os("CARGO_TARGET_DIR") {
        return PathBuf::from(target).join("criterion");
    }
    let from_metadata = std::env::var_os("CARGO").and_then(|cargo| {
        let out = std::process::Command::new(cargo)
            .args(["metadata", "--format-version", "1", "--no-deps"])
            .output()
            .ok()?;
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).ok()?;
        Some(PathBuf::from(v["target_directory"].as_str()?).join("criterion"))
    });
    from_metadata.unwrap_or_else(|| PathBuf::from("target/criterion"))
}

/// The median (s) of one benchmark of the last run, if it ran.
fn median(dir: &Path, group: &str, family: &str, size: usize) -> Option<f64> {
    let path = dir
        .join(group)
        .join(family)
        .join(size.to_string())
        .join("new/estimates.json");
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(path).ok()?).ok()?;
    Some(v["median"]["point_estimate"].as_f64()? * 1e-9)
}

/// Code size of one expansion: (tokens, bytes of the token text, rustfmt lines if rustfmt
/// runs), and the macro's own run time at compile time (s).
struct CodeSize {
    tokens: usize,
    bytes: usize,
    lines: Option<usize>,
    macro_time: Option<f64>,
}

fn count_tokens(ts: proc_macro2::TokenStream) -> usize {
    ts.into_iter()
        .map(|t| match t {
            // Each delimiter pair counts as two tokens.
            proc_macro2::TokenTree::Group(g) => {
                let delims = if g.delimiter() == proc_macro2::Delimiter::None {
                    0
                } else {
                    2
                };
                delims + count_tokens(g.stream())
            }
            _ => 1,
        })
        .sum()
}

fn parse_duration(text: &str) -> Option<f64> {
    let t = text.trim();
    let (num, scale) = [("ns", 1e-9), ("µs", 1e-6), ("ms", 1e-3), ("s", 1.0)]
        .iter()
        .find_map(|(u, k)| t.strip_suffix(u).map(|n| (n, *k)))?;
    Some(num.parse::<f64>().ok()? * scale)
}

fn code_size(model: &str) -> Option<CodeSize> {
    let dir = Path::new(env!("SHIMMY_SCALING_DUMP"));
    let path = dir.join(format!("{model}.rs"));
    let text = std::fs::read_to_string(&path).ok()?;
    let tokens = count_tokens(text.parse().ok()?);
    let lines = std::process::Command::new("rustfmt")
        .args(["--edition", "2024", "--emit", "stdout", "--quiet"])
        .arg(&path)
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).lines().count());
    let macro_time = std::fs::read_to_string(dir.join(format!("{model}.time")))
        .ok()
        .and_then(|t| parse_duration(&t));
    Some(CodeSize {
        tokens,
        bytes: text.len(),
        lines,
        macro_time,
    })
}

/// The least-squares slope of ln y on ln x, if there are at least two points.
fn growth_exponent(points: &[(f64, f64)]) -> Option<f64> {
    if points.len() < 2 {
        return None;
    }
    let n = points.len() as f64;
    let (lx, ly): (Vec<f64>, Vec<f64>) = points.iter().map(|(x, y)| (x.ln(), y.ln())).unzip();
    let mx = lx.iter().sum::<f64>() / n;
    let my = ly.iter().sum::<f64>() / n;
    let sxy: f64 = lx.iter().zip(&ly).map(|(x, y)| (x - mx) * (y - my)).sum();
    let sxx: f64 = lx.iter().map(|x| (x - mx).powi(2)).sum();
    Some(sxy / sxx)
}

fn fmt_time(t: Option<f64>) -> String {
    match t {
        None => "–".into(),
        Some(t) if t >= 1.0 => format!("{t:.2} s"),
        Some(t) if t >= 1e-3 => format!("{:.2} ms", t * 1e3),
        Some(t) if t >= 1e-6 => format!("{:.2} µs", t * 1e6),
        Some(t) => format!("{:.1} ns", t * 1e9),
    }
}

fn fmt_exp(e: Option<f64>) -> String {
    e.map_or("–".into(), |e| format!("{e:.2}"))
}

/// One family's rows: (size N, states, model name).
struct Family {
    name: &'static str,
    label: &'static str,
    rows: Vec<(usize, usize, String)>,
    fit_from: usize,
}

fn families() -> [Family; 2] {
    [
        Family {
            name: "chain",
            label: "masses N",
            rows: CHAIN_SIZES
                .iter()
                .map(|&n| (n, 2 * n, format!("Chain{n}")))
                .collect(),
            fit_from: FIT_FROM_CHAIN,
        },
        Family {
            name: "gear",
            label: "device elements N",
            rows: GEAR_STAGES
                .iter()
                .map(|&m| (3 * m, 7 + 2 * m, format!("Gear{m}")))
                .collect(),
            fit_from: FIT_FROM_GEAR,
        },
    ]
}

/// Prints the Markdown summary, writes it next to criterion's results and draws the plots.
fn summarise() {
    let dir = criterion_dir();
    let mut md = String::new();
    let figures = Path::new(env!("CARGO_MANIFEST_DIR")).join("benches/figures");
    let _ = std::fs::create_dir_all(&figures);
    for fam in families() {
        let times: Vec<Vec<Option<f64>>> = GROUPS
            .iter()
            .map(|g| {
                fam.rows
                    .iter()
                    .map(|(n, _, _)| median(&dir, g, fam.name, *n))
                    .collect()
            })
            .collect();
        let sizes: Vec<Option<CodeSize>> = fam.rows.iter().map(|(_, _, m)| code_size(m)).collect();
        md.push_str(&format!(
            "\n### {} ({})\n\n| N | states | derive | derive + A | generated `new` | generated `rhs` | tokens | rustfmt lines | macro (compile time, 1 run) |\n|---|---|---|---|---|---|---|---|---|\n",
            fam.name, fam.label
        ));
        for (k, (n, states, _)) in fam.rows.iter().enumerate() {
            let cs = sizes[k].as_ref();
            md.push_str(&format!(
                "| {n} | {states} | {} | {} | {} | {} | {} | {} | {} |\n",
                fmt_time(times[0][k]),
                fmt_time(times[1][k]),
                fmt_time(times[2][k]),
                fmt_time(times[3][k]),
                cs.map_or("–".into(), |c| c.tokens.to_string()),
                cs.and_then(|c| c.lines)
                    .map_or("–".into(), |l| l.to_string()),
                fmt_time(cs.and_then(|c| c.macro_time)),
            ));
        }
        let fit = |ys: &[Option<f64>]| {
            let pts: Vec<(f64, f64)> = fam
                .rows
                .iter()
                .zip(ys)
                .filter(|((n, _, _), _)| *n >= fam.fit_from)
                .filter_map(|((n, _, _), y)| y.map(|y| (*n as f64, y)))
                .collect();
            growth_exponent(&pts)
        };
        let token_counts: Vec<Option<f64>> = sizes
            .iter()
            .map(|c| c.as_ref().map(|c| c.tokens as f64))
            .collect();
        let bytes: Vec<Option<f64>> = sizes
            .iter()
            .map(|c| c.as_ref().map(|c| c.bytes as f64))
            .collect();
        md.push_str(&format!(
            "\nGrowth exponents (slope of ln t on ln N, N ≥ {}): derive {}, derive + A {}, \
             `new` {}, `rhs` {}; tokens {}, bytes {}.\n",
            fam.fit_from,
            fmt_exp(fit(&times[0])),
            fmt_exp(fit(&times[1])),
            fmt_exp(fit(&times[2])),
            fmt_exp(fit(&times[3])),
            fmt_exp(fit(&token_counts)),
            fmt_exp(fit(&bytes)),
        ));
        plot(
            &figures.join(format!("scaling-{}.svg", fam.name)),
            &fam,
            &times,
        );
    }
    plot_sizes(&figures.join("scaling-code-size.svg"));
    println!("{md}");
    let _ = std::fs::write(dir.join("scaling-summary.md"), &md);
}

/// Points of a series where the value exists.
fn points(xs: &[usize], ys: &[Option<f64>]) -> (Vec<f64>, Vec<f64>) {
    xs.iter()
        .zip(ys)
        .filter_map(|(x, y)| y.map(|y| (*x as f64, y)))
        .unzip()
}

fn plot(path: &Path, fam: &Family, times: &[Vec<Option<f64>>]) {
    let xs: Vec<usize> = fam.rows.iter().map(|r| r.0).collect();
    let names = [
        "derive (run time)",
        "derive + A at defaults",
        "generated new",
        "generated rhs",
    ];
    let markers = [
        Marker::Circle,
        Marker::Square,
        Marker::Triangle,
        Marker::Diamond,
    ];
    let mut p = Plot::new()
        .title(format!("Scaling: {}", fam.name))
        .x_label(fam.label)
        .y_label("median time (s)")
        .x_scale(Scale::Log10)
        .y_scale(Scale::Log10)
        .legend(LegendPosition::Auto);
    for ((name, marker), ys) in names.iter().zip(markers).zip(times) {
        let (x, y) = points(&xs, ys);
        if !x.is_empty() {
            p.push_series(Series::line_markers(*name, x, y).marker(marker));
        }
    }
    // A slope-2 reference through the largest derivation time.
    if let (Some(&n), Some(Some(t))) = (xs.last(), times[0].last()) {
        let n0 = xs[0] as f64;
        let n = n as f64;
        p.push_series(
            Series::line(
                "∝ N² (reference)",
                vec![n0, n],
                vec![t * (n0 / n).powi(2), *t],
            )
            .dash(Dash::Dotted),
        );
    }
    if let Err(e) = p.write_svg(path) {
        eprintln!("scaling: {e}");
    }
}

fn plot_sizes(path: &Path) {
    let mut p = Plot::new()
        .title("Generated code size")
        .x_label("N (chain: masses; gear: device elements)")
        .y_label("tokens of the expansion")
        .x_scale(Scale::Log10)
        .y_scale(Scale::Log10)
        .legend(LegendPosition::Auto);
    for fam in families() {
        let xs: Vec<usize> = fam.rows.iter().map(|r| r.0).collect();
        let ys: Vec<Option<f64>> = fam
            .rows
            .iter()
            .map(|(_, _, m)| code_size(m).map(|c| c.tokens as f64))
            .collect();
        let (x, y) = points(&xs, &ys);
        if !x.is_empty() {
            p.push_series(Series::line_markers(fam.name, x, y));
        }
    }
    if let Err(e) = p.write_svg(path) {
        eprintln!("scaling: {e}");
    }
}

fn main() {
    let mut c = Criterion::default().configure_from_args();
    scaling(&mut c);
    c.final_summary();
    // `cargo bench` passes `--bench`; `cargo test --benches` does not (test mode: one run each,
    // nothing written). `--list` and `--test` write nothing either.
    let args: Vec<String> = std::env::args().collect();
    let full =
        args.iter().any(|a| a == "--bench") && !args.iter().any(|a| a == "--test" || a == "--list");
    if full {
        summarise();
    }
}
