//! Reduction of Lagrange's equations to first-order form x′ = f(x, p).
//!
//! With E the equations of [`System::equations`]:
//! 1. **Elimination.** A coordinate whose velocity and acceleration appear in no equation (a
//!    massless node held only by springs) is solved from its own equation, which must be
//!    linear in it: q = −E_q|_{q=0} / (∂E_q/∂q); the solution is substituted everywhere.
//!    A coordinate with ∂E_q/∂q = 0 has neither inertia, damping nor stiffness: an error.
//! 2. **Classification.** A coordinate whose acceleration appears is second order: two states
//!    `q` and `d_q`. One whose velocity but not acceleration appears (a massless damped node)
//!    and a tyre state are first order: one state, named as declared.
//!
//!    **Singular leading matrices** ([`crate::singular`]). If the mass matrix of the
//!    second-order coordinates, M = ∂E/∂q̈, is singular with a constant null vector v (a group
//!    of massless nodes joined to each other only by inerters: v is its common motion), the
//!    coordinates change to u = q_p (the group's first node p) and q′_i = q_i − v_i u for the
//!    others, and p's equation becomes wᵀE (w the left null vector), which has no
//!    acceleration. Then u is one order lower and steps 1–2 run again: u is first order where
//!    damping reaches it, eliminated where only stiffness does. The same is done for the
//!    matrix ∂E/∂q̇ of the first-order coordinates (a group joined only by dampers: its common
//!    motion is eliminated). The loop ends when both are regular (at most 2n changes). Where
//!    nothing reaches the common motion the pencil det(M s² + C s + K) ≡ 0 is singular: a
//!    [`SpecError::SingularMassMatrix`] naming the group, at its first coordinate; a null
//!    space that depends on the parameters is reported the same way. The changes are listed in
//!    [`Reduced::changes`]; a changed group's pivot state holds its common motion and the
//!    others' states their motion relative to it. A model with regular matrices is untouched.
//!
//!    The state count is then minimal for a device of springs, dampers and inerters between a
//!    coordinate and the ground — max(deg N, deg D) states for the impedance N(s)/D(s) in
//!    lowest terms — except for **cyclic motions**: a combination of node positions that no
//!    equation depends on (a group of nodes joined to each other only by springs and to the
//!    rest only by dampers or inerters, e.g. the node of `damper(c) + inerter(b)`) keeps its
//!    state with a zero eigenvalue, and a second one (its velocity) when nothing damps it.
//! 3. **Solution.** The unknowns z (accelerations of second-order, rates of first-order
//!    coordinates) enter E linearly — else an error — so E = J z − r with J = ∂E/∂z (the mass
//!    matrix, extended by the damping of first-order nodes and the tyres' σ) and r = −E|_{z=0}.
//!    J splits into independent blocks (connected components of its sparsity). A block of at
//!    most [`SYMBOLIC_BLOCK_MAX`] unknowns is inverted symbolically (adjugate over
//!    determinant; a determinant that simplifies to zero is a singular-mass-matrix error).
//!    A larger block is a [`NumericBlock`]: generated code solves J z = r numerically by LU
//!    decomposition — once at model construction when J depends on parameters only (for a
//!    linear model the whole state matrix is then precomputed), else at each evaluation.
//! 4. **Linear form.** When every rate is linear and homogeneous in the states with
//!    parameter-only coefficients, the model is linear: x′ = A(p) x, with the entries of A
//!    simplified expressions of the parameters (rows of numeric blocks as J⁻¹ ∂r/∂x).

use std::collections::BTreeSet;

use crate::error::SpecError;
use crate::expr::{Expr, Sym};
use crate::lagrange::{CoordKind, System};
use crate::singular::{CoordChange, GenericPoint, find_change, transform};
use crate::spec::Origin;
use crate::suggest::suggest;

/// The largest block of the mass matrix inverted symbolically.
pub const SYMBOLIC_BLOCK_MAX: usize = 3;

/// What a state is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StateKind {
    /// The position of a second-order coordinate.
    Position,
    /// The velocity of a second-order coordinate (named `d_<q>`).
    Velocity,
    /// A first-order coordinate (a damped massless node or a tyre state).
    FirstOrder,
}

/// One state of the first-order form.
#[derive(Clone, Debug, PartialEq)]
pub struct State {
    /// Its name.
    pub name: String,
    /// Its kind.
    pub kind: StateKind,
    /// The coordinate it belongs to.
    pub coord: usize,
}

/// A block of the mass matrix too large to invert symbolically: J z = r.
#[derive(Clone, Debug)]
pub struct NumericBlock {
    /// The states whose rates z are (in the order of `matrix`'s columns).
    pub states: Vec<usize>,
    /// The matrix J (rows are equations, columns unknowns).
    pub matrix: Vec<Vec<Expr>>,
    /// The right-hand side r.
    pub rhs: Vec<Expr>,
    /// Whether J depends on parameters only.
    pub constant: bool,
    /// Names of its coordinates (for error messages).
    pub coords: Vec<String>,
}

/// A symbolically inverted block whose determinant must not vanish.
#[derive(Clone, Debug)]
pub struct Determinant {
    /// The determinant of J for the block.
    pub det: Expr,
    /// Names of its coordinates.
    pub coords: Vec<String>,
}

/// The linear form x′ = A x.
#[derive(Clone, Debug)]
pub struct Linear {
    /// Rows of A for states with symbolic rates (`None` for rows of numeric blocks).
    pub rows: Vec<Option<Vec<Expr>>>,
    /// For each numeric block, ∂r/∂x (one row per unknown, one column per state).
    pub block_jacobians: Vec<Vec<Vec<Expr>>>,
}

/// The first-order form of a model.
#[derive(Clone, Debug)]
pub struct Reduced {
    /// The resolved system.
    pub system: System,
    /// Lagrange's (and the tyres') equations per coordinate, after elimination (zero for
    /// eliminated coordinates).
    pub equations: Vec<Expr>,
    /// Eliminated coordinates and their solutions.
    pub eliminated: Vec<(usize, Expr)>,
    /// The states, in state-vector order.
    pub states: Vec<State>,
    /// The rate of each state (`None` where a numeric block gives it).
    pub rates: Vec<Option<Expr>>,
    /// Numeric blocks.
    pub numeric: Vec<NumericBlock>,
    /// Determinants of symbolically inverted blocks of more than one unknown.
    pub determinants: Vec<Determinant>,
    /// Kinetic energy after elimination.
    pub kinetic: Expr,
    /// Potential energy after elimination.
    pub potential: Expr,
    /// The linear form, if the model is linear.
    pub linear: Option<Linear>,
    /// Initial state values.
    pub initial: Vec<f64>,
    /// `state_of[coord][order]`: the state holding coordinate `coord`'s derivative `order`.
    pub state_of: Vec<[Option<usize>; 2]>,
    /// The changes of coordinates made for singular leading matrices, in order (empty for a
    /// model whose mass matrix is regular). After them a pivot's state holds the common
    /// motion of its group and the group's other coordinates are relative to it.
    pub changes: Vec<CoordChange>,
}

fn order_present(eqs: &[Expr], n: usize) -> (Vec<bool>, Vec<bool>, Vec<BTreeSet<Sym>>) {
    let mut acc = vec![false; n];
    let mut vel = vec![false; n];
    let mut sets = Vec::with_capacity(eqs.len());
    for e in eqs {
        let mut s = BTreeSet::new();
        e.symbols(&mut s);
        for sym in &s {
            if let Sym::Coord(i, k) = sym {
                match k {
                    1 => vel[*i as usize] = true,
                    2 => acc[*i as usize] = true,
                    _ => {}
                }
            }
        }
        sets.push(s);
    }
    (acc, vel, sets)
}

/// Solves A X = B by Gaussian elimination with partial pivoting (A is n×n, B is n×m).
/// Returns `None` when a pivot is below 1e-13 times the largest entry of A (singular).
// Index loops read like the textbook elimination they implement.
#[allow(clippy::needless_range_loop)]
pub fn solve_dense(mut a: Vec<Vec<f64>>, mut b: Vec<Vec<f64>>) -> Option<Vec<Vec<f64>>> {
    let n = a.len();
    let scale = a.iter().flatten().fold(0.0f64, |m, x| m.max(x.abs()));
    if !(scale > 0.0 && scale.is_finite()) {
        return None;
    }
    for col in 0..n {
        let piv = (col..n).max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))?;
        if a[piv][col].abs() <= 1e-13 * scale {
            return None;
        }
        a.swap(col, piv);
        b.swap(col, piv);
        for row in col + 1..n {
            let f = a[row][col] / a[col][col];
            if f != 0.0 {
                for k in col..n {
                    a[row][k] -= f * a[col][k];
                }
                for k in 0..b[row].len() {
                    b[row][k] -= f * b[col][k];
                }
            }
        }
    }
    for col in (0..n).rev() {
        for k in 0..b[col].len() {
            let mut s = b[col][k];
            for j in col + 1..n {
                s -= a[col][j] * b[j][k];
            }
            b[col][k] = s / a[col][col];
        }
    }
    Some(b)
}

fn det(m: &[Vec<Expr>]) -> Expr {
    match m.len() {
        1 => m[0][0].clone(),
        2 => m[0][0].mul(&m[1][1]).sub(&m[0][1].mul(&m[1][0])),
        _ => {
            let mut terms = Vec::new();
            for (j, top) in m[0].iter().enumerate() {
                if top.is_zero() {
                    continue;
                }
                let minor: Vec<Vec<Expr>> = m[1..]
                    .iter()
                    .map(|row| {
                        row.iter()
                            .enumerate()
                            .filter(|(k, _)| *k != j)
                            .map(|(_, x)| x.clone())
                            .collect()
                    })
                    .collect();
                let t = top.mul(&det(&minor));
                terms.push(if j.is_multiple_of(2) { t } else { t.neg() });
            }
            Expr::sum(terms)
        }
    }
}

fn cofactor(m: &[Vec<Expr>], i: usize, j: usize) -> Expr {
    let minor: Vec<Vec<Expr>> = m
        .iter()
        .enumerate()
        .filter(|(r, _)| *r != i)
        .map(|(_, row)| {
            row.iter()
                .enumerate()
                .filter(|(k, _)| *k != j)
                .map(|(_, x)| x.clone())
                .collect()
        })
        .collect();
    let d = if minor.is_empty() {
        Expr::one()
    } else {
        det(&minor)
    };
    if (i + j).is_multiple_of(2) {
        d
    } else {
        d.neg()
    }
}

fn find(parent: &mut [usize], i: usize) -> usize {
    let mut r = i;
    while parent[r] != r {
        r = parent[r];
    }
    let mut k = i;
    while parent[k] != r {
        let next = parent[k];
        parent[k] = r;
        k = next;
    }
    r
}

impl Reduced {
    /// Derives and reduces a system (see the module documentation).
    pub fn new(system: System) -> Result<Reduced, SpecError> {
        let n = system.coords.len();
        let mut eqs = system.equations();
        let (mut kinetic, mut potential) = (system.kinetic.clone(), system.potential.clone());
        let is_param = |s: &Sym| matches!(s, Sym::Param(_));

        // Derivatives above the second.
        for (i, e) in eqs.iter().enumerate() {
            if e.any_sym(&|s| matches!(s, Sym::Coord(_, k) if *k > 2)) {
                let origin = system.blame(i, |e| {
                    e.any_sym(&|s| matches!(s, Sym::Coord(_, k) if *k > 2))
                });
                return Err(SpecError::DerivativeTooHigh {
                    name: system.coords[i].name.clone(),
                    origin,
                });
            }
        }

        // 1–2. Elimination and classification, repeated after every change of coordinates
        // that lowers a singular leading matrix (module docs, `crate::singular`). Each change
        // lowers one coordinate's order, so at most 2n rounds happen.
        let mut eliminated: Vec<(usize, Expr)> = Vec::new();
        let mut gone = vec![false; n];
        let mut changes: Vec<CoordChange> = Vec::new();
        let point = GenericPoint::new(&system);
        let (acc, sets, live, second, first) = loop {
            loop {
                let (acc, vel, _) = order_present(&eqs, n);
                let Some(j) = (0..n).find(|&j| {
                    !gone[j] && !acc[j] && !vel[j] && system.coords[j].kind != CoordKind::Tyre
                }) else {
                    break;
                };
                let q = Sym::Coord(j as u32, 0);
                let kappa = eqs[j].diff(q);
                let c = &system.coords[j];
                if kappa.is_zero() {
                    // After a change of coordinates this is a singular pencil: the group's
                    // common motion meets no inertia, damping or stiffness.
                    if let Some(ch) = changes.iter().rev().find(|ch| ch.pivot == j) {
                        let mut coords = vec![c.name.clone()];
                        coords.extend(
                            ch.relative
                                .iter()
                                .map(|(i, _)| system.coords[*i].name.clone()),
                        );
                        return Err(SpecError::SingularMassMatrix {
                            coords,
                            origin: c.origin,
                        });
                    }
                    return Err(SpecError::Unconstrained {
                        coord: c.name.clone(),
                        origin: c.origin,
                    });
                }
                if kappa.depends_on(q) {
                    return Err(SpecError::NotEliminable {
                        coord: c.name.clone(),
                        origin: c.origin,
                    });
                }
                let rest = eqs[j].subst(&|s| (*s == q).then(Expr::zero));
                let sol = rest.div(&kappa).neg();
                let sub = |e: &Expr| {
                    if e.depends_on(q) {
                        e.subst(&|s| (*s == q).then(|| sol.clone()))
                    } else {
                        e.clone()
                    }
                };
                for e in eqs.iter_mut() {
                    *e = sub(e);
                }
                for (_, s) in eliminated.iter_mut() {
                    *s = sub(s);
                }
                kinetic = sub(&kinetic);
                potential = sub(&potential);
                eqs[j] = Expr::zero();
                gone[j] = true;
                eliminated.push((j, sol));
            }

            let (acc, _vel, sets) = order_present(&eqs, n);
            let live: Vec<usize> = (0..n).filter(|&j| !gone[j]).collect();
            let second: Vec<usize> = live.iter().copied().filter(|&j| acc[j]).collect();
            let first: Vec<usize> = live.iter().copied().filter(|&j| !acc[j]).collect();
            let mut found = find_change(&system, &eqs, &second, 2, &point)?;
            if found.is_none() {
                found = find_change(&system, &eqs, &first, 1, &point)?;
            }
            let Some((change, row, weights)) = found else {
                break (acc, sets, live, second, first);
            };
            if changes.len() > 2 * n {
                return Err(SpecError::SingularMassMatrix {
                    coords: vec![system.coords[change.pivot].name.clone()],
                    origin: system.coords[change.pivot].origin,
                });
            }
            transform(&mut eqs, &change, row, &weights);
            for (_, s) in eliminated.iter_mut() {
                *s = change.apply(s);
            }
            kinetic = change.apply(&kinetic);
            potential = change.apply(&potential);
            changes.push(change);
        };

        let mut states = Vec::new();
        let mut state_of = vec![[None, None]; n];
        for &j in &second {
            state_of[j][0] = Some(states.len());
            states.push(State {
                name: system.coords[j].name.clone(),
                kind: StateKind::Position,
                coord: j,
            });
        }
        for &j in &second {
            state_of[j][1] = Some(states.len());
            states.push(State {
                name: format!("d_{}", system.coords[j].name),
                kind: StateKind::Velocity,
                coord: j,
            });
        }
        for &j in &first {
            state_of[j][0] = Some(states.len());
            states.push(State {
                name: system.coords[j].name.clone(),
                kind: StateKind::FirstOrder,
                coord: j,
            });
        }

        // State names must be unique (a coordinate `d_q` beside a second-order `q` is not).
        for (k, st) in states.iter().enumerate() {
            if states[..k].iter().any(|o| o.name == st.name) {
                return Err(SpecError::Duplicate {
                    name: st.name.clone(),
                    origin: system.coords[st.coord].origin,
                });
            }
        }

        // 3. The unknowns of each live coordinate's equation.
        let is_unknown = |s: &Sym| matches!(s, Sym::Coord(i, k) if !gone[*i as usize] && *k == if acc[*i as usize] { 2 } else { 1 });
        let pos_of = |j: usize| live.iter().position(|&x| x == j).expect("live");
        let m = live.len();
        let mut jac: Vec<Vec<(usize, Expr)>> = vec![Vec::new(); m];
        let mut parent: Vec<usize> = (0..m).collect();
        let mut r = Vec::with_capacity(m);
        for (a, &i) in live.iter().enumerate() {
            for s in &sets[i] {
                if !is_unknown(s) {
                    continue;
                }
                let Sym::Coord(k, _) = s else { unreachable!() };
                let d = eqs[i].diff(*s);
                if d.any_sym(&is_unknown) {
                    let origin = system.blame(i, |e| {
                        let mut set = BTreeSet::new();
                        e.symbols(&mut set);
                        set.iter()
                            .filter(|x| is_unknown(x))
                            .any(|x| e.diff(*x).any_sym(&is_unknown))
                    });
                    return Err(SpecError::NonlinearInAccelerations {
                        coord: system.coords[i].name.clone(),
                        origin,
                    });
                }
                let b = pos_of(*k as usize);
                jac[a].push((b, d));
                let (ra, rb) = (find(&mut parent, a), find(&mut parent, b));
                parent[ra] = rb;
            }
            r.push(eqs[i].subst(&|s| is_unknown(s).then(Expr::zero)).neg());
        }
        // Components.
        let mut comps: Vec<Vec<usize>> = Vec::new();
        let mut comp_of = vec![usize::MAX; m];
        for a in 0..m {
            let root = find(&mut parent, a);
            if comp_of[root] == usize::MAX {
                comp_of[root] = comps.len();
                comps.push(Vec::new());
            }
            comps[comp_of[root]].push(a);
        }
        let mut rates: Vec<Option<Expr>> = vec![None; states.len()];
        for &j in &second {
            rates[state_of[j][0].unwrap()] = Some(Expr::sym(Sym::Coord(j as u32, 1)));
        }
        let rate_state = |j: usize| {
            if acc[j] {
                state_of[j][1].unwrap()
            } else {
                state_of[j][0].unwrap()
            }
        };
        let mut numeric = Vec::new();
        let mut determinants = Vec::new();
        for comp in &comps {
            let names: Vec<String> = comp
                .iter()
                .map(|&a| system.coords[live[a]].name.clone())
                .collect();
            let origin = system.coords[live[comp[0]]].origin;
            let matrix: Vec<Vec<Expr>> = comp
                .iter()
                .map(|&a| {
                    comp.iter()
                        .map(|&b| {
                            jac[a]
                                .iter()
                                .find(|(c, _)| *c == b)
                                .map_or(Expr::zero(), |(_, e)| e.clone())
                        })
                        .collect()
                })
                .collect();
            if comp.len() <= SYMBOLIC_BLOCK_MAX {
                let d = det(&matrix);
                if d.is_zero() {
                    return Err(SpecError::SingularMassMatrix {
                        coords: names,
                        origin,
                    });
                }
                if comp.len() > 1 {
                    determinants.push(Determinant {
                        det: d.clone(),
                        coords: names.clone(),
                    });
                }
                let inv_det = d.powi(-1);
                for (row, &a) in comp.iter().enumerate() {
                    let mut parts = Vec::new();
                    for (col, &b) in comp.iter().enumerate() {
                        // (J⁻¹)_{row,col} = cofactor(col,row) / det
                        let cof = cofactor(&matrix, col, row);
                        if !cof.is_zero() && !r[b].is_zero() {
                            parts.push(cof.mul(&r[b]));
                        }
                    }
                    rates[rate_state(live[a])] = Some(Expr::sum(parts).mul(&inv_det));
                }
            } else {
                let constant = matrix
                    .iter()
                    .flatten()
                    .all(|e| !e.any_sym(&|s| !is_param(s)));
                // Singular at the defaults (with the state at zero): report at compile time.
                let vals = system.param_values(&system.defaults());
                let num: Vec<Vec<f64>> = matrix
                    .iter()
                    .map(|row| {
                        row.iter()
                            .map(|e| {
                                e.eval(&|s| match s {
                                    Sym::Param(i) => vals[*i as usize],
                                    _ => 0.0,
                                })
                            })
                            .collect()
                    })
                    .collect();
                let eye: Vec<Vec<f64>> = (0..comp.len())
                    .map(|i| {
                        (0..comp.len())
                            .map(|j| f64::from(u8::from(i == j)))
                            .collect()
                    })
                    .collect();
                if solve_dense(num, eye).is_none() {
                    return Err(SpecError::SingularMassMatrix {
                        coords: names,
                        origin,
                    });
                }
                numeric.push(NumericBlock {
                    states: comp.iter().map(|&a| rate_state(live[a])).collect(),
                    matrix,
                    rhs: comp.iter().map(|&a| r[a].clone()).collect(),
                    constant,
                    coords: names,
                });
            }
        }

        // Initial values.
        let mut initial = vec![0.0; states.len()];
        for init in &system.initial {
            match states.iter().position(|s| s.name == init.state) {
                Some(k) => initial[k] = init.value,
                None => {
                    return Err(SpecError::UnknownState {
                        name: init.state.clone(),
                        origin: init.origin,
                        suggestions: suggest(&init.state, states.iter().map(|s| s.name.as_str())),
                    });
                }
            }
        }

        let mut red = Reduced {
            system,
            equations: eqs,
            eliminated,
            states,
            rates,
            numeric,
            determinants,
            kinetic,
            potential,
            linear: None,
            initial,
            state_of,
            changes,
        };
        red.linear = red.linear_form();
        Ok(red)
    }

    /// The state index of a symbol, if it is a state.
    pub fn state_index(&self, s: &Sym) -> Option<usize> {
        match s {
            Sym::Coord(i, k) if *k < 2 => self.state_of[*i as usize][*k as usize],
            _ => None,
        }
    }

    /// The symbol of state `k`.
    pub fn state_sym(&self, k: usize) -> Sym {
        let st = &self.states[k];
        Sym::Coord(st.coord as u32, u8::from(st.kind == StateKind::Velocity))
    }

    /// Whether the expression is linear and homogeneous in the states with parameter-only
    /// coefficients; if so, its coefficients by state.
    pub fn linear_coefficients(&self, e: &Expr) -> Option<Vec<Expr>> {
        let ns = self.states.len();
        let mut row = vec![Expr::zero(); ns];
        let mut seen = BTreeSet::new();
        e.symbols(&mut seen);
        for s in &seen {
            match s {
                Sym::Param(_) => {}
                _ => {
                    let k = self.state_index(s)?;
                    let d = e.diff(*s);
                    if d.any_sym(&|x| !matches!(x, Sym::Param(_))) {
                        return None;
                    }
                    row[k] = d;
                }
            }
        }
        // Homogeneous: no term without a state.
        let rest = e.subst(&|s| self.state_index(s).map(|_| Expr::zero()));
        if !rest.is_zero() {
            return None;
        }
        Some(row)
    }

    fn linear_form(&self) -> Option<Linear> {
        let mut rows = Vec::new();
        for rate in &self.rates {
            rows.push(match rate {
                Some(e) => Some(self.linear_coefficients(e)?),
                None => None,
            });
        }
        let mut block_jacobians = Vec::new();
        for b in &self.numeric {
            if !b.constant {
                return None;
            }
            let mut jr = Vec::new();
            for e in &b.rhs {
                jr.push(self.linear_coefficients(e)?);
            }
            block_jacobians.push(jr);
        }
        Some(Linear {
            rows,
            block_jacobians,
        })
    }

    /// Whether the model is linear, x′ = A(p) x.
    pub fn is_linear(&self) -> bool {
        self.linear.is_some()
    }

    /// The state names in order.
    pub fn state_names(&self) -> Vec<String> {
        self.states.iter().map(|s| s.name.clone()).collect()
    }

    /// The printable name of a symbol in the first-order form: parameters by name, states by
    /// state name, other derivatives as `q'`.
    pub fn state_sym_name(&self, s: &Sym) -> String {
        match self.state_index(s) {
            Some(k) => self.states[k].name.clone(),
            None => self.system.sym_name(s),
        }
    }

    pub(crate) fn env<'a>(
        &self,
        vals: &'a [f64],
        t: f64,
        x: &'a [f64],
    ) -> impl Fn(&Sym) -> f64 + 'a {
        let idx: Vec<Option<usize>> = (0..self.system.coords.len() * 2)
            .map(|c| self.state_of[c / 2][c % 2])
            .collect();
        move |s: &Sym| match s {
            Sym::Param(i) => vals[*i as usize],
            Sym::Time => t,
            Sym::Coord(i, k) if *k < 2 => {
                idx[*i as usize * 2 + *k as usize].map_or(f64::NAN, |j| x[j])
            }
            Sym::Coord(..) => f64::NAN,
        }
    }

    /// Evaluates x′ = f(t, x) at base parameter values `base` (derived ones computed), by
    /// interpreting the expressions. Slow; meant for tests and run-time checks.
    pub fn rhs_at(&self, base: &[f64], t: f64, x: &[f64]) -> Option<Vec<f64>> {
        let vals = self.system.param_values(base);
        let env = self.env(&vals, t, x);
        let mut dx: Vec<f64> = self
            .rates
            .iter()
            .map(|r| r.as_ref().map_or(0.0, |e| e.eval(&env)))
            .collect();
        for b in &self.numeric {
            let a: Vec<Vec<f64>> = b
                .matrix
                .iter()
                .map(|row| row.iter().map(|e| e.eval(&env)).collect())
                .collect();
            let rhs: Vec<Vec<f64>> = b.rhs.iter().map(|e| vec![e.eval(&env)]).collect();
            let z = solve_dense(a, rhs)?;
            for (k, &s) in b.states.iter().enumerate() {
                dx[s] = z[k][0];
            }
        }
        Some(dx)
    }

    /// The state matrix A at base parameter values `base`, or `None` if the model is not
    /// linear or a numeric block is singular there.
    pub fn state_matrix_at(&self, base: &[f64]) -> Option<Vec<Vec<f64>>> {
        let lin = self.linear.as_ref()?;
        let vals = self.system.param_values(base);
        let x = vec![0.0; self.states.len()];
        let env = self.env(&vals, 0.0, &x);
        let ns = self.states.len();
        let mut a: Vec<Vec<f64>> = lin
            .rows
            .iter()
            .map(|row| match row {
                Some(r) => r.iter().map(|e| e.eval(&env)).collect(),
                None => vec![0.0; ns],
            })
            .collect();
        for (b, jr) in self.numeric.iter().zip(&lin.block_jacobians) {
            let m: Vec<Vec<f64>> = b
                .matrix
                .iter()
                .map(|row| row.iter().map(|e| e.eval(&env)).collect())
                .collect();
            let rhs: Vec<Vec<f64>> = jr
                .iter()
                .map(|row| row.iter().map(|e| e.eval(&env)).collect())
                .collect();
            let z = solve_dense(m, rhs)?;
            for (k, &s) in b.states.iter().enumerate() {
                a[s] = z[k].clone();
            }
        }
        Some(a)
    }

    /// Kinetic and potential energy at a state.
    pub fn energies_at(&self, base: &[f64], x: &[f64]) -> (f64, f64) {
        let vals = self.system.param_values(base);
        let env = self.env(&vals, 0.0, x);
        (self.kinetic.eval(&env), self.potential.eval(&env))
    }

    /// The derivation as text: energies, Lagrange's equations, eliminations and the
    /// first-order form.
    pub fn describe(&self) -> String {
        use std::fmt::Write as _;
        let sys = &self.system;
        let name = |s: &Sym| sys.sym_name(s);
        let mut out = String::new();
        writeln!(out, "model {}", sys.name).unwrap();
        for p in &sys.params[sys.n_base..] {
            if let Some(d) = &p.derived {
                writeln!(out, "derived {} = {}", p.name, d.to_text(&name)).unwrap();
            }
        }
        writeln!(out, "T = {}", sys.kinetic.to_text(&name)).unwrap();
        writeln!(out, "V = {}", sys.potential.to_text(&name)).unwrap();
        writeln!(out, "D = {}", sys.dissipation.to_text(&name)).unwrap();
        writeln!(out, "equations (each = 0):").unwrap();
        for (i, e) in self.equations.iter().enumerate() {
            if !e.is_zero() {
                writeln!(out, "  [{}] {}", sys.coords[i].name, e.to_text(&name)).unwrap();
            }
        }
        for (j, sol) in &self.eliminated {
            writeln!(
                out,
                "eliminated {} = {}",
                sys.coords[*j].name,
                sol.to_text(&name)
            )
            .unwrap();
        }
        writeln!(out, "states: {}", self.state_names().join(", ")).unwrap();
        writeln!(out, "first-order form:").unwrap();
        let sname = |s: &Sym| self.state_sym_name(s);
        for (k, st) in self.states.iter().enumerate() {
            match &self.rates[k] {
                Some(e) => writeln!(out, "  {}' = {}", st.name, e.to_text(&sname)).unwrap(),
                None => writeln!(out, "  {}' = (numeric solve)", st.name).unwrap(),
            }
        }
        for b in &self.numeric {
            writeln!(
                out,
                "numeric block of {}: J z = r solved by LU",
                b.coords.join(", ")
            )
            .unwrap();
        }
        out
    }
}

impl System {
    /// The origin of the first element whose own contribution to equation `i` satisfies
    /// `pred` (the coordinate's declaration if none does).
    pub fn blame(&self, i: usize, pred: impl Fn(&Expr) -> bool) -> Origin {
        for c in &self.contributions {
            let q = Expr::sum(c.q.iter().filter(|(j, _)| *j == i).map(|(_, f)| f.clone()));
            let e = if self.coords[i].kind == CoordKind::Tyre {
                Expr::zero()
            } else {
                System::lagrange(i, &c.t, &c.v, &c.d, &q)
            };
            if pred(&e) {
                return c.origin;
            }
        }
        for t in &self.tyres {
            if t.state == i && pred(&t.residual) {
                return t.origin;
            }
        }
        self.coords[i].origin
    }
}

/// Resolves, derives and reduces a spec in one call.
pub fn derive(spec: &crate::spec::Spec) -> Result<Reduced, SpecError> {
    Reduced::new(System::build(spec)?)
}
