//! The Fokker 100 gear of the default/S1 (`inerter = false`) and S2 (`inerter = true`)
//! layouts built at run time with model-spec, shared by fokker_equations.rs and sensitivity.rs.

use model_spec::network::{Device, Network, Terminal};
use model_spec::spec::{ElementKind, Origin, Spec, Tyre, ex};

/// The parameter names (all set to 1.0 in the spec; tests pass their own values).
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

/// The gear spec; with `inerter`, the S2 device `spring(k) | damper(c) | inerter(b)`.
pub fn fokker(inerter: bool) -> Spec {
    let mut s = Spec::new("Fokker");
    for n in NAMES {
        s.param(n, 1.0);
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
    }));
    let mut device = vec![Device::Spring(ex("k")), Device::Damper(ex("c"))];
    if inerter {
        device.push(Device::Inerter(ex("b")));
    }
    s.add(ElementKind::Network(Network {
        from: Terminal::Expr(ex("psi")),
        to: Terminal::Ground,
        device: Device::Series(vec![
            Device::Spring(ex("k_psi")),
            Device::Node("eps".into(), Origin(0)),
            Device::Parallel(device),
        ]),
    }));
    s
}
