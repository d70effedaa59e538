//! `shimmy robust`: bad input, the JSON document, and independent checks of the reported
//! robust optimum (the hand-written equations of `tests/common/hand.rs`, not the model under test).

use nalgebra::{DMatrix, SMatrix, SVector};
use serde_json::Value;
use shimmy::gear::{GearParams, Layout};
use shimmy::robust::RobustSettings;
use std::process::{Command, Output};

use crate::hand;

fn shimmy(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_shimmy"))
        .args(args)
        .output()
        .expect("the shimmy binary runs")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn out_dir(name: &str) -> String {
    let d = std::env::temp_dir().join(format!("shimmy-robust-{}-{name}", std::process::id()));
    d.display().to_string()
}

/// One line on stderr naming `needle`, exit code 2, no panic.
fn assert_user_error(o: &Output, needle: &str) {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(2), "stderr: {err}");
    assert!(err.contains(needle), "expected '{needle}' in: {err}");
    assert!(!err.contains("panicked"), "panic: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "one line: {err}");
}

#[test]
fn bad_options_are_one_line_errors_naming_the_option() {
    let dir = out_dir("bad");
    for (arg, value, needle) in [
        ("--speed-range", "80:5", "--speed-range 80:5"),
        ("--speed-range", "5:5", "non-zero width"),
        ("--speed-range", "5", "--speed-range"),
        ("--speed-range", "1e-300:1e300", "1e-300:1e300"),
        ("--speed-range", "nan:5", "finite"),
        ("--speeds", "0", "--speeds 0"),
        ("--speeds", "1", "--speeds 1"),
        ("--speeds", "201", "--speeds 201"),
        ("--min-damping", "-0.1", "--min-damping -0.1"),
        ("--min-damping", "1", "--min-damping 1"),
        ("--degraded", "-1", "--degraded -1"),
        ("--degraded", "0", "--degraded 0"),
        ("--degraded", "1.5", "--degraded 1.5"),
        ("--t-settle-max", "-1", "--t-settle-max"),
        ("--set", "V=1e300", "'V'"),
        ("--set", "c=-5", "'c'"),
    ] {
        let o = shimmy(&[
            "robust", "--layout", "s2", "--quiet", "--out", &dir, arg, value,
        ]);
        assert_user_error(&o, needle);
    }
}

#[test]
fn a_device_without_a_damper_cannot_be_degraded() {
    let o = shimmy(&[
        "robust",
        "--device",
        "spring(k) | inerter(b)",
        "--degraded",
        "0.5",
        "--quiet",
        "--out",
        &out_dir("nodamper"),
    ]);
    assert_user_error(&o, "has no damper");
}

/// A spring alone between ε and the ground never settles the gear: the result is reported
/// INFEASIBLE (feasible false, status infeasible) with exit code 2, never as an optimum.
#[test]
fn a_device_that_cannot_meet_the_constraints_is_reported_infeasible() {
    let dir = out_dir("spring");
    let o = shimmy(&[
        "robust",
        "--device",
        "spring(k)",
        "--json",
        "--quiet",
        "--out",
        &dir,
    ]);
    assert_eq!(o.status.code(), Some(2), "stderr: {}", stderr(&o));
    assert!(stderr(&o).contains("INFEASIBLE"), "{}", stderr(&o));
    let doc: Value = serde_json::from_slice(&o.stdout).expect("JSON on stdout");
    assert_eq!(doc["feasible"], Value::Bool(false));
    assert_eq!(doc["status"], "infeasible");
    let text = shimmy(&["robust", "--device", "spring(k)", "--quiet", "--out", &dir]);
    assert!(
        String::from_utf8_lossy(&text.stdout).starts_with("INFEASIBLE"),
        "the table's first line says INFEASIBLE"
    );
}

/// The gear of the hand-written equations with device (k, c, b) at speed `v`.
fn hand_matrix(layout: Layout, k: f64, c: f64, b: f64, v: f64) -> DMatrix<f64> {
    let p = GearParams {
        k,
        c,
        b,
        V: v,
        ..GearParams::default()
    };
    hand::state_matrix(&p, layout).expect("hand model")
}

/// The smallest damping ratio of `a`'s modes (−Re λ / |λ|), from nalgebra's eigenvalues.
fn min_zeta(a: &DMatrix<f64>) -> f64 {
    a.complex_eigenvalues()
        .iter()
        .map(|l| -l.re / l.norm())
        .fold(f64::INFINITY, f64::min)
}

fn max_re(a: &DMatrix<f64>) -> f64 {
    a.complex_eigenvalues()
        .iter()
        .map(|l| l.re)
        .fold(f64::NEG_INFINITY, f64::max)
}

/// ψ_peak of the hand S2 gear at `v` by exact propagation from α(0) = 0.1 rad.
fn hand_psi_peak(k: f64, c: f64, b: f64, v: f64) -> f64 {
    let a = hand_matrix(Layout::S2, k, c, b, v);
    let a = SMatrix::<f64, 9, 9>::from_iterator(a.iter().copied());
    let names = shimmy::gear::params::state_names(Layout::S2);
    let mut x0 = SVector::<f64, 9>::zeros();
    x0[names.iter().position(|n| *n == "alpha").unwrap()] = 0.1;
    let mut output = SVector::<f64, 9>::zeros();
    output[names.iter().position(|n| *n == "psi").unwrap()] = 1.0;
    let spec = solver::ResponseSpec {
        x0,
        output,
        window: 0.5,
        band: 0.0015,
    };
    solver::evaluate_response_exact(&a, &spec, &solver::ExactSettings::default())
        .unwrap()
        .peak
}

/// The robust S2 optimum over the default problem, checked by independent paths: ψ_peak at
/// every grid speed by the hand-written equations (1e-9 relative: two exact propagations of
/// the same linear system agree to round-off); the damping margin on 400 speeds between the
/// grid points and the degraded device's stability on the same speeds (nalgebra's
/// eigenvalues of the hand matrix); the worst case no worse than any compared device that
/// meets the same constraints; files written.
#[test]
fn the_robust_s2_optimum_holds_up_under_independent_checks() {
    let dir = out_dir("s2");
    let o = shimmy(&[
        "robust", "--layout", "s2", "--json", "--quiet", "--out", &dir,
    ]);
    assert_eq!(o.status.code(), Some(0), "stderr: {}", stderr(&o));
    let doc: Value = serde_json::from_slice(&o.stdout).expect("JSON on stdout");
    assert_eq!(doc["feasible"], Value::Bool(true));
    assert!(["converged", "cut_short"].contains(&doc["status"].as_str().unwrap()));
    let dev = &doc["device"];
    let (k, c, b) = (
        dev["k"].as_f64().unwrap(),
        dev["c"].as_f64().unwrap(),
        dev["b"].as_f64().unwrap(),
    );
    // Physically bounded as the single-speed optimiser.
    assert!((1e3..=1e8).contains(&k) && (1e2..=1e6).contains(&c) && (1.0..=1e4).contains(&b));

    let by_speed = doc["by_speed"].as_array().unwrap();
    assert_eq!(
        by_speed.len(),
        11,
        "10 grid speeds and the design speed 50 m/s"
    );
    let mut worst: (f64, f64) = (0.0, 0.0);
    for p in by_speed {
        let v = p["V"].as_f64().unwrap();
        let psi = p["psi_peak"].as_f64().unwrap();
        let hand = hand_psi_peak(k, c, b, v);
        assert!(
            (psi - hand).abs() <= 1e-9 * hand,
            "V = {v}: {psi} vs hand {hand}"
        );
        if psi > worst.0 {
            worst = (psi, v);
        }
    }
    assert_eq!(doc["worst_psi_peak"].as_f64().unwrap(), worst.0);
    assert_eq!(doc["worst_speed"].as_f64().unwrap(), worst.1);

    // The margin holds between the grid points too, and the degraded device is stable.
    let margin = 0.02;
    for i in 0..=400 {
        let v = 5.0 * (80.0f64 / 5.0).powf(i as f64 / 400.0);
        let z = min_zeta(&hand_matrix(Layout::S2, k, c, b, v));
        assert!(z >= margin, "V = {v}: damping ratio {z} below the margin");
        let g = max_re(&hand_matrix(Layout::S2, k, 0.5 * c, b, v));
        assert!(
            g < 0.0,
            "V = {v}: degraded device unstable (max Re λ = {g})"
        );
    }

    // No compared device that meets the same constraints has a smaller worst case.
    let compared = doc["compared"].as_object().unwrap();
    assert!(compared.contains_key("default") && compared.contains_key("single_speed_s2"));
    for (name, d) in compared {
        if d["feasible"] == Value::Bool(true) {
            assert!(
                worst.0 <= d["worst_psi_peak"].as_f64().unwrap(),
                "{name} is feasible and better"
            );
        }
    }
    assert!(doc["dp5_check"]["agrees"].as_bool().unwrap());
    assert!(doc["dp5_check"]["max_deviation"].as_f64().unwrap() <= 1e-6);
    for f in ["robust.json", "robust_psi_peak.svg"] {
        let path = std::path::Path::new(&dir).join(f);
        assert!(path.exists(), "{f} written");
    }
    let file: Value =
        serde_json::from_str(&std::fs::read_to_string(format!("{dir}/robust.json")).unwrap())
            .unwrap();
    assert_eq!(file, doc, "robust.json is the --json document");
}

/// The settings' limits, at the library level, with extreme magnitudes.
#[test]
fn settings_reject_every_value_out_of_their_documented_range() {
    let ok = RobustSettings::default();
    assert!(ok.validate().is_ok());
    let cases: Vec<RobustSettings> = vec![
        RobustSettings {
            speed_range: (80.0, 5.0),
            ..ok.clone()
        },
        RobustSettings {
            speed_range: (5.0, 5.0),
            ..ok.clone()
        },
        RobustSettings {
            speed_range: (1e-300, 80.0),
            ..ok.clone()
        },
        RobustSettings {
            speed_range: (5.0, 1e300),
            ..ok.clone()
        },
        RobustSettings {
            speed_range: (f64::NAN, 80.0),
            ..ok.clone()
        },
        RobustSettings {
            speeds: 0,
            ..ok.clone()
        },
        RobustSettings {
            speeds: 1,
            ..ok.clone()
        },
        RobustSettings {
            speeds: 201,
            ..ok.clone()
        },
        RobustSettings {
            min_damping: -1e-300,
            ..ok.clone()
        },
        RobustSettings {
            min_damping: 1.0,
            ..ok.clone()
        },
        RobustSettings {
            degraded: Some(0.0),
            ..ok.clone()
        },
        RobustSettings {
            degraded: Some(1.0 + 1e-12),
            ..ok.clone()
        },
        RobustSettings {
            degraded: Some(-1e300),
            ..ok.clone()
        },
        RobustSettings {
            t_settle_max: 1e300 * 1e300,
            ..ok.clone()
        },
    ];
    for s in cases {
        assert!(s.validate().is_err(), "accepted {s:?}");
    }
    // The grid: ends included, the design speed added once.
    let g = ok.grid(50.0);
    assert_eq!(g.len(), 11);
    assert_eq!((g[0], g[10]), (5.0, 80.0));
    assert_eq!(ok.grid(5.0).len(), 10, "an end point is not added twice");
}

/// S1 (spring ∥ damper) has no robust optimum on the shipped gear: the default damper, itself
/// an S1 device, settles 0.3 ms too slowly at the design speed (0.1103 s against 0.110 s), and
/// every S1 device that settles faster there settles slower than the default somewhere above
/// 50 m/s. That `INFEASIBLE` is the problem's, not a weak search's: a 25 × 25 log grid over the
/// whole bounds and a 15 × 15 grid within ±20 % of the default device find no feasible point
/// either, and none with less violation than the optimiser's result.
#[test]
fn the_s1_robust_problem_is_infeasible_by_an_exhaustive_grid_too() {
    use shimmy::experiment::Experiment;
    use shimmy::robust::objective::{Context, evaluate};
    use shimmy::robust::optimise::{Bounded, robust_optimise};
    let settings = RobustSettings::default();
    let gear = GearParams::default();
    let default = shimmy::gear::preset(Layout::Default, &gear).unwrap();
    let ctx = Context::new(default.as_ref(), gear.V, &Experiment::default(), &settings).unwrap();
    let dampers = vec!["c".to_string()];
    let log_grid = |lo: f64, hi: f64, n: usize| -> Vec<f64> {
        (0..n)
            .map(|i| (lo.ln() + (hi / lo).ln() * i as f64 / (n - 1) as f64).exp())
            .collect()
    };
    let (k_lo, k_hi) = settings.spring_bounds;
    let (c_lo, c_hi) = settings.damper_bounds;
    let mut points = Vec::new();
    for k in log_grid(k_lo, k_hi, 25) {
        for c in log_grid(c_lo, c_hi, 25) {
            points.push((k, c));
        }
    }
    for k in log_grid(0.8 * gear.k, 1.2 * gear.k, 15) {
        for c in log_grid(0.8 * gear.c, 1.2 * gear.c, 15) {
            points.push((k, c));
        }
    }
    let mut least = f64::INFINITY;
    for (k, c) in points {
        let m = shimmy::gear::preset(Layout::S1, &GearParams { k, c, ..gear }).unwrap();
        let e = evaluate(m.as_ref(), &dampers, &ctx);
        assert!(!e.feasible, "k = {k:e}, c = {c:e} is feasible: {e:?}");
        least = least.min(e.max_violation());
    }
    let model = shimmy::gear::preset(Layout::S1, &gear).unwrap();
    let vary = [
        Bounded {
            name: "k".into(),
            lo: k_lo,
            hi: k_hi,
        },
        Bounded {
            name: "c".into(),
            lo: c_lo,
            hi: c_hi,
        },
    ];
    let r = robust_optimise(
        model.as_ref(),
        &vary,
        &dampers,
        &[vec![gear.k, gear.c]],
        &ctx,
        &|_| {},
    )
    .unwrap();
    assert!(!r.evaluation.feasible);
    let reached = r.evaluation.max_violation();
    assert!(
        reached > 0.0 && reached <= least,
        "optimiser's violation {reached:e} against the grid's least {least:e}"
    );
}
