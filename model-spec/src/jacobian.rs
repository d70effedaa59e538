//! Exact derivatives of the first-order form x′ = f(t, x, p): the Jacobian ∂f/∂x and the
//! parameter Jacobian ∂f/∂p, for every model (linear or not).
//!
//! ## The maths
//! A rate given symbolically is differentiated directly: by each state symbol for ∂f/∂x,
//! by each base parameter for ∂f/∂p through the derived parameters by the chain rule
//! (dq/dpᵢ = ∂q/∂pᵢ + Σⱼ ∂q/∂dⱼ · ddⱼ/dpᵢ, one forward pass since a derived parameter uses
//! only earlier ones). Rates given by a numeric block J(t, x, p) z = r(t, x, p) follow from
//! differentiating that system: for every variable v (a state or a parameter)
//!
//! ∂z/∂v = J⁻¹ (∂r/∂v − (∂J/∂v) z),
//!
//! with z the block's rates at the point. Everything is symbolic ([`RateDerivative`]) and
//! evaluated only at the end: by [`Reduced::eval_rate_derivative`] at run time, or by the code
//! `model!` generates from the same expressions. The nonsmooth functions' derivatives follow
//! the kink convention of [`crate::spec_expr`] (the mean of the one-sided values at a kink).
//!
//! For a linear model ∂f/∂x is A and ∂f/∂p is (∂A/∂p) x ([`crate::sensitivity`]); these
//! functions give the same values by the general route.

use crate::expr::{Expr, Sym};
use crate::reduce::{Reduced, solve_dense};
use crate::sensitivity::ExprMatrix;

/// The derivative of the rates by a list of variables (the states, or the base parameters),
/// symbolically.
#[derive(Clone, Debug)]
pub struct RateDerivative {
    /// The number of variables (columns).
    pub vars: usize,
    /// ∂(rate i)/∂vⱼ for the rates given symbolically (`None` for rows of numeric blocks).
    pub rows: Vec<Option<Vec<Expr>>>,
    /// One per numeric block, in [`Reduced::numeric`] order.
    pub blocks: Vec<BlockDerivative>,
}

/// The derivative of a numeric block's system J z = r by the variables.
#[derive(Clone, Debug)]
pub struct BlockDerivative {
    /// ∂r/∂v: one row per unknown of the block, one column per variable.
    pub rhs: ExprMatrix,
    /// The non-zero entries of ∂J/∂v as (variable, row, column, expression); empty when J
    /// does not depend on the variables (e.g. a parameter-only mass matrix and v a state).
    pub matrix: Vec<(usize, usize, usize, Expr)>,
}

/// The derivative of each symbol by one variable (`None` for zero).
type SymDerivative<'a> = dyn Fn(&Sym) -> Option<Expr> + 'a;

impl Reduced {
    /// d(parameter j)/d(base parameter `param`) for every parameter j (base, then derived in
    /// order), `None` where it is zero.
    pub fn param_chain(&self, param: usize) -> Vec<Option<Expr>> {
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
        dparam
    }

    /// The derivative of the rates by the variables whose symbol derivatives `dsyms` gives
    /// (one closure per variable: the derivative of each symbol by it, `None` for zero).
    fn rate_derivative(&self, dsyms: &[&SymDerivative]) -> RateDerivative {
        let rows = self
            .rates
            .iter()
            .map(|r| {
                r.as_ref()
                    .map(|e| dsyms.iter().map(|d| e.derivative(d)).collect())
            })
            .collect();
        let blocks = self
            .numeric
            .iter()
            .map(|b| {
                let rhs = b
                    .rhs
                    .iter()
                    .map(|e| dsyms.iter().map(|d| e.derivative(d)).collect())
                    .collect();
                let mut matrix = Vec::new();
                for (i, row) in b.matrix.iter().enumerate() {
                    for (k, e) in row.iter().enumerate() {
                        if e.as_const().is_some() {
                            continue;
                        }
                        for (v, d) in dsyms.iter().enumerate() {
                            let de = e.derivative(d);
                            if !de.is_zero() {
                                matrix.push((v, i, k, de));
                            }
                        }
                    }
                }
                BlockDerivative { rhs, matrix }
            })
            .collect();
        RateDerivative {
            vars: dsyms.len(),
            rows,
            blocks,
        }
    }

    /// ∂f/∂x symbolically (columns in state order).
    pub fn state_jacobian(&self) -> RateDerivative {
        let syms: Vec<Sym> = (0..self.states.len()).map(|k| self.state_sym(k)).collect();
        let ds: Vec<Box<SymDerivative>> = syms
            .iter()
            .map(|&v| Box::new(move |s: &Sym| (*s == v).then(Expr::one)) as Box<_>)
            .collect();
        let refs: Vec<&SymDerivative> = ds.iter().map(|d| d.as_ref()).collect();
        self.rate_derivative(&refs)
    }

    /// ∂f/∂p symbolically, one column per base parameter (derived ones followed through
    /// their definitions).
    pub fn param_jacobian(&self) -> RateDerivative {
        let chains: Vec<Vec<Option<Expr>>> = (0..self.system.n_base)
            .map(|p| self.param_chain(p))
            .collect();
        let ds: Vec<Box<SymDerivative<'_>>> = chains
            .iter()
            .map(|c| {
                Box::new(move |s: &Sym| match s {
                    Sym::Param(k) => c.get(*k as usize).cloned().flatten(),
                    _ => None,
                }) as Box<_>
            })
            .collect();
        let refs: Vec<&SymDerivative> = ds.iter().map(|d| d.as_ref()).collect();
        self.rate_derivative(&refs)
    }

    /// Evaluates a [`RateDerivative`] of this model at base parameter values `base`, time `t`
    /// and state `x`: one row per state, one column per variable. `None` if a numeric block
    /// is singular there.
    pub fn eval_rate_derivative(
        &self,
        d: &RateDerivative,
        base: &[f64],
        t: f64,
        x: &[f64],
    ) -> Option<Vec<Vec<f64>>> {
        let vals = self.system.param_values(base);
        let env = self.env(&vals, t, x);
        let mut out: Vec<Vec<f64>> = d
            .rows
            .iter()
            .map(|row| match row {
                Some(r) => r.iter().map(|e| e.eval(&env)).collect(),
                None => vec![0.0; d.vars],
            })
            .collect();
        for (b, bd) in self.numeric.iter().zip(&d.blocks) {
            let j: Vec<Vec<f64>> = b
                .matrix
                .iter()
                .map(|row| row.iter().map(|e| e.eval(&env)).collect())
                .collect();
            let r: Vec<Vec<f64>> = b.rhs.iter().map(|e| vec![e.eval(&env)]).collect();
            let z = solve_dense(j.clone(), r)?;
            // ∂r/∂v − (∂J/∂v) z
            let mut c: Vec<Vec<f64>> = bd
                .rhs
                .iter()
                .map(|row| row.iter().map(|e| e.eval(&env)).collect())
                .collect();
            for (v, i, k, e) in &bd.matrix {
                c[*i][*v] -= e.eval(&env) * z[*k][0];
            }
            let dz = solve_dense(j, c)?;
            for (k, &s) in b.states.iter().enumerate() {
                out[s] = dz[k].clone();
            }
        }
        Some(out)
    }

    /// ∂f/∂x at (base, t, x), interpreting the expressions (slow: for tests and run-time
    /// checks; derive [`Reduced::state_jacobian`] once to evaluate it often).
    pub fn jacobian_at(&self, base: &[f64], t: f64, x: &[f64]) -> Option<Vec<Vec<f64>>> {
        self.eval_rate_derivative(&self.state_jacobian(), base, t, x)
    }

    /// ∂f/∂p at (base, t, x), one column per base parameter (slow, as [`Reduced::jacobian_at`]).
    pub fn param_jacobian_at(&self, base: &[f64], t: f64, x: &[f64]) -> Option<Vec<Vec<f64>>> {
        self.eval_rate_derivative(&self.param_jacobian(), base, t, x)
    }
}
