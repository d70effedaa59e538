//! Typed errors of the run-time path, each carrying the origin of the offending item.

use model_spec::SpecError;
use model_spec::network::{Device, Network, Terminal};
use model_spec::spec::{ElementKind, Origin, Spec, SpecExpr, Tyre, ex};

fn oscillator() -> Spec {
    let mut s = Spec::new("Osc");
    s.param("m", 1.0);
    s.param("k", 4.0);
    s.coords(&["q"]);
    s.add(ElementKind::Mass {
        m: ex("m"),
        on: ex("q"),
    });
    s.add(ElementKind::Spring {
        k: ex("k"),
        on: ex("q"),
    });
    s
}

#[test]
fn undefined_name_points_at_the_name() {
    let mut s = oscillator();
    s.add(ElementKind::Damper {
        c: SpecExpr::parse("2 * cc", Origin(7)).unwrap(),
        on: ex("q"),
    });
    let e = model_spec::derive(&s).unwrap_err();
    assert_eq!(
        e,
        SpecError::Undefined {
            name: "cc".into(),
            origin: Origin(7),
            suggestions: vec![]
        }
    );
}

#[test]
fn unknown_coordinate_suggests_near_names() {
    let mut s = oscillator();
    s.add(ElementKind::Damper {
        c: ex("k"),
        on: SpecExpr::parse("qq", Origin(3)).unwrap(),
    });
    let e = model_spec::derive(&s).unwrap_err();
    assert_eq!(e.origin(), Origin(3));
    assert_eq!(e.to_string(), "`qq` is not a coordinate; did you mean `q`?");
}

#[test]
fn duplicates_across_namespaces() {
    let mut s = oscillator();
    s.coords(&["k"]);
    assert!(
        matches!(model_spec::derive(&s), Err(SpecError::Duplicate { name, .. }) if name == "k")
    );
}

#[test]
fn tyre_without_speed_is_a_typed_error() {
    let mut s = oscillator();
    s.elements.push(model_spec::spec::Element {
        kind: ElementKind::Tyre(Tyre {
            state: "alpha".into(),
            count: None,
            relaxation: Some(ex("m")),
            speed: None,
            half_contact: None,
            lateral: Some((ex("k"), ex("q"))),
            aligning: None,
            lateral_force: None,
            aligning_moment: None,
        }),
        origin: Origin(9),
    });
    let e = model_spec::derive(&s).unwrap_err();
    assert_eq!(
        e,
        SpecError::TyreWithoutSpeed {
            state: "alpha".into(),
            origin: Origin(9)
        }
    );
}

/// A singular mass matrix with a regular pencil derives: T = ½ m (ȧ + ḃ)², V = ½ k (a² + b²).
/// By hand: the motion a − b has no inertia and only stiffness, so a = b = s/2 with s = a + b,
/// and m s̈ + (k/2) s = 0: two states, ω² = k / (2m).
#[test]
fn singular_mass_matrix_with_a_regular_pencil_derives() {
    let mut s = Spec::new("Pair");
    s.param("m", 1.0);
    s.param("k", 3.0);
    s.coords(&["a", "b"]);
    s.add(ElementKind::Mass {
        m: ex("m"),
        on: ex("a + b"),
    });
    s.add(ElementKind::Spring {
        k: ex("k"),
        on: ex("a"),
    });
    s.add(ElementKind::Spring {
        k: ex("k"),
        on: ex("b"),
    });
    let red = model_spec::derive(&s).unwrap();
    assert_eq!(red.states.len(), 2);
    let a = red.state_matrix_at(&[1.0, 3.0]).unwrap();
    // The 2 × 2 companion form [[0, 1], [−ω², 0]] with ω² = 1.5 (exact rationals: 1e-12).
    assert!((a[0][0]).abs() < 1e-12 && (a[0][1] - 1.0).abs() < 1e-12);
    assert!((a[1][0] + 1.5).abs() < 1e-12 && a[1][1].abs() < 1e-12);
}

/// A singular pencil: a and b are joined only by an inerter and a spring, so their common
/// motion meets no inertia, damping or stiffness; and a coordinate in no element at all.
#[test]
fn singular_pencil_and_unconstrained_coordinates() {
    let mut s = Spec::new("Floating");
    s.param("b", 1.0);
    s.param("k", 1.0);
    s.coords(&["a", "b2"]);
    s.add(ElementKind::Inerter {
        b: ex("b"),
        on: ex("a - b2"),
    });
    s.add(ElementKind::Spring {
        k: ex("k"),
        on: ex("a - b2"),
    });
    let e = model_spec::derive(&s).unwrap_err();
    assert!(
        matches!(&e, SpecError::SingularMassMatrix { coords, .. } if coords == &["a", "b2"]),
        "{e:?}"
    );
    let mut s = oscillator();
    s.coords(&["z"]);
    assert!(
        matches!(model_spec::derive(&s), Err(SpecError::Unconstrained { coord, .. }) if coord == "z")
    );
}

#[test]
fn nonlinear_in_accelerations_blames_the_element() {
    let mut s = oscillator();
    s.elements.push(model_spec::spec::Element {
        kind: ElementKind::Force {
            value: ex("-ddot(q)^2"),
            coord: "q".into(),
            coord_origin: Origin(0),
        },
        origin: Origin(5),
    });
    let e = model_spec::derive(&s).unwrap_err();
    assert_eq!(
        e,
        SpecError::NonlinearInAccelerations {
            coord: "q".into(),
            origin: Origin(5)
        }
    );
}

#[test]
fn derived_parameters_in_order_only() {
    let mut s = oscillator();
    s.derived("w2", "w * w").unwrap();
    s.derived("w", "sqrt(k / m)").unwrap();
    assert!(
        matches!(model_spec::derive(&s), Err(SpecError::DerivedOrder { name, uses, .. }) if name == "w2" && uses == "w")
    );
    let mut s = oscillator();
    s.derived("w", "k * q").unwrap();
    assert!(matches!(
        model_spec::derive(&s),
        Err(SpecError::NotParametric { .. })
    ));
}

#[test]
fn misplaced_node_and_unknown_initial_state() {
    let mut s = oscillator();
    s.add(ElementKind::Network(Network {
        from: Terminal::Expr(ex("q")),
        to: Terminal::Ground,
        device: Device::Parallel(vec![
            Device::Spring(ex("k")),
            Device::Node("n".into(), Origin(4)),
        ]),
    }));
    assert_eq!(
        model_spec::derive(&s).unwrap_err(),
        SpecError::MisplacedNode {
            name: "n".into(),
            origin: Origin(4)
        }
    );
    let mut s = oscillator();
    s.initial("dq", 1.0);
    assert!(
        matches!(model_spec::derive(&s), Err(SpecError::UnknownState { suggestions, .. }) if suggestions.contains(&"d_q".to_string()))
    );
}

#[test]
fn derivation_of_a_valid_spec_describes_itself() {
    let red = model_spec::derive(&oscillator()).unwrap();
    let text = red.describe();
    // Lagrange: m q'' + k q = 0; first-order form d_q' = -k q / m.
    assert!(text.contains("[q] m*q'' + k*q"), "{text}");
    assert!(text.contains("d_q' = -k*q/m"), "{text}");
    assert_eq!(
        red.state_matrix_at(&[2.0, 8.0]).unwrap(),
        vec![vec![0.0, 1.0], vec![-4.0, 0.0]]
    );
}

#[test]
fn state_names_must_be_unique() {
    // `d_q` as a coordinate collides with the velocity state of `q`.
    let mut s = oscillator();
    s.coords(&["d_q"]);
    s.add(ElementKind::Mass {
        m: ex("m"),
        on: ex("d_q"),
    });
    s.add(ElementKind::Spring {
        k: ex("k"),
        on: ex("d_q"),
    });
    assert!(
        matches!(model_spec::derive(&s), Err(SpecError::Duplicate { name, .. }) if name == "d_q")
    );
}
