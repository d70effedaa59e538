//! Singular mass and damping matrices from devices: the change of coordinates, its labels,
//! and extreme magnitudes.

use crate::fokker_layouts;

use model_spec::network::Device;
use model_spec::spec::ex;

fn inerter_damper() -> (Device, Vec<String>) {
    // ε —inerter b1— node1 —damper c1— ground: ε and node1 are joined only by the inerter,
    // so M restricted to them is b1 [[1, −1], [−1, 1]], singular with v = (1, 1).
    (
        Device::Series(vec![Device::Inerter(ex("b1")), Device::Damper(ex("c1"))]),
        vec!["b1".into(), "c1".into()],
    )
}

/// The issue's example device, `spring(k_psi) + node(eps) + ((spring(k) | inerter(b)) +
/// damper(c))`: ε's group becomes first order, the inerter's stretch second order, 7 + 3
/// states (impedance (k + b s²) c s / (k + b s² + c s): degree 3 in lowest terms).
#[test]
fn the_issue_example_derives_with_ten_states() {
    let dev = Device::Series(vec![
        Device::Parallel(vec![Device::Spring(ex("k1")), Device::Inerter(ex("b1"))]),
        Device::Damper(ex("c1")),
    ]);
    let names: Vec<String> = ["k1", "b1", "c1"].map(String::from).to_vec();
    let red = model_spec::derive(&fokker_layouts::fokker_device(Some((&dev, &names)))).unwrap();
    assert_eq!(red.states.len(), 10, "{:?}", red.state_names());
    assert_eq!(red.changes.len(), 1);
    assert_eq!(red.system.coords[red.changes[0].pivot].name, "eps");
}

/// Parameters at 1e±300 must not fool the null-space detection: the same structure derives.
#[test]
fn extreme_magnitudes_give_the_same_structure() {
    let (dev, names) = inerter_damper();
    let moderate =
        model_spec::derive(&fokker_layouts::fokker_device(Some((&dev, &names)))).unwrap();
    for (b, c) in [
        (1e300, 1e-300),
        (1e-300, 1e300),
        (1e300, 1e300),
        (1e-300, 1e-300),
    ] {
        let mut spec = fokker_layouts::fokker_device(Some((&dev, &names)));
        for p in spec.params.iter_mut() {
            match p.name.as_str() {
                "b1" => p.default = b,
                "c1" => p.default = c,
                _ => {}
            }
        }
        let red = model_spec::derive(&spec).unwrap();
        assert_eq!(
            red.state_names(),
            moderate.state_names(),
            "b = {b:e}, c = {c:e}"
        );
        assert_eq!(red.changes, moderate.changes);
    }
}
