//! `calibrate`: recovering a known parameter set, and fitting the paper's reported numbers.

use shimmy::calibration::{self, CalibrationSettings, Config, Quantity, Target, UNKNOWNS, Unknown};
use shimmy::experiment::Experiment;
use shimmy::gear::GearParams;
use shimmy::paper::{Case, Reported};

fn unknown(name: &str) -> Unknown {
    *UNKNOWNS.iter().find(|u| u.name == name).unwrap()
}

#[test]
fn recovers_a_known_set_from_its_own_synthetic_metrics() {
    let exp = Experiment::default();
    let start = GearParams::default();
    // The "true" set: three well-determined unknowns (docs/model.md) moved by 5–15 %.
    let truth = GearParams {
        I_psi_tot: start.I_psi_tot * 1.10,
        sigma: start.sigma * 0.92,
        I_phi: start.I_phi * 1.15,
        ..start
    };
    // Smooth metrics of the truth on the five reported devices: ψ_peak and the second peak.
    let mut targets = Vec::new();
    for case in Case::ALL {
        for quantity in [Quantity::PsiPeak, Quantity::SecondPeak] {
            let mut t = Target {
                label: format!("{case:?} {quantity:?}"),
                config: Config::case(case),
                quantity,
                reported: Reported {
                    value: 0.0,
                    resolution: 1e-6,
                },
            };
            t.reported.value = calibration::measure(&truth, &t, &exp).unwrap();
            targets.push(t);
        }
    }
    let settings = CalibrationSettings {
        unknowns: vec![unknown("I_psi_tot"), unknown("sigma"), unknown("I_phi")],
        targets,
        ..Default::default()
    };
    let c = calibration::calibrate(&start, &exp, &settings).unwrap();
    for name in ["I_psi_tot", "sigma", "I_phi"] {
        let (got, want) = (c.params.get(name).unwrap(), truth.get(name).unwrap());
        // Noise-free data of an identifiable subset: the fit must land on the truth to 1e-6
        // relative (the metrics are root-found to ~1e-12, far below that).
        assert!(
            ((got - want) / want).abs() < 1e-6,
            "{name}: {got} vs {want} ({})",
            c.status
        );
    }
}

#[test]
fn fits_the_paper_no_worse_than_the_starting_point() {
    let exp = Experiment::default();
    let start = GearParams::default();
    let c = calibration::calibrate(&start, &exp, &CalibrationSettings::default()).unwrap();
    let before = calibration::total_squared_misfit(&c.start_fits);
    let after = calibration::total_squared_misfit(&c.fits);
    eprintln!(
        "{:22} {:>9} {:>9} {:>7}",
        "target", "paper", "fitted", "misfit"
    );
    for f in &c.fits {
        eprintln!(
            "{:22} {:>9.5} {:>9.5} {:>+7.2}",
            f.label,
            f.paper,
            f.ours.unwrap(),
            f.misfit.unwrap()
        );
    }
    eprintln!(
        "total squared misfit {before:.4} -> {after:.4} ({})",
        c.status
    );
    assert!(
        after <= before,
        "calibration worsened the fit: {before} -> {after}"
    );
    // docs/model.md reports a best total of 11 for its starting point; ours must be no larger.
    assert!(before <= 11.0 && after <= 11.0);
    // Every unknown stays within docs/model.md's physical bounds.
    for u in &CalibrationSettings::default().unknowns {
        let v = c.params.get(u.name).unwrap();
        assert!(
            v >= u.lower && v <= u.upper,
            "{} = {v} outside [{}, {}]",
            u.name,
            u.lower,
            u.upper
        );
    }
}

#[test]
fn bad_calibration_input_is_named() {
    let exp = Experiment::default();
    let settings = CalibrationSettings {
        unknowns: vec![Unknown {
            name: "Omega",
            lower: 1.0,
            upper: 2.0,
        }],
        ..Default::default()
    };
    let e = calibration::calibrate(&GearParams::default(), &exp, &settings).unwrap_err();
    assert!(e.to_string().contains("Omega"), "{e}");
    let settings = CalibrationSettings {
        unknowns: vec![Unknown {
            name: "sigma",
            lower: 0.5,
            upper: 1.0,
        }],
        ..Default::default()
    };
    let e = calibration::calibrate(&GearParams::default(), &exp, &settings).unwrap_err();
    assert!(e.to_string().contains("sigma"), "{e}");
}
