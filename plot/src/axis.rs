//! Axis scales, value-to-pixel maps and tick placement.
//!
//! Linear ticks are multiples of a "nice" step 1, 2, 2.5 or 5 × 10ⁿ chosen so that about five to
//! eight ticks fall in the range. When the ticks' magnitude is 10⁵ or more, or below 10⁻³, the
//! labels are scaled by a common factor shown once as `×10ⁿ` at the end of the axis. Log ticks
//! are the decades, labelled `10ⁿ`, with unlabelled minor ticks at 2…9 × 10ⁿ; a range holding
//! fewer than two decades is labelled at 1, 2, 5 × 10ⁿ (or every m × 10ⁿ) in plain numbers.

/// An axis scale.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Scale {
    /// Linear.
    #[default]
    Linear,
    /// Base-10 logarithmic (values must be positive).
    Log10,
}

/// Maps values on one axis to pixels.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Axis {
    pub scale: Scale,
    pub lo: f64,
    pub hi: f64,
    pub px_lo: f64,
    pub px_hi: f64,
}

impl Axis {
    fn transform(scale: Scale, v: f64) -> f64 {
        match scale {
            Scale::Linear => v,
            Scale::Log10 => v.log10(),
        }
    }

    /// The pixel of value `v` (may lie outside the pixel range for values outside the range).
    pub fn map(&self, v: f64) -> f64 {
        let (a, b) = (
            Self::transform(self.scale, self.lo),
            Self::transform(self.scale, self.hi),
        );
        self.px_lo + (Self::transform(self.scale, v) - a) / (b - a) * (self.px_hi - self.px_lo)
    }
}

/// One tick: its value and label (`None` for a minor tick).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Tick {
    pub value: f64,
    pub label: Option<String>,
}

/// The ticks of one axis and the common label factor, if any (e.g. `×10⁻³`).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Ticks {
    pub ticks: Vec<Tick>,
    pub factor: Option<String>,
}

/// The range widened by `fraction` of its span at both ends (in log space for a log scale); a
/// zero-span range is widened around its value.
pub(crate) fn pad_range(scale: Scale, lo: f64, hi: f64, fraction: f64) -> (f64, f64) {
    match scale {
        Scale::Linear => {
            let span = hi - lo;
            if span == 0.0 {
                let d = if lo == 0.0 { 1.0 } else { lo.abs() * 0.1 };
                (lo - d, hi + d)
            } else {
                (lo - span * fraction, hi + span * fraction)
            }
        }
        Scale::Log10 => {
            let (a, b) = (lo.log10(), hi.log10());
            let span = if b > a { b - a } else { 1.0 };
            (
                10f64.powf(a - span * fraction),
                10f64.powf(b + span * fraction),
            )
        }
    }
}

/// A step 1, 2, 2.5 or 5 × 10ⁿ giving at most `max_ticks` intervals over `span`.
fn nice_step(span: f64, max_ticks: usize) -> f64 {
    let raw = span / max_ticks as f64;
    let magnitude = 10f64.powf(raw.log10().floor());
    [1.0, 2.0, 2.5, 5.0, 10.0]
        .into_iter()
        .map(|m| m * magnitude)
        .find(|s| *s >= raw * (1.0 - 1e-9))
        .unwrap_or(10.0 * magnitude)
}

/// Superscript digits for `10ⁿ`.
pub(crate) fn superscript(n: i32) -> String {
    n.to_string()
        .chars()
        .map(|c| match c {
            '-' => '⁻',
            '0' => '⁰',
            '1' => '¹',
            '2' => '²',
            '3' => '³',
            '4' => '⁴',
            '5' => '⁵',
            '6' => '⁶',
            '7' => '⁷',
            '8' => '⁸',
            _ => '⁹',
        })
        .collect()
}

/// Typographic minus.
pub(crate) fn minus(s: String) -> String {
    if let Some(rest) = s.strip_prefix('-') {
        format!("−{rest}")
    } else {
        s
    }
}

/// Linear ticks in [lo, hi].
pub(crate) fn linear_ticks(lo: f64, hi: f64, max_ticks: usize) -> Ticks {
    let step = nice_step(hi - lo, max_ticks);
    let first = (lo / step - 1e-9).ceil() as i64;
    let last = (hi / step + 1e-9).floor() as i64;
    let values: Vec<f64> = (first..=last)
        .map(|i| {
            let v = i as f64 * step;
            if v.abs() < step * 1e-9 { 0.0 } else { v }
        })
        .collect();
    let largest = values.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let exponent = if largest > 0.0 {
        largest.log10().floor() as i32
    } else {
        0
    };
    let factor_exponent = if exponent >= 5 || exponent <= -4 {
        exponent
    } else {
        0
    };
    let scaled_step = step / 10f64.powi(factor_exponent);
    // Decimals needed for the scaled step: 0.25 needs two, 0.5 one, 2 none.
    let decimals = (0..=12)
        .find(|d| {
            let f = 10f64.powi(*d);
            ((scaled_step * f).round() - scaled_step * f).abs() < 1e-6 * scaled_step.max(1e-300) * f
        })
        .unwrap_or(6) as usize;
    let ticks = values
        .into_iter()
        .map(|v| Tick {
            value: v,
            label: Some(minus(format!(
                "{:.decimals$}",
                v / 10f64.powi(factor_exponent)
            ))),
        })
        .collect();
    Ticks {
        ticks,
        factor: (factor_exponent != 0).then(|| format!("×10{}", superscript(factor_exponent))),
    }
}

/// Log ticks in [lo, hi] (both positive).
pub(crate) fn log_ticks(lo: f64, hi: f64) -> Ticks {
    let (a, b) = (lo.log10(), hi.log10());
    let first = (a - 1e-9).ceil() as i32;
    let last = (b + 1e-9).floor() as i32;
    if last - first < 1 {
        return short_log_ticks(lo, hi);
    }
    let decades = last - first;
    let label_every = if decades > 8 { 2 } else { 1 };
    let mut ticks = Vec::new();
    for d in (first - 1)..=last {
        let base = 10f64.powi(d);
        if d >= first {
            ticks.push(Tick {
                value: base,
                label: ((d - first) % label_every == 0).then(|| format!("10{}", superscript(d))),
            });
        }
        if decades <= 6 {
            for m in 2..=9 {
                let v = f64::from(m) * base;
                if v >= lo * (1.0 - 1e-9) && v <= hi * (1.0 + 1e-9) {
                    ticks.push(Tick {
                        value: v,
                        label: None,
                    });
                }
            }
        }
    }
    Ticks {
        ticks,
        factor: None,
    }
}

/// Log ticks for a range with fewer than two decade ticks: labels at 1, 2, 5 × 10ⁿ (at every
/// m × 10ⁿ if that gives fewer than three), unlabelled minor ticks at the other m × 10ⁿ.
fn short_log_ticks(lo: f64, hi: f64) -> Ticks {
    let inside = |v: f64| v >= lo * (1.0 - 1e-9) && v <= hi * (1.0 + 1e-9);
    let candidates: Vec<(f64, i32, u32)> = ((lo.log10().floor() as i32)
        ..=(hi.log10().ceil() as i32))
        .flat_map(|d| (1..=9).map(move |m| (f64::from(m) * 10f64.powi(d), d, m)))
        .filter(|&(v, _, _)| inside(v))
        .collect();
    let coarse = candidates
        .iter()
        .filter(|c| matches!(c.2, 1 | 2 | 5))
        .count()
        >= 3;
    let ticks = candidates
        .into_iter()
        .map(|(value, d, m)| {
            let labelled = !coarse || matches!(m, 1 | 2 | 5);
            let decimals = (-d).max(0) as usize;
            Tick {
                value,
                label: labelled.then(|| format!("{value:.decimals$}")),
            }
        })
        .collect();
    Ticks {
        ticks,
        factor: None,
    }
}

/// Ticks for a range on a scale.
pub(crate) fn ticks(scale: Scale, lo: f64, hi: f64, max_ticks: usize) -> Ticks {
    match scale {
        Scale::Linear => linear_ticks(lo, hi, max_ticks),
        Scale::Log10 => log_ticks(lo, hi),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn labels(t: &Ticks) -> Vec<String> {
        t.ticks.iter().filter_map(|t| t.label.clone()).collect()
    }

    #[test]
    fn nice_linear_ticks() {
        // 0 … 0.5 s with at most 8 intervals: step 0.1 (0.05 would give 10).
        assert_eq!(
            labels(&linear_ticks(0.0, 0.5, 8)),
            ["0.0", "0.1", "0.2", "0.3", "0.4", "0.5"]
        );
        // ±0.016 rad: step 0.005 (0.0025 would give more than 8 intervals over 0.032).
        let t = linear_ticks(-0.016, 0.016, 8);
        assert_eq!(
            labels(&t),
            [
                "−0.015", "−0.010", "−0.005", "0.000", "0.005", "0.010", "0.015"
            ]
        );
        assert_eq!(t.factor, None);
        // Device stiffness 0 … 3e6: labels scaled by 10⁶.
        let t = linear_ticks(0.0, 3.0e6, 6);
        assert_eq!(
            labels(&t),
            ["0.0", "0.5", "1.0", "1.5", "2.0", "2.5", "3.0"]
        );
        assert_eq!(t.factor.as_deref(), Some("×10⁶"));
    }

    #[test]
    fn decade_ticks() {
        let t = log_ticks(1e4, 1e7);
        assert_eq!(labels(&t), ["10⁴", "10⁵", "10⁶", "10⁷"]);
        // 8 minor ticks in each of the three decades.
        assert_eq!(t.ticks.iter().filter(|t| t.label.is_none()).count(), 24);
    }

    #[test]
    fn short_log_range() {
        // 1900 … 19000: labels at 2000, 5000, 10000; in all 2000 … 9000 and 10000, 9 ticks.
        let t = log_ticks(1900.0, 19000.0);
        assert_eq!(labels(&t), ["2000", "5000", "10000"]);
        assert_eq!(t.ticks.len(), 9);
        // 0.3 … 0.8: too few of 1, 2, 5 × 10ⁿ, so every tenth is labelled.
        assert_eq!(
            labels(&log_ticks(0.3, 0.8)),
            ["0.3", "0.4", "0.5", "0.6", "0.7", "0.8"]
        );
    }

    #[test]
    fn log_map_is_logarithmic() {
        let axis = Axis {
            scale: Scale::Log10,
            lo: 1.0,
            hi: 100.0,
            px_lo: 0.0,
            px_hi: 200.0,
        };
        assert!((axis.map(10.0) - 100.0).abs() < 1e-9);
    }
}
