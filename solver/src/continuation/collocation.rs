//! Orthogonal collocation of periodic orbits: the mesh, the Lagrange basis, the residual and
//! Jacobian of the collocation system, and the monodromy matrix (see the module docs).

use nalgebra::{DMatrix, DVector};

use super::system::ParamSystem;

/// Gauss–Legendre points and weights on [0, 1] by Newton on Pₘ (converges to round-off from
/// the Chebyshev-like guesses cos(π(k − ¼)/(m + ½)); at most 100 iterations each).
pub(crate) fn gauss_legendre(m: usize) -> (Vec<f64>, Vec<f64>) {
    let mut nodes = Vec::with_capacity(m);
    let mut weights = Vec::with_capacity(m);
    for k in 1..=m {
        let mut x = (std::f64::consts::PI * (k as f64 - 0.25) / (m as f64 + 0.5)).cos();
        let mut dp = 1.0;
        for _ in 0..100 {
            // P_m(x) and P_m'(x) by the three-term recurrence.
            let (mut p0, mut p1) = (1.0, x);
            for j in 2..=m {
                let p2 = ((2 * j - 1) as f64 * x * p1 - (j - 1) as f64 * p0) / j as f64;
                p0 = p1;
                p1 = p2;
            }
            let pm = if m == 0 { 1.0 } else { p1 };
            let pm1 = if m == 1 { 1.0 } else { p0 };
            dp = m as f64 * (x * pm - pm1) / (x * x - 1.0);
            let dx = pm / dp;
            x -= dx;
            if dx.abs() < 1e-16 {
                break;
            }
        }
        nodes.push(0.5 * (1.0 - x));
        weights.push(1.0 / ((1.0 - x * x) * dp * dp));
    }
    // Ascending order on [0, 1]; weights on [−1, 1] are 2/((1 − x²)P′²), halved for [0, 1].
    (nodes, weights)
}

/// Values ℓᵢ(σ) of the Lagrange basis on the nodes σᵢ = i/m, i = 0..=m.
pub(crate) fn lagrange(m: usize, s: f64) -> Vec<f64> {
    (0..=m)
        .map(|i| {
            let si = i as f64 / m as f64;
            (0..=m)
                .filter(|&k| k != i)
                .map(|k| {
                    let sk = k as f64 / m as f64;
                    (s - sk) / (si - sk)
                })
                .product()
        })
        .collect()
}

/// Derivatives ℓᵢ′(σ).
pub(crate) fn lagrange_derivative(m: usize, s: f64) -> Vec<f64> {
    (0..=m)
        .map(|i| {
            let si = i as f64 / m as f64;
            let mut total = 0.0;
            for l in (0..=m).filter(|&l| l != i) {
                let mut prod = 1.0 / (si - l as f64 / m as f64);
                for k in (0..=m).filter(|&k| k != i && k != l) {
                    let sk = k as f64 / m as f64;
                    prod *= (s - sk) / (si - sk);
                }
                total += prod;
            }
            total
        })
        .collect()
}

/// A collocation mesh of `ntst` intervals (0 = τ₀ < … < τ_ntst = 1) with `ncol` Gauss points
/// each.
#[derive(Debug, Clone)]
pub(crate) struct Scheme {
    pub ntst: usize,
    /// The mesh points τ₀ = 0 < … < τ_ntst = 1.
    pub mesh: Vec<f64>,
    pub ncol: usize,
    pub n: usize,
    pub weights: Vec<f64>,
    /// ℓᵢ(z_k), `basis[k][i]`.
    pub basis: Vec<Vec<f64>>,
    /// ℓᵢ′(z_k).
    pub dbasis: Vec<Vec<f64>>,
}

impl Scheme {
    /// The uniform mesh.
    pub fn new(ntst: usize, ncol: usize, n: usize) -> Self {
        let mesh = (0..=ntst).map(|j| j as f64 / ntst as f64).collect();
        Self::with_mesh(mesh, ncol, n)
    }

    /// The mesh `mesh` (increasing from 0 to 1).
    pub fn with_mesh(mesh: Vec<f64>, ncol: usize, n: usize) -> Self {
        let (z, weights) = gauss_legendre(ncol);
        let basis = z.iter().map(|&s| lagrange(ncol, s)).collect();
        let dbasis = z.iter().map(|&s| lagrange_derivative(ncol, s)).collect();
        Self {
            ntst: mesh.len() - 1,
            mesh,
            ncol,
            n,
            weights,
            basis,
            dbasis,
        }
    }

    /// Number of distinct nodes (x(1) = x(0) is one node).
    pub fn nodes(&self) -> usize {
        self.ntst * self.ncol
    }

    /// Length of the unknown vector (nodes, T, p).
    pub fn len(&self) -> usize {
        self.nodes() * self.n + 2
    }

    /// Length of interval j.
    pub fn h(&self, j: usize) -> f64 {
        self.mesh[j + 1] - self.mesh[j]
    }

    /// τ of global node g.
    pub fn node_time(&self, g: usize) -> f64 {
        let (j, i) = (g / self.ncol, g % self.ncol);
        self.mesh[j] + self.h(j) * i as f64 / self.ncol as f64
    }

    /// The profile `x` (on this mesh) at the nodes of `other`.
    pub fn interpolate(&self, x: &[f64], other: &Scheme) -> Vec<f64> {
        (0..other.nodes())
            .flat_map(|g| self.state_at(x, other.node_time(g)))
            .collect()
    }

    /// A mesh of the same size that equidistributes the error monitor of the profile `x`:
    /// the local error of degree-m collocation is ~ h^{m+1}|x^{(m+1)}|, and x^{(m+1)} is
    /// estimated from the jumps of the (piecewise constant) m-th derivative between
    /// neighbouring intervals, as in AUTO; the density ρ = |x^{(m+1)}|^{1/(m+1)} (with a floor
    /// of 1 % of its mean, so that no interval grows without bound) is then equidistributed.
    pub fn adapted_mesh(&self, x: &[f64]) -> Vec<f64> {
        let (n, m, ntst) = (self.n, self.ncol, self.ntst);
        // m-th derivative on interval j: Σᵢ xᵢ m!/Πₖ≠ᵢ(σᵢ − σₖ) / hⱼᵐ.
        let fact: f64 = (1..=m).map(|k| k as f64).product();
        let coef: Vec<f64> = (0..=m)
            .map(|i| {
                let si = i as f64 / m as f64;
                fact / (0..=m)
                    .filter(|&k| k != i)
                    .map(|k| si - k as f64 / m as f64)
                    .product::<f64>()
            })
            .collect();
        let dm: Vec<Vec<f64>> = (0..ntst)
            .map(|j| {
                let h = self.h(j).powi(m as i32);
                (0..n)
                    .map(|c| {
                        (0..=m)
                            .map(|i| coef[i] * x[self.node(j, i) * n + c])
                            .sum::<f64>()
                            / h
                    })
                    .collect()
            })
            .collect();
        // |x^{(m+1)}| at mesh point j (periodic), then averaged onto intervals.
        let at_mesh: Vec<f64> = (0..ntst)
            .map(|j| {
                let prev = (j + ntst - 1) % ntst;
                let dist = 0.5 * (self.h(prev) + self.h(j));
                (0..n)
                    .map(|c| (dm[j][c] - dm[prev][c]).abs() / dist)
                    .fold(0.0, f64::max)
            })
            .collect();
        let mut rho: Vec<f64> = (0..ntst)
            .map(|j| (0.5 * (at_mesh[j] + at_mesh[(j + 1) % ntst])).powf(1.0 / (m as f64 + 1.0)))
            .collect();
        let mean = (0..ntst).map(|j| rho[j] * self.h(j)).sum::<f64>();
        if !(mean.is_finite() && mean > 0.0) {
            return self.mesh.clone();
        }
        rho.iter_mut().for_each(|r| *r = r.max(0.01 * mean));
        let cumulative: Vec<f64> = std::iter::once(0.0)
            .chain((0..ntst).scan(0.0, |acc, j| {
                *acc += rho[j] * self.h(j);
                Some(*acc)
            }))
            .collect();
        let total = cumulative[ntst];
        let mut mesh = vec![0.0; ntst + 1];
        let mut j = 0;
        for (k, t) in mesh.iter_mut().enumerate().take(ntst).skip(1) {
            let target = total * k as f64 / ntst as f64;
            while cumulative[j + 1] < target {
                j += 1;
            }
            *t = self.mesh[j] + (target - cumulative[j]) / (rho[j] * self.h(j)) * self.h(j);
        }
        mesh[ntst] = 1.0;
        mesh
    }

    /// Global node of local node i of interval j.
    pub fn node(&self, j: usize, i: usize) -> usize {
        (j * self.ncol + i) % self.nodes()
    }

    /// The state at τ ∈ [0, 1] of the profile `x` (node values).
    pub fn state_at(&self, x: &[f64], tau: f64) -> Vec<f64> {
        let n = self.n;
        let tau = tau.rem_euclid(1.0);
        let j = (self.mesh[1..self.ntst].partition_point(|&t| t <= tau)).min(self.ntst - 1);
        let l = lagrange(self.ncol, (tau - self.mesh[j]) / self.h(j));
        let mut out = vec![0.0; n];
        for (i, li) in l.iter().enumerate() {
            let g = self.node(j, i);
            for c in 0..n {
                out[c] += li * x[g * n + c];
            }
        }
        out
    }

    /// x′(τ) (per unit τ) at every Gauss point, layout [(j·ncol + k)·n + c].
    pub fn gauss_derivatives(&self, x: &[f64]) -> Vec<f64> {
        let (n, m) = (self.n, self.ncol);
        let mut out = vec![0.0; self.nodes() * n];
        for j in 0..self.ntst {
            let h = self.h(j);
            for k in 0..m {
                for i in 0..=m {
                    let g = self.node(j, i);
                    for c in 0..n {
                        out[(j * m + k) * n + c] += self.dbasis[k][i] * x[g * n + c] / h;
                    }
                }
            }
        }
        out
    }

    /// The inner-product weights of the unknowns: 1/nodes on states, 1 on T and p.
    pub fn inner_weights(&self) -> Vec<f64> {
        let mut w = vec![1.0 / self.nodes() as f64; self.len()];
        let l = w.len();
        w[l - 2] = 1.0;
        w[l - 1] = 1.0;
        w
    }

    /// The residual of the collocation equations, the phase condition against `dref` (from
    /// [`Scheme::gauss_derivatives`]) and the last row `row·(u − u0) − h`.
    #[allow(clippy::too_many_arguments)]
    pub fn residual(
        &self,
        sys: &dyn ParamSystem,
        u: &[f64],
        dref: &[f64],
        row: &[f64],
        u0: &[f64],
        h: f64,
        r: &mut DVector<f64>,
    ) {
        let (n, m) = (self.n, self.ncol);
        let len = self.len();
        let (it, ip) = (len - 2, len - 1);
        let (period, p) = (u[it], u[ip]);
        let mut xk = vec![0.0; n];
        let mut dx = vec![0.0; n];
        let mut f = vec![0.0; n];
        let mut phase = 0.0;
        for j in 0..self.ntst {
            let hm = self.h(j);
            for k in 0..m {
                let eq = (j * m + k) * n;
                self.at_gauss(u, j, k, &mut xk, &mut dx);
                sys.rhs(&xk, p, &mut f);
                for c in 0..n {
                    r[eq + c] = dx[c] - period * f[c];
                    phase += hm * self.weights[k] * xk[c] * dref[eq + c];
                }
            }
        }
        r[it] = phase;
        r[ip] = (0..len).map(|q| row[q] * (u[q] - u0[q])).sum::<f64>() - h;
    }

    /// x and x′ (per unit τ) at Gauss point k of interval j.
    fn at_gauss(&self, u: &[f64], j: usize, k: usize, xk: &mut [f64], dx: &mut [f64]) {
        let (n, m) = (self.n, self.ncol);
        let hm = self.h(j);
        xk.iter_mut().for_each(|v| *v = 0.0);
        dx.iter_mut().for_each(|v| *v = 0.0);
        for i in 0..=m {
            let g = self.node(j, i);
            for c in 0..n {
                xk[c] += self.basis[k][i] * u[g * n + c];
                dx[c] += self.dbasis[k][i] * u[g * n + c] / hm;
            }
        }
    }

    /// The Newton matrix of [`Scheme::residual`] at u, condensed interval by interval (the
    /// interior nodes eliminated). `None` if an interval's block is singular.
    pub fn linearise(
        &self,
        sys: &dyn ParamSystem,
        u: &[f64],
        dref: &[f64],
        row: &[f64],
    ) -> Option<Linearised> {
        let (n, m) = (self.n, self.ncol);
        let len = self.len();
        let (period, p) = (u[len - 2], u[len - 1]);
        let mut a = DMatrix::<f64>::zeros(n, n);
        let mut xk = vec![0.0; n];
        let mut dx = vec![0.0; n];
        let mut f = vec![0.0; n];
        let mut fp = vec![0.0; n];
        let mut phase_row = vec![0.0; len];
        let mut blocks = Vec::with_capacity(self.ntst);
        for j in 0..self.ntst {
            let hm = self.h(j);
            // Rows: the m·n equations; columns: local nodes 0..=m, then T and p.
            let mut d = DMatrix::<f64>::zeros(m * n, (m + 1) * n + 2);
            for k in 0..m {
                self.at_gauss(u, j, k, &mut xk, &mut dx);
                sys.rhs(&xk, p, &mut f);
                sys.jacobian(&xk, p, &mut a);
                sys.dfdp(&xk, p, &mut fp);
                for i in 0..=m {
                    let g = self.node(j, i);
                    let (b, db) = (self.basis[k][i], self.dbasis[k][i] / hm);
                    for c in 0..n {
                        d[(k * n + c, i * n + c)] += db;
                        for e in 0..n {
                            d[(k * n + c, i * n + e)] -= period * b * a[(c, e)];
                        }
                        phase_row[g * n + c] +=
                            hm * self.weights[k] * b * dref[(j * m + k) * n + c];
                    }
                }
                for c in 0..n {
                    d[(k * n + c, (m + 1) * n)] = -f[c];
                    d[(k * n + c, (m + 1) * n + 1)] = -period * fp[c];
                }
            }
            let lu = d.columns(n, m * n).into_owned().lu();
            let mut rest = DMatrix::<f64>::zeros(m * n, n + 2);
            rest.columns_mut(0, n).copy_from(&d.columns(0, n));
            rest.columns_mut(n, 2).copy_from(&d.columns((m + 1) * n, 2));
            let y = lu.solve(&rest)?;
            if y.iter().any(|v| !v.is_finite()) {
                return None;
            }
            blocks.push(Block { lu, y });
        }
        Some(Linearised {
            scheme: self.clone(),
            blocks,
            rows: [phase_row, row.to_vec()],
        })
    }
}

/// One interval's condensation: E = [D_interior D_end] factored, and
/// Y = E⁻¹ [D_start d_T d_p].
#[derive(Debug, Clone)]
struct Block {
    lu: nalgebra::LU<f64, nalgebra::Dyn, nalgebra::Dyn>,
    y: DMatrix<f64>,
}

/// The Newton matrix of the collocation system in condensed form.
///
/// Interval j's equations E [δI_j; δx_{j+1}] + D_start δx_j + d_T δT + d_p δp = r_j give
/// [δI_j; δx_{j+1}] = E⁻¹ r_j − Y [δx_j; δT; δp]; the last n of these are the condensed
/// equations in the mesh values, and the first (m − 1)n are substituted into the phase and
/// arclength rows. The condensed system (NTST·n + 2 unknowns) is solved densely.
#[derive(Debug, Clone)]
pub(crate) struct Linearised {
    scheme: Scheme,
    blocks: Vec<Block>,
    rows: [Vec<f64>; 2],
}

impl Linearised {
    /// Solves J δ = r for the full unknown vector.
    ///
    /// The condensed equations δx_{j+1} + A_j δx_j + c_j β = z_j (β = (δT, δp), cyclic in j)
    /// are eliminated left to right: merging the equations that link δx₀ with δx_j and those
    /// that link δx_j with δx_{j+1} removes δx_j by Gaussian elimination with partial
    /// pivoting over the 2n stacked rows (AUTO's stable alternative to single shooting, which
    /// would multiply the A_j out), and the two border rows are reduced alongside. What is
    /// left is n + 2 equations in (δx₀, β); back-substitution then recovers every δx_j and
    /// the interior nodes. O(NTST·n³) work.
    pub fn solve(&self, r: &DVector<f64>) -> Option<DVector<f64>> {
        let s = &self.scheme;
        let (n, m, ntst) = (s.n, s.ncol, s.ntst);
        let len = s.len();
        let nb = ntst * n;
        let (ct, cp) = (nb, nb + 1);
        let bot = (m - 1) * n;
        // z_j = E⁻¹ r_j.
        let mut zs = Vec::with_capacity(ntst);
        for (j, b) in self.blocks.iter().enumerate() {
            zs.push(b.lu.solve(&r.rows(j * m * n, m * n).into_owned())?);
        }
        // The border rows over (mesh values, T, p) with the interior nodes substituted.
        let mut border = DMatrix::<f64>::zeros(2, nb + 3);
        for (q, w) in self.rows.iter().enumerate() {
            border[(q, nb + 2)] = r[len - 2 + q];
            border[(q, ct)] += w[len - 2];
            border[(q, cp)] += w[len - 1];
            for (j, (b, z)) in self.blocks.iter().zip(&zs).enumerate() {
                for c in 0..n {
                    border[(q, j * n + c)] += w[s.node(j, 0) * n + c];
                }
                for (li, zl) in z.iter().take(bot).enumerate() {
                    let wi = w[s.node(j, 1 + li / n) * n + li % n];
                    if wi == 0.0 {
                        continue;
                    }
                    border[(q, nb + 2)] -= wi * zl;
                    for e in 0..n {
                        border[(q, j * n + e)] -= wi * b.y[(li, e)];
                    }
                    border[(q, ct)] -= wi * b.y[(li, n)];
                    border[(q, cp)] -= wi * b.y[(li, n + 1)];
                }
            }
        }
        // The segment linking δx₀ (columns p) and δx_c (columns q): p δx₀ + q δx_c + cb β = z.
        let block_a = |j: usize| self.blocks[j].y.view((bot, 0), (n, n)).into_owned();
        let block_c = |j: usize| self.blocks[j].y.view((bot, n), (n, 2)).into_owned();
        let block_z = |j: usize| zs[j].rows(bot, n).into_owned();
        let (mut p, mut q, mut cb, mut z) = (
            block_a(0),
            DMatrix::<f64>::identity(n, n),
            block_c(0),
            block_z(0),
        );
        // Columns of the stacked matrix: δx_j | δx₀ | δx_{j+1} | β | rhs.
        let width = 3 * n + 3;
        let mut pivots: Vec<DMatrix<f64>> = Vec::with_capacity(ntst);
        for j in 1..ntst {
            let mut w = DMatrix::<f64>::zeros(2 * n, width);
            w.view_mut((0, 0), (n, n)).copy_from(&q);
            w.view_mut((0, n), (n, n)).copy_from(&p);
            w.view_mut((0, 3 * n), (n, 2)).copy_from(&cb);
            w.view_mut((0, 3 * n + 2), (n, 1)).copy_from(&z);
            w.view_mut((n, 0), (n, n)).copy_from(&block_a(j));
            w.view_mut((n, 2 * n), (n, n)).fill_with_identity();
            w.view_mut((n, 3 * n), (n, 2)).copy_from(&block_c(j));
            w.view_mut((n, 3 * n + 2), (n, 1)).copy_from(&block_z(j));
            for k in 0..n {
                let piv =
                    (k..2 * n).max_by(|&a, &b| w[(a, k)].abs().total_cmp(&w[(b, k)].abs()))?;
                if w[(piv, k)] == 0.0 {
                    return None;
                }
                w.swap_rows(k, piv);
                for row in k + 1..2 * n {
                    let f = w[(row, k)] / w[(k, k)];
                    if f != 0.0 {
                        for col in k..width {
                            w[(row, col)] -= f * w[(k, col)];
                        }
                    }
                }
            }
            // Global columns of the stacked matrix's columns.
            let next = (j + 1) % ntst;
            let global = |col: usize| match col / n {
                0 => j * n + col,
                1 => col - n,
                2 => next * n + col - 2 * n,
                _ => nb + col - 3 * n,
            };
            for bq in 0..2 {
                for k in 0..n {
                    let f = border[(bq, j * n + k)] / w[(k, k)];
                    if f != 0.0 {
                        for col in k..width {
                            border[(bq, global(col))] -= f * w[(k, col)];
                        }
                    }
                }
            }
            p = w.view((n, n), (n, n)).into_owned();
            q = w.view((n, 2 * n), (n, n)).into_owned();
            cb = w.view((n, 3 * n), (n, 2)).into_owned();
            z = w.view((n, 3 * n + 2), (n, 1)).column(0).into_owned();
            pivots.push(w.rows(0, n).into_owned());
        }
        // Close the cycle (δx_c = δx₀) and solve for (δx₀, β) with the border rows.
        let mut k = DMatrix::<f64>::zeros(n + 2, n + 2);
        let mut rhs = DVector::<f64>::zeros(n + 2);
        k.view_mut((0, 0), (n, n)).copy_from(&(&p + &q));
        k.view_mut((0, n), (n, 2)).copy_from(&cb);
        rhs.rows_mut(0, n).copy_from(&z);
        for bq in 0..2 {
            for c in 0..n {
                k[(n + bq, c)] = border[(bq, c)];
            }
            k[(n + bq, n)] = border[(bq, ct)];
            k[(n + bq, n + 1)] = border[(bq, cp)];
            rhs[n + bq] = border[(bq, nb + 2)];
        }
        let small = k.lu().solve(&rhs)?;
        let mut dx = vec![0.0; nb];
        dx[..n].copy_from_slice(&small.as_slice()[..n]);
        let (dt, dp) = (small[n], small[n + 1]);
        // Back-substitution, last merge first.
        for (idx, w) in pivots.iter().enumerate().rev() {
            let j = idx + 1;
            let next = (j + 1) % ntst;
            let mut b = vec![0.0; n];
            for (row, bv) in b.iter_mut().enumerate() {
                let mut v = w[(row, 3 * n + 2)] - w[(row, 3 * n)] * dt - w[(row, 3 * n + 1)] * dp;
                for c in 0..n {
                    v -= w[(row, n + c)] * dx[c] + w[(row, 2 * n + c)] * dx[next * n + c];
                }
                *bv = v;
            }
            for row in (0..n).rev() {
                let mut v = b[row];
                for c in row + 1..n {
                    v -= w[(row, c)] * dx[j * n + c];
                }
                dx[j * n + row] = v / w[(row, row)];
            }
        }
        let mut out = DVector::<f64>::zeros(len);
        out[len - 2] = dt;
        out[len - 1] = dp;
        for (j, b) in self.blocks.iter().enumerate() {
            for c in 0..n {
                out[s.node(j, 0) * n + c] = dx[j * n + c];
            }
            for li in 0..bot {
                let mut v = zs[j][li] - b.y[(li, n)] * dt - b.y[(li, n + 1)] * dp;
                for e in 0..n {
                    v -= b.y[(li, e)] * dx[j * n + e];
                }
                out[s.node(j, 1 + li / n) * n + li % n] = v;
            }
        }
        out.iter().all(|v| v.is_finite()).then_some(out)
    }

    /// The monodromy matrix M = M_{NTST−1} ⋯ M₀ with Mⱼ = −Y_bot[:, ..n] (T and p fixed).
    pub fn monodromy(&self) -> Option<DMatrix<f64>> {
        let s = &self.scheme;
        let (n, m) = (s.n, s.ncol);
        let mut mono: DMatrix<f64> = DMatrix::identity(n, n);
        for b in &self.blocks {
            let mj = -b.y.view(((m - 1) * n, 0), (n, n)).into_owned();
            mono = mj * mono;
        }
        mono.iter().all(|v: &f64| v.is_finite()).then_some(mono)
    }
}
