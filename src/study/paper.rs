//! The numbers the paper reports, as docs/model.md transcribes them: the regression targets.
//!
//! Each number carries the resolution it was printed with, so "within rounding" means
//! |ours − paper| ≤ ½ · resolution (a value printed as 0.0125 stands for [0.01245, 0.01255]).

use crate::gear::Layout;

/// A reported number and the resolution of its last printed digit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reported {
    /// The printed value.
    pub value: f64,
    /// One unit of the last printed digit (0.0001 for 0.0125).
    pub resolution: f64,
}

impl Reported {
    const fn new(value: f64, resolution: f64) -> Self {
        Reported { value, resolution }
    }

    /// Half a unit of the last printed digit: the rounding interval's half-width.
    pub fn half_unit(&self) -> f64 {
        0.5 * self.resolution
    }

    /// Whether `x` rounds to the printed value.
    pub fn within_rounding(&self, x: f64) -> bool {
        // A relative 1e-9 slack so that a value exactly on the interval's edge counts.
        (x - self.value).abs() <= self.half_unit() * (1.0 + 1e-9)
    }

    /// The misfit of `x` in half-units of the last printed digit (≤ 1 within rounding).
    pub fn misfit(&self, x: f64) -> f64 {
        (x - self.value) / self.half_unit()
    }
}

/// The cases of the paper's Tables 2 and 3.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Case {
    /// The default shimmy damper.
    Default,
    /// S1 optimised under t_settle ≤ 0.110 s.
    S1,
    /// S2 optimised under t_settle ≤ 0.110 s.
    S2,
    /// S1 with the second-peak restriction added (S1†).
    S1Dagger,
    /// S2 with the second-peak restriction added (S2†).
    S2Dagger,
}

impl Case {
    /// All cases, in the paper's order.
    pub const ALL: [Case; 5] = [
        Case::Default,
        Case::S1,
        Case::S2,
        Case::S1Dagger,
        Case::S2Dagger,
    ];

    /// The key used in `results.json`.
    pub fn key(self) -> &'static str {
        match self {
            Case::Default => "default",
            Case::S1 => "s1",
            Case::S2 => "s2",
            Case::S1Dagger => "s1_dagger",
            Case::S2Dagger => "s2_dagger",
        }
    }

    /// The paper's label.
    pub fn label(self) -> &'static str {
        match self {
            Case::Default => "Default",
            Case::S1 => "S1",
            Case::S2 => "S2",
            Case::S1Dagger => "S1†",
            Case::S2Dagger => "S2†",
        }
    }

    /// The device layout of the case.
    pub fn layout(self) -> Layout {
        match self {
            Case::Default => Layout::Default,
            Case::S1 | Case::S1Dagger => Layout::S1,
            Case::S2 | Case::S2Dagger => Layout::S2,
        }
    }

    /// Whether the case carries the second-peak restriction.
    pub fn is_dagger(self) -> bool {
        matches!(self, Case::S1Dagger | Case::S2Dagger)
    }
}

/// One row of Tables 2 and 3.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReportedCase {
    /// Which case.
    pub case: Case,
    /// ψ_peak (rad).
    pub psi_peak: Reported,
    /// t_settle (s).
    pub t_settle: Reported,
    /// Improvement over the default's 0.015 rad (%), as docs/model.md recomputes it from ψ_peak.
    pub improvement_percent: f64,
    /// Device spring k (N m/rad).
    pub k: f64,
    /// Device damper c (N m s/rad).
    pub c: f64,
    /// Device inerter b (kg m²) (0 for spring ∥ damper layouts).
    pub b: f64,
}

/// docs/model.md's "Reported results" table (Tables 2 and 3 of the paper, improvements following
/// the ψ_peak columns).
pub const REPORTED: [ReportedCase; 5] = [
    ReportedCase {
        case: Case::Default,
        psi_peak: Reported::new(0.015, 0.001),
        t_settle: Reported::new(0.110, 0.001),
        improvement_percent: 0.0,
        k: 1.85e5,
        c: 7.40e3,
        b: 0.0,
    },
    ReportedCase {
        case: Case::S1,
        psi_peak: Reported::new(0.0125, 0.0001),
        t_settle: Reported::new(0.105, 0.001),
        improvement_percent: 16.67,
        k: 1.11e5,
        c: 1.44e4,
        b: 0.0,
    },
    ReportedCase {
        case: Case::S2,
        psi_peak: Reported::new(0.0108, 0.0001),
        t_settle: Reported::new(0.096, 0.001),
        improvement_percent: 28.0,
        k: 2.90e6,
        c: 1.50e4,
        b: 318.71,
    },
    ReportedCase {
        case: Case::S1Dagger,
        psi_peak: Reported::new(0.0131, 0.0001),
        t_settle: Reported::new(0.101, 0.001),
        improvement_percent: 12.67,
        k: 1.43e5,
        c: 1.18e4,
        b: 0.0,
    },
    ReportedCase {
        case: Case::S2Dagger,
        psi_peak: Reported::new(0.0110, 0.0001),
        t_settle: Reported::new(0.104, 0.001),
        improvement_percent: 26.67,
        k: 7.16e5,
        c: 1.30e4,
        b: 144.85,
    },
];

/// The reported row of `case`.
pub fn reported(case: Case) -> &'static ReportedCase {
    // REPORTED lists every case once, in Case::ALL's order.
    &REPORTED[Case::ALL.iter().position(|c| *c == case).unwrap_or(0)]
}

/// The default system's maximum tyre-pressure ratio Λ: 17.53 % (as a fraction).
pub const LAMBDA_MAX: Reported = Reported::new(0.1753, 0.0001);

/// ψ_peak improvement at t_s* = 0.5 (wheel distance halved): 3.33 % (fraction 0.0333), i.e.
/// ψ_peak ≈ 0.0145 rad against the nominal 0.015 rad.
pub const IMPROVEMENT_HALF_S: Reported = Reported::new(0.0333, 0.0001);

/// The largest ψ_peak improvement from reducing the trail e ("up to 14.0 %").
pub const IMPROVEMENT_E_REDUCED: Reported = Reported::new(0.140, 0.001);

/// The nominal peak ψ*_peak the paper prints for the default system, 0.015 rad: the reference
/// of the ±10 % settling band.
pub const PSI_PEAK_NOMINAL: f64 = 0.015;

/// The paper's settling-time limit, t_settle ≤ 0.110 s.
pub const T_SETTLE_MAX: f64 = 0.110;
