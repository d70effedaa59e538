//! `nonnegative` parameters: zero is accepted, a negative value is rejected with the
//! parameter's name by `new`, `validate` and `set` of the generated code.

use model_macros::model;
use model_spec::runtime::ParamError;

model! {
    /// m ẍ + c ẋ + k x = 0 with a damping that may be switched off.
    pub struct Osc;
    params { m = 1.0 [kg] positive, k = 4.0 [N/m], c = 0.0 [N s/m] nonnegative }
    coordinates { x }
    mass m on x;
    spring k on x;
    damper c on x;
}

#[test]
fn zero_and_extreme_values_are_accepted() {
    assert!(Osc::new(OscParams::default()).is_ok());
    let p = OscParams {
        c: 1e300,
        ..OscParams::default()
    };
    assert!(p.validate().is_ok());
    assert!(Osc::new(p).is_ok());
}

#[test]
fn negative_values_are_rejected_by_name() {
    let negative = ParamError::Negative {
        name: "c".into(),
        value: -1e-300,
    };
    let p = OscParams {
        c: -1e-300,
        ..OscParams::default()
    };
    assert_eq!(p.validate(), Err(negative.clone()));
    assert_eq!(Osc::new(p).err(), Some(negative));
    let mut q = OscParams::default();
    let e = q.set("c", -2.0).unwrap_err();
    assert_eq!(e.to_string(), "parameter `c` must be nonnegative, got -2.0");
    assert_eq!(q.c, 0.0, "a rejected value is not stored");
    // `k` carries no bound: a negative stiffness is the user's business.
    assert!(q.set("k", -1.0).is_ok());
    assert!(matches!(
        q.set("c", f64::NAN),
        Err(ParamError::NonFinite { .. })
    ));
}
