//! The search space: named, bounded variables and the scaled coordinates the optimisers search in.
//!
//! Each variable xᵢ with bounds lᵢ ≤ xᵢ ≤ uᵢ is mapped to a scaled coordinate sᵢ:
//!
//! - [`Scale::Linear`] with both bounds finite: sᵢ = (xᵢ − lᵢ) / (uᵢ − lᵢ) ∈ [0, 1];
//!   with an infinite bound the map is the identity sᵢ = xᵢ (bounds kept as they are);
//! - [`Scale::Log`] (requires 0 < lᵢ < uᵢ < ∞): sᵢ = ln(xᵢ / lᵢ) / ln(uᵢ / lᵢ) ∈ [0, 1],
//!   for parameters spanning decades (a damper rate from 10² to 10⁶), so that equal steps in
//!   sᵢ are equal factors in xᵢ.
//!
//! Mesh sizes, simplex sizes, trust regions and finite-difference steps are all expressed in
//! scaled coordinates, so one tolerance means the same thing for every variable.

use super::error::OptimError;

/// How a variable is mapped to its scaled search coordinate.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Scale {
    /// Affine map of the bounds onto [0, 1] (identity if a bound is infinite).
    #[default]
    Linear,
    /// Logarithmic map of the bounds onto [0, 1]; the bounds must be positive and finite.
    Log,
}

/// One optimisation variable: a name (used in error messages), bounds and a scaling.
#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    /// Name used in errors and reports.
    pub name: String,
    /// Lower bound (may be −∞ for [`Scale::Linear`]).
    pub lower: f64,
    /// Upper bound (may be +∞ for [`Scale::Linear`]).
    pub upper: f64,
    /// The scaling of the search coordinate.
    pub scale: Scale,
}

impl Variable {
    /// A linearly scaled variable on [lower, upper].
    pub fn linear(name: impl Into<String>, lower: f64, upper: f64) -> Self {
        Self {
            name: name.into(),
            lower,
            upper,
            scale: Scale::Linear,
        }
    }

    /// A log-scaled variable on [lower, upper] (0 < lower < upper < ∞).
    pub fn log(name: impl Into<String>, lower: f64, upper: f64) -> Self {
        Self {
            name: name.into(),
            lower,
            upper,
            scale: Scale::Log,
        }
    }

    /// An unbounded variable searched in its own units.
    pub fn free(name: impl Into<String>) -> Self {
        Self::linear(name, f64::NEG_INFINITY, f64::INFINITY)
    }
}

/// Per-variable affine/log map, precomputed.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Map {
    /// s = (x − offset) / width.
    Affine { offset: f64, width: f64 },
    /// s = (ln x − ln_lower) / ln_width.
    Log { ln_lower: f64, ln_width: f64 },
}

/// A validated list of variables with their scaled-coordinate maps.
#[derive(Debug, Clone, PartialEq)]
pub struct Space {
    vars: Vec<Variable>,
    maps: Vec<Map>,
    lower_scaled: Vec<f64>,
    upper_scaled: Vec<f64>,
}

impl Space {
    /// Validates the variables: bounds not NaN, lower < upper, log bounds positive and finite.
    pub fn new(vars: Vec<Variable>) -> Result<Self, OptimError> {
        if vars.is_empty() {
            return Err(OptimError::Empty);
        }
        let mut maps = Vec::with_capacity(vars.len());
        let mut lower_scaled = Vec::with_capacity(vars.len());
        let mut upper_scaled = Vec::with_capacity(vars.len());
        for v in &vars {
            let bad = |reason| OptimError::InvalidBounds {
                variable: v.name.clone(),
                lower: v.lower,
                upper: v.upper,
                reason,
            };
            if v.lower.is_nan() || v.upper.is_nan() {
                return Err(bad("a bound is NaN"));
            }
            if v.lower >= v.upper {
                return Err(bad("lower bound must be strictly below upper bound"));
            }
            let map = match v.scale {
                Scale::Linear if v.lower.is_finite() && v.upper.is_finite() => Map::Affine {
                    offset: v.lower,
                    width: v.upper - v.lower,
                },
                Scale::Linear => Map::Affine {
                    offset: 0.0,
                    width: 1.0,
                },
                Scale::Log => {
                    if !(v.lower > 0.0 && v.upper.is_finite()) {
                        return Err(bad("log scaling needs 0 < lower < upper < inf"));
                    }
                    Map::Log {
                        ln_lower: v.lower.ln(),
                        ln_width: (v.upper / v.lower).ln(),
                    }
                }
            };
            maps.push(map);
            lower_scaled.push(apply(map, v.lower));
            upper_scaled.push(apply(map, v.upper));
        }
        Ok(Self {
            vars,
            maps,
            lower_scaled,
            upper_scaled,
        })
    }

    /// Number of variables.
    pub fn dim(&self) -> usize {
        self.vars.len()
    }

    /// The variables, in order.
    pub fn variables(&self) -> &[Variable] {
        &self.vars
    }

    /// Lower bounds in scaled coordinates.
    pub fn lower_scaled(&self) -> &[f64] {
        &self.lower_scaled
    }

    /// Upper bounds in scaled coordinates.
    pub fn upper_scaled(&self) -> &[f64] {
        &self.upper_scaled
    }

    /// Maps a physical point to scaled coordinates.
    pub fn to_scaled(&self, x: &[f64], s: &mut [f64]) {
        for ((si, &xi), &m) in s.iter_mut().zip(x).zip(&self.maps) {
            *si = apply(m, xi);
        }
    }

    /// Maps a scaled point to physical coordinates (clamped to the bounds, so round-off in
    /// the log map never leaves the box).
    pub fn to_physical(&self, s: &[f64], x: &mut [f64]) {
        for (i, ((xi, &si), &m)) in x.iter_mut().zip(s).zip(&self.maps).enumerate() {
            let raw = match m {
                Map::Affine { offset, width } => offset + width * si,
                Map::Log { ln_lower, ln_width } => (ln_lower + ln_width * si).exp(),
            };
            *xi = raw.clamp(self.vars[i].lower, self.vars[i].upper);
        }
    }

    /// dxᵢ/dsᵢ at the scaled point `s` (for converting derivatives and covariances).
    pub fn dx_ds(&self, s: &[f64], out: &mut [f64]) {
        for ((o, &si), &m) in out.iter_mut().zip(s).zip(&self.maps) {
            *o = match m {
                Map::Affine { width, .. } => width,
                Map::Log { ln_lower, ln_width } => ln_width * (ln_lower + ln_width * si).exp(),
            };
        }
    }

    /// Checks that `x0` has the right length, is finite and lies within the bounds.
    pub fn check_start(&self, x0: &[f64]) -> Result<(), OptimError> {
        if x0.len() != self.dim() {
            return Err(OptimError::DimensionMismatch {
                what: "start point",
                expected: self.dim(),
                got: x0.len(),
            });
        }
        for (v, &xi) in self.vars.iter().zip(x0) {
            if !xi.is_finite() || xi < v.lower || xi > v.upper {
                return Err(OptimError::StartOutsideBounds {
                    variable: v.name.clone(),
                    value: xi,
                    lower: v.lower,
                    upper: v.upper,
                });
            }
        }
        Ok(())
    }

    /// Projects a scaled point onto the scaled box, in place.
    pub(crate) fn project(&self, s: &mut [f64]) {
        for ((si, &lo), &hi) in s.iter_mut().zip(&self.lower_scaled).zip(&self.upper_scaled) {
            *si = si.clamp(lo, hi);
        }
    }
}

fn apply(m: Map, x: f64) -> f64 {
    match m {
        Map::Affine { offset, width } => (x - offset) / width,
        Map::Log { ln_lower, ln_width } => (x.ln() - ln_lower) / ln_width,
    }
}
