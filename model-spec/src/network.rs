//! Mechanical networks: a device between two terminals built from springs, dampers and
//! inerters in series and in parallel.
//!
//! Expansion rule (x_A, x_B the terminal displacements, ground = 0):
//! - a spring k between A and B: V += ½ k (x_A − x_B)²; a damper c: D += ½ c (ẋ_A − ẋ_B)²;
//!   an inerter b: T += ½ b (ẋ_A − ẋ_B)²;
//! - a parallel combination puts every branch between A and B;
//! - a series combination d₁ + d₂ + … + dₙ creates n − 1 internal nodes, new coordinates,
//!   and puts dᵢ between consecutive nodes. A node is named by a [`Device::Node`] marker
//!   between two devices (e.g. the Fokker 100's `eps` between k_ψ and the damper), otherwise
//!   it is named `node<k>` with k counting across the spec.
//!
//! The internal nodes are massless unless an inerter touches them; [`crate::reduce`] turns
//! them into second-order, first-order or algebraically eliminated coordinates.

pub use crate::device::{Device, Network, Terminal};
use crate::error::SpecError;
use crate::origin::Origin;
use crate::spec::ElementKind;
use crate::spec_expr::{BinOp, SpecExpr};

/// A new coordinate created for an internal node.
#[derive(Clone, Debug, PartialEq)]
pub struct NewNode {
    /// Its name.
    pub name: String,
    /// Its marker, or the network's origin for an automatic name.
    pub origin: Origin,
}

/// Expands a network into elements (springs, dampers, inerters on stretch expressions) and
/// the internal nodes it needs. `counter` numbers automatic node names across the spec.
pub fn expand(
    net: &Network,
    origin: Origin,
    counter: &mut usize,
) -> Result<(Vec<ElementKind>, Vec<NewNode>), SpecError> {
    let mut out = Vec::new();
    let mut nodes = Vec::new();
    let a = terminal(&net.from);
    let b = terminal(&net.to);
    between(&net.device, &a, &b, origin, counter, &mut out, &mut nodes)?;
    Ok((out, nodes))
}

fn terminal(t: &Terminal) -> Option<SpecExpr> {
    match t {
        Terminal::Ground => None,
        Terminal::Expr(e) => Some(e.clone()),
    }
}

fn stretch(a: &Option<SpecExpr>, b: &Option<SpecExpr>) -> SpecExpr {
    match (a, b) {
        (Some(a), Some(b)) => a.clone().bin(BinOp::Sub, b.clone()),
        (Some(a), None) => a.clone(),
        (None, Some(b)) => SpecExpr::Neg(Box::new(b.clone())),
        (None, None) => SpecExpr::Num(0.0),
    }
}

fn between(
    d: &Device,
    a: &Option<SpecExpr>,
    b: &Option<SpecExpr>,
    origin: Origin,
    counter: &mut usize,
    out: &mut Vec<ElementKind>,
    nodes: &mut Vec<NewNode>,
) -> Result<(), SpecError> {
    match d {
        Device::Spring(k) => out.push(ElementKind::Spring {
            k: k.clone(),
            on: stretch(a, b),
        }),
        Device::Damper(c) => out.push(ElementKind::Damper {
            c: c.clone(),
            on: stretch(a, b),
        }),
        Device::Inerter(m) => out.push(ElementKind::Inerter {
            b: m.clone(),
            on: stretch(a, b),
        }),
        Device::Node(name, o) => {
            return Err(SpecError::MisplacedNode {
                name: name.clone(),
                origin: *o,
            });
        }
        Device::Parallel(items) => {
            for it in items {
                between(it, a, b, origin, counter, out, nodes)?;
            }
        }
        Device::Series(items) => {
            let devices: Vec<&Device> = items
                .iter()
                .filter(|d| !matches!(d, Device::Node(..)))
                .collect();
            // Markers must sit strictly between two devices, at most one per junction.
            let mut names: Vec<Option<(String, Origin)>> =
                vec![None; devices.len().saturating_sub(1)];
            let mut seen = 0usize;
            for it in items {
                match it {
                    Device::Node(n, o) => {
                        if seen == 0 || seen == devices.len() || names[seen - 1].is_some() {
                            return Err(SpecError::MisplacedNode {
                                name: n.clone(),
                                origin: *o,
                            });
                        }
                        names[seen - 1] = Some((n.clone(), *o));
                    }
                    _ => seen += 1,
                }
            }
            let mut cur = a.clone();
            for (i, dev) in devices.iter().enumerate() {
                let next = if i + 1 == devices.len() {
                    b.clone()
                } else {
                    let (name, o) = match &names[i] {
                        Some((n, o)) => (n.clone(), *o),
                        None => {
                            *counter += 1;
                            (format!("node{}", *counter), origin)
                        }
                    };
                    nodes.push(NewNode {
                        name: name.clone(),
                        origin: o,
                    });
                    Some(SpecExpr::Name(name, o))
                };
                between(dev, &cur, &next, origin, counter, out, nodes)?;
                cur = next;
            }
        }
    }
    Ok(())
}
