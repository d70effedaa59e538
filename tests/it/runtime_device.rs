//! The run-time device path: the built-in gear with a device given as text, derived at run
//! time, behind the same `GearModel` trait as the compiled presets.
//!
//! References: the compiled S1/S2 specs (derived by `model!` at compile time) and the
//! hand-written equations of `tests/common/hand.rs` (typed from docs/model.md), both independent of
//! the run-time derivation. Tolerance 1e-12 relative to the largest |entry|: the three are
//! the same arithmetic in different order, so they agree to a few ulps of A's largest
//! entries (~1e7); 1e-12 leaves three decades of room and still catches any wrong term.

use crate::hand;
use shimmy::experiment::Experiment;
use shimmy::gear::model::{Compiled, GearModel};
use shimmy::gear::runtime::RuntimeGear;
use shimmy::gear::{Fokker100S1, Fokker100S2, GearParams, Layout, preset};
use std::process::Command;

const S1: &str = "spring(k) | damper(c)";
const S2: &str = "spring(k) | damper(c) | inerter(b)";

/// max |a − b| / max |a| over entries matched by state name.
fn matrix_gap(a: &dyn GearModel, b: &dyn GearModel) -> f64 {
    let (na, nb) = (a.state_names(), b.state_names());
    assert_eq!(na.len(), nb.len());
    let (ma, mb) = (a.state_matrix().unwrap(), b.state_matrix().unwrap());
    let idx = |n: &String| nb.iter().position(|m| m == n).expect("same state names");
    let scale = ma.amax();
    let mut gap: f64 = 0.0;
    for (i, ni) in na.iter().enumerate() {
        for (j, nj) in na.iter().enumerate() {
            gap = gap.max((ma[(i, j)] - mb[(idx(ni), idx(nj))]).abs());
        }
    }
    gap / scale
}

fn runtime(expr: &str, values: &[(&str, f64)]) -> RuntimeGear {
    let mut m = RuntimeGear::new(expr).unwrap();
    for (n, v) in values {
        m.set(n, *v).unwrap();
    }
    m
}

#[test]
fn s1_and_s2_expressions_match_the_compiled_layouts() {
    let s1 = runtime(S1, &[("k", 2e5), ("c", 1.1e4), ("V", 73.0)]);
    let mut c1 = Compiled::<Fokker100S1>::new().unwrap();
    c1.set_all(&[("k".into(), 2e5), ("c".into(), 1.1e4), ("V".into(), 73.0)])
        .unwrap();
    assert!(
        matrix_gap(&s1, &c1) < 1e-12,
        "S1 gap {}",
        matrix_gap(&s1, &c1)
    );

    let vals = [("k", 7.16e5), ("c", 1.30e4), ("b", 144.85), ("sigma", 0.41)];
    let s2 = runtime(S2, &vals);
    let mut c2 = Compiled::<Fokker100S2>::new().unwrap();
    for (n, v) in vals {
        c2.set(n, v).unwrap();
    }
    assert!(
        matrix_gap(&s2, &c2) < 1e-12,
        "S2 gap {}",
        matrix_gap(&s2, &c2)
    );
}

/// model-spec's tests build the gear with its own copy (`model-spec/tests/fokker_layouts`,
/// they cannot use this crate); this keeps that copy and the product's spec text equal.
#[path = "../../model-spec/tests/fokker_layouts/mod.rs"]
mod fokker_layouts;

#[test]
fn the_model_spec_test_copy_of_the_gear_equals_the_product_spec() {
    for (inerter, expr) in [(false, S1), (true, S2)] {
        let product = RuntimeGear::new(expr).unwrap();
        let copy = model_spec::derive(&fokker_layouts::fokker(inerter)).unwrap();
        assert_eq!(copy.state_names(), product.state_names(), "{expr}");
        // The copy declares every parameter at 1.0: pass the product's defaults (b = the
        // paper's S2 inertance where the layout has none).
        let values: Vec<f64> = fokker_layouts::NAMES
            .iter()
            .map(|n| product.get(n).unwrap_or(318.71))
            .collect();
        let a = copy.state_matrix_at(&values).unwrap();
        let b = product.state_matrix().unwrap();
        let scale = b.amax();
        for (i, row) in a.iter().enumerate() {
            for (j, x) in row.iter().enumerate() {
                // Same elements, same symbolic pipeline: equal to rounding (see the top).
                assert!(
                    (x - b[(i, j)]).abs() <= 1e-12 * scale,
                    "{expr}: A[{i},{j}] copy {x} vs product {}",
                    b[(i, j)]
                );
            }
        }
    }
}

#[test]
fn the_product_spec_has_the_compiled_defaults_and_domains() {
    // Names, defaults and declared domains (positive / nonnegative / any) of the gear spec
    // text equal the compiled S1 layout's, probed through `set` with 0 and a negative value.
    let runtime = RuntimeGear::new(S1).unwrap();
    let compiled = Compiled::<Fokker100S1>::new().unwrap();
    assert_eq!(runtime.param_names(), compiled.param_names());
    for name in compiled.param_names() {
        assert_eq!(runtime.get(&name), compiled.get(&name), "{name}");
        for probe in [0.0, -1.0, 1e-3] {
            let (mut r, mut c) = (runtime.clone(), compiled.boxed_clone());
            assert_eq!(
                r.set(&name, probe).is_ok(),
                c.set(&name, probe).is_ok(),
                "{name} = {probe}"
            );
        }
    }
}

#[test]
fn s2_expression_matches_the_hand_written_equations() {
    let p = GearParams {
        k: 7.16e5,
        c: 1.30e4,
        b: 144.85,
        ..GearParams::default()
    };
    let rt = runtime(S2, &[("k", p.k), ("c", p.c), ("b", p.b)]);
    let h = hand::state_matrix(&p, Layout::S2).unwrap();
    let names = shimmy::gear::params::state_names(Layout::S2);
    let a = rt.state_matrix().unwrap();
    let rn = rt.state_names();
    let idx = |n: &str| rn.iter().position(|m| m == n).unwrap();
    let mut gap: f64 = 0.0;
    for (i, ni) in names.iter().enumerate() {
        for (j, nj) in names.iter().enumerate() {
            gap = gap.max((h[(i, j)] - a[(idx(ni), idx(nj))]).abs());
        }
    }
    assert!(gap / h.amax() < 1e-12, "gap {gap}");
}

#[test]
fn metrics_equal_the_preset_metrics() {
    let exp = Experiment::default();
    for (layout, expr, dev) in [
        (Layout::S1, S1, vec![("k", 1.68e5), ("c", 1.82e4)]),
        (
            Layout::S2,
            S2,
            vec![("k", 4.01e6), ("c", 1.71e4), ("b", 459.5)],
        ),
    ] {
        let mut p = GearParams::default();
        for (n, v) in &dev {
            p.set(n, *v);
        }
        let want = exp.evaluate(&p, layout).unwrap();
        let via_trait = exp
            .evaluate_of(preset(layout, &p).unwrap().as_ref())
            .unwrap();
        let got = exp.evaluate_of(&runtime(expr, &dev)).unwrap();
        for (a, b, what) in [
            (want.psi_peak, got.psi_peak, "psi_peak"),
            (want.t_settle.unwrap(), got.t_settle.unwrap(), "t_settle"),
            (want.second_peak, got.second_peak, "second_peak"),
            (want.lambda_max, got.lambda_max, "lambda_max"),
            (want.v1_max, got.v1_max, "v1_max"),
            (want.psi_peak, via_trait.psi_peak, "psi_peak (preset)"),
        ] {
            assert!(
                (a - b).abs() <= 1e-12 * a.abs(),
                "{layout} {what}: {a} vs {b}"
            );
        }
    }
}

#[test]
fn other_devices_derive_and_respond() {
    // Derivable today: a Maxwell element (ε gets a massless internal node) and a damper ∥
    // inerter (ε second-order without a spring). Their responses must be finite and the
    // parameters exactly the names in the expression.
    for (expr, names) in [
        ("spring(k) + damper(c)", vec!["k", "c"]),
        ("damper(c) | inerter(b)", vec!["c", "b"]),
    ] {
        let m = RuntimeGear::new(expr).unwrap();
        assert_eq!(m.device_params(), names.as_slice());
        let r = Experiment::default().evaluate_of(&m).unwrap();
        assert!(r.psi_peak.is_finite() && r.psi_peak > 0.0, "{expr}: {r:?}");
    }
}

#[test]
fn bad_devices_and_values_are_named() {
    // The example device: its node mass matrix is singular (an inerter between two
    // massless nodes), yet it derives since the reduction changes coordinates: 7 gear states
    // + max(deg N, deg D) = 3 of K(s) = c s (k + b s²) / (b s² + c s + k).
    let g = RuntimeGear::new("(spring(k) | inerter(b)) + damper(c)").unwrap();
    assert_eq!(g.state_count(), 10);
    let o = shimmy(&[
        "simulate",
        "--device",
        "(spring(k) | inerter(b)) + damper(c)",
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let e = RuntimeGear::new("spring(k) | valve(c)").unwrap_err();
    assert!(e.to_string().contains("column 13"), "{e}");
    let e = RuntimeGear::new("spring(psi)").unwrap_err();
    assert!(e.to_string().contains("'psi'"), "{e}");

    let mut m = RuntimeGear::new(S1).unwrap();
    let e = m.set("kk", 1.0).unwrap_err().to_string();
    assert!(e.contains("kk") && e.contains("`k`"), "{e}");
    assert!(m.set("c", -1.0).unwrap_err().to_string().contains("`c`"));
    assert!(
        m.set("k", f64::NAN)
            .unwrap_err()
            .to_string()
            .contains("`k`")
    );
}

fn assert_answer_or_error(cases: &[(&str, f64)]) {
    let exp = Experiment::default();
    for &(name, v) in cases {
        let mut m = RuntimeGear::new(S1).unwrap();
        // A value outside the parameter's domain (a negative spring: not passive) is refused
        // when set, and the error names the parameter.
        if let Err(e) = m.set(name, v) {
            let e = e.to_string();
            assert!(e.contains(&format!("`{name}`")), "{name}={v}: {e}");
            continue;
        }
        match exp.evaluate_of(&m) {
            Ok(r) => assert!(r.psi_peak.is_finite(), "{name}={v}: {r:?}"),
            Err(e) => assert!(!e.to_string().is_empty(), "{name}={v}"),
        }
    }
}

#[test]
fn extreme_magnitudes_give_an_answer_or_a_named_error() {
    assert_answer_or_error(&[("c", 1e300), ("V", 1e-300), ("k_psi", 1e-300)]);
}

/// These put an entry near 1e305 into A (ε̇ = −(k + k_ψ) ε / c): the exact propagator refuses
/// a state matrix out of scale (entries beyond 1e±100), so the answer is an error, at once.
#[test]
fn extreme_stiffness_gives_an_answer_or_a_named_error() {
    assert_answer_or_error(&[("c", 1e-300), ("k", 1e300), ("k", -1e300)]);
}

fn shimmy(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_shimmy"))
        .args(args)
        .output()
        .unwrap()
}

fn json(args: &[&str]) -> serde_json::Value {
    let o = shimmy(args);
    assert!(
        o.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    serde_json::from_slice(&o.stdout).unwrap()
}

#[test]
fn cli_device_equals_layout() {
    let sets = [
        "--set", "k=7.16e5", "--set", "c=1.30e4", "--set", "b=144.85",
    ];
    for (layout, expr, n) in [("s1", S1, 4), ("s2", S2, 6)] {
        let mut a = vec!["simulate", "--json", "--layout", layout];
        a.extend(&sets[..n]);
        let want = json(&a);
        let mut d = vec!["simulate", "--json", "--device", expr];
        d.extend(&sets[..n]);
        let got = json(&d);
        assert_eq!(got["expression"], expr);
        assert_eq!(got["device"]["k"], 7.16e5);
        for key in [
            "psi_peak",
            "t_settle",
            "second_peak",
            "lambda_max",
            "v1_max",
            "band",
        ] {
            let (x, y) = (want[key].as_f64().unwrap(), got[key].as_f64().unwrap());
            assert!(
                (x - y).abs() <= 1e-12 * x.abs(),
                "{layout} {key}: {x} vs {y}"
            );
        }
    }
    let st = json(&[
        "stability",
        "--json",
        "--device",
        S1,
        "--speed-range",
        "1:150",
    ]);
    let sl = json(&[
        "stability",
        "--json",
        "--layout",
        "s1",
        "--speed-range",
        "1:150",
    ]);
    assert_eq!(st["status"], sl["status"]);
}

#[test]
fn cli_device_optimise_equals_layout_optimise() {
    let want = json(&["optimise", "--json", "--layout", "s1"]);
    let got = json(&["optimise", "--json", "--device", S1]);
    assert_eq!(got["feasible"], true);
    // Same start, bounds and variables, and evaluations equal to ~1e-16: the optimisers take
    // the same path; 1e-12 allows the last digits of their arithmetic to differ.
    for key in ["k", "c", "psi_peak", "t_settle", "second_peak"] {
        let (x, y) = (want[key].as_f64().unwrap(), got[key].as_f64().unwrap());
        assert!((x - y).abs() <= 1e-12 * x.abs(), "{key}: {x} vs {y}");
    }
    let part = json(&["optimise", "--json", "--device", S1, "--vary", "c=1e3:1e5"]);
    assert_eq!(part["device"]["k"], 1.85e5, "k is not varied");
}

#[test]
fn cli_errors_are_one_line_naming_the_item() {
    for (args, needle) in [
        (
            vec!["simulate", "--layout", "s1", "--set", "b=-5"],
            "'b' (inertance) is not in layout 's1'",
        ),
        (
            vec!["simulate", "--device", S1, "--set", "b=1"],
            "unknown parameter 'b'",
        ),
        (
            vec!["optimise", "--device", S1, "--vary", "q=1:2"],
            "--vary 'q' is not a parameter of the device",
        ),
        // A gear parameter is not the device's to vary (it optimised k_psi before, issue 21).
        (
            vec!["optimise", "--device", S1, "--vary", "k_psi=1e3:1e8"],
            "--vary 'k_psi' is not a parameter of the device 'spring(k) | damper(c)' (its parameters: k, c)",
        ),
        (
            vec!["optimise", "--device", S1, "--vary", "c=5:1"],
            "--vary 'c=5:1'",
        ),
        // The scale check works on the run-time model too and names the parameter (issue 13).
        (
            vec!["simulate", "--device", S1, "--set", "k=6.45e305"],
            "parameter 'k' = 6.450e305 out of the range",
        ),
    ] {
        let o = shimmy(&args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        assert!(
            err.contains(needle) && err.lines().count() == 1,
            "{args:?}: {err}"
        );
    }
}

#[test]
fn element_values_outside_their_domain_and_gear_names_are_refused_at_their_column() {
    // Each of these ran with exit 0 before (issue 21: psi_peak 167 996 rad for damper(-c), a
    // rigid spring for -1e400, the gear's own k_psi varied, `spring(V)` hanging).
    for (device, needle) in [
        (
            "damper(-c)",
            "device expression, column 1: damper value -7.4e3 is outside its domain: a damper must be positive (> 0)",
        ),
        (
            "spring(-1000) | damper(c)",
            "device expression, column 1: spring value -1e3 is outside its domain: a spring must be nonnegative (>= 0)",
        ),
        (
            "spring(-1e400)",
            "device expression, column 9: `1e400` is not a finite number",
        ),
        (
            "spring(k) | damper(0)",
            "device expression, column 13: damper value 0e0 is outside its domain",
        ),
        (
            "spring(k) | damper(0x10)",
            "device expression, column 20: `0x10` is not a plain decimal",
        ),
        (
            "spring(7400u8) | damper(c)",
            "device expression, column 8: `7400u8` is not a plain decimal",
        ),
        (
            "spring(k_psi) | damper(c)",
            "device expression, column 8: device parameter `k_psi` is a parameter of the gear; choose another name",
        ),
        (
            "spring(V)",
            "device parameter `V` is a parameter of the gear",
        ),
        ("spring(k) + node(t) + damper(c)", "`t` is time"),
    ] {
        let o = shimmy(&["simulate", "--device", device]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{device}: {err}");
        assert!(
            err.contains(needle) && err.lines().count() == 1,
            "{device}: {err}"
        );
    }
    // The rule holds whenever values change: an expression pushed out of its domain by --set.
    let o = shimmy(&[
        "simulate",
        "--device",
        "spring(k) | damper(c - 7000)",
        "--set",
        "c=6000",
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("device expression, column 13: damper value -1e3 is outside its domain"),
        "{err}"
    );
    // ... and on the model itself, which is left unchanged by the refused set.
    let mut m = RuntimeGear::new("spring(k) | damper(c - 7000)").unwrap();
    assert!(m.set("c", 6000.0).is_err());
    assert_eq!(m.get("c"), Some(7400.0));
    assert!(m.set("c", 7100.0).is_ok());
}

#[test]
fn twenty_thousand_minus_signs_are_an_error_not_a_crash() {
    // Exit 134 (stack overflow) before the depth guard.
    let device = format!("spring({}k) | damper(c)", "-".repeat(20_000));
    let o = shimmy(&["simulate", "--device", &device]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("expression nested deeper than 200 levels"),
        "{err}"
    );
}

/// max Re λ of `m` at speed `v` without its eigenvalue of least modulus, by nalgebra's Schur
/// form of the unbalanced state matrix (not the solver's balanced eigenvalue path), and that
/// least modulus relative to the spectral radius.
fn independent_max_re_without_the_zero(m: &RuntimeGear, v: f64) -> (f64, f64) {
    let mut m = m.clone();
    m.set("V", v).unwrap();
    let mut ev: Vec<nalgebra::Complex<f64>> = m
        .state_matrix()
        .unwrap()
        .complex_eigenvalues()
        .iter()
        .copied()
        .collect();
    ev.sort_by(|a, b| a.norm().total_cmp(&b.norm()));
    let rho = ev.last().unwrap().norm();
    let zero = ev.remove(0).norm() / rho;
    (
        ev.iter().map(|z| z.re).fold(f64::NEG_INFINITY, f64::max),
        zero,
    )
}

#[test]
fn a_neutral_mode_is_not_read_as_crossings_and_the_real_boundary_is_found() {
    // `damper(c) + inerter(b)`: the node between them is a free coordinate (its position
    // enters no equation), a zero eigenvalue at every speed. Its round-off sign read as 6 986
    // "crossings", a critical speed of 31.114 m/s and a scan stopped at 31 m/s (issue 21).
    let m = RuntimeGear::new("damper(c) + inerter(b)").unwrap();
    let scan = shimmy::study::stability::stability_scan_of(&m, (1.0, 150.0)).unwrap();
    assert!(scan.complete, "{}", scan.status);
    assert_eq!(scan.neutral_modes, 1, "{}", scan.status);
    assert!(
        scan.status
            .contains("neutral mode (zero eigenvalue) present"),
        "{}",
        scan.status
    );
    assert_eq!(scan.crossings.len(), 1, "{:?}", scan.crossings);
    let c = scan.crossings[0];
    // The boundary the issue bracketed by hand: 31.010-31.015 m/s; the gear is unstable below.
    assert!(
        (31.010..31.015).contains(&c.speed) && !c.becomes_unstable,
        "{c:?}"
    );
    // Independently (nalgebra, unbalanced): the zero is a zero at every speed tried (far below
    // the scan's 1e-7 relative tolerance), and the other modes change sign across the crossing
    // found (0.005 m/s either side: the brackets the issue gives, well above round-off).
    for v in [1.0, 31.0, 150.0] {
        let (_, zero) = independent_max_re_without_the_zero(&m, v);
        assert!(zero < 1e-12, "V = {v}: |lambda_min| / rho = {zero:e}");
    }
    let (below, _) = independent_max_re_without_the_zero(&m, c.speed - 0.005);
    let (above, _) = independent_max_re_without_the_zero(&m, c.speed + 0.005);
    assert!(
        below > 0.0 && above < 0.0,
        "below {below:e}, above {above:e}"
    );
}
