//! Parameter sensitivity of the state matrix: ∂A/∂pᵢ of a linear model.
//!
//! ## The maths
//! Rows of A given symbolically (Aⱼₖ an expression of the parameters) are differentiated by the
//! chain rule through the derived parameters: dq/dpᵢ = ∂q/∂pᵢ + Σⱼ ∂q/∂dⱼ · ddⱼ/dpᵢ for each
//! derived parameter dⱼ (derived ones depend only on earlier ones, so one forward pass gives
//! every ddⱼ/dpᵢ). Rows given by a numeric block J z = R (z the block's rates, R = ∂r/∂x the
//! block Jacobian) follow from differentiating J Z = R: ∂Z = J⁻¹(∂R − ∂J Z), with Z = J⁻¹R.
//! The derivative is exact (symbolic, [`StateMatrixDerivative`]), evaluated numerically only
//! at the end: by [`Reduced::state_matrix_derivative_at`] at run time, or by the code `model!`
//! generates from the same expressions.

use crate::expr::{Expr, Sym};
use crate::reduce::{Reduced, solve_dense};

/// A matrix of expressions, row-major.
pub type ExprMatrix = Vec<Vec<Expr>>;

/// ∂A/∂p for one base parameter p, symbolically: expressions of the parameters (base and
/// derived; the derived ones' values are those of the model), with `t` taken as 0.
#[derive(Clone, Debug)]
pub struct StateMatrixDerivative {
    /// ∂(row i of A)/∂p for the rows given symbolically (`None` for rows of numeric blocks).
    pub rows: Vec<Option<Vec<Expr>>>,
    /// For each numeric block (in [`Reduced::numeric`] order): ∂J/∂p and ∂R/∂p, R = ∂r/∂x.
    pub blocks: Vec<(ExprMatrix, ExprMatrix)>,
}

impl Reduced {
    /// ∂A/∂p symbolically for base parameter index `param`; `None` if the model is not linear
    /// or `param` is not a base parameter.
    pub fn state_matrix_derivative(&self, param: usize) -> Option<StateMatrixDerivative> {
        let lin = self.linear.as_ref()?;
        if param >= self.system.n_base {
            return None;
        }
        // d(parameter j)/d(p_param) for every parameter, base then derived in order.
        let dparam = self.param_chain(param);
        let dsym = |s: &Sym| match s {
            Sym::Param(k) => dparam.get(*k as usize).cloned().flatten(),
            _ => None,
        };
        let diff = |m: &[Vec<Expr>]| -> ExprMatrix {
            m.iter()
                .map(|row| row.iter().map(|e| e.derivative(&dsym)).collect())
                .collect()
        };
        let rows = lin
            .rows
            .iter()
            .map(|row| {
                row.as_ref()
                    .map(|r| r.iter().map(|e| e.derivative(&dsym)).collect())
            })
            .collect();
        let blocks = self
            .numeric
            .iter()
            .zip(&lin.block_jacobians)
            .map(|(b, jr)| (diff(&b.matrix), diff(jr)))
            .collect();
        Some(StateMatrixDerivative { rows, blocks })
    }

    /// ∂A/∂p at base parameter values `base`, for base parameter index `param`; `None` if the
    /// model is not linear, `param` is not a base parameter, or a numeric block is singular.
    pub fn state_matrix_derivative_at(&self, base: &[f64], param: usize) -> Option<Vec<Vec<f64>>> {
        let d = self.state_matrix_derivative(param)?;
        self.eval_state_matrix_derivative(&d, base)
    }

    /// Evaluates a [`StateMatrixDerivative`] of this model at base parameter values `base`
    /// (row-major rows); `None` if the model is not linear or a numeric block is singular.
    pub fn eval_state_matrix_derivative(
        &self,
        d: &StateMatrixDerivative,
        base: &[f64],
    ) -> Option<Vec<Vec<f64>>> {
        let lin = self.linear.as_ref()?;
        let vals = self.system.param_values(base);
        // The linear rows' coefficients depend on parameters (and at most t, taken as 0).
        let env = |s: &Sym| match s {
            Sym::Param(k) => vals[*k as usize],
            Sym::Time => 0.0,
            Sym::Coord(..) => f64::NAN,
        };
        let eval = |m: &[Vec<Expr>]| -> Vec<Vec<f64>> {
            m.iter()
                .map(|row| row.iter().map(|e| e.eval(&env)).collect())
                .collect()
        };
        let ns = self.states.len();
        let mut da: Vec<Vec<f64>> = d
            .rows
            .iter()
            .map(|row| match row {
                Some(r) => r.iter().map(|e| e.eval(&env)).collect(),
                None => vec![0.0; ns],
            })
            .collect();
        for ((b, jr), (djm, drm)) in self.numeric.iter().zip(&lin.block_jacobians).zip(&d.blocks) {
            let j = eval(&b.matrix);
            let dj = eval(djm);
            let r = eval(jr);
            let dr = eval(drm);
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
