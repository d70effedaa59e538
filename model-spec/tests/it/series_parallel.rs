//! The enumeration of series-parallel networks: counts, uniqueness, printing.

use std::collections::HashSet;

use model_spec::series_parallel::{Net, enumerate};

/// The counts of canonical networks of 1…6 springs, dampers and inerters, no two of a kind
/// directly in series or parallel (issue 15; counted independently by hand for n ≤ 2: 3
/// elements; 3 pairs in series + 3 in parallel).
#[test]
fn counts_are_3_6_20_90_432_2202() {
    let all = enumerate(6);
    let counts: Vec<usize> = all.iter().map(Vec::len).collect();
    assert_eq!(counts, [3, 6, 20, 90, 432, 2202]);
    assert_eq!(counts[..5].iter().sum::<usize>(), 551);
}

#[test]
fn keys_and_texts_are_unique_and_sizes_match() {
    let all = enumerate(6);
    let mut keys = HashSet::new();
    let mut texts = HashSet::new();
    for (n, nets) in all.iter().enumerate() {
        for net in nets {
            assert_eq!(net.size(), n + 1);
            let c = net.composition();
            assert_eq!(c.springs + c.dampers + c.inerters, n + 1);
            assert!(keys.insert(net.key()), "duplicate {}", net.key());
            assert!(texts.insert(net.device_text()));
            assert_eq!(net.parameter_names().len(), n + 1);
        }
    }
}

/// No connection holds two elements of a kind or a child of its own type.
#[test]
fn networks_are_canonical() {
    fn check(n: &Net) {
        match n {
            Net::Element(_) => {}
            Net::Series(c) | Net::Parallel(c) => {
                assert!(c.len() >= 2);
                let mut kinds = HashSet::new();
                for x in c {
                    match (n, x) {
                        (_, Net::Element(k)) => assert!(kinds.insert(*k)),
                        (Net::Series(_), Net::Series(_)) | (Net::Parallel(_), Net::Parallel(_)) => {
                            panic!("nested {}", n.key())
                        }
                        _ => check(x),
                    }
                }
            }
        }
    }
    for nets in enumerate(5) {
        nets.iter().for_each(check);
    }
}

#[test]
fn texts_bind_series_tighter_than_parallel() {
    let all = enumerate(3);
    let texts: Vec<String> = all[2].iter().map(Net::device_text).collect();
    assert!(texts.contains(&"spring(k1) + (damper(c1) | inerter(b1))".to_string()));
    assert!(texts.contains(&"spring(k1) | damper(c1) + inerter(b1)".to_string()));
    assert!(texts.contains(&"spring(k1) + damper(c1) + inerter(b1)".to_string()));
}
