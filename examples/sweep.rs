//! A parameter sweep on a gear read from a spec file at run time: the S2 gear of
//! `examples/specs/fokker100-s2.shimmy`, its device damping `c` swept over a decade, each
//! response measured by the paper's experiment.
//!
//! Run: `cargo run --release --example sweep`.

use shimmy::gear::model::GearModel;
use shimmy::gear::spec_file::SpecFileGear;
use shimmy::study::experiment::Experiment;
use std::path::Path;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/specs/fokker100-s2.shimmy");
    let mut model = SpecFileGear::load(&path, "psi")?;
    let experiment = Experiment::default();
    println!("{} states", model.state_count());
    for c in [5e3, 1e4, 1.5e4, 2e4, 5e4] {
        model.set("c", c)?;
        let m = experiment.evaluate_of(&model)?;
        let settle = m.t_settle.map_or_else(
            || "not within the window".to_string(),
            |t| format!("{t:.4} s"),
        );
        println!(
            "c = {c:8.0} N m s/rad: psi_peak {:.5} rad, t_settle {settle}",
            m.psi_peak
        );
    }
    Ok(())
}
