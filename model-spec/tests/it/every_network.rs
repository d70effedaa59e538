//! Every series-parallel network of springs, dampers and inerters with 1…5 elements (551)
//! between the Fokker gear's ε node and the ground derives at run time, has the minimal state
//! count, and has the frequency response of an independent reference.
//!
//! The reference does not go through the reduction of the device: the gear is derived
//! without any network (its mass matrix is regular, so no change of coordinates happens),
//! giving G(s) = ψ/M_z; the device's impedance K(s) (torque per rotation: spring k, damper
//! c s, inerter b s²; parallel adds, series adds reciprocals) in series with k_ψ gives
//! K_c = k_ψ K / (k_ψ + K), and the closed loop is ψ/M_z = G / (1 + G K_c).

use crate::fokker_layouts;

use fokker_layouts::{GEAR, device_value, fokker_device};
use model_spec::expr::Sym;
use model_spec::lagrange::CoordKind;
use model_spec::reduce::Reduced;
use model_spec::series_parallel::{ElementKind, Net, enumerate};

#[derive(Clone, Copy, Debug, PartialEq)]
struct C(f64, f64);

impl C {
    fn add(self, o: C) -> C {
        C(self.0 + o.0, self.1 + o.1)
    }
    fn sub(self, o: C) -> C {
        C(self.0 - o.0, self.1 - o.1)
    }
    fn mul(self, o: C) -> C {
        C(self.0 * o.0 - self.1 * o.1, self.0 * o.1 + self.1 * o.0)
    }
    fn div(self, o: C) -> C {
        let d = o.0 * o.0 + o.1 * o.1;
        C(
            (self.0 * o.0 + self.1 * o.1) / d,
            (self.1 * o.0 - self.0 * o.1) / d,
        )
    }
    fn abs(self) -> f64 {
        self.0.hypot(self.1)
    }
}

/// Solves (s I − A) x = b by Gaussian elimination with partial pivoting.
#[allow(clippy::needless_range_loop)]
fn resolvent(a: &[Vec<f64>], b: &[f64], s: C) -> Vec<C> {
    let n = a.len();
    let mut m: Vec<Vec<C>> = (0..n)
        .map(|i| {
            (0..n)
                .map(|j| {
                    let d = if i == j { s } else { C(0.0, 0.0) };
                    d.sub(C(a[i][j], 0.0))
                })
                .collect()
        })
        .collect();
    let mut x: Vec<C> = b.iter().map(|&v| C(v, 0.0)).collect();
    for col in 0..n {
        let p = (col..n)
            .max_by(|&i, &j| m[i][col].abs().total_cmp(&m[j][col].abs()))
            .unwrap();
        m.swap(col, p);
        x.swap(col, p);
        for row in col + 1..n {
            let f = m[row][col].div(m[col][col]);
            for k in col..n {
                let t = f.mul(m[col][k]);
                m[row][k] = m[row][k].sub(t);
            }
            let t = f.mul(x[col]);
            x[row] = x[row].sub(t);
        }
    }
    for col in (0..n).rev() {
        let mut v = x[col];
        for j in col + 1..n {
            v = v.sub(m[col][j].mul(x[j]));
        }
        x[col] = v.div(m[col][col]);
    }
    x
}

#[allow(clippy::needless_range_loop)]
/// The numeric rank of a matrix (row-scaled elimination, pivots below 1e-9 are zero: the
/// entries are sums of a few spring constants, so a true pivot is ≳ 1e-3 of its row).
fn rank(mut m: Vec<Vec<f64>>) -> usize {
    for row in m.iter_mut() {
        let s = row.iter().fold(0.0f64, |x, y| x.max(y.abs()));
        if s > 0.0 {
            row.iter_mut().for_each(|x| *x /= s);
        }
    }
    let cols = m.first().map_or(0, Vec::len);
    let mut r = 0;
    for c in 0..cols {
        let Some(p) = (r..m.len()).max_by(|&i, &j| m[i][c].abs().total_cmp(&m[j][c].abs())) else {
            break;
        };
        if m[p][c].abs() <= 1e-9 {
            continue;
        }
        m.swap(r, p);
        for i in r + 1..m.len() {
            let f = m[i][c] / m[r][c];
            for k in c..cols {
                m[i][k] -= f * m[r][k];
            }
        }
        r += 1;
    }
    r
}

/// A and B of x′ = A x + B M_z from the reduced model's right-hand side (affine in x, M_z).
fn state_space(red: &Reduced, base: &[f64], mz: usize) -> (Vec<Vec<f64>>, Vec<f64>) {
    let n = red.states.len();
    let zero = vec![0.0; n];
    let f0 = red.rhs_at(base, 0.0, &zero).unwrap();
    let mut a = vec![vec![0.0; n]; n];
    for j in 0..n {
        let mut x = zero.clone();
        x[j] = 1.0;
        let f = red.rhs_at(base, 0.0, &x).unwrap();
        for i in 0..n {
            a[i][j] = f[i] - f0[i];
        }
    }
    let mut p = base.to_vec();
    p[mz] = 1.0;
    let f1 = red.rhs_at(&p, 0.0, &zero).unwrap();
    let b = f1.iter().zip(&f0).map(|(x, y)| x - y).collect();
    (a, b)
}

/// The device's impedance at s by the series/parallel rules.
fn impedance(net: &Net, s: C, names: &mut std::slice::Iter<'_, String>) -> C {
    match net {
        Net::Element(k) => {
            let v = C(device_value(names.next().unwrap()), 0.0);
            match k {
                ElementKind::Spring => v,
                ElementKind::Damper => v.mul(s),
                ElementKind::Inerter => v.mul(s).mul(s),
            }
        }
        Net::Parallel(c) => c
            .iter()
            .fold(C(0.0, 0.0), |acc, n| acc.add(impedance(n, s, names))),
        Net::Series(c) => {
            let inv = c.iter().fold(C(0.0, 0.0), |acc, n| {
                acc.add(C(1.0, 0.0).div(impedance(n, s, names)))
            });
            C(1.0, 0.0).div(inv)
        }
    }
}

/// Polynomials over GF(P) with P = 2⁶¹ − 1, for the degree of N/D in lowest terms: with the
/// parameters replaced by random residues, gcd and degree are those over the rationals except
/// on a set of probability ≈ (degree) / P.
mod gf {
    pub const P: u128 = (1 << 61) - 1;
    pub type Poly = Vec<u128>; // coefficients, constant first, no trailing zeros

    fn trim(mut p: Poly) -> Poly {
        while p.last() == Some(&0) {
            p.pop();
        }
        p
    }
    pub fn add(a: &Poly, b: &Poly) -> Poly {
        let n = a.len().max(b.len());
        trim(
            (0..n)
                .map(|i| (a.get(i).unwrap_or(&0) + b.get(i).unwrap_or(&0)) % P)
                .collect(),
        )
    }
    pub fn mul(a: &Poly, b: &Poly) -> Poly {
        if a.is_empty() || b.is_empty() {
            return Vec::new();
        }
        let mut out = vec![0u128; a.len() + b.len() - 1];
        for (i, x) in a.iter().enumerate() {
            for (j, y) in b.iter().enumerate() {
                out[i + j] = (out[i + j] + x * y % P) % P;
            }
        }
        trim(out)
    }
    fn pow(mut b: u128, mut e: u128) -> u128 {
        let mut r = 1;
        b %= P;
        while e > 0 {
            if e & 1 == 1 {
                r = r * b % P;
            }
            b = b * b % P;
            e >>= 1;
        }
        r
    }
    fn rem(a: &Poly, b: &Poly) -> Poly {
        let mut r = a.clone();
        let inv = pow(*b.last().unwrap(), P - 2);
        while r.len() >= b.len() {
            let f = r.last().unwrap() * inv % P;
            let shift = r.len() - b.len();
            for (i, y) in b.iter().enumerate() {
                r[i + shift] = (r[i + shift] + P - f * y % P) % P;
            }
            r = trim(r);
        }
        r
    }
    pub fn gcd_degree(a: &Poly, b: &Poly) -> usize {
        let (mut a, mut b) = (a.clone(), b.clone());
        while !b.is_empty() {
            let r = rem(&a, &b);
            a = b;
            b = r;
        }
        a.len() - 1
    }
}

/// (N, D) of the impedance over GF(P), parameter values from a deterministic sequence.
fn impedance_gf(net: &Net, seed: &mut u128) -> (gf::Poly, gf::Poly) {
    match net {
        Net::Element(k) => {
            *seed = (*seed * 6_364_136_223_846_793_005 + 1_442_695_040_888_963_407) % gf::P;
            let v = *seed % (gf::P - 1) + 1;
            let n = match k {
                ElementKind::Spring => vec![v],
                ElementKind::Damper => vec![0, v],
                ElementKind::Inerter => vec![0, 0, v],
            };
            (n, vec![1])
        }
        Net::Parallel(c) => {
            let mut acc: (gf::Poly, gf::Poly) = (Vec::new(), vec![1]);
            for x in c {
                let (n, d) = impedance_gf(x, seed);
                acc = (
                    gf::add(&gf::mul(&acc.0, &d), &gf::mul(&n, &acc.1)),
                    gf::mul(&acc.1, &d),
                );
            }
            acc
        }
        Net::Series(c) => {
            // 1/K = Σ D_i / N_i: accumulate the admittance Y = A / B, then K = B / A.
            let mut acc: (gf::Poly, gf::Poly) = (Vec::new(), vec![1]);
            for x in c {
                let (n, d) = impedance_gf(x, seed);
                acc = (
                    gf::add(&gf::mul(&acc.0, &n), &gf::mul(&d, &acc.1)),
                    gf::mul(&acc.1, &n),
                );
            }
            (acc.1, acc.0)
        }
    }
}

/// max(deg N, deg D) of the impedance in lowest terms.
fn mcmillan_degree(net: &Net) -> usize {
    let mut seed = 12_345;
    let (n, d) = impedance_gf(net, &mut seed);
    let g = gf::gcd_degree(&n, &d);
    (n.len() - 1).max(d.len() - 1) - g
}

#[test]
fn every_network_up_to_5_elements_derives_minimally_and_matches_the_impedance_reference() {
    let base_gear: Vec<f64> = GEAR.iter().map(|(_, v)| *v).collect();
    let mz = GEAR.iter().position(|(n, _)| *n == "Mz").unwrap();
    let bare = model_spec::derive(&fokker_device(None)).unwrap();
    assert_eq!(bare.states.len(), 7);
    assert!(bare.changes.is_empty());
    let (a0, b0) = state_space(&bare, &base_gear, mz);
    let psi0 = bare.state_names().iter().position(|n| n == "psi").unwrap();
    let k_psi = GEAR.iter().find(|(n, _)| *n == "k_psi").unwrap().1;
    // 50 frequencies from 0.5 to 2000 rad/s, log-spaced: below, across and above every mode
    // of the gear (about 5–100 Hz).
    let omegas: Vec<f64> = (0..50)
        .map(|i| 0.5 * 4000f64.powf(f64::from(i) / 49.0))
        .collect();
    let g: Vec<C> = omegas
        .iter()
        .map(|&w| resolvent(&a0, &b0, C(0.0, w))[psi0])
        .collect();

    let (mut derived, mut cyclic, mut changed, mut worst) = (0, 0, 0, 0.0f64);
    for nets in enumerate(5) {
        for net in &nets {
            let names = net.parameter_names();
            let spec = fokker_device(Some((&net.device(), &names)));
            let red =
                model_spec::derive(&spec).unwrap_or_else(|e| panic!("{}: {e}", net.device_text()));
            derived += 1;
            if !red.changes.is_empty() {
                changed += 1;
            }
            let mut base = base_gear.clone();
            base.extend(names.iter().map(|n| device_value(n)));
            let (a, b) = state_space(&red, &base, mz);
            // Cyclic motions (the documented exception): a combination v of node positions
            // that no equation resists, K v = 0 (a group of nodes joined to each other only by
            // springs, to the rest only by dampers and inerters), keeps a zero eigenvalue; two
            // when nothing damps it either, C v = 0 (it coasts). Counted from Lagrange's
            // equations as nullity(K) + nullity([K; C]) over the nodes' columns.
            let eqs = red.system.equations();
            let vals = red.system.param_values(&base);
            let nodes: Vec<usize> = (0..red.system.coords.len())
                .filter(|&j| red.system.coords[j].kind == CoordKind::Node)
                .collect();
            let jac = |order: u8| -> Vec<Vec<f64>> {
                eqs.iter()
                    .map(|e| {
                        nodes
                            .iter()
                            .map(|&j| {
                                e.diff(Sym::Coord(j as u32, order)).eval(&|s| match s {
                                    Sym::Param(i) => vals[*i as usize],
                                    _ => 0.0,
                                })
                            })
                            .collect()
                    })
                    .collect()
            };
            let (k_mat, c_mat) = (jac(0), jac(1));
            let mut kc = k_mat.clone();
            kc.extend(c_mat);
            let zero_cols = 2 * nodes.len() - rank(k_mat) - rank(kc);
            if zero_cols > 0 {
                cyclic += 1;
            }
            assert_eq!(
                red.states.len(),
                7 + mcmillan_degree(net) + zero_cols,
                "{}: states {:?}",
                net.device_text(),
                red.state_names()
            );
            let psi = red.state_names().iter().position(|n| n == "psi").unwrap();
            for (k, &w) in omegas.iter().enumerate() {
                let s = C(0.0, w);
                let h = resolvent(&a, &b, s)[psi];
                let kd = impedance(net, s, &mut names.iter());
                let kc = C(k_psi, 0.0).mul(kd).div(C(k_psi, 0.0).add(kd));
                let href = g[k].div(C(1.0, 0.0).add(g[k].mul(kc)));
                let rel = h.sub(href).abs() / href.abs();
                assert!(rel.is_finite());
                worst = worst.max(rel);
                // 1e-9 relative: both sides are double-precision solves of small, well-scaled
                // systems (condition ≲ 1e5 at these frequencies), so agreement to ~1e-11 is
                // expected; a modelling error would show at order one.
                assert!(
                    rel < 1e-9,
                    "{} at ω = {w}: {h:?} vs {href:?} (rel {rel:e})",
                    net.device_text()
                );
            }
        }
    }
    eprintln!(
        "{derived} networks derived; {changed} needed a change of coordinates; {cyclic} have a \
         cyclic node (zero eigenvalue); worst relative error {worst:e}"
    );
    assert_eq!(derived, 551);
}
