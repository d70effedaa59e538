//! The data of a mechanical network: a two-terminal device built from springs, dampers and
//! inerters in series and in parallel, written between two terminals. How a network becomes
//! elements and internal nodes is [`crate::network`]'s concern.

use crate::origin::Origin;
use crate::spec_expr::SpecExpr;

/// A two-terminal device.
#[derive(Clone, Debug, PartialEq)]
pub enum Device {
    /// A spring of stiffness k.
    Spring(SpecExpr),
    /// A damper of coefficient c.
    Damper(SpecExpr),
    /// An inerter of inertance b.
    Inerter(SpecExpr),
    /// Devices in series (may contain [`Device::Node`] markers between them).
    Series(Vec<Device>),
    /// Devices in parallel.
    Parallel(Vec<Device>),
    /// Names the junction between its neighbours in a series.
    Node(String, Origin),
}

/// One end of a network.
#[derive(Clone, Debug, PartialEq)]
pub enum Terminal {
    /// The fixed ground.
    Ground,
    /// A coordinate expression.
    Expr(SpecExpr),
}

/// A device between two terminals.
#[derive(Clone, Debug, PartialEq)]
pub struct Network {
    /// The first terminal.
    pub from: Terminal,
    /// The second terminal.
    pub to: Terminal,
    /// The device.
    pub device: Device,
}
