//! On the linear Fokker 100 gear (the tests' hand copy), the Hopf speeds found by equilibrium
//! continuation equal the stability scan's crossings.

use crate::common::gear::Gear;
use nalgebra::DMatrix;
use solver::continuation::{
    EquilibriumEventKind, EquilibriumSettings, Location, ParamSystem, continue_equilibria,
};
use solver::{ScanSettings, scan_stability};

/// x′ = A(V) x with the exact Jacobian A(V).
struct LinearGear;

impl ParamSystem for LinearGear {
    fn dim(&self) -> usize {
        8
    }
    fn rhs(&self, x: &[f64], v: f64, out: &mut [f64]) {
        let a = Gear {
            v,
            ..Gear::default()
        }
        .state_matrix();
        let y = a * nalgebra::SVector::<f64, 8>::from_column_slice(x);
        out.copy_from_slice(y.as_slice());
    }
    fn jacobian(&self, _x: &[f64], v: f64, out: &mut DMatrix<f64>) {
        let a = Gear {
            v,
            ..Gear::default()
        }
        .state_matrix();
        out.copy_from_slice(a.as_slice());
    }
}

#[test]
fn hopf_speeds_of_the_linear_gear_equal_the_scan_crossings() {
    let range = (1.0, 2000.0);
    let scan = scan_stability(
        |v| {
            Gear {
                v,
                ..Gear::default()
            }
            .state_matrix()
        },
        range.0,
        range.1,
        &ScanSettings::default(),
    )
    .unwrap();
    let settings = EquilibriumSettings {
        initial_step: 0.5,
        max_step: 10.0,
        ..Default::default()
    };
    let branch = continue_equilibria(&LinearGear, &[0.0; 8], range.0, range, &settings).unwrap();
    let hopf: Vec<f64> = branch
        .events
        .iter()
        .filter_map(|e| match (&e.kind, &e.location) {
            (EquilibriumEventKind::Hopf(h), Location::Located { .. }) => Some(h.param),
            _ => None,
        })
        .collect();
    let crossings: Vec<f64> = scan.crossings.iter().map(|c| c.at).collect();
    println!("scan crossings {crossings:?}\nHopf speeds    {hopf:?}");
    assert!(!crossings.is_empty());
    assert_eq!(hopf.len(), crossings.len(), "{:?}", branch.events);
    for (h, c) in hopf.iter().zip(&crossings) {
        // The criterion: equal to 1e-8 (relative; both are converged to 1e-10).
        assert!((h - c).abs() <= 1e-8 * c, "Hopf {h} vs crossing {c}");
    }
}
