//! The admittance Y(jω) of a device network (see the module docs of [`super`]).

use model_spec::network::Device;
use model_spec::spec::SpecExpr;
use nalgebra::Complex;

/// The value of a device element's expression, its names looked up by `value`; NaN where a
/// name is unknown or the expression uses a time derivative.
pub fn eval(e: &SpecExpr, value: &dyn Fn(&str) -> Option<f64>) -> f64 {
    e.eval(value)
}

/// Y(jω) (N m s/rad) of `device` at angular frequency `omega` (rad/s) with its parameters
/// looked up by `value`.
pub fn admittance(
    device: &Device,
    value: &dyn Fn(&str) -> Option<f64>,
    omega: f64,
) -> Complex<f64> {
    match device {
        Device::Spring(e) => Complex::new(0.0, -eval(e, value) / omega),
        Device::Damper(e) => Complex::new(eval(e, value), 0.0),
        Device::Inerter(e) => Complex::new(0.0, eval(e, value) * omega),
        Device::Parallel(v) => v.iter().map(|d| admittance(d, value, omega)).sum(),
        Device::Series(v) => v
            .iter()
            .filter(|d| !matches!(d, Device::Node(..)))
            .map(|d| admittance(d, value, omega).inv())
            .sum::<Complex<f64>>()
            .inv(),
        // A node marker is not an element: it never stands alone.
        Device::Node(..) => Complex::new(f64::NAN, f64::NAN),
    }
}
