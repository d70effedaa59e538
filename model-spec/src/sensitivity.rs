//! Parameter sensitivity of the state matrix: ∂A/∂pᵢ of a linear model at parameter values.
//!
//! ## The maths
//! Rows of A given symbolically (Aⱼₖ an expression of the parameters) are differentiated by the
//! chain rule through the derived parameters: dq/dpᵢ = ∂q/∂pᵢ + Σⱼ ∂q/∂dⱼ · ddⱼ/dpᵢ for each
//! derived parameter dⱼ (derived ones depend only on earlier ones, so one forward pass gives
//! every ddⱼ/dpᵢ). Rows given by a numeric block J z = R (z the block's rates, R = ∂r/∂x the
//! block Jacobian) follow from differentiating J Z = R: ∂Z = J⁻¹(∂R − ∂J Z), with Z = J⁻¹R.
//! The derivative is exact (symbolic), evaluated numerically only at the end.

use crate::expr::{Expr, Sym};
use crate::reduce::{Reduced, solve_dense};

impl Reduced {
    /// ∂A/∂p at base parameter values `base`, for base parameter index `param`; `None` if the
    /// model is not linear, `param` is not a base parameter, or a numeric block is singular.
    pub fn state_matrix_derivative_at(&self, base: &[f64], param: usize) -> Option<Vec<Vec<f64>>> {
        let lin = self.linear.as_ref()?;
        if param >= self.system.n_base {
            return None;
        }
        // d(parameter j)/d(p_param) for every parameter, base then derived in order.
        let mut dparam: Vec<Option<Expr>> = Vec::with_capacity(self.system.params.len());
        for (j, p) in self.system.params.iter().enumerate() {
            let d = if j < self.system.n_base {
                (j == param).then(Expr::one)
            } else {
                p.derived.as_ref().map(|e| {
                    e.derivative(&|s| match s {
                        Sym::Param(k) => dparam.get(*k as usize).cloned().flatten(),
                        _ => None,
                    })
                })
            };
            dparam.push(d.filter(|e| !e.is_zero()));
        }
        let dsym = |s: &Sym| match s {
            Sym::Param(k) => dparam.get(*k as usize).cloned().flatten(),
            _ => None,
        };
        let vals = self.system.param_values(base);
        // The linear rows' coefficients depend on parameters (and at most t, taken as 0).
        let env = |s: &Sym| match s {
            Sym::Param(k) => vals[*k as usize],
            Sym::Time => 0.0,
            Sym::Coord(..) => f64::NAN,
        };
        let ns = self.states.len();
        let mut da: Vec<Vec<f64>> = lin
            .rows
            .iter()
            .map(|row| match row {
                Some(r) => r.iter().map(|e| e.derivative(&dsym).eval(&env)).collect(),
                None => vec![0.0; ns],
            })
            .collect();
        for (b, jr) in self.numeric.iter().zip(&lin.block_jacobians) {
            let eval = |m: &[Vec<Expr>], d: bool| -> Vec<Vec<f64>> {
                m.iter()
                    .map(|row| {
                        row.iter()
                            .map(|e| {
                                if d {
                                    e.derivative(&dsym).eval(&env)
                                } else {
                                    e.eval(&env)
                                }
                            })
                            .collect()
                    })
                    .collect()
            };
            let j = eval(&b.matrix, false);
            let dj = eval(&b.matrix, true);
            let r = eval(jr, false);
            let dr = eval(jr, true);
            let z = solve_dense(j.clone(), r)?;
            // ∂R − ∂J Z
            let rhs: Vec<Vec<f64>> = (0..dr.len())
                .map(|i| {
                    (0..ns)
                        .map(|c| dr[i][c] - (0..z.len()).map(|k| dj[i][k] * z[k][c]).sum::<f64>())
                        .collect()
                })
                .collect();
            let dz = solve_dense(j, rhs)?;
            for (k, &s) in b.states.iter().enumerate() {
                da[s] = dz[k].clone();
            }
        }
        Some(da)
    }
}
