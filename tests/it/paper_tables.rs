//! Regression tests against the paper's reported numbers (docs/model.md, "Reported results").
//!
//! The gear is the shipped parameter set (`GearParams::default()`, documented in
//! PARAMETERS.md). Where that set reproduces a reported number within its printed rounding the
//! test asks for rounding; where it does not, the test asks for the residual documented for the
//! set in PARAMETERS.md — never looser than 3 % on ψ_peak and 3 ms on t_settle.

use crate::paper_case;
use paper_case::optimise;
use shimmy::device_opt::Device;
use shimmy::experiment::Experiment;
use shimmy::gear::{GearParams, Layout};
use shimmy::paper::{self, Case, REPORTED};
use shimmy::study;
use solver::optimise::{self, Problem, RefineSettings, Space, Variable};

/// The residuals PARAMETERS.md documents for the shipped set where it misses the paper's
/// rounding: (case, ψ_peak residual [rad], t_settle residual [s]). `None`: within rounding.
const DOCUMENTED: [(Case, Option<f64>, Option<f64>); 5] = [
    (Case::Default, None, None),
    (Case::S1, None, Some(0.0006)),
    (Case::S2, Some(0.00008), None),
    (Case::S1Dagger, None, None),
    (Case::S2Dagger, Some(0.0001), None),
];

fn gear() -> GearParams {
    GearParams::default()
}

#[test]
fn documented_residuals_are_within_the_issue_bounds() {
    for (case, psi, t) in DOCUMENTED {
        let r = paper::reported(case);
        if let Some(psi) = psi {
            assert!(
                psi <= 0.03 * r.psi_peak.value,
                "{case:?}: ψ residual {psi} exceeds 3 %"
            );
        }
        if let Some(t) = t {
            assert!(t <= 0.003, "{case:?}: t_settle residual {t} exceeds 3 ms");
        }
    }
}

#[test]
fn reported_devices_reproduce_the_reported_peaks_and_settling_times() {
    let exp = Experiment::default();
    for (row, (case, psi_res, t_res)) in REPORTED.iter().zip(DOCUMENTED) {
        assert_eq!(row.case, case);
        let p = study::paper_device(case).fitted_to(&gear());
        let m = exp.evaluate(&p, case.layout()).unwrap();
        let t = m.t_settle.expect("every reported device settles");
        match psi_res {
            None => assert!(
                row.psi_peak.within_rounding(m.psi_peak),
                "{case:?}: ψ_peak {} does not round to {}",
                m.psi_peak,
                row.psi_peak.value
            ),
            Some(res) => assert!(
                (m.psi_peak - row.psi_peak.value).abs() <= res,
                "{case:?}: ψ_peak {} is more than the documented {res} from {}",
                m.psi_peak,
                row.psi_peak.value
            ),
        }
        match t_res {
            None => assert!(
                row.t_settle.within_rounding(t),
                "{case:?}: t_settle {t} does not round to {}",
                row.t_settle.value
            ),
            Some(res) => assert!(
                (t - row.t_settle.value).abs() <= res,
                "{case:?}: t_settle {t} is more than the documented {res} from {}",
                row.t_settle.value
            ),
        }
    }
}

#[test]
fn default_lambda_max_is_17_53_percent() {
    let m = Experiment::default()
        .evaluate(&gear(), Layout::Default)
        .unwrap();
    // Printed as 17.53 %: within rounding of the last digit.
    assert!(
        paper::LAMBDA_MAX.within_rounding(m.lambda_max),
        "Λ_max = {}",
        m.lambda_max
    );
}

#[test]
fn optimised_devices_meet_the_constraints_and_beat_the_papers_devices() {
    let exp = Experiment::default();
    let mut peaks = Vec::new();
    for case in [Case::S1, Case::S2, Case::S1Dagger, Case::S2Dagger] {
        let (r, bound) = optimise(case);
        assert!(r.feasible, "{case:?}: no feasible device found");
        let t = r.metrics.t_settle.expect("settles");
        assert!(t <= paper::T_SETTLE_MAX, "{case:?}: t_settle {t}");
        if let Some(b) = bound {
            assert!(
                r.metrics.second_peak <= b,
                "{case:?}: second peak {} > {b}",
                r.metrics.second_peak
            );
        }
        // No worse than the paper's device on the same gear (an exact comparison: both are
        // our model's numbers) ...
        let theirs = exp
            .psi(&study::paper_device(case).fitted_to(&gear()), case.layout())
            .unwrap()
            .peak;
        assert!(
            r.metrics.psi_peak <= theirs,
            "{case:?}: ours {} > paper's device {theirs}",
            r.metrics.psi_peak
        );
        // ... and no worse than the paper's printed optimum, up to rounding or, where the
        // shipped set misses that, its documented residual on that number.
        let row = paper::reported(case);
        let slack = DOCUMENTED
            .iter()
            .find(|d| d.0 == case)
            .and_then(|d| d.1)
            .unwrap_or(row.psi_peak.half_unit());
        assert!(
            r.metrics.psi_peak <= row.psi_peak.value + slack,
            "{case:?}: ours {} worse than the paper's {}",
            r.metrics.psi_peak,
            row.psi_peak.value
        );
        peaks.push((case, r.metrics.psi_peak, r.metrics.second_peak));
    }
    let default = exp.evaluate(&gear(), Layout::Default).unwrap();
    let get = |c: Case| peaks.iter().find(|p| p.0 == c).copied().unwrap();
    // S2 beats S1 beats the default (Table 2), and likewise with the † restriction (Table 3).
    assert!(get(Case::S2).1 < get(Case::S1).1 && get(Case::S1).1 < default.psi_peak);
    assert!(
        get(Case::S2Dagger).1 < get(Case::S1Dagger).1 && get(Case::S1Dagger).1 < default.psi_peak
    );
    // The unconstrained optima raise the second peak, S2 most (Figure 7).
    assert!(
        get(Case::S1).2 > default.second_peak,
        "S1 second peak not raised"
    );
    assert!(
        get(Case::S2).2 > get(Case::S1).2,
        "S2 does not raise the second peak most"
    );
}

#[test]
fn halving_the_wheel_distance_improves_psi_peak_by_about_3_33_percent() {
    let exp = Experiment::default();
    let g = gear();
    let nominal = exp.psi(&g, Layout::Default).unwrap().peak;
    let half = exp
        .psi(&GearParams { s: 0.5 * g.s, ..g }, Layout::Default)
        .unwrap()
        .peak;
    // The paper's 3.33 % is (0.015 − 0.0145)/0.015 from printed values: ours must round to
    // 0.0145 (so the improvement over 0.015 lies in [3.0, 3.67] %), and halving s must help.
    assert!(
        paper::Reported {
            value: 0.0145,
            resolution: 0.0001
        }
        .within_rounding(half),
        "ψ_peak at t_s* = 0.5: {half}"
    );
    assert!(half < nominal);
}

#[test]
fn reducing_the_trail_improves_psi_peak_by_up_to_about_14_percent() {
    let exp = Experiment::default();
    let g = gear();
    let peak = |scale: f64| {
        exp.psi(
            &GearParams {
                e: scale * g.e,
                ..g
            },
            Layout::Default,
        )
        .unwrap()
        .peak
    };
    let nominal = peak(1.0);
    // Every reduction of e, down to removing it, improves ψ_peak ...
    for i in 0..10 {
        let scale = 0.1 * i as f64;
        assert!(
            peak(scale) < nominal,
            "t_e* = {scale}: {} ≥ {nominal}",
            peak(scale)
        );
    }
    // ... and removing it gives the paper's "up to 14.0 %" below 0.015 rad, i.e. 0.0129 rad
    // within rounding (docs/model.md reads the bound at t_e* = 0). Note that on this gear ψ_peak is
    // not monotone in e: its minimum lies near t_e* = 0.5 (PARAMETERS.md).
    let removed = peak(0.0);
    assert!(
        paper::Reported {
            value: 0.0129,
            resolution: 0.0001
        }
        .within_rounding(removed),
        "ψ_peak at t_e* = 0: {removed}"
    );
}

/// The device problem of S1 as a plain optimiser problem (for the refinement property).
struct S1Problem {
    exp: Experiment,
    gear: GearParams,
}

impl Problem for S1Problem {
    fn num_constraints(&self) -> usize {
        1
    }
    fn evaluate(&mut self, x: &[f64], c: &mut [f64]) -> f64 {
        let p = Device {
            k: x[0],
            c: x[1],
            b: 0.0,
        }
        .fitted_to(&self.gear);
        let m = self.exp.psi(&p, Layout::S1).unwrap();
        c[0] = (m.settling_time().unwrap_or(0.5) - 0.110) / 0.110;
        m.peak
    }
}

#[test]
fn refinement_never_worsens_a_pattern_search_optimum() {
    let space = Space::new(vec![
        Variable::log("k", 1e3, 1e8),
        Variable::log("c", 1e2, 1e6),
    ])
    .unwrap();
    let mut problem = S1Problem {
        exp: Experiment::default(),
        gear: gear(),
    };
    // From several starts, including the default device and both paper optima.
    for start in [
        [1.85e5, 7.40e3],
        [1.11e5, 1.44e4],
        [1.43e5, 1.18e4],
        [5e5, 3e3],
        [2e4, 5e4],
    ] {
        let ps =
            optimise::pattern_search(&mut problem, &space, &start, &Default::default()).unwrap();
        let r = optimise::refine(&mut problem, &space, &ps.x, &RefineSettings::default()).unwrap();
        assert!(
            r.max_violation <= ps.max_violation,
            "refine less feasible from {start:?}"
        );
        if ps.max_violation <= 0.0 {
            assert!(
                r.f <= ps.f,
                "refine worsened {} -> {} from {start:?}",
                ps.f,
                r.f
            );
        }
    }
}
