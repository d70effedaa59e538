//! Singular leading matrices: a change of coordinates that lowers the order of the motion in
//! their null space.
//!
//! Let E(q) = 0 be the equations of a set S of coordinates of the same order k (k = 2: the
//! second-order coordinates, A = ∂E_S/∂q̈_S the mass matrix; k = 1: the first-order ones,
//! A = ∂E_S/∂q̇_S their damping and the tyres' σ). If A is singular with a constant
//! (parameter-free) right null vector v, A v = 0, and left null vector w, wᵀ A = 0, pick the
//! pivot p = the first coordinate with v_p ≠ 0, scale v so that v_p = 1, and change
//! coordinates
//!
//! q_p = u,   q_i = q′_i + v_i u  (i ≠ p),
//!
//! so u keeps the pivot's value and the other coordinates of the group become relative to it.
//! Then q^(k) = q′^(k) + v u^(k) and A q^(k) = A q′^(k): u^(k) leaves every equation of S. The
//! equation of a row r with w_r ≠ 0 is replaced by wᵀE, which has no k-th derivative at all,
//! and put in u's slot (slot r takes the pivot's old equation): the new set spans the old.
//! u is now one order lower: first order where the pencil's next matrix (damping) reaches it,
//! eliminated algebraically where only stiffness does, and a singular-pencil error where
//! nothing does. For the networks of springs, dampers and inerters v is the common mode of a
//! group of massless nodes joined to each other only by inerters (or only by dampers), which is
//! why constant null vectors suffice; a null space that depends on the parameters is reported
//! as a singular mass matrix.
//!
//! The null vectors are found numerically at a generic parameter point (row-scaled Gaussian
//! elimination with full pivoting), rounded to rationals of denominator ≤ [`MAX_DENOMINATOR`]
//! and then verified exactly: A v and wᵀ A must simplify to zero symbolically.

use crate::error::SpecError;
use crate::expr::{Coef, Expr, Sym};
use crate::lagrange::System;

/// The largest denominator of a rational entry of a null vector.
pub const MAX_DENOMINATOR: i64 = 1000;

/// Relative pivot size below which the numeric leading matrix counts as rank deficient.
const RANK_TOL: f64 = 1e-9;

/// A change of coordinates q_p = u, q_i = q′_i + v_i u (see the module documentation).
#[derive(Clone, Debug, PartialEq)]
pub struct CoordChange {
    /// The pivot coordinate p (it now holds u, the group's common motion).
    pub pivot: usize,
    /// The other coordinates i of the group with their weights v_i (now relative
    /// coordinates q′_i = q_i − v_i u).
    pub relative: Vec<(usize, Coef)>,
    /// The derivative order k whose matrix was singular (2: mass, 1: damping).
    pub order: u8,
}

/// A generic point where matrices are evaluated: every parameter (base and derived) and every
/// coordinate derivative gets a deterministic, irregular value.
pub struct GenericPoint {
    params: Vec<f64>,
}

impl GenericPoint {
    /// Perturbs each base parameter's default by an irregular factor in [0.75, 1.25] (a zero
    /// default becomes that factor), so no accidental cancellation makes a regular matrix
    /// look singular.
    pub fn new(system: &System) -> GenericPoint {
        let base: Vec<f64> = system
            .defaults()
            .iter()
            .enumerate()
            .map(|(i, &d)| {
                let f = 0.75 + 0.5 * frac(i as f64);
                if d == 0.0 { f } else { d * f }
            })
            .collect();
        GenericPoint {
            params: system.param_values(&base),
        }
    }

    fn eval(&self, e: &Expr) -> f64 {
        e.eval(&|s| match s {
            Sym::Param(i) => self.params[*i as usize],
            Sym::Time => 0.3,
            Sym::Coord(i, k) => 0.01 * frac(f64::from(*i) * 3.0 + f64::from(*k)),
        })
    }
}

/// An irregular value in [0, 1) (the golden-ratio sequence).
fn frac(x: f64) -> f64 {
    ((x + 1.0) * 0.618_033_988_749_895).fract()
}

/// A change of coordinates, the equation row combined into the pivot's slot, and the
/// weights w of that combination.
pub type Lowering = (CoordChange, usize, Vec<(usize, Coef)>);

/// Looks for a singular leading matrix over the coordinates `set` (all of order `order`) and
/// returns the change of coordinates that lowers it, with the equation row to combine into
/// and the weights w. `Ok(None)`: the matrix is regular.
pub fn find_change(
    system: &System,
    eqs: &[Expr],
    set: &[usize],
    order: u8,
    point: &GenericPoint,
) -> Result<Option<Lowering>, SpecError> {
    if set.is_empty() {
        return Ok(None);
    }
    let sym = |j: usize| Sym::Coord(j as u32, order);
    let a: Vec<Vec<Expr>> = set
        .iter()
        .map(|&i| set.iter().map(|&j| eqs[i].diff(sym(j))).collect())
        .collect();
    let num: Vec<Vec<f64>> = a
        .iter()
        .map(|row| row.iter().map(|e| point.eval(e)).collect())
        .collect();
    let Some(v) = null_vector(&num) else {
        return Ok(None);
    };
    let numt: Vec<Vec<f64>> = (0..set.len())
        .map(|j| num.iter().map(|row| row[j]).collect())
        .collect();
    let support: Vec<usize> = (0..set.len()).filter(|&j| v[j] != 0.0).collect();
    let error = || SpecError::SingularMassMatrix {
        coords: support
            .iter()
            .map(|&j| system.coords[set[j]].name.clone())
            .collect(),
        origin: system.coords[set[support[0]]].origin,
    };
    let w = null_vector(&numt).ok_or_else(error)?;
    let (Some(v), Some(w)) = (rationalise(&v), rationalise(&w)) else {
        return Err(error());
    };
    // Exact check: A v = 0 and wᵀ A = 0 as expressions.
    for (i, row) in a.iter().enumerate() {
        let av = Expr::sum(row.iter().zip(&v).map(|(e, c)| e.scale(*c)));
        let wa = Expr::sum(a.iter().zip(&w).map(|(r, c)| r[i].scale(*c)));
        if !av.is_zero() || !wa.is_zero() {
            return Err(error());
        }
    }
    let p = v
        .iter()
        .position(|c| !c.is_zero())
        .expect("nonzero null vector");
    let inv = v[p].inv();
    let relative = (0..set.len())
        .filter(|&j| j != p && !v[j].is_zero())
        .map(|j| (set[j], v[j].times(inv)))
        .collect();
    let r = w
        .iter()
        .position(|c| !c.is_zero())
        .expect("nonzero null vector");
    let weights = (0..set.len())
        .filter(|&i| !w[i].is_zero())
        .map(|i| (set[i], w[i]))
        .collect();
    Ok(Some((
        CoordChange {
            pivot: set[p],
            relative,
            order,
        },
        set[r],
        weights,
    )))
}

impl CoordChange {
    /// Rewrites an expression in the old coordinates into the new ones.
    pub fn apply(&self, e: &Expr) -> Expr {
        let touches = |s: &Sym| matches!(s, Sym::Coord(i, _) if self.relative.iter().any(|(j, _)| *j == *i as usize));
        if !e.any_sym(&touches) {
            return e.clone();
        }
        e.subst(&|s| match s {
            Sym::Coord(i, k) => {
                self.relative
                    .iter()
                    .find(|(j, _)| *j == *i as usize)
                    .map(|(_, c)| {
                        Expr::sym(*s).add(&Expr::sym(Sym::Coord(self.pivot as u32, *k)).scale(*c))
                    })
            }
            _ => None,
        })
    }
}

/// Applies a change to the equations: substitutes it everywhere, then puts wᵀE into the
/// pivot's slot and the pivot's old equation into row `row`'s slot.
pub fn transform(eqs: &mut [Expr], change: &CoordChange, row: usize, weights: &[(usize, Coef)]) {
    for e in eqs.iter_mut() {
        *e = change.apply(e);
    }
    let combined = Expr::sum(weights.iter().map(|(i, c)| eqs[*i].scale(*c)));
    if row != change.pivot {
        eqs[row] = eqs[change.pivot].clone();
    }
    eqs[change.pivot] = combined;
}

/// A null vector of a square matrix if its numeric rank is deficient (pivots below
/// [`RANK_TOL`] of the row-scaled matrix), else `None`. Rows are scaled to unit maximum first
/// so that parameters of very different magnitudes (1e±300) do not mask a regular row.
#[allow(clippy::needless_range_loop)]
fn null_vector(m: &[Vec<f64>]) -> Option<Vec<f64>> {
    let n = m.len();
    let mut a: Vec<Vec<f64>> = m
        .iter()
        .map(|row| {
            let s = row.iter().fold(0.0f64, |x, y| x.max(y.abs()));
            if s > 0.0 && s.is_finite() {
                row.iter().map(|x| x / s).collect()
            } else {
                row.clone()
            }
        })
        .collect();
    if a.iter().flatten().any(|x| !x.is_finite()) {
        return None;
    }
    let mut cols: Vec<usize> = (0..n).collect();
    let mut rank = 0;
    while rank < n {
        let mut best = (rank, rank, 0.0f64);
        for i in rank..n {
            for j in rank..n {
                if a[i][cols[j]].abs() > best.2 {
                    best = (i, j, a[i][cols[j]].abs());
                }
            }
        }
        if best.2 <= RANK_TOL {
            break;
        }
        a.swap(rank, best.0);
        cols.swap(rank, best.1);
        let pc = cols[rank];
        for i in 0..n {
            if i != rank && a[i][pc] != 0.0 {
                let f = a[i][pc] / a[rank][pc];
                for j in 0..n {
                    a[i][j] -= f * a[rank][j];
                }
            }
        }
        rank += 1;
    }
    if rank == n {
        return None;
    }
    // Free column cols[rank] = 1, the others of the free set 0; pivots from the reduced rows.
    let free = cols[rank];
    let mut v = vec![0.0; n];
    v[free] = 1.0;
    for r in 0..rank {
        let pc = cols[r];
        v[pc] = -a[r][free] / a[r][pc];
    }
    Some(v)
}

/// Rounds a null vector, scaled so that its largest entry is 1, to rationals with a
/// denominator ≤ [`MAX_DENOMINATOR`]; `None` if an entry is not such a rational to 1e-9.
fn rationalise(v: &[f64]) -> Option<Vec<Coef>> {
    let scale = v
        .iter()
        .fold(0.0f64, |m, x| if x.abs() > m.abs() { *x } else { m });
    v.iter()
        .map(|x| {
            let y = x / scale;
            if y.abs() < 1e-9 {
                return Some(Coef::ZERO);
            }
            (1..=MAX_DENOMINATOR).find_map(|d| {
                let n = (y * d as f64).round();
                ((y - n / d as f64).abs() <= 1e-9)
                    .then(|| Coef::int(n as i64).times(Coef::int(d).inv()))
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn null_vector_of_an_inerter_laplacian_is_the_common_mode() {
        let b = 318.7;
        let v = null_vector(&[vec![b, -b], vec![-b, b]]).unwrap();
        let r = rationalise(&v).unwrap();
        assert_eq!(r, vec![Coef::ONE, Coef::ONE]);
    }

    #[test]
    fn a_regular_matrix_has_no_null_vector() {
        assert!(null_vector(&[vec![1e300, 0.0], vec![0.0, 1e-300]]).is_none());
        assert!(null_vector(&[vec![2.0, 1.0], vec![1.0, 2.0]]).is_none());
    }

    #[test]
    fn an_irrational_null_vector_is_not_rationalised() {
        assert!(rationalise(&[1.0, std::f64::consts::SQRT_2]).is_none());
    }
}
