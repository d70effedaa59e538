//! The built-in Fokker 100 gear's parameters by name (docs/model.md, Table 1 and the shipped
//! identified set) and its three device layouts, the presets of one topology family.

use std::fmt;

/// The device layouts of the paper.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Layout {
    /// The default shimmy damper: spring ∥ damper with k = 1.85e5, c = 7.40e3.
    Default,
    /// Layout S1: spring ∥ damper (optimised values).
    S1,
    /// Layout S2: spring ∥ damper ∥ inerter.
    S2,
}

impl Layout {
    /// All layouts, in the paper's order.
    pub const ALL: [Layout; 3] = [Layout::Default, Layout::S1, Layout::S2];

    /// The command-line name of the layout.
    pub fn name(self) -> &'static str {
        match self {
            Layout::Default => "default",
            Layout::S1 => "s1",
            Layout::S2 => "s2",
        }
    }

    /// Whether the device has an inerter (and ε is then a second-order coordinate).
    pub fn has_inerter(self) -> bool {
        self == Layout::S2
    }
}

impl fmt::Display for Layout {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// State names of the default and S1 layouts (8 states, ε first-order).
pub const STATE_NAMES_S1: [&str; 8] = [
    "psi", "eta", "phi", "d_psi", "d_eta", "d_phi", "alpha", "eps",
];
/// State names of the S2 layout (9 states, ε second-order).
pub const STATE_NAMES_S2: [&str; 9] = [
    "psi", "eta", "phi", "eps", "d_psi", "d_eta", "d_phi", "d_eps", "alpha",
];

/// The state names of `layout`, in state-vector order.
pub fn state_names(layout: Layout) -> &'static [&'static str] {
    match layout {
        Layout::Default | Layout::S1 => &STATE_NAMES_S1,
        Layout::S2 => &STATE_NAMES_S2,
    }
}

/// Every parameter of docs/model.md, by its docs/model.md name (SI units, angles in rad).
#[allow(non_snake_case)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GearParams {
    /// Total torsional-yaw moment of inertia I_ψtot (kg m²).
    pub I_psi_tot: f64,
    /// Unsprung mass m₁ (kg).
    pub m1: f64,
    /// Mechanical trail e (m).
    pub e: f64,
    /// Distance between the two wheels s (m).
    pub s: f64,
    /// Lateral mode shape at the bottom of the leg f_a (–).
    pub f_a: f64,
    /// Slope of the lateral mode shape f_a′ (1/m).
    pub f_a1: f64,
    /// Torsional-roll moment of inertia I_φ (kg m²).
    pub I_phi: f64,
    /// Modal mass of the hanging gear m_f (kg).
    pub m_f: f64,
    /// Polar moment of inertia of wheel, tyre and brake I_yb (kg m²).
    pub I_yb: f64,
    /// Loaded tyre radius r (m).
    pub r: f64,
    /// Lateral force slope per tyre C_Fα (N/rad).
    pub C_Fa: f64,
    /// Aligning moment slope per tyre C_Mα (N m/rad).
    pub C_Ma: f64,
    /// Relaxation length σ (m).
    pub sigma: f64,
    /// Half contact length a (m).
    pub a: f64,
    /// Static vertical load per tyre F_z0 (N).
    pub F_z0: f64,
    /// Torsional-yaw damping c_ψ (N m s/rad).
    pub c_psi: f64,
    /// Torsional-roll damping c_φ (N m s/rad).
    pub c_phi: f64,
    /// Vertical tyre stiffness k_v (N/m).
    pub k_v: f64,
    /// Overall torsional-yaw structural stiffness k_ψ (N m/rad).
    pub k_psi: f64,
    /// Torsional-roll structural stiffness k_φ (N m/rad).
    pub k_phi: f64,
    /// First lateral natural frequency τ₁ as an angular frequency (rad/s) (docs/model.md).
    pub tau1: f64,
    /// Relative damping of the lateral mode ζ_n (–).
    pub zeta_n: f64,
    /// Forward speed V (m/s).
    pub V: f64,
    /// Device spring k (N m/rad).
    pub k: f64,
    /// Device damper c (N m s/rad).
    pub c: f64,
    /// Device inerter b (kg m²) (S2 only).
    pub b: f64,
}

impl Default for GearParams {
    /// The spec's defaults (`src/gear/fokker100-device.shimmy`: docs/model.md's Table 1 and
    /// the shipped identified set `data/identified.json`, see PARAMETERS.md) with the default
    /// device of the compiled S1 layout; b = 0 (no inerter).
    fn default() -> Self {
        let d = crate::gear::Fokker100S1Params::default();
        GearParams {
            I_psi_tot: d.I_psi_tot,
            m1: d.m1,
            e: d.e,
            s: d.s,
            f_a: d.f_a,
            f_a1: d.f_a1,
            I_phi: d.I_phi,
            m_f: d.m_f,
            I_yb: d.I_yb,
            r: d.r,
            C_Fa: d.C_Fa,
            C_Ma: d.C_Ma,
            sigma: d.sigma,
            a: d.a,
            F_z0: d.F_z0,
            c_psi: d.c_psi,
            c_phi: d.c_phi,
            k_v: d.k_v,
            k_psi: d.k_psi,
            k_phi: d.k_phi,
            tau1: d.tau1,
            zeta_n: d.zeta_n,
            V: d.V,
            k: d.k,
            c: d.c,
            b: 0.0,
        }
    }
}

impl GearParams {
    /// docs/model.md's Table 1 with docs/model.md's identified starting point
    /// (`data/starting-point.json`, a copy of the project's starting point) for the unknowns,
    /// and the default device: the set docs/model.md's reported numbers were computed on.
    pub fn starting_point() -> Self {
        let mut p = GearParams::default();
        let text = include_str!("../../data/starting-point.json");
        // The file ships with the crate and a unit test checks that every value lands; a name
        // it did not know would be skipped, never mis-assigned.
        if let Ok(serde_json::Value::Object(map)) = serde_json::from_str::<serde_json::Value>(text)
        {
            for (name, value) in map {
                if let Some(v) = value.as_f64() {
                    p.set(&name, v);
                }
            }
        }
        p
    }

    /// `(name, value)` for every parameter, in docs/model.md's order.
    pub fn values(&self) -> [(&'static str, f64); 26] {
        [
            ("I_psi_tot", self.I_psi_tot),
            ("m1", self.m1),
            ("e", self.e),
            ("s", self.s),
            ("f_a", self.f_a),
            ("f_a1", self.f_a1),
            ("I_phi", self.I_phi),
            ("m_f", self.m_f),
            ("I_yb", self.I_yb),
            ("r", self.r),
            ("C_Fa", self.C_Fa),
            ("C_Ma", self.C_Ma),
            ("sigma", self.sigma),
            ("a", self.a),
            ("F_z0", self.F_z0),
            ("c_psi", self.c_psi),
            ("c_phi", self.c_phi),
            ("k_v", self.k_v),
            ("k_psi", self.k_psi),
            ("k_phi", self.k_phi),
            ("tau1", self.tau1),
            ("zeta_n", self.zeta_n),
            ("V", self.V),
            ("k", self.k),
            ("c", self.c),
            ("b", self.b),
        ]
    }

    /// The names of every parameter, in docs/model.md's order: the compiled S2 layout's (the
    /// spec's gear parameters, then k, c and b).
    pub const NAMES: [&'static str; 26] = {
        let spec = crate::gear::Fokker100S2Params::PARAM_NAMES;
        // A spec with another count of parameters fails to compile here.
        assert!(spec.len() == 26);
        let mut names = [""; 26];
        let mut i = 0;
        while i < 26 {
            names[i] = spec[i];
            i += 1;
        }
        names
    };

    /// The value of the parameter called `name`, if there is one.
    pub fn get(&self, name: &str) -> Option<f64> {
        self.values()
            .into_iter()
            .find(|(n, _)| *n == name)
            .map(|(_, v)| v)
    }

    /// Sets the parameter called `name`; returns `false` (and changes nothing) if there is no
    /// such parameter.
    pub fn set(&mut self, name: &str, value: f64) -> bool {
        let slot = match name {
            "I_psi_tot" => &mut self.I_psi_tot,
            "m1" => &mut self.m1,
            "e" => &mut self.e,
            "s" => &mut self.s,
            "f_a" => &mut self.f_a,
            "f_a1" => &mut self.f_a1,
            "I_phi" => &mut self.I_phi,
            "m_f" => &mut self.m_f,
            "I_yb" => &mut self.I_yb,
            "r" => &mut self.r,
            "C_Fa" => &mut self.C_Fa,
            "C_Ma" => &mut self.C_Ma,
            "sigma" => &mut self.sigma,
            "a" => &mut self.a,
            "F_z0" => &mut self.F_z0,
            "c_psi" => &mut self.c_psi,
            "c_phi" => &mut self.c_phi,
            "k_v" => &mut self.k_v,
            "k_psi" => &mut self.k_psi,
            "k_phi" => &mut self.k_phi,
            "tau1" => &mut self.tau1,
            "zeta_n" => &mut self.zeta_n,
            "V" => &mut self.V,
            "k" => &mut self.k,
            "c" => &mut self.c,
            "b" => &mut self.b,
            _ => return false,
        };
        *slot = value;
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_values_get_and_set_agree() {
        let mut p = GearParams::default();
        let names: Vec<_> = p.values().iter().map(|(n, _)| *n).collect();
        assert_eq!(names, GearParams::NAMES);
        for (i, name) in GearParams::NAMES.iter().enumerate() {
            assert!(p.set(name, 1000.0 + i as f64), "{name} not settable");
        }
        for (i, name) in GearParams::NAMES.iter().enumerate() {
            assert_eq!(p.get(name), Some(1000.0 + i as f64), "{name}");
        }
        assert!(!p.set("sigm", 1.0));
        assert_eq!(p.get("Omega"), None);
    }

    #[test]
    fn starting_point_sets_every_value_of_the_file() {
        let text = include_str!("../../data/starting-point.json");
        let map: serde_json::Map<String, serde_json::Value> = serde_json::from_str(text).unwrap();
        assert_eq!(map.len(), 16);
        let p = GearParams::starting_point();
        for (name, value) in map {
            assert_eq!(p.get(&name), value.as_f64(), "{name}");
        }
        // docs/model.md's printed starting point, spot-checked by hand.
        assert_eq!(p.I_psi_tot, 72.2315939306741);
        assert_eq!(p.tau1, 72.0);
    }

    #[test]
    fn every_layout_builds_at_the_defaults_with_its_device() {
        // `cli::options::layout_base` relies on it.
        for layout in Layout::ALL {
            let mut p = GearParams::default();
            if layout.has_inerter() {
                p.b = 318.71;
            }
            assert!(crate::gear::preset(layout, &p).is_ok(), "{layout}");
        }
    }
}
