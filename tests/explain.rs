//! `shimmy explain`: the modal decomposition against the exact propagator, the energy budget
//! against the generated model's own energies and its balance, the admittance against its
//! closed form, and the command's files and errors.

use nalgebra::{Complex, SVector};
use shimmy::cli::explain::{S2_EXPRESSION, paper_subject};
use shimmy::experiment::Experiment;
use shimmy::explain::admittance::admittance;
use shimmy::explain::energy::budget;
use shimmy::explain::modes::breakdown;
use shimmy::gear::{Fokker100S1, Fokker100S1Params, Fokker100S2, Fokker100S2Params, GearParams};
use shimmy::paper::Case;
use std::process::{Command, Output};

fn shimmy(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_shimmy"))
        .args(args)
        .output()
        .expect("the shimmy binary runs")
}

/// Σ of the modal terms equals ψ(t) of the exact propagator at 501 sampled times, to 1e-9 of
/// ψ_peak (both are exact up to round-off; κ(V) ≤ 1e5 bounds the modal sum's round-off to
/// ~1e-11), and the shares of ψ_peak sum to 1.
#[test]
fn modal_shares_sum_to_the_exact_response() {
    let exp = Experiment::default();
    for case in [Case::Default, Case::S1, Case::S2] {
        let s = paper_subject(case, &GearParams::default()).unwrap();
        let b = breakdown(s.model.as_ref(), &exp).unwrap();
        let h = exp.time_history_of(s.model.as_ref(), 501).unwrap();
        let psi = h.signal("psi").unwrap();
        for (t, y) in h.t().iter().zip(psi) {
            let modal = b.psi_at(*t);
            assert!(
                (modal - y).abs() <= 1e-9 * b.psi_peak,
                "{case:?} t = {t}: modal {modal} vs exact {y}"
            );
        }
        let shares: f64 = b.modes.iter().map(|m| m.peak_share).sum();
        assert!(
            (shares - 1.0).abs() < 1e-9,
            "{case:?}: shares sum to {shares}"
        );
        let l2: f64 = b.modes.iter().map(|m| m.l2_share).sum();
        assert!((l2 - 1.0).abs() < 1e-12);
    }
}

/// The stored energy at the window's end equals the generated model's kinetic + potential
/// energy (derived by the macro from the spec's T and V, not from the budget's formulas) at
/// the exact final state, to 1e-9 relative; and the balance E(T) − E(0) = W_tyre − D holds to
/// 1e-6 of the tyre's work (Simpson's rule on 20 001 samples; its error is far smaller).
#[test]
fn the_energy_budget_balances_and_matches_the_generated_energies() {
    let exp = Experiment::default();
    for case in [Case::Default, Case::S1, Case::S2] {
        let s = paper_subject(case, &GearParams::default()).unwrap();
        let e = budget(s.model.as_ref(), &s.device, &exp).unwrap();
        assert!(e.stored_initial == 0.0, "α(0) alone stores no energy");
        assert!(
            e.residual.abs() <= 1e-6 * e.tyre_work.abs(),
            "{case:?}: residual {} of tyre work {}",
            e.residual,
            e.tyre_work
        );
        assert!(e.device_dampers > 0.0 && e.c_psi > 0.0 && e.tyre_work > 0.0);
        let h = exp.time_history_of(s.model.as_ref(), 3).unwrap();
        let x = &h.sample(h.len() - 1).unwrap();
        let generated = match case {
            Case::S2 => {
                let mut p = Fokker100S2Params::default();
                for n in ["k", "c", "b"] {
                    p.set(n, s.model.get(n).unwrap()).unwrap();
                }
                let m = Fokker100S2::new(p).unwrap();
                let x = SVector::<f64, 9>::from_column_slice(x);
                m.kinetic_energy(&x) + m.potential_energy(&x)
            }
            _ => {
                let mut p = Fokker100S1Params::default();
                for n in ["k", "c"] {
                    p.set(n, s.model.get(n).unwrap()).unwrap();
                }
                let m = Fokker100S1::new(p).unwrap();
                let x = SVector::<f64, 8>::from_column_slice(x);
                m.kinetic_energy(&x) + m.potential_energy(&x)
            }
        };
        assert!(
            (generated - e.stored_final).abs() <= 1e-9 * generated.abs(),
            "{case:?}: generated {generated} vs budget {}",
            e.stored_final
        );
    }
}

/// Y(jω) = k/(jω) + c + jωb for S2's parallel network, and the series rule for a damper in
/// series with an inerter: 1/Y = 1/c + 1/(jωb).
#[test]
fn admittance_matches_its_closed_form() {
    let (k, c, b) = (2.9e6, 1.5e4, 318.71);
    let value = |n: &str| match n {
        "k" => Some(k),
        "c" => Some(c),
        "b" => Some(b),
        _ => None,
    };
    let s2 = shimmy::gear::device::parse(S2_EXPRESSION).unwrap();
    let series = shimmy::gear::device::parse("damper(c) + inerter(b)").unwrap();
    for w in [0.1, 10.0, 77.0, 1e4] {
        let y = admittance(&s2.device, &value, w);
        let expected = Complex::new(c, w * b - k / w);
        assert!((y - expected).norm() <= 1e-12 * expected.norm(), "ω = {w}");
        let y = admittance(&series.device, &value, w);
        let expected = (Complex::new(1.0 / c, 0.0) + Complex::new(0.0, -1.0 / (w * b))).inv();
        assert!(
            (y - expected).norm() <= 1e-12 * expected.norm(),
            "series ω = {w}"
        );
    }
}

#[test]
fn explain_writes_its_report_and_figures() {
    let dir = std::env::temp_dir().join(format!("shimmy-explain-{}", std::process::id()));
    let d = dir.display().to_string();
    let o = shimmy(&["explain", "--device", "spring(k) + damper(c)", "--out", &d]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let md = std::fs::read_to_string(dir.join("explain.md")).unwrap();
    assert!(md.contains("## The finding"), "{md}");
    assert!(md.contains("The inerter changes the mode that sets ψ_peak"));
    // A series device is not a parallel combination: its energy split is refused, said so.
    assert!(md.contains("Energy budget not computed"), "{md}");
    for f in [
        "admittance_magnitude.svg",
        "admittance_phase.svg",
        "psi_modes_default.svg",
        "psi_modes_s1.svg",
        "psi_modes_s2.svg",
        "psi_modes_given.svg",
    ] {
        assert!(dir.join(f).exists(), "{f}");
    }
}

#[test]
fn explain_rejects_bad_values_by_name() {
    let o = shimmy(&[
        "explain",
        "--layout",
        "s2",
        "--set",
        "b=-1",
        "--out",
        "/tmp/shimmy-explain-bad",
    ]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("'b'") && !err.contains("panicked"), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
}
