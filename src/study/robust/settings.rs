//! The robust problem's settings, their documented defaults and limits.

use super::RobustError;

/// Fewest grid speeds: a grid over a range needs both ends.
pub const MIN_SPEEDS: usize = 2;
/// Most grid speeds: each costs one exact response per evaluation; 200 already resolves
/// ψ_peak(V) far below its variation over a roll-out.
pub const MAX_SPEEDS: usize = 200;
/// Lowest speed of a range (m/s): below it the tyre's relaxation time σ/V exceeds the 0.5 s
/// window by orders of magnitude and the response is a creep, not a shimmy.
pub const MIN_SPEED: f64 = 0.1;
/// Highest speed of a range (m/s): ten times any landing speed; above it the tyre's
/// relaxation rate V/σ makes exact propagation needlessly expensive.
pub const MAX_SPEED: f64 = 1000.0;

/// The default work budget in exact-propagation steps: five times what the default problem
/// (S2, 5–80 m/s, 10 speeds) spends on the shipped gear (7.0e6 steps; the whole run takes
/// under a second), so that any run ends within a few seconds; past it a run is cut short
/// instead of running for minutes (more grid speeds, a wide speed range or a stiff gear cost
/// more steps).
pub const DEFAULT_STEP_BUDGET: f64 = 3.5e7;

/// The default scan budget in spectra: five times what the default problem's scans compute
/// (43 196 on the shipped gear); a wide speed range makes each scan sample more (0.1–1000 m/s
/// about 800 per evaluation against 45).
pub const DEFAULT_SPECTRUM_BUDGET: usize = 220_000;

/// Settings of a robust optimisation; [`RobustSettings::default`] documents every default.
#[derive(Debug, Clone, PartialEq)]
pub struct RobustSettings {
    /// Speed range (m/s); default 5–80 (taxi to above the Fokker 100's ~70 m/s touchdown).
    pub speed_range: (f64, f64),
    /// Number of evenly spaced grid speeds over the range (ends included); default 10. The
    /// design speed is added to the grid when it lies inside the range.
    pub speeds: usize,
    /// Damping-ratio margin ζ_min in [0, 1) over the whole range; default 0.02.
    pub min_damping: f64,
    /// Degradation factor δ in (0, 1] applied to every damper parameter for the stability
    /// check (`None`: no degraded check); default 0.5 (a damper that lost half its damping).
    pub degraded: Option<f64>,
    /// Settling-time limit at the design speed (s); default 0.110 s (the paper's).
    pub t_settle_max: f64,
    /// At the other grid speeds, allow t_settle up to max(default device's, `t_settle_max`)
    /// rather than the default device's alone; default true. The default device's t_settle
    /// jumps with speed where a ±10 % band crossing appears or disappears (0.076 s at 46.7 m/s,
    /// 0.110 s at 50 m/s on the shipped gear): held to such a lucky value no device but the
    /// default itself is feasible. `false` (`--strict-settle`) is the literal reading.
    pub settle_floor_at_limit: bool,
    /// Seeded log-uniform start points of the global stage; default 8.
    pub starts: usize,
    /// Pattern searches run from the best evaluated starts; default 2.
    pub local_starts: usize,
    /// Seed of the global stage; default 12.
    pub seed: u64,
    /// Evaluation cap of each pattern search; default 400.
    pub pattern_evaluations: usize,
    /// Evaluation cap of the Nelder–Mead stage; default 600 (on the shipped gear S2 converges
    /// after about 290; 200 cut it short).
    pub nelder_mead_evaluations: usize,
    /// Mesh tolerance of the pattern search in scaled (log) coordinates; default 1e-4 (over
    /// the 5 decades of k, 5e-4 decades ≈ 0.1 %).
    pub mesh_tolerance: f64,
    /// Initial samples of each stability scan; default 8 (the scan's step control adds
    /// samples where the spectrum moves; its guarantee does not depend on this number).
    pub scan_initial_samples: usize,
    /// Work budget of the optimisation, in exact-propagation steps over all its evaluations
    /// ([`super::objective::exact_steps`]); default [`DEFAULT_STEP_BUDGET`]. An evaluation
    /// that would exceed it is not run (it counts as infeasible) and the result is
    /// `cut_short`.
    pub step_budget: f64,
    /// Work budget of the stability scans, in spectra computed over all evaluations; default
    /// [`DEFAULT_SPECTRUM_BUDGET`]. Past it the run is cut short like past `step_budget`.
    pub spectrum_budget: usize,
    /// Bounds of a spring parameter (N m/rad); default 1e3–1e8 (the single-speed optimiser's).
    pub spring_bounds: (f64, f64),
    /// Bounds of a damper parameter (N m s/rad); default 1e2–1e6.
    pub damper_bounds: (f64, f64),
    /// Bounds of an inerter parameter (kg m²); default 1–1e4.
    pub inerter_bounds: (f64, f64),
}

impl Default for RobustSettings {
    fn default() -> Self {
        RobustSettings {
            speed_range: (5.0, 80.0),
            speeds: 10,
            min_damping: 0.02,
            degraded: Some(0.5),
            t_settle_max: crate::study::paper::T_SETTLE_MAX,
            settle_floor_at_limit: true,
            starts: 8,
            local_starts: 2,
            seed: 12,
            pattern_evaluations: 400,
            nelder_mead_evaluations: 600,
            mesh_tolerance: 1e-4,
            scan_initial_samples: 8,
            step_budget: DEFAULT_STEP_BUDGET,
            spectrum_budget: DEFAULT_SPECTRUM_BUDGET,
            spring_bounds: (1e3, 1e8),
            damper_bounds: (1e2, 1e6),
            inerter_bounds: (1.0, 1e4),
        }
    }
}

/// A speed for a message: plain decimals for ordinary magnitudes, else scientific notation.
fn speed_text(v: f64) -> String {
    if v == 0.0 || (1e-4..1e7).contains(&v.abs()) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

fn bad(option: &'static str, value: impl ToString, why: &str) -> RobustError {
    RobustError::Setting {
        option,
        value: value.to_string(),
        why: why.to_string(),
    }
}

impl RobustSettings {
    /// Checks every field against its documented range; the error names the option.
    pub fn validate(&self) -> Result<(), RobustError> {
        let (lo, hi) = self.speed_range;
        let range = format!("{}:{}", speed_text(lo), speed_text(hi));
        if !(lo.is_finite() && hi.is_finite()) {
            return Err(bad(
                "--speed-range",
                range,
                "both ends must be finite speeds in m/s",
            ));
        }
        if lo >= hi {
            return Err(bad(
                "--speed-range",
                range,
                "must be increasing with non-zero width (A < B)",
            ));
        }
        if lo < MIN_SPEED || hi > MAX_SPEED {
            return Err(bad(
                "--speed-range",
                range,
                &format!("must lie within {MIN_SPEED}..{MAX_SPEED} m/s"),
            ));
        }
        if !(MIN_SPEEDS..=MAX_SPEEDS).contains(&self.speeds) {
            return Err(bad(
                "--speeds",
                self.speeds,
                &format!("must be {MIN_SPEEDS}..={MAX_SPEEDS} grid speeds"),
            ));
        }
        if !(0.0..1.0).contains(&self.min_damping) {
            return Err(bad(
                "--min-damping",
                self.min_damping,
                "must be a damping ratio in [0, 1)",
            ));
        }
        if let Some(d) = self.degraded
            && !(d > 0.0 && d <= 1.0)
        {
            return Err(bad(
                "--degraded",
                d,
                "must be a factor in (0, 1] on every damper's coefficient",
            ));
        }
        if !(self.t_settle_max.is_finite() && self.t_settle_max > 0.0) {
            return Err(bad(
                "--t-settle-max",
                self.t_settle_max,
                "must be a positive time in s",
            ));
        }
        if self.local_starts == 0 || self.pattern_evaluations == 0 {
            return Err(bad(
                "local stage",
                self.local_starts,
                "needs at least one pattern search with at least one evaluation",
            ));
        }
        if !(self.mesh_tolerance > 0.0 && self.mesh_tolerance < 1.0) {
            return Err(bad(
                "mesh tolerance",
                self.mesh_tolerance,
                "must be in (0, 1)",
            ));
        }
        if !(self.step_budget.is_finite() && self.step_budget > 0.0) {
            return Err(bad(
                "step budget",
                self.step_budget,
                "must be a positive number of steps",
            ));
        }
        if self.spectrum_budget == 0 {
            return Err(bad(
                "spectrum budget",
                self.spectrum_budget,
                "must be at least one spectrum",
            ));
        }
        if self.scan_initial_samples < 2 {
            return Err(bad(
                "scan initial samples",
                self.scan_initial_samples,
                "must be at least 2",
            ));
        }
        for (name, (a, b)) in [
            ("spring bounds", self.spring_bounds),
            ("damper bounds", self.damper_bounds),
            ("inerter bounds", self.inerter_bounds),
        ] {
            if !(a > 0.0 && a < b && b.is_finite()) {
                return Err(bad(name, format!("{a}:{b}"), "must be 0 < lo < hi < ∞"));
            }
        }
        Ok(())
    }

    /// The grid: `speeds` evenly spaced speeds over the range, plus `design` if it lies
    /// inside and is not already a grid speed; increasing.
    pub fn grid(&self, design: f64) -> Vec<f64> {
        let (lo, hi) = self.speed_range;
        let n = self.speeds;
        let mut v: Vec<f64> = (0..n)
            .map(|i| lo + (hi - lo) * i as f64 / (n - 1) as f64)
            .collect();
        if design > lo && design < hi && !v.iter().any(|x| (x - design).abs() <= 1e-12 * hi) {
            v.push(design);
            v.sort_by(f64::total_cmp);
        }
        v
    }
}
