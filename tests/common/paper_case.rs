//! The paper's optimisation of one case from the default device, shared by the tests that
//! check its result (`paper_tables.rs`) and its certified refinement (`refine_kkt.rs`).

use shimmy::device_opt::{self, DeviceOptSettings};
use shimmy::experiment::Experiment;
use shimmy::gear::GearParams;
use shimmy::paper::Case;
use shimmy::study;

/// Runs the paper's optimisation of `case` on the shipped gear from the default device; the
/// second-peak bound of a † case is the paper's † device's second peak on this gear.
pub fn optimise(case: Case) -> (device_opt::DeviceOptimum, Option<f64>) {
    let exp = Experiment::default();
    let g = GearParams::default();
    let bound = case.is_dagger().then(|| {
        exp.psi(&study::paper_device(case).fitted_to(&g), case.layout())
            .unwrap()
            .second_peak
    });
    let settings = DeviceOptSettings {
        second_peak_max: bound,
        ..Default::default()
    };
    let r = device_opt::optimise_device(
        &g,
        case.layout(),
        study::paper_device(Case::Default),
        &exp,
        &settings,
    )
    .unwrap();
    (r, bound)
}
