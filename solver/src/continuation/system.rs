//! The parametrised system f(x, p) the continuation works on, and its derivatives.

use nalgebra::DMatrix;

/// Relative step of the central differences for first derivatives: h = ε^{1/3}·max(1, |xⱼ|)
/// ≈ 6.1e-6·max(1, |xⱼ|), which balances the truncation error h²|f‴|/6 against the rounding
/// error ε|f|/h; both are then ≈ 4e-11 relative.
pub const FIRST_DERIVATIVE_STEP: f64 = 6.055454452393343e-6;

/// A system x′ = f(x, p) with `dim()` states and one scalar parameter p, on dynamic vectors.
///
/// Object safe: continuation takes `&dyn ParamSystem`. Only [`ParamSystem::rhs`] is required;
/// a model with exact derivatives (a generated one) overrides [`ParamSystem::jacobian`] and
/// [`ParamSystem::dfdp`].
pub trait ParamSystem {
    /// Number of states n.
    fn dim(&self) -> usize;

    /// Writes f(x, p) into `out` (length n).
    fn rhs(&self, x: &[f64], p: f64, out: &mut [f64]);

    /// Writes ∂f/∂x at (x, p) into the n × n matrix `out`.
    ///
    /// Default: central differences with step [`FIRST_DERIVATIVE_STEP`]·max(1, |xⱼ|).
    fn jacobian(&self, x: &[f64], p: f64, out: &mut DMatrix<f64>) {
        let n = self.dim();
        let mut xs = x.to_vec();
        let mut fp = vec![0.0; n];
        let mut fm = vec![0.0; n];
        for j in 0..n {
            let h = FIRST_DERIVATIVE_STEP * x[j].abs().max(1.0);
            xs[j] = x[j] + h;
            self.rhs(&xs, p, &mut fp);
            xs[j] = x[j] - h;
            self.rhs(&xs, p, &mut fm);
            xs[j] = x[j];
            for i in 0..n {
                out[(i, j)] = (fp[i] - fm[i]) / (2.0 * h);
            }
        }
    }

    /// Writes ∂f/∂p at (x, p) into `out` (length n).
    ///
    /// Default: central difference with step [`FIRST_DERIVATIVE_STEP`]·max(1, |p|).
    fn dfdp(&self, x: &[f64], p: f64, out: &mut [f64]) {
        let n = self.dim();
        let h = FIRST_DERIVATIVE_STEP * p.abs().max(1.0);
        let mut fm = vec![0.0; n];
        self.rhs(x, p + h, out);
        self.rhs(x, p - h, &mut fm);
        for i in 0..n {
            out[i] = (out[i] - fm[i]) / (2.0 * h);
        }
    }
}

/// A [`ParamSystem`] from a closure `f(x, p, out)`, with the default (finite-difference)
/// derivatives.
pub struct FnSystem<F> {
    dim: usize,
    f: F,
}

impl<F: Fn(&[f64], f64, &mut [f64])> FnSystem<F> {
    /// The system of dimension `dim` whose right-hand side is `f`.
    pub fn new(dim: usize, f: F) -> Self {
        Self { dim, f }
    }
}

impl<F: Fn(&[f64], f64, &mut [f64])> ParamSystem for FnSystem<F> {
    fn dim(&self) -> usize {
        self.dim
    }

    fn rhs(&self, x: &[f64], p: f64, out: &mut [f64]) {
        (self.f)(x, p, out)
    }
}

/// ε^{1/4}: the step of the second mixed difference (error ≈ h² + ε/h² ≈ 3e-8 relative).
pub(crate) const SECOND_DERIVATIVE_STEP: f64 = 1.220703125e-4;

/// ε^{1/5}: the step of the third mixed difference (error ≈ h² + ε/h³ ≈ 1e-6 relative).
pub(crate) const THIRD_DERIVATIVE_STEP: f64 = 7.401052987e-4;

/// B(u, v) = Σⱼₖ ∂²f/∂xⱼ∂xₖ uⱼ vₖ at (x, p) by the mixed central difference
/// [f(x+hû+hv̂) − f(x+hû−hv̂) − f(x−hû+hv̂) + f(x−hû−hv̂)]/(4h²)·|u||v| on the unit directions
/// û, v̂ (truncation O(h²), rounding O(ε/h²)).
pub(crate) fn second_derivative(
    sys: &dyn ParamSystem,
    x: &[f64],
    p: f64,
    u: &[f64],
    v: &[f64],
    h: f64,
) -> Vec<f64> {
    let n = x.len();
    let (nu, nv) = (norm(u), norm(v));
    let mut out = vec![0.0; n];
    if nu == 0.0 || nv == 0.0 {
        return out;
    }
    let h = h * norm(x).max(1.0);
    let mut xs = vec![0.0; n];
    let mut f = vec![0.0; n];
    for (su, sv) in [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)] {
        for i in 0..n {
            xs[i] = x[i] + h * (su * u[i] / nu + sv * v[i] / nv);
        }
        sys.rhs(&xs, p, &mut f);
        for i in 0..n {
            out[i] += su * sv * f[i];
        }
    }
    for o in &mut out {
        *o *= nu * nv / (4.0 * h * h);
    }
    out
}

/// C(u, v, w) = Σ ∂³f/∂xⱼ∂xₖ∂xₗ uⱼ vₖ wₗ at (x, p) by the mixed central difference over the
/// eight corners x ± hû ± hv̂ ± hŵ, divided by 8h³ (truncation O(h²), rounding O(ε/h³)).
pub(crate) fn third_derivative(
    sys: &dyn ParamSystem,
    x: &[f64],
    p: f64,
    u: &[f64],
    v: &[f64],
    w: &[f64],
    h: f64,
) -> Vec<f64> {
    let n = x.len();
    let (nu, nv, nw) = (norm(u), norm(v), norm(w));
    let mut out = vec![0.0; n];
    if nu == 0.0 || nv == 0.0 || nw == 0.0 {
        return out;
    }
    let h = h * norm(x).max(1.0);
    let mut xs = vec![0.0; n];
    let mut f = vec![0.0; n];
    for corner in 0..8 {
        let s = |bit: usize| if corner & bit == 0 { 1.0 } else { -1.0 };
        let (su, sv, sw) = (s(1), s(2), s(4));
        for i in 0..n {
            xs[i] = x[i] + h * (su * u[i] / nu + sv * v[i] / nv + sw * w[i] / nw);
        }
        sys.rhs(&xs, p, &mut f);
        for i in 0..n {
            out[i] += su * sv * sw * f[i];
        }
    }
    for o in &mut out {
        *o *= nu * nv * nw / (8.0 * h * h * h);
    }
    out
}

/// Euclidean norm.
pub(crate) fn norm(v: &[f64]) -> f64 {
    v.iter().map(|a| a * a).sum::<f64>().sqrt()
}
