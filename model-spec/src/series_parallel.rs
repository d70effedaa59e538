//! Enumeration of the series-parallel networks of springs, dampers and inerters.
//!
//! A network is a tree: leaves are elements (spring, damper, inerter), inner nodes are series
//! or parallel connections of at least two children. It is **canonical** up to commutativity
//! and associativity when the children of a series node are never series nodes (and those of
//! a parallel node never parallel ones) and are sorted by (element count, position in the enumeration of that count). Two
//! elements of the same kind directly in series or in parallel would merge into one, so a
//! connection has at most one leaf of each kind. With these rules there are 3, 6, 20, 90, 432
//! networks of 1…5 elements (2 202 of 6).
//!
//! Networks of n elements are built from those of fewer: a series node of size n is a
//! non-decreasing sequence (by size, then by position in the list of that size) of children
//! that are leaves or parallel nodes, of total size n; likewise for parallel nodes. Lists are
//! kept sorted, so each network is produced once and in a deterministic order.
//!
//! Each network has a canonical key (`S(k,P(c,b))`: `k`, `c`, `b` for the elements, `S(..)`,
//! `P(..)` for series and parallel), a device expression in the spec grammar
//! (`spring(k1) | damper(c1) + inerter(b1)`: `+` series binds tighter than `|` parallel,
//! parameters numbered per kind in depth-first order of the canonical tree), and its
//! composition (#k, #c, #b).

use crate::network::Device;
use crate::spec::SpecExpr;

/// The kinds of element.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum ElementKind {
    /// A spring (torque k θ).
    Spring,
    /// A damper (torque c θ̇).
    Damper,
    /// An inerter (torque b θ̈).
    Inerter,
}

impl ElementKind {
    /// All kinds, in key order.
    pub const ALL: [ElementKind; 3] = [
        ElementKind::Spring,
        ElementKind::Damper,
        ElementKind::Inerter,
    ];

    /// The letter of the kind in keys and parameter names: `k`, `c`, `b`.
    pub fn letter(self) -> char {
        match self {
            ElementKind::Spring => 'k',
            ElementKind::Damper => 'c',
            ElementKind::Inerter => 'b',
        }
    }

    fn device_name(self) -> &'static str {
        match self {
            ElementKind::Spring => "spring",
            ElementKind::Damper => "damper",
            ElementKind::Inerter => "inerter",
        }
    }
}

/// A canonical series-parallel network.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Net {
    /// One element.
    Element(ElementKind),
    /// Children in series (none of them a series).
    Series(Vec<Net>),
    /// Children in parallel (none of them a parallel).
    Parallel(Vec<Net>),
}

/// The counts of each kind of element.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct Composition {
    /// Springs.
    pub springs: usize,
    /// Dampers.
    pub dampers: usize,
    /// Inerters.
    pub inerters: usize,
}

impl Net {
    /// The number of elements.
    pub fn size(&self) -> usize {
        match self {
            Net::Element(_) => 1,
            Net::Series(c) | Net::Parallel(c) => c.iter().map(Net::size).sum(),
        }
    }

    /// How many elements of each kind.
    pub fn composition(&self) -> Composition {
        let mut out = Composition::default();
        self.visit(&mut |k| match k {
            ElementKind::Spring => out.springs += 1,
            ElementKind::Damper => out.dampers += 1,
            ElementKind::Inerter => out.inerters += 1,
        });
        out
    }

    /// Calls `f` on the elements in depth-first order.
    fn visit(&self, f: &mut impl FnMut(ElementKind)) {
        match self {
            Net::Element(k) => f(*k),
            Net::Series(c) | Net::Parallel(c) => c.iter().for_each(|n| n.visit(f)),
        }
    }

    /// The canonical key, e.g. `S(k,P(c,b))`: a stable identifier of the network.
    pub fn key(&self) -> String {
        let mut s = String::new();
        self.write_key(&mut s);
        s
    }

    fn write_key(&self, out: &mut String) {
        let (tag, items) = match self {
            Net::Element(k) => {
                out.push(k.letter());
                return;
            }
            Net::Series(c) => ('S', c),
            Net::Parallel(c) => ('P', c),
        };
        out.push(tag);
        out.push('(');
        for (i, n) in items.iter().enumerate() {
            if i > 0 {
                out.push(',');
            }
            n.write_key(out);
        }
        out.push(')');
    }

    /// The device expression in the spec grammar, parameters named `k1, k2, …, c1, …, b1, …`
    /// numbered per kind in depth-first order.
    pub fn device_text(&self) -> String {
        let mut counts = [0usize; 3];
        let mut s = String::new();
        self.write_text(&mut s, &mut counts, false);
        s
    }

    fn write_text(&self, out: &mut String, counts: &mut [usize; 3], in_series: bool) {
        match self {
            Net::Element(k) => {
                let i = *k as usize;
                counts[i] += 1;
                out.push_str(&format!("{}({}{})", k.device_name(), k.letter(), counts[i]));
            }
            Net::Series(c) => {
                for (i, n) in c.iter().enumerate() {
                    if i > 0 {
                        out.push_str(" + ");
                    }
                    n.write_text(out, counts, true);
                }
            }
            Net::Parallel(c) => {
                if in_series {
                    out.push('(');
                }
                for (i, n) in c.iter().enumerate() {
                    if i > 0 {
                        out.push_str(" | ");
                    }
                    n.write_text(out, counts, false);
                }
                if in_series {
                    out.push(')');
                }
            }
        }
    }

    /// The parameter names of [`Net::device_text`], in depth-first order.
    pub fn parameter_names(&self) -> Vec<String> {
        let mut counts = [0usize; 3];
        let mut out = Vec::new();
        self.visit(&mut |k| {
            counts[k as usize] += 1;
            out.push(format!("{}{}", k.letter(), counts[k as usize]));
        });
        out
    }

    /// The network as a [`Device`] with the parameter names of [`Net::device_text`].
    pub fn device(&self) -> Device {
        let mut counts = [0usize; 3];
        self.to_device(&mut counts)
    }

    fn to_device(&self, counts: &mut [usize; 3]) -> Device {
        match self {
            Net::Element(k) => {
                counts[*k as usize] += 1;
                let p = SpecExpr::name(&format!("{}{}", k.letter(), counts[*k as usize]));
                match k {
                    ElementKind::Spring => Device::Spring(p),
                    ElementKind::Damper => Device::Damper(p),
                    ElementKind::Inerter => Device::Inerter(p),
                }
            }
            Net::Series(c) => Device::Series(c.iter().map(|n| n.to_device(counts)).collect()),
            Net::Parallel(c) => Device::Parallel(c.iter().map(|n| n.to_device(counts)).collect()),
        }
    }
}

/// Every canonical network of exactly 1…`max` elements: `out[n - 1]` holds those of n
/// elements, in the deterministic order of the module documentation.
pub fn enumerate(max: usize) -> Vec<Vec<Net>> {
    // series[n], parallel[n]: networks of n elements rooted in a series / parallel node.
    let mut series: Vec<Vec<Net>> = vec![Vec::new(); max + 1];
    let mut parallel: Vec<Vec<Net>> = vec![Vec::new(); max + 1];
    let leaves: Vec<Net> = ElementKind::ALL.iter().map(|k| Net::Element(*k)).collect();
    for n in 2..=max {
        for is_series in [true, false] {
            // Children of a series are leaves or parallels, and vice versa.
            let other = if is_series { &parallel } else { &series };
            let pool = |m: usize| -> &[Net] { if m == 1 { &leaves } else { &other[m] } };
            let mut made = Vec::new();
            let mut stack: Vec<(usize, usize)> = Vec::new();
            build(n, (1, 0), &pool, &mut stack, &mut made, is_series);
            if is_series {
                series[n] = made;
            } else {
                parallel[n] = made;
            }
        }
    }
    (1..=max)
        .map(|n| {
            if n == 1 {
                leaves.clone()
            } else {
                let mut all = series[n].clone();
                all.extend(parallel[n].iter().cloned());
                all
            }
        })
        .collect()
}

/// Extends `stack` (children as (size, index in the pool of that size), non-decreasing) until
/// the sizes sum to `left` more; leaves (size 1) strictly increase: no two of a kind.
fn build<'a>(
    left: usize,
    min: (usize, usize),
    pool: &impl Fn(usize) -> &'a [Net],
    stack: &mut Vec<(usize, usize)>,
    out: &mut Vec<Net>,
    is_series: bool,
) {
    if left == 0 {
        if stack.len() >= 2 {
            let children = stack.iter().map(|&(m, i)| pool(m)[i].clone()).collect();
            out.push(if is_series {
                Net::Series(children)
            } else {
                Net::Parallel(children)
            });
        }
        return;
    }
    for m in min.0..=left {
        // A single child of the whole size is not a connection.
        if stack.is_empty() && m == left {
            continue;
        }
        let start = if m == min.0 { min.1 } else { 0 };
        for i in start..pool(m).len() {
            stack.push((m, i));
            // Equal non-leaf children may repeat; leaves may not.
            let next = if m == 1 { (1, i + 1) } else { (m, i) };
            build(left - m, next, pool, stack, out, is_series);
            stack.pop();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn small_networks_print_in_the_spec_grammar() {
        let all = enumerate(2);
        let texts: Vec<String> = all[1].iter().map(Net::device_text).collect();
        assert_eq!(
            texts,
            [
                "spring(k1) + damper(c1)",
                "spring(k1) + inerter(b1)",
                "damper(c1) + inerter(b1)",
                "spring(k1) | damper(c1)",
                "spring(k1) | inerter(b1)",
                "damper(c1) | inerter(b1)",
            ]
        );
        assert_eq!(all[1][0].key(), "S(k,c)");
    }
}
