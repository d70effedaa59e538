//! Finite-difference derivatives in scaled coordinates.
//!
//! Forward: ∂g/∂sⱼ ≈ (g(s + h eⱼ) − g(s)) / h; central: (g(s + h eⱼ) − g(s − h eⱼ)) / (2h).
//! A step that would leave the box is reversed (forward) or made one-sided (central), so the
//! problem is never evaluated outside its bounds. With h the scaled step, the truncation error
//! is O(h) (forward) or O(h²) (central) and the round-off error O(ε|g|/h).

use super::auglag::positive;
use super::error::OptimError;

/// Finite-difference settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FdSettings {
    /// Step h in scaled coordinates. Default 1e-6: with central differences the truncation
    /// error (~h²) and the round-off error (~1e-16/h) of a smooth response are both ≲ 1e-10.
    pub step: f64,
    /// Central (2N evaluations) rather than forward (N evaluations) differences. Default true.
    pub central: bool,
}

impl Default for FdSettings {
    fn default() -> Self {
        Self {
            step: 1e-6,
            central: true,
        }
    }
}

impl FdSettings {
    pub(crate) fn validate(&self) -> Result<(), OptimError> {
        positive("fd.step", self.step)
    }

    /// Evaluations needed for one Jacobian of an N-variable function.
    pub(crate) fn evals(&self, n: usize) -> usize {
        if self.central { 2 * n } else { n }
    }
}

/// Jacobian of a vector function `func(s, out) -> ok` at `s` (value `g0` there), written
/// column by column into `jac` (rows = outputs, column-major `out.len() × n`).
/// Returns false if any evaluation was not finite.
pub(crate) fn jacobian(
    s: &[f64],
    g0: &[f64],
    (lo, hi): (&[f64], &[f64]),
    fd: &FdSettings,
    buf: &mut FdBuffers,
    mut func: impl FnMut(&[f64], &mut [f64]) -> bool,
    jac: &mut nalgebra::DMatrix<f64>,
) -> bool {
    let n = s.len();
    buf.s.clear();
    buf.s.extend_from_slice(s);
    buf.plus.resize(g0.len(), 0.0);
    buf.minus.resize(g0.len(), 0.0);
    for j in 0..n {
        let h = fd.step;
        let up_ok = s[j] + h <= hi[j];
        let down_ok = s[j] - h >= lo[j];
        let (a, b) = if fd.central && up_ok && down_ok {
            (h, -h)
        } else if up_ok {
            (h, 0.0)
        } else {
            (0.0, -h)
        };
        buf.s[j] = s[j] + a;
        let ok_a = if a != 0.0 {
            func(&buf.s, &mut buf.plus)
        } else {
            buf.plus.copy_from_slice(g0);
            true
        };
        buf.s[j] = s[j] + b;
        let ok_b = if b != 0.0 {
            func(&buf.s, &mut buf.minus)
        } else {
            buf.minus.copy_from_slice(g0);
            true
        };
        buf.s[j] = s[j];
        if !ok_a || !ok_b {
            return false;
        }
        let width = a - b;
        for (i, (p, m)) in buf.plus.iter().zip(&buf.minus).enumerate() {
            let d = (p - m) / width;
            if !d.is_finite() {
                return false;
            }
            jac[(i, j)] = d;
        }
    }
    true
}

/// Reusable buffers for [`jacobian`].
#[derive(Debug, Default)]
pub(crate) struct FdBuffers {
    s: Vec<f64>,
    plus: Vec<f64>,
    minus: Vec<f64>,
}
