//! A scalar output on one step as a polynomial in the step's normalised time, and the root
//! finder the response metrics use on it.
//!
//! Every method in this crate represents the solution on a step [t₀, t₀ + h] as a polynomial in
//! θ = (t − t₀)/h ∈ [0, 1]: the DP5 continuous extension (degree 4), the cubic Hermite
//! interpolant of RK4 (degree 3) and the truncated Taylor series of e^{Bτ} of the exact path
//! (degree up to [`MAX_COEFFS`] − 1). A linear output y = c·x is then a scalar polynomial
//! p(θ) = Σⱼ pⱼ θʲ, and y′(t) = p′(θ)/h exactly; events are roots of such polynomials.

/// The largest number of coefficients an [`OutputSegment`] holds (degree + 1).
pub const MAX_COEFFS: usize = 40;

/// y, dy/dθ and d²y/dθ² at one end of a step: what a propagator hands the metrics per grid
/// point (defined here, below both, so that data flows one way: propagator → metrics).
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct StepEnd {
    pub(crate) y: f64,
    pub(crate) dy: f64,
    pub(crate) ddy: f64,
}

/// What a step consumer made of a step from its end values alone ([`StepSink::fast`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Fast {
    /// Done.
    Done,
    /// Done, and the step must be kept: its polynomial is wanted after the run.
    Keep,
    /// Something must be located on the step's polynomial: call [`StepSink::located`].
    Locate,
}

/// A consumer of a propagator's steps (the metrics), defined here, below both, so that data
/// flows one way: propagator → metrics. Per step the propagator calls [`StepSink::fast`] with
/// the end values, and [`StepSink::located`] with a polynomial builder only if asked to;
/// either returns whether the step must be kept.
pub(crate) trait StepSink {
    /// The step from y, dy/dθ and d²y/dθ² at its ends.
    fn fast(&mut self, t0: f64, h: f64, start: StepEnd, end: StepEnd) -> Fast;
    /// The step again, with its polynomial at hand; true if it must be kept.
    fn located(
        &mut self,
        t0: f64,
        h: f64,
        start: StepEnd,
        end: StepEnd,
        poly: &dyn Fn() -> OutputSegment,
    ) -> bool;
}

/// A scalar output y = c·x on one step, as y(t₀ + θh) = Σⱼ `coeffs[j]` θʲ for θ ∈ [0, 1].
#[derive(Debug, Clone, Copy)]
pub struct OutputSegment {
    t0: f64,
    h: f64,
    coeffs: [f64; MAX_COEFFS],
    len: usize,
}

impl OutputSegment {
    /// A segment from its start time, step and monomial coefficients (at most [`MAX_COEFFS`];
    /// extra ones are ignored).
    pub fn new(t0: f64, h: f64, coeffs: &[f64]) -> Self {
        let len = coeffs.len().min(MAX_COEFFS);
        let mut c = [0.0; MAX_COEFFS];
        c[..len].copy_from_slice(&coeffs[..len]);
        Self {
            t0,
            h,
            coeffs: c,
            len,
        }
    }

    pub(crate) fn from_array(t0: f64, h: f64, coeffs: [f64; MAX_COEFFS], len: usize) -> Self {
        Self {
            t0,
            h,
            coeffs,
            len: len.min(MAX_COEFFS),
        }
    }

    /// Start time t₀ of the step, s.
    pub fn t0(&self) -> f64 {
        self.t0
    }

    /// Length h of the step, s.
    pub fn h(&self) -> f64 {
        self.h
    }

    /// End time t₀ + h of the step, s.
    pub fn t1(&self) -> f64 {
        self.t0 + self.h
    }

    /// The monomial coefficients in θ.
    pub fn coeffs(&self) -> &[f64] {
        &self.coeffs[..self.len]
    }

    /// y at normalised time θ.
    pub fn value(&self, theta: f64) -> f64 {
        horner(&self.coeffs[..self.len], theta)
    }

    /// dy/dθ at normalised time θ (divide by h for dy/dt).
    pub fn dvalue(&self, theta: f64) -> f64 {
        let c = &self.coeffs[..self.len];
        let mut acc = 0.0;
        for j in (1..c.len()).rev() {
            acc = acc * theta + j as f64 * c[j];
        }
        acc
    }

    /// The derivative polynomial d/dθ, as a segment on the same step.
    pub(crate) fn derivative(&self) -> Self {
        let mut c = [0.0; MAX_COEFFS];
        let len = self.len.saturating_sub(1);
        for (j, cj) in c.iter_mut().enumerate().take(len) {
            *cj = (j + 1) as f64 * self.coeffs[j + 1];
        }
        Self {
            t0: self.t0,
            h: self.h,
            coeffs: c,
            len,
        }
    }
}

/// Horner evaluation of Σ c[j] xʲ.
pub(crate) fn horner(c: &[f64], x: f64) -> f64 {
    c.iter().rev().fold(0.0, |acc, &cj| acc * x + cj)
}

/// The sign of `v` as −1, 0 or 1.
pub(crate) fn sign(v: f64) -> i8 {
    if v > 0.0 {
        1
    } else if v < 0.0 {
        -1
    } else {
        0
    }
}

/// Time resolution of located events, s: well below the 10⁻¹² s the metrics promise.
pub(crate) const EVENT_TIME_TOL: f64 = 1e-13;

impl OutputSegment {
    /// (y, dy/dθ) at θ in one Horner pass.
    pub(crate) fn value_and_slope(&self, theta: f64) -> (f64, f64) {
        let c = &self.coeffs[..self.len];
        let (mut v, mut d) = (0.0, 0.0);
        for &cj in c.iter().rev() {
            d = d * theta + v;
            v = v * theta + cj;
        }
        (v, d)
    }
}

/// The root of `p − level` in [a, b], where `p − level` has the values `fa`, `fb` of opposite
/// sign (or zero) at the ends, slopes `sa`, `sb` (d/dθ) there, and exactly one root between.
///
/// Newton starts from the root of the cubic Hermite interpolant of those four numbers, which
/// is O((b − a)⁴) from the root where the secant point is O((b − a)²) away, so about half the
/// polynomial evaluations of a secant start are spent (non-finite slopes fall back to the
/// secant point). Then safeguarded Newton: each Newton step that leaves the current bracket is
/// replaced by a bisection, so the bracket shrinks every iteration and the iteration cannot
/// diverge. It stops once a step is below [`EVENT_TIME_TOL`] in time (Newton converges
/// quadratically, so the remaining error is far smaller) or the bracket is a few ulps wide, at
/// most 100 iterations.
pub(crate) fn monotone_root_hermite(
    p: &OutputSegment,
    level: f64,
    (a, fa, sa): (f64, f64, f64),
    (b, fb, sb): (f64, f64, f64),
) -> f64 {
    let l = b - a;
    let secant = fa / (fa - fb);
    let mut u = if secant > 0.0 && secant < 1.0 {
        secant
    } else {
        0.5
    };
    if (sa * l).is_finite() && (sb * l).is_finite() {
        // H(u) = c0 + c1 u + c2 u² + c3 u³ with H(0) = fa, H(1) = fb, H′(0) = l sa, H′(1) = l sb.
        let (c0, c1) = (fa, l * sa);
        let c2 = -3.0 * fa - 2.0 * l * sa + 3.0 * fb - l * sb;
        let c3 = 2.0 * fa + l * sa - 2.0 * fb + l * sb;
        let (mut lo, mut hi) = (0.0, 1.0);
        let neg_at_lo = fa < 0.0;
        // A few safeguarded Newton steps on the scalar cubic (bounded; only a starting point).
        for _ in 0..4 {
            let hv = c0 + u * (c1 + u * (c2 + u * c3));
            let dh = c1 + u * (2.0 * c2 + u * 3.0 * c3);
            if (hv < 0.0) == neg_at_lo {
                lo = u;
            } else {
                hi = u;
            }
            let next = u - hv / dh;
            u = if next > lo && next < hi {
                next
            } else {
                0.5 * (lo + hi)
            };
        }
    }
    root_from(p, level, (a, fa), (b, fb), a + u * l)
}

/// The safeguarded Newton iteration of [`monotone_root_hermite`] from the start `x`, with the values
/// `fa`, `fb` of p − level at the ends of the bracket.
fn root_from(
    p: &OutputSegment,
    level: f64,
    (a, fa): (f64, f64),
    (b, fb): (f64, f64),
    x: f64,
) -> f64 {
    if fa == 0.0 {
        return a;
    }
    if fb == 0.0 {
        return b;
    }
    let tol = (EVENT_TIME_TOL / p.h.abs()).max(4.0 * f64::EPSILON);
    // Orient the bracket so that f(lo) < 0 < f(hi).
    let (mut lo, mut hi) = if fa < 0.0 { (a, b) } else { (b, a) };
    let mut x = x;
    if !(x > a.min(b) && x < a.max(b)) {
        x = 0.5 * (a + b);
    }
    for _ in 0..100 {
        let (v, df) = p.value_and_slope(x);
        let f = v - level;
        if f == 0.0 {
            return x;
        }
        if f < 0.0 {
            lo = x;
        } else {
            hi = x;
        }
        let (left, right) = if lo < hi { (lo, hi) } else { (hi, lo) };
        let newton = if df != 0.0 { x - f / df } else { f64::NAN };
        let next = if newton > left && newton < right {
            newton
        } else {
            0.5 * (left + right)
        };
        if (next - x).abs() <= tol || right - left <= 4.0 * f64::EPSILON {
            return next;
        }
        x = next;
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn root_of_a_cubic_is_found_to_round_off() {
        // p(θ) = (θ − 0.3)(θ² + 1) = θ³ − 0.3θ² + θ − 0.3, monotone on [0, 1] (p′ > 0).
        let p = OutputSegment::new(2.0, 0.5, &[-0.3, 1.0, -0.3, 1.0]);
        // Unknown slopes: the iteration starts from the secant point.
        let r = monotone_root_hermite(&p, 0.0, (0.0, -0.3, f64::NAN), (1.0, 1.4, f64::NAN));
        // The root is simple with |p′| ≈ 1.1, so round-off in p of ~1e-16 moves it ~1e-16.
        assert!((r - 0.3).abs() < 1e-15, "root {r}");
        assert!((p.t0() + r * p.h() - 2.15).abs() < 1e-15);
    }

    #[test]
    fn hermite_start_finds_the_same_root() {
        // The cubic above again, with its end values and slopes given: the Hermite
        // interpolant of a cubic is the cubic itself, so the start is the root already.
        let p = OutputSegment::new(2.0, 0.5, &[-0.3, 1.0, -0.3, 1.0]);
        let (f0, s0) = p.value_and_slope(0.0);
        let (f1, s1) = p.value_and_slope(1.0);
        let r = monotone_root_hermite(&p, 0.0, (0.0, f0, s0), (1.0, f1, s1));
        assert!((r - 0.3).abs() < 1e-15, "root {r}");
        // Nonsense slopes only spoil the start, never the root.
        let r = monotone_root_hermite(&p, 0.0, (0.0, f0, -1e300), (1.0, f1, f64::NAN));
        assert!((r - 0.3).abs() < 1e-15, "root {r}");
    }

    #[test]
    fn level_crossing_of_a_decreasing_polynomial() {
        // p(θ) = 1 − θ², crossing level 0.75 at θ = 0.5.
        let p = OutputSegment::new(0.0, 1.0, &[1.0, 0.0, -1.0]);
        let r = monotone_root_hermite(&p, 0.75, (0.0, 0.25, 0.0), (1.0, -0.75, -2.0));
        assert!((r - 0.5).abs() < 1e-15, "root {r}");
        assert!((p.dvalue(0.5) + 1.0).abs() < 1e-15);
        let d = p.derivative();
        assert_eq!(d.coeffs(), &[0.0, -2.0]);
    }
}
