//! The Fokker 100 gear (docs/model.md) built at run time with model-spec: the one copy of the
//! gear that model-spec's tests share (they cannot use the root crate, whose spec text
//! `src/gear/fokker100-device.shimmy` is the product's; the root test
//! `tests/it/runtime_device.rs` checks that both give the same state matrix on S1 and S2).
//!
//! - [`fokker`]: the default/S1 (`inerter = false`) and S2 (`inerter = true`) layouts, every
//!   parameter at 1.0 (tests pass their own values);
//! - [`fokker_device`]: the shipped parameter set [`GEAR`], a yaw torque input `Mz` on ψ and
//!   an optional device between ε and the ground.

#![allow(dead_code)]

use model_spec::network::{Device, Network, Terminal};
use model_spec::spec::{ElementKind, Origin, Spec, Tyre, ex};

/// The parameter names of the S1/S2 layouts, in declaration order (gear, then k, c, b).
pub const NAMES: [&str; 26] = [
    "I_psi_tot",
    "m1",
    "e",
    "s",
    "f_a",
    "f_a1",
    "I_phi",
    "m_f",
    "I_yb",
    "r",
    "C_Fa",
    "C_Ma",
    "sigma",
    "a",
    "F_z0",
    "c_psi",
    "c_phi",
    "k_v",
    "k_psi",
    "k_phi",
    "tau1",
    "zeta_n",
    "V",
    "k",
    "c",
    "b",
];

/// The shipped parameter set of the gear (src/gear/compiled.rs), then the yaw torque input.
pub const GEAR: [(&str, f64); 24] = [
    ("I_psi_tot", 72.2315939306741),
    ("m1", 578.9498055237244),
    ("e", 0.02874251606728535),
    ("s", 0.6428572012080882),
    ("f_a", 1.0),
    ("f_a1", 1.4591492732145386),
    ("I_phi", 47.00753974592669),
    ("m_f", 312.0948735740018),
    ("I_yb", 11.139723950199873),
    ("r", 0.4352122184211337),
    ("C_Fa", 2201717.222391141),
    ("C_Ma", 11034.458005578434),
    ("sigma", 0.3732179389176278),
    ("a", 0.15774941111723714),
    ("F_z0", 80044.53702872769),
    ("c_psi", 1.06e3),
    ("c_phi", 540.0),
    ("k_v", 8.64e5),
    ("k_psi", 6.45e5),
    ("k_phi", 2.15e6),
    ("tau1", 72.0),
    ("zeta_n", 0.05),
    ("V", 50.0),
    ("Mz", 0.0),
];

/// Device parameter values: k_i, c_i, b_i near the paper's S2 device, all different.
pub fn device_value(name: &str) -> f64 {
    let i: f64 = name[1..].parse().unwrap();
    match &name[..1] {
        "k" => 2.0e5 * (1.0 + 0.37 * i),
        "c" => 8.0e3 * (1.0 + 0.29 * i),
        "b" => 150.0 * (1.0 + 0.41 * i),
        _ => unreachable!(),
    }
}

/// The S1 (`inerter = false`) or S2 (`inerter = true`) layout, every parameter at 1.0.
pub fn fokker(inerter: bool) -> Spec {
    let mut device = vec![Device::Spring(ex("k")), Device::Damper(ex("c"))];
    if inerter {
        device.push(Device::Inerter(ex("b")));
    }
    let params: Vec<(&str, f64)> = NAMES.iter().map(|&n| (n, 1.0)).collect();
    gear(&params, Some(Device::Parallel(device)), false)
}

/// The gear at [`GEAR`] with the yaw torque input `Mz`; with `device`,
/// `network psi to ground: spring(k_psi) + node(eps) + (device)`, its parameters
/// `device_params` declared after the gear's at [`device_value`].
pub fn fokker_device(device: Option<(&Device, &[String])>) -> Spec {
    let mut params: Vec<(&str, f64)> = GEAR.to_vec();
    if let Some((_, names)) = device {
        params.extend(names.iter().map(|n| (n.as_str(), device_value(n))));
    }
    gear(&params, device.map(|(d, _)| d.clone()), true)
}

/// The gear with `params` declared in this order, an optional device between ε and the
/// ground and, with `yaw_torque`, the force `Mz` on ψ (`Mz` must be among `params`).
pub fn gear(params: &[(&str, f64)], device: Option<Device>, yaw_torque: bool) -> Spec {
    let mut s = Spec::new("Fokker");
    for &(n, v) in params {
        s.param(n, v);
    }
    s.derived("Omega", "V / r").unwrap();
    s.coords(&["psi", "eta", "phi"]);
    s.add(ElementKind::Mass {
        m: ex("I_psi_tot"),
        on: ex("psi"),
    });
    s.add(ElementKind::Coupling {
        m: ex("m1 * e * f_a"),
        a: ex("psi"),
        b: ex("eta"),
    });
    s.add(ElementKind::Mass {
        m: ex("I_phi"),
        on: ex("phi + f_a1 * eta"),
    });
    s.add(ElementKind::Modal {
        coord: "eta".into(),
        coord_origin: Origin(0),
        mass: ex("m_f"),
        omega: ex("tau1"),
        zeta: ex("zeta_n"),
    });
    s.add(ElementKind::Spring {
        k: ex("k_phi"),
        on: ex("phi"),
    });
    s.add(ElementKind::Spring {
        k: ex("2 * k_v"),
        on: ex("s / 2 * (f_a1 * eta + phi)"),
    });
    s.add(ElementKind::Damper {
        c: ex("c_psi"),
        on: ex("psi"),
    });
    s.add(ElementKind::Damper {
        c: ex("c_phi"),
        on: ex("phi"),
    });
    s.add(ElementKind::Gyroscopic {
        g: ex("2 * I_yb * Omega"),
        a: ex("psi"),
        w: ex("f_a1 * eta + phi"),
    });
    s.add(ElementKind::Tyre(Tyre {
        state: "alpha".into(),
        count: Some(ex("2")),
        relaxation: Some(ex("sigma")),
        speed: Some(ex("V")),
        half_contact: Some(ex("a")),
        lateral: Some((ex("C_Fa"), ex("(f_a + r * f_a1) * eta + r * phi + e * psi"))),
        aligning: Some((ex("C_Ma"), ex("psi"))),
        lateral_force: None,
        aligning_moment: None,
    }));
    if yaw_torque {
        s.add(ElementKind::Force {
            value: ex("Mz"),
            coord: "psi".into(),
            coord_origin: Origin(0),
        });
    }
    if let Some(d) = device {
        s.add(ElementKind::Network(Network {
            from: Terminal::Expr(ex("psi")),
            to: Terminal::Ground,
            device: Device::Series(vec![
                Device::Spring(ex("k_psi")),
                Device::Node("eps".into(), Origin(0)),
                d,
            ]),
        }));
    }
    s
}
