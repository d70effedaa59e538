//! A new device on the built-in Fokker 100 gear, compiled by `model!`, optimised by the study.
//!
//! The device: a spring in series with a damper ∥ inerter between ε and the ground. Adding it
//! takes the spec below and one registry line (`compiled_gear_model!`); everything after that
//! is the study API every topology shares.
//!
//! Run: `cargo run --release --example new_device`.

use shimmy::gear::model::{Compiled, GearModel};
use shimmy::study::device_opt::{DeviceOptSettings, Vary, optimise_model};
use shimmy::study::experiment::Experiment;

shimmy::fokker100! {
    /// The Fokker 100 gear with spring + (damper ∥ inerter).
    Fokker100SpringInerter,
    device_params {
        k = 1.85e5 [N m/rad] "device spring",
        c = 7.40e3 [N m s/rad] positive "device damper",
        b = 100.0 [kg m^2] positive "device inerter",
    }
    device { spring(k) + (damper(c) | inerter(b)) }
}

// The registry line: puts the generated model behind `GearModel`.
shimmy::compiled_gear_model!(Fokker100SpringInerter, Fokker100SpringInerterParams);

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let model = Compiled::<Fokker100SpringInerter>::new()?;
    let experiment = Experiment::default();
    let settings = DeviceOptSettings::default();
    let start = experiment.evaluate_of(&model)?;
    println!("{}: {} states", model.name(), model.state_count());
    println!(
        "start:   psi_peak {:.5} rad, t_settle {:?} s",
        start.psi_peak, start.t_settle
    );

    let vary = [
        Vary::new("k", (1e4, 1e8)),
        Vary::new("c", (1e2, 1e6)),
        Vary::new("b", (1.0, 1e4)),
    ];
    let best = optimise_model(&model, &vary, &experiment, &settings)?;
    for (name, value) in &best.values {
        println!("  {name} = {value:.4e}");
    }
    println!(
        "optimum: psi_peak {:.5} rad, t_settle {:?} s ({}, {} evaluations)",
        best.metrics.psi_peak,
        best.metrics.t_settle,
        if best.feasible {
            "feasible"
        } else {
            "INFEASIBLE"
        },
        best.evaluations
    );
    Ok(())
}
