//! `shimmy explain`: the modal decomposition against the exact propagator, the energy budget
//! against the generated model's own energies and its balance, the admittance against its
//! closed form, and the command's files and errors.

use nalgebra::{Complex, SVector};
use shimmy::cli::explain::{S2_EXPRESSION, paper_subject};
use shimmy::experiment::Experiment;
use shimmy::explain::admittance::admittance;
use shimmy::explain::energy::budget;
use shimmy::explain::modes::breakdown;
use shimmy::gear::model::GearModel;
use shimmy::gear::runtime::RuntimeGear;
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

/// Devices that are not a parallel combination of single elements: series nodes that are
/// states (a damper or inerter touches them) and nodes the reduction eliminates (springs only:
/// ε itself for a lone spring). The balance E(T) − E(0) = W_tyre − D closes to 1e-6 of the
/// tyre's work (Simpson's error is below 1e-9 of the integrals, see `energy::SAMPLES`; the
/// 1e-6 allows the stored energy's round-off near the window's end), and the stored energy at
/// the window's end matches the derivation's own kinetic and potential energies (after
/// elimination) to 1e-9.
#[test]
fn the_energy_budget_balances_for_any_network() {
    let exp = Experiment::default();
    for (expr, has_damper) in [
        ("spring(k) + damper(c)", true),
        ("spring(k) | damper(c) + inerter(b)", true),
        ("(spring(k) | inerter(b)) + damper(c) | damper(c2)", true),
        ("spring(k1) + spring(k2) | damper(c)", true),
        ("spring(k)", false),
        // A group joined only by an inerter, whose common motion only stiffness reaches: the
        // derivation changes coordinates and eliminates the pivot.
        ("inerter(b) + spring(k)", false),
    ] {
        let m = RuntimeGear::new(expr).unwrap();
        let (device, _) = {
            let d = shimmy::gear::device::parse(expr).unwrap();
            (d.device, d.params)
        };
        let e = budget(&m, &device, &exp).unwrap_or_else(|err| panic!("{expr}: {err}"));
        assert!(
            e.residual.abs() <= 1e-6 * e.tyre_work.abs(),
            "{expr}: residual {} of tyre work {}",
            e.residual,
            e.tyre_work
        );
        assert_eq!(
            e.device_dampers > 0.0,
            has_damper,
            "{expr}: {}",
            e.device_dampers
        );
        let stored = derived_energy(&m, &exp);
        assert!(
            (stored - e.stored_final).abs() <= 1e-9 * stored.abs(),
            "{expr}: derivation {stored} vs budget {}",
            e.stored_final
        );
    }
}

/// T + V at the window's end from the reduced model's symbolic energies: coordinates from
/// their states, velocities of first-order coordinates from their rate equations.
fn derived_energy(m: &RuntimeGear, exp: &Experiment) -> f64 {
    use model_spec::expr::{Expr, Sym};
    let r = m.reduced();
    let h = exp.time_history_of(m, 3).unwrap();
    let x = h.sample(h.len() - 1).unwrap();
    let a = m.state_matrix().unwrap();
    let ax: Vec<f64> = (0..x.len())
        .map(|i| (0..x.len()).map(|j| a[(i, j)] * x[j]).sum())
        .collect();
    let base: Vec<f64> = r.system.params[..r.system.n_base]
        .iter()
        .map(|p| m.get(&p.name).unwrap())
        .collect();
    let params = r.system.param_values(&base);
    let value = |s: &Sym| -> Option<Expr> {
        Some(Expr::from_f64(match *s {
            Sym::Param(i) => params[i as usize],
            Sym::Coord(i, 0) => x[r.state_of[i as usize][0].expect("a kept coordinate")],
            Sym::Coord(i, 1) => {
                let [q, v] = r.state_of[i as usize];
                v.map_or_else(|| ax[q.expect("a kept coordinate")], |v| x[v])
            }
            _ => return None,
        }))
    };
    let t = r.kinetic.subst(&value).as_const().unwrap().to_f64();
    let v = r.potential.subst(&value).as_const().unwrap().to_f64();
    t + v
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
    // Every device's energy budget is computed, the series one too.
    assert!(!md.contains("Energy budget not computed"), "{md}");
    assert!(
        md.contains("### With this tool's optima") && md.contains("### With the paper's optima")
    );
    for f in [
        "admittance_magnitude.svg",
        "admittance_phase.svg",
        "psi_modes_default.svg",
        "psi_modes_s1.svg",
        "psi_modes_s2.svg",
        "psi_modes_s1opt.svg",
        "psi_modes_s2opt.svg",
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
