//! Extreme magnitudes (1e±300 and the gear parameters that used to hang nalgebra's balancing)
//! give a clear error or a correct answer in bounded time, never a hang.
//!
//! Each case runs on its own thread and the test waits at most `LIMIT` for it: before the guard
//! these inputs looped for ever inside `balance_parlett_reinsch`, so a regression fails here
//! instead of hanging the test run.

use crate::common;

use std::sync::mpsc;
use std::time::Duration;

use common::gear::Gear;
use nalgebra::SMatrix;
use solver::guard::{MAX_ENTRY, MIN_ENTRY};
use solver::{
    ExactPropagator, ExactSettings, ScanSettings, SolverError, eigenvalues, scan_stability,
};

/// Generous wall-clock limit for one case (each takes microseconds when it terminates).
const LIMIT: Duration = Duration::from_secs(20);

fn bounded<T: Send + 'static>(what: &str, f: impl FnOnce() -> T + Send + 'static) -> T {
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(f());
    });
    rx.recv_timeout(LIMIT)
        .unwrap_or_else(|_| panic!("{what}: no answer within {LIMIT:?} (hang)"))
}

/// (parameter name, gear with that parameter set to an extreme value)
fn extreme_gears() -> Vec<(&'static str, Gear)> {
    let g = Gear::default();
    vec![
        ("k=1e160", Gear { k: 1e160, ..g }),
        ("c=1e-200", Gear { c: 1e-200, ..g }),
        ("c_fa=1e200", Gear { c_fa: 1e200, ..g }),
        ("sigma=1e-308", Gear { sigma: 1e-308, ..g }),
        ("k=1e300", Gear { k: 1e300, ..g }),
        ("i_psi=1e-300", Gear { i_psi: 1e-300, ..g }),
        ("v=1e308", Gear { v: 1e308, ..g }),
    ]
}

#[test]
fn extreme_gear_parameters_are_refused_by_eigenvalues_and_exact_propagation() {
    for (what, gear) in extreme_gears() {
        let a = gear.state_matrix();
        let ev = bounded(what, move || eigenvalues(&a));
        assert!(
            matches!(
                ev,
                Err(SolverError::StateMatrixEntryTooLarge { .. }
                    | SolverError::StateMatrixEntryTooSmall { .. }
                    | SolverError::NonFiniteStateMatrix { .. })
            ),
            "{what}: eigenvalues gave {ev:?}"
        );
        let prop = bounded(what, move || {
            ExactPropagator::new(&a, 0.5, &ExactSettings::default()).map(|_| ())
        });
        assert!(
            matches!(
                prop,
                Err(SolverError::StateMatrixEntryTooLarge { .. }
                    | SolverError::StateMatrixEntryTooSmall { .. }
                    | SolverError::NonFiniteStateMatrix { .. })
            ),
            "{what}: propagator gave {prop:?}"
        );
    }
}

#[test]
fn the_error_names_the_entry_and_its_magnitude() {
    let mut a = SMatrix::<f64, 3, 3>::identity();
    a[(1, 2)] = -1e160;
    let e = eigenvalues(&a).unwrap_err();
    assert_eq!(
        e,
        SolverError::StateMatrixEntryTooLarge {
            row: 1,
            col: 2,
            value: -1e160
        }
    );
    let text = e.to_string();
    assert!(
        text.contains("1e160") && text.contains("row 1, column 2"),
        "{text}"
    );
    a[(1, 2)] = 1e-300;
    assert!(matches!(
        eigenvalues(&a),
        Err(SolverError::StateMatrixEntryTooSmall { row: 1, col: 2, .. })
    ));
}

#[test]
fn fast_but_in_scale_dynamics_say_the_dynamics_are_too_fast_not_window() {
    // k = 1e50 gives entries ~1e48: eigenvalues are computable, exact propagation over 0.5 s
    // would need ~1e24 steps. The error used to name the `window` setting.
    let a = Gear {
        k: 1e50,
        ..Gear::default()
    }
    .state_matrix();
    let r = bounded("k=1e50", move || {
        ExactPropagator::new(&a, 0.5, &ExactSettings::default()).map(|_| ())
    });
    match r {
        Err(SolverError::DynamicsTooFast {
            norm,
            window,
            steps,
        }) => {
            assert_eq!(window, 0.5);
            assert!(norm > 1e20 && steps > 1e8, "norm {norm}, steps {steps}");
            let text = SolverError::DynamicsTooFast {
                norm,
                window,
                steps,
            }
            .to_string();
            assert!(
                text.contains("too fast") && !text.contains("`window`"),
                "{text}"
            );
        }
        other => panic!("expected DynamicsTooFast, got {other:?}"),
    }
    let ev = bounded("k=1e50 eigenvalues", move || eigenvalues(&a));
    assert!(ev.is_ok(), "{ev:?}");
}

#[test]
fn entries_at_the_limits_terminate() {
    // The guard's bounds must themselves be safe for balancing and QR: a matrix that mixes
    // entries of magnitude MAX_ENTRY and MIN_ENTRY (ratio 1e200) is processed in bounded time.
    let mut a = SMatrix::<f64, 4, 4>::zeros();
    a[(0, 1)] = MAX_ENTRY;
    a[(1, 0)] = -MIN_ENTRY;
    a[(2, 3)] = MAX_ENTRY;
    a[(3, 2)] = -MAX_ENTRY;
    a[(1, 2)] = MIN_ENTRY;
    a[(3, 0)] = -MAX_ENTRY;
    for i in 0..4 {
        a[(i, i)] = -MIN_ENTRY;
    }
    let ev = bounded("limits: eigenvalues", move || eigenvalues(&a));
    // Either a spectrum or a typed error, but never NaN.
    if let Ok(ev) = ev {
        assert!(ev.iter().all(|z| z.re.is_finite() && z.im.is_finite()));
    }
    let p = bounded("limits: propagator", move || {
        ExactPropagator::new(&a, 0.5, &ExactSettings::default()).map(|_| ())
    });
    assert!(
        matches!(p, Err(SolverError::DynamicsTooFast { .. })),
        "{p:?}"
    );
}

#[test]
fn scans_over_extreme_ranges_and_parameters_end_with_an_error_or_a_status() {
    // stability --speed-range 1:1e308: at high speed the matrix leaves the guard's range; the
    // scan must say so (a status) rather than hang.
    let r = bounded("scan 1:1e308", || {
        scan_stability(
            |v| {
                Gear {
                    v,
                    ..Gear::default()
                }
                .state_matrix()
            },
            1.0,
            1e308,
            &ScanSettings::default(),
        )
    });
    let scan = r.expect("a scan over a valid range returns a result");
    assert!(!scan.is_complete(), "{:?}", scan.status);
    let r = bounded("scan sigma=1e-308", || {
        scan_stability(
            |v| {
                Gear {
                    v,
                    sigma: 1e-308,
                    ..Gear::default()
                }
                .state_matrix()
            },
            1.0,
            1e4,
            &ScanSettings::default(),
        )
    });
    let scan = r.expect("scan result");
    assert!(!scan.is_complete(), "{:?}", scan.status);
}
