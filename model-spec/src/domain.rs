//! The domains of element values: one rule for every value an element takes, literal or
//! expression, written once here and applied everywhere — when a spec is derived (at its
//! defaults, [`crate::derive`]) and whenever a run-time model's parameters change (its caller
//! evaluates [`System::domains`](crate::lagrange::System::domains) at the new values).
//!
//! | element or field | domain | why |
//! |---|---|---|
//! | `mass`, `inertia` | > 0 | a zero mass leaves its coordinate without inertia, a negative one is not physical |
//! | `spring` (element or in a network) | ≥ 0 | a passive spring; 0 removes it |
//! | `damper` element on a coordinate | ≥ 0 | a passive damper; 0 removes it (e.g. c_ψ = 0) |
//! | `damper` in a network | > 0 | a zero damper can leave a device's node without damping |
//! | `inerter` (element or in a network) | > 0 | a zero inerter can leave a node without inertia |
//! | modal `mass` | > 0 | as a mass |
//! | modal `frequency`, `damping` | ≥ 0 | 0: a free or an undamped mode |
//! | tyre `count` | a positive integer | a number of tyres |
//! | tyre `relaxation`, `speed` | > 0 | σ α̇ + V α = … needs both |
//! | tyre `half_contact` | ≥ 0 | a length |
//!
//! (The damper's two rows are the command line's `--set` rule for device parameters.) A value
//! that depends on the state or time is not checked (it has no value at a parameter set).
//! Coupling, gyroscopic and force coefficients and the tyre's slopes may take either sign.

use std::fmt;

use crate::expr::{Expr, Sym};
use crate::origin::Origin;

/// The set of values an element's value may take.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Domain {
    /// Finite and > 0.
    Positive,
    /// Finite and ≥ 0.
    NonNegative,
    /// A whole number ≥ 1.
    PositiveInteger,
}

impl Domain {
    /// Whether `value` lies in the domain (NaN and ±∞ never do).
    pub fn admits(self, value: f64) -> bool {
        value.is_finite()
            && match self {
                Domain::Positive => value > 0.0,
                Domain::NonNegative => value >= 0.0,
                Domain::PositiveInteger => value >= 1.0 && value.fract() == 0.0,
            }
    }
}

impl fmt::Display for Domain {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Domain::Positive => "positive (> 0)",
            Domain::NonNegative => "nonnegative (>= 0)",
            Domain::PositiveInteger => "a positive integer",
        })
    }
}

/// One element value with its domain.
#[derive(Clone, Debug)]
pub struct DomainCheck {
    /// What the value is: `spring`, `damper`, `modal mass`, `tyre count`, ...
    pub what: &'static str,
    /// Its domain.
    pub domain: Domain,
    /// The value, over the parameters (base then derived).
    pub value: Expr,
    /// Where it was written: its expression's first name, else its element.
    pub origin: Origin,
    /// For an element of a network: its index among the network's springs, dampers and
    /// inerters, depth first (the order the device is written in).
    pub device_part: Option<usize>,
}

impl DomainCheck {
    /// The value at parameter values `params` (base then derived, as
    /// [`System::param_values`](crate::lagrange::System::param_values) gives them); `None`
    /// if it depends on the state or time.
    pub fn value_at(&self, params: &[f64]) -> Option<f64> {
        if self.value.any_sym(&|s| !matches!(s, Sym::Param(_))) {
            return None;
        }
        Some(self.value.eval(&|s| match s {
            Sym::Param(i) => params[*i as usize],
            _ => f64::NAN,
        }))
    }
}

/// The first check of `checks` whose value at `params` is outside its domain, with the value.
pub fn first_violation<'a>(
    checks: &'a [DomainCheck],
    params: &[f64],
) -> Option<(&'a DomainCheck, f64)> {
    checks.iter().find_map(|c| {
        let v = c.value_at(params)?;
        (!c.domain.admits(v)).then_some((c, v))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn domains_admit_what_they_say() {
        assert!(Domain::Positive.admits(1e-300));
        assert!(!Domain::Positive.admits(0.0));
        assert!(Domain::NonNegative.admits(0.0));
        assert!(!Domain::NonNegative.admits(-1e-300));
        assert!(Domain::PositiveInteger.admits(2.0));
        assert!(!Domain::PositiveInteger.admits(2.5));
        assert!(!Domain::PositiveInteger.admits(0.0));
        for d in [
            Domain::Positive,
            Domain::NonNegative,
            Domain::PositiveInteger,
        ] {
            assert!(!d.admits(f64::NAN) && !d.admits(f64::INFINITY), "{d}");
        }
    }
}
