//! The exact-path cost evaluation against a frozen copy of itself (issue 11, item 4: "the
//! metrics unchanged to 1e-10 against today's propagator on 1 000 seeded random devices").
//!
//! `common/frozen_exact.rs` is `evaluate_response_exact` as it was before the hot path was
//! rewritten; here both run on 1 000 seeded random devices of the hand-written Fokker gear
//! (half S1 spring ∥ damper, 8 states; half S2 spring ∥ damper ∥ inerter, 9 states) with the
//! paper's experiment, plus three targeted cases (the default device, a response that never
//! leaves the band, one that does not settle within the window) and one input that both must
//! reject. Run with `--nocapture` to see the largest deviation of each field.
//!
//! Device parameters are log-uniform over the study's default bounds (src/study/device_opt.rs):
//! k ∈ [10³, 10⁸] N m/rad, c ∈ [10², 10⁶] N m s/rad, b ∈ [1, 10⁴] kg m².

#[path = "../common/frozen_exact.rs"]
mod frozen_exact;
use crate::common::gear;

use gear::{ALPHA, Gear, PSI};
use nalgebra::SMatrix;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use solver::metrics::PAPER_WINDOW;
use solver::{
    ExactSettings, ResponseMetrics, ResponseSpec, Settling, SolverError, evaluate_response_exact,
    max_real_part,
};

/// The bound, absolute for times (s) and relative to the peak for output values (rad).
/// Both paths evaluate the same mathematics (Φ = e^{Bh} to round-off, the same Taylor
/// polynomials, events refined by Newton to 10⁻¹³ s); a rewrite changes only round-off in Φ and
/// the order of operations, which moves the metrics by ~10⁻¹³, so 10⁻¹⁰ leaves room for
/// round-off and none for a changed algorithm (a missed or extra event moves a time by a
/// fraction of a period, ~10⁻², and a value by a fraction of the peak).
const TOL: f64 = 1e-10;

/// The test fails if fewer random cases than this were compared (both paths succeeded).
const MIN_COMPARED: usize = 900;

/// Study bounds (src/study/device_opt.rs defaults).
const K_BOUNDS: (f64, f64) = (1e3, 1e8);
const C_BOUNDS: (f64, f64) = (1e2, 1e6);
const B_BOUNDS: (f64, f64) = (1.0, 1e4);

fn log_uniform(rng: &mut ChaCha8Rng, (lo, hi): (f64, f64)) -> f64 {
    rng.random_range(lo.ln()..hi.ln()).exp()
}

/// Largest deviation of each compared field and where it occurred.
struct Deviations {
    fields: Vec<(&'static str, &'static str, f64, String)>,
}

impl Deviations {
    fn new() -> Self {
        let fields = [
            ("peak", "rel"),
            ("peak_value", "rel"),
            ("second_peak", "rel"),
            ("final_value", "rel"),
            ("peak_time", "s"),
            ("second_peak_time", "s"),
            ("settling time", "s"),
            ("t_end", "s"),
        ];
        Self {
            fields: fields
                .iter()
                .map(|&(n, u)| (n, u, 0.0, String::new()))
                .collect(),
        }
    }

    fn record(&mut self, field: &str, dev: f64, case: &str) {
        let f = self
            .fields
            .iter_mut()
            .find(|f| f.0 == field)
            .expect("known field");
        if dev > f.2 || (dev.is_nan() && !f.2.is_nan()) {
            f.2 = dev;
            f.3 = case.to_string();
        }
    }

    fn print(&self) {
        println!("largest deviation new vs frozen (tolerance {TOL:e}):");
        for (name, unit, dev, case) in &self.fields {
            let at = if case.is_empty() { "-" } else { case };
            println!("  {name:<17} {dev:>10.3e} {unit:<3}  at {at}");
        }
    }
}

/// Compares the new metrics `m` with the frozen `f`; returns the mismatches and records the
/// deviations.
fn compare(
    m: &ResponseMetrics,
    f: &ResponseMetrics,
    case: &str,
    dev: &mut Deviations,
) -> Vec<String> {
    let mut bad = Vec::new();
    // Output values relative to the frozen peak (the metrics' scale); with a zero peak every
    // value is zero and the deviation is taken as absolute.
    let scale = if f.peak > 0.0 { f.peak } else { 1.0 };
    let mut value = |name: &'static str, a: f64, b: f64, bad: &mut Vec<String>| {
        let d = (a - b).abs() / scale;
        dev.record(name, d, case);
        if d.is_nan() || d > TOL {
            bad.push(format!(
                "{case}: {name} {a:e} vs frozen {b:e} (rel. dev {d:e})"
            ));
        }
    };
    value("peak", m.peak, f.peak, &mut bad);
    value("peak_value", m.peak_value, f.peak_value, &mut bad);
    value("second_peak", m.second_peak, f.second_peak, &mut bad);
    value("final_value", m.final_value, f.final_value, &mut bad);
    let mut time = |name: &'static str, a: f64, b: f64, bad: &mut Vec<String>| {
        let d = (a - b).abs();
        dev.record(name, d, case);
        if d.is_nan() || d > TOL {
            bad.push(format!(
                "{case}: {name} {a:e} vs frozen {b:e} s (dev {d:e})"
            ));
        }
    };
    time("peak_time", m.peak_time, f.peak_time, &mut bad);
    time("t_end", m.t_end, f.t_end, &mut bad);
    match (m.second_peak_time, f.second_peak_time) {
        (Some(a), Some(b)) => time("second_peak_time", a, b, &mut bad),
        (None, None) => {}
        (a, b) => bad.push(format!("{case}: second_peak_time {a:?} vs frozen {b:?}")),
    }
    match (m.settling, f.settling) {
        (Settling::Settled { time: a }, Settling::Settled { time: b }) => {
            time("settling time", a, b, &mut bad)
        }
        (Settling::AlwaysWithinBand, Settling::AlwaysWithinBand)
        | (Settling::NotSettled, Settling::NotSettled) => {}
        (a, b) => bad.push(format!("{case}: settling {a:?} vs frozen {b:?}")),
    }
    if m.extremum_count != f.extremum_count {
        bad.push(format!(
            "{case}: extremum_count {} vs frozen {}",
            m.extremum_count, f.extremum_count
        ));
    }
    if m.status != f.status {
        bad.push(format!(
            "{case}: status {:?} vs frozen {:?}",
            m.status, f.status
        ));
    }
    if m.band != f.band {
        bad.push(format!("{case}: band {} vs frozen {}", m.band, f.band));
    }
    bad
}

/// The outcome of one case.
enum Outcome {
    /// Both succeeded: the mismatches (empty if equal), whether bit-identical, and the frozen
    /// metrics.
    Compared(Vec<String>, bool, ResponseMetrics),
    /// Both rejected the input with the same error.
    BothErr(SolverError),
    /// They disagree on success or on the error.
    Disagree(String),
}

fn run_case<const N: usize>(
    a: &SMatrix<f64, N, N>,
    spec: &ResponseSpec<N>,
    case: &str,
    dev: &mut Deviations,
) -> Outcome {
    let settings = ExactSettings::default();
    let new = evaluate_response_exact(a, spec, &settings);
    let frozen = frozen_exact::evaluate_response_exact(a, spec, &settings);
    match (new, frozen) {
        (Ok(m), Ok(f)) => {
            let bad = compare(&m, &f, case, dev);
            Outcome::Compared(bad, m == f, f)
        }
        (Err(e), Err(g)) if e == g => Outcome::BothErr(e),
        (n, f) => Outcome::Disagree(format!("{case}: new {n:?} vs frozen {f:?}")),
    }
}

fn paper_s1() -> ResponseSpec<8> {
    ResponseSpec::<8>::paper(PSI, ALPHA).unwrap()
}

fn paper_s2() -> ResponseSpec<9> {
    ResponseSpec::<9>::paper(PSI, ALPHA).unwrap()
}

#[test]
fn exact_metrics_equal_the_frozen_evaluation_on_1000_random_devices() {
    let started = std::time::Instant::now();
    let mut rng = ChaCha8Rng::seed_from_u64(0x0011_0004);
    let mut dev = Deviations::new();
    let (mut compared, mut identical, mut unstable) = (0, 0, 0);
    // How the frozen responses settle, and how many have an overshoot: the coverage.
    let (mut settled, mut not_settled, mut within, mut overshoot) = (0, 0, 0, 0);
    let mut both_err = Vec::new();
    let mut failures = Vec::new();
    let mut steps = Vec::new();
    for i in 0..1000 {
        let g = Gear {
            k: log_uniform(&mut rng, K_BOUNDS),
            c: log_uniform(&mut rng, C_BOUNDS),
            ..Gear::default()
        };
        // b is drawn for every case so that the stream does not depend on the parity.
        let b = log_uniform(&mut rng, B_BOUNDS);
        let settings = ExactSettings::default();
        let (outcome, growth, n) = if i % 2 == 0 {
            let a = g.state_matrix();
            let case = format!("#{i} S1 k={:.4e} c={:.4e}", g.k, g.c);
            let n = frozen_exact::grid_steps(&a, PAPER_WINDOW, &settings);
            (
                run_case(&a, &paper_s1(), &case, &mut dev),
                max_real_part(&a),
                n,
            )
        } else {
            let a = g.state_matrix_s2(b);
            let case = format!("#{i} S2 k={:.4e} c={:.4e} b={b:.4e}", g.k, g.c);
            let n = frozen_exact::grid_steps(&a, PAPER_WINDOW, &settings);
            (
                run_case(&a, &paper_s2(), &case, &mut dev),
                max_real_part(&a),
                n,
            )
        };
        if let Ok(n) = n {
            steps.push(n);
        }
        match outcome {
            Outcome::Compared(bad, same_bits, f) => {
                match f.settling {
                    Settling::Settled { .. } => settled += 1,
                    Settling::NotSettled => not_settled += 1,
                    Settling::AlwaysWithinBand => within += 1,
                }
                overshoot += usize::from(f.second_peak_time.is_some());
                compared += 1;
                identical += usize::from(same_bits);
                unstable += usize::from(growth.is_ok_and(|r| r > 0.0));
                failures.extend(bad);
            }
            Outcome::BothErr(e) => both_err.push(format!("#{i}: {e}")),
            Outcome::Disagree(msg) => failures.push(msg),
        }
    }
    println!(
        "random devices: {compared} of 1000 compared ({unstable} of them unstable, \
         {identical} bit-identical), {} rejected by both, {} mismatches; {:.2} s",
        both_err.len(),
        failures.len(),
        started.elapsed().as_secs_f64()
    );
    println!(
        "  frozen responses: {settled} settled, {not_settled} not settled, {within} always \
         within the band, {overshoot} with a second peak"
    );
    steps.sort_unstable();
    if let (Some(lo), Some(hi)) = (steps.first(), steps.last()) {
        println!(
            "  grid steps n: {lo} to {hi}, median {}",
            steps[steps.len() / 2]
        );
    }
    for e in &both_err {
        println!("  rejected by both: {e}");
    }
    dev.print();
    assert!(
        failures.is_empty(),
        "{} mismatches, first ones:\n{}",
        failures.len(),
        failures[..failures.len().min(20)].join("\n")
    );
    assert!(
        compared >= MIN_COMPARED,
        "only {compared} of 1000 random cases were compared (both paths succeeded); \
         at least {MIN_COMPARED} are needed"
    );
}

/// Asserts the outcome of a targeted case is a clean comparison and returns the frozen metrics.
fn targeted<const N: usize>(
    a: &SMatrix<f64, N, N>,
    spec: &ResponseSpec<N>,
    case: &str,
) -> ResponseMetrics {
    let mut dev = Deviations::new();
    match run_case(a, spec, case, &mut dev) {
        Outcome::Compared(bad, _, f) => {
            println!("{case}:");
            dev.print();
            assert!(bad.is_empty(), "{}", bad.join("\n"));
            f
        }
        Outcome::BothErr(e) => panic!("{case}: both rejected the input: {e}"),
        Outcome::Disagree(msg) => panic!("{msg}"),
    }
}

#[test]
fn default_device_matches_the_frozen_evaluation() {
    let f = targeted(
        &Gear::default().state_matrix(),
        &paper_s1(),
        "default S1 device",
    );
    // The case exercises every field: an overshoot, several extrema, a settling time.
    assert!(matches!(f.settling, Settling::Settled { .. }), "{f:?}");
    assert!(f.second_peak > 0.0 && f.extremum_count > 2, "{f:?}");
}

#[test]
fn response_inside_the_band_matches_the_frozen_evaluation() {
    // A very stiff, heavily damped device; the paper's α(0) still drives ψ past the band
    // through the torsional stiffness k_ψ, so x₀ is scaled until the peak is half the band.
    let a = Gear {
        k: K_BOUNDS.1,
        c: C_BOUNDS.1,
        ..Gear::default()
    }
    .state_matrix();
    let mut spec = paper_s1();
    let paper_peak = frozen_exact::evaluate_response_exact(&a, &spec, &ExactSettings::default())
        .unwrap()
        .peak;
    assert!(paper_peak > spec.band, "paper peak {paper_peak}");
    spec.x0 *= 0.5 * spec.band / paper_peak;
    let f = targeted(&a, &spec, "stiff device, x0 scaled into the band");
    assert_eq!(f.settling, Settling::AlwaysWithinBand, "{f:?}");
    assert!(f.peak > 0.0 && f.peak < spec.band, "{f:?}");
}

#[test]
fn unsettled_response_matches_the_frozen_evaluation() {
    // The default device settles at 0.044 s; its main peak is at 0.031 s, so a 0.03 s window
    // ends with |ψ| near the peak, far outside the band.
    let mut spec = paper_s1();
    spec.window = 0.03;
    let f = targeted(
        &Gear::default().state_matrix(),
        &spec,
        "default device, 0.03 s window",
    );
    assert_eq!(f.settling, Settling::NotSettled, "{f:?}");
}

#[test]
fn both_reject_dynamics_too_fast_for_the_window() {
    // An inertance of 10⁻⁶ kg m² puts a real mode at about −c/b = −7·10⁹ s⁻¹: the 0.5 s window
    // would need more than 10⁸ exact steps.
    let a = Gear::default().state_matrix_s2(1e-6);
    let mut dev = Deviations::new();
    match run_case(&a, &paper_s2(), "b = 1e-6", &mut dev) {
        Outcome::BothErr(SolverError::DynamicsTooFast { .. }) => {}
        Outcome::BothErr(e) => panic!("unexpected error {e}"),
        Outcome::Compared(..) => panic!("both accepted b = 1e-6"),
        Outcome::Disagree(msg) => panic!("{msg}"),
    }
}
